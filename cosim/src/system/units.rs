//! Units as FMI 2.0 and SSP 1.0 define them: a name and, optionally, its relation to the SI base
//! units (exponents of kg, m, s, A, K, mol, cd, rad, and `value_SI = factor * value + offset`).

use anyhow::{Result, bail};

/// SI exponents, factor and offset of a unit (FMI and SSP BaseUnit).
#[derive(Debug, Clone, PartialEq)]
pub struct BaseUnit {
    pub exponents: [i32; 8],
    pub factor: f64,
    pub offset: f64,
}

impl BaseUnit {
    /// All exponents zero, factor 1.
    pub fn dimensionless() -> BaseUnit {
        BaseUnit {
            exponents: [0; 8],
            factor: 1.0,
            offset: 0.0,
        }
    }
}

/// A unit by name, with its base-unit definition where one is given.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    pub name: String,
    pub base: Option<BaseUnit>,
}

/// A linear map `target = factor * source + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    pub factor: f64,
    pub offset: f64,
}

impl Linear {
    /// `x` unchanged.
    pub const IDENTITY: Linear = Linear {
        factor: 1.0,
        offset: 0.0,
    };

    /// `self` after `first`.
    pub fn after(self, first: Linear) -> Linear {
        Linear {
            factor: self.factor * first.factor,
            offset: self.factor * first.offset + self.offset,
        }
    }

    /// `factor * v + offset`.
    #[inline]
    pub fn apply(self, v: f64) -> f64 {
        self.factor * v + self.offset
    }
}

const BASE_NAMES: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];

fn dimension(b: &BaseUnit) -> String {
    let parts: Vec<String> = BASE_NAMES
        .iter()
        .zip(b.exponents)
        .filter(|(_, e)| *e != 0)
        .map(|(n, e)| {
            if e == 1 {
                n.to_string()
            } else {
                format!("{n}^{e}")
            }
        })
        .collect();
    if parts.is_empty() {
        "1".into()
    } else {
        parts.join(".")
    }
}

/// The conversion a value needs from `from` into `to`, and why it passes unconverted where it
/// cannot be converted. SSP converts only between units of one dimension whose definitions
/// differ; identical names need nothing. Where one end has no unit, or a unit has no definition,
/// the value passes as it is (as OMSimulator and FMPy let it) with the reason returned for a
/// warning; units of different dimensions are refused, since no reading of them is right.
pub fn conversion(
    from: Option<&Unit>,
    to: Option<&Unit>,
) -> Result<(Option<Linear>, Option<String>)> {
    fn named(u: Option<&Unit>) -> Option<&Unit> {
        u.filter(|u| !u.name.trim().is_empty())
    }
    let (Some(a), Some(b)) = (named(from), named(to)) else {
        let show =
            |u: Option<&Unit>| named(u).map_or("no unit".to_string(), |u| format!("`{}`", u.name));
        let why = (named(from).is_some() || named(to).is_some()).then(|| {
            format!(
                "unit {} into {}: one end has no unit, so the value passes unconverted",
                show(from),
                show(to)
            )
        });
        return Ok((None, why));
    };
    if a.name == b.name {
        return Ok((None, None));
    }
    let (Some(x), Some(y)) = (&a.base, &b.base) else {
        let undefined = if a.base.is_none() { &a.name } else { &b.name };
        return Ok((
            None,
            Some(format!(
                "unit `{}` into `{}`: `{undefined}` has no definition (no BaseUnit), so the value passes unconverted",
                a.name, b.name
            )),
        ));
    };
    if x.exponents != y.exponents {
        bail!(
            "unit `{}` ({}) cannot be converted into `{}` ({}): different dimensions",
            a.name,
            dimension(x),
            b.name,
            dimension(y)
        );
    }
    if x.factor == y.factor && x.offset == y.offset {
        return Ok((None, None));
    }
    Ok((
        Some(Linear {
            factor: x.factor / y.factor,
            offset: (x.offset - y.offset) / y.factor,
        }),
        None,
    ))
}

/// [`conversion`] for `what` (a connection or a parameter): the reason a value passes
/// unconverted is logged as a warning naming it.
pub fn convert_or_warn(
    from: Option<&Unit>,
    to: Option<&Unit>,
    what: &str,
) -> Result<Option<Linear>> {
    let (linear, why) = conversion(from, to).map_err(|e| anyhow::anyhow!("{what}: {e}"))?;
    if let Some(why) = why {
        log::warn!("{what}: {why}");
    }
    Ok(linear)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(name: &str, exps: [i32; 8], factor: f64, offset: f64) -> Unit {
        Unit {
            name: name.into(),
            base: Some(BaseUnit {
                exponents: exps,
                factor,
                offset,
            }),
        }
    }

    #[test]
    fn converts_within_a_dimension() {
        let kelvin = unit("K", [0, 0, 0, 0, 1, 0, 0, 0], 1.0, 0.0);
        let celsius = unit("degC", [0, 0, 0, 0, 1, 0, 0, 0], 1.0, 273.15);
        let convert = |a: &Unit, b: &Unit| conversion(Some(a), Some(b)).unwrap();
        let c = convert(&celsius, &kelvin).0.unwrap();
        assert_eq!(c.apply(20.0), 293.15);
        let back = convert(&kelvin, &celsius).0.unwrap();
        assert!((back.apply(293.15) - 20.0).abs() < 1e-12);
        let km = unit("km", [0, 1, 0, 0, 0, 0, 0, 0], 1000.0, 0.0);
        let mm = unit("mm", [0, 1, 0, 0, 0, 0, 0, 0], 1e-3, 0.0);
        assert_eq!(convert(&km, &mm).0.unwrap().apply(2.0), 2e6);
        assert_eq!(convert(&km, &km), (None, None));
    }

    #[test]
    fn refuses_other_dimensions_and_passes_what_it_cannot_convert() {
        let m = unit("m", [0, 1, 0, 0, 0, 0, 0, 0], 1.0, 0.0);
        let s = unit("s", [0, 0, 1, 0, 0, 0, 0, 0], 1.0, 0.0);
        let e = conversion(Some(&m), Some(&s)).unwrap_err().to_string();
        assert!(
            e.contains("different dimensions") && e.contains("`m` (m)"),
            "{e}"
        );
        let bare = |name: &str| Unit {
            name: name.into(),
            base: None,
        };
        // A unit without a definition: unconverted, with the reason naming it.
        let (linear, why) = conversion(Some(&bare("furlong")), Some(&m)).unwrap();
        assert_eq!(linear, None);
        assert!(why.unwrap().contains("`furlong` has no definition"));
        // Identical names need no definition and no warning.
        assert_eq!(
            conversion(Some(&bare("L/min")), Some(&bare("L/min"))).unwrap(),
            (None, None)
        );
        // One end without a unit (absent or empty): unconverted, both ends named.
        for none in [None, Some(bare(""))] {
            let (linear, why) = conversion(Some(&bare("L/min")), none.as_ref()).unwrap();
            assert_eq!(linear, None);
            let why = why.unwrap();
            assert!(why.contains("`L/min` into no unit"), "{why}");
        }
        assert_eq!(conversion(None, None).unwrap(), (None, None));
    }

    #[test]
    fn composes_linear_maps() {
        let unit = Linear {
            factor: 1000.0,
            offset: 0.0,
        };
        let user = Linear {
            factor: 2.0,
            offset: 3.0,
        };
        assert_eq!(user.after(unit).apply(1.5), 3003.0);
    }
}
