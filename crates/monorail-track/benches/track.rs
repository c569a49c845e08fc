//! Criterion benches of monorail-track: generating a 4-rail × 2 km guideway at 5 mm spacing
//! (inverse-FFT method; target ≤ 20 ms) and one 4-rail evaluation at a position (target ≤ 20 ns).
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
    // Positions stride through the track so successive calls do not hit the same cache line
    // (a vehicle's 24 tyres are spread over ~15 m; this is the harder, cache-missing case).
    let mut x_m = 0.0;
    group.bench_function("all_4_rails", |b| {
        b.iter(|| {
            x_m = (x_m + 7.3137) % 1999.0;
            guideway.sample_all(black_box(x_m))
        })
    });
    let mut x_m = 0.0;
    group.bench_function("one_rail", |b| {
        b.iter(|| {
            x_m = (x_m + 7.3137) % 1999.0;
            guideway.sample(Rail::LeftRunning, black_box(x_m))
        })
    });
    group.finish();
}

criterion_group!(benches, generation, evaluation);
criterion_main!(benches);
