//! The crate's error type.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use thiserror::Error;

/// Everything that can go wrong when building or running a simulation.
///
/// Every invalid input is reported with the name of the offending quantity and its value, so
/// that a command-line front end can turn it into one clear line.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A parameter that must be strictly positive and finite is not.
    #[error("{name} must be positive and finite, got {value}")]
    NotPositive {
        /// The parameter's name, as a physicist writes it (for example `"kT"`).
        name: &'static str,
        /// The value that was given.
        value: f64,
    },
    /// A parameter that must be finite (it may be zero or negative) is not.
    #[error("{name} must be finite, got {value}")]
    NotFinite {
        /// The parameter's name.
        name: &'static str,
        /// The value that was given.
        value: f64,
    },
    /// A parameter lies outside the range it is defined on.
    #[error("{name} = {value} is outside its valid range {range}")]
    OutOfRange {
        /// The parameter's name.
        name: &'static str,
        /// The value that was given.
        value: f64,
        /// The valid range, in words (for example `"[0, 1]"`).
        range: &'static str,
    },
    /// The thermostat was given an inconsistent or incomplete set of its parameters.
    #[error("thermostat parameters: {0}")]
    Thermostat(&'static str),
    /// The periodic box is too small for the interaction cutoff: an edge must be at least twice
    /// the cutoff so that every pair interacts through one periodic image only.
    #[error("box edge {edge} along axis {axis} is smaller than twice the cutoff {cutoff}")]
    BoxTooSmall {
        /// The axis (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// The box edge along that axis.
        edge: f64,
        /// The largest interaction cutoff.
        cutoff: f64,
    },
    /// A particle's position is not finite or lies outside the periodic box `[0, L)`.
    #[error("particle {index} is at {position}, outside the box [0, L) or not finite")]
    PositionOutsideBox {
        /// The particle's index in the input.
        index: usize,
        /// The offending position, formatted.
        position: String,
    },
    /// A particle's velocity is not finite.
    #[error("particle {index} has a non-finite velocity {velocity}")]
    VelocityNotFinite {
        /// The particle's index in the input.
        index: usize,
        /// The offending velocity, formatted.
        velocity: String,
    },
    /// Per-particle input arrays disagree in length.
    #[error("{name} has {got} entries but there are {expected} particles")]
    LengthMismatch {
        /// Which array.
        name: &'static str,
        /// Its length.
        got: usize,
        /// The number of particles.
        expected: usize,
    },
    /// A particle refers to a species that the interactions do not define.
    #[error("particle species {species} is not defined: the interactions know {count} species")]
    UnknownSpecies {
        /// The offending species index.
        species: u32,
        /// How many species are defined.
        count: usize,
    },
    /// A per-species-pair table is not symmetric or not square.
    #[error("species pair table: {0}")]
    PairTable(&'static str),
    /// The system has no particles, or too many for 32-bit particle ids.
    #[error("particle count {0} is not supported (need 2 to 2^32 - 1 particles)")]
    ParticleCount(usize),
    /// A required part of a builder was not given.
    #[error("missing {0}: set it on the builder")]
    Missing(&'static str),
    /// The integration became unstable: a position or velocity became non-finite or a particle
    /// moved further than the cutoff in one step. Reduce the time step.
    #[error("simulation blew up at step {step}: particle id {id} {what}; reduce the time step")]
    Unstable {
        /// The step whose update failed (the first step is 1).
        step: u64,
        /// The id of the first offending particle.
        id: u32,
        /// What was detected.
        what: &'static str,
    },
    /// The requested threads cannot be had.
    #[error("threads: {0}")]
    Threads(String),
    /// An observable was asked for something it has no data for.
    #[error("observable: {0}")]
    Observable(&'static str),
    /// A quantity derived from valid inputs cannot be represented: it overflows to infinity,
    /// or a quantity that must be positive underflows to zero (the inputs are too extreme
    /// together, e.g. `gamma_from_sigma(1e200, 1)`).
    #[error("{name} comes out as {value}: the inputs, each valid, are too extreme together")]
    NotRepresentable {
        /// The derived quantity.
        name: &'static str,
        /// What it came out as.
        value: f64,
    },
    /// Reading or writing a file failed at the operating-system level.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The kind of failure (not found, permission denied, ...): `source.kind()`.
        kind: std::io::ErrorKind,
        /// The operating system's error ([`std::error::Error::source`] of this one).
        source: Shared<std::io::Error>,
    },
    /// A file was read but its content is not what was expected: truncated, corrupt, written
    /// by another program or by an incompatible version of this crate.
    #[error("{}: {reason}", path.display())]
    FileFormat {
        /// The file.
        path: PathBuf,
        /// What is wrong with it, in words.
        reason: String,
    },
    /// A body shape cannot be used: no sites, a non-finite site, or sites that leave the body
    /// without a moment of inertia.
    #[error("body shape: {0}")]
    BodyShape(&'static str),
    /// A filled or shell colloid is smaller than the spacing of its sites, so that it would
    /// hold too few of them to stand for its shape (a filled one: the lattice spacing at its
    /// density; a shell: the spacing asked for).
    #[error("a {shape} of radius {radius} is smaller than its site spacing {spacing}")]
    RadiusBelowSpacing {
        /// The shape, in words (`"filled disc"`, `"shell sphere"`, ...).
        shape: &'static str,
        /// The radius asked for (DPD length units).
        radius: f64,
        /// The spacing of its sites.
        spacing: f64,
    },
    /// The bodies do not fit the particles: a constituent id out of range or shared by two
    /// bodies, a site count that differs from the shape's, an unknown shape, a non-finite
    /// body state.
    #[error("bodies: {0}")]
    Bodies(BodiesError),
    /// Two colloids are closer than the minimum centre distance that keeps them apart.
    #[error(
        "colloids {first} and {second} overlap: their centres are {distance} apart, less than the minimum {minimum}"
    )]
    Overlap {
        /// The index of the first colloid.
        first: usize,
        /// The index of the second colloid.
        second: usize,
        /// Their centre distance (DPD length units).
        distance: f64,
        /// The smallest allowed centre distance.
        minimum: f64,
    },
    /// A suspension cannot be built as asked: the volume fraction or colloid count cannot be
    /// reached in this box, or random insertion found no room.
    #[error("suspension: {0}")]
    Suspension(SuspensionError),
    /// The colloids asked for do not fit in the box with their centres at least `min_distance`
    /// apart: random insertion found no room for the next one in 10 000 draws in a row, or
    /// even on the lattice that keeps them farthest apart two are closer, or (for shapes that
    /// exclude the solvent) their solvent-free balls alone would fill the box.
    #[error(
        "{colloids} colloids (asked for as {asked}) with centres at least {min_distance} apart do not fit in this box (balls of that diameter around them would fill a fraction {packing_fraction} of it): {placed} placed by {placement:?}; use Placement::Lattice, fewer or smaller colloids, or a larger box"
    )]
    ColloidsDoNotFit {
        /// The number of colloids asked for.
        colloids: usize,
        /// How they were asked for: a count, eq 23's volume fraction or an effective one.
        asked: crate::body::ColloidAmount,
        /// How many were placed before the first that found no room.
        placed: usize,
        /// The smallest centre distance that keeps them apart (DPD length units).
        min_distance: f64,
        /// `K V_ball(min_distance / 2) / V`, the volume fraction of the balls that must not
        /// overlap (random insertion jams near 0.55 in 2D and 0.38 in 3D).
        packing_fraction: f64,
        /// How the centres were being placed.
        placement: crate::body::Placement,
    },
    /// A colloid is too large for the box: its diameter plus the interaction cutoff exceeds
    /// half the shortest edge, so it would meet its own periodic image.
    #[error(
        "a colloid of diameter {diameter} with cutoff {cutoff} needs a box edge of at least {needed}, got {edge}"
    )]
    ColloidTooLarge {
        /// The colloid's diameter (twice its site radius).
        diameter: f64,
        /// The interaction cutoff.
        cutoff: f64,
        /// The shortest box edge.
        edge: f64,
        /// The shortest edge that would do.
        needed: f64,
    },
    /// The time step is too large for the stiffest oscillation: velocity Verlet is unstable
    /// for `omega dt >= 2`.
    #[error(
        "time step {dt} is too large for {what}: omega dt = {omega_dt} (omega = {omega}), velocity Verlet needs omega dt < 2"
    )]
    TimeStepTooLarge {
        /// The time step.
        dt: f64,
        /// What oscillates, in words.
        what: &'static str,
        /// Its angular frequency.
        omega: f64,
        /// `omega dt`.
        omega_dt: f64,
    },
    /// The species names of a trajectory file cannot be used: a name that would not survive as
    /// one column, a name given twice, or a species without a name.
    #[error("species names: {0}")]
    SpeciesNames(String),
    /// A least-squares fit cannot be done or did not converge: too few points for the
    /// parameters, a minimum on the boundary of the parameter range, a singular curvature.
    #[error("fit: {0}")]
    Fit(FitError),
    /// An ensemble sweep cannot be run as asked: a point or seed given twice, no workers, a
    /// point that cannot be written as JSON, a results file that is not a regular file or is in
    /// use by another sweep; or one run whose result cannot be written as JSON or does not read
    /// back from it (it is then reported as that run's failure).
    #[error("sweep: {0}")]
    Sweep(SweepError),
    /// A caller's own error, from an observer or a sweep's run function: kept whole, so that
    /// its type can be recovered (`downcast_ref` through [`Shared`]).
    ///
    /// ```
    /// use dpd::Error;
    /// #[derive(Debug)]
    /// struct Disk;
    /// impl std::fmt::Display for Disk {
    ///     fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result { f.write_str("disk full") }
    /// }
    /// impl std::error::Error for Disk {}
    /// let error = Error::external(Disk);
    /// assert_eq!(error.to_string(), "disk full");
    /// let Error::External(inner) = &error else { unreachable!() };
    /// assert!(inner.downcast_ref::<Disk>().is_some());
    /// // Strings do too: `Error::external("no such sample")`.
    /// ```
    #[error(transparent)]
    External(Shared<dyn std::error::Error + Send + Sync>),
    /// Something went wrong on another rank of an MPI job (feature `mpi`): a run's error, which
    /// travels between the ranks as text, or rank 0's error that stopped the sweep.
    #[error("on MPI rank {rank}: {message}")]
    Remote {
        /// The rank it happened on.
        rank: usize,
        /// The error, as that rank displayed it.
        message: String,
    },
    /// A complete line of a sweep's results file cannot be used: it is not a JSON object with
    /// `point`, `seed` and a `result` of the run's result type, or it repeats a job recorded on
    /// an earlier line. The file is left as it is.
    #[error("{}, line {line}: {reason}", path.display())]
    ResultsFile {
        /// The results file.
        path: PathBuf,
        /// The line number, counted from 1.
        line: usize,
        /// What is wrong with the line, in words.
        reason: String,
    },
    /// A line of a sweep's results file records a run that is not one of the sweep's jobs: the
    /// file belongs to another sweep, or points or seeds were removed from this one. The file is
    /// left as it is.
    #[error(
        "{}, line {line}: the result of point {point} with seed {seed} is not a job of this sweep; use another results file or run the sweep it belongs to",
        path.display()
    )]
    ResultNotInSweep {
        /// The results file.
        path: PathBuf,
        /// The line number, counted from 1.
        line: usize,
        /// The line's point, as JSON.
        point: String,
        /// The line's seed.
        seed: u64,
    },
    /// A simulation cannot be shared by the ranks as asked
    /// ([`Simulation::decompose`](crate::Simulation::decompose)).
    #[error("domain decomposition: {0}")]
    Decomposition(DecompositionError),
    /// Shear cannot be imposed as asked (a builder resuming a checkpoint keeps the
    /// checkpoint's shear and offset).
    #[error("shear: {0}")]
    Shear(&'static str),
    /// An estimate needs more data than it was given: samples of a time series, blocks of a
    /// run, independent runs.
    #[error("{what}: got {got}, need at least {needed}")]
    TooFewSamples {
        /// What was counted, in words.
        what: &'static str,
        /// How many there were.
        got: usize,
        /// How many the estimate needs.
        needed: usize,
    },
}

impl Error {
    /// A caller's own error as an [`Error::External`], for an observer or a sweep's run
    /// function to return (`.map_err(Error::external)?`).
    pub fn external(error: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        Error::External(Shared(Arc::from(error.into())))
    }

    /// Wraps an I/O error with the path of the file it concerns.
    pub(crate) fn io(path: &Path, error: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            kind: error.kind(),
            source: Shared(Arc::new(error)),
        }
    }

    /// A [`Error::FileFormat`] for `path`.
    pub(crate) fn file_format(path: &Path, reason: impl Into<String>) -> Self {
        Error::FileFormat {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
    }
}

impl From<Box<dyn std::error::Error + Send + Sync>> for Error {
    fn from(error: Box<dyn std::error::Error + Send + Sync>) -> Self {
        Error::External(Shared(Arc::from(error)))
    }
}

/// An error from outside this crate (the operating system's [`std::io::Error`], a caller's
/// own), shared so that [`Error`](enum@Error) stays `Clone`; it dereferences to the error. Two
/// are equal when they display the same text (errors have no equality of their own).
///
/// ```
/// use dpd::Error;
/// let missing = dpd::io::XyzReader::<dpd::space::D2>::open("no/such/file.xyz").err().expect("none");
/// let Error::Io { source, .. } = &missing else { unreachable!() };
/// assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
/// assert!(std::error::Error::source(&missing).is_some());
/// ```
#[derive(Debug)]
pub struct Shared<E: ?Sized>(Arc<E>);

impl<E: ?Sized> Clone for Shared<E> {
    fn clone(&self) -> Self {
        Self(Arc::clone(&self.0))
    }
}

impl<E: ?Sized> std::ops::Deref for Shared<E> {
    type Target = E;
    fn deref(&self) -> &E {
        &self.0
    }
}

impl<E: fmt::Display + ?Sized> PartialEq for Shared<E> {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.0.to_string() == other.0.to_string()
    }
}

impl<E: fmt::Display + ?Sized> fmt::Display for Shared<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl<E: std::error::Error + ?Sized> std::error::Error for Shared<E> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

/// Why rigid bodies do not fit the particles they are made of ([`Error::Bodies`]).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum BodiesError {
    /// A body names a shape that is not in the set.
    #[error("body {body} has shape {shape}, but there are {shapes} shapes")]
    UnknownShape {
        /// The body's index.
        body: usize,
        /// The shape index it names.
        shape: u32,
        /// The number of shapes.
        shapes: usize,
    },
    /// A body's constituent list is not as long as its shape's site list.
    #[error("body {body} has {constituents} constituents for the {sites} sites of its shape")]
    SiteCount {
        /// The body's index.
        body: usize,
        /// Its constituents.
        constituents: usize,
        /// Its shape's sites.
        sites: usize,
    },
    /// A body's centre is outside the box, or its velocity or angular momentum is not finite.
    #[error(
        "body {body} has a position outside the box or a non-finite velocity or angular momentum"
    )]
    InvalidState {
        /// The body's index.
        body: usize,
    },
    /// A body names a particle id beyond the particles.
    #[error("body {body} names particle {id}, but there are {particles} particles")]
    UnknownParticle {
        /// The body's index.
        body: usize,
        /// The particle id.
        id: u32,
        /// The number of particles.
        particles: usize,
    },
    /// A particle is a constituent of two bodies.
    #[error("particle {id} is a constituent of bodies {first} and {second}")]
    SharedParticle {
        /// The particle id.
        id: u32,
        /// The first body that names it.
        first: usize,
        /// The second.
        second: usize,
    },
    /// A body's constituents differ in mass: its sites are its centre of mass only for equal
    /// masses.
    #[error(
        "the constituents of body {body} differ in mass; a body's sites are its centre of mass only for equal masses"
    )]
    UnequalMasses {
        /// The body's index.
        body: usize,
    },
    /// A checkpoint's body forces or torques are not one per body.
    #[error("the checkpoint has {forces} body forces and {torques} torques for {bodies} bodies")]
    ForceCount {
        /// The forces given.
        forces: usize,
        /// The torques given.
        torques: usize,
        /// The bodies.
        bodies: usize,
    },
}

/// Why a suspension cannot be built as asked ([`Error::Suspension`]).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SuspensionError {
    /// The volume fraction asked for is outside `[0, 1)`.
    #[error("the volume fraction phi = {phi} must lie in [0, 1)")]
    VolumeFractionOutOfRange {
        /// The volume fraction asked for.
        phi: f64,
    },
    /// A positive volume fraction rounds to no colloid.
    #[error(
        "a volume fraction of {phi} rounds to zero colloids of {sites} particles among {capacity}: the smallest positive volume fraction in this box is one colloid's, {smallest}; ask for more, or for a larger box or density"
    )]
    NoColloid {
        /// The volume fraction asked for.
        phi: f64,
        /// The particles of one colloid.
        sites: usize,
        /// The particles the box holds at the density asked for.
        capacity: usize,
        /// One colloid's volume fraction, `sites / capacity`.
        smallest: f64,
    },
    /// A positive effective volume fraction rounds to no colloid.
    #[error(
        "an effective volume fraction of {phi_eff} at the radius {radius} rounds to zero colloids: the smallest positive one in this box is one colloid's, {smallest}; ask for more, or for a smaller box"
    )]
    NoColloidAtEffectiveFraction {
        /// The effective volume fraction asked for.
        phi_eff: f64,
        /// The effective radius.
        radius: f64,
        /// One colloid's effective volume fraction, `V_ball(radius) / V`.
        smallest: f64,
    },
    /// The colloids' constituents would take every particle the box holds.
    #[error(
        "{colloids} colloids of {sites} particles need {constituents} of the {capacity} particles the box holds at density {density}, leaving no solvent; at most {most} colloids fit"
    )]
    NoSolvent {
        /// The colloids asked for.
        colloids: usize,
        /// The particles of one colloid.
        sites: usize,
        /// Their constituents together.
        constituents: usize,
        /// The particles the box holds at the density asked for.
        capacity: usize,
        /// The number density.
        density: f64,
        /// The most colloids that leave one solvent particle.
        most: usize,
    },
    /// The minimum centre distance asked for would let colloids overlap.
    #[error(
        "the minimum centre distance {min_distance} is less than the colloid diameter {diameter}: colloids could overlap"
    )]
    MinDistanceBelowDiameter {
        /// The minimum centre distance asked for.
        min_distance: f64,
        /// The colloid's diameter.
        diameter: f64,
    },
}

/// Why a simulation cannot be decomposed over ranks ([`Error::Decomposition`]).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum DecompositionError {
    /// The simulation uses a part that is not decomposed yet: run it in one process.
    #[error("{0} cannot be decomposed yet; run it in one process")]
    Unsupported(&'static str),
    /// No grid of this many sub-boxes fits the box: every way of cutting it leaves a sub-box
    /// thinner than the halo, so that a particle could interact with, or move to, a rank that
    /// is not next to its own.
    #[error(
        "no grid of {ranks} sub-boxes of the box {edges:?} has every sub-box at least as thick as the halo rc + skin = {halo}; its largest grid has {most} ranks"
    )]
    TooManyRanks {
        /// The number of ranks, one sub-box each.
        ranks: usize,
        /// The box's edges.
        edges: Vec<f64>,
        /// The interaction cutoff plus the neighbor skin.
        halo: f64,
        /// The ranks of the largest grid that fits: `floor(edge / halo)` sub-boxes along each
        /// axis.
        most: usize,
    },
    /// A grid that does not give one count of sub-boxes per axis of the box, each at least 1,
    /// with as many sub-boxes in all as there are ranks.
    #[error("the grid {grid:?} does not cut the box into {ranks} sub-boxes, one count per axis")]
    GridMismatch {
        /// The grid asked for.
        grid: Vec<usize>,
        /// The number of ranks.
        ranks: usize,
    },
    /// The grid's sub-boxes are thinner than the halo along a cut axis.
    #[error(
        "the sub-boxes are {thickness} thick along axis {axis}, thinner than the halo rc + skin = {halo}"
    )]
    SubBoxTooThin {
        /// The axis (0 for x).
        axis: usize,
        /// The box's edge along it over the sub-boxes along it.
        thickness: f64,
        /// The interaction cutoff plus the neighbor skin.
        halo: f64,
    },
    /// A summed observable
    /// ([`Decomposed::sample_summed`](crate::simulation::Decomposed::sample_summed)) counts
    /// pairs so far apart that, with the neighbor skin its particles move in between
    /// rebuilds, a rank would need particles of sub-boxes that are not next to its own.
    #[error(
        "the observable reaches {reach} beyond a sub-box, farther than the sub-boxes are thick along axis {axis} ({thickness}): sample it on the gathered state (run_observed), or cut that axis into fewer sub-boxes"
    )]
    ReachBeyondNeighbors {
        /// The observable's reach (an RDF's range) plus the neighbor skin.
        reach: f64,
        /// The axis (0 for x).
        axis: usize,
        /// The box's edge along it over the sub-boxes along it.
        thickness: f64,
    },
    /// A rank asked for that the run does not have.
    #[error("rank {rank} asked for, but the run has {ranks} ranks (0 to {ranks} - 1)")]
    NoSuchRank {
        /// The rank asked for.
        rank: usize,
        /// The run's rank count.
        ranks: usize,
    },
    /// A decomposed run over MPI ranks asked for inside a job of a sweep over them: the sweep
    /// gives each rank other jobs, so the ranks would never meet in one run.
    #[error(
        "a run cannot be shared by the MPI ranks inside a job of a sweep over them: run the sweep's jobs in one process each, or the decomposed run outside the sweep"
    )]
    InsideSweep,
    /// The ranks were given different simulations: their states, steps, time steps or seeds
    /// differ (each rank must build the same one).
    #[error("the ranks were given different simulations (state, step, time step or seed)")]
    RanksDisagree,
}

/// Why a least-squares fit of [`rheology`](crate::rheology) failed ([`Error::Fit`]).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum FitError {
    /// Fewer points than the parameters plus one degree of freedom.
    #[error(
        "{points} points cannot fit {parameters} parameter(s) with a degree of freedom left: need at least {}",
        parameters + 1
    )]
    TooFewPoints {
        /// The points given.
        points: usize,
        /// The parameters fitted.
        parameters: usize,
    },
    /// Every point is at `phi = 0`, where the relative viscosity is 1 whatever `phi_m`.
    #[error("every point is at phi = 0, where the relative viscosity is 1 whatever phi_m")]
    AllAtZero,
    /// The curvature of `chi^2` is singular: the data do not constrain the parameters.
    #[error("the data do not constrain the parameters: the curvature of chi^2 is singular")]
    Singular,
    /// The search for `phi_m` found no minimum of `chi^2` inside `(max phi, 1]`.
    #[error("no minimum of chi^2 inside (max phi, 1]: the search ended at phi_m = {phi_m}")]
    NoMinimumInside {
        /// Where the search ended.
        phi_m: f64,
    },
    /// The fitted intrinsic viscosity is zero, so Huggins' `k_H = c_2 / [eta]^2` is undefined.
    #[error("the fitted [eta] is zero: k_H = c_2 / [eta]^2 is undefined")]
    ZeroIntrinsicViscosity,
    /// The intrinsic viscosity does not fall with the radius as a slip length makes it: the best
    /// slip length is beyond `10^4 R_min`.
    #[error(
        "the intrinsic viscosity does not fall with the radius as a slip length makes it: the best slip length is beyond 10^4 R_min"
    )]
    SlipLengthUndetermined,
    /// The standard error of `phi_m` exceeds the width `1 - max phi` of its range.
    #[error(
        "the data do not determine phi_m: its standard error {standard_error} exceeds the width {width} of its range (max phi, 1]"
    )]
    Undetermined {
        /// The standard error of `phi_m`.
        standard_error: f64,
        /// `1 - max phi`.
        width: f64,
    },
}

/// Why an ensemble sweep cannot run as asked, or one of its runs' results cannot be recorded
/// ([`Error::Sweep`]).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SweepError {
    /// `workers(0)`.
    #[error("a sweep needs at least one worker")]
    NoWorkers,
    /// A sweep over MPI ranks started while the ranks share a decomposed run
    /// (`simulation::MpiTransport`, feature `mpi`): its jobs would take the ranks
    /// that run needs.
    #[error(
        "a sweep over MPI ranks cannot run while the ranks share a decomposed run: end the run (drop its MpiTransport) first"
    )]
    InsideDecomposedRun,
    /// A point that serde_json cannot write (e.g. a map with non-string keys).
    #[error("point {index} cannot be written as JSON: {reason}")]
    PointNotJson {
        /// The point's index.
        index: usize,
        /// serde_json's message.
        reason: String,
    },
    /// Two points with the same JSON, whose results could not be told apart.
    #[error("points {first} and {second} are the same, {point}")]
    SamePoints {
        /// The first one's index.
        first: usize,
        /// The second one's index.
        second: usize,
        /// Their JSON.
        point: String,
    },
    /// A seed given twice.
    #[error("seed {seed} is given twice")]
    SeedTwice {
        /// The seed.
        seed: u64,
    },
    /// A run's result that serde_json cannot write.
    #[error("a result cannot be written as JSON: {reason}")]
    ResultNotJson {
        /// serde_json's message.
        reason: String,
    },
    /// A run's result that does not read back from its JSON (serde_json writes NaN and
    /// infinite floats as `null`).
    #[error(
        "the result of point {point} with seed {seed} does not read back from its JSON: {reason} (serde_json writes NaN and infinite floats as null)"
    )]
    ResultDoesNotReadBack {
        /// The point's JSON.
        point: String,
        /// The seed.
        seed: u64,
        /// serde_json's message.
        reason: String,
    },
    /// The results file is a pipe, a device or a directory.
    #[error("the results file {} is not a regular file", path.display())]
    NotARegularFile {
        /// The results file.
        path: PathBuf,
    },
    /// Another sweep holds the results file's lock.
    #[error("the results file {} is in use by another sweep", path.display())]
    FileInUse {
        /// The results file.
        path: PathBuf,
    },
    /// A rank of an MPI job was given other points or seeds than rank 0 (feature `mpi`).
    #[error(
        "rank {rank} has other points or seeds than rank 0: every rank must be given the same sweep"
    )]
    RanksDisagree {
        /// The first such rank.
        rank: usize,
    },
    /// MPI was finalised in this process (by an earlier sweep that initialised it) and cannot be
    /// initialised again (feature `mpi`).
    #[error(
        "MPI was finalised already in this process and cannot be initialised again; to run several sweeps in one MPI program, hold a dpd::ensemble::MpiSession over all of them"
    )]
    MpiFinalised,
    /// A message between the ranks of an MPI job does not read: a bug, or ranks of different
    /// builds of the crate (feature `mpi`).
    #[error("a malformed message between the MPI ranks{}", reason.as_ref().map(|r| format!(": {r}")).unwrap_or_default())]
    MalformedMessage {
        /// What did not read, where known.
        reason: Option<String>,
    },
}

/// Checks that `value` is strictly positive and finite.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, Error> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::NotPositive { name, value })
    }
}

/// Checks that a derived `value` is finite.
pub(crate) fn derived_finite(name: &'static str, value: f64) -> Result<f64, Error> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NotRepresentable { name, value })
    }
}

/// Checks that a derived `value` is positive and finite.
pub(crate) fn derived_positive(name: &'static str, value: f64) -> Result<f64, Error> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::NotRepresentable { name, value })
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, Error> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NotFinite { name, value })
    }
}
