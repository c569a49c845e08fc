//! Divergence: an unstable configuration stops with the limit error at the first step past the
//! limit, naming the quantity.

use monorail_dynamics::{
    BodyId, BodyParams, BushingParams, Characteristic, DivergenceLimits, DynamicsError,
    IntegrateConfig, MultibodySystem, PiecewiseLinear, Rk4, Rk4Config, SystemBuilder, integrate,
};
use nalgebra::{UnitQuaternion, Vector3};

const MASS_KG: f64 = 50.0;
const INERTIA_KG_M2: f64 = 2.0;
const NEGATIVE_STIFFNESS: f64 = 5e3;

/// A body on a bushing whose vertical (or roll) characteristic has negative slope: the
/// equilibrium at zero is unstable, x = x₀ cosh(λt) with λ = √(k/m).
fn unstable(roll: bool) -> MultibodySystem {
    let mut builder = SystemBuilder::new();
    builder.set_gravity(Vector3::zeros());
    let body = builder
        .add_body(BodyParams::new("body", MASS_KG, [INERTIA_KG_M2; 3], Vector3::zeros()))
        .unwrap();
    let i = builder
        .add_marker_at(BodyId::GROUND, "i", Vector3::zeros(), UnitQuaternion::identity())
        .unwrap();
    let j = builder.add_marker_at(body, "j", Vector3::zeros(), UnitQuaternion::identity()).unwrap();
    let softening =
        |k: f64| Characteristic::Table(PiecewiseLinear::new(&[-1.0, 1.0], &[k, -k]).unwrap());
    let mut params = BushingParams::linear([1e5; 3], [0.0; 3], [1e4; 3], [0.0; 3]);
    if roll {
        params.rotational_stiffness_nm_per_rad[0] = softening(NEGATIVE_STIFFNESS);
    } else {
        params.stiffness_n_per_m[2] = softening(NEGATIVE_STIFFNESS);
    }
    builder.add_bushing("soft", i, j, params).unwrap();
    let mut system = builder.build().unwrap();
    system.set_divergence_limits(DivergenceLimits {
        max_displacement_m: 0.1,
        max_rotation_rad: 0.1,
        max_speed_m_per_s: f64::INFINITY,
        max_angular_speed_rad_per_s: f64::INFINITY,
    });
    system
}

fn run(system: &mut MultibodySystem, y0: &[f64], step_s: f64) -> DynamicsError {
    let mut rk4 = Rk4::new(y0.len(), &Rk4Config { step_s }).unwrap();
    let config = IntegrateConfig {
        t_start_s: 0.0,
        t_end_s: 100.0,
        output_interval_s: 0.01,
        wall_clock_budget: None,
        max_steps: None,
    };
    integrate(system, &mut rk4, y0, &config, &mut |_: &mut MultibodySystem, _: f64, _: &[f64]| {})
        .unwrap_err()
}

#[test]
fn unstable_translation_stops_at_the_displacement_limit() {
    let mut system = unstable(false);
    let mut y = system.initial_state();
    y[2] = 1e-3;
    let step_s = 1e-3;
    // Crossing time of x₀ cosh(λt) = 0.1 m: t* = acosh(100)/λ ≈ 0.53 s (of a 100 s run).
    let lambda = (NEGATIVE_STIFFNESS / MASS_KG).sqrt();
    let crossing_s = (0.1f64 / 1e-3).acosh() / lambda;
    match run(&mut system, &y, step_s) {
        DynamicsError::StateLimitExceeded { time_s, quantity, value, limit } => {
            assert_eq!(quantity, "body displacement");
            assert!(value > limit && limit == 0.1);
            // Stopped at the first accepted step past the crossing (RK4's phase error at
            // λh = 0.01 is ~1e-10 of t*, far inside one step).
            assert!(
                time_s >= crossing_s && time_s <= crossing_s + step_s,
                "t = {time_s} vs {crossing_s}"
            );
        }
        other => panic!("expected the displacement limit, got {other:?}"),
    }
}

#[test]
fn unstable_rotation_stops_at_the_rotation_limit() {
    let mut system = unstable(true);
    let mut y = system.initial_state();
    let body = BodyId::from_free_index(0);
    system.set_body_pose(
        &mut y,
        body,
        Vector3::zeros(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 1e-3),
    );
    let step_s = 1e-3;
    // The rotational law is 2 sin(φ/2) per axis, so the moment is k·sin φ here instead of k·φ;
    // below the 0.1 rad limit that slows the growth by < φ²/6 ≈ 0.2 %; λ = √(k/I) = 50 rad/s.
    let lambda = (NEGATIVE_STIFFNESS / INERTIA_KG_M2).sqrt();
    let crossing_s = (0.1f64 / 1e-3).acosh() / lambda;
    match run(&mut system, &y, step_s) {
        DynamicsError::StateLimitExceeded { time_s, quantity, value, limit } => {
            assert_eq!(quantity, "body rotation");
            assert!(value > limit);
            assert!(
                (time_s - crossing_s).abs() <= 2e-3 * crossing_s + step_s,
                "t = {time_s} vs {crossing_s}"
            );
        }
        other => panic!("expected the rotation limit, got {other:?}"),
    }
}
