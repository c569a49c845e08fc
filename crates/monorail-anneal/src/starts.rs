//! Starting points of the chains, Eq. (53): B = b_b + (b_s − b_b)∘l with l ∈ [0, 1)ⁿˣᴰ.

use rand_xoshiro::Xoshiro256PlusPlus;
use sobol::{Sobol, params::JoeKuoD6};

use crate::{
    bounds::Bounds,
    config::StartDesign,
    error::AnnealError,
    rng::{design_stream, index, uniform01},
};

/// Largest dimension of the bundled Joe–Kuo direction numbers (`new-joe-kuo-6.1000`).
pub(crate) const SOBOL_MAX_DIM: usize = 1000;

/// Fills `out` (row-major n × D, n = `chain_rngs.len()`) with the starts of `design`.
///
/// Uniform starts draw row i from `chain_rngs[i]`; the joint designs draw from the design stream
/// of `seed`, leaving the chain streams untouched.
pub(crate) fn draw_starts(
    design: StartDesign,
    bounds: &Bounds,
    seed: u64,
    chain_rngs: &mut [&mut Xoshiro256PlusPlus],
    out: &mut [f64],
) -> Result<(), AnnealError> {
    let dim = bounds.dim();
    let n = chain_rngs.len();
    debug_assert_eq!(out.len(), n * dim);
    match design {
        StartDesign::Uniform => {
            for (row, rng) in out.chunks_exact_mut(dim).zip(chain_rngs.iter_mut()) {
                for (j, x) in row.iter_mut().enumerate() {
                    *x = bounds.from_unit(j, uniform01(rng));
                }
            }
        }
        StartDesign::LatinHypercube => {
            let mut rng = design_stream(seed);
            let mut perm: Vec<usize> = (0..n).collect();
            for j in 0..dim {
                for i in 0..n {
                    perm[i] = i;
                }
                // Fisher–Yates shuffle.
                for i in (1..n).rev() {
                    perm.swap(i, index(&mut rng, i + 1));
                }
                for i in 0..n {
                    let u = (perm[i] as f64 + uniform01(&mut rng)) / n as f64;
                    out[i * dim + j] = bounds.from_unit(j, u);
                }
            }
        }
        StartDesign::Sobol => {
            let params = JoeKuoD6::standard();
            if dim > SOBOL_MAX_DIM.min(sobol::SobolParams::max_dims(&params)) {
                return Err(AnnealError::TooManyDimensionsForSobol { dim, max: SOBOL_MAX_DIM });
            }
            let mut rng = design_stream(seed);
            let shift: Vec<f64> = (0..dim).map(|_| uniform01(&mut rng)).collect();
            let sequence = Sobol::<f64>::new(dim, &params);
            for (row, point) in out.chunks_exact_mut(dim).zip(sequence) {
                for (j, x) in row.iter_mut().enumerate() {
                    let u = (point[j] + shift[j]).fract();
                    *x = bounds.from_unit(j, u);
                }
            }
        }
    }
    Ok(())
}
