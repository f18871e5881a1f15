//! `cosim` on FMUs other tools exported (found by the testdata crate), in SSD files written here: every
//! FMI type through connections, transformations, unit conversion, nested systems, parameter
//! bindings at several levels and mappings, algebraic loops, capability flags. Expected values are
//! worked out by hand from the Reference FMUs' documented behaviour (Feedthrough: each output
//! equals its input).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A third-party test file (see the testdata crate); a test without it is reported as skipped.
macro_rules! thirdparty {
    ($path:expr) => {
        testdata::require_or_skip!(&$path).display().to_string()
    };
}

macro_rules! feedthrough {
    () => {
        thirdparty!("reference-fmus/Feedthrough.fmu")
    };
}

fn cosim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .output()
        .expect("cosim runs")
}

fn ok(args: &[&str]) -> (String, String) {
    let out = cosim(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "cosim {args:?} failed: {err}");
    (String::from_utf8_lossy(&out.stdout).into_owned(), err)
}

fn refused(args: &[&str], expect: &[&str]) -> String {
    let out = cosim(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "cosim {args:?}: {err}");
    for e in expect {
        assert!(err.contains(e), "stderr lacks `{e}`:\n{err}");
    }
    assert!(
        !err.contains("panicked") && !err.contains("internal error"),
        "{err}"
    );
    err
}

const HEAD: &str = r#"<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" version="1.0" name="T">"#;
const TAIL: &str = "</ssd:SystemStructureDescription>";

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn system(dir: &Path, body: &str) -> PathBuf {
    write(dir, "system.ssd", &format!("{HEAD}{body}{TAIL}"))
}

fn component(name: &str, fmu: &str, inner: &str) -> String {
    format!(r#"<ssd:Component name="{name}" source="{fmu}">{inner}</ssd:Component>"#)
}

fn connection(a: &str, av: &str, b: &str, bv: &str, inner: &str) -> String {
    let start = if a.is_empty() {
        String::new()
    } else {
        format!(r#"startElement="{a}" "#)
    };
    let end = if b.is_empty() {
        String::new()
    } else {
        format!(r#"endElement="{b}" "#)
    };
    format!(
        r#"<ssd:Connection {start}startConnector="{av}" {end}endConnector="{bv}">{inner}</ssd:Connection>"#
    )
}

fn values(params: &[(&str, &str, &str)]) -> String {
    let mut s = String::from(
        r#"<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>"#,
    );
    for (name, ty, v) in params {
        s.push_str(&format!(
            r#"<ssv:Parameter name="{name}"><ssv:{ty} value="{v}"/></ssv:Parameter>"#
        ));
    }
    s.push_str("</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>");
    s
}

/// (header, rows as text) of a CSV file.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

fn column<'a>(header: &[String], rows: &'a [Vec<String>], name: &str) -> Vec<&'a str> {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter().map(|r| r[i].as_str()).collect()
}

const TYPES: [(&str, &str); 6] = [
    ("Float64_continuous_output", "Float64_continuous_input"),
    ("Float64_discrete_output", "Float64_discrete_input"),
    ("Int32_output", "Int32_input"),
    ("Boolean_output", "Boolean_input"),
    ("String_output", "String_input"),
    ("Enumeration_output", "Enumeration_input"),
];

fn run_to_csv(ssd: &Path, out: &Path, extra: &[&str]) -> (String, String) {
    let mut args = vec![
        "run",
        ssd.to_str().unwrap(),
        "--stop",
        "0.2",
        "--step",
        "0.1",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    ok(&args)
}

#[test]
fn every_type_flows_through_a_chain_of_feedthroughs() {
    let dir = tempfile::tempdir().unwrap();
    let ft = feedthrough!();
    let mut conns = String::new();
    for (o, i) in TYPES {
        conns.push_str(&connection("a", o, "b", i, ""));
        conns.push_str(&connection("b", o, "c", i, ""));
    }
    let a_values = values(&[
        ("Float64_continuous_input", "Real", "1.5"),
        ("Float64_discrete_input", "Real", "-2.25"),
        ("Int32_input", "Integer", "7"),
        ("Boolean_input", "Boolean", "true"),
        ("String_input", "String", "a, \"quoted\" text"),
        ("Enumeration_input", "Enumeration", "Option 2"),
    ]);
    let ssd = system(
        dir.path(),
        &format!(
            r#"<ssd:System name="T"><ssd:Elements>{}{}{}</ssd:Elements><ssd:Connections>{conns}</ssd:Connections></ssd:System>"#,
            component(
                "a",
                &ft,
                &a_values
                    .replace("&", "&amp;")
                    .replace("\"quoted\"", "&quot;quoted&quot;")
            ),
            component("b", &ft, ""),
            component("c", &ft, "")
        ),
    );
    let out = dir.path().join("chain.csv");
    let record: Vec<String> = TYPES.iter().map(|(o, _)| format!("c.{o}")).collect();
    let (stdout, _) = run_to_csv(&ssd, &out, &["--record", &record.join(",")]);
    assert!(stdout.contains("order: a, b, c"), "{stdout}");
    let (header, rows) = read_csv(&out);
    assert_eq!(rows.len(), 3);
    let expect = ["1.5", "-2.25", "7", "1", "a, \"quoted\" text", "2"];
    for ((o, _), e) in TYPES.iter().zip(expect) {
        for v in column(&header, &rows, &format!("c.{o}")) {
            assert_eq!(v, e, "c.{o}");
        }
    }
    // The same by --set, the enumeration by item number and a Boolean as 0.
    let ssd = system(
        dir.path(),
        &format!(
            r#"<ssd:System name="T"><ssd:Elements>{}{}</ssd:Elements><ssd:Connections>{}</ssd:Connections></ssd:System>"#,
            component("a", &ft, ""),
            component("b", &ft, ""),
            TYPES
                .iter()
                .map(|(o, i)| connection("a", o, "b", i, ""))
                .collect::<String>()
        ),
    );
    let record: Vec<String> = TYPES.iter().map(|(o, _)| format!("b.{o}")).collect();
    run_to_csv(
        &ssd,
        &out,
        &[
            "--set",
            "a.Enumeration_input=2",
            "--set",
            "a.Boolean_input=0",
            "--set",
            "a.String_input=hello world",
            "--set",
            "a.Int32_input=-4",
            "--record",
            &record.join(","),
        ],
    );
    let (header, rows) = read_csv(&out);
    assert_eq!(column(&header, &rows, "b.Enumeration_output")[2], "2");
    assert_eq!(column(&header, &rows, "b.Boolean_output")[2], "0");
    assert_eq!(column(&header, &rows, "b.String_output")[2], "hello world");
    assert_eq!(column(&header, &rows, "b.Int32_output")[2], "-4");
    refused(
        &[
            "run",
            ssd.to_str().unwrap(),
            "--stop",
            "0.2",
            "--set",
            "a.Enumeration_input=Option 3",
        ],
        &[
            "`Option 3` is not an item of enumeration Option",
            "Option 1 = 1",
        ],
    );
}

#[test]
fn transformations_act_on_connections() {
    let dir = tempfile::tempdir().unwrap();
    let ft = feedthrough!();
    let body = format!(
        r#"<ssd:System name="T"><ssd:Elements>{}{}</ssd:Elements><ssd:Connections>{}{}{}{}{}</ssd:Connections></ssd:System>"#,
        component(
            "a",
            &ft,
            &values(&[
                ("Int32_input", "Integer", "1"),
                ("Boolean_input", "Boolean", "true"),
                ("Enumeration_input", "Enumeration", "Option 1"),
            ])
        ),
        component("b", &ft, ""),
        connection(
            "a",
            "Float64_continuous_output",
            "b",
            "Float64_continuous_input",
            r#"<ssc:LinearTransformation factor="2.0" offset="3.0"/>"#
        ),
        connection(
            "a",
            "Int32_output",
            "b",
            "Int32_input",
            r#"<ssc:IntegerMappingTransformation><ssc:MapEntry source="1" target="5"/><ssc:MapEntry source="2" target="9"/></ssc:IntegerMappingTransformation>"#
        ),
        connection(
            "a",
            "Boolean_output",
            "b",
            "Boolean_input",
            r#"<ssc:BooleanMappingTransformation><ssc:MapEntry source="true" target="false"/></ssc:BooleanMappingTransformation>"#
        ),
        connection(
            "a",
            "Enumeration_output",
            "b",
            "Enumeration_input",
            r#"<ssc:EnumerationMappingTransformation><ssc:MapEntry source="Option 1" target="Option 2"/></ssc:EnumerationMappingTransformation>"#
        ),
        // Integer into Real: a lossless widening.
        connection("a", "Int32_output", "b", "Float64_discrete_input", ""),
    );
    let ssd = system(dir.path(), &body);
    let out = dir.path().join("t.csv");
    let (stdout, _) = run_to_csv(
        &ssd,
        &out,
        &[
            "--record",
            "a.Float64_continuous_output,b.Float64_continuous_output,b.Int32_output,b.Boolean_output,b.Enumeration_output,b.Float64_discrete_output",
        ],
    );
    let (h, rows) = read_csv(&out);
    // OMSimulator's own test of this transformation: the input is 3.0 where the output is 0.0.
    assert_eq!(column(&h, &rows, "a.Float64_continuous_output")[0], "0.0");
    assert_eq!(column(&h, &rows, "b.Float64_continuous_output")[0], "3.0");
    assert_eq!(column(&h, &rows, "b.Int32_output")[1], "5");
    assert_eq!(column(&h, &rows, "b.Boolean_output")[1], "0");
    assert_eq!(column(&h, &rows, "b.Enumeration_output")[1], "2");
    assert_eq!(column(&h, &rows, "b.Float64_discrete_output")[1], "1.0");
    assert!(stdout.contains("order: a, b"), "{stdout}");
    let (insp, _) = ok(&["inspect", ssd.to_str().unwrap()]);
    assert!(insp.contains("linear: 2 * x + 3"), "{insp}");
    // What SSP 1.0 does not allow: a linear transformation on a Boolean, a Real into an Integer.
    for (conn, expect) in [
        (
            connection(
                "a",
                "Boolean_output",
                "b",
                "Boolean_input",
                r#"<ssc:LinearTransformation factor="2.0"/>"#,
            ),
            "a linear: 2 * x + 0 cannot be applied from Boolean to Boolean",
        ),
        (
            connection("a", "Float64_continuous_output", "b", "Int32_input", ""),
            "type mismatch, a.Float64_continuous_output is Real but b.Int32_input is Integer",
        ),
        (
            connection("a", "String_output", "b", "Float64_continuous_input", ""),
            "is String but b.Float64_continuous_input is Real",
        ),
    ] {
        let ssd = system(
            dir.path(),
            &format!(
                r#"<ssd:System name="T"><ssd:Elements>{}{}</ssd:Elements><ssd:Connections>{conn}</ssd:Connections></ssd:System>"#,
                component("a", &ft, ""),
                component("b", &ft, "")
            ),
        );
        refused(&["run", ssd.to_str().unwrap(), "--stop", "0.2"], &[expect]);
    }
}

#[test]
fn units_convert_between_connectors() {
    let dir = tempfile::tempdir().unwrap();
    let ft = feedthrough!();
    let units = r#"<ssd:Units><ssc:Unit name="km"><ssc:BaseUnit m="1" factor="1000"/></ssc:Unit><ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit><ssc:Unit name="degC"><ssc:BaseUnit K="1" offset="273.15"/></ssc:Unit><ssc:Unit name="K"><ssc:BaseUnit K="1"/></ssc:Unit></ssd:Units>"#;
    let connector = |name: &str, kind: &str, unit: &str| {
        format!(
            r#"<ssd:Connector name="{name}" kind="{kind}"><ssc:Real unit="{unit}"/></ssd:Connector>"#
        )
    };
    let a = component(
        "a",
        &ft,
        &format!(
            "<ssd:Connectors>{}{}</ssd:Connectors>{}",
            connector("Float64_continuous_output", "output", "km"),
            connector("Float64_discrete_output", "output", "degC"),
            values(&[
                ("Float64_continuous_input", "Real", "1.5"),
                ("Float64_discrete_input", "Real", "20"),
            ])
        ),
    );
    let b = component(
        "b",
        &ft,
        &format!(
            "<ssd:Connectors>{}{}</ssd:Connectors>",
            connector("Float64_continuous_input", "input", "m"),
            connector("Float64_discrete_input", "input", "K")
        ),
    );
    let conns = connection(
        "a",
        "Float64_continuous_output",
        "b",
        "Float64_continuous_input",
        r#"<ssc:LinearTransformation offset="1"/>"#,
    ) + &connection(
        "a",
        "Float64_discrete_output",
        "b",
        "Float64_discrete_input",
        "",
    );
    let body = |suppress: &str| {
        format!(
            r#"<ssd:System name="T"><ssd:Elements>{a}{b}</ssd:Elements><ssd:Connections>{}</ssd:Connections></ssd:System>{units}"#,
            conns.replace("<ssd:Connection ", &format!("<ssd:Connection {suppress}"))
        )
    };
    let out = dir.path().join("u.csv");
    let record = "b.Float64_continuous_output,b.Float64_discrete_output";
    run_to_csv(&system(dir.path(), &body("")), &out, &["--record", record]);
    let (h, rows) = read_csv(&out);
    // 1.5 km = 1500 m, then the transformation's offset in the target unit; 20 degC = 293.15 K.
    assert_eq!(
        column(&h, &rows, "b.Float64_continuous_output")[1],
        "1501.0"
    );
    assert_eq!(column(&h, &rows, "b.Float64_discrete_output")[1], "293.15");
    run_to_csv(
        &system(dir.path(), &body(r#"suppressUnitConversion="true" "#)),
        &out,
        &["--record", record],
    );
    let (h, rows) = read_csv(&out);
    assert_eq!(column(&h, &rows, "b.Float64_continuous_output")[1], "2.5");
    assert_eq!(column(&h, &rows, "b.Float64_discrete_output")[1], "20.0");
    // A kind or type that does not match the FMU names both.
    let wrong = component(
        "b",
        &ft,
        &format!(
            "<ssd:Connectors>{}</ssd:Connectors>",
            connector("Float64_continuous_input", "output", "m")
        ),
    );
    let ssd = system(
        dir.path(),
        &format!(
            r#"<ssd:System name="T"><ssd:Elements>{a}{wrong}</ssd:Elements></ssd:System>{units}"#
        ),
    );
    refused(
        &["run", ssd.to_str().unwrap(), "--stop", "0.2"],
        &[
            "connector Float64_continuous_input is declared kind=\"output\" but the FMU's variable is causality=\"input\"",
        ],
    );
    let wrong = component(
        "b",
        &ft,
        r#"<ssd:Connectors><ssd:Connector name="Int32_input" kind="input"><ssc:Boolean/></ssd:Connector></ssd:Connectors>"#,
    );
    let ssd = system(
        dir.path(),
        &format!(
            r#"<ssd:System name="T"><ssd:Elements>{a}{wrong}</ssd:Elements></ssd:System>{units}"#
        ),
    );
    refused(
        &["run", ssd.to_str().unwrap(), "--stop", "0.2"],
        &["connector Int32_input is declared Boolean but the FMU's variable is Integer"],
    );
}

#[test]
fn nested_systems_flatten_with_hierarchical_names_and_parameter_levels() {
    let dir = tempfile::tempdir().unwrap();
    let ft = feedthrough!();
    // root: a -> sub.in -> sub.b -> sub.out -> c; root and sub bind parameters of sub.b.
    let sub = format!(
        r#"<ssd:System name="sub"><ssd:Connectors><ssd:Connector name="in" kind="input"/><ssd:Connector name="out" kind="output"/><ssd:Connector name="k" kind="parameter"><ssc:Real/></ssd:Connector></ssd:Connectors>{}<ssd:Elements>{}</ssd:Elements><ssd:Connections>{}{}{}</ssd:Connections></ssd:System>"#,
        values(&[("b.Float64_tunable_parameter", "Real", "5")]),
        component(
            "b",
            &ft,
            &values(&[
                ("Float64_fixed_parameter", "Real", "10"),
                ("Float64_tunable_parameter", "Real", "1"),
            ])
        ),
        connection("", "in", "b", "Float64_continuous_input", ""),
        connection("b", "Float64_continuous_output", "", "out", ""),
        connection("", "k", "b", "Float64_discrete_input", ""),
    );
    let ssv = write(
        dir.path(),
        "root.ssv",
        r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="root"><ssv:Parameters>
            <ssv:Parameter name="sub.b.Float64_fixed_parameter"><ssv:Real value="-200"/></ssv:Parameter>
            <ssv:Parameter name="sub.k"><ssv:Real value="0.25"/></ssv:Parameter>
        </ssv:Parameters></ssv:ParameterSet>"#,
    );
    assert!(ssv.exists());
    let body = format!(
        r#"<ssd:System name="root"><ssd:ParameterBindings><ssd:ParameterBinding source="root.ssv"/></ssd:ParameterBindings><ssd:Elements>{}{sub}{}</ssd:Elements><ssd:Connections>{}{}</ssd:Connections></ssd:System>"#,
        component(
            "a",
            &ft,
            &values(&[("Float64_continuous_input", "Real", "4.5")])
        ),
        component("c", &ft, ""),
        connection("a", "Float64_continuous_output", "sub", "in", ""),
        connection("sub", "out", "c", "Float64_continuous_input", ""),
    );
    let ssd = system(dir.path(), &body);
    let out = dir.path().join("n.csv");
    let (stdout, stderr) = run_to_csv(
        &ssd,
        &out,
        &[
            "--record",
            "c.Float64_continuous_output,sub.b.Float64_fixed_parameter,sub.b.Float64_tunable_parameter,sub.b.Float64_discrete_output",
        ],
    );
    assert!(stdout.contains("order: a, sub.b, c"), "{stdout}");
    assert!(!stderr.contains("warn"), "{stderr}");
    let (h, rows) = read_csv(&out);
    assert_eq!(column(&h, &rows, "c.Float64_continuous_output")[1], "4.5");
    // The root's binding beats sub's, which beats the component's own.
    assert_eq!(
        column(&h, &rows, "sub.b.Float64_fixed_parameter")[1],
        "-200.0"
    );
    assert_eq!(
        column(&h, &rows, "sub.b.Float64_tunable_parameter")[1],
        "5.0"
    );
    // A system parameter connector carries its bound value to the component input.
    assert_eq!(
        column(&h, &rows, "sub.b.Float64_discrete_output")[1],
        "0.25"
    );
    // A value that matches nothing is refused, at the system level and at the component's.
    write(
        dir.path(),
        "typo.ssv",
        &std::fs::read_to_string(&ssv)
            .unwrap()
            .replace("sub.k", "nobody.k")
            .replace(
                "sub.b.Float64_fixed_parameter",
                "sub.b.Float64_fixed_parametr",
            ),
    );
    let typo = write(
        dir.path(),
        "typo.ssd",
        &format!("{HEAD}{}{TAIL}", body.replace("root.ssv", "typo.ssv")),
    );
    refused(
        &["run", typo.to_str().unwrap(), "--stop", "0.2"],
        &[
            "parameter values that match nothing",
            "nobody.k (",
            "matches no variable or system connector",
            "sub.b.Float64_fixed_parametr (",
            "Feedthrough has no variable Float64_fixed_parametr",
        ],
    );
    // --set reaches into subsystems too.
    run_to_csv(
        &ssd,
        &out,
        &[
            "--set",
            "sub.b.Float64_tunable_parameter=7",
            "--record",
            "sub.b.Float64_tunable_parameter",
        ],
    );
    let (h, rows) = read_csv(&out);
    assert_eq!(
        column(&h, &rows, "sub.b.Float64_tunable_parameter")[0],
        "7.0"
    );
}

#[test]
fn parameter_mappings_rename_and_transform() {
    let dir = tempfile::tempdir().unwrap();
    let ft = feedthrough!();
    write(
        dir.path(),
        "values.ssv",
        r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="v"><ssv:Parameters>
            <ssv:Parameter name="gain"><ssv:Real value="2" unit="km"/></ssv:Parameter>
            <ssv:Parameter name="count"><ssv:Integer value="3"/></ssv:Parameter>
            <ssv:Parameter name="unmapped"><ssv:Real value="9"/></ssv:Parameter>
        </ssv:Parameters><ssv:Units><ssc:Unit name="km"><ssc:BaseUnit m="1" factor="1000"/></ssc:Unit></ssv:Units></ssv:ParameterSet>"#,
    );
    write(
        dir.path(),
        "map.ssm",
        r#"<ssm:ParameterMapping xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0">
            <ssm:MappingEntry source="a.gain" target="a.Float64_tunable_parameter"><ssc:LinearTransformation factor="0.5" offset="1"/></ssm:MappingEntry>
            <ssm:MappingEntry source="a.count" target="a.Int32_input"><ssc:IntegerMappingTransformation><ssc:MapEntry source="3" target="30"/></ssc:IntegerMappingTransformation></ssm:MappingEntry>
        </ssm:ParameterMapping>"#,
    );
    let body = format!(
        r#"<ssd:System name="root"><ssd:ParameterBindings><ssd:ParameterBinding source="values.ssv" prefix="a."><ssd:ParameterMapping source="map.ssm"/></ssd:ParameterBinding></ssd:ParameterBindings><ssd:Elements>{}</ssd:Elements></ssd:System>"#,
        component("a", &ft, "")
    );
    let ssd = system(dir.path(), &body);
    let out = dir.path().join("m.csv");
    run_to_csv(
        &ssd,
        &out,
        &[
            "--record",
            "a.Float64_tunable_parameter,a.Int32_output,a.Float64_fixed_parameter",
        ],
    );
    let (h, rows) = read_csv(&out);
    // The value carries no unit the variable has, so it stays 2; 0.5 * 2 + 1 = 2.
    assert_eq!(column(&h, &rows, "a.Float64_tunable_parameter")[0], "2.0");
    assert_eq!(column(&h, &rows, "a.Int32_output")[0], "30");
    // Not in the mapping: not applied (SSP 1.0), and the default 0 stays.
    assert_eq!(column(&h, &rows, "a.Float64_fixed_parameter")[0], "0.0");
}

#[test]
fn an_algebraic_loop_is_solved_by_iteration_or_reported() {
    let dir = tempfile::tempdir().unwrap();
    let ft = feedthrough!();
    // x = a.out feeds b.in; b.out feeds a.in through 0.5 x + 1: the fixed point is x = 2.
    let looped = |factor: &str| {
        format!(
            r#"<ssd:System name="T"><ssd:Elements>{}{}</ssd:Elements><ssd:Connections>{}{}</ssd:Connections></ssd:System>"#,
            component("a", &ft, ""),
            component("b", &ft, ""),
            connection(
                "a",
                "Float64_continuous_output",
                "b",
                "Float64_continuous_input",
                ""
            ),
            connection(
                "b",
                "Float64_continuous_output",
                "a",
                "Float64_continuous_input",
                &format!(r#"<ssc:LinearTransformation factor="{factor}" offset="1"/>"#)
            ),
        )
    };
    let ssd = system(dir.path(), &looped("0.5"));
    let out = dir.path().join("l.csv");
    let (stdout, _) = run_to_csv(&ssd, &out, &["--record", "a.Float64_continuous_output"]);
    assert!(stdout.contains("order: {a, b}"), "{stdout}");
    assert!(stdout.contains("algebraic loops: 4 solves"), "{stdout}");
    let (h, rows) = read_csv(&out);
    for v in column(&h, &rows, "a.Float64_continuous_output") {
        let x: f64 = v.parse().unwrap();
        assert!((x - 2.0).abs() <= 1e-9, "{x}");
    }
    let (insp, _) = ok(&["inspect", ssd.to_str().unwrap()]);
    assert!(
        insp.contains("algebraic loop {a, b}, solved by fixed-point iteration"),
        "{insp}"
    );
    // A tighter tolerance takes more passes and lands closer.
    let (tight, _) = run_to_csv(&ssd, &out, &["--loop-tolerance", "1e-15"]);
    assert!(tight.contains("at most"), "{tight}");
    // x = 2 x + 1 has a fixed point (-1) that iteration runs away from.
    let ssd = system(dir.path(), &looped("2.0"));
    refused(
        &[
            "run",
            ssd.to_str().unwrap(),
            "--stop",
            "0.2",
            "--loop-max-iterations",
            "30",
        ],
        &[
            "algebraic loop",
            "b.Float64_continuous_output -> a.Float64_continuous_input",
            "did not converge at t = 0",
            "30 iterations",
            "last relative change",
            "in a.Float64_continuous_output",
        ],
    );
    // Jacobi breaks the loop with one step of delay.
    let (j, _) = ok(&[
        "run",
        ssd.to_str().unwrap(),
        "--stop",
        "0.2",
        "--step",
        "0.1",
        "--jacobi",
    ]);
    assert!(j.contains("Jacobi"), "{j}");
}

/// Feedthrough.fmu with its modelDescription.xml edited: flags and what other exporters write.
fn variant(src: &str, dir: &Path, name: &str, edit: impl Fn(&str) -> String) -> String {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let path = dir.join(format!("{name}.fmu"));
    let mut w = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    for i in 0..zip.len() {
        let mut e = zip.by_index(i).unwrap();
        let entry = e.name().unwrap().to_string();
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut e, &mut bytes).unwrap();
        if entry == "modelDescription.xml" {
            bytes = edit(&String::from_utf8(bytes).unwrap()).into_bytes();
        }
        if e.is_dir() {
            w.add_directory(entry, zip::write::SimpleFileOptions::default())
                .unwrap();
        } else {
            w.start_file(entry, zip::write::SimpleFileOptions::default())
                .unwrap();
            w.write_all(&bytes).unwrap();
        }
    }
    w.finish().unwrap();
    path.display().to_string()
}

#[test]
fn capability_flags_are_honoured() {
    let ft = feedthrough!();
    let dir = tempfile::tempdir().unwrap();
    let two = |fmu: &str| {
        format!(
            r#"<ssd:System name="T"><ssd:Elements>{}{}</ssd:Elements></ssd:System>"#,
            component("a", fmu, ""),
            component("b", fmu, "")
        )
    };
    let once = variant(&ft, dir.path(), "Once", |x| {
        x.replacen(
            "<CoSimulation",
            r#"<CoSimulation canBeInstantiatedOnlyOncePerProcess="true""#,
            1,
        )
    });
    let ssd = system(dir.path(), &two(&once));
    refused(
        &["run", ssd.to_str().unwrap(), "--stop", "0.2"],
        &[
            "components a and b",
            "canBeInstantiatedOnlyOncePerProcess=\"true\"",
        ],
    );
    let fixed = variant(&ft, dir.path(), "Fixed", |x| {
        x.replace(
            r#"canHandleVariableCommunicationStepSize="true""#,
            r#"canHandleVariableCommunicationStepSize="false""#,
        )
    });
    let ssd = system(
        dir.path(),
        &format!(
            r#"<ssd:System name="T"><ssd:Elements>{}</ssd:Elements></ssd:System>"#,
            component("a", &fixed, "")
        ),
    );
    refused(
        &["run", ssd.to_str().unwrap(), "--stop", "1", "--step", "0.3"],
        &[
            "canHandleVariableCommunicationStepSize=\"false\"",
            "a (Feedthrough)",
        ],
    );
    ok(&[
        "run",
        ssd.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.25",
    ]);
    let tool = variant(&ft, dir.path(), "Tool", |x| {
        x.replacen(
            "<CoSimulation",
            r#"<CoSimulation needsExecutionTool="true""#,
            1,
        )
    });
    let ssd = system(
        dir.path(),
        &format!(
            r#"<ssd:System name="T"><ssd:Elements>{}</ssd:Elements></ssd:System>"#,
            component("a", &tool, "")
        ),
    );
    let (_, err) = ok(&["run", ssd.to_str().unwrap(), "--stop", "0.2"]);
    assert!(err.contains("needsExecutionTool"), "{err}");
}

#[test]
fn model_descriptions_other_exporters_write_load() {
    let ft = feedthrough!();
    let dir = tempfile::tempdir().unwrap();
    let dymola = variant(&ft, dir.path(), "Dymola", |x| {
        x.replacen(
            "<fmiModelDescription",
            r#"<fmiModelDescription xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" author="A. Modeler" xsi:noNamespaceSchemaLocation="fmiModelDescription.xsd""#,
            1,
        )
        .replacen(
            "<ModelVariables>",
            r#"<VendorAnnotations><Tool name="Dymola"><x a="1"/></Tool></VendorAnnotations><ModelVariables>"#,
            1,
        )
    });
    let ssd = system(
        dir.path(),
        &format!(
            r#"<ssd:System name="T"><ssd:Elements>{}</ssd:Elements></ssd:System>"#,
            component(
                "a",
                &dymola,
                &values(&[("Float64_continuous_input", "Real", "3")])
            )
        ),
    );
    let out = dir.path().join("d.csv");
    run_to_csv(&ssd, &out, &["--record", "a.Float64_continuous_output"]);
    let (h, rows) = read_csv(&out);
    assert_eq!(column(&h, &rows, "a.Float64_continuous_output")[0], "3.0");
    let (insp, _) = ok(&["inspect", &dymola]);
    assert!(
        insp.contains(
            "| Enumeration_input | Enumeration Option (Option 1=1, Option 2=2) | input | discrete |"
        ),
        "{insp}"
    );
    // Broken ones name the problem.
    let broken = variant(&ft, dir.path(), "Broken", |x| {
        x.replace(
            r#"<Unknown index="7" dependencies="6" dependenciesKind="constant"/>"#,
            r#"<Unknown index="6"/>"#,
        )
    });
    refused(
        &["inspect", &broken],
        &["<Unknown index=\"6\"> names Float64_discrete_input, which is input, not an output"],
    );
}

#[test]
fn reference_fmus_run_alone() {
    let dir = tempfile::tempdir().unwrap();
    for (name, stop, step, column_name) in [
        ("Dahlquist", "10", "0.1", "x"),
        ("VanDerPol", "20", "0.01", "x0"),
        ("BouncingBall", "3", "0.01", "h"),
        ("Stair", "10", "0.2", "counter"),
    ] {
        let fmu = thirdparty!(&format!("reference-fmus/{name}.fmu"));
        let ssd = system(
            dir.path(),
            &format!(
                r#"<ssd:System name="T"><ssd:Elements>{}</ssd:Elements></ssd:System>"#,
                component("m", &fmu, "")
            ),
        );
        let out = dir.path().join(format!("{name}.csv"));
        ok(&[
            "run",
            ssd.to_str().unwrap(),
            "--stop",
            stop,
            "--step",
            step,
            "--out",
            out.to_str().unwrap(),
        ]);
        let (h, rows) = read_csv(&out);
        let last: f64 = rows.last().unwrap()[0].parse().unwrap();
        if name == "Stair" {
            // Stair ends the simulation itself when its counter reaches 10 (t = 9).
            assert_eq!(last, 8.8);
            assert_eq!(column(&h, &rows, "m.counter").last(), Some(&"9"));
        } else {
            assert_eq!(last, stop.parse::<f64>().unwrap());
        }
        assert!(column(&h, &rows, &format!("m.{column_name}")).len() == rows.len());
    }
}

#[test]
fn the_quarter_truck_keeps_its_osp_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let params = |mass: &str| {
        values(&[
            ("mass", "Real", mass),
            ("solverType", "String", "Euler"),
            ("timeStep", "Real", "1e-5"),
        ])
    };
    let body = format!(
        r#"<ssd:System name="truck"><ssd:Elements>{}{}</ssd:Elements><ssd:Connections>{}{}</ssd:Connections></ssd:System>"#,
        component(
            "chassis",
            &thirdparty!("osp-quarter-truck/Chassis.fmu"),
            &params("400")
        ),
        component(
            "wheel",
            &thirdparty!("osp-quarter-truck/Wheel.fmu"),
            &params("40")
        ),
        connection("chassis", "velocity", "wheel", "in_vel", ""),
        connection("wheel", "out_spring_damper_f", "chassis", "force", ""),
    );
    let ssd = system(dir.path(), &body);
    let out = dir.path().join("truck.csv");
    let (stdout, stderr) = ok(&[
        "run",
        ssd.to_str().unwrap(),
        "--stop",
        "0.1",
        "--step",
        "1e-4",
        "--out",
        out.to_str().unwrap(),
        "--record",
        "chassis.solverType,wheel.mass,chassis.position",
        "--strict",
    ]);
    // Outputs without `dependencies`: the two-way connection is an assumed loop, solved.
    assert!(stdout.contains("order: {chassis, wheel}"), "{stdout}");
    assert!(stdout.contains("2.00 iterations on average"), "{stdout}");
    assert!(!stderr.contains("not held"), "{stderr}");
    let (h, rows) = read_csv(&out);
    assert!(
        column(&h, &rows, "chassis.solverType")
            .iter()
            .all(|s| *s == "Euler")
    );
    assert!(column(&h, &rows, "wheel.mass").iter().all(|s| *s == "40.0"));
    assert_eq!(rows.len(), 1001);
}

#[test]
fn a_loop_through_every_type_settles_on_its_fixed_point() {
    let dir = tempfile::tempdir().unwrap();
    let ft = feedthrough!();
    // a -> b plain; b -> a through a transformation whose fixed point is known.
    let back = [
        r#"<ssc:LinearTransformation factor="0.5" offset="1"/>"#,
        "",
        r#"<ssc:IntegerMappingTransformation><ssc:MapEntry source="0" target="5"/></ssc:IntegerMappingTransformation>"#,
        r#"<ssc:BooleanMappingTransformation><ssc:MapEntry source="false" target="true"/></ssc:BooleanMappingTransformation>"#,
        "",
        r#"<ssc:EnumerationMappingTransformation><ssc:MapEntry source="Option 1" target="Option 2"/></ssc:EnumerationMappingTransformation>"#,
    ];
    let mut conns = String::new();
    for ((o, i), t) in TYPES.iter().zip(back) {
        conns.push_str(&connection("a", o, "b", i, ""));
        conns.push_str(&connection("b", o, "a", i, t));
    }
    let ssd = system(
        dir.path(),
        &format!(
            r#"<ssd:System name="T"><ssd:Elements>{}{}</ssd:Elements><ssd:Connections>{conns}</ssd:Connections></ssd:System>"#,
            component(
                "a",
                &ft,
                &values(&[("Float64_discrete_input", "Real", "4")])
            ),
            component("b", &ft, "")
        ),
    );
    let out = dir.path().join("loop.csv");
    let record: Vec<String> = TYPES.iter().map(|(o, _)| format!("a.{o}")).collect();
    let (stdout, _) = run_to_csv(&ssd, &out, &["--record", &record.join(",")]);
    assert!(stdout.contains("order: {a, b}"), "{stdout}");
    let (h, rows) = read_csv(&out);
    let last = |c: &str| column(&h, &rows, c).last().unwrap().to_string();
    let x: f64 = last("a.Float64_continuous_output").parse().unwrap();
    assert!((x - 2.0).abs() < 1e-9, "x = 0.5 x + 1: {x}");
    // Plain Real, String: the first guess (b's outputs, from its start values) is already a fixed point.
    assert_eq!(last("a.Float64_discrete_output"), "0.0");
    assert_eq!(last("a.String_output"), "Set me!");
    assert_eq!(last("a.Int32_output"), "5");
    assert_eq!(last("a.Boolean_output"), "1");
    assert_eq!(last("a.Enumeration_output"), "2");
}

#[test]
fn bad_systems_exit_with_a_message_never_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ft = feedthrough!();
    let one = |inner: &str, extra: &str| {
        format!(
            r#"<ssd:System name="T"><ssd:Elements>{}</ssd:Elements>{extra}</ssd:System>"#,
            component("a", &ft, inner)
        )
    };
    write(d, "bad.ssv", "<ssv:ParameterSet><oops");
    write(d, "bad.ssm", "<ssm:ParameterMapping");
    write(
        d,
        "good.ssv",
        r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="v"><ssv:Parameters/></ssv:ParameterSet>"#,
    );
    let cases: Vec<(String, &str)> = vec![
        (
            format!("{HEAD}<ssd:System name=\"T\"><ssd:Elements>"),
            "not well-formed XML",
        ),
        (
            one(
                r#"<ssd:ParameterBindings><ssd:ParameterBinding source="bad.ssv"/></ssd:ParameterBindings>"#,
                "",
            ),
            "bad.ssv is not well-formed XML",
        ),
        (
            one(
                r#"<ssd:ParameterBindings><ssd:ParameterBinding source="good.ssv"><ssd:ParameterMapping source="bad.ssm"/></ssd:ParameterBinding></ssd:ParameterBindings>"#,
                "",
            ),
            "bad.ssm is not well-formed XML",
        ),
        (
            one(
                r#"<ssd:ParameterBindings><ssd:ParameterBinding source="missing.ssv"/></ssd:ParameterBindings>"#,
                "",
            ),
            "missing.ssv",
        ),
        (
            one(
                "",
                r#"<ssd:Connections><ssd:Connection startElement="ghost" startConnector="y" endElement="a" endConnector="Int32_input"/></ssd:Connections>"#,
            ),
            "startElement=\"ghost\", which is no element",
        ),
        (
            one(
                "",
                r#"<ssd:Connections><ssd:Connection startConnector="nope" endElement="a" endConnector="Int32_input"/></ssd:Connections>"#,
            ),
            "root system connector nope is not declared",
        ),
        (
            one(
                "",
                r#"<ssd:Connections><ssd:Connection startElement="a" startConnector="nope" endElement="a" endConnector="Int32_input"/></ssd:Connections>"#,
            ),
            "unknown variable `a.nope`",
        ),
        (
            one(
                "",
                r#"<ssd:Connections><ssd:Connection startElement="a" startConnector="Int32_output" endElement="a" endConnector="Int32_input"><ssc:SplineTransformation/></ssd:Connection></ssd:Connections>"#,
            ),
            "<SplineTransformation> is not supported",
        ),
        (
            one(
                r#"<ssd:Connectors><ssd:Connector name="Int32_input" kind="parameter"/></ssd:Connectors>"#,
                "",
            ),
            "declared kind=\"parameter\" but the FMU's variable is causality=\"input\"",
        ),
        (
            format!(
                r#"<ssd:System name="T"><ssd:Elements>{}</ssd:Elements></ssd:System>"#,
                component("a", "/nowhere/X.fmu", "")
            ),
            "FMU file /nowhere/X.fmu does not exist",
        ),
        (
            one("", "<ssd:SignalDictionaries/>"),
            "<SignalDictionaries> is not supported",
        ),
    ];
    for (i, (body, expect)) in cases.iter().enumerate() {
        let text = if body.starts_with("<ssd:SystemStructureDescription") {
            body.clone()
        } else {
            format!("{HEAD}{body}{TAIL}")
        };
        let path = write(d, &format!("bad{i}.ssd"), &text);
        let err = refused(
            &[
                "run",
                path.to_str().unwrap(),
                "--stop",
                "1",
                "--out",
                d.join("o.csv").to_str().unwrap(),
            ],
            &[expect],
        );
        assert!(!d.join("o.csv").exists(), "case {i} wrote a CSV: {err}");
    }
    // An archive whose entries climb out.
    let evil = d.join("evil.ssp");
    let mut w = zip::ZipWriter::new(std::fs::File::create(&evil).unwrap());
    w.start_file(
        "SystemStructure.ssd",
        zip::write::SimpleFileOptions::default(),
    )
    .unwrap();
    w.write_all(one("", "").as_bytes()).unwrap();
    w.start_file(
        "../../../tmp/owned",
        zip::write::SimpleFileOptions::default(),
    )
    .unwrap();
    w.write_all(b"x").unwrap();
    w.finish().unwrap();
    refused(
        &["run", evil.to_str().unwrap(), "--stop", "1"],
        &["climbs out of the archive", "refusing to unpack it"],
    );
    refused(
        &["inspect", d.join("bad.ssv").to_str().unwrap()],
        &["expected an FMU, an SSP archive or an SSD file"],
    );
}

#[test]
fn an_ssp_archive_carries_its_fmus_and_parameter_files() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = dir.path().join("packed.ssp");
    let ssd = format!(
        r#"{HEAD}<ssd:System name="T"><ssd:Elements>{}</ssd:Elements></ssd:System>{TAIL}"#,
        component(
            "a",
            "resources/Feedthrough.fmu",
            r#"<ssd:ParameterBindings><ssd:ParameterBinding source="resources/a.ssv"/></ssd:ParameterBindings>"#
        )
    );
    let ssv = r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="a"><ssv:Parameters><ssv:Parameter name="Int32_input"><ssv:Integer value="42"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>"#;
    let mut w = zip::ZipWriter::new(std::fs::File::create(&ssp).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    w.start_file("SystemStructure.ssd", options).unwrap();
    w.write_all(ssd.as_bytes()).unwrap();
    w.start_file("resources/a.ssv", options).unwrap();
    w.write_all(ssv.as_bytes()).unwrap();
    w.start_file("resources/Feedthrough.fmu", options).unwrap();
    w.write_all(&std::fs::read(feedthrough!()).unwrap())
        .unwrap();
    w.finish().unwrap();
    let out = dir.path().join("p.csv");
    run_to_csv(&ssp, &out, &["--record", "a.Int32_output"]);
    let (h, rows) = read_csv(&out);
    assert_eq!(column(&h, &rows, "a.Int32_output"), ["42", "42", "42"]);
}

/// What other tools write and run: units that cannot be converted pass unconverted with a
/// warning naming the connection or parameter and both units; identical names need no
/// definition; an empty startElement/endElement is the system itself.
#[test]
fn units_without_definitions_pass_with_a_warning_and_empty_elements_mean_the_system() {
    let dir = tempfile::tempdir().unwrap();
    let ft = feedthrough!();
    let connector = |name: &str, kind: &str, unit: &str| {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(r#" unit="{unit}""#)
        };
        format!(r#"<ssd:Connector name="{name}" kind="{kind}"><ssc:Real{unit}/></ssd:Connector>"#)
    };
    let a = component(
        "a",
        &ft,
        &format!(
            "<ssd:Connectors>{}{}</ssd:Connectors>",
            connector("Float64_continuous_output", "output", "L/min"),
            connector("Float64_discrete_output", "output", "bar"),
        ),
    );
    let b = component(
        "b",
        &ft,
        &format!(
            "<ssd:Connectors>{}{}{}</ssd:Connectors>",
            connector("Float64_continuous_input", "input", ""),
            connector("Float64_discrete_input", "input", "bar"),
            connector("Float64_tunable_parameter", "parameter", "m"),
        ),
    );
    // The root system's parameter, in `[m]`, bound to b's parameter in `m`: no definitions.
    let parameter = r#"<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters><ssv:Parameter name="b.Float64_tunable_parameter"><ssv:Real value="7" unit="[m]"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"#;
    let conns = connection(
        "a",
        "Float64_continuous_output",
        "b",
        "Float64_continuous_input",
        "",
    ) + &connection("a", "Float64_discrete_output", "b", "Float64_discrete_input", "")
        // OMSimulator's way to name the system's own connector: an empty element.
        + r#"<ssd:Connection startElement="" startConnector="level" endElement="a" endConnector="Float64_continuous_input"/>"#;
    let body = format!(
        r#"<ssd:System name="T"><ssd:Connectors><ssd:Connector name="level" kind="parameter"><ssc:Real/></ssd:Connector></ssd:Connectors><ssd:Elements>{a}{b}</ssd:Elements><ssd:Connections>{conns}</ssd:Connections>{}</ssd:System>"#,
        parameter.replace(
            "</ssv:Parameters>",
            r#"<ssv:Parameter name="level"><ssv:Real value="2.5"/></ssv:Parameter></ssv:Parameters>"#
        )
    );
    let out = dir.path().join("u.csv");
    let (_, err) = run_to_csv(
        &system(dir.path(), &body),
        &out,
        &[
            "--record",
            "b.Float64_continuous_output,b.Float64_tunable_parameter",
        ],
    );
    assert!(
        err.contains("connection a.Float64_continuous_output -> b.Float64_continuous_input: unit `L/min` into no unit: one end has no unit, so the value passes unconverted"),
        "{err}"
    );
    assert!(
        err.contains("parameter b.Float64_tunable_parameter")
            && err.contains("unit `[m]` into `m`: `[m]` has no definition (no BaseUnit), so the value passes unconverted"),
        "{err}"
    );
    assert!(
        !err.contains("`bar`"),
        "identical names need no conversion: {err}"
    );
    let (h, rows) = read_csv(&out);
    // The system connector's 2.5 reached a's input through the empty startElement, and passed
    // unconverted from L/min into b.
    assert_eq!(column(&h, &rows, "b.Float64_continuous_output")[1], "2.5");
    assert_eq!(column(&h, &rows, "b.Float64_tunable_parameter")[0], "7.0");
}
