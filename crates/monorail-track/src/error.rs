//! The crate's one error type: every invalid input is named here, with its field and SI unit.

/// Everything that can go wrong when building a spectrum, synthesising a profile, assembling a
/// guideway or estimating a PSD.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrackError {
    /// A PSD coefficient that must be positive and finite is not.
    #[error("psd coefficient {name} must be positive and finite, got {value}")]
    NonPositiveCoefficient {
        /// Name of the coefficient (e.g. `a`, `beta_rad_per_m`, `omega_c_rad_per_m`).
        name: &'static str,
        /// The offending value, in the coefficient's unit.
        value: f64,
    },
    /// A PSD coefficient that may be zero (e.g. the FRA spectra's Ω_r) is negative or not finite.
    #[error("psd coefficient {name} must be non-negative and finite, got {value}")]
    NegativeCoefficient {
        /// Name of the coefficient.
        name: &'static str,
        /// The offending value, in the coefficient's unit.
        value: f64,
    },
    /// A wavelength of the synthesis band is not positive and finite.
    #[error("wavelength {name} must be positive and finite, got {value_m} m")]
    NonPositiveWavelength {
        /// `lambda_min_m` or `lambda_max_m`.
        name: &'static str,
        /// The offending value, in m.
        value_m: f64,
    },
    /// The band is empty or inverted: λmin ≥ λmax.
    #[error("lambda_min_m ({lambda_min_m} m) must be below lambda_max_m ({lambda_max_m} m)")]
    InvertedBand {
        /// Shortest wavelength, in m.
        lambda_min_m: f64,
        /// Longest wavelength, in m.
        lambda_max_m: f64,
    },
    /// The band reaches outside the wavenumbers where the PSD is defined (tabulated spectra).
    #[error(
        "band {omega_lo_rad_per_m}..{omega_hi_rad_per_m} rad/m lies outside the psd's range \
         {psd_lo_rad_per_m}..{psd_hi_rad_per_m} rad/m"
    )]
    BandOutsidePsd {
        /// Lowest band wavenumber 2π/λmax, in rad/m.
        omega_lo_rad_per_m: f64,
        /// Highest band wavenumber 2π/λmin, in rad/m.
        omega_hi_rad_per_m: f64,
        /// Lowest wavenumber where the PSD is defined, in rad/m.
        psd_lo_rad_per_m: f64,
        /// Highest wavenumber where the PSD is defined, in rad/m.
        psd_hi_rad_per_m: f64,
    },
    /// The grid spacing is not positive and finite.
    #[error("spacing_m must be positive and finite, got {spacing_m} m")]
    NonPositiveSpacing {
        /// The offending spacing, in m.
        spacing_m: f64,
    },
    /// The grid is too coarse to represent the shortest wavelength (Nyquist: Δx ≤ λmin/2).
    #[error(
        "spacing_m ({spacing_m} m) is too coarse for lambda_min_m ({lambda_min_m} m): \
         Nyquist needs spacing_m <= lambda_min_m / 2"
    )]
    SpacingTooCoarse {
        /// Grid spacing, in m.
        spacing_m: f64,
        /// Shortest wavelength of the band, in m.
        lambda_min_m: f64,
    },
    /// The profile length is not positive and finite, or gives fewer than two grid points.
    #[error("length_m must be positive, finite and span at least one spacing, got {length_m} m")]
    InvalidLength {
        /// The offending length, in m.
        length_m: f64,
    },
    /// A position parameter (start position, fade-in length) is negative or not finite.
    #[error("{name} must be finite{}, got {value_m} m", if *.must_be_non_negative { " and non-negative" } else { "" })]
    InvalidPosition {
        /// Name of the field (`x_start_m`, `fade_in_m`).
        name: &'static str,
        /// The offending value, in m.
        value_m: f64,
        /// Whether the field must also be ≥ 0.
        must_be_non_negative: bool,
    },
    /// The harmonic-superposition method was asked for zero harmonics.
    #[error("n_harmonics must be at least 1")]
    ZeroHarmonics,
    /// A tabulated PSD has no data rows.
    #[error("tabulated psd has no data rows")]
    EmptyTable,
    /// A tabulated PSD has a single data row: log-log interpolation needs two.
    #[error("tabulated psd needs at least two data rows, got one (line {line})")]
    TooFewRows {
        /// 1-based line number of the only data row.
        line: usize,
    },
    /// A line of a tabulated PSD could not be read as two numbers.
    #[error(
        "tabulated psd line {line}: expected `wavenumber_rad_per_m,density` with two numbers, got {text:?}"
    )]
    MalformedRow {
        /// 1-based line number.
        line: usize,
        /// The line's text.
        text: String,
    },
    /// A tabulated value is not positive and finite (log-log interpolation needs S > 0, Ω > 0).
    #[error("tabulated psd line {line}: {column} must be positive and finite, got {value}")]
    NonPositiveTableValue {
        /// 1-based line number.
        line: usize,
        /// `wavenumber_rad_per_m` or `density`.
        column: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Wavenumbers of a tabulated PSD do not strictly increase.
    #[error(
        "tabulated psd line {line}: wavenumber {wavenumber_rad_per_m} rad/m does not exceed the \
         previous row's {previous_rad_per_m} rad/m (rows must strictly increase)"
    )]
    NonMonotoneTable {
        /// 1-based line number of the offending row.
        line: usize,
        /// Its wavenumber, in rad/m.
        wavenumber_rad_per_m: f64,
        /// The previous row's wavenumber, in rad/m.
        previous_rad_per_m: f64,
    },
    /// Profiles handed to [`crate::Guideway::from_profiles`] differ in length or are too short.
    #[error(
        "rail {rail} has {n_points} grid points, expected {expected} (at least 2, all rails equal)"
    )]
    ProfileLength {
        /// The rail's name.
        rail: &'static str,
        /// Its number of points.
        n_points: usize,
        /// The required number of points.
        expected: usize,
    },
    /// A profile value handed to [`crate::Guideway::from_profiles`] is not finite.
    #[error("rail {rail} grid point {index} is not finite: {value_m} m")]
    NonFiniteProfile {
        /// The rail's name.
        rail: &'static str,
        /// 0-based grid index.
        index: usize,
        /// The offending value, in m.
        value_m: f64,
    },
    /// Welch segment length is too short (needs ≥ 4 samples) or longer than the record.
    #[error(
        "welch segment_len {segment_len} must be at least 4 and at most the {n_samples} samples"
    )]
    InvalidSegment {
        /// Requested segment length, in samples.
        segment_len: usize,
        /// Number of samples in the record.
        n_samples: usize,
    },
    /// Welch overlap must be smaller than the segment length.
    #[error("welch overlap {overlap} must be smaller than segment_len {segment_len}")]
    InvalidOverlap {
        /// Requested overlap, in samples.
        overlap: usize,
        /// Segment length, in samples.
        segment_len: usize,
    },
    /// A sample handed to the Welch estimator is not finite.
    #[error("welch sample {index} is not finite: {value}")]
    NonFiniteSample {
        /// 0-based index.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A route segment is invalid (its length, radius, turn, grade or cant, or a curvature
    /// that jumps at its start).
    #[error("route segment {segment} ({kind}): {field} = {value}: {reason}")]
    RouteSegment {
        /// 1-based index of the segment in the route.
        segment: usize,
        /// Its kind (`straight`, `transition`, `curve`).
        kind: &'static str,
        /// The offending field, e.g. `radius_m`.
        field: &'static str,
        /// The offending value (SI unit of the field; NaN when the field is missing).
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
    /// A route has no segments, or a route-wide setting is invalid.
    #[error("route: {field} = {value}: {reason}")]
    Route {
        /// The offending field, e.g. `segments`.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// Why it is rejected.
        reason: String,
    },
}
