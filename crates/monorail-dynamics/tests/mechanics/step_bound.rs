//! The explicit step bound: an upper bound of the fastest eigenvalue that scales with the
//! stiffness, and a step from it that RK4 integrates stably.

use monorail_dynamics::{
    EquilibriumConfig, MultibodySystem, OdeSystem, RK4_STABILITY_RADIUS, Rk4, Rk4Config,
    rk4_stable_step_s,
};

use crate::{
    conservation::{floating_triplet, floating_triplet_stiffened},
    support::{hanging_car, simulate},
};

fn fastest_eigenvalue_rad_per_s(system: &mut MultibodySystem) -> f64 {
    let y = system.initial_state();
    let report = system.modal_analysis(0.0, &y).unwrap();
    report.modes.iter().map(|m| m.natural_frequency_hz).fold(0.0, f64::max)
        * 2.0
        * std::f64::consts::PI
}

/// Largest |state| over a 2 s RK4 run at `step_s` from a perturbed nominal state, relative to
/// the perturbation.
fn growth(system: &mut MultibodySystem, step_s: f64) -> f64 {
    let config = EquilibriumConfig::relative_to_weight(system, 1e-10);
    let reference = system.static_equilibrium(0.0, &system.initial_state(), &config).unwrap().state;
    let mut y0 = reference.clone();
    y0[7] += 0.01; // 1 cm/s on the first body
    let mut rk4 = Rk4::new(y0.len(), &Rk4Config { step_s }).unwrap();
    let mut largest = 0.0f64;
    let result = simulate(system, &mut rk4, &y0, 2.0, step_s, |_, _, y| {
        let offset = y.iter().zip(&reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        largest = largest.max(offset);
    });
    if result.is_err() { f64::INFINITY } else { largest / 0.01 }
}

#[test]
fn step_bound_is_above_the_fastest_eigenvalue_and_scales_with_stiffness() {
    for (name, mut system) in [("hanging car", hanging_car().0), ("triplet", floating_triplet().0)]
    {
        let bound = system.explicit_step_bound();
        let fastest = fastest_eigenvalue_rad_per_s(&mut system);
        eprintln!(
            "{name}: bound {:.1} rad/s, fastest mode {fastest:.1} rad/s, limited by {:?}",
            bound.max_eigenvalue_rad_per_s,
            bound.limiting_element.map(|e| system.element_name(e))
        );
        // An upper bound (Gershgorin), and not uselessly loose: within a factor 4.
        assert!(bound.max_eigenvalue_rad_per_s >= fastest, "{name}: bound below the fastest mode");
        assert!(bound.max_eigenvalue_rad_per_s <= 4.0 * fastest, "{name}: bound too loose");
    }
}

#[test]
fn step_from_the_bound_is_stable_and_a_longer_one_is_not() {
    let (mut system, _) = hanging_car();
    let bound = system.explicit_step_bound();
    let stable_step = rk4_stable_step_s(bound.max_eigenvalue_rad_per_s, 1.0).unwrap();
    let fastest = fastest_eigenvalue_rad_per_s(&mut system);
    // Damped system released with a 1 cm/s kick: every state offset stays of the order of the
    // kick (momentum exchange may speed up a lighter body a little), never grows.
    let g = growth(&mut system, stable_step);
    assert!(g < 10.0, "RK4 at the bounded step grew by {g}");
    // Beyond RK4's stability limit for the fastest mode the run blows up (or hits non-finite).
    let unstable_step = 1.3 * 2.0 * 2f64.sqrt() / fastest;
    let g = growth(&mut system, unstable_step);
    assert!(g > 1e3, "RK4 beyond the limit should diverge, grew by {g}");
    assert!(RK4_STABILITY_RADIUS < 2.0 * 2f64.sqrt());
}

#[test]
fn ten_times_stiffer_gives_a_root_ten_times_higher_bound() {
    // Without damping the bound is √(2K/m)-type in every row, so scaling every stiffness
    // (linear and tabulated) by 10 must scale it by exactly √10 (up to round-off).
    let system = floating_triplet_stiffened(1.0).0;
    let base = system.explicit_step_bound();
    let stiff = floating_triplet_stiffened(10.0).0.explicit_step_bound();
    let ratio = stiff.max_eigenvalue_rad_per_s / base.max_eigenvalue_rad_per_s;
    assert!((ratio - 10f64.sqrt()).abs() < 1e-12, "ratio {ratio}");
    assert_eq!(stiff.limiting_body, base.limiting_body);
    assert_eq!(system.n_states(), 39);
}
