//! Multi-start parallel simulated annealing (MSSA) and a real-coded GA for bounded,
//! batch-evaluated, fallible objectives.
//!
//! This crate is the optimiser of the monorail pipeline (paper Eqs. 51–72), written as a general
//! bounded minimiser: it knows nothing about vehicles and depends on no other monorail crate.
//!
//! TODO manual.

mod bounds;
mod config;
mod error;
mod functions;
mod ga;
mod mssa;
mod observer;
mod problem;
mod report;
mod rng;
mod serde_float;
mod starts;
#[cfg(test)]
mod tests;

pub use crate::{
    bounds::Bounds,
    config::{
        Boundary, FinalTemperature, InitialTemperature, MssaConfig, Neighbourhood, Preset,
        Stagnation, StartDesign, StepConfig, StepDistribution,
    },
    error::AnnealError,
    functions::{EQ50_MINIMUM, TestFunction, TestProblem},
    ga::{GaConfig, GaReport, GenerationRecord, minimise_ga},
    mssa::{MssaState, minimise, resume},
    observer::{InvalidPoint, NewBest, NoopObserver, Observer},
    problem::{Failure, FnProblem, Parallelism, Problem},
    report::{ChainLevelRecord, ChainReport, EvaluationStats, LevelRecord, MssaReport, StopReason},
};
