//! Optimiser overhead per evaluation: MSSA and the GA on a trivial objective (one load), so the
//! time measured is the optimiser's own (proposal, reflection, Metropolis, bookkeeping).
//!
//! Run: `cargo bench -p monorail-anneal --bench overhead`. Target: ≤ 100 ns per evaluation
//! for sequential MSSA. Divide the reported time by the element count (criterion prints it as
//! throughput, elements = evaluations).

use std::{convert::Infallible, hint::black_box, time::Duration};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use monorail_anneal::{
    Bounds, FnProblem, GaConfig, MssaConfig, NoopObserver, Parallelism, minimise, minimise_ga,
};

const DIM: usize = 10;

fn trivial() -> FnProblem<impl Fn(&[f64]) -> Result<f64, Infallible> + Sync> {
    let bounds = Bounds::cube(DIM, -1.0, 1.0).expect("valid box");
    FnProblem::new(bounds, |x: &[f64]| Ok(black_box(x[0])))
}

fn mssa_config(parallelism: Parallelism) -> MssaConfig {
    // The paper's schedule: 5 + 88 levels × 100 trials × 5 chains = 44 005 evaluations.
    let mut config = MssaConfig::paper(1);
    config.parallelism = parallelism;
    config
}

fn bench(c: &mut Criterion) {
    let problem = trivial();
    let mut group = c.benchmark_group("overhead_d10");
    group.sample_size(20).measurement_time(Duration::from_secs(4));

    let config = mssa_config(Parallelism::Sequential);
    let n_evals = minimise(&problem, &config, &mut NoopObserver).expect("run").stats.n_evaluations;
    group.throughput(Throughput::Elements(n_evals));
    group.bench_function("mssa_sequential", |b| {
        b.iter(|| minimise(&problem, &config, &mut NoopObserver).expect("run").best_value)
    });

    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("pool");
    let config = mssa_config(Parallelism::CurrentPool);
    group.bench_function("mssa_rayon_2_threads", |b| {
        b.iter(|| {
            pool.install(|| minimise(&problem, &config, &mut NoopObserver)).expect("run").best_value
        })
    });

    let mut ga = GaConfig::standard(1);
    ga.max_generations = Some(440);
    ga.parallelism = Parallelism::Sequential;
    let n_evals = minimise_ga(&problem, &ga, &mut NoopObserver).expect("run").stats.n_evaluations;
    group.throughput(Throughput::Elements(n_evals));
    group.bench_function("ga_sequential", |b| {
        b.iter(|| minimise_ga(&problem, &ga, &mut NoopObserver).expect("run").best_value)
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
