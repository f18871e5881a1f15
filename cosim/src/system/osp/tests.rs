use super::*;

fn config(body: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
{body}
</OspSystemStructure>"#
    )
}

const TWO: &str = r#"<Simulators>
  <Simulator name="a" source="A.fmu"/>
  <Simulator name="b" source="sub/B.fmu"/>
</Simulators>"#;

fn parse_body(body: &str) -> Result<SystemStructure> {
    parse(&config(body), Path::new("/base"))
}

fn error(body: &str) -> String {
    format!("{:#}", parse_body(body).unwrap_err())
}

fn component_end(s: &str, v: &str) -> Endpoint {
    endpoint(s, v)
}

#[test]
fn reads_libcosims_quarter_truck() {
    let Some(file) = testdata::require("osp-quarter-truck/OspSystemStructure.xml") else {
        return;
    };
    let s = load(file.parent().unwrap()).unwrap();
    let names: Vec<&str> = s.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["chassis", "wheel"]);
    assert!(s.components[0].fmu.ends_with("Chassis.fmu"));
    assert_eq!(s.step_size, Some(1e-4));
    let Some(Algorithm::Ecco(p)) = s.algorithm else {
        panic!("{:?}", s.algorithm)
    };
    assert_eq!((p.min_step_size, p.max_step_size), (1e-5, 1e-2));
    assert_eq!(
        (p.rel_tolerance, p.abs_tolerance, p.p_gain, p.i_gain),
        (1e-6, 1e-6, 0.2, 0.15)
    );
    assert_eq!(s.wires.len(), 2);
    assert_eq!(s.assignments.len(), 6);
    assert_eq!(s.assignments[1].value, Value::String("Euler".into()));
    // libcosim's pairing: the first connection's `input` end is side a's input, its `output`
    // end side b's output; the second's the other way round.
    assert_eq!(
        s.power_bonds,
        [PowerBond {
            name: "wheelchassis".into(),
            a: BondSide {
                input: ("chassis".into(), "velocity".into()),
                output: ("chassis".into(), "force".into()),
            },
            b: BondSide {
                input: ("wheel".into(), "out_spring_damper_f".into()),
                output: ("wheel".into(), "in_vel".into()),
            },
        }]
    );
}

#[test]
fn reads_every_value_type_times_and_a_linear_transformation() {
    let s = parse_body(
        r#"<StartTime>1.5</StartTime><EndTime>4</EndTime><BaseStepSize>0.01</BaseStepSize>
<Algorithm>fixedStep</Algorithm>
<Simulators>
  <Simulator name="a" source="file:///abs/A%20x.fmu">
    <InitialValues>
      <InitialValue variable="r"><Real value="-2.5e-3"/></InitialValue>
      <InitialValue variable="i"><Integer value="-7"/></InitialValue>
      <InitialValue variable="flag"><Boolean value="true"/></InitialValue>
      <InitialValue variable="off"><Boolean value="0"/></InitialValue>
      <InitialValue variable="s"><String value="two words"/></InitialValue>
    </InitialValues>
  </Simulator>
  <Simulator name="b" source="sub/B.fmu" stepSize="0.01"/>
</Simulators>
<Functions><LinearTransformation name="gain" factor="2" offset="-1"/></Functions>
<Connections>
  <VariableConnection><Variable simulator="a" name="y"/><Variable simulator="b" name="u"/></VariableConnection>
  <SignalConnection><Variable simulator="b" name="y"/><Signal function="gain" name="in"/></SignalConnection>
  <SignalConnection><Signal function="gain" name="out"/><Variable simulator="a" name="u"/></SignalConnection>
</Connections>"#,
    )
    .unwrap();
    assert_eq!(
        (s.start_time, s.stop_time, s.step_size),
        (1.5, Some(4.0), Some(0.01))
    );
    assert_eq!(s.algorithm, Some(Algorithm::FixedStep));
    assert_eq!(s.components[0].fmu, Path::new("/abs/A x.fmu"));
    assert_eq!(s.components[1].fmu, Path::new("/base/sub/B.fmu"));
    let values: Vec<&Value> = s.assignments.iter().map(|a| &a.value).collect();
    assert_eq!(
        values,
        [
            &Value::Real(-2.5e-3),
            &Value::Integer(-7),
            &Value::Boolean(true),
            &Value::Boolean(false),
            &Value::String("two words".into())
        ]
    );
    assert_eq!(s.assignments[2].target, component_end("a", "flag"));
    assert_eq!(s.wires.len(), 2);
    assert_eq!(s.wires[1].start, component_end("b", "y"));
    assert_eq!(s.wires[1].end, component_end("a", "u"));
    assert_eq!(
        s.wires[1].transform,
        Transform::Linear(Linear {
            factor: 2.0,
            offset: -1.0
        })
    );
    assert!(s.power_bonds.is_empty());
}

#[test]
fn variable_groups_connect_member_by_member() {
    let a = groups::parse(
        r#"<OspModelDescription xmlns="https://open-simulation-platform.com/OspModelDescription/1.0.0" version="1.0">
  <VariableGroups>
    <LinearMechanicalPort name="port">
      <Force name="f"><Variable ref="f1"/><Variable ref="f2"/></Force>
      <LinearVelocity name="v"><Variable ref="v1"/><Variable ref="v2"/></LinearVelocity>
    </LinearMechanicalPort>
    <Generic name="flat"><Variable ref="x"/></Generic>
  </VariableGroups>
</OspModelDescription>"#,
        "A_OspModelDescription.xml",
    )
    .unwrap();
    let b = groups::parse(
        r#"<OspModelDescription><VariableGroups>
    <LinearMechanicalPort name="hub">
      <Force name="force"><Variable ref="F[1]"/><Variable ref="F[2]"/></Force>
      <LinearVelocity name="vel"><Variable ref="V[1]"/><Variable ref="V[2]"/></LinearVelocity>
    </LinearMechanicalPort>
    <Generic name="one"><Variable ref="y"/><Variable ref="z"/></Generic>
  </VariableGroups></OspModelDescription>"#,
        "B_OspModelDescription.xml",
    )
    .unwrap();
    assert_eq!(a[0].groups[0].kind, "Force");
    let all: HashMap<String, Vec<groups::Group>> = [("a".to_string(), a), ("b".to_string(), b)]
        .into_iter()
        .collect();
    let pairs = groups::pairs(&all, ("a", "port"), ("b", "hub")).unwrap();
    let pairs: Vec<(&str, &str)> = pairs
        .iter()
        .map(|(x, y)| (x.as_str(), y.as_str()))
        .collect();
    assert_eq!(
        pairs,
        [
            ("f1", "F[1]"),
            ("f2", "F[2]"),
            ("v1", "V[1]"),
            ("v2", "V[2]")
        ]
    );
    // A nested group is found by its name too.
    assert_eq!(
        groups::pairs(&all, ("a", "v"), ("b", "vel")).unwrap().len(),
        2
    );
    let e = format!(
        "{:#}",
        groups::pairs(&all, ("a", "flat"), ("b", "one")).unwrap_err()
    );
    assert!(
        e.contains("flat") && e.contains("one") && e.contains("differ in size"),
        "{e}"
    );
    let e = format!(
        "{:#}",
        groups::pairs(&all, ("a", "nope"), ("b", "one")).unwrap_err()
    );
    assert!(e.contains("no variable group nope"), "{e}");
    let e = format!(
        "{:#}",
        groups::pairs(&all, ("c", "x"), ("b", "one")).unwrap_err()
    );
    assert!(
        e.contains("simulator c has no _OspModelDescription.xml"),
        "{e}"
    );
}

use std::collections::HashMap;

#[test]
fn what_would_change_the_numbers_is_refused_by_name() {
    let cases = [
        (format!("{TWO}<Functions><Sum name=\"s\" inputCount=\"2\"/></Functions>"), "<Sum name=\"s\">"),
        (
            format!("<BaseStepSize>0.02</BaseStepSize>{}", TWO.replace("B.fmu\"", "B.fmu\" stepSize=\"0.01\"")),
            "stepSize=\"0.01\" differs",
        ),
        (format!("<Algorithm>ecco</Algorithm>{TWO}"), "needs an <EccoConfiguration>"),
        (format!("<Algorithm>magic</Algorithm>{TWO}"), "expected fixedStep or ecco"),
        (format!("<Plugins/>{TWO}"), "<Plugins>"),
        (
            format!("{TWO}<Connections><SignalGroupConnection/></Connections>"),
            "VectorSum",
        ),
        (
            r#"<Simulators><Simulator name="a" source="proxyfmu://localhost?file=A.fmu"/></Simulators>"#.into(),
            "libcosim proxy",
        ),
        (
            format!(
                "{TWO}<Connections><VariableConnection powerBond=\"p\"><Variable simulator=\"a\" name=\"y\" causality=\"output\"/><Variable simulator=\"b\" name=\"u\" causality=\"input\"/></VariableConnection></Connections>"
            ),
            "power bond p: on 1 connections",
        ),
        (
            format!(
                "{TWO}<Connections><VariableConnection powerBond=\"p\"><Variable simulator=\"a\" name=\"y\"/><Variable simulator=\"b\" name=\"u\"/></VariableConnection><VariableConnection powerBond=\"p\"><Variable simulator=\"b\" name=\"y\"/><Variable simulator=\"a\" name=\"u\"/></VariableConnection></Connections>"
            ),
            "needs causality=\"input\" on one end",
        ),
        (
            format!(
                "{TWO}<Functions><LinearTransformation name=\"g\"/></Functions><Connections><SignalConnection><Variable simulator=\"a\" name=\"y\"/><Signal function=\"g\" name=\"in\"/></SignalConnection></Connections>"
            ),
            "function g: no SignalConnection to its `out`",
        ),
        (
            format!(
                "{TWO}<EccoConfiguration><SafetyFactor>0.9</SafetyFactor></EccoConfiguration>"
            ),
            "<EccoConfiguration> has no <StepSize>",
        ),
    ];
    for (body, expected) in cases {
        let e = error(&body);
        assert!(e.contains(expected), "{expected} not in: {e}");
    }
    let e = format!(
        "{:#}",
        parse("<OspSystemStructure/>", Path::new(".")).unwrap_err()
    );
    assert!(e.contains("no version attribute"), "{e}");
}
