//! The rules FMI 2.0 states for a model description (section 2.2.7, the causality/variability
//! table and the `initial` table; the checks `fmpy validate` makes), checked on load; FMI 3.0
//! keeps the same tables (section 2.4.7) and asks for exactly one independent variable, which
//! `fmpy validate` checks too. A violation whose meaning is clear is a warning (`--strict`: an
//! error) and the FMU runs as the note says; one that leaves no sound reading refuses the FMU
//! with the same message.

use super::types::{
    Causality, FmiVersion, ModelDescription, ScalarVariable, VarType, Variability, Violation,
};
use std::collections::{HashMap, HashSet};

fn variability_name(v: Variability) -> &'static str {
    v.name()
}

/// The causality/variability combinations of FMI 2.0's table that are not allowed, with the
/// table's reason and whether a sound reading exists.
fn combination(v: &ScalarVariable) -> Option<(&'static str, bool)> {
    use Causality::*;
    use Variability::*;
    match (v.causality, v.stated_variability) {
        (Parameter | CalculatedParameter | Input, Constant) => Some((
            "constants are outputs or locals; read as a constant (it cannot be set)",
            v.causality != Input,
        )),
        (StructuralParameter, Constant | Discrete | Continuous) => Some((
            "structural parameters are fixed or tunable; read as a structural parameter (set in Configuration Mode only)",
            true,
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

/// The table of the `initial` values allowed per causality and variability (the first one is the
/// default); empty: `initial` must not be given. FMI 3.0 gives inputs `initial="exact"`.
fn allowed_initial(v: &ScalarVariable, version: FmiVersion) -> &'static [&'static str] {
    use Causality::*;
    use Variability::*;
    match (v.causality, v.stated_variability) {
        (Input, _) if version == FmiVersion::V3 => &["exact"],
        (Output | Local, Constant) => &["exact"],
        (Parameter | StructuralParameter, Fixed | Tunable) => &["exact"],
        (CalculatedParameter, Fixed | Tunable) => &["calculated", "approx"],
        (Local, Fixed | Tunable) => &["calculated", "approx"],
        (Input, _) | (Independent, _) => &[],
        (Output | Local, Discrete | Continuous) => &["calculated", "exact", "approx"],
        // A combination the table does not allow is reported once, by `combination`.
        _ => &["exact", "approx", "calculated"],
    }
}

/// The section a rule is in, for messages: `FMI 2.0, 2.2.7` or `FMI 3.0, 2.4.7`.
fn section(md: &ModelDescription) -> String {
    let number = match md.fmi_version {
        FmiVersion::V2 => "2.2.7",
        FmiVersion::V3 => "2.4.7",
    };
    format!("{}, {number}", md.fmi_version.name())
}

/// The variables the rules are checked on, each with the name a message gives it: every one in
/// FMI 2.0 (its aliases declare their own attributes); in FMI 3.0 an `<Alias>` and the elements
/// of an array but the first share their variable's declaration, which is checked once, under
/// the array's name.
fn declarations(md: &ModelDescription) -> Vec<(usize, String)> {
    if md.fmi_version == FmiVersion::V2 {
        return md
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| (i, v.name.clone()))
            .collect();
    }
    let arrays: HashMap<u32, u32> = md
        .array_elements
        .iter()
        .map(|e| (e.value_reference, e.array))
        .collect();
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for (i, v) in md.variables.iter().enumerate() {
        let element = arrays.get(&v.value_reference);
        let declared = element.copied().unwrap_or(v.value_reference);
        if !seen.insert(declared) {
            continue;
        }
        let name = match element {
            Some(_) => v.name.split('[').next().unwrap_or(&v.name).to_string(),
            None => v.name.clone(),
        };
        out.push((i, name));
    }
    out
}

/// Every rule `md` breaks; `unlisted_outputs` are outputs ModelStructure/Outputs leaves out.
pub fn check(md: &ModelDescription, unlisted_outputs: &[usize]) -> Vec<Violation> {
    let version = md.fmi_version.name();
    let section = section(md);
    let mut found = Vec::new();
    let mut add = |name: &str, rule: String, clear: bool| {
        found.push(Violation {
            variable: Some(name.to_string()),
            rule,
            clear,
        })
    };
    let declared = declarations(md);
    for (i, name) in &declared {
        let (v, name) = (&md.variables[*i], name.as_str());
        let pair = format!(
            "causality=\"{}\" with variability=\"{}\"",
            v.causality.name(),
            variability_name(v.stated_variability)
        );
        if v.var_type != VarType::Real && v.stated_variability == Variability::Continuous {
            let default = match md.fmi_version {
                FmiVersion::V2 => {
                    " (continuous is FMI 2.0's default where no variability is given)"
                }
                FmiVersion::V3 => "",
            };
            add(
                name,
                format!(
                    "{} variables are never continuous ({section}); read as discrete{default}",
                    v.fmi3_type.map_or(v.var_type.name(), |t| t.name())
                ),
                true,
            );
        }
        if let Some((why, clear)) = combination(v) {
            add(
                name,
                format!("{pair} is not allowed ({section}: {why})"),
                clear,
            );
        }
        let allowed = allowed_initial(v, md.fmi_version);
        let initial = v.initial.as_deref();
        if let Some(i) = initial {
            if !["exact", "approx", "calculated"].contains(&i) {
                add(
                    name,
                    format!("initial=\"{i}\" is not an {version} initial value; ignored"),
                    true,
                );
            } else if !allowed.contains(&i) {
                let expected = if allowed.is_empty() {
                    "no initial attribute".to_string()
                } else {
                    format!("initial {}", allowed.join(" or "))
                };
                add(
                    name,
                    format!(
                        "initial=\"{i}\" is not allowed with {pair} ({version} allows {expected}); ignored"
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
                name,
                format!(
                    "{pair}{} needs a start value ({section}); the FMU's own value is used",
                    effective.map_or(String::new(), |i| format!(", initial=\"{i}\""))
                ),
                true,
            ),
            (Some(_), false) => add(
                name,
                format!(
                    "a start value is not allowed with {pair}{} ({section}); it is not set",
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
                name,
                format!("unit `{unit}` is not defined in UnitDefinitions; it is not converted"),
                true,
            );
        }
    }
    for (_, name) in declared
        .iter()
        .filter(|(i, _)| unlisted_outputs.contains(i))
    {
        add(
            name,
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
            rule: format!(
                "{independent} variables have causality=\"independent\"; at most one may ({section})"
            ),
            clear: false,
        });
    }
    if independent == 0 && md.fmi_version == FmiVersion::V3 {
        found.push(Violation {
            variable: None,
            rule: format!(
                "no variable has causality=\"independent\"; FMI 3.0 requires exactly one ({section}); cosim does not use it"
            ),
            clear: true,
        });
    }
    found
}

/// The standard's rules checked (`unlisted_outputs`: outputs ModelStructure leaves out): the
/// clear violations kept in `violations`, refused where one leaves no sound reading.
pub(super) fn checked(
    mut md: ModelDescription,
    unlisted_outputs: &[usize],
) -> anyhow::Result<ModelDescription> {
    let (clear, unclear): (Vec<_>, Vec<_>) = check(&md, unlisted_outputs)
        .into_iter()
        .partition(|v| v.clear);
    if !unclear.is_empty() {
        let list: Vec<String> = unclear.iter().map(|v| v.to_string()).collect();
        anyhow::bail!(
            "the model description breaks {} rules and cannot be read soundly:\n  {}",
            md.fmi_version.name(),
            list.join("\n  ")
        );
    }
    md.violations = clear;
    Ok(md)
}
