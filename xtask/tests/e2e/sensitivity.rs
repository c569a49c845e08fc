//! `sensitivity --vehicle` end to end on a tiny design: the indices it reports are the ones the
//! optimise pipeline's Sobol step computes for the same configuration (it is that step), its
//! `selection.toml` is the top-k by total effect and feeds `optimise --config`, and the same
//! seed gives the same files on one and two threads.

use crate::support::{expect_success, read, scratch, xtask};

/// 7 s runs (one 5 s Sperling window after the 2 s transient), N = 2: 2·36 + 1 runs.
const TINY: &str = "preset = \"quick_paper\"\nseed = 5\n[simulation]\nduration_s = 7.0\ntransient_s = 2.0\n\
                    [selection]\nsamples = 2\ntop_k = 3\n";

/// `name → ST` of an `indices.csv`, in file order.
fn total_effects(text: &str) -> Vec<(String, f64)> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("name,S1,S1_conf,ST,ST_conf"));
    lines
        .map(|line| {
            let cols: Vec<&str> = line.split(',').collect();
            assert_eq!(cols.len(), 5, "{line}");
            (cols[0].to_owned(), cols[3].parse().expect("ST is a number"))
        })
        .collect()
}

#[test]
fn vehicle_sensitivity_is_the_optimise_sobol_step_and_feeds_optimise() {
    let dir = scratch("sensitivity-vehicle");
    std::fs::write(dir.join("tiny.toml"), TINY).unwrap();
    let run = |threads: &str, out: &str| {
        let args = [
            "sensitivity",
            "--vehicle",
            "--config",
            "tiny.toml",
            "--threads",
            threads,
            "--out",
            out,
            "--quiet",
        ];
        expect_success(&xtask(&dir, &args), "sensitivity --vehicle")
    };
    let stdout = run("2", "s2");
    assert!(stdout.contains("34 parameters, N = 2, 73 runs"), "{stdout}");
    run("1", "s1");
    let page = read(&dir.join("s2/report.html"));
    assert!(page.contains("<h2>Sobol ranking</h2>") && page.contains("total_effect.svg"));
    for file in ["indices.csv", "indices_g1_sperling.csv", "summary.json", "selection.toml"] {
        assert_eq!(read(&dir.join("s1").join(file)), read(&dir.join("s2").join(file)), "{file}");
    }
    assert!(dir.join("s2/total_effect.svg").is_file());
    let evaluations = read(&dir.join("s2/evaluations.csv"));
    assert_eq!(evaluations.lines().count(), 1 + 73, "header, baseline and 72 Sobol runs");

    // selection.toml holds the top 3 by ST, most influential first.
    let mut ranked = total_effects(&read(&dir.join("s2/indices.csv")));
    assert_eq!(ranked.len(), 34);
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1));
    let selection = read(&dir.join("s2/selection.toml"));
    let value: toml::Value = toml::from_str(&selection).expect("selection.toml parses");
    let names: Vec<&str> = value["selection"]["parameters"]
        .as_array()
        .expect("a parameter list")
        .iter()
        .map(|v| v.as_str().expect("a name"))
        .collect();
    let top: Vec<&str> = ranked.iter().take(3).map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, top);
    assert_eq!(value["selection"]["method"].as_str(), Some("given"));

    // The same configuration through optimise runs the same Sobol step: identical indices.
    std::fs::write(
        dir.join("opt.toml"),
        format!("{TINY}[annealing]\nmax_evaluations = 8\nn_starts = 2\n"),
    )
    .unwrap();
    let args = ["optimise", "--config", "opt.toml", "--out", "o", "--quiet"];
    expect_success(&xtask(&dir, &args), "optimise");
    assert_eq!(
        read(&dir.join("o/sensitivity/indices.csv")),
        read(&dir.join("s2/indices.csv")),
        "sensitivity --vehicle and optimise's Sobol step differ"
    );

    // And the written selection is a valid optimise configuration.
    std::fs::write(
        dir.join("given.toml"),
        format!(
            "preset = \"quick_paper\"\n[simulation]\nduration_s = 7.0\ntransient_s = 2.0\n\
             [annealing]\nmax_evaluations = 4\n\
             n_starts = 2\n{}",
            selection
        ),
    )
    .unwrap();
    let args = ["optimise", "--config", "given.toml", "--out", "g", "--quiet"];
    expect_success(&xtask(&dir, &args), "optimise with the written selection");
    let result = read(&dir.join("g/result.json"));
    for name in &top {
        assert!(result.contains(name), "{name} not optimised:\n{result}");
    }
}

#[test]
fn vehicle_sensitivity_rejects_bad_overrides() {
    let dir = scratch("sensitivity-vehicle-bad");
    for (args, needle) in [
        (&["sensitivity", "--vehicle", "--samples", "1", "--out", "x"][..], "--samples"),
        (&["sensitivity", "--vehicle", "--top-k", "35", "--out", "x"][..], "--top-k"),
        (&["sensitivity", "--config", "c.toml", "--out", "x"][..], "--vehicle"),
    ] {
        let out = xtask(&dir, args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!dir.join("x").exists(), "{args:?} wrote output");
    }
}
