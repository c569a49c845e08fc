//! `cargo xtask modes`: the modal table of a vehicle at static equilibrium.
//!
//! The vehicle is linearised at its equilibrium at the running speed (the tyres' slip forces
//! act as the velocity-proportional forces they are); see `monorail_vehicle` for the
//! method. Writes to `OUT` (default `out/modes`):
//! - `car_body_modes.csv`: the car-body modes (sway/pendulum, roll, bounce, pitch, yaw, …):
//!   `label,natural_frequency_hz,damped_frequency_hz,damping_ratio,dominant_dof,car_body_share,
//!   mode_index`;
//! - `modes.csv`: every oscillatory mode of the vehicle: `mode_index,natural_frequency_hz,
//!   damped_frequency_hz,damping_ratio,dominant_body,dominant_dof,dominant_share,
//!   car_body_share`.
//!
//! and prints the car-body table.

use std::{fmt::Write as _, path::PathBuf};

use anyhow::Context;
use monorail_dynamics::ModeDof;
use monorail_vehicle::VehicleModel;

use crate::{
    output::write_atomic,
    pipeline::{input, progress::Progress, tables::csv_field},
};

/// Flags of `cargo xtask modes`.
#[derive(Debug, clap::Args)]
pub(crate) struct ModesArgs {
    /// Vehicle description (TOML) [default: the embedded default vehicle].
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// Passenger load case AW0, AW1, AW2 or AW3 [default: the file's payload.load_case].
    #[arg(long, value_name = "CASE")]
    load_case: Option<monorail_vehicle::LoadCase>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "out/modes")]
    out: PathBuf,
    /// Only warnings on stderr.
    #[arg(long)]
    quiet: bool,
}

/// Runs `cargo xtask modes`.
pub(crate) fn run(args: ModesArgs) -> anyhow::Result<()> {
    let _progress = Progress::init(args.quiet);
    let (description, source) =
        input::load_one_vehicle("modes", args.vehicle.as_deref(), args.load_case)?;
    let _lock = crate::output::lock_output_dir(&args.out, "--out")?;
    // Every failure here comes from the description: bad input naming it.
    let bad = |err: monorail_vehicle::VehicleError| {
        crate::output::input_error(format!("{source}: {err}"))
    };
    let mut model = VehicleModel::new(&description).map_err(bad)?;
    let modal = model.modal_analysis().map_err(bad)?;
    let car_idx = model.car_body().free_index().context("the car body is not a free body")?;
    let body_name = |id| {
        model
            .bodies()
            .iter()
            .find(|b| b.id == id)
            .map_or_else(|| format!("{id:?}"), |b| b.name.clone())
    };

    let mut car = String::from(
        "label,natural_frequency_hz,damped_frequency_hz,damping_ratio,dominant_dof,\
         car_body_share,mode_index\n",
    );
    for m in &modal.car_body_modes {
        let _ = writeln!(
            car,
            "{},{},{},{},{},{},{}",
            csv_field(m.label),
            m.natural_frequency_hz,
            m.damped_frequency_hz,
            m.damping_ratio,
            m.dominant_dof.name(),
            m.car_body_share,
            m.mode_index
        );
    }
    let mut all = String::from(
        "mode_index,natural_frequency_hz,damped_frequency_hz,damping_ratio,dominant_body,\
         dominant_dof,dominant_share,car_body_share\n",
    );
    for (idx, m) in modal.report.modes.iter().enumerate().filter(|(_, m)| m.oscillatory) {
        let (body, dof) = match m.dominant {
            ModeDof::Body { body, dof } => (body_name(body), dof.name().to_owned()),
            ModeDof::Extra { index } => ("extra states".to_owned(), format!("extra[{index}]")),
        };
        let car_share: f64 =
            m.shares.get(6 * car_idx..6 * car_idx + 6).map_or(0.0, |s| s.iter().sum());
        let _ = writeln!(
            all,
            "{idx},{},{},{},{},{dof},{},{car_share}",
            m.natural_frequency_hz,
            m.damped_frequency_hz,
            m.damping_ratio,
            csv_field(&body),
            m.dominant_share
        );
    }
    write_atomic(&args.out.join("car_body_modes.csv"), car.as_bytes())?;
    write_atomic(&args.out.join("modes.csv"), all.as_bytes())?;
    println!(
        "{:<26} {:>10} {:>10} {:>9} {:>6}",
        "car-body mode", "f_n, Hz", "f_d, Hz", "zeta", "dof"
    );
    for m in &modal.car_body_modes {
        println!(
            "{:<26} {:>10.3} {:>10.3} {:>9.3} {:>6}",
            m.label,
            m.natural_frequency_hz,
            m.damped_frequency_hz,
            m.damping_ratio,
            m.dominant_dof.name()
        );
    }
    println!(
        "{} oscillatory modes in all; results in {}",
        modal.report.modes.iter().filter(|m| m.oscillatory).count(),
        args.out.display()
    );
    Ok(())
}
