//! Tidy: every `.rs` file starts with `//!`; library code has no `unwrap`/`println!`.

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        if path.is_dir() {
            if name != "target" && !name.to_string_lossy().starts_with('.') {
                rust_files(&path, out);
            }
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn every_source_file_is_tidy() {
    let root = monorail_tests::workspace_root();
    let mut files = Vec::new();
    for dir in ["crates", "xtask", "tests"] {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(files.len() > 10, "found only {} Rust files under {}", files.len(), root.display());
    let mut problems = Vec::new();
    for path in &files {
        let rel = path.strip_prefix(&root).unwrap_or(path);
        let components: Vec<_> =
            rel.components().map(|c| c.as_os_str().to_string_lossy()).collect();
        // Library source: crates/<name>/src/**, except sibling unit-test files.
        let is_library_src = components.first().is_some_and(|c| c == "crates")
            && components.get(2).is_some_and(|c| c == "src")
            && rel.file_name().is_none_or(|n| n != "tests.rs")
            && !components.iter().any(|c| c == "tests");
        let text = std::fs::read_to_string(path).expect("reading a source file");
        for problem in monorail_tests::tidy_problems(&text, is_library_src) {
            problems.push(format!("{}: {problem}", rel.display()));
        }
    }
    assert!(problems.is_empty(), "tidy problems:\n{}", problems.join("\n"));
}
