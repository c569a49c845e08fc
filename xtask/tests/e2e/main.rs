//! End-to-end tests of the vehicle pipelines: the built `xtask` binary is run on tiny budgets
//! and short simulations, and its output files are checked.

mod anneal;
mod bad_input;
mod calibrate;
mod evaluate;
mod hostile;
mod interrupt;
mod modes_and_fixtures;
mod optimise;
mod report;
mod sensitivity;
mod support;
