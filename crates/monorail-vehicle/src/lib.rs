//! The suspended (SAFEGE-type) monorail vehicle on top of the generic multibody core.
//!
//! - [`VehicleDescription`]: the TOML description (vehicle, irregularity, run options), with
//!   validation naming the offending field; [`VehicleDescription::safege_default`] is
//!   `data/vehicle.toml` (AW0, 60 km/h).
//! - [`ParamId`], [`ParameterCatalogue`]: the 34 parameters of docs/method.md §2.3 and the correction
//!   coefficients k = 10ˣ·k₀ of Eq. (21).
//! - [`VehicleModel`]: the 11 bodies, their joints and suspension, 24 [`TyreContact`]s with a
//!   spin state each, on a [`monorail_track::Guideway`]; [`VehicleModel::equilibrium`],
//!   [`VehicleModel::modal_analysis`] and [`VehicleModel::run`] / [`run_case`] (constant speed
//!   on straight track from static equilibrium, fixed-rate output as a [`RunOutput`]).
//!
//! A model owns all its state (the guideway is shared read-only through an `Arc`), so runs in
//! parallel threads share nothing mutable. See `docs/vehicle.md` of the repository for the model
//! and its validation.
//!
//! # Example: the default vehicle's ride
//! ```
//! use monorail_metrics::MetricsConfig;
//! use monorail_vehicle::{VehicleDescription, metrics::performance_report, run_case};
//!
//! let mut description = VehicleDescription::safege_default();
//! description.run.duration_s = 7.0; // a 2 s transient, then one 5 s Sperling window
//! let output = run_case(&description)?;
//! assert_eq!(output.sensors.len(), 3); // front, centre and rear floor points
//! let report = performance_report(&output, &MetricsConfig::project_default())?;
//! assert!(report.lateral_sperling > 0.5 && report.lateral_sperling < 3.0);
//! assert!(report.vertical_sperling > 0.5 && report.vertical_sperling < 3.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod catalogue;
mod contact;
mod drive;
mod equilibrium;
mod error;
mod excitation;
mod frame;
mod linear_tyre;
pub mod metrics;
mod modal;
mod model;
mod params;
mod run;
mod scenario;
mod summary;

#[cfg(test)]
mod tests;

pub use self::{
    catalogue::{
        BogiePosition, CatalogueEntry, DEFAULT_X_RANGE, N_PARAMS, ParamId, ParameterCatalogue,
        SuspensionParam, correction_factor,
    },
    contact::{ContactState, ContactSurface, TyreContact, TyreSample},
    drive::{DRIVE_BANDWIDTH_HZ, DRIVE_DAMPING_RATIO, DriveController, MOTOR_TIME_CONSTANT_S},
    equilibrium::{Equilibrium, FORCE_TOLERANCE, SPIN_RATE_TOLERANCE},
    error::VehicleError,
    excitation::FADE_IN_M,
    frame::{FrameInertia, FrameMotion, FrameState, SpeedPhase, SpeedProfile, VehicleElement},
    linear_tyre::{LinearContact, RailProfile},
    modal::{CarBodyMode, VehicleModal},
    model::{
        BodyInfo, BogieEnd, ComponentInfo, Side, StopInfo, TyreInfo, VehicleModel, VehicleSystem,
        WheelKind,
    },
    params::{
        AirSpringParams, BodyParams, BogieGeometry, BogieLayout, BushingParams,
        CorneringStiffnessChoice, GuidewayParams, IntegratorChoice, IrregularityParams,
        LateralLawChoice, LoadCase, MIN_OUTPUT_RATE_HZ, PairCoherence, PayloadParams, RodParams,
        RunConfig, SensorParams, SpectrumFamily, StopParams, SuspensionParams,
        TractionControlParams, TyreParams, VehicleDescription, VehicleParams,
    },
    run::{
        BodySeries, ClearanceEnvelope, ComponentSeries, CurvingSeries, RunOutput, RunStats,
        SENSOR_NAMES, SensorSeries, StopSeries, TyreSeries, run_case,
    },
    scenario::{BUILTIN_SCENARIOS, ROUTE_END_MARGIN_M, Scenario},
    summary::{
        AirSpringSummary, CurvingSummary, RunSummary, StopSummary, SummaryStream, TyreSummary,
    },
};
