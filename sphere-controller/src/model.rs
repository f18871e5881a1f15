//! The controller (SPEC section 3): at each communication point t_k, from the measured state and
//! the reference, one sample of the paper's control law; `fmi2DoStep` commits it.
#![forbid(unsafe_code)]

use crate::variables::{INFO, TRAJECTORY_CIRCLE, TRAJECTORY_EXTERNAL, TRAJECTORY_LINE, vi, vr};
use fmi_export::codec::{DecodeError, Decoder, Encoder};
use fmi_export::{Model, ModelInfo, Notes, Values, all_finite, decode_finite_array};
use sphere_math::controller::{
    ControllerParams, ControllerState, MotorLimit, Sample, Shunting, position_error,
};
use sphere_math::kinematics::{Actuation, Tracked};
use sphere_math::noise::Noise;
use sphere_math::reference::{Desired, Reference, Trajectory};

#[derive(Debug, Clone, PartialEq)]
pub struct SphereController {
    params: ControllerParams,
    /// `None`: the reference comes from the inputs `*_ref_in` (trajectory = 0).
    trajectory: Option<Reference>,
    state: ControllerState,
    /// The state after the sample computed from the current inputs (at the given time), made
    /// current by the next `fmi2DoStep`.
    pending: Option<(f64, ControllerState)>,
}

fn four(values: &Values, first: u32) -> Tracked {
    Tracked::from_fn(|i, _| values.r(first + i as u32))
}

fn trajectory_of(values: &Values) -> Result<Option<Trajectory>, String> {
    let r = |v| values.r(v);
    match values.i(vi::TRAJECTORY) {
        TRAJECTORY_EXTERNAL => Ok(None),
        TRAJECTORY_LINE => Ok(Some(Trajectory::Line {
            x0: r(vr::LINE_X0),
            y0: r(vr::LINE_Y0),
            heading: r(vr::LINE_HEADING),
            speed: r(vr::LINE_SPEED),
        })),
        TRAJECTORY_CIRCLE => Ok(Some(Trajectory::Circle {
            cx: r(vr::CIRCLE_CX),
            cy: r(vr::CIRCLE_CY),
            radius: r(vr::CIRCLE_RADIUS),
            rate: r(vr::CIRCLE_RATE),
            phase: r(vr::CIRCLE_PHASE),
        })),
        other => Err(format!(
            "trajectory = {other} is unknown (0 = external, 1 = line, 2 = circle)"
        )),
    }
}

/// The control law's parameters from the variable values, with the checks that involve two of them.
fn configure(values: &Values) -> Result<(ControllerParams, Option<Reference>), String> {
    let r = |v| values.r(v);
    let motors = [
        MotorLimit {
            max_speed: r(vr::MOTOR1_MAX_SPEED),
            max_accel: r(vr::MOTOR1_MAX_ACCEL),
        },
        MotorLimit {
            max_speed: r(vr::MOTOR2_MAX_SPEED),
            max_accel: r(vr::MOTOR2_MAX_ACCEL),
        },
    ];
    let speed0 = [r(vr::MOTOR1_SPEED0), r(vr::MOTOR2_SPEED0)];
    for i in 0..2 {
        if speed0[i].abs() > motors[i].max_speed {
            return Err(format!(
                "motor{n}_speed0 = {} exceeds motor{n}_max_speed = {}",
                speed0[i],
                motors[i].max_speed,
                n = i + 1
            ));
        }
    }
    let params = ControllerParams {
        sphere_radius: r(vr::R),
        shunting: Shunting {
            a: r(vr::A),
            b: r(vr::B),
            d: r(vr::D),
        },
        magnification: Tracked::new(r(vr::FX), r(vr::FY), r(vr::FPSI), r(vr::FBETA)),
        motors,
        noise_sigma: r(vr::NOISE_SIGMA),
    };
    let reference = trajectory_of(values)?.map(|t| Reference::new(t, params.sphere_radius));
    Ok((params, reference))
}

const _: () = assert!(
    vr::MOTOR2_SPEED == vr::MOTOR1_SPEED + 1
        && vr::MOTOR1_SPEED_CMD == vr::MOTOR1_SPEED + 2
        && vr::MOTOR2_SPEED_CMD == vr::MOTOR1_SPEED + 3
        && vr::REFERENCE_OUT == vr::MOTOR1_SPEED + 4
        && vr::ERROR == vr::MOTOR1_SPEED + 8
        && vr::POSITION_ERROR == vr::MOTOR1_SPEED + 12
);

impl SphereController {
    fn desired(&self, values: &Values, time: f64) -> Desired {
        match &self.trajectory {
            Some(reference) => reference.at(time),
            None => Desired {
                q: four(values, vr::REFERENCE_IN),
                q_dot: four(values, vr::REFERENCE_IN + 4),
            },
        }
    }

    /// The outputs, in value-reference order from motor1_speed to position_error (the layout
    /// is asserted above).
    fn outputs(sample: &Sample) -> [f64; 13] {
        let (q, e) = (&sample.desired.q, &sample.error);
        [
            sample.motor_speed[0],
            sample.motor_speed[1],
            sample.command[0],
            sample.command[1],
            q[0],
            q[1],
            q[2],
            q[3],
            e[0],
            e[1],
            e[2],
            e[3],
            position_error(e),
        ]
    }
}

impl Model for SphereController {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn check_real(vr: u32, value: f64, _values: &Values) -> Result<(), String> {
        match vr {
            vr::R if value <= 0.0 => Err("R must be > 0".into()),
            vr::CIRCLE_RADIUS if value <= 0.0 => Err("circle_radius must be > 0".into()),
            vr::A
            | vr::B
            | vr::D
            | vr::MOTOR1_MAX_SPEED
            | vr::MOTOR1_MAX_ACCEL
            | vr::MOTOR2_MAX_SPEED
            | vr::MOTOR2_MAX_ACCEL
            | vr::NOISE_SIGMA
                if value < 0.0 =>
            {
                Err("the value must be >= 0".into())
            }
            _ => Ok(()),
        }
    }

    fn check_integer(vr: u32, value: i32, values: &Values) -> Result<(), String> {
        if vr == vi::TRAJECTORY {
            let mut probe = values.clone();
            probe.integer[vi::TRAJECTORY as usize] = value;
            trajectory_of(&probe)?;
        }
        Ok(())
    }

    fn initialize(values: &mut Values, _start: f64, notes: &mut Notes) -> Result<Self, String> {
        let (params, trajectory) = configure(values)?;
        let speed0 = Actuation::new(values.r(vr::MOTOR1_SPEED0), values.r(vr::MOTOR2_SPEED0));
        if params.magnification[3] <= params.magnification[1] {
            notes.warn(format!(
                "fbeta = {} <= fy = {}: the lateral loop is unstable unless fbeta > fy (SPEC section 6)",
                params.magnification[3], params.magnification[1]
            ));
        }
        Ok(SphereController {
            params,
            trajectory,
            state: ControllerState::new(speed0, i64::from(values.i(vi::NOISE_SEED))),
            pending: None,
        })
    }

    /// Sample k from the inputs now set; repeated calls give the same sample (the noise draw is
    /// taken from a copy of the generator and only committed by `do_step`).
    fn compute_outputs(&mut self, values: &mut Values, time: f64) -> Result<(), String> {
        let sample = self.params.sample(
            &self.state,
            &four(values, vr::MEASURED),
            &self.desired(values, time),
            time,
        );
        // Finite inputs can still overflow (errors, the control law): nothing non-finite is
        // published, and the step that would commit it fails.
        let outputs = Self::outputs(&sample);
        if !all_finite(&outputs) {
            self.pending = None;
            return Err(format!(
                "the control law gave non-finite values at t = {time} (inputs too large)"
            ));
        }
        values.set_block(vr::MOTOR1_SPEED, &outputs);
        let mut next = self.state;
        next.commit(&sample);
        self.pending = Some((time, next));
        Ok(())
    }

    fn do_step(&mut self, values: &mut Values, time: f64, _h: f64) -> Result<(), String> {
        if self.pending.as_ref().is_none_or(|(t, _)| *t != time) {
            self.compute_outputs(values, time)?;
        }
        let (_, next) = self.pending.as_ref().ok_or("no sample to commit")?;
        self.state = *next;
        // The outputs keep showing sample k until the inputs of t_{k+1} arrive.
        self.pending = None;
        Ok(())
    }

    fn encode(&self, out: &mut Encoder) {
        let s = &self.state;
        s.vs.iter()
            .chain(s.motor_speed.iter())
            .for_each(|v| out.f64(*v));
        out.u8(u8::from(s.last_sample.is_some()));
        out.f64(s.last_sample.unwrap_or(0.0));
        s.noise.words().iter().for_each(|w| out.u64(*w));
    }

    /// The pending sample is not stored: it is recomputed from the restored inputs when needed.
    fn decode(input: &mut Decoder, values: &Values) -> Result<Self, DecodeError> {
        let [v0, v1, v2, v3, w1, w2] = decode_finite_array::<6>(input)?;
        let has_last = input.u8()? == 1;
        let last = input.f64()?;
        let words = [input.u64()?, input.u64()?, input.u64()?, input.u64()?];
        let noise = Noise::from_words(words)
            .ok_or_else(|| DecodeError("invalid noise generator state".into()))?;
        let (params, trajectory) = configure(values)
            .map_err(|e| DecodeError(format!("invalid parameters in state: {e}")))?;
        Ok(SphereController {
            params,
            trajectory,
            state: ControllerState {
                vs: Tracked::new(v0, v1, v2, v3),
                motor_speed: Actuation::new(w1, w2),
                last_sample: has_last.then_some(last),
                noise,
            },
            pending: None,
        })
    }
}
