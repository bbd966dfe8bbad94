//! [`View`]: what code outside the step sees of a simulation (observers, writers, samplers),
//! and the measures of its state: momentum, energies, temperatures, the state hash.
//!
//! A [`Simulation`] has five type parameters, one per physics part, so that the step is
//! monomorphised; a view has one, the space. Observers and writers ([`crate::io`],
//! [`crate::observe`]) take `&dyn View<S>` and so work with any force, thermostat, integrator
//! and tether, without naming them: one virtual call per observation, none per pair of the
//! step. The parts appear as trait objects ([`pair_force`](View::pair_force),
//! [`thermostat`](View::thermostat), [`tether`](View::tether)); the typed parts are
//! [`Simulation`]'s own methods of the same names.
//!
//! ```
//! use dpd::prelude::*;
//! /// Any simulation of 2D particles, whatever its physics.
//! fn describe(sim: &dyn View<D2>) -> String {
//!     format!("step {} kT {:.2}", sim.current_step(), sim.kinetic_temperature())
//! }
//! let b = PeriodicBox::<D2>::cubic(5.0)?;
//! let sim = Simulation::builder(b)
//!     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1)?)
//!     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
//!     .time_step(0.01)
//!     .build()?;
//! assert!(describe(&sim).starts_with("step 0"));
//! # Ok::<(), dpd::Error>(())
//! ```

use super::Simulation;
use crate::body::{Bodies, Tether};
use crate::boundary::PeriodicBox;
use crate::force::PairForce;
use crate::integrate::Integrator;
use crate::particles::Particles;
use crate::space::Space;
use crate::thermostat::PairThermostat;

/// A read-only view of a simulation in the space `S`: its box, particles and bodies, step and
/// time, its parts as trait objects, and the measures of its state (provided methods, computed
/// from the rest). DPD units throughout.
///
/// Whole-system measures (particles and bodies) have the plain names (`momentum`,
/// `kinetic_energy`, `potential_energy`, `total_mass`); the particles' part is `particle_*`,
/// the bodies' is on [`Bodies`].
pub trait View<S: Space> {
    /// The periodic box (with its shear, if any).
    fn periodic_box(&self) -> &PeriodicBox<S>;
    /// The particles, in the simulation's current (cell) order.
    fn particles(&self) -> &Particles<S>;
    /// The rigid bodies (colloids), in body order; empty for a plain fluid.
    fn bodies(&self) -> &Bodies<S>;
    /// The mass of each species.
    fn species_masses(&self) -> &[f64];
    /// The number of steps taken since the start.
    fn current_step(&self) -> u64;
    /// The time step `dt`.
    fn time_step(&self) -> f64;
    /// The seed of the pair noise.
    fn seed(&self) -> u64;
    /// The conservative pair force.
    fn pair_force(&self) -> &dyn PairForce;
    /// The thermostat (its cutoff, its temperature `kT` if it has one, its pair forces).
    fn thermostat(&self) -> &dyn PairThermostat;
    /// The tether law of the bodies' constituents.
    fn tether(&self) -> &dyn Tether;
    /// The conservative potential energy, summed over the pairs closer than the force's
    /// cutoff. Coincident pairs count, with `U(0)`, although they feel no force (the pair loop
    /// has no direction for them).
    fn pair_energy(&self) -> f64;
    /// The energy of the constituents' tethers to their bodies' sites (zero without bodies).
    fn tether_energy(&self) -> f64;

    /// The simulated time, `steps * dt`.
    fn time(&self) -> f64 {
        self.current_step() as f64 * self.time_step()
    }

    /// The potential energy: the conservative [`pair_energy`](Self::pair_energy) plus the
    /// [`tether_energy`](Self::tether_energy).
    fn potential_energy(&self) -> f64 {
        self.pair_energy() + self.tether_energy()
    }

    /// The momentum of particles and bodies, `sum m v + sum M V`: conserved to round-off
    /// with [`Coupling::Reaction`](crate::body::Coupling::Reaction) (see [`crate::body`]);
    /// without bodies, the particles'.
    ///
    /// ```
    /// use dpd::prelude::*;
    /// let b = PeriodicBox::<D2>::cubic(6.0)?;
    /// let mut sim = Simulation::builder(b)
    ///     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 2)?)
    ///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
    ///     .time_step(0.01)
    ///     .build()?;
    /// let before = sim.momentum();
    /// sim.run(50)?;
    /// // Pair forces are exact opposites (fixed-point sums): momentum is conserved to round-off.
    /// assert!((sim.momentum() - before).length() < 1e-10);
    /// assert_eq!(sim.momentum(), sim.particle_momentum());
    /// # Ok::<(), dpd::Error>(())
    /// ```
    fn momentum(&self) -> S::Vector {
        self.particle_momentum() + self.bodies().momentum()
    }

    /// The particles' momentum `sum m v` (the constituents of bodies included, the bodies not).
    fn particle_momentum(&self) -> S::Vector {
        let (p, masses) = (self.particles(), self.species_masses());
        p.velocities()
            .iter()
            .zip(p.species())
            .fold(S::zero(), |acc, (&v, &s)| acc + v * masses[s as usize])
    }

    /// The mass of particles and bodies.
    fn total_mass(&self) -> f64 {
        self.particle_mass() + self.bodies().masses().iter().sum::<f64>()
    }

    /// The particles' mass `sum m` (the constituents of bodies included, the bodies not).
    fn particle_mass(&self) -> f64 {
        let masses = self.species_masses();
        self.particles()
            .species()
            .iter()
            .map(|&s| masses[s as usize])
            .sum()
    }

    /// The centre-of-mass velocity of particles and bodies, [`momentum`](Self::momentum) over
    /// [`total_mass`](Self::total_mass).
    fn centre_of_mass_velocity(&self) -> S::Vector {
        self.momentum() * (1.0 / self.total_mass())
    }

    /// The kinetic energy of particles and bodies (the bodies' translation and rotation);
    /// without bodies, the particles'.
    fn kinetic_energy(&self) -> f64 {
        let bodies = self.bodies();
        self.particle_kinetic_energy() + bodies.translational_energy() + bodies.rotational_energy()
    }

    /// The particles' kinetic energy `sum m v^2 / 2`.
    fn particle_kinetic_energy(&self) -> f64 {
        let (p, masses) = (self.particles(), self.species_masses());
        0.5 * p
            .velocities()
            .iter()
            .zip(p.species())
            .map(|(&v, &s)| masses[s as usize] * S::dot(v, v))
            .sum::<f64>()
    }

    /// The particles' kinetic temperature `sum m |V|^2 / (d (N - 1))` of their peculiar
    /// velocities `V` ([`peculiar_velocity`](Self::peculiar_velocity)): the centre-of-mass
    /// motion carries `d` of the `d N` degrees of freedom, and pairwise forces conserve it. The
    /// bodies' temperatures are [`body_translational_temperature`] and
    /// [`Bodies::rotational_temperature`].
    ///
    /// [`body_translational_temperature`]: Self::body_translational_temperature
    fn kinetic_temperature(&self) -> f64 {
        let (p, masses) = (self.particles(), self.species_masses());
        let dof = S::DIM as f64 * (p.len() as f64 - 1.0);
        if !self.periodic_box().is_sheared() {
            let momentum = self.particle_momentum();
            let peculiar = self.particle_kinetic_energy()
                - 0.5 * S::dot(momentum, momentum) / self.particle_mass();
            return 2.0 * peculiar / dof;
        }
        let mean = mean_peculiar_velocity(self);
        let sum: f64 = (0..p.len())
            .map(|k| {
                let v = self.peculiar_velocity(k) - mean;
                masses[p.species()[k] as usize] * S::dot(v, v)
            })
            .sum();
        sum / dof
    }

    /// The velocity of the particle in slot `k` relative to the imposed flow,
    /// `v - gamma_dot (y - L_y / 2) e_x` in a sheared box (its velocity otherwise). The
    /// peculiar velocity of temperatures and of the kinetic stress is this, less its
    /// mass-weighted mean over the particles (the centre-of-mass velocity without shear).
    ///
    /// ```
    /// use dpd::prelude::*;
    /// let b = PeriodicBox::<D2>::cubic(6.0)?;
    /// let sim = Simulation::builder(b)
    ///     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 2)?)
    ///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
    ///     .time_step(0.01)
    ///     .shear_rate(0.5)
    ///     .build()?;
    /// // The builder added the flow to the thermal velocities; this takes it back out.
    /// let p = sim.particles();
    /// let u = sim.periodic_box().streaming_velocity(p.positions()[0]);
    /// assert_eq!(sim.peculiar_velocity(0), p.velocities()[0] - u);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    fn peculiar_velocity(&self, k: usize) -> S::Vector {
        let p = self.particles();
        p.velocities()[k] - self.periodic_box().streaming_velocity(p.positions()[k])
    }

    /// The bodies' translational temperature, their centre velocities measured against the
    /// particles' mean velocity and the imposed flow ([`peculiar_velocity`]); `None` without
    /// bodies.
    ///
    /// [`peculiar_velocity`]: Self::peculiar_velocity
    fn body_translational_temperature(&self) -> Option<f64> {
        let mean = mean_peculiar_velocity(self);
        let b = self.periodic_box();
        self.bodies()
            .translational_temperature(|r| mean + b.streaming_velocity(r))
    }

    /// The mean squared extension `<|r_i - r_site|^2>` of the constituents' tethers (DPD
    /// length units squared); `None` without bodies.
    fn mean_squared_extension(&self) -> Option<f64> {
        let p = self.particles();
        let (sum, count) = self
            .bodies()
            .extensions(self.periodic_box(), p.positions(), p.slot_of_id())
            .fold((0.0, 0usize), |(sum, count), d| {
                (sum + S::dot(d, d), count + 1)
            });
        (count > 0).then(|| sum / count as f64)
    }

    /// Each constituent's extension `r_i - r_site` (DPD length units), body by body in the
    /// order of [`Bodies::constituents`].
    fn tether_extensions(&self) -> impl Iterator<Item = S::Vector> + '_
    where
        Self: Sized,
    {
        let p = self.particles();
        self.bodies()
            .extensions(self.periodic_box(), p.positions(), p.slot_of_id())
    }

    /// A 64-bit FNV-1a hash of the bit patterns of every position and velocity (and of the
    /// bodies' positions, velocities, orientations and angular momenta), in particle-id order:
    /// equal hashes mean (with overwhelming probability) bit-identical states, so runs with
    /// different thread counts, or a restart, can be compared cheaply.
    fn state_hash(&self) -> u64 {
        let p = self.particles();
        let hash = hash_particles::<S>(p.slot_of_id().iter().map(|&slot| {
            let slot = slot as usize;
            (p.positions()[slot], p.velocities()[slot])
        }));
        hash_bodies(hash, self.bodies())
    }
}

/// The mass-weighted mean of [`View::peculiar_velocity`] over the particles: the
/// centre-of-mass velocity, bit for bit, without shear.
pub(super) fn mean_peculiar_velocity<S: Space>(view: &(impl View<S> + ?Sized)) -> S::Vector {
    let (p, masses) = (view.particles(), view.species_masses());
    let momentum = (0..p.len()).fold(S::zero(), |acc, k| {
        acc + view.peculiar_velocity(k) * masses[p.species()[k] as usize]
    });
    momentum * (1.0 / view.particle_mass())
}

/// The FNV-1a hash of the bits of the particles' positions and velocities, `(r, v)` in id
/// order: [`View::state_hash`] of a state without bodies.
pub(super) fn hash_particles<S: Space>(
    states: impl Iterator<Item = (S::Vector, S::Vector)>,
) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for (r, v) in states {
        for x in [r, v] {
            for axis in 0..S::DIM {
                fnv1a(&mut hash, x[axis]);
            }
        }
    }
    hash
}

/// `hash` with the bits of the bodies' positions, velocities, orientations and angular
/// momenta folded in, body by body: the rest of [`View::state_hash`].
pub(super) fn hash_bodies<S: Space>(mut hash: u64, b: &Bodies<S>) -> u64 {
    for k in 0..b.len() {
        for v in [b.positions()[k], b.velocities()[k]] {
            for axis in 0..S::DIM {
                fnv1a(&mut hash, v[axis]);
            }
        }
        let (q, l) = (b.orientations()[k], b.angular_momenta()[k]);
        for x in S::rotation_components(q)
            .into_iter()
            .chain(S::angular_components(l))
        {
            fnv1a(&mut hash, x);
        }
    }
    hash
}

/// Folds the bits of `x` into an FNV-1a hash.
fn fnv1a(hash: &mut u64, x: f64) {
    for byte in x.to_bits().to_le_bytes() {
        *hash = (*hash ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
    }
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether>
    Simulation<S, F, T, I, B>
{
    /// Calls `visit(i, j, energy)` for every pair of slots within the conservative force's
    /// cutoff that it acts on (not two constituents of one body whose constituents do not
    /// interact), once, in the order of the slots and their candidates.
    pub(crate) fn for_each_pair_energy(&self, mut visit: impl FnMut(usize, usize, f64)) {
        let p = &self.particles;
        let cutoff = self.force.cutoff();
        let b = &self.bodies;
        let same_body = |i: usize, j: usize| {
            !b.interact_within()
                && b.body_of(p.ids[i])
                    .is_some_and(|k| b.body_of(p.ids[j]) == Some(k))
        };
        for i in 0..p.len() {
            self.neighbors.for_each_candidate(i, |j| {
                let d = self.periodic_box.separation(p.positions[i], p.positions[j]);
                let r = S::dot(d, d).sqrt();
                if r < cutoff && !same_body(i, j) {
                    visit(i, j, self.force.energy(p.species[i], p.species[j], r));
                }
            });
        }
    }
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether> View<S>
    for Simulation<S, F, T, I, B>
{
    fn periodic_box(&self) -> &PeriodicBox<S> {
        &self.periodic_box
    }

    fn particles(&self) -> &Particles<S> {
        &self.particles
    }

    fn bodies(&self) -> &Bodies<S> {
        &self.bodies
    }

    fn species_masses(&self) -> &[f64] {
        &self.masses
    }

    fn current_step(&self) -> u64 {
        self.step
    }

    fn time_step(&self) -> f64 {
        self.dt
    }

    fn seed(&self) -> u64 {
        self.noise.seed()
    }

    fn pair_force(&self) -> &dyn PairForce {
        &self.force
    }

    fn thermostat(&self) -> &dyn PairThermostat {
        &self.thermostat
    }

    fn tether(&self) -> &dyn Tether {
        &self.tether
    }

    fn pair_energy(&self) -> f64 {
        let mut energy = 0.0;
        self.for_each_pair_energy(|_, _, e| energy += e);
        energy
    }

    fn tether_energy(&self) -> f64 {
        let p = &self.particles;
        self.bodies.tether_energy(
            &self.periodic_box,
            &self.tether,
            &p.positions,
            &p.slot_of_id,
        )
    }
}
