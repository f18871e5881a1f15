//! The rules FMI 2.0 states for a model description (section 2.2.7, the causality/variability
//! table and the `initial` table; the checks `fmpy validate` makes), checked on load. A violation
//! whose meaning is clear is a warning (`--strict`: an error) and the FMU runs as the note says;
//! one that leaves no sound reading refuses the FMU with the same message.

use super::{Causality, ModelDescription, ScalarVariable, VarType, Variability};

/// One broken rule: the variable (when it concerns one), the rule, and how the FMU is read.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    pub variable: Option<String>,
    pub rule: String,
    /// Can the FMU run anyway (the reading is in `rule`)?
    pub clear: bool,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.variable {
            Some(v) => write!(f, "variable `{v}`: {}", self.rule),
            None => write!(f, "{}", self.rule),
        }
    }
}

fn variability_name(v: Variability) -> &'static str {
    v.name()
}

/// The causality/variability combinations of FMI 2.0's table that are not allowed, with the
/// table's reason and whether a sound reading exists.
fn combination(v: &ScalarVariable) -> Option<(&'static str, bool)> {
    use Causality::*;
    use Variability::*;
    match (v.causality, v.variability) {
        (Parameter | CalculatedParameter | Input, Constant) => Some((
            "constants are outputs or locals; read as a constant (it cannot be set)",
            v.causality != Input,
        )),
        (Parameter | CalculatedParameter, Discrete | Continuous) => Some((
            "parameters are fixed or tunable; read as a parameter (set before initialization only)",
            true,
        )),
        (Input, Fixed | Tunable) => Some((
            "an input is discrete or continuous (a fixed or tunable input is a parameter); it cannot be both connected and fixed",
            false,
        )),
        (Output, Fixed | Tunable) => Some((
            "an output is constant, discrete or continuous (a fixed or tunable output is a calculatedParameter); read as an output",
            true,
        )),
        (Independent, Constant | Fixed | Tunable | Discrete) => Some((
            "the independent variable is continuous; cosim does not use it",
            true,
        )),
        _ => None,
    }
}

/// FMI 2.0's table of the `initial` values allowed per causality and variability (the first one
/// is the default); empty: `initial` must not be given.
fn allowed_initial(v: &ScalarVariable) -> &'static [&'static str] {
    use Causality::*;
    use Variability::*;
    match (v.causality, v.variability) {
        (Output | Local, Constant) => &["exact"],
        (Parameter, Fixed | Tunable) => &["exact"],
        (CalculatedParameter, Fixed | Tunable) => &["calculated", "approx"],
        (Local, Fixed | Tunable) => &["calculated", "approx"],
        (Input, _) | (Independent, _) => &[],
        (Output | Local, Discrete | Continuous) => &["calculated", "exact", "approx"],
        // A combination the table does not allow is reported once, by `combination`.
        _ => &["exact", "approx", "calculated"],
    }
}

/// Every rule `md` breaks; `unlisted_outputs` are outputs ModelStructure/Outputs leaves out.
pub fn check(md: &ModelDescription, unlisted_outputs: &[usize]) -> Vec<Violation> {
    let mut found = Vec::new();
    let mut add = |v: &ScalarVariable, rule: String, clear: bool| {
        found.push(Violation {
            variable: Some(v.name.clone()),
            rule,
            clear,
        })
    };
    for v in &md.variables {
        let pair = format!(
            "causality=\"{}\" with variability=\"{}\"",
            v.causality.name(),
            variability_name(v.variability)
        );
        if v.var_type != VarType::Real && v.variability == Variability::Continuous {
            add(
                v,
                format!(
                    "{} variables are never continuous (FMI 2.0, 2.2.7); read as discrete",
                    v.var_type.name()
                ),
                true,
            );
        }
        if let Some((why, clear)) = combination(v) {
            add(
                v,
                format!("{pair} is not allowed (FMI 2.0, 2.2.7: {why})"),
                clear,
            );
        }
        let allowed = allowed_initial(v);
        let initial = v.initial.as_deref();
        if let Some(i) = initial {
            if !["exact", "approx", "calculated"].contains(&i) {
                add(
                    v,
                    format!("initial=\"{i}\" is not an FMI 2.0 initial value; ignored"),
                    true,
                );
            } else if !allowed.contains(&i) {
                let expected = if allowed.is_empty() {
                    "no initial attribute".to_string()
                } else {
                    format!("initial {}", allowed.join(" or "))
                };
                add(
                    v,
                    format!(
                        "initial=\"{i}\" is not allowed with {pair} (FMI 2.0 allows {expected}); ignored"
                    ),
                    true,
                );
            }
        }
        // `initial` as given where allowed, else the table's default.
        let effective = initial
            .filter(|i| allowed.contains(i))
            .or(allowed.first().copied());
        let needs_start = matches!(v.causality, Causality::Input | Causality::Parameter)
            || matches!(effective, Some("exact" | "approx"));
        match (&v.start, needs_start) {
            (None, true) if v.causality != Causality::Independent => add(
                v,
                format!(
                    "{pair}{} needs a start value (FMI 2.0, 2.2.7); the FMU's own value is used",
                    effective.map_or(String::new(), |i| format!(", initial=\"{i}\""))
                ),
                true,
            ),
            (Some(_), false) => add(
                v,
                format!(
                    "a start value is not allowed with {pair}{} (FMI 2.0, 2.2.7); it is not set",
                    effective.map_or(String::new(), |i| format!(", initial=\"{i}\""))
                ),
                true,
            ),
            _ => {}
        }
        if let Some(unit) = &v.unit
            && !unit.is_empty()
            && md.unit(unit).is_none()
        {
            add(
                v,
                format!("unit `{unit}` is not defined in UnitDefinitions; it is not converted"),
                true,
            );
        }
    }
    for &i in unlisted_outputs {
        add(
            &md.variables[i],
            "an output missing from ModelStructure/Outputs (every output must be listed); read as depending on every input".to_string(),
            true,
        );
    }
    let independent = md
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Independent)
        .count();
    if independent > 1 {
        found.push(Violation {
            variable: None,
            rule: format!("{independent} variables have causality=\"independent\"; at most one may (FMI 2.0, 2.2.7)"),
            clear: false,
        });
    }
    found
}
