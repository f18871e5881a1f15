//! One unpacked FMU: its modelDescription.xml and the binary of this platform, loaded with
//! `LoadLibrary`/`dlopen`, every function bound once. Statuses stay plain integers so that a
//! wrong answer is reported, not undefined behaviour.

use fmi_export::fmi2::ffi::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Integer,
    fmi2Real, fmi2StatusKind, fmi2String, fmi2Type, fmi2ValueReference,
};
use fmi_export::fmi2::testkit::{LogSink, callbacks};
use std::ffi::{CString, c_int};
use std::path::{Path, PathBuf};

pub type Status = c_int;
pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;

pub fn status_name(s: Status) -> String {
    match s {
        OK => "OK".into(),
        WARNING => "Warning".into(),
        DISCARD => "Discard".into(),
        ERROR => "Error".into(),
        FATAL => "Fatal".into(),
        5 => "Pending".into(),
        other => format!("invalid status {other}"),
    }
}

type C = fmi2Component;
type Vr = *const fmi2ValueReference;

macro_rules! functions {
    ($($field:ident: $name:literal => fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        /// The FMI 2.0 Co-Simulation functions, as the binary exports them.
        pub struct Api {
            $(pub $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
        }

        impl Api {
            /// # Safety
            /// `library` is an FMI 2.0 binary: each symbol has the standard's signature.
            unsafe fn bind(library: &libloading::Library) -> Result<Api, String> {
                Ok(Api {
                    $($field: unsafe {
                        *library
                            .get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(
                                concat!($name, "\0").as_bytes(),
                            )
                            .map_err(|e| format!("{}: {e}", $name))?
                    },)*
                })
            }
        }
    };
}

functions! {
    types_platform: "fmi2GetTypesPlatform" => fn() -> fmi2String;
    version: "fmi2GetVersion" => fn() -> fmi2String;
    set_debug_logging: "fmi2SetDebugLogging" => fn(C, fmi2Boolean, usize, *const fmi2String) -> Status;
    instantiate: "fmi2Instantiate" => fn(fmi2String, fmi2Type, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> C;
    free_instance: "fmi2FreeInstance" => fn(C);
    setup_experiment: "fmi2SetupExperiment" => fn(C, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> Status;
    enter_initialization_mode: "fmi2EnterInitializationMode" => fn(C) -> Status;
    exit_initialization_mode: "fmi2ExitInitializationMode" => fn(C) -> Status;
    terminate: "fmi2Terminate" => fn(C) -> Status;
    reset: "fmi2Reset" => fn(C) -> Status;
    get_real: "fmi2GetReal" => fn(C, Vr, usize, *mut fmi2Real) -> Status;
    get_integer: "fmi2GetInteger" => fn(C, Vr, usize, *mut fmi2Integer) -> Status;
    get_boolean: "fmi2GetBoolean" => fn(C, Vr, usize, *mut fmi2Boolean) -> Status;
    get_string: "fmi2GetString" => fn(C, Vr, usize, *mut fmi2String) -> Status;
    set_real: "fmi2SetReal" => fn(C, Vr, usize, *const fmi2Real) -> Status;
    set_integer: "fmi2SetInteger" => fn(C, Vr, usize, *const fmi2Integer) -> Status;
    set_boolean: "fmi2SetBoolean" => fn(C, Vr, usize, *const fmi2Boolean) -> Status;
    set_string: "fmi2SetString" => fn(C, Vr, usize, *const fmi2String) -> Status;
    get_fmu_state: "fmi2GetFMUstate" => fn(C, *mut fmi2FMUstate) -> Status;
    set_fmu_state: "fmi2SetFMUstate" => fn(C, fmi2FMUstate) -> Status;
    free_fmu_state: "fmi2FreeFMUstate" => fn(C, *mut fmi2FMUstate) -> Status;
    serialized_size: "fmi2SerializedFMUstateSize" => fn(C, fmi2FMUstate, *mut usize) -> Status;
    serialize: "fmi2SerializeFMUstate" => fn(C, fmi2FMUstate, *mut fmi2Byte, usize) -> Status;
    deserialize: "fmi2DeSerializeFMUstate" => fn(C, *const fmi2Byte, usize, *mut fmi2FMUstate) -> Status;
    get_directional_derivative: "fmi2GetDirectionalDerivative" => fn(C, Vr, usize, Vr, usize, *const fmi2Real, *mut fmi2Real) -> Status;
    set_real_input_derivatives: "fmi2SetRealInputDerivatives" => fn(C, Vr, usize, *const fmi2Integer, *const fmi2Real) -> Status;
    get_real_output_derivatives: "fmi2GetRealOutputDerivatives" => fn(C, Vr, usize, *const fmi2Integer, *mut fmi2Real) -> Status;
    do_step: "fmi2DoStep" => fn(C, fmi2Real, fmi2Real, fmi2Boolean) -> Status;
    cancel_step: "fmi2CancelStep" => fn(C) -> Status;
    get_status: "fmi2GetStatus" => fn(C, fmi2StatusKind, *mut c_int) -> Status;
    get_real_status: "fmi2GetRealStatus" => fn(C, fmi2StatusKind, *mut fmi2Real) -> Status;
    get_integer_status: "fmi2GetIntegerStatus" => fn(C, fmi2StatusKind, *mut fmi2Integer) -> Status;
    get_boolean_status: "fmi2GetBooleanStatus" => fn(C, fmi2StatusKind, *mut fmi2Boolean) -> Status;
    get_string_status: "fmi2GetStringStatus" => fn(C, fmi2StatusKind, *mut fmi2String) -> Status;
}

/// A variable of the model description.
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: String,
    pub type_name: String,
}

pub struct Fmu {
    pub guid: String,
    pub model_identifier: String,
    /// The model description offers Model Exchange too.
    pub model_exchange: bool,
    /// `providesDirectionalDerivative="true"` on `<CoSimulation>`.
    pub directional_derivatives: bool,
    pub variables: Vec<Variable>,
    pub resource_uri: String,
    pub api: Api,
    _library: libloading::Library,
}

/// The binary folder and file name of this platform, as FMI 2.0 section 2.3 names them.
pub fn binary_path(dir: &Path, model_identifier: &str) -> PathBuf {
    if cfg!(windows) {
        dir.join("binaries/win64")
            .join(format!("{model_identifier}.dll"))
    } else {
        dir.join("binaries/linux64")
            .join(format!("{model_identifier}.so"))
    }
}

/// `file:` URI of a local directory: `file:///C:/dir` on Windows, `file:///dir` elsewhere.
pub fn file_uri(dir: &Path) -> String {
    let text = dir.to_string_lossy().replace('\\', "/");
    let text = text.strip_prefix("//?/").unwrap_or(&text);
    let mut out = String::from("file://");
    if !text.starts_with('/') {
        out.push('/');
    }
    for b in text.bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' | b'~' | b':' => {
                out.push(b as char)
            }
            _ => out.push_str(&format!("%{b:02X}")),
        }
    }
    out
}

impl Fmu {
    pub fn load(dir: &Path) -> Result<Fmu, String> {
        let xml_path = dir.join("modelDescription.xml");
        let xml = std::fs::read_to_string(&xml_path)
            .map_err(|e| format!("{}: {e}", xml_path.display()))?;
        let doc = roxmltree::Document::parse(&xml).map_err(|e| e.to_string())?;
        let root = doc.root_element();
        let guid = root.attribute("guid").ok_or("no guid")?.to_string();
        let model_identifier = root
            .children()
            .find(|n| n.has_tag_name("CoSimulation"))
            .and_then(|n| n.attribute("modelIdentifier"))
            .ok_or("no CoSimulation modelIdentifier")?
            .to_string();
        let model_exchange = root.children().any(|n| n.has_tag_name("ModelExchange"));
        let directional_derivatives = root
            .children()
            .find(|n| n.has_tag_name("CoSimulation"))
            .and_then(|n| n.attribute("providesDirectionalDerivative"))
            == Some("true");
        let variables = root
            .descendants()
            .filter(|n| n.has_tag_name("ScalarVariable"))
            .filter_map(|v| {
                Some(Variable {
                    name: v.attribute("name")?.to_string(),
                    value_reference: v.attribute("valueReference")?.parse().ok()?,
                    causality: v.attribute("causality").unwrap_or("local").to_string(),
                    type_name: v
                        .children()
                        .find(|c| c.is_element())?
                        .tag_name()
                        .name()
                        .to_string(),
                })
            })
            .collect();
        let binary = binary_path(dir, &model_identifier);
        // SAFETY: loading an FMU binary runs its initialisers, as every importer does.
        let library = unsafe { libloading::Library::new(&binary) }
            .map_err(|e| format!("loading {}: {e}", binary.display()))?;
        let api = unsafe { Api::bind(&library) }?;
        let resources = std::fs::canonicalize(dir.join("resources"))
            .or_else(|_| std::fs::canonicalize(dir))
            .map_err(|e| e.to_string())?;
        Ok(Fmu {
            guid,
            model_identifier,
            model_exchange,
            directional_derivatives,
            variables,
            resource_uri: file_uri(&resources),
            api,
            _library: library,
        })
    }

    pub fn variable(&self, name: &str) -> &Variable {
        self.variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.model_identifier))
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.variable(name).value_reference
    }

    /// A new Co-Simulation instance with its own log.
    pub fn instantiate(&self, name: &str) -> Result<Instance<'_>, Vec<String>> {
        let guid = CString::new(self.guid.as_str()).expect("GUID");
        let uri = CString::new(self.resource_uri.as_str()).expect("URI");
        self.instantiate_with(
            name,
            fmi_export::fmi2::ffi::fmi2CoSimulation,
            Some(&guid),
            Some(&uri),
        )
    }

    pub fn instantiate_with(
        &self,
        name: &str,
        kind: fmi2Type,
        guid: Option<&CString>,
        resources: Option<&CString>,
    ) -> Result<Instance<'_>, Vec<String>> {
        let sink = Box::new(LogSink::default());
        let functions = Box::new(callbacks(&sink));
        let name = CString::new(name).expect("name");
        let p = |s: Option<&CString>| s.map_or(std::ptr::null(), |s| s.as_ptr());
        // SAFETY: valid strings, callbacks that outlive the instance (both boxed in it).
        let c = unsafe {
            (self.api.instantiate)(
                name.as_ptr(),
                kind,
                p(guid),
                p(resources),
                &*functions,
                0,
                1,
            )
        };
        let instance = Instance {
            fmu: self,
            c,
            sink,
            _functions: functions,
        };
        if c.is_null() {
            let log = instance.messages();
            std::mem::forget(instance);
            Err(log)
        } else {
            Ok(instance)
        }
    }
}

/// An FMU state handed out by an instance.
#[derive(Clone, Copy)]
pub struct FmuState(pub fmi2FMUstate);

/// One live instance; freed on drop.
pub struct Instance<'a> {
    pub fmu: &'a Fmu,
    pub c: fmi2Component,
    sink: Box<LogSink>,
    _functions: Box<fmi2CallbackFunctions>,
}

impl Instance<'_> {
    pub fn api(&self) -> &Api {
        &self.fmu.api
    }

    pub fn messages(&self) -> Vec<String> {
        self.sink.messages()
    }

    pub fn clear_log(&self) {
        self.sink.clear();
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> Status {
        unsafe {
            (self.api().setup_experiment)(
                self.c,
                0,
                0.0,
                start,
                stop.is_some() as c_int,
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_init(&self) -> Status {
        unsafe { (self.api().enter_initialization_mode)(self.c) }
    }

    pub fn exit_init(&self) -> Status {
        unsafe { (self.api().exit_initialization_mode)(self.c) }
    }

    pub fn terminate(&self) -> Status {
        unsafe { (self.api().terminate)(self.c) }
    }

    pub fn reset(&self) -> Status {
        unsafe { (self.api().reset)(self.c) }
    }

    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.api().set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn set_integers(&self, vrs: &[u32], values: &[i32]) -> Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.api().set_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_reals(&self, vrs: &[u32]) -> Result<Vec<f64>, Status> {
        let mut out = vec![f64::NAN; vrs.len()];
        match self.get_reals_into(vrs, &mut out) {
            OK => Ok(out),
            s => Err(s),
        }
    }

    /// `fmi2GetReal` into a caller's buffer (no allocation: the benchmarks use it).
    pub fn get_reals_into(&self, vrs: &[u32], out: &mut [f64]) -> Status {
        assert_eq!(vrs.len(), out.len());
        unsafe { (self.api().get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }

    pub fn do_step(&self, t: f64, h: f64) -> Status {
        unsafe { (self.api().do_step)(self.c, t, h, 1) }
    }

    pub fn get_state(&self) -> Result<FmuState, Status> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        match unsafe { (self.api().get_fmu_state)(self.c, &mut s) } {
            OK => Ok(FmuState(s)),
            e => Err(e),
        }
    }

    pub fn free_state(&self, s: FmuState) -> Status {
        let mut p = s.0;
        unsafe { (self.api().free_fmu_state)(self.c, &mut p) }
    }

    pub fn serialize(&self, s: FmuState) -> Result<Vec<u8>, Status> {
        let s = s.0;
        let mut size = 0usize;
        match unsafe { (self.api().serialized_size)(self.c, s, &mut size) } {
            OK => {}
            e => return Err(e),
        }
        let mut buf = vec![0u8; size];
        match unsafe { (self.api().serialize)(self.c, s, buf.as_mut_ptr() as *mut fmi2Byte, size) }
        {
            OK => Ok(buf),
            e => Err(e),
        }
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<FmuState, Status> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        match unsafe {
            (self.api().deserialize)(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut s,
            )
        } {
            OK => Ok(FmuState(s)),
            e => Err(e),
        }
    }

    /// The instance's current state serialized: what `fmi2GetFMUstate` + serialize give.
    pub fn snapshot(&self) -> Result<Vec<u8>, Status> {
        let s = self.get_state()?;
        let bytes = self.serialize(s);
        self.free_state(s);
        bytes
    }

    /// Restore a serialized state into this instance.
    pub fn restore(&self, bytes: &[u8]) -> Result<(), Status> {
        let s = self.deserialize(bytes)?;
        let status = unsafe { (self.api().set_fmu_state)(self.c, s.0) };
        self.free_state(s);
        match status {
            OK => Ok(()),
            e => Err(e),
        }
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        unsafe { (self.fmu.api.free_instance)(self.c) };
    }
}
