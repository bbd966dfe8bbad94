//! [`MpiTransport`]: the ranks of an MPI job as a decomposed run's [`Transport`].

use super::Transport;
use crate::ensemble::MpiSession;
use crate::ensemble::distributed::{MPI_DECOMPOSED, MPI_SWEEPS};
use crate::error::{DecompositionError, Error};
use mpi::collective::SystemOperation;
use mpi::datatype::PartitionMut;
use mpi::topology::SimpleCommunicator;
use mpi::traits::{Communicator, CommunicatorCollectives, Destination, Root, Source};
use std::marker::PhantomData;
use std::sync::atomic::Ordering;

/// The ranks of an MPI job (a communicator of their own, duplicated from the world, so that
/// its messages never meet a sweep's), for as long as the [`MpiSession`] it came from lives.
///
/// MPI counts words in `i32`: a gather of more than `i32::MAX` words in all (the whole state
/// of some 1.5e8 particles, for a checkpoint) goes in rounds of at most that many, each rank
/// sending its words in order. A single message between two ranks (a halo, the particles
/// that migrate) is limited to `i32::MAX` words, a rank's share of 1.5e8 particles.
///
/// ```
/// let session = dpd::ensemble::MpiSession::start()?;
/// let transport = dpd::simulation::MpiTransport::new(&session)?;
/// # use dpd::simulation::Transport;
/// assert_eq!(transport.ranks(), session.size());
/// # Ok::<(), dpd::Error>(())
/// ```
pub struct MpiTransport<'session> {
    comm: SimpleCommunicator,
    /// The most words one collective call gathers.
    largest_gather: usize,
    /// Each rank's word count of the last gather, then of its round, and where its words of
    /// the round start.
    lengths: Vec<u64>,
    counts: Vec<i32>,
    starts: Vec<i32>,
    /// The words of a gather's round, where it takes more than one.
    round: Vec<f64>,
    /// The integers of the last sum, then its totals.
    summands: Vec<u64>,
    _session: PhantomData<&'session MpiSession>,
}

impl std::fmt::Debug for MpiTransport<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MpiTransport(rank {} of {})", self.rank(), self.ranks())
    }
}

impl<'session> MpiTransport<'session> {
    /// The ranks of `session`'s world (a collective call: every rank makes its transport).
    ///
    /// # Errors
    /// [`DecompositionError::InsideSweep`] inside a job of a sweep over the MPI ranks (whose
    /// other ranks run other jobs); a sweep started while a transport lives is refused in turn
    /// ([`SweepError::InsideDecomposedRun`](crate::error::SweepError::InsideDecomposedRun)).
    pub fn new(session: &'session MpiSession) -> Result<Self, Error> {
        if MPI_SWEEPS.load(Ordering::SeqCst) > 0 {
            return Err(Error::Decomposition(DecompositionError::InsideSweep));
        }
        MPI_DECOMPOSED.fetch_add(1, Ordering::SeqCst);
        Ok(Self {
            comm: session.world().duplicate(),
            largest_gather: i32::MAX as usize,
            lengths: Vec::new(),
            counts: Vec::new(),
            starts: Vec::new(),
            round: Vec::new(),
            summands: Vec::new(),
            _session: PhantomData,
        })
    }
}

impl MpiTransport<'_> {
    /// Sets the most words one collective call gathers (at least one per rank; MPI's limit,
    /// `i32::MAX`, by default): a gather of more goes in rounds, with the same result. Lower
    /// only to test that path, or for an MPI library with a smaller limit.
    ///
    /// ```
    /// let session = dpd::ensemble::MpiSession::start()?;
    /// let transport = dpd::simulation::MpiTransport::new(&session)?.with_largest_gather(1000);
    /// # use dpd::simulation::Transport;
    /// # assert_eq!(transport.ranks(), session.size());
    /// # Ok::<(), dpd::Error>(())
    /// ```
    #[must_use]
    pub fn with_largest_gather(mut self, words: usize) -> Self {
        self.largest_gather = words.clamp(1, i32::MAX as usize);
        self
    }

    /// Every rank's `data`, in rank order, into `into` on rank `root`, or on every rank
    /// without one (emptied on the others), in as many rounds as the largest gather needs:
    /// in round `k` each rank sends its words `k c..(k + 1) c`, `c = largest_gather / ranks`,
    /// the rounds counted alike on every rank from every rank's length.
    fn gather_to(&mut self, root: Option<usize>, data: &[f64], into: &mut Vec<f64>) {
        let ranks = self.ranks();
        self.lengths.resize(ranks, 0);
        self.comm
            .all_gather_into(&(data.len() as u64), &mut self.lengths[..]);
        let receives = root.is_none_or(|root| root == self.rank());
        let total: u64 = self.lengths.iter().sum();
        into.clear();
        if receives {
            into.resize(total as usize, 0.0);
        }
        let per_rank = (self.largest_gather / ranks).max(1) as u64;
        let longest = self.lengths.iter().copied().max().unwrap_or(0);
        let rounds = longest.div_ceil(per_rank).max(1);
        let in_place = rounds == 1;
        for round in 0..rounds {
            let piece = |length: u64| {
                let at = |k: u64| (k * per_rank).min(length) as usize;
                at(round)..at(round + 1)
            };
            self.counts.clear();
            self.counts
                .extend(self.lengths.iter().map(|&l| piece(l).len() as i32));
            let words = offsets(&self.counts, &mut self.starts);
            let mine = &data[piece(data.len() as u64)];
            if let (Some(root), false) = (root, receives) {
                self.comm
                    .process_at_rank(root as i32)
                    .gather_varcount_into(mine);
                continue;
            }
            let buffer = if in_place {
                &mut *into
            } else {
                &mut self.round
            };
            buffer.resize(words, 0.0);
            let mut partition =
                PartitionMut::new(&mut buffer[..], &self.counts[..], &self.starts[..]);
            match root {
                None => self.comm.all_gather_varcount_into(mine, &mut partition),
                Some(root) => self
                    .comm
                    .process_at_rank(root as i32)
                    .gather_varcount_into_root(mine, &mut partition),
            }
            if !in_place {
                let mut start = 0;
                for (k, &length) in self.lengths.iter().enumerate() {
                    let piece = piece(length);
                    let from = self.starts[k] as usize;
                    into[start + piece.start..start + piece.end]
                        .copy_from_slice(&self.round[from..from + piece.len()]);
                    start += length as usize;
                }
            }
        }
    }
}

impl Drop for MpiTransport<'_> {
    fn drop(&mut self) {
        MPI_DECOMPOSED.fetch_sub(1, Ordering::SeqCst);
    }
}

/// The start of each rank's part in a gather of `counts` words, into `starts`, and their total.
fn offsets(counts: &[i32], starts: &mut Vec<i32>) -> usize {
    starts.clear();
    let mut at = 0;
    for &c in counts {
        starts.push(at);
        at += c;
    }
    at as usize
}

impl Transport for MpiTransport<'_> {
    fn rank(&self) -> usize {
        usize::try_from(self.comm.rank()).unwrap_or(0)
    }

    fn ranks(&self) -> usize {
        usize::try_from(self.comm.size()).unwrap_or(1)
    }

    fn exchange(&mut self, to: usize, data: &[f64], from: usize, into: &mut Vec<f64>) {
        let (to, from) = (
            self.comm.process_at_rank(to as i32),
            self.comm.process_at_rank(from as i32),
        );
        *into = mpi::request::scope(|scope| {
            let sent = to.immediate_send(scope, data);
            let (received, _) = from.receive_vec::<f64>();
            sent.wait();
            received
        });
    }

    fn exchange_into(&mut self, to: usize, data: &[f64], from: usize, into: &mut [f64]) {
        let (to, from) = (
            self.comm.process_at_rank(to as i32),
            self.comm.process_at_rank(from as i32),
        );
        mpi::request::scope(|scope| {
            let sent = to.immediate_send(scope, data);
            from.receive_into(into);
            sent.wait();
        });
    }

    fn max(&mut self, value: f64) -> f64 {
        // MPI's maximum of a NaN is unspecified: a NaN anywhere is made infinite and flagged.
        let flagged = [
            if value.is_nan() { f64::INFINITY } else { value },
            f64::from(u8::from(value.is_nan())),
        ];
        let mut result = [0.0; 2];
        self.comm
            .all_reduce_into(&flagged[..], &mut result[..], SystemOperation::max());
        if result[1] > 0.0 { f64::NAN } else { result[0] }
    }

    fn sum(&mut self, values: &mut [i64]) {
        // As unsigned integers, whose sum wraps by definition (a signed overflow in MPI's sum
        // would be undefined).
        let n = values.len();
        self.summands.clear();
        self.summands.extend(values.iter().map(|&x| x as u64));
        self.summands.resize(2 * n, 0);
        let (mine, total) = self.summands.split_at_mut(n);
        self.comm
            .all_reduce_into(&mine[..], &mut total[..], SystemOperation::sum());
        for (value, &t) in values.iter_mut().zip(&*total) {
            *value = t as i64;
        }
    }

    fn all_gather(&mut self, data: &[f64], into: &mut Vec<f64>) {
        self.gather_to(None, data, into);
    }

    fn gather(&mut self, root: usize, data: &[f64], into: &mut Vec<f64>) {
        self.gather_to(Some(root), data, into);
    }
}
