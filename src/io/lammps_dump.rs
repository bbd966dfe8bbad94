//! LAMMPS text dumps, as `dump custom ... id type x y z vx vy vz` with `dump_modify time yes`
//! writes them:
//!
//! ```text
//! ITEM: TIME
//! 0.4
//! ITEM: TIMESTEP
//! 10
//! ITEM: NUMBER OF ATOMS
//! 192
//! ITEM: BOX BOUNDS pp pp pp
//! 0.0 4.0
//! 0.0 4.0
//! 0.0 4.0
//! ITEM: ATOMS id type x y z vx vy vz
//! 1 1 0.25 3.5 1.0 -0.6 1.25 0.3
//! ...
//! ```
//!
//! LAMMPS counts from 1: the `id` column is the crate's particle id plus one and `type` is the
//! species plus one. Rows are in id order. A 2D box is written as LAMMPS writes its 2D boxes:
//! `z` bounds `-0.5 0.5` and zero `z` and `vz` columns. A Lees-Edwards box is written as its
//! orthogonal box: the shear offset is no tilt of the cell and is not in the file (a checkpoint
//! keeps it). The reader takes the tilted form `ITEM: BOX BOUNDS xy xz yz pp pp pp` with zero
//! tilt factors and refuses a non-zero one.
//!
//! A run with rigid bodies writes, as `dump custom ... id mol type x y z vx vy vz` does, the
//! molecule id after the id: `mol` is 0 for a solvent particle and `k + 1` for a constituent of
//! body `k`, the LAMMPS convention, and OVITO reads it as its `Molecule Identifier` property:
//!
//! ```text
//! ITEM: ATOMS id mol type x y z vx vy vz
//! 1 1 1 1.25 3.5 0.0 -0.6 1.25 0.0
//! ...
//! ```
//!
//! A run without bodies writes no `mol` column. See [the module docs of `io`](super#colloids)
//! for an example.

use super::{FrameOutput, FrameText, IdOrderedRows, Lines, Rows, vector};
use crate::boundary::PeriodicBox;
use crate::error::Error;
use crate::io::Frame;
use crate::simulation::{Observer, PressureTensor, View};
use crate::space::Space;
use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

/// The z bounds of a 2D box, LAMMPS's own choice for 2D systems.
const SLAB_2D: (f64, f64) = (-0.5, 0.5);

/// Writes frames to a LAMMPS text dump (see the [module docs](self) for the format).
///
/// As an [`Observer`] it writes the state after every step it observes; wrap it in
/// [`every`](crate::simulation::every). Each frame is handed to the operating system when it
/// is complete.
#[derive(Debug)]
pub struct LammpsDumpWriter<W: Write = File> {
    output: FrameOutput<W>,
}

impl LammpsDumpWriter<File> {
    /// Creates (or truncates) the file at `path`.
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be created.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, Error> {
        let path = path.as_ref();
        Ok(Self::new(super::create(path)?, path))
    }
}

impl<W: Write> LammpsDumpWriter<W> {
    /// Writes to `out` (buffered); `path` names it in error messages.
    pub fn new(out: W, path: impl Into<PathBuf>) -> Self {
        Self {
            output: FrameOutput::new(out, path.into()),
        }
    }

    /// Appends `frame`.
    ///
    /// # Errors
    /// [`Error::Io`] if writing fails.
    pub fn write<S: Space>(&mut self, frame: &Frame<S>) -> Result<(), Error> {
        self.output.frame(frame, &DumpText)
    }

    /// Appends the current state of `sim`.
    ///
    /// # Errors
    /// As [`write`](Self::write).
    pub fn write_simulation<S: Space>(&mut self, sim: &dyn View<S>) -> Result<(), Error> {
        self.output.simulation(sim, &DumpText)
    }

    /// Flushes and returns the destination.
    ///
    /// # Errors
    /// [`Error::Io`] if the last bytes cannot be written.
    pub fn into_inner(self) -> Result<W, Error> {
        self.output.into_inner()
    }
}

/// The LAMMPS dump text of a frame.
struct DumpText;

impl FrameText for DumpText {
    fn write_frame<S: Space>(
        &self,
        out: &mut impl Write,
        rows: &Rows<'_, S>,
    ) -> std::io::Result<()> {
        let edges = rows.periodic_box.edges();
        writeln!(
            out,
            "ITEM: TIME\n{:?}\nITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\n\
             ITEM: BOX BOUNDS pp pp pp\n0.0 {:?}\n0.0 {:?}",
            rows.time,
            rows.step,
            rows.len(),
            edges[0],
            edges[1]
        )?;
        if S::DIM == 3 {
            writeln!(out, "0.0 {:?}", edges[2])?;
        } else {
            writeln!(out, "{:?} {:?}", SLAB_2D.0, SLAB_2D.1)?;
        }
        let mol = if rows.has_molecules() { " mol" } else { "" };
        writeln!(out, "ITEM: ATOMS id{mol} type x y z vx vy vz")?;
        for (id, species, r, v) in rows.iter() {
            let z = |u: S::Vector| if S::DIM == 3 { u[2] } else { 0.0 };
            write!(out, "{}", u64::from(id) + 1)?;
            if let Some(molecule) = rows.molecule(id) {
                write!(out, " {molecule}")?;
            }
            writeln!(
                out,
                " {} {:?} {:?} {:?} {:?} {:?} {:?}",
                u64::from(species) + 1,
                r[0],
                r[1],
                z(r),
                v[0],
                v[1],
                z(v)
            )?;
        }
        Ok(())
    }
}

impl<S: Space, W: Write> Observer<S> for LammpsDumpWriter<W> {
    fn observe(
        &mut self,
        sim: &dyn View<S>,
        _pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        self.write_simulation(sim)
    }

    fn flush(&mut self) -> Result<(), Error> {
        self.output.flush()
    }
}

/// Reads the frames of a LAMMPS text dump one by one (an iterator of
/// `Result<Frame<S>, Error>`).
///
/// It reads what [`LammpsDumpWriter`] writes and the `dump custom` files of LAMMPS with
/// orthogonal periodic boxes (`pp`): the columns `id`, `type`, `x`, `y` (and `z` in 3D) are
/// required, `vx vy vz` read when present (zero otherwise), `mol` read into
/// [`Frame::molecules`] when present (`None` otherwise), other columns skipped, rows in any
/// order; ids must be `1..=N`. `ITEM: TIME` is optional (time 0 without it); `ITEM: UNITS` is
/// skipped. Positions are taken relative to the lower box bounds. A 2D frame must have zero
/// `z` and `vz`.
#[derive(Debug)]
pub struct LammpsDumpReader<S: Space, R = BufReader<File>> {
    lines: Lines<R>,
    dimension: PhantomData<S>,
}

impl<S: Space> LammpsDumpReader<S> {
    /// Opens the file at `path`.
    ///
    /// # Errors
    /// [`Error::Io`] if it cannot be opened.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, Error> {
        let path = path.as_ref();
        Ok(Self::new(super::open(path)?, path))
    }
}

impl<S: Space, R: BufRead> LammpsDumpReader<S, R> {
    /// Reads from `reader`; `path` names it in error messages.
    pub fn new(reader: R, path: impl Into<PathBuf>) -> Self {
        Self {
            lines: Lines::new(reader, path.into()),
            dimension: PhantomData,
        }
    }

    /// The next frame, or `None` at the end of the file.
    ///
    /// # Errors
    /// [`Error::FileFormat`] naming the line for a truncated or malformed frame; [`Error::Io`]
    /// if reading fails.
    pub fn read_frame(&mut self) -> Result<Option<Frame<S>>, Error> {
        let mut time = 0.0;
        loop {
            let Some(line) = self.lines.next()? else {
                return Ok(None);
            };
            match line.text.trim() {
                "" => {}
                "ITEM: TIMESTEP" => break,
                "ITEM: TIME" => {
                    let value = self.lines.expect("the time")?;
                    time = value.parse(value.text.trim(), "the time")?;
                }
                "ITEM: UNITS" => {
                    self.lines.expect("the unit style")?;
                }
                _ => return Err(line.error("expected ITEM: TIMESTEP")),
            }
        }
        let value = self.lines.expect("the time step")?;
        let step = value.parse(value.text.trim(), "the time step")?;
        self.item("ITEM: NUMBER OF ATOMS")?;
        let value = self.lines.expect("the number of atoms")?;
        let count: usize = value.parse(value.text.trim(), "the number of atoms")?;
        let (periodic_box, origin) = self.read_box()?;
        let header = self.lines.expect("ITEM: ATOMS")?;
        let Some(columns) = header.text.strip_prefix("ITEM: ATOMS") else {
            return Err(header.error("expected ITEM: ATOMS"));
        };
        let names: Vec<&str> = columns.split_whitespace().collect();
        let column = |name: &str| names.iter().position(|&n| n == name);
        let required = |name: &str| {
            column(name).ok_or_else(|| header.error(format!("ITEM: ATOMS has no {name} column")))
        };
        let (id_at, type_at) = (required("id")?, required("type")?);
        let mut position_at = [required("x")?, required("y")?, 0];
        let z_at = if S::DIM == 3 {
            Some(required("z")?)
        } else {
            column("z")
        };
        let velocity_at = [column("vx"), column("vy"), column("vz")];
        let molecule_at = column("mol");
        position_at[2] = z_at.unwrap_or(usize::MAX);
        let width = names.len();
        let mut rows = IdOrderedRows::<S>::new(count, molecule_at.is_some());
        for row in 0..count {
            let line = self
                .lines
                .expect(format_args!("the line of atom {} of {count}", row + 1))?;
            let fields = line.fields(width, "the ITEM: ATOMS columns")?;
            let mut position = [0.0; 3];
            for (axis, &at) in position_at.iter().enumerate() {
                if at != usize::MAX {
                    let x: f64 = line.parse(fields[at], "a position")?;
                    position[axis] = x - origin[axis];
                }
            }
            let mut velocity = [0.0; 3];
            for (axis, at) in velocity_at.iter().enumerate() {
                if let Some(at) = *at {
                    velocity[axis] = line.parse(fields[at], "a velocity")?;
                }
            }
            let id: u64 = line.parse(fields[id_at], "an atom id")?;
            let kind: u64 = line.parse(fields[type_at], "an atom type")?;
            let (Some(id), Some(species)) = (
                id.checked_sub(1).and_then(|i| u32::try_from(i).ok()),
                kind.checked_sub(1).and_then(|t| u32::try_from(t).ok()),
            ) else {
                return Err(line.error("atom ids and types start at 1"));
            };
            let position = vector::<S>(&line, position, "position")?;
            let velocity = vector::<S>(&line, velocity, "velocity")?;
            let molecule = match molecule_at {
                Some(at) => Some(line.parse(fields[at], "a molecule id")?),
                None => None,
            };
            rows.insert(&line, (id, species, position, velocity), molecule)?;
        }
        let (particles, molecules) = rows.finish();
        Ok(Some(Frame {
            step,
            time,
            periodic_box,
            particles,
            molecules,
        }))
    }

    /// Reads the line `item`.
    fn item(&mut self, item: &str) -> Result<(), Error> {
        let line = self.lines.expect(item)?;
        if line.text.trim() == item {
            Ok(())
        } else {
            Err(line.error(format!("expected {item}")))
        }
    }

    /// Reads `ITEM: BOX BOUNDS` and its three lines: the box and its lower corner.
    fn read_box(&mut self) -> Result<(PeriodicBox<S>, [f64; 3]), Error> {
        let line = self.lines.expect("ITEM: BOX BOUNDS")?;
        let Some(flags) = line.text.strip_prefix("ITEM: BOX BOUNDS") else {
            return Err(line.error("expected ITEM: BOX BOUNDS"));
        };
        let flags: Vec<&str> = flags.split_whitespace().collect();
        let tilted = flags.starts_with(&["xy", "xz", "yz"]);
        let boundaries = if tilted { &flags[3..] } else { &flags[..] };
        if boundaries.len() != 3 || boundaries.iter().any(|&b| b != "pp") {
            return Err(line.error(format!(
                "the box must be periodic along x, y and z (pp pp pp), not '{}'",
                boundaries.join(" ")
            )));
        }
        let mut edges = S::zero();
        let mut origin = [0.0; 3];
        for axis in 0..3 {
            let line = self.lines.expect("a line of box bounds")?;
            let fields = line.fields(2 + usize::from(tilted), "the box bounds")?;
            let lo: f64 = line.parse(fields[0], "a lower box bound")?;
            let hi: f64 = line.parse(fields[1], "an upper box bound")?;
            if tilted && line.parse::<f64>(fields[2], "a tilt factor")? != 0.0 {
                return Err(line.error("the box is tilted (sheared), which is not supported yet"));
            }
            if axis < S::DIM {
                if !(hi - lo > 0.0 && (hi - lo).is_finite()) {
                    return Err(line.error(format!("the box bounds {lo} {hi} give no box")));
                }
                edges[axis] = hi - lo;
                origin[axis] = lo;
            }
        }
        Ok((PeriodicBox::new(edges)?, origin))
    }
}

impl<S: Space, R: BufRead> Iterator for LammpsDumpReader<S, R> {
    type Item = Result<Frame<S>, Error>;

    fn next(&mut self) -> Option<Self::Item> {
        self.read_frame().transpose()
    }
}
