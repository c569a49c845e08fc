//! A worker rank: receives the configuration, builds its model, evaluates the row ranges rank 0
//! sends on its own threads and answers each in row order, until rank 0 says stop.

use std::{
    fmt::Display,
    panic::{AssertUnwindSafe, catch_unwind},
    time::Duration,
};

use monorail_batch::{BatchModel, Executor};

use crate::{
    RootSettings, Transport, TransportError, WireError, panic_message,
    wire::{Message, Row},
};

/// What a worker did before rank 0 stopped it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Served {
    /// Whether its model was built (false: rank 0 stopped before sharing a configuration, or
    /// the build failed and rank 0 was told).
    pub built: bool,
    /// Batches answered.
    pub batches: u64,
    /// Rows evaluated.
    pub evaluations: u64,
}

/// Waits (polling every `poll`) for the next message from rank 0.
pub(crate) fn receive<T: Transport>(
    transport: &T,
    from: usize,
    poll: Duration,
) -> Result<Message, TransportError> {
    loop {
        if let Some(bytes) = transport.try_receive(from)? {
            return Message::decode(&bytes, from);
        }
        std::thread::sleep(poll);
    }
}

/// Serves rank 0 on a worker rank (`transport.rank() > 0`) until it says stop.
///
/// Waits for the configuration ([`crate::share_config`]), builds the model with `build`, tells
/// rank 0 it is ready — or why the build failed — and then evaluates every batch share rank 0
/// sends with `executor` (its threads), answering the rows in order: outputs of the rows that
/// succeeded (bit for bit), the model's error as text ([`WireError`]) for those that failed. A
/// panic in an evaluation is caught and reported with the index of the panicking evaluation;
/// the worker goes on serving until rank 0 stops it. Returns when rank 0 stops it (also when
/// rank 0 stops before sharing a configuration); an error only when the communication fails.
pub fn serve<T, M, E>(
    transport: &T,
    executor: &Executor,
    build: impl FnOnce(&[u8]) -> Result<M, E>,
) -> Result<Served, TransportError>
where
    T: Transport,
    M: BatchModel,
    M::Error: WireError,
    E: Display,
{
    let poll = RootSettings::default().poll;
    let unexpected = |what: &str| TransportError {
        rank: 0,
        message: format!("unexpected message from rank 0: {what}"),
    };
    let mut served = Served::default();
    let config = match receive(transport, 0, poll)? {
        Message::Config(bytes) => bytes,
        Message::Stop => return Ok(served),
        other => return Err(unexpected(&format!("{other:?} before the configuration"))),
    };
    let model = match build(&config) {
        Ok(model) => model,
        Err(err) => {
            transport.send(0, &Message::Failed(err.to_string()).encode())?;
            // Rank 0 stops the job; wait for it, to exit cleanly.
            loop {
                if let Message::Stop = receive(transport, 0, poll)? {
                    return Ok(served);
                }
            }
        }
    };
    served.built = true;
    transport.send(0, &Message::Ready.encode())?;
    loop {
        match receive(transport, 0, poll)? {
            Message::Stop => return Ok(served),
            Message::Batch { batch, first, n_inputs, inputs } => {
                let n_inputs = usize::try_from(n_inputs).unwrap_or(0);
                if n_inputs == 0 || inputs.len() % n_inputs != 0 {
                    return Err(unexpected(&format!(
                        "batch {batch}: {} values in rows of {n_inputs}",
                        inputs.len()
                    )));
                }
                let reply = evaluate_share(&model, executor, batch, first, &inputs, n_inputs);
                served.batches += 1;
                served.evaluations += (inputs.len() / n_inputs) as u64;
                transport.send(0, &reply.encode())?;
            }
            other => return Err(unexpected(&format!("{other:?}"))),
        }
    }
}

/// Evaluates one share: the answer rank 0 receives.
fn evaluate_share<M>(
    model: &M,
    executor: &Executor,
    batch: u64,
    first: u64,
    inputs: &[f64],
    n_inputs: usize,
) -> Message
where
    M: BatchModel,
    M::Error: WireError,
{
    let n_rows = inputs.len() / n_inputs;
    let n_outputs = model.n_outputs();
    let mut outputs = vec![0.0; n_rows * n_outputs];
    let evaluated =
        catch_unwind(AssertUnwindSafe(|| executor.evaluate(model, inputs, n_inputs, &mut outputs)));
    match evaluated {
        Ok(results) if results.len() == n_rows => {
            let rows: Vec<Row> = results
                .into_iter()
                .zip(outputs.chunks_exact(n_outputs.max(1)))
                .map(|(result, out)| match result {
                    Ok(()) => Ok(out[..n_outputs].to_vec()),
                    Err(err) => Err(err.to_wire()),
                })
                .collect();
            Message::Results { batch, rows }
        }
        Ok(results) => Message::Panicked {
            batch,
            evaluation: first,
            message: format!("the model returned {} results for {n_rows} rows", results.len()),
        },
        Err(payload) => {
            let message = panic_message(&*payload);
            match locate_panic(model, inputs, n_inputs) {
                Some((row, message)) => {
                    Message::Panicked { batch, evaluation: first + row as u64, message }
                }
                None => Message::Panicked {
                    batch,
                    evaluation: first,
                    message: format!(
                        "evaluations {first}..{} panicked: {message}",
                        first + n_rows as u64
                    ),
                },
            }
        }
    }
}

/// The first row whose evaluation panics, and the panic's message: the rows re-run one by one
/// on this thread, the panic hook silenced (its message was printed by the first panic).
fn locate_panic<M: BatchModel>(
    model: &M,
    inputs: &[f64],
    n_inputs: usize,
) -> Option<(usize, String)> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut out = vec![0.0; model.n_outputs()];
    let found = inputs.chunks_exact(n_inputs).enumerate().find_map(|(row, input)| {
        catch_unwind(AssertUnwindSafe(|| model.evaluate(input, &mut out)))
            .err()
            .map(|payload| (row, panic_message(&*payload)))
    });
    std::panic::set_hook(hook);
    found
}
