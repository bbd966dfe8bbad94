//! [`SimulationBuilder`]: the settings of a simulation, their serde form, and `build`, which
//! checks them all and assembles a [`Simulation`].

use crate::body::{
    Bodies, BodySet, BodyShape, Coupling, HarmonicTether, Tether, check_colloid_size,
    check_overlaps, check_spring_time_step,
};

use crate::boundary::PeriodicBox;
use crate::error::{Error, positive};
use crate::force::{NoForce, PairForce};
use crate::integrate::{Integrator, VelocityVerlet};
use crate::neighbor::VerletList;
use crate::pair_loop::ForceWork;
use crate::parallel::{Balance, Threads};
use crate::particles::{ParticleSet, Particles};
use crate::rng::NoiseStream;
use crate::space::Space;
use crate::thermostat::{NoThermostat, PairThermostat};
use serde::de::{Error as _, IgnoredAny};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::Simulation;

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
pub(super) type BodyForces<S> = (Vec<<S as Space>::Vector>, Vec<<S as Space>::Angular>);

/// What an assembled simulation starts from ([`SimulationBuilder::assemble`]): its particles
/// (checked, in the imposed flow) and what a checkpoint carries into the first step.
pub(super) struct Start<S: Space> {
    pub(super) particles: ParticleSet<S>,
    /// The forces in particle-id order.
    pub(super) forces: Option<Vec<S::Vector>>,
    pub(super) body_forces: Option<BodyForces<S>>,
    /// The positions (in id order) and shear offset of the last neighbor build.
    pub(super) neighbor_reference: Option<(Vec<S::Vector>, f64)>,
}

/// Builds a [`Simulation`]; every setting is checked in [`build`](Self::build).
///
/// A builder's settings are data (serde): `box`, `particles`, `force`, `thermostat`,
/// `integrator`, `time_step`, `seed`, `neighbor_skin`, `species_masses` and `threads`, each
/// part checked on loading as by its constructor and the whole in `build`. The state a builder
/// from [`from_checkpoint`](Self::from_checkpoint) resumes (step, forces) is not part of it:
/// that is what a [`Checkpoint`](super::Checkpoint) is for.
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
    pub(super) settings: Settings<S>,
    pub(super) force: F,
    pub(super) thermostat: T,
    pub(super) integrator: I,
    pub(super) tether: B,
}

/// Everything a builder holds besides its four generic parts: one value, moved as a whole
/// when a part changes type, and the builder's serde form beside the parts. A new setting is a
/// field here (with its key and default as serde attributes, `#[serde(skip)]` if it is not
/// data) and its default in [`new`](Self::new).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
pub(super) struct Settings<S: Space> {
    #[serde(rename = "box")]
    pub(super) periodic_box: PeriodicBox<S>,
    #[serde(default)]
    pub(super) particles: Option<ParticleSet<S>>,
    /// The time step (required).
    #[serde(rename = "time_step", default)]
    pub(super) dt: Option<f64>,
    /// The seed of the pair noise.
    #[serde(default)]
    pub(super) seed: u64,
    /// The Verlet-list skin; chosen from the temperature when absent.
    #[serde(rename = "neighbor_skin", default)]
    pub(super) skin: Option<f64>,
    /// The mass of each species; empty for 1 each.
    #[serde(rename = "species_masses", default)]
    pub(super) masses: Vec<f64>,
    /// The thread count; rayon's global pool's when absent.
    #[serde(default)]
    pub(super) threads: Option<usize>,
    /// The step to start from (a checkpoint's; 0 otherwise).
    #[serde(skip)]
    pub(super) step: u64,
    /// The forces the integrator carries into the first step, in particle-id order (a
    /// checkpoint's); computed at the start when absent.
    #[serde(skip)]
    pub(super) forces: Option<Vec<S::Vector>>,
    /// The rigid bodies (colloids), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) bodies: Option<BodySet<S>>,
    /// What drives the bodies.
    #[serde(default, skip_serializing_if = "is_default")]
    pub(super) coupling: Coupling,
    /// The body masses and inertia as multiples of their constituents'.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub(super) body_mass_scale: f64,
    /// Whether the constituents of one body interact with each other.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub(super) interactions_within_bodies: bool,
    /// The bodies' forces and torques carried into the first step (a checkpoint's).
    #[serde(skip)]
    pub(super) body_forces: Option<BodyForces<S>>,
    /// The shear rate to impose, starting in the flow (not data: a sheared box is).
    #[serde(skip)]
    pub(super) shear_rate: Option<f64>,
    /// The positions (in id order) and shear offset of a checkpoint's last neighbor build.
    #[serde(skip)]
    pub(super) neighbor_reference: Option<(Vec<S::Vector>, f64)>,
}

impl<S: Space> Settings<S> {
    /// The defaults, in `periodic_box`.
    pub(super) fn new(periodic_box: PeriodicBox<S>) -> Self {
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
            body_mass_scale: one(),
            interactions_within_bodies: yes(),
            body_forces: None,
            shear_rate: None,
            neighbor_reference: None,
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

/// The serde form of a builder, as loaded: the settings and the parts under their keys, and
/// whatever else the input holds (refused: serde's `deny_unknown_fields` does not reach into a
/// flattened struct).
#[derive(Deserialize)]
#[serde(
    rename = "SimulationBuilder",
    bound(
        deserialize = "F: Deserialize<'de>, T: Deserialize<'de>, I: Deserialize<'de>, B: Deserialize<'de> + Default"
    )
)]
struct BuilderData<S: Space, F, T, I, B> {
    #[serde(flatten)]
    settings: Settings<S>,
    force: F,
    thermostat: T,
    integrator: I,
    #[serde(default)]
    tether: B,
    #[serde(flatten)]
    unknown: BTreeMap<String, IgnoredAny>,
}

/// [`BuilderData`] borrowed from a builder, to save it without copying; the tether only with
/// bodies, which it is part of.
#[derive(Serialize)]
#[serde(
    rename = "SimulationBuilder",
    bound(serialize = "F: Serialize, T: Serialize, I: Serialize, B: Serialize")
)]
struct BuilderDataRef<'a, S: Space, F, T, I, B> {
    #[serde(flatten)]
    settings: &'a Settings<S>,
    force: &'a F,
    thermostat: &'a T,
    integrator: &'a I,
    #[serde(skip_serializing_if = "Option::is_none")]
    tether: Option<&'a B>,
}

impl<S: Space, F: Serialize, T: Serialize, I: Serialize, B: Serialize> Serialize
    for SimulationBuilder<S, F, T, I, B>
{
    fn serialize<Z: serde::Serializer>(&self, serializer: Z) -> Result<Z::Ok, Z::Error> {
        BuilderDataRef {
            settings: &self.settings,
            force: &self.force,
            thermostat: &self.thermostat,
            integrator: &self.integrator,
            tether: self.settings.bodies.as_ref().map(|_| &self.tether),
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
        if let Some(key) = data.unknown.keys().next() {
            return Err(D::Error::custom(format!(
                "unknown field `{key}` of a simulation builder"
            )));
        }
        Ok(Self {
            settings: data.settings,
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

    /// The number of threads (default: as many as rayon's current pool has; the global pool
    /// honours `RAYON_NUM_THREADS`). The trajectory is bit-identical at any thread count.
    ///
    /// The simulation runs on a pool of threads of its own, and so does each clone of it, so
    /// that simulations run side by side from several threads never wait on one another.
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
        let (mut sim, start) = self.assemble()?;
        let Start {
            particles,
            forces,
            body_forces,
            neighbor_reference,
        } = start;
        let n = particles.len();
        sim.particles = Particles::from_set(particles);
        if sim.integrator.uses_predicted_velocities() {
            sim.particles.predicted_velocities = sim.particles.velocities.clone();
        }
        match neighbor_reference {
            Some((reference, offset)) if sim.integrator.splits_thermostat() => {
                sim.rebuild_neighbors_at(&reference, offset)?;
            }
            _ => sim.rebuild_neighbors(),
        }
        if !sim.restore_forces(forces.as_deref(), body_forces.as_ref(), n)? {
            sim.pair_forces::<false>(false, &[])?;
            sim.couple_bodies::<false>();
        }
        Ok(sim)
    }

    /// Every check of [`build`](Self::build) and the simulation it assembles, but without its
    /// particles (empty) and forces: what a built simulation starts from is returned beside it.
    #[expect(
        clippy::type_complexity,
        reason = "the simulation and its start, which build and build_decomposed take apart"
    )]
    pub(super) fn assemble(self) -> Result<(Simulation<S, F, T, I, B>, Start<S>), Error> {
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
            neighbor_reference,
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
        self.thermostat.check_species(species_count)?;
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
        let mut neighbors = VerletList::new(&periodic_box, cutoff, skin)?;
        if self.integrator.splits_thermostat() {
            neighbors.colour_cells();
        }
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
        let sim = Simulation {
            periodic_box,
            force: self.force,
            thermostat: self.thermostat,
            integrator: self.integrator,
            tether: self.tether,
            bodies,
            dt,
            step,
            noise: NoiseStream::new(seed),
            particles: Particles::empty(),
            masses,
            inverse_masses,
            neighbors,
            cutoff,
            neighbor_builds: 0,
            threads: Threads::new(threads)?,
            balance: Balance::default(),
            force_work: ForceWork::default(),
            pairwise: Default::default(),
        };
        let start = Start {
            particles: set,
            forces,
            body_forces,
            neighbor_reference,
        };
        Ok((sim, start))
    }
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
