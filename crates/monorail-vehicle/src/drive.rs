//! Traction and braking through the wheels on a route (docs/method.md §1.7).
//!
//! On a route the car is not held on its schedule by a spring to the moving frame: a speed
//! controller in the car commands a total longitudinal wheel force F, and the motors put the
//! torque T = (F/n)·(R − δ) on each of the n driving wheels through their gearboxes; the
//! gearbox takes the reaction −T about the axle, and its bushings pass it on. The controller
//! measures the lag x of the leading bogie frame behind its place in the moving frame (its
//! station error, m; the bogie carries the motors, so sensor and actuator are collocated:
//! sensing the hung car body instead, behind its longitudinal suspension, makes the loop
//! unstable at about 1.4 Hz) and its rate, and adds a feed-forward of the whole vehicle's
//! mass M on the schedule:
//!
//! F_cmd = M·(s̈₀ + g·γ₀/√(1 + γ₀²)) − k_p·x − k_d·ẋ − k_i·∫x dt,
//!
//! with γ₀ the grade at the frame origin. The motors follow F_cmd with the first-order lag
//! τ·Ḟ = F_cmd − F of their current loop. F and ∫x are two extra states of the system. The
//! gains place the closed loop of the rigid car (M ẍ = F − M(…)) at [`DRIVE_BANDWIDTH_HZ`]
//! with damping [`DRIVE_DAMPING_RATIO`], and the integral action an octave lower, so that the
//! rolling resistance of the 24 tyres and the grade leave no steady lag; the whole loop is far
//! below the suspension's longitudinal modes (traction rods, gearbox bushings: several Hz).

use std::sync::Arc;

use monorail_dynamics::{
    ElementInput, ElementStiffness, MarkerId, STANDARD_GRAVITY_M_PER_S2, Wrench,
};

use crate::frame::FrameMotion;

/// Closed-loop bandwidth of the speed controller, Hz.
pub const DRIVE_BANDWIDTH_HZ: f64 = 0.3;
/// Damping ratio of the speed controller's closed loop.
pub const DRIVE_DAMPING_RATIO: f64 = 0.9;
/// Time constant of the motors' torque (current-loop) response, s.
pub const MOTOR_TIME_CONSTANT_S: f64 = 0.05;

/// Where a driving wheel finds the commanded force and its share of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DriveLink {
    /// Extra-state index of the motor force F, N.
    pub(crate) force_state: usize,
    /// This wheel's share of F (1/n).
    pub(crate) share: f64,
}

/// The speed controller: a user element between a ground marker at the leading bogie frame's
/// nominal centre of gravity (fixed in the moving frame) and a marker on that frame there. It
/// exerts no load itself; it writes the rates of its two extra states (module docs).
#[derive(Debug, Clone)]
pub struct DriveController {
    ground: MarkerId,
    sensed: MarkerId,
    frame: Arc<FrameMotion>,
    mass_kg: f64,
    force_state: usize,
    integral_state: usize,
    k_p_n_per_m: f64,
    k_d_n_s_per_m: f64,
    k_i_n_per_m_s: f64,
}

impl DriveController {
    /// The controller of a vehicle of total mass `mass_kg` (module docs for the gains).
    pub(crate) fn new(
        (ground, sensed): (MarkerId, MarkerId),
        frame: Arc<FrameMotion>,
        mass_kg: f64,
        (force_state, integral_state): (usize, usize),
    ) -> DriveController {
        let omega = std::f64::consts::TAU * DRIVE_BANDWIDTH_HZ;
        DriveController {
            ground,
            sensed,
            frame,
            mass_kg,
            force_state,
            integral_state,
            k_p_n_per_m: mass_kg * omega * omega,
            k_d_n_s_per_m: 2.0 * DRIVE_DAMPING_RATIO * mass_kg * omega,
            k_i_n_per_m_s: mass_kg * omega * omega * omega / 8.0,
        }
    }

    /// The markers (ground, leading bogie frame).
    pub fn markers(&self) -> [MarkerId; 2] {
        [self.ground, self.sensed]
    }

    /// Extra-state indices (motor force N, lag integral m·s).
    pub fn states(&self) -> (usize, usize) {
        (self.force_state, self.integral_state)
    }

    /// Integral gain k_i, N/(m·s).
    pub fn integral_gain_n_per_m_s(&self) -> f64 {
        self.k_i_n_per_m_s
    }

    /// The feed-forward M·(s̈₀ + g·γ₀/√(1 + γ₀²)) at `time_s`, N.
    pub fn feed_forward_n(&self, time_s: f64) -> f64 {
        let f = self.frame.state(time_s);
        let g = f.grade;
        self.mass_kg
            * (f.acceleration_m_per_s2 + STANDARD_GRAVITY_M_PER_S2 * g / (1.0 + g * g).sqrt())
    }

    /// The commanded force F_cmd for the sensed bogie's lag `lag_m` and rate `lag_rate_m_per_s`
    /// and the integral state `integral_m_s`, N.
    pub fn command_n(
        &self,
        time_s: f64,
        lag_m: f64,
        lag_rate_m_per_s: f64,
        integral_m_s: f64,
    ) -> f64 {
        self.feed_forward_n(time_s)
            - self.k_p_n_per_m * lag_m
            - self.k_d_n_s_per_m * lag_rate_m_per_s
            - self.k_i_n_per_m_s * integral_m_s
    }

    /// Writes the rates of the two states; no load.
    #[inline]
    pub fn evaluate(
        &self,
        input: &ElementInput<'_>,
        extra_state_derivatives: &mut [f64],
    ) -> Wrench {
        let lag = input.marker_j.position_m.x - input.marker_i.position_m.x;
        let rate = input.marker_j.velocity_m_per_s.x - input.marker_i.velocity_m_per_s.x;
        let integral = input.extra_states[self.integral_state];
        let force = input.extra_states[self.force_state];
        let command = self.command_n(input.time_s, lag, rate, integral);
        extra_state_derivatives[self.force_state] += (command - force) / MOTOR_TIME_CONSTANT_S;
        extra_state_derivatives[self.integral_state] += lag;
        Wrench { point_m: input.marker_j.position_m, ..Wrench::ZERO }
    }

    /// No stiffness of its own (the loop is slow next to the integration step).
    pub fn stiffness(&self) -> ElementStiffness {
        ElementStiffness::ZERO
    }
}
