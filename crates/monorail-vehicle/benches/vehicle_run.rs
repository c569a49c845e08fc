//! Criterion bench `vehicle_run`: one evaluation of the default SAFEGE vehicle — 20 s simulated
//! at 60 km/h on the default irregular guideway, from static equilibrium (target
//! ≤ 100 ms median on one core, ≥ 200× real time).
//!
//! - `run_case_20s`: everything one optimiser evaluation does — build the model, synthesise
//!   the guideway, solve the equilibrium, integrate and record.
//! - `simulate_20s`: integration and recording only, from a settled model.
//! - `rhs`: one right-hand side of the vehicle ODE.
//! - `s_curve_20s`: the shipped S-curve scenario, 20 s at 60 km/h on the same vehicle and
//!   irregularity (build on the route, equilibrium on the steady route, integrate and record
//!   the curving outputs too): against `run_case_20s`, the cost of a run on a route (target
//!   ≤ 1.2×).
//!
//! Each is measured twice: `vehicle_run/…` on criterion's wall clock and `vehicle_run_cpu/…`
//! on the thread's CPU time (first field of `/proc/thread-self/schedstat`, Linux), which on a
//! shared, overloaded machine leaves out the time other processes hold the core (cache
//! contention still shows). The CPU group is skipped where that file is unreadable.
//!
//! Profiling hook: with `MONORAIL_PROFILE_ONCE=1` the binary runs `run_case` once and exits
//! (for `valgrind --tool=callgrind`), instead of benchmarking.

use std::hint::black_box;
use std::time::Duration;

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput, criterion_main};
use monorail_dynamics::OdeSystem;
use monorail_vehicle::{Scenario, VehicleDescription, VehicleModel, run_case};

/// The calling thread's CPU time in ns, from `/proc/thread-self/schedstat`.
fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// Criterion measurement on the thread's CPU time.
struct ThreadCpuTime;

/// Formats nanoseconds like criterion's wall clock.
struct NanosFormatter;

impl ValueFormatter for NanosFormatter {
    fn scale_values(&self, typical_value: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical_value < 1e3 {
            (1.0, "ns")
        } else if typical_value < 1e6 {
            (1e-3, "µs")
        } else if typical_value < 1e9 {
            (1e-6, "ms")
        } else {
            (1e-9, "s")
        };
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }

    fn scale_throughputs(&self, _: f64, _: &Throughput, values: &mut [f64]) -> &'static str {
        values.iter_mut().for_each(|v| *v = 1e9 / *v);
        "per s"
    }

    fn scale_for_machines(&self, _: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;

    fn start(&self) -> u64 {
        thread_cpu_ns().expect("invariant: checked readable before use")
    }

    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns().expect("invariant: checked readable before use").saturating_sub(start)
    }

    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }

    fn zero(&self) -> u64 {
        0
    }

    fn to_f64(&self, value: &u64) -> f64 {
        *value as f64
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        &NanosFormatter
    }
}

fn bench_group<M: Measurement>(c: &mut Criterion<M>, name: &str) {
    let description = VehicleDescription::safege_default();
    let mut group = c.benchmark_group(name);
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    group.bench_function("run_case_20s", |b| {
        b.iter(|| run_case(black_box(&description)).expect("the default case runs"))
    });
    let s_curve = Scenario::builtin("s_curve").expect("the shipped S-curve");
    group.bench_function("s_curve_20s", |b| {
        b.iter(|| s_curve.run(black_box(&description)).expect("the S-curve runs"))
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

fn main_benches() {
    if std::env::var_os("MONORAIL_PROFILE_ONCE").is_some() {
        let output =
            run_case(&VehicleDescription::safege_default()).expect("the default case runs");
        black_box(output);
        return;
    }
    let mut wall = Criterion::default().configure_from_args();
    bench_group(&mut wall, "vehicle_run");
    if thread_cpu_ns().is_some() {
        let mut cpu = Criterion::default().with_measurement(ThreadCpuTime).configure_from_args();
        bench_group(&mut cpu, "vehicle_run_cpu");
    }
}

criterion_main!(main_benches);
