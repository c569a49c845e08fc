//! The hostile-input corpus: malformed, hostile and oversized inputs to every command, each
//! with its expected exit code and a fragment of its message, run through the built binary
//! under a time limit (no hang), and checked never to panic. Then a property test that mutates
//! valid configuration and vehicle files at random, and edits of a real checkpoint.
//!
//! Every case is cheap: it fails at validation or at the up-front resource estimate, before any
//! simulation (or, for the few that succeed, runs a tiny one).

use std::{
    path::{Path, PathBuf},
    process::{Command, Stdio},
    time::{Duration, Instant},
};

use crate::support::scratch;

/// The measured Sperling indices shipped with the repository.
const MEASUREMENTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/measurements.csv");

/// The shipped S-curve scenario.
const S_CURVE: &str = include_str!("../../../crates/monorail-vehicle/data/scenarios/s_curve.toml");

/// The embedded default vehicle, as a user would copy it.
const VEHICLE: &str = include_str!("../../../crates/monorail-vehicle/data/vehicle.toml");

/// Longest a case may take: a validation failure takes milliseconds; anything near this is a
/// hang (the binary is the test-profile build, optimised).
const TIME_LIMIT: Duration = Duration::from_secs(60);

/// What a run gave.
struct Ran {
    code: Option<i32>,
    stderr: String,
    stdout: String,
}

/// Runs the binary with `args` in `dir` under [`TIME_LIMIT`], killing it if it hangs.
fn run(dir: &Path, args: &[String]) -> Ran {
    let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .current_dir(dir)
        .env_remove("RUST_LOG")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("running the xtask binary");
    let started = Instant::now();
    loop {
        if let Some(_status) = child.try_wait().expect("waiting for xtask") {
            break;
        }
        if started.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("xtask {args:?} hung (killed after {TIME_LIMIT:?})");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let output = child.wait_with_output().expect("collecting xtask's output");
    Ran {
        code: output.status.code(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
    }
}

/// Asserts what every run must hold: no panic, no abort, no signal death, one error line.
fn assert_clean(ran: &Ran, what: &str) {
    assert!(!ran.stderr.contains("panicked"), "{what}: panicked:\n{}", ran.stderr);
    assert!(ran.code.is_some(), "{what}: killed by a signal:\n{}", ran.stderr);
    assert_ne!(ran.code, Some(101), "{what}: exit code 101 (a panic):\n{}", ran.stderr);
    assert_ne!(ran.code, Some(134), "{what}: abort:\n{}", ran.stderr);
    if ran.code == Some(1) || ran.code == Some(2) {
        // A repeated cause ("X: X") is a message that says the same thing twice.
        for line in ran.stderr.lines().filter(|l| l.starts_with("error:")) {
            let parts: Vec<&str> = line.split(": ").collect();
            for pair in parts.windows(2) {
                assert!(
                    pair[0].len() < 12 || pair[0] != pair[1],
                    "{what}: repeated cause `{}`:\n{line}",
                    pair[0]
                );
            }
        }
    }
}

/// One case of the table.
struct Case {
    name: &'static str,
    code: i32,
    needle: &'static str,
    args: Vec<String>,
}

fn case(name: &'static str, code: i32, needle: &'static str, args: &[&str]) -> Case {
    Case { name, code, needle, args: args.iter().map(|s| (*s).to_owned()).collect() }
}

/// `VEHICLE` with `key = value` in `[table]` replaced by `key = new` (the key must exist).
fn vehicle_with(table: &str, key: &str, new: &str) -> String {
    let mut in_table = false;
    let mut done = false;
    let lines: Vec<String> = VEHICLE
        .lines()
        .map(|line| {
            let trimmed = line.trim();
            if trimmed.starts_with('[') {
                in_table = trimmed == format!("[{table}]");
            } else if in_table && !done && trimmed.split('=').next().map(str::trim) == Some(key) {
                done = true;
                return format!("{key} = {new}");
            }
            line.to_owned()
        })
        .collect();
    assert!(done, "no `{key}` in [{table}] of the default vehicle");
    lines.join("\n") + "\n"
}

/// A scratch directory with the shared hostile files: a valid vehicle, a directory, a FIFO, a
/// regular file (as a bogus --out), invalid UTF-8, an empty file, a large file.
fn corpus_dir(name: &str) -> PathBuf {
    let dir = scratch(name);
    let write = |file: &str, bytes: &[u8]| std::fs::write(dir.join(file), bytes).unwrap();
    write("vehicle.toml", VEHICLE.as_bytes());
    write("file.txt", b"a regular file\n");
    write("garbage.bin", &[0xff, 0xfe, 0x00, 0x80, 0xc3, 0x28, b'\n']);
    write("empty.toml", b"");
    write("big.toml", "# filler\n".repeat(300_000).as_bytes());
    std::fs::create_dir_all(dir.join("adir")).unwrap();
    let fifo = Command::new("mkfifo").arg(dir.join("fifo")).status();
    assert!(fifo.is_ok_and(|s| s.success()), "mkfifo failed");
    dir
}

/// Runs every case in `dir`: exit code, message fragment, cleanliness.
fn run_table(dir: &Path, cases: &[Case]) {
    let mut failures = Vec::new();
    for c in cases {
        let ran = run(dir, &c.args);
        assert_clean(&ran, c.name);
        let text = format!("{}{}", ran.stderr, ran.stdout);
        if ran.code != Some(c.code) || !text.contains(c.needle) {
            failures.push(format!(
                "{}: expected exit {} with `{}`, got {:?}:\n{}",
                c.name, c.code, c.needle, ran.code, ran.stderr
            ));
        }
        if c.code == 2 {
            let errors = ran.stderr.matches("error:").count();
            if errors != 1 {
                failures.push(format!("{}: {errors} error messages:\n{}", c.name, ran.stderr));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// Writes `text` to `dir/name` and returns `name`.
fn put(dir: &Path, name: &'static str, text: &str) -> &'static str {
    std::fs::write(dir.join(name), text).unwrap();
    name
}

/// The vehicle, simulate, modes and tyre cases.
fn vehicle_cases(dir: &Path) -> Vec<Case> {
    let v = |name: &'static str, table: &str, key: &str, value: &str| {
        put(dir, name, &vehicle_with(table, key, value))
    };
    let step_tiny = v("step-tiny.toml", "run", "step_s", "1e-9");
    let step_zero = v("step-zero.toml", "run", "step_s", "0.0");
    let step_neg = v("step-neg.toml", "run", "step_s", "-0.001");
    let step_nan = v("step-nan.toml", "run", "step_s", "nan");
    let rate_low = v("rate-low.toml", "run", "output_rate_hz", "100.0");
    let rate_high = v("rate-high.toml", "run", "output_rate_hz", "1e12");
    let dur_huge = v("dur-huge.toml", "run", "duration_s", "1e9");
    let dur_inf = v("dur-inf.toml", "run", "duration_s", "inf");
    let transient = v("transient.toml", "run", "transient_s", "30.0");
    let speed_huge = v("speed-huge.toml", "run", "speed_m_per_s", "3e5");
    let speed_neg = v("speed-neg.toml", "run", "speed_m_per_s", "-16.0");
    let spacing_tiny = v("spacing-tiny.toml", "irregularity", "sample_spacing_m", "1e-9");
    let spacing_zero = v("spacing-zero.toml", "irregularity", "sample_spacing_m", "0.0");
    let band = v("band.toml", "irregularity", "wavelength_min_m", "100.0");
    let mass_zero = v("mass-zero.toml", "car_body", "mass_kg", "0.0");
    let mass_neg = v("mass-neg.toml", "car_body", "mass_kg", "-11000.0");
    let mass_nan = v("mass-nan.toml", "car_body", "mass_kg", "nan");
    let kr_zero = v("kr-zero.toml", "front.driving_wheel", "kr_n_per_m", "0.0");
    let kr_neg = v("kr-neg.toml", "front.driving_wheel", "kr_n_per_m", "-1.2e6");
    let mu = v("mu.toml", "front.driving_wheel", "mu_static", "-0.7");
    let radius = v("radius.toml", "front.driving_wheel", "radius_m", "0.0");
    let text_value = v("text-value.toml", "run", "duration_s", "\"twenty\"");
    let unknown = put(dir, "unknown.toml", &VEHICLE.replace("[run]\n", "[run]\nwarp = 9\n"));
    let duplicate =
        put(dir, "duplicate.toml", &VEHICLE.replace("[run]\n", "[run]\nduration_s = 5.0\n"));
    let truncated = put(dir, "truncated.toml", &VEHICLE[..VEHICLE.len() / 2]);
    let no_run = put(dir, "no-run.toml", &VEHICLE[..VEHICLE.find("[run]").unwrap()]);
    let integrator = v("integrator.toml", "run", "integrator", "\"euler\"");
    let sim = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = vec!["simulate", "--quiet"];
        a.extend_from_slice(extra);
        a
    };
    let mut cases = vec![
        // Global limit flags.
        case("max-memory-zero", 2, "--max-memory-gib", &sim(&["--max-memory-gib", "0"])),
        case("max-memory-nan", 2, "--max-memory-gib", &sim(&["--max-memory-gib", "nan"])),
        case("max-work-inf", 2, "--max-work", &sim(&["--max-work", "inf"])),
        case("max-work-text", 2, "--max-work", &sim(&["--max-work", "lots"])),
        case("max-input-neg", 2, "--max-input-mib", &sim(&["--max-input-mib", "-1"])),
        // Simulate: flags.
        case("sim-duration-1e9", 2, "--max-memory-gib", &sim(&["--duration-s", "1e9"])),
        // An hour with its record kept is refused on memory; without it, it is bounded by
        // its work (here a tiny --max-work refuses it), not by a record it does not keep.
        case(
            "sim-duration-hour",
            2,
            "--max-memory-gib",
            &sim(&["--duration-s", "3600", "--timeseries"]),
        ),
        case(
            "sim-duration-hour-streamed",
            2,
            "--max-work",
            &sim(&["--duration-s", "3600", "--max-work", "1e5"]),
        ),
        case("sim-speed-1e6", 2, "--max-memory-gib", &sim(&["--speed-kmh", "1e6"])),
        case("sim-speed-zero", 2, "--speed-kmh", &sim(&["--speed-kmh", "0"])),
        case("sim-speed-nan", 2, "--speed-kmh", &sim(&["--speed-kmh", "nan"])),
        case("sim-speed-inf", 2, "--speed-kmh", &sim(&["--speed-kmh", "inf"])),
        case("sim-speed-neg-inf", 2, "--speed-kmh", &sim(&["--speed-kmh", "-inf"])),
        case("sim-speed-text", 2, "--speed-kmh", &sim(&["--speed-kmh", "fast"])),
        case("sim-duration-zero", 2, "--duration-s", &sim(&["--duration-s", "0"])),
        case("sim-duration-nan", 2, "--duration-s", &sim(&["--duration-s", "NaN"])),
        case("sim-duration-empty", 2, "--duration-s", &sim(&["--duration-s", ""])),
        case("sim-duration-short", 2, "Sperling window", &sim(&["--duration-s", "3"])),
        case("sim-seed-neg", 2, "--seed", &sim(&["--seed", "-1"])),
        case("sim-seed-overflow", 2, "--seed", &sim(&["--seed", "18446744073709551616"])),
        case("sim-load-case", 2, "--load-case", &sim(&["--load-case", "AW9"])),
        case("sim-unknown-flag", 2, "--warp", &sim(&["--warp", "9"])),
        // Simulate: the vehicle file.
        case("veh-missing", 2, "nowhere.toml", &sim(&["--vehicle", "nowhere.toml"])),
        case("veh-dir", 2, "a directory", &sim(&["--vehicle", "adir"])),
        case("veh-fifo", 2, "not a regular file", &sim(&["--vehicle", "fifo"])),
        case("veh-dev-zero", 2, "not a regular file", &sim(&["--vehicle", "/dev/zero"])),
        case("veh-garbage", 2, "not UTF-8", &sim(&["--vehicle", "garbage.bin"])),
        case("veh-empty", 2, "empty.toml", &sim(&["--vehicle", "empty.toml"])),
        case(
            "veh-too-big",
            2,
            "--max-input-mib",
            &sim(&["--vehicle", "big.toml", "--max-input-mib", "1"]),
        ),
        case("veh-step-tiny", 2, "run.step_s", &sim(&["--vehicle", step_tiny])),
        case("veh-step-tiny-work", 2, "--max-work", &sim(&["--vehicle", step_tiny])),
        case("veh-step-zero", 2, "run.step_s", &sim(&["--vehicle", step_zero])),
        case("veh-step-neg", 2, "run.step_s", &sim(&["--vehicle", step_neg])),
        case("veh-step-nan", 2, "run.step_s", &sim(&["--vehicle", step_nan])),
        case("veh-rate-low", 2, "output_rate_hz", &sim(&["--vehicle", rate_low])),
        case("veh-rate-high", 2, "run.step_s", &sim(&["--vehicle", rate_high])),
        case("veh-duration-huge", 2, "--max-memory-gib", &sim(&["--vehicle", dur_huge])),
        case("veh-duration-inf", 2, "run.duration_s", &sim(&["--vehicle", dur_inf])),
        case("veh-transient", 2, "transient_s", &sim(&["--vehicle", transient])),
        case("veh-speed-huge", 2, "--max-memory-gib", &sim(&["--vehicle", speed_huge])),
        case("veh-speed-neg", 2, "speed_m_per_s", &sim(&["--vehicle", speed_neg])),
        case("veh-spacing-tiny", 2, "--max-memory-gib", &sim(&["--vehicle", spacing_tiny])),
        case("veh-spacing-zero", 2, "sample_spacing_m", &sim(&["--vehicle", spacing_zero])),
        case("veh-band", 2, "wavelength", &sim(&["--vehicle", band])),
        case("veh-mass-zero", 2, "car_body.mass_kg", &sim(&["--vehicle", mass_zero])),
        case("veh-mass-neg", 2, "car_body.mass_kg", &sim(&["--vehicle", mass_neg])),
        case("veh-mass-nan", 2, "car_body.mass_kg", &sim(&["--vehicle", mass_nan])),
        case("veh-kr-zero", 2, "kr_n_per_m", &sim(&["--vehicle", kr_zero])),
        case("veh-kr-neg", 2, "kr_n_per_m", &sim(&["--vehicle", kr_neg])),
        case("veh-mu-neg", 2, "mu_static", &sim(&["--vehicle", mu])),
        case("veh-radius-zero", 2, "radius_m", &sim(&["--vehicle", radius])),
        case("veh-text-value", 2, "line", &sim(&["--vehicle", text_value])),
        case("veh-unknown-field", 2, "warp", &sim(&["--vehicle", unknown])),
        case("veh-duplicate-key", 2, "duplicate", &sim(&["--vehicle", duplicate])),
        case("veh-truncated", 2, "truncated.toml", &sim(&["--vehicle", truncated])),
        case("veh-no-run", 2, "run", &sim(&["--vehicle", no_run])),
        case("veh-integrator", 2, "euler", &sim(&["--vehicle", integrator])),
        // Simulate: the output directory.
        case("sim-out-file", 2, "not a directory", &sim(&["--out", "file.txt"])),
        case("sim-out-under-file", 2, "--out", &sim(&["--out", "file.txt/sub"])),
        case("sim-out-proc", 2, "cannot create", &sim(&["--out", "/proc/monorail-out"])),
        // Modes.
        case("modes-dir", 2, "a directory", &["modes", "--vehicle", "adir", "--quiet"]),
        case("modes-dev-zero", 2, "not a regular file", &["modes", "--vehicle", "/dev/zero"]),
        case("modes-missing", 2, "nowhere.toml", &["modes", "--vehicle", "nowhere.toml"]),
        case("modes-load-case", 2, "--load-case", &["modes", "--load-case", "AW4"]),
        case("modes-mass-zero", 2, "car_body.mass_kg", &["modes", "--vehicle", mass_zero]),
        case("modes-spacing-tiny", 2, "--max-memory-gib", &["modes", "--vehicle", spacing_tiny]),
        case("modes-out-file", 2, "not a directory", &["modes", "--out", "file.txt"]),
        case("modes-garbage", 2, "not UTF-8", &["modes", "--vehicle", "garbage.bin"]),
        // Tyre.
        case("tyre-fz-1e300", 2, "--fz", &["tyre", "--fz", "1e300", "--out", "o-tyre1"]),
        case("tyre-fz-neg", 2, "--fz", &["tyre", "--fz", "-5"]),
        case("tyre-fz-zero", 2, "--fz", &["tyre", "--fz", "0"]),
        case("tyre-fz-nan", 2, "--fz", &["tyre", "--fz", "nan"]),
        case("tyre-fz-inf", 2, "--fz", &["tyre", "--fz", "inf"]),
        case("tyre-fz-text", 2, "--fz", &["tyre", "--fz", "heavy"]),
        case("tyre-params-missing", 2, "nowhere.toml", &["tyre", "--params", "nowhere.toml"]),
        case("tyre-params-dir", 2, "a directory", &["tyre", "--params", "adir"]),
        case("tyre-params-fifo", 2, "not a regular file", &["tyre", "--params", "fifo"]),
        case("tyre-params-empty", 2, "empty.toml", &["tyre", "--params", "empty.toml"]),
        case("tyre-params-vehicle", 2, "vehicle.toml", &["tyre", "--params", "vehicle.toml"]),
        case("tyre-law", 2, "--law", &["tyre", "--law", "magic"]),
        case("tyre-out-file", 2, "not a directory", &["tyre", "--out", "file.txt"]),
    ];
    // Scenarios (routes): each bad route names the file and the field or segment.
    let scen = |name: &'static str, from: &str, to: &str| {
        assert!(S_CURVE.contains(from), "no `{from}` in the shipped S-curve");
        put(dir, name, &S_CURVE.replacen(from, to, 1))
    };
    let no_transition = scen(
        "scen-no-transition.toml",
        "kind = \"transition\"              # clothoid",
        "kind = \"straight\"                # was a clothoid",
    );
    let radius_neg = scen("scen-radius-neg.toml", "radius_m = 200.0", "radius_m = -200.0");
    let length_zero = scen("scen-length-zero.toml", "length_m = 40.0", "length_m = 0.0");
    let length_nan = scen("scen-length-nan.toml", "length_m = 40.0", "length_m = nan");
    let kind = scen("scen-kind.toml", "kind = \"straight\"", "kind = \"loop\"");
    let turn = scen("scen-turn.toml", "turn = \"left\"", "turn = \"up\"");
    let unknown_field = scen("scen-unknown.toml", "[speed]\n", "[speed]\nwarp = 9\n");
    let speed_neg = scen("scen-speed-neg.toml", "initial_kmh = 60.0", "initial_kmh = -60.0");
    let no_segments =
        put(dir, "scen-empty-route.toml", &S_CURVE[..S_CURVE.find("[[route.segments]]").unwrap()]);
    let scn = |file: &'static str| -> Vec<&'static str> {
        vec!["simulate", "--quiet", "--scenario", file]
    };
    cases.extend([
        case("scen-missing", 2, "nowhere.toml", &scn("nowhere.toml")),
        case("scen-dir", 2, "a directory", &scn("adir")),
        case("scen-fifo", 2, "not a regular file", &scn("fifo")),
        case("scen-garbage", 2, "not UTF-8", &scn("garbage.bin")),
        case("scen-vehicle-file", 2, "vehicle.toml", &scn("vehicle.toml")),
        case("scen-no-transition", 2, "segment", &scn(no_transition)),
        case("scen-radius-neg", 2, "radius_m", &scn(radius_neg)),
        case("scen-length-zero", 2, "length_m", &scn(length_zero)),
        case("scen-length-nan", 2, "length_m", &scn(length_nan)),
        case("scen-kind", 2, "loop", &scn(kind)),
        case("scen-turn", 2, "up", &scn(turn)),
        case("scen-unknown-field", 2, "warp", &scn(unknown_field)),
        case("scen-speed-neg", 2, "initial_kmh", &scn(speed_neg)),
        case("scen-empty-route", 2, "scen-empty-route.toml", &scn(no_segments)),
        case(
            "scen-speed-flag",
            2,
            "--speed-kmh",
            &["simulate", "--scenario", radius_neg, "--speed-kmh", "50"],
        ),
    ]);
    // A mass far too large for its springs: the tyres bottom out.
    let heavy = v("mass-heavy.toml", "car_body", "mass_kg", "1e9");
    cases.push(case("veh-mass-heavy", 2, heavy, &sim(&["--vehicle", heavy])));
    cases
}

#[test]
fn hostile_vehicle_simulate_modes_tyre() {
    let dir = corpus_dir("hostile-vehicle");
    let cases = vehicle_cases(&dir);
    run_table(&dir, &cases);
}

/// The track, sperling, anneal, sensitivity, compare-sa-ga cases.
fn numeric_cases(dir: &Path) -> Vec<Case> {
    let psd_bad = put(dir, "psd-bad.toml", "[spectrum\nkind = 'german'\n");
    let psd_rail = put(dir, "psd-rail.toml", "[rails.middle]\nkind = \"german\"\n");
    let psd_kind = put(dir, "psd-kind.toml", "[spectrum]\nkind = \"pink\"\n");
    let psd_table = put(dir, "psd-table.toml", "[spectrum]\nkind = \"table\"\npath = \"adir\"\n");
    let csv_ok = put(dir, "acc.csv", &{
        let mut t = String::from("time_s,a\n");
        for i in 0..2000 {
            t.push_str(&format!("{},{}\n", f64::from(i) / 200.0, (f64::from(i) * 0.3).sin()));
        }
        t
    });
    let csv_text = put(dir, "acc-text.csv", "time_s,a\n0,x\n0.005,1\n");
    let csv_empty = put(dir, "acc-empty.csv", "");
    let csv_ragged = put(dir, "acc-ragged.csv", "time_s,a,b\n0,1\n0.005,1,2\n");
    let csv_nan = put(dir, "acc-nan.csv", "time_s,a\n0,nan\n0.005,1\n");
    let track = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = vec!["track", "--out", "o-track"];
        a.extend_from_slice(extra);
        a
    };
    let sp = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = vec!["sperling", "--input", csv_ok, "--rate-hz", "200"];
        a.extend_from_slice(extra);
        a
    };
    let an = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = vec!["anneal", "--function", "rastrigin"];
        a.extend_from_slice(extra);
        a
    };
    let se = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = vec!["sensitivity", "--out", "o-sens"];
        a.extend_from_slice(extra);
        a
    };
    vec![
        // Track.
        case(
            "track-long",
            2,
            "--max-memory-gib",
            &track(&["--length-m", "1e7", "--spacing-m", "1e-3"]),
        ),
        case("track-1e12", 2, "--max-memory-gib", &track(&["--length-m", "1e12"])),
        case("track-length-neg", 2, "length", &track(&["--length-m", "-5"])),
        case("track-length-zero", 2, "length", &track(&["--length-m", "0"])),
        case("track-length-nan", 2, "length", &track(&["--length-m", "nan"])),
        case("track-length-inf", 2, "length", &track(&["--length-m", "inf"])),
        case("track-spacing-zero", 2, "spacing", &track(&["--spacing-m", "0"])),
        case("track-spacing-neg", 2, "spacing", &track(&["--spacing-m", "-0.05"])),
        case("track-spacing-tiny", 2, "--max-memory-gib", &track(&["--spacing-m", "1e-12"])),
        case("track-band", 2, "--lambda-min-m", &track(&["--lambda-min-m", "100"])),
        case("track-band-nan", 2, "--lambda-min-m", &track(&["--lambda-min-m", "nan"])),
        case(
            "track-harmonics-huge",
            2,
            "--max-work",
            &track(&["--method", "harmonic", "--n-harmonics", "1000000000"]),
        ),
        case(
            "track-harmonics-zero",
            2,
            "harmonic",
            &track(&["--method", "harmonic", "--n-harmonics", "0"]),
        ),
        case("track-method", 2, "--method", &track(&["--method", "wavelet"])),
        case("track-spectrum", 2, "--spectrum", &track(&["--spectrum", "fra9"])),
        case("track-psd-missing", 2, "nowhere.toml", &track(&["--psd", "nowhere.toml"])),
        case("track-psd-dir", 2, "a directory", &track(&["--psd", "adir"])),
        case("track-psd-dev-zero", 2, "not a regular file", &track(&["--psd", "/dev/zero"])),
        case("track-psd-bad", 2, "psd-bad.toml", &track(&["--psd", psd_bad])),
        case("track-psd-rail", 2, "middle", &track(&["--psd", psd_rail])),
        case("track-psd-kind", 2, "pink", &track(&["--psd", psd_kind])),
        case("track-psd-table-dir", 2, "a directory", &track(&["--psd", psd_table])),
        case("track-out-file", 2, "not a directory", &["track", "--out", "file.txt"]),
        // Sperling.
        case("sp-rate-neg", 2, "--rate-hz", &["sperling", "--input", csv_ok, "--rate-hz", "-200"]),
        case("sp-rate-zero", 2, "--rate-hz", &["sperling", "--input", csv_ok, "--rate-hz", "0"]),
        case("sp-rate-nan", 2, "--rate-hz", &["sperling", "--input", csv_ok, "--rate-hz", "nan"]),
        case("sp-rate-inf", 2, "--rate-hz", &["sperling", "--input", csv_ok, "--rate-hz", "inf"]),
        case("sp-rate-text", 2, "--rate-hz", &["sperling", "--input", csv_ok, "--rate-hz", "fast"]),
        case("sp-rate-missing", 2, "--rate-hz", &["sperling", "--input", csv_ok]),
        case("sp-segment-neg", 2, "--segment-s", &sp(&["--segment-s", "-1"])),
        case("sp-segment-zero", 2, "--segment-s", &sp(&["--segment-s", "0"])),
        case("sp-segment-long", 2, "segment", &sp(&["--segment-s", "1e6"])),
        case("sp-column", 2, "nope", &sp(&["--column", "nope"])),
        case("sp-window", 2, "--window", &sp(&["--window", "kaiser"])),
        case("sp-direction", 2, "--direction", &sp(&["--direction", "up"])),
        case(
            "sp-missing",
            2,
            "nowhere.csv",
            &["sperling", "--input", "nowhere.csv", "--rate-hz", "200"],
        ),
        case("sp-dir", 2, "a directory", &["sperling", "--input", "adir", "--rate-hz", "200"]),
        case(
            "sp-fifo",
            2,
            "not a regular file",
            &["sperling", "--input", "fifo", "--rate-hz", "200"],
        ),
        case(
            "sp-dev-zero",
            2,
            "not a regular file",
            &["sperling", "--input", "/dev/zero", "--rate-hz", "200"],
        ),
        case("sp-empty", 2, csv_empty, &["sperling", "--input", csv_empty, "--rate-hz", "200"]),
        case("sp-text", 2, csv_text, &["sperling", "--input", csv_text, "--rate-hz", "200"]),
        case("sp-ragged", 2, csv_ragged, &["sperling", "--input", csv_ragged, "--rate-hz", "200"]),
        case("sp-nan", 2, "a", &["sperling", "--input", csv_nan, "--rate-hz", "200"]),
        case(
            "sp-garbage",
            2,
            "not UTF-8",
            &["sperling", "--input", "garbage.bin", "--rate-hz", "200"],
        ),
        case("sp-ok", 0, "sperling", &sp(&[])),
        // Anneal.
        case("anneal-dim-huge", 2, "--max-memory-gib", &an(&["--dim", "100000000"])),
        case("anneal-dim-zero", 2, "dim", &an(&["--dim", "0"])),
        case("anneal-dim-neg", 2, "--dim", &an(&["--dim", "-3"])),
        case("anneal-budget-huge", 2, "--max-work", &an(&["--budget", "1000000000000000000"])),
        case("anneal-budget-neg", 2, "--budget", &an(&["--budget", "-1"])),
        case("anneal-starts-zero", 2, "n_starts", &an(&["--starts", "0"])),
        case(
            "anneal-starts-huge",
            2,
            "--max-memory-gib",
            &an(&["--starts", "100000000", "--dim", "10"]),
        ),
        case("anneal-threads-zero", 2, "--threads", &an(&["--threads", "0"])),
        case("anneal-threads-huge", 2, "must be 1 ..=", &an(&["--threads", "100000"])),
        case("anneal-threads-text", 2, "--threads", &an(&["--threads", "many"])),
        case("anneal-sa-starts", 2, "--starts", &an(&["--algorithm", "sa", "--starts", "3"])),
        case("anneal-function", 2, "banana", &["anneal", "--function", "banana"]),
        case("anneal-preset", 2, "--preset", &an(&["--preset", "turbo"])),
        case("anneal-algorithm", 2, "--algorithm", &an(&["--algorithm", "pso"])),
        case("anneal-seed", 2, "--seed", &an(&["--seed", "-1"])),
        case("anneal-ok", 0, "best_value", &an(&["--dim", "2", "--budget", "200"])),
        // Sensitivity (generic).
        case("sens-resamples-huge", 2, "--max-memory-gib", &se(&["--resamples", "1000000000"])),
        case("sens-samples-huge", 2, "--max-memory-gib", &se(&["--samples", "1000000000"])),
        case("sens-samples-zero", 2, "--samples", &se(&["--samples", "0"])),
        case("sens-samples-one", 2, "--samples", &se(&["--samples", "1"])),
        case("sens-conf-two", 2, "confidence", &se(&["--samples", "64", "--conf-level", "2"])),
        case("sens-conf-nan", 2, "confidence", &se(&["--samples", "64", "--conf-level", "nan"])),
        case("sens-g-nan", 2, "--g-coeffs", &se(&["--function", "sobol-g", "--g-coeffs", "nan,1"])),
        case("sens-g-neg", 2, "-1", &se(&["--function", "sobol-g", "--g-coeffs", "0,-1"])),
        case("sens-g-text", 2, "--g-coeffs", &se(&["--function", "sobol-g", "--g-coeffs", "a,b"])),
        case("sens-top-k-zero", 2, "--top-k", &se(&["--samples", "64", "--top-k", "0"])),
        case("sens-top-k-big", 2, "--top-k", &se(&["--samples", "64", "--top-k", "99"])),
        case("sens-threads-huge", 2, "must be 1 ..=", &se(&["--threads", "100000"])),
        case("sens-function", 2, "--function", &se(&["--function", "rosenbrock"])),
        case(
            "sens-out-file",
            2,
            "not a directory",
            &["sensitivity", "--samples", "64", "--out", "file.txt"],
        ),
        case(
            "sens-vehicle-config-missing",
            2,
            "nowhere.toml",
            &["sensitivity", "--vehicle", "--config", "nowhere.toml"],
        ),
        case(
            "sens-vehicle-config-dir",
            2,
            "a directory",
            &["sensitivity", "--vehicle", "--config", "adir"],
        ),
        case(
            "sens-vehicle-samples",
            2,
            "--samples",
            &["sensitivity", "--vehicle", "--samples", "1"],
        ),
        case("sens-vehicle-top-k", 2, "--top-k", &["sensitivity", "--vehicle", "--top-k", "0"]),
        case(
            "sens-vehicle-resamples",
            2,
            "--resamples",
            &["sensitivity", "--vehicle", "--resamples", "5"],
        ),
        case(
            "sens-vehicle-samples-huge",
            2,
            "--max-memory-gib",
            &["sensitivity", "--vehicle", "--samples", "100000000", "--out", "o-sv"],
        ),
        // compare-sa-ga.
        case("compare-seeds-zero", 2, "--seeds", &["compare-sa-ga", "--seeds", "0"]),
        case("compare-seeds-huge", 2, "--max-memory-gib", &["compare-sa-ga", "--seeds", "1000000"]),
        case("compare-targets-nan", 2, "--targets", &["compare-sa-ga", "--targets", "nan"]),
        case("compare-targets-text", 2, "--targets", &["compare-sa-ga", "--targets", "low"]),
        case(
            "compare-out-file",
            2,
            "not a directory",
            &["compare-sa-ga", "--seeds", "1", "--out", "file.txt", "--max-work", "1e12"],
        ),
    ]
}

#[test]
fn hostile_track_sperling_anneal_sensitivity() {
    let dir = corpus_dir("hostile-numeric");
    let cases = numeric_cases(&dir);
    run_table(&dir, &cases);
}

/// The optimise, evaluate, calibrate and report cases.
fn study_cases(dir: &Path) -> Vec<Case> {
    let cfg = |name: &'static str, text: &str| put(dir, name, text);
    let dur_huge = cfg("c-dur-huge.toml", "[simulation]\nduration_s = 1e9\n");
    let dur_neg = cfg("c-dur-neg.toml", "[simulation]\nduration_s = -1.0\n");
    let dur_nan = cfg("c-dur-nan.toml", "[simulation]\nduration_s = nan\n");
    let transient = cfg("c-transient.toml", "[simulation]\ntransient_s = 50.0\n");
    let speed_huge = cfg("c-speed.toml", "[simulation]\nspeed_kmh = 1e6\n");
    let samples_huge =
        cfg("c-samples.toml", "[selection]\nmethod = \"sobol\"\nsamples = 1000000000\n");
    let samples_zero = cfg("c-samples0.toml", "[selection]\nmethod = \"sobol\"\nsamples = 0\n");
    let top_k = cfg("c-topk.toml", "[selection]\nmethod = \"sobol\"\ntop_k = 0\n");
    let starts = cfg("c-starts.toml", "[annealing]\nalgorithm = \"mssa\"\nn_starts = 0\n");
    let cooling =
        cfg("c-cooling.toml", "[annealing]\nalgorithm = \"mssa\"\ncooling_factor = 1.5\n");
    let cooling_nan =
        cfg("c-cooling-nan.toml", "[annealing]\nalgorithm = \"mssa\"\ncooling_factor = nan\n");
    let trials = cfg("c-trials.toml", "[annealing]\nalgorithm = \"mssa\"\ntrials_per_level = 0\n");
    let trials_huge = cfg(
        "c-trials-huge.toml",
        "[annealing]\nalgorithm = \"mssa\"\ntrials_per_level = 4000000000\nmax_evaluations = 0\n",
    );
    let weights_neg = cfg("c-weights.toml", "[objective]\nweights = [-1.0, 1.0, 1.0, 1.0]\n");
    let weights_zero = cfg("c-weights0.toml", "[objective]\nweights = [0.0, 0.0, 0.0, 0.0]\n");
    let weights_len = cfg("c-weights3.toml", "[objective]\nweights = [1.0, 1.0, 1.0]\n");
    let unknown = cfg("c-unknown.toml", "[annealing]\nwarp = 9\n");
    let batch_zero = cfg("c-batch0.toml", "[annealing]\nbatch_size = 0\n");
    let budget_zero = cfg("c-budget0.toml", "[annealing]\nmax_evaluations = 0\n");
    let budget_huge = cfg("c-budget-huge.toml", "[annealing]\nmax_evaluations = 1000000000000\n");
    let algorithm = cfg("c-algorithm.toml", "[annealing]\nalgorithm = \"pso\"\n");
    let preset = cfg("c-preset.toml", "preset = \"ludicrous\"\n");
    let param = cfg(
        "c-param.toml",
        "[selection]\nmethod = \"given\"\nparameters = [\"front.flux.capacitor\"]\n",
    );
    let bounds =
        cfg("c-bounds.toml", "[selection.bounds]\n\"front.air_spring.cz\" = [0.5, -0.5]\n");
    let bounds_nan =
        cfg("c-bounds-nan.toml", "[selection.bounds]\n\"front.air_spring.cz\" = [nan, 0.5]\n");
    let vehicle_dir = cfg("c-vehicle-dir.toml", "[vehicle]\ndescription = \"adir\"\n");
    let vehicle_zero = cfg("c-vehicle-zero.toml", "[vehicle]\ndescription = \"/dev/zero\"\n");
    let catalogue_fifo = cfg("c-cat-fifo.toml", "[vehicle]\ncatalogue = \"fifo\"\n");
    let seeds_empty_ok =
        cfg("c-seeds.toml", "[simulation]\ntrack_seeds = [1, 2, 3]\nduration_s = 7.0\n");
    let deflection =
        cfg("c-deflection.toml", "[constraints.max_static_deflection_m]\ndriving = 1e-9\n");
    let type_err = cfg("c-type.toml", "seed = \"three\"\n");
    let scenario = |route: &str, extra: &str| {
        format!(
            "[[objective.scenarios]]\nname = \"curve\"\nweight = 1.0\nroute = \"{route}\"\n{extra}"
        )
    };
    let route_missing = cfg("c-route-missing.toml", &scenario("no-such-route.toml", ""));
    let route_bad = cfg("c-route-bad.toml", &scenario("vehicle.toml", ""));
    let route_long = cfg("c-route-long.toml", &scenario("s_curve", "duration_s = 600.0\n"));
    let route_fast = cfg("c-route-fast.toml", &scenario("s_curve", "speed_kmh = 400.0\n"));
    let jsonl_bad = put(dir, "x-bad.jsonl", "{\"front.air_spring.cz\": \n");
    let jsonl_range = put(dir, "x-range.jsonl", "{\"front.air_spring.cz\": 7.0}\n");
    let jsonl_name = put(dir, "x-name.jsonl", "{\"front.flux.capacitor\": 0.1}\n");
    let jsonl_nan = put(dir, "x-nan.jsonl", "{\"front.air_spring.cz\": \"nan\"}\n");
    let meas_bad =
        put(dir, "m-bad.csv", "speed_kmh,sensor,direction,sperling\n60,nowhere,sideways,x\n");
    let meas_fast = put(
        dir,
        "m-fast.csv",
        "speed_kmh,direction,sensor_point,sperling\n1e6,lateral,front,2.0\n",
    );
    let op = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = vec!["optimise", "--quiet", "--out", "o-opt"];
        a.extend_from_slice(extra);
        a
    };
    std::fs::create_dir_all(dir.join("no-checkpoint")).unwrap();
    std::fs::create_dir_all(dir.join("cp-itself")).unwrap();
    std::fs::write(dir.join("cp-itself/meta.json"), "{}").unwrap();
    std::fs::create_dir_all(dir.join("empty-out")).unwrap();
    vec![
        // Optimise: configuration files.
        case("opt-config-missing", 2, "nowhere.toml", &op(&["--config", "nowhere.toml"])),
        case("opt-config-dir", 2, "a directory", &op(&["--config", "adir"])),
        case("opt-config-dev-zero", 2, "not a regular file", &op(&["--config", "/dev/zero"])),
        case("opt-config-fifo", 2, "not a regular file", &op(&["--config", "fifo"])),
        case("opt-config-garbage", 2, "not UTF-8", &op(&["--config", "garbage.bin"])),
        case(
            "opt-config-big",
            2,
            "--max-input-mib",
            &op(&["--config", "big.toml", "--max-input-mib", "0.5"]),
        ),
        case("opt-duration-huge", 2, "--max-memory-gib", &op(&["--config", dur_huge])),
        case("opt-duration-neg", 2, "simulation.duration_s", &op(&["--config", dur_neg])),
        case("opt-duration-nan", 2, "simulation.duration_s", &op(&["--config", dur_nan])),
        case("opt-transient", 2, "simulation.transient_s", &op(&["--config", transient])),
        case("opt-speed-huge", 2, "--max-memory-gib", &op(&["--config", speed_huge])),
        case("opt-samples-huge", 2, "--max-memory-gib", &op(&["--config", samples_huge])),
        case("opt-samples-zero", 2, "selection.samples", &op(&["--config", samples_zero])),
        case("opt-top-k-zero", 2, "selection.top_k", &op(&["--config", top_k])),
        case("opt-starts-zero", 2, "annealing.n_starts", &op(&["--config", starts])),
        case("opt-cooling", 2, "annealing.cooling_factor", &op(&["--config", cooling])),
        case("opt-cooling-nan", 2, "annealing.cooling_factor", &op(&["--config", cooling_nan])),
        case("opt-trials-zero", 2, "annealing.trials_per_level", &op(&["--config", trials])),
        case("opt-trials-huge", 2, "--max-memory-gib", &op(&["--config", trials_huge])),
        case("opt-batch-zero", 2, "annealing.batch_size", &op(&["--config", batch_zero])),
        case("opt-budget-zero", 2, "annealing.max_evaluations", &op(&["--config", budget_zero])),
        case("opt-budget-huge", 2, "--max-memory-gib", &op(&["--config", budget_huge])),
        case("opt-algorithm", 2, "pso", &op(&["--config", algorithm])),
        case("opt-weights-neg", 2, "objective.weights", &op(&["--config", weights_neg])),
        case("opt-weights-zero", 2, "objective.weights", &op(&["--config", weights_zero])),
        case("opt-weights-len", 2, "weights", &op(&["--config", weights_len])),
        case("opt-unknown-field", 2, "warp", &op(&["--config", unknown])),
        case("opt-preset-file", 2, "ludicrous", &op(&["--config", preset])),
        case("opt-param", 2, "front.flux.capacitor", &op(&["--config", param])),
        case("opt-bounds", 2, "selection.bounds", &op(&["--config", bounds])),
        case("opt-bounds-nan", 2, "selection.bounds", &op(&["--config", bounds_nan])),
        case("opt-vehicle-dir", 2, "a directory", &op(&["--config", vehicle_dir])),
        case("opt-vehicle-dev-zero", 2, "not a regular file", &op(&["--config", vehicle_zero])),
        case("opt-catalogue-fifo", 2, "not a regular file", &op(&["--config", catalogue_fifo])),
        case("opt-deflection", 2, "max_static_deflection_m", &op(&["--config", deflection])),
        case("opt-type", 2, "line 1", &op(&["--config", type_err])),
        case(
            "opt-route-missing",
            2,
            "objective.scenarios[0].route",
            &op(&["--config", route_missing]),
        ),
        case(
            "opt-route-not-scenario",
            2,
            "objective.scenarios[0].route",
            &op(&["--config", route_bad]),
        ),
        case(
            "opt-route-too-long",
            2,
            "objective.scenarios[0].duration_s",
            &op(&["--config", route_long]),
        ),
        case(
            "opt-route-too-fast",
            2,
            "objective.scenarios[0].speed_kmh",
            &op(&["--config", route_fast]),
        ),
        case(
            "opt-work-limit",
            2,
            "--max-work",
            &op(&["--config", seeds_empty_ok, "--max-work", "1000"]),
        ),
        case("opt-memory-limit", 2, "--max-memory-gib", &op(&["--max-memory-gib", "0.001"])),
        // Optimise: flags.
        case("opt-preset", 2, "--preset", &op(&["--preset", "ludicrous"])),
        case("opt-threads-zero", 2, "--threads", &op(&["--threads", "0"])),
        case("opt-threads-huge", 2, "must be 1 ..=", &op(&["--threads", "100000"])),
        case("opt-seed-neg", 2, "--seed", &op(&["--seed", "-4"])),
        case("opt-stop-neg", 2, "--stop-after-levels", &op(&["--stop-after-levels", "-1"])),
        case("opt-out-file", 2, "not a directory", &["optimise", "--quiet", "--out", "file.txt"]),
        case(
            "opt-resume-config",
            2,
            "--config",
            &["optimise", "--resume", "no-checkpoint", "--config", "x.toml"],
        ),
        case("opt-resume-missing", 2, "not a directory", &["optimise", "--resume", "nowhere"]),
        case("opt-resume-file", 2, "not a directory", &["optimise", "--resume", "file.txt"]),
        case("opt-resume-empty", 2, "no checkpoint", &["optimise", "--resume", "no-checkpoint"]),
        case("opt-resume-itself", 2, "give its parent", &["optimise", "--resume", "cp-itself"]),
        // Evaluate.
        case("eval-input-missing", 2, "nowhere.jsonl", &["evaluate", "--input", "nowhere.jsonl"]),
        case("eval-input-dir", 2, "a directory", &["evaluate", "--input", "adir"]),
        case("eval-input-dev-zero", 2, "not a regular file", &["evaluate", "--input", "/dev/zero"]),
        case("eval-input-fifo", 2, "not a regular file", &["evaluate", "--input", "fifo"]),
        case("eval-input-bad", 2, jsonl_bad, &["evaluate", "--input", jsonl_bad]),
        case("eval-input-range", 2, "front.air_spring.cz", &["evaluate", "--input", jsonl_range]),
        case("eval-input-name", 2, "front.flux.capacitor", &["evaluate", "--input", jsonl_name]),
        case("eval-input-nan", 2, "front.air_spring.cz", &["evaluate", "--input", jsonl_nan]),
        case("eval-format", 2, "--format", &["evaluate", "--input", jsonl_bad, "--format", "xml"]),
        case(
            "eval-config",
            2,
            "simulation.duration_s",
            &["evaluate", "--input", jsonl_range, "--config", dur_neg],
        ),
        case("eval-threads", 2, "must be 1 ..=", &["evaluate", "--threads", "100000"]),
        case(
            "eval-too-big",
            2,
            "--max-input-mib",
            &["evaluate", "--input", "big.toml", "--format", "jsonl", "--max-input-mib", "1"],
        ),
        // Calibrate.
        case("cal-missing", 2, "nowhere.csv", &["calibrate", "--measurements", "nowhere.csv"]),
        case("cal-dir", 2, "a directory", &["calibrate", "--measurements", "adir"]),
        case(
            "cal-dev-zero",
            2,
            "not a regular file",
            &["calibrate", "--measurements", "/dev/zero"],
        ),
        case("cal-empty", 2, "empty.toml", &["calibrate", "--measurements", "empty.toml"]),
        case("cal-bad", 2, meas_bad, &["calibrate", "--measurements", meas_bad]),
        case("cal-fast", 2, "--max-memory-gib", &["calibrate", "--measurements", meas_fast]),
        case(
            "cal-duration-neg",
            2,
            "--duration-s",
            &["calibrate", "--measurements", meas_bad, "--duration-s", "-1"],
        ),
        case(
            "cal-duration-nan",
            2,
            "--duration-s",
            &["calibrate", "--measurements", meas_bad, "--duration-s", "nan"],
        ),
        case(
            "cal-duration-huge",
            2,
            "--max-memory-gib",
            &["calibrate", "--write-synthetic", "s.csv", "--duration-s", "1e9"],
        ),
        case(
            "cal-speeds-huge",
            2,
            "--max-memory-gib",
            &["calibrate", "--write-synthetic", "s.csv", "--speeds", "1e6"],
        ),
        case(
            "cal-params",
            2,
            "front.flux.capacitor",
            &["calibrate", "--measurements", MEASUREMENTS, "--params", "front.flux.capacitor"],
        ),
        case(
            "cal-catalogue-dir",
            2,
            "a directory",
            &["calibrate", "--measurements", meas_bad, "--catalogue", "adir"],
        ),
        case(
            "cal-threads",
            2,
            "--threads",
            &["calibrate", "--measurements", meas_bad, "--threads", "0"],
        ),
        case(
            "cal-budget-work",
            2,
            "--max-work",
            &["calibrate", "--measurements", MEASUREMENTS, "--budget", "100000000"],
        ),
        // Report.
        case("report-missing", 2, "not a directory", &["report", "nowhere"]),
        case("report-file", 2, "not a directory", &["report", "file.txt"]),
        case("report-empty", 2, "empty-out", &["report", "empty-out"]),
    ]
}

#[test]
fn hostile_optimise_evaluate_calibrate_report() {
    let dir = corpus_dir("hostile-study");
    let cases = study_cases(&dir);
    run_table(&dir, &cases);
}

#[test]
fn the_corpus_has_at_least_150_cases() {
    let dir = scratch("hostile-count");
    let n = vehicle_cases(&dir).len() + numeric_cases(&dir).len() + study_cases(&dir).len();
    assert!(n >= 150, "{n} cases");
}

/// A second run into an output directory that a first run holds is refused at once.
#[test]
fn a_locked_output_directory_is_refused() {
    let dir = corpus_dir("hostile-lock");
    let out = dir.join("busy");
    std::fs::create_dir_all(&out).unwrap();
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(out.join(".lock"))
        .unwrap();
    lock.try_lock().expect("taking the lock as the 'first run'");
    for args in [
        vec!["simulate", "--out", "busy", "--quiet"],
        vec!["modes", "--out", "busy"],
        vec!["track", "--out", "busy"],
        vec!["tyre", "--out", "busy"],
        vec!["optimise", "--out", "busy", "--quiet"],
        vec!["report", "busy"],
    ] {
        let args: Vec<String> = args.into_iter().map(str::to_owned).collect();
        let ran = run(&dir, &args);
        assert_clean(&ran, &args.join(" "));
        assert_eq!(ran.code, Some(2), "{args:?}:\n{}", ran.stderr);
        assert!(ran.stderr.contains("another run is writing there"), "{args:?}:\n{}", ran.stderr);
    }
    drop(lock);
}

/// splitmix64 (Steele, Lea & Flood 2014, rand_xoshiro's): a reproducible stream for the
/// mutations.
struct SplitMix(rand_xoshiro::SplitMix64);

impl SplitMix {
    fn new(seed: u64) -> Self {
        use rand_xoshiro::rand_core::SeedableRng;
        SplitMix(rand_xoshiro::SplitMix64::from_seed(seed.to_le_bytes()))
    }

    fn below(&mut self, n: usize) -> usize {
        (rand_xoshiro::rand_core::Rng::next_u64(&mut self.0) % n as u64) as usize
    }
}

/// Replacement values a mutation writes in place of a number.
const HOSTILE_VALUES: [&str; 14] = [
    "0",
    "-1",
    "0.0",
    "-0.0",
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "\"text\"",
    "[1, 2]",
    "18446744073709551616",
    "{ a = 1 }",
];

/// One random mutation of a TOML text: a value replaced by a hostile one or scaled by a large
/// factor, a line deleted or duplicated, or the text cut short.
fn mutate(text: &str, rng: &mut SplitMix) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let assignments: Vec<usize> = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.contains('=') && !l.trim_start().starts_with('#'))
        .map(|(i, _)| i)
        .collect();
    match rng.below(6) {
        0 | 1 if !assignments.is_empty() => {
            let idx = assignments[rng.below(assignments.len())];
            let key = lines[idx].split('=').next().unwrap_or("").to_owned();
            let value = HOSTILE_VALUES[rng.below(HOSTILE_VALUES.len())];
            lines[idx] = format!("{key}= {value}");
        }
        2 if !assignments.is_empty() => {
            let idx = assignments[rng.below(assignments.len())];
            let (key, rest) = lines[idx].split_once('=').unwrap();
            let value = rest.split('#').next().unwrap_or("").trim();
            if let Ok(v) = value.parse::<f64>() {
                let factor = [1e3, 1e-3, 1e6, -1.0, 1e12][rng.below(5)];
                lines[idx] = format!("{key}= {:e}", v * factor);
            }
        }
        3 if !lines.is_empty() => {
            let idx = rng.below(lines.len());
            lines.remove(idx);
        }
        4 if !lines.is_empty() => {
            let idx = rng.below(lines.len());
            let line = lines[idx].clone();
            lines.insert(idx, line);
        }
        _ => {
            let joined = lines.join("\n");
            let mut cut = rng.below(joined.len().max(1));
            while !joined.is_char_boundary(cut) {
                cut -= 1;
            }
            return joined[..cut].to_owned();
        }
    }
    lines.join("\n") + "\n"
}

/// Property: a randomly mutated vehicle file makes `modes` (a real model build, equilibrium
/// and modal analysis) and `simulate` (up to its up-front estimate, `--max-work 1`) succeed or
/// refuse with exit code 2 naming the file — never panic, hang or fail otherwise.
#[test]
fn mutated_vehicle_files_never_panic_or_hang() {
    let dir = corpus_dir("hostile-mutate-vehicle");
    let mut rng = SplitMix::new(0x5eed_0001);
    let mut codes = [0usize; 3];
    for trial in 0..48 {
        let mut text = VEHICLE.to_owned();
        for _ in 0..=rng.below(3) {
            text = mutate(&text, &mut rng);
        }
        let name = format!("mut-{trial:03}.toml");
        std::fs::write(dir.join(&name), &text).unwrap();
        for command in ["modes", "simulate"] {
            let mut args = vec![command.to_owned(), "--vehicle".to_owned(), name.clone()];
            args.extend(["--out".to_owned(), format!("o-{trial}")]);
            if command == "simulate" {
                args.extend(["--max-work".to_owned(), "1".to_owned(), "--quiet".to_owned()]);
            }
            let ran = run(&dir, &args);
            assert_clean(&ran, &format!("{command} {name}"));
            match ran.code {
                Some(0) => codes[0] += 1,
                Some(2) => {
                    codes[2] += 1;
                    assert!(
                        ran.stderr.contains(&name) || ran.stderr.contains("--max-"),
                        "{command} {name}: the message does not name the file:\n{}",
                        ran.stderr
                    );
                }
                other => panic!(
                    "{command} {name}: exit {other:?}, expected 0 or 2:\n{}\n--- file ---\n{text}",
                    ran.stderr
                ),
            }
        }
    }
    // Both outcomes occur: the mutations are neither all harmless nor all fatal.
    assert!(codes[0] > 0 && codes[2] > 0, "outcomes {codes:?}");
}

/// A valid optimise configuration to mutate (every table present).
const CONFIG: &str = r#"seed = 3
preset = "quick"
[simulation]
duration_s = 7.0
transient_s = 2.0
speed_kmh = 60.0
track_seeds = [1, 2]
[objective]
weights = [0.4, 0.3, 0.1, 0.2]
sensor_aggregation = "maximum"
[selection]
method = "sobol"
samples = 16
top_k = 3
resamples = 50
conf_level = 0.95
[selection.bounds]
"front.air_spring.cz" = [-0.3, 0.3]
[annealing]
algorithm = "efficient"
batch_size = 2
max_evaluations = 40
n_starts = 2
probe_trials = 1
trials_per_level = 3
cooling_factor = 0.5
final_temperature = { ratio = 0.1 }
[constraints.max_static_deflection_m]
driving = 0.05
"#;

/// Property: a randomly mutated configuration is parsed, validated and estimated (refused at
/// `--max-work 1` when valid) with exit code 2 naming the file or the limit — never a panic, a
/// hang or another code. Nothing is simulated except the baselines of static deflection.
#[test]
fn mutated_configs_never_panic_or_hang() {
    let dir = corpus_dir("hostile-mutate-config");
    let mut rng = SplitMix::new(0x5eed_0002);
    let mut by_limit = 0;
    for trial in 0..60 {
        let mut text = CONFIG.to_owned();
        for _ in 0..=rng.below(3) {
            text = mutate(&text, &mut rng);
        }
        let name = format!("cfg-{trial:03}.toml");
        std::fs::write(dir.join(&name), &text).unwrap();
        let args: Vec<String> =
            ["optimise", "--config", &name, "--max-work", "1", "--quiet", "--out", "o-cfg"]
                .iter()
                .map(|s| (*s).to_owned())
                .collect();
        let ran = run(&dir, &args);
        assert_clean(&ran, &name);
        assert_eq!(ran.code, Some(2), "{name}:\n{}\n--- file ---\n{text}", ran.stderr);
        if ran.stderr.contains("--max-work") {
            by_limit += 1;
        } else {
            assert!(
                ran.stderr.contains(&name),
                "{name}: the message does not name the file:\n{}",
                ran.stderr
            );
        }
    }
    assert!(by_limit > 0, "no mutated configuration stayed valid");
}
