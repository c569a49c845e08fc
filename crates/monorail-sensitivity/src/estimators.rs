//! The Sobol' index estimators on one output, as SALib's `analyze.sobol` computes them.
//!
//! With f_A, f_B, f_ABⁱ, f_BAⁱ the outputs of matching rows and Var the population variance of
//! the concatenated [f_A; f_B] (2N values, ddof = 0):
//! - first order (Saltelli et al. 2010; paper Eq. (48)): Sᵢ = mean(f_B·(f_ABⁱ − f_A)) / Var;
//! - total effect (Jansen 1999; paper Eq. (49)): STᵢ = ½·mean((f_A − f_ABⁱ)²) / Var;
//! - second order (Saltelli 2002): Sᵢⱼ = mean(f_BAⁱ·f_ABʲ − f_A·f_B)/Var − Sᵢ − Sⱼ.
//!
//! Outputs are first standardised, Y ← (Y − mean)/std over every kept row (SALib does the same;
//! the centring matters: Sᵢ's estimator is not shift invariant at finite N). When Var ≤ machine
//! epsilon every index is 0, as in SALib.

use crate::evaluate::ModelOutputs;

/// One output's standardised samples, compacted to the kept base rows.
#[derive(Debug, Clone)]
pub(crate) struct OutputSamples {
    /// Kept base rows n.
    pub(crate) n: usize,
    pub(crate) n_params: usize,
    pub(crate) ya: Vec<f64>,
    pub(crate) yb: Vec<f64>,
    /// Column i at `[i * n..(i + 1) * n]`.
    pub(crate) yab: Vec<f64>,
    /// Column i at `[i * n..(i + 1) * n]`; empty without BA rows.
    pub(crate) yba: Vec<f64>,
}

impl OutputSamples {
    /// Splits output `output_idx` by row kind (SALib's `separate_output_values`) and
    /// standardises it.
    pub(crate) fn extract(outputs: &ModelOutputs, output_idx: usize) -> Self {
        let layout = outputs.layout();
        let n_params = layout.n_params();
        let block_len = layout.block_len();
        let n_outputs = outputs.n_outputs();
        let values = outputs.values();
        let kept: Vec<usize> =
            (0..layout.n_base()).filter(|base_idx| outputs.is_kept(*base_idx)).collect();
        let n = kept.len();
        let at = |base_idx: usize, offset: usize| {
            values[(base_idx * block_len + offset) * n_outputs + output_idx]
        };
        // Standardise over every kept row, as SALib's `(Y - Y.mean()) / Y.std()`.
        let n_values = (n * block_len) as f64;
        let mut sum = 0.0;
        for base_idx in &kept {
            for offset in 0..block_len {
                sum += at(*base_idx, offset);
            }
        }
        let mean = sum / n_values;
        let mut sum_sq = 0.0;
        for base_idx in &kept {
            for offset in 0..block_len {
                let d = at(*base_idx, offset) - mean;
                sum_sq += d * d;
            }
        }
        let std = (sum_sq / n_values).sqrt();
        let scale = if std > 0.0 { std } else { 1.0 };
        let standard = |y: f64| (y - mean) / scale;
        let ya = kept.iter().map(|b| standard(at(*b, 0))).collect();
        let yb = kept.iter().map(|b| standard(at(*b, block_len - 1))).collect();
        let mut yab = Vec::with_capacity(n_params * n);
        for i in 0..n_params {
            yab.extend(kept.iter().map(|b| standard(at(*b, 1 + i))));
        }
        let mut yba = Vec::new();
        if layout.second_order() {
            yba.reserve(n_params * n);
            for i in 0..n_params {
                yba.extend(kept.iter().map(|b| standard(at(*b, 1 + n_params + i))));
            }
        }
        Self { n, n_params, ya, yb, yab, yba }
    }

    pub(crate) fn ab(&self, i: usize) -> &[f64] {
        &self.yab[i * self.n..(i + 1) * self.n]
    }

    pub(crate) fn ba(&self, i: usize) -> &[f64] {
        &self.yba[i * self.n..(i + 1) * self.n]
    }
}

/// Population variance of the concatenation [a; b], two-pass.
pub(crate) fn pooled_variance(a: &[f64], b: &[f64]) -> f64 {
    let n = (a.len() + b.len()) as f64;
    let mean = (a.iter().sum::<f64>() + b.iter().sum::<f64>()) / n;
    let sum_sq: f64 = a.iter().chain(b).map(|y| (y - mean) * (y - mean)).sum();
    sum_sq / n
}

/// Whether max − min of [a; b] is at most machine epsilon (SALib's constant-output test).
pub(crate) fn is_constant(a: &[f64], b: &[f64]) -> bool {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for y in a.iter().chain(b) {
        lo = lo.min(*y);
        hi = hi.max(*y);
    }
    hi - lo <= f64::EPSILON
}

/// Index estimates of one output (one sample or one bootstrap resample).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Estimates {
    pub(crate) s1: Vec<f64>,
    pub(crate) st: Vec<f64>,
    /// Row-major D×D, filled for i < j only (NaN elsewhere); empty without second order.
    pub(crate) s2: Vec<f64>,
}

/// First-order and total indices of every parameter, from the first `m` samples.
pub(crate) fn first_and_total(
    samples: &OutputSamples,
    m: usize,
    s1: &mut [f64],
    st: &mut [f64],
) -> f64 {
    let ya = &samples.ya[..m];
    let yb = &samples.yb[..m];
    let var = pooled_variance(ya, yb);
    let usable = var > f64::EPSILON && !is_constant(ya, yb);
    for i in 0..samples.n_params {
        let yab = &samples.ab(i)[..m];
        let (mut sum_first, mut sum_total) = (0.0, 0.0);
        for k in 0..m {
            sum_first += yb[k] * (yab[k] - ya[k]);
            let d = ya[k] - yab[k];
            sum_total += d * d;
        }
        let m_f = m as f64;
        (s1[i], st[i]) = if usable {
            (sum_first / m_f / var, 0.5 * (sum_total / m_f) / var)
        } else {
            (0.0, 0.0)
        };
    }
    if usable { var } else { 0.0 }
}

/// Point estimates from the first `m` samples (all of them for the full analysis).
pub(crate) fn estimate(samples: &OutputSamples, m: usize, second_order: bool) -> Estimates {
    let d = samples.n_params;
    let mut s1 = vec![0.0; d];
    let mut st = vec![0.0; d];
    let var = first_and_total(samples, m, &mut s1, &mut st);
    let mut s2 = Vec::new();
    if second_order {
        s2 = vec![f64::NAN; d * d];
        let ya = &samples.ya[..m];
        let yb = &samples.yb[..m];
        for i in 0..d {
            let yba = &samples.ba(i)[..m];
            for j in i + 1..d {
                let yab = &samples.ab(j)[..m];
                let mut sum = 0.0;
                for k in 0..m {
                    sum += yba[k] * yab[k] - ya[k] * yb[k];
                }
                s2[i * d + j] = if var > 0.0 { sum / m as f64 / var - s1[i] - s1[j] } else { 0.0 };
            }
        }
    }
    Estimates { s1, st, s2 }
}
