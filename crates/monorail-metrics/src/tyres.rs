//! Per-tyre metrics: the wear index (Eqs. 25–26) and the wheel-noise level (Eqs. 28–32, as
//! docs/method.md §4.4 interprets them).
//!
//! # Wear (Eqs. 25–26, docs/method.md §4.2)
//! WI = (1/T)∫ (|F_x s_x| + |F_y s_y|)/A_t dt, N/m², with the contact area
//! A_t = 2H√(R² − (R − δ)²) from the instantaneous radial deflection δ
//! ([`monorail_tyre::contact_patch_area`]). The record is uniformly sampled, so the time
//! average is the mean over all samples; instants with δ ≤ 0 (out of contact) contribute zero
//! and still count in T, so a tyre that leaves the surface half the time wears at half the rate.
//! F_y and s_y are along the tyre's axial direction (vertical for guide and stable wheels,
//! docs/method.md §1.4).
//!
//! # Wear as a depth-wear rate (the project's default form)
//! Dividing by the instantaneous contact area makes WI a contact *pressure* of frictional power:
//! a softer tyre "wears less" because its patch grows, and the small side-wheel patches dominate
//! any sum. What removes tread is the frictional energy (Archard, J. Appl. Phys. 24, 1953, in the
//! energy form of Fouvry et al., Wear 255, 2003: worn volume ∝ dissipated energy), and it is spread over the whole
//! tread, not the instantaneous patch. So, per tyre:
//! - the frictional work per distance run E′ = (1/T)∫(|F_x s_x| + |F_y s_y|) dt, N = J/m: the
//!   slip velocity is s·V, so |F s|·V is the frictional power and, at the constant running speed
//!   V, its time mean over V is the energy per metre run;
//! - the tread wear rate E′/(2πRH), N/m² = J/(m²·m): frictional energy per unit tread area per
//!   metre run. Times the tread compound's energy wear coefficient (m³/J) it is the tread-depth
//!   loss per metre run (m/m), the quantity that sets the tyre's life in kilometres.
//!
//! The records carry no speed, so E′ assumes the constant speed of the runs this crate is fed; a
//! braking run's energy per metre would weight each instant by its speed.
//!
//! # Noise (Eqs. 28–32, docs/method.md §4.4)
//! The paper derives a sound pressure from the adiabatic compression of air,
//! p/p₀ = (V₀/V)^α (Eq. 28), α = 1.402, with p₀ = ρ₀c₀²/α (Eq. 30), so Eq. (31)'s
//! (V₀/V)^α·c₀²ρ₀/α is p₀(V₀/V)^α. It does not say which volume. This crate's reading:
//! - V₀ is the air volume trapped in the tyre's tread and contact zone, a per-tyre parameter
//!   ([`TyreMetricParams::trapped_air_volume_m3`]);
//! - V(t) = V₀ − ΔV(t), where ΔV is the volume swept by the radial deflection over the contact
//!   patch: the part of the undeformed tyre (a cylinder of radius R and width H) that lies
//!   beyond the contact surface, ΔV = H·R²(2θ − sin 2θ)/2 with cos θ = 1 − δ/R (the circular
//!   segment of height δ; δ clamped to [0, R] as for A_t). For δ ≪ R, ΔV ≈ (2/3)·A_t·δ;
//! - the acoustic pressure is the fluctuation p(t) − p̄ about the record's mean, and
//!   L = 20·log10(p_rms/p_ref) with p_ref = 2·10⁻⁵ Pa (Eq. 32).
//!
//! L is floored at 0 dB (p_rms ≤ p_ref, below the threshold of hearing that defines p_ref),
//! so that a tyre whose deflection never changes scores 0 dB rather than −∞ and the sums of
//! Eq. (35) stay finite; the unfloored p_rms is reported too. A ΔV reaching V₀ is an error
//! ([`crate::MetricsError::TrappedVolumeExhausted`]): V₀ must exceed the largest swept volume.
//! This is a low-fidelity index, as the paper itself concludes.

use crate::{
    error::{MetricsError, RecordId},
    lanes::{self, LANES},
    noise::{FitScratch, PressureModel},
    record::{check_positive, locate_non_finite},
};

/// Reference sound pressure p_ref of Eq. (32), Pa.
pub const REFERENCE_SOUND_PRESSURE_PA: f64 = 2.0e-5;

/// Geometry and trapped air of one tyre, for wear and noise. Validated at construction (and
/// when deserialised).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "TyreMetricParamsFields")]
pub struct TyreMetricParams {
    radius_m: f64,
    width_m: f64,
    trapped_air_volume_m3: f64,
}

/// The unvalidated fields of [`TyreMetricParams`], for deserialisation.
#[derive(serde::Deserialize)]
struct TyreMetricParamsFields {
    radius_m: f64,
    width_m: f64,
    trapped_air_volume_m3: f64,
}

impl TryFrom<TyreMetricParamsFields> for TyreMetricParams {
    type Error = MetricsError;

    fn try_from(fields: TyreMetricParamsFields) -> Result<Self, MetricsError> {
        Self::new(fields.radius_m, fields.width_m, fields.trapped_air_volume_m3)
    }
}

impl TyreMetricParams {
    /// A tyre of unloaded radius `radius_m` (R, m), width `width_m` (H, m) and trapped air
    /// volume `trapped_air_volume_m3` (V₀, m³); all must be positive and finite.
    pub fn new(
        radius_m: f64,
        width_m: f64,
        trapped_air_volume_m3: f64,
    ) -> Result<Self, MetricsError> {
        Ok(Self {
            radius_m: check_positive("radius_m", radius_m)?,
            width_m: check_positive("width_m", width_m)?,
            trapped_air_volume_m3: check_positive("trapped_air_volume_m3", trapped_air_volume_m3)?,
        })
    }

    /// Unloaded radius R, m.
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// Width H, m.
    pub fn width_m(&self) -> f64 {
        self.width_m
    }

    /// Trapped air volume V₀, m³.
    pub fn trapped_air_volume_m3(&self) -> f64 {
        self.trapped_air_volume_m3
    }
}

/// The air of Eqs. (28)–(31): ambient pressure p₀ and heat-capacity ratio α. Validated at
/// construction (and when deserialised).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "AirParamsFields")]
pub struct AirParams {
    ambient_pressure_pa: f64,
    heat_capacity_ratio: f64,
}

/// The unvalidated fields of [`AirParams`], for deserialisation.
#[derive(serde::Deserialize)]
struct AirParamsFields {
    ambient_pressure_pa: f64,
    heat_capacity_ratio: f64,
}

impl TryFrom<AirParamsFields> for AirParams {
    type Error = MetricsError;

    fn try_from(fields: AirParamsFields) -> Result<Self, MetricsError> {
        Self::new(fields.ambient_pressure_pa, fields.heat_capacity_ratio)
    }
}

impl AirParams {
    /// Air at ambient pressure `ambient_pressure_pa` (p₀, Pa) with heat-capacity ratio
    /// `heat_capacity_ratio` (α = c_p/c_v); both positive and finite.
    pub fn new(ambient_pressure_pa: f64, heat_capacity_ratio: f64) -> Result<Self, MetricsError> {
        Ok(Self {
            ambient_pressure_pa: check_positive("ambient_pressure_pa", ambient_pressure_pa)?,
            heat_capacity_ratio: check_positive("heat_capacity_ratio", heat_capacity_ratio)?,
        })
    }

    /// Standard sea-level air: p₀ = 101 325 Pa, α = 1.402 (the paper's value).
    pub fn standard() -> Self {
        Self { ambient_pressure_pa: 101_325.0, heat_capacity_ratio: 1.402 }
    }

    /// Air given by its sound speed `sound_speed_m_per_s` (c₀) and density
    /// `density_kg_per_m3` (ρ₀): p₀ = ρ₀c₀²/α (Eq. 30), the form of Eq. (31).
    pub fn from_sound_speed(
        sound_speed_m_per_s: f64,
        density_kg_per_m3: f64,
        heat_capacity_ratio: f64,
    ) -> Result<Self, MetricsError> {
        let c0 = check_positive("sound_speed_m_per_s", sound_speed_m_per_s)?;
        let rho0 = check_positive("density_kg_per_m3", density_kg_per_m3)?;
        let alpha = check_positive("heat_capacity_ratio", heat_capacity_ratio)?;
        Self::new(rho0 * c0 * c0 / alpha, alpha)
    }

    /// Ambient pressure p₀, Pa.
    pub fn ambient_pressure_pa(&self) -> f64 {
        self.ambient_pressure_pa
    }

    /// Heat-capacity ratio α.
    pub fn heat_capacity_ratio(&self) -> f64 {
        self.heat_capacity_ratio
    }
}

/// The time records of one tyre, all of the same length, in the tyre's own frame (docs/method.md
/// §1.4: radial, rolling, axial), plus its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TyreRecord<'a> {
    /// Radial deflection δ (penetration into the surface), m; ≤ 0 out of contact.
    pub radial_deflection_m: &'a [f64],
    /// Longitudinal (rolling-direction) force F_x, N.
    pub fx_n: &'a [f64],
    /// Lateral (axial-direction) force F_y, N.
    pub fy_n: &'a [f64],
    /// Longitudinal slip s_x (dimensionless).
    pub sx: &'a [f64],
    /// Lateral slip s_y = tan α (dimensionless).
    pub sy: &'a [f64],
    /// Geometry and trapped air.
    pub params: TyreMetricParams,
}

/// Wear and noise of one tyre.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TyreReport {
    /// Wear index WI of Eq. (25), time-averaged, N/m².
    pub wear_index_n_per_m2: f64,
    /// Frictional work per distance run E′ = mean(|F_x s_x| + |F_y s_y|) in contact, N (J/m).
    pub frictional_work_per_distance_n: f64,
    /// Tread wear rate E′/(2πRH): frictional energy per unit tread area per metre run, N/m²
    /// (module docs).
    pub tread_wear_rate_n_per_m2: f64,
    /// Sound pressure level L of Eq. (32), dB re 2·10⁻⁵ Pa, floored at 0 dB.
    pub noise_level_db: f64,
    /// r.m.s. acoustic pressure (p − p̄), Pa.
    pub acoustic_pressure_rms_pa: f64,
}

/// x − sin x, accurate to a few ulps for all x ≥ 0 (a Taylor series below 0.6 avoids the
/// cancellation of the direct form; its first omitted term x¹⁷/17! is below 2·10⁻¹⁷ of the sum).
#[inline]
pub(crate) fn x_minus_sin(x: f64) -> f64 {
    if x < 0.6 {
        let x2 = x * x;
        // x³/3!·(1 − x²/(4·5)·(1 − x²/(6·7)·(1 − … ·(1 − x²/(14·15))))), nested Horner form.
        let inner = 1.0 - x2 / 210.0;
        let inner = 1.0 - x2 / 156.0 * inner;
        let inner = 1.0 - x2 / 110.0 * inner;
        let inner = 1.0 - x2 / 72.0 * inner;
        let inner = 1.0 - x2 / 42.0 * inner;
        let inner = 1.0 - x2 / 20.0 * inner;
        x2 * x / 6.0 * inner
    } else {
        x - x.sin()
    }
}

/// Volume swept by a radial deflection `deflection_m` (δ, m) of a tyre of radius `radius_m`
/// (R) and width `width_m` (H): H times the circular segment of height δ,
/// ΔV = H·R²(2θ − sin 2θ)/2, cos θ = 1 − δ/R; δ clamped to [0, R]. m³; NaN for a NaN δ.
pub fn swept_volume(radius_m: f64, width_m: f64, deflection_m: f64) -> f64 {
    // NaN stays NaN (clamp propagates it), so a corrupt record is detected downstream.
    let d = deflection_m.clamp(0.0, radius_m);
    let half_chord = (d * (2.0 * radius_m - d)).max(0.0).sqrt();
    let theta = half_chord.atan2(radius_m - d);
    0.5 * width_m * radius_m * radius_m * x_minus_sin(2.0 * theta)
}

/// Eqs. (25)–(26) at one sample: (wear power per area (|F_x s_x| + |F_y s_y|)/A_t in N/m², or
/// 0 out of contact; contact area A_t in m²).
///
/// Bit-identical to [`monorail_tyre::wear_power_per_area`] of
/// [`monorail_tyre::contact_patch_area`] for every deflection (tested), but written without
/// their branches: the branches keep the compiler from vectorising the per-sample loop, which
/// then runs twice as slow.
#[inline(always)]
pub(crate) fn wear_sample(
    radius_m: f64,
    width_m: f64,
    deflection_m: f64,
    fx_n: f64,
    sx: f64,
    fy_n: f64,
    sy: f64,
) -> (f64, f64) {
    // δ ≤ 0 (or NaN) → 0: out of contact; δ ≥ R → R, as contact_patch_length.
    let d = deflection_m.max(0.0).min(radius_m);
    let area = width_m * (2.0 * (d * (2.0 * radius_m - d)).max(0.0).sqrt());
    let power = ((fx_n * sx).abs() + (fy_n * sy).abs()) / area;
    (if area > 0.0 { power } else { 0.0 }, area)
}

/// Reusable per-tyre buffers: the half-chords of one record and the noise fit.
#[derive(Debug, Default)]
pub(crate) struct TyreScratch {
    half_chords_m: Vec<f64>,
    fit: FitScratch,
}

/// Wear and noise of tyre `tyre_idx`'s record, with `air` for Eqs. (28)–(31). `exact_noise`
/// evaluates the pressure at every sample instead of through the verified fit (for tests).
pub(crate) fn tyre_metrics(
    record: &TyreRecord<'_>,
    tyre_idx: usize,
    air: &AirParams,
    scratch: &mut TyreScratch,
    exact_noise: bool,
) -> Result<TyreReport, MetricsError> {
    let n = record.radial_deflection_m.len();
    let fields: [(&'static str, &[f64]); 5] = [
        ("radial_deflection_m", record.radial_deflection_m),
        ("fx_n", record.fx_n),
        ("fy_n", record.fy_n),
        ("sx", record.sx),
        ("sy", record.sy),
    ];
    if n == 0 {
        return Err(MetricsError::EmptyRecord {
            record: RecordId::Tyre { tyre: tyre_idx, field: "radial_deflection_m" },
        });
    }
    for (field, samples) in fields {
        if samples.len() != n {
            return Err(MetricsError::LengthMismatch {
                record: RecordId::Tyre { tyre: tyre_idx, field },
                len: samples.len(),
                expected: n,
            });
        }
    }
    let params = &record.params;
    let (radius, width) = (params.radius_m, params.width_m);
    let half_chords = &mut scratch.half_chords_m;
    half_chords.clear();
    half_chords.resize(n, 0.0);
    // One pass: wear (Eq. 25) and the half-chord a = A_t/(2H) that the noise model needs, in
    // eight lanes (crate::lanes) over fixed-size chunks so that it vectorises. The deflection
    // sum only detects a NaN/inf deflection (Eq. 26 maps NaN to "out of contact").
    let inv_two_width = 0.5 / width;
    let (delta, fx, fy, sx, sy) =
        (record.radial_deflection_m, record.fx_n, record.fy_n, record.sx, record.sy);
    let mut wear_lanes = [0.0; LANES];
    let mut work_lanes = [0.0; LANES];
    let mut deflection_lanes = [0.0; LANES];
    let mut min_lanes = [f64::INFINITY; LANES];
    let mut max_lanes = [0.0; LANES];
    let (delta_chunks, _) = delta.as_chunks::<LANES>();
    let (fx_chunks, _) = fx.as_chunks::<LANES>();
    let (fy_chunks, _) = fy.as_chunks::<LANES>();
    let (sx_chunks, _) = sx.as_chunks::<LANES>();
    let (sy_chunks, _) = sy.as_chunks::<LANES>();
    let (chord_chunks, _) = half_chords.as_chunks_mut::<LANES>();
    let chunks = delta_chunks
        .iter()
        .zip(fx_chunks)
        .zip(fy_chunks)
        .zip(sx_chunks)
        .zip(sy_chunks)
        .zip(chord_chunks.iter_mut());
    for (((((d, fx), fy), sx), sy), chords) in chunks {
        for l in 0..LANES {
            let (wear, area) = wear_sample(radius, width, d[l], fx[l], sx[l], fy[l], sy[l]);
            let work = (fx[l] * sx[l]).abs() + (fy[l] * sy[l]).abs();
            let a = area * inv_two_width;
            chords[l] = a;
            wear_lanes[l] += wear;
            work_lanes[l] += if area > 0.0 { work } else { 0.0 };
            deflection_lanes[l] += d[l];
            min_lanes[l] = if a < min_lanes[l] { a } else { min_lanes[l] };
            max_lanes[l] = if a > max_lanes[l] { a } else { max_lanes[l] };
        }
    }
    let mut wear_sum = lanes::total(&wear_lanes);
    let mut work_sum = lanes::total(&work_lanes);
    let mut deflection_sum = lanes::total(&deflection_lanes);
    let mut a_min = min_lanes.iter().copied().fold(f64::INFINITY, f64::min);
    let mut a_max = max_lanes.iter().copied().fold(0.0_f64, f64::max);
    for i in n - n % LANES..n {
        let (wear, area) = wear_sample(radius, width, delta[i], fx[i], sx[i], fy[i], sy[i]);
        let work = (fx[i] * sx[i]).abs() + (fy[i] * sy[i]).abs();
        let a = area * inv_two_width;
        half_chords[i] = a;
        wear_sum += wear;
        work_sum += if area > 0.0 { work } else { 0.0 };
        deflection_sum += delta[i];
        a_min = a_min.min(a);
        a_max = a_max.max(a);
    }
    let wear_index_n_per_m2 = wear_sum / n as f64;
    let frictional_work_per_distance_n = work_sum / n as f64;
    let tread_wear_rate_n_per_m2 =
        frictional_work_per_distance_n / (std::f64::consts::TAU * radius * width);
    if !(wear_index_n_per_m2.is_finite()
        && frictional_work_per_distance_n.is_finite()
        && deflection_sum.is_finite())
    {
        for (field, samples) in fields {
            locate_non_finite(samples, RecordId::Tyre { tyre: tyre_idx, field })?;
        }
        return Err(crate::comfort::non_finite_error(&[]));
    }
    let model = PressureModel {
        radius_m: radius,
        width_m: width,
        trapped_volume_m3: params.trapped_air_volume_m3,
        alpha: air.heat_capacity_ratio,
    };
    // u grows with a: the largest half-chord has the largest swept volume.
    if model.volume_fraction(a_max) >= 1.0 {
        let sample_idx =
            half_chords.iter().position(|&a| model.volume_fraction(a) >= 1.0).unwrap_or(0);
        return Err(MetricsError::TrappedVolumeExhausted {
            tyre: tyre_idx,
            sample_idx,
            swept_volume_m3: swept_volume(radius, width, record.radial_deflection_m[sample_idx]),
            trapped_volume_m3: params.trapped_air_volume_m3,
        });
    }
    let excess_std = model.excess_std(half_chords, a_min, a_max, &mut scratch.fit, exact_noise);
    let acoustic_pressure_rms_pa = air.ambient_pressure_pa * excess_std;
    let noise_level_db = 20.0
        * (acoustic_pressure_rms_pa.max(REFERENCE_SOUND_PRESSURE_PA) / REFERENCE_SOUND_PRESSURE_PA)
            .log10();
    Ok(TyreReport {
        wear_index_n_per_m2,
        frictional_work_per_distance_n,
        tread_wear_rate_n_per_m2,
        noise_level_db,
        acoustic_pressure_rms_pa,
    })
}
