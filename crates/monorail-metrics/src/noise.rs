//! The adiabatic pressure of the trapped air (Eqs. 28–31) as a function of the contact
//! half-chord, and its r.m.s. fluctuation over a record, evaluated fast.
//!
//! For a tyre of radius R and width H, the half-chord of the contact patch is
//! a = √(δ(2R − δ)) = A_t/(2H) (Eq. 26), and the swept volume is ΔV = H·R²(2θ − sin 2θ)/2 with
//! sin θ = a/R. The pressure excess q = p/p₀ − 1 = (V₀/(V₀ − ΔV))^α − 1 is therefore a smooth
//! function of a alone, and the wear pass already computes a for every sample.
//!
//! Evaluating q exactly costs four transcendental calls per sample (asin, sin, ln, exp), which
//! dominated a run's metrics. Instead, per tyre, q is interpolated by a Chebyshev polynomial on
//! the record's own range [a_min, a_max] (degree 8, 16, 32 or 64, the first that passes), and
//! the polynomial is evaluated by Clenshaw's recurrence over the samples, eight at a time so
//! that the compiler vectorises it. A fit is accepted only if, at the d + 2 extrema of T_{d+1}
//! (where interpolation error peaks, endpoints included), it matches the exact q within
//! 1e-10 of q's range on the interval plus 32 ulps of its size (the exact q's own rounding
//! noise); trailing coefficients whose summed magnitude fits in the remaining margin are then
//! dropped. Because the standard deviation moves by at most the sup-norm of the error, the
//! r.m.s. pressure p₀·std(q) is within 1e-10·range(q) + 32ε·max|q| (in units of p₀) of the
//! exact evaluation: a few 1e-10 relative for any record that is not a single spike or a
//! fluctuation at the rounding level, i.e. 10⁻⁸ dB. If no degree passes (a record reaching δ ≈ R,
//! or a V₀ barely above the largest ΔV, puts a singularity next to the interval), every sample
//! is evaluated exactly.

use crate::lanes::{LANES, total};

/// Pressure model of one tyre: geometry, trapped volume and α.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PressureModel {
    pub(crate) radius_m: f64,
    pub(crate) width_m: f64,
    pub(crate) trapped_volume_m3: f64,
    pub(crate) alpha: f64,
}

/// Reusable buffers of the fit.
#[derive(Debug, Default)]
pub(crate) struct FitScratch {
    coeffs: Vec<f64>,
    node_values: Vec<f64>,
    /// (t, exact q) at the check points of the last fit, and its tolerance.
    checks: Vec<(f64, f64)>,
    tolerance: f64,
    /// Monomial coefficients in t of the last fit, and the work rows of the conversion.
    monomial: Vec<f64>,
    basis: [Vec<f64>; 3],
}

const FIT_DEGREES: [usize; 4] = [8, 16, 32, 64];
/// Accepted interpolation error, relative to the range of q on the interval (module doc).
const FIT_TOLERANCE: f64 = 1e-10;
/// Allowance for rounding, in ulps of max|q|: the exact q itself (asin, x − sin x, ln, exp)
/// carries a few ulps of noise, which the interpolant passes on times its Lebesgue constant
/// (about 2–3 at these degrees); 32 ulps leaves a margin over ~10.
const ROUNDING_ULPS: f64 = 32.0;

impl PressureModel {
    /// ΔV/V₀ at half-chord `half_chord_m`.
    pub(crate) fn volume_fraction(&self, half_chord_m: f64) -> f64 {
        let r = self.radius_m;
        let theta = (half_chord_m / r).clamp(0.0, 1.0).asin();
        0.5 * self.width_m * r * r * crate::tyres::x_minus_sin(2.0 * theta) / self.trapped_volume_m3
    }

    /// q = (V₀/V)^α − 1 = (1 − u)^{−α} − 1 at half-chord `half_chord_m`, without cancellation
    /// for small u; NaN once u ≥ 1.
    pub(crate) fn excess(&self, half_chord_m: f64) -> f64 {
        let u = self.volume_fraction(half_chord_m);
        (-self.alpha * (-u).ln_1p()).exp_m1()
    }

    /// Population standard deviation of q over the samples `half_chords_m` (all within
    /// [lo, hi]), by a verified Chebyshev fit or, failing that, exactly. `force_exact` skips
    /// the fit (for tests).
    pub(crate) fn excess_std(
        &self,
        half_chords_m: &[f64],
        lo: f64,
        hi: f64,
        scratch: &mut FitScratch,
        force_exact: bool,
    ) -> f64 {
        self.excess_moments(half_chords_m, lo, hi, scratch, force_exact).std()
    }

    /// The shifted sums of q over the samples `half_chords_m` (all within [lo, hi]) that
    /// [`Self::excess_std`] reduces: by a verified Chebyshev fit or, failing that, exactly.
    pub(crate) fn excess_moments(
        &self,
        half_chords_m: &[f64],
        lo: f64,
        hi: f64,
        scratch: &mut FitScratch,
        force_exact: bool,
    ) -> ShiftedMoments {
        if half_chords_m.is_empty() || hi <= lo {
            // Every sample has the same q (or there is none): no fluctuation.
            let shift = if half_chords_m.is_empty() { 0.0 } else { self.excess(lo) };
            return ShiftedMoments { n: half_chords_m.len(), shift, sum: 0.0, sum_sq: 0.0 };
        }
        if !force_exact && self.fit_any(lo, hi, scratch).is_some() {
            if monomial_passes(scratch) {
                let (sum, sum_sq) = sums_by_horner(&scratch.monomial, half_chords_m, lo, hi);
                let shift = scratch.monomial[0];
                return ShiftedMoments { n: half_chords_m.len(), shift, sum, sum_sq };
            }
            let (sum, sum_sq) = sums_by_clenshaw(&scratch.coeffs, half_chords_m, lo, hi);
            let shift = scratch.coeffs[0];
            return ShiftedMoments { n: half_chords_m.len(), shift, sum, sum_sq };
        }
        self.moments_exact(half_chords_m)
    }

    /// The first degree of [`FIT_DEGREES`] whose fit on [lo, hi] passes, with its coefficients
    /// in `scratch`; `None` if none does.
    pub(crate) fn fit_any(&self, lo: f64, hi: f64, scratch: &mut FitScratch) -> Option<usize> {
        FIT_DEGREES.into_iter().find(|&degree| self.fit(lo, hi, degree, scratch))
    }

    fn moments_exact(&self, half_chords_m: &[f64]) -> ShiftedMoments {
        let q_ref = self.excess(half_chords_m[0]);
        let (mut sum, mut sum_sq) = (0.0, 0.0);
        for &a in half_chords_m {
            let d = self.excess(a) - q_ref;
            sum += d;
            sum_sq += d * d;
        }
        ShiftedMoments { n: half_chords_m.len(), shift: q_ref, sum, sum_sq }
    }

    /// Chebyshev interpolant of degree `degree` of q on [lo, hi] at first-kind nodes, into
    /// `scratch.coeffs`; true if it passes the accuracy check of the module doc.
    fn fit(&self, lo: f64, hi: f64, degree: usize, scratch: &mut FitScratch) -> bool {
        let n_nodes = degree + 1;
        let (mid, half) = (0.5 * (hi + lo), 0.5 * (hi - lo));
        let at = |t: f64| (mid + half * t).clamp(lo, hi);
        scratch.node_values.clear();
        scratch.coeffs.clear();
        scratch.coeffs.resize(n_nodes, 0.0);
        let mut value_min = f64::INFINITY;
        let mut value_max = f64::NEG_INFINITY;
        let mut magnitude = 0.0_f64;
        for j in 0..n_nodes {
            let t = (std::f64::consts::PI * (j as f64 + 0.5) / n_nodes as f64).cos();
            let value = self.excess(at(t));
            if !value.is_finite() {
                return false;
            }
            scratch.node_values.push(value);
            (value_min, value_max) = (value_min.min(value), value_max.max(value));
            magnitude = magnitude.max(value.abs());
            // c_k += f_j·T_k(t_j), T_k by the three-term recurrence.
            let (mut t_prev, mut t_cur) = (1.0, t);
            scratch.coeffs[0] += value;
            for k in 1..n_nodes {
                scratch.coeffs[k] += value * t_cur;
                (t_prev, t_cur) = (t_cur, 2.0 * t * t_cur - t_prev);
            }
        }
        let norm = 2.0 / n_nodes as f64;
        for c in &mut scratch.coeffs {
            *c *= norm;
        }
        scratch.coeffs[0] *= 0.5;
        // Check at the extrema of T_{d+1}: t_i = cos(πi/(d+1)), i = 0 … d+1.
        scratch.checks.clear();
        for i in 0..=n_nodes {
            let t = (std::f64::consts::PI * i as f64 / n_nodes as f64).cos();
            let exact = self.excess(at(t));
            if !exact.is_finite() {
                return false;
            }
            (value_min, value_max) = (value_min.min(exact), value_max.max(exact));
            magnitude = magnitude.max(exact.abs());
            scratch.checks.push((t, exact));
        }
        let coeffs = &scratch.coeffs;
        let worst_error = scratch
            .checks
            .iter()
            .map(|&(t, exact)| (coeffs[0] + clenshaw_tail(coeffs, t) - exact).abs())
            .fold(0.0_f64, f64::max);
        let tolerance =
            FIT_TOLERANCE * (value_max - value_min) + ROUNDING_ULPS * f64::EPSILON * magnitude;
        scratch.tolerance = tolerance;
        if worst_error > tolerance {
            return false;
        }
        // Drop trailing coefficients while the bound Σ|c_k| on what they add keeps the total
        // within the tolerance (|T_k| ≤ 1 on [−1, 1]): fewer Clenshaw steps per sample.
        let mut slack = tolerance - worst_error;
        while scratch.coeffs.len() > 2 {
            let last = scratch.coeffs[scratch.coeffs.len() - 1].abs();
            if last > slack {
                break;
            }
            slack -= last;
            scratch.coeffs.pop();
        }
        true
    }
}

/// Converts the accepted Chebyshev series in `scratch.coeffs` to monomials in t
/// (`scratch.monomial`, constant term dropped) and checks that form at the fit's check points
/// with the fit's tolerance. Horner's rule costs half of Clenshaw's per sample, but the
/// conversion can amplify rounding for slowly decaying series, hence the check.
fn monomial_passes(scratch: &mut FitScratch) -> bool {
    let n_coeffs = scratch.coeffs.len();
    scratch.monomial.clear();
    scratch.monomial.resize(n_coeffs, 0.0);
    let [previous, current, next] = &mut scratch.basis;
    // T_0 = 1 and T_1 = t as monomial rows; T_{k+1} = 2t·T_k − T_{k−1}.
    for row in [&mut *previous, &mut *current, &mut *next] {
        row.clear();
        row.resize(n_coeffs + 1, 0.0);
    }
    previous[0] = 1.0;
    current[1] = 1.0;
    scratch.monomial[0] = scratch.coeffs[0];
    if n_coeffs > 1 {
        scratch.monomial[1] += scratch.coeffs[1];
    }
    for k in 2..n_coeffs {
        next[0] = -previous[0];
        for m in 1..=k {
            next[m] = 2.0 * current[m - 1] - previous[m];
        }
        for m in 0..=k {
            scratch.monomial[m] += scratch.coeffs[k] * next[m];
        }
        std::mem::swap(previous, current);
        std::mem::swap(current, next);
    }
    let poly = &scratch.monomial;
    let worst_error = scratch
        .checks
        .iter()
        .map(|&(t, exact)| (poly[0] + horner_tail(poly, t) - exact).abs())
        .fold(0.0_f64, f64::max);
    worst_error <= scratch.tolerance
}

/// Σ_{m≥1} p_m t^m by Horner's rule (the value minus p₀).
fn horner_tail(poly: &[f64], t: f64) -> f64 {
    let mut acc = 0.0;
    for &p in poly[1..].iter().rev() {
        acc = acc * t + p;
    }
    acc * t
}

/// Σe and Σe² of the monomial series less its constant term, e, over the samples, mapped from
/// [lo, hi] to [−1, 1]; eight samples at a time.
fn sums_by_horner(poly: &[f64], samples: &[f64], lo: f64, hi: f64) -> (f64, f64) {
    let scale = 2.0 / (hi - lo);
    let shift = (hi + lo) / (hi - lo);
    // Values are taken relative to p₀ (a constant shift leaves the deviation unchanged).
    let mut sum = [0.0; LANES];
    let mut sum_sq = [0.0; LANES];
    let (chunks, remainder) = samples.as_chunks::<LANES>();
    for chunk in chunks {
        let mut t = [0.0; LANES];
        for l in 0..LANES {
            t[l] = (chunk[l] * scale - shift).clamp(-1.0, 1.0);
        }
        let mut acc = [0.0; LANES];
        for &p in poly[1..].iter().rev() {
            for l in 0..LANES {
                acc[l] = acc[l] * t[l] + p;
            }
        }
        for l in 0..LANES {
            let e = acc[l] * t[l];
            sum[l] += e;
            sum_sq[l] += e * e;
        }
    }
    let mut sum_all = total(&sum);
    let mut sum_sq_all = total(&sum_sq);
    for &a in remainder {
        let e = horner_tail(poly, (a * scale - shift).clamp(-1.0, 1.0));
        sum_all += e;
        sum_sq_all += e * e;
    }
    (sum_all, sum_sq_all)
}

/// Σ_{k≥1} c_k T_k(t) by Clenshaw's recurrence (the value minus c₀).
fn clenshaw_tail(coeffs: &[f64], t: f64) -> f64 {
    let (mut b1, mut b2) = (0.0, 0.0);
    for &c in coeffs[1..].iter().rev() {
        let b0 = c + 2.0 * t * b1 - b2;
        (b2, b1) = (b1, b0);
    }
    t * b1 - b2
}

/// Σe and Σe² of the Chebyshev series less c₀ (which shifts every value equally), e, over the
/// samples, mapped from [lo, hi] to [−1, 1].
fn sums_by_clenshaw(coeffs: &[f64], samples: &[f64], lo: f64, hi: f64) -> (f64, f64) {
    let scale = 2.0 / (hi - lo);
    let shift = (hi + lo) / (hi - lo);
    let mut sum = [0.0; LANES];
    let mut sum_sq = [0.0; LANES];
    let (chunks, remainder) = samples.as_chunks::<LANES>();
    for chunk in chunks {
        let mut t = [0.0; LANES];
        for l in 0..LANES {
            t[l] = (chunk[l] * scale - shift).clamp(-1.0, 1.0);
        }
        let mut b1 = [0.0; LANES];
        let mut b2 = [0.0; LANES];
        for &c in coeffs[1..].iter().rev() {
            for l in 0..LANES {
                let b0 = c + 2.0 * t[l] * b1[l] - b2[l];
                b2[l] = b1[l];
                b1[l] = b0;
            }
        }
        for l in 0..LANES {
            let e = t[l] * b1[l] - b2[l];
            sum[l] += e;
            sum_sq[l] += e * e;
        }
    }
    let mut sum_all = total(&sum);
    let mut sum_sq_all = total(&sum_sq);
    for &a in remainder {
        let e = clenshaw_tail(coeffs, (a * scale - shift).clamp(-1.0, 1.0));
        sum_all += e;
        sum_sq_all += e * e;
    }
    (sum_all, sum_sq_all)
}

/// The sums of n values q taken relative to a shift: Σd and Σd² with d = q − shift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ShiftedMoments {
    pub(crate) n: usize,
    pub(crate) shift: f64,
    pub(crate) sum: f64,
    pub(crate) sum_sq: f64,
}

impl ShiftedMoments {
    /// The population variance Σd²/n − (Σd/n)², clamped at 0 against rounding (0 for n = 0).
    pub(crate) fn variance(&self) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        let n_f = self.n as f64;
        let mean = self.sum / n_f;
        (self.sum_sq / n_f - mean * mean).max(0.0)
    }

    /// √(Σd²/n − (Σd/n)²), clamped at 0 against rounding.
    pub(crate) fn std(&self) -> f64 {
        self.variance().sqrt()
    }

    /// The mean of the values, shift + Σd/n (the shift for n = 0).
    pub(crate) fn mean(&self) -> f64 {
        if self.n == 0 { self.shift } else { self.shift + self.sum / self.n as f64 }
    }
}
