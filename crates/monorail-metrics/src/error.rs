//! The error type of `monorail-metrics`: bad records, bad parameters, bad options, bad weights.

use std::fmt;

/// Names one input record (one `&[f64]` slice) so that an error can point at it.
///
/// Indices are zero-based positions in the slices of [`crate::RunRecord`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum RecordId {
    /// The single acceleration record given to [`crate::ComfortAnalyser`] or
    /// [`crate::sperling_index`].
    Acceleration,
    /// Lateral acceleration of sensor point `point`.
    SensorLateral {
        /// Sensor-point index.
        point: usize,
    },
    /// Vertical acceleration of sensor point `point`.
    SensorVertical {
        /// Sensor-point index.
        point: usize,
    },
    /// One field of tyre `tyre`'s record (`radial_deflection_m`, `fx_n`, `fy_n`, `sx`, `sy`).
    Tyre {
        /// Tyre index.
        tyre: usize,
        /// Field name in [`crate::TyreRecord`].
        field: &'static str,
    },
    /// One force component of elastic component `component` (`force_x_n`, `force_y_n`,
    /// `force_z_n`).
    Component {
        /// Component index.
        component: usize,
        /// Field name in [`crate::ComponentRecord`].
        field: &'static str,
    },
}

impl fmt::Display for RecordId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Acceleration => f.write_str("acceleration record"),
            Self::SensorLateral { point } => write!(f, "sensor point {point} lateral acceleration"),
            Self::SensorVertical { point } => {
                write!(f, "sensor point {point} vertical acceleration")
            }
            Self::Tyre { tyre, field } => write!(f, "tyre {tyre} `{field}`"),
            Self::Component { component, field } => {
                write!(f, "elastic component {component} `{field}`")
            }
        }
    }
}

/// Everything that can go wrong computing a metric or the objective.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MetricsError {
    /// The sample rate is zero, negative or not finite.
    #[error("sample rate must be positive and finite, got {value_hz} Hz")]
    InvalidSampleRate {
        /// The value given, Hz.
        value_hz: f64,
    },
    /// A record holds no samples.
    #[error("{record} is empty")]
    EmptyRecord {
        /// The record.
        record: RecordId,
    },
    /// A record's length differs from the others of the same run.
    #[error("{record} has {len} samples, expected {expected}")]
    LengthMismatch {
        /// The record.
        record: RecordId,
        /// Its length.
        len: usize,
        /// The length of the run's first record.
        expected: usize,
    },
    /// A record holds a NaN or infinite sample.
    #[error("{record} sample {sample_idx} is not finite ({value})")]
    NonFiniteSample {
        /// The record.
        record: RecordId,
        /// Zero-based sample index.
        sample_idx: usize,
        /// The value found.
        value: f64,
    },
    /// A record is shorter than one analysis segment.
    #[error("{record} has {n_samples} samples, fewer than one {n_required}-sample segment")]
    RecordTooShort {
        /// The record.
        record: RecordId,
        /// Its length.
        n_samples: usize,
        /// Samples per segment.
        n_required: usize,
    },
    /// A physical parameter or an option is outside its valid range.
    #[error("`{field}` must be {requirement}, got {value}")]
    InvalidParameter {
        /// Field name, as spelt in the struct.
        field: &'static str,
        /// What the value must be ("positive and finite", "in [0, 1)", …).
        requirement: &'static str,
        /// The value given, in the field's SI unit.
        value: f64,
    },
    /// The frequency band holds no spectral line at the analysis resolution.
    #[error(
        "band {low_hz}–{high_hz} Hz holds no spectral line (resolution {resolution_hz} Hz, \
         Nyquist {nyquist_hz} Hz)"
    )]
    EmptyBand {
        /// Lower band edge, Hz.
        low_hz: f64,
        /// Upper band edge, Hz.
        high_hz: f64,
        /// Line spacing 1/T of one segment, Hz.
        resolution_hz: f64,
        /// Half the sample rate, Hz.
        nyquist_hz: f64,
    },
    /// No sensor point was given, so there is no Sperling index.
    #[error("a run needs at least one sensor point")]
    NoSensorPoints,
    /// The sensor point chosen for Eq. (33) does not exist.
    #[error("sensor point {point} requested, but the run has {n_points}")]
    UnknownSensorPoint {
        /// The requested index.
        point: usize,
        /// Number of sensor points in the run.
        n_points: usize,
    },
    /// The tyre deflection swept more air than the trapped volume holds (V = V0 − ΔV ≤ 0).
    #[error(
        "tyre {tyre} sample {sample_idx}: swept volume {swept_volume_m3} m³ reaches the trapped \
         air volume {trapped_volume_m3} m³"
    )]
    TrappedVolumeExhausted {
        /// Tyre index.
        tyre: usize,
        /// Zero-based sample index.
        sample_idx: usize,
        /// ΔV at that sample, m³.
        swept_volume_m3: f64,
        /// V0 of the tyre, m³.
        trapped_volume_m3: f64,
    },
    /// A chunk of an accumulated run ([`crate::RunAccumulator`]) does not fit the run its first
    /// chunk began: another sample rate, another number of records or other parameters.
    #[error("a chunk of an accumulated run differs from the first chunk in its {what}")]
    ChunkMismatch {
        /// What differs (`sample rate`, `sensor points`, `tyres`, `elastic components`, …).
        what: &'static str,
    },
    /// An objective weight is negative or not finite.
    #[error("objective weight {index} must be finite and non-negative, got {value}")]
    InvalidWeight {
        /// Index 0…3 (g₁ Sperling, g₂ wear, g₃ noise, g₄ stress).
        index: usize,
        /// The value given.
        value: f64,
    },
    /// The objective weights do not sum to 1.
    #[error("objective weights must sum to 1, got {sum}")]
    WeightsNotNormalised {
        /// Their sum.
        sum: f64,
    },
    /// A baseline metric is zero, negative or not finite, so the ratio gᵢ is undefined.
    #[error("baseline {metric} is {value}; the ratio needs a positive finite baseline")]
    DegenerateBaseline {
        /// Which total (`sperling`, `wear`, `noise`, `stress`).
        metric: &'static str,
        /// Its value.
        value: f64,
    },
    /// Baseline and report describe different vehicles (counts differ).
    #[error("baseline has {baseline} {what}, the report has {report}")]
    MismatchedReports {
        /// What was counted (`tyres`, `elastic components`, `sensor points`).
        what: &'static str,
        /// Count in the baseline.
        baseline: usize,
        /// Count in the report.
        report: usize,
    },
}
