//! The stack rule on the real workspace: no upward, cyclic or generic-to-vehicle dependency.

use std::process::Command;

#[test]
fn workspace_obeys_the_layer_stack() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let output = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--no-deps", "--offline"])
        .current_dir(monorail_tests::workspace_root())
        .output()
        .expect("running cargo metadata");
    assert!(
        output.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let json = String::from_utf8(output.stdout).expect("cargo metadata prints UTF-8");
    let (packages, edges) = monorail_tests::workspace_graph(&json).expect("parsing cargo metadata");
    for crate_name in monorail_tests::STACK {
        assert!(
            packages.iter().any(|p| p == crate_name),
            "{crate_name} missing from the workspace"
        );
    }
    let violations = monorail_tests::stack_violations(&packages, &edges);
    assert!(violations.is_empty(), "stack violations:\n{}", violations.join("\n"));
}
