//! The tyre contact element: a wheel on its carrier body pressing on one guideway surface.
//!
//! One [`TyreContact`] is a [`monorail_dynamics::UserElement`] between a ground marker (`i`) and the wheel
//! centre marker on the carrier (`j`: a gearbox for driving wheels, the bogie frame for guide
//! and stable wheels). The wheel's translational mass and its inertia about the transverse axes
//! are lumped into the carrier; its spin is an extra state Ω, the **absolute** angular velocity
//! of the wheel about its axle.
//!
//! # Geometry (docs/method.md §1.4, monorail-tyre's tyre frame)
//! The vehicle is described in the frame moving at the running speed V, so the guideway
//! material moves at −V·x̂ and the contact point of a wheel centre at moving-frame x sits at
//! track position x_track = V·t + x. At that position the surface carries its rail's
//! irregularity u(x) and slope u′(x) (monorail-track's sign conventions):
//! - running surfaces: z = u, inward normal n = (−u′, 0, 1)/√(1 + u′²);
//! - left wall: y = W + u, n = (u′, −1, 0)/√(1 + u′²); right wall: y = −W + u,
//!   n = (−u′, 1, 0)/√(1 + u′²), with W the wall half width.
//!
//! With the wheel centre c, axle a (unit), radius R, the centre's height above the surface
//! h = (c − s)·n and n⊥ = n − (n·a)a, the radial deflection is δ = R|n⊥| − h (a thin disc: the
//! disc's nearest point to the plane lies R|n⊥| below the centre along n). The contact point is
//! p = c − (h/|n⊥|)·n⊥/|n⊥|, on the surface. The tyre frame is radial e_r = n, rolling
//! e_x = (a × n)/|a × n|, axial e_y = e_r × e_x (so the axle must point along +axial: +y for
//! driving wheels, +z on the left wall, −z on the right wall).
//!
//! # Kinematics passed to monorail-tyre
//! With v_rel = v_c + V·x̂ the centre velocity relative to the guideway material and ω_c the
//! carrier's angular velocity, r = p − c:
//! - deflection rate δ̇ = −v_rel·n (the surface slope makes the running surface rise under a
//!   wheel at V·u′);
//! - rolling velocity v_x = v_rel·e_x;
//! - axial velocity of the contact point (v_rel + ω_c × r)·e_y;
//! - spin Ω. Because Ω is absolute, the sliding velocity of the contact point along e_x is
//!   exactly v_x − Ω·|r| for r ∥ e_r and a = e_y: the carrier's own pitch rate cancels.
//!
//! # Loads
//! The force F = F_r e_r + F_x e_x + F_y e_y (Eqs. 8, 9, 14) acts on the wheel at p. Its moment
//! about the wheel centre, M = r × F + M_z e_r, has an axial part M·a that spins the wheel
//! (I_s Ω̇ = M·a, exact for an axisymmetric rotor); the carrier gets the force at p and the
//! couple −(M·a)a + M_z e_r, plus the gyroscopic reaction −I_s Ω (ω_c × a) of the spinning
//! wheel being turned with its carrier. The guideway (ground) takes the reaction.
//!
//! # Optional excitations (docs/vehicle.md)
//! - Run-out: the effective radius is R + e·cos(θ + φ) with θ = x/R, x the guideway coordinate
//!   under the wheel centre (the distance rolled since the guideway origin, slip and deflection
//!   neglected), so δ gains e·cos(θ + φ)·|n⊥| and δ̇ gains −e·sin(θ + φ)·|n⊥|·v_x/R.
//! - Girder joints: the running surfaces' irregularity u and slope u′ gain the joint profile
//!   ([`GirderJoints`]) at the same coordinate.
//!
//! With `axial_slip_force == false` (guide/stable wheels only, the "horizontal spring"
//! simplification) F_y and M_z are set to zero: the wheel is a radial spring–damper with
//! rolling friction only.

use std::cell::Cell;
use std::sync::Arc;

use monorail_track::{Guideway, Rail};

use crate::drive::DriveLink;
use crate::excitation::GirderJoints;
use crate::frame::{FrameMotion, LocalTrack};
use monorail_tyre::{ContactForces, ContactKinematics, Tyre};
use nalgebra::Vector3;

use monorail_dynamics::{ElementInput, ElementStiffness, MarkerId, MarkerKinematics, Wrench};

/// Which guideway surface a wheel presses on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ContactSurface {
    /// Left running surface (z = 0 + irregularity): left driving wheels.
    LeftRunning,
    /// Right running surface.
    RightRunning,
    /// Left side wall (y = +W): left guide and stable wheels.
    LeftWall,
    /// Right side wall (y = −W).
    RightWall,
}

impl ContactSurface {
    /// The rail of monorail-track whose irregularity this surface carries.
    pub fn rail(self) -> Rail {
        match self {
            ContactSurface::LeftRunning => Rail::LeftRunning,
            ContactSurface::RightRunning => Rail::RightRunning,
            ContactSurface::LeftWall => Rail::LeftGuide,
            ContactSurface::RightWall => Rail::RightGuide,
        }
    }
}

/// Everything about one contact at one instant (for outputs and tests).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactState {
    /// Radial deflection δ, m (≤ 0: out of contact).
    pub deflection_m: f64,
    /// Deflection rate dδ/dt, m/s.
    pub deflection_rate_m_per_s: f64,
    /// Forces, slips and friction from monorail-tyre (tyre frame, on the wheel).
    pub forces: ContactForces,
    /// Contact point, moving frame, m.
    pub point_m: Vector3<f64>,
    /// Radial unit vector e_r (surface normal towards the wheel), ground axes.
    pub radial: Vector3<f64>,
    /// Rolling unit vector e_x, ground axes.
    pub rolling: Vector3<f64>,
    /// Axial unit vector e_y, ground axes.
    pub axial: Vector3<f64>,
    /// Wheel axle (unit), ground axes.
    pub axle: Vector3<f64>,
    /// Moment of the contact forces about the axle, N·m (drives the spin state).
    pub spin_moment_n_m: f64,
}

/// Contact geometry in ground axes and the tyre-frame kinematics.
#[derive(Debug, Clone, Copy)]
struct Geometry {
    /// The carrier's absolute angular velocity (on a route: plus the frame's yaw rate).
    omega: Vector3<f64>,
    normal: Vector3<f64>,
    rolling: Vector3<f64>,
    axial: Vector3<f64>,
    axle: Vector3<f64>,
    /// From the wheel centre to the contact point.
    arm: Vector3<f64>,
    kinematics: ContactKinematics,
}

/// The per-tyre quantities a run records, as left by the last evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TyreSample {
    /// Radial deflection δ, m.
    pub deflection_m: f64,
    /// Radial force F_r, N.
    pub radial_force_n: f64,
    /// Rolling force F_x, N.
    pub rolling_force_n: f64,
    /// Axial force F_y, N.
    pub axial_force_n: f64,
    /// Longitudinal slip s_x (0 out of contact).
    pub sx: f64,
    /// Sideslip s_y (0 out of contact).
    pub sy: f64,
}

/// A tyre pressing on a guideway surface (see the module docs).
///
/// It keeps the [`TyreSample`] of its last evaluation in a `Cell` (written by every
/// evaluation, read only by the output recorder right after a fresh evaluation), so recording
/// needs no second tyre evaluation; the element's forces never depend on it. The `Cell` makes
/// the element `Send` but not `Sync`: each run owns its model.
#[derive(Debug, Clone)]
pub struct TyreContact {
    last: Cell<TyreSample>,
    ground: MarkerId,
    wheel: MarkerId,
    surface: ContactSurface,
    axle_body: Vector3<f64>,
    tyre: Tyre,
    radius_m: f64,
    spin_state: usize,
    spin_inertia_kg_m2: f64,
    speed_m_per_s: f64,
    wall_half_width_m: f64,
    axial_slip_force: bool,
    guideway: Arc<Guideway>,
    /// On a route: the moving frame (`None`: straight, level track at constant speed).
    frame: Option<Arc<FrameMotion>>,
    /// On a route, a driving wheel: where its motor's force command is (drive.rs).
    drive: Option<DriveLink>,
    /// Rolling-resistance coefficient f_r (on a route; 0 on straight track): a moment
    /// −f_r·F_r·|p − c| against the spin.
    rolling_resistance: f64,
    /// The optional excitations (`None`: neither; boxed to keep the element small).
    excitation: Option<Box<TyreExcitation>>,
    /// The linear-tyre option: the contact's linearisation at equilibrium replaces its law
    /// (`None`: the Fiala contact; see `linear_tyre.rs`).
    linear: Option<Box<crate::linear_tyre::LinearContact>>,
    /// A prescribed deterministic profile added to this surface (`None`: none; boxed to keep
    /// the element small; see [`RailProfile`](crate::linear_tyre::RailProfile)).
    profile: Option<Box<crate::linear_tyre::RailProfile>>,
}

/// The optional excitations of one tyre contact.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TyreExcitation {
    /// Radial run-out (`None`: a round tyre).
    runout: Option<Runout>,
    /// Girder joint steps of the running surfaces (`None`: none; walls never carry them).
    joints: Option<GirderJoints>,
}

/// Radial run-out of one tyre: effective radius R + e·cos(x/R + φ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Runout {
    /// Amplitude e, m.
    pub(crate) amplitude_m: f64,
    /// Phase φ, rad.
    pub(crate) phase_rad: f64,
}

/// Construction data of a [`TyreContact`].
#[derive(Debug, Clone)]
pub(crate) struct TyreContactSpec {
    pub(crate) ground: MarkerId,
    pub(crate) wheel: MarkerId,
    pub(crate) surface: ContactSurface,
    /// Axle direction (unit) in the carrier's body axes, pointing along +axial.
    pub(crate) axle_body: Vector3<f64>,
    pub(crate) tyre: Tyre,
    /// Index of the spin state in the extra-state block.
    pub(crate) spin_state: usize,
    pub(crate) spin_inertia_kg_m2: f64,
    pub(crate) speed_m_per_s: f64,
    pub(crate) wall_half_width_m: f64,
    pub(crate) axial_slip_force: bool,
    pub(crate) guideway: Arc<Guideway>,
    pub(crate) frame: Option<Arc<FrameMotion>>,
    pub(crate) drive: Option<DriveLink>,
    pub(crate) rolling_resistance: f64,
    /// Radial run-out (`None`: a round tyre).
    pub(crate) runout: Option<Runout>,
    /// Girder joint steps (used on running surfaces only).
    pub(crate) joints: Option<GirderJoints>,
}

impl TyreContact {
    pub(crate) fn new(spec: TyreContactSpec) -> TyreContact {
        TyreContact {
            last: Cell::new(TyreSample::default()),
            ground: spec.ground,
            wheel: spec.wheel,
            surface: spec.surface,
            axle_body: spec.axle_body.normalize(),
            radius_m: spec.tyre.params().radius_m,
            tyre: spec.tyre,
            spin_state: spec.spin_state,
            spin_inertia_kg_m2: spec.spin_inertia_kg_m2,
            speed_m_per_s: spec.speed_m_per_s,
            wall_half_width_m: spec.wall_half_width_m,
            axial_slip_force: spec.axial_slip_force,
            guideway: spec.guideway,
            frame: spec.frame,
            drive: spec.drive,
            rolling_resistance: spec.rolling_resistance,
            excitation: {
                let joints = match spec.surface {
                    ContactSurface::LeftRunning | ContactSurface::RightRunning => spec.joints,
                    ContactSurface::LeftWall | ContactSurface::RightWall => None,
                };
                (spec.runout.is_some() || joints.is_some())
                    .then(|| Box::new(TyreExcitation { runout: spec.runout, joints }))
            },
            linear: None,
            profile: None,
        }
    }

    /// Adds the prescribed profile `profile` to this contact's surface (`None` removes it):
    /// the Fiala contact sees it in its surface's value and slope, the linear contact through
    /// its rail Jacobian.
    pub(crate) fn set_profile(&mut self, profile: Option<crate::linear_tyre::RailProfile>) {
        self.profile = profile.map(Box::new);
    }

    /// Replaces the contact's law by its linearisation (the linear-tyre option).
    pub(crate) fn set_linear(&mut self, linear: crate::linear_tyre::LinearContact) {
        self.linear = Some(Box::new(linear));
    }

    /// The linearisation that replaces the contact's law, if the linear-tyre option is on.
    pub fn linear(&self) -> Option<&crate::linear_tyre::LinearContact> {
        self.linear.as_deref()
    }

    /// The surface this wheel presses on.
    pub fn surface(&self) -> ContactSurface {
        self.surface
    }

    /// The monorail-tyre model.
    pub fn tyre(&self) -> &Tyre {
        &self.tyre
    }

    /// Index of this wheel's spin state in the extra-state block.
    pub fn spin_state(&self) -> usize {
        self.spin_state
    }

    /// The recorded quantities of the last evaluation (see the type docs).
    pub fn last_sample(&self) -> TyreSample {
        self.last.get()
    }

    /// Spin inertia of the wheel about its axle, kg·m².
    pub fn spin_inertia_kg_m2(&self) -> f64 {
        self.spin_inertia_kg_m2
    }

    /// The wheel-centre marker on the carrier.
    pub fn wheel_marker(&self) -> MarkerId {
        self.wheel
    }

    /// The guideway's irregularity sample at guideway coordinate `x_m`, with the girder
    /// joints added on a running surface that has them.
    #[inline(always)]
    fn surface_sample(&self, x_m: f64) -> monorail_track::RailSample {
        let mut sample = self.guideway.sample(self.surface.rail(), x_m);
        if let Some(joints) = self.excitation.as_ref().and_then(|x| x.joints.as_ref()) {
            let (value_m, slope) = joints.sample(x_m);
            sample.value_m += value_m;
            sample.slope += slope;
        }
        if let Some(profile) = &self.profile {
            let (value_m, slope) = profile.sample(x_m);
            sample.value_m += value_m;
            sample.slope += slope;
        }
        sample
    }

    /// Surface normal n (towards the wheel), the centre's height h above the surface (m), the
    /// velocity of the frame relative to the guideway material at the centre (m/s, so that
    /// v_c + it is the centre's velocity relative to the material), the frame's yaw rate
    /// (rad/s; 0 on straight track) and the guideway coordinate under the centre (m).
    #[inline(always)]
    fn surface_frame(
        &self,
        time_s: f64,
        centre: &Vector3<f64>,
    ) -> (Vector3<f64>, f64, Vector3<f64>, f64, f64) {
        if let Some(frame) = &self.frame {
            return self.surface_on_route(frame, time_s, centre);
        }
        let x_track_m = self.speed_m_per_s * time_s + centre.x;
        let sample = self.surface_sample(x_track_m);
        let inv_norm = 1.0 / (1.0 + sample.slope * sample.slope).sqrt();
        let frame_velocity = Vector3::new(self.speed_m_per_s, 0.0, 0.0);
        match self.surface {
            ContactSurface::LeftRunning | ContactSurface::RightRunning => (
                Vector3::new(-sample.slope * inv_norm, 0.0, inv_norm),
                (centre.z - sample.value_m) * inv_norm,
                frame_velocity,
                0.0,
                x_track_m,
            ),
            ContactSurface::LeftWall => (
                Vector3::new(sample.slope * inv_norm, -inv_norm, 0.0),
                (self.wall_half_width_m + sample.value_m - centre.y) * inv_norm,
                frame_velocity,
                0.0,
                x_track_m,
            ),
            ContactSurface::RightWall => (
                Vector3::new(-sample.slope * inv_norm, inv_norm, 0.0),
                (centre.y + self.wall_half_width_m - sample.value_m) * inv_norm,
                frame_velocity,
                0.0,
                x_track_m,
            ),
        }
    }

    /// [`TyreContact::surface_frame`] on a route (docs/method.md §1.6): the cross-section at
    /// the station under the wheel centre, seen from the moving frame, carries the
    /// irregularity along its up (running surfaces) or lateral (walls) axis.
    #[inline(always)]
    fn surface_on_route(
        &self,
        frame: &FrameMotion,
        time_s: f64,
        centre: &Vector3<f64>,
    ) -> (Vector3<f64>, f64, Vector3<f64>, f64, f64) {
        let f = frame.state(time_s);
        let station_guess = f.station_m + centre.x;
        let local = LocalTrack::at(frame.route(), &f, station_guess);
        let offset = centre - local.point_m;
        // The station of the cross-section through the centre (one Newton step on the tangent;
        // the remaining error is O(κ·Δs²), micrometres).
        let station = station_guess + offset.dot(&local.tangent_h);
        let x_m = station - frame.start_station_m();
        let sample = self.surface_sample(x_m);
        // The irregularity's slope per station, turned into one per arc length.
        let slope = sample.slope * local.tangent_h.dot(&local.tangent);
        let inv_norm = 1.0 / (1.0 + slope * slope).sqrt();
        let w = f.yaw_rate_rad_per_s;
        let v = f.speed_m_per_s;
        let frame_velocity = Vector3::new(v - w * centre.y, w * centre.x, v * f.grade);
        let (normal, height) = match self.surface {
            ContactSurface::LeftRunning | ContactSurface::RightRunning => (
                (local.up - slope * local.tangent) * inv_norm,
                (offset.dot(&local.up) - sample.value_m) * inv_norm,
            ),
            ContactSurface::LeftWall => (
                (slope * local.tangent - local.lateral) * inv_norm,
                (self.wall_half_width_m + sample.value_m - offset.dot(&local.lateral)) * inv_norm,
            ),
            ContactSurface::RightWall => (
                (local.lateral - slope * local.tangent) * inv_norm,
                (offset.dot(&local.lateral) + self.wall_half_width_m - sample.value_m) * inv_norm,
            ),
        };
        (normal, height, frame_velocity, w, x_m)
    }

    /// The run-out of this tyre, if any.
    #[inline(always)]
    fn runout(&self) -> Option<&Runout> {
        self.excitation.as_ref().and_then(|x| x.runout.as_ref())
    }

    /// Run-out added to the radius, m, and its rate per unit rolling velocity (1/s per m/s), at
    /// guideway coordinate `x_m`; (0, 0) for a round tyre.
    #[inline(always)]
    fn runout_m(&self, x_m: f64) -> (f64, f64) {
        match self.runout() {
            None => (0.0, 0.0),
            Some(r) => {
                let (sin, cos) = (x_m / self.radius_m + r.phase_rad).sin_cos();
                (r.amplitude_m * cos, -r.amplitude_m * sin / self.radius_m)
            }
        }
    }

    /// Radial deflection only (cheap; for contact checks), m.
    #[inline]
    pub fn deflection_m(&self, time_s: f64, wheel: &MarkerKinematics) -> f64 {
        let (normal, height_m, _, _, x_m) = self.surface_frame(time_s, &wheel.position_m);
        let axle = wheel.rotation * self.axle_body;
        let normal_perp = normal - normal.dot(&axle) * axle;
        if self.runout().is_some() {
            return (self.radius_m + self.runout_m(x_m).0) * normal_perp.norm() - height_m;
        }
        self.radius_m * normal_perp.norm() - height_m
    }

    /// The spin of free rolling, v_x/(R − δ), rad/s, for the wheel-centre kinematics `wheel`
    /// (out of contact: v_x/R, the spin it would touch down with).
    pub(crate) fn free_rolling_spin_rad_per_s(&self, time_s: f64, wheel: &MarkerKinematics) -> f64 {
        let g = self.geometry(time_s, wheel, 0.0);
        let radius = self.radius_m - g.kinematics.deflection_m.max(0.0);
        g.kinematics.rolling_velocity_m_per_s / radius
    }

    /// Contact geometry and the kinematics handed to monorail-tyre (see the module docs).
    #[inline(always)]
    fn geometry(&self, time_s: f64, wheel: &MarkerKinematics, spin_rad_per_s: f64) -> Geometry {
        let centre = wheel.position_m;
        let (normal, height_m, frame_velocity, yaw_rate, x_m) = self.surface_frame(time_s, &centre);
        let axle = wheel.rotation * self.axle_body;
        let normal_dot_axle = normal.dot(&axle);
        let normal_perp = normal - normal_dot_axle * axle;
        let perp_norm_sq = normal_perp.norm_squared();
        let perp_norm = perp_norm_sq.sqrt();
        let mut deflection_m = self.radius_m * perp_norm - height_m;
        let arm = -(height_m / perp_norm_sq) * normal_perp;
        let rolling_raw = axle.cross(&normal);
        let rolling = rolling_raw / rolling_raw.norm();
        let axial = normal.cross(&rolling);
        let relative_velocity = wheel.velocity_m_per_s + frame_velocity;
        // The carrier's absolute angular velocity: on a route its rate relative to the turning
        // frame plus the frame's yaw rate (docs/method.md §1.6).
        let omega = if self.frame.is_some() {
            wheel.angular_velocity_rad_per_s + Vector3::new(0.0, 0.0, yaw_rate)
        } else {
            wheel.angular_velocity_rad_per_s
        };
        let rolling_velocity_m_per_s = relative_velocity.dot(&rolling);
        let mut deflection_rate_m_per_s = -relative_velocity.dot(&normal);
        if self.runout().is_some() {
            let (runout_m, rate_per_m) = self.runout_m(x_m);
            deflection_m += runout_m * perp_norm;
            // The guideway coordinate advances at the rolling speed whichever way the axle
            // points (a right-wall wheel's rolling direction is −x): ẋ = |v_roll|, slip
            // neglected, the vehicle running forwards.
            deflection_rate_m_per_s += rate_per_m * perp_norm * rolling_velocity_m_per_s.abs();
        }
        let kinematics = ContactKinematics {
            deflection_m,
            deflection_rate_m_per_s,
            rolling_velocity_m_per_s,
            axial_velocity_m_per_s: (relative_velocity + omega.cross(&arm)).dot(&axial),
            spin_rad_per_s,
        };
        Geometry { omega, normal, rolling, axial, axle, arm, kinematics }
    }

    /// Forces of monorail-tyre for `geometry`, with the axial switch applied.
    #[inline(always)]
    fn forces(&self, geometry: &Geometry) -> ContactForces {
        let mut forces = self.tyre.forces(&geometry.kinematics);
        if !self.axial_slip_force {
            forces.axial_force_n = 0.0;
            forces.aligning_moment_n_m = 0.0;
        }
        forces
    }

    /// The full contact state at `time_s` for the wheel-centre kinematics `wheel` and spin Ω
    /// (rad/s).
    pub fn state(
        &self,
        time_s: f64,
        wheel: &MarkerKinematics,
        spin_rad_per_s: f64,
    ) -> ContactState {
        let g = self.geometry(time_s, wheel, spin_rad_per_s);
        let forces = self.forces(&g);
        let force = forces.radial_force_n * g.normal
            + forces.rolling_force_n * g.rolling
            + forces.axial_force_n * g.axial;
        let spin_moment_n_m =
            g.arm.cross(&force).dot(&g.axle) + forces.aligning_moment_n_m * g.normal.dot(&g.axle);
        ContactState {
            deflection_m: g.kinematics.deflection_m,
            deflection_rate_m_per_s: g.kinematics.deflection_rate_m_per_s,
            forces,
            point_m: wheel.position_m + g.arm,
            radial: g.normal,
            rolling: g.rolling,
            axial: g.axial,
            axle: g.axle,
            spin_moment_n_m,
        }
    }

    /// The force (ground axes, N) on the wheel at the contact point of `state`.
    pub fn force_n(state: &ContactState) -> Vector3<f64> {
        state.forces.radial_force_n * state.radial
            + state.forces.rolling_force_n * state.rolling
            + state.forces.axial_force_n * state.axial
    }
}

impl TyreContact {
    /// The markers (ground, wheel centre).
    pub fn markers(&self) -> [MarkerId; 2] {
        [self.ground, self.wheel]
    }

    /// The contact wrench on the carrier at one instant (adds the spin acceleration to
    /// `extra_state_derivatives`).
    #[inline]
    pub fn evaluate(
        &self,
        input: &ElementInput<'_>,
        extra_state_derivatives: &mut [f64],
    ) -> Wrench {
        let wheel = input.marker_j;
        let spin_rad_per_s = input.extra_states[self.spin_state];
        if let Some(linear) = &self.linear {
            let rail = self.profile.as_deref().map_or((0.0, 0.0), |p| {
                p.sample(self.speed_m_per_s * input.time_s + linear.centre_m.x)
            });
            let (wrench, spin_rate, sample) = linear.evaluate(wheel, spin_rad_per_s, rail);
            extra_state_derivatives[self.spin_state] += spin_rate;
            self.last.set(sample);
            return wrench;
        }
        let g = self.geometry(input.time_s, wheel, spin_rad_per_s);
        // On a route, a driving wheel: the motor torque, reacted by the gearbox (drive.rs).
        let motor_torque_n_m = self.motor_torque_n_m(input.extra_states, &g);
        if g.kinematics.deflection_m <= 0.0 {
            // Out of contact: no contact force; the spin keeps its rate (or follows its motor),
            // the carrier still feels the spinning wheel's gyroscopic reaction.
            let mut gyroscopic = -self.spin_inertia_kg_m2 * spin_rad_per_s * g.omega.cross(&g.axle);
            if motor_torque_n_m != 0.0 {
                extra_state_derivatives[self.spin_state] +=
                    motor_torque_n_m / self.spin_inertia_kg_m2;
                gyroscopic -= motor_torque_n_m * g.axle;
            }
            self.last.set(TyreSample {
                deflection_m: g.kinematics.deflection_m,
                ..TyreSample::default()
            });
            return Wrench {
                force_n: Vector3::zeros(),
                moment_nm: gyroscopic,
                point_m: wheel.position_m,
            };
        }
        let forces = self.forces(&g);
        self.last.set(TyreSample {
            deflection_m: g.kinematics.deflection_m,
            radial_force_n: forces.radial_force_n,
            rolling_force_n: forces.rolling_force_n,
            axial_force_n: forces.axial_force_n,
            sx: forces.sx,
            sy: forces.sy,
        });
        let force = forces.radial_force_n * g.normal
            + forces.rolling_force_n * g.rolling
            + forces.axial_force_n * g.axial;
        let aligning = forces.aligning_moment_n_m * g.normal;
        let spin_moment_n_m = (g.arm.cross(&force) + aligning).dot(&g.axle);
        let mut gyroscopic = -self.spin_inertia_kg_m2 * spin_rad_per_s * g.omega.cross(&g.axle);
        if self.frame.is_some() {
            // Rolling resistance acts between tread and surface: on the wheel's spin only.
            let resistance = self.rolling_resistance_n_m(forces.radial_force_n, &g, spin_rad_per_s);
            extra_state_derivatives[self.spin_state] +=
                (spin_moment_n_m + resistance + motor_torque_n_m) / self.spin_inertia_kg_m2;
            gyroscopic -= motor_torque_n_m * g.axle;
        } else {
            extra_state_derivatives[self.spin_state] += spin_moment_n_m / self.spin_inertia_kg_m2;
        }
        Wrench {
            force_n: force,
            moment_nm: aligning - spin_moment_n_m * g.axle + gyroscopic,
            point_m: wheel.position_m + g.arm,
        }
    }

    /// The motor torque on this wheel about its axle for the extra states `extra_states`,
    /// N·m (0 but for a driving wheel on a route): its share of the force command times the
    /// loaded radius |p − c| from the axle to the contact point (R out of contact), so that
    /// the tread force it takes is exactly the share.
    #[inline(always)]
    fn motor_torque_n_m(&self, extra_states: &[f64], g: &Geometry) -> f64 {
        match &self.drive {
            Some(link) => {
                let lever =
                    if g.kinematics.deflection_m > 0.0 { g.arm.norm() } else { self.radius_m };
                extra_states[link.force_state] * link.share * lever
            }
            None => 0.0,
        }
    }

    /// The rolling-resistance moment about the axle, −f_r·F_r·|p − c|·sgn Ω (the loaded
    /// radius from the axle to the contact point; sgn smoothed linearly below 0.5 rad/s), N·m:
    /// the tread balances it with f_r·F_r.
    #[inline(always)]
    fn rolling_resistance_n_m(
        &self,
        radial_force_n: f64,
        g: &Geometry,
        spin_rad_per_s: f64,
    ) -> f64 {
        if self.rolling_resistance == 0.0 {
            return 0.0;
        }
        let direction = (spin_rad_per_s / 0.5).clamp(-1.0, 1.0);
        -self.rolling_resistance * radial_force_n.max(0.0) * g.arm.norm() * direction
    }

    /// The total moment about the axle on the wheel (contact, rolling resistance, motor) for
    /// the wheel-centre kinematics `wheel`, spin Ω and the system's extra states, N·m: the
    /// spin's rate times its inertia.
    pub(crate) fn spin_moment_total_n_m(
        &self,
        time_s: f64,
        wheel: &MarkerKinematics,
        spin_rad_per_s: f64,
        extra_states: &[f64],
    ) -> f64 {
        let g = self.geometry(time_s, wheel, spin_rad_per_s);
        let motor = self.motor_torque_n_m(extra_states, &g);
        if g.kinematics.deflection_m <= 0.0 {
            return motor;
        }
        let forces = self.forces(&g);
        let force = forces.radial_force_n * g.normal
            + forces.rolling_force_n * g.rolling
            + forces.axial_force_n * g.axial;
        let contact =
            g.arm.cross(&force).dot(&g.axle) + forces.aligning_moment_n_m * g.normal.dot(&g.axle);
        let resistance = if self.frame.is_some() {
            self.rolling_resistance_n_m(forces.radial_force_n, &g, spin_rad_per_s)
        } else {
            0.0
        };
        contact + resistance + motor
    }

    /// Radial stiffness and damping for the explicit step bound.
    pub fn stiffness(&self) -> ElementStiffness {
        let p = self.tyre.params();
        ElementStiffness {
            translational_n_per_m: p.radial_stiffness_n_per_m,
            rotational_nm_per_rad: 0.0,
            translational_damping_n_s_per_m: p.radial_damping_n_s_per_m,
            rotational_damping_nm_s_per_rad: 0.0,
        }
    }
}
