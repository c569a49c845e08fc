//! Shared plumbing of the vehicle pipelines (`simulate`, `modes`, `calibrate`, `optimise`):
//! input files, the config file and its errors, checkpoint files, CSV tables and progress
//! output. The method itself (objective, driver, evaluation log, calibration) is the
//! `monorail-study` crate; its modules are re-exported here under the names the commands use.
//!
//! The commands' own modules (`crate::optimise`, …) parse flags, orchestrate and write results;
//! the numerics live in the library crates.

pub(crate) mod backend;
pub(crate) mod checkpoint;
pub(crate) mod config;
pub(crate) mod input;
pub(crate) mod progress;
pub(crate) mod tables;

pub(crate) use monorail_study::{
    calibration::measurements, driver, evaluations, objective as vehicle,
};

use std::num::NonZeroUsize;

use anyhow::Context;

/// A rayon pool of `threads` workers (None: one per available core), and its size.
pub(crate) fn thread_pool(
    threads: Option<NonZeroUsize>,
) -> anyhow::Result<(rayon::ThreadPool, usize)> {
    let n_threads = threads
        .map(NonZeroUsize::get)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, NonZeroUsize::get));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n_threads)
        .build()
        .context("building the thread pool")?;
    Ok((pool, n_threads))
}

#[cfg(test)]
mod tests;
