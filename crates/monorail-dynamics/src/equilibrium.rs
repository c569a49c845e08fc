//! Static equilibrium of a [`MultibodySystem`] under gravity and preloads: Newton's method on
//! the accelerations in minimal coordinates, with a finite-difference Jacobian, a faer
//! full-pivoting LU and a backtracking line search.
//!
//! Unknowns are the body poses (6 minimal coordinates each, see `minimal`) and, optionally,
//! the extra states; velocities are zero. The residual of body `b` is its net force `m·v̇`
//! (ground axes, N) and its net moment `J·ω̇` (body axes, N·m; at ω = 0 this is the applied
//! moment), and for each solved extra state its rate `ė`.

use faer::{Mat, linalg::solvers::Solve};

use crate::{
    BodyId, Dof, DynamicsError, MultibodySystem, OdeSystem, STATES_PER_BODY, UserElement,
    minimal::{MinimalScratch, acceleration_row, perturbed_state},
};

/// Finite-difference step of the equilibrium Jacobian (m, rad; extra states relative).
const FD_STEP: f64 = 1e-6;
/// A pivot below this fraction of the largest pivot marks the Jacobian as singular.
const SINGULAR_PIVOT_RATIO: f64 = 1e-13;
/// Largest number of step halvings of the line search.
const MAX_HALVINGS: usize = 30;

/// Run options of [`MultibodySystem::static_equilibrium`].
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumConfig {
    /// Largest allowed net force on any body, N.
    pub force_tolerance_n: f64,
    /// Largest allowed net moment on any body, N·m.
    pub moment_tolerance_nm: f64,
    /// Largest allowed rate of a solved extra state (its unit per s).
    pub extra_rate_tolerance: f64,
    /// Largest number of Newton iterations.
    pub max_iterations: usize,
    /// Whether the extra states are unknowns (their rates are then driven to zero); otherwise
    /// they keep their starting values and their rates are ignored.
    pub solve_extra_states: bool,
    /// Body coordinates held at their starting value (and whose residual is ignored), e.g. an
    /// undetermined longitudinal position.
    pub fixed_dofs: Vec<(BodyId, Dof)>,
}

impl EquilibriumConfig {
    /// Tolerances relative to the total weight `W = Σ m·|g|` (or `Σ m·1 m/s²` without gravity):
    /// force `relative·W`, moment `relative·W·1 m`, extra rates `relative` per s; 50
    /// iterations; extra states solved; nothing fixed.
    pub fn relative_to_weight<U: UserElement>(
        system: &MultibodySystem<U>,
        relative: f64,
    ) -> EquilibriumConfig {
        let weight = system.weight_n();
        EquilibriumConfig {
            force_tolerance_n: relative * weight,
            moment_tolerance_nm: relative * weight,
            extra_rate_tolerance: relative,
            max_iterations: 50,
            solve_extra_states: true,
            fixed_dofs: Vec::new(),
        }
    }
}

/// Result of [`MultibodySystem::static_equilibrium`].
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumReport {
    /// The equilibrium state (velocities zero).
    pub state: Vec<f64>,
    /// Newton iterations used.
    pub iterations: usize,
    /// Largest net force on any body at the solution, N.
    pub max_force_residual_n: f64,
    /// Largest net moment on any body at the solution, N·m.
    pub max_moment_residual_nm: f64,
    /// Largest rate of a solved extra state at the solution.
    pub max_extra_rate: f64,
}

impl<U: UserElement> MultibodySystem<U> {
    /// Total weight `Σ m·|g|`, N (`Σ m · 1 m/s²` if there is no gravity, as a force scale).
    pub fn weight_n(&self) -> f64 {
        let g = self.gravity_m_per_s2.norm();
        let g = if g > 0.0 { g } else { 1.0 };
        self.bodies.iter().map(|b| b.mass_kg * g).sum()
    }

    /// Finds the static equilibrium nearest to `y_start` (velocities are set to zero) at time
    /// `time_s`, to the tolerances of `config`.
    ///
    /// # Errors
    /// [`DynamicsError::EquilibriumNotConverged`] after `max_iterations` or a failed line
    /// search; [`DynamicsError::SingularEquilibrium`] naming the coordinate whose stiffness is
    /// missing (fix it with `fixed_dofs` or add an element); [`DynamicsError::StateLength`].
    pub fn static_equilibrium(
        &mut self,
        time_s: f64,
        y_start: &[f64],
        config: &EquilibriumConfig,
    ) -> Result<EquilibriumReport, DynamicsError> {
        if y_start.len() != self.n_states() {
            return Err(DynamicsError::StateLength {
                expected: self.n_states(),
                got: y_start.len(),
            });
        }
        for (field, value) in [
            ("force_tolerance_n", config.force_tolerance_n),
            ("moment_tolerance_nm", config.moment_tolerance_nm),
            ("extra_rate_tolerance", config.extra_rate_tolerance),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(DynamicsError::InvalidSetting {
                    field,
                    value,
                    requirement: "positive and finite",
                });
            }
        }
        let n_bodies = self.n_bodies();
        let n_extra = self.n_extra_states();
        // Generalised coordinates g = [poses (6 per body), extras]; `free` lists the unknowns.
        let mut free: Vec<usize> = Vec::new();
        for b in 0..n_bodies {
            for dof in Dof::ALL {
                if !config.fixed_dofs.contains(&(BodyId::from_free_index(b), dof)) {
                    free.push(6 * b + dof.index());
                }
            }
        }
        if config.solve_extra_states {
            free.extend((0..n_extra).map(|k| 6 * n_bodies + k));
        }
        let mut tolerance = vec![config.extra_rate_tolerance; 6 * n_bodies + n_extra];
        for b in 0..n_bodies {
            tolerance[6 * b..6 * b + 3].fill(config.force_tolerance_n);
            tolerance[6 * b + 3..6 * b + 6].fill(config.moment_tolerance_nm);
        }

        let mut y = y_start.to_vec();
        for b in 0..n_bodies {
            y[b * STATES_PER_BODY + 7..(b + 1) * STATES_PER_BODY].fill(0.0);
        }
        let n_minimal = self.n_minimal();
        let mut scratch = MinimalScratch::new(n_minimal, self.n_states());
        let mut residual = vec![0.0; 6 * n_bodies + n_extra];
        let mut trial_residual = residual.clone();
        let mut y_trial = y.clone();
        let n_free = free.len();
        let mut jacobian = Mat::<f64>::zeros(n_free, n_free);
        let mut loads_plus = residual.clone();
        let mut loads_minus = residual.clone();

        self.equilibrium_residual(time_s, &y, &mut scratch, &mut residual);
        let mut merit = merit_of(&residual, &tolerance, &free);
        let mut iterations = 0;
        while merit > 1.0 {
            if iterations == config.max_iterations {
                return Err(DynamicsError::EquilibriumNotConverged { iterations, merit });
            }
            iterations += 1;
            // Central-difference Jacobian of the free residual rows w.r.t. the free coordinates.
            for (col, &g_col) in free.iter().enumerate() {
                let step = self.equilibrium_step(&y, g_col);
                let z_col = minimal_index(n_bodies, g_col);
                scratch.z.fill(0.0);
                scratch.z[z_col] = step;
                perturbed_state(n_bodies, &y, &scratch.z, &mut scratch.y);
                let y_plus = std::mem::take(&mut scratch.y);
                self.equilibrium_residual(time_s, &y_plus, &mut scratch, &mut loads_plus);
                scratch.y = y_plus;
                scratch.z[z_col] = -step;
                perturbed_state(n_bodies, &y, &scratch.z, &mut scratch.y);
                let y_minus = std::mem::take(&mut scratch.y);
                self.equilibrium_residual(time_s, &y_minus, &mut scratch, &mut loads_minus);
                scratch.y = y_minus;
                for (row, &g_row) in free.iter().enumerate() {
                    jacobian[(row, col)] = (loads_plus[g_row] - loads_minus[g_row]) / (2.0 * step);
                }
            }
            let lu = jacobian.full_piv_lu();
            let u = lu.U();
            let pivots: Vec<f64> = (0..n_free).map(|k| u[(k, k)].abs()).collect();
            let largest = pivots.iter().fold(0.0f64, |a, &p| a.max(p));
            if let Some(k) =
                pivots.iter().position(|&p| p.is_nan() || p <= SINGULAR_PIVOT_RATIO * largest)
            {
                let col = lu.Q().arrays().0[k];
                return Err(self.singular_error(free[col]));
            }
            let rhs = Mat::<f64>::from_fn(n_free, 1, |row, _| -residual[free[row]]);
            let delta = lu.solve(&rhs);
            // Backtracking: halve the Newton step until the merit (max |r|/tol) decreases.
            let mut fraction = 1.0;
            let mut accepted = false;
            for _ in 0..MAX_HALVINGS {
                scratch.z.fill(0.0);
                for (k, &g) in free.iter().enumerate() {
                    scratch.z[minimal_index(n_bodies, g)] = fraction * delta[(k, 0)];
                }
                perturbed_state(n_bodies, &y, &scratch.z, &mut y_trial);
                self.equilibrium_residual(time_s, &y_trial, &mut scratch, &mut trial_residual);
                let trial_merit = merit_of(&trial_residual, &tolerance, &free);
                if trial_merit < merit {
                    std::mem::swap(&mut y, &mut y_trial);
                    std::mem::swap(&mut residual, &mut trial_residual);
                    merit = trial_merit;
                    accepted = true;
                    break;
                }
                fraction *= 0.5;
            }
            if !accepted {
                return Err(DynamicsError::EquilibriumNotConverged { iterations, merit });
            }
        }
        let max_over = |rows: &mut dyn Iterator<Item = usize>| {
            rows.map(|g| residual[g].abs()).fold(0.0f64, f64::max)
        };
        let max_force_residual_n =
            max_over(&mut (0..n_bodies).flat_map(|b| (0..3).map(move |a| 6 * b + a)));
        let max_moment_residual_nm =
            max_over(&mut (0..n_bodies).flat_map(|b| (3..6).map(move |a| 6 * b + a)));
        let max_extra_rate = if config.solve_extra_states {
            max_over(&mut (6 * n_bodies..6 * n_bodies + n_extra))
        } else {
            0.0
        };
        Ok(EquilibriumReport {
            state: y,
            iterations,
            max_force_residual_n,
            max_moment_residual_nm,
            max_extra_rate,
        })
    }

    /// Residual loads at `y` into `out` (generalised rows): per body `m·v̇` (N, ground axes)
    /// and `J·ω̇` (N·m, body axes), then the extra-state rates.
    fn equilibrium_residual(
        &mut self,
        time_s: f64,
        y: &[f64],
        scratch: &mut MinimalScratch,
        out: &mut [f64],
    ) {
        self.rhs(time_s, y, &mut scratch.dydt_plus);
        let n_bodies = self.n_bodies();
        let d = &scratch.dydt_plus;
        for (b, body) in self.bodies.iter().enumerate() {
            let o = b * STATES_PER_BODY;
            let alpha = nalgebra::Vector3::new(d[o + 10], d[o + 11], d[o + 12]);
            let moment = body.inertia * alpha;
            for a in 0..3 {
                out[6 * b + a] = body.mass_kg * d[o + 7 + a];
                out[6 * b + 3 + a] = moment[a];
            }
        }
        for row in 6 * n_bodies..out.len() {
            out[row] = acceleration_row(n_bodies, d, row);
        }
    }

    fn equilibrium_step(&self, y: &[f64], g: usize) -> f64 {
        let n_body_coords = 6 * self.n_bodies();
        if g < n_body_coords {
            FD_STEP
        } else {
            FD_STEP * y[self.extra_state_offset() + g - n_body_coords].abs().max(1.0)
        }
    }

    fn singular_error(&self, g: usize) -> DynamicsError {
        let n_body_coords = 6 * self.n_bodies();
        if g < n_body_coords {
            DynamicsError::SingularEquilibrium {
                body: self.bodies[g / 6].name.clone(),
                dof: Dof::ALL[g % 6].name(),
            }
        } else {
            DynamicsError::SingularEquilibrium {
                body: format!("extra state {}", g - n_body_coords),
                dof: "value",
            }
        }
    }
}

/// Minimal-coordinate index of generalised coordinate `g` (poses first, extras last).
fn minimal_index(n_bodies: usize, g: usize) -> usize {
    if g < 6 * n_bodies { g } else { 12 * n_bodies + g - 6 * n_bodies }
}

/// `max |rᵢ| / tolᵢ` over the free rows (≤ 1 means converged); NaN counts as infinite.
fn merit_of(residual: &[f64], tolerance: &[f64], free: &[usize]) -> f64 {
    free.iter().fold(0.0f64, |m, &g| {
        let ratio = residual[g].abs() / tolerance[g];
        if ratio.is_nan() { f64::INFINITY } else { m.max(ratio) }
    })
}
