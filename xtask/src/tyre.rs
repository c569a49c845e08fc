//! `cargo xtask tyre`: characteristic curves of one tyre (F_x vs s_x and F_y vs slip angle at
//! several radial loads, F_r vs deflection) as a CSV and SVG plots.
//!
//! Outputs in `OUT` (default `out/tyre`):
//! - `tyre_curves.csv`: one header row, then equal-length columns `sx`, `fx_n@fz=<F>N` per load,
//!   `slip_angle_rad`, `fy_n@fz=<F>N` per load, `deflection_m`, `fz_n` (static: δ̇ = 0).
//! - `tyre_fx.svg`, `tyre_fy.svg`, `tyre_fz.svg`: the three families.
//! - `tyre_params.json`: the parameters (and lateral law) the curves used.
//!
//! The physics is `monorail_tyre::Tyre::forces_from_slip` and `Tyre::radial_force`; this module
//! only chooses the sample points and writes files.

use std::path::{Path, PathBuf};

use anyhow::Context;
use monorail_tyre as tyre;

use crate::{
    output::{input_error, write_csv_columns, write_json},
    plot::{LineChart, Series},
};

#[cfg(test)]
mod tests;

/// Number of sample points per curve.
const N_POINTS: usize = 201;

/// Default radial loads, N: light, half and full (AW3 ≈ 35 kN per running tyre, docs/method.md §11.3).
const DEFAULT_LOADS_N: [f64; 3] = [10_000.0, 20_000.0, 35_000.0];

/// Lateral force law on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(crate) enum LawArg {
    /// Standard Fiala, μF(1 − H³): slope C_α at zero slip.
    Fiala,
    /// The paper's Eq. (14), μF(1 − h²): slope (2/3)·C_α at zero slip.
    Paper,
}

/// Flags of `cargo xtask tyre`.
#[derive(Debug, clap::Args)]
pub(crate) struct TyreArgs {
    /// Radial load in N for the F_x and F_y curves; repeat for several loads
    /// [default: 10000, 20000, 35000].
    #[arg(long = "fz", value_name = "N", allow_hyphen_values = true)]
    fz: Vec<f64>,
    /// Lateral force law; overrides `lateral_law` in the parameter file [default: fiala].
    #[arg(long, value_enum)]
    law: Option<LawArg>,
    /// Tyre parameters (`monorail_tyre::TyreParams` in TOML) [default: the SAFEGE driving tyre].
    #[arg(long, value_name = "FILE.toml")]
    params: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "out/tyre")]
    out: PathBuf,
}

/// Reads and validates tyre parameters from a TOML file; every failure is bad input (exit 2)
/// and names the file (and, from serde or the validator, the field).
fn read_params(path: &Path) -> anyhow::Result<tyre::TyreParams> {
    let text = crate::pipeline::input::read_text(path)?;
    let params: tyre::TyreParams = toml::from_str(&text)
        .map_err(|err| input_error(format!("parsing {}: {err}", path.display())))?;
    params.validate().map_err(|err| {
        let line = field_line(&text, err.field())
            .map_or_else(String::new, |line_no| format!(", line {line_no}"));
        input_error(format!("{}{line}: {err}", path.display()))
    })?;
    Ok(params)
}

/// The 1-based line on which a key (the last segment of a dotted field path) is assigned, if
/// any (also inside inline tables): for pointing at a value that parsed but failed validation.
fn field_line(text: &str, field: &str) -> Option<usize> {
    let key = field.rsplit('.').next().unwrap_or(field);
    let is_ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let assigns_key = |line: &str| {
        line.match_indices(key).any(|(idx, _)| {
            let before_ok = !line[..idx].chars().next_back().is_some_and(is_ident);
            before_ok && line[idx + key.len()..].trim_start().starts_with('=')
        })
    };
    text.lines().position(assigns_key).map(|idx| idx + 1)
}

/// `a, a + step, …, b` with `n` points.
fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    let step = (b - a) / (n - 1) as f64;
    (0..n).map(|idx| a + step * idx as f64).collect()
}

/// One plot series per radial load.
fn load_series<'a>(loads_n: &[f64], points: &'a [Vec<(f64, f64)>]) -> Vec<Series<'a>> {
    loads_n
        .iter()
        .zip(points)
        .map(|(load_n, pts)| Series { name: format!("Fz = {load_n} N"), points: pts })
        .collect()
}

/// Runs `cargo xtask tyre`.
pub(crate) fn run(args: TyreArgs) -> anyhow::Result<()> {
    let mut params = match &args.params {
        Some(path) => read_params(path)?,
        None => tyre::TyreParams::safege_driving_wheel(),
    };
    if let Some(law) = args.law {
        params.lateral_law = match law {
            LawArg::Fiala => tyre::LateralLaw::Fiala,
            LawArg::Paper => tyre::LateralLaw::Paper,
        };
    }
    let tyre = tyre::Tyre::new(params).map_err(|err| input_error(format!("{err}")))?;
    let loads_n: Vec<f64> = if args.fz.is_empty() { DEFAULT_LOADS_N.to_vec() } else { args.fz };
    for &load_n in &loads_n {
        if !(load_n.is_finite() && load_n > 0.0) {
            return Err(input_error(format!("--fz must be a positive load in N, got {load_n}")));
        }
    }
    let max_load_n = loads_n.iter().copied().fold(0.0, f64::max);

    // Sample ranges from the largest load at static friction: ±4 s* for s_x, ±1.5 α* for α
    // (standard law's saturation angle; the paper law saturates at the same slip), and
    // deflections from −10 % to 150 % of the static deflection under the largest load.
    let mu_load_n = params.static_friction * max_load_n;
    let critical_slip = mu_load_n / (2.0 * params.longitudinal_slip_stiffness_n);
    let critical_angle_rad =
        (3.0 * mu_load_n / tyre.cornering_stiffness_n_per_rad(max_load_n)).atan();
    let static_deflection_m = max_load_n / params.radial_stiffness_n_per_m;
    let sx = linspace(-4.0 * critical_slip, 4.0 * critical_slip, N_POINTS);
    let angles_rad = linspace(
        -(1.5 * critical_angle_rad).min(1.5),
        (1.5 * critical_angle_rad).min(1.5),
        N_POINTS,
    );
    let deflections_m = linspace(-0.1 * static_deflection_m, 1.5 * static_deflection_m, N_POINTS);

    let mut header = vec!["sx".to_string()];
    let mut columns = vec![sx.clone()];
    let mut fx_columns = Vec::with_capacity(loads_n.len());
    let mut fy_columns = Vec::with_capacity(loads_n.len());
    for &load_n in &loads_n {
        let fx: Vec<f64> = sx
            .iter()
            .map(|&s| tyre.forces_from_slip(tyre::Slip { sx: s, sy: 0.0 }, load_n).rolling_force_n)
            .collect();
        let fy: Vec<f64> = angles_rad
            .iter()
            .map(|&a| {
                tyre.forces_from_slip(tyre::Slip { sx: 0.0, sy: a.tan() }, load_n).axial_force_n
            })
            .collect();
        fx_columns.push(fx);
        fy_columns.push(fy);
    }
    for (load_n, fx) in loads_n.iter().zip(&fx_columns) {
        header.push(format!("fx_n@fz={load_n}N"));
        columns.push(fx.clone());
    }
    header.push("slip_angle_rad".to_string());
    columns.push(angles_rad.clone());
    for (load_n, fy) in loads_n.iter().zip(&fy_columns) {
        header.push(format!("fy_n@fz={load_n}N"));
        columns.push(fy.clone());
    }
    let fz: Vec<f64> = deflections_m.iter().map(|&d| tyre.radial_force(d, 0.0)).collect();
    header.push("deflection_m".to_string());
    columns.push(deflections_m.clone());
    header.push("fz_n".to_string());
    columns.push(fz.clone());

    // Nothing non-finite is written: a load far outside the model's range (say 1e300 N)
    // overflows the slip or deflection grid.
    for (name, column) in header.iter().zip(&columns) {
        if let Some(value) = column.iter().find(|v| !v.is_finite()) {
            return Err(input_error(format!(
                "--fz: the largest load {max_load_n} N drives the tyre model out of its range \
                 (column {name} holds {value}); give loads within the tyre's working range"
            )));
        }
    }
    let out = &args.out;
    let _lock = crate::output::lock_output_dir(out, "--out")?;
    write_csv_columns(&out.join("tyre_curves.csv"), &header, &columns)?;
    write_json(&out.join("tyre_params.json"), &params)?;

    let law_name = match params.lateral_law {
        tyre::LateralLaw::Fiala => "standard Fiala 1 − H³",
        tyre::LateralLaw::Paper => "paper Eq. (14) 1 − h²",
    };
    let zip = |x: &[f64], y: &[f64]| -> Vec<(f64, f64)> {
        x.iter().copied().zip(y.iter().copied()).collect()
    };
    let fx_points: Vec<Vec<(f64, f64)>> = fx_columns.iter().map(|fx| zip(&sx, fx)).collect();
    let fy_points: Vec<Vec<(f64, f64)>> =
        fy_columns.iter().map(|fy| zip(&angles_rad, fy)).collect();
    LineChart {
        title: "Longitudinal force (Fiala, Eq. 9)",
        x_label: "longitudinal slip sx (-)",
        y_label: "Fx (N)",
        log_x: false,
        log_y: false,
        series: load_series(&loads_n, &fx_points),
    }
    .write_svg(&out.join("tyre_fx.svg"))?;
    let fy_title = format!("Lateral force ({law_name})");
    LineChart {
        title: &fy_title,
        x_label: "slip angle (rad)",
        y_label: "Fy (N)",
        log_x: false,
        log_y: false,
        series: load_series(&loads_n, &fy_points),
    }
    .write_svg(&out.join("tyre_fy.svg"))?;
    let fz_points = zip(&deflections_m, &fz);
    LineChart {
        title: "Radial force (Eq. 8, static)",
        x_label: "deflection (m)",
        y_label: "Fz (N)",
        log_x: false,
        log_y: false,
        series: vec![Series { name: "Fz".to_string(), points: &fz_points }],
    }
    .write_svg(&out.join("tyre_fz.svg"))
    .context("writing the radial-force plot")?;
    println!(
        "wrote tyre_curves.csv, tyre_fx.svg, tyre_fy.svg, tyre_fz.svg, tyre_params.json to {}",
        out.display()
    );
    Ok(())
}
