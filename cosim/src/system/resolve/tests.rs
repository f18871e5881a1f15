//! Resolution on synthetic model descriptions: direction from causality (not from start/end),
//! chains and fan-out through system connectors, precedence of levels, coercion, refusals.

use super::*;
use crate::system::ssp::parse;
use std::path::Path;

fn md(name: &str) -> ModelDescription {
    ModelDescription::parse(&format!(
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{name}" guid="g-{name}">
          <CoSimulation modelIdentifier="{name}"/>
          <UnitDefinitions><Unit name="m"><BaseUnit m="1"/></Unit><Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit></UnitDefinitions>
          <ModelVariables>
            <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0" unit="mm"/></ScalarVariable>
            <ScalarVariable name="y" valueReference="1" causality="output"><Real unit="m"/></ScalarVariable>
            <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed"><Real start="1"/></ScalarVariable>
            <ScalarVariable name="n" valueReference="0" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>
            <ScalarVariable name="c" valueReference="3" causality="output" variability="constant"><Real start="7"/></ScalarVariable>
          </ModelVariables>
          <ModelStructure><Outputs><Unknown index="2" dependencies=""/><Unknown index="5" dependencies=""/></Outputs></ModelStructure>
        </fmiModelDescription>"#
    ))
    .unwrap()
}

const NS: &str = r#"xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues""#;

fn system(body: &str) -> SystemStructure {
    parse(
        &format!(r#"<ssd:SystemStructureDescription {NS} version="1.0" name="S">{body}</ssd:SystemStructureDescription>"#),
        Path::new("/b"),
        None,
    )
    .unwrap()
}

fn resolve_two(body: &str) -> Result<Resolved> {
    let s = system(body);
    let (a, b) = (md("A"), md("B"));
    let mds: Vec<&ModelDescription> = s
        .components
        .iter()
        .map(|c| if c.name.ends_with('a') { &a } else { &b })
        .collect();
    resolve(&s, &mds)
}

#[test]
fn direction_comes_from_causality_and_units_convert() {
    // Written end-to-start: the output is at the end.
    let r = resolve_two(
        r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"/><ssd:Component name="b" source="B.fmu"/></ssd:Elements>
        <ssd:Connections><ssd:Connection startElement="b" startConnector="u" endElement="a" endConnector="y"/></ssd:Connections></ssd:System>"#,
    )
    .unwrap();
    assert_eq!(r.connections.len(), 1);
    assert_eq!(r.connections[0].label(), "a.y -> b.u");
    // m into mm.
    assert_eq!(r.connections[0].unit_conversion.unwrap().apply(1.5), 1500.0);
}

#[test]
fn chains_through_system_connectors_fan_out() {
    let r = resolve_two(
        r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"/>
          <ssd:System name="sub"><ssd:Connectors><ssd:Connector name="in" kind="input"/></ssd:Connectors>
            <ssd:Elements><ssd:Component name="b" source="B.fmu"/><ssd:Component name="bb" source="B.fmu"/></ssd:Elements>
            <ssd:Connections><ssd:Connection startConnector="in" endElement="b" endConnector="u"/><ssd:Connection startConnector="in" endElement="bb" endConnector="u"/></ssd:Connections>
          </ssd:System></ssd:Elements>
        <ssd:Connections><ssd:Connection startElement="a" startConnector="y" endElement="sub" endConnector="in"/></ssd:Connections></ssd:System>"#,
    )
    .unwrap();
    let labels: Vec<String> = r.connections.iter().map(|c| c.label()).collect();
    assert_eq!(labels, ["a.y -> sub.b.u", "a.y -> sub.bb.u"]);
}

#[test]
fn refusals_name_both_ends() {
    let e = |body: &str| format!("{:#}", resolve_two(body).unwrap_err());
    let two = r#"<ssd:Elements><ssd:Component name="a" source="A.fmu"/><ssd:Component name="b" source="B.fmu"/></ssd:Elements>"#;
    let conn = |x: &str| {
        format!(r#"<ssd:System name="S">{two}<ssd:Connections>{x}</ssd:Connections></ssd:System>"#)
    };
    assert!(e(&conn(r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="y"/>"#)).contains("both ends are outputs"));
    assert!(e(&conn(r#"<ssd:Connection startElement="a" startConnector="u" endElement="b" endConnector="u"/>"#)).contains("neither end is an output"));
    assert!(e(&conn(r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/><ssd:Connection startElement="b" startConnector="c" endElement="b" endConnector="u"/>"#)).contains("b.u has more than one source: a.y, b.c"));
    assert!(e(&conn(r#"<ssd:Connection startElement="a" startConnector="nope" endElement="b" endConnector="u"/>"#)).contains("unknown variable `a.nope` (A has: c, k, n, u, y)"));
    assert!(e(&conn(r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="n"/>"#)).contains("an output feeding a parameter"));
}

#[test]
fn start_values_follow_levels_and_types() {
    let r = resolve_two(
        r#"<ssd:System name="S">
          <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="r"><ssv:Parameters>
            <ssv:Parameter name="a.k"><ssv:Real value="-200"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
          <ssd:Elements><ssd:Component name="a" source="A.fmu"><ssd:ParameterBindings>
            <ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
              <ssv:Parameter name="k"><ssv:Real value="10"/></ssv:Parameter>
              <ssv:Parameter name="n"><ssv:Real value="4"/></ssv:Parameter>
              <ssv:Parameter name="u"><ssv:Integer value="2"/></ssv:Parameter>
            </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>
            <ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="q"><ssv:Parameters>
              <ssv:Parameter name="n"><ssv:Integer value="5"/></ssv:Parameter>
            </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>
          </ssd:ParameterBindings></ssd:Component></ssd:Elements></ssd:System>"#,
    )
    .unwrap();
    let got: Vec<(String, Value)> = r
        .starts
        .iter()
        .map(|s| (s.variable.clone(), s.value.clone()))
        .collect();
    assert_eq!(
        got,
        [
            ("u".to_string(), Value::Real(2.0)),
            ("n".to_string(), Value::Integer(5)),
            ("k".to_string(), Value::Real(-200.0)),
        ]
    );
    let e = format!(
        "{:#}",
        resolve_two(
            r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"><ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
              <ssv:Parameter name="y"><ssv:Real value="1"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings></ssd:Component></ssd:Elements></ssd:System>"#
        )
        .unwrap_err()
    );
    assert!(
        e.contains("only parameters and inputs take start values"),
        "{e}"
    );
}

#[test]
fn conversions_are_the_lossless_ones() {
    use VarType::*;
    assert!(
        convertible(Integer, Real) && convertible(Boolean, Real) && convertible(Boolean, Integer)
    );
    assert!(
        !convertible(Real, Integer) && !convertible(String, Real) && !convertible(Real, Boolean)
    );
}

/// An FMI 3.0 description with an input clock `tick` and an output `y` clocked by it.
fn clocked_md() -> ModelDescription {
    ModelDescription::parse(
        r#"<fmiModelDescription fmiVersion="3.0" modelName="C" instantiationToken="t">
          <ModelExchange modelIdentifier="C"/><ModelVariables>
          <Clock name="tick" valueReference="1" causality="input" intervalVariability="fixed"/>
          <Float64 name="y" valueReference="2" causality="output" variability="discrete" clocks="1"/>
          <Float64 name="u" valueReference="3" causality="input" start="0"/>
          </ModelVariables></fmiModelDescription>"#,
    )
    .unwrap()
}

fn resolve_clocked(connectors: &str, connections: &str) -> Result<Resolved> {
    let s = system(&format!(
        r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="c" source="C.fmu"><ssd:Connectors>{connectors}</ssd:Connectors></ssd:Component></ssd:Elements><ssd:Connections>{connections}</ssd:Connections></ssd:System>"#
    ));
    let md = clocked_md();
    resolve(&s, &[&md])
}

#[test]
fn clock_connectors_are_checked_against_the_fmus_clocks_and_clocks_carry_no_values() {
    let clock = r#"<ssd:Connector name="tick" kind="input"><ssc:Clock xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"/></ssd:Connector>"#;
    assert!(resolve_clocked(clock, "").is_ok());
    let e = format!(
        "{:#}",
        resolve_clocked(&clock.replace("tick", "tock"), "").unwrap_err()
    );
    assert!(
        e.contains("connector tock is declared a clock, and C has no clock tock"),
        "{e}"
    );
    let e = format!(
        "{:#}",
        resolve_clocked(&clock.replace("input", "output"), "").unwrap_err()
    );
    assert!(
        e.contains("declared kind=\"output\" but the FMU's clock is causality=\"input\""),
        "{e}"
    );
    let link = r#"<ssd:Connection startElement="c" startConnector="y" endElement="c" endConnector="tick"/>"#;
    let e = format!("{:#}", resolve_clocked("", link).unwrap_err());
    assert!(
        e.contains("c.tick is a clock and c.y is not: a clock connects only to a clock"),
        "{e}"
    );
}

/// `a` and `b` of an FMI 3.0 description with a triggered output clock `out`, a triggered input
/// clock `in`, a fixed input clock `fixed` and a value `y` clocked by `out`.
fn resolve_clock_links(connections: &str) -> Result<Resolved> {
    let md = ModelDescription::parse(
        r#"<fmiModelDescription fmiVersion="3.0" modelName="R" instantiationToken="t">
          <ModelExchange modelIdentifier="R"/><ModelVariables>
          <Clock name="out" valueReference="1" causality="output" intervalVariability="triggered"/>
          <Clock name="in" valueReference="2" causality="input" intervalVariability="triggered"/>
          <Clock name="fixed" valueReference="3" causality="input" intervalVariability="fixed"/>
          <Float64 name="y" valueReference="4" causality="output" variability="discrete" clocks="1"/>
          <Float64 name="u" valueReference="5" causality="input" variability="discrete" clocks="2" start="0"/>
          </ModelVariables></fmiModelDescription>"#,
    )
    .unwrap();
    let s = system(&format!(
        r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="R.fmu"/><ssd:Component name="b" source="R.fmu"/></ssd:Elements><ssd:Connections>{connections}</ssd:Connections></ssd:System>"#
    ));
    resolve(&s, &[&md, &md])
}

fn connect(from: &str, to: &str) -> String {
    let (a, x) = from.split_once('.').unwrap();
    let (b, y) = to.split_once('.').unwrap();
    format!(
        r#"<ssd:Connection startElement="{a}" startConnector="{x}" endElement="{b}" endConnector="{y}"/>"#
    )
}

#[test]
fn an_output_clock_connects_to_a_triggered_input_clock_and_carries_no_value() {
    // Written either way round, the link goes from the output clock; the values stay connections.
    let r = resolve_clock_links(&(connect("b.in", "a.out") + &connect("a.y", "b.u"))).unwrap();
    assert_eq!(
        r.clock_links,
        vec![Connection::plain(("a", "out"), ("b", "in"))]
    );
    assert_eq!(
        r.connections,
        vec![Connection::plain(("a", "y"), ("b", "u"))]
    );
    let refused =
        |connections: String| format!("{:#}", resolve_clock_links(&connections).unwrap_err());
    let e = refused(connect("a.out", "b.fixed"));
    assert!(
        e.contains("b.fixed (R) is a time-based input clock (periodic, interval fixed by the FMU), which cosim activates at its own ticks; only a triggered input clock"),
        "{e}"
    );
    let e = refused(connect("a.in", "b.in"));
    assert!(e.contains("the clocks are input and input"), "{e}");
    let e = refused(connect("a.out", "b.in") + &connect("b.out", "b.in"));
    assert!(
        e.contains("b.in has more than one source clock: a.out and b.out"),
        "{e}"
    );
    let linear = r#"<ssd:Connection startElement="a" startConnector="out" endElement="b" endConnector="in"><ssc:LinearTransformation xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" factor="2"/></ssd:Connection>"#;
    let e = refused(linear.to_string());
    assert!(
        e.contains("a clock connection carries no value, so it takes no transformation"),
        "{e}"
    );
}

#[test]
fn an_array_parameter_sets_each_element_row_major() {
    let fmi3 = ModelDescription::parse(
        r#"<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="t">
          <CoSimulation modelIdentifier="M"/>
          <UnitDefinitions><Unit name="m"><BaseUnit m="1"/></Unit><Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit></UnitDefinitions>
          <ModelVariables>
            <Float64 name="time" valueReference="0" causality="independent"/>
            <Float64 name="A" valueReference="1" causality="parameter" variability="fixed" unit="m" start="0 0 0 0 0 0">
              <Dimension start="2"/><Dimension start="3"/></Float64>
            <Int32 name="k" valueReference="2" causality="parameter" variability="fixed" start="0"/>
          </ModelVariables>
        </fmiModelDescription>"#,
    )
    .unwrap();
    let bound = |parameters: &str| {
        let s = system(&format!(
            r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"><ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="2.0" name="p"><ssv:Parameters>{parameters}</ssv:Parameters><ssv:Units><ssv:Unit name="mm"><ssv:BaseUnit m="1" factor="0.001"/></ssv:Unit></ssv:Units></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings></ssd:Component></ssd:Elements></ssd:System>"#
        ));
        resolve(&s, &[&fmi3]).map_err(|e| format!("{e:#}"))
    };
    let r = bound(
        r#"<ssv:Parameter name="A"><ssv:Float64 value="1 2 3 4 5 6" unit="mm"/></ssv:Parameter>"#,
    )
    .unwrap();
    let starts: Vec<(String, Value)> = r
        .starts
        .iter()
        .map(|s| (s.variable.clone(), s.value.clone()))
        .collect();
    let expected: Vec<(String, Value)> =
        ["A[1,1]", "A[1,2]", "A[1,3]", "A[2,1]", "A[2,2]", "A[2,3]"]
            .iter()
            .zip(1..)
            .map(|(n, v)| (n.to_string(), Value::Real(f64::from(v) * 0.001)))
            .collect();
    assert_eq!(starts, expected, "row-major, each in the variable's unit");
    let short =
        bound(r#"<ssv:Parameter name="A"><ssv:Float64 value="1 2"/></ssv:Parameter>"#).unwrap_err();
    assert!(
        short.contains("parameter a.A (")
            && short.contains("the array A has 6 elements, and the parameter gives 2 value(s)"),
        "{short}"
    );
    let scalar =
        bound(r#"<ssv:Parameter name="k"><ssv:Int32 value="1 2"/></ssv:Parameter>"#).unwrap_err();
    assert!(
        scalar.contains("k is Integer, the value [1, 2] does not fit"),
        "{scalar}"
    );
}
