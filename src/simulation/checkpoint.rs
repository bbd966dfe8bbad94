//! Checkpoints: the complete state of a [`Simulation`] between two steps, saved atomically and
//! loaded with checks, so that a run can stop and continue bit for bit.
//!
//! A checkpoint holds the box, the particles in id order (positions, velocities and species;
//! the particle at index `k` has id `k`), the forces of the last evaluation (what the
//! integrators carry into the next step: velocity Verlet's dissipative forces were evaluated
//! at the half-step or predicted velocities, so they cannot be recomputed from the final
//! ones), the step counter, the time step, the noise seed (the noise is counter-based, so the
//! seed and the step are its whole state), the neighbor skin, the species masses and the
//! physics (force, thermostat, integrator). Floating-point values are stored as their exact
//! bit patterns. The thread count is not stored: a run continues bit for bit on any number.
//!
//! The file is a 24-byte header, then the payload:
//!
//! | bytes | content |
//! |---|---|
//! | 0..8 | the magic string `DPDCHKPT` |
//! | 8..12 | the format version, [`CHECKPOINT_FORMAT_VERSION`] (u32, little endian) |
//! | 12..20 | the payload length in bytes (u64, little endian) |
//! | 20..24 | the CRC-32 of the payload (u32, little endian) |
//! | 24.. | the payload: MessagePack encodings of the identity (dimension and the type names of the force, thermostat and integrator), then of the state |
//!
//! MessagePack (rmp-serde) stores every `f64` as its 8 bytes, and, unlike postcard, keeps the
//! message of a part's constructor check that fails while decoding.
//!
//! ```
//! use dpd::prelude::*;
//! use dpd::simulation::Checkpoint;
//! let b = PeriodicBox::<D2>::cubic(6.0)?;
//! let builder = Simulation::builder(b)
//!     .particles(ParticleSet::random_fluid(&b, 4.0, 1.0, 3)?)
//!     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
//!     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?)
//!     .time_step(0.02);
//! let mut whole = builder.clone().build()?;
//! whole.run(40)?;
//!
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("run.chk");
//! let mut first = builder.build()?;
//! first.run(20)?;
//! first.save_checkpoint(&path)?;
//! // The types say what the file must hold; loading checks them.
//! type Fluid = Checkpoint<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>;
//! let mut second = SimulationBuilder::from_checkpoint(Fluid::load(&path)?)
//!     .threads(1)
//!     .build()?;
//! second.run(20)?;
//! assert_eq!(second.current_step(), 40);
//! assert_eq!(second.state_hash(), whole.state_hash());
//! # Ok::<(), dpd::Error>(())
//! ```
//!
//! For periodic checkpoints, save from an observer: with
//! `every(K, observe_fn(|sim, _| sim.save_checkpoint(path)))` in
//! [`run_observed`](Simulation::run_observed), a run that dies loses at most `K` steps, and the
//! file always holds a complete checkpoint (tests/it/checkpoint.rs,
//! `periodic_checkpoints_lose_nothing_when_a_run_fails`).
//!
//! Format version 2 adds the rigid bodies (their shapes and states in body order, the force and
//! torque of the last evaluation, which the bodies' integrator carries like the particles'
//! forces), the tether law (named in the identity), the coupling and the body mass scale.
//! Version 1 files, from before bodies existed, still load, as runs without bodies. Version 3
//! adds the box's shear (its rate and the current Lees-Edwards offset, so that a sheared run
//! resumes bit for bit); the state of an unsheared run is written as in version 2, and version
//! 2 files load as unsheared runs. Version 4 adds the positions at the last neighbor build (and
//! the shear offset then) for integrators whose pair order depends on them
//! ([`Integrator::splits_thermostat`]); version 3 files load without them. A loader reads
//! exactly the versions it knows and names the one it found otherwise.

use std::any::type_name;
use std::io::Write;
use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::builder::{BodyForces, Settings};
use super::{Observer, Simulation, SimulationBuilder};
use crate::body::{BodySet, Coupling, HarmonicTether, Tether};
use crate::boundary::PeriodicBox;
use crate::error::Error;
use crate::force::PairForce;
use crate::integrate::Integrator;
use crate::particles::ParticleSet;
use crate::space::Space;
use crate::thermostat::PairThermostat;

/// The version of the checkpoint format this build writes and reads.
pub const CHECKPOINT_FORMAT_VERSION: u32 = 4;

/// The oldest format version this build reads (version 1, from before bodies existed).
const OLDEST_FORMAT_VERSION: u32 = 1;

/// The first bytes of every checkpoint file.
const MAGIC: &[u8; 8] = b"DPDCHKPT";

/// Magic, version, payload length, checksum.
const HEADER_LEN: usize = 8 + 4 + 8 + 4;

/// The complete state of a simulation between two steps (see the module docs).
///
/// Obtained from [`Simulation::checkpoint`] or [`Checkpoint::load`]; turned back into a
/// simulation by [`SimulationBuilder::from_checkpoint`], which checks it like any other input.
/// The fields may be changed before resuming (a new time step, say); the run then continues
/// from the changed state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound(
    serialize = "F: Serialize, T: Serialize, I: Serialize, B: Serialize",
    deserialize = "F: Deserialize<'de>, T: Deserialize<'de>, I: Deserialize<'de>, B: Deserialize<'de>"
))]
#[non_exhaustive]
pub struct Checkpoint<S: Space, F, T, I, B = HarmonicTether> {
    /// The periodic box.
    pub periodic_box: PeriodicBox<S>,
    /// Positions, velocities and species, in particle-id order.
    pub particles: ParticleSet<S>,
    /// The total force on each particle from the last evaluation, in particle-id order.
    pub forces: Vec<S::Vector>,
    /// The conservative pair force.
    pub force: F,
    /// The thermostat.
    pub thermostat: T,
    /// The integrator.
    pub integrator: I,
    /// The time step `dt` (DPD time units).
    pub time_step: f64,
    /// The number of steps taken.
    pub step: u64,
    /// The seed of the pair noise.
    pub seed: u64,
    /// The Verlet-list skin (DPD length units).
    pub neighbor_skin: f64,
    /// The mass of each species.
    pub species_masses: Vec<f64>,
    /// The rigid bodies, in body order (none for a plain fluid).
    pub bodies: BodySet<S>,
    /// The force on each body from the last evaluation.
    pub body_forces: Vec<S::Vector>,
    /// The torque on each body from the last evaluation.
    pub body_torques: Vec<S::Angular>,
    /// The constituents' tether law.
    pub tether: B,
    /// What drives the bodies.
    pub coupling: Coupling,
    /// The bodies' mass and inertia as multiples of their constituents'.
    pub body_mass_scale: f64,
    /// Whether the constituents of one body interact with each other.
    pub interactions_within_bodies: bool,
    /// The positions at the last neighbor build, in particle-id order, for an integrator that
    /// splits the thermostat off ([`Integrator::splits_thermostat`]): the order in which it
    /// updates the pairs follows from them. Empty for the other integrators, whose
    /// trajectories do not depend on it.
    #[serde(default)]
    pub neighbor_reference: Vec<S::Vector>,
    /// The box's shear offset at the last neighbor build (DPD length units; with
    /// `neighbor_reference`).
    #[serde(default)]
    pub neighbor_reference_offset: f64,
}

/// A version 1 checkpoint: the state before bodies existed.
#[derive(Deserialize)]
#[serde(bound(deserialize = "F: Deserialize<'de>, T: Deserialize<'de>, I: Deserialize<'de>"))]
struct CheckpointV1<S: Space, F, T, I> {
    periodic_box: PeriodicBox<S>,
    particles: ParticleSet<S>,
    forces: Vec<S::Vector>,
    force: F,
    thermostat: T,
    integrator: I,
    time_step: f64,
    step: u64,
    seed: u64,
    neighbor_skin: f64,
    species_masses: Vec<f64>,
}

/// What a checkpoint is of, decoded and checked before the state so that loading it as the
/// wrong kind of simulation fails with a clear reason instead of garbage.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct Identity {
    dimension: u32,
    force: String,
    thermostat: String,
    integrator: String,
    /// Absent in version 1, which had no bodies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tether: Option<String>,
}

impl Identity {
    fn of<S: Space, F, T, I, B>() -> Self {
        Self {
            dimension: S::DIM as u32,
            force: type_name::<F>().to_string(),
            thermostat: type_name::<T>().to_string(),
            integrator: type_name::<I>().to_string(),
            tether: Some(type_name::<B>().to_string()),
        }
    }

    /// Why a checkpoint of `self` cannot be loaded as `expected`, if it cannot.
    fn mismatch(&self, expected: &Self) -> Option<String> {
        if self.dimension != expected.dimension {
            return Some(format!(
                "the checkpoint is of a {}D simulation, loaded as {}D",
                self.dimension, expected.dimension
            ));
        }
        [
            ("force", &self.force, &expected.force),
            ("thermostat", &self.thermostat, &expected.thermostat),
            ("integrator", &self.integrator, &expected.integrator),
            (
                "tether",
                self.tether.as_ref().unwrap_or(&String::new()),
                expected.tether.as_ref().unwrap_or(&String::new()),
            ),
        ]
        .into_iter()
        .find(|(_, found, wanted)| found != wanted)
        .map(|(part, found, wanted)| {
            format!("the checkpoint's {part} is `{found}`, loaded as `{wanted}`")
        })
    }
}

impl<S: Space, F: Serialize, T: Serialize, I: Serialize, B: Serialize> Checkpoint<S, F, T, I, B> {
    /// Writes the checkpoint to `path` atomically: to a temporary file in the same directory,
    /// flushed and synced to disk, then renamed over `path` (and the directory synced), so that
    /// `path` holds either the old file or the complete new one, whatever happens meanwhile.
    ///
    /// # Errors
    /// [`Error::Io`] when the file cannot be written; [`Error::FileFormat`] when a part does
    /// not serialise.
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        let bytes = self.to_bytes().map_err(|e| Error::file_format(path, e))?;
        let io = |e: std::io::Error| Error::io(path, e);
        let directory = match path.parent() {
            Some(parent) if !parent.as_os_str().is_empty() => parent,
            _ => Path::new("."),
        };
        let mut temporary = tempfile::Builder::new();
        temporary.prefix(".dpd-checkpoint");
        // An ordinary file, readable as the umask allows (tempfile's default, for secrets, is
        // readable by its owner only).
        #[cfg(unix)]
        temporary.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
        let mut file = temporary.tempfile_in(directory).map_err(io)?;
        file.write_all(&bytes).map_err(io)?;
        file.flush().map_err(io)?;
        file.as_file().sync_all().map_err(io)?;
        file.persist(path).map_err(|e| io(e.error))?;
        // The rename is durable once the directory entry is; only Unix can sync a directory.
        #[cfg(unix)]
        std::fs::File::open(directory)
            .and_then(|d| d.sync_all())
            .map_err(io)?;
        Ok(())
    }

    /// Writes the checkpoint, in the file format, to `writer` (not atomically: use
    /// [`save`](Self::save) for files).
    ///
    /// # Errors
    /// The writer's error, or [`std::io::ErrorKind::InvalidData`] when a part does not
    /// serialise.
    pub fn write_to(&self, mut writer: impl Write) -> std::io::Result<()> {
        let bytes = self
            .to_bytes()
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))?;
        writer.write_all(&bytes)
    }

    fn to_bytes(&self) -> Result<Vec<u8>, String> {
        let encode_error =
            |e: rmp_serde::encode::Error| format!("cannot encode the checkpoint: {e}");
        let mut payload =
            rmp_serde::to_vec(&Identity::of::<S, F, T, I, B>()).map_err(encode_error)?;
        payload.extend(rmp_serde::to_vec(self).map_err(encode_error)?);
        let mut bytes = Vec::with_capacity(HEADER_LEN + payload.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&CHECKPOINT_FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        bytes.extend(payload);
        Ok(bytes)
    }
}

impl<S: Space, F, T, I, B> Checkpoint<S, F, T, I, B>
where
    F: DeserializeOwned,
    T: DeserializeOwned,
    I: DeserializeOwned,
    B: DeserializeOwned + Default,
{
    /// Reads a checkpoint written by [`save`](Self::save) or [`write_to`](Self::write_to) for
    /// the same dimension and physics types.
    ///
    /// # Errors
    /// [`Error::Io`] when the file cannot be read; [`Error::FileFormat`] naming the reason when
    /// it is not a checkpoint (wrong magic), has another format version, is truncated or
    /// corrupt (checksum), is of another dimension or other force, thermostat or integrator
    /// types, or does not decode (including a part that fails its constructor's checks).
    pub fn load(path: &Path) -> Result<Self, Error> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Self::from_bytes(&bytes).map_err(|reason| Error::file_format(path, reason))
    }

    /// Decodes a whole file, or says why it cannot be.
    fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        let magic = &bytes[..bytes.len().min(MAGIC.len())];
        if magic != &MAGIC[..magic.len()] {
            return Err("not a dpd checkpoint (wrong magic string)".into());
        }
        let Some((header, payload)) = bytes.split_first_chunk::<HEADER_LEN>() else {
            return Err(format!(
                "truncated: {} bytes, shorter than the {HEADER_LEN}-byte header",
                bytes.len()
            ));
        };
        let version = u32::from_le_bytes(field(header, 8));
        let announced = u64::from_le_bytes(field(header, 12));
        let checksum = u32::from_le_bytes(field(header, 20));
        if !(OLDEST_FORMAT_VERSION..=CHECKPOINT_FORMAT_VERSION).contains(&version) {
            let by = if version > CHECKPOINT_FORMAT_VERSION {
                "a newer"
            } else {
                "an older"
            };
            return Err(format!(
                "checkpoint format version {version}, written by {by} version of dpd; this one \
                 reads versions {OLDEST_FORMAT_VERSION} to {CHECKPOINT_FORMAT_VERSION}"
            ));
        }
        if (payload.len() as u64) < announced {
            return Err(format!(
                "truncated: the header announces {announced} payload bytes, the file has {}",
                payload.len()
            ));
        }
        if payload.len() as u64 > announced {
            return Err(format!(
                "{} unexpected bytes after the {announced}-byte payload",
                payload.len() as u64 - announced
            ));
        }
        let computed = crc32fast::hash(payload);
        if computed != checksum {
            return Err(format!(
                "corrupt: checksum mismatch (stored crc32 {checksum:08x}, computed {computed:08x})"
            ));
        }
        let decode_error =
            |e: rmp_serde::decode::Error| format!("the payload does not decode: {e}");
        let mut rest = payload;
        let mut identity: Identity = rmp_serde::from_read(&mut rest).map_err(decode_error)?;
        let expected = Identity::of::<S, F, T, I, B>();
        if version == 1 {
            // No bodies then, so any tether law will do.
            identity.tether.clone_from(&expected.tether);
        }
        if let Some(reason) = identity.mismatch(&expected) {
            return Err(reason);
        }
        let checkpoint: Self = if version == 1 {
            let old: CheckpointV1<S, F, T, I> =
                rmp_serde::from_read(&mut rest).map_err(decode_error)?;
            Self::from_version_1(old)
        } else {
            rmp_serde::from_read(&mut rest).map_err(decode_error)?
        };
        if !rest.is_empty() {
            return Err(format!(
                "the payload has {} bytes after the state",
                rest.len()
            ));
        }
        Ok(checkpoint)
    }
}

impl<S: Space, F, T, I, B: Default> Checkpoint<S, F, T, I, B> {
    /// A version 1 checkpoint as one of a run without bodies.
    fn from_version_1(old: CheckpointV1<S, F, T, I>) -> Self {
        Self {
            periodic_box: old.periodic_box,
            particles: old.particles,
            forces: old.forces,
            force: old.force,
            thermostat: old.thermostat,
            integrator: old.integrator,
            time_step: old.time_step,
            step: old.step,
            seed: old.seed,
            neighbor_skin: old.neighbor_skin,
            species_masses: old.species_masses,
            bodies: BodySet::default(),
            body_forces: Vec::new(),
            body_torques: Vec::new(),
            tether: B::default(),
            coupling: Coupling::default(),
            body_mass_scale: 1.0,
            interactions_within_bodies: true,
            neighbor_reference: Vec::new(),
            neighbor_reference_offset: 0.0,
        }
    }
}

/// The `N` header bytes from `at`.
fn field<const N: usize>(header: &[u8; HEADER_LEN], at: usize) -> [u8; N] {
    std::array::from_fn(|k| header[at + k])
}

impl<S: Space, F: Clone, T: Clone, I: Clone + Integrator, B: Clone> Simulation<S, F, T, I, B> {
    /// The complete current state (see [`Checkpoint`]).
    pub fn checkpoint(&self) -> Checkpoint<S, F, T, I, B> {
        let p = &self.particles;
        let by_id = |array: &[S::Vector]| (0..p.len()).map(|id| array[p.slot_of(id)]).collect();
        let particles = ParticleSet {
            positions: by_id(&p.positions),
            velocities: by_id(&p.velocities),
            species: (0..p.len()).map(|id| p.species[p.slot_of(id)]).collect(),
        };
        let neighbor_reference = if self.integrator.splits_thermostat() {
            (0..p.len())
                .map(|id| self.neighbors.reference(p.slot_of(id)))
                .collect()
        } else {
            Vec::new()
        };
        self.checkpoint_with(particles, by_id(&p.forces), neighbor_reference)
    }

    /// The checkpoint of this simulation's box, parts, step and bodies, with `particles`,
    /// their `forces` and `neighbor_reference` in id order: its own, or those a decomposed
    /// run gathered.
    pub(crate) fn checkpoint_with(
        &self,
        particles: ParticleSet<S>,
        forces: Vec<S::Vector>,
        neighbor_reference: Vec<S::Vector>,
    ) -> Checkpoint<S, F, T, I, B> {
        Checkpoint {
            periodic_box: self.periodic_box,
            particles,
            forces,
            force: self.force.clone(),
            thermostat: self.thermostat.clone(),
            integrator: self.integrator.clone(),
            time_step: self.dt,
            step: self.step,
            seed: self.noise.seed(),
            neighbor_skin: self.neighbors.skin(),
            species_masses: self.masses.clone(),
            bodies: self.bodies.to_set(),
            body_forces: self.bodies.forces.clone(),
            body_torques: self.bodies.torques.clone(),
            tether: self.tether.clone(),
            coupling: self.bodies.coupling(),
            body_mass_scale: self.bodies.mass_scale(),
            interactions_within_bodies: self.bodies.interact_within(),
            neighbor_reference,
            neighbor_reference_offset: self.neighbors.reference_box().shear_offset(),
        }
    }

    /// Saves [`checkpoint`](Self::checkpoint) to `path` atomically ([`Checkpoint::save`]).
    ///
    /// # Errors
    /// As [`Checkpoint::save`].
    pub fn save_checkpoint(&self, path: &Path) -> Result<(), Error>
    where
        F: Serialize,
        T: Serialize,
        I: Serialize,
        B: Serialize,
    {
        self.checkpoint().save(path)
    }
}

impl<S, F, T, I, B> Simulation<S, F, T, I, B>
where
    S: Space,
    F: PairForce + Clone + Serialize,
    T: PairThermostat + Clone + Serialize,
    I: Integrator + Clone + Serialize,
    B: Tether + Clone + Serialize,
{
    /// As [`run_observed`](Self::run_observed), saving a checkpoint to `path`
    /// ([`save_checkpoint`](Self::save_checkpoint)) after every step that is a multiple of
    /// `interval` (counted from the simulation's start, so a resumed run keeps the grid), once
    /// the observer has seen that step and flushed. A run that fails leaves the checkpoint of
    /// the last multiple before the failure, from which it resumes bit for bit.
    ///
    /// ```
    /// use dpd::prelude::*;
    /// use dpd::simulation::{Checkpoint, observe_fn};
    /// let b = PeriodicBox::<D2>::cubic(5.0)?;
    /// let mut sim = Simulation::builder(b)
    ///     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1)?)
    ///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
    ///     .time_step(0.01)
    ///     .build()?;
    /// let dir = tempfile::tempdir().unwrap();
    /// let path = dir.path().join("run.chk");
    /// let mut nothing = observe_fn(|_, _| Ok(()));
    /// sim.run_checkpointed(25, 10, &path, &mut nothing)?;
    /// let saved = Checkpoint::<D2, SoftRepulsion, NoThermostat, VelocityVerlet>::load(&path)?;
    /// assert_eq!((saved.step, sim.current_step()), (20, 25));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NotPositive`] for an interval of zero; as `run_observed`; as
    /// [`Checkpoint::save`].
    pub fn run_checkpointed<O>(
        &mut self,
        steps: u64,
        interval: u64,
        path: &Path,
        observer: &mut O,
    ) -> Result<(), Error>
    where
        O: Observer<S> + Send + ?Sized,
    {
        for (leg, save) in checkpoint_legs(self.step, steps, interval)? {
            self.run_observed(leg, observer)?;
            if save {
                self.save_checkpoint(path)?;
            }
        }
        Ok(())
    }
}

/// The legs of a run of `steps` steps from step `start` that saves a checkpoint after every
/// multiple of `interval`: the steps of each leg, and whether a checkpoint follows it.
pub(super) fn checkpoint_legs(
    start: u64,
    steps: u64,
    interval: u64,
) -> Result<impl Iterator<Item = (u64, bool)>, Error> {
    if interval == 0 {
        return Err(Error::NotPositive {
            name: "checkpoint interval (steps)",
            value: 0.0,
        });
    }
    let end = start.saturating_add(steps);
    let mut step = start;
    Ok(std::iter::from_fn(move || {
        let next = (step / interval + 1).saturating_mul(interval).min(end);
        let leg = (step < end).then(|| (next - step, next.is_multiple_of(interval)));
        step = next;
        leg
    }))
}

impl<S: Space, F, T, I, B> Simulation<S, F, T, I, B> {
    /// Puts the forces of a checkpoint (`forces` in id order, of `particles` particles, and
    /// the bodies' forces and torques) into the particles' current slots and the bodies, and
    /// says whether it did: without them, or with the particles' alone for a run with bodies,
    /// the forces are to be computed.
    pub(super) fn restore_forces(
        &mut self,
        forces: Option<&[S::Vector]>,
        body_forces: Option<&BodyForces<S>>,
        particles: usize,
    ) -> Result<bool, Error> {
        let forces = match (forces, body_forces) {
            (Some(forces), Some((body_forces, torques))) => {
                self.bodies.restore_forces(body_forces, torques)?;
                forces
            }
            (Some(forces), None) if self.bodies.is_empty() => forces,
            _ => return Ok(false),
        };
        if forces.len() != particles {
            return Err(Error::LengthMismatch {
                name: "forces",
                got: forces.len(),
                expected: particles,
            });
        }
        if let Some(&bad) = forces.iter().find(|&&f| !S::is_finite(f)) {
            let axis = (0..S::DIM).find(|&a| !bad[a].is_finite()).unwrap_or(0);
            return Err(Error::NotFinite {
                name: "checkpoint force",
                value: bad[axis],
            });
        }
        self.particles.set_forces_by_id(forces);
        Ok(true)
    }
}

impl<S: Space, F, T, I, B> SimulationBuilder<S, F, T, I, B> {
    /// A builder that continues the run saved in `checkpoint`: its particles, forces, step,
    /// physics, time step, seed, skin and masses. The thread count may still be chosen (the
    /// trajectory does not depend on it), and [`build`](Self::build) checks everything as for
    /// a new run.
    pub fn from_checkpoint(checkpoint: Checkpoint<S, F, T, I, B>) -> Self {
        let settings = Settings {
            particles: Some(checkpoint.particles),
            dt: Some(checkpoint.time_step),
            seed: checkpoint.seed,
            skin: Some(checkpoint.neighbor_skin),
            masses: checkpoint.species_masses,
            step: checkpoint.step,
            forces: Some(checkpoint.forces),
            bodies: Some(checkpoint.bodies),
            coupling: checkpoint.coupling,
            body_mass_scale: checkpoint.body_mass_scale,
            interactions_within_bodies: checkpoint.interactions_within_bodies,
            body_forces: Some((checkpoint.body_forces, checkpoint.body_torques)),
            neighbor_reference: (!checkpoint.neighbor_reference.is_empty()).then_some((
                checkpoint.neighbor_reference,
                checkpoint.neighbor_reference_offset,
            )),
            ..Settings::new(checkpoint.periodic_box)
        };
        Self {
            settings,
            force: checkpoint.force,
            thermostat: checkpoint.thermostat,
            integrator: checkpoint.integrator,
            tether: checkpoint.tether,
        }
    }
}
