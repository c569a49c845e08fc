//! Ride comfort (Sperling, ISO 2631), tyre wear, component stress and wheel-noise metrics and the weighted objective.
//!
//! Work in progress: see the issue tracker and `docs/ARCHITECTURE.md`.
