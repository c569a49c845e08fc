//! A tabulated (measured) PSD read from CSV, with log-log interpolation.

use crate::{error::TrackError, psd::Psd};

/// A one-sided PSD given as a table of (Ω in rad/m, G in m²/(rad/m)) rows, interpolated
/// linearly in (ln Ω, ln G), i.e. as a piecewise power law: exact for spectra that are power
/// laws between the rows, which is how measured track spectra are usually summarised.
///
/// Defined on [first Ω, last Ω]; synthesis rejects a band outside that range. Queried outside
/// (which synthesis never does), it holds the end value.
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedPsd {
    log_wavenumber: Vec<f64>,
    log_density: Vec<f64>,
    /// First and last tabulated wavenumbers as given (not via ln/exp), in rad/m.
    range_rad_per_m: (f64, f64),
}

impl TabulatedPsd {
    /// Builds the table from `(wavenumber_rad_per_m, density_m2_per_rad_per_m)` rows. Rows must
    /// be positive, finite and strictly increasing in wavenumber; at least two. Errors name the
    /// 1-based row number as `line`.
    pub fn from_rows(rows: &[(f64, f64)]) -> Result<Self, TrackError> {
        let numbered: Vec<(usize, f64, f64)> =
            rows.iter().enumerate().map(|(idx, &(w, s))| (idx + 1, w, s)).collect();
        Self::from_numbered(&numbered)
    }

    /// Parses CSV text with two numeric columns, wavenumber in rad/m and one-sided density in
    /// m²/(rad/m). Blank lines and lines starting with `#` are skipped; the first remaining line
    /// is a header if its first field is not a number. Extra columns are an error. Errors name
    /// the 1-based line of the text.
    pub fn from_csv_str(text: &str) -> Result<Self, TrackError> {
        let mut rows = Vec::new();
        let mut seen_first = false;
        for (line_idx, raw) in text.lines().enumerate() {
            let line = line_idx + 1;
            let trimmed = raw.trim();
            if trimmed.is_empty() || trimmed.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = trimmed.split(',').map(str::trim).collect();
            let is_first = !seen_first;
            seen_first = true;
            if is_first && fields[0].parse::<f64>().is_err() {
                continue; // header
            }
            let malformed = || TrackError::MalformedRow { line, text: raw.to_owned() };
            if fields.len() != 2 {
                return Err(malformed());
            }
            let wavenumber: f64 = fields[0].parse().map_err(|_| malformed())?;
            let density: f64 = fields[1].parse().map_err(|_| malformed())?;
            rows.push((line, wavenumber, density));
        }
        Self::from_numbered(&rows)
    }

    fn from_numbered(rows: &[(usize, f64, f64)]) -> Result<Self, TrackError> {
        match rows {
            [] => return Err(TrackError::EmptyTable),
            [(line, _, _)] => return Err(TrackError::TooFewRows { line: *line }),
            _ => {}
        }
        let mut log_wavenumber = Vec::with_capacity(rows.len());
        let mut log_density = Vec::with_capacity(rows.len());
        let mut previous: Option<f64> = None;
        for &(line, wavenumber, density) in rows {
            for (column, value) in [("wavenumber_rad_per_m", wavenumber), ("density", density)] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(TrackError::NonPositiveTableValue { line, column, value });
                }
            }
            if let Some(previous_rad_per_m) = previous
                && wavenumber <= previous_rad_per_m
            {
                return Err(TrackError::NonMonotoneTable {
                    line,
                    wavenumber_rad_per_m: wavenumber,
                    previous_rad_per_m,
                });
            }
            previous = Some(wavenumber);
            log_wavenumber.push(wavenumber.ln());
            log_density.push(density.ln());
        }
        let range_rad_per_m = (rows[0].1, rows[rows.len() - 1].1);
        Ok(Self { log_wavenumber, log_density, range_rad_per_m })
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.log_wavenumber.len()
    }
}

impl Psd for TabulatedPsd {
    fn one_sided_density(&self, wavenumber_rad_per_m: f64) -> f64 {
        let n_rows = self.log_wavenumber.len();
        let u = wavenumber_rad_per_m.ln();
        // Index of the first row with ln Ω > u, clamped so [idx-1, idx] is a valid segment.
        let idx = self.log_wavenumber.partition_point(|&w| w <= u).clamp(1, n_rows - 1);
        let (u0, u1) = (self.log_wavenumber[idx - 1], self.log_wavenumber[idx]);
        let (g0, g1) = (self.log_density[idx - 1], self.log_density[idx]);
        let t = ((u - u0) / (u1 - u0)).clamp(0.0, 1.0);
        (g0 + t * (g1 - g0)).exp()
    }

    fn wavenumber_range_rad_per_m(&self) -> (f64, f64) {
        self.range_rad_per_m
    }
}
