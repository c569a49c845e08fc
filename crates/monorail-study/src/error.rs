//! The study's errors: one enum for everything the method can fail on, with the layers' own
//! errors passed through unchanged (their messages are the ones a user sees).

use monorail_anneal::AnnealError;
use monorail_metrics::MetricsError;
use monorail_sensitivity::SensitivityError;
use monorail_vehicle::VehicleError;

/// A configuration problem: a syntax error with its position, or a field with a bad value.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The text is not valid TOML, or a field is unknown or has the wrong type.
    #[error("line {line}, column {column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message (it names the field).
        message: String,
    },
    /// The parser's message when it gives no position.
    #[error("{message}")]
    Unpositioned {
        /// The parser's message.
        message: String,
    },
    /// A field holds a value the method cannot use.
    #[error("field `{field}`: {message}")]
    Field {
        /// The dotted field name, e.g. `annealing.cooling_factor`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
}

impl ConfigError {
    /// A [`ConfigError::Field`] about `field`.
    pub fn field(field: &str, message: impl Into<String>) -> Self {
        ConfigError::Field { field: field.to_owned(), message: message.into() }
    }

    /// The position and message of a TOML parse error in `text`.
    pub fn from_toml(text: &str, err: &toml::de::Error) -> Self {
        let message = err.message().trim().to_owned();
        match err.span() {
            Some(span) => {
                let (line, column) = line_column(text, span.start);
                ConfigError::Syntax { line, column, message }
            }
            None => ConfigError::Unpositioned { message },
        }
    }
}

/// 1-based (line, column) of byte offset `offset` in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |s| s.chars().count()) + 1;
    (line, column)
}

/// Why a study step failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// A vehicle could not be built, settled or run.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// A metric could not be computed.
    #[error(transparent)]
    Metrics(#[from] MetricsError),
    /// The sensitivity analysis failed.
    #[error("sensitivity step failed: {0}")]
    Sensitivity(SensitivityError),
    /// The Sobol step's evaluation or analysis failed (the message names the row or cause).
    #[error("sensitivity step failed: {0}")]
    SensitivityRun(String),
    /// The optimiser failed.
    #[error("annealing failed: {0}")]
    Anneal(AnnealError),
    /// A configuration problem.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The baseline (x = 0) failed: nothing can be normalised against it.
    #[error("the baseline vehicle (x = 0) failed: {0}")]
    Baseline(String),
    /// A baseline run of the objective (x = 0 on one track seed) failed.
    #[error("baseline run failed: {0}")]
    BaselineRun(Box<StudyError>),
    /// A point violates a feasibility constraint (the message names the config field).
    #[error("{0}")]
    Constraint(String),
    /// A metric or the objective came out NaN or infinite.
    #[error("non-finite objective (g = {g:?})")]
    NonFinite {
        /// The normalised metrics g₁…g₄.
        g: [f64; 4],
    },
    /// The measurements cannot be used (the message says why).
    #[error("{0}")]
    Measurements(String),
    /// The checkpoint sink refused a checkpoint.
    #[error("writing the checkpoint: {0}")]
    Checkpoint(String),
    /// The checkpoint sink asked the run to stop (e.g. the user pressed Ctrl-C) during the
    /// Sobol step; its last checkpoint resumes it.
    #[error("interrupted during the Sobol step after {n_records} records (all checkpointed)")]
    Interrupted {
        /// Records in the last checkpoint.
        n_records: usize,
    },
    /// A recorded result does not hold what the method guarantees (a bug, reported not hidden).
    #[error("internal inconsistency: {0}")]
    Inconsistent(String),
}

// The optimiser's and the sensitivity step's errors are part of the message, not a source:
// an error chain printed whole (`{:#}`) would say them twice.
impl From<AnnealError> for StudyError {
    fn from(err: AnnealError) -> Self {
        StudyError::Anneal(err)
    }
}

impl From<SensitivityError> for StudyError {
    fn from(err: SensitivityError) -> Self {
        StudyError::Sensitivity(err)
    }
}
