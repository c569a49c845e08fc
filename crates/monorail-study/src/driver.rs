//! The optimise driver, generic over the model: optional Sobol step over the whole parameter
//! list with top-k selection (or a given selection) → the optimiser (the efficient one or
//! MSSA, `[annealing] algorithm`) over the selected correction exponents with the model's
//! objective, every evaluation kept, checkpoints after each temperature level (MSSA) or
//! iteration (efficient), and resume.
//!
//! The model maps a full correction vector x (one exponent per parameter, 0 = the baseline
//! value) to [`Scores`]; the baseline runs happen when the model is built. The driver knows
//! nothing of vehicles, so it is tested on analytic models as well as the real one.
//!
//! Determinism: the annealing and the Sobol step evaluate batches in parallel on the current
//! rayon pool (the caller's `ThreadPool::install`), collect results in index order and record
//! them in that order; the result is bit-identical for any thread count, and a resumed run
//! continues bit-identically.
//!
//! The driver does no I/O. Progress reaches the caller through [`Progress`] (called from the
//! worker threads, hence `Sync`), log lines through `tracing`, and checkpoints through a
//! [`CheckpointSink`] that the caller writes wherever it likes.

use std::{ops::ControlFlow, sync::Mutex};

use monorail_anneal as anneal;
use monorail_sensitivity as sensitivity;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{
    config::{AlgorithmChoice, AnnealingConfig, SelectionConfig, SelectionMethod},
    error::StudyError,
    evaluations::{EvaluationRecord, Scores, Stage},
};

/// Receives the progress of a driver run; every method has a no-op default. Called from the
/// rayon worker threads during a batch, so implementations must be `Sync`.
pub trait Progress: Sync {
    /// A stage begins: `n_total` evaluations planned, `n_done` of them already done (resume).
    fn begin(&self, stage: Stage, n_total: u64, n_done: u64) {
        let _ = (stage, n_total, n_done);
    }
    /// One evaluation of `stage` finished.
    fn advance(&self, stage: Stage) {
        let _ = stage;
    }
    /// A status line for `stage` (the best value so far).
    fn message(&self, stage: Stage, text: &str) {
        let _ = (stage, text);
    }
    /// `stage` ended: `completed` false when it stopped early (resumably).
    fn end(&self, stage: Stage, completed: bool, text: &str) {
        let _ = (stage, completed, text);
    }
}

/// The progress receiver that ignores everything.
impl Progress for () {}

/// The complete state of either optimiser, as a checkpoint stores it.
// One value per run, moved a handful of times: boxing the larger variant would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "algorithm", content = "state", rename_all = "snake_case")]
pub enum OptimiserState {
    /// The efficient optimiser's state.
    Efficient(anneal::EfficientState),
    /// MSSA's state.
    Mssa(anneal::MssaState),
}

impl OptimiserState {
    /// Which optimiser the state belongs to.
    pub fn algorithm(&self) -> AlgorithmChoice {
        match self {
            OptimiserState::Efficient(_) => AlgorithmChoice::Efficient,
            OptimiserState::Mssa(_) => AlgorithmChoice::Mssa,
        }
    }
}

/// The report of either optimiser.
#[derive(Debug, Clone, PartialEq)]
pub enum OptimiserReport {
    /// The efficient optimiser's report (history per iteration).
    Efficient(anneal::EfficientReport),
    /// MSSA's report (history per temperature level and chain).
    Mssa(anneal::MssaReport),
}

impl OptimiserReport {
    /// Which optimiser ran.
    pub fn algorithm(&self) -> AlgorithmChoice {
        match self {
            OptimiserReport::Efficient(_) => AlgorithmChoice::Efficient,
            OptimiserReport::Mssa(_) => AlgorithmChoice::Mssa,
        }
    }

    /// The best valid objective value.
    pub fn best_value(&self) -> f64 {
        match self {
            OptimiserReport::Efficient(r) => r.best_value,
            OptimiserReport::Mssa(r) => r.best_value,
        }
    }

    /// The best point, in the selected coordinates.
    pub fn best_x(&self) -> &[f64] {
        match self {
            OptimiserReport::Efficient(r) => &r.best_x,
            OptimiserReport::Mssa(r) => &r.best_x,
        }
    }

    /// Why the run stopped.
    pub fn stop_reason(&self) -> anneal::StopReason {
        match self {
            OptimiserReport::Efficient(r) => r.stop_reason,
            OptimiserReport::Mssa(r) => r.stop_reason,
        }
    }

    /// Work counters.
    pub fn stats(&self) -> anneal::EvaluationStats {
        match self {
            OptimiserReport::Efficient(r) => r.stats,
            OptimiserReport::Mssa(r) => r.stats,
        }
    }

    /// Temperature levels (MSSA) or iterations (efficient) recorded.
    pub fn n_steps(&self) -> usize {
        match self {
            OptimiserReport::Efficient(r) => r.history.len(),
            OptimiserReport::Mssa(r) => r.history.len(),
        }
    }

    /// The step (level or iteration) of each optimiser evaluation, in order (None for the
    /// start and probe batches of MSSA, which belong to no level): `n` evaluations.
    pub fn step_of_evaluations(&self, n: usize) -> Vec<Option<u32>> {
        // Each step covers the evaluations [start, end), end the cumulative count at its end.
        let spans: Vec<(u64, u64, u32)> = match self {
            OptimiserReport::Mssa(r) => r
                .history
                .iter()
                .map(|level| {
                    let per_chain = level.chains.first().map_or(0, |c| u64::from(c.n_trials));
                    let trials = per_chain * level.chains.len() as u64;
                    (level.n_evaluations - trials, level.n_evaluations, level.level_idx)
                })
                .collect(),
            OptimiserReport::Efficient(r) => {
                let mut start = 0;
                r.history
                    .iter()
                    .map(|it| {
                        let span = (start, it.n_evaluations, it.iteration_idx as u32);
                        start = it.n_evaluations;
                        span
                    })
                    .collect()
            }
        };
        (0..n as u64)
            .map(|i| spans.iter().find(|(a, b, _)| (*a..*b).contains(&i)).map(|s| s.2))
            .collect()
    }
}

/// Stores a checkpoint of the optimisation: every record so far and the optimiser's state,
/// after each temperature level (MSSA) or iteration (efficient). Resuming from the last one
/// gives the uninterrupted run's result.
pub trait CheckpointSink {
    /// Saves `records` (all of them, in order) with `state`; an error stops the run.
    fn save(&mut self, records: &[EvaluationRecord], state: &OptimiserState) -> Result<(), String>;

    /// Saves `records` (all of them, in order: the baseline and the Sobol runs so far) during
    /// the Sobol step, every [`SOBOL_CHECKPOINT_ROWS`] rows; an error stops the run. The
    /// default saves nothing.
    fn save_records(&mut self, records: &[EvaluationRecord]) -> Result<(), String> {
        let _ = records;
        Ok(())
    }

    /// Whether the run should stop after the checkpoint just saved (e.g. the user pressed
    /// Ctrl-C). Asked after every save; during the optimisation the driver then also saves
    /// after every batch, so a stop loses no evaluation. The default never stops.
    fn stop_requested(&self) -> bool {
        false
    }
}

/// Rows of the Sobol design evaluated between two checkpoints of the Sobol step (a fixed
/// count: results never depend on it, only how much work an interruption can lose).
pub const SOBOL_CHECKPOINT_ROWS: usize = 64;

/// A model the driver optimises: full correction vector in, scores out.
pub trait ScoredModel: Sync {
    /// Why an evaluation failed (diverged run, bad metric …).
    type Error: std::fmt::Display + Send;

    /// Scores of the full correction vector `x` (one exponent per parameter). Must return an
    /// error rather than non-finite scores.
    fn evaluate(&self, x: &[f64]) -> Result<Scores, Self::Error>;

    /// [`ScoredModel::evaluate`], or an error when `x` is outside the model's feasibility
    /// constraints (the annealing calls this; the baseline and the Sobol step do not).
    fn evaluate_feasible(&self, x: &[f64]) -> Result<Scores, Self::Error> {
        self.evaluate(x)
    }

    /// Names of the constraints whose margins [`Scores::margins`] holds, for messages.
    fn constraint_names(&self) -> &[&'static str] {
        &[]
    }

    /// Evaluates a batch of full correction vectors: [`ScoredModel::evaluate_feasible`] of
    /// each row when `feasible_only`, [`ScoredModel::evaluate`] otherwise, errors as text, one
    /// result per row in row order, calling `done` once per finished row. The driver hands
    /// every batch here (Sobol rows, annealing trials). The default runs the rows in parallel
    /// on the current rayon pool; override it to dispatch a batch elsewhere (other processes,
    /// a cluster): the driver's results stay bit-identical as long as each row's result is
    /// that of the row-wise method.
    fn evaluate_rows(
        &self,
        rows: &[Vec<f64>],
        feasible_only: bool,
        done: &(dyn Fn() + Sync),
    ) -> Vec<Result<Scores, String>> {
        rows.par_iter()
            .map(|x| {
                let result =
                    if feasible_only { self.evaluate_feasible(x) } else { self.evaluate(x) };
                let result = result.map_err(|err| err.to_string());
                done();
                result
            })
            .collect()
    }
}

/// Why scores with a negative (or unevaluated) margin are infeasible, in words.
fn infeasible_message(scores: &Scores, names: &[&'static str]) -> String {
    let violated: Vec<String> = scores
        .margins
        .iter()
        .flatten()
        .enumerate()
        .filter(|(_, m)| m.is_nan() || **m < 0.0)
        .map(|(idx, m)| {
            let name = names.get(idx).copied().unwrap_or("constraint");
            format!("{name} margin {m:.4}")
        })
        .collect();
    format!("outside the constraints: {}", violated.join(", "))
}

/// A record of `result`, and what the optimiser sees of it: in the annealing an infeasible
/// point is recorded with its scores and margins but is an error to the optimiser (never the
/// best).
fn record_and_verdict<M: ScoredModel>(
    model: &M,
    stage: Stage,
    x: Vec<f64>,
    result: Result<Scores, String>,
) -> (EvaluationRecord, Result<Scores, String>) {
    match result {
        Ok(scores) if stage == Stage::Annealing && !scores.feasible() => {
            let message = infeasible_message(&scores, model.constraint_names());
            let rec =
                EvaluationRecord { stage, x, scores: Some(scores), error: Some(message.clone()) };
            (rec, Err(message))
        }
        other => (record(stage, x, &other), other),
    }
}

/// One parameter the driver may move, with its range of x.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterSpec {
    /// Catalogue name, e.g. `front.air_spring.cz`.
    pub name: String,
    /// Lower bound of x.
    pub x_min: f64,
    /// Upper bound of x.
    pub x_max: f64,
}

/// Names of the model outputs the Sobol step analyses.
pub const OUTPUT_NAMES: [&str; 5] = ["ob", "g1_sperling", "g2_wear", "g3_noise", "g4_stress"];

/// Sobol indices of one output, per parameter (in parameter order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputIndices {
    /// Output name (one of [`OUTPUT_NAMES`]).
    pub output: String,
    /// First-order Sᵢ.
    pub first_order: Vec<f64>,
    /// Bootstrap half-width of Sᵢ.
    pub first_order_conf: Vec<f64>,
    /// Total effect STᵢ.
    pub total: Vec<f64>,
    /// Bootstrap half-width of STᵢ.
    pub total_conf: Vec<f64>,
    /// Whether the convergence check (N/2 vs N, half-widths) passed.
    pub converged: bool,
}

/// What the Sobol step found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensitivitySummary {
    /// Parameter names, in the order of the index vectors.
    pub parameters: Vec<String>,
    /// Indices of every output (the first, ob, drives the selection).
    pub outputs: Vec<OutputIndices>,
    /// Base sample N.
    pub n_base: usize,
    /// Model runs.
    pub n_runs: usize,
    /// Saltelli blocks dropped after failed runs.
    pub n_dropped_blocks: usize,
    /// Warnings (negative indices, no convergence), in words.
    pub warnings: Vec<String>,
}

/// What the selection step returns: the selected parameter indices, the Sobol step's summary
/// (None for a given selection) and the records of the Sobol runs.
pub type SelectionOutcome = (Vec<usize>, Option<SensitivitySummary>, Vec<EvaluationRecord>);

/// Everything the driver needs besides the model.
pub struct DriverSettings<'a> {
    /// The parameters (the model's full x, in order).
    pub parameters: &'a [ParameterSpec],
    /// `[selection]`.
    pub selection: &'a SelectionConfig,
    /// `[annealing]`.
    pub annealing: &'a AnnealingConfig,
    /// Master seed.
    pub seed: u64,
    /// Stop (resumably) after this many temperature levels (MSSA) or iterations (efficient).
    pub stop_after_levels: Option<u32>,
    /// Progress receiver.
    pub progress: &'a dyn Progress,
}

/// A finished optimisation.
#[derive(Debug, Clone)]
pub struct Finished {
    /// Indices of the selected parameters.
    pub selection: Vec<usize>,
    /// The Sobol step, if it ran.
    pub sensitivity: Option<SensitivitySummary>,
    /// The optimiser's report (best point in the selected coordinates, its history).
    pub report: OptimiserReport,
    /// Every evaluation, in order.
    pub records: Vec<EvaluationRecord>,
    /// Index in `records` of the best evaluation: the optimiser's best, or the baseline if
    /// that is better.
    pub best_record: usize,
}

/// How a driver run ended.
#[derive(Debug)]
pub enum Outcome {
    /// The optimisation finished.
    Finished(Box<Finished>),
    /// Stopped by `stop_after_levels` after this many levels; the checkpoint resumes it.
    Stopped {
        /// Completed levels.
        levels: u32,
    },
}

/// Where the annealing (re)starts.
pub struct Start {
    /// Indices of the selected parameters.
    pub selection: Vec<usize>,
    /// The Sobol step's summary.
    pub sensitivity: Option<SensitivitySummary>,
    /// Records so far (the Sobol step's, and the annealing's up to the checkpoint).
    pub records: Vec<EvaluationRecord>,
    /// The optimiser state at the checkpoint (None: start the annealing afresh).
    pub state: Option<OptimiserState>,
}

/// Evaluates rows of full x with [`ScoredModel::evaluate_rows`] (by default in parallel on the
/// current pool), in order, telling `progress` of each finished evaluation.
fn evaluate_rows<M: ScoredModel>(
    model: &M,
    rows: &[Vec<f64>],
    progress: &dyn Progress,
    stage: Stage,
) -> Vec<Result<Scores, String>> {
    model.evaluate_rows(rows, stage == Stage::Annealing, &|| progress.advance(stage))
}

/// A Sobol-step warning in words (`params`: the parameter names).
fn describe_warning(warning: &sensitivity::SensitivityWarning, params: &[ParameterSpec]) -> String {
    use sensitivity::SensitivityWarning as W;
    let output = |idx: usize| OUTPUT_NAMES.get(idx).copied().unwrap_or("?");
    match warning {
        W::NegativeIndex { output_idx, param_idx, order, value, conf } => format!(
            "{} index of {} on {} is clearly negative ({value:.4} ± {conf:.4}): N is too small",
            match order {
                sensitivity::IndexOrder::First => "first-order",
                sensitivity::IndexOrder::Total => "total-effect",
                _ => "second-order",
            },
            params.get(*param_idx).map_or("?", |p| p.name.as_str()),
            output(*output_idx)
        ),
        W::ConstantOutput { output_idx } => {
            format!("{} is constant over the design: its indices are all 0", output(*output_idx))
        }
        W::NotConverged { output_idx, max_change, max_conf } => format!(
            "indices of {} have not converged (largest change N/2 → N {max_change:.3}, largest \
             half-width {max_conf:.3}): increase selection.samples",
            output(*output_idx)
        ),
        other => format!("{other:?}"),
    }
}

fn record(stage: Stage, x: Vec<f64>, result: &Result<Scores, String>) -> EvaluationRecord {
    match result {
        Ok(scores) => EvaluationRecord { stage, x, scores: Some(*scores), error: None },
        Err(message) => EvaluationRecord { stage, x, scores: None, error: Some(message.clone()) },
    }
}

/// The driver's model in the workspace's batch protocol: rows of x → [ob, g₁ … g₄], every
/// evaluation recorded in row order. The Sobol step evaluates it directly over the whole
/// catalogue; the annealing through [`anneal::ModelProblem`] (objective: output 0, ob) over the
/// selected coordinates, the rest at 0.
struct RecordingModel<'a, 's, M> {
    model: &'a M,
    /// The coordinates a row holds (None: every parameter, in order).
    selection: Option<&'a [usize]>,
    n_params: usize,
    stage: Stage,
    log: Mutex<Vec<EvaluationRecord>>,
    progress: &'a dyn Progress,
    /// The Sobol step's checkpoints: records already evaluated (a resumed run replays them in
    /// design order instead of evaluating), the sink, and whether it asked to stop.
    sobol: Option<SobolCheckpoint<'s>>,
}

/// See [`RecordingModel::sobol`].
struct SobolCheckpoint<'s> {
    /// Log positions of the records to replay, from `next` on (under the lock).
    replay: Mutex<std::ops::Range<usize>>,
    sink: Option<Mutex<&'s mut (dyn CheckpointSink + Send + 's)>>,
    interrupted: std::sync::atomic::AtomicBool,
    failure: Mutex<Option<StudyError>>,
}

impl<M: ScoredModel> RecordingModel<'_, '_, M> {
    fn full_x(&self, x: &[f64]) -> Vec<f64> {
        match self.selection {
            None => x.to_vec(),
            Some(selection) => {
                let mut full = vec![0.0; self.n_params];
                for (&idx, &value) in selection.iter().zip(x) {
                    full[idx] = value;
                }
                full
            }
        }
    }
}

impl<M: ScoredModel> sensitivity::BatchModel for RecordingModel<'_, '_, M> {
    type Error = String;

    fn n_outputs(&self) -> usize {
        OUTPUT_NAMES.len()
    }

    fn evaluate(&self, params: &[f64], outputs: &mut [f64]) -> Result<(), String> {
        let x = self.full_x(params);
        let result = if self.stage == Stage::Annealing {
            self.model.evaluate_feasible(&x)
        } else {
            self.model.evaluate(&x)
        }
        .map_err(|err| err.to_string());
        let scores = match result {
            Ok(scores) if self.stage == Stage::Annealing && !scores.feasible() => {
                return Err(infeasible_message(&scores, self.model.constraint_names()));
            }
            other => other?,
        };
        outputs[0] = scores.ob;
        outputs[1..].copy_from_slice(&scores.g);
        Ok(())
    }

    fn evaluate_batch(
        &self,
        inputs: &[f64],
        n_inputs: usize,
        outputs: &mut [f64],
        _parallelism: sensitivity::Parallelism,
    ) -> Vec<Result<(), String>> {
        // The driver always runs inside the caller's pool: parallel on it.
        let rows: Vec<Vec<f64>> = inputs.chunks_exact(n_inputs).map(|x| self.full_x(x)).collect();
        if let Some(sobol) = &self.sobol {
            return self.evaluate_checkpointed(sobol, rows, outputs);
        }
        let results = evaluate_rows(self.model, &rows, self.progress, self.stage);
        let mut log = self.log.lock().expect("invariant: no evaluation panicked");
        let mut out = Vec::with_capacity(rows.len());
        for ((x, result), row_out) in
            rows.into_iter().zip(results).zip(outputs.chunks_exact_mut(OUTPUT_NAMES.len()))
        {
            let (rec, result) = record_and_verdict(self.model, self.stage, x, result);
            log.push(rec);
            out.push(result.map(|scores| {
                row_out[0] = scores.ob;
                row_out[1..].copy_from_slice(&scores.g);
            }));
        }
        out
    }
}

impl<M: ScoredModel> RecordingModel<'_, '_, M> {
    /// The Sobol step's batch: rows replayed from the checkpoint where it has them (they must
    /// be the same design rows, bit for bit), the rest evaluated [`SOBOL_CHECKPOINT_ROWS`] at a
    /// time, each group recorded and checkpointed; after a stop request every further row is
    /// refused unevaluated (the caller then reports the interruption).
    fn evaluate_checkpointed(
        &self,
        sobol: &SobolCheckpoint<'_>,
        rows: Vec<Vec<f64>>,
        outputs: &mut [f64],
    ) -> Vec<Result<(), String>> {
        use std::sync::atomic::Ordering;
        const STOPPED: &str = "not evaluated: the run was interrupted";
        let mut results: Vec<Result<Scores, String>> = Vec::with_capacity(rows.len());
        let mut rows = rows.into_iter().peekable();
        // Replay.
        {
            let log = self.log.lock().expect("invariant: no evaluation panicked");
            let mut replay = sobol.replay.lock().expect("invariant: no evaluation panicked");
            while !replay.is_empty() {
                let Some(x) = rows.peek() else { break };
                let record = &log[replay.start];
                if record.x.len() != x.len()
                    || record.x.iter().zip(x).any(|(a, b)| a.to_bits() != b.to_bits())
                {
                    let mut failure = sobol.failure.lock().expect("invariant: no panic");
                    failure.get_or_insert(StudyError::Inconsistent(format!(
                        "checkpoint record {} is not the Sobol design's next row: the \
                         checkpoint belongs to another design (seed, samples or parameters)",
                        replay.start
                    )));
                    sobol.interrupted.store(true, Ordering::SeqCst);
                    replay.start = replay.end;
                    break;
                }
                results.push(match (&record.scores, &record.error) {
                    (Some(scores), _) => Ok(*scores),
                    (None, Some(message)) => Err(message.clone()),
                    (None, None) => Err("record without scores or error".to_owned()),
                });
                self.progress.advance(self.stage);
                rows.next();
                replay.start += 1;
            }
        }
        let rest: Vec<Vec<f64>> = rows.collect();
        for group in rest.chunks(SOBOL_CHECKPOINT_ROWS) {
            if sobol.interrupted.load(Ordering::SeqCst) {
                results.extend(group.iter().map(|_| Err(STOPPED.to_owned())));
                continue;
            }
            let group_results = evaluate_rows(self.model, group, self.progress, self.stage);
            let mut log = self.log.lock().expect("invariant: no evaluation panicked");
            for (x, result) in group.iter().zip(&group_results) {
                log.push(record(self.stage, x.clone(), result));
            }
            if let Some(sink) = &sobol.sink {
                let mut sink = sink.lock().expect("invariant: no evaluation panicked");
                if let Err(err) = sink.save_records(&log) {
                    let mut failure = sobol.failure.lock().expect("invariant: no panic");
                    failure.get_or_insert(StudyError::Checkpoint(err));
                    sobol.interrupted.store(true, Ordering::SeqCst);
                } else if sink.stop_requested() {
                    sobol.interrupted.store(true, Ordering::SeqCst);
                }
            }
            results.extend(group_results);
        }
        results
            .into_iter()
            .zip(outputs.chunks_exact_mut(OUTPUT_NAMES.len()))
            .map(|(result, row_out)| {
                result.map(|scores| {
                    row_out[0] = scores.ob;
                    row_out[1..].copy_from_slice(&scores.g);
                })
            })
            .collect()
    }
}

/// Evaluates the baseline (x = 0), the first record of every run: the optimiser's result is
/// never worse than it (ob ≤ 1).
pub fn baseline<M: ScoredModel>(
    model: &M,
    settings: &DriverSettings<'_>,
) -> Result<EvaluationRecord, StudyError> {
    let x = vec![0.0; settings.parameters.len()];
    let scores = model.evaluate(&x).map_err(|err| StudyError::Baseline(err.to_string()))?;
    let error = (!scores.feasible()).then(|| infeasible_message(&scores, model.constraint_names()));
    Ok(EvaluationRecord { stage: Stage::Baseline, x, scores: Some(scores), error })
}

/// Runs the selection step: the given names, or Sobol over every parameter, top k by the
/// total effect on ob. Returns the selection, the summary and the records of the Sobol runs.
pub fn select<M: ScoredModel>(
    model: &M,
    settings: &DriverSettings<'_>,
) -> Result<SelectionOutcome, StudyError> {
    select_checkpointed(model, settings, &[], Vec::new(), None)
}

/// [`select`] with checkpoints: `head` are the records before the Sobol step (the baseline),
/// `done` the Sobol records of an interrupted run's checkpoint (replayed, not re-evaluated, so
/// the resumed step gives the uninterrupted one's result bit for bit), and `sink` receives
/// `head` and the Sobol records so far every [`SOBOL_CHECKPOINT_ROWS`] rows. A stop request
/// of the sink ends the step with [`StudyError::Interrupted`] after its checkpoint.
pub fn select_checkpointed<'s, M: ScoredModel>(
    model: &M,
    settings: &DriverSettings<'_>,
    head: &[EvaluationRecord],
    done: Vec<EvaluationRecord>,
    sink: Option<&'s mut (dyn CheckpointSink + Send + 's)>,
) -> Result<SelectionOutcome, StudyError> {
    let sel = settings.selection;
    let params = settings.parameters;
    match sel.method {
        SelectionMethod::Given => {
            let selection = sel
                .parameters
                .iter()
                .map(|name| {
                    params.iter().position(|p| &p.name == name).ok_or_else(|| {
                        StudyError::Config(crate::error::ConfigError::field(
                            "selection.parameters",
                            format!("selected parameter `{name}` is not in the list"),
                        ))
                    })
                })
                .collect::<Result<Vec<_>, StudyError>>()?;
            Ok((selection, None, Vec::new()))
        }
        SelectionMethod::Sobol => {
            let space = sensitivity::ParameterSpace::uniform(
                params.iter().map(|p| (p.name.clone(), p.x_min, p.x_max)),
            )?;
            let layout = sensitivity::DesignLayout::new(sel.samples, params.len(), false)?;
            let n_runs = layout.n_rows();
            tracing::info!(
                "sensitivity: Sobol over {} parameters, N = {}, {n_runs} runs",
                params.len(),
                sel.samples
            );
            settings.progress.begin(Stage::Sensitivity, n_runs as u64, 0);
            if done.len() > n_runs {
                return Err(StudyError::Inconsistent(format!(
                    "the checkpoint holds {} Sobol records, the design has {n_runs} rows",
                    done.len()
                )));
            }
            let n_head = head.len();
            let mut log = Vec::with_capacity(n_head + n_runs);
            log.extend_from_slice(head);
            let replay = n_head..n_head + done.len();
            log.extend(done);
            let sobol = RecordingModel {
                model,
                selection: None,
                n_params: params.len(),
                stage: Stage::Sensitivity,
                log: Mutex::new(log),
                progress: settings.progress,
                sobol: Some(SobolCheckpoint {
                    replay: Mutex::new(replay),
                    sink: sink.map(Mutex::new),
                    interrupted: std::sync::atomic::AtomicBool::new(false),
                    failure: Mutex::new(None),
                }),
            };
            let run_config = sensitivity::RunConfig {
                design: sensitivity::DesignConfig {
                    n_base: sel.samples,
                    second_order: false,
                    sequence: sensitivity::SobolConfig {
                        skip: 0,
                        scrambling: sensitivity::Scrambling::LinearMatrixShift {
                            seed: settings.seed,
                        },
                        resolution_bits: 32,
                    },
                },
                evaluation: sensitivity::EvaluationConfig {
                    failure_policy: if sel.drop_failed {
                        sensitivity::FailurePolicy::DropBlock
                    } else {
                        sensitivity::FailurePolicy::Fail
                    },
                    parallelism: sensitivity::Parallelism::CurrentPool,
                },
                analysis: sensitivity::AnalysisConfig {
                    n_resamples: sel.resamples,
                    conf_level: sel.conf_level,
                    seed: settings.seed,
                    second_order: false,
                    parallelism: sensitivity::Parallelism::CurrentPool,
                    convergence: sensitivity::ConvergenceCriteria {
                        max_change: 0.05,
                        max_conf: 0.1,
                    },
                },
            };
            let report = sensitivity::run(&sobol, &space, &run_config, &mut ());
            if let Some(checkpoint) = &sobol.sobol {
                if let Some(err) = checkpoint.failure.lock().map_err(poisoned)?.take() {
                    return Err(err);
                }
                if checkpoint.interrupted.load(std::sync::atomic::Ordering::SeqCst) {
                    let n_records = sobol.log.lock().map_err(poisoned)?.len();
                    settings.progress.end(Stage::Sensitivity, false, "interrupted");
                    return Err(StudyError::Interrupted { n_records });
                }
            }
            let report = report.map_err(|err| StudyError::SensitivityRun(err.to_string()))?;
            settings.progress.end(Stage::Sensitivity, true, "");
            let primary = &report.analysis.outputs[0].indices;
            let selection =
                sensitivity::select(primary, sensitivity::SelectionRule::TopK(sel.top_k))?
                    .param_indices;
            let summary = SensitivitySummary {
                parameters: params.iter().map(|p| p.name.clone()).collect(),
                outputs: report
                    .analysis
                    .outputs
                    .iter()
                    .zip(OUTPUT_NAMES)
                    .map(|(o, name)| OutputIndices {
                        output: name.to_owned(),
                        first_order: o.indices.first_order.clone(),
                        first_order_conf: o.indices.first_order_conf.clone(),
                        total: o.indices.total.clone(),
                        total_conf: o.indices.total_conf.clone(),
                        converged: o.convergence.converged,
                    })
                    .collect(),
                n_base: sel.samples,
                n_runs,
                n_dropped_blocks: report.dropped.len(),
                warnings: report
                    .analysis
                    .warnings
                    .iter()
                    .map(|w| describe_warning(w, params))
                    .collect(),
            };
            for warning in &summary.warnings {
                tracing::warn!("sensitivity: {warning}");
            }
            let names: Vec<&str> = selection.iter().map(|&i| params[i].name.as_str()).collect();
            tracing::info!("sensitivity: selected {}", names.join(", "));
            let mut records = sobol.log.into_inner().map_err(poisoned)?;
            records.drain(..n_head);
            Ok((selection, Some(summary), records))
        }
    }
}

/// Progress, logs, checkpoints and the resumable stop.
struct DriverObserver<'a, 'c> {
    log: &'a Mutex<Vec<EvaluationRecord>>,
    checkpoint: Option<&'c mut dyn CheckpointSink>,
    stop_after_levels: Option<u32>,
    progress: &'a dyn Progress,
    failure: Option<StudyError>,
    stopped_at: Option<u32>,
    /// The step (level or iteration count) whose end was last offered (the batches inside a
    /// step share its index).
    last_boundary: Option<u32>,
    n_invalid: u64,
}

impl anneal::Observer<String> for DriverObserver<'_, '_> {
    fn on_invalid(&mut self, event: anneal::InvalidPoint<'_, String>) {
        self.n_invalid += 1;
        let reason = match event.failure {
            anneal::Failure::Error(message) => message,
            anneal::Failure::NonFinite(value) => format!("non-finite objective {value}"),
        };
        // The first few in full; later ones only at debug level (they are all in the records).
        if self.n_invalid <= 5 {
            tracing::warn!(
                "evaluation {} (chain {}) rejected: {reason}",
                event.n_evaluations,
                event.source_idx
            );
        } else {
            tracing::debug!("evaluation {} rejected: {reason}", event.n_evaluations);
        }
    }

    fn on_new_best(&mut self, event: anneal::NewBest<'_>) {
        self.progress.message(Stage::Annealing, &format!("best ob {:.4}", event.value));
        tracing::debug!(
            "new best ob = {:.6} (chain {}, {} evaluations)",
            event.value,
            event.source_idx,
            event.n_evaluations
        );
    }

    fn on_level(&mut self, record: &anneal::LevelRecord) -> ControlFlow<()> {
        let acceptance: Vec<String> =
            record.chains.iter().map(|c| format!("{:.2}", c.acceptance_ratio)).collect();
        tracing::info!(
            "level {:>3}: T = {:.3e}, best ob = {:.5}, acceptance [{}], {} evaluations",
            record.level_idx,
            record.temperature,
            record.best_value,
            acceptance.join(", "),
            record.n_evaluations
        );
        ControlFlow::Continue(())
    }

    fn on_checkpoint(&mut self, state: &anneal::MssaState) -> ControlFlow<()> {
        // Offered after every batch when checkpointing (see `anneal_stage`); a level ends at
        // the first offer of its successor's index with no trial done.
        let at_level_end = state.trial_idx() == 0;
        self.offer(state.level_idx(), at_level_end, || OptimiserState::Mssa(state.clone()))
    }

    fn on_iteration(&mut self, record: &anneal::IterationRecord) -> ControlFlow<()> {
        tracing::info!(
            "iteration {:>3} (restart {}): T = {:.3e}, best ob = {:.5}, {} accepted, {} \
             local-search evaluations, {} evaluations",
            record.iteration_idx,
            record.restart_idx,
            record.temperature,
            record.best_value,
            record.n_accepted,
            record.n_local_search_evaluations,
            record.n_evaluations
        );
        ControlFlow::Continue(())
    }

    fn on_efficient_checkpoint(&mut self, state: &anneal::EfficientState) -> ControlFlow<()> {
        // Offered after every batch when checkpointing (see `anneal_stage`); an iteration ends
        // at the first offer of the next iteration's index.
        let iterations = u32::try_from(state.iteration_idx()).unwrap_or(u32::MAX);
        self.offer(iterations, iterations > 0, || OptimiserState::Efficient(state.clone()))
    }
}

impl DriverObserver<'_, '_> {
    /// A checkpoint offered after `steps` complete levels or iterations (`at_boundary`: at a
    /// step's end, or possibly within one): saved at each step's first such offer, and at any
    /// offer at which the sink asks to stop (then the run stops); the run also stops
    /// (resumably) once `steps` reaches `stop_after_levels` at a step's end.
    fn offer(
        &mut self,
        steps: u32,
        at_boundary: bool,
        state: impl FnOnce() -> OptimiserState,
    ) -> ControlFlow<()> {
        let boundary = at_boundary && self.last_boundary != Some(steps);
        if boundary {
            self.last_boundary = Some(steps);
        }
        if let Some(writer) = self.checkpoint.as_deref_mut() {
            let stop = writer.stop_requested();
            if boundary || stop {
                let log = self.log.lock().expect("invariant: no evaluation panicked");
                if let Err(err) = writer.save(&log, &state()) {
                    self.failure = Some(StudyError::Checkpoint(err));
                    return ControlFlow::Break(());
                }
            }
            if stop {
                self.stopped_at = Some(steps);
                return ControlFlow::Break(());
            }
        }
        if boundary && self.stop_after_levels.is_some_and(|k| steps >= k) {
            self.stopped_at = Some(steps);
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }
}

/// Runs (or resumes) the annealing from `start` and finishes the run.
pub fn anneal_stage<M: ScoredModel>(
    model: &M,
    settings: &DriverSettings<'_>,
    start: Start,
    checkpoint: Option<&mut dyn CheckpointSink>,
) -> Result<Outcome, StudyError> {
    let Start { selection, sensitivity, records, state } = start;
    if settings.stop_after_levels == Some(0) && state.is_none() {
        // Stop after the selection: the caller's checkpoint already holds it and its records.
        return Ok(Outcome::Stopped { levels: 0 });
    }
    let params = settings.parameters;
    let lower: Vec<f64> = selection.iter().map(|&i| params[i].x_min).collect();
    let upper: Vec<f64> = selection.iter().map(|&i| params[i].x_max).collect();
    let bounds = anneal::Bounds::new(lower, upper)?;
    let algorithm = settings.annealing.algorithm;
    let checkpoint_given = checkpoint.is_some();
    if let Some(state) = &state
        && state.algorithm() != algorithm
    {
        return Err(StudyError::Inconsistent(format!(
            "the checkpoint holds a `{}` run but the configuration asks for `{}`",
            state.algorithm().name(),
            algorithm.name()
        )));
    }
    let planned = settings.annealing.planned_evaluations();
    let n_before = records.iter().filter(|r| r.stage == Stage::Annealing).count() as u64;
    settings.progress.begin(Stage::Annealing, planned.max(n_before), n_before);
    let n_records_before = records.len();
    let recording = RecordingModel {
        model,
        selection: Some(&selection),
        n_params: params.len(),
        stage: Stage::Annealing,
        log: Mutex::new(records),
        progress: settings.progress,
        sobol: None,
    };
    let problem = anneal::ModelProblem::new(recording, bounds, 0)?;
    let mut observer = DriverObserver {
        log: &problem.model().log,
        checkpoint,
        stop_after_levels: settings.stop_after_levels,
        progress: settings.progress,
        failure: None,
        stopped_at: None,
        last_boundary: None,
        n_invalid: 0,
    };
    let resumed = if n_records_before > 0 && state.is_some() { " (resumed)" } else { "" };
    // With a sink, every batch is offered to the observer: it saves at each step's end and
    // after any batch at which the sink asks to stop (results never depend on it).
    let every_batch = checkpoint_given.then_some(1);
    let result = match algorithm {
        AlgorithmChoice::Mssa => {
            let mut config = settings.annealing.to_mssa(selection.len(), settings.seed);
            config.checkpoint_every_batches = every_batch;
            tracing::info!(
                "annealing (MSSA): {} parameters, {} chains, up to {planned} evaluations{resumed}",
                selection.len(),
                config.n_starts,
            );
            match state {
                Some(OptimiserState::Mssa(state)) => anneal::resume(&problem, state, &mut observer),
                _ => anneal::minimise(&problem, &config, &mut observer),
            }
            .map(OptimiserReport::Mssa)
        }
        AlgorithmChoice::Efficient => {
            let mut config = settings.annealing.to_efficient(selection.len(), settings.seed);
            config.checkpoint_every_batches = every_batch;
            tracing::info!(
                "optimiser (efficient): {} parameters, batches of {}, {planned} evaluations{resumed}",
                selection.len(),
                config.batch_size,
            );
            match state {
                Some(OptimiserState::Efficient(state)) => {
                    anneal::resume_efficient(&problem, state, &mut observer)
                }
                _ => anneal::minimise_efficient(&problem, &config, &mut observer),
            }
            .map(OptimiserReport::Efficient)
        }
    };
    let failure = observer.failure.take();
    let stopped_at = observer.stopped_at;
    drop(observer);
    if let Some(err) = failure {
        return Err(err);
    }
    let report = result?;
    if let Some(levels) = stopped_at {
        let unit = match algorithm {
            AlgorithmChoice::Mssa => "levels",
            AlgorithmChoice::Efficient => "iterations",
        };
        settings.progress.end(Stage::Annealing, false, &format!("stopped after {levels} {unit}"));
        return Ok(Outcome::Stopped { levels });
    }
    settings.progress.end(Stage::Annealing, true, &format!("best ob {:.4}", report.best_value()));
    let records = problem.into_model().log.into_inner().map_err(poisoned)?;
    let best_full = {
        let mut full = vec![0.0; params.len()];
        for (&idx, &value) in selection.iter().zip(report.best_x()) {
            full[idx] = value;
        }
        full
    };
    let best_record = records
        .iter()
        .position(|r| {
            r.stage == Stage::Annealing
                && r.x == best_full
                && r.scores.is_some_and(|s| s.ob == report.best_value())
        })
        .ok_or_else(|| {
            StudyError::Inconsistent(
                "the optimiser's best point is not among the recorded evaluations".to_owned(),
            )
        })?;
    // The baseline stays the answer when nothing better was found.
    let best_record = match records.iter().position(|r| r.stage == Stage::Baseline) {
        Some(b)
            if records[b].scores.is_some_and(|s| s.ob < report.best_value() && s.feasible()) =>
        {
            b
        }
        _ => best_record,
    };
    Ok(Outcome::Finished(Box::new(Finished {
        selection,
        sensitivity,
        report,
        records,
        best_record,
    })))
}

/// The error of a log whose lock a panicking evaluation poisoned.
fn poisoned<T>(_: std::sync::PoisonError<T>) -> StudyError {
    StudyError::Inconsistent("an evaluation panicked while recording".to_owned())
}
