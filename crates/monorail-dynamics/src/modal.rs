//! Modal analysis of a [`MultibodySystem`] in minimal coordinates: eigenvalues and eigenvectors
//! of the linearised system matrix (faer), reported as natural frequency, damping ratio and the
//! body coordinate with the largest share of each mode.
//!
//! For an eigenvalue `λ = σ ± iω_d`: natural frequency `f_n = |λ|/2π` (Hz), damped frequency
//! `ω_d/2π`, damping ratio `ζ = −σ/|λ|`. The share of body coordinate `(b, a)` in a mode is its
//! mass-weighted squared amplitude `M_a·|φ_{b,a}|²` (mass for translations, the diagonal of the
//! body inertia for rotations) over the sum of all body coordinates; for an oscillatory mode
//! this is its share of the modal kinetic energy (up to the off-diagonal inertia terms).

use faer::linalg::evd::{self, ComputeEigenvectors, EvdParams};
use faer::{Auto, Mat, MatRef, Par, c64, dyn_stack::MemBuffer, dyn_stack::MemStack};

use crate::{BodyId, Dof, DynamicsError, MinimalLinearisation, MultibodySystem, UserElement};

/// A coordinate that dominates a mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeDof {
    /// A body coordinate.
    Body {
        /// The body.
        body: BodyId,
        /// Its coordinate.
        dof: Dof,
    },
    /// An extra state (index in the extra block): modes in which no body moves.
    Extra {
        /// Index of the extra state.
        index: usize,
    },
}

/// One mode of the linearised system.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyMode {
    /// Real part of the eigenvalue, 1/s.
    pub eigenvalue_re: f64,
    /// Imaginary part (≥ 0; the conjugate is not listed), rad/s.
    pub eigenvalue_im: f64,
    /// Whether the eigenvalue is complex (an oscillation); otherwise a real (overdamped, rigid
    /// or first-order) mode.
    pub oscillatory: bool,
    /// Natural frequency `|λ|/2π`, Hz.
    pub natural_frequency_hz: f64,
    /// Damped frequency `Im λ/2π`, Hz.
    pub damped_frequency_hz: f64,
    /// Damping ratio `−Re λ/|λ|` (0 for λ = 0).
    pub damping_ratio: f64,
    /// The coordinate with the largest share.
    pub dominant: ModeDof,
    /// Its share, 0–1 (1 for an extra-state mode).
    pub dominant_share: f64,
    /// Share of every body coordinate, indexed `6·body_idx + dof.index()`; sums to 1 (all zero
    /// for an extra-state mode).
    pub shares: Vec<f64>,
    /// Mode shape, real parts, over the position coordinates then the extra states
    /// (`6·n_bodies + n_extra`), scaled so that the dominant entry is 1.
    pub shape_re: Vec<f64>,
    /// Mode shape, imaginary parts (same scaling).
    pub shape_im: Vec<f64>,
}

/// Result of [`MultibodySystem::modal_analysis`].
#[derive(Debug, Clone)]
pub struct ModalReport {
    /// Modes sorted by natural frequency.
    pub modes: Vec<BodyMode>,
    /// The linearisation the modes came from.
    pub linearisation: MinimalLinearisation,
}

impl ModalReport {
    /// Oscillatory modes whose dominant coordinate is `dof` of `body`, by frequency.
    pub fn modes_dominated_by(&self, body: BodyId, dof: Dof) -> Vec<&BodyMode> {
        self.modes
            .iter()
            .filter(|m| m.oscillatory && m.dominant == ModeDof::Body { body, dof })
            .collect()
    }
}

/// An eigenvalue whose imaginary part is below this fraction of its modulus is real.
const REAL_EIGENVALUE_RATIO: f64 = 1e-9;

impl<U: UserElement> MultibodySystem<U> {
    /// Linearises at `(time_s, y_eq)` (normally a static equilibrium) and extracts its modes.
    ///
    /// # Errors
    /// [`DynamicsError::StateLength`]; [`DynamicsError::NonFiniteMatrix`] if the linearisation
    /// is not finite; [`DynamicsError::EigenNoConvergence`].
    pub fn modal_analysis(
        &mut self,
        time_s: f64,
        y_eq: &[f64],
    ) -> Result<ModalReport, DynamicsError> {
        let linearisation = self.linearise_minimal(time_s, y_eq)?;
        let a = &linearisation.a;
        let n = a.nrows();
        for col in 0..n {
            for row in 0..n {
                if !a[(row, col)].is_finite() {
                    return Err(DynamicsError::NonFiniteMatrix { row, col });
                }
            }
        }
        let n_bodies = self.n_bodies();
        let n_extra = self.n_extra_states();
        let mut weights = vec![0.0; 6 * n_bodies];
        for (b, body) in self.bodies.iter().enumerate() {
            for k in 0..3 {
                weights[6 * b + k] = body.mass_kg;
                weights[6 * b + 3 + k] = body.inertia[(k, k)];
            }
        }
        let (values, vectors) =
            eigen_unblocked(a.as_ref()).ok_or(DynamicsError::EigenNoConvergence { n_states: n })?;
        let mut modes = Vec::new();
        for k in 0..n {
            let lambda = values[k];
            let modulus = lambda.re.hypot(lambda.im);
            let oscillatory = lambda.im.abs() > REAL_EIGENVALUE_RATIO * modulus;
            if oscillatory && lambda.im < 0.0 {
                continue; // the conjugate of a listed mode
            }
            // Position part and extra part of the eigenvector.
            let rows = (0..6 * n_bodies).chain(12 * n_bodies..12 * n_bodies + n_extra);
            let (shape_re, shape_im): (Vec<f64>, Vec<f64>) =
                rows.map(|r| (vectors[(r, k)].re, vectors[(r, k)].im)).unzip();
            let energy: Vec<f64> = (0..6 * n_bodies)
                .map(|r| weights[r] * (shape_re[r].powi(2) + shape_im[r].powi(2)))
                .collect();
            let body_norm: f64 = (0..6 * n_bodies).map(|r| shape_re[r].hypot(shape_im[r])).sum();
            let extra_norm: f64 =
                (6 * n_bodies..shape_re.len()).map(|r| shape_re[r].hypot(shape_im[r])).sum();
            let total: f64 = energy.iter().sum();
            let (dominant, dominant_share, shares, pivot) = if total > 0.0
                && body_norm > 1e-9 * extra_norm
            {
                let shares: Vec<f64> = energy.iter().map(|e| e / total).collect();
                let best = (0..shares.len())
                    .max_by(|&i, &j| shares[i].total_cmp(&shares[j]))
                    .expect("invariant: a system with body energy has bodies");
                let dominant = ModeDof::Body {
                    body: BodyId::from_free_index(best / 6),
                    dof: Dof::ALL[best % 6],
                };
                (dominant, shares[best], shares, best)
            } else {
                let best = (6 * n_bodies..shape_re.len())
                    .max_by(|&i, &j| {
                        shape_re[i].hypot(shape_im[i]).total_cmp(&shape_re[j].hypot(shape_im[j]))
                    })
                    .unwrap_or(0);
                let dominant = ModeDof::Extra { index: best.saturating_sub(6 * n_bodies) };
                (dominant, 1.0, vec![0.0; 6 * n_bodies], best)
            };
            // Scale the shape by 1/φ_pivot so the dominant entry is exactly 1.
            let (pr, pi) = (
                shape_re.get(pivot).copied().unwrap_or(1.0),
                shape_im.get(pivot).copied().unwrap_or(0.0),
            );
            let denom = pr * pr + pi * pi;
            let (shape_re, shape_im) = if denom > 0.0 {
                shape_re
                    .iter()
                    .zip(&shape_im)
                    .map(|(&re, &im)| ((re * pr + im * pi) / denom, (im * pr - re * pi) / denom))
                    .unzip()
            } else {
                (shape_re, shape_im)
            };
            modes.push(BodyMode {
                eigenvalue_re: lambda.re,
                eigenvalue_im: if oscillatory { lambda.im } else { 0.0 },
                oscillatory,
                natural_frequency_hz: modulus / (2.0 * std::f64::consts::PI),
                damped_frequency_hz: if oscillatory {
                    lambda.im / (2.0 * std::f64::consts::PI)
                } else {
                    0.0
                },
                damping_ratio: if modulus > 0.0 { -lambda.re / modulus } else { 0.0 },
                dominant,
                dominant_share,
                shares,
                shape_re,
                shape_im,
            });
        }
        modes.sort_by(|a, b| a.natural_frequency_hz.total_cmp(&b.natural_frequency_hz));
        Ok(ModalReport { modes, linearisation })
    }
}

/// Eigenvalues and right eigenvectors of the real matrix `a`, the eigenvectors as complex
/// columns (a conjugate pair λ = α ± iβ has the columns u ± iv), or `None` if the QR iteration
/// did not converge.
///
/// The Schur form is computed by the unblocked double-shift QR iteration (LAPACK's `xLAHQR`
/// algorithm, as in faer) for every size, not by faer's multishift QR with aggressive early
/// deflation, which it otherwise uses from 75 states up: on some vehicle matrices the eigenvalue
/// reordering inside that deflation window retries a failing 2x2 swap without end, so one
/// modal analysis ran for more than ten minutes. The unblocked iteration has a bounded
/// iteration count (30 per eigenvalue, then an error) and the same O(n³) cost at the size of a
/// vehicle (a few hundred states).
pub(crate) fn eigen_unblocked(a: MatRef<'_, f64>) -> Option<(Vec<c64>, Mat<c64>)> {
    let n = a.nrows();
    let mut params: EvdParams = <EvdParams as Auto<f64>>::auto();
    params.schur.blocking_threshold = n + 1;
    let par = Par::Seq;
    let mut u_real = Mat::<f64>::zeros(n, n);
    let mut s_re = faer::diag::Diag::<f64>::zeros(n);
    let mut s_im = faer::diag::Diag::<f64>::zeros(n);
    let mut buffer = MemBuffer::new(evd::evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        par,
        params.into(),
    ));
    evd::evd_real(
        a,
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        Some(u_real.as_mut()),
        par,
        MemStack::new(&mut buffer),
        params.into(),
    )
    .ok()?;
    let mut values = vec![c64::new(0.0, 0.0); n];
    let mut vectors = Mat::<c64>::zeros(n, n);
    let mut j = 0;
    while j < n {
        if s_im[j] == 0.0 || j + 1 == n {
            values[j] = c64::new(s_re[j], 0.0);
            for i in 0..n {
                vectors[(i, j)] = c64::new(u_real[(i, j)], 0.0);
            }
            j += 1;
        } else {
            values[j] = c64::new(s_re[j], s_im[j]);
            values[j + 1] = c64::new(s_re[j], -s_im[j]);
            for i in 0..n {
                let (re, im) = (u_real[(i, j)], u_real[(i, j + 1)]);
                vectors[(i, j)] = c64::new(re, im);
                vectors[(i, j + 1)] = c64::new(re, -im);
            }
            j += 2;
        }
    }
    Some((values, vectors))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed pseudo-random matrix (xorshift), entries in [-1, 1).
    fn scrambled(n: usize, seed: u64) -> Mat<f64> {
        let mut state = seed;
        Mat::from_fn(n, n, |_, _| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
    }

    /// ‖A·u − λ·u‖ / (‖A‖·‖u‖) for every pair: a backward-stable solver gives a few ulps
    /// times n, so 1e-12 at n ≤ 200.
    fn worst_residual(a: MatRef<'_, f64>, values: &[c64], vectors: &Mat<c64>) -> f64 {
        let n = a.nrows();
        let norm_a =
            (0..n).map(|i| (0..n).map(|j| a[(i, j)].abs()).sum::<f64>()).fold(0.0, f64::max);
        (0..n)
            .map(|k| {
                let u_norm = (0..n).map(|i| vectors[(i, k)].norm()).fold(0.0, f64::max);
                (0..n)
                    .map(|i| {
                        let au: c64 =
                            (0..n).map(|j| c64::new(a[(i, j)], 0.0) * vectors[(j, k)]).sum();
                        (au - values[k] * vectors[(i, k)]).norm()
                    })
                    .fold(0.0, f64::max)
                    / (norm_a * u_norm)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_unblocked_solver_gives_eigenpairs_of_large_matrices() {
        // Sizes on both sides of the 75-state switch to faer's multishift QR.
        for (n, seed) in [(12, 1), (80, 2), (150, 3), (220, 4)] {
            let a = scrambled(n, seed);
            let (values, vectors) = eigen_unblocked(a.as_ref()).expect("converges");
            let residual = worst_residual(a.as_ref(), &values, &vectors);
            assert!(residual < 1e-12, "n = {n}: residual {residual:e}");
            // The same spectrum as faer's default path: sorted, within 1e-10 of the norm.
            let reference = Mat::eigen(&a).expect("faer's default converges here");
            let sort = |v: &mut Vec<c64>| {
                v.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)))
            };
            let mut ours = values.clone();
            let mut theirs: Vec<c64> = (0..n).map(|k| reference.S()[k]).collect();
            sort(&mut ours);
            sort(&mut theirs);
            for (x, y) in ours.iter().zip(&theirs) {
                assert!((x - y).norm() < 1e-10 * n as f64, "n = {n}: {x} vs {y}");
            }
        }
    }

    #[test]
    fn a_damped_spring_chain_has_its_analytic_eigenvalues() {
        // n equal masses m in a fixed-fixed chain of springs k with dampers c = α·k
        // (proportional damping): modes ω_j = 2√(k/m)·sin(jπ/(2(n+1))), ζ_j = α·ω_j/2, so
        // λ = −ζω ± iω√(1 − ζ²). First-order form [[0, I], [−K/m, −C/m]], 2n = 160 states.
        let (n, k, m, alpha) = (80usize, 1.0e5, 10.0, 1.0e-3);
        let a = Mat::from_fn(2 * n, 2 * n, |i, j| {
            let stiffness = |p: usize, q: usize| {
                if p == q {
                    2.0
                } else if p.abs_diff(q) == 1 {
                    -1.0
                } else {
                    0.0
                }
            };
            match (i < n, j < n) {
                (true, true) => 0.0,
                (true, false) => f64::from(u8::from(j - n == i)),
                (false, true) => -k * stiffness(i - n, j) / m,
                (false, false) => -alpha * k * stiffness(i - n, j - n) / m,
            }
        });
        let (values, _) = eigen_unblocked(a.as_ref()).expect("converges");
        let mut upper: Vec<c64> = values.into_iter().filter(|v| v.im > 0.0).collect();
        upper.sort_by(|x, y| x.im.total_cmp(&y.im));
        assert_eq!(upper.len(), n);
        for (j, lambda) in upper.iter().enumerate() {
            let omega = 2.0
                * (k / m).sqrt()
                * ((j + 1) as f64 * std::f64::consts::PI / (2.0 * (n + 1) as f64)).sin();
            let zeta = alpha * omega / 2.0;
            // Relative 1e-9: the eigenvalues of this symmetric-definite pencil are well
            // conditioned (the first-order matrix is diagonalisable with orthogonal modes).
            let expected = c64::new(-zeta * omega, omega * (1.0 - zeta * zeta).sqrt());
            assert!((lambda - expected).norm() < 1e-9 * omega, "mode {j}: {lambda} vs {expected}");
        }
    }
}
