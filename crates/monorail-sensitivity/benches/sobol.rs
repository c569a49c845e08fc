//! Saltelli sampling and Sobol' analysis at the paper's size: D = 34 parameters, N = 2¹⁴ base
//! rows (N(D + 2) = 589 824 model rows), analysis with 100 bootstrap resamples.
//!
//! SALib 1.6 on the same machine: `validation/salib/time_salib.py` (see `benches/README.md`).
//! A `_ci` group runs the same code at N = 2¹⁰ so CI can execute it quickly.

use std::{hint::black_box, time::Duration};

use criterion::{Criterion, criterion_group, criterion_main};
use monorail_sensitivity::{
    AnalysisConfig, ConvergenceCriteria, DesignConfig, EvaluationConfig, FailurePolicy,
    ModelOutputs, Parallelism, SaltelliDesign, Scrambling, SobolConfig, SobolG, analyse, evaluate,
};

const N_PARAMS: usize = 34;

fn model() -> SobolG {
    // A G-function with a spread of importances, like the paper's 34 vehicle parameters.
    SobolG::new((0..N_PARAMS).map(|i| (i as f64).powf(1.5) * 0.5).collect())
        .expect("valid coefficients")
}

fn design_config(n_base: usize) -> DesignConfig {
    DesignConfig {
        n_base,
        second_order: false,
        sequence: SobolConfig {
            skip: 0,
            scrambling: Scrambling::LinearMatrixShift { seed: 1 },
            resolution_bits: SobolConfig::SCIPY_BITS,
        },
    }
}

fn analysis_config(parallelism: Parallelism) -> AnalysisConfig {
    AnalysisConfig {
        n_resamples: 100,
        conf_level: 0.95,
        seed: 1,
        second_order: false,
        parallelism,
        convergence: ConvergenceCriteria { max_change: 0.05, max_conf: 0.05 },
    }
}

fn outputs(n_base: usize) -> ModelOutputs {
    let g = model();
    let design =
        SaltelliDesign::new(&g.parameter_space(), &design_config(n_base), Parallelism::CurrentPool)
            .expect("valid design");
    let config = EvaluationConfig {
        failure_policy: FailurePolicy::Fail,
        parallelism: Parallelism::CurrentPool,
    };
    evaluate(&g, &design, &config, &mut ()).expect("the G-function never fails").outputs
}

fn bench_size(c: &mut Criterion, group_name: &str, n_base: usize) {
    let space = model().parameter_space();
    let mut group = c.benchmark_group(group_name);
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    for (label, parallelism) in
        [("sequential", Parallelism::Sequential), ("all_threads", Parallelism::CurrentPool)]
    {
        group.bench_function(format!("sample/{label}"), |b| {
            b.iter(|| {
                SaltelliDesign::new(black_box(&space), &design_config(n_base), parallelism)
                    .expect("valid design")
            })
        });
    }
    let outputs = outputs(n_base);
    for (label, parallelism) in
        [("sequential", Parallelism::Sequential), ("all_threads", Parallelism::CurrentPool)]
    {
        group.bench_function(format!("analyse_100_resamples/{label}"), |b| {
            b.iter(|| analyse(black_box(&outputs), &analysis_config(parallelism)).expect("valid"))
        });
    }
    group.finish();
}

fn paper_size(c: &mut Criterion) {
    bench_size(c, "d34_n16384", 1 << 14);
}

fn ci_size(c: &mut Criterion) {
    bench_size(c, "d34_n1024_ci", 1 << 10);
}

criterion_group!(benches, paper_size, ci_size);
criterion_main!(benches);
