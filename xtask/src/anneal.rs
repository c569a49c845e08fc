//! `cargo xtask anneal`: minimise a built-in test function with the efficient optimiser (the
//! default of `optimise`), MSSA, single-chain SA or the GA and print one JSON object
//! (`best_value`, `best_x`, `evaluations`, `wall_s`, …) on stdout; `--trace FILE` also writes
//! the best-so-far curve (`evaluations,best_value`, one row per improvement) as CSV.
//!
//! Functions (`monorail_anneal::TestFunction`): `eq50` (the paper's Eq. 50, D = 34 on
//! [−5, 5]³⁴, minimum −849.098), `rastrigin`, `ackley`, `rosenbrock`, `schwefel` on their
//! standard boxes. `--starts` is the number of chains for `mssa` and the population size for
//! `ga`; `sa` is MSSA with one chain. All numerics live in `monorail_anneal`.

use std::{fmt::Write as _, num::NonZeroUsize, path::PathBuf, time::Instant};

use anyhow::Context;
use monorail_anneal as anneal;
use serde::Serialize;

use crate::output::input_error;

/// Optimiser on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum AlgorithmArg {
    /// Generalised simulated annealing with restarts and a local search (`optimise`'s
    /// default), scipy's `dual_annealing` schedule; `--budget` stops it.
    Efficient,
    /// Multi-start parallel simulated annealing (n chains in lockstep).
    Mssa,
    /// Simulated annealing with a single chain.
    Sa,
    /// The real-coded genetic algorithm baseline.
    Ga,
}

/// MSSA preset on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum PresetArg {
    /// T_i = 100, T_e = 0.01, C_l = 0.9, L_k = 100, n = 5 (the paper).
    Paper,
    /// T_i from an initial acceptance ratio of 0.8, T_e = 1e-6·T_i, L_k = max(100, 20·D).
    Default,
}

/// Flags of `cargo xtask anneal`.
#[derive(Debug, clap::Args)]
pub(crate) struct AnnealArgs {
    /// Test function: eq50, rastrigin, ackley, rosenbrock or schwefel.
    #[arg(long, value_name = "NAME")]
    function: String,
    /// Dimension D [default: 34 for eq50, else 10].
    #[arg(long, value_name = "D", allow_hyphen_values = true)]
    dim: Option<usize>,
    /// Optimiser.
    #[arg(long, value_enum, default_value_t = AlgorithmArg::Mssa)]
    algorithm: AlgorithmArg,
    /// Chains (mssa) or population size (ga) [default: 5 chains, population 100].
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    starts: Option<usize>,
    /// Evaluation budget E; MSSA/SA fit L_k so the whole schedule cools down within it
    /// [default: the schedule's own length; GA: 1000 generations].
    #[arg(long, value_name = "E", allow_hyphen_values = true)]
    budget: Option<u64>,
    /// Master seed.
    #[arg(long, value_name = "S", default_value_t = 0, allow_hyphen_values = true)]
    seed: u64,
    /// MSSA/SA schedule.
    #[arg(long, value_enum, default_value_t = PresetArg::Default)]
    preset: PresetArg,
    /// Worker threads for batch evaluation [default: sequential — a test function costs far
    /// less than handing a batch to a thread pool].
    #[arg(long, value_parser = crate::limits::parse_threads, allow_hyphen_values = true)]
    threads: Option<NonZeroUsize>,
    /// Write the best-so-far curve here (CSV `evaluations,best_value`).
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
}

/// Records every new overall best: (evaluations spent, value).
#[derive(Default)]
struct Trace(Vec<(u64, f64)>);

impl<E> anneal::Observer<E> for Trace {
    fn on_new_best(&mut self, event: anneal::NewBest<'_>) {
        self.0.push((event.n_evaluations, event.value));
    }
}

/// The printed result.
#[derive(Debug, Serialize)]
struct AnnealOutput {
    function: String,
    dim: usize,
    algorithm: &'static str,
    preset: Option<&'static str>,
    seed: u64,
    best_value: f64,
    best_x: Vec<f64>,
    known_minimum: f64,
    gap_to_minimum: f64,
    evaluations: u64,
    invalid_evaluations: u64,
    stop_reason: anneal::StopReason,
    initial_temperature: Option<f64>,
    wall_s: f64,
}

/// Refuses (before anything is allocated) a run whose memory or evaluations × dimensions are
/// above the limits in force (see [`crate::limits`]).
fn check_size(args: &AnnealArgs, dim: usize) -> anyhow::Result<()> {
    let starts = args.starts.unwrap_or(match args.algorithm {
        AlgorithmArg::Ga => 100,
        _ => 5,
    }) as f64;
    let evaluations = match args.budget {
        Some(budget) => budget as f64,
        None => match args.algorithm {
            // GaConfig::standard: 1000 generations.
            AlgorithmArg::Ga => 1e3 * starts,
            // EfficientConfig::default_preset: 1000 chains of D + 1, the local searches besides.
            AlgorithmArg::Efficient => 1e3 * (dim as f64 + 1.0) * 2.0,
            _ => {
                let preset = match args.preset {
                    PresetArg::Paper => anneal::Preset::Paper,
                    PresetArg::Default => anneal::Preset::Default,
                };
                let config = anneal::MssaConfig::preset(preset, dim.max(1), args.seed);
                let levels = config.n_levels().unwrap_or(150) as f64;
                starts * (1.0 + 20.0 + levels * f64::from(config.trials_per_level))
            }
        },
    };
    let d = dim as f64;
    // Per chain or individual: current, best, proposal and scratch vectors of dim f64 each.
    let memory = starts * d * 8.0 * 8.0 + 64.0 * 1024.0 * 1024.0;
    crate::limits::check(
        "anneal",
        &crate::limits::Estimate {
            memory_bytes: memory,
            work: evaluations * d,
            work_unit: "evaluations × dimensions",
            detail: format!(
                "{} evaluations of a {dim}-dimensional function, {} chains or individuals",
                crate::limits::fmt_count(evaluations),
                starts
            ),
            knobs: "--dim, --starts or --budget".to_owned(),
        },
    )
}

/// Runs `cargo xtask anneal`.
pub(crate) fn run(args: AnnealArgs) -> anyhow::Result<()> {
    let function: anneal::TestFunction =
        args.function.parse().map_err(|err: anneal::AnnealError| input_error(err.to_string()))?;
    let dim = args.dim.or(function.fixed_dim()).unwrap_or(10);
    check_size(&args, dim)?;
    let problem =
        anneal::TestProblem::new(function, dim).map_err(|err| input_error(err.to_string()))?;
    let parallelism = match args.threads {
        Some(n) => anneal::Parallelism::Threads(n),
        None => anneal::Parallelism::Sequential,
    };
    let start = Instant::now();
    let mut trace = Trace::default();
    let (best_value, best_x, stats, stop_reason, initial_temperature, preset) = match args.algorithm
    {
        AlgorithmArg::Mssa | AlgorithmArg::Sa => {
            let preset = match args.preset {
                PresetArg::Paper => anneal::Preset::Paper,
                PresetArg::Default => anneal::Preset::Default,
            };
            let mut config = anneal::MssaConfig::preset(preset, dim, args.seed);
            if args.algorithm == AlgorithmArg::Sa {
                if args.starts.is_some_and(|n| n != 1) {
                    return Err(input_error("--algorithm sa runs one chain; drop --starts"));
                }
                config.n_starts = 1;
            } else if let Some(n) = args.starts {
                config.n_starts = n;
            }
            if let Some(budget) = args.budget {
                // Stretch or shrink L_k so the schedule cools down within the budget.
                config = config.fit_to_budget(budget);
            }
            config.parallelism = parallelism;
            config.validate(dim).map_err(|err| input_error(err.to_string()))?;
            let report = anneal::minimise(&problem, &config, &mut trace).context("running MSSA")?;
            let name = match args.preset {
                PresetArg::Paper => "paper",
                PresetArg::Default => "default",
            };
            (
                report.best_value,
                report.best_x,
                report.stats,
                report.stop_reason,
                report.initial_temperature,
                Some(name),
            )
        }
        AlgorithmArg::Ga => {
            let mut config = anneal::GaConfig::standard(args.seed);
            if let Some(n) = args.starts {
                config.population_size = n;
            }
            if args.budget.is_some() {
                config.max_evaluations = args.budget;
                config.max_generations = None;
            }
            config.parallelism = parallelism;
            config.validate().map_err(|err| input_error(err.to_string()))?;
            let report =
                anneal::minimise_ga(&problem, &config, &mut trace).context("running the GA")?;
            (report.best_value, report.best_x, report.stats, report.stop_reason, None, None)
        }
        AlgorithmArg::Efficient => {
            if args.starts.is_some() {
                return Err(input_error("--algorithm efficient runs one chain; drop --starts"));
            }
            let mut config = anneal::EfficientConfig::default_preset(dim, args.seed);
            if let Some(budget) = args.budget {
                // The budget alone stops the run: restarts go on until it is spent.
                config.max_iterations = None;
                config.max_evaluations = Some(budget);
            }
            config.parallelism = parallelism;
            config.validate().map_err(|err| input_error(err.to_string()))?;
            let report = anneal::minimise_efficient(&problem, &config, &mut trace)
                .context("running the efficient optimiser")?;
            (report.best_value, report.best_x, report.stats, report.stop_reason, None, None)
        }
    };
    let wall_s = start.elapsed().as_secs_f64();
    let known_minimum = function.minimum(dim);
    let output = AnnealOutput {
        function: function.name().to_owned(),
        dim,
        algorithm: match args.algorithm {
            AlgorithmArg::Mssa => "mssa",
            AlgorithmArg::Sa => "sa",
            AlgorithmArg::Ga => "ga",
            AlgorithmArg::Efficient => "efficient",
        },
        preset,
        seed: args.seed,
        best_value,
        best_x,
        known_minimum,
        gap_to_minimum: best_value - known_minimum,
        evaluations: stats.n_evaluations,
        invalid_evaluations: stats.n_invalid(),
        stop_reason,
        initial_temperature,
        wall_s,
    };
    if let Some(path) = &args.trace {
        let mut csv = String::from("evaluations,best_value\n");
        for (evaluations, value) in &trace.0 {
            let _ = writeln!(csv, "{evaluations},{value:e}");
        }
        crate::output::write_atomic(path, csv.as_bytes())?;
    }
    println!("{}", serde_json::to_string_pretty(&output).context("serialising the result")?);
    Ok(())
}
