//! Force–displacement characteristics: linear, or a piecewise-linear table for nonlinear rubber.

use crate::DynamicsError;

/// A piecewise-linear function `y(x)` through given points, extrapolated linearly with the
/// slope of the first/last segment beyond the ends.
///
/// Used for nonlinear rubber: `x` is a displacement (m) or rotation (rad), `y` the restoring
/// force (N) or moment (N·m) the element exerts *against* the displacement (positive for
/// positive displacement, like `k·x`).
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseLinear {
    xs: Vec<f64>,
    ys: Vec<f64>,
    slopes: Vec<f64>,
}

impl PiecewiseLinear {
    /// Builds a table; `xs` must be strictly increasing, both slices of equal length ≥ 2, all
    /// values finite.
    pub fn new(xs: &[f64], ys: &[f64]) -> Result<PiecewiseLinear, DynamicsError> {
        if xs.len() != ys.len() {
            return Err(DynamicsError::InvalidTable {
                reason: "lengths differ",
                point_idx: xs.len().min(ys.len()),
            });
        }
        if xs.len() < 2 {
            return Err(DynamicsError::InvalidTable {
                reason: "fewer than two points",
                point_idx: xs.len(),
            });
        }
        for (point_idx, (x, y)) in xs.iter().zip(ys).enumerate() {
            if !(x.is_finite() && y.is_finite()) {
                return Err(DynamicsError::InvalidTable { reason: "non-finite value", point_idx });
            }
            if point_idx > 0 && *x <= xs[point_idx - 1] {
                return Err(DynamicsError::InvalidTable {
                    reason: "abscissae not strictly increasing",
                    point_idx,
                });
            }
        }
        let slopes = xs.windows(2).zip(ys.windows(2)).map(|(x, y)| (y[1] - y[0]) / (x[1] - x[0]));
        Ok(PiecewiseLinear { xs: xs.to_vec(), ys: ys.to_vec(), slopes: slopes.collect() })
    }

    /// The abscissae.
    pub fn xs(&self) -> &[f64] {
        &self.xs
    }

    /// The ordinates.
    pub fn ys(&self) -> &[f64] {
        &self.ys
    }

    /// Evaluates the table at `x` (no allocation; binary search).
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        // Segment k spans xs[k]..xs[k+1]; clamp to the end segments for extrapolation.
        let n_segments = self.slopes.len();
        let k = self.xs[1..n_segments].partition_point(|&xk| xk <= x);
        self.ys[k] + self.slopes[k] * (x - self.xs[k])
    }

    /// `∫₀ˣ y(s) ds` (exact: trapezoids between the breakpoints).
    pub fn integral_from_zero(&self, x: f64) -> f64 {
        let (lo, hi, sign) = if x >= 0.0 { (0.0, x, 1.0) } else { (x, 0.0, -1.0) };
        let mut total = 0.0;
        let mut a = lo;
        for &b in self.xs.iter().filter(|&&b| b > lo && b < hi).chain(std::iter::once(&hi)) {
            total += 0.5 * (self.eval(a) + self.eval(b)) * (b - a);
            a = b;
        }
        sign * total
    }

    /// Largest absolute slope of any segment (the stiffest part), in y-unit per x-unit.
    pub fn max_abs_slope(&self) -> f64 {
        self.slopes.iter().fold(0.0, |acc: f64, s| acc.max(s.abs()))
    }
}

/// A restoring characteristic `f(x)` along one axis.
#[derive(Debug, Clone, PartialEq)]
pub enum Characteristic {
    /// `f = k·x`, k in N/m (translation) or N·m/rad (rotation).
    Linear(f64),
    /// `f` from a piecewise-linear table (see [`PiecewiseLinear`]).
    Table(PiecewiseLinear),
}

impl Characteristic {
    /// The restoring force (or moment) at displacement `x`.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> f64 {
        match self {
            Characteristic::Linear(k) => k * x,
            Characteristic::Table(table) => table.eval(x),
        }
    }

    /// The potential `∫₀ˣ f(s) ds` (J for a force–displacement characteristic).
    pub fn potential(&self, x: f64) -> f64 {
        match self {
            Characteristic::Linear(k) => 0.5 * k * x * x,
            Characteristic::Table(table) => table.integral_from_zero(x),
        }
    }

    /// Largest tangent stiffness anywhere (for the explicit step-size bound).
    pub fn max_stiffness(&self) -> f64 {
        match self {
            Characteristic::Linear(k) => k.abs(),
            Characteristic::Table(table) => table.max_abs_slope(),
        }
    }

    pub(crate) fn validate(&self, item: &str, field: &'static str) -> Result<(), DynamicsError> {
        if let Characteristic::Linear(k) = self {
            crate::elements::check_non_negative(item, field, *k)?;
        }
        Ok(())
    }
}

impl From<f64> for Characteristic {
    fn from(stiffness: f64) -> Characteristic {
        Characteristic::Linear(stiffness)
    }
}
