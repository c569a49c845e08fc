//! The parameter space: named parameters with marginal distributions, validated at construction.
//!
//! A design point in the unit cube maps to parameter values through each marginal's quantile
//! function (inverse CDF). The uniform case is the paper's Eq. (40),
//! `R = X_min + p·(X_max − X_min)`, evaluated as `p·(X_max − X_min) + X_min` exactly like SALib's
//! `scale_samples`, so designs agree bit for bit.

use crate::{error::SensitivityError, normal::inverse_normal_cdf};

/// Marginal distribution of one parameter (inputs are independent).
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Distribution {
    /// Uniform on [lower, upper) (Eq. (40)).
    Uniform {
        /// Lower bound, in the parameter's unit.
        lower: f64,
        /// Upper bound, in the parameter's unit; above `lower`.
        upper: f64,
    },
    /// Log-uniform: ln x uniform on [ln lower, ln upper); both bounds positive.
    LogUniform {
        /// Lower bound, positive.
        lower: f64,
        /// Upper bound, above `lower`.
        upper: f64,
    },
    /// Normal with the given mean and standard deviation. A unit-cube value of exactly 0 (the
    /// first point of an unscrambled, unskipped sequence) is clamped to 2^-53, i.e. mean − 8.1σ;
    /// use scrambling with normal inputs.
    Normal {
        /// Mean, in the parameter's unit.
        mean: f64,
        /// Standard deviation, positive.
        std_dev: f64,
    },
}

impl Distribution {
    /// Quantile function: the parameter value at unit-cube coordinate `u` in [0, 1).
    pub fn quantile(&self, u: f64) -> f64 {
        match *self {
            Self::Uniform { lower, upper } => u * (upper - lower) + lower,
            Self::LogUniform { lower, upper } => (u * (upper.ln() - lower.ln()) + lower.ln()).exp(),
            Self::Normal { mean, std_dev } => {
                const TINY: f64 = 1.0 / 9_007_199_254_740_992.0; // 2^-53
                mean + std_dev * inverse_normal_cdf(u.clamp(TINY, 1.0 - TINY))
            }
        }
    }

    /// The interval holding the parameter's values: the bounds, or mean ± ∞ for a normal.
    pub fn support(&self) -> (f64, f64) {
        match *self {
            Self::Uniform { lower, upper } | Self::LogUniform { lower, upper } => (lower, upper),
            Self::Normal { .. } => (f64::NEG_INFINITY, f64::INFINITY),
        }
    }

    fn validate(&self, name: &str) -> Result<(), SensitivityError> {
        let invalid = |distribution: &'static str, reason: String| {
            Err(SensitivityError::InvalidDistribution {
                name: name.to_owned(),
                distribution,
                reason,
            })
        };
        match *self {
            Self::Uniform { lower, upper } => {
                if !(lower.is_finite() && upper.is_finite()) {
                    return invalid("uniform", format!("bounds {lower}, {upper} are not finite"));
                }
                if lower >= upper {
                    return invalid(
                        "uniform",
                        format!("lower bound {lower} is not below upper bound {upper}"),
                    );
                }
                if !(upper - lower).is_finite() {
                    return invalid("uniform", format!("width {} overflows", upper - lower));
                }
            }
            Self::LogUniform { lower, upper } => {
                if !(lower.is_finite() && upper.is_finite() && lower > 0.0) {
                    return invalid(
                        "log-uniform",
                        format!("bounds {lower}, {upper} must be positive and finite"),
                    );
                }
                if lower >= upper {
                    return invalid(
                        "log-uniform",
                        format!("lower bound {lower} is not below upper bound {upper}"),
                    );
                }
            }
            Self::Normal { mean, std_dev } => {
                if !(mean.is_finite() && std_dev.is_finite() && std_dev > 0.0) {
                    return invalid(
                        "normal",
                        format!(
                            "mean {mean} must be finite, std_dev {std_dev} positive and finite"
                        ),
                    );
                }
            }
        }
        Ok(())
    }
}

/// One named input of the model.
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Unique, non-empty name.
    pub name: String,
    /// Marginal distribution.
    pub distribution: Distribution,
}

/// Validated list of independent parameters, in the model's input order.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSpace {
    parameters: Vec<Parameter>,
}

impl ParameterSpace {
    /// Validates names (non-empty, unique) and distributions.
    pub fn new(parameters: Vec<Parameter>) -> Result<Self, SensitivityError> {
        if parameters.is_empty() {
            return Err(SensitivityError::NoParameters);
        }
        for (param_idx, param) in parameters.iter().enumerate() {
            if param.name.is_empty() {
                return Err(SensitivityError::EmptyName { param_idx });
            }
            if let Some(first_idx) =
                parameters[..param_idx].iter().position(|p| p.name == param.name)
            {
                return Err(SensitivityError::DuplicateName {
                    name: param.name.clone(),
                    first_idx,
                    second_idx: param_idx,
                });
            }
            param.distribution.validate(&param.name)?;
        }
        Ok(Self { parameters })
    }

    /// Uniform parameters from `(name, lower, upper)` triples.
    pub fn uniform<S: Into<String>>(
        bounds: impl IntoIterator<Item = (S, f64, f64)>,
    ) -> Result<Self, SensitivityError> {
        Self::new(
            bounds
                .into_iter()
                .map(|(name, lower, upper)| Parameter {
                    name: name.into(),
                    distribution: Distribution::Uniform { lower, upper },
                })
                .collect(),
        )
    }

    /// The parameters, in input order.
    pub fn parameters(&self) -> &[Parameter] {
        &self.parameters
    }

    /// Number of parameters D.
    pub fn n_params(&self) -> usize {
        self.parameters.len()
    }

    /// Names in input order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.parameters.iter().map(|p| p.name.as_str())
    }

    /// Index of the parameter called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.parameters.iter().position(|p| p.name == name)
    }
}
