//! Rainflow counting (ASTM E1049-85 §5.4.4) against the standard's worked example and an
//! independent implementation, and the damage-equivalent stress against closed forms.

use monorail_metrics::{
    ComponentParams, ComponentRecord, FatigueParams, MetricsConfig, MetricsError, MetricsWorkspace,
    RainflowCounter, RainflowCycle, RunRecord, SensorPointRecord, StaticForce,
};

/// (range, total count) of the cycles, ranges ascending.
fn histogram(cycles: &[RainflowCycle]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut sorted = cycles.to_vec();
    sorted.sort_by(|a, b| a.range.total_cmp(&b.range));
    for c in sorted {
        match out.last_mut() {
            Some((range, count)) if *range == c.range => *count += c.count,
            _ => out.push((c.range, c.count)),
        }
    }
    out
}

#[test]
fn the_standards_worked_example_is_counted_exactly() {
    // ASTM E1049-85 Fig. 6 / Table X: ranges 3 (½), 4 (1½), 6 (½), 8 (1), 9 (½).
    let series = [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0];
    let cycles = RainflowCounter::new().cycles(&series);
    assert_eq!(histogram(&cycles), [(3.0, 0.5), (4.0, 1.5), (6.0, 0.5), (8.0, 1.0), (9.0, 0.5)]);
    // The one full cycle is −1 → 3 (samples 4 and 5), mean 1.
    let full: Vec<_> = cycles.iter().filter(|c| c.count == 1.0).collect();
    assert_eq!(full.len(), 1);
    assert_eq!((full[0].start_idx, full[0].end_idx, full[0].mean), (4, 5, 1.0));
}

#[derive(serde::Deserialize)]
struct Fixture {
    cases: Vec<Case>,
}

#[derive(serde::Deserialize)]
struct Case {
    name: String,
    series: Vec<f64>,
    cycles: Vec<(f64, f64, f64, usize, usize)>,
}

#[test]
fn every_cycle_matches_the_reference_implementation() {
    // validation/rainflow/make_reference.py: the `rainflow` package's counts of 41 sequences
    // (integers and multiples of 1/8, exact in JSON and binary), so the match must be exact.
    let fixture: Fixture =
        serde_json::from_str(include_str!("../fixtures/rainflow_reference.json")).expect("valid");
    assert_eq!(fixture.cases.len(), 41);
    let mut counter = RainflowCounter::new();
    let mut n_cycles = 0;
    for case in &fixture.cases {
        let ours: Vec<(f64, f64, f64, usize, usize)> = counter
            .cycles(&case.series)
            .iter()
            .map(|c| (c.range, c.mean, c.count, c.start_idx, c.end_idx))
            .collect();
        assert_eq!(ours, case.cycles, "{}", case.name);
        n_cycles += ours.len();
    }
    assert!(n_cycles > 2000, "the fixture exercises {n_cycles} cycles");
}

#[test]
fn counts_conserve_the_reversals() {
    // Every reversal but the first and last closes exactly one range of a cycle: the total
    // count is (reversals − 1)/2 (full cycles count two ranges, half cycles one).
    let series: Vec<f64> = (0..500).map(|i| ((i * 7919) % 211) as f64 - 105.0).collect();
    let cycles = RainflowCounter::new().cycles(&series);
    let reversals =
        1 + series.windows(3).filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0).count() + 1;
    let ranges: f64 = cycles.iter().map(|c| 2.0 * c.count).sum();
    assert_eq!(ranges, (reversals - 1) as f64);
    // Short records: none, a half cycle.
    assert!(RainflowCounter::new().cycles(&[]).is_empty());
    assert!(RainflowCounter::new().cycles(&[3.0]).is_empty());
    let two = RainflowCounter::new().cycles(&[1.0, 4.0]);
    assert_eq!(histogram(&two), [(3.0, 0.5)]);
}

/// A triangle wave between ±amplitude with `period` samples (even), `periods` times, starting
/// and ending at 0.
fn triangle(amplitude: f64, period: usize, periods: usize) -> Vec<f64> {
    let quarter = period / 4;
    (0..=period * periods)
        .map(|i| {
            let phase = i % period;
            let step = amplitude / quarter as f64;
            if phase <= quarter {
                step * phase as f64
            } else if phase <= 3 * quarter {
                amplitude - step * (phase - quarter) as f64
            } else {
                -amplitude + step * (phase - 3 * quarter) as f64
            }
        })
        .collect()
}

#[test]
fn damage_equivalent_range_of_a_triangle_wave_is_closed_form() {
    // k periods of range 2A: k − 1 full cycles of 2A plus two half cycles of 2A and two of A
    // (0 → A at the start, −A → 0 at the end) … counted exactly by the standard.
    let (amplitude, period, periods) = (3.0, 40, 25);
    let series = triangle(amplitude, period, periods);
    let cycles = RainflowCounter::new().cycles(&series);
    let h = histogram(&cycles);
    assert_eq!(h, [(amplitude, 1.0), (2.0 * amplitude, periods as f64 - 0.5)], "{h:?}");
    let m = 5.0;
    let sum = RainflowCounter::new().damage_sum(&series, m);
    let expected = amplitude.powf(m) + (periods as f64 - 0.5) * (2.0 * amplitude).powf(m);
    assert!((sum - expected).abs() < 1e-12 * expected);
    // S_eq over N_eq = f_eq·T: with T = 10 s and f_eq = 1 Hz, (sum/10)^(1/m).
    let fatigue = FatigueParams::new(m, 1.0).expect("valid");
    let s_eq = fatigue.equivalent_range(sum, 10.0);
    assert!((s_eq - (expected / 10.0).powf(1.0 / m)).abs() < 1e-12 * s_eq);
}

#[test]
fn component_damage_equivalent_stress_adds_the_axes_by_miner() {
    // Force z: a triangle of amplitude 2 kN, force y: one of 1 kN, x unrecorded; 500 Hz, 20 s.
    let fs = 500.0;
    let (period, periods) = (100, 100);
    let fz: Vec<f64> = triangle(2000.0, period, periods).iter().map(|f| f + 5.0e4).collect();
    let fy = triangle(1000.0, period, periods);
    let n = fz.len();
    let area = 0.01;
    let accel = vec![0.0; n];
    let points = [SensorPointRecord { lateral_m_per_s2: &accel, vertical_m_per_s2: &accel }];
    let components = [ComponentRecord {
        force_x_n: &[],
        force_y_n: &fy,
        force_z_n: &fz,
        static_force: StaticForce::Mean,
        params: ComponentParams::new(area).expect("valid"),
    }];
    let run = RunRecord {
        sample_rate_hz: fs,
        sensor_points: &points,
        tyres: &[],
        components: &components,
    };
    let m = 4.0;
    let config = MetricsConfig {
        fatigue: FatigueParams::new(m, 1.0).expect("valid"),
        ..MetricsConfig::project_default()
    };
    let report = MetricsWorkspace::new(&config).expect("valid").evaluate(&run).expect("valid");
    let c = report.components[0];
    let per_axis = |a: f64| a.powf(m) + (periods as f64 - 0.5) * (2.0 * a).powf(m);
    let duration = n as f64 / fs;
    let expected = ((per_axis(2000.0) + per_axis(1000.0)) / duration).powf(1.0 / m) / area;
    assert!((c.stress_damage_equivalent_pa - expected).abs() < 1e-12 * expected, "{c:?}");
    assert_eq!(report.totals.stress_damage_equivalent_pa, c.stress_damage_equivalent_pa);
    assert_eq!(report.totals.stress_peak_pa, c.stress_peak_pa);
}

#[test]
fn fatigue_parameters_are_validated() {
    assert!(matches!(
        FatigueParams::new(0.5, 1.0),
        Err(MetricsError::InvalidParameter { field: "basquin_exponent", .. })
    ));
    assert!(matches!(
        FatigueParams::new(5.0, 0.0),
        Err(MetricsError::InvalidParameter { field: "equivalent_frequency_hz", .. })
    ));
    let parsed: FatigueParams =
        serde_json::from_str(r#"{"basquin_exponent":3.0,"equivalent_frequency_hz":2.0}"#)
            .expect("valid");
    assert_eq!((parsed.basquin_exponent(), parsed.equivalent_frequency_hz()), (3.0, 2.0));
    assert!(
        serde_json::from_str::<FatigueParams>(
            r#"{"basquin_exponent":f,"equivalent_frequency_hz":2.0}"#
        )
        .is_err()
    );
    assert_eq!(FatigueParams::project_default().basquin_exponent(), 5.0);
}
