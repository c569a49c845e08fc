//! Linearisation of an [`OdeSystem`]: finite-difference Jacobians and modes of a real
//! first-order system matrix.
//!
//! The Jacobian `A = ∂f/∂y` at `(t, y)` is the system matrix of the linearised model
//! `δẏ = A δy`. Its eigenvalues `λ` give the modes: natural frequency `|λ|/2π` Hz, damping ratio
//! `−Re λ / |λ|`, damped frequency `|Im λ|/2π` Hz. For a mechanical DOF `m ẍ + c ẋ + k x = 0`
//! written in first order, an underdamped mode is a complex-conjugate pair
//! `λ = −ζω_n ± iω_n√(1 − ζ²)`, so `|λ| = ω_n` and `−Re λ/|λ| = ζ` exactly. An overdamped DOF
//! (ζ > 1) has two real eigenvalues instead, `−ω_n(ζ ∓ √(ζ² − 1))`, each reported as a
//! [`ModeKind::Real`] mode with its own rate; their product is `ω_n²` and their sum `−2ζω_n`,
//! which a caller that knows the DOF structure can use to pair them.

use faer::{
    Mat, MatMut, MatRef, Par, c64,
    dyn_stack::{MemBuffer, MemStack},
    linalg::evd::{self, ComputeEigenvectors},
};

use crate::{DynamicsError, OdeSystem};

#[cfg(test)]
mod tests;

/// Finite-difference scheme of [`FdJacobian`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FdScheme {
    /// `(f(y + δe_j) − f(y))/δ`, `δ = √ε·max(|y_j|, scale)`: `n` extra right-hand sides, error
    /// O(δ) ≈ 1e-8 relative. Enough for Newton iteration matrices.
    Forward,
    /// `(f(y + δe_j) − f(y − δe_j))/2δ`, `δ = ε^{1/3}·max(|y_j|, scale)`: `2n` right-hand sides,
    /// error O(δ²) ≈ 1e-10 relative. Use for modal analysis.
    Central,
}

/// Reusable finite-difference Jacobian of an [`OdeSystem`]; owns its work buffers, so
/// repeated evaluation allocates nothing.
#[derive(Debug, Clone)]
pub struct FdJacobian {
    n_states: usize,
    state_scale: f64,
    y_pert: Vec<f64>,
    f_base: Vec<f64>,
    f_plus: Vec<f64>,
    f_minus: Vec<f64>,
}

impl FdJacobian {
    /// Work buffers for an `n_states` system. `state_scale` is the magnitude below which a
    /// state counts as "near zero" for choosing the perturbation (the perturbation of state `j`
    /// is proportional to `max(|y_j|, state_scale)`); 1.0 suits states in m, rad, m/s and rad/s
    /// of order one, use a smaller value when states are much smaller than one.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidSetting`] if `state_scale` is not positive and finite.
    pub fn new(n_states: usize, state_scale: f64) -> Result<Self, DynamicsError> {
        if !(state_scale.is_finite() && state_scale > 0.0) {
            return Err(DynamicsError::InvalidSetting {
                field: "state_scale",
                value: state_scale,
                requirement: "positive and finite",
            });
        }
        let zeros = || vec![0.0; n_states];
        Ok(Self {
            n_states,
            state_scale,
            y_pert: zeros(),
            f_base: zeros(),
            f_plus: zeros(),
            f_minus: zeros(),
        })
    }

    /// Number of states the buffers are sized for.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Writes `∂f/∂y` at `(time_s, y)` into `jac` (`n × n`, column `j` = derivative with respect
    /// to `y_j`). `f_at_y` may pass an already evaluated `f(time_s, y)` to save one right-hand
    /// side in the forward scheme. Returns the number of right-hand-side evaluations made.
    ///
    /// # Errors
    /// [`DynamicsError::StateLength`] if `y`, `f_at_y`, `jac` or the system do not have
    /// `n_states` entries / rows / columns.
    pub fn compute_into<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        time_s: f64,
        y: &[f64],
        f_at_y: Option<&[f64]>,
        scheme: FdScheme,
        mut jac: MatMut<'_, f64>,
    ) -> Result<u64, DynamicsError> {
        let n = self.n_states;
        for len in [sys.n_states(), y.len(), jac.nrows(), jac.ncols()] {
            if len != n {
                return Err(DynamicsError::StateLength { expected: n, got: len });
            }
        }
        let mut evals = 0;
        self.y_pert.copy_from_slice(y);
        match scheme {
            FdScheme::Forward => {
                match f_at_y {
                    Some(f) if f.len() == n => self.f_base.copy_from_slice(f),
                    Some(f) => {
                        return Err(DynamicsError::StateLength { expected: n, got: f.len() });
                    }
                    None => {
                        sys.rhs(time_s, y, &mut self.f_base);
                        evals += 1;
                    }
                }
                let rel = f64::EPSILON.sqrt();
                for j in 0..n {
                    let delta = rel * y[j].abs().max(self.state_scale);
                    // Use the representable perturbation, so (y + δ) − y = δ exactly.
                    let y_plus = y[j] + delta;
                    let delta = y_plus - y[j];
                    self.y_pert[j] = y_plus;
                    sys.rhs(time_s, &self.y_pert, &mut self.f_plus);
                    evals += 1;
                    self.y_pert[j] = y[j];
                    for i in 0..n {
                        jac[(i, j)] = (self.f_plus[i] - self.f_base[i]) / delta;
                    }
                }
            }
            FdScheme::Central => {
                let rel = f64::EPSILON.cbrt();
                for j in 0..n {
                    let delta = rel * y[j].abs().max(self.state_scale);
                    let y_plus = y[j] + delta;
                    let y_minus = y[j] - delta;
                    self.y_pert[j] = y_plus;
                    sys.rhs(time_s, &self.y_pert, &mut self.f_plus);
                    self.y_pert[j] = y_minus;
                    sys.rhs(time_s, &self.y_pert, &mut self.f_minus);
                    evals += 2;
                    self.y_pert[j] = y[j];
                    let width = y_plus - y_minus;
                    for i in 0..n {
                        jac[(i, j)] = (self.f_plus[i] - self.f_minus[i]) / width;
                    }
                }
            }
        }
        Ok(evals)
    }
}

/// Convenience wrapper: the central-difference Jacobian of `sys` at `(time_s, y)` as a new
/// matrix, with state scale 1 (allocates; use [`FdJacobian`] in loops).
///
/// # Errors
/// As [`FdJacobian::compute_into`].
pub fn jacobian_fd<S: OdeSystem + ?Sized>(
    sys: &mut S,
    time_s: f64,
    y: &[f64],
) -> Result<Mat<f64>, DynamicsError> {
    let n = y.len();
    let mut jac = Mat::zeros(n, n);
    FdJacobian::new(n, 1.0)?.compute_into(sys, time_s, y, None, FdScheme::Central, jac.as_mut())?;
    Ok(jac)
}

/// Whether a mode oscillates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeKind {
    /// A complex-conjugate eigenvalue pair `σ ± iω_d` (`ω_d > 0`), reported once with the
    /// eigenvalue of positive imaginary part.
    Oscillatory,
    /// A real eigenvalue: an overdamped or rigid-body (λ = 0) motion, or an instability
    /// (λ > 0). Its damping ratio is `−sign λ` (1 decaying, −1 growing, 0 for λ = 0).
    Real,
}

/// One mode of a linear first-order system `ẏ = A y`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Oscillatory pair or real eigenvalue.
    pub kind: ModeKind,
    /// The eigenvalue `λ`, rad/s (for a pair, the one with positive imaginary part).
    pub eigenvalue: c64,
    /// Undamped natural frequency `|λ|/2π`, Hz.
    pub natural_frequency_hz: f64,
    /// Damped frequency `|Im λ|/2π`, Hz (0 for a real mode).
    pub damped_frequency_hz: f64,
    /// Damping ratio `−Re λ/|λ|` (negative means growing; 0 for λ = 0).
    pub damping_ratio: f64,
    /// Right eigenvector (`A v = λ v`), scaled so its largest-modulus entry is exactly 1.
    pub eigenvector: Vec<c64>,
}

impl Mode {
    /// Index of the state with the largest share `|v_i|` of the eigenvector.
    pub fn dominant_state(&self) -> usize {
        let mut best = 0;
        let mut best_abs = -1.0;
        for (i, v) in self.eigenvector.iter().enumerate() {
            let a = v.norm();
            if a > best_abs {
                best = i;
                best_abs = a;
            }
        }
        best
    }
}

/// Relative size of `|Im λ|` against `|λ|` below which an eigenvalue computed by the real
/// Schur form counts as real. faer's real EVD returns exactly zero imaginary parts for real
/// eigenvalues, so this only guards against round-off in nearly defective pairs.
const REAL_EIGENVALUE_REL_TOL: f64 = 1e-12;

/// The modes of the real square system matrix `a` (e.g. a Jacobian from [`FdJacobian`]),
/// sorted by natural frequency, then by eigenvalue (real part, imaginary part) for ties.
///
/// Complex-conjugate pairs are reported once ([`ModeKind::Oscillatory`]); real eigenvalues each
/// give one [`ModeKind::Real`] mode. Runs sequentially (`Par::Seq`), so results are identical
/// whatever the thread count.
///
/// # Errors
/// [`DynamicsError::NonSquareMatrix`], [`DynamicsError::NonFiniteMatrix`], and
/// [`DynamicsError::EigenNoConvergence`] if the QR algorithm fails.
pub fn modes_of(a: MatRef<'_, f64>) -> Result<Vec<Mode>, DynamicsError> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(DynamicsError::NonSquareMatrix { n_rows: n, n_cols: a.ncols() });
    }
    for col in 0..n {
        for row in 0..n {
            if !a[(row, col)].is_finite() {
                return Err(DynamicsError::NonFiniteMatrix { row, col });
            }
        }
    }
    if n == 0 {
        return Ok(Vec::new());
    }
    let mut s_re = faer::diag::Diag::<f64>::zeros(n);
    let mut s_im = faer::diag::Diag::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(n, n);
    let par = Par::Seq;
    let mut buf = MemBuffer::new(evd::evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        par,
        Default::default(),
    ));
    evd::evd_real(
        a,
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        Some(u.as_mut()),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map_err(|_| DynamicsError::EigenNoConvergence { n_states: n })?;

    let mut modes = Vec::with_capacity(n);
    let mut j = 0;
    while j < n {
        let re = s_re[j];
        let im = s_im[j];
        let modulus = re.hypot(im);
        let is_pair = j + 1 < n && im != 0.0 && im.abs() > REAL_EIGENVALUE_REL_TOL * modulus;
        if is_pair {
            // faer stores a pair as columns (j, j+1): v = u_j ± i·u_{j+1} for λ = re ± i|im|,
            // with the sign of s_im[j] on the first.
            let sign = if im > 0.0 { 1.0 } else { -1.0 };
            let vector: Vec<c64> =
                (0..n).map(|i| c64::new(u[(i, j)], sign * u[(i, j + 1)])).collect();
            modes.push(make_mode(ModeKind::Oscillatory, c64::new(re, im.abs()), vector));
            j += 2;
        } else {
            let vector: Vec<c64> = (0..n).map(|i| c64::new(u[(i, j)], 0.0)).collect();
            modes.push(make_mode(ModeKind::Real, c64::new(re, 0.0), vector));
            j += 1;
        }
    }
    modes.sort_by(|p, q| {
        p.natural_frequency_hz
            .total_cmp(&q.natural_frequency_hz)
            .then(p.eigenvalue.re.total_cmp(&q.eigenvalue.re))
            .then(p.eigenvalue.im.total_cmp(&q.eigenvalue.im))
    });
    Ok(modes)
}

fn make_mode(kind: ModeKind, eigenvalue: c64, mut eigenvector: Vec<c64>) -> Mode {
    let modulus = eigenvalue.norm();
    let two_pi = 2.0 * std::f64::consts::PI;
    let damping_ratio = if modulus > 0.0 { -eigenvalue.re / modulus } else { 0.0 };
    normalise_eigenvector(&mut eigenvector);
    Mode {
        kind,
        eigenvalue,
        natural_frequency_hz: modulus / two_pi,
        damped_frequency_hz: eigenvalue.im.abs() / two_pi,
        damping_ratio,
        eigenvector,
    }
}

/// Divides by the largest-modulus entry, so that entry becomes exactly `1 + 0i` (fixing both
/// scale and phase of the complex vector).
fn normalise_eigenvector(v: &mut [c64]) {
    let mut pivot_idx = 0;
    let mut best = 0.0;
    for (i, x) in v.iter().enumerate() {
        let a = x.norm();
        if a > best {
            best = a;
            pivot_idx = i;
        }
    }
    if best > 0.0 {
        let pivot = v[pivot_idx];
        for x in v.iter_mut() {
            *x /= pivot;
        }
        v[pivot_idx] = c64::new(1.0, 0.0);
    }
}
