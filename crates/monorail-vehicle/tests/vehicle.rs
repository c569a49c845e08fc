//! Physics tests of the SAFEGE vehicle model: static equilibrium, symmetry, the
//! guide-wheel coupling, step-size convergence, modes against free decay, divergence,
//! independence of instances and the ride of the default vehicle.
//!
//! `monorail-dynamics` may not depend on `monorail-metrics` (it sits above it in the stack), so
//! the Sperling index is computed here by a small local helper that follows docs/method.md §4.1 and
//! the project's GB/T 5599-2019 reading: 5 s segments, mean removed, rectangular window, peak line
//! amplitudes A_k = 2|X_k|/N in g, W_k = 7.08·(A_k³F(f_k)/f_k)^{1/10}, W = (Σ W_k¹⁰)^{1/10} over
//! 0.5–40 Hz, segments averaged.
//!
//! Heavier studies (the full step-size study over four steps) run only with
//! `MONORAIL_SLOW_TESTS=1`.

use std::sync::OnceLock;

use monorail_dynamics::{Dof, ModeDof};
use monorail_vehicle::{
    PairCoherence, RunOutput, VehicleDescription, VehicleError, VehicleModel, WheelKind, run_case,
};
use rustfft::{FftPlanner, num_complex::Complex};

/// Standard gravity for the 7.08 form (A in g), m/s².
const G0: f64 = 9.806_65;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Direction {
    Vertical,
    Lateral,
}

/// F(f) of Eqs. (23)–(24).
fn frequency_correction(direction: Direction, f: f64) -> f64 {
    match direction {
        Direction::Vertical if f < 5.9 => 0.325 * f * f,
        Direction::Vertical if f < 20.0 => 400.0 / (f * f),
        Direction::Vertical => 1.0,
        Direction::Lateral if f < 5.4 => 0.8 * f * f,
        Direction::Lateral if f < 26.0 => 650.0 / (f * f),
        Direction::Lateral => 1.0,
    }
}

/// Sperling index of `signal` (m/s²) sampled at `rate_hz` (see the module docs).
fn sperling(signal: &[f64], rate_hz: f64, direction: Direction) -> f64 {
    let n = (5.0 * rate_hz).round() as usize;
    let n_segments = signal.len() / n;
    assert!(n_segments >= 1, "record shorter than one 5 s segment");
    let fft = FftPlanner::new().plan_fft_forward(n);
    let mut total = 0.0;
    for segment in signal.chunks_exact(n) {
        let mean = segment.iter().sum::<f64>() / n as f64;
        let mut buffer: Vec<Complex<f64>> =
            segment.iter().map(|&a| Complex::new(a - mean, 0.0)).collect();
        fft.process(&mut buffer);
        let mut sum = 0.0;
        for (k, x) in buffer.iter().enumerate().take(n / 2 + 1).skip(1) {
            let f = k as f64 * rate_hz / n as f64;
            if !(0.5..=40.0).contains(&f) {
                continue;
            }
            let scale = if 2 * k == n { 1.0 } else { 2.0 };
            let amplitude_g = scale * x.norm() / n as f64 / G0;
            let w = 7.08 * (amplitude_g.powi(3) * frequency_correction(direction, f) / f).powf(0.1);
            sum += w.powi(10);
        }
        total += sum.powf(0.1);
    }
    total / n_segments as f64
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// Lateral and vertical Sperling index at each sensor (front, centre, rear).
fn sperling_all(out: &RunOutput) -> [[f64; 2]; 3] {
    std::array::from_fn(|k| {
        let s = &out.sensors[k];
        [
            sperling(&s.lateral_m_per_s2, out.output_rate_hz, Direction::Lateral),
            sperling(&s.vertical_m_per_s2, out.output_rate_hz, Direction::Vertical),
        ]
    })
}

/// The largest lateral and vertical index over the sensors (Eq. 33's W_y, W_z).
fn sperling_max(out: &RunOutput) -> [f64; 2] {
    let all = sperling_all(out);
    [0, 1].map(|d| all.iter().map(|w| w[d]).fold(0.0, f64::max))
}

fn default_description() -> VehicleDescription {
    VehicleDescription::safege_default()
}

/// The default case, run once per test binary.
fn default_run() -> &'static RunOutput {
    static RUN: OnceLock<RunOutput> = OnceLock::new();
    RUN.get_or_init(|| run_case(&default_description()).expect("the default case runs"))
}

fn slow_tests() -> bool {
    std::env::var_os("MONORAIL_SLOW_TESTS").is_some_and(|v| v == "1")
}

#[test]
fn static_equilibrium_carries_the_weight_and_balances_the_preloads() {
    let description = default_description();
    let mut model = VehicleModel::new(&description).expect("model");
    let eq = model.equilibrium().expect("equilibrium");
    let weight = eq.weight_n;
    // 19 400 kg × 9.806 65 m/s².
    assert!((weight - 19_400.0 * 9.806_65).abs() < 1e-9 * weight);
    let mut vertical_sum = 0.0;
    for (k, info) in model.tyres().iter().enumerate() {
        let state = model.tyre_state(k, 0.0, &eq.state);
        assert!(state.deflection_m > 0.0, "{} touches its surface", info.name);
        if info.kind == WheelKind::Driving {
            vertical_sum += state.forces.radial_force_n * state.radial.z;
        } else {
            // Side wheels push horizontally at equilibrium: no vertical slip force at rest.
            assert!(state.radial.z.abs() < 1e-12, "{}", info.name);
            assert!(state.forces.axial_force_n.abs() < 1e-6, "{}", info.name);
        }
    }
    // Required: the running-tyre radial forces sum to the weight within 1e-6 (the Newton
    // tolerance is 1e-10 W per body, so the sum over 11 bodies is within 1.1e-9 W).
    assert!((vertical_sum / weight - 1.0).abs() < 1e-6, "Σ F_r = {vertical_sum} N, W = {weight} N");
    // Guide and stable preloads balance left–right: each left wheel has its right twin's
    // radial force (mirror symmetry; 1e-6 relative is far above the residual's 1e-10 W ≈ 2e-5 N
    // over 3.5 kN), and both equal the 3.5 kN design preload because the car is centred (3 kN
    // before the box-girder walls became the default excitation; the preload was raised so the
    // side wheels stay on the walls, docs/vehicle.md).
    for (k, info) in model.tyres().iter().enumerate() {
        if info.kind == WheelKind::Driving || info.side != monorail_vehicle::Side::Left {
            continue;
        }
        let twin = model
            .tyres()
            .iter()
            .position(|t| t.name == info.name.replace("_left", "_right"))
            .expect("every left wheel has a right twin");
        let left = model.tyre_state(k, 0.0, &eq.state).forces.radial_force_n;
        let right = model.tyre_state(twin, 0.0, &eq.state).forces.radial_force_n;
        assert!((left - right).abs() < 1e-6 * left, "{}: {left} vs {right}", info.name);
        assert!((left - 3500.0).abs() < 1e-3, "{}: {left} N", info.name);
    }
}

#[test]
fn a_perfect_track_leaves_the_vehicle_at_rest() {
    let mut description = default_description();
    description.irregularity.running_psd_scale = 0.0;
    description.irregularity.wall_psd_scale = 0.0;
    description.run.duration_s = 10.0;
    description.run.transient_s = 0.0;
    let out = run_case(&description).expect("run");
    // The equilibrium residual is ≤ 1e-10 W per body (≈ 2e-5 N): on the 11 t car body that is
    // ≈ 2e-9 m/s², so any acceleration above 1e-7 m/s² would be a real motion, not round-off.
    for sensor in &out.sensors {
        for series in [&sensor.lateral_m_per_s2, &sensor.vertical_m_per_s2] {
            let peak = series.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
            assert!(peak < 1e-7, "{}: peak {peak} m/s²", sensor.name);
        }
    }
    // Displacement from 2e-9 m/s² over 10 s is at most ½·a·t² = 1e-7 m (damped: less).
    for body in &out.bodies {
        for series in [&body.x_m, &body.y_m, &body.z_m] {
            let peak = series.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
            assert!(peak < 1e-7, "{}: peak {peak} m", body.name);
        }
    }
}

/// Largest r.m.s. over the three sensors of the lateral and the vertical floor acceleration.
fn rms_max(out: &RunOutput) -> [f64; 2] {
    let lateral = out.sensors.iter().map(|s| rms(&s.lateral_m_per_s2)).fold(0.0, f64::max);
    let vertical = out.sensors.iter().map(|s| rms(&s.vertical_m_per_s2)).fold(0.0, f64::max);
    [lateral, vertical]
}

fn running_only(coherence: PairCoherence) -> VehicleDescription {
    let mut description = default_description();
    description.irregularity.wall_psd_scale = 0.0;
    description.irregularity.running_coherence = coherence;
    description.run.duration_s = 12.0;
    description
}

#[test]
fn in_phase_running_irregularity_excites_no_lateral_motion() {
    let out = run_case(&running_only(PairCoherence::InPhase)).expect("run");
    let [lateral, vertical] = rms_max(&out);
    println!("in-phase running surfaces: r.m.s. lateral {lateral:e}, vertical {vertical:e} m/s²");
    // A mirror-symmetric vehicle on a mirror-symmetric excitation: the lateral response is
    // round-off only. Round-off relative to the vertical response is ~1e-15 per operation and
    // grows at most linearly with the steps; 1e-9 leaves six orders of margin and still fails
    // for any real asymmetry (a 1 mm offset of one wheel gives ~1e-4).
    assert!(vertical > 1e-3, "the vertical excitation must move the car: {vertical}");
    assert!(lateral < 1e-9 * vertical, "lateral {lateral:e} vs vertical {vertical:e}");
    // Every body lies on the symmetry plane (one suspension beam per bogie, on the centreline,
    // since the spanning-hanger layout; the former half-beams swung as mirror twins): none
    // moves sideways, rolls or yaws.
    for body in &out.bodies {
        for (name, series) in [("y", &body.y_m), ("roll", &body.roll_rad), ("yaw", &body.yaw_rad)] {
            let peak = series.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
            assert!(peak < 1e-12, "{} {name}: {peak:e}", body.name);
        }
    }
}

#[test]
fn anti_phase_running_irregularity_excites_roll_and_lateral_motion() {
    let out = run_case(&running_only(PairCoherence::AntiPhase)).expect("run");
    let [lateral, vertical] = rms_max(&out);
    let car = &out.bodies[0];
    let roll = rms(&car.roll_rad);
    println!(
        "anti-phase running surfaces: r.m.s. lateral {lateral:e}, vertical {vertical:e} m/s², \
         car-body roll {roll:e} rad"
    );
    // Cross-level of σ ≈ 1.6 mm over a 0.87 m gauge rolls the bogies by ~2 mrad; the car's
    // lateral floor acceleration is then of order 1e-2 m/s². 1e-3 m/s² is ten orders above
    // the in-phase round-off level.
    assert!(lateral > 1e-3, "lateral {lateral:e}");
    assert!(roll > 1e-6, "car-body roll {roll:e}");
    // At the centre sensor, on the symmetry plane, an antisymmetric excitation gives vertical
    // motion only through second-order (geometric and tyre) terms: it stays well below the
    // lateral response.
    let centre_vertical = rms(&out.sensors[1].vertical_m_per_s2);
    assert!(centre_vertical < 0.1 * lateral, "centre vertical {centre_vertical:e}");
}

#[test]
fn guide_wheel_slip_forces_couple_lateral_wall_irregularity_into_vertical_motion() {
    let walls_only = |guide_slip_forces: bool, step_s: f64, coherence: PairCoherence| {
        let mut description = default_description();
        description.irregularity.running_psd_scale = 0.0;
        description.irregularity.wall_coherence = coherence;
        description.run.guide_slip_forces = guide_slip_forces;
        description.run.step_s = step_s;
        run_case(&description).expect("run")
    };
    let step = default_description().run.step_s;
    let on = walls_only(true, step, PairCoherence::Independent);
    let off = walls_only(false, step, PairCoherence::Independent);
    let on_fine = walls_only(true, 0.5 * step, PairCoherence::Independent);
    let [w_lat_on, w_vert_on] = sperling_max(&on);
    let [w_lat_off, w_vert_off] = sperling_max(&off);
    let [w_lat_fine, w_vert_fine] = sperling_max(&on_fine);
    let [rms_lat_on, rms_vert_on] = rms_max(&on);
    let [rms_lat_off, rms_vert_off] = rms_max(&off);
    println!(
        "walls only, slip forces on : W_lat {w_lat_on:.4} W_vert {w_vert_on:.4} (r.m.s. {rms_lat_on:.3e}, {rms_vert_on:.3e} m/s²)"
    );
    println!(
        "walls only, slip forces off: W_lat {w_lat_off:.4} W_vert {w_vert_off:.4} (r.m.s. {rms_lat_off:.3e}, {rms_vert_off:.3e} m/s²)"
    );
    println!("walls only, on, half step  : W_lat {w_lat_fine:.4} W_vert {w_vert_fine:.4}");
    // Far above round-off: the in-phase symmetry test bounds round-off below 1e-9 of the
    // response; 1e-5 m/s² is a physical vertical vibration.
    assert!(rms_vert_on > 1e-5, "vertical r.m.s. {rms_vert_on:e}");
    // Switching the vertical slip forces off changes both indices by more than halving the
    // step does (the step-size convergence error of this very case).
    let convergence_lat = (w_lat_on - w_lat_fine).abs();
    let convergence_vert = (w_vert_on - w_vert_fine).abs();
    assert!(
        (w_lat_on - w_lat_off).abs() > convergence_lat,
        "lateral: on/off {w_lat_on} / {w_lat_off}, step error {convergence_lat}"
    );
    assert!(
        (w_vert_on - w_vert_off).abs() > convergence_vert,
        "vertical: on/off {w_vert_on} / {w_vert_off}, step error {convergence_vert}"
    );
    // The mechanism (docs/vehicle.md): the side wheels' sideslip is the vertical velocity of
    // their contact points, so their vertical slip forces damp the bogie frame's roll and
    // pitch against the girder.
    let frame = |out: &RunOutput| {
        let f = out.bodies.iter().find(|b| b.name == "front.frame").expect("front frame");
        (rms(&f.roll_rad), rms(&f.pitch_rad))
    };
    let ((roll_on, pitch_on), (roll_off, pitch_off)) = (frame(&on), frame(&off));
    println!(
        "front frame r.m.s. roll {roll_on:.3e} / {roll_off:.3e} rad, pitch {pitch_on:.3e} / {pitch_off:.3e} rad (on / off)"
    );
    assert!(roll_on < roll_off && pitch_on < pitch_off);
    // A mirror-symmetric vehicle: pure alignment (both walls shifting together) excites only
    // antisymmetric motion, so on the symmetry plane the vertical response is second order —
    // the lateral–vertical coupling needs the symmetric (gauge) part of the wall irregularity.
    let alignment = walls_only(true, step, PairCoherence::InPhase);
    let centre_vertical = rms(&alignment.sensors[1].vertical_m_per_s2);
    let [lateral, _] = rms_max(&alignment);
    println!(
        "pure alignment: centre vertical r.m.s. {centre_vertical:.3e}, lateral {lateral:.3e} m/s²"
    );
    assert!(centre_vertical < 1e-2 * lateral, "{centre_vertical:e} vs {lateral:e}");
}

#[test]
fn halving_the_step_changes_the_sperling_indices_by_less_than_half_a_percent() {
    let base = default_description();
    // The default step, half of it, and with MONORAIL_SLOW_TESTS=1 also a quarter and an eighth.
    let fractions: &[f64] = if slow_tests() { &[1.0, 0.5, 0.25, 0.125] } else { &[1.0, 0.5] };
    let steps: Vec<f64> = fractions.iter().map(|f| f * base.run.step_s).collect();
    let mut results = Vec::new();
    for &step_s in &steps {
        let out = if step_s == base.run.step_s {
            default_run().clone()
        } else {
            let mut description = base.clone();
            description.run.step_s = step_s;
            run_case(&description).expect("run")
        };
        let w = sperling_all(&out);
        println!(
            "step {:.4} ms: W (lat, vert) front {:?} centre {:?} rear {:?}",
            step_s * 1e3,
            w[0],
            w[1],
            w[2]
        );
        results.push((step_s, w));
    }
    let default_idx =
        results.iter().position(|(h, _)| *h == base.run.step_s).expect("default step run");
    let (h, w_h) = &results[default_idx];
    let (h2, w_h2) = &results[default_idx + 1];
    assert!((h2 - 0.5 * h).abs() < 1e-15);
    for sensor in 0..3 {
        for d in 0..2 {
            let change = (w_h[sensor][d] - w_h2[sensor][d]).abs() / w_h2[sensor][d];
            assert!(change < 0.005, "sensor {sensor} dir {d}: {change:e} at step {h}");
        }
    }
    // Every further halving also changes the indices by less than 0.5 %. (They do not shrink
    // monotonically below ~1e-6: the side wheels leave and touch the walls, a kink in the
    // contact force that the fixed step meets at arbitrary phases.)
    for pair in results.windows(2) {
        for sensor in 0..3 {
            for d in 0..2 {
                let change =
                    (pair[0].1[sensor][d] - pair[1].1[sensor][d]).abs() / pair[1].1[sensor][d];
                assert!(change < 0.005, "sensor {sensor} dir {d}: {change:e}");
            }
        }
    }
}

#[test]
fn default_vehicle_rides_plausibly_at_60_km_per_h() {
    let out = default_run();
    let all = sperling_all(out);
    let [w_lat, w_vert] = sperling_max(out);
    let [rms_lat, rms_vert] = rms_max(out);
    for (name, w) in ["front", "centre", "rear"].iter().zip(all) {
        println!("{name:6}: W_lat {:.3}  W_vert {:.3}", w[0], w[1]);
    }
    println!(
        "max: W_lat {w_lat:.3}  W_vert {w_vert:.3}; r.m.s. lateral {rms_lat:.4}, vertical {rms_vert:.4} m/s²"
    );
    // Plausible range: GB/T 5599 fails a passenger vehicle at W ≥ 3, and the measured SMV
    // line tests "meet the standard" (docs/method.md §11.4, V, qualitative); the requirement
    // expects about 1.5–3. Below 1.2 the car would barely vibrate, which no real guideway allows. The
    // pendulum keeps the lateral index low (it swings below the 0.5 Hz band edge and the floor
    // accelerometer feels little of the swing), so the lateral index sits at the low end.
    for w in [w_lat, w_vert] {
        assert!((1.2..3.0).contains(&w), "Sperling index {w}");
    }
    assert_eq!(out.sensors.len(), 3);
    assert_eq!(out.tyres.len(), 24);
    assert_eq!(out.gearbox_sets.len(), 4);
    assert_eq!(out.air_springs.len(), 4);
    // 11 bodies: car body + per bogie frame, bolster, one spanning suspension beam and two
    // gearbox units (13 before the two half-beams per bogie became one beam).
    assert_eq!(out.bodies.len(), 11);
    // 200 Hz from 2 s to 20 s inclusive.
    assert_eq!(out.time_s.len(), 3601);
    assert!((out.time_s[0] - 2.0).abs() < 1e-12 && (out.time_s[3600] - 20.0).abs() < 1e-9);
    // Memory per instance (required: ≤ 10 MB): the record dominates.
    assert!(out.heap_bytes() < 10_000_000, "{} bytes", out.heap_bytes());
    for tyre in &out.tyres {
        assert_eq!(tyre.deflection_m.len(), 3601);
        let min = tyre.deflection_m.iter().copied().fold(f64::INFINITY, f64::min);
        let contact = tyre.deflection_m.iter().filter(|d| **d > 0.0).count() as f64 / 3601.0;
        println!(
            "{:30} min deflection {min:9.6} m, in contact {:5.1} %",
            tyre.name,
            100.0 * contact
        );
        // The running tyres carry ≈ 24 kN each and never lift off on a good guideway; a side
        // wheel with its 1.5 mm preload deflection may briefly leave the wall.
        if tyre.name.contains(".driving.") {
            assert!(min > 0.0, "{} lifted off", tyre.name);
        }
    }
}

#[test]
fn divergence_is_reported_promptly_with_time_and_cause() {
    // A roll limit the default ride exceeds: stops at once with the car-body roll.
    let mut description = default_description();
    description.run.max_car_body_roll_rad = 1e-5;
    let err = run_case(&description).expect_err("the roll limit is exceeded");
    let VehicleError::Diverged { time_s, cause } = &err else { panic!("{err:?}") };
    assert!(cause.contains("roll"), "{cause}");
    assert!(*time_s < description.run.duration_s, "stopped at {time_s} s");

    // Lifted off the running surfaces: detected at the first check.
    let description = default_description();
    let mut model = VehicleModel::new(&description).expect("model");
    let eq = model.settle().expect("equilibrium");
    let mut lifted = eq.state.clone();
    let mbs = model.system().multibody();
    for body in model.bodies() {
        let (p, q) = mbs.body_pose(&lifted, body.id);
        mbs.set_body_pose(&mut lifted, body.id, p + nalgebra::Vector3::new(0.0, 0.0, 0.2), q);
    }
    let err = model.simulate(&eq, &lifted, 1.0, 0.0).expect_err("lifted off");
    let VehicleError::Diverged { time_s, cause } = &err else { panic!("{err:?}") };
    assert_eq!(*time_s, 0.0);
    assert!(cause.contains("front bogie"), "{cause}");

    // A non-finite state.
    let mut broken = eq.state.clone();
    broken[8] = f64::NAN;
    let err = model.simulate(&eq, &broken, 1.0, 0.0).expect_err("NaN");
    assert!(
        matches!(&err, VehicleError::Diverged { cause, .. } if cause.contains("non-finite")),
        "{err:?}"
    );

    // A physically unstable vehicle: with the car body's centre of gravity above the pendulum
    // pins the pendulum is inverted; the irregularities tip it over and the run stops on the
    // roll (or lateral) limit long before its end.
    let mut description = default_description();
    description.vehicle.car_body.cg_m[2] = 2.0;
    let err = run_case(&description).expect_err("an inverted pendulum falls over");
    let VehicleError::Diverged { time_s, cause } = &err else { panic!("{err:?}") };
    println!("inverted pendulum: diverged at {time_s} s: {cause}");
    assert!(*time_s < description.run.duration_s, "{err}");
}

#[test]
fn instances_are_independent_and_deterministic() {
    fn assert_send<T: Send>() {}
    assert_send::<VehicleModel>();
    assert_send::<RunOutput>();
    let mut description = default_description();
    description.run.duration_s = 3.0;
    description.run.transient_s = 1.0;
    let sequential = run_case(&description).expect("run");
    let parallel: Vec<RunOutput> = std::thread::scope(|scope| {
        let handles: Vec<_> =
            (0..2).map(|_| scope.spawn(|| run_case(&description).expect("run"))).collect();
        handles.into_iter().map(|h| h.join().expect("thread")).collect()
    });
    for out in &parallel {
        assert_eq!(out, &sequential, "same description, same bits, whatever the threads");
    }
    // Eq. (21) with x = 0 on every parameter leaves the vehicle, and so the run, bit-identical.
    let mut corrected = description.clone();
    let zeros: Vec<(monorail_vehicle::ParamId, f64)> =
        monorail_vehicle::ParamId::all().iter().map(|id| (*id, 0.0)).collect();
    corrected.vehicle = corrected.vehicle.with_corrections(&zeros).expect("valid");
    assert_eq!(run_case(&corrected).expect("run"), sequential);
    let mut other_seed = description.clone();
    other_seed.irregularity.seed += 1;
    let other = run_case(&other_seed).expect("run");
    assert_ne!(other.sensors[0].vertical_m_per_s2, sequential.sensors[0].vertical_m_per_s2);
}

/// Frequency (Hz) of the largest spectral amplitude of the free decay `signal` (sampled at
/// `rate_hz`) between `low_hz` and `high_hz`: zero-padded to 2¹⁷ points (0.0015 Hz lines at
/// 200 Hz), refined by a parabola through the three largest lines. The mean is *not* removed:
/// a free decay ends at zero, and subtracting its (non-zero) mean would add a sinc ripple that
/// moves the broad peak of a well-damped mode by about 1 %.
fn spectral_peak_hz(signal: &[f64], rate_hz: f64, low_hz: f64, high_hz: f64) -> f64 {
    let n = 1 << 17;
    assert!(signal.len() <= n);
    let mut buffer: Vec<Complex<f64>> = signal.iter().map(|&v| Complex::new(v, 0.0)).collect();
    buffer.resize(n, Complex::new(0.0, 0.0));
    FftPlanner::new().plan_fft_forward(n).process(&mut buffer);
    let df = rate_hz / n as f64;
    let (lo, hi) = ((low_hz / df).ceil() as usize, (high_hz / df).floor() as usize);
    let k = (lo..=hi).max_by(|&i, &j| buffer[i].norm().total_cmp(&buffer[j].norm())).expect("band");
    assert!(
        k > lo && k < hi,
        "peak at the band edge: {} Hz in [{low_hz}, {high_hz}]",
        k as f64 * df
    );
    let (a, b, c) = (buffer[k - 1].norm(), buffer[k].norm(), buffer[k + 1].norm());
    let offset = 0.5 * (a - c) / (a - 2.0 * b + c);
    (k as f64 + offset) * df
}

#[test]
fn car_body_modes_lie_in_the_literature_ranges_and_match_free_decay_peaks() {
    let mut description = default_description();
    description.irregularity.running_psd_scale = 0.0;
    description.irregularity.wall_psd_scale = 0.0;
    description.run.duration_s = 60.0;
    description.run.transient_s = 0.0;
    let mut model = VehicleModel::new(&description).expect("model");
    let modal = model.modal_analysis().expect("modal analysis");
    println!("car-body modes of the default vehicle (AW0, 60 km/h):");
    println!("{:24} {:>8} {:>8} {:>7} {:>6}", "mode", "f_n Hz", "f_d Hz", "zeta", "share");
    for m in &modal.car_body_modes {
        println!(
            "{:24} {:8.3} {:8.3} {:7.3} {:6.2}",
            m.label,
            m.natural_frequency_hz,
            m.damped_frequency_hz,
            m.damping_ratio,
            m.car_body_share
        );
    }
    // Ranges (Hz). Sway: docs/method.md §11.2–§11.3 (E): free pendulum 0.31–0.33 Hz, sway
    // 0.3–0.6 Hz. Bounce: §11.3 (E) air springs sized for ≈ 1.1 Hz; passenger rail vehicles put
    // bounce, pitch and roll at about 0.8–2 Hz and yaw at 0.4–1.5 Hz (S: standard railway
    // secondary-suspension practice, e.g. Iwnicki (ed.), Handbook of Railway Vehicle Dynamics,
    // 2006, ch. on suspension design — not re-checked here).
    let ranges = [
        ("lower sway (pendulum)", 0.25, 0.6),
        ("yaw", 0.3, 1.5),
        ("pitch", 0.7, 1.6),
        ("bounce", 0.8, 1.5),
        ("upper sway (roll)", 0.8, 2.0),
    ];
    for (label, low, high) in ranges {
        let mode = modal.mode(label).unwrap_or_else(|| panic!("no {label} mode"));
        assert!(
            (low..=high).contains(&mode.natural_frequency_hz),
            "{label}: {} Hz outside [{low}, {high}]",
            mode.natural_frequency_hz
        );
        assert!(mode.car_body_share > 0.5 && mode.damping_ratio > 0.0, "{label}: {mode:?}");
    }

    // Free decay of each mode from a perturbed equilibrium. The perturbation is the mode's own
    // shape, phased so that its dominant car-body coordinate starts at zero with a velocity:
    // z = ε·Im(φ) for positions, ε·Im(λφ) for velocities (the position part of the eigenvector
    // of ż = Az is φ, its velocity part λφ). The linear response of that coordinate is then
    // exactly ε·e^{σt}·sin(ω_d t), whose amplitude spectrum peaks at the resonance frequency
    // f_n·√(1 − 2ζ²) — so the free-decay peak tests the modal frequency and damping together.
    let eq = model.settle().expect("equilibrium");
    let linearisation = &modal.report.linearisation;
    let (n_bodies, n_extra) = (linearisation.n_bodies, linearisation.n_extra);
    let mut y0 = vec![0.0; eq.state.len()];
    for (label, _, _) in ranges {
        let car_mode = modal.mode(label).expect("mode found above");
        let mode = &modal.report.modes[car_mode.mode_index];
        let ModeDof::Body { body, dof } = mode.dominant else { panic!("{label}: {mode:?}") };
        assert_eq!(body, model.car_body(), "{label} is dominated by the car body");
        let lambda = Complex::new(mode.eigenvalue_re, mode.eigenvalue_im);
        // 1 mm or 1 mrad in the dominant coordinate: small enough that the side wheels (1.5 mm
        // preload deflection) never leave the walls, so the decay stays linear.
        let epsilon = 1e-3;
        let mut z = vec![0.0; 12 * n_bodies + n_extra];
        for r in 0..6 * n_bodies {
            let phi = Complex::new(mode.shape_re[r], mode.shape_im[r]);
            z[r] = epsilon * phi.im;
            z[6 * n_bodies + r] = epsilon * (lambda * phi).im;
        }
        for k in 0..n_extra {
            z[12 * n_bodies + k] = epsilon * mode.shape_im[6 * n_bodies + k];
        }
        model.system().multibody().perturbed_state_into(&eq.state, &z, &mut y0).expect("sizes");
        let out = model.simulate(&eq, &y0, 30.0, 0.0).expect("free decay");
        let body = &out.bodies[0];
        let signal = match dof {
            Dof::X => &body.x_m,
            Dof::Y => &body.y_m,
            Dof::Z => &body.z_m,
            Dof::Rx => &body.roll_rad,
            Dof::Ry => &body.pitch_rad,
            Dof::Rz => &body.yaw_rad,
        };
        let zeta = mode.damping_ratio;
        let expected = mode.natural_frequency_hz * (1.0 - 2.0 * zeta * zeta).sqrt();
        let peak = spectral_peak_hz(signal, out.output_rate_hz, 0.5 * expected, 1.5 * expected);
        println!(
            "{label:24} modal resonance {expected:.4} Hz, free-decay spectral peak {peak:.4} Hz"
        );
        // 0.5 %: the lines are 0.0015 Hz apart (0.5 % of the lowest mode) before the parabolic
        // refinement, which brings the error of a clean single-mode decay to ~1e-4; the margin
        // covers the tyres' nonlinearity at 1 mm and the modes it excites.
        assert!((peak / expected - 1.0).abs() < 0.005, "{label}: {peak} vs {expected} Hz");
    }
}

#[test]
fn catalogue_extremes_stay_stable_with_the_chosen_step() {
    use monorail_dynamics::RK4_STABILITY_RADIUS;
    use monorail_vehicle::ParamId;
    for x in [-0.5, 0.5] {
        let mut description = default_description();
        let corrections: Vec<(ParamId, f64)> = ParamId::all().iter().map(|id| (*id, x)).collect();
        description.vehicle = description.vehicle.with_corrections(&corrections).expect("valid");
        let mut model = VehicleModel::new(&description).expect("model");
        let modal = model.modal_analysis().expect("modal");
        let fastest = modal
            .report
            .modes
            .iter()
            .map(|m| m.eigenvalue_re.hypot(m.eigenvalue_im))
            .fold(0.0, f64::max);
        let product = fastest * description.run.step_s;
        println!("all 34 parameters at x = {x}: |λ|max = {fastest:.1} rad/s, |λ|·h = {product:.3}");
        // The RK4 stability region contains the disc |λh| ≤ 2.615 (monorail-dynamics).
        assert!(product < RK4_STABILITY_RADIUS, "x = {x}: |λ|h = {product}");
        let mut short = description.clone();
        short.run.duration_s = 6.0;
        run_case(&short).unwrap_or_else(|e| panic!("x = {x}: {e}"));
    }
}

#[test]
fn recorded_outputs_match_an_independent_evaluation() {
    use monorail_dynamics::{OdeSystem, Wrench};
    let mut model = VehicleModel::new(&default_description()).expect("model");
    let eq = model.settle().expect("equilibrium");
    // Start 1 mm above equilibrium with a small roll rate, so every output is non-trivial.
    let mut y0 = eq.state.clone();
    let car = model.car_body();
    let mbs = model.system().multibody();
    let (p, q) = mbs.body_pose(&y0, car);
    mbs.set_body_pose(&mut y0, car, p + nalgebra::Vector3::new(0.0, 0.0, 1e-3), q);
    mbs.set_body_velocity(
        &mut y0,
        car,
        nalgebra::Vector3::zeros(),
        nalgebra::Vector3::new(0.01, 0.0, 0.0),
    );
    let out = model.simulate(&eq, &y0, 0.1, 0.0).expect("run");

    // Accelerations: the recorder's first sample against an explicit right-hand side at y0
    // (centre sensor on the car's axis of symmetry below the centre of gravity).
    let n = y0.len();
    let mut dydt = vec![0.0; n];
    model.system_mut().rhs(0.0, &y0, &mut dydt);
    let o = model.system().multibody().body_state_offset(car).expect("free body");
    let r = nalgebra::Vector3::new(0.0, 0.0, -1.2);
    let omega = nalgebra::Vector3::new(0.01, 0.0, 0.0);
    let alpha = nalgebra::Vector3::new(dydt[o + 10], dydt[o + 11], dydt[o + 12]);
    let a = nalgebra::Vector3::new(dydt[o + 7], dydt[o + 8], dydt[o + 9])
        + alpha.cross(&r)
        + omega.cross(&omega.cross(&r));
    let centre = &out.sensors[1];
    // Same arithmetic on the same state: equal to round-off.
    assert!((centre.kinematic_vertical_m_per_s2[0] - a.z).abs() < 1e-9 * a.z.abs().max(1.0));
    assert!((centre.kinematic_lateral_m_per_s2[0] - a.y).abs() < 1e-9 * a.y.abs().max(1.0));

    // Component forces by their translational laws against the core's element evaluation.
    let mut wrenches = vec![Wrench::ZERO; model.system().multibody().n_elements()];
    model
        .system_mut()
        .multibody_mut()
        .element_wrenches_into(0.0, &y0, &mut wrenches)
        .expect("sizes");
    for (series, info) in out
        .gearbox_sets
        .iter()
        .zip(model.gearbox_sets())
        .chain(out.air_springs.iter().zip(model.air_springs()))
    {
        let force: nalgebra::Vector3<f64> =
            info.elements.iter().map(|e| wrenches[e.index()].force_n).sum();
        let recorded =
            nalgebra::Vector3::new(series.force_x_n[0], series.force_y_n[0], series.force_z_n[0]);
        // The same formula in a different order of operations: round-off of forces ≤ 5e4 N.
        assert!((recorded - force).norm() < 1e-6, "{}: {recorded} vs {force}", info.name);
    }

    // Tyre samples against the contact state evaluated directly.
    for (k, series) in out.tyres.iter().enumerate() {
        let state = model.tyre_state(k, 0.0, &y0);
        assert_eq!(series.deflection_m[0], state.deflection_m, "{}", series.name);
        assert!((series.radial_force_n[0] - state.forces.radial_force_n).abs() < 1e-9);
        assert!((series.axial_force_n[0] - state.forces.axial_force_n).abs() < 1e-9);
        assert_eq!(series.sy[0], state.forces.sy);
    }
    assert_eq!(out.time_s.len(), 21);
    assert!(out.sensors.iter().all(|s| s.vertical_m_per_s2.len() == 21));
}

#[test]
fn tyre_law_options_are_honoured() {
    use monorail_vehicle::{CorneringStiffnessChoice, LateralLawChoice};
    let mut description = default_description();
    description.run.cornering_stiffness = CorneringStiffnessChoice::LoadProportional;
    description.run.lateral_law = LateralLawChoice::Paper;
    description.run.duration_s = 4.0;
    description.run.transient_s = 1.0;
    let mut model = VehicleModel::new(&description).expect("model");
    let eq = model.settle().expect("equilibrium");
    // Load-proportional C_α (docs/method.md §3.7) uses each tyre's static load as its nominal load,
    // so at equilibrium every tyre has exactly the cornering stiffness of the file.
    for (k, info) in model.tyres().iter().enumerate() {
        let contact = model.system().multibody().user_elements()[k].tyre();
        let static_load = model.tyre_state(k, 0.0, &eq.state).forces.radial_force_n;
        let file_value = match info.kind {
            WheelKind::Driving => description.vehicle.front.driving_wheel.c_alpha_n_per_rad,
            WheelKind::Guide => description.vehicle.front.guide_wheel.c_alpha_n_per_rad,
            WheelKind::Stable => description.vehicle.front.stable_wheel.c_alpha_n_per_rad,
        };
        let c_alpha = contact.tyre().cornering_stiffness_n_per_rad(static_load);
        assert!((c_alpha / file_value - 1.0).abs() < 1e-12, "{}: {c_alpha}", info.name);
        assert_eq!(contact.tyre().params().lateral_law, monorail_tyre::LateralLaw::Paper);
    }
    // Both options change the ride (the paper's law has only 2/3 of the slope at zero slip).
    let optioned = model.run().expect("run");
    let mut plain = description.clone();
    plain.run.cornering_stiffness = CorneringStiffnessChoice::Constant;
    plain.run.lateral_law = LateralLawChoice::Fiala;
    let plain = run_case(&plain).expect("run");
    assert_ne!(optioned.sensors[0].lateral_m_per_s2, plain.sensors[0].lateral_m_per_s2);
}
