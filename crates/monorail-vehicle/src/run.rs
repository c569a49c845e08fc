//! Running a case: constant speed on straight track from static equilibrium, with a transient
//! that is simulated but not recorded and fixed-rate output as a struct of arrays.
//!
//! Recording costs no extra right-hand side: the accelerations (from the state derivative) and
//! the tyre quantities ([`crate::TyreContact::last_sample`]) are captured from the
//! integrator's own evaluation at the output state (RK4's first stage of the next step), and
//! the gearbox-set and air-spring forces follow from the state by their translational laws.
//!
//! # Accelerations
//! Two readings per sensor point P (car-body floor; r from the car-body centre of gravity):
//! - `lateral_m_per_s2`, `vertical_m_per_s2`: what an accelerometer fixed to the floor reads —
//!   the specific force a_P − g in **car-body axes**, minus its static value. This is the input
//!   of the Sperling index (GB/T 5599 measures with floor accelerometers). On a pendulum car
//!   it differs markedly from the kinematic acceleration: a body swinging like a pendulum feels
//!   the tilt of gravity as well as its sway.
//! - `kinematic_lateral_m_per_s2`, `kinematic_vertical_m_per_s2`: a_P in **track axes**
//!   (a_P = a + α × r + ω × (ω × r)), without gravity.

use nalgebra::{UnitQuaternion, Vector3};

use crate::contact::TyreSample;
use std::sync::Arc;

use crate::equilibrium::Equilibrium;
use crate::error::VehicleError;
use crate::frame::{FrameMotion, LocalTrack, VehicleElement};
use crate::model::{Capture, ComponentInfo, TranslationalSpring, VehicleModel, VehicleSystem};
use crate::model::{StopInfo, WheelKind};
use crate::params::{IntegratorChoice, LoadCase, VehicleDescription};
use monorail_dynamics::{
    BodyId, DynamicsError, IntegrateConfig, MultibodySystem, OdeSystem, Rk4, Rk4Config, Sink,
    integrate,
};

/// Names of the three sensor points, in output order.
pub const SENSOR_NAMES: [&str; 3] = ["front", "centre", "rear"];

/// Accelerations at one car-body floor point (see the module docs for the two readings).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SensorSeries {
    /// `"front"`, `"centre"` or `"rear"`.
    pub name: &'static str,
    /// Floor accelerometer, lateral (car-body y), static value removed, m/s².
    pub lateral_m_per_s2: Vec<f64>,
    /// Floor accelerometer, vertical (car-body z), static value removed, m/s².
    pub vertical_m_per_s2: Vec<f64>,
    /// Kinematic acceleration along track y, m/s².
    pub kinematic_lateral_m_per_s2: Vec<f64>,
    /// Kinematic acceleration along track z, m/s².
    pub kinematic_vertical_m_per_s2: Vec<f64>,
}

/// One tyre's record: what wear (Eqs. 25–26) and noise (Eqs. 28–32) need.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TyreSeries {
    /// The tyre's name (see [`crate::TyreInfo`]).
    pub name: String,
    /// Unloaded radius R, m.
    pub radius_m: f64,
    /// Tread width H, m.
    pub width_m: f64,
    /// Its kind.
    pub kind: WheelKind,
    /// Rated radial load, N (from the description).
    pub rated_load_n: f64,
    /// Largest admissible deflection, m (from the description).
    pub max_deflection_m: f64,
    /// Radial force at static equilibrium, N.
    pub static_radial_force_n: f64,
    /// Radial deflection δ, m (≤ 0 out of contact).
    pub deflection_m: Vec<f64>,
    /// Radial force F_r (Eq. 8), N.
    pub radial_force_n: Vec<f64>,
    /// Rolling-direction force F_x (Eq. 9), N.
    pub rolling_force_n: Vec<f64>,
    /// Axial force F_y (Eq. 14; vertical for guide and stable wheels), N.
    pub axial_force_n: Vec<f64>,
    /// Longitudinal slip s_x.
    pub sx: Vec<f64>,
    /// Sideslip s_y = tan α.
    pub sy: Vec<f64>,
}

/// An elastic component's resultant force (ground axes): on the gearbox from its two bushings,
/// or on the bolster from an air spring.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ComponentSeries {
    /// The component's name.
    pub name: String,
    /// The force at static equilibrium, N (subtract for the dynamic part, docs/method.md §4.3).
    pub static_force_n: [f64; 3],
    /// Force along x, N.
    pub force_x_n: Vec<f64>,
    /// Force along y, N.
    pub force_y_n: Vec<f64>,
    /// Force along z, N.
    pub force_z_n: Vec<f64>,
}

/// A travel stop's record: the travel of its closing side along the closing direction from the
/// nominal pose (the stop is touched where it exceeds the gap). For an air spring's bump stop
/// the travel is the spring's compression from the levelled height, for its rebound stop the
/// extension.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StopSeries {
    /// The stop's name (see [`crate::StopInfo`]).
    pub name: String,
    /// Free travel before contact, m.
    pub gap_m: f64,
    /// Contact stiffness, N/m.
    pub stiffness_n_per_m: f64,
    /// Travel at static equilibrium, m.
    pub static_travel_m: f64,
    /// Travel along the closing direction, m.
    pub travel_m: Vec<f64>,
}

/// A body's displacement from its equilibrium pose (track axes).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BodySeries {
    /// The body's name.
    pub name: String,
    /// Displacement along x, m.
    pub x_m: Vec<f64>,
    /// Displacement along y, m.
    pub y_m: Vec<f64>,
    /// Displacement along z, m.
    pub z_m: Vec<f64>,
    /// Rotation about x (roll), rad (rotation vector of the rotation from equilibrium).
    pub roll_rad: Vec<f64>,
    /// Rotation about y (pitch), rad.
    pub pitch_rad: Vec<f64>,
    /// Rotation about z (yaw), rad.
    pub yaw_rad: Vec<f64>,
}

/// The curving record of a run on a route: where the frame is and how the car body sits in
/// the track (docs/vehicle.md, "Curves").
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CurvingSeries {
    /// Reference station s₀ of the frame origin, m.
    pub station_m: Vec<f64>,
    /// Horizontal speed ṡ₀, m/s.
    pub speed_m_per_s: Vec<f64>,
    /// Curvature κ(s₀), 1/m (+ left).
    pub curvature_per_m: Vec<f64>,
    /// Cant φ(s₀), rad.
    pub cant_rad: Vec<f64>,
    /// Grade g(s₀).
    pub grade: Vec<f64>,
    /// Car-body roll about the frame's x axis, rad (rotation-matrix roll).
    pub car_body_roll_rad: Vec<f64>,
    /// Swing of the car body relative to the track cross-section, rad (roll + cant; negative
    /// outward on a left curve).
    pub swing_rad: Vec<f64>,
    /// Uncompensated lateral acceleration in the track plane v²κ cos φ − g sin φ, m/s².
    pub uncompensated_lateral_m_per_s2: Vec<f64>,
    /// Smallest lateral margin of the envelope points to the clearance envelope, m (< 0:
    /// outside).
    pub clearance_margin_m: Vec<f64>,
    /// Total motor force at the driving wheels' treads, N (+ driving, − braking; docs/method.md
    /// §1.7).
    pub motor_force_n: Vec<f64>,
    /// Lag of the car body's centre of gravity behind its place in the moving frame, m
    /// (+ ahead).
    pub car_body_lag_m: Vec<f64>,
    /// Half-width of the clearance envelope, m.
    pub envelope_half_width_m: f64,
    /// The car-body points checked against it, vehicle coordinates at the nominal pose, m.
    pub envelope_points_m: Vec<[f64; 3]>,
}

/// The clearance envelope: car-body points (vehicle coordinates at the nominal pose) that
/// must stay within `half_width_m` of the track centreline, laterally in the cross-section.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceEnvelope {
    /// Lateral half-width of the envelope from the centreline, m.
    pub half_width_m: f64,
    /// Car-body points checked, m.
    pub points_m: Vec<[f64; 3]>,
}

impl ClearanceEnvelope {
    /// The default: the eight corners of a 15 × 2.5 m car body at floor and roof level
    /// (z = −3.65 m, −0.95 m), and the two mid-length bottom edges, within 2.0 m.
    pub fn default_car_body() -> ClearanceEnvelope {
        let mut points_m = Vec::new();
        for x in [7.5, -7.5] {
            for y in [1.25, -1.25] {
                for z in [-3.65, -0.95] {
                    points_m.push([x, y, z]);
                }
            }
        }
        points_m.push([0.0, 1.25, -3.65]);
        points_m.push([0.0, -1.25, -3.65]);
        ClearanceEnvelope { half_width_m: 2.0, points_m }
    }
}

/// Work counters of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunStats {
    /// Integration steps.
    pub steps: u64,
    /// Right-hand-side evaluations of the integrator.
    pub rhs_evals: u64,
    /// Output instants recorded.
    pub samples: usize,
}

/// The record of one run (struct of arrays; every series has one value per sample time).
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// Output rate, Hz.
    pub output_rate_hz: f64,
    /// Sample times, s (from the end of the transient).
    pub time_s: Vec<f64>,
    /// The three floor sensors: front, centre, rear.
    pub sensors: Vec<SensorSeries>,
    /// The 24 tyres, in [`VehicleModel::tyres`] order.
    pub tyres: Vec<TyreSeries>,
    /// The 4 gearbox bushing sets (Eq. 36's elastic components).
    pub gearbox_sets: Vec<ComponentSeries>,
    /// The 4 air springs.
    pub air_springs: Vec<ComponentSeries>,
    /// The 12 travel stops, in [`VehicleModel::stops`] order.
    pub stops: Vec<StopSeries>,
    /// The 11 bodies, in [`VehicleModel::bodies`] order.
    pub bodies: Vec<BodySeries>,
    /// On a route: the curving record (`None` on straight track).
    pub curving: Option<CurvingSeries>,
    /// The load case the run carried.
    pub load_case: LoadCase,
    /// The static equilibrium the run started from.
    pub equilibrium: Equilibrium,
    /// Work counters.
    pub stats: RunStats,
}

impl RunOutput {
    /// Empties every series, keeping names, static values, parameters and capacity.
    pub fn clear_series(&mut self) {
        self.time_s.clear();
        for s in &mut self.sensors {
            s.lateral_m_per_s2.clear();
            s.vertical_m_per_s2.clear();
            s.kinematic_lateral_m_per_s2.clear();
            s.kinematic_vertical_m_per_s2.clear();
        }
        for t in &mut self.tyres {
            for series in [
                &mut t.deflection_m,
                &mut t.radial_force_n,
                &mut t.rolling_force_n,
                &mut t.axial_force_n,
                &mut t.sx,
                &mut t.sy,
            ] {
                series.clear();
            }
        }
        for c in self.gearbox_sets.iter_mut().chain(&mut self.air_springs) {
            c.force_x_n.clear();
            c.force_y_n.clear();
            c.force_z_n.clear();
        }
        for stop in &mut self.stops {
            stop.travel_m.clear();
        }
        for b in &mut self.bodies {
            for series in [
                &mut b.x_m,
                &mut b.y_m,
                &mut b.z_m,
                &mut b.roll_rad,
                &mut b.pitch_rad,
                &mut b.yaw_rad,
            ] {
                series.clear();
            }
        }
        if let Some(c) = &mut self.curving {
            for series in [
                &mut c.station_m,
                &mut c.speed_m_per_s,
                &mut c.curvature_per_m,
                &mut c.cant_rad,
                &mut c.grade,
                &mut c.car_body_roll_rad,
                &mut c.swing_rad,
                &mut c.uncompensated_lateral_m_per_s2,
                &mut c.clearance_margin_m,
                &mut c.motor_force_n,
                &mut c.car_body_lag_m,
            ] {
                series.clear();
            }
        }
    }

    /// Heap memory held by the series, bytes.
    pub fn heap_bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        let mut n = self.time_s.capacity();
        for s in &self.sensors {
            n += s.lateral_m_per_s2.capacity()
                + s.vertical_m_per_s2.capacity()
                + s.kinematic_lateral_m_per_s2.capacity()
                + s.kinematic_vertical_m_per_s2.capacity();
        }
        for t in &self.tyres {
            n += t.deflection_m.capacity()
                + t.radial_force_n.capacity()
                + t.rolling_force_n.capacity()
                + t.axial_force_n.capacity()
                + t.sx.capacity()
                + t.sy.capacity();
        }
        for c in self.gearbox_sets.iter().chain(&self.air_springs) {
            n += c.force_x_n.capacity() + c.force_y_n.capacity() + c.force_z_n.capacity();
        }
        for stop in &self.stops {
            n += stop.travel_m.capacity();
        }
        for b in &self.bodies {
            n += b.x_m.capacity()
                + b.y_m.capacity()
                + b.z_m.capacity()
                + b.roll_rad.capacity()
                + b.pitch_rad.capacity()
                + b.yaw_rad.capacity();
        }
        n * f + self.equilibrium.state.capacity() * f
    }
}

/// Runs the case of `description`: builds the model and guideway, settles it and simulates.
pub fn run_case(description: &VehicleDescription) -> Result<RunOutput, VehicleError> {
    VehicleModel::new(description)?.run()
}

impl VehicleModel {
    /// Solves the static equilibrium and, for the load-proportional cornering stiffness,
    /// rebuilds the tyres with their static loads as nominal loads (which leaves the
    /// equilibrium unchanged: slips are zero there); with `run.linear_tyres`, then replaces
    /// every contact by its linearisation there (`linear_tyre.rs`).
    pub fn settle(&mut self) -> Result<Equilibrium, VehicleError> {
        let equilibrium = self.equilibrium()?;
        if self.description.run.cornering_stiffness
            == crate::CorneringStiffnessChoice::LoadProportional
        {
            let loads: Vec<f64> = (0..self.tyres.len())
                .map(|k| self.tyre_state(k, 0.0, &equilibrium.state).forces.radial_force_n)
                .collect();
            let mut rebuilt = self.with_nominal_loads(&loads)?;
            rebuilt.system.set_reference(&equilibrium.state);
            *self = rebuilt;
        }
        if self.description.run.linear_tyres {
            self.install_linear_tyres(&equilibrium.state)?;
        }
        Ok(equilibrium)
    }

    /// Runs the description's case from static equilibrium (see [`VehicleModel::settle`]).
    pub fn run(&mut self) -> Result<RunOutput, VehicleError> {
        let equilibrium = self.settle()?;
        let y0 = equilibrium.state.clone();
        let run = &self.description.run;
        let (duration_s, transient_s) = (run.duration_s, run.transient_s);
        self.simulate(&equilibrium, &y0, duration_s, transient_s)
    }

    /// Integrates from state `y0` at t = 0 to `duration_s`, recording from `transient_s` on;
    /// `equilibrium` is the reference for displacements and static values.
    pub fn simulate(
        &mut self,
        equilibrium: &Equilibrium,
        y0: &[f64],
        duration_s: f64,
        transient_s: f64,
    ) -> Result<RunOutput, VehicleError> {
        self.simulate_with(equilibrium, y0, duration_s, transient_s, None)
    }

    /// Runs the description's case as [`VehicleModel::run`] does, but hands the record to
    /// `on_chunk` as it is produced, in consecutive chunks of `chunk_samples` samples (the
    /// last one shorter) that are then dropped: the run keeps at most one chunk. Each chunk is
    /// a [`RunOutput`] whose series hold that stretch of the record (its `stats` count the
    /// samples before it). The returned output has empty series and the run's work counters.
    pub fn run_chunked(
        &mut self,
        chunk_samples: usize,
        on_chunk: &mut dyn FnMut(&RunOutput),
    ) -> Result<RunOutput, VehicleError> {
        let equilibrium = self.settle()?;
        let y0 = equilibrium.state.clone();
        let run = &self.description.run;
        let (duration_s, transient_s) = (run.duration_s, run.transient_s);
        self.simulate_chunked(&equilibrium, &y0, duration_s, transient_s, chunk_samples, on_chunk)
    }

    /// [`VehicleModel::simulate`] with the record handed to `on_chunk` in chunks of
    /// `chunk_samples` samples (at least 1) instead of kept (see [`VehicleModel::run_chunked`]).
    pub fn simulate_chunked(
        &mut self,
        equilibrium: &Equilibrium,
        y0: &[f64],
        duration_s: f64,
        transient_s: f64,
        chunk_samples: usize,
        on_chunk: &mut dyn FnMut(&RunOutput),
    ) -> Result<RunOutput, VehicleError> {
        let chunking = Chunking {
            chunk_samples: chunk_samples.max(1),
            on_chunk,
            equilibrium: equilibrium.clone(),
            samples_before: 0,
        };
        self.simulate_with(equilibrium, y0, duration_s, transient_s, Some(chunking))
    }

    fn simulate_with(
        &mut self,
        equilibrium: &Equilibrium,
        y0: &[f64],
        duration_s: f64,
        transient_s: f64,
        chunking: Option<Chunking<'_>>,
    ) -> Result<RunOutput, VehicleError> {
        let run = self.description.run.clone();
        let chunk_samples = chunking.as_ref().map(|c| c.chunk_samples);
        let mut recorder = Recorder::new(
            self,
            equilibrium,
            duration_s,
            transient_s,
            run.output_rate_hz,
            chunk_samples,
        );
        recorder.chunking = chunking;
        let n_states = self.system.n_states();
        self.system.capture = Capture {
            armed: false,
            captured: false,
            time_s: 0.0,
            state: vec![0.0; n_states],
            derivative: vec![0.0; n_states],
            tyres: vec![TyreSample::default(); self.tyres.len()],
        };
        let config = IntegrateConfig {
            t_start_s: 0.0,
            t_end_s: duration_s,
            output_interval_s: 1.0 / run.output_rate_hz,
            wall_clock_budget: None,
            max_steps: None,
        };
        let report = match run.integrator {
            IntegratorChoice::Rk4 => {
                let n = self.system.n_states();
                let mut rk4 = Rk4::new(n, &Rk4Config { step_s: run.step_s })?;
                integrate(&mut self.system, &mut rk4, y0, &config, &mut recorder)
            }
        };
        let report = report.map_err(diverged);
        recorder.resolve_pending(&mut self.system);
        self.system.capture = Capture::default();
        let report = report?;
        recorder.flush();
        let samples = recorder.samples_before() + recorder.time_s.len();
        Ok(recorder.finish(
            equilibrium.clone(),
            RunStats { steps: report.stats.steps, rhs_evals: report.stats.rhs_evals, samples },
        ))
    }
}

/// Maps the integration driver's divergence errors to [`VehicleError::Diverged`].
fn diverged(err: DynamicsError) -> VehicleError {
    match err {
        DynamicsError::StateLimitExceeded { time_s, quantity, value, limit } => {
            VehicleError::Diverged {
                time_s,
                cause: format!("{quantity} = {value:.6} beyond the limit {limit}"),
            }
        }
        DynamicsError::NonFiniteState { time_s, state_idx } => VehicleError::Diverged {
            time_s,
            cause: format!("the state became non-finite (state index {state_idx})"),
        },
        other => VehicleError::Dynamics(other),
    }
}

/// Static and geometric data the recorder needs at every output instant.
///
/// Per output instant the recorder stores what follows from the state alone (body poses, the
/// gearbox-set and air-spring forces by their translational laws) and arms the system's
/// output capture; the accelerations and tyre samples come from the next right-hand side at
/// that exact state — for RK4 the first stage of the following step — or, if the integrator
/// never evaluates it, from one explicit evaluation before the next instant is recorded.
struct Recorder<'a> {
    transient_s: f64,
    car_body: BodyId,
    car_state_offset: usize,
    gravity: Vector3<f64>,
    sensors_body_m: [Vector3<f64>; 3],
    static_reading_body: Vector3<f64>,
    body_ids: Vec<BodyId>,
    body_reference: Vec<(Vector3<f64>, UnitQuaternion<f64>)>,
    gearbox_springs: Vec<Vec<TranslationalSpring>>,
    air_spring_springs: Vec<Vec<TranslationalSpring>>,
    stop_infos: Vec<StopInfo>,
    stops: Vec<StopSeries>,
    load_case: LoadCase,
    pending: bool,
    scratch_derivative: Vec<f64>,
    time_s: Vec<f64>,
    sensors: Vec<SensorSeries>,
    tyres: Vec<TyreSeries>,
    gearbox_sets: Vec<ComponentSeries>,
    air_springs: Vec<ComponentSeries>,
    bodies: Vec<BodySeries>,
    output_rate_hz: f64,
    curving: Option<CurvingRecorder>,
    /// Set when the record is handed out in chunks instead of kept.
    chunking: Option<Chunking<'a>>,
}

/// Where a chunked run's record goes.
struct Chunking<'a> {
    chunk_samples: usize,
    on_chunk: &'a mut dyn FnMut(&RunOutput),
    /// The run's equilibrium, lent to each chunk.
    equilibrium: Equilibrium,
    /// Samples handed out so far.
    samples_before: usize,
}

/// What the recorder needs on a route.
struct CurvingRecorder {
    frame: Arc<FrameMotion>,
    /// State index of the motor force (`None` without a speed controller).
    motor_force_index: Option<usize>,
    /// The car body's nominal longitudinal position in the frame, m.
    nominal_x_m: f64,
    /// Envelope points relative to the car-body centre of gravity, body axes.
    points_body_m: Vec<Vector3<f64>>,
    series: CurvingSeries,
}

fn component_force(
    springs: &[TranslationalSpring],
    mbs: &MultibodySystem<VehicleElement>,
    y: &[f64],
) -> Vector3<f64> {
    springs.iter().map(|s| s.force_n(mbs, y)).sum()
}

impl<'a> Recorder<'a> {
    /// A recorder for the run; `chunk_samples`: the record is handed out in chunks of that many
    /// samples (the series are sized for one chunk).
    fn new(
        model: &VehicleModel,
        equilibrium: &Equilibrium,
        duration_s: f64,
        transient_s: f64,
        output_rate_hz: f64,
        chunk_samples: Option<usize>,
    ) -> Recorder<'a> {
        let mbs = model.system.multibody();
        let y_eq = &equilibrium.state;
        let whole =
            ((duration_s - transient_s) * output_rate_hz * (1.0 + 1e-9)).floor() as usize + 1;
        let capacity = chunk_samples.map_or(whole, |c| c.min(whole));
        let series = || Vec::with_capacity(capacity);
        let gravity = mbs.gravity_m_per_s2();
        let (_, q_eq) = mbs.body_pose(y_eq, model.car_body);
        let component = |info: &ComponentInfo| {
            let force = component_force(&info.springs, mbs, y_eq);
            ComponentSeries {
                name: info.name.clone(),
                static_force_n: [force.x, force.y, force.z],
                force_x_n: series(),
                force_y_n: series(),
                force_z_n: series(),
            }
        };
        let gearbox_sets = model.gearbox_sets.iter().map(component).collect();
        let air_springs = model.air_springs.iter().map(component).collect();
        let tyres = model
            .tyres
            .iter()
            .enumerate()
            .map(|(k, info)| TyreSeries {
                name: info.name.clone(),
                radius_m: info.radius_m,
                width_m: info.width_m,
                kind: info.kind,
                rated_load_n: info.rated_load_n,
                max_deflection_m: info.max_deflection_m,
                static_radial_force_n: model.tyre_state(k, 0.0, y_eq).forces.radial_force_n,
                deflection_m: series(),
                radial_force_n: series(),
                rolling_force_n: series(),
                axial_force_n: series(),
                sx: series(),
                sy: series(),
            })
            .collect();
        let bodies = model
            .bodies
            .iter()
            .map(|b| BodySeries {
                name: b.name.clone(),
                x_m: series(),
                y_m: series(),
                z_m: series(),
                roll_rad: series(),
                pitch_rad: series(),
                yaw_rad: series(),
            })
            .collect();
        let stops = model
            .stops
            .iter()
            .map(|info| StopSeries {
                name: info.name.clone(),
                gap_m: info.gap_m,
                stiffness_n_per_m: info.stiffness_n_per_m,
                static_travel_m: info.travel_m(mbs, y_eq),
                travel_m: series(),
            })
            .collect();
        let sensors = SENSOR_NAMES
            .iter()
            .map(|name| SensorSeries {
                name,
                lateral_m_per_s2: series(),
                vertical_m_per_s2: series(),
                kinematic_lateral_m_per_s2: series(),
                kinematic_vertical_m_per_s2: series(),
            })
            .collect();
        Recorder {
            transient_s,
            car_body: model.car_body,
            car_state_offset: mbs
                .body_state_offset(model.car_body)
                .expect("invariant: the car body is a free body"),
            gravity,
            sensors_body_m: model.sensors_body_m,
            static_reading_body: q_eq.inverse() * (-gravity),
            body_ids: model.bodies.iter().map(|b| b.id).collect(),
            body_reference: model.bodies.iter().map(|b| mbs.body_pose(y_eq, b.id)).collect(),
            gearbox_springs: model.gearbox_sets.iter().map(|c| c.springs.clone()).collect(),
            air_spring_springs: model.air_springs.iter().map(|c| c.springs.clone()).collect(),
            stop_infos: model.stops.clone(),
            stops,
            load_case: model.description.vehicle.payload.load_case,
            pending: false,
            scratch_derivative: vec![0.0; mbs.n_states()],
            time_s: series(),
            sensors,
            tyres,
            gearbox_sets,
            air_springs,
            bodies,
            output_rate_hz,
            chunking: None,
            curving: model.frame.as_ref().map(|frame| {
                let envelope = &model.clearance;
                let cg = mbs.body_pose(&mbs.initial_state(), model.car_body).0;
                CurvingRecorder {
                    frame: frame.clone(),
                    motor_force_index: mbs.user_elements().iter().find_map(|e| match e {
                        VehicleElement::Drive(d) => Some(mbs.extra_state_offset() + d.states().0),
                        _ => None,
                    }),
                    nominal_x_m: cg.x,
                    points_body_m: envelope
                        .points_m
                        .iter()
                        .map(|p| Vector3::from(*p) - cg)
                        .collect(),
                    series: CurvingSeries {
                        station_m: series(),
                        speed_m_per_s: series(),
                        curvature_per_m: series(),
                        cant_rad: series(),
                        grade: series(),
                        car_body_roll_rad: series(),
                        swing_rad: series(),
                        uncompensated_lateral_m_per_s2: series(),
                        clearance_margin_m: series(),
                        motor_force_n: series(),
                        car_body_lag_m: series(),
                        envelope_half_width_m: envelope.half_width_m,
                        envelope_points_m: envelope.points_m.clone(),
                    },
                }
            }),
        }
    }

    /// Completes the armed output instant: its accelerations and tyre samples.
    fn resolve_pending(&mut self, sys: &mut VehicleSystem) {
        if !self.pending {
            return;
        }
        if !sys.capture.captured {
            // The integrator did not evaluate that state: do it once here.
            let time_s = sys.capture.time_s;
            let state = std::mem::take(&mut sys.capture.state);
            sys.mbs.rhs(time_s, &state, &mut self.scratch_derivative);
            sys.capture.derivative.copy_from_slice(&self.scratch_derivative);
            for (sample, contact) in sys.capture.tyres.iter_mut().zip(sys.mbs.user_elements()) {
                let contact = contact.tyre();
                *sample = contact.last_sample();
            }
            sys.capture.state = state;
        }
        let mbs = sys.multibody();
        let capture = &sys.capture;
        let (_, orientation) = mbs.body_pose(&capture.state, self.car_body);
        let (_, omega_body) = mbs.body_velocity(&capture.state, self.car_body);
        let o = self.car_state_offset;
        let d = &capture.derivative;
        let acceleration = Vector3::new(d[o + 7], d[o + 8], d[o + 9]);
        let alpha_body = Vector3::new(d[o + 10], d[o + 11], d[o + 12]);
        let rotation = orientation.to_rotation_matrix().into_inner();
        let alpha = rotation * alpha_body;
        let omega = rotation * omega_body;
        // On a route the derivative is the acceleration relative to the moving frame; the
        // floor accelerometer reads the absolute one (frame.rs: transport, Euler, centrifugal
        // and Coriolis terms at the sensor point).
        let transport = self.curving.as_ref().map(|c| {
            let f = c.frame.state(capture.time_s);
            let (p, _) = mbs.body_pose(&capture.state, self.car_body);
            let (v, _) = mbs.body_velocity(&capture.state, self.car_body);
            (f, p, v)
        });
        for (k, sensor) in self.sensors.iter_mut().enumerate() {
            let r = rotation * self.sensors_body_m[k];
            let mut a_point = acceleration + alpha.cross(&r) + omega.cross(&omega.cross(&r));
            if let Some((f, p, v)) = &transport {
                let (w, w_dot) = (f.yaw_rate_rad_per_s, f.yaw_acceleration_rad_per_s2);
                let (rp, vp) = (p + r, v + omega.cross(&r));
                a_point += Vector3::from(f.origin_acceleration_m_per_s2)
                    + Vector3::new(
                        -w_dot * rp.y - w * w * rp.x - 2.0 * w * vp.y,
                        w_dot * rp.x - w * w * rp.y + 2.0 * w * vp.x,
                        0.0,
                    );
            }
            let reading = rotation.tr_mul(&(a_point - self.gravity)) - self.static_reading_body;
            sensor.lateral_m_per_s2.push(reading.y);
            sensor.vertical_m_per_s2.push(reading.z);
            sensor.kinematic_lateral_m_per_s2.push(a_point.y);
            sensor.kinematic_vertical_m_per_s2.push(a_point.z);
        }
        for (series, sample) in self.tyres.iter_mut().zip(&capture.tyres) {
            series.deflection_m.push(sample.deflection_m);
            series.radial_force_n.push(sample.radial_force_n);
            series.rolling_force_n.push(sample.rolling_force_n);
            series.axial_force_n.push(sample.axial_force_n);
            series.sx.push(sample.sx);
            series.sy.push(sample.sy);
        }
        self.pending = false;
        sys.capture.armed = false;
        sys.capture.captured = false;
    }

    /// Samples handed out in chunks so far.
    fn samples_before(&self) -> usize {
        self.chunking.as_ref().map_or(0, |c| c.samples_before)
    }

    /// On a chunked run, hands the samples recorded since the last chunk to its consumer and
    /// empties the series (every instant recorded is complete: call after
    /// [`Recorder::resolve_pending`]).
    fn flush(&mut self) {
        let Some(chunking) = self.chunking.as_mut() else {
            return;
        };
        if self.time_s.is_empty() {
            return;
        }
        let samples_before = chunking.samples_before;
        let n = self.time_s.len();
        let mut chunk = RunOutput {
            output_rate_hz: self.output_rate_hz,
            time_s: std::mem::take(&mut self.time_s),
            sensors: std::mem::take(&mut self.sensors),
            tyres: std::mem::take(&mut self.tyres),
            gearbox_sets: std::mem::take(&mut self.gearbox_sets),
            air_springs: std::mem::take(&mut self.air_springs),
            stops: std::mem::take(&mut self.stops),
            bodies: std::mem::take(&mut self.bodies),
            curving: self.curving.as_mut().map(|c| std::mem::take(&mut c.series)),
            load_case: self.load_case,
            equilibrium: chunking.equilibrium.clone(),
            stats: RunStats { steps: 0, rhs_evals: 0, samples: samples_before },
        };
        (chunking.on_chunk)(&chunk);
        chunk.clear_series();
        chunking.samples_before += n;
        self.time_s = chunk.time_s;
        self.sensors = chunk.sensors;
        self.tyres = chunk.tyres;
        self.gearbox_sets = chunk.gearbox_sets;
        self.air_springs = chunk.air_springs;
        self.stops = chunk.stops;
        self.bodies = chunk.bodies;
        if let (Some(c), Some(series)) = (self.curving.as_mut(), chunk.curving) {
            c.series = series;
        }
    }

    fn finish(self, equilibrium: Equilibrium, stats: RunStats) -> RunOutput {
        RunOutput {
            output_rate_hz: self.output_rate_hz,
            time_s: self.time_s,
            sensors: self.sensors,
            tyres: self.tyres,
            gearbox_sets: self.gearbox_sets,
            air_springs: self.air_springs,
            stops: self.stops,
            bodies: self.bodies,
            curving: self.curving.map(|c| c.series),
            load_case: self.load_case,
            equilibrium,
            stats,
        }
    }
}

impl CurvingRecorder {
    fn record(
        &mut self,
        mbs: &MultibodySystem<VehicleElement>,
        car_body: BodyId,
        time_s: f64,
        y: &[f64],
    ) {
        let f = self.frame.state(time_s);
        let (p, q) = mbs.body_pose(y, car_body);
        let rotation = q.to_rotation_matrix().into_inner();
        let roll = rotation[(2, 1)].atan2(rotation[(2, 2)]);
        let series = &mut self.series;
        series.station_m.push(f.station_m);
        series.speed_m_per_s.push(f.speed_m_per_s);
        series.curvature_per_m.push(f.curvature_per_m);
        series.cant_rad.push(f.cant_rad);
        series.grade.push(f.grade);
        series.car_body_roll_rad.push(roll);
        series.swing_rad.push(roll + f.cant_rad);
        let (sp, cp) = f.cant_rad.sin_cos();
        series.uncompensated_lateral_m_per_s2.push(
            f.speed_m_per_s * f.speed_m_per_s * f.curvature_per_m * cp
                - monorail_dynamics::STANDARD_GRAVITY_M_PER_S2 * sp,
        );
        let mut margin = f64::INFINITY;
        for point in &self.points_body_m {
            let position = p + rotation * point;
            let local = LocalTrack::at(self.frame.route(), &f, f.station_m + position.x);
            let offset = (position - local.point_m).dot(&local.lateral);
            margin = margin.min(series.envelope_half_width_m - offset.abs());
        }
        series.clearance_margin_m.push(margin);
        series.motor_force_n.push(self.motor_force_index.map_or(f64::NAN, |i| y[i]));
        series.car_body_lag_m.push(p.x - self.nominal_x_m);
    }
}

impl Sink<VehicleSystem> for Recorder<'_> {
    fn record(&mut self, sys: &mut VehicleSystem, time_s: f64, y: &[f64]) {
        // Output times are t0 + k·Δt exactly; allow for round-off at the transient's end.
        if time_s < self.transient_s - 1e-9 {
            return;
        }
        self.resolve_pending(sys);
        if self.chunking.as_ref().is_some_and(|c| self.time_s.len() >= c.chunk_samples) {
            self.flush();
        }
        let mbs = sys.multibody();
        self.time_s.push(time_s);
        for (series, springs) in self.gearbox_sets.iter_mut().zip(&self.gearbox_springs) {
            let f = component_force(springs, mbs, y);
            series.force_x_n.push(f.x);
            series.force_y_n.push(f.y);
            series.force_z_n.push(f.z);
        }
        for (series, springs) in self.air_springs.iter_mut().zip(&self.air_spring_springs) {
            let f = component_force(springs, mbs, y);
            series.force_x_n.push(f.x);
            series.force_y_n.push(f.y);
            series.force_z_n.push(f.z);
        }
        for (series, info) in self.stops.iter_mut().zip(&self.stop_infos) {
            series.travel_m.push(info.travel_m(mbs, y));
        }
        for ((series, &id), (p_ref, q_ref)) in
            self.bodies.iter_mut().zip(&self.body_ids).zip(&self.body_reference)
        {
            let (p, q) = mbs.body_pose(y, id);
            let d = p - p_ref;
            let rot = (q * q_ref.inverse()).scaled_axis();
            series.x_m.push(d.x);
            series.y_m.push(d.y);
            series.z_m.push(d.z);
            series.roll_rad.push(rot.x);
            series.pitch_rad.push(rot.y);
            series.yaw_rad.push(rot.z);
        }
        if let Some(curving) = &mut self.curving {
            curving.record(mbs, self.car_body, time_s, y);
        }
        let capture = &mut sys.capture;
        capture.state.copy_from_slice(y);
        capture.time_s = time_s;
        capture.armed = true;
        capture.captured = false;
        self.pending = true;
    }
}
