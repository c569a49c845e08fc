//! The error type of `monorail-dynamics`.

/// Everything that can go wrong building or running a dynamic model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// The state became NaN or infinite during integration.
    #[error("state became non-finite at t = {time_s} s (state index {state_idx})")]
    NonFiniteState {
        /// Simulation time at which it was detected, s.
        time_s: f64,
        /// Index of the first non-finite state entry.
        state_idx: usize,
    },
}
