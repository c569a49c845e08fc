//! The accumulated run ([`RunAccumulator`]) against the whole-record evaluation: bit-identical
//! below two blocks whatever the chunking, blockwise ISO 2631 and noise beyond, and a kept
//! state that does not grow with the record; the streaming rainflow count and blocked moments
//! against their batch forms.

use monorail_metrics::{
    BlockedMoments, ComponentParams, ComponentRecord, MetricsConfig, MetricsError,
    MetricsWorkspace, PerformanceReport, RainflowCounter, RainflowStream, RunAccumulator,
    RunRecord, SensorPointRecord, StaticForce, TyreMetricParams, TyreRecord,
};
use proptest::prelude::*;

use crate::{FS, broadband, rel_diff, sinusoid};

/// Three sensor points, four tyres, two components (x, y and z forces).
struct RunData {
    sensors: Vec<(Vec<f64>, Vec<f64>)>,
    tyres: Vec<[Vec<f64>; 5]>,
    components: Vec<[Vec<f64>; 3]>,
}

fn run_data(n: usize, seed: u64) -> RunData {
    let sensors = (0..3)
        .map(|p| (broadband(n, FS, seed + 2 * p), broadband(n, FS, seed + 2 * p + 1)))
        .collect();
    let tyres = (0..4)
        .map(|k| {
            let k_f = k as f64;
            // Tyre 3 leaves its surface part of the time (deflection below 0).
            let mean = if k == 3 { 0.0005 } else { 0.02 };
            let delta = broadband(n, FS, seed + 50 + k).iter().map(|d| mean + 0.0005 * d).collect();
            [
                delta,
                sinusoid(n, FS, 400.0, 1.0 + k_f, 0.1),
                broadband(n, FS, seed + 60 + k).iter().map(|f| 100.0 * f).collect(),
                sinusoid(n, FS, 0.01, 1.0 + k_f, 0.1),
                sinusoid(n, FS, 0.004, 2.0, 0.3 * k_f),
            ]
        })
        .collect();
    let components = (0..2)
        .map(|k| {
            [
                broadband(n, FS, seed + 100 + k).iter().map(|f| 1e3 * f).collect(),
                broadband(n, FS, seed + 200 + k).iter().map(|f| 1e3 * f).collect(),
                broadband(n, FS, seed + 300 + k).iter().map(|f| 2.0e4 + 1e3 * f).collect(),
            ]
        })
        .collect();
    RunData { sensors, tyres, components }
}

const STATIC_FORCE: [f64; 3] = [10.0, -20.0, 2.0e4];

/// Calls `f` with the records of samples `range` of `data`.
fn with_record<R>(
    data: &RunData,
    range: std::ops::Range<usize>,
    f: impl FnOnce(&RunRecord<'_>) -> R,
) -> R {
    let points: Vec<_> = data
        .sensors
        .iter()
        .map(|(lat, vert)| SensorPointRecord {
            lateral_m_per_s2: &lat[range.clone()],
            vertical_m_per_s2: &vert[range.clone()],
        })
        .collect();
    let params = TyreMetricParams::new(0.43, 0.25, 0.004).expect("valid");
    let tyres: Vec<_> = data
        .tyres
        .iter()
        .map(|[delta, fx, fy, sx, sy]| TyreRecord {
            radial_deflection_m: &delta[range.clone()],
            fx_n: &fx[range.clone()],
            fy_n: &fy[range.clone()],
            sx: &sx[range.clone()],
            sy: &sy[range.clone()],
            params,
        })
        .collect();
    let area = ComponentParams::new(0.01).expect("valid");
    let components: Vec<_> = data
        .components
        .iter()
        .map(|[x, y, z]| ComponentRecord {
            force_x_n: &x[range.clone()],
            force_y_n: &y[range.clone()],
            force_z_n: &z[range.clone()],
            static_force: StaticForce::Given(STATIC_FORCE),
            params: area,
        })
        .collect();
    f(&RunRecord {
        sample_rate_hz: FS,
        sensor_points: &points,
        tyres: &tyres,
        components: &components,
    })
}

fn batch(data: &RunData, n: usize) -> PerformanceReport {
    let mut workspace = MetricsWorkspace::new(&MetricsConfig::project_default()).expect("config");
    with_record(data, 0..n, |r| workspace.evaluate(r)).expect("batch metrics")
}

/// The accumulated report of `data`'s first `n` samples, pushed in chunks of the sizes
/// `chunks` cycles through.
fn accumulated(
    data: &RunData,
    n: usize,
    chunks: &[usize],
    block_s: f64,
) -> Result<PerformanceReport, MetricsError> {
    let mut acc = RunAccumulator::with_block_s(&MetricsConfig::project_default(), block_s)?;
    let mut start = 0;
    for &size in chunks.iter().cycle() {
        if start >= n {
            break;
        }
        let end = (start + size.max(1)).min(n);
        with_record(data, start..end, |r| acc.push(r))?;
        start = end;
    }
    assert_eq!(acc.samples(), n);
    acc.finish()
}

/// Bit-level equality of two reports (Debug prints every f64 exactly, −0 and NaN included).
fn assert_bit_identical(a: &PerformanceReport, b: &PerformanceReport) {
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// A record shorter than two blocks: every metric bit for bit, whatever the chunking.
    #[test]
    fn a_record_below_two_blocks_gives_the_batch_report_bit_for_bit(
        seed in 0u64..1000,
        extra in 0usize..1500,
        chunks in proptest::collection::vec(1usize..700, 1..6),
    ) {
        let n = 2500 + extra; // one to two 5 s Sperling segments at 500 Hz
        let data = run_data(n, seed);
        let streamed = accumulated(&data, n, &chunks, 30.0).expect("accumulated");
        assert_bit_identical(&streamed, &batch(&data, n));
    }

    /// The streaming rainflow count reads the same cycles, in order, with the same indices.
    #[test]
    fn the_streaming_rainflow_count_is_the_batch_count(
        samples in proptest::collection::vec(-5i32..5, 0..200),
    ) {
        // Small integers: many plateaus and equal ranges, the count's edge cases.
        let samples: Vec<f64> = samples.into_iter().map(f64::from).collect();
        let batch = RainflowCounter::new().cycles(&samples);
        let mut stream = RainflowStream::new();
        let mut cycles = Vec::new();
        for &x in &samples {
            stream.push(x, &mut |c| cycles.push(c));
        }
        stream.finish(&mut |c| cycles.push(c));
        prop_assert_eq!(cycles, batch);
    }

    /// Blocked moments: the two-pass values bit for bit below two blocks, within rounding
    /// beyond.
    #[test]
    fn blocked_moments_match_the_two_pass_values(
        values in proptest::collection::vec(-1e3f64..1e3, 1..400),
        block in 1usize..300,
        offset in -1e6f64..1e6,
    ) {
        let values: Vec<f64> = values.iter().map(|v| v + offset).collect();
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let std = (values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
        let mut moments = BlockedMoments::new(block);
        for &v in &values {
            moments.push(v);
            prop_assert!(moments.kept() < 2 * block);
        }
        let (m, s) = moments.mean_std();
        if values.len() < 2 * block {
            prop_assert_eq!(m.to_bits(), mean.to_bits());
            prop_assert_eq!(s.to_bits(), std.to_bits());
        } else {
            // Both are within a few n·ε·|x| of the exact values.
            let scale = offset.abs() + 1e3;
            prop_assert!((m - mean).abs() <= 1e-12 * scale, "{} vs {}", m, mean);
            prop_assert!((s - std).abs() <= 1e-9 * scale.max(std), "{} vs {}", s, std);
        }
    }
}

/// Beyond two blocks: Sperling, wear, work, stress and damage stay bit-identical; ISO 2631 and
/// noise are blockwise and close.
#[test]
fn a_long_record_is_exact_where_summable_and_close_blockwise() {
    let n = 10 * 500; // 10 s at 500 Hz, blocks of 2 s: five blocks
    let data = run_data(n, 7);
    let whole = batch(&data, n);
    let streamed = accumulated(&data, n, &[333, 1, 64], 2.0).expect("accumulated");
    for (s, w) in streamed.sensor_points.iter().zip(&whole.sensor_points) {
        assert_eq!(format!("{:?}", s.lateral_segments), format!("{:?}", w.lateral_segments));
        assert_eq!(format!("{:?}", s.vertical_segments), format!("{:?}", w.vertical_segments));
        assert_eq!(s.lateral_sperling.to_bits(), w.lateral_sperling.to_bits());
        assert_eq!(s.vertical_sperling.to_bits(), w.vertical_sperling.to_bits());
        // The broadband records' lines lie between 0.3 and 45 Hz; 2 s blocks resolve 0.5 Hz,
        // and each block is treated as periodic: a few per cent at most.
        for (a, b) in [
            (s.lateral_iso2631_wd_rms_m_per_s2, w.lateral_iso2631_wd_rms_m_per_s2),
            (s.vertical_iso2631_wk_rms_m_per_s2, w.vertical_iso2631_wk_rms_m_per_s2),
        ] {
            assert!(rel_diff(a, b) < 0.05, "ISO r.m.s. {a} blockwise vs {b} whole");
            assert_ne!(a.to_bits(), b.to_bits(), "the blocks are really blocks");
        }
    }
    for (s, w) in streamed.tyres.iter().zip(&whole.tyres) {
        assert_eq!(s.wear_index_n_per_m2.to_bits(), w.wear_index_n_per_m2.to_bits());
        assert_eq!(
            s.frictional_work_per_distance_n.to_bits(),
            w.frictional_work_per_distance_n.to_bits()
        );
        // Each block's pressure fit is within 1e-10 of q's range (noise model docs).
        assert!(
            rel_diff(s.acoustic_pressure_rms_pa, w.acoustic_pressure_rms_pa) < 1e-8,
            "{} vs {}",
            s.acoustic_pressure_rms_pa,
            w.acoustic_pressure_rms_pa
        );
    }
    assert_eq!(format!("{:?}", streamed.components), format!("{:?}", whole.components));
}

/// The state kept while accumulating does not grow with the record: the largest number of
/// values held over a 20 s run equals that over a 200 s run (chunks generated on the fly, so
/// the test itself holds no record either).
#[test]
fn the_kept_state_does_not_grow_with_the_duration() {
    let peak_kept = |seconds: usize| {
        let mut acc =
            RunAccumulator::with_block_s(&MetricsConfig::project_default(), 4.0).expect("config");
        let chunk = 250;
        let mut peak = 0;
        for c in 0..seconds * 500 / chunk {
            // A fresh pseudo-random chunk each time: a different seed per chunk.
            let data = run_data(chunk, c as u64);
            with_record(&data, 0..chunk, |r| acc.push(r)).expect("push");
            peak = peak.max(acc.kept_values());
        }
        assert_eq!(acc.samples(), seconds * 500);
        acc.finish().expect("finish");
        peak
    };
    let (short, long) = (peak_kept(20), peak_kept(200));
    // Sensors: at most two 4 s blocks plus a chunk and the drain slack, 3 points × 2 records;
    // tyres: under two blocks each; rainflow residues: a few dozen reversals.
    let bound = 3 * 2 * 2 * (2 * 2000 + 250) + 4 * (2 * 2000) + 6 * 100;
    assert!(short <= bound && long <= bound, "{short} {long} > {bound}");
    assert!(long <= short + 6 * 20, "kept state grew: {short} → {long}");
}

#[test]
fn a_chunk_of_another_run_or_a_mean_static_force_is_refused() {
    let data = run_data(600, 1);
    let mut acc = RunAccumulator::new(&MetricsConfig::project_default()).expect("config");
    with_record(&data, 0..300, |r| acc.push(r)).expect("first chunk");
    let err =
        with_record(&data, 300..600, |r| acc.push(&RunRecord { sample_rate_hz: 2.0 * FS, ..*r }))
            .unwrap_err();
    assert_eq!(err, MetricsError::ChunkMismatch { what: "sample rate" });
    let err = with_record(&data, 300..600, |r| acc.push(&RunRecord { tyres: &r.tyres[1..], ..*r }))
        .unwrap_err();
    assert_eq!(err, MetricsError::ChunkMismatch { what: "tyres" });

    let mut acc = RunAccumulator::new(&MetricsConfig::project_default()).expect("config");
    let err = with_record(&data, 0..300, |r| {
        let mut components = r.components.to_vec();
        components[1].static_force = StaticForce::Mean;
        acc.push(&RunRecord { components: &components, ..*r })
    })
    .unwrap_err();
    assert!(matches!(err, MetricsError::InvalidParameter { field: "static_force", .. }), "{err}");
    // Fewer samples than one Sperling segment fail as the whole record does.
    let mut acc = RunAccumulator::new(&MetricsConfig::project_default()).expect("config");
    with_record(&data, 0..600, |r| acc.push(r)).expect("push");
    let whole = batch_error(&data, 600);
    assert_eq!(acc.finish().unwrap_err(), whole);
}

fn batch_error(data: &RunData, n: usize) -> MetricsError {
    let mut workspace = MetricsWorkspace::new(&MetricsConfig::project_default()).expect("config");
    with_record(data, 0..n, |r| workspace.evaluate(r)).unwrap_err()
}

#[test]
fn a_non_finite_sample_is_named_with_its_index_in_the_run() {
    let mut data = run_data(3000, 2);
    data.components[1][2][1234] = f64::NAN;
    let err = accumulated(&data, 3000, &[1000], 30.0).unwrap_err();
    assert!(err.to_string().contains("elastic component 1 `force_z_n` sample 1234"), "{err}");
}
