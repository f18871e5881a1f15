//! Units as FMI 2.0 and SSP 1.0 define them: a name and, optionally, its relation to the SI base
//! units (exponents of kg, m, s, A, K, mol, cd, rad, and `value_SI = factor * value + offset`).

use anyhow::{Result, bail};

#[derive(Debug, Clone, PartialEq)]
pub struct BaseUnit {
    pub exponents: [i32; 8],
    pub factor: f64,
    pub offset: f64,
}

impl BaseUnit {
    pub fn dimensionless() -> BaseUnit {
        BaseUnit {
            exponents: [0; 8],
            factor: 1.0,
            offset: 0.0,
        }
    }
}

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

/// The conversion of a value in `from` into `to`; `None` when the two are the same unit.
pub fn conversion(from: &Unit, to: &Unit) -> Result<Option<Linear>> {
    if from.name == to.name {
        return Ok(None);
    }
    let (Some(a), Some(b)) = (&from.base, &to.base) else {
        let undefined = if from.base.is_none() {
            &from.name
        } else {
            &to.name
        };
        bail!(
            "cannot convert unit `{}` into `{}`: `{undefined}` has no BaseUnit definition",
            from.name,
            to.name
        );
    };
    if a.exponents != b.exponents {
        bail!(
            "unit `{}` ({}) cannot be converted into `{}` ({}): different dimensions",
            from.name,
            dimension(a),
            to.name,
            dimension(b)
        );
    }
    if a.factor == b.factor && a.offset == b.offset {
        return Ok(None);
    }
    Ok(Some(Linear {
        factor: a.factor / b.factor,
        offset: (a.offset - b.offset) / b.factor,
    }))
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
        let c = conversion(&celsius, &kelvin).unwrap().unwrap();
        assert_eq!(c.apply(20.0), 293.15);
        let back = conversion(&kelvin, &celsius).unwrap().unwrap();
        assert!((back.apply(293.15) - 20.0).abs() < 1e-12);
        let km = unit("km", [0, 1, 0, 0, 0, 0, 0, 0], 1000.0, 0.0);
        let mm = unit("mm", [0, 1, 0, 0, 0, 0, 0, 0], 1e-3, 0.0);
        assert_eq!(conversion(&km, &mm).unwrap().unwrap().apply(2.0), 2e6);
        assert_eq!(conversion(&km, &km).unwrap(), None);
    }

    #[test]
    fn refuses_other_dimensions_and_undefined_units() {
        let m = unit("m", [0, 1, 0, 0, 0, 0, 0, 0], 1.0, 0.0);
        let s = unit("s", [0, 0, 1, 0, 0, 0, 0, 0], 1.0, 0.0);
        let e = conversion(&m, &s).unwrap_err().to_string();
        assert!(
            e.contains("different dimensions") && e.contains("`m` (m)"),
            "{e}"
        );
        let bare = Unit {
            name: "furlong".into(),
            base: None,
        };
        assert!(
            conversion(&bare, &m)
                .unwrap_err()
                .to_string()
                .contains("furlong")
        );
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
