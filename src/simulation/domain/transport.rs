//! How the ranks of a decomposed run talk: the [`Transport`] trait, and [`ThreadRanks`], ranks
//! that are threads of one process (for tests, and for a machine without MPI); MPI's is
//! [`MpiTransport`](super::MpiTransport) (feature `mpi`).

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::Duration;

/// The messages of a decomposed run (`f64` words; ids and counts travel as exact integers in
/// them), and exact sums of 64-bit integers. Every rank calls the collective methods in the same order; point-to-point messages
/// between two ranks arrive in the order they were sent.
pub trait Transport {
    /// This rank, in `0..ranks()`.
    fn rank(&self) -> usize;
    /// The number of ranks.
    fn ranks(&self) -> usize;
    /// Sends `data` to rank `to`, then receives the next message from rank `from` into `into`
    /// (replacing its contents). A send must not wait for its receive, so that every rank can
    /// send first.
    fn exchange(&mut self, to: usize, data: &[f64], from: usize, into: &mut Vec<f64>);
    /// As [`exchange`](Self::exchange) for a message whose length is known: exactly
    /// `into.len()` words (the per-step halo, whose lengths are fixed between rebuilds), so
    /// that a transport can receive without allocating.
    fn exchange_into(&mut self, to: usize, data: &[f64], from: usize, into: &mut [f64]);
    /// The largest of every rank's `value` (NaN if any is NaN), on every rank.
    fn max(&mut self, value: f64) -> f64;
    /// Every rank's `data`, concatenated in rank order, into `into` on every rank.
    fn all_gather(&mut self, data: &[f64], into: &mut Vec<f64>);
    /// Replaces `values` with the sum over the ranks of each rank's `values` (of the same
    /// length on every rank), in wrapping integer arithmetic: exact, and so the same bits
    /// whatever the rank count and the order of the additions. Called every step of a run
    /// with bodies. The default gathers every rank's integers (as exact 32-bit halves) and
    /// adds them up on each, in two buffers of its own per call: a transport that must not
    /// allocate per step overrides it (`MpiTransport` does).
    ///
    /// ```
    /// use dpd::simulation::{ThreadRanks, Transport};
    /// let sums = std::thread::scope(|scope| {
    ///     let runs: Vec<_> = ThreadRanks::new(3)
    ///         .into_iter()
    ///         .map(|mut rank| {
    ///             scope.spawn(move || {
    ///                 let mut values = [1 << 40, -(rank.rank() as i64)];
    ///                 rank.sum(&mut values);
    ///                 values
    ///             })
    ///         })
    ///         .collect();
    ///     runs.into_iter().map(|run| run.join().unwrap()).collect::<Vec<_>>()
    /// });
    /// assert_eq!(sums, [[3 << 40, -3]; 3]);
    /// ```
    fn sum(&mut self, values: &mut [i64]) {
        if values.is_empty() {
            return;
        }
        let words: Vec<f64> = values
            .iter()
            .flat_map(|&x| [f64::from((x >> 32) as i32), f64::from(x as u32)])
            .collect();
        let mut all = Vec::new();
        self.all_gather(&words, &mut all);
        values.fill(0);
        for part in all.chunks_exact(words.len()) {
            for (total, w) in values.iter_mut().zip(part.chunks_exact(2)) {
                let x = (i64::from(w[0] as i32) << 32) | i64::from(w[1] as u32);
                *total = total.wrapping_add(x);
            }
        }
    }
    /// As [`all_gather`](Self::all_gather), into `into` on rank `root` only (emptied on the
    /// others), so that only `root` needs the memory of the whole.
    fn gather(&mut self, root: usize, data: &[f64], into: &mut Vec<f64>) {
        self.all_gather(data, into);
        if self.rank() != root {
            into.clear();
        }
    }
}

/// One rank of a set of ranks that are threads of this process, connected by channels:
/// [`ThreadRanks::new`] makes them, one per thread to run. Each message is a new buffer, so a
/// run on them allocates every step; MPI's transport does not.
///
/// ```
/// use dpd::simulation::{ThreadRanks, Transport};
/// let ranks = ThreadRanks::new(3);
/// let largest = std::thread::scope(|scope| {
///     let runs: Vec<_> = ranks
///         .into_iter()
///         .map(|mut rank| scope.spawn(move || rank.max(rank.rank() as f64)))
///         .collect();
///     runs.into_iter().map(|run| run.join().unwrap()).collect::<Vec<_>>()
/// });
/// assert_eq!(largest, [2.0, 2.0, 2.0]);
/// ```
#[derive(Debug)]
pub struct ThreadRanks {
    rank: usize,
    to: Vec<Sender<(usize, Vec<f64>)>>,
    from: Receiver<(usize, Vec<f64>)>,
    /// Messages that arrived before they were asked for, per sender.
    early: Vec<VecDeque<Vec<f64>>>,
    /// Set when a rank's thread panics, so that the others stop waiting for it.
    failed: Arc<AtomicBool>,
}

impl Drop for ThreadRanks {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.failed.store(true, Ordering::Relaxed);
        }
    }
}

impl ThreadRanks {
    /// `ranks` connected ranks (at least one), rank `k` at index `k`.
    pub fn new(ranks: usize) -> Vec<Self> {
        let ranks = ranks.max(1);
        let (senders, receivers): (Vec<_>, Vec<_>) = (0..ranks).map(|_| channel()).unzip();
        let failed = Arc::new(AtomicBool::new(false));
        receivers
            .into_iter()
            .enumerate()
            .map(|(rank, from)| Self {
                rank,
                to: senders.clone(),
                from,
                early: vec![VecDeque::new(); ranks],
                failed: Arc::clone(&failed),
            })
            .collect()
    }

    fn send(&self, to: usize, data: Vec<f64>) {
        // A rank whose thread ended (a panic) drops its receiver; the panic is the error.
        let _ = self.to[to].send((self.rank, data));
    }

    fn receive(&mut self, from: usize) -> Vec<f64> {
        if let Some(data) = self.early[from].pop_front() {
            return data;
        }
        loop {
            match self.from.recv_timeout(Duration::from_millis(100)) {
                Ok((source, data)) if source == from => return data,
                Ok((source, data)) => self.early[source].push_back(data),
                Err(RecvTimeoutError::Timeout) if !self.failed.load(Ordering::Relaxed) => {}
                Err(_) => panic!("rank {} stops: another rank's thread panicked", self.rank),
            }
        }
    }

    /// Every rank's `value`, in rank order.
    fn gather_all(&mut self, value: Vec<f64>) -> Vec<Vec<f64>> {
        for to in (0..self.ranks()).filter(|&to| to != self.rank) {
            self.send(to, value.clone());
        }
        (0..self.ranks())
            .map(|from| {
                if from == self.rank {
                    value.clone()
                } else {
                    self.receive(from)
                }
            })
            .collect()
    }
}

impl Transport for ThreadRanks {
    fn rank(&self) -> usize {
        self.rank
    }

    fn ranks(&self) -> usize {
        self.to.len()
    }

    fn exchange(&mut self, to: usize, data: &[f64], from: usize, into: &mut Vec<f64>) {
        self.send(to, data.to_vec());
        *into = self.receive(from);
    }

    fn exchange_into(&mut self, to: usize, data: &[f64], from: usize, into: &mut [f64]) {
        self.send(to, data.to_vec());
        into.copy_from_slice(&self.receive(from));
    }

    fn max(&mut self, value: f64) -> f64 {
        self.gather_all(vec![value])
            .into_iter()
            .map(|v| v[0])
            .fold(f64::NEG_INFINITY, |a, b| {
                if a.is_nan() || b.is_nan() {
                    f64::NAN
                } else {
                    a.max(b)
                }
            })
    }

    fn all_gather(&mut self, data: &[f64], into: &mut Vec<f64>) {
        into.clear();
        for part in self.gather_all(data.to_vec()) {
            into.extend_from_slice(&part);
        }
    }

    fn gather(&mut self, root: usize, data: &[f64], into: &mut Vec<f64>) {
        into.clear();
        if self.rank != root {
            self.send(root, data.to_vec());
            return;
        }
        for from in 0..self.ranks() {
            if from == root {
                into.extend_from_slice(data);
            } else {
                let part = self.receive(from);
                into.extend_from_slice(&part);
            }
        }
    }
}
