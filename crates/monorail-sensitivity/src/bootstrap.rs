//! Bootstrap resamples of the index estimators, computed as weighted sums.
//!
//! A resample draws n base rows with replacement; row k then enters every mean with its
//! multiplicity w_k (Σ w_k = n). Each estimator is a ratio of such means, so a resample's
//! indices follow from dot products of the weight vector with per-row columns computed once:
//! c_sum = y_A + y_B and c_sq = y_A² + y_B² (for Var), t1ᵢ = y_B(y_ABⁱ − y_A) (for Sᵢ),
//! t2ᵢ = (y_A − y_ABⁱ)² (for STᵢ). This equals evaluating the estimators on the gathered rows
//! (SALib's `A[r]`, `AB[r, j]`, `B[r]`) up to summation order, and turns random gathers into
//! streaming dot products shared by a group of resamples.
//!
//! Every (resample, column) sum runs over the rows in fixed blocks and fixed lanes, so results
//! do not depend on how resamples are grouped or on the thread count.

use crate::estimators::OutputSamples;

/// Rows per block of the blocked weighted sums (a block of a column is 8 KiB).
const BLOCK_ROWS: usize = 1024;

/// The per-row columns of one output.
#[derive(Debug, Clone)]
pub(crate) struct BootstrapColumns {
    n: usize,
    n_params: usize,
    /// Column c at `[c * n..(c + 1) * n]`: c_sum, c_sq, t1 (D columns), t2 (D columns), and
    /// with second order y_A·y_B.
    columns: Vec<f64>,
    second_order: bool,
}

impl BootstrapColumns {
    /// Builds the columns of `samples`.
    pub(crate) fn new(samples: &OutputSamples, second_order: bool) -> Self {
        let n = samples.n;
        let d = samples.n_params;
        let n_cols = 2 + 2 * d + usize::from(second_order);
        let mut columns = Vec::with_capacity(n_cols * n);
        let (ya, yb) = (&samples.ya, &samples.yb);
        columns.extend((0..n).map(|k| ya[k] + yb[k]));
        columns.extend((0..n).map(|k| ya[k] * ya[k] + yb[k] * yb[k]));
        for i in 0..d {
            let yab = samples.ab(i);
            columns.extend((0..n).map(|k| yb[k] * (yab[k] - ya[k])));
        }
        for i in 0..d {
            let yab = samples.ab(i);
            columns.extend((0..n).map(|k| (ya[k] - yab[k]) * (ya[k] - yab[k])));
        }
        if second_order {
            columns.extend((0..n).map(|k| ya[k] * yb[k]));
        }
        Self { n, n_params: d, columns, second_order }
    }

    fn n_cols(&self) -> usize {
        self.columns.len() / self.n
    }

    fn column(&self, c: usize) -> &[f64] {
        &self.columns[c * self.n..(c + 1) * self.n]
    }
}

/// Values per resample in the output layout: D first-order, D total, and with second order
/// the D(D−1)/2 pairs i < j in row-major order.
pub(crate) fn values_per_resample(n_params: usize, second_order: bool) -> usize {
    2 * n_params + if second_order { n_params * (n_params - 1) / 2 } else { 0 }
}

/// Σ a_k b_k with four fixed lanes (vectorisable; order independent of the caller).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut lanes = [0.0; 4];
    let (a4, a_rest) = a.split_at(a.len() - a.len() % 4);
    let (b4, b_rest) = b.split_at(a4.len());
    for (x, y) in a4.chunks_exact(4).zip(b4.chunks_exact(4)) {
        for lane in 0..4 {
            lanes[lane] += x[lane] * y[lane];
        }
    }
    let mut tail = 0.0;
    for (x, y) in a_rest.iter().zip(b_rest) {
        tail += x * y;
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + tail
}

/// Estimates of one output for a group of resamples given their weights (each of length n);
/// `out[g]` receives resample g's values in the [`values_per_resample`] layout.
pub(crate) fn estimate_group(
    samples: &OutputSamples,
    columns: &BootstrapColumns,
    weights: &[Vec<f64>],
    scratch: &mut Vec<f64>,
    out: &mut [Vec<f64>],
) {
    let n = columns.n;
    let d = columns.n_params;
    let n_cols = columns.n_cols();
    let n_group = weights.len();
    // sums[g * n_cols + c] = Σ_k w_gk · column_c[k], blocked over rows.
    let mut sums = vec![0.0; n_group * n_cols];
    for block_start in (0..n).step_by(BLOCK_ROWS) {
        let block = block_start..(block_start + BLOCK_ROWS).min(n);
        for c in 0..n_cols {
            let col = &columns.column(c)[block.clone()];
            for (g, w) in weights.iter().enumerate() {
                sums[g * n_cols + c] += dot(&w[block.clone()], col);
            }
        }
    }
    let n_f = n as f64;
    for (g, w) in weights.iter().enumerate() {
        let sums = &sums[g * n_cols..(g + 1) * n_cols];
        let mean = sums[0] / (2.0 * n_f);
        // Y is standardised (mean ≈ 0, Var ≈ 1), so E[y²] − E[y]² loses nothing here.
        let var = sums[1] / (2.0 * n_f) - mean * mean;
        let usable = var > f64::EPSILON;
        let values = &mut out[g];
        for i in 0..d {
            values[i] = if usable { sums[2 + i] / n_f / var } else { 0.0 };
            values[d + i] = if usable { 0.5 * (sums[2 + d + i] / n_f) / var } else { 0.0 };
        }
        if columns.second_order {
            let mean_ab = sums[2 + 2 * d] / n_f;
            let mut pair_idx = 2 * d;
            for i in 0..d {
                scratch.clear();
                scratch.extend(samples.ba(i).iter().zip(w).map(|(y, wk)| y * wk));
                for j in i + 1..d {
                    let v_ij = (dot(scratch, samples.ab(j)) / n_f - mean_ab) / var;
                    values[pair_idx] = if usable { v_ij - values[i] - values[j] } else { 0.0 };
                    pair_idx += 1;
                }
            }
        }
    }
}
