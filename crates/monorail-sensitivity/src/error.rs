//! Errors of the sensitivity crate: its own failures, and evaluation failures that carry the
//! caller's model error through unchanged.

/// The crate's own failures: invalid parameter spaces, designs, outputs or analysis options.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SensitivityError {
    /// The parameter space has no parameters.
    #[error("the parameter space has no parameters")]
    NoParameters,
    /// Two parameters share a name.
    #[error("parameter name {name:?} is used twice (indices {first_idx} and {second_idx})")]
    DuplicateName {
        /// The repeated name.
        name: String,
        /// Index of the first parameter with the name.
        first_idx: usize,
        /// Index of the second parameter with the name.
        second_idx: usize,
    },
    /// A parameter name is empty.
    #[error("parameter {param_idx} has an empty name")]
    EmptyName {
        /// Index of the parameter.
        param_idx: usize,
    },
    /// A distribution's parameters are invalid (non-finite, inverted or non-positive).
    #[error("parameter {name:?}: invalid {distribution} distribution ({reason})")]
    InvalidDistribution {
        /// Name of the parameter.
        name: String,
        /// Which distribution (`uniform`, `log-uniform`, `normal`).
        distribution: &'static str,
        /// What is wrong, e.g. `lower bound 2 is not below upper bound 1`.
        reason: String,
    },
    /// The Sobol' sequence cannot provide the requested number of dimensions.
    #[error("the sobol sequence supports at most {max} dimensions, {requested} requested")]
    TooManyDimensions {
        /// Requested dimensions (2D for a Saltelli design of D parameters).
        requested: usize,
        /// Largest supported dimension count.
        max: usize,
    },
    /// The resolution of the Sobol' sequence is outside 1..=53 bits.
    #[error("sobol resolution must be 1..=53 bits, got {bits}")]
    InvalidResolution {
        /// Requested resolution in bits.
        bits: u32,
    },
    /// Skip plus the number of points exceeds the 2^bits points of the sequence.
    #[error("sobol points {skip}..{skip}+{n_points} exceed the 2^{bits} points of the sequence")]
    SequenceExhausted {
        /// Points skipped.
        skip: u64,
        /// Points requested.
        n_points: u64,
        /// Resolution in bits.
        bits: u32,
    },
    /// The base sample size N is too small (at least 2 base rows are needed).
    #[error("the base sample size must be at least 2, got {n_base}")]
    TooFewBaseRows {
        /// Requested base sample size.
        n_base: usize,
    },
    /// The output matrix does not match the design layout.
    #[error(
        "expected {expected} output values ({n_rows} rows x {n_outputs} outputs), got {actual}"
    )]
    OutputShape {
        /// Expected number of values.
        expected: usize,
        /// Number of values given.
        actual: usize,
        /// Rows of the design.
        n_rows: usize,
        /// Outputs per row.
        n_outputs: usize,
    },
    /// A model declares zero outputs.
    #[error("the model declares zero outputs")]
    NoOutputs,
    /// An output value is not finite in data handed to the analysis directly.
    #[error("output {output_idx} of row {row_idx} is not finite ({value})")]
    NonFiniteOutput {
        /// Row of the design.
        row_idx: usize,
        /// Output index.
        output_idx: usize,
        /// The offending value.
        value: f64,
    },
    /// Too few base rows remain after dropping failed Saltelli blocks.
    #[error("only {remaining} of {n_base} base rows remain after dropping failed blocks (need 2)")]
    TooManyDropped {
        /// Base rows that remain.
        remaining: usize,
        /// Base rows of the design.
        n_base: usize,
    },
    /// The confidence level is not strictly between 0 and 1.
    #[error("confidence level must be in (0, 1), got {value}")]
    InvalidConfidenceLevel {
        /// The given level.
        value: f64,
    },
    /// Bootstrap intervals need at least 2 resamples (or 0 to disable them).
    #[error("bootstrap needs 0 (disabled) or at least 2 resamples, got {n_resamples}")]
    TooFewResamples {
        /// The given number of resamples.
        n_resamples: usize,
    },
    /// The design and the analysis disagree on second-order indices.
    #[error("second-order indices need a design with BA rows (built with second_order = true)")]
    SecondOrderNeedsBaRows,
    /// A selection asks for more parameters than exist, or for none.
    #[error("cannot select {k} of {n_params} parameters")]
    InvalidSelection {
        /// Requested count.
        k: usize,
        /// Available parameters.
        n_params: usize,
    },
    /// A threshold for selection is not finite.
    #[error("selection threshold must be finite, got {value}")]
    InvalidThreshold {
        /// The given threshold.
        value: f64,
    },
    /// A test-function coefficient is invalid (e.g. a negative G-function coefficient).
    #[error("test-function coefficient {idx} is invalid ({value})")]
    InvalidCoefficient {
        /// Index of the coefficient.
        idx: usize,
        /// The given value.
        value: f64,
    },
    /// The rayon thread pool could not be built.
    #[error("building a thread pool with {n_threads} threads failed: {message}")]
    ThreadPool {
        /// Requested thread count.
        n_threads: usize,
        /// rayon's message.
        message: String,
    },
    /// The evaluator returned the wrong number of per-row results.
    #[error("the batch evaluator returned {actual} row results for {expected} rows")]
    BatchResultCount {
        /// Rows in the batch.
        expected: usize,
        /// Results returned.
        actual: usize,
    },
}

/// Failure of a model-evaluation run: the crate's own error, or a failed evaluation under
/// [`FailurePolicy::Fail`](crate::FailurePolicy::Fail). `E` is the caller's model error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EvaluationError<E> {
    /// The crate's own failure (bad shapes, thread pool, too many dropped blocks).
    #[error(transparent)]
    Sensitivity(#[from] SensitivityError),
    /// The model returned an error for a row.
    #[error(
        "model failed at design row {row_idx} (base row {base_idx}) with parameters {parameters:?}"
    )]
    Model {
        /// Row of the design (SALib row order).
        row_idx: usize,
        /// Base row whose Saltelli block holds the row.
        base_idx: usize,
        /// The parameter values of the row.
        parameters: Vec<f64>,
        /// The model's error.
        #[source]
        source: E,
    },
    /// The model returned a non-finite value for a row.
    #[error(
        "model returned {value} for output {output_idx} at design row {row_idx} (base row {base_idx}) with parameters {parameters:?}"
    )]
    NonFinite {
        /// Row of the design (SALib row order).
        row_idx: usize,
        /// Base row whose Saltelli block holds the row.
        base_idx: usize,
        /// Output index.
        output_idx: usize,
        /// The offending value.
        value: f64,
        /// The parameter values of the row.
        parameters: Vec<f64>,
    },
}
