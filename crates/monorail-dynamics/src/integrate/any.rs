//! Run-time choice of integrator: one config enum and one integrator enum.

use crate::{
    DynamicsError, OdeSystem,
    integrate::{Dopri5, Dopri5Config, Integrator, Rk4, Rk4Config, Stats, TrBdf2, TrBdf2Config},
};

/// Which integrator to build, with its run options (e.g. parsed from a vehicle or study file).
#[derive(Debug, Clone, PartialEq)]
pub enum IntegratorConfig {
    /// Fixed-step [`Rk4`].
    Rk4(Rk4Config),
    /// Adaptive explicit [`Dopri5`].
    Dopri5(Dopri5Config),
    /// Adaptive implicit [`TrBdf2`].
    TrBdf2(TrBdf2Config),
}

/// One of the crate's integrators, chosen at run time; dispatches every [`Integrator`] method
/// with a `match` (no allocation after construction, no dynamic dispatch). Each is boxed so the
/// enum stays small whichever is chosen.
#[derive(Debug)]
pub enum AnyIntegrator {
    /// Fixed-step RK4.
    Rk4(Box<Rk4>),
    /// Adaptive DOPRI5.
    Dopri5(Box<Dopri5>),
    /// Adaptive implicit TR-BDF2.
    TrBdf2(Box<TrBdf2>),
}

impl AnyIntegrator {
    /// Builds the configured integrator for `n_states` states.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidSetting`] from the chosen integrator's constructor.
    pub fn new(n_states: usize, config: &IntegratorConfig) -> Result<Self, DynamicsError> {
        Ok(match config {
            IntegratorConfig::Rk4(c) => Self::Rk4(Box::new(Rk4::new(n_states, c)?)),
            IntegratorConfig::Dopri5(c) => Self::Dopri5(Box::new(Dopri5::new(n_states, c)?)),
            IntegratorConfig::TrBdf2(c) => Self::TrBdf2(Box::new(TrBdf2::new(n_states, c)?)),
        })
    }

    /// Short name for reports: `"rk4"`, `"dopri5"` or `"trbdf2"`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Rk4(_) => "rk4",
            Self::Dopri5(_) => "dopri5",
            Self::TrBdf2(_) => "trbdf2",
        }
    }
}

macro_rules! dispatch {
    ($self:ident, $inner:ident => $body:expr) => {
        match $self {
            AnyIntegrator::Rk4($inner) => $body,
            AnyIntegrator::Dopri5($inner) => $body,
            AnyIntegrator::TrBdf2($inner) => $body,
        }
    };
}

impl Integrator for AnyIntegrator {
    fn n_states(&self) -> usize {
        dispatch!(self, i => i.n_states())
    }

    fn reset<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        time_s: f64,
        y0: &[f64],
    ) -> Result<(), DynamicsError> {
        dispatch!(self, i => i.reset(sys, time_s, y0))
    }

    fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t_limit_s: f64,
    ) -> Result<(), DynamicsError> {
        dispatch!(self, i => i.step(sys, t_limit_s))
    }

    fn time_s(&self) -> f64 {
        dispatch!(self, i => i.time_s())
    }

    fn previous_time_s(&self) -> f64 {
        dispatch!(self, i => i.previous_time_s())
    }

    fn state(&self) -> &[f64] {
        dispatch!(self, i => i.state())
    }

    fn interpolate_into(&self, time_s: f64, out: &mut [f64]) {
        dispatch!(self, i => i.interpolate_into(time_s, out))
    }

    fn stats(&self) -> &Stats {
        dispatch!(self, i => i.stats())
    }

    fn last_step_s(&self) -> f64 {
        dispatch!(self, i => i.last_step_s())
    }
}
