//! `cargo xtask <command>`: the monorail pipelines (see the README and `docs/`).
//!
//! This crate is thin on purpose: it parses flags and files, calls the library crates, and
//! writes results. All physics and numerics live in `crates/`. It follows the
//! [cargo-xtask](https://github.com/matklad/cargo-xtask) convention; the alias is in
//! `.cargo/config.toml` and builds in release mode.
//!
//! Exit codes: 0 success, 2 bad input (flags, files, parameter names, bounds, resource limits,
//! a busy output directory), 130 stopped by Ctrl-C / SIGTERM (optimise: after its checkpoint),
//! 1 any other failure.

mod anneal;
mod calibrate;
mod compare;
mod evaluate;
mod export;
mod interrupt;
mod limits;
mod modes;
mod optimise;
mod output;
mod pipeline;
mod plot;
mod report;
mod sensitivity;
mod simulate;
mod sperling;
mod track;
mod tyre;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// The allocator (see Cargo.toml: per-thread heaps that keep freed pages).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Simulate suspended-monorail vehicles and optimise their suspension and tyre parameters.
#[derive(Debug, Parser)]
#[command(name = "cargo xtask", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Resource limits (global flags, see docs/pipelines.md "Limits").
    #[command(flatten)]
    limits: limits::LimitArgs,
}

/// The pipelines, one module each.
#[derive(Debug, Subcommand)]
enum Command {
    /// Minimise a test function (Eq. 50, Rastrigin, …) with MSSA, SA or the GA; print JSON.
    Anneal(anneal::AnnealArgs),
    /// The paper's SA-versus-GA comparison on Eq. (50): time and evaluations to target.
    CompareSaGa(compare::CompareArgs),
    /// The vehicle objective as a black box: parameter vectors in, ob, g and margins out.
    Evaluate(evaluate::EvaluateArgs),
    /// Synthesise a four-rail guideway from its irregularity spectra; check it by Welch PSD.
    Track(track::TrackArgs),
    /// The digital twin: fit parameters to measured Sperling indices (paper Figs. 6-7).
    Calibrate(calibrate::CalibrateArgs),
    /// The modal table of a vehicle (Hz, damping, dominant DOF) as CSV.
    Modes(modes::ModesArgs),
    /// The assembled vehicle at equilibrium as neutral JSON, for other multibody codes.
    Export(export::ExportArgs),
    /// The main job: baseline, Sobol selection, MSSA over the selected parameters (Eq. 37).
    Optimise(optimise::OptimiseArgs),
    /// Rebuild report.html, the one-page summary, from a finished output directory.
    Report(report::ReportArgs),
    /// One vehicle run: metrics.json (every metric); with --timeseries timeseries.csv and plots.
    Simulate(simulate::SimulateArgs),
    /// Sobol' global sensitivity analysis: indices, ranking and top-k selection (Fig. 9).
    Sensitivity(sensitivity::SensitivityArgs),
    /// Sperling index (GB/T 5599-2019) and ISO 2631-1 r.m.s. of accelerometer CSV columns.
    Sperling(sperling::SperlingArgs),
    /// Characteristic curves of a tyre: Fx vs sx, Fy vs slip angle, Fz vs deflection.
    Tyre(tyre::TyreArgs),
}

impl Command {
    /// The command's name, as typed.
    fn name(&self) -> &'static str {
        match self {
            Command::Anneal(_) => "anneal",
            Command::CompareSaGa(_) => "compare-sa-ga",
            Command::Evaluate(_) => "evaluate",
            Command::Track(_) => "track",
            Command::Calibrate(_) => "calibrate",
            Command::Modes(_) => "modes",
            Command::Export(_) => "export",
            Command::Optimise(_) => "optimise",
            Command::Report(_) => "report",
            Command::Simulate(_) => "simulate",
            Command::Sensitivity(_) => "sensitivity",
            Command::Sperling(_) => "sperling",
            Command::Tyre(_) => "tyre",
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    interrupt::install(cli.command.name());
    let res: anyhow::Result<()> = limits::install(&cli.limits).and_then(|()| match cli.command {
        Command::Anneal(args) => anneal::run(args),
        Command::CompareSaGa(args) => compare::run(args),
        Command::Evaluate(args) => evaluate::run(args),
        Command::Track(args) => track::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Modes(args) => modes::run(args),
        Command::Export(args) => export::run(args),
        Command::Optimise(args) => optimise::run(args),
        Command::Report(args) => report::run(args),
        Command::Sensitivity(args) => sensitivity::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Sperling(args) => sperling::run(args),
        Command::Tyre(args) => tyre::run(args),
    });
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            if output::is_interrupted(&err) {
                ExitCode::from(interrupt::EXIT_CODE)
            } else if output::is_input_error(&err) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
