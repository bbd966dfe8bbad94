//! Ensemble sweeps (`dpd::ensemble`): results in job order and the same bits at any worker
//! count; resuming from a partial results file (with a line cut off by a kill) without
//! rerunning finished jobs and with the same results as an uninterrupted sweep; failed runs
//! reported, left out of the file and retried on resume; and results files that are not the
//! sweep's refused with typed errors, untouched.

use crate::common;

use std::cell::RefCell;
use std::fs;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use dpd::ensemble::{Finished, Progress, Sweep, SweepResults};
use dpd::error::SweepError;
use dpd::prelude::*;
use serde::{Deserialize, Serialize};

/// A state point: density and repulsion of a small 2D fluid, and how many steps to run (so
/// that runs differ in cost and finish out of job order on several workers).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Point {
    density: f64,
    a: f64,
    steps: u64,
}

/// What a run gives: the state's hash and its kinetic temperature.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Outcome {
    hash: u64,
    temperature: f64,
}

fn points() -> Vec<Point> {
    vec![
        Point {
            density: 3.0,
            a: 25.0,
            steps: 40,
        },
        Point {
            density: 2.0,
            a: 0.1 + 0.2,
            steps: 5,
        },
        Point {
            density: 4.0,
            a: 1.0 / 3.0,
            steps: 15,
        },
    ]
}

/// A real run: a 2D fluid of a few hundred particles at `point`, its positions and noise from
/// `seed`, on one thread.
fn simulate(point: &Point, seed: u64) -> Result<Outcome, Error> {
    let b = PeriodicBox::<D2>::cubic(8.0)?;
    let mut sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, point.density, 1.0, seed)?)
        .pair_force(SoftRepulsion::new(point.a, 1.0)?)
        .thermostat(common::groot_warren_thermostat(0.5))
        .integrator(VelocityVerlet::groot_warren(0.65)?)
        .time_step(0.02)
        .seed(seed)
        .threads(1)
        .build()?;
    sim.run(point.steps)?;
    Ok(Outcome {
        hash: sim.state_hash(),
        temperature: sim.kinetic_temperature(),
    })
}

/// The results as bits: the points, seeds, hashes and temperature bit patterns, in order.
fn bits(results: &[Finished<Point, Outcome>]) -> Vec<(usize, u64, u64, u64)> {
    results
        .iter()
        .map(|f| {
            (
                f.point_index,
                f.seed,
                f.result.hash,
                f.result.temperature.to_bits(),
            )
        })
        .collect()
}

/// The lines of a results file, sorted (they are written in the order the runs finish).
fn sorted_lines(path: &Path) -> Vec<String> {
    let mut lines: Vec<String> = fs::read_to_string(path)
        .expect("results file")
        .lines()
        .map(str::to_owned)
        .collect();
    lines.sort();
    lines
}

/// The sweep of `points()` with seeds 0..3 on `workers` workers, counting its runs.
fn sweep(
    workers: usize,
    file: Option<&Path>,
    calls: &AtomicUsize,
) -> Result<SweepResults<Point, Outcome>, Error> {
    let sweep = Sweep::new(points(), 3).workers(workers);
    let sweep = match file {
        Some(file) => sweep.results_file(file),
        None => sweep,
    };
    sweep.run(|point: &Point, seed| {
        calls.fetch_add(1, Ordering::Relaxed);
        simulate(point, seed)
    })
}

#[test]
fn results_in_job_order_and_the_same_at_any_worker_count() {
    // What the run function gives when called in job order on this thread.
    let mut direct = Vec::new();
    for (index, point) in points().iter().enumerate() {
        for seed in 0..3 {
            let r = simulate(point, seed).expect("run");
            direct.push((index, seed, r.hash, r.temperature.to_bits()));
        }
    }
    for workers in [1, 2, 4] {
        let calls = AtomicUsize::new(0);
        let results = sweep(workers, None, &calls).expect("sweep");
        assert!(results.is_complete());
        assert_eq!(results.resumed, 0);
        assert_eq!(calls.load(Ordering::Relaxed), 9);
        assert_eq!(bits(&results.finished), direct, "{workers} workers");
        for f in &results.finished {
            assert_eq!(f.point, points()[f.point_index]);
            assert!(!f.resumed);
        }
    }
}

#[test]
fn results_file_holds_one_complete_line_per_run() {
    let directory = tempfile::tempdir().expect("directory");
    let file = directory.path().join("sweep.jsonl");
    // Each run's line is on disk, whole, when its progress is reported.
    let mut reports = 0;
    let results = Sweep::new(points(), 3)
        .workers(2)
        .results_file(&file)
        .on_progress(|p| {
            let text = fs::read_to_string(&file).expect("file");
            assert_eq!(text.lines().count(), p.finished);
            assert!(text.is_empty() || text.ends_with('\n'));
            reports += 1;
        })
        .run(simulate)
        .expect("sweep");
    assert_eq!(reports, 10);
    let text = fs::read_to_string(&file).expect("file");
    assert!(text.ends_with('\n'));
    assert_eq!(text.lines().count(), 9);
    for line in text.lines() {
        let value: serde_json::Value = serde_json::from_str(line).expect("JSON");
        let object = value.as_object().expect("object");
        assert_eq!(object.len(), 3, "{line}");
        let point: Point = serde_json::from_value(object["point"].clone()).expect("point");
        let seed = object["seed"].as_u64().expect("seed");
        let result: Outcome = serde_json::from_value(object["result"].clone()).expect("result");
        let index = points()
            .iter()
            .position(|p| *p == point)
            .expect("a point of the sweep");
        let finished = &results.finished[3 * index + seed as usize];
        assert_eq!(finished.result.hash, result.hash);
        assert_eq!(
            finished.result.temperature.to_bits(),
            result.temperature.to_bits()
        );
    }
}

#[test]
fn resume_skips_finished_runs_and_gives_the_same_bits() {
    let directory = tempfile::tempdir().expect("directory");
    let full = directory.path().join("full.jsonl");
    let calls = AtomicUsize::new(0);
    let reference = sweep(3, Some(&full), &calls).expect("uninterrupted sweep");
    let text = fs::read_to_string(&full).expect("file");
    let lines: Vec<&str> = text.lines().collect();

    // Killed after 4 runs, in the middle of writing the fifth line.
    let partial = directory.path().join("partial.jsonl");
    let cut = &lines[4][..lines[4].len() / 2];
    let head = lines[..4]
        .iter()
        .map(|l| format!("{l}\n"))
        .collect::<String>();
    fs::write(&partial, format!("{head}{cut}")).expect("write");
    let calls = AtomicUsize::new(0);
    let mut progress = Vec::new();
    let resumed = Sweep::new(points(), 3)
        .workers(2)
        .results_file(&partial)
        .on_progress(|p: Progress| progress.push(p))
        .run(|point: &Point, seed| {
            calls.fetch_add(1, Ordering::Relaxed);
            simulate(point, seed)
        })
        .expect("resumed sweep");
    assert_eq!(calls.load(Ordering::Relaxed), 5, "only the unfinished runs");
    assert_eq!(resumed.resumed, 4);
    assert_eq!(resumed.finished.iter().filter(|f| f.resumed).count(), 4);
    assert_eq!(bits(&resumed.finished), bits(&reference.finished));
    // The finished lines are kept as they were, the fragment replaced by its whole line.
    let after = fs::read_to_string(&partial).expect("file");
    assert!(after.starts_with(&head));
    assert_eq!(sorted_lines(&partial), sorted_lines(&full));
    // Progress starts at the resumed runs and counts every run to the end.
    let done: Vec<usize> = progress.iter().map(Progress::done).collect();
    assert_eq!(done, [4, 5, 6, 7, 8, 9]);
    assert!(
        progress
            .iter()
            .all(|p| p.resumed == 4 && p.total == 9 && p.failed == 0)
    );
    assert_eq!(progress.last().map(Progress::fresh), Some(5));

    // A third sweep on the finished file runs nothing and changes nothing.
    let calls = AtomicUsize::new(0);
    let again = sweep(4, Some(&partial), &calls).expect("finished sweep");
    assert_eq!(calls.load(Ordering::Relaxed), 0);
    assert_eq!(again.resumed, 9);
    assert_eq!(bits(&again.finished), bits(&reference.finished));
    assert_eq!(fs::read_to_string(&partial).expect("file"), after);
}

#[test]
fn a_last_line_missing_only_its_line_break_is_kept() {
    let directory = tempfile::tempdir().expect("directory");
    let full = directory.path().join("full.jsonl");
    let reference = sweep(1, Some(&full), &AtomicUsize::new(0)).expect("sweep");
    let text = fs::read_to_string(&full).expect("file");
    let partial = directory.path().join("partial.jsonl");
    let lines: Vec<&str> = text.lines().collect();
    fs::write(&partial, lines[..3].join("\n")).expect("write");
    let calls = AtomicUsize::new(0);
    let resumed = sweep(2, Some(&partial), &calls).expect("resumed sweep");
    assert_eq!(calls.load(Ordering::Relaxed), 6);
    assert_eq!(resumed.resumed, 3);
    assert_eq!(bits(&resumed.finished), bits(&reference.finished));
    assert_eq!(sorted_lines(&partial), sorted_lines(&full));
}

#[test]
fn points_may_be_reordered_and_added_on_resume() {
    let directory = tempfile::tempdir().expect("directory");
    let file = directory.path().join("sweep.jsonl");
    let first = points()[..2].to_vec();
    Sweep::new(first, 2)
        .results_file(&file)
        .run(simulate)
        .expect("first sweep");
    let mut more = points();
    more.reverse();
    let calls = AtomicUsize::new(0);
    let results = Sweep::new(more.clone(), 2)
        .results_file(&file)
        .run(|point: &Point, seed| {
            calls.fetch_add(1, Ordering::Relaxed);
            simulate(point, seed)
        })
        .expect("second sweep");
    assert_eq!(
        calls.load(Ordering::Relaxed),
        2,
        "the new point's two seeds"
    );
    assert_eq!(results.resumed, 4);
    let points: Vec<&Point> = results.finished.iter().map(|f| &f.point).collect();
    assert_eq!(
        points,
        [&more[0], &more[0], &more[1], &more[1], &more[2], &more[2]]
    );
    for f in &results.finished {
        assert_eq!(f.result, simulate(&f.point, f.seed).expect("run"));
    }
}

#[test]
fn a_failed_run_is_reported_not_written_and_retried_on_resume() {
    let directory = tempfile::tempdir().expect("directory");
    let file = directory.path().join("sweep.jsonl");
    let unlucky = |point: &Point, seed: u64| point.steps == 15 && seed == 1;
    let calls = AtomicUsize::new(0);
    let results = Sweep::new(points(), 3)
        .workers(2)
        .results_file(&file)
        .run(|point: &Point, seed| {
            calls.fetch_add(1, Ordering::Relaxed);
            if unlucky(point, seed) {
                return Err(Error::Unstable {
                    step: 3,
                    id: 7,
                    what: "diverged",
                });
            }
            simulate(point, seed)
        })
        .expect("sweep");
    assert_eq!(calls.load(Ordering::Relaxed), 9, "the others still ran");
    assert!(!results.is_complete());
    assert_eq!(results.finished.len(), 8);
    assert_eq!(results.failures.len(), 1);
    let failure = &results.failures[0];
    assert_eq!((failure.point_index, failure.seed), (2, 1));
    assert_eq!(failure.point, points()[2]);
    assert_eq!(
        failure.error,
        Error::Unstable {
            step: 3,
            id: 7,
            what: "diverged"
        }
    );
    assert_eq!(fs::read_to_string(&file).expect("file").lines().count(), 8);
    assert!(results.into_finished().is_err());

    // The resumed sweep runs only the failed job.
    let calls = AtomicUsize::new(0);
    let resumed = sweep(2, Some(&file), &calls).expect("resumed sweep");
    assert_eq!(calls.load(Ordering::Relaxed), 1);
    assert!(resumed.is_complete());
    let reference = sweep(1, None, &AtomicUsize::new(0)).expect("reference");
    assert_eq!(bits(&resumed.finished), bits(&reference.finished));
}

#[test]
fn a_run_may_fail_with_its_own_error_type() {
    #[derive(Debug, PartialEq)]
    struct NoConvergence {
        iterations: u32,
    }
    impl std::fmt::Display for NoConvergence {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "no convergence after {} iterations", self.iterations)
        }
    }
    impl std::error::Error for NoConvergence {}
    let results = Sweep::new([1_u32, 2], 1)
        .run(|&x: &u32, _| {
            if x == 2 {
                return Err(Error::external(NoConvergence { iterations: 40 }));
            }
            Ok(x)
        })
        .expect("sweep");
    assert_eq!(results.finished.len(), 1);
    let Error::External(error) = &results.failures[0].error else {
        panic!("{:?}", results.failures[0].error);
    };
    assert_eq!(
        error.downcast_ref::<NoConvergence>(),
        Some(&NoConvergence { iterations: 40 })
    );
    assert_eq!(
        results.failures[0].error.to_string(),
        "no convergence after 40 iterations"
    );
}

#[test]
fn a_result_that_does_not_read_back_is_a_failure() {
    let directory = tempfile::tempdir().expect("directory");
    let file = directory.path().join("sweep.jsonl");
    // serde_json writes NaN as null, which does not read back as a float.
    let results = Sweep::new([1.0, -1.0], 1)
        .results_file(&file)
        .run(|x: &f64, _| Ok(x.sqrt()))
        .expect("sweep");
    assert_eq!(results.finished.len(), 1);
    assert_eq!(
        results.failures[0].error,
        Error::Sweep(SweepError::ResultDoesNotReadBack {
            point: "-1.0".into(),
            seed: 0,
            reason: "invalid type: null, expected f64".into()
        })
    );
    assert_eq!(
        fs::read_to_string(&file).expect("file"),
        "{\"point\":1.0,\"seed\":0,\"result\":1.0}\n"
    );
}

/// Runs the sweep on a results file holding `text` and returns its error, checking that
/// nothing ran and the file is unchanged.
fn refused(text: &str) -> Error {
    let directory = tempfile::tempdir().expect("directory");
    let file = directory.path().join("sweep.jsonl");
    fs::write(&file, text).expect("write");
    let calls = AtomicUsize::new(0);
    let error = sweep(2, Some(&file), &calls).expect_err(text);
    assert_eq!(calls.load(Ordering::Relaxed), 0, "{text}");
    assert_eq!(fs::read_to_string(&file).expect("file"), text);
    error
}

#[test]
fn results_files_of_other_sweeps_are_refused() {
    let good = |seed: u64| {
        let point = serde_json::to_string(&points()[1]).expect("json");
        let result =
            serde_json::to_string(&simulate(&points()[1], seed).expect("run")).expect("json");
        format!("{{\"point\":{point},\"seed\":{seed},\"result\":{result}}}\n")
    };
    let line_error = |error: Error| match error {
        Error::ResultsFile { line, .. } => line,
        other => panic!("expected Error::ResultsFile, got {other:?}"),
    };
    // Not JSON, an incomplete line in the middle, a result of another type, a field too many.
    let not_json = refused(&format!("{}not json\n", good(0)));
    assert!(
        not_json.to_string().ends_with(
            "sweep.jsonl, line 2: not a result of this sweep (a JSON object of point, seed and \
             result): expected ident (column 2)"
        ),
        "{not_json}"
    );
    assert_eq!(line_error(not_json), 2);
    let cut = good(0);
    assert_eq!(line_error(refused(&format!("{}{}", &cut[..20], "\n"))), 1);
    assert_eq!(
        line_error(refused(&format!(
            "{}{{\"point\":{},\"seed\":1,\"result\":3.5}}\n",
            good(0),
            serde_json::to_string(&points()[1]).expect("json")
        ))),
        2
    );
    let extra = good(2).replacen('{', "{\"extra\":1,", 1);
    assert_eq!(line_error(refused(&extra)), 1);
    // The same job twice, even with a fragment after it.
    assert_eq!(
        line_error(refused(&format!(
            "{}{}{}{{\"poi",
            good(0),
            good(1),
            good(0)
        ))),
        3
    );

    // A job this sweep does not have: another seed, another point (a float off by one ulp).
    match refused(&good(3)) {
        Error::ResultNotInSweep { line, seed, .. } => assert_eq!((line, seed), (1, 3)),
        other => panic!("expected Error::ResultNotInSweep, got {other:?}"),
    }
    let mut shifted = points()[1].clone();
    shifted.a = f64::from_bits(shifted.a.to_bits() + 1);
    let foreign = good(0).replacen(
        &serde_json::to_string(&points()[1]).expect("json"),
        &serde_json::to_string(&shifted).expect("json"),
        1,
    );
    assert_ne!(foreign, good(0));
    match refused(&format!("{}{foreign}", good(1))) {
        Error::ResultNotInSweep {
            line, point, seed, ..
        } => {
            assert_eq!((line, seed), (2, 0));
            // Named as the file has it, keys sorted.
            assert!(
                point.starts_with(&format!("{{\"a\":{:?},", shifted.a)),
                "{point}"
            );
        }
        other => panic!("expected Error::ResultNotInSweep, got {other:?}"),
    }
}

#[test]
fn blank_lines_are_skipped() {
    let directory = tempfile::tempdir().expect("directory");
    let file = directory.path().join("sweep.jsonl");
    Sweep::new([2_u32], 2)
        .results_file(&file)
        .run(|x: &u32, s| Ok(x + s as u32))
        .expect("sweep");
    let text = fs::read_to_string(&file)
        .expect("file")
        .replace('\n', "\n\n");
    fs::write(&file, &text).expect("write");
    let results = Sweep::new([2_u32], 2)
        .results_file(&file)
        .run(|_: &u32, _| -> Result<u32, Error> { panic!("every run is finished") })
        .expect("resumed");
    assert_eq!(results.resumed, 2);
    assert_eq!(
        results
            .finished
            .iter()
            .map(|f| f.result)
            .collect::<Vec<_>>(),
        [2, 3]
    );
}

#[test]
fn a_results_file_in_use_is_refused() {
    let directory = tempfile::tempdir().expect("directory");
    let path = directory.path().join("sweep.jsonl");
    let holder = fs::File::create(&path).expect("create");
    holder.try_lock().expect("lock");
    let error = Sweep::new([1], 1)
        .results_file(&path)
        .run(|x: &i32, _| Ok(*x))
        .expect_err("locked");
    assert_eq!(
        error,
        Error::Sweep(SweepError::FileInUse { path: path.clone() })
    );
    drop(holder);
    Sweep::new([1], 1)
        .results_file(&path)
        .run(|x: &i32, _| Ok(*x))
        .expect("unlocked");
}

#[test]
fn a_results_file_must_be_a_regular_file() {
    let directory = tempfile::tempdir().expect("directory");
    let run = |x: &i32, _| Ok(*x);
    let error = Sweep::new([1], 1)
        .results_file(directory.path())
        .run(run)
        .expect_err("directory");
    assert!(
        matches!(
            error,
            Error::Io { .. } | Error::Sweep(SweepError::NotARegularFile { .. })
        ),
        "{error:?}"
    );
    if Path::new("/dev/null").exists() {
        let error = Sweep::new([1], 1)
            .results_file("/dev/null")
            .run(run)
            .expect_err("device");
        assert_eq!(
            error,
            Error::Sweep(SweepError::NotARegularFile {
                path: "/dev/null".into()
            })
        );
    }
}

#[test]
fn a_panicking_run_stops_the_sweep_after_the_runs_in_flight() {
    // A handshake, not a race: job 0 (on one worker) waits until the worker running job 1 has
    // panicked, closed the queue and exited, which it learns when that thread's thread-local
    // sender is dropped at the thread's exit. Then job 0 finishes and the sweep starts
    // nothing more, however slowly the panic hook (a backtrace) runs.
    thread_local!(static ON_EXIT: RefCell<Option<mpsc::Sender<()>>> = const { RefCell::new(None) });
    let (exit_sender, exit) = mpsc::channel::<()>();
    let exit_sender = Mutex::new(Some(exit_sender));
    let exit = Mutex::new(exit);
    let directory = tempfile::tempdir().expect("directory");
    let file = directory.path().join("sweep.jsonl");
    let calls = AtomicUsize::new(0);
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        Sweep::new(0..100_u64, 1)
            .workers(2)
            .results_file(&file)
            .run(|x: &u64, _| {
                calls.fetch_add(1, Ordering::Relaxed);
                match *x {
                    0 => {
                        // The timeout only turns a broken handshake into a failure, not a hang.
                        let waited = exit
                            .lock()
                            .expect("receiver")
                            .recv_timeout(Duration::from_secs(120));
                        assert_eq!(waited, Err(RecvTimeoutError::Disconnected));
                    }
                    1 => {
                        let sender = exit_sender.lock().expect("sender").take();
                        ON_EXIT.with(|on_exit| *on_exit.borrow_mut() = sender);
                        panic!("run {x} panicked");
                    }
                    _ => {}
                }
                Ok(*x)
            })
    }));
    let payload = outcome.expect_err("the panic goes on");
    let message = payload.downcast_ref::<String>().expect("message");
    assert_eq!(message, "run 1 panicked");
    // The two runs in flight, and no other, ran; the one that finished is in the file.
    assert_eq!(calls.load(Ordering::Relaxed), 2);
    let written = fs::read_to_string(&file).expect("file");
    assert_eq!(written.lines().count(), 1, "{written}");
    assert!(written.starts_with(r#"{"point":0,"#), "{written}");
}

#[test]
fn duplicate_points_and_seeds_and_no_workers_are_refused() {
    let run = |x: &f64, _| Ok(*x);
    let refused = |error: SweepError| Some(Error::Sweep(error));
    let same = SweepError::SamePoints {
        first: 0,
        second: 2,
        point: "1.0".into(),
    };
    assert_eq!(Sweep::new([1.0, 2.0, 1.0], 1).run(run).err(), refused(same));
    assert_eq!(
        Sweep::with_seeds([1.0], [4, 4]).run(run).err(),
        refused(SweepError::SeedTwice { seed: 4 })
    );
    assert_eq!(
        Sweep::new([1.0], 1).workers(0).run(run).err(),
        refused(SweepError::NoWorkers)
    );
    let unwritable = std::collections::HashMap::from([(vec![1], 2)]);
    assert_eq!(
        Sweep::new([unwritable], 1).run(|_, _| Ok(0)).err(),
        refused(SweepError::PointNotJson {
            index: 0,
            reason: "key must be a string".into()
        })
    );
    // -0.0 and 0.0 are different points; an empty sweep is done at once.
    assert_eq!(
        Sweep::new([0.0, -0.0], 1)
            .run(run)
            .expect("sweep")
            .finished
            .len(),
        2
    );
    assert!(
        Sweep::new(Vec::<f64>::new(), 3)
            .run(run)
            .expect("sweep")
            .finished
            .is_empty()
    );
}
