//! `cosim tune`: the paper's choice of the magnification factors (fx, fy, fpsi, fbeta) as a tool.
//! Objective: the mean path distance (SPEC section 6) or another of its metrics, optionally a weighted sum over scenarios and
//! averaged over noise seeds. Search: a coarse grid, then Nelder-Mead (argmin) from the best stable
//! grid point, within the bounds. Every candidate is kept with its status.

use super::sweep::{Case, Outcome, Runner};
use anyhow::{Context, Result, bail};
use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::neldermead::NelderMead;
use cosim::execution::Override;
use sphere_math::scenario::{Metrics, STEP, Scenario, scenario};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub const FACTORS: [&str; 4] = ["fx", "fy", "fpsi", "fbeta"];

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub lo: [f64; 4],
    pub hi: [f64; 4],
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            lo: [0.5, 0.5, 0.5, 1.0],
            hi: [3.0, 3.0, 5.0, 8.0],
        }
    }
}

impl Bounds {
    /// `fx=LO:HI,fbeta=LO:HI,...`; unnamed factors keep the defaults.
    pub fn parse(text: &str) -> Result<Bounds> {
        let mut b = Bounds::default();
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (name, range) = item
                .split_once('=')
                .with_context(|| format!("--bounds {item}: expected NAME=LO:HI"))?;
            let i = FACTORS
                .iter()
                .position(|f| *f == name.trim())
                .with_context(|| {
                    format!("--bounds {item}: unknown factor `{name}` (fx, fy, fpsi, fbeta)")
                })?;
            let (lo, hi) = range
                .split_once(':')
                .with_context(|| format!("--bounds {item}: expected LO:HI"))?;
            let parse = |v: &str| {
                v.trim()
                    .parse::<f64>()
                    .with_context(|| format!("--bounds {item}: `{v}` is not a number"))
            };
            let (lo, hi) = (parse(lo)?, parse(hi)?);
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                bail!("--bounds {item}: need finite LO <= HI");
            }
            b.lo[i] = lo;
            b.hi[i] = hi;
        }
        Ok(b)
    }

    fn clamp(&self, f: &[f64]) -> [f64; 4] {
        std::array::from_fn(|i| f[i].max(self.lo[i]).min(self.hi[i]))
    }

    /// `points` values per factor, evenly from LO to HI (one where LO = HI).
    pub fn grid(&self, points: usize) -> Vec<[f64; 4]> {
        let axis = |i: usize| -> Vec<f64> {
            if self.lo[i] == self.hi[i] || points < 2 {
                vec![self.lo[i]]
            } else {
                (0..points)
                    .map(|k| {
                        self.lo[i] + (self.hi[i] - self.lo[i]) * k as f64 / (points - 1) as f64
                    })
                    .collect()
            }
        };
        let (a, b, c, d) = (axis(0), axis(1), axis(2), axis(3));
        let mut out = Vec::new();
        for &x in &a {
            for &y in &b {
                for &p in &c {
                    for &q in &d {
                        out.push([x, y, p, q]);
                    }
                }
            }
        }
        out
    }
}

/// `line` or `line:1,circle:0.5`: scenarios and weights.
/// The index of a metric by name, for `--metric`.
pub fn metric_index(name: &str) -> Result<usize> {
    Metrics::NAMES
        .iter()
        .position(|n| *n == name)
        .with_context(|| {
            format!(
                "unknown metric `{name}` (one of: {})",
                Metrics::NAMES.join(", ")
            )
        })
}

pub fn parse_objective(text: &str) -> Result<Vec<(Scenario, f64)>> {
    text.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|item| {
            let (name, weight) = item.split_once(':').unwrap_or((item, "1"));
            let s = scenario(name).with_context(|| {
                format!("unknown scenario `{name}` (line, circle, line-noise, circle-noise)")
            })?;
            let w: f64 = weight
                .parse()
                .with_context(|| format!("weight `{weight}` of {name} is not a number"))?;
            Ok((s, w))
        })
        .collect()
}

#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    pub phase: &'static str,
    pub factors: [f64; 4],
    /// ok, unstable (fbeta <= fy: not run), diverged or error.
    pub status: &'static str,
    pub objective: Option<f64>,
    pub message: String,
    /// Metrics of the first scenario, first seed.
    pub metrics: Option<Metrics>,
}

pub struct Tuner<'a> {
    pub ssp: &'a Path,
    pub terms: Vec<(Scenario, f64)>,
    pub seeds: usize,
    /// The metric minimised: an index into `Metrics::NAMES` (default: mean_path_distance).
    pub metric: usize,
    /// One set of workers for the whole search, so that loaded FMUs are reused across candidates.
    pub runner: Runner,
    pub bounds: Bounds,
    pub candidates: Mutex<Vec<Candidate>>,
    pub progress: &'a (dyn Fn(usize) + Sync),
}

impl Tuner<'_> {
    /// Noise seeds averaged for one scenario: only noisy scenarios have more than one.
    fn seeds_of(&self, s: &Scenario) -> usize {
        if s.noise_sigma > 0.0 {
            self.seeds.max(1)
        } else {
            1
        }
    }

    fn cases(&self, f: &[f64; 4]) -> Vec<Case> {
        let mut cases = Vec::new();
        for (s, _) in &self.terms {
            let seeds = self.seeds_of(s);
            for seed in 1..=seeds {
                let mut overrides = super::overrides(s);
                for (name, v) in FACTORS.iter().zip(f) {
                    overrides.push(Override {
                        instance: "controller".into(),
                        variable: (*name).into(),
                        value: format!("{v:?}"),
                    });
                }
                overrides.push(Override {
                    instance: "controller".into(),
                    variable: "noise_seed".into(),
                    value: seed.to_string(),
                });
                cases.push(Case {
                    name: format!("{}-{seed}", s.name),
                    scenario: s.clone(),
                    stop: s.stop,
                    step: STEP,
                    overrides,
                });
            }
        }
        cases
    }

    /// Evaluate candidates together (their runs in parallel) and record them.
    pub fn evaluate(&self, phase: &'static str, points: &[[f64; 4]]) -> Result<Vec<Candidate>> {
        let mut runnable = Vec::new();
        let mut cases = Vec::new();
        for (i, f) in points.iter().enumerate() {
            if f[3] > f[1] {
                let c = self.cases(f);
                runnable.push((i, cases.len(), c.len()));
                cases.extend(c);
            }
        }
        let outcomes = self.runner.run(self.ssp, &cases, &|| {});
        let mut result: Vec<Candidate> = points
            .iter()
            .map(|f| Candidate {
                phase,
                factors: *f,
                status: "unstable",
                objective: None,
                message: format!(
                    "fbeta = {} <= fy = {}: the lateral loop is unstable (it needs fbeta > fy); not run",
                    f[3], f[1]
                ),
                metrics: None,
            })
            .collect();
        for (i, first, count) in runnable {
            let c = &mut result[i];
            let mut objective = 0.0;
            let mut per_term: Vec<(usize, f64)> = Vec::new();
            c.status = "ok";
            c.message.clear();
            let mut k = first;
            for (t, (s, _)) in self.terms.iter().enumerate() {
                let seeds = self.seeds_of(s);
                for _ in 0..seeds {
                    match &outcomes[k] {
                        Outcome::Ok(m) => {
                            per_term.push((t, m.values()[self.metric]));
                            if c.metrics.is_none() {
                                c.metrics = Some(*m);
                            }
                        }
                        Outcome::Diverged(msg) => {
                            c.status = "diverged";
                            c.message = format!("{}: {msg}", cases[k].name);
                        }
                        Outcome::Error(msg) | Outcome::Crashed(msg) | Outcome::Timeout(msg)
                            if c.status != "diverged" =>
                        {
                            c.status = "error";
                            c.message = format!("{}: {msg}", cases[k].name);
                        }
                        Outcome::Error(_) | Outcome::Crashed(_) | Outcome::Timeout(_) => {}
                    }
                    k += 1;
                }
            }
            debug_assert_eq!(k, first + count);
            if c.status == "ok" {
                for (t, (s, w)) in self.terms.iter().enumerate() {
                    let values: Vec<f64> = per_term
                        .iter()
                        .filter(|(i, _)| *i == t)
                        .map(|(_, v)| *v)
                        .collect();
                    let seeds = self.seeds_of(s);
                    objective += w * values.iter().sum::<f64>() / seeds as f64;
                }
                c.objective = Some(objective);
            } else {
                c.metrics = None;
            }
        }
        let mut all = self
            .candidates
            .lock()
            .map_err(|_| anyhow::anyhow!("candidate list poisoned"))?;
        all.extend(result.iter().cloned());
        (self.progress)(all.len());
        Ok(result)
    }

    pub fn best(&self) -> Option<Candidate> {
        let all = self.candidates.lock().ok()?;
        all.iter()
            .filter(|c| c.objective.is_some())
            .min_by(|a, b| a.objective.partial_cmp(&b.objective).expect("finite"))
            .cloned()
    }
}

/// Penalty for a point that cannot be scored (unstable, diverged, failed).
const PENALTY: f64 = 1e6;

/// Grid, then Nelder-Mead for `iterations` steps. Returns the best candidate.
pub fn tune(tuner: &Tuner, grid_points: usize, iterations: u64) -> Result<Option<Candidate>> {
    tuner.evaluate("grid", &tuner.bounds.grid(grid_points))?;
    let Some(start) = tuner.best() else {
        return Ok(None);
    };
    let free: Vec<usize> = (0..4)
        .filter(|&i| tuner.bounds.lo[i] < tuner.bounds.hi[i])
        .collect();
    if iterations == 0 || free.is_empty() {
        return Ok(tuner.best());
    }
    let mut simplex = vec![start.factors.to_vec()];
    for &i in &free {
        let mut v = start.factors.to_vec();
        let span = 0.1 * (tuner.bounds.hi[i] - tuner.bounds.lo[i]);
        v[i] = if v[i] + span <= tuner.bounds.hi[i] {
            v[i] + span
        } else {
            v[i] - span
        };
        simplex.push(v);
    }
    // Nelder-Mead needs n + 1 vertices for n parameters: fixed factors get a tiny offset that the
    // clamp in `cost` removes again.
    for i in (0..4).filter(|i| !free.contains(i)) {
        let mut v = start.factors.to_vec();
        v[i] += 1e-9;
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex).with_sd_tolerance(1e-7)?;
    Executor::new(TunerRef(tuner), solver)
        .configure(|s| s.max_iters(iterations))
        .run()?;
    Ok(tuner.best())
}

/// argmin takes the problem by value; this borrows the tuner so that its record survives.
struct TunerRef<'a, 'b>(&'a Tuner<'b>);

impl CostFunction for TunerRef<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> Result<f64, ArgminError> {
        let f = self.0.bounds.clamp(p);
        let c = self
            .0
            .evaluate("local", &[f])
            .map_err(|e| ArgminError::msg(format!("{e:#}")))?;
        Ok(c[0].objective.unwrap_or(PENALTY))
    }
}

/// Every candidate: index, phase, the factors, status, objective, message, then the first scenario's
/// metrics.
pub fn write_candidates(path: &Path, candidates: &[Candidate]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("creating {}", path.display()))?;
    let mut header = vec![
        "index",
        "phase",
        "fx",
        "fy",
        "fpsi",
        "fbeta",
        "status",
        "objective",
        "message",
    ];
    header.extend(Metrics::NAMES);
    w.write_record(&header)?;
    for (i, c) in candidates.iter().enumerate() {
        let mut row = vec![i.to_string(), c.phase.to_string()];
        row.extend(c.factors.iter().map(|v| format!("{v:?}")));
        row.push(c.status.to_string());
        row.push(c.objective.map(|v| format!("{v:?}")).unwrap_or_default());
        row.push(c.message.replace('\n', " "));
        match &c.metrics {
            Some(m) => row.extend(m.values().iter().map(|v| format!("{v:?}"))),
            None => row.extend(std::iter::repeat_n(String::new(), Metrics::NAMES.len())),
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}

pub fn output_paths(dir: &Path) -> (PathBuf, PathBuf) {
    (dir.join("candidates.csv"), dir.join("best.md"))
}
