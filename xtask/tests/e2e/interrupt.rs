//! Interruptions: a run stopped by Ctrl-C in its Sobol step and a run killed outright during
//! its optimiser both resume to the uninterrupted run's result, bit for bit; a fresh run into a
//! finished run's directory keeps that run in `previous/`; an unfinished run is not overwritten.

use std::{
    path::Path,
    process::{Child, Command, Stdio},
    time::{Duration, Instant},
};

use crate::support::{expect_success, read, scratch, xtask};

/// Three parameters (a small catalogue), a 16-row Sobol base (80 design rows: two Sobol
/// checkpoints of 64 and 16 rows), the top 2 moved by the default (efficient) optimiser in
/// batches of 2 with a budget of 24 evaluations, 7 s runs, on the paper's single-run objective
/// (the interruption, not the objective, is under test).
const CONFIG: &str = r#"
preset = "quick_paper"
seed = 5
[vehicle]
catalogue = "catalogue.toml"
[simulation]
duration_s = 7.0
transient_s = 2.0
[selection]
method = "sobol"
parameters = ["front.air_spring.cz"]
samples = 16
top_k = 2
resamples = 20
[annealing]
batch_size = 2
max_evaluations = 24
"#;

const CATALOGUE: &str = r#"
[[parameter]]
name = "front.air_spring.cz"
scales = "front air spring vertical damping"
unit = "N·s/m"
x_min = -0.5
x_max = 0.5
paper_selected = true

[[parameter]]
name = "front.guide_wheel.kr"
scales = "front guide wheel radial stiffness"
unit = "N/m"
x_min = -0.5
x_max = 0.5
paper_selected = true

[[parameter]]
name = "rear.air_spring.ky"
scales = "rear air spring lateral stiffness"
unit = "N/m"
x_min = -0.5
x_max = 0.5
paper_selected = true
"#;

/// The files that must be identical between an interrupted-and-resumed and an uninterrupted
/// run (run.json holds wall times and `resumed_from`, report.html shows them).
const SAME: [&str; 5] =
    ["result.json", "evaluations.csv", "pareto.csv", "history.csv", "best_vehicle.toml"];

fn setup(name: &str) -> std::path::PathBuf {
    let dir = scratch(name);
    std::fs::write(dir.join("c.toml"), CONFIG).unwrap();
    std::fs::write(dir.join("catalogue.toml"), CATALOGUE).unwrap();
    dir
}

fn spawn(dir: &Path, out: &str) -> Child {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["optimise", "--config", "c.toml", "--threads", "2", "--quiet", "--out", out])
        .current_dir(dir)
        .env_remove("RUST_LOG")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("running the xtask binary")
}

/// Polls `out/checkpoint/state.json` until `ready` holds for it (or the run ends).
fn wait_for(child: &mut Child, state: &Path, ready: impl Fn(&serde_json::Value) -> bool) -> bool {
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(240) {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        if let Some(value) = std::fs::read_to_string(state)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            && ready(&value)
        {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("no checkpoint state matched in 240 s");
}

fn signal(child: &Child, name: &str) {
    let status = Command::new("kill").args([name, &child.id().to_string()]).status().unwrap();
    assert!(status.success(), "kill {name} failed");
}

fn assert_same(a: &Path, b: &Path) {
    for file in SAME {
        assert_eq!(read(&a.join(file)), read(&b.join(file)), "{file} differs");
    }
}

#[test]
fn interrupted_runs_resume_bit_identically() {
    let dir = setup("interrupt");
    let reference = xtask(
        &dir,
        &["optimise", "--config", "c.toml", "--threads", "2", "--quiet", "--out", "ref"],
    );
    expect_success(&reference, "optimise (reference)");
    let n_records = |v: &serde_json::Value| v["n_records"].as_u64().unwrap_or(0);

    // Ctrl-C in the Sobol step (after its first 64-row checkpoint, before the optimiser).
    let mut child = spawn(&dir, "sigint");
    let state = dir.join("sigint/checkpoint/state.json");
    let in_sobol = wait_for(&mut child, &state, |v| n_records(v) > 1 && v["optimiser"].is_null());
    if in_sobol {
        signal(&child, "-INT");
    }
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    if in_sobol {
        assert_eq!(output.status.code(), Some(130), "Ctrl-C exit code:\n{stderr}");
        assert!(stderr.contains("--resume sigint"), "how to resume:\n{stderr}");
        assert!(!dir.join("sigint/result.json").exists());
        // A fresh run would discard the unfinished one: refused.
        let again = xtask(&dir, &["optimise", "--config", "c.toml", "--quiet", "--out", "sigint"]);
        assert_eq!(again.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&again.stderr).contains("unfinished run"));
        let resumed = xtask(&dir, &["optimise", "--resume", "sigint", "--threads", "1", "--quiet"]);
        expect_success(&resumed, "optimise --resume after Ctrl-C");
    }
    assert_same(&dir.join("ref"), &dir.join("sigint"));

    // SIGKILL during the optimiser of a fresh run into a copy of the finished reference.
    let killed = dir.join("killed");
    std::fs::create_dir_all(&killed).unwrap();
    for file in ["result.json", "run.json", "evaluations.csv"] {
        std::fs::copy(dir.join("ref").join(file), killed.join(file)).unwrap();
    }
    let mut child = spawn(&dir, "killed");
    let state = killed.join("checkpoint/state.json");
    let annealing = wait_for(&mut child, &state, |v| !v["optimiser"].is_null());
    if annealing {
        signal(&child, "-KILL");
    }
    let _ = child.wait_with_output().unwrap();
    // The finished run it replaced is kept whole in previous/.
    assert_eq!(read(&killed.join("previous/result.json")), read(&dir.join("ref/result.json")));
    if annealing {
        let resumed = xtask(&dir, &["optimise", "--resume", "killed", "--quiet"]);
        expect_success(&resumed, "optimise --resume after SIGKILL");
    }
    assert_same(&dir.join("ref"), &killed);
}
