//! `optimise` end to end on a tiny budget: ob = Σwᵢgᵢ of its own g-values and ob ≤ 1,
//! `simulate` on `best_vehicle.toml` reproduces the reported metrics, 1 and 2 threads give the
//! same `result.json`, and a run stopped after k levels and resumed equals the uninterrupted one
//! (MSSA; the default efficient optimiser through the same checks on its own tiny run).

use std::{path::PathBuf, sync::OnceLock};

use crate::support::{expect_success, num, read, read_json, scratch, xtask};

/// A tiny but complete MSSA run: 2 parameters, 2 chains, 4 temperature levels of 3 trials
/// (C_l = 0.5 from T_i down to T_e = 0.1·T_i), 7 s simulations (5 s recorded: one GB/T 5599
/// Sperling window). Weights deliberately unequal so Σwᵢgᵢ tests the weighting.
pub(crate) const TINY: &str = r#"
preset = "quick_paper"
seed = 3
[simulation]
duration_s = 7.0
transient_s = 2.0
[objective]
weights = [0.4, 0.3, 0.1, 0.2]
[selection]
method = "given"
parameters = ["front.air_spring.cz", "front.guide_wheel.kr"]
[annealing]
algorithm = "mssa"
n_starts = 2
probe_trials = 1
trials_per_level = 3
cooling_factor = 0.5
final_temperature = { ratio = 0.1 }
max_evaluations = 0
"#;

/// The output directory of the reference run (2 threads, uninterrupted), run once.
pub(crate) fn reference() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("optimise-reference");
        std::fs::write(dir.join("tiny.toml"), TINY).unwrap();
        let out = xtask(
            &dir,
            &["optimise", "--config", "tiny.toml", "--threads", "2", "--out", "out", "--quiet"],
        );
        expect_success(&out, "optimise (reference)");
        dir.join("out")
    })
}

#[test]
fn result_is_consistent_and_never_worse_than_the_baseline() {
    let out = reference();
    let result = read_json(&out.join("result.json"));
    let g: Vec<f64> = ["g1", "g2", "g3", "g4"].iter().map(|k| num(&result[k], k)).collect();
    let w: Vec<f64> =
        result["weights"].as_array().unwrap().iter().map(|v| num(v, "weight")).collect();
    assert_eq!(w, vec![0.4, 0.3, 0.1, 0.2]);
    let ob = num(&result["ob"], "ob");
    // Eq. (37). The tool sums w·g in this order and JSON round-trips floats exactly, so the two
    // agree to the last bit; 1e-15 only allows for a different association of the sum.
    let weighted = w[0] * g[0] + w[1] * g[1] + w[2] * g[2] + w[3] * g[3];
    assert!((ob - weighted).abs() <= 1e-15, "ob = {ob}, Σwg = {weighted}");
    // The baseline (ob = 1 exactly) is evaluated first, so the best can only be as good or better.
    assert!(ob <= 1.0, "ob = {ob} is worse than the baseline");
    for (key, g_i) in ["sperling", "wear", "noise", "stress"].iter().zip(&g) {
        let improvement = num(&result["improvement_percent"][key], key);
        assert!((improvement - 100.0 * (1.0 - g_i)).abs() < 1e-12, "{key}: {improvement}");
    }
    // best_x names exactly the selected parameters, and the values follow k = 10^x k0.
    let best_x = result["best_x"].as_object().unwrap();
    assert_eq!(best_x.len(), 2);
    for p in result["parameters"].as_array().unwrap() {
        let x = num(&p["x"], "x");
        let (before, after) = (num(&p["before"], "before"), num(&p["after"], "after"));
        assert_eq!(num(&best_x[p["name"].as_str().unwrap()], "best_x"), x);
        // Eq. (21): the tool multiplies k0 by 10^x (exactly 1 for x = 0), as here.
        let factor = if x == 0.0 { 1.0 } else { 10f64.powf(x) };
        assert_eq!(after, before * factor, "{p}");
    }
    // Every evaluation is in evaluations.csv; the Pareto set is a non-empty subset of it.
    let evaluations = read(&out.join("evaluations.csv"));
    let n_rows = evaluations.lines().count() - 1;
    let run = read_json(&out.join("run.json"));
    assert_eq!(n_rows as f64, num(&run["evaluations"]["total"], "total"));
    // 1 baseline + 2 starts + 2 probes + 4 levels × 3 trials × 2 chains.
    assert_eq!(n_rows, 1 + 2 + 2 + 4 * 3 * 2);
    let pareto = read(&out.join("pareto.csv"));
    let pareto_rows: Vec<&str> = pareto.lines().skip(1).collect();
    assert!(!pareto_rows.is_empty() && pareto_rows.len() <= n_rows);
    for row in &pareto_rows {
        assert!(evaluations.contains(row), "pareto row not among the evaluations: {row}");
    }
    let history = read(&out.join("history.csv"));
    assert_eq!(history.lines().count() - 1, 4 * 2, "one row per level and chain");
    for svg in [
        "objective_vs_inverse_temperature.svg",
        "best_vs_inverse_temperature.svg",
        "metrics_before_after.svg",
        "sperling_before_after.svg",
        "wear_before_after.svg",
        "stress_before_after.svg",
        "noise_before_after.svg",
    ] {
        assert!(read(&out.join(svg)).starts_with("<svg"), "{svg}");
    }
}

#[test]
fn static_tyre_deflections_are_reported_and_carry_the_weight() {
    use monorail_vehicle::{ParamId, VehicleDescription, VehicleModel};
    let result = read_json(&reference().join("result.json"));
    let before = &result["static_deflection_before"];
    let after = &result["static_deflection_after"];
    // At rest the radial law (Eq. 8) is F = k_r·δ, and the 8 running tyres carry the weight, so
    // their deflections sum to W/k_r: the largest is at least the mean W/(8k_r), and with the
    // two bogies loaded nearly alike, not much more.
    let description = VehicleDescription::safege_default();
    let weight_n = VehicleModel::new(&description).unwrap().settle().unwrap().weight_n;
    let kr: f64 = "front.driving_wheel.kr".parse::<ParamId>().unwrap().value(&description.vehicle);
    let mean = weight_n / (8.0 * kr);
    let driving = num(&before["driving_m"], "driving_m");
    assert!(driving >= mean * (1.0 - 1e-9) && driving <= 1.25 * mean, "{driving} vs {mean}");
    // The side wheels are preloaded against the walls; every kind is in contact before and after.
    for kind in ["driving_m", "guide_m", "stable_m"] {
        let (b, a) = (num(&before[kind], kind), num(&after[kind], kind));
        assert!(b > 0.0 && a > 0.0, "{kind}: {b} -> {a}");
    }
}

#[test]
fn simulate_on_best_vehicle_reproduces_the_reported_metrics() {
    let out = reference();
    let dir = out.parent().unwrap().join("resimulate");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(out.parent().unwrap().join("resimulate-kept"));
    let best = out.join("best_vehicle.toml");
    let sim = xtask(
        out.parent().unwrap(),
        &["simulate", "--vehicle", best.to_str().unwrap(), "--out", "resimulate", "--quiet"],
    );
    expect_success(&sim, "simulate best_vehicle.toml");
    let metrics = read_json(&dir.join("metrics.json"));
    let result = read_json(&out.join("result.json"));
    let after = &result["metrics_after"][0];
    let perf = &metrics["performance"];
    // The runs are deterministic (same description, seed, step and metrics): exact equality.
    assert_eq!(perf["lateral_sperling"], after["lateral_sperling"]);
    assert_eq!(perf["vertical_sperling"], after["vertical_sperling"]);
    assert_eq!(perf["totals"]["sperling"], after["sperling_sum"]);
    assert_eq!(perf["totals"]["wear_n_per_m2"], after["wear_n_per_m2"]);
    assert_eq!(perf["totals"]["noise_db"], after["noise_db"]);
    assert_eq!(perf["totals"]["stress_pa"], after["stress_pa"]);
    assert_eq!(metrics["metrics_from"], "accumulated during the run");
    assert!(dir.join("report.html").exists());
    assert!(!dir.join("timeseries.csv").exists(), "no record without --timeseries");
    // With the record kept: the same metrics, computed from the whole record, and its files.
    let kept = xtask(
        out.parent().unwrap(),
        &[
            "simulate",
            "--vehicle",
            best.to_str().unwrap(),
            "--out",
            "resimulate-kept",
            "--timeseries",
            "--quiet",
        ],
    );
    expect_success(&kept, "simulate --timeseries best_vehicle.toml");
    let kept_dir = out.parent().unwrap().join("resimulate-kept");
    let kept_metrics = read_json(&kept_dir.join("metrics.json"));
    assert_eq!(kept_metrics["metrics_from"], "whole record");
    assert_eq!(kept_metrics["performance"], metrics["performance"]);
    assert_eq!(kept_metrics["limits"], metrics["limits"]);
    for file in [
        "timeseries.csv",
        "acceleration_lateral.svg",
        "acceleration_vertical.svg",
        "spectrum_lateral.svg",
        "report.html",
    ] {
        assert!(kept_dir.join(file).exists(), "{file}");
    }
}

#[test]
fn one_and_two_threads_give_the_same_result() {
    let reference = reference();
    let dir = scratch("optimise-one-thread");
    std::fs::write(dir.join("tiny.toml"), TINY).unwrap();
    let out = xtask(
        &dir,
        &["optimise", "--config", "tiny.toml", "--threads", "1", "--out", "out", "--quiet"],
    );
    expect_success(&out, "optimise --threads 1");
    // result.json holds no timings: it must be byte-identical.
    for file in ["result.json", "evaluations.csv", "history.csv", "pareto.csv", "best_vehicle.toml"]
    {
        assert_eq!(read(&dir.join("out").join(file)), read(&reference.join(file)), "{file}");
    }
}

#[test]
fn stopped_and_resumed_run_equals_the_uninterrupted_one() {
    stop_and_resume(2);
}

#[test]
fn stopped_after_the_selection_and_resumed_equals_the_uninterrupted_one() {
    stop_and_resume(0);
}

/// Stops after `k` levels (0: after the selection, before any annealing), resumes on another
/// thread count, and compares every output with the uninterrupted reference run.
fn stop_and_resume(k: u32) {
    let reference = reference();
    let dir = scratch(&format!("optimise-resume-{k}"));
    let k_text = k.to_string();
    std::fs::write(dir.join("tiny.toml"), TINY).unwrap();
    let first = xtask(
        &dir,
        &[
            "optimise",
            "--config",
            "tiny.toml",
            "--threads",
            "2",
            "--out",
            "out",
            "--stop-after-levels",
            &k_text,
            "--quiet",
        ],
    );
    let stdout = expect_success(&first, "optimise --stop-after-levels");
    assert!(stdout.contains(&format!("stopped after {k} ")), "{stdout}");
    assert!(!dir.join("out/result.json").exists(), "a stopped run wrote a result");
    let second = xtask(&dir, &["optimise", "--resume", "out", "--threads", "1", "--quiet"]);
    expect_success(&second, "optimise --resume");
    for file in ["result.json", "evaluations.csv", "history.csv", "pareto.csv", "best_vehicle.toml"]
    {
        assert_eq!(read(&dir.join("out").join(file)), read(&reference.join(file)), "{file}");
    }
    let run = read_json(&dir.join("out/run.json"));
    assert_eq!(run["resumed_from"], "out");
}

/// Softening the running tyres is what the objective wants; a deflection limit just above the
/// baseline's (19.8 mm for the default vehicle) must stop it there.
const CONSTRAINED: &str = r#"
preset = "quick_paper"
seed = 4
[simulation]
duration_s = 7.0
transient_s = 2.0
[selection]
method = "given"
parameters = ["front.driving_wheel.kr", "rear.driving_wheel.kr"]
[annealing]
algorithm = "mssa"
n_starts = 2
probe_trials = 1
trials_per_level = 4
cooling_factor = 0.5
final_temperature = { ratio = 0.1 }
[constraints.max_static_deflection_m]
driving = 0.021
"#;

#[test]
fn a_deflection_limit_is_enforced_on_every_accepted_point() {
    let dir = scratch("optimise-constrained");
    std::fs::write(dir.join("c.toml"), CONSTRAINED).unwrap();
    let args = ["optimise", "--config", "c.toml", "--out", "out", "--quiet"];
    expect_success(&xtask(&dir, &args), "optimise with a constraint");
    let result = read_json(&dir.join("out/result.json"));
    let after = num(&result["static_deflection_after"]["driving_m"], "driving_m");
    assert!(after <= 0.021, "the best point deflects {after} m, above the 0.021 m limit");
    // Infeasible trials were made, recorded as invalid with the reason, and never the best.
    let evaluations = read(&dir.join("out/evaluations.csv"));
    let infeasible = evaluations.lines().filter(|l| l.contains("invalid: constraint")).count();
    assert!(infeasible > 0, "no trial crossed the limit:\n{evaluations}");
    let run = read_json(&dir.join("out/run.json"));
    assert_eq!(num(&run["evaluations"]["divergent_filtered"], "filtered"), infeasible as f64);
    // Without the limit the same search softens the tyres past it.
    let free = CONSTRAINED.replace("[constraints.max_static_deflection_m]\ndriving = 0.021\n", "");
    std::fs::write(dir.join("free.toml"), free).unwrap();
    let args = ["optimise", "--config", "free.toml", "--out", "free", "--quiet"];
    expect_success(&xtask(&dir, &args), "optimise without the constraint");
    let free_after =
        num(&read_json(&dir.join("free/result.json"))["static_deflection_after"]["driving_m"], "");
    assert!(free_after > 0.021, "the unconstrained optimum deflects only {free_after} m");
}

/// The default objective — duty cycle, constraints, tied bogies, hold-out check — on a tiny
/// budget: two scenarios, two tied variables, one hold-out seed.
const DUTY: &str = r#"
seed = 2
[simulation]
duration_s = 12.0
transient_s = 2.0
[objective]
holdout_seeds = [21]
[[objective.scenarios]]
name = "60 km/h AW0"
weight = 1.0
speed_kmh = 60.0
load_case = "aw0"
[[objective.scenarios]]
name = "40 km/h AW3"
weight = 1.0
speed_kmh = 40.0
load_case = "aw3"
[selection]
parameters = ["both.air_spring.cz", "both.driving_wheel.kr"]
[annealing]
batch_size = 2
max_evaluations = 30
"#;

#[test]
fn the_default_objective_reports_margins_bounds_and_the_holdout_check() {
    let dir = scratch("optimise-duty");
    std::fs::write(dir.join("duty.toml"), DUTY).unwrap();
    let out = xtask(&dir, &["optimise", "--config", "duty.toml", "--out", "out", "--quiet"]);
    let stdout = expect_success(&out, "optimise (duty cycle)");
    assert!(stdout.contains("constraint margins") && stdout.contains("hold-out"), "{stdout}");
    let result = read_json(&dir.join("out/result.json"));
    let constraints = result["constraints"].as_array().expect("constraint list");
    assert_eq!(constraints.len(), 8);
    for c in constraints {
        assert_eq!(c["satisfied"], true);
        if c["name"] == "car_body_clearance" {
            // No route in this duty cycle: nothing judges the clearance.
            assert!(c["margin"].is_null(), "{c}");
            continue;
        }
        // The optimum is feasible: every margin is non-negative and says so.
        assert!(num(&c["margin"], "margin") >= 0.0, "{c}");
    }
    let scenarios = result["scenarios"].as_array().expect("scenarios");
    assert_eq!(scenarios.len(), 2);
    assert_eq!(num(&scenarios[0]["weight"], "weight"), 0.5);
    // g is the weighted mean of the scenarios' g (Eq. 37 on those means).
    for (i, key) in ["g1", "g2", "g3", "g4"].iter().enumerate() {
        let mean: f64 =
            scenarios.iter().map(|s| num(&s["weight"], "w") * num(&s["g"][i], "g")).sum();
        assert!((num(&result[key], key) - mean).abs() < 1e-14, "{key}");
    }
    assert!(result["n_exponents_at_bound"].as_u64().unwrap() <= 2);
    let holdout = &result["holdout"];
    assert_eq!(holdout["track_seeds"], serde_json::json!([21]));
    assert_eq!(holdout["scenarios"].as_array().unwrap().len(), 2);
    assert_eq!(holdout["constraints"].as_array().unwrap().len(), 8);
    let best: Vec<String> = result["best_x"].as_object().unwrap().keys().cloned().collect();
    assert_eq!(best, ["both.air_spring.cz", "both.driving_wheel.kr"]);
    let evaluations = read(&dir.join("out/evaluations.csv"));
    let header = evaluations.lines().next().unwrap();
    assert!(header.ends_with(",margin_car_body_clearance"), "{header}");
    assert!(header.contains(",margin_running_tyre_static_deflection,"), "{header}");
}

/// The default optimiser (efficient) on a tiny budget: 2 parameters, batches of 2, 60
/// evaluations of 7 s runs (the first iteration's local search alone may take up to 8 sweeps
/// of 2 polls of 2 points and their combined points, so 60 leaves room for several iterations).
const TINY_EFFICIENT: &str = r#"
preset = "quick_paper"
seed = 5
[simulation]
duration_s = 7.0
transient_s = 2.0
[selection]
method = "given"
parameters = ["front.air_spring.cz", "front.guide_wheel.kr"]
[annealing]
batch_size = 2
max_evaluations = 60
"#;

#[test]
fn the_efficient_optimiser_resumes_bit_identically_on_another_thread_count() {
    let dir = scratch("optimise-efficient");
    std::fs::write(dir.join("e.toml"), TINY_EFFICIENT).unwrap();
    let args = ["optimise", "--config", "e.toml", "--threads", "2", "--out", "whole", "--quiet"];
    expect_success(&xtask(&dir, &args), "optimise (efficient)");
    let result = read_json(&dir.join("whole/result.json"));
    assert_eq!(result["algorithm"], "efficient");
    assert!(num(&result["ob"], "ob") <= 1.0);
    let run = read_json(&dir.join("whole/run.json"));
    // The budget is never exceeded: a batch that would exceed it is not started, and no batch
    // holds more than batch_size + 1 = 3 points, so the run stops at most 2 short of it.
    let n_opt = num(&run["evaluations"]["annealing"], "annealing");
    assert!((58.0..=60.0).contains(&n_opt), "{n_opt} optimiser evaluations");
    let history = read(&dir.join("whole/history.csv"));
    let n_iterations = num(&run["annealing"]["levels"], "levels");
    assert_eq!((history.lines().count() - 1) as f64, n_iterations, "one row per iteration");
    assert!(n_iterations >= 2.0, "too few iterations to interrupt");
    assert!(read(&dir.join("whole/convergence.svg")).starts_with("<svg"));
    let stop = [
        "optimise",
        "--config",
        "e.toml",
        "--threads",
        "2",
        "--out",
        "part",
        "--stop-after-levels",
        "1",
        "--quiet",
    ];
    let stdout = expect_success(&xtask(&dir, &stop), "optimise --stop-after-levels 1");
    assert!(stdout.contains("stopped after 1 iterations"), "{stdout}");
    let resume = ["optimise", "--resume", "part", "--threads", "1", "--quiet"];
    expect_success(&xtask(&dir, &resume), "optimise --resume (efficient)");
    for file in ["result.json", "evaluations.csv", "history.csv", "pareto.csv", "best_vehicle.toml"]
    {
        assert_eq!(
            read(&dir.join("part").join(file)),
            read(&dir.join("whole").join(file)),
            "{file}"
        );
    }
}
