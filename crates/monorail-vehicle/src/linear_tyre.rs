//! The linear-tyre option (`run.linear_tyres`): every Fiala contact replaced by its exact
//! linearisation at the static equilibrium, so that another multibody code can integrate the
//! same equations from an exported description (docs/validation.md).
//!
//! # The law
//! At the equilibrium state the contact element of tyre k sees the wheel-centre kinematics
//! c₀ (position), R₀ (orientation), v = ω = 0 (at rest in the moving frame) and its spin Ω₀
//! (free rolling). The linear contact acts on the carrier at the **wheel centre** (a point fixed
//! on the carrier) with a force F and a moment M about that point, ground axes, and drives the
//! spin with Ω̇:
//! ```text
//! [F; M; Ω̇] = [F₀; M₀; Ω̇₀] + J · u,    u = [c − c₀, θ, v, ω, Ω − Ω₀]   (13 inputs)
//! ```
//! with θ the rotation vector of R·R₀ᵀ (ground axes), v the centre velocity and ω the carrier's
//! angular velocity (ground axes), and `[F₀; M₀; Ω̇₀]` the Fiala element's load at the
//! equilibrium (its force at the contact point moved to the centre: M₀ = (p − c) × F + M_p).
//! J (7 × 13) is the central finite-difference Jacobian of the Fiala element's load at the
//! equilibrium with steps [`FD_STEP`] (m, rad, m/s, rad/s; the spin 1e-6·max(1, |Ω₀|) rad/s).
//! Because the contact's load is smooth there (the radial force linear in δ and δ̇, the slips
//! linear in the velocities and spin, far below saturation), the central difference is exact
//! to O(step²·third derivative) plus round-off ε·|F|/step ≈ 1e-16·2·10⁴/1e-6 ≈ 2e-6 N/m on
//! stiffnesses of 10⁵–10⁶ N/m: about 1e-11 relative.
//!
//! A model with linear tyres therefore has exactly the same linearisation at equilibrium as the
//! Fiala model (the linearised system of the multibody core sees the same load derivatives), so
//! its modes agree to the finite-difference precision of the two linearisations; off the
//! equilibrium the linear contact neither loses contact nor saturates.
//!
//! # Track input
//! A prescribed profile of one surface ([`RailProfile`]: value u and slope u′ along the track
//! coordinate, added to the surface exactly as its irregularity is) enters the linear law
//! through a second Jacobian, the derivatives of the Fiala load with respect to the surface's
//! value and slope under a wheel held at its equilibrium state:
//! ```text
//! [F; M; Ω̇] = load0 + J·u + J_r·[u(x); u′(x)],   x = V·t + c₀ₓ
//! ```
//! (central differences with steps [`FD_STEP`] m and rad, [`LinearContact::rail_jacobian`]).
//! The value column is the surface moving under the wheel (for a running surface, to first
//! order the wheel centre moving by −u along the normal); the slope column holds what the
//! rail-displacement picture misses at first order: the tilted normal turns the equilibrium
//! radial load F_r0 by u′ (a rolling force −F_r0·u′ on a running surface, about 24 kN × u′
//! per driving wheel) and the material moving at V over the slope raises the surface under
//! the wheel at V·u′ (the deflection rate). The profile is evaluated at the equilibrium
//! centre's track position: the displacement of the centre along x changes the argument by
//! a first-order amount that multiplies a first-order u′, a second-order term.
//!
//! The per-axis values written by the export are J's entries in the contact frame
//! ([`LinearContact::axis_stiffness_n_per_m`], [`LinearContact::axis_damping_n_s_per_m`]).

use nalgebra::{Matrix3, Rotation3, SMatrix, Vector3};

use monorail_dynamics::{ElementInput, MarkerKinematics, Wrench};

use crate::contact::{TyreContact, TyreSample};
use crate::error::VehicleError;
use crate::model::VehicleModel;

/// Finite-difference step of the contact linearisation (m, rad, m/s, rad/s).
pub const FD_STEP: f64 = 1e-6;

/// Number of inputs of the linear law (`u` in the module docs).
pub const N_INPUTS: usize = 13;

/// Number of outputs of the linear law (force 3, moment 3, spin acceleration).
pub const N_OUTPUTS: usize = 7;

/// One tyre contact linearised at the static equilibrium (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearContact {
    /// Wheel-centre position at equilibrium c₀, m (moving frame).
    pub centre_m: Vector3<f64>,
    /// Carrier orientation at equilibrium R₀ (ground axes).
    pub rotation: Matrix3<f64>,
    /// Spin at equilibrium Ω₀, rad/s.
    pub spin_rad_per_s: f64,
    /// Load at equilibrium: force (N), moment about the wheel centre (N·m), ground axes, and
    /// spin acceleration (rad/s²).
    pub load0: [f64; N_OUTPUTS],
    /// J: row = output, column = input (module docs).
    pub jacobian: SMatrix<f64, N_OUTPUTS, N_INPUTS>,
    /// The equilibrium contact point, m (moving frame).
    pub contact_point_m: Vector3<f64>,
    /// Contact frame at equilibrium, ground axes: radial e_r (surface normal towards the
    /// wheel), rolling e_x, axial e_y.
    pub frame: [Vector3<f64>; 3],
    /// Radial deflection at equilibrium, m.
    pub deflection_m: f64,
    /// J_r: row = output, columns = the surface's value u (m) and slope u′ (module docs).
    pub rail_jacobian: SMatrix<f64, N_OUTPUTS, 2>,
}

/// A deterministic profile prescribed on one guideway surface, in closed form along the track
/// coordinate x (m): a surface displacement along +z (running surfaces) or +y (side walls), the
/// irregularity's sign convention, added to the surface's irregularity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RailProfile {
    /// A 1 − cos bump: u = H/2·(1 − cos(2π s/L)) for 0 ≤ s = x − x_s ≤ L, else 0.
    Bump {
        /// Start x_s, m (track coordinate).
        start_m: f64,
        /// Length L, m.
        length_m: f64,
        /// Height H, m.
        height_m: f64,
    },
    /// A linear sweep in wavenumber: u = A·sin φ(s), φ = 2π(k₀s + (k₁ − k₀)s²/(2L)) for
    /// 0 ≤ s = x − x_s ≤ L, else 0; at the running speed V a wheel sees the frequency sweep
    /// linearly from V·k₀ to V·k₁ over L/V.
    SweptSine {
        /// Start x_s, m (track coordinate).
        start_m: f64,
        /// Sweep length L, m.
        length_m: f64,
        /// Amplitude A, m.
        amplitude_m: f64,
        /// Wavenumber at the start k₀, 1/m.
        start_wavenumber_per_m: f64,
        /// Wavenumber at the end k₁, 1/m.
        end_wavenumber_per_m: f64,
    },
    /// A uniform offset and slope everywhere (used to linearise the contact in them).
    Uniform {
        /// Surface displacement, m.
        value_m: f64,
        /// Slope du/dx.
        slope: f64,
    },
}

impl RailProfile {
    /// Value (m) and slope du/dx at track coordinate `x_m`.
    pub fn sample(&self, x_m: f64) -> (f64, f64) {
        use std::f64::consts::TAU;
        match *self {
            RailProfile::Bump { start_m, length_m, height_m } => {
                let s = x_m - start_m;
                if !(0.0..=length_m).contains(&s) {
                    return (0.0, 0.0);
                }
                let (sin, cos) = (TAU * s / length_m).sin_cos();
                (0.5 * height_m * (1.0 - cos), 0.5 * height_m * TAU / length_m * sin)
            }
            RailProfile::SweptSine {
                start_m,
                length_m,
                amplitude_m,
                start_wavenumber_per_m: k0,
                end_wavenumber_per_m: k1,
            } => {
                let s = x_m - start_m;
                if !(0.0..=length_m).contains(&s) {
                    return (0.0, 0.0);
                }
                let phase = TAU * (k0 * s + (k1 - k0) * s * s / (2.0 * length_m));
                let rate = TAU * (k0 + (k1 - k0) * s / length_m);
                let (sin, cos) = phase.sin_cos();
                (amplitude_m * sin, amplitude_m * cos * rate)
            }
            RailProfile::Uniform { value_m, slope } => (value_m, slope),
        }
    }
}

impl LinearContact {
    /// Linearises `contact` at the wheel kinematics `wheel` (at rest) and spin Ω₀, with
    /// `ground` the kinematics of its ground marker and `extra` the system's extra states.
    pub(crate) fn linearise(
        contact: &TyreContact,
        ground: &MarkerKinematics,
        wheel: &MarkerKinematics,
        extra: &[f64],
    ) -> LinearContact {
        let spin0 = extra[contact.spin_state()];
        let spin_step = FD_STEP * spin0.abs().max(1.0);
        let mut extra_work = extra.to_vec();
        let mut rates = vec![0.0; extra.len()];
        let mut load = |u: &[f64; N_INPUTS]| -> [f64; N_OUTPUTS] {
            let k = perturbed(wheel, u);
            extra_work[contact.spin_state()] = spin0 + u[12];
            rates.fill(0.0);
            let input = ElementInput {
                time_s: 0.0,
                marker_i: ground,
                marker_j: &k,
                extra_states: &extra_work,
            };
            let w = contact.evaluate(&input, &mut rates);
            load_vector(&w, &k.position_m, rates[contact.spin_state()])
        };
        let load0 = load(&[0.0; N_INPUTS]);
        let mut jacobian = SMatrix::<f64, N_OUTPUTS, N_INPUTS>::zeros();
        for col in 0..N_INPUTS {
            let step = if col == 12 { spin_step } else { FD_STEP };
            let mut u = [0.0; N_INPUTS];
            u[col] = step;
            let plus = load(&u);
            u[col] = -step;
            let minus = load(&u);
            for row in 0..N_OUTPUTS {
                jacobian[(row, col)] = (plus[row] - minus[row]) / (2.0 * step);
            }
        }
        let mut rail_jacobian = SMatrix::<f64, N_OUTPUTS, 2>::zeros();
        for col in 0..2 {
            let mut shifted = contact.clone();
            let mut at = |h: f64| {
                let (value_m, slope) = if col == 0 { (h, 0.0) } else { (0.0, h) };
                shifted.set_profile(Some(RailProfile::Uniform { value_m, slope }));
                rates.fill(0.0);
                let input = ElementInput {
                    time_s: 0.0,
                    marker_i: ground,
                    marker_j: wheel,
                    extra_states: extra,
                };
                let w = shifted.evaluate(&input, &mut rates);
                load_vector(&w, &wheel.position_m, rates[contact.spin_state()])
            };
            let plus = at(FD_STEP);
            let minus = at(-FD_STEP);
            for row in 0..N_OUTPUTS {
                rail_jacobian[(row, col)] = (plus[row] - minus[row]) / (2.0 * FD_STEP);
            }
        }
        let state = contact.state(0.0, wheel, spin0);
        LinearContact {
            centre_m: wheel.position_m,
            rotation: wheel.rotation,
            spin_rad_per_s: spin0,
            load0,
            jacobian,
            contact_point_m: state.point_m,
            frame: [state.radial, state.rolling, state.axial],
            deflection_m: state.deflection_m,
            rail_jacobian,
        }
    }

    /// The input vector u of the law for the wheel kinematics `wheel` and spin Ω.
    pub fn inputs(&self, wheel: &MarkerKinematics, spin_rad_per_s: f64) -> [f64; N_INPUTS] {
        let dc = wheel.position_m - self.centre_m;
        let theta = Rotation3::from_matrix_unchecked(wheel.rotation * self.rotation.transpose())
            .scaled_axis();
        let v = wheel.velocity_m_per_s;
        let w = wheel.angular_velocity_rad_per_s;
        [
            dc.x,
            dc.y,
            dc.z,
            theta.x,
            theta.y,
            theta.z,
            v.x,
            v.y,
            v.z,
            w.x,
            w.y,
            w.z,
            spin_rad_per_s - self.spin_rad_per_s,
        ]
    }

    /// The load `[F; M; Ω̇]` for inputs `u`.
    pub fn load(&self, u: &[f64; N_INPUTS]) -> [f64; N_OUTPUTS] {
        let mut out = self.load0;
        for (row, value) in out.iter_mut().enumerate() {
            for (col, x) in u.iter().enumerate() {
                *value += self.jacobian[(row, col)] * x;
            }
        }
        out
    }

    /// The wrench on the carrier (at the wheel centre) and the spin acceleration, as the
    /// contact element evaluates it with this option on; `rail` is the prescribed profile's
    /// (value m, slope) under the wheel (module docs).
    pub(crate) fn evaluate(
        &self,
        wheel: &MarkerKinematics,
        spin_rad_per_s: f64,
        rail: (f64, f64),
    ) -> (Wrench, f64, TyreSample) {
        let mut out = self.load(&self.inputs(wheel, spin_rad_per_s));
        if rail != (0.0, 0.0) {
            for (row, value) in out.iter_mut().enumerate() {
                *value +=
                    self.rail_jacobian[(row, 0)] * rail.0 + self.rail_jacobian[(row, 1)] * rail.1;
            }
        }
        let force = Vector3::new(out[0], out[1], out[2]);
        let [radial, rolling, axial] = self.frame;
        let sample = TyreSample {
            deflection_m: self.deflection_m - (wheel.position_m - self.centre_m).dot(&radial),
            radial_force_n: force.dot(&radial),
            rolling_force_n: force.dot(&rolling),
            axial_force_n: force.dot(&axial),
            sx: 0.0,
            sy: 0.0,
        };
        (
            Wrench {
                force_n: force,
                moment_nm: Vector3::new(out[3], out[4], out[5]),
                point_m: wheel.position_m,
            },
            out[6],
            sample,
        )
    }

    /// Stiffness of the contact along contact axis `a` (0 radial, 1 rolling, 2 axial) for a
    /// displacement of the wheel centre along it, N/m: −e_aᵀ (∂F/∂c) e_a.
    pub fn axis_stiffness_n_per_m(&self, a: usize) -> f64 {
        let e = self.frame[a];
        -(e.transpose() * self.block(0, 0) * e)[(0, 0)]
    }

    /// Damping of the contact along contact axis `a` for a velocity of the wheel centre along
    /// it, N·s/m: −e_aᵀ (∂F/∂v) e_a.
    pub fn axis_damping_n_s_per_m(&self, a: usize) -> f64 {
        let e = self.frame[a];
        -(e.transpose() * self.block(0, 6) * e)[(0, 0)]
    }

    /// The 3 × 3 block of J at output row `row` and input column `col`.
    pub fn block(&self, row: usize, col: usize) -> Matrix3<f64> {
        self.jacobian.fixed_view::<3, 3>(row, col).into_owned()
    }
}

/// The outputs of the linearisation: the wrench's force and its moment about `centre_m`
/// (ground axes), then the spin state's rate `spin_rate`.
fn load_vector(w: &Wrench, centre_m: &Vector3<f64>, spin_rate: f64) -> [f64; N_OUTPUTS] {
    let moment = (w.point_m - centre_m).cross(&w.force_n) + w.moment_nm;
    [w.force_n.x, w.force_n.y, w.force_n.z, moment.x, moment.y, moment.z, spin_rate]
}

/// The wheel kinematics perturbed by u (position, rotation vector in ground axes, velocity,
/// angular velocity; u[12] is the spin and not used here).
fn perturbed(wheel: &MarkerKinematics, u: &[f64; N_INPUTS]) -> MarkerKinematics {
    let rotation = Rotation3::from_scaled_axis(Vector3::new(u[3], u[4], u[5]));
    MarkerKinematics {
        position_m: wheel.position_m + Vector3::new(u[0], u[1], u[2]),
        rotation: rotation.matrix() * wheel.rotation,
        velocity_m_per_s: wheel.velocity_m_per_s + Vector3::new(u[6], u[7], u[8]),
        angular_velocity_rad_per_s: wheel.angular_velocity_rad_per_s
            + Vector3::new(u[9], u[10], u[11]),
    }
}

impl VehicleModel {
    /// Replaces every tyre contact by its linearisation at the equilibrium state `y_eq` (module
    /// docs). Only on straight track at constant speed.
    pub(crate) fn install_linear_tyres(&mut self, y_eq: &[f64]) -> Result<(), VehicleError> {
        if self.frame.is_some() {
            return Err(VehicleError::InvalidField {
                field: "run.linear_tyres".to_owned(),
                value: 1.0,
                reason: "linear tyres are linearised on straight track at constant speed only; \
                         a route moves the equilibrium",
            });
        }
        if self.linear_contact(0).is_some() {
            return Ok(()); // installed at an earlier settle of the same model
        }
        let mbs = &self.system.mbs;
        let extra = &y_eq[mbs.extra_state_offset()..];
        let linear: Vec<LinearContact> = (0..self.tyres.len())
            .map(|k| {
                let contact = mbs.user_elements()[k].tyre();
                let [ground, wheel] = contact.markers();
                let ground = mbs.marker_kinematics(y_eq, ground);
                let wheel = mbs.marker_kinematics(y_eq, wheel);
                LinearContact::linearise(contact, &ground, &wheel, extra)
            })
            .collect();
        let users = self.system.mbs.user_elements_mut();
        for (k, lin) in linear.into_iter().enumerate() {
            match &mut users[k] {
                crate::VehicleElement::Tyre(t) => t.set_linear(lin),
                _ => unreachable!("invariant: the vehicle's first user elements are its tyres"),
            }
        }
        Ok(())
    }

    /// Prescribes `profile` on the guideway surface `surface` for every tyre running on it
    /// (`None` removes it): the Fiala contacts see it as part of the surface, the linear
    /// contacts through their rail Jacobian (module docs). Set it after settling: the
    /// equilibrium and the linearisation are those of the surface without it.
    pub fn set_rail_profile(
        &mut self,
        surface: crate::ContactSurface,
        profile: Option<RailProfile>,
    ) {
        for element in self.system.mbs.user_elements_mut().iter_mut().take(self.tyres.len()) {
            if let crate::VehicleElement::Tyre(t) = element
                && t.surface() == surface
            {
                t.set_profile(profile);
            }
        }
    }

    /// The linear contact of tyre `k` (index into [`VehicleModel::tyres`]), if the model runs
    /// with linear tyres and has been settled.
    pub fn linear_contact(&self, k: usize) -> Option<&LinearContact> {
        self.system.mbs.user_elements().get(k).and_then(|e| e.as_tyre()).and_then(|t| t.linear())
    }

    /// The linearisation of every tyre contact at the equilibrium state `y_eq` (without
    /// changing the model): what the linear-tyre option would install.
    pub fn linearised_contacts(&self, y_eq: &[f64]) -> Vec<LinearContact> {
        let mbs = &self.system.mbs;
        let extra = &y_eq[mbs.extra_state_offset()..];
        (0..self.tyres.len())
            .map(|k| {
                let contact = mbs.user_elements()[k].tyre();
                let [ground, wheel] = contact.markers();
                LinearContact::linearise(
                    contact,
                    &mbs.marker_kinematics(y_eq, ground),
                    &mbs.marker_kinematics(y_eq, wheel),
                    extra,
                )
            })
            .collect()
    }
}
