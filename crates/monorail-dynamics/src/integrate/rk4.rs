//! The classical fourth-order Runge–Kutta method with a fixed step and a third-order dense
//! output.

use crate::{
    DynamicsError, OdeSystem,
    integrate::{Integrator, Stats, check_lengths, first_non_finite, invalid},
};

/// Run options of [`Rk4`].
#[derive(Debug, Clone, PartialEq)]
pub struct Rk4Config {
    /// The fixed step, s. Choose it with [`crate::rk4_stable_step_s`] from the highest natural
    /// frequency of the model, and small enough for the accuracy needed.
    pub step_s: f64,
}

/// Classical RK4 (Kutta 1901; Hairer, Nørsett & Wanner, *Solving ODEs I*, Table II.1.2).
///
/// Global error O(h⁴). Step `k` ends at `t0 + k·h` exactly (computed from the step count, so
/// no round-off drift accumulates); the last step is shortened to land on the driver's end
/// time. Dense output is the method's natural continuous extension of order 3 (Hairer et al.,
/// Eq. II.6.7 with `b₁(θ) = θ − 3θ²/2 + 2θ³/3`, `b₂ = b₃ = θ² − 2θ³/3`,
/// `b₄ = −θ²/2 + 2θ³/3`), which needs no extra right-hand side.
#[derive(Debug, Clone)]
pub struct Rk4 {
    step_s: f64,
    n_states: usize,
    t0_s: f64,
    step_idx: u64,
    t_s: f64,
    t_prev_s: f64,
    h_last_s: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    y_stage: Vec<f64>,
    stats: Stats,
}

impl Rk4 {
    /// Builds an RK4 integrator for `n_states` states, allocating all buffers.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidSetting`] if `step_s` is not positive and finite.
    pub fn new(n_states: usize, config: &Rk4Config) -> Result<Self, DynamicsError> {
        if !(config.step_s.is_finite() && config.step_s > 0.0) {
            return Err(invalid("step_s", config.step_s, "positive and finite"));
        }
        let zeros = || vec![0.0; n_states];
        Ok(Self {
            step_s: config.step_s,
            n_states,
            t0_s: 0.0,
            step_idx: 0,
            t_s: 0.0,
            t_prev_s: 0.0,
            h_last_s: 0.0,
            y: zeros(),
            y_prev: zeros(),
            k1: zeros(),
            k2: zeros(),
            k3: zeros(),
            k4: zeros(),
            y_stage: zeros(),
            stats: Stats::default(),
        })
    }

    /// The fixed step, s.
    pub fn step_size_s(&self) -> f64 {
        self.step_s
    }
}

impl Integrator for Rk4 {
    fn n_states(&self) -> usize {
        self.n_states
    }

    fn reset<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        time_s: f64,
        y0: &[f64],
    ) -> Result<(), DynamicsError> {
        check_lengths(self.n_states, sys, y0)?;
        if let Some(state_idx) = first_non_finite(y0) {
            return Err(DynamicsError::NonFiniteState { time_s, state_idx });
        }
        self.t0_s = time_s;
        self.step_idx = 0;
        self.t_s = time_s;
        self.t_prev_s = time_s;
        self.h_last_s = 0.0;
        self.y.copy_from_slice(y0);
        self.y_prev.copy_from_slice(y0);
        self.stats = Stats::default();
        Ok(())
    }

    fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t_limit_s: f64,
    ) -> Result<(), DynamicsError> {
        let t = self.t_s;
        let t_grid = self.t0_s + (self.step_idx + 1) as f64 * self.step_s;
        // Land exactly on the limit when the grid point is within round-off of it (or beyond).
        let near_limit = t_limit_s - t_grid <= 1e-9 * self.step_s;
        let t_new = if near_limit { t_limit_s } else { t_grid };
        let h = t_new - t;
        if h.is_nan() || h <= 0.0 {
            return Err(DynamicsError::StepSizeTooSmall {
                time_s: t,
                step_s: h,
                min_step_s: f64::MIN_POSITIVE,
            });
        }
        let n = self.n_states;
        sys.rhs(t, &self.y, &mut self.k1);
        for i in 0..n {
            self.y_stage[i] = self.y[i] + 0.5 * h * self.k1[i];
        }
        sys.rhs(t + 0.5 * h, &self.y_stage, &mut self.k2);
        for i in 0..n {
            self.y_stage[i] = self.y[i] + 0.5 * h * self.k2[i];
        }
        sys.rhs(t + 0.5 * h, &self.y_stage, &mut self.k3);
        for i in 0..n {
            self.y_stage[i] = self.y[i] + h * self.k3[i];
        }
        sys.rhs(t_new, &self.y_stage, &mut self.k4);
        self.stats.rhs_evals += 4;

        self.y_prev.copy_from_slice(&self.y);
        let h6 = h / 6.0;
        for i in 0..n {
            self.y[i] += h6 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        self.t_prev_s = t;
        self.t_s = t_new;
        self.h_last_s = h;
        if (t_grid - t_new).abs() <= 1e-9 * self.step_s {
            self.step_idx += 1;
        } else {
            // A shortened last step: restart the grid from here so a later step (if the
            // limit is raised) continues with the full step.
            self.t0_s = t_new;
            self.step_idx = 0;
        }
        self.stats.steps += 1;
        Ok(())
    }

    fn time_s(&self) -> f64 {
        self.t_s
    }

    fn previous_time_s(&self) -> f64 {
        self.t_prev_s
    }

    fn state(&self) -> &[f64] {
        &self.y
    }

    fn interpolate_into(&self, time_s: f64, out: &mut [f64]) {
        let h = self.h_last_s;
        if h == 0.0 {
            out.copy_from_slice(&self.y);
            return;
        }
        let theta = (time_s - self.t_prev_s) / h;
        let th2 = theta * theta;
        let th3 = th2 * theta;
        let b1 = theta - 1.5 * th2 + 2.0 / 3.0 * th3;
        let b23 = th2 - 2.0 / 3.0 * th3;
        let b4 = -0.5 * th2 + 2.0 / 3.0 * th3;
        for i in 0..self.n_states {
            out[i] = self.y_prev[i]
                + h * (b1 * self.k1[i] + b23 * (self.k2[i] + self.k3[i]) + b4 * self.k4[i]);
        }
    }

    fn stats(&self) -> &Stats {
        &self.stats
    }

    fn last_step_s(&self) -> f64 {
        self.h_last_s
    }
}
