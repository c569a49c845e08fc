//! The linear-tyre option: off by default and then not written; on, the contacts are the
//! Fiala contacts' linearisations, so the model's modes equal the Fiala model's.

use monorail_vehicle::{VehicleDescription, VehicleModel, WheelKind};

/// Relative agreement of the car-body modes of the two models. Both modal analyses
/// linearise the system by central differences with steps h = 1e-6 (m, rad, m/s, rad/s), and
/// the linear contacts' Jacobians are central differences of the Fiala load with the same
/// steps. Round-off of those differences is about ε·|F|/h ≈ 1e-16·2e4 N/1e-6 ≈ 2e-6 in entries
/// of 1e4–1e7 (1e-10 relative), but the Fiala lateral law 1 − H³ contains the term
/// −C_α²·α|α|/(3μF_r), odd and quadratic in the slip angle, on which a central difference of
/// slip-angle step h_α makes a relative error C_α·h_α/(3μF_r): with h_α = h/V = 6e-8 rad, about
/// 3e-7 for the driving wheels (C_α = 2e5 N/rad, F_r ≈ 2e4 N) and 5e-7 for the guide and stable
/// wheels (5e4 N/rad, 3e3 N). The two linearisations difference that law through different
/// variables (body velocities against the contact's own), so their lateral dampings differ by
/// up to about 1e-6 relative, and so do the modes' frequencies and damping ratios; 1e-5 keeps a
/// factor of ten over that, and any real difference of the laws (a missing term, a wrong
/// point or axis) shows at 1e-3 or more.
const MODE_TOLERANCE: f64 = 1e-5;

#[test]
fn linear_tyres_are_off_by_default_and_not_written() {
    let d = VehicleDescription::safege_default();
    assert!(!d.run.linear_tyres);
    let text = d.to_toml_string();
    assert!(!text.contains("linear_tyres"), "the default description writes the option");
    let mut on = d.clone();
    on.run.linear_tyres = true;
    let back = VehicleDescription::from_toml_str(&on.to_toml_string()).expect("round trip");
    assert!(back.run.linear_tyres);
}

#[test]
fn linear_tyre_model_has_the_fiala_models_car_body_modes() {
    let fiala_description = VehicleDescription::safege_default();
    let mut fiala = VehicleModel::new(&fiala_description).expect("model");
    let fiala_modes = fiala.modal_analysis().expect("modes");
    let mut linear_description = fiala_description.clone();
    linear_description.run.linear_tyres = true;
    let mut linear = VehicleModel::new(&linear_description).expect("model");
    let linear_modes = linear.modal_analysis().expect("modes");
    assert!(linear.linear_contact(0).is_some(), "the option installed no linear contact");
    assert!(fiala.linear_contact(0).is_none());
    assert_eq!(fiala_modes.car_body_modes.len(), linear_modes.car_body_modes.len());
    assert!(fiala_modes.car_body_modes.len() >= 5);
    for (a, b) in fiala_modes.car_body_modes.iter().zip(&linear_modes.car_body_modes) {
        assert_eq!(a.label, b.label);
        let df = (a.natural_frequency_hz - b.natural_frequency_hz).abs() / a.natural_frequency_hz;
        let dz = (a.damping_ratio - b.damping_ratio).abs() / a.damping_ratio.abs().max(1e-3);
        eprintln!("{:<28} df/f = {df:.1e}, dzeta/zeta = {dz:.1e}", a.label);
        assert!(
            df < MODE_TOLERANCE,
            "{}: {} vs {} Hz",
            a.label,
            a.natural_frequency_hz,
            b.natural_frequency_hz
        );
        assert!(
            dz < MODE_TOLERANCE,
            "{}: zeta {} vs {}",
            a.label,
            a.damping_ratio,
            b.damping_ratio
        );
    }
    // The equilibrium is the same: the linear law reproduces the Fiala load there.
    let e_fiala = fiala.equilibrium().expect("equilibrium");
    let e_linear = linear.equilibrium().expect("equilibrium");
    let largest =
        e_fiala.state.iter().zip(&e_linear.state).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(largest < 1e-9, "equilibria differ by {largest}");
}

#[test]
fn linear_contacts_carry_the_tyre_parameters() {
    let d = VehicleDescription::safege_default();
    let mut model = VehicleModel::new(&d).expect("model");
    let eq = model.settle().expect("equilibrium");
    let contacts = model.linearised_contacts(&eq.state);
    let speed = d.run.speed_m_per_s;
    for (info, c) in model.tyres().iter().zip(&contacts) {
        let p = match info.kind {
            WheelKind::Driving => &d.vehicle.front.driving_wheel,
            WheelKind::Guide => &d.vehicle.front.guide_wheel,
            WheelKind::Stable => &d.vehicle.front.stable_wheel,
        };
        // Radial: the Fiala radial law is k·δ + c·δ̇, exactly linear in contact.
        let kr = c.axis_stiffness_n_per_m(0);
        assert!((kr - p.kr_n_per_m).abs() < 1e-6 * p.kr_n_per_m, "{}: k_r {kr}", info.name);
        let cr = c.axis_damping_n_s_per_m(0);
        assert!((cr - p.cr_n_s_per_m).abs() < 1e-6 * p.cr_n_s_per_m, "{}: c_r {cr}", info.name);
        // Lateral (axial): small-slip Fiala force C_α·α with α = v_y/V.
        let cy = c.axis_damping_n_s_per_m(2);
        let expected = p.c_alpha_n_per_rad / speed;
        assert!((cy - expected).abs() < 1e-4 * expected, "{}: c_y {cy} vs {expected}", info.name);
        // At equilibrium the load is the radial preload only.
        let f = nalgebra::Vector3::new(c.load0[0], c.load0[1], c.load0[2]);
        assert!(f.dot(&c.frame[0]) > 0.0);
        assert!(f.dot(&c.frame[1]).abs() < 1e-6 * f.norm(), "{}: rolling preload", info.name);
    }
}

#[test]
fn rail_jacobian_is_the_surface_moving_under_the_wheel_plus_the_tilted_normal() {
    // The value column: a surface displaced by u along its +z (running) or +y (wall) axis is,
    // to first order, the wheel centre displaced by −u along that axis, so J_r[:, 0] equals
    // −J[:, c_z] or −J[:, c_y] (both central differences of smooth laws: 1e-6 relative). The
    // slope column is not zero: on a running surface the tilted normal turns the equilibrium
    // radial load into a rolling force −F_r0·u′ (F_r0 ≈ 24 kN per driving wheel), and the
    // material moving at V over the slope gives a deflection rate V·u′, i.e. a radial force
    // c_r·V·u′.
    let mut description = VehicleDescription::safege_default();
    description.run.linear_tyres = true;
    let speed = description.run.speed_m_per_s;
    let mut model = VehicleModel::new(&description).expect("model");
    model.settle().expect("settle");
    let mut running = 0;
    for (k, info) in model.tyres().iter().enumerate() {
        let c = model.linear_contact(k).expect("linear contact");
        let axis = if info.kind == WheelKind::Driving { 2 } else { 1 };
        for row in 0..7 {
            let expected = -c.jacobian[(row, axis)];
            let scale = c.jacobian.row(row).abs().max().max(1.0);
            assert!(
                (c.rail_jacobian[(row, 0)] - expected).abs() <= 1e-6 * scale,
                "{} row {row}: {} vs {expected}",
                info.name,
                c.rail_jacobian[(row, 0)]
            );
        }
        if info.kind == WheelKind::Driving {
            running += 1;
            let radial_load = c.load0[2];
            assert!(radial_load > 1e4, "{}: {radial_load} N", info.name);
            let rolling = c.rail_jacobian[(0, 1)];
            assert!((rolling + radial_load).abs() < 1e-4 * radial_load, "{}: {rolling}", info.name);
            let radial = c.rail_jacobian[(2, 1)];
            let damping = c.axis_damping_n_s_per_m(0);
            assert!(
                (radial - damping * speed).abs() < 1e-4 * damping * speed,
                "{}: {radial} vs {}",
                info.name,
                damping * speed
            );
        }
    }
    assert_eq!(running, 8);
}
