//! The 34 common and Co-Simulation functions of one FMU (of the 44 it exports) as C function pointers, as an importer sees them after
//! `dlsym`, plus the facts from its model description the fuzzer needs.

use fmi_export::fmi2::ffi::*;
use std::ffi::c_char;

type Get<T> = unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut T) -> fmi2Status;
type Set<T> = unsafe extern "C" fn(fmi2Component, *const u32, usize, *const T) -> fmi2Status;
type Status<T> = unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut T) -> fmi2Status;
type Simple = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type Derivatives<T> =
    unsafe extern "C" fn(fmi2Component, *const u32, usize, *const fmi2Integer, T) -> fmi2Status;

pub struct Api {
    pub guid: &'static str,
    /// The FMU offers Model Exchange as well, so fmi2Instantiate may accept that kind.
    pub model_exchange: bool,
    pub value_references: Vec<u32>,
    /// The Reals a successful step guarantees finite: all but the state derivatives, which can
    /// overflow where the configuration stays finite (the exact step is a closed form, the rate a
    /// product of inputs and parameters); such a read is refused with the reason.
    pub real_references: Vec<u32>,
    pub types_platform: extern "C" fn() -> *const c_char,
    pub version: extern "C" fn() -> *const c_char,
    pub set_debug_logging:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status,
    pub instantiate: unsafe extern "C" fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    pub free_instance: unsafe extern "C" fn(fmi2Component),
    pub setup_experiment: unsafe extern "C" fn(
        fmi2Component,
        fmi2Boolean,
        fmi2Real,
        fmi2Real,
        fmi2Boolean,
        fmi2Real,
    ) -> fmi2Status,
    pub enter_initialization_mode: Simple,
    pub exit_initialization_mode: Simple,
    pub terminate: Simple,
    pub reset: Simple,
    pub get_real: Get<fmi2Real>,
    pub get_integer: Get<fmi2Integer>,
    pub get_boolean: Get<fmi2Boolean>,
    pub get_string: Get<fmi2String>,
    pub set_real: Set<fmi2Real>,
    pub set_integer: Set<fmi2Integer>,
    pub set_boolean: Set<fmi2Boolean>,
    pub set_string: Set<fmi2String>,
    pub get_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub set_fmu_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    pub free_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub serialized_fmu_state_size:
        unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    pub serialize_fmu_state:
        unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status,
    pub deserialize_fmu_state: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2Byte,
        usize,
        *mut fmi2FMUstate,
    ) -> fmi2Status,
    pub get_directional_derivative: unsafe extern "C" fn(
        fmi2Component,
        *const u32,
        usize,
        *const u32,
        usize,
        *const fmi2Real,
        *mut fmi2Real,
    ) -> fmi2Status,
    pub set_real_input_derivatives: Derivatives<*const fmi2Real>,
    pub get_real_output_derivatives: Derivatives<*mut fmi2Real>,
    pub do_step: unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status,
    pub cancel_step: Simple,
    pub get_status: Status<fmi2Status>,
    pub get_real_status: Status<fmi2Real>,
    pub get_integer_status: Status<fmi2Integer>,
    pub get_boolean_status: Status<fmi2Boolean>,
    pub get_string_status: Status<fmi2String>,
}

/// `api!(exports_module, ModelType)`: the table for the `export_fmi2!` functions of one model.
#[macro_export]
macro_rules! api {
    ($e:ident, $model:ty) => {{
        let info = <$model as fmi_export::Model>::info();
        $crate::Api {
            guid: info.guid(),
            model_exchange: info.model_exchange,
            value_references: info.variables.iter().map(|v| v.value_reference).collect(),
            real_references: info
                .variables
                .iter()
                .filter(|v| v.value_type() == fmi_export::Type::Real && v.derivative_of.is_none())
                .map(|v| v.value_reference)
                .collect(),
            types_platform: $e::fmi2GetTypesPlatform,
            version: $e::fmi2GetVersion,
            set_debug_logging: $e::fmi2SetDebugLogging,
            instantiate: $e::fmi2Instantiate,
            free_instance: $e::fmi2FreeInstance,
            setup_experiment: $e::fmi2SetupExperiment,
            enter_initialization_mode: $e::fmi2EnterInitializationMode,
            exit_initialization_mode: $e::fmi2ExitInitializationMode,
            terminate: $e::fmi2Terminate,
            reset: $e::fmi2Reset,
            get_real: $e::fmi2GetReal,
            get_integer: $e::fmi2GetInteger,
            get_boolean: $e::fmi2GetBoolean,
            get_string: $e::fmi2GetString,
            set_real: $e::fmi2SetReal,
            set_integer: $e::fmi2SetInteger,
            set_boolean: $e::fmi2SetBoolean,
            set_string: $e::fmi2SetString,
            get_fmu_state: $e::fmi2GetFMUstate,
            set_fmu_state: $e::fmi2SetFMUstate,
            free_fmu_state: $e::fmi2FreeFMUstate,
            serialized_fmu_state_size: $e::fmi2SerializedFMUstateSize,
            serialize_fmu_state: $e::fmi2SerializeFMUstate,
            deserialize_fmu_state: $e::fmi2DeSerializeFMUstate,
            get_directional_derivative: $e::fmi2GetDirectionalDerivative,
            set_real_input_derivatives: $e::fmi2SetRealInputDerivatives,
            get_real_output_derivatives: $e::fmi2GetRealOutputDerivatives,
            do_step: $e::fmi2DoStep,
            cancel_step: $e::fmi2CancelStep,
            get_status: $e::fmi2GetStatus,
            get_real_status: $e::fmi2GetRealStatus,
            get_integer_status: $e::fmi2GetIntegerStatus,
            get_boolean_status: $e::fmi2GetBooleanStatus,
            get_string_status: $e::fmi2GetStringStatus,
        }
    }};
}
