//! `evaluate` end to end: the black box gives exactly the values `optimise` recorded for the
//! same configuration (its best point reproduces result.json's ob and g bit for bit), the
//! baseline scores g = 1, JSON lines, CSV and the streaming mode agree, and bad vectors exit 2
//! naming the line.

use std::{
    io::{BufRead, BufReader, Write},
    process::{Command, Stdio},
};

use crate::{
    optimise::{TINY, reference},
    support::{expect_success, num, read_json, scratch, xtask},
};

/// The parsed JSON lines of an `evaluate` answer.
fn answers(text: &str) -> Vec<serde_json::Value> {
    text.lines().map(|l| serde_json::from_str(l).expect("a JSON line")).collect()
}

#[test]
fn evaluate_reproduces_the_optimum_and_the_baseline() {
    let result = read_json(&reference().join("result.json"));
    let dir = scratch("evaluate");
    std::fs::write(dir.join("tiny.toml"), TINY).unwrap();
    let best = serde_json::to_string(&result["best_x"]).unwrap();
    // The baseline (nothing named: every x = 0) and the optimum, as JSON lines.
    std::fs::write(dir.join("x.jsonl"), format!("{{}}\n# a comment\n{best}\n")).unwrap();
    let out = xtask(&dir, &["evaluate", "--config", "tiny.toml", "--input", "x.jsonl"]);
    let lines = answers(&expect_success(&out, "evaluate"));
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[0]["status"], "ok");
    for (i, g) in lines[0]["g"].as_array().unwrap().iter().enumerate() {
        assert_eq!(num(g, "g"), 1.0, "baseline g{} (Eqs. 33-36: g(0) = 1)", i + 1);
    }
    assert_eq!(num(&lines[0]["ob"], "ob"), 1.0);
    // The same objective as optimise: its best point scores exactly what result.json says.
    assert_eq!(num(&lines[1]["ob"], "ob"), num(&result["ob"], "ob"));
    for (i, key) in ["g1", "g2", "g3", "g4"].iter().enumerate() {
        assert_eq!(num(&lines[1]["g"][i], key), num(&result[key], key), "{key}");
    }

    // CSV with named columns gives the same answers.
    let names: Vec<&String> = result["best_x"].as_object().unwrap().keys().collect();
    let values: Vec<String> =
        names.iter().map(|n| result["best_x"][n.as_str()].to_string()).collect();
    let csv = format!(
        "{}\n{}\n{}\n",
        names.iter().map(|n| n.as_str()).collect::<Vec<_>>().join(","),
        vec!["0"; names.len()].join(","),
        values.join(",")
    );
    std::fs::write(dir.join("x.csv"), csv).unwrap();
    let out =
        xtask(&dir, &["evaluate", "--config", "tiny.toml", "--input", "x.csv", "--threads", "1"]);
    let csv_lines = answers(&expect_success(&out, "evaluate csv"));
    assert_eq!(csv_lines[0]["ob"], lines[0]["ob"]);
    assert_eq!(csv_lines[1]["ob"], lines[1]["ob"]);
    assert_eq!(csv_lines[1]["g"], lines[1]["g"]);

    // The streaming mode answers each line as it comes, with the same values, and answers a
    // bad line on its line without stopping.
    let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["evaluate", "--config", "tiny.toml", "--stream"])
        .current_dir(&dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("starting evaluate --stream");
    let mut stdin = child.stdin.take().unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut ask = |line: &str| {
        writeln!(stdin, "{line}").unwrap();
        stdin.flush().unwrap();
        let mut answer = String::new();
        stdout.read_line(&mut answer).unwrap();
        serde_json::from_str::<serde_json::Value>(&answer).unwrap()
    };
    assert_eq!(ask(&best)["ob"], lines[1]["ob"]);
    let bad = ask(r#"{"no.such.parameter": 0.1}"#);
    assert_eq!(bad["status"], "bad_input");
    assert!(bad["error"].as_str().unwrap().contains("no.such.parameter"), "{bad}");
    assert_eq!(ask("{}")["ob"], lines[0]["ob"]);
    drop(stdin);
    assert!(child.wait().unwrap().success());
}

#[test]
fn bad_vectors_exit_2_naming_the_line() {
    let dir = scratch("evaluate-bad");
    let cases: [(&str, &str, &str); 5] = [
        ("x.jsonl", "{}\n{\"front.air_spring.cz\": 9.0}\n", "line 2"),
        ("x.jsonl", "{}\n\n[1, 2]\n", "line 3"),
        ("x.jsonl", "{\"front.air_spring.zz\": 0.1}\n", "front.air_spring.zz"),
        ("x.csv", "front.air_spring.cz\n0.1,0.2\n", "line 2"),
        ("x.csv", "front.air_spring.cz\nabc\n", "`abc` is not a number"),
    ];
    for (name, text, fragment) in cases {
        std::fs::write(dir.join(name), text).unwrap();
        let out = xtask(&dir, &["evaluate", "--preset", "quick_paper", "--input", name]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text:?}: {stderr}");
        assert!(stderr.contains(fragment), "{text:?}: expected `{fragment}` in {stderr}");
        assert!(stderr.contains(name), "{text:?}: the message names the file: {stderr}");
    }
    let out = xtask(&dir, &["evaluate", "--input", "missing.jsonl"]);
    assert_eq!(out.status.code(), Some(2));
}
