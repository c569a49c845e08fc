//! The moving reference frame of a run on a route, its speed profile, and the inertia
//! (d'Alembert) loads of a body described in it (docs/method.md §1.6).
//!
//! # The frame
//! The frame F follows the route's centreline at the vehicle's reference station s₀(t), set
//! by the [`SpeedProfile`] (s₀ is the horizontal station, ṡ₀ the horizontal speed). Its origin
//! is the centreline point C(s₀) (at running-surface level, midway between the walls); its
//! x axis is the horizontal tangent (heading ψ(s₀)), y the horizontal normal to the left, z
//! vertical up. It yaws with the route but does not pitch or roll: gravity stays (0, 0, −g) in
//! it, and grade and cant appear where they physically are, in the geometry of the surfaces
//! under each tyre ([`crate::TyreContact`]).
//!
//! In frame axes the origin's velocity is v_O = (ṡ₀, 0, ṡ₀ g₀) and its acceleration
//! a_O = (s̈₀, ṡ₀² κ₀, s̈₀ g₀ + ṡ₀² g′₀); the frame turns at Ω = ṡ₀ κ₀ ẑ with
//! Ω̇ = (s̈₀ κ₀ + ṡ₀² κ′₀) ẑ (κ curvature, g grade, ′ = d/ds).
//!
//! # Inertia loads
//! The multibody core integrates Newton–Euler equations as if its ground frame were inertial.
//! For a body of mass m at r with velocity v (both in F), its true equation is
//! m r̈ = F − m[a_O + Ω̇ × r + Ω × (Ω × r) + 2 Ω × v]: the bracket (transport, Euler,
//! centrifugal and Coriolis accelerations) is applied as a force at the centre of mass. For
//! the rotation, with ω the body's angular velocity relative to F and ω_A = ω + Ω the absolute
//! one (ground axes, inertia J_w = R J Rᵀ), Euler's equation J_w ω̇_A + ω_A × J_w ω_A = M
//! with ω̇_A = ω̇ + Ω̇ + Ω × ω (the relative rate seen from the turning frame) becomes the core's
//! J_w ω̇ + ω × J_w ω = M + ΔM with
//! ΔM = ω × J_w ω − ω_A × J_w ω_A − J_w (Ω̇ + Ω × ω),
//! applied as a couple. Both are exact (no small-angle assumption). On straight, level track
//! at constant speed every term is zero and no such element is built, so straight runs are
//! unchanged bit for bit.

use std::cell::Cell;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use monorail_dynamics::{ElementInput, ElementStiffness, MarkerId, UserElement, Wrench};
use monorail_track::Route;
use nalgebra::{Matrix3, Vector3};

use crate::error::VehicleError;

/// One phase of a [`SpeedProfile`]: from `start_s` on, change the speed at `rate_m_per_s2`
/// until `target_m_per_s` is reached, then hold it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedPhase {
    /// Time the phase starts, s (after the previous phase's start).
    pub start_s: f64,
    /// Speed to reach, m/s (≥ 0).
    pub target_m_per_s: f64,
    /// |acceleration| towards the target, m/s² (> 0).
    pub rate_m_per_s2: f64,
}

/// A piece of constant acceleration of the resolved profile.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ramp {
    t0: f64,
    v0: f64,
    s0: f64,
    a: f64,
}

/// The reference speed of a run: an initial speed and phases of constant acceleration or
/// deceleration (horizontal station speed ṡ₀, m/s).
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedProfile {
    initial_m_per_s: f64,
    phases: Vec<SpeedPhase>,
    ramps: Vec<Ramp>,
}

impl SpeedProfile {
    /// Constant speed.
    pub fn constant(speed_m_per_s: f64) -> Result<SpeedProfile, VehicleError> {
        SpeedProfile::new(speed_m_per_s, Vec::new())
    }

    /// An initial speed and phases (validated: speeds ≥ 0 and finite, rates > 0, phase starts
    /// non-negative and increasing; `phases[k]` is named `speed.phases[k]` in errors).
    pub fn new(
        initial_m_per_s: f64,
        phases: Vec<SpeedPhase>,
    ) -> Result<SpeedProfile, VehicleError> {
        let invalid = |field: String, value: f64, reason: &'static str| {
            VehicleError::InvalidField { field, value, reason }
        };
        if !(initial_m_per_s.is_finite() && initial_m_per_s > 0.0) {
            return Err(invalid(
                "speed.initial_m_per_s".to_owned(),
                initial_m_per_s,
                "must be positive and finite",
            ));
        }
        let mut previous_start = 0.0;
        for (k, phase) in phases.iter().enumerate() {
            if !(phase.start_s.is_finite() && phase.start_s >= previous_start) {
                return Err(invalid(
                    format!("speed.phases[{k}].start_s"),
                    phase.start_s,
                    "must be finite, non-negative and not before the previous phase",
                ));
            }
            if !(phase.target_m_per_s.is_finite() && phase.target_m_per_s > 0.0) {
                return Err(invalid(
                    format!("speed.phases[{k}].target_m_per_s"),
                    phase.target_m_per_s,
                    "must be positive and finite (the tyre model needs a rolling speed)",
                ));
            }
            if !(phase.rate_m_per_s2.is_finite() && phase.rate_m_per_s2 > 0.0) {
                return Err(invalid(
                    format!("speed.phases[{k}].rate_m_per_s2"),
                    phase.rate_m_per_s2,
                    "must be positive and finite",
                ));
            }
            previous_start = phase.start_s;
        }
        // Replay the phases in time order: each ramp runs until its target is reached or the
        // next phase starts, whichever comes first; speed and distance stay continuous.
        let mut resolved = vec![Ramp { t0: 0.0, v0: initial_m_per_s, s0: 0.0, a: 0.0 }];
        let mut next_phase = 0;
        let mut target: Option<f64> = None;
        loop {
            let last = *resolved.last().expect("invariant: non-empty");
            let phase_start = phases.get(next_phase).map(|p| p.start_s);
            let reach = target.map(|v| last.t0 + (v - last.v0) / last.a);
            let (t_event, starts_phase) = match (phase_start, reach) {
                (Some(p), Some(r)) if r <= p => (r, false),
                (Some(p), _) => (p, true),
                (None, Some(r)) => (r, false),
                (None, None) => break,
            };
            let tau = t_event - last.t0;
            let v = last.v0 + last.a * tau;
            let s = last.s0 + last.v0 * tau + 0.5 * last.a * tau * tau;
            if starts_phase {
                let phase = &phases[next_phase];
                let dv = phase.target_m_per_s - v;
                let a = if dv == 0.0 { 0.0 } else { dv.signum() * phase.rate_m_per_s2 };
                resolved.push(Ramp { t0: t_event, v0: v, s0: s, a });
                target = (a != 0.0).then_some(phase.target_m_per_s);
                next_phase += 1;
            } else {
                let v = target.expect("invariant: a reach event has a target");
                resolved.push(Ramp { t0: t_event, v0: v, s0: s, a: 0.0 });
                target = None;
            }
        }
        Ok(SpeedProfile { initial_m_per_s, phases, ramps: resolved })
    }

    /// True when the speed never changes.
    pub fn is_constant(&self) -> bool {
        self.ramps.iter().all(|r| r.a == 0.0)
    }

    /// The initial speed, m/s.
    pub fn initial_m_per_s(&self) -> f64 {
        self.initial_m_per_s
    }

    /// The phases as given.
    pub fn phases(&self) -> &[SpeedPhase] {
        &self.phases
    }

    /// (speed m/s, acceleration m/s², distance m since t = 0) at `time_s`.
    #[inline]
    pub fn at(&self, time_s: f64) -> (f64, f64, f64) {
        let idx = self.ramps.partition_point(|r| r.t0 <= time_s).saturating_sub(1);
        let r = &self.ramps[idx];
        let tau = time_s - r.t0;
        (r.v0 + r.a * tau, r.a, r.s0 + r.v0 * tau + 0.5 * r.a * tau * tau)
    }

    /// Largest speed reached, m/s.
    pub fn max_speed_m_per_s(&self) -> f64 {
        self.ramps.iter().map(|r| r.v0).fold(self.initial_m_per_s, f64::max)
    }
}

/// The frame's state at one instant (see the module docs; frame axes unless said otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameState {
    /// Time, s.
    pub time_s: f64,
    /// Reference station s₀, m.
    pub station_m: f64,
    /// Distance travelled since t = 0, m (the irregularity coordinate of the frame origin).
    pub distance_m: f64,
    /// Horizontal speed ṡ₀, m/s.
    pub speed_m_per_s: f64,
    /// s̈₀, m/s².
    pub acceleration_m_per_s2: f64,
    /// Centreline point C(s₀), route coordinates (X, Y, Z), m.
    pub origin_m: [f64; 3],
    /// cos ψ(s₀).
    pub cos_heading: f64,
    /// sin ψ(s₀).
    pub sin_heading: f64,
    /// Curvature κ(s₀), 1/m.
    pub curvature_per_m: f64,
    /// Grade g(s₀).
    pub grade: f64,
    /// Cant φ(s₀), rad.
    pub cant_rad: f64,
    /// Origin acceleration a_O, m/s².
    pub origin_acceleration_m_per_s2: [f64; 3],
    /// Yaw rate Ω, rad/s.
    pub yaw_rate_rad_per_s: f64,
    /// dΩ/dt, rad/s².
    pub yaw_acceleration_rad_per_s2: f64,
}

/// Unique identity of a [`FrameMotion`], for the per-thread frame cache.
static NEXT_FRAME_ID: AtomicU64 = AtomicU64::new(1);

thread_local! {
    /// The last frame state computed on this thread, keyed by frame identity and time. A frame
    /// state is a pure function of (frame, time), so the cache can never be stale.
    static FRAME_CACHE: Cell<(u64, FrameState)> = const { Cell::new((0, FrameState {
        time_s: f64::NAN, station_m: 0.0, distance_m: 0.0, speed_m_per_s: 0.0,
        acceleration_m_per_s2: 0.0, origin_m: [0.0; 3], cos_heading: 1.0, sin_heading: 0.0,
        curvature_per_m: 0.0, grade: 0.0, cant_rad: 0.0, origin_acceleration_m_per_s2: [0.0; 3],
        yaw_rate_rad_per_s: 0.0, yaw_acceleration_rad_per_s2: 0.0,
    })) };
}

/// The route, where the vehicle starts on it, and its speed profile: the motion of the frame.
#[derive(Debug)]
pub struct FrameMotion {
    id: u64,
    route: Arc<Route>,
    start_station_m: f64,
    profile: SpeedProfile,
}

impl Clone for FrameMotion {
    fn clone(&self) -> Self {
        // Same motion: the same identity is correct (the state is a function of it and time).
        FrameMotion {
            id: self.id,
            route: self.route.clone(),
            start_station_m: self.start_station_m,
            profile: self.profile.clone(),
        }
    }
}

impl PartialEq for FrameMotion {
    fn eq(&self, other: &Self) -> bool {
        self.route == other.route
            && self.start_station_m == other.start_station_m
            && self.profile == other.profile
    }
}

impl FrameMotion {
    /// The frame starting at `start_station_m` on `route` and moving with `profile`.
    pub fn new(route: Arc<Route>, start_station_m: f64, profile: SpeedProfile) -> FrameMotion {
        FrameMotion {
            id: NEXT_FRAME_ID.fetch_add(1, Ordering::Relaxed),
            route,
            start_station_m,
            profile,
        }
    }

    /// The route.
    pub fn route(&self) -> &Route {
        &self.route
    }

    /// The shared route.
    pub fn route_arc(&self) -> &Arc<Route> {
        &self.route
    }

    /// The station of the frame origin at t = 0, m.
    pub fn start_station_m(&self) -> f64 {
        self.start_station_m
    }

    /// The speed profile.
    pub fn profile(&self) -> &SpeedProfile {
        &self.profile
    }

    /// The frame's state at `time_s` (the last state computed is cached per thread: a pure
    /// function of the frame and the time, it can never be stale).
    #[inline]
    pub fn state(&self, time_s: f64) -> FrameState {
        let (id, cached) = FRAME_CACHE.get();
        if id == self.id && cached.time_s == time_s {
            return cached;
        }
        let state = self.compute(time_s);
        FRAME_CACHE.set((self.id, state));
        state
    }

    fn compute(&self, time_s: f64) -> FrameState {
        let (v, a, distance) = self.profile.at(time_s);
        let station = self.start_station_m + distance;
        let r = self.route.sample(station);
        let kappa = r.curvature_per_m;
        FrameState {
            time_s,
            station_m: station,
            distance_m: distance,
            speed_m_per_s: v,
            acceleration_m_per_s2: a,
            origin_m: [r.x_m, r.y_m, r.z_m],
            cos_heading: r.cos_heading,
            sin_heading: r.sin_heading,
            curvature_per_m: kappa,
            grade: r.grade,
            cant_rad: r.cant_rad,
            origin_acceleration_m_per_s2: [
                a,
                v * v * kappa,
                a * r.grade + v * v * r.grade_rate_per_m,
            ],
            yaw_rate_rad_per_s: v * kappa,
            yaw_acceleration_rad_per_s2: a * kappa + v * v * r.curvature_rate_per_m2,
        }
    }
}

/// The local track at one station, in frame axes: centreline point, tangent, lateral and up
/// unit vectors of the (graded, canted) cross-section, and the station.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LocalTrack {
    /// Centreline point, frame coordinates, m.
    pub(crate) point_m: Vector3<f64>,
    /// Unit tangent (with grade).
    pub(crate) tangent: Vector3<f64>,
    /// Horizontal unit tangent.
    pub(crate) tangent_h: Vector3<f64>,
    /// Cross-section lateral unit vector (left; canted).
    pub(crate) lateral: Vector3<f64>,
    /// Cross-section up unit vector (graded, canted).
    pub(crate) up: Vector3<f64>,
}

impl LocalTrack {
    /// The track at station `s_m` seen from the frame in state `frame`.
    #[inline]
    pub(crate) fn at(route: &Route, frame: &FrameState, s_m: f64) -> LocalTrack {
        let r = route.sample(s_m);
        let (c0, s0) = (frame.cos_heading, frame.sin_heading);
        let dx = r.x_m - frame.origin_m[0];
        let dy = r.y_m - frame.origin_m[1];
        let point_m =
            Vector3::new(c0 * dx + s0 * dy, -s0 * dx + c0 * dy, r.z_m - frame.origin_m[2]);
        // Relative heading Δψ without trigonometry.
        let cd = r.cos_heading * c0 + r.sin_heading * s0;
        let sd = r.sin_heading * c0 - r.cos_heading * s0;
        let g = r.grade;
        let inv = 1.0 / (1.0 + g * g).sqrt();
        let tangent = Vector3::new(cd * inv, sd * inv, g * inv);
        let lateral0 = Vector3::new(-sd, cd, 0.0);
        let up0 = Vector3::new(-g * cd * inv, -g * sd * inv, inv);
        // Cant: the cross-section turns by −φ about the tangent (positive cant raises the
        // right side and tilts "up" towards +lateral, into a left curve).
        let (sp, cp) = r.cant_rad.sin_cos();
        LocalTrack {
            point_m,
            tangent,
            tangent_h: Vector3::new(cd, sd, 0.0),
            lateral: cp * lateral0 - sp * up0,
            up: sp * lateral0 + cp * up0,
        }
    }
}

/// The inertia loads of one body in the moving frame (module docs), a user element between a
/// ground marker and a marker at the body's centre of mass.
#[derive(Debug, Clone)]
pub struct FrameInertia {
    ground: MarkerId,
    centre: MarkerId,
    mass_kg: f64,
    /// Inertia about the centre of mass, body axes, kg·m².
    inertia_kg_m2: Matrix3<f64>,
    frame: Arc<FrameMotion>,
}

impl FrameInertia {
    pub(crate) fn new(
        ground: MarkerId,
        centre: MarkerId,
        mass_kg: f64,
        inertia_kg_m2: Matrix3<f64>,
        frame: Arc<FrameMotion>,
    ) -> FrameInertia {
        FrameInertia { ground, centre, mass_kg, inertia_kg_m2, frame }
    }

    /// The markers (ground, body centre of mass).
    pub fn markers(&self) -> [MarkerId; 2] {
        [self.ground, self.centre]
    }

    /// The inertia wrench on the body for its kinematics at `time_s` (module docs).
    #[inline]
    pub fn evaluate(&self, input: &ElementInput<'_>) -> Wrench {
        let f = self.frame.state(input.time_s);
        let body = input.marker_j;
        let r = body.position_m;
        let v = body.velocity_m_per_s;
        let w = f.yaw_rate_rad_per_s;
        let w_dot = f.yaw_acceleration_rad_per_s2;
        let a_o = Vector3::from(f.origin_acceleration_m_per_s2);
        // Ω̇ × r + Ω × (Ω × r) + 2 Ω × v with Ω = w ẑ.
        let transport = a_o
            + Vector3::new(
                -w_dot * r.y - w * w * r.x - 2.0 * w * v.y,
                w_dot * r.x - w * w * r.y + 2.0 * w * v.x,
                0.0,
            );
        let force_n = -self.mass_kg * transport;
        // Rotation, in body axes: ΔT = ω×Jω − ω_A×Jω_A − J(Ω̇ + Ω×ω).
        let rot = &body.rotation;
        let omega = rot.tr_mul(&body.angular_velocity_rad_per_s);
        let z_body = Vector3::new(rot[(2, 0)], rot[(2, 1)], rot[(2, 2)]);
        let big_omega = w * z_body;
        let omega_abs = omega + big_omega;
        let j = &self.inertia_kg_m2;
        let delta = omega.cross(&(j * omega))
            - omega_abs.cross(&(j * omega_abs))
            - j * (w_dot * z_body + big_omega.cross(&omega));
        Wrench { force_n, moment_nm: rot * delta, point_m: r }
    }
}

/// The user elements of the vehicle: the 24 tyre contacts and, on a route, one inertia element
/// per body and the speed controller.
#[derive(Debug, Clone)]
pub enum VehicleElement {
    /// A tyre pressing on a guideway surface.
    Tyre(crate::TyreContact),
    /// The moving frame's inertia loads on one body.
    Frame(FrameInertia),
    /// The speed controller that drives and brakes the wheels (drive.rs).
    Drive(crate::DriveController),
}

impl VehicleElement {
    /// The tyre contact, if this is one.
    #[inline]
    pub fn as_tyre(&self) -> Option<&crate::TyreContact> {
        match self {
            VehicleElement::Tyre(t) => Some(t),
            VehicleElement::Frame(_) | VehicleElement::Drive(_) => None,
        }
    }

    /// The tyre contact (the first 24 elements are the tyres).
    ///
    /// # Panics
    /// If this element is not a tyre (an invariant of the vehicle's element order).
    #[inline]
    pub fn tyre(&self) -> &crate::TyreContact {
        self.as_tyre().expect("invariant: the vehicle's first user elements are its tyres")
    }
}

impl UserElement for VehicleElement {
    fn markers(&self) -> [MarkerId; 2] {
        match self {
            VehicleElement::Tyre(t) => t.markers(),
            VehicleElement::Frame(f) => f.markers(),
            VehicleElement::Drive(d) => d.markers(),
        }
    }

    #[inline]
    fn evaluate(&self, input: &ElementInput<'_>, extra_state_derivatives: &mut [f64]) -> Wrench {
        match self {
            VehicleElement::Tyre(t) => t.evaluate(input, extra_state_derivatives),
            VehicleElement::Frame(f) => f.evaluate(input),
            VehicleElement::Drive(d) => d.evaluate(input, extra_state_derivatives),
        }
    }

    fn stiffness(&self) -> ElementStiffness {
        match self {
            VehicleElement::Tyre(t) => t.stiffness(),
            VehicleElement::Frame(_) => ElementStiffness::ZERO,
            VehicleElement::Drive(d) => d.stiffness(),
        }
    }
}
