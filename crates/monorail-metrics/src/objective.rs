//! The normalised, weighted objective of Eqs. (33)–(37).
//!
//! g₁ = (W_y + W_z)/(W_y0 + W_z0), g₂ = ΣWI_k/ΣWI_0k, g₃ = ΣL_k/ΣL_0k, g₄ = Σσ_k/Σσ_0k, each a
//! run's total over its baseline (initial-parameter) run's, and ob = Σ wᵢgᵢ (Eq. 37) with
//! non-negative weights summing to 1 (the paper: wᵢ = ¼). The baseline scores ob = 1 against
//! itself.

use crate::{error::MetricsError, report::PerformanceReport};

/// Tolerance on Σwᵢ = 1: weights written as decimals (0.1 + 0.2 + 0.3 + 0.4) do not sum to
/// exactly 1 in binary floating point; 1e-9 accepts every such rounding (a few ulps) and rejects
/// any real mistake.
const WEIGHT_SUM_TOLERANCE: f64 = 1e-9;

/// The weighted objective: weights (w₁ Sperling, w₂ wear, w₃ noise, w₄ stress), validated at
/// construction (and when deserialised).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "ObjectiveFields")]
pub struct Objective {
    weights: [f64; 4],
}

/// The unvalidated fields of [`Objective`], for deserialisation.
#[derive(serde::Deserialize)]
struct ObjectiveFields {
    weights: [f64; 4],
}

impl TryFrom<ObjectiveFields> for Objective {
    type Error = MetricsError;

    fn try_from(fields: ObjectiveFields) -> Result<Self, MetricsError> {
        Self::new(fields.weights)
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
    /// An objective with `weights` (w₁ Sperling, w₂ wear, w₃ noise, w₄ stress): each finite and
    /// non-negative, summing to 1 (within 1e-9).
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
        Ok(Self { weights })
    }

    /// The paper's equal weights, wᵢ = ¼.
    pub fn equal_weights() -> Self {
        Self { weights: [0.25; 4] }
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
        let (b, r) = (&baseline.totals, &report.totals);
        let pairs = [
            ("sperling", b.sperling, r.sperling),
            ("wear", b.wear_n_per_m2, r.wear_n_per_m2),
            ("noise", b.noise_db, r.noise_db),
            ("stress", b.stress_pa, r.stress_pa),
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
