//! Random streams and the few variates the optimisers draw, written out so that results do not
//! depend on a distribution crate's version.
//!
//! Stream `s` of a seed is `Xoshiro256PlusPlus::seed_from_u64(seed)` advanced by s · 2¹²⁸ steps
//! (`jump_ce(s, 128)`, i.e. `s` calls of `jump()`): non-overlapping for any realistic run. The
//! design stream used by joint start designs (Latin hypercube, Sobol shift) and by the GA is the
//! `long_jump()` (2¹⁹² steps) of the seed, beyond every chain stream.

use rand_xoshiro::{
    Xoshiro256PlusPlus,
    rand_core::{Rng, SeedableRng},
};

/// Below this many jumps, repeated `jump()` (≈ 1 µs each) beats one `jump_ce` (≈ 0.4 ms).
const JUMP_CE_THRESHOLD: u64 = 256;

/// Chain stream `stream` of `seed`.
pub(crate) fn chain_stream(seed: u64, stream: u64) -> Xoshiro256PlusPlus {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    if stream >= JUMP_CE_THRESHOLD {
        rng.jump_ce(stream, 128);
    } else {
        for _ in 0..stream {
            rng.jump();
        }
    }
    rng
}

/// Chain streams `first, first + 1, …` of `seed`, `n` of them (one jump apart).
pub(crate) fn chain_streams(seed: u64, first: u64, n: usize) -> Vec<Xoshiro256PlusPlus> {
    let mut rng = chain_stream(seed, first);
    (0..n)
        .map(|_| {
            let current = rng.clone();
            rng.jump();
            current
        })
        .collect()
}

/// The design stream of `seed` (disjoint from all chain streams).
pub(crate) fn design_stream(seed: u64) -> Xoshiro256PlusPlus {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    rng.long_jump();
    rng
}

/// Whether `rng` is stuck: xoshiro256++ from the all-zero state yields zeros for ever, so a run
/// from it would never leave its start (only an edited checkpoint holds such a state). Four
/// zero outputs in a row from any other state has probability 2⁻²⁵⁶.
pub(crate) fn is_stuck(rng: &Xoshiro256PlusPlus) -> bool {
    let mut probe = rng.clone();
    (0..4).all(|_| probe.next_u64() == 0)
}

/// Uniform on [0, 1): the top 53 bits of one `u64`.
#[inline]
pub(crate) fn uniform01(rng: &mut Xoshiro256PlusPlus) -> f64 {
    const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
    (rng.next_u64() >> 11) as f64 * SCALE
}

/// Uniform on (0, 1]: never zero, safe under `ln`.
#[inline]
pub(crate) fn uniform01_open_low(rng: &mut Xoshiro256PlusPlus) -> f64 {
    1.0 - uniform01(rng)
}

/// Uniform index in `0..n` (`n ≥ 1`) by Lemire's multiply-shift; bias below n / 2⁶⁴.
#[inline]
pub(crate) fn index(rng: &mut Xoshiro256PlusPlus, n: usize) -> usize {
    ((u128::from(rng.next_u64()) * n as u128) >> 64) as usize
}

/// Standard normal by Box–Muller (one of the pair is used; two uniforms per draw).
#[inline]
pub(crate) fn standard_normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let radius = (-2.0 * uniform01_open_low(rng).ln()).sqrt();
    let angle = std::f64::consts::TAU * uniform01(rng);
    radius * angle.cos()
}

/// Standard Cauchy (location 0, scale 1) as the ratio x/y of a point uniform in the unit disc
/// (its polar angle is uniform, and the cotangent of a uniform angle is standard Cauchy). By
/// rejection from the square, 4/π ≈ 1.27 tries on average; avoids `tan`, which costs more than
/// the rest of a trial.
#[inline]
pub(crate) fn standard_cauchy(rng: &mut Xoshiro256PlusPlus) -> f64 {
    loop {
        let x = 2.0 * uniform01(rng) - 1.0;
        let y = 2.0 * uniform01(rng) - 1.0;
        if x * x + y * y <= 1.0 && y != 0.0 {
            return x / y;
        }
    }
}
