//! Domain decomposition: one simulation shared by several ranks, each owning the particles of
//! one slab of the box ([`Decomposed`], which says how).

mod transport;
pub use transport::{ThreadRanks, Transport};

#[cfg(feature = "mpi")]
mod mpi;
#[cfg(feature = "mpi")]
pub use mpi::MpiTransport;

use super::view::{hash_bodies, hash_particles};
use super::{INSTABILITIES, Needs, Observer, Simulation, View};
use crate::body::Tether;
use crate::error::{DecompositionError, Error};
use crate::force::PairForce;
use crate::integrate::Integrator;
use crate::pair_loop::{FixedTensor, FixedVirial, PairVirial};
use crate::particles::Particles;
use crate::space::Space;
use crate::thermostat::PairThermostat;

/// A [`Simulation`] shared by the ranks of a [`Transport`] (MPI processes, or threads as
/// ranks), this rank holding the particles of its slab of the box and the ghosts next to it,
/// with the trajectory of one process bit for bit; made by [`Simulation::decompose`]. Every
/// method is collective: each rank calls it, in the same order.
///
/// The box is cut along its last axis into as many slabs as there are ranks (`neighbor`'s cells
/// run fastest along the first axis, so a slab is a range of whole cell planes). A rank keeps
/// the particles it owns and, as *ghosts*, copies of the particles of the slabs next to it
/// within `rc + skin` of its own: the pairs of its owned particles are then all on the rank,
/// and the pair loop computes them as in one process. A pair across two slabs is computed on
/// both ranks (each keeps the force on its own particle), so no force travels back. The
/// forces are fixed-point sums of pair forces that depend only on the pair (`pair_loop`,
/// counter-based noise keyed on the step and the ids), so each owned particle's force has the
/// bits it has in one process, whatever the slabs.
///
/// Each step: the integrator's first half on every local particle, the ghosts' positions and
/// velocities refreshed from their owners, the largest displacement agreed on by all ranks
/// (and with it whether to rebuild the neighbor lists), the pair forces, the second half. At
/// a rebuild, particles that left their slab move to the rank of their new one and the ghosts
/// are chosen anew. Ownership follows the positions at the last rebuild, which every rank
/// sees the same, so no rank counts a particle twice.
///
/// Under Lees-Edwards shear the slabs span the flow direction whole (the first axis), so the
/// ghosts need no shift: a rank sees its ghosts across the sheared boundary (in 2D the slabs
/// cut the gradient axis) through the box's sheared minimum image, as one process does.
///
/// Rigid bodies are moved by every rank alike: each step the owners of their constituents
/// share the constituents' positions and pair forces, and every rank runs the coupling on
/// them as one process does (the float sums of each body's force and torque in constituent
/// order), so a colloid may span any number of slabs. This costs a gather of all constituents
/// per step, which suits suspensions with a modest share of their particles in bodies.
///
/// Not yet decomposed (refused with [`DecompositionError::Unsupported`]): bodies whose
/// constituents do not interact with each other, and integrators that split the thermostat
/// off (Shardlow's). Measures are taken on the gathered state ([`Decomposed::run_observed`],
/// [`Decomposed::into_simulation`]), but for the pressure tensor's pair virial, which each rank
/// sums over the pairs whose smaller id it owns and the ranks add up exactly (fixed point), so
/// that the pressure has the same bits at any rank count.
///
/// ```
/// use dpd::prelude::*;
/// use dpd::simulation::ThreadRanks;
/// let b = PeriodicBox::<D2>::cubic(12.0)?;
/// let build = || {
///     Simulation::builder(b)
///         .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 7)?)
///         .pair_force(SoftRepulsion::new(25.0, 1.0)?)
///         .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, Linear)?)
///         .time_step(0.02)
///         .threads(1)
///         .build()
/// };
/// let mut alone = build()?;
/// alone.run(50)?;
/// // Three ranks, each a thread here (under mpirun, MPI's ranks: `MpiTransport`).
/// let hashes = std::thread::scope(|scope| {
///     let ranks: Vec<_> = ThreadRanks::new(3)
///         .into_iter()
///         .map(|rank| {
///             scope.spawn(move || -> Result<u64, Error> {
///                 let mut run = build()?.decompose(rank)?;
///                 run.run(50)?;
///                 run.state_hash()
///             })
///         })
///         .collect();
///     ranks.into_iter().map(|r| r.join().unwrap()).collect::<Result<Vec<_>, _>>()
/// })?;
/// assert_eq!(hashes, [alone.state_hash(); 3]);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug)]
pub struct Decomposed<S: Space, F, T, I, B, C> {
    /// The rank's particles: the owned ones, labelled `0..owned` in the particles' table
    /// `slot_of_id`, then the ghosts.
    local: Simulation<S, F, T, I, B>,
    transport: C,
    slabs: Slabs,
    /// The list cutoff `rc + skin`: the ghosts are the particles this close to the slab.
    halo: f64,
    owned: usize,
    /// The slots of the ghosts, whose velocities are cleared after the step's last half (they
    /// were moved with part of their force).
    ghost_slots: Vec<u32>,
    /// Whether this rank owns the particle in each slot (not for the ghosts): which pairs its
    /// virial counts.
    owns: Vec<bool>,
    /// One per rank next to this one (one rank when there are two).
    neighbors: Vec<Halo>,
    /// The bodies' constituents: the index of each id among them (`u32::MAX` for the
    /// solvent), the owned ones' slots and indices, and all their positions and pair forces,
    /// gathered each step. Every rank moves every body, alike.
    constituent_of: Vec<u32>,
    owned_constituents: Vec<(u32, u32)>,
    constituent_positions: Vec<S::Vector>,
    constituent_forces: Vec<S::Vector>,
    /// The particles being gathered at a rebuild.
    spare: Particles<S>,
    received: Vec<f64>,
    spare_words: Vec<f64>,
}

/// The exchange with one neighboring rank.
#[derive(Debug, Default)]
struct Halo {
    rank: usize,
    /// Labels (while they are chosen), then slots, of the owned particles that are its
    /// ghosts, in the order sent.
    send_slots: Vec<u32>,
    /// The labels of the ghosts it sends (while they are placed), then their slots.
    receive_slots: Vec<u32>,
    outgoing: Vec<f64>,
    incoming: Vec<f64>,
}

/// The slabs along the box's last axis, one per rank.
#[derive(Debug, Clone, Copy)]
struct Slabs {
    rank: usize,
    ranks: usize,
    edge: f64,
}

impl Slabs {
    /// The rank whose slab holds the coordinate `z` along the last axis (`0 <= z < edge`).
    fn owner(&self, z: f64) -> usize {
        ((z / self.edge * self.ranks as f64) as usize).min(self.ranks - 1)
    }

    /// How far `z` is from the slab of `rank`, through the periodic boundary.
    fn distance(&self, z: f64, rank: usize) -> f64 {
        let thickness = self.edge / self.ranks as f64;
        let (low, high) = (rank as f64 * thickness, (rank + 1) as f64 * thickness);
        if (low..high).contains(&z) {
            return 0.0;
        }
        (low - z)
            .rem_euclid(self.edge)
            .min((z - high).rem_euclid(self.edge))
    }
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether>
    Simulation<S, F, T, I, B>
{
    /// Shares this simulation among the ranks of `transport`, each owning the particles in one
    /// slab of the box along its last axis. Every rank builds the same simulation and calls
    /// this; the decomposed run then has this one's trajectory bit for bit, at any rank and
    /// thread count ([`Decomposed`] says how).
    ///
    /// # Errors
    /// - [`DecompositionError::Unsupported`] for bodies whose constituents do not interact,
    ///   or an integrator that splits the thermostat off.
    /// - [`DecompositionError::SlabTooThin`] when `edge / ranks` along the last axis is below
    ///   the cutoff plus the skin (with two or more ranks).
    /// - [`DecompositionError::RanksDisagree`] on every rank when the ranks built different
    ///   simulations.
    pub fn decompose<C: Transport>(
        self,
        mut transport: C,
    ) -> Result<Decomposed<S, F, T, I, B, C>, Error> {
        let refuse = |what| Err(Error::Decomposition(DecompositionError::Unsupported(what)));
        if !self.bodies.interact_within() {
            return refuse("bodies whose constituents do not interact with each other");
        }
        if self.integrator.splits_thermostat() {
            return refuse("an integrator that splits the thermostat off (Shardlow)");
        }
        let ranks = transport.ranks();
        let edge = self.periodic_box.edges()[S::DIM - 1];
        let halo = self.cutoff + self.neighbors.skin();
        let thickness = edge / ranks as f64;
        if ranks > 1 && thickness < halo {
            return Err(Error::Decomposition(DecompositionError::SlabTooThin {
                ranks,
                edge,
                thickness,
                halo,
                most: ((edge / halo) as usize).max(1),
            }));
        }
        // The same input on every rank: its fingerprint's largest and smallest agree.
        let fingerprint = self.fingerprint();
        let agree = [fingerprint >> 32, fingerprint & 0xffff_ffff]
            .into_iter()
            .all(|half| {
                let x = half as f64;
                transport.max(x) == -transport.max(-x)
            });
        if !agree {
            return Err(Error::Decomposition(DecompositionError::RanksDisagree));
        }
        let slabs = Slabs {
            rank: transport.rank(),
            ranks,
            edge,
        };
        // In increasing rank order: every rank then takes the exchanges (the pairs of ranks)
        // in one global order, so that none waits for a rank that waits for another.
        let mut next_to = [slabs.rank + ranks - 1, slabs.rank + 1].map(|r| r % ranks);
        next_to.sort_unstable();
        let neighbors = next_to
            .into_iter()
            .enumerate()
            .filter(|&(k, r)| r != slabs.rank && (k == 0 || r != next_to[0]))
            .map(|(_, r)| r)
            .map(|rank| Halo {
                rank,
                ..Halo::default()
            })
            .collect();
        let mut local = self;
        let all = std::mem::replace(&mut local.particles, Particles::empty());
        let predicted = !all.predicted_velocities.is_empty();
        for id in 0..all.len() {
            let k = all.slot_of(id);
            if slabs.owner(all.positions[k][S::DIM - 1]) == slabs.rank {
                local.particles.push(
                    id as u32,
                    all.species[k],
                    all.positions[k],
                    all.velocities[k],
                    predicted.then(|| all.predicted_velocities[k]),
                );
            }
        }
        let owned = local.particles.len();
        let spare = Particles::empty();
        let constituents = (0..local.bodies.len()).flat_map(|k| local.bodies.constituents(k));
        let mut constituent_of = Vec::new();
        let mut count = 0;
        for &id in constituents {
            if constituent_of.len() <= id as usize {
                constituent_of.resize(id as usize + 1, u32::MAX);
            }
            constituent_of[id as usize] = count as u32;
            count += 1;
        }
        let mut run = Decomposed {
            local,
            transport,
            slabs,
            halo,
            owned,
            ghost_slots: Vec::new(),
            owns: Vec::new(),
            neighbors,
            constituent_of,
            owned_constituents: Vec::new(),
            constituent_positions: vec![S::zero(); count],
            constituent_forces: vec![S::zero(); count],
            spare,
            received: Vec::new(),
            spare_words: Vec::new(),
        };
        run.attach_ghosts();
        // The owned particles keep the forces of the simulation they came from.
        let p = &mut run.local.particles;
        for label in 0..owned {
            let slot = p.slot_of_id[label] as usize;
            p.forces[slot] = all.forces[all.slot_of(p.ids[slot] as usize)];
        }
        Ok(run)
    }

    /// A hash of the state, step, time step and seed, which ranks compare.
    fn fingerprint(&self) -> u64 {
        let mut hash = self.state_hash();
        for word in [
            self.step,
            self.dt.to_bits(),
            self.seed(),
            self.particles.len() as u64,
        ] {
            hash = (hash ^ word).wrapping_mul(0x0000_0100_0000_01b3);
        }
        hash
    }
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether, C: Transport>
    Decomposed<S, F, T, I, B, C>
{
    /// This rank, in `0..ranks()`.
    pub fn rank(&self) -> usize {
        self.slabs.rank
    }

    /// The number of ranks (slabs).
    pub fn ranks(&self) -> usize {
        self.slabs.ranks
    }

    /// The number of steps taken since the start.
    pub fn current_step(&self) -> u64 {
        self.local.step
    }

    /// The particles this rank owns now.
    pub fn owned_particles(&self) -> usize {
        self.owned
    }

    /// The ghosts this rank holds now: copies of its neighbors' particles within the cutoff
    /// plus the skin of its slab.
    pub fn ghost_particles(&self) -> usize {
        self.local.particles.len() - self.owned
    }

    /// The words (`f64`) this rank sends per step, to all its neighbors together: positions
    /// and velocities (and predicted velocities where the integrator keeps them) of the
    /// particles that are their ghosts. Rebuilds add their migrations and new ghost lists.
    pub fn halo_words_per_step(&self) -> usize {
        let words = self.words_per_ghost();
        self.neighbors
            .iter()
            .map(|h| h.send_slots.len() * words)
            .sum()
    }

    /// Advances `steps` time steps on every rank.
    ///
    /// # Errors
    /// As [`Simulation::run`], on every rank alike: the step that failed and the smallest id
    /// among the particles that failed it.
    pub fn run(&mut self, steps: u64) -> Result<(), Error> {
        (0..steps).try_for_each(|_| self.advance::<false>().map(|_| ()))
    }

    /// [`View::state_hash`] of the whole simulation, on every rank: equal to the hash of the
    /// same simulation run in one process.
    ///
    /// # Errors
    /// None yet; the `Result` leaves room for a transport that can fail.
    pub fn state_hash(&mut self) -> Result<u64, Error> {
        let mut all = Vec::new();
        self.gather(&mut all);
        let rows = rows_by_id::<S>(&all);
        let states = rows
            .iter()
            .map(|w| (vector::<S>(&w[2..]), vector::<S>(&w[2 + S::DIM..])));
        Ok(hash_bodies(hash_particles::<S>(states), &self.local.bodies))
    }

    /// The whole simulation, gathered on every rank: the one-process simulation this run
    /// is, to measure, write a checkpoint of, or run on alone.
    ///
    /// # Errors
    /// None yet; the `Result` leaves room for a transport that can fail.
    pub fn into_simulation(mut self) -> Result<Simulation<S, F, T, I, B>, Error> {
        let mut all = Vec::new();
        self.gather(&mut all);
        let mut sim = self.local;
        fill_from_gathered(&mut sim, &all);
        Ok(sim)
    }

    /// Every owned particle's id, species, position, velocity, force and predicted velocity
    /// (zero where not kept), from every rank, into `all` on every rank (read by
    /// `rows_by_id`).
    fn gather(&mut self, all: &mut Vec<f64>) {
        let p = &self.local.particles;
        let mut words = std::mem::take(&mut self.received);
        words.clear();
        for label in 0..self.owned {
            let slot = p.slot_of_id[label] as usize;
            words.extend([f64::from(p.ids[slot]), f64::from(p.species[slot])]);
            for v in [p.positions[slot], p.velocities[slot], p.forces[slot]] {
                push_vector::<S>(&mut words, v);
            }
            let predicted = p.predicted_velocities.get(slot).copied();
            push_vector::<S>(&mut words, predicted.unwrap_or(S::zero()));
        }
        self.transport.all_gather(&words, all);
        self.received = words;
    }

    /// One time step: the stages of `Simulation::advance` (but Shardlow's), with the
    /// exchanges between them; with `VIRIAL`, the whole system's virial, the same bits on every
    /// rank and at any rank count (the pairs' parts summed exactly over the ranks, the bodies'
    /// computed alike on each).
    fn advance<const VIRIAL: bool>(&mut self) -> Result<PairVirial<S>, Error> {
        // The threads are kept awake for the stages between the exchanges only, which run on
        // the calling thread (an MPI communicator may not move to another).
        let threads = self.local.threads.same();
        let step = self.local.step + 1;
        let local = &mut self.local;
        threads.install(|| {
            local.integrate_first_half();
            local.periodic_box.advance_shear(local.dt);
            local.bodies.first_half(local.dt, &local.periodic_box);
            local.wrap_positions();
        });
        self.refresh_ghosts();
        let sim = &self.local;
        let own = sim.neighbors.max_displacement_squared(
            &sim.periodic_box,
            &sim.particles.positions,
            &sim.threads,
        );
        let moved2 = self
            .transport
            .max(if own.is_nan() { f64::INFINITY } else { own });
        let limit = sim.cutoff + 0.5 * sim.neighbors.skin();
        if moved2 > limit * limit {
            let own = (own.is_nan() || own > limit * limit).then(|| sim.instability(step));
            // Some rank's particle moved too far: the error of every rank.
            self.agree(step, own)?;
        }
        let sim = &self.local;
        if sim.neighbors.needs_rebuild(&sim.periodic_box, moved2) {
            self.redistribute();
        }
        let local = &mut self.local;
        local.step = step;
        let predicted = local.integrator.uses_predicted_velocities();
        let owns = &self.owns;
        let forces = threads.install(|| local.pair_forces::<VIRIAL>(predicted, owns));
        self.agree(step, forces.as_ref().err().cloned())?;
        let mut virial = forces?;
        if VIRIAL {
            self.reduce_pair_virial(&mut virial);
        }
        (virial.springs, virial.links) = self.couple_bodies::<VIRIAL>();
        let (local, ghosts) = (&mut self.local, &self.ghost_slots);
        let velocities = threads.install(|| {
            local.integrate_second_half();
            local.bodies.second_half(local.dt);
            let v = &mut local.particles.velocities;
            for &slot in ghosts {
                v[slot as usize] = S::zero();
            }
            local.check_velocities(step).err()
        });
        self.agree(step, velocities)?;
        // The bodies are the same on every rank, and so is this check.
        self.local.check_bodies(step)?;
        Ok(virial)
    }

    /// Replaces this rank's pair virial with the sum over the ranks: the fixed-point sums
    /// added as integers (each travels as two exact 32-bit halves).
    fn reduce_pair_virial(&mut self, virial: &mut PairVirial<S>) {
        let sums = self.local.force_work.virial_sums();
        let mut words = std::mem::take(&mut self.received);
        words.clear();
        for sum in &sums {
            sum.push_words(&mut words);
        }
        let mut all = std::mem::take(&mut self.spare_words);
        self.transport.all_gather(&words, &mut all);
        let mut total = FixedVirial::default();
        for rank in all.chunks_exact(words.len()) {
            for (t, part) in total.iter_mut().zip(rank.chunks_exact(FixedTensor::WORDS)) {
                t.merge(&FixedTensor::from_words(part));
            }
        }
        self.received = words;
        self.spare_words = all;
        virial.conservative = total[0].tensor::<S>();
        virial.dissipative = total[1].tensor::<S>();
        virial.random = total[2].tensor::<S>();
    }

    /// The bodies' stage: every constituent's position and pair force gathered from its
    /// owner, the coupling run on them as in one process (every rank alike), and the tether
    /// forces added to the owned constituents' forces (the same additions, in the same order,
    /// as one process makes).
    fn couple_bodies<const VIRIAL: bool>(&mut self) -> (S::Tensor, S::Tensor) {
        if self.local.bodies.is_empty() {
            return (S::zero_tensor(), S::zero_tensor());
        }
        let p = &self.local.particles;
        let mut words = std::mem::take(&mut self.received);
        words.clear();
        for &(slot, c) in &self.owned_constituents {
            words.push(f64::from(c));
            push_vector::<S>(&mut words, p.positions[slot as usize]);
            push_vector::<S>(&mut words, p.forces[slot as usize]);
        }
        let mut all = std::mem::take(&mut self.spare_words);
        self.transport.all_gather(&words, &mut all);
        for w in all.chunks_exact(1 + 2 * S::DIM) {
            let c = w[0] as usize;
            self.constituent_positions[c] = vector::<S>(&w[1..]);
            self.constituent_forces[c] = vector::<S>(&w[1 + S::DIM..]);
        }
        self.received = words;
        self.spare_words = all;
        let local = &mut self.local;
        let virial = local.bodies.couple::<B, VIRIAL>(
            &local.threads,
            &local.periodic_box,
            &local.tether,
            &self.constituent_positions,
            &mut self.constituent_forces,
            &self.constituent_of,
        );
        for &(slot, c) in &self.owned_constituents {
            local.particles.forces[slot as usize] = self.constituent_forces[c as usize];
        }
        virial
    }

    /// The error of `step` every rank returns when some rank has `own`: the one of the
    /// smallest id (and of the first check among equal ids).
    fn agree(&mut self, step: u64, own: Option<Error>) -> Result<(), Error> {
        let code = match own {
            Some(Error::Unstable { id, what, .. }) => {
                let check = INSTABILITIES.iter().position(|&w| w == what).unwrap_or(0);
                (u64::from(id) * INSTABILITIES.len() as u64 + check as u64) as f64
            }
            _ => f64::INFINITY,
        };
        let first = -self.transport.max(-code);
        if first == f64::INFINITY {
            return Ok(());
        }
        let first = first as u64;
        let checks = INSTABILITIES.len() as u64;
        Err(Error::Unstable {
            step,
            id: (first / checks) as u32,
            what: INSTABILITIES[(first % checks) as usize],
        })
    }

    /// The words of one ghost's refresh: position, velocity and, where kept, the predicted
    /// velocity.
    fn words_per_ghost(&self) -> usize {
        let predicted = !self.local.particles.predicted_velocities.is_empty();
        S::DIM * if predicted { 3 } else { 2 }
    }

    /// Copies the owners' positions and velocities into their ghosts.
    fn refresh_ghosts(&mut self) {
        let words_per_ghost = self.words_per_ghost();
        let p = &mut self.local.particles;
        let predicted = !p.predicted_velocities.is_empty();
        for h in &mut self.neighbors {
            h.outgoing.clear();
            for &slot in &h.send_slots {
                let slot = slot as usize;
                push_vector::<S>(&mut h.outgoing, p.positions[slot]);
                push_vector::<S>(&mut h.outgoing, p.velocities[slot]);
                if predicted {
                    push_vector::<S>(&mut h.outgoing, p.predicted_velocities[slot]);
                }
            }
            self.transport
                .exchange_into(h.rank, &h.outgoing, h.rank, &mut h.incoming);
            let words = h.incoming.chunks_exact(words_per_ghost);
            for (&slot, w) in h.receive_slots.iter().zip(words) {
                let slot = slot as usize;
                p.positions[slot] = vector::<S>(w);
                p.velocities[slot] = vector::<S>(&w[S::DIM..]);
                if predicted {
                    p.predicted_velocities[slot] = vector::<S>(&w[2 * S::DIM..]);
                }
            }
        }
    }

    /// At a rebuild: the owned particles that left the slab go to the rank of their new one,
    /// and the ghosts are chosen anew.
    fn redistribute(&mut self) {
        let p = &self.local.particles;
        let predicted = !p.predicted_velocities.is_empty();
        self.spare.clear();
        for h in &mut self.neighbors {
            h.outgoing.clear();
        }
        for label in 0..self.owned {
            let k = p.slot_of_id[label] as usize;
            let owner = self.slabs.owner(p.positions[k][S::DIM - 1]);
            if owner == self.slabs.rank {
                self.spare.push(
                    p.ids[k],
                    p.species[k],
                    p.positions[k],
                    p.velocities[k],
                    predicted.then(|| p.predicted_velocities[k]),
                );
            } else if let Some(h) = self.neighbors.iter_mut().find(|h| h.rank == owner) {
                pack_particle(&mut h.outgoing, p, k);
            }
        }
        for h in &mut self.neighbors {
            self.transport
                .exchange(h.rank, &h.outgoing, h.rank, &mut self.received);
            unpack_particles(&mut self.spare, &self.received, predicted);
        }
        std::mem::swap(&mut self.local.particles, &mut self.spare);
        self.owned = self.local.particles.len();
        self.attach_ghosts();
    }

    /// Appends the ghosts to the owned particles (in push order, not yet sorted), sorts the
    /// particles by cell and rebuilds the neighbor structure, and records the slots of the
    /// exchanges.
    fn attach_ghosts(&mut self) {
        let p = &mut self.local.particles;
        let predicted = !p.predicted_velocities.is_empty();
        for h in &mut self.neighbors {
            h.send_slots.clear();
            h.outgoing.clear();
            for k in 0..self.owned {
                if self.slabs.distance(p.positions[k][S::DIM - 1], h.rank) < self.halo {
                    h.send_slots.push(k as u32);
                    pack_particle(&mut h.outgoing, p, k);
                }
            }
        }
        for h in &mut self.neighbors {
            self.transport
                .exchange(h.rank, &h.outgoing, h.rank, &mut self.received);
            let first_label = p.len() as u32;
            unpack_particles(p, &self.received, predicted);
            h.receive_slots.clear();
            h.receive_slots.extend(first_label..p.len() as u32);
        }
        self.local.rebuild_neighbors();
        let p = &self.local.particles;
        self.owned_constituents.clear();
        for &slot in &p.slot_of_id[..self.owned] {
            let id = p.ids[slot as usize] as usize;
            if let Some(&c) = self.constituent_of.get(id).filter(|&&c| c != u32::MAX) {
                self.owned_constituents.push((slot, c));
            }
        }
        self.ghost_slots.clear();
        self.ghost_slots
            .extend(p.slot_of_id[self.owned..].iter().copied());
        self.owns.clear();
        self.owns.resize(p.len(), true);
        for &slot in &self.ghost_slots {
            self.owns[slot as usize] = false;
        }
        let words = self.words_per_ghost();
        for h in &mut self.neighbors {
            for slot in h.send_slots.iter_mut().chain(&mut h.receive_slots) {
                *slot = p.slot_of_id[*slot as usize];
            }
            h.incoming.resize(h.receive_slots.len() * words, 0.0);
        }
    }
}

impl<S, F, T, I, B, C> Decomposed<S, F, T, I, B, C>
where
    S: Space,
    F: PairForce + Clone,
    T: PairThermostat + Clone,
    I: Integrator + Clone,
    B: Tether + Clone,
    C: Transport,
{
    /// Advances `steps` time steps, calling `observer` after the steps it asks for with the
    /// whole simulation gathered in id order (the same state on every rank and at any rank
    /// count, so what it measures does not depend on the ranks), and its
    /// [`flush`](Observer::flush) at the end. Each rank calls its own observer; the state is
    /// gathered on the steps that any rank's observer asks for, so a rank's observer may ask
    /// for nothing (`None`, e.g. the trajectory writer on the ranks other than 0). A gather
    /// costs about one step's worth of the whole system's particles on every rank: observe
    /// every so many steps.
    ///
    /// The pressure tensor, on the steps an observer asks for it, is the same on every rank and
    /// at any rank count: its pair virial is summed pair by pair in fixed point (multiples of
    /// `2^-20`) and added up over the ranks exactly, its kinetic part is the gathered state's.
    /// It agrees with the one-process run's to that rounding (one process sums the pairs of a
    /// cell in floating point first).
    ///
    /// # Errors
    /// As [`run`](Self::run); an observer's error on its rank, and [`Error::Remote`] naming
    /// that rank on the others.
    pub fn run_observed<O>(&mut self, steps: u64, observer: &mut O) -> Result<(), Error>
    where
        O: Observer<S> + ?Sized,
    {
        let mut snapshot: Option<Simulation<S, F, T, I, B>> = None;
        let mut all = Vec::new();
        let run = (0..steps).try_for_each(|_| {
            let needs = observer.needs(self.local.step + 1);
            // Every rank takes the step with the virial when any observer asks for the
            // pressure: its sum over the ranks is a collective call.
            let asked = self.transport.max(match needs {
                Needs::Nothing => 0.0,
                Needs::State => 1.0,
                Needs::Pressure => 2.0,
            });
            let virial = if asked == 2.0 {
                Some(self.advance::<true>()?)
            } else {
                self.advance::<false>()?;
                None
            };
            if asked == 0.0 {
                return Ok(());
            }
            self.gather(&mut all);
            let local = &self.local;
            let sim = snapshot.get_or_insert_with(|| local.clone());
            sim.step = local.step;
            sim.periodic_box = local.periodic_box;
            sim.bodies.clone_from(&local.bodies);
            fill_from_gathered(sim, &all);
            let pressure = virial.map(|virial| sim.pressure_tensor_from(virial));
            let observed = match needs {
                Needs::Nothing => Ok(()),
                _ => observer.observe(&*sim, pressure.as_ref()),
            };
            // The ranks stop together: the first rank whose observer failed, on every rank.
            let failed = if observed.is_err() {
                -(self.rank() as f64)
            } else {
                f64::NEG_INFINITY
            };
            let first = -self.transport.max(failed);
            match observed {
                Err(e) => Err(e),
                Ok(()) if first.is_finite() => Err(Error::Remote {
                    rank: first as usize,
                    message: "the observer failed".into(),
                }),
                Ok(()) => Ok(()),
            }
        });
        let flushed = observer.flush();
        run.and(flushed)
    }
}

/// The words of a particle that moves to or is copied by another rank: id, species,
/// position, velocity and the predicted velocity where kept.
fn pack_particle<S: Space>(words: &mut Vec<f64>, p: &Particles<S>, k: usize) {
    words.extend([f64::from(p.ids[k]), f64::from(p.species[k])]);
    push_vector::<S>(words, p.positions[k]);
    push_vector::<S>(words, p.velocities[k]);
    if let Some(&v) = p.predicted_velocities.get(k) {
        push_vector::<S>(words, v);
    }
}

/// Appends the particles of `words` ([`pack_particle`]'s) to `p`.
fn unpack_particles<S: Space>(p: &mut Particles<S>, words: &[f64], predicted: bool) {
    let stride = 2 + S::DIM * if predicted { 3 } else { 2 };
    for w in words.chunks_exact(stride) {
        p.push(
            w[0] as u32,
            w[1] as u32,
            vector::<S>(&w[2..]),
            vector::<S>(&w[2 + S::DIM..]),
            predicted.then(|| vector::<S>(&w[2 + 2 * S::DIM..])),
        );
    }
}

fn push_vector<S: Space>(words: &mut Vec<f64>, v: S::Vector) {
    words.extend((0..S::DIM).map(|axis| v[axis]));
}

fn vector<S: Space>(words: &[f64]) -> S::Vector {
    let mut v = S::zero();
    for axis in 0..S::DIM {
        v[axis] = words[axis];
    }
    v
}

/// The particles of [`Decomposed::gather`]'s words (id, species, and four vectors each), in
/// id order.
fn rows_by_id<S: Space>(all: &[f64]) -> Vec<&[f64]> {
    let mut rows: Vec<&[f64]> = all.chunks_exact(2 + 4 * S::DIM).collect();
    rows.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]));
    rows
}

/// `sim`'s particles replaced by the gathered ones of `all`, in id order, sorted by cell, with
/// their forces: the one-process simulation of the gathered state.
fn fill_from_gathered<S, F, T, I, B>(sim: &mut Simulation<S, F, T, I, B>, all: &[f64])
where
    S: Space,
    F: PairForce,
    T: PairThermostat,
    I: Integrator,
    B: Tether,
{
    let predicted = !sim.particles.predicted_velocities.is_empty();
    let rows = rows_by_id::<S>(all);
    sim.particles.clear();
    for w in &rows {
        let at = |k: usize| vector::<S>(&w[2 + k * S::DIM..]);
        sim.particles.push(
            w[0] as u32,
            w[1] as u32,
            at(0),
            at(1),
            predicted.then(|| at(3)),
        );
    }
    sim.rebuild_neighbors();
    let p = &mut sim.particles;
    for (id, w) in rows.iter().enumerate() {
        p.forces[p.slot_of_id[id] as usize] = vector::<S>(&w[2 + 2 * S::DIM..]);
    }
}
