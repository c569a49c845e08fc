//! `cargo xtask optimise`: the main job (paper §Mathematical model, Figs. 12–15, Table 2).
//!
//! Baseline runs → optional Sobol step over the catalogue with top-k selection (or a given
//! selection) → MSSA over the selected correction exponents x (k = 10ˣk₀, Eq. 21) minimising
//! ob of Eq. (37) → the best vehicle re-run and reported. Every evaluation drives on the same
//! irregularity realisation(s) (common random numbers). Checkpoints after each temperature
//! level; `--resume DIR` continues an interrupted run to the same result.
//!
//! Writes to `OUT` (default `out/optimise`): `result.json`, `best_vehicle.toml`, `history.csv`,
//! `evaluations.csv`, `pareto.csv`, `run.json`, SVG plots (Figs. 14–15), `report.html` (all
//! of it on one page, see [`crate::report`]), `sensitivity/` when the Sobol step ran, and
//! `checkpoint/`. Nothing is written until every input has validated.
//! See `docs/pipelines.md` and `docs/config.md`.

use std::{
    collections::BTreeMap,
    num::NonZeroUsize,
    path::{Path, PathBuf},
    sync::{Arc, atomic::Ordering},
    time::Instant,
};

use anyhow::Context;
use monorail_metrics::PerformanceReport;
use monorail_study::{StudyError, driver::OptimiserState};
use monorail_vehicle::{VehicleDescription, VehicleModel, correction_factor};
use serde::{Deserialize, Serialize};

use crate::{
    output::{input_error, write_atomic, write_json},
    pipeline::{
        self,
        backend::{BackendArgs, Scored, Session, VehicleSpec},
        checkpoint::{self, CheckpointWriter},
        config::{self, OptimiseConfig, PresetArg},
        driver::{
            self, DriverSettings, Finished, OptimiserReport, Outcome, ParameterSpec,
            SensitivitySummary, Start,
        },
        evaluations::{EvaluationRecord, Scores, Stage, pareto_front},
        input,
        progress::{DriverBars, Progress},
        tables,
        vehicle::{
            CONSTRAINT_DESCRIPTIONS, CONSTRAINT_NAMES, HoldoutCheck, ScenarioScores,
            StaticDeflections, VehicleObjective, apply_simulation, check_record_length,
            design_variables, duty_cycle_run_equivalents, static_deflections,
        },
    },
    plot::{BarChart, LineChart, Series},
};

/// Flags of `cargo xtask optimise`.
#[derive(Debug, clap::Args)]
pub(crate) struct OptimiseArgs {
    /// Optimise configuration (TOML, see docs/config.md); fields not set come from the preset.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Preset under the config file [default: the file's `preset`, else quick].
    #[arg(long, value_enum)]
    preset: Option<PresetArg>,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long, value_parser = crate::limits::parse_threads, allow_hyphen_values = true)]
    threads: Option<NonZeroUsize>,
    /// Master seed (overrides the config's `seed`).
    #[arg(long, allow_hyphen_values = true)]
    seed: Option<u64>,
    /// Continue the interrupted run in DIR (its `checkpoint/`); config, preset and seed come
    /// from the checkpoint. Output goes to DIR unless --out is given.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "preset", "seed"])]
    resume: Option<PathBuf>,
    /// Stop (resumably) after this many iterations (the efficient optimiser) or temperature
    /// levels (MSSA), e.g. to split a long run; 0 stops after the baseline and the selection
    /// step, before any optimiser evaluation.
    #[arg(long, value_name = "K", allow_hyphen_values = true)]
    stop_after_levels: Option<u32>,
    /// Output directory [default: out/optimise, or the --resume DIR].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// No progress bars; only warnings on stderr.
    #[arg(long)]
    quiet: bool,
    /// Where the batches run (threads, or the ranks of an MPI job).
    #[command(flatten)]
    backend: BackendArgs,
}

/// What a checkpoint must hold to rebuild the run without the original files.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct RunContext {
    /// The resolved configuration.
    pub(crate) config: OptimiseConfig,
    /// Where the vehicle came from (a path or "embedded default"), for run.json.
    pub(crate) vehicle_source: String,
    /// The base vehicle description (simulation overrides applied), as TOML.
    pub(crate) vehicle_toml: String,
    /// Every catalogue parameter with its x-range (the model's full x).
    pub(crate) parameters: Vec<ParameterSpec>,
    /// The track seeds of the common random numbers.
    pub(crate) track_seeds: Vec<u64>,
    /// The version that started the run.
    pub(crate) version: String,
}

type Meta = checkpoint::Meta<RunContext, SensitivitySummary>;

/// Resolves and validates every input of a fresh run; writes nothing.
fn prepare(args: &OptimiseArgs) -> anyhow::Result<RunContext> {
    prepare_inputs(args.config.as_deref(), args.preset, args.seed)
}

/// Resolves and validates the configuration file (or preset), the vehicle and the catalogue.
pub(crate) fn prepare_inputs(
    config_path: Option<&Path>,
    preset: Option<PresetArg>,
    seed: Option<u64>,
) -> anyhow::Result<RunContext> {
    let (config, source) = config::load(config_path, preset, seed)?;
    let catalogue = input::load_catalogue(config.vehicle.catalogue.as_deref())?;
    config::validate(&config, &source, &catalogue)?;
    let mut description = input::load_vehicle(config.vehicle.description.as_deref())?;
    apply_simulation(&mut description, &config.simulation);
    if let Err(err) = description.run.validate() {
        // Only the overrides can break a valid file's run options.
        let field = match &err {
            monorail_vehicle::VehicleError::InvalidField { field, .. }
                if field.contains("transient") =>
            {
                "simulation.transient_s"
            }
            _ => "simulation.duration_s",
        };
        return Err(source.error(field, err));
    }
    if let Err(message) = check_record_length(&description) {
        return Err(source.error("simulation.duration_s", message));
    }
    // One run's record and guideway, before the static solve below builds a model of it.
    crate::limits::check(
        "optimise",
        &crate::limits::Estimate {
            work: 0.0,
            ..crate::limits::vehicle_runs(
                &description,
                1.0,
                1,
                "simulation.duration_s or simulation.speed_kmh, or raise \
                 irregularity.sample_spacing_m",
            )
        },
    )?;
    let limits = config.constraints.max_static_deflection_m;
    if limits.any() {
        // The baseline is the first recorded point and the fallback answer: it must be feasible.
        let baseline = static_deflections(&description)?;
        if let Some((kind, value, limit)) = baseline.first_violation(&limits) {
            return Err(source.error(
                &format!("constraints.max_static_deflection_m.{kind}"),
                format!(
                    "the vehicle as described already deflects its {kind} wheels {value:.5} m \
                     at rest, more than the limit {limit} m"
                ),
            ));
        }
    }
    let parameters =
        design_variables(&catalogue, config.objective.symmetric_bogies, &config.selection.bounds)
            .into_iter()
            .map(|(spec, _)| spec)
            .collect();
    let track_seeds = if config.simulation.track_seeds.is_empty() {
        vec![description.irregularity.seed]
    } else {
        config.simulation.track_seeds.clone()
    };
    if let Some(seed) = config.objective.holdout_seeds.iter().find(|s| track_seeds.contains(s)) {
        return Err(source.error(
            "objective.holdout_seeds",
            format!("seed {seed} is also the search's track seed: a hold-out seed must be unseen"),
        ));
    }
    let vehicle_source = config
        .vehicle
        .description
        .as_ref()
        .map_or_else(|| "embedded default vehicle".to_owned(), |p| p.display().to_string());
    let vehicle_toml = description.to_toml_string();
    anyhow::ensure!(
        VehicleDescription::from_toml_str(&vehicle_toml).ok().as_ref() == Some(&description),
        "invariant: the vehicle description round-trips through TOML"
    );
    Ok(RunContext {
        config,
        vehicle_source,
        vehicle_toml,
        parameters,
        track_seeds,
        version: env!("CARGO_PKG_VERSION").to_owned(),
    })
}

/// The error (exit code 130) of a run stopped by a signal after its checkpoint.
fn interrupted_error(out: &Path, n_records: Option<usize>) -> anyhow::Error {
    let count = n_records.map_or_else(String::new, |n| format!(" ({n} records)"));
    crate::output::interrupted(format!(
        "interrupted: the checkpoint in {} holds every evaluation so far{count}; continue with \
         `cargo xtask optimise --resume {}`",
        out.join("checkpoint").display(),
        out.display()
    ))
}

/// What to do after a rank failure: resume from the checkpoint in `out`, if there is one.
fn resume_hint(out: &Path) -> String {
    if out.join("checkpoint").join("meta.json").is_file() {
        format!(
            "the checkpoint in {} holds the evaluations up to its last save; continue with \
             `optimise --resume {}` under any number of ranks (or --backend threads)",
            out.join("checkpoint").display(),
            out.display()
        )
    } else {
        "no checkpoint was written yet".to_owned()
    }
}

/// A fresh run into a directory that holds an unfinished run (a checkpoint but no result)
/// would discard that run's work: refuse, and say what to do.
fn refuse_unfinished(out: &Path) -> anyhow::Result<()> {
    let meta = out.join("checkpoint").join("meta.json");
    if meta.is_file() && !out.join("result.json").is_file() {
        return Err(input_error(format!(
            "--out {dir}: holds an unfinished run ({} without a result.json); continue it with \
             `cargo xtask optimise --resume {dir}`, choose another --out, or delete {} to \
             discard it",
            meta.display(),
            out.join("checkpoint").display(),
            dir = out.display()
        )));
    }
    Ok(())
}

/// Checks the optimiser state of a checkpoint against the selected parameters' ranges.
fn validate_optimiser(
    optimiser: &OptimiserState,
    selection: &[usize],
    bounds: &[(f64, f64)],
    dir: &Path,
) -> anyhow::Result<()> {
    let lower = selection.iter().map(|&i| bounds[i].0).collect();
    let upper = selection.iter().map(|&i| bounds[i].1).collect();
    let file = dir.join("state.json");
    let corrupt = |err: &dyn std::fmt::Display| {
        input_error(format!(
            "--resume: {}: field `optimiser`: {err}; the checkpoint was edited or is corrupt \
             (start afresh without --resume, or restore the directory)",
            file.display()
        ))
    };
    let anneal_bounds = monorail_anneal::Bounds::new(lower, upper).map_err(|e| corrupt(&e))?;
    match optimiser {
        OptimiserState::Mssa(state) => state.validate(&anneal_bounds),
        OptimiserState::Efficient(state) => state.validate(&anneal_bounds),
    }
    .map_err(|e| corrupt(&e))
}

/// `--resume DIR` must name an optimise output directory with a checkpoint: say what to do
/// when it does not.
fn check_resume_dir(dir: &Path) -> anyhow::Result<()> {
    if !dir.is_dir() {
        return Err(input_error(format!(
            "--resume {}: not a directory; give the --out directory of an interrupted optimise \
             run",
            dir.display()
        )));
    }
    let meta = dir.join("checkpoint").join("meta.json");
    if !meta.is_file() {
        let hint = if dir.join("meta.json").is_file() {
            format!(
                "this looks like a checkpoint directory itself: give its parent, `--resume {}`",
                dir.parent().map_or_else(|| ".".into(), |p| p.display().to_string())
            )
        } else {
            format!(
                "no run has checkpointed there (a run checkpoints after its baseline and during \
                 its Sobol step); start afresh with `cargo xtask optimise --out {}`",
                dir.display()
            )
        };
        return Err(input_error(format!(
            "--resume {}: no checkpoint ({} is missing); {hint}",
            dir.display(),
            meta.display()
        )));
    }
    Ok(())
}

/// The cost of an optimise run: the baseline, the Sobol design (if it runs), the planned
/// annealing evaluations (`annealing` false: none) and the best point's re-run, each on every
/// track seed.
fn estimate(
    context: &RunContext,
    base: &VehicleDescription,
    threads: Option<NonZeroUsize>,
    annealing: bool,
) -> crate::limits::Estimate {
    let config = &context.config;
    let n_params = context.parameters.len() as f64;
    let sobol = match config.selection.method {
        config::SelectionMethod::Sobol => config.selection.samples as f64 * (n_params + 2.0),
        config::SelectionMethod::Given => 0.0,
    };
    let annealing =
        if annealing { 1.0 + config.annealing.planned_evaluations() as f64 } else { 0.0 };
    let evaluations = 1.0 + sobol + annealing;
    // Each evaluation runs every duty-cycle scenario (in base-run lengths) on every track seed.
    let runs = evaluations
        * context.track_seeds.len().max(1) as f64
        * duty_cycle_run_equivalents(&config.objective.scenarios, base.run.duration_s);
    let mut estimate = crate::limits::vehicle_runs(
        base,
        runs,
        crate::limits::pool_size(threads),
        "simulation.duration_s, selection.samples, annealing.max_evaluations, the track seeds \
         or --threads",
    );
    // The evaluation log: every record's x and scores, and its CSV.
    estimate.memory_bytes +=
        evaluations * (n_params + 8.0) * (8.0 + crate::limits::BYTES_PER_CSV_VALUE);
    estimate
}

/// Wall time of each step, s.
#[derive(Debug, Default, Serialize)]
struct Timings {
    baseline_s: f64,
    sensitivity_s: f64,
    annealing_s: f64,
    outputs_s: f64,
    total_s: f64,
}

/// Runs `cargo xtask optimise`.
pub(crate) fn run(args: OptimiseArgs) -> anyhow::Result<()> {
    let session = Session::start(&args.backend)?;
    if session.is_worker() {
        return session.serve(args.threads, VehicleSpec::build_rows);
    }
    let progress = Progress::init(args.quiet);
    let started = Instant::now();
    let (context, resume_meta) = match &args.resume {
        Some(dir) => {
            check_resume_dir(dir)?;
            let meta: Meta = checkpoint::read_meta(&dir.join("checkpoint"), |c: &RunContext| {
                c.parameters.len()
            })?;
            (meta.context.clone(), Some(meta))
        }
        None => (prepare(&args)?, None),
    };
    let out = args
        .out
        .clone()
        .or_else(|| args.resume.clone())
        .unwrap_or_else(|| PathBuf::from("out/optimise"));
    let config = &context.config;
    let base = VehicleDescription::from_toml_str(&context.vehicle_toml)
        .map_err(|err| input_error(format!("--resume: vehicle in the checkpoint: {err}")))?;
    crate::limits::check("optimise", &estimate(&context, &base, args.threads, true))?;
    let _lock = crate::output::lock_output_dir(&out, "--out")?;
    if args.resume.is_none() {
        refuse_unfinished(&out)?;
    }
    // Ctrl-C from here on: finish the batch, checkpoint it, stop (see crate::interrupt).
    let stop = crate::interrupt::checkpointing();
    let names: Vec<String> = context.parameters.iter().map(|p| p.name.clone()).collect();
    let (pool, n_threads) = pipeline::thread_pool(args.threads)?;
    let bars = DriverBars::new(&progress);
    let settings = DriverSettings {
        parameters: &context.parameters,
        selection: &config.selection,
        annealing: &config.annealing,
        seed: config.seed,
        stop_after_levels: args.stop_after_levels,
        progress: &bars,
    };
    let checkpoint_dir = out.join("checkpoint");
    let mut timings = Timings::default();
    // Records a resumed run took over from its checkpoint (not evaluated by this process).
    let mut n_resumed = 0usize;

    // Every rank builds the objective from this (with --backend mpi; rank 0 from the same).
    let spec = VehicleSpec {
        config: config.clone(),
        vehicle_toml: context.vehicle_toml.clone(),
        names: names.clone(),
        track_seeds: context.track_seeds.clone(),
    }
    .to_bytes()?;
    let failure_hint = || resume_hint(&out);
    let n_ranks = session.n_ranks();
    let outcome = session.run(&spec, failure_hint, &pool, |dispatcher| {
        let t = Instant::now();
        tracing::info!(
            "baseline: {} track seed(s), {:.1} s at {:.1} km/h, {} threads × {} rank(s)",
            context.track_seeds.len(),
            base.run.duration_s,
            base.run.speed_m_per_s * 3.6,
            n_threads,
            n_ranks
        );
        let model = VehicleObjective::from_config(
            base.clone(),
            config,
            &names,
            context.track_seeds.clone(),
        )?;
        // Batches on the backend; single evaluations (the baseline) on this process.
        let scored = Scored::new(&model, dispatcher);
        timings.baseline_s = t.elapsed().as_secs_f64();
        let b = &model.baselines()[0];
        tracing::info!(
            "baseline: W_y = {:.3}, W_z = {:.3}; sums: wear {:.4e} N/m², noise {:.1} dB, stress \
             {:.4e} Pa (Eqs. 33-36)",
            b.lateral_sperling,
            b.vertical_sperling,
            b.totals.wear_n_per_m2,
            b.totals.noise_db,
            b.totals.stress_pa
        );
        let interrupted = |err: StudyError| match err {
            StudyError::Interrupted { n_records } => interrupted_error(&out, Some(n_records)),
            other => anyhow::Error::new(other),
        };
        let (start, mut writer) = match (&resume_meta, &args.resume) {
            (Some(meta), Some(resume_dir)) => {
                let resume_checkpoint = resume_dir.join("checkpoint");
                let bounds: Vec<(f64, f64)> =
                    context.parameters.iter().map(|p| (p.x_min, p.x_max)).collect();
                let (state, records, digest) = checkpoint::read_state(&resume_checkpoint, &bounds)?;
                if let (Some(optimiser), Some(selection)) = (&state.optimiser, &meta.selection) {
                    validate_optimiser(optimiser, selection, &bounds, &resume_checkpoint)?;
                }
                n_resumed = records.len();
                let mut writer = if checkpoint_dir == resume_checkpoint {
                    CheckpointWriter::resume(&checkpoint_dir, &state, digest)
                } else {
                    // Resuming into another directory: start its checkpoint with a copy.
                    let mut writer = CheckpointWriter::staged(&out)?;
                    writer.write_meta(
                        &meta.context,
                        meta.selection.as_deref(),
                        meta.sensitivity.as_ref(),
                    )?;
                    writer.write(&records, state.optimiser.as_ref())?;
                    writer
                }
                .with_stop_flag(Arc::clone(&stop));
                let start = match &meta.selection {
                    Some(selection) => Start {
                        selection: selection.clone(),
                        sensitivity: meta.sensitivity.clone(),
                        records,
                        state: state.optimiser,
                    },
                    None => {
                        // Interrupted in the Sobol step: replay its records, evaluate the rest.
                        let t = Instant::now();
                        let (head, done) = records.split_at(records.len().min(1));
                        let (selection, sensitivity, sobol_records) = driver::select_checkpointed(
                            &scored,
                            &settings,
                            head,
                            done.to_vec(),
                            Some(&mut writer),
                        )
                        .map_err(interrupted)?;
                        timings.sensitivity_s = t.elapsed().as_secs_f64();
                        let mut records = head.to_vec();
                        records.extend(sobol_records);
                        writer.write_meta(&context, Some(&selection), sensitivity.as_ref())?;
                        writer.write(&records, None)?;
                        Start { selection, sensitivity, records, state: None }
                    }
                };
                (start, writer)
            }
            _ => {
                let t = Instant::now();
                // The checkpoint is staged and swaps in complete, after the baseline: a failed
                // fresh run never destroys the last good one (see pipeline::checkpoint).
                let mut writer = CheckpointWriter::staged(&out)?.with_stop_flag(Arc::clone(&stop));
                writer.write_meta::<_, SensitivitySummary>(&context, None, None)?;
                let mut records = vec![driver::baseline(&scored, &settings)?];
                if let Some(error) = &records[0].error {
                    tracing::warn!(
                        "the baseline vehicle is infeasible ({error}); the search looks for \
                         feasible designs and fails if it finds none: check the [constraints] \
                         limits and the record length (simulation.duration_s) they are judged on"
                    );
                }
                writer.write(&records, None)?;
                let (selection, sensitivity, sobol_records) = driver::select_checkpointed(
                    &scored,
                    &settings,
                    &records,
                    Vec::new(),
                    Some(&mut writer),
                )
                .map_err(interrupted)?;
                records.extend(sobol_records);
                timings.sensitivity_s = t.elapsed().as_secs_f64();
                writer.write_meta(&context, Some(&selection), sensitivity.as_ref())?;
                writer.write(&records, None)?;
                (Start { selection, sensitivity, records, state: None }, writer)
            }
        };
        let t = Instant::now();
        let outcome = driver::anneal_stage(&scored, &settings, start, Some(&mut writer))?;
        timings.annealing_s = t.elapsed().as_secs_f64();
        Ok((outcome, model))
    })?;
    let (outcome, model) = outcome;
    let finished = match outcome {
        Outcome::Stopped { levels } if stop.load(Ordering::SeqCst) => {
            let steps = match config.annealing.algorithm {
                config::AlgorithmChoice::Mssa => "temperature levels",
                config::AlgorithmChoice::Efficient => "iterations",
            };
            return Err(interrupted_error(&out, None).context(format!(
                "interrupted during the optimiser, after {levels} complete {steps} (checkpointed \
                 after the last evaluated batch)"
            )));
        }
        Outcome::Stopped { levels } => {
            println!(
                "optimise: stopped after {levels} {}; continue with \
                 `cargo xtask optimise --resume {}`",
                match config.annealing.algorithm {
                    config::AlgorithmChoice::Mssa => "temperature levels",
                    config::AlgorithmChoice::Efficient => "iterations",
                },
                out.display()
            );
            return Ok(());
        }
        Outcome::Finished(finished) => finished,
    };
    let t = Instant::now();
    let best = pool.install(|| BestRun::new(&model, &finished, &config.objective.holdout_seeds))?;
    write_outputs(&out, &context, &model, &finished, &best)?;
    timings.outputs_s = t.elapsed().as_secs_f64();
    timings.total_s = started.elapsed().as_secs_f64();
    write_run_json(
        &out,
        &context,
        &finished,
        &timings,
        n_threads,
        args.resume.as_deref(),
        n_resumed,
    )?;
    crate::report::write_report(&out)?;
    print_summary(&out, &context, &finished, &best, &timings);
    Ok(())
}

/// The best point re-run on every track seed: full reports and the tyre / component names,
/// each scenario's scores, and the hold-out check.
struct BestRun {
    x: Vec<f64>,
    scores: Scores,
    reports: Vec<PerformanceReport>,
    scenarios: Vec<ScenarioScores>,
    holdout: Option<HoldoutCheck>,
    baseline_names: RunNames,
    deflection_before: StaticDeflections,
    deflection_after: StaticDeflections,
}

/// Names of the tyres and gearbox sets of a run, for plot labels.
struct RunNames {
    tyres: Vec<String>,
    components: Vec<String>,
}

impl BestRun {
    fn new(
        model: &VehicleObjective,
        finished: &Finished,
        holdout_seeds: &[u64],
    ) -> anyhow::Result<Self> {
        use monorail_study::driver::ScoredModel as _;
        let record = &finished.records[finished.best_record];
        let x = record.x.clone();
        let scores = model.evaluate(&x).context("re-running the best point")?;
        // The run is deterministic: the re-run must reproduce the recorded scores exactly.
        anyhow::ensure!(
            Some(scores) == record.scores,
            "the re-run of the best point gave {scores:?}, the optimiser recorded {:?}",
            record.scores
        );
        let reports = model.reports_at(&x).context("re-running the best point")?;
        let (_, scenarios) = model.scenario_scores_at(&x)?;
        let holdout = if holdout_seeds.is_empty() {
            None
        } else {
            tracing::info!(
                "hold-out: the best design on track seeds {holdout_seeds:?}, every scenario"
            );
            Some(model.holdout(&x, holdout_seeds).context("the hold-out check")?)
        };
        let vehicle = VehicleModel::new(model.base())?;
        let baseline_names = RunNames {
            tyres: vehicle.tyres().iter().map(|t| t.name.clone()).collect(),
            components: vehicle.gearbox_sets().iter().map(|c| c.name.clone()).collect(),
        };
        let deflection_before = static_deflections(model.base())?;
        let deflection_after = static_deflections(&model.description_at(&x)?)?;
        Ok(Self {
            x,
            scores,
            reports,
            scenarios,
            holdout,
            baseline_names,
            deflection_before,
            deflection_after,
        })
    }
}

/// The metrics that enter the objective, for result.json.
#[derive(Debug, Serialize)]
struct MetricSummary {
    track_seed: u64,
    lateral_sperling: f64,
    vertical_sperling: f64,
    sperling_sum: f64,
    wear_n_per_m2: f64,
    noise_db: f64,
    stress_pa: f64,
}

fn metric_summary(seed: u64, r: &PerformanceReport) -> MetricSummary {
    MetricSummary {
        track_seed: seed,
        lateral_sperling: r.lateral_sperling,
        vertical_sperling: r.vertical_sperling,
        sperling_sum: r.totals.sperling,
        wear_n_per_m2: r.totals.wear_n_per_m2,
        noise_db: r.totals.noise_db,
        stress_pa: r.totals.stress_pa,
    }
}

/// One selected parameter before and after.
#[derive(Debug, Serialize)]
struct ParameterChange {
    name: String,
    unit: &'static str,
    x: f64,
    factor: f64,
    before: f64,
    after: f64,
}

/// A constraint's margin (limit − value)/limit at a point (≥ 0: satisfied).
#[derive(Debug, Serialize)]
struct ConstraintReport {
    name: &'static str,
    limits: &'static str,
    /// (limit − value)/limit; null when no scenario of the duty cycle judges it (no route for
    /// the clearance, no straight run for the side wheels): nothing to limit.
    margin: Option<f64>,
    satisfied: bool,
    /// Within [`ACTIVE_MARGIN`] of its limit: the constraint shapes the optimum.
    active: bool,
}

/// A margin below this fraction of the limit makes a constraint active.
const ACTIVE_MARGIN: f64 = 0.02;

/// An exponent within this fraction of its range of a bound is "at the bound".
const AT_BOUND_FRACTION: f64 = 0.01;

fn constraint_reports(scores: &Scores) -> Vec<ConstraintReport> {
    let Some(margins) = scores.margins else { return Vec::new() };
    CONSTRAINT_NAMES
        .iter()
        .zip(CONSTRAINT_DESCRIPTIONS)
        .zip(margins)
        .map(|((&name, limits), margin)| ConstraintReport {
            name,
            limits,
            margin: (margin != f64::INFINITY).then_some(margin),
            satisfied: margin >= 0.0,
            active: margin < ACTIVE_MARGIN,
        })
        .collect()
}

/// The hold-out check in result.json.
#[derive(Debug, Serialize)]
struct HoldoutReport {
    track_seeds: Vec<u64>,
    ob: f64,
    g: [f64; 4],
    /// (hold-out ob − search ob)/search ob.
    ob_relative_change: f64,
    all_constraints_satisfied: bool,
    constraints: Vec<ConstraintReport>,
    scenarios: Vec<ScenarioScores>,
}

/// `result.json`.
#[derive(Debug, Serialize)]
struct ResultFile {
    schema_version: u32,
    metric_forms: monorail_metrics::MetricForms,
    scenarios: Vec<ScenarioScores>,
    constraints: Vec<ConstraintReport>,
    exponents_at_bound: Vec<String>,
    n_exponents_at_bound: usize,
    holdout: Option<HoldoutReport>,
    ob: f64,
    g1: f64,
    g2: f64,
    g3: f64,
    g4: f64,
    weights: [f64; 4],
    improvement_percent: BTreeMap<&'static str, f64>,
    best_x: BTreeMap<String, f64>,
    parameters: Vec<ParameterChange>,
    metrics_before: Vec<MetricSummary>,
    metrics_after: Vec<MetricSummary>,
    static_deflection_before: StaticDeflections,
    static_deflection_after: StaticDeflections,
    selection_method: config::SelectionMethod,
    algorithm: config::AlgorithmChoice,
    stop_reason: monorail_anneal::StopReason,
    /// MSSA's chain that found the best (None for the efficient optimiser).
    best_chain: Option<usize>,
    evaluations: usize,
    track_seeds: Vec<u64>,
}

fn result_file(
    context: &RunContext,
    model: &VehicleObjective,
    finished: &Finished,
    best: &BestRun,
) -> anyhow::Result<ResultFile> {
    let s = best.scores;
    let improvement = |g: f64| 100.0 * (1.0 - g);
    let improvement_percent = BTreeMap::from([
        ("ob", improvement(s.ob)),
        ("sperling", improvement(s.g[0])),
        ("wear", improvement(s.g[1])),
        ("noise", improvement(s.g[2])),
        ("stress", improvement(s.g[3])),
    ]);
    let after = model.description_at(&best.x)?;
    let mut best_x = BTreeMap::new();
    let mut parameters = Vec::new();
    for &idx in &finished.selection {
        let variable = &model.variables()[idx];
        let id = variable.ids[0];
        let x = best.x[idx];
        best_x.insert(variable.name.clone(), x);
        parameters.push(ParameterChange {
            name: variable.name.clone(),
            unit: id.unit(),
            x,
            factor: correction_factor(x),
            before: id.value(&model.base().vehicle),
            after: id.value(&after.vehicle),
        });
    }
    let seeds = model.track_seeds();
    let exponents_at_bound = at_bound(context, finished, &best.x);
    Ok(ResultFile {
        schema_version: 2,
        metric_forms: model.objective().forms(),
        scenarios: best.scenarios.clone(),
        constraints: constraint_reports(&best.scores),
        n_exponents_at_bound: exponents_at_bound.len(),
        exponents_at_bound,
        holdout: best.holdout.as_ref().map(|h| HoldoutReport {
            track_seeds: h.track_seeds.clone(),
            ob: h.scores.ob,
            g: h.scores.g,
            ob_relative_change: (h.scores.ob - s.ob) / s.ob,
            all_constraints_satisfied: h.scores.feasible(),
            constraints: constraint_reports(&h.scores),
            scenarios: h.scenarios.clone(),
        }),
        ob: s.ob,
        g1: s.g[0],
        g2: s.g[1],
        g3: s.g[2],
        g4: s.g[3],
        weights: model.objective().weights(),
        improvement_percent,
        best_x,
        parameters,
        metrics_before: seeds
            .iter()
            .zip(model.baselines())
            .map(|(&seed, r)| metric_summary(seed, r))
            .collect(),
        metrics_after: seeds
            .iter()
            .zip(&best.reports)
            .map(|(&seed, r)| metric_summary(seed, r))
            .collect(),
        static_deflection_before: best.deflection_before,
        static_deflection_after: best.deflection_after,
        selection_method: context.config.selection.method,
        algorithm: finished.report.algorithm(),
        stop_reason: finished.report.stop_reason(),
        best_chain: match &finished.report {
            OptimiserReport::Mssa(r) => Some(r.best_chain),
            OptimiserReport::Efficient(_) => None,
        },
        evaluations: finished.records.len(),
        track_seeds: seeds.to_vec(),
    })
}

/// The selected exponents within [`AT_BOUND_FRACTION`] of their range of a bound, as
/// `name (lower)` / `name (upper)`.
fn at_bound(context: &RunContext, finished: &Finished, x: &[f64]) -> Vec<String> {
    finished
        .selection
        .iter()
        .filter_map(|&idx| {
            let p = &context.parameters[idx];
            let tol = AT_BOUND_FRACTION * (p.x_max - p.x_min);
            if x[idx] <= p.x_min + tol {
                Some(format!("{} (lower)", p.name))
            } else if x[idx] >= p.x_max - tol {
                Some(format!("{} (upper)", p.name))
            } else {
                None
            }
        })
        .collect()
}

fn write_outputs(
    out: &Path,
    context: &RunContext,
    model: &VehicleObjective,
    finished: &Finished,
    best: &BestRun,
) -> anyhow::Result<()> {
    let names: Vec<String> = context.parameters.iter().map(|p| p.name.clone()).collect();
    let selected: Vec<String> = finished.selection.iter().map(|&i| names[i].clone()).collect();
    let report = &finished.report;
    write_json(&out.join("result.json"), &result_file(context, model, finished, best)?)?;
    let best_description = model.description_at(&best.x)?;
    let mut toml_text = String::from(
        "# The best vehicle of `cargo xtask optimise` (see result.json): the base vehicle with the\n\
         # optimised correction coefficients applied (k = 10^x k0, Eq. 21) and the run options and\n\
         # first track seed the optimiser used. Re-run it with\n\
         #   cargo xtask simulate --vehicle best_vehicle.toml\n\n",
    );
    toml_text.push_str(&best_description.to_toml_string());
    write_atomic(&out.join("best_vehicle.toml"), toml_text.as_bytes())?;
    write_atomic(
        &out.join("evaluations.csv"),
        tables::evaluations_csv(&finished.records, Some(report), &names, None).as_bytes(),
    )?;
    let front = pareto_front(&finished.records);
    write_atomic(
        &out.join("pareto.csv"),
        tables::evaluations_csv(&finished.records, Some(report), &names, Some(&front)).as_bytes(),
    )?;
    write_atomic(&out.join("history.csv"), tables::history_csv(report, &selected).as_bytes())?;
    if let Some(summary) = &finished.sensitivity {
        write_sensitivity(&out.join("sensitivity"), summary)?;
    }
    write_plots(out, model, finished, best, &selected)?;
    Ok(())
}

fn write_sensitivity(dir: &Path, summary: &SensitivitySummary) -> anyhow::Result<()> {
    use std::fmt::Write as _;
    for (idx, output) in summary.outputs.iter().enumerate() {
        let mut text = String::from("name,S1,S1_conf,ST,ST_conf\n");
        for (i, name) in summary.parameters.iter().enumerate() {
            let _ = writeln!(
                text,
                "{name},{},{},{},{}",
                output.first_order[i],
                output.first_order_conf[i],
                output.total[i],
                output.total_conf[i]
            );
        }
        let file = if idx == 0 {
            "indices.csv".to_owned()
        } else {
            format!("indices_{}.csv", output.output)
        };
        write_atomic(&dir.join(file), text.as_bytes())?;
    }
    let primary = &summary.outputs[0];
    let mut order: Vec<usize> = (0..summary.parameters.len()).collect();
    order.sort_by(|&a, &b| primary.total[b].total_cmp(&primary.total[a]));
    let labels: Vec<String> = order.iter().map(|&i| summary.parameters[i].clone()).collect();
    let values: Vec<f64> = order.iter().map(|&i| primary.total[i]).collect();
    let conf: Vec<f64> = order.iter().map(|&i| primary.total_conf[i]).collect();
    BarChart {
        title: &format!("Sobol total-effect indices of ob (N = {})", summary.n_base),
        y_label: "total-effect index ST (dimensionless)",
        labels: &labels,
        groups: vec![("ST".to_owned(), &values)],
        error_bars: Some(&conf),
    }
    .write_svg(&dir.join("total_effect.svg"))?;
    write_json(&dir.join("summary.json"), summary)
}

fn write_plots(
    out: &Path,
    model: &VehicleObjective,
    finished: &Finished,
    best: &BestRun,
    selected: &[String],
) -> anyhow::Result<()> {
    match &finished.report {
        OptimiserReport::Mssa(report) => write_mssa_plots(out, &report.history, selected)?,
        OptimiserReport::Efficient(_) => {
            write_convergence_plot(out, &finished.records)?;
        }
    }
    let before = &model.baselines()[0];
    let after = &best.reports[0];
    let labels: Vec<String> =
        ["g1 Sperling", "g2 wear", "g3 noise", "g4 stress", "ob"].map(String::from).to_vec();
    let ones = vec![1.0; 5];
    let s = best.scores;
    let optimised = vec![s.g[0], s.g[1], s.g[2], s.g[3], s.ob];
    BarChart {
        title: "Normalised metrics before and after optimisation (Eqs. 33-37)",
        y_label: "value relative to the baseline (dimensionless)",
        labels: &labels,
        groups: vec![("before".to_owned(), &ones), ("after".to_owned(), &optimised)],
        error_bars: None,
    }
    .write_svg(&out.join("metrics_before_after.svg"))?;
    let mut sperling_labels = Vec::new();
    let (mut sp_before, mut sp_after) = (Vec::new(), Vec::new());
    for (idx, name) in monorail_vehicle::SENSOR_NAMES.iter().enumerate() {
        if let (Some(b), Some(a)) = (before.sensor_points.get(idx), after.sensor_points.get(idx)) {
            sperling_labels.push(format!("{name} lateral"));
            sp_before.push(b.lateral_sperling);
            sp_after.push(a.lateral_sperling);
            sperling_labels.push(format!("{name} vertical"));
            sp_before.push(b.vertical_sperling);
            sp_after.push(a.vertical_sperling);
        }
    }
    let pair = |title: &str, y_label: &str, labels: &[String], b: &[f64], a: &[f64], file: &str| {
        BarChart {
            title,
            y_label,
            labels,
            groups: vec![("before".to_owned(), b), ("after".to_owned(), a)],
            error_bars: None,
        }
        .write_svg(&out.join(file))
    };
    pair(
        "Sperling index before and after (Fig. 15a)",
        "Sperling index W (dimensionless)",
        &sperling_labels,
        &sp_before,
        &sp_after,
        "sperling_before_after.svg",
    )?;
    let names = &best.baseline_names;
    let wear =
        |r: &PerformanceReport| r.tyres.iter().map(|t| t.wear_index_n_per_m2).collect::<Vec<_>>();
    pair(
        "Wear index of every wheel before and after (Fig. 15b)",
        "wear index WI, N/m²",
        &names.tyres,
        &wear(before),
        &wear(after),
        "wear_before_after.svg",
    )?;
    let stress =
        |r: &PerformanceReport| r.components.iter().map(|c| c.stress_rms_pa).collect::<Vec<_>>();
    pair(
        "Stress of the gearbox bushing sets before and after (Fig. 15c)",
        "r.m.s. dynamic stress, Pa",
        &names.components,
        &stress(before),
        &stress(after),
        "stress_before_after.svg",
    )?;
    let noise =
        |r: &PerformanceReport| r.tyres.iter().map(|t| t.noise_level_db).collect::<Vec<_>>();
    pair(
        "Sound pressure level of every wheel before and after (Fig. 15d-f)",
        "sound pressure level L, dB",
        &names.tyres,
        &noise(before),
        &noise(after),
        "noise_before_after.svg",
    )?;
    Ok(())
}

/// The per-chain annealing plots of the paper's Figs. 14–15 (MSSA only).
fn write_mssa_plots(
    out: &Path,
    history: &[monorail_anneal::LevelRecord],
    selected: &[String],
) -> anyhow::Result<()> {
    let n_chains = history.first().map_or(0, |l| l.chains.len());
    let per_chain = |value: &dyn Fn(&monorail_anneal::ChainLevelRecord) -> f64| {
        (0..n_chains)
            .map(|c| {
                history
                    .iter()
                    .map(|l| (1.0 / l.temperature, value(&l.chains[c])))
                    .filter(|(_, v)| v.is_finite())
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
    };
    let current = per_chain(&|c| c.current_value);
    let best_per_chain = per_chain(&|c| c.best_value);
    let path = per_chain(&|c| c.current_x.first().copied().unwrap_or(f64::NAN));
    let chart = |title: &str, y_label: &str, data: &[Vec<(f64, f64)>], file: &str| {
        LineChart {
            title,
            x_label: "inverse temperature 1/T (1/ob, log scale)",
            y_label,
            log_x: true,
            log_y: false,
            series: data
                .iter()
                .enumerate()
                .map(|(c, points)| Series { name: format!("start {}", c + 1), points })
                .collect(),
        }
        .write_svg(&out.join(file))
    };
    chart(
        "Objective of each start vs inverse temperature (Fig. 14a)",
        "current ob (dimensionless)",
        &current,
        "objective_vs_inverse_temperature.svg",
    )?;
    chart(
        "Best objective of each start vs inverse temperature (Fig. 15a)",
        "best ob so far (dimensionless)",
        &best_per_chain,
        "best_vs_inverse_temperature.svg",
    )?;
    if let Some(first) = selected.first() {
        chart(
            &format!("Optimisation path of {first} vs inverse temperature (Fig. 14b)"),
            &format!("current x of {first} (log10 of k/k0)"),
            &path,
            "path_vs_inverse_temperature.svg",
        )?;
    }
    Ok(())
}

/// Best ob so far and each evaluation's ob against the evaluation count, over the optimiser's
/// evaluations (the efficient optimiser has no chains or temperature levels to plot against).
fn write_convergence_plot(out: &Path, records: &[EvaluationRecord]) -> anyhow::Result<()> {
    let mut best = f64::INFINITY;
    let (mut each, mut best_so_far) = (Vec::new(), Vec::new());
    let baseline = records.iter().find(|r| r.stage == Stage::Baseline).and_then(|r| r.scores);
    if let Some(b) = baseline {
        best = b.ob;
    }
    for (n, record) in records.iter().filter(|r| r.stage == Stage::Annealing).enumerate() {
        if let Some(scores) = record.scores {
            each.push(((n + 1) as f64, scores.ob));
            best = best.min(scores.ob);
        }
        if best.is_finite() {
            best_so_far.push(((n + 1) as f64, best));
        }
    }
    LineChart {
        title: "Objective against optimiser evaluations",
        x_label: "optimiser evaluations",
        y_label: "ob (dimensionless)",
        log_x: false,
        log_y: false,
        series: vec![
            Series { name: "each valid evaluation".to_owned(), points: &each },
            Series { name: "best so far (with the baseline)".to_owned(), points: &best_so_far },
        ],
    }
    .write_svg(&out.join("convergence.svg"))
}

/// `run.json`.
#[derive(Debug, Serialize)]
struct RunFile<'a> {
    schema_version: u32,
    command: &'static str,
    version: &'static str,
    started_with_version: &'a str,
    config: &'a OptimiseConfig,
    seed: u64,
    vehicle: &'a str,
    track_seeds: &'a [u64],
    threads: usize,
    resumed_from: Option<String>,
    evaluations: EvaluationCounts,
    divergent_examples: Vec<String>,
    annealing: AnnealingSummary,
    selected_parameters: Vec<String>,
    wall_time_s: &'a Timings,
    evaluations_per_s: f64,
}

#[derive(Debug, Serialize)]
struct EvaluationCounts {
    total: usize,
    sensitivity: usize,
    annealing: usize,
    valid: usize,
    divergent_filtered: usize,
}

#[derive(Debug, Serialize)]
struct AnnealingSummary {
    algorithm: config::AlgorithmChoice,
    stop_reason: monorail_anneal::StopReason,
    /// Temperature levels (MSSA) or iterations (efficient).
    levels: usize,
    batches: u64,
    initial_temperature: Option<f64>,
    final_temperature: Option<f64>,
    failed: u64,
    non_finite: u64,
}

fn write_run_json(
    out: &Path,
    context: &RunContext,
    finished: &Finished,
    timings: &Timings,
    threads: usize,
    resumed_from: Option<&Path>,
    n_resumed: usize,
) -> anyhow::Result<()> {
    let records = &finished.records;
    let invalid: Vec<&String> = records.iter().filter_map(|r| r.error.as_ref()).collect();
    let n_annealing = records.iter().filter(|r| r.stage == Stage::Annealing).count();
    let n_sensitivity = records.iter().filter(|r| r.stage == Stage::Sensitivity).count();
    let report = &finished.report;
    let evaluated_now = timings.sensitivity_s + timings.annealing_s;
    let file = RunFile {
        schema_version: 1,
        command: "optimise",
        version: env!("CARGO_PKG_VERSION"),
        started_with_version: &context.version,
        config: &context.config,
        seed: context.config.seed,
        vehicle: &context.vehicle_source,
        track_seeds: &context.track_seeds,
        threads,
        resumed_from: resumed_from.map(|p| p.display().to_string()),
        evaluations: EvaluationCounts {
            total: records.len(),
            sensitivity: n_sensitivity,
            annealing: n_annealing,
            valid: records.len() - invalid.len(),
            divergent_filtered: invalid.len(),
        },
        divergent_examples: invalid.iter().take(10).map(|s| (*s).clone()).collect(),
        annealing: AnnealingSummary {
            algorithm: report.algorithm(),
            stop_reason: report.stop_reason(),
            levels: report.n_steps(),
            batches: report.stats().n_batches,
            initial_temperature: match report {
                OptimiserReport::Mssa(r) => r.initial_temperature,
                OptimiserReport::Efficient(r) => r.history.first().map(|it| it.temperature),
            },
            final_temperature: match report {
                OptimiserReport::Mssa(r) => r.final_temperature,
                OptimiserReport::Efficient(r) => r.history.last().map(|it| it.temperature),
            },
            failed: report.stats().n_failed,
            non_finite: report.stats().n_non_finite,
        },
        selected_parameters: finished
            .selection
            .iter()
            .map(|&i| context.parameters[i].name.clone())
            .collect(),
        wall_time_s: timings,
        // Only the evaluations of this process over its own wall time: a resumed run's
        // earlier records took their time in the earlier process.
        evaluations_per_s: if evaluated_now > 0.0 {
            records.len().saturating_sub(n_resumed) as f64 / evaluated_now
        } else {
            0.0
        },
    };
    write_json(&out.join("run.json"), &file)
}

fn print_summary(
    out: &Path,
    context: &RunContext,
    finished: &Finished,
    best: &BestRun,
    timings: &Timings,
) {
    let s = best.scores;
    let n_invalid = finished.records.iter().filter(|r| r.error.is_some()).count();
    println!(
        "optimise: {} parameters, {} evaluations ({n_invalid} invalid: diverged or outside the \
         constraints, filtered) in {:.0} s",
        finished.selection.len(),
        finished.records.len(),
        timings.total_s
    );
    println!("  ob = {:.4} ({:+.1} % vs the baseline ob = 1)", s.ob, 100.0 * (1.0 - s.ob));
    for (label, g) in ["g1 Sperling", "g2 wear", "g3 noise", "g4 stress"].iter().zip(s.g) {
        println!("  {label:<12} {g:.4} ({:+.1} %)", 100.0 * (1.0 - g));
    }
    println!("  best x (k = 10^x k0):");
    for &idx in &finished.selection {
        println!(
            "    {:<32} x = {:+.4} (factor {:.3})",
            context.parameters[idx].name,
            best.x[idx],
            correction_factor(best.x[idx])
        );
    }
    let reports = constraint_reports(&s);
    if !reports.is_empty() {
        let allowance = context.config.constraints.search_allowance;
        println!(
            "  constraint margins (limit - value)/limit on the search's draws, against limits \
             tightened by {:.0} %, active below {ACTIVE_MARGIN}:",
            1e2 * allowance
        );
        for c in &reports {
            let flag = if !c.satisfied {
                "  VIOLATED"
            } else if c.active {
                "  active"
            } else {
                ""
            };
            match c.margin {
                Some(m) => println!("    {:<34} {m:+.4}{flag}", c.name),
                None => println!("    {:<34} not judged by any scenario", c.name),
            }
        }
    }
    let bound = at_bound(context, finished, &best.x);
    println!(
        "  exponents at a bound: {} of {}{}",
        bound.len(),
        finished.selection.len(),
        if bound.is_empty() { String::new() } else { format!(" ({})", bound.join(", ")) }
    );
    if let Some(h) = &best.holdout {
        let worst = h.scores.worst_margin().map_or(String::new(), |(i, m)| {
            format!("; smallest margin {} {m:+.4}", CONSTRAINT_NAMES[i])
        });
        println!(
            "  hold-out (track seeds {:?}, every scenario, nominal limits): ob = {:.4} ({:+.1} % \
             vs the search's), constraints {}{worst}",
            h.track_seeds,
            h.scores.ob,
            100.0 * (h.scores.ob - s.ob) / s.ob,
            if h.scores.feasible() { "all satisfied" } else { "VIOLATED" },
        );
    }
    let (b, a) = (best.deflection_before, best.deflection_after);
    println!(
        "  largest static tyre deflection at the base load case, mm: driving {:.1} -> {:.1}, \
         guide {:.1} -> {:.1}, stable {:.1} -> {:.1}",
        1e3 * b.driving_m,
        1e3 * a.driving_m,
        1e3 * b.guide_m,
        1e3 * a.guide_m,
        1e3 * b.stable_m,
        1e3 * a.stable_m
    );
    println!(
        "results in {}: result.json, best_vehicle.toml, history.csv, evaluations.csv, \
         pareto.csv, run.json, *.svg, report.html",
        out.display()
    );
}

/// What `cargo xtask sensitivity --vehicle` takes: the optimise configuration's vehicle,
/// simulation, objective and `[selection]` settings, with a few overrides.
#[derive(Debug, Clone)]
pub(crate) struct VehicleSensitivityArgs {
    /// Optimise configuration (TOML), as for `optimise --config`.
    pub(crate) config: Option<PathBuf>,
    /// Preset under the config file.
    pub(crate) preset: Option<PresetArg>,
    /// Master seed (scrambling and bootstrap).
    pub(crate) seed: Option<u64>,
    /// Base sample size N (overrides `selection.samples`).
    pub(crate) samples: Option<usize>,
    /// Parameters to keep (overrides `selection.top_k`).
    pub(crate) top_k: Option<usize>,
    /// Worker threads.
    pub(crate) threads: Option<NonZeroUsize>,
    /// Output directory.
    pub(crate) out: PathBuf,
    /// Warnings only.
    pub(crate) quiet: bool,
    /// Where the batches run.
    pub(crate) backend: BackendArgs,
}

/// `cargo xtask sensitivity --vehicle`: the optimise pipeline's baseline and Sobol step alone
/// (Eqs. 38–49 over the whole catalogue, common random numbers), without the annealing.
/// Writes `indices.csv`, `indices_<g>.csv`, `total_effect.svg`, `summary.json`,
/// `evaluations.csv` and `selection.toml` — a partial optimise configuration with the top-k
/// names as a given selection — to `args.out`.
pub(crate) fn run_sensitivity(args: VehicleSensitivityArgs) -> anyhow::Result<()> {
    let session = Session::start(&args.backend)?;
    if session.is_worker() {
        return session.serve(args.threads, VehicleSpec::build_rows);
    }
    let progress = Progress::init(args.quiet);
    let started = Instant::now();
    let mut context = prepare_inputs(args.config.as_deref(), args.preset, args.seed)?;
    let n_params = context.parameters.len();
    let selection = &mut context.config.selection;
    selection.method = config::SelectionMethod::Sobol;
    if let Some(n) = args.samples {
        if n < 2 {
            return Err(input_error(format!("--samples: must be at least 2, got {n}")));
        }
        selection.samples = n;
    }
    if let Some(k) = args.top_k {
        if k == 0 || k > n_params {
            return Err(input_error(format!(
                "--top-k: must be 1..={n_params} (the catalogue's size), got {k}"
            )));
        }
        selection.top_k = k;
    }
    let config = &context.config;
    let base = VehicleDescription::from_toml_str(&context.vehicle_toml)
        .context("invariant: the prepared vehicle parses")?;
    // No annealing here: only the baseline and the Sobol design.
    crate::limits::check("sensitivity", &estimate(&context, &base, args.threads, false))?;
    let _lock = crate::output::lock_output_dir(&args.out, "--out")?;
    let names: Vec<String> = context.parameters.iter().map(|p| p.name.clone()).collect();
    // The Sobol step analyses the unconstrained model: no margins to compute.
    let mut unconstrained = config.clone();
    unconstrained.constraints.enabled = false;
    let (pool, _) = pipeline::thread_pool(args.threads)?;
    let bars = DriverBars::new(&progress);
    let settings = DriverSettings {
        parameters: &context.parameters,
        selection: &config.selection,
        annealing: &config.annealing,
        seed: config.seed,
        stop_after_levels: None,
        progress: &bars,
    };
    let spec = VehicleSpec {
        config: unconstrained.clone(),
        vehicle_toml: context.vehicle_toml.clone(),
        names: names.clone(),
        track_seeds: context.track_seeds.clone(),
    }
    .to_bytes()?;
    let (selected, summary, records) = session.run(&spec, String::new, &pool, |dispatcher| {
        let model = VehicleObjective::from_config(
            base,
            &unconstrained,
            &names,
            context.track_seeds.clone(),
        )?;
        let scored = Scored::new(&model, dispatcher);
        let mut records = vec![driver::baseline(&scored, &settings)?];
        let (selected, summary, sobol_records) = driver::select(&scored, &settings)?;
        records.extend(sobol_records);
        Ok((selected, summary, records))
    })?;
    let summary = summary.context("invariant: the Sobol step returns its summary")?;
    let out = &args.out;
    write_sensitivity(out, &summary)?;
    write_atomic(
        &out.join("evaluations.csv"),
        tables::evaluations_csv(&records, None, &names, None).as_bytes(),
    )?;
    let selected_names: Vec<&str> = selected.iter().map(|&i| names[i].as_str()).collect();
    write_atomic(
        &out.join("selection.toml"),
        selection_toml(&summary, &selected_names).as_bytes(),
    )?;
    crate::report::write_report(out)?;
    let primary = &summary.outputs[0];
    println!(
        "sensitivity: {} parameters, N = {}, {} runs in {:.0} s; top {} by total effect on ob:",
        names.len(),
        summary.n_base,
        records.len(),
        started.elapsed().as_secs_f64(),
        selected.len()
    );
    for &i in &selected {
        println!(
            "  {:<32} ST = {:.4} ± {:.4}   S1 = {:.4} ± {:.4}",
            names[i],
            primary.total[i],
            primary.total_conf[i],
            primary.first_order[i],
            primary.first_order_conf[i]
        );
    }
    for warning in &summary.warnings {
        println!("  warning: {warning}");
    }
    println!(
        "results in {}: indices.csv, indices_<g>.csv, total_effect.svg, summary.json, \
         evaluations.csv, selection.toml, report.html",
        out.display()
    );
    Ok(())
}

/// `selection.toml`: the top-k names as a `[selection]` table that `optimise --config` accepts.
fn selection_toml(summary: &SensitivitySummary, selected: &[&str]) -> String {
    use std::fmt::Write as _;
    let mut text = format!(
        "# Written by `cargo xtask sensitivity --vehicle`: the {} parameters with the largest\n\
         # Sobol total-effect index of ob (N = {}, {} runs). Use it as (part of) an optimise\n\
         # configuration: `cargo xtask optimise --config selection.toml`.\n\n[selection]\n\
         method = \"given\"\nparameters = [\n",
        selected.len(),
        summary.n_base,
        summary.n_runs
    );
    for name in selected {
        let _ = writeln!(text, "    \"{name}\",");
    }
    text.push_str("]\n");
    text
}
