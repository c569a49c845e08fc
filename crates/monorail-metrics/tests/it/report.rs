//! A full run: aggregation over sensor points, totals, serde round trip, and workspace reuse.

use monorail_metrics::{
    ComponentParams, ComponentRecord, MetricsConfig, MetricsError, MetricsWorkspace,
    PerformanceReport, RunRecord, SensorAggregation, SensorPointRecord, StaticForce,
    TyreMetricParams, TyreRecord, evaluate_run,
};

use crate::{FS, broadband, sinusoid};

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
            let delta = sinusoid(n, FS, 0.001, 3.0 + k_f, k_f).iter().map(|d| d + 0.02).collect();
            [
                delta,
                sinusoid(n, FS, 400.0, 1.0 + k_f, 0.1),
                sinusoid(n, FS, 200.0, 2.0, k_f),
                sinusoid(n, FS, 0.01, 1.0 + k_f, 0.1),
                sinusoid(n, FS, 0.004, 2.0, 0.3 * k_f),
            ]
        })
        .collect();
    let components = (0..2)
        .map(|k| [broadband(n, FS, 100 + k), broadband(n, FS, 200 + k), vec![2.0e4; n]])
        .collect();
    RunData { sensors, tyres, components }
}

fn evaluate(
    data: &RunData,
    workspace: &mut MetricsWorkspace,
) -> Result<PerformanceReport, MetricsError> {
    let points: Vec<_> = data
        .sensors
        .iter()
        .map(|(lat, vert)| SensorPointRecord { lateral_m_per_s2: lat, vertical_m_per_s2: vert })
        .collect();
    let params = TyreMetricParams::new(0.43, 0.25, 0.004).expect("valid");
    let tyres: Vec<_> = data
        .tyres
        .iter()
        .map(|[delta, fx, fy, sx, sy]| TyreRecord {
            radial_deflection_m: delta,
            fx_n: fx,
            fy_n: fy,
            sx,
            sy,
            params,
        })
        .collect();
    let area = ComponentParams::new(0.01).expect("valid");
    let components: Vec<_> = data
        .components
        .iter()
        .map(|[x, y, z]| ComponentRecord {
            force_x_n: x,
            force_y_n: y,
            force_z_n: z,
            static_force: StaticForce::Mean,
            params: area,
        })
        .collect();
    let run = RunRecord {
        sample_rate_hz: FS,
        sensor_points: &points,
        tyres: &tyres,
        components: &components,
    };
    workspace.evaluate(&run)
}

#[test]
fn totals_and_aggregations_follow_the_per_item_values() {
    let data = run_data(10_000, 1);
    let mut workspace = MetricsWorkspace::new(&MetricsConfig::project_default()).expect("valid");
    let report = evaluate(&data, &mut workspace).expect("valid run");
    let lateral: Vec<f64> = report.sensor_points.iter().map(|p| p.lateral_sperling).collect();
    let vertical: Vec<f64> = report.sensor_points.iter().map(|p| p.vertical_sperling).collect();
    assert_eq!(report.lateral_sperling, lateral.iter().copied().fold(0.0, f64::max));
    assert_eq!(report.vertical_sperling, vertical.iter().copied().fold(0.0, f64::max));
    assert_eq!(report.totals.sperling, report.lateral_sperling + report.vertical_sperling);
    assert_eq!(
        report.totals.wear_n_per_m2,
        report.tyres.iter().map(|t| t.wear_index_n_per_m2).sum::<f64>()
    );
    assert_eq!(report.totals.noise_db, report.tyres.iter().map(|t| t.noise_level_db).sum::<f64>());
    assert_eq!(
        report.totals.stress_pa,
        report.components.iter().map(|c| c.stress_rms_pa).sum::<f64>()
    );
    assert!(report.tyres.iter().all(|t| t.wear_index_n_per_m2 > 0.0 && t.noise_level_db > 0.0));

    let mean_config = MetricsConfig {
        sensor_aggregation: SensorAggregation::Mean,
        ..MetricsConfig::project_default()
    };
    let mean =
        evaluate(&data, &mut MetricsWorkspace::new(&mean_config).expect("valid")).expect("valid");
    assert!((mean.lateral_sperling - lateral.iter().sum::<f64>() / 3.0).abs() < 1e-14);
    let point_config = MetricsConfig {
        sensor_aggregation: SensorAggregation::Point(1),
        ..MetricsConfig::project_default()
    };
    let point =
        evaluate(&data, &mut MetricsWorkspace::new(&point_config).expect("valid")).expect("valid");
    assert_eq!(point.vertical_sperling, vertical[1]);
    let bad_config = MetricsConfig {
        sensor_aggregation: SensorAggregation::Point(3),
        ..MetricsConfig::project_default()
    };
    let err = evaluate(&data, &mut MetricsWorkspace::new(&bad_config).expect("valid"));
    assert_eq!(err, Err(MetricsError::UnknownSensorPoint { point: 3, n_points: 3 }));
}

#[test]
fn a_reused_workspace_gives_bit_identical_reports() {
    let (long, short) = (run_data(10_000, 4), run_data(6_000, 5));
    let mut workspace = MetricsWorkspace::new(&MetricsConfig::project_default()).expect("valid");
    let first = evaluate(&long, &mut workspace).expect("valid");
    let other = evaluate(&short, &mut workspace).expect("valid");
    let again = evaluate(&long, &mut workspace).expect("valid");
    assert_eq!(first, again);
    let fresh = evaluate(
        &short,
        &mut MetricsWorkspace::new(&MetricsConfig::project_default()).expect("valid"),
    )
    .expect("valid");
    assert_eq!(other, fresh);
}

#[test]
fn the_report_round_trips_through_json() {
    let data = run_data(5_000, 9);
    let report = evaluate(
        &data,
        &mut MetricsWorkspace::new(&MetricsConfig::project_default()).expect("valid"),
    )
    .expect("valid");
    let json = serde_json::to_string(&report).expect("serialises");
    // Ratings are words.
    let rating = format!("\"lateral_rating\":\"{}\"", report.lateral_rating);
    assert!(json.contains(&rating), "{json}");
    let back: PerformanceReport = serde_json::from_str(&json).expect("deserialises");
    // serde_json's default float parser may miss the shortest round-trip by an ulp, so compare
    // the two reports number by number at 4 ulps.
    let (a, b) = (
        serde_json::to_value(&report).expect("value"),
        serde_json::to_value(&back).expect("value"),
    );
    assert_close(&a, &b);
}

fn assert_close(a: &serde_json::Value, b: &serde_json::Value) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().expect("number"), y.as_f64().expect("number"));
            assert!((x - y).abs() <= 4.0 * f64::EPSILON * x.abs(), "{x} vs {y}");
        }
        (Value::Array(xs), Value::Array(ys)) => {
            assert_eq!(xs.len(), ys.len());
            xs.iter().zip(ys).for_each(|(x, y)| assert_close(x, y));
        }
        (Value::Object(xs), Value::Object(ys)) => {
            assert_eq!(xs.len(), ys.len());
            for (key, x) in xs {
                assert_close(x, &ys[key]);
            }
        }
        _ => assert_eq!(a, b),
    }
}

#[test]
fn a_run_needs_a_sensor_point() {
    let run = RunRecord { sample_rate_hz: FS, sensor_points: &[], tyres: &[], components: &[] };
    assert_eq!(
        evaluate_run(&run, &MetricsConfig::project_default()),
        Err(MetricsError::NoSensorPoints)
    );
}

#[test]
fn the_papers_forms_reproduce_the_earlier_values_bit_for_bit() {
    // The totals of Eqs. (33)–(36) of a fixed run, as the crate computed them before the
    // project's forms were added (recorded from that version): adding the new totals must not
    // move a bit of the paper's, nor of the paper objective's ob.
    let mut workspace = MetricsWorkspace::new(&MetricsConfig::project_default()).expect("valid");
    let base = evaluate(&run_data(10_000, 7), &mut workspace).expect("valid");
    let other = evaluate(&run_data(10_000, 8), &mut workspace).expect("valid");
    let t = base.totals;
    assert_eq!(t.sperling.to_bits(), 0x4016_f79a_5737_daff);
    assert_eq!(t.wear_n_per_m2.to_bits(), 0x4061_f043_8e8c_85e8);
    assert_eq!(t.noise_db.to_bits(), 0x4084_6a57_eda3_9bef);
    assert_eq!(t.stress_pa.to_bits(), 0x406c_b905_0193_6643);
    let o = monorail_metrics::Objective::paper().evaluate(&base, &other).expect("valid");
    assert_eq!(o.g[0].to_bits(), 0x3ff0_0195_f9e6_793a);
    assert_eq!(o.ob.to_bits(), 0x3ff0_0065_7e79_9e4e);
}
