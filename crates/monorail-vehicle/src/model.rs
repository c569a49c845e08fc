//! The SAFEGE vehicle assembled on the multibody core (docs/method.md §2.1): 11 bodies, their joints and
//! suspension elements, 24 tyre contacts with one spin state each, and the divergence checks.
//!
//! # Topology
//! | bodies | count | joined to | by |
//! |---|---|---|---|
//! | car body | 1 | 2 bolsters | centre mount (stiff bushing) + 2 traction rods each |
//! | bolster | 2 | its suspension beam | 2 air springs (y = ±`air_spring_y_m`) |
//! | suspension beam | 2 | its bogie frame | pendulum pin on the centreline (stiff bushing, soft roll) |
//! | bogie frame | 2 | 2 gearboxes each; the side walls | 2 rubber bushings per gearbox; 4 guide + 4 stable wheels |
//! | gearbox unit | 4 | the running surfaces | 2 driving wheels each |
//!
//! Each bogie has **one suspension beam spanning both air springs** (as built SAFEGE hangers
//! are), pinned on the centreline: the two air-spring loads are symmetric about the pin, so at
//! static equilibrium they balance there and no air spring carries lateral shear (an earlier
//! layout with two half-beams, each pinned on the centreline with its air spring 0.6 m out, was
//! a mechanism held up only by the air springs' lateral shear, 46 % of their vertical load).
//!
//! Joints that are pins in reality are stiff bushings: the **pendulum pins** (beam to frame;
//! stiff in translation and tilt, soft about the longitudinal axis so the car swings like a
//! pendulum) and the bolster's **centre mount** on the car roof (stiff vertically and laterally;
//! soft longitudinally and in yaw, which the traction rods carry). Stiff bushings keep the model
//! a set of free bodies joined by force elements — no constraint equations, an ordinary ODE for
//! explicit integrators — and the stiffnesses are chosen so their local modes lie above the
//! 0.5–40 Hz ride band but within the explicit step's stability limit (see `docs/vehicle.md`).
//!
//! The moving frame (docs/method.md §1.2): the core's ground frame moves with the vehicle at V; the
//! guideway material moves at −V·x̂ in it, which the tyre contacts account for. A soft
//! longitudinal spring–damper to that frame (the traction controller) holds the car on its
//! schedule.
//!
//! The air springs carry their static load as a preload (levelling valves keep the nominal
//! height), shared by the lever rule from the centre of gravity of car body and bolsters.

use std::sync::Arc;

use monorail_track::Guideway;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::catalogue::BogiePosition;
use crate::contact::{ContactState, ContactSurface, Runout, TyreContact, TyreContactSpec};
use crate::drive::{DriveController, DriveLink};
use crate::error::VehicleError;
use crate::excitation::{GirderJoints, build_guideway, runout_phase_rad};
use crate::frame::{FrameInertia, FrameMotion, LocalTrack, VehicleElement};
use crate::params::{
    BodyParams, BushingParams, CorneringStiffnessChoice, LateralLawChoice, TyreParams,
    VehicleDescription,
};
use monorail_dynamics::{
    AirSpringParams as CoreAirSpring, BodyId, BodyParams as CoreBody, BumpStopParams,
    BushingParams as CoreBushing, Characteristic, ElementId, MarkerId, MultibodySystem, OdeSystem,
    STANDARD_GRAVITY_M_PER_S2, StateCheck, SystemBuilder, TractionRodParams,
};

/// The three kinds of wheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum WheelKind {
    /// Pneumatic running tyre on a gearbox, on a running surface.
    #[default]
    Driving,
    /// Solid-rubber guide wheel on the frame, high on a side wall.
    Guide,
    /// Solid-rubber stable wheel on the frame, low on a side wall.
    Stable,
}

impl WheelKind {
    /// `"driving"`, `"guide"` or `"stable"`.
    pub fn name(self) -> &'static str {
        match self {
            WheelKind::Driving => "driving",
            WheelKind::Guide => "guide",
            WheelKind::Stable => "stable",
        }
    }
}

/// Which side of the guideway.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// y > 0.
    Left,
    /// y < 0.
    Right,
}

impl Side {
    /// +1 for left, −1 for right.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    /// `"left"` or `"right"`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// Which end of a bogie (front or rear gearbox / wheel pair).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BogieEnd {
    /// +x end of the bogie.
    Leading,
    /// −x end of the bogie.
    Trailing,
}

impl BogieEnd {
    fn sign(self) -> f64 {
        match self {
            BogieEnd::Leading => 1.0,
            BogieEnd::Trailing => -1.0,
        }
    }

    fn name(self) -> &'static str {
        match self {
            BogieEnd::Leading => "leading",
            BogieEnd::Trailing => "trailing",
        }
    }
}

/// Identity and static data of one of the 24 tyres.
#[derive(Debug, Clone, PartialEq)]
pub struct TyreInfo {
    /// Name, e.g. `"front.guide.leading_left"`.
    pub name: String,
    /// Which wheel kind.
    pub kind: WheelKind,
    /// Which bogie.
    pub bogie: BogiePosition,
    /// Which end of the bogie.
    pub end: BogieEnd,
    /// Which side.
    pub side: Side,
    /// Unloaded radius, m.
    pub radius_m: f64,
    /// Tread width, m.
    pub width_m: f64,
    /// Rated radial load, N.
    pub rated_load_n: f64,
    /// Largest admissible radial deflection, m.
    pub max_deflection_m: f64,
    /// The contact element.
    pub element: ElementId,
}

/// One of the 11 bodies.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyInfo {
    /// Name, e.g. `"front.frame"`.
    pub name: String,
    /// The core's id.
    pub id: BodyId,
}

/// An elastic component whose force is recorded: a gearbox bushing set or an air spring.
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentInfo {
    /// Name, e.g. `"front.gearbox.leading"` or `"rear.air_spring.left"`.
    pub name: String,
    /// Its force elements (2 bushings for a gearbox set, 1 air spring).
    pub elements: Vec<ElementId>,
    /// The translational law of each element, for recording its force without evaluating
    /// every element of the system.
    pub(crate) springs: Vec<TranslationalSpring>,
}

/// One of the one-sided travel stops (air-spring bump or rebound, bolster–beam lateral).
#[derive(Debug, Clone, PartialEq)]
pub struct StopInfo {
    /// Name, e.g. `"front.air_spring.left.bump_stop"` or `"rear.lateral_stop.right"`.
    pub name: String,
    /// The core's element.
    pub element: ElementId,
    /// Free travel before contact, m.
    pub gap_m: f64,
    /// Contact stiffness, N/m.
    pub stiffness_n_per_m: f64,
    pub(crate) marker_i: MarkerId,
    pub(crate) marker_j: MarkerId,
    /// Closing direction in marker-i axes (unit).
    pub(crate) axis: Vector3<f64>,
}

impl StopInfo {
    /// Travel of marker j along the closing direction from the nominal pose in state `y`, m
    /// (contact beyond `gap_m`).
    pub(crate) fn travel_m(&self, mbs: &MultibodySystem<VehicleElement>, y: &[f64]) -> f64 {
        let i = mbs.marker_kinematics(y, self.marker_i);
        let j = mbs.marker_kinematics(y, self.marker_j);
        (i.rotation * self.axis).dot(&(j.position_m - i.position_m))
    }
}

#[allow(clippy::too_many_arguments)]
fn add_stop(
    builder: &mut SystemBuilder<VehicleElement>,
    name: &str,
    (marker_i, marker_j): (MarkerId, MarkerId),
    axis: Vector3<f64>,
    gap_m: f64,
    stiffness_n_per_m: f64,
    damping_n_s_per_m: f64,
) -> Result<StopInfo, VehicleError> {
    let element = builder.add_bump_stop(
        name,
        marker_i,
        marker_j,
        BumpStopParams {
            axis,
            gap_m,
            stiffness_n_per_m: Characteristic::Linear(stiffness_n_per_m),
            damping_n_s_per_m,
        },
    )?;
    Ok(StopInfo {
        name: name.to_owned(),
        element,
        gap_m,
        stiffness_n_per_m,
        marker_i,
        marker_j,
        axis,
    })
}

/// The translational part of a linear bushing or air spring between markers `i` and `j`,
/// exactly as the core evaluates it (`elements.rs`): deflection d = Rᵢᵀ(pⱼ − pᵢ) in marker-i
/// axes, its rate ḋ = Rᵢᵀ(vⱼ − vᵢ) − ωᵢ × d, force on j = Rᵢ(preload − K·d − C·ḋ).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TranslationalSpring {
    pub(crate) marker_i: MarkerId,
    pub(crate) marker_j: MarkerId,
    pub(crate) stiffness_n_per_m: Vector3<f64>,
    pub(crate) damping_n_s_per_m: Vector3<f64>,
    pub(crate) preload_n: Vector3<f64>,
}

impl TranslationalSpring {
    /// Force on the body of marker `j`, ground axes, N.
    pub(crate) fn force_n(&self, mbs: &MultibodySystem<VehicleElement>, y: &[f64]) -> Vector3<f64> {
        let i = mbs.marker_kinematics(y, self.marker_i);
        let j = mbs.marker_kinematics(y, self.marker_j);
        let d = i.rotation.tr_mul(&(j.position_m - i.position_m));
        let omega_i = i.rotation.tr_mul(&i.angular_velocity_rad_per_s);
        let d_dot =
            i.rotation.tr_mul(&(j.velocity_m_per_s - i.velocity_m_per_s)) - omega_i.cross(&d);
        let local = self.preload_n
            - self.stiffness_n_per_m.component_mul(&d)
            - self.damping_n_s_per_m.component_mul(&d_dot);
        i.rotation * local
    }
}

/// Output capture: the recorder arms it with an output instant's state; the next right-hand
/// side at exactly that `(t, y)` (for RK4: the first stage of the next step, which the
/// integrator evaluates anyway) copies its derivative and the tyre samples, so recording costs
/// no extra evaluation. Write-only: nothing in the model reads it.
#[derive(Debug, Clone, Default)]
pub(crate) struct Capture {
    pub(crate) armed: bool,
    pub(crate) captured: bool,
    pub(crate) time_s: f64,
    pub(crate) state: Vec<f64>,
    pub(crate) derivative: Vec<f64>,
    pub(crate) tyres: Vec<crate::TyreSample>,
}

/// The vehicle's ODE: the multibody system plus the vehicle's divergence checks.
///
/// Divergence ("rollover"), checked after every accepted step: car-body roll beyond
/// `max_car_body_roll_rad`, car-body lateral displacement from equilibrium beyond
/// `max_car_body_lateral_m`, or a bogie lifted off: **all four running tyres of a bogie** out
/// of contact. (The requirement says "all tyres of a bogie"; the guide and stable wheels are preloaded
/// against side walls that the model treats as unbounded planes, so they cannot all lose
/// contact while the bogie is inside the girder: lift-off of the running tyres is the earliest
/// sign of the bogie leaving it, and a stricter test.) Non-finite states are caught by the
/// integration driver.
#[derive(Debug, Clone)]
pub struct VehicleSystem {
    pub(crate) mbs: MultibodySystem<VehicleElement>,
    car_body: BodyId,
    reference_lateral_m: f64,
    max_roll_rad: f64,
    max_lateral_m: f64,
    /// Per bogie, indices into the user elements of its four driving wheels.
    bogie_tyres: [Vec<usize>; 2],
    /// Output capture (see [`Capture`]).
    pub(crate) capture: Capture,
}

impl VehicleSystem {
    /// The underlying multibody system.
    pub fn multibody(&self) -> &MultibodySystem<VehicleElement> {
        &self.mbs
    }

    /// Mutable access to the multibody system (for output evaluation).
    pub fn multibody_mut(&mut self) -> &mut MultibodySystem<VehicleElement> {
        &mut self.mbs
    }

    /// Makes state `y` (normally the equilibrium) the reference of the lateral limit.
    pub(crate) fn set_reference(&mut self, y: &[f64]) {
        let (position, _) = self.mbs.body_pose(y, self.car_body);
        self.reference_lateral_m = position.y;
    }

    /// The first bogie (if any) whose running tyres are all out of contact in state `y` at
    /// `time_s`, with the largest of their deflections.
    fn bogie_out_of_contact(&self, time_s: f64, y: &[f64]) -> Option<(BogiePosition, f64)> {
        let users = self.mbs.user_elements();
        for (bogie, tyres) in BogiePosition::ALL.iter().zip(&self.bogie_tyres) {
            let mut largest = f64::NEG_INFINITY;
            for &k in tyres {
                let contact = users[k].tyre();
                let wheel = self.mbs.marker_kinematics(y, contact.wheel_marker());
                largest = largest.max(contact.deflection_m(time_s, &wheel));
                if largest > 0.0 {
                    break;
                }
            }
            if largest <= 0.0 {
                return Some((*bogie, largest));
            }
        }
        None
    }
}

impl OdeSystem for VehicleSystem {
    fn n_states(&self) -> usize {
        self.mbs.n_states()
    }

    #[inline]
    fn rhs(&mut self, time_s: f64, y: &[f64], dydt: &mut [f64]) {
        self.mbs.rhs(time_s, y, dydt);
        let capture = &mut self.capture;
        if capture.armed && time_s == capture.time_s && y == capture.state.as_slice() {
            capture.derivative.copy_from_slice(dydt);
            for (sample, contact) in capture.tyres.iter_mut().zip(self.mbs.user_elements()) {
                *sample = contact.tyre().last_sample();
            }
            capture.armed = false;
            capture.captured = true;
        }
    }

    fn check_state(&self, time_s: f64, y: &[f64]) -> StateCheck {
        let (position, orientation) = self.mbs.body_pose(y, self.car_body);
        let (roll, _, _) = orientation.euler_angles();
        // A NaN roll or displacement also counts as diverged.
        if roll.is_nan() || roll.abs() > self.max_roll_rad {
            return StateCheck::Diverged {
                quantity: "car-body roll (rad)",
                value: roll,
                limit: self.max_roll_rad,
            };
        }
        let lateral = position.y - self.reference_lateral_m;
        if lateral.is_nan() || lateral.abs() > self.max_lateral_m {
            return StateCheck::Diverged {
                quantity: "car-body lateral displacement (m)",
                value: lateral,
                limit: self.max_lateral_m,
            };
        }
        if let Some((bogie, deflection)) = self.bogie_out_of_contact(time_s, y) {
            let quantity = match bogie {
                BogiePosition::Front => {
                    "front bogie lifted off: largest running-tyre deflection (m)"
                }
                BogiePosition::Rear => "rear bogie lifted off: largest running-tyre deflection (m)",
            };
            return StateCheck::Diverged { quantity, value: deflection, limit: 0.0 };
        }
        StateCheck::Ok
    }
}

/// The assembled vehicle with its guideway: what a run integrates.
#[derive(Debug, Clone)]
pub struct VehicleModel {
    pub(crate) system: VehicleSystem,
    pub(crate) description: VehicleDescription,
    pub(crate) guideway: Arc<Guideway>,
    pub(crate) tyres: Vec<TyreInfo>,
    pub(crate) bodies: Vec<BodyInfo>,
    pub(crate) gearbox_sets: Vec<ComponentInfo>,
    pub(crate) air_springs: Vec<ComponentInfo>,
    pub(crate) stops: Vec<StopInfo>,
    pub(crate) car_body: BodyId,
    /// Sensor points relative to the car-body centre of gravity, body axes (front, centre, rear).
    pub(crate) sensors_body_m: [Vector3<f64>; 3],
    /// The moving frame on a route.
    pub(crate) frame: Option<Arc<FrameMotion>>,
    /// The clearance envelope checked on a route.
    pub(crate) clearance: crate::run::ClearanceEnvelope,
}

/// Nominal load of each tyre for the load-proportional cornering stiffness (N), or `None` for
/// the constant law.
type NominalLoads<'a> = Option<&'a [f64]>;

impl VehicleModel {
    /// Assembles the vehicle of `description` (validated first) on a guideway generated from
    /// its irregularity settings, long enough for its run.
    pub fn new(description: &VehicleDescription) -> Result<VehicleModel, VehicleError> {
        description.validate()?;
        let guideway = build_guideway(
            &description.irregularity,
            leading_wheel_x_m(description),
            description.run.speed_m_per_s,
            description.run.duration_s,
        )?;
        VehicleModel::assemble(description, guideway, None, None)
    }

    /// Assembles the vehicle of `description` on a route: the moving frame of `frame` carries
    /// it along the route at its speed profile (frame.rs; `description.run.speed_m_per_s` is
    /// not used), and the irregularities of `description` sit on the route's design geometry.
    pub fn on_route(
        description: &VehicleDescription,
        frame: FrameMotion,
    ) -> Result<VehicleModel, VehicleError> {
        description.validate()?;
        let duration_s = description.run.duration_s;
        let (_, _, distance_m) = frame.profile().at(duration_s);
        let guideway = build_guideway(
            &description.irregularity,
            leading_wheel_x_m(description),
            distance_m / duration_s,
            duration_s,
        )?;
        VehicleModel::assemble(description, guideway, Some(Arc::new(frame)), None)
    }

    /// Re-assembles the same vehicle on the same guideway with load-proportional cornering
    /// stiffness whose nominal loads are `nominal_loads_n` (one per tyre, N).
    pub(crate) fn with_nominal_loads(
        &self,
        nominal_loads_n: &[f64],
    ) -> Result<VehicleModel, VehicleError> {
        let mut model = VehicleModel::assemble(
            &self.description,
            self.guideway.clone(),
            self.frame.clone(),
            Some(nominal_loads_n),
        )?;
        model.clearance = self.clearance.clone();
        Ok(model)
    }

    /// Sets the clearance envelope checked on a route (default
    /// [`crate::ClearanceEnvelope::default_car_body`]).
    pub fn set_clearance_envelope(&mut self, envelope: crate::ClearanceEnvelope) {
        self.clearance = envelope;
    }

    /// The moving frame on a route (`None` on straight track at constant speed).
    pub fn frame(&self) -> Option<&FrameMotion> {
        self.frame.as_deref()
    }

    /// The nominal state with every body placed on the route's design geometry at t = 0: each
    /// body takes the position and orientation of the cross-section at its own station (the
    /// start of the equilibrium iteration; on straight track the nominal pose itself).
    pub(crate) fn initial_state(&self) -> Vec<f64> {
        let mbs = &self.system.mbs;
        let mut y = mbs.initial_state();
        let Some(frame) = &self.frame else {
            return y;
        };
        let state = frame.state(0.0);
        for body in &self.bodies {
            let (p, _) = mbs.body_pose(&y, body.id);
            let local = LocalTrack::at(frame.route(), &state, state.station_m + p.x);
            let axes = Matrix3::from_columns(&[local.tangent, local.lateral, local.up]);
            let rotation = nalgebra::Rotation3::from_matrix(&axes);
            let position = local.point_m + axes * Vector3::new(0.0, p.y, p.z);
            mbs.set_body_pose(
                &mut y,
                body.id,
                position,
                UnitQuaternion::from_rotation_matrix(&rotation),
            );
        }
        y
    }

    fn assemble(
        description: &VehicleDescription,
        guideway: Arc<Guideway>,
        frame: Option<Arc<FrameMotion>>,
        nominal_loads: NominalLoads<'_>,
    ) -> Result<VehicleModel, VehicleError> {
        let vehicle = &description.vehicle;
        let run = &description.run;
        let layout = &vehicle.bogie;
        let geometry = &layout.geometry;
        let mut builder = SystemBuilder::<VehicleElement>::new();
        builder.set_gravity(Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_M_PER_S2));
        let mut bodies = Vec::new();
        let mut inertias: Vec<(BodyId, f64, Matrix3<f64>, Vector3<f64>)> = Vec::new();
        let mut add_body = |builder: &mut SystemBuilder<VehicleElement>,
                            name: String,
                            params: &BodyParams,
                            offset_x: f64|
         -> Result<BodyId, VehicleError> {
            let [x, y, z] = params.cg_m;
            let inertia = Matrix3::from(params.inertia_tensor_kg_m2()).transpose();
            let position = Vector3::new(x + offset_x, y, z);
            let id = builder.add_body(CoreBody {
                name: name.clone(),
                mass_kg: params.mass_kg,
                inertia_kg_m2: inertia,
                position_m: position,
                orientation: UnitQuaternion::identity(),
            })?;
            bodies.push(BodyInfo { name, id });
            inertias.push((id, params.mass_kg, inertia, position));
            Ok(id)
        };
        // The car body with the load case's passengers (docs/vehicle.md, "Load cases").
        let loaded_car_body = vehicle.loaded_car_body();
        let car_body = add_body(&mut builder, "car_body".to_owned(), &loaded_car_body, 0.0)?;
        let ground = builder.add_marker_at(
            BodyId::GROUND,
            "ground",
            Vector3::zeros(),
            UnitQuaternion::identity(),
        )?;
        let identity = UnitQuaternion::identity();
        let marker = |builder: &mut SystemBuilder<VehicleElement>,
                      body: BodyId,
                      name: &str,
                      point: Vector3<f64>|
         -> Result<MarkerId, VehicleError> {
            Ok(builder.add_marker_at(body, name, point, identity)?)
        };

        // Traction controller: soft x spring–damper from the moving frame to the car body.
        let cg = Vector3::from(loaded_car_body.cg_m);
        let holder_ground = marker(&mut builder, BodyId::GROUND, "traction_control.ground", cg)?;
        let holder_car = marker(&mut builder, car_body, "traction_control.car_body", cg)?;
        let tc = &vehicle.traction_control;
        // On a route the speed controller drives the wheels instead (drive.rs): the holder is
        // built without stiffness, so that element and marker order stay those of straight track.
        let (k_holder, c_holder) =
            if frame.is_some() { (0.0, 0.0) } else { (tc.stiffness_n_per_m, tc.damping_n_s_per_m) };
        let holder = builder.add_bushing(
            "traction_control",
            holder_ground,
            holder_car,
            CoreBushing::linear([k_holder, 0.0, 0.0], [c_holder, 0.0, 0.0], [0.0; 3], [0.0; 3]),
        )?;

        // Air-spring static loads by the lever rule from the CG of car body + bolsters.
        let g = STANDARD_GRAVITY_M_PER_S2;
        // The levelling valves set the pressure for the loaded car, so the car body sits at the
        // design height in every load case.
        let hung_mass = loaded_car_body.mass_kg + 2.0 * layout.bolster.mass_kg;
        let hung_cg_x = loaded_car_body.mass_kg * loaded_car_body.cg_m[0] / hung_mass;
        let hung_cg_y = (loaded_car_body.mass_kg * loaded_car_body.cg_m[1]
            + 2.0 * layout.bolster.mass_kg * layout.bolster.cg_m[1])
            / hung_mass;
        let half_distance = 0.5 * layout.centre_distance_m;

        let mut pending: Vec<PendingTyre> = Vec::new();
        let mut gearbox_sets = Vec::new();
        let mut air_springs = Vec::new();
        let mut stops = Vec::new();
        let mut spin_initial = Vec::new();
        // The leading bogie frame and its centre of gravity: where the speed controller senses
        // the vehicle's position (drive.rs).
        let mut front_frame: Option<(BodyId, Vector3<f64>)> = None;
        for bogie in BogiePosition::ALL {
            let b = bogie.name();
            let suspension = vehicle.suspension(bogie);
            let xb = match bogie {
                BogiePosition::Front => half_distance,
                BogiePosition::Rear => -half_distance,
            };
            let frame = add_body(&mut builder, format!("{b}.frame"), &layout.frame, xb)?;
            if bogie == BogiePosition::Front {
                front_frame =
                    Some((frame, Vector3::new(xb, 0.0, 0.0) + Vector3::from(layout.frame.cg_m)));
            }
            let bolster = add_body(&mut builder, format!("{b}.bolster"), &layout.bolster, xb)?;
            // The suspension beam: one per bogie, pinned on the centreline and spanning both
            // air springs, so their static loads balance about the pin (docs/vehicle.md).
            let bogie_share = 0.5 + hung_cg_x / layout.centre_distance_m * bogie_sign(bogie);
            let beam = add_body(&mut builder, format!("{b}.beam"), &layout.suspension_beam, xb)?;
            let pin = Vector3::new(xb, 0.0, geometry.pendulum_pin_z_m);
            let i = marker(&mut builder, frame, &format!("{b}.pin.frame"), pin)?;
            let j = marker(&mut builder, beam, &format!("{b}.pin.beam"), pin)?;
            builder.add_bushing(
                &format!("{b}.pin"),
                i,
                j,
                core_bushing(&suspension.pendulum_pin),
            )?;
            for side in [Side::Left, Side::Right] {
                let s = side.name();
                let spring_point = Vector3::new(
                    xb,
                    side.sign() * geometry.air_spring_y_m,
                    geometry.air_spring_z_m,
                );
                let i =
                    marker(&mut builder, beam, &format!("{b}.air_spring.{s}.beam"), spring_point)?;
                let j = marker(
                    &mut builder,
                    bolster,
                    &format!("{b}.air_spring.{s}.bolster"),
                    spring_point,
                )?;
                let side_share = 0.5 + side.sign() * hung_cg_y / (2.0 * geometry.air_spring_y_m);
                let preload_n = hung_mass * g * bogie_share * side_share;
                let a = &suspension.air_spring;
                let id = builder.add_air_spring(
                    &format!("{b}.air_spring.{s}"),
                    i,
                    j,
                    CoreAirSpring {
                        stiffness_n_per_m: [a.kx_n_per_m, a.ky_n_per_m, a.kz_n_per_m]
                            .map(Characteristic::Linear),
                        damping_n_s_per_m: [a.cx_n_s_per_m, a.cy_n_s_per_m, a.cz_n_s_per_m],
                        rotational_stiffness_nm_per_rad: [0.0; 3],
                        preload_force_n: Vector3::new(0.0, 0.0, preload_n),
                    },
                )?;
                air_springs.push(ComponentInfo {
                    name: format!("{b}.air_spring.{s}"),
                    elements: vec![id],
                    springs: vec![TranslationalSpring {
                        marker_i: i,
                        marker_j: j,
                        stiffness_n_per_m: Vector3::new(a.kx_n_per_m, a.ky_n_per_m, a.kz_n_per_m),
                        damping_n_s_per_m: Vector3::new(
                            a.cx_n_s_per_m,
                            a.cy_n_s_per_m,
                            a.cz_n_s_per_m,
                        ),
                        preload_n: Vector3::new(0.0, 0.0, preload_n),
                    }],
                });
                // Bump (bolster up towards the beam: compression) and rebound stops.
                let st = &suspension.stops;
                for (kind, axis, gap_m) in [
                    ("bump", Vector3::z(), st.air_spring_bump_gap_m),
                    ("rebound", -Vector3::z(), st.air_spring_rebound_gap_m),
                ] {
                    let name = format!("{b}.air_spring.{s}.{kind}_stop");
                    stops.push(add_stop(
                        &mut builder,
                        &name,
                        (i, j),
                        axis,
                        gap_m,
                        st.air_spring_stop_stiffness_n_per_m,
                        st.stop_damping_n_s_per_m,
                    )?);
                }
            }
            // Lateral stops between bolster and beam, at the bolster centre, both ways.
            let st = &suspension.stops;
            let centre = Vector3::new(xb, 0.0, geometry.air_spring_z_m);
            let i = marker(&mut builder, beam, &format!("{b}.lateral_stop.beam"), centre)?;
            let j = marker(&mut builder, bolster, &format!("{b}.lateral_stop.bolster"), centre)?;
            for side in [Side::Left, Side::Right] {
                let name = format!("{b}.lateral_stop.{}", side.name());
                stops.push(add_stop(
                    &mut builder,
                    &name,
                    (i, j),
                    side.sign() * Vector3::y(),
                    st.lateral_gap_m,
                    st.lateral_stop_stiffness_n_per_m,
                    st.stop_damping_n_s_per_m,
                )?);
            }
            // Bolster to car body: centre mount and two traction rods.
            let mount = Vector3::new(xb, 0.0, geometry.bolster_mount_z_m);
            let i = marker(&mut builder, bolster, &format!("{b}.mount.bolster"), mount)?;
            let j = marker(&mut builder, car_body, &format!("{b}.mount.car_body"), mount)?;
            builder.add_bushing(
                &format!("{b}.bolster_mount"),
                i,
                j,
                core_bushing(&suspension.bolster_mount),
            )?;
            for side in [Side::Left, Side::Right] {
                let s = side.name();
                let y = side.sign() * geometry.traction_rod_y_m;
                let half_length = 0.5 * geometry.traction_rod_length_m;
                let end_bolster = Vector3::new(xb + half_length, y, geometry.traction_rod_z_m);
                let end_car = Vector3::new(xb - half_length, y, geometry.traction_rod_z_m);
                let i =
                    marker(&mut builder, bolster, &format!("{b}.rod.{s}.bolster"), end_bolster)?;
                let j = marker(&mut builder, car_body, &format!("{b}.rod.{s}.car_body"), end_car)?;
                builder.add_traction_rod(
                    &format!("{b}.traction_rod.{s}"),
                    i,
                    j,
                    TractionRodParams {
                        axial_stiffness_n_per_m: Characteristic::Linear(
                            suspension.traction_rod.k_n_per_m,
                        ),
                        axial_damping_n_s_per_m: suspension.traction_rod.c_n_s_per_m,
                        free_length_m: None,
                    },
                )?;
            }
            // Gearboxes, their bushings and driving wheels.
            for end in [BogieEnd::Leading, BogieEnd::Trailing] {
                let e = end.name();
                let params = match end {
                    BogieEnd::Leading => layout.gearbox.clone(),
                    BogieEnd::Trailing => layout.gearbox.mirrored_x(),
                };
                let gearbox = add_body(&mut builder, format!("{b}.gearbox.{e}"), &params, xb)?;
                let axle_x = xb + params.cg_m[0];
                let axle_z = params.cg_m[2];
                let mut set = Vec::new();
                let mut springs = Vec::new();
                for side in [Side::Left, Side::Right] {
                    let s = side.name();
                    let point =
                        Vector3::new(axle_x, side.sign() * geometry.gearbox_bushing_y_m, axle_z);
                    let i = marker(
                        &mut builder,
                        frame,
                        &format!("{b}.gearbox.{e}.bushing.{s}.frame"),
                        point,
                    )?;
                    let j = marker(
                        &mut builder,
                        gearbox,
                        &format!("{b}.gearbox.{e}.bushing.{s}.gearbox"),
                        point,
                    )?;
                    set.push(builder.add_bushing(
                        &format!("{b}.gearbox.{e}.bushing.{s}"),
                        i,
                        j,
                        core_bushing(&suspension.gearbox_bushing),
                    )?);
                    let gb = &suspension.gearbox_bushing;
                    springs.push(TranslationalSpring {
                        marker_i: i,
                        marker_j: j,
                        stiffness_n_per_m: Vector3::new(
                            gb.kx_n_per_m,
                            gb.ky_n_per_m,
                            gb.kz_n_per_m,
                        ),
                        damping_n_s_per_m: Vector3::new(
                            gb.cx_n_s_per_m,
                            gb.cy_n_s_per_m,
                            gb.cz_n_s_per_m,
                        ),
                        preload_n: Vector3::zeros(),
                    });
                    let centre =
                        Vector3::new(axle_x, side.sign() * geometry.driving_wheel_y_m, axle_z);
                    let name = format!("{b}.driving.{e}_{s}");
                    let wheel = marker(&mut builder, gearbox, &name, centre)?;
                    let surface = match side {
                        Side::Left => ContactSurface::LeftRunning,
                        Side::Right => ContactSurface::RightRunning,
                    };
                    let tyre = &suspension.driving_wheel;
                    pending.push(PendingTyre {
                        info: TyreInfo {
                            name,
                            kind: WheelKind::Driving,
                            bogie,
                            end,
                            side,
                            radius_m: tyre.radius_m,
                            width_m: tyre.width_m,
                            rated_load_n: tyre.rated_load_n,
                            max_deflection_m: tyre.max_deflection_m,
                            element: holder,
                        },
                        wheel,
                        surface,
                        axle_body: Vector3::y(),
                        axial_slip_force: true,
                        spin_inertia_kg_m2: tyre.spin_inertia_kg_m2,
                    });
                    // Free rolling on the loaded radius R − δ = axle height.
                    spin_initial.push(run.speed_m_per_s / axle_z);
                }
                gearbox_sets.push(ComponentInfo {
                    name: format!("{b}.gearbox.{e}"),
                    elements: set,
                    springs,
                });
            }
            // Guide and stable wheels on the frame, preloaded against the walls.
            for (kind, tyre, x, z) in [
                (
                    WheelKind::Guide,
                    &suspension.guide_wheel,
                    geometry.guide_wheel_x_m,
                    geometry.guide_wheel_z_m,
                ),
                (
                    WheelKind::Stable,
                    &suspension.stable_wheel,
                    geometry.stable_wheel_x_m,
                    geometry.stable_wheel_z_m,
                ),
            ] {
                let deflection = tyre.nominal_side_deflection_m().unwrap_or(0.0);
                let centre_y = vehicle.guideway.wall_half_width_m - tyre.radius_m + deflection;
                for end in [BogieEnd::Leading, BogieEnd::Trailing] {
                    for side in [Side::Left, Side::Right] {
                        let name = format!("{b}.{}.{}_{}", kind.name(), end.name(), side.name());
                        let centre = Vector3::new(xb + end.sign() * x, side.sign() * centre_y, z);
                        let wheel = marker(&mut builder, frame, &name, centre)?;
                        let (surface, axle) = match side {
                            Side::Left => (ContactSurface::LeftWall, Vector3::z()),
                            Side::Right => (ContactSurface::RightWall, -Vector3::z()),
                        };
                        pending.push(PendingTyre {
                            info: TyreInfo {
                                name,
                                kind,
                                bogie,
                                end,
                                side,
                                radius_m: tyre.radius_m,
                                width_m: tyre.width_m,
                                rated_load_n: tyre.rated_load_n,
                                max_deflection_m: tyre.max_deflection_m,
                                element: holder,
                            },
                            wheel,
                            surface,
                            axle_body: axle,
                            axial_slip_force: run.guide_slip_forces,
                            spin_inertia_kg_m2: tyre.spin_inertia_kg_m2,
                        });
                        spin_initial.push(run.speed_m_per_s / (tyre.radius_m - deflection));
                    }
                }
            }
        }
        let spins = builder.add_extra_states(&spin_initial);
        // On a route: the speed controller's states (motor force, lag integral), after the spins.
        let total_mass_kg: f64 = inertias.iter().map(|b| b.1).sum();
        let n_driving = pending.iter().filter(|t| t.info.kind == WheelKind::Driving).count();
        let drive_states = frame.as_ref().map(|frame| {
            let controller_probe = frame.state(0.0);
            let g = controller_probe.grade;
            let feed_forward = total_mass_kg
                * (controller_probe.acceleration_m_per_s2
                    + STANDARD_GRAVITY_M_PER_S2 * g / (1.0 + g * g).sqrt());
            let states = builder.add_extra_states(&[feed_forward, 0.0]);
            (states.index(0), states.index(1))
        });
        let joints = GirderJoints::new(&description.irregularity, leading_wheel_x_m(description));
        let mut tyres = Vec::with_capacity(pending.len());
        let mut bogie_tyres: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
        for (k, tyre) in pending.into_iter().enumerate() {
            let mut info = tyre.info;
            let nominal = nominal_loads.map(|loads| loads[k]);
            let spec = TyreContactSpec {
                ground,
                wheel: tyre.wheel,
                surface: tyre.surface,
                axle_body: tyre.axle_body,
                tyre: core_tyre(
                    &info,
                    tyre_params_of(vehicle, &info),
                    run.lateral_law,
                    run.cornering_stiffness,
                    nominal,
                )?,
                spin_state: spins.index(k),
                spin_inertia_kg_m2: tyre.spin_inertia_kg_m2,
                speed_m_per_s: run.speed_m_per_s,
                wall_half_width_m: vehicle.guideway.wall_half_width_m,
                axial_slip_force: tyre.axial_slip_force,
                guideway: guideway.clone(),
                frame: frame.clone(),
                drive: match (drive_states, info.kind) {
                    (Some((force_state, _)), WheelKind::Driving) => {
                        Some(DriveLink { force_state, share: 1.0 / n_driving as f64 })
                    }
                    _ => None,
                },
                rolling_resistance: if frame.is_some() {
                    tyre_params_of(vehicle, &info).rolling_resistance
                } else {
                    0.0
                },
                runout: {
                    let amplitude_m = tyre_params_of(vehicle, &info).runout_m;
                    (amplitude_m > 0.0).then(|| Runout {
                        amplitude_m,
                        phase_rad: runout_phase_rad(description.irregularity.seed, k),
                    })
                },
                joints,
            };
            info.element = builder
                .add_user_element(&info.name, VehicleElement::Tyre(TyreContact::new(spec)))?;
            let bogie_idx = match info.bogie {
                BogiePosition::Front => 0,
                BogiePosition::Rear => 1,
            };
            if info.kind == WheelKind::Driving {
                bogie_tyres[bogie_idx].push(k);
            }
            tyres.push(info);
        }
        // On a route: the moving frame's inertia loads on every body (frame.rs), after the
        // tyres so that user element k < 24 is tyre k.
        if let Some(frame) = &frame {
            for (id, mass_kg, inertia, position) in &inertias {
                let name = format!("{}.frame_inertia", builder_body_name(&bodies, *id));
                let centre = marker(&mut builder, *id, &format!("{name}.centre"), *position)?;
                builder.add_user_element(
                    &name,
                    VehicleElement::Frame(FrameInertia::new(
                        ground,
                        centre,
                        *mass_kg,
                        *inertia,
                        frame.clone(),
                    )),
                )?;
            }
        }
        if let (Some(frame), Some(states)) = (&frame, drive_states) {
            let (front, cg) = front_frame.expect("invariant: the vehicle has a front bogie");
            let sensed = (
                marker(&mut builder, BodyId::GROUND, "speed_controller.ground", cg)?,
                marker(&mut builder, front, "speed_controller.front_frame", cg)?,
            );
            builder.add_user_element(
                "speed_controller",
                VehicleElement::Drive(DriveController::new(
                    sensed,
                    frame.clone(),
                    total_mass_kg,
                    states,
                )),
            )?;
        }
        let mbs = builder.build()?;
        let sensors = &vehicle.sensors;
        let sensors_body_m = [sensors.front_m, sensors.centre_m, sensors.rear_m]
            .map(|p| Vector3::from(p) - Vector3::from(loaded_car_body.cg_m));
        let system = VehicleSystem {
            mbs,
            car_body,
            reference_lateral_m: loaded_car_body.cg_m[1],
            max_roll_rad: run.max_car_body_roll_rad,
            max_lateral_m: run.max_car_body_lateral_m,
            bogie_tyres,
            capture: Capture::default(),
        };
        Ok(VehicleModel {
            system,
            description: description.clone(),
            guideway,
            tyres,
            bodies,
            gearbox_sets,
            air_springs,
            stops,
            car_body,
            sensors_body_m,
            frame,
            clearance: crate::run::ClearanceEnvelope::default_car_body(),
        })
    }

    /// The description the model was built from.
    pub fn description(&self) -> &VehicleDescription {
        &self.description
    }

    /// The ODE (multibody system with the vehicle's divergence checks).
    pub fn system(&self) -> &VehicleSystem {
        &self.system
    }

    /// Mutable access to the ODE (integrators need `&mut`).
    pub fn system_mut(&mut self) -> &mut VehicleSystem {
        &mut self.system
    }

    /// The guideway the model runs on.
    pub fn guideway(&self) -> &Guideway {
        &self.guideway
    }

    /// The 24 tyres, in the order of every per-tyre output: per bogie (front, rear) the 4
    /// driving wheels, the 4 guide wheels, then the 4 stable wheels.
    pub fn tyres(&self) -> &[TyreInfo] {
        &self.tyres
    }

    /// The 11 bodies, in order of addition (car body first).
    pub fn bodies(&self) -> &[BodyInfo] {
        &self.bodies
    }

    /// The 4 gearbox bushing sets.
    pub fn gearbox_sets(&self) -> &[ComponentInfo] {
        &self.gearbox_sets
    }

    /// The 4 air springs.
    pub fn air_springs(&self) -> &[ComponentInfo] {
        &self.air_springs
    }

    /// The 12 stops: per air spring its bump and rebound stop, per bogie the two lateral
    /// stops between bolster and beam.
    pub fn stops(&self) -> &[StopInfo] {
        &self.stops
    }

    /// Travel of stop `k` (index into [`VehicleModel::stops`]) along its closing direction in
    /// state `y`, m (the stop is touched beyond its gap).
    pub fn stop_travel_m(&self, k: usize, y: &[f64]) -> f64 {
        self.stops[k].travel_m(&self.system.mbs, y)
    }

    /// Force of component `info` (a gearbox set or an air spring) in state `y`, ground axes, N.
    pub fn component_force_n(&self, info: &ComponentInfo, y: &[f64]) -> [f64; 3] {
        let f: Vector3<f64> = info.springs.iter().map(|s| s.force_n(&self.system.mbs, y)).sum();
        [f.x, f.y, f.z]
    }

    /// The car body's id.
    pub fn car_body(&self) -> BodyId {
        self.car_body
    }

    /// The contact state of tyre `k` (index into [`VehicleModel::tyres`]) in state `y`.
    pub fn tyre_state(&self, k: usize, time_s: f64, y: &[f64]) -> ContactState {
        let mbs = &self.system.mbs;
        let contact = mbs.user_elements()[k].tyre();
        let wheel = mbs.marker_kinematics(y, contact.wheel_marker());
        let spin = y[mbs.extra_state_offset() + contact.spin_state()];
        contact.state(time_s, &wheel, spin)
    }
}

/// Moving-frame x of the leading wheel at t = 0, m (where the guideway must start ahead of).
fn leading_wheel_x_m(description: &VehicleDescription) -> f64 {
    let geometry = &description.vehicle.bogie.geometry;
    let half_distance = 0.5 * description.vehicle.bogie.centre_distance_m;
    half_distance
        + geometry.guide_wheel_x_m.max(geometry.stable_wheel_x_m).max(
            description.vehicle.bogie.gearbox.cg_m[0]
                + description.vehicle.front.driving_wheel.radius_m,
        )
}

fn builder_body_name(bodies: &[BodyInfo], id: BodyId) -> &str {
    bodies.iter().find(|b| b.id == id).map_or("body", |b| b.name.as_str())
}

fn bogie_sign(bogie: BogiePosition) -> f64 {
    match bogie {
        BogiePosition::Front => 1.0,
        BogiePosition::Rear => -1.0,
    }
}

fn core_bushing(p: &BushingParams) -> CoreBushing {
    CoreBushing::linear(
        [p.kx_n_per_m, p.ky_n_per_m, p.kz_n_per_m],
        [p.cx_n_s_per_m, p.cy_n_s_per_m, p.cz_n_s_per_m],
        [p.k_roll_n_m_per_rad, p.k_pitch_n_m_per_rad, p.k_yaw_n_m_per_rad],
        [p.c_roll_n_m_s_per_rad, p.c_pitch_n_m_s_per_rad, p.c_yaw_n_m_s_per_rad],
    )
}

fn tyre_params_of<'a>(vehicle: &'a crate::VehicleParams, info: &TyreInfo) -> &'a TyreParams {
    let suspension = vehicle.suspension(info.bogie);
    match info.kind {
        WheelKind::Driving => &suspension.driving_wheel,
        WheelKind::Guide => &suspension.guide_wheel,
        WheelKind::Stable => &suspension.stable_wheel,
    }
}

fn core_tyre(
    info: &TyreInfo,
    p: &TyreParams,
    lateral_law: LateralLawChoice,
    cornering: CorneringStiffnessChoice,
    nominal_load_n: Option<f64>,
) -> Result<monorail_tyre::Tyre, VehicleError> {
    let cornering_stiffness_law = match (cornering, nominal_load_n) {
        (CorneringStiffnessChoice::LoadProportional, Some(nominal_load_n)) => {
            monorail_tyre::CorneringStiffnessLaw::LoadProportional { nominal_load_n }
        }
        _ => monorail_tyre::CorneringStiffnessLaw::Constant,
    };
    let params = monorail_tyre::TyreParams {
        radial_stiffness_n_per_m: p.kr_n_per_m,
        radial_damping_n_s_per_m: p.cr_n_s_per_m,
        longitudinal_slip_stiffness_n: p.c_slip_n,
        cornering_stiffness_n_per_rad: p.c_alpha_n_per_rad,
        static_friction: p.mu_static,
        dynamic_friction: p.mu_dynamic,
        radius_m: p.radius_m,
        width_m: p.width_m,
        low_speed_guard_m_per_s: monorail_tyre::DEFAULT_LOW_SPEED_GUARD_M_PER_S,
        lateral_law: match lateral_law {
            LateralLawChoice::Fiala => monorail_tyre::LateralLaw::Fiala,
            LateralLawChoice::Paper => monorail_tyre::LateralLaw::Paper,
        },
        cornering_stiffness_law,
        combined_slip: monorail_tyre::CombinedSlip::Independent,
    };
    monorail_tyre::Tyre::new(params)
        .map_err(|source| VehicleError::Tyre { tyre: info.name.clone(), source })
}

/// A tyre waiting for its contact element (built once the spin states exist).
struct PendingTyre {
    info: TyreInfo,
    wheel: MarkerId,
    surface: ContactSurface,
    axle_body: Vector3<f64>,
    axial_slip_force: bool,
    spin_inertia_kg_m2: f64,
}
