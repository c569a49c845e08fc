//! The MPI backend over in-process ranks ([`monorail_mpi::local_group`]): the driver and the
//! annealing give bit for bit the threaded run's records and reports for any rank and thread
//! count, and a worker's panic ends the job naming the rank and the evaluation.

use std::{num::NonZeroUsize, time::Duration};

use monorail_anneal as anneal;
use monorail_mpi::{LocalTransport, RootSettings, local_group};
use monorail_study::{
    config::{self, AlgorithmChoice, PresetName, SelectionMethod},
    driver::{self, DriverSettings, Finished, Outcome, ParameterSpec, ScoredModel, Start},
    evaluations::{N_CONSTRAINTS, Scores},
};

use super::{
    ProblemRows, ScatteredProblem, Scored, ScoresRows, decode_scores, encode_scores, root_on,
    serve_on,
};

/// A quadratic in 6 parameters with every kind of row: errors (x₀ > 0.3), margins whose sign
/// varies (x₁ − x₂ + 0.4), an infeasible region (x₃ < −0.4) and no margins when x₄ > 0.
struct Bowl;

impl ScoredModel for Bowl {
    type Error = String;

    fn evaluate(&self, x: &[f64]) -> Result<Scores, String> {
        if x[0] > 0.3 {
            return Err(format!("diverged at x0 = {}", x[0]));
        }
        let mut g = [0.0; 4];
        for (i, g_i) in g.iter_mut().enumerate() {
            *g_i = 1.0
                + x.iter()
                    .enumerate()
                    .map(|(j, v)| (v - 0.05 * (i + j) as f64).powi(2))
                    .sum::<f64>()
                    / (1.0 + i as f64);
        }
        let ob = g.iter().sum::<f64>() * 0.25;
        if x[4] > 0.0 {
            return Ok(Scores::new(g, ob));
        }
        let mut margins = [f64::INFINITY; N_CONSTRAINTS];
        margins[1] = x[1] - x[2] + 0.4;
        margins[2] = 0.5;
        Ok(Scores::with_margins(g, ob, margins))
    }

    fn evaluate_feasible(&self, x: &[f64]) -> Result<Scores, String> {
        if x[3] < -0.4 {
            return Err(format!("static deflection at x3 = {}", x[3]));
        }
        self.evaluate(x)
    }

    fn constraint_names(&self) -> &[&'static str] {
        &monorail_study::objective::CONSTRAINT_NAMES
    }
}

fn parameters() -> Vec<ParameterSpec> {
    (0..6).map(|i| ParameterSpec { name: format!("p{i}"), x_min: -0.5, x_max: 0.5 }).collect()
}

fn small_config(algorithm: AlgorithmChoice) -> config::OptimiseConfig {
    let mut c = config::preset(PresetName::Quick);
    c.annealing.algorithm = algorithm;
    c.annealing.batch_size = 5;
    c.selection.method = SelectionMethod::Sobol;
    c.selection.samples = 16;
    c.selection.top_k = 3;
    c.selection.resamples = 20;
    c.annealing.n_starts = 3;
    c.annealing.probe_trials = 3;
    c.annealing.trials_per_level = 8;
    c.annealing.cooling_factor = 0.6;
    c.annealing.max_evaluations = 300;
    c
}

/// Baseline, Sobol selection and the optimiser with `model`'s batches, on a pool of
/// `threads` threads (as `optimise` runs it).
fn run_driver<M: ScoredModel>(
    model: &M,
    config: &config::OptimiseConfig,
    threads: usize,
) -> Box<Finished> {
    let params = parameters();
    let settings = DriverSettings {
        parameters: &params,
        selection: &config.selection,
        annealing: &config.annealing,
        seed: config.seed,
        stop_after_levels: None,
        progress: &(),
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut records = vec![driver::baseline(model, &settings).unwrap()];
        let (selection, sensitivity, sobol) = driver::select(model, &settings).unwrap();
        records.extend(sobol);
        let start = Start { selection, sensitivity, records, state: None };
        match driver::anneal_stage(model, &settings, start, None).unwrap() {
            Outcome::Finished(finished) => finished,
            Outcome::Stopped { .. } => panic!("the run stopped early"),
        }
    })
}

/// Spawns the workers of `ranks` (each serving `build`'s model on `threads` threads); returns
/// rank 0 and the workers' handles.
fn spawn_workers<M, F>(
    ranks: Vec<LocalTransport>,
    threads: usize,
    build: F,
) -> (LocalTransport, Vec<std::thread::JoinHandle<anyhow::Result<()>>>)
where
    M: monorail_mpi::BatchModel<Error = String> + Send + 'static,
    F: Fn(&[u8]) -> anyhow::Result<M> + Send + Clone + 'static,
{
    let mut ranks = ranks.into_iter();
    let root = ranks.next().expect("rank 0");
    let workers = ranks
        .map(|rank| {
            let build = build.clone();
            std::thread::spawn(move || serve_on(&rank, NonZeroUsize::new(threads), build))
        })
        .collect();
    (root, workers)
}

fn settings() -> RootSettings {
    RootSettings { timeout: Duration::from_secs(120), ..RootSettings::default() }
}

/// Records and reports as text: equal texts are equal bits (f64's Debug round-trips).
fn fingerprint(finished: &Finished) -> String {
    format!(
        "{:?}\n{:?}\n{:?}\n{}",
        finished.records, finished.report, finished.selection, finished.best_record
    )
}

#[test]
fn the_driver_over_ranks_is_bit_identical_to_threads() {
    for algorithm in [AlgorithmChoice::Efficient, AlgorithmChoice::Mssa] {
        let config = small_config(algorithm);
        let reference = run_driver(&Scored::new(&Bowl, None), &config, 2);
        // The run has every kind of row: errors, infeasible points, rows without margins.
        let errors = reference.records.iter().filter(|r| r.error.is_some()).count();
        assert!(errors > 0, "{algorithm:?}: no failed row exercised");
        assert!(reference.records.iter().any(|r| r.scores.is_some_and(|s| s.margins.is_none())));
        assert!(reference.records.iter().any(|r| r.scores.is_some_and(|s| s.margins.is_some())));
        for (n_ranks, threads) in [(2, 1), (3, 2), (4, 1)] {
            let (root, workers) =
                spawn_workers(local_group(n_ranks), threads, |_: &[u8]| Ok(ScoresRows(&Bowl)));
            let distributed = root_on(&root, &settings(), b"bowl", |dispatcher| {
                Ok(run_driver(&Scored::new(&Bowl, dispatcher), &config, threads))
            })
            .expect("no rank failed")
            .expect("the job succeeded");
            for worker in workers {
                worker.join().expect("worker thread").expect("worker served");
            }
            assert_eq!(
                fingerprint(&distributed),
                fingerprint(&reference),
                "{algorithm:?} on {n_ranks} ranks × {threads} threads"
            );
        }
    }
}

#[test]
fn scores_cross_ranks_bit_for_bit() {
    let mut margins = [0.25; N_CONSTRAINTS];
    margins[0] = f64::NAN;
    margins[3] = f64::NEG_INFINITY;
    margins[4] = -0.0;
    for scores in [
        Scores::new([1.0, 0.5, f64::MIN_POSITIVE, 3.0e300], 0.1 + 0.2),
        Scores { g: [0.9; 4], ob: 0.9, margins: Some(margins) },
    ] {
        let mut values = [7.0; super::SCORE_VALUES];
        encode_scores(&scores, &mut values);
        let back = decode_scores(&values);
        assert_eq!(format!("{back:?}"), format!("{scores:?}"));
        let bits = |s: &Scores| -> Vec<u64> {
            s.g.iter()
                .chain([&s.ob])
                .chain(s.margins.iter().flatten())
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(bits(&back), bits(&scores));
        assert_eq!(back.margins.is_some(), scores.margins.is_some());
    }
}

/// Panics on the rows whose x₂ is above 0.45 (a bug on the worker).
struct Panicky;

impl ScoredModel for Panicky {
    type Error = String;

    fn evaluate(&self, x: &[f64]) -> Result<Scores, String> {
        assert!(x[2] <= 0.45, "index out of bounds at x2 = {}", x[2]);
        Bowl.evaluate(x)
    }
}

#[test]
fn a_worker_panic_stops_the_job_naming_rank_and_evaluation() {
    // Batches of 4 rows over 2 ranks: rank 1 takes rows 2..4; the second batch's row 3
    // (evaluation 7) panics there.
    let rows: Vec<Vec<f64>> = (0..8)
        .map(|k| {
            let mut x = vec![0.0; 6];
            x[2] = if k == 7 { 0.5 } else { 0.1 };
            x
        })
        .collect();
    let (root, workers) = spawn_workers(local_group(2), 1, |_: &[u8]| Ok(ScoresRows(&Panicky)));
    let failure = root_on(&root, &settings(), b"panicky", |dispatcher| {
        // The local rows (0, 1 of each batch) evaluate Bowl: rank 0 is healthy.
        let model = Scored::new(&Bowl, dispatcher);
        for batch in rows.chunks(4) {
            let results = model.evaluate_rows(batch, false, &|| ());
            assert!(results.iter().all(Result::is_ok));
        }
        Ok(())
    })
    .expect_err("the worker's panic is a rank failure");
    assert_eq!(failure.rank, 1);
    assert_eq!(failure.evaluation, Some(7));
    assert!(failure.message.contains("x2 = 0.5"), "{}", failure.message);
    let text = super::failure_message(&failure, "resume with --resume out");
    assert!(text.contains("rank 1 failed at evaluation 7"), "{text}");
    assert!(text.contains("aborted") && text.ends_with("resume with --resume out"), "{text}");
    for worker in workers {
        worker.join().expect("worker thread").expect("the worker kept serving until stopped");
    }
}

#[test]
fn a_worker_that_cannot_build_its_model_is_named() {
    let (root, workers) = spawn_workers(local_group(3), 1, |config: &[u8]| {
        anyhow::ensure!(config == b"good", "the shared configuration: unreadable");
        Ok(ScoresRows(&Bowl))
    });
    let failure = root_on(&root, &settings(), b"bad", |dispatcher| {
        let model = Scored::new(&Bowl, dispatcher);
        let _ = model.evaluate_rows(&[vec![0.0; 6], vec![0.1; 6], vec![0.2; 6]], false, &|| ());
        Ok(())
    })
    .expect_err("the build failure is a rank failure");
    assert!(failure.rank == 1 || failure.rank == 2, "{failure}");
    assert_eq!(failure.evaluation, None);
    assert!(failure.message.contains("unreadable"), "{}", failure.message);
    for worker in workers {
        worker.join().expect("worker thread").expect("the worker stopped cleanly");
    }
}

/// Rastrigin in 3 dimensions with text errors past x₀ = 4.
struct Rastrigin(anneal::Bounds);

impl anneal::Problem for Rastrigin {
    type Error = String;

    fn bounds(&self) -> &anneal::Bounds {
        &self.0
    }

    fn evaluate(&self, x: &[f64]) -> Result<f64, String> {
        if x[0] > 4.0 {
            return Err("outside the model".to_owned());
        }
        Ok(x.iter().map(|v| v * v - 10.0 * (std::f64::consts::TAU * v).cos() + 10.0).sum())
    }
}

#[test]
fn a_problem_over_ranks_anneals_bit_identically() {
    let problem = Rastrigin(anneal::Bounds::new(vec![-5.12; 3], vec![5.12; 3]).unwrap());
    let mut config = anneal::MssaConfig::default_preset(3, 11);
    config.n_starts = 5;
    config.max_evaluations = Some(400);
    config.parallelism = anneal::Parallelism::CurrentPool;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let reference = pool
        .install(|| {
            anneal::minimise(
                &ScatteredProblem::new(&problem, None),
                &config,
                &mut anneal::NoopObserver,
            )
        })
        .unwrap();
    assert!(reference.stats.n_invalid() > 0, "no failed point exercised");
    let (root, workers) = spawn_workers(local_group(3), 2, {
        let bounds = problem.0.clone();
        move |_: &[u8]| Ok(ProblemRows(Box::new(Rastrigin(bounds.clone()))))
    });
    let distributed = root_on(&root, &settings(), b"rastrigin", |dispatcher| {
        let scattered = ScatteredProblem::new(&problem, dispatcher);
        Ok(pool
            .install(|| anneal::minimise(&scattered, &config, &mut anneal::NoopObserver))
            .unwrap())
    })
    .expect("no rank failed")
    .expect("the job succeeded");
    for worker in workers {
        worker.join().expect("worker thread").expect("worker served");
    }
    assert_eq!(format!("{distributed:?}"), format!("{reference:?}"));
}

#[test]
fn bad_backend_flags_are_input_errors() {
    use super::{Backend, BackendArgs, Session};
    for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let args = BackendArgs { backend: Backend::Threads, rank_timeout_s: t };
        let err = Session::start(&args).err().expect("a bad timeout is refused");
        assert!(crate::output::is_input_error(&err), "{err:#}");
        assert!(format!("{err:#}").contains("--rank-timeout-s"), "{err:#}");
    }
    let threads = Session::start(&BackendArgs { backend: Backend::Threads, rank_timeout_s: 5.0 })
        .expect("threads need nothing");
    assert!(!threads.is_worker());
    assert_eq!(threads.n_ranks(), 1);
    #[cfg(not(feature = "mpi"))]
    {
        let err = Session::start(&BackendArgs { backend: Backend::Mpi, rank_timeout_s: 600.0 })
            .err()
            .expect("no MPI in this build");
        assert!(crate::output::is_input_error(&err), "{err:#}");
        let text = format!("{err:#}");
        assert!(text.contains("--features mpi") && text.contains("libopenmpi-dev"), "{text}");
    }
}
