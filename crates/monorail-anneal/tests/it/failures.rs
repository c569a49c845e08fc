//! An objective that fails on part of the domain: failures are counted and reported, never
//! accepted, never the best, and the run completes.

use monorail_anneal::{
    AnnealError, Bounds, Failure, FnProblem, GaConfig, InvalidPoint, NewBest, NoopObserver,
    Observer, StopReason, minimise, minimise_ga,
};

#[derive(Debug, Clone, PartialEq)]
struct Diverged {
    x0: f64,
}

/// Sphere around (−0.5, …) on [−1, 1]^3 that fails for x₀ < 0 (covering the unconstrained
/// minimum) and is NaN for x₁ > 0.5. The best valid point is therefore x₀ = 0, x₁ = −0.5 …
fn half_broken() -> FnProblem<impl Fn(&[f64]) -> Result<f64, Diverged> + Sync> {
    let bounds = Bounds::cube(3, -1.0, 1.0).expect("valid box");
    FnProblem::new(bounds, |x: &[f64]| {
        if x[0] < 0.0 {
            Err(Diverged { x0: x[0] })
        } else if x[1] > 0.5 {
            Ok(f64::NAN)
        } else {
            Ok(x.iter().map(|v| (v + 0.5).powi(2)).sum())
        }
    })
}

#[derive(Default)]
struct Counter {
    failed: u64,
    non_finite: u64,
    bests: Vec<f64>,
}

impl Observer<Diverged> for Counter {
    fn on_invalid(&mut self, event: InvalidPoint<'_, Diverged>) {
        match event.failure {
            Failure::Error(err) => {
                assert!(err.x0 < 0.0 && err.x0 == event.x[0], "error carries its point");
                self.failed += 1;
            }
            Failure::NonFinite(value) => {
                assert!(value.is_nan() && event.x[1] > 0.5);
                self.non_finite += 1;
            }
        }
    }

    fn on_new_best(&mut self, event: NewBest<'_>) {
        assert!(event.x[0] >= 0.0 && event.x[1] <= 0.5, "an invalid point became best");
        self.bests.push(event.value);
    }
}

#[test]
fn mssa_counts_failures_and_never_keeps_them() {
    let problem = half_broken();
    let mut observer = Counter::default();
    let mut config = monorail_anneal::MssaConfig::default_preset(3, 5);
    config.parallelism = monorail_anneal::Parallelism::Sequential;
    let report = minimise(&problem, &config, &mut observer).expect("run completes");
    assert_eq!(report.stop_reason, StopReason::FinalTemperature);
    // Both kinds occur (the optimum sits on the face x₀ = 0 of the failing region), and each
    // is counted exactly once.
    assert!(report.stats.n_failed > 0 && report.stats.n_non_finite > 0, "{:?}", report.stats);
    assert_eq!(observer.failed, report.stats.n_failed);
    assert_eq!(observer.non_finite, report.stats.n_non_finite);
    let per_level: u64 =
        report.history.iter().flat_map(|l| &l.chains).map(|c| u64::from(c.n_invalid)).sum();
    assert!(per_level <= report.stats.n_invalid() && per_level > 0);
    // Never accepted, never best. A chain whose random start is invalid keeps that start with
    // EC = +∞ (Eq. 57) until its first valid move; any finite current value is a valid point.
    for chain in report.history.iter().flat_map(|l| &l.chains) {
        if chain.current_value.is_finite() {
            assert!(chain.current_x[0] >= 0.0 && chain.current_x[1] <= 0.5);
        }
    }
    let last = report.history.last().expect("levels ran");
    assert!(last.chains.iter().all(|c| c.current_value.is_finite()), "chains found valid points");
    assert!(report.best_x[0] >= 0.0 && report.best_x[1] <= 0.5);
    assert!(observer.bests.windows(2).all(|w| w[1] < w[0]), "bests strictly decrease");
    assert_eq!(observer.bests.last(), Some(&report.best_value));
    // The constrained optimum is (0, −0.5, −0.5) with value 0.25: reached to 1e-3.
    assert!((report.best_value - 0.25).abs() < 1e-3, "best {}", report.best_value);
}

#[test]
fn ga_counts_failures_and_never_keeps_them() {
    let problem = half_broken();
    let mut observer = Counter::default();
    let mut config = GaConfig::standard(2);
    config.max_generations = Some(30);
    config.parallelism = monorail_anneal::Parallelism::Sequential;
    let report = minimise_ga(&problem, &config, &mut observer).expect("run completes");
    assert_eq!(report.stop_reason, StopReason::MaxGenerations);
    assert!(report.stats.n_failed > 0 && report.stats.n_non_finite > 0);
    assert_eq!(observer.failed, report.stats.n_failed);
    assert_eq!(observer.non_finite, report.stats.n_non_finite);
    assert!(report.best_x[0] >= 0.0 && report.best_x[1] <= 0.5);
    let invalid: u64 = report.history.iter().map(|g| g.n_invalid).sum();
    assert_eq!(invalid, report.stats.n_invalid());
}

#[test]
fn an_objective_that_always_fails_gives_a_typed_error() {
    let bounds = Bounds::cube(2, 0.0, 1.0).expect("valid box");
    let problem = FnProblem::new(bounds, |_: &[f64]| Err::<f64, _>(Diverged { x0: 0.0 }));
    let config = crate::short_config(2, 0);
    let err = minimise(&problem, &config, &mut NoopObserver).expect_err("nothing valid");
    assert!(matches!(err, AnnealError::NoValidEvaluation { n_evaluations } if n_evaluations > 0));
    let mut ga = GaConfig::standard(0);
    ga.max_generations = Some(2);
    let err = minimise_ga(&problem, &ga, &mut NoopObserver).expect_err("nothing valid");
    assert_eq!(err, AnnealError::NoValidEvaluation { n_evaluations: 100 + 2 * 100 });
}
