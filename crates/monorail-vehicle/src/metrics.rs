//! From the vehicle's run output to this crate's input records: the adapter between
//! [`crate::RunOutput`] (struct of arrays) and [`RunRecord`] (plain
//! slices), and the one [`PerformanceReport`] of a simulated run — from its whole record
//! ([`evaluate_run_output`]) or accumulated as the run goes ([`run_streamed`],
//! [`RunMetricsStream`]), which keeps a bounded state instead of the record.
//!
//! The rest of the crate never sees the vehicle model: a measured record and a simulated one
//! feed [`MetricsWorkspace`] the same way. This module only decides which of a run's series
//! are the records of Eqs. (22)–(36), and supplies the two values the vehicle description
//! lacks.
//!
//! Mapping (docs/method.md §4):
//! - sensor points: the floor-accelerometer readings (specific force in car-body axes, static
//!   value removed) of the front, centre and rear points, in that order — what GB/T 5599
//!   measures;
//! - tyres: all 24, in the model's order, with deflection, rolling force F_x, axial force F_y
//!   (vertical for guide and stable wheels) and slips s_x, s_y, in the tyre frame;
//! - elastic components (Eq. 36): the 4 gearbox bushing sets, their resultant force minus the
//!   force at static equilibrium.
//!
//! Two values the vehicle description does not hold are fixed here, both estimates:
//! - the trapped air volume V₀ of each tyre (docs/method.md §4.4): the circular segment of the tyre
//!   20 % of its radius deep, `swept_volume(R, H, 0.2·R)` — a tread/contact zone that holds
//!   several times the volume swept at static deflection, so ΔV < V₀ in every plausible run;
//! - the cross-section area A_s of a gearbox bushing set (Eq. 27): two rubber bushings of
//!   160 mm outer diameter, A_s = 2·π·0.08² = 0.0402 m².
//!
//! Both scale absolute values only where they cancel in the objective: g₄ = Σσ/Σσ₀ does not
//! depend on A_s at all (one A_s for every set), and V₀ enters g₃ only through the logarithm.

use crate::{RunOutput, RunSummary, VehicleError, VehicleModel, summary::SummaryStream};
use monorail_metrics::{
    ComponentParams, ComponentRecord, MetricsConfig, MetricsError, MetricsWorkspace,
    PerformanceReport, RunAccumulator, RunRecord, SensorPointRecord, StaticForce, TyreMetricParams,
    TyreRecord, swept_volume,
};

/// Depth of the trapped-air segment as a fraction of the tyre radius (see the module docs).
pub const TRAPPED_AIR_DEPTH_PER_RADIUS: f64 = 0.2;

/// Cross-section area of one gearbox bushing set, m² (see the module docs).
pub const GEARBOX_BUSHING_AREA_M2: f64 = 2.0 * std::f64::consts::PI * 0.08 * 0.08;

/// The trapped air volume V₀ of a tyre of radius `radius_m` and width `width_m`, m³.
pub fn trapped_air_volume_m3(radius_m: f64, width_m: f64) -> f64 {
    swept_volume(radius_m, width_m, TRAPPED_AIR_DEPTH_PER_RADIUS * radius_m)
}

/// Every metric of one simulated run, evaluated with `workspace` (one per thread; reused across
/// runs); a record the metrics cannot use is a [`MetricsError`].
pub fn evaluate_run_output(
    output: &RunOutput,
    workspace: &mut MetricsWorkspace,
) -> Result<PerformanceReport, MetricsError> {
    with_run_record(output, |record| workspace.evaluate(record))?
}

/// Calls `f` with `output`'s records mapped onto a [`RunRecord`] (see the module docs).
fn with_run_record<R>(
    output: &RunOutput,
    f: impl FnOnce(&RunRecord<'_>) -> R,
) -> Result<R, MetricsError> {
    let sensors: Vec<SensorPointRecord<'_>> = output
        .sensors
        .iter()
        .map(|s| SensorPointRecord {
            lateral_m_per_s2: &s.lateral_m_per_s2,
            vertical_m_per_s2: &s.vertical_m_per_s2,
        })
        .collect();
    let tyres = output
        .tyres
        .iter()
        .map(|t| {
            Ok(TyreRecord {
                radial_deflection_m: &t.deflection_m,
                fx_n: &t.rolling_force_n,
                fy_n: &t.axial_force_n,
                sx: &t.sx,
                sy: &t.sy,
                params: TyreMetricParams::new(
                    t.radius_m,
                    t.width_m,
                    trapped_air_volume_m3(t.radius_m, t.width_m),
                )?,
            })
        })
        .collect::<Result<Vec<_>, MetricsError>>()?;
    let area = ComponentParams::new(GEARBOX_BUSHING_AREA_M2)?;
    let components: Vec<ComponentRecord<'_>> = output
        .gearbox_sets
        .iter()
        .map(|c| ComponentRecord {
            force_x_n: &c.force_x_n,
            force_y_n: &c.force_y_n,
            force_z_n: &c.force_z_n,
            static_force: StaticForce::Given(c.static_force_n),
            params: area,
        })
        .collect();
    Ok(f(&RunRecord {
        sample_rate_hz: output.output_rate_hz,
        sensor_points: &sensors,
        tyres: &tyres,
        components: &components,
    }))
}

/// The metrics of a run accumulated chunk by chunk ([`RunAccumulator`]): feed it the chunks of
/// [`crate::VehicleModel::run_chunked`]. The report equals [`evaluate_run_output`] of the
/// whole record bit for bit when the run records less than two blocks (2 ×
/// [`monorail_metrics::DEFAULT_BLOCK_S`] = 60 s), and differs beyond only in the
/// blockwise ISO 2631 r.m.s. and noise level (monorail-metrics, `RunAccumulator`).
#[derive(Debug)]
pub struct RunMetricsStream {
    accumulator: RunAccumulator,
    error: Option<MetricsError>,
}

impl RunMetricsStream {
    /// A stream for `config`.
    pub fn new(config: &MetricsConfig) -> Result<Self, MetricsError> {
        Ok(Self { accumulator: RunAccumulator::new(config)?, error: None })
    }

    /// Adds the next chunk; the first error is kept for [`RunMetricsStream::finish`] and the
    /// chunks after it are ignored.
    pub fn push(&mut self, chunk: &RunOutput) {
        if self.error.is_some() {
            return;
        }
        let pushed = with_run_record(chunk, |record| self.accumulator.push(record));
        if let Err(err) = pushed.and_then(|r| r) {
            self.error = Some(err);
        }
    }

    /// Values held by the accumulator (its bounded state).
    pub fn kept_values(&self) -> usize {
        self.accumulator.kept_values()
    }

    /// The run's report (or the first error met).
    pub fn finish(&mut self) -> Result<PerformanceReport, MetricsError> {
        match self.error.take() {
            Some(err) => Err(err),
            None => self.accumulator.finish(),
        }
    }
}

/// Samples per chunk of a streamed run: 1.28 s at 200 Hz, about 0.5 MB of record.
pub const STREAM_CHUNK_SAMPLES: usize = 256;

/// A run whose metrics and summary were accumulated as it went, without its record.
#[derive(Debug, Clone)]
pub struct StreamedRun {
    /// The run's output with empty series: rate, load case, equilibrium, work counters.
    pub output: RunOutput,
    /// Every metric (or why the record could not be evaluated).
    pub report: Result<PerformanceReport, MetricsError>,
    /// The constraint summary ([`RunSummary::from_run`] of the whole record).
    pub summary: RunSummary,
    /// The most f64 values held at once by the chunk and the accumulators, over the run: what
    /// the run kept instead of its record.
    pub peak_kept_values: usize,
}

/// Runs `model`'s case and accumulates its metrics (`config`) and summary as it goes
/// (chunks of [`STREAM_CHUNK_SAMPLES`]): memory independent of the run's duration.
pub fn run_streamed(
    model: &mut VehicleModel,
    config: &MetricsConfig,
) -> Result<StreamedRun, VehicleError> {
    let mut metrics = RunMetricsStream::new(config);
    let mut summary: Option<SummaryStream> = None;
    let mut peak_kept_values = 0;
    let output = model.run_chunked(STREAM_CHUNK_SAMPLES, &mut |chunk| {
        let stream = summary.get_or_insert_with(|| SummaryStream::new(chunk));
        stream.push(chunk);
        let mut kept = stream.kept_values() + chunk_values(chunk);
        if let Ok(m) = &mut metrics {
            m.push(chunk);
            kept += m.kept_values();
        }
        peak_kept_values = peak_kept_values.max(kept);
    })?;
    let summary = summary.unwrap_or_else(|| SummaryStream::new(&output)).finish();
    let report = metrics.and_then(|mut m| m.finish());
    Ok(StreamedRun { output, report, summary, peak_kept_values })
}

/// Values in the series of a chunk.
fn chunk_values(chunk: &RunOutput) -> usize {
    chunk.heap_bytes() / std::mem::size_of::<f64>()
}

/// [`evaluate_run_output`] with a fresh workspace for `config`.
pub fn performance_report(
    output: &RunOutput,
    config: &MetricsConfig,
) -> Result<PerformanceReport, MetricsError> {
    evaluate_run_output(output, &mut MetricsWorkspace::new(config)?)
}
