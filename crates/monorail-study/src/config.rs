//! The study configuration: its TOML schema (serde, unknown fields rejected), the presets
//! `quick` and `paper`, a user's file laid over a preset, and validation whose errors name the
//! field (and, for syntax errors, the line and column). Every field is documented in the
//! repository's `docs/config.md`.
//!
//! A config file may set any subset of the fields; the rest come from the preset (`preset =
//! "paper"` in the file, or the caller's override, default `quick`). `data/optimise.toml` writes
//! out the `quick` preset in full and is embedded here ([`QUICK_TOML`]), so the default run and
//! the documented file can never disagree.

use std::{
    collections::BTreeMap,
    path::{Path, PathBuf},
};

use monorail_anneal as anneal;
use monorail_metrics::MetricForms;
use monorail_vehicle::{LoadCase, ParamId, ParameterCatalogue};
use serde::{Deserialize, Serialize};

use crate::{
    error::ConfigError,
    objective::{ConstraintSettings, Scenario, TIED_PREFIX},
};

/// The default configuration (the `quick` preset), compiled in: `data/optimise.toml`.
pub const QUICK_TOML: &str = include_str!("../data/optimise.toml");

/// A named preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PresetName {
    /// `data/optimise.toml`: sized to finish in minutes on a 2-core machine.
    Quick,
    /// The paper's method: its objective ([`ObjectiveConfig::paper`]: one run, the paper's
    /// metric forms, untied bogies, no constraints) and its schedule: Sobol (N = 128) over all 34
    /// parameters, top 14, T_i = 100, T_e = 0.01, C_l = 0.9, L_k = 100, n = 5 (docs/method.md
    /// §6.8), on the vehicle file's full run.
    Paper,
    /// The quick schedule on the paper's objective: Sobol (N = 64) over the 34 parameters, top
    /// 14, 12 s runs — the default run before the duty cycle and the constraints, reproduced.
    QuickPaper,
}

impl PresetName {
    /// Every preset, in the order the documentation lists them.
    pub const ALL: [PresetName; 3] = [PresetName::Quick, PresetName::Paper, PresetName::QuickPaper];

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            PresetName::Quick => "quick",
            PresetName::Paper => "paper",
            PresetName::QuickPaper => "quick_paper",
        }
    }
}

impl std::str::FromStr for PresetName {
    type Err = ConfigError;

    fn from_str(text: &str) -> Result<Self, ConfigError> {
        PresetName::ALL.into_iter().find(|p| p.name() == text).ok_or_else(|| {
            ConfigError::field(
                "preset",
                format!("unknown preset `{text}` (quick, paper or quick_paper)"),
            )
        })
    }
}

/// How the optimiser chooses the parameters it moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SelectionMethod {
    /// The names in `selection.parameters`.
    Given,
    /// Sobol total effects over the whole catalogue, top `selection.top_k` (Eqs. 38–49).
    Sobol,
}

/// Which sensor point gives W_y and W_z of Eq. (33).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorChoice {
    /// The largest index over the three floor points (docs/method.md §4.1).
    Maximum,
    /// The mean over the three points.
    Mean,
    /// The floor above the front bogie.
    Front,
    /// The car-body centre.
    Centre,
    /// The floor above the rear bogie.
    Rear,
}

/// T_i of the annealing schedule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialTemperatureSpec {
    /// From an initial uphill acceptance ratio (`initial_acceptance`, `probe_trials`).
    Auto,
    /// A fixed value in objective units.
    Fixed(f64),
}

/// T_e of the annealing schedule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FinalTemperatureSpec {
    /// A fixed value in objective units.
    Fixed(f64),
    /// A ratio of T_i.
    Ratio(f64),
}

/// The optimiser of `[annealing]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AlgorithmChoice {
    /// The evaluation-efficient optimiser (generalised simulated annealing with restarts and a
    /// bounded local search, `monorail_anneal::minimise_efficient`), sized by
    /// `max_evaluations`; of the other `[annealing]` fields it uses only `batch_size` and the
    /// stagnation rule.
    Efficient,
    /// Multi-start parallel simulated annealing as the paper describes it (Eqs. 51–72).
    Mssa,
}

impl AlgorithmChoice {
    /// The name used in files.
    pub fn name(self) -> &'static str {
        match self {
            AlgorithmChoice::Efficient => "efficient",
            AlgorithmChoice::Mssa => "mssa",
        }
    }
}

/// Start design of Eq. (53).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartChoice {
    /// Uniform random (the paper).
    Uniform,
    /// Latin hypercube.
    LatinHypercube,
    /// Shifted Sobol points.
    Sobol,
}

/// Step distribution of Eq. (58).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepChoice {
    /// Cauchy (heavy tails).
    Cauchy,
    /// Gaussian.
    Gaussian,
}

/// Bound handling of Eqs. (59)–(60).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryChoice {
    /// Mirror at the faces.
    Reflect,
    /// Clamp to the faces.
    Clamp,
}

/// Coordinates moved per trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NeighbourhoodChoice {
    /// One coordinate per trial.
    OneCoordinate,
    /// All coordinates per trial.
    AllCoordinates,
}

/// `[vehicle]`: which vehicle and catalogue.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleConfig {
    /// Vehicle description file (None: the embedded default vehicle).
    pub description: Option<PathBuf>,
    /// Parameter catalogue file (None: the embedded default catalogue).
    pub catalogue: Option<PathBuf>,
}

/// `[simulation]`: overrides of the vehicle file's run options, and the track seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationConfig {
    /// Running speed, km/h (None: the vehicle file's).
    pub speed_kmh: Option<f64>,
    /// Simulated duration including the transient, s (None: the vehicle file's).
    pub duration_s: Option<f64>,
    /// Discarded transient, s (None: the vehicle file's).
    pub transient_s: Option<f64>,
    /// Irregularity seeds; ob is averaged over them (empty: the vehicle file's one seed).
    pub track_seeds: Vec<u64>,
}

/// `[objective]`: Eq. (37), the metric forms, the design variables and the duty cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectiveConfig {
    /// w₁ Sperling, w₂ wear, w₃ noise, w₄ stress.
    pub weights: [f64; 4],
    /// Sensor point(s) giving W_y, W_z.
    pub sensor_aggregation: SensorChoice,
    /// `[objective.metrics]`: which totals g₂…g₄ compare.
    pub metrics: MetricForms,
    /// Basquin exponent m of the damage-equivalent stress.
    pub basquin_exponent: f64,
    /// Front and rear bogie parameters tied (17 design variables) or free (34).
    pub symmetric_bogies: bool,
    /// `[[objective.scenarios]]`: the duty cycle (empty: the `[simulation]` run alone).
    pub scenarios: Vec<Scenario>,
    /// Track seeds of the hold-out check of the best design (empty: no check).
    pub holdout_seeds: Vec<u64>,
}

/// Upper limits on the largest static radial deflection of each wheel kind at equilibrium, m
/// (None: no limit). Also the file layout of `[constraints.max_static_deflection_m]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeflectionLimits {
    /// Driving (running) wheels.
    pub driving: Option<f64>,
    /// Guide wheels.
    pub guide: Option<f64>,
    /// Stable wheels.
    pub stable: Option<f64>,
}

impl DeflectionLimits {
    /// Whether any limit is set.
    pub fn any(&self) -> bool {
        self.by_kind().iter().any(|(_, limit)| limit.is_some())
    }

    /// The limits with their wheel kind's name (`driving`, `guide`, `stable`), in that order.
    pub fn by_kind(&self) -> [(&'static str, Option<f64>); 3] {
        [("driving", self.driving), ("guide", self.guide), ("stable", self.stable)]
    }
}

/// `[constraints]`: feasibility limits the annealing enforces (the Sobol step analyses the
/// unconstrained model). A trial point outside them is invalid, like a diverging run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConstraintsConfig {
    /// The constraints of the vehicle description (tyre ratings, stops) and the limits below
    /// on (the default) or off.
    pub enabled: bool,
    /// Load case of the static running-tyre deflection check.
    pub static_load_case: LoadCase,
    /// Largest fraction of the recorded time a guide or stable wheel may be off its wall.
    pub max_side_wheel_contact_loss: f64,
    /// Smallest damping ratio of a car-body suspension mode.
    pub min_car_body_damping_ratio: f64,
    /// Largest dynamic unloading ratio 3σ/F₀ of a guide or stable wheel.
    pub max_side_wheel_unloading: f64,
    /// Fraction by which the search tightens every limit (the hold-out check uses the nominal
    /// limits).
    pub search_allowance: f64,
    /// `[constraints.max_static_deflection_m]`: absolute limits at the base load case.
    #[serde(default)]
    pub max_static_deflection_m: DeflectionLimits,
}

impl Default for ConstraintsConfig {
    fn default() -> Self {
        let d = ConstraintSettings::project_default();
        Self {
            enabled: false,
            static_load_case: d.static_load_case,
            max_side_wheel_contact_loss: d.max_side_wheel_contact_loss,
            min_car_body_damping_ratio: d.min_car_body_damping_ratio,
            max_side_wheel_unloading: d.max_side_wheel_unloading,
            search_allowance: d.search_allowance,
            max_static_deflection_m: DeflectionLimits::default(),
        }
    }
}

impl ConstraintsConfig {
    /// The settings of the objective (None when off).
    pub fn settings(&self) -> Option<ConstraintSettings> {
        self.enabled.then_some(ConstraintSettings {
            static_load_case: self.static_load_case,
            max_side_wheel_contact_loss: self.max_side_wheel_contact_loss,
            min_car_body_damping_ratio: self.min_car_body_damping_ratio,
            max_side_wheel_unloading: self.max_side_wheel_unloading,
            search_allowance: self.search_allowance,
        })
    }
}

/// `[selection]`: the parameters the optimiser moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectionConfig {
    /// Given names or a Sobol step.
    pub method: SelectionMethod,
    /// The names (method `given`).
    pub parameters: Vec<String>,
    /// Sobol base sample N (N·(D + 2) runs).
    pub samples: usize,
    /// Parameters kept by the Sobol step.
    pub top_k: usize,
    /// Bootstrap resamples of the Sobol step.
    pub resamples: usize,
    /// Confidence level of the bootstrap intervals.
    pub conf_level: f64,
    /// Drop diverged Saltelli blocks instead of stopping.
    pub drop_failed: bool,
    /// Per-parameter x-ranges overriding the catalogue's, name → [x_min, x_max].
    pub bounds: BTreeMap<String, [f64; 2]>,
}

/// `[annealing]`: the optimiser and its schedule (MSSA: Eqs. 51–72).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnnealingConfig {
    /// Which optimiser runs.
    pub algorithm: AlgorithmChoice,
    /// Points the efficient optimiser proposes per batch (≥ 1; MSSA proposes one per chain).
    pub batch_size: usize,
    /// Number of chains n.
    pub n_starts: usize,
    /// Start design.
    pub start_design: StartChoice,
    /// T_i.
    pub initial_temperature: InitialTemperatureSpec,
    /// χ₀ for `initial_temperature = "auto"`.
    pub initial_acceptance: f64,
    /// Probe moves per chain for `auto`.
    pub probe_trials: u32,
    /// T_e.
    pub final_temperature: FinalTemperatureSpec,
    /// C_l.
    pub cooling_factor: f64,
    /// L_k.
    pub trials_per_level: u32,
    /// Evaluation budget of the annealing (0: none).
    pub max_evaluations: u64,
    /// Stop after this many levels without improvement (0: never).
    pub stagnation_levels: u32,
    /// Relative improvement that resets the stagnation count.
    pub stagnation_rel_tolerance: f64,
    /// Step distribution.
    pub step_distribution: StepChoice,
    /// Bound handling.
    pub boundary: BoundaryChoice,
    /// Coordinates per trial.
    pub neighbourhood: NeighbourhoodChoice,
    /// σ at T_i as a fraction of each range.
    pub initial_step: f64,
    /// Exponent of T/T_i in σ(T).
    pub step_exponent: f64,
    /// Lower limit of σ.
    pub min_step: f64,
}

/// The resolved optimise configuration: a preset with the user's file laid over it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimiseConfig {
    /// The preset the file was laid over.
    pub preset: PresetName,
    /// Master seed (annealing streams, Sobol scrambling, bootstrap).
    pub seed: u64,
    /// `[vehicle]`.
    pub vehicle: VehicleConfig,
    /// `[simulation]`.
    pub simulation: SimulationConfig,
    /// `[objective]`.
    pub objective: ObjectiveConfig,
    /// `[selection]`.
    pub selection: SelectionConfig,
    /// `[annealing]`.
    pub annealing: AnnealingConfig,
    /// `[constraints]`.
    #[serde(default)]
    pub constraints: ConstraintsConfig,
}

// ---------------------------------------------------------------------------------------------
// The file layout: every field optional, unknown fields rejected.
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct OptimiseFile {
    preset: Option<PresetName>,
    seed: Option<u64>,
    #[serde(default)]
    vehicle: VehicleFile,
    #[serde(default)]
    simulation: SimulationFile,
    #[serde(default)]
    objective: ObjectiveFile,
    #[serde(default)]
    selection: SelectionFile,
    #[serde(default)]
    annealing: AnnealingFile,
    #[serde(default)]
    constraints: ConstraintsFile,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConstraintsFile {
    enabled: Option<bool>,
    static_load_case: Option<LoadCase>,
    max_side_wheel_contact_loss: Option<f64>,
    min_car_body_damping_ratio: Option<f64>,
    max_side_wheel_unloading: Option<f64>,
    search_allowance: Option<f64>,
    #[serde(default)]
    max_static_deflection_m: DeflectionLimits,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleFile {
    description: Option<PathBuf>,
    catalogue: Option<PathBuf>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SimulationFile {
    speed_kmh: Option<f64>,
    duration_s: Option<f64>,
    transient_s: Option<f64>,
    track_seeds: Option<Vec<u64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectiveFile {
    weights: Option<[f64; 4]>,
    sensor_aggregation: Option<SensorChoice>,
    metrics: Option<MetricForms>,
    basquin_exponent: Option<f64>,
    symmetric_bogies: Option<bool>,
    scenarios: Option<Vec<Scenario>>,
    holdout_seeds: Option<Vec<u64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SelectionFile {
    method: Option<SelectionMethod>,
    parameters: Option<Vec<String>>,
    samples: Option<usize>,
    top_k: Option<usize>,
    resamples: Option<usize>,
    conf_level: Option<f64>,
    drop_failed: Option<bool>,
    bounds: Option<BTreeMap<String, [f64; 2]>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct AnnealingFile {
    algorithm: Option<AlgorithmChoice>,
    batch_size: Option<usize>,
    n_starts: Option<usize>,
    start_design: Option<StartChoice>,
    initial_temperature: Option<InitialTemperatureSpec>,
    initial_acceptance: Option<f64>,
    probe_trials: Option<u32>,
    final_temperature: Option<FinalTemperatureSpec>,
    cooling_factor: Option<f64>,
    trials_per_level: Option<u32>,
    max_evaluations: Option<u64>,
    stagnation_levels: Option<u32>,
    stagnation_rel_tolerance: Option<f64>,
    step_distribution: Option<StepChoice>,
    boundary: Option<BoundaryChoice>,
    neighbourhood: Option<NeighbourhoodChoice>,
    initial_step: Option<f64>,
    step_exponent: Option<f64>,
    min_step: Option<f64>,
}

/// The paper's 14 selected parameters (docs/method.md §2.3), in the paper's order (the quick preset's
/// given selection; checked against `data/optimise.toml` by the tests).
pub const PAPER_SELECTION: [&str; 14] = [
    "front.gearbox_bushing.ky",
    "front.gearbox_bushing.kz",
    "front.air_spring.ky",
    "front.air_spring.cz",
    "rear.air_spring.cz",
    "front.guide_wheel.kr",
    "front.driving_wheel.kr",
    "front.driving_wheel.cr",
    "front.driving_wheel.c_alpha",
    "front.stable_wheel.kr",
    "front.stable_wheel.c_alpha",
    "rear.driving_wheel.kr",
    "rear.stable_wheel.kr",
    "rear.stable_wheel.c_alpha",
];

fn merge(base: OptimiseConfig, file: OptimiseFile, base_dir: &Path) -> OptimiseConfig {
    let resolve = |p: PathBuf| if p.is_relative() { base_dir.join(p) } else { p };
    let (v, s, o, sel, a) =
        (file.vehicle, file.simulation, file.objective, file.selection, file.annealing);
    let c = file.constraints;
    let (limits, b) = (c.max_static_deflection_m, base);
    let base_limits = b.constraints.max_static_deflection_m;
    OptimiseConfig {
        preset: b.preset,
        seed: file.seed.unwrap_or(b.seed),
        vehicle: VehicleConfig {
            description: v.description.map(resolve).or(b.vehicle.description),
            catalogue: v.catalogue.map(resolve).or(b.vehicle.catalogue),
        },
        simulation: SimulationConfig {
            speed_kmh: s.speed_kmh.or(b.simulation.speed_kmh),
            duration_s: s.duration_s.or(b.simulation.duration_s),
            transient_s: s.transient_s.or(b.simulation.transient_s),
            track_seeds: s.track_seeds.unwrap_or(b.simulation.track_seeds),
        },
        objective: ObjectiveConfig {
            weights: o.weights.unwrap_or(b.objective.weights),
            sensor_aggregation: o.sensor_aggregation.unwrap_or(b.objective.sensor_aggregation),
            metrics: o.metrics.unwrap_or(b.objective.metrics),
            basquin_exponent: o.basquin_exponent.unwrap_or(b.objective.basquin_exponent),
            symmetric_bogies: o.symmetric_bogies.unwrap_or(b.objective.symmetric_bogies),
            scenarios: o
                .scenarios
                .map(|list| {
                    // A route that is not a shipped scenario's name is a file path, relative
                    // to the config file.
                    list.into_iter()
                        .map(|mut sc| {
                            if let Some(r) = &sc.route
                                && !monorail_vehicle::BUILTIN_SCENARIOS
                                    .iter()
                                    .any(|(name, _)| name == r)
                            {
                                sc.route = Some(resolve(PathBuf::from(r)).display().to_string());
                            }
                            sc
                        })
                        .collect()
                })
                .unwrap_or(b.objective.scenarios),
            holdout_seeds: o.holdout_seeds.unwrap_or(b.objective.holdout_seeds),
        },
        selection: SelectionConfig {
            method: sel.method.unwrap_or(b.selection.method),
            parameters: sel.parameters.unwrap_or(b.selection.parameters),
            samples: sel.samples.unwrap_or(b.selection.samples),
            top_k: sel.top_k.unwrap_or(b.selection.top_k),
            resamples: sel.resamples.unwrap_or(b.selection.resamples),
            conf_level: sel.conf_level.unwrap_or(b.selection.conf_level),
            drop_failed: sel.drop_failed.unwrap_or(b.selection.drop_failed),
            bounds: sel.bounds.unwrap_or(b.selection.bounds),
        },
        annealing: AnnealingConfig {
            algorithm: a.algorithm.unwrap_or(b.annealing.algorithm),
            batch_size: a.batch_size.unwrap_or(b.annealing.batch_size),
            n_starts: a.n_starts.unwrap_or(b.annealing.n_starts),
            start_design: a.start_design.unwrap_or(b.annealing.start_design),
            initial_temperature: a.initial_temperature.unwrap_or(b.annealing.initial_temperature),
            initial_acceptance: a.initial_acceptance.unwrap_or(b.annealing.initial_acceptance),
            probe_trials: a.probe_trials.unwrap_or(b.annealing.probe_trials),
            final_temperature: a.final_temperature.unwrap_or(b.annealing.final_temperature),
            cooling_factor: a.cooling_factor.unwrap_or(b.annealing.cooling_factor),
            trials_per_level: a.trials_per_level.unwrap_or(b.annealing.trials_per_level),
            max_evaluations: a.max_evaluations.unwrap_or(b.annealing.max_evaluations),
            stagnation_levels: a.stagnation_levels.unwrap_or(b.annealing.stagnation_levels),
            stagnation_rel_tolerance: a
                .stagnation_rel_tolerance
                .unwrap_or(b.annealing.stagnation_rel_tolerance),
            step_distribution: a.step_distribution.unwrap_or(b.annealing.step_distribution),
            boundary: a.boundary.unwrap_or(b.annealing.boundary),
            neighbourhood: a.neighbourhood.unwrap_or(b.annealing.neighbourhood),
            initial_step: a.initial_step.unwrap_or(b.annealing.initial_step),
            step_exponent: a.step_exponent.unwrap_or(b.annealing.step_exponent),
            min_step: a.min_step.unwrap_or(b.annealing.min_step),
        },
        constraints: ConstraintsConfig {
            enabled: c.enabled.unwrap_or(b.constraints.enabled),
            static_load_case: c.static_load_case.unwrap_or(b.constraints.static_load_case),
            max_side_wheel_contact_loss: c
                .max_side_wheel_contact_loss
                .unwrap_or(b.constraints.max_side_wheel_contact_loss),
            min_car_body_damping_ratio: c
                .min_car_body_damping_ratio
                .unwrap_or(b.constraints.min_car_body_damping_ratio),
            max_side_wheel_unloading: c
                .max_side_wheel_unloading
                .unwrap_or(b.constraints.max_side_wheel_unloading),
            search_allowance: c.search_allowance.unwrap_or(b.constraints.search_allowance),
            max_static_deflection_m: DeflectionLimits {
                driving: limits.driving.or(base_limits.driving),
                guide: limits.guide.or(base_limits.guide),
                stable: limits.stable.or(base_limits.stable),
            },
        },
    }
}

/// An empty base that every field of a complete file overwrites.
fn skeleton(preset: PresetName) -> OptimiseConfig {
    OptimiseConfig {
        preset,
        seed: 0,
        vehicle: VehicleConfig { description: None, catalogue: None },
        simulation: SimulationConfig {
            speed_kmh: None,
            duration_s: None,
            transient_s: None,
            track_seeds: Vec::new(),
        },
        objective: ObjectiveConfig::paper(),
        selection: SelectionConfig {
            method: SelectionMethod::Given,
            parameters: Vec::new(),
            samples: 0,
            top_k: 0,
            resamples: 0,
            conf_level: 0.95,
            drop_failed: false,
            bounds: BTreeMap::new(),
        },
        annealing: AnnealingConfig {
            algorithm: AlgorithmChoice::Mssa,
            batch_size: 1,
            n_starts: 0,
            start_design: StartChoice::Uniform,
            initial_temperature: InitialTemperatureSpec::Auto,
            initial_acceptance: 0.8,
            probe_trials: 0,
            final_temperature: FinalTemperatureSpec::Ratio(1e-3),
            cooling_factor: 0.9,
            trials_per_level: 0,
            max_evaluations: 0,
            stagnation_levels: 0,
            stagnation_rel_tolerance: 0.0,
            step_distribution: StepChoice::Cauchy,
            boundary: BoundaryChoice::Reflect,
            neighbourhood: NeighbourhoodChoice::OneCoordinate,
            initial_step: 0.1,
            step_exponent: 0.5,
            min_step: 1e-12,
        },
        constraints: ConstraintsConfig::default(),
    }
}

impl ObjectiveConfig {
    /// The paper's objective: equal weights, the largest index over the sensor points, the
    /// paper's metric forms, free bogies, the `[simulation]` run alone, no hold-out check.
    pub fn paper() -> Self {
        Self {
            weights: [0.25; 4],
            sensor_aggregation: SensorChoice::Maximum,
            metrics: MetricForms::paper(),
            basquin_exponent: monorail_metrics::FatigueParams::project_default().basquin_exponent(),
            symmetric_bogies: false,
            scenarios: Vec::new(),
            holdout_seeds: Vec::new(),
        }
    }
}

/// The selection of the paper's method over the catalogue: Sobol over all 34, top 14.
fn paper_selection(quick: &SelectionConfig, samples: usize) -> SelectionConfig {
    SelectionConfig {
        method: SelectionMethod::Sobol,
        samples,
        top_k: 14,
        resamples: 100,
        conf_level: 0.95,
        drop_failed: true,
        parameters: PAPER_SELECTION.iter().map(|s| (*s).to_owned()).collect(),
        bounds: quick.bounds.clone(),
    }
}

/// A preset's configuration.
pub fn preset(name: PresetName) -> OptimiseConfig {
    let file: OptimiseFile =
        toml::from_str(QUICK_TOML).expect("invariant: data/optimise.toml parses (tested)");
    let quick = merge(skeleton(PresetName::Quick), file, Path::new("."));
    // The quick preset before the duty cycle: 12 s runs, Sobol N = 64, top 14, 3224
    // annealing evaluations on the paper's objective.
    let quick_paper = OptimiseConfig {
        preset: PresetName::QuickPaper,
        simulation: SimulationConfig {
            speed_kmh: None,
            duration_s: Some(12.0),
            transient_s: Some(2.0),
            track_seeds: Vec::new(),
        },
        objective: ObjectiveConfig::paper(),
        selection: paper_selection(&quick.selection, 64),
        annealing: AnnealingConfig {
            algorithm: AlgorithmChoice::Efficient,
            batch_size: 4,
            n_starts: 4,
            start_design: StartChoice::Uniform,
            initial_temperature: InitialTemperatureSpec::Auto,
            initial_acceptance: 0.8,
            probe_trials: 5,
            final_temperature: FinalTemperatureSpec::Ratio(1e-3),
            cooling_factor: 0.7,
            trials_per_level: 40,
            max_evaluations: 3224,
            stagnation_levels: 0,
            stagnation_rel_tolerance: 1e-4,
            step_distribution: StepChoice::Cauchy,
            boundary: BoundaryChoice::Reflect,
            neighbourhood: NeighbourhoodChoice::OneCoordinate,
            initial_step: 0.15,
            step_exponent: 0.5,
            min_step: 0.005,
        },
        constraints: ConstraintsConfig::default(),
        ..quick.clone()
    };
    match name {
        PresetName::Quick => quick,
        PresetName::QuickPaper => quick_paper,
        PresetName::Paper => OptimiseConfig {
            preset: PresetName::Paper,
            simulation: SimulationConfig {
                speed_kmh: None,
                duration_s: None,
                transient_s: None,
                track_seeds: Vec::new(),
            },
            selection: paper_selection(&quick.selection, 128),
            annealing: AnnealingConfig {
                algorithm: AlgorithmChoice::Mssa,
                n_starts: 5,
                start_design: StartChoice::Uniform,
                initial_temperature: InitialTemperatureSpec::Fixed(100.0),
                final_temperature: FinalTemperatureSpec::Fixed(0.01),
                cooling_factor: 0.9,
                trials_per_level: 100,
                max_evaluations: 0,
                stagnation_levels: 0,
                ..quick_paper.annealing
            },
            ..quick_paper
        },
    }
}

/// Parses a configuration file's text: `preset` (the caller's override, else the file's
/// `preset`, else `quick`) with the file's fields over it. Relative paths in `[vehicle]` are
/// resolved against `base_dir` (the file's directory). Checks only the syntax and the field
/// names and types; call [`validate`] with the catalogue for the rest.
pub fn from_toml_str(
    text: &str,
    base_dir: &Path,
    preset_override: Option<PresetName>,
) -> Result<OptimiseConfig, ConfigError> {
    let file: OptimiseFile =
        toml::from_str(text).map_err(|err| ConfigError::from_toml(text, &err))?;
    let preset_name = preset_override.or(file.preset).unwrap_or(PresetName::Quick);
    Ok(merge(preset(preset_name), file, base_dir))
}

fn positive_finite(value: f64) -> bool {
    value.is_finite() && value > 0.0
}

/// Checks every field; `catalogue` is the parameter catalogue in use. The first problem is
/// returned as a [`ConfigError::Field`] naming the field.
pub fn validate(
    config: &OptimiseConfig,
    catalogue: &ParameterCatalogue,
) -> Result<(), ConfigError> {
    let err = |field: &str, message: String| Err(ConfigError::field(field, message));
    let s = &config.simulation;
    if let Some(v) = s.speed_kmh
        && !positive_finite(v)
    {
        return err("simulation.speed_kmh", format!("must be a positive speed in km/h, got {v}"));
    }
    if let Some(t) = s.duration_s
        && !positive_finite(t)
    {
        return err("simulation.duration_s", format!("must be a positive duration in s, got {t}"));
    }
    if let Some(t) = s.transient_s
        && !(t.is_finite() && t >= 0.0)
    {
        return err(
            "simulation.transient_s",
            format!("must be a non-negative duration in s, got {t}"),
        );
    }
    for (idx, seed) in s.track_seeds.iter().enumerate() {
        if s.track_seeds[..idx].contains(seed) {
            return err("simulation.track_seeds", format!("seed {seed} is given twice"));
        }
    }
    if let Err(e) = monorail_metrics::Objective::new(config.objective.weights) {
        return err("objective.weights", e.to_string());
    }
    let o = &config.objective;
    if let Err(e) = monorail_metrics::FatigueParams::new(o.basquin_exponent, 1.0) {
        return err("objective.basquin_exponent", e.to_string());
    }
    for (idx, scenario) in o.scenarios.iter().enumerate() {
        let field = format!("objective.scenarios[{idx}]");
        if scenario.name.trim().is_empty() {
            return err(&format!("{field}.name"), "must not be empty".into());
        }
        if o.scenarios[..idx].iter().any(|s| s.name == scenario.name) {
            return err(&format!("{field}.name"), format!("`{}` is given twice", scenario.name));
        }
        if !positive_finite(scenario.weight) {
            return err(
                &format!("{field}.weight"),
                format!("must be a positive weight, got {}", scenario.weight),
            );
        }
        if let Some(v) = scenario.speed_kmh
            && !positive_finite(v)
        {
            return err(
                &format!("{field}.speed_kmh"),
                format!("must be a positive speed in km/h, got {v}"),
            );
        }
        if let Some(t) = scenario.duration_s
            && !positive_finite(t)
        {
            return err(
                &format!("{field}.duration_s"),
                format!("must be a positive duration in s, got {t}"),
            );
        }
        if let Some(route) = &scenario.route
            && route.trim().is_empty()
        {
            return err(&format!("{field}.route"), "must not be empty".into());
        }
        scenario.resolve_route(&format!("{field}.route"))?;
    }
    for (idx, seed) in o.holdout_seeds.iter().enumerate() {
        if o.holdout_seeds[..idx].contains(seed) {
            return err("objective.holdout_seeds", format!("seed {seed} is given twice"));
        }
        if s.track_seeds.contains(seed) {
            return err(
                "objective.holdout_seeds",
                format!("seed {seed} is also a search seed (simulation.track_seeds)"),
            );
        }
    }
    let c = &config.constraints;
    if !(c.max_side_wheel_contact_loss.is_finite()
        && (0.0..1.0).contains(&c.max_side_wheel_contact_loss)
        && c.max_side_wheel_contact_loss > 0.0)
    {
        return err(
            "constraints.max_side_wheel_contact_loss",
            format!("must be a fraction in (0, 1), got {}", c.max_side_wheel_contact_loss),
        );
    }
    if !(c.min_car_body_damping_ratio > 0.0 && c.min_car_body_damping_ratio < 1.0) {
        return err(
            "constraints.min_car_body_damping_ratio",
            format!("must be a damping ratio in (0, 1), got {}", c.min_car_body_damping_ratio),
        );
    }
    if !(c.max_side_wheel_unloading.is_finite() && c.max_side_wheel_unloading > 0.0) {
        return err(
            "constraints.max_side_wheel_unloading",
            format!("must be a positive ratio, got {}", c.max_side_wheel_unloading),
        );
    }
    if !(c.search_allowance.is_finite() && (0.0..0.5).contains(&c.search_allowance)) {
        return err(
            "constraints.search_allowance",
            format!("must be a fraction in [0, 0.5), got {}", c.search_allowance),
        );
    }

    let sel = &config.selection;
    let symmetric = config.objective.symmetric_bogies;
    for (name, [lo, hi]) in &sel.bounds {
        parse_variable(name, symmetric, catalogue)
            .map_err(|message| ConfigError::field(&format!("selection.bounds.{name}"), message))?;
        if !(lo.is_finite() && hi.is_finite()) {
            return err(
                &format!("selection.bounds.{name}"),
                format!("bounds [{lo}, {hi}] must be finite"),
            );
        }
        if lo >= hi {
            return err(
                &format!("selection.bounds.{name}"),
                format!("lower bound {lo} must be below upper bound {hi}"),
            );
        }
    }
    // The names are checked whatever the method: a typo is an error even while unused.
    for (idx, name) in sel.parameters.iter().enumerate() {
        parse_variable(name, symmetric, catalogue)
            .map_err(|message| ConfigError::field("selection.parameters", message))?;
        if sel.parameters[..idx].contains(name) {
            return err("selection.parameters", format!("`{name}` is given twice"));
        }
    }
    match sel.method {
        SelectionMethod::Given => {
            if sel.parameters.is_empty() {
                return err("selection.parameters", "needs at least one parameter name".into());
            }
        }
        SelectionMethod::Sobol => {
            let n = catalogue.entries().len() / if symmetric { 2 } else { 1 };
            if sel.top_k == 0 || sel.top_k > n {
                return err(
                    "selection.top_k",
                    format!("must be 1..={n} (the catalogue's size), got {}", sel.top_k),
                );
            }
            if sel.samples < 2 {
                return err(
                    "selection.samples",
                    format!("must be at least 2, got {}", sel.samples),
                );
            }
            if !(sel.conf_level > 0.0 && sel.conf_level < 1.0) {
                return err(
                    "selection.conf_level",
                    format!("must be in (0, 1), got {}", sel.conf_level),
                );
            }
        }
    }

    let limits = &config.constraints.max_static_deflection_m;
    for (kind, limit) in limits.by_kind() {
        if let Some(v) = limit
            && !positive_finite(v)
        {
            return err(
                &format!("constraints.max_static_deflection_m.{kind}"),
                format!("must be a positive deflection in m, got {v}"),
            );
        }
    }

    let a = &config.annealing;
    if a.batch_size == 0 {
        return err("annealing.batch_size", "must be at least 1".into());
    }
    if a.algorithm == AlgorithmChoice::Efficient {
        if a.max_evaluations == 0 {
            return err(
                "annealing.max_evaluations",
                "the efficient optimiser needs an evaluation budget (> 0)".into(),
            );
        }
        if !(a.stagnation_rel_tolerance.is_finite() && a.stagnation_rel_tolerance >= 0.0) {
            return err(
                "annealing.stagnation_rel_tolerance",
                format!("must be non-negative, got {}", a.stagnation_rel_tolerance),
            );
        }
        // The optimiser's own checks (e.g. a budget below its start batch) for any dimension
        // up to the catalogue's size.
        let dim = match config.selection.method {
            SelectionMethod::Given => config.selection.parameters.len(),
            SelectionMethod::Sobol => config.selection.top_k,
        };
        if let Err(e) = a.to_efficient(dim.max(1), config.seed).validate() {
            return err("annealing", e.to_string());
        }
        return Ok(());
    }
    if a.n_starts == 0 {
        return err("annealing.n_starts", "must be at least 1".into());
    }
    if a.trials_per_level == 0 {
        return err("annealing.trials_per_level", "must be at least 1".into());
    }
    if !(a.cooling_factor > 0.0 && a.cooling_factor < 1.0) {
        return err(
            "annealing.cooling_factor",
            format!("must be in (0, 1), got {}", a.cooling_factor),
        );
    }
    match a.initial_temperature {
        InitialTemperatureSpec::Fixed(t) if !positive_finite(t) => {
            return err(
                "annealing.initial_temperature",
                format!("must be positive and finite, got {t}"),
            );
        }
        InitialTemperatureSpec::Auto => {
            if !(a.initial_acceptance > 0.0 && a.initial_acceptance < 1.0) {
                return err(
                    "annealing.initial_acceptance",
                    format!("must be in (0, 1), got {}", a.initial_acceptance),
                );
            }
            if a.probe_trials == 0 {
                return err("annealing.probe_trials", "must be at least 1".into());
            }
        }
        InitialTemperatureSpec::Fixed(_) => {}
    }
    match a.final_temperature {
        FinalTemperatureSpec::Fixed(t) => {
            if !positive_finite(t) {
                return err(
                    "annealing.final_temperature",
                    format!("must be positive and finite, got {t}"),
                );
            }
            if let InitialTemperatureSpec::Fixed(t_i) = a.initial_temperature
                && t > t_i
            {
                return err(
                    "annealing.final_temperature",
                    format!("{t} is above the initial temperature {t_i}"),
                );
            }
        }
        FinalTemperatureSpec::Ratio(r) => {
            if !(r > 0.0 && r <= 1.0) {
                return err(
                    "annealing.final_temperature",
                    format!("ratio must be in (0, 1], got {r}"),
                );
            }
        }
    }
    if a.max_evaluations != 0 && a.max_evaluations < a.n_starts as u64 {
        return err(
            "annealing.max_evaluations",
            format!(
                "must be 0 (none) or at least n_starts = {}, got {}",
                a.n_starts, a.max_evaluations
            ),
        );
    }
    if !(a.stagnation_rel_tolerance.is_finite() && a.stagnation_rel_tolerance >= 0.0) {
        return err(
            "annealing.stagnation_rel_tolerance",
            format!("must be non-negative, got {}", a.stagnation_rel_tolerance),
        );
    }
    if !positive_finite(a.initial_step) {
        return err("annealing.initial_step", format!("must be positive, got {}", a.initial_step));
    }
    if !(a.step_exponent.is_finite() && a.step_exponent >= 0.0) {
        return err(
            "annealing.step_exponent",
            format!("must be non-negative, got {}", a.step_exponent),
        );
    }
    if !(a.min_step.is_finite() && a.min_step >= 0.0) {
        return err("annealing.min_step", format!("must be non-negative, got {}", a.min_step));
    }
    Ok(())
}

/// Checks a design-variable name: `both.<quantity>` with symmetric bogies, a catalogue name
/// otherwise; the message says which form is expected.
pub fn parse_variable(
    name: &str,
    symmetric: bool,
    catalogue: &ParameterCatalogue,
) -> Result<(), String> {
    match (name.strip_prefix(TIED_PREFIX), symmetric) {
        (Some(key), true) => parse_param(&format!("front.{key}"), catalogue)
            .and(parse_param(&format!("rear.{key}"), catalogue))
            .map(|_| ())
            .map_err(|_| {
                format!(
                    "`{name}` is not a tied parameter (both.<quantity>, e.g. both.air_spring.cz)"
                )
            }),
        (Some(_), false) => Err(format!(
            "`{name}` ties both bogies, but objective.symmetric_bogies = false: name a \
             catalogue parameter (front.… or rear.…)"
        )),
        (None, true) => parse_param(name, catalogue).and(Err(format!(
            "`{name}` names one bogie, but objective.symmetric_bogies = true ties them: use \
             `{TIED_PREFIX}{}`",
            name.split_once('.').map_or(name, |(_, key)| key)
        ))),
        (None, false) => parse_param(name, catalogue).map(|_| ()),
    }
}

/// Parses a catalogue parameter name; the message suggests the closest name.
pub fn parse_param(name: &str, catalogue: &ParameterCatalogue) -> Result<ParamId, String> {
    let id: ParamId = name.parse().map_err(|e: monorail_vehicle::VehicleError| e.to_string())?;
    if catalogue.entry(id).is_none() {
        return Err(format!("parameter `{name}` is not in the parameter catalogue in use"));
    }
    Ok(id)
}

impl AnnealingConfig {
    /// The options as the efficient optimiser's configuration for `dim` parameters
    /// ([`anneal::EfficientConfig::for_budget`] with `max_evaluations`, `batch_size` and the
    /// stagnation rule; validated by [`validate`]).
    pub fn to_efficient(&self, dim: usize, seed: u64) -> anneal::EfficientConfig {
        let mut c = anneal::EfficientConfig::for_budget(dim, seed, self.max_evaluations)
            .with_batch_size(self.batch_size);
        c.stagnation = (self.stagnation_levels > 0).then_some(anneal::Stagnation {
            levels: self.stagnation_levels,
            abs_tolerance: 0.0,
            rel_tolerance: self.stagnation_rel_tolerance,
        });
        c.parallelism = anneal::Parallelism::CurrentPool;
        c
    }

    /// The annealing options as the optimiser's configuration (validated by [`validate`]).
    pub fn to_mssa(&self, dim: usize, seed: u64) -> anneal::MssaConfig {
        let mut c = anneal::MssaConfig::default_preset(dim, seed);
        c.n_starts = self.n_starts;
        c.starts = match self.start_design {
            StartChoice::Uniform => anneal::StartDesign::Uniform,
            StartChoice::LatinHypercube => anneal::StartDesign::LatinHypercube,
            StartChoice::Sobol => anneal::StartDesign::Sobol,
        };
        c.initial_temperature = match self.initial_temperature {
            InitialTemperatureSpec::Auto => anneal::InitialTemperature::FromAcceptance {
                acceptance_ratio: self.initial_acceptance,
                trials_per_chain: self.probe_trials,
            },
            InitialTemperatureSpec::Fixed(t) => anneal::InitialTemperature::Fixed(t),
        };
        c.final_temperature = match self.final_temperature {
            FinalTemperatureSpec::Fixed(t) => anneal::FinalTemperature::Fixed(t),
            FinalTemperatureSpec::Ratio(r) => anneal::FinalTemperature::RelativeToInitial(r),
        };
        c.cooling_factor = self.cooling_factor;
        c.trials_per_level = self.trials_per_level;
        c.step = anneal::StepConfig {
            distribution: match self.step_distribution {
                StepChoice::Cauchy => anneal::StepDistribution::Cauchy,
                StepChoice::Gaussian => anneal::StepDistribution::Gaussian,
            },
            boundary: match self.boundary {
                BoundaryChoice::Reflect => anneal::Boundary::Reflect,
                BoundaryChoice::Clamp => anneal::Boundary::Clamp,
            },
            neighbourhood: match self.neighbourhood {
                NeighbourhoodChoice::OneCoordinate => anneal::Neighbourhood::OneCoordinate,
                NeighbourhoodChoice::AllCoordinates => anneal::Neighbourhood::AllCoordinates,
            },
            initial_scale: self.initial_step,
            exponent: self.step_exponent,
            min_scale: self.min_step,
        };
        c.max_evaluations = (self.max_evaluations > 0).then_some(self.max_evaluations);
        c.stagnation = (self.stagnation_levels > 0).then_some(anneal::Stagnation {
            levels: self.stagnation_levels,
            abs_tolerance: 0.0,
            rel_tolerance: self.stagnation_rel_tolerance,
        });
        c.target_value = None;
        c.seed = seed;
        c.stream_offset = 0;
        c.parallelism = anneal::Parallelism::CurrentPool;
        c.checkpoint_every_batches = None;
        c
    }

    /// Evaluations the schedule asks for (starts, probes, all levels), capped by the budget: the
    /// length of the progress bar. Stagnation may stop earlier.
    pub fn planned_evaluations(&self) -> u64 {
        if self.algorithm == AlgorithmChoice::Efficient {
            return self.max_evaluations;
        }
        let n = self.n_starts as u64;
        let probes = match self.initial_temperature {
            InitialTemperatureSpec::Auto => u64::from(self.probe_trials),
            InitialTemperatureSpec::Fixed(_) => 0,
        };
        let ratio = match (self.initial_temperature, self.final_temperature) {
            (_, FinalTemperatureSpec::Ratio(r)) => r,
            (InitialTemperatureSpec::Fixed(t_i), FinalTemperatureSpec::Fixed(t_e)) => t_e / t_i,
            // T_i unknown before the probes: assume the ratio of the paper's schedule.
            (InitialTemperatureSpec::Auto, FinalTemperatureSpec::Fixed(_)) => 1e-4,
        };
        // Levels k = 0, 1, … while T_i·C_lᵏ ≥ T_e.
        let levels = (ratio.ln() / self.cooling_factor.ln()).floor().max(0.0) as u64 + 1;
        let total = n * (1 + probes + levels * u64::from(self.trials_per_level));
        if self.max_evaluations > 0 { total.min(self.max_evaluations) } else { total }
    }
}
