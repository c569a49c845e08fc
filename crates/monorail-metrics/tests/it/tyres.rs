//! Tyre wear (Eqs. 25–26) and wheel noise (Eqs. 28–32, docs/method.md §4.4) against hand
//! calculations and independent formulas.

use monorail_metrics::{
    AirParams, MetricsConfig, MetricsError, MetricsWorkspace, RecordId, RunRecord,
    SensorPointRecord, TyreMetricParams, TyreRecord, TyreReport, swept_volume,
};

use crate::{FS, rel_diff, sinusoid};

const R: f64 = 0.43;
const H: f64 = 0.25;
const V0: f64 = 0.05;

/// Evaluates one tyre inside a minimal run (one quiet sensor point).
fn tyre_report(
    delta: &[f64],
    fx: &[f64],
    fy: &[f64],
    sx: &[f64],
    sy: &[f64],
) -> Result<TyreReport, MetricsError> {
    let quiet = sinusoid(2500, FS, 0.01, 2.0, 0.0);
    let points = [SensorPointRecord { lateral_m_per_s2: &quiet, vertical_m_per_s2: &quiet }];
    let tyres = [TyreRecord {
        radial_deflection_m: delta,
        fx_n: fx,
        fy_n: fy,
        sx,
        sy,
        params: TyreMetricParams::new(R, H, V0).expect("valid tyre"),
    }];
    let run =
        RunRecord { sample_rate_hz: FS, sensor_points: &points, tyres: &tyres, components: &[] };
    let report = MetricsWorkspace::new(&MetricsConfig::project_default())?.evaluate(&run)?;
    Ok(report.tyres[0])
}

#[test]
fn zero_slip_gives_zero_wear() {
    let n = 1000;
    let delta = vec![0.02; n];
    let force = sinusoid(n, FS, 3000.0, 3.0, 0.2);
    let zero = vec![0.0; n];
    let report = tyre_report(&delta, &force, &force, &zero, &zero).expect("valid");
    assert_eq!(report.wear_index_n_per_m2, 0.0);
}

#[test]
fn wear_uses_the_eq_26_contact_area_by_hand() {
    // R = 0.43 m, H = 0.25 m, δ = 0.02 m: A_t = 2·0.25·√(0.43² − 0.41²) = 0.5·√0.0168
    // = 0.064 807 406 984 m². |F_x s_x| + |F_y s_y| = |1000·0.01| + |500·(−0.02)| = 20 N.
    let report =
        tyre_report(&[0.02; 100], &[1000.0; 100], &[500.0; 100], &[0.01; 100], &[-0.02; 100])
            .expect("valid");
    assert!(rel_diff(report.wear_index_n_per_m2, 20.0 / 0.064_807_406_984_078_6) < 1e-12);
    assert!(rel_diff(report.wear_index_n_per_m2, 308.606_699_924_183_7) < 1e-12);
    // δ = R/2 = 0.215 m: A_t = 0.5·√(0.43² − 0.215²) = 0.186 195 461 813 654 m².
    let report =
        tyre_report(&[0.215; 100], &[-1000.0; 100], &[500.0; 100], &[0.01; 100], &[0.02; 100])
            .expect("valid");
    assert!(rel_diff(report.wear_index_n_per_m2, 20.0 / 0.186_195_461_813_654_3) < 1e-12);
}

#[test]
fn instants_out_of_contact_contribute_nothing_but_count_in_the_time_average() {
    let n = 1000;
    let in_contact =
        tyre_report(&vec![0.02; n], &vec![800.0; n], &vec![0.0; n], &vec![0.02; n], &vec![0.0; n])
            .expect("valid");
    // Half the samples out of contact (δ ≤ 0); their force samples are ignored even if nonzero.
    let delta: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { 0.02 } else { -0.001 }).collect();
    let half = tyre_report(&delta, &vec![800.0; n], &vec![0.0; n], &vec![0.02; n], &vec![0.0; n])
        .expect("valid");
    assert!(rel_diff(half.wear_index_n_per_m2, 0.5 * in_contact.wear_index_n_per_m2) < 1e-12);
}

#[test]
fn swept_volume_is_the_circular_segment_times_the_width() {
    // δ = R: half the cylinder, πR²H/2.
    assert!(rel_diff(swept_volume(R, H, R), std::f64::consts::PI * R * R * H / 2.0) < 1e-14);
    // Deeper than R is clamped to R; out of contact is zero.
    assert_eq!(swept_volume(R, H, 2.0 * R), swept_volume(R, H, R));
    assert_eq!(swept_volume(R, H, -0.01), 0.0);
    // The segment formula R²·acos(1 − δ/R) − (R − δ)√(2Rδ − δ²) at moderate δ (its cancellation
    // costs about two digits there, hence 1e-12).
    for delta in [0.01, 0.05, 0.2] {
        let segment = R * R * (1.0 - delta / R).acos()
            - (R - delta) * (2.0 * R * delta - delta * delta).sqrt();
        assert!(rel_diff(swept_volume(R, H, delta), H * segment) < 1e-12, "{delta}");
    }
    // Small δ: ΔV → (2/3)·A_t·δ (a parabolic segment), with relative error O(δ/R) ≈ 2e-6 here.
    let delta = 1e-6;
    let area = monorail_tyre::contact_patch_area(R, H, delta);
    assert!(rel_diff(swept_volume(R, H, delta), 2.0 / 3.0 * area * delta) < 1e-5);
    assert!(swept_volume(R, H, f64::NAN).is_nan());
}

/// p/p₀ = (V₀/(V₀ − ΔV))^α (Eqs. 28–29), with ΔV from the acos segment formula.
fn pressure_ratio(delta: f64) -> f64 {
    let segment =
        R * R * (1.0 - delta / R).acos() - (R - delta) * (2.0 * R * delta - delta * delta).sqrt();
    (V0 / (V0 - H * segment)).powf(1.402)
}

#[test]
fn noise_level_of_a_two_level_deflection_by_hand() {
    // Half the samples at δ₁, half at δ₂: p − p̄ = ±p₀(q₂ − q₁)/2, so p_rms = p₀|q₂ − q₁|/2.
    let n = 10_000;
    let (d1, d2) = (0.020, 0.021);
    let delta: Vec<f64> = (0..n).map(|i| if i < n / 2 { d1 } else { d2 }).collect();
    let zero = vec![0.0; n];
    let report = tyre_report(&delta, &zero, &zero, &zero, &zero).expect("valid");
    let p_rms = 101_325.0 * (pressure_ratio(d2) - pressure_ratio(d1)).abs() / 2.0;
    // The verified fit is within ~1e-10 of the exact pressure (noise.rs); the acos reference loses
    // about two digits to cancellation. 1e-8 covers both.
    assert!(rel_diff(report.acoustic_pressure_rms_pa, p_rms) < 1e-8, "{report:?} vs {p_rms}");
    let level = 20.0 * (p_rms / 2e-5).log10();
    assert!((report.noise_level_db - level).abs() < 1e-7);
}

#[test]
fn small_sinusoidal_deflection_matches_the_linearised_pressure() {
    // p(δ̄ + ε) ≈ p̄ + p'(δ̄)ε with p' = p₀·α(1 − ū)^{−α−1}·A_t(δ̄)/V₀ (dΔV/dδ = A_t, the chord
    // times the width), so p_rms ≈ p'·ε_a/√2. The neglected second-order term changes the r.m.s.
    // by O((ε_a/δ̄)²) ≈ 2.5e-7 relative for ε_a = 1e-5 m, δ̄ = 0.02 m.
    let n = 10_000;
    let (mean, amplitude) = (0.02, 1e-5);
    let delta: Vec<f64> = sinusoid(n, FS, amplitude, 5.0, 0.0).iter().map(|e| mean + e).collect();
    let zero = vec![0.0; n];
    let report = tyre_report(&delta, &zero, &zero, &zero, &zero).expect("valid");
    let u = swept_volume(R, H, mean) / V0;
    let slope =
        101_325.0 * 1.402 * (1.0 - u).powf(-2.402) * monorail_tyre::contact_patch_area(R, H, mean)
            / V0;
    let expected = slope * amplitude / 2f64.sqrt();
    assert!(rel_diff(report.acoustic_pressure_rms_pa, expected) < 1e-5, "{report:?} vs {expected}");
}

#[test]
fn constant_deflection_is_silent_and_scores_the_0_db_floor() {
    let n = 500;
    let zero = vec![0.0; n];
    let report = tyre_report(&vec![0.02; n], &zero, &zero, &zero, &zero).expect("valid");
    assert_eq!(report.acoustic_pressure_rms_pa, 0.0);
    assert_eq!(report.noise_level_db, 0.0);
}

#[test]
fn too_small_a_trapped_volume_is_an_error_naming_the_sample() {
    // ΔV(R) = πR²H/2 ≈ 0.0726 m³ exceeds V₀ = 0.05 m³; ΔV(0.02 m) ≈ 8.7e-4 m³ does not.
    let n = 100;
    let delta: Vec<f64> = (0..n).map(|i| if i == 37 { R } else { 0.02 }).collect();
    let zero = vec![0.0; n];
    let err = tyre_report(&delta, &zero, &zero, &zero, &zero);
    assert!(
        matches!(err, Err(MetricsError::TrappedVolumeExhausted { tyre: 0, sample_idx: 37, .. })),
        "{err:?}"
    );
}

#[test]
fn bad_tyre_records_and_params_are_typed_errors() {
    let n = 100;
    let zero = vec![0.0; n];
    let mut delta = vec![0.02; n];
    delta[12] = f64::INFINITY;
    let err = tyre_report(&delta, &zero, &zero, &zero, &zero);
    assert!(
        matches!(
            err,
            Err(MetricsError::NonFiniteSample {
                record: RecordId::Tyre { tyre: 0, field: "radial_deflection_m" },
                sample_idx: 12,
                ..
            })
        ),
        "{err:?}"
    );
    let err = tyre_report(&vec![0.02; n], &zero, &zero, &zero[..99], &zero);
    assert!(
        matches!(err, Err(MetricsError::LengthMismatch { len: 99, expected: 100, .. })),
        "{err:?}"
    );
    assert!(TyreMetricParams::new(0.0, H, V0).is_err());
    assert!(TyreMetricParams::new(R, f64::NAN, V0).is_err());
    assert!(TyreMetricParams::new(R, H, -1.0).is_err());
}

#[test]
fn air_from_sound_speed_follows_eq_30() {
    // p₀ = ρ₀c₀²/α = 1.225·340.29²/1.402 = 101 178.08 Pa (hand calculation).
    let air = AirParams::from_sound_speed(340.29, 1.225, 1.402).expect("valid");
    assert!(rel_diff(air.ambient_pressure_pa(), 101_178.083_468_259_66) < 1e-12);
    assert_eq!(AirParams::standard().heat_capacity_ratio(), 1.402);
    assert!(AirParams::new(-1.0, 1.4).is_err());
}

#[test]
fn deserialised_params_are_validated() {
    let params: TyreMetricParams =
        serde_json::from_str(r#"{"radius_m":0.43,"width_m":0.25,"trapped_air_volume_m3":0.05}"#)
            .expect("valid");
    assert_eq!(params, TyreMetricParams::new(R, H, V0).expect("valid"));
    let bad = serde_json::from_str::<TyreMetricParams>(
        r#"{"radius_m":0.43,"width_m":0.0,"trapped_air_volume_m3":0.05}"#,
    );
    assert!(bad.expect_err("zero width").to_string().contains("`width_m` must be positive"));
    assert!(
        serde_json::from_str::<AirParams>(
            r#"{"ambient_pressure_pa":-1.0,"heat_capacity_ratio":1.4}"#
        )
        .is_err()
    );
}

#[test]
fn tread_wear_rate_is_the_frictional_work_per_metre_over_the_tread_area() {
    // |F_x s_x| + |F_y s_y| = 20 N in contact, 0 out of it (δ ≤ 0) for a quarter of the record:
    // E′ = 15 N (J/m), and the tread area is 2πRH whatever the deflection.
    let n = 400;
    let delta: Vec<f64> =
        (0..n).map(|i| if i % 4 == 0 { -0.001 } else { 0.02 + 1e-5 * i as f64 }).collect();
    let report = tyre_report(&delta, &[1000.0; 400], &[500.0; 400], &[0.01; 400], &[-0.02; 400])
        .expect("valid");
    assert!(rel_diff(report.frictional_work_per_distance_n, 15.0) < 1e-14);
    let tread = std::f64::consts::TAU * R * H;
    assert!(rel_diff(report.tread_wear_rate_n_per_m2, 15.0 / tread) < 1e-14);
    // Unlike WI, it does not fall when the same forces act on a larger patch.
    let deep = tyre_report(&[0.1; 400], &[1000.0; 400], &[500.0; 400], &[0.01; 400], &[-0.02; 400])
        .expect("valid");
    let shallow =
        tyre_report(&[0.01; 400], &[1000.0; 400], &[500.0; 400], &[0.01; 400], &[-0.02; 400])
            .expect("valid");
    assert_eq!(deep.tread_wear_rate_n_per_m2, shallow.tread_wear_rate_n_per_m2);
    assert!(deep.wear_index_n_per_m2 < 0.5 * shallow.wear_index_n_per_m2);
}

#[test]
fn noise_energy_ratio_is_ten_to_the_level_change_over_ten() {
    // Two tyres; the energy total is Σp²_rms and its ratio to a baseline's is 10^(ΔL/10) of the
    // energetic-sum level L = 10·log10(Σ10^(L_k/10)) (both tyres above the 0 dB floor).
    let n = 5000;
    let run_of = |amplitude: f64| {
        let d1: Vec<f64> = sinusoid(n, FS, amplitude, 7.0, 0.0).iter().map(|d| d + 0.02).collect();
        let d2: Vec<f64> =
            sinusoid(n, FS, 0.5 * amplitude, 11.0, 0.3).iter().map(|d| d + 0.03).collect();
        let zero = vec![0.0; n];
        let quiet = sinusoid(n, FS, 0.01, 2.0, 0.0);
        let points = [SensorPointRecord { lateral_m_per_s2: &quiet, vertical_m_per_s2: &quiet }];
        let params = TyreMetricParams::new(R, H, V0).expect("valid tyre");
        let tyres = [
            TyreRecord {
                radial_deflection_m: &d1,
                fx_n: &zero,
                fy_n: &zero,
                sx: &zero,
                sy: &zero,
                params,
            },
            TyreRecord {
                radial_deflection_m: &d2,
                fx_n: &zero,
                fy_n: &zero,
                sx: &zero,
                sy: &zero,
                params,
            },
        ];
        let run = RunRecord {
            sample_rate_hz: FS,
            sensor_points: &points,
            tyres: &tyres,
            components: &[],
        };
        MetricsWorkspace::new(&MetricsConfig::project_default())
            .expect("valid")
            .evaluate(&run)
            .expect("valid")
    };
    let (base, loud) = (run_of(1e-4), run_of(1e-3));
    let level = |r: &monorail_metrics::PerformanceReport| {
        10.0 * r.tyres.iter().map(|t| 10f64.powf(t.noise_level_db / 10.0)).sum::<f64>().log10()
    };
    let ratio = loud.totals.noise_energy_pa2 / base.totals.noise_energy_pa2;
    // dB → energy → dB round trips lose ~1e-15 relative per step.
    assert!(rel_diff(ratio, 10f64.powf((level(&loud) - level(&base)) / 10.0)) < 1e-12);
    // Ten times the deflection swing is ≈ 100 times the energy (≈ +20 dB), while the paper's
    // ratio of dB sums moves by about 15 %.
    assert!(ratio > 90.0 && ratio < 110.0, "{ratio}");
    let db_ratio = loud.totals.noise_db / base.totals.noise_db;
    assert!(db_ratio < 1.3, "{db_ratio}");
}
