//! The paper's experiments: the four scenarios, the noise study, sweeps and tuning.

use crate::ui::{jobs_or_cpus, progress_bar, require_packaged, say};
use anyhow::{Context, Result, bail};
use cosim::algorithm::Scheme;
use cosim::execution::Options;
use experiments::plots;
use indicatif::ProgressStyle;
use sphere_math::scenario::paper_scenarios;
use std::path::Path;

/// The noise study into `out_dir`; returns its Markdown.
pub fn noise_study(
    out_dir: &Path,
    ssp_file: &Path,
    scenarios: &[String],
    periods: &[f64],
    seeds: usize,
    jobs: Option<usize>,
) -> Result<String> {
    use experiments::noise::{self, PERIODS, Study};
    require_packaged(ssp_file)?;
    let periods = if periods.is_empty() {
        PERIODS.to_vec()
    } else {
        periods.to_vec()
    };
    let study = Study::new(scenarios, &periods, seeds)?;
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let jobs = jobs_or_cpus(jobs);
    let total = study.scenarios.len() * study.periods.len() * (study.seeds + 1);
    let bar = progress_bar("noise study");
    bar.set_length(total as u64);
    let started = std::time::Instant::now();
    let runner = experiments::sweep::Runner::new(jobs)?;
    let runs = noise::run(&study, ssp_file, &runner, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let (csv, md, png) = noise::output_paths(out_dir);
    noise::write_csv(&csv, &runs)?;
    let summary = noise::summarise(&study, &runs);
    plots::noise_study(&png, &summary)?;
    let text = noise::markdown(&study, &summary);
    std::fs::write(&md, &text).with_context(|| format!("writing {}", md.display()))?;
    say!(
        "noise study: {total} runs on {jobs} workers in {:.1} s -> {}, {}, {}",
        started.elapsed().as_secs_f64(),
        csv.display(),
        md.display(),
        png.display()
    );
    Ok(text)
}

pub fn paper(
    out_dir: &Path,
    ssp_file: &Path,
    step: f64,
    noise_seeds: usize,
    opts: Options,
) -> Result<()> {
    require_packaged(ssp_file)?;
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let mut runs = Vec::new();
    for s in paper_scenarios() {
        let csv = out_dir.join(format!("{}.csv", s.name));
        let bar = progress_bar(s.name);
        let run = experiments::run_scenario(ssp_file, &s, step, &csv, &opts, &|k, n| {
            bar.set_length(n as u64);
            bar.set_position(k as u64);
        })?;
        bar.finish_and_clear();
        let figures = plots::scenario_figures(out_dir, s.name, &run.table)?;
        let m = &run.metrics;
        say!(
            "{:>12}: steady max position error {:.2} mm, mean path distance {:.2} mm, max |u1| {:.3} rad/s, max |u2| {:.3} rad/s -> {} + {} plots",
            s.name,
            m.steady_max_position_error * 1e3,
            m.mean_path_distance * 1e3,
            m.max_abs_motor1_speed,
            m.max_abs_motor2_speed,
            csv.display(),
            figures.len()
        );
        runs.push(run);
    }
    let table = experiments::markdown(&runs);
    let claims = experiments::claims(&runs);
    let text = format!(
        "# The paper's experiments\n\nStep {step} s, {} scheme. Metrics as the README defines them (The model, experiments and metrics; steady window t >= T/2).\n\n{table}\n## The paper's claims\n\n{claims}",
        if opts.scheme == Scheme::Jacobi {
            "Jacobi"
        } else {
            "Gauss-Seidel (zero-delay)"
        }
    );
    let md = out_dir.join("metrics.md");
    std::fs::write(&md, &text).with_context(|| format!("writing {}", md.display()))?;
    say!("\n{table}\n{claims}\nwritten: {}", md.display());
    if noise_seeds > 0 {
        let study = noise_study(
            out_dir,
            ssp_file,
            &["line".to_string(), "circle".to_string()],
            &[],
            noise_seeds,
            None,
        )?;
        say!("\n{study}");
    }
    Ok(())
}

pub fn sweep(
    cases_file: &Path,
    out: &Path,
    jobs: Option<usize>,
    ssp_file: &Path,
    isolation: cosim::execution::isolated::Isolation,
) -> Result<()> {
    use experiments::sweep::{read_cases, run_cases, write_results};
    require_packaged(ssp_file)?;
    let cases = read_cases(cases_file)?;
    let jobs = jobs_or_cpus(jobs);
    let bar = progress_bar("cases");
    bar.set_length(cases.len() as u64);
    let started = std::time::Instant::now();
    let outcomes = run_cases(ssp_file, &cases, jobs, isolation, &|| bar.inc(1))?;
    let seconds = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    write_results(out, &cases, &outcomes)?;
    let count = |status: &str| outcomes.iter().filter(|o| o.status() == status).count();
    let unusual: Vec<String> = ["crashed", "timeout"]
        .iter()
        .filter(|s| count(s) > 0)
        .map(|s| format!(", {} {s}", count(s)))
        .collect();
    say!(
        "{} cases on {jobs} workers in {seconds:.2} s ({:.1} simulations/s): {} ok, {} error, {} diverged{} -> {}",
        cases.len(),
        cases.len() as f64 / seconds,
        count("ok"),
        count("error"),
        count("diverged"),
        unusual.concat(),
        out.display()
    );
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub fn tune(
    objective: &str,
    bounds: &str,
    seeds: usize,
    metric: &str,
    grid: usize,
    iterations: u64,
    out: &Path,
    jobs: Option<usize>,
    ssp_file: &Path,
) -> Result<()> {
    use experiments::tune::{
        Bounds, FACTORS, Tuner, metric_index, output_paths, parse_objective, write_candidates,
    };
    let metric_number = metric_index(metric)?;
    let terms = parse_objective(objective)?;
    if terms.is_empty() {
        bail!("no scenario given");
    }
    let bounds = Bounds::parse(bounds)?;
    require_packaged(ssp_file)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let bar = progress_bar("candidates");
    bar.set_style(
        ProgressStyle::with_template("{prefix:>12} {pos} evaluated {elapsed}").expect("template"),
    );
    let started = std::time::Instant::now();
    let tuner = Tuner {
        ssp: ssp_file,
        terms,
        seeds,
        metric: metric_number,
        runner: experiments::sweep::Runner::new(jobs_or_cpus(jobs))?,
        bounds,
        candidates: Default::default(),
        progress: &|n| bar.set_position(n as u64),
    };
    let best = experiments::tune::tune(&tuner, grid, iterations)?;
    bar.finish_and_clear();
    let candidates = tuner
        .candidates
        .into_inner()
        .map_err(|_| anyhow::anyhow!("candidate list poisoned"))?;
    let (csv_path, md_path) = output_paths(out);
    write_candidates(&csv_path, &candidates)?;
    let count = |s: &str| candidates.iter().filter(|c| c.status == s).count();
    let summary = format!(
        "{} candidates in {:.1} s: {} ok, {} unstable (fbeta <= fy, not run), {} diverged, {} error",
        candidates.len(),
        started.elapsed().as_secs_f64(),
        count("ok"),
        count("unstable"),
        count("diverged"),
        count("error")
    );
    let Some(best) = best else {
        bail!(
            "{summary}: no candidate could be scored (see {})",
            csv_path.display()
        );
    };
    let factors: Vec<String> = FACTORS
        .iter()
        .zip(best.factors)
        .map(|(n, v)| format!("{n} = {v:.4}"))
        .collect();
    let mut text = format!(
        "# Tuning `{objective}`\n\n{summary}.\n\nBest ({} phase): {}; objective ({metric}, averaged over {seeds} seed(s) in noisy scenarios) {:.6}.\n",
        best.phase,
        factors.join(", "),
        best.objective.unwrap_or(f64::NAN)
    );
    if let Some(m) = best.metrics {
        text.push_str("\n| metric | value |\n|---|---:|\n");
        for (n, v) in sphere_math::scenario::Metrics::NAMES.iter().zip(m.values()) {
            text.push_str(&format!("| {n} | {v:.6} |\n"));
        }
    }
    std::fs::write(&md_path, &text).with_context(|| format!("writing {}", md_path.display()))?;
    say!(
        "{text}\ncandidates: {}\nbest: {}",
        csv_path.display(),
        md_path.display()
    );
    Ok(())
}
