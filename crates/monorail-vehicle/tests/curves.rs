//! The vehicle on a route: the moving frame's physics against the analytic steady curve, the
//! straight-track path, mirrored routes, joints, and the shipped scenarios.

use std::sync::{Mutex, MutexGuard, OnceLock};

use monorail_dynamics::STANDARD_GRAVITY_M_PER_S2;
use monorail_track::{Route, RouteSpec, SegmentSpec, Turn};
use monorail_vehicle::{
    BUILTIN_SCENARIOS, RunOutput, RunSummary, Scenario, SpeedProfile, TyreContact,
    VehicleDescription, VehicleError, VehicleModel, WheelKind, run_case,
};

const V: f64 = 60.0 / 3.6;
const RADIUS_M: f64 = 200.0;

/// The default car with no irregularity and freely swinging pendulum pins.
fn free_swinging_car() -> VehicleDescription {
    let mut d = VehicleDescription::safege_default();
    d.irregularity.running_psd_scale = 0.0;
    d.irregularity.wall_psd_scale = 0.0;
    d.vehicle.front.pendulum_pin.k_roll_n_m_per_rad = 0.0;
    d.vehicle.rear.pendulum_pin.k_roll_n_m_per_rad = 0.0;
    d.vehicle.front.pendulum_pin.c_roll_n_m_s_per_rad = 0.0;
    d.vehicle.rear.pendulum_pin.c_roll_n_m_s_per_rad = 0.0;
    d
}

/// A steady left curve of R = 200 m under the whole car, at 60 km/h.
fn steady_curve(turn: Turn, duration_s: f64) -> Scenario {
    let route = Route::new(&RouteSpec::new(vec![SegmentSpec::curve(600.0, RADIUS_M, turn)]))
        .expect("route");
    Scenario::new(
        "steady curve",
        route,
        SpeedProfile::constant(V).expect("speed"),
        50.0,
        Some(duration_s),
    )
    .expect("scenario")
}

struct Settled {
    model: VehicleModel,
    state: Vec<f64>,
}

fn settled_on_curve() -> MutexGuard<'static, Settled> {
    static SETTLED: OnceLock<Mutex<Settled>> = OnceLock::new();
    let settled = SETTLED.get_or_init(|| {
        let scenario = steady_curve(Turn::Left, 8.0);
        let mut model = scenario.model(&free_swinging_car()).expect("model on the curve");
        let eq = model.settle().expect("equilibrium on the steady curve");
        Mutex::new(Settled { model, state: eq.state })
    });
    settled.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn car_body_roll(model: &VehicleModel, y: &[f64]) -> f64 {
    let (_, q) = model.system().multibody().body_pose(y, model.car_body());
    let r = q.to_rotation_matrix().into_inner();
    r[(2, 1)].atan2(r[(2, 2)])
}

#[test]
fn on_a_steady_curve_the_free_car_swings_out_by_atan_v2_over_g_r() {
    let settled = settled_on_curve();
    let roll = car_body_roll(&settled.model, &settled.state);
    let expected = -(V * V / (STANDARD_GRAVITY_M_PER_S2 * RADIUS_M)).atan();
    // 2 %: the tolerance. Departures from the uniform-field pendulum: the centrifugal
    // field's gradient Ω²·y over the swung car (~0.2 %) and the bogie frame's own roll on its
    // side wheels (< 1 %).
    assert!(
        (roll / expected - 1.0).abs() < 0.02,
        "car-body roll {roll:.5} rad, pendulum atan(v²/gR) = {expected:.5} rad"
    );
    // The swing is outward: the car body's centre of mass moves to the right of a left curve.
    let (p, _) =
        settled.model.system().multibody().body_pose(&settled.state, settled.model.car_body());
    assert!(p.y < -0.1, "car body at y = {} m", p.y);
}

#[test]
fn the_lateral_wheel_forces_of_each_bogie_carry_its_share_of_m_v2_over_r() {
    let settled = settled_on_curve();
    let (model, y) = (&settled.model, &settled.state);
    let mbs = model.system().multibody();
    let total_mass: f64 = model.bodies().iter().map(|b| mbs.body_mass_kg(b.id)).sum();
    // The car is symmetric fore and aft (centre of gravity at x = 0), so each bogie carries half.
    let share = 0.5 * total_mass * V * V / RADIUS_M;
    for bogie in monorail_vehicle::BogiePosition::ALL {
        let lateral: f64 = model
            .tyres()
            .iter()
            .enumerate()
            .filter(|(_, t)| t.bogie == bogie)
            .map(|(k, _)| TyreContact::force_n(&model.tyre_state(k, 0.0, y)).y)
            .sum();
        // 1 %: the tolerance; the longitudinal centrifugal load Ω²x and the bogie's yaw
        // on the curve (x/R = 0.024 rad) enter only at second order (< 0.1 %).
        assert!(
            (lateral / share - 1.0).abs() < 0.01,
            "{bogie:?}: Σ F_y = {lateral:.1} N, share of m·v²/R = {share:.1} N"
        );
    }
}

#[test]
fn a_run_on_the_steady_curve_stays_at_the_pendulum_angle() {
    // Started from the equilibrium on the curve, a run without irregularity stays there: the
    // equilibrium of the moving frame is a true steady state of the dynamics.
    let scenario = steady_curve(Turn::Left, 4.0);
    let out = scenario.model(&free_swinging_car()).expect("model").run().expect("run");
    let curving = out.curving.as_ref().expect("curving record");
    let expected = -(V * V / (STANDARD_GRAVITY_M_PER_S2 * RADIUS_M)).atan();
    for swing in &curving.swing_rad {
        assert!((swing / expected - 1.0).abs() < 0.02, "swing {swing} vs {expected}");
    }
    let a_nc = curving.uncompensated_lateral_m_per_s2[0];
    assert!((a_nc - V * V / RADIUS_M).abs() < 1e-9, "{a_nc}");
}

#[test]
fn a_straight_route_at_constant_speed_is_the_straight_track_run_bit_for_bit() {
    let mut base = VehicleDescription::safege_default();
    base.run.duration_s = 5.0;
    let route = Route::new(&RouteSpec::new(vec![
        SegmentSpec::straight(60.0),
        SegmentSpec::straight(100.0),
    ]))
    .expect("route");
    let scenario = Scenario::new(
        "straight",
        route,
        SpeedProfile::constant(base.run.speed_m_per_s).expect("speed"),
        20.0,
        None,
    )
    .expect("scenario");
    assert!(scenario.is_straight_track());
    let on_route = scenario.run(&base).expect("scenario run");
    let straight = run_case(&base).expect("straight run");
    assert!(on_route == straight, "the straight scenario must reproduce the straight run exactly");

    // The moving-frame path itself, forced on the same straight route, differs only in its
    // longitudinal model: the speed controller drives the wheels instead of the holder spring
    // pulling the car body, and the tyres roll with resistance. Without rolling resistance the
    // floor accelerations agree to a small fraction of their r.m.s.: the frame kinematics,
    // the tabulated straight centreline (exact to ~1e-13 m) and the surfaces under the tyres
    // reproduce the straight-track path.
    let mut no_resistance = base.clone();
    for tyre in [
        &mut no_resistance.vehicle.front.driving_wheel,
        &mut no_resistance.vehicle.rear.driving_wheel,
        &mut no_resistance.vehicle.front.guide_wheel,
        &mut no_resistance.vehicle.rear.guide_wheel,
        &mut no_resistance.vehicle.front.stable_wheel,
        &mut no_resistance.vehicle.rear.stable_wheel,
    ] {
        tyre.rolling_resistance = 0.0;
    }
    let forced = scenario.model_on_route(&no_resistance).expect("model").run().expect("run");
    let worst = |pick: fn(&monorail_vehicle::SensorSeries) -> &Vec<f64>| {
        let mut worst: f64 = 0.0;
        for (a, b) in forced.sensors.iter().zip(&straight.sensors) {
            let scale = rms(pick(b));
            for (u, w) in pick(a).iter().zip(pick(b)) {
                worst = worst.max((u - w).abs() / scale);
            }
        }
        worst
    };
    let (lateral, vertical) = (worst(|s| &s.lateral_m_per_s2), worst(|s| &s.vertical_m_per_s2));
    assert!(vertical.is_finite());
    assert!(lateral < 0.01, "largest lateral difference {lateral} of the r.m.s.");
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn s_curve_run(mirrored: bool) -> &'static RunOutput {
    static RUNS: OnceLock<[RunOutput; 2]> = OnceLock::new();
    &RUNS.get_or_init(|| {
        let run = |mirror: bool| {
            let mut scenario = Scenario::builtin("s_curve")
                .expect("shipped")
                .with_irregularity_scale(0.0)
                .expect("scale")
                .with_duration_s(12.0)
                .expect("duration");
            if mirror {
                scenario = scenario.mirrored().expect("mirror");
            }
            scenario.run(&VehicleDescription::safege_default()).expect("S-curve run")
        };
        [run(false), run(true)]
    })[usize::from(mirrored)]
}

#[test]
fn the_mirrored_route_mirrors_the_lateral_results() {
    let (a, b) = (s_curve_run(false), s_curve_run(true));
    let (ca, cb) = (a.curving.as_ref().expect("curving"), b.curving.as_ref().expect("curving"));
    let peak = ca.swing_rad.iter().map(|x| x.abs()).fold(0.0, f64::max);
    assert!(peak > 0.05, "the S-curve swings the car: {peak}");
    // The car and a perfect track are mirror-symmetric; the mirrored run differs only by the
    // round-off of mirrored arithmetic (1e-6 of the peak).
    for (x, y) in ca.swing_rad.iter().zip(&cb.swing_rad) {
        assert!((x + y).abs() < 1e-6 * peak, "swing {x} vs mirrored {y}");
    }
    // Guide wheels: left in one run is right in the other.
    for (k, t) in a.tyres.iter().enumerate() {
        if t.kind != WheelKind::Guide {
            continue;
        }
        let twin = if t.name.ends_with("_left") {
            t.name.replace("_left", "_right")
        } else {
            t.name.replace("_right", "_left")
        };
        let m = b.tyres.iter().find(|u| u.name == twin).expect("twin");
        let scale = a.tyres[k].radial_force_n.iter().copied().fold(0.0, f64::max);
        for (x, y) in t.radial_force_n.iter().zip(&m.radial_force_n) {
            assert!((x - y).abs() < 1e-6 * scale, "{} {x} vs {} {y}", t.name, m.name);
        }
    }
}

#[test]
fn through_the_joints_of_the_s_curve_the_guide_wheel_loads_change_smoothly() {
    // Without irregularity the only excitation is the design geometry. Its curvature is
    // continuous, so the guide-wheel loads have no step: the largest change between two
    // samples (5 ms) stays a small fraction of the load picked up on the curve.
    let out = s_curve_run(false);
    let curving = out.curving.as_ref().expect("curving");
    for t in out.tyres.iter().filter(|t| t.kind == WheelKind::Guide) {
        let range = t.radial_force_n.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - t.radial_force_n.iter().copied().fold(f64::INFINITY, f64::min);
        let max_step = t.radial_force_n.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
        // A 40 m transition at 16.7 m/s takes 2.4 s = 480 samples: a smooth pick-up changes the
        // load by ~range/480 per sample; 2 % of the range allows for the bogie's own
        // oscillation and rules out any step.
        assert!(range > 1000.0, "{}: the curve loads the guide wheel ({range} N)", t.name);
        assert!(max_step < 0.02 * range, "{}: step {max_step} N of {range} N", t.name);
    }
    assert!(curving.station_m.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn every_shipped_scenario_runs_and_reports_its_curving() {
    for (name, _) in BUILTIN_SCENARIOS {
        let scenario =
            Scenario::builtin(name).expect("valid").with_duration_s(6.0).expect("duration");
        let out = scenario.run(&VehicleDescription::safege_default()).expect(name);
        let summary = RunSummary::from_run(&out);
        let c = summary.curving.expect("curving summary on a route");
        assert!(c.min_clearance_margin_m.is_finite(), "{name}");
        assert_eq!(c.running_frictional_work_j.len(), 8, "{name}");
        assert!(c.running_frictional_work_j.iter().all(|w| w.is_finite() && *w >= 0.0));
    }
}

#[test]
fn scenario_errors_name_the_line_and_the_segment() {
    let text = Scenario::builtin("s_curve").map(|_| BUILTIN_SCENARIOS[0].1).expect("text");
    // A curve straight after the straight: the radius jumps without a transition.
    let bad = text.replacen(
        "kind = \"transition\"              # clothoid",
        "kind = \"curve\"              # clothoid",
        1,
    );
    let err = Scenario::from_toml_str(&bad).expect_err("radius jump");
    let line = bad.lines().position(|l| l.starts_with("radius_m = 200.0")).expect("line") + 1;
    match &err {
        VehicleError::Scenario { line: l, message } => {
            assert_eq!(*l, line, "{message}");
            assert!(message.contains("route segment 2 (curve)"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    // Zero-length segment.
    let bad = text.replacen("length_m = 60.0", "length_m = 0.0", 1);
    let err = Scenario::from_toml_str(&bad).expect_err("zero length");
    assert!(err.to_string().contains("route segment 3 (curve): length_m = 0"), "{err}");
    // A radius beyond the curvature limit.
    let bad = text.replace("radius_m = 200.0", "radius_m = 10.0");
    let err = Scenario::from_toml_str(&bad).expect_err("tight");
    assert!(err.to_string().contains("route segment 2 (transition): radius_m = 10"), "{err}");
    // The run would leave the route.
    let bad = text.replace("duration_s = 20.0", "duration_s = 60.0");
    let err = Scenario::from_toml_str(&bad).expect_err("too long");
    let line = bad.lines().position(|l| l.starts_with("duration_s")).expect("line") + 1;
    assert!(matches!(err, VehicleError::Scenario { line: l, .. } if l == line), "{err}");
}

/// Motor force state and the sum of the rolling-resistance forces f_r·F_r of all tyres at the
/// equilibrium of `scenario` on the default car without irregularity.
fn drive_balance(scenario: &Scenario) -> (VehicleModel, Vec<f64>, f64, f64) {
    let mut base = VehicleDescription::safege_default();
    base.irregularity.running_psd_scale = 0.0;
    base.irregularity.wall_psd_scale = 0.0;
    let mut model = scenario.model_on_route(&base).expect("model");
    let eq = model.settle().expect("equilibrium");
    let mbs = model.system().multibody();
    let (force_state, _) = mbs
        .user_elements()
        .iter()
        .find_map(|e| match e {
            monorail_vehicle::VehicleElement::Drive(d) => Some(d.states()),
            _ => None,
        })
        .expect("a speed controller on a route");
    let motor = eq.state[mbs.extra_state_offset() + force_state];
    let f_r = base.vehicle.front.driving_wheel.rolling_resistance;
    assert!(f_r > 0.0, "the default tyres have rolling resistance");
    let resistance: f64 = (0..model.tyres().len())
        .map(|k| f_r * model.tyre_state(k, 0.0, &eq.state).forces.radial_force_n.max(0.0))
        .sum();
    (model, eq.state, motor, resistance)
}

#[test]
fn at_constant_speed_on_the_level_the_motors_carry_the_rolling_resistance_of_all_tyres() {
    // Hand check: at rest in the moving frame on a straight level route the only longitudinal
    // loads are the treads' rolling resistance f_r·F_r (every tyre kind has f_r = 0.01) and
    // the motor force; their balance is exact, to the equilibrium tolerance (1e-10 × weight).
    let route = Route::new(&RouteSpec::new(vec![SegmentSpec::straight(600.0)])).expect("route");
    let scenario = Scenario::new("level", route, SpeedProfile::constant(V).expect("v"), 50.0, None)
        .expect("scenario");
    let (model, _, motor, resistance) = drive_balance(&scenario);
    // About 0.01 × (weight + 16 side-wheel preloads) ≈ 2.5 kN.
    assert!(resistance > 1000.0, "{resistance}");
    // 1e-4: the equilibrium iteration leaves a few hundredths of a newton on the held frame.
    assert!((motor / resistance - 1.0).abs() < 1e-4, "motor {motor} N, resistance {resistance} N");
    drop(model);
}

#[test]
fn on_a_steady_grade_the_motors_also_carry_the_weight_component_along_the_slope() {
    // Along the tangent the tread forces balance M·g·sin θ, sin θ = γ/√(1 + γ²), and the
    // rolling resistance; every surface normal is perpendicular to the tangent.
    let grade = 0.04;
    let mut spec = RouteSpec::new(vec![SegmentSpec::straight(600.0)]);
    spec.start_grade = grade;
    let route = Route::new(&spec).expect("route");
    let scenario = Scenario::new("grade", route, SpeedProfile::constant(V).expect("v"), 50.0, None)
        .expect("scenario");
    let (model, _, motor, resistance) = drive_balance(&scenario);
    let mbs = model.system().multibody();
    let mass: f64 = model.bodies().iter().map(|b| mbs.body_mass_kg(b.id)).sum();
    let slope = mass * STANDARD_GRAVITY_M_PER_S2 * grade / (1.0 + grade * grade).sqrt();
    let expected = slope + resistance;
    // 1e-4: as on the level (the residual of the equilibrium iteration, below 0.2 N).
    assert!((motor / expected - 1.0).abs() < 1e-4, "motor {motor} N, expected {expected} N");
}

#[test]
fn braking_down_the_shipped_gradient_goes_through_the_wheels_and_keeps_the_schedule() {
    let scenario = Scenario::builtin("gradient_braking")
        .expect("shipped")
        .with_irregularity_scale(0.0)
        .expect("scale");
    let out = scenario.run(&VehicleDescription::safege_default()).expect("run");
    let c = out.curving.as_ref().expect("curving record");
    let model = scenario.model(&VehicleDescription::safege_default()).expect("model");
    let mbs = model.system().multibody();
    let mass: f64 = model.bodies().iter().map(|b| mbs.body_mass_kg(b.id)).sum();
    // Slowing the car also slows the spin of its 24 wheels: each adds J/r² to the mass the
    // treads decelerate (the driving wheels through their motors, the side wheels through the
    // walls' tread forces on the bogies), r the rolling radius R − δ at the static deflection.
    let mut settled = scenario.model(&VehicleDescription::safege_default()).expect("model");
    let eq = settled.settle().expect("equilibrium");
    let rotating: f64 = (0..settled.tyres().len())
        .map(|k| {
            let contact = settled.system().multibody().user_elements()[k].tyre();
            let deflection = settled.tyre_state(k, 0.0, &eq.state).deflection_m;
            let r = contact.tyre().params().radius_m - deflection.max(0.0);
            contact.spin_inertia_kg_m2() / (r * r)
        })
        .sum();
    // About 1 t: 8 × 17 kg·m² / (0.41 m)² for the driving wheels, 200 kg for the side wheels.
    assert!((500.0..2000.0).contains(&rotating), "{rotating} kg");
    // Before the brake (level, constant speed) the motors carry the rolling resistance alone.
    let resistance = c.motor_force_n[0];
    assert!(resistance > 1000.0 && c.grade[0] == 0.0, "{resistance}");
    // In the steady part of the braking (1 m/s², on the 4 % down-grade from station ~180 m)
    // the motors brake with (M + ΣJ/r²)·a + M·g·γ/√(1 + γ²), about −28 kN, less the rolling
    // resistance;
    // the car body follows its schedule within centimetres.
    let (mut checked, mut mean_ratio) = (0, 0.0);
    for k in 0..out.time_s.len() {
        let (t, grade) = (out.time_s[k], c.grade[k]);
        if !(10.0..16.0).contains(&t) || (grade + 0.04).abs() > 1e-12 {
            continue;
        }
        let expected = resistance - (mass + rotating)
            + mass * STANDARD_GRAVITY_M_PER_S2 * grade / (1.0 + grade * grade).sqrt();
        // Each sample within 10 %: the loop (0.3 Hz, ζ = 0.9) and the car's longitudinal
        // suspension still ring after the vertical curve (±5 % at 9.4 s).
        assert!(
            (c.motor_force_n[k] / expected - 1.0).abs() < 0.10,
            "t = {t}: motor {} N vs {expected} N",
            c.motor_force_n[k]
        );
        // The suspended car hangs plumb while the track pitches by the grade: its centre of
        // gravity 2.3 m below the bogies sits ~0.09 m off the bogies' midpoint, plus the
        // suspension's longitudinal deflection under the braking load.
        assert!(c.car_body_lag_m[k].abs() < 0.15, "t = {t}: lag {}", c.car_body_lag_m[k]);
        mean_ratio += c.motor_force_n[k] / expected;
        checked += 1;
    }
    assert!(checked > 100, "{checked} samples in the steady braking");
    // On average the ringing largely cancels: 2 % (the resistance on the grade differs from
    // the level one by cos θ − 1 = −0.08 %).
    let mean_ratio = mean_ratio / f64::from(checked);
    assert!((mean_ratio - 1.0).abs() < 0.02, "mean motor force / expected = {mean_ratio}");
    let end = *c.speed_m_per_s.last().expect("samples");
    assert!((end - 20.0 / 3.6).abs() < 1e-9, "{end}");
}

#[test]
fn a_bad_segment_or_phase_is_reported_on_its_own_line() {
    // The field's line inside the right table of each array of tables.
    let line_of =
        |text: &str, needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let s_curve = BUILTIN_SCENARIOS.iter().find(|(n, _)| *n == "s_curve").unwrap().1;
    // The third segment's radius (the first left-hand arc); the first transition's is left alone.
    let marker = "kind = \"curve\"\nlength_m = 60.0\nradius_m = 200.0";
    let bad = s_curve.replacen(marker, "kind = \"curve\"\nlength_m = 60.0\nradius_m = -200.0", 1);
    match Scenario::from_toml_str(&bad) {
        Err(VehicleError::Scenario { line, .. }) => {
            assert_eq!(line, line_of(&bad, "radius_m = -200.0"));
        }
        other => panic!("expected a scenario error, got {other:?}"),
    }
    let braking = BUILTIN_SCENARIOS.iter().find(|(n, _)| *n == "gradient_braking").unwrap().1;
    let bad = braking.replacen("rate_m_per_s2 = 1.0", "rate_m_per_s2 = -1.0", 1);
    match Scenario::from_toml_str(&bad) {
        Err(VehicleError::Scenario { line, .. }) => {
            assert_eq!(line, line_of(&bad, "rate_m_per_s2 = -1.0"));
        }
        other => panic!("expected a scenario error, got {other:?}"),
    }
}

#[test]
fn a_scenario_runs_at_a_constant_speed_that_keeps_it_on_its_route() {
    let s_curve = Scenario::builtin("s_curve").unwrap();
    let slow = s_curve.clone().with_constant_speed(40.0 / 3.6).unwrap();
    assert!(slow.speed().is_constant());
    assert_eq!(slow.speed().initial_m_per_s(), 40.0 / 3.6);
    assert_eq!(slow.route(), s_curve.route());
    // 20 s at 200 km/h is 1.1 km: past the end of the 360 m route.
    let err = s_curve.clone().with_constant_speed(200.0 / 3.6).unwrap_err();
    assert!(err.to_string().contains("leaves the route"), "{err}");
    assert!(s_curve.with_constant_speed(f64::NAN).is_err());
}
