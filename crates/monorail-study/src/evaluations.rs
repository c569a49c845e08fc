//! The log of every evaluation of an optimise run, and the non-dominated (Pareto) set of the
//! evaluated points in (g₁, g₂, g₃, g₄).
//!
//! Every evaluation is kept — the baseline, the Sobol step, annealing starts, probes and trials — with
//! its full correction vector x over the catalogue (0 for parameters not moved), so the Pareto
//! set of all evaluated points costs no extra simulation.

use serde::{Deserialize, Serialize};

/// Number of constraints whose margins [`Scores::margins`] holds (names:
/// `objective::CONSTRAINT_NAMES`).
pub const N_CONSTRAINTS: usize = 8;

/// g₁…g₄ (Sperling, wear, noise, stress; Eqs. 33–36) and ob = Σwᵢgᵢ (Eq. 37) of one point, and
/// the relative margin of every constraint when constraints are on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    /// The four normalised metrics.
    pub g: [f64; 4],
    /// The weighted objective.
    pub ob: f64,
    /// (limit − value)/limit of each constraint, ≥ 0 satisfied (None: no constraints).
    #[serde(default, skip_serializing_if = "Option::is_none", with = "margins_serde")]
    pub margins: Option<[f64; N_CONSTRAINTS]>,
}

impl Scores {
    /// Scores without constraints.
    pub fn new(g: [f64; 4], ob: f64) -> Self {
        Self { g, ob, margins: None }
    }

    /// Scores with constraint `margins` (all NaN: none evaluated, stored as None).
    pub fn with_margins(g: [f64; 4], ob: f64, margins: [f64; N_CONSTRAINTS]) -> Self {
        let margins = (!margins.iter().all(|m| m.is_nan())).then_some(margins);
        Self { g, ob, margins }
    }

    /// Whether every constraint is satisfied (true without constraints). A NaN margin is a
    /// violation: a constraint that could not be evaluated is not met.
    pub fn feasible(&self) -> bool {
        self.margins.is_none_or(|m| m.iter().all(|v| *v >= 0.0))
    }

    /// The smallest margin and its constraint's index, if any.
    pub fn worst_margin(&self) -> Option<(usize, f64)> {
        self.margins.and_then(|m| m.iter().copied().enumerate().min_by(|a, b| a.1.total_cmp(&b.1)))
    }
}

/// Margins in JSON: finite values as numbers, ±∞ and NaN as the strings "inf", "-inf", "nan"
/// (JSON has no infinity), so records round-trip exactly.
mod margins_serde {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::N_CONSTRAINTS;

    #[derive(Serialize, Deserialize)]
    #[serde(untagged)]
    enum Value {
        Number(f64),
        Text(String),
    }

    pub(super) fn serialize<S: Serializer>(
        margins: &Option<[f64; N_CONSTRAINTS]>,
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        let values: Option<Vec<Value>> = margins.map(|m| {
            m.iter()
                .map(|&v| {
                    if v.is_finite() {
                        Value::Number(v)
                    } else if v.is_nan() {
                        Value::Text("nan".into())
                    } else if v > 0.0 {
                        Value::Text("inf".into())
                    } else {
                        Value::Text("-inf".into())
                    }
                })
                .collect()
        });
        values.serialize(serializer)
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<Option<[f64; N_CONSTRAINTS]>, D::Error> {
        let values: Option<Vec<Value>> = Option::deserialize(deserializer)?;
        let Some(values) = values else { return Ok(None) };
        if values.len() != N_CONSTRAINTS {
            return Err(serde::de::Error::invalid_length(
                values.len(),
                &"one margin per constraint",
            ));
        }
        let mut out = [0.0; N_CONSTRAINTS];
        for (slot, value) in out.iter_mut().zip(values) {
            *slot = match value {
                Value::Number(v) => v,
                Value::Text(t) => match t.as_str() {
                    "inf" => f64::INFINITY,
                    "-inf" => f64::NEG_INFINITY,
                    "nan" => f64::NAN,
                    other => {
                        return Err(serde::de::Error::custom(format!("bad margin `{other}`")));
                    }
                },
            };
        }
        Ok(Some(out))
    }
}

/// Which step of the run an evaluation belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// The baseline vehicle (x = 0): ob = 1 by definition (Eqs. 33–37).
    Baseline,
    /// The Sobol sensitivity step.
    Sensitivity,
    /// The annealing (starts, probes, trials).
    Annealing,
}

impl Stage {
    /// The name written in CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Baseline => "baseline",
            Stage::Sensitivity => "sensitivity",
            Stage::Annealing => "annealing",
        }
    }
}

/// One evaluation: where it happened, the full x, and its scores or why it failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvaluationRecord {
    /// The step.
    pub stage: Stage,
    /// Correction exponents over the whole catalogue (k = 10ˣk₀, Eq. 21).
    pub x: Vec<f64>,
    /// The scores of a run that finished (an infeasible one too: its margins say why).
    pub scores: Option<Scores>,
    /// Why the point is invalid (diverged, failed, non-finite metric, outside a constraint).
    pub error: Option<String>,
}

/// `a` dominates `b`: no worse in every g and better in one (all minimised).
fn dominates(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
}

/// Indices (in evaluation order) of the valid, feasible records whose g is not dominated by any
/// other such record's; of several records with identical g only the first is kept.
///
/// Records are visited in increasing (Σg, g lexicographic) order: a dominating point is smaller
/// in that order (its float sum is ≤ and, on a tie, it is lexicographically smaller), so each
/// candidate only needs to be compared with the front found so far.
pub fn pareto_front(records: &[EvaluationRecord]) -> Vec<usize> {
    let mut order: Vec<(usize, [f64; 4])> = records
        .iter()
        .enumerate()
        .filter_map(|(idx, r)| r.scores.filter(Scores::feasible).map(|s| (idx, s.g)))
        .filter(|(_, g)| g.iter().all(|v| v.is_finite()))
        .collect();
    order.sort_by(|(ia, a), (ib, b)| {
        let (sa, sb) = (a.iter().sum::<f64>(), b.iter().sum::<f64>());
        sa.total_cmp(&sb)
            .then_with(|| {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| x.total_cmp(y))
                    .find(|o| o.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .then(ia.cmp(ib))
    });
    let mut front: Vec<(usize, [f64; 4])> = Vec::new();
    for (idx, g) in order {
        if front.iter().any(|(_, f)| dominates(f, &g) || *f == g) {
            continue;
        }
        front.push((idx, g));
    }
    let mut indices: Vec<usize> = front.into_iter().map(|(idx, _)| idx).collect();
    indices.sort_unstable();
    indices
}
