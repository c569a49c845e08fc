//! Minimal coordinates and the finite-difference linearisation of a [`MultibodySystem`]
//! (mechanics; the generic [`crate::OdeSystem`] Jacobian helpers live in `linearise`).
//!
//! The full state stores a 4-entry quaternion per body, one more entry than the body has
//! rotational DOF. Equilibrium and modal analysis therefore work in *minimal coordinates*
//! about a reference state `y₀`:
//! ```text
//! z = [ p (6 per body) | u (6 per body) | e (one per extra state) ]
//! p_b = [δx, δy, δz (ground axes, m), δθx, δθy, δθz (body axes, rad)],  q = q₀ ⊗ exp(δθ)
//! u_b = [δvx, δvy, δvz (ground axes, m/s), δωx, δωy, δωz (body axes, rad/s)]
//! ```
//! The position rows of `A = ∂ż/∂z` are exact (`δṙ = v`, `δθ̇ = ω − ½ ω₀ × δθ` to first
//! order); the velocity and extra-state rows are central finite differences of the right-hand
//! side with steps of 1e-6 (m, rad, m/s, rad/s; extra states 1e-6·max(1, |e₀|)). For the
//! linear elements the only error is round-off, about `ε_machine·|F|/(m·1e-6)`; a kink of a
//! piecewise-linear table within 1e-6 of the reference gives the mean slope of its two sides.

use faer::Mat;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::{BodyId, DynamicsError, MultibodySystem, OdeSystem, STATES_PER_BODY, UserElement};

/// Finite-difference step of the linearisation (m, rad, m/s, rad/s).
const FD_STEP: f64 = 1e-6;

/// One coordinate of a body in minimal coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dof {
    /// Translation along ground x, m.
    X,
    /// Translation along ground y, m.
    Y,
    /// Translation along ground z, m.
    Z,
    /// Rotation about the body's x axis, rad.
    Rx,
    /// Rotation about the body's y axis, rad.
    Ry,
    /// Rotation about the body's z axis, rad.
    Rz,
}

impl Dof {
    /// All six, in the order of the minimal coordinates.
    pub const ALL: [Dof; 6] = [Dof::X, Dof::Y, Dof::Z, Dof::Rx, Dof::Ry, Dof::Rz];

    /// Index 0..6 within a body's block.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Short name, e.g. `"z"` or `"rx"`.
    pub fn name(self) -> &'static str {
        ["x", "y", "z", "rx", "ry", "rz"][self as usize]
    }
}

/// The linearised first-order system `ż = A z` in minimal coordinates (see the module docs).
#[derive(Debug, Clone)]
pub struct MinimalLinearisation {
    /// System matrix `A`, `n × n` with `n = 12·n_bodies + n_extra`.
    pub a: Mat<f64>,
    /// Number of free bodies (the position block is `0..6·n_bodies`, velocities follow).
    pub n_bodies: usize,
    /// Number of extra states (the last block).
    pub n_extra: usize,
}

impl MinimalLinearisation {
    /// Index of the position coordinate of `dof` of free body `body_idx`.
    pub fn position_index(&self, body_idx: usize, dof: Dof) -> usize {
        6 * body_idx + dof.index()
    }

    /// Index of the velocity coordinate of `dof` of free body `body_idx`.
    pub fn velocity_index(&self, body_idx: usize, dof: Dof) -> usize {
        6 * self.n_bodies + 6 * body_idx + dof.index()
    }

    /// Index of extra state `k`.
    pub fn extra_index(&self, k: usize) -> usize {
        12 * self.n_bodies + k
    }
}

/// Applies a minimal-coordinate perturbation `z` (length `12·n + n_extra`) to `y0`.
pub(crate) fn perturbed_state(n_bodies: usize, y0: &[f64], z: &[f64], out: &mut [f64]) {
    out.copy_from_slice(y0);
    for b in 0..n_bodies {
        let o = b * STATES_PER_BODY;
        let p = &z[6 * b..6 * b + 6];
        let u = &z[6 * n_bodies + 6 * b..6 * n_bodies + 6 * b + 6];
        for a in 0..3 {
            out[o + a] += p[a];
            out[o + 7 + a] += u[a];
            out[o + 10 + a] += u[3 + a];
        }
        let delta = Vector3::new(p[3], p[4], p[5]);
        if delta != Vector3::zeros() {
            let q0 = UnitQuaternion::new_normalize(Quaternion::new(
                y0[o + 3],
                y0[o + 4],
                y0[o + 5],
                y0[o + 6],
            ));
            let q = (q0 * UnitQuaternion::from_scaled_axis(delta)).into_inner();
            out[o + 3..o + 7].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        }
    }
    let extra = STATES_PER_BODY * n_bodies;
    for (k, dz) in z[12 * n_bodies..].iter().enumerate() {
        out[extra + k] += dz;
    }
}

/// Scratch buffers for repeated evaluations in minimal coordinates.
pub(crate) struct MinimalScratch {
    pub(crate) z: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) dydt_plus: Vec<f64>,
    pub(crate) dydt_minus: Vec<f64>,
}

impl MinimalScratch {
    pub(crate) fn new(n_minimal: usize, n_states: usize) -> MinimalScratch {
        MinimalScratch {
            z: vec![0.0; n_minimal],
            y: vec![0.0; n_states],
            dydt_plus: vec![0.0; n_states],
            dydt_minus: vec![0.0; n_states],
        }
    }
}

/// The "acceleration" rows of minimal coordinates from a full derivative: per body
/// `[v̇ (3), ω̇ (3)]`, then the extra-state rates.
#[inline]
pub(crate) fn acceleration_row(n_bodies: usize, dydt: &[f64], row: usize) -> f64 {
    if row < 6 * n_bodies {
        let (b, a) = (row / 6, row % 6);
        dydt[b * STATES_PER_BODY + 7 + a]
    } else {
        dydt[STATES_PER_BODY * n_bodies + row - 6 * n_bodies]
    }
}

impl<U: UserElement> MultibodySystem<U> {
    /// Number of minimal coordinates, `12·n_bodies + n_extra`.
    pub fn n_minimal(&self) -> usize {
        12 * self.n_bodies() + self.n_extra_states()
    }

    /// Free body `body_idx` (0-based) as a [`BodyId`].
    pub fn free_body(&self, body_idx: usize) -> BodyId {
        BodyId::from_free_index(body_idx)
    }

    /// The state `y₀ ⊕ z` for a minimal-coordinate perturbation `z` (see [`MinimalLinearisation`]).
    pub fn perturbed_state_into(
        &self,
        y0: &[f64],
        z: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        for (len, expected) in [(y0.len(), self.n_states()), (out.len(), self.n_states())] {
            if len != expected {
                return Err(DynamicsError::StateLength { expected, got: len });
            }
        }
        if z.len() != self.n_minimal() {
            return Err(DynamicsError::StateLength { expected: self.n_minimal(), got: z.len() });
        }
        perturbed_state(self.n_bodies(), y0, z, out);
        Ok(())
    }

    /// Linearises the system at `(time_s, y0)` in minimal coordinates (module docs).
    ///
    /// `2·(6·n_bodies + n_extra)` right-hand-side evaluations.
    pub fn linearise_minimal(
        &mut self,
        time_s: f64,
        y0: &[f64],
    ) -> Result<MinimalLinearisation, DynamicsError> {
        if y0.len() != self.n_states() {
            return Err(DynamicsError::StateLength { expected: self.n_states(), got: y0.len() });
        }
        let n_bodies = self.n_bodies();
        let n_extra = self.n_extra_states();
        let n = self.n_minimal();
        let mut a = Mat::<f64>::zeros(n, n);
        // Exact kinematic rows: δṙ = δv, δθ̇ = δω − ½ ω₀ × δθ.
        for b in 0..n_bodies {
            let o = b * STATES_PER_BODY;
            let omega0 = Vector3::new(y0[o + 10], y0[o + 11], y0[o + 12]);
            for k in 0..6 {
                a[(6 * b + k, 6 * n_bodies + 6 * b + k)] = 1.0;
            }
            let half_skew = [
                [0.0, omega0.z, -omega0.y],
                [-omega0.z, 0.0, omega0.x],
                [omega0.y, -omega0.x, 0.0],
            ];
            for r in 0..3 {
                for c in 0..3 {
                    a[(6 * b + 3 + r, 6 * b + 3 + c)] = 0.5 * half_skew[r][c];
                }
            }
        }
        // Finite-difference rows: accelerations and extra-state rates.
        let mut scratch = MinimalScratch::new(n, self.n_states());
        let extra_offset = self.extra_state_offset();
        for col in 0..n {
            let step = if col >= 12 * n_bodies {
                FD_STEP * y0[extra_offset + col - 12 * n_bodies].abs().max(1.0)
            } else {
                FD_STEP
            };
            scratch.z.fill(0.0);
            scratch.z[col] = step;
            perturbed_state(n_bodies, y0, &scratch.z, &mut scratch.y);
            self.rhs(time_s, &scratch.y, &mut scratch.dydt_plus);
            scratch.z[col] = -step;
            perturbed_state(n_bodies, y0, &scratch.z, &mut scratch.y);
            self.rhs(time_s, &scratch.y, &mut scratch.dydt_minus);
            for row in 0..6 * n_bodies + n_extra {
                let plus = acceleration_row(n_bodies, &scratch.dydt_plus, row);
                let minus = acceleration_row(n_bodies, &scratch.dydt_minus, row);
                a[(6 * n_bodies + row, col)] = (plus - minus) / (2.0 * step);
            }
        }
        Ok(MinimalLinearisation { a, n_bodies, n_extra })
    }
}
