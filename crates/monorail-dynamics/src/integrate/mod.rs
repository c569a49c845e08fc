//! Time integration of an [`OdeSystem`]: integrators behind one trait, and a driver.
//!
//! # Which integrator to use
//!
//! | integrator | kind | use it when |
//! |---|---|---|
//! | [`Rk4`] | explicit, fixed step, order 4 | the stiffest element is known, so a stable step follows from [`rk4_stable_step_s`]; cheapest per step (4 right-hand sides), fully predictable cost, bit-identical reruns. The default for optimisation runs. |
//! | [`Dopri5`] | explicit, adaptive, order 5(4) | accuracy matters more than predictable cost, or the stable step is not known; error control with `rel_tol`/`abs_tol`, FSAL (6 right-hand sides per step), dense output so sampling never shortens steps. Non-stiff problems only: on a stiff set it crawls at the stability limit (use `max_steps`/a wall-clock budget to bound it). |
//! | [`TrBdf2`] | implicit (L-stable SDIRK), adaptive, order 2(3) | stiff parameter sets: very stiff bushings or tyres next to soft suspension, where an explicit step would have to be orders of magnitude shorter than the motion of interest. Each step solves two nonlinear stage equations by simplified Newton with a finite-difference (or analytic) Jacobian and a faer LU; the Jacobian is reused across steps. Second order only, so for tight tolerances on non-stiff problems [`Dopri5`] is far cheaper; and each Newton iteration costs a right-hand side plus an `n × n` triangular solve, each refactorisation an LU, so it pays off only when the stiffness ratio is large (on a tumbling body with a 1e9 N/m joint it needs 12× fewer steps and 3× fewer right-hand sides than RK4 at its stable step; on a mildly stiff 100-state chain with a cheap right-hand side [`Dopri5`] is faster). |
//!
//! [`AnyIntegrator`], built from an [`IntegratorConfig`], picks one of them at run time (e.g.
//! from a configuration file) and dispatches with a `match`.
//!
//! Why TR-BDF2 rather than HHT-α, generalised-α or BDF2: [`OdeSystem`] is first order, for which
//! HHT-α and generalised-α (second-order structural forms `M q̈ = F`) would need the mass matrix
//! and a separate velocity/acceleration split that the interface does not expose. BDF2 is a
//! multistep method: variable steps need re-derived coefficients, it is not self-starting and a
//! rejected step disturbs its history. TR-BDF2 (Bank et al. 1985; Hosea & Shampine 1996,
//! "Analysis and implementation of TR-BDF2", Appl. Numer. Math. 20) is a one-step, L-stable,
//! stiffly accurate method whose two implicit stages share one iteration matrix `I − γ/2·h·J`,
//! with an embedded third-order error estimate and a cubic Hermite dense output. It damps the
//! unresolved stiff modes (L-stability) rather than keeping them ringing as the trapezoidal rule
//! would.
//!
//! # The driver
//!
//! [`integrate`] runs an integrator from `t0` to `t_end` and hands the solution at the fixed
//! output times `t0 + k·Δt` (exactly that expression, independent of the step size) to a
//! caller's [`Sink`]. The sink receives `&mut` the system too, so it can evaluate the
//! right-hand side (e.g. accelerations at sensor points) at the output points. Every accepted
//! step is checked: a non-finite state gives [`DynamicsError::NonFiniteState`],
//! [`OdeSystem::check_state`] gives [`DynamicsError::StateLimitExceeded`], and an optional
//! wall-clock budget and step count bound the run. Nothing allocates per step: every work
//! buffer belongs to the integrator and is sized at construction.

mod any;
mod dopri5;
mod rk4;
mod stability;
mod trbdf2;

#[cfg(test)]
mod tests;

pub use self::{
    any::{AnyIntegrator, IntegratorConfig},
    dopri5::{Dopri5, Dopri5Config},
    rk4::{Rk4, Rk4Config},
    stability::{RK4_STABILITY_RADIUS, oscillator_max_eigenvalue_rad_per_s, rk4_stable_step_s},
    trbdf2::{TrBdf2, TrBdf2Config},
};

use std::time::{Duration, Instant};

use crate::{DynamicsError, OdeSystem, StateCheck};

/// Work counters of an integrator since its last [`Integrator::reset`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (error test failed, or Newton did not converge).
    pub rejected_steps: u64,
    /// Right-hand-side evaluations made by the integrator (including those for Jacobians and
    /// the initial step-size guess; not those made by a [`Sink`]).
    pub rhs_evals: u64,
    /// Jacobian evaluations (finite-difference or analytic).
    pub jacobian_evals: u64,
    /// LU factorisations of the Newton iteration matrix.
    pub lu_factorisations: u64,
    /// Newton iterations (linear solves) over all stages.
    pub newton_iterations: u64,
    /// Newton solves that failed to converge (each causes a retry or a step reduction).
    pub newton_failures: u64,
}

/// A one-step time integrator that owns its state, work buffers and statistics.
///
/// Protocol: [`reset`](Integrator::reset) at `(t0, y0)`, then repeated
/// [`step`](Integrator::step)s; after each step the solution on the last step interval
/// `[previous_time_s, time_s]` is available through
/// [`interpolate_into`](Integrator::interpolate_into). Implementations allocate nothing after
/// construction. [`integrate`] is the usual way to drive one.
pub trait Integrator {
    /// Number of states the integrator was built for.
    fn n_states(&self) -> usize;

    /// Starts a new run at time `time_s` (s) with state `y0`, clearing the statistics.
    ///
    /// # Errors
    /// [`DynamicsError::StateLength`] if `y0` or the system has the wrong length,
    /// [`DynamicsError::NonFiniteState`] if `y0` or `f(t0, y0)` is not finite.
    fn reset<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        time_s: f64,
        y0: &[f64],
    ) -> Result<(), DynamicsError>;

    /// Advances by one accepted step, never past `t_limit_s` (s); adaptive integrators shorten
    /// the step to land on it exactly.
    ///
    /// # Errors
    /// [`DynamicsError::StepSizeTooSmall`] when error control or Newton failures push the step
    /// below its minimum; [`DynamicsError::NonFiniteState`] when the proposed state is not
    /// finite for a fixed-step integrator.
    fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t_limit_s: f64,
    ) -> Result<(), DynamicsError>;

    /// Time of the current state, s.
    fn time_s(&self) -> f64;

    /// Start time of the last accepted step, s (equals [`time_s`](Integrator::time_s) right
    /// after a reset).
    fn previous_time_s(&self) -> f64;

    /// The current state.
    fn state(&self) -> &[f64];

    /// Writes the solution at `time_s` (within the last step interval) into `out`, using the
    /// integrator's continuous extension (dense output). Times slightly outside the interval
    /// are extrapolated by the same polynomial.
    fn interpolate_into(&self, time_s: f64, out: &mut [f64]);

    /// Work counters since the last reset.
    fn stats(&self) -> &Stats;

    /// Size of the last accepted step, s (0 right after a reset).
    fn last_step_s(&self) -> f64;
}

/// Receives the solution at the output times of [`integrate`].
///
/// The system is passed mutably so the sink can evaluate `rhs` (accelerations, forces) at the
/// output point with the system's own scratch buffers. Closures `FnMut(&mut S, f64, &[f64])`
/// implement this trait.
pub trait Sink<S: ?Sized> {
    /// Called once per output time, in increasing time order, with time in s and the state.
    fn record(&mut self, sys: &mut S, time_s: f64, y: &[f64]);
}

impl<S: ?Sized, F: FnMut(&mut S, f64, &[f64])> Sink<S> for F {
    fn record(&mut self, sys: &mut S, time_s: f64, y: &[f64]) {
        self(sys, time_s, y);
    }
}

/// Run options of [`integrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct IntegrateConfig {
    /// Start time, s.
    pub t_start_s: f64,
    /// End time, s (`> t_start_s`).
    pub t_end_s: f64,
    /// Output interval, s: the sink sees `t_start_s + k·output_interval_s` for
    /// `k = 0, 1, …` up to `t_end_s`.
    pub output_interval_s: f64,
    /// Optional wall-clock budget for the whole run; exceeding it returns
    /// [`DynamicsError::WallClockBudgetExceeded`].
    pub wall_clock_budget: Option<Duration>,
    /// Optional cap on accepted plus rejected steps; exceeding it returns
    /// [`DynamicsError::TooManySteps`].
    pub max_steps: Option<u64>,
}

/// What [`integrate`] reports after a successful run.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegrateReport {
    /// The integrator's work counters for the run.
    pub stats: Stats,
    /// Number of output points delivered to the sink.
    pub n_outputs: u64,
    /// Time reached, s (equals `t_end_s`).
    pub time_s: f64,
    /// Smallest accepted step, s.
    pub min_step_s: f64,
    /// Largest accepted step, s.
    pub max_step_s: f64,
}

/// How many wall-clock checks to skip between reading the clock (reading it costs ~20 ns; a
/// step of a small system costs about as much, so the clock is read every 16 steps).
const CLOCK_CHECK_EVERY: u64 = 16;

/// Integrates `sys` from `config.t_start_s` (state `y0`) to `config.t_end_s`, delivering the
/// state at the fixed output times to `sink`. Returns the work statistics.
///
/// After every accepted step the state is checked for non-finite entries and against
/// [`OdeSystem::check_state`]; the run stops at once with an error carrying the time and the
/// reason. The final state is available from `integrator.state()` afterwards.
///
/// Allocates one output buffer of `n_states` per call; nothing per step.
///
/// # Errors
/// [`DynamicsError::InvalidSetting`] for a bad config; every error of [`Integrator::reset`] and
/// [`Integrator::step`]; [`DynamicsError::NonFiniteState`], [`DynamicsError::StateLimitExceeded`],
/// [`DynamicsError::WallClockBudgetExceeded`] and [`DynamicsError::TooManySteps`] as above.
pub fn integrate<S, I, K>(
    sys: &mut S,
    integrator: &mut I,
    y0: &[f64],
    config: &IntegrateConfig,
    sink: &mut K,
) -> Result<IntegrateReport, DynamicsError>
where
    S: OdeSystem + ?Sized,
    I: Integrator,
    K: Sink<S> + ?Sized,
{
    validate_config(config)?;
    let started = Instant::now();
    let t0 = config.t_start_s;
    let t_end = config.t_end_s;
    let dt_out = config.output_interval_s;
    // Number of output points: k·Δt ≤ t_end − t0, with a relative slack of 1e-9 so that an end
    // time that is a multiple of Δt in decimal (e.g. 10 s at 0.001 s) yields its last point.
    let span = t_end - t0;
    let n_outputs = ((span / dt_out) * (1.0 + 1e-9)).floor() as u64 + 1;
    let output_time = |k: u64| -> f64 { (t0 + k as f64 * dt_out).min(t_end) };

    integrator.reset(sys, t0, y0)?;
    check_accepted(sys, t0, integrator.state())?;
    let mut out = vec![0.0; integrator.n_states()];
    sink.record(sys, t0, integrator.state());
    let mut next_out = 1_u64;
    let mut min_step_s = f64::INFINITY;
    let mut max_step_s = 0.0_f64;
    let mut steps_since_clock = 0_u64;

    while integrator.time_s() < t_end {
        integrator.step(sys, t_end)?;
        let t = integrator.time_s();
        check_accepted(sys, t, integrator.state())?;
        let h = integrator.last_step_s();
        min_step_s = min_step_s.min(h);
        max_step_s = max_step_s.max(h);

        while next_out < n_outputs {
            let t_out = output_time(next_out);
            if t_out > t {
                break;
            }
            if t_out == t {
                sink.record(sys, t_out, integrator.state());
            } else {
                integrator.interpolate_into(t_out, &mut out);
                sink.record(sys, t_out, &out);
            }
            next_out += 1;
        }

        let stats = integrator.stats();
        if let Some(max_steps) = config.max_steps
            && stats.steps + stats.rejected_steps >= max_steps
            && t < t_end
        {
            return Err(DynamicsError::TooManySteps { time_s: t, max_steps });
        }
        if let Some(budget) = config.wall_clock_budget {
            steps_since_clock += 1;
            if steps_since_clock >= CLOCK_CHECK_EVERY {
                steps_since_clock = 0;
                let elapsed = started.elapsed();
                if elapsed > budget {
                    return Err(DynamicsError::WallClockBudgetExceeded {
                        time_s: t,
                        elapsed_s: elapsed.as_secs_f64(),
                        budget_s: budget.as_secs_f64(),
                    });
                }
            }
        }
    }
    // Output points lost to rounding at the very end (t_out == t_end after the min above).
    while next_out < n_outputs {
        let t_out = output_time(next_out);
        integrator.interpolate_into(t_out, &mut out);
        sink.record(sys, t_out, &out);
        next_out += 1;
    }

    Ok(IntegrateReport {
        stats: *integrator.stats(),
        n_outputs,
        time_s: integrator.time_s(),
        min_step_s: if min_step_s.is_finite() { min_step_s } else { 0.0 },
        max_step_s,
    })
}

fn validate_config(config: &IntegrateConfig) -> Result<(), DynamicsError> {
    if !config.t_start_s.is_finite() {
        return Err(invalid("t_start_s", config.t_start_s, "finite"));
    }
    if !(config.t_end_s.is_finite() && config.t_end_s > config.t_start_s) {
        return Err(invalid("t_end_s", config.t_end_s, "finite and greater than t_start_s"));
    }
    if !(config.output_interval_s.is_finite() && config.output_interval_s > 0.0) {
        return Err(invalid("output_interval_s", config.output_interval_s, "positive and finite"));
    }
    Ok(())
}

/// Checks an accepted state: finite, then the system's own limits.
fn check_accepted<S: OdeSystem + ?Sized>(
    sys: &S,
    time_s: f64,
    y: &[f64],
) -> Result<(), DynamicsError> {
    if let Some(state_idx) = first_non_finite(y) {
        return Err(DynamicsError::NonFiniteState { time_s, state_idx });
    }
    match sys.check_state(time_s, y) {
        StateCheck::Ok => Ok(()),
        StateCheck::Diverged { quantity, value, limit } => {
            Err(DynamicsError::StateLimitExceeded { time_s, quantity, value, limit })
        }
    }
}

/// Index of the first NaN or infinite entry, if any.
pub(crate) fn first_non_finite(y: &[f64]) -> Option<usize> {
    y.iter().position(|v| !v.is_finite())
}

/// Shorthand for [`DynamicsError::InvalidSetting`].
pub(crate) fn invalid(field: &'static str, value: f64, requirement: &'static str) -> DynamicsError {
    DynamicsError::InvalidSetting { field, value, requirement }
}

/// Checks that a system and an initial state match the integrator's size.
pub(crate) fn check_lengths<S: OdeSystem + ?Sized>(
    n_states: usize,
    sys: &S,
    y0: &[f64],
) -> Result<(), DynamicsError> {
    if sys.n_states() != n_states {
        return Err(DynamicsError::StateLength { expected: n_states, got: sys.n_states() });
    }
    if y0.len() != n_states {
        return Err(DynamicsError::StateLength { expected: n_states, got: y0.len() });
    }
    Ok(())
}

/// Weighted RMS norm used by the adaptive integrators' error control (Hairer, Nørsett & Wanner,
/// *Solving ODEs I*, Eq. II.4.11): `sqrt(mean((e_i / (atol + rtol·max(|a_i|, |b_i|)))²))`.
pub(crate) fn error_norm(err: &[f64], a: &[f64], b: &[f64], rel_tol: f64, abs_tol: f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..err.len() {
        let scale = abs_tol + rel_tol * a[i].abs().max(b[i].abs());
        let r = err[i] / scale;
        sum += r * r;
    }
    (sum / err.len().max(1) as f64).sqrt()
}
