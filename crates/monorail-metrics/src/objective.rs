//! The normalised, weighted objective of Eqs. (33)–(37).
//!
//! g₁ = (W_y + W_z)/(W_y0 + W_z0), g₂ … g₄ a run's wear, noise and stress total over its
//! baseline (initial-parameter) run's, and ob = Σ wᵢgᵢ (Eq. 37) with non-negative weights
//! summing to 1 (the paper: wᵢ = ¼). The baseline scores ob = 1 against itself.
//!
//! Which totals g₂ … g₄ compare is a choice ([`MetricForms`]):
//!
//! | g | the project's default | the paper's form |
//! |---|---|---|
//! | g₂ wear | Σ tread wear rates E′/(2πRH): frictional energy per tread area per metre run | ΣWI_k (Eq. 34): frictional power per instantaneous contact area |
//! | g₃ noise | Σp²_rms/Σp²_rms,0 = 10^(ΔL/10): the ratio of acoustic energies | ΣL_k/ΣL_0k (Eq. 35): a ratio of sums of dB |
//! | g₄ stress | Σσ_eq/Σσ_eq,0: damage-equivalent ranges (rainflow, Basquin m) | Σσ_k/Σσ_0k (Eq. 36): r.m.s. stresses |
//!
//! Why not the paper's: a sum of levels in dB depends on the reference pressure and barely moves
//! (24 tyres × ≈ 158 dB: a tenfold pressure rise on a few tyres changes it by a few per cent),
//! while the energy ratio is the change of the total sound power the tyres radiate. Dividing the
//! frictional power by the instantaneous patch rewards a softer tyre for its larger patch, and
//! the r.m.s. stress is not what limits a component's life: its fatigue damage is (ASTM E1049
//! rainflow, Miner's rule), with the peak reported beside it.

use crate::{
    error::MetricsError,
    report::{MetricTotals, PerformanceReport},
};

/// Tolerance on Σwᵢ = 1: weights written as decimals (0.1 + 0.2 + 0.3 + 0.4) do not sum to
/// exactly 1 in binary floating point; 1e-9 accepts every such rounding (a few ulps) and rejects
/// any real mistake.
const WEIGHT_SUM_TOLERANCE: f64 = 1e-9;

/// The wear total g₂ compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WearForm {
    /// Σ tread wear rates (frictional energy per tread area per metre run). The default.
    #[default]
    TreadWearRate,
    /// ΣWI_k of Eq. (34) (frictional power per instantaneous contact area): the paper's.
    ContactPatchPower,
}

/// The noise total g₃ compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseForm {
    /// Σp²_rms: g₃ is the acoustic energy ratio 10^(ΔL/10). The default.
    #[default]
    EnergyRatio,
    /// ΣL_k in dB (Eq. 35): the paper's.
    DecibelSum,
}

/// The stress total g₄ compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StressForm {
    /// Σ damage-equivalent stress ranges (rainflow, Basquin). The default.
    #[default]
    DamageEquivalent,
    /// Σ peak dynamic stresses.
    Peak,
    /// Σ r.m.s. dynamic stresses (Eq. 36): the paper's.
    Rms,
}

/// Which totals g₂, g₃, g₄ compare (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricForms {
    /// g₂.
    #[serde(default)]
    pub wear: WearForm,
    /// g₃.
    #[serde(default)]
    pub noise: NoiseForm,
    /// g₄.
    #[serde(default)]
    pub stress: StressForm,
}

impl MetricForms {
    /// The paper's forms (Eqs. 34–36): patch power, dB sum, r.m.s. stress.
    pub fn paper() -> Self {
        Self {
            wear: WearForm::ContactPatchPower,
            noise: NoiseForm::DecibelSum,
            stress: StressForm::Rms,
        }
    }

    /// The wear, noise and stress totals of `totals` in these forms (with their names).
    pub fn select(&self, totals: &MetricTotals) -> [(&'static str, f64); 3] {
        [
            match self.wear {
                WearForm::TreadWearRate => ("tread wear rate", totals.tread_wear_rate_n_per_m2),
                WearForm::ContactPatchPower => ("wear", totals.wear_n_per_m2),
            },
            match self.noise {
                NoiseForm::EnergyRatio => ("noise energy", totals.noise_energy_pa2),
                NoiseForm::DecibelSum => ("noise", totals.noise_db),
            },
            match self.stress {
                StressForm::DamageEquivalent => {
                    ("damage-equivalent stress", totals.stress_damage_equivalent_pa)
                }
                StressForm::Peak => ("peak stress", totals.stress_peak_pa),
                StressForm::Rms => ("stress", totals.stress_pa),
            },
        ]
    }
}

/// The weighted objective: weights (w₁ Sperling, w₂ wear, w₃ noise, w₄ stress) and the metric
/// forms, validated at construction (and when deserialised).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "ObjectiveFields")]
pub struct Objective {
    weights: [f64; 4],
    forms: MetricForms,
}

/// The unvalidated fields of [`Objective`], for deserialisation.
#[derive(serde::Deserialize)]
struct ObjectiveFields {
    weights: [f64; 4],
    #[serde(default)]
    forms: MetricForms,
}

impl TryFrom<ObjectiveFields> for Objective {
    type Error = MetricsError;

    fn try_from(fields: ObjectiveFields) -> Result<Self, MetricsError> {
        Ok(Self::new(fields.weights)?.with_forms(fields.forms))
    }
}

/// The objective of one run against its baseline.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ObjectiveReport {
    /// g₁ … g₄ of Eqs. (33)–(36): Sperling, wear, noise, stress ratios.
    pub g: [f64; 4],
    /// ob = Σ wᵢgᵢ (Eq. 37).
    pub ob: f64,
}

impl Objective {
    /// An objective with `weights` (w₁ Sperling, w₂ wear, w₃ noise, w₄ stress), each finite and
    /// non-negative, summing to 1 (within 1e-9), and the default [`MetricForms`].
    pub fn new(weights: [f64; 4]) -> Result<Self, MetricsError> {
        for (index, &value) in weights.iter().enumerate() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(MetricsError::InvalidWeight { index, value });
            }
        }
        let sum: f64 = weights.iter().sum();
        if (sum - 1.0).abs() > WEIGHT_SUM_TOLERANCE {
            return Err(MetricsError::WeightsNotNormalised { sum });
        }
        Ok(Self { weights, forms: MetricForms::default() })
    }

    /// The paper's equal weights, wᵢ = ¼, with the default forms.
    pub fn equal_weights() -> Self {
        Self { weights: [0.25; 4], forms: MetricForms::default() }
    }

    /// The paper's objective: equal weights and the paper's forms (Eqs. 33–37 as published).
    pub fn paper() -> Self {
        Self { weights: [0.25; 4], forms: MetricForms::paper() }
    }

    /// This objective with the metric forms `forms`.
    pub fn with_forms(self, forms: MetricForms) -> Self {
        Self { forms, ..self }
    }

    /// The metric forms.
    pub fn forms(&self) -> MetricForms {
        self.forms
    }

    /// The weights (w₁ Sperling, w₂ wear, w₃ noise, w₄ stress).
    pub fn weights(&self) -> [f64; 4] {
        self.weights
    }

    /// g₁ … g₄ and ob of `report` against `baseline`. The two must describe the same vehicle
    /// (equal tyre, component and sensor-point counts), and each baseline total must be
    /// positive and finite.
    pub fn evaluate(
        &self,
        baseline: &PerformanceReport,
        report: &PerformanceReport,
    ) -> Result<ObjectiveReport, MetricsError> {
        let counts = [
            ("sensor points", baseline.sensor_points.len(), report.sensor_points.len()),
            ("tyres", baseline.tyres.len(), report.tyres.len()),
            ("elastic components", baseline.components.len(), report.components.len()),
        ];
        for (what, n_baseline, n_report) in counts {
            if n_baseline != n_report {
                return Err(MetricsError::MismatchedReports {
                    what,
                    baseline: n_baseline,
                    report: n_report,
                });
            }
        }
        let (b, r) = (self.forms.select(&baseline.totals), self.forms.select(&report.totals));
        let pairs = [
            ("sperling", baseline.totals.sperling, report.totals.sperling),
            (b[0].0, b[0].1, r[0].1),
            (b[1].0, b[1].1, r[1].1),
            (b[2].0, b[2].1, r[2].1),
        ];
        let mut g = [0.0; 4];
        for (g_i, (metric, base, value)) in g.iter_mut().zip(pairs) {
            if !(base.is_finite() && base > 0.0) {
                return Err(MetricsError::DegenerateBaseline { metric, value: base });
            }
            *g_i = value / base;
        }
        let ob = self.weights.iter().zip(&g).map(|(w, g_i)| w * g_i).sum();
        Ok(ObjectiveReport { g, ob })
    }
}
