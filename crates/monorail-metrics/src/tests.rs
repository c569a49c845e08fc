//! Unit tests of crate-private numerics: x − sin x, the paired real FFT, detrending, and the
//! verified polynomial evaluation of the noise pressure against the exact one.

use rustfft::num_complex::Complex;

use crate::{
    noise::{FitScratch, PressureModel},
    spectrum::{SpectralEngine, trend},
    tyres::x_minus_sin,
};

#[test]
fn x_minus_sin_is_accurate_on_both_sides_of_the_series_switch() {
    // Direct form near 0.6: cancellation loses log10(x/(x − sin x)) ≈ 1.2 digits, so it is
    // good to ~1e-15 relative there; the series must agree.
    for x in [0.59, 0.599_999, 0.600_001, 0.61] {
        let direct = x - f64::sin(x);
        assert!((x_minus_sin(x) - direct).abs() < 1e-14 * direct, "{x}");
    }
    // Small x: the series to x¹¹ (the next term, x¹³/13!, is below 1e-20 of the sum here).
    for x in [1e-6_f64, 1e-3, 0.05] {
        let series = x.powi(3) / 6.0 - x.powi(5) / 120.0 + x.powi(7) / 5040.0
            - x.powi(9) / 362_880.0
            + x.powi(11) / 39_916_800.0;
        assert!((x_minus_sin(x) - series).abs() < 1e-15 * series, "{x}");
    }
    assert_eq!(x_minus_sin(0.0), 0.0);
}

#[test]
fn paired_transform_equals_two_direct_dfts() {
    // Reference: the O(n²) DFT of each real sequence separately.
    let n = 96;
    let a: Vec<f64> = (0..n).map(|j| (0.37 * j as f64).sin() + 0.1 * j as f64).collect();
    let b: Vec<f64> = (0..n).map(|j| (1.3 * j as f64).cos() - 0.5).collect();
    let power = |x: &[f64], k: usize| {
        let sum: Complex<f64> = x
            .iter()
            .enumerate()
            .map(|(j, &v)| {
                v * Complex::from_polar(1.0, -std::f64::consts::TAU * (j * k) as f64 / n as f64)
            })
            .sum();
        sum.norm_sqr()
    };
    let mut engine = SpectralEngine::new();
    for (z, (&x, &y)) in engine.input(n).iter_mut().zip(a.iter().zip(&b)) {
        *z = Complex::new(x, y);
    }
    let (mut pa, mut pb) = (vec![0.0; n / 2 + 1], vec![0.0; n / 2 + 1]);
    engine.transform_pair(n, &mut pa, &mut pb);
    // |X_k|² is up to ~n²·max|x|² ≈ 1e6 here; FFT and DFT rounding both stay near 1e-10 of it.
    for k in 0..=n / 2 {
        assert!((pa[k] - power(&a, k)).abs() < 1e-9 * (1.0 + power(&a, k)), "a, line {k}");
        assert!((pb[k] - power(&b, k)).abs() < 1e-9 * (1.0 + power(&b, k)), "b, line {k}");
    }
}

#[test]
fn trend_recovers_a_line_exactly() {
    let samples: Vec<f64> = (0..101).map(|j| 3.0 - 0.25 * (j as f64 - 50.0)).collect();
    let (offset, slope) = trend(&samples, true);
    assert!((offset - 3.0).abs() < 1e-13 && (slope + 0.25).abs() < 1e-15);
    let (mean, zero) = trend(&samples, false);
    assert!((mean - 3.0).abs() < 1e-13 && zero == 0.0);
}

fn model() -> PressureModel {
    PressureModel { radius_m: 0.43, width_m: 0.25, trapped_volume_m3: 0.05, alpha: 1.402 }
}

fn half_chord(deflection_m: f64) -> f64 {
    (deflection_m * (2.0 * 0.43 - deflection_m)).sqrt()
}

#[test]
fn fast_noise_evaluation_matches_the_exact_one() {
    // Records of several deflection ranges (including out-of-contact samples, a wide swing and
    // a fluctuation near the rounding level) through the fit path and the exact path. The
    // fit's acceptance bound (noise.rs) is 1e-10·range(q) + 32ε·max|q|; these records have
    // range/std ≤ 3, so the check uses 3.5e-10·std + 32ε·max|q| (plus the exact path's own
    // summation rounding, far smaller).
    let model = model();
    let mut scratch = FitScratch::default();
    for (mean, amplitude) in [(0.02, 0.004), (0.01, 0.012), (0.05, 0.04), (0.02, 1e-7)] {
        let chords: Vec<f64> = (0..9973)
            .map(|i| {
                let t = i as f64 / 500.0;
                let d = mean + amplitude * (0.7 * (6.1 * t).sin() + 0.3 * (17.3 * t + 1.0).sin());
                half_chord(d.max(0.0))
            })
            .collect();
        let (lo, hi) =
            chords.iter().fold((f64::INFINITY, 0.0_f64), |(l, h), &a| (l.min(a), h.max(a)));
        let fast = model.excess_std(&chords, lo, hi, &mut scratch, false);
        let exact = model.excess_std(&chords, lo, hi, &mut scratch, true);
        assert!(model.fit_any(lo, hi, &mut scratch).is_some(), "{mean} ± {amplitude}: no fit");
        let bound = 3.5e-10 * exact + 32.0 * f64::EPSILON * model.excess(hi).abs();
        assert!((fast - exact).abs() <= bound, "{mean} ± {amplitude}: {fast} vs {exact}");
    }
}

#[test]
fn a_range_reaching_the_rim_falls_back_to_the_exact_evaluation() {
    // δ up to R puts the asin branch point on the interval: no polynomial passes, and the
    // result is the exact one.
    let model = model();
    let mut scratch = FitScratch::default();
    let chords: Vec<f64> = (0..2000).map(|i| half_chord(0.43 * i as f64 / 1999.0)).collect();
    let (lo, hi) = (chords[0], chords[1999]);
    assert_eq!(model.fit_any(lo, hi, &mut scratch), None);
    let fast = model.excess_std(&chords, lo, hi, &mut scratch, false);
    let exact = model.excess_std(&chords, lo, hi, &mut scratch, true);
    assert_eq!(fast, exact);
}

#[test]
fn workspace_noise_paths_agree_on_a_run() {
    use crate::{
        MetricsConfig, MetricsWorkspace, RunRecord, SensorPointRecord, TyreMetricParams, TyreRecord,
    };
    let n = 5000;
    let delta: Vec<f64> = (0..n).map(|i| 0.02 + 0.003 * (0.01 * i as f64).sin()).collect();
    let zero = vec![0.0; n];
    let accel: Vec<f64> = (0..n).map(|i| (0.05 * i as f64).sin()).collect();
    let points = [SensorPointRecord { lateral_m_per_s2: &accel, vertical_m_per_s2: &accel }];
    let params = TyreMetricParams::new(0.43, 0.25, 0.05).expect("valid");
    let tyres = [TyreRecord {
        radial_deflection_m: &delta,
        fx_n: &zero,
        fy_n: &zero,
        sx: &zero,
        sy: &zero,
        params,
    }];
    let run =
        RunRecord { sample_rate_hz: 500.0, sensor_points: &points, tyres: &tyres, components: &[] };
    let mut workspace = MetricsWorkspace::new(&MetricsConfig::project_default()).expect("valid");
    let fast = workspace.evaluate(&run).expect("valid").tyres[0];
    workspace.set_exact_noise(true);
    let exact = workspace.evaluate(&run).expect("valid").tyres[0];
    // 1e-9 relative in pressure is 1e-8 dB (see fast_noise_evaluation_matches_the_exact_one).
    assert!((fast.noise_level_db - exact.noise_level_db).abs() < 1e-7);
    assert!(
        (fast.acoustic_pressure_rms_pa - exact.acoustic_pressure_rms_pa).abs()
            < 1e-9 * exact.acoustic_pressure_rms_pa
    );
}

#[test]
fn swept_volume_from_deflection_equals_the_half_chord_form() {
    let model = model();
    for delta in [1e-5, 0.01, 0.1, 0.3, 0.43] {
        let from_delta = crate::swept_volume(0.43, 0.25, delta) / 0.05;
        let from_chord = model.volume_fraction(half_chord(delta));
        assert!(
            (from_delta - from_chord).abs() < 1e-12 * from_delta.max(1e-300) + 1e-15,
            "{delta}"
        );
    }
}

#[test]
fn branch_free_wear_kernel_is_bit_identical_to_the_tyre_crate() {
    // The hot loop inlines Eqs. (25)–(26) without branches (tyres.rs); it must give exactly
    // monorail_tyre's values, in and out of contact and beyond δ = R.
    let (radius, width) = (0.43, 0.25);
    let deflections = [-0.1, -1e-12, -0.0, 0.0, 1e-300, 1e-9, 0.004, 0.02, 0.2, 0.43, 0.5, 3.0];
    let loads = [(1500.0, 0.013, -700.0, 0.002), (-1e4, -0.5, 3e3, 0.3), (0.0, 0.0, 0.0, 0.0)];
    for delta in deflections {
        for (fx, sx, fy, sy) in loads {
            let area = monorail_tyre::contact_patch_area(radius, width, delta);
            let wear = monorail_tyre::wear_power_per_area(fx, sx, fy, sy, area);
            let (kernel_wear, kernel_area) =
                crate::tyres::wear_sample(radius, width, delta, fx, sx, fy, sy);
            assert_eq!(kernel_area.to_bits(), area.to_bits(), "area at δ = {delta}");
            assert_eq!(kernel_wear.to_bits(), wear.to_bits(), "wear at δ = {delta}");
        }
    }
}
