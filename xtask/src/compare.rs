//! `cargo xtask compare-sa-ga`: the paper's SA-versus-GA comparison on Eq. (50) (Fig. 10), over
//! several seeds: evaluations and wall time to reach each target value, final best, and
//! convergence plots.
//!
//! Algorithms (all with sequential evaluation — one Eq. 50 evaluation costs well under a
//! microsecond, so threads would only measure rayon's overhead):
//! - `mssa-default`: five chains, the default preset (T_i from an acceptance ratio of 0.8);
//! - `mssa-paper`: five chains, the paper's schedule (T_i = 100 … T_e = 0.01);
//! - `ga`: the real-coded GA (`GaConfig::standard`: N = 100, SBX, polynomial mutation), given the
//!   same evaluation budget as `mssa-default`.
//!
//! Every run goes to its own end (no early stop), and the time and evaluation count at which
//! the best first reaches each target are read from the observer's trace.
//!
//! Outputs in `OUT` (default `out/compare-sa-ga`): `comparison.json` (settings, per-run
//! results, per-target medians and the paper's figures), `convergence.svg` (median gap to the
//! minimum versus evaluations) and `convergence_time.svg` (versus wall time).

use std::{path::PathBuf, time::Instant};

use anyhow::Context;
use monorail_anneal as anneal;
use serde::Serialize;

use crate::{
    output::{input_error, write_json},
    plot::{LineChart, Series},
};

/// Flags of `cargo xtask compare-sa-ga`.
#[derive(Debug, clap::Args)]
pub(crate) struct CompareArgs {
    /// Seeds per algorithm (0, 1, …, K − 1).
    #[arg(long, value_name = "K", default_value_t = 10, allow_hyphen_values = true)]
    seeds: u64,
    /// Target values of Eq. (50) (its minimum on [−5, 5]³⁴ is −849.098).
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        default_value = "-840,-845,-848,-849"
    )]
    targets: Vec<f64>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "out/compare-sa-ga")]
    out: PathBuf,
}

/// The best-so-far trace of one run: (evaluations, seconds since start, best value).
struct Trace {
    start: Instant,
    points: Vec<(u64, f64, f64)>,
}

impl<E> anneal::Observer<E> for Trace {
    fn on_new_best(&mut self, event: anneal::NewBest<'_>) {
        self.points.push((event.n_evaluations, self.start.elapsed().as_secs_f64(), event.value));
    }
}

#[derive(Debug, Serialize)]
struct Hit {
    target: f64,
    evaluations: Option<u64>,
    time_s: Option<f64>,
}

#[derive(Debug, Serialize)]
struct Run {
    seed: u64,
    final_best: f64,
    gap_to_minimum: f64,
    evaluations: u64,
    wall_s: f64,
    stop_reason: anneal::StopReason,
    hits: Vec<Hit>,
    #[serde(skip)]
    trace: Vec<(u64, f64, f64)>,
}

#[derive(Debug, Serialize)]
struct TargetSummary {
    target: f64,
    n_reached: usize,
    /// Median over all seeds, a miss counting as +∞ (`null` when half or more missed).
    median_evaluations: Option<f64>,
    median_time_s: Option<f64>,
}

#[derive(Debug, Serialize)]
struct AlgorithmResult {
    name: &'static str,
    description: &'static str,
    median_final_best: f64,
    best_final_best: f64,
    worst_final_best: f64,
    median_wall_s: f64,
    targets: Vec<TargetSummary>,
    runs: Vec<Run>,
}

#[derive(Debug, Serialize)]
struct PaperFigures {
    sa_time_s: f64,
    ga_time_s: f64,
    ratio: f64,
    note: &'static str,
}

#[derive(Debug, Serialize)]
struct Comparison {
    function: &'static str,
    bounds: [f64; 2],
    minimum: f64,
    seeds: u64,
    evaluation: &'static str,
    algorithms: Vec<AlgorithmResult>,
    /// Per target: median time of the GA divided by that of each MSSA variant.
    ga_over_mssa_time_ratio: Vec<(f64, Option<f64>, Option<f64>)>,
    paper: PaperFigures,
}

fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    let mid = if n % 2 == 1 { values[n / 2] } else { 0.5 * (values[n / 2 - 1] + values[n / 2]) };
    mid.is_finite().then_some(mid)
}

fn hits(trace: &[(u64, f64, f64)], targets: &[f64]) -> Vec<Hit> {
    targets
        .iter()
        .map(|&target| {
            let first = trace.iter().find(|p| p.2 <= target);
            Hit { target, evaluations: first.map(|p| p.0), time_s: first.map(|p| p.1) }
        })
        .collect()
}

fn summarise(
    name: &'static str,
    description: &'static str,
    runs: Vec<Run>,
    targets: &[f64],
) -> AlgorithmResult {
    let mut finals: Vec<f64> = runs.iter().map(|r| r.final_best).collect();
    let mut walls: Vec<f64> = runs.iter().map(|r| r.wall_s).collect();
    let summaries = targets
        .iter()
        .enumerate()
        .map(|(idx, &target)| {
            let mut evals: Vec<f64> = runs
                .iter()
                .map(|r| r.hits[idx].evaluations.map_or(f64::INFINITY, |e| e as f64))
                .collect();
            let mut times: Vec<f64> =
                runs.iter().map(|r| r.hits[idx].time_s.unwrap_or(f64::INFINITY)).collect();
            TargetSummary {
                target,
                n_reached: runs.iter().filter(|r| r.hits[idx].evaluations.is_some()).count(),
                median_evaluations: median(&mut evals),
                median_time_s: median(&mut times),
            }
        })
        .collect();
    AlgorithmResult {
        name,
        description,
        median_final_best: median(&mut finals).unwrap_or(f64::NAN),
        best_final_best: finals.iter().copied().fold(f64::INFINITY, f64::min),
        worst_final_best: finals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        median_wall_s: median(&mut walls).unwrap_or(f64::NAN),
        targets: summaries,
        runs,
    }
}

/// Median gap to the minimum over runs, on a geometric grid of `x` (evaluations or seconds).
fn median_curve(runs: &[Run], by_time: bool) -> Vec<(f64, f64)> {
    let x_of = |p: &(u64, f64, f64)| if by_time { p.1 } else { p.0 as f64 };
    let x_max = runs.iter().filter_map(|r| r.trace.last().map(x_of)).fold(0.0, f64::max);
    let x_min = runs.iter().filter_map(|r| r.trace.first().map(x_of)).fold(f64::INFINITY, f64::min);
    if !(x_min.is_finite() && x_max > 0.0) {
        return Vec::new();
    }
    let x_min = x_min.max(x_max * 1e-6);
    let n_grid = 200;
    (0..=n_grid)
        .filter_map(|i| {
            let x = x_min * (x_max / x_min).powf(i as f64 / n_grid as f64);
            let mut gaps: Vec<f64> = runs
                .iter()
                .map(|r| {
                    r.trace
                        .iter()
                        .take_while(|p| x_of(p) <= x)
                        .last()
                        .map_or(f64::INFINITY, |p| p.2 - anneal::EQ50_MINIMUM)
                })
                .collect();
            // A gap below 1e-12 (rounding at the minimum) is drawn at 1e-12 on the log axis.
            median(&mut gaps).map(|g| (x, g.max(1e-12)))
        })
        .collect()
}

/// Runs `cargo xtask compare-sa-ga`.
pub(crate) fn run(args: CompareArgs) -> anyhow::Result<()> {
    if args.seeds == 0 {
        return Err(input_error("--seeds must be at least 1"));
    }
    if args.targets.is_empty() || args.targets.iter().any(|t| !t.is_finite()) {
        return Err(input_error("--targets must be finite numbers"));
    }
    // Per seed: the two MSSA presets and the GA on the 34-dimensional Eq. (50).
    let per_seed: f64 = [anneal::Preset::Default, anneal::Preset::Paper]
        .iter()
        .map(|&preset| {
            let config = anneal::MssaConfig::preset(preset, 34, 0);
            let levels = config.n_levels().unwrap_or(150) as f64;
            config.n_starts as f64 * (21.0 + levels * f64::from(config.trials_per_level))
        })
        .sum::<f64>()
        + anneal::GaConfig::standard(0).max_evaluations.map_or(1e5, |e| e as f64);
    let evaluations = args.seeds as f64 * per_seed;
    crate::limits::check(
        "compare-sa-ga",
        &crate::limits::Estimate {
            // Each run keeps its trace of (evaluations, time, best) points.
            memory_bytes: evaluations * 24.0 + 64.0 * 1024.0 * 1024.0,
            work: evaluations * 34.0,
            work_unit: "evaluations × dimensions",
            detail: format!(
                "{} seed(s) × three optimisers, {} evaluations of the 34-dimensional Eq. (50)",
                args.seeds,
                crate::limits::fmt_count(evaluations)
            ),
            knobs: "--seeds".to_owned(),
        },
    )?;
    let _lock = crate::output::lock_output_dir(&args.out, "--out")?;
    let problem = anneal::TestProblem::new(anneal::TestFunction::Eq50, 34)
        .context("building Eq. (50) on [-5, 5]^34")?;
    let mut mssa_default = Vec::new();
    let mut mssa_paper = Vec::new();
    let mut ga = Vec::new();
    for seed in 0..args.seeds {
        for (variant, runs) in [("default", &mut mssa_default), ("paper", &mut mssa_paper)] {
            let preset =
                if variant == "paper" { anneal::Preset::Paper } else { anneal::Preset::Default };
            let mut config = anneal::MssaConfig::preset(preset, 34, seed);
            config.parallelism = anneal::Parallelism::Sequential;
            let mut trace = Trace { start: Instant::now(), points: Vec::new() };
            let report = anneal::minimise(&problem, &config, &mut trace).context("running MSSA")?;
            let wall_s = trace.start.elapsed().as_secs_f64();
            runs.push(Run {
                seed,
                final_best: report.best_value,
                gap_to_minimum: report.best_value - anneal::EQ50_MINIMUM,
                evaluations: report.stats.n_evaluations,
                wall_s,
                stop_reason: report.stop_reason,
                hits: hits(&trace.points, &args.targets),
                trace: trace.points,
            });
        }
        let budget = mssa_default.last().map_or(448_905, |r: &Run| r.evaluations);
        let mut config = anneal::GaConfig::standard(seed);
        config.max_generations = None;
        config.max_evaluations = Some(budget);
        config.parallelism = anneal::Parallelism::Sequential;
        let mut trace = Trace { start: Instant::now(), points: Vec::new() };
        let report =
            anneal::minimise_ga(&problem, &config, &mut trace).context("running the GA")?;
        let wall_s = trace.start.elapsed().as_secs_f64();
        ga.push(Run {
            seed,
            final_best: report.best_value,
            gap_to_minimum: report.best_value - anneal::EQ50_MINIMUM,
            evaluations: report.stats.n_evaluations,
            wall_s,
            stop_reason: report.stop_reason,
            hits: hits(&trace.points, &args.targets),
            trace: trace.points,
        });
        eprintln!(
            "seed {seed}: mssa-default {:.4}, mssa-paper {:.4}, ga {:.4}",
            mssa_default.last().map_or(f64::NAN, |r| r.final_best),
            mssa_paper.last().map_or(f64::NAN, |r| r.final_best),
            ga.last().map_or(f64::NAN, |r| r.final_best),
        );
    }

    let algorithms = vec![
        summarise(
            "mssa-default",
            "5 chains, T_i from acceptance ratio 0.8, T_e = 1e-6 T_i, C_l = 0.9, L_k = 680",
            mssa_default,
            &args.targets,
        ),
        summarise(
            "mssa-paper",
            "5 chains, T_i = 100, T_e = 0.01, C_l = 0.9, L_k = 100 (the paper's schedule)",
            mssa_paper,
            &args.targets,
        ),
        summarise(
            "ga",
            "N = 100, (mu + lambda) survival, binary tournament, SBX eta 15 p 0.9, polynomial \
             mutation eta 20 p 1/D (pymoo's defaults); budget = mssa-default's evaluations",
            ga,
            &args.targets,
        ),
    ];
    let ratio = |idx: usize, t: usize| {
        let ga_time = algorithms[2].targets[t].median_time_s?;
        let mssa_time = algorithms[idx].targets[t].median_time_s?;
        Some(ga_time / mssa_time)
    };
    let ga_over_mssa_time_ratio =
        (0..args.targets.len()).map(|t| (args.targets[t], ratio(0, t), ratio(1, t))).collect();

    for (by_time, file, x_label) in [
        (false, "convergence.svg", "objective evaluations"),
        (true, "convergence_time.svg", "wall time (s), sequential evaluation"),
    ] {
        let curves: Vec<Vec<(f64, f64)>> =
            algorithms.iter().map(|a| median_curve(&a.runs, by_time)).collect();
        let series = algorithms
            .iter()
            .zip(&curves)
            .map(|(a, points)| Series { name: a.name.to_owned(), points })
            .collect();
        let title =
            format!("Eq. (50), D = 34: median gap to the minimum over {} seeds", args.seeds);
        LineChart {
            title: &title,
            x_label,
            y_label: "best − min (objective units)",
            log_x: true,
            log_y: true,
            series,
        }
        .write_svg(&args.out.join(file))?;
    }
    let comparison = Comparison {
        function: "eq50",
        bounds: [-5.0, 5.0],
        minimum: anneal::EQ50_MINIMUM,
        seeds: args.seeds,
        evaluation: "sequential (one thread); times include the optimiser's own overhead",
        ga_over_mssa_time_ratio,
        algorithms,
        paper: PaperFigures {
            sa_time_s: 0.028349,
            ga_time_s: 1.059630,
            ratio: 37.38,
            note: "paper Fig. 10(a): time to convergence of SA and GA on Eq. (50); target and \
                   GA settings not stated",
        },
    };
    write_json(&args.out.join("comparison.json"), &comparison)?;
    for algorithm in &comparison.algorithms {
        let mut line = format!(
            "{:<13} final best median {:.4} (min {:.4}, max {:.4}), wall {:.3} s;",
            algorithm.name,
            algorithm.median_final_best,
            algorithm.best_final_best,
            algorithm.worst_final_best,
            algorithm.median_wall_s
        );
        for t in &algorithm.targets {
            line.push_str(&format!(
                " {}: {}/{} reached, median {} evals {} s;",
                t.target,
                t.n_reached,
                comparison.seeds,
                t.median_evaluations.map_or("-".to_owned(), |e| format!("{e:.0}")),
                t.median_time_s.map_or("-".to_owned(), |s| format!("{s:.4}")),
            ));
        }
        println!("{line}");
    }
    println!("wrote {}", args.out.join("comparison.json").display());
    Ok(())
}
