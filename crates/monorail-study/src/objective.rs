//! The vehicle objective adapter: correction exponents x (Eq. 21) → vehicle runs of every
//! scenario of the duty cycle on the common track(s) → [`PerformanceReport`]s → g₁…g₄ and ob
//! (Eqs. 33–37) against each scenario's own baseline runs, and the margin of every constraint.
//!
//! Design variables: one exponent per catalogue parameter, or, with symmetric bogies, one per
//! quantity acting on both bogies (`both.air_spring.cz` scales front and rear alike: 17
//! variables, so the optimum is one set of hardware for the fleet).
//!
//! Duty cycle: a design's g is the weight-averaged g of its scenarios (each a speed and a load
//! case, each normalised by the baseline vehicle's run of the same scenario and track seed), and
//! ob = Σwᵢgᵢ of those means (Eq. 37 exact for the reported values).
//!
//! Constraints ([`ConstraintSettings`], [`CONSTRAINT_NAMES`]): each is a relative margin
//! m = (limit − value)/limit (dimensionless; m ≥ 0 satisfied, m = 0.1 is 10 % of the limit
//! to spare), recorded with every evaluation; a design with any m < 0 is infeasible.
//! The search holds designs to limits tightened by the search allowance a
//! ([`ConstraintSettings::search_allowance`]: value ≤ (1 − a)·limit, or ≥ (1 + a)·limit for the
//! damping ratio), and its margins are against those tightened limits; the hold-out check
//! ([`VehicleObjective::holdout`]) judges the nominal limits on unseen track draws. An active
//! constraint sits at m = 0 on the search's draws, and a statistic of a random run moves from
//! one draw to the next: without the allowance the best design would fail its hold-out check
//! about half the time.
//!
//! Common random numbers: every evaluation of one optimisation, calibration or sensitivity run
//! drives on the same irregularity realisation(s) — the track seeds fixed when the objective is
//! built — so differences in ob come from the parameters, not from the track draw. With several
//! track seeds, each gᵢ is the mean over the seeds of that seed's ratio to its own baseline, and
//! ob = Σwᵢgᵢ of those means (Eq. 37 stays exact for the reported values).

use monorail_metrics::{
    MetricsConfig, MetricsWorkspace, Objective, PerformanceReport, SensorAggregation,
};
use monorail_vehicle::metrics::evaluate_run_output;
use monorail_vehicle::{
    BUILTIN_SCENARIOS, BogiePosition, LoadCase, ParamId, ParameterCatalogue, RunOutput, RunSummary,
    Scenario as RouteScenario, VehicleDescription, VehicleModel, WheelKind, run_case,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{
    config::{DeflectionLimits, SensorChoice, SimulationConfig},
    driver::{ParameterSpec, ScoredModel},
    error::StudyError,
    evaluations::{N_CONSTRAINTS, Scores},
};

/// Converts km/h to m/s.
pub fn kmh_to_m_per_s(speed_kmh: f64) -> f64 {
    speed_kmh / 3.6
}

/// The metrics aggregation of a sensor choice (the run's sensors are front, centre, rear).
pub fn sensor_aggregation(choice: SensorChoice) -> SensorAggregation {
    match choice {
        SensorChoice::Maximum => SensorAggregation::Maximum,
        SensorChoice::Mean => SensorAggregation::Mean,
        SensorChoice::Front => SensorAggregation::Point(0),
        SensorChoice::Centre => SensorAggregation::Point(1),
        SensorChoice::Rear => SensorAggregation::Point(2),
    }
}

/// The project's metrics options with the chosen sensor aggregation.
pub fn metrics_config(choice: SensorChoice) -> MetricsConfig {
    MetricsConfig {
        sensor_aggregation: sensor_aggregation(choice),
        ..MetricsConfig::project_default()
    }
}

/// Checks that a run records at least one Sperling window (GB/T 5599-2019: 5 s) after its
/// transient; the message names the recorded length.
pub fn check_record_length(description: &VehicleDescription) -> Result<(), String> {
    let recorded_s = description.run.duration_s - description.run.transient_s;
    let window_s = MetricsConfig::project_default().sperling.segment_s.unwrap_or(0.0);
    if recorded_s < window_s {
        return Err(format!(
            "duration {} s minus transient {} s records {recorded_s} s, less than one {window_s} s \
             Sperling window (GB/T 5599-2019)",
            description.run.duration_s, description.run.transient_s
        ));
    }
    Ok(())
}

/// Applies the `[simulation]` overrides (speed, duration, transient) to a description.
pub fn apply_simulation(description: &mut VehicleDescription, sim: &SimulationConfig) {
    if let Some(v) = sim.speed_kmh {
        description.run.speed_m_per_s = kmh_to_m_per_s(v);
    }
    if let Some(t) = sim.duration_s {
        description.run.duration_s = t;
    }
    if let Some(t) = sim.transient_s {
        description.run.transient_s = t;
    }
}

/// One design variable: its name and the catalogue parameters its exponent scales (one, or
/// the same quantity on both bogies).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DesignVariable {
    /// `front.air_spring.cz`, or `both.air_spring.cz` for a tied pair.
    pub name: String,
    /// The parameters it scales.
    pub ids: Vec<ParamId>,
}

/// Prefix of a tied variable's name.
pub const TIED_PREFIX: &str = "both.";

impl DesignVariable {
    /// The variable named `name`: a catalogue name (`front.air_spring.cz`) or a tied pair
    /// (`both.air_spring.cz`).
    pub fn from_name(name: &str) -> Result<Self, StudyError> {
        let ids = match name.strip_prefix(TIED_PREFIX) {
            Some(key) => BogiePosition::ALL
                .iter()
                .map(|b| format!("{}.{key}", b.name()).parse::<ParamId>())
                .collect::<Result<Vec<_>, _>>()?,
            None => vec![name.parse::<ParamId>()?],
        };
        Ok(Self { name: name.to_owned(), ids })
    }
}

/// The design variables over `catalogue` with their x-ranges (`bounds` overrides by name):
/// every catalogue parameter, or with `symmetric` one tied variable per quantity, whose range
/// is the intersection of the front's and the rear's.
pub fn design_variables(
    catalogue: &ParameterCatalogue,
    symmetric: bool,
    bounds: &std::collections::BTreeMap<String, [f64; 2]>,
) -> Vec<(ParameterSpec, DesignVariable)> {
    let entries = catalogue.entries();
    let mut out: Vec<(ParameterSpec, DesignVariable)> = Vec::new();
    for entry in entries {
        let (name, ids, range) = if symmetric {
            if entry.id.bogie != BogiePosition::Front {
                continue;
            }
            let key = entry.id.param.key();
            let rear =
                entries.iter().find(|e| e.id == ParamId::new(BogiePosition::Rear, entry.id.param));
            let (lo, hi) = match rear {
                Some(r) => (entry.x_min.max(r.x_min), entry.x_max.min(r.x_max)),
                None => (entry.x_min, entry.x_max),
            };
            let mut ids = vec![entry.id];
            ids.extend(rear.map(|r| r.id));
            (format!("{TIED_PREFIX}{key}"), ids, [lo, hi])
        } else {
            (entry.id.to_string(), vec![entry.id], [entry.x_min, entry.x_max])
        };
        let [x_min, x_max] = bounds.get(&name).copied().unwrap_or(range);
        out.push((
            ParameterSpec { name: name.clone(), x_min, x_max },
            DesignVariable { name, ids },
        ));
    }
    out
}

/// `description` with the corrections `x` (one exponent per entry of `ids`; 0 leaves a value
/// bit-identical) and the irregularity seed `track_seed`.
pub fn corrected(
    description: &VehicleDescription,
    ids: &[ParamId],
    x: &[f64],
    track_seed: u64,
) -> Result<VehicleDescription, StudyError> {
    let corrections: Vec<(ParamId, f64)> = ids.iter().copied().zip(x.iter().copied()).collect();
    let mut out = description.clone();
    out.vehicle = description.vehicle.with_corrections(&corrections)?;
    out.irregularity.seed = track_seed;
    Ok(out)
}

/// `description` with the exponents `x` of `variables` (one per variable, applied to each of
/// its parameters) and the irregularity seed `track_seed`.
pub fn corrected_variables(
    description: &VehicleDescription,
    variables: &[DesignVariable],
    x: &[f64],
    track_seed: u64,
) -> Result<VehicleDescription, StudyError> {
    let (ids, values): (Vec<ParamId>, Vec<f64>) = variables
        .iter()
        .zip(x)
        .flat_map(|(v, &value)| v.ids.iter().map(move |&id| (id, value)))
        .unzip();
    corrected(description, &ids, &values, track_seed)
}

/// One scenario of the duty cycle: a speed and a load case on the base run's track and
/// duration, with its weight in the mean.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A short name for reports.
    pub name: String,
    /// Weight in the duty cycle (normalised over the scenarios), > 0.
    pub weight: f64,
    /// Running speed, km/h (None: the base run's, or the route scenario's speed profile; on a
    /// route: that constant speed, the profile's phases dropped).
    #[serde(default)]
    pub speed_kmh: Option<f64>,
    /// Load case (None: the vehicle file's, or the route scenario's).
    #[serde(default)]
    pub load_case: Option<LoadCase>,
    /// A route to run instead of straight track: a shipped scenario by name (`s_curve`,
    /// `depot_curve`, `gradient_braking`: [`monorail_vehicle::BUILTIN_SCENARIOS`]) or the path
    /// of a scenario TOML (docs/routes.md; in a config file, relative to the file). Its route,
    /// speed profile, start station and clearance envelope are used; the duty cycle's track
    /// seed replaces its irregularity seed. None: straight track at constant speed.
    #[serde(default)]
    pub route: Option<String>,
    /// Simulated time, s, transient included (None: the route scenario's, or the base run's).
    #[serde(default)]
    pub duration_s: Option<f64>,
}

impl Scenario {
    /// The base run itself, weight 1.
    pub fn base() -> Self {
        Self::straight("base", 1.0, None, None)
    }

    /// A straight-track scenario at `speed_kmh` (None: the base run's) with `load_case`.
    pub fn straight(
        name: &str,
        weight: f64,
        speed_kmh: Option<f64>,
        load_case: Option<LoadCase>,
    ) -> Self {
        Self { name: name.to_owned(), weight, speed_kmh, load_case, route: None, duration_s: None }
    }

    /// `description` set up for this scenario's straight-track run (on a route the route
    /// scenario sets the speed: see [`Scenario::resolve_route`]).
    pub fn apply(&self, description: &VehicleDescription) -> VehicleDescription {
        let mut out = description.clone();
        if let Some(v) = self.speed_kmh {
            out.run.speed_m_per_s = kmh_to_m_per_s(v);
        }
        if let Some(case) = self.load_case {
            out.vehicle.payload.load_case = case;
        }
        if let Some(t) = self.duration_s {
            out.run.duration_s = t;
        }
        out
    }

    /// The route scenario this names (None: straight track), with this scenario's speed, load
    /// case and duration applied. Errors name `field` (`objective.scenarios[i].route`).
    pub fn resolve_route(&self, field: &str) -> Result<Option<RouteScenario>, crate::ConfigError> {
        let Some(route) = &self.route else { return Ok(None) };
        let fail = |message: String| crate::ConfigError::field(field, message);
        let mut scenario = match RouteScenario::builtin(route) {
            Some(s) => s,
            None => {
                let text = std::fs::read_to_string(route).map_err(|e| {
                    let names: Vec<&str> = BUILTIN_SCENARIOS.iter().map(|(n, _)| *n).collect();
                    fail(format!(
                        "`{route}` is neither a shipped scenario ({}) nor a readable file: {e}",
                        names.join(", ")
                    ))
                })?;
                RouteScenario::from_toml_str(&text).map_err(|e| fail(format!("{route}: {e}")))?
            }
        };
        if let Some(case) = self.load_case {
            scenario = scenario.with_load_case(case);
        }
        let sibling = |name: &str, e: monorail_vehicle::VehicleError| {
            crate::ConfigError::field(&field.replace(".route", name), e.to_string())
        };
        if let Some(t) = self.duration_s {
            scenario = scenario.with_duration_s(t).map_err(|e| sibling(".duration_s", e))?;
        }
        if let Some(v) = self.speed_kmh {
            scenario = scenario
                .with_constant_speed(kmh_to_m_per_s(v))
                .map_err(|e| sibling(".speed_kmh", e))?;
        }
        Ok(Some(scenario))
    }
}

/// The simulated time of one duty-cycle evaluation in runs of `base_duration_s` (s): each
/// scenario's duration (its own, its route's, or the base run's) over the base run's; 1 for
/// an empty list (the base run alone). For sizing estimates: a route that cannot be resolved
/// counts as a base run (the config check reports it).
pub fn duty_cycle_run_equivalents(scenarios: &[Scenario], base_duration_s: f64) -> f64 {
    if scenarios.is_empty() {
        return 1.0;
    }
    scenarios
        .iter()
        .map(|s| {
            let route_duration = s.resolve_route("").ok().flatten().and_then(|r| r.duration_s());
            s.duration_s.or(route_duration).unwrap_or(base_duration_s) / base_duration_s
        })
        .sum()
}

/// Names of the constraints, in the order of [`Scores::margins`].
pub const CONSTRAINT_NAMES: [&str; N_CONSTRAINTS] = [
    "running_tyre_static_deflection",
    "running_tyre_dynamic_deflection",
    "wheel_peak_load",
    "side_wheel_contact_loss",
    "air_spring_stroke",
    "car_body_damping_ratio",
    "side_wheel_unloading",
    "car_body_clearance",
];

/// What each constraint limits, in words with units (for reports), in [`CONSTRAINT_NAMES`] order.
pub const CONSTRAINT_DESCRIPTIONS: [&str; N_CONSTRAINTS] = [
    "largest static radial deflection of a running (driving) tyre at the static-check load \
     case (AW3 by default), m, against the tyre's max_deflection_m",
    "largest radial deflection of a running tyre in any scenario, m, against max_deflection_m",
    "largest radial load of any wheel in any scenario, N, against its rated_load_n",
    "largest fraction of the recorded time a guide or stable wheel is off its wall in a \
     scenario without curves, against constraints.max_side_wheel_contact_loss",
    "largest air-spring travel towards its bump or rebound stop in any scenario, m, against \
     the stop's free travel",
    "smallest damping ratio of a car-body suspension mode in any scenario's load case and \
     speed, against constraints.min_car_body_damping_ratio",
    "largest dynamic unloading ratio 3 sigma / F0 of a guide or stable wheel in a \
     scenario without curves (three standard deviations of its radial force over its static \
     preload, dimensionless), against constraints.max_side_wheel_unloading",
    "largest lateral distance of a car-body envelope point from the track centreline in a \
     route scenario (the swinging car body in a curve), m, against the clearance envelope's \
     half-width",
];

/// The constraints on by default, with their limits (the tyre ratings and stop gaps come from
/// the vehicle description).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConstraintSettings {
    /// Load case of the static running-tyre deflection check (AW3: the crush load).
    pub static_load_case: LoadCase,
    /// Largest fraction of the recorded time a side (guide, stable) wheel may lose contact.
    pub max_side_wheel_contact_loss: f64,
    /// Smallest admissible damping ratio of a car-body mode.
    pub min_car_body_damping_ratio: f64,
    /// Largest admissible dynamic unloading ratio 3σ/F₀ of a side wheel
    /// ([`monorail_vehicle::TyreSummary::unloading_ratio`]; 1: the preload covers the load
    /// fluctuation to three standard deviations).
    pub max_side_wheel_unloading: f64,
    /// Fraction a by which the search tightens every limit (value ≤ (1 − a)·limit; a minimum
    /// such as the damping ratio becomes (1 + a)·limit), so that the best design keeps its
    /// constraints on track draws it was not tuned on. 0 ≤ a < 0.5; the hold-out check uses
    /// the nominal limits.
    pub search_allowance: f64,
}

impl ConstraintSettings {
    /// The project's defaults: AW3, 1 % contact loss, ζ ≥ 0.05, 3σ unloading ≤ 1.25 × the
    /// preload (F₀ ≥ 2.4σ: a Gaussian fluctuation then leaves the wall 0.8 % of the time), a
    /// 10 % search allowance.
    pub fn project_default() -> Self {
        Self {
            static_load_case: LoadCase::Aw3,
            max_side_wheel_contact_loss: 0.01,
            min_car_body_damping_ratio: 0.05,
            max_side_wheel_unloading: 1.25,
            search_allowance: 0.1,
        }
    }
}

/// Which limits a margin is taken against: the nominal ones (the hold-out check) or the ones
/// the search tightens by [`ConstraintSettings::search_allowance`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Limits {
    Nominal,
    Search,
}

impl Limits {
    /// Factors on an upper limit (1 − a) and on a lower limit (1 + a).
    fn factors(self, settings: &ConstraintSettings) -> (f64, f64) {
        match self {
            Limits::Nominal => (1.0, 1.0),
            Limits::Search => (1.0 - settings.search_allowance, 1.0 + settings.search_allowance),
        }
    }
}

/// Relative margin (limit − value)/limit.
fn margin(value: f64, limit: f64) -> f64 {
    (limit - value) / limit
}

/// The constraint margins of one scenario's run (NaN for the ones it does not decide). The
/// side-wheel contact and unloading limits judge runs without horizontal curves only (straight
/// track, or a route that only climbs, falls or brakes): in a curve the quasi-static curving
/// force unloads the inner side wheels by design, and the load fluctuation about the
/// straight-track preload is no longer a random one. A run on a route decides the car-body
/// clearance.
fn run_margins(
    summary: &RunSummary,
    settings: &ConstraintSettings,
    limits: Limits,
) -> [f64; N_CONSTRAINTS] {
    let (upper, _) = limits.factors(settings);
    let mut m = [f64::NAN; N_CONSTRAINTS];
    let driving = summary.tyres_of(WheelKind::Driving);
    m[1] = driving
        .map(|t| margin(t.peak_deflection_m, upper * t.max_deflection_m))
        .fold(f64::INFINITY, f64::min);
    m[2] = summary
        .tyres
        .iter()
        .map(|t| margin(t.peak_radial_force_n, upper * t.rated_load_n))
        .fold(f64::INFINITY, f64::min);
    let side = [WheelKind::Guide, WheelKind::Stable];
    if summary.curving.as_ref().is_none_or(|c| c.max_abs_curvature_per_m == 0.0) {
        let loss = side.iter().map(|&k| summary.max_contact_loss(k)).fold(0.0, f64::max);
        m[3] = margin(loss, upper * settings.max_side_wheel_contact_loss);
        let unloading = side.iter().map(|&k| summary.max_unloading_ratio(k)).fold(0.0, f64::max);
        m[6] = margin(unloading, upper * settings.max_side_wheel_unloading);
    }
    m[4] = summary
        .stops
        .iter()
        .filter(|s| s.name.contains(".air_spring."))
        .map(|s| margin(s.peak_travel_m, upper * s.gap_m))
        .fold(f64::INFINITY, f64::min);
    if let Some(c) = &summary.curving {
        // The envelope point farthest out sits half_width − min_margin from the centreline.
        let half_width = c.envelope_half_width_m;
        m[7] = margin(half_width - c.min_clearance_margin_m, upper * half_width);
    }
    m
}

/// Smallest damping ratio of the car-body suspension modes of `description` (the traction
/// controller's slow surge mode is not a suspension mode and is left out).
pub fn min_car_body_damping(description: &VehicleDescription) -> Result<f64, StudyError> {
    let modal = VehicleModel::new(description)?.modal_analysis()?;
    Ok(modal
        .car_body_modes
        .iter()
        .filter(|m| m.label != "surge (traction control)")
        .map(|m| m.damping_ratio)
        .fold(f64::INFINITY, f64::min))
}

/// The element-wise minimum of two margin sets, NaN meaning "not decided here".
fn combine(a: &mut [f64; N_CONSTRAINTS], b: &[f64; N_CONSTRAINTS]) {
    for (x, y) in a.iter_mut().zip(b) {
        if x.is_nan() || *y < *x {
            *x = *y;
        }
    }
}

/// Runs one description and evaluates every metric (a fresh metrics workspace per call: a
/// workspace is cheap next to a run).
pub fn simulate_report(
    description: &VehicleDescription,
    metrics: &MetricsConfig,
) -> Result<PerformanceReport, StudyError> {
    report_of(&run_case(description)?, metrics)
}

/// Every metric of one run's `output` (a fresh metrics workspace per call).
fn report_of(output: &RunOutput, metrics: &MetricsConfig) -> Result<PerformanceReport, StudyError> {
    let mut workspace = MetricsWorkspace::new(metrics)?;
    Ok(evaluate_run_output(output, &mut workspace)?)
}

/// The largest static radial deflection of each wheel kind at the static equilibrium, m: what
/// softer tyres cost in ride height and tyre load capacity, which the objective does not see.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StaticDeflections {
    /// Driving wheels, m.
    pub driving_m: f64,
    /// Guide wheels, m.
    pub guide_m: f64,
    /// Stable wheels, m.
    pub stable_m: f64,
}

/// Solves the static equilibrium of `description` and reads each tyre's deflection there.
pub fn static_deflections(
    description: &VehicleDescription,
) -> Result<StaticDeflections, StudyError> {
    let mut model = VehicleModel::new(description)?;
    let equilibrium = model.settle()?;
    let mut out = StaticDeflections { driving_m: 0.0, guide_m: 0.0, stable_m: 0.0 };
    for (k, info) in model.tyres().iter().enumerate() {
        let deflection = model.tyre_state(k, 0.0, &equilibrium.state).deflection_m;
        let slot = match info.kind {
            WheelKind::Driving => &mut out.driving_m,
            WheelKind::Guide => &mut out.guide_m,
            WheelKind::Stable => &mut out.stable_m,
        };
        *slot = slot.max(deflection);
    }
    Ok(out)
}

impl StaticDeflections {
    /// The first limit this exceeds: (wheel kind, deflection, limit), m.
    pub fn first_violation(&self, limits: &DeflectionLimits) -> Option<(&'static str, f64, f64)> {
        let values = [self.driving_m, self.guide_m, self.stable_m];
        limits.by_kind().into_iter().zip(values).find_map(|((kind, limit), value)| {
            limit.filter(|&l| value > l).map(|l| (kind, value, l))
        })
    }

    /// [`StaticDeflections::first_violation`] in words naming the config field.
    pub fn violation(&self, limits: &DeflectionLimits) -> Option<String> {
        self.first_violation(limits).map(|(kind, value, limit)| {
            format!(
                "constraint: the largest static deflection of the {kind} wheels, {value:.5} m, \
                 exceeds constraints.max_static_deflection_m.{kind} = {limit} m"
            )
        })
    }
}

/// One scenario of a hold-out check: its ob, g and margins on the hold-out seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioScores {
    /// The scenario's name.
    pub name: String,
    /// Its weight in the duty cycle (normalised).
    pub weight: f64,
    /// g₁…g₄ (means over the seeds) and ob of this scenario alone.
    pub g: [f64; 4],
    /// ob = Σwᵢgᵢ of this scenario.
    pub ob: f64,
}

/// The best design re-run on track seeds the search never saw, on every scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HoldoutCheck {
    /// The hold-out track seeds.
    pub track_seeds: Vec<u64>,
    /// The duty-cycle scores and the margins over all of those runs.
    pub scores: Scores,
    /// Per scenario.
    pub scenarios: Vec<ScenarioScores>,
}

/// The optimisation objective over the design variables x.
#[derive(Debug, Clone)]
pub struct VehicleObjective {
    base: VehicleDescription,
    variables: Vec<DesignVariable>,
    ids: Vec<ParamId>,
    scenarios: Vec<Scenario>,
    /// The route of each scenario (None: straight track).
    routes: Vec<Option<RouteScenario>>,
    track_seeds: Vec<u64>,
    metrics: MetricsConfig,
    objective: Objective,
    /// `[scenario][seed]`.
    baselines: Vec<Vec<PerformanceReport>>,
    limits: DeflectionLimits,
    constraints: Option<ConstraintSettings>,
}

impl VehicleObjective {
    /// Builds the objective over one variable per catalogue parameter in `ids`, on the base
    /// run alone (no duty cycle, no constraints), and runs the baseline (x = 0) on every track
    /// seed, in parallel on the current pool. A diverging baseline is an error.
    pub fn new(
        base: VehicleDescription,
        ids: Vec<ParamId>,
        track_seeds: Vec<u64>,
        metrics: MetricsConfig,
        objective: Objective,
    ) -> Result<Self, StudyError> {
        let variables =
            ids.iter().map(|&id| DesignVariable { name: id.to_string(), ids: vec![id] }).collect();
        Self::duty_cycle(
            base,
            variables,
            vec![Scenario::base()],
            track_seeds,
            metrics,
            objective,
            None,
        )
    }

    /// Builds the objective over `variables` on the duty cycle `scenarios` (weights > 0,
    /// normalised here), with `constraints` (None: none), and runs every scenario's baseline on
    /// every track seed in parallel on the current pool. A diverging baseline is an error.
    pub fn duty_cycle(
        base: VehicleDescription,
        variables: Vec<DesignVariable>,
        scenarios: Vec<Scenario>,
        track_seeds: Vec<u64>,
        metrics: MetricsConfig,
        objective: Objective,
        constraints: Option<ConstraintSettings>,
    ) -> Result<Self, StudyError> {
        let total: f64 = scenarios.iter().map(|s| s.weight).sum();
        if scenarios.is_empty() || !(total.is_finite() && total > 0.0) {
            return Err(StudyError::Config(crate::ConfigError::field(
                "objective.scenarios",
                "needs at least one scenario with a positive weight".to_owned(),
            )));
        }
        let scenarios: Vec<Scenario> =
            scenarios.into_iter().map(|s| Scenario { weight: s.weight / total, ..s }).collect();
        let routes = scenarios
            .iter()
            .enumerate()
            .map(|(i, s)| s.resolve_route(&format!("objective.scenarios[{i}].route")))
            .collect::<Result<Vec<_>, _>>()
            .map_err(StudyError::Config)?;
        let ids = variables.iter().flat_map(|v| v.ids.iter().copied()).collect();
        let mut out = Self {
            base,
            variables,
            ids,
            scenarios,
            routes,
            track_seeds,
            metrics,
            objective,
            baselines: Vec::new(),
            limits: DeflectionLimits::default(),
            constraints,
        };
        out.baselines = out
            .baselines_on(&out.track_seeds.clone())
            .map_err(|err| StudyError::BaselineRun(Box::new(err)))?;
        Ok(out)
    }

    /// The objective `config` describes over the design variables `names` (the driver's
    /// parameter list), on `base` (simulation overrides applied) and `track_seeds`: metric
    /// forms, Basquin exponent, sensor choice, duty cycle, constraints and the static
    /// deflection limits. Runs every baseline.
    pub fn from_config(
        base: VehicleDescription,
        config: &crate::config::OptimiseConfig,
        names: &[String],
        track_seeds: Vec<u64>,
    ) -> Result<Self, StudyError> {
        let variables =
            names.iter().map(|n| DesignVariable::from_name(n)).collect::<Result<Vec<_>, _>>()?;
        let o = &config.objective;
        let mut metrics = metrics_config(o.sensor_aggregation);
        metrics.fatigue = monorail_metrics::FatigueParams::new(o.basquin_exponent, 1.0)?;
        let objective = Objective::new(o.weights)?.with_forms(o.metrics);
        let scenarios =
            if o.scenarios.is_empty() { vec![Scenario::base()] } else { o.scenarios.clone() };
        Ok(Self::duty_cycle(
            base,
            variables,
            scenarios,
            track_seeds,
            metrics,
            objective,
            config.constraints.settings(),
        )?
        .with_limits(config.constraints.max_static_deflection_m))
    }

    /// The baseline reports of every scenario on `seeds`, `[scenario][seed]`, in parallel.
    fn baselines_on(&self, seeds: &[u64]) -> Result<Vec<Vec<PerformanceReport>>, StudyError> {
        let zeros = vec![0.0; self.variables.len()];
        let jobs: Vec<(usize, u64)> =
            (0..self.scenarios.len()).flat_map(|s| seeds.iter().map(move |&k| (s, k))).collect();
        let reports = jobs
            .par_iter()
            .map(|&(s, seed)| report_of(&self.run_scenario(s, &zeros, seed)?, &self.metrics))
            .collect::<Result<Vec<_>, StudyError>>()?;
        let mut it = reports.into_iter();
        Ok(self.scenarios.iter().map(|_| it.by_ref().take(seeds.len()).collect()).collect())
    }

    /// The objective with feasibility `limits` on the static deflections at the base load case
    /// for [`ScoredModel::evaluate_feasible`].
    pub fn with_limits(self, limits: DeflectionLimits) -> Self {
        Self { limits, ..self }
    }

    /// The base description (simulation overrides applied, no corrections).
    pub fn base(&self) -> &VehicleDescription {
        &self.base
    }

    /// The design variables, in the order of x.
    pub fn variables(&self) -> &[DesignVariable] {
        &self.variables
    }

    /// Every catalogue parameter the variables scale, in order (a tied variable gives two).
    pub fn ids(&self) -> &[ParamId] {
        &self.ids
    }

    /// The scenarios of the duty cycle (weights normalised).
    pub fn scenarios(&self) -> &[Scenario] {
        &self.scenarios
    }

    /// The constraint settings (None: no constraints).
    pub fn constraints(&self) -> Option<&ConstraintSettings> {
        self.constraints.as_ref()
    }

    /// The track seeds.
    pub fn track_seeds(&self) -> &[u64] {
        &self.track_seeds
    }

    /// The baseline reports of the first scenario, one per track seed.
    pub fn baselines(&self) -> &[PerformanceReport] {
        &self.baselines[0]
    }

    /// The baseline reports of every scenario, `[scenario][seed]`.
    pub fn scenario_baselines(&self) -> &[Vec<PerformanceReport>] {
        &self.baselines
    }

    /// The objective's weights.
    pub fn objective(&self) -> &Objective {
        &self.objective
    }

    /// The description at `x` on the first track seed, base run (what `best_vehicle.toml`
    /// holds).
    pub fn description_at(&self, x: &[f64]) -> Result<VehicleDescription, StudyError> {
        corrected_variables(&self.base, &self.variables, x, self.track_seeds[0])
    }

    /// The description of scenario `scenario` at `x` on `track_seed` (on a route: with the
    /// route scenario's overrides and its initial speed).
    pub fn scenario_description(
        &self,
        scenario: usize,
        x: &[f64],
        track_seed: u64,
    ) -> Result<VehicleDescription, StudyError> {
        let (description, route) = self.scenario_setup(scenario, x, track_seed)?;
        match route {
            None => Ok(description),
            Some(route) => Ok(route.description(&description)?),
        }
    }

    /// Runs scenario `scenario` at `x` on `track_seed`: straight track, or its route.
    pub fn run_scenario(
        &self,
        scenario: usize,
        x: &[f64],
        track_seed: u64,
    ) -> Result<RunOutput, StudyError> {
        let (description, route) = self.scenario_setup(scenario, x, track_seed)?;
        match route {
            None => Ok(run_case(&description)?),
            Some(route) => Ok(route.run(&description)?),
        }
    }

    /// The corrected description with the scenario's straight-track settings, and its route
    /// (if any) on `track_seed`, which replaces the route file's own irregularity seed.
    fn scenario_setup(
        &self,
        scenario: usize,
        x: &[f64],
        track_seed: u64,
    ) -> Result<(VehicleDescription, Option<RouteScenario>), StudyError> {
        let description = corrected_variables(&self.base, &self.variables, x, track_seed)?;
        let route = self.routes[scenario].clone().map(|r| r.with_irregularity_seed(track_seed));
        Ok((self.scenarios[scenario].apply(&description), route))
    }

    /// The reports of the first scenario at `x`, one per track seed (sequentially: the
    /// parallelism is across points).
    pub fn reports_at(&self, x: &[f64]) -> Result<Vec<PerformanceReport>, StudyError> {
        Ok(self.runs_at(x, &self.track_seeds)?.0.swap_remove(0))
    }

    /// Every scenario's reports at `x` on `seeds` (`[scenario][seed]`) and the constraint
    /// margins of all those runs against the search's tightened limits (NaN without constraints).
    pub fn runs_at(
        &self,
        x: &[f64],
        seeds: &[u64],
    ) -> Result<(Vec<Vec<PerformanceReport>>, [f64; N_CONSTRAINTS]), StudyError> {
        self.runs_against(x, seeds, Limits::Search)
    }

    /// [`VehicleObjective::runs_at`] with margins against `limits`.
    fn runs_against(
        &self,
        x: &[f64],
        seeds: &[u64],
        limits: Limits,
    ) -> Result<(Vec<Vec<PerformanceReport>>, [f64; N_CONSTRAINTS]), StudyError> {
        let mut margins = [f64::NAN; N_CONSTRAINTS];
        let mut reports = Vec::with_capacity(self.scenarios.len());
        let mut workspace = MetricsWorkspace::new(&self.metrics)?;
        for s in 0..self.scenarios.len() {
            let mut row = Vec::with_capacity(seeds.len());
            for &seed in seeds {
                let output = self.run_scenario(s, x, seed)?;
                row.push(evaluate_run_output(&output, &mut workspace)?);
                if let Some(settings) = &self.constraints {
                    combine(
                        &mut margins,
                        &run_margins(&RunSummary::from_run(&output), settings, limits),
                    );
                }
            }
            if let Some(settings) = &self.constraints {
                // Modes do not depend on the track seed: one analysis per scenario.
                let description = self.scenario_description(s, x, seeds[0])?;
                let zeta = min_car_body_damping(&description)?;
                let min = limits.factors(settings).1 * settings.min_car_body_damping_ratio;
                margins[5] = margins[5].min((zeta - min) / min);
            }
            reports.push(row);
        }
        if let Some(settings) = &self.constraints {
            let mut description = self.description_at(x)?;
            description.vehicle.payload.load_case = settings.static_load_case;
            margins[0] = static_running_margin(&description, limits.factors(settings).0)?;
            // A limit no scenario of this duty cycle decides (side wheels without a straight
            // scenario, clearance without a route) has nothing to hold: infinite margin.
            for i in [3, 6, 7] {
                if margins[i].is_nan() {
                    margins[i] = f64::INFINITY;
                }
            }
        }
        Ok((reports, margins))
    }

    /// g₁…g₄ of the first scenario (means over the seeds of the ratios to each seed's
    /// baseline) and ob = Σwᵢgᵢ, without margins.
    pub fn scores_of(&self, reports: &[PerformanceReport]) -> Result<Scores, StudyError> {
        let g = self.scenario_g(reports, &self.baselines[0])?;
        self.finish(g, [f64::NAN; N_CONSTRAINTS])
    }

    /// g₁…g₄ of one scenario: the means over the seeds of the ratios to each seed's baseline.
    fn scenario_g(
        &self,
        reports: &[PerformanceReport],
        baselines: &[PerformanceReport],
    ) -> Result<[f64; 4], StudyError> {
        let mut g = [0.0; 4];
        for (report, baseline) in reports.iter().zip(baselines) {
            let one = self.objective.evaluate(baseline, report)?;
            for (sum, g_i) in g.iter_mut().zip(one.g) {
                *sum += g_i;
            }
        }
        let n = reports.len() as f64;
        for g_i in &mut g {
            *g_i /= n;
        }
        Ok(g)
    }

    /// ob = Σwᵢgᵢ and the checks of finite values.
    fn finish(&self, g: [f64; 4], margins: [f64; N_CONSTRAINTS]) -> Result<Scores, StudyError> {
        let ob = self.objective.weights().iter().zip(&g).map(|(w, g_i)| w * g_i).sum::<f64>();
        if !(ob.is_finite() && g.iter().all(|v| v.is_finite())) {
            return Err(StudyError::NonFinite { g });
        }
        Ok(Scores::with_margins(g, ob, margins))
    }

    /// The duty-cycle scores of every scenario's `reports` (`[scenario][seed]`) against
    /// `baselines`, with `margins`, and each scenario's own scores.
    fn duty_scores(
        &self,
        reports: &[Vec<PerformanceReport>],
        baselines: &[Vec<PerformanceReport>],
        margins: [f64; N_CONSTRAINTS],
    ) -> Result<(Scores, Vec<ScenarioScores>), StudyError> {
        let mut g = [0.0; 4];
        let mut per = Vec::with_capacity(self.scenarios.len());
        for ((scenario, r), b) in self.scenarios.iter().zip(reports).zip(baselines) {
            let g_s = self.scenario_g(r, b)?;
            for (sum, g_i) in g.iter_mut().zip(g_s) {
                *sum += scenario.weight * g_i;
            }
            let ob_s = self.objective.weights().iter().zip(&g_s).map(|(w, v)| w * v).sum();
            per.push(ScenarioScores {
                name: scenario.name.clone(),
                weight: scenario.weight,
                g: g_s,
                ob: ob_s,
            });
        }
        // The weights sum to 1 up to rounding (six of 1/6 make 0.9999999999999999): divide by
        // their sum, so that a design equal to the baseline scores exactly 1.
        let total: f64 = self.scenarios.iter().map(|s| s.weight).sum();
        for g_i in &mut g {
            *g_i /= total;
        }
        Ok((self.finish(g, margins)?, per))
    }

    /// The scores of `x` on the search's seeds, with each scenario's own.
    pub fn scenario_scores_at(
        &self,
        x: &[f64],
    ) -> Result<(Scores, Vec<ScenarioScores>), StudyError> {
        let (reports, margins) = self.runs_at(x, &self.track_seeds)?;
        self.duty_scores(&reports, &self.baselines, margins)
    }

    /// The hold-out check of `x`: every scenario re-run on `seeds` (not used in the search),
    /// each normalised by the baseline vehicle's run on the same seed and scenario, in
    /// parallel over the scenarios and seeds on the current pool.
    pub fn holdout(&self, x: &[f64], seeds: &[u64]) -> Result<HoldoutCheck, StudyError> {
        let baselines = self.baselines_on(seeds)?;
        let per_seed: Vec<(Vec<Vec<PerformanceReport>>, [f64; N_CONSTRAINTS])> = seeds
            .par_iter()
            .map(|&seed| self.runs_against(x, &[seed], Limits::Nominal))
            .collect::<Result<_, StudyError>>()?;
        let mut margins = [f64::NAN; N_CONSTRAINTS];
        let mut reports: Vec<Vec<PerformanceReport>> = vec![Vec::new(); self.scenarios.len()];
        for (r, m) in per_seed {
            combine(&mut margins, &m);
            for (row, mut one) in reports.iter_mut().zip(r) {
                row.push(one.swap_remove(0));
            }
        }
        let (scores, scenarios) = self.duty_scores(&reports, &baselines, margins)?;
        Ok(HoldoutCheck { track_seeds: seeds.to_vec(), scores, scenarios })
    }
}

/// Margin of the largest static running-tyre deflection of `description` against `factor` times
/// the tyre's admissible deflection.
fn static_running_margin(description: &VehicleDescription, factor: f64) -> Result<f64, StudyError> {
    let mut model = VehicleModel::new(description)?;
    let equilibrium = model.settle()?;
    let mut worst = f64::INFINITY;
    for (k, info) in model.tyres().iter().enumerate() {
        if info.kind == WheelKind::Driving {
            let deflection = model.tyre_state(k, 0.0, &equilibrium.state).deflection_m;
            worst = worst.min(margin(deflection, factor * info.max_deflection_m));
        }
    }
    Ok(worst)
}

impl ScoredModel for VehicleObjective {
    type Error = StudyError;

    fn evaluate(&self, x: &[f64]) -> Result<Scores, StudyError> {
        if self.constraints.is_none() && self.scenarios.len() == 1 {
            // The paper's objective: exactly the single-scenario computation.
            let reports = self.reports_at(x)?;
            return self.scores_of(&reports);
        }
        Ok(self.scenario_scores_at(x)?.0)
    }

    fn evaluate_feasible(&self, x: &[f64]) -> Result<Scores, StudyError> {
        if self.limits.any() {
            // Static deflections do not depend on the track seed: one equilibrium decides.
            let deflections = static_deflections(&self.description_at(x)?)?;
            if let Some(violation) = deflections.violation(&self.limits) {
                return Err(StudyError::Constraint(violation));
            }
        }
        self.evaluate(x)
    }

    fn constraint_names(&self) -> &[&'static str] {
        &CONSTRAINT_NAMES
    }
}
