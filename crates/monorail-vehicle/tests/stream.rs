//! A run whose metrics and summary accumulate as it goes (`metrics::run_streamed`) against the
//! whole record: bit for bit below two blocks (60 s recorded), on straight track and on a
//! route; beyond, exact where the metric is a sum or an extremum and close where it is
//! blockwise; and what the run keeps does not grow with its duration.

use monorail_metrics::{MetricsConfig, PerformanceReport};
use monorail_vehicle::{
    RunSummary, Scenario, VehicleDescription, VehicleModel,
    metrics::{STREAM_CHUNK_SAMPLES, performance_report, run_streamed},
};

fn batch(model: &mut VehicleModel) -> (PerformanceReport, RunSummary, usize) {
    let output = model.run().expect("run");
    let report = performance_report(&output, &MetricsConfig::project_default()).expect("metrics");
    (report, RunSummary::from_run(&output), output.time_s.len())
}

fn with_duration(duration_s: f64) -> VehicleDescription {
    let mut d = VehicleDescription::safege_default();
    d.run.duration_s = duration_s;
    d
}

/// Debug prints every f64 exactly (−0 and NaN included): equal text is equal bits.
fn bits<T: std::fmt::Debug>(value: &T) -> String {
    format!("{value:?}")
}

#[test]
fn the_default_run_streamed_gives_the_batch_report_and_summary_bit_for_bit() {
    let description = VehicleDescription::safege_default();
    let (report, summary, samples) = batch(&mut VehicleModel::new(&description).expect("model"));
    let mut model = VehicleModel::new(&description).expect("model");
    let streamed = run_streamed(&mut model, &MetricsConfig::project_default()).expect("run");
    assert_eq!(bits(&streamed.report.expect("metrics")), bits(&report));
    assert_eq!(bits(&streamed.summary), bits(&summary));
    assert_eq!(streamed.output.stats.samples, samples);
    assert!(streamed.output.time_s.is_empty(), "no record kept");
}

#[test]
fn a_route_run_streamed_gives_the_batch_curving_summary_bit_for_bit() {
    let scenario = Scenario::builtin("s_curve").expect("builtin").with_duration_s(8.0).expect("t");
    let base = VehicleDescription::safege_default();
    let (report, summary, _) = batch(&mut scenario.model(&base).expect("model"));
    assert!(summary.curving.is_some());
    let mut model = scenario.model(&base).expect("model");
    let streamed = run_streamed(&mut model, &MetricsConfig::project_default()).expect("run");
    assert_eq!(bits(&streamed.report.expect("metrics")), bits(&report));
    assert_eq!(bits(&streamed.summary), bits(&summary));
}

/// 72 s recorded: two 30 s blocks and a remainder. Sperling, wear, stress and damage, and
/// every summary figure but the radial-load standard deviation, are sums or extrema in the
/// whole-record order: bit for bit. ISO 2631 and noise are blockwise, the standard deviation
/// combined over blocks.
#[test]
fn beyond_two_blocks_only_the_blockwise_figures_move_and_only_a_little() {
    let description = with_duration(74.0);
    let (report, summary, _) = batch(&mut VehicleModel::new(&description).expect("model"));
    let mut model = VehicleModel::new(&description).expect("model");
    let streamed = run_streamed(&mut model, &MetricsConfig::project_default()).expect("run");
    let s_report = streamed.report.expect("metrics");
    assert_eq!(s_report.lateral_sperling.to_bits(), report.lateral_sperling.to_bits());
    assert_eq!(s_report.vertical_sperling.to_bits(), report.vertical_sperling.to_bits());
    assert_eq!(bits(&s_report.components), bits(&report.components));
    for (s, w) in s_report.sensor_points.iter().zip(&report.sensor_points) {
        assert_eq!(bits(&s.lateral_segments), bits(&w.lateral_segments));
        assert_eq!(bits(&s.vertical_segments), bits(&w.vertical_segments));
        // 30 s blocks resolve 0.033 Hz: the weighted mean squares agree to well under 1 %.
        for (a, b) in [
            (s.lateral_iso2631_wd_rms_m_per_s2, w.lateral_iso2631_wd_rms_m_per_s2),
            (s.vertical_iso2631_wk_rms_m_per_s2, w.vertical_iso2631_wk_rms_m_per_s2),
        ] {
            assert!((a - b).abs() < 5e-3 * b, "ISO r.m.s. {a} blockwise vs {b} whole");
        }
    }
    for (s, w) in s_report.tyres.iter().zip(&report.tyres) {
        assert_eq!(s.wear_index_n_per_m2.to_bits(), w.wear_index_n_per_m2.to_bits());
        assert_eq!(s.tread_wear_rate_n_per_m2.to_bits(), w.tread_wear_rate_n_per_m2.to_bits());
        // Both evaluations are within the fits' 1e-10 of the pressure's range of the exact one.
        let (a, b) = (s.acoustic_pressure_rms_pa, w.acoustic_pressure_rms_pa);
        assert!((a - b).abs() <= 1e-8 * b, "p_rms {a} blockwise vs {b} whole");
    }
    for (s, w) in streamed.summary.tyres.iter().zip(&summary.tyres) {
        let (a, b) = (s.std_radial_force_n, w.std_radial_force_n);
        assert!((a - b).abs() <= 1e-9 * b, "σ {a} blocked vs {b} two-pass");
        let mut s = s.clone();
        s.std_radial_force_n = w.std_radial_force_n;
        assert_eq!(bits(&s), bits(w));
    }
    assert_eq!(bits(&streamed.summary.air_springs), bits(&summary.air_springs));
    assert_eq!(bits(&streamed.summary.stops), bits(&summary.stops));
}

/// What a streamed run keeps (the current chunk and the accumulators' buffers, counted in
/// values) stays under a bound set by the chunk, segment and block lengths alone, for 72 s as
/// for 142 s recorded, and is a small fraction of the record.
#[test]
fn the_state_a_streamed_run_keeps_does_not_grow_with_its_duration() {
    let peak = |duration_s: f64| {
        let mut model = VehicleModel::new(&with_duration(duration_s)).expect("model");
        let streamed = run_streamed(&mut model, &MetricsConfig::project_default()).expect("run");
        streamed.report.expect("metrics");
        (streamed.peak_kept_values, streamed.output.stats.samples)
    };
    let (short, short_samples) = peak(72.0);
    let (long, long_samples) = peak(142.0);
    assert!(long_samples > 2 * short_samples - 10);
    // At 200 Hz: blocks B = 6000 samples, Sperling hop 1000, chunks of 256 samples of about
    // 260 series. Sensor buffers (3 points × 2): < 2B + a chunk + a hop; tyre half-chords
    // and radial loads (24 × 2): < 2B; rainflow residues (12 series): a few dozen reversals.
    let (block, hop, chunk) = (6000, 1000, STREAM_CHUNK_SAMPLES);
    let bound = 6 * (2 * block + chunk + hop) + 48 * (2 * block) + chunk * 260 + 12 * 64 + 1000;
    assert!(short <= bound && long <= bound, "kept {short} (72 s), {long} (142 s) > {bound}");
    // Both runs filled their blocks: the peaks differ only by the sensor buffers' phase
    // slack and the rainflow residues' few extra reversals.
    assert!(long.abs_diff(short) <= 6 * (chunk + hop) + 12 * 64, "{short} → {long}");
    let record_values = long_samples * 260;
    assert!(long < record_values / 5, "{long} values kept for a {record_values}-value record");
}
