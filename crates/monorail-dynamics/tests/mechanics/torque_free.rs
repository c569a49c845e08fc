//! Torque-free rigid body: angular momentum and energy are conserved; spin about the
//! intermediate principal axis is unstable, about the major and minor axes stable.

use monorail_dynamics::{
    BodyParams, Dopri5, Dopri5Config, Integrator, MultibodySystem, Rk4, Rk4Config, SystemBuilder,
    TrBdf2, TrBdf2Config,
};
use nalgebra::Vector3;

use crate::support::{rk4_run, simulate};

const INERTIA: [f64; 3] = [10.0, 20.0, 30.0];
const SPIN_RAD_PER_S: f64 = 5.0;

fn free_body() -> MultibodySystem {
    let mut builder = SystemBuilder::new();
    builder.set_gravity(Vector3::zeros());
    builder.add_body(BodyParams::new("top", 3.0, INERTIA, Vector3::new(1.0, 2.0, 3.0))).unwrap();
    builder.build().unwrap()
}

/// Spins about body axis `axis` with a 1 mrad-scale perturbation on the others for 20 s;
/// returns (largest angle between the spin axis and its start, min of the spin component,
/// largest relative drift of H and of the energy).
fn spin(axis: usize) -> (f64, f64, f64, f64) {
    let mut system = free_body();
    let body = monorail_dynamics::BodyId::from_free_index(0);
    let mut y = system.initial_state();
    let mut omega = Vector3::new(1e-3, -2e-3, 1.5e-3) * SPIN_RAD_PER_S;
    omega[axis] = SPIN_RAD_PER_S;
    system.set_body_velocity(&mut y, body, Vector3::new(0.1, 0.0, -0.2), omega);
    let (_, h0) = system.momentum(&y);
    let e0 = system.kinetic_energy_j(&y);
    // Spin angular momentum about the centre of mass (the orbital part r × m v is constant
    // too, but would tilt the reference direction).
    let spin_momentum = |sys: &MultibodySystem, y: &[f64]| {
        let (_, q) = sys.body_pose(y, body);
        let (_, w) = sys.body_velocity(y, body);
        q * (sys.body_inertia_kg_m2(body) * w)
    };
    let spin0 = spin_momentum(&system, &y);
    let (mut max_angle, mut min_spin, mut max_h, mut max_e) =
        (0.0f64, f64::INFINITY, 0.0f64, 0.0f64);
    // ω·h = 5e-3: RK4 error per step ~ (ωh)⁵/120 ~ 3e-14.
    rk4_run(&mut system, &y, 1e-3, 20_000, |probe, _, y| {
        let (_, w) = probe.body_velocity(y, body);
        let (_, h) = probe.momentum(y);
        // The body axis that started along ω, in ground axes, against the fixed H direction.
        let (_, q) = probe.body_pose(y, body);
        let axis_world = q * Vector3::ith(axis, 1.0);
        max_angle = max_angle.max(axis_world.angle(&spin0));
        min_spin = min_spin.min(w[axis]);
        max_h = max_h.max((h - h0).norm() / h0.norm());
        max_e = max_e.max((probe.kinetic_energy_j(y) - e0).abs() / e0);
    });
    (max_angle, min_spin, max_h, max_e)
}

#[test]
fn intermediate_axis_spin_is_unstable() {
    let (max_angle, min_spin, max_h, max_e) = spin(1);
    // Growth rate ω√((I₃−I₂)(I₂−I₁)/(I₁I₃)) = 2.9 rad/s: the 1e-3 perturbation reaches O(1)
    // in ≈ 2.4 s, and the body flips (the spin component reverses) within the 20 s.
    assert!(max_angle > 2.5, "intermediate axis stayed within {max_angle} rad");
    assert!(min_spin < -0.9 * SPIN_RAD_PER_S, "no flip: min spin {min_spin}");
    // Conservation holds through the tumbling: 2e4 steps × ~1e-14 per step.
    assert!(max_h < 1e-9, "angular momentum drift {max_h}");
    assert!(max_e < 1e-9, "energy drift {max_e}");
}

#[test]
fn major_and_minor_axis_spins_are_stable() {
    for axis in [0, 2] {
        let (max_angle, min_spin, max_h, max_e) = spin(axis);
        // Linear theory (elliptic polhode of the perturbation ω⊥): the largest angle between
        // the axis and H is 6.6e-3 rad for the minor and 1.5e-3 rad for the major axis; 0.02 rad
        // leaves a factor 3 and is still two orders below the intermediate-axis excursion.
        assert!(max_angle < 0.02, "axis {axis} wandered {max_angle} rad");
        assert!(min_spin > 0.99 * SPIN_RAD_PER_S, "axis {axis}: spin fell to {min_spin}");
        assert!(max_h < 1e-9 && max_e < 1e-9, "axis {axis}: drift H {max_h}, E {max_e}");
    }
}

/// Drift of |H| and E over 100 spin periods (2π/ω ≈ 1.26 s) of the tumbling intermediate-axis
/// spin, for one integrator.
fn tumbling_drift<I: Integrator>(integrator: &mut I) -> (f64, f64) {
    let mut system = free_body();
    let body = monorail_dynamics::BodyId::from_free_index(0);
    let mut y = system.initial_state();
    system.set_body_velocity(
        &mut y,
        body,
        Vector3::zeros(),
        Vector3::new(0.01, SPIN_RAD_PER_S, 0.02),
    );
    let (_, h0) = system.momentum(&y);
    let e0 = system.kinetic_energy_j(&y);
    let (mut max_h, mut max_e) = (0.0f64, 0.0f64);
    let period_s = 2.0 * std::f64::consts::PI / SPIN_RAD_PER_S;
    simulate(&mut system, integrator, &y, 100.0 * period_s, 0.01, |sys, _, y| {
        max_h = max_h.max((sys.momentum(y).1 - h0).norm() / h0.norm());
        max_e = max_e.max((sys.kinetic_energy_j(y) - e0).abs() / e0);
    })
    .unwrap();
    (max_h, max_e)
}

#[test]
fn every_integrator_conserves_momentum_and_energy_of_a_tumbling_body_over_100_periods() {
    let (h, e) = tumbling_drift(&mut Rk4::new(13, &Rk4Config { step_s: 1e-3 }).unwrap());
    eprintln!("RK4 h = 1e-3 s: |ΔH|/|H| = {h:.2e}, |ΔE|/E = {e:.2e}");
    // ω·h = 5e-3: measured 1e-11 (H) and 5e-13 (E); bound 1e-8.
    assert!(h < 1e-8 && e < 1e-8, "RK4: H {h}, E {e}");
    let (h, e) =
        tumbling_drift(&mut Dopri5::new(13, &Dopri5Config::with_tolerances(1e-9, 1e-12)).unwrap());
    eprintln!("DOPRI5 rtol 1e-9: |ΔH|/|H| = {h:.2e}, |ΔE|/E = {e:.2e}");
    // Measured 2.5e-9 and 3.4e-9 (rtol 1e-9 per step, errors partly cancel): bound 1e-8.
    assert!(h < 1e-8 && e < 1e-8, "DOPRI5: H {h}, E {e}");
    let (h, e) =
        tumbling_drift(&mut TrBdf2::new(13, &TrBdf2Config::with_tolerances(1e-7, 1e-10)).unwrap());
    eprintln!("TR-BDF2 rtol 1e-7: |ΔH|/|H| = {h:.2e}, |ΔE|/E = {e:.2e}");
    // Second order with numerical dissipation; measured 2.3e-5 for both: bound 1e-4.
    assert!(h < 1e-4 && e < 1e-4, "TR-BDF2: H {h}, E {e}");
}
