//! How a decomposed run starts: from a builder, each rank keeping its part of the input
//! ([`SimulationBuilder::build_decomposed`]), or from a simulation built on every rank
//! ([`Simulation::decompose`]); the grid and the checks both ways share.

use super::grid::{Grid, choose_grid, too_thin};
use super::{Decomposed, Transport};
use crate::body::Tether;
use crate::error::{DecompositionError, Error};
use crate::force::PairForce;
use crate::integrate::Integrator;
use crate::particles::Particles;
use crate::simulation::builder::Start;
use crate::simulation::view::{hash_bodies, hash_particles};
use crate::simulation::{Simulation, SimulationBuilder, View};
use crate::space::Space;
use crate::thermostat::PairThermostat;

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether>
    Simulation<S, F, T, I, B>
{
    /// Shares this simulation among the ranks of `transport`, each owning the particles in one
    /// sub-box of a grid over the box: of the grids of as many sub-boxes, the one with the
    /// fewest ghosts per rank (two ranks cut the last axis; [`Decomposed::grid`] tells which).
    /// Every rank builds the same simulation and calls this; the decomposed run then has this
    /// one's trajectory bit for bit, at any rank and thread count ([`Decomposed`] says how).
    /// Every rank has held the whole system by then: for a system too large for that, build
    /// it decomposed ([`SimulationBuilder::build_decomposed`]).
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
        let predicted = local.integrator.uses_predicted_velocities();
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
        let particles = all.len();
        drop(all);
        let mut run = Decomposed::new(local, transport, grid, particles);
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
    /// As [`build`](Self::build) and [`Simulation::decompose`], on every rank alike; where
    /// the input fails a check on some ranks only (the ranks were given different inputs),
    /// [`DecompositionError::RanksDisagree`] on the others.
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
        // The input's checks, a checkpoint's forces included (put in once the particles are
        // placed); a rank whose input fails them fails every rank, none left waiting.
        let assembled = self.assemble().and_then(|(mut local, start)| {
            let (forces, bodies) = (start.forces.as_deref(), start.body_forces.as_ref());
            let restored = local.restore_forces(forces, bodies, start.particles.len())?;
            Ok((local, start, restored))
        });
        let failed = transport.max(f64::from(u8::from(assembled.is_err())));
        let (mut local, start, restored) = match assembled {
            Ok(_) if failed > 0.0 => {
                return Err(Error::Decomposition(DecompositionError::RanksDisagree));
            }
            assembled => assembled?,
        };
        let Start {
            particles: set,
            forces,
            ..
        } = start;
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
        // cut axis), so that the first placement does not grow the arrays by doubling past
        // them; a hint for the setup only (the cell sort swaps in scratch arrays, and the
        // rows of a cut sheared boundary hold more).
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
        let particles = set.len();
        drop(set);
        let mut run = Decomposed::new(local, transport, grid, particles);
        if let (true, Some(forces)) = (restored, &forces) {
            run.local.particles.set_forces_by_id(forces);
        } else {
            // The initial forces as `build` computes them, each owned particle's with the bits
            // of one process.
            let step = run.local.step;
            let forces = run.local.pair_forces::<false>(false, &run.owns);
            run.agree(step, forces.as_ref().err().cloned())?;
            forces?;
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
    // The same input (and grid) on every rank, first: its fingerprint's largest and smallest
    // agree. Every check below then gives every rank the same outcome.
    let given = grid.unwrap_or(&[]).iter().map(|&cuts| cuts as u64);
    let fingerprint = given.fold(fingerprint, |hash, cuts| {
        (hash ^ cuts).wrapping_mul(0x0000_0100_0000_01b3)
    });
    let agree = [fingerprint >> 32, fingerprint & 0xffff_ffff]
        .into_iter()
        .all(|half| {
            let x = half as f64;
            transport.max(x) == -transport.max(-x)
        });
    if !agree {
        return fail(DecompositionError::RanksDisagree);
    }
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
    Ok(Grid::new(transport.rank(), shape, edges, sheared))
}

/// A hash of the input of a run, which ranks compare: `state_hash` of its particles and
/// bodies, its step, time step, seed and particle count, its cutoff and skin, and what decides
/// the decomposition's refusals and messages (a split thermostat, bodies' inner pairs, the
/// predicted velocities).
fn fingerprint<S, F, T, I, B>(sim: &Simulation<S, F, T, I, B>, state_hash: u64, n: usize) -> u64
where
    S: Space,
    F: PairForce,
    T: PairThermostat,
    I: Integrator,
    B: Tether,
{
    let mut hash = state_hash;
    let flags = [
        sim.integrator.splits_thermostat(),
        sim.bodies.interact_within(),
        sim.integrator.uses_predicted_velocities(),
    ]
    .iter()
    .fold(0, |bits, &flag| bits << 1 | u64::from(flag));
    let words = [
        sim.step,
        sim.dt.to_bits(),
        sim.seed(),
        n as u64,
        sim.cutoff.to_bits(),
        sim.neighbors.skin().to_bits(),
        flags,
    ];
    for word in words {
        hash = (hash ^ word).wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether, C: Transport>
    Decomposed<S, F, T, I, B, C>
{
    /// The run of `local`, which holds this rank's owned particles (labelled in the order
    /// pushed) of the whole system's `particles`, on `grid`: its ghosts attached, the
    /// particles sorted (their forces are then to be put in).
    fn new(local: Simulation<S, F, T, I, B>, transport: C, grid: Grid, particles: usize) -> Self {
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
        for (c, &id) in constituents.enumerate() {
            if constituent_of.len() <= id as usize {
                constituent_of.resize(id as usize + 1, u32::MAX);
            }
            constituent_of[id as usize] = c as u32;
        }
        let halo = local.cutoff + local.neighbors.skin();
        let owned = local.particles.len();
        let mut run = Decomposed {
            local,
            transport,
            grid,
            halo,
            owned,
            particles,
            ghost_slots: Vec::new(),
            owns: Vec::new(),
            neighbors,
            stages,
            constituent_of,
            owned_constituents: Vec::new(),
            spare: Particles::empty(),
            received: Vec::new(),
            spare_words: Vec::new(),
            part: Default::default(),
        };
        // The labels of the owned particles are their push order until the first rebuild.
        run.attach_ghosts();
        run
    }
}
