//! The SSD/SSV/SSM reader on its own: what it reads, and every refusal naming what is wrong.

use super::*;
use crate::system::{BondSide, PowerBond};
use std::io::Write;

const NS: &str = r#"xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping""#;

fn ssd(system: &str) -> String {
    format!(
        r#"<ssd:SystemStructureDescription {NS} version="1.0" name="S">{system}</ssd:SystemStructureDescription>"#
    )
}

fn parse_err(text: &str) -> String {
    format!("{:#}", parse(text, Path::new("/base"), None).unwrap_err())
}

#[test]
fn parses_components_parameters_connections() {
    let text = ssd(r#"<ssd:System name="S"><ssd:Elements>
            <ssd:Component name="a" source="resources/A.fmu"><ssd:ParameterBindings><ssd:ParameterBinding>
              <ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
                <ssv:Parameter name="k"><ssv:Real value="2.5"/></ssv:Parameter>
                <ssv:Parameter name="n"><ssv:Integer value="3"/></ssv:Parameter>
                <ssv:Parameter name="s"><ssv:String value="Euler"/></ssv:Parameter>
                <ssv:Parameter name="e"><ssv:Enumeration value="Option 2"/></ssv:Parameter>
              </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>
            </ssd:ParameterBinding></ssd:ParameterBindings></ssd:Component>
            <ssd:Component name="b" source="file:B%20x.fmu" implementation="CoSimulation"><ssd:ElementGeometry x1="0" y1="0" x2="1" y2="1"/></ssd:Component>
          </ssd:Elements><ssd:Connections>
            <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"><ssd:ConnectionGeometry pointsX="1" pointsY="2"/></ssd:Connection>
          </ssd:Connections><ssd:Annotations><ssc:Annotation type="com.vendor"><x/></ssc:Annotation></ssd:Annotations></ssd:System>
          <ssd:DefaultExperiment startTime="0" stopTime="10"/>"#);
    let s = parse(&text, Path::new("/base"), None).unwrap();
    assert_eq!(s.components[0].fmu, PathBuf::from("/base/resources/A.fmu"));
    assert_eq!(s.components[1].fmu, PathBuf::from("/base/B x.fmu"));
    assert_eq!(s.components[1].implementation, "CoSimulation");
    let values: Vec<(std::string::String, super::super::Value)> = s
        .assignments
        .iter()
        .map(|a| (a.target.to_string(), a.value.clone()))
        .collect();
    use super::super::Value::*;
    assert_eq!(
        values,
        vec![
            ("a.k".to_string(), Real(2.5)),
            ("a.n".to_string(), Integer(3)),
            ("a.s".to_string(), String("Euler".into())),
            ("a.e".to_string(), Enumeration("Option 2".into())),
        ]
    );
    assert_eq!(s.wires[0].end.to_string(), "b.u");
    assert_eq!(s.stop_time, Some(10.0));
}

#[test]
fn nested_systems_are_flattened() {
    let text = ssd(
        r#"<ssd:System name="root"><ssd:Connectors><ssd:Connector name="p" kind="parameter"/></ssd:Connectors>
          <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="r"><ssv:Parameters>
            <ssv:Parameter name="p"><ssv:Real value="1"/></ssv:Parameter>
            <ssv:Parameter name="sub.c.k"><ssv:Real value="2"/></ssv:Parameter>
            <ssv:Parameter name="sub.q"><ssv:Real value="3"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
          <ssd:Elements>
            <ssd:System name="sub"><ssd:Connectors><ssd:Connector name="q" kind="input"/></ssd:Connectors>
              <ssd:Elements><ssd:Component name="c" source="C.fmu"/></ssd:Elements>
              <ssd:Connections><ssd:Connection startConnector="q" endElement="c" endConnector="u"/></ssd:Connections>
            </ssd:System>
          </ssd:Elements>
          <ssd:Connections><ssd:Connection startConnector="p" endElement="sub" endConnector="q"/></ssd:Connections>
        </ssd:System>"#,
    );
    let s = parse(&text, Path::new("/b"), None).unwrap();
    assert_eq!(s.components[0].name, "sub.c");
    let wires: Vec<String> = s
        .wires
        .iter()
        .map(|w| format!("{} -> {}", w.start, w.end))
        .collect();
    assert_eq!(
        wires,
        [
            "system connector sub.q -> sub.c.u",
            "root system connector p -> system connector sub.q"
        ]
    );
    let targets: Vec<(String, usize)> = s
        .assignments
        .iter()
        .map(|a| (a.target.to_string(), a.level))
        .collect();
    assert_eq!(
        targets,
        [
            ("root system connector p".to_string(), 0),
            ("sub.c.k".to_string(), 0),
            ("system connector sub.q".to_string(), 0)
        ]
    );
}

#[test]
fn refuses_what_it_does_not_implement_by_name() {
    let sys = |inner: &str| {
        ssd(&format!(
            r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"/></ssd:Elements>{inner}</ssd:System>"#
        ))
    };
    let cases = [
        (
            sys("<ssd:SignalDictionaries/>"),
            "<SignalDictionaries> is not supported",
        ),
        (
            sys(
                r#"<ssd:Connections><ssd:Connection startElement="a" startConnector="y" endElement="a" endConnector="u" startIndices="1"/></ssd:Connections>"#,
            ),
            "attribute startIndices=\"1\" is not supported",
        ),
        (
            sys(
                r#"<ssd:Connections><ssd:Connection startElement="x" startConnector="y" endElement="a" endConnector="u"/></ssd:Connections>"#,
            ),
            "startElement=\"x\", which is no element of this system (it has: a)",
        ),
        (
            sys(
                r#"<ssd:Connections><ssd:Connection startConnector="nope" endElement="a" endConnector="u"/></ssd:Connections>"#,
            ),
            "root system connector nope is not declared",
        ),
        (
            sys(
                r#"<ssd:Connections><ssd:Connection startElement="a" startConnector="y" endElement="a" endConnector="u"><ssc:FancyTransformation/></ssd:Connection></ssd:Connections>"#,
            ),
            "<FancyTransformation> is not supported",
        ),
        (
            sys(
                r#"<ssd:Connections><ssd:Connection startElement="a" startConnector="y" endElement="a" endConnector="u"><ssc:LinearTransformation factor="x"/></ssd:Connection></ssd:Connections>"#,
            ),
            "`x` is not a number",
        ),
        (
            ssd(
                r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.ssd" type="application/x-ssp-definition"/></ssd:Elements></ssd:System>"#,
            ),
            "type=\"application/x-ssp-definition\" is not supported",
        ),
        (
            ssd(
                r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu" implementation="Both"/></ssd:Elements></ssd:System>"#,
            ),
            "implementation=\"Both\"",
        ),
        (
            ssd(
                r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"><ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters><ssv:Parameter name="k"><ssv:Binary value="0g"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings></ssd:Component></ssd:Elements></ssd:System>"#,
            ),
            "<Binary value=\"0g\">: not hexadecimal bytes",
        ),
        (
            ssd(
                r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"><ssd:ParameterBindings><ssd:ParameterBinding source="missing.ssv"/></ssd:ParameterBindings></ssd:Component></ssd:Elements></ssd:System>"#,
            ),
            "reading /base/missing.ssv",
        ),
        (
            ssd(
                r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="http://example.invalid/A.fmu"/></ssd:Elements></ssd:System>"#,
            ),
            "only relative and file: URIs",
        ),
        (
            ssd(
                r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"/><ssd:Component name="a" source="B.fmu"/></ssd:Elements></ssd:System>"#,
            ),
            "two components are named a",
        ),
        (
            ssd(r#"<ssd:System name="S"/>"#),
            "the system has no components",
        ),
        (
            "<ssd:SystemStructureDescription".to_string(),
            "not well-formed XML",
        ),
        (
            ssd(
                r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"/></ssd:Elements></ssd:System><ssd:DefaultExperiment stopTime="soon"/>"#,
            ),
            "stopTime=\"soon\"",
        ),
    ];
    for (text, expect) in cases {
        let e = parse_err(&text);
        assert!(e.contains(expect), "expected `{expect}` in: {e}");
    }
}

#[test]
fn parameter_files_and_mappings_are_read_and_checked() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str, text: &str| std::fs::write(dir.path().join(name), text).unwrap();
    p("bad.ssv", "<ssv:ParameterSet");
    p("wrong.ssv", r#"<x/>"#);
    p(
        "ok.ssv",
        &format!(
            r#"<ssv:ParameterSet {NS} version="1.0" name="v"><ssv:Parameters><ssv:Parameter name="k"><ssv:Real value="4"/></ssv:Parameter><ssv:Parameter name="j"><ssv:Real value="5"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>"#
        ),
    );
    p("bad.ssm", "<ssm:ParameterMapping");
    p(
        "ok.ssm",
        &format!(
            r#"<ssm:ParameterMapping {NS} version="1.0"><ssm:MappingEntry source="k" target="kk"><ssc:LinearTransformation factor="10"/></ssm:MappingEntry></ssm:ParameterMapping>"#
        ),
    );
    let with = |binding: &str| {
        ssd(&format!(
            r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"><ssd:ParameterBindings>{binding}</ssd:ParameterBindings></ssd:Component></ssd:Elements></ssd:System>"#
        ))
    };
    let run = |text: String| parse(&text, dir.path(), Some(dir.path()));
    let e = |text: String| format!("{:#}", run(text).unwrap_err());
    assert!(
        e(with(r#"<ssd:ParameterBinding source="bad.ssv"/>"#)).contains("is not well-formed XML")
    );
    assert!(
        e(with(r#"<ssd:ParameterBinding source="wrong.ssv"/>"#)).contains("not <ssv:ParameterSet>")
    );
    assert!(e(with(r#"<ssd:ParameterBinding source="ok.ssv"><ssd:ParameterMapping source="bad.ssm"/></ssd:ParameterBinding>"#)).contains("is not well-formed XML"));
    assert!(
        e(with(r#"<ssd:ParameterBinding source="../outside.ssv"/>"#))
            .contains("points outside the archive")
    );
    assert!(
        e(with(
            r#"<ssd:ParameterBinding source="ok.ssv" sourceBase="component"/>"#
        ))
        .contains("sourceBase=\"component\" is not supported")
    );
    let s = run(with(r#"<ssd:ParameterBinding source="ok.ssv"><ssd:ParameterMapping source="ok.ssm"/></ssd:ParameterBinding>"#)).unwrap();
    // Only mapped values apply, renamed and transformed.
    assert_eq!(s.assignments.len(), 1);
    assert_eq!(s.assignments[0].target.to_string(), "a.kk");
    assert_eq!(s.assignments[0].value, super::super::Value::Real(40.0));
    let s = run(with(
        r#"<ssd:ParameterBinding source="ok.ssv" prefix="x_"/>"#,
    ))
    .unwrap();
    let names: Vec<String> = s.assignments.iter().map(|a| a.target.to_string()).collect();
    assert_eq!(names, ["a.x_k", "a.x_j"]);
}

#[test]
fn archives_that_climb_out_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("evil.ssp");
    let mut w = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    w.start_file(
        "SystemStructure.ssd",
        zip::write::SimpleFileOptions::default(),
    )
    .unwrap();
    w.write_all(b"<x/>").unwrap();
    w.start_file(
        "../../escaped.txt",
        zip::write::SimpleFileOptions::default(),
    )
    .unwrap();
    w.write_all(b"x").unwrap();
    w.finish().unwrap();
    let e = format!("{:#}", load(&path).unwrap_err());
    assert!(
        e.contains("`../../escaped.txt` climbs out of the archive"),
        "{e}"
    );
    let empty = dir.path().join("empty.ssp");
    zip::ZipWriter::new(std::fs::File::create(&empty).unwrap())
        .finish()
        .unwrap();
    let e = format!("{:#}", load(&empty).unwrap_err());
    assert!(
        e.contains(
            "is a zip archive with neither modelDescription.xml (an FMU) nor SystemStructure.ssd"
        ),
        "{e}"
    );
}

fn ssd2(system: &str) -> String {
    ssd(system).replace(r#"version="1.0" name="S""#, r#"version="2.0" name="S""#)
}

fn component_with(connectors: &str, parameters: &str) -> String {
    format!(
        r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"><ssd:Connectors>{connectors}</ssd:Connectors><ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="2.0" name="p"><ssv:Parameters>{parameters}</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings></ssd:Component></ssd:Elements></ssd:System>"#
    )
}

#[test]
fn ssp2_reads_fmi3_connector_and_parameter_types_and_clock_connectors() {
    let text = ssd2(&component_with(
        r#"<ssd:Connector name="u" kind="input"><ssc:Float64 unit="m"/></ssd:Connector>
           <ssd:Connector name="f" kind="output"><ssc:Float32/></ssd:Connector>
           <ssd:Connector name="n" kind="parameter"><ssc:Int16/></ssd:Connector>
           <ssd:Connector name="tick" kind="input"><ssc:Clock/></ssd:Connector>
           <ssd:Connector name="blob" kind="input"><ssc:Binary mime-type="application/octet-stream"/></ssd:Connector>
           <ssd:Connector name="A" kind="output"><ssc:Float64><ssc:Dimension size="2"/><ssc:Dimension size="3"/></ssc:Float64></ssd:Connector>"#,
        r#"<ssv:Parameter name="k"><ssv:Float64 value="2.5"/></ssv:Parameter>
           <ssv:Parameter name="n"><ssv:Int16 value="-3"/></ssv:Parameter>
           <ssv:Parameter name="blob"><ssv:Binary value="00FFa0"/></ssv:Parameter>
           <ssv:Parameter name="blobs"><ssv:Binary><ssv:Value value="01"/><ssv:Value value=""/></ssv:Binary></ssv:Parameter>"#,
    ));
    let s = parse(&text, Path::new("/base"), None).unwrap();
    let c = &s.components[0].connectors;
    assert_eq!(
        c.iter()
            .map(|k| (k.name.as_str(), k.var_type, k.clock, k.binary))
            .collect::<Vec<_>>(),
        [
            ("u", Some(VarType::Real), false, false),
            ("f", Some(VarType::Real), false, false),
            ("n", Some(VarType::Integer), false, false),
            ("tick", None, true, false),
            ("blob", Some(VarType::String), false, true),
            ("A", Some(VarType::Real), false, false)
        ]
    );
    assert_eq!(c[5].dims, [2, 3]);
    assert!(c[0].dims.is_empty());
    assert_eq!(c[0].unit.as_ref().map(|u| u.name.as_str()), Some("m"));
    let values: Vec<_> = s.assignments.iter().map(|a| a.value.clone()).collect();
    assert_eq!(
        values,
        [
            super::super::Value::Real(2.5),
            super::super::Value::Integer(-3),
            super::super::Value::Binary("00ffa0".into()),
            super::super::Value::Array(vec![
                super::super::Value::Binary("01".into()),
                super::super::Value::Binary(String::new())
            ]),
        ]
    );
}

#[test]
fn ssp2_array_parameters_are_read_row_major() {
    use super::super::Value::{Array, Boolean, Enumeration, Integer, Real, String as Text};
    let text = ssd2(&component_with(
        "",
        r#"<ssv:Parameter name="A"><ssv:Float64 value="1 2.5 -3 4"/><ssc:Dimension size="2"/><ssc:Dimension size="2"/></ssv:Parameter>
           <ssv:Parameter name="n"><ssv:Int32 value="7 8"/></ssv:Parameter>
           <ssv:Parameter name="b"><ssv:Boolean value="true 0"/></ssv:Parameter>
           <ssv:Parameter name="s"><ssv:String><ssv:Value value="x y"/><ssv:Value value="z"/></ssv:String></ssv:Parameter>
           <ssv:Parameter name="e"><ssv:Enumeration><ssv:Value value="Option 2"/></ssv:Enumeration></ssv:Parameter>
           <ssv:Parameter name="one"><ssv:Float64 value="5"/><ssc:Dimension size="1"/></ssv:Parameter>"#,
    ));
    let s = parse(&text, Path::new("/base"), None).unwrap();
    let values: Vec<_> = s.assignments.iter().map(|a| a.value.clone()).collect();
    assert_eq!(
        values,
        [
            Array(vec![Real(1.0), Real(2.5), Real(-3.0), Real(4.0)]),
            Array(vec![Integer(7), Integer(8)]),
            Array(vec![Boolean(true), Boolean(false)]),
            Array(vec![Text("x y".into()), Text("z".into())]),
            Enumeration("Option 2".into()),
            Array(vec![Real(5.0)]),
        ]
    );
    assert_eq!(values[0].to_string(), "[1, 2.5, -3, 4]");
    for (parameter, message) in [
        (
            r#"<ssv:Parameter name="A"><ssv:Float64 value="1 2 3"/><ssc:Dimension size="2"/><ssc:Dimension size="2"/></ssv:Parameter>"#,
            "parameter A: its <Dimension> elements make 4 elements, and it gives 3 values",
        ),
        (
            r#"<ssv:Parameter name="s"><ssv:String value="a"><ssv:Value value="b"/></ssv:String></ssv:Parameter>"#,
            "parameter s: <String> has both a value attribute and <Value> elements",
        ),
        (
            r#"<ssv:Parameter name="k"><ssv:Float64 value="1 x"/></ssv:Parameter>"#,
            "parameter k: `x` is not a number",
        ),
        (
            r#"<ssv:Parameter name="k"><ssv:Float64 value=" "/></ssv:Parameter>"#,
            "parameter k: <Float64 value=\"\"> holds no value",
        ),
    ] {
        let e = parse_err(&ssd2(&component_with("", parameter)));
        assert!(e.contains(message), "{e}\nexpected: {message}");
    }
}

#[test]
fn ssp2_refuses_what_it_cannot_map_by_name() {
    let cases = [
        (
            component_with(
                r#"<ssd:Connector name="v" kind="output"><ssc:Float64><ssc:Dimension sizeConnector="n"/></ssc:Float64></ssd:Connector>"#,
                "",
            ),
            "connector v: <Dimension>: attribute sizeConnector=\"n\" is not supported by cosim",
        ),
        (
            component_with(
                r#"<ssd:Connector name="v" kind="output"><ssc:Float64><ssc:Dimension size="0"/></ssc:Float64></ssd:Connector>"#,
                "",
            ),
            "connector v: <Dimension size=\"0\"> is not a positive size",
        ),
        (
            component_with(
                "",
                r#"<ssv:Parameter name="big"><ssv:UInt64 value="9223372036854775808"/></ssv:Parameter>"#,
            ),
            "`9223372036854775808` is not an UInt64 value (0 to 9223372036854775807)",
        ),
    ];
    for (system, expected) in cases {
        let e = parse_err(&ssd2(&system));
        assert!(e.contains(expected), "{e}");
    }
    let three = ssd(r#"<ssd:System name="S"/>"#)
        .replace(r#"version="1.0" name="S""#, r#"version="3.0" name="S""#);
    assert!(parse_err(&three).contains("SSP version 3.0 is not supported (1.0 and 2.0 are)"));
}

#[test]
fn cosims_solver_annotation_is_read_and_others_passed_over() {
    let component = |annotation: &str| {
        ssd(&format!(
            r#"<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"><ssd:Annotations>
                 <ssc:Annotation type="com.example.tool"><x:Anything xmlns:x="urn:x" y="1"/></ssc:Annotation>
                 {annotation}</ssd:Annotations></ssd:Component></ssd:Elements></ssd:System>"#
        ))
    };
    let ours = |inner: &str| {
        component(&format!(
            r#"<ssc:Annotation type="org.sphere-fmu.cosim">{inner}</ssc:Annotation>"#
        ))
    };
    let read = |text: &str| parse(text, Path::new("/base"), None).unwrap().components[0].clone();
    assert_eq!(read(&component("")).solver, None);
    let bdf = read(&ours(r#"<c:Solver xmlns:c="urn:c" method="bdf"/>"#));
    assert_eq!(bdf.solver.as_deref(), Some("bdf"));
    assert!(
        parse_err(&ours(r#"<Solver method="radau"/>"#)).contains(
            r#"component a: annotation org.sphere-fmu.cosim: <Solver method="radau"> is not one of dopri5, bdf, auto"#
        )
    );
    assert!(
        parse_err(&ours(r#"<Tolerance value="1e-6"/>"#))
            .contains("<Tolerance> is not one of cosim's annotations (Solver)")
    );
    assert!(parse_err(&ours("<Solver/>")).contains("<Solver> has no `method` attribute"));
}

#[test]
fn cosims_power_bond_annotation_names_each_sides_input_and_output() {
    let system = |inner: &str| {
        ssd(&format!(
            r#"<ssd:System name="S"><ssd:Elements>
                 <ssd:System name="car"><ssd:Annotations><ssc:Annotation type="org.sphere-fmu.cosim">{inner}</ssc:Annotation></ssd:Annotations>
                   <ssd:Elements><ssd:Component name="a" source="A.fmu"/><ssd:Component name="b" source="B.fmu"/></ssd:Elements></ssd:System>
               </ssd:Elements></ssd:System>"#
        ))
    };
    let bond = r#"<c:PowerBond xmlns:c="urn:c" name="axle"><c:Side input="a.F" output="a.v"/><c:Side input="b.v" output="b.F"/></c:PowerBond>"#;
    let s = parse(&system(bond), Path::new("/base"), None).unwrap();
    let pair = |c: &str, v: &str| (c.to_string(), v.to_string());
    assert_eq!(
        s.power_bonds,
        [PowerBond {
            name: "car.axle".into(),
            a: BondSide {
                input: pair("car.a", "F"),
                output: pair("car.a", "v")
            },
            b: BondSide {
                input: pair("car.b", "v"),
                output: pair("car.b", "F")
            },
        }]
    );
    let one = r#"<PowerBond name="p"><Side input="a.F" output="a.v"/></PowerBond>"#;
    assert!(parse_err(&system(one)).contains("<PowerBond name=\"p\">: 1 sides, a bond has two"));
    assert!(
        parse_err(&system("<Bond/>")).contains("<Bond> is not one of a system's cosim annotations")
    );
    let bare = r#"<PowerBond name="p"><Side input="F" output="a.v"/><Side input="b.v" output="b.F"/></PowerBond>"#;
    assert!(parse_err(&system(bare)).contains("`F` is not COMPONENT.VARIABLE"));
}
