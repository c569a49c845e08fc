//! The error type of the vehicle model: description parsing and validation, the parameter
//! catalogue, and runs (divergence, engine failures).

use monorail_dynamics::DynamicsError;

/// Everything that can go wrong describing, modifying or running the monorail vehicle.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum VehicleError {
    /// A TOML description or catalogue file could not be parsed (syntax, unknown or missing
    /// field, wrong type).
    #[error("{source_name}: line {line}, column {column}: {message}")]
    Parse {
        /// What was being read, e.g. `"vehicle description"`.
        source_name: &'static str,
        /// 1-based line of the offending text (0 when unknown).
        line: usize,
        /// 1-based column (0 when unknown).
        column: usize,
        /// The parser's message (names the field).
        message: String,
    },
    /// A numeric field is outside its physical domain.
    #[error("field `{field}` = {value}: {reason}")]
    InvalidField {
        /// Dotted path of the field in the description, e.g. `"front.air_spring.kz_n_per_m"`.
        field: String,
        /// The offending value (SI unit of the field).
        value: f64,
        /// Why it is rejected, e.g. `"must be positive"`.
        reason: &'static str,
    },
    /// A body's inertia tensor is not symmetric positive definite or violates the triangle
    /// inequalities of a real mass distribution.
    #[error("inertia of `{body}` is not physical: {reason}")]
    NonPhysicalInertia {
        /// Dotted path of the inertia field, e.g. `"car_body.inertia_kg_m2"`.
        body: String,
        /// Which test failed.
        reason: &'static str,
    },
    /// A tyre does not touch its surface at the nominal pose (or sits off its surface).
    #[error("tyre `{tyre}` does not touch its surface at the nominal pose: {reason}")]
    TyreNotTouching {
        /// Which tyre group, e.g. `"front.driving_wheel"`.
        tyre: String,
        /// The geometric reason, with numbers in m.
        reason: String,
    },
    /// A load-case name is not one of AW0–AW3.
    #[error("unknown load case `{name}` (expected AW0, AW1, AW2 or AW3)")]
    UnknownLoadCase {
        /// The name given.
        name: String,
    },
    /// A parameter name is not in the catalogue of docs/method.md §2.3.
    #[error("unknown parameter `{name}`{}", suggestion_text(suggestion))]
    UnknownParameter {
        /// The name given.
        name: String,
        /// The closest known name, if any is close.
        suggestion: Option<String>,
    },
    /// A parameter appears twice in a catalogue or correction list.
    #[error("parameter `{name}` is given more than once")]
    DuplicateParameter {
        /// The repeated name.
        name: String,
    },
    /// A catalogue entry disagrees with the built-in parameter table.
    #[error("catalogue entry `{name}`: {reason}")]
    CatalogueMismatch {
        /// The parameter's name.
        name: String,
        /// What disagrees.
        reason: String,
    },
    /// A correction exponent x (Eq. 21) is not finite.
    #[error("correction exponent for `{name}` is not finite: {x}")]
    NonFiniteCorrection {
        /// The parameter's name.
        name: String,
        /// The exponent given.
        x: f64,
    },
    /// The run diverged ("rollover"): a limit was exceeded, a bogie lost all tyre contact,
    /// or the state became non-finite.
    #[error("run diverged at t = {time_s} s: {cause}")]
    Diverged {
        /// Simulation time of detection, s.
        time_s: f64,
        /// What happened, with the quantity, its value and the limit.
        cause: String,
    },
    /// A tyre's parameters were rejected by monorail-tyre.
    #[error("tyre `{tyre}`: {source}")]
    Tyre {
        /// The tyre's name.
        tyre: String,
        /// The tyre crate's error.
        source: monorail_tyre::TyreError,
    },
    /// The guideway could not be generated (monorail-track).
    #[error("guideway: {0}")]
    Track(#[from] monorail_track::TrackError),
    /// The static equilibrium iteration did not converge.
    #[error(
        "static equilibrium not found after {iterations} Newton iterations (largest force \
         residual {max_force_residual_n} N, moment {max_moment_residual_n_m} N·m)"
    )]
    EquilibriumNotFound {
        /// Iterations made.
        iterations: usize,
        /// Largest force residual at the end, N.
        max_force_residual_n: f64,
        /// Largest moment residual at the end, N·m.
        max_moment_residual_n_m: f64,
    },
    /// The multibody engine reported an error (equilibrium, integration, modal analysis).
    #[error("multibody engine: {0}")]
    Dynamics(#[from] DynamicsError),
    /// A scenario file is invalid: its route (the message names the segment), speed profile,
    /// placement on the route or an override.
    #[error("scenario: line {line}: {message}")]
    Scenario {
        /// 1-based line of the offending table or field (0 when unknown).
        line: usize,
        /// What is wrong, naming the field (and the segment).
        message: String,
    },
}

fn suggestion_text(suggestion: &Option<String>) -> String {
    match suggestion {
        Some(name) => format!(" (did you mean `{name}`?)"),
        None => String::new(),
    }
}
