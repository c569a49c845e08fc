//! Sobol global sensitivity analysis (Saltelli design, Jansen estimator, bootstrap intervals), generic over the model.
//!
//! Work in progress: see the issue tracker and `docs/ARCHITECTURE.md`.
