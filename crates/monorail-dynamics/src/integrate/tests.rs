//! Integrator tests on problems with closed-form solutions.
//!
//! Every tolerance below is derived from the method's error behaviour (order, stability
//! function) or from the error control's tolerance, and the derivation is stated next to it.

use std::{f64::consts::PI, time::Duration};

use crate::{
    DynamicsError, OdeSystem, StateCheck,
    integrate::{
        AnyIntegrator, Dopri5, Dopri5Config, IntegrateConfig, Integrator, IntegratorConfig,
        RK4_STABILITY_RADIUS, Rk4, Rk4Config, TrBdf2, TrBdf2Config, integrate,
        oscillator_max_eigenvalue_rad_per_s, rk4_stable_step_s,
    },
};

// ---------------------------------------------------------------------------------------------
// Test problems

/// `ẍ + 2ζω ẋ + ω² x = 0`, state `[x, ẋ]`.
struct Oscillator {
    omega: f64,
    zeta: f64,
}

impl OdeSystem for Oscillator {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) {
        dydt[0] = y[1];
        dydt[1] = -self.omega * self.omega * y[0] - 2.0 * self.zeta * self.omega * y[1];
    }
}

impl Oscillator {
    /// Closed-form solution for `x(0) = 1, ẋ(0) = 0`, underdamped (`ζ < 1`).
    fn exact(&self, t: f64) -> [f64; 2] {
        let wd = self.omega * (1.0 - self.zeta * self.zeta).sqrt();
        let s = self.zeta * self.omega;
        let e = (-s * t).exp();
        let x = e * ((wd * t).cos() + s / wd * (wd * t).sin());
        let v = -e * (self.omega * self.omega / wd) * (wd * t).sin();
        [x, v]
    }
}

/// `y' = y·cos t`, `y(0) = 1`: `y = exp(sin t)`. Non-autonomous and nonlinear in t.
struct ExpSin;

impl OdeSystem for ExpSin {
    fn n_states(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
        dydt[0] = y[0] * t.cos();
    }
}

/// Linear `ẏ = A y` with `A = Q diag(λ₁, λ₂) Qᵀ`, `Q` a rotation by 0.5 rad, so the stiff and
/// slow modes are coupled in both states.
struct StiffLinear {
    a: [[f64; 2]; 2],
    q: [[f64; 2]; 2],
    lambda: [f64; 2],
}

impl StiffLinear {
    fn new(lambda: [f64; 2]) -> Self {
        let (s, c) = 0.5_f64.sin_cos();
        let q = [[c, -s], [s, c]];
        let mut a = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                a[i][j] = (0..2).map(|k| q[i][k] * lambda[k] * q[j][k]).sum();
            }
        }
        Self { a, q, lambda }
    }
    fn exact(&self, t: f64, y0: &[f64; 2]) -> [f64; 2] {
        // y = Q exp(Λt) Qᵀ y0.
        let mut modal = [0.0; 2];
        for k in 0..2 {
            modal[k] = (self.q[0][k] * y0[0] + self.q[1][k] * y0[1]) * (self.lambda[k] * t).exp();
        }
        [
            self.q[0][0] * modal[0] + self.q[0][1] * modal[1],
            self.q[1][0] * modal[0] + self.q[1][1] * modal[1],
        ]
    }
}

impl OdeSystem for StiffLinear {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) {
        dydt[0] = self.a[0][0] * y[0] + self.a[0][1] * y[1];
        dydt[1] = self.a[1][0] * y[0] + self.a[1][1] * y[1];
    }
}

/// Van der Pol oscillator `ẍ − μ(1 − x²)ẋ + x = 0`, with its analytic Jacobian.
struct VanDerPol {
    mu: f64,
}

impl OdeSystem for VanDerPol {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) {
        dydt[0] = y[1];
        dydt[1] = self.mu * (1.0 - y[0] * y[0]) * y[1] - y[0];
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], mut jac: faer::MatMut<'_, f64>) -> bool {
        jac[(0, 0)] = 0.0;
        jac[(0, 1)] = 1.0;
        jac[(1, 0)] = -2.0 * self.mu * y[0] * y[1] - 1.0;
        jac[(1, 1)] = self.mu * (1.0 - y[0] * y[0]);
        true
    }
}

/// The same oscillator without the analytic Jacobian (forces finite differences).
struct VanDerPolFd(VanDerPol);

impl OdeSystem for VanDerPolFd {
    fn n_states(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
        self.0.rhs(t, y, dydt);
    }
}

// ---------------------------------------------------------------------------------------------
// Helpers

fn rk4(n: usize, h: f64) -> Rk4 {
    Rk4::new(n, &Rk4Config { step_s: h }).expect("valid config")
}

/// DOPRI5 forced to a fixed step `h`: the tolerance is so loose that no step is rejected, and
/// `initial = max = h` keeps the step constant.
fn dopri5_fixed(n: usize, h: f64) -> Dopri5 {
    let config = Dopri5Config {
        rel_tol: 1e6,
        abs_tol: 1e6,
        initial_step_s: Some(h),
        min_step_s: h * 1e-3,
        max_step_s: h,
    };
    Dopri5::new(n, &config).expect("valid config")
}

/// TR-BDF2 forced to a fixed step `h` in the same way.
fn trbdf2_fixed(n: usize, h: f64) -> TrBdf2 {
    let mut config = TrBdf2Config::with_tolerances(1e6, 1e6);
    config.initial_step_s = Some(h);
    config.min_step_s = h * 1e-3;
    config.max_step_s = h;
    TrBdf2::new(n, &config).expect("valid config")
}

fn dopri5(n: usize, rtol: f64, atol: f64) -> Dopri5 {
    Dopri5::new(n, &Dopri5Config::with_tolerances(rtol, atol)).expect("valid config")
}

fn trbdf2(n: usize, rtol: f64, atol: f64) -> TrBdf2 {
    TrBdf2::new(n, &TrBdf2Config::with_tolerances(rtol, atol)).expect("valid config")
}

fn run_config(t_end: f64, dt_out: f64) -> IntegrateConfig {
    IntegrateConfig {
        t_start_s: 0.0,
        t_end_s: t_end,
        output_interval_s: dt_out,
        wall_clock_budget: None,
        max_steps: None,
    }
}

/// Runs to `t_end` and returns the final state.
fn final_state<S: OdeSystem, I: Integrator>(
    sys: &mut S,
    integ: &mut I,
    y0: &[f64],
    t_end: f64,
) -> Vec<f64> {
    let mut sink = |_: &mut S, _: f64, _: &[f64]| {};
    integrate(sys, integ, y0, &run_config(t_end, t_end), &mut sink).expect("run succeeds");
    integ.state().to_vec()
}

/// Observed order `log2(e(h)/e(h/2))` for the three step sizes `h, h/2, h/4`, from the
/// final-time error of `ExpSin` at t = 2 s.
fn observed_orders(make: impl Fn(f64) -> Box<dyn FnMut() -> f64>) -> [f64; 2] {
    let errs: Vec<f64> = [0.2, 0.1, 0.05].iter().map(|&h| make(h)()).collect();
    [(errs[0] / errs[1]).log2(), (errs[1] / errs[2]).log2()]
}

fn expsin_error<I: Integrator + 'static>(mut integ: I) -> Box<dyn FnMut() -> f64> {
    Box::new(move || {
        let y = final_state(&mut ExpSin, &mut integ, &[1.0], 2.0);
        (y[0] - 2.0_f64.sin().exp()).abs()
    })
}

// ---------------------------------------------------------------------------------------------
// Convergence order

#[test]
fn rk4_global_error_converges_with_order_four() {
    let orders = observed_orders(|h| expsin_error(rk4(1, h)));
    // Asymptotic order 4; at h = 0.2 … 0.05 the leading term dominates, so the observed order
    // lies within ±0.25 of 4 (higher-order terms are O(h) relative: ≤ 20 %).
    for p in orders {
        assert!((p - 4.0).abs() < 0.25, "observed orders {orders:?}");
    }
}

#[test]
fn dopri5_global_error_converges_with_order_five() {
    // Fixed steps (see `dopri5_fixed`) so the fifth-order propagated solution is measured, not
    // the controller.
    let orders = observed_orders(|h| expsin_error(dopri5_fixed(1, h)));
    for p in orders {
        assert!((p - 5.0).abs() < 0.35, "observed orders {orders:?}");
    }
}

#[test]
fn trbdf2_global_error_converges_with_order_two() {
    let orders = observed_orders(|h| expsin_error(trbdf2_fixed(1, h)));
    // With the huge error tolerance of `trbdf2_fixed` the Newton tolerance is loose, but the
    // problem is linear in y, so one Newton iteration with the forward-difference Jacobian
    // (exact to O(√ε)) solves each stage to ≈ 1e-8 relative, far below the O(h²) error.
    // Observed order within ±0.2 of 2.
    for p in orders {
        assert!((p - 2.0).abs() < 0.2, "observed orders {orders:?}");
    }
}

#[test]
fn dopri5_local_error_is_of_order_six() {
    // One step from the exact value: the propagated fifth-order solution has local error
    // O(h⁶), so halving h divides it by ≈ 64 (accept 2^5.5 … 2^6.5).
    let local_error = |h: f64| {
        let mut integ = dopri5_fixed(1, h);
        integ.reset(&mut ExpSin, 0.3, &[0.3_f64.sin().exp()]).expect("reset");
        integ.step(&mut ExpSin, 10.0).expect("step");
        (integ.state()[0] - (0.3 + h).sin().exp()).abs()
    };
    let order = (local_error(0.1) / local_error(0.05)).log2();
    assert!((order - 6.0).abs() < 0.5, "local error order {order}");
}

// ---------------------------------------------------------------------------------------------
// Harmonic and damped oscillators

#[test]
fn rk4_harmonic_amplitude_and_phase_match_its_stability_function() {
    // RK4 on ẏ = Ay is y_{n+1} = R(hA) y_n with R(z) = 1 + z + z²/2 + z³/6 + z⁴/24, so after N
    // steps the complex amplitude is exactly R(iωh)^N: amplitude |R|^N, phase N·arg R.
    let omega = 2.0 * PI;
    let h = 0.01;
    let n_steps = 10_000; // 100 periods
    let mut sys = Oscillator { omega, zeta: 0.0 };
    let y = final_state(&mut sys, &mut rk4(2, h), &[1.0, 0.0], n_steps as f64 * h);
    let th = omega * h;
    let re = 1.0 - th * th / 2.0 + th.powi(4) / 24.0;
    let im = th - th.powi(3) / 6.0;
    let amplitude_expected = re.hypot(im).powi(n_steps);
    let phase_expected = n_steps as f64 * im.atan2(re);
    // x = A cos φ, ẋ/ω = −A sin φ.
    let amplitude = y[0].hypot(y[1] / omega);
    let phase = (-y[1] / omega).atan2(y[0]);
    let phase_wrapped = (phase_expected + PI).rem_euclid(2.0 * PI) - PI;
    // 10⁴ steps of round-off (ε ≈ 2e-16 each) bound the deviation from the exact recurrence.
    assert!((amplitude - amplitude_expected).abs() < 1e-11, "{amplitude} vs {amplitude_expected}");
    assert!((phase - phase_wrapped).abs() < 1e-10, "{phase} vs {phase_wrapped}");
    // And the recurrence itself: amplitude loss N·θ⁶/144 ≈ 4.3e-7, phase lag N·θ⁵/120 ≈ 8e-6
    // rad over 100 periods (leading terms of |R| and arg R − θ).
    let amplitude_loss = 1.0 - amplitude;
    assert!((amplitude_loss - n_steps as f64 * th.powi(6) / 144.0).abs() < 0.05 * amplitude_loss);
    let phase_lag = (n_steps as f64 * th - phase_expected).abs();
    assert!((phase_lag - n_steps as f64 * th.powi(5) / 120.0).abs() < 0.05 * phase_lag);
}

#[test]
fn adaptive_integrators_keep_harmonic_amplitude_and_phase_over_100_periods() {
    let omega = 2.0 * PI;
    let t_end = 100.0;
    let mut sys = Oscillator { omega, zeta: 0.0 };
    let exact = sys.exact(t_end);
    // DOPRI5 at rtol = atol = 1e-9: the local error per step ≤ 1e-9 relative; over ~100 steps
    // per period × 100 periods a global error of a few 1e-7 is the tolerance-proportional
    // expectation (errors add, they do not cancel, for the phase). Bound 1e-6.
    let y = final_state(&mut sys, &mut dopri5(2, 1e-9, 1e-9), &[1.0, 0.0], t_end);
    let amplitude = y[0].hypot(y[1] / omega);
    assert!((amplitude - 1.0).abs() < 1e-6, "dopri5 amplitude {amplitude}");
    assert!((y[0] - exact[0]).abs() < 1e-6, "dopri5 x {} vs {}", y[0], exact[0]);
    // TR-BDF2 at rtol = 1e-7: second order, so ~1/h_per_period³ … its numerical damping over
    // 100 periods is bounded by the accepted local errors: ≤ 100 periods × steps per period ×
    // tol. Observed ≈ 1e-4; bound 1e-3 for amplitude and 1e-2 for the phase-sensitive x.
    let y = final_state(&mut sys, &mut trbdf2(2, 1e-7, 1e-7), &[1.0, 0.0], t_end);
    let amplitude = y[0].hypot(y[1] / omega);
    assert!((amplitude - 1.0).abs() < 1e-3, "trbdf2 amplitude {amplitude}");
    assert!((y[0] - exact[0]).abs() < 1e-2, "trbdf2 x {} vs {}", y[0], exact[0]);
}

#[test]
fn damped_oscillator_matches_closed_form_for_every_integrator() {
    let omega = 2.0 * PI * 1.5;
    let mut sys = Oscillator { omega, zeta: 0.05 };
    let t_end = 4.0;
    let exact = sys.exact(t_end);
    let error_of = |y: &[f64]| (y[0] - exact[0]).abs().max((y[1] - exact[1]).abs() / omega);

    // RK4, h = 1e-3: the phase error per step is (ωh)⁵/120 and the amplitude error (ωh)⁶/144,
    // so after t/h = 4000 steps the error is ≈ 4000·(9.4e-3)⁵/120 ≈ 2.4e-9. Bound 1e-8.
    let err = error_of(&final_state(&mut sys, &mut rk4(2, 1e-3), &[1.0, 0.0], t_end));
    assert!(err < 1e-8, "rk4 error {err}");

    // The adaptive ones: global error against the tolerance. DOPRI5 propagates the 5th-order
    // solution with h ∝ tol^{1/5}, so err ∝ tol; measured err ≈ 2.0·tol at 1e-6, 1e-8, 1e-10.
    // TR-BDF2 is 2nd order with h ∝ tol^{1/3}, so err ∝ tol^{2/3}; measured ≈ 2.4·tol^{2/3}.
    // Assert the error constants stay below 5 (a wrong controller exponent or error weight
    // would change them by orders of magnitude) and the proportionality over two decades.
    let dp = |tol: f64, sys: &mut Oscillator| {
        error_of(&final_state(sys, &mut dopri5(2, tol, tol), &[1.0, 0.0], t_end))
    };
    let tr = |tol: f64, sys: &mut Oscillator| {
        error_of(&final_state(sys, &mut trbdf2(2, tol, tol), &[1.0, 0.0], t_end))
    };
    let (dp8, dp10) = (dp(1e-8, &mut sys), dp(1e-10, &mut sys));
    assert!(dp8 < 5.0 * 1e-8 && dp10 < 5.0 * 1e-10, "dopri5 errors {dp8}, {dp10}");
    assert!((50.0..200.0).contains(&(dp8 / dp10)), "dopri5 ratio {}", dp8 / dp10);
    let (tr6, tr8) = (tr(1e-6, &mut sys), tr(1e-8, &mut sys));
    let two_thirds = |tol: f64| tol.powf(2.0 / 3.0);
    assert!(
        tr6 < 5.0 * two_thirds(1e-6) && tr8 < 5.0 * two_thirds(1e-8),
        "trbdf2 errors {tr6}, {tr8}"
    );
    // Theory 100^{2/3} ≈ 21.5.
    assert!((15.0..30.0).contains(&(tr6 / tr8)), "trbdf2 ratio {}", tr6 / tr8);
}

// ---------------------------------------------------------------------------------------------
// Stiff problems and divergence

#[test]
fn stiff_system_implicit_takes_large_stable_steps_and_rk4_diverges_with_an_error() {
    let lambda = [-1.0, -1e5];
    let y0 = [1.0, 0.5];
    let t_end = 10.0;
    let mut sys = StiffLinear::new(lambda);
    let exact = sys.exact(t_end, &y0);

    let mut implicit = trbdf2(2, 1e-6, 1e-9);
    let mut sink = |_: &mut StiffLinear, _: f64, _: &[f64]| {};
    let report = integrate(&mut sys, &mut implicit, &y0, &run_config(t_end, 0.1), &mut sink)
        .expect("implicit run succeeds");
    let y = implicit.state();
    // Accuracy on the slow mode: e^{-10} ≈ 4.5e-5 remains; the global error is bounded by the
    // sum of accepted local errors ≈ steps × rtol·|y| — well under 1e-6 absolute.
    for i in 0..2 {
        assert!((y[i] - exact[i]).abs() < 1e-6, "state {i}: {} vs {}", y[i], exact[i]);
    }
    // Large steps: the largest accepted step is > 1000× the explicit stability limit
    // 2.6/1e5 = 2.6e-5 s. The step count is set by accuracy on the slow mode alone: local error
    // ≈ h³·|y⁽³⁾|/12 ≤ rtol·|y| with y ∝ e^{-t} gives h ≈ (12·1e-6)^{1/3} ≈ 0.02 s, i.e. ≈ 500
    // steps over 10 s (observed 378). Bound 1000, against ≥ 10/2.6e-5 ≈ 4e5 for an explicit
    // method.
    assert!(report.max_step_s > 1000.0 * RK4_STABILITY_RADIUS / 1e5, "{report:?}");
    assert!(report.stats.steps < 1000, "{:?}", report.stats);
    // Linear problem: the FD Jacobian is exact to O(√ε), Newton converges at once, so J is
    // evaluated only once.
    assert_eq!(report.stats.jacobian_evals, 1, "{:?}", report.stats);

    // RK4 at a step 2× above... at 0.01 s: |λ|h = 1000 ≫ 2.6, so the stiff mode is amplified by
    // |R(−1000)| ≈ 4e10 per step and overflows; the driver must report it, not panic.
    let res = integrate(&mut sys, &mut rk4(2, 0.01), &y0, &run_config(t_end, 0.1), &mut sink);
    match res {
        Err(DynamicsError::NonFiniteState { time_s, .. }) => {
            // Overflow of 1e308 at 4e10 per step: after ≈ 31 steps, i.e. t ≈ 0.31 s.
            assert!(time_s > 0.0 && time_s < 1.0, "diverged at {time_s}");
        }
        other => panic!("expected divergence error, got {other:?}"),
    }

    // RK4 below the stability limit (safety 0.9) is stable and accurate on the same system.
    let h = rk4_stable_step_s(1e5, 0.9).expect("valid");
    let y = final_state(&mut sys, &mut rk4(2, h), &y0, 1.0);
    let exact1 = sys.exact(1.0, &y0);
    for i in 0..2 {
        assert!((y[i] - exact1[i]).abs() < 1e-10, "state {i}: {} vs {}", y[i], exact1[i]);
    }
}

#[test]
fn dopri5_on_a_stiff_system_is_stopped_by_max_steps() {
    let mut sys = StiffLinear::new([-1.0, -1e5]);
    let mut config = run_config(10.0, 0.1);
    config.max_steps = Some(2_000);
    let mut sink = |_: &mut StiffLinear, _: f64, _: &[f64]| {};
    let res = integrate(&mut sys, &mut dopri5(2, 1e-6, 1e-9), &[1.0, 0.5], &config, &mut sink);
    // DOPRI5 is limited to |λ|h ≲ 3.3, i.e. h ≈ 3.3e-5 s → 3e5 steps for 10 s; it must stop at
    // the cap long before t = 10 s.
    match res {
        Err(DynamicsError::TooManySteps { time_s, max_steps }) => {
            assert_eq!(max_steps, 2_000);
            assert!(time_s < 1.0, "stopped at {time_s}");
        }
        other => panic!("expected TooManySteps, got {other:?}"),
    }
}

#[test]
fn blow_up_gives_step_size_too_small_not_a_hang() {
    // y' = y², y(0) = 1: y = 1/(1 − t) blows up at t = 1.
    struct BlowUp;
    impl OdeSystem for BlowUp {
        fn n_states(&self) -> usize {
            1
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) {
            dydt[0] = y[0] * y[0];
        }
    }
    let mut sink = |_: &mut BlowUp, _: f64, _: &[f64]| {};
    let run = |integ: &mut dyn FnMut() -> Result<f64, DynamicsError>| integ();
    let mut d = dopri5(1, 1e-6, 1e-9);
    let mut tr = trbdf2(1, 1e-6, 1e-9);
    for res in [
        run(&mut || {
            integrate(&mut BlowUp, &mut d, &[1.0], &run_config(2.0, 0.1), &mut sink)
                .map(|r| r.time_s)
        }),
        run(&mut || {
            integrate(&mut BlowUp, &mut tr, &[1.0], &run_config(2.0, 0.1), &mut sink)
                .map(|r| r.time_s)
        }),
    ] {
        match res {
            Err(DynamicsError::StepSizeTooSmall { time_s, .. }) => {
                // The step collapses where the solution becomes singular.
                assert!((time_s - 1.0).abs() < 1e-3, "stopped at {time_s}");
            }
            Err(DynamicsError::NonFiniteState { time_s, .. }) => {
                assert!((time_s - 1.0).abs() < 1e-3, "stopped at {time_s}");
            }
            other => panic!("expected a step-size or divergence error, got {other:?}"),
        }
    }
}

#[test]
fn check_state_stops_the_run_with_time_and_reason() {
    // x = sin(2πt) exceeds 0.5 first at t = 1/12 s.
    struct Limited(Oscillator);
    impl OdeSystem for Limited {
        fn n_states(&self) -> usize {
            2
        }
        fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
            self.0.rhs(t, y, dydt);
        }
        fn check_state(&self, _t: f64, y: &[f64]) -> StateCheck {
            if y[0].abs() > 0.5 {
                StateCheck::Diverged { quantity: "x", value: y[0], limit: 0.5 }
            } else {
                StateCheck::Ok
            }
        }
    }
    let mut sys = Limited(Oscillator { omega: 2.0 * PI, zeta: 0.0 });
    let h = 1e-3;
    let mut sink = |_: &mut Limited, _: f64, _: &[f64]| {};
    let y0 = [0.0, 2.0 * PI];
    match integrate(&mut sys, &mut rk4(2, h), &y0, &run_config(1.0, 0.01), &mut sink) {
        Err(DynamicsError::StateLimitExceeded { time_s, quantity, value, limit }) => {
            assert_eq!(quantity, "x");
            assert_eq!(limit, 0.5);
            assert!(value > 0.5);
            // The first accepted step past the crossing.
            assert!(time_s >= 1.0 / 12.0 && time_s <= 1.0 / 12.0 + h, "stopped at {time_s}");
        }
        other => panic!("expected StateLimitExceeded, got {other:?}"),
    }
}

#[test]
fn wall_clock_budget_stops_the_run() {
    let mut sys = Oscillator { omega: 1.0, zeta: 0.0 };
    let mut config = run_config(1e6, 1.0);
    // A zero budget is exceeded at the first clock check (after 16 steps); the run would
    // otherwise take 10¹⁰ steps.
    config.wall_clock_budget = Some(Duration::ZERO);
    let mut sink = |_: &mut Oscillator, _: f64, _: &[f64]| {};
    match integrate(&mut sys, &mut rk4(2, 1e-4), &[1.0, 0.0], &config, &mut sink) {
        Err(DynamicsError::WallClockBudgetExceeded { time_s, budget_s, elapsed_s }) => {
            assert_eq!(budget_s, 0.0);
            assert!(elapsed_s > 0.0);
            assert!((time_s - 16e-4).abs() < 1e-12, "stopped at {time_s}");
        }
        other => panic!("expected WallClockBudgetExceeded, got {other:?}"),
    }
}

#[test]
fn non_finite_initial_state_and_bad_settings_are_typed_errors() {
    let mut sys = Oscillator { omega: 1.0, zeta: 0.0 };
    let mut sink = |_: &mut Oscillator, _: f64, _: &[f64]| {};
    let res =
        integrate(&mut sys, &mut rk4(2, 0.1), &[f64::NAN, 0.0], &run_config(1.0, 0.1), &mut sink);
    assert_eq!(res, Err(DynamicsError::NonFiniteState { time_s: 0.0, state_idx: 0 }));
    let res =
        integrate(&mut sys, &mut rk4(3, 0.1), &[0.0, 0.0, 0.0], &run_config(1.0, 0.1), &mut sink);
    assert_eq!(res, Err(DynamicsError::StateLength { expected: 3, got: 2 }));
    let res = integrate(&mut sys, &mut rk4(2, 0.1), &[0.0, 0.0], &run_config(1.0, 0.0), &mut sink);
    assert!(matches!(res, Err(DynamicsError::InvalidSetting { field: "output_interval_s", .. })));
    let res = integrate(&mut sys, &mut rk4(2, 0.1), &[0.0, 0.0], &run_config(-1.0, 0.1), &mut sink);
    assert!(matches!(res, Err(DynamicsError::InvalidSetting { field: "t_end_s", .. })));
    assert!(matches!(
        Rk4::new(2, &Rk4Config { step_s: 0.0 }),
        Err(DynamicsError::InvalidSetting { field: "step_s", .. })
    ));
    assert!(matches!(
        Dopri5::new(2, &Dopri5Config::with_tolerances(-1.0, 1e-9)),
        Err(DynamicsError::InvalidSetting { field: "rel_tol", .. })
    ));
    assert!(matches!(
        TrBdf2::new(2, &TrBdf2Config::with_tolerances(1e-6, f64::NAN)),
        Err(DynamicsError::InvalidSetting { field: "abs_tol", .. })
    ));
}

// ---------------------------------------------------------------------------------------------
// Nonlinear agreement

#[test]
fn integrators_agree_on_van_der_pol() {
    let t_end = 10.0;
    let dt_out = 0.05;
    let y0 = [2.0, 0.0];
    let collect = |integ: &mut dyn FnMut(&mut Vec<[f64; 2]>)| {
        let mut out = Vec::new();
        integ(&mut out);
        out
    };
    let run = |integ_kind: u8| {
        collect(&mut |out: &mut Vec<[f64; 2]>| {
            let mut sys = VanDerPol { mu: 1.0 };
            let mut sink = |_: &mut VanDerPol, _: f64, y: &[f64]| out.push([y[0], y[1]]);
            let config = run_config(t_end, dt_out);
            match integ_kind {
                0 => integrate(&mut sys, &mut rk4(2, 1e-3), &y0, &config, &mut sink),
                1 => integrate(&mut sys, &mut dopri5(2, 1e-11, 1e-11), &y0, &config, &mut sink),
                _ => integrate(&mut sys, &mut trbdf2(2, 1e-8, 1e-10), &y0, &config, &mut sink),
            }
            .expect("run succeeds");
        })
    };
    let reference = run(1);
    let rk = run(0);
    let tr = run(2);
    assert_eq!(reference.len(), 201);
    let max_diff = |a: &[[f64; 2]], b: &[[f64; 2]]| {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
            .fold(0.0, f64::max)
    };
    // RK4 at h = 1e-3 (|λ|h ≲ 3e-3): global error C·h⁴ with C = O(10) on this limit cycle
    // (measured order 4 above) → ~1e-11; the RK4 dense output is third order, local error
    // O(h⁴) ≈ 1e-12 between steps. DOPRI5 at 1e-11 contributes ~1e-9 (tolerance × growth over
    // 10 s). Bound 1e-8.
    let d_rk = max_diff(&rk, &reference);
    assert!(d_rk < 1e-8, "rk4 vs dopri5: {d_rk}");
    // TR-BDF2 at rtol 1e-8: second-order global error ≈ a few 1e-6 on the relaxation phases.
    // Bound 1e-4 (≈ 1e-4 of the amplitude 2).
    let d_tr = max_diff(&tr, &reference);
    assert!(d_tr < 1e-4, "trbdf2 vs dopri5: {d_tr}");
}

#[test]
fn trbdf2_handles_stiff_van_der_pol_with_few_jacobians() {
    // μ = 1000: the classic stiff test (Hairer & Wanner, *Solving ODEs II*, IV.1). The period
    // of the relaxation oscillation is ≈ (3 − 2 ln 2)μ ≈ 1614 s.
    let mut sys = VanDerPol { mu: 1000.0 };
    let mut integ = trbdf2(2, 1e-5, 1e-8);
    let mut sink = |_: &mut VanDerPol, _: f64, _: &[f64]| {};
    let report = integrate(&mut sys, &mut integ, &[2.0, 0.0], &run_config(3000.0, 10.0), &mut sink)
        .expect("stiff run succeeds");
    // An explicit method needs h < 2.8/(2μ)… ≈ 1e-3 s on the slow branch: ≥ 3e6 steps. The
    // implicit one must do it in under 5000 steps and reuse the Jacobian on most of them.
    assert!(report.stats.steps < 5_000, "{:?}", report.stats);
    assert!(report.stats.jacobian_evals < report.stats.steps, "{:?}", report.stats);
    // x stays on the limit cycle |x| ≤ 2.02 (maximum of the relaxation cycle ≈ 2.0).
    assert!(integ.state()[0].abs() < 2.05, "{:?}", integ.state());
    // Same run with a finite-difference Jacobian: same number of steps within 10 % (the FD
    // Jacobian differs from the analytic one by O(√ε), so only Newton behaviour may differ).
    let mut fd_sys = VanDerPolFd(VanDerPol { mu: 1000.0 });
    let mut integ_fd = trbdf2(2, 1e-5, 1e-8);
    let mut sink_fd = |_: &mut VanDerPolFd, _: f64, _: &[f64]| {};
    let report_fd =
        integrate(&mut fd_sys, &mut integ_fd, &[2.0, 0.0], &run_config(3000.0, 10.0), &mut sink_fd)
            .expect("stiff FD run succeeds");
    let ratio = report_fd.stats.steps as f64 / report.stats.steps as f64;
    assert!((ratio - 1.0).abs() < 0.1, "{:?} vs {:?}", report_fd.stats, report.stats);
    assert!((integ_fd.state()[0] - integ.state()[0]).abs() < 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Dense output and output sampling

#[test]
fn dense_output_orders_between_steps() {
    // One step of size h from the exact value at t0; interpolate at θ = 0.5 and compare with
    // the exact solution. Local interpolation error O(h^{p+1}) with p the dense order: RK4 → 3
    // (ratio 16 on halving), DOPRI5 → 4 (ratio 32), TR-BDF2 Hermite cubic with its
    // second-order end slopes → 2 (ratio ≥ 8).
    let t0 = 0.3;
    // Mid-step. (Away from θ where the leading error coefficient of an extension vanishes:
    // for DOPRI5 on this problem it changes sign near θ = 0.37, which spoils the measurement.)
    let theta = 0.5;
    let interp_err = |integ: &mut dyn Integrator2, h: f64| {
        integ.reset2(t0, 0.3_f64.sin().exp());
        integ.step2(t0 + h);
        let t = t0 + theta * h;
        (integ.interp2(t) - t.sin().exp()).abs()
    };
    let order = |h: f64, make: &dyn Fn(f64) -> Box<dyn Integrator2>| {
        let e1 = interp_err(make(h).as_mut(), h);
        let e2 = interp_err(make(h / 2.0).as_mut(), h / 2.0);
        (e1 / e2).log2() - 1.0
    };
    let p_rk4 = order(0.1, &|h| Box::new(rk4(1, h)));
    let p_dp = order(0.1, &|h| Box::new(dopri5_fixed(1, h)));
    let p_tr = order(0.1, &|h| Box::new(trbdf2_fixed(1, h)));
    assert!((p_rk4 - 3.0).abs() < 0.2, "rk4 dense order {p_rk4}");
    assert!((p_dp - 4.0).abs() < 0.4, "dopri5 dense order {p_dp}");
    assert!(p_tr > 1.7, "trbdf2 dense order {p_tr}");
}

/// Object-safe shim over [`Integrator`] for the `ExpSin` problem (the trait's generic methods
/// make it non-object-safe).
trait Integrator2 {
    fn reset2(&mut self, t: f64, y: f64);
    fn step2(&mut self, t_limit: f64);
    fn interp2(&self, t: f64) -> f64;
}

impl<I: Integrator> Integrator2 for I {
    fn reset2(&mut self, t: f64, y: f64) {
        self.reset(&mut ExpSin, t, &[y]).expect("reset");
    }
    fn step2(&mut self, t_limit: f64) {
        self.step(&mut ExpSin, t_limit).expect("step");
    }
    fn interp2(&self, t: f64) -> f64 {
        let mut out = [0.0];
        self.interpolate_into(t, &mut out);
        out[0]
    }
}

#[test]
fn dopri5_dense_output_meets_the_tolerance_between_steps() {
    // Steps are ~0.05 s at 1e-8; output at 1 kHz falls mostly between steps. The dense output
    // error is of the order of the local error (tolerance-proportional), so it must stay
    // within 1e-6 of the exact solution over 5 periods of a 1 Hz oscillator.
    let mut sys = Oscillator { omega: 2.0 * PI, zeta: 0.02 };
    let mut max_err = 0.0_f64;
    let mut n = 0;
    let mut sink = |s: &mut Oscillator, t: f64, y: &[f64]| {
        let e = s.exact(t);
        max_err = max_err.max((y[0] - e[0]).abs());
        n += 1;
    };
    let mut integ = dopri5(2, 1e-8, 1e-8);
    let report = integrate(&mut sys, &mut integ, &[1.0, 0.0], &run_config(5.0, 1e-3), &mut sink)
        .expect("run");
    assert_eq!(n, 5001);
    // Output sampling must not force small steps: far fewer steps than output points.
    assert!(report.stats.steps < 1000, "{:?}", report.stats);
    assert!(max_err < 1e-6, "max dense-output error {max_err}");
}

#[test]
fn output_times_are_exactly_t0_plus_k_dt() {
    let t0 = 0.25;
    let dt = 1e-3;
    let t_end = 1.75;
    for kind in 0..3 {
        let mut sys = Oscillator { omega: 7.0, zeta: 0.1 };
        let mut times = Vec::new();
        let mut sink = |_: &mut Oscillator, t: f64, _: &[f64]| times.push(t);
        let config = IntegrateConfig {
            t_start_s: t0,
            t_end_s: t_end,
            output_interval_s: dt,
            wall_clock_budget: None,
            max_steps: None,
        };
        // Step sizes chosen incommensurate with the output interval.
        let report = match kind {
            0 => integrate(&mut sys, &mut rk4(2, 0.0007), &[1.0, 0.0], &config, &mut sink),
            1 => integrate(&mut sys, &mut dopri5(2, 1e-6, 1e-9), &[1.0, 0.0], &config, &mut sink),
            _ => integrate(&mut sys, &mut trbdf2(2, 1e-6, 1e-9), &[1.0, 0.0], &config, &mut sink),
        }
        .expect("run");
        assert_eq!(times.len(), 1501, "kind {kind}");
        assert_eq!(report.n_outputs, 1501);
        for (k, &t) in times.iter().enumerate() {
            let expected = (t0 + k as f64 * dt).min(t_end);
            assert_eq!(t.to_bits(), expected.to_bits(), "kind {kind}, k {k}");
        }
        assert_eq!(report.time_s, t_end);
    }
}

#[test]
fn reruns_are_bit_identical() {
    for kind in 0..3 {
        let run = || {
            let mut sys = VanDerPolFd(VanDerPol { mu: 5.0 });
            let mut out = Vec::new();
            let mut sink =
                |_: &mut VanDerPolFd, _: f64, y: &[f64]| out.extend(y.iter().map(|v| v.to_bits()));
            let config = run_config(20.0, 0.01);
            let report = match kind {
                0 => integrate(&mut sys, &mut rk4(2, 1e-3), &[2.0, 0.0], &config, &mut sink),
                1 => {
                    integrate(&mut sys, &mut dopri5(2, 1e-7, 1e-9), &[2.0, 0.0], &config, &mut sink)
                }
                _ => {
                    integrate(&mut sys, &mut trbdf2(2, 1e-6, 1e-9), &[2.0, 0.0], &config, &mut sink)
                }
            }
            .expect("run");
            (out, report)
        };
        let (a, ra) = run();
        let (b, rb) = run();
        assert_eq!(ra, rb, "kind {kind}");
        assert!(a == b, "kind {kind}: outputs differ");
    }
}

#[test]
fn an_integrator_can_be_reused_after_reset() {
    // Reset must clear all state: a second run on a fresh integrator and a reused one agree.
    let mut sys = VanDerPolFd(VanDerPol { mu: 5.0 });
    let mut reused = trbdf2(2, 1e-6, 1e-9);
    let _ = final_state(&mut sys, &mut reused, &[1.0, 1.0], 3.0);
    let a = final_state(&mut sys, &mut reused, &[2.0, 0.0], 5.0);
    let b = final_state(&mut sys, &mut trbdf2(2, 1e-6, 1e-9), &[2.0, 0.0], 5.0);
    assert_eq!(a, b);
}

// ---------------------------------------------------------------------------------------------
// Stable step helper

#[test]
fn rk4_stability_radius_is_the_minimum_over_the_left_half_plane() {
    // Scan directions φ ∈ [π/2, π] and radii: |R(z)| ≤ 1 for all |z| ≤ RK4_STABILITY_RADIUS,
    // and some direction becomes unstable just above 2.62 (the true minimum is 2.6156).
    let r = |z: (f64, f64)| {
        // R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 by Horner in complex arithmetic.
        let coeffs = [1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0];
        let (mut re, mut im) = (0.0, 0.0);
        for c in coeffs {
            let (nr, ni) = (re * z.0 - im * z.1 + c, re * z.1 + im * z.0);
            re = nr;
            im = ni;
        }
        re.hypot(im)
    };
    let mut unstable_just_above = false;
    for k in 0..=2000 {
        let phi = PI / 2.0 + PI / 2.0 * k as f64 / 2000.0;
        let (s, c) = phi.sin_cos();
        for j in 1..=400 {
            let rad = RK4_STABILITY_RADIUS * j as f64 / 400.0;
            assert!(r((rad * c, rad * s)) <= 1.0 + 1e-12, "unstable at φ = {phi}, |z| = {rad}");
        }
        if r((2.62 * c, 2.62 * s)) > 1.0 {
            unstable_just_above = true;
        }
    }
    assert!(unstable_just_above);
}

#[test]
fn rk4_at_the_stable_step_stays_bounded_and_above_it_grows() {
    // An oscillator with ζ = 0.54, the direction of the smallest stability radius.
    let mut sys = Oscillator { omega: 1000.0, zeta: 0.54 };
    let omega_max =
        oscillator_max_eigenvalue_rad_per_s(1e6, 2.0 * 0.54 * 1000.0, 1.0).expect("valid");
    assert!((omega_max - 1000.0).abs() < 1e-9);
    let h_ok = rk4_stable_step_s(omega_max, 0.99).expect("valid");
    let y = final_state(&mut sys, &mut rk4(2, h_ok), &[1.0, 0.0], 2000.0 * h_ok);
    assert!(y[0].abs() < 1.0 && y[1].abs() < 1000.0, "{y:?}");
    // 10 % above the limit: |R| > 1 on the eigenvalue, so the solution grows over 2000 steps.
    let h_bad = 1.1 * 2.6156 / omega_max;
    let y = final_state(&mut sys, &mut rk4(2, h_bad), &[1.0, 0.0], 2000.0 * h_bad);
    assert!(y[0].abs() > 1.0, "{y:?}");
}

#[test]
fn oscillator_eigenvalue_bound_matches_the_characteristic_roots() {
    // m s² + c s + k with m = 2, k = 800 (ω_n = 20): ζ = 3 → roots −ω_n(3 ± √8).
    let c = 2.0 * 3.0 * (800.0_f64 * 2.0).sqrt();
    let lam = oscillator_max_eigenvalue_rad_per_s(800.0, c, 2.0).expect("valid");
    assert!((lam - 20.0 * (3.0 + 8.0_f64.sqrt())).abs() < 1e-9);
    assert!(
        (oscillator_max_eigenvalue_rad_per_s(0.0, 10.0, 2.0).expect("valid") - 5.0).abs() < 1e-15
    );
    assert!(oscillator_max_eigenvalue_rad_per_s(1.0, 0.0, 0.0).is_err());
    assert!(rk4_stable_step_s(0.0, 0.5).is_err());
    assert!(rk4_stable_step_s(10.0, 1.5).is_err());
}

#[test]
fn any_integrator_reproduces_each_concrete_integrator_bit_for_bit() {
    let mut sys = VanDerPolFd(VanDerPol { mu: 2.0 });
    let y0 = [2.0, 0.0];
    let configs = [
        IntegratorConfig::Rk4(Rk4Config { step_s: 1e-3 }),
        IntegratorConfig::Dopri5(Dopri5Config::with_tolerances(1e-7, 1e-9)),
        IntegratorConfig::TrBdf2(TrBdf2Config::with_tolerances(1e-6, 1e-9)),
    ];
    let concrete = [
        final_state(&mut sys, &mut rk4(2, 1e-3), &y0, 5.0),
        final_state(&mut sys, &mut dopri5(2, 1e-7, 1e-9), &y0, 5.0),
        final_state(&mut sys, &mut trbdf2(2, 1e-6, 1e-9), &y0, 5.0),
    ];
    for (config, expected) in configs.iter().zip(concrete) {
        let mut any = AnyIntegrator::new(2, config).expect("valid");
        let y = final_state(&mut sys, &mut any, &y0, 5.0);
        assert_eq!(y, expected, "{}", any.name());
    }
    assert!(matches!(
        AnyIntegrator::new(2, &IntegratorConfig::Rk4(Rk4Config { step_s: f64::NAN })),
        Err(DynamicsError::InvalidSetting { field: "step_s", .. })
    ));
}
