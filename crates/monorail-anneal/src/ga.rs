//! A real-coded genetic algorithm, the baseline of the paper's SA-versus-GA comparison (Fig. 10).
//!
//! Survival is elitist, in one of two forms ([`Survival`]): (μ + λ), where the best N of parents
//! and offspring survive (pymoo's GA, the default), or generational, where the `n_elite` best
//! parents survive unchanged and offspring fill the other places. Parents are chosen by
//! tournament; offspring come
//! from simulated binary crossover (SBX, Deb & Agrawal 1995) and polynomial mutation (Deb &
//! Goyal 1996), both in the bounded forms of Deb's NSGA-II reference code, so every child lies in
//! the box. Each generation's offspring form one batch, evaluated like an MSSA trial. Invalid
//! points get fitness +∞: they lose every tournament against a valid point and are never the best.

use std::ops::ControlFlow;

use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::{
    bounds::Bounds,
    config::Stagnation,
    error::AnnealError,
    observer::{InvalidPoint, NewBest, Observer},
    problem::{Evaluator, Failure, Parallelism, Problem},
    report::{EvaluationStats, StopReason},
    rng::{design_stream, index, uniform01},
};

/// How the next generation is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Survival {
    /// (μ + λ): breed N offspring, keep the best N of parents ∪ offspring (ties: parents first).
    MuPlusLambda,
    /// Generational: the `n_elite` best parents survive (n_elite < N), N − n_elite offspring
    /// fill the rest.
    Elitist {
        /// Parents copied unchanged into the next generation.
        n_elite: usize,
    },
}

/// Run options of [`minimise_ga`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaConfig {
    /// Population size N (≥ 2).
    pub population_size: usize,
    /// How the next generation is formed.
    pub survival: Survival,
    /// Individuals per tournament (≥ 1; 2 is binary tournament).
    pub tournament_size: usize,
    /// Probability that a pair of parents is crossed (else the children are copies), in [0, 1].
    pub crossover_probability: f64,
    /// SBX distribution index η_c (≥ 0; larger keeps children closer to their parents).
    pub crossover_eta: f64,
    /// Per-gene mutation probability in [0, 1]; `None` means 1/D.
    pub mutation_probability: Option<f64>,
    /// Polynomial-mutation distribution index η_m (≥ 0).
    pub mutation_eta: f64,
    /// Stop after this many generations (generation 0 is the random population).
    pub max_generations: Option<u64>,
    /// Evaluation budget; a generation that would exceed it is not started.
    pub max_evaluations: Option<u64>,
    /// Stop when the best has not improved for `levels` generations.
    pub stagnation: Option<Stagnation>,
    /// Stop as soon as the best is ≤ this value.
    pub target_value: Option<f64>,
    /// Seed of the GA's single random stream.
    pub seed: u64,
    /// How each generation's batch is evaluated.
    pub parallelism: Parallelism,
}

impl GaConfig {
    /// pymoo's GA defaults: N = 100, (μ + λ) survival, binary tournament, SBX with η_c = 15 and
    /// probability 0.9, polynomial mutation with η_m = 20 and probability 1/D; at most 1000
    /// generations. (pymoo also removes duplicate offspring; this GA does not.)
    pub fn standard(seed: u64) -> Self {
        Self {
            population_size: 100,
            survival: Survival::MuPlusLambda,
            tournament_size: 2,
            crossover_probability: 0.9,
            crossover_eta: 15.0,
            mutation_probability: None,
            mutation_eta: 20.0,
            max_generations: Some(1000),
            max_evaluations: None,
            stagnation: None,
            target_value: None,
            seed,
            parallelism: Parallelism::CurrentPool,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), AnnealError> {
        let bad = |field, value: f64, expected| {
            Err(AnnealError::InvalidParameter { field, value, expected })
        };
        if self.population_size < 2 {
            return bad("population_size", self.population_size as f64, "at least 2");
        }
        if let Survival::Elitist { n_elite } = self.survival
            && n_elite >= self.population_size
        {
            return bad("survival.n_elite", n_elite as f64, "smaller than population_size");
        }
        if self.tournament_size == 0 {
            return bad("tournament_size", 0.0, "at least 1");
        }
        if !(0.0..=1.0).contains(&self.crossover_probability) {
            return bad("crossover_probability", self.crossover_probability, "in [0, 1]");
        }
        if !(self.crossover_eta.is_finite() && self.crossover_eta >= 0.0) {
            return bad("crossover_eta", self.crossover_eta, "non-negative and finite");
        }
        if let Some(p) = self.mutation_probability
            && !(0.0..=1.0).contains(&p)
        {
            return bad("mutation_probability", p, "in [0, 1]");
        }
        if !(self.mutation_eta.is_finite() && self.mutation_eta >= 0.0) {
            return bad("mutation_eta", self.mutation_eta, "non-negative and finite");
        }
        if self.max_generations.is_none()
            && self.max_evaluations.is_none()
            && self.stagnation.is_none()
        {
            return bad("max_generations", f64::INFINITY, "set (or a budget or stagnation)");
        }
        if let Some(st) = &self.stagnation
            && st.levels == 0
        {
            return bad("stagnation.levels", 0.0, "at least 1");
        }
        if let Some(budget) = self.max_evaluations {
            let needed = self.population_size as u64;
            if budget < needed {
                return Err(AnnealError::BudgetTooSmall { budget, needed });
            }
        }
        Ok(())
    }
}

/// One GA generation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenerationRecord {
    /// Generation index (0 = the random initial population).
    pub generation_idx: u64,
    /// Evaluations spent by the end of the generation (cumulative).
    pub n_evaluations: u64,
    /// Overall best value so far (+∞ while no valid point exists).
    #[serde(with = "crate::serde_float")]
    pub best_value: f64,
    /// Mean value over the valid members of the population (NaN if none).
    #[serde(with = "crate::serde_float")]
    pub mean_value: f64,
    /// Invalid evaluations in this generation.
    pub n_invalid: u64,
}

/// Result of a GA run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaReport {
    /// Best valid value found.
    pub best_value: f64,
    /// Its point.
    pub best_x: Vec<f64>,
    /// Why the run stopped.
    pub stop_reason: StopReason,
    /// Work counters.
    pub stats: EvaluationStats,
    /// One record per generation, generation 0 first.
    pub history: Vec<GenerationRecord>,
}

/// Minimises `problem` with the real-coded GA.
pub fn minimise_ga<P, O>(
    problem: &P,
    config: &GaConfig,
    observer: &mut O,
) -> Result<GaReport, AnnealError>
where
    P: Problem + ?Sized,
    O: Observer<P::Error> + ?Sized,
{
    config.validate()?;
    let bounds = problem.bounds().clone();
    let dim = bounds.dim();
    let n_pop = config.population_size;
    let n_offspring = match config.survival {
        Survival::MuPlusLambda => n_pop,
        Survival::Elitist { n_elite } => n_pop - n_elite,
    };
    let p_mutation = config.mutation_probability.unwrap_or(1.0 / dim as f64);
    let crossover_exponent = Exponent::new(config.crossover_eta + 1.0);
    let mutation_exponent = Exponent::new(config.mutation_eta + 1.0);
    let mut rng = design_stream(config.seed);
    let mut run = GaRun {
        stats: EvaluationStats::default(),
        best_value: f64::INFINITY,
        best_x: vec![0.0; dim],
        history: Vec::new(),
    };

    let mut population = vec![0.0; n_pop * dim];
    let mut values = vec![f64::INFINITY; n_pop];
    let mut results: Vec<Result<f64, P::Error>> = (0..n_pop).map(|_| Ok(f64::NAN)).collect();
    for row in population.chunks_exact_mut(dim) {
        for (j, x) in row.iter_mut().enumerate() {
            *x = bounds.from_unit(j, uniform01(&mut rng));
        }
    }
    let mut offspring = vec![0.0; n_offspring * dim];
    let mut next = vec![0.0; n_pop * dim];
    let mut next_values = vec![f64::INFINITY; n_pop];
    let mut offspring_values = vec![f64::INFINITY; n_offspring];
    // Candidates of survival: parents 0..N, then offspring N..N + n_offspring.
    let mut order: Vec<usize> = (0..n_pop + n_offspring).collect();

    let evaluator = Evaluator::new(config.parallelism)?;
    evaluator.evaluate(problem, &population, &mut results);
    let n_invalid = run.absorb(&population, &mut results, &mut values, dim, observer);
    let mut flow = run.record(0, &values, n_invalid, observer);
    let mut stagnation_reference = run.best_value;
    let mut generations_without_improvement = 0u32;
    let mut generation_idx = 0u64;

    let stop_reason = loop {
        if flow.is_break() {
            break StopReason::Observer;
        }
        if config.target_value.is_some_and(|target| run.best_value <= target) {
            break StopReason::TargetReached;
        }
        if let Some(st) = config.stagnation
            && generation_idx > 0
        {
            if st.is_improvement(stagnation_reference, run.best_value) {
                stagnation_reference = run.best_value;
                generations_without_improvement = 0;
            } else {
                generations_without_improvement += 1;
                if generations_without_improvement >= st.levels {
                    break StopReason::Stagnation;
                }
            }
        }
        if config.max_generations.is_some_and(|max| generation_idx >= max) {
            break StopReason::MaxGenerations;
        }
        if config
            .max_evaluations
            .is_some_and(|budget| run.stats.n_evaluations + n_offspring as u64 > budget)
        {
            break StopReason::EvaluationBudget;
        }
        generation_idx += 1;

        let mut child_idx = 0;
        while child_idx < n_offspring {
            let p1 = tournament(&values, config.tournament_size, &mut rng);
            let p2 = tournament(&values, config.tournament_size, &mut rng);
            let parent1 = &population[p1 * dim..(p1 + 1) * dim];
            let parent2 = &population[p2 * dim..(p2 + 1) * dim];
            let tail = &mut offspring[child_idx * dim..];
            if child_idx + 1 < n_offspring {
                let (c1, rest) = tail.split_at_mut(dim);
                let c2 = &mut rest[..dim];
                c1.copy_from_slice(parent1);
                c2.copy_from_slice(parent2);
                if uniform01(&mut rng) < config.crossover_probability {
                    sbx(&bounds, crossover_exponent, c1, c2, &mut rng);
                }
                mutate(&bounds, mutation_exponent, p_mutation, c1, &mut rng);
                mutate(&bounds, mutation_exponent, p_mutation, c2, &mut rng);
                child_idx += 2;
            } else {
                // Odd offspring count: the last pair yields its first child only.
                let c1 = &mut tail[..dim];
                c1.copy_from_slice(parent1);
                if uniform01(&mut rng) < config.crossover_probability {
                    sbx_first_only(&bounds, crossover_exponent, c1, parent2, &mut rng);
                }
                mutate(&bounds, mutation_exponent, p_mutation, c1, &mut rng);
                child_idx += 1;
            }
        }

        evaluator.evaluate(problem, &offspring, &mut results[..n_offspring]);
        let n_invalid = run.absorb(
            &offspring,
            &mut results[..n_offspring],
            &mut offspring_values,
            dim,
            observer,
        );
        // Rank the candidates: lowest value first, index breaks ties (parents before offspring).
        // Deterministic and allocation-free (unstable sort on a total order of distinct keys).
        let n_candidates = match config.survival {
            Survival::MuPlusLambda => n_pop + n_offspring,
            Survival::Elitist { .. } => n_pop,
        };
        let value_of = |idx: usize| {
            if idx < n_pop { values[idx] } else { offspring_values[idx - n_pop] }
        };
        let ranked = &mut order[..n_candidates];
        for (slot, idx) in ranked.iter_mut().enumerate() {
            *idx = slot;
        }
        ranked.sort_unstable_by(|&a, &b| value_of(a).total_cmp(&value_of(b)).then(a.cmp(&b)));
        let n_survivors = match config.survival {
            Survival::MuPlusLambda => n_pop,
            Survival::Elitist { n_elite } => n_elite,
        };
        for (slot, &idx) in ranked.iter().take(n_survivors).enumerate() {
            let row = if idx < n_pop {
                &population[idx * dim..(idx + 1) * dim]
            } else {
                &offspring[(idx - n_pop) * dim..(idx - n_pop + 1) * dim]
            };
            next[slot * dim..(slot + 1) * dim].copy_from_slice(row);
            next_values[slot] = value_of(idx);
        }
        if let Survival::Elitist { n_elite } = config.survival {
            next[n_elite * dim..].copy_from_slice(&offspring);
            next_values[n_elite..].copy_from_slice(&offspring_values);
        }
        std::mem::swap(&mut population, &mut next);
        std::mem::swap(&mut values, &mut next_values);
        flow = run.record(generation_idx, &values, n_invalid, observer);
    };

    if !run.best_value.is_finite() {
        return Err(AnnealError::NoValidEvaluation { n_evaluations: run.stats.n_evaluations });
    }
    Ok(GaReport {
        best_value: run.best_value,
        best_x: run.best_x,
        stop_reason,
        stats: run.stats,
        history: run.history,
    })
}

/// Counters and best of a GA run.
struct GaRun {
    stats: EvaluationStats,
    best_value: f64,
    best_x: Vec<f64>,
    history: Vec<GenerationRecord>,
}

impl GaRun {
    /// Moves a batch's results into `values` (+∞ for invalid), updating counters and the best.
    fn absorb<E, O: Observer<E> + ?Sized>(
        &mut self,
        points: &[f64],
        results: &mut [Result<f64, E>],
        values: &mut [f64],
        dim: usize,
        observer: &mut O,
    ) -> u64 {
        self.stats.n_evaluations += results.len() as u64;
        self.stats.n_batches += 1;
        let mut n_invalid = 0;
        for (idx, (slot, value_out)) in results.iter_mut().zip(values.iter_mut()).enumerate() {
            let x = &points[idx * dim..(idx + 1) * dim];
            let failure = match std::mem::replace(slot, Ok(f64::NAN)) {
                Ok(value) if value.is_finite() => {
                    *value_out = value;
                    if value < self.best_value {
                        self.best_value = value;
                        self.best_x.copy_from_slice(x);
                        observer.on_new_best(NewBest {
                            n_evaluations: self.stats.n_evaluations,
                            source_idx: idx,
                            value,
                            x,
                        });
                    }
                    continue;
                }
                Ok(value) => {
                    self.stats.n_non_finite += 1;
                    Failure::NonFinite(value)
                }
                Err(err) => {
                    self.stats.n_failed += 1;
                    Failure::Error(err)
                }
            };
            *value_out = f64::INFINITY;
            n_invalid += 1;
            observer.on_invalid(InvalidPoint {
                n_evaluations: self.stats.n_evaluations,
                source_idx: idx,
                x,
                failure,
            });
        }
        n_invalid
    }

    fn record<E, O: Observer<E> + ?Sized>(
        &mut self,
        generation_idx: u64,
        values: &[f64],
        n_invalid: u64,
        observer: &mut O,
    ) -> ControlFlow<()> {
        let (sum, count) =
            values.iter().filter(|v| v.is_finite()).fold((0.0, 0u64), |(s, c), &v| (s + v, c + 1));
        let record = GenerationRecord {
            generation_idx,
            n_evaluations: self.stats.n_evaluations,
            best_value: self.best_value,
            mean_value: if count > 0 { sum / count as f64 } else { f64::NAN },
            n_invalid,
        };
        let flow = observer.on_generation(&record);
        self.history.push(record);
        flow
    }
}

/// Tournament selection: the best of `size` individuals drawn with replacement (first on ties).
fn tournament(values: &[f64], size: usize, rng: &mut Xoshiro256PlusPlus) -> usize {
    let mut winner = index(rng, values.len());
    for _ in 1..size {
        let challenger = index(rng, values.len());
        if values[challenger] < values[winner] {
            winner = challenger;
        }
    }
    winner
}

/// The SBX spread factor βq for one child, bounded form (Deb's NSGA-II code).
fn sbx_beta_q(beta: f64, eta_plus_1: Exponent, u: f64) -> f64 {
    let alpha = 2.0 - 1.0 / eta_plus_1.pow(beta);
    let root = 1.0 / eta_plus_1.value;
    if u <= 1.0 / alpha { (u * alpha).powf(root) } else { (1.0 / (2.0 - u * alpha)).powf(root) }
}

/// An exponent η + 1 with a fast path: `powi` when it is a small integer (η = 15, 20, …),
/// which halves the cost of SBX and mutation, dominated by `powf`.
#[derive(Debug, Clone, Copy)]
struct Exponent {
    value: f64,
    integer: Option<i32>,
}

impl Exponent {
    fn new(value: f64) -> Self {
        let integer = (value.fract() == 0.0 && value.abs() <= 64.0).then_some(value as i32);
        Self { value, integer }
    }

    #[inline]
    fn pow(self, x: f64) -> f64 {
        match self.integer {
            Some(n) => x.powi(n),
            None => x.powf(self.value),
        }
    }
}

/// One gene of bounded SBX: the two children of parents `a ≠ b` in [lo, hi], smaller first.
fn sbx_gene(lo: f64, hi: f64, eta_plus_1: Exponent, a: f64, b: f64, u: f64) -> (f64, f64) {
    let (y1, y2) = if a < b { (a, b) } else { (b, a) };
    let beta_lo = 1.0 + 2.0 * (y1 - lo) / (y2 - y1);
    let child_lo = 0.5 * ((y1 + y2) - sbx_beta_q(beta_lo, eta_plus_1, u) * (y2 - y1));
    let beta_hi = 1.0 + 2.0 * (hi - y2) / (y2 - y1);
    let child_hi = 0.5 * ((y1 + y2) + sbx_beta_q(beta_hi, eta_plus_1, u) * (y2 - y1));
    (child_lo.clamp(lo, hi), child_hi.clamp(lo, hi))
}

/// Bounded simulated binary crossover, in place: each gene crosses with probability ½.
fn sbx(
    bounds: &Bounds,
    eta_plus_1: Exponent,
    c1: &mut [f64],
    c2: &mut [f64],
    rng: &mut Xoshiro256PlusPlus,
) {
    for j in 0..c1.len() {
        if uniform01(rng) > 0.5 || (c1[j] - c2[j]).abs() <= 1e-14 * bounds.width(j) {
            continue;
        }
        let (lo, hi) = (bounds.lower()[j], bounds.upper()[j]);
        let (child_lo, child_hi) = sbx_gene(lo, hi, eta_plus_1, c1[j], c2[j], uniform01(rng));
        if uniform01(rng) <= 0.5 {
            c1[j] = child_hi;
            c2[j] = child_lo;
        } else {
            c1[j] = child_lo;
            c2[j] = child_hi;
        }
    }
}

/// SBX keeping only the child that [`sbx`] would put in `c1` (for an odd offspring count).
fn sbx_first_only(
    bounds: &Bounds,
    eta_plus_1: Exponent,
    c1: &mut [f64],
    other: &[f64],
    rng: &mut Xoshiro256PlusPlus,
) {
    for j in 0..c1.len() {
        if uniform01(rng) > 0.5 || (c1[j] - other[j]).abs() <= 1e-14 * bounds.width(j) {
            continue;
        }
        let (lo, hi) = (bounds.lower()[j], bounds.upper()[j]);
        let (child_lo, child_hi) = sbx_gene(lo, hi, eta_plus_1, c1[j], other[j], uniform01(rng));
        c1[j] = if uniform01(rng) <= 0.5 { child_hi } else { child_lo };
    }
}

/// Bounded polynomial mutation, in place (Deb's NSGA-II code).
fn mutate(
    bounds: &Bounds,
    eta_plus_1: Exponent,
    probability: f64,
    child: &mut [f64],
    rng: &mut Xoshiro256PlusPlus,
) {
    let power = 1.0 / eta_plus_1.value;
    for j in 0..child.len() {
        if uniform01(rng) >= probability {
            continue;
        }
        let (lo, hi) = (bounds.lower()[j], bounds.upper()[j]);
        let width = hi - lo;
        let y = child[j];
        let delta1 = (y - lo) / width;
        let delta2 = (hi - y) / width;
        let u = uniform01(rng);
        let delta_q = if u < 0.5 {
            let xy = 1.0 - delta1;
            let val = 2.0 * u + (1.0 - 2.0 * u) * eta_plus_1.pow(xy);
            val.powf(power) - 1.0
        } else {
            let xy = 1.0 - delta2;
            let val = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * eta_plus_1.pow(xy);
            1.0 - val.powf(power)
        };
        child[j] = (y + delta_q * width).clamp(lo, hi);
    }
}
