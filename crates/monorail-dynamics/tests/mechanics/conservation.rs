//! Undamped, gravity-free, free-floating system: energy, linear and angular momentum are
//! conserved over 100 periods.

use monorail_dynamics::{
    AirSpringParams, BodyId, BodyParams, BushingParams, Characteristic, Dopri5, Dopri5Config,
    Integrator, MultibodySystem, PiecewiseLinear, Rk4, Rk4Config, SpringDamperParams,
    SystemBuilder, TrBdf2, TrBdf2Config, TractionRodParams,
};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::support::simulate;

/// Three bodies, joined to each other (not to the ground) by a preloaded bushing with a
/// nonlinear table axis, a nonlinear spring, a traction rod and an air spring; no damping, no
/// gravity. Tilted nominal orientations and markers so that no axis is special.
pub fn floating_triplet() -> (MultibodySystem, [BodyId; 3]) {
    floating_triplet_stiffened(1.0)
}

/// [`floating_triplet`] with every stiffness (linear and tabulated) multiplied by `factor`.
pub fn floating_triplet_stiffened(factor: f64) -> (MultibodySystem, [BodyId; 3]) {
    let mut b = SystemBuilder::new();
    b.set_gravity(Vector3::zeros());
    let tilt = |x: f64, y: f64, z: f64| UnitQuaternion::from_scaled_axis(Vector3::new(x, y, z));
    let mut body = |name: &str, mass, inertia: Matrix3<f64>, position, orientation| {
        b.add_body(BodyParams {
            name: name.into(),
            mass_kg: mass,
            inertia_kg_m2: inertia,
            position_m: position,
            orientation,
        })
        .unwrap()
    };
    let inertia0 = Matrix3::new(12.0, 1.0, 0.5, 1.0, 15.0, -0.3, 0.5, -0.3, 9.0);
    let b0 = body("b0", 100.0, inertia0, Vector3::zeros(), tilt(0.1, -0.2, 0.3));
    let b1 = body(
        "b1",
        80.0,
        Matrix3::from_diagonal(&Vector3::new(6.0, 8.0, 10.0)),
        Vector3::new(1.2, 0.1, 0.0),
        tilt(-0.3, 0.1, 0.2),
    );
    let b2 = body(
        "b2",
        60.0,
        Matrix3::from_diagonal(&Vector3::new(5.0, 4.0, 7.0)),
        Vector3::new(0.5, 1.0, 0.3),
        tilt(0.2, 0.4, -0.1),
    );
    let mut marker = |body, name: &str, p: [f64; 3], o| {
        b.add_marker_at(body, name, Vector3::from(p), o).unwrap()
    };
    let m01a = marker(b0, "m01a", [0.6, 0.05, 0.0], tilt(0.3, 0.0, 0.1));
    let m01b = marker(b1, "m01b", [0.6, 0.05, 0.0], tilt(0.3, 0.0, 0.1));
    let m12a = marker(b1, "m12a", [1.1, 0.3, 0.1], UnitQuaternion::identity());
    let m12b = marker(b2, "m12b", [0.6, 0.8, 0.25], UnitQuaternion::identity());
    let m02a = marker(b0, "m02a", [0.1, 0.2, -0.1], UnitQuaternion::identity());
    let m02b = marker(b2, "m02b", [0.4, 0.9, 0.4], UnitQuaternion::identity());
    let m20a = marker(b2, "m20a", [0.3, 0.6, 0.2], tilt(0.0, 0.2, 0.0));
    let m20b = marker(b0, "m20b", [0.3, 0.6, 0.2], tilt(0.0, 0.2, 0.0));
    let f = factor;
    let rubber = PiecewiseLinear::new(
        &[-0.02, -0.005, 0.0, 0.005, 0.02],
        &[-6e3 * f, -5e2 * f, 0.0, 5e2 * f, 6e3 * f],
    )
    .unwrap();
    let mut bushing = BushingParams::linear(
        [1e5 * f, 2e5 * f, 3e5 * f],
        [0.0; 3],
        [1e4 * f, 2e4 * f, 3e4 * f],
        [0.0; 3],
    );
    bushing.stiffness_n_per_m[1] = Characteristic::Table(rubber.clone());
    bushing.rotational_stiffness_nm_per_rad[2] = Characteristic::Table(
        PiecewiseLinear::new(&[-0.1, 0.0, 0.1], &[-3e3 * f, 0.0, 2e3 * f]).unwrap(),
    );
    bushing.preload_force_n = Vector3::new(200.0, -100.0, 300.0);
    bushing.preload_moment_nm = Vector3::new(10.0, 0.0, -20.0);
    b.add_bushing("bushing", m01a, m01b, bushing).unwrap();
    b.add_spring_damper(
        "spring",
        m12a,
        m12b,
        SpringDamperParams {
            free_length_m: 0.6,
            stiffness_n_per_m: Characteristic::Table(rubber),
            damping_n_s_per_m: 0.0,
            preload_n: 50.0,
        },
    )
    .unwrap();
    b.add_traction_rod(
        "rod",
        m02a,
        m02b,
        TractionRodParams {
            axial_stiffness_n_per_m: (5e4 * f).into(),
            axial_damping_n_s_per_m: 0.0,
            free_length_m: None,
        },
    )
    .unwrap();
    b.add_air_spring(
        "air",
        m20a,
        m20b,
        AirSpringParams {
            stiffness_n_per_m: [(2e4 * f).into(), (3e4 * f).into(), (8e4 * f).into()],
            damping_n_s_per_m: [0.0; 3],
            rotational_stiffness_nm_per_rad: [500.0 * f, 600.0 * f, 0.0],
            preload_force_n: Vector3::new(0.0, 0.0, 400.0),
        },
    )
    .unwrap();
    (b.build().unwrap(), [b0, b1, b2])
}

/// A state with every body moving and spinning.
pub fn moving_state(system: &MultibodySystem, bodies: [BodyId; 3]) -> Vec<f64> {
    let mut y = system.initial_state();
    let velocities = [
        ([0.05, -0.02, 0.03], [0.3, -0.2, 0.5]),
        ([-0.04, 0.06, 0.01], [-0.4, 0.1, 0.2]),
        ([0.02, 0.03, -0.05], [0.2, 0.6, -0.3]),
    ];
    for (body, (v, w)) in bodies.iter().zip(velocities) {
        system.set_body_velocity(&mut y, *body, Vector3::from(v), Vector3::from(w));
    }
    y
}

/// Largest |ΔE|/E, |ΔP| and |ΔH|/|H| along a run of `integrator` over 100 reference periods.
fn drifts<I: Integrator>(integrator: &mut I, output_interval_s: f64) -> (f64, f64, f64, f64) {
    let (mut system, bodies) = floating_triplet();
    let y0 = moving_state(&system, bodies);
    let energy = |sys: &mut MultibodySystem, y: &[f64]| {
        sys.kinetic_energy_j(y) + sys.elastic_potential_j(y).expect("state length")
    };
    let e0 = energy(&mut system, &y0);
    assert!(e0 > 1.5 * system.kinetic_energy_j(&y0), "the elastic energy takes part");
    let (p0, h0) = system.momentum(&y0);
    let p_scale: f64 = bodies
        .iter()
        .map(|&b| system.body_mass_kg(b) * system.body_velocity(&y0, b).0.norm())
        .sum();
    let (mut max_e, mut max_p, mut max_h) = (0.0f64, 0.0f64, 0.0f64);
    let started = std::time::Instant::now();
    simulate(&mut system, integrator, &y0, 100.0 * PERIOD_S, output_interval_s, |sys, _, y| {
        let (p, h) = sys.momentum(y);
        max_e = max_e.max((energy(sys, y) - e0).abs() / e0);
        max_p = max_p.max((p - p0).norm());
        max_h = max_h.max((h - h0).norm() / h0.norm());
    })
    .expect("the undamped run stays bounded");
    eprintln!(
        "  ({} steps, {:.2} s wall)",
        integrator.stats().steps,
        started.elapsed().as_secs_f64()
    );
    (max_e, max_p, max_h, p_scale)
}

/// Reference period: the 100 kg body on the softest 1e5 N/m axis, 2π√(m/k) ≈ 0.2 s.
const PERIOD_S: f64 = 0.198_691_765_315_922_1;

#[test]
fn undamped_free_system_conserves_energy_and_momenta_over_100_periods() {
    assert!((PERIOD_S - 2.0 * std::f64::consts::PI * (100.0f64 / 1e5).sqrt()).abs() < 1e-15);
    // RK4 at two steps: the fastest mode has ω = 168 rad/s (modal analysis of this system),
    // so ω·h = 0.067 and 0.034.
    let mut results = Vec::new();
    for step_s in [4e-4, 2e-4] {
        let mut rk4 = Rk4::new(39, &Rk4Config { step_s }).unwrap();
        let (e, p, h, p_scale) = drifts(&mut rk4, step_s);
        eprintln!("RK4 h = {step_s} s: |ΔE|/E = {e:.3e}, |ΔP| = {p:.3e}, |ΔH|/|H| = {h:.3e}");
        // RK4 preserves linear invariants exactly (Σ m v̇ = Σ F = 0 in every stage): the
        // linear momentum changes by round-off only.
        assert!(p <= 1e-12 * p_scale, "linear momentum drift {p} at h = {step_s}");
        results.push((e, h));
    }
    // A non-conservative element law would leave a drift that tends to a non-zero constant as
    // h → 0; here it shrinks with h, so it is the integrator's. The tables' kinks (slope jumps
    // crossed ~4 times per period) limit RK4 to second order locally, so halving h divides the
    // energy drift by ≈ 4 (measured 4.2) and the smooth-dominated angular momentum one by
    // ≈ 2⁴ (measured 14.5); require at least 3 (order ≥ 1.6) for both.
    assert!(results[1].0 < results[0].0 / 3.0, "energy drift does not converge: {results:?}");
    assert!(
        results[1].1 < results[0].1 / 3.0,
        "angular momentum drift does not converge: {results:?}"
    );
    // Bounds for h = 2e-4 s (measured 1.6e-4 and 4.6e-8; bounds ≈ ×3).
    assert!(results[1].0 < RK4_ENERGY_DRIFT_BOUND, "RK4 energy drift {}", results[1].0);
    assert!(results[1].1 < RK4_MOMENTUM_DRIFT_BOUND, "RK4 H drift {}", results[1].1);

    // DOPRI5 (5th order, error control per step): drift set by the tolerance.
    let mut dopri = Dopri5::new(39, &Dopri5Config::with_tolerances(1e-9, 1e-12)).unwrap();
    let (e, p, h, p_scale) = drifts(&mut dopri, 1e-3);
    eprintln!("DOPRI5 rtol 1e-9: |ΔE|/E = {e:.3e}, |ΔP| = {p:.3e}, |ΔH|/|H| = {h:.3e}");
    // Runge–Kutta methods preserve linear invariants in the accepted steps; the dense output
    // combines the same stages, so this holds at the output points as well.
    assert!(p <= 1e-12 * p_scale, "DOPRI5 linear momentum drift {p}");
    assert!(e < DOPRI5_DRIFT_BOUND && h < DOPRI5_DRIFT_BOUND, "DOPRI5 drift E {e}, H {h}");

    // TR-BDF2 (second order, L-stable) needs ~8·10⁵ steps at rtol 1e-8 here (≈ 100 s in the
    // test profile), and at rtol 1e-4 its step control fails at the first table kink; it runs
    // only with MONORAIL_SLOW_TESTS=1. Its drift on the (stiffness-free) torque-free body is
    // checked by default in `torque_free`.
    if std::env::var_os("MONORAIL_SLOW_TESTS").is_some() {
        let mut trbdf2 = TrBdf2::new(39, &TrBdf2Config::with_tolerances(1e-8, 1e-10)).unwrap();
        let (e, p, h, p_scale) = drifts(&mut trbdf2, 1e-3);
        eprintln!("TR-BDF2 rtol 1e-8: |ΔE|/E = {e:.3e}, |ΔP| = {p:.3e}, |ΔH|/|H| = {h:.3e}");
        // Newton iterations stop at a tolerance, so linear invariants hold only to that level
        // (measured 1e-10 of the momentum scale).
        assert!(p <= 1e-8 * p_scale, "TR-BDF2 linear momentum drift {p}");
        // Measured 1.5e-6 (E) and 4.9e-5 (H).
        assert!(e < 5e-6 && h < 1.5e-4, "TR-BDF2 drift E {e}, H {h}");
    }
}

/// Stated drift bounds (relative, over 100 periods); see the test for how they were set.
const RK4_ENERGY_DRIFT_BOUND: f64 = 5e-4;
const RK4_MOMENTUM_DRIFT_BOUND: f64 = 1.5e-7;
/// DOPRI5 at rtol 1e-9: measured 1.9e-6 (E), 8.5e-9 (H).
const DOPRI5_DRIFT_BOUND: f64 = 6e-6;
