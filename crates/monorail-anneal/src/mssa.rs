//! Multi-start parallel simulated annealing (paper Eqs. 53–72) as a resumable state machine.
//!
//! All n chains advance in lockstep: one trial proposes one candidate per chain (Eq. 58), the
//! batch is evaluated at once (Eq. 61), then each chain applies the Metropolis rule (Eqs. 62–69)
//! with its own RNG stream, in chain order. The complete state lives in [`MssaState`], so a run
//! can stop at any batch boundary and resume bit-identically.

use std::ops::ControlFlow;

use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::{
    bounds::Bounds,
    config::{
        Boundary, FinalTemperature, InitialTemperature, MssaConfig, Neighbourhood, StepConfig,
        StepDistribution,
    },
    error::AnnealError,
    observer::{InvalidPoint, NewBest, Observer},
    problem::{Evaluator, Failure, Problem},
    report::{ChainLevelRecord, ChainReport, EvaluationStats, LevelRecord, MssaReport, StopReason},
    rng::{chain_streams, index, standard_cauchy, standard_normal, uniform01},
    starts::draw_starts,
};

/// Version of the checkpoint layout; [`resume`] rejects other versions.
const STATE_VERSION: u32 = 1;

/// One chain: its stream, current point sc / EC and best point sb / EB (Eqs. 55–57).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ChainState {
    rng: Xoshiro256PlusPlus,
    current_x: Vec<f64>,
    #[serde(with = "crate::serde_float")]
    current_value: f64,
    best_x: Vec<f64>,
    #[serde(with = "crate::serde_float")]
    best_value: f64,
    level_trials: u32,
    level_accepted: u32,
    level_invalid: u32,
}

/// Where the run is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
enum Phase {
    /// Starting points not yet evaluated.
    Start,
    /// Probing moves for T_i; `round` batches done.
    Probe { round: u32 },
    /// Annealing at `level_idx`, `trial_idx` trials of the level done.
    Anneal,
    /// Stopped.
    Finished(StopReason),
}

/// The complete, serialisable state of an MSSA run: configuration, box, chain streams and
/// points, counters, history. Offered to [`Observer::on_checkpoint`]; pass it to [`resume`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MssaState {
    version: u32,
    config: MssaConfig,
    bounds: Bounds,
    phase: Phase,
    chains: Vec<ChainState>,
    stats: EvaluationStats,
    history: Vec<LevelRecord>,
    initial_temperature: Option<f64>,
    final_temperature: Option<f64>,
    temperature: f64,
    level_idx: u32,
    trial_idx: u32,
    probe_uphill_sum: f64,
    probe_uphill_count: u64,
    #[serde(with = "crate::serde_float")]
    best_value: f64,
    best_chain: usize,
    #[serde(with = "crate::serde_float")]
    stagnation_reference: f64,
    levels_without_improvement: u32,
}

impl MssaState {
    /// A fresh state for `config` on `bounds` (validated).
    pub fn new(bounds: &Bounds, config: &MssaConfig) -> Result<Self, AnnealError> {
        let dim = bounds.dim();
        config.validate(dim)?;
        let chains = chain_streams(config.seed, config.stream_offset, config.n_starts)
            .into_iter()
            .map(|rng| ChainState {
                rng,
                current_x: vec![0.0; dim],
                current_value: f64::INFINITY,
                best_x: vec![0.0; dim],
                best_value: f64::INFINITY,
                level_trials: 0,
                level_accepted: 0,
                level_invalid: 0,
            })
            .collect();
        let (initial_temperature, temperature) = match config.initial_temperature {
            InitialTemperature::Fixed(t) => (Some(t), t),
            InitialTemperature::FromAcceptance { .. } => (None, 0.0),
        };
        let mut state = Self {
            version: STATE_VERSION,
            config: config.clone(),
            bounds: bounds.clone(),
            phase: Phase::Start,
            chains,
            stats: EvaluationStats::default(),
            history: Vec::new(),
            initial_temperature,
            final_temperature: None,
            temperature,
            level_idx: 0,
            trial_idx: 0,
            probe_uphill_sum: 0.0,
            probe_uphill_count: 0,
            best_value: f64::INFINITY,
            best_chain: 0,
            stagnation_reference: f64::INFINITY,
            levels_without_improvement: 0,
        };
        state.final_temperature = initial_temperature.map(|t_i| state.final_from_initial(t_i));
        Ok(state)
    }

    /// The run's configuration.
    pub fn config(&self) -> &MssaConfig {
        &self.config
    }

    /// Work counters so far.
    pub fn stats(&self) -> EvaluationStats {
        self.stats
    }

    /// Completed (and, at the end, partial) temperature levels so far.
    pub fn history(&self) -> &[LevelRecord] {
        &self.history
    }

    /// Index of the current temperature level.
    pub fn level_idx(&self) -> u32 {
        self.level_idx
    }

    /// Trials done in the current level.
    pub fn trial_idx(&self) -> u32 {
        self.trial_idx
    }

    /// Current temperature (0 before T_i is known).
    pub fn temperature(&self) -> f64 {
        self.temperature
    }

    /// Overall best value so far (+∞ before any valid evaluation).
    pub fn best_value(&self) -> f64 {
        self.best_value
    }

    /// Whether the run has stopped.
    pub fn is_finished(&self) -> bool {
        matches!(self.phase, Phase::Finished(_))
    }

    fn final_from_initial(&self, t_i: f64) -> f64 {
        match self.config.final_temperature {
            FinalTemperature::Fixed(t) => t,
            FinalTemperature::RelativeToInitial(ratio) => ratio * t_i,
        }
    }

    /// Checks a state read from a checkpoint against the problem's box: versions, lengths,
    /// ranges, counters and the chain streams (the check [`resume`] makes); the error names the
    /// first bad field.
    pub fn validate(&self, bounds: &Bounds) -> Result<(), AnnealError> {
        self.check_against(bounds)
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
        let dim = bounds.dim();
        self.config.validate(dim)?;
        if self.chains.len() != self.config.n_starts {
            return Err(AnnealError::CorruptCheckpoint { field: "chains" });
        }
        let corrupt = |field| Err(AnnealError::CorruptCheckpoint { field });
        // A value is a number or +∞ (not yet evaluated / invalid), never NaN or −∞.
        let value_ok = |v: f64| v.is_finite() || v == f64::INFINITY;
        let started = !matches!(self.phase, Phase::Start);
        for chain in &self.chains {
            if chain.current_x.len() != dim || chain.best_x.len() != dim {
                return corrupt("chains.x");
            }
            // Before the start the points are placeholders; after it every point is in the box.
            if started && !bounds.contains(&chain.current_x) {
                return corrupt("chains.current_x");
            }
            if started && chain.best_value.is_finite() && !bounds.contains(&chain.best_x) {
                return corrupt("chains.best_x");
            }
            if !value_ok(chain.current_value) {
                return corrupt("chains.current_value");
            }
            if !value_ok(chain.best_value) || chain.best_value > chain.current_value {
                return corrupt("chains.best_value");
            }
            if chain.level_accepted > chain.level_trials || chain.level_invalid > chain.level_trials
            {
                return corrupt("chains.level_trials");
            }
            if crate::rng::is_stuck(&chain.rng) {
                return corrupt("chains.rng");
            }
        }
        if self.best_chain >= self.chains.len() {
            return corrupt("best_chain");
        }
        if !value_ok(self.best_value) || self.chains.iter().any(|c| c.best_value < self.best_value)
        {
            return corrupt("best_value");
        }
        if let Some(n_levels) = self.config.n_levels()
            && u64::from(self.level_idx) > n_levels
        {
            return corrupt("level_idx");
        }
        if self.trial_idx > self.config.trials_per_level {
            return corrupt("trial_idx");
        }
        if self.history.len() > self.level_idx as usize + 1 {
            return corrupt("history");
        }
        if !(self.temperature.is_finite() && self.temperature >= 0.0) {
            return corrupt("temperature");
        }
        if matches!(self.phase, Phase::Anneal)
            && !(self.temperature.is_finite() && self.temperature > 0.0)
        {
            return Err(AnnealError::CorruptCheckpoint { field: "temperature" });
        }
        Ok(())
    }
}

/// Minimises `problem` with multi-start parallel simulated annealing (n = 1: plain SA).
///
/// Returns the best valid point over all chains (Eqs. 70–72) with the full history, or
/// [`AnnealError::NoValidEvaluation`] if every evaluation was invalid.
pub fn minimise<P, O>(
    problem: &P,
    config: &MssaConfig,
    observer: &mut O,
) -> Result<MssaReport, AnnealError>
where
    P: Problem + ?Sized,
    O: Observer<P::Error> + ?Sized,
{
    let state = MssaState::new(problem.bounds(), config)?;
    resume(problem, state, observer)
}

/// Continues a run from a checkpoint. The continuation is bit-identical to the uninterrupted
/// run (same thread count or not). Resuming a finished state returns its report.
pub fn resume<P, O>(
    problem: &P,
    mut state: MssaState,
    observer: &mut O,
) -> Result<MssaReport, AnnealError>
where
    P: Problem + ?Sized,
    O: Observer<P::Error> + ?Sized,
{
    state.check_against(problem.bounds())?;
    let n = state.chains.len();
    let dim = state.bounds.dim();
    let mut work = Work {
        candidates: vec![0.0; n * dim],
        results: (0..n).map(|_| Ok(f64::NAN)).collect(),
        evaluator: Evaluator::new(state.config.parallelism)?,
        scale_at: (f64::NAN, f64::NAN),
    };
    while !state.is_finished() {
        step(problem, &mut state, &mut work, observer)?;
    }
    finish(state)
}

/// Scratch buffers of a run, allocated once.
struct Work<E> {
    candidates: Vec<f64>,
    results: Vec<Result<f64, E>>,
    evaluator: Evaluator,
    /// (temperature, σ(temperature)) of the last trial.
    scale_at: (f64, f64),
}

/// Advances the state by one batch (or one bookkeeping transition).
fn step<P, O>(
    problem: &P,
    state: &mut MssaState,
    work: &mut Work<P::Error>,
    observer: &mut O,
) -> Result<(), AnnealError>
where
    P: Problem + ?Sized,
    O: Observer<P::Error> + ?Sized,
{
    match state.phase {
        Phase::Finished(_) => Ok(()),
        Phase::Start => {
            {
                let mut rngs: Vec<&mut Xoshiro256PlusPlus> =
                    state.chains.iter_mut().map(|c| &mut c.rng).collect();
                draw_starts(
                    state.config.starts,
                    &state.bounds,
                    state.config.seed,
                    &mut rngs,
                    &mut work.candidates,
                )?;
            }
            evaluate(problem, state, work);
            let dim = state.bounds.dim();
            for chain_idx in 0..state.chains.len() {
                let row = &work.candidates[chain_idx * dim..(chain_idx + 1) * dim];
                let chain = &mut state.chains[chain_idx];
                chain.current_x.copy_from_slice(row);
                chain.best_x.copy_from_slice(row);
                // Eq. (57): EC = ob(sc); EC = EB = +∞ for an invalid start.
                if let Some(value) = take_valid(state, work, chain_idx, observer) {
                    let chain = &mut state.chains[chain_idx];
                    chain.current_value = value;
                    chain.best_value = value;
                    update_global_best(state, chain_idx, value, observer);
                }
            }
            state.phase = match state.config.initial_temperature {
                InitialTemperature::Fixed(_) => Phase::Anneal,
                InitialTemperature::FromAcceptance { .. } => Phase::Probe { round: 0 },
            };
            after_batch(state, observer);
            Ok(())
        }
        Phase::Probe { round } => {
            let InitialTemperature::FromAcceptance { acceptance_ratio, trials_per_chain } =
                state.config.initial_temperature
            else {
                return Err(AnnealError::CorruptCheckpoint { field: "phase" });
            };
            if round >= trials_per_chain {
                // Kirkpatrick's rule: χ₀ = exp(−mean ΔE⁺ / T_i).
                let t_i = if state.probe_uphill_count > 0 {
                    let mean = state.probe_uphill_sum / state.probe_uphill_count as f64;
                    let t = mean / -acceptance_ratio.ln();
                    if t.is_finite() && t > 0.0 { t } else { 1.0 }
                } else {
                    1.0
                };
                state.initial_temperature = Some(t_i);
                state.final_temperature = Some(state.final_from_initial(t_i));
                state.temperature = t_i;
                state.phase = Phase::Anneal;
                return Ok(());
            }
            if !budget_allows(state) {
                state.phase = Phase::Finished(StopReason::EvaluationBudget);
                return Ok(());
            }
            let scale = state.config.step.initial_scale.max(state.config.step.min_scale);
            propose_all(state, &mut work.candidates, scale);
            evaluate(problem, state, work);
            let dim = state.bounds.dim();
            for chain_idx in 0..state.chains.len() {
                if let Some(value) = take_valid(state, work, chain_idx, observer) {
                    let chain = &mut state.chains[chain_idx];
                    let row = &work.candidates[chain_idx * dim..(chain_idx + 1) * dim];
                    if chain.current_value == f64::INFINITY {
                        // A chain with an invalid start adopts its first valid point.
                        chain.current_x.copy_from_slice(row);
                        chain.current_value = value;
                    } else if value > chain.current_value {
                        state.probe_uphill_sum += value - chain.current_value;
                        state.probe_uphill_count += 1;
                    }
                    if value < chain.best_value {
                        chain.best_value = value;
                        chain.best_x.copy_from_slice(row);
                        update_global_best(state, chain_idx, value, observer);
                    }
                }
            }
            state.phase = Phase::Probe { round: round + 1 };
            after_batch(state, observer);
            Ok(())
        }
        Phase::Anneal => {
            let t_e = state.final_temperature.unwrap_or(0.0);
            if state.trial_idx == 0 && state.temperature < t_e {
                state.phase = Phase::Finished(StopReason::FinalTemperature);
                return Ok(());
            }
            if state.trial_idx >= state.config.trials_per_level {
                end_level(state, observer);
                return Ok(());
            }
            if !budget_allows(state) {
                state.phase = Phase::Finished(StopReason::EvaluationBudget);
                return Ok(());
            }
            anneal_trial(problem, state, work, observer);
            Ok(())
        }
    }
}

/// One lockstep trial at the current temperature: propose, evaluate, accept (Eqs. 58–69).
fn anneal_trial<P, O>(
    problem: &P,
    state: &mut MssaState,
    work: &mut Work<P::Error>,
    observer: &mut O,
) where
    P: Problem + ?Sized,
    O: Observer<P::Error> + ?Sized,
{
    let t_i = state.initial_temperature.unwrap_or(state.temperature);
    let temperature = state.temperature;
    // σ(T) is constant within a level: recompute it (a `powf`) only when T changes.
    if work.scale_at.0.to_bits() != temperature.to_bits() {
        work.scale_at = (temperature, state.config.step.scale(temperature, t_i));
    }
    let scale = work.scale_at.1;
    propose_all(state, &mut work.candidates, scale);
    evaluate(problem, state, work);
    let dim = state.bounds.dim();
    for chain_idx in 0..state.chains.len() {
        state.chains[chain_idx].level_trials += 1;
        let Some(value) = take_valid(state, work, chain_idx, observer) else {
            state.chains[chain_idx].level_invalid += 1;
            continue;
        };
        let chain = &mut state.chains[chain_idx];
        // Eq. (62): downhill (or equal) is always accepted; Eq. (66): uphill if R < e^(−ΔE/T).
        let accept = value <= chain.current_value || {
            let r = uniform01(&mut chain.rng);
            r < (-(value - chain.current_value) / temperature).exp()
        };
        if !accept {
            continue; // Eq. (69): sn = sc.
        }
        let row = &work.candidates[chain_idx * dim..(chain_idx + 1) * dim];
        chain.current_x.copy_from_slice(row); // Eqs. (63), (68).
        chain.current_value = value; // Eqs. (62), (67).
        chain.level_accepted += 1;
        if value < chain.best_value {
            chain.best_value = value; // Eq. (64).
            chain.best_x.copy_from_slice(row); // Eq. (65).
            update_global_best(state, chain_idx, value, observer);
        }
    }
    state.trial_idx += 1;
    after_batch(state, observer);
}

/// Closes a level: history, observer, stagnation, cooling, checkpoint.
fn end_level<O, E>(state: &mut MssaState, observer: &mut O)
where
    O: Observer<E> + ?Sized,
{
    if record_level(state, observer).is_break() {
        state.phase = Phase::Finished(StopReason::Observer);
        return;
    }
    if let Some(stagnation) = state.config.stagnation {
        if stagnation.is_improvement(state.stagnation_reference, state.best_value) {
            state.stagnation_reference = state.best_value;
            state.levels_without_improvement = 0;
        } else {
            state.levels_without_improvement += 1;
            if state.levels_without_improvement >= stagnation.levels {
                state.phase = Phase::Finished(StopReason::Stagnation);
                return;
            }
        }
    }
    state.temperature *= state.config.cooling_factor;
    state.level_idx += 1;
    state.trial_idx = 0;
    if state.temperature < state.final_temperature.unwrap_or(0.0) {
        state.phase = Phase::Finished(StopReason::FinalTemperature);
        return;
    }
    if observer.on_checkpoint(state).is_break() {
        state.phase = Phase::Finished(StopReason::Observer);
    }
}

/// Appends the current level (if it has trials) to the history and resets the level counters.
fn record_level<O, E>(state: &mut MssaState, observer: &mut O) -> ControlFlow<()>
where
    O: Observer<E> + ?Sized,
{
    if state.trial_idx == 0 {
        return ControlFlow::Continue(());
    }
    let t_i = state.initial_temperature.unwrap_or(state.temperature);
    let chains = state
        .chains
        .iter_mut()
        .map(|chain| {
            let record = ChainLevelRecord {
                current_value: chain.current_value,
                best_value: chain.best_value,
                current_x: chain.current_x.clone(),
                n_trials: chain.level_trials,
                n_accepted: chain.level_accepted,
                n_invalid: chain.level_invalid,
                acceptance_ratio: f64::from(chain.level_accepted)
                    / f64::from(chain.level_trials.max(1)),
            };
            chain.level_trials = 0;
            chain.level_accepted = 0;
            chain.level_invalid = 0;
            record
        })
        .collect();
    let record = LevelRecord {
        level_idx: state.level_idx,
        temperature: state.temperature,
        step_scale: state.config.step.scale(state.temperature, t_i),
        n_evaluations: state.stats.n_evaluations,
        best_value: state.best_value,
        chains,
    };
    let flow = observer.on_level(&record);
    state.history.push(record);
    flow
}

/// Bookkeeping after every evaluated batch: the target stop, then the interval checkpoint.
fn after_batch<O, E>(state: &mut MssaState, observer: &mut O)
where
    O: Observer<E> + ?Sized,
{
    if state.config.target_value.is_some_and(|target| state.best_value <= target) {
        // The partial level is kept in the history; its flow result no longer matters.
        let _ = record_level(state, observer);
        state.phase = Phase::Finished(StopReason::TargetReached);
        return;
    }
    if let Some(every) = state.config.checkpoint_every_batches
        && state.stats.n_batches.is_multiple_of(every)
        && observer.on_checkpoint(state).is_break()
    {
        state.phase = Phase::Finished(StopReason::Observer);
    }
}

fn budget_allows(state: &MssaState) -> bool {
    state
        .config
        .max_evaluations
        .is_none_or(|budget| state.stats.n_evaluations + state.chains.len() as u64 <= budget)
}

/// Proposes one candidate per chain into `candidates` (Eq. 58) at relative scale `scale`.
fn propose_all(state: &mut MssaState, candidates: &mut [f64], scale: f64) {
    let dim = state.bounds.dim();
    let step = state.config.step;
    for (chain, row) in state.chains.iter_mut().zip(candidates.chunks_exact_mut(dim)) {
        propose(&state.bounds, &step, scale, chain, row);
    }
}

#[inline]
fn propose(
    bounds: &Bounds,
    step: &StepConfig,
    scale: f64,
    chain: &mut ChainState,
    row: &mut [f64],
) {
    let StepConfig { distribution, boundary, neighbourhood, .. } = *step;
    let rng = &mut chain.rng;
    if chain.current_value == f64::INFINITY {
        // No valid point yet (invalid start): a perturbation of an invalid point means little
        // and its steps shrink with T, so the chain re-draws its start (Eq. 53) instead.
        for (j, x) in row.iter_mut().enumerate() {
            *x = bounds.from_unit(j, uniform01(rng));
        }
        return;
    }
    row.copy_from_slice(&chain.current_x);
    let mut perturb = |j: usize, rng: &mut Xoshiro256PlusPlus| {
        let z = match distribution {
            StepDistribution::Cauchy => standard_cauchy(rng),
            StepDistribution::Gaussian => standard_normal(rng),
        };
        let trial = chain.current_x[j] + scale * bounds.width(j) * z;
        row[j] = match boundary {
            Boundary::Reflect => bounds.reflect(j, trial),
            Boundary::Clamp => bounds.clamp(j, trial),
        };
    };
    match neighbourhood {
        Neighbourhood::OneCoordinate => {
            let j = index(rng, bounds.dim());
            perturb(j, rng);
        }
        Neighbourhood::AllCoordinates => {
            for j in 0..bounds.dim() {
                perturb(j, rng);
            }
        }
    }
}

fn evaluate<P: Problem + ?Sized>(problem: &P, state: &mut MssaState, work: &mut Work<P::Error>) {
    work.evaluator.evaluate(problem, &work.candidates, &mut work.results);
    state.stats.n_evaluations += work.results.len() as u64;
    state.stats.n_batches += 1;
}

/// Takes the result of row `chain_idx`; reports and counts it if invalid.
fn take_valid<O, E>(
    state: &mut MssaState,
    work: &mut Work<E>,
    chain_idx: usize,
    observer: &mut O,
) -> Option<f64>
where
    O: Observer<E> + ?Sized,
{
    let failure = match std::mem::replace(&mut work.results[chain_idx], Ok(f64::NAN)) {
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
        source_idx: chain_idx,
        x: &work.candidates[chain_idx * dim..(chain_idx + 1) * dim],
        failure,
    });
    None
}

fn update_global_best<O, E>(state: &mut MssaState, chain_idx: usize, value: f64, observer: &mut O)
where
    O: Observer<E> + ?Sized,
{
    if value < state.best_value {
        state.best_value = value;
        state.best_chain = chain_idx;
        observer.on_new_best(NewBest {
            n_evaluations: state.stats.n_evaluations,
            source_idx: chain_idx,
            value,
            x: &state.chains[chain_idx].best_x,
        });
    }
}

/// Eqs. (70)–(72): the best over chains, lowest chain index on ties.
fn finish(state: MssaState) -> Result<MssaReport, AnnealError> {
    let Phase::Finished(stop_reason) = state.phase else {
        return Err(AnnealError::CorruptCheckpoint { field: "phase" });
    };
    let mut best_chain = None;
    let mut best_value = f64::INFINITY;
    for (chain_idx, chain) in state.chains.iter().enumerate() {
        if chain.best_value < best_value {
            best_value = chain.best_value;
            best_chain = Some(chain_idx);
        }
    }
    let Some(best_chain) = best_chain else {
        return Err(AnnealError::NoValidEvaluation { n_evaluations: state.stats.n_evaluations });
    };
    let best_x = state.chains[best_chain].best_x.clone();
    let chains = state
        .chains
        .into_iter()
        .map(|chain| ChainReport {
            best_value: chain.best_value,
            best_x: chain.best_x,
            current_value: chain.current_value,
            current_x: chain.current_x,
        })
        .collect();
    Ok(MssaReport {
        best_value,
        best_x,
        best_chain,
        chains,
        stop_reason,
        stats: state.stats,
        initial_temperature: state.initial_temperature,
        final_temperature: state.final_temperature,
        history: state.history,
    })
}
