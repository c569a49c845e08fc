//! The convergence requirement: the default preset reaches the global minimum of
//! Rastrigin-10D and Ackley-10D (f < 1e-2) in at least 9 of 10 seeds within a stated budget.

use monorail_anneal::{
    MssaConfig, NoopObserver, Parallelism, StopReason, TestFunction, TestProblem, minimise,
};

/// The budget: exactly what the default preset spends in 10-D — 5 starts, 5 × 20 probe moves,
/// 132 levels (T_i down to 10⁻⁶·T_i at C_l = 0.9) × 200 trials × 5 chains = 132 105.
const BUDGET_10D: u64 = 132_105;

fn successes(function: TestFunction) -> (usize, Vec<f64>) {
    let problem = TestProblem::new(function, 10).expect("standard box");
    let mut finals = Vec::new();
    for seed in 0..10 {
        let mut config = MssaConfig::default_preset(10, seed);
        config.max_evaluations = Some(BUDGET_10D);
        config.parallelism = Parallelism::Sequential;
        let report = minimise(&problem, &config, &mut NoopObserver).expect("valid run");
        assert!(report.stats.n_evaluations <= BUDGET_10D);
        // The budget is the schedule's own length, so the schedule ends first.
        assert_eq!(report.stop_reason, StopReason::FinalTemperature);
        finals.push(report.best_value);
    }
    (finals.iter().filter(|&&f| f < 1e-2).count(), finals)
}

#[test]
fn rastrigin_10d_reaches_the_global_minimum_in_nine_of_ten_seeds() {
    let (n_ok, finals) = successes(TestFunction::Rastrigin);
    assert!(n_ok >= 9, "only {n_ok}/10 seeds reached f < 1e-2: {finals:?}");
}

#[test]
fn ackley_10d_reaches_the_global_minimum_in_nine_of_ten_seeds() {
    let (n_ok, finals) = successes(TestFunction::Ackley);
    assert!(n_ok >= 9, "only {n_ok}/10 seeds reached f < 1e-2: {finals:?}");
}

#[test]
fn eq50_comes_within_a_hundredth_of_its_minimum() {
    // Eq. (50) on [−5, 5]³⁴ (minimum −849.098…): two seeds of the default preset
    // (449 k evaluations each) both end within 0.01 of the minimum; no value may beat it.
    let problem = TestProblem::new(TestFunction::Eq50, 34).expect("standard box");
    for seed in 0..2 {
        let mut config = MssaConfig::default_preset(34, seed);
        config.parallelism = Parallelism::Sequential;
        let report = minimise(&problem, &config, &mut NoopObserver).expect("valid run");
        let gap = report.best_value - monorail_anneal::EQ50_MINIMUM;
        assert!((0.0..0.01).contains(&gap), "seed {seed}: gap {gap}");
    }
}
