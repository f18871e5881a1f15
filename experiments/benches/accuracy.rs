//! Accuracy against cost of the plant's exact step, h from 1e-4 to 0.1 s: the maximum position
//! error over 60 s of sine inputs against an adaptive DP5(4) reference at tolerance 1e-12, and the
//! median time per step over 7 timed runs. Prints a table, writes `docs/plant_accuracy_cost.csv`
//! and `docs/plant_accuracy_cost.png`. Run with `cargo bench -p experiments --bench accuracy`.
use sphere_math::kinematics::{CompensatedConfig, Config, Hold, advance};
use sphere_math::ode::integrate;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

const R: f64 = 0.3;
const BETA_MAX: f64 = 1.2;
const DURATION: f64 = 60.0;

fn holds(h: f64) -> Vec<Hold> {
    let n = (DURATION / h).round() as usize;
    (0..n)
        .map(|k| {
            let t = k as f64 * h;
            Hold {
                u1: 0.5 + 2.0 * (0.5 * t).sin(),
                u2: 0.1 * (0.3 * t).sin(),
                slip_vx: 0.0,
                slip_vy: 0.0,
            }
        })
        .collect()
}

fn start() -> Config {
    Config::new(0.1, -0.2, 1e3, 0.05, 0.0)
}

fn position_error(h: f64, inputs: &[Hold]) -> f64 {
    let mut exact = CompensatedConfig::new(start());
    let mut reference = CompensatedConfig::new(start());
    let mut worst: f64 = 0.0;
    for hold in inputs {
        advance(&mut exact, hold, R, BETA_MAX, h);
        let r0 = reference.value();
        reference.add(&(integrate(&r0, hold, R, BETA_MAX, h, 1e-12) - r0));
        let (e, r) = (exact.value(), reference.value());
        worst = worst.max((e[0] - r[0]).hypot(e[1] - r[1]));
    }
    worst
}

fn ns_per_step(h: f64, inputs: &[Hold]) -> f64 {
    let mut runs: Vec<f64> = (0..7)
        .map(|_| {
            let mut p = CompensatedConfig::new(start());
            let started = Instant::now();
            for hold in inputs {
                advance(&mut p, black_box(hold), R, BETA_MAX, black_box(h));
            }
            black_box(p.value());
            started.elapsed().as_secs_f64() * 1e9 / inputs.len() as f64
        })
        .collect();
    runs.sort_by(f64::total_cmp);
    runs[runs.len() / 2]
}

fn main() {
    // `cargo bench` passes --bench; a filter argument other than this bench's name skips it.
    if std::env::args()
        .skip(1)
        .any(|a| !a.starts_with('-') && a != "accuracy")
    {
        return;
    }
    let steps = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2, 0.1];
    let mut rows = Vec::new();
    println!("| h [s] | max position error [m] | time per step [ns] |\n|---:|---:|---:|");
    for h in steps {
        let inputs = holds(h);
        let row = (h, position_error(h, &inputs), ns_per_step(h, &inputs));
        println!("| {} | {:.2e} | {:.1} |", row.0, row.1, row.2);
        rows.push(row);
    }
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../docs");
    std::fs::create_dir_all(&dir).expect("docs/");
    let csv: String = std::iter::once("h,max_position_error_m,ns_per_step\n".to_string())
        .chain(rows.iter().map(|(h, e, t)| format!("{h},{e:e},{t:.1}\n")))
        .collect();
    std::fs::write(dir.join("plant_accuracy_cost.csv"), csv).expect("csv");
    experiments::plots::accuracy_cost(&dir.join("plant_accuracy_cost.png"), &rows).expect("plot");
    println!("wrote docs/plant_accuracy_cost.csv and docs/plant_accuracy_cost.png");
}
