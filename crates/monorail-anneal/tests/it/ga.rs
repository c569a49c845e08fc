//! The GA baseline: elitism as stated, and convergence on a smooth problem.

use monorail_anneal::{
    GaConfig, GenerationRecord, NoopObserver, Observer, Parallelism, Survival, TestFunction,
    TestProblem, minimise_ga,
};

#[derive(Default)]
struct Means(Vec<f64>);

impl<E> Observer<E> for Means {
    fn on_generation(&mut self, record: &GenerationRecord) -> std::ops::ControlFlow<()> {
        self.0.push(record.mean_value);
        std::ops::ControlFlow::Continue(())
    }
}

#[test]
fn mu_plus_lambda_never_worsens_the_population() {
    // (μ + λ) keeps the best N of parents ∪ offspring, so the k-th best survivor is no worse
    // than the k-th best parent: the population mean cannot rise (up to summation rounding,
    // 1e-12 relative on values of order 10–100).
    let problem = TestProblem::new(TestFunction::Rastrigin, 6).expect("standard box");
    let mut config = GaConfig::standard(8);
    config.max_generations = Some(60);
    config.parallelism = Parallelism::Sequential;
    let mut means = Means::default();
    let report = minimise_ga(&problem, &config, &mut means).expect("run");
    assert_eq!(means.0.len(), 61);
    for w in means.0.windows(2) {
        assert!(w[1] <= w[0] * (1.0 + 1e-12), "mean rose from {} to {}", w[0], w[1]);
    }
    assert!(means.0[60] < 0.2 * means.0[0], "the population improved little: {:?}", means.0);
    assert_eq!(report.history.last().map(|g| g.best_value), Some(report.best_value));
}

#[test]
fn both_survival_rules_solve_ackley_4d() {
    // Ackley-4D: within 0.05 of the global minimum (0) after 300 generations of 100. Loose,
    // because the GA refines slowly at the end; strict enough that pure random search with the
    // same 30 000 evaluations fails it by far (its best is ≈ 6; numpy check, seed 0).
    let problem = TestProblem::new(TestFunction::Ackley, 4).expect("standard box");
    for survival in [Survival::MuPlusLambda, Survival::Elitist { n_elite: 2 }] {
        let mut config = GaConfig::standard(4);
        config.survival = survival;
        config.max_generations = Some(300);
        config.parallelism = Parallelism::Sequential;
        let report = minimise_ga(&problem, &config, &mut NoopObserver).expect("run");
        assert!(report.best_value < 0.05, "{survival:?}: best {}", report.best_value);
    }
}
