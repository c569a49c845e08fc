//! `--backend threads|mpi`: where the batches of `optimise`, `sensitivity --vehicle`,
//! `calibrate` and `evaluate` run (docs/cluster.md).
//!
//! `threads` (the default) evaluates every batch on this process's thread pool. `mpi` spreads
//! each batch over the ranks of an MPI job (`mpirun`, `srun`) with [`monorail_mpi`]: every rank
//! runs the same command line; rank 0 runs the command — inputs, driver, checkpoints, outputs —
//! and shares the model's configuration with the workers ([`Session::run`]), which build the
//! same model from it and only evaluate rows ([`Session::serve`]). Rows cross ranks as IEEE-754
//! bit patterns and every row is evaluated by the same deterministic model, so the outputs are
//! bit-identical to the threaded run for any number of ranks and threads, and a checkpoint
//! resumes under any rank count.
//!
//! A rank failure (a worker that could not build its model, panicked or stopped answering)
//! ends the job with a message naming the rank and the evaluation, after which rank 0 aborts
//! the MPI job (`MPI_Abort`), so that no rank waits forever; the last checkpoint stays.
//!
//! The MPI transport needs the `mpi` feature of xtask (an MPI library and libclang to build);
//! without it `--backend mpi` is an input error that says how to build with it.

use std::{num::NonZeroUsize, ops::Deref, time::Duration};

use monorail_anneal as anneal;
use monorail_mpi::{BatchModel, Dispatcher, Distributed, RootSettings};
#[cfg(any(feature = "mpi", test))]
use monorail_mpi::{RankFailure, Transport, run_root, serve, share_config};
use monorail_study::driver::ScoredModel;
use serde::{Deserialize, Serialize};

use crate::{
    output::input_error,
    pipeline::{
        config::OptimiseConfig,
        evaluations::{N_CONSTRAINTS, Scores},
        vehicle::VehicleObjective,
    },
};

/// Where the batches run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub(crate) enum Backend {
    /// This process's thread pool.
    #[default]
    Threads,
    /// The ranks of an MPI job (run under `mpirun`/`srun`; needs the `mpi` feature).
    Mpi,
}

/// The backend flags, shared by the commands that evaluate batches.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct BackendArgs {
    /// Where the batches run: `threads` (this process) or `mpi` (every rank of an MPI job,
    /// each on --threads threads; build xtask with `--features mpi`, see docs/cluster.md).
    /// Results do not depend on it.
    #[arg(long, value_enum, default_value_t = Backend::Threads)]
    pub(crate) backend: Backend,
    /// With --backend mpi: seconds a worker rank may take beyond rank 0 to answer a batch
    /// before it is declared hung and the job is aborted.
    #[arg(long, value_name = "S", default_value_t = 600.0, allow_hyphen_values = true)]
    pub(crate) rank_timeout_s: f64,
}

impl BackendArgs {
    /// How rank 0 waits for the workers; a bad timeout is an input error.
    fn root_settings(&self) -> anyhow::Result<RootSettings> {
        let t = self.rank_timeout_s;
        if !(t.is_finite() && t > 0.0 && t <= 1e9) {
            return Err(input_error(format!(
                "--rank-timeout-s must be a positive number of seconds, got {t}"
            )));
        }
        Ok(RootSettings { timeout: Duration::from_secs_f64(t), ..RootSettings::default() })
    }
}

/// The exit code of a job aborted after a rank failure.
#[cfg(feature = "mpi")]
const ABORT_CODE: i32 = 1;

/// This process's part in a command: the whole command (threads), or one rank of an MPI job.
pub(crate) struct Session {
    kind: Kind,
}

enum Kind {
    Threads,
    #[cfg(feature = "mpi")]
    Mpi {
        transport: monorail_mpi::MpiTransport,
        /// Rank 0 has handed the workers a configuration or a stop: nothing left to tell them.
        settled: std::cell::Cell<bool>,
        /// How rank 0 waits for the workers.
        settings: RootSettings,
    },
}

impl Session {
    /// Starts the backend `args` asks for: for `mpi`, initialises MPI (once per process).
    /// `mpi` without the feature is an input error saying how to build with it.
    pub(crate) fn start(args: &BackendArgs) -> anyhow::Result<Self> {
        let settings = args.root_settings()?;
        match args.backend {
            Backend::Threads => {
                // Checked for every backend: a bad flag is refused wherever it is given.
                let _ = settings;
                Ok(Session { kind: Kind::Threads })
            }
            #[cfg(feature = "mpi")]
            Backend::Mpi => {
                let transport = monorail_mpi::MpiTransport::initialize()
                    .map_err(|err| anyhow::anyhow!("--backend mpi: initialising MPI: {err}"))?;
                Ok(Session {
                    kind: Kind::Mpi { transport, settled: std::cell::Cell::new(false), settings },
                })
            }
            #[cfg(not(feature = "mpi"))]
            Backend::Mpi => Err(input_error(
                "--backend mpi: this xtask was built without MPI support; build it with \
                 `cargo build -p xtask --release --features mpi` (needs an MPI library and \
                 libclang, e.g. `apt-get install openmpi-bin libopenmpi-dev clang libclang-dev`) \
                 and run `mpirun -np <ranks> target/release/xtask <command> --backend mpi …` \
                 (docs/cluster.md)",
            )),
        }
    }

    /// Whether this process is a worker rank (rank > 0 of an MPI job): it must only
    /// [`Session::serve`].
    pub(crate) fn is_worker(&self) -> bool {
        match &self.kind {
            Kind::Threads => false,
            #[cfg(feature = "mpi")]
            Kind::Mpi { transport, .. } => transport.rank() > 0,
        }
    }

    /// Ranks of the job (1 for threads).
    pub(crate) fn n_ranks(&self) -> usize {
        match &self.kind {
            Kind::Threads => 1,
            #[cfg(feature = "mpi")]
            Kind::Mpi { transport, .. } => transport.size(),
        }
    }

    /// On a worker rank: waits for rank 0's configuration, builds the model with `build` on a
    /// pool of `threads` threads, and evaluates the row ranges rank 0 sends on that pool until
    /// rank 0 stops it. Writes nothing.
    pub(crate) fn serve<M, F>(&self, threads: Option<NonZeroUsize>, build: F) -> anyhow::Result<()>
    where
        M: BatchModel<Error = String> + Send,
        F: FnOnce(&[u8]) -> anyhow::Result<M> + Send,
    {
        match &self.kind {
            Kind::Threads => {
                let _ = (threads, build);
                anyhow::bail!("invariant: only an MPI worker rank serves")
            }
            #[cfg(feature = "mpi")]
            Kind::Mpi { transport, .. } => {
                crate::interrupt::serving();
                serve_on(transport, threads, build)
            }
        }
    }

    /// On rank 0 (or the only process): runs `job` on `pool`. With MPI, first shares `config`
    /// (the bytes every worker builds its model from), hands `job` the [`Dispatcher`] its
    /// models spread their batches with, and stops the workers when it returns. A rank failure
    /// prints its message and `hint()` (e.g. where the checkpoint is) and aborts the MPI job.
    pub(crate) fn run<R: Send>(
        &self,
        config: &[u8],
        hint: impl FnOnce() -> String,
        pool: &rayon::ThreadPool,
        job: impl FnOnce(Option<&Dispatcher>) -> anyhow::Result<R> + Send,
    ) -> anyhow::Result<R> {
        match &self.kind {
            Kind::Threads => {
                let _ = (config, hint);
                pool.install(|| job(None))
            }
            #[cfg(feature = "mpi")]
            Kind::Mpi { transport, settled, settings } => {
                settled.set(true);
                // A panic on rank 0 must abort the job too: finalising MPI would wait for the
                // workers, which wait for rank 0.
                let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    root_on(transport, settings, config, |d| pool.install(|| job(d)))
                }));
                match outcome {
                    Ok(Ok(result)) => result,
                    Ok(Err(failure)) => {
                        let hint = hint();
                        eprintln!("error: {}", failure_message(&failure, &hint));
                        transport.abort(ABORT_CODE)
                    }
                    Err(_) => {
                        eprintln!(
                            "error: --backend mpi: rank 0 panicked (message above); the MPI job \
                             is aborted"
                        );
                        transport.abort(ABORT_CODE)
                    }
                }
            }
        }
    }
}

#[cfg(feature = "mpi")]
impl Drop for Session {
    /// Rank 0 stopping before [`Session::run`] (bad input) tells the workers, so that none
    /// waits for a configuration forever.
    fn drop(&mut self) {
        if let Kind::Mpi { transport, settled, .. } = &self.kind
            && transport.rank() == 0
            && !settled.get()
        {
            let _ = monorail_mpi::stop_workers(transport);
        }
    }
}

// Used by the MPI transport and by the tests over in-process ranks.
#[cfg(any(feature = "mpi", test))]
/// The words of a rank failure, with the caller's `hint`.
pub(crate) fn failure_message(failure: &RankFailure, hint: &str) -> String {
    let mut text = format!("--backend mpi: {failure}; the MPI job is aborted");
    if !hint.is_empty() {
        text.push_str("; ");
        text.push_str(hint);
    }
    text
}

// Used by the MPI transport and by the tests over in-process ranks.
#[cfg(any(feature = "mpi", test))]
/// [`Session::serve`] over any transport (tests use in-process ranks).
pub(crate) fn serve_on<T, M, F>(
    transport: &T,
    threads: Option<NonZeroUsize>,
    build: F,
) -> anyhow::Result<()>
where
    T: Transport,
    M: BatchModel<Error = String> + Send,
    F: FnOnce(&[u8]) -> anyhow::Result<M> + Send,
{
    let n_threads = crate::limits::pool_size(threads);
    let n_threads = NonZeroUsize::new(n_threads).unwrap_or(NonZeroUsize::MIN);
    let executor = monorail_batch::Parallelism::Threads(n_threads)
        .executor()
        .map_err(|err| anyhow::anyhow!("rank {}: {err}", transport.rank()))?;
    serve(transport, &executor, |bytes| {
        executor.install(|| build(bytes)).map_err(|err| format!("{err:#}"))
    })
    .map_err(|err| anyhow::anyhow!("rank {}: {err}", transport.rank()))?;
    Ok(())
}

// Used by the MPI transport and by the tests over in-process ranks.
#[cfg(any(feature = "mpi", test))]
/// [`Session::run`]'s MPI part over any transport: the job's result, or the rank failure
/// that stopped it (the workers are stopped either way, except a hung one).
pub(crate) fn root_on<T: Transport, R: Send>(
    transport: &T,
    settings: &RootSettings,
    config: &[u8],
    job: impl FnOnce(Option<&Dispatcher>) -> anyhow::Result<R> + Send,
) -> Result<anyhow::Result<R>, RankFailure> {
    share_config(transport, config)?;
    run_root(transport, settings, |dispatcher| job(Some(dispatcher)))
}

/// What every rank builds the vehicle objective of `optimise`, `sensitivity --vehicle` and
/// `evaluate` from: [`VehicleObjective::from_config`]'s inputs. Sent as JSON (floats
/// round-trip exactly).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct VehicleSpec {
    /// The configuration the objective is built from.
    pub(crate) config: OptimiseConfig,
    /// The base vehicle description (simulation overrides applied), as TOML.
    pub(crate) vehicle_toml: String,
    /// The design variables, in the order of x.
    pub(crate) names: Vec<String>,
    /// The track seeds of the common random numbers.
    pub(crate) track_seeds: Vec<u64>,
}

impl VehicleSpec {
    /// The spec as bytes for [`Session::run`].
    pub(crate) fn to_bytes(&self) -> anyhow::Result<Vec<u8>> {
        Ok(serde_json::to_vec(self)?)
    }

    /// A worker's model: the objective built from `bytes` (runs the baselines), as rows.
    pub(crate) fn build_rows(bytes: &[u8]) -> anyhow::Result<ScoresRows<Box<VehicleObjective>>> {
        let spec: VehicleSpec = serde_json::from_slice(bytes)
            .map_err(|err| anyhow::anyhow!("the shared configuration: {err}"))?;
        let base = monorail_vehicle::VehicleDescription::from_toml_str(&spec.vehicle_toml)
            .map_err(|err| anyhow::anyhow!("the shared vehicle: {err}"))?;
        let model =
            VehicleObjective::from_config(base, &spec.config, &spec.names, spec.track_seeds)?;
        Ok(ScoresRows(Box::new(model)))
    }
}

/// Values per row of [`ScoresRows`]: ob, g₁…g₄, whether margins follow, the margins.
const SCORE_VALUES: usize = 6 + N_CONSTRAINTS;

/// A [`ScoredModel`] in the batch protocol, to cross ranks: a row is `[feasible_only, x…]`
/// (1: [`ScoredModel::evaluate_feasible`], 0: [`ScoredModel::evaluate`]), its outputs are
/// [`SCORE_VALUES`] values (see [`encode_scores`]), its error the model's in words.
pub(crate) struct ScoresRows<R>(pub(crate) R);

impl<R> BatchModel for ScoresRows<R>
where
    R: Deref + Sync,
    R::Target: ScoredModel,
{
    type Error = String;

    fn n_outputs(&self) -> usize {
        SCORE_VALUES
    }

    fn evaluate(&self, input: &[f64], output: &mut [f64]) -> Result<(), String> {
        let (flag, x) = input.split_first().ok_or("an empty row")?;
        let model = &*self.0;
        let scores = if *flag == 1.0 { model.evaluate_feasible(x) } else { model.evaluate(x) }
            .map_err(|err| err.to_string())?;
        encode_scores(&scores, output);
        Ok(())
    }
}

/// `scores` as [`SCORE_VALUES`] values: ob, g₁…g₄, 1 and the margins (0 and zeros without).
fn encode_scores(scores: &Scores, out: &mut [f64]) {
    out[0] = scores.ob;
    out[1..5].copy_from_slice(&scores.g);
    match scores.margins {
        Some(margins) => {
            out[5] = 1.0;
            out[6..].copy_from_slice(&margins);
        }
        None => {
            out[5] = 0.0;
            out[6..].fill(0.0);
        }
    }
}

/// The inverse of [`encode_scores`], bit for bit.
fn decode_scores(values: &[f64]) -> Scores {
    let mut g = [0.0; 4];
    g.copy_from_slice(&values[1..5]);
    let margins = (values[5] == 1.0).then(|| {
        let mut m = [0.0; N_CONSTRAINTS];
        m.copy_from_slice(&values[6..SCORE_VALUES]);
        m
    });
    Scores { g, ob: values[0], margins }
}

/// A [`ScoredModel`] whose batches ([`ScoredModel::evaluate_rows`]) run on the backend: on
/// this process's current pool (no dispatcher), or spread over the MPI job's ranks. Single
/// evaluations (the baseline, the best point's re-run) stay on this process.
pub(crate) struct Scored<'a, M> {
    model: &'a M,
    dispatcher: Option<&'a Dispatcher>,
}

impl<'a, M: ScoredModel> Scored<'a, M> {
    /// `model` with its batches on `dispatcher`'s ranks (None: on the current pool).
    pub(crate) fn new(model: &'a M, dispatcher: Option<&'a Dispatcher>) -> Self {
        Scored { model, dispatcher }
    }
}

impl<M: ScoredModel> ScoredModel for Scored<'_, M> {
    type Error = M::Error;

    fn evaluate(&self, x: &[f64]) -> Result<Scores, M::Error> {
        self.model.evaluate(x)
    }

    fn evaluate_feasible(&self, x: &[f64]) -> Result<Scores, M::Error> {
        self.model.evaluate_feasible(x)
    }

    fn constraint_names(&self) -> &[&'static str] {
        self.model.constraint_names()
    }

    fn evaluate_rows(
        &self,
        rows: &[Vec<f64>],
        feasible_only: bool,
        done: &(dyn Fn() + Sync),
    ) -> Vec<Result<Scores, String>> {
        let Some(dispatcher) = self.dispatcher else {
            return self.model.evaluate_rows(rows, feasible_only, done);
        };
        let Some(n_x) = rows.first().map(Vec::len) else { return Vec::new() };
        let n_inputs = n_x + 1;
        let mut inputs = Vec::with_capacity(rows.len() * n_inputs);
        for x in rows {
            assert_eq!(x.len(), n_x, "invariant: the rows of a batch have one length");
            inputs.push(if feasible_only { 1.0 } else { 0.0 });
            inputs.extend_from_slice(x);
        }
        let local = ScoresRows(self.model);
        let mut outputs = vec![0.0; rows.len() * SCORE_VALUES];
        let results = Distributed::new(&local, dispatcher).evaluate_batch(
            &inputs,
            n_inputs,
            &mut outputs,
            monorail_batch::Parallelism::CurrentPool,
        );
        results
            .into_iter()
            .zip(outputs.chunks_exact(SCORE_VALUES))
            .map(|(result, values)| {
                done();
                result.map(|()| decode_scores(values))
            })
            .collect()
    }
}

/// An [`anneal::Problem`] with text errors in the batch protocol, to cross ranks: one output,
/// the objective value.
pub(crate) struct ProblemRows<R>(pub(crate) R);

impl<R> BatchModel for ProblemRows<R>
where
    R: Deref + Sync,
    R::Target: anneal::Problem<Error = String>,
{
    type Error = String;

    fn n_outputs(&self) -> usize {
        1
    }

    fn evaluate(&self, input: &[f64], output: &mut [f64]) -> Result<(), String> {
        output[0] = anneal::Problem::evaluate(&*self.0, input)?;
        Ok(())
    }
}

/// An [`anneal::Problem`] whose batches run on the backend: the problem's own batch
/// evaluation (no dispatcher), or spread over the MPI job's ranks.
pub(crate) struct ScatteredProblem<'a, P> {
    problem: &'a P,
    dispatcher: Option<&'a Dispatcher>,
}

impl<'a, P: anneal::Problem<Error = String>> ScatteredProblem<'a, P> {
    /// `problem` with its batches on `dispatcher`'s ranks (None: as the problem does).
    pub(crate) fn new(problem: &'a P, dispatcher: Option<&'a Dispatcher>) -> Self {
        ScatteredProblem { problem, dispatcher }
    }
}

impl<P: anneal::Problem<Error = String>> anneal::Problem for ScatteredProblem<'_, P> {
    type Error = String;

    fn bounds(&self) -> &anneal::Bounds {
        self.problem.bounds()
    }

    fn evaluate(&self, x: &[f64]) -> Result<f64, String> {
        self.problem.evaluate(x)
    }

    fn evaluate_batch(
        &self,
        points: &[f64],
        out: &mut [Result<f64, String>],
        parallelism: anneal::Parallelism,
    ) {
        let Some(dispatcher) = self.dispatcher else {
            return self.problem.evaluate_batch(points, out, parallelism);
        };
        let local = ProblemRows(self.problem);
        let mut values = vec![0.0; out.len()];
        let results = Distributed::new(&local, dispatcher).evaluate_batch(
            points,
            self.problem.bounds().dim(),
            &mut values,
            parallelism,
        );
        for ((slot, result), value) in out.iter_mut().zip(results).zip(values) {
            *slot = result.map(|()| value);
        }
    }
}

#[cfg(test)]
#[path = "backend_tests.rs"]
mod tests;
