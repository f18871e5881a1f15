//! The noise study: how the paper's noise claim depends on the controller's sample period. The
//! noise (sigma on the fed-back errors) is drawn once per sample, so for line and circle the steady
//! max and rms position errors are run over a grid of periods h and many seeds, through the same
//! runner as `cosim sweep`, and summarised as median and 10-90 % band per h, with the noise-free
//! run at each h and the paper's bound beside them.

use super::sweep::{Case, Outcome, Runner};
use crate::overrides;
use anyhow::{Context, Result, bail};
use sphere_math::scenario::{Scenario, scenario};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The controller periods of the study [s].
pub const PERIODS: [f64; 7] = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1];
pub const SIGMA: f64 = 0.1;
pub const DEFAULT_SEEDS: usize = 20;

/// The paper's claimed bound on the steady position error [m].
pub fn paper_bound(scenario: &str) -> f64 {
    if scenario == "line" { 0.035 } else { 0.03 }
}

#[derive(Debug, Clone)]
pub struct Study {
    /// `line` and/or `circle`.
    pub scenarios: Vec<String>,
    pub periods: Vec<f64>,
    pub seeds: usize,
}

impl Study {
    pub fn new(scenarios: &[String], periods: &[f64], seeds: usize) -> Result<Study> {
        for s in scenarios {
            if !matches!(s.as_str(), "line" | "circle") {
                bail!("noise study: unknown scenario `{s}` (line, circle)");
            }
        }
        if scenarios.is_empty() || periods.is_empty() || seeds == 0 {
            bail!("noise study: needs a scenario, a period and a seed at least");
        }
        if let Some(h) = periods.iter().find(|h| !(**h > 0.0 && h.is_finite())) {
            bail!("noise study: the period {h} is not positive");
        }
        Ok(Study {
            scenarios: scenarios.to_vec(),
            periods: periods.to_vec(),
            seeds,
        })
    }
}

/// One run: seed 0 is the noise-free run.
#[derive(Debug, Clone)]
pub struct Run {
    pub scenario: String,
    pub h: f64,
    pub seed: usize,
    pub outcome: Outcome,
}

fn case(base: &str, h: f64, seed: usize) -> Result<Case> {
    let mut s: Scenario = if seed == 0 {
        scenario(base)
    } else {
        scenario(&format!("{base}-noise"))
    }
    .with_context(|| format!("no scenario {base}"))?;
    if seed > 0 {
        s.noise_sigma = SIGMA;
        s.noise_seed = seed as i64;
    }
    Ok(Case {
        name: format!("{base} h={h} seed={seed}"),
        stop: s.stop,
        step: h,
        overrides: overrides(&s),
        scenario: s,
    })
}

/// Every run of the study, in (scenario, h, seed) order whatever ran in parallel.
pub fn run(
    study: &Study,
    ssp: &Path,
    runner: &Runner,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Run>> {
    let mut keys = Vec::new();
    let mut cases = Vec::new();
    for s in &study.scenarios {
        for &h in &study.periods {
            for seed in 0..=study.seeds {
                keys.push((s.clone(), h, seed));
                cases.push(case(s, h, seed)?);
            }
        }
    }
    let outcomes = runner.run(ssp, &cases, done);
    Ok(keys
        .into_iter()
        .zip(outcomes)
        .map(|((scenario, h, seed), outcome)| Run {
            scenario,
            h,
            seed,
            outcome,
        })
        .collect())
}

/// (steady max, steady rms) of a run that finished.
fn errors(r: &Run) -> Option<(f64, f64)> {
    match &r.outcome {
        Outcome::Ok(m) => Some((m.steady_max_position_error, m.steady_rms_position_error)),
        _ => None,
    }
}

/// `scenario,h,seed,steady_max_position_error,steady_rms_position_error`, one row per noisy run; a
/// run that diverged or failed has empty error cells.
pub fn write_csv(path: &Path, runs: &[Run]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
    w.write_record([
        "scenario",
        "h",
        "seed",
        "steady_max_position_error",
        "steady_rms_position_error",
    ])?;
    for r in runs.iter().filter(|r| r.seed > 0) {
        let (max, rms) = errors(r).map_or((String::new(), String::new()), |(a, b)| {
            (format!("{a:?}"), format!("{b:?}"))
        });
        w.write_record([
            r.scenario.clone(),
            format!("{:?}", r.h),
            r.seed.to_string(),
            max,
            rms,
        ])?;
    }
    w.flush()?;
    Ok(())
}

/// The q-quantile of sorted values, linear between order statistics.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let at = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (at.floor() as usize, at.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (at - lo as f64)
}

/// Median and 10-90 % band of one metric over the seeds.
#[derive(Debug, Clone, Copy)]
pub struct Band {
    pub p10: f64,
    pub median: f64,
    pub p90: f64,
}

fn band(mut v: Vec<f64>) -> Band {
    v.sort_by(f64::total_cmp);
    Band {
        p10: quantile(&v, 0.1),
        median: quantile(&v, 0.5),
        p90: quantile(&v, 0.9),
    }
}

#[derive(Debug, Clone)]
pub struct Summary {
    pub scenario: String,
    pub h: f64,
    pub max: Band,
    pub rms: Band,
    pub noise_free_max: f64,
    pub finished: usize,
    pub runs: usize,
}

pub fn summarise(study: &Study, runs: &[Run]) -> Vec<Summary> {
    let mut out = Vec::new();
    for s in &study.scenarios {
        for &h in &study.periods {
            let these: Vec<&Run> = runs
                .iter()
                .filter(|r| &r.scenario == s && r.h == h)
                .collect();
            let noisy: Vec<(f64, f64)> = these
                .iter()
                .filter(|r| r.seed > 0)
                .filter_map(|r| errors(r))
                .collect();
            let noise_free = these
                .iter()
                .find(|r| r.seed == 0)
                .and_then(|r| errors(r))
                .map_or(f64::NAN, |e| e.0);
            out.push(Summary {
                scenario: s.clone(),
                h,
                max: band(noisy.iter().map(|e| e.0).collect()),
                rms: band(noisy.iter().map(|e| e.1).collect()),
                noise_free_max: noise_free,
                finished: noisy.len(),
                runs: these.iter().filter(|r| r.seed > 0).count(),
            });
        }
    }
    out
}

/// Least-squares slope of log(median steady max) against log(h) over the periods in `range`.
pub fn slope(summary: &[Summary], scenario: &str, range: std::ops::RangeInclusive<f64>) -> f64 {
    let points: Vec<(f64, f64)> = summary
        .iter()
        .filter(|s| s.scenario == scenario && range.contains(&s.h) && s.max.median > 0.0)
        .map(|s| (s.h.ln(), s.max.median.ln()))
        .collect();
    let n = points.len() as f64;
    let (mx, my) = (
        points.iter().map(|p| p.0).sum::<f64>() / n,
        points.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

pub fn markdown(study: &Study, summary: &[Summary]) -> String {
    let mut t = format!(
        "# Noise study\n\nsigma = {SIGMA} on the fed-back errors, drawn once per controller sample; {} seeds per period (1..{}); steady window t >= T/2. Errors in mm: median [10 %, 90 %] over the seeds.\n\n",
        study.seeds, study.seeds
    );
    for s in &study.scenarios {
        let bound = paper_bound(s);
        let _ = writeln!(
            t,
            "## {s} (paper's bound {:.1} cm)\n\n| h [s] | steady max | steady rms | noise-free steady max | median within bound | 90 % of seeds within bound | runs finished |\n|---:|---:|---:|---:|:---:|:---:|---:|",
            bound * 100.0
        );
        for r in summary.iter().filter(|r| &r.scenario == s) {
            let mm = |b: Band| {
                format!(
                    "{:.2} [{:.2}, {:.2}]",
                    b.median * 1e3,
                    b.p10 * 1e3,
                    b.p90 * 1e3
                )
            };
            let yes = |v: f64| if v < bound { "yes" } else { "no" };
            let _ = writeln!(
                t,
                "| {} | {} | {} | {:.2} | {} | {} | {}/{} |",
                r.h,
                mm(r.max),
                mm(r.rms),
                r.noise_free_max * 1e3,
                yes(r.max.median),
                yes(r.max.p90),
                r.finished,
                r.runs
            );
        }
        let fine = slope(summary, s, 0.0..=0.01);
        let _ = writeln!(
            t,
            "\nLog-log slope of the median steady max error for h <= 0.01 s: {fine:.2} (the shunting neuron predicts 0.5 for h << 1/A = 0.1 s).\n"
        );
    }
    t
}

/// The files the study writes into `dir`: CSV, Markdown, PNG.
pub fn output_paths(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    (
        dir.join("noise_study.csv"),
        dir.join("noise_study.md"),
        dir.join("noise_study.png"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.1), 1.4);
        assert_eq!(quantile(&v, 0.9), 4.6);
        assert_eq!(quantile(&[2.0], 0.9), 2.0);
    }

    #[test]
    fn slope_of_a_power_law() {
        let summary: Vec<Summary> = [0.001, 0.01, 0.1]
            .iter()
            .map(|&h: &f64| {
                let b = Band {
                    p10: 0.0,
                    median: 3.0 * h.sqrt(),
                    p90: 0.0,
                };
                Summary {
                    scenario: "line".into(),
                    h,
                    max: b,
                    rms: b,
                    noise_free_max: 0.0,
                    finished: 1,
                    runs: 1,
                }
            })
            .collect();
        assert!((slope(&summary, "line", 0.0..=1.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn refuses_what_it_cannot_study() {
        assert!(Study::new(&["square".into()], &PERIODS, 20).is_err());
        assert!(Study::new(&["line".into()], &[0.0], 20).is_err());
        assert!(Study::new(&["line".into()], &PERIODS, 0).is_err());
    }
}
