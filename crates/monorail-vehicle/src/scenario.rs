//! Scenarios: a vehicle on a route with a speed profile, a load case and an irregularity,
//! described in TOML (the format and a worked example are in docs/routes.md).
//!
//! ```toml
//! name = "S-curve at the design speed"
//! duration_s = 40.0            # simulated time, transient included (default: the vehicle's)
//! start_station_m = 20.0       # where the frame origin (car centre) starts on the route
//! load_case = "aw0"            # optional: overrides the vehicle's
//!
//! [speed]
//! initial_kmh = 60.0
//! [[speed.phases]]             # optional: accelerate or brake
//! start_s = 10.0
//! target_kmh = 30.0
//! rate_m_per_s2 = 1.0
//!
//! [irregularity]               # optional overrides of the vehicle's irregularity
//! seed = 3
//! scale = 1.0                  # factor on both PSD scales (0: perfect track)
//!
//! [clearance]                  # optional: the envelope (default ClearanceEnvelope::default_car_body)
//! half_width_m = 2.0
//!
//! [route]
//! start_grade = 0.0            # optional
//! [[route.segments]]
//! kind = "straight"            # straight | transition | curve
//! length_m = 60.0
//! [[route.segments]]
//! kind = "transition"
//! length_m = 40.0
//! radius_m = 200.0             # the radius it ends on (omit: ends straight)
//! turn = "left"                # left | right
//! grade_end = 0.02             # optional: vertical curve to this grade
//! cant_end_rad = 0.0           # optional
//! ```
//!
//! Every error names the line: a TOML error its own position, a route error the segment's
//! `[[route.segments]]` table (and the field's line in it), a speed or placement error its
//! field. [`Scenario::model`] builds the vehicle on the route; a route that is straight, level
//! and uncanted, run at constant speed, takes the straight-track path exactly (bit-identical
//! to [`VehicleModel::new`] at that speed).

use std::sync::Arc;

use monorail_track::{Route, RouteLimits, RouteSpec, SegmentKind, SegmentSpec, TrackError, Turn};
use serde::Deserialize;

use crate::VehicleModel;
use crate::error::VehicleError;
use crate::frame::{FrameMotion, SpeedPhase, SpeedProfile};
use crate::params::{LoadCase, VehicleDescription};
use crate::run::{ClearanceEnvelope, RunOutput};

/// Distance the car body needs behind its centre and ahead of it on the route, m (half the
/// 15 m car plus the gearbox and guide-wheel overhang and a margin).
pub const ROUTE_END_MARGIN_M: f64 = 12.0;

/// The shipped example scenarios, by name: an S-curve with transitions at the design speed,
/// a tight depot curve at low speed, and braking on a gradient (`data/scenarios/`).
pub const BUILTIN_SCENARIOS: [(&str, &str); 3] = [
    ("s_curve", include_str!("../data/scenarios/s_curve.toml")),
    ("depot_curve", include_str!("../data/scenarios/depot_curve.toml")),
    ("gradient_braking", include_str!("../data/scenarios/gradient_braking.toml")),
];

/// A scenario (see the module docs): a validated route, speed profile and placement, plus the
/// overrides it applies to a vehicle description. Read it through its accessors; change it
/// through the `with_*` methods, which keep it valid.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    name: String,
    vehicle: Option<String>,
    duration_s: Option<f64>,
    start_station_m: f64,
    load_case: Option<LoadCase>,
    irregularity_seed: Option<u64>,
    irregularity_scale: Option<f64>,
    speed: SpeedProfile,
    route: Arc<Route>,
    clearance: ClearanceEnvelope,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    vehicle: Option<String>,
    #[serde(default)]
    duration_s: Option<f64>,
    start_station_m: f64,
    #[serde(default)]
    load_case: Option<String>,
    speed: SpeedFile,
    #[serde(default)]
    irregularity: Option<IrregularityFile>,
    #[serde(default)]
    clearance: Option<ClearanceFile>,
    route: RouteFile,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpeedFile {
    initial_kmh: f64,
    #[serde(default)]
    phases: Vec<PhaseFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PhaseFile {
    start_s: f64,
    target_kmh: f64,
    rate_m_per_s2: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct IrregularityFile {
    #[serde(default)]
    seed: Option<u64>,
    #[serde(default)]
    scale: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ClearanceFile {
    half_width_m: f64,
    #[serde(default)]
    points_m: Option<Vec<[f64; 3]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RouteFile {
    #[serde(default)]
    start_grade: f64,
    #[serde(default)]
    start_cant_rad: f64,
    #[serde(default)]
    min_radius_m: Option<f64>,
    #[serde(default)]
    max_grade: Option<f64>,
    #[serde(default)]
    max_cant_rad: Option<f64>,
    segments: Vec<SegmentFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
enum KindFile {
    Straight,
    Transition,
    Curve,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
enum TurnFile {
    Left,
    Right,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentFile {
    kind: KindFile,
    length_m: f64,
    #[serde(default)]
    radius_m: Option<f64>,
    #[serde(default)]
    turn: Option<TurnFile>,
    #[serde(default)]
    grade_end: Option<f64>,
    #[serde(default)]
    cant_end_rad: Option<f64>,
}

fn kmh(v: f64) -> f64 {
    v / 3.6
}

/// The 1-based line of `key` in the `index`-th (0-based) `header` table of an array of tables
/// (`"[[route.segments]]"`, `"[[speed.phases]]"`), or of that table's header when the key is
/// not written there.
fn array_table_line(text: &str, header: &str, index: usize, key: &str) -> usize {
    let mut count = 0usize;
    let mut header_line = 0usize;
    let mut inside = false;
    for (k, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.starts_with('[') {
            if inside {
                break;
            }
            if line.replace(' ', "") == header {
                if count == index {
                    inside = true;
                    header_line = k + 1;
                }
                count += 1;
            }
            continue;
        }
        if inside && line.contains('=') && line.split('=').next().map(str::trim) == Some(key) {
            return k + 1;
        }
    }
    header_line
}

/// The 1-based line on which top-level `key` (or `key` inside `[table]`) is assigned.
fn field_line(text: &str, table: Option<&str>, key: &str) -> usize {
    let mut current: Option<String> = None;
    for (k, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.starts_with('[') {
            current = Some(line.trim_matches(|c| c == '[' || c == ']').trim().to_owned());
            continue;
        }
        if current.as_deref() == table
            && line.contains('=')
            && line.split('=').next().map(str::trim) == Some(key)
        {
            return k + 1;
        }
    }
    0
}

fn scenario_error(line: usize, message: impl Into<String>) -> VehicleError {
    VehicleError::Scenario { line, message: message.into() }
}

impl Scenario {
    /// Parses and validates a scenario (module docs). Errors name the line (and the segment
    /// for route errors).
    pub fn from_toml_str(text: &str) -> Result<Scenario, VehicleError> {
        let file: ScenarioFile = toml::from_str(text)
            .map_err(|err| crate::params::parse_error("scenario", text, &err))?;
        let limits = {
            let mut limits = RouteLimits::default();
            if let Some(r) = file.route.min_radius_m {
                if !(r.is_finite() && r > 0.0) {
                    return Err(scenario_error(
                        field_line(text, Some("route"), "min_radius_m"),
                        format!("route.min_radius_m = {r}: must be positive and finite"),
                    ));
                }
                limits.max_curvature_per_m = 1.0 / r;
            }
            if let Some(g) = file.route.max_grade {
                limits.max_grade = g;
            }
            if let Some(c) = file.route.max_cant_rad {
                limits.max_cant_rad = c;
            }
            limits
        };
        let segments = file
            .route
            .segments
            .iter()
            .map(|s| SegmentSpec {
                kind: match s.kind {
                    KindFile::Straight => SegmentKind::Straight,
                    KindFile::Transition => SegmentKind::Transition,
                    KindFile::Curve => SegmentKind::Curve,
                },
                length_m: s.length_m,
                radius_m: s.radius_m,
                turn: s.turn.as_ref().map(|t| match t {
                    TurnFile::Left => Turn::Left,
                    TurnFile::Right => Turn::Right,
                }),
                grade_end: s.grade_end,
                cant_end_rad: s.cant_end_rad,
            })
            .collect();
        let spec = RouteSpec {
            segments,
            start_grade: file.route.start_grade,
            start_cant_rad: file.route.start_cant_rad,
            limits,
        };
        let route = Route::new(&spec).map_err(|err| match &err {
            TrackError::RouteSegment { segment, field, .. } => scenario_error(
                array_table_line(text, "[[route.segments]]", segment - 1, field),
                err.to_string(),
            ),
            TrackError::Route { field, .. } => {
                let line = match *field {
                    "segments" => field_line(text, None, "route")
                        .max(text.lines().position(|l| l.trim() == "[route]").map_or(0, |k| k + 1)),
                    other => field_line(text, Some("route"), other),
                };
                scenario_error(line, err.to_string())
            }
            _ => scenario_error(0, err.to_string()),
        })?;
        let phases = file
            .speed
            .phases
            .iter()
            .map(|p| SpeedPhase {
                start_s: p.start_s,
                target_m_per_s: kmh(p.target_kmh),
                rate_m_per_s2: p.rate_m_per_s2,
            })
            .collect();
        let speed = SpeedProfile::new(kmh(file.speed.initial_kmh), phases).map_err(|err| {
            // Name the file's own keys and units (km/h), not the profile's m/s.
            let err = match err {
                VehicleError::InvalidField { field, value, reason }
                    if field.ends_with("initial_m_per_s") || field.ends_with("target_m_per_s") =>
                {
                    let phase: Option<usize> =
                        field.split(['[', ']']).nth(1).and_then(|k| k.parse().ok());
                    let value = match phase {
                        Some(k) => file.speed.phases.get(k).map_or(value, |p| p.target_kmh),
                        None => file.speed.initial_kmh,
                    };
                    VehicleError::InvalidField {
                        field: field.replace("_m_per_s", "_kmh"),
                        value,
                        reason,
                    }
                }
                other => other,
            };
            let line = match &err {
                VehicleError::InvalidField { field, .. } => {
                    if field == "speed.initial_kmh" {
                        field_line(text, Some("speed"), "initial_kmh")
                    } else {
                        let index: usize = field
                            .split(['[', ']'])
                            .nth(1)
                            .and_then(|k| k.parse().ok())
                            .unwrap_or(0);
                        let key = field.rsplit('.').next().unwrap_or("");
                        array_table_line(text, "[[speed.phases]]", index, key)
                    }
                }
                _ => 0,
            };
            scenario_error(line, err.to_string())
        })?;
        let load_case = file
            .load_case
            .as_deref()
            .map(|name| {
                name.parse::<LoadCase>().map_err(|err| {
                    scenario_error(field_line(text, None, "load_case"), err.to_string())
                })
            })
            .transpose()?;
        if let Some(d) = file.duration_s
            && !(d.is_finite() && d > 0.0)
        {
            return Err(scenario_error(
                field_line(text, None, "duration_s"),
                format!("duration_s = {d}: must be positive and finite"),
            ));
        }
        let irregularity =
            file.irregularity.unwrap_or(IrregularityFile { seed: None, scale: None });
        if let Some(scale) = irregularity.scale
            && !(scale.is_finite() && scale >= 0.0)
        {
            return Err(scenario_error(
                field_line(text, Some("irregularity"), "scale"),
                format!("irregularity.scale = {scale}: must be non-negative and finite"),
            ));
        }
        let clearance = match file.clearance {
            None => ClearanceEnvelope::default_car_body(),
            Some(c) => {
                if !(c.half_width_m.is_finite() && c.half_width_m > 0.0) {
                    return Err(scenario_error(
                        field_line(text, Some("clearance"), "half_width_m"),
                        format!("clearance.half_width_m = {}: must be positive", c.half_width_m),
                    ));
                }
                let default = ClearanceEnvelope::default_car_body();
                let points_m = c.points_m.unwrap_or(default.points_m);
                if points_m.is_empty() || points_m.iter().flatten().any(|v| !v.is_finite()) {
                    return Err(scenario_error(
                        field_line(text, Some("clearance"), "points_m"),
                        "clearance.points_m: needs at least one point, all coordinates finite",
                    ));
                }
                ClearanceEnvelope { half_width_m: c.half_width_m, points_m }
            }
        };
        let scenario = Scenario {
            name: file.name.unwrap_or_else(|| "scenario".to_owned()),
            vehicle: file.vehicle,
            duration_s: file.duration_s,
            start_station_m: file.start_station_m,
            load_case,
            irregularity_seed: irregularity.seed,
            irregularity_scale: irregularity.scale,
            speed,
            route: Arc::new(route),
            clearance,
        };
        scenario
            .check_placement(file.duration_s)
            .map_err(|(key, message)| scenario_error(field_line(text, None, key), message))?;
        Ok(scenario)
    }

    /// One of the [`BUILTIN_SCENARIOS`] (`None` for an unknown name).
    pub fn builtin(name: &str) -> Option<Scenario> {
        BUILTIN_SCENARIOS.iter().find(|(n, _)| *n == name).map(|(_, text)| {
            Scenario::from_toml_str(text)
                .expect("invariant: the shipped scenarios are valid (tested)")
        })
    }

    /// A scenario in code: `route` at `speed`, starting at `start_station_m`, nothing else
    /// overridden, the default envelope.
    pub fn new(
        name: &str,
        route: Route,
        speed: SpeedProfile,
        start_station_m: f64,
        duration_s: Option<f64>,
    ) -> Result<Scenario, VehicleError> {
        let scenario = Scenario {
            name: name.to_owned(),
            vehicle: None,
            duration_s,
            start_station_m,
            load_case: None,
            irregularity_seed: None,
            irregularity_scale: None,
            speed,
            route: Arc::new(route),
            clearance: ClearanceEnvelope::default_car_body(),
        };
        scenario.check_placement(duration_s).map_err(|(key, message)| {
            VehicleError::InvalidField {
                field: key.to_owned(),
                value: f64::NAN,
                reason: if message.contains("start") {
                    "the car does not fit on the route behind its start"
                } else {
                    "the run leaves the route before it ends"
                },
            }
        })?;
        Ok(scenario)
    }

    /// Its short name (the file's `name`, or `"scenario"`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The vehicle description file as written in the scenario (relative to the scenario
    /// file); `None`: the caller's vehicle.
    pub fn vehicle_file(&self) -> Option<&str> {
        self.vehicle.as_deref()
    }

    /// Simulated duration including the transient, s (`None`: the vehicle's).
    pub fn duration_s(&self) -> Option<f64> {
        self.duration_s
    }

    /// Station of the frame origin (the car centre) at t = 0, m.
    pub fn start_station_m(&self) -> f64 {
        self.start_station_m
    }

    /// The load case the scenario imposes (`None`: the vehicle's).
    pub fn load_case(&self) -> Option<LoadCase> {
        self.load_case
    }

    /// The speed profile.
    pub fn speed(&self) -> &SpeedProfile {
        &self.speed
    }

    /// The route.
    pub fn route(&self) -> &Route {
        &self.route
    }

    /// The clearance envelope.
    pub fn clearance(&self) -> &ClearanceEnvelope {
        &self.clearance
    }

    /// The same scenario run for `duration_s` (s, transient included). Errors when the run
    /// would leave the route.
    pub fn with_duration_s(mut self, duration_s: f64) -> Result<Scenario, VehicleError> {
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(VehicleError::InvalidField {
                field: "duration_s".to_owned(),
                value: duration_s,
                reason: "must be positive and finite",
            });
        }
        self.duration_s = Some(duration_s);
        self.check_placement(Some(duration_s)).map_err(|_| VehicleError::InvalidField {
            field: "duration_s".to_owned(),
            value: duration_s,
            reason: "the run leaves the route before it ends",
        })?;
        Ok(self)
    }

    /// The same scenario at the constant speed `speed_m_per_s` (m/s; its speed phases
    /// dropped). Errors when the speed is not positive and finite, or when the run would leave
    /// the route.
    pub fn with_constant_speed(mut self, speed_m_per_s: f64) -> Result<Scenario, VehicleError> {
        self.speed = SpeedProfile::constant(speed_m_per_s)?;
        self.check_placement(self.duration_s).map_err(|_| VehicleError::InvalidField {
            field: "speed".to_owned(),
            value: speed_m_per_s,
            reason: "at this speed the run leaves the route before it ends",
        })?;
        Ok(self)
    }

    /// The same scenario with load case `case`.
    pub fn with_load_case(mut self, case: LoadCase) -> Scenario {
        self.load_case = Some(case);
        self
    }

    /// The same scenario with irregularity seed `seed`.
    pub fn with_irregularity_seed(mut self, seed: u64) -> Scenario {
        self.irregularity_seed = Some(seed);
        self
    }

    /// The same scenario with the irregularity PSD scales multiplied by `scale` (≥ 0; 0: the
    /// design geometry alone).
    pub fn with_irregularity_scale(mut self, scale: f64) -> Result<Scenario, VehicleError> {
        if !(scale.is_finite() && scale >= 0.0) {
            return Err(VehicleError::InvalidField {
                field: "irregularity.scale".to_owned(),
                value: scale,
                reason: "must be non-negative and finite",
            });
        }
        self.irregularity_scale = Some(scale);
        Ok(self)
    }

    /// The same scenario on the mirror image of its route (left and right swapped, cant
    /// negated; [`monorail_track::RouteSpec::mirrored`]).
    pub fn mirrored(mut self) -> Result<Scenario, VehicleError> {
        let route = Route::new(&self.route.spec().mirrored()).map_err(VehicleError::from)?;
        self.route = Arc::new(route);
        Ok(self)
    }

    /// The vehicle stays on the route: start ≥ margin, end ≤ length − margin (with the given
    /// duration; re-checked with the vehicle's in [`Scenario::description`]).
    fn check_placement(&self, duration_s: Option<f64>) -> Result<(), (&'static str, String)> {
        let s0 = self.start_station_m;
        if !(s0.is_finite() && s0 >= ROUTE_END_MARGIN_M) {
            return Err((
                "start_station_m",
                format!(
                    "start_station_m = {s0}: the car needs {ROUTE_END_MARGIN_M} m of route behind \
                     its start"
                ),
            ));
        }
        if let Some(d) = duration_s {
            let end = s0 + self.speed.at(d).2;
            let limit = self.route.length_m() - ROUTE_END_MARGIN_M;
            if end > limit {
                return Err((
                    "duration_s",
                    format!(
                        "duration_s = {d}: the car reaches station {end:.1} m, beyond the route's \
                         {:.1} m less {ROUTE_END_MARGIN_M} m",
                        self.route.length_m()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The description of the run: `base` with this scenario's overrides (duration, load case,
    /// seed, irregularity scale) and its initial speed as the run speed.
    pub fn description(
        &self,
        base: &VehicleDescription,
    ) -> Result<VehicleDescription, VehicleError> {
        let mut d = base.clone();
        if let Some(t) = self.duration_s {
            d.run.duration_s = t;
        }
        if let Some(case) = self.load_case {
            d.vehicle.payload.load_case = case;
        }
        if let Some(seed) = self.irregularity_seed {
            d.irregularity.seed = seed;
        }
        if let Some(scale) = self.irregularity_scale {
            d.irregularity.running_psd_scale *= scale;
            d.irregularity.wall_psd_scale *= scale;
        }
        d.run.speed_m_per_s = self.speed.initial_m_per_s();
        self.check_placement(Some(d.run.duration_s)).map_err(|(key, _)| {
            VehicleError::InvalidField {
                field: key.to_owned(),
                value: d.run.duration_s,
                reason: "the run leaves the route before it ends",
            }
        })?;
        d.validate()?;
        Ok(d)
    }

    /// True when the run is straight-track running: a straight, level, uncanted route at
    /// constant speed.
    pub fn is_straight_track(&self) -> bool {
        self.route.is_straight_level() && self.speed.is_constant()
    }

    /// The vehicle of `base` on this scenario (see [`Scenario::description`]). A straight
    /// route at constant speed builds the straight-track model ([`VehicleModel::new`]).
    pub fn model(&self, base: &VehicleDescription) -> Result<VehicleModel, VehicleError> {
        let description = self.description(base)?;
        if self.is_straight_track() {
            return VehicleModel::new(&description);
        }
        self.frame_model(&description)
    }

    /// The vehicle of `base` on the route's moving frame, whatever the route (also a straight
    /// one: for checks of the frame path against the straight-track path).
    pub fn model_on_route(&self, base: &VehicleDescription) -> Result<VehicleModel, VehicleError> {
        self.frame_model(&self.description(base)?)
    }

    fn frame_model(&self, description: &VehicleDescription) -> Result<VehicleModel, VehicleError> {
        let frame = FrameMotion::new(self.route.clone(), self.start_station_m, self.speed.clone());
        let mut model = VehicleModel::on_route(description, frame)?;
        model.set_clearance_envelope(self.clearance.clone());
        Ok(model)
    }

    /// Builds and runs the scenario on the vehicle of `base`.
    pub fn run(&self, base: &VehicleDescription) -> Result<RunOutput, VehicleError> {
        self.model(base)?.run()
    }
}
