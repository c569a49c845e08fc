//! Reductions in eight independent lanes.
//!
//! Floating-point addition is not associative, so the compiler may not vectorise a plain
//! `sum += x` loop: it runs at one add per latency (about 4 cycles). Eight explicit partial
//! sums, combined at the end in a fixed order, let it use SIMD and keep results deterministic
//! (the same order on every run and thread count).

/// Lanes of every reduction in this crate.
pub(crate) const LANES: usize = 8;

/// Combines lane partials in a fixed order.
#[inline]
pub(crate) fn total(lanes: &[f64; LANES]) -> f64 {
    ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3]))
        + ((lanes[4] + lanes[5]) + (lanes[6] + lanes[7]))
}

/// Σ xᵢ.
pub(crate) fn sum(x: &[f64]) -> f64 {
    let mut acc = [0.0; LANES];
    let (chunks, remainder) = x.as_chunks::<LANES>();
    let tail: f64 = remainder.iter().sum();
    for chunk in chunks {
        for l in 0..LANES {
            acc[l] += chunk[l];
        }
    }
    total(&acc) + tail
}

/// Σ aᵢbᵢ over the common length.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; LANES];
    let (chunks_a, tail_a) = a.as_chunks::<LANES>();
    let (chunks_b, tail_b) = b.as_chunks::<LANES>();
    let tail: f64 = tail_a.iter().zip(tail_b).map(|(x, y)| x * y).sum();
    for (ca, cb) in chunks_a.iter().zip(chunks_b) {
        for l in 0..LANES {
            acc[l] += ca[l] * cb[l];
        }
    }
    total(&acc) + tail
}
