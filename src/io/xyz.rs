//! Extended XYZ trajectories.
//!
//! Each frame is the particle count, a comment line of `key=value` pairs, and one line per
//! particle, in id order:
//!
//! ```text
//! 3
//! Lattice="4.0 0.0 0.0 0.0 4.0 0.0 0.0 0.0 1.0" Properties=species:S:1:pos:R:3:velo:R:3:id:I:1:Z:I:1 Time=0.4 Step=10 pbc="T T F"
//! A 0.25 3.5 0.0 -0.6 1.25 0.0 0 1
//! ...
//! ```
//!
//! `Lattice` holds the three cell vectors one after the other (`a_x a_y a_z b_x ...`); the box
//! is `[0, L_x) x [0, L_y) x [0, L_z)` with its corner at the origin. A 2D box is written as a
//! slab of thickness 1 (DPD length units) along z with `pbc="T T F"`, positions and velocities
//! with a zero z component, which OVITO shows as a 2D system and ASE reads as a cell that is not
//! periodic along z. `Time` is in DPD time units, `Step` counts steps since the start, `id` is
//! the crate's particle id (from 0). `species` is the species' name from [`SpeciesNames`], `Z`
//! (with the default names only) species + 1 for ASE.
//!
//! A run with rigid bodies adds a last column `molecule:I:1`, the molecule id: 0 for a solvent
//! particle, `k + 1` for a constituent of body `k` (as the `mol` column of the LAMMPS dumps);
//! OVITO maps the name `molecule` to its `Molecule Identifier` property, ASE reads an integer
//! array `molecule`. A run without bodies writes no such column. See
//! [the module docs of `io`](super#colloids) for an example.
//!
//! ```text
//! 108
//! Lattice="6.0 0.0 0.0 0.0 6.0 0.0 0.0 0.0 1.0" Properties=species:S:1:pos:R:3:velo:R:3:id:I:1:Z:I:1:molecule:I:1 Time=0.1 Step=10 pbc="T T F"
//! A 1.25 3.5 0.0 -0.6 1.25 0.0 0 1 1
//! ...
//! A 4.75 0.5 0.0 0.3 -0.1 0.0 107 1 0
//! ```

use super::{FrameOutput, FrameText, IdOrderedRows, Lines, Rows, cell_vectors, vector};
use crate::boundary::PeriodicBox;
use crate::error::Error;
use crate::io::Frame;
use crate::simulation::{Observer, PressureTensor, View};
use crate::space::Space;
use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

/// The columns this crate writes.
const PROPERTIES: &str = "species:S:1:pos:R:3:velo:R:3:id:I:1";

/// The column of the molecule ids, last, written for runs with bodies.
const MOLECULE_PROPERTY: &str = ":molecule:I:1";

/// The names under which species are written to and read from extended XYZ files: species `k`
/// is called `names[k]`.
///
/// The default names the species `A`, `B`, ..., `Z` (26 species), and the writer then adds a
/// column `Z:I:1` holding species + 1: ASE knows chemical elements only, and takes that column
/// as the atomic numbers, so it reads the file and shows species 0, 1, 2, ... as H, He, Li, ...
/// (OVITO and [`XyzReader`] use `species` and keep `Z` as an extra property). Names given with
/// [`new`](Self::new) are written without a `Z` column; for ASE they must be element symbols.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpeciesNames {
    names: Vec<String>,
    /// Whether the writer adds the `Z` column (for the default names).
    atomic_numbers: bool,
}

impl Default for SpeciesNames {
    fn default() -> Self {
        Self {
            names: ('A'..='Z').map(String::from).collect(),
            atomic_numbers: true,
        }
    }
}

impl SpeciesNames {
    /// The names of species `0, 1, 2, ...`.
    ///
    /// # Errors
    /// [`Error::Missing`] without a name; [`Error::SpeciesNames`] for a name that is empty,
    /// holds whitespace or a quote (it would not survive as one column), or repeats another.
    pub fn new<N: Into<String>>(names: impl IntoIterator<Item = N>) -> Result<Self, Error> {
        let names: Vec<String> = names.into_iter().map(Into::into).collect();
        if names.is_empty() {
            return Err(Error::Missing("species names"));
        }
        for (k, name) in names.iter().enumerate() {
            let reason = if name.is_empty() || name.chars().any(|c| c.is_whitespace() || c == '"') {
                "must be non-empty, without whitespace or quotes"
            } else if names[..k].contains(name) {
                "is given to two species"
            } else {
                continue;
            };
            return Err(Error::SpeciesNames(format!("'{name}' {reason}")));
        }
        Ok(Self {
            names,
            atomic_numbers: false,
        })
    }

    /// The name of `species`.
    ///
    /// # Errors
    /// [`Error::SpeciesNames`] if it has none.
    pub fn name(&self, species: u32) -> Result<&str, Error> {
        self.names
            .get(species as usize)
            .map(String::as_str)
            .ok_or_else(|| {
                Error::SpeciesNames(format!(
                    "species {species} has no name ({} names known)",
                    self.names.len()
                ))
            })
    }

    /// The species called `name`, if any.
    pub fn species(&self, name: &str) -> Option<u32> {
        self.names.iter().position(|n| n == name).map(|k| k as u32)
    }
}

/// Writes frames to an extended XYZ file (see the [module docs](self) for the format).
///
/// As an [`Observer`] it writes the state after every step it observes; wrap it in
/// [`every`](crate::simulation::every). Each frame is handed to the operating system when it
/// is complete.
#[derive(Debug)]
pub struct XyzWriter<W: Write = File> {
    output: FrameOutput<W>,
    names: SpeciesNames,
}

impl XyzWriter<File> {
    /// Creates (or truncates) the file at `path`.
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be created.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, Error> {
        let path = path.as_ref();
        Ok(Self::new(super::create(path)?, path))
    }
}

impl<W: Write> XyzWriter<W> {
    /// Writes to `out` (buffered); `path` names it in error messages.
    pub fn new(out: W, path: impl Into<PathBuf>) -> Self {
        Self {
            output: FrameOutput::new(out, path.into()),
            names: SpeciesNames::default(),
        }
    }

    /// Uses `names` for the species.
    #[must_use]
    pub fn with_species_names(mut self, names: SpeciesNames) -> Self {
        self.names = names;
        self
    }

    /// Appends `frame`.
    ///
    /// # Errors
    /// [`Error::Io`] if writing fails; [`Error::SpeciesNames`] for a species without a name.
    pub fn write<S: Space>(&mut self, frame: &Frame<S>) -> Result<(), Error> {
        self.output.frame(frame, &self.names)
    }

    /// Appends the current state of `sim`.
    ///
    /// # Errors
    /// As [`write`](Self::write).
    pub fn write_simulation<S: Space>(&mut self, sim: &dyn View<S>) -> Result<(), Error> {
        self.output.simulation(sim, &self.names)
    }

    /// Flushes and returns the destination.
    ///
    /// # Errors
    /// [`Error::Io`] if the last bytes cannot be written.
    pub fn into_inner(self) -> Result<W, Error> {
        self.output.into_inner()
    }
}

/// The extended XYZ text of a frame, with these names for the species.
impl FrameText for SpeciesNames {
    fn write_frame<S: Space>(
        &self,
        out: &mut impl Write,
        rows: &Rows<'_, S>,
    ) -> std::io::Result<()> {
        writeln!(out, "{}", rows.len())?;
        write!(out, "Lattice=\"")?;
        for (k, component) in cell_vectors(rows.periodic_box).iter().flatten().enumerate() {
            let separator = if k == 0 { "" } else { " " };
            write!(out, "{separator}{component:?}")?;
        }
        let pbc = if S::DIM == 2 { "T T F" } else { "T T T" };
        let atomic_numbers = if self.atomic_numbers { ":Z:I:1" } else { "" };
        let molecules = if rows.has_molecules() {
            MOLECULE_PROPERTY
        } else {
            ""
        };
        writeln!(
            out,
            "\" Properties={PROPERTIES}{atomic_numbers}{molecules} Time={:?} Step={} pbc=\"{pbc}\"",
            rows.time, rows.step
        )?;
        for (id, species, r, v) in rows.iter() {
            let name = self.name(species).map_err(std::io::Error::other)?;
            let z = |u: S::Vector| if S::DIM == 3 { u[2] } else { 0.0 };
            write!(
                out,
                "{name} {:?} {:?} {:?} {:?} {:?} {:?} {id}",
                r[0],
                r[1],
                z(r),
                v[0],
                v[1],
                z(v)
            )?;
            if self.atomic_numbers {
                write!(out, " {}", u64::from(species) + 1)?;
            }
            if let Some(molecule) = rows.molecule(id) {
                write!(out, " {molecule}")?;
            }
            writeln!(out)?;
        }
        Ok(())
    }
}

impl<S: Space, W: Write> Observer<S> for XyzWriter<W> {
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

/// Reads the frames of an extended XYZ file one by one (an iterator of
/// `Result<Frame<S>, Error>`).
///
/// It reads what [`XyzWriter`] writes and the extended XYZ of other programs: `Lattice` and a
/// `Properties` with `pos` are required; `species` (names from [`SpeciesNames`]; all species 0
/// without it), `velo` (zero without it) and `id` (the row order without it) are read when
/// present, other columns skipped; `Step` and `Time` are 0 when absent. A `molecule:I:1`
/// column (molecule ids, 0 for no molecule) is read into [`Frame::molecules`], which is `None`
/// without it. Rows may come in any id
/// order. A 2D frame must have a zero z component everywhere and a box without tilt.
#[derive(Debug)]
pub struct XyzReader<S: Space, R = BufReader<File>> {
    lines: Lines<R>,
    names: SpeciesNames,
    dimension: PhantomData<S>,
}

impl<S: Space> XyzReader<S> {
    /// Opens the file at `path`.
    ///
    /// # Errors
    /// [`Error::Io`] if it cannot be opened.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, Error> {
        let path = path.as_ref();
        Ok(Self::new(super::open(path)?, path))
    }
}

impl<S: Space, R: BufRead> XyzReader<S, R> {
    /// Reads from `reader`; `path` names it in error messages.
    pub fn new(reader: R, path: impl Into<PathBuf>) -> Self {
        Self {
            lines: Lines::new(reader, path.into()),
            names: SpeciesNames::default(),
            dimension: PhantomData,
        }
    }

    /// Reads species names with `names`.
    #[must_use]
    pub fn with_species_names(mut self, names: SpeciesNames) -> Self {
        self.names = names;
        self
    }

    /// The next frame, or `None` at the end of the file.
    ///
    /// # Errors
    /// [`Error::FileFormat`] naming the line for a truncated or malformed frame; [`Error::Io`]
    /// if reading fails.
    pub fn read_frame(&mut self) -> Result<Option<Frame<S>>, Error> {
        let count = loop {
            match self.lines.next()? {
                None => return Ok(None),
                Some(line) if line.text.trim().is_empty() => continue,
                Some(line) => break line.parse::<usize>(line.text.trim(), "the particle count")?,
            }
        };
        let header = self.lines.expect("the comment line")?;
        let header = Header::parse(&header)?;
        let mut rows = IdOrderedRows::<S>::new(count, header.molecule.is_some());
        for row in 0..count {
            let line = self
                .lines
                .expect(format_args!("the line of particle {} of {count}", row + 1))?;
            let fields = line.fields(header.columns, "the Properties columns")?;
            let triple = |at: usize, count: usize, what: &str| -> Result<[f64; 3], Error> {
                let mut v = [0.0; 3];
                for (k, component) in v.iter_mut().enumerate().take(count) {
                    *component = line.parse(fields[at + k], what)?;
                }
                Ok(v)
            };
            let position = vector::<S>(
                &line,
                triple(header.pos.0, header.pos.1, "a position")?,
                "position",
            )?;
            let velocity = match header.velo {
                Some((at, n)) => vector::<S>(&line, triple(at, n, "a velocity")?, "velocity")?,
                None => S::zero(),
            };
            let species = match header.species {
                Some(at) => self
                    .names
                    .species(fields[at])
                    .ok_or_else(|| line.error(format!("unknown species name '{}'", fields[at])))?,
                None => 0,
            };
            let id = match header.id {
                Some(at) => line.parse(fields[at], "a particle id")?,
                None => row as u32,
            };
            let molecule = match header.molecule {
                Some(at) => Some(line.parse(fields[at], "a molecule id")?),
                None => None,
            };
            rows.insert(&line, (id, species, position, velocity), molecule)?;
        }
        let (particles, molecules) = rows.finish();
        Ok(Some(Frame {
            step: header.step,
            time: header.time,
            periodic_box: header.periodic_box,
            particles,
            molecules,
        }))
    }
}

impl<S: Space, R: BufRead> Iterator for XyzReader<S, R> {
    type Item = Result<Frame<S>, Error>;

    fn next(&mut self) -> Option<Self::Item> {
        self.read_frame().transpose()
    }
}

/// What the comment line of a frame says.
struct Header<S: Space> {
    periodic_box: PeriodicBox<S>,
    step: u64,
    time: f64,
    /// The number of columns of a particle line.
    columns: usize,
    /// The first column and the component count of `pos`.
    pos: (usize, usize),
    velo: Option<(usize, usize)>,
    species: Option<usize>,
    id: Option<usize>,
    molecule: Option<usize>,
}

impl<S: Space> Header<S> {
    fn parse(line: &super::Line<'_>) -> Result<Header<S>, Error> {
        let pairs = key_values(line.text).map_err(|reason| line.error(reason))?;
        let value = |key: &str| pairs.iter().find(|(k, _)| *k == key).map(|&(_, v)| v);
        let lattice = value("Lattice").ok_or_else(|| line.error("no Lattice (the box) given"))?;
        let numbers: Vec<f64> = lattice
            .split_whitespace()
            .map(|t| line.parse(t, "a Lattice component"))
            .collect::<Result<_, _>>()?;
        if numbers.len() != 9 {
            return Err(line.error(format!("Lattice has {} components, not 9", numbers.len())));
        }
        let mut edges = S::zero();
        for row in 0..3 {
            for column in 0..3 {
                // Component `column` of cell vector `row`; a 2D box ignores the slab thickness.
                let x = numbers[3 * row + column];
                if row != column && x != 0.0 {
                    return Err(line.error(
                        "the Lattice is tilted (a sheared box), which is not supported yet",
                    ));
                }
                if row == column && row < S::DIM {
                    edges[row] = x;
                }
            }
        }
        let periodic_box =
            PeriodicBox::new(edges).map_err(|e| line.error(format!("bad Lattice: {e}")))?;
        let step = value("Step").map_or(Ok(0), |v| line.parse(v, "Step"))?;
        let time = value("Time").map_or(Ok(0.0), |v| line.parse(v, "Time"))?;
        let properties = value("Properties").unwrap_or("species:S:1:pos:R:3");
        let spec: Vec<&str> = properties.split(':').collect();
        if !spec.len().is_multiple_of(3) {
            return Err(line.error(format!("cannot read Properties={properties}")));
        }
        let mut header = Header {
            periodic_box,
            step,
            time,
            columns: 0,
            pos: (0, 0),
            velo: None,
            species: None,
            id: None,
            molecule: None,
        };
        let mut has_pos = false;
        for property in spec.chunks(3) {
            let (name, kind) = (property[0], property[1]);
            let count: usize = line.parse(property[2], "a Properties column count")?;
            let at = header.columns;
            let vector_ok = kind == "R" && (count == 3 || count == S::DIM);
            match name {
                "pos" if vector_ok => {
                    header.pos = (at, count);
                    has_pos = true;
                }
                "velo" if vector_ok => header.velo = Some((at, count)),
                "species" if kind == "S" && count == 1 => header.species = Some(at),
                "id" if kind == "I" && count == 1 => header.id = Some(at),
                "molecule" if kind == "I" && count == 1 => header.molecule = Some(at),
                "pos" | "velo" | "species" | "id" | "molecule" => {
                    return Err(line.error(format!(
                        "Properties column {name}:{kind}:{count} has an unexpected type or size"
                    )));
                }
                _ => {}
            }
            header.columns += count;
        }
        if !has_pos {
            return Err(line.error("Properties has no pos column"));
        }
        Ok(header)
    }
}

/// The `key=value` pairs of an extended XYZ comment line; a value may be quoted (`"..."`), a
/// key without `=` is a flag (value `"T"`).
fn key_values(text: &str) -> Result<Vec<(&str, &str)>, String> {
    let mut pairs = Vec::new();
    let mut rest = text.trim_start();
    while !rest.is_empty() {
        let key_end = rest
            .find(|c: char| c == '=' || c.is_whitespace())
            .unwrap_or(rest.len());
        let key = &rest[..key_end];
        rest = &rest[key_end..];
        if let Some(after) = rest.strip_prefix('=') {
            let (value, remainder) = if let Some(quoted) = after.strip_prefix('"') {
                let end = quoted
                    .find('"')
                    .ok_or_else(|| format!("the value of {key} has no closing quote"))?;
                (&quoted[..end], &quoted[end + 1..])
            } else {
                let end = after.find(char::is_whitespace).unwrap_or(after.len());
                (&after[..end], &after[end..])
            };
            pairs.push((key, value));
            rest = remainder;
        } else {
            pairs.push((key, "T"));
        }
        rest = rest.trim_start();
    }
    Ok(pairs)
}
