//! Sweeps over the ranks of an MPI job (feature `mpi`; needs `mpirun` on the path): the same
//! results file records, bit for bit, and the same results on every rank, as the sweep in one
//! process, over 1, 2 and 4 ranks (oversubscribed where the machine has fewer cores); and an MPI
//! job killed mid-sweep (a rank killed by SIGKILL), then restarted, redoes only the runs that
//! were not written and ends with the records of the uninterrupted sweep.
//!
//! The MPI programs are this test binary itself: `mpirun` starts it with the environment
//! variable `DPD_MPI_TEST` set, and only the test `mpi_rank` then runs a sweep, set up by the
//! other variables below. Ranks given different sweeps refuse with a typed error on every rank.
#![cfg(feature = "mpi")]

#[path = "it/common/mod.rs"]
mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use dpd::ensemble::{Sweep, SweepResults};
use dpd::error::SweepError;
use dpd::observe::{ColloidPair, RadialDistribution};
use dpd::prelude::*;
use dpd::simulation::{every, observe_fn};
use serde::{Deserialize, Serialize};

/// Set in the MPI programs: the folder of the sweep's files.
const FOLDER: &str = "DPD_MPI_TEST";
/// Set: the path of a gate file; the runs of held points wait until it exists (so that a kill
/// falls mid-sweep, with exactly the other points' runs written).
const GATE: &str = "DPD_MPI_TEST_GATE";
/// Set: rank 1 is given one seed fewer than the others.
const SKEW: &str = "DPD_MPI_TEST_SKEW";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Point {
    density: f64,
    a: f64,
    steps: u64,
    /// The run fails (the failure is reported, not written).
    fails: bool,
    /// The run waits for the gate, when there is one.
    held: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Outcome {
    hash: u64,
    temperature: f64,
    /// A float with a long shortest form, to see it travel unchanged.
    ratio: f64,
}

/// Twelve points of different cost, the last of which fails, all but the first two held; with
/// four seeds, 48 jobs (point after point, so the first 8 are the ones not held).
fn points() -> Vec<Point> {
    (0_u32..12)
        .map(|k| Point {
            density: 2.0 + 0.25 * f64::from(k % 4),
            a: 25.0 / f64::from(k + 3),
            steps: 5 + 7 * u64::from(k % 5),
            fails: k == 11,
            held: k >= 2,
        })
        .collect()
}

const SEEDS: u64 = 4;

/// A real run: a small 2D fluid at `point`, its positions and noise from `seed`, on one thread,
/// once `gate` exists if the point is held.
fn simulate(point: &Point, seed: u64, gate: Option<&Path>) -> Result<Outcome, Error> {
    if let Some(gate) = gate.filter(|_| point.held) {
        while !gate.exists() {
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    if point.fails {
        return Err(Error::Missing("luck"));
    }
    let b = PeriodicBox::<D2>::cubic(6.0)?;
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
    let temperature = sim.kinetic_temperature();
    Ok(Outcome {
        hash: sim.state_hash(),
        temperature,
        ratio: temperature / 3.0,
    })
}

/// The sweep of [`points`] with `seeds` seeds on `workers` threads, with its results file in
/// `folder`.
fn try_sweep(
    folder: &Path,
    workers: usize,
    gate: Option<&Path>,
    seeds: u64,
) -> Result<SweepResults<Point, Outcome>, Error> {
    Sweep::new(points(), seeds)
        .workers(workers)
        .results_file(folder.join("results.jsonl"))
        .run(|point, seed| simulate(point, seed, gate))
}

fn sweep(folder: &Path, workers: usize) -> SweepResults<Point, Outcome> {
    try_sweep(folder, workers, None, SEEDS).expect("sweep")
}

/// The results as text: every finished job's point index, seed and result bits, and every
/// failure's point index, seed and message.
fn digest(results: &SweepResults<Point, Outcome>) -> String {
    let mut text = String::new();
    for f in &results.finished {
        let r = &f.result;
        let (t, q) = (r.temperature.to_bits(), r.ratio.to_bits());
        text += &format!("{} {} {} {t:x} {q:x}\n", f.point_index, f.seed, r.hash);
    }
    for f in &results.failures {
        // Without the rank the run failed on, which depends on the distribution.
        let message = f.error.to_string();
        let message = message.rsplit(": ").next().unwrap_or_default();
        text += &format!("failed {} {} {message}\n", f.point_index, f.seed);
    }
    text
}

/// One rank of an MPI program started by the tests below (a no-op in a plain test run): runs
/// the sweep, writes this rank's digest of the results and, on rank 0, what it ran.
#[test]
fn mpi_rank() {
    let Some(folder) = std::env::var_os(FOLDER).map(PathBuf::from) else {
        return;
    };
    let gate = std::env::var_os(GATE).map(PathBuf::from);
    // The pid, for the kill test; the rank is not known before the sweep, so by pid.
    fs::write(
        folder.join(format!("pid.{}", std::process::id())),
        rank_from_launcher(),
    )
    .expect("pid file");
    let skewed = std::env::var_os(SKEW).is_some() && rank_from_launcher() == "1";
    let seeds = if skewed { SEEDS - 1 } else { SEEDS };
    let results = match try_sweep(&folder, 1, gate.as_deref(), seeds) {
        Ok(results) => results,
        Err(error) => {
            let file = folder.join(format!("error.{}", rank_from_launcher()));
            // As the variant with its fields, so that the test can compare it with one.
            fs::write(file, format!("{error:?}")).expect("error file");
            return;
        }
    };
    fs::write(
        folder.join(format!("digest.{}", results.rank)),
        digest(&results),
    )
    .expect("digest");
    if results.is_root() {
        let fresh: usize = results.runs_per_rank.iter().sum();
        let report = format!(
            "{fresh} {} {}",
            results.resumed,
            results.runs_per_rank.len()
        );
        fs::write(folder.join("report"), report).expect("report");
    }
}

/// The rank that Open MPI's launcher gives this process.
fn rank_from_launcher() -> String {
    std::env::var("OMPI_COMM_WORLD_RANK").unwrap_or_default()
}

/// `mpirun` starting [`mpi_rank`] on `ranks` ranks with its files in `folder`, the held runs
/// waiting for `gate` if given.
fn mpirun(ranks: usize, folder: &Path, gate: Option<&Path>) -> Command {
    let mut command = Command::new("mpirun");
    command
        .args(["--allow-run-as-root", "--oversubscribe", "-n"])
        .arg(ranks.to_string())
        .args(["-x", FOLDER, "-x", GATE, "-x", SKEW])
        .arg(std::env::current_exe().expect("test binary"))
        .args(["--exact", "mpi_rank", "--nocapture", "--test-threads=1"])
        .env(FOLDER, folder)
        .env_remove(GATE)
        .stdin(Stdio::null());
    if let Some(gate) = gate {
        command.env(GATE, gate);
    }
    command
}

/// What rank 0 reported: (runs run, runs resumed, ranks).
fn report(folder: &Path) -> (usize, usize, usize) {
    let text = fs::read_to_string(folder.join("report")).expect("report");
    let numbers: Vec<usize> = text
        .split(' ')
        .map(|n| n.parse().expect("number"))
        .collect();
    (numbers[0], numbers[1], numbers[2])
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

/// The sweep in this process (not under a launcher, so without MPI): the reference.
fn reference() -> (tempfile::TempDir, String) {
    let folder = tempfile::tempdir().expect("folder");
    let results = sweep(folder.path(), 2);
    assert_eq!(
        (results.rank, results.runs_per_rank.as_slice()),
        (0, &[48][..])
    );
    assert_eq!(results.failures.len(), 4);
    (folder, digest(&results))
}

fn assert_mpirun_works() {
    let found = Command::new("mpirun").arg("--version").output();
    assert!(
        found.is_ok_and(|o| o.status.success()),
        "these tests need mpirun on the path (README: MPI)"
    );
}

#[test]
fn one_two_and_four_ranks_write_what_one_process_writes() {
    assert_mpirun_works();
    let (reference, expected) = reference();
    let expected_lines = sorted_lines(&reference.path().join("results.jsonl"));
    assert_eq!(expected_lines.len(), 44);
    for ranks in [1, 2, 4] {
        let folder = tempfile::tempdir().expect("folder");
        let status = mpirun(ranks, folder.path(), None)
            .stdout(Stdio::null())
            .status()
            .expect("mpirun");
        assert!(status.success(), "mpirun -n {ranks}: {status}");
        assert_eq!(
            sorted_lines(&folder.path().join("results.jsonl")),
            expected_lines,
            "{ranks} ranks"
        );
        assert_eq!(report(folder.path()), (48, 0, ranks));
        for rank in 0..ranks {
            let digest =
                fs::read_to_string(folder.path().join(format!("digest.{rank}"))).expect("digest");
            assert_eq!(digest, expected, "rank {rank} of {ranks}");
        }
        // Run again: everything is resumed, nothing runs.
        let status = mpirun(ranks, folder.path(), None)
            .stdout(Stdio::null())
            .status()
            .expect("mpirun");
        assert!(status.success());
        assert_eq!(
            report(folder.path()),
            (4, 44, ranks),
            "only the failures rerun"
        );
    }
}

#[test]
fn ranks_given_different_sweeps_refuse_before_running() {
    assert_mpirun_works();
    let folder = tempfile::tempdir().expect("folder");
    let status = mpirun(2, folder.path(), None)
        .env(SKEW, "1")
        .stdout(Stdio::null())
        .status()
        .expect("mpirun");
    assert!(status.success(), "both ranks return the error: {status}");
    let error = |rank: u32| {
        fs::read_to_string(folder.path().join(format!("error.{rank}"))).expect("error file")
    };
    let refusal = Error::Sweep(SweepError::RanksDisagree { rank: 1 });
    assert_eq!(error(0), format!("{refusal:?}"));
    // Rank 0's error reaches rank 1 as its text.
    let remote = Error::Remote {
        rank: 0,
        message: refusal.to_string(),
    };
    assert_eq!(error(1), format!("{remote:?}"));
    // Nothing ran: the results file is empty.
    let results = fs::read(folder.path().join("results.jsonl")).unwrap_or_default();
    assert!(results.is_empty());
}

/// Kills rank `victim` of a two-rank sweep by SIGKILL while it is held at a gate with the first
/// 8 runs written, then restarts the sweep on the same file and checks that it ran only the
/// runs not written, and ended with the reference records.
fn killed_then_restarted(victim: &str) {
    assert_mpirun_works();
    let (reference, expected) = reference();
    let expected_lines = sorted_lines(&reference.path().join("results.jsonl"));
    let folder = tempfile::tempdir().expect("folder");
    let results = folder.path().join("results.jsonl");
    // The gate is never opened: the ranks run the 8 jobs not held, then wait in held ones.
    let gate = folder.path().join("gate");
    let mut job = mpirun(2, folder.path(), Some(&gate))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("mpirun");
    // Polled, and the deadline only turns a hang into a failure: no timing is assumed.
    let deadline = Instant::now() + Duration::from_secs(300);
    let written =
        |path: &Path| fs::read(path).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count());
    while written(&results) < 8 {
        assert!(
            Instant::now() < deadline,
            "the runs not held were not written"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = fs::read_dir(folder.path())
        .expect("folder")
        .filter_map(|entry| {
            let name = entry.ok()?.file_name().into_string().ok()?;
            let pid = name.strip_prefix("pid.")?.to_owned();
            let rank = fs::read_to_string(folder.path().join(&name)).ok()?;
            (rank == victim).then_some(pid)
        })
        .next()
        .expect("the victim's pid");
    let killed = Command::new("kill").args(["-KILL", &pid]).status();
    assert!(killed.expect("kill").success());
    let status = job.wait().expect("mpirun");
    assert!(!status.success(), "mpirun went on after a rank was killed");
    assert_eq!(written(&results), 8, "only the runs not held are written");
    let status = mpirun(2, folder.path(), None)
        .stdout(Stdio::null())
        .status()
        .expect("mpirun");
    assert!(status.success());
    let (fresh, resumed, _) = report(folder.path());
    assert_eq!((fresh, resumed), (40, 8), "only the unfinished runs rerun");
    assert_eq!(sorted_lines(&results), expected_lines);
    for rank in 0..2 {
        let digest =
            fs::read_to_string(folder.path().join(format!("digest.{rank}"))).expect("digest");
        assert_eq!(digest.lines().count(), expected.lines().count());
        // The resumed results are the same bits as the reference's.
        assert_eq!(digest, expected, "rank {rank}");
    }
}

#[test]
fn a_killed_worker_rank_then_a_restart_loses_and_redoes_nothing() {
    killed_then_restarted("1");
}

#[test]
fn a_killed_rank_0_then_a_restart_loses_and_redoes_nothing() {
    killed_then_restarted("0");
}

// ---------------------------------------------------------------------------------------------
// Domain decomposition: one run shared by the ranks (src/simulation/domain)

/// Set in the MPI programs of the decomposed runs: the folder of their hash files.
const DOMAIN: &str = "DPD_MPI_DOMAIN";

/// A hot 2D or 3D fluid (particles cross the slabs between rebuilds) with Groot and Warren's
/// predicted velocities, sheared by Lees-Edwards boundaries, on `threads` threads.
fn domain_fluid<S: Space>(threads: usize) -> Result<DpdSimulation<S>, Error> {
    domain_fluid_builder(threads)?.build()
}

/// The builder of [`domain_fluid`].
fn domain_fluid_builder<S: Space>(
    threads: usize,
) -> Result<SimulationBuilder<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>, Error> {
    let b = PeriodicBox::<S>::cubic(if S::DIM == 2 { 12.0 } else { 7.0 })?;
    Ok(Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.5, 3)?)
        .pair_force(SoftRepulsion::new(25.0, 1.0)?)
        .thermostat(common::groot_warren_thermostat(0.5))
        .integrator(VelocityVerlet::groot_warren(0.65)?)
        .time_step(0.03)
        .seed(8)
        .shear_rate(0.3)
        .threads(threads))
}

/// Paper discs (4 constituents) in the 2D fluid of [`domain_fluid`], sheared alike.
fn domain_suspension(threads: usize) -> Result<DpdSimulation<D2>, Error> {
    let b = PeriodicBox::<D2>::cubic(12.0)?;
    let s = dpd::body::Suspension::builder(b, dpd::body::BodyShape::paper_disc(4, 3.0)?, 3.0)
        .colloids(15)
        .cutoff(1.0)
        .seed(5)
        .build()?;
    Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .pair_force(SoftRepulsion::new(25.0, 1.0)?)
        .thermostat(common::groot_warren_thermostat(0.5))
        .integrator(VelocityVerlet::groot_warren(0.65)?)
        .time_step(0.01)
        .seed(8)
        .shear_rate(0.3)
        .threads(threads)
        .build()
}

/// The pair counts of the RDF of all particles of [`domain_suspension`] within 2 of each
/// other, and of the solvent around the centres within 4, taken by `sample`: a summed sample
/// of the ranks or one process's.
fn suspension_rdfs(
    mut sample: impl FnMut(&mut RadialDistribution<D2>) -> Result<(), Error>,
) -> String {
    let b = PeriodicBox::<D2>::cubic(12.0).expect("box");
    let all = RadialDistribution::new(&b, 2.0, 0.1).expect("rdf");
    let around = all.clone().around_colloids(ColloidPair::CentreSolvent);
    let counts = [all, around].map(|mut rdf| {
        sample(&mut rdf).expect("rdf");
        let counts: Vec<_> = rdf.pair_counts().iter().map(u64::to_string).collect();
        counts.join(",")
    });
    counts.join(" ")
}

const DOMAIN_STEPS: u64 = 100;
/// Set: rank 1 of the decomposed run aborts at step `DOMAIN_DEATH`.
const DOMAIN_ABORT: &str = "DPD_MPI_DOMAIN_ABORT";
const DOMAIN_DEATH: u64 = 50;

/// One rank of a decomposed run started by the test below (a no-op in a plain test run): the
/// 2D fluid (built decomposed, a checkpoint written every 30 steps, its gathers in rounds,
/// gathered on every rank at the end), the 3D fluid, the 2D
/// suspension (its last step with the pressure, then its RDFs summed) and the 3D fluid on a grid that cuts its flow
/// axis at even rank counts, on the ranks of the MPI world, two threads each, and their hashes.
#[test]
fn mpi_domain_rank() {
    let Some(folder) = std::env::var_os(DOMAIN).map(PathBuf::from) else {
        return;
    };
    let session = dpd::ensemble::MpiSession::start().expect("MPI");
    let transport = || dpd::simulation::MpiTransport::new(&session).expect("transport");
    // Its gathers (the checkpoints, the state at the end) in rounds of at most 1000 words.
    let mut flat = domain_fluid_builder::<D2>(2)
        .and_then(|builder| builder.build_decomposed(transport().with_largest_gather(1000)))
        .expect("2D");
    // Asked to, rank 1 dies at step 50, as under a node's failure: after the checkpoint of
    // step 30.
    let abort = std::env::var_os(DOMAIN_ABORT).is_some() && session.rank() == 1;
    let dies = observe_fn(|sim: &dyn View<D2>, _| {
        if sim.current_step() == DOMAIN_DEATH {
            std::process::abort();
        }
        Ok(())
    });
    let mut dies = abort.then(|| every(10, dies).expect("interval"));
    flat.run_checkpointed(DOMAIN_STEPS, 30, &folder.join("flat.chk"), &mut dies)
        .expect("2D run");
    let mut deep = domain_fluid::<D3>(2)
        .and_then(|sim| sim.decompose(transport()))
        .expect("3D");
    deep.run(DOMAIN_STEPS).expect("3D run");
    // The sheared 3D fluid again on a grid that cuts its flow axis where the rank count is
    // even (and a second axis at four ranks).
    let ranks = session.size();
    let grid = if ranks.is_multiple_of(2) {
        [2, 1, ranks / 2]
    } else {
        [1, 1, ranks]
    };
    let mut gridded = domain_fluid::<D3>(2)
        .and_then(|sim| sim.decompose_on_grid(transport(), &grid))
        .expect("3D on a grid");
    gridded.run(DOMAIN_STEPS).expect("3D run on a grid");
    let mut colloids = domain_suspension(2)
        .and_then(|sim| sim.decompose(transport()))
        .expect("suspension");
    colloids.run(DOMAIN_STEPS - 1).expect("suspension run");
    // The last step with the pressure tensor, whose bits do not depend on the rank count.
    let mut pressure = Vec::new();
    let sampler = observe_fn(|_: &dyn View<D2>, p: Option<&PressureTensor<D2>>| {
        let total = p.expect("asked for").total();
        pressure.extend((0..4).map(|k| D2::tensor_element(total, k / 2, k % 2).to_bits()));
        Ok(())
    });
    colloids
        .run_observed(1, &mut sampler.with_pressure())
        .expect("suspension step");
    let rdfs = suspension_rdfs(|rdf| colloids.sample_summed(rdf));
    let flat = flat.into_simulation().expect("gathered on every rank");
    let hashes = format!(
        "{} {} {} {} {rdfs} {pressure:x?}",
        flat.state_hash(),
        deep.state_hash().expect("hash"),
        colloids.state_hash().expect("hash"),
        gridded.state_hash().expect("hash")
    );
    fs::write(folder.join(format!("hash.{}", session.rank())), hashes).expect("hash file");
}

/// `mpirun` starting the test `program` of this binary on `ranks` ranks, with the variable
/// `folder_variable` naming `folder` (and the others of this file's programs unset).
fn mpirun_program(ranks: usize, program: &str, folder_variable: &str, folder: &Path) -> Command {
    let mut command = Command::new("mpirun");
    command
        .args(["--allow-run-as-root", "--oversubscribe", "-n"])
        .arg(ranks.to_string())
        .args(["-x", folder_variable, "-x", DOMAIN_ABORT])
        .arg(std::env::current_exe().expect("test binary"))
        .args(["--exact", program, "--nocapture", "--test-threads=1"])
        .env(folder_variable, folder)
        .env_remove(FOLDER)
        .env_remove(DOMAIN_ABORT)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    command
}

/// The exit status of `command`, which must end within five minutes: a job whose ranks wait
/// for each other forever is killed and fails the test instead of hanging it.
fn finished(command: &mut Command) -> std::process::ExitStatus {
    let mut child = command.spawn().expect("mpirun");
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(300) {
        if let Some(status) = child.try_wait().expect("mpirun") {
            return status;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    // SIGTERM, which mpirun passes on to its ranks.
    let pid = child.id().to_string();
    let _ = Command::new("kill").args(["-TERM", &pid]).status();
    let _ = child.wait();
    panic!("mpirun did not finish in 300 s: its ranks wait for each other");
}

/// `mpirun` starting [`mpi_domain_rank`] on `ranks` ranks with its files in `folder`.
fn mpirun_domain(ranks: usize, folder: &Path) -> Command {
    mpirun_program(ranks, "mpi_domain_rank", DOMAIN, folder)
}

/// A rank that dies mid-run stops the job: the others do not hang waiting for it, and none
/// reports a result. The checkpoint written before the death resumes on three ranks (threads
/// here) and ends where the one-process run does.
#[test]
fn a_decomposed_run_stops_when_a_rank_dies_and_resumes_from_its_checkpoint() {
    assert_mpirun_works();
    let folder = tempfile::tempdir().expect("folder");
    let started = Instant::now();
    let status = finished(mpirun_domain(2, folder.path()).env(DOMAIN_ABORT, "1"));
    assert!(!status.success(), "the job went on without its rank 1");
    assert!(started.elapsed() < Duration::from_secs(60));
    assert!(!folder.path().join("hash.0").exists());
    type Flat =
        dpd::simulation::Checkpoint<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>;
    let checkpoint = Flat::load(&folder.path().join("flat.chk")).expect("the last checkpoint");
    assert_eq!(checkpoint.step, 30);
    let mut alone = domain_fluid::<D2>(1).expect("2D");
    alone.run(DOMAIN_STEPS).expect("2D run");
    let hashes: Vec<u64> = std::thread::scope(|scope| {
        let ranks: Vec<_> = dpd::simulation::ThreadRanks::new(3)
            .into_iter()
            .map(|rank| {
                let checkpoint = checkpoint.clone();
                scope.spawn(move || {
                    let mut run = SimulationBuilder::from_checkpoint(checkpoint)
                        .threads(1)
                        .build_decomposed(rank)
                        .expect("resumed");
                    run.run(DOMAIN_STEPS - 30).expect("run");
                    run.state_hash().expect("hash")
                })
            })
            .collect();
        ranks.into_iter().map(|r| r.join().expect("rank")).collect()
    });
    assert_eq!(hashes, [alone.state_hash(); 3]);
}

/// Under `mpirun -n 1` to `4`, every rank ends with the one-process run's hashes and RDFs
/// (summed over the ranks), the pressure has the same bits at every rank count, and the checkpoints written as the 2D run
/// goes are the one-process run's file.
#[test]
fn a_decomposed_run_under_mpirun_is_the_one_process_run_bit_for_bit() {
    assert_mpirun_works();
    let mut flat = domain_fluid::<D2>(1).expect("2D");
    let alone = tempfile::tempdir().expect("folder");
    let checkpoint = alone.path().join("flat.chk");
    let mut nothing = observe_fn(|_, _| Ok(()));
    flat.run_checkpointed(DOMAIN_STEPS, 30, &checkpoint, &mut nothing)
        .expect("2D run");
    let checkpoint = fs::read(checkpoint).expect("checkpoint");
    let mut deep = domain_fluid::<D3>(1).expect("3D");
    deep.run(DOMAIN_STEPS).expect("3D run");
    let mut colloids = domain_suspension(1).expect("suspension");
    colloids.run(DOMAIN_STEPS).expect("suspension run");
    let expected = format!(
        "{} {} {} {} {}",
        flat.state_hash(),
        deep.state_hash(),
        colloids.state_hash(),
        deep.state_hash(),
        suspension_rdfs(|rdf| rdf.sample(&colloids))
    );
    let mut pressures = Vec::new();
    for ranks in [1, 2, 3, 4] {
        let folder = tempfile::tempdir().expect("folder");
        let status = finished(&mut mpirun_domain(ranks, folder.path()));
        assert!(status.success(), "mpirun -n {ranks}: {status}");
        // Written once, by rank 0: the one-process run's file, byte for byte.
        let written = fs::read(folder.path().join("flat.chk")).expect("checkpoint");
        assert!(written == checkpoint, "the checkpoint of {ranks} ranks");
        for rank in 0..ranks {
            let hashes =
                fs::read_to_string(folder.path().join(format!("hash.{rank}"))).expect("hash file");
            let (hashes, pressure) = hashes.split_at(hashes.find(" [").expect("pressure"));
            assert_eq!(hashes, expected, "rank {rank} of {ranks}");
            pressures.push(pressure.to_string());
        }
    }
    assert!(
        pressures.iter().all(|p| *p == pressures[0]),
        "{pressures:?}"
    );
}

/// Set in the MPI program of the nesting test: the folder of its report files.
const NESTING: &str = "DPD_MPI_NESTING";

/// One rank of the nesting test below (a no-op in a plain test run): a decomposed run asked
/// for inside a sweep's job, and a sweep started while the ranks share a run, both refused
/// before any collective call; then each works alone.
#[test]
fn mpi_nesting_rank() {
    let Some(folder) = std::env::var_os(NESTING).map(PathBuf::from) else {
        return;
    };
    let session = dpd::ensemble::MpiSession::start().expect("MPI");
    let inside = Sweep::new([0_u32], 1)
        .workers(1)
        .run(|_, _| {
            // A job cannot borrow the program's session (not `Sync`), but may start its own.
            let nested = dpd::ensemble::MpiSession::start()?;
            dpd::simulation::MpiTransport::new(&nested).map(|_| ())
        })
        .expect("sweep");
    let transport = dpd::simulation::MpiTransport::new(&session).expect("transport");
    let sweep = Sweep::new([0_u32], 1)
        .workers(1)
        .run(|_, seed| Ok(seed))
        .err();
    let mut run = domain_fluid::<D2>(1)
        .and_then(|sim| sim.decompose(transport))
        .expect("decomposed");
    run.run(10).expect("run");
    drop(run);
    let after = Sweep::new([0_u32], 1).workers(1).run(|_, seed| Ok(seed));
    let report = format!(
        "{:?}\n{sweep:?}\n{}",
        inside.failures.first().map(|f| f.error.to_string()),
        after.is_ok()
    );
    fs::write(folder.join(format!("nesting.{}", session.rank())), report).expect("report");
}

#[test]
fn a_sweep_and_a_decomposed_run_refuse_to_nest() {
    assert_mpirun_works();
    let folder = tempfile::tempdir().expect("folder");
    let status = mpirun_program(2, "mpi_nesting_rank", NESTING, folder.path())
        .status()
        .expect("mpirun");
    assert!(status.success(), "mpirun -n 2: {status}");
    let reports: Vec<String> = (0..2)
        .map(|rank| {
            fs::read_to_string(folder.path().join(format!("nesting.{rank}"))).expect("report")
        })
        .collect();
    // The job ran on one of the ranks; the sweep's results tell every rank.
    assert!(
        reports
            .iter()
            .any(|r| r.contains("inside a job of a sweep")),
        "{reports:?}"
    );
    for report in &reports {
        let lines: Vec<&str> = report.lines().collect();
        assert!(lines[1].contains("InsideDecomposedRun"), "{report}");
        assert_eq!(lines[2], "true", "{report}");
    }
}
