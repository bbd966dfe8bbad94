//! The sweep over the ranks of an MPI job (feature `mpi`): rank 0 holds the queue and the
//! ledger, hands out job ids as threads anywhere fall free and records each result before it
//! answers; every rank runs jobs on its threads, rank 0 included, and at the end every rank
//! gets the record of all jobs, so that [`Sweep::run`](super::Sweep::run) returns the same
//! results on every rank. All MPI calls are made by the thread that called `Sweep::run`, and a
//! panic anywhere in the sweep aborts the MPI job (`MPI_Abort`).
//!
//! The protocol (the gather of thread counts and job checksums, the slots that ask with
//! [`TAG_ASK`] and are answered with [`TAG_JOB`], the end with [`TAG_END`] and the broadcast
//! of the records, the probing every [`POLL`]) is described once, in docs/architecture.md,
//! section "Sweeps".

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

use mpi::environment::{self, Threading, Universe};
use mpi::topology::SimpleCommunicator;
use mpi::traits::{Communicator, Destination, MatchedReceiveVec, Root, Source};
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::ledger::{Job, Jobs, Ledger, Queue, Record, run_job};
use super::{Progress, SweepResults};
use crate::error::{Error, SweepError};

/// The tag of a slot's ask for a job (with its last job's outcome).
const TAG_ASK: i32 = 17;
/// The tag of rank 0's answer: a job id, or nothing for *stop*.
const TAG_JOB: i32 = 18;
/// The tag of rank 0's word that the records of all jobs follow (by broadcast).
const TAG_END: i32 = 19;
/// How often rank 0 looks for asks while it waits.
const POLL: Duration = Duration::from_millis(2);
/// The exit code of an MPI job aborted by a panic (that of a Rust panic).
const PANIC_CODE: i32 = 101;

/// The environment variables set by the MPI launchers (Open MPI's `mpirun`, PMIx, MPICH's and
/// Intel MPI's Hydra, Slurm's `srun --mpi=...`) in the processes they start.
const LAUNCHER_VARIABLES: [&str; 4] = ["OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"];

/// Whether this process was started by an MPI launcher.
fn launched() -> bool {
    LAUNCHER_VARIABLES
        .iter()
        .any(|name| std::env::var_os(name).is_some())
}

/// MPI for the length of one sweep: the world communicator, and the universe when the sweep
/// initialised MPI itself (dropped after the communicator: that finalises MPI).
pub(super) struct Mpi {
    world: SimpleCommunicator,
    _universe: Option<Universe>,
}

impl Mpi {
    /// The number of ranks.
    pub(super) fn size(&self) -> usize {
        usize::try_from(self.world.size()).unwrap_or(1)
    }
}

/// How many sweeps over MPI ranks run in this process now, and how many decomposed runs hold
/// an [`MpiTransport`](crate::simulation::MpiTransport): each refuses to start inside the
/// other, before any collective call (which would wait for ranks busy elsewhere).
pub(crate) static MPI_SWEEPS: AtomicUsize = AtomicUsize::new(0);
pub(crate) static MPI_DECOMPOSED: AtomicUsize = AtomicUsize::new(0);

/// Counts a sweep in [`MPI_SWEEPS`] while it lives.
struct Sweeping;

impl Sweeping {
    fn start() -> Result<Self, Error> {
        if MPI_DECOMPOSED.load(Ordering::SeqCst) > 0 {
            return Err(Error::Sweep(SweepError::InsideDecomposedRun));
        }
        MPI_SWEEPS.fetch_add(1, Ordering::SeqCst);
        Ok(Self)
    }
}

impl Drop for Sweeping {
    fn drop(&mut self) {
        MPI_SWEEPS.fetch_sub(1, Ordering::SeqCst);
    }
}

/// MPI for a sweep: the world of an MPI that is initialised (by an [`MpiSession`] or the
/// program), else MPI initialised now when the process was started by an MPI launcher (and
/// finalised at the end of the sweep), else `None`: the sweep runs in this process alone.
///
/// # Errors
/// [`Error::Sweep`] under a launcher when MPI was finalised already (by an earlier sweep that
/// initialised it): it cannot be initialised twice.
pub(super) fn attach() -> Result<Option<Mpi>, Error> {
    if environment::is_finalized() {
        return if launched() {
            Err(Error::Sweep(SweepError::MpiFinalised))
        } else {
            Ok(None)
        };
    }
    if environment::is_initialized() {
        return Ok(Some(Mpi {
            world: SimpleCommunicator::world(),
            _universe: None,
        }));
    }
    if !launched() {
        return Ok(None);
    }
    let universe = environment::initialize_with_threading(Threading::Serialized).map(|(u, _)| u);
    Ok(Some(Mpi {
        world: SimpleCommunicator::world(),
        _universe: universe,
    }))
}

/// MPI initialised for as long as this lives, so that several sweeps of one program share it.
///
/// A [`Sweep`](super::Sweep) run in a process started by an MPI launcher (`mpirun`, `srun`)
/// initialises MPI itself when it is not yet, and finalises it when it ends; MPI cannot be
/// initialised twice, so a second such sweep in the same process fails. A program that runs
/// several sweeps starts a session first and keeps it until the last one ended. A session
/// started outside a launcher makes a world of one rank (an MPI *singleton*), in which sweeps
/// run in this process as without MPI. When MPI is initialised already (by the program through
/// the `mpi` crate) the session uses it and leaves it initialised when dropped.
///
/// ```
/// use dpd::ensemble::{MpiSession, Sweep};
/// let session = MpiSession::start()?;
/// assert_eq!((session.rank(), session.size()), (0, 1)); // not under mpirun: one rank
/// let squares = Sweep::new([2_u64], 2).run(|x: &u64, seed| Ok(x * x + seed))?;
/// let cubes = Sweep::new([2_u64], 2).run(|x: &u64, seed| Ok(x * x * x + seed))?;
/// assert!(squares.is_root() && cubes.is_root());
/// assert_eq!(cubes.finished[1].result, 9);
/// # Ok::<(), dpd::Error>(())
/// ```
#[must_use = "MPI is finalised when the session is dropped"]
pub struct MpiSession {
    world: SimpleCommunicator,
    _universe: Option<Universe>,
}

impl MpiSession {
    /// Initialises MPI (`MPI_THREAD_SERIALIZED`), or uses it when it is initialised already.
    ///
    /// # Errors
    /// [`Error::Sweep`] when MPI was finalised already in this process.
    ///
    /// ```
    /// let session = dpd::ensemble::MpiSession::start()?;
    /// assert!(session.rank() < session.size());
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn start() -> Result<Self, Error> {
        if environment::is_finalized() {
            return Err(Error::Sweep(SweepError::MpiFinalised));
        }
        let universe =
            environment::initialize_with_threading(Threading::Serialized).map(|(u, _)| u);
        Ok(Self {
            world: SimpleCommunicator::world(),
            _universe: universe,
        })
    }

    /// This process's rank in the MPI world.
    ///
    /// ```
    /// let session = dpd::ensemble::MpiSession::start()?;
    /// if session.rank() == 0 {
    ///     println!("rank 0 of {}", session.size());
    /// }
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn rank(&self) -> usize {
        usize::try_from(self.world.rank()).unwrap_or(0)
    }

    /// The MPI world, for the decomposed runs' transport.
    pub(crate) fn world(&self) -> &SimpleCommunicator {
        &self.world
    }

    /// The number of ranks in the MPI world.
    ///
    /// ```
    /// let session = dpd::ensemble::MpiSession::start()?;
    /// assert!(session.size() >= 1);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn size(&self) -> usize {
        usize::try_from(self.world.size()).unwrap_or(1)
    }
}

/// Aborts the MPI job when the sweep's thread unwinds from a panic.
struct AbortOnPanic<'w>(&'w SimpleCommunicator);

impl Drop for AbortOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.abort(PANIC_CODE);
        }
    }
}

/// What a thread that runs jobs tells the sweep's thread.
enum Event {
    /// Job `id` was run, with this outcome.
    Done(usize, Result<String, Error>),
    /// A run panicked (its message is printed already).
    Panicked,
}

/// Tells the sweep's thread when the thread that holds it unwinds from a panic.
struct ReportPanic(mpsc::Sender<Event>);

impl Drop for ReportPanic {
    fn drop(&mut self) {
        if std::thread::panicking() {
            // Nobody to tell when the sweep's thread is gone.
            let _ = self.0.send(Event::Panicked);
        }
    }
}

/// The sweep of `jobs` over the ranks of `mpi`'s world, `workers` threads on this rank.
/// `report` is called on rank 0 with the progress once the ledger is open and after every
/// outcome.
#[expect(
    clippy::too_many_arguments,
    reason = "the parts of the sweep, taken apart once"
)]
pub(super) fn run<P, R, F>(
    mpi: &Mpi,
    points: &[P],
    jobs: Jobs,
    workers: usize,
    results_file: Option<PathBuf>,
    started: Instant,
    report: &mut dyn FnMut(Progress),
    run: &F,
) -> Result<SweepResults<P, R>, Error>
where
    P: Clone + Sync,
    R: Serialize + DeserializeOwned,
    F: Fn(&P, u64) -> Result<R, Error> + Sync,
{
    let _sweeping = Sweeping::start()?;
    let world = &mpi.world;
    let _abort = AbortOnPanic(world);
    let size = mpi.size();
    let rank = usize::try_from(world.rank()).unwrap_or(0);
    let root = world.process_at_rank(0);
    let mine = [workers as u64, jobs.checksum()];
    if rank == 0 {
        let mut all = vec![0_u64; 2 * size];
        root.gather_into_root(&mine[..], &mut all[..]);
        let threads: Vec<usize> = all.chunks(2).map(|c| c[0] as usize).collect();
        let opened = match all.chunks(2).position(|c| c[1] != mine[1]) {
            Some(rank) => Err(Error::Sweep(SweepError::RanksDisagree { rank })),
            None => Ledger::<R>::open(jobs, results_file, started),
        };
        let mut header = Writer::default();
        let mut ledger = match opened {
            Ok(ledger) => {
                header.u64(0).u64(ledger.pending().len() as u64);
                broadcast(world, Some(header.0));
                ledger
            }
            Err(error) => {
                header.u64(1).bytes(error.to_string().as_bytes());
                broadcast(world, Some(header.0));
                return Err(error);
            }
        };
        let pending = ledger.pending().len();
        let remote_slots = threads[1..].iter().map(|&t| t.min(pending)).sum();
        report(ledger.progress());
        let mut runs_per_rank = vec![0; size];
        let status = serve(
            world,
            &mut ledger,
            remote_slots,
            workers.min(pending),
            points,
            run,
            &mut runs_per_rank,
            report,
        );
        let records = status.and_then(|()| ledger.records());
        let mut last = Writer::default();
        match &records {
            Ok(records) => {
                last.u64(0);
                for &runs in &runs_per_rank {
                    last.u64(runs as u64);
                }
                encode_records(&mut last, records);
            }
            Err(error) => {
                last.u64(1).bytes(error.to_string().as_bytes());
            }
        }
        for other in 1..size {
            world
                .process_at_rank(other as i32)
                .send_with_tag(&[0_u8; 0][..], TAG_END);
        }
        broadcast(world, Some(last.0));
        records?;
        let mut results = ledger.into_results(points);
        results.runs_per_rank = runs_per_rank;
        Ok(results)
    } else {
        root.gather_into(&mine[..]);
        let from_root = |message: &[u8]| Error::Remote {
            rank: 0,
            message: String::from_utf8_lossy(message).into_owned(),
        };
        let header = broadcast(world, None);
        let mut reader = Reader(&header);
        let pending = match reader.u64() {
            Ok(0) => reader.u64(),
            Ok(_) => return Err(from_root(reader.bytes()?)),
            Err(error) => Err(error),
        };
        // Rank 0 goes on to serve this rank's slots: a header that does not read is fatal.
        let pending = pending.unwrap_or_else(|error| {
            eprintln!("dpd: MPI rank {rank}: {error}");
            world.abort(1)
        }) as usize;
        work(world, &jobs, workers.min(pending), points, run);
        // Waiting in the broadcast would spin a core, maybe for hours, beside the ranks still
        // running jobs: rank 0's word is waited for by probing.
        while root.immediate_probe_with_tag(TAG_END).is_none() {
            std::thread::sleep(POLL);
        }
        let _ = root.receive_vec_with_tag::<u8>(TAG_END);
        let last = broadcast(world, None);
        let mut reader = Reader(&last);
        if reader.u64()? != 0 {
            return Err(from_root(reader.bytes()?));
        }
        let runs_per_rank = (0..size)
            .map(|_| reader.u64().map(|runs| runs as usize))
            .collect::<Result<Vec<_>, _>>()?;
        let mut ledger = Ledger::<R>::open(jobs, None, started)?;
        for id in 0..ledger.progress().total {
            let record = decode_record(&mut reader)?;
            ledger.adopt(id, record)?;
        }
        let mut results = ledger.into_results(points);
        results.rank = rank;
        results.runs_per_rank = runs_per_rank;
        Ok(results)
    }
}

/// Rank 0's part: runs jobs on `local` threads, answers the asks of `remote_slots` slots on the
/// other ranks, and records every outcome in `ledger` (then calls `report`), counting the runs
/// of each rank in `runs_per_rank`. An error of the ledger closes the queue: the runs in flight
/// finish, their outcomes are dropped, every slot is stopped, and the error is returned.
#[expect(
    clippy::too_many_arguments,
    reason = "rank 0's state, lent for the sweep"
)]
fn serve<P, R, F>(
    world: &SimpleCommunicator,
    ledger: &mut Ledger<R>,
    remote_slots: usize,
    local: usize,
    points: &[P],
    run: &F,
    runs_per_rank: &mut [usize],
    report: &mut dyn FnMut(Progress),
) -> Result<(), Error>
where
    P: Sync,
    R: Serialize + DeserializeOwned,
    F: Fn(&P, u64) -> Result<R, Error> + Sync,
{
    let queue = Queue::new(ledger.pending());
    let (sender, receiver) = mpsc::channel();
    std::thread::scope(|scope| {
        // Abort at once: unwinding would first wait for the runs in flight (the scope's join).
        let _abort = AbortOnPanic(world);
        for _ in 0..local {
            let sender = sender.clone();
            let queue = &queue;
            scope.spawn(move || {
                let _guard = ReportPanic(sender.clone());
                while let Some(job) = queue.next() {
                    let outcome = run_job(run, &points[job.point], job.seed);
                    if sender.send(Event::Done(job.id, outcome)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(sender);
        let mut status = Ok(());
        let mut record = |rank: usize, id: usize, outcome, status: &mut Result<(), Error>| {
            if status.is_err() {
                return; // stopping: outcomes are dropped
            }
            runs_per_rank[rank] += 1;
            match ledger.record(id, outcome) {
                Ok(()) => report(ledger.progress()),
                Err(error) => {
                    queue.close();
                    *status = Err(error);
                }
            }
        };
        let (mut stopped, mut local_done) = (0, local == 0);
        while stopped < remote_slots || !local_done {
            while let Some(probed) = world
                .any_process()
                .immediate_matched_probe_with_tag(TAG_ASK)
            {
                let (ask, from) = probed.matched_receive_vec::<u8>();
                let from = usize::try_from(from.source_rank()).unwrap_or(0);
                match decode_ask(&ask, from) {
                    Ok(Some((id, outcome))) => record(from, id, outcome, &mut status),
                    Ok(None) => {}
                    Err(error) => {
                        queue.close();
                        if status.is_ok() {
                            status = Err(error);
                        }
                    }
                }
                // Answered only now, after the outcome is on disk.
                let answer = queue.next().map(|job| (job.id as u64).to_le_bytes());
                let answer: &[u8] = answer.as_ref().map_or(&[], |id| &id[..]);
                world
                    .process_at_rank(from as i32)
                    .send_with_tag(answer, TAG_JOB);
                if answer.is_empty() {
                    stopped += 1;
                }
            }
            if local_done {
                std::thread::sleep(POLL);
                continue;
            }
            match receiver.recv_timeout(POLL) {
                Ok(Event::Done(id, outcome)) => record(0, id, outcome, &mut status),
                Ok(Event::Panicked) => world.abort(PANIC_CODE),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => local_done = true,
            }
        }
        status
    })
}

/// The part of a rank other than 0: runs `slots` slots on as many threads, each asking rank 0
/// for jobs until it is told to stop, and sends back every outcome.
fn work<P, R, F>(world: &SimpleCommunicator, jobs: &Jobs, slots: usize, points: &[P], run: &F)
where
    P: Sync,
    R: Serialize,
    F: Fn(&P, u64) -> Result<R, Error> + Sync,
{
    let root = world.process_at_rank(0);
    // One ask, one answer: the next job, or `None` for stop.
    let ask = |done: Option<(usize, Result<String, Error>)>| -> Option<Job> {
        root.send_with_tag(&encode_ask(done)[..], TAG_ASK);
        let (answer, _) = root.receive_vec_with_tag::<u8>(TAG_JOB);
        let id = u64::from_le_bytes(answer.try_into().ok()?);
        Some(jobs.job(id as usize))
    };
    let (job_sender, job_receiver) = mpsc::channel::<Job>();
    let job_receiver = Mutex::new(job_receiver);
    let (sender, receiver) = mpsc::channel();
    std::thread::scope(|scope| {
        let _abort = AbortOnPanic(world);
        for _ in 0..slots {
            let sender = sender.clone();
            let job_receiver = &job_receiver;
            scope.spawn(move || {
                let _guard = ReportPanic(sender.clone());
                loop {
                    // The lock is held only while waiting for a job, never during a run.
                    let job = job_receiver
                        .lock()
                        .unwrap_or_else(PoisonError::into_inner)
                        .recv();
                    let Ok(job) = job else { break };
                    let outcome = run_job(run, &points[job.point], job.seed);
                    if sender.send(Event::Done(job.id, outcome)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(sender);
        let mut running = 0;
        for _ in 0..slots {
            if let Some(job) = ask(None) {
                // The threads live as long as this sender: the send cannot fail.
                let _ = job_sender.send(job);
                running += 1;
            }
        }
        while running > 0 {
            match receiver.recv() {
                Ok(Event::Done(id, outcome)) => {
                    running -= 1;
                    if let Some(job) = ask(Some((id, outcome))) {
                        let _ = job_sender.send(job);
                        running += 1;
                    }
                }
                // A thread gone without a word cannot happen: threads end on the closed
                // channel below, or by a panic, which they report.
                Ok(Event::Panicked) | Err(_) => world.abort(PANIC_CODE),
            }
        }
        drop(job_sender);
    });
}

/// Broadcasts `bytes` from rank 0 (`Some` there, `None` elsewhere); returns them on every rank.
fn broadcast(world: &SimpleCommunicator, bytes: Option<Vec<u8>>) -> Vec<u8> {
    let root = world.process_at_rank(0);
    let mut len = bytes.as_ref().map_or(0, |b| b.len() as u64);
    root.broadcast_into(&mut len);
    let mut buffer = bytes.unwrap_or_else(|| vec![0; len as usize]);
    root.broadcast_into(&mut buffer[..]);
    buffer
}

/// An ask: `0` without an outcome; `1`, the job id and its result's JSON; `2`, the job id and
/// its error's message.
fn encode_ask(done: Option<(usize, Result<String, Error>)>) -> Vec<u8> {
    let mut ask = Writer::default();
    match done {
        None => {
            ask.u64(0);
        }
        Some((id, Ok(result))) => {
            ask.u64(1).u64(id as u64).bytes(result.as_bytes());
        }
        Some((id, Err(error))) => {
            ask.u64(2)
                .u64(id as u64)
                .bytes(error.to_string().as_bytes());
        }
    }
    ask.0
}

/// The outcome an ask from rank `from` carries, if any: a failure as [`Error::Remote`].
type Outcome = Option<(usize, Result<String, Error>)>;

/// Reads an ask of [`encode_ask`] from rank `from`.
fn decode_ask(ask: &[u8], from: usize) -> Result<Outcome, Error> {
    let mut reader = Reader(ask);
    let kind = reader.u64()?;
    if kind == 0 {
        return Ok(None);
    }
    let id = reader.u64()? as usize;
    let text = reader.text()?;
    match kind {
        1 => Ok(Some((id, Ok(text)))),
        2 => Ok(Some((
            id,
            Err(Error::Remote {
                rank: from,
                message: text,
            }),
        ))),
        _ => Err(malformed()),
    }
}

/// Appends the records of all jobs: for each, `0` and the result's JSON (fresh), `1` and the
/// JSON (resumed), `2`, the rank and the error's message (failed), `3` (not run).
fn encode_records(writer: &mut Writer, records: &[Record]) {
    for record in records {
        match record {
            Record::Finished { result, resumed } => {
                writer.u64(u64::from(*resumed)).bytes(result.as_bytes());
            }
            Record::Failed(error) => {
                let (rank, message) = match error {
                    Error::Remote { rank, message } => (*rank, message.clone()),
                    other => (0, other.to_string()),
                };
                writer.u64(2).u64(rank as u64).bytes(message.as_bytes());
            }
            Record::Pending => {
                writer.u64(3);
            }
        }
    }
}

/// Reads one record of [`encode_records`].
fn decode_record(reader: &mut Reader<'_>) -> Result<Record, Error> {
    Ok(match reader.u64()? {
        kind @ (0 | 1) => Record::Finished {
            result: reader.text()?,
            resumed: kind == 1,
        },
        2 => {
            let rank = reader.u64()? as usize;
            Record::Failed(Error::Remote {
                rank,
                message: reader.text()?,
            })
        }
        3 => Record::Pending,
        _ => return Err(malformed()),
    })
}

/// The error of a message between the ranks that does not read: a bug, or ranks of different
/// builds of the crate.
fn malformed() -> Error {
    Error::Sweep(SweepError::MalformedMessage { reason: None })
}

/// Writes a message: little-endian `u64`s and byte strings prefixed by their length.
#[derive(Default)]
struct Writer(Vec<u8>);

impl Writer {
    fn u64(&mut self, value: u64) -> &mut Self {
        self.0.extend_from_slice(&value.to_le_bytes());
        self
    }

    fn bytes(&mut self, bytes: &[u8]) -> &mut Self {
        self.u64(bytes.len() as u64);
        self.0.extend_from_slice(bytes);
        self
    }
}

/// Reads a message of [`Writer`].
struct Reader<'m>(&'m [u8]);

impl<'m> Reader<'m> {
    fn u64(&mut self) -> Result<u64, Error> {
        let (head, rest) = self.0.split_first_chunk::<8>().ok_or_else(malformed)?;
        self.0 = rest;
        Ok(u64::from_le_bytes(*head))
    }

    fn bytes(&mut self) -> Result<&'m [u8], Error> {
        let len = usize::try_from(self.u64()?).map_err(|_| malformed())?;
        if len > self.0.len() {
            return Err(malformed());
        }
        let (bytes, rest) = self.0.split_at(len);
        self.0 = rest;
        Ok(bytes)
    }

    fn text(&mut self) -> Result<String, Error> {
        String::from_utf8(self.bytes()?.to_vec()).map_err(|_| malformed())
    }
}
