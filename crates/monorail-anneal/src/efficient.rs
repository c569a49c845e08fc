//! The evaluation-efficient optimiser: generalised simulated annealing with a Tsallis visiting
//! distribution, restarts and a bounded coordinate local search, proposing wide batches.
//!
//! # The algorithm ([`minimise_efficient`])
//!
//! This is the dual-annealing scheme of Xiang et al. (1997, *Generalized simulated annealing
//! algorithm and its application to the Thomson model*, Phys. Lett. A 233, 216–220), itself
//! built on Tsallis & Stariolo (1996, *Generalized simulated annealing*, Physica A 233,
//! 395–406), in the form of scipy's `dual_annealing`, with its gradient-based local search
//! replaced by a bounded derivative-free one and its sequential Markov chain cut into batches:
//!
//! 1. **Start**: `batch_size` uniform points; the best valid one is the current point. A batch
//!    without a valid point is drawn again.
//! 2. **Iterations** i = 0, 1, …: the visiting temperature is
//!    T(i) = T₀·(2^(q_v−1) − 1)/((i + 2)^(q_v−1) − 1) (Tsallis & Stariolo's schedule).
//! 3. **Markov chain** of G + D proposals per iteration, evaluated `batch_size` at a time. The
//!    first G (`global_moves_per_chain`, default 1) move every coordinate, then one proposal per
//!    coordinate moves only that one. scipy uses G = D; measured on Rastrigin-30, Ackley-30 and
//!    Eq. (50) (seeds 0–9, evaluations to target, median / worst), G = 1 needs 17.1 k / 25.0 k,
//!    20.9 k / 24.6 k and 19.6 k / 40.9 k where G = D needs 22.6 k / 33.1 k, 25.8 k / 28.5 k and
//!    36.7 k / 68.7 k, because an all-coordinates move at low temperature is almost never
//!    accepted in 30 dimensions.
//!    A one-coordinate move is Δx_j = s·width_j·v, v drawn from the Tsallis visiting
//!    distribution of parameter q_v at T(i) (scipy's σ(T)·x/|y|^a, x and y standard normal,
//!    a = (q_v − 1)/(3 − q_v): heavy-tailed, from box-filling jumps when hot to fine steps when
//!    cold). An all-coordinates move uses the same law as a Gaussian scale mixture: D normals
//!    x_j times one shared heavy-tailed scale σ(T)/|y|^a (scipy draws D independent v; measured
//!    no worse, and D − 1 fewer heavy-tailed draws). The chain's variates are drawn at its start
//!    and kept in the state. Every trial coordinate is reflected into
//!    the box. All proposals of a batch start from the current point as it was when the batch
//!    was drawn; their results are then taken in row order: downhill is accepted, uphill with
//!    the generalised Metropolis probability [1 − (1 − q_a)·ΔE/T_a]^(1/(1−q_a)) (zero when the
//!    bracket is negative), T_a = T(i)/(i + 1). With `batch_size` = 1 this is the sequential
//!    chain of dual annealing.
//! 4. **Local search** after every chain that improved the overall best (and after the first
//!    chain of each restart): a bounded coordinate search from the best point with one step
//!    length h_j per dimension. A poll evaluates x ± h_j e_j (clamped to the box) for a group of
//!    ⌈`batch_size`/2⌉ coordinates as one batch; along each coordinate the parabola through the
//!    three values gives the step (its vertex when convex, else the better poll if it
//!    improves), and the point combining the steps of the group is evaluated next. The best of
//!    base, polls and combined point becomes the base. h_j adapts per dimension: when the
//!    combined point is accepted, h_j becomes j's parabola step (within [h_j/8, 2h_j]) or
//!    doubles if j moved by a poll step; it is halved when j's step was part of a rejected
//!    combined point and quartered when j gave nothing (no improving poll, no convex
//!    parabola). The search
//!    ends when every h_j is below `min_step`·width_j, when a full sweep improves by less than
//!    `tolerance`·(1 + |f|), or after `max_sweeps` sweeps.
//! 5. **Restart** from fresh uniform points when T(i) < `restart_temperature_ratio`·T₀ (i
//!    restarts at 0); the overall best is kept.
//!
//! A run stops at whichever comes first ([`StopReason`]): the iteration limit, the evaluation
//! budget (a batch that would exceed it is not started), stagnation of the best over
//! iterations, a target value, or an observer's request.
//!
//! The visiting variates use table-driven, division-free ln and exp (`FastMath`, error
//! ~10⁻¹²): the draws are latency-bound and dominate the optimiser's own cost.
//!
//! # Batches
//!
//! All proposals of a chain batch start from one current point, so a wide batch looks ahead
//! less than a sequential chain; a local-search batch polls several coordinates from one base
//! and then tries their combined step. Measured (10 seeds, evaluations to target, median /
//! worst), batch 1 / 8 / 16: Rastrigin-30 17.1 k / 25.0 k, 16.1 k / 19.3 k, 17.0 k / 19.6 k;
//! Ackley-30 20.9 k / 24.6 k, 20.1 k / 22.5 k, 22.3 k / 25.7 k; Eq. (50) 19.6 k / 40.9 k,
//! 23.4 k / 29.1 k, 23.2 k / 36.0 k. So a width of the worker count costs next to nothing in
//! evaluations on these; the default stays 1 because the budget preset loses on curved valleys
//! with wide local-search polls (Rosenbrock-14, 3 000 evaluations: median final 10.7 at width
//! 1, 78 at width 8). A result depends on the width, never on the worker count.
//!
//! # Guarantees
//!
//! One RNG stream (stream 0 of the seed, as MSSA's chain 0) drives every decision, taken on the
//! calling thread after each batch has been evaluated in index order: a seed gives
//! bit-identical results for any [`Parallelism`](crate::Parallelism) and thread count. The
//! whole run state is an [`EfficientState`] (serde), offered to
//! [`Observer::on_efficient_checkpoint`] after each iteration and every
//! `checkpoint_every_batches` batches; [`resume_efficient`] continues it bit-identically. Every
//! evaluated point lies in the box. Invalid points (an `Err` or a non-finite value) are counted,
//! reported to [`Observer::on_invalid`], never accepted and never the best.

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
    rng::{chain_stream, uniform01, uniform01_open_low},
};

/// Version of the checkpoint layout; [`resume_efficient`] rejects other versions.
const STATE_VERSION: u32 = 1;

/// Largest |v| of a visiting draw before it is replaced by a uniform fraction of it (scipy's
/// tail limit); after the multiplication by the width any such step is folded anyway.
const TAIL_LIMIT: f64 = 1e8;

/// The bounded coordinate local search of the efficient optimiser (step 4 of the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocalSearchConfig {
    /// Initial step length h_j, as a fraction of each dimension's width (> 0, ≤ 1).
    pub initial_step: f64,
    /// The search ends once every h_j is below this fraction of its width (> 0).
    pub min_step: f64,
    /// The search ends after a sweep over all coordinates that improves the value by less
    /// than `tolerance`·(1 + |f|) (≥ 0).
    pub tolerance: f64,
    /// Most sweeps over all coordinates per search (≥ 1).
    pub max_sweeps: u32,
}

impl LocalSearchConfig {
    /// The default: h from 1 % of the width down to 10⁻⁸ of it, at most 12 sweeps, ending when
    /// a sweep gains less than 10⁻¹⁰·(1 + |f|).
    pub fn standard() -> Self {
        Self { initial_step: 0.01, min_step: 1e-8, tolerance: 1e-10, max_sweeps: 12 }
    }
}

/// Run options of [`minimise_efficient`].
///
/// Build one with [`EfficientConfig::default_preset`] or [`EfficientConfig::for_budget`] and
/// adjust fields; [`minimise_efficient`] validates it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EfficientConfig {
    /// Points per batch (≥ 1): chain proposals come `batch_size` at a time (the last batch of a
    /// chain may be smaller); a local-search poll covers ⌈`batch_size`/2⌉ coordinates with two
    /// points each (so 2·⌈`batch_size`/2⌉ points: one more than `batch_size` when it is odd,
    /// fewer at the box faces), and its combined point is a batch of one. Larger batches keep
    /// more workers busy; measured, they cost next to nothing in evaluations (module docs).
    pub batch_size: usize,
    /// T₀ of the visiting schedule (> 0; scipy's default 5230).
    pub initial_temperature: f64,
    /// Restart when T(i) < this ratio · T₀ (in (0, 1); scipy's default 2·10⁻⁵).
    pub restart_temperature_ratio: f64,
    /// Tsallis visiting parameter q_v ∈ (1, 3) (scipy's default 2.62; larger: heavier tails).
    pub visiting_parameter: f64,
    /// Generalised-Metropolis acceptance parameter q_a < 1 (scipy's default −5; more negative:
    /// fewer uphill moves).
    pub acceptance_parameter: f64,
    /// Proposals moving every coordinate at the start of each chain; `None`: D (scipy).
    pub global_moves_per_chain: Option<usize>,
    /// Schedule speed-up κ ≥ 1: iteration i uses the temperature of iteration κ·i, so a short
    /// budget still cools (and restarts) like a long run; 1 is scipy's schedule.
    pub cooling_speed: f64,
    /// s of Δx_j = s·width_j·v (> 0): 0.1 makes a box 10 wide (Eq. 50, Rastrigin) see the
    /// absolute steps of scipy's `dual_annealing`.
    pub visiting_scale: f64,
    /// The local search; `None` turns it off.
    pub local_search: Option<LocalSearchConfig>,
    /// Stop after this many iterations (all restarts together).
    pub max_iterations: Option<u64>,
    /// Evaluation budget; a batch that would exceed it is not started, so a run never spends
    /// more. At least one of `max_iterations` and `max_evaluations` must be set.
    pub max_evaluations: Option<u64>,
    /// Stop when the best has not improved for `levels` iterations.
    pub stagnation: Option<Stagnation>,
    /// Stop as soon as the best is ≤ this value (objective units).
    pub target_value: Option<f64>,
    /// Master seed (the run uses its stream 0).
    pub seed: u64,
    /// How each batch is evaluated.
    pub parallelism: Parallelism,
    /// Offer a checkpoint to the observer every this many batches (besides after each
    /// iteration).
    pub checkpoint_every_batches: Option<u64>,
}

impl EfficientConfig {
    /// The default: scipy's `dual_annealing` schedule (T₀ = 5230, q_v = 2.62, q_a = −5,
    /// restart at 2·10⁻⁵·T₀, at most 1000 iterations), chains of one all-coordinates move and D
    /// one-coordinate moves (at most 1000·(D + 1) chain evaluations plus the local searches),
    /// one point per batch, the standard local search ([`LocalSearchConfig::standard`]).
    /// `dim` is accepted for symmetry with the other presets; the chain length follows the
    /// problem's dimension at run time.
    pub fn default_preset(dim: usize, seed: u64) -> Self {
        let _ = dim;
        Self {
            batch_size: 1,
            initial_temperature: 5230.0,
            restart_temperature_ratio: 2e-5,
            visiting_parameter: 2.62,
            acceptance_parameter: -5.0,
            global_moves_per_chain: Some(1),
            cooling_speed: 1.0,
            visiting_scale: 0.1,
            local_search: Some(LocalSearchConfig::standard()),
            max_iterations: Some(1000),
            max_evaluations: None,
            stagnation: None,
            target_value: None,
            seed,
            parallelism: Parallelism::CurrentPool,
            checkpoint_every_batches: None,
        }
    }
}

impl EfficientConfig {
    /// A configuration for an expensive objective in `dim` dimensions with a budget of
    /// `max_evaluations` (e.g. a 14-parameter vehicle with 3 000; the argument order of
    /// [`crate::MssaConfig::default_for_budget`]): no iteration limit (the
    /// budget stops the run); the schedule sped up to κ = max(1, 2000·D / budget), so that the
    /// budget's chains cool through the whole 1000-iteration schedule of the default instead
    /// of its hot first tenth; and a local search from 10 % of the width, down to 10⁻⁶ of it,
    /// of at most 8 sweeps.
    ///
    /// Measured on 14-D test functions with 3 000 evaluations (10 seeds, medians of the final
    /// best): Rosenbrock 10.7, Ackley 6.4·10⁻³ (all 10 seeds below 10⁻² within 2 208
    /// evaluations), Rastrigin 0.036; the MSSA default fitted to the same budget
    /// ([`crate::MssaConfig::default_for_budget`]) ends at 3.9·10⁴, 13 and 46.
    pub fn for_budget(dim: usize, seed: u64, max_evaluations: u64) -> Self {
        let mut config = Self::default_preset(dim, seed);
        config.max_iterations = None;
        config.max_evaluations = Some(max_evaluations);
        config.cooling_speed = (2000.0 * dim as f64 / max_evaluations.max(1) as f64).max(1.0);
        config.local_search = Some(LocalSearchConfig {
            initial_step: 0.1,
            min_step: 1e-6,
            tolerance: 1e-8,
            max_sweeps: 8,
        });
        config
    }

    /// Proposals that move every coordinate at the start of each chain.
    pub fn global_moves(&self, dim: usize) -> usize {
        self.global_moves_per_chain.unwrap_or(dim)
    }

    /// Proposals per Markov chain: the global moves, then one per coordinate.
    pub fn chain_length(&self, dim: usize) -> usize {
        self.global_moves(dim) + dim
    }

    /// Sets the batch width (builder style).
    pub fn with_batch_size(mut self, batch_size: usize) -> Self {
        self.batch_size = batch_size;
        self
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), AnnealError> {
        let bad = |field, value: f64, expected| {
            Err(AnnealError::InvalidParameter { field, value, expected })
        };
        if self.batch_size == 0 {
            return bad("batch_size", 0.0, "at least 1");
        }
        let t0 = self.initial_temperature;
        if !(t0.is_finite() && t0 > 0.0) {
            return bad("initial_temperature", t0, "positive and finite");
        }
        let r = self.restart_temperature_ratio;
        if !(r > 0.0 && r < 1.0) {
            return bad("restart_temperature_ratio", r, "in (0, 1)");
        }
        let q_v = self.visiting_parameter;
        if !(q_v > 1.0 && q_v < 3.0) {
            return bad("visiting_parameter", q_v, "in (1, 3)");
        }
        let q_a = self.acceptance_parameter;
        if !(q_a.is_finite() && q_a < 1.0) {
            return bad("acceptance_parameter", q_a, "finite and below 1");
        }
        let kappa = self.cooling_speed;
        if !(kappa.is_finite() && kappa >= 1.0) {
            return bad("cooling_speed", kappa, "finite and at least 1");
        }
        let s = self.visiting_scale;
        if !(s.is_finite() && s > 0.0) {
            return bad("visiting_scale", s, "positive and finite");
        }
        if let Some(ls) = &self.local_search {
            if !(ls.initial_step > 0.0 && ls.initial_step <= 1.0) {
                return bad("local_search.initial_step", ls.initial_step, "in (0, 1]");
            }
            if !(ls.min_step.is_finite() && ls.min_step > 0.0) {
                return bad("local_search.min_step", ls.min_step, "positive and finite");
            }
            if !(ls.tolerance.is_finite() && ls.tolerance >= 0.0) {
                return bad("local_search.tolerance", ls.tolerance, "non-negative and finite");
            }
            if ls.max_sweeps == 0 {
                return bad("local_search.max_sweeps", 0.0, "at least 1");
            }
        }
        if self.max_iterations.is_none() && self.max_evaluations.is_none() {
            return bad("max_iterations", f64::INFINITY, "set, or max_evaluations set");
        }
        if self.max_iterations == Some(0) {
            return bad("max_iterations", 0.0, "at least 1");
        }
        if let Some(st) = &self.stagnation {
            if st.levels == 0 {
                return bad("stagnation.levels", 0.0, "at least 1");
            }
            if !(st.abs_tolerance.is_finite() && st.abs_tolerance >= 0.0) {
                return bad("stagnation.abs_tolerance", st.abs_tolerance, "non-negative");
            }
            if !(st.rel_tolerance.is_finite() && st.rel_tolerance >= 0.0) {
                return bad("stagnation.rel_tolerance", st.rel_tolerance, "non-negative");
            }
        }
        if let Some(target) = self.target_value
            && target.is_nan()
        {
            return bad("target_value", target, "a number");
        }
        if self.checkpoint_every_batches == Some(0) {
            return bad("checkpoint_every_batches", 0.0, "at least 1");
        }
        if let Some(budget) = self.max_evaluations {
            let needed = self.batch_size as u64;
            if budget < needed {
                return Err(AnnealError::BudgetTooSmall { budget, needed });
            }
        }
        Ok(())
    }
}

/// One iteration (Markov chain plus its local search) of an efficient run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Zero-based iteration index over the whole run.
    pub iteration_idx: u64,
    /// Restarts before this iteration.
    pub restart_idx: u32,
    /// Visiting temperature T(i) of the iteration.
    pub temperature: f64,
    /// Evaluations spent by the end of the iteration (cumulative).
    pub n_evaluations: u64,
    /// Current value at the end of the iteration.
    #[serde(with = "crate::serde_float")]
    pub current_value: f64,
    /// Overall best value at the end of the iteration (+∞ while no valid point exists).
    #[serde(with = "crate::serde_float")]
    pub best_value: f64,
    /// Chain proposals accepted in the iteration (downhill and generalised Metropolis).
    pub n_accepted: u32,
    /// Evaluations spent by the local search of the iteration (0: none ran).
    pub n_local_search_evaluations: u64,
}

/// Result of an efficient run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EfficientReport {
    /// The best valid value found.
    pub best_value: f64,
    /// The point of `best_value`.
    pub best_x: Vec<f64>,
    /// Why the run stopped.
    pub stop_reason: StopReason,
    /// Work counters.
    pub stats: EvaluationStats,
    /// Evaluations spent when `best_value` was found.
    pub best_found_at: u64,
    /// Iterations run (all restarts together).
    pub n_iterations: u64,
    /// Restarts.
    pub n_restarts: u32,
    /// Local searches started.
    pub n_local_searches: u64,
    /// Evaluations spent by local searches.
    pub n_local_search_evaluations: u64,
    /// One record per iteration, the last possibly partial.
    pub history: Vec<IterationRecord>,
}

/// A running local search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct LocalSearch {
    x: Vec<f64>,
    #[serde(with = "crate::serde_float")]
    value: f64,
    /// Step length per dimension, absolute.
    steps: Vec<f64>,
    /// Next coordinate to poll within the sweep.
    cursor: usize,
    sweeps: u32,
    #[serde(with = "crate::serde_float")]
    sweep_start_value: f64,
    /// The group's combined point, waiting to be evaluated when `combined_pending`.
    combined: Vec<f64>,
    combined_pending: bool,
    /// Which group coordinates the combined point moves, and whether by a parabola step.
    moves: Vec<(f64, bool)>,
    /// First coordinate of the pending combined group.
    group_first: usize,
    evaluations: u64,
}

/// Where the run is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
enum Phase {
    /// Draw and evaluate a batch of uniform points (the start and every restart).
    Start,
    /// Markov chain of the current iteration, `proposal_idx` proposals done.
    Chain { proposal_idx: usize },
    /// The local search of the current iteration.
    LocalSearch,
    /// Stopped.
    Finished(StopReason),
}

/// The complete, serialisable state of an efficient run: configuration, box, RNG stream,
/// points, counters and history. Offered to [`Observer::on_efficient_checkpoint`]; pass it to
/// [`resume_efficient`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EfficientState {
    version: u32,
    config: EfficientConfig,
    bounds: Bounds,
    phase: Phase,
    rng: Xoshiro256PlusPlus,
    current_x: Vec<f64>,
    #[serde(with = "crate::serde_float")]
    current_value: f64,
    best_x: Vec<f64>,
    #[serde(with = "crate::serde_float")]
    best_value: f64,
    best_found_at: u64,
    stats: EvaluationStats,
    history: Vec<IterationRecord>,
    /// Iterations over the whole run.
    iteration_idx: u64,
    /// Iteration index i within the current restart.
    restart_iteration: u64,
    n_restarts: u32,
    /// Visiting temperature T(i) of the current iteration.
    temperature: f64,
    /// The current chain's visits, drawn at its start: G·D for the all-coordinates moves,
    /// then one per coordinate.
    chain_visits: Vec<f64>,
    /// The best improved during the current chain.
    chain_improved: bool,
    iteration_accepted: u32,
    iteration_local_evaluations: u64,
    n_local_searches: u64,
    n_local_search_evaluations: u64,
    local_search: Option<LocalSearch>,
    #[serde(with = "crate::serde_float")]
    stagnation_reference: f64,
    iterations_without_improvement: u32,
}

impl EfficientState {
    /// A fresh state for `config` on `bounds` (validated).
    pub fn new(bounds: &Bounds, config: &EfficientConfig) -> Result<Self, AnnealError> {
        config.validate()?;
        let dim = bounds.dim();
        Ok(Self {
            version: STATE_VERSION,
            config: config.clone(),
            bounds: bounds.clone(),
            phase: Phase::Start,
            rng: chain_stream(config.seed, 0),
            current_x: vec![0.0; dim],
            current_value: f64::INFINITY,
            best_x: vec![0.0; dim],
            best_value: f64::INFINITY,
            best_found_at: 0,
            stats: EvaluationStats::default(),
            history: Vec::new(),
            iteration_idx: 0,
            restart_iteration: 0,
            n_restarts: 0,
            temperature: config.initial_temperature,
            chain_visits: Vec::with_capacity((config.global_moves(dim) + 1) * dim),
            chain_improved: false,
            iteration_accepted: 0,
            iteration_local_evaluations: 0,
            n_local_searches: 0,
            n_local_search_evaluations: 0,
            local_search: None,
            stagnation_reference: f64::INFINITY,
            iterations_without_improvement: 0,
        })
    }

    /// The run's configuration.
    pub fn config(&self) -> &EfficientConfig {
        &self.config
    }

    /// Work counters so far.
    pub fn stats(&self) -> EvaluationStats {
        self.stats
    }

    /// Completed (and, at the end, partial) iterations so far.
    pub fn history(&self) -> &[IterationRecord] {
        &self.history
    }

    /// Overall best value so far (+∞ before any valid evaluation).
    pub fn best_value(&self) -> f64 {
        self.best_value
    }

    /// Iterations started so far (all restarts together).
    pub fn iteration_idx(&self) -> u64 {
        self.iteration_idx
    }

    /// Whether a local search is running (the state was taken in the middle of one).
    pub fn in_local_search(&self) -> bool {
        matches!(self.phase, Phase::LocalSearch)
    }

    /// Whether the run has stopped.
    pub fn is_finished(&self) -> bool {
        matches!(self.phase, Phase::Finished(_))
    }

    /// Checks a state read from a checkpoint against the problem's box: the checks of
    /// [`resume_efficient`] (version, box, configuration, lengths, phase), then every field a
    /// run keeps consistent — points inside the box, values (a number or +∞, the best never
    /// above the current), counters within the budget, the random stream not stuck. The error
    /// names the first bad field.
    pub fn validate(&self, bounds: &Bounds) -> Result<(), AnnealError> {
        self.check_against(bounds)?;
        let corrupt = |field| Err(AnnealError::CorruptCheckpoint { field });
        // A value is a number or +∞ (not yet evaluated / invalid), never NaN or −∞.
        let value_ok = |v: f64| v.is_finite() || v == f64::INFINITY;
        let started = self.stats.n_evaluations > 0;
        if !value_ok(self.current_value) {
            return corrupt("current_value");
        }
        if !value_ok(self.best_value) || self.best_value > self.current_value {
            return corrupt("best_value");
        }
        if started && self.current_value.is_finite() && !bounds.contains(&self.current_x) {
            return corrupt("current_x");
        }
        if self.best_value.is_finite() && !bounds.contains(&self.best_x) {
            return corrupt("best_x");
        }
        let stats = &self.stats;
        if stats.n_invalid() > stats.n_evaluations
            || stats.n_batches > stats.n_evaluations
            || self.best_found_at > stats.n_evaluations
            || self.config.max_evaluations.is_some_and(|budget| stats.n_evaluations > budget)
        {
            return corrupt("stats");
        }
        if self.n_local_search_evaluations > stats.n_evaluations
            || self.iteration_local_evaluations > self.n_local_search_evaluations
        {
            return corrupt("n_local_search_evaluations");
        }
        if self.restart_iteration > self.iteration_idx
            || u64::from(self.n_restarts) > self.iteration_idx
            || self.config.max_iterations.is_some_and(|max| self.iteration_idx > max)
        {
            return corrupt("iteration_idx");
        }
        if self.history.len() as u64 > self.iteration_idx + 1 {
            return corrupt("history");
        }
        if !(self.temperature.is_finite() && self.temperature > 0.0) {
            return corrupt("temperature");
        }
        if self.chain_visits.iter().any(|v| !v.is_finite()) {
            return corrupt("chain_visits");
        }
        if let Some(ls) = &self.local_search {
            let steps_ok = ls.steps.iter().all(|h| h.is_finite() && *h >= 0.0);
            if !bounds.contains(&ls.x) || !value_ok(ls.value) || !steps_ok {
                return corrupt("local_search");
            }
        }
        if crate::rng::is_stuck(&self.rng) {
            return corrupt("rng");
        }
        Ok(())
    }

    fn check_against(&self, bounds: &Bounds) -> Result<(), AnnealError> {
        if self.version != STATE_VERSION {
            return Err(AnnealError::CorruptCheckpoint { field: "version" });
        }
        if &self.bounds != bounds {
            return Err(AnnealError::CheckpointBoundsMismatch {
                checkpoint_dim: self.bounds.dim(),
                problem_dim: bounds.dim(),
            });
        }
        self.config.validate()?;
        let dim = bounds.dim();
        if self.current_x.len() != dim || self.best_x.len() != dim {
            return Err(AnnealError::CorruptCheckpoint { field: "x" });
        }
        if matches!(self.phase, Phase::LocalSearch) {
            let Some(ls) = &self.local_search else {
                return Err(AnnealError::CorruptCheckpoint { field: "local_search" });
            };
            if ls.x.len() != dim || ls.steps.len() != dim || ls.cursor > dim {
                return Err(AnnealError::CorruptCheckpoint { field: "local_search" });
            }
        }
        if let Phase::Chain { proposal_idx } = self.phase {
            if proposal_idx > self.config.chain_length(dim) {
                return Err(AnnealError::CorruptCheckpoint { field: "phase" });
            }
            if proposal_idx > 0
                && self.chain_visits.len() != (self.config.global_moves(dim) + 1) * dim
            {
                return Err(AnnealError::CorruptCheckpoint { field: "chain_visits" });
            }
        }
        Ok(())
    }
}

/// Minimises `problem` with the evaluation-efficient optimiser (generalised simulated annealing
/// with local search, module docs of [`crate`]).
///
/// Returns the best valid point, or [`AnnealError::NoValidEvaluation`] if every evaluation was
/// invalid.
pub fn minimise_efficient<P, O>(
    problem: &P,
    config: &EfficientConfig,
    observer: &mut O,
) -> Result<EfficientReport, AnnealError>
where
    P: Problem + ?Sized,
    O: Observer<P::Error> + ?Sized,
{
    let state = EfficientState::new(problem.bounds(), config)?;
    resume_efficient(problem, state, observer)
}

/// Continues an efficient run from a checkpoint, bit-identically to the uninterrupted run.
/// Resuming a finished state returns its report.
pub fn resume_efficient<P, O>(
    problem: &P,
    mut state: EfficientState,
    observer: &mut O,
) -> Result<EfficientReport, AnnealError>
where
    P: Problem + ?Sized,
    O: Observer<P::Error> + ?Sized,
{
    state.check_against(problem.bounds())?;
    let dim = state.bounds.dim();
    // A batch holds at most max(batch_size, 2·⌈batch_size/2⌉) points.
    let capacity = state.config.batch_size + 1;
    let mut work = Work {
        candidates: vec![0.0; capacity * dim],
        results: (0..capacity).map(|_| Ok(f64::NAN)).collect(),
        evaluator: Evaluator::new(state.config.parallelism)?,
        visiting: Visiting::new(state.config.visiting_parameter),
        n_rows: 0,
        offsets: Vec::with_capacity(state.config.batch_size.div_ceil(2)),
        schedule_at: None,
    };
    while !state.is_finished() {
        step(problem, &mut state, &mut work, observer);
    }
    finish(state)
}

/// Scratch buffers of a run, allocated once.
struct Work<E> {
    candidates: Vec<f64>,
    results: Vec<Result<f64, E>>,
    evaluator: Evaluator,
    visiting: Visiting,
    /// Rows of the batch in `candidates`.
    n_rows: usize,
    /// Poll offsets (negative, positive) of the local search's current group.
    offsets: Vec<(f64, f64)>,
    /// (restart iteration, T, σ(T)) of the last chain batch.
    schedule_at: Option<(u64, f64, f64)>,
}

/// The Tsallis visiting distribution of parameter q_v (scipy's `VisitingDistribution`): at
/// temperature T a draw is σ(T)·x/|y|^a with x, y standard normal, a = (q_v − 1)/(3 − q_v)
/// and σ(T) = c·T^(1/(3 − q_v)).
#[derive(Debug, Clone)]
pub(crate) struct Visiting {
    math: FastMath,
    exponent: f64,
    /// ln c.
    log_scale: f64,
    temperature_exponent: f64,
}

impl Visiting {
    pub(crate) fn new(q_v: f64) -> Self {
        let factor2 = ((4.0 - q_v) * (q_v - 1.0).ln()).exp();
        let factor3 = ((2.0 - q_v) * 2f64.ln() / (q_v - 1.0)).exp();
        let factor4_p = std::f64::consts::PI.sqrt() * factor2 / (factor3 * (3.0 - q_v));
        let factor5 = 1.0 / (q_v - 1.0) - 0.5;
        let d1 = 2.0 - factor5;
        let factor6 = std::f64::consts::PI * (1.0 - factor5)
            / (std::f64::consts::PI * (1.0 - factor5)).sin()
            / ln_gamma(d1).exp();
        // σ = exp(−(q_v − 1)·ln(factor6 / (factor4_p·T^(1/(q_v−1)))) / (3 − q_v)).
        let a = (q_v - 1.0) / (3.0 - q_v);
        Self {
            math: FastMath::new(),
            exponent: a,
            log_scale: -a * (factor6 / factor4_p).ln(),
            temperature_exponent: 1.0 / (3.0 - q_v),
        }
    }

    /// σ(T).
    pub(crate) fn sigma(&self, temperature: f64) -> f64 {
        (self.log_scale + self.temperature_exponent * temperature.ln()).exp()
    }

    /// An all-coordinates visit: D normals x_j sharing one scale |y|^(−a), y normal, i.e. the
    /// D-dimensional visiting law as a Gaussian scale mixture (heavy-tailed in its radius, like
    /// the one-dimensional draw in each coordinate) instead of D independent draws: two
    /// logarithms, one exponential and ⌈D/2⌉ polar pairs instead of 3D logarithms and D
    /// exponentials. Each visit is tail-limited like [`Visiting::draw`].
    pub(crate) fn draw_vector(&self, rng: &mut Xoshiro256PlusPlus, sigma: f64, out: &mut [f64]) {
        let (_, y) = self.normal_pair(rng);
        let scale = sigma * self.math.exp(-self.exponent * self.math.ln(y.abs().max(1e-300)));
        let mut j = 0;
        while j < out.len() {
            let (x0, x1) = self.normal_pair(rng);
            out[j] = limit_tail(rng, scale * x0);
            if j + 1 < out.len() {
                out[j + 1] = limit_tail(rng, scale * x1);
            }
            j += 2;
        }
    }

    /// Two independent standard normals (Marsaglia's polar method).
    #[inline]
    fn normal_pair(&self, rng: &mut Xoshiro256PlusPlus) -> (f64, f64) {
        loop {
            let u = 2.0 * uniform01(rng) - 1.0;
            let v = 2.0 * uniform01(rng) - 1.0;
            let s = u * u + v * v;
            if s < 1.0 && s > 0.0 {
                let log_s = self.math.ln(s);
                if log_s < 0.0 {
                    let factor = (-2.0 * log_s / s).sqrt();
                    return (u * factor, v * factor);
                }
            }
        }
    }

    /// One draw at scale `sigma`, its tail limited to ±[`TAIL_LIMIT`].
    #[inline]
    pub(crate) fn draw(&self, rng: &mut Xoshiro256PlusPlus, sigma: f64) -> f64 {
        // Marsaglia's polar method: x = u·F, y = v·F with s = u² + v² < 1 and
        // F = √(−2 ln s / s) are independent standard normals, so
        // x/|y|^a = u·F^(1−a)·|v|^(−a) = u·exp((1 − a)·ln F − a·ln|v|): three logarithms and
        // one exponential, no division, no square root.
        let (u, log_f, log_v) = loop {
            let u = 2.0 * uniform01(rng) - 1.0;
            let v = 2.0 * uniform01(rng) - 1.0;
            let s = u * u + v * v;
            if s < 1.0 && s > 0.0 && v != 0.0 {
                let log_s = self.math.ln(s);
                if log_s >= 0.0 {
                    continue; // s within rounding of 1: ln(−2 ln s) would be undefined
                }
                let log_f = 0.5 * (self.math.ln(-2.0 * log_s) - log_s);
                break (u, log_f, self.math.ln(v.abs()));
            }
        };
        let a = self.exponent;
        let visit = sigma * u * self.math.exp((1.0 - a) * log_f - a * log_v);
        limit_tail(rng, visit)
    }
}

/// Whether a uniform draw `u` ∈ [0, 1) accepts an uphill move of probability
/// `base`^(1/(1−q_a)) (`base` ∈ (0, 1]). When 1 − q_a is a whole number n ≤ 64 (scipy's q_a = −5
/// gives 6) the test is the equivalent uⁿ ≤ `base`, by repeated squaring: a few
/// multiplications instead of a logarithm and an exponential, and exact to rounding. Otherwise
/// u ≤ exp(ln(`base`)/(1 − q_a)) with the fast ln and exp.
#[inline]
pub(crate) fn accept_uphill(u: f64, base: f64, q_a: f64, math: &FastMath) -> bool {
    let power = 1.0 - q_a;
    if power == power.trunc() && (1.0..=64.0).contains(&power) {
        let mut n = power as u32;
        let (mut result, mut square) = (1.0, u);
        while n > 0 {
            if n & 1 == 1 {
                result *= square;
            }
            square *= square;
            n >>= 1;
        }
        result <= base
    } else {
        u <= math.exp(math.ln(base) / power)
    }
}

/// scipy's tail limit: a visit beyond ±[`TAIL_LIMIT`] becomes a uniform fraction of it; NaN
/// (0·∞) becomes 0.
#[inline]
fn limit_tail(rng: &mut Xoshiro256PlusPlus, visit: f64) -> f64 {
    if visit > TAIL_LIMIT {
        TAIL_LIMIT * uniform01_open_low(rng)
    } else if visit < -TAIL_LIMIT {
        -TAIL_LIMIT * uniform01_open_low(rng)
    } else if visit.is_nan() {
        0.0
    } else {
        visit
    }
}

/// 1.5·2⁵²: adding and subtracting it rounds an f64 of magnitude below 2⁵¹ to an integer.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// Entries of the [`FastMath`] tables (the top 5 mantissa bits; 32 parts of an octave).
const TABLE_BITS: u32 = 5;
const TABLE_LEN: usize = 1 << TABLE_BITS;

/// ln and exp for the visiting draws, which are latency-bound: table-driven, division-free and
/// with short polynomials (error about 10⁻¹², relative; absolute for ln near 1). Plain arithmetic after the tables, so
/// a run is bit-identical wherever its tables are.
#[derive(Debug, Clone)]
pub(crate) struct FastMath {
    /// (1/cᵢ, ln cᵢ) for cᵢ = 1 + (i + ½)/32.
    ln_table: [(f64, f64); TABLE_LEN],
    /// 2^(i/32).
    exp_table: [f64; TABLE_LEN],
}

impl FastMath {
    pub(crate) fn new() -> Self {
        let mut ln_table = [(0.0, 0.0); TABLE_LEN];
        let mut exp_table = [0.0; TABLE_LEN];
        for i in 0..TABLE_LEN {
            let c = 1.0 + (i as f64 + 0.5) / TABLE_LEN as f64;
            ln_table[i] = (1.0 / c, c.ln());
            exp_table[i] = (i as f64 / TABLE_LEN as f64).exp2();
        }
        Self { ln_table, exp_table }
    }

    /// ln x for finite, normal x > 0: x = 2ᵉ·m, m ∈ [1, 2), ln m = ln cᵢ + ln(1 + r) with
    /// r = m/cᵢ − 1, |r| ≤ 1/65, by its series to r⁵.
    #[inline]
    pub(crate) fn ln(&self, x: f64) -> f64 {
        let bits = x.to_bits();
        let exponent = ((bits >> 52) & 0x7ff) as i64 - 1023;
        let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
        let (inverse, ln_c) =
            self.ln_table[((bits >> (52 - TABLE_BITS)) as usize) & (TABLE_LEN - 1)];
        let r = m * inverse - 1.0;
        let r2 = r * r;
        let series = r + r2 * (-0.5 + r * (1.0 / 3.0)) + r2 * r2 * (-0.25 + r * 0.2);
        exponent as f64 * std::f64::consts::LN_2 + ln_c + series
    }

    /// eˣ: x = (32k + i)·ln 2/32 + r, |r| ≤ ln 2/64, eʳ by its series to r⁴, times 2^(i/32)
    /// and 2ᵏ; +∞ above 709, 0 below −708, NaN stays NaN.
    #[inline]
    pub(crate) fn exp(&self, x: f64) -> f64 {
        if x.is_nan() {
            return x;
        }
        if x > 709.0 {
            return f64::INFINITY;
        }
        if x < -708.0 {
            return 0.0;
        }
        let scaled = x * (TABLE_LEN as f64 * std::f64::consts::LOG2_E);
        let n = (scaled + ROUND_MAGIC) - ROUND_MAGIC;
        let r = x - n * (std::f64::consts::LN_2 / TABLE_LEN as f64);
        let n = n as i64;
        let k = n >> TABLE_BITS;
        let i = (n & (TABLE_LEN as i64 - 1)) as usize;
        let r2 = r * r;
        let p = (1.0 + r) + r2 * ((0.5 + r * (1.0 / 6.0)) + r2 * (1.0 / 24.0));
        // k ∈ [−1022, 1022]: 2ᵏ is a normal number.
        p * self.exp_table[i] * f64::from_bits(((k + 1023) as u64) << 52)
    }
}

/// Folds `value` into [lower, upper] by mirror reflection (period twice the width), like
/// [`Bounds::reflect`] but with a division instead of `rem_euclid`, whose bit-by-bit `fmod`
/// is slow for the far jumps of the visiting distribution; clamped last.
#[inline]
pub(crate) fn fold(bounds: &Bounds, j: usize, value: f64) -> f64 {
    let lo = bounds.lower()[j];
    let hi = bounds.upper()[j];
    if (lo..=hi).contains(&value) {
        return value;
    }
    let distance = value - lo;
    if !distance.is_finite() {
        return 0.5 * (lo + hi);
    }
    let width = hi - lo;
    let period = 2.0 * width;
    // Below 2⁵¹ (always, for visits under the tail limit at a sane scale) the magic-number
    // rounding is exact and avoids a call to `floor`.
    let turns = distance / period;
    let mut whole =
        if turns.abs() < 2e15 { (turns + ROUND_MAGIC) - ROUND_MAGIC } else { turns.floor() };
    if whole > turns {
        whole -= 1.0;
    }
    let mut offset = (turns - whole) * period;
    if offset > width {
        offset = period - offset;
    }
    (lo + offset).clamp(lo, hi)
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, nine coefficients; relative error ~10⁻¹⁵).
pub(crate) fn ln_gamma(x: f64) -> f64 {
    const COEFFICIENTS: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut sum = COEFFICIENTS[0];
    for (k, c) in COEFFICIENTS.iter().enumerate().skip(1) {
        sum += c / (x + k as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// κ·i, the schedule's index of iteration i of the current restart.
fn schedule_index(config: &EfficientConfig, restart_iteration: u64) -> f64 {
    config.cooling_speed * restart_iteration as f64
}

/// The visiting temperature T(i) = T₀·(2^(q_v−1) − 1)/((i + 2)^(q_v−1) − 1).
pub(crate) fn temperature(config: &EfficientConfig, restart_iteration: u64) -> f64 {
    let q = config.visiting_parameter - 1.0;
    let t1 = (q * 2f64.ln()).exp() - 1.0;
    let t2 = (q * (schedule_index(config, restart_iteration) + 2.0).ln()).exp() - 1.0;
    config.initial_temperature * t1 / t2
}

/// Advances the state by one batch (or one bookkeeping transition).
fn step<P, O>(problem: &P, state: &mut EfficientState, work: &mut Work<P::Error>, observer: &mut O)
where
    P: Problem + ?Sized,
    O: Observer<P::Error> + ?Sized,
{
    match state.phase {
        Phase::Finished(_) => {}
        Phase::Start => start_batch(problem, state, work, observer),
        Phase::Chain { proposal_idx } => {
            let dim = state.bounds.dim();
            if proposal_idx >= state.config.chain_length(dim) {
                end_chain(state, observer);
                return;
            }
            chain_batch(problem, state, work, observer, proposal_idx);
        }
        Phase::LocalSearch => local_search_batch(problem, state, work, observer),
    }
}

/// Whether `n` more evaluations fit in the budget; stops the run otherwise.
fn budget_allows(state: &mut EfficientState, n: usize) -> bool {
    let fits = state
        .config
        .max_evaluations
        .is_none_or(|budget| state.stats.n_evaluations + n as u64 <= budget);
    if !fits {
        state.phase = Phase::Finished(StopReason::EvaluationBudget);
    }
    fits
}

/// Uniform points, at the start and at each restart.
fn start_batch<P, O>(
    problem: &P,
    state: &mut EfficientState,
    work: &mut Work<P::Error>,
    observer: &mut O,
) where
    P: Problem + ?Sized,
    O: Observer<P::Error> + ?Sized,
{
    if state.config.max_iterations.is_some_and(|max| state.iteration_idx >= max) {
        state.phase = Phase::Finished(StopReason::MaxIterations);
        return;
    }
    let n = state.config.batch_size;
    if !budget_allows(state, n) {
        return;
    }
    let dim = state.bounds.dim();
    for row in work.candidates[..n * dim].chunks_exact_mut(dim) {
        for (j, x) in row.iter_mut().enumerate() {
            *x = state.bounds.from_unit(j, uniform01(&mut state.rng));
        }
    }
    work.n_rows = n;
    evaluate(problem, state, work);
    let mut chosen: Option<(usize, f64)> = None;
    for row_idx in 0..n {
        if let Some(value) = take_valid(state, work, row_idx, observer)
            && chosen.is_none_or(|(_, best)| value < best)
        {
            chosen = Some((row_idx, value));
        }
    }
    if let Some((row_idx, value)) = chosen {
        let row = &work.candidates[row_idx * dim..(row_idx + 1) * dim];
        state.current_x.copy_from_slice(row);
        state.current_value = value;
        if value < state.best_value {
            update_best(state, row, row_idx, value, observer);
        }
        state.restart_iteration = 0;
        begin_iteration(state);
    } else {
        // No valid point: the batch counts as an iteration so that the limit still applies.
        state.iteration_idx += 1;
    }
    after_batch(state, observer);
}

/// Starts iteration i of the current restart (or restarts when T(i) is too cold).
fn begin_iteration(state: &mut EfficientState) {
    if state.config.max_iterations.is_some_and(|max| state.iteration_idx >= max) {
        state.phase = Phase::Finished(StopReason::MaxIterations);
        return;
    }
    let t = temperature(&state.config, state.restart_iteration);
    state.temperature = t;
    if t < state.config.restart_temperature_ratio * state.config.initial_temperature {
        state.n_restarts += 1;
        state.current_value = f64::INFINITY;
        state.phase = Phase::Start;
        return;
    }
    state.chain_improved = state.restart_iteration == 0;
    state.iteration_accepted = 0;
    state.iteration_local_evaluations = 0;
    state.phase = Phase::Chain { proposal_idx: 0 };
}

/// One batch of Markov-chain proposals from the current point, then acceptance in row order.
fn chain_batch<P, O>(
    problem: &P,
    state: &mut EfficientState,
    work: &mut Work<P::Error>,
    observer: &mut O,
    proposal_idx: usize,
) where
    P: Problem + ?Sized,
    O: Observer<P::Error> + ?Sized,
{
    let dim = state.bounds.dim();
    let n_global = state.config.global_moves(dim);
    let n = state.config.batch_size.min(n_global + dim - proposal_idx);
    if !budget_allows(state, n) {
        return;
    }
    let (t, sigma) = match work.schedule_at {
        Some((i, t, sigma)) if i == state.restart_iteration => (t, sigma),
        _ => {
            let t = state.temperature;
            let sigma = work.visiting.sigma(t);
            work.schedule_at = Some((state.restart_iteration, t, sigma));
            (t, sigma)
        }
    };
    if proposal_idx == 0 {
        // The chain's visits, drawn together: independent draws in one loop overlap in the
        // pipeline, where one draw per batch would wait on its own latency.
        let visits = &mut state.chain_visits;
        visits.resize((n_global + 1) * dim, 0.0);
        for g in 0..n_global {
            work.visiting.draw_vector(&mut state.rng, sigma, &mut visits[g * dim..(g + 1) * dim]);
        }
        for v in &mut visits[n_global * dim..] {
            *v = work.visiting.draw(&mut state.rng, sigma);
        }
    }
    let scale = state.config.visiting_scale;
    let visits = &state.chain_visits;
    for (k, row) in work.candidates[..n * dim].chunks_exact_mut(dim).enumerate() {
        row.copy_from_slice(&state.current_x);
        let proposal = proposal_idx + k;
        if proposal < n_global {
            for j in 0..dim {
                let v = visits[proposal * dim + j];
                row[j] = fold(&state.bounds, j, row[j] + scale * state.bounds.width(j) * v);
            }
        } else {
            let j = proposal - n_global;
            let v = visits[n_global * dim + j];
            row[j] = fold(&state.bounds, j, row[j] + scale * state.bounds.width(j) * v);
        }
    }
    work.n_rows = n;
    evaluate(problem, state, work);
    let q_a = state.config.acceptance_parameter;
    let acceptance_temperature = t / (schedule_index(&state.config, state.restart_iteration) + 1.0);
    // (1 − q_a)/T_a once per batch: a multiplication per trial instead of a division.
    let acceptance_factor = (1.0 - q_a) / acceptance_temperature;
    for row_idx in 0..n {
        let Some(value) = take_valid(state, work, row_idx, observer) else {
            continue;
        };
        // Downhill is accepted; uphill with probability base^(1/(1−q_a)), zero when base ≤ 0
        // (then no uniform is drawn). The draws' fast ln and exp suffice for a probability.
        let accept = value < state.current_value || {
            let base = 1.0 - acceptance_factor * (value - state.current_value);
            base >= f64::MIN_POSITIVE
                && accept_uphill(uniform01(&mut state.rng), base, q_a, &work.visiting.math)
        };
        if accept {
            let row = &work.candidates[row_idx * dim..(row_idx + 1) * dim];
            state.current_x.copy_from_slice(row);
            state.current_value = value;
            state.iteration_accepted += 1;
            if value < state.best_value {
                update_best(state, row, row_idx, value, observer);
                state.chain_improved = true;
            }
        }
    }
    state.phase = Phase::Chain { proposal_idx: proposal_idx + n };
    after_batch(state, observer);
}

/// After the chain: a local search if the best improved, else the end of the iteration.
fn end_chain<O, E>(state: &mut EfficientState, observer: &mut O)
where
    O: Observer<E> + ?Sized,
{
    if let Some(ls) = state.config.local_search
        && state.chain_improved
        && state.best_value.is_finite()
    {
        let dim = state.bounds.dim();
        state.local_search = Some(LocalSearch {
            x: state.best_x.clone(),
            value: state.best_value,
            steps: (0..dim).map(|j| ls.initial_step * state.bounds.width(j)).collect(),
            cursor: 0,
            sweeps: 0,
            sweep_start_value: state.best_value,
            combined: vec![0.0; dim],
            combined_pending: false,
            moves: Vec::with_capacity(state.config.batch_size.div_ceil(2)),
            group_first: 0,
            evaluations: 0,
        });
        state.n_local_searches += 1;
        state.phase = Phase::LocalSearch;
        return;
    }
    end_iteration(state, observer);
}

/// Records the iteration, checks stagnation, offers a checkpoint and starts the next one.
fn end_iteration<O, E>(state: &mut EfficientState, observer: &mut O)
where
    O: Observer<E> + ?Sized,
{
    if record_iteration(state, observer).is_break() {
        state.phase = Phase::Finished(StopReason::Observer);
        return;
    }
    state.iteration_idx += 1;
    state.restart_iteration += 1;
    if let Some(stagnation) = state.config.stagnation {
        if stagnation.is_improvement(state.stagnation_reference, state.best_value) {
            state.stagnation_reference = state.best_value;
            state.iterations_without_improvement = 0;
        } else {
            state.iterations_without_improvement += 1;
            if state.iterations_without_improvement >= stagnation.levels {
                state.phase = Phase::Finished(StopReason::Stagnation);
                return;
            }
        }
    }
    begin_iteration(state);
    if !state.is_finished() && observer.on_efficient_checkpoint(state).is_break() {
        state.phase = Phase::Finished(StopReason::Observer);
    }
}

fn record_iteration<O, E>(state: &mut EfficientState, observer: &mut O) -> ControlFlow<()>
where
    O: Observer<E> + ?Sized,
{
    let record = IterationRecord {
        iteration_idx: state.iteration_idx,
        restart_idx: state.n_restarts,
        temperature: state.temperature,
        n_evaluations: state.stats.n_evaluations,
        current_value: state.current_value,
        best_value: state.best_value,
        n_accepted: state.iteration_accepted,
        n_local_search_evaluations: state.iteration_local_evaluations,
    };
    let flow = observer.on_iteration(&record);
    state.history.push(record);
    flow
}

/// One batch of the local search: a poll of a coordinate group, or the group's combined point.
fn local_search_batch<P, O>(
    problem: &P,
    state: &mut EfficientState,
    work: &mut Work<P::Error>,
    observer: &mut O,
) where
    P: Problem + ?Sized,
    O: Observer<P::Error> + ?Sized,
{
    let Some(mut ls) = state.local_search.take() else {
        end_iteration(state, observer);
        return;
    };
    let Some(ls_config) = state.config.local_search else {
        end_iteration(state, observer);
        return;
    };
    let dim = state.bounds.dim();
    if ls.combined_pending {
        // Evaluate the combined point of the last group.
        if !budget_allows(state, 1) {
            state.local_search = Some(ls);
            return;
        }
        ls.combined_pending = false;
        work.candidates[..dim].copy_from_slice(&ls.combined);
        work.n_rows = 1;
        evaluate(problem, state, work);
        ls.evaluations += 1;
        let moved = match take_valid(state, work, 0, observer) {
            Some(value) if value < ls.value => {
                ls.x.copy_from_slice(&ls.combined);
                ls.value = value;
                if value < state.best_value {
                    update_best(state, &ls.combined, 0, value, observer);
                }
                true
            }
            _ => false,
        };
        let first = ls.group_first;
        for (k, &(delta, parabola)) in ls.moves.iter().enumerate() {
            let j = first + k;
            let h = ls.steps[j];
            ls.steps[j] = if moved && delta != 0.0 {
                if parabola { delta.abs().clamp(h / 8.0, 2.0 * h) } else { 2.0 * h }
            } else if delta != 0.0 {
                h / 2.0
            } else {
                h / 4.0
            }
            .min(state.bounds.width(j));
        }
        state.local_search = Some(ls);
        local_search_progress(state, observer, &ls_config);
        after_batch(state, observer);
        return;
    }
    // A poll of the next group of coordinates.
    let group = state.config.batch_size.div_ceil(2).min(dim - ls.cursor);
    let first = ls.cursor;
    let offsets = &mut work.offsets;
    offsets.clear();
    let mut n = 0;
    for j in first..first + group {
        let x = ls.x[j];
        let h = ls.steps[j];
        let minus = state.bounds.clamp(j, x - h) - x;
        let plus = state.bounds.clamp(j, x + h) - x;
        offsets.push((minus, plus));
        n += usize::from(minus != 0.0) + usize::from(plus != 0.0);
    }
    if n > 0 && !budget_allows(state, n) {
        state.local_search = Some(ls);
        return;
    }
    let mut row_idx = 0;
    for (k, &(minus, plus)) in work.offsets.iter().enumerate() {
        let j = first + k;
        for offset in [minus, plus] {
            if offset != 0.0 {
                let row = &mut work.candidates[row_idx * dim..(row_idx + 1) * dim];
                row.copy_from_slice(&ls.x);
                row[j] = state.bounds.clamp(j, ls.x[j] + offset);
                row_idx += 1;
            }
        }
    }
    work.n_rows = n;
    if n > 0 {
        evaluate(problem, state, work);
        ls.evaluations += n as u64;
    }
    // Per coordinate: the values at its offsets, the parabola step, the best single poll.
    let f0 = ls.value;
    let mut best_single: Option<(usize, f64)> = None;
    ls.moves.clear();
    let mut row_idx = 0;
    for k in 0..group {
        let (minus, plus) = work.offsets[k];
        let j = first + k;
        let mut values = [f0, f0];
        for (slot, offset) in [minus, plus].into_iter().enumerate() {
            if offset != 0.0 {
                values[slot] = take_valid(state, work, row_idx, observer).unwrap_or(f64::INFINITY);
                if values[slot] < f0 && best_single.is_none_or(|(_, best)| values[slot] < best) {
                    best_single = Some((row_idx, values[slot]));
                }
                row_idx += 1;
            }
        }
        let (f_minus, f_plus) = (values[0], values[1]);
        let h = ls.steps[j];
        let mut delta = 0.0;
        let mut parabola = false;
        if minus != 0.0 && plus != 0.0 && f_minus.is_finite() && f_plus.is_finite() {
            // Vertex of the parabola through (minus, f−), (0, f0), (plus, f+) in Newton form:
            // q(t) = f− + s₋(t − minus) + c(t − minus)t, q′(t) = 0 at t = minus/2 − s₋/(2c).
            let slope_minus = (f0 - f_minus) / -minus;
            let slope_plus = (f_plus - f0) / plus;
            let curvature = (slope_plus - slope_minus) / (plus - minus);
            if curvature > 0.0 {
                let t = (0.5 * minus - slope_minus / (2.0 * curvature)).clamp(-4.0 * h, 4.0 * h);
                delta = state.bounds.clamp(j, ls.x[j] + t) - ls.x[j];
                parabola = true;
            }
        }
        if !parabola {
            let best = f_minus.min(f_plus);
            if best < f0 {
                delta = if f_minus <= f_plus { minus } else { plus };
            }
        }
        ls.moves.push((delta, parabola));
    }
    // The best poll becomes the base now; the combined point is tried next.
    ls.combined.copy_from_slice(&ls.x);
    if let Some((row_idx, value)) = best_single {
        let row = &work.candidates[row_idx * dim..(row_idx + 1) * dim];
        ls.x.copy_from_slice(row);
        ls.value = value;
        if value < state.best_value {
            update_best(state, row, row_idx, value, observer);
        }
    }
    let mut n_moved = 0;
    for (k, &(delta, _)) in ls.moves.iter().enumerate() {
        let j = first + k;
        if delta != 0.0 {
            ls.combined[j] = state.bounds.clamp(j, ls.combined[j] + delta);
            n_moved += 1;
        }
    }
    ls.cursor += group;
    ls.group_first = first;
    if n_moved > 0 && ls.combined != ls.x {
        ls.combined_pending = true;
    } else {
        // Nothing new to evaluate: adapt the steps from the polls alone.
        for (k, &(delta, _)) in ls.moves.iter().enumerate() {
            let j = first + k;
            let h = ls.steps[j];
            ls.steps[j] = if delta != 0.0 { 2.0 * h } else { h / 4.0 }.min(state.bounds.width(j));
        }
        state.local_search = Some(ls);
        local_search_progress(state, observer, &ls_config);
        after_batch(state, observer);
        return;
    }
    state.local_search = Some(ls);
    after_batch(state, observer);
}

/// After a group: end of sweep and end of search checks.
fn local_search_progress<O, E>(
    state: &mut EfficientState,
    observer: &mut O,
    ls_config: &LocalSearchConfig,
) where
    O: Observer<E> + ?Sized,
{
    let dim = state.bounds.dim();
    let Some(ls) = state.local_search.as_mut() else {
        return;
    };
    if ls.cursor < dim {
        return;
    }
    ls.cursor = 0;
    ls.sweeps += 1;
    let gain = ls.sweep_start_value - ls.value;
    ls.sweep_start_value = ls.value;
    let converged = gain <= ls_config.tolerance * (1.0 + ls.value.abs())
        || ls
            .steps
            .iter()
            .enumerate()
            .all(|(j, &h)| h < ls_config.min_step * state.bounds.width(j))
        || ls.sweeps >= ls_config.max_sweeps;
    if converged {
        let Some(ls) = state.local_search.take() else {
            return;
        };
        state.n_local_search_evaluations += ls.evaluations;
        state.iteration_local_evaluations += ls.evaluations;
        if ls.value < state.current_value {
            state.current_x.copy_from_slice(&ls.x);
            state.current_value = ls.value;
        }
        end_iteration(state, observer);
    }
}

/// Bookkeeping after every evaluated batch: the target stop, then the interval checkpoint.
fn after_batch<O, E>(state: &mut EfficientState, observer: &mut O)
where
    O: Observer<E> + ?Sized,
{
    if state.is_finished() {
        return;
    }
    if state.config.target_value.is_some_and(|target| state.best_value <= target) {
        let _ = record_iteration(state, observer);
        state.phase = Phase::Finished(StopReason::TargetReached);
        return;
    }
    if let Some(every) = state.config.checkpoint_every_batches
        && state.stats.n_batches.is_multiple_of(every)
        && observer.on_efficient_checkpoint(state).is_break()
    {
        state.phase = Phase::Finished(StopReason::Observer);
    }
}

fn evaluate<P: Problem + ?Sized>(
    problem: &P,
    state: &mut EfficientState,
    work: &mut Work<P::Error>,
) {
    let dim = state.bounds.dim();
    let n = work.n_rows;
    work.evaluator.evaluate(problem, &work.candidates[..n * dim], &mut work.results[..n]);
    state.stats.n_evaluations += n as u64;
    state.stats.n_batches += 1;
}

/// Takes the result of row `row_idx`; reports and counts it if invalid.
fn take_valid<O, E>(
    state: &mut EfficientState,
    work: &mut Work<E>,
    row_idx: usize,
    observer: &mut O,
) -> Option<f64>
where
    O: Observer<E> + ?Sized,
{
    let failure = match std::mem::replace(&mut work.results[row_idx], Ok(f64::NAN)) {
        Ok(value) if value.is_finite() => return Some(value),
        Ok(value) => {
            state.stats.n_non_finite += 1;
            Failure::NonFinite(value)
        }
        Err(err) => {
            state.stats.n_failed += 1;
            Failure::Error(err)
        }
    };
    let dim = state.bounds.dim();
    observer.on_invalid(InvalidPoint {
        n_evaluations: state.stats.n_evaluations,
        source_idx: row_idx,
        x: &work.candidates[row_idx * dim..(row_idx + 1) * dim],
        failure,
    });
    None
}

/// Makes `x` (row `source_idx` of the last batch) with `value` the overall best.
fn update_best<O, E>(
    state: &mut EfficientState,
    x: &[f64],
    source_idx: usize,
    value: f64,
    observer: &mut O,
) where
    O: Observer<E> + ?Sized,
{
    state.best_x.copy_from_slice(x);
    state.best_value = value;
    state.best_found_at = state.stats.n_evaluations;
    observer.on_new_best(NewBest {
        n_evaluations: state.stats.n_evaluations,
        source_idx,
        value,
        x: &state.best_x,
    });
}

fn finish(state: EfficientState) -> Result<EfficientReport, AnnealError> {
    let Phase::Finished(stop_reason) = state.phase else {
        return Err(AnnealError::CorruptCheckpoint { field: "phase" });
    };
    let running = state.local_search.as_ref().map_or(0, |ls| ls.evaluations);
    if !state.best_value.is_finite() {
        return Err(AnnealError::NoValidEvaluation { n_evaluations: state.stats.n_evaluations });
    }
    Ok(EfficientReport {
        best_value: state.best_value,
        best_x: state.best_x,
        stop_reason,
        stats: state.stats,
        best_found_at: state.best_found_at,
        n_iterations: state.iteration_idx,
        n_restarts: state.n_restarts,
        n_local_searches: state.n_local_searches,
        n_local_search_evaluations: state.n_local_search_evaluations + running,
        history: state.history,
    })
}
