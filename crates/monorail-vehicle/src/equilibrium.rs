//! Static equilibrium of the running vehicle: the pose at which every body is at rest in the
//! moving frame and every wheel rolls freely at the running speed on a perfect track.
//!
//! The multibody core's Newton solver ([`monorail_dynamics::MultibodySystem::static_equilibrium`]) does the
//! work, with the wheel spins among the unknowns: their residual is the spin acceleration, which
//! vanishes where the rolling force does (free rolling, Ω = V/(R − δ)). All velocities are zero
//! in the moving frame, the track under the vehicle is flat at t = 0 (the irregularities fade
//! in ahead of it), so the residual is exactly the static load balance: gravity, the air
//! springs' levelled preloads, the side wheels' preloads and the elastic forces.
//!
//! Tolerances: every body's net force ≤ [`FORCE_TOLERANCE`] × the vehicle weight, every net
//! moment ≤ the same × weight × 1 m, every spin acceleration ≤ [`SPIN_RATE_TOLERANCE`].

use crate::error::VehicleError;
use crate::model::VehicleModel;
use monorail_dynamics::EquilibriumConfig;

/// Residual tolerance relative to the vehicle weight (N per N; moments per N·m).
pub const FORCE_TOLERANCE: f64 = 1e-10;

/// Largest spin acceleration accepted at equilibrium, rad/s². Round-off in the rolling force
/// (about 1e-16 × 2·10⁴ N × 0.4 m over 0.4–17 kg·m²) is near 1e-11 rad/s²; 1e-7 rad/s² is a
/// spin error far below anything a slip could notice (c_x·R·ΔΩ/V ≈ 1e-3 N per 1e-7 rad/s over
/// a second).
pub const SPIN_RATE_TOLERANCE: f64 = 1e-7;

/// The result of [`VehicleModel::equilibrium`].
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// The equilibrium state (velocities zero, spins at free rolling).
    pub state: Vec<f64>,
    /// Newton iterations used.
    pub iterations: usize,
    /// Largest net force on any body, N.
    pub max_force_residual_n: f64,
    /// Largest net moment on any body, N·m.
    pub max_moment_residual_n_m: f64,
    /// Largest spin acceleration, rad/s².
    pub max_spin_rate_residual_rad_per_s2: f64,
    /// Vehicle weight m·g, N.
    pub weight_n: f64,
}

impl VehicleModel {
    /// Solves the static equilibrium from the nominal pose (see the module docs). Also makes
    /// the car body's equilibrium position the reference of the lateral divergence limit.
    pub fn equilibrium(&mut self) -> Result<Equilibrium, VehicleError> {
        let start = self.initial_state();
        if self.frame.is_some() {
            return self.equilibrium_on_route(start);
        }
        let mbs = self.system.multibody_mut();
        let weight_n = mbs.weight_n();
        let mut config = EquilibriumConfig::relative_to_weight(mbs, FORCE_TOLERANCE);
        config.extra_rate_tolerance = SPIN_RATE_TOLERANCE;
        let report = mbs.static_equilibrium(0.0, &start, &config)?;
        self.system.set_reference(&report.state);
        Ok(Equilibrium {
            state: report.state,
            iterations: report.iterations,
            max_force_residual_n: report.max_force_residual_n,
            max_moment_residual_n_m: report.max_moment_residual_nm,
            max_spin_rate_residual_rad_per_s2: report.max_extra_rate,
            weight_n,
        })
    }
}

/// Largest change of any wheel spin between two outer iterations on a route at which the
/// spins count as converged, rad/s (a spin error of 1e-9 rad/s is a slip below 1e-10).
const SPIN_CONVERGENCE_RAD_PER_S: f64 = 1e-9;

impl VehicleModel {
    /// The equilibrium on a route (steady in the moving frame). On a curve the inner side
    /// wheels may leave their wall, and a wheel off its surface has an undetermined spin, so
    /// the spins are not Newton unknowns here: each one is set to the spin at which the total
    /// moment about its axle (contact, rolling resistance, motor) vanishes for the current
    /// pose (near free rolling, v_x/(R − δ)), the poses solved with them held, and the two
    /// repeated until the spins stop changing. The leading bogie frame's longitudinal position
    /// is held (no spring holds it: the speed controller does, through the wheels), and the
    /// motor force is corrected by the longitudinal force left on that frame, so that at the end
    /// the wheels carry exactly the resistance and the schedule's inertia and grade loads;
    /// the controller's integral state is then the one that commands that force at zero lag.
    fn equilibrium_on_route(&mut self, mut state: Vec<f64>) -> Result<Equilibrium, VehicleError> {
        let n_tyres = self.tyres.len();
        let offset = self.system.mbs.extra_state_offset();
        let drive = self.system.mbs.user_elements().iter().find_map(|e| match e {
            crate::VehicleElement::Drive(d) => Some(d.clone()),
            _ => None,
        });
        // Per wheel at a held pose: the spin at which its total axle moment vanishes (secant
        // iteration from free rolling; linear in the slip, so two or three steps reach
        // round-off); a wheel off its surface keeps free rolling.
        let spins_of = |model: &VehicleModel, y: &[f64]| -> Vec<f64> {
            let mbs = &model.system.mbs;
            let extra = &y[offset..];
            (0..n_tyres)
                .map(|k| {
                    let contact = mbs.user_elements()[k].tyre();
                    let wheel = mbs.marker_kinematics(y, contact.wheel_marker());
                    let free = contact.free_rolling_spin_rad_per_s(0.0, &wheel);
                    if contact.deflection_m(0.0, &wheel) <= 0.0 {
                        return free;
                    }
                    let moment =
                        |spin: f64| contact.spin_moment_total_n_m(0.0, &wheel, spin, extra);
                    let (mut a, mut b) = (free, free * (1.0 + 1e-6));
                    let (mut ma, mut mb) = (moment(a), moment(b));
                    for _ in 0..8 {
                        if mb == ma {
                            break;
                        }
                        let c = b - mb * (b - a) / (mb - ma);
                        (a, ma) = (b, mb);
                        b = c;
                        mb = moment(b);
                        if mb == 0.0 || (b - a).abs() < 1e-13 * b.abs() {
                            break;
                        }
                    }
                    b
                })
                .collect()
        };
        let spin_index: Vec<usize> = (0..n_tyres)
            .map(|k| offset + self.system.mbs.user_elements()[k].tyre().spin_state())
            .collect();
        // The body whose longitudinal position is held: the one the controller senses.
        let held = self
            .bodies
            .iter()
            .find(|b| b.name == "front.frame")
            .map(|b| b.id)
            .expect("invariant: the vehicle has a front bogie frame");
        let held_offset = self
            .system
            .mbs
            .body_state_offset(held)
            .expect("invariant: the bogie frame is a free body");
        let held_mass = self.system.mbs.body_mass_kg(held);
        let force_index = drive.as_ref().map(|d| offset + d.states().0);
        let mut spins = spins_of(self, &state);
        let mut report = None;
        let mut dydt = vec![0.0; state.len()];
        for _ in 0..40 {
            for (k, &i) in spin_index.iter().enumerate() {
                state[i] = spins[k];
            }
            let mbs = self.system.multibody_mut();
            let mut config = EquilibriumConfig::relative_to_weight(mbs, FORCE_TOLERANCE);
            config.solve_extra_states = false;
            if drive.is_some() {
                config.fixed_dofs.push((held, monorail_dynamics::Dof::X));
            }
            let solved = mbs.static_equilibrium(0.0, &state, &config)?;
            state = solved.state.clone();
            // The longitudinal force left on the held car body moves the motor force.
            let mut force_change = 0.0;
            if let Some(i) = force_index {
                monorail_dynamics::OdeSystem::rhs(&mut *mbs, 0.0, &state, &mut dydt);
                // Net forward force: raise the motor force by what is missing.
                let residual = held_mass * dydt[held_offset + 7];
                state[i] -= residual;
                force_change = residual.abs();
            }
            let next = spins_of(self, &state);
            let change = next.iter().zip(&spins).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            spins = next;
            let weight_n = self.system.mbs.weight_n();
            report = Some(solved);
            if change < SPIN_CONVERGENCE_RAD_PER_S && force_change < FORCE_TOLERANCE * weight_n {
                break;
            }
        }
        let report = report.expect("invariant: at least one iteration");
        for (k, &i) in spin_index.iter().enumerate() {
            state[i] = spins[k];
        }
        if let (Some(d), Some(i)) = (&drive, force_index) {
            // Zero lag: F = F_ff − k_i·∫x, so ∫x = (F_ff − F)/k_i.
            let (_, integral) = d.states();
            state[offset + integral] =
                (d.feed_forward_n(0.0) - state[i]) / d.integral_gain_n_per_m_s();
        }
        let mbs = self.system.multibody_mut();
        let weight_n = mbs.weight_n();
        monorail_dynamics::OdeSystem::rhs(mbs, 0.0, &state, &mut dydt);
        let max_spin_rate = spin_index.iter().map(|&i| dydt[i].abs()).fold(0.0, f64::max);
        let car_force = held_mass * dydt[held_offset + 7];
        if max_spin_rate > SPIN_RATE_TOLERANCE || car_force.abs() > 1e3 * FORCE_TOLERANCE * weight_n
        {
            return Err(VehicleError::EquilibriumNotFound {
                iterations: report.iterations,
                max_force_residual_n: report.max_force_residual_n.max(car_force.abs()),
                max_moment_residual_n_m: report.max_moment_residual_nm,
            });
        }
        self.system.set_reference(&state);
        Ok(Equilibrium {
            state,
            iterations: report.iterations,
            max_force_residual_n: report.max_force_residual_n,
            max_moment_residual_n_m: report.max_moment_residual_nm,
            max_spin_rate_residual_rad_per_s2: max_spin_rate,
            weight_n,
        })
    }
}
