//! Track irregularity for four-rail (SAFEGE-type) guideways: spectra, seeded profile
//! synthesis, O(1) sampling, and a Welch PSD estimator.
//!
//! A suspended monorail's tyres touch four surfaces (the paper's Fig. 2): the left and right
//! side walls of the box girder (guide and stable wheels) and the left and right running
//! surfaces (driving wheels). This crate turns a power spectral density per surface into a
//! reproducible random profile and lets a vehicle model read value and slope at any track
//! position. It knows nothing about vehicles, time or files.
//!
//! # Conventions
//! - **One-sided PSD in rad/m.** Every [`Psd`] returns G(Ω) in m²/(rad/m) with Ω in rad/m and
//!   σ² = ∫₀^∞ G dΩ. (A two-sided S has G = 2S; a per-cycle G_n has G(Ω) = G_n(Ω/2π)/2π.)
//! - **Track frame:** x forward along the track, y left, z up (METHOD.md §1). Side-wall
//!   irregularity is a displacement of the wall in +y, running-surface irregularity a
//!   displacement in +z; see [`Rail`]. Slopes are d/dx, dimensionless.
//! - SI units throughout; a tyre at x = V·t + offset gets its excitation with the right delay
//!   simply by sampling at that x (reference formulas §5.2).
//!
//! # Spectra
//! - [`PowerLawPsd`]: the paper's Eq. (19), G = a/(Ωⁿ + βⁿ), a in m²·(rad/m)^(n−1).
//! - [`RailwayPsd`]: G = A·Ω_c²/[(Ω² + Ω_r²)(Ω² + Ω_c²)]. [`RailwayPsd::german`] gives the German
//!   low/high-interference vertical and alignment spectra (vehicle-data.md §2a(iii); the
//!   defaults), [`RailwayPsd::fra`] the US FRA classes 4–6 (§2a(ii), cm² converted to m²).
//! - [`TabulatedPsd`]: measured spectra from CSV, log-log interpolated; errors name the line.
//!
//! # Synthesis
//! [`synthesise_profile`] makes one profile over a [`WavelengthBand`] [λmin, λmax] with a
//! [`SynthesisMethod`]: `Harmonic` (the paper's Monte Carlo harmonic superposition, random
//! phases and jittered wavenumbers) or `InverseFft` (rustfft, for long profiles). Both give a
//! profile whose variance is ∫_band G dΩ ([`band_variance_m2`]) and whose Welch estimate
//! ([`welch_psd`]) matches G. Randomness comes only from a caller's `Xoshiro256PlusPlus`.
//!
//! # Guideway
//! [`Guideway::generate`] synthesises the four rails from a [`GuidewayConfig`]; rail r draws
//! from its own stream [`rail_rng`]`(seed, r)` (the master stream advanced r jumps of 2¹²⁸), so
//! changing one rail's spectrum, band or method leaves the other three bit-identical.
//! [`Guideway::sample`] and [`Guideway::sample_all`] evaluate value and slope by C¹ cubic
//! Hermite interpolation on the uniform grid, in O(1) and without allocating: they are meant
//! to be called inside an integrator's right-hand side. [`Guideway::geometry_at`] returns the
//! design geometry ([`TrackGeometry`]): straight now; curves (radius, cant, transition) will be
//! new variants without changing these signatures.
//!
//! # Example
//! ```
//! use monorail_track::{GermanLevel, Guideway, GuidewayConfig, Rail};
//!
//! // 200 m of German low-interference track at 5 cm spacing, seed 7.
//! let config = GuidewayConfig::german(GermanLevel::LowInterference, 200.0, 0.05, 7);
//! let guideway = Guideway::generate(&config)?;
//! let speed_m_per_s = 20.0;
//! let (time_s, tyre_offset_m) = (1.5, 3.2);
//! let x_m = speed_m_per_s * time_s + tyre_offset_m;
//! let running = guideway.sample(Rail::LeftRunning, x_m);
//! let vertical_velocity_m_per_s = speed_m_per_s * running.slope;
//! assert!(running.value_m.abs() < 0.05 && vertical_velocity_m_per_s.is_finite());
//! let all = guideway.sample_all(x_m);
//! assert_eq!(all[Rail::LeftRunning.index()], running);
//! # Ok::<(), monorail_track::TrackError>(())
//! ```

mod error;
mod guideway;
mod psd;
mod synthesis;
mod table;
#[cfg(test)]
mod tests;
mod welch;

pub use crate::{
    error::TrackError,
    guideway::{
        GeometrySample, Guideway, GuidewayConfig, Rail, RailConfig, RailSample, TrackGeometry,
        rail_rng,
    },
    psd::{
        Direction, FraClass, GermanLevel, PowerLawPsd, Psd, RailwayPsd, WavelengthBand,
        band_variance_m2,
    },
    synthesis::{SynthesisMethod, synthesise_profile},
    table::TabulatedPsd,
    welch::{PsdEstimate, WelchConfig, welch_psd},
};
