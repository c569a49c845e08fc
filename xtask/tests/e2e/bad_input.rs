//! Each bad input gives exit code 2, one message naming the file / line / field, and leaves the
//! output directory exactly as it was.

use std::path::Path;

use crate::support::{scratch, xtask};

/// The output directory's entries and contents, sorted.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut entries: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            let bytes =
                if e.path().is_file() { std::fs::read(e.path()).unwrap() } else { Vec::new() };
            (name, bytes)
        })
        .collect();
    entries.sort();
    entries
}

/// Runs `args` (with `--out out` appended) in a scratch dir holding `files`, and checks exit
/// code 2, every needle in stderr, and an untouched `out/`.
fn check(name: &str, files: &[(&str, &str)], args: &[&str], needles: &[&str]) {
    let dir = scratch(&format!("bad-{name}"));
    for (file, text) in files {
        std::fs::write(dir.join(file), text).unwrap();
    }
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("sentinel.txt"), "an earlier result").unwrap();
    let before = snapshot(&out);
    let mut full: Vec<&str> = args.to_vec();
    full.extend(["--out", "out", "--quiet"]);
    let output = xtask(&dir, &full);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{name}: exit code {:?}\n{stderr}", output.status);
    for needle in needles {
        assert!(stderr.contains(needle), "{name}: `{needle}` not in:\n{stderr}");
    }
    assert_eq!(stderr.matches("error:").count(), 1, "{name}: one error message:\n{stderr}");
    assert_eq!(snapshot(&out), before, "{name}: the output directory changed");
}

#[test]
fn bad_optimise_configs() {
    let optimise = |cfg: &'static str| ["optimise", "--config", cfg];
    check("missing", &[], &optimise("missing.toml"), &["missing.toml"]);
    check(
        "malformed",
        &[("c.toml", "[annealing\nn_starts = 2\n")],
        &optimise("c.toml"),
        &["c.toml", "line 1"],
    );
    check(
        "unknown-field",
        &[("c.toml", "[annealing]\ncooling = 0.9\n")],
        &optimise("c.toml"),
        &["c.toml", "line 2", "unknown field", "cooling"],
    );
    check(
        "unknown-parameter",
        &[("c.toml", "[selection]\nparameters = [\"front.air_spring.kq\"]\n")],
        &optimise("c.toml"),
        &["c.toml", "line 2", "selection.parameters", "unknown parameter `front.air_spring.kq`"],
    );
    check(
        "bounds",
        &[("c.toml", "[selection.bounds]\n\"both.air_spring.cz\" = [0.3, 0.3]\n")],
        &optimise("c.toml"),
        &[
            "c.toml",
            "line 2",
            "both.air_spring.cz",
            "lower bound 0.3 must be below upper bound 0.3",
        ],
    );
    check(
        "negative-speed",
        &[("c.toml", "[simulation]\nspeed_kmh = -60.0\n")],
        &optimise("c.toml"),
        &["c.toml", "line 2", "simulation.speed_kmh", "-60"],
    );
    check(
        "negative-duration",
        &[("c.toml", "\n[simulation]\nduration_s = -5.0\n")],
        &optimise("c.toml"),
        &["c.toml", "line 3", "simulation.duration_s", "-5"],
    );
    check(
        "too-short",
        &[("c.toml", "[simulation]\nduration_s = 5.0\ntransient_s = 2.0\n")],
        &optimise("c.toml"),
        &["c.toml", "line 2", "simulation.duration_s", "records 3 s", "Sperling window"],
    );
    check(
        "negative-limit",
        &[("c.toml", "[constraints.max_static_deflection_m]\nguide = -0.01\n")],
        &optimise("c.toml"),
        &["c.toml", "line 2", "constraints.max_static_deflection_m.guide", "-0.01"],
    );
    check(
        "baseline-infeasible",
        &[("c.toml", "seed = 1\n[constraints.max_static_deflection_m]\ndriving = 0.01\n")],
        &optimise("c.toml"),
        &["c.toml", "line 3", "constraints.max_static_deflection_m.driving", "already deflects"],
    );
    check("no-checkpoint", &[], &["optimise", "--resume", "nowhere"], &["--resume", "nowhere"]);
}

#[test]
fn bad_simulate_inputs() {
    check("sim-speed", &[], &["simulate", "--speed-kmh", "-10"], &["--speed-kmh", "-10"]);
    check("sim-duration", &[], &["simulate", "--duration-s", "-3"], &["--duration-s", "-3"]);
    check("sim-missing", &[], &["simulate", "--vehicle", "none.toml"], &["none.toml"]);
    let fixture = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../crates/monorail-vehicle/data/vehicle.toml"),
    )
    .unwrap();
    let needle = "[car_body]\nmass_kg = 11000.0";
    assert!(fixture.contains(needle), "the fixture's car-body mass line moved");
    let bad = fixture.replacen(needle, "[car_body]\nmass_kg = -11000.0", 1);
    let line = bad.lines().position(|l| l.starts_with("mass_kg = -11000.0")).unwrap() + 1;
    let line_text = format!("line {line}");
    check(
        "sim-negative-mass",
        &[("bad_vehicle.toml", &bad)],
        &["simulate", "--vehicle", "bad_vehicle.toml"],
        &["bad_vehicle.toml", &line_text, "car_body.mass_kg"],
    );
}

#[test]
fn bad_calibrate_inputs() {
    let csv = "# a comment\nspeed_kmh,direction,sensor_point,sperling\n60,sideways,centre,2.0\n";
    check(
        "cal-direction",
        &[("m.csv", csv)],
        &["calibrate", "--measurements", "m.csv"],
        &["m.csv", "line 3", "direction", "sideways"],
    );
    let csv = "speed_kmh,direction,sensor_point,sperling\n-60,lateral,centre,2.0\n";
    check(
        "cal-speed",
        &[("m.csv", csv)],
        &["calibrate", "--measurements", "m.csv"],
        &["m.csv", "line 2", "speed_kmh", "-60"],
    );
    let csv = "speed_kmh,direction,sensor_point,sperling\n60,lateral,centre,2.0\n";
    check(
        "cal-param",
        &[("m.csv", csv)],
        &["calibrate", "--measurements", "m.csv", "--params", "rear.air_sprung.cz"],
        &["--params", "unknown parameter `rear.air_sprung.cz`", "rear.air_spring.cz"],
    );
    check("cal-missing", &[], &["calibrate", "--measurements", "none.csv"], &["none.csv"]);
}

#[test]
fn bad_backend_flags() {
    // Without the `mpi` feature the MPI backend is refused with the way to build it.
    #[cfg(not(feature = "mpi"))]
    check(
        "backend-mpi",
        &[],
        &["optimise", "--backend", "mpi"],
        &["--backend mpi", "--features mpi", "libopenmpi-dev", "mpirun"],
    );
    check(
        "backend-timeout",
        &[],
        &["sensitivity", "--vehicle", "--rank-timeout-s", "-1"],
        &["--rank-timeout-s", "-1"],
    );
    check(
        "backend-analytic",
        &[],
        &["sensitivity", "--function", "ishigami", "--backend", "mpi"],
        &["--backend mpi", "--vehicle"],
    );
}
