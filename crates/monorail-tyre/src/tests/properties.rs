//! Property tests (proptest) over valid tyres (`crate::strategies`), slips and loads.

use proptest::prelude::*;

use crate::{
    CombinedSlip, ContactKinematics, CorneringStiffnessLaw, LateralLaw, Slip, Tyre, TyreParams,
    strategies,
};

/// A valid tyre from the exported strategy.
fn any_tyre() -> impl Strategy<Value = Tyre> {
    strategies::tyre_params().prop_map(|p| Tyre::new(p).expect("strategy yields valid params"))
}

/// A valid tyre with constant friction (μ1 = μ0), independent slips and the given law, so the
/// critical slips are explicit: s* = μF/(2c_x), s′ = 3μF/C_α.
fn constant_friction_tyre(law: LateralLaw) -> impl Strategy<Value = Tyre> {
    strategies::tyre_params().prop_map(move |p| {
        Tyre::new(TyreParams {
            dynamic_friction: p.static_friction,
            lateral_law: law,
            combined_slip: CombinedSlip::Independent,
            ..p
        })
        .expect("valid")
    })
}

/// Slips up to 2 (beyond full sliding) and loads up to 60 kN.
fn slip_and_load() -> impl Strategy<Value = (f64, f64, f64)> {
    (-2.0..2.0_f64, -2.0..2.0_f64, 1.0..6.0e4_f64)
}

proptest! {
    #[test]
    fn forces_are_odd_in_each_slip((sx, sy, load_n) in slip_and_load(), tyre in any_tyre()) {
        // μ depends on √(s_x² + s_y²), unchanged by either sign flip, and the magnitudes are
        // computed from |s|, so the symmetry holds exactly (bit for bit).
        let f = tyre.forces_from_slip(Slip { sx, sy }, load_n);
        let fx_flipped = tyre.forces_from_slip(Slip { sx: -sx, sy }, load_n);
        let fy_flipped = tyre.forces_from_slip(Slip { sx, sy: -sy }, load_n);
        prop_assert_eq!(fx_flipped.rolling_force_n, -f.rolling_force_n);
        prop_assert_eq!(fy_flipped.axial_force_n, -f.axial_force_n);
        prop_assert_eq!(fy_flipped.aligning_moment_n_m, -f.aligning_moment_n_m);
        // Each force opposes the contact-point sliding: F_x·s_x ≥ 0, F_y·s_y ≤ 0.
        prop_assert!(f.rolling_force_n * sx >= 0.0);
        prop_assert!(f.axial_force_n * sy <= 0.0);
    }

    #[test]
    fn each_force_is_bounded_by_mu_load((sx, sy, load_n) in slip_and_load(), tyre in any_tyre()) {
        let f = tyre.forces_from_slip(Slip { sx, sy }, load_n);
        let mu_load_n = f.friction_coefficient * load_n;
        // |F_x| < μF by construction, |F_y| = μF at saturation exactly; 1e-12 relative allows
        // the ellipse scaling's rounding (a few ulps).
        prop_assert!(f.rolling_force_n.abs() <= mu_load_n * (1.0 + 1e-12));
        prop_assert!(f.axial_force_n.abs() <= mu_load_n * (1.0 + 1e-12));
        // μ0 + (μ1 − μ0)·min(1, s) stays in [μ1, μ0] up to the rounding of one subtraction,
        // one multiply and one add: 4 ulps of μ0.
        let (mu0, mu1) = (tyre.params().static_friction, tyre.params().dynamic_friction);
        prop_assert!(f.friction_coefficient <= mu0 * (1.0 + 4.0 * f64::EPSILON));
        prop_assert!(f.friction_coefficient >= mu1 - 4.0 * f64::EPSILON * mu0);
    }

    #[test]
    fn friction_ellipse_bounds_the_resultant(
        (sx, sy, load_n) in slip_and_load(),
        params in strategies::tyre_params(),
    ) {
        let ellipse =
            Tyre::new(TyreParams { combined_slip: CombinedSlip::FrictionEllipse, ..params })
            .expect("valid");
        let independent =
            Tyre::new(TyreParams { combined_slip: CombinedSlip::Independent, ..params })
            .expect("valid");
        let f = ellipse.forces_from_slip(Slip { sx, sy }, load_n);
        let g = independent.forces_from_slip(Slip { sx, sy }, load_n);
        let mu_load_n = f.friction_coefficient * load_n;
        // The scaled resultant is μF to rounding (sqrt and one division: ≤ 1e-12 relative).
        let resultant_n = f.rolling_force_n.hypot(f.axial_force_n);
        prop_assert!(resultant_n <= mu_load_n * (1.0 + 1e-12));
        let independent_n = g.rolling_force_n.hypot(g.axial_force_n);
        if independent_n <= mu_load_n {
            // Inside the ellipse nothing changes.
            prop_assert_eq!(f.rolling_force_n, g.rolling_force_n);
            prop_assert_eq!(f.axial_force_n, g.axial_force_n);
        } else {
            // Outside, the direction is kept: the cross product vanishes to rounding
            // (products of magnitude ≤ (μF)², so 1e-12·(μF)²), and the length is μF.
            let cross = f.rolling_force_n * g.axial_force_n - f.axial_force_n * g.rolling_force_n;
            prop_assert!(cross.abs() <= 1e-12 * mu_load_n * independent_n);
            prop_assert!((resultant_n - mu_load_n).abs() <= 1e-12 * mu_load_n);
        }
    }

    #[test]
    fn longitudinal_force_is_c1_at_the_critical_slip(
        load_n in 100.0..6.0e4_f64,
        tyre in constant_friction_tyre(LateralLaw::Fiala),
    ) {
        let p = tyre.params();
        let cx = p.longitudinal_slip_stiffness_n;
        let mu_load_n = p.static_friction * load_n;
        let s_star = mu_load_n / (2.0 * cx);
        let fx = |sx: f64| tyre.forces_from_slip(Slip { sx, sy: 0.0 }, load_n).rolling_force_n;
        // Value: both branches give μF/2 at s*; across s*(1 ± 1e-9) the change is c_x·2e-9·s*
        // = μF·1e-9 (slope c_x), so 2e-9·μF bounds the jump including rounding (~1e-16·μF).
        let (below, above) = (fx(s_star * (1.0 - 1e-9)), fx(s_star * (1.0 + 1e-9)));
        prop_assert!((above - below).abs() <= 2e-9 * mu_load_n);
        prop_assert!((fx(s_star) - 0.5 * mu_load_n).abs() <= 1e-12 * mu_load_n);
        // Slope: one-sided difference quotients with step h = 1e-6·s* equal c_x. Above s*,
        // F'' = −4c_x²/(μF) at s*, so the quotient errs by |F''|h/2 = 2c_x·h/(μF)·c_x = 1e-6·c_x;
        // rounding adds ~1e-16·μF/h = 2e-10·c_x. Tolerance 2e-6·c_x.
        let h = 1e-6 * s_star;
        let slope_below = (fx(s_star) - fx(s_star - h)) / h;
        let slope_above = (fx(s_star + h) - fx(s_star)) / h;
        prop_assert!((slope_below - cx).abs() <= 2e-6 * cx, "below {} vs {}", slope_below, cx);
        prop_assert!((slope_above - cx).abs() <= 2e-6 * cx, "above {} vs {}", slope_above, cx);
    }

    #[test]
    fn forces_are_lipschitz_across_the_critical_slips_with_slip_dependent_friction(
        load_n in 100.0..6.0e4_f64,
        params in strategies::tyre_params(),
        law in strategies::lateral_law(),
    ) {
        // With μ1 < μ0 the crossovers s* = μ(s*)F/(2c_x) and s′ are implicit; instead of locating
        // them, walk a fine grid that must contain them and bound every step by the Lipschitz
        // constant. μ(s) is Lipschitz with constant (μ0 − μ1) (kink at s = 1 included).
        // Longitudinal: in the linear branch dF/ds = c_x; in the saturated one
        // dF/ds = μ′F(1 − μF/(2sc_x)) + (μF)²/(4s²c_x) ≤ (μ0 − μ1)F + c_x, since μF ≤ 2sc_x there.
        // Lateral: |F_y| = μF·g(x), x = C_α s/(3μF), 0 ≤ g′ ≤ 3 (standard) or 2 (paper), so
        // |dF/ds| ≤ (μ0 − μ1)F·g + μF·g′·|dx/ds| ≤ (μ0 − μ1)F + C_α(1 + s(μ0 − μ1)/μ1).
        // A jump at a crossover would exceed these by orders of magnitude; 1e-6 relative slack
        // plus 1e-12·μ0F absorbs rounding.
        let tyre = Tyre::new(TyreParams {
            lateral_law: law,
            combined_slip: CombinedSlip::Independent,
            cornering_stiffness_law: CorneringStiffnessLaw::Constant,
            ..params
        })
        .expect("valid");
        let (mu0, mu1) = (params.static_friction, params.dynamic_friction);
        let cx = params.longitudinal_slip_stiffness_n;
        let c_alpha = params.cornering_stiffness_n_per_rad;
        let n_steps = 1000;
        let slack_n = 1e-12 * mu0 * load_n;
        // s* lies in [μ1F/(2c_x), μ0F/(2c_x)].
        let (lo, hi) = (0.9 * mu1 * load_n / (2.0 * cx), 1.1 * mu0 * load_n / (2.0 * cx));
        let h = (hi - lo) / n_steps as f64;
        let lipschitz_x = cx + (mu0 - mu1) * load_n;
        let fx = |sx: f64| tyre.forces_from_slip(Slip { sx, sy: 0.0 }, load_n).rolling_force_n;
        for step_idx in 0..n_steps {
            let s = lo + h * step_idx as f64;
            let jump = (fx(s + h) - fx(s)).abs();
            prop_assert!(
                jump <= lipschitz_x * h * (1.0 + 1e-6) + slack_n,
                "F_x jumps {} N at s_x = {}", jump, s
            );
        }
        // s′ lies in [3μ1F/C_α, 3μ0F/C_α].
        let (lo, hi) = (0.9 * 3.0 * mu1 * load_n / c_alpha, 1.1 * 3.0 * mu0 * load_n / c_alpha);
        let h = (hi - lo) / n_steps as f64;
        let lipschitz_y = (mu0 - mu1) * load_n + c_alpha * (1.0 + (hi + h) * (mu0 - mu1) / mu1);
        let fy = |sy: f64| tyre.forces_from_slip(Slip { sx: 0.0, sy }, load_n).axial_force_n;
        for step_idx in 0..n_steps {
            let s = lo + h * step_idx as f64;
            let jump = (fy(s + h) - fy(s)).abs();
            prop_assert!(
                jump <= lipschitz_y * h * (1.0 + 1e-6) + slack_n,
                "F_y jumps {} N at s_y = {}", jump, s
            );
        }
    }

    #[test]
    fn lateral_force_is_continuous_at_saturation(
        load_n in 100.0..6.0e4_f64,
        law in strategies::lateral_law(),
        params in strategies::tyre_params(),
    ) {
        let tyre = Tyre::new(TyreParams {
            dynamic_friction: params.static_friction,
            lateral_law: law,
            cornering_stiffness_law: CorneringStiffnessLaw::Constant,
            ..params
        }).expect("valid");
        let mu_load_n = params.static_friction * load_n;
        let s_sat = 3.0 * mu_load_n / params.cornering_stiffness_n_per_rad;
        let fy = |sy: f64| tyre.forces_from_slip(Slip { sx: 0.0, sy }, load_n).axial_force_n;
        // Both laws reach −μF at s′ with zero slope (standard: 1 − H³ has H³ ~ (1e-9)³; paper:
        // h² ~ 1e-18), so just below s′ the force is within 1e-15·μF of −μF, plus rounding.
        prop_assert_eq!(fy(s_sat * (1.0 + 1e-9)), -mu_load_n);
        prop_assert!((fy(s_sat * (1.0 - 1e-9)) + mu_load_n).abs() <= 1e-14 * mu_load_n);
    }

    #[test]
    fn forces_rise_monotonically_to_saturation(
        (a, b) in (0.0..2.0_f64, 0.0..2.0_f64),
        load_n in 1.0..6.0e4_f64,
        tyre in constant_friction_tyre(LateralLaw::Fiala),
        law in strategies::lateral_law(),
    ) {
        // With constant friction both laws are non-decreasing in |s| (strictly below
        // saturation, flat beyond). With μ1 < μ0, μ falls with slip and the force may peak
        // and fall: that is the friction law, not a defect, so the property uses μ1 = μ0.
        let tyre = Tyre::new(TyreParams { lateral_law: law, ..*tyre.params() }).expect("valid");
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        let f = |s: f64| tyre.forces_from_slip(Slip { sx: s, sy: 0.0 }, load_n);
        let g = |s: f64| tyre.forces_from_slip(Slip { sx: 0.0, sy: s }, load_n);
        prop_assert!(f(lo).rolling_force_n <= f(hi).rolling_force_n);
        // F_y is negative for positive s_y: its magnitude rises.
        prop_assert!(-g(lo).axial_force_n <= -g(hi).axial_force_n);
    }

    #[test]
    fn slopes_at_zero_slip(load_n in 100.0..6.0e4_f64, params in strategies::tyre_params()) {
        // Any friction law: at tiny slip, μ ≈ μ0 and the forces are linear in slip.
        let standard =
            Tyre::new(TyreParams { lateral_law: LateralLaw::Fiala, ..params }).expect("valid");
        let paper =
            Tyre::new(TyreParams { lateral_law: LateralLaw::Paper, ..params }).expect("valid");
        let c_alpha = standard.cornering_stiffness_n_per_rad(load_n);
        let mu_load_n = params.static_friction * load_n;
        // Step with x = C_α·h/(3μF) = 1e-7: F_y/h = C_α(1 − x + x²/3) (standard) and
        // (2/3)C_α(1 − x/2) (paper): relative error ≤ 1e-7; μ(h) differs from μ0 by
        // (μ0 − μ1)·h, and the linear term does not depend on μ. Tolerance 2e-7 relative.
        let h = 1e-7 * 3.0 * mu_load_n / c_alpha;
        let slope = |tyre: &Tyre| {
            -tyre.forces_from_slip(Slip { sx: 0.0, sy: h }, load_n).axial_force_n / h
        };
        prop_assert!((slope(&standard) - c_alpha).abs() <= 2e-7 * c_alpha);
        prop_assert!((slope(&paper) - 2.0 / 3.0 * c_alpha).abs() <= 2e-7 * c_alpha);
        // Longitudinal: F_x = c_x·s_x exactly below s* (so only rounding: 1e-14 relative).
        let cx = params.longitudinal_slip_stiffness_n;
        let hx = 1e-7 * mu_load_n / cx;
        let fx = standard.forces_from_slip(Slip { sx: hx, sy: 0.0 }, load_n).rolling_force_n;
        prop_assert!((fx / hx - cx).abs() <= 1e-14 * cx);
    }

    #[test]
    fn load_proportional_cornering_gives_force_proportional_to_load(
        sy in -2.0..2.0_f64,
        (load_n, factor) in (100.0..3.0e4_f64, 0.1..10.0_f64),
        (nominal_load_n, params) in (1.0e3..5.0e4_f64, strategies::tyre_params()),
    ) {
        // C_α ∝ F makes x = C_α|s_y|/(3μF) independent of F, so F_y/F is the same at every load
        // (the paper's L∘F form, Eqs. 17–18); equal to rounding, 1e-12 relative.
        let tyre = Tyre::new(TyreParams {
            cornering_stiffness_law: CorneringStiffnessLaw::LoadProportional { nominal_load_n },
            combined_slip: CombinedSlip::Independent,
            ..params
        }).expect("valid");
        let per_load = |fz: f64| tyre.forces_from_slip(Slip { sx: 0.0, sy }, fz).axial_force_n / fz;
        let (a, b) = (per_load(load_n), per_load(load_n * factor));
        prop_assert!((a - b).abs() <= 1e-12 * a.abs().max(1e-300));
        // And C_α equals its nominal value at the nominal load.
        let c = tyre.cornering_stiffness_n_per_rad(nominal_load_n);
        prop_assert!((c - params.cornering_stiffness_n_per_rad).abs() <= 1e-15 * c);
    }

    #[test]
    fn no_force_out_of_contact(
        kin in strategies::contact_kinematics(),
        gap_m in 0.0..0.1_f64,
        tyre in any_tyre(),
    ) {
        let kin = ContactKinematics { deflection_m: -gap_m, ..kin };
        let f = tyre.forces(&kin);
        prop_assert_eq!(f.radial_force_n, 0.0);
        prop_assert_eq!(f.rolling_force_n, 0.0);
        prop_assert_eq!(f.axial_force_n, 0.0);
        prop_assert_eq!(f.aligning_moment_n_m, 0.0);
        prop_assert_eq!(f.spin_torque_n_m, 0.0);
        prop_assert_eq!(f.wear_power_per_area(tyre.contact_patch_area(kin.deflection_m)), 0.0);
    }

    #[test]
    fn radial_force_is_never_negative_and_outputs_are_finite(
        kin in strategies::contact_kinematics(),
        tyre in any_tyre(),
    ) {
        // Any deflection rate, including fast rebound and standstill (the low-speed guard).
        let f = tyre.forces(&kin);
        prop_assert!(f.radial_force_n >= 0.0);
        for value in [f.radial_force_n, f.rolling_force_n, f.axial_force_n, f.aligning_moment_n_m,
                      f.spin_torque_n_m, f.sx, f.sy] {
            prop_assert!(value.is_finite());
        }
        if kin.deflection_m > 0.0 {
            let p = tyre.params();
            let spring_n = p.radial_stiffness_n_per_m * kin.deflection_m;
            let damper_n = p.radial_damping_n_s_per_m * kin.deflection_rate_m_per_s;
            let expected = (spring_n + damper_n).max(0.0);
            prop_assert_eq!(f.radial_force_n, expected);
        }
    }

    #[test]
    fn slip_is_continuous_across_the_low_speed_guard(
        kin in strategies::contact_kinematics(),
        tyre in any_tyre(),
    ) {
        // At |v_x| = v_min the two expressions for the reference speed coincide, so slips just
        // below and above differ only by the O(ε) change in v_x: with ε = 1e-9·v_min the change
        // is bounded by (|ωR_e| + |v_x| + |v_y|)/v_min · 2e-9 (plus the v_x term), tol 1e-7·scale.
        let guard = tyre.params().low_speed_guard_m_per_s;
        let at = |v_x: f64| tyre.slip(&ContactKinematics { rolling_velocity_m_per_s: v_x, ..kin });
        let (lo, hi) = (at(guard * (1.0 - 1e-9)), at(guard * (1.0 + 1e-9)));
        let slip_speed = kin.spin_rad_per_s.abs() * tyre.params().radius_m
            + kin.axial_velocity_m_per_s.abs();
        let scale = 1.0 + slip_speed / guard;
        prop_assert!((lo.sx - hi.sx).abs() <= 1e-7 * scale);
        prop_assert!((lo.sy - hi.sy).abs() <= 1e-7 * scale);
    }

    #[test]
    fn mirrored_kinematics_mirror_the_axial_force(
        kin in strategies::contact_kinematics(),
        tyre in any_tyre(),
    ) {
        // Mirroring the sideslip velocity (v_y → −v_y) mirrors F_y and M_z and leaves the
        // rest unchanged, exactly.
        let f = tyre.forces(&kin);
        let mirrored =
            ContactKinematics { axial_velocity_m_per_s: -kin.axial_velocity_m_per_s, ..kin };
        let m = tyre.forces(&mirrored);
        prop_assert_eq!(m.axial_force_n, -f.axial_force_n);
        prop_assert_eq!(m.aligning_moment_n_m, -f.aligning_moment_n_m);
        prop_assert_eq!(m.rolling_force_n, f.rolling_force_n);
        prop_assert_eq!(m.radial_force_n, f.radial_force_n);
    }
}
