//! Domain decomposition: one simulation shared by several ranks, each owning the particles of
//! one sub-box of the box ([`Decomposed`], which says how).

mod grid;
mod transport;
pub use transport::{ThreadRanks, Transport};

#[cfg(feature = "mpi")]
mod mpi;
#[cfg(feature = "mpi")]
pub use mpi::MpiTransport;

use super::builder::Start;
use super::checkpoint::checkpoint_legs;
use super::view::{hash_bodies, hash_particles};
use super::{INSTABILITIES, Needs, Observer, Simulation, SimulationBuilder, View};
use crate::body::Tether;
use crate::error::{DecompositionError, Error};
use crate::force::PairForce;
use crate::integrate::Integrator;
use crate::pair_loop::{FixedTensor, FixedVirial, PairVirial};
use crate::particles::Particles;
use crate::space::Space;
use crate::thermostat::PairThermostat;
use grid::{Grid, choose_grid, too_thin};
use serde::Serialize;
use std::path::Path;

/// A [`Simulation`] shared by the ranks of a [`Transport`] (MPI processes, or threads as
/// ranks), this rank holding the particles of its sub-box of the box and the ghosts next to it,
/// with the trajectory of one process bit for bit; made by [`Simulation::decompose`]. Every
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
/// Rigid bodies are moved by every rank alike: each step the owners of their constituents
/// share the constituents' positions and pair forces, and every rank runs the coupling on
/// them as one process does (the float sums of each body's force and torque in constituent
/// order), so a colloid may span any number of sub-boxes. This costs a gather of all constituents
/// per step, which suits suspensions with a modest share of their particles in bodies.
///
/// Not yet decomposed (refused with [`DecompositionError::Unsupported`]): bodies whose
/// constituents do not interact with each other, and integrators that split the thermostat
/// off (Shardlow's). Measures are taken on the gathered state ([`Decomposed::run_observed`],
/// [`Decomposed::snapshot`], [`Decomposed::into_simulation`]), but for the pressure tensor's pair virial, which each rank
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
    grid: Grid,
    /// The list cutoff `rc + skin`: the ghosts are the particles this close to the sub-box.
    halo: f64,
    owned: usize,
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

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether>
    Simulation<S, F, T, I, B>
{
    /// Shares this simulation among the ranks of `transport`, each owning the particles in one
    /// sub-box of a grid over the box: of the grids of as many sub-boxes, the one with the
    /// fewest ghosts per rank (two ranks cut the last axis; [`Decomposed::grid`] tells which).
    /// Every rank builds the same simulation and calls this; the decomposed run then has this
    /// one's trajectory bit for bit, at any rank and thread count ([`Decomposed`] says how).
    ///
    /// # Errors
    /// - [`DecompositionError::Unsupported`] for bodies whose constituents do not interact,
    ///   or an integrator that splits the thermostat off.
    /// - [`DecompositionError::TooManyRanks`] when every grid of `ranks` sub-boxes has one
    ///   thinner than the cutoff plus the skin.
    /// - [`DecompositionError::RanksDisagree`] on every rank when the ranks built different
    ///   simulations.
    pub fn decompose<C: Transport>(
        self,
        transport: C,
    ) -> Result<Decomposed<S, F, T, I, B, C>, Error> {
        self.decompose_with(transport, None)
    }

    /// [`decompose`](Self::decompose) on a given grid: `grid[a]` sub-boxes along axis `a`,
    /// as many in all as the transport has ranks.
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
    /// // Four ranks, each a thread here, on a grid of 2 x 2 sub-boxes.
    /// let grids = std::thread::scope(|scope| {
    ///     let ranks: Vec<_> = ThreadRanks::new(4)
    ///         .into_iter()
    ///         .map(|rank| {
    ///             scope.spawn(move || -> Result<Vec<usize>, Error> {
    ///                 let mut run = build()?.decompose_on_grid(rank, &[2, 2])?;
    ///                 run.run(10)?;
    ///                 Ok(run.grid().to_vec())
    ///             })
    ///         })
    ///         .collect();
    ///     ranks.into_iter().map(|r| r.join().unwrap()).collect::<Result<Vec<_>, _>>()
    /// })?;
    /// assert_eq!(grids, vec![vec![2, 2]; 4]);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// - [`DecompositionError::GridMismatch`] when `grid` does not give one count per axis,
    ///   each at least 1, whose product is the number of ranks.
    /// - [`DecompositionError::SubBoxTooThin`] when a cut axis's sub-boxes are thinner than the
    ///   cutoff plus the skin.
    /// - As [`decompose`](Self::decompose).
    pub fn decompose_on_grid<C: Transport>(
        self,
        transport: C,
        grid: &[usize],
    ) -> Result<Decomposed<S, F, T, I, B, C>, Error> {
        self.decompose_with(transport, Some(grid))
    }

    fn decompose_with<C: Transport>(
        self,
        mut transport: C,
        grid: Option<&[usize]>,
    ) -> Result<Decomposed<S, F, T, I, B, C>, Error> {
        let fingerprint = fingerprint(&self, self.state_hash(), self.particles.len());
        let grid = grid_for(&self, &mut transport, grid, fingerprint)?;
        let mut local = self;
        let all = std::mem::replace(&mut local.particles, Particles::empty());
        let predicted = !all.predicted_velocities.is_empty();
        for id in 0..all.len() {
            let k = all.slot_of(id);
            if grid.owner::<S>(all.positions[k]) == grid.rank {
                local.particles.push(
                    id as u32,
                    all.species[k],
                    all.positions[k],
                    all.velocities[k],
                    predicted.then(|| all.predicted_velocities[k]),
                );
            }
        }
        // The owned particles keep the forces of the simulation they came from.
        let forces: Vec<S::Vector> = (0..all.len())
            .map(|id| all.forces[all.slot_of(id)])
            .collect();
        drop(all);
        let mut run = Decomposed::new(local, transport, grid);
        run.local.particles.set_forces_by_id(&forces);
        Ok(run)
    }
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether>
    SimulationBuilder<S, F, T, I, B>
{
    /// [`build`](Self::build) straight into a run shared by the ranks of `transport`, as
    /// [`Simulation::decompose`] shares a built one, with the same trajectory; but each rank
    /// keeps only the particles of its sub-box (and then its ghosts), so that no rank holds the
    /// whole system beyond the builder's input. This is the way in for a system too large for
    /// one machine's memory, and for a restart from a checkpoint at any rank count
    /// ([`SimulationBuilder::from_checkpoint`]).
    ///
    /// ```
    /// use dpd::prelude::*;
    /// use dpd::simulation::ThreadRanks;
    /// let b = PeriodicBox::<D3>::cubic(8.0)?;
    /// let builder = || {
    ///     Simulation::builder(b)
    ///         .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 7).unwrap())
    ///         .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
    ///         .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, Linear).unwrap())
    ///         .time_step(0.02)
    ///         .threads(1)
    /// };
    /// let mut alone = builder().build()?;
    /// alone.run(20)?;
    /// let runs = std::thread::scope(|scope| {
    ///     let ranks: Vec<_> = ThreadRanks::new(2)
    ///         .into_iter()
    ///         .map(|rank| {
    ///             scope.spawn(move || -> Result<(usize, u64), Error> {
    ///                 let mut run = builder().build_decomposed(rank)?;
    ///                 let owned = run.owned_particles();
    ///                 run.run(20)?;
    ///                 Ok((owned, run.state_hash()?))
    ///             })
    ///         })
    ///         .collect();
    ///     ranks.into_iter().map(|r| r.join().unwrap()).collect::<Result<Vec<_>, _>>()
    /// })?;
    /// // Each rank held its half of the particles, and the run is the one-process run.
    /// assert_eq!(runs[0].0 + runs[1].0, alone.particles().len());
    /// assert!(runs.iter().all(|&(_, hash)| hash == alone.state_hash()));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`build`](Self::build) and [`Simulation::decompose`], on every rank alike for an input
    /// that every rank shares.
    pub fn build_decomposed<C: Transport>(
        self,
        transport: C,
    ) -> Result<Decomposed<S, F, T, I, B, C>, Error> {
        self.build_decomposed_with(transport, None)
    }

    /// [`build_decomposed`](Self::build_decomposed) on a given grid, as
    /// [`Simulation::decompose_on_grid`].
    ///
    /// # Errors
    /// As [`build`](Self::build) and [`Simulation::decompose_on_grid`].
    pub fn build_decomposed_on_grid<C: Transport>(
        self,
        transport: C,
        grid: &[usize],
    ) -> Result<Decomposed<S, F, T, I, B, C>, Error> {
        self.build_decomposed_with(transport, Some(grid))
    }

    fn build_decomposed_with<C: Transport>(
        self,
        mut transport: C,
        grid: Option<&[usize]>,
    ) -> Result<Decomposed<S, F, T, I, B, C>, Error> {
        let (mut local, start) = self.assemble()?;
        let Start {
            particles: set,
            forces,
            body_forces,
            ..
        } = start;
        // Checked before the first collective call, so that a bad checkpoint fails every rank
        // alike; the particles' forces are put in once they are placed.
        let restored = local.restore_forces(forces.as_deref(), body_forces.as_ref(), set.len())?;
        let states = set
            .positions
            .iter()
            .copied()
            .zip(set.velocities.iter().copied());
        let hash = hash_bodies(hash_particles::<S>(states), &local.bodies);
        let grid = grid_for(
            &local,
            &mut transport,
            grid,
            fingerprint(&local, hash, set.len()),
        )?;
        let predicted = local.integrator.uses_predicted_velocities();
        // Room for the owned particles and their ghosts (the sub-box grown by the halo on each
        // cut axis), so that the arrays do not grow by doubling past them.
        let owned = set
            .positions
            .iter()
            .filter(|&&r| grid.owner::<S>(r) == grid.rank)
            .count();
        local.particles.reserve(
            (owned as f64 * grid.grown_volume::<S>(local.cutoff + local.neighbors.skin())) as usize,
            predicted,
        );
        for id in 0..set.len() {
            let (r, v) = (set.positions[id], set.velocities[id]);
            if grid.owner::<S>(r) == grid.rank {
                let p = &mut local.particles;
                p.push(id as u32, set.species[id], r, v, predicted.then_some(v));
            }
        }
        drop(set);
        let mut run = Decomposed::new(local, transport, grid);
        if let (true, Some(forces)) = (restored, &forces) {
            run.local.particles.set_forces_by_id(forces);
        } else {
            // The initial forces as `build` computes them, each owned particle's with the bits
            // of one process.
            let step = run.local.step;
            let forces = run.local.pair_forces::<false>(false, &run.owns);
            run.agree(step, forces.err())?;
            run.couple_bodies::<false>();
        }
        Ok(run)
    }
}

/// The grid of `transport`'s ranks for `sim` (whose particles are not needed): `grid`, or the
/// one with the fewest ghosts; after the checks that both ways into a decomposed run share,
/// `fingerprint` being the input's ([`fingerprint`]).
fn grid_for<S, F, T, I, B, C>(
    sim: &Simulation<S, F, T, I, B>,
    transport: &mut C,
    grid: Option<&[usize]>,
    fingerprint: u64,
) -> Result<Grid, Error>
where
    S: Space,
    F: PairForce,
    T: PairThermostat,
    I: Integrator,
    B: Tether,
    C: Transport,
{
    let fail = |why| Err(Error::Decomposition(why));
    if !sim.bodies.interact_within() {
        return fail(DecompositionError::Unsupported(
            "bodies whose constituents do not interact with each other",
        ));
    }
    if sim.integrator.splits_thermostat() {
        return fail(DecompositionError::Unsupported(
            "an integrator that splits the thermostat off (Shardlow)",
        ));
    }
    let (ranks, halo) = (transport.ranks(), sim.cutoff + sim.neighbors.skin());
    let sheared = sim.periodic_box.is_sheared();
    let (mut shape, mut edges) = ([1; 3], [1.0; 3]);
    for (axis, edge) in edges.iter_mut().enumerate().take(S::DIM) {
        *edge = sim.periodic_box.edges()[axis];
    }
    match grid {
        None => {
            let Some(chosen) = choose_grid(ranks, &edges[..S::DIM], halo, sheared) else {
                let cuts = |a: usize| ((edges[a] / halo) as usize).max(1);
                return fail(DecompositionError::TooManyRanks {
                    ranks,
                    most: (0..S::DIM).map(cuts).product(),
                    edges: edges[..S::DIM].to_vec(),
                    halo,
                });
            };
            shape = chosen;
        }
        Some(grid) => {
            if grid.len() != S::DIM || grid.contains(&0) || grid.iter().product::<usize>() != ranks
            {
                return fail(DecompositionError::GridMismatch {
                    grid: grid.to_vec(),
                    ranks,
                });
            }
            if let Some((axis, thickness)) = too_thin(grid, &edges[..S::DIM], halo) {
                return fail(DecompositionError::SubBoxTooThin {
                    axis,
                    thickness,
                    halo,
                });
            }
            shape[..S::DIM].copy_from_slice(grid);
        }
    }
    // The same input on every rank: its fingerprint's largest and smallest agree.
    let agree = [fingerprint >> 32, fingerprint & 0xffff_ffff]
        .into_iter()
        .all(|half| {
            let x = half as f64;
            transport.max(x) == -transport.max(-x)
        });
    if !agree {
        return fail(DecompositionError::RanksDisagree);
    }
    Ok(Grid::new(transport.rank(), shape, edges, sheared))
}

/// A hash of the input of a run, which ranks compare: `state_hash` of its particles and
/// bodies, and its step, time step, seed and particle count.
fn fingerprint<S, F, T, I, B>(sim: &Simulation<S, F, T, I, B>, state_hash: u64, n: usize) -> u64
where
    S: Space,
    F: PairForce,
    T: PairThermostat,
    I: Integrator,
    B: Tether,
{
    let mut hash = state_hash;
    for word in [sim.step, sim.dt.to_bits(), sim.seed(), n as u64] {
        hash = (hash ^ word).wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether, C: Transport>
    Decomposed<S, F, T, I, B, C>
{
    /// The run of `local`, which holds this rank's owned particles (labelled in the order
    /// pushed), on `grid`: its ghosts attached, the particles sorted (their forces are then
    /// to be put in).
    fn new(local: Simulation<S, F, T, I, B>, transport: C, grid: Grid) -> Self {
        let neighbors = grid.halos(S::DIM);
        let mut stages: Vec<std::ops::Range<usize>> = Vec::new();
        for (k, h) in neighbors.iter().enumerate() {
            match stages.last_mut() {
                Some(stage) if neighbors[stage.start].axis == h.axis => stage.end = k + 1,
                _ => stages.push(k..k + 1),
            }
        }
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
        let halo = local.cutoff + local.neighbors.skin();
        let owned = local.particles.len();
        let mut run = Decomposed {
            local,
            transport,
            grid,
            halo,
            owned,
            ghost_slots: Vec::new(),
            owns: Vec::new(),
            neighbors,
            stages,
            constituent_of,
            owned_constituents: Vec::new(),
            constituent_positions: vec![S::zero(); count],
            constituent_forces: vec![S::zero(); count],
            spare: Particles::empty(),
            received: Vec::new(),
            spare_words: Vec::new(),
        };
        // The labels of the owned particles are their push order until the first rebuild.
        run.attach_ghosts();
        run
    }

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

    /// [`View::state_hash`] of the whole simulation, on every rank: equal to the hash of the
    /// same simulation run in one process.
    ///
    /// # Errors
    /// None yet; the `Result` leaves room for a transport that can fail.
    pub fn state_hash(&mut self) -> Result<u64, Error> {
        // Hashed on rank 0, which alone holds the whole state, and sent to the others as two
        // exact 32-bit halves (the largest of theirs, which send nothing larger).
        let mut all = Vec::new();
        self.gather(&mut all, Some(0));
        let rows = rows_by_id::<S>(&all);
        let states = rows
            .iter()
            .map(|w| (vector::<S>(&w[2..]), vector::<S>(&w[2 + S::DIM..])));
        let hash = hash_bodies(hash_particles::<S>(states), &self.local.bodies);
        drop(all);
        let mut half = |x: u64| {
            let own = if self.rank() == 0 { x as f64 } else { -1.0 };
            self.transport.max(own) as u64
        };
        Ok(half(hash >> 32) << 32 | half(hash & 0xffff_ffff))
    }

    /// The whole simulation, gathered on every rank: the one-process simulation this run
    /// is, to measure, write a checkpoint of, or run on alone.
    ///
    /// # Errors
    /// None yet; the `Result` leaves room for a transport that can fail.
    pub fn into_simulation(mut self) -> Result<Simulation<S, F, T, I, B>, Error> {
        let mut all = Vec::new();
        self.gather(&mut all, None);
        let mut sim = self.local;
        fill_from_gathered(&mut sim, &all);
        Ok(sim)
    }

    /// Every owned particle's id, species, position, velocity, force and predicted velocity
    /// (zero where not kept), from every rank, into `all` on rank `root`, or on every rank
    /// without one (read by `rows_by_id`).
    fn gather(&mut self, all: &mut Vec<f64>, root: Option<usize>) {
        let p = &self.local.particles;
        // A buffer of its own, freed after: this rank's whole part, not to be kept between
        // the gathers.
        let mut words = Vec::with_capacity(self.owned * (2 + 4 * S::DIM));
        for label in 0..self.owned {
            let slot = p.slot_of_id[label] as usize;
            words.extend([f64::from(p.ids[slot]), f64::from(p.species[slot])]);
            for v in [p.positions[slot], p.velocities[slot], p.forces[slot]] {
                push_vector::<S>(&mut words, v);
            }
            let predicted = p.predicted_velocities.get(slot).copied();
            push_vector::<S>(&mut words, predicted.unwrap_or(S::zero()));
        }
        match root {
            Some(root) => self.transport.gather(root, &words, all),
            None => self.transport.all_gather(&words, all),
        }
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

    /// At a rebuild: the owned particles that left the sub-box go to the rank of their new
    /// one, stage by stage (a particle that crossed an edge or a corner is passed on), and the
    /// ghosts are chosen anew.
    fn redistribute(&mut self) {
        let predicted = !self.local.particles.predicted_velocities.is_empty();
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
        let predicted = !self.local.particles.predicted_velocities.is_empty();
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
    /// for nothing (`None`, e.g. the trajectory writer on the ranks other than 0). Where only
    /// rank 0's observer asks, the state is gathered on rank 0 alone, and the other ranks
    /// never hold the whole system: observe on rank 0 for a system too large for one rank's
    /// share of memory. A gather costs about one step's worth of the whole system's
    /// particles: observe every so many steps.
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
            // Gathered on rank 0 alone unless another rank's observer asks too.
            let elsewhere = needs != Needs::Nothing && self.rank() != 0;
            let root = (self.transport.max(f64::from(u8::from(elsewhere))) == 0.0).then_some(0);
            let Some(sim) = self.gather_into(&mut snapshot, root) else {
                return self.agree_on(Ok(()));
            };
            let pressure = virial.map(|virial| sim.pressure_tensor_from(virial));
            let observed = match needs {
                Needs::Nothing => Ok(()),
                _ => observer.observe(sim, pressure.as_ref()),
            };
            self.agree_on(observed)
        });
        let flushed = observer.flush();
        run.and(flushed)
    }

    /// The whole simulation gathered on rank `rank` (`None` on the others) while the run goes
    /// on: to measure, or to open files with. Collective. Only that rank holds the whole
    /// state; [`into_simulation`](Self::into_simulation) gives it to every rank.
    ///
    /// # Errors
    /// None yet; the `Result` leaves room for a transport that can fail.
    #[expect(
        clippy::type_complexity,
        reason = "the simulation on one rank, none on the others, and room for a failing transport"
    )]
    pub fn snapshot(&mut self, rank: usize) -> Result<Option<Simulation<S, F, T, I, B>>, Error> {
        let mut snapshot = None;
        self.gather_into(&mut snapshot, Some(rank));
        Ok(snapshot)
    }

    /// The whole simulation gathered into `snapshot` on rank `root` (on every rank without
    /// one), made from this rank's on the first call and refilled after (its buffers kept);
    /// `None` on the other ranks.
    fn gather_into<'a>(
        &mut self,
        snapshot: &'a mut Option<Simulation<S, F, T, I, B>>,
        root: Option<usize>,
    ) -> Option<&'a Simulation<S, F, T, I, B>> {
        let mut all = std::mem::take(&mut self.spare_words);
        self.gather(&mut all, root);
        let here = root.is_none_or(|root| root == self.rank());
        let local = &self.local;
        let sim = here.then(|| {
            let sim = snapshot.get_or_insert_with(|| local.clone());
            sim.step = local.step;
            sim.periodic_box = local.periodic_box;
            sim.bodies.clone_from(&local.bodies);
            fill_from_gathered(sim, &all);
            &*sim
        });
        self.spare_words = all;
        sim
    }
}

impl<S, F, T, I, B, C> Decomposed<S, F, T, I, B, C>
where
    S: Space,
    F: PairForce + Clone + Serialize,
    T: PairThermostat + Clone + Serialize,
    I: Integrator + Clone + Serialize,
    B: Tether + Clone + Serialize,
    C: Transport,
{
    /// Saves the checkpoint of the whole run to `path`, written once, by rank 0, atomically:
    /// the one-process run's checkpoint ([`Simulation::save_checkpoint`]), which resumes at any
    /// rank count ([`SimulationBuilder::build_decomposed`]) or in one process. Collective.
    ///
    /// # Errors
    /// As [`Checkpoint::save`](super::Checkpoint::save) on rank 0, and [`Error::Remote`]
    /// naming rank 0 on the others.
    pub fn save_checkpoint(&mut self, path: &Path) -> Result<(), Error> {
        let saved = match self.snapshot(0)? {
            Some(whole) => whole.save_checkpoint(path),
            None => Ok(()),
        };
        self.agree_on(saved)
    }

    /// As [`run_observed`](Self::run_observed), saving a checkpoint to `path`
    /// ([`save_checkpoint`](Self::save_checkpoint)) after every step that is a multiple of
    /// `interval`, as [`Simulation::run_checkpointed`] does: a job that stops (a rank killed,
    /// a blow-up) leaves the checkpoint of the last multiple, from which it resumes bit for bit
    /// at any rank count.
    ///
    /// # Errors
    /// As [`Simulation::run_checkpointed`], on every rank alike.
    pub fn run_checkpointed<O>(
        &mut self,
        steps: u64,
        interval: u64,
        path: &Path,
        observer: &mut O,
    ) -> Result<(), Error>
    where
        O: Observer<S> + ?Sized,
    {
        for (leg, save) in checkpoint_legs(self.local.step, steps, interval)? {
            self.run_observed(leg, observer)?;
            if save {
                self.save_checkpoint(path)?;
            }
        }
        Ok(())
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
