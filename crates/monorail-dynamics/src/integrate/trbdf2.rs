//! TR-BDF2: an L-stable, adaptive, implicit one-step method for stiff parameter sets.

use std::fmt;

use faer::{
    Mat, Par,
    dyn_stack::{MemBuffer, MemStack, StackReq},
    linalg::lu::partial_pivoting::{factor, solve},
    perm::PermRef,
};

use crate::{
    DynamicsError, OdeSystem,
    integrate::{Integrator, Stats, check_lengths, error_norm, first_non_finite, invalid},
    linearise::{FdJacobian, FdScheme},
};

/// Run options of [`TrBdf2`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrBdf2Config {
    /// Relative tolerance of the local error (dimensionless, e.g. 1e-5).
    pub rel_tol: f64,
    /// Absolute tolerance of the local error, in the unit of each state.
    pub abs_tol: f64,
    /// First step, s; `None` picks `0.01·‖y₀‖/‖f(t₀, y₀)‖` (bounded by `max_step_s`).
    pub initial_step_s: Option<f64>,
    /// Smallest allowed step, s; needing a smaller one returns
    /// [`DynamicsError::StepSizeTooSmall`].
    pub min_step_s: f64,
    /// Largest allowed step, s (`f64::INFINITY` for no limit).
    pub max_step_s: f64,
    /// Newton iterations per stage before the solve counts as failed (typically 4–10).
    pub max_newton_iterations: u32,
    /// State magnitude below which the finite-difference Jacobian perturbs by an absolute
    /// rather than relative amount (see [`FdJacobian::new`]).
    pub fd_state_scale: f64,
}

impl TrBdf2Config {
    /// The given tolerances with an automatic first step, minimum step 1e-12 s, no maximum,
    /// 8 Newton iterations and a finite-difference state scale of 1.
    pub fn with_tolerances(rel_tol: f64, abs_tol: f64) -> Self {
        Self {
            rel_tol,
            abs_tol,
            initial_step_s: None,
            min_step_s: 1e-12,
            max_step_s: f64::INFINITY,
            max_newton_iterations: 8,
            fd_state_scale: 1.0,
        }
    }
}

/// `γ = 2 − √2`: the trapezoidal stage ends at `t + γh`; with this `γ` both implicit stages
/// have the same diagonal coefficient `d = γ/2` (Hosea & Shampine 1996, Section 2).
const GAMMA: f64 = 2.0 - std::f64::consts::SQRT_2;
const D: f64 = GAMMA / 2.0;
/// `w = √2/4`, the BDF2 stage weights: `z₃ = yₙ + h(w fₙ + w f₂ + d f₃)`.
const W: f64 = std::f64::consts::SQRT_2 / 4.0;
/// Error weights `b − b̂` against the embedded third-order solution
/// `b̂ = ((1 − w)/3, (3w + 1)/3, d/3)` (Hosea & Shampine 1996, Eq. 2.5).
const E1: f64 = (4.0 * W - 1.0) / 3.0;
const E2: f64 = -1.0 / 3.0;
const E3: f64 = 2.0 * D / 3.0;

/// Step controller: safety factor and bounds of the step ratio, as in Hairer's codes.
const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 5.0;
/// Keep the step (and the factorised iteration matrix) if the proposed ratio is in
/// `[1, HOLD_RATIO_MAX]` (Hairer & Wanner, *Solving ODEs II*, IV.8, `quot1`/`quot2`).
const HOLD_RATIO_MAX: f64 = 1.2;
/// Relative step change up to which the factorised iteration matrix is reused (as CVODE's
/// `dgmax` = 0.3, Hindmarsh et al. 2005): `I − d·h_LU·J` instead of `I − d·h·J` changes the
/// Newton rate by at most ≈ 0.3, and an LU costs as much as many Newton iterations for
/// n ≳ 30.
const LU_REUSE_TOLERANCE: f64 = 0.3;
/// Step reduction after a Newton failure with a fresh Jacobian.
const NEWTON_FAIL_SHRINK: f64 = 0.25;
/// Newton contraction rate above which the Jacobian is re-evaluated at the next step.
const JACOBIAN_RECOMPUTE_RATE: f64 = 0.2;
/// Factor on RADAU5's Newton tolerance `fnewt = max(10ε/rtol, min(0.03, √rtol))`. The stage
/// slopes are recovered from the stage equations, `f = (z − ψ)/(d·h)`, which divides the Newton
/// error by `d·h`; with the plain `fnewt` a tumbling body on a bushing
/// (`tests/integrators_multibody.rs`) drifted in quaternion norm and diverged at rtol 1e-5,
/// with this factor it is stable at every tolerance tried (cost: ≈ 1.5× the Newton
/// iterations).
const NEWTON_TOL_FACTOR: f64 = 0.03;
/// Newton contraction rate treated as divergence.
const NEWTON_DIVERGENCE_RATE: f64 = 0.99;

/// TR-BDF2 (Bank, Coughran, Fichtner, Grosse, Rose & Smith 1985; implemented as the
/// three-stage ESDIRK of Hosea & Shampine 1996, as in MATLAB's `ode23tb`).
///
/// One step from `tₙ` to `tₙ + h`: a trapezoidal stage to `tₙ + γh`, then a BDF2 stage to
/// `tₙ + h`. Both stage equations `z − d·h·f(z) = ψ` are solved by simplified Newton with the
/// iteration matrix `M = I − d·h·J`, factorised by a faer LU with partial pivoting, from Hermite
/// predictors, with at least two iterations so the contraction rate is always measured, and
/// the stage slopes recovered from the stage equations (`f = (z − ψ)/(d·h)`). `J` (analytic
/// via [`OdeSystem::jacobian`] if provided, else forward differences) is kept across steps
/// and only re-evaluated when Newton converges slowly or fails; `M` is refactorised only when
/// `h` has changed by more than 30 % since its factorisation, and `h` is held when the
/// controller would enlarge it by less than 20 %. A Newton
/// failure first refactorises a reused iteration matrix, then refreshes a stale Jacobian, then
/// quarters the step. The step controller takes
/// the smaller of the standard and Gustafsson's predictive proposals. The local error estimate
/// (difference to the embedded third-order solution) is filtered through `M⁻¹` (Shampine's
/// device for stiff problems) before the weighted RMS norm. Dense output: cubic Hermite
/// interpolation of `(yₙ, fₙ, yₙ₊₁, fₙ₊₁)`.
///
/// The method is second order, L-stable and stiffly accurate (`yₙ₊₁ = z₃`).
pub struct TrBdf2 {
    config: TrBdf2Config,
    n_states: usize,
    newton_tol: f64,
    t_s: f64,
    t_prev_s: f64,
    h_s: f64,
    h_last_s: f64,
    last_rejected: bool,
    /// Step and error norm of the previous accepted step (for the predictive controller; 0
    /// when there is none yet).
    h_accepted_prev_s: f64,
    err_accepted_prev: f64,
    eta_old: f64,
    theta_max: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    f_n: Vec<f64>,
    f_prev: Vec<f64>,
    z: Vec<f64>,
    psi: Vec<f64>,
    fz: Vec<f64>,
    z2: Vec<f64>,
    f2: Vec<f64>,
    f3: Vec<f64>,
    delta: Mat<f64>,
    jac: Mat<f64>,
    lu: Mat<f64>,
    perm_fwd: Vec<usize>,
    perm_bwd: Vec<usize>,
    lu_buf: MemBuffer,
    fd: FdJacobian,
    /// `J` holds a Jacobian that may be used.
    jac_valid: bool,
    /// `J` was evaluated at the current `(tₙ, yₙ)`.
    jac_fresh: bool,
    /// Step size `lu` was factorised for (NaN if none).
    lu_h_s: f64,
    lu_ok: bool,
    stats: Stats,
}

impl fmt::Debug for TrBdf2 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("TrBdf2")
            .field("config", &self.config)
            .field("n_states", &self.n_states)
            .field("t_s", &self.t_s)
            .field("h_s", &self.h_s)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl TrBdf2 {
    /// Builds a TR-BDF2 integrator for `n_states` states, allocating all buffers (including
    /// the `n × n` Jacobian, the LU factors and the LU scratch).
    ///
    /// # Errors
    /// [`DynamicsError::InvalidSetting`] naming the first invalid field.
    pub fn new(n_states: usize, config: &TrBdf2Config) -> Result<Self, DynamicsError> {
        validate(config)?;
        let n = n_states;
        let zeros = || vec![0.0; n];
        let par = Par::Seq;
        let scratch = StackReq::any_of(&[
            factor::lu_in_place_scratch::<usize, f64>(n, n, par, Default::default()),
            solve::solve_in_place_scratch::<usize, f64>(n, 1, par),
        ]);
        // Newton tolerance relative to the error tolerance: RADAU5's `fnewt` (Hairer & Wanner),
        // tightened by NEWTON_TOL_FACTOR.
        let newton_tol = NEWTON_TOL_FACTOR
            * (10.0 * f64::EPSILON / config.rel_tol).max(config.rel_tol.sqrt().min(0.03));
        Ok(Self {
            config: config.clone(),
            n_states: n,
            newton_tol,
            t_s: 0.0,
            t_prev_s: 0.0,
            h_s: 0.0,
            h_last_s: 0.0,
            last_rejected: false,
            h_accepted_prev_s: 0.0,
            err_accepted_prev: 0.0,
            eta_old: 1.0,
            theta_max: 0.0,
            y: zeros(),
            y_prev: zeros(),
            f_n: zeros(),
            f_prev: zeros(),
            z: zeros(),
            psi: zeros(),
            fz: zeros(),
            z2: zeros(),
            f2: zeros(),
            f3: zeros(),
            delta: Mat::zeros(n, 1),
            jac: Mat::zeros(n, n),
            lu: Mat::zeros(n, n),
            perm_fwd: vec![0; n],
            perm_bwd: vec![0; n],
            lu_buf: MemBuffer::new(scratch),
            fd: FdJacobian::new(n, config.fd_state_scale)?,
            jac_valid: false,
            jac_fresh: false,
            lu_h_s: f64::NAN,
            lu_ok: false,
            stats: Stats::default(),
        })
    }

    /// The step size the controller proposes for the next step, s.
    pub fn next_step_s(&self) -> f64 {
        self.h_s
    }

    /// Evaluates `J` at the current `(tₙ, yₙ)`; invalidates the factorisation.
    fn evaluate_jacobian<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
    ) -> Result<(), DynamicsError> {
        if !sys.jacobian(self.t_s, &self.y, self.jac.as_mut()) {
            let evals = self.fd.compute_into(
                sys,
                self.t_s,
                &self.y,
                Some(&self.f_n),
                FdScheme::Forward,
                self.jac.as_mut(),
            )?;
            self.stats.rhs_evals += evals;
        }
        self.stats.jacobian_evals += 1;
        self.jac_valid = true;
        self.jac_fresh = true;
        self.lu_h_s = f64::NAN;
        Ok(())
    }

    /// Factorises `M = I − d·h·J`; records whether the factors are usable.
    fn factorise(&mut self, h: f64) {
        let n = self.n_states;
        let dh = D * h;
        for j in 0..n {
            for i in 0..n {
                let identity = if i == j { 1.0 } else { 0.0 };
                self.lu[(i, j)] = identity - dh * self.jac[(i, j)];
            }
        }
        factor::lu_in_place(
            self.lu.as_mut(),
            &mut self.perm_fwd,
            &mut self.perm_bwd,
            Par::Seq,
            MemStack::new(&mut self.lu_buf),
            Default::default(),
        );
        self.stats.lu_factorisations += 1;
        self.lu_h_s = h;
        self.lu_ok = (0..n).all(|i| {
            let u = self.lu[(i, i)];
            u.is_finite() && u != 0.0
        });
    }

    /// Solves `M x = delta` in place.
    fn solve_delta(&mut self) {
        let perm = PermRef::new_checked(&self.perm_fwd, &self.perm_bwd, self.n_states);
        solve::solve_in_place(
            self.lu.as_ref(),
            self.lu.as_ref(),
            perm,
            self.delta.as_mut(),
            Par::Seq,
            MemStack::new(&mut self.lu_buf),
        );
    }

    /// Simplified Newton for `z − d·h·f(t_stage, z) = ψ`, starting from `self.z`; returns
    /// whether it converged (Hairer & Wanner, *Solving ODEs II*, IV.8, Eq. 8.10–8.12 test).
    fn newton<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t_stage: f64, h: f64) -> bool {
        let n = self.n_states;
        let dh = D * h;
        let (rtol, atol) = (self.config.rel_tol, self.config.abs_tol);
        let mut eta = self.eta_old.max(f64::EPSILON).powf(0.8);
        let mut norm_prev = 0.0;
        for k in 0..self.config.max_newton_iterations {
            sys.rhs(t_stage, &self.z, &mut self.fz);
            self.stats.rhs_evals += 1;
            for i in 0..n {
                self.delta[(i, 0)] = self.psi[i] + dh * self.fz[i] - self.z[i];
            }
            if (0..n).any(|i| !self.delta[(i, 0)].is_finite()) {
                return false;
            }
            self.solve_delta();
            self.stats.newton_iterations += 1;
            let mut sum = 0.0;
            for i in 0..n {
                let scale = atol + rtol * self.y[i].abs().max(self.z[i].abs());
                let r = self.delta[(i, 0)] / scale;
                sum += r * r;
            }
            let norm = (sum / n.max(1) as f64).sqrt();
            if !norm.is_finite() {
                return false;
            }
            if k > 0 {
                let theta = norm / norm_prev;
                self.theta_max = self.theta_max.max(theta);
                if theta >= NEWTON_DIVERGENCE_RATE {
                    return false;
                }
                eta = theta / (1.0 - theta);
            }
            for i in 0..n {
                self.z[i] += self.delta[(i, 0)];
            }
            // At least two iterations (unless the predictor is exact), so the contraction rate
            // θ is always measured: accepting the first iterate on the previous step's rate
            // turns the scheme into a W-method with a Jacobian that is never refreshed, which
            // loses stability once J is stale (seen on a tumbling body on a stiff bushing).
            if norm == 0.0 || (k > 0 && eta * norm <= self.newton_tol) {
                self.eta_old = eta;
                return true;
            }
            norm_prev = norm;
        }
        false
    }

    /// Both stages; on success `z2/f2` hold stage 2 and `z/f3` the new solution and its slope.
    fn solve_stages<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64) -> bool {
        let n = self.n_states;
        let dh = D * h;
        self.theta_max = 0.0;
        // Stage 2 (trapezoidal rule to t + γh). Predictor: the previous step's cubic Hermite
        // extrapolated (follows curved trajectories to third order, which matters when stiff
        // elements turn small off-trajectory errors into large forces); explicit Euler on the
        // first step.
        for i in 0..n {
            self.psi[i] = self.y[i] + dh * self.f_n[i];
        }
        if self.h_last_s > 0.0 {
            let s = 1.0 + GAMMA * h / self.h_last_s;
            hermite_into(
                &self.y_prev,
                &self.f_prev,
                &self.y,
                &self.f_n,
                self.h_last_s,
                s,
                &mut self.z,
            );
        } else {
            for i in 0..n {
                self.z[i] = self.y[i] + GAMMA * h * self.f_n[i];
            }
        }
        if !self.newton(sys, t + GAMMA * h, h) {
            return false;
        }
        for i in 0..n {
            self.z2[i] = self.z[i];
            // Stage slope from the stage equation itself (exact for the converged iterate,
            // and free of the stiff amplification of the Newton residual).
            self.f2[i] = (self.z2[i] - self.psi[i]) / dh;
        }
        // Stage 3 (BDF2 to t + h). Predictor: the cubic Hermite through (yₙ, fₙ) and (z₂, f₂)
        // on [t, t + γh], extrapolated to t + h.
        for i in 0..n {
            self.psi[i] = self.y[i] + W * h * (self.f_n[i] + self.f2[i]);
        }
        hermite_into(&self.y, &self.f_n, &self.z2, &self.f2, GAMMA * h, 1.0 / GAMMA, &mut self.z);
        if !self.newton(sys, t + h, h) {
            return false;
        }
        for i in 0..n {
            self.f3[i] = (self.z[i] - self.psi[i]) / dh;
        }
        true
    }
}

fn validate(config: &TrBdf2Config) -> Result<(), DynamicsError> {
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
    if config.max_newton_iterations < 2 {
        return Err(invalid(
            "max_newton_iterations",
            f64::from(config.max_newton_iterations),
            "at least 2",
        ));
    }
    Ok(())
}

impl Integrator for TrBdf2 {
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
        self.last_rejected = false;
        self.h_accepted_prev_s = 0.0;
        self.err_accepted_prev = 0.0;
        self.eta_old = 1.0;
        self.jac_valid = false;
        self.jac_fresh = false;
        self.lu_h_s = f64::NAN;
        self.lu_ok = false;
        self.y.copy_from_slice(y0);
        self.y_prev.copy_from_slice(y0);
        sys.rhs(time_s, &self.y, &mut self.f_n);
        self.stats.rhs_evals += 1;
        if let Some(state_idx) = first_non_finite(&self.f_n) {
            return Err(DynamicsError::NonFiniteState { time_s, state_idx });
        }
        self.f_prev.copy_from_slice(&self.f_n);
        let h0 = match self.config.initial_step_s {
            Some(h0) => h0,
            None => {
                let (rtol, atol) = (self.config.rel_tol, self.config.abs_tol);
                let (mut d0, mut d1) = (0.0, 0.0);
                for i in 0..self.n_states {
                    let sk = atol + rtol * self.y[i].abs();
                    d0 += (self.y[i] / sk).powi(2);
                    d1 += (self.f_n[i] / sk).powi(2);
                }
                if d0 < 1e-10 || d1 < 1e-10 { 1e-6 } else { 0.01 * (d0 / d1).sqrt() }
            }
        };
        self.h_s = h0.min(self.config.max_step_s).max(self.config.min_step_s);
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
            if !self.jac_valid {
                self.evaluate_jacobian(sys)?;
            }
            // Refactorise only when h has moved more than LU_REUSE_TOLERANCE from the step the
            // factors belong to (the residual always uses the true h; a slightly wrong iteration
            // matrix only slows Newton, whose rate is monitored).
            let lu_matches = (h / self.lu_h_s - 1.0).abs() <= LU_REUSE_TOLERANCE;
            if !lu_matches {
                self.factorise(h);
            }
            let converged = self.lu_ok && self.solve_stages(sys, t, h);

            let h_new = if converged {
                // Error estimate h·Σ(bᵢ − b̂ᵢ)fᵢ, filtered by M⁻¹.
                for i in 0..n {
                    self.delta[(i, 0)] = h * (E1 * self.f_n[i] + E2 * self.f2[i] + E3 * self.f3[i]);
                }
                self.solve_delta();
                for i in 0..n {
                    self.fz[i] = self.delta[(i, 0)];
                }
                let err = error_norm(&self.fz, &self.y, &self.z, rtol, atol);
                if err.is_finite() && err <= 1.0 {
                    // Standard proposal, then Gustafsson's predictive controller (Hairer &
                    // Wanner, *Solving ODEs II*, Eq. IV.8.21), taking the smaller: it anticipates
                    // a growing error and so avoids most rejections.
                    let err_floor = err.max(1e-10);
                    let mut fac = SAFETY * err_floor.powf(-1.0 / 3.0);
                    if self.h_accepted_prev_s > 0.0 {
                        let predictive = fac
                            * (h / self.h_accepted_prev_s)
                            * (self.err_accepted_prev / err_floor).powf(1.0 / 3.0);
                        fac = fac.min(predictive);
                    }
                    self.h_accepted_prev_s = h;
                    self.err_accepted_prev = err.max(1e-2);
                    let mut h_new = h * fac.clamp(FAC_MIN, FAC_MAX);
                    if self.last_rejected {
                        h_new = h_new.min(h);
                    }
                    if (1.0..=HOLD_RATIO_MAX).contains(&(h_new / h)) {
                        h_new = h;
                    }
                    std::mem::swap(&mut self.y_prev, &mut self.y);
                    std::mem::swap(&mut self.y, &mut self.z);
                    std::mem::swap(&mut self.f_prev, &mut self.f_n);
                    std::mem::swap(&mut self.f_n, &mut self.f3);
                    self.t_prev_s = t;
                    self.t_s = if h == t_limit_s - t { t_limit_s } else { t + h };
                    self.h_last_s = h;
                    self.h_s = h_new.min(self.config.max_step_s);
                    self.last_rejected = false;
                    self.jac_fresh = false;
                    // Slow Newton: blame a reused factorisation first (cheap to redo), else
                    // the Jacobian.
                    if self.theta_max > JACOBIAN_RECOMPUTE_RATE {
                        if self.lu_h_s == h {
                            self.jac_valid = false;
                        } else {
                            self.lu_h_s = f64::NAN;
                        }
                    }
                    self.stats.steps += 1;
                    return Ok(());
                }
                self.stats.rejected_steps += 1;
                self.last_rejected = true;
                let fac = if err.is_finite() {
                    (SAFETY * err.powf(-1.0 / 3.0)).max(FAC_MIN)
                } else {
                    FAC_MIN
                };
                h * fac
            } else {
                self.stats.newton_failures += 1;
                self.stats.rejected_steps += 1;
                self.last_rejected = true;
                if self.lu_h_s != h {
                    // Retry the same step with the iteration matrix factorised for it.
                    self.lu_h_s = f64::NAN;
                    h
                } else if !self.jac_fresh {
                    // Retry the same step with a Jacobian at the current state.
                    self.jac_valid = false;
                    h
                } else {
                    h * NEWTON_FAIL_SHRINK
                }
            };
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
        let h = self.h_last_s;
        if h == 0.0 {
            out.copy_from_slice(&self.y);
            return;
        }
        let s = (time_s - self.t_prev_s) / h;
        hermite_into(&self.y_prev, &self.f_prev, &self.y, &self.f_n, h, s, out);
    }

    fn stats(&self) -> &Stats {
        &self.stats
    }

    fn last_step_s(&self) -> f64 {
        self.h_last_s
    }
}

/// Cubic Hermite polynomial through `(y0, f0)` at the start and `(y1, f1)` at the end of an
/// interval of length `h`, evaluated at the fraction `s` of it (`s > 1` extrapolates).
fn hermite_into(y0: &[f64], f0: &[f64], y1: &[f64], f1: &[f64], h: f64, s: f64, out: &mut [f64]) {
    let s2 = s * s;
    let s3 = s2 * s;
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    for i in 0..out.len() {
        out[i] = h00 * y0[i] + h * (h10 * f0[i] + h11 * f1[i]) + h01 * y1[i];
    }
}
