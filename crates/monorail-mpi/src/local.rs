//! In-process ranks on threads: the same protocol as an MPI job, over channels, for tests and
//! examples on a machine without MPI.

use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};

use crate::{Transport, TransportError};

/// One rank of an in-process group ([`local_group`]); move each into its own thread.
#[derive(Debug)]
pub struct LocalTransport {
    rank: usize,
    /// Senders to every rank (index = destination; own slot unused).
    to: Vec<Sender<Vec<u8>>>,
    /// Receivers from every rank (index = source; own slot unused).
    from: Vec<Receiver<Vec<u8>>>,
}

/// `n_ranks` connected in-process ranks (at least 1), rank 0 first.
pub fn local_group(n_ranks: usize) -> Vec<LocalTransport> {
    let n = n_ranks.max(1);
    // channels[src][dst]
    let mut senders: Vec<Vec<Option<Sender<Vec<u8>>>>> = (0..n).map(|_| Vec::new()).collect();
    let mut receivers: Vec<Vec<Option<Receiver<Vec<u8>>>>> =
        (0..n).map(|_| (0..n).map(|_| None).collect()).collect();
    for (src, row) in senders.iter_mut().enumerate() {
        for dst in 0..n {
            let (tx, rx) = channel();
            row.push(Some(tx));
            receivers[dst][src] = Some(rx);
        }
    }
    senders
        .into_iter()
        .zip(receivers)
        .enumerate()
        .map(|(rank, (to, from))| LocalTransport {
            rank,
            to: to.into_iter().flatten().collect(),
            from: from.into_iter().flatten().collect(),
        })
        .collect()
}

impl LocalTransport {
    fn check(&self, other: usize) -> Result<(), TransportError> {
        if other >= self.to.len() || other == self.rank {
            return Err(TransportError {
                rank: other,
                message: format!("no such peer of rank {} in {} ranks", self.rank, self.to.len()),
            });
        }
        Ok(())
    }
}

impl Transport for LocalTransport {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.to.len()
    }

    fn send(&self, to: usize, message: &[u8]) -> Result<(), TransportError> {
        self.check(to)?;
        self.to[to]
            .send(message.to_vec())
            .map_err(|_| TransportError { rank: to, message: "the rank has exited".to_owned() })
    }

    fn try_receive(&self, from: usize) -> Result<Option<Vec<u8>>, TransportError> {
        self.check(from)?;
        match self.from[from].try_recv() {
            Ok(message) => Ok(Some(message)),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => {
                Err(TransportError { rank: from, message: "the rank has exited".to_owned() })
            }
        }
    }
}
