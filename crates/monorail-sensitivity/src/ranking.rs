//! Ranking parameters by total effect and selecting the influential ones for the optimiser
//! (the paper keeps the top 14 of 34, Fig. 9).

use crate::{analyse::SobolIndices, error::SensitivityError};

/// Parameter indices sorted by STᵢ descending; ties keep parameter order, NaN sorts last.
pub fn rank_by_total(indices: &SobolIndices) -> Vec<usize> {
    let total = &indices.total;
    let mut order: Vec<usize> = (0..total.len()).collect();
    order.sort_by(|&a, &b| {
        let (x, y) = (total[a], total[b]);
        match (x.is_nan(), y.is_nan()) {
            (true, true) => std::cmp::Ordering::Equal,
            (true, false) => std::cmp::Ordering::Greater,
            (false, true) => std::cmp::Ordering::Less,
            (false, false) => y.total_cmp(&x),
        }
    });
    order
}

/// How to choose the parameters to keep.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum SelectionRule {
    /// The k parameters with the largest STᵢ (1 ≤ k ≤ D).
    TopK(usize),
    /// Every parameter with STᵢ ≥ the threshold.
    TotalAtLeast(f64),
}

/// The chosen parameters, most influential first.
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Selection {
    /// Parameter indices in rank order.
    pub param_indices: Vec<usize>,
}

/// Applies `rule` to the ranking of `indices`.
pub fn select(indices: &SobolIndices, rule: SelectionRule) -> Result<Selection, SensitivityError> {
    let order = rank_by_total(indices);
    let n_params = order.len();
    let param_indices = match rule {
        SelectionRule::TopK(k) => {
            if k == 0 || k > n_params {
                return Err(SensitivityError::InvalidSelection { k, n_params });
            }
            order[..k].to_vec()
        }
        SelectionRule::TotalAtLeast(threshold) => {
            if !threshold.is_finite() {
                return Err(SensitivityError::InvalidThreshold { value: threshold });
            }
            order.into_iter().filter(|&i| indices.total[i] >= threshold).collect()
        }
    };
    Ok(Selection { param_indices })
}
