//! Time to target on the paper's Eq. (50) ([−5, 5]³⁴, minimum −849.098): MSSA against the GA
//! (paper Fig. 10: SA 0.028 s vs GA 1.06 s). Sequential evaluation, seed 0, each run stopping
//! at its target. Runs twice: criterion's wall clock (`…/wall`) and the thread's CPU time
//! (`…/cpu`, Linux), which is the better figure on a shared machine.
//!
//! Run: `cargo bench -p monorail-anneal --bench time_to_target`.

use std::time::Duration;

use criterion::{
    Criterion, SamplingMode, criterion_group, criterion_main, measurement::Measurement,
};
use monorail_anneal::{
    GaConfig, MssaConfig, NoopObserver, Parallelism, StopReason, TestFunction, TestProblem,
    minimise, minimise_ga,
};

mod common;

use common::{ThreadCpuTime, thread_cpu_ns};

fn time_to_target<M: Measurement>(c: &mut Criterion<M>, clock: &str) {
    let problem = TestProblem::new(TestFunction::Eq50, 34).expect("standard box");
    let mut group = c.benchmark_group(format!("eq50_time_to_target/{clock}"));
    group.sample_size(10).measurement_time(Duration::from_secs(6));
    group.sampling_mode(SamplingMode::Flat);
    for target in [-840.0, -848.0] {
        let mut mssa = MssaConfig::default_preset(34, 0);
        mssa.target_value = Some(target);
        mssa.parallelism = Parallelism::Sequential;
        let mut ga = GaConfig::standard(0);
        ga.max_generations = None;
        ga.max_evaluations = Some(2_000_000);
        ga.target_value = Some(target);
        ga.parallelism = Parallelism::Sequential;
        // Both must actually reach the target, or the timing means nothing.
        let m = minimise(&problem, &mssa, &mut NoopObserver).expect("run");
        let g = minimise_ga(&problem, &ga, &mut NoopObserver).expect("run");
        assert_eq!(m.stop_reason, StopReason::TargetReached, "MSSA missed {target}");
        assert_eq!(g.stop_reason, StopReason::TargetReached, "GA missed {target}");
        println!(
            "target {target}: MSSA {} evaluations, GA {} evaluations",
            m.stats.n_evaluations, g.stats.n_evaluations
        );
        group.bench_function(format!("mssa_default_to_{target}"), |b| {
            b.iter(|| minimise(&problem, &mssa, &mut NoopObserver).expect("run").best_value)
        });
        group.bench_function(format!("ga_to_{target}"), |b| {
            b.iter(|| minimise_ga(&problem, &ga, &mut NoopObserver).expect("run").best_value)
        });
    }
    let mut paper = MssaConfig::paper(0);
    paper.target_value = Some(-840.0);
    paper.parallelism = Parallelism::Sequential;
    let p = minimise(&problem, &paper, &mut NoopObserver).expect("run");
    assert_eq!(p.stop_reason, StopReason::TargetReached, "paper preset missed -840");
    println!("target -840: MSSA (paper preset) {} evaluations", p.stats.n_evaluations);
    group.bench_function("mssa_paper_to_-840", |b| {
        b.iter(|| minimise(&problem, &paper, &mut NoopObserver).expect("run").best_value)
    });
    group.finish();
}

fn wall(c: &mut Criterion) {
    time_to_target(c, "wall");
}

fn cpu(c: &mut Criterion<ThreadCpuTime>) {
    if thread_cpu_ns().is_none() {
        return; // not Linux: the wall-clock group stands alone
    }
    time_to_target(c, "cpu");
}

criterion_group!(wall_benches, wall);
criterion_group! {
    name = cpu_benches;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = cpu
}
criterion_main!(wall_benches, cpu_benches);
