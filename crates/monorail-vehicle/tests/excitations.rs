//! The two optional excitations of the running gear: tyre run-out (a once-per-revolution radial
//! non-uniformity) and girder joint steps on the running surfaces. Both are off by default and
//! must leave the default run bit-identical when set to zero.

use monorail_metrics::MetricsConfig;
use monorail_vehicle::metrics::performance_report;
use monorail_vehicle::{
    RunOutput, TyreSeries, VehicleDescription, VehicleError, WheelKind, run_case,
};

/// The default car on a perfect track (no random irregularity), `duration_s` recorded after a
/// 1 s transient.
fn perfect_track(duration_s: f64) -> VehicleDescription {
    let mut description = VehicleDescription::safege_default();
    description.irregularity.running_psd_scale = 0.0;
    description.irregularity.wall_psd_scale = 0.0;
    description.run.transient_s = 1.0;
    description.run.duration_s = 1.0 + duration_s;
    description
}

fn driving_tyres(out: &RunOutput) -> impl Iterator<Item = &TyreSeries> {
    out.tyres.iter().filter(|t| t.kind == WheelKind::Driving)
}

fn mean(series: &[f64]) -> f64 {
    series.iter().sum::<f64>() / series.len() as f64
}

#[test]
fn zero_excitations_leave_the_default_run_bit_identical() {
    let mut base = VehicleDescription::safege_default();
    base.run.duration_s = 4.0;
    base.run.transient_s = 1.0;
    let mut zeroed = base.clone();
    // Explicit zeros, with the other joint parameters moved off their defaults: nothing of
    // either excitation may enter the arithmetic.
    for suspension in [&mut zeroed.vehicle.front, &mut zeroed.vehicle.rear] {
        suspension.driving_wheel.runout_m = 0.0;
        suspension.guide_wheel.runout_m = 0.0;
        suspension.stable_wheel.runout_m = 0.0;
    }
    zeroed.irregularity.joint_step_m = 0.0;
    zeroed.irregularity.joint_spacing_m = 20.0;
    zeroed.irregularity.joint_ramp_m = 0.1;
    let a = run_case(&base).expect("default run");
    let b = run_case(&zeroed).expect("zeroed run");
    // Bit-identical: exact equality of whole records, not a tolerance.
    for (sa, sb) in a.sensors.iter().zip(&b.sensors) {
        assert_eq!(sa.vertical_m_per_s2, sb.vertical_m_per_s2, "{}", sa.name);
        assert_eq!(sa.lateral_m_per_s2, sb.lateral_m_per_s2, "{}", sa.name);
    }
    for (ta, tb) in a.tyres.iter().zip(&b.tyres) {
        assert_eq!(ta.deflection_m, tb.deflection_m, "{}", ta.name);
        assert_eq!(ta.radial_force_n, tb.radial_force_n, "{}", ta.name);
    }
}

#[test]
fn the_new_fields_are_optional_and_round_trip_through_toml() {
    let default = VehicleDescription::safege_default();
    assert_eq!(default.vehicle.front.driving_wheel.runout_m, 0.0);
    assert_eq!(default.irregularity.joint_step_m, 0.0);
    let mut description = default.clone();
    description.vehicle.front.driving_wheel.runout_m = 5e-4;
    description.vehicle.rear.guide_wheel.runout_m = 2e-4;
    description.irregularity.joint_step_m = 1e-3;
    description.irregularity.joint_spacing_m = 22.5;
    description.irregularity.joint_ramp_m = 0.3;
    let text = description.to_toml_string();
    let back = VehicleDescription::from_toml_str(&text).expect("written description parses");
    assert_eq!(back, description);
}

/// Dominant frequency of `series` (sampled at `rate_hz`) from the zero crossings of the
/// mean-removed signal: (crossings − 1)/2 periods between the first and the last crossing.
fn zero_crossing_frequency_hz(series: &[f64], rate_hz: f64) -> f64 {
    let m = mean(series);
    let mut crossings = Vec::new();
    for (k, w) in series.windows(2).enumerate() {
        let (a, b) = (w[0] - m, w[1] - m);
        if a < 0.0 && b >= 0.0 || a >= 0.0 && b < 0.0 {
            // Linear interpolation of the crossing instant.
            crossings.push((k as f64 + a / (a - b)) / rate_hz);
        }
    }
    assert!(crossings.len() >= 4, "too few zero crossings: {}", crossings.len());
    let span = crossings.last().unwrap() - crossings[0];
    0.5 * (crossings.len() - 1) as f64 / span
}

/// Per driving tyre: (dominant frequency / V/(2πR), deflection half range / e) for run-out `e`
/// on every driving tyre at `speed_m_per_s`; and the largest deflection swing of the round
/// guide and stable wheels, m.
fn runout_response(e: f64, speed_m_per_s: f64) -> (Vec<(String, f64, f64)>, f64) {
    let mut description = perfect_track(6.0);
    description.run.speed_m_per_s = speed_m_per_s;
    description.vehicle.front.driving_wheel.runout_m = e;
    description.vehicle.rear.driving_wheel.runout_m = e;
    let out = run_case(&description).expect("run");
    let driving = driving_tyres(&out)
        .map(|tyre| {
            let expected_hz = speed_m_per_s / (std::f64::consts::TAU * tyre.radius_m);
            let f = zero_crossing_frequency_hz(&tyre.deflection_m, out.output_rate_hz);
            let max = tyre.deflection_m.iter().fold(f64::MIN, |a, &b| a.max(b));
            let min = tyre.deflection_m.iter().fold(f64::MAX, |a, &b| a.min(b));
            let ratio = 0.5 * (max - min) / e;
            println!(
                "V = {speed_m_per_s} m/s, {}: {f:.4} Hz (V/2πR = {expected_hz:.4} Hz), \
                 deflection half range {ratio:.3} e",
                tyre.name
            );
            (tyre.name.clone(), f / expected_hz, ratio)
        })
        .collect();
    let round = out
        .tyres
        .iter()
        .filter(|t| t.kind != WheelKind::Driving)
        .map(|t| {
            let m = mean(&t.deflection_m);
            t.deflection_m.iter().fold(0.0_f64, |a, &b| a.max((b - m).abs()))
        })
        .fold(0.0, f64::max);
    (driving, round)
}

// Hand check of the amplitude. Each bogie (frame 1800 kg + two 600 kg gearboxes + the 700 kg
// suspension beam under the air springs, ≈ 3.7 t) stands on its four driving tyres
// (k = 1.2 MN/m, c = 2 kN·s/m each): bounce √(4k/m)/2π ≈ 5.7 Hz, pitch (tyres at ±0.75 m,
// I_yy ≈ 1.6e3 kg·m²) ≈ 6.5 Hz, roll (±0.435 m, I_xx ≈ 0.7e3 kg·m²) ≈ 5.7 Hz, tyre damping
// ratio ≈ 0.03; the air springs above are an order softer. A run-out is a base displacement
// e·cos(ωt + φ) under each tyre, and the tyre deflection is e minus the hub's motion there:
// |δ|/e ≈ r²/|1 − r² + 2iζr| with r = f/f_mode. Far above the modes (r ≈ 2) the hub barely
// moves and |δ| ≤ 1.5 e; near them the bogie resonates.

#[test]
fn tyre_runout_makes_the_driving_tyres_oscillate_at_their_rotation_frequency() {
    let e = 5e-4;
    // 30 m/s: V/(2πR) = 11.1 Hz, r ≈ 1.7–2.0 for every bogie mode.
    let (fast, round) = runout_response(e, 30.0);
    for (name, frequency_ratio, ratio) in &fast {
        // The rolled distance is the guideway coordinate, so the excitation is exactly at
        // V/(2πR); zero crossings at 200 Hz over ~60 cycles resolve it to well under 1 %. 3 %
        // leaves room for the free response of the bogie modes riding on the forced one.
        assert!((frequency_ratio - 1.0).abs() < 0.03, "{name}: f / (V/2πR) = {frequency_ratio}");
        // At most ≈ 1.5 e by hand from the bogie modes; each gearbox's own modes on its
        // bushings (600 kg / 40 kg·m² on 2 × 10 MN/m, ≈ 30 Hz, r ≈ 0.35) let the hub follow
        // part of e in phase, which lowers it (measured 0.5–1.2 e): between 0.3 e and 1.5 e.
        assert!((0.3..1.5).contains(ratio), "{name}: deflection half range {ratio} e");
    }
    // Guide and stable wheels are round: they only feel the bogie's roll and yaw that the
    // driving tyres' unequal phases cause (measured 0.6 e at the guide wheels, 0.8 m above the
    // running surface), less than e.
    assert!(round < e, "round wheels: {round:e} m");
    // 60 km/h (the default speed): V/(2πR) = 6.17 Hz sits among the bogie modes (r ≈ 0.95–1.1),
    // and the four tyres' phases decide which of them each tyre drives: the deflection is
    // amplified at some tyres (measured up to 2.3 e) and partly cancelled at others (0.55 e),
    // bounded by the light damping (1/(2ζ) ≈ 15 for one mode driven in phase). Order e:
    // between 0.3 e and 4 e.
    let (default_speed, _) = runout_response(e, 16.666_666_666_666_668);
    for (name, frequency_ratio, ratio) in &default_speed {
        assert!((frequency_ratio - 1.0).abs() < 0.03, "{name}: f / (V/2πR) = {frequency_ratio}");
        assert!((0.3..4.0).contains(ratio), "{name}: deflection half range {ratio} e");
    }
}

/// Onset times (s) of the events of `series`: the first sample of each run of samples whose
/// deviation from the record's first value exceeds `threshold`, runs closer than `gap_s` merged.
fn event_onsets_s(series: &[f64], rate_hz: f64, threshold: f64, gap_s: f64) -> Vec<f64> {
    let base = series[0];
    let mut onsets: Vec<f64> = Vec::new();
    let mut last_active = f64::NEG_INFINITY;
    for (k, v) in series.iter().enumerate() {
        if (v - base).abs() > threshold {
            let t = k as f64 / rate_hz;
            if t - last_active > gap_s {
                onsets.push(t);
            }
            last_active = t;
        }
    }
    onsets
}

fn joint_run(step_m: f64, spacing_m: f64) -> RunOutput {
    let mut description = perfect_track(6.0);
    description.irregularity.joint_step_m = step_m;
    description.irregularity.joint_spacing_m = spacing_m;
    run_case(&description).expect("run")
}

fn peak_force_deviation_n(out: &RunOutput) -> f64 {
    driving_tyres(out)
        .map(|t| {
            t.radial_force_n
                .iter()
                .fold(0.0_f64, |a, &f| a.max((f - t.static_radial_force_n).abs()))
        })
        .fold(0.0, f64::max)
}

#[test]
fn girder_joints_give_events_at_the_joint_period_and_grow_with_the_step() {
    let spacing_m = 20.0;
    let small = joint_run(1e-3, spacing_m);
    let large = joint_run(2e-3, spacing_m);
    let speed = VehicleDescription::safege_default().run.speed_m_per_s;
    let period_s = spacing_m / speed;
    // The leading driving tyre's radial force: a sharp event at every joint. Threshold: a
    // quarter of its peak deviation (the tyre-force spike of a joint passing is short, ~ the
    // ramp time plus the unsupported mass's ~10 Hz ring, well inside the 1.2 s period); events
    // closer than a third of the period are one.
    let tyre = driving_tyres(&small).next().expect("a driving tyre");
    let peak =
        tyre.radial_force_n.iter().fold(0.0_f64, |a, &f| a.max((f - tyre.radial_force_n[0]).abs()));
    let onsets =
        event_onsets_s(&tyre.radial_force_n, small.output_rate_hz, 0.25 * peak, period_s / 3.0);
    println!("{}: peak ΔF {peak:.1} N, onsets {onsets:?}, period {period_s:.4} s", tyre.name);
    assert!(onsets.len() >= 4, "{} events", onsets.len());
    for pair in onsets.windows(2) {
        // The onsets are found on the 5 ms output grid: each is off by < 1 sample, so a spacing
        // is within 2 samples (10 ms, < 1 % of the period) of L/V.
        let dt = pair[1] - pair[0];
        assert!((dt - period_s).abs() <= 2.0 / small.output_rate_hz + 1e-9, "spacing {dt} s");
    }
    // Twice the step: the tyre force peak and the vertical ride index grow.
    let config = MetricsConfig::project_default();
    let w_small = performance_report(&small, &config).expect("metrics").vertical_sperling;
    let w_large = performance_report(&large, &config).expect("metrics").vertical_sperling;
    let (f_small, f_large) = (peak_force_deviation_n(&small), peak_force_deviation_n(&large));
    println!("W_z {w_small:.4} -> {w_large:.4}; peak ΔF {f_small:.1} -> {f_large:.1} N");
    // The model is close to linear for mm steps: doubling h doubles ΔF (1.5 allows for the
    // tyres' nonlinearity) and raises W_z (∝ A^0.3 per line: 2^0.3 ≈ 1.23; 1.1 is the margin).
    assert!(f_large > 1.5 * f_small, "{f_small} -> {f_large} N");
    assert!(w_large > 1.1 * w_small, "{w_small} -> {w_large}");
}

#[test]
fn excitation_fields_are_validated_by_name() {
    let check = |edit: &dyn Fn(&mut VehicleDescription), field: &str| {
        let mut description = VehicleDescription::safege_default();
        edit(&mut description);
        match description.validate() {
            Err(VehicleError::InvalidField { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected an invalid-field error, got {other:?}"),
        }
    };
    check(&|d| d.vehicle.front.driving_wheel.runout_m = -1e-4, "front.driving_wheel.runout_m");
    check(&|d| d.vehicle.rear.guide_wheel.runout_m = f64::NAN, "rear.guide_wheel.runout_m");
    check(&|d| d.vehicle.rear.driving_wheel.runout_m = 1.0, "rear.driving_wheel.runout_m");
    check(&|d| d.irregularity.joint_step_m = -1e-3, "irregularity.joint_step_m");
    check(&|d| d.irregularity.joint_step_m = f64::INFINITY, "irregularity.joint_step_m");
    check(&|d| d.irregularity.joint_spacing_m = 0.0, "irregularity.joint_spacing_m");
    check(&|d| d.irregularity.joint_spacing_m = -25.0, "irregularity.joint_spacing_m");
    check(&|d| d.irregularity.joint_ramp_m = 0.0, "irregularity.joint_ramp_m");
    check(&|d| d.irregularity.joint_ramp_m = 30.0, "irregularity.joint_ramp_m");
    // And through the TOML reader: a negative amplitude in a file names its field too.
    let text = VehicleDescription::safege_default()
        .to_toml_string()
        .replace("joint_step_m = 0.0", "joint_step_m = -0.001");
    let err = VehicleDescription::from_toml_str(&text).expect_err("negative step");
    assert!(err.to_string().contains("irregularity.joint_step_m"), "{err}");
}

/// The figures quoted in docs/vehicle.md: W_z of the default car (default track, 60 km/h) with
/// 0.5 mm run-out on every driving tyre and with 1 mm joint steps every 25 m (printed with
/// `-- --nocapture`). Each excitation adds vertical input, so each raises W_z, and the two
/// together raise it at least as much as either alone.
#[test]
fn each_excitation_raises_the_vertical_ride_index() {
    let config = MetricsConfig::project_default();
    let w = |d: &VehicleDescription| {
        performance_report(&run_case(d).expect("run"), &config).expect("metrics").vertical_sperling
    };
    let base = VehicleDescription::safege_default();
    let mut runout = base.clone();
    runout.vehicle.front.driving_wheel.runout_m = 5e-4;
    runout.vehicle.rear.driving_wheel.runout_m = 5e-4;
    let mut joints = base.clone();
    joints.irregularity.joint_step_m = 1e-3;
    joints.irregularity.joint_spacing_m = 25.0;
    let mut both = runout.clone();
    both.irregularity = joints.irregularity.clone();
    let (w_base, w_runout, w_joints, w_both) = (w(&base), w(&runout), w(&joints), w(&both));
    println!(
        "W_z default {w_base:.3}, run-out 0.5 mm {w_runout:.3}, joints 1 mm / 25 m \
         {w_joints:.3}, both {w_both:.3}"
    );
    assert!(w_runout > w_base && w_joints > w_base, "{w_base} {w_runout} {w_joints}");
    assert!(w_both >= w_runout.max(w_joints), "{w_both} vs {w_runout}, {w_joints}");
}
