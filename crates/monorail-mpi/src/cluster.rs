//! The transport of a real MPI job (rsmpi over the system's MPI library, e.g. Open MPI).

use std::time::Duration;

use mpi::{
    Tag, Threading,
    environment::Universe,
    point_to_point::{Destination, MatchedReceiveVec, Source},
    topology::{Communicator, SimpleCommunicator},
};

use crate::{Transport, TransportError};

/// The tag of every message of this crate.
const TAG: Tag = 0x6d72;

/// Sleep between two tests of a send in flight.
const POLL: Duration = Duration::from_micros(200);

/// The world communicator of an MPI job, initialised with "funneled" threading: the rank's
/// rayon threads evaluate, only the thread that called [`MpiTransport::initialize`] calls MPI.
/// Dropping it finalises MPI.
pub struct MpiTransport {
    world: SimpleCommunicator,
    // Dropped after `world`: finalises MPI.
    _universe: Universe,
}

impl std::fmt::Debug for MpiTransport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MpiTransport {{ rank: {}, size: {} }}", self.rank(), self.size())
    }
}

impl MpiTransport {
    /// Initialises MPI (once per process). Fails when it was already initialised or the
    /// library cannot give "funneled" threading.
    pub fn initialize() -> Result<Self, TransportError> {
        let (universe, threading) = mpi::initialize_with_threading(Threading::Funneled)
            .ok_or_else(|| TransportError {
                rank: 0,
                message: "MPI is already initialised in this process".to_owned(),
            })?;
        if threading < Threading::Funneled {
            return Err(TransportError {
                rank: 0,
                message: format!("the MPI library offers only {threading:?} threading"),
            });
        }
        let world = universe.world();
        Ok(MpiTransport { world, _universe: universe })
    }

    /// Aborts every rank of the job with exit code `code` (`MPI_Abort`): for rank 0 after a
    /// [`crate::RankFailure`], since a hung worker never returns.
    pub fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }

    fn check(&self, other: usize) -> Result<i32, TransportError> {
        match i32::try_from(other) {
            Ok(rank) if other < self.size() && other != self.rank() => Ok(rank),
            _ => Err(TransportError {
                rank: other,
                message: format!("no such peer of rank {} in {} ranks", self.rank(), self.size()),
            }),
        }
    }
}

impl Transport for MpiTransport {
    fn rank(&self) -> usize {
        usize::try_from(self.world.rank()).unwrap_or(0)
    }

    fn size(&self) -> usize {
        usize::try_from(self.world.size()).unwrap_or(1)
    }

    fn send(&self, to: usize, message: &[u8]) -> Result<(), TransportError> {
        let process = self.world.process_at_rank(self.check(to)?);
        // A non-blocking send, tested with sleeps: a blocking MPI send spins on a core.
        mpi::request::scope(|scope| {
            let mut request = process.immediate_send_with_tag(scope, message, TAG);
            loop {
                match request.test() {
                    Ok(_) => break,
                    Err(pending) => {
                        request = pending;
                        std::thread::sleep(POLL);
                    }
                }
            }
        });
        Ok(())
    }

    fn try_receive(&self, from: usize) -> Result<Option<Vec<u8>>, TransportError> {
        let process = self.world.process_at_rank(self.check(from)?);
        Ok(process
            .immediate_matched_probe_with_tag(TAG)
            .map(|probed| probed.matched_receive_vec::<u8>().0))
    }
}
