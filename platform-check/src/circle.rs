//! The `circle` scenario's closed loop through both binaries, in the order of
//! `sphere_math::scenario::simulate` (which it must equal bit for bit), with the FMU states of
//! both instances optionally saved at one communication point or restored there.

use crate::library::{Fmu, Instance, OK, status_name};
use sphere_math::grid::Grid;
use sphere_math::scenario::{CONNECTIONS, STEP, StartValue, scenario, settings, simulate};
use std::fmt::Write as _;

/// The recorded columns: plant outputs, then controller outputs.
const PLANT_COLUMNS: [&str; 4] = ["x", "y", "psi", "beta"];
const CONTROLLER_COLUMNS: [&str; 3] = ["motor1_speed", "motor2_speed", "position_error"];

pub struct Options {
    /// Skip the bit-for-bit comparison with the pure math (to measure builds whose math differs).
    pub unchecked: bool,
    pub save_at: Option<(usize, std::path::PathBuf)>,
    pub restore: Option<(usize, std::path::PathBuf)>,
}

fn check(what: &str, instance: &Instance, status: i32) -> Result<(), String> {
    if status == OK {
        Ok(())
    } else {
        Err(format!(
            "{} {what}: {} {:?}",
            instance.fmu.model_identifier,
            status_name(status),
            instance.messages()
        ))
    }
}

fn start_values(instance: &Instance, which: &str) -> Result<(), String> {
    let circle = scenario("circle").expect("circle");
    for (owner, name, value) in settings(&circle) {
        if owner != which {
            continue;
        }
        let vr = instance.fmu.vr(name);
        let status = match value {
            StartValue::Real(v) => instance.set_reals(&[vr], &[v]),
            StartValue::Integer(v) => instance.set_integers(&[vr], &[v]),
        };
        check(&format!("start value {name}"), instance, status)?;
    }
    Ok(())
}

/// Plant outputs into the controller, controller outputs into the plant.
fn exchange(plant: &Instance, controller: &Instance) -> Result<(), String> {
    for direction in ["plant", "controller"] {
        let (from, to) = if direction == "plant" {
            (plant, controller)
        } else {
            (controller, plant)
        };
        let links: Vec<_> = CONNECTIONS.iter().filter(|c| c.0 == direction).collect();
        let out: Vec<u32> = links.iter().map(|c| from.fmu.vr(c.1)).collect();
        let inp: Vec<u32> = links.iter().map(|c| to.fmu.vr(c.3)).collect();
        let values = from
            .get_reals(&out)
            .map_err(|s| format!("get {direction} outputs: {}", status_name(s)))?;
        check("set inputs", to, to.set_reals(&inp, &values))?;
    }
    Ok(())
}

/// Run the loop; the CSV text (every value in Rust's shortest round-trip form).
pub fn run(plant_fmu: &Fmu, controller_fmu: &Fmu, options: &Options) -> Result<String, String> {
    let circle = scenario("circle").expect("circle");
    let plant = plant_fmu
        .instantiate("plant")
        .map_err(|l| format!("{l:?}"))?;
    let controller = controller_fmu
        .instantiate("controller")
        .map_err(|l| format!("{l:?}"))?;
    for (instance, which) in [(&plant, "plant"), (&controller, "controller")] {
        check("setup", instance, instance.setup(0.0, Some(circle.stop)))?;
        start_values(instance, which)?;
        check("enter init", instance, instance.enter_init())?;
    }
    exchange(&plant, &controller)?;
    for instance in [&plant, &controller] {
        check("exit init", instance, instance.exit_init())?;
    }
    let grid = Grid::new(0.0, circle.stop, STEP)?;
    let first = match &options.restore {
        Some((k, path)) => {
            let blob = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
            let (a, b) = split(&blob)?;
            plant
                .restore(a)
                .map_err(|s| format!("restore plant: {} {:?}", status_name(s), plant.messages()))?;
            controller.restore(b).map_err(|s| {
                format!(
                    "restore controller: {} {:?}",
                    status_name(s),
                    controller.messages()
                )
            })?;
            *k
        }
        None => 0,
    };
    let plant_vrs: Vec<u32> = PLANT_COLUMNS.iter().map(|c| plant_fmu.vr(c)).collect();
    let controller_vrs: Vec<u32> = CONTROLLER_COLUMNS
        .iter()
        .map(|c| controller_fmu.vr(c))
        .collect();
    let math = simulate(&circle, STEP);
    let mut csv = String::from("time");
    for c in PLANT_COLUMNS.iter().chain(&CONTROLLER_COLUMNS) {
        csv.push(',');
        csv.push_str(c);
    }
    csv.push('\n');
    for (k, expected) in math.iter().enumerate().skip(first) {
        let t = grid.time(k);
        if let Some((at, path)) = &options.save_at
            && *at == k
        {
            let a = plant
                .snapshot()
                .map_err(|s| format!("save plant: {}", status_name(s)))?;
            let b = controller
                .snapshot()
                .map_err(|s| format!("save controller: {}", status_name(s)))?;
            std::fs::write(path, join(&a, &b)).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        exchange(&plant, &controller)?;
        let p = plant.get_reals(&plant_vrs).map_err(status_name)?;
        let c = controller.get_reals(&controller_vrs).map_err(status_name)?;
        if !options.unchecked
            && [p[0], p[1], c[0], c[1]]
                != [
                    expected.x,
                    expected.y,
                    expected.motor_speed[0],
                    expected.motor_speed[1],
                ]
        {
            return Err(format!(
                "t = {t}: the binaries give x, y, motor speeds {:?}, the pure math {:?}",
                [p[0], p[1], c[0], c[1]],
                [
                    expected.x,
                    expected.y,
                    expected.motor_speed[0],
                    expected.motor_speed[1]
                ]
            ));
        }
        write!(csv, "{t:?}").expect("string");
        for v in p.iter().chain(&c) {
            write!(csv, ",{v:?}").expect("string");
        }
        csv.push('\n');
        if k == grid.steps {
            break;
        }
        let h = grid.step(k);
        check("fmi2DoStep", &controller, controller.do_step(t, h))?;
        check("fmi2DoStep", &plant, plant.do_step(t, h))?;
    }
    for instance in [&plant, &controller] {
        check("terminate", instance, instance.terminate())?;
    }
    Ok(csv)
}

/// Both serialized states in one file: length (8 bytes, little-endian) and bytes, twice.
fn join(a: &[u8], b: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(a.len() + b.len() + 16);
    for part in [a, b] {
        out.extend_from_slice(&(part.len() as u64).to_le_bytes());
        out.extend_from_slice(part);
    }
    out
}

fn split(blob: &[u8]) -> Result<(&[u8], &[u8]), String> {
    let take = |rest: &[u8]| -> Option<(usize, usize)> {
        let n = u64::from_le_bytes(rest.get(..8)?.try_into().ok()?) as usize;
        (rest.len() >= 8 + n).then_some((8, 8 + n))
    };
    let bad = || "state file is truncated".to_string();
    let (s, e) = take(blob).ok_or_else(bad)?;
    let (a, rest) = (&blob[s..e], &blob[e..]);
    let (s, e) = take(rest).ok_or_else(bad)?;
    Ok((a, &rest[s..e]))
}
