//! Unit tests of the building blocks: bounds, variates, streams, test functions, configuration.

use std::f64::consts::PI;

use rand_xoshiro::{Xoshiro256PlusPlus, rand_core::SeedableRng};

use crate::{
    AnnealError, Bounds, FinalTemperature, InitialTemperature, MssaConfig, Preset, StepConfig,
    StepDistribution, TestFunction,
    efficient::{FastMath, Visiting, accept_uphill, fold, ln_gamma, temperature},
    rng::{chain_stream, index, standard_cauchy, standard_normal, uniform01},
};

#[test]
fn bounds_reject_bad_input_with_the_offending_dimension() {
    assert_eq!(
        Bounds::new(vec![0.0, 0.0], vec![1.0]),
        Err(AnnealError::BoundsLengthMismatch { lower_len: 2, upper_len: 1 })
    );
    assert_eq!(Bounds::new(vec![], vec![]), Err(AnnealError::EmptyBounds));
    let cases = [(1.0, 1.0), (2.0, 1.0), (f64::NAN, 1.0), (0.0, f64::INFINITY), (-1e308, 1e308)];
    for (lower, upper) in cases {
        let err = Bounds::new(vec![0.0, lower], vec![1.0, upper]).expect_err("bad bound accepted");
        assert!(
            matches!(err, AnnealError::InvalidBound { index: 1, .. }),
            "[{lower}, {upper}] gave {err:?}"
        );
    }
    assert!(Bounds::cube(3, -5.0, 5.0).is_ok());
}

#[test]
fn reflection_mirrors_at_the_faces_and_folds_large_steps() {
    let bounds = Bounds::new(vec![-1.0], vec![3.0]).expect("valid box");
    // (input, expected): inside unchanged; one mirror at each face; two folds; period 8.
    let cases = [
        (0.5, 0.5),
        (-1.0, -1.0),
        (3.0, 3.0),
        (-1.5, -0.5),
        (3.25, 2.75),
        (7.5, -0.5), // 4.5 above the upper face: mirrored to −1.5, then at the lower face
        (-9.0, -1.0), // exactly one period below the lower face
        (11.0, 3.0), // 12 above lower = 1.5 periods: the upper face
        (-1.0 - 8.0 * 1e6 - 0.5, -0.5),
    ];
    for (input, expected) in cases {
        let got = bounds.reflect(0, input);
        // Inputs and outputs are exact binary fractions; only the 8e6 case rounds (1 ulp of
        // 8e6 ≈ 1.9e-9), hence the 1e-8 tolerance.
        assert!((got - expected).abs() < 1e-8, "reflect({input}) = {got}, expected {expected}");
    }
    for input in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e308, -1e308] {
        let got = bounds.reflect(0, input);
        assert!((-1.0..=3.0).contains(&got), "reflect({input}) = {got} left the box");
    }
    assert_eq!(bounds.reflect(0, f64::NAN), 1.0, "non-finite input maps to the centre");
}

#[test]
fn chain_streams_are_jumps_of_the_seed() {
    let mut jumped = Xoshiro256PlusPlus::seed_from_u64(42);
    jumped.jump();
    assert_eq!(chain_stream(42, 1), jumped, "stream 1 is one jump() of the seed");
    jumped.jump();
    assert_eq!(chain_stream(42, 2), jumped, "stream 2 is two jump()s");
    // Far streams use jump_ce(s, 128) = s jumps; both paths agree at the threshold.
    let mut walked = Xoshiro256PlusPlus::seed_from_u64(42);
    for _ in 0..300 {
        walked.jump();
    }
    assert_eq!(chain_stream(42, 300), walked, "jump_ce(300, 128) = 300 jump()s");
    let streams = crate::rng::chain_streams(42, 299, 3);
    assert_eq!(streams[1], walked);
    assert_eq!(streams[0], chain_stream(42, 299));
    assert_eq!(chain_stream(42, 0), Xoshiro256PlusPlus::seed_from_u64(42));
    assert_ne!(chain_stream(42, 0), chain_stream(43, 0));
}

#[test]
fn variates_have_their_textbook_moments() {
    const N: usize = 200_000;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let (mut sum, mut sum_sq) = (0.0, 0.0);
    for _ in 0..N {
        let z = standard_normal(&mut rng);
        sum += z;
        sum_sq += z * z;
    }
    let mean = sum / N as f64;
    let var = sum_sq / N as f64 - mean * mean;
    // Standard errors: mean 1/√N ≈ 2.2e-3, variance √(2/N) ≈ 3.2e-3; bounds are 5 of them.
    assert!(mean.abs() < 0.011, "normal mean {mean}");
    assert!((var - 1.0).abs() < 0.016, "normal variance {var}");

    // Cauchy: P(|z| < 1) = ½ and P(|z| < tan(0.4π)) = 0.8 exactly (CDF ½ + atan(z)/π);
    // binomial standard errors ≤ 1.1e-3, bounds are 5 of them.
    let (mut inside_1, mut inside_08) = (0usize, 0usize);
    let limit = (0.4 * PI).tan();
    for _ in 0..N {
        let z = standard_cauchy(&mut rng);
        assert!(z.is_finite());
        inside_1 += usize::from(z.abs() < 1.0);
        inside_08 += usize::from(z.abs() < limit);
    }
    assert!((inside_1 as f64 / N as f64 - 0.5).abs() < 0.0056);
    assert!((inside_08 as f64 / N as f64 - 0.8).abs() < 0.0045);

    let mut counts = [0usize; 7];
    for _ in 0..70_000 {
        let u = uniform01(&mut rng);
        assert!((0.0..1.0).contains(&u));
        counts[index(&mut rng, 7)] += 1;
    }
    // Each count is binomial(70000, 1/7): mean 10000, s.d. ≈ 93; 5 s.d. allowed.
    for c in counts {
        assert!((c as i64 - 10_000).abs() < 465, "index counts {counts:?}");
    }
}

#[test]
fn test_functions_match_hand_values_and_minima() {
    // Hand values: Rastrigin(1, …) = 1 per coordinate; Ackley(1, 1) = 20 − 20e^(−0.2);
    // Rosenbrock(0, 0) = 1; Schwefel(0) = 418.9829·D.
    assert!((TestFunction::Rastrigin.evaluate(&[1.0; 4]) - 4.0).abs() < 1e-12);
    let ackley_11 = 20.0 - 20.0 * (-0.2f64).exp();
    assert!((TestFunction::Ackley.evaluate(&[1.0, 1.0]) - ackley_11).abs() < 1e-12);
    assert_eq!(TestFunction::Rosenbrock.evaluate(&[0.0, 0.0]), 1.0);
    assert!((TestFunction::Schwefel.evaluate(&[0.0; 3]) - 3.0 * 418.9829).abs() < 1e-9);
    for function in [TestFunction::Rastrigin, TestFunction::Rosenbrock] {
        assert_eq!(function.evaluate(&function.minimiser(7)), 0.0, "{function}");
    }
    // docs/method.md §10.4: Ackley at 0 computes to 4.4e-16; Schwefel leaves 1.27e-5 per dimension.
    assert!(TestFunction::Ackley.evaluate(&[0.0; 7]).abs() < 1e-15);
    let schwefel = TestFunction::Schwefel.minimum(10);
    assert!((schwefel / 10.0 - 1.27e-5).abs() < 0.01e-5, "schwefel residual {schwefel}");
    for function in TestFunction::ALL {
        let dim = function.fixed_dim().unwrap_or(6);
        let bounds = function.bounds(dim).expect("standard box");
        assert!(bounds.contains(&function.minimiser(dim)), "{function} minimiser outside box");
        assert_eq!(function.name().parse::<TestFunction>(), Ok(function));
    }
    assert!(matches!("sphere".parse::<TestFunction>(), Err(AnnealError::UnknownName { .. })));
    assert!(matches!(
        TestFunction::Eq50.bounds(10),
        Err(AnnealError::FixedDimension { expected: 34, dim: 10, .. })
    ));
}

#[test]
fn eq50_minimum_is_attained_and_not_beaten() {
    let f = TestFunction::Eq50;
    let at_minimiser = f.evaluate(&f.minimiser(34));
    // The constant and the minimiser agree to rounding of a sum of 34 terms of size ≤ 625.
    assert!((at_minimiser - crate::EQ50_MINIMUM).abs() < 1e-10, "{at_minimiser}");
    // Independent check of the coupled group: a 2001 × 2001 grid of h(a, b) over [−5, 5]²
    // (spacing 5e-3) never exceeds the stated maximum 135.098…, and comes within the grid's
    // curvature bound (|∇²h| ≲ 140, so ≤ ½·140·(2.5e-3)²·2 ≈ 1e-3) of it.
    let h = |a: f64, b: f64| {
        5.0 * b.sin().abs()
            + 5.0 * a.cos().abs()
            + 5.0 * (a + b).cos().abs()
            + 125.0 * (a + b).sin().abs()
    };
    let h_max = -714.0 - crate::EQ50_MINIMUM;
    let mut grid_max = f64::NEG_INFINITY;
    for i in 0..=2000 {
        for k in 0..=2000 {
            let (a, b) = (-5.0 + 5e-3 * i as f64, -5.0 + 5e-3 * k as f64);
            grid_max = grid_max.max(h(a, b));
        }
    }
    assert!(grid_max <= h_max + 1e-12, "grid {grid_max} beats the stated maximum {h_max}");
    assert!(h_max - grid_max < 1e-3, "grid {grid_max} far below the stated maximum {h_max}");
    // Random points of the box never go below the minimum.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let bounds = f.bounds(34).expect("box");
    let mut x = vec![0.0; 34];
    for _ in 0..20_000 {
        for (j, v) in x.iter_mut().enumerate() {
            *v = bounds.from_unit(j, uniform01(&mut rng));
        }
        assert!(f.evaluate(&x) >= crate::EQ50_MINIMUM);
    }
}

#[test]
fn step_scale_shrinks_as_documented() {
    let step = StepConfig {
        distribution: StepDistribution::Cauchy,
        boundary: crate::Boundary::Reflect,
        neighbourhood: crate::Neighbourhood::OneCoordinate,
        initial_scale: 0.1,
        exponent: 0.5,
        min_scale: 1e-4,
    };
    assert_eq!(step.scale(50.0, 50.0), 0.1);
    assert!((step.scale(0.5, 50.0) - 0.01).abs() < 1e-15, "√(1/100) of the initial scale");
    assert_eq!(step.scale(1e-9, 50.0), 1e-4, "floored at min_scale");
}

#[test]
fn config_validation_names_the_field() {
    let base = MssaConfig::default_preset(4, 0);
    assert_eq!(base.validate(4), Ok(()));
    assert_eq!(MssaConfig::preset(Preset::Paper, 4, 0).validate(4), Ok(()));
    type Edit = fn(&mut MssaConfig);
    let cases: [(&str, Edit); 10] = [
        ("n_starts", |c| c.n_starts = 0),
        ("trials_per_level", |c| c.trials_per_level = 0),
        ("cooling_factor", |c| c.cooling_factor = 1.0),
        ("initial_temperature", |c| c.initial_temperature = InitialTemperature::Fixed(-1.0)),
        ("acceptance_ratio", |c| {
            c.initial_temperature =
                InitialTemperature::FromAcceptance { acceptance_ratio: 1.0, trials_per_chain: 5 }
        }),
        ("final_temperature", |c| c.final_temperature = FinalTemperature::RelativeToInitial(2.0)),
        ("step.initial_scale", |c| c.step.initial_scale = 0.0),
        ("step.exponent", |c| c.step.exponent = f64::NAN),
        ("checkpoint_every_batches", |c| c.checkpoint_every_batches = Some(0)),
        ("target_value", |c| c.target_value = Some(f64::NAN)),
    ];
    for (field, edit) in cases {
        let mut config = base.clone();
        edit(&mut config);
        match config.validate(4) {
            Err(AnnealError::InvalidParameter { field: got, .. }) => assert_eq!(got, field),
            other => panic!("{field}: expected InvalidParameter, got {other:?}"),
        }
    }
    let mut config = base.clone();
    config.max_evaluations = Some(3);
    assert_eq!(config.validate(4), Err(AnnealError::BudgetTooSmall { budget: 3, needed: 5 }));
    let mut config = base;
    config.starts = crate::StartDesign::Sobol;
    assert!(matches!(config.validate(2000), Err(AnnealError::TooManyDimensionsForSobol { .. })));
    assert!("fast".parse::<Preset>().is_err());
}

#[test]
fn errors_are_send_and_sync() {
    fn check<T: Send + Sync + std::error::Error>() {}
    check::<AnnealError>();
}

#[test]
fn start_designs_fill_the_box_as_documented() {
    use crate::{StartDesign, starts::draw_starts};
    let bounds = Bounds::new(vec![-1.0, 0.0, 10.0], vec![1.0, 5.0, 11.0]).expect("box");
    let n = 8;
    let mut rngs: Vec<Xoshiro256PlusPlus> = crate::rng::chain_streams(5, 0, n);
    let draw = |design, rngs: &mut Vec<Xoshiro256PlusPlus>| {
        let mut refs: Vec<&mut Xoshiro256PlusPlus> = rngs.iter_mut().collect();
        let mut out = vec![0.0; n * 3];
        draw_starts(design, &bounds, 5, &mut refs, &mut out).expect("design");
        out
    };
    for design in [StartDesign::Uniform, StartDesign::LatinHypercube, StartDesign::Sobol] {
        let points = draw(design, &mut rngs);
        assert!(points.chunks_exact(3).all(|x| bounds.contains(x)), "{design:?}");
    }
    // Latin hypercube: in every dimension each of the n strata holds exactly one start.
    let lhs = draw(StartDesign::LatinHypercube, &mut rngs);
    for j in 0..3 {
        let mut strata: Vec<usize> = (0..n)
            .map(|i| ((lhs[i * 3 + j] - bounds.lower()[j]) / bounds.width(j) * n as f64) as usize)
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..n).collect::<Vec<_>>(), "dimension {j}");
    }
    // Sobol with a Cranley–Patterson shift: the first 2³ Sobol points project on every axis to
    // exactly {0, 1/8, …, 7/8}; shifted mod 1 they stay a grid of spacing 1/8, so each half of
    // every axis holds exactly 4.
    let sobol = draw(StartDesign::Sobol, &mut rngs);
    for j in 0..3 {
        let upper_half = (0..n)
            .filter(|&i| (sobol[i * 3 + j] - bounds.lower()[j]) / bounds.width(j) >= 0.5)
            .count();
        assert_eq!(upper_half, n / 2, "dimension {j}");
    }
}

#[test]
fn fast_ln_and_exp_match_the_library_to_1e_11() {
    let math = FastMath::new();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    for _ in 0..100_000 {
        // x from 1e-300 to 1e300, log-uniform.
        let x = 10f64.powf(600.0 * uniform01(&mut rng) - 300.0);
        let (fast, exact) = (math.ln(x), x.ln());
        assert!((fast - exact).abs() <= 1e-11 * exact.abs().max(1.0), "ln {x}: {fast} {exact}");
        let y = 1400.0 * uniform01(&mut rng) - 700.0;
        let (fast, exact) = (math.exp(y), y.exp());
        assert!((fast - exact).abs() <= 1e-11 * exact, "exp {y}: {fast} {exact}");
    }
    assert!(math.ln(1.0).abs() < 1e-11);
    assert_eq!(math.exp(710.0), f64::INFINITY);
    assert_eq!(math.exp(-710.0), 0.0);
    assert!(math.exp(f64::NAN).is_nan());
}

#[test]
fn ln_gamma_matches_known_values() {
    // Γ(½) = √π, Γ(1) = Γ(2) = 1, Γ(5) = 24, Γ(0.1) = 9.513 507 698 668 732 (DLMF 5.4).
    let cases = [(0.5, PI.sqrt().ln()), (1.0, 0.0), (2.0, 0.0), (5.0, 24f64.ln())];
    for (x, expected) in cases {
        assert!((ln_gamma(x) - expected).abs() < 1e-13, "ln Γ({x}) = {}", ln_gamma(x));
    }
    assert!((ln_gamma(0.1) - 9.513_507_698_668_732f64.ln()).abs() < 1e-12);
}

#[test]
fn the_visiting_schedule_and_draws_are_scipys() {
    let config = crate::EfficientConfig::default_preset(3, 0);
    // T(0) = T₀; scipy restarts below 2·10⁻⁵·T₀, first reached at iteration 1246.
    assert!((temperature(&config, 0) - 5230.0).abs() < 1e-9);
    let restart = 2e-5 * 5230.0;
    assert!(temperature(&config, 1245) >= restart && temperature(&config, 1246) < restart);
    // σ(T) of scipy's VisitingDistribution at q_v = 2.62 (hand-evaluated from its formulas):
    // 3.1476·10¹⁰ at T = 5230, 5.1576 at T = 1, 1.2047·10⁻² at T = 0.1.
    let visiting = Visiting::new(2.62);
    for (t, sigma) in [(5230.0, 3.147_597_586e10), (1.0, 5.157_609_337), (0.1, 1.204_673_886e-2)] {
        assert!((visiting.sigma(t) / sigma - 1.0).abs() < 1e-8, "σ({t}) = {}", visiting.sigma(t));
    }
    // The draw x/|y|^a, a = (q_v − 1)/(3 − q_v), against the same law drawn with the library's
    // ln and Box–Muller: the fraction of fast draws below each quartile of the reference is
    // that quartile's level. n = 200 000 per sample: a fraction's standard error is at most
    // √(2·¼·¾/n) ≈ 0.14 % for the difference of two samples, so 0.6 % is four of them — yet
    // a wrong exponent or scale moves the fractions by whole per cents.
    let a: f64 = 1.62 / 0.38;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
    let n = 200_000;
    let fast: Vec<f64> = (0..n).map(|_| visiting.draw(&mut rng, 1.0).abs()).collect();
    let mut reference: Vec<f64> = (0..n)
        .map(|_| (standard_normal(&mut rng) / standard_normal(&mut rng).abs().powf(a)).abs())
        .collect();
    reference.sort_by(f64::total_cmp);
    for level in [0.25, 0.5, 0.75] {
        let quartile = reference[(level * n as f64) as usize];
        let below = fast.iter().filter(|&&z| z <= quartile).count() as f64 / n as f64;
        assert!((below - level).abs() < 0.006, "{level}: {below} below {quartile}");
    }
    let positive = (0..n).filter(|_| visiting.draw(&mut rng, 1.0) > 0.0).count();
    assert!((positive as f64 / n as f64 - 0.5).abs() < 0.005, "symmetric: {positive}");
}

#[test]
fn fold_agrees_with_reflection_and_stays_inside() {
    let bounds = Bounds::new(vec![-1.0, 2.0], vec![3.0, 2.5]).expect("box");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    for _ in 0..10_000 {
        for j in 0..2 {
            let value = (uniform01(&mut rng) - 0.5) * 10f64.powf(12.0 * uniform01(&mut rng));
            let (folded, reflected) = (fold(&bounds, j, value), bounds.reflect(j, value));
            assert!(bounds.lower()[j] <= folded && folded <= bounds.upper()[j]);
            // Same mirror image up to the rounding of |value| / period.
            let tolerance = 1e-12 * value.abs().max(1.0);
            assert!((folded - reflected).abs() <= tolerance, "{value}: {folded} {reflected}");
        }
    }
    assert_eq!(fold(&bounds, 0, f64::INFINITY), 1.0);
}

/// The uphill test uⁿ ≤ base (n = 1 − q_a whole) decides like u ≤ base^(1/n) in exact
/// arithmetic: against libm's `powf` it may disagree only where u and base^(1/n) agree to
/// rounding (10⁻¹² relative covers the few ulps of uⁿ and of `powf`); a non-whole 1 − q_a takes
/// the logarithm and exponential path, within the fast functions' 10⁻¹¹.
#[test]
fn uphill_acceptance_matches_the_generalised_metropolis_probability() {
    let math = FastMath::new();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    for q_a in [-5.0, -1.0, 0.0, -63.0, -2.5, 0.5] {
        let exponent = 1.0 / (1.0 - q_a);
        let (mut accepted, mut n) = (0_u32, 0_u32);
        for _ in 0..20_000 {
            let u = uniform01(&mut rng);
            let base = uniform01(&mut rng).max(f64::MIN_POSITIVE);
            let threshold = base.powf(exponent);
            let decided = accept_uphill(u, base, q_a, &math);
            if (u - threshold).abs() > 1e-11 * threshold {
                assert_eq!(decided, u <= threshold, "q_a {q_a}, u {u}, base {base}");
            }
            accepted += u32::from(decided);
            n += 1;
        }
        // The acceptance rate is E[base^(1/n)] = 1/(1 + 1/n) for base uniform on (0, 1);
        // 20 000 draws: standard error below 0.004.
        let rate = f64::from(accepted) / f64::from(n);
        let expected = 1.0 / (1.0 + exponent);
        assert!((rate - expected).abs() < 0.015, "q_a {q_a}: rate {rate}, expected {expected}");
    }
    // u = 0 always accepts; base = 1 accepts every u < 1.
    assert!(accept_uphill(0.0, f64::MIN_POSITIVE, -5.0, &math));
    assert!(accept_uphill(0.999_999, 1.0, -5.0, &math));
}
