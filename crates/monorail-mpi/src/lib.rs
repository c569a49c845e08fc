//! Batches of a [`BatchModel`] spread over the ranks of an MPI job, bit-identical to one
//! process.
//!
//! The one place a dispatcher plugs into the monorail workspace is
//! [`BatchModel::evaluate_batch`]: the Sobol step and the optimisers hand a model whole batches
//! (Saltelli rows, one trial per annealing chain, a GA generation) and reduce the results in row
//! order. [`Distributed`] is such a model on rank 0: it splits each batch into contiguous row
//! ranges, one per rank ([`split`]), evaluates its own range on its threads while the workers
//! evaluate theirs on their threads ([`serve`]), and gathers the answers in row order. Every row
//! is evaluated by the same model, built on every rank from the configuration rank 0 shares
//! ([`share_config`]), and values cross ranks as IEEE-754 bit patterns, so the results — and
//! everything the callers compute from them — are bit-identical to a single-process run for any
//! number of ranks and threads.
//!
//! Only rank 0 runs the caller's job ([`run_root`]): the driver, its files, its checkpoints.
//! The workers only evaluate rows. A model's own error (a diverged run) is a row result like any
//! other and crosses ranks as text ([`WireError`]). A rank *failure* — a worker whose model
//! could not be built, a panic in an evaluation, a malformed or missing answer — ends the job
//! with a [`RankFailure`] naming the rank and the evaluation; a worker that does not answer
//! within [`RootSettings::timeout`] after rank 0 finished its own share is declared hung, so the
//! job never waits forever (the caller then aborts the MPI job).
//!
//! The messages go through a [`Transport`]: point-to-point byte messages between rank 0 and
//! each worker, polled (a waiting rank sleeps instead of spinning on a core its threads need).
//! `MpiTransport` (feature `mpi`, rsmpi; needs an MPI library such as Open MPI and libclang to
//! build) is the one for a real job under `mpirun` or `srun`; [`local_group`] gives in-process
//! ranks on threads, for tests and examples, without MPI.
//!
//! ```
//! use std::time::Duration;
//!
//! use monorail_batch::{BatchModel, Parallelism};
//! use monorail_mpi::{Distributed, RootSettings, local_group, run_root, serve, share_config};
//!
//! /// f(x) = x₀·x₁ + 1.
//! struct Product;
//!
//! impl BatchModel for Product {
//!     type Error = String;
//!     fn n_outputs(&self) -> usize {
//!         1
//!     }
//!     fn evaluate(&self, x: &[f64], out: &mut [f64]) -> Result<(), String> {
//!         out[0] = x[0] * x[1] + 1.0;
//!         Ok(())
//!     }
//! }
//!
//! let mut ranks = local_group(3).into_iter();
//! let root = ranks.next().expect("rank 0");
//! let workers: Vec<_> = ranks
//!     .map(|rank| {
//!         std::thread::spawn(move || {
//!             let executor = Parallelism::Sequential.executor().expect("no pool to build");
//!             serve(&rank, &executor, |_config| Ok::<_, String>(Product))
//!         })
//!     })
//!     .collect();
//! share_config(&root, b"the configuration")?;
//! let settings = RootSettings { timeout: Duration::from_secs(60), ..RootSettings::default() };
//! let outputs = run_root(&root, &settings, |dispatcher| {
//!     let model = Distributed::new(&Product, dispatcher);
//!     let inputs = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]; // four rows over three ranks
//!     let mut outputs = [0.0; 4];
//!     let results = model.evaluate_batch(&inputs, 2, &mut outputs, Parallelism::Sequential);
//!     assert!(results.iter().all(Result::is_ok));
//!     outputs
//! })?;
//! assert_eq!(outputs, [3.0, 13.0, 31.0, 57.0]);
//! for worker in workers {
//!     worker.join().expect("worker thread")?;
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::{ops::Range, time::Duration};

#[cfg(feature = "mpi")]
mod cluster;
mod error;
mod local;
mod root;
mod wire;
mod worker;

#[cfg(feature = "mpi")]
pub use cluster::MpiTransport;
pub use error::{RankFailure, TransportError};
pub use local::{LocalTransport, local_group};
pub use monorail_batch::BatchModel;
pub use root::{Dispatcher, Distributed, run_root, share_config, stop_workers};
pub use worker::{Served, serve};

/// Point-to-point byte messages between the ranks of one job. Messages from one rank to
/// another arrive in the order they were sent. Only one thread of a rank uses it.
pub trait Transport {
    /// This rank, `0..size()`.
    fn rank(&self) -> usize;
    /// Ranks in the job (at least 1).
    fn size(&self) -> usize;
    /// Sends `message` to rank `to` (returns once the message is on its way or delivered).
    fn send(&self, to: usize, message: &[u8]) -> Result<(), TransportError>;
    /// The next message from rank `from`, if one has arrived; never blocks.
    fn try_receive(&self, from: usize) -> Result<Option<Vec<u8>>, TransportError>;
}

/// A model error that crosses ranks as text: a worker's row error reaches rank 0's caller as
/// `from_wire(to_wire(error))`. For `String` that is the error itself, so a distributed run
/// records the same messages as a single-process one.
pub trait WireError: Sized {
    /// The error as text.
    fn to_wire(&self) -> String;
    /// The error back from its text.
    fn from_wire(text: String) -> Self;
}

impl WireError for String {
    fn to_wire(&self) -> String {
        self.clone()
    }

    fn from_wire(text: String) -> Self {
        text
    }
}

/// How rank 0 waits for the workers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RootSettings {
    /// How long a worker may take beyond rank 0: to report its model built (counted from the
    /// start of [`run_root`]), and to answer a batch (counted from when rank 0 finished its own,
    /// equal or larger, share of it). Past it the worker is declared hung.
    pub timeout: Duration,
    /// Sleep between two polls of a waiting rank (latency added to each batch, at most).
    pub poll: Duration,
}

impl Default for RootSettings {
    /// 10 minutes (a share of a batch is a few simulations on a healthy rank), polled every
    /// 0.5 ms.
    fn default() -> Self {
        RootSettings { timeout: Duration::from_secs(600), poll: Duration::from_micros(500) }
    }
}

/// The contiguous row ranges of a batch of `n_rows` over `n_ranks` ranks, in rank order: the
/// first `n_rows % n_ranks` ranks take one row more, so shares differ by at most one row and
/// rank 0's is never the smaller. Concatenated they are `0..n_rows`.
pub fn split(n_rows: usize, n_ranks: usize) -> Vec<Range<usize>> {
    let n_ranks = n_ranks.max(1);
    let (base, extra) = (n_rows / n_ranks, n_rows % n_ranks);
    let mut start = 0;
    (0..n_ranks)
        .map(|rank| {
            let len = base + usize::from(rank < extra);
            let range = start..start + len;
            start += len;
            range
        })
        .collect()
}

/// The text of a panic's payload.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(text) = payload.downcast_ref::<&str>() {
        (*text).to_owned()
    } else if let Some(text) = payload.downcast_ref::<String>() {
        text.clone()
    } else {
        "panicked (no message)".to_owned()
    }
}

#[cfg(test)]
mod tests;
