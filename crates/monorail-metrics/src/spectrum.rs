//! The FFT engine shared by the Sperling and ISO 2631 analyses: one planner, cached plans,
//! caller-owned buffers, and two real records per complex transform.
//!
//! Two real sequences a, b of length n are transformed together as z = a + i·b. With
//! Z = FFT(z), A_k = (Z_k + conj Z_{n−k})/2 and B_k = (Z_k − conj Z_{n−k})/(2i), so one complex
//! FFT gives both spectra: half the work of two transforms. A sensor point's lateral and
//! vertical records are one such pair; a single record pairs its own consecutive segments.

use std::sync::Arc;

use rustfft::{Fft, FftPlanner, num_complex::Complex};

/// Planner, the last plan, and the complex buffer and scratch of one analyser.
///
/// Nothing here allocates once the buffers have grown to the largest length seen.
pub(crate) struct SpectralEngine {
    planner: FftPlanner<f64>,
    plan: Option<Arc<dyn Fft<f64>>>,
    buffer: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
}

impl std::fmt::Debug for SpectralEngine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpectralEngine")
            .field("plan_len", &self.plan.as_ref().map(|p| p.len()))
            .field("buffer_len", &self.buffer.len())
            .finish_non_exhaustive()
    }
}

impl SpectralEngine {
    pub(crate) fn new() -> Self {
        Self { planner: FftPlanner::new(), plan: None, buffer: Vec::new(), scratch: Vec::new() }
    }

    /// The complex input buffer of length `n`, to be filled with a_j + i·b_j before
    /// [`Self::transform_pair`]. Plans the length-`n` FFT if it is not the cached one.
    pub(crate) fn input(&mut self, n: usize) -> &mut [Complex<f64>] {
        if self.plan.as_ref().is_none_or(|p| p.len() != n) {
            let plan = self.planner.plan_fft_forward(n);
            let scratch_len = plan.get_inplace_scratch_len();
            if self.scratch.len() < scratch_len {
                self.scratch.resize(scratch_len, Complex::default());
            }
            self.plan = Some(plan);
        }
        if self.buffer.len() < n {
            self.buffer.resize(n, Complex::default());
        }
        &mut self.buffer[..n]
    }

    /// Transforms the buffer filled through [`Self::input`] (length `n`) and writes the
    /// one-sided squared magnitudes |A_k|², |B_k|² of the two real sequences, k = 0 … n/2,
    /// into `power_a` and `power_b` (each at least n/2 + 1 long). The DFT is unnormalised:
    /// A_k = Σ_j a_j e^{−2πijk/n}.
    pub(crate) fn transform_pair(&mut self, n: usize, power_a: &mut [f64], power_b: &mut [f64]) {
        let plan = self.plan.as_ref().expect("invariant: input() planned this length");
        debug_assert_eq!(plan.len(), n);
        let scratch_len = plan.get_inplace_scratch_len();
        let buffer = &mut self.buffer[..n];
        plan.process_with_scratch(buffer, &mut self.scratch[..scratch_len]);
        // k = 0 pairs with itself; k ≥ 1 with n − k (no modulo in the loop).
        let z0 = buffer[0];
        power_a[0] = z0.re * z0.re;
        power_b[0] = z0.im * z0.im;
        let n_half = n / 2;
        // Iterators instead of indices: no bounds checks, so the loop vectorises.
        let forward = buffer[1..=n_half].iter();
        let mirrored = buffer[n - n_half..].iter().rev();
        let outputs = power_a[1..=n_half].iter_mut().zip(power_b[1..=n_half].iter_mut());
        for ((zk, zm), (pa, pb)) in forward.zip(mirrored).zip(outputs) {
            let zc = zm.conj();
            *pa = 0.25 * (zk + zc).norm_sqr();
            *pb = 0.25 * (zk - zc).norm_sqr();
        }
    }
}

/// Removes a constant (`Detrend::Mean`) or a least-squares line (`Detrend::Linear`) from a
/// segment: returns (offset, slope) such that the detrended value at sample j is
/// x_j − offset − slope·(j − (n − 1)/2).
pub(crate) fn trend(samples: &[f64], linear: bool) -> (f64, f64) {
    let n = samples.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    let n_f = n as f64;
    let mean = crate::lanes::sum(samples) / n_f;
    if !linear || n < 2 {
        return (mean, 0.0);
    }
    let centre = 0.5 * (n_f - 1.0);
    let lanes = crate::lanes::LANES;
    let mut acc = [0.0; crate::lanes::LANES];
    let chunks = samples.chunks_exact(lanes);
    let tail_start = n - chunks.remainder().len();
    for (chunk_idx, chunk) in chunks.enumerate() {
        for l in 0..lanes {
            let j = (chunk_idx * lanes + l) as f64;
            acc[l] += (j - centre) * (chunk[l] - mean);
        }
    }
    let mut cross = crate::lanes::total(&acc);
    for (j, &x) in samples.iter().enumerate().skip(tail_start) {
        cross += (j as f64 - centre) * (x - mean);
    }
    // Σ (j − centre)² over j = 0 … n−1 = n(n² − 1)/12.
    let spread = n_f * (n_f * n_f - 1.0) / 12.0;
    (mean, cross / spread)
}
