//! Checkpoints: a run of 2N steps and a run of N steps, saved, loaded and continued for N more
//! give bit-identical states (2D and 3D, explicit Euler, velocity Verlet and Groot-Warren, with
//! the DPD thermostat, two species of different mass, and the Verlet list active so that the
//! restart falls in the middle of a list's life), at any thread count; and every kind of bad
//! file is refused with `Error::FileFormat` and a reason that names what is wrong.
//!
//! With rigid bodies: a suspension's checkpoint resumes bit for bit (2D discs and 3D
//! octahedra, both couplings) at any thread count; a version 1 file written by the crate
//! before bodies existed (tests/data/checkpoint-v1-2d.chk) loads as a run without bodies, with
//! any tether type, and continues to the state hash that crate printed; a checkpoint naming
//! another tether type is refused, naming the tether.

use std::path::{Path, PathBuf};

use dpd::body::{BodyShape, Coupling, HarmonicTether, Suspension, Tether};
use dpd::prelude::*;
use dpd::simulation::{CHECKPOINT_FORMAT_VERSION, Checkpoint};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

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

/// Steps `sim` on to the first step that keeps the neighbor list, so that a checkpoint there
/// falls in the middle of a list's life: the continuous run keeps using that list, the resumed
/// one builds anew.
fn step_to_a_kept_list<S: Space, I: Integrator, B: Tether>(
    sim: &mut Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, I, B>,
) {
    loop {
        let builds = sim.neighbor_builds();
        sim.step().expect("first half");
        if sim.neighbor_builds() == builds {
            break;
        }
    }
}

/// Loading `bytes` with explicit Euler in place of velocity Verlet is refused, naming the
/// integrator.
fn assert_other_integrator_refused(dir: &tempfile::TempDir, bytes: &[u8]) {
    let reason = rejection::<D2, SoftRepulsion, DpdThermostat<PowerLaw>, ExplicitEuler>(dir, bytes);
    assert!(
        reason.contains("integrator") && reason.contains("ExplicitEuler"),
        "{reason}"
    );
}

fn restart_is_bit_identical<S: Space, I>(integrator: I)
where
    I: Integrator + Clone + PartialEq + std::fmt::Debug + Serialize + DeserializeOwned,
{
    let mut first = fluid::<S, I>(integrator.clone(), 1);
    first.run(HALF - 1).expect("first half");
    step_to_a_kept_list(&mut first);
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
            fn restart_bit_identical_shardlow() {
                restart_is_bit_identical::<$space, _>(Shardlow);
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

/// A mixture with a friction per species pair saves its table and continues bit for bit.
#[test]
fn restart_bit_identical_with_a_friction_per_species_pair() {
    let gamma = SpeciesPairTable::from_rows(vec![vec![4.5, 13.5], vec![13.5, 1.5]]).expect("table");
    let weight = PowerLaw::new(0.5).expect("weight");
    let thermostat = MixtureThermostat::new(gamma, 1.0, 1.0, weight).expect("thermostat");
    let build = || {
        crate::common::two_species_mixture::<D2>(8.0, 3.0)
            .thermostat(thermostat.clone())
            .time_step(0.01)
            .build()
            .expect("simulation")
    };
    let (mut first, mut whole) = (build(), build());
    first.run(HALF).expect("first half");
    whole.run(2 * HALF).expect("whole run");
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = path_in(&dir, "mixture.chk");
    first.save_checkpoint(&path).expect("save");
    let checkpoint =
        Checkpoint::<D2, SoftRepulsion, MixtureThermostat<PowerLaw>, VelocityVerlet>::load(&path)
            .expect("load");
    assert_eq!(checkpoint.thermostat, thermostat);
    let mut second = SimulationBuilder::from_checkpoint(checkpoint)
        .build()
        .expect("resume");
    second.run(HALF).expect("second half");
    assert_eq!(second.state_hash(), whole.state_hash());
    assert_ne!(second.state_hash(), first.state_hash());
}

/// Periodic checkpoints (`run_checkpointed`): a run that fails at step 170 (an observer
/// error standing in for a crash) has left the checkpoint of step 150, and a run resumed from
/// it reaches step 200 in exactly the state of a run that never failed.
#[test]
fn periodic_checkpoints_lose_nothing_when_a_run_fails() {
    use dpd::simulation::observe_fn;
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = path_in(&dir, "periodic.chk");
    let mut crashed = fluid::<D2, _>(VelocityVerlet::new(), 1);
    let mut crash = observe_fn(|sim: &dyn View<D2>, _| {
        if sim.current_step() == 170 {
            Err(Error::Observable("simulated crash"))
        } else {
            Ok(())
        }
    });
    let error = crashed
        .run_checkpointed(200, 50, &path, &mut crash)
        .unwrap_err();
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
    assert_other_integrator_refused(&dir, &bytes);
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

// rigid bodies
// ---------------------------------------------------------------------------------------------

type Suspended<S, B = HarmonicTether> =
    Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet, B>;

/// A small suspension at density 3 (2D: five 4-site discs in a 7 x 7 box, 147 particles; 3D:
/// three 7-site octahedra in a 4 x 4 x 4 box, 192 particles) with a skin of 0.3, so that the
/// Verlet list lives for several steps. The reaction coupling gets bodies twice as heavy, so
/// that the stored mass scale matters.
fn suspended<S: Space, B: Tether>(
    coupling: Coupling,
    tether: B,
    threads: usize,
) -> Suspended<S, B> {
    let (edge, colloids, shape) = if S::DIM == 2 {
        let disc = BodyShape::<D2>::paper_disc(4, 3.0).expect("disc");
        (7.0, 5, shape_in::<S, D2>(disc))
    } else {
        let octahedron = BodyShape::<D3>::octahedron(0.3, true).expect("octahedron");
        (4.0, 3, shape_in::<S, D3>(octahedron))
    };
    let b = PeriodicBox::<S>::cubic(edge).expect("box");
    let s = Suspension::builder(b, shape, 3.0)
        .colloids(colloids)
        .cutoff(1.0)
        .seed(6)
        .build()
        .expect("suspension");
    let scale = if coupling == Coupling::Reaction {
        2.0
    } else {
        1.0
    };
    Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .tether(tether)
        .coupling(coupling)
        .body_mass_scale(scale)
        .pair_force(SoftRepulsion::new(25.0, 1.0).expect("force"))
        .thermostat(
            DpdThermostat::from_gamma_and_temperature(
                4.5,
                1.0,
                1.0,
                PowerLaw::new(0.5).expect("w"),
            )
            .expect("thermostat"),
        )
        .neighbor_skin(0.3)
        .time_step(0.01)
        .seed(8)
        .threads(threads)
        .build()
        .expect("simulation")
}

/// `shape` as a shape of `S` (which is `T`): through its sites' components.
fn shape_in<S: Space, T: Space>(shape: BodyShape<T>) -> BodyShape<S> {
    let sites = shape
        .sites()
        .iter()
        .map(|&s| {
            let mut c = [0.0; 3];
            (0..T::DIM).for_each(|axis| c[axis] = s[axis]);
            S::from_components(&c)
        })
        .collect();
    BodyShape::from_sites(sites).expect("shape")
}

/// A run of 2N steps and a run of N steps, saved, loaded and continued for N more with 1 and 3
/// threads, end bit for bit in the same state (particles and bodies, forces and torques).
fn suspension_restart_is_bit_identical<S: Space>(coupling: Coupling) {
    let mut first = suspended::<S, _>(coupling, HarmonicTether::default(), 2);
    first.run(19).expect("first half");
    step_to_a_kept_list(&mut first);
    let half = first.current_step();
    let mut whole = suspended::<S, _>(coupling, HarmonicTether::default(), 1);
    whole.run(2 * half).expect("whole run");
    assert!(!whole.bodies().is_empty());
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = path_in(&dir, "suspension.chk");
    first.save_checkpoint(&path).expect("save");
    let bytes = std::fs::read(&path).expect("read");
    assert_eq!(bytes[8..12], CHECKPOINT_FORMAT_VERSION.to_le_bytes());
    for threads in [1, 3] {
        let checkpoint =
            Checkpoint::<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>::load(&path)
                .expect("load");
        assert_eq!(checkpoint, first.checkpoint());
        assert_eq!(checkpoint.coupling, coupling);
        assert_eq!(checkpoint.bodies.bodies.len(), first.bodies().len());
        let mut second = SimulationBuilder::from_checkpoint(checkpoint)
            .threads(threads)
            .build()
            .expect("resume");
        assert_eq!(second.current_step(), half);
        assert_eq!(
            second.state_hash(),
            first.state_hash(),
            "right after loading"
        );
        assert_eq!(second.bodies().coupling(), coupling);
        assert_eq!(second.bodies().masses(), first.bodies().masses());
        second.run(half).expect("second half");
        assert_eq!(
            second.state_hash(),
            whole.state_hash(),
            "{}D, {coupling:?}, {threads} threads",
            S::DIM
        );
        // Everything else the next step depends on, bit for bit: forces, torques, states.
        let (a, b) = (second.checkpoint(), whole.checkpoint());
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
}

#[test]
fn suspension_restart_bit_identical_2d_paper_coupling() {
    suspension_restart_is_bit_identical::<D2>(Coupling::Paper);
}

#[test]
fn suspension_restart_bit_identical_2d_reaction_coupling() {
    suspension_restart_is_bit_identical::<D2>(Coupling::Reaction);
}

#[test]
fn suspension_restart_bit_identical_3d_paper_coupling() {
    suspension_restart_is_bit_identical::<D3>(Coupling::Paper);
}

#[test]
fn suspension_restart_bit_identical_3d_reaction_coupling() {
    suspension_restart_is_bit_identical::<D3>(Coupling::Reaction);
}

/// A tether law other than the default, to load checkpoints as.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
struct StiffTether;

impl Tether for StiffTether {
    fn stiffness(&self, _extension2: f64) -> f64 {
        3000.0
    }
    fn energy(&self, extension2: f64) -> f64 {
        0.5 * 3000.0 * extension2
    }
    fn max_stiffness(&self) -> f64 {
        3000.0
    }
}

/// The version 1 fixture, written by the crate at commit 9fcff79 (before bodies existed) with
/// a program that built
///
/// ```text
/// let b = PeriodicBox::<D2>::cubic(6.0)?;
/// Simulation::builder(b)
///     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1)?)
///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
///     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?)
///     .time_step(0.02)
///     .seed(1)
///     .threads(2)
///     .build()?
/// ```
///
/// ran it 20 steps, saved it, and printed the state hashes below (at step 20, and at step 40
/// both continuing and after loading the file back).
fn version_1_fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/checkpoint-v1-2d.chk")
}

/// The state hash of the fixture's run at step 20, as the previous crate printed it.
const V1_HASH_AT_20: u64 = 0xd9d0_1e70_5f65_3fd9;
/// The state hash at step 40, 20 steps after the fixture, as the previous crate printed it.
const V1_HASH_AT_40: u64 = 0x0f56_5e8f_93ba_7ac4;

#[test]
fn version_1_file_of_the_previous_crate_loads_as_a_run_without_bodies_and_continues() {
    let path = version_1_fixture();
    let bytes = std::fs::read(&path).expect("fixture");
    assert_eq!(bytes[8..12], 1u32.to_le_bytes(), "a version 1 file");
    let checkpoint = Plain2::load(&path).expect("load version 1");
    assert_eq!(checkpoint.step, 20);
    assert_eq!(checkpoint.particles.len(), 108);
    assert!(checkpoint.bodies.bodies.is_empty() && checkpoint.bodies.shapes.is_empty());
    assert!(checkpoint.body_forces.is_empty() && checkpoint.body_torques.is_empty());
    assert_eq!(checkpoint.tether, HarmonicTether::default());
    assert_eq!(checkpoint.coupling, Coupling::default());
    assert_eq!(checkpoint.body_mass_scale, 1.0);
    for threads in [1, 2, 3] {
        let mut sim = SimulationBuilder::from_checkpoint(checkpoint.clone())
            .threads(threads)
            .build()
            .expect("resume");
        assert!(sim.bodies().is_empty());
        assert_eq!(sim.state_hash(), V1_HASH_AT_20);
        sim.run(20).expect("continue");
        assert_eq!(sim.current_step(), 40);
        assert_eq!(sim.state_hash(), V1_HASH_AT_40, "{threads} threads");
    }
    // Saved again, it is a file of the current version that continues the same way.
    let dir = tempfile::tempdir().expect("dir");
    let again = path_in(&dir, "v2.chk");
    checkpoint.save(&again).expect("save");
    assert_eq!(
        std::fs::read(&again).expect("read")[8..12],
        CHECKPOINT_FORMAT_VERSION.to_le_bytes()
    );
    let mut sim = SimulationBuilder::from_checkpoint(Plain2::load(&again).expect("load"))
        .build()
        .expect("resume");
    sim.run(20).expect("continue");
    assert_eq!(sim.state_hash(), V1_HASH_AT_40);
}

#[test]
fn version_1_file_loads_with_any_tether_type() {
    type Stiff =
        Checkpoint<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet, StiffTether>;
    let checkpoint = Stiff::load(&version_1_fixture()).expect("no bodies, so any tether");
    assert_eq!(checkpoint.tether, StiffTether);
    let mut sim = SimulationBuilder::from_checkpoint(checkpoint)
        .threads(1)
        .build()
        .expect("resume");
    sim.run(20).expect("continue");
    assert_eq!(sim.state_hash(), V1_HASH_AT_40);
    // The physics is still checked.
    let dir = tempfile::tempdir().expect("dir");
    let bytes = std::fs::read(version_1_fixture()).expect("fixture");
    assert_other_integrator_refused(&dir, &bytes);
}

/// A version 3 file (the format before the neighbor reference), written by the `fluid` example
/// of that crate (`--box 6 --steps 20 --equil 0 --seed 3 --threads 1 --save`), continued there
/// by `--resume` for 20 steps to `state_hash=22a37712359ed3e1`: it loads, as a run without a
/// reference, and continues the same way.
#[test]
fn version_3_file_loads_and_continues_bit_for_bit() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/checkpoint-v3-2d.chk");
    let bytes = std::fs::read(&path).expect("fixture");
    assert_eq!(bytes[8..12], 3u32.to_le_bytes());
    let checkpoint = Plain2::load(&path).expect("load");
    assert!(checkpoint.neighbor_reference.is_empty());
    assert_eq!(checkpoint.step, 20);
    let mut sim = SimulationBuilder::from_checkpoint(checkpoint)
        .build()
        .expect("resume");
    sim.run(20).expect("continue");
    assert_eq!(sim.state_hash(), 0x22a3_7712_359e_d3e1);
}

#[test]
fn newer_version_header_is_refused_with_a_clear_message() {
    let dir = tempfile::tempdir().expect("dir");
    let mut bytes = std::fs::read(version_1_fixture()).expect("fixture");
    let newer = CHECKPOINT_FORMAT_VERSION + 1;
    bytes[8..12].copy_from_slice(&newer.to_le_bytes());
    let reason = rejection_2d(&dir, &bytes);
    assert!(
        reason.starts_with(&format!(
            "checkpoint format version {newer}, written by a newer version of dpd"
        )),
        "{reason}"
    );
    // It names every version this build reads, the old one too.
    assert!(
        reason.ends_with(&format!(
            "this one reads versions 1 to {CHECKPOINT_FORMAT_VERSION}"
        )),
        "{reason}"
    );
}

#[test]
fn checkpoint_of_another_tether_type_is_refused_naming_the_tether() {
    let dir = tempfile::tempdir().expect("dir");
    let mut sim = suspended::<D2, _>(Coupling::Paper, HarmonicTether::default(), 1);
    sim.run(5).expect("run");
    let path = path_in(&dir, "harmonic.chk");
    sim.save_checkpoint(&path).expect("save");
    let refused = Checkpoint::<
        D2,
        SoftRepulsion,
        DpdThermostat<PowerLaw>,
        VelocityVerlet,
        StiffTether,
    >::load(&path);
    let Err(Error::FileFormat { reason, .. }) = refused else {
        panic!("expected FileFormat, got {refused:?}")
    };
    assert!(
        reason.contains("the checkpoint's tether is `dpd::body::")
            && reason.contains("HarmonicTether`, loaded as `")
            && reason.contains("StiffTether`"),
        "{reason}"
    );
    // And the other way round: a run with its own tether law is not loaded as the default.
    let mut stiff = suspended::<D2, _>(Coupling::Paper, StiffTether, 1);
    stiff.run(5).expect("run");
    stiff.save_checkpoint(&path).expect("save");
    let refused =
        Checkpoint::<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>::load(&path);
    let Err(Error::FileFormat { reason, .. }) = refused else {
        panic!("expected FileFormat, got {refused:?}")
    };
    assert!(
        reason.contains("tether")
            && reason.contains("StiffTether")
            && reason.contains("HarmonicTether"),
        "{reason}"
    );
    let loaded = Checkpoint::<
        D2,
        SoftRepulsion,
        DpdThermostat<PowerLaw>,
        VelocityVerlet,
        StiffTether,
    >::load(&path)
    .expect("the right tether");
    let mut resumed = SimulationBuilder::from_checkpoint(loaded)
        .build()
        .expect("resume");
    stiff.run(5).expect("run");
    resumed.run(5).expect("run");
    assert_eq!(resumed.state_hash(), stiff.state_hash());
}
