//! Tests of `cargo xtask sperling`: CSV parsing errors name the line, the JSON has one entry
//! per acceleration column with the closed-form Sperling value of a sinusoid, bad input is an
//! input error (exit 2).

use std::path::PathBuf;

use super::{DirectionArg, SperlingArgs, WindowArg, analyse, parse_csv, run};
use crate::output::is_input_error;

fn args(input: PathBuf, column: Vec<String>) -> SperlingArgs {
    SperlingArgs {
        input,
        rate_hz: 500.0,
        direction: DirectionArg::Vertical,
        column,
        window: WindowArg::Rect,
        segment_s: 5.0,
    }
}

/// A 20 s CSV at 500 Hz: `time_s`, `az` = 0.5 sin(2π·2t), `az2` = 0.2 sin(2π·10t).
fn sinusoid_csv() -> String {
    let mut text = String::from("time_s, az,az2\n");
    for i in 0..10_000 {
        let t = i as f64 / 500.0;
        let a = 0.5 * (std::f64::consts::TAU * 2.0 * t).sin();
        let b = 0.2 * (std::f64::consts::TAU * 10.0 * t + 1.0).sin();
        text.push_str(&format!("{t},{a}, {b}\n"));
    }
    text.push('\n');
    text
}

#[test]
fn malformed_csv_errors_name_the_line() {
    let cases = [
        ("", "empty"),
        ("a,b\n", "line 1: a header row but no data rows"),
        ("a,a\n1,2\n", "line 1: duplicate column name `a`"),
        ("a,,c\n1,2,3\n", "line 1: column 2 has an empty name"),
        ("t,a\n0,1\n0.1,2\n0.2\n", "line 4: expected 2 fields, got 1"),
        ("t,az\n0,1\n0.1,x1\n", "line 3, column `az`: `x1` is not a number"),
        ("t,az\n0,1\n\n0.1,NaN\n", "line 4, column `az`: `NaN` is not finite"),
    ];
    for (text, expected) in cases {
        let err = parse_csv(text).expect_err(text);
        assert!(err.contains(expected), "{text:?}: {err}");
    }
    let table = parse_csv(" t , a \n0, 1.5\n\n1 ,-2e-3\n").expect("valid");
    assert_eq!(table.names, ["t", "a"]);
    assert_eq!(table.columns, [vec![0.0, 1.0], vec![1.5, -2e-3]]);
}

#[test]
fn json_has_one_entry_per_acceleration_column_with_the_closed_form_value() {
    let table = parse_csv(&sinusoid_csv()).expect("valid");
    let value = analyse(&table, &args(PathBuf::new(), Vec::new())).expect("valid");
    let object = value.as_object().expect("object");
    assert_eq!(object.keys().collect::<Vec<_>>(), ["az", "az2"]);
    let az = &object["az"];
    // Paper Eq. (22) for a 0.5 m/s² line at 2 Hz: 7.08·((0.5/g₀)³·F/f)^{1/10}, F/f = 0.325·2.
    let expected = 7.08 * ((0.5f64 / 9.806_65).powi(3) * 0.65).powf(0.1);
    let sperling = az["sperling"].as_f64().expect("number");
    // The sinusoid was printed with shortest round-trip formatting, so the record is exact up to
    // sin's rounding; the FFT keeps it within 1e-10 (see the library's tests).
    assert!((sperling - expected).abs() < 1e-10 * expected, "{sperling} vs {expected}");
    assert_eq!(az["segments"].as_array().expect("array").len(), 4);
    // W ≈ 2.777: 2.75 ≤ W < 3.0.
    assert_eq!(az["rating"], "acceptable");
    assert_eq!(az["direction"], "vertical");
    let iso = az["iso2631_rms_m_s2"].as_f64().expect("number");
    let wk = monorail_metrics::IsoWeighting::Wk.gain(2.0);
    assert!((iso - 0.5 / 2f64.sqrt() * wk).abs() < 1e-10, "{iso}");
    // --column selects.
    let only = analyse(&table, &args(PathBuf::new(), vec!["az2".to_owned()])).expect("valid");
    assert_eq!(only.as_object().expect("object").keys().collect::<Vec<_>>(), ["az2"]);
}

#[test]
fn bad_input_is_an_input_error() {
    let dir = std::env::temp_dir().join(format!("monorail-xtask-sperling-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let missing = run(args(dir.join("missing.csv"), Vec::new())).expect_err("missing file");
    assert!(is_input_error(&missing), "{missing:#}");
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t,az\n0,1\n0.1,oops\n").expect("write");
    let err = run(args(bad, Vec::new())).expect_err("malformed");
    assert!(is_input_error(&err) && format!("{err:#}").contains("line 3"), "{err:#}");
    // 100 samples are shorter than one 5 s segment at 500 Hz.
    let short = dir.join("short.csv");
    let rows: String =
        (0..100).map(|i| format!("{},{}\n", i as f64 / 500.0, (i as f64).sin())).collect();
    std::fs::write(&short, format!("time_s,az\n{rows}")).expect("write");
    let err = run(args(short.clone(), Vec::new())).expect_err("too short");
    assert!(is_input_error(&err) && format!("{err:#}").contains("column `az`"), "{err:#}");
    let err = run(args(short, vec!["ay".to_owned()])).expect_err("unknown column");
    assert!(is_input_error(&err) && format!("{err:#}").contains("no column `ay`"), "{err:#}");
    let _ = std::fs::remove_dir_all(&dir);
}
