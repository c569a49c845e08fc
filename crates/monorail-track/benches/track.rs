//! Criterion benches of monorail-track: generating a 4-rail × 2 km guideway at 5 mm spacing
//! (inverse-FFT method; target ≤ 20 ms) and one 4-rail evaluation at a position (target ≤ 20 ns),
//! both in the integrator's streaming pattern and in a cache-missing worst case.
//!
//! Each bench runs twice: with criterion's wall clock (`…/wall`), and with the calling thread's
//! CPU time from `/proc/thread-self/schedstat` (`…/cpu`, Linux only; skipped elsewhere). On a
//! shared, overloaded machine the wall clock counts the time other processes hold the core; the
//! CPU time does not (cache contention still shows).
//!
//! Run: `cargo bench -p monorail-track --bench track`.

use std::{hint::black_box, time::Duration};

use criterion::{
    Criterion, SamplingMode, Throughput, criterion_group, criterion_main,
    measurement::{Measurement, ValueFormatter},
};
use monorail_track::{GermanLevel, Guideway, GuidewayConfig, Rail};

/// The calling thread's time on a CPU, in ns (first field of `/proc/thread-self/schedstat`).
/// The kernel updates it at scheduler ticks and switches, so it resolves milliseconds, not
/// nanoseconds: samples must be long (see the sampling mode below).
struct ThreadCpuTime;

fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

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
        "elem/s"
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

fn bench_config() -> GuidewayConfig {
    GuidewayConfig::german(GermanLevel::LowInterference, 2000.0, 0.005, 42)
}

fn generation<M: Measurement>(c: &mut Criterion<M>, clock: &str) {
    let config = bench_config();
    let mut group = c.benchmark_group(format!("generate/{clock}"));
    group.sample_size(20).measurement_time(Duration::from_secs(5));
    group.bench_function("fft_4_rails_2km_5mm", |b| {
        b.iter(|| Guideway::generate(black_box(&config)).expect("valid bench config"))
    });
    group.finish();
}

/// Advances x by `step_m` per call, wrapping inside the 2 km grid.
fn advance(x_m: &mut f64, step_m: f64) -> f64 {
    *x_m += step_m;
    if *x_m > 1990.0 {
        *x_m -= 1985.0;
    }
    *x_m
}

fn evaluation<M: Measurement>(c: &mut Criterion<M>, clock: &str) {
    let guideway = Guideway::generate(&bench_config()).expect("valid bench config");
    let mut group = c.benchmark_group(format!("sample/{clock}"));
    // Flat sampling: every sample runs the same ~30 ms batch, well above the scheduler-tick
    // granularity of the CPU-time clock (linear sampling would start with sub-ms samples).
    group.measurement_time(Duration::from_secs(3)).sampling_mode(SamplingMode::Flat);
    // The integrator's pattern: 24 tyres within ~15 m, each call a little further along, so
    // the rows are in cache. x advances 1 mm per call.
    let mut x_m = 5.0;
    group.bench_function("all_4_rails_streaming", |b| {
        b.iter(|| guideway.sample_all(black_box(advance(&mut x_m, 1e-3))))
    });
    let mut x_m = 5.0;
    group.bench_function("one_rail_streaming", |b| {
        b.iter(|| guideway.sample(Rail::LeftRunning, black_box(advance(&mut x_m, 1e-3))))
    });
    // The worst case: jumping 7.3 m per call through the 12.8 MB table, so every call misses
    // the caches (and often the TLB). Shows memory latency, not arithmetic.
    let mut x_m = 5.0;
    group.bench_function("all_4_rails_random", |b| {
        b.iter(|| guideway.sample_all(black_box(advance(&mut x_m, 7.3137))))
    });
    group.finish();
}

fn wall(c: &mut Criterion) {
    generation(c, "wall");
    evaluation(c, "wall");
}

fn cpu(c: &mut Criterion<ThreadCpuTime>) {
    if thread_cpu_ns().is_none() {
        return; // not Linux: the wall-clock group stands alone
    }
    generation(c, "cpu");
    evaluation(c, "cpu");
}

criterion_group!(wall_benches, wall);
criterion_group! {
    name = cpu_benches;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = cpu
}
criterion_main!(wall_benches, cpu_benches);
