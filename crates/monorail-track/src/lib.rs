//! Track irregularity for four-rail (SAFEGE-type) guideways: spectra, seeded profile
//! synthesis, O(1) sampling, and a Welch PSD estimator.
//!
//! A suspended monorail's tyres touch four surfaces (the paper's Fig. 2): the left and right
//! side walls of the box girder (guide and stable wheels) and the left and right running
//! surfaces (driving wheels). This crate turns a power spectral density per surface into a
//! reproducible random profile and lets a vehicle model read value and slope at any track
//! position. It knows nothing about vehicles, time or files; it depends on no other monorail
//! crate.
//!
//! # Conventions
//! - **One-sided PSD in rad/m.** Every [`Psd`] returns G(Ω) in m²/(rad/m) with the angular
//!   wavenumber Ω = 2π/λ in rad/m and σ² = ∫₀^∞ G dΩ. A two-sided S(Ω) on (−∞, ∞) has G = 2S;
//!   a spectrum per cycle/m, G_n(n), has G(Ω) = G_n(Ω/2π)/2π (docs/method.md §9.1). The
//!   German and FRA spectra are read one-sided, as they are usually quoted; check against the
//!   σ the source reports if it gives one ([`band_variance_m2`]).
//! - **Track frame:** x forward along the track, y left, z up (docs/method.md §1.2; signs §1.5). A
//!   positive side-wall irregularity displaces that wall in +y (both walls), a positive
//!   running-surface irregularity displaces that surface in +z (see [`Rail`]). Slopes are d/dx
//!   (m/m).
//! - SI units everywhere. A tyre at x = V·t + offset gets its excitation with the right time
//!   delay simply by sampling at that x; its surface velocity is V·slope (docs/method.md
//!   §9.4: no conversion of the spectrum to time is needed).
//!
//! # Spectra
//! - [`PowerLawPsd`]: the paper's Eq. (19), G = a/(Ωⁿ + βⁿ) with β in rad/m and
//!   **a in m²·(rad/m)^(n−1)** (so G is in m²/(rad/m); for n = 2, a in m²·rad/m).
//! - [`RailwayPsd`]: G = A·Ω_c²/[(Ω² + Ω_r²)(Ω² + Ω_c²)], A in m²·rad/m.
//!   [`RailwayPsd::german`] gives the German low/high-interference vertical and alignment
//!   spectra (docs/method.md §9.2; the defaults: vertical on the running surfaces,
//!   alignment on the walls); [`RailwayPsd::fra`] gives the US FRA classes 4–6 (same section,
//!   whose cm² coefficients are converted to m² here; Ω_r = 0, so keep λmax finite).
//! - [`TabulatedPsd`]: measured spectra from CSV (`wavenumber_rad_per_m,density`), log-log
//!   interpolated; every parse error names the line.
//! - Anything else: implement [`Psd`] (one method; it must be pure and cheap).
//!
//! # Synthesis
//! [`synthesise_profile`] makes one profile over a [`WavelengthBand`] [λmin, λmax] on a grid of
//! spacing Δx ≤ λmin/2 (Nyquist; an error otherwise) with a [`SynthesisMethod`]:
//! - `Harmonic { n_harmonics }`: the paper's Monte Carlo harmonic superposition (Shinozuka &
//!   Deodatis): N cosines in equal wavenumber cells, each at a uniformly jittered wavenumber
//!   with a uniform random phase and amplitude √(2 G ΔΩ). O(N·n_points); use
//!   N ≳ length·(Ω_hi − Ω_lo)/2π so the line spacing resolves the record.
//! - `InverseFft`: the same sum with the cosines on FFT bins, evaluated by one real inverse
//!   FFT (rustfft) of an even 2^a·3^b·5^c length ≥ max(n_points, 16 λmax/Δx). O(N log N); the
//!   method for long profiles (4 rails × 2 km at 5 mm: see `benches/README.md`).
//!
//! Both give a zero-mean, asymptotically Gaussian profile whose variance is ∫_band G dΩ and
//! whose Welch estimate ([`welch_psd`]) matches G (the crate's tests check ±1.5 dB per octave
//! and 5 % in variance). Randomness comes only from a caller's `Xoshiro256PlusPlus`.
//!
//! # Guideway
//! [`Guideway::generate`] synthesises the four rails from a [`GuidewayConfig`]
//! ([`GuidewayConfig::german`] is the default set-up). Rail r draws from its own stream
//! [`rail_rng`]`(seed, r)` — the master stream advanced r jumps of 2¹²⁸ — so changing one
//! rail's spectrum, band or method leaves the other three bit-identical, and any rail can be
//! regenerated alone. [`Guideway::from_profiles`] wraps given (measured) profiles instead.
//!
//! [`Guideway::sample`] (one rail) and [`Guideway::sample_all`] (all four) return
//! [`RailSample`] `{ value_m, slope }` by cubic Hermite interpolation with central-difference
//! node slopes (Catmull–Rom): exact at grid points, C¹ everywhere (so tyre damping forces,
//! proportional to the slope, do not jump at grid points), quadratics reproduced exactly, node
//! slope error (Ω Δx)²/6 relative for a wave of wavenumber Ω. They take O(1) time, allocate
//! nothing and never panic: outside [`Guideway::x_range_m`] the end value is held with slope
//! 0, and a NaN position gives NaN. Lay a run out so every tyre stays inside the grid.
//!
//! [`Guideway::geometry_at`] returns the design geometry ([`GeometrySample`]: curvature, cant)
//! of the [`TrackGeometry`] — straight for now. Curves (radius, cant, transition) will be new
//! `#[non_exhaustive]` variants and fields; the sampling signatures will not change.
//!
//! # Routes
//! [`Route`] is the design geometry of a line as a sequence of [`SegmentSpec`]s — straight,
//! clothoid transition, circular curve left or right, each with an optional grade change
//! (vertical curve) and cant change — validated ([`TrackError::RouteSegment`] names the
//! segment) and evaluated at any station in O(1) ([`Route::sample`]); see the `route` module.
//! The irregularities of a [`Guideway`] sit on top of it, sampled at the station.
//!
//! # Determinism
//! A profile is a pure function of (PSD, band, method, spacing, length, seed, rail). The same
//! inputs give bit-identical output on the same build and CPU; rustfft selects its SIMD kernels
//! by CPU feature, so the last bits of the FFT method may differ between CPUs.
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
//! let all = guideway.sample_all(x_m); // in Rail::ALL order
//! assert_eq!(all[Rail::LeftRunning.index()], running);
//! # Ok::<(), monorail_track::TrackError>(())
//! ```
//!
//! Checking a profile against its target:
//! ```
//! use monorail_track::{
//!     Direction, GermanLevel, RailwayPsd, SynthesisMethod, WavelengthBand, WelchConfig,
//!     band_variance_m2, rail_rng, Rail, synthesise_profile, welch_psd,
//! };
//!
//! let psd = RailwayPsd::german(GermanLevel::HighInterference, Direction::Alignment);
//! let band = WavelengthBand::new(1.0, 50.0)?;
//! let mut rng = rail_rng(1, Rail::RightGuide);
//! let profile =
//!     synthesise_profile(&psd, &band, SynthesisMethod::InverseFft, 0.1, 100_000, &mut rng)?;
//! let estimate = welch_psd(&profile, 0.1, &WelchConfig::half_overlap(4096))?;
//! let variance: f64 = profile.iter().map(|z| z * z).sum::<f64>() / profile.len() as f64;
//! assert!((variance / band_variance_m2(&psd, &band) - 1.0).abs() < 0.1);
//! assert_eq!(estimate.wavenumber_rad_per_m.len(), estimate.density.len());
//! # Ok::<(), monorail_track::TrackError>(())
//! ```

mod error;
mod guideway;
mod psd;
mod route;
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
    route::{
        ROUTE_SPACING_M, Route, RouteLimits, RouteSample, RouteSpec, SegmentKind, SegmentSpec, Turn,
    },
    synthesis::{SynthesisMethod, synthesise_profile},
    table::TabulatedPsd,
    welch::{PsdEstimate, WelchConfig, welch_psd},
};
