//! `cargo xtask simulate`: one vehicle run and every metric of it.
//!
//! Writes to `OUT` (default `out/simulate`):
//! - `metrics.json`: the full `PerformanceReport` (Sperling lateral/vertical per sensor point,
//!   ISO 2631, wear and noise per tyre, stress per gearbox bushing set, the totals of Eqs.
//!   33–36), the limits (`monorail_vehicle::RunSummary`: per tyre contact loss, peak and
//!   r.m.s. radial load, peak deflection and rating; per air spring static shear and stroke
//!   range; stops touched), the load case, the run's settings, work counters and wall time.
//!
//! By default the metrics accumulate as the run goes (`monorail_vehicle::metrics::run_streamed`)
//! and the record is not kept, so memory does not grow with `--duration-s`; the results equal
//! the whole-record evaluation bit for bit for a run recording less than 60 s (two 30 s
//! blocks), and beyond differ only in the blockwise ISO 2631 r.m.s., noise level and
//! radial-load standard deviation (docs/vehicle.md, "Metrics of a long run"). With
//! `--timeseries` the whole record is kept and also written:
//! - `timeseries.csv`: the car-body floor accelerations at the three sensor points (m/s²), the
//!   gearbox-set and air-spring forces and every tyre's radial force (N), one row per sample;
//! - `acceleration_lateral.svg`, `acceleration_vertical.svg`: the accelerations over time;
//! - `spectrum_lateral.svg`, `spectrum_vertical.svg`: their Welch power spectral densities;
//! - on a route, `curving.csv` and the plots along it.
//!
//! With the default flags a file's own run options and irregularity seed are used, so
//! `simulate --vehicle OUT/best_vehicle.toml` reproduces what `optimise` reported.

use std::{fmt::Write as _, path::PathBuf, time::Instant};

use monorail_metrics::{MetricsConfig, PerformanceReport};
use monorail_track::{WelchConfig, welch_psd};
use monorail_vehicle::{RunOutput, RunSummary, Scenario, VehicleModel, WheelKind};
use serde::Serialize;

use crate::{
    output::{input_error, write_atomic, write_json},
    pipeline::{
        input,
        progress::Progress,
        vehicle::{check_record_length, kmh_to_m_per_s},
    },
    plot::{LineChart, Series},
};

/// Flags of `cargo xtask simulate`.
#[derive(Debug, clap::Args)]
pub(crate) struct SimulateArgs {
    /// Vehicle description (TOML) [default: the embedded default vehicle, or the scenario's].
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// A scenario (TOML, docs/routes.md): route, speed profile, load case, irregularity.
    #[arg(long, value_name = "FILE", conflicts_with = "speed_kmh")]
    scenario: Option<PathBuf>,
    /// Running speed, km/h [default: the file's run.speed_m_per_s].
    #[arg(long, value_name = "V", allow_hyphen_values = true)]
    speed_kmh: Option<f64>,
    /// Simulated duration including the transient, s [default: the file's].
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    duration_s: Option<f64>,
    /// Irregularity seed [default: the file's irregularity.seed].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    seed: Option<u64>,
    /// Passenger load case AW0, AW1, AW2 or AW3 [default: the file's payload.load_case].
    #[arg(long, value_name = "CASE")]
    load_case: Option<monorail_vehicle::LoadCase>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "out/simulate")]
    out: PathBuf,
    /// Only warnings on stderr.
    #[arg(long)]
    quiet: bool,
    /// Keep the whole record and write it (timeseries.csv, the acceleration plots and
    /// spectra; curving.csv and its plots on a route). Without it the metrics accumulate as
    /// the run goes and memory does not grow with --duration-s.
    #[arg(long)]
    timeseries: bool,
}

/// `metrics.json`.
#[derive(Debug, Serialize)]
struct MetricsFile<'a> {
    schema_version: u32,
    vehicle: String,
    speed_m_per_s: f64,
    duration_s: f64,
    transient_s: f64,
    irregularity_seed: u64,
    /// The passenger load case (AW0–AW3).
    load_case: &'static str,
    output_rate_hz: f64,
    samples: usize,
    integration_steps: u64,
    /// `"whole record"` (with `--timeseries`) or `"accumulated during the run"`.
    metrics_from: &'static str,
    sensor_names: [&'static str; 3],
    tyre_names: Vec<String>,
    component_names: Vec<String>,
    performance: &'a PerformanceReport,
    /// Limits for constraints: per tyre contact loss, peak and r.m.s. radial load and peak
    /// deflection against its rating; per air spring static shear and stroke range; stops.
    limits: &'a RunSummary,
    /// The scenario file and name, for a run on a route.
    #[serde(skip_serializing_if = "Option::is_none")]
    scenario: Option<ScenarioInfo>,
    wall_time_s: WallTime,
}

#[derive(Debug, Serialize)]
struct ScenarioInfo {
    file: String,
    name: String,
    route_length_m: f64,
    start_station_m: f64,
}

#[derive(Debug, Serialize)]
struct WallTime {
    run: f64,
    metrics: f64,
    total: f64,
}

/// RK4's stability limit on the negative real axis, |λ|·h ≤ 2.785 (Hairer & Wanner, Solving
/// ODEs II, §IV.2); on the imaginary axis it is 2√2 ≈ 2.83, so 2.78 bounds every direction.
const RK4_STABILITY_LIMIT: f64 = 2.78;

/// A failed run as an input error that says why: a divergence with a step beyond the explicit
/// integrator's stability limit of the stiffest mode is an integration instability (with the
/// step that would work); an undetermined equilibrium names its physical causes.
fn explain_run_error(
    description: &monorail_vehicle::VehicleDescription,
    vehicle_name: &str,
    err: monorail_vehicle::VehicleError,
) -> anyhow::Error {
    use monorail_dynamics::DynamicsError;
    use monorail_vehicle::VehicleError;
    match &err {
        VehicleError::Diverged { .. } => {
            let stiffest = VehicleModel::new(description).ok().and_then(|mut m| {
                let modal = m.modal_analysis().ok()?;
                modal
                    .report
                    .modes
                    .iter()
                    .map(|mode| mode.eigenvalue_re.hypot(mode.eigenvalue_im))
                    .filter(|l| l.is_finite())
                    .fold(None, |acc: Option<f64>, l| Some(acc.map_or(l, |a| a.max(l))))
            });
            let step = description.run.step_s;
            match stiffest {
                Some(lambda) if lambda * step > RK4_STABILITY_LIMIT => {
                    let limit = RK4_STABILITY_LIMIT / lambda;
                    // A step a little inside the limit, rounded down to two digits.
                    let exponent = (0.8 * limit).log10().floor() - 1.0;
                    let scale = 10f64.powf(exponent);
                    let suggested = (0.8 * limit / scale).floor() * scale;
                    input_error(format!(
                        "{vehicle_name}: integration instability: run.step_s = {step} s is beyond \
                         the RK4 stability limit {limit:.3e} s of the stiffest mode (|λ| = \
                         {lambda:.4e} 1/s, {:.1} Hz); set run.step_s to at most {suggested:.2e} s \
                         (the run reported: {err})",
                        lambda / (2.0 * std::f64::consts::PI)
                    ))
                }
                Some(lambda) => input_error(format!(
                    "{vehicle_name}: {err} (the step {step} s is within the RK4 stability limit \
                     {:.3e} s of the stiffest mode, so this is the vehicle's own motion, not an \
                     integration instability: check the suspension and tyre parameters)",
                    RK4_STABILITY_LIMIT / lambda
                )),
                None => input_error(format!("{vehicle_name}: {err}")),
            }
        }
        VehicleError::Dynamics(DynamicsError::SingularEquilibrium { .. })
        | VehicleError::Dynamics(DynamicsError::EquilibriumNotConverged { .. })
        | VehicleError::EquilibriumNotFound { .. } => input_error(format!(
            "{vehicle_name}: {err}: the vehicle cannot rest on its supports as described; the \
             usual physical causes are tyres that bottom out or lift off (a mass too large for \
             the tyre and spring stiffnesses, a stiffness near 0, or max_deflection_m too \
             small for the load); check the masses and stiffnesses"
        )),
        _ => input_error(format!("{vehicle_name}: {err}")),
    }
}

/// Runs `cargo xtask simulate`.
pub(crate) fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let _progress = Progress::init(args.quiet);
    let started = Instant::now();
    let scenario = args.scenario.as_deref().map(load_scenario).transpose()?;
    let vehicle_path = match (&args.vehicle, &scenario) {
        (Some(path), _) => Some(path.clone()),
        (None, Some((path, s))) => s
            .vehicle_file()
            .map(|v| path.parent().unwrap_or_else(|| std::path::Path::new(".")).join(v)),
        (None, None) => None,
    };
    let mut description = input::load_vehicle(vehicle_path.as_deref())?;
    // The vehicle as loaded: a scenario builds its model from this (applying its overrides).
    let base = description.clone();
    let scenario = match scenario {
        Some((path, mut s)) => {
            // Flags override the scenario's settings.
            if let Some(t) = args.duration_s {
                s = s.with_duration_s(t).map_err(|err| {
                    input_error(format!("--duration-s with {}: {err}", path.display()))
                })?;
            }
            if let Some(case) = args.load_case {
                s = s.with_load_case(case);
            }
            if let Some(seed) = args.seed {
                s = s.with_irregularity_seed(seed);
            }
            description = s
                .description(&description)
                .map_err(|err| input_error(format!("{}: {err}", path.display())))?;
            Some((path, s))
        }
        None => None,
    };
    if let Some(v) = args.speed_kmh {
        if !(v.is_finite() && v > 0.0) {
            return Err(input_error(format!("--speed-kmh must be a positive speed, got {v}")));
        }
        description.run.speed_m_per_s = kmh_to_m_per_s(v);
    }
    if let Some(t) = args.duration_s {
        if !(t.is_finite() && t > 0.0) {
            return Err(input_error(format!("--duration-s must be a positive duration, got {t}")));
        }
        description.run.duration_s = t;
    }
    if let Some(seed) = args.seed {
        description.irregularity.seed = seed;
    }
    if let Some(case) = args.load_case {
        description.vehicle.payload.load_case = case;
    }
    description
        .run
        .validate()
        .map_err(|err| input_error(format!("--duration-s / --speed-kmh: {err}")))?;
    check_record_length(&description).map_err(|message| {
        let source = args
            .vehicle
            .as_ref()
            .map_or("--duration-s".to_owned(), |p| format!("--duration-s or {}", p.display()));
        input_error(format!("{source}: {message}"))
    })?;
    let knobs = "--duration-s (or run.duration_s), raise run.step_s, or lower --speed-kmh";
    let estimate = if args.timeseries {
        let mut estimate = crate::limits::vehicle_runs(&description, 1.0, 1, knobs);
        // timeseries.csv is built in memory: about 100 columns of text per recorded sample.
        estimate.memory_bytes += (description.run.duration_s - description.run.transient_s)
            * description.run.output_rate_hz
            * 100.0
            * crate::limits::BYTES_PER_CSV_VALUE;
        estimate
    } else {
        crate::limits::streamed_vehicle_run(&description, &format!("{knobs}, or drop --timeseries"))
    };
    crate::limits::check("simulate", &estimate)?;
    let _lock = crate::output::lock_output_dir(&args.out, "--out")?;
    let vehicle_name = vehicle_path
        .as_ref()
        .map_or_else(|| "embedded default vehicle".to_owned(), |p| p.display().to_string());
    tracing::info!(
        "simulate: {vehicle_name}, {:.1} km/h, {} s, seed {}",
        description.run.speed_m_per_s * 3.6,
        description.run.duration_s,
        description.irregularity.seed
    );

    let t = Instant::now();
    let mut model = match &scenario {
        Some((_, s)) => s.model(&base),
        None => VehicleModel::new(&description),
    }
    .map_err(|err| explain_run_error(&description, &vehicle_name, err))?;
    let tyre_names: Vec<String> = model.tyres().iter().map(|t| t.name.clone()).collect();
    let component_names: Vec<String> =
        model.gearbox_sets().iter().map(|c| c.name.clone()).collect();
    let metrics_config = MetricsConfig::project_default();
    let metrics_error = |err| input_error(format!("{vehicle_name}: evaluating the metrics: {err}"));
    let (output, report, summary, run_s, metrics_s) = if args.timeseries {
        let output =
            model.run().map_err(|err| explain_run_error(&description, &vehicle_name, err))?;
        let run_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let report = monorail_vehicle::metrics::performance_report(&output, &metrics_config)
            .map_err(metrics_error)?;
        let summary = RunSummary::from_run(&output);
        (output, report, summary, run_s, t.elapsed().as_secs_f64())
    } else {
        // The metrics are computed during the run: its time includes theirs.
        let streamed = monorail_vehicle::metrics::run_streamed(&mut model, &metrics_config)
            .map_err(|err| explain_run_error(&description, &vehicle_name, err))?;
        let report = streamed.report.map_err(metrics_error)?;
        tracing::debug!(
            "simulate: kept at most {} values instead of the record",
            streamed.peak_kept_values
        );
        (streamed.output, report, streamed.summary, t.elapsed().as_secs_f64(), 0.0)
    };
    let samples = output.stats.samples;

    if args.timeseries {
        write_timeseries(&args.out.join("timeseries.csv"), &output, &tyre_names)?;
        write_plots(&args.out, &output)?;
        if let Some((_, s)) = &scenario {
            write_curving(&args.out, &output, s)?;
        }
    }
    let file = MetricsFile {
        schema_version: 2,
        vehicle: vehicle_name,
        speed_m_per_s: description.run.speed_m_per_s,
        duration_s: description.run.duration_s,
        transient_s: description.run.transient_s,
        irregularity_seed: description.irregularity.seed,
        load_case: output.load_case.name(),
        output_rate_hz: output.output_rate_hz,
        samples,
        integration_steps: output.stats.steps,
        metrics_from: if args.timeseries { "whole record" } else { "accumulated during the run" },
        sensor_names: monorail_vehicle::SENSOR_NAMES,
        tyre_names,
        component_names,
        performance: &report,
        limits: &summary,
        scenario: scenario.as_ref().map(|(path, s)| ScenarioInfo {
            file: path.display().to_string(),
            name: s.name().to_owned(),
            route_length_m: s.route().length_m(),
            start_station_m: s.start_station_m(),
        }),
        wall_time_s: WallTime {
            run: run_s,
            metrics: metrics_s,
            total: started.elapsed().as_secs_f64(),
        },
    };
    write_json(&args.out.join("metrics.json"), &file)?;
    crate::report::write_report(&args.out)?;
    println!(
        "simulate: W_y = {:.3} ({:?}), W_z = {:.3} ({:?}); sums over {} tyres: wear {:.4e} N/m², \
         noise {:.1} dB; over {} bushing sets: stress {:.4e} Pa (Eqs. 33-36); run {:.2} s, \
         metrics {:.3} s",
        report.lateral_sperling,
        report.lateral_rating,
        report.vertical_sperling,
        report.vertical_rating,
        report.tyres.len(),
        report.totals.wear_n_per_m2,
        report.totals.noise_db,
        report.components.len(),
        report.totals.stress_pa,
        run_s,
        metrics_s
    );
    let touched: Vec<&str> = summary.stops_touched().map(|s| s.name.as_str()).collect();
    println!(
        "simulate: {}: side wheels off the walls {:.2} % (guide) / {:.2} % (stable) of the time, \
         peak {:.0} / {:.0} N; air-spring static shear ≤ {:.2e} of the vertical load; stops \
         touched: {}",
        output.load_case,
        1e2 * summary.max_contact_loss(WheelKind::Guide),
        1e2 * summary.max_contact_loss(WheelKind::Stable),
        summary.max_peak_radial_force_n(WheelKind::Guide),
        summary.max_peak_radial_force_n(WheelKind::Stable),
        summary.max_static_shear_ratio(),
        if touched.is_empty() { "none".to_owned() } else { touched.join(", ") }
    );
    if let Some(c) = &summary.curving {
        println!(
            "simulate: curving: swing ≤ {:.2}° (r.m.s. {:.2}°), uncompensated lateral ≤ {:.2} m/s², \
             guide wheels ≤ {:.0} N (r.m.s. {:.0} N, off the wall {:.2} %), running-tyre slip \
             angle ≤ {:.3}°, frictional work ≤ {:.0} J per tyre, clearance margin ≥ {:.3} m",
            c.max_abs_swing_rad.to_degrees(),
            c.rms_swing_rad.to_degrees(),
            c.max_abs_uncompensated_lateral_m_per_s2,
            c.guide_peak_radial_force_n,
            c.guide_rms_radial_force_n,
            1e2 * c.guide_contact_loss_fraction,
            c.running_max_abs_slip_angle_rad.to_degrees(),
            c.running_frictional_work_j.iter().copied().fold(0.0, f64::max),
            c.min_clearance_margin_m
        );
    }
    println!("results in {}", args.out.display());
    Ok(())
}

/// Reads and validates a scenario file (the library names line and segment; exit 2).
fn load_scenario(path: &std::path::Path) -> anyhow::Result<(PathBuf, Scenario)> {
    let text = input::read_text(path)?;
    let scenario = Scenario::from_toml_str(&text)
        .map_err(|err| input_error(format!("{}: {err}", path.display())))?;
    Ok((path.to_path_buf(), scenario))
}

/// `curving.csv` and the plots along the route: swing angle, guide-wheel loads, the plan.
fn write_curving(
    out: &std::path::Path,
    output: &RunOutput,
    scenario: &Scenario,
) -> anyhow::Result<()> {
    let Some(c) = &output.curving else {
        return Ok(());
    };
    let guides: Vec<&monorail_vehicle::TyreSeries> =
        output.tyres.iter().filter(|t| t.kind == WheelKind::Guide).collect();
    let mut header = vec![
        "time_s".to_owned(),
        "station_m".to_owned(),
        "speed_m_per_s".to_owned(),
        "curvature_per_m".to_owned(),
        "cant_rad".to_owned(),
        "grade".to_owned(),
        "swing_rad".to_owned(),
        "uncompensated_lateral_m_per_s2".to_owned(),
        "clearance_margin_m".to_owned(),
    ];
    let mut columns: Vec<&[f64]> = vec![
        &output.time_s,
        &c.station_m,
        &c.speed_m_per_s,
        &c.curvature_per_m,
        &c.cant_rad,
        &c.grade,
        &c.swing_rad,
        &c.uncompensated_lateral_m_per_s2,
        &c.clearance_margin_m,
    ];
    for t in &guides {
        header.push(format!("{}_radial_force_n", t.name));
        columns.push(&t.radial_force_n);
    }
    let text = columns_csv("curving.csv", &header, &columns)?;
    write_atomic(&out.join("curving.csv"), text.as_bytes())?;
    let along = |values: &[f64], scale: f64| -> Vec<(f64, f64)> {
        c.station_m.iter().copied().zip(values.iter().map(|v| v * scale)).collect()
    };
    let swing = along(&c.swing_rad, 180.0 / std::f64::consts::PI);
    // The quasi-static swing of a free pendulum, −atan(a_nc/g) (outward: negative on a left
    // curve).
    let quasi_static: Vec<f64> = c
        .uncompensated_lateral_m_per_s2
        .iter()
        .map(|a| -(a / monorail_dynamics::STANDARD_GRAVITY_M_PER_S2).atan())
        .collect();
    let a_nc = along(&quasi_static, 180.0 / std::f64::consts::PI);
    LineChart {
        title: "Car-body swing relative to the track along the route",
        x_label: "station, m",
        y_label: "angle, °",
        log_x: false,
        log_y: false,
        series: vec![
            Series { name: "swing".to_owned(), points: &swing },
            Series { name: "−atan(a_nc/g), quasi-static".to_owned(), points: &a_nc },
        ],
    }
    .write_svg(&out.join("curving_swing.svg"))?;
    let loads: Vec<Vec<(f64, f64)>> =
        guides.iter().map(|t| along(&t.radial_force_n, 1e-3)).collect();
    LineChart {
        title: "Guide-wheel radial loads along the route",
        x_label: "station, m",
        y_label: "radial load, kN",
        log_x: false,
        log_y: false,
        series: guides
            .iter()
            .zip(&loads)
            .map(|(t, points)| Series { name: t.name.clone(), points })
            .collect(),
    }
    .write_svg(&out.join("curving_guide_load.svg"))?;
    let route = scenario.route();
    let n = (route.length_m() / 1.0).ceil() as usize;
    let plan: Vec<(f64, f64)> = (0..=n)
        .map(|k| {
            let r = route.sample((k as f64).min(route.length_m()));
            (r.x_m, r.y_m)
        })
        .collect();
    let travelled: Vec<(f64, f64)> = c
        .station_m
        .iter()
        .map(|&s| {
            let r = route.sample(s);
            (r.x_m, r.y_m)
        })
        .collect();
    LineChart {
        title: "Route plan (centreline) and the recorded stretch",
        x_label: "X, m",
        y_label: "Y, m",
        log_x: false,
        log_y: false,
        series: vec![
            Series { name: "route".to_owned(), points: &plan },
            Series { name: "recorded".to_owned(), points: &travelled },
        ],
    }
    .write_svg(&out.join("route_plan.svg"))?;
    Ok(())
}

fn write_timeseries(
    path: &std::path::Path,
    output: &RunOutput,
    tyre_names: &[String],
) -> anyhow::Result<()> {
    let mut header = vec!["time_s".to_owned()];
    let mut columns: Vec<&[f64]> = vec![&output.time_s];
    for s in &output.sensors {
        header.push(format!("{}_lateral_m_per_s2", s.name));
        columns.push(&s.lateral_m_per_s2);
        header.push(format!("{}_vertical_m_per_s2", s.name));
        columns.push(&s.vertical_m_per_s2);
    }
    for c in output.gearbox_sets.iter().chain(&output.air_springs) {
        for (axis, series) in [("x", &c.force_x_n), ("y", &c.force_y_n), ("z", &c.force_z_n)] {
            header.push(format!("{}_force_{axis}_n", c.name));
            columns.push(series);
        }
    }
    for (t, name) in output.tyres.iter().zip(tyre_names) {
        header.push(format!("{name}_radial_force_n"));
        columns.push(&t.radial_force_n);
    }
    let text = columns_csv("timeseries.csv", &header, &columns)?;
    write_atomic(path, text.as_bytes())
}

/// `columns` (the first is time, s) as CSV under `header`. Every column must have one value per
/// time step and every value must be finite: a short column or a NaN is refused with the file,
/// the column and the time named, never written.
fn columns_csv(file: &str, header: &[String], columns: &[&[f64]]) -> anyhow::Result<String> {
    let rows = columns.first().map_or(0, |c| c.len());
    for (name, column) in header.iter().zip(columns) {
        anyhow::ensure!(
            column.len() == rows,
            "{file}: column `{name}` has {} values for {rows} time steps",
            column.len()
        );
    }
    let mut text = header.join(",");
    text.push('\n');
    for row in 0..rows {
        for (idx, (name, column)) in header.iter().zip(columns).enumerate() {
            let value = column[row];
            anyhow::ensure!(
                value.is_finite(),
                "{file}: column `{name}` is {value} at t = {} s; nothing written",
                columns[0][row]
            );
            if idx > 0 {
                text.push(',');
            }
            let _ = write!(text, "{value}");
        }
        text.push('\n');
    }
    Ok(text)
}

/// The one-sided Welch PSD of an acceleration record sampled at `rate_hz`, in (m/s²)²/Hz
/// against Hz (segments of ≤ 1024 samples, at least four of them when the record allows).
fn acceleration_psd(samples: &[f64], rate_hz: f64) -> Vec<(f64, f64)> {
    let mut segment_len = 1024;
    while segment_len > 64 && segment_len * 2 > samples.len() {
        segment_len /= 2;
    }
    if segment_len > samples.len() {
        return Vec::new();
    }
    match welch_psd(samples, 1.0 / rate_hz, &WelchConfig::half_overlap(segment_len)) {
        // Per rad/s → per Hz: G_f = 2π·G_ω at f = ω/2π.
        Ok(psd) => psd
            .wavenumber_rad_per_m
            .iter()
            .zip(&psd.density)
            .skip(1)
            .map(|(w, g)| (w / std::f64::consts::TAU, g * std::f64::consts::TAU))
            .collect(),
        Err(_) => Vec::new(),
    }
}

fn write_plots(out: &std::path::Path, output: &RunOutput) -> anyhow::Result<()> {
    for (direction, pick) in [
        (
            "lateral",
            (|s: &monorail_vehicle::SensorSeries| &s.lateral_m_per_s2)
                as fn(&monorail_vehicle::SensorSeries) -> &Vec<f64>,
        ),
        ("vertical", |s| &s.vertical_m_per_s2),
    ] {
        let time: Vec<Vec<(f64, f64)>> = output
            .sensors
            .iter()
            .map(|s| output.time_s.iter().copied().zip(pick(s).iter().copied()).collect())
            .collect();
        LineChart {
            title: &format!("Car-body floor acceleration, {direction}"),
            x_label: "time, s",
            y_label: "acceleration, m/s²",
            log_x: false,
            log_y: false,
            series: output
                .sensors
                .iter()
                .zip(&time)
                .map(|(s, points)| Series { name: s.name.to_owned(), points })
                .collect(),
        }
        .write_svg(&out.join(format!("acceleration_{direction}.svg")))?;
        let spectra: Vec<Vec<(f64, f64)>> = output
            .sensors
            .iter()
            .map(|s| acceleration_psd(pick(s), output.output_rate_hz))
            .collect();
        LineChart {
            title: &format!("Power spectral density of the {direction} floor acceleration (Welch)"),
            x_label: "frequency, Hz",
            y_label: "PSD, (m/s²)²/Hz",
            log_x: true,
            log_y: true,
            series: output
                .sensors
                .iter()
                .zip(&spectra)
                .map(|(s, points)| Series { name: s.name.to_owned(), points })
                .collect(),
        }
        .write_svg(&out.join(format!("spectrum_{direction}.svg")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::columns_csv;

    #[test]
    fn columns_csv_writes_rows_and_refuses_short_or_non_finite_columns() {
        let header = ["time_s".to_owned(), "f_n".to_owned()];
        let text = columns_csv("x.csv", &header, &[&[0.0, 0.5], &[1.0, -2.5]]).unwrap();
        assert_eq!(text, "time_s,f_n\n0,1\n0.5,-2.5\n");
        let short = columns_csv("x.csv", &header, &[&[0.0, 0.5], &[1.0]]).unwrap_err();
        assert!(
            short.to_string().contains("column `f_n` has 1 values for 2 time steps"),
            "{short}"
        );
        let nan = columns_csv("x.csv", &header, &[&[0.0, 0.5], &[1.0, f64::NAN]]).unwrap_err();
        assert!(nan.to_string().contains("x.csv: column `f_n` is NaN at t = 0.5 s"), "{nan}");
    }
}
