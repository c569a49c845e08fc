//! Ride comfort (Sperling, ISO 2631), tyre wear, component stress and wheel-noise metrics and
//! the weighted objective of the paper's Eqs. (22)–(37).
//!
//! This crate is pure post-processing of plain, uniformly sampled records (`&[f64]` slices with
//! a sample rate). Its metrics do not know how a record was produced: a simulated run and a
//! measured accelerometer file feed it the same way (the `monorail-vehicle` crate maps its runs
//! onto these records). It depends on no simulator. SI units
//! throughout (m/s², N, m, Pa); the Sperling constant's own unit (g) is handled inside.
//! Equation numbers are the paper's; docs/method.md §4 is the specification where the
//! paper is silent or wrong.
//!
//! # What is computed
//!
//! | metric | definition | entry point |
//! |---|---|---|
//! | Sperling index W | GB/T 5599-2019, Eqs. (22)–(24) | [`sperling_index`], [`ComfortAnalyser`] |
//! | ISO 2631-1 weighted r.m.s. | Wk (vertical), Wd (lateral) | [`iso2631_weighted_rms`], [`IsoWeighting`] |
//! | tyre wear index WI | Eqs. (25)–(26), N/m² | [`TyreRecord`] → [`TyreReport`] |
//! | tread wear rate E′/(2πRH) | frictional energy per tread area per metre, N/m² | [`TyreReport`] |
//! | wheel noise level L, acoustic pressure p_rms | Eqs. (28)–(32), dB, Pa | [`TyreRecord`] → [`TyreReport`] |
//! | elastic-component stress σ: r.m.s., peak | Eq. (27), Pa | [`ComponentRecord`] → [`ComponentReport`] |
//! | damage-equivalent stress range σ_eq | ASTM E1049-85 rainflow, Basquin, Miner; Pa | [`ComponentReport`], [`RainflowCounter`] |
//! | all of a run | | [`MetricsWorkspace`], [`evaluate_run`] → [`PerformanceReport`] |
//! | all of a run, fed as it goes | bounded state, same report | [`RunAccumulator`] → [`PerformanceReport`] |
//! | objective ob | Eqs. (33)–(37) | [`Objective::evaluate`] → [`ObjectiveReport`] |
//!
//! # Sperling index (GB/T 5599-2019)
//!
//! Per spectral line, W_i = 7.08·(A_i³F(f_i)/f_i)^{1/10} with A_i the **peak amplitude in g**
//! of line i (docs/method.md §4.1; equivalently 3.57 with A in m/s² or 0.896 with A in cm/s², see
//! [`SperlingConstant`]), F(f) the vertical (Eq. 23) or lateral (Eq. 24) frequency correction
//! ([`frequency_correction`]), and the lines combine as W = (Σ W_i¹⁰)^{1/10} over the band
//! (default 0.5–40 Hz). The procedure of [`ComfortAnalyser`]:
//! 1. cut the record into segments of N = round(T·fs) samples, T = 5 s by default (`None`: the
//!    whole record), with a configurable overlap; a trailing partial segment is not analysed;
//! 2. remove the segment's mean (default), its least-squares line, or nothing ([`Detrend`]);
//! 3. apply the window ([`Window`]): rectangular (default), or periodic Hann with the energy
//!    correction √(8/3) or the amplitude correction 2;
//! 4. FFT; A_k = c·2|X_k|/N (c the window correction; |X_k|/N at the Nyquist line);
//! 5. W of the segment over the lines with low ≤ f_k ≤ high;
//! 6. combine the segments ([`SegmentCombination`]): their mean (default), their maximum, or
//!    (mean W¹⁰)^{1/10} (the index of the cube-averaged spectrum).
//!
//! The standard leaves window, overlap, detrending and averaging open, and the cubic form is not
//! energy-preserving, so these options change the value (docs/method.md §4.1.1: 1.714 rectangular
//! against 1.649 energy-corrected Hann for the same sinusoid): they are explicit fields of
//! [`SperlingConfig`], never hidden defaults. [`SperlingConfig::gbt_5599_2019`] is the
//! project's reading. Why the mean of segments: it is the lowest-variance estimate of a
//! stationary run's index and a smooth function of the vehicle parameters, which the optimiser
//! needs; `Maximum` gives the worst 5 s instead. The rating ([`SperlingRating`]) follows the
//! passenger-vehicle limits: W < 2.5 excellent, < 2.75 good, < 3.0 acceptable.
//!
//! # ISO 2631-1
//!
//! The weighted r.m.s. a_w = √(mean a_w²(t)) of the whole record, with the Wk (vertical) or Wd
//! (horizontal) weighting built from the standard's analogue filters (band limits 0.4 and
//! 100 Hz, acceleration–velocity transition, upward step). The weighting is applied in the
//! frequency domain — exact in magnitude at every DFT line, free of the bilinear transform's
//! frequency warping and of an IIR filter's start-up transient — and Parseval's theorem gives
//! the r.m.s. (see [`IsoWeighting`]).
//!
//! # Tyres, components, noise
//!
//! Wear (Eqs. 25–26): per tyre, the time average of (|F_x s_x| + |F_y s_y|)/A_t with
//! A_t = 2H√(R² − (R − δ)²) from the instantaneous radial deflection δ
//! ([`monorail_tyre::contact_patch_area`]); instants out of contact (δ ≤ 0) contribute zero.
//!
//! Noise (Eqs. 28–32), as docs/method.md §4.4 interprets the paper: V₀ is the air volume trapped in
//! the tread and contact zone (a per-tyre parameter, [`TyreMetricParams`]); V = V₀ − ΔV(t) with
//! ΔV the volume the deflection sweeps over the contact patch, H times the circular segment of
//! height δ ([`swept_volume`]); p = p₀(V₀/V)^α with α = 1.402 and p₀ = ρ₀c₀²/α
//! ([`AirParams`]); the acoustic pressure is p − p̄; L = 20·log10(p_rms/p_ref),
//! p_ref = 2·10⁻⁵ Pa, floored at 0 dB so a silent tyre scores 0 rather than −∞. The pressure
//! is evaluated through a per-tyre polynomial verified against the exact formula (within
//! ~1e-10 relative), which makes it 30× cheaper than four transcendental calls per sample.
//!
//! Stress (Eq. 27): per component, σ = √(mean |F − F_static|²)/A_s from the force vector
//! (three components, any of them empty if not recorded), and the peak max|F − F_static|/A_s;
//! the static force is the record's mean or a given vector ([`StaticForce`]). Fatigue: the
//! damage-equivalent stress range of the rainflow-counted force axes (ASTM E1049-85 §5.4.4) on
//! a Basquin S–N curve of exponent m ([`FatigueParams`], default m = 5, f_eq = 1 Hz).
//!
//! # Objective (Eqs. 33–37)
//!
//! g₁ = (W_y + W_z)/(W_y0 + W_z0), g₂ … g₄ the wear, noise and stress totals over the baseline's
//! in the chosen [`MetricForms`] — by default the tread wear rate, the acoustic energy ratio
//! Σp²/Σp₀² = 10^(ΔL/10) and the damage-equivalent stress; [`MetricForms::paper`] gives the
//! paper's ΣWI_k, ΣL_k (dB) and Σσ_k (r.m.s.) —, ob = Σ wᵢgᵢ with wᵢ ≥ 0, Σwᵢ = 1 (default ¼
//! each). W_y, W_z are the largest indices over the sensor points by default
//! ([`SensorAggregation`]). A run scores ob = 1 against itself.
//!
//! # Performance
//!
//! A [`MetricsWorkspace`] (or [`ComfortAnalyser`]) owns the FFT planner, the current plans,
//! per-line tables and all scratch; reuse one per thread. After the first run of a given shape,
//! [`MetricsWorkspace::evaluate_into`] allocates nothing. Lateral and vertical records of a
//! sensor point share one complex FFT (z = y + i·z), and the Sperling sum needs no power per
//! line (W¹⁰ is summed directly). `benches/report.rs` times a full report of a 20 s, 500 Hz run
//! with 24 tyres, 8 components and 3 sensor points; `benches/README.md` has the figures.
//!
//! # Example: the Sperling index of an accelerometer record
//!
//! ```
//! use monorail_metrics::{
//!     AccelerationRecord, Direction, IsoWeighting, SperlingConfig, SperlingRating,
//!     iso2631_weighted_rms, sperling_index,
//! };
//!
//! // 20 s of vertical car-body acceleration at 500 Hz, m/s² (here a 0.3 m/s² sway at 1.2 Hz
//! // plus a 0.1 m/s² vibration at 9 Hz; read your logger's column instead).
//! let rate_hz = 500.0;
//! let samples: Vec<f64> = (0..10_000)
//!     .map(|i| {
//!         let t = i as f64 / rate_hz;
//!         0.3 * (std::f64::consts::TAU * 1.2 * t).sin()
//!             + 0.1 * (std::f64::consts::TAU * 9.0 * t).sin()
//!     })
//!     .collect();
//! let record = AccelerationRecord::in_m_per_s2(&samples, rate_hz);
//!
//! // GB/T 5599-2019 as this project reads it: 5 s segments, rectangular window, 0.5–40 Hz.
//! let config = SperlingConfig::gbt_5599_2019();
//! let report = sperling_index(&record, Direction::Vertical, &config)?;
//! assert_eq!(report.segments.len(), 4);
//! assert!(report.index > 1.0 && report.index < 2.5);
//! assert_eq!(report.rating, SperlingRating::Excellent);
//!
//! // Both lines sit on 0.2 Hz FFT lines, so W is the 10th-power sum of the closed forms
//! // 7.08·((A/g₀)³F(f)/f)^{1/10}, F = 0.325f² below 5.9 Hz and 400/f² above.
//! let g0 = monorail_metrics::STANDARD_GRAVITY_M_PER_S2;
//! let w1 = 7.08 * ((0.3 / g0).powi(3) * 0.325 * 1.2).powf(0.1);
//! let w2 = 7.08 * ((0.1 / g0).powi(3) * 400.0 / 9.0f64.powi(3)).powf(0.1);
//! assert!((report.index - (w1.powi(10) + w2.powi(10)).powf(0.1)).abs() < 1e-9);
//!
//! // The ISO 2631-1 Wk-weighted r.m.s. of the same record, m/s².
//! let a_wk = iso2631_weighted_rms(&record, IsoWeighting::Wk)?;
//! assert!(a_wk > 0.0);
//! # Ok::<(), monorail_metrics::MetricsError>(())
//! ```
//!
//! For many records, build one [`ComfortAnalyser`] and call
//! [`ComfortAnalyser::sperling_into`] to reuse its plans and buffers.

mod comfort;
mod error;
mod fatigue;
mod iso2631;
mod lanes;
mod noise;
mod objective;
mod record;
mod report;
mod spectrum;
mod sperling;
mod stream;
mod stress;
mod tyres;

pub use crate::{
    comfort::{ComfortAnalyser, iso2631_weighted_rms, sperling_index},
    error::{MetricsError, RecordId},
    fatigue::{FatigueParams, RainflowCounter, RainflowCycle, RainflowStream},
    iso2631::IsoWeighting,
    objective::{MetricForms, NoiseForm, Objective, ObjectiveReport, StressForm, WearForm},
    record::{AccelerationRecord, AccelerationUnit, STANDARD_GRAVITY_M_PER_S2},
    report::{
        MetricTotals, MetricsConfig, MetricsWorkspace, PerformanceReport, RunRecord,
        SensorAggregation, SensorPointRecord, SensorPointReport, evaluate_run,
    },
    sperling::{
        Detrend, Direction, SegmentCombination, SperlingConfig, SperlingConstant, SperlingRating,
        SperlingReport, Window, frequency_correction, sperling_line_index,
    },
    stream::{BlockedMoments, DEFAULT_BLOCK_S, RunAccumulator},
    stress::{ComponentParams, ComponentRecord, ComponentReport, StaticForce},
    tyres::{
        AirParams, REFERENCE_SOUND_PRESSURE_PA, TyreMetricParams, TyreRecord, TyreReport,
        swept_volume,
    },
};
#[cfg(test)]
mod tests;
