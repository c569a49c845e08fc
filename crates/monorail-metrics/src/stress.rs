//! Elastic-component stress, Eq. (27) as docs/method.md §4.3 reads it: σ = F_s/A_s with F_s the
//! r.m.s. of the dynamic part of the resultant force, and its peak.
//!
//! The force record is the component's force vector (x, y, z in N, any fixed frame). Its
//! dynamic part is the vector F_d(t) = F(t) − F_static, and the stress uses its magnitude:
//! σ_rms = √(mean |F_d|²)/A_s and σ_peak = max |F_d|/A_s, Pa. Taking the magnitude of the
//! vector difference (rather than |F| − |F_static|) counts a lateral oscillation on top of a
//! vertical preload at its full size; with `StaticForce::Mean`, σ_rms·A_s is
//! √(var F_x + var F_y + var F_z), independent of the frame's orientation.
//!
//! Fatigue: the damage-equivalent stress range σ_eq (ASTM E1049-85 rainflow counting, Basquin
//! S–N curve, Miner's rule; [`crate::FatigueParams`]). Each force axis is counted on its own and
//! the three damage sums add (Miner's rule over independent damage processes):
//! σ_eq = (Σ_axes Σᵢ nᵢ(ΔFᵢ/A_s)ᵐ / N_eq)^(1/m) with N_eq = f_eq·T, T the record's duration.
//! A static offset does not change a range, so σ_eq needs no static force; the mean-stress
//! effect (Goodman, Gerber) is not applied.

use crate::{
    error::{MetricsError, RecordId},
    fatigue::{FatigueParams, RainflowCounter},
    lanes::{self, LANES},
    record::{check_positive, locate_non_finite},
};

/// The static (equilibrium) force subtracted from an elastic component's record.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum StaticForce {
    /// The time mean of the record, per component (for measured data, or a simulation that
    /// starts from equilibrium).
    Mean,
    /// A known static force [x, y, z], N (e.g. the preload at static equilibrium).
    Given([f64; 3]),
}

/// Cross-section area of one elastic component. Validated at construction (and when
/// deserialised).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "ComponentParamsFields")]
pub struct ComponentParams {
    cross_section_area_m2: f64,
}

/// The unvalidated fields of [`ComponentParams`], for deserialisation.
#[derive(serde::Deserialize)]
struct ComponentParamsFields {
    cross_section_area_m2: f64,
}

impl TryFrom<ComponentParamsFields> for ComponentParams {
    type Error = MetricsError;

    fn try_from(fields: ComponentParamsFields) -> Result<Self, MetricsError> {
        Self::new(fields.cross_section_area_m2)
    }
}

impl ComponentParams {
    /// A component of cross-section area `cross_section_area_m2` (A_s, m², positive and
    /// finite; a catalogue value).
    pub fn new(cross_section_area_m2: f64) -> Result<Self, MetricsError> {
        Ok(Self {
            cross_section_area_m2: check_positive("cross_section_area_m2", cross_section_area_m2)?,
        })
    }

    /// Cross-section area A_s, m².
    pub fn cross_section_area_m2(&self) -> f64 {
        self.cross_section_area_m2
    }
}

/// The force record of one elastic component (e.g. a gearbox bushing set).
///
/// Components not recorded may be empty slices and count as zero: give only `force_z_n` for a
/// scalar (resultant or axial) force record. At least one must be non-empty, and the non-empty
/// ones must have equal lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComponentRecord<'a> {
    /// Force component x, N.
    pub force_x_n: &'a [f64],
    /// Force component y, N.
    pub force_y_n: &'a [f64],
    /// Force component z, N.
    pub force_z_n: &'a [f64],
    /// The static force removed before the r.m.s.
    pub static_force: StaticForce,
    /// Cross-section area.
    pub params: ComponentParams,
}

/// The stress of one elastic component.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ComponentReport {
    /// σ of Eq. (27) from the r.m.s. dynamic force, Pa. Enters g₄ (Eq. 36).
    pub stress_rms_pa: f64,
    /// Peak dynamic stress max|F_d|/A_s, Pa.
    pub stress_peak_pa: f64,
    /// Damage-equivalent stress range σ_eq at the equivalent frequency (module docs), Pa.
    pub stress_damage_equivalent_pa: f64,
}

/// Stress of component `component_idx` of a record sampled at `sample_rate_hz`; `zeros` is
/// scratch for absent force components, `counter` the rainflow stack.
pub(crate) fn component_stress(
    record: &ComponentRecord<'_>,
    component_idx: usize,
    sample_rate_hz: f64,
    fatigue: &FatigueParams,
    zeros: &mut Vec<f64>,
    counter: &mut RainflowCounter,
) -> Result<ComponentReport, MetricsError> {
    let fields: [(&'static str, &[f64]); 3] = [
        ("force_x_n", record.force_x_n),
        ("force_y_n", record.force_y_n),
        ("force_z_n", record.force_z_n),
    ];
    let Some(&(_, first)) = fields.iter().find(|(_, s)| !s.is_empty()) else {
        return Err(MetricsError::EmptyRecord {
            record: RecordId::Component { component: component_idx, field: "force_z_n" },
        });
    };
    let n = first.len();
    for (field, samples) in fields {
        if !samples.is_empty() && samples.len() != n {
            return Err(MetricsError::LengthMismatch {
                record: RecordId::Component { component: component_idx, field },
                len: samples.len(),
                expected: n,
            });
        }
    }
    if zeros.len() < n {
        zeros.resize(n, 0.0);
    }
    fn axis<'s>(samples: &'s [f64], zeros: &'s [f64]) -> &'s [f64] {
        if samples.is_empty() { zeros } else { samples }
    }
    let zeros = &zeros[..n];
    let (x, y, z) = (
        axis(record.force_x_n, zeros),
        axis(record.force_y_n, zeros),
        axis(record.force_z_n, zeros),
    );
    let n_f = n as f64;
    let [sx, sy, sz] = match record.static_force {
        StaticForce::Mean => [lanes::sum(x) / n_f, lanes::sum(y) / n_f, lanes::sum(z) / n_f],
        StaticForce::Given(force) => force,
    };
    // Eight lanes (crate::lanes) over fixed-size chunks; NaN is caught through the sum below.
    let mut sum_lanes = [0.0; LANES];
    let mut max_lanes = [0.0; LANES];
    let (x_chunks, _) = x.as_chunks::<LANES>();
    let (y_chunks, _) = y.as_chunks::<LANES>();
    let (z_chunks, _) = z.as_chunks::<LANES>();
    for ((cx, cy), cz) in x_chunks.iter().zip(y_chunks).zip(z_chunks) {
        for l in 0..LANES {
            let (dx, dy, dz) = (cx[l] - sx, cy[l] - sy, cz[l] - sz);
            let r2 = dx * dx + dy * dy + dz * dz;
            sum_lanes[l] += r2;
            max_lanes[l] = if r2 > max_lanes[l] { r2 } else { max_lanes[l] };
        }
    }
    let mut sum_sq = lanes::total(&sum_lanes);
    let mut max_sq = max_lanes.iter().copied().fold(0.0_f64, f64::max);
    for i in n - n % LANES..n {
        let (dx, dy, dz) = (x[i] - sx, y[i] - sy, z[i] - sz);
        let r2 = dx * dx + dy * dy + dz * dz;
        sum_sq += r2;
        max_sq = max_sq.max(r2);
    }
    let area = record.params.cross_section_area_m2;
    let m = fatigue.basquin_exponent();
    let damage_sum: f64 = [record.force_x_n, record.force_y_n, record.force_z_n]
        .iter()
        .filter(|s| !s.is_empty())
        .map(|s| counter.damage_sum(s, m))
        .sum();
    // Ranges in N: divide the sum by A_sᵐ, i.e. the equivalent range by A_s.
    let equivalent_force_n = fatigue.equivalent_range(damage_sum, n_f / sample_rate_hz);
    let report = ComponentReport {
        stress_rms_pa: (sum_sq / n_f).sqrt() / area,
        stress_peak_pa: max_sq.sqrt() / area,
        stress_damage_equivalent_pa: equivalent_force_n / area,
    };
    if !(report.stress_rms_pa.is_finite()
        && report.stress_peak_pa.is_finite()
        && report.stress_damage_equivalent_pa.is_finite())
    {
        for (field, samples) in fields {
            locate_non_finite(samples, RecordId::Component { component: component_idx, field })?;
        }
        if let StaticForce::Given(force) = record.static_force
            && let Some(&value) = force.iter().find(|f| !f.is_finite())
        {
            return Err(MetricsError::InvalidParameter {
                field: "static_force",
                requirement: "finite",
                value,
            });
        }
        return Err(crate::comfort::non_finite_error(&[]));
    }
    Ok(report)
}
