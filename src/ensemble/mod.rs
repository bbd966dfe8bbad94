//! Sweeps over state points and seeds: independent runs side by side on all cores, one thread
//! each, every result saved the moment it is finished, and an interrupted sweep resumed
//! without redoing the runs it finished.
//!
//! # Jobs
//!
//! A [`Sweep`] runs a function of the user's once per *job*, a pair of a state point `P` (any
//! serialisable struct of parameters: a density, a repulsion, a volume fraction...) and a seed.
//! The jobs are in *job order*: the points in the order given and, for each point, the seeds in
//! the order given. [`SweepResults`] lists the results in that order, whatever order the runs
//! finished in. The point type needs `Serialize + Clone + Sync` (it is shared by the workers
//! and cloned into the results), the result type `Serialize + DeserializeOwned` (it travels
//! from its worker as JSON, and is read back from it).
//!
//! The seed is handed to the run as given, so the same seed at two points gives the same
//! initial positions and noise (common random numbers, which make the differences between
//! points less noisy); a run that wants independent streams mixes its point into the seed.
//!
//! Each run must be a function of its point and seed alone (no shared state, no clock, no
//! global random generator), and should build its [`Simulation`](crate::Simulation) with
//! `.threads(1)`: the sweep supplies the parallelism, one run per core, which for the many
//! small runs of a sweep is faster than threads within each run (no synchronisation at every
//! step). Then a result does not depend on which worker ran it, when, or beside what, so a
//! sweep gives the same results on 1 or 64 cores, and a resumed sweep the same as one that was
//! never interrupted.
//!
//! # Scheduling
//!
//! Runs at different points can differ in cost by orders of magnitude (a dense suspension
//! against a dilute fluid), so the jobs are not split among the workers in advance: each
//! worker takes the next unfinished job from a shared counter as soon as it is free. Results
//! go over a channel to the calling thread, which writes each one to the results file and then
//! reports [`Progress`]. Workers and this thread block while they wait; nothing polls.
//!
//! # Results file
//!
//! With [`Sweep::results_file`], every finished run is appended to a JSON Lines file, one line
//! per run, in the order the runs finished:
//!
//! ```text
//! {"point":{"a":25.0,"density":3.0},"seed":0,"result":{"temperature":0.99}}
//! ```
//!
//! The point is written as compact JSON with the keys of every object (the fields of a
//! struct) in sorted order, so that a point has one text whatever the order of its fields or
//! the features of serde_json; the seed as an integer; the result as serde_json writes the
//! result type. Floats are written in their shortest form that reads back to the same bits
//! (serde_json with `float_roundtrip`). A line is written whole and synced to disk
//! (`sync_data`, a few milliseconds at most, nothing beside a run) before the progress of its
//! run is reported, so a process that is killed, or a machine that loses power, loses at most
//! the runs in flight. A failed run is not written.
//!
//! # Resuming
//!
//! When the results file exists, a sweep reads it first. A line whose point and seed are a job
//! of the sweep marks that job as finished: it is not run again and its result is read from
//! the line. Points are matched on their serialised form, so floats compare bit for bit, and
//! resumed results are the same bits as fresh ones (fresh results are also read back from the
//! line that was written, so every result goes through the same path). The points and seeds
//! may be given in another order than before, and new ones added.
//!
//! A line records what was run only by its point and seed: a run function changed between
//! two sweeps on one file (another time step, more steps) is not noticed. Whatever changes a
//! result belongs in the point, or in the name of the file.
//!
//! The sweep never rewrites or deletes a finished result. An incomplete last line, one
//! without its line break (a process killed while writing it), is dropped: the file is cut
//! back to its last complete line (unless the fragment is itself a whole line of an
//! unfinished job, which is then kept and finished with its line break). Blank lines are
//! skipped. Any other line it cannot use stops the sweep before it runs anything:
//! [`Error::ResultsFile`] for a line that is not a result of the sweep's result type or
//! repeats a job, [`Error::ResultNotInSweep`] for a result of a job the sweep does not have.
//! Ignoring them would be quietly wrong: such a file is the record of another sweep (or of
//! this one with points removed or another result type), and running on would mix two sweeps
//! in one file, or drop or redo finished work, without anyone noticing. The error says which
//! line; the user decides (another file name, the points put back).
//!
//! The file is locked while the sweep runs (an advisory lock, [`std::fs::File::try_lock`]), so
//! two sweeps on one file refuse with [`Error::Sweep`] instead of interleaving.
//!
//! # Failures
//!
//! A run that returns an error does not stop the sweep: the other jobs run, the failed one is
//! not written (so that resuming the sweep tries it again) and [`SweepResults::failures`]
//! lists it with its point, seed and error. A result that cannot be written as JSON, or does
//! not read back (serde_json writes NaN and infinite floats as `null`, which does not read
//! back as a float), is that run's failure, [`Error::Sweep`]. A panic in the run function is
//! not caught: no more jobs are started, the runs in flight finish and are written, and the
//! panic continues from [`Sweep::run`].
//!
//! # Over the ranks of an MPI job
//!
//! With the cargo feature `mpi` (off by default; it needs an MPI library, see the README), a
//! program started by an MPI launcher (`mpirun -n K`, `srun`) shares its sweeps among the
//! ranks with no change to its code: [`Sweep::run`] initialises MPI when it is not yet (and
//! finalises it when it ends), or uses the MPI that the program initialised (`MpiSession`,
//! needed to run several sweeps in one MPI program). Outside a launcher, and in an MPI world of
//! one rank, the sweep runs in this process exactly as without the feature, and without MPI
//! calls.
//!
//! With several ranks, rank 0 reads and writes the results file and hands out the jobs, one at
//! a time, as threads anywhere fall free; every rank, rank 0 included, runs jobs on its
//! [`workers`](Sweep::workers) threads (by default each rank's available parallelism, which
//! under `mpirun`'s default binding is the cores bound to the rank). Only rank 0 opens the
//! results file, and it holds the same records, bit for bit, however the runs were
//! distributed, as the sweep's in one process. Rank 0 reports the [`Progress`]
//! ([`Sweep::on_progress`] is called there only), and `run` returns the same
//! [`SweepResults`] on every rank: [`SweepResults::is_root`] says which one should print and
//! write, [`SweepResults::runs_per_rank`] how the runs were shared. A run's error on another
//! rank reaches the results as [`Error::Remote`], with its message. The protocol between the
//! ranks is described in docs/architecture.md, section "Sweeps".
//!
//! A rank that dies takes the MPI job with it (MPI cannot go on without it), as does a panic
//! in a run on any rank (the sweep aborts the MPI job: unwinding would leave the other ranks
//! waiting). What was written stays written, and the sweep started again on the same results
//! file runs only what is missing.
//!
//! ```
//! use dpd::ensemble::Sweep;
//! use dpd::prelude::*;
//! use serde::Serialize;
//!
//! #[derive(Clone, Serialize)]
//! struct Point {
//!     a: f64,
//! }
//!
//! // The kinetic temperature of a small 2D fluid after 20 steps, for one repulsion and seed.
//! let run = |point: &Point, seed: u64| -> Result<f64, Error> {
//!     let b = PeriodicBox::<D2>::cubic(5.0)?;
//!     let mut sim = Simulation::builder(b)
//!         .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, seed)?)
//!         .pair_force(SoftRepulsion::new(point.a, 1.0)?)
//!         .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?)
//!         .integrator(VelocityVerlet::groot_warren(0.65)?)
//!         .time_step(0.02)
//!         .seed(seed)
//!         .threads(1)
//!         .build()?;
//!     sim.run(20)?;
//!     Ok(sim.kinetic_temperature())
//! };
//! let directory = tempfile::tempdir().expect("temporary directory");
//! let file = directory.path().join("temperatures.jsonl");
//! let points = vec![Point { a: 15.0 }, Point { a: 25.0 }];
//! let results = Sweep::new(points.clone(), 2).results_file(&file).run(run)?;
//! assert_eq!(results.finished.len(), 4);
//! assert_eq!(std::fs::read_to_string(&file).expect("file").lines().count(), 4);
//!
//! // Run again on the same file: every job is finished, nothing runs, the same results.
//! let again = Sweep::new(points, 2).results_file(&file).run(|_: &Point, _| -> Result<f64, Error> {
//!     unreachable!("every run is finished")
//! })?;
//! assert_eq!(again.resumed, 4);
//! let bits = |r: &dpd::ensemble::SweepResults<Point, f64>| {
//!     r.finished.iter().map(|f| f.result.to_bits()).collect::<Vec<_>>()
//! };
//! assert_eq!(bits(&again), bits(&results));
//! # Ok::<(), dpd::Error>(())
//! ```

#[cfg(feature = "mpi")]
pub(crate) mod distributed;
mod ledger;

use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::{Error, SweepError};
#[cfg(feature = "mpi")]
pub use distributed::MpiSession;
use ledger::{Jobs, Ledger, Queue, run_job};

/// A sweep over state points and seeds, set up by its builder methods and started by
/// [`run`](Self::run).
///
/// `P` is the state point: any type that serde can write as JSON, cloned into the results.
///
/// ```
/// use dpd::ensemble::Sweep;
/// let results = Sweep::new(vec![1.0, 2.0], 3).workers(2).run(|x: &f64, seed| Ok(x * seed as f64))?;
/// let values: Vec<f64> = results.finished.iter().map(|f| f.result).collect();
/// assert_eq!(values, [0.0, 1.0, 2.0, 0.0, 2.0, 4.0]);
/// # Ok::<(), dpd::Error>(())
/// ```
#[must_use = "a sweep does nothing until `run` is called"]
pub struct Sweep<'a, P> {
    points: Vec<P>,
    seeds: Vec<u64>,
    workers: Option<usize>,
    results_file: Option<PathBuf>,
    on_progress: Option<Box<dyn FnMut(Progress) + 'a>>,
}

impl<'a, P> Sweep<'a, P>
where
    P: Serialize + Clone + Sync,
{
    /// A sweep over `points`, each run with the seeds `0..seeds_per_point`.
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let results = Sweep::new(vec!["dilute", "dense"], 2).run(|point: &&str, seed| Ok(seed))?;
    /// let jobs: Vec<(&str, u64)> = results.finished.iter().map(|f| (f.point, f.seed)).collect();
    /// assert_eq!(jobs, [("dilute", 0), ("dilute", 1), ("dense", 0), ("dense", 1)]);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn new(points: impl IntoIterator<Item = P>, seeds_per_point: u64) -> Self {
        Self::with_seeds(points, 0..seeds_per_point)
    }

    /// A sweep over `points`, each run with every seed of `seeds`, in that order.
    ///
    /// [`run`](Self::run) refuses a seed given twice ([`Error::Sweep`]): the two runs would be
    /// the same.
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let results = Sweep::with_seeds([0.5], [11, 7]).run(|x: &f64, seed| Ok(x + seed as f64))?;
    /// let seeds: Vec<u64> = results.finished.iter().map(|f| f.seed).collect();
    /// assert_eq!(seeds, [11, 7]);
    /// assert!(Sweep::with_seeds([0.5], [3, 3]).run(|_: &f64, _| Ok(0)).is_err());
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn with_seeds(
        points: impl IntoIterator<Item = P>,
        seeds: impl IntoIterator<Item = u64>,
    ) -> Self {
        Self {
            points: points.into_iter().collect(),
            seeds: seeds.into_iter().collect(),
            workers: None,
            results_file: None,
            on_progress: None,
        }
    }

    /// Runs on `workers` threads (at least 1; by default as many as
    /// [`std::thread::available_parallelism`] reports, and never more than there are jobs to
    /// run). Each run should use one thread itself (`.threads(1)` on its simulation). Over MPI,
    /// each rank runs this many threads, counted on that rank.
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let results = Sweep::new([1_u32, 2, 3], 1).workers(1).run(|x: &u32, _| Ok(x * x))?;
    /// assert_eq!(results.finished.iter().map(|f| f.result).sum::<u32>(), 14);
    /// assert!(Sweep::new([1_u32], 1).workers(0).run(|x: &u32, _| Ok(*x)).is_err());
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn workers(mut self, workers: usize) -> Self {
        self.workers = Some(workers);
        self
    }

    /// Appends every finished run to the JSON Lines file at `path` (created if missing), and
    /// first reads the file to skip the jobs it holds: see the [module documentation](self)
    /// for the format and the resume rules.
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let directory = tempfile::tempdir().expect("temporary directory");
    /// let path = directory.path().join("squares.jsonl");
    /// Sweep::new([3_u64], 2).results_file(&path).run(|x: &u64, seed| Ok(x * x + seed))?;
    /// let text = std::fs::read_to_string(&path).expect("results");
    /// let mut lines: Vec<&str> = text.lines().collect();
    /// lines.sort(); // written in the order the runs finished
    /// assert_eq!(lines, [r#"{"point":3,"seed":0,"result":9}"#, r#"{"point":3,"seed":1,"result":10}"#]);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn results_file(mut self, path: impl Into<PathBuf>) -> Self {
        self.results_file = Some(path.into());
        self
    }

    /// Calls `report` on the calling thread with the sweep's [`Progress`]: once before any run
    /// (after the results file was read, so it shows the resumed runs) and after every finished
    /// or failed run, once its result is on disk. A progress bar can be drawn from it. Over MPI
    /// it is called on rank 0 only, for the runs of all ranks.
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let mut done = Vec::new();
    /// Sweep::new([1.0], 3)
    ///     .on_progress(|progress| done.push((progress.done(), progress.total)))
    ///     .run(|x: &f64, _| Ok(*x))?;
    /// assert_eq!(done, [(0, 3), (1, 3), (2, 3), (3, 3)]);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn on_progress(mut self, report: impl FnMut(Progress) + 'a) -> Self {
        self.on_progress = Some(Box::new(report));
        self
    }

    /// Runs every job that is not already in the results file, `run(point, seed)` for each, and
    /// returns all the results in job order.
    ///
    /// A run's error is not the sweep's: it is listed in [`SweepResults::failures`] and the
    /// other jobs go on.
    ///
    /// # Errors
    /// Before any run: [`Error::Sweep`] for a point or seed given twice, no workers, a point
    /// that cannot be written as JSON, a results file that is not a regular file or is in use
    /// by another sweep;
    /// [`Error::ResultsFile`] and [`Error::ResultNotInSweep`] for a results file that is not
    /// this sweep's; [`Error::Io`] when it cannot be read. During the sweep: [`Error::Io`] when
    /// a result cannot be written (the workers then start no more runs; the results written so
    /// far stay in the file). Over MPI (feature `mpi`): [`Error::Sweep`] for ranks given
    /// different points or seeds, or a second sweep in a process whose first one finalised
    /// MPI; on the ranks other than 0, rank 0's error as [`Error::Remote`].
    ///
    /// ```
    /// use dpd::Error;
    /// use dpd::ensemble::Sweep;
    /// let results = Sweep::new([1.0, -1.0, 4.0], 1).run(|x: &f64, _| {
    ///     // The run's own error, a message here, as `Error::External`.
    ///     if *x < 0.0 { Err(Error::external(format!("{x} has no real root"))) } else { Ok(x.sqrt()) }
    /// })?;
    /// assert_eq!(results.finished.iter().map(|f| f.result).collect::<Vec<_>>(), [1.0, 2.0]);
    /// assert_eq!(results.failures.len(), 1);
    /// assert_eq!((results.failures[0].point, results.failures[0].seed), (-1.0, 0));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn run<R, F>(self, run: F) -> Result<SweepResults<P, R>, Error>
    where
        R: Serialize + DeserializeOwned,
        F: Fn(&P, u64) -> Result<R, Error> + Sync,
    {
        let started = Instant::now();
        let Self {
            points,
            seeds,
            workers,
            results_file,
            mut on_progress,
        } = self;
        let workers = match workers {
            Some(0) => return Err(Error::Sweep(SweepError::NoWorkers)),
            Some(workers) => workers,
            None => std::thread::available_parallelism().map_or(1, NonZeroUsize::get),
        };
        let jobs = Jobs::new(&points, seeds)?;
        let mut report = |progress: Progress| {
            if let Some(report) = on_progress.as_mut() {
                report(progress);
            }
        };
        // Under an MPI launcher with several ranks, the sweep is shared by the ranks; with one,
        // it runs here as without MPI. MPI lives until the end of this function.
        #[cfg(feature = "mpi")]
        let mpi = distributed::attach()?;
        #[cfg(feature = "mpi")]
        if let Some(mpi) = mpi.as_ref().filter(|mpi| mpi.size() > 1) {
            return distributed::run(
                mpi,
                &points,
                jobs,
                workers,
                results_file,
                started,
                &mut report,
                &run,
            );
        }
        let mut ledger = Ledger::<R>::open(jobs, results_file, started)?;
        let queue = Queue::new(ledger.pending());
        report(ledger.progress());
        run_on_threads(&queue, workers, &points, &run, |job, outcome| {
            ledger.record(job, outcome)?;
            report(ledger.progress());
            Ok(())
        })?;
        Ok(ledger.into_results(&points))
    }
}

/// Runs the jobs of `queue` on `workers` scoped threads and hands each outcome to `record` on
/// the calling thread, in the order they finish. An error of `record` closes the queue: the
/// runs in flight finish, their outcomes are dropped, and the error is returned.
fn run_on_threads<P, R, F>(
    queue: &Queue,
    workers: usize,
    points: &[P],
    run: &F,
    mut record: impl FnMut(usize, Result<String, Error>) -> Result<(), Error>,
) -> Result<(), Error>
where
    P: Sync,
    R: Serialize,
    F: Fn(&P, u64) -> Result<R, Error> + Sync,
{
    let workers = workers.min(queue.len());
    let (sender, receiver) = mpsc::channel();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                let sender = sender.clone();
                scope.spawn(move || {
                    // A panicking run stops the others from starting new ones; the panic
                    // itself is passed on below.
                    let _guard = CloseOnPanic(queue);
                    while let Some(job) = queue.next() {
                        let outcome = run_job(run, &points[job.point], job.seed);
                        if sender.send((job.id, outcome)).is_err() {
                            break; // the collector stopped on an error
                        }
                    }
                })
            })
            .collect();
        // The loop below ends when the last worker has dropped its sender.
        drop(sender);
        let mut status = Ok(());
        for (job, outcome) in &receiver {
            if let Err(error) = record(job, outcome) {
                queue.close();
                status = Err(error);
                break;
            }
        }
        drop(receiver);
        for handle in handles {
            // Joined by hand, so that a run's panic goes on with its own message (the scope
            // would replace it by its own).
            if let Err(panic) = handle.join() {
                std::panic::resume_unwind(panic);
            }
        }
        status
    })
}

/// Closes the queue when the worker holding it unwinds from a panic.
struct CloseOnPanic<'q>(&'q Queue);

impl Drop for CloseOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.close();
        }
    }
}

/// How far a sweep has got, handed to the [`Sweep::on_progress`] callback.
///
/// ```
/// use dpd::ensemble::Sweep;
/// let mut last = None;
/// Sweep::new([2.0], 4).on_progress(|p| last = Some(p)).run(|x: &f64, _| Ok(*x))?;
/// let last = last.expect("reported");
/// assert_eq!((last.finished, last.failed, last.resumed, last.total), (4, 0, 0, 4));
/// assert_eq!(last.remaining(), 0);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct Progress {
    /// Jobs finished, the resumed ones included.
    pub finished: usize,
    /// Jobs whose run failed in this sweep.
    pub failed: usize,
    /// Jobs found finished in the results file when the sweep started (part of `finished`).
    pub resumed: usize,
    /// All jobs of the sweep.
    pub total: usize,
    /// Wall time since [`Sweep::run`] was called.
    pub elapsed: Duration,
}

impl Progress {
    /// Jobs that are done, finished or failed: the position of a progress bar of length
    /// `total`.
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let mut done = 0;
    /// Sweep::new([0.0, 1.0], 1)
    ///     .on_progress(|p| done = p.done())
    ///     .run(|x: &f64, _| if *x > 0.0 { Ok(*x) } else { Err(dpd::Error::Missing("x")) })?;
    /// assert_eq!(done, 2);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn done(&self) -> usize {
        self.finished + self.failed
    }

    /// Jobs still to run (or running).
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let mut remaining = Vec::new();
    /// Sweep::new([1], 2).on_progress(|p| remaining.push(p.remaining())).run(|x: &i32, _| Ok(*x))?;
    /// assert_eq!(remaining, [2, 1, 0]);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn remaining(&self) -> usize {
        self.total - self.done()
    }

    /// Runs finished in this sweep, not read from the results file: with [`elapsed`](Self::elapsed)
    /// the rate at which this sweep runs jobs.
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let mut fresh = 0;
    /// Sweep::new([1], 2).on_progress(|p| fresh = p.fresh()).run(|x: &i32, _| Ok(*x))?;
    /// assert_eq!(fresh, 2);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn fresh(&self) -> usize {
        self.finished - self.resumed
    }
}

/// What a sweep did: the results of every finished job and the failures, each in job order.
///
/// ```
/// use dpd::ensemble::Sweep;
/// let results = Sweep::new([10, 20], 2).run(|x: &i32, seed| Ok(x + seed as i32))?;
/// assert!(results.is_complete());
/// assert_eq!(results.resumed, 0);
/// let second: Vec<i32> = results.for_point(1).map(|f| f.result).collect();
/// assert_eq!(second, [20, 21]);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug)]
#[non_exhaustive]
pub struct SweepResults<P, R> {
    /// The jobs that finished, now or in an earlier sweep on the same results file, in job
    /// order.
    pub finished: Vec<Finished<P, R>>,
    /// The jobs whose run failed, in job order. They are not in the results file, so that the
    /// sweep run again on it tries them again.
    pub failures: Vec<Failure<P>>,
    /// How many of the finished jobs were read from the results file instead of run.
    pub resumed: usize,
    /// Wall time of [`Sweep::run`], reading the results file included.
    pub wall_time: Duration,
    /// This process's rank in the MPI job that shared the sweep (feature `mpi`); 0 for a sweep
    /// in one process. Every rank gets the same results; the program writes them on rank 0
    /// ([`is_root`](Self::is_root)).
    pub rank: usize,
    /// The runs of this sweep (finished or failed, not the resumed ones) that each rank of the
    /// MPI job ran, indexed by rank; one entry, all the runs, for a sweep in one process.
    pub runs_per_rank: Vec<usize>,
}

impl<P, R> SweepResults<P, R> {
    /// Whether this process is rank 0 of the MPI job that shared the sweep, or the only
    /// process of a sweep without MPI: the one that should print and write files.
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let results = Sweep::new([1.0], 2).run(|x: &f64, _| Ok(*x))?;
    /// if results.is_root() {
    ///     println!("{} runs on {} ranks", results.finished.len(), results.runs_per_rank.len());
    /// }
    /// assert_eq!(results.runs_per_rank, [2]);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn is_root(&self) -> bool {
        self.rank == 0
    }

    /// Whether every job finished (no failures).
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let results = Sweep::new([1.0], 1).run(|_: &f64, _| Err::<f64, _>(dpd::Error::Missing("data")))?;
    /// assert!(!results.is_complete());
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn is_complete(&self) -> bool {
        self.failures.is_empty()
    }

    /// The finished jobs of the point at `index` (in the order the points were given), seeds in
    /// order.
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let results = Sweep::new([1.0, 2.0], 3).run(|x: &f64, seed| Ok(x * seed as f64))?;
    /// let mean = results.for_point(1).map(|f| f.result).sum::<f64>() / 3.0;
    /// assert_eq!(mean, 2.0);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn for_point(&self, index: usize) -> impl Iterator<Item = &Finished<P, R>> {
        self.finished.iter().filter(move |f| f.point_index == index)
    }

    /// The finished jobs, or the error of the first failure (in job order) if some failed.
    ///
    /// ```
    /// use dpd::ensemble::Sweep;
    /// let finished = Sweep::new([4.0], 2).run(|x: &f64, _| Ok(x.sqrt()))?.into_finished()?;
    /// assert_eq!(finished[1].result, 2.0);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// The first failure's error.
    pub fn into_finished(self) -> Result<Vec<Finished<P, R>>, Error> {
        match self.failures.into_iter().next() {
            Some(failure) => Err(failure.error),
            None => Ok(self.finished),
        }
    }
}

/// The result of one finished job.
///
/// ```
/// use dpd::ensemble::Sweep;
/// let results = Sweep::new(["a", "b"], 1).run(|p: &&str, _| Ok(p.len()))?;
/// let last = &results.finished[1];
/// assert_eq!((last.point_index, last.point, last.seed, last.result, last.resumed), (1, "b", 0, 1, false));
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Finished<P, R> {
    /// The index of the point in the sweep's list of points.
    pub point_index: usize,
    /// The state point.
    pub point: P,
    /// The seed.
    pub seed: u64,
    /// What the run returned, as read back from its line of the results file (the same bits).
    pub result: R,
    /// Whether the result was read from the results file, from an earlier sweep.
    pub resumed: bool,
}

/// A job whose run returned an error.
///
/// ```
/// use dpd::Error;
/// use dpd::ensemble::Sweep;
/// let results = Sweep::new([1], 2).run(|_: &i32, seed| {
///     if seed == 1 { Err(Error::Missing("luck")) } else { Ok(seed) }
/// })?;
/// let failure = &results.failures[0];
/// assert_eq!((failure.point_index, failure.seed), (0, 1));
/// assert_eq!(failure.error, Error::Missing("luck"));
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Failure<P> {
    /// The index of the point in the sweep's list of points.
    pub point_index: usize,
    /// The state point.
    pub point: P,
    /// The seed.
    pub seed: u64,
    /// The run's error.
    pub error: Error,
}
