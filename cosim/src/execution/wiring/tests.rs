//! The start values checked against the sizes a description was read at: a structural parameter
//! that sizes arrays cannot change after loading, and an array without start values is given
//! whole or not at all.

use super::check_starts;
use crate::system::Value;
use crate::system::model_description::ModelDescription;
use std::collections::HashMap;

const RESIZABLE: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="3.0" modelName="R" instantiationToken="{r}">
  <CoSimulation modelIdentifier="R"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="2"/>
    <Float64 name="k" valueReference="2" causality="parameter" variability="fixed" start="1 2">
      <Dimension valueReference="1"/></Float64>
    <Float64 name="u" valueReference="3" causality="input" start="0 0"><Dimension valueReference="1"/></Float64>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;

fn sized(n: u64) -> ModelDescription {
    let sizes: HashMap<String, u64> = [("n".to_string(), n)].into_iter().collect();
    ModelDescription::parse_sized(RESIZABLE, &sizes).unwrap()
}

fn check(
    md: &ModelDescription,
    starts: &[(&str, Value)],
    connected: &[&str],
) -> Result<(), String> {
    let index = |name: &str| md.index_of(name).unwrap();
    let starts: Vec<(usize, Value)> = starts.iter().map(|(n, v)| (index(n), v.clone())).collect();
    let connected: Vec<(usize, u32)> = connected
        .iter()
        .map(|n| (0, md.variables[index(n)].value_reference))
        .collect();
    check_starts(&[("r", md)], &[starts], &connected).map_err(|e| e.to_string())
}

#[test]
fn a_resized_array_is_given_whole_or_not_at_all() {
    let md = sized(3);
    let k = |i: usize| (["k[1]", "k[2]", "k[3]"][i - 1], Value::Real(i as f64));
    assert_eq!(check(&md, &[], &[]), Ok(()));
    assert_eq!(check(&md, &[k(1), k(2), k(3)], &[]), Ok(()));
    let partial = check(&md, &[k(2)], &[]).unwrap_err();
    assert!(
        partial.starts_with("r.k[2] is set or connected, but the array k has no start values"),
        "{partial}"
    );
    assert_eq!(check(&md, &[], &["u[1]", "u[2]", "u[3]"]), Ok(()));
    let connected = check(&md, &[], &["u[2]"]).unwrap_err();
    assert!(
        connected.starts_with("r.u[2] is set or connected"),
        "{connected}"
    );
    // Set and connected together make the whole array.
    assert_eq!(
        check(&md, &[("u[1]", Value::Real(1.0))], &["u[2]", "u[3]"]),
        Ok(())
    );
    // At the start value's size the start values stand in for the elements not given.
    assert_eq!(check(&sized(2), &[k(2)], &["u[1]"]), Ok(()));
}

#[test]
fn a_structural_parameter_that_sizes_arrays_keeps_its_size_once_loaded() {
    let md = sized(3);
    assert_eq!(check(&md, &[("n", Value::Integer(3))], &[]), Ok(()));
    let changed = check(&md, &[("n", Value::Integer(4))], &[]).unwrap_err();
    assert!(
        changed.starts_with("r.n = 4: its arrays were sized at n = 3 when the system was loaded"),
        "{changed}"
    );
}

#[test]
fn a_set_sizes_the_arrays_of_the_component_a_run_sets_it_on() {
    // Components `a` and `a.b`: `--set a.b.n=3` is `a.b`'s n (the longest name that fits, as
    // `split_name` decides when it sets the value), not a variable `b.n` of `a`.
    let mut system = crate::system::SystemStructure::new("S");
    system.component("a", "R.fmu").component("a.b", "R.fmu");
    let set: Vec<crate::execution::Override> = vec!["a.b.n=3".parse().unwrap()];
    let md = sized(2);
    let for_a = super::resized_by(&system, &set, "a", &md).unwrap();
    let for_ab = super::resized_by(&system, &set, "a.b", &md).unwrap();
    assert!(for_a.is_empty(), "{for_a:?}");
    assert_eq!(for_ab.get("n"), Some(&3));
    let names = ["a", "a.b", "ab"];
    assert_eq!(super::owner(names.into_iter(), "a.b.n"), Some((1, "n")));
    assert_eq!(super::owner(names.into_iter(), "ab.x"), Some((2, "x")));
    assert_eq!(super::owner(names.into_iter(), "abc.x"), None);
}
