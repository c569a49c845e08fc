//! Proptest strategies for valid tyre parameters and kinematics (feature `proptest`), in the
//! manner of nalgebra's `proptest-support`: dependents can generate tyres for their own
//! property tests.

use proptest::prelude::*;

use crate::{
    kinematics::ContactKinematics,
    params::{CombinedSlip, CorneringStiffnessLaw, LateralLaw, TyreParams},
};

/// Any lateral law.
pub fn lateral_law() -> impl Strategy<Value = LateralLaw> {
    prop_oneof![Just(LateralLaw::Fiala), Just(LateralLaw::Paper)]
}

/// Any combined-slip treatment.
pub fn combined_slip() -> impl Strategy<Value = CombinedSlip> {
    prop_oneof![Just(CombinedSlip::Independent), Just(CombinedSlip::FrictionEllipse)]
}

/// Constant or load-proportional cornering stiffness (nominal load 1 kN–50 kN).
pub fn cornering_stiffness_law() -> impl Strategy<Value = CorneringStiffnessLaw> {
    prop_oneof![
        Just(CorneringStiffnessLaw::Constant),
        (1.0e3..5.0e4_f64)
            .prop_map(|nominal_load_n| CorneringStiffnessLaw::LoadProportional { nominal_load_n }),
    ]
}

/// Valid [`TyreParams`] spanning rubber tyres from small guide rollers to running tyres:
/// k_z 10⁵–10⁷ N/m, d_z 0–10⁴ N·s/m, c_x 10⁴–10⁶ N, C_α 10⁴–10⁶ N/rad, 0.1 ≤ μ1 ≤ μ0 ≤ 1.5,
/// R 0.1–0.6 m, H 0.05–0.4 m, v_min 0.05–1 m/s, any law and option.
pub fn tyre_params() -> impl Strategy<Value = TyreParams> {
    (
        (1.0e5..1.0e7_f64, 0.0..1.0e4_f64, 1.0e4..1.0e6_f64, 1.0e4..1.0e6_f64),
        (0.1..1.5_f64, 0.0..=1.0_f64),
        (0.1..0.6_f64, 0.05..0.4_f64, 0.05..1.0_f64),
        (lateral_law(), cornering_stiffness_law(), combined_slip()),
    )
        .prop_map(|(stiff, friction, geometry, options)| {
            let (kz, dz, cx, c_alpha) = stiff;
            let (static_friction, dynamic_fraction) = friction;
            let (radius_m, width_m, low_speed_guard_m_per_s) = geometry;
            let (lateral_law, cornering_stiffness_law, combined_slip) = options;
            TyreParams {
                radial_stiffness_n_per_m: kz,
                radial_damping_n_s_per_m: dz,
                longitudinal_slip_stiffness_n: cx,
                cornering_stiffness_n_per_rad: c_alpha,
                static_friction,
                // μ1 ∈ [0.1, μ0]: a fraction of the way from 0.1 to μ0.
                dynamic_friction: 0.1 + (static_friction - 0.1) * dynamic_fraction,
                radius_m,
                width_m,
                low_speed_guard_m_per_s,
                lateral_law,
                cornering_stiffness_law,
                combined_slip,
            }
        })
}

/// Contact kinematics in and out of contact: δ −5…50 mm, δ̇ ±2 m/s, v_x ±40 m/s, v_y ±5 m/s,
/// ω ±200 rad/s (standstill and reversing included).
pub fn contact_kinematics() -> impl Strategy<Value = ContactKinematics> {
    (-0.005..0.05_f64, -2.0..2.0_f64, -40.0..40.0_f64, -5.0..5.0_f64, -200.0..200.0_f64).prop_map(
        |(deflection_m, deflection_rate_m_per_s, v_x, v_y, spin_rad_per_s)| ContactKinematics {
            deflection_m,
            deflection_rate_m_per_s,
            rolling_velocity_m_per_s: v_x,
            axial_velocity_m_per_s: v_y,
            spin_rad_per_s,
        },
    )
}
