//! Rigid multibody engine and suspended-monorail vehicle model.
//!
//! The generic core (bodies, markers, force elements, integrators, equilibrium, modal analysis)
//! knows nothing about monorails; the vehicle module builds the SAFEGE car on top of it.
//! All quantities are SI (m, kg, s, N, rad).

mod error;
mod ode;
pub mod vehicle;

pub use crate::{
    error::DynamicsError,
    ode::{OdeSystem, StateCheck},
};
