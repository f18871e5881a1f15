//! The FMI 3.0 functions of one FMU the harness calls, as C function pointers (as an importer
//! sees them after `dlsym`), and the facts from its variable table it needs.

use fmi_export::fmi3::ffi::*;
use std::ffi::c_char;

type I = fmi3Instance;
type Vr = *const fmi3ValueReference;
pub type Get<T> = unsafe extern "C" fn(I, Vr, usize, *mut T, usize) -> fmi3Status;
pub type Set<T> = unsafe extern "C" fn(I, Vr, usize, *const T, usize) -> fmi3Status;
pub type Simple = unsafe extern "C" fn(I) -> fmi3Status;
pub type Vector = unsafe extern "C" fn(I, *mut f64, usize) -> fmi3Status;
pub type Derivative =
    unsafe extern "C" fn(I, Vr, usize, Vr, usize, *const f64, usize, *mut f64, usize) -> fmi3Status;
pub type Clock = unsafe extern "C" fn(I, Vr, usize, *mut fmi3Clock) -> fmi3Status;
pub type SetClock = unsafe extern "C" fn(I, Vr, usize, *const fmi3Clock) -> fmi3Status;
pub type Interval =
    unsafe extern "C" fn(I, Vr, usize, *mut f64, *mut fmi3IntervalQualifier) -> fmi3Status;
pub type Shift = unsafe extern "C" fn(I, Vr, usize, *mut f64) -> fmi3Status;

pub struct Api3 {
    pub token: &'static str,
    pub model_exchange: bool,
    /// FMI 3.0 value references of every variable (time and the event indicators included).
    pub value_references: Vec<u32>,
    /// Those of the Float64 variables a successful step guarantees finite (all but the state
    /// derivatives, as for FMI 2.0).
    pub float64_references: Vec<u32>,
    pub states: usize,
    pub event_indicators: usize,
    /// The sample clock's value reference, and those of the inputs it clocks.
    pub clock: Option<u32>,
    pub clocked_inputs: Vec<u32>,
    pub version: extern "C" fn() -> *const c_char,
    pub set_debug_logging:
        unsafe extern "C" fn(I, fmi3Boolean, usize, *const fmi3String) -> fmi3Status,
    pub instantiate_cs: fmi3InstantiateCoSimulationTYPE,
    pub instantiate_me: fmi3InstantiateModelExchangeTYPE,
    pub free_instance: unsafe extern "C" fn(I),
    pub enter_initialization_mode:
        unsafe extern "C" fn(I, fmi3Boolean, f64, f64, fmi3Boolean, f64) -> fmi3Status,
    pub exit_initialization_mode: Simple,
    pub enter_event_mode: Simple,
    pub terminate: Simple,
    pub reset: Simple,
    pub get_float64: Get<f64>,
    pub set_float64: Set<f64>,
    pub get_int32: Get<i32>,
    pub set_int32: Set<i32>,
    pub get_boolean: Get<fmi3Boolean>,
    pub set_uint64: Set<u64>,
    pub get_clock: Clock,
    pub set_clock: SetClock,
    pub get_interval_decimal: Interval,
    pub get_shift_decimal: Shift,
    pub get_fmu_state: unsafe extern "C" fn(I, *mut fmi3FMUState) -> fmi3Status,
    pub set_fmu_state: unsafe extern "C" fn(I, fmi3FMUState) -> fmi3Status,
    pub free_fmu_state: unsafe extern "C" fn(I, *mut fmi3FMUState) -> fmi3Status,
    pub serialized_fmu_state_size: unsafe extern "C" fn(I, fmi3FMUState, *mut usize) -> fmi3Status,
    pub serialize_fmu_state: unsafe extern "C" fn(I, fmi3FMUState, *mut u8, usize) -> fmi3Status,
    pub deserialize_fmu_state:
        unsafe extern "C" fn(I, *const u8, usize, *mut fmi3FMUState) -> fmi3Status,
    pub directional: Derivative,
    pub adjoint: Derivative,
    pub do_step: unsafe extern "C" fn(
        I,
        f64,
        f64,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Boolean,
        *mut f64,
    ) -> fmi3Status,
    pub enter_step_mode: Simple,
    pub enter_configuration_mode: Simple,
    pub evaluate_discrete_states: Simple,
    pub update_discrete_states: unsafe extern "C" fn(
        I,
        *mut fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Boolean,
        *mut f64,
    ) -> fmi3Status,
    pub enter_continuous_time_mode: Simple,
    pub completed_integrator_step:
        unsafe extern "C" fn(I, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean) -> fmi3Status,
    pub set_time: unsafe extern "C" fn(I, f64) -> fmi3Status,
    pub set_continuous_states: unsafe extern "C" fn(I, *const f64, usize) -> fmi3Status,
    pub get_derivatives: Vector,
    pub get_event_indicators: Vector,
    pub get_continuous_states: Vector,
    pub get_nominals: Vector,
}

/// `api3!(fmi3_exports_module, ModelType)`: the table for the `export_fmi3!` functions of a model.
#[macro_export]
macro_rules! api3 {
    ($e:ident, $model:ty) => {{
        use fmi_export::fmi3::references::References;
        let info = <$model as fmi_export::Model>::info();
        let refs = References::of(info);
        let layout = info.layout().expect("a consistent table");
        let mut value_references: Vec<u32> = info.variables.iter().map(|v| refs.of_variable(v)).collect();
        value_references.push(refs.time());
        value_references.extend((0..info.event_indicators).map(|i| refs.indicator(i)));
        let clock = info.sample_clock.map(|_| refs.clock());
        value_references.extend(clock);
        $crate::fmi3::Api3 {
            token: info.guid(),
            model_exchange: info.model_exchange,
            float64_references: info
                .variables
                .iter()
                .filter(|v| v.value_type() == fmi_export::Type::Real && v.derivative_of.is_none())
                .map(|v| refs.of_variable(v))
                .collect(),
            value_references,
            states: layout.states.len(),
            event_indicators: info.event_indicators,
            clock,
            clocked_inputs: info
                .variables
                .iter()
                .filter(|v| v.causality == fmi_export::Causality::Input && clock.is_some())
                .map(|v| refs.of_variable(v))
                .collect(),
            version: $e::fmi3GetVersion,
            set_debug_logging: $e::fmi3SetDebugLogging,
            instantiate_cs: $e::fmi3InstantiateCoSimulation,
            instantiate_me: $e::fmi3InstantiateModelExchange,
            free_instance: $e::fmi3FreeInstance,
            enter_initialization_mode: $e::fmi3EnterInitializationMode,
            exit_initialization_mode: $e::fmi3ExitInitializationMode,
            enter_event_mode: $e::fmi3EnterEventMode,
            terminate: $e::fmi3Terminate,
            reset: $e::fmi3Reset,
            get_float64: $e::fmi3GetFloat64,
            set_float64: $e::fmi3SetFloat64,
            get_int32: $e::fmi3GetInt32,
            set_int32: $e::fmi3SetInt32,
            get_boolean: $e::fmi3GetBoolean,
            set_uint64: $e::fmi3SetUInt64,
            get_clock: $e::fmi3GetClock,
            set_clock: $e::fmi3SetClock,
            get_interval_decimal: $e::fmi3GetIntervalDecimal,
            get_shift_decimal: $e::fmi3GetShiftDecimal,
            get_fmu_state: $e::fmi3GetFMUState,
            set_fmu_state: $e::fmi3SetFMUState,
            free_fmu_state: $e::fmi3FreeFMUState,
            serialized_fmu_state_size: $e::fmi3SerializedFMUStateSize,
            serialize_fmu_state: $e::fmi3SerializeFMUState,
            deserialize_fmu_state: $e::fmi3DeserializeFMUState,
            directional: $e::fmi3GetDirectionalDerivative,
            adjoint: $e::fmi3GetAdjointDerivative,
            do_step: $e::fmi3DoStep,
            enter_step_mode: $e::fmi3EnterStepMode,
            enter_configuration_mode: $e::fmi3EnterConfigurationMode,
            evaluate_discrete_states: $e::fmi3EvaluateDiscreteStates,
            update_discrete_states: $e::fmi3UpdateDiscreteStates,
            enter_continuous_time_mode: $e::fmi3EnterContinuousTimeMode,
            completed_integrator_step: $e::fmi3CompletedIntegratorStep,
            set_time: $e::fmi3SetTime,
            set_continuous_states: $e::fmi3SetContinuousStates,
            get_derivatives: $e::fmi3GetContinuousStateDerivatives,
            get_event_indicators: $e::fmi3GetEventIndicators,
            get_continuous_states: $e::fmi3GetContinuousStates,
            get_nominals: $e::fmi3GetNominalsOfContinuousStates,
        }
    }};
}
