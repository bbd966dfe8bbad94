//! Summed observables of a decomposed run: [`Decomposed::sample_summed`] takes each rank's
//! part of a [`SummedObservable`]'s sample and adds the parts up exactly, without gathering
//! the state.

use super::{Decomposed, Transport, push_vector, vector};
use crate::body::Tether;
use crate::error::{DecompositionError, Error};
use crate::force::PairForce;
use crate::integrate::Integrator;
use crate::simulation::{Part, SummedObservable};
use crate::space::Space;
use crate::thermostat::PairThermostat;

/// A rank's part of a sample: its owned particles in the order of their labels, then the
/// copies of the others within the observable's reach; kept between samples.
#[derive(Debug)]
pub(super) struct PartBuffers<S: Space> {
    positions: Vec<S::Vector>,
    velocities: Vec<S::Vector>,
    ids: Vec<u32>,
    species: Vec<u32>,
    outgoing: Vec<f64>,
}

impl<S: Space> Default for PartBuffers<S> {
    fn default() -> Self {
        Self {
            positions: Vec::new(),
            velocities: Vec::new(),
            ids: Vec::new(),
            species: Vec::new(),
            outgoing: Vec::new(),
        }
    }
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether, C: Transport>
    Decomposed<S, F, T, I, B, C>
{
    /// Adds one sample of the whole system to `observable`, on every rank: each rank sums
    /// the terms of its own particles (and of the pairs around them, with copies of the
    /// particles within the observable's [`reach`](SummedObservable::reach) of its sub-box,
    /// brought by one exchange per neighbor), and one exact integer sum over the ranks adds
    /// the parts up. The sample has the bits of one process's ([`SummedObservable`]'s own
    /// `sample`), at any rank count, and no rank holds more than its part. Collective.
    ///
    /// ```
    /// use dpd::observe::RadialDistribution;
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
    /// let mut rdf = RadialDistribution::new(&b, 3.0, 0.1)?;
    /// for _ in 0..5 {
    ///     alone.run(10)?;
    ///     rdf.sample(&alone)?;
    /// }
    /// let counts = std::thread::scope(|scope| {
    ///     let ranks: Vec<_> = ThreadRanks::new(3)
    ///         .into_iter()
    ///         .map(|rank| {
    ///             scope.spawn(move || -> Result<Vec<u64>, Error> {
    ///                 let mut run = build()?.decompose(rank)?;
    ///                 let mut rdf = RadialDistribution::new(&b, 3.0, 0.1)?;
    ///                 for _ in 0..5 {
    ///                     run.run(10)?;
    ///                     run.sample_summed(&mut rdf)?;
    ///                 }
    ///                 Ok(rdf.pair_counts().to_vec())
    ///             })
    ///         })
    ///         .collect();
    ///     ranks.into_iter().map(|r| r.join().unwrap()).collect::<Result<Vec<_>, _>>()
    /// })?;
    /// // Every rank holds the whole RDF, the one-process one.
    /// assert_eq!(counts, vec![rdf.pair_counts().to_vec(); 3]);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// On every rank, for an observable of pairs (a positive reach):
    /// [`DecompositionError::ReachBeyondNeighbors`] where the reach plus the neighbor skin is
    /// longer than the sub-boxes are thick along an axis cut into three or more, and
    /// [`DecompositionError::Unsupported`] on a grid that cuts a sheared box's flow axis
    /// (sample on the gathered state then: [`run_observed`](Self::run_observed)). The
    /// observable's own errors on their rank, and [`Error::Remote`] naming that rank on the
    /// others.
    pub fn sample_summed<O>(&mut self, observable: &mut O) -> Result<(), Error>
    where
        O: SummedObservable<S> + ?Sized,
    {
        let reach = self.reach_of(observable.reach())?;
        self.fill_part(reach);
        let buffers = &self.part;
        let part = Part {
            periodic_box: &self.local.periodic_box,
            positions: &buffers.positions,
            velocities: &buffers.velocities,
            ids: &buffers.ids,
            species: &buffers.species,
            owned: self.owned,
            bodies: &self.local.bodies,
            counts_bodies: self.rank() == 0,
        };
        let outcome = observable.part_sums(&part);
        self.agree_on(outcome)?;
        self.transport.sum(observable.sums());
        let outcome = observable.record();
        self.agree_on(outcome)
    }

    /// How far beyond its sub-box a rank must see the others for an observable of reach
    /// `reach`: that, plus the skin when it counts pairs, since an owned particle moves up to
    /// half the skin away from its sub-box between rebuilds and the partner is within `reach`
    /// of it (the other half keeps a margin).
    fn reach_of(&self, reach: f64) -> Result<f64, Error> {
        if reach <= 0.0 {
            return Ok(0.0);
        }
        if self.grid.cuts_sheared_flow() {
            return Err(Error::Decomposition(DecompositionError::Unsupported(
                "a summed observable of pairs on a grid that cuts a sheared box's flow axis \
                 (whose particles the flow carries out of their sub-boxes between rebuilds)",
            )));
        }
        let reach = reach + self.local.neighbors.skin();
        for axis in 0..S::DIM {
            let (_, thickness) = self.grid.bounds(axis, 0);
            if self.grid.shape[axis] >= 3 && reach > thickness {
                return Err(Error::Decomposition(
                    DecompositionError::ReachBeyondNeighbors {
                        reach,
                        axis,
                        thickness,
                    },
                ));
            }
        }
        Ok(reach)
    }

    /// Fills the part's buffers: the owned particles, then, exchanged stage by stage as the
    /// ghosts are (`Grid::sends` at `reach`, one hop along
    /// each axis), the others within `reach` of the sub-box, each once: a partner within the
    /// observable's reach of an owned particle is in a sub-box next to this one.
    fn fill_part(&mut self, reach: f64) {
        let p = &self.local.particles;
        let part = &mut self.part;
        part.positions.clear();
        part.velocities.clear();
        part.ids.clear();
        part.species.clear();
        for &slot in &p.slot_of_id[..self.owned] {
            let slot = slot as usize;
            part.positions.push(p.positions[slot]);
            part.velocities.push(p.velocities[slot]);
            part.ids.push(p.ids[slot]);
            part.species.push(p.species[slot]);
        }
        if reach <= 0.0 {
            return;
        }
        let stride = 2 + S::DIM;
        for stage in &self.stages {
            let candidates = part.positions.len();
            for h in &self.neighbors[stage.clone()] {
                part.outgoing.clear();
                for k in 0..candidates {
                    let r = part.positions[k];
                    if self.grid.sends::<S>(h, r, reach) {
                        part.outgoing
                            .extend([f64::from(part.ids[k]), f64::from(part.species[k])]);
                        push_vector::<S>(&mut part.outgoing, r);
                    }
                }
                self.transport
                    .exchange(h.rank, &part.outgoing, h.rank, &mut self.received);
                for w in self.received.chunks_exact(stride) {
                    part.ids.push(w[0] as u32);
                    part.species.push(w[1] as u32);
                    part.positions.push(vector::<S>(&w[2..]));
                }
            }
        }
    }
}
