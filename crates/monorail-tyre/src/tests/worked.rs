//! Worked examples computed by hand (arithmetic in the comments), on the SAFEGE driving tyre:
//! R = 0.43 m, H = 0.25 m, k_z = 1.2e6 N/m, d_z = 2e3 N·s/m, c_x = 4e5 N, C_α = 2e5 N/rad,
//! μ0 = 0.7, μ1 = 0.6, v_min = 0.5 m/s.
//!
//! Tolerances: the hand results are carried to ~10 significant digits, so 1e-9 relative covers
//! the rounding of the comment's arithmetic; where the result is an exact product of short
//! decimals the tolerance is a few ulps of the value.

use approx::assert_relative_eq;

use crate::{
    ContactKinematics, LateralLaw, Slip, Tyre, TyreParams, contact_patch_area,
    contact_patch_length, wear_power_per_area,
};

fn driving_tyre() -> Tyre {
    Tyre::new(TyreParams::safege_driving_wheel()).expect("the default driving tyre is valid")
}

#[test]
fn radial_force_is_spring_plus_damper_and_never_pulls() {
    let tyre = driving_tyre();
    // 1.2e6·0.029 + 2e3·0.1 = 34 800 + 200 = 35 000 N.
    assert_relative_eq!(tyre.radial_force(0.029, 0.1), 35_000.0, max_relative = 1e-14);
    // Rebounding fast: 1.2e6·0.001 + 2e3·(−1) = 1200 − 2000 = −800 N → clamped to 0.
    assert_eq!(tyre.radial_force(0.001, -1.0), 0.0);
    // Out of contact, even while approaching fast: 0.
    assert_eq!(tyre.radial_force(-0.001, 5.0), 0.0);
    assert_eq!(tyre.radial_force(0.0, 5.0), 0.0);
}

/// δ = 0.03 m (R_e = 0.43 − 0.03 = 0.40 m), v_x = 20 m/s, ω = 51 rad/s, v_y = −0.2 m/s.
fn running_kinematics() -> ContactKinematics {
    ContactKinematics {
        deflection_m: 0.03,
        deflection_rate_m_per_s: 0.0,
        rolling_velocity_m_per_s: 20.0,
        axial_velocity_m_per_s: -0.2,
        spin_rad_per_s: 51.0,
    }
}

#[test]
fn running_tyre_full_evaluation() {
    let tyre = driving_tyre();
    let f = tyre.forces(&running_kinematics());
    // Slip: ω·R_e = 51·0.40 = 20.4 m/s; s_x = (20.4 − 20)/20 = 0.02; s_y = −0.2/20 = −0.01.
    assert_relative_eq!(f.effective_rolling_radius_m, 0.40, max_relative = 1e-14);
    assert_relative_eq!(f.sx, 0.02, max_relative = 1e-12);
    assert_relative_eq!(f.sy, -0.01, max_relative = 1e-14);
    // F_r = 1.2e6·0.03 = 36 000 N.
    assert_relative_eq!(f.radial_force_n, 36_000.0, max_relative = 1e-14);
    // s = √(0.02² + 0.01²) = √0.0005 = 0.02236068; μ = 0.7 − 0.1·0.02236068 = 0.6977639320;
    // μF_r = 25 119.50155 N.
    assert_relative_eq!(f.friction_coefficient, 0.697_763_932_023, max_relative = 1e-9);
    // s* = 25 119.50155/(2·4e5) = 0.0313994 > 0.02: linear branch, F_x = 4e5·0.02 = 8000 N.
    assert_relative_eq!(f.rolling_force_n, 8000.0, max_relative = 1e-12);
    // Lateral: x = 2e5·0.01/(3·25 119.50155) = 2000/75 358.50466 = 0.02653980475;
    // H = 0.97346019525, H³ = 0.92247497585, 1 − H³ = 0.07752502415;
    // |F_y| = 25 119.50155·0.07752502415 = 1947.389965 N, sign opposite to s_y < 0: +.
    assert_relative_eq!(f.axial_force_n, 1_947.389_965, max_relative = 1e-9);
    // M_z = μF·W·x·H³·sign(s_y) = 25 119.50155·0.25·0.02653980475·0.92247497585·(−1)
    //     = −153.7458293 N·m.
    assert_relative_eq!(f.aligning_moment_n_m, -153.745_829_307, max_relative = 1e-9);
    // Spin torque −F_x·R_e = −8000·0.40 = −3200 N·m (the surface slows the over-spinning wheel).
    assert_relative_eq!(f.spin_torque_n_m, -3200.0, max_relative = 1e-12);
    // Eq. (26): L = 2√(0.03·(2·0.43 − 0.03)) = 2√0.0249 = 0.3155946768 m;
    // A = 0.25·L = 0.0788986692 m².
    let area_m2 = tyre.contact_patch_area(0.03);
    assert_relative_eq!(area_m2, 0.078_898_669_190, max_relative = 1e-9);
    // Eq. (25): (|8000·0.02| + |1947.389965·(−0.01)|)/0.0788986692 = (160 + 19.47389965)/
    // 0.0788986692 = 2274.739251 N/m².
    assert_relative_eq!(f.wear_power_per_area(area_m2), 2_274.739_251, max_relative = 1e-9);
}

#[test]
fn paper_law_on_the_same_contact() {
    // Same contact, paper law: 1 − h² with h = H = 0.97346019525: h² = 0.94762474, so
    // 1 − h² = 0.05237526 and |F_y| = 25 119.50155·0.05237526 = 1315.640 N — less than the
    // standard 1947.39 N, since 1 − h² ≈ 2x against 1 − H³ ≈ 3x for small x (the 2/3 slope).
    let tyre = Tyre::new(TyreParams {
        lateral_law: LateralLaw::Paper,
        ..TyreParams::safege_driving_wheel()
    })
    .expect("valid");
    let f = tyre.forces(&running_kinematics());
    let x: f64 = 2000.0 / (3.0 * 25_119.501_552_810);
    let expected_n = 25_119.501_552_810 * (1.0 - (1.0 - x) * (1.0 - x));
    assert_relative_eq!(expected_n, 1315.640, max_relative = 1e-6);
    assert_relative_eq!(f.axial_force_n, expected_n, max_relative = 1e-12);
}

#[test]
fn standstill_spin_uses_the_low_speed_guard() {
    let tyre = driving_tyre();
    // Standing (v_x = 0) with the wheel spinning at 0.5 rad/s, δ = 0.03 (R_e = 0.40 m):
    // slip velocity ω·R_e − v_x = 0.2 m/s, divided by v_min = 0.5 m/s: s_x = 0.4 (no division
    // by zero); s_y = 0.
    let kin = ContactKinematics {
        deflection_m: 0.03,
        deflection_rate_m_per_s: 0.0,
        rolling_velocity_m_per_s: 0.0,
        axial_velocity_m_per_s: 0.0,
        spin_rad_per_s: 0.5,
    };
    let f = tyre.forces(&kin);
    assert_relative_eq!(f.sx, 0.4, max_relative = 1e-14);
    assert_eq!(f.sy, 0.0);
    // μ = 0.7 − 0.1·0.4 = 0.66; μF = 0.66·36 000 = 23 760 N; s* = 23 760/8e5 = 0.0297 < 0.4:
    // F_x = 23 760 − 23 760²/(4·0.4·4e5) = 23 760 − 564 537 600/640 000 = 23 760 − 882.09
    //     = 22 877.91 N.
    assert_relative_eq!(f.rolling_force_n, 22_877.91, max_relative = 1e-12);
    // A guard of v_min = 0.5 m/s and |v_x| = 0.3 m/s: still divides by 0.5 (continuous in v_x).
    let slow = tyre.slip(&ContactKinematics { rolling_velocity_m_per_s: 0.3, ..kin });
    // (0.5·0.40 − 0.3)/0.5 = (0.2 − 0.3)/0.5 = −0.2.
    assert_relative_eq!(slow.sx, -0.2, max_relative = 1e-12);
}

#[test]
fn contact_patch_geometry() {
    // L = 2√(δ(2R − δ)); R = 0.2, δ = 0.02: 2√(0.02·0.38) = 2√0.0076 = 0.1743559577 m.
    assert_relative_eq!(contact_patch_length(0.2, 0.02), 0.174_355_957_742, max_relative = 1e-9);
    // Area with H = 0.1 m: 0.01743559577 m².
    assert_relative_eq!(contact_patch_area(0.2, 0.1, 0.02), 0.017_435_595_774, max_relative = 1e-9);
    // Small δ: L → 2√(2Rδ); R = 0.43, δ = 1e-8: 2√(8.6e-9) = 1.854723699e-4 m (the δ² term is
    // 1e-16 against 8.6e-9, relative 6e-9 in the root: within 1e-8).
    assert_relative_eq!(contact_patch_length(0.43, 1e-8), 1.854_723_699e-4, max_relative = 1e-8);
    // δ = R gives the diameter 2R; δ > R is clamped to R.
    assert_relative_eq!(contact_patch_length(0.2, 0.2), 0.4, max_relative = 1e-15);
    assert_relative_eq!(contact_patch_length(0.2, 0.35), 0.4, max_relative = 1e-15);
    assert_relative_eq!(contact_patch_area(0.2, 0.1, 0.35), 0.04, max_relative = 1e-15);
    // Out of contact, and NaN: zero.
    for deflection_m in [0.0, -0.01, f64::NAN] {
        assert_eq!(contact_patch_length(0.2, deflection_m), 0.0);
        assert_eq!(contact_patch_area(0.2, 0.1, deflection_m), 0.0);
    }
}

#[test]
fn wear_index_counts_both_dissipations_and_skips_no_contact() {
    // (|1000·0.01| + |(−500)·0.02|)/0.01 = (10 + 10)/0.01 = 2000 N/m².
    assert_relative_eq!(wear_power_per_area(1000.0, 0.01, -500.0, 0.02, 0.01), 2000.0);
    // Signs do not matter: each term is a dissipation.
    assert_relative_eq!(wear_power_per_area(-1000.0, -0.01, 500.0, -0.02, 0.01), 2000.0);
    assert_eq!(wear_power_per_area(1000.0, 0.01, 500.0, 0.02, 0.0), 0.0);
}

#[test]
fn pure_rolling_has_no_tangential_force() {
    let tyre = driving_tyre();
    // ω = v_x/R_e = 20/0.40 = 50 rad/s, no sideslip: s_x = 0 to rounding (one multiplication
    // and one subtraction: a few ulps of 20 m/s over 20 m/s, i.e. ≤ 1e-15), so F_x ≤ 4e5·1e-15.
    let kin = ContactKinematics {
        spin_rad_per_s: 50.0,
        axial_velocity_m_per_s: 0.0,
        ..running_kinematics()
    };
    let f = tyre.forces(&kin);
    assert!(f.sx.abs() <= 1e-15, "s_x = {}", f.sx);
    assert!(f.rolling_force_n.abs() <= 4e5 * 1e-15);
    assert_eq!(f.axial_force_n, 0.0);
    assert_eq!(f.aligning_moment_n_m, 0.0);
}

#[test]
fn forces_from_slip_matches_forces_at_the_same_state() {
    // forces_from_slip(slip, F_r) is the tangential half of forces(): with the same slip and
    // F_r = k_z·δ (δ̇ = 0) the two agree exactly (same arithmetic, same R_e = R − F_r/k_z = R − δ).
    let tyre = driving_tyre();
    let kin = running_kinematics();
    let full = tyre.forces(&kin);
    let from_slip = tyre.forces_from_slip(Slip { sx: full.sx, sy: full.sy }, full.radial_force_n);
    assert_relative_eq!(from_slip.rolling_force_n, full.rolling_force_n, max_relative = 1e-15);
    assert_relative_eq!(from_slip.axial_force_n, full.axial_force_n, max_relative = 1e-15);
    assert_relative_eq!(from_slip.spin_torque_n_m, full.spin_torque_n_m, max_relative = 1e-14);
}
