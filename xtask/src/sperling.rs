//! `cargo xtask sperling`: the Sperling index (GB/T 5599-2019) and ISO 2631-1 weighted r.m.s.
//! of accelerometer records in a CSV file.
//!
//! ```text
//! cargo xtask sperling --input FILE.csv --rate-hz R [--direction vertical|lateral]
//!     [--column NAME]… [--window rect|hann|hann-amplitude] [--segment-s S]
//! ```
//! The CSV has a header row and one column per record, accelerations in m/s², sampled at
//! `--rate-hz`; a column named `time_s` is ignored. Without `--column`, every other column is
//! analysed. Blank lines are skipped; fields are separated by commas and may be padded with
//! spaces.
//!
//! Prints a JSON object keyed by column name (sorted), each holding `sperling` (the combined
//! index), `rating`, `segments` (W per segment, in time order), `iso2631_rms_m_s2` (Wk for
//! vertical, Wd for lateral), `direction` and `segment_samples`. The Sperling options are
//! `monorail_metrics::SperlingConfig::gbt_5599_2019()` (K = 7.08 with A in g, 0.5–40 Hz, mean
//! removed, segments averaged) with the window and segment length from the flags.
//!
//! A malformed CSV (wrong field count, a value that is not a finite number, no data, a
//! duplicate or unknown column) or a record the metric cannot use (too short for one segment)
//! exits with code 2 and names the line or column.

use std::path::PathBuf;

use anyhow::Context;
use monorail_metrics as metrics;

use crate::output::input_error;

#[cfg(test)]
mod tests;

/// Direction of the records on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum DirectionArg {
    /// Vertical: F(f) of Eq. (23), ISO weighting Wk.
    Vertical,
    /// Lateral: F(f) of Eq. (24), ISO weighting Wd.
    Lateral,
}

/// Segment window on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum WindowArg {
    /// Rectangular (no window).
    Rect,
    /// Hann with energy correction √(8/3).
    Hann,
    /// Hann with amplitude correction 2.
    HannAmplitude,
}

/// Flags of `cargo xtask sperling`.
#[derive(Debug, clap::Args)]
pub(crate) struct SperlingArgs {
    /// CSV file: header row, one column of accelerations (m/s²) per record.
    #[arg(long, value_name = "FILE.csv")]
    input: PathBuf,
    /// Sample rate of the records, in Hz.
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    rate_hz: f64,
    /// Direction of every analysed column.
    #[arg(long, value_enum, default_value_t = DirectionArg::Vertical)]
    direction: DirectionArg,
    /// Analyse only this column (repeatable); default: all columns but `time_s`.
    #[arg(long, value_name = "NAME")]
    column: Vec<String>,
    /// Segment window.
    #[arg(long, value_enum, default_value_t = WindowArg::Rect)]
    window: WindowArg,
    /// Segment length, in s (GB/T 5599-2019: 5 s).
    #[arg(long, value_name = "S", default_value_t = 5.0, allow_hyphen_values = true)]
    segment_s: f64,
}

/// Runs `cargo xtask sperling`: reads the CSV, prints the JSON object to stdout.
pub(crate) fn run(args: SperlingArgs) -> anyhow::Result<()> {
    let text = crate::pipeline::input::read_text(&args.input)?;
    let table =
        parse_csv(&text).map_err(|err| input_error(format!("{}: {err}", args.input.display())))?;
    let value = analyse(&table, &args)?;
    println!("{}", serde_json::to_string_pretty(&value).context("serialising JSON")?);
    Ok(())
}

/// A parsed CSV: column names and, per column, its values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Table {
    pub(crate) names: Vec<String>,
    pub(crate) columns: Vec<Vec<f64>>,
}

/// Parses a header row and numeric rows; errors name the 1-based line (and column).
pub(crate) fn parse_csv(text: &str) -> Result<Table, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(idx, line)| (idx + 1, line.trim()))
        .filter(|(_, l)| !l.is_empty());
    let Some((header_line, header)) = lines.next() else {
        return Err("the file is empty (expected a header row)".to_owned());
    };
    let names: Vec<String> = header.split(',').map(|name| name.trim().to_owned()).collect();
    for (idx, name) in names.iter().enumerate() {
        if name.is_empty() {
            return Err(format!("line {header_line}: column {} has an empty name", idx + 1));
        }
        if names[..idx].contains(name) {
            return Err(format!("line {header_line}: duplicate column name `{name}`"));
        }
    }
    let mut columns = vec![Vec::new(); names.len()];
    for (line_no, line) in lines {
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != names.len() {
            return Err(format!(
                "line {line_no}: expected {} fields, got {}",
                names.len(),
                fields.len()
            ));
        }
        for ((field, column), name) in fields.iter().zip(&mut columns).zip(&names) {
            let field = field.trim();
            let value: f64 = field.parse().map_err(|_| {
                format!("line {line_no}, column `{name}`: `{field}` is not a number")
            })?;
            if !value.is_finite() {
                return Err(format!("line {line_no}, column `{name}`: `{field}` is not finite"));
            }
            column.push(value);
        }
    }
    if columns.first().is_none_or(Vec::is_empty) {
        return Err(format!("line {header_line}: a header row but no data rows"));
    }
    Ok(Table { names, columns })
}

/// Computes the JSON object of the analysed columns.
pub(crate) fn analyse(table: &Table, args: &SperlingArgs) -> anyhow::Result<serde_json::Value> {
    let selected: Vec<usize> = if args.column.is_empty() {
        (0..table.names.len()).filter(|&idx| table.names[idx] != "time_s").collect()
    } else {
        args.column
            .iter()
            .map(|wanted| {
                table.names.iter().position(|name| name == wanted).ok_or_else(|| {
                    input_error(format!(
                        "no column `{wanted}` in the CSV (columns: {})",
                        table.names.join(", ")
                    ))
                })
            })
            .collect::<anyhow::Result<_>>()?
    };
    if selected.is_empty() {
        return Err(input_error("the CSV has no acceleration column (only `time_s`)"));
    }
    if !(args.rate_hz.is_finite() && args.rate_hz > 0.0) {
        return Err(input_error(format!(
            "--rate-hz: must be a positive sample rate in Hz, got {}",
            args.rate_hz
        )));
    }
    if !(args.segment_s.is_finite() && args.segment_s > 0.0) {
        return Err(input_error(format!(
            "--segment-s: must be a positive duration in s, got {}",
            args.segment_s
        )));
    }
    let config = metrics::SperlingConfig {
        window: match args.window {
            WindowArg::Rect => metrics::Window::Rectangular,
            WindowArg::Hann => metrics::Window::HannEnergy,
            WindowArg::HannAmplitude => metrics::Window::HannAmplitude,
        },
        segment_s: Some(args.segment_s),
        ..metrics::SperlingConfig::gbt_5599_2019()
    };
    let direction = match args.direction {
        DirectionArg::Vertical => metrics::Direction::Vertical,
        DirectionArg::Lateral => metrics::Direction::Lateral,
    };
    let mut analyser =
        metrics::ComfortAnalyser::new(&config).map_err(|err| input_error(format!("{err}")))?;
    let mut out = serde_json::Map::new();
    for idx in selected {
        let name = &table.names[idx];
        let record = metrics::AccelerationRecord::in_m_per_s2(&table.columns[idx], args.rate_hz);
        let column_error =
            |err: metrics::MetricsError| input_error(format!("column `{name}`: {err}"));
        let sperling = analyser.sperling(&record, direction).map_err(column_error)?;
        let iso = analyser
            .iso2631_rms(&record, metrics::IsoWeighting::for_direction(direction))
            .map_err(column_error)?;
        out.insert(
            name.clone(),
            serde_json::json!({
                "sperling": sperling.index,
                "rating": sperling.rating,
                "segments": sperling.segments,
                "iso2631_rms_m_s2": iso,
                "direction": direction,
                "segment_samples": sperling.segment_samples,
            }),
        );
    }
    Ok(serde_json::Value::Object(out))
}
