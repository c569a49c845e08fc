//! Criterion benches of monorail-track: generating a 4-rail × 2 km guideway at 5 mm spacing
//! (inverse-FFT method; target ≤ 20 ms) and one 4-rail evaluation at a position (target ≤ 20 ns),
//! both in the integrator's streaming pattern and in a cache-missing worst case.
//!
//! Run: `cargo bench -p monorail-track --bench track`.

use std::{hint::black_box, time::Duration};

use criterion::{Criterion, criterion_group, criterion_main};
use monorail_track::{GermanLevel, Guideway, GuidewayConfig, Rail};

fn generation(c: &mut Criterion) {
    let config = GuidewayConfig::german(GermanLevel::LowInterference, 2000.0, 0.005, 42);
    let mut group = c.benchmark_group("generate");
    group.sample_size(20).measurement_time(Duration::from_secs(5));
    group.bench_function("fft_4_rails_2km_5mm", |b| {
        b.iter(|| Guideway::generate(black_box(&config)).expect("valid bench config"))
    });
    group.finish();
}

fn evaluation(c: &mut Criterion) {
    let config = GuidewayConfig::german(GermanLevel::LowInterference, 2000.0, 0.005, 42);
    let guideway = Guideway::generate(&config).expect("valid bench config");
    let mut group = c.benchmark_group("sample");
    group.measurement_time(Duration::from_secs(3));
    // The integrator's pattern: 24 tyres within ~15 m, each call a little further along, so
    // the rows are in cache. x advances 1 mm per call and wraps at 1990 m.
    let mut x_m = 5.0;
    group.bench_function("all_4_rails_streaming", |b| {
        b.iter(|| {
            x_m += 1e-3;
            if x_m > 1990.0 {
                x_m -= 1985.0;
            }
            guideway.sample_all(black_box(x_m))
        })
    });
    let mut x_m = 5.0;
    group.bench_function("one_rail_streaming", |b| {
        b.iter(|| {
            x_m += 1e-3;
            if x_m > 1990.0 {
                x_m -= 1985.0;
            }
            guideway.sample(Rail::LeftRunning, black_box(x_m))
        })
    });
    // The worst case: jumping 7.3 m per call through the 12.8 MB table, so every call misses
    // the caches (and often the TLB). Shows memory latency, not arithmetic.
    let mut x_m = 5.0;
    group.bench_function("all_4_rails_random", |b| {
        b.iter(|| {
            x_m += 7.3137;
            if x_m > 1990.0 {
                x_m -= 1985.0;
            }
            guideway.sample_all(black_box(x_m))
        })
    });
    group.finish();
}

criterion_group!(benches, generation, evaluation);
criterion_main!(benches);
