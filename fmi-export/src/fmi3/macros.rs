//! `export_fmi3!`: every function of FMI 3.0 (common, Co-Simulation, Model Exchange, Scheduled
//! Execution) from a model type, beside the FMI 2.0 ones of `export_fmi2!`. One binary then serves
//! an FMI 2.0 and an FMI 3.0 FMU. The model crate keeps no `unsafe` of its own.

/// Export the FMI 3.0 functions of a model type from the calling cdylib crate.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        #[allow(clippy::missing_safety_doc, clippy::too_many_arguments, non_snake_case)]
        pub mod fmi3_exports {
            use super::*;
            use $crate::fmi3::ffi::*;
            use $crate::fmi3 as x;
            use $crate::state::Function as F;
            use ::std::ffi::c_char;
            type M = $model;
            type Vr = *const fmi3ValueReference;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                x::version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: fmi3Instance,
                on: fmi3Boolean,
                n: usize,
                categories: *const fmi3String,
            ) -> fmi3Status {
                unsafe { x::set_debug_logging::<M>(c, on, n, categories) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: fmi3String,
                token: fmi3String,
                resources: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                environment: fmi3InstanceEnvironment,
                log: fmi3LogMessageCallback,
            ) -> fmi3Instance {
                let r = x::Request {
                    function: "fmi3InstantiateModelExchange",
                    interface: $crate::Interface::ModelExchange,
                    instance_name: name,
                    token,
                    resource_path: resources,
                    logging_on,
                    environment,
                    log,
                };
                unsafe { x::instantiate::<M>(r, None) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: fmi3String,
                token: fmi3String,
                resources: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                event_mode_used: fmi3Boolean,
                _early_return_allowed: fmi3Boolean,
                _required: Vr,
                n_required: usize,
                environment: fmi3InstanceEnvironment,
                log: fmi3LogMessageCallback,
                _intermediate_update: fmi3IntermediateUpdateCallback,
            ) -> fmi3Instance {
                let r = x::Request {
                    function: "fmi3InstantiateCoSimulation",
                    interface: $crate::Interface::CoSimulation,
                    instance_name: name,
                    token,
                    resource_path: resources,
                    logging_on,
                    environment,
                    log,
                };
                let refusal = x::co_simulation_refusal(event_mode_used, n_required);
                unsafe { x::instantiate::<M>(r, refusal) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                name: fmi3String,
                token: fmi3String,
                resources: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                environment: fmi3InstanceEnvironment,
                log: fmi3LogMessageCallback,
                _clock_update: fmi3ClockUpdateCallback,
                _lock: fmi3LockPreemptionCallback,
                _unlock: fmi3UnlockPreemptionCallback,
            ) -> fmi3Instance {
                let r = x::Request {
                    function: "fmi3InstantiateScheduledExecution",
                    interface: $crate::Interface::CoSimulation,
                    instance_name: name,
                    token,
                    resource_path: resources,
                    logging_on,
                    environment,
                    log,
                };
                let refusal = Some("this FMU does not offer Scheduled Execution".to_string());
                unsafe { x::instantiate::<M>(r, refusal) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                unsafe { x::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                c: fmi3Instance,
                tolerance_defined: fmi3Boolean,
                tolerance: fmi3Float64,
                start: fmi3Float64,
                stop_defined: fmi3Boolean,
                stop: fmi3Float64,
            ) -> fmi3Status {
                unsafe {
                    x::enter_initialization_mode::<M>(
                        c,
                        tolerance_defined,
                        tolerance,
                        start,
                        stop_defined,
                        stop,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
                unsafe { x::exit_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status {
                unsafe { x::enter_event_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
                unsafe { x::terminate::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
                unsafe { x::reset::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: fmi3Instance,
                vr: Vr,
                nvr: usize,
                v: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::get_float64::<M>(c, vr, nvr, v, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: fmi3Instance,
                vr: Vr,
                nvr: usize,
                v: *const fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::set_float64::<M>(c, vr, nvr, v, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: fmi3Instance,
                vr: Vr,
                nvr: usize,
                v: *mut fmi3Int32,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::get_int32::<M>(c, vr, nvr, v, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: fmi3Instance,
                vr: Vr,
                nvr: usize,
                v: *const fmi3Int32,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::set_int32::<M>(c, vr, nvr, v, n) }
            }
            $crate::fmi3_no_variables! {
                fmi3GetFloat32(*mut f32) "Float32" GetValueFmi3;
                fmi3GetInt8(*mut i8) "Int8" GetValueFmi3;
                fmi3GetUInt8(*mut u8) "UInt8" GetValueFmi3;
                fmi3GetInt16(*mut i16) "Int16" GetValueFmi3;
                fmi3GetUInt16(*mut u16) "UInt16" GetValueFmi3;
                fmi3GetUInt32(*mut u32) "UInt32" GetValueFmi3;
                fmi3GetInt64(*mut i64) "Int64" GetValueFmi3;
                fmi3GetUInt64(*mut u64) "UInt64" GetValueFmi3;
                fmi3GetBoolean(*mut fmi3Boolean) "Boolean" GetValueFmi3;
                fmi3GetString(*mut fmi3String) "String" GetValueFmi3;
                fmi3SetFloat32(*const f32) "Float32" SetOther;
                fmi3SetInt8(*const i8) "Int8" SetOther;
                fmi3SetUInt8(*const u8) "UInt8" SetOther;
                fmi3SetInt16(*const i16) "Int16" SetOther;
                fmi3SetUInt16(*const u16) "UInt16" SetOther;
                fmi3SetUInt32(*const u32) "UInt32" SetOther;
                fmi3SetInt64(*const i64) "Int64" SetOther;
                fmi3SetUInt64(*const u64) "UInt64" SetOther;
                fmi3SetBoolean(*const fmi3Boolean) "Boolean" SetOther;
                fmi3SetString(*const fmi3String) "String" SetOther;
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: fmi3Instance,
                vr: Vr,
                nvr: usize,
                _sizes: *mut usize,
                _v: *mut fmi3Binary,
                n: usize,
            ) -> fmi3Status {
                let call = ("fmi3GetBinary", "Binary");
                unsafe { x::no_variables::<M>(c, call, F::GetValueFmi3, (vr, nvr), Some(n)) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: fmi3Instance,
                vr: Vr,
                nvr: usize,
                _sizes: *const usize,
                _v: *const fmi3Binary,
                n: usize,
            ) -> fmi3Status {
                let call = ("fmi3SetBinary", "Binary");
                unsafe { x::no_variables::<M>(c, call, F::SetOther, (vr, nvr), Some(n)) }
            }
            const DEPENDENCIES: &str =
                "the dependencies are in modelDescription.xml (providesPerElementDependencies=\"false\")";
            const STEP_MODE: &str = "this FMU has no Event Mode in Co-Simulation (hasEventMode=\"false\"): it is in Step Mode from fmi3ExitInitializationMode on";
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(c: fmi3Instance, vr: Vr, nvr: usize, v: *mut fmi3Clock) -> fmi3Status {
                unsafe { x::clocks::get_clock::<M>(c, vr, nvr, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(c: fmi3Instance, vr: Vr, nvr: usize, v: *const fmi3Clock) -> fmi3Status {
                unsafe { x::clocks::set_clock::<M>(c, vr, nvr, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(
                c: fmi3Instance,
                vr: Vr,
                nvr: usize,
                intervals: *mut fmi3Float64,
                qualifiers: *mut fmi3IntervalQualifier,
            ) -> fmi3Status {
                unsafe { x::clocks::get_interval_decimal::<M>(c, vr, nvr, intervals, qualifiers) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(c: fmi3Instance, vr: Vr, nvr: usize, shifts: *mut fmi3Float64) -> fmi3Status {
                unsafe { x::clocks::get_shift_decimal::<M>(c, vr, nvr, shifts) }
            }
            $crate::fmi3_clock_not_offered! {
                fmi3GetIntervalFraction(_counters: *mut u64, _resolutions: *mut u64, _qualifiers: *mut fmi3IntervalQualifier) => FRACTIONS;
                fmi3GetShiftFraction(_counters: *mut u64, _resolutions: *mut u64) => FRACTIONS;
                fmi3SetIntervalDecimal(_intervals: *const fmi3Float64) => SET_INTERVAL;
                fmi3SetIntervalFraction(_counters: *const u64, _resolutions: *const u64) => FRACTIONS;
                fmi3SetShiftDecimal(_shifts: *const fmi3Float64) => SET_SHIFT;
                fmi3SetShiftFraction(_counters: *const u64, _resolutions: *const u64) => FRACTIONS;
            }
            $crate::fmi3_unsupported! {
                fmi3GetNumberOfVariableDependencies(_vr: fmi3ValueReference, _n: *mut usize) => DEPENDENCIES;
                fmi3GetVariableDependencies(_dependent: fmi3ValueReference, _element_of_dependent: *mut usize, _independents: *mut fmi3ValueReference, _element_of_independents: *mut usize, _kinds: *mut fmi3DependencyKind, _n: usize) => DEPENDENCIES;
                fmi3EnterConfigurationMode() => "this FMU has no structural parameters";
                fmi3ExitConfigurationMode() => "this FMU has no structural parameters";
                fmi3EvaluateDiscreteStates() => "this FMU has no clocks (providesEvaluateDiscreteStates=\"false\")";
                fmi3EnterStepMode() => STEP_MODE;
                fmi3GetOutputDerivatives(_vr: Vr, _nvr: usize, _orders: *const fmi3Int32, _v: *mut fmi3Float64, _n: usize) => "this FMU declares maxOutputDerivativeOrder=\"0\"";
                fmi3ActivateModelPartition(_clock: fmi3ValueReference, _time: fmi3Float64) => "this FMU does not offer Scheduled Execution";
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                unsafe { x::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status {
                unsafe { x::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                unsafe { x::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: fmi3Instance,
                s: fmi3FMUState,
                size: *mut usize,
            ) -> fmi3Status {
                unsafe { x::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: fmi3Instance,
                s: fmi3FMUState,
                bytes: *mut fmi3Byte,
                size: usize,
            ) -> fmi3Status {
                unsafe { x::serialize_fmu_state::<M>(c, s, bytes, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: fmi3Instance,
                bytes: *const fmi3Byte,
                size: usize,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { x::deserialize_fmu_state::<M>(c, bytes, size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                c: fmi3Instance,
                unknowns: Vr,
                n_unknowns: usize,
                knowns: Vr,
                n_knowns: usize,
                seed: *const fmi3Float64,
                n_seed: usize,
                sensitivity: *mut fmi3Float64,
                n_sensitivity: usize,
            ) -> fmi3Status {
                let (u, k) = ((unknowns, n_unknowns), (knowns, n_knowns));
                let (s, out) = ((seed, n_seed), (sensitivity, n_sensitivity));
                unsafe { x::derivative::<M>(c, false, u, k, s, out) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                c: fmi3Instance,
                unknowns: Vr,
                n_unknowns: usize,
                knowns: Vr,
                n_knowns: usize,
                seed: *const fmi3Float64,
                n_seed: usize,
                sensitivity: *mut fmi3Float64,
                n_sensitivity: usize,
            ) -> fmi3Status {
                let (u, k) = ((unknowns, n_unknowns), (knowns, n_knowns));
                let (s, out) = ((seed, n_seed), (sensitivity, n_sensitivity));
                unsafe { x::derivative::<M>(c, true, u, k, s, out) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                c: fmi3Instance,
                need_update: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
                nominals_changed: *mut fmi3Boolean,
                values_changed: *mut fmi3Boolean,
                next_time_defined: *mut fmi3Boolean,
                next_time: *mut fmi3Float64,
            ) -> fmi3Status {
                let flags = [need_update, terminate, nominals_changed, values_changed, next_time_defined];
                unsafe { x::update_discrete_states::<M>(c, flags, next_time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status {
                unsafe { x::enter_continuous_time_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                c: fmi3Instance,
                no_set_prior: fmi3Boolean,
                enter_event_mode: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
            ) -> fmi3Status {
                unsafe { x::completed_integrator_step::<M>(c, no_set_prior, enter_event_mode, terminate) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
                unsafe { x::set_time::<M>(c, time) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                c: fmi3Instance,
                x_: *const fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::set_continuous_states::<M>(c, x_, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                c: fmi3Instance,
                out: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::get_continuous_state_derivatives::<M>(c, out, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                c: fmi3Instance,
                out: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::get_event_indicators::<M>(c, out, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                c: fmi3Instance,
                out: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::get_continuous_states::<M>(c, out, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                c: fmi3Instance,
                out: *mut fmi3Float64,
                n: usize,
            ) -> fmi3Status {
                unsafe { x::get_nominals_of_continuous_states::<M>(c, out, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                c: fmi3Instance,
                n: *mut usize,
            ) -> fmi3Status {
                let name = "fmi3GetNumberOfEventIndicators";
                unsafe { x::get_number::<M>(c, name, n, x::event_indicator_count::<M>) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                c: fmi3Instance,
                n: *mut usize,
            ) -> fmi3Status {
                let name = "fmi3GetNumberOfContinuousStates";
                unsafe { x::get_number::<M>(c, name, n, x::continuous_state_count::<M>) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                c: fmi3Instance,
                point: fmi3Float64,
                h: fmi3Float64,
                no_set_prior: fmi3Boolean,
                event_handling_needed: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean,
                early_return: *mut fmi3Boolean,
                last_successful_time: *mut fmi3Float64,
            ) -> fmi3Status {
                unsafe {
                    x::do_step::<M>(
                        c,
                        point,
                        h,
                        no_set_prior,
                        event_handling_needed,
                        terminate,
                        early_return,
                        last_successful_time,
                    )
                }
            }
        }
    };
}

/// The clock functions no clock of ours offers, each refused with its reason (used by
/// `export_fmi3!`).
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_clock_not_offered {
    ($($name:ident($($arg:ident: $t:ty),*) => $reason:ident;)*) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: fmi3Instance, vr: Vr, nvr: usize, $($arg: $t),*) -> fmi3Status {
            let call = (stringify!($name), x::clocks::$reason);
            unsafe { x::clocks::not_offered::<M>(c, call, vr, nvr) }
        }
    )*};
}

/// The functions a model does not provide, each refused with its reason (used by `export_fmi3!`).
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_unsupported {
    ($($name:ident($($arg:ident: $t:ty),*) => $reason:expr;)*) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: fmi3Instance, $($arg: $t),*) -> fmi3Status {
            unsafe { x::unsupported::<M>(c, stringify!($name), $reason) }
        }
    )*};
}

/// The getters and setters of the types a model has no variables of (used by `export_fmi3!`).
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_no_variables {
    ($($name:ident($values:ty) $ty:literal $function:ident;)*) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: fmi3Instance,
            vr: Vr,
            nvr: usize,
            _values: $values,
            n: usize,
        ) -> fmi3Status {
            let call = (stringify!($name), $ty);
            unsafe { x::no_variables::<M>(c, call, F::$function, (vr, nvr), Some(n)) }
        }
    )*};
}
