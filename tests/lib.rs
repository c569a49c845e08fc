//! Shared helpers of the workspace-level tests: the layer-stack rule and the tidy rules.
//!
//! The rules are plain functions of data (a dependency list, a file's text) so that they are
//! themselves unit-tested on inputs that must fail; `it/` applies them to the real workspace.

use std::path::{Path, PathBuf};

/// The library crates in stack order: each may depend only on crates earlier in this list.
pub const STACK: [&str; 10] = [
    "monorail-batch",
    "monorail-tyre",
    "monorail-track",
    "monorail-dynamics",
    "monorail-metrics",
    "monorail-sensitivity",
    "monorail-anneal",
    "monorail-mpi",
    "monorail-vehicle",
    "monorail-study",
];

/// Crates that are generic and self-contained: they depend on no other `monorail-*` crate but
/// the shared batch-evaluation protocol ([`PROTOCOL`]).
pub const GENERIC: [&str; 3] = ["monorail-sensitivity", "monorail-anneal", "monorail-mpi"];

/// The batch-evaluation protocol that the generic crates share.
pub const PROTOCOL: &str = "monorail-batch";

/// Crates that know the suspended-monorail vehicle. No other stack crate may depend on them:
/// the engine, the metrics and the generic crates stay usable without any vehicle.
pub const VEHICLE: [&str; 2] = ["monorail-vehicle", "monorail-study"];

/// One dependency edge between workspace packages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Edge {
    /// The depending package.
    pub from: String,
    /// The package depended on.
    pub to: String,
    /// Cargo's dependency kind: `normal`, `dev` or `build`.
    pub kind: String,
}

/// Returns a description of every edge that breaks the stack rule; empty means the rule holds.
///
/// Rules: a stack crate may depend (in any kind) only on stack crates strictly earlier in
/// [`STACK`]; a [`GENERIC`] crate depends on no other `monorail-*` crate but [`PROTOCOL`]; only [`VEHICLE`]
/// crates depend on vehicle crates; a `monorail-*`
/// library crate not in the stack is itself a violation (the stack is closed).
pub fn stack_violations(packages: &[String], edges: &[Edge]) -> Vec<String> {
    let rank = |name: &str| STACK.iter().position(|s| *s == name);
    let mut violations = Vec::new();
    for package in packages {
        if package.starts_with("monorail-")
            && package != "monorail-tests"
            && rank(package).is_none()
        {
            violations.push(format!("{package} is not in the layer stack {STACK:?}"));
        }
    }
    for edge in edges {
        let (Some(from_rank), Some(to_rank)) = (rank(&edge.from), rank(&edge.to)) else {
            continue;
        };
        if VEHICLE.contains(&edge.to.as_str()) && !VEHICLE.contains(&edge.from.as_str()) {
            violations.push(format!(
                "{} is not a vehicle crate and may not depend on {} ({} dependency)",
                edge.from, edge.to, edge.kind
            ));
        } else if GENERIC.contains(&edge.from.as_str()) && edge.to != PROTOCOL {
            violations.push(format!(
                "{} is generic and may not depend on {} ({} dependency)",
                edge.from, edge.to, edge.kind
            ));
        } else if to_rank >= from_rank {
            violations.push(format!(
                "{} may not depend on {} ({} dependency): it is not earlier in the stack",
                edge.from, edge.to, edge.kind
            ));
        }
    }
    violations
}

/// Parses the output of `cargo metadata --format-version 1 --no-deps` into workspace package
/// names and the edges between them.
pub fn workspace_graph(metadata_json: &str) -> Result<(Vec<String>, Vec<Edge>), String> {
    let value: serde_json::Value =
        serde_json::from_str(metadata_json).map_err(|e| format!("cargo metadata: {e}"))?;
    let packages = value["packages"].as_array().ok_or("cargo metadata: no packages array")?;
    let names: Vec<String> =
        packages.iter().filter_map(|p| p["name"].as_str().map(str::to_owned)).collect();
    let mut edges = Vec::new();
    for package in packages {
        let from = package["name"].as_str().unwrap_or_default().to_owned();
        for dep in package["dependencies"].as_array().into_iter().flatten() {
            let to = dep["name"].as_str().unwrap_or_default().to_owned();
            if names.contains(&to) {
                let kind = dep["kind"].as_str().unwrap_or("normal").to_owned();
                edges.push(Edge { from: from.clone(), to, kind });
            }
        }
    }
    Ok((names, edges))
}

/// The workspace root (the directory holding the top-level `Cargo.toml`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("invariant: tests/ has a parent").into()
}

/// Tidy problems in one Rust source file; empty means the file is tidy.
///
/// Every file must start with a `//!` module doc. In library sources (`is_library_src`) the code
/// before the first `#[cfg(test)]` may not call `.unwrap()`, print with `println!`/`eprintln!`/
/// `dbg!`, or call `process::exit`. No file may use `#[ignore]` or `#[should_panic]`.
pub fn tidy_problems(text: &str, is_library_src: bool) -> Vec<String> {
    let mut problems = Vec::new();
    if !text.trim_start().starts_with("//!") {
        problems.push("does not start with a `//!` module doc".to_owned());
    }
    for (line_idx, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        if trimmed.starts_with("#[ignore") || trimmed.starts_with("#[should_panic") {
            problems.push(format!("line {}: #[ignore]/#[should_panic] are banned", line_idx + 1));
        }
    }
    if is_library_src {
        for (line_idx, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or_default();
            if line.trim_start().starts_with("#[cfg(test)]") {
                break;
            }
            for banned in [".unwrap()", "println!", "eprintln!", "dbg!(", "process::exit"] {
                if code.contains(banned) {
                    problems.push(format!("line {}: `{banned}` in library code", line_idx + 1));
                }
            }
        }
    }
    problems
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edge(from: &str, to: &str) -> Edge {
        Edge { from: from.into(), to: to.into(), kind: "normal".into() }
    }

    fn names() -> Vec<String> {
        STACK.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn downward_edges_pass() {
        let edges = [edge("monorail-dynamics", "monorail-tyre"), edge("xtask", "monorail-anneal")];
        assert!(stack_violations(&names(), &edges).is_empty());
    }

    #[test]
    fn upward_cyclic_generic_and_unknown_edges_fail() {
        let up = [edge("monorail-tyre", "monorail-track")];
        assert_eq!(stack_violations(&names(), &up).len(), 1);
        let cycle = [edge("monorail-track", "monorail-track")];
        assert_eq!(stack_violations(&names(), &cycle).len(), 1);
        let generic = [edge("monorail-anneal", "monorail-tyre")];
        assert_eq!(stack_violations(&names(), &generic).len(), 1);
        let protocol = [edge("monorail-anneal", "monorail-batch")];
        assert!(stack_violations(&names(), &protocol).is_empty());
        let engine_on_vehicle = [edge("monorail-dynamics", "monorail-vehicle")];
        assert_eq!(stack_violations(&names(), &engine_on_vehicle).len(), 1);
        let mut with_extra = names();
        with_extra.push("monorail-extra".into());
        assert_eq!(stack_violations(&with_extra, &[]).len(), 1);
    }

    #[test]
    fn tidy_rules_catch_each_problem() {
        assert!(tidy_problems("//! Doc.\nfn f() {}\n", true).is_empty());
        assert_eq!(tidy_problems("fn f() {}\n", false).len(), 1);
        assert_eq!(tidy_problems("//! D\nfn f() { x.unwrap(); }\n", true).len(), 1);
        assert!(tidy_problems("//! D\nfn f() { x.unwrap(); }\n", false).is_empty());
        assert!(
            tidy_problems("//! D\n#[cfg(test)]\nmod t { fn f() { x.unwrap(); } }\n", true)
                .is_empty()
        );
        assert_eq!(tidy_problems("//! D\n#[ignore]\nfn t() {}\n", false).len(), 1);
    }
}
