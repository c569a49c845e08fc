//! The crate's errors: a failed or malformed message ([`TransportError`]) and a rank that
//! stopped the job ([`RankFailure`]).

/// A message could not be sent or received, or made no sense.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("communication with rank {rank}: {message}")]
pub struct TransportError {
    /// The other rank.
    pub rank: usize,
    /// What went wrong.
    pub message: String,
}

/// A rank failed: the job cannot go on (a row error of the model is not a failure).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("rank {rank} failed{}: {message}", describe_evaluation(.evaluation))]
pub struct RankFailure {
    /// The failing rank.
    pub rank: usize,
    /// The evaluation it failed on, counted from 0 over every row this job dispatched (None:
    /// not during an evaluation, e.g. building its model).
    pub evaluation: Option<u64>,
    /// What happened.
    pub message: String,
}

fn describe_evaluation(evaluation: &Option<u64>) -> String {
    evaluation.map_or_else(String::new, |k| format!(" at evaluation {k}"))
}

impl From<TransportError> for RankFailure {
    fn from(err: TransportError) -> Self {
        RankFailure { rank: err.rank, evaluation: None, message: err.message }
    }
}
