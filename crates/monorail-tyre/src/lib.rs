//! Fiala and radial rubber-tyre force models for driving, guide and stable wheels.
//!
//! Work in progress: see the issue tracker and `docs/ARCHITECTURE.md`.
