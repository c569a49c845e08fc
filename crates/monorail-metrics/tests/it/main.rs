//! Integration tests of `monorail-metrics` through its public API (one test binary).
//!
//! Reference values come from closed forms, from docs/method.md §10 (each use names its
//! section) and from independent re-implementations inside the tests.

mod fatigue;
mod iso2631;
mod objective;
mod properties;
mod report;
mod sperling;
mod stream;
mod stress;
mod tyres;

/// Sample rate of most test records, Hz.
pub const FS: f64 = 500.0;

/// A · sin(2πft + φ) sampled at `fs` for `n` samples.
pub fn sinusoid(n: usize, fs: f64, amplitude: f64, frequency_hz: f64, phase: f64) -> Vec<f64> {
    (0..n)
        .map(|i| amplitude * (std::f64::consts::TAU * frequency_hz * i as f64 / fs + phase).sin())
        .collect()
}

/// A deterministic broadband record: 40 off-grid sinusoids with scattered amplitudes and phases.
pub fn broadband(n: usize, fs: f64, seed: u64) -> Vec<f64> {
    // A small linear congruential generator keeps the test free of RNG dependencies.
    let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let components: Vec<(f64, f64, f64)> = (0..40)
        .map(|_| (0.3 * next(), 0.3 + 45.0 * next(), std::f64::consts::TAU * next()))
        .collect();
    (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            components
                .iter()
                .map(|&(a, f, phi)| a * (std::f64::consts::TAU * f * t + phi).sin())
                .sum()
        })
        .collect()
}

/// Relative difference |a − b|/|b|.
pub fn rel_diff(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}
