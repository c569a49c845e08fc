//! Modal analysis of a [`MultibodySystem`] in minimal coordinates: eigenvalues and eigenvectors
//! of the linearised system matrix (faer), reported as natural frequency, damping ratio and the
//! body coordinate with the largest share of each mode.
//!
//! For an eigenvalue `λ = σ ± iω_d`: natural frequency `f_n = |λ|/2π` (Hz), damped frequency
//! `ω_d/2π`, damping ratio `ζ = −σ/|λ|`. The share of body coordinate `(b, a)` in a mode is its
//! mass-weighted squared amplitude `M_a·|φ_{b,a}|²` (mass for translations, the diagonal of the
//! body inertia for rotations) over the sum of all body coordinates; for an oscillatory mode
//! this is its share of the modal kinetic energy (up to the off-diagonal inertia terms).

use faer::Mat;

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
        let eigen = Mat::eigen(a).map_err(|_| DynamicsError::EigenNoConvergence { n_states: n })?;
        let values = eigen.S();
        let vectors = eigen.U();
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
