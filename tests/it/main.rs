//! Workspace-level integration tests: one binary, one module per concern.

// The layer stack of docs/ARCHITECTURE.md, read from `cargo metadata`.
mod stack;
// Tidy rules applied to every Rust source file of the workspace.
mod tidy;
