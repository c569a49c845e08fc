//! Property tests: the Sperling index ignores a constant offset (after detrending) and, for a
//! stationary sinusoid, does not depend on the record length.

use monorail_metrics::{
    AccelerationRecord, Direction, STANDARD_GRAVITY_M_PER_S2, SperlingConfig, sperling_index,
};
use proptest::prelude::*;

use crate::{FS, rel_diff, sinusoid};

fn index(samples: &[f64], direction: Direction) -> f64 {
    sperling_index(
        &AccelerationRecord::in_m_per_s2(samples, FS),
        direction,
        &SperlingConfig::gbt_5599_2019(),
    )
    .expect("valid record")
    .index
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn offset_does_not_change_the_index(
        components in prop::collection::vec((0.01f64..0.5, 0.5f64..40.0, 0.0f64..6.3), 1..6),
        offset in -50.0f64..50.0,
        vertical in any::<bool>(),
    ) {
        let n = 5000;
        let samples: Vec<f64> = (0..n)
            .map(|i| components.iter().map(|&(a, f, phi)| a * (std::f64::consts::TAU * f * i as f64 / FS + phi).sin()).sum())
            .collect();
        let shifted: Vec<f64> = samples.iter().map(|x| x + offset).collect();
        let direction = if vertical { Direction::Vertical } else { Direction::Lateral };
        // Mean removal of x + c differs from that of x by rounding of |c|·ε per sample
        // (≤ 1e-14 m/s²) against line amplitudes ≥ 1e-3 m/s² in band; W ∝ A^0.3.
        prop_assert!(rel_diff(index(&shifted, direction), index(&samples, direction)) < 1e-9);
    }

    #[test]
    fn a_stationary_sinusoid_has_the_same_index_for_any_record_length(
        line in 3usize..=200,
        amplitude in 0.01f64..2.0,
        phase in 0.0f64..6.3,
        n in 2500usize..30_000,
        vertical in any::<bool>(),
    ) {
        // Line k of a 5 s segment: f = k·0.2 Hz, 0.6–40 Hz; every segment holds whole periods.
        let f = line as f64 * 0.2;
        let direction = if vertical { Direction::Vertical } else { Direction::Lateral };
        let samples = sinusoid(n, FS, amplitude, f, phase);
        let w = index(&samples, direction);
        let reference = index(&samples[..2500], direction);
        prop_assert!(rel_diff(w, reference) < 1e-10);
        // And it is the closed form 7.08·((A/g₀)³F/f)^0.1 (F of Eqs. 23–24).
        let correction = monorail_metrics::frequency_correction(direction, f);
        let expected = 7.08 * ((amplitude / STANDARD_GRAVITY_M_PER_S2).powi(3) * correction / f).powf(0.1);
        prop_assert!(rel_diff(w, expected) < 1e-10);
    }
}
