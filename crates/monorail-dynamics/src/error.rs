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

    // ----- multibody model construction -----
    /// A body's mass is not positive and finite.
    #[error("body `{body}`: mass must be positive and finite, got {mass_kg} kg")]
    NonPositiveMass {
        /// Body name.
        body: String,
        /// The offending mass, kg.
        mass_kg: f64,
    },
    /// A body's inertia tensor is not symmetric positive definite or violates the triangle
    /// inequality of principal moments.
    #[error("body `{body}`: inertia tensor is not physical ({reason})")]
    InvalidInertia {
        /// Body name.
        body: String,
        /// What is wrong: `"not finite"`, `"not symmetric"`, `"not positive definite"` or
        /// `"violates the triangle inequality"`.
        reason: &'static str,
    },
    /// A parameter that must be finite is NaN or infinite.
    #[error("`{item}`: field `{field}` must be finite, got {value}")]
    NonFiniteParameter {
        /// Name of the body, marker or element.
        item: String,
        /// Field name.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A parameter that must be non-negative (stiffness, damping, gap, length) is negative.
    #[error("`{item}`: field `{field}` must be non-negative, got {value}")]
    NegativeParameter {
        /// Name of the element.
        item: String,
        /// Field name.
        field: &'static str,
        /// The offending value, in the field's SI unit.
        value: f64,
    },
    /// A direction vector has (near) zero length.
    #[error("`{item}`: field `{field}` must be a non-zero direction")]
    ZeroDirection {
        /// Name of the element.
        item: String,
        /// Field name.
        field: &'static str,
    },
    /// A piecewise-linear table is malformed.
    #[error("piecewise-linear table: {reason} (point {point_idx})")]
    InvalidTable {
        /// What is wrong: `"fewer than two points"`, `"abscissae not strictly increasing"`,
        /// `"non-finite value"` or `"lengths differ"`.
        reason: &'static str,
        /// Index of the offending point.
        point_idx: usize,
    },
    /// Two bodies, markers or elements share a name.
    #[error("duplicate name `{name}`")]
    DuplicateName {
        /// The repeated name.
        name: String,
    },
    /// An id does not belong to this system.
    #[error("unknown {kind} id {idx}")]
    UnknownId {
        /// `"body"`, `"marker"` or `"element"`.
        kind: &'static str,
        /// The offending index.
        idx: usize,
    },
    /// Both markers of a force element sit on the same body, so it can exert no net load.
    #[error("element `{element}`: both markers are on body `{body}`")]
    ElementOnOneBody {
        /// Element name.
        element: String,
        /// Body name.
        body: String,
    },
    /// A state vector has the wrong length.
    #[error("state vector has length {got}, the system has {expected} states")]
    StateLength {
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },

    /// Static equilibrium did not converge.
    #[error(
        "static equilibrium did not converge after {iterations} iterations (residual {merit} times the tolerance)"
    )]
    EquilibriumNotConverged {
        /// Newton iterations done.
        iterations: usize,
        /// Largest residual over its tolerance at the last iterate.
        merit: f64,
    },
    /// The equilibrium Jacobian is singular: a coordinate has no stiffness.
    #[error("static equilibrium is undetermined: body `{body}` has no stiffness in `{dof}`")]
    SingularEquilibrium {
        /// Body name (or `extra state k`).
        body: String,
        /// The coordinate, e.g. `"x"` or `"rz"`.
        dof: &'static str,
    },

    // ----- integration and linearisation -----
    /// [`crate::OdeSystem::check_state`] reported a state outside the model's limits.
    #[error("state limit exceeded at t = {time_s} s: {quantity} = {value} (limit {limit})")]
    StateLimitExceeded {
        /// Simulation time at which it was detected, s.
        time_s: f64,
        /// Which quantity exceeded its limit.
        quantity: &'static str,
        /// Its value, in the quantity's SI unit.
        value: f64,
        /// The limit it exceeded, same unit.
        limit: f64,
    },
    /// The run used more wall-clock time than its budget allows.
    #[error("wall-clock budget of {budget_s} s exceeded at t = {time_s} s (elapsed {elapsed_s} s)")]
    WallClockBudgetExceeded {
        /// Simulation time reached when the budget ran out, s.
        time_s: f64,
        /// Wall-clock time used so far, s.
        elapsed_s: f64,
        /// The configured budget, s.
        budget_s: f64,
    },
    /// An adaptive or implicit integrator needed a step below its minimum step size.
    #[error("step size {step_s} s fell below the minimum {min_step_s} s at t = {time_s} s")]
    StepSizeTooSmall {
        /// Simulation time at which it happened, s.
        time_s: f64,
        /// The step size that would have been needed, s.
        step_s: f64,
        /// The configured minimum step, s.
        min_step_s: f64,
    },
    /// The run needed more steps than the configured maximum.
    #[error("maximum number of steps {max_steps} reached at t = {time_s} s")]
    TooManySteps {
        /// Simulation time reached, s.
        time_s: f64,
        /// The configured maximum number of accepted plus rejected steps.
        max_steps: u64,
    },
    /// An integrator, driver or linearisation setting is out of its valid range.
    #[error("invalid setting {field} = {value}: must be {requirement}")]
    InvalidSetting {
        /// Name of the offending field, e.g. `"rel_tol"`.
        field: &'static str,
        /// The value given (SI unit of the field).
        value: f64,
        /// What the value must satisfy, e.g. `"positive and finite"`.
        requirement: &'static str,
    },
    /// A system matrix passed to modal analysis is not square.
    #[error("system matrix is {n_rows}x{n_cols}, expected a square matrix")]
    NonSquareMatrix {
        /// Rows.
        n_rows: usize,
        /// Columns.
        n_cols: usize,
    },
    /// A system matrix passed to modal analysis contains NaN or infinity.
    #[error("system matrix entry ({row}, {col}) is not finite")]
    NonFiniteMatrix {
        /// Row of the first non-finite entry.
        row: usize,
        /// Column of the first non-finite entry.
        col: usize,
    },
    /// The eigenvalue solver did not converge.
    #[error("eigen-decomposition of a {n_states}x{n_states} system matrix did not converge")]
    EigenNoConvergence {
        /// Dimension of the matrix.
        n_states: usize,
    },
}
