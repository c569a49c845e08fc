//! Explicit parallelism: where rayon work runs. The library never configures the global pool.

use std::num::NonZeroUsize;

use crate::error::SensitivityError;

/// Where the parallel parts (design filling, evaluation, bootstrap) run. Results are identical
/// for every choice: work is split into fixed, thread-count-independent pieces, collected in
/// index order and reduced sequentially.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Parallelism {
    /// One thread (a private single-thread pool).
    Sequential,
    /// The rayon pool the caller is running in (the global pool unless inside `install`).
    CurrentPool,
    /// A private pool with this many threads, built for the call.
    Threads(NonZeroUsize),
}

impl Parallelism {
    /// Builds the pool (if any) once, for several parallel jobs.
    pub(crate) fn executor(self) -> Result<Executor, SensitivityError> {
        let n_threads = match self {
            Self::CurrentPool => return Ok(Executor(None)),
            Self::Sequential => 1,
            Self::Threads(n) => n.get(),
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n_threads)
            .build()
            .map_err(|err| SensitivityError::ThreadPool { n_threads, message: err.to_string() })?;
        Ok(Executor(Some(pool)))
    }
}

/// A built [`Parallelism`]: the caller's pool or a private one.
pub(crate) struct Executor(Option<rayon::ThreadPool>);

impl Executor {
    /// Runs `job` on this executor's pool.
    pub(crate) fn install<R: Send>(&self, job: impl FnOnce() -> R + Send) -> R {
        match &self.0 {
            None => job(),
            Some(pool) => pool.install(job),
        }
    }
}
