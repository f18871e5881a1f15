//! The model-description corpus: the third-party FMUs' own files and variants of them with what
//! other exporters write (extra attributes and elements, other prefixes, parts left out), and the
//! broken files that must be refused with the element and attribute named.

use super::*;
use std::path::PathBuf;

const XML: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="1" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="a" valueReference="2" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="b" valueReference="3" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="c" valueReference="4" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs>
    <Unknown index="3" dependencies=""/>
    <Unknown index="4" dependencies="2"/>
    <Unknown index="5"/>
  </Outputs></ModelStructure>
</fmiModelDescription>"#;

/// modelDescription.xml of the six FMI 2.0 Reference FMUs and the two truck FMUs, or `None`
/// (the calling test reported as skipped) when the test data is not available.
fn thirdparty_descriptions() -> Option<Vec<(String, String)>> {
    let mut found = Vec::new();
    let names = [
        "BouncingBall",
        "Dahlquist",
        "Feedthrough",
        "Resource",
        "Stair",
        "VanDerPol",
    ]
    .map(|n| format!("reference-fmus/{n}.fmu"))
    .into_iter()
    .chain([
        "osp-quarter-truck/Chassis.fmu".to_string(),
        "osp-quarter-truck/Wheel.fmu".to_string(),
    ]);
    for name in names {
        let path = testdata::require(&name)?;
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
        let mut text = String::new();
        std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut text)
            .unwrap();
        found.push((path.file_name().unwrap().to_string_lossy().into(), text));
    }
    Some(found)
}

#[test]
fn empty_and_missing_dependencies_differ() {
    let md = ModelDescription::parse(XML).unwrap();
    assert_eq!(md.outputs, vec![(2, vec![]), (3, vec![1]), (4, vec![0, 1])]);
    assert!(md.has_feedthrough_from(0) && md.has_feedthrough_from(1));
}

#[test]
fn reads_every_thirdparty_description() {
    let Some(descriptions) = thirdparty_descriptions() else {
        return;
    };
    for (name, xml) in descriptions {
        let md = ModelDescription::parse(&xml).unwrap_or_else(|e| panic!("{name}: {e:#}"));
        assert!(!md.variables.is_empty(), "{name}");
        // `fmpy validate` passes the Reference FMUs: so must our rules.
        if !name.starts_with("Chassis") && !name.starts_with("Wheel") {
            assert!(md.violations.is_empty(), "{name}: {:?}", md.violations);
        } else {
            eprintln!("{name}: {:?}", md.violations);
        }
        let ft = name == "Feedthrough.fmu";
        if ft {
            let e = md.index_of("Enumeration_input").unwrap();
            assert_eq!(md.variables[e].var_type, VarType::Enumeration);
            assert_eq!(
                md.enumeration("Option").unwrap().items,
                vec![("Option 1".to_string(), 1), ("Option 2".to_string(), 2)]
            );
            let s = md.index_of("String_input").unwrap();
            assert_eq!(md.variables[s].start.as_deref(), Some("Set me!"));
        }
        if name == "Chassis.fmu" {
            // Outputs without `dependencies`: they depend on the only input, force.
            let force = md.index_of("force").unwrap();
            let velocity = md.index_of("velocity").unwrap();
            assert_eq!(md.dependencies_of(velocity), &[force]);
            assert!(md.capabilities.can_handle_variable_step);
        }
    }
}

/// What other exporters add: Dymola's xsi namespace, vendor attributes and annotations, prefixed
/// elements, comments; and what they leave out.
#[test]
fn reads_what_other_exporters_write() {
    let Some(path) = testdata::require("reference-fmus/Feedthrough.fmu") else {
        return;
    };
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
    let mut feedthrough = String::new();
    std::io::Read::read_to_string(
        &mut zip.by_name("modelDescription.xml").unwrap(),
        &mut feedthrough,
    )
    .unwrap();
    let variants = [
        feedthrough.replacen(
            "<fmiModelDescription",
            r#"<fmiModelDescription xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="fmiModelDescription.xsd" author="someone" copyright="c" license="l" variableNamingConvention="structured" vendor:extra="1" xmlns:vendor="urn:vendor""#,
            1,
        ),
        feedthrough.replacen(
            "<ModelVariables>",
            r#"<VendorAnnotations><Tool name="Dymola"><Settings a="b"><x/></Settings></Tool></VendorAnnotations><!-- a comment --><ModelVariables>"#,
            1,
        ),
        feedthrough.replace(
            r#"causality="input">"#,
            r#"causality="input" canHandleMultipleSetPerTimeInstant="true" vendorFlag="x">"#,
        ),
        {
            // No ModelStructure at all: every output depends on every input.
            let start = feedthrough.find("<ModelStructure>").unwrap();
            let end = feedthrough.find("</ModelStructure>").unwrap() + "</ModelStructure>".len();
            format!("{}{}", &feedthrough[..start], &feedthrough[end..])
        },
        feedthrough
            .replace("<LogCategories>", "<LogCategories><!-- -->")
            .replace("<DefaultExperiment stopTime=\"2\"/>", ""),
        // A default namespace on the root (some exporters write one).
        feedthrough.replacen(
            "<fmiModelDescription",
            r#"<fmiModelDescription xmlns="urn:some-default""#,
            1,
        ),
    ];
    for (i, xml) in variants.iter().enumerate() {
        let md = ModelDescription::parse(xml).unwrap_or_else(|e| panic!("variant {i}: {e:#}"));
        assert_eq!(md.model_identifier, "Feedthrough", "variant {i}");
        assert_eq!(md.variables.len(), 15, "variant {i}");
    }
    let no_structure = ModelDescription::parse(&variants[3]).unwrap();
    let out = no_structure.index_of("Int32_output").unwrap();
    assert_eq!(no_structure.dependencies_of(out).len(), 6, "all six inputs");
}

#[test]
fn model_exchange_states_and_the_interface_choice() {
    let xml = XML
        .replace(
            r#"<CoSimulation modelIdentifier="m"/>"#,
            r#"<ModelExchange modelIdentifier="m_me"/>"#,
        )
        .replace(
            r#"causality="output"><Real/>"#,
            r#"causality="output"><Real derivative="1" nominal="2"/>"#,
        )
        .replace(
            "</Outputs>",
            r#"</Outputs><Derivatives><Unknown index="5"/><Unknown index="3"/></Derivatives>"#,
        )
        .replace(r#"guid="g""#, r#"guid="g" numberOfEventIndicators="3""#);
    let mut md = ModelDescription::parse(&xml).unwrap();
    assert_eq!(md.interface, Interface::ModelExchange);
    assert_eq!(md.model_identifier, "m_me");
    assert_eq!(md.states, vec![(0, 4), (0, 2)]);
    assert_eq!(md.number_of_event_indicators, 3);
    assert_eq!(md.variables[2].nominal, Some(2.0));
    let e = md.select(Interface::CoSimulation).unwrap_err();
    assert!(
        e.to_string()
            .contains("no <CoSimulation> element: it offers ModelExchange only"),
        "{e}"
    );
    let both = XML.replace(
        r#"<CoSimulation modelIdentifier="m"/>"#,
        r#"<ModelExchange modelIdentifier="m_me"/><CoSimulation modelIdentifier="m"/>"#,
    );
    let mut md = ModelDescription::parse(&both).unwrap();
    assert_eq!(
        (md.interface, md.model_identifier.as_str()),
        (Interface::CoSimulation, "m")
    );
    md.select(Interface::ModelExchange).unwrap();
    assert_eq!(md.model_identifier, "m_me");
    assert!(
        md.capabilities.can_handle_variable_step,
        "the master's solver takes any step"
    );
}

#[test]
fn refuses_what_is_broken_naming_it() {
    let cases: [(String, &str); 9] = [
        ("<x/>".into(), "root element is <x>"),
        (
            XML.replace(r#"<CoSimulation modelIdentifier="m"/>"#, ""),
            "neither a <CoSimulation> nor a <ModelExchange> element",
        ),
        (
            XML.replace(
                "</Outputs>",
                r#"</Outputs><Derivatives><Unknown index="3"/></Derivatives>"#,
            ),
            "names a, which has no derivative attribute",
        ),
        (
            XML.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="1.0""#),
            "cosim reads FMI 2.0 and 3.0; this FMU says fmiVersion=\"1.0\"",
        ),
        (
            XML.replace(r#"name="u" valueReference="0""#, r#"name="u""#),
            "variable u has no valueReference",
        ),
        (
            XML.replace(
                r#"<Unknown index="4" dependencies="2"/>"#,
                r#"<Unknown index="9"/>"#,
            ),
            "<Unknown index=\"9\"> names no variable",
        ),
        (
            XML.replace(
                r#"<Unknown index="4" dependencies="2"/>"#,
                r#"<Unknown index="1"/>"#,
            ),
            "names u, which is input, not an output",
        ),
        (
            XML.replace(r#"dependencies="2""#, r#"dependencies="2 17""#),
            "`17` names no variable",
        ),
        (
            XML.replace(
                r#"causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="b""#,
                r#"causality="output"><Float/></ScalarVariable>
    <ScalarVariable name="b""#,
            ),
            "variable a has no type element",
        ),
    ];
    for (xml, expect) in cases {
        let e = format!("{:#}", ModelDescription::parse(&xml).unwrap_err());
        assert!(e.contains(expect), "expected `{expect}` in: {e}");
    }
}

/// A model description with one variable written as `variable` (the rest fixed).
fn with_variable(variable: &str) -> String {
    format!(
        r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output"><Real/></ScalarVariable>
    {variable}
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>"#
    )
}

fn violations(variable: &str) -> Vec<String> {
    let md = ModelDescription::parse(&with_variable(variable)).unwrap();
    md.violations.iter().map(|v| v.to_string()).collect()
}

#[test]
fn fmi2_rules_with_a_clear_meaning_are_warnings_naming_variable_and_rule() {
    let cases = [
        (
            r#"<ScalarVariable name="k" valueReference="1" causality="parameter" variability="constant"><Real start="1"/></ScalarVariable>"#,
            r#"variable `k`: causality="parameter" with variability="constant" is not allowed (FMI 2.0, 2.2.7: constants are outputs or locals"#,
        ),
        (
            r#"<ScalarVariable name="n" valueReference="1" causality="output" variability="continuous"><Integer/></ScalarVariable>"#,
            "variable `n`: Integer variables are never continuous",
        ),
        (
            r#"<ScalarVariable name="u" valueReference="1" causality="input" initial="exact"><Real start="0"/></ScalarVariable>"#,
            r#"variable `u`: initial="exact" is not allowed with causality="input" with variability="continuous" (FMI 2.0 allows no initial attribute)"#,
        ),
        (
            r#"<ScalarVariable name="u" valueReference="1" causality="input"><Real/></ScalarVariable>"#,
            "variable `u`: causality=\"input\" with variability=\"continuous\" needs a start value",
        ),
        (
            r#"<ScalarVariable name="p" valueReference="1" causality="parameter" variability="fixed"><Real/></ScalarVariable>"#,
            "variable `p`: causality=\"parameter\" with variability=\"fixed\", initial=\"exact\" needs a start value",
        ),
        (
            r#"<ScalarVariable name="c" valueReference="1" causality="calculatedParameter" variability="fixed"><Real start="2"/></ScalarVariable>"#,
            "variable `c`: a start value is not allowed with causality=\"calculatedParameter\" with variability=\"fixed\", initial=\"calculated\"",
        ),
        (
            r#"<ScalarVariable name="z" valueReference="1" causality="output"><Real/></ScalarVariable>"#,
            "variable `z`: an output missing from ModelStructure/Outputs",
        ),
        (
            r#"<ScalarVariable name="d" valueReference="1" causality="local"><Real unit="furlong"/></ScalarVariable>"#,
            "variable `d`: unit `furlong` is not defined in UnitDefinitions",
        ),
    ];
    for (variable, expected) in cases {
        let found = violations(variable);
        assert!(
            found.iter().any(|v| v.contains(expected)),
            "expected `{expected}` in {found:?}"
        );
    }
    // A missing output is read as depending on every input (the safe order).
    let md = ModelDescription::parse(&with_variable(
        r#"<ScalarVariable name="z" valueReference="1" causality="output"><Real/></ScalarVariable>
           <ScalarVariable name="u" valueReference="2" causality="input"><Real start="0"/></ScalarVariable>"#,
    ))
    .unwrap();
    assert_eq!(md.dependencies_of(1), &[2]);
}

#[test]
fn fmi2_rules_apply_the_standards_defaults() {
    // No variability: continuous (2.2.7), which no Integer may be (Test-FMUs 0.0.1 Stair has such
    // an output; `fmpy validate` names it). Read as discrete.
    let found = violations(
        r#"<ScalarVariable name="counter" valueReference="1" causality="output"><Integer/></ScalarVariable>"#,
    );
    assert!(
        found.iter().any(|v| v.contains(
            "variable `counter`: Integer variables are never continuous (FMI 2.0, 2.2.7); read as discrete (continuous is FMI 2.0's default where no variability is given)"
        )),
        "{found:?}"
    );
    let md = ModelDescription::parse(&with_variable(
        r#"<ScalarVariable name="counter" valueReference="1" causality="output"><Integer/></ScalarVariable>"#,
    ))
    .unwrap();
    assert_eq!(md.variables[1].variability, Variability::Discrete);
    assert_eq!(md.variables[1].stated_variability, Variability::Continuous);
    // A parameter without variability is a continuous parameter, which the table forbids.
    let found = violations(
        r#"<ScalarVariable name="k" valueReference="1" causality="parameter"><Real start="1"/></ScalarVariable>"#,
    );
    assert!(
        found.iter().any(|v| v.contains(
            r#"variable `k`: causality="parameter" with variability="continuous" is not allowed"#
        )),
        "{found:?}"
    );
    // No causality: local; no initial: the table's default (local, continuous: calculated), which
    // allows no start value.
    let found = violations(
        r#"<ScalarVariable name="w" valueReference="1"><Real start="3"/></ScalarVariable>"#,
    );
    assert!(
        found.iter().any(|v| v.contains(
            r#"variable `w`: a start value is not allowed with causality="local" with variability="continuous", initial="calculated""#
        )),
        "{found:?}"
    );
    // What the defaults make valid stays valid: a Real output and a Real local without any of
    // the three attributes, a Boolean input stated discrete with its start.
    for fine in [
        r#"<ScalarVariable name="w" valueReference="1"><Real/></ScalarVariable>"#,
        r#"<ScalarVariable name="b" valueReference="1" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>"#,
    ] {
        assert_eq!(violations(fine), Vec::<String>::new(), "{fine}");
    }
}

#[test]
fn fmi2_rules_without_a_sound_reading_refuse_the_fmu() {
    let err = ModelDescription::parse(&with_variable(
        r#"<ScalarVariable name="u" valueReference="1" causality="input" variability="fixed"><Real start="0"/></ScalarVariable>"#,
    ))
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("cannot be read soundly")
            && err.contains("variable `u`: causality=\"input\" with variability=\"fixed\""),
        "{err}"
    );
}

#[test]
fn well_formed_descriptions_break_no_rule() {
    // Our own FMUs' published descriptions and the inline one above.
    for file in ["SpherePlant.xml", "SphereController.xml"] {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../modelDescription")
            .join(file);
        let md = ModelDescription::parse(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert!(md.violations.is_empty(), "{file}: {:?}", md.violations);
    }
    assert!(ModelDescription::parse(XML).unwrap().violations.is_empty());
}
