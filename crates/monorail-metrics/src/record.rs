//! A uniformly sampled acceleration record (measured or simulated) and its unit.

use crate::error::{MetricsError, RecordId};

/// Standard acceleration of gravity g₀ = 9.806 65 m/s² (ISO 80000-3, CGPM 1901), used to convert
/// between m/s² and g.
pub const STANDARD_GRAVITY_M_PER_S2: f64 = 9.806_65;

/// The unit of the samples of an [`AccelerationRecord`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum AccelerationUnit {
    /// m/s² (SI, the default everywhere in monorail).
    MetresPerSecondSquared,
    /// Multiples of the standard gravity g₀ ([`STANDARD_GRAVITY_M_PER_S2`]), as many
    /// accelerometer loggers write.
    StandardGravity,
}

impl AccelerationUnit {
    /// One unit expressed in m/s².
    pub fn in_m_per_s2(self) -> f64 {
        match self {
            Self::MetresPerSecondSquared => 1.0,
            Self::StandardGravity => STANDARD_GRAVITY_M_PER_S2,
        }
    }
}

/// A uniformly sampled acceleration record: plain samples, their rate and their unit.
///
/// This is the entry point for measured data: read an accelerometer file into a `Vec<f64>` and
/// borrow it here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelerationRecord<'a> {
    /// The samples, in `unit`, equally spaced in time.
    pub samples: &'a [f64],
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Unit of `samples`.
    pub unit: AccelerationUnit,
}

impl<'a> AccelerationRecord<'a> {
    /// A record in m/s².
    pub fn in_m_per_s2(samples: &'a [f64], sample_rate_hz: f64) -> Self {
        Self { samples, sample_rate_hz, unit: AccelerationUnit::MetresPerSecondSquared }
    }
}

/// Checks a sample rate: positive and finite.
pub(crate) fn check_sample_rate(sample_rate_hz: f64) -> Result<(), MetricsError> {
    if sample_rate_hz.is_finite() && sample_rate_hz > 0.0 {
        Ok(())
    } else {
        Err(MetricsError::InvalidSampleRate { value_hz: sample_rate_hz })
    }
}

/// The first non-finite sample of `samples`, as an error naming `record`, or `Ok` if all are
/// finite. Used after a metric came out non-finite, to say why (the happy path never scans).
pub(crate) fn locate_non_finite(samples: &[f64], record: RecordId) -> Result<(), MetricsError> {
    match samples.iter().position(|x| !x.is_finite()) {
        Some(sample_idx) => {
            Err(MetricsError::NonFiniteSample { record, sample_idx, value: samples[sample_idx] })
        }
        None => Ok(()),
    }
}

/// Checks a physical parameter: positive and finite.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<f64, MetricsError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(MetricsError::InvalidParameter { field, requirement: "positive and finite", value })
    }
}
