//! `cargo xtask sensitivity`: Sobol' global sensitivity analysis of a model, ranking and the
//! top-k selection for the optimiser (the paper's Fig. 9 and its 14 of 34 parameters).
//!
//! Models: `--function ishigami` (a = 7, b = 0.1) or `--function sobol-g --g-coeffs a1,a2,…`;
//! or `--vehicle`: the vehicle's 34-parameter catalogue against ob and g₁…g₄, the optimise
//! pipeline's Sobol step alone (`--config FILE` as for `optimise`; see
//! [`crate::optimise::run_sensitivity`]). [`analyse_model`] takes any `BatchModel` with
//! parameter names, distributions and output names.
//!
//! Outputs in `OUT` (default `out/sensitivity`):
//! - `indices.csv`: `name,S1,S1_conf,ST,ST_conf` per parameter, in parameter order, for the
//!   first (primary) output; further outputs get `indices_<output>.csv`. `*_conf` are
//!   bootstrap half-widths at `--conf-level`.
//! - `selection.toml`: the `--top-k` parameters by total effect, most influential first, with
//!   their ranges, for the optimiser.
//! - `total_effect.svg`: bar chart of STᵢ sorted descending (Fig. 9).
//! - `summary.json`: run settings, convergence report, warnings and dropped blocks.
//!
//! All numerics live in `monorail_sensitivity`; this module parses flags and writes files.

use std::{
    fmt::Write as _,
    io::{IsTerminal, Write as _},
    num::NonZeroUsize,
    path::{Path, PathBuf},
    time::Instant,
};

use anyhow::Context;
use monorail_sensitivity as sensitivity;
use serde::Serialize;

use crate::{
    output::{input_error, write_atomic, write_json},
    plot::BarChart,
};

#[cfg(test)]
mod tests;

/// Test function on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum FunctionArg {
    /// Ishigami, a = 7, b = 0.1, x ∈ [−π, π]³ (analytic indices are printed alongside).
    Ishigami,
    /// Sobol' G-function with coefficients `--g-coeffs`, x ∈ [0, 1]^D.
    SobolG,
}

/// Flags of `cargo xtask sensitivity`.
#[derive(Debug, clap::Args)]
pub(crate) struct SensitivityArgs {
    /// Model to analyse.
    #[arg(long, value_enum, default_value_t = FunctionArg::Ishigami)]
    function: FunctionArg,
    /// Analyse the vehicle instead: the optimise pipeline's Sobol step over the parameter
    /// catalogue (writes `selection.toml` for `optimise --config`).
    #[arg(long, conflicts_with_all = ["function", "g_coeffs", "resamples", "conf_level", "second_order", "drop_failed"])]
    vehicle: bool,
    /// With --vehicle: optimise configuration (TOML, docs/config.md) for the vehicle,
    /// simulation, objective and `[selection]`.
    #[arg(long, value_name = "FILE", requires = "vehicle")]
    config: Option<PathBuf>,
    /// With --vehicle: the preset under the config file [default: quick].
    #[arg(long, value_enum, requires = "vehicle")]
    preset: Option<crate::pipeline::config::PresetArg>,
    /// With --vehicle: no progress bars, warnings only.
    #[arg(long, requires = "vehicle")]
    quiet: bool,
    /// G-function coefficients a1,a2,… (non-negative; small means influential).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0,1,4.5,9,99,99,99,99",
        allow_hyphen_values = true
    )]
    g_coeffs: Vec<f64>,
    /// Base sample size N (a power of two keeps Sobol' balance); N(D + 2) model runs
    /// [default: 8192; with --vehicle the config's `selection.samples`].
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    samples: Option<usize>,
    /// Seed of the scrambling and the bootstrap [default: 0; with --vehicle the config's].
    #[arg(long, allow_hyphen_values = true)]
    seed: Option<u64>,
    /// Bootstrap resamples for the confidence intervals (0 disables them).
    #[arg(long, default_value_t = 100, allow_hyphen_values = true)]
    resamples: usize,
    /// Confidence level of the intervals.
    #[arg(long, default_value_t = 0.95, allow_hyphen_values = true)]
    conf_level: f64,
    /// Worker threads [default: all cores].
    #[arg(long, value_parser = crate::limits::parse_threads, allow_hyphen_values = true)]
    threads: Option<NonZeroUsize>,
    /// Parameters to keep in `selection.toml` [default: min(14, D)].
    #[arg(long, allow_hyphen_values = true)]
    top_k: Option<usize>,
    /// Also estimate second-order indices (N(2D + 2) runs).
    #[arg(long)]
    second_order: bool,
    /// Skip (drop the Saltelli block of) failed runs instead of stopping at the first one.
    #[arg(long)]
    drop_failed: bool,
    /// Output directory [default: out/sensitivity, with --vehicle out/sensitivity-vehicle].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// With --vehicle: where the batches run (threads, or the ranks of an MPI job).
    #[command(flatten)]
    backend: crate::pipeline::backend::BackendArgs,
}

/// Run options shared by every model: what the flags say, independent of the model.
#[derive(Debug, Clone)]
pub(crate) struct Settings {
    /// Base sample size N.
    pub(crate) samples: usize,
    /// Seed of scrambling and bootstrap.
    pub(crate) seed: u64,
    /// Bootstrap resamples.
    pub(crate) resamples: usize,
    /// Confidence level.
    pub(crate) conf_level: f64,
    /// Threads (None: rayon's default pool).
    pub(crate) threads: Option<NonZeroUsize>,
    /// Parameters to select (None: min(14, D)).
    pub(crate) top_k: Option<usize>,
    /// Second-order indices.
    pub(crate) second_order: bool,
    /// Drop failed blocks instead of stopping.
    pub(crate) drop_failed: bool,
}

/// Runs `cargo xtask sensitivity`.
pub(crate) fn run(args: SensitivityArgs) -> anyhow::Result<()> {
    if args.vehicle {
        return crate::optimise::run_sensitivity(crate::optimise::VehicleSensitivityArgs {
            config: args.config,
            preset: args.preset,
            seed: args.seed,
            samples: args.samples,
            top_k: args.top_k,
            threads: args.threads,
            out: args.out.unwrap_or_else(|| PathBuf::from("out/sensitivity-vehicle")),
            quiet: args.quiet,
            backend: args.backend,
        });
    }
    if args.backend.backend != crate::pipeline::backend::Backend::Threads {
        return Err(crate::output::input_error(
            "--backend mpi: only with --vehicle (the analytic functions take microseconds per \
             evaluation: distributing them gains nothing)",
        ));
    }
    let out = args.out.unwrap_or_else(|| PathBuf::from("out/sensitivity"));
    let settings = Settings {
        samples: args.samples.unwrap_or(8192),
        seed: args.seed.unwrap_or(0),
        resamples: args.resamples,
        conf_level: args.conf_level,
        threads: args.threads,
        top_k: args.top_k,
        second_order: args.second_order,
        drop_failed: args.drop_failed,
    };
    match args.function {
        FunctionArg::Ishigami => {
            let model = sensitivity::Ishigami::standard();
            let report = analyse_model(
                &model,
                &sensitivity::Ishigami::parameter_space(),
                &["ishigami".to_owned()],
                &settings,
                &out,
            )?;
            print_analytic(&report, &model.analytic());
        }
        FunctionArg::SobolG => {
            let model = sensitivity::SobolG::new(args.g_coeffs)
                .map_err(|err| input_error(format!("--g-coeffs: {err}")))?;
            let report = analyse_model(
                &model,
                &model.parameter_space(),
                &["g".to_owned()],
                &settings,
                &out,
            )?;
            print_analytic(&report, &model.analytic());
        }
    }
    Ok(())
}

/// Terminal progress bar on stderr (drawn only when stderr is a terminal).
struct ProgressBar {
    enabled: bool,
    start: Instant,
    last_percent: Option<usize>,
}

impl sensitivity::Observer for ProgressBar {
    fn rows_evaluated(&mut self, n_done: usize, n_total: usize) {
        if !self.enabled || n_total == 0 {
            return;
        }
        let percent = n_done * 100 / n_total;
        if self.last_percent == Some(percent) {
            return;
        }
        self.last_percent = Some(percent);
        let filled = percent * 40 / 100;
        let elapsed_s = self.start.elapsed().as_secs_f64();
        let mut stderr = std::io::stderr().lock();
        let _ = write!(
            stderr,
            "\r  evaluating [{}{}] {percent:3}% {n_done}/{n_total} rows, {elapsed_s:.1} s",
            "#".repeat(filled),
            ".".repeat(40 - filled)
        );
        if n_done == n_total {
            let _ = writeln!(stderr);
        }
        let _ = stderr.flush();
    }
}

/// Analyses any model: design, evaluation (with progress), indices, files in `out`.
/// `output_names` names the model's outputs (the first is the primary one for the selection).
pub(crate) fn analyse_model<M>(
    model: &M,
    space: &sensitivity::ParameterSpace,
    output_names: &[String],
    settings: &Settings,
    out: &Path,
) -> anyhow::Result<sensitivity::RunReport<M::Error>>
where
    M: sensitivity::BatchModel,
    M::Error: std::error::Error + Send + Sync + 'static,
{
    use sensitivity::SensitivityError as E;
    anyhow::ensure!(
        output_names.len() == model.n_outputs(),
        "{} output names for a model with {} outputs",
        output_names.len(),
        model.n_outputs()
    );
    let n_params = space.n_params();
    let top_k = settings.top_k.unwrap_or(n_params.min(14));
    if top_k == 0 || top_k > n_params {
        return Err(input_error(format!("--top-k must be 1..={n_params}, got {top_k}")));
    }
    let parallelism = settings
        .threads
        .map_or(sensitivity::Parallelism::CurrentPool, sensitivity::Parallelism::Threads);
    let config = sensitivity::RunConfig {
        design: sensitivity::DesignConfig {
            n_base: settings.samples,
            second_order: settings.second_order,
            sequence: sensitivity::SobolConfig {
                skip: 0,
                scrambling: sensitivity::Scrambling::LinearMatrixShift { seed: settings.seed },
                resolution_bits: 32,
            },
        },
        evaluation: sensitivity::EvaluationConfig {
            failure_policy: if settings.drop_failed {
                sensitivity::FailurePolicy::DropBlock
            } else {
                sensitivity::FailurePolicy::Fail
            },
            parallelism,
        },
        analysis: sensitivity::AnalysisConfig {
            n_resamples: settings.resamples,
            conf_level: settings.conf_level,
            seed: settings.seed,
            second_order: settings.second_order,
            parallelism,
            convergence: sensitivity::ConvergenceCriteria { max_change: 0.02, max_conf: 0.05 },
        },
    };
    let layout = sensitivity::DesignLayout::new(settings.samples, n_params, settings.second_order)
        .map_err(|err| input_error(format!("--samples: {err}")))?;
    let rows = layout.n_rows() as f64;
    let (k, m, n) = (n_params as f64, output_names.len() as f64, settings.samples as f64);
    let resamples = settings.resamples as f64;
    let threads = crate::limits::pool_size(settings.threads) as f64;
    crate::limits::check(
        "sensitivity",
        &crate::limits::Estimate {
            // The design and its outputs, the bootstrap's index draws per thread and its
            // resampled indices (first and total order, each output and parameter).
            memory_bytes: rows * (k + m) * 8.0 * 2.0
                + threads * n * 8.0 * 4.0
                + resamples * k * m * 8.0 * 4.0
                + 64.0 * 1024.0 * 1024.0,
            work: rows * k + resamples * n * k * m,
            work_unit: "evaluations × dimensions",
            detail: format!(
                "{} design rows of {n_params} parameters, {} bootstrap resamples of N = {}",
                crate::limits::fmt_count(rows),
                settings.resamples,
                settings.samples
            ),
            knobs: "--samples, --resamples or the number of --g-coeffs".to_owned(),
        },
    )?;
    let _lock = crate::output::lock_output_dir(out, "--out")?;
    println!(
        "sensitivity: D = {n_params}, N = {}, {} model runs, {} resamples",
        settings.samples,
        layout.n_rows(),
        settings.resamples
    );
    let mut progress = ProgressBar {
        enabled: std::io::stderr().is_terminal(),
        start: Instant::now(),
        last_percent: None,
    };
    let start = Instant::now();
    let report =
        sensitivity::run(model, space, &config, &mut progress).map_err(|err| match err {
            sensitivity::EvaluationError::Sensitivity(
                inner @ (E::InvalidConfidenceLevel { .. }
                | E::TooFewResamples { .. }
                | E::TooFewBaseRows { .. }
                | E::ThreadPool { .. }),
            ) => input_error(inner.to_string()),
            other => anyhow::Error::new(other).context("sensitivity run failed"),
        })?;
    let elapsed_s = start.elapsed().as_secs_f64();

    for (output_idx, (analysis, output_name)) in
        report.analysis.outputs.iter().zip(output_names).enumerate()
    {
        let file = if output_idx == 0 {
            "indices.csv".to_owned()
        } else {
            format!("indices_{output_name}.csv")
        };
        write_indices_csv(&out.join(file), space, &analysis.indices)?;
    }
    let primary = &report.analysis.outputs[0].indices;
    let selection = sensitivity::select(primary, sensitivity::SelectionRule::TopK(top_k))
        .context("selecting the top-k parameters")?;
    write_selection(&out.join("selection.toml"), space, primary, &selection, &output_names[0])?;
    let ranking = sensitivity::rank_by_total(primary);
    let labels: Vec<String> = ranking.iter().map(|&i| space.parameters()[i].name.clone()).collect();
    let sorted_total: Vec<f64> = ranking.iter().map(|&i| primary.total[i]).collect();
    let sorted_conf: Vec<f64> = ranking.iter().map(|&i| primary.total_conf[i]).collect();
    BarChart {
        title: &format!(
            "Sobol total-effect indices of {} (N = {})",
            output_names[0], settings.samples
        ),
        y_label: "total-effect index ST (dimensionless)",
        labels: &labels,
        groups: vec![("ST".to_owned(), &sorted_total)],
        error_bars: Some(&sorted_conf),
    }
    .write_svg(&out.join("total_effect.svg"))?;
    write_json(
        &out.join("summary.json"),
        &summary(&report, space, output_names, settings, layout.n_rows(), elapsed_s),
    )?;

    println!("{:>12} {:>9} {:>9} {:>9} {:>9}", "name", "S1", "±", "ST", "±");
    for &i in &ranking {
        println!(
            "{:>12} {:>9.4} {:>9.4} {:>9.4} {:>9.4}",
            space.parameters()[i].name,
            primary.first_order[i],
            primary.first_order_conf[i],
            primary.total[i],
            primary.total_conf[i]
        );
    }
    for warning in &report.analysis.warnings {
        println!("warning: {}", describe_warning(warning, space, output_names));
    }
    if !report.dropped.is_empty() {
        println!(
            "warning: dropped {} of {} Saltelli blocks after failed runs",
            report.dropped.len(),
            settings.samples
        );
    }
    println!("done in {elapsed_s:.2} s; results in {}", out.display());
    Ok(report)
}

fn print_analytic(
    report: &sensitivity::RunReport<std::convert::Infallible>,
    exact: &sensitivity::AnalyticIndices,
) {
    let indices = &report.analysis.outputs[0].indices;
    let max_err = |est: &[f64], exact: &[f64]| {
        est.iter().zip(exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
    };
    println!(
        "analytic: max |S1 - exact| = {:.4}, max |ST - exact| = {:.4}",
        max_err(&indices.first_order, &exact.first_order),
        max_err(&indices.total, &exact.total)
    );
}

fn write_indices_csv(
    path: &Path,
    space: &sensitivity::ParameterSpace,
    indices: &sensitivity::SobolIndices,
) -> anyhow::Result<()> {
    let mut text = String::from("name,S1,S1_conf,ST,ST_conf\n");
    for (i, param) in space.parameters().iter().enumerate() {
        writeln!(
            text,
            "{},{},{},{},{}",
            param.name,
            indices.first_order[i],
            indices.first_order_conf[i],
            indices.total[i],
            indices.total_conf[i]
        )
        .expect("writing to a String cannot fail");
    }
    write_atomic(path, text.as_bytes())
}

/// One selected parameter in `selection.toml`.
#[derive(Debug, Serialize)]
struct SelectedParameter {
    name: String,
    /// Rank by total effect, 1 = most influential.
    rank: usize,
    distribution: &'static str,
    lower: f64,
    upper: f64,
    total_effect: f64,
    total_effect_conf: f64,
    first_order: f64,
}

/// Schema of `selection.toml`.
#[derive(Debug, Serialize)]
struct SelectionFile {
    schema_version: u32,
    output: String,
    rule: String,
    parameters: Vec<SelectedParameter>,
}

fn write_selection(
    path: &Path,
    space: &sensitivity::ParameterSpace,
    indices: &sensitivity::SobolIndices,
    selection: &sensitivity::Selection,
    output_name: &str,
) -> anyhow::Result<()> {
    let parameters = selection
        .param_indices
        .iter()
        .enumerate()
        .map(|(rank_idx, &i)| {
            let param = &space.parameters()[i];
            let (distribution, (lower, upper)) = match param.distribution {
                sensitivity::Distribution::Uniform { .. } => {
                    ("uniform", param.distribution.support())
                }
                sensitivity::Distribution::LogUniform { .. } => {
                    ("log-uniform", param.distribution.support())
                }
                sensitivity::Distribution::Normal { mean, std_dev } => {
                    ("normal", (mean - 3.0 * std_dev, mean + 3.0 * std_dev))
                }
                _ => ("other", param.distribution.support()),
            };
            SelectedParameter {
                name: param.name.clone(),
                rank: rank_idx + 1,
                distribution,
                lower,
                upper,
                total_effect: indices.total[i],
                total_effect_conf: indices.total_conf[i],
                first_order: indices.first_order[i],
            }
        })
        .collect();
    let file = SelectionFile {
        schema_version: 1,
        output: output_name.to_owned(),
        rule: format!("top {} by Sobol total-effect index", selection.param_indices.len()),
        parameters,
    };
    let mut text = String::from(
        "# Parameters selected by `cargo xtask sensitivity`, most influential first.\n\
         # lower/upper: the sampled range (normal: mean ± 3 sd).\n",
    );
    text.push_str(&toml::to_string(&file).context("serialising selection.toml")?);
    write_atomic(path, text.as_bytes())
}

fn describe_warning(
    warning: &sensitivity::SensitivityWarning,
    space: &sensitivity::ParameterSpace,
    output_names: &[String],
) -> String {
    use sensitivity::SensitivityWarning as W;
    let name = |i: usize| space.parameters()[i].name.as_str();
    match warning {
        W::NegativeIndex { output_idx, param_idx, order, value, conf } => {
            let which = match order {
                sensitivity::IndexOrder::First => format!("S1({})", name(*param_idx)),
                sensitivity::IndexOrder::Total => format!("ST({})", name(*param_idx)),
                sensitivity::IndexOrder::Second { other } => {
                    format!("S2({}, {})", name(*param_idx), name(*other))
                }
                _ => format!("an index of {}", name(*param_idx)),
            };
            format!(
                "{}: {which} = {value:.4} ± {conf:.4} is clearly negative; increase --samples",
                output_names[*output_idx]
            )
        }
        W::ConstantOutput { output_idx } => {
            format!("{}: output is constant; indices are 0", output_names[*output_idx])
        }
        W::NotConverged { output_idx, max_change, max_conf } => format!(
            "{}: not converged (max change N/2 -> N {max_change:.4}, max half-width {max_conf:.4}); increase --samples",
            output_names[*output_idx]
        ),
        other => format!("{other:?}"),
    }
}

#[derive(Debug, Serialize)]
struct OutputSummary {
    name: String,
    converged: bool,
    max_change_first_order: f64,
    max_change_total: f64,
    max_conf_first_order: f64,
    max_conf_total: f64,
}

#[derive(Debug, Serialize)]
struct Summary {
    n_params: usize,
    n_base: usize,
    n_model_runs: usize,
    n_base_used: usize,
    n_dropped_blocks: usize,
    dropped_base_rows: Vec<usize>,
    seed: u64,
    resamples: usize,
    conf_level: f64,
    z: f64,
    threads: Option<usize>,
    second_order: bool,
    scrambling: &'static str,
    elapsed_s: f64,
    parameters: Vec<String>,
    outputs: Vec<OutputSummary>,
    warnings: Vec<String>,
}

fn summary<E>(
    report: &sensitivity::RunReport<E>,
    space: &sensitivity::ParameterSpace,
    output_names: &[String],
    settings: &Settings,
    n_model_runs: usize,
    elapsed_s: f64,
) -> Summary {
    Summary {
        n_params: space.n_params(),
        n_base: settings.samples,
        n_model_runs,
        n_base_used: report.analysis.n_base_used,
        n_dropped_blocks: report.dropped.len(),
        dropped_base_rows: report.dropped.iter().map(|d| d.base_idx).collect(),
        seed: settings.seed,
        resamples: settings.resamples,
        conf_level: settings.conf_level,
        z: report.analysis.z,
        threads: settings.threads.map(NonZeroUsize::get),
        second_order: settings.second_order,
        scrambling: "Sobol' (Joe-Kuo 6.21201) with LMS + digital shift, 32 bits",
        elapsed_s,
        parameters: space.names().map(str::to_owned).collect(),
        outputs: report
            .analysis
            .outputs
            .iter()
            .zip(output_names)
            .map(|(analysis, name)| OutputSummary {
                name: name.clone(),
                converged: analysis.convergence.converged,
                max_change_first_order: analysis.convergence.max_change_first_order,
                max_change_total: analysis.convergence.max_change_total,
                max_conf_first_order: analysis.convergence.max_conf_first_order,
                max_conf_total: analysis.convergence.max_conf_total,
            })
            .collect(),
        warnings: report
            .analysis
            .warnings
            .iter()
            .map(|w| describe_warning(w, space, output_names))
            .collect(),
    }
}
