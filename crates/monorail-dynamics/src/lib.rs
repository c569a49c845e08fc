//! Rigid multibody engine and suspended-monorail vehicle model.
//!
//! The generic core (bodies, markers, force elements, integrators, equilibrium, modal analysis)
//! knows nothing about monorails; the vehicle module builds the SAFEGE car on top of it.
//! All quantities are SI (m, kg, s, N, rad).

mod error;
mod integrate;
mod linearise;
mod ode;
pub mod vehicle;

pub use crate::{
    error::DynamicsError,
    integrate::{
        Dopri5, Dopri5Config, IntegrateConfig, IntegrateReport, Integrator, RK4_STABILITY_RADIUS,
        Rk4, Rk4Config, Sink, Stats, TrBdf2, TrBdf2Config, integrate,
        oscillator_max_eigenvalue_rad_per_s, rk4_stable_step_s,
    },
    linearise::{FdJacobian, FdScheme, Mode, ModeKind, jacobian_fd, modes_of},
    ode::{OdeSystem, StateCheck},
};
