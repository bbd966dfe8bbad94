//! Particles stored as a structure of arrays.
//!
//! [`Particles`] holds one array per field (position, velocity, force, id, species). The order of
//! the arrays changes whenever the simulation sorts particles by cell; a particle's `id` is its
//! stable label, so observables that follow particles use ids, never array slots. The inverse
//! table, [`Particles::slot_of_id`], is kept up to date with every reorder, so reading the
//! particles in id order costs no search and no allocation.
//!
//! [`ParticleSet`] is the input: positions, velocities and species, in id order.
//!
//! ```
//! use dpd::boundary::PeriodicBox;
//! use dpd::particles::ParticleSet;
//! use dpd::space::D3;
//! let b = PeriodicBox::<D3>::cubic(5.0)?;
//! let set = ParticleSet::random_fluid(&b, 3.0, 1.0, 7)?; // density 3, kT = 1, seed 7
//! assert_eq!(set.len(), 375);
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::boundary::PeriodicBox;
use crate::error::{Error, positive};
use crate::parallel::Threads;
use crate::space::Space;
use rand::SeedableRng;
use rand::distr::{Distribution, StandardUniform};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// The number of species a simulation supports: species indices are `0..MAX_SPECIES`. Per-species
/// arrays (the masses) are as long as the largest index, so an absurd index such as
/// `u32::MAX` must be refused before it allocates gigabytes.
pub const MAX_SPECIES: u32 = 1 << 16;

/// Input particles: positions, velocities and species, particle `k` getting id `k`.
///
/// As data it is three arrays of equal length; like any `ParticleSet`, it is checked against
/// the box when a simulation is built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
pub struct ParticleSet<S: Space> {
    /// Positions, inside the box (DPD length units).
    pub positions: Vec<S::Vector>,
    /// Velocities (DPD length / time units).
    pub velocities: Vec<S::Vector>,
    /// Species indices, one per particle.
    pub species: Vec<u32>,
}

impl<S: Space> ParticleSet<S> {
    /// Particles at rest, all of species 0, at the given positions.
    pub fn at_rest(positions: Vec<S::Vector>) -> Self {
        let n = positions.len();
        Self {
            positions,
            velocities: vec![S::zero(); n],
            species: vec![0; n],
        }
    }

    /// `round(density * volume)` particles of species 0 and unit mass at uniformly random
    /// positions, with Maxwell-Boltzmann velocities at temperature `kt` shifted to zero total
    /// momentum. Reproducible from `seed`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a bad density or temperature; [`Error::ParticleCount`] if the
    /// box holds fewer than two particles at that density.
    pub fn random_fluid(
        periodic_box: &PeriodicBox<S>,
        density: f64,
        kt: f64,
        seed: u64,
    ) -> Result<Self, Error> {
        let density = positive("number density", density)?;
        let kt = positive("temperature kT", kt)?;
        let count = (density * periodic_box.volume()).round();
        if !(2.0..=f64::from(u32::MAX)).contains(&count) {
            return Err(Error::ParticleCount(count as usize));
        }
        let count = count as usize;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let edges = periodic_box.edges();
        let mut positions = Vec::with_capacity(count);
        let mut velocities = Vec::with_capacity(count);
        for _ in 0..count {
            let mut p = S::zero();
            let mut v = S::zero();
            for axis in 0..S::DIM {
                let u: f64 = StandardUniform.sample(&mut rng);
                p[axis] = u * edges[axis];
                let g: f64 = StandardNormal.sample(&mut rng);
                v[axis] = g * kt.sqrt();
            }
            positions.push(periodic_box.wrap(p));
            velocities.push(v);
        }
        let mean = velocities.iter().fold(S::zero(), |acc, &v| acc + v) * (1.0 / count as f64);
        velocities.iter_mut().for_each(|v| *v -= mean);
        Ok(Self {
            positions,
            velocities,
            species: vec![0; count],
        })
    }

    /// The number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Checks lengths, positions (finite, inside the box), velocities (finite) and species
    /// (below [`MAX_SPECIES`]).
    pub(crate) fn validate(&self, periodic_box: &PeriodicBox<S>) -> Result<(), Error> {
        let n = self.positions.len();
        if n < 2 || n > u32::MAX as usize {
            return Err(Error::ParticleCount(n));
        }
        for (name, got) in [
            ("velocities", self.velocities.len()),
            ("species", self.species.len()),
        ] {
            if got != n {
                return Err(Error::LengthMismatch {
                    name,
                    got,
                    expected: n,
                });
            }
        }
        if let Some(index) = self
            .positions
            .iter()
            .position(|&p| !periodic_box.contains(p))
        {
            return Err(Error::PositionOutsideBox {
                index,
                position: format!("{:?}", self.positions[index]),
            });
        }
        if let Some(index) = self.velocities.iter().position(|&v| !S::is_finite(v)) {
            return Err(Error::VelocityNotFinite {
                index,
                velocity: format!("{:?}", self.velocities[index]),
            });
        }
        if let Some(&species) = self.species.iter().find(|&&s| s >= MAX_SPECIES) {
            return Err(Error::OutOfRange {
                name: "particle species",
                value: f64::from(species),
                range: "[0, MAX_SPECIES = 65536)",
            });
        }
        Ok(())
    }
}

/// The particles of a running simulation, one array per field, in cell order.
#[derive(Debug, Clone)]
pub struct Particles<S: Space> {
    pub(crate) positions: Vec<S::Vector>,
    pub(crate) velocities: Vec<S::Vector>,
    pub(crate) forces: Vec<S::Vector>,
    /// Scratch velocities an integrator may evaluate the forces with (the Groot-Warren
    /// predicted velocity); empty when unused.
    pub(crate) predicted_velocities: Vec<S::Vector>,
    pub(crate) ids: Vec<u32>,
    /// The slot of each id, the inverse of `ids`: `ids[slot_of_id[id]] == id`.
    pub(crate) slot_of_id: Vec<u32>,
    pub(crate) species: Vec<u32>,
    /// Scratch for reordering.
    scratch_vectors: Vec<S::Vector>,
    scratch_labels: Vec<u32>,
}

impl<S: Space> Particles<S> {
    pub(crate) fn from_set(set: ParticleSet<S>) -> Self {
        let n = set.positions.len();
        Self {
            positions: set.positions,
            velocities: set.velocities,
            forces: vec![S::zero(); n],
            predicted_velocities: Vec::new(),
            ids: (0..n as u32).collect(),
            slot_of_id: (0..n as u32).collect(),
            species: set.species,
            scratch_vectors: Vec::with_capacity(n),
            scratch_labels: Vec::with_capacity(n),
        }
    }

    /// No particles, for [`push`](Self::push).
    pub(crate) fn empty() -> Self {
        Self::from_set(ParticleSet::at_rest(Vec::new()))
    }

    /// Empties every array, keeping their capacity, for [`push`](Self::push).
    pub(crate) fn clear(&mut self) {
        self.positions.clear();
        self.velocities.clear();
        self.forces.clear();
        self.predicted_velocities.clear();
        self.ids.clear();
        self.slot_of_id.clear();
        self.species.clear();
    }

    /// Appends a particle with the id `id` (any id: a decomposed run's ranks hold some of
    /// them) and a zero force; `predicted` is stored only while predicted velocities are
    /// kept. Its slot is its label: `slot_of_id` is then indexed by the order of the pushes,
    /// and the reorders keep it so (they never read the ids).
    pub(crate) fn push(
        &mut self,
        id: u32,
        species: u32,
        position: S::Vector,
        velocity: S::Vector,
        predicted: Option<S::Vector>,
    ) {
        self.slot_of_id.push(self.positions.len() as u32);
        self.positions.push(position);
        self.velocities.push(velocity);
        self.forces.push(S::zero());
        if let Some(v) = predicted {
            self.predicted_velocities.push(v);
        }
        self.ids.push(id);
        self.species.push(species);
    }

    /// Makes room for `additional` more particles in every array (the predicted velocities'
    /// too, where `predicted`).
    pub(crate) fn reserve(&mut self, additional: usize, predicted: bool) {
        self.positions.reserve(additional);
        self.velocities.reserve(additional);
        self.forces.reserve(additional);
        if predicted {
            self.predicted_velocities.reserve(additional);
        }
        self.ids.reserve(additional);
        self.slot_of_id.reserve(additional);
        self.species.reserve(additional);
    }

    /// Puts `forces`, indexed by particle id, into the slots of the particles held.
    pub(crate) fn set_forces_by_id(&mut self, forces: &[S::Vector]) {
        for (force, &id) in self.forces.iter_mut().zip(&self.ids) {
            *force = forces[id as usize];
        }
    }

    /// The number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no particles (never true for a built simulation).
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Positions, in `[0, L)`.
    pub fn positions(&self) -> &[S::Vector] {
        &self.positions
    }

    /// Velocities.
    pub fn velocities(&self) -> &[S::Vector] {
        &self.velocities
    }

    /// The total force on each particle from the last force evaluation.
    pub fn forces(&self) -> &[S::Vector] {
        &self.forces
    }

    /// The stable id of the particle in each slot.
    pub fn ids(&self) -> &[u32] {
        &self.ids
    }

    /// The slot of each particle id, the inverse of [`ids`](Self::ids): particle `id` is in
    /// slot `slot_of_id()[id]`, so `ids()[slot_of_id()[id] as usize] == id`. Reading the
    /// arrays through it visits the particles in id order:
    ///
    /// ```
    /// # use dpd::prelude::*;
    /// # let b = PeriodicBox::<D2>::cubic(6.0)?;
    /// # let mut sim = Simulation::builder(b)
    /// #     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1)?)
    /// #     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
    /// #     .time_step(0.01)
    /// #     .build()?;
    /// # sim.run(10)?;
    /// let p = sim.particles();
    /// let positions_by_id: Vec<_> = p.slot_of_id().iter().map(|&k| p.positions()[k as usize]).collect();
    /// assert!(p.slot_of_id().iter().enumerate().all(|(id, &k)| p.ids()[k as usize] == id as u32));
    /// # assert_eq!(positions_by_id.len(), p.len());
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// The table is updated whenever the particles are sorted by cell.
    pub fn slot_of_id(&self) -> &[u32] {
        &self.slot_of_id
    }

    /// The slot of particle `id` now.
    #[inline]
    pub(crate) fn slot_of(&self, id: usize) -> usize {
        self.slot_of_id[id] as usize
    }

    /// The species of each particle.
    pub fn species(&self) -> &[u32] {
        &self.species
    }

    /// Reorders every array so that slot `k` holds what slot `order[k]` held, on `threads`;
    /// `destination` is the inverse permutation (the particle in slot `s` moves to slot
    /// `destination[s]`), from which the id-to-slot table is updated in place. The forces are
    /// left alone: a reorder is always followed by a force evaluation.
    pub(crate) fn permute(&mut self, order: &[u32], destination: &[u32], threads: &Threads) {
        debug_assert_eq!(order.len(), self.len());
        debug_assert_eq!(destination.len(), self.len());
        for array in [
            &mut self.positions,
            &mut self.velocities,
            &mut self.predicted_velocities,
        ] {
            if array.is_empty() {
                continue;
            }
            gather(array, &mut self.scratch_vectors, order, threads);
        }
        for array in [&mut self.ids, &mut self.species] {
            gather(array, &mut self.scratch_labels, order, threads);
        }
        threads.chunks_for_each(&mut self.slot_of_id, |_, slots| {
            for slot in slots {
                *slot = destination[*slot as usize];
            }
        });
    }
}

/// `array[k] = old array[order[k]]`, through `scratch`.
fn gather<T: Copy + Default + Send + Sync>(
    array: &mut Vec<T>,
    scratch: &mut Vec<T>,
    order: &[u32],
    threads: &Threads,
) {
    scratch.resize(order.len(), T::default());
    let source = &*array;
    threads.chunks_for_each(scratch, |first, chunk| {
        for (value, &k) in chunk.iter_mut().zip(&order[first..]) {
            *value = source[k as usize];
        }
    });
    std::mem::swap(array, scratch);
}
