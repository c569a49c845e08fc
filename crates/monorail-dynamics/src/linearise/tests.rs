//! Tests of finite-difference Jacobians and modal extraction against closed forms.

use std::f64::consts::PI;

use faer::{Mat, c64, linalg::solvers::DenseSolveCore};

use crate::{
    DynamicsError, OdeSystem,
    linearise::{FdJacobian, FdScheme, ModeKind, jacobian_fd, modes_of},
};

/// Lorenz system (σ = 10, ρ = 28, β = 8/3) with its analytic Jacobian.
struct Lorenz;

impl OdeSystem for Lorenz {
    fn n_states(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) {
        dydt[0] = 10.0 * (y[1] - y[0]);
        dydt[1] = y[0] * (28.0 - y[2]) - y[1];
        dydt[2] = y[0] * y[1] - 8.0 / 3.0 * y[2];
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], mut jac: faer::MatMut<'_, f64>) -> bool {
        let rows = [[-10.0, 10.0, 0.0], [28.0 - y[2], -1.0, -y[0]], [y[1], y[0], -8.0 / 3.0]];
        for i in 0..3 {
            for j in 0..3 {
                jac[(i, j)] = rows[i][j];
            }
        }
        true
    }
}

fn max_abs_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut m = 0.0_f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            m = m.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    m
}

#[test]
fn finite_difference_jacobians_match_the_analytic_one() {
    let y = [1.3, -2.1, 20.5];
    let mut analytic = Mat::zeros(3, 3);
    assert!(Lorenz.jacobian(0.0, &y, analytic.as_mut()));
    let mut fd = FdJacobian::new(3, 1.0).expect("valid scale");

    // Forward differences, δ = √ε·max(|y|, 1) ≈ 3e-7 for y = 20.5. Lorenz is quadratic, so the
    // truncation error is exactly δ·|∂²f/∂y²|/2 ≤ 3e-7·1/2 (second derivatives are 0 or ±1),
    // and round-off adds ε·|f|/δ ≈ 2e-16·60/1.5e-8 ≈ 1e-6. Bound 3e-6.
    let mut forward = Mat::zeros(3, 3);
    let evals = fd
        .compute_into(&mut Lorenz, 0.0, &y, None, FdScheme::Forward, forward.as_mut())
        .expect("fd");
    assert_eq!(evals, 4, "n + 1 right-hand sides without f(y)");
    let err = max_abs_diff(&forward, &analytic);
    assert!(err < 3e-6, "forward error {err}");

    // Passing f(y) saves one evaluation and gives the same matrix bit for bit.
    let mut f = [0.0; 3];
    Lorenz.rhs(0.0, &y, &mut f);
    let mut forward2 = Mat::zeros(3, 3);
    let evals = fd
        .compute_into(&mut Lorenz, 0.0, &y, Some(&f), FdScheme::Forward, forward2.as_mut())
        .expect("fd");
    assert_eq!(evals, 3);
    assert_eq!(max_abs_diff(&forward, &forward2), 0.0);

    // Central differences are exact for a quadratic up to round-off ε·|f|/δ with
    // δ = ε^{1/3}·max(|y|,1) ≈ 1.2e-4: ≈ 1e-10. Bound 1e-9.
    let central = jacobian_fd(&mut Lorenz, 0.0, &y).expect("fd");
    let err = max_abs_diff(&central, &analytic);
    assert!(err < 1e-9, "central error {err}");
}

#[test]
fn finite_difference_jacobian_of_a_transcendental_system() {
    // f(y) = (sin y₀·y₁, exp(y₀ − y₁)): not polynomial, so truncation error is visible; central
    // error O(δ²·|f'''|/6) with δ ≈ 6e-6 → ≈ 1e-11·e; bound 1e-8.
    struct Trans;
    impl OdeSystem for Trans {
        fn n_states(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) {
            dydt[0] = y[0].sin() * y[1];
            dydt[1] = (y[0] - y[1]).exp();
        }
    }
    let y = [0.7_f64, -0.4];
    let e = (y[0] - y[1]).exp();
    let analytic = [[y[0].cos() * y[1], y[0].sin()], [e, -e]];
    let jac = jacobian_fd(&mut Trans, 0.0, &y).expect("fd");
    for i in 0..2 {
        for j in 0..2 {
            assert!((jac[(i, j)] - analytic[i][j]).abs() < 1e-8, "({i},{j})");
        }
    }
}

#[test]
fn fd_jacobian_rejects_wrong_sizes() {
    let mut fd = FdJacobian::new(3, 1.0).expect("valid");
    let mut jac = Mat::zeros(2, 3);
    let res = fd.compute_into(&mut Lorenz, 0.0, &[0.0; 3], None, FdScheme::Central, jac.as_mut());
    assert_eq!(res, Err(DynamicsError::StateLength { expected: 3, got: 2 }));
    assert!(matches!(
        FdJacobian::new(3, 0.0),
        Err(DynamicsError::InvalidSetting { field: "state_scale", .. })
    ));
}

/// First-order matrix of decoupled oscillators `ẍ + 2ζω ẋ + ω² x = 0` (block diagonal, states
/// `[x₁, ẋ₁, x₂, ẋ₂, …]`), mixed by the similarity transform `T A T⁻¹` so that no eigenvector is
/// a unit vector. Eigenvalues are unchanged by the similarity.
fn mixed_oscillators(params: &[(f64, f64)]) -> Mat<f64> {
    let n = 2 * params.len();
    let mut a = Mat::<f64>::zeros(n, n);
    for (k, &(omega, zeta)) in params.iter().enumerate() {
        a[(2 * k, 2 * k + 1)] = 1.0;
        a[(2 * k + 1, 2 * k)] = -omega * omega;
        a[(2 * k + 1, 2 * k + 1)] = -2.0 * zeta * omega;
    }
    // T = I + 0.3·N with N strictly upper triangular of ones: unit upper triangular, so T⁻¹ is
    // exact in floating point via back substitution, cond(T) moderate.
    let mut t = Mat::<f64>::identity(n, n);
    for i in 0..n {
        for j in i + 1..n {
            t[(i, j)] = 0.3;
        }
    }
    let t_inv = t.as_ref().partial_piv_lu().inverse();
    &t * &a * &t_inv
}

#[test]
fn modes_of_mixed_oscillators_match_their_eigenvalues() {
    let w1 = 2.0 * PI * 1.5;
    let w2 = 2.0 * PI * 7.0;
    let w3 = 10.0;
    let a = mixed_oscillators(&[(w1, 0.02), (w2, 0.3), (w3, 2.0)]);
    let modes = modes_of(a.as_ref()).expect("evd");
    // Two oscillatory pairs (reported once each) and the overdamped DOF's two real roots
    // −ω₃(ζ ∓ √(ζ² − 1)) = −10(2 ∓ √3): 2.679 and 37.32 rad/s.
    assert_eq!(modes.len(), 4);
    let r_slow = 10.0 * (2.0 - 3.0_f64.sqrt());
    let r_fast = 10.0 * (2.0 + 3.0_f64.sqrt());
    // Sorted by natural frequency: 0.426 Hz (real), 1.5 Hz, 5.94 Hz (real), 7 Hz.
    let expected: [(ModeKind, f64, f64); 4] = [
        (ModeKind::Real, r_slow / (2.0 * PI), 1.0),
        (ModeKind::Oscillatory, 1.5, 0.02),
        (ModeKind::Real, r_fast / (2.0 * PI), 1.0),
        (ModeKind::Oscillatory, 7.0, 0.3),
    ];
    // The matrix is exact to round-off (entries ≤ ~2e3, cond(T) ≈ 10), and these eigenvalues
    // are well separated and non-defective, so the QR algorithm's backward error ε·‖A‖ gives
    // eigenvalue errors ≈ 1e-12 relative; bound 1e-9.
    for (mode, (kind, f_hz, zeta)) in modes.iter().zip(expected) {
        assert_eq!(mode.kind, kind, "{mode:?}");
        assert!((mode.natural_frequency_hz - f_hz).abs() < 1e-9 * f_hz, "{mode:?} vs {f_hz}");
        assert!((mode.damping_ratio - zeta).abs() < 1e-9, "{mode:?} vs ζ {zeta}");
        // A v = λ v, residual relative to ‖A‖·‖v‖ (‖A‖ ≈ 2e3, ‖v‖∞ = 1).
        let n = a.nrows();
        for i in 0..n {
            let mut av = c64::new(0.0, 0.0);
            for j in 0..n {
                av += mode.eigenvector[j] * a[(i, j)];
            }
            let res = (av - mode.eigenvalue * mode.eigenvector[i]).norm();
            assert!(res < 1e-9 * 2e3, "residual {res} in row {i} of {mode:?}");
        }
        // Normalised: largest entry exactly 1.
        let largest = mode.eigenvector.iter().map(|v| v.norm()).fold(0.0, f64::max);
        assert_eq!(largest, 1.0);
        assert_eq!(mode.eigenvector[mode.dominant_state()], c64::new(1.0, 0.0));
    }
    // Damped frequency of the 7 Hz, ζ = 0.3 mode: 7·√(1 − 0.09) Hz.
    assert!((modes[3].damped_frequency_hz - 7.0 * 0.91_f64.sqrt()).abs() < 1e-8);
    assert!(modes[3].eigenvalue.im > 0.0);
    assert_eq!(modes[0].damped_frequency_hz, 0.0);
}

#[test]
fn dominant_state_points_at_the_oscillating_dof() {
    // Decoupled (no mixing): the mode of oscillator k lives in states 2k, 2k+1 only; with
    // ω > 1 rad/s the velocity entry (|λ|·|x|) is the largest.
    let n = 4;
    let mut a = Mat::<f64>::zeros(n, n);
    for (k, omega) in [(0_usize, 3.0_f64), (1, 20.0)] {
        a[(2 * k, 2 * k + 1)] = 1.0;
        a[(2 * k + 1, 2 * k)] = -omega * omega;
        a[(2 * k + 1, 2 * k + 1)] = -0.1 * omega;
    }
    let modes = modes_of(a.as_ref()).expect("evd");
    assert_eq!(modes.len(), 2);
    assert_eq!(modes[0].dominant_state(), 1);
    assert_eq!(modes[1].dominant_state(), 3);
    // The other oscillator's entries are zero to round-off.
    assert!(modes[0].eigenvector[2].norm() < 1e-12 && modes[0].eigenvector[3].norm() < 1e-12);
}

#[test]
fn rigid_body_and_unstable_real_modes_are_reported_sensibly() {
    // A free mass (ẍ = 0: double eigenvalue 0) and an inverted pendulum ẍ = 4x (λ = ±2).
    let mut a = Mat::<f64>::zeros(4, 4);
    a[(0, 1)] = 1.0;
    a[(2, 3)] = 1.0;
    a[(3, 2)] = 4.0;
    let modes = modes_of(a.as_ref()).expect("evd");
    assert_eq!(modes.len(), 4);
    assert!(modes.iter().all(|m| m.kind == ModeKind::Real));
    // Two zero modes: frequency 0, damping ratio 0 by convention.
    for m in &modes[..2] {
        assert_eq!(m.natural_frequency_hz, 0.0);
        assert_eq!(m.damping_ratio, 0.0);
    }
    // λ = −2 (decaying, ζ = 1) then λ = +2 (growing, ζ = −1), same frequency, ordered by Re λ.
    assert!((modes[2].eigenvalue.re + 2.0).abs() < 1e-12 && modes[2].damping_ratio == 1.0);
    assert!((modes[3].eigenvalue.re - 2.0).abs() < 1e-12 && modes[3].damping_ratio == -1.0);
    assert!((modes[3].natural_frequency_hz - 2.0 / (2.0 * PI)).abs() < 1e-12);
}

#[test]
fn modes_from_a_finite_difference_jacobian_of_a_two_mass_chain() {
    // Wall–k–m–k–m–k–wall, m = 2 kg, k = 800 N/m: ω₁ = √(k/m) = 20, ω₂ = √(3k/m) = √1200 rad/s.
    struct Chain;
    impl OdeSystem for Chain {
        fn n_states(&self) -> usize {
            4
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) {
            let (k, m) = (800.0, 2.0);
            dydt[0] = y[2];
            dydt[1] = y[3];
            dydt[2] = (-2.0 * k * y[0] + k * y[1]) / m;
            dydt[3] = (k * y[0] - 2.0 * k * y[1]) / m;
        }
    }
    let jac = jacobian_fd(&mut Chain, 0.0, &[0.0; 4]).expect("fd");
    let modes = modes_of(jac.as_ref()).expect("evd");
    assert_eq!(modes.len(), 2);
    // Central differences of a linear function are exact up to round-off ε·|f|/δ ≈ 1e-12
    // relative; eigenvalues inherit that: bound 1e-9 relative.
    let f1 = 20.0 / (2.0 * PI);
    let f2 = 1200.0_f64.sqrt() / (2.0 * PI);
    assert!((modes[0].natural_frequency_hz - f1).abs() < 1e-9 * f1, "{:?}", modes[0]);
    assert!((modes[1].natural_frequency_hz - f2).abs() < 1e-9 * f2, "{:?}", modes[1]);
    for m in &modes {
        assert_eq!(m.kind, ModeKind::Oscillatory);
        assert!(m.damping_ratio.abs() < 1e-9);
    }
    // In-phase mode: both positions equal; out-of-phase: opposite.
    let v = &modes[0].eigenvector;
    assert!((v[0] - v[1]).norm() < 1e-9 * v[0].norm());
    let v = &modes[1].eigenvector;
    assert!((v[0] + v[1]).norm() < 1e-9 * v[0].norm());
}

#[test]
fn modes_of_rejects_bad_matrices() {
    let a = Mat::<f64>::zeros(2, 3);
    assert_eq!(modes_of(a.as_ref()), Err(DynamicsError::NonSquareMatrix { n_rows: 2, n_cols: 3 }));
    let mut a = Mat::<f64>::zeros(2, 2);
    a[(1, 0)] = f64::NAN;
    assert_eq!(modes_of(a.as_ref()), Err(DynamicsError::NonFiniteMatrix { row: 1, col: 0 }));
    assert_eq!(modes_of(Mat::<f64>::zeros(0, 0).as_ref()), Ok(Vec::new()));
}
