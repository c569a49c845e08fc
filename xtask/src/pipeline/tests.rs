//! Unit tests of the pipeline plumbing: field location, config files and their errors, and the
//! driver's checkpoints through the checkpoint files (stop, then resume from `checkpoint/` on
//! another thread count, bit-identical to an uninterrupted run). The method itself is tested in
//! `monorail-study`.

use std::path::{Path, PathBuf};

use super::{
    checkpoint::{self, CheckpointWriter},
    config::{self, AlgorithmChoice, PresetName, SelectionMethod},
    driver::{self, DriverSettings, Outcome, ParameterSpec, ScoredModel, Start},
    evaluations::{N_CONSTRAINTS, Scores},
    input::locate_field,
    progress::{DriverBars, Progress},
};
use monorail_vehicle::ParameterCatalogue;

/// A fresh, empty scratch directory for one test (under the system temp dir).
fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("monorail-xtask-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("creating a scratch directory");
    dir
}

#[test]
fn locates_fields_in_tables_dotted_keys_and_arrays() {
    let text = "seed = 1\n[annealing]\ncooling_factor = 0.9\nstep.initial_scale = 0.1\n\
                [selection]\nparameters = [\"a\"]\n[[parameter]]\nx_min = 0\n[[parameter]]\n\
                x_min = 1\n[selection.bounds]\n\"front.air_spring.cz\" = [0.1, 0.0]\n";
    assert_eq!(locate_field(text, "seed"), Some(1));
    assert_eq!(locate_field(text, "annealing.cooling_factor"), Some(3));
    assert_eq!(locate_field(text, "annealing.step.initial_scale"), Some(4));
    assert_eq!(locate_field(text, "selection.parameters"), Some(6));
    assert_eq!(locate_field(text, "parameter[0].x_min"), Some(8));
    assert_eq!(locate_field(text, "parameter[1].x_min"), Some(10));
    assert_eq!(locate_field(text, "selection.bounds.front.air_spring.cz"), Some(12));
    assert_eq!(locate_field(text, "annealing.trials_per_level"), None);
}

fn load_text(name: &str, text: &str) -> anyhow::Result<config::OptimiseConfig> {
    let dir = scratch_dir(name);
    let path = dir.join("optimise.toml");
    std::fs::write(&path, text).expect("writing a test config");
    let (config, source) = config::load(Some(&path), None, None)?;
    config::validate(&config, &source, &ParameterCatalogue::safege_default())?;
    Ok(config)
}

#[test]
fn a_partial_file_overrides_only_its_fields() {
    let config = load_text("partial", "preset = \"paper\"\n[annealing]\nn_starts = 3\n").unwrap();
    let paper = config::preset(PresetName::Paper);
    assert_eq!(config.annealing.n_starts, 3);
    assert_eq!(config.annealing.trials_per_level, paper.annealing.trials_per_level);
    assert_eq!(config.selection, paper.selection);
}

#[test]
fn bad_config_fields_are_named_with_their_line() {
    let cases: [(&str, &str, &[&str]); 6] = [
        ("unknown", "[annealing]\nn_stars = 3\n", &["line 2", "n_stars"]),
        ("syntax", "seed = \n", &["line 1"]),
        ("speed", "[simulation]\nspeed_kmh = -5.0\n", &["line 2", "simulation.speed_kmh"]),
        ("duration", "[simulation]\n\nduration_s = -1.0\n", &["line 3", "duration_s"]),
        (
            "bounds",
            "[selection.bounds]\n\"both.air_spring.cz\" = [0.2, -0.2]\n",
            &["line 2", "both.air_spring.cz", "below"],
        ),
        (
            "name",
            "[selection]\nparameters = [\"front.air_sprng.cz\"]\n",
            &["line 2", "unknown parameter", "front.air_spring.cz"],
        ),
    ];
    for (name, text, needles) in cases {
        let err = load_text(name, text).expect_err(name);
        let message = format!("{err:#}");
        assert!(crate::output::is_input_error(&err), "{name}: not an input error: {message}");
        assert!(message.contains("optimise.toml"), "{name}: no file name in: {message}");
        for needle in needles {
            assert!(message.contains(needle), "{name}: `{needle}` missing in: {message}");
        }
    }
}

/// An analytic model with separable quadratic metrics, g(0) = 1, minimum inside the box, and a
/// "diverging" corner (x₀ > 0.35) that returns an error.
struct Quadratic;

impl Quadratic {
    const CENTRES: [[f64; 4]; 4] = [
        [0.3, -0.2, 0.1, 0.0],
        [0.1, 0.2, -0.3, 0.25],
        [-0.2, 0.0, 0.2, -0.1],
        [0.0, 0.1, 0.0, 0.3],
    ];
}

impl ScoredModel for Quadratic {
    type Error = String;

    fn evaluate(&self, x: &[f64]) -> Result<Scores, String> {
        if x[0] > 0.35 {
            return Err(format!("diverged at x0 = {}", x[0]));
        }
        let mut g = [0.0; 4];
        for (i, g_i) in g.iter_mut().enumerate() {
            let centre = Self::CENTRES[i];
            let at = |x: &[f64]| -> f64 {
                1.0 + x.iter().enumerate().map(|(j, v)| (v - centre[j % 4]).powi(2)).sum::<f64>()
            };
            *g_i = at(x) / at(&vec![0.0; x.len()]);
        }
        Ok(Scores::new(g, g.iter().sum::<f64>() * 0.25))
    }
}

/// [`Quadratic`] with constraints, as the vehicle objective has them: a band of the box
/// (|x₁| > 0.3, where the quadratic's minimum for g₂ sits at 0.2) is infeasible, so annealing
/// records hold both scores and an error; the other margins are satisfied.
struct ConstrainedQuadratic;

impl ConstrainedQuadratic {
    const NAMES: [&'static str; N_CONSTRAINTS] = ["band", "c1", "c2", "c3", "c4", "c5", "c6", "c7"];
}

impl ScoredModel for ConstrainedQuadratic {
    type Error = String;

    fn evaluate(&self, x: &[f64]) -> Result<Scores, String> {
        let plain = Quadratic.evaluate(x)?;
        let mut margins = [0.5; N_CONSTRAINTS];
        margins[0] = (0.3 - x[1].abs()) / 0.3;
        Ok(Scores::with_margins(plain.g, plain.ob, margins))
    }

    fn constraint_names(&self) -> &[&'static str] {
        &Self::NAMES
    }
}

fn parameters(n: usize) -> Vec<ParameterSpec> {
    (0..n).map(|i| ParameterSpec { name: format!("p{i}"), x_min: -0.5, x_max: 0.5 }).collect()
}

fn small_config(method: SelectionMethod, algorithm: AlgorithmChoice) -> config::OptimiseConfig {
    let mut c = config::preset(PresetName::Quick);
    c.annealing.algorithm = algorithm;
    c.annealing.batch_size = 4;
    c.selection.method = method;
    c.selection.parameters = vec!["p0".into(), "p2".into(), "p3".into()];
    c.selection.samples = 16;
    c.selection.top_k = 3;
    c.selection.resamples = 20;
    c.annealing.n_starts = 3;
    c.annealing.probe_trials = 3;
    c.annealing.trials_per_level = 8;
    c.annealing.cooling_factor = 0.6;
    c.annealing.max_evaluations = 400;
    c
}

/// Runs the driver on [`Quadratic`] in a private pool of `threads` threads, as `optimise
/// --threads` does.
fn run_driver(
    config: &config::OptimiseConfig,
    threads: usize,
    checkpoint_dir: Option<&Path>,
    stop_after_levels: Option<u32>,
    resume: bool,
) -> Outcome {
    run_model(&Quadratic, config, threads, checkpoint_dir, stop_after_levels, resume)
}

/// [`run_driver`] on any model.
fn run_model<M: ScoredModel>(
    model: &M,
    config: &config::OptimiseConfig,
    threads: usize,
    checkpoint_dir: Option<&Path>,
    stop_after_levels: Option<u32>,
    resume: bool,
) -> Outcome {
    let params = parameters(6);
    let progress = Progress::silent();
    let bars = DriverBars::new(&progress);
    let settings = DriverSettings {
        parameters: &params,
        selection: &config.selection,
        annealing: &config.annealing,
        seed: config.seed,
        stop_after_levels,
        progress: &bars,
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut writer = checkpoint_dir.map(CheckpointWriter::new);
        let start = if resume {
            let dir = checkpoint_dir.unwrap();
            let meta: checkpoint::Meta<(), driver::SensitivitySummary> =
                checkpoint::read_meta(dir, |_: &()| params.len()).unwrap();
            let bounds: Vec<(f64, f64)> = params.iter().map(|p| (p.x_min, p.x_max)).collect();
            let (state, records, digest) = checkpoint::read_state(dir, &bounds).unwrap();
            writer = Some(CheckpointWriter::resume(dir, &state, digest));
            Start {
                selection: meta.selection.unwrap(),
                sensitivity: meta.sensitivity,
                records,
                state: state.optimiser,
            }
        } else {
            let mut records = vec![driver::baseline(model, &settings).unwrap()];
            let (selection, sensitivity, sobol) = driver::select(model, &settings).unwrap();
            records.extend(sobol);
            if let Some(w) = writer.as_mut() {
                w.write_meta(&(), Some(&selection), sensitivity.as_ref()).unwrap();
                w.write(&records, None).unwrap();
            }
            Start { selection, sensitivity, records, state: None }
        };
        driver::anneal_stage(
            model,
            &settings,
            start,
            writer.as_mut().map(|w| w as &mut dyn driver::CheckpointSink),
        )
        .unwrap()
    })
}

fn finished(outcome: Outcome) -> driver::Finished {
    match outcome {
        Outcome::Finished(f) => *f,
        Outcome::Stopped { levels } => panic!("stopped after {levels} levels"),
    }
}

#[test]
fn stop_and_resume_gives_the_uninterrupted_result() {
    // Through the checkpoint files, for both optimisers.
    for algorithm in [AlgorithmChoice::Efficient, AlgorithmChoice::Mssa] {
        let config = small_config(SelectionMethod::Sobol, algorithm);
        let reference = finished(run_driver(&config, 2, None, None, false));
        assert!(reference.report.n_steps() > 3, "{algorithm:?}: too few steps to interrupt");
        let dir = scratch_dir(&format!("resume-{}", algorithm.name()));
        match run_driver(&config, 2, Some(&dir), Some(2), false) {
            Outcome::Stopped { levels } => assert_eq!(levels, 2),
            Outcome::Finished(_) => panic!("{algorithm:?}: the run did not stop"),
        }
        // Resume on a different thread count: still identical.
        let resumed = finished(run_driver(&config, 1, Some(&dir), None, true));
        assert_eq!(resumed.records, reference.records, "{algorithm:?}");
        assert_eq!(resumed.report, reference.report, "{algorithm:?}");
        assert_eq!(resumed.best_record, reference.best_record);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_constrained_run_stops_and_resumes_to_the_uninterrupted_result() {
    // Infeasible trials are recorded with their scores and an error; the checkpoint must take
    // them back (a resume of a constrained run once refused exactly these records).
    for algorithm in [AlgorithmChoice::Efficient, AlgorithmChoice::Mssa] {
        let mut config = small_config(SelectionMethod::Given, algorithm);
        config.selection.parameters = vec!["p0".into(), "p1".into(), "p3".into()];
        let reference = finished(run_model(&ConstrainedQuadratic, &config, 2, None, None, false));
        let infeasible = reference
            .records
            .iter()
            .filter(|r| r.scores.is_some_and(|s| !s.feasible()) && r.error.is_some())
            .count();
        assert!(infeasible > 0, "{algorithm:?}: no infeasible record to checkpoint");
        let best = &reference.records[reference.best_record];
        assert!(best.scores.is_some_and(|s| s.feasible()), "{algorithm:?}: an infeasible best");
        let dir = scratch_dir(&format!("resume-constrained-{}", algorithm.name()));
        match run_model(&ConstrainedQuadratic, &config, 2, Some(&dir), Some(2), false) {
            Outcome::Stopped { levels } => assert_eq!(levels, 2),
            Outcome::Finished(_) => panic!("{algorithm:?}: the run did not stop"),
        }
        let bounds: Vec<(f64, f64)> = parameters(6).iter().map(|p| (p.x_min, p.x_max)).collect();
        let (_, saved, _) = checkpoint::read_state(&dir, &bounds).unwrap();
        assert!(
            saved.iter().any(|r| r.scores.is_some_and(|s| !s.feasible())),
            "{algorithm:?}: the checkpoint holds no infeasible record"
        );
        let resumed =
            finished(run_model(&ConstrainedQuadratic, &config, 1, Some(&dir), None, true));
        assert_eq!(resumed.records, reference.records, "{algorithm:?}");
        assert_eq!(resumed.report, reference.report, "{algorithm:?}");
        assert_eq!(resumed.best_record, reference.best_record);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn the_documented_example_config_is_valid() {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/config.md"))
            .expect("reading docs/config.md");
    let start = doc.find("```toml\n").expect("docs/config.md has a TOML example") + 8;
    let example = &doc[start..start + doc[start..].find("```").expect("closed block")];
    let config = load_text("docs-example", example).expect("the documented example validates");
    assert_eq!(config.simulation.track_seeds, vec![1, 2, 3]);
    assert_eq!(config.selection.bounds["front.air_spring.cz"], [-0.3, 0.3]);
    // Fields the example does not set come from the quick preset.
    assert_eq!(config.annealing.n_starts, config::preset(PresetName::Quick).annealing.n_starts);
}

/// Rewrites `state.json` of `dir` through `edit` and recomputes its optimiser digest, so that
/// only the field checks (not the digest) can catch the edit.
fn edit_state(dir: &Path, edit: impl Fn(&mut serde_json::Value)) {
    let path = dir.join("state.json");
    let mut state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut state["optimiser"]["state"]);
    state["optimiser_digest"] = checkpoint::digest_of(&state["optimiser"]).unwrap().into();
    std::fs::write(&path, serde_json::to_string(&state).unwrap()).unwrap();
}

/// The error of resuming the checkpoint in `dir`: reading it, then validating its optimiser
/// state against the selection's box (as `optimise --resume` does).
fn resume_error(dir: &Path, params: &[ParameterSpec]) -> String {
    let bounds: Vec<(f64, f64)> = params.iter().map(|p| (p.x_min, p.x_max)).collect();
    let result = (|| -> anyhow::Result<()> {
        let meta: checkpoint::Meta<(), driver::SensitivitySummary> =
            checkpoint::read_meta(dir, |_: &()| params.len())?;
        let (state, _, _) = checkpoint::read_state(dir, &bounds)?;
        let selection = meta.selection.unwrap();
        let lower = selection.iter().map(|&i| bounds[i].0).collect();
        let upper = selection.iter().map(|&i| bounds[i].1).collect();
        let b = monorail_anneal::Bounds::new(lower, upper)?;
        match state.optimiser.unwrap() {
            driver::OptimiserState::Mssa(s) => s.validate(&b)?,
            driver::OptimiserState::Efficient(s) => s.validate(&b)?,
        }
        Ok(())
    })();
    format!("{:#}", result.expect_err("the edited checkpoint was accepted"))
}

#[test]
fn edited_checkpoints_are_refused_naming_the_file_and_field() {
    let params = parameters(6);
    let fresh = |algorithm| {
        let config = small_config(SelectionMethod::Given, algorithm);
        let dir = scratch_dir(&format!("edited-{}", rand_name()));
        match run_driver(&config, 1, Some(&dir), Some(2), false) {
            Outcome::Stopped { levels } => assert_eq!(levels, 2),
            Outcome::Finished(_) => panic!("the run did not stop"),
        }
        dir
    };
    let efficient = AlgorithmChoice::Efficient;
    // The digests: an edited record, an edited optimiser state, an edited context.
    let dir = fresh(efficient);
    let chunk = dir.join("records-000001.json");
    let text = std::fs::read_to_string(&chunk).unwrap();
    let mut records: serde_json::Value = serde_json::from_str(&text).unwrap();
    records[0]["scores"]["ob"] = 1e-9.into();
    std::fs::write(&chunk, serde_json::to_string(&records).unwrap()).unwrap();
    let err = resume_error(&dir, &params);
    assert!(err.contains("records_digest") && err.contains("state.json"), "{err}");
    let dir = fresh(efficient);
    let path = dir.join("state.json");
    let mut edited: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edited["optimiser"]["state"]["iteration_idx"] = 999.into();
    std::fs::write(&path, serde_json::to_string(&edited).unwrap()).unwrap();
    let err = resume_error(&dir, &params);
    assert!(err.contains("field `optimiser`") && err.contains("digest"), "{err}");
    let dir = fresh(efficient);
    let path = dir.join("meta.json");
    let mut meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    meta["selection"] = serde_json::json!([0, 0, 1]);
    std::fs::write(&path, serde_json::to_string(&meta).unwrap()).unwrap();
    let err = resume_error(&dir, &params);
    assert!(err.contains("meta.json") && err.contains("selection[1]"), "{err}");
    // The field checks, with the digest recomputed: counters, points, random state.
    type Edit = fn(&mut serde_json::Value);
    let cases: [(AlgorithmChoice, &str, Edit); 8] = [
        (AlgorithmChoice::Mssa, "level_idx", |m| m["level_idx"] = 999.into()),
        (AlgorithmChoice::Mssa, "current_x", |m| m["chains"][0]["current_x"][0] = 1e300.into()),
        (AlgorithmChoice::Mssa, "rng", |m| {
            m["chains"][1]["rng"] = serde_json::json!({ "s": [0, 0, 0, 0] })
        }),
        (AlgorithmChoice::Mssa, "trial_idx", |m| m["trial_idx"] = 100_000.into()),
        (efficient, "current_x", |m| m["current_x"][0] = (-1e300).into()),
        (efficient, "rng", |m| m["rng"] = serde_json::json!({ "s": [0, 0, 0, 0] })),
        (efficient, "stats", |m| m["stats"]["n_evaluations"] = 1_000_000.into()),
        (efficient, "temperature", |m| m["temperature"] = (-1.0).into()),
    ];
    for (algorithm, field, edit) in cases {
        let dir = fresh(algorithm);
        edit_state(&dir, edit);
        let err = resume_error(&dir, &params);
        assert!(err.contains(field), "{algorithm:?} {field}: {err}");
    }
}

/// A name unique within this process.
fn rand_name() -> usize {
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    N.fetch_add(1, std::sync::atomic::Ordering::SeqCst)
}

/// A sink that keeps the Sobol step's checkpoints in memory and asks to stop after `stop_at`
/// saves.
struct MemorySink {
    saved: Vec<Vec<crate::pipeline::evaluations::EvaluationRecord>>,
    stop_at: usize,
}

impl driver::CheckpointSink for MemorySink {
    fn save(
        &mut self,
        _: &[crate::pipeline::evaluations::EvaluationRecord],
        _: &driver::OptimiserState,
    ) -> Result<(), String> {
        Ok(())
    }

    fn save_records(
        &mut self,
        records: &[crate::pipeline::evaluations::EvaluationRecord],
    ) -> Result<(), String> {
        self.saved.push(records.to_vec());
        Ok(())
    }

    fn stop_requested(&self) -> bool {
        self.saved.len() >= self.stop_at
    }
}

#[test]
fn an_interrupted_sobol_step_resumes_to_the_same_selection() {
    let mut config = small_config(SelectionMethod::Sobol, AlgorithmChoice::Efficient);
    config.selection.samples = 32; // 32 × (6 + 2) = 256 rows: four 64-row checkpoints
    let params = parameters(6);
    let progress = Progress::silent();
    let bars = DriverBars::new(&progress);
    let settings = DriverSettings {
        parameters: &params,
        selection: &config.selection,
        annealing: &config.annealing,
        seed: config.seed,
        stop_after_levels: None,
        progress: &bars,
    };
    let head = vec![driver::baseline(&Quadratic, &settings).unwrap()];
    let reference = driver::select(&Quadratic, &settings).unwrap();
    let mut sink = MemorySink { saved: Vec::new(), stop_at: 2 };
    let err =
        driver::select_checkpointed(&Quadratic, &settings, &head, Vec::new(), Some(&mut sink))
            .unwrap_err();
    assert!(matches!(err, monorail_study::StudyError::Interrupted { n_records: 129 }), "{err}");
    let last = sink.saved.last().unwrap().clone();
    assert_eq!(last.len(), 1 + 2 * driver::SOBOL_CHECKPOINT_ROWS);
    // Resume from the last checkpoint (another thread count): the same selection, summary and
    // records, bit for bit.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let resumed = pool
        .install(|| {
            driver::select_checkpointed(&Quadratic, &settings, &head, last[1..].to_vec(), None)
        })
        .unwrap();
    assert_eq!(resumed, reference);
    // A checkpoint of another design is refused, not mixed in.
    let mut other = last[1..].to_vec();
    other[3].x[0] += 1e-3;
    let err = driver::select_checkpointed(&Quadratic, &settings, &head, other, None).unwrap_err();
    assert!(err.to_string().contains("another design"), "{err}");
}
