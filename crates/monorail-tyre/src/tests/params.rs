//! Validation and (de)serialisation of `TyreParams`: every bad value is an error naming its field.

use crate::{CombinedSlip, CorneringStiffnessLaw, LateralLaw, Tyre, TyreError, TyreParams};

#[test]
fn named_defaults_are_valid() {
    for params in [
        TyreParams::safege_driving_wheel(),
        TyreParams::safege_guide_wheel(),
        TyreParams::safege_stable_wheel(),
    ] {
        assert_eq!(params.validate(), Ok(()));
        assert_eq!(params.lateral_law, LateralLaw::Fiala);
        assert_eq!(params.cornering_stiffness_law, CorneringStiffnessLaw::Constant);
        assert_eq!(params.combined_slip, CombinedSlip::Independent);
    }
}

#[test]
fn every_positive_field_rejects_zero_negative_and_non_finite() {
    type Setter = fn(&mut TyreParams, f64);
    let fields: [(&str, Setter); 8] = [
        ("radial_stiffness_n_per_m", |p, v| p.radial_stiffness_n_per_m = v),
        ("longitudinal_slip_stiffness_n", |p, v| p.longitudinal_slip_stiffness_n = v),
        ("cornering_stiffness_n_per_rad", |p, v| p.cornering_stiffness_n_per_rad = v),
        ("static_friction", |p, v| p.static_friction = v),
        ("dynamic_friction", |p, v| p.dynamic_friction = v),
        ("radius_m", |p, v| p.radius_m = v),
        ("width_m", |p, v| p.width_m = v),
        ("low_speed_guard_m_per_s", |p, v| p.low_speed_guard_m_per_s = v),
    ];
    for (name, set) in fields {
        for bad in [0.0, -1.0] {
            let mut params = TyreParams::safege_driving_wheel();
            set(&mut params, bad);
            let err = Tyre::new(params).expect_err("non-positive must be rejected");
            assert_eq!(err, TyreError::NonPositive { field: name, value: bad });
            assert_eq!(err.field(), name);
            assert!(err.to_string().contains(name), "{err}");
        }
        for bad in [f64::NAN, f64::INFINITY] {
            let mut params = TyreParams::safege_driving_wheel();
            set(&mut params, bad);
            let err = Tyre::new(params).expect_err("non-finite must be rejected");
            assert!(matches!(err, TyreError::NotFinite { field, .. } if field == name), "{err}");
        }
    }
}

#[test]
fn damping_may_be_zero_but_not_negative() {
    let zero = TyreParams { radial_damping_n_s_per_m: 0.0, ..TyreParams::safege_guide_wheel() };
    assert_eq!(zero.validate(), Ok(()));
    let negative = TyreParams { radial_damping_n_s_per_m: -1.0, ..zero };
    assert_eq!(
        negative.validate(),
        Err(TyreError::Negative { field: "radial_damping_n_s_per_m", value: -1.0 })
    );
    let nan = TyreParams { radial_damping_n_s_per_m: f64::NAN, ..zero };
    assert_eq!(nan.validate().map_err(|e| e.field()), Err("radial_damping_n_s_per_m"));
}

#[test]
fn dynamic_friction_above_static_is_an_error() {
    let params = TyreParams {
        static_friction: 0.6,
        dynamic_friction: 0.7,
        ..TyreParams::safege_driving_wheel()
    };
    let err = params.validate().expect_err("μ1 > μ0");
    assert_eq!(
        err,
        TyreError::DynamicFrictionAboveStatic { static_friction: 0.6, dynamic_friction: 0.7 }
    );
    assert_eq!(err.field(), "dynamic_friction");
    assert!(err.to_string().contains("static_friction"), "{err}");
    // Equal is allowed (constant friction).
    let equal = TyreParams { dynamic_friction: 0.6, ..params };
    assert_eq!(equal.validate(), Ok(()));
}

#[test]
fn nominal_load_is_validated() {
    let params = TyreParams {
        cornering_stiffness_law: CorneringStiffnessLaw::LoadProportional { nominal_load_n: 0.0 },
        ..TyreParams::safege_driving_wheel()
    };
    assert_eq!(
        params.validate().map_err(|e| e.field()),
        Err("cornering_stiffness_law.nominal_load_n")
    );
}

#[test]
fn toml_with_defaults_omitted_round_trips() {
    let text = r#"
        radial_stiffness_n_per_m = 1.2e6
        radial_damping_n_s_per_m = 2.0e3
        longitudinal_slip_stiffness_n = 4.0e5
        cornering_stiffness_n_per_rad = 2.0e5
        static_friction = 0.7
        dynamic_friction = 0.6
        radius_m = 0.43
        width_m = 0.25
    "#;
    let params: TyreParams = toml::from_str(text).expect("valid TOML");
    assert_eq!(params, TyreParams::safege_driving_wheel());
    let written = toml::to_string(&params).expect("serialises");
    let back: TyreParams = toml::from_str(&written).expect("round trip");
    assert_eq!(back, params);
}

#[test]
fn toml_options_parse() {
    let text = r#"
        radial_stiffness_n_per_m = 1.2e6
        radial_damping_n_s_per_m = 2.0e3
        longitudinal_slip_stiffness_n = 4.0e5
        cornering_stiffness_n_per_rad = 2.0e5
        static_friction = 0.7
        dynamic_friction = 0.6
        radius_m = 0.43
        width_m = 0.25
        low_speed_guard_m_per_s = 0.2
        lateral_law = "paper"
        combined_slip = "friction_ellipse"
        cornering_stiffness_law = { load_proportional = { nominal_load_n = 35000.0 } }
    "#;
    let params: TyreParams = toml::from_str(text).expect("valid TOML");
    assert_eq!(params.lateral_law, LateralLaw::Paper);
    assert_eq!(params.combined_slip, CombinedSlip::FrictionEllipse);
    assert_eq!(
        params.cornering_stiffness_law,
        CorneringStiffnessLaw::LoadProportional { nominal_load_n: 35_000.0 }
    );
    assert_eq!(params.low_speed_guard_m_per_s, 0.2);
}

#[test]
fn toml_errors_name_the_field() {
    // Unknown field (a typo) is rejected and named.
    let typo = "radial_stifness_n_per_m = 1.0\n";
    let err = toml::from_str::<TyreParams>(typo).expect_err("unknown field").to_string();
    assert!(err.contains("radial_stifness_n_per_m"), "{err}");
    // Missing field is named.
    let missing = "radial_stiffness_n_per_m = 1.0\n";
    let err = toml::from_str::<TyreParams>(missing).expect_err("missing field").to_string();
    assert!(err.contains("radial_damping_n_s_per_m"), "{err}");
}

#[test]
fn error_is_send_sync_and_static() {
    fn assert_traits<T: Send + Sync + 'static + std::error::Error>() {}
    assert_traits::<TyreError>();
}
