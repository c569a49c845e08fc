//! The first-order ODE interface shared by every integrator and analysis in this crate.
//!
//! A model is a state vector `y` in one contiguous `&[f64]` and a right-hand side
//! `dy/dt = f(t, y)`. Integrators, static equilibrium and modal analysis only see this trait,
//! so they work for the multibody system, the vehicle and any user model alike.

/// A system of first-order ordinary differential equations `dy/dt = f(t, y)`.
///
/// `rhs` takes `&mut self` so that a model can keep scratch buffers and never allocate per call.
/// It must be a pure function of `(t, y)`: the scratch state may not carry information between
/// calls, or adaptive and implicit integrators (which evaluate trial points) give wrong results.
pub trait OdeSystem {
    /// Number of first-order states (length of `y`).
    fn n_states(&self) -> usize;

    /// Writes `f(t, y)` into `dydt` (same length as `y`). Time in s. Must not allocate.
    fn rhs(&mut self, time_s: f64, y: &[f64], dydt: &mut [f64]);

    /// Checks an accepted state for divergence (user limits on displacement, rotation, speed …).
    /// Called by integration drivers after each accepted step; non-finite states are detected by
    /// the driver itself. The default accepts every state.
    fn check_state(&self, _time_s: f64, _y: &[f64]) -> StateCheck {
        StateCheck::Ok
    }

    /// Writes the Jacobian `∂f/∂y` at `(time_s, y)` into `jac` (`n × n`, column `j` is the
    /// derivative with respect to `y_j`) and returns `true`, if the model provides one
    /// analytically. The default returns `false` and leaves `jac` untouched; the implicit
    /// integrator and linearisation then use finite differences. Must not allocate.
    fn jacobian(&mut self, _time_s: f64, _y: &[f64], _jac: faer::MatMut<'_, f64>) -> bool {
        false
    }
}

/// Outcome of [`OdeSystem::check_state`].
#[derive(Debug, Clone, PartialEq)]
pub enum StateCheck {
    /// The state is within all limits.
    Ok,
    /// A limit was exceeded.
    Diverged {
        /// Which quantity exceeded its limit, e.g. `"car-body roll"`.
        quantity: &'static str,
        /// Its value, in the quantity's SI unit.
        value: f64,
        /// The limit it exceeded, same unit.
        limit: f64,
    },
}
