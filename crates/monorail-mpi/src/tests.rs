//! Unit tests: the split, the wire format, and whole jobs on in-process ranks — bit-identical
//! results for any rank count, and every failure named by rank and evaluation, never a hang.

use std::{
    sync::atomic::{AtomicBool, Ordering},
    thread::JoinHandle,
    time::{Duration, Instant},
};

use monorail_batch::{BatchModel, Parallelism};

use crate::{
    Distributed, RankFailure, RootSettings, Served, TransportError, local_group, run_root, serve,
    share_config, split, stop_workers,
    wire::{Message, Row},
};

/// Set by the hung-worker test once rank 0 has given up: ends the stall of [`Wavy`].
static RELEASE_STALL: AtomicBool = AtomicBool::new(false);

/// The longest stall, should the test never release it.
const MAX_STALL: Duration = Duration::from_secs(60);

/// A model with a failure region and an optional panic or stall at one input value:
/// outputs (sin x₀ + x₁², x₀·x₁); x₀ < 0 is a model error. A stall lasts until
/// [`RELEASE_STALL`] is set (at most [`MAX_STALL`]).
#[derive(Clone, Copy)]
struct Wavy {
    panic_at: Option<f64>,
    stall_at: Option<f64>,
}

impl BatchModel for Wavy {
    type Error = String;

    fn n_outputs(&self) -> usize {
        2
    }

    fn evaluate(&self, x: &[f64], out: &mut [f64]) -> Result<(), String> {
        if self.panic_at == Some(x[0]) {
            panic!("wavy model panics at x0 = {}", x[0]);
        }
        if self.stall_at == Some(x[0]) {
            let started = Instant::now();
            while !RELEASE_STALL.load(Ordering::SeqCst) && started.elapsed() < MAX_STALL {
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        if x[0] < 0.0 {
            return Err(format!("x0 = {} is negative", x[0]));
        }
        out[0] = x[0].sin() + x[1] * x[1];
        out[1] = x[0] * x[1];
        Ok(())
    }
}

const HEALTHY: Wavy = Wavy { panic_at: None, stall_at: None };

/// Rows (x₀, x₁) for evaluation k: x₀ = k·0.37 − 1 (the first three fail), x₁ = 1/(k + 1).
fn rows(first: usize, n: usize) -> Vec<f64> {
    (first..first + n).flat_map(|k| [k as f64 * 0.37 - 1.0, 1.0 / (k as f64 + 1.0)]).collect()
}

/// Starts the workers of an `n_ranks` job serving `models[rank - 1]`; returns rank 0's
/// transport and the workers' threads.
fn start(
    n_ranks: usize,
    models: Vec<Result<Wavy, String>>,
) -> (crate::LocalTransport, Vec<JoinHandle<Result<Served, TransportError>>>) {
    let mut ranks = local_group(n_ranks).into_iter();
    let root = ranks.next().expect("rank 0");
    let workers = ranks
        .zip(models)
        .map(|(rank, model)| {
            std::thread::spawn(move || {
                let executor = Parallelism::Sequential.executor().expect("no pool");
                serve(&rank, &executor, |config| {
                    assert_eq!(config, b"config", "every worker gets rank 0's configuration");
                    model
                })
            })
        })
        .collect();
    (root, workers)
}

/// Settings for jobs that must not time out: generous, since a loaded test machine (and a
/// panic's backtrace) can take a while.
fn patient() -> RootSettings {
    RootSettings { timeout: Duration::from_secs(30), poll: Duration::from_micros(200) }
}

#[test]
fn split_is_contiguous_balanced_and_covers_the_batch() {
    for n_rows in 0..40 {
        for n_ranks in 1..9 {
            let ranges = split(n_rows, n_ranks);
            assert_eq!(ranges.len(), n_ranks);
            let mut next = 0;
            for range in &ranges {
                assert_eq!(range.start, next, "contiguous, in rank order");
                next = range.end;
            }
            assert_eq!(next, n_rows, "covers every row once");
            let lens: Vec<usize> = ranges.iter().map(|r| r.len()).collect();
            let (min, max) = (lens.iter().min().copied(), lens.iter().max().copied());
            assert!(max.zip(min).is_some_and(|(max, min)| max - min <= 1), "{lens:?}");
            assert_eq!(max, Some(lens[0]), "rank 0's share is never the smaller: {lens:?}");
        }
    }
    assert_eq!(split(5, 3), vec![0..2, 2..4, 4..5]);
}

#[test]
fn messages_round_trip_bit_for_bit() {
    let values = vec![0.1, -0.0, f64::NAN, f64::INFINITY, f64::MIN_POSITIVE / 3.0];
    let rows: Vec<Row> = vec![Ok(values.clone()), Err("diverged: ±ünïcode".to_owned()), Ok(vec![])];
    let messages = [
        Message::Config(b"a = 1".to_vec()),
        Message::Ready,
        Message::Failed("no vehicle".to_owned()),
        Message::Batch { batch: 3, first: 1 << 40, n_inputs: 5, inputs: values.clone() },
        Message::Results { batch: 3, rows },
        Message::Panicked { batch: 9, evaluation: 17, message: "boom".to_owned() },
        Message::Stop,
    ];
    for message in &messages {
        let decoded = Message::decode(&message.encode(), 1).expect("decodes");
        // NaN != NaN: compare the encodings, which hold the bit patterns.
        assert_eq!(decoded.encode(), message.encode(), "{message:?}");
    }
    if let Ok(Message::Batch { inputs, .. }) = Message::decode(&messages[3].encode(), 1) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&inputs), bits(&values), "values cross as bit patterns");
    } else {
        panic!("the batch message decodes as a batch");
    }
    // Every truncation and a trailing byte are refused with the sender's rank, never a panic.
    let bytes = messages[4].encode();
    for len in 0..bytes.len() {
        let err = Message::decode(&bytes[..len], 2).expect_err("truncated");
        assert_eq!(err.rank, 2);
    }
    let mut long = bytes.clone();
    long.push(0);
    assert!(Message::decode(&long, 2).is_err());
    assert!(Message::decode(&[42], 2).is_err(), "unknown kind");
}

#[test]
fn distributed_batches_equal_the_single_process_bit_for_bit() {
    let n_rows = 23;
    let inputs = rows(0, n_rows);
    let mut expected = vec![f64::NAN; n_rows * 2];
    let executor = Parallelism::Sequential.executor().expect("no pool");
    let expected_results = executor.evaluate(&HEALTHY, &inputs, 2, &mut expected);
    assert_eq!(expected_results.iter().filter(|r| r.is_err()).count(), 3, "x0 < 0 for k < 3");
    for n_ranks in 1..=5 {
        let (root, workers) = start(n_ranks, vec![Ok(HEALTHY); n_ranks - 1]);
        share_config(&root, b"config").expect("share");
        let (outputs, results, second, counted) = run_root(&root, &patient(), |dispatcher| {
            let model = Distributed::new(&HEALTHY, dispatcher);
            let mut outputs = vec![f64::NAN; n_rows * 2];
            let results = model.evaluate_batch(&inputs, 2, &mut outputs, Parallelism::CurrentPool);
            // A batch narrower than the job (2 rows over up to 5 ranks) works too.
            let mut second = vec![0.0; 4];
            let narrow =
                model.evaluate_batch(&inputs[..4], 2, &mut second, Parallelism::Sequential);
            assert!(narrow.iter().all(Result::is_err), "rows 0 and 1 fail");
            (outputs, results, second, dispatcher.n_evaluations())
        })
        .expect("no rank fails");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&outputs), bits(&expected), "{n_ranks} ranks: outputs bit for bit");
        assert_eq!(results, expected_results, "{n_ranks} ranks: same results, same messages");
        assert_eq!(second, vec![0.0; 4], "failed rows leave the caller's outputs");
        assert_eq!(counted, n_rows as u64 + 2);
        let served: u64 = workers
            .into_iter()
            .map(|w| w.join().expect("worker thread").expect("served").evaluations)
            .sum();
        let remote = |n: usize| (n - split(n, n_ranks)[0].len()) as u64;
        assert_eq!(served, remote(n_rows) + remote(2), "each remote row evaluated once");
    }
}

#[test]
fn a_worker_whose_model_fails_to_build_is_named() {
    let (root, workers) = start(3, vec![Ok(HEALTHY), Err("no such vehicle file".to_owned())]);
    share_config(&root, b"config").expect("share");
    let failure = run_root(&root, &patient(), |dispatcher| {
        let mut out = vec![0.0; 12];
        Distributed::new(&HEALTHY, dispatcher).evaluate_batch(
            &rows(0, 6),
            2,
            &mut out,
            Parallelism::Sequential,
        )
    })
    .expect_err("rank 2 cannot build its model");
    assert_eq!(failure.rank, 2);
    assert_eq!(failure.evaluation, None);
    assert!(failure.to_string().contains("no such vehicle file"), "{failure}");
    let served: Vec<Served> =
        workers.into_iter().map(|w| w.join().expect("thread").expect("stopped")).collect();
    assert!(served[0].built && !served[1].built, "{served:?}: every worker is stopped");
}

#[test]
fn a_panic_on_a_worker_names_its_rank_and_evaluation() {
    // Batch 2 (rows 10..20 over 3 ranks: 10..14, 14..17, 17..20); evaluation 15 panics.
    let bad = Wavy { panic_at: Some(15.0 * 0.37 - 1.0), stall_at: None };
    let (root, workers) = start(3, vec![Ok(bad), Ok(bad)]);
    share_config(&root, b"config").expect("share");
    let mut batches_done = 0;
    let failure = run_root(&root, &patient(), |dispatcher| {
        let model = Distributed::new(&HEALTHY, dispatcher);
        for batch in 0..3 {
            let mut out = vec![0.0; 20];
            model.evaluate_batch(&rows(10 * batch, 10), 2, &mut out, Parallelism::Sequential);
            batches_done += 1;
        }
    })
    .expect_err("the panic stops the job");
    assert_eq!(
        failure,
        RankFailure {
            rank: 1,
            evaluation: Some(15),
            message: format!("panicked: wavy model panics at x0 = {}", 15.0 * 0.37 - 1.0),
        }
    );
    assert_eq!(batches_done, 1, "the job stops at the failing batch");
    assert!(failure.to_string().starts_with("rank 1 failed at evaluation 15: panicked"));
    for worker in workers {
        worker.join().expect("thread").expect("every worker is stopped");
    }
}

#[test]
fn a_hung_worker_times_out_instead_of_hanging_the_job() {
    // Rank 2 stalls on evaluation 4 until released; the timeout is 0.3 s after rank 0's own
    // share. Rank 0 must give up while the worker is still stalled: the stall is released
    // only after run_root has returned.
    let slow = Wavy { panic_at: None, stall_at: Some(4.0 * 0.37 - 1.0) };
    let (root, workers) = start(3, vec![Ok(HEALTHY), Ok(slow)]);
    share_config(&root, b"config").expect("share");
    let started = Instant::now();
    let quick = RootSettings { timeout: Duration::from_millis(300), ..patient() };
    let failure = run_root(&root, &quick, |dispatcher| {
        let mut out = vec![0.0; 10];
        Distributed::new(&HEALTHY, dispatcher).evaluate_batch(
            &rows(0, 5),
            2,
            &mut out,
            Parallelism::Sequential,
        )
    })
    .expect_err("rank 2 does not answer in time");
    let waited = started.elapsed();
    assert_eq!((failure.rank, failure.evaluation), (2, Some(4)), "{failure}");
    assert!(failure.message.contains("hung"), "{failure}");
    assert!(waited < MAX_STALL, "gave up after {waited:?}: only when the stall timed out");
    RELEASE_STALL.store(true, Ordering::SeqCst);
    for worker in workers {
        worker.join().expect("thread").expect("the stalled worker is stopped once it wakes");
    }
}

#[test]
fn workers_stopped_before_the_configuration_return() {
    let (root, workers) = start(3, vec![Ok(HEALTHY), Ok(HEALTHY)]);
    stop_workers(&root).expect("stop");
    for worker in workers {
        let served = worker.join().expect("thread").expect("returns");
        assert_eq!(served, Served::default());
    }
}
