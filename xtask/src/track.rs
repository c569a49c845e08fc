//! `cargo xtask track`: synthesise a four-rail guideway from its irregularity spectra, write the
//! profiles, and check them against their targets with a Welch PSD estimate.
//!
//! Outputs in `OUT` (default `out/track`):
//! - `irregularity.csv`: `x_m,left_guide_m,right_guide_m,left_running_m,right_running_m`, one
//!   row per grid point (side walls: displacement in +y; running surfaces: in +z; m).
//! - `psd.csv`: `wavenumber_rad_per_m,target,left_guide,right_guide,left_running,right_running`,
//!   one-sided densities in m²/(rad/m) at the Welch bins inside the band(s). `target` is the
//!   left running surface's target; for every rail whose target differs from it (by default
//!   the two side walls, which use the alignment spectrum) a column `target_<rail>` follows.
//! - `psd.svg`: targets and estimates, log-log. `irregularity.svg`: the first 100 m.
//! - `summary.json`: per rail, the target σ = √∫_band G dΩ and the profile's σ, in m.
//!
//! The spectra come from `--spectrum` (a preset for all rails) or from `--psd FILE.toml`:
//! ```toml
//! [spectrum]                 # every rail, unless overridden below
//! kind = "german"            # german | fra | power-law | railway | table
//! level = "low"              # german: low | high
//! # class = 6                # fra: 4 | 5 | 6
//! # direction = "vertical"   # german/fra: default is the rail's own (walls: alignment)
//! # a = 1e-6                 # power-law (paper Eq. 19): a in m²·(rad/m)^(n−1),
//! # beta_rad_per_m = 0.05    #   beta in rad/m,
//! # n = 2.0                  #   n dimensionless
//! # a_m2_rad_per_m = 4e-7    # railway: A, omega_c_rad_per_m, omega_r_rad_per_m
//! # path = "measured.csv"    # table: CSV (wavenumber_rad_per_m, density), relative to this file
//! lambda_min_m = 1.0
//! lambda_max_m = 50.0
//!
//! [rails.right_guide]        # left_guide | right_guide | left_running | right_running
//! kind = "fra"
//! class = 5
//! ```
//! Bad input (flags, file, field) exits with code 2 and names the field.

use std::{
    collections::BTreeMap,
    path::{Path, PathBuf},
    sync::Arc,
};

use anyhow::Context;
use monorail_track as track;
use serde::Deserialize;

use crate::{
    output::{input_error, write_csv_columns, write_json},
    plot::{LineChart, Series},
};

#[cfg(test)]
mod tests;

/// Synthesis method on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum MethodArg {
    /// Harmonic superposition with random phases (the paper's Monte Carlo method).
    Harmonic,
    /// Inverse FFT (fast, for long profiles).
    Fft,
}

/// Spectrum presets on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum SpectrumArg {
    /// German low-interference (vertical on running surfaces, alignment on side walls).
    GermanLow,
    /// German high-interference.
    GermanHigh,
    /// US FRA class 4.
    Fra4,
    /// US FRA class 5.
    Fra5,
    /// US FRA class 6.
    Fra6,
}

/// Flags of `cargo xtask track`.
#[derive(Debug, clap::Args)]
pub(crate) struct TrackArgs {
    /// Track length to synthesise, in m.
    #[arg(long, value_name = "M", default_value_t = 1000.0, allow_hyphen_values = true)]
    length_m: f64,
    /// Grid spacing, in m (at most λmin/2).
    #[arg(long, value_name = "M", default_value_t = 0.05, allow_hyphen_values = true)]
    spacing_m: f64,
    /// Master seed (rail r uses its own stream derived from it).
    #[arg(long, default_value_t = 1, allow_hyphen_values = true)]
    seed: u64,
    /// Synthesis method.
    #[arg(long, value_enum, default_value = "fft")]
    method: MethodArg,
    /// Harmonics per rail for `--method harmonic` [default: ⌈length·(Ω_hi − Ω_lo)/2π⌉, so the
    /// harmonic spacing resolves the record].
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    n_harmonics: Option<usize>,
    /// Spectrum preset for all rails (ignored with `--psd`).
    #[arg(long, value_enum, default_value = "german-low")]
    spectrum: SpectrumArg,
    /// Shortest wavelength λmin, in m (ignored with `--psd`).
    #[arg(long, value_name = "M", default_value_t = 1.0, allow_hyphen_values = true)]
    lambda_min_m: f64,
    /// Longest wavelength λmax, in m (ignored with `--psd`).
    #[arg(long, value_name = "M", default_value_t = 50.0, allow_hyphen_values = true)]
    lambda_max_m: f64,
    /// PSD settings per rail from a TOML file (schema in the module doc / `--help`).
    #[arg(long, value_name = "FILE.toml")]
    psd: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "out/track")]
    out: PathBuf,
}

/// One spectrum in the TOML file.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpectrumToml {
    kind: Option<String>,
    level: Option<String>,
    class: Option<u8>,
    direction: Option<String>,
    a: Option<f64>,
    beta_rad_per_m: Option<f64>,
    n: Option<f64>,
    a_m2_rad_per_m: Option<f64>,
    omega_c_rad_per_m: Option<f64>,
    omega_r_rad_per_m: Option<f64>,
    path: Option<PathBuf>,
    lambda_min_m: Option<f64>,
    lambda_max_m: Option<f64>,
}

/// The TOML file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PsdFile {
    spectrum: Option<SpectrumToml>,
    #[serde(default)]
    rails: BTreeMap<String, SpectrumToml>,
}

/// Fills unset fields of `over` from `base`.
fn merged(base: &SpectrumToml, over: &SpectrumToml) -> SpectrumToml {
    // A rail that sets its own kind does not inherit the base's kind-specific coefficients,
    // only its band.
    let band_only = SpectrumToml {
        lambda_min_m: base.lambda_min_m,
        lambda_max_m: base.lambda_max_m,
        ..SpectrumToml::default()
    };
    let inherited = if over.kind.is_some() && over.kind != base.kind { &band_only } else { base };
    macro_rules! pick {
        ($($field:ident),*) => {
            SpectrumToml { $($field: over.$field.clone().or_else(|| inherited.$field.clone())),* }
        };
    }
    pick!(
        kind,
        level,
        class,
        direction,
        a,
        beta_rad_per_m,
        n,
        a_m2_rad_per_m,
        omega_c_rad_per_m,
        omega_r_rad_per_m,
        path,
        lambda_min_m,
        lambda_max_m
    )
}

/// Builds one rail's spectrum and band from its TOML table (`field` is its TOML path).
fn spectrum_from_toml(
    spec: &SpectrumToml,
    rail: track::Rail,
    field: &str,
    base_dir: &Path,
) -> anyhow::Result<(Arc<dyn track::Psd>, track::WavelengthBand)> {
    let need = |value: Option<f64>, name: &str| {
        value.ok_or_else(|| input_error(format!("{field}.{name} is required for this kind")))
    };
    let bad = |err: track::TrackError| input_error(format!("{field}: {err}"));
    let direction = match spec.direction.as_deref() {
        None => rail.direction(),
        Some("vertical") => track::Direction::Vertical,
        Some("alignment") => track::Direction::Alignment,
        Some(other) => {
            return Err(input_error(format!(
                "{field}.direction must be \"vertical\" or \"alignment\", got {other:?}"
            )));
        }
    };
    let kind =
        spec.kind.as_deref().ok_or_else(|| input_error(format!("{field}.kind is required")))?;
    let psd: Arc<dyn track::Psd> = match kind {
        "german" => {
            let level = match spec.level.as_deref() {
                Some("low") | None => track::GermanLevel::LowInterference,
                Some("high") => track::GermanLevel::HighInterference,
                Some(other) => {
                    return Err(input_error(format!(
                        "{field}.level must be \"low\" or \"high\", got {other:?}"
                    )));
                }
            };
            Arc::new(track::RailwayPsd::german(level, direction))
        }
        "fra" => {
            let class = match spec.class {
                Some(4) => track::FraClass::Four,
                Some(5) => track::FraClass::Five,
                Some(6) | None => track::FraClass::Six,
                Some(other) => {
                    return Err(input_error(format!(
                        "{field}.class must be 4, 5 or 6, got {other}"
                    )));
                }
            };
            Arc::new(track::RailwayPsd::fra(class, direction))
        }
        "power-law" => Arc::new(
            track::PowerLawPsd::new(
                need(spec.a, "a")?,
                need(spec.beta_rad_per_m, "beta_rad_per_m")?,
                need(spec.n, "n")?,
            )
            .map_err(bad)?,
        ),
        "railway" => Arc::new(
            track::RailwayPsd::new(
                need(spec.a_m2_rad_per_m, "a_m2_rad_per_m")?,
                need(spec.omega_c_rad_per_m, "omega_c_rad_per_m")?,
                spec.omega_r_rad_per_m.unwrap_or(0.0),
            )
            .map_err(bad)?,
        ),
        "table" => {
            let rel = spec.path.as_ref().ok_or_else(|| {
                input_error(format!("{field}.path is required for kind \"table\""))
            })?;
            let path = base_dir.join(rel);
            let text = crate::pipeline::input::read_text(&path)
                .map_err(|err| input_error(format!("{field}.path: {err:#}")))?;
            Arc::new(
                track::TabulatedPsd::from_csv_str(&text)
                    .map_err(|err| input_error(format!("{}: {err}", path.display())))?,
            )
        }
        other => {
            return Err(input_error(format!(
                "{field}.kind must be one of german, fra, power-law, railway, table; got {other:?}"
            )));
        }
    };
    let band = track::WavelengthBand::new(
        spec.lambda_min_m.unwrap_or(1.0),
        spec.lambda_max_m.unwrap_or(50.0),
    )
    .map_err(bad)?;
    Ok((psd, band))
}

/// The per-rail spectra and bands: from the TOML file if given, else from the preset flags.
fn rail_spectra(
    args: &TrackArgs,
) -> anyhow::Result<[(Arc<dyn track::Psd>, track::WavelengthBand); 4]> {
    let Some(path) = &args.psd else {
        let band = track::WavelengthBand::new(args.lambda_min_m, args.lambda_max_m)
            .map_err(|err| input_error(format!("--lambda-min-m/--lambda-max-m: {err}")))?;
        return Ok(track::Rail::ALL.map(|rail| {
            let direction = rail.direction();
            let psd = match args.spectrum {
                SpectrumArg::GermanLow => {
                    track::RailwayPsd::german(track::GermanLevel::LowInterference, direction)
                }
                SpectrumArg::GermanHigh => {
                    track::RailwayPsd::german(track::GermanLevel::HighInterference, direction)
                }
                SpectrumArg::Fra4 => track::RailwayPsd::fra(track::FraClass::Four, direction),
                SpectrumArg::Fra5 => track::RailwayPsd::fra(track::FraClass::Five, direction),
                SpectrumArg::Fra6 => track::RailwayPsd::fra(track::FraClass::Six, direction),
            };
            (Arc::new(psd) as Arc<dyn track::Psd>, band)
        }));
    };
    let text = crate::pipeline::input::read_text(path)?;
    let file: PsdFile = toml::from_str(&text)
        .map_err(|err| input_error(format!("parsing {}: {err}", path.display())))?;
    let names: Vec<&str> = track::Rail::ALL.iter().map(|r| r.name()).collect();
    if let Some(unknown) = file.rails.keys().find(|k| !names.contains(&k.as_str())) {
        return Err(input_error(format!(
            "{}: unknown rail [rails.{unknown}]; expected one of {}",
            path.display(),
            names.join(", ")
        )));
    }
    let base = file.spectrum.clone().unwrap_or_default();
    let base_dir = path.parent().unwrap_or(Path::new("."));
    let mut out = Vec::with_capacity(4);
    for rail in track::Rail::ALL {
        let (spec, field) = match file.rails.get(rail.name()) {
            Some(over) => (merged(&base, over), format!("rails.{}", rail.name())),
            None => (base.clone(), "spectrum".to_owned()),
        };
        let spectrum = spectrum_from_toml(&spec, rail, &field, base_dir)
            .with_context(|| format!("in {}", path.display()))?;
        out.push(spectrum);
    }
    out.try_into().map_err(|_| anyhow::anyhow!("internal: expected four rails"))
}

/// Largest power of two ≤ n_points/8 (at least 16): ≥ 15 half-overlapping Welch segments.
fn welch_segment_len(n_points: usize) -> usize {
    let target = (n_points / 8).max(16);
    1usize << (usize::BITS - 1 - target.leading_zeros())
}

#[derive(serde::Serialize)]
struct RailSummary {
    rail: &'static str,
    target_rms_m: f64,
    rms_m: f64,
    lambda_min_m: f64,
    lambda_max_m: f64,
}

#[derive(serde::Serialize)]
struct Summary {
    length_m: f64,
    spacing_m: f64,
    n_points: usize,
    seed: u64,
    method: String,
    welch_segment_len: usize,
    rails: Vec<RailSummary>,
}

/// Refuses a guideway whose grid (memory, and the CSV written of it) or synthesis work is above
/// the limits in force (see [`crate::limits`]). Non-positive or non-finite lengths and spacings
/// are left to the generator's own errors.
fn check_size(args: &TrackArgs, method: track::SynthesisMethod) -> anyhow::Result<()> {
    if !(args.length_m > 0.0 && args.spacing_m > 0.0) {
        return Ok(());
    }
    let points = args.length_m / args.spacing_m + 1.0;
    let per_point_work = match method {
        track::SynthesisMethod::Harmonic { n_harmonics } => n_harmonics as f64,
        _ => points.max(2.0).log2() * 4.0,
    };
    crate::limits::check(
        "track",
        &crate::limits::Estimate {
            // The four rails' profiles and FFT buffers, the x column and irregularity.csv's
            // text (five columns), the Welch estimates.
            memory_bytes: points
                * (crate::limits::BYTES_PER_GUIDEWAY_POINT
                    + 5.0 * 8.0
                    + 5.0 * crate::limits::BYTES_PER_CSV_VALUE)
                + 64.0 * 1024.0 * 1024.0,
            work: points * 4.0 * per_point_work,
            work_unit: "grid points × harmonics (or × log₂ points)",
            detail: format!(
                "{} grid points ({} m at {} m) on four rails",
                crate::limits::fmt_count(points),
                args.length_m,
                args.spacing_m
            ),
            knobs: "--length-m, raise --spacing-m or lower --n-harmonics".to_owned(),
        },
    )
}

/// Runs `cargo xtask track`.
pub(crate) fn run(args: TrackArgs) -> anyhow::Result<()> {
    let spectra = rail_spectra(&args)?;
    let method = match args.method {
        MethodArg::Fft => track::SynthesisMethod::InverseFft,
        MethodArg::Harmonic => {
            let n_harmonics = match args.n_harmonics {
                Some(n) => n,
                None => {
                    let (_, band) = &spectra[0];
                    let width = band.omega_hi_rad_per_m() - band.omega_lo_rad_per_m();
                    ((args.length_m.max(0.0) * width / (2.0 * std::f64::consts::PI)).ceil()
                        as usize)
                        .max(64)
                }
            };
            track::SynthesisMethod::Harmonic { n_harmonics }
        }
    };
    check_size(&args, method)?;
    let _lock = crate::output::lock_output_dir(&args.out, "--out")?;
    let rails = spectra.clone().map(|(psd, band)| track::RailConfig { psd, band, method });
    let config = track::GuidewayConfig {
        x_start_m: 0.0,
        length_m: args.length_m,
        spacing_m: args.spacing_m,
        seed: args.seed,
        fade_in_m: 0.0,
        rails,
        geometry: track::TrackGeometry::Straight,
    };
    let guideway =
        track::Guideway::generate(&config).map_err(|err| input_error(err.to_string()))?;
    let n_points = guideway.n_points();
    let profiles: Vec<Vec<f64>> = track::Rail::ALL.iter().map(|&r| guideway.profile_m(r)).collect();
    let x_m: Vec<f64> = (0..n_points).map(|idx| guideway.grid_x_m(idx)).collect();

    let mut header = vec!["x_m".to_owned()];
    header.extend(track::Rail::ALL.iter().map(|r| format!("{}_m", r.name())));
    let mut columns = vec![x_m.clone()];
    columns.extend(profiles.iter().cloned());
    write_csv_columns(&args.out.join("irregularity.csv"), &header, &columns)?;

    // Welch estimates at the bins inside the union of the bands.
    let segment_len = welch_segment_len(n_points);
    let welch_config = track::WelchConfig::half_overlap(segment_len);
    let estimates: Vec<track::PsdEstimate> = profiles
        .iter()
        .map(|p| track::welch_psd(p, args.spacing_m, &welch_config))
        .collect::<Result<_, _>>()
        .map_err(|err| input_error(format!("welch estimate: {err}")))?;
    let lo = spectra.iter().map(|(_, b)| b.omega_lo_rad_per_m()).fold(f64::INFINITY, f64::min);
    let hi = spectra.iter().map(|(_, b)| b.omega_hi_rad_per_m()).fold(0.0, f64::max);
    let rows: Vec<usize> = estimates[0]
        .wavenumber_rad_per_m
        .iter()
        .enumerate()
        .filter(|(_, w)| **w >= lo && **w <= hi)
        .map(|(idx, _)| idx)
        .collect();
    let wavenumbers: Vec<f64> =
        rows.iter().map(|&k| estimates[0].wavenumber_rad_per_m[k]).collect();
    let target_of = |rail_idx: usize| -> Vec<f64> {
        wavenumbers.iter().map(|&w| spectra[rail_idx].0.one_sided_density(w)).collect()
    };
    let reference_idx = track::Rail::LeftRunning.index();
    let target = target_of(reference_idx);
    let mut header = vec!["wavenumber_rad_per_m".to_owned(), "target".to_owned()];
    header.extend(track::Rail::ALL.iter().map(|r| r.name().to_owned()));
    let mut columns = vec![wavenumbers.clone(), target.clone()];
    columns.extend(estimates.iter().map(|e| rows.iter().map(|&k| e.density[k]).collect()));
    let mut extra_targets = Vec::new();
    for rail in track::Rail::ALL {
        let rail_target = target_of(rail.index());
        if rail_target != target {
            header.push(format!("target_{}", rail.name()));
            columns.push(rail_target.clone());
            extra_targets.push((rail, rail_target));
        }
    }
    write_csv_columns(&args.out.join("psd.csv"), &header, &columns)?;

    // Plots.
    let pairs = |ys: &[f64]| -> Vec<(f64, f64)> {
        wavenumbers.iter().copied().zip(ys.iter().copied()).collect()
    };
    let target_points = pairs(&target);
    let estimate_points: Vec<Vec<(f64, f64)>> = estimates
        .iter()
        .map(|e| pairs(&rows.iter().map(|&k| e.density[k]).collect::<Vec<_>>()))
        .collect();
    let extra_points: Vec<(String, Vec<(f64, f64)>)> = extra_targets
        .iter()
        .map(|(rail, ys)| (format!("target {}", rail.name()), pairs(ys)))
        .collect();
    let mut series =
        vec![Series { name: "target (left running)".to_owned(), points: &target_points }];
    for (name, points) in &extra_points {
        series.push(Series { name: name.clone(), points });
    }
    for (rail, points) in track::Rail::ALL.iter().zip(&estimate_points) {
        series.push(Series { name: format!("Welch {}", rail.name()), points });
    }
    LineChart {
        title: "Track irregularity PSD: target vs Welch estimate",
        x_label: "wavenumber Ω (rad/m)",
        y_label: "one-sided PSD (m²/(rad/m))",
        log_x: true,
        log_y: true,
        series,
    }
    .write_svg(&args.out.join("psd.svg"))?;

    let n_plot = n_points.min((100.0 / args.spacing_m) as usize + 1).max(2);
    let stride = (n_plot / 4000).max(1);
    let profile_points: Vec<Vec<(f64, f64)>> = profiles
        .iter()
        .map(|p| (0..n_plot).step_by(stride).map(|idx| (x_m[idx], p[idx] * 1e3)).collect())
        .collect();
    LineChart {
        title: "Track irregularity (first 100 m)",
        x_label: "x (m)",
        y_label: "irregularity (mm)",
        log_x: false,
        log_y: false,
        series: track::Rail::ALL
            .iter()
            .zip(&profile_points)
            .map(|(rail, points)| Series { name: rail.name().to_owned(), points })
            .collect(),
    }
    .write_svg(&args.out.join("irregularity.svg"))?;

    let rms = |p: &[f64]| {
        let mean = p.iter().sum::<f64>() / p.len() as f64;
        (p.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / p.len() as f64).sqrt()
    };
    let summary = Summary {
        length_m: args.length_m,
        spacing_m: args.spacing_m,
        n_points,
        seed: args.seed,
        method: format!("{method:?}"),
        welch_segment_len: segment_len,
        rails: track::Rail::ALL
            .iter()
            .map(|&rail| {
                let (psd, band) = &spectra[rail.index()];
                RailSummary {
                    rail: rail.name(),
                    target_rms_m: track::band_variance_m2(psd.as_ref(), band).sqrt(),
                    rms_m: rms(&profiles[rail.index()]),
                    lambda_min_m: band.lambda_min_m(),
                    lambda_max_m: band.lambda_max_m(),
                }
            })
            .collect(),
    };
    write_json(&args.out.join("summary.json"), &summary)?;
    Ok(())
}
