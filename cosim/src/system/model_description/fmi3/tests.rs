//! FMI 3.0 model descriptions: every type read into its bus class, what is not exchanged listed
//! with its reason, aliases, ModelStructure by value reference, and one refusal per rule.

use super::super::types::{
    Causality, Clock, ClockTiming, Fmi3Type, FmiVersion, Interface, ModelDescription, VarType,
};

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

const CS: &str = r#"<CoSimulation modelIdentifier="M" fixedInternalStepSize="0.1" canGetAndSetFMUState="true" hasEventMode="true"/>"#;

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
    assert!(md.capabilities.has_event_mode);
    let class = |n: &str| {
        let v = &md.variables[md.index_of(n).unwrap()];
        (v.var_type, v.fmi3_type.unwrap())
    };
    assert_eq!(class("f32"), (VarType::Real, Fmi3Type::Float32));
    assert_eq!(class("x"), (VarType::Real, Fmi3Type::Float64));
    assert_eq!(class("i8"), (VarType::Integer, Fmi3Type::Int8));
    assert_eq!(class("u16"), (VarType::Integer, Fmi3Type::UInt16));
    assert_eq!(class("u32"), (VarType::Integer, Fmi3Type::UInt32));
    assert_eq!(class("i64"), (VarType::Integer, Fmi3Type::Int64));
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
    assert_eq!(
        class("bin"),
        (VarType::String, Fmi3Type::Binary),
        "Binary travels as hex text"
    );
    assert_eq!(
        md.variables[md.index_of("n").unwrap()].causality,
        Causality::StructuralParameter
    );
    assert!(why("unsized").contains("an array (Float64 [k])"));
    assert_eq!(md.not_exchanged.len(), 1);
    assert_eq!(
        md.array_sizes,
        [("n".to_string(), Some(2)), ("k".to_string(), None)]
    );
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
            priority: None,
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
    let e = md.unknown_variable("m", "unsized").to_string();
    assert!(
        e.contains("`m.unsized` (M) is an array")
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
fn string_binary_and_clocked_arrays_are_exchanged_element_by_element() {
    let md = parse(
        r#"<Clock name="tick" valueReference="1" causality="input" intervalVariability="fixed"/>
        <String name="names" valueReference="2" causality="input"><Dimension start="2"/><Start value="a"/><Start value="b c"/></String>
        <Binary name="blobs" valueReference="3" causality="input"><Dimension start="2"/><Start value="00ff"/><Start value=""/></Binary>
        <Float64 name="held" valueReference="4" causality="output" variability="discrete" clocks="1"><Dimension start="2"/></Float64>"#,
        r#"<Output valueReference="4"/>"#,
    )
    .unwrap();
    assert!(md.not_exchanged.is_empty(), "{:?}", md.not_exchanged);
    let start = |name: &str| {
        let v = &md.variables[md.index_of(name).unwrap()];
        (v.start.clone(), v.fmi3_type)
    };
    // One <Start value> per element: spaces are the value's, not separators.
    assert_eq!(
        start("names[2]"),
        (Some("b c".into()), Some(Fmi3Type::String))
    );
    assert_eq!(
        start("blobs[1]"),
        (Some("00ff".into()), Some(Fmi3Type::Binary))
    );
    assert_eq!(
        start("blobs[2]"),
        (Some(String::new()), Some(Fmi3Type::Binary))
    );
    let held = &md.variables[md.index_of("held[2]").unwrap()];
    assert_eq!(held.clocks, [1]);
}

#[test]
fn structural_parameters_given_a_value_resize_the_arrays_they_size() {
    let variables = r#"
        <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
        <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="2"/>
        <UInt64 name="m" valueReference="2" causality="structuralParameter" variability="tunable"/>
        <Float64 name="k" valueReference="3" causality="parameter" variability="fixed" start="1 2 3 4">
          <Dimension valueReference="1"/><Dimension start="2"/>
        </Float64>
        <Float64 name="y" valueReference="4" causality="output"><Dimension valueReference="2"/></Float64>"#;
    let structure = r#"<Output valueReference="4"/>"#;
    let text = xml(CS, "", variables, structure);
    let names = |md: &ModelDescription| -> Vec<String> {
        md.variables.iter().map(|v| v.name.clone()).collect()
    };
    // As written: k is [2, 2] with its start values; y, sized by m (no start), is not exchanged.
    let md = ModelDescription::parse(&text).unwrap();
    assert_eq!(
        names(&md),
        ["time", "n", "m", "k[1,1]", "k[1,2]", "k[2,1]", "k[2,2]"]
    );
    assert_eq!(
        md.variables[md.index_of("k[2,1]").unwrap()]
            .start
            .as_deref(),
        Some("3")
    );
    assert_eq!(
        md.array_sizes,
        [("n".to_string(), Some(2)), ("m".to_string(), None)]
    );
    assert!(
        md.not_exchanged
            .iter()
            .any(|(n, why)| n == "y" && why.contains("[m]"))
    );
    // n = 3 and m = 2: k is [3, 2] without start values (its four are for [2, 2]), y has two
    // elements and is listed as an output.
    let sizes = [("n".to_string(), 3), ("m".to_string(), 2)]
        .into_iter()
        .collect();
    let md = ModelDescription::parse_sized(&text, &sizes).unwrap();
    let k: Vec<String> = names(&md)
        .into_iter()
        .filter(|n| n.starts_with('k'))
        .collect();
    assert_eq!(
        k,
        ["k[1,1]", "k[1,2]", "k[2,1]", "k[2,2]", "k[3,1]", "k[3,2]"]
    );
    assert!(
        md.variables
            .iter()
            .filter(|v| v.name.starts_with('k'))
            .all(|v| v.start.is_none())
    );
    assert_eq!(md.array_elements.iter().filter(|e| e.array == 3).count(), 6);
    assert_eq!(md.outputs.len(), 2, "y[1], y[2]");
    assert_eq!(
        md.array_sizes,
        [("n".to_string(), Some(3)), ("m".to_string(), Some(2))]
    );
    // The start value's own size is no resize: the start values stay.
    let same = [("n".to_string(), 2)].into_iter().collect();
    let md = ModelDescription::parse_sized(&text, &same).unwrap();
    assert_eq!(
        md.variables[md.index_of("k[2,2]").unwrap()]
            .start
            .as_deref(),
        Some("4")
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
    // An array of states pairs with its array of derivatives element by element.
    let arrays = r#"
        <Float64 name="x" valueReference="1" causality="local"><Dimension start="2"/></Float64>
        <Float64 name="der(x)" valueReference="2" causality="local" derivative="1"><Dimension start="2"/></Float64>"#;
    let md = ModelDescription::parse(&xml(
        me,
        "",
        arrays,
        r#"<ContinuousStateDerivative valueReference="2"/>"#,
    ))
    .unwrap();
    let idx = |n: &str| md.index_of(n).unwrap();
    assert_eq!(
        md.states,
        [
            (idx("x[1]"), idx("der(x)[1]")),
            (idx("x[2]"), idx("der(x)[2]"))
        ]
    );
}

#[test]
fn what_has_no_sound_reading_is_refused_by_name() {
    let out = r#"<Float64 name="y" valueReference="1" causality="output"/>"#;
    let cases: [(&str, &str, &str); 12] = [
        (
            r#"<Float64 name="big" valueReference="1"><Dimension start="4294967296"/><Dimension start="4294967296"/></Float64>"#,
            "",
            "variable big: an array of dimensions [4294967296, 4294967296] has more elements than value references are left",
        ),
        (
            r#"<Float64 name="big" valueReference="1"><Dimension start="4294967295"/></Float64>"#,
            "",
            "variable big: an array of dimensions [4294967295] has more elements",
        ),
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
    // Scheduled Execution is the interface where it is the only one, and chosen by name.
    let scheduled = xml(r#"<ScheduledExecution modelIdentifier="S"/>"#, "", "", "");
    let md = ModelDescription::parse(&scheduled).unwrap();
    assert_eq!(
        (md.interface, md.model_identifier.as_str()),
        (Interface::ScheduledExecution, "S")
    );
    let mut both = ModelDescription::parse(&xml(
        &format!(r#"{CS}<ScheduledExecution modelIdentifier="S"/>"#),
        "",
        "",
        "",
    ))
    .unwrap();
    assert_eq!(both.interface, Interface::CoSimulation);
    both.select(Interface::ScheduledExecution).unwrap();
    assert_eq!(both.model_identifier, "S");
    let none = xml("", "", "", "");
    let e = format!("{:#}", ModelDescription::parse(&none).unwrap_err());
    assert!(
        e.contains("no <CoSimulation>, <ModelExchange> or <ScheduledExecution>"),
        "{e}"
    );
    let four = xml(CS, "", "", "").replace(r#"fmiVersion="3.0""#, r#"fmiVersion="4.0""#);
    let e = format!("{:#}", ModelDescription::parse(&four).unwrap_err());
    assert!(
        e.contains("cosim reads FMI 2.0 and 3.0") && e.contains("4.0"),
        "{e}"
    );
}

/// The rules of FMI 3.0's variable tables, as for FMI 2.0: each clear violation a warning naming
/// the variable, the rule and its section; an array or an alias checked once, under its own
/// variable's name.
#[test]
fn the_variable_tables_are_checked_as_fmpy_validate_checks_them() {
    let time = r#"<Float64 name="time" valueReference="0" causality="independent"/>"#;
    let violations = |variables: &str, structure: &str| -> Vec<String> {
        parse(&format!("{time}{variables}"), structure)
            .unwrap()
            .violations
            .iter()
            .map(|v| v.to_string())
            .collect()
    };
    // What a well-formed description says raises nothing: an input with initial="exact" (FMI 3.0
    // gives inputs that initial), an array input with its start values, an alias; and the
    // standard's defaults where attributes are left out (2.4.7.4): a parameter without
    // variability is fixed, an Int32 output discrete, a Float64 local continuous.
    assert_eq!(
        violations(
            r#"<Float64 name="u" valueReference="1" causality="input" initial="exact" start="1">
                 <Alias name="u_alias"/></Float64>
               <Float64 name="A" valueReference="2" causality="input" start="1 2 3">
                 <Dimension start="3"/></Float64>
               <Float64 name="p" valueReference="3" causality="parameter" start="2"/>
               <Int32 name="count" valueReference="4" causality="output"/>
               <Float64 name="w" valueReference="5"/>"#,
            r#"<Output valueReference="4"/>"#
        ),
        Vec::<String>::new()
    );
    let found = violations(
        r#"<Int32 name="n" valueReference="1" causality="output" variability="continuous"/>
           <Float64 name="u" valueReference="2" causality="input">
             <Alias name="u_alias"/></Float64>
           <Float64 name="B" valueReference="3" causality="input"><Dimension start="2"/></Float64>
           <Float64 name="k" valueReference="4" causality="parameter" variability="continuous" start="1"/>
           <Float64 name="y" valueReference="5" causality="output" initial="calculated" start="2"/>
           <Float64 name="l" valueReference="6" causality="local" unit="furlong"/>
           <UInt64 name="s" valueReference="7" causality="structuralParameter" variability="discrete" start="1"/>
           <UInt64 name="z" valueReference="8" causality="structuralParameter" variability="fixed"/>"#,
        r#"<Output valueReference="1"/><Output valueReference="5"/>"#,
    );
    let expected = [
        "variable `n`: Int32 variables are never continuous (FMI 3.0, 2.4.7); read as discrete",
        "variable `u`: causality=\"input\" with variability=\"continuous\", initial=\"exact\" needs a start value (FMI 3.0, 2.4.7)",
        "variable `B`: causality=\"input\" with variability=\"continuous\", initial=\"exact\" needs a start value",
        "variable `k`: causality=\"parameter\" with variability=\"continuous\" is not allowed (FMI 3.0, 2.4.7: parameters are fixed or tunable",
        "variable `y`: a start value is not allowed with causality=\"output\" with variability=\"continuous\", initial=\"calculated\" (FMI 3.0, 2.4.7)",
        "variable `l`: unit `furlong` is not defined in UnitDefinitions",
        "variable `s`: causality=\"structuralParameter\" with variability=\"discrete\" is not allowed (FMI 3.0, 2.4.7: structural parameters are fixed or tunable",
        "variable `z`: causality=\"structuralParameter\" with variability=\"fixed\", initial=\"exact\" needs a start value",
    ];
    for e in expected {
        assert_eq!(
            found.iter().filter(|f| f.starts_with(e)).count(),
            1,
            "{e}\nin {found:#?}"
        );
    }
    assert_eq!(found.len(), expected.len(), "{found:#?}");
    // FMI 3.0 asks for exactly one independent variable: none is a warning, two are refused.
    let none = parse(
        r#"<Float64 name="y" valueReference="1" causality="output"/>"#,
        "",
    )
    .unwrap();
    assert!(
        none.violations.iter().any(|v| v.to_string().starts_with(
            "no variable has causality=\"independent\"; FMI 3.0 requires exactly one"
        )),
        "{:#?}",
        none.violations
    );
    let two = refused(
        &format!(r#"{time}<Float64 name="t2" valueReference="1" causality="independent"/>"#),
        "",
    );
    assert!(
        two.contains("breaks FMI 3.0 rules and cannot be read soundly")
            && two.contains(
                "2 variables have causality=\"independent\"; at most one may (FMI 3.0, 2.4.7)"
            ),
        "{two}"
    );
}
