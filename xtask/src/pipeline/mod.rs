//! Shared plumbing of the vehicle pipelines (`simulate`, `modes`, `calibrate`, `optimise`):
//! input files, the optimise config schema, the generic optimise driver, the evaluation log and
//! Pareto set, checkpoints and progress output.
//!
//! The commands' own modules (`crate::optimise`, …) parse flags, orchestrate and write results;
//! the numerics live in the library crates.

pub(crate) mod checkpoint;
pub(crate) mod config;
pub(crate) mod driver;
pub(crate) mod evaluations;
pub(crate) mod input;
pub(crate) mod measurements;
pub(crate) mod progress;
pub(crate) mod tables;
pub(crate) mod vehicle;

#[cfg(test)]
mod tests;
