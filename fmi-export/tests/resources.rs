//! A resource location is checked, and a bad one warned of, only for a model that reads its
//! resources: every importer passes one (FMPy and OMSimulator the path of a `resources/` folder
//! that an FMU without resources does not have), and a model that reads none would warn at every
//! instantiation for nothing.
use fmi_export::codec::{DecodeError, Decoder, Encoder};
use fmi_export::fmi2::ffi::fmi2CoSimulation;
use fmi_export::fmi2::testkit::Slave;
use fmi_export::fmi3::testkit::Slave3;
use fmi_export::{Interface, Model, ModelInfo, Notes, Values, Variable};
use std::ffi::CStr;

static VARS: [Variable; 1] = [Variable::real_output(0, "y")];
static WITHOUT: ModelInfo = ModelInfo::new("NoResources", "reads no resources", &VARS, 1.0, 0.1);
static WITH: ModelInfo =
    ModelInfo::new("Resources", "reads its resources", &VARS, 1.0, 0.1).with_resources();

macro_rules! model {
    ($name:ident, $info:ident) => {
        #[derive(Clone)]
        struct $name;
        impl Model for $name {
            fn info() -> &'static ModelInfo {
                &$info
            }
            fn initialize(_: &mut Values, _: f64, _: &mut Notes) -> Result<Self, String> {
                Ok($name)
            }
            fn do_step(&mut self, _: &mut Values, _: f64, _: f64) -> Result<(), String> {
                Ok(())
            }
            fn encode(&self, _: &mut Encoder) {}
            fn decode(_: &mut Decoder, _: &Values) -> Result<Self, DecodeError> {
                Ok($name)
            }
        }
    };
}
model!(NoResources, WITHOUT);
model!(Resources, WITH);

/// A resourcePath as FMPy passes it for an FMU whose archive has no resources folder.
const MISSING: &CStr = c"/tmp/no-such-fmu-unpacked/resources/";

#[test]
fn fmi3_a_missing_resources_folder_is_a_warning_only_where_the_model_reads_resources() {
    let quiet = Slave3::<NoResources>::with_resource_path(Interface::CoSimulation, Some(MISSING));
    assert_eq!(quiet.log.messages(), Vec::<String>::new());
    let reader = Slave3::<Resources>::with_resource_path(Interface::CoSimulation, Some(MISSING));
    let said = reader.log.messages();
    assert!(
        said.iter().any(
            |m| m.contains("resourcePath /tmp/no-such-fmu-unpacked/resources/ is not a folder")
        ),
        "{said:?}"
    );
}

#[test]
fn fmi2_an_unreadable_resource_location_is_a_warning_only_where_the_model_reads_resources() {
    let uri = c"http://example.invalid/resources";
    let guid = |info: &'static ModelInfo| std::ffi::CString::new(info.guid()).unwrap();
    let quiet = Slave::<NoResources>::instantiate(
        Some(c"q"),
        fmi2CoSimulation,
        Some(&guid(&WITHOUT)),
        Some(uri),
    )
    .unwrap();
    assert_eq!(quiet.messages(), Vec::<String>::new());
    let reader = Slave::<Resources>::instantiate(
        Some(c"r"),
        fmi2CoSimulation,
        Some(&guid(&WITH)),
        Some(uri),
    )
    .unwrap();
    let said = reader.messages();
    assert!(
        said.iter()
            .any(|m| m.contains("fmi2Instantiate:") && m.contains("ignored")),
        "{said:?}"
    );
}
