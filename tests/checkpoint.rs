//! Checkpoints: a run of 2N steps and a run of N steps, saved, loaded and continued for N more
//! give bit-identical states (2D and 3D, explicit Euler, velocity Verlet and Groot-Warren, with
//! the DPD thermostat, two species of different mass, and the Verlet list active so that the
//! restart falls in the middle of a list's life), at any thread count; and every kind of bad
//! file is refused with `Error::FileFormat` and a reason that names what is wrong.

use std::path::PathBuf;

use dpd::prelude::*;
use dpd::simulation::{CHECKPOINT_FORMAT_VERSION, Checkpoint};
use serde::Serialize;
use serde::de::DeserializeOwned;

type Fluid<S, I> = Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, I>;

/// Steps before the checkpoint (about), and after it.
const HALF: u64 = 100;

/// A small two-species fluid (about 300 particles) with a fixed skin of 0.3, so that the
/// Verlet list lives for several steps.
fn fluid<S: Space, I: Integrator>(integrator: I, threads: usize) -> Fluid<S, I> {
    let edge = if S::DIM == 2 { 10.0 } else { 5.0 };
    let b = PeriodicBox::<S>::cubic(edge).expect("box");
    let mut set = ParticleSet::random_fluid(&b, 3.0, 1.0, 11).expect("particles");
    for (k, species) in set.species.iter_mut().enumerate() {
        *species = (k % 4 == 0) as u32;
    }
    let table =
        SpeciesPairTable::from_rows(vec![vec![25.0, 35.0], vec![35.0, 20.0]]).expect("table");
    let weight = PowerLaw::new(0.5).expect("weight");
    Simulation::builder(b)
        .particles(set)
        .pair_force(SoftRepulsion::per_species(table, 1.0).expect("force"))
        .thermostat(
            DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, weight).expect("thermostat"),
        )
        .integrator(integrator)
        .species_masses(vec![1.0, 2.0])
        .neighbor_skin(0.3)
        .time_step(0.01)
        .seed(5)
        .threads(threads)
        .build()
        .expect("simulation")
}

/// Every position, velocity and force bit pattern, in id order.
fn bits<S: Space, I: Integrator + Clone>(sim: &Fluid<S, I>) -> Vec<u64> {
    let c = sim.checkpoint();
    let p = &c.particles;
    let vectors = p.positions.iter().chain(&p.velocities).chain(&c.forces);
    vectors
        .flat_map(|v| (0..S::DIM).map(move |axis| v[axis].to_bits()))
        .collect()
}

fn path_in(dir: &tempfile::TempDir, name: &str) -> PathBuf {
    dir.path().join(name)
}

fn restart_is_bit_identical<S: Space, I>(integrator: I)
where
    I: Integrator + Clone + PartialEq + std::fmt::Debug + Serialize + DeserializeOwned,
{
    let mut first = fluid::<S, I>(integrator.clone(), 1);
    first.run(HALF - 1).expect("first half");
    // On to the first step that keeps the list, so that the checkpoint falls in the middle of
    // a list's life: the continuous run keeps using that list, the resumed one builds anew.
    loop {
        let builds = first.neighbor_builds();
        first.step().expect("first half");
        if first.neighbor_builds() == builds {
            break;
        }
    }
    let half = first.current_step();
    let mut whole = fluid::<S, I>(integrator, 2);
    whole.run(2 * half).expect("whole run");
    assert!(
        whole.neighbor_builds() < 2 * half / 3,
        "the list should live several steps"
    );
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = path_in(&dir, "half.chk");
    first.save_checkpoint(&path).expect("save");

    for threads in [1, 3] {
        let checkpoint = Checkpoint::<S, _, _, I>::load(&path).expect("load");
        assert_eq!(checkpoint, first.checkpoint());
        let mut second = SimulationBuilder::from_checkpoint(checkpoint)
            .threads(threads)
            .build()
            .expect("resume");
        assert_eq!(second.current_step(), half);
        assert_eq!(bits(&second), bits(&first), "state right after loading");
        second.run(half).expect("second half");
        assert_eq!(second.current_step(), 2 * half);
        assert_eq!(second.state_hash(), whole.state_hash(), "{threads} threads");
        assert_eq!(bits(&second), bits(&whole), "{threads} threads");
    }
}

macro_rules! restart_tests {
    ($module:ident, $space:ty) => {
        mod $module {
            use super::*;

            #[test]
            fn restart_bit_identical_explicit_euler() {
                restart_is_bit_identical::<$space, _>(ExplicitEuler);
            }

            #[test]
            fn restart_bit_identical_velocity_verlet() {
                restart_is_bit_identical::<$space, _>(VelocityVerlet::new());
            }

            #[test]
            fn restart_bit_identical_groot_warren() {
                restart_is_bit_identical::<$space, _>(
                    VelocityVerlet::groot_warren(0.65).expect("lambda"),
                );
            }
        }
    };
}

restart_tests!(d2, D2);
restart_tests!(d3, D3);

/// Periodic checkpoints through the observer hook: a run that fails at step 170 (an observer
/// error standing in for a crash) has left the checkpoint of step 150, and a run resumed from
/// it reaches step 200 in exactly the state of a run that never failed.
#[test]
fn periodic_checkpoints_lose_nothing_when_a_run_fails() {
    use dpd::simulation::{every, observe_fn};
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = path_in(&dir, "periodic.chk");
    let mut crashed = fluid::<D2, _>(VelocityVerlet::new(), 1);
    let save = every(
        50,
        observe_fn(|sim: &Fluid<D2, VelocityVerlet>, _| sim.save_checkpoint(&path)),
    )
    .expect("interval");
    let crash = observe_fn(|sim: &Fluid<D2, VelocityVerlet>, _| {
        if sim.current_step() == 170 {
            Err(Error::Observable("simulated crash"))
        } else {
            Ok(())
        }
    });
    let error = crashed.run_observed(200, &mut (save, crash)).unwrap_err();
    assert_eq!(error, Error::Observable("simulated crash"));
    assert_eq!(crashed.current_step(), 170);

    type Saved = Checkpoint<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>;
    let checkpoint = Saved::load(&path).expect("the last periodic checkpoint");
    assert_eq!(checkpoint.step, 150);
    let mut resumed = SimulationBuilder::from_checkpoint(checkpoint)
        .build()
        .expect("resumed");
    resumed.run(50).expect("resumed run");
    let mut whole = fluid::<D2, _>(VelocityVerlet::new(), 1);
    whole.run(200).expect("whole run");
    assert_eq!(resumed.current_step(), 200);
    assert_eq!(bits(&resumed), bits(&whole));
}

// ---------------------------------------------------------------------------------------------
// bad files
// ---------------------------------------------------------------------------------------------

type Plain2 = Checkpoint<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>;

/// A saved 2D checkpoint (after 10 steps) and its bytes.
fn saved(dir: &tempfile::TempDir) -> (PathBuf, Vec<u8>) {
    let mut sim = fluid::<D2, _>(VelocityVerlet::new(), 1);
    sim.run(10).expect("run");
    let path = path_in(dir, "ten.chk");
    sim.save_checkpoint(&path).expect("save");
    let bytes = std::fs::read(&path).expect("read back");
    (path, bytes)
}

/// The reason of the `FileFormat` error that loading `bytes` as `C` gives.
fn rejection<S: Space, F, T, I>(dir: &tempfile::TempDir, bytes: &[u8]) -> String
where
    F: Serialize + DeserializeOwned + std::fmt::Debug,
    T: Serialize + DeserializeOwned + std::fmt::Debug,
    I: Serialize + DeserializeOwned + std::fmt::Debug,
{
    let path = path_in(dir, "bad.chk");
    std::fs::write(&path, bytes).expect("write");
    match Checkpoint::<S, F, T, I>::load(&path) {
        Err(Error::FileFormat { path: p, reason }) => {
            assert_eq!(p, path);
            reason
        }
        other => panic!("expected FileFormat, got {other:?}"),
    }
}

fn rejection_2d(dir: &tempfile::TempDir, bytes: &[u8]) -> String {
    rejection::<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>(dir, bytes)
}

/// Rewrites the checksum of a modified file, so that the checks behind it are reached.
fn with_valid_checksum(mut bytes: Vec<u8>) -> Vec<u8> {
    let checksum = crc32fast::hash(&bytes[24..]);
    bytes[20..24].copy_from_slice(&checksum.to_le_bytes());
    bytes
}

#[test]
fn saved_checkpoint_round_trips_exactly() {
    let dir = tempfile::tempdir().expect("dir");
    let mut sim = fluid::<D3, _>(VelocityVerlet::groot_warren(0.65).expect("lambda"), 1);
    sim.run(10).expect("run");
    let path = path_in(&dir, "three.chk");
    sim.save_checkpoint(&path).expect("save");
    let loaded = Checkpoint::load(&path).expect("load");
    assert_eq!(loaded, sim.checkpoint());
    // The writer variant writes the same bytes as the file.
    let mut written = Vec::new();
    sim.checkpoint().write_to(&mut written).expect("write_to");
    assert_eq!(written, std::fs::read(&path).expect("read"));
    assert_eq!(&written[..8], b"DPDCHKPT");
}

#[test]
fn save_is_atomic_and_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().expect("dir");
    let (path, first) = saved(&dir);
    // Overwrite with a later state: the file is replaced whole, nothing else is left.
    let mut sim = fluid::<D2, _>(VelocityVerlet::new(), 1);
    sim.run(20).expect("run");
    sim.save_checkpoint(&path).expect("save over");
    let entries: Vec<_> = std::fs::read_dir(dir.path())
        .expect("list")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(entries, vec![std::ffi::OsString::from("ten.chk")]);
    let second = std::fs::read(&path).expect("read");
    assert_ne!(first, second);
    assert_eq!(Plain2::load(&path).expect("load").step, 20);
}

#[test]
fn truncated_file_is_refused() {
    let dir = tempfile::tempdir().expect("dir");
    let (_, bytes) = saved(&dir);
    for len in [
        0,
        5,
        8,
        12,
        23,
        24,
        25,
        100,
        bytes.len() / 2,
        bytes.len() - 1,
    ] {
        let reason = rejection_2d(&dir, &bytes[..len]);
        assert!(reason.contains("truncated"), "{len} bytes: {reason}");
    }
}

#[test]
fn flipped_byte_fails_the_checksum() {
    let dir = tempfile::tempdir().expect("dir");
    let (_, bytes) = saved(&dir);
    for at in [24, 40, bytes.len() / 2, bytes.len() - 1] {
        let mut bad = bytes.clone();
        bad[at] ^= 0x10;
        let reason = rejection_2d(&dir, &bad);
        assert!(reason.contains("checksum mismatch"), "byte {at}: {reason}");
    }
    // A flipped byte in the stored checksum itself.
    let mut bad = bytes.clone();
    bad[21] ^= 1;
    assert!(rejection_2d(&dir, &bad).contains("checksum mismatch"));
}

#[test]
fn foreign_file_is_refused() {
    let dir = tempfile::tempdir().expect("dir");
    let text = b"# LAMMPS data file\n\n300 atoms\n";
    let reason = rejection_2d(&dir, text);
    assert!(reason.contains("not a dpd checkpoint"), "{reason}");
    let (_, mut bytes) = saved(&dir);
    bytes[0] = b'X';
    assert!(rejection_2d(&dir, &bytes).contains("wrong magic"));
    // Extra bytes after the payload (two files concatenated, say).
    let (_, mut bytes) = saved(&dir);
    bytes.extend_from_slice(b"tail");
    let reason = rejection_2d(&dir, &bytes);
    assert!(reason.contains("4 unexpected bytes"), "{reason}");
}

#[test]
fn other_format_version_is_refused() {
    let dir = tempfile::tempdir().expect("dir");
    let (_, bytes) = saved(&dir);
    for (version, word) in [(CHECKPOINT_FORMAT_VERSION + 1, "newer"), (0, "older")] {
        let mut bad = bytes.clone();
        bad[8..12].copy_from_slice(&version.to_le_bytes());
        let reason = rejection_2d(&dir, &bad);
        assert!(
            reason.contains(&format!("format version {version}")) && reason.contains(word),
            "{reason}"
        );
    }
}

#[test]
fn wrong_dimension_or_physics_is_refused() {
    let dir = tempfile::tempdir().expect("dir");
    let (_, bytes) = saved(&dir);
    let reason =
        rejection::<D3, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>(&dir, &bytes);
    assert!(reason.contains("2D simulation, loaded as 3D"), "{reason}");
    let reason =
        rejection::<D2, SoftRepulsion, DpdThermostat<PowerLaw>, ExplicitEuler>(&dir, &bytes);
    assert!(
        reason.contains("integrator") && reason.contains("ExplicitEuler"),
        "{reason}"
    );
    let reason =
        rejection::<D2, SoftRepulsion, DpdThermostat<Linear>, VelocityVerlet>(&dir, &bytes);
    assert!(
        reason.contains("thermostat") && reason.contains("Linear"),
        "{reason}"
    );
    let reason = rejection::<D2, NoForce, DpdThermostat<PowerLaw>, VelocityVerlet>(&dir, &bytes);
    assert!(
        reason.contains("force") && reason.contains("NoForce"),
        "{reason}"
    );
}

#[test]
fn payload_that_does_not_decode_is_refused() {
    let dir = tempfile::tempdir().expect("dir");
    let (_, bytes) = saved(&dir);
    // A valid header and checksum over garbage.
    let mut bad = bytes[..24].to_vec();
    bad.extend(std::iter::repeat_n(0xff, 64));
    bad[12..20].copy_from_slice(&64u64.to_le_bytes());
    let reason = rejection_2d(&dir, &with_valid_checksum(bad));
    assert!(reason.contains("does not decode"), "{reason}");
    // A valid file whose thermostat friction was negated: the thermostat's own check rejects
    // it while decoding, with the constructor's message. (MessagePack stores an f64 big-endian;
    // the only 4.5 in the file is gamma = sigma^2 / 2kT.)
    let gamma = 4.5f64.to_be_bytes();
    let at = bytes
        .windows(8)
        .position(|w| w == gamma)
        .expect("gamma in the payload");
    let mut bad = bytes.clone();
    bad[at..at + 8].copy_from_slice(&(-4.5f64).to_be_bytes());
    let reason = rejection_2d(&dir, &with_valid_checksum(bad));
    assert!(
        reason.contains("does not decode")
            && reason.contains("friction gamma must be positive and finite, got -4.5"),
        "{reason}"
    );
}

#[test]
fn inconsistent_state_is_refused_by_the_builder() {
    let dir = tempfile::tempdir().expect("dir");
    let (path, _) = saved(&dir);
    let load = || Plain2::load(&path).expect("load");
    let mut c = load();
    c.particles.positions[7][1] = 10.5;
    let built = SimulationBuilder::from_checkpoint(c).build();
    assert!(matches!(
        built,
        Err(Error::PositionOutsideBox { index: 7, .. })
    ));
    let mut c = load();
    c.forces.pop();
    let expected = c.particles.len();
    let built = SimulationBuilder::from_checkpoint(c).build();
    assert!(matches!(
        built,
        Err(Error::LengthMismatch { name: "forces", got, expected: e }) if got + 1 == expected && e == expected
    ));
    let mut c = load();
    c.forces[3][0] = f64::NAN;
    let built = SimulationBuilder::from_checkpoint(c).build();
    assert!(matches!(
        built,
        Err(Error::NotFinite {
            name: "checkpoint force",
            ..
        })
    ));
    let mut c = load();
    c.time_step = -0.01;
    let built = SimulationBuilder::from_checkpoint(c).build();
    assert!(matches!(
        built,
        Err(Error::NotPositive {
            name: "time step dt",
            ..
        })
    ));
    // New particles on a builder from a checkpoint: the forces are recomputed, the step kept.
    let c = load();
    let set = c.particles.clone();
    let sim = SimulationBuilder::from_checkpoint(c)
        .particles(set)
        .build()
        .expect("fresh forces");
    assert_eq!(sim.current_step(), 10);
}

#[test]
fn unreadable_or_unwritable_path_is_an_io_error() {
    let dir = tempfile::tempdir().expect("dir");
    let missing = dir.path().join("no-such.chk");
    match Plain2::load(&missing) {
        Err(Error::Io { path, kind, .. }) => {
            assert_eq!(path, missing);
            assert_eq!(kind, std::io::ErrorKind::NotFound);
        }
        other => panic!("{other:?}"),
    }
    let sim = fluid::<D2, _>(VelocityVerlet::new(), 1);
    let nowhere = dir.path().join("no-such-dir").join("a.chk");
    let saved = sim.save_checkpoint(&nowhere);
    assert!(
        matches!(&saved, Err(Error::Io { path, .. }) if path == &nowhere),
        "{saved:?}"
    );
    // A directory is not a checkpoint.
    assert!(matches!(Plain2::load(dir.path()), Err(Error::Io { .. })));
}
