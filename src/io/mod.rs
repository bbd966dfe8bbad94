//! Files: trajectories written during a run and read back, and logs of observables.
//!
//! | file | write | read |
//! |---|---|---|
//! | extended XYZ trajectory ([`xyz`]; OVITO, ASE) | [`XyzWriter`] | [`XyzReader`] |
//! | LAMMPS text dump ([`lammps_dump`]; OVITO, VMD) | [`LammpsDumpWriter`] | [`LammpsDumpReader`] |
//! | thermo log: step, time, `kT`, pressure tensor, energies (CSV) | [`ThermoLog`] | pandas, numpy |
//!
//! With rigid bodies, both trajectories also say which body each particle belongs to (see
//! [Colloids](#colloids)).
//!
//! Every writer is also an [`Observer`](crate::simulation::Observer), so that
//! [`Simulation::run_observed`](crate::Simulation::run_observed) writes it on the steps [`every`](crate::simulation::every)
//! selects. Trajectories are written in particle-id order whatever the engine's internal
//! (cell-sorted) order, with every number in the shortest decimal form that reads back as the
//! same `f64` (Rust's `{:?}`), so that reading a frame back gives the state bit for bit; the
//! readers accept rows in any id order. A [`Frame`] read back holds a [`ParticleSet`] from which
//! a new simulation can start.
//!
//! When data reaches the disk: writers buffer one record (a frame, a CSV row) and hand it to
//! the operating system when it is complete, so a run that is killed or fails loses at most
//! the record being written; nothing is synced to the device (the operating system writes it
//! out within seconds). An error writing a file is [`Error::Io`] naming the file; a file that
//! cannot be read is [`Error::FileFormat`] naming the file and the line.
//!
//! ```
//! use dpd::io::{XyzReader, XyzWriter};
//! use dpd::prelude::*;
//! use dpd::simulation::every;
//! let b = PeriodicBox::<D3>::cubic(4.0)?;
//! let mut sim = Simulation::builder(b)
//!     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 7)?)
//!     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
//!     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(2.0)?)?)
//!     .time_step(0.04)
//!     .build()?;
//! let path = std::env::temp_dir().join(format!("dpd-io-doc-{}.xyz", std::process::id()));
//! let mut trajectory = every(10, XyzWriter::create(&path)?)?;
//! sim.run_observed(50, &mut trajectory)?;
//! drop(trajectory);
//! let frames = XyzReader::<D3>::open(&path)?.collect::<Result<Vec<_>, _>>()?;
//! assert_eq!(frames.len(), 5);
//! assert_eq!(frames[4].step, 50);
//! assert_eq!(frames[4].particles.len(), 192);
//! # std::fs::remove_file(&path).ok();
//! # Ok::<(), dpd::Error>(())
//! ```
//!
//! # Colloids
//!
//! For a simulation with rigid bodies ([`crate::body`]), both trajectory formats have one more
//! per-particle column, the *molecule id*: 0 for a solvent particle, `k + 1` for a constituent
//! of body `k` (the LAMMPS convention, in which molecule 0 is no molecule). It is the column
//! `molecule:I:1` at the end of the extended XYZ `Properties` and the column `mol` after `id`
//! in a LAMMPS dump; OVITO reads both as its `Molecule Identifier` property (colour by it,
//! select a colloid with `MoleculeIdentifier == 3`), ASE gives the XYZ column as the integer
//! array `molecule`. A solvent-only run writes neither column, so its files are exactly what
//! they were before bodies existed. The readers read the column when it is there and give it
//! back as [`Frame::molecules`] in id order ([`Frame::body_of`] turns it back into body
//! indices):
//!
//! ```
//! use dpd::body::{BodyShape, Suspension};
//! use dpd::io::{Frame, LammpsDumpReader, LammpsDumpWriter, XyzReader, XyzWriter};
//! use dpd::prelude::*;
//! let b = PeriodicBox::<D2>::cubic(6.0)?;
//! let disc = BodyShape::<D2>::paper_disc(4, 3.0)?;
//! let suspension = Suspension::builder(b, disc, 3.0).colloids(3).cutoff(1.0).seed(2).build()?;
//! let mut sim = Simulation::builder(b)
//!     .particles(suspension.particles)
//!     .bodies(suspension.bodies)
//!     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
//!     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?)
//!     .time_step(0.01)
//!     .build()?;
//! sim.run(10)?;
//! let mut xyz = XyzWriter::new(Vec::new(), "memory");
//! xyz.write_simulation(&sim)?;
//! let xyz = xyz.into_inner()?;
//! let text = std::str::from_utf8(&xyz).unwrap();
//! assert!(text.contains("Properties=species:S:1:pos:R:3:velo:R:3:id:I:1:Z:I:1:molecule:I:1 "));
//! let mut dump = LammpsDumpWriter::new(Vec::new(), "memory");
//! dump.write_simulation(&sim)?;
//! let dump = dump.into_inner()?;
//! assert!(std::str::from_utf8(&dump).unwrap().contains("ITEM: ATOMS id mol type x y"));
//!
//! let frame = XyzReader::<D2, _>::new(xyz.as_slice(), "memory").read_frame()?.unwrap();
//! assert_eq!(frame, Frame::of(&sim));
//! let molecules = frame.molecules.as_deref().unwrap();
//! // Body 1's constituents are particles 4..8 (molecule 2); the solvent follows (molecule 0).
//! assert_eq!(molecules[..9], [1, 1, 1, 1, 2, 2, 2, 2, 3]);
//! assert_eq!(molecules[12..], vec![0; 108 - 12]);
//! assert_eq!(frame.body_of(5), sim.bodies().body_of(5));
//! let again = LammpsDumpReader::<D2, _>::new(dump.as_slice(), "memory").read_frame()?.unwrap();
//! assert_eq!(again, frame);
//! # Ok::<(), dpd::Error>(())
//! ```

pub mod lammps_dump;
mod thermo;
pub mod xyz;

pub use lammps_dump::{LammpsDumpReader, LammpsDumpWriter};
pub use thermo::ThermoLog;
pub use xyz::{SpeciesNames, XyzReader, XyzWriter};

use crate::body::Bodies;
use crate::boundary::PeriodicBox;
use crate::error::Error;
use crate::particles::ParticleSet;
use crate::simulation::View;
use crate::space::Space;
use std::fmt::Display;
use std::io::{BufRead, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// One frame of a trajectory: the particles in id order (particle `k` has id `k`), the box, the
/// time and, for a run with rigid bodies, which body each particle belongs to.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame<S: Space> {
    /// The number of steps taken since the start of the run.
    pub step: u64,
    /// The simulated time (DPD time units).
    pub time: f64,
    /// The periodic box.
    pub periodic_box: PeriodicBox<S>,
    /// Positions, velocities and species in id order: a simulation built from them starts
    /// where the frame was taken (with the same step count, set separately).
    pub particles: ParticleSet<S>,
    /// The molecule id of each particle, in id order: 0 for a solvent particle, `k + 1` for a
    /// constituent of body `k` (the LAMMPS convention; see [`body_of`](Self::body_of)). `None`
    /// for a run without bodies, and for a file without the column; the writers write the
    /// column (`molecule` in extended XYZ, `mol` in a LAMMPS dump) exactly when it is `Some`.
    pub molecules: Option<Vec<u32>>,
}

impl<S: Space> Frame<S> {
    /// The state of `sim` now, in particle-id order; [`molecules`](Self::molecules) is `Some`
    /// when the simulation has bodies.
    pub fn of(sim: &dyn View<S>) -> Self {
        let p = sim.particles();
        let by_id =
            |array: &[S::Vector]| p.slot_of_id().iter().map(|&k| array[k as usize]).collect();
        let particles = ParticleSet {
            positions: by_id(p.positions()),
            velocities: by_id(p.velocities()),
            species: p
                .slot_of_id()
                .iter()
                .map(|&k| p.species()[k as usize])
                .collect(),
        };
        Self {
            step: sim.current_step(),
            time: sim.time(),
            periodic_box: *sim.periodic_box(),
            particles,
            molecules: molecule_ids(sim.bodies(), p.len()),
        }
    }

    /// The body that particle `id` belongs to (`molecule id - 1`), as
    /// [`Bodies::body_of`] says for the simulation: `None` for a solvent particle (molecule
    /// id 0), an id outside the frame, or a frame without molecule ids.
    ///
    /// ```
    /// use dpd::io::Frame;
    /// use dpd::prelude::*;
    /// let b = PeriodicBox::<D2>::cubic(2.0)?;
    /// let frame = Frame {
    ///     step: 0,
    ///     time: 0.0,
    ///     periodic_box: b,
    ///     particles: ParticleSet::random_fluid(&b, 1.0, 1.0, 1)?,
    ///     molecules: Some(vec![1, 1, 0, 2]),
    /// };
    /// assert_eq!(frame.body_of(1), Some(0));
    /// assert_eq!(frame.body_of(2), None);
    /// assert_eq!(frame.body_of(3), Some(1));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn body_of(&self, id: u32) -> Option<usize> {
        let molecule = *self.molecules.as_ref()?.get(id as usize)?;
        (molecule > 0).then(|| molecule as usize - 1)
    }
}

/// The molecule id of each of `count` particle ids, or `None` without bodies.
fn molecule_ids<S: Space>(bodies: &Bodies<S>, count: usize) -> Option<Vec<u32>> {
    (!bodies.is_empty()).then(|| {
        (0..count as u32)
            .map(|id| molecule_of(bodies, id))
            .collect()
    })
}

/// The molecule id of particle `id`: 0 for the solvent, `k + 1` for a constituent of body `k`
/// (at most `u32::MAX` particles, each body with at least one, so `k + 1` fits).
fn molecule_of<S: Space>(bodies: &Bodies<S>, id: u32) -> u32 {
    bodies.body_of(id).map_or(0, |k| k as u32 + 1)
}

/// The text of one trajectory frame in a file format.
pub(crate) trait FrameText {
    /// Writes the frame of `rows` to `out`. A failure that is not the writer's (a species
    /// without a name) is an [`Error`] wrapped in the `std::io::Error`.
    fn write_frame<S: Space>(
        &self,
        out: &mut impl Write,
        rows: &Rows<'_, S>,
    ) -> std::io::Result<()>;
}

/// What the trajectory writers share: the buffered destination and its path for error
/// messages.
#[derive(Debug)]
pub(crate) struct FrameOutput<W: Write> {
    out: BufWriter<W>,
    path: PathBuf,
}

impl<W: Write> FrameOutput<W> {
    pub(crate) fn new(out: W, path: PathBuf) -> Self {
        Self {
            out: BufWriter::new(out),
            path,
        }
    }

    /// Writes `frame` as `text` and hands it to the operating system.
    pub(crate) fn frame<S: Space>(
        &mut self,
        frame: &Frame<S>,
        text: &impl FrameText,
    ) -> Result<(), Error> {
        if let Some(molecules) = &frame.molecules
            && molecules.len() != frame.particles.len()
        {
            return Err(Error::LengthMismatch {
                name: "frame molecule ids",
                got: molecules.len(),
                expected: frame.particles.len(),
            });
        }
        let rows = Rows::of_frame(frame);
        let written = text.write_frame(&mut self.out, &rows);
        self.finish(written)
    }

    /// Writes the current state of `sim` as `text` and hands it to the operating system.
    pub(crate) fn simulation<S: Space>(
        &mut self,
        sim: &dyn View<S>,
        text: &impl FrameText,
    ) -> Result<(), Error> {
        let rows = Rows::of_simulation(sim);
        let written = text.write_frame(&mut self.out, &rows);
        self.finish(written)
    }

    pub(crate) fn flush(&mut self) -> Result<(), Error> {
        let flushed = self.out.flush();
        self.finish(flushed)
    }

    pub(crate) fn into_inner(self) -> Result<W, Error> {
        let path = self.path;
        self.out
            .into_inner()
            .map_err(|e| Error::io(&path, e.into_error()))
    }

    fn finish(&mut self, written: std::io::Result<()>) -> Result<(), Error> {
        written.and_then(|()| self.out.flush()).map_err(|e| {
            match e.get_ref().and_then(|inner| inner.downcast_ref::<Error>()) {
                Some(inner) => inner.clone(),
                None => Error::io(&self.path, e),
            }
        })
    }
}

/// The rows of a frame in id order, whatever order the arrays are in: what the writers write.
pub(crate) struct Rows<'a, S: Space> {
    pub(crate) step: u64,
    pub(crate) time: f64,
    pub(crate) periodic_box: &'a PeriodicBox<S>,
    positions: &'a [S::Vector],
    velocities: &'a [S::Vector],
    species: &'a [u32],
    /// The array slot of each id (the simulation's table); `None` when the arrays are in id
    /// order.
    slot_of_id: Option<&'a [u32]>,
    /// Where the molecule ids come from; `None` writes no molecule column.
    molecules: Option<Molecules<'a, S>>,
}

/// The molecule ids of [`Rows`]: a frame's, in id order, or a running simulation's bodies.
enum Molecules<'a, S: Space> {
    ById(&'a [u32]),
    Bodies(&'a Bodies<S>),
}

/// A row: id, species, position, velocity.
pub(crate) type Row<S> = (u32, u32, <S as Space>::Vector, <S as Space>::Vector);

impl<'a, S: Space> Rows<'a, S> {
    /// The rows of a frame (already in id order).
    pub(crate) fn of_frame(frame: &'a Frame<S>) -> Self {
        let p = &frame.particles;
        Self {
            step: frame.step,
            time: frame.time,
            periodic_box: &frame.periodic_box,
            positions: &p.positions,
            velocities: &p.velocities,
            species: &p.species,
            slot_of_id: None,
            molecules: frame.molecules.as_deref().map(Molecules::ById),
        }
    }

    /// The rows of a running simulation (in cell order, read through its id-to-slot table).
    pub(crate) fn of_simulation(sim: &'a dyn View<S>) -> Self {
        let p = sim.particles();
        Self {
            step: sim.current_step(),
            time: sim.time(),
            periodic_box: sim.periodic_box(),
            positions: p.positions(),
            velocities: p.velocities(),
            species: p.species(),
            slot_of_id: Some(p.slot_of_id()),
            molecules: (!sim.bodies().is_empty()).then_some(Molecules::Bodies(sim.bodies())),
        }
    }

    /// Whether the rows have molecule ids (the frame's, or a simulation with bodies).
    pub(crate) fn has_molecules(&self) -> bool {
        self.molecules.is_some()
    }

    /// The molecule id of particle `id` (see [`Frame::molecules`]), if the rows have them.
    pub(crate) fn molecule(&self, id: u32) -> Option<u32> {
        match self.molecules.as_ref()? {
            Molecules::ById(ids) => Some(ids[id as usize]),
            Molecules::Bodies(bodies) => Some(molecule_of(bodies, id)),
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.positions.len()
    }

    /// `(id, species, position, velocity)` in id order.
    pub(crate) fn iter(&self) -> impl Iterator<Item = Row<S>> + '_ {
        (0..self.len()).map(|id| {
            let slot = self.slot_of_id.map_or(id, |table| table[id] as usize);
            (
                id as u32,
                self.species[slot],
                self.positions[slot],
                self.velocities[slot],
            )
        })
    }
}

/// The three cell vectors of a box, as 3D vectors (a 2D box gets a third vector of unit length
/// along z). A Lees-Edwards box has its orthogonal vectors: the shear offset is no tilt.
pub(crate) fn cell_vectors<S: Space>(periodic_box: &PeriodicBox<S>) -> [[f64; 3]; 3] {
    let edges = periodic_box.edges();
    let mut cell = [[0.0; 3]; 3];
    for (axis, vector) in cell.iter_mut().enumerate() {
        vector[axis] = if axis < S::DIM { edges[axis] } else { 1.0 };
    }
    cell
}

/// Rows read from a file, collected in id order: each id must come exactly once.
pub(crate) struct IdOrderedRows<S: Space> {
    particles: ParticleSet<S>,
    /// The molecule ids, when the file has the column.
    molecules: Option<Vec<u32>>,
    seen: Vec<bool>,
}

impl<S: Space> IdOrderedRows<S> {
    /// Room for `count` rows, with a molecule id each if `molecules`.
    pub(crate) fn new(count: usize, molecules: bool) -> Self {
        Self {
            particles: ParticleSet {
                positions: vec![S::zero(); count],
                velocities: vec![S::zero(); count],
                species: vec![0; count],
            },
            molecules: molecules.then(|| vec![0; count]),
            seen: vec![false; count],
        }
    }

    /// Puts the particle with `id` (counted from 0) in its place, with its molecule id (0 when
    /// the file has none for it).
    pub(crate) fn insert(
        &mut self,
        line: &Line<'_>,
        row: Row<S>,
        molecule: Option<u32>,
    ) -> Result<(), Error> {
        let (id, species, position, velocity) = row;
        let count = self.seen.len();
        let k = id as usize;
        match self.seen.get_mut(k) {
            None => Err(line.error(format!(
                "particle id {id} is outside the frame's {count} particles"
            ))),
            Some(true) => Err(line.error(format!("particle id {id} appears twice"))),
            Some(seen) => {
                *seen = true;
                self.particles.positions[k] = position;
                self.particles.velocities[k] = velocity;
                self.particles.species[k] = species;
                if let Some(molecules) = &mut self.molecules {
                    molecules[k] = molecule.unwrap_or(0);
                }
                Ok(())
            }
        }
    }

    /// The particles and their molecule ids, in id order.
    pub(crate) fn finish(self) -> (ParticleSet<S>, Option<Vec<u32>>) {
        (self.particles, self.molecules)
    }
}

/// A text file read line by line, counting lines for the error messages.
#[derive(Debug)]
pub(crate) struct Lines<R> {
    reader: R,
    path: PathBuf,
    buffer: String,
    number: u64,
}

/// One line of a file, with where it is.
pub(crate) struct Line<'a> {
    pub(crate) text: &'a str,
    number: u64,
    path: &'a Path,
}

impl<R: BufRead> Lines<R> {
    pub(crate) fn new(reader: R, path: PathBuf) -> Self {
        Self {
            reader,
            path,
            buffer: String::new(),
            number: 0,
        }
    }

    /// The next line without its line ending, or `None` at the end of the file.
    pub(crate) fn next(&mut self) -> Result<Option<Line<'_>>, Error> {
        Ok(if self.advance()? {
            Some(self.current())
        } else {
            None
        })
    }

    /// The next line, which must exist: `expected` says what it should hold.
    pub(crate) fn expect(&mut self, expected: impl Display) -> Result<Line<'_>, Error> {
        if self.advance()? {
            Ok(self.current())
        } else {
            Err(Error::file_format(
                &self.path,
                format!(
                    "line {}: the file ends inside a frame, where {expected} was expected",
                    self.number + 1
                ),
            ))
        }
    }

    /// Reads the next line into the buffer; `false` at the end of the file.
    fn advance(&mut self) -> Result<bool, Error> {
        self.buffer.clear();
        let read = self.reader.read_line(&mut self.buffer).map_err(|e| {
            if e.kind() == std::io::ErrorKind::InvalidData {
                Error::file_format(
                    &self.path,
                    format!("line {}: not UTF-8 text", self.number + 1),
                )
            } else {
                Error::io(&self.path, e)
            }
        })?;
        if read > 0 {
            self.number += 1;
        }
        Ok(read > 0)
    }

    fn current(&self) -> Line<'_> {
        Line {
            text: self.buffer.trim_end_matches(['\n', '\r']),
            number: self.number,
            path: &self.path,
        }
    }
}

impl Line<'_> {
    /// A [`Error::FileFormat`] about this line.
    pub(crate) fn error(&self, reason: impl Display) -> Error {
        Error::file_format(self.path, format!("line {}: {reason}", self.number))
    }

    /// `token` read as a `T`; `what` names it in the error.
    pub(crate) fn parse<T: FromStr>(&self, token: &str, what: &str) -> Result<T, Error> {
        token
            .parse()
            .map_err(|_| self.error(format!("cannot read {what} from '{token}'")))
    }

    /// The whitespace-separated fields, exactly `count` of them.
    pub(crate) fn fields(&self, count: usize, what: &str) -> Result<Vec<&str>, Error> {
        let fields: Vec<&str> = self.text.split_whitespace().collect();
        if fields.len() == count {
            Ok(fields)
        } else {
            Err(self.error(format!(
                "expected {count} fields ({what}), found {}",
                fields.len()
            )))
        }
    }
}

/// Opens `path` for reading, buffered.
pub(crate) fn open(path: &Path) -> Result<std::io::BufReader<std::fs::File>, Error> {
    std::fs::File::open(path)
        .map(std::io::BufReader::new)
        .map_err(|e| Error::io(path, e))
}

/// Creates (or truncates) `path` for writing.
pub(crate) fn create(path: &Path) -> Result<std::fs::File, Error> {
    std::fs::File::create(path).map_err(|e| Error::io(path, e))
}

/// The vector with the first `S::DIM` of `components`; in 2D the third must be zero.
pub(crate) fn vector<S: Space>(
    line: &Line<'_>,
    components: [f64; 3],
    what: &str,
) -> Result<S::Vector, Error> {
    if S::DIM == 2 && components[2] != 0.0 {
        return Err(line.error(format!(
            "the {what} has a z component {} in a 2D frame",
            components[2]
        )));
    }
    Ok(S::from_components(&components))
}
