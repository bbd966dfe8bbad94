//! The thermo log: one CSV row per observed step.

use crate::error::Error;
use crate::simulation::{Needs, Observer, PressureTensor, View};
use crate::space::Space;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A CSV log of the thermodynamic state: one row per observed step, with the columns
///
/// | column | quantity | units |
/// |---|---|---|
/// | `step` | steps since the start | - |
/// | `time` | `step * dt` | DPD time |
/// | `kT` | kinetic temperature, [`View::kinetic_temperature`] | DPD energy |
/// | `pressure` | `tr(P) / d` of the pressure tensor of eq 17 ([`PressureTensor`]) | DPD pressure |
/// | `p_xx`, `p_yy`, (`p_zz`), `p_xy`, (`p_xz`, `p_yz`) | elements of `P` (symmetric) | DPD pressure |
/// | `kinetic_energy` | particles and bodies, [`View::kinetic_energy`] | DPD energy |
/// | `potential_energy` | pair and tether energy, [`View::potential_energy`] | DPD energy |
///
/// (DPD pressure units: energy per volume in 3D, per area in 2D.) The first line is a comment
/// naming the run: `# dpd thermo log: dimension=2 particles=3600 box=20x20 dt=0.01 seed=1
/// thermostat_kT=1 ...` and a free-text note; the second is the header. Read it with pandas
/// as `pandas.read_csv(path, comment="#")`, with numpy as
/// `numpy.loadtxt(path, delimiter=",", skiprows=2)`.
///
/// As an [`Observer`] it asks for the pressure tensor on the steps it observes (so wrap it in
/// [`every`](crate::simulation::every): a row every 10 steps costs one virial evaluation per
/// 10 steps). Each row is handed to the operating system when it is complete. The shear
/// viscosity of a sheared run is [`shear_viscosity`](crate::observe::shear_viscosity) of its
/// `p_xy` column.
///
/// ```
/// use dpd::io::ThermoLog;
/// use dpd::prelude::*;
/// use dpd::simulation::every;
/// let b = PeriodicBox::<D2>::cubic(5.0)?;
/// let mut sim = Simulation::builder(b)
///     .particles(ParticleSet::random_fluid(&b, 4.0, 1.0, 3)?)
///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
///     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(2.0)?)?)
///     .time_step(0.02)
///     .build()?;
/// let mut log = every(10, ThermoLog::new(Vec::new(), "memory", &sim, "a=25")?)?;
/// sim.run_observed(30, &mut log)?;
/// let text = String::from_utf8(log.into_inner().into_inner()?).unwrap();
/// let lines: Vec<&str> = text.lines().collect();
/// assert!(lines[0].starts_with("# dpd thermo log: dimension=2 particles=100 box=5x5 dt=0.02"));
/// assert_eq!(lines[1], "step,time,kT,pressure,p_xx,p_yy,p_xy,kinetic_energy,potential_energy");
/// assert!(lines[4].starts_with("30,0.6,"));
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug)]
pub struct ThermoLog<W: Write = File> {
    out: BufWriter<W>,
    path: PathBuf,
}

impl ThermoLog<File> {
    /// Creates (or truncates) the file at `path` and writes the comment line (the parameters of
    /// `sim`, then `note`, on one line) and the header.
    ///
    /// # Errors
    /// [`Error::Io`] if the file cannot be created or written.
    pub fn create<S: Space>(
        path: impl AsRef<Path>,
        sim: &dyn View<S>,
        note: &str,
    ) -> Result<Self, Error> {
        let path = path.as_ref();
        Self::new(super::create(path)?, path, sim, note)
    }
}

impl<W: Write> ThermoLog<W> {
    /// As [`create`](ThermoLog::create), writing to `out` (buffered); `path` names it in error
    /// messages.
    ///
    /// # Errors
    /// [`Error::Io`] if writing fails.
    pub fn new<S: Space>(
        out: W,
        path: impl Into<PathBuf>,
        sim: &dyn View<S>,
        note: &str,
    ) -> Result<Self, Error> {
        let mut log = Self {
            out: BufWriter::new(out),
            path: path.into(),
        };
        let edges = sim.periodic_box().edges();
        let edges: Vec<String> = (0..S::DIM).map(|axis| edges[axis].to_string()).collect();
        let masses: Vec<String> = sim.species_masses().iter().map(f64::to_string).collect();
        let mut comment = format!(
            "# dpd thermo log: dimension={} particles={} box={} dt={} seed={} cutoff={} masses={}",
            S::DIM,
            sim.particles().len(),
            edges.join("x"),
            sim.time_step(),
            sim.seed(),
            sim.pair_force().cutoff().max(sim.thermostat().cutoff()),
            masses.join("/"),
        );
        if let Some(kt) = sim.thermostat().temperature() {
            comment += &format!(" thermostat_kT={kt}");
        }
        let note = note.replace(['\n', '\r'], " ");
        if !note.trim().is_empty() {
            comment += &format!(" {}", note.trim());
        }
        let mut header = String::from("step,time,kT,pressure");
        for (row, column) in tensor_elements::<S>() {
            let axis = ['x', 'y', 'z'];
            header += &format!(",p_{}{}", axis[row], axis[column]);
        }
        header += ",kinetic_energy,potential_energy";
        let io = |e: std::io::Error| Error::io(&log.path, e);
        writeln!(log.out, "{comment}\n{header}").map_err(io)?;
        log.out.flush().map_err(io)?;
        Ok(log)
    }

    /// Appends the row of `sim`'s current step, with `pressure` the pressure tensor of that
    /// step (from [`Simulation::step_with_pressure`](crate::Simulation::step_with_pressure)).
    ///
    /// # Errors
    /// [`Error::Io`] if writing fails.
    pub fn write<S: Space>(
        &mut self,
        sim: &dyn View<S>,
        pressure: &PressureTensor<S>,
    ) -> Result<(), Error> {
        let io = |e: std::io::Error| Error::io(&self.path, e);
        let out = &mut self.out;
        write!(
            out,
            "{},{:?},{:?},{:?}",
            sim.current_step(),
            sim.time(),
            sim.kinetic_temperature(),
            pressure.pressure()
        )
        .map_err(io)?;
        for (row, column) in tensor_elements::<S>() {
            write!(out, ",{:?}", pressure.element(row, column)).map_err(io)?;
        }
        writeln!(
            out,
            ",{:?},{:?}",
            sim.kinetic_energy(),
            sim.potential_energy()
        )
        .map_err(io)?;
        out.flush().map_err(io)
    }

    /// Flushes and returns the destination.
    ///
    /// # Errors
    /// [`Error::Io`] if the last bytes cannot be written.
    pub fn into_inner(self) -> Result<W, Error> {
        let path = self.path;
        self.out
            .into_inner()
            .map_err(|e| Error::io(&path, e.into_error()))
    }
}

/// The independent elements of a symmetric tensor, diagonal first: `xx, yy, (zz), xy, (xz, yz)`.
fn tensor_elements<S: Space>() -> impl Iterator<Item = (usize, usize)> {
    let diagonal = (0..S::DIM).map(|k| (k, k));
    let upper = (0..S::DIM).flat_map(|row| (row + 1..S::DIM).map(move |column| (row, column)));
    diagonal.chain(upper)
}

impl<S: Space, W: Write> Observer<S> for ThermoLog<W> {
    fn needs(&self, _step: u64) -> Needs {
        Needs::Pressure
    }

    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        let pressure = pressure.ok_or(Error::Observable(
            "the thermo log needs the pressure tensor of the step it records",
        ))?;
        self.write(sim, pressure)
    }

    fn flush(&mut self) -> Result<(), Error> {
        self.out.flush().map_err(|e| Error::io(&self.path, e))
    }
}
