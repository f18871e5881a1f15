//! FMI 3.0 model descriptions: every type read into its bus class, what is not exchanged listed
//! with its reason, aliases, ModelStructure by value reference, and one refusal per rule.

use super::super::{Causality, FmiVersion, Interface, ModelDescription, VarType};
use super::{Clock, ClockTiming, Fmi3Type};

fn xml(interfaces: &str, types: &str, variables: &str, structure: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{{tok}}">
  {interfaces}
  <UnitDefinitions><Unit name="m"><BaseUnit m="1"/></Unit></UnitDefinitions>
  <TypeDefinitions>{types}</TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.5"/>
  <ModelVariables>{variables}</ModelVariables>
  <ModelStructure>{structure}</ModelStructure>
</fmiModelDescription>"#
    )
}

const CS: &str = r#"<CoSimulation modelIdentifier="M" fixedInternalStepSize="0.1" canGetAndSetFMUState="true"/>"#;

fn parse(variables: &str, structure: &str) -> anyhow::Result<ModelDescription> {
    ModelDescription::parse(&xml(CS, "", variables, structure))
}

fn refused(variables: &str, structure: &str) -> String {
    format!("{:#}", parse(variables, structure).unwrap_err())
}

#[test]
fn every_type_travels_in_the_class_that_holds_it_or_is_listed_with_the_reason() {
    let types = r#"<Float64Type name="Length" unit="m" nominal="2"/>
        <EnumerationType name="Option"><Item name="a" value="1"/><Item name="b" value="2"/></EnumerationType>"#;
    let variables = r#"
        <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
        <Float32 name="f32" valueReference="1" causality="input" start="0.5"/>
        <Float64 name="x" valueReference="2" causality="output" declaredType="Length">
          <Alias name="x_ft" displayUnit="ft"/>
        </Float64>
        <Int8 name="i8" valueReference="3" causality="input" start="-1"/>
        <UInt16 name="u16" valueReference="4" causality="output"/>
        <Int32 name="i32" valueReference="5" causality="parameter" variability="fixed" start="7"/>
        <UInt32 name="u32" valueReference="6" causality="output"/>
        <Int64 name="i64" valueReference="7" causality="output"/>
        <Boolean name="b" valueReference="8" causality="input" start="true"/>
        <String name="s" valueReference="9" causality="input"><Start value="hello"/></String>
        <Binary name="bin" valueReference="10" causality="output"/>
        <Enumeration name="e" valueReference="11" causality="input" declaredType="Option" start="2"/>
        <Clock name="tick" valueReference="12" causality="input" intervalVariability="constant" intervalDecimal="1"/>
        <Float64 name="clocked" valueReference="13" causality="output" clocks="12"/>
        <UInt64 name="n" valueReference="14" causality="structuralParameter" variability="fixed" start="2"/>
        <Float64 name="arr" valueReference="15" causality="output"><Dimension valueReference="14"/><Dimension start="3"/></Float64>
        <UInt64 name="k" valueReference="16" causality="structuralParameter" variability="fixed"/>
        <Float64 name="unsized" valueReference="17" causality="output"><Dimension valueReference="16"/></Float64>"#;
    let structure = r#"<Output valueReference="2" dependencies="1 3"/><Output valueReference="4" dependencies=""/>
        <Output valueReference="6"/><Output valueReference="15"/>"#;
    let md = ModelDescription::parse(&xml(CS, types, variables, structure)).unwrap();
    assert_eq!(md.fmi_version, FmiVersion::V3);
    assert_eq!(md.guid, "{tok}");
    assert_eq!(md.interface, Interface::CoSimulation);
    assert!(md.capabilities.can_get_and_set_state);
    assert_eq!(md.capabilities.fixed_internal_step_size, Some(0.1));
    let class = |n: &str| {
        let v = &md.variables[md.index_of(n).unwrap()];
        (v.var_type, v.fmi3_type.unwrap())
    };
    assert_eq!(class("f32"), (VarType::Real, Fmi3Type::Float32));
    assert_eq!(class("x"), (VarType::Real, Fmi3Type::Float64));
    assert_eq!(class("i8"), (VarType::Integer, Fmi3Type::Int8));
    assert_eq!(class("u16"), (VarType::Integer, Fmi3Type::UInt16));
    assert_eq!(class("b"), (VarType::Boolean, Fmi3Type::Boolean));
    assert_eq!(class("s"), (VarType::String, Fmi3Type::String));
    assert_eq!(class("e"), (VarType::Enumeration, Fmi3Type::Enumeration));
    let x = &md.variables[md.index_of("x").unwrap()];
    assert_eq!((x.unit.as_deref(), x.nominal), (Some("m"), Some(2.0)));
    let alias = &md.variables[md.index_of("x_ft").unwrap()];
    assert_eq!(
        (alias.value_reference, alias.causality),
        (2, Causality::Output)
    );
    assert_eq!(
        md.variables[md.index_of("s").unwrap()].start.as_deref(),
        Some("hello")
    );
    assert_eq!(
        md.variables[md.index_of("i32").unwrap()].causality,
        Causality::Parameter
    );
    let why = |n: &str| {
        md.not_exchanged
            .iter()
            .find(|(v, _)| v == n)
            .map(|(_, w)| w.clone())
            .unwrap_or_else(|| panic!("{n} is not listed"))
    };
    assert!(why("u32").contains("UInt32"));
    assert!(why("i64").contains("Int64"));
    assert_eq!(
        class("bin"),
        (VarType::String, Fmi3Type::Binary),
        "Binary travels as hex text"
    );
    assert!(why("n").contains("structural parameter"));
    assert!(why("unsized").contains("an array (Float64 [k])"));
    assert_eq!(md.not_exchanged.len(), 5);
    // The array [n, 3], n's start being 2: six elements, row-major, 1-based, value references of
    // their own past every real one, each an output.
    let names: Vec<&str> = md
        .variables
        .iter()
        .filter(|v| v.name.starts_with("arr["))
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(
        names,
        [
            "arr[1,1]", "arr[1,2]", "arr[1,3]", "arr[2,1]", "arr[2,2]", "arr[2,3]"
        ]
    );
    let e = md.array_elements[4];
    assert_eq!((e.array, e.index, e.len), (15, 4, 6));
    assert_eq!(
        md.variables[md.index_of("arr[2,2]").unwrap()].value_reference,
        e.value_reference
    );
    assert!(md.array_elements.iter().all(|e| e.value_reference > 15));
    assert!(
        md.outputs
            .iter()
            .any(|(o, _)| md.variables[*o].name == "arr[2,3]")
    );
    // Clocks are listed apart; a clocked variable names its clocks.
    assert_eq!(
        md.clocks,
        [Clock {
            name: "tick".into(),
            value_reference: 12,
            causality: Causality::Input,
            timing: ClockTiming::Constant {
                interval: 1.0,
                shift: 0.0
            },
        }]
    );
    assert_eq!(md.variables[md.index_of("clocked").unwrap()].clocks, [12]);
    let e = md.unknown_variable("m", "tick").to_string();
    assert!(
        e.contains("is a clock (periodic, interval 1 s, shift 0 s)"),
        "{e}"
    );
    // Co-Simulation without Event Mode cannot activate it: the clocked variable is set aside.
    let mut cs = md.clone();
    cs.set_clocked_aside("no Event Mode");
    assert!(cs.index_of("clocked").is_none());
    assert_eq!(cs.variables.len(), md.variables.len() - 1);
    assert!(
        cs.unknown_variable("m", "clocked")
            .to_string()
            .contains("clocked; no Event Mode")
    );
    let idx = |n: &str| cs.index_of(n).unwrap();
    assert_eq!(cs.dependencies_of(idx("x")), [idx("f32"), idx("i8")]);
    // Dependencies by value reference, as indices of the exchanged inputs; unlisted outputs
    // (the alias here) depend on every input.
    let idx = |n: &str| md.index_of(n).unwrap();
    assert_eq!(md.dependencies_of(idx("x")), [idx("f32"), idx("i8")]);
    assert!(md.dependencies_of(idx("u16")).is_empty());
    assert_eq!(md.dependencies_of(idx("x_ft")).len(), 5, "f32, i8, b, s, e");
    assert_eq!(md.dependencies_of(idx("arr[1,1]")).len(), 5);
    let e = md.unknown_variable("m", "i64").to_string();
    assert!(
        e.contains("`m.i64` (M) is type Int64")
            && e.contains("cannot be connected, set or recorded"),
        "{e}"
    );
    assert!(
        md.unknown_variable("m", "nope")
            .to_string()
            .contains("unknown variable `m.nope`")
    );
}

#[test]
fn model_exchange_states_come_from_continuous_state_derivatives() {
    let variables = r#"
        <Float64 name="h" valueReference="1" causality="output" start="1"/>
        <Float64 name="der(h)" valueReference="2" derivative="1"/>
        <Float64 name="v" valueReference="3" causality="output" start="0"/>
        <Float64 name="der(v)" valueReference="4" derivative="3"/>"#;
    let structure = r#"<Output valueReference="1"/><Output valueReference="3"/>
        <ContinuousStateDerivative valueReference="2"/><ContinuousStateDerivative valueReference="4"/>
        <EventIndicator valueReference="1"/>"#;
    let me = r#"<ModelExchange modelIdentifier="M"/>"#;
    let md = ModelDescription::parse(&xml(me, "", variables, structure)).unwrap();
    assert_eq!(md.interface, Interface::ModelExchange);
    let idx = |n: &str| md.index_of(n).unwrap();
    assert_eq!(
        md.states,
        [(idx("h"), idx("der(h)")), (idx("v"), idx("der(v)"))]
    );
    assert_eq!(md.number_of_event_indicators, 1);
}

#[test]
fn what_has_no_sound_reading_is_refused_by_name() {
    let out = r#"<Float64 name="y" valueReference="1" causality="output"/>"#;
    let cases: [(&str, &str, &str); 10] = [
        (
            r#"<Float128 name="q" valueReference="1"/>"#,
            "",
            "<Float128> is not an FMI 3.0 variable type",
        ),
        (
            r#"<Float64 name="q"/>"#,
            "",
            "variable q has no valueReference",
        ),
        (
            r#"<Float64 name="a" valueReference="1"/><Int32 name="b" valueReference="1"/>"#,
            "",
            "valueReference=\"1\" is also a's",
        ),
        (
            r#"<Float64 name="a" valueReference="1" causality="sideways"/>"#,
            "",
            "causality=\"sideways\"",
        ),
        (
            r#"<Enumeration name="e" valueReference="1"/>"#,
            "",
            "<Enumeration> has no declaredType",
        ),
        (
            r#"<Float64 name="d" valueReference="1" derivative="9"/>"#,
            "",
            "derivative=\"9\" is no variable's",
        ),
        (
            out,
            r#"<Output valueReference="7"/>"#,
            "Output: valueReference=\"7\" names no variable",
        ),
        (
            out,
            r#"<Output valueReference="1" dependencies="1 8"/>"#,
            "`8` names no variable",
        ),
        (
            out,
            r#"<ContinuousStateDerivative valueReference="1"/>"#,
            "which has no derivative attribute",
        ),
        (
            r#"<Float64 name="a" valueReference="1"><Alias name="a"/></Float64>"#,
            "",
            "two variables (or aliases) are named a",
        ),
    ];
    for (variables, structure, expected) in cases {
        let e = refused(variables, structure);
        assert!(e.contains(expected), "{variables} {structure}: {e}");
    }
    let clock_cases = [
        (
            r#"<Clock name="c" valueReference="1" causality="input"/>"#,
            "intervalVariability=\"\" is not one of",
        ),
        (
            r#"<Clock name="c" valueReference="1" causality="input" intervalVariability="constant"/>"#,
            "a constant clock needs intervalDecimal",
        ),
        (
            r#"<Clock name="c" valueReference="1" causality="input" intervalVariability="constant" intervalDecimal="0"/>"#,
            "is not a positive interval",
        ),
        (
            r#"<Clock name="c" valueReference="1" causality="parameter" intervalVariability="fixed"/>"#,
            "causality=\"parameter\" is not a clock's",
        ),
        (
            r#"<Float64 name="y" valueReference="2" clocks="5"/>"#,
            "`5` is no Clock's valueReference",
        ),
    ];
    for (variables, expected) in clock_cases {
        let e = refused(variables, "");
        assert!(e.contains(expected), "{variables}: {e}");
    }
    let dimensionless = r#"<Float64 name="a" valueReference="1"><Dimension/></Float64>"#;
    assert!(refused(dimensionless, "").contains("neither start nor valueReference"));
    let no_token = xml(CS, "", "", "").replace(r#"instantiationToken="{tok}""#, "");
    let e = format!("{:#}", ModelDescription::parse(&no_token).unwrap_err());
    assert!(e.contains("no instantiationToken"), "{e}");
    let scheduled = xml(r#"<ScheduledExecution modelIdentifier="M"/>"#, "", "", "");
    let e = format!("{:#}", ModelDescription::parse(&scheduled).unwrap_err());
    assert!(e.contains("Scheduled Execution only"), "{e}");
    let four = xml(CS, "", "", "").replace(r#"fmiVersion="3.0""#, r#"fmiVersion="4.0""#);
    let e = format!("{:#}", ModelDescription::parse(&four).unwrap_err());
    assert!(
        e.contains("cosim reads FMI 2.0 and 3.0") && e.contains("4.0"),
        "{e}"
    );
}
