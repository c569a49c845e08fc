//! Every point any optimiser evaluates lies inside the box, whatever the box and step rule.

use std::sync::atomic::{AtomicU64, Ordering};

use monorail_anneal::{
    Bounds, FinalTemperature, GaConfig, Neighbourhood, NoopObserver, Parallelism, Problem,
    StartDesign, StepDistribution, Survival, minimise, minimise_ga,
};
use proptest::prelude::*;

/// Sphere around the box centre that counts evaluations outside the box.
struct Watchdog {
    bounds: Bounds,
    outside: AtomicU64,
    evaluated: AtomicU64,
}

impl Problem for Watchdog {
    type Error = std::convert::Infallible;

    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn evaluate(&self, x: &[f64]) -> Result<f64, Self::Error> {
        self.evaluated.fetch_add(1, Ordering::Relaxed);
        if !self.bounds.contains(x) {
            self.outside.fetch_add(1, Ordering::Relaxed);
        }
        let (lo, hi) = (self.bounds.lower(), self.bounds.upper());
        Ok(x.iter()
            .enumerate()
            .map(|(j, v)| ((v - 0.5 * (lo[j] + hi[j])) / (hi[j] - lo[j])).powi(2))
            .sum())
    }
}

fn boxes() -> impl Strategy<Value = Bounds> {
    (1usize..6)
        .prop_flat_map(|dim| {
            (
                proptest::collection::vec(-1e6f64..1e6, dim),
                proptest::collection::vec(-6.0f64..6.0, dim),
            )
        })
        .prop_map(|(lower, log_width)| {
            let upper = lower.iter().zip(&log_width).map(|(lo, lw)| lo + 10f64.powf(*lw)).collect();
            Bounds::new(lower, upper).expect("positive widths")
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn mssa_evaluates_only_points_inside_the_box(
        bounds in boxes(),
        initial_scale in 1e-3f64..50.0,
        exponent in 0.0f64..2.0,
        cauchy in any::<bool>(),
        all_coordinates in any::<bool>(),
        design in 0usize..3,
        seed in any::<u64>(),
    ) {
        let problem = Watchdog { bounds, outside: AtomicU64::new(0), evaluated: AtomicU64::new(0) };
        let mut config = crate::short_config(problem.bounds.dim(), seed);
        config.n_starts = 3;
        config.final_temperature = FinalTemperature::RelativeToInitial(1e-3);
        config.step.initial_scale = initial_scale;
        config.step.exponent = exponent;
        config.step.distribution =
            if cauchy { StepDistribution::Cauchy } else { StepDistribution::Gaussian };
        config.step.neighbourhood =
            if all_coordinates { Neighbourhood::AllCoordinates } else { Neighbourhood::OneCoordinate };
        config.starts = [StartDesign::Uniform, StartDesign::LatinHypercube, StartDesign::Sobol][design];
        let report = minimise(&problem, &config, &mut NoopObserver).expect("valid run");
        prop_assert_eq!(problem.outside.load(Ordering::Relaxed), 0);
        prop_assert_eq!(problem.evaluated.load(Ordering::Relaxed), report.stats.n_evaluations);
        prop_assert!(problem.bounds.contains(&report.best_x));
        for level in &report.history {
            for chain in &level.chains {
                prop_assert!(problem.bounds.contains(&chain.current_x));
            }
        }
    }

    #[test]
    fn ga_evaluates_only_points_inside_the_box(
        bounds in boxes(),
        seed in any::<u64>(),
        elitist in any::<bool>(),
    ) {
        let problem = Watchdog { bounds, outside: AtomicU64::new(0), evaluated: AtomicU64::new(0) };
        let mut config = GaConfig::standard(seed);
        // Odd offspring counts (21, or 21 − 2 = 19) exercise the single-child path.
        config.population_size = 21;
        if elitist {
            config.survival = Survival::Elitist { n_elite: 2 };
        }
        config.max_generations = Some(15);
        config.parallelism = Parallelism::Sequential;
        let report = minimise_ga(&problem, &config, &mut NoopObserver).expect("valid run");
        prop_assert_eq!(problem.outside.load(Ordering::Relaxed), 0);
        let per_generation = if elitist { 19 } else { 21 };
        prop_assert_eq!(report.stats.n_evaluations, 21 + 15 * per_generation);
        prop_assert!(problem.bounds.contains(&report.best_x));
    }
}
