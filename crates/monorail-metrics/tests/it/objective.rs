//! The objective of Eqs. (33)–(37): ratios, linearity in the weights, weight validation, and
//! the paper's reported figure.

use monorail_metrics::{
    ComponentReport, MetricForms, MetricTotals, MetricsError, NoiseForm, Objective,
    PerformanceReport, StressForm, TyreReport, WearForm,
};

/// A report with given totals and `n_tyres`/`n_components` entries (values irrelevant to the
/// objective, which reads the totals).
fn report_with(totals: MetricTotals, n_tyres: usize, n_components: usize) -> PerformanceReport {
    let mut report = PerformanceReport::empty();
    report.tyres = vec![
        TyreReport {
            wear_index_n_per_m2: 1.0,
            frictional_work_per_distance_n: 1.0,
            tread_wear_rate_n_per_m2: 1.0,
            noise_level_db: 1.0,
            acoustic_pressure_rms_pa: 1.0
        };
        n_tyres
    ];
    report.components = vec![
        ComponentReport {
            stress_rms_pa: 1.0,
            stress_peak_pa: 1.0,
            stress_damage_equivalent_pa: 1.0
        };
        n_components
    ];
    report.totals = totals;
    report
}

/// Totals with the same values in the paper's and the project's forms, so that either form's
/// objective gives the same ratios.
fn totals(sperling: f64, wear: f64, noise: f64, stress: f64) -> MetricTotals {
    MetricTotals {
        sperling,
        wear_n_per_m2: wear,
        noise_db: noise,
        stress_pa: stress,
        tread_wear_rate_n_per_m2: wear,
        noise_energy_pa2: noise,
        stress_peak_pa: stress,
        stress_damage_equivalent_pa: stress,
    }
}

fn baseline() -> PerformanceReport {
    report_with(totals(5.2, 7400.0, 2100.0, 3.3e6), 24, 4)
}

#[test]
fn a_report_against_itself_scores_one() {
    let base = baseline();
    for weights in [[0.25; 4], [1.0, 0.0, 0.0, 0.0], [0.1, 0.2, 0.3, 0.4]] {
        let res =
            Objective::new(weights).expect("valid weights").evaluate(&base, &base).expect("valid");
        assert_eq!(res.g, [1.0; 4]);
        assert!((res.ob - 1.0).abs() < 1e-15, "{weights:?}: {}", res.ob);
    }
}

#[test]
fn ratios_follow_eqs_33_to_36_and_ob_is_linear_in_the_weights() {
    let base = baseline();
    let run = report_with(totals(3.9, 1900.0, 2095.0, 4.2e5), 24, 4);
    let g_expected = [3.9 / 5.2, 1900.0 / 7400.0, 2095.0 / 2100.0, 4.2e5 / 3.3e6];
    let ob = |w: [f64; 4]| Objective::new(w).expect("valid").evaluate(&base, &run).expect("valid");
    let res = ob([0.25; 4]);
    assert_eq!(res.g, g_expected);
    let (w1, w2) = ([0.7, 0.1, 0.1, 0.1], [0.0, 0.5, 0.0, 0.5]);
    for lambda in [0.0, 0.3, 1.0] {
        let mixed: [f64; 4] = std::array::from_fn(|i| lambda * w1[i] + (1.0 - lambda) * w2[i]);
        let expected = lambda * ob(w1).ob + (1.0 - lambda) * ob(w2).ob;
        assert!((ob(mixed).ob - expected).abs() < 1e-14, "λ = {lambda}");
    }
    for i in 0..4 {
        let mut unit = [0.0; 4];
        unit[i] = 1.0;
        assert_eq!(ob(unit).ob, g_expected[i]);
    }
}

#[test]
fn the_papers_ratios_give_its_objective() {
    // docs/method.md §4.5: Sperling 0.746, wear 0.257, noise ≈ 1.0, stress 0.129 → ob = 0.533.
    let base = report_with(totals(1.0, 1.0, 1.0, 1.0), 24, 4);
    let run = report_with(totals(0.746, 0.257, 1.0, 0.129), 24, 4);
    let res = Objective::equal_weights().evaluate(&base, &run).expect("valid");
    assert!((res.ob - 0.533).abs() < 1e-12, "{}", res.ob);
}

#[test]
fn invalid_weights_are_errors() {
    assert_eq!(
        Objective::new([0.5, -0.1, 0.3, 0.3]),
        Err(MetricsError::InvalidWeight { index: 1, value: -0.1 })
    );
    assert!(matches!(
        Objective::new([f64::NAN, 0.5, 0.25, 0.25]),
        Err(MetricsError::InvalidWeight { index: 0, .. })
    ));
    assert!(matches!(
        Objective::new([0.25, 0.25, 0.25, 0.2]),
        Err(MetricsError::WeightsNotNormalised { .. })
    ));
    assert!(matches!(Objective::new([0.0; 4]), Err(MetricsError::WeightsNotNormalised { .. })));
    // Decimal weights that round in binary are accepted.
    assert!(Objective::new([0.1, 0.2, 0.3, 0.4]).is_ok());
    assert_eq!(Objective::equal_weights().weights(), [0.25; 4]);
}

#[test]
fn mismatched_or_degenerate_baselines_are_errors() {
    let base = baseline();
    let other = report_with(base.totals, 20, 4);
    assert_eq!(
        Objective::equal_weights().evaluate(&base, &other),
        Err(MetricsError::MismatchedReports { what: "tyres", baseline: 24, report: 20 })
    );
    let zero_stress = report_with(MetricTotals { stress_pa: 0.0, ..base.totals }, 24, 4);
    assert_eq!(
        Objective::paper().evaluate(&zero_stress, &base),
        Err(MetricsError::DegenerateBaseline { metric: "stress", value: 0.0 })
    );
    // The default form reads another total: the same baseline is fine there …
    assert!(Objective::equal_weights().evaluate(&zero_stress, &base).is_ok());
    // … and names its own when that one is degenerate.
    let zero_del =
        report_with(MetricTotals { stress_damage_equivalent_pa: 0.0, ..base.totals }, 24, 4);
    assert_eq!(
        Objective::equal_weights().evaluate(&zero_del, &base),
        Err(MetricsError::DegenerateBaseline { metric: "damage-equivalent stress", value: 0.0 })
    );
}

#[test]
fn deserialised_weights_are_validated() {
    let good: Objective = serde_json::from_str(r#"{"weights":[0.4,0.2,0.2,0.2]}"#).expect("valid");
    assert_eq!(good.weights(), [0.4, 0.2, 0.2, 0.2]);
    let bad = serde_json::from_str::<Objective>(r#"{"weights":[0.5,0.5,0.5,-0.5]}"#);
    let message = bad.expect_err("negative weight").to_string();
    assert!(message.contains("objective weight 3 must be finite and non-negative"), "{message}");
}

#[test]
fn each_form_reads_its_own_total() {
    // Distinct values in every total: each form's g must be the ratio of exactly its total.
    let base = report_with(
        MetricTotals {
            sperling: 4.0,
            wear_n_per_m2: 100.0,
            noise_db: 3000.0,
            stress_pa: 10.0,
            tread_wear_rate_n_per_m2: 2.0,
            noise_energy_pa2: 50.0,
            stress_peak_pa: 40.0,
            stress_damage_equivalent_pa: 20.0,
        },
        24,
        4,
    );
    let run = report_with(
        MetricTotals {
            sperling: 3.0,
            wear_n_per_m2: 30.0,
            noise_db: 3030.0,
            stress_pa: 7.0,
            tread_wear_rate_n_per_m2: 1.5,
            noise_energy_pa2: 500.0,
            stress_peak_pa: 36.0,
            stress_damage_equivalent_pa: 5.0,
        },
        24,
        4,
    );
    let g = |forms: MetricForms| {
        Objective::equal_weights().with_forms(forms).evaluate(&base, &run).expect("valid").g
    };
    assert_eq!(g(MetricForms::default()), [0.75, 0.75, 10.0, 0.25]);
    assert_eq!(g(MetricForms::paper()), [0.75, 0.3, 1.01, 0.7]);
    let peak = MetricForms { stress: StressForm::Peak, ..MetricForms::paper() };
    assert_eq!(g(peak)[3], 0.9);
    assert_eq!(Objective::paper().forms(), MetricForms::paper());
    assert_eq!(Objective::paper().weights(), [0.25; 4]);
    let mixed = MetricForms {
        wear: WearForm::TreadWearRate,
        noise: NoiseForm::DecibelSum,
        stress: StressForm::Rms,
    };
    assert_eq!(g(mixed), [0.75, 0.75, 1.01, 0.7]);
}

#[test]
fn deserialised_forms_default_to_the_project_forms() {
    let plain: Objective =
        serde_json::from_str(r#"{"weights":[0.25,0.25,0.25,0.25]}"#).expect("ok");
    assert_eq!(plain.forms(), MetricForms::default());
    let paper: Objective = serde_json::from_str(
        r#"{"weights":[0.25,0.25,0.25,0.25],
            "forms":{"wear":"contact_patch_power","noise":"decibel_sum","stress":"rms"}}"#,
    )
    .expect("ok");
    assert_eq!(paper, Objective::paper());
}
