//! Domain decomposition: one simulation shared by several ranks, each owning the particles of
//! one sub-box of the box ([`Decomposed`], which says how).

mod gathered;
mod grid;
mod sampled;
mod setup;
mod summed;
mod transport;
pub use sampled::Sample;
pub use transport::{ThreadRanks, Transport};

#[cfg(feature = "mpi")]
mod mpi;
#[cfg(feature = "mpi")]
pub use mpi::MpiTransport;

use super::{INSTABILITIES, Simulation};
use crate::body::{Bodies, Taken, Tether};
use crate::error::Error;
use crate::force::PairForce;
use crate::integrate::Integrator;
use crate::pair_loop::{FixedTensor, PairVirial};
use crate::particles::Particles;
use crate::space::Space;
use crate::thermostat::PairThermostat;
use grid::Grid;

/// A [`Simulation`] shared by the ranks of a [`Transport`] (MPI processes, or threads as
/// ranks), this rank holding the particles of its sub-box of the box and the ghosts next to it,
/// with the trajectory of one process bit for bit; made by
/// [`SimulationBuilder::build_decomposed`](crate::SimulationBuilder::build_decomposed) or
/// [`Simulation::decompose`]. Every
/// method is collective: each rank calls it, in the same order.
///
/// The box is cut by a grid into as many sub-boxes as there are ranks (slabs along the last
/// axis for two ranks; [`Simulation::decompose`] says how the grid is chosen). A rank keeps
/// the particles it owns and, as *ghosts*, copies of the particles of the sub-boxes around it
/// within `rc + skin` of its own, exchanged in one stage per cut axis (a ghost received along
/// one axis is passed on along the next, which covers the edges and corners): the pairs of its
/// owned particles are then all on the rank, and the pair loop computes them as in one
/// process. A pair across two sub-boxes is computed on both ranks (each keeps the force on its
/// own particle), so no force travels back. The forces are fixed-point sums of pair forces
/// that depend only on the pair (`pair_loop`, counter-based noise keyed on the step and the
/// ids), so each owned particle's force has the bits it has in one process, whatever the grid.
///
/// Each step: the integrator's first half on every local particle, the ghosts' positions and
/// velocities refreshed from their owners, the largest displacement agreed on by all ranks
/// (and with it whether to rebuild the neighbor lists), the pair forces, the second half. At
/// a rebuild, particles that left their sub-box move to the rank of their new one and the ghosts
/// are chosen anew. Ownership follows the positions at the last rebuild, which every rank
/// sees the same, so no rank counts a particle twice.
///
/// Under Lees-Edwards shear a rank sees its ghosts across the sheared boundary (normal to the
/// second axis) through the box's sheared minimum image, as one process does. Where the grid
/// keeps the flow direction (the first axis) whole, as [`Simulation::decompose`] does where it
/// can, those ghosts need no shift; where it cuts it, the images across the boundary lie in
/// sub-boxes that the offset chooses and that change every step, so every rank of a row at the
/// boundary holds the whole width of the row across within `rc + skin` of it as ghosts, fixed
/// between rebuilds.
///
/// Rigid bodies are moved by every rank alike, as LAMMPS's `fix rigid` does: each rank
/// computes the tethers of the constituents it owns and their parts of each body's force and
/// torque, in fixed point; one exact integer sum over the ranks ([`Transport::sum`]) gives
/// every rank every body's force and torque with the bits of one process, wherever the
/// constituents are, so a colloid may span any number of sub-boxes. This costs a sum of six
/// integers per body per step (a few hundred colloids: tens of kilobytes), whatever the number
/// of constituents, and each rank integrates every body (a few hundred flops each).
///
/// Not yet decomposed (refused with
/// [`DecompositionError::Unsupported`](crate::error::DecompositionError::Unsupported)): bodies
/// whose constituents do not interact with each other, and integrators that split the
/// thermostat off (Shardlow's). The temperatures, the momentum, the energies and the pressure
/// tensor are summed over the ranks in fixed point ([`Decomposed::run_sampled`]), and so are
/// the RDF and the velocity and density profiles
/// ([`SummedObservable`](crate::simulation::SummedObservable)s, [`Decomposed::sample_summed`]),
/// without gathering the state; other measures are taken on the gathered state
/// ([`Decomposed::run_observed`], [`Decomposed::snapshot`], [`Decomposed::into_simulation`]),
/// but for the pressure tensor's virial, which each rank sums over the pairs whose smaller id
/// it owns and over the tethers of its constituents. All have the same bits at any rank count.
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
    grid: Grid,
    /// The list cutoff `rc + skin`: the ghosts are the particles this close to the sub-box.
    halo: f64,
    owned: usize,
    /// The particles of the whole system.
    particles: usize,
    /// The slots of the ghosts, whose velocities are cleared after the step's last half (they
    /// were moved with part of their force).
    ghost_slots: Vec<u32>,
    /// Whether this rank owns the particle in each slot (not for the ghosts): which pairs its
    /// virial counts.
    owns: Vec<bool>,
    /// One per rank next to this one along each cut axis (one when there are two along it),
    /// in the order of the exchanges ([`Grid::halos`]).
    neighbors: Vec<Halo>,
    /// The ranges of `neighbors` that are the stages of the exchanges, one per cut axis.
    stages: Vec<std::ops::Range<usize>>,
    /// The bodies' constituents: the index of each id among all of them (`u32::MAX` for the
    /// solvent), and the owned ones' slots and indices, in the order of the indices.
    constituent_of: Vec<u32>,
    owned_constituents: Vec<(u32, u32)>,
    /// The particles being gathered at a rebuild.
    spare: Particles<S>,
    received: Vec<f64>,
    spare_words: Vec<f64>,
    /// This rank's part of the last summed sample ([`Decomposed::sample_summed`]).
    part: summed::PartBuffers<S>,
}

/// The exchange with one neighboring rank, along one axis of the grid.
#[derive(Debug, Default)]
struct Halo {
    rank: usize,
    axis: usize,
    /// The neighbor's place in the grid.
    at: [usize; 3],
    /// Labels (while they are chosen), then slots, of the owned particles that are its
    /// ghosts, in the order sent.
    send_slots: Vec<u32>,
    /// The labels of the ghosts it sends (while they are placed), then their slots.
    receive_slots: Vec<u32>,
    outgoing: Vec<f64>,
    incoming: Vec<f64>,
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether, C: Transport>
    Decomposed<S, F, T, I, B, C>
{
    /// This rank, in `0..ranks()`.
    pub fn rank(&self) -> usize {
        self.grid.rank
    }

    /// The number of ranks (sub-boxes).
    pub fn ranks(&self) -> usize {
        self.grid.ranks()
    }

    /// The grid of sub-boxes: how many along each axis of the box (the example of
    /// [`Simulation::decompose_on_grid`] reads it).
    pub fn grid(&self) -> &[usize] {
        &self.grid.shape[..S::DIM]
    }

    /// The number of steps taken since the start.
    pub fn current_step(&self) -> u64 {
        self.local.step
    }

    /// The simulation's box, with its current shear offset, on every rank.
    pub fn periodic_box(&self) -> &crate::boundary::PeriodicBox<S> {
        &self.local.periodic_box
    }

    /// The number of particles of the whole system, on every rank.
    pub fn particle_count(&self) -> usize {
        self.particles
    }

    /// The rigid bodies, on every rank: each rank moves every body alike, with the force and
    /// torque summed over the ranks, so every rank holds the same bodies bit for bit.
    pub fn bodies(&self) -> &Bodies<S> {
        &self.local.bodies
    }

    /// The particles this rank owns now.
    pub fn owned_particles(&self) -> usize {
        self.owned
    }

    /// The ghosts this rank holds now: copies of its neighbors' particles within the cutoff
    /// plus the skin of its sub-box.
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

    /// One time step: the stages of `Simulation::advance` (but Shardlow's), with the
    /// exchanges between them; with `VIRIAL`, the whole system's virial, the same bits on every
    /// rank and at any rank count (the pairs' and the tethers' parts summed exactly over the
    /// ranks).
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
        let tethers = self.couple_bodies::<VIRIAL>();
        if VIRIAL {
            self.reduce_virial(&mut virial, tethers);
        }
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

    /// Sets `virial` to the whole system's: this rank's fixed-point sums of the pairs and of
    /// the tethers (`tethers`), summed over the ranks exactly.
    fn reduce_virial(&mut self, virial: &mut PairVirial<S>, tethers: [FixedTensor; 2]) {
        let [conservative, dissipative, random] = self.local.force_work.virial_sums();
        let mut sums = [conservative, dissipative, random, tethers[0], tethers[1]].map(|t| t.0);
        self.transport.sum(sums.as_flattened_mut());
        let [conservative, dissipative, random, springs, links] =
            sums.map(|t| FixedTensor(t).tensor::<S>());
        *virial = PairVirial {
            conservative,
            dissipative,
            random,
            springs,
            links,
        };
    }

    /// The bodies' stage: the tethers of this rank's constituents, their parts of the bodies'
    /// forces and torques summed over the ranks exactly (fixed point), so that every rank moves
    /// every body alike, with the bits of one process. Returns this rank's part of the tethers'
    /// virial when `VIRIAL`.
    fn couple_bodies<const VIRIAL: bool>(&mut self) -> [FixedTensor; 2] {
        let local = &mut self.local;
        if local.bodies.is_empty() {
            return [FixedTensor::default(); 2];
        }
        let p = &mut local.particles;
        let virial = local.bodies.couple::<B, VIRIAL>(
            &local.threads,
            &local.periodic_box,
            &local.tether,
            Taken::Some(&self.owned_constituents),
            &p.positions,
            &mut p.forces,
        );
        self.transport.sum(local.bodies.wrench_sums_mut());
        local.bodies.store_wrenches();
        virial
    }

    /// `outcome`, which this rank reached alone (an observer's, a file written by one rank),
    /// made every rank's: `Ok` on every rank when it is `Ok` on all; otherwise this rank's
    /// error where it failed, and on the others [`Error::Remote`] with the first failed rank
    /// and its error's text. Collective: call it after a rank's own step that may fail and
    /// before the next collective call, so that no rank waits for one that has stopped.
    ///
    /// # Errors
    /// As above.
    pub fn agree_on<R>(&mut self, outcome: Result<R, Error>) -> Result<R, Error> {
        let rank = self.rank();
        let failed = if outcome.is_err() {
            -(rank as f64)
        } else {
            f64::NEG_INFINITY
        };
        let first = -self.transport.max(failed);
        if !first.is_finite() {
            return outcome;
        }
        let first = first as usize;
        let mut words = std::mem::take(&mut self.received);
        words.clear();
        if let (true, Err(e)) = (rank == first, &outcome) {
            words.extend(e.to_string().bytes().map(f64::from));
        }
        let mut text = Vec::new();
        self.transport.all_gather(&words, &mut text);
        self.received = words;
        match outcome {
            Err(e) => Err(e),
            Ok(_) => Err(Error::Remote {
                rank: first,
                message: String::from_utf8_lossy(
                    &text.iter().map(|&b| b as u8).collect::<Vec<_>>(),
                )
                .into_owned(),
            }),
        }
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
        let predicted = self.local.integrator.uses_predicted_velocities();
        S::DIM * if predicted { 3 } else { 2 }
    }

    /// Copies the owners' positions and velocities into their ghosts.
    fn refresh_ghosts(&mut self) {
        let words_per_ghost = self.words_per_ghost();
        let predicted = self.local.integrator.uses_predicted_velocities();
        let p = &mut self.local.particles;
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

    /// At a rebuild: the owned particles that left the sub-box go to the rank of their new
    /// one, stage by stage (a particle that crossed an edge or a corner is passed on), and the
    /// ghosts are chosen anew.
    fn redistribute(&mut self) {
        let predicted = self.local.integrator.uses_predicted_velocities();
        // The candidates are labels `0..count`: at first the owned particles (the ghosts are
        // left behind), then those kept and received by the last stage.
        let mut count = self.owned;
        // One pass at least, which leaves the ghosts behind.
        for stage in 0..self.stages.len().max(1) {
            let halos = self.stages.get(stage).cloned().unwrap_or(0..0);
            let axis = self.neighbors.get(halos.start).map(|h| h.axis);
            let p = &self.local.particles;
            self.spare.clear();
            for h in &mut self.neighbors[halos.clone()] {
                h.outgoing.clear();
            }
            for label in 0..count {
                let k = p.slot_of_id[label] as usize;
                let r = p.positions[k];
                let away = axis.filter(|&a| self.grid.index(a, r[a]) != self.grid.at[a]);
                match away {
                    None => self.spare.push(
                        p.ids[k],
                        p.species[k],
                        p.positions[k],
                        p.velocities[k],
                        predicted.then(|| p.predicted_velocities[k]),
                    ),
                    // A particle moves less than a sub-box is thick between rebuilds, so its
                    // new sub-box is next to the old one along this axis; across a sheared
                    // boundary whose flow axis is cut, its owner is a neighbor too.
                    Some(a) => {
                        let mut at = self.grid.at;
                        at[a] = self.grid.index(a, r[a]);
                        let along = self.grid.rank_at(at);
                        at[0] = self.grid.index(0, r[0]);
                        let owner = self.grid.rank_at(at);
                        let stage = &mut self.neighbors[halos.clone()];
                        let to = match stage.iter().position(|h| h.rank == owner) {
                            Some(to) => Some(to),
                            None => stage.iter().position(|h| h.rank == along),
                        };
                        if let Some(to) = to {
                            pack_particle(&mut stage[to].outgoing, p, k);
                        }
                    }
                }
            }
            for h in &mut self.neighbors[halos] {
                self.transport
                    .exchange(h.rank, &h.outgoing, h.rank, &mut self.received);
                unpack_particles(&mut self.spare, &self.received, predicted);
            }
            std::mem::swap(&mut self.local.particles, &mut self.spare);
            count = self.local.particles.len();
        }
        self.owned = count;
        self.attach_ghosts();
    }

    /// Appends the ghosts to the owned particles (in push order, not yet sorted), stage by
    /// stage (the ghosts of a stage are candidates for the next ones), sorts the particles by
    /// cell and rebuilds the neighbor structure, and records the slots of the exchanges.
    fn attach_ghosts(&mut self) {
        let predicted = self.local.integrator.uses_predicted_velocities();
        for stage in 0..self.stages.len() {
            let halos = self.stages[stage].clone();
            let p = &mut self.local.particles;
            let candidates = p.len();
            for h in &mut self.neighbors[halos.clone()] {
                h.send_slots.clear();
                h.outgoing.clear();
                for k in 0..candidates {
                    let r = p.positions[k];
                    // Those received across a sheared boundary came to every rank of the row.
                    let passed_on = h.axis != 0 || !self.grid.across_sheared::<S>(r, self.halo);
                    if passed_on && self.grid.sends::<S>(h, r, self.halo) {
                        h.send_slots.push(k as u32);
                        pack_particle(&mut h.outgoing, p, k);
                    }
                }
            }
            for h in &mut self.neighbors[halos] {
                self.transport
                    .exchange(h.rank, &h.outgoing, h.rank, &mut self.received);
                let first_label = p.len() as u32;
                unpack_particles(p, &self.received, predicted);
                h.receive_slots.clear();
                h.receive_slots.extend(first_label..p.len() as u32);
            }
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
        self.owned_constituents.sort_unstable_by_key(|&(_, c)| c);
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
