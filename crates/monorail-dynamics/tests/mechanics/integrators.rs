//! RK4, DOPRI5 and TR-BDF2 agree on a nonlinear, damped multibody case.

use monorail_dynamics::{
    Dopri5, Dopri5Config, EquilibriumConfig, Integrator, Rk4, Rk4Config, TrBdf2, TrBdf2Config,
};
use nalgebra::Vector3;

use crate::support::{hanging_car, simulate};

/// The hanging car released from equilibrium with a lateral/roll kick that closes a bump stop
/// (gap 2 cm) and runs the lateral air-spring table past its kinks; body poses after 1 s.
fn final_positions<I: Integrator>(integrator: &mut I) -> Vec<Vector3<f64>> {
    let (mut system, bodies) = hanging_car();
    let config = EquilibriumConfig::relative_to_weight(&system, 1e-10);
    let mut y = system.static_equilibrium(0.0, &system.initial_state(), &config).unwrap().state;
    system.set_body_velocity(
        &mut y,
        bodies[0],
        Vector3::new(0.1, 0.8, 0.05),
        Vector3::new(0.3, 0.0, 0.1),
    );
    let mut max_lateral = 0.0f64;
    let end = simulate(&mut system, integrator, &y, 1.0, 0.01, |sys, _, y| {
        let (car, _) = sys.body_pose(y, bodies[0]);
        let (bogie, _) = sys.body_pose(y, bodies[1]);
        max_lateral = max_lateral.max((car.y - bogie.y).abs());
    })
    .unwrap();
    assert!(max_lateral > 0.02, "the bump stop must engage: lateral travel {max_lateral} m");
    bodies.iter().map(|&b| system.body_pose(&end, b).0).collect()
}

fn max_difference(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q).norm()).fold(0.0, f64::max)
}

#[test]
fn rk4_dopri5_and_trbdf2_agree_on_a_nonlinear_multibody_case() {
    let n = 39;
    let reference =
        final_positions(&mut Dopri5::new(n, &Dopri5Config::with_tolerances(1e-11, 1e-13)).unwrap());
    let rk4 = final_positions(&mut Rk4::new(n, &Rk4Config { step_s: 1e-4 }).unwrap());
    let trbdf2 =
        final_positions(&mut TrBdf2::new(n, &TrBdf2Config::with_tolerances(1e-7, 1e-9)).unwrap());
    let rk4_diff = max_difference(&rk4, &reference);
    let trbdf2_diff = max_difference(&trbdf2, &reference);
    eprintln!(
        "after 1 s: |RK4 − DOPRI5| = {rk4_diff:.3e} m, |TR-BDF2 − DOPRI5| = {trbdf2_diff:.3e} m"
    );
    // RK4 at h = 1e-4 s (ω_max·h ≈ 0.05): global error ~1e-9 m on smooth parts; the bump-stop
    // contact and table kinks are C⁰ in stiffness and cost orders. 1e-6 m bounds both.
    assert!(rk4_diff < 1e-6, "RK4 vs DOPRI5: {rk4_diff} m");
    // TR-BDF2 is second order; at rtol 1e-7 its global error on this 1 s run is ~1e-6 m.
    assert!(trbdf2_diff < 1e-4, "TR-BDF2 vs DOPRI5: {trbdf2_diff} m");
}
