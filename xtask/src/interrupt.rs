//! Ctrl-C (SIGINT) and SIGTERM, for every command.
//!
//! The first signal sets a flag. A command that checkpoints (`optimise`) claims the flag with
//! [`checkpointing`]: it finishes the batch in flight, writes its checkpoint and stops with exit
//! code 130, saying how to resume. Any other command is ended by a watcher thread with exit
//! code 130 and a message saying that nothing half-written was left (every output file is
//! written to a temporary name and renamed). A second signal ends the process at once with
//! code 130, whatever it was doing; the last complete checkpoint still resumes.

use std::{
    sync::{
        Arc, OnceLock,
        atomic::{AtomicBool, Ordering},
    },
    time::Duration,
};

/// The flag the first signal sets.
static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
/// Whether the running command handles the flag itself (see [`checkpointing`]).
static CLAIMED: AtomicBool = AtomicBool::new(false);
/// Whether the first signal goes unreported (an MPI worker rank, see `serving`).
static SILENT: AtomicBool = AtomicBool::new(false);

/// Exit code of a run ended by a signal: 128 + SIGINT, the shell's convention.
pub(crate) const EXIT_CODE: u8 = 130;

/// Installs the handlers and the watcher thread (once, from `main`). A failure to install them
/// is not fatal: the signals then keep their default action.
pub(crate) fn install(command: &'static str) {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // Registered first, so it sees the flag as the previous signal left it: the second
        // signal exits at once.
        let installed = signal_hook::flag::register_conditional_shutdown(
            signal,
            i32::from(EXIT_CODE),
            Arc::clone(&flag),
        )
        .and_then(|_| signal_hook::flag::register(signal, Arc::clone(&flag)));
        if let Err(err) = installed {
            tracing::warn!("installing the Ctrl-C handler: {err}");
            return;
        }
    }
    let _ = FLAG.set(Arc::clone(&flag));
    let watcher = std::thread::Builder::new().name("interrupt".to_owned()).spawn(move || {
        while !flag.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(50));
        }
        if SILENT.load(Ordering::SeqCst) {
            return;
        }
        if CLAIMED.load(Ordering::SeqCst) {
            eprintln!(
                "{command}: interrupted; finishing the current batch and writing its \
                 checkpoint (press Ctrl-C again to stop at once)"
            );
            return;
        }
        eprintln!(
            "error: {command}: interrupted; files already written are complete (each is written \
             to a temporary name and renamed), the step in progress was dropped; run the \
             command again"
        );
        std::process::exit(i32::from(EXIT_CODE));
    });
    if let Err(err) = watcher {
        tracing::warn!("starting the Ctrl-C watcher: {err}");
    }
}

/// Claims the flag for a command that checkpoints: the first signal then only sets it (the
/// command stops after its next checkpoint) instead of ending the process.
pub(crate) fn checkpointing() -> Arc<AtomicBool> {
    CLAIMED.store(true, Ordering::SeqCst);
    FLAG.get().cloned().unwrap_or_else(|| Arc::new(AtomicBool::new(false)))
}

/// Claims the flag for a worker rank of an MPI job, silently: the first signal neither ends it
/// nor prints (rank 0, signalled too, finishes its batch with the workers' answers, writes its
/// checkpoint and stops them); a second signal still ends it at once.
#[cfg(feature = "mpi")]
pub(crate) fn serving() {
    SILENT.store(true, Ordering::SeqCst);
    CLAIMED.store(true, Ordering::SeqCst);
}
