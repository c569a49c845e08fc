//! `anneal` and `compare-sa-ga` end to end on test functions: the printed best value is the
//! function at the printed point (recomputed here from the textbook formula), the budget holds,
//! the same seed prints the same result, and bad flags exit 2.

use crate::support::{expect_success, read_json, scratch, xtask};

/// Rastrigin: 10·D + Σ(xᵢ² − 10·cos 2πxᵢ), minimum 0 at the origin.
fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter().map(|&v| v * v - 10.0 * (std::f64::consts::TAU * v).cos()).sum::<f64>()
}

fn anneal_json(args: &[&str]) -> serde_json::Value {
    let dir = scratch("anneal");
    let stdout = expect_success(&xtask(&dir, args), "anneal");
    serde_json::from_str(&stdout)
        .unwrap_or_else(|err| panic!("stdout is not JSON: {err}\n{stdout}"))
}

/// `--trace` writes the best-so-far curve: evaluation counts rising within the budget, values
/// strictly falling, the last one the printed best.
#[test]
fn anneal_trace_is_the_best_so_far_curve() {
    let dir = scratch("anneal_trace");
    let trace = dir.join("trace.csv");
    let trace_arg = trace.to_str().expect("utf-8 path");
    let args = [
        "anneal",
        "--function",
        "ackley",
        "--dim",
        "5",
        "--algorithm",
        "efficient",
        "--budget",
        "5000",
        "--seed",
        "1",
        "--trace",
        trace_arg,
    ];
    let stdout = expect_success(&xtask(&dir, &args), "anneal --trace");
    let out: serde_json::Value = serde_json::from_str(&stdout).expect("JSON on stdout");
    let text = std::fs::read_to_string(&trace).expect("trace written");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("evaluations,best_value"));
    let rows: Vec<(u64, f64)> = lines
        .map(|line| {
            let (n, v) = line.split_once(',').expect("two columns");
            (n.parse().expect("count"), v.parse().expect("value"))
        })
        .collect();
    assert!(rows.len() > 3, "{text}");
    for pair in rows.windows(2) {
        assert!(pair[1].0 >= pair[0].0 && pair[1].1 < pair[0].1, "{pair:?}");
    }
    let (last_n, last_value) = rows[rows.len() - 1];
    assert!(last_n <= 5000);
    assert_eq!(Some(last_value), out["best_value"].as_f64());
    assert_eq!(out["algorithm"], "efficient");
}

#[test]
fn anneal_reports_the_function_at_its_best_point_within_budget() {
    for algorithm in ["efficient", "mssa", "ga"] {
        let args = [
            "anneal",
            "--function",
            "rastrigin",
            "--dim",
            "4",
            "--algorithm",
            algorithm,
            "--budget",
            "20000",
            "--seed",
            "2",
        ];
        let out = anneal_json(&args);
        let x: Vec<f64> = out["best_x"]
            .as_array()
            .expect("best_x")
            .iter()
            .map(|v| v.as_f64().expect("a number"))
            .collect();
        assert_eq!(x.len(), 4, "{algorithm}");
        let best = out["best_value"].as_f64().expect("best_value");
        // The same formula in another summation order: 1e-12 absolute on values of order 1–100.
        assert!((best - rastrigin(&x)).abs() < 1e-12, "{algorithm}: {best} vs {}", rastrigin(&x));
        assert!(x.iter().all(|v| v.abs() <= 5.12), "{algorithm}: {x:?} outside the box");
        let evaluations = out["evaluations"].as_u64().expect("evaluations");
        assert!(evaluations <= 20_000, "{algorithm}: {evaluations} evaluations");
        // A 4-D Rastrigin has local minima at integer points with f ≥ 1; 20 000 evaluations
        // find the global basin.
        assert!(best < 0.5, "{algorithm}: stuck in a local minimum, f = {best}");
        assert_eq!(out["known_minimum"].as_f64(), Some(0.0));
        // Same seed, same result (wall time aside).
        let again = anneal_json(&args);
        assert_eq!(again["best_x"], out["best_x"], "{algorithm}");
        assert_eq!(again["evaluations"], out["evaluations"], "{algorithm}");
    }
}

#[test]
fn anneal_and_compare_reject_bad_flags() {
    let dir = scratch("anneal-bad");
    for (args, needle) in [
        (&["anneal", "--function", "nosuch"][..], "nosuch"),
        (&["anneal", "--function", "ackley", "--algorithm", "sa", "--starts", "3"][..], "--starts"),
        (&["compare-sa-ga", "--seeds", "0", "--out", "x"][..], "seeds"),
    ] {
        let out = xtask(&dir, args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!dir.join("x").exists(), "{args:?} wrote output");
    }
}

#[test]
fn compare_sa_ga_writes_medians_consistent_with_its_runs() {
    let dir = scratch("compare-sa-ga");
    let args = ["compare-sa-ga", "--seeds", "2", "--targets", "-800", "--out", "out"];
    expect_success(&xtask(&dir, &args), "compare-sa-ga");
    let json = read_json(&dir.join("out/comparison.json"));
    assert!(dir.join("out/convergence.svg").is_file());
    assert!(dir.join("out/convergence_time.svg").is_file());
    let algorithms = json["algorithms"].as_array().expect("algorithms");
    let names: Vec<&str> = algorithms.iter().map(|a| a["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["mssa-default", "mssa-paper", "ga"]);
    for algorithm in algorithms {
        let name = algorithm["name"].as_str().unwrap();
        let runs = algorithm["runs"].as_array().expect("runs");
        assert_eq!(runs.len(), 2, "{name}: one run per seed");
        let finals: Vec<f64> = runs.iter().map(|r| r["final_best"].as_f64().unwrap()).collect();
        let best = algorithm["best_final_best"].as_f64().unwrap();
        let worst = algorithm["worst_final_best"].as_f64().unwrap();
        assert_eq!(best, finals.iter().copied().fold(f64::INFINITY, f64::min), "{name}");
        assert_eq!(worst, finals.iter().copied().fold(f64::NEG_INFINITY, f64::max), "{name}");
        let median = algorithm["median_final_best"].as_f64().unwrap();
        assert!(best <= median && median <= worst, "{name}: median {median}");
        // A run reached the target iff its final best is at or below it (the best only falls).
        let mut reached = 0;
        for run in runs {
            let hit = &run["hits"][0];
            assert_eq!(hit["target"].as_f64(), Some(-800.0));
            let final_best = run["final_best"].as_f64().unwrap();
            assert_eq!(hit["evaluations"].is_u64(), final_best <= -800.0, "{name}: {run}");
            reached += usize::from(final_best <= -800.0);
        }
        assert_eq!(algorithm["targets"][0]["n_reached"].as_u64(), Some(reached as u64), "{name}");
        // The gap is measured from Eq. (50)'s minimum on [−5, 5]³⁴.
        for run in runs {
            let gap = run["gap_to_minimum"].as_f64().unwrap();
            let final_best = run["final_best"].as_f64().unwrap();
            assert!((gap - (final_best + 849.0980013673708)).abs() < 1e-9, "{name}: {gap}");
        }
    }
}
