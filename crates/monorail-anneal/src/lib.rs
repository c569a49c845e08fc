//! Multi-start parallel simulated annealing and a real-coded GA for bounded, batch-evaluated objectives.
//!
//! Work in progress: see the issue tracker and `docs/ARCHITECTURE.md`.
