//! Criterion bench `vehicle_run`: one evaluation of the default SAFEGE vehicle — 20 s simulated
//! at 60 km/h on the default irregular guideway, from static equilibrium (issue 9; target
//! ≤ 100 ms median on one core, ≥ 200× real time).
//!
//! - `vehicle_run/run_case_20s`: everything one optimiser evaluation does — build the model,
//!   synthesise the guideway, solve the equilibrium, integrate and record.
//! - `vehicle_run/simulate_20s`: integration and recording only, from a settled model.
//! - `vehicle_run/rhs`: one right-hand side of the vehicle ODE.
//!
//! Profiling hook: with `MONORAIL_PROFILE_ONCE=1` the binary runs `run_case` once and exits
//! (for `valgrind --tool=callgrind`), instead of benchmarking.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use monorail_dynamics::OdeSystem;
use monorail_dynamics::vehicle::{VehicleDescription, VehicleModel, run_case};

fn bench_vehicle(c: &mut Criterion) {
    let description = VehicleDescription::safege_default();
    if std::env::var_os("MONORAIL_PROFILE_ONCE").is_some() {
        let output = run_case(&description).expect("the default case runs");
        black_box(output);
        return;
    }
    let mut group = c.benchmark_group("vehicle_run");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));
    group.bench_function("run_case_20s", |b| {
        b.iter(|| run_case(black_box(&description)).expect("the default case runs"))
    });
    let mut model = VehicleModel::new(&description).expect("the default model builds");
    let equilibrium = model.settle().expect("the default model settles");
    group.bench_function("simulate_20s", |b| {
        b.iter(|| {
            model
                .simulate(&equilibrium, black_box(&equilibrium.state), 20.0, 2.0)
                .expect("the default case runs")
        })
    });
    let mut dydt = vec![0.0; equilibrium.state.len()];
    group.bench_function("rhs", |b| {
        b.iter(|| model.system_mut().rhs(black_box(1.0), black_box(&equilibrium.state), &mut dydt))
    });
    group.finish();
}

criterion_group!(benches, bench_vehicle);
criterion_main!(benches);
