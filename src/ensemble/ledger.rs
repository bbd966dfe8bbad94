//! The bookkeeping of a sweep, apart from where its runs happen: the jobs ([`Jobs`]), the
//! queue of those still to run ([`Queue`]), one run as a function from a job to the JSON of
//! its result ([`run_job`]), and the record of what is done with its results file
//! ([`Ledger`]). A driver takes jobs from the queue, has them run anywhere (threads of this
//! process, the ranks of an MPI job) and hands each outcome to the ledger on one thread.

use std::collections::HashMap;
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::{Failure, Finished, Progress, SweepResults};
use crate::error::{Error, SweepError};

/// One job: which point (an index into the sweep's points) with which seed, and its place in
/// job order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Job {
    /// The job's index in job order.
    pub(crate) id: usize,
    /// The index of its point.
    pub(crate) point: usize,
    /// Its seed.
    pub(crate) seed: u64,
}

/// The jobs of a sweep: every point with every seed, each point known by its canonical JSON.
pub(crate) struct Jobs {
    /// The canonical JSON of each point.
    keys: Vec<String>,
    seeds: Vec<u64>,
    point_of_key: HashMap<String, usize>,
    seed_index: HashMap<u64, usize>,
}

/// `value` as JSON in the one form that its parsed text has too, so that a point read from a
/// results file is recognised by its text alone: serialised to a `serde_json::Value` first
/// (which gives numbers one type), then written compactly with the keys of every object in
/// sorted order, whatever order serde_json's map keeps (its `preserve_order` feature, which
/// another crate may switch on, keeps the order of insertion).
fn canonical_json<T: Serialize + ?Sized>(value: &T) -> Result<String, serde_json::Error> {
    let value = serde_json::to_value(value)?;
    let mut text = String::new();
    write_sorted(&value, &mut text)?;
    Ok(text)
}

/// Appends `value` to `text` as compact JSON, object keys sorted.
fn write_sorted(value: &serde_json::Value, text: &mut String) -> Result<(), serde_json::Error> {
    use serde_json::Value;
    match value {
        Value::Array(items) => {
            text.push('[');
            for (k, item) in items.iter().enumerate() {
                if k > 0 {
                    text.push(',');
                }
                write_sorted(item, text)?;
            }
            text.push(']');
        }
        Value::Object(map) => {
            let mut entries: Vec<_> = map.iter().collect();
            entries.sort_unstable_by(|a, b| a.0.cmp(b.0));
            text.push('{');
            for (k, (key, item)) in entries.into_iter().enumerate() {
                if k > 0 {
                    text.push(',');
                }
                text.push_str(&serde_json::to_string(key)?);
                text.push(':');
                write_sorted(item, text)?;
            }
            text.push('}');
        }
        // Null, booleans, numbers (shortest round-trip form) and strings (escaped).
        leaf => text.push_str(&serde_json::to_string(leaf)?),
    }
    Ok(())
}

impl Jobs {
    /// The jobs of `points` with `seeds`: refuses a point or a seed given twice, whose results
    /// could not be told apart in the file.
    pub(crate) fn new<P: Serialize>(points: &[P], seeds: Vec<u64>) -> Result<Self, Error> {
        let mut keys = Vec::with_capacity(points.len());
        let mut point_of_key = HashMap::with_capacity(points.len());
        for (index, point) in points.iter().enumerate() {
            let key = canonical_json(point).map_err(|e| {
                Error::Sweep(SweepError::PointNotJson {
                    index,
                    reason: e.to_string(),
                })
            })?;
            if let Some(first) = point_of_key.insert(key.clone(), index) {
                return Err(Error::Sweep(SweepError::SamePoints {
                    first,
                    second: index,
                    point: key,
                }));
            }
            keys.push(key);
        }
        let mut seed_index = HashMap::with_capacity(seeds.len());
        for (index, &seed) in seeds.iter().enumerate() {
            if seed_index.insert(seed, index).is_some() {
                return Err(Error::Sweep(SweepError::SeedTwice { seed }));
            }
        }
        Ok(Self {
            keys,
            seeds,
            point_of_key,
            seed_index,
        })
    }

    /// The number of jobs.
    pub(crate) fn len(&self) -> usize {
        self.keys.len() * self.seeds.len()
    }

    /// The job at `id` in job order.
    pub(crate) fn job(&self, id: usize) -> Job {
        Job {
            id,
            point: id / self.seeds.len(),
            seed: self.seeds[id % self.seeds.len()],
        }
    }

    /// A checksum of the jobs (the points' canonical JSON and the seeds, in order): the ranks of
    /// an MPI job compare theirs before they share the work by job ids.
    #[cfg(feature = "mpi")]
    pub(crate) fn checksum(&self) -> u64 {
        let mut hasher = crc32fast::Hasher::new();
        hasher.update(&(self.keys.len() as u64).to_le_bytes());
        hasher.update(&(self.seeds.len() as u64).to_le_bytes());
        for key in &self.keys {
            hasher.update(&(key.len() as u64).to_le_bytes());
            hasher.update(key.as_bytes());
        }
        for seed in &self.seeds {
            hasher.update(&seed.to_le_bytes());
        }
        u64::from(hasher.finalize())
    }

    /// The job of the point whose canonical JSON is `key` with `seed`, if the sweep has it.
    fn find(&self, key: &str, seed: u64) -> Option<usize> {
        let point = self.point_of_key.get(key)?;
        let seed = self.seed_index.get(&seed)?;
        Some(point * self.seeds.len() + seed)
    }
}

/// The jobs still to run, handed out one at a time to whoever asks first (shared by the
/// workers; no static split, since runs differ widely in cost).
pub(crate) struct Queue {
    jobs: Vec<Job>,
    next: AtomicUsize,
    closed: AtomicBool,
}

impl Queue {
    /// A queue of `jobs`, handed out in this order.
    pub(crate) fn new(jobs: Vec<Job>) -> Self {
        Self {
            jobs,
            next: AtomicUsize::new(0),
            closed: AtomicBool::new(false),
        }
    }

    /// The number of jobs in the queue, handed out or not.
    pub(crate) fn len(&self) -> usize {
        self.jobs.len()
    }

    /// The next job, or `None` when all are handed out or the queue is closed.
    pub(crate) fn next(&self) -> Option<Job> {
        // Relaxed: the jobs are written before the workers start, and the counter only has to
        // give each job to one taker.
        if self.closed.load(Ordering::Relaxed) {
            return None;
        }
        self.jobs
            .get(self.next.fetch_add(1, Ordering::Relaxed))
            .copied()
    }

    /// Hands out no more jobs.
    pub(crate) fn close(&self) {
        self.closed.store(true, Ordering::Relaxed);
    }
}

/// Runs `run` on one job and writes its result as JSON: the form in which a result travels to
/// the ledger from wherever it was run.
pub(crate) fn run_job<P, R, F>(run: &F, point: &P, seed: u64) -> Result<String, Error>
where
    R: Serialize,
    F: Fn(&P, u64) -> Result<R, Error>,
{
    let result = run(point, seed)?;
    serde_json::to_string(&result).map_err(result_not_json)
}

/// A run's result that cannot be written as JSON.
fn result_not_json(error: serde_json::Error) -> Error {
    Error::Sweep(SweepError::ResultNotJson {
        reason: error.to_string(),
    })
}

/// A line of the results file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Line<R> {
    point: serde_json::Value,
    seed: u64,
    result: R,
}

/// serde_json's message without its position: serde_json counts lines within the text it
/// was given, always 1 here, which would read as a contradiction of the file's line number.
fn json_message(error: &serde_json::Error) -> String {
    let message = error.to_string();
    match message.rsplit_once(" at line ") {
        Some((head, _)) => head.to_owned(),
        None => message,
    }
}

/// The line of the results file for the point with canonical JSON `key`, `seed` and a result
/// written as JSON, with its line break.
fn compose_line(key: &str, seed: u64, result: &str) -> String {
    format!("{{\"point\":{key},\"seed\":{seed},\"result\":{result}}}\n")
}

/// What is known of one job.
enum Slot<R> {
    /// Not finished yet.
    Pending,
    /// Finished, with its result, now or (`resumed`) in an earlier sweep.
    Finished { result: R, resumed: bool },
    /// Its run failed in this sweep.
    Failed(Error),
}

/// The record of a sweep: what is done, the results, and the results file they are appended
/// to. Lives on one thread; the runs may happen anywhere.
pub(crate) struct Ledger<R> {
    jobs: Jobs,
    slots: Vec<Slot<R>>,
    file: Option<(PathBuf, File)>,
    finished: usize,
    failed: usize,
    resumed: usize,
    started: Instant,
}

impl<R: DeserializeOwned> Ledger<R> {
    /// The ledger of `jobs`, with the finished jobs read from the results file at `path`
    /// (created when missing; locked for as long as the ledger lives). `started` is when the
    /// sweep started, for its progress.
    pub(crate) fn open(jobs: Jobs, path: Option<PathBuf>, started: Instant) -> Result<Self, Error> {
        let mut ledger = Self {
            slots: (0..jobs.len()).map(|_| Slot::Pending).collect(),
            jobs,
            file: None,
            finished: 0,
            failed: 0,
            resumed: 0,
            started,
        };
        if let Some(path) = path {
            let file = ledger.read_file(&path)?;
            ledger.file = Some((path, file));
        }
        Ok(ledger)
    }

    /// Opens, locks and reads the results file, marks the jobs it holds as finished and cuts
    /// an incomplete last line; returns the file, ready to append to.
    fn read_file(&mut self, path: &Path) -> Result<File, Error> {
        let io = |e: std::io::Error| Error::io(path, e);
        let existed = path.exists();
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(io)?;
        // A pipe or device would block the reading or never end it.
        if !file.metadata().map_err(io)?.is_file() {
            return Err(Error::Sweep(SweepError::NotARegularFile {
                path: path.to_path_buf(),
            }));
        }
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                return Err(Error::Sweep(SweepError::FileInUse {
                    path: path.to_path_buf(),
                }));
            }
            Err(TryLockError::Error(e)) => return Err(io(e)),
        }
        if !existed {
            // A new file's name is durable once its directory is; only Unix can sync one.
            #[cfg(unix)]
            {
                let directory = match path.parent() {
                    Some(parent) if !parent.as_os_str().is_empty() => parent,
                    _ => Path::new("."),
                };
                File::open(directory)
                    .and_then(|d| d.sync_all())
                    .map_err(io)?;
            }
            return Ok(file);
        }
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io)?;
        let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |k| k + 1);
        let mut number = 0;
        for line in bytes[..complete].split_inclusive(|&b| b == b'\n') {
            number += 1;
            self.read_line(path, number, line)?;
        }
        let tail = &bytes[complete..];
        if !tail.is_empty() {
            // The fragment of a line being written when the process was killed: kept only if
            // it is a whole result of a job not yet finished (killed before the line break).
            let whole = std::str::from_utf8(tail).ok().and_then(|text| {
                let line = serde_json::from_str::<Line<R>>(text).ok()?;
                let key = canonical_json(&line.point).ok()?;
                let job = self.jobs.find(&key, line.seed)?;
                matches!(self.slots[job], Slot::Pending).then_some((job, line.result))
            });
            match whole {
                Some((job, result)) => {
                    file.write_all(b"\n").map_err(io)?;
                    self.resume(job, result);
                }
                None => file.set_len(complete as u64).map_err(io)?,
            }
            file.sync_data().map_err(io)?;
        }
        Ok(file)
    }

    /// Reads line `number` (with its line break) of the results file at `path`.
    fn read_line(&mut self, path: &Path, number: usize, line: &[u8]) -> Result<(), Error> {
        let malformed = |reason: String| Error::ResultsFile {
            path: path.to_path_buf(),
            line: number,
            reason,
        };
        let text = std::str::from_utf8(line).map_err(|e| malformed(format!("not UTF-8: {e}")))?;
        if text.trim().is_empty() {
            return Ok(());
        }
        let line = serde_json::from_str::<Line<R>>(text).map_err(|e| {
            malformed(format!(
                "not a result of this sweep (a JSON object of point, seed and result): {} \
                 (column {})",
                json_message(&e),
                e.column()
            ))
        })?;
        let key = canonical_json(&line.point).map_err(|e| malformed(json_message(&e)))?;
        let job = self
            .jobs
            .find(&key, line.seed)
            .ok_or_else(|| Error::ResultNotInSweep {
                path: path.to_path_buf(),
                line: number,
                point: key.clone(),
                seed: line.seed,
            })?;
        if !matches!(self.slots[job], Slot::Pending) {
            return Err(malformed(format!(
                "point {key} with seed {} is recorded twice",
                line.seed
            )));
        }
        self.resume(job, line.result);
        Ok(())
    }

    /// Marks `job` as finished in an earlier sweep.
    fn resume(&mut self, job: usize, result: R) {
        self.slots[job] = Slot::Finished {
            result,
            resumed: true,
        };
        self.finished += 1;
        self.resumed += 1;
    }

    /// The jobs to run, in job order.
    pub(crate) fn pending(&self) -> Vec<Job> {
        (0..self.jobs.len())
            .filter(|&id| matches!(self.slots[id], Slot::Pending))
            .map(|id| self.jobs.job(id))
            .collect()
    }

    /// Records the outcome of job `id`'s run: the JSON of its result, or its error. A result is
    /// appended to the results file and synced before this returns, and read back from the
    /// line that was written, exactly as a resumed sweep reads it (a result that does not read
    /// back is recorded as the run's failure). Each job is recorded once.
    ///
    /// # Errors
    /// [`Error::Io`] when the results file cannot be written; the job stays unfinished.
    pub(crate) fn record(
        &mut self,
        id: usize,
        outcome: Result<String, Error>,
    ) -> Result<(), Error> {
        debug_assert!(
            matches!(self.slots[id], Slot::Pending),
            "job {id} recorded twice"
        );
        let job = self.jobs.job(id);
        let key = &self.jobs.keys[job.point];
        let outcome = outcome.and_then(|result| {
            let line = compose_line(key, job.seed, &result);
            match serde_json::from_str::<Line<R>>(&line) {
                Ok(read) => Ok((line, read.result)),
                Err(e) => Err(Error::Sweep(SweepError::ResultDoesNotReadBack {
                    point: key.clone(),
                    seed: job.seed,
                    reason: json_message(&e),
                })),
            }
        });
        match outcome {
            Ok((line, result)) => {
                if let Some((path, file)) = &mut self.file {
                    let io = |e: std::io::Error| Error::io(path, e);
                    // One write of the whole line, then to the disk, so that a kill leaves at
                    // most a fragment of this line, which the next sweep cuts off.
                    file.write_all(line.as_bytes()).map_err(io)?;
                    file.sync_data().map_err(io)?;
                }
                self.slots[id] = Slot::Finished {
                    result,
                    resumed: false,
                };
                self.finished += 1;
            }
            Err(error) => {
                self.slots[id] = Slot::Failed(error);
                self.failed += 1;
            }
        }
        Ok(())
    }
}

/// What a ledger knows of one job, in the form that travels between the ranks of an MPI job.
#[cfg(feature = "mpi")]
#[derive(Debug)]
pub(crate) enum Record {
    /// Not finished.
    Pending,
    /// Finished, with the JSON of its result.
    Finished {
        /// The result as JSON.
        result: String,
        /// Whether it was read from the results file.
        resumed: bool,
    },
    /// Its run failed.
    Failed(Error),
}

#[cfg(feature = "mpi")]
impl<R: Serialize> Ledger<R> {
    /// Every job's record, in job order. A result is written as JSON again, which reads back to
    /// the same value (shortest round-trip floats, `float_roundtrip`).
    pub(crate) fn records(&self) -> Result<Vec<Record>, Error> {
        self.slots
            .iter()
            .map(|slot| {
                Ok(match slot {
                    Slot::Pending => Record::Pending,
                    Slot::Finished { result, resumed } => Record::Finished {
                        result: serde_json::to_string(result).map_err(result_not_json)?,
                        resumed: *resumed,
                    },
                    Slot::Failed(error) => Record::Failed(error.clone()),
                })
            })
            .collect()
    }
}

#[cfg(feature = "mpi")]
impl<R: DeserializeOwned> Ledger<R> {
    /// Takes over `record` of job `id` from another ledger (rank 0's), as that ledger has it: a
    /// fresh result through [`record`](Self::record), a resumed one as read from a file.
    pub(crate) fn adopt(&mut self, id: usize, record: Record) -> Result<(), Error> {
        match record {
            Record::Pending => Ok(()),
            Record::Finished {
                result,
                resumed: false,
            } => self.record(id, Ok(result)),
            Record::Finished {
                result,
                resumed: true,
            } => {
                let result = serde_json::from_str(&result).map_err(|e| {
                    Error::Sweep(SweepError::MalformedMessage {
                        reason: Some(format!(
                            "a result from rank 0 does not read back: {}",
                            json_message(&e)
                        )),
                    })
                })?;
                self.resume(id, result);
                Ok(())
            }
            Record::Failed(error) => self.record(id, Err(error)),
        }
    }
}

impl<R> Ledger<R> {
    /// How far the sweep has got.
    pub(crate) fn progress(&self) -> Progress {
        Progress {
            finished: self.finished,
            failed: self.failed,
            resumed: self.resumed,
            total: self.jobs.len(),
            elapsed: self.started.elapsed(),
        }
    }

    /// The results in job order, the points cloned from `points` (the list the jobs were made
    /// of).
    pub(crate) fn into_results<P: Clone>(self, points: &[P]) -> SweepResults<P, R> {
        let mut results = SweepResults {
            finished: Vec::new(),
            failures: Vec::new(),
            resumed: self.resumed,
            wall_time: self.started.elapsed(),
            rank: 0,
            runs_per_rank: vec![self.finished - self.resumed + self.failed],
        };
        for (id, slot) in self.slots.into_iter().enumerate() {
            let Job { point, seed, .. } = self.jobs.job(id);
            let point_index = point;
            let point = points[point_index].clone();
            match slot {
                Slot::Finished { result, resumed } => results.finished.push(Finished {
                    point_index,
                    point,
                    seed,
                    result,
                    resumed,
                }),
                Slot::Failed(error) => results.failures.push(Failure {
                    point_index,
                    point,
                    seed,
                    error,
                }),
                // Every job is run once the queue is empty, unless the sweep stopped on an
                // error or a panic, and then there are no results to hand back.
                Slot::Pending => unreachable!("job {id} was neither finished nor failed"),
            }
        }
        results
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_json_is_that_of_the_parsed_text() {
        #[derive(Serialize)]
        struct Point {
            z: f64,
            a: f64,
            n: u32,
        }
        for point in [
            Point {
                z: 0.1,
                a: -0.0,
                n: 3,
            },
            Point {
                z: 1e-300,
                a: 2.0,
                n: 0,
            },
            Point {
                z: f64::MAX,
                a: 1.0 / 3.0,
                n: u32::MAX,
            },
        ] {
            let key = canonical_json(&point).expect("json");
            let parsed: serde_json::Value = serde_json::from_str(&key).expect("parse");
            assert_eq!(canonical_json(&parsed).expect("json"), key);
        }
        // Keys sorted at every level, whatever the order of the fields.
        let nested = serde_json::json!({ "b": [{ "y": 1, "x": "\"" }], "a": null });
        assert_eq!(
            canonical_json(&nested).unwrap(),
            r#"{"a":null,"b":[{"x":"\"","y":1}]}"#
        );
        // -0.0 and 0.0 are different points.
        assert_ne!(
            canonical_json(&-0.0).unwrap(),
            canonical_json(&0.0).unwrap()
        );
    }

    #[test]
    fn jobs_in_job_order() {
        let jobs = Jobs::new(&["a", "b"], vec![5, 3, 9]).expect("jobs");
        assert_eq!(jobs.len(), 6);
        assert_eq!(
            jobs.job(4),
            Job {
                id: 4,
                point: 1,
                seed: 3
            }
        );
        assert_eq!(jobs.find("\"b\"", 3), Some(4));
        assert_eq!(jobs.find("\"b\"", 4), None);
        assert_eq!(jobs.find("\"c\"", 3), None);
        assert!(Jobs::new(&["a", "a"], vec![1]).is_err());
        assert!(Jobs::new(&["a"], vec![1, 1]).is_err());
    }

    #[test]
    fn queue_hands_each_job_out_once_until_closed() {
        let jobs = Jobs::new(&[1, 2, 3], vec![0]).expect("jobs");
        let queue = Queue::new((0..3).map(|id| jobs.job(id)).collect());
        assert_eq!(queue.next().map(|j| j.id), Some(0));
        assert_eq!(queue.next().map(|j| j.id), Some(1));
        queue.close();
        assert_eq!(queue.next(), None);
    }
}
