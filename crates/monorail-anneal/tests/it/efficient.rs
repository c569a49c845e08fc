//! The efficient optimiser (`minimise_efficient`): convergence goals, determinism across
//! workers, checkpoint/resume, bounds, invalid points, budget and stop reasons.
//!
//! The goals are evaluation counts, not times. Measured with this implementation (10 seeds
//! each, the default preset): Rastrigin-10 f < 10⁻² within at most 4 657 evaluations,
//! Rastrigin-30 within 24 969, Ackley-30 within 24 589, Eq. (50) within 0.01 of its minimum
//! within 40 929 (seed 0; the others within 32 912). The fast tests allow about three times
//! the worst measured count on Rastrigin-10 and the 71 k goal on Eq. (50), so that a harmless
//! change of the random stream does not fail them while a real regression (MSSA needs
//! 79 k–387 k) still does. The goals on 30 dimensions (68 k, 10 of 10 seeds) and Eq. (50) in
//! 10 of 10 seeds run with `MONORAIL_SLOW_TESTS=1`.

use std::{
    num::NonZeroUsize,
    ops::ControlFlow,
    sync::atomic::{AtomicU64, Ordering},
};

use monorail_anneal::{
    AnnealError, Bounds, EQ50_MINIMUM, EfficientConfig, EfficientReport, EfficientState, Failure,
    FnProblem, InvalidPoint, IterationRecord, NewBest, NoopObserver, Observer, Parallelism,
    Problem, StopReason, TestFunction, TestProblem, minimise_efficient, resume_efficient,
};
use proptest::prelude::*;

fn slow_tests() -> bool {
    std::env::var_os("MONORAIL_SLOW_TESTS").is_some_and(|v| v == "1")
}

/// Evaluations to reach `target` for seeds `0..n_seeds` with at most `budget` evaluations
/// each (`None`: missed), with the final best values.
fn evaluations_to_target(
    function: TestFunction,
    dim: usize,
    target: f64,
    budget: u64,
    n_seeds: u64,
    batch_size: usize,
) -> Vec<(Option<u64>, f64)> {
    let problem = TestProblem::new(function, dim).expect("standard box");
    (0..n_seeds)
        .map(|seed| {
            let mut config = EfficientConfig::default_preset(dim, seed).with_batch_size(batch_size);
            config.max_iterations = None;
            config.max_evaluations = Some(budget);
            config.target_value = Some(target);
            config.parallelism = Parallelism::Sequential;
            let report = minimise_efficient(&problem, &config, &mut NoopObserver).expect("run");
            assert!(report.stats.n_evaluations <= budget);
            // No value below the known minimum: every point was inside the box.
            assert!(report.best_value >= function.minimum(dim) - 1e-9, "{}", report.best_value);
            let hit = report.stop_reason == StopReason::TargetReached;
            (hit.then_some(report.stats.n_evaluations), report.best_value)
        })
        .collect()
}

fn assert_all_hit(name: &str, runs: &[(Option<u64>, f64)]) {
    let missed: Vec<_> = runs.iter().enumerate().filter(|(_, r)| r.0.is_none()).collect();
    assert!(missed.is_empty(), "{name}: seeds missed the target: {missed:?} (all: {runs:?})");
}

#[test]
fn rastrigin_10d_reaches_the_global_minimum_in_ten_of_ten_seeds() {
    // Worst measured: 4 657 evaluations (MSSA default: 86 265).
    let runs = evaluations_to_target(TestFunction::Rastrigin, 10, 1e-2, 15_000, 10, 1);
    assert_all_hit("rastrigin-10", &runs);
}

#[test]
fn eq50_comes_within_a_hundredth_of_its_minimum_in_five_seeds() {
    // Seeds 0–4 measured: 40 929, 19 621, 20 115, 19 074, 32 912 evaluations (MSSA default:
    // 341 k–387 k); the budget is the goal.
    let runs = evaluations_to_target(TestFunction::Eq50, 34, EQ50_MINIMUM + 0.01, 71_000, 5, 1);
    assert_all_hit("eq50", &runs);
}

#[test]
fn wide_batches_still_reach_the_target() {
    // Batches of 8 (the local search polls 4 coordinates at a time) on Rastrigin-10.
    let runs = evaluations_to_target(TestFunction::Rastrigin, 10, 1e-2, 30_000, 5, 8);
    assert_all_hit("rastrigin-10, batch 8", &runs);
}

#[test]
fn slow_goals_rastrigin_ackley_30d_and_eq50_in_ten_of_ten_seeds() {
    if !slow_tests() {
        return; // MONORAIL_SLOW_TESTS=1 runs it (about a second at opt-level 2)
    }
    let rastrigin = evaluations_to_target(TestFunction::Rastrigin, 30, 1e-2, 68_000, 10, 1);
    assert_all_hit("rastrigin-30", &rastrigin);
    let ackley = evaluations_to_target(TestFunction::Ackley, 30, 1e-2, 68_000, 10, 1);
    assert_all_hit("ackley-30", &ackley);
    let eq50 = evaluations_to_target(TestFunction::Eq50, 34, EQ50_MINIMUM + 0.01, 71_000, 10, 1);
    assert_all_hit("eq50", &eq50);
}

fn pool(n_threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(n_threads).build().expect("thread pool")
}

fn short_config(seed: u64, batch_size: usize) -> EfficientConfig {
    let mut config = EfficientConfig::default_preset(6, seed).with_batch_size(batch_size);
    config.max_iterations = Some(60);
    config.parallelism = Parallelism::CurrentPool;
    config
}

#[test]
fn a_seed_gives_the_same_run_for_every_worker_count_and_parallelism() {
    let problem = TestProblem::new(TestFunction::Ackley, 6).expect("standard box");
    for batch_size in [1, 3, 8] {
        let config = short_config(7, batch_size);
        let run = |n_threads| {
            pool(n_threads)
                .install(|| minimise_efficient(&problem, &config, &mut NoopObserver))
                .expect("run")
        };
        // `Debug` prints every f64 with round-trip precision: equal strings ⇔ equal bits.
        let one = format!("{:?}", run(1));
        assert_eq!(format!("{:?}", run(2)), one, "batch {batch_size}: 1 vs 2 threads");
        let mut sequential = config.clone();
        sequential.parallelism = Parallelism::Sequential;
        let seq = minimise_efficient(&problem, &sequential, &mut NoopObserver).expect("run");
        assert_eq!(format!("{seq:?}"), one, "batch {batch_size}: sequential");
        let mut private = config.clone();
        private.parallelism = Parallelism::Threads(NonZeroUsize::new(2).expect("2 > 0"));
        let private = minimise_efficient(&problem, &private, &mut NoopObserver).expect("run");
        assert_eq!(format!("{private:?}"), one, "batch {batch_size}: private pool");
    }
}

/// Records the sizes of the batches the optimiser hands to the problem.
struct BatchSizes {
    bounds: Bounds,
    sizes: std::sync::Mutex<Vec<usize>>,
}

impl Problem for BatchSizes {
    type Error = std::convert::Infallible;

    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn evaluate(&self, x: &[f64]) -> Result<f64, Self::Error> {
        Ok(TestFunction::Rastrigin.evaluate(x))
    }

    fn evaluate_batch(
        &self,
        points: &[f64],
        out: &mut [Result<f64, Self::Error>],
        _parallelism: Parallelism,
    ) {
        assert_eq!(points.len(), out.len() * self.bounds.dim());
        self.sizes.lock().expect("not poisoned").push(out.len());
        for (x, slot) in points.chunks_exact(self.bounds.dim()).zip(out.iter_mut()) {
            *slot = self.evaluate(x);
        }
    }
}

#[test]
fn batches_are_as_wide_as_configured() {
    let dim = 12;
    let problem = BatchSizes {
        bounds: TestFunction::Rastrigin.bounds(dim).expect("box"),
        sizes: std::sync::Mutex::new(Vec::new()),
    };
    let mut config = EfficientConfig::default_preset(dim, 3).with_batch_size(8);
    config.max_iterations = Some(30);
    let report = minimise_efficient(&problem, &config, &mut NoopObserver).expect("run");
    let sizes = problem.sizes.into_inner().expect("not poisoned");
    assert_eq!(sizes.len() as u64, report.stats.n_batches);
    assert_eq!(sizes.iter().sum::<usize>() as u64, report.stats.n_evaluations);
    assert!(sizes.iter().all(|&n| (1..=8).contains(&n)), "{sizes:?}");
    // Chains of 1 + 12 proposals come as 8 + 5; local-search polls as 8 (4 coordinates × 2).
    let full = sizes.iter().filter(|&&n| n == 8).count();
    assert!(full * 2 > sizes.len() / 2, "most batches are full: {sizes:?}");
}

/// Keeps the JSON of the `wanted`-th checkpoint offered, optionally stopping the run there.
struct Grab {
    wanted: usize,
    seen: usize,
    json: Option<String>,
    in_local_search: bool,
    stop: bool,
}

impl<E> Observer<E> for Grab {
    fn on_efficient_checkpoint(&mut self, state: &EfficientState) -> ControlFlow<()> {
        self.seen += 1;
        if self.seen == self.wanted {
            self.json = Some(serde_json::to_string(state).expect("state serialises"));
            self.in_local_search = state.in_local_search();
            if self.stop {
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    }
}

#[test]
fn resuming_any_checkpoint_reproduces_the_uninterrupted_run() {
    let problem = TestProblem::new(TestFunction::Rastrigin, 4).expect("standard box");
    for batch_size in [1, 4] {
        let mut config = short_config(21, batch_size);
        config.parallelism = Parallelism::Sequential;
        config.checkpoint_every_batches = Some(5);
        let full = minimise_efficient(&problem, &config, &mut NoopObserver).expect("run");
        let full_text = format!("{full:?}");
        let mut kinds = (false, false);
        for wanted in [1, 2, 7, 13, 40, 77] {
            for stop in [false, true] {
                let mut grab = Grab { wanted, seen: 0, json: None, in_local_search: false, stop };
                let first = minimise_efficient(&problem, &config, &mut grab).expect("run");
                if stop {
                    assert_eq!(first.stop_reason, StopReason::Observer);
                }
                let json = grab.json.expect("checkpoint offered");
                let state: EfficientState = serde_json::from_str(&json).expect("deserialises");
                let resumed = resume_efficient(&problem, state, &mut NoopObserver).expect("run");
                assert_eq!(format!("{resumed:?}"), full_text, "batch {batch_size}, {wanted}");
                kinds.0 |= grab.in_local_search;
                kinds.1 |= !grab.in_local_search;
            }
        }
        assert_eq!(kinds, (true, true), "checkpoints inside and outside a local search");
    }
}

#[test]
fn a_checkpoint_refuses_another_problem() {
    let problem = TestProblem::new(TestFunction::Rastrigin, 3).expect("standard box");
    let mut grab = Grab { wanted: 3, seen: 0, json: None, in_local_search: false, stop: true };
    minimise_efficient(&problem, &short_config(1, 2), &mut grab).expect("run");
    let state: EfficientState = serde_json::from_str(&grab.json.expect("taken")).expect("parse");
    let other = FnProblem::new(Bounds::cube(3, -1.0, 1.0).expect("box"), |x: &[f64]| {
        Ok::<f64, String>(x[0])
    });
    let err = resume_efficient(&other, state, &mut NoopObserver).expect_err("bounds differ");
    assert_eq!(err, AnnealError::CheckpointBoundsMismatch { checkpoint_dim: 3, problem_dim: 3 });
}

/// Sphere around the box centre that counts evaluations outside the box.
struct Watchdog {
    bounds: Bounds,
    outside: AtomicU64,
    evaluated: AtomicU64,
}

impl Problem for Watchdog {
    type Error = std::convert::Infallible;

    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn evaluate(&self, x: &[f64]) -> Result<f64, Self::Error> {
        self.evaluated.fetch_add(1, Ordering::Relaxed);
        if !self.bounds.contains(x) {
            self.outside.fetch_add(1, Ordering::Relaxed);
        }
        let (lo, hi) = (self.bounds.lower(), self.bounds.upper());
        // Minimum on a face (x_j = lower) for even j, in the middle for odd j.
        Ok(x.iter()
            .enumerate()
            .map(|(j, v)| {
                let u = (v - lo[j]) / (hi[j] - lo[j]);
                if j % 2 == 0 { u } else { (u - 0.5).powi(2) }
            })
            .sum())
    }
}

fn boxes() -> impl Strategy<Value = Bounds> {
    (1usize..6)
        .prop_flat_map(|dim| {
            (
                proptest::collection::vec(-1e6f64..1e6, dim),
                proptest::collection::vec(-6.0f64..6.0, dim),
            )
        })
        .prop_map(|(lower, log_width)| {
            let upper = lower.iter().zip(&log_width).map(|(lo, lw)| lo + 10f64.powf(*lw)).collect();
            Bounds::new(lower, upper).expect("positive widths")
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn every_evaluated_point_lies_inside_the_box(
        bounds in boxes(),
        batch_size in 1usize..9,
        visiting_scale in 1e-3f64..1e3,
        initial_step in 1e-4f64..1.0,
        global in 0usize..4,
        seed in any::<u64>(),
    ) {
        let problem = Watchdog { bounds, outside: AtomicU64::new(0), evaluated: AtomicU64::new(0) };
        let dim = problem.bounds.dim();
        let mut config = EfficientConfig::default_preset(dim, seed).with_batch_size(batch_size);
        config.max_iterations = Some(40);
        config.visiting_scale = visiting_scale;
        config.global_moves_per_chain = Some(global);
        if let Some(ls) = config.local_search.as_mut() {
            ls.initial_step = initial_step;
        }
        config.parallelism = Parallelism::Sequential;
        let report = minimise_efficient(&problem, &config, &mut NoopObserver).expect("run");
        prop_assert_eq!(problem.outside.load(Ordering::Relaxed), 0);
        prop_assert_eq!(problem.evaluated.load(Ordering::Relaxed), report.stats.n_evaluations);
        prop_assert!(problem.bounds.contains(&report.best_x));
    }

    #[test]
    fn the_budget_is_never_exceeded(
        budget in 1u64..400,
        batch_size in 1usize..7,
        seed in any::<u64>(),
    ) {
        let problem = TestProblem::new(TestFunction::Ackley, 5).expect("standard box");
        let mut config = EfficientConfig::for_budget(5, seed, budget.max(batch_size as u64))
            .with_batch_size(batch_size);
        config.parallelism = Parallelism::Sequential;
        let report = minimise_efficient(&problem, &config, &mut NoopObserver).expect("run");
        let budget = budget.max(batch_size as u64);
        prop_assert!(report.stats.n_evaluations <= budget);
        prop_assert_eq!(report.stop_reason, StopReason::EvaluationBudget);
        // The batch that was refused would have exceeded the budget: at most one batch short.
        prop_assert!(report.stats.n_evaluations + batch_size as u64 + 1 > budget);
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Diverged {
    x0: f64,
}

/// Sphere around (−0.5, …) on [−1, 1]^3 that fails for x₀ < 0 (covering the unconstrained
/// minimum) and is NaN for x₁ > 0.5: the best valid point is x₀ = 0, x₁ = x₂ = −0.5.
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
    iterations: Vec<IterationRecord>,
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
        if let Some(&last) = self.bests.last() {
            assert!(event.value < last, "the best only improves");
        }
        self.bests.push(event.value);
    }

    fn on_iteration(&mut self, record: &IterationRecord) -> ControlFlow<()> {
        self.iterations.push(record.clone());
        ControlFlow::Continue(())
    }
}

#[test]
fn invalid_points_are_counted_reported_and_never_kept() {
    let problem = half_broken();
    for batch_size in [1, 4] {
        let mut observer = Counter::default();
        let mut config = EfficientConfig::default_preset(3, 5).with_batch_size(batch_size);
        config.max_iterations = Some(200);
        let report = minimise_efficient(&problem, &config, &mut observer).expect("run");
        assert!(observer.failed > 0 && observer.non_finite > 0, "both kinds were hit");
        assert_eq!(report.stats.n_failed, observer.failed);
        assert_eq!(report.stats.n_non_finite, observer.non_finite);
        assert_eq!(report.stop_reason, StopReason::MaxIterations);
        assert_eq!(report.n_iterations, 200);
        assert_eq!(observer.iterations, report.history);
        assert!(report.best_x[0] >= 0.0 && report.best_x[1] <= 0.5);
        assert_eq!(observer.bests.last().copied(), Some(report.best_value));
        // The constrained optimum (0, −0.5, −0.5) has value 0.25, on the edge of the failing
        // region (not a face of the box), which the coordinate search approaches only by
        // shrinking its steps: measured 0.2559 (batch 1); 0.02 above the optimum is near it.
        assert!((0.25..0.27).contains(&report.best_value), "{}", report.best_value);
        for record in &report.history {
            assert!(record.current_value.is_finite() && record.best_value <= record.current_value);
        }
    }
}

#[test]
fn an_objective_that_always_fails_ends_with_no_valid_evaluation() {
    let problem = FnProblem::new(Bounds::cube(2, 0.0, 1.0).expect("box"), |_: &[f64]| {
        Err::<f64, &str>("never")
    });
    let mut config = EfficientConfig::default_preset(2, 0).with_batch_size(3);
    config.max_iterations = Some(10);
    let err = minimise_efficient(&problem, &config, &mut NoopObserver).expect_err("nothing valid");
    assert_eq!(err, AnnealError::NoValidEvaluation { n_evaluations: 30 });
}

#[test]
fn stop_reasons() {
    let problem = TestProblem::new(TestFunction::Rastrigin, 4).expect("standard box");
    let run = |config: &EfficientConfig| -> EfficientReport {
        minimise_efficient(&problem, config, &mut NoopObserver).expect("run")
    };
    let mut target = EfficientConfig::default_preset(4, 2);
    target.target_value = Some(0.5);
    let report = run(&target);
    assert_eq!(report.stop_reason, StopReason::TargetReached);
    assert!(report.best_value <= 0.5);
    assert_eq!(report.best_found_at, report.stats.n_evaluations, "stops at the hit");

    let mut stagnation = EfficientConfig::default_preset(4, 2);
    stagnation.stagnation =
        Some(monorail_anneal::Stagnation { levels: 5, abs_tolerance: 0.0, rel_tolerance: 0.0 });
    let report = run(&stagnation);
    assert_eq!(report.stop_reason, StopReason::Stagnation);
    assert!(report.n_iterations < 1000);

    let mut budget = EfficientConfig::default_preset(4, 2);
    budget.max_evaluations = Some(777);
    let report = run(&budget);
    assert_eq!(report.stop_reason, StopReason::EvaluationBudget);
    assert!(report.stats.n_evaluations <= 777);

    // Restarts happen once T(i) < 2·10⁻⁵·T₀ (after 1246 iterations at κ = 1; κ = 50 → 25).
    let mut restarts = EfficientConfig::default_preset(4, 2);
    restarts.cooling_speed = 50.0;
    restarts.max_iterations = Some(100);
    let report = run(&restarts);
    assert_eq!(report.stop_reason, StopReason::MaxIterations);
    assert!(report.n_restarts >= 3, "{} restarts", report.n_restarts);

    struct StopAt(u64);
    impl<E> Observer<E> for StopAt {
        fn on_iteration(&mut self, record: &IterationRecord) -> ControlFlow<()> {
            if record.iteration_idx + 1 >= self.0 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }
    }
    let report =
        minimise_efficient(&problem, &EfficientConfig::default_preset(4, 2), &mut StopAt(7))
            .expect("run");
    assert_eq!(report.stop_reason, StopReason::Observer);
    assert_eq!(report.history.len(), 7);
}

#[test]
fn invalid_configurations_are_refused() {
    let problem = TestProblem::new(TestFunction::Rastrigin, 2).expect("standard box");
    let base = EfficientConfig::default_preset(2, 0);
    let cases: Vec<(EfficientConfig, &str)> = vec![
        (EfficientConfig { batch_size: 0, ..base.clone() }, "batch_size"),
        (EfficientConfig { visiting_parameter: 3.0, ..base.clone() }, "visiting_parameter"),
        (EfficientConfig { acceptance_parameter: 1.0, ..base.clone() }, "acceptance_parameter"),
        (EfficientConfig { cooling_speed: 0.5, ..base.clone() }, "cooling_speed"),
        (EfficientConfig { max_iterations: None, ..base.clone() }, "max_iterations"),
        (
            EfficientConfig { restart_temperature_ratio: 1.0, ..base.clone() },
            "restart_temperature_ratio",
        ),
    ];
    for (config, field) in cases {
        match minimise_efficient(&problem, &config, &mut NoopObserver) {
            Err(AnnealError::InvalidParameter { field: got, .. }) => assert_eq!(got, field),
            other => panic!("{field}: expected InvalidParameter, got {other:?}"),
        }
    }
    let small = EfficientConfig { max_evaluations: Some(3), ..base.with_batch_size(4) };
    assert_eq!(
        minimise_efficient(&problem, &small, &mut NoopObserver).expect_err("too small"),
        AnnealError::BudgetTooSmall { budget: 3, needed: 4 }
    );
}

#[test]
fn the_budget_preset_beats_mssa_on_a_14d_problem_with_3000_evaluations() {
    // The quick-preset use case: 14 dimensions, 3 000 evaluations. Ackley-14, 5 seeds: the
    // efficient optimiser ends below 0.05 in every seed (measured ≤ 9.6·10⁻³ over 10 seeds),
    // the MSSA default fitted to the same budget near 13.
    let problem = TestProblem::new(TestFunction::Ackley, 14).expect("standard box");
    for seed in 0..5 {
        let mut config = EfficientConfig::for_budget(14, seed, 3_000);
        config.parallelism = Parallelism::Sequential;
        let report = minimise_efficient(&problem, &config, &mut NoopObserver).expect("run");
        assert!(report.stats.n_evaluations <= 3_000);
        assert!(report.best_value < 0.05, "seed {seed}: {}", report.best_value);
        let mut mssa = monorail_anneal::MssaConfig::default_for_budget(14, seed, 3_000);
        mssa.parallelism = Parallelism::Sequential;
        let mssa = monorail_anneal::minimise(&problem, &mssa, &mut NoopObserver).expect("run");
        assert!(report.best_value < mssa.best_value, "seed {seed}");
    }
}

/// Keeps every checkpoint offered, as JSON.
struct KeepAll(Vec<String>);

impl<E> Observer<E> for KeepAll {
    fn on_efficient_checkpoint(&mut self, state: &EfficientState) -> ControlFlow<()> {
        self.0.push(serde_json::to_string(state).expect("state serialises"));
        ControlFlow::Continue(())
    }
}

#[test]
fn every_offered_checkpoint_validates_and_edited_fields_are_named() {
    let problem = TestProblem::new(TestFunction::Rastrigin, 4).expect("standard box");
    let mut config = short_config(5, 3);
    config.parallelism = Parallelism::Sequential;
    config.checkpoint_every_batches = Some(1);
    let mut all = KeepAll(Vec::new());
    minimise_efficient(&problem, &config, &mut all).expect("run");
    assert!(all.0.len() > 50, "{} checkpoints", all.0.len());
    // No false alarm: every state the optimiser itself offers passes the field checks.
    for (idx, json) in all.0.iter().enumerate() {
        let state: EfficientState = serde_json::from_str(json).expect("deserialises");
        state.validate(problem.bounds()).unwrap_or_else(|err| panic!("checkpoint {idx}: {err}"));
    }
    // An edited field is refused by name (each edit keeps the JSON well-formed).
    let base: serde_json::Value = serde_json::from_str(&all.0[all.0.len() / 2]).expect("json");
    type Edit = fn(&mut serde_json::Value);
    let edits: [(&str, Edit); 6] = [
        ("current_x", |s| s["current_x"][0] = 1e300.into()),
        ("best_x", |s| s["best_x"][1] = (-1e300).into()),
        ("rng", |s| s["rng"] = serde_json::json!({ "s": [0, 0, 0, 0] })),
        ("temperature", |s| s["temperature"] = (-1.0).into()),
        ("iteration_idx", |s| s["restart_iteration"] = 1_000_000.into()),
        ("stats", |s| s["stats"]["n_failed"] = 1_000_000_000.into()),
    ];
    for (field, edit) in edits {
        let mut value = base.clone();
        edit(&mut value);
        let state: EfficientState = serde_json::from_value(value).expect("still a state");
        let err = state.validate(problem.bounds()).expect_err(field);
        assert_eq!(err, AnnealError::CorruptCheckpoint { field }, "{field}");
    }
}
