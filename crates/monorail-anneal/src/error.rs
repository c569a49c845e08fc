//! The crate's own failures: bad bounds, bad configuration, unusable checkpoints.
//!
//! The objective's failures are *not* here: they are the caller's `Problem::Error`, counted and
//! handed to the observer, never flattened into this enum.

/// Everything that can go wrong in `monorail-anneal` itself.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AnnealError {
    /// The box has no dimensions.
    #[error("bounds must have at least one dimension")]
    EmptyBounds,
    /// Lower and upper bound vectors differ in length.
    #[error("lower bounds have {lower_len} entries but upper bounds have {upper_len}")]
    BoundsLengthMismatch {
        /// Length of the lower-bound vector.
        lower_len: usize,
        /// Length of the upper-bound vector.
        upper_len: usize,
    },
    /// A bound pair is non-finite or not strictly increasing.
    #[error(
        "bounds of dimension {index} must be finite with lower < upper, got [{lower}, {upper}]"
    )]
    InvalidBound {
        /// Zero-based dimension index.
        index: usize,
        /// Lower bound given.
        lower: f64,
        /// Upper bound given.
        upper: f64,
    },
    /// A numeric configuration field is outside its valid range.
    #[error("configuration field `{field}` must be {expected}, got {value}")]
    InvalidParameter {
        /// Name of the configuration field.
        field: &'static str,
        /// Value given (counts are converted to `f64`).
        value: f64,
        /// Human-readable description of the valid range.
        expected: &'static str,
    },
    /// The evaluation budget cannot even pay for the starting points.
    #[error(
        "evaluation budget {budget} is smaller than the {needed} evaluations of the first batch"
    )]
    BudgetTooSmall {
        /// Budget given.
        budget: u64,
        /// Evaluations needed by the first batch.
        needed: u64,
    },
    /// The Sobol start design supports a limited number of dimensions.
    #[error("sobol starts support at most {max} dimensions, got {dim}")]
    TooManyDimensionsForSobol {
        /// Dimension of the problem.
        dim: usize,
        /// Largest supported dimension.
        max: usize,
    },
    /// Every evaluation of the run failed or was non-finite: there is no best point.
    #[error("no valid evaluation among {n_evaluations} (every point failed or was non-finite)")]
    NoValidEvaluation {
        /// Evaluations spent.
        n_evaluations: u64,
    },
    /// The private thread pool of `Parallelism::Threads` could not be built.
    #[error("could not build a pool of {n_threads} threads: {message}")]
    ThreadPool {
        /// Threads asked for.
        n_threads: usize,
        /// rayon's reason.
        message: String,
    },
    /// A checkpoint does not belong to this problem (other box).
    #[error(
        "checkpoint was taken on other bounds (dimension {checkpoint_dim}) than the problem's (dimension {problem_dim})"
    )]
    CheckpointBoundsMismatch {
        /// Dimension stored in the checkpoint.
        checkpoint_dim: usize,
        /// Dimension of the problem.
        problem_dim: usize,
    },
    /// A checkpoint is internally inconsistent (edited or truncated).
    #[error("checkpoint is inconsistent: {field} has the wrong length or value")]
    CorruptCheckpoint {
        /// The first inconsistent field.
        field: &'static str,
    },
    /// A name (test function, preset, algorithm) that is not known.
    #[error("unknown {kind} `{name}` (known: {known})")]
    UnknownName {
        /// What was being named.
        kind: &'static str,
        /// The name given.
        name: String,
        /// The accepted names, comma-separated.
        known: &'static str,
    },
    /// A test function that exists only in one dimension was asked for another.
    #[error("test function {function} is defined for dimension {expected} only, got {dim}")]
    FixedDimension {
        /// Name of the function.
        function: &'static str,
        /// Its only dimension.
        expected: usize,
        /// Dimension requested.
        dim: usize,
    },
}
