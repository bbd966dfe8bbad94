//! [`Simulation`]: particles, box, interactions and integrator composed into a running system.
//!
//! ```
//! use dpd::prelude::*;
//! // The paper's 2D solvent: n = 9, rc = 1, kT = 1, sigma = 3, s = 1/2, a from eq 30.
//! let b = PeriodicBox::<D2>::cubic(6.0)?;
//! let mut sim = Simulation::builder(b)
//!     .particles(ParticleSet::random_fluid(&b, 9.0, 1.0, 42)?)
//!     .pair_force(SoftRepulsion::new(57.23 / 9.0, 1.0)?)
//!     .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, PowerLaw::new(0.5)?)?)
//!     .integrator(VelocityVerlet::new())
//!     .time_step(0.01)
//!     .seed(1)
//!     .build()?;
//! sim.run(200)?;
//! assert_eq!(sim.current_step(), 200);
//! assert!((sim.kinetic_temperature() - 1.0).abs() < 0.2);
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::body::{
    Bodies, BodySet, BodyShape, Coupling, HarmonicTether, Tether, check_colloid_size,
    check_overlaps,
};

use crate::boundary::PeriodicBox;
use crate::error::{Error, positive};
use crate::force::{NoForce, PairForce};
use crate::integrate::{Integrator, StepState, VelocityVerlet};
use crate::neighbor::VerletList;
use crate::observe::PressureTensor;
use crate::pair_loop::{self, ForceWork, Interactions, PairInputs, PairVirial};
use crate::parallel::{Balance, Threads};
use crate::particles::{ParticleSet, Particles};
use crate::rng::NoiseStream;
use crate::space::Space;
use crate::thermostat::{NoThermostat, PairThermostat};
use serde::{Deserialize, Serialize};

mod checkpoint;
pub use checkpoint::{CHECKPOINT_FORMAT_VERSION, Checkpoint};

mod observer;
pub use observer::{Every, Needs, ObserveFn, Observer, every, observe_fn};

mod view;
pub use view::View;

/// The skin used when neither the thermostat nor the initial velocities give a temperature to
/// choose one from (DPD length units).
pub const FALLBACK_SKIN: f64 = 0.3;

/// The automatic Verlet-list skin: about eight times the distance the fastest particle travels
/// in one step, so that the list is rebuilt every four steps or so, capped at `rc / 2`. In 3D a
/// skin above `0.6 rc` is replaced by none at all: a thick 3D list rebuilt every other step
/// costs more than a thin one rebuilt every step. These rules are what measured fastest on the
/// paper's 2D solvent and the Groot-Warren 3D fluid at dt = 0.005 to 0.04
/// (docs/performance.md).
///
/// The fastest of `N` particles at temperature `kT` moves at about
/// `sqrt(kT / m) sqrt(2 ln N + d)`, the tail of the Maxwell distribution.
fn automatic_skin(
    kt: f64,
    lightest_mass: f64,
    particles: usize,
    dim: usize,
    dt: f64,
    cutoff: f64,
) -> f64 {
    if kt.is_nan() || kt <= 0.0 {
        return FALLBACK_SKIN;
    }
    let fastest = (kt / lightest_mass).sqrt() * (2.0 * (particles as f64).ln() + dim as f64).sqrt();
    let skin = 8.0 * fastest * dt;
    if dim == 3 && skin > 0.6 * cutoff {
        0.0
    } else {
        skin.min(0.5 * cutoff)
    }
}

/// The forces and torques on the bodies, in body order.
type BodyForces<S> = (Vec<<S as Space>::Vector>, Vec<<S as Space>::Angular>);

/// Builds a [`Simulation`]; every setting is checked in [`build`](Self::build).
///
/// A builder's settings are data (serde): `box`, `particles`, `force`, `thermostat`,
/// `integrator`, `time_step`, `seed`, `neighbor_skin`, `species_masses` and `threads`, each
/// part checked on loading as by its constructor and the whole in `build`. The state a builder
/// from [`from_checkpoint`](Self::from_checkpoint) resumes (step, forces) is not part of it:
/// that is what a [`Checkpoint`] is for.
///
/// ```
/// use dpd::prelude::*;
/// let settings = r#"
///     time_step = 0.04
///     seed = 7
///     box = { edges = [5.0, 5.0, 5.0] }
///     force = { rc = 1.0, a = { uniform = 25.0 } }
///     thermostat = { gamma = 4.5, kT = 1.0, rc = 1.0, weight = { exponent = 2.0 } }
///     integrator = { lambda = 0.65 }
/// "#;
/// let builder: SimulationBuilder<D3, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet> =
///     toml::from_str(settings).unwrap();
/// let b = PeriodicBox::<D3>::cubic(5.0)?;
/// let mut sim = builder.particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 7)?).build()?;
/// sim.run(10)?;
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct SimulationBuilder<S: Space, F, T, I, B = HarmonicTether> {
    settings: Settings<S>,
    force: F,
    thermostat: T,
    integrator: I,
    tether: B,
}

/// Everything a builder holds besides its four generic parts: one value, moved as a whole
/// when a part changes type. A new setting is a field here and its default in
/// [`new`](Self::new); one that is data also gets its key in [`BuilderData`] and
/// [`BuilderDataRef`].
#[derive(Debug, Clone)]
struct Settings<S: Space> {
    periodic_box: PeriodicBox<S>,
    particles: Option<ParticleSet<S>>,
    /// The time step (required).
    dt: Option<f64>,
    /// The seed of the pair noise.
    seed: u64,
    /// The Verlet-list skin; chosen from the temperature when absent.
    skin: Option<f64>,
    /// The mass of each species; empty for 1 each.
    masses: Vec<f64>,
    /// The thread count; rayon's global pool's when absent.
    threads: Option<usize>,
    /// The step to start from (a checkpoint's; 0 otherwise).
    step: u64,
    /// The forces the integrator carries into the first step, in particle-id order (a
    /// checkpoint's); computed at the start when absent.
    forces: Option<Vec<S::Vector>>,
    /// The rigid bodies (colloids), if any.
    bodies: Option<BodySet<S>>,
    /// What drives the bodies.
    coupling: Coupling,
    /// The body masses and inertia as multiples of their constituents'.
    body_mass_scale: f64,
    /// Whether the constituents of one body interact with each other.
    interactions_within_bodies: bool,
    /// The bodies' forces and torques carried into the first step (a checkpoint's).
    body_forces: Option<BodyForces<S>>,
    /// The shear rate to impose, starting in the flow (not data: a sheared box is).
    shear_rate: Option<f64>,
}

impl<S: Space> Settings<S> {
    /// The defaults, in `periodic_box`.
    fn new(periodic_box: PeriodicBox<S>) -> Self {
        Self {
            periodic_box,
            particles: None,
            dt: None,
            seed: 0,
            skin: None,
            masses: Vec::new(),
            threads: None,
            step: 0,
            forces: None,
            bodies: None,
            coupling: Coupling::default(),
            body_mass_scale: 1.0,
            interactions_within_bodies: true,
            body_forces: None,
            shear_rate: None,
        }
    }
}

fn is_default<V: Default + PartialEq>(value: &V) -> bool {
    *value == V::default()
}

fn one() -> f64 {
    1.0
}

fn is_one(value: &f64) -> bool {
    *value == 1.0
}

fn yes() -> bool {
    true
}

fn is_true(value: &bool) -> bool {
    *value
}

/// The serde form of a builder, as loaded: the settings that are data (not the resumed step
/// and forces) and the three parts, under their keys.
#[derive(Deserialize)]
#[serde(
    rename = "SimulationBuilder",
    deny_unknown_fields,
    bound(
        deserialize = "F: Deserialize<'de>, T: Deserialize<'de>, I: Deserialize<'de>, B: Deserialize<'de> + Default"
    )
)]
struct BuilderData<S: Space, F, T, I, B> {
    #[serde(rename = "box")]
    periodic_box: PeriodicBox<S>,
    #[serde(default)]
    particles: Option<ParticleSet<S>>,
    force: F,
    thermostat: T,
    integrator: I,
    #[serde(default)]
    time_step: Option<f64>,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    neighbor_skin: Option<f64>,
    #[serde(default)]
    species_masses: Vec<f64>,
    #[serde(default)]
    threads: Option<usize>,
    #[serde(default)]
    bodies: Option<BodySet<S>>,
    #[serde(default)]
    tether: B,
    #[serde(default)]
    coupling: Coupling,
    #[serde(default = "one")]
    body_mass_scale: f64,
    #[serde(default = "yes")]
    interactions_within_bodies: bool,
}

/// [`BuilderData`] borrowed from a builder, to save it without copying.
#[derive(Serialize)]
#[serde(
    rename = "SimulationBuilder",
    bound(serialize = "F: Serialize, T: Serialize, I: Serialize, B: Serialize")
)]
struct BuilderDataRef<'a, S: Space, F, T, I, B> {
    #[serde(rename = "box")]
    periodic_box: &'a PeriodicBox<S>,
    particles: &'a Option<ParticleSet<S>>,
    force: &'a F,
    thermostat: &'a T,
    integrator: &'a I,
    time_step: Option<f64>,
    seed: u64,
    neighbor_skin: Option<f64>,
    species_masses: &'a [f64],
    threads: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bodies: &'a Option<BodySet<S>>,
    /// Only with bodies, which it is part of.
    #[serde(skip_serializing_if = "Option::is_none")]
    tether: Option<&'a B>,
    #[serde(skip_serializing_if = "is_default")]
    coupling: Coupling,
    #[serde(skip_serializing_if = "is_one")]
    body_mass_scale: f64,
    #[serde(skip_serializing_if = "is_true")]
    interactions_within_bodies: bool,
}

impl<S: Space, F: Serialize, T: Serialize, I: Serialize, B: Serialize> Serialize
    for SimulationBuilder<S, F, T, I, B>
{
    fn serialize<Z: serde::Serializer>(&self, serializer: Z) -> Result<Z::Ok, Z::Error> {
        let settings = &self.settings;
        BuilderDataRef {
            periodic_box: &settings.periodic_box,
            particles: &settings.particles,
            force: &self.force,
            thermostat: &self.thermostat,
            integrator: &self.integrator,
            time_step: settings.dt,
            seed: settings.seed,
            neighbor_skin: settings.skin,
            species_masses: &settings.masses,
            threads: settings.threads,
            bodies: &settings.bodies,
            tether: settings.bodies.as_ref().map(|_| &self.tether),
            coupling: settings.coupling,
            body_mass_scale: settings.body_mass_scale,
            interactions_within_bodies: settings.interactions_within_bodies,
        }
        .serialize(serializer)
    }
}

impl<'de, S: Space, F, T, I, B> Deserialize<'de> for SimulationBuilder<S, F, T, I, B>
where
    F: Deserialize<'de>,
    T: Deserialize<'de>,
    I: Deserialize<'de>,
    B: Deserialize<'de> + Default,
{
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let data = BuilderData::<S, F, T, I, B>::deserialize(deserializer)?;
        let mut settings = Settings::new(data.periodic_box);
        settings.particles = data.particles;
        settings.dt = data.time_step;
        settings.seed = data.seed;
        settings.skin = data.neighbor_skin;
        settings.masses = data.species_masses;
        settings.threads = data.threads;
        settings.bodies = data.bodies;
        settings.coupling = data.coupling;
        settings.body_mass_scale = data.body_mass_scale;
        settings.interactions_within_bodies = data.interactions_within_bodies;
        Ok(Self {
            settings,
            force: data.force,
            thermostat: data.thermostat,
            integrator: data.integrator,
            tether: data.tether,
        })
    }
}

impl<S: Space, F, T, I, B> SimulationBuilder<S, F, T, I, B> {
    /// The particles to start from. On a builder from a checkpoint this discards the
    /// checkpoint's forces, which are then computed for the new particles.
    pub fn particles(mut self, particles: ParticleSet<S>) -> Self {
        self.settings.particles = Some(particles);
        self.settings.forces = None;
        self
    }

    /// The conservative pair force (default: none).
    pub fn pair_force<F2: PairForce>(self, force: F2) -> SimulationBuilder<S, F2, T, I, B> {
        SimulationBuilder {
            settings: self.settings,
            force,
            thermostat: self.thermostat,
            integrator: self.integrator,
            tether: self.tether,
        }
    }

    /// The pairwise thermostat (default: none, NVE).
    pub fn thermostat<T2: PairThermostat>(
        self,
        thermostat: T2,
    ) -> SimulationBuilder<S, F, T2, I, B> {
        SimulationBuilder {
            settings: self.settings,
            force: self.force,
            thermostat,
            integrator: self.integrator,
            tether: self.tether,
        }
    }

    /// The integrator (default: plain velocity Verlet).
    pub fn integrator<I2: Integrator>(self, integrator: I2) -> SimulationBuilder<S, F, T, I2, B> {
        SimulationBuilder {
            settings: self.settings,
            force: self.force,
            thermostat: self.thermostat,
            integrator,
            tether: self.tether,
        }
    }

    /// The rigid bodies (colloids of the spring model, [`crate::body`]) to start from: their
    /// constituents are particles of [`particles`](Self::particles). On a builder from a
    /// checkpoint this discards the checkpoint's body forces, which are then computed anew.
    pub fn bodies(mut self, bodies: BodySet<S>) -> Self {
        self.settings.bodies = Some(bodies);
        self.settings.body_forces = None;
        self
    }

    /// The law that ties each constituent to its site (default: [`HarmonicTether`] with the
    /// paper's `H = 3000`).
    pub fn tether<B2: Tether>(self, tether: B2) -> SimulationBuilder<S, F, T, I, B2> {
        SimulationBuilder {
            settings: self.settings,
            force: self.force,
            thermostat: self.thermostat,
            integrator: self.integrator,
            tether,
        }
    }

    /// What drives the bodies (default: [`Coupling::Reaction`], the springs' reactions;
    /// [`Coupling::Paper`] is eqs 18-21 as the paper states them; see [`crate::body`]).
    pub fn coupling(mut self, coupling: Coupling) -> Self {
        self.settings.coupling = coupling;
        self
    }

    /// The mass and the moments of inertia of every body as a multiple of those of its
    /// constituents at their sites (default 1; see [`crate::body`] for what each coupling
    /// makes of it).
    pub fn body_mass_scale(mut self, scale: f64) -> Self {
        self.settings.body_mass_scale = scale;
        self
    }

    /// Whether the constituents of one body interact with each other (default: yes, as eq 20
    /// sums over every `j != i`). Without, their pair forces are left out exactly, bit for bit
    /// as if the pair loop had skipped them, and so is their pair energy.
    pub fn interactions_within_bodies(mut self, interact: bool) -> Self {
        self.settings.interactions_within_bodies = interact;
        self
    }

    /// The number of threads (default: all of rayon's global pool, which honours
    /// `RAYON_NUM_THREADS`). The trajectory is bit-identical at any thread count.
    ///
    /// With more than one, the other threads spin for work for as long as a call of
    /// [`run`](Simulation::run) lasts instead of sleeping between the parallel passes of a step
    /// (waking a thread costs tens of microseconds on a virtual machine). A spinning thread
    /// yields to the operating system when there is nothing to do, so other programs still get
    /// the cores, but it shows as busy. To run many small simulations side by side, give each
    /// one thread and run them in parallel instead.
    pub fn threads(mut self, threads: usize) -> Self {
        self.settings.threads = Some(threads);
        self
    }

    /// The time step `dt` (DPD time units); required.
    pub fn time_step(mut self, dt: f64) -> Self {
        self.settings.dt = Some(dt);
        self
    }

    /// The seed of the pair noise (default 0).
    pub fn seed(mut self, seed: u64) -> Self {
        self.settings.seed = seed;
        self
    }

    /// The Verlet-list skin (DPD length units): the list is rebuilt once some particle has
    /// moved more than half of it. With 0 there is no list, and the cells are rebuilt every
    /// step. The default is chosen from the temperature and the time step (see
    /// [`Simulation::neighbor_skin`]). The trajectory does not depend on it (forces are summed
    /// in fixed point).
    pub fn neighbor_skin(mut self, skin: f64) -> Self {
        self.settings.skin = Some(skin);
        self
    }

    /// The mass of each species (default: 1 for every species).
    pub fn species_masses(mut self, masses: Vec<f64>) -> Self {
        self.settings.masses = masses;
        self
    }

    /// Shears the box at `shear_rate` (`gamma_dot`, DPD inverse time units) with Lees-Edwards
    /// boundary conditions ([`PeriodicBox::with_shear_rate`]), starting in the imposed flow:
    /// the particles' and bodies' velocities are taken as peculiar velocities, and the
    /// streaming velocity `gamma_dot (y - L_y / 2) e_x` at their positions is added to them.
    /// From rest the flow would take about `n m L_y^2 / eta` to develop (thousands of time
    /// units in the paper's 40 x 40 box). The bodies' rotation is left as given; they pick up
    /// the flow's rotation `-gamma_dot / 2` within a few time units.
    ///
    /// Not part of the builder's data: a sheared box is (`box = { edges = [..], shear = {
    /// rate = 0.1, offset = 0.0 } }`), and starts from the velocities as given.
    ///
    /// ```
    /// use dpd::prelude::*;
    /// let b = PeriodicBox::<D2>::cubic(8.0)?;
    /// let mut sim = Simulation::builder(b)
    ///     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1)?)
    ///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
    ///     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?)
    ///     .time_step(0.01)
    ///     .shear_rate(0.1)
    ///     .build()?;
    /// sim.run(100)?;
    /// assert_eq!(sim.periodic_box().shear_rate(), 0.1);
    /// // The images above have slid 0.1 * 8 * 1.0 along x.
    /// assert!((sim.periodic_box().shear_offset() - 0.8).abs() < 1e-12);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn shear_rate(mut self, shear_rate: f64) -> Self {
        self.settings.shear_rate = Some(shear_rate);
        self
    }
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether>
    SimulationBuilder<S, F, T, I, B>
{
    /// Checks every setting and computes the initial forces.
    ///
    /// # Errors
    /// [`Error::Missing`] without particles or time step; [`Error::NotPositive`] for a bad time
    /// step or mass; [`Error::BoxTooSmall`] when an edge is shorter than twice the largest
    /// cutoff; [`Error::UnknownSpecies`] for a species the force or the masses do not cover;
    /// and the particle checks of [`ParticleSet`] (count, lengths, positions, velocities, species);
    /// from a checkpoint, [`Error::LengthMismatch`] or [`Error::NotFinite`] for its forces.
    ///
    /// With bodies: [`Error::Bodies`] when they do not fit the particles, [`Error::Overlap`]
    /// for two bodies closer than their radii together, [`Error::ColloidTooLarge`] for a body
    /// that would meet its own image, [`Error::NotPositive`] for a bad body mass scale,
    /// [`Error::TimeStepTooLarge`] when the springs' `omega dt` reaches 2.
    ///
    /// With [`shear_rate`](Self::shear_rate): [`Error::NotFinite`] for a rate that is not
    /// finite; [`Error::Shear`] on a builder that resumes a checkpoint.
    pub fn build(self) -> Result<Simulation<S, F, T, I, B>, Error> {
        let Settings {
            periodic_box,
            particles,
            dt,
            seed,
            skin,
            masses,
            threads,
            step,
            forces,
            bodies,
            coupling,
            body_mass_scale,
            interactions_within_bodies,
            body_forces,
            shear_rate,
        } = self.settings;
        let dt = positive("time step dt", dt.ok_or(Error::Missing("time step"))?)?;
        let mut set = particles.ok_or(Error::Missing("particles"))?;
        set.validate(&periodic_box)?;
        let mut bodies = bodies;
        let periodic_box = match shear_rate {
            None => periodic_box,
            Some(_) if forces.is_some() => {
                return Err(Error::Shear(
                    "a resumed run keeps its checkpoint's shear rate and offset; to change the \
                     rate, set it on the checkpoint's box (`with_shear_rate`) before resuming",
                ));
            }
            Some(rate) => {
                let sheared = periodic_box.with_shear_rate(rate)?;
                for (v, &r) in set.velocities.iter_mut().zip(&set.positions) {
                    *v += sheared.streaming_velocity(r);
                }
                for body in bodies.iter_mut().flat_map(|b| b.bodies.iter_mut()) {
                    body.velocity += sheared.streaming_velocity(body.position);
                }
                sheared
            }
        };
        let species_count = set.species.iter().max().map_or(1, |&s| s as usize + 1);
        self.force.check_species(species_count)?;
        let masses = if masses.is_empty() {
            vec![1.0; species_count]
        } else {
            masses
        };
        if masses.len() < species_count {
            return Err(Error::UnknownSpecies {
                species: (species_count - 1) as u32,
                count: masses.len(),
            });
        }
        let inverse_masses = masses
            .iter()
            .map(|&m| positive("particle mass", m).map(|m| 1.0 / m))
            .collect::<Result<Vec<_>, _>>()?;
        let cutoff = self.force.cutoff().max(self.thermostat.cutoff());
        let cutoff = positive("interaction cutoff", cutoff)
            .map_err(|_| Error::Missing("an interaction with a positive cutoff"))?;
        let skin = skin.unwrap_or_else(|| {
            let lightest = masses.iter().copied().fold(f64::INFINITY, f64::min);
            let kt = self.thermostat.temperature().unwrap_or_else(|| {
                let v2: f64 = set.velocities.iter().map(|&v| S::dot(v, v)).sum();
                lightest * v2 / (S::DIM * set.len()) as f64
            });
            automatic_skin(kt, lightest, set.len(), S::DIM, dt, cutoff)
        });
        let neighbors = VerletList::new(&periodic_box, cutoff, skin)?;
        let species_of_id = set.species.clone();
        let bodies = bodies.unwrap_or_default();
        check_overlaps(&periodic_box, &bodies)?;
        if let Some(widest) = bodies.shapes.iter().map(BodyShape::radius).reduce(f64::max) {
            check_colloid_size(&periodic_box, widest, cutoff)?;
        }
        let bodies = Bodies::from_set(
            bodies,
            &periodic_box,
            set.len(),
            |id| masses[species_of_id[id as usize] as usize],
            positive("body mass scale", body_mass_scale)?,
            coupling,
            interactions_within_bodies,
        )?;
        check_spring_time_step(&bodies, &self.tether, &masses, &species_of_id, dt)?;
        let mut particles = Particles::from_set(set);
        if self.integrator.uses_predicted_velocities() {
            particles.predicted_velocities = particles.velocities.clone();
        }
        let mut sim = Simulation {
            periodic_box,
            force: self.force,
            thermostat: self.thermostat,
            integrator: self.integrator,
            tether: self.tether,
            bodies,
            dt,
            step,
            noise: NoiseStream::new(seed),
            particles,
            masses,
            inverse_masses,
            neighbors,
            cutoff,
            neighbor_builds: 0,
            threads: Threads::new(threads)?,
            balance: Balance::default(),
            force_work: ForceWork::default(),
        };
        sim.rebuild_neighbors();
        // A checkpoint's forces resume it; new particles or new bodies need new forces.
        match (forces, body_forces) {
            (Some(forces), Some((body_forces, torques))) => {
                sim.restore_forces(&forces)?;
                sim.bodies.restore_forces(&body_forces, &torques)?;
            }
            (Some(forces), None) if sim.bodies.is_empty() => sim.restore_forces(&forces)?,
            _ => {
                sim.pair_forces::<false>(false)?;
                sim.couple_bodies::<false>();
            }
        }
        Ok(sim)
    }
}

/// A running DPD simulation in the space `S`, with conservative force `F`, thermostat `T`,
/// integrator `I` and, for the constituents of rigid bodies, tether law `B` (all statically
/// dispatched).
#[derive(Debug, Clone)]
pub struct Simulation<S: Space, F, T, I, B = HarmonicTether> {
    periodic_box: PeriodicBox<S>,
    force: F,
    thermostat: T,
    integrator: I,
    tether: B,
    /// The rigid bodies (none for a plain fluid).
    bodies: Bodies<S>,
    dt: f64,
    step: u64,
    noise: NoiseStream,
    particles: Particles<S>,
    masses: Vec<f64>,
    inverse_masses: Vec<f64>,
    neighbors: VerletList<S>,
    cutoff: f64,
    neighbor_builds: u64,
    threads: Threads,
    /// How the particles are shared among the threads, from their measured speed.
    balance: Balance,
    /// Buffers of the pair loop.
    force_work: ForceWork<S>,
}

impl<S: Space> Simulation<S, NoForce, NoThermostat, VelocityVerlet> {
    /// A builder for a simulation in `periodic_box`.
    pub fn builder(
        periodic_box: PeriodicBox<S>,
    ) -> SimulationBuilder<S, NoForce, NoThermostat, VelocityVerlet> {
        SimulationBuilder {
            settings: Settings::new(periodic_box),
            force: NoForce,
            thermostat: NoThermostat,
            integrator: VelocityVerlet::new(),
            tether: HarmonicTether::default(),
        }
    }
}

impl<S: Space, F, T, I, B> Simulation<S, F, T, I, B> {
    /// The tether law of the bodies' constituents.
    pub fn tether(&self) -> &B {
        &self.tether
    }

    /// The conservative pair force.
    pub fn pair_force(&self) -> &F {
        &self.force
    }

    /// The thermostat.
    pub fn thermostat(&self) -> &T {
        &self.thermostat
    }

    /// The integrator.
    pub fn integrator(&self) -> &I {
        &self.integrator
    }

    /// The number of threads the simulation runs on.
    pub fn thread_count(&self) -> usize {
        self.threads.count()
    }

    /// How many times the neighbor list was built (a measure of the skin's efficiency).
    pub fn neighbor_builds(&self) -> u64 {
        self.neighbor_builds
    }

    /// The Verlet-list skin in use: the one given to the builder, or by default about eight
    /// times the distance the fastest particle moves per step at the thermostat's temperature
    /// (or the initial velocities' if the thermostat has none), at most `rc / 2`, and in 3D
    /// zero when that exceeds `0.6 rc`; [`FALLBACK_SKIN`] when neither gives a temperature.
    /// Either way it is shrunk so that `cutoff + skin` is at most half the shortest box edge. The list is
    /// rebuilt once some particle has moved more than half the skin.
    pub fn neighbor_skin(&self) -> f64 {
        self.neighbors.skin()
    }
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether>
    Simulation<S, F, T, I, B>
{
    /// Advances one time step.
    ///
    /// # Errors
    /// [`Error::Unstable`] if a position or velocity became non-finite, a particle moved more
    /// than `cutoff + skin / 2` from where it was at the last neighbor build (so more than the
    /// cutoff in this step), a pair force is not finite or beyond `2^16`, or a particle is fast
    /// enough to cross the cutoff in one step. The state is then that of the failed step.
    pub fn step(&mut self) -> Result<(), Error> {
        self.run(1)
    }

    /// Advances one time step and returns the pressure tensor at its end, with the pair virial
    /// of the forces this step evaluated (the forces that act over the next step).
    ///
    /// # Errors
    /// As [`step`](Self::step).
    pub fn step_with_pressure(&mut self) -> Result<PressureTensor<S>, Error> {
        let threads = self.threads.clone();
        let virial = threads.install(|| self.advance::<true>())?;
        Ok(self.pressure_tensor_from(virial))
    }

    /// Advances `steps` time steps.
    ///
    /// # Errors
    /// As [`step`](Self::step), naming the step that failed.
    pub fn run(&mut self, steps: u64) -> Result<(), Error> {
        let threads = self.threads.clone();
        threads.install(|| (0..steps).try_for_each(|_| self.advance::<false>().map(|_| ())))
    }

    /// One time step, stage by stage.
    fn advance<const VIRIAL: bool>(&mut self) -> Result<PairVirial<S>, Error> {
        let step = self.step + 1;
        self.integrate_first_half();
        self.periodic_box.advance_shear(self.dt);
        self.bodies.first_half(self.dt, &self.periodic_box);
        self.wrap_positions();
        let moved2 = self.check_displacements(step)?;
        self.rebuild_if_needed(moved2);
        self.step = step;
        let mut virial = self.pair_forces::<VIRIAL>(self.integrator.uses_predicted_velocities())?;
        (virial.springs, virial.links) = self.couple_bodies::<VIRIAL>();
        self.integrate_second_half();
        self.bodies.second_half(self.dt);
        self.check_velocities(step)?;
        self.check_bodies(step)?;
        Ok(virial)
    }

    /// The integrator's first half ([`Integrator::before_forces`]), with the old forces.
    fn integrate_first_half(&mut self) {
        let integrator = &self.integrator;
        in_chunks(
            &self.threads,
            step_state(&mut self.particles, &self.inverse_masses, self.dt),
            &|state| integrator.before_forces(state),
        );
    }

    /// Puts every position back into the box; through a sheared boundary the x velocity (and
    /// the predicted one) changes by the velocity jump too.
    fn wrap_positions(&mut self) {
        let periodic_box = &self.periodic_box;
        in_chunks(
            &self.threads,
            step_state(&mut self.particles, &self.inverse_masses, self.dt),
            &|state| {
                for (k, r) in state.positions.iter_mut().enumerate() {
                    let (wrapped, dv) = periodic_box.wrap_moving(*r);
                    *r = wrapped;
                    if dv != 0.0 {
                        state.velocities[k][0] += dv;
                        if let Some(v) = state.predicted_velocities.get_mut(k) {
                            v[0] += dv;
                        }
                    }
                }
            },
        );
    }

    /// The largest squared displacement since the last neighbor build, or the error of `step`
    /// if a particle moved further than the list can follow (or a position is not finite).
    fn check_displacements(&self, step: u64) -> Result<f64, Error> {
        let moved2 = self.neighbors.max_displacement_squared(
            &self.periodic_box,
            &self.particles.positions,
            &self.threads,
        );
        let limit = self.cutoff + 0.5 * self.neighbors.skin();
        if moved2.is_nan() || moved2 > limit * limit {
            return Err(self.instability(step));
        }
        Ok(moved2)
    }

    /// Rebuilds the neighbor structure (sorting the particles) if some particle moved more
    /// than half the skin (`moved2` is the largest squared displacement).
    fn rebuild_if_needed(&mut self, moved2: f64) {
        if self.neighbors.needs_rebuild(&self.periodic_box, moved2) {
            self.rebuild_neighbors();
        }
    }

    /// The integrator's second half ([`Integrator::after_forces`]), with the new forces.
    fn integrate_second_half(&mut self) {
        let integrator = &self.integrator;
        in_chunks(
            &self.threads,
            step_state(&mut self.particles, &self.inverse_masses, self.dt),
            &|state| integrator.after_forces(state),
        );
    }

    /// The error of `step` if a velocity is not finite or fast enough to cross the cutoff in
    /// one step.
    fn check_velocities(&self, step: u64) -> Result<(), Error> {
        // A particle fast enough to cross the cutoff in one step would pass through others
        // without interacting; the displacement check alone misses one that moves by nearly a
        // whole box edge, which looks small through the minimum image.
        let reach2 = (self.cutoff / self.dt).powi(2);
        let velocities = &self.particles.velocities;
        let first_too_fast = self.threads.map_reduce(
            velocities.len(),
            |range| {
                let first = range.start;
                velocities[range]
                    .iter()
                    .position(|&v| {
                        let v2 = S::dot(v, v);
                        v2.is_nan() || v2 > reach2
                    })
                    .map_or(usize::MAX, |k| first + k)
            },
            usize::min,
            || usize::MAX,
        );
        if first_too_fast == usize::MAX {
            return Ok(());
        }
        let k = first_too_fast;
        let what = if S::is_finite(velocities[k]) {
            "is fast enough to cross the interaction cutoff in one step"
        } else {
            "has a non-finite velocity"
        };
        Err(Error::Unstable {
            step,
            id: self.particles.ids[k],
            what,
        })
    }

    /// The bodies' forces and torques from the pair forces just evaluated, and the tether
    /// forces added to the constituents'; the tether virial when `VIRIAL`.
    fn couple_bodies<const VIRIAL: bool>(&mut self) -> (S::Tensor, S::Tensor) {
        let p = &mut self.particles;
        self.bodies.couple::<B, VIRIAL>(
            &self.threads,
            &self.periodic_box,
            &self.tether,
            &p.positions,
            &mut p.forces,
            &p.slot_of_id,
        )
    }

    /// The error of `step` if a body's state is no longer finite.
    fn check_bodies(&self, step: u64) -> Result<(), Error> {
        match self.bodies.first_non_finite() {
            None => Ok(()),
            Some(k) => Err(Error::Unstable {
                step,
                id: self.bodies.constituents(k)[0],
                what: "is a constituent of a body whose motion became non-finite",
            }),
        }
    }

    /// Recomputes [`particles().forces()`](Particles::forces) at the current positions and
    /// velocities with the noise of the current step, as a step does after moving the
    /// particles. The state is otherwise unchanged; useful to time the pair loop.
    ///
    /// # Errors
    /// [`Error::Unstable`] if a pair force is not finite or beyond `2^16` force units.
    pub fn evaluate_forces(&mut self) -> Result<(), Error> {
        self.pair_forces::<false>(false)?;
        self.couple_bodies::<false>();
        Ok(())
    }

    fn instability(&self, step: u64) -> Error {
        let p = &self.particles;
        let moved = |k: usize| {
            let d = self
                .periodic_box
                .separation(p.positions[k], self.neighbors.reference(k));
            let d2 = S::dot(d, d);
            if d2.is_nan() { f64::INFINITY } else { d2 }
        };
        let k = (0..p.len())
            .max_by(|&a, &b| moved(a).total_cmp(&moved(b)))
            .unwrap_or(0);
        let what = if S::is_finite(p.positions[k]) {
            "moved further than the interaction cutoff in one step"
        } else {
            "has a non-finite position"
        };
        Error::Unstable {
            step,
            id: p.ids[k],
            what,
        }
    }

    fn rebuild_neighbors(&mut self) {
        let shares = self.neighbors.segments().iter().map(|s| s.particles.len());
        self.balance
            .update(shares.zip(self.force_work.take_busy_seconds()));
        self.neighbors.rebuild(
            &self.periodic_box,
            &mut self.particles,
            &self.threads,
            &self.balance,
        );
        self.neighbor_builds += 1;
    }

    fn pair_forces<const VIRIAL: bool>(&mut self, predicted: bool) -> Result<PairVirial<S>, Error> {
        let p = &mut self.particles;
        let velocities = if predicted {
            &p.predicted_velocities
        } else {
            &p.velocities
        };
        let inputs = PairInputs {
            positions: &p.positions,
            velocities,
            ids: &p.ids,
            species: &p.species,
        };
        let interactions = Interactions {
            force: &self.force,
            thermostat: &self.thermostat,
            noise: self.noise.at_step(self.step, self.dt),
        };
        let mut virial = pair_loop::evaluate::<S, F, T, VIRIAL>(
            &self.periodic_box,
            &self.neighbors,
            &inputs,
            &interactions,
            &mut self.force_work,
            &self.threads,
            &mut p.forces,
        )
        .map_err(|slot| Error::Unstable {
            step: self.step,
            id: p.ids[slot],
            what: "felt a pair force that is not finite or beyond 2^16 force units",
        })?;
        if !self.bodies.interact_within() {
            pair_loop::subtract_pairs::<S, F, T, VIRIAL>(
                &self.periodic_box,
                &inputs,
                &interactions,
                self.bodies.pairs_within(&p.slot_of_id),
                &mut p.forces,
                &mut virial,
            );
        }
        Ok(virial)
    }

    fn pressure_tensor_from(&self, virial: PairVirial<S>) -> PressureTensor<S> {
        let p = &self.particles;
        let mean = view::mean_peculiar_velocity(self);
        let mut kinetic = S::zero_tensor();
        for (k, &s) in p.species.iter().enumerate() {
            let peculiar = self.peculiar_velocity(k) - mean;
            kinetic += S::scale_tensor(S::outer(peculiar, peculiar), self.masses[s as usize]);
        }
        // Bodies driven by the springs' reactions carry momentum of their own.
        let b = &self.bodies;
        if b.coupling() == Coupling::Reaction {
            for ((&v, &r), &m) in b.velocities().iter().zip(b.positions()).zip(b.masses()) {
                let peculiar = v - self.periodic_box.streaming_velocity(r) - mean;
                kinetic += S::scale_tensor(S::outer(peculiar, peculiar), m);
            }
        }
        let inverse_volume = 1.0 / self.periodic_box.volume();
        PressureTensor::new(
            S::scale_tensor(kinetic, inverse_volume),
            S::scale_tensor(virial.conservative, inverse_volume),
            S::scale_tensor(virial.dissipative, inverse_volume),
            S::scale_tensor(virial.random, inverse_volume),
            S::scale_tensor(virial.springs, inverse_volume),
            S::scale_tensor(virial.links, inverse_volume),
        )
    }
}

fn step_state<'a, S: Space>(
    p: &'a mut Particles<S>,
    inverse_masses: &'a [f64],
    dt: f64,
) -> StepState<'a, S> {
    StepState {
        positions: &mut p.positions,
        velocities: &mut p.velocities,
        predicted_velocities: &mut p.predicted_velocities,
        forces: &p.forces,
        species: &p.species,
        inverse_masses,
        dt,
    }
}

/// Calls `work` on consecutive runs of about [`Threads::share`] particles of `state`, in
/// parallel where possible (the integrator's contract: particles are independent within a half
/// step).
fn in_chunks<S: Space>(
    threads: &Threads,
    state: StepState<'_, S>,
    work: &(impl Fn(StepState<'_, S>) + Sync),
) {
    let share = threads.share(state.positions.len());
    in_runs(threads, state, share, work);
}

fn in_runs<S: Space>(
    threads: &Threads,
    state: StepState<'_, S>,
    share: usize,
    work: &(impl Fn(StepState<'_, S>) + Sync),
) {
    let n = state.positions.len();
    if threads.count() == 1 || n <= share {
        return work(state);
    }
    // Split at a multiple of the share, so that the runs are those of the other passes.
    let mid = share * n.div_ceil(share).div_ceil(2);
    let (positions_a, positions_b) = state.positions.split_at_mut(mid);
    let (velocities_a, velocities_b) = state.velocities.split_at_mut(mid);
    let predicted = state.predicted_velocities;
    let (predicted_a, predicted_b) =
        predicted.split_at_mut(if predicted.is_empty() { 0 } else { mid });
    let (forces_a, forces_b) = state.forces.split_at(mid);
    let (species_a, species_b) = state.species.split_at(mid);
    let half = |positions, velocities, predicted_velocities, forces, species| StepState {
        positions,
        velocities,
        predicted_velocities,
        forces,
        species,
        inverse_masses: state.inverse_masses,
        dt: state.dt,
    };
    let a = half(positions_a, velocities_a, predicted_a, forces_a, species_a);
    let b = half(positions_b, velocities_b, predicted_b, forces_b, species_b);
    threads.join(
        || in_runs(threads, a, share, work),
        || in_runs(threads, b, share, work),
    );
}

/// Refuses a time step at which velocity Verlet cannot follow a tether's oscillation:
/// `omega^2 = k / m` for a constituent on a site that moves regardless of it (the paper's
/// coupling), `k (1/m + p/M)` when the body feels the `p` springs' reactions.
fn check_spring_time_step<S: Space, B: Tether>(
    bodies: &Bodies<S>,
    tether: &B,
    masses: &[f64],
    species_of_id: &[u32],
    dt: f64,
) -> Result<(), Error> {
    let stiffness = positive("tether stiffness", tether.max_stiffness())?;
    let worst = (0..bodies.len())
        .map(|k| {
            let ids = bodies.constituents(k);
            let m = masses[species_of_id[ids[0] as usize] as usize];
            let body = match bodies.coupling() {
                Coupling::Paper => 0.0,
                Coupling::Reaction => ids.len() as f64 / bodies.masses()[k],
            };
            stiffness * (1.0 / m + body)
        })
        .fold(0.0, f64::max);
    let omega = worst.sqrt();
    if omega * dt >= 2.0 {
        return Err(Error::TimeStepTooLarge {
            dt,
            what: "the tethers of the bodies' constituents",
            omega,
            omega_dt: omega * dt,
        });
    }
    Ok(())
}
