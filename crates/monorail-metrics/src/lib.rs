//! Ride comfort (Sperling, ISO 2631), tyre wear, component stress and wheel-noise metrics and
//! the weighted objective of the paper's Eqs. (22)–(37).
//!
//! (Manual: see below.)

mod comfort;
mod error;
mod iso2631;
mod noise;
mod objective;
mod record;
mod report;
mod spectrum;
mod sperling;
mod stress;
mod tyres;

pub use crate::{
    comfort::{ComfortAnalyser, iso2631_weighted_rms, sperling_index},
    error::{MetricsError, RecordId},
    iso2631::IsoWeighting,
    objective::{Objective, ObjectiveReport},
    record::{AccelerationRecord, AccelerationUnit, STANDARD_GRAVITY_M_PER_S2},
    report::{
        MetricTotals, MetricsConfig, MetricsWorkspace, PerformanceReport, RunRecord,
        SensorAggregation, SensorPointRecord, SensorPointReport, evaluate_run,
    },
    sperling::{
        Detrend, Direction, SegmentCombination, SperlingConfig, SperlingConstant, SperlingRating,
        SperlingReport, Window, frequency_correction, sperling_line_index,
    },
    stress::{ComponentParams, ComponentRecord, ComponentReport, StaticForce},
    tyres::{
        AirParams, REFERENCE_SOUND_PRESSURE_PA, TyreMetricParams, TyreRecord, TyreReport,
        swept_volume,
    },
};
#[cfg(test)]
mod tests;
