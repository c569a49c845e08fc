//! Rank 0: runs the caller's job on a thread of its own while this thread talks to the workers;
//! [`Distributed`] splits each batch, evaluates rank 0's share and gathers the others' answers.

use std::{
    ops::Range,
    panic::resume_unwind,
    sync::{
        Mutex,
        atomic::{AtomicU64, Ordering},
        mpsc::{Receiver, Sender, TryRecvError, channel},
    },
    time::Instant,
};

use monorail_batch::{BatchModel, Parallelism};

use crate::{
    RankFailure, RootSettings, Transport, TransportError, WireError, split,
    wire::{Message, Row},
};

/// Sends the configuration every worker builds its model from (see [`crate::serve`]). Call it
/// on rank 0 once, before [`run_root`].
pub fn share_config<T: Transport>(transport: &T, config: &[u8]) -> Result<(), TransportError> {
    let message = Message::Config(config.to_vec()).encode();
    for rank in 1..transport.size() {
        transport.send(rank, &message)?;
    }
    Ok(())
}

/// Tells every worker to return from [`crate::serve`]: for rank 0 to call when it stops before
/// [`run_root`] (bad input), so that no worker waits for a configuration forever.
/// [`run_root`] stops the workers itself.
pub fn stop_workers<T: Transport>(transport: &T) -> Result<(), TransportError> {
    let message = Message::Stop.encode();
    let mut first_error = None;
    for rank in 1..transport.size() {
        if let Err(err) = transport.send(rank, &message) {
            first_error.get_or_insert(err);
        }
    }
    first_error.map_or(Ok(()), Err)
}

/// One worker's share of a batch.
struct Share {
    rank: usize,
    rows: Range<usize>,
    inputs: Vec<f64>,
}

/// A batch for the communication loop: send the shares, gather the answers.
struct Request {
    first: u64,
    n_inputs: usize,
    n_outputs: usize,
    shares: Vec<Share>,
    /// Disconnected once rank 0 has evaluated its own share: the workers' timeout starts then.
    local_done: Receiver<()>,
    reply: Sender<Result<Vec<Vec<Row>>, RankFailure>>,
}

/// The handle the job on rank 0 dispatches batches through (see [`Distributed`]).
#[derive(Debug)]
pub struct Dispatcher {
    requests: Mutex<Sender<Request>>,
    n_ranks: usize,
    next_evaluation: AtomicU64,
}

impl std::fmt::Debug for Request {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Request {{ first: {}, shares: {} }}", self.first, self.shares.len())
    }
}

impl Dispatcher {
    /// Ranks of the job, rank 0 included.
    pub fn n_ranks(&self) -> usize {
        self.n_ranks
    }

    /// Rows dispatched so far (the next evaluation's index).
    pub fn n_evaluations(&self) -> u64 {
        self.next_evaluation.load(Ordering::Relaxed)
    }
}

/// A model whose batches are spread over the job's ranks: each batch is split into contiguous
/// row ranges ([`split`]), rank 0 evaluates the first on its threads (the `parallelism` the
/// caller passes), the workers the others on theirs, and the answers come back in row order.
/// Outputs and results are those of `model` row by row, bit for bit; rows that fail leave
/// their outputs as the caller left them. A single [`BatchModel::evaluate`] runs on rank 0.
///
/// A rank failure ([`RankFailure`]: a panic on a worker, a hung or lost worker) unwinds the
/// job with the failure as panic payload — without the panic hook's message — and
/// [`run_root`] returns it.
pub struct Distributed<'a, M: ?Sized> {
    model: &'a M,
    dispatcher: &'a Dispatcher,
}

impl<'a, M: ?Sized> Distributed<'a, M> {
    /// `model`'s batches, spread over the ranks of `dispatcher`'s job.
    pub fn new(model: &'a M, dispatcher: &'a Dispatcher) -> Self {
        Distributed { model, dispatcher }
    }

    /// The model rank 0 evaluates its shares with.
    pub fn model(&self) -> &'a M {
        self.model
    }
}

impl<M> BatchModel for Distributed<'_, M>
where
    M: BatchModel + ?Sized,
    M::Error: WireError,
{
    type Error = M::Error;

    fn n_outputs(&self) -> usize {
        self.model.n_outputs()
    }

    fn evaluate(&self, input: &[f64], output: &mut [f64]) -> Result<(), M::Error> {
        self.model.evaluate(input, output)
    }

    fn evaluate_batch(
        &self,
        inputs: &[f64],
        n_inputs: usize,
        outputs: &mut [f64],
        parallelism: Parallelism,
    ) -> Vec<Result<(), M::Error>> {
        let n_outputs = self.model.n_outputs();
        let n_rows = inputs.len().checked_div(n_inputs).unwrap_or(0);
        let first = self.dispatcher.next_evaluation.fetch_add(n_rows as u64, Ordering::Relaxed);
        let ranges = split(n_rows, self.dispatcher.n_ranks);
        let shares: Vec<Share> = ranges
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, rows)| !rows.is_empty())
            .map(|(rank, rows)| Share {
                rank,
                rows: rows.clone(),
                inputs: inputs[rows.start * n_inputs..rows.end * n_inputs].to_vec(),
            })
            .collect();
        if shares.is_empty() {
            return self.model.evaluate_batch(inputs, n_inputs, outputs, parallelism);
        }
        let share_rows: Vec<Range<usize>> = shares.iter().map(|s| s.rows.clone()).collect();
        let (done_tx, done_rx) = channel::<()>();
        let (reply_tx, reply_rx) = channel();
        let request =
            Request { first, n_inputs, n_outputs, shares, local_done: done_rx, reply: reply_tx };
        let sent = self.dispatcher.requests.lock().is_ok_and(|tx| tx.send(request).is_ok());
        if !sent {
            resume_unwind(Box::new(RankFailure {
                rank: 0,
                evaluation: Some(first),
                message: "the communication loop has stopped".to_owned(),
            }));
        }
        let local = ranges[0].clone();
        let mut results = self.model.evaluate_batch(
            &inputs[..local.end * n_inputs],
            n_inputs,
            &mut outputs[..local.end * n_outputs],
            parallelism,
        );
        drop(done_tx);
        let answers = match reply_rx.recv() {
            Ok(Ok(answers)) => answers,
            Ok(Err(failure)) => resume_unwind(Box::new(failure)),
            Err(_) => resume_unwind(Box::new(RankFailure {
                rank: 0,
                evaluation: Some(first),
                message: "the communication loop stopped during a batch".to_owned(),
            })),
        };
        for (rows, answer) in share_rows.into_iter().zip(answers) {
            for (row, answer) in rows.zip(answer) {
                results.push(match answer {
                    Ok(values) => {
                        outputs[row * n_outputs..(row + 1) * n_outputs].copy_from_slice(&values);
                        Ok(())
                    }
                    Err(text) => Err(M::Error::from_wire(text)),
                });
            }
        }
        results
    }
}

/// Runs `job` on rank 0 of the job `transport` belongs to, while this thread serves the job's
/// batches: it waits for every worker to report its model built, sends each batch's shares,
/// gathers the answers, and finally stops the workers. Returns `job`'s value, or the first
/// [`RankFailure`] (a worker whose model could not be built, a worker's panic, a worker that
/// did not answer within `settings.timeout`, a failed send or a malformed answer). On a
/// failure the job unwinds at its next batch; the caller should then abort the MPI job (a hung
/// worker never returns). Only this thread calls `transport` (MPI's "funneled" threading).
pub fn run_root<T, R>(
    transport: &T,
    settings: &RootSettings,
    job: impl FnOnce(&Dispatcher) -> R + Send,
) -> Result<R, RankFailure>
where
    T: Transport,
    R: Send,
{
    let (tx, rx) = channel::<Request>();
    let dispatcher = Dispatcher {
        requests: Mutex::new(tx),
        n_ranks: transport.size(),
        next_evaluation: AtomicU64::new(0),
    };
    std::thread::scope(|scope| {
        let handle = std::thread::Builder::new()
            .name("rank-0-job".to_owned())
            .spawn_scoped(scope, move || job(&dispatcher))
            .map_err(|err| RankFailure {
                rank: 0,
                evaluation: None,
                message: format!("starting the job thread: {err}"),
            })?;
        let mut failure = wait_ready(transport, settings).err();
        let mut batch = 0;
        while let Ok(request) = rx.recv() {
            batch += 1;
            let reply = match &failure {
                Some(failure) => Err(failure.clone()),
                None => gather(transport, settings, batch, &request),
            };
            if let Err(err) = &reply {
                failure.get_or_insert_with(|| err.clone());
            }
            let _ = request.reply.send(reply);
        }
        let _ = stop_workers(transport);
        match handle.join() {
            Ok(value) => Ok(value),
            Err(payload) => match payload.downcast::<RankFailure>() {
                Ok(failure) => Err(*failure),
                Err(payload) => resume_unwind(payload),
            },
        }
    })
}

/// Waits until every worker has reported its model built.
fn wait_ready<T: Transport>(transport: &T, settings: &RootSettings) -> Result<(), RankFailure> {
    let deadline = Instant::now() + settings.timeout;
    let mut pending: Vec<usize> = (1..transport.size()).collect();
    loop {
        let mut still = Vec::new();
        for rank in pending {
            let Some(bytes) = transport.try_receive(rank)? else {
                still.push(rank);
                continue;
            };
            match Message::decode(&bytes, rank)? {
                Message::Ready => {}
                Message::Failed(message) => {
                    return Err(RankFailure {
                        rank,
                        evaluation: None,
                        message: format!("building its model: {message}"),
                    });
                }
                other => {
                    return Err(RankFailure {
                        rank,
                        evaluation: None,
                        message: format!("unexpected message {} before ready", kind(&other)),
                    });
                }
            }
        }
        pending = still;
        let Some(&late) = pending.first() else {
            return Ok(());
        };
        if Instant::now() > deadline {
            return Err(RankFailure {
                rank: late,
                evaluation: None,
                message: format!(
                    "did not report its model built within {} s",
                    settings.timeout.as_secs_f64()
                ),
            });
        }
        std::thread::sleep(settings.poll);
    }
}

/// A message's kind, for error messages.
fn kind(message: &Message) -> &'static str {
    match message {
        Message::Config(_) => "config",
        Message::Ready => "ready",
        Message::Failed(_) => "failed",
        Message::Batch { .. } => "batch",
        Message::Results { .. } => "results",
        Message::Panicked { .. } => "panicked",
        Message::Stop => "stop",
    }
}

/// Sends the shares of batch `batch` and gathers the answers, in share order.
fn gather<T: Transport>(
    transport: &T,
    settings: &RootSettings,
    batch: u64,
    request: &Request,
) -> Result<Vec<Vec<Row>>, RankFailure> {
    for share in &request.shares {
        let message = Message::Batch {
            batch,
            first: request.first + share.rows.start as u64,
            n_inputs: request.n_inputs as u64,
            inputs: share.inputs.clone(),
        };
        transport.send(share.rank, &message.encode())?;
    }
    let mut answers: Vec<Option<Vec<Row>>> = request.shares.iter().map(|_| None).collect();
    let mut deadline = None;
    loop {
        let mut waiting = None;
        for (share, answer) in request.shares.iter().zip(&mut answers) {
            if answer.is_some() {
                continue;
            }
            let Some(bytes) = transport.try_receive(share.rank)? else {
                waiting.get_or_insert(share);
                continue;
            };
            let first = request.first + share.rows.start as u64;
            let failure =
                |evaluation, message| RankFailure { rank: share.rank, evaluation, message };
            match Message::decode(&bytes, share.rank)? {
                Message::Results { batch: b, rows } if b == batch => {
                    if rows.len() != share.rows.len() {
                        return Err(failure(
                            Some(first),
                            format!("answered {} rows of {}", rows.len(), share.rows.len()),
                        ));
                    }
                    if let Some(k) = rows.iter().position(
                        |row| matches!(row, Ok(values) if values.len() != request.n_outputs),
                    ) {
                        return Err(failure(
                            Some(first + k as u64),
                            format!("answered a row without {} outputs", request.n_outputs),
                        ));
                    }
                    *answer = Some(rows);
                }
                Message::Panicked { batch: b, evaluation, message } if b == batch => {
                    return Err(failure(Some(evaluation), format!("panicked: {message}")));
                }
                other => {
                    return Err(failure(
                        Some(first),
                        format!("unexpected {} message during batch {batch}", kind(&other)),
                    ));
                }
            }
        }
        let Some(late) = waiting else {
            return Ok(answers.into_iter().flatten().collect());
        };
        if deadline.is_none()
            && matches!(request.local_done.try_recv(), Ok(()) | Err(TryRecvError::Disconnected))
        {
            deadline = Some(Instant::now() + settings.timeout);
        }
        if deadline.is_some_and(|d| Instant::now() > d) {
            let first = request.first + late.rows.start as u64;
            return Err(RankFailure {
                rank: late.rank,
                evaluation: Some(first),
                message: format!(
                    "no answer for evaluations {first}..{} within {} s of rank 0 finishing its \
                     share: hung or lost",
                    request.first + late.rows.end as u64,
                    settings.timeout.as_secs_f64()
                ),
            });
        }
        std::thread::sleep(settings.poll);
    }
}
