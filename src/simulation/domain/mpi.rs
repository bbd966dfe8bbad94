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
/// ```
/// let session = dpd::ensemble::MpiSession::start()?;
/// let transport = dpd::simulation::MpiTransport::new(&session)?;
/// # use dpd::simulation::Transport;
/// assert_eq!(transport.ranks(), session.size());
/// # Ok::<(), dpd::Error>(())
/// ```
pub struct MpiTransport<'session> {
    comm: SimpleCommunicator,
    /// Each rank's word count and where its words start, of the last gather.
    counts: Vec<i32>,
    starts: Vec<i32>,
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
            counts: Vec::new(),
            starts: Vec::new(),
            summands: Vec::new(),
            _session: PhantomData,
        })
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
        let count = data.len() as i32;
        self.counts.resize(self.ranks(), 0);
        self.comm.all_gather_into(&count, &mut self.counts[..]);
        into.resize(offsets(&self.counts, &mut self.starts), 0.0);
        let mut partition = PartitionMut::new(&mut into[..], &self.counts[..], &self.starts[..]);
        self.comm.all_gather_varcount_into(data, &mut partition);
    }

    fn gather(&mut self, root: usize, data: &[f64], into: &mut Vec<f64>) {
        let count = data.len() as i32;
        let process = self.comm.process_at_rank(root as i32);
        into.clear();
        if self.rank() != root {
            process.gather_into(&count);
            process.gather_varcount_into(data);
            return;
        }
        self.counts.resize(self.ranks(), 0);
        process.gather_into_root(&count, &mut self.counts[..]);
        into.resize(offsets(&self.counts, &mut self.starts), 0.0);
        let mut partition = PartitionMut::new(&mut into[..], &self.counts[..], &self.starts[..]);
        process.gather_varcount_into_root(data, &mut partition);
    }
}
