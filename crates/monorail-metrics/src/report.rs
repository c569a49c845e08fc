//! One run's records in, its [`PerformanceReport`] out: every metric of Eqs. (22)–(32) and the
//! totals that enter the objective (Eqs. 33–36).

use crate::{
    comfort::ComfortAnalyser,
    error::MetricsError,
    fatigue::{FatigueParams, RainflowCounter},
    sperling::{SperlingConfig, SperlingRating},
    stress::{ComponentRecord, ComponentReport, component_stress},
    tyres::{AirParams, TyreRecord, TyreReport, TyreScratch, tyre_metrics},
};

/// Accelerations of one car-body sensor point (docs/method.md §4.1 and §1.3: floor above the front
/// bogie, centre, above the rear bogie), m/s², equal lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorPointRecord<'a> {
    /// Lateral (y) acceleration, m/s².
    pub lateral_m_per_s2: &'a [f64],
    /// Vertical (z) acceleration, m/s².
    pub vertical_m_per_s2: &'a [f64],
}

/// Everything recorded in one run, as plain slices: what a simulation writes or a measurement
/// campaign logs. The sensor records share `sample_rate_hz`; tyre and component metrics are
/// time averages and peaks, which need no rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunRecord<'a> {
    /// Sample rate of every record, Hz.
    pub sample_rate_hz: f64,
    /// Car-body sensor points (at least one).
    pub sensor_points: &'a [SensorPointRecord<'a>],
    /// Tyres (the paper's 24: driving, guide, stable wheels).
    pub tyres: &'a [TyreRecord<'a>],
    /// Elastic components (the paper's 4 gearbox bushing sets).
    pub components: &'a [ComponentRecord<'a>],
}

/// Which sensor point gives W_y and W_z of Eq. (33).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum SensorAggregation {
    /// The largest index over the sensor points, per direction (docs/method.md §4.1). The default.
    Maximum,
    /// The mean over the sensor points, per direction.
    Mean,
    /// One sensor point, by index.
    Point(usize),
}

/// Options of a full metrics evaluation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MetricsConfig {
    /// Sperling options.
    pub sperling: SperlingConfig,
    /// How sensor points combine into W_y, W_z.
    pub sensor_aggregation: SensorAggregation,
    /// Air for the noise model.
    pub air: AirParams,
    /// S–N curve of the damage-equivalent stress.
    #[serde(default = "FatigueParams::project_default")]
    pub fatigue: FatigueParams,
}

impl MetricsConfig {
    /// The project's defaults: [`SperlingConfig::gbt_5599_2019`], the largest index over the
    /// sensor points, [`AirParams::standard`], [`FatigueParams::project_default`].
    pub fn project_default() -> Self {
        Self {
            sperling: SperlingConfig::gbt_5599_2019(),
            sensor_aggregation: SensorAggregation::Maximum,
            air: AirParams::standard(),
            fatigue: FatigueParams::project_default(),
        }
    }
}

/// Ride comfort at one sensor point.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorPointReport {
    /// Lateral Sperling index W (combined over segments).
    pub lateral_sperling: f64,
    /// Its rating.
    pub lateral_rating: SperlingRating,
    /// Lateral W per segment.
    pub lateral_segments: Vec<f64>,
    /// Vertical Sperling index W.
    pub vertical_sperling: f64,
    /// Its rating.
    pub vertical_rating: SperlingRating,
    /// Vertical W per segment.
    pub vertical_segments: Vec<f64>,
    /// ISO 2631-1 Wd-weighted r.m.s. of the lateral acceleration, m/s².
    pub lateral_iso2631_wd_rms_m_per_s2: f64,
    /// ISO 2631-1 Wk-weighted r.m.s. of the vertical acceleration, m/s².
    pub vertical_iso2631_wk_rms_m_per_s2: f64,
}

impl SensorPointReport {
    pub(crate) fn empty() -> Self {
        Self {
            lateral_sperling: 0.0,
            lateral_rating: SperlingRating::Excellent,
            lateral_segments: Vec::new(),
            vertical_sperling: 0.0,
            vertical_rating: SperlingRating::Excellent,
            vertical_segments: Vec::new(),
            lateral_iso2631_wd_rms_m_per_s2: 0.0,
            vertical_iso2631_wk_rms_m_per_s2: 0.0,
        }
    }
}

/// The totals the objective normalises: the numerators of Eqs. (33)–(36) in the paper's form
/// and in the project's forms ([`crate::MetricForms`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MetricTotals {
    /// W_y + W_z (Eq. 33).
    pub sperling: f64,
    /// Σ_k WI_k over the tyres, N/m² (Eq. 34, the paper's wear).
    pub wear_n_per_m2: f64,
    /// Σ_k L_k over the tyres, dB (Eq. 35, the paper's noise).
    pub noise_db: f64,
    /// Σ_k σ_k (r.m.s.) over the elastic components, Pa (Eq. 36, the paper's stress).
    pub stress_pa: f64,
    /// Σ_k of the tread wear rates E′_k/(2πR_kH_k) over the tyres, N/m² (J/m² per metre run).
    pub tread_wear_rate_n_per_m2: f64,
    /// Σ_k p²_rms,k over the tyres, Pa²: the acoustic energy of the tyres together (its ratio
    /// to the baseline's is 10^(ΔL/10), ΔL the change of their energetic-sum level).
    pub noise_energy_pa2: f64,
    /// Σ_k of the peak stresses over the elastic components, Pa.
    pub stress_peak_pa: f64,
    /// Σ_k of the damage-equivalent stress ranges over the elastic components, Pa.
    pub stress_damage_equivalent_pa: f64,
}

/// Every metric of one run (serde-serialisable).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PerformanceReport {
    /// Per sensor point, in input order.
    pub sensor_points: Vec<SensorPointReport>,
    /// W_y of Eq. (33), per [`SensorAggregation`].
    pub lateral_sperling: f64,
    /// Its rating.
    pub lateral_rating: SperlingRating,
    /// W_z of Eq. (33).
    pub vertical_sperling: f64,
    /// Its rating.
    pub vertical_rating: SperlingRating,
    /// Per tyre, in input order.
    pub tyres: Vec<TyreReport>,
    /// Per elastic component, in input order.
    pub components: Vec<ComponentReport>,
    /// The totals of Eqs. (33)–(36).
    pub totals: MetricTotals,
}

impl PerformanceReport {
    /// An empty report, to be filled by [`MetricsWorkspace::evaluate_into`].
    pub fn empty() -> Self {
        Self {
            sensor_points: Vec::new(),
            lateral_sperling: 0.0,
            lateral_rating: SperlingRating::Excellent,
            vertical_sperling: 0.0,
            vertical_rating: SperlingRating::Excellent,
            tyres: Vec::new(),
            components: Vec::new(),
            totals: MetricTotals {
                sperling: 0.0,
                wear_n_per_m2: 0.0,
                noise_db: 0.0,
                stress_pa: 0.0,
                tread_wear_rate_n_per_m2: 0.0,
                noise_energy_pa2: 0.0,
                stress_peak_pa: 0.0,
                stress_damage_equivalent_pa: 0.0,
            },
        }
    }
}

/// Reusable state for evaluating runs: the comfort analyser (FFT plans, tables, buffers) and
/// scratch. One per thread; after the first run of a given shape, evaluating into an existing
/// report allocates nothing.
#[derive(Debug)]
pub struct MetricsWorkspace {
    config: MetricsConfig,
    comfort: ComfortAnalyser,
    tyre_scratch: TyreScratch,
    zeros: Vec<f64>,
    rainflow: RainflowCounter,
    exact_noise: bool,
}

impl MetricsWorkspace {
    /// A workspace for `config` (validated here).
    pub fn new(config: &MetricsConfig) -> Result<Self, MetricsError> {
        Ok(Self {
            config: *config,
            comfort: ComfortAnalyser::new(&config.sperling)?,
            tyre_scratch: TyreScratch::default(),
            zeros: Vec::new(),
            rainflow: RainflowCounter::new(),
            exact_noise: false,
        })
    }

    /// Evaluates the noise pressure exactly at every sample instead of through the verified
    /// Chebyshev fit (tests compare the two).
    #[cfg(test)]
    pub(crate) fn set_exact_noise(&mut self, exact_noise: bool) {
        self.exact_noise = exact_noise;
    }

    /// The options in use.
    pub fn config(&self) -> &MetricsConfig {
        &self.config
    }

    /// Evaluates one run into a new report.
    pub fn evaluate(&mut self, run: &RunRecord<'_>) -> Result<PerformanceReport, MetricsError> {
        let mut report = PerformanceReport::empty();
        self.evaluate_into(run, &mut report)?;
        Ok(report)
    }

    /// Evaluates one run into `report`, reusing its vectors. On error `report` holds partial
    /// results.
    pub fn evaluate_into(
        &mut self,
        run: &RunRecord<'_>,
        report: &mut PerformanceReport,
    ) -> Result<(), MetricsError> {
        let n_points = run.sensor_points.len();
        check_sensor_points(self.config.sensor_aggregation, n_points)?;
        report.sensor_points.truncate(n_points);
        while report.sensor_points.len() < n_points {
            report.sensor_points.push(SensorPointReport::empty());
        }
        for (point, (record, out)) in
            run.sensor_points.iter().zip(report.sensor_points.iter_mut()).enumerate()
        {
            self.comfort.sensor_point_into(
                record.lateral_m_per_s2,
                record.vertical_m_per_s2,
                run.sample_rate_hz,
                point,
                out,
            )?;
        }
        aggregate_sensor_points(self.config.sensor_aggregation, report);

        report.tyres.clear();
        for (tyre_idx, tyre) in run.tyres.iter().enumerate() {
            report.tyres.push(tyre_metrics(
                tyre,
                tyre_idx,
                &self.config.air,
                &mut self.tyre_scratch,
                self.exact_noise,
            )?);
        }
        report.components.clear();
        for (component_idx, component) in run.components.iter().enumerate() {
            report.components.push(component_stress(
                component,
                component_idx,
                run.sample_rate_hz,
                &self.config.fatigue,
                &mut self.zeros,
                &mut self.rainflow,
            )?);
        }
        fill_totals(report);
        Ok(())
    }
}

/// Checks a run's sensor-point count against `aggregation` (at least one; an existing point).
pub(crate) fn check_sensor_points(
    aggregation: SensorAggregation,
    n_points: usize,
) -> Result<(), MetricsError> {
    if n_points == 0 {
        return Err(MetricsError::NoSensorPoints);
    }
    if let SensorAggregation::Point(point) = aggregation
        && point >= n_points
    {
        return Err(MetricsError::UnknownSensorPoint { point, n_points });
    }
    Ok(())
}

/// W_y, W_z (Eq. 33) and their ratings from the report's sensor points per `aggregation`.
pub(crate) fn aggregate_sensor_points(
    aggregation: SensorAggregation,
    report: &mut PerformanceReport,
) {
    let points = &report.sensor_points;
    let n_points = points.len();
    let aggregate = |value: fn(&SensorPointReport) -> f64| match aggregation {
        SensorAggregation::Maximum => points.iter().map(value).fold(f64::NEG_INFINITY, f64::max),
        SensorAggregation::Mean => points.iter().map(value).sum::<f64>() / n_points as f64,
        SensorAggregation::Point(point) => value(&points[point]),
    };
    report.lateral_sperling = aggregate(|p| p.lateral_sperling);
    report.vertical_sperling = aggregate(|p| p.vertical_sperling);
    report.lateral_rating = SperlingRating::of(report.lateral_sperling);
    report.vertical_rating = SperlingRating::of(report.vertical_sperling);
}

/// The totals of Eqs. (33)–(36) from the report's indices, tyres and components.
pub(crate) fn fill_totals(report: &mut PerformanceReport) {
    let (tyres, components) = (&report.tyres, &report.components);
    report.totals = MetricTotals {
        sperling: report.lateral_sperling + report.vertical_sperling,
        wear_n_per_m2: tyres.iter().map(|t| t.wear_index_n_per_m2).sum(),
        noise_db: tyres.iter().map(|t| t.noise_level_db).sum(),
        stress_pa: components.iter().map(|c| c.stress_rms_pa).sum(),
        tread_wear_rate_n_per_m2: tyres.iter().map(|t| t.tread_wear_rate_n_per_m2).sum(),
        noise_energy_pa2: tyres
            .iter()
            .map(|t| t.acoustic_pressure_rms_pa * t.acoustic_pressure_rms_pa)
            .sum(),
        stress_peak_pa: components.iter().map(|c| c.stress_peak_pa).sum(),
        stress_damage_equivalent_pa: components.iter().map(|c| c.stress_damage_equivalent_pa).sum(),
    };
}

/// Evaluates one run with a fresh workspace (convenience; reuse a [`MetricsWorkspace`] in loops).
pub fn evaluate_run(
    run: &RunRecord<'_>,
    config: &MetricsConfig,
) -> Result<PerformanceReport, MetricsError> {
    MetricsWorkspace::new(config)?.evaluate(run)
}
