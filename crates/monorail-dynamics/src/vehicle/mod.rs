//! The suspended (SAFEGE-type) monorail vehicle on top of the generic multibody core.
//!
//! - [`VehicleDescription`]: the TOML description (vehicle, irregularity, run options), with
//!   validation naming the offending field; [`VehicleDescription::safege_default`] is
//!   `fixtures/vehicle.toml` (AW0, 60 km/h).
//! - [`ParamId`], [`ParameterCatalogue`]: the 34 parameters of METHOD §2.1 and the correction
//!   coefficients k = 10ˣ·k₀ of Eq. (21).

mod catalogue;
mod error;
mod params;

#[cfg(test)]
mod tests;

pub use self::{
    catalogue::{
        BogiePosition, CatalogueEntry, DEFAULT_X_RANGE, N_PARAMS, ParamId, ParameterCatalogue,
        SuspensionParam, correction_factor,
    },
    error::VehicleError,
    params::{
        AirSpringParams, BodyParams, BogieGeometry, BogieLayout, BushingParams,
        CorneringStiffnessChoice, GRAVITY_M_PER_S2, GuidewayParams, IntegratorChoice,
        IrregularityParams, LateralLawChoice, MIN_OUTPUT_RATE_HZ, PairCoherence, RodParams,
        RunConfig, SensorParams, SpectrumFamily, SuspensionParams, TractionControlParams,
        TyreParams, VehicleDescription, VehicleParams,
    },
};
