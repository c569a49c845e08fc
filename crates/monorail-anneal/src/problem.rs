//! The problem interface: a bounded box and a fallible objective evaluated on batches of points.

use std::num::NonZeroUsize;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{bounds::Bounds, error::AnnealError};

/// How the points of a batch are evaluated.
///
/// Results are written in index order and reduced sequentially, so the outcome is bit-identical
/// for every choice and thread count. The library never configures rayon's global pool.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Parallelism {
    /// One after the other on the calling thread.
    Sequential,
    /// In parallel on the rayon pool the caller runs in: the global pool, or the caller's own
    /// pool when the optimiser is called inside `ThreadPool::install`.
    CurrentPool,
    /// In parallel on a private pool of this many threads, built once per run. Only the batch
    /// evaluation runs there (the observer stays on the calling thread), so each batch costs a
    /// hand-off to the pool and back: negligible for a simulation, dominant for an objective of
    /// nanoseconds — use `Sequential` for those.
    Threads(NonZeroUsize),
}

/// A bounded minimisation problem with a fallible objective.
///
/// The optimisers call [`Problem::evaluate_batch`] once per trial with one candidate per chain
/// (MSSA) or one per offspring (GA): the paper's "tensor" of n points (Fig. 8). The default
/// implementation evaluates each point with [`Problem::evaluate`], in parallel when asked.
/// Override it to dispatch a batch your own way (a process pool, a cluster, a GPU).
///
/// An `Err` or a non-finite value marks the point invalid: it is counted, reported to the
/// observer, never accepted and never the best (the paper's filtered "diverging runs").
pub trait Problem: Sync {
    /// The caller's error type, passed through unchanged to the observer.
    type Error: Send;

    /// The search box; every point the optimisers evaluate lies inside it.
    fn bounds(&self) -> &Bounds;

    /// Objective value at `x` (`x.len() == self.bounds().dim()`), to be minimised.
    fn evaluate(&self, x: &[f64]) -> Result<f64, Self::Error>;

    /// Evaluates a batch: `points` is row-major, `out.len()` rows of `dim` values each, and
    /// `out[i]` receives the result for row `i`. Must not reorder results.
    fn evaluate_batch(
        &self,
        points: &[f64],
        out: &mut [Result<f64, Self::Error>],
        parallelism: Parallelism,
    ) {
        let dim = self.bounds().dim();
        match parallelism {
            Parallelism::Sequential => {
                for (x, slot) in points.chunks_exact(dim).zip(out.iter_mut()) {
                    *slot = self.evaluate(x);
                }
            }
            // The optimisers have already entered the private pool of `Threads`.
            Parallelism::CurrentPool | Parallelism::Threads(_) => {
                points
                    .par_chunks_exact(dim)
                    .zip(out.par_iter_mut())
                    .for_each(|(x, slot)| *slot = self.evaluate(x));
            }
        }
    }
}

/// The private pool of [`Parallelism::Threads`], built once per run.
pub(crate) struct Evaluator {
    parallelism: Parallelism,
    pool: Option<rayon::ThreadPool>,
}

impl Evaluator {
    /// Builds the pool if `parallelism` asks for one.
    pub(crate) fn new(parallelism: Parallelism) -> Result<Self, AnnealError> {
        let pool = match parallelism {
            Parallelism::Threads(n) => {
                Some(rayon::ThreadPoolBuilder::new().num_threads(n.get()).build().map_err(
                    |err| AnnealError::ThreadPool { n_threads: n.get(), message: err.to_string() },
                )?)
            }
            Parallelism::Sequential | Parallelism::CurrentPool => None,
        };
        Ok(Self { parallelism, pool })
    }

    /// Evaluates one batch (row-major `points`, one result per row) with `problem`.
    pub(crate) fn evaluate<P: Problem + ?Sized>(
        &self,
        problem: &P,
        points: &[f64],
        out: &mut [Result<f64, P::Error>],
    ) {
        match &self.pool {
            Some(pool) => pool.install(|| problem.evaluate_batch(points, out, self.parallelism)),
            None => problem.evaluate_batch(points, out, self.parallelism),
        }
    }
}

/// Why an evaluated point was rejected as invalid.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure<E> {
    /// The objective returned the caller's error.
    Error(E),
    /// The objective returned NaN or ±∞.
    NonFinite(f64),
}

/// A [`Problem`] built from a box and a closure, for quick use and tests.
#[derive(Debug, Clone)]
pub struct FnProblem<F> {
    bounds: Bounds,
    objective: F,
}

impl<F> FnProblem<F> {
    /// Wraps `objective` (called with a point of dimension `bounds.dim()`).
    pub fn new(bounds: Bounds, objective: F) -> Self {
        Self { bounds, objective }
    }
}

impl<F, E> Problem for FnProblem<F>
where
    F: Fn(&[f64]) -> Result<f64, E> + Sync,
    E: Send,
{
    type Error = E;

    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn evaluate(&self, x: &[f64]) -> Result<f64, E> {
        (self.objective)(x)
    }
}
