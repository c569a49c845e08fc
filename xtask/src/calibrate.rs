//! `cargo xtask calibrate`: the digital twin (paper §Data training, Figs. 6–7; docs/method.md §7).
//!
//! Fits the chosen parameters' correction exponents x (k = 10ˣk₀, Eq. 21) with MSSA so that the
//! simulated lateral and vertical Sperling indices match measured ones at one or more speeds.
//! The misfit minimised is the relative r.m.s. error √(mean((W_sim − W_meas)/W_meas)²); every
//! evaluation runs each measured speed once, on the vehicle file's irregularity seed (common
//! random numbers).
//!
//! The method (the misfit, goodness of fit, identifiability) is
//! [`monorail_study::calibration`]; this command reads the flags and files, runs it on the
//! thread pool and writes the results.
//!
//! Writes to `OUT` (default `out/calibrate`): `calibrated_vehicle.toml`, `calibration.json`,
//! `fit.csv` (per measurement: measured, simulated before and after), `fit_lateral.svg` and
//! `fit_vertical.svg` (measured vs simulated over speed).
//!
//! `--write-synthetic FILE` instead writes a synthetic measurement file: the vehicle with the
//! `--truth` corrections simulated at `--speeds`, every sensor point and direction, times
//! (1 + `--noise-rel`·z), z standard normal from `--noise-seed`; its header says so.

use std::{
    num::NonZeroUsize,
    path::{Path, PathBuf},
    time::Instant,
};

use anyhow::Context;
use monorail_anneal as anneal;
use monorail_metrics::MetricsConfig;
use monorail_vehicle::{ParamId, ParameterCatalogue, VehicleDescription, correction_factor};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use monorail_study::calibration::{
    Calibration, FreeParameter, GoodnessOfFit, Identifiability, goodness, identifiability,
    resolve_parameters,
};

use crate::{
    output::{input_error, write_atomic, write_json},
    pipeline::{
        self,
        backend::{BackendArgs, ProblemRows, ScatteredProblem, Session},
        input,
        measurements::{self, Axis, Measurement, Point},
        progress::Progress,
        vehicle::{check_record_length, corrected, kmh_to_m_per_s, simulate_report},
    },
    plot::{LineChart, Series},
};

/// The default free parameters: the air springs' lateral stiffness and vertical damping.
const DEFAULT_PARAMS: &str =
    "front.air_spring.ky,rear.air_spring.ky,front.air_spring.cz,rear.air_spring.cz";

/// Flags of `cargo xtask calibrate`.
#[derive(Debug, clap::Args)]
pub(crate) struct CalibrateArgs {
    /// Measured Sperling indices (CSV: speed_kmh,direction,sensor_point,sperling).
    #[arg(long, value_name = "FILE", required_unless_present = "write_synthetic")]
    measurements: Option<PathBuf>,
    /// Parameters to fit, comma-separated catalogue names.
    #[arg(long, value_name = "NAMES", value_delimiter = ',', default_value = DEFAULT_PARAMS)]
    params: Vec<String>,
    /// Vehicle description to calibrate [default: the embedded default vehicle].
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// Parameter catalogue (x-ranges) [default: the embedded default catalogue].
    #[arg(long, value_name = "FILE")]
    catalogue: Option<PathBuf>,
    /// Simulated duration per run, s [default: the vehicle file's].
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    duration_s: Option<f64>,
    /// Annealing starts.
    #[arg(long, default_value_t = 4, allow_hyphen_values = true)]
    starts: usize,
    /// Evaluation budget of the annealing (each evaluation runs every measured speed once).
    #[arg(long, default_value_t = 240, allow_hyphen_values = true)]
    budget: u64,
    /// Seed of the annealing.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
    seed: u64,
    /// Worker threads [default: all cores].
    #[arg(long, value_parser = crate::limits::parse_threads, allow_hyphen_values = true)]
    threads: Option<NonZeroUsize>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "out/calibrate")]
    out: PathBuf,
    /// Only warnings on stderr.
    #[arg(long)]
    quiet: bool,
    /// Write a synthetic measurement file instead of calibrating.
    #[arg(long, value_name = "FILE")]
    write_synthetic: Option<PathBuf>,
    /// Synthetic data: the "true" corrections, `name=x,…`.
    #[arg(long, value_name = "NAME=X,...", value_delimiter = ',', requires = "write_synthetic")]
    truth: Vec<String>,
    /// Synthetic data: speeds, km/h.
    #[arg(long, value_delimiter = ',', default_value = "40,50,60", allow_hyphen_values = true)]
    speeds: Vec<f64>,
    /// Synthetic data: relative standard deviation of the measurement noise.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    noise_rel: f64,
    /// Synthetic data: seed of the noise.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
    noise_seed: u64,
    /// Where the annealing's batches run (threads, or the ranks of an MPI job).
    #[command(flatten)]
    backend: BackendArgs,
}

/// What every rank of `--backend mpi` builds the calibration from (JSON; floats round-trip).
#[derive(Debug, Serialize, Deserialize)]
struct CalibrationSpec {
    /// The base vehicle (duration override applied), as TOML.
    vehicle_toml: String,
    /// The free parameters: catalogue name, x_min, x_max.
    parameters: Vec<(String, f64, f64)>,
    /// The measurement file's text.
    measurements_csv: String,
}

impl CalibrationSpec {
    /// A worker's model: the calibration built from `bytes`, as rows.
    fn build_rows(bytes: &[u8]) -> anyhow::Result<ProblemRows<Box<Calibration>>> {
        let spec: CalibrationSpec = serde_json::from_slice(bytes)
            .map_err(|err| anyhow::anyhow!("the shared configuration: {err}"))?;
        let base = VehicleDescription::from_toml_str(&spec.vehicle_toml)
            .map_err(|err| anyhow::anyhow!("the shared vehicle: {err}"))?;
        let parameters = spec
            .parameters
            .iter()
            .map(|(name, x_min, x_max)| {
                let id: ParamId = name.parse()?;
                Ok(FreeParameter { id, x_min: *x_min, x_max: *x_max })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let measurements = measurements::parse(&spec.measurements_csv)
            .map_err(|err| anyhow::anyhow!("the shared measurements: {err}"))?;
        Ok(ProblemRows(Box::new(Calibration::new(base, parameters, measurements)?)))
    }
}

/// Validated parameter names → ids and their catalogue ranges; problems are input errors
/// naming `flag`.
fn resolve_params(
    names: &[String],
    catalogue: &ParameterCatalogue,
    flag: &str,
) -> anyhow::Result<Vec<FreeParameter>> {
    resolve_parameters(names, catalogue)
        .map_err(|message| input_error(format!("{flag}: {message}")))
}

/// Progress of the annealing.
struct Watch {
    bar: indicatif::ProgressBar,
    n_invalid: u64,
}

impl anneal::Observer<String> for Watch {
    fn on_invalid(&mut self, event: anneal::InvalidPoint<'_, String>) {
        self.n_invalid += 1;
        if self.n_invalid <= 5 {
            let reason = match event.failure {
                anneal::Failure::Error(message) => message,
                anneal::Failure::NonFinite(value) => format!("non-finite misfit {value}"),
            };
            tracing::warn!("evaluation {} rejected: {reason}", event.n_evaluations);
        }
    }

    fn on_new_best(&mut self, event: anneal::NewBest<'_>) {
        self.bar.set_message(format!("best misfit {:.4}", event.value));
    }

    fn on_level(&mut self, record: &anneal::LevelRecord) -> std::ops::ControlFlow<()> {
        self.bar.set_position(record.n_evaluations);
        tracing::info!(
            "level {:>3}: T = {:.3e}, best relative r.m.s. error = {:.5}",
            record.level_idx,
            record.temperature,
            record.best_value
        );
        std::ops::ControlFlow::Continue(())
    }
}

/// One free parameter before and after.
#[derive(Debug, Serialize)]
struct Fitted {
    name: String,
    unit: &'static str,
    x: f64,
    factor: f64,
    before: f64,
    after: f64,
    x_min: f64,
    x_max: f64,
}

/// One row of the fit table.
#[derive(Debug, Serialize)]
struct FitRow {
    #[serde(flatten)]
    measurement: Measurement,
    simulated_before: f64,
    simulated_after: f64,
    relative_error: f64,
}

/// `calibration.json`.
#[derive(Debug, Serialize)]
struct CalibrationFile {
    schema_version: u32,
    measurements_file: String,
    vehicle: String,
    parameters: Vec<Fitted>,
    goodness_of_fit: GoodnessOfFit,
    goodness_of_fit_before: GoodnessOfFit,
    identifiability: Identifiability,
    fit: Vec<FitRow>,
    evaluations: u64,
    invalid_evaluations: u64,
    stop_reason: anneal::StopReason,
    seed: u64,
    irregularity_seed: u64,
    duration_s: f64,
    threads: usize,
    wall_time_s: f64,
}

/// Refuses a calibration whose runs (`n_evaluations` of every speed in `speeds_kmh`,
/// `threads` at once) exceed the limits in force (see [`crate::limits`]); `source` names where
/// the speeds came from. Non-positive speeds are left to the calibration's own checks.
fn check_size(
    base: &VehicleDescription,
    speeds_kmh: &[f64],
    n_evaluations: f64,
    threads: usize,
    source: &str,
) -> anyhow::Result<()> {
    let mut worst: Option<crate::limits::Estimate> = None;
    let mut work = 0.0;
    for &v in speeds_kmh.iter().filter(|v| v.is_finite() && **v > 0.0) {
        let mut description = base.clone();
        description.run.speed_m_per_s = kmh_to_m_per_s(v);
        let estimate = crate::limits::vehicle_runs(
            &description,
            n_evaluations,
            threads,
            &format!("--budget, --duration-s or {source}"),
        );
        work += estimate.work;
        if worst.as_ref().is_none_or(|w| estimate.memory_bytes > w.memory_bytes) {
            worst = Some(estimate);
        }
    }
    match worst {
        Some(mut estimate) => {
            estimate.work = work;
            estimate.detail =
                format!("{} speed(s); the largest: {}", speeds_kmh.len(), estimate.detail);
            crate::limits::check("calibrate", &estimate)
        }
        None => Ok(()),
    }
}

/// Runs `cargo xtask calibrate`.
pub(crate) fn run(args: CalibrateArgs) -> anyhow::Result<()> {
    let session = Session::start(&args.backend)?;
    if session.is_worker() {
        return session.serve(args.threads, CalibrationSpec::build_rows);
    }
    let progress = Progress::init(args.quiet);
    let started = Instant::now();
    let catalogue = input::load_catalogue(args.catalogue.as_deref())?;
    let mut base = input::load_vehicle(args.vehicle.as_deref())?;
    if let Some(t) = args.duration_s {
        if !(t.is_finite() && t > 0.0) {
            return Err(input_error(format!("--duration-s must be a positive duration, got {t}")));
        }
        base.run.duration_s = t;
        base.run.validate().map_err(|err| input_error(format!("--duration-s: {err}")))?;
    }
    check_record_length(&base)
        .map_err(|message| input_error(format!("--duration-s: {message}")))?;
    let (pool, n_threads) = pipeline::thread_pool(args.threads)?;
    if let Some(path) = &args.write_synthetic {
        check_size(&base, &args.speeds, 1.0, n_threads, "--speeds")?;
        return pool.install(|| write_synthetic(&args, path, &catalogue, &base));
    }
    let measurements_path = args.measurements.as_deref().expect("invariant: clap requires it");
    let text = input::read_text(measurements_path)?;
    let measurements = measurements::parse(&text)
        .map_err(|err| input_error(format!("{}: {err}", measurements_path.display())))?;
    let params = resolve_params(&args.params, &catalogue, "--params")?;
    if args.starts == 0 {
        return Err(input_error("--starts must be at least 1"));
    }
    if args.budget < args.starts as u64 {
        return Err(input_error(format!(
            "--budget must be at least --starts = {}, got {}",
            args.starts, args.budget
        )));
    }
    let model = Calibration::new(base.clone(), params.clone(), measurements.clone())
        .context("setting up the calibration")?;
    let speeds_kmh = model.speeds_kmh().to_vec();
    check_size(
        &base,
        &speeds_kmh,
        args.budget as f64 + 2.0,
        n_threads,
        "the measurements' speeds",
    )?;
    let _lock = crate::output::lock_output_dir(&args.out, "--out")?;
    let dim = params.len();
    let config = model.default_schedule(args.starts, args.budget, args.seed);
    tracing::info!(
        "calibrate: {} measurements at {} speed(s), {} free parameters, {} starts, budget {}",
        measurements.len(),
        speeds_kmh.len(),
        dim,
        args.starts,
        args.budget
    );
    let vehicle_toml = base.to_toml_string();
    anyhow::ensure!(
        VehicleDescription::from_toml_str(&vehicle_toml).ok().as_ref() == Some(&base),
        "invariant: the vehicle description round-trips through TOML"
    );
    let spec = serde_json::to_vec(&CalibrationSpec {
        vehicle_toml,
        parameters: params.iter().map(|p| (p.id.to_string(), p.x_min, p.x_max)).collect(),
        measurements_csv: text.clone(),
    })?;
    let bar = progress.bar(args.budget, "calibrating");
    let (before, report, after) = session.run(&spec, String::new, &pool, |dispatcher| {
        let before = model.reports(&vec![0.0; dim]).context("running the uncalibrated vehicle")?;
        let mut watch = Watch { bar: bar.clone(), n_invalid: 0 };
        // The annealing's batches on the backend; the single runs on this process.
        let problem = ScatteredProblem::new(&model, dispatcher);
        let report =
            anneal::minimise(&problem, &config, &mut watch).context("calibration failed")?;
        bar.finish_with_message(format!("best misfit {:.4}", report.best_value));
        let after = model.reports(&report.best_x).context("running the calibrated vehicle")?;
        Ok((before, report, after))
    })?;
    let sim_before = model.simulated(&before);
    let sim_after = model.simulated(&after);
    let calibrated = model.vehicle_at(&report.best_x)?;
    let fitted: Vec<Fitted> = params
        .iter()
        .zip(&report.best_x)
        .map(|(p, &x)| Fitted {
            name: p.id.to_string(),
            unit: p.id.unit(),
            x,
            factor: correction_factor(x),
            before: p.id.value(&base.vehicle),
            after: p.id.value(&calibrated.vehicle),
            x_min: p.x_min,
            x_max: p.x_max,
        })
        .collect();
    let fit: Vec<FitRow> = measurements
        .iter()
        .zip(sim_before.iter().zip(&sim_after))
        .map(|(m, (&b, &a))| FitRow {
            measurement: *m,
            simulated_before: b,
            simulated_after: a,
            relative_error: (a - m.sperling) / m.sperling,
        })
        .collect();
    let ident = identifiability(&report, &params, &measurements);
    let file = CalibrationFile {
        schema_version: 1,
        measurements_file: measurements_path.display().to_string(),
        vehicle: args
            .vehicle
            .as_ref()
            .map_or_else(|| "embedded default vehicle".to_owned(), |p| p.display().to_string()),
        parameters: fitted,
        goodness_of_fit: goodness(&sim_after, &measurements),
        goodness_of_fit_before: goodness(&sim_before, &measurements),
        identifiability: ident,
        fit,
        evaluations: report.stats.n_evaluations,
        invalid_evaluations: report.stats.n_invalid(),
        stop_reason: report.stop_reason,
        seed: args.seed,
        irregularity_seed: base.irregularity.seed,
        duration_s: base.run.duration_s,
        threads: n_threads,
        wall_time_s: started.elapsed().as_secs_f64(),
    };
    write_outputs(&args.out, &calibrated, &file)?;
    crate::report::write_report(&args.out)?;
    print_summary(&args.out, &file);
    Ok(())
}

fn write_outputs(
    out: &Path,
    calibrated: &VehicleDescription,
    file: &CalibrationFile,
) -> anyhow::Result<()> {
    let mut toml_text = String::from(
        "# The calibrated vehicle of `cargo xtask calibrate` (see calibration.json): the base\n\
         # vehicle with the fitted correction coefficients applied (k = 10^x k0, Eq. 21).\n\n",
    );
    toml_text.push_str(&calibrated.to_toml_string());
    write_atomic(&out.join("calibrated_vehicle.toml"), toml_text.as_bytes())?;
    let mut csv = String::from(
        "speed_kmh,direction,sensor_point,measured,simulated_before,simulated_after,relative_error\n",
    );
    for row in &file.fit {
        let m = &row.measurement;
        csv.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            m.speed_kmh,
            m.direction.name(),
            m.sensor_point.name(),
            m.sperling,
            row.simulated_before,
            row.simulated_after,
            row.relative_error
        ));
    }
    write_atomic(&out.join("fit.csv"), csv.as_bytes())?;
    for axis in [Axis::Lateral, Axis::Vertical] {
        let mut series_data: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for point in [Point::Front, Point::Centre, Point::Rear, Point::Max] {
            let rows: Vec<&FitRow> = file
                .fit
                .iter()
                .filter(|r| r.measurement.direction == axis && r.measurement.sensor_point == point)
                .collect();
            if rows.is_empty() {
                continue;
            }
            let mut sorted = rows.clone();
            sorted.sort_by(|a, b| a.measurement.speed_kmh.total_cmp(&b.measurement.speed_kmh));
            let pick = |f: &dyn Fn(&FitRow) -> f64| {
                sorted.iter().map(|r| (r.measurement.speed_kmh, f(r))).collect::<Vec<_>>()
            };
            series_data
                .push((format!("{} measured", point.name()), pick(&|r| r.measurement.sperling)));
            series_data.push((format!("{} before", point.name()), pick(&|r| r.simulated_before)));
            series_data
                .push((format!("{} calibrated", point.name()), pick(&|r| r.simulated_after)));
        }
        if series_data.is_empty() {
            continue;
        }
        LineChart {
            title: &format!("{} Sperling index: measured vs simulated (Fig. 7)", axis.name()),
            x_label: "speed, km/h",
            y_label: "Sperling index W",
            log_x: false,
            log_y: false,
            series: series_data
                .iter()
                .map(|(name, points)| Series { name: name.clone(), points })
                .collect(),
        }
        .write_svg(&out.join(format!("fit_{}.svg", axis.name())))?;
    }
    write_json(&out.join("calibration.json"), file)
}

fn print_summary(out: &Path, file: &CalibrationFile) {
    let g = &file.goodness_of_fit;
    println!(
        "calibrate: {} = {:.4} (before: {:.4}); relative r.m.s. error {:.4}, largest {:.4}",
        g.metric,
        g.value,
        file.goodness_of_fit_before.value,
        g.relative_rms_error,
        g.max_relative_error
    );
    for p in &file.parameters {
        println!("  {:<32} x = {:+.4} (factor {:.3})", p.name, p.x, p.factor);
    }
    for warning in &file.identifiability.warnings {
        println!("warning: {warning}");
    }
    println!("results in {}", out.display());
}

fn write_synthetic(
    args: &CalibrateArgs,
    path: &Path,
    catalogue: &ParameterCatalogue,
    base: &VehicleDescription,
) -> anyhow::Result<()> {
    let mut truth: Vec<(ParamId, f64)> = Vec::new();
    for item in &args.truth {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| input_error(format!("--truth: `{item}` is not NAME=X")))?;
        let x: f64 = value
            .trim()
            .parse()
            .map_err(|_| input_error(format!("--truth: `{value}` is not a number")))?;
        let resolved = resolve_params(&[name.to_owned()], catalogue, "--truth")?;
        let FreeParameter { id, x_min: lo, x_max: hi } = resolved[0];
        if !(lo..=hi).contains(&x) {
            return Err(input_error(format!(
                "--truth: {name} = {x} is outside its range [{lo}, {hi}]"
            )));
        }
        truth.push((id, x));
    }
    if args.speeds.iter().any(|v| !(v.is_finite() && *v > 0.0)) || args.speeds.is_empty() {
        return Err(input_error(format!(
            "--speeds must be positive speeds, got {:?}",
            args.speeds
        )));
    }
    if !(args.noise_rel.is_finite() && args.noise_rel >= 0.0) {
        return Err(input_error(format!(
            "--noise-rel must be non-negative, got {}",
            args.noise_rel
        )));
    }
    let ids: Vec<ParamId> = truth.iter().map(|t| t.0).collect();
    let x: Vec<f64> = truth.iter().map(|t| t.1).collect();
    let metrics = MetricsConfig::project_default();
    let reports = args
        .speeds
        .par_iter()
        .map(|&v| {
            let mut d = corrected(base, &ids, &x, base.irregularity.seed)?;
            d.run.speed_m_per_s = kmh_to_m_per_s(v);
            simulate_report(&d, &metrics)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut rows = Vec::new();
    for (&speed_kmh, report) in args.speeds.iter().zip(&reports) {
        for sensor_point in [Point::Front, Point::Centre, Point::Rear] {
            for direction in [Axis::Lateral, Axis::Vertical] {
                let mut m = Measurement { speed_kmh, direction, sensor_point, sperling: 0.0 };
                m.sperling = m.simulated(report);
                rows.push(m);
            }
        }
    }
    measurements::add_noise(&mut rows, args.noise_rel, args.noise_seed);
    let truth_text: Vec<String> = truth.iter().map(|(id, x)| format!("{id}={x}")).collect();
    let vehicle = args
        .vehicle
        .as_ref()
        .map_or_else(|| "the embedded default vehicle".to_owned(), |p| p.display().to_string());
    let header = vec![
        "SYNTHETIC DATA - not measured. No measured Sperling indices of a suspended monorail".to_owned(),
        "were found in public sources (docs/method.md section 11.4).".to_owned(),
        format!("Generated by: cargo xtask calibrate --write-synthetic {} --truth {} --speeds {} --noise-rel {} --noise-seed {}{}",
            path.display(),
            truth_text.join(","),
            args.speeds.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(","),
            args.noise_rel,
            args.noise_seed,
            args.duration_s.map_or(String::new(), |t| format!(" --duration-s {t}"))),
        format!("Vehicle: {vehicle} with the \"true\" corrections k = 10^x k0 (Eq. 21): {}", truth_text.join(", ")),
        format!(
            "Runs: {} s at each speed (transient {} s), irregularity seed {}; W per GB/T 5599-2019 (7.08 form, 0.5-40 Hz).",
            base.run.duration_s, base.run.transient_s, base.irregularity.seed
        ),
        format!(
            "Measurement noise: W times (1 + {} z), z standard normal (Box-Muller, xoshiro256++ seed {}), in row order.",
            args.noise_rel, args.noise_seed
        ),
        "Columns: speed_kmh (km/h), direction (lateral|vertical), sensor_point (front|centre|rear|max), sperling (W).".to_owned(),
    ];
    write_atomic(path, measurements::to_csv(&header, &rows).as_bytes())?;
    println!("calibrate: wrote {} synthetic measurements to {}", rows.len(), path.display());
    Ok(())
}
