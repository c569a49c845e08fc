//! The Dormand–Prince 5(4) adaptive explicit Runge–Kutta method with dense output.

use crate::{
    DynamicsError, OdeSystem,
    integrate::{Integrator, Stats, check_lengths, error_norm, first_non_finite, invalid},
};

/// Run options of [`Dopri5`].
#[derive(Debug, Clone, PartialEq)]
pub struct Dopri5Config {
    /// Relative tolerance of the local error (dimensionless, e.g. 1e-6).
    pub rel_tol: f64,
    /// Absolute tolerance of the local error, in the unit of each state (e.g. 1e-9 for states in
    /// m, m/s and rad alike; scale the model's states if their magnitudes differ widely).
    pub abs_tol: f64,
    /// First step, s; `None` picks it automatically (Hairer et al., *Solving ODEs I*, II.4).
    pub initial_step_s: Option<f64>,
    /// Smallest allowed step, s; needing a smaller one returns
    /// [`DynamicsError::StepSizeTooSmall`] rather than crawling forever.
    pub min_step_s: f64,
    /// Largest allowed step, s (`f64::INFINITY` for no limit).
    pub max_step_s: f64,
}

impl Dopri5Config {
    /// The given tolerances with an automatic first step, minimum step 1e-12 s and no maximum.
    pub fn with_tolerances(rel_tol: f64, abs_tol: f64) -> Self {
        Self {
            rel_tol,
            abs_tol,
            initial_step_s: None,
            min_step_s: 1e-12,
            max_step_s: f64::INFINITY,
        }
    }
}

// Butcher tableau of DOPRI5 (Dormand & Prince 1980; Hairer et al. Table II.5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients b − b̂ (Hairer's `dopri5.f`).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output of order 4 (Hairer's `dopri5.f`, after Shampine 1986).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

// Step-size controller (Hairer's `dopri5.f` defaults): safety 0.9, factor in [1/10, 5],
// PI stabilisation β = 0.04 (Hairer & Wanner, *Solving ODEs II*, IV.2, "Lund stabilisation").
const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2; // h_new ≥ h·0.2
const FAC_MAX: f64 = 10.0; // h_new ≤ h·10
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;

/// Adaptive Dormand–Prince 5(4) (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.5; the
/// implementation follows Hairer's `dopri5.f`).
///
/// Propagates the fifth-order solution (local extrapolation); the embedded fourth-order one
/// gives the error estimate, measured in the weighted RMS norm with `abs_tol + rel_tol·|y|`.
/// A PI controller with Lund stabilisation chooses the next step; after a rejection the step
/// is not allowed to grow. First-same-as-last: an accepted step costs 6 right-hand sides. The
/// dense output is the fourth-order continuous extension, so output sampling never shortens
/// a step.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    config: Dopri5Config,
    n_states: usize,
    t_s: f64,
    t_prev_s: f64,
    h_s: f64,
    h_last_s: f64,
    err_old: f64,
    last_rejected: bool,
    y: Vec<f64>,
    y_new: Vec<f64>,
    y_stage: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    k6: Vec<f64>,
    k7: Vec<f64>,
    err: Vec<f64>,
    // Dense-output coefficients of the last accepted step.
    rcont: [Vec<f64>; 5],
    stats: Stats,
}

impl Dopri5 {
    /// Builds a DOPRI5 integrator for `n_states` states, allocating all buffers.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidSetting`] naming the first invalid field.
    pub fn new(n_states: usize, config: &Dopri5Config) -> Result<Self, DynamicsError> {
        validate(config)?;
        let zeros = || vec![0.0; n_states];
        Ok(Self {
            config: config.clone(),
            n_states,
            t_s: 0.0,
            t_prev_s: 0.0,
            h_s: 0.0,
            h_last_s: 0.0,
            err_old: 1e-4,
            last_rejected: false,
            y: zeros(),
            y_new: zeros(),
            y_stage: zeros(),
            k1: zeros(),
            k2: zeros(),
            k3: zeros(),
            k4: zeros(),
            k5: zeros(),
            k6: zeros(),
            k7: zeros(),
            err: zeros(),
            rcont: [zeros(), zeros(), zeros(), zeros(), zeros()],
            stats: Stats::default(),
        })
    }

    /// The step size the controller proposes for the next step, s.
    pub fn next_step_s(&self) -> f64 {
        self.h_s
    }

    /// Initial step (Hairer et al., *Solving ODEs I*, II.4, algorithm after Eq. 4.14), using
    /// `k1 = f(t, y)`; costs one right-hand side. `y_new` and `k2` are scratch.
    fn initial_step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S) -> f64 {
        let (rtol, atol) = (self.config.rel_tol, self.config.abs_tol);
        let n = self.n_states.max(1) as f64;
        let mut d0 = 0.0;
        let mut d1 = 0.0;
        for i in 0..self.n_states {
            let sk = atol + rtol * self.y[i].abs();
            d0 += (self.y[i] / sk).powi(2);
            d1 += (self.k1[i] / sk).powi(2);
        }
        let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
        let mut h0 = if d0 < 1e-10 || d1 < 1e-10 { 1e-6 } else { 0.01 * d0 / d1 };
        h0 = h0.min(self.config.max_step_s);
        for i in 0..self.n_states {
            self.y_new[i] = self.y[i] + h0 * self.k1[i];
        }
        sys.rhs(self.t_s + h0, &self.y_new, &mut self.k2);
        self.stats.rhs_evals += 1;
        let mut d2 = 0.0;
        for i in 0..self.n_states {
            let sk = atol + rtol * self.y[i].abs();
            d2 += ((self.k2[i] - self.k1[i]) / sk).powi(2);
        }
        let d2 = (d2 / n).sqrt() / h0;
        let d12 = d1.max(d2);
        let h1 = if d12 <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / d12).powf(0.2) };
        let h = (100.0 * h0).min(h1).min(self.config.max_step_s);
        if h.is_finite() && h > 0.0 { h } else { h0 }
    }
}

fn validate(config: &Dopri5Config) -> Result<(), DynamicsError> {
    if !(config.rel_tol.is_finite() && config.rel_tol > 0.0) {
        return Err(invalid("rel_tol", config.rel_tol, "positive and finite"));
    }
    if !(config.abs_tol.is_finite() && config.abs_tol > 0.0) {
        return Err(invalid("abs_tol", config.abs_tol, "positive and finite"));
    }
    if !(config.min_step_s.is_finite() && config.min_step_s > 0.0) {
        return Err(invalid("min_step_s", config.min_step_s, "positive and finite"));
    }
    if config.max_step_s.is_nan() || config.max_step_s <= config.min_step_s {
        return Err(invalid("max_step_s", config.max_step_s, "greater than min_step_s"));
    }
    if let Some(h0) = config.initial_step_s
        && !(h0.is_finite() && h0 >= config.min_step_s)
    {
        return Err(invalid("initial_step_s", h0, "finite and at least min_step_s"));
    }
    Ok(())
}

impl Integrator for Dopri5 {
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
        self.stats = Stats::default();
        self.t_s = time_s;
        self.t_prev_s = time_s;
        self.h_last_s = 0.0;
        self.err_old = 1e-4;
        self.last_rejected = false;
        self.y.copy_from_slice(y0);
        sys.rhs(time_s, &self.y, &mut self.k1);
        self.stats.rhs_evals += 1;
        if let Some(state_idx) = first_non_finite(&self.k1) {
            return Err(DynamicsError::NonFiniteState { time_s, state_idx });
        }
        self.h_s = match self.config.initial_step_s {
            Some(h0) => h0.min(self.config.max_step_s),
            None => self.initial_step(sys),
        };
        self.h_s = self.h_s.max(self.config.min_step_s);
        Ok(())
    }

    fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t_limit_s: f64,
    ) -> Result<(), DynamicsError> {
        let n = self.n_states;
        let t = self.t_s;
        let (rtol, atol) = (self.config.rel_tol, self.config.abs_tol);
        loop {
            let mut h = self.h_s.min(self.config.max_step_s);
            // Land on the limit: stretch a step that would stop just short of it (Hairer's
            // 1.01 rule) and shorten one that would pass it.
            if t + 1.01 * h >= t_limit_s {
                h = t_limit_s - t;
            }
            if h.is_nan() || h <= 0.0 || t + h == t {
                return Err(DynamicsError::StepSizeTooSmall {
                    time_s: t,
                    step_s: h,
                    min_step_s: self.config.min_step_s,
                });
            }

            for i in 0..n {
                self.y_stage[i] = self.y[i] + h * A21 * self.k1[i];
            }
            sys.rhs(t + C2 * h, &self.y_stage, &mut self.k2);
            for i in 0..n {
                self.y_stage[i] = self.y[i] + h * (A31 * self.k1[i] + A32 * self.k2[i]);
            }
            sys.rhs(t + C3 * h, &self.y_stage, &mut self.k3);
            for i in 0..n {
                self.y_stage[i] =
                    self.y[i] + h * (A41 * self.k1[i] + A42 * self.k2[i] + A43 * self.k3[i]);
            }
            sys.rhs(t + C4 * h, &self.y_stage, &mut self.k4);
            for i in 0..n {
                self.y_stage[i] = self.y[i]
                    + h * (A51 * self.k1[i]
                        + A52 * self.k2[i]
                        + A53 * self.k3[i]
                        + A54 * self.k4[i]);
            }
            sys.rhs(t + C5 * h, &self.y_stage, &mut self.k5);
            for i in 0..n {
                self.y_stage[i] = self.y[i]
                    + h * (A61 * self.k1[i]
                        + A62 * self.k2[i]
                        + A63 * self.k3[i]
                        + A64 * self.k4[i]
                        + A65 * self.k5[i]);
            }
            let t_new = t + h;
            sys.rhs(t_new, &self.y_stage, &mut self.k6);
            for i in 0..n {
                self.y_new[i] = self.y[i]
                    + h * (A71 * self.k1[i]
                        + A73 * self.k3[i]
                        + A74 * self.k4[i]
                        + A75 * self.k5[i]
                        + A76 * self.k6[i]);
            }
            sys.rhs(t_new, &self.y_new, &mut self.k7);
            self.stats.rhs_evals += 6;
            for i in 0..n {
                self.err[i] = h
                    * (E1 * self.k1[i]
                        + E3 * self.k3[i]
                        + E4 * self.k4[i]
                        + E5 * self.k5[i]
                        + E6 * self.k6[i]
                        + E7 * self.k7[i]);
            }
            let err = error_norm(&self.err, &self.y, &self.y_new, rtol, atol);

            if err.is_finite() && err <= 1.0 {
                // Accepted: PI controller for the next step.
                let fac11 = err.powf(EXPO1);
                let fac =
                    (fac11 / self.err_old.powf(BETA) / SAFETY).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
                let mut h_new = h / fac;
                if self.last_rejected {
                    h_new = h_new.min(h);
                }
                self.err_old = err.max(1e-4);
                self.last_rejected = false;

                // Dense output coefficients (Hairer's `dopri5.f`).
                for i in 0..n {
                    let ydiff = self.y_new[i] - self.y[i];
                    let bspl = h * self.k1[i] - ydiff;
                    self.rcont[0][i] = self.y[i];
                    self.rcont[1][i] = ydiff;
                    self.rcont[2][i] = bspl;
                    self.rcont[3][i] = ydiff - h * self.k7[i] - bspl;
                    self.rcont[4][i] = h
                        * (D1 * self.k1[i]
                            + D3 * self.k3[i]
                            + D4 * self.k4[i]
                            + D5 * self.k5[i]
                            + D6 * self.k6[i]
                            + D7 * self.k7[i]);
                }
                std::mem::swap(&mut self.y, &mut self.y_new);
                std::mem::swap(&mut self.k1, &mut self.k7);
                self.t_prev_s = t;
                self.t_s = if h == t_limit_s - t { t_limit_s } else { t_new };
                self.h_last_s = h;
                self.h_s = h_new.min(self.config.max_step_s);
                self.stats.steps += 1;
                return Ok(());
            }

            // Rejected: shrink (a non-finite error estimate shrinks by the largest factor).
            self.stats.rejected_steps += 1;
            self.last_rejected = true;
            let shrink = if err.is_finite() {
                (err.powf(EXPO1) / SAFETY).min(1.0 / FAC_MIN)
            } else {
                1.0 / FAC_MIN
            };
            let h_new = h / shrink;
            if h_new < self.config.min_step_s {
                return Err(DynamicsError::StepSizeTooSmall {
                    time_s: t,
                    step_s: h_new,
                    min_step_s: self.config.min_step_s,
                });
            }
            self.h_s = h_new;
        }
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
        if self.h_last_s == 0.0 {
            out.copy_from_slice(&self.y);
            return;
        }
        let theta = (time_s - self.t_prev_s) / self.h_last_s;
        let theta1 = 1.0 - theta;
        let [r1, r2, r3, r4, r5] = &self.rcont;
        for i in 0..self.n_states {
            out[i] = r1[i] + theta * (r2[i] + theta1 * (r3[i] + theta * (r4[i] + theta1 * r5[i])));
        }
    }

    fn stats(&self) -> &Stats {
        &self.stats
    }

    fn last_step_s(&self) -> f64 {
        self.h_last_s
    }
}
