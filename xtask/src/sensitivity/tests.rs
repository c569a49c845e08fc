//! Tests of `cargo xtask sensitivity`: the output files, their contents and bad input.

use std::path::PathBuf;

use super::{FunctionArg, SensitivityArgs, run};
use crate::output::is_input_error;

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir()
        .join(format!("monorail-xtask-sensitivity-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn args(out: PathBuf) -> SensitivityArgs {
    SensitivityArgs {
        function: FunctionArg::SobolG,
        vehicle: false,
        config: None,
        preset: None,
        quiet: false,
        g_coeffs: vec![0.0, 1.0, 4.5, 9.0, 99.0, 99.0],
        samples: Some(2048),
        seed: Some(3),
        resamples: 50,
        conf_level: 0.95,
        threads: None,
        top_k: Some(2),
        second_order: false,
        drop_failed: false,
        out: Some(out),
        backend: crate::pipeline::backend::BackendArgs {
            backend: crate::pipeline::backend::Backend::Threads,
            rank_timeout_s: 600.0,
        },
    }
}

#[test]
fn writes_indices_selection_chart_and_summary() {
    let out = scratch_dir("files");
    run(args(out.clone())).expect("the G-function run succeeds");
    let csv = std::fs::read_to_string(out.join("indices.csv")).expect("csv written");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("name,S1,S1_conf,ST,ST_conf"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6);
    // docs/method.md §10.3 closed forms: ST of x1 and x2 for a = (0, 1, 4.5, 9, 99, 99).
    let exact = monorail_sensitivity::SobolG::new(vec![0.0, 1.0, 4.5, 9.0, 99.0, 99.0])
        .expect("valid")
        .analytic();
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row[0], format!("x{}", i + 1));
        let total: f64 = row[3].parse().expect("number");
        // N = 2048 scrambled Sobol': errors of a few 1e-3; 0.03 is about one half-width of x1.
        assert!((total - exact.total[i]).abs() < 0.03, "ST{i} = {total}");
    }
    let selection: toml::Value =
        toml::from_str(&std::fs::read_to_string(out.join("selection.toml")).expect("written"))
            .expect("valid TOML");
    let params = selection["parameters"].as_array().expect("array");
    let names: Vec<&str> = params.iter().map(|p| p["name"].as_str().expect("name")).collect();
    assert_eq!(names, ["x1", "x2"]);
    assert_eq!(params[0]["lower"].as_float(), Some(0.0));
    assert_eq!(params[0]["upper"].as_float(), Some(1.0));
    let svg = std::fs::read_to_string(out.join("total_effect.svg")).expect("svg written");
    assert!(svg.starts_with("<svg"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("written"))
            .expect("valid JSON");
    assert_eq!(summary["n_model_runs"], 2048 * 8);
    assert_eq!(summary["n_dropped_blocks"], 0);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_flags_are_input_errors() {
    let out = scratch_dir("bad");
    let mut bad_k = args(out.clone());
    bad_k.top_k = Some(7);
    let mut bad_coeff = args(out.clone());
    bad_coeff.g_coeffs = vec![1.0, -2.0];
    let mut bad_level = args(out.clone());
    bad_level.conf_level = 0.0;
    let mut bad_samples = args(out.clone());
    bad_samples.samples = Some(1);
    for bad in [bad_k, bad_coeff, bad_level, bad_samples] {
        let err = run(bad).expect_err("bad input");
        assert!(is_input_error(&err), "{err:#}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
