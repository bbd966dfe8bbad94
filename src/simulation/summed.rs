//! Observables whose sample is a sum over particles and pairs: [`SummedObservable`], which a
//! decomposed run sums over its ranks exactly
//! ([`Decomposed::sample_summed`](crate::simulation::Decomposed::sample_summed)), and the
//! [`Part`] of the particles each partial sum is taken over.

use super::View;
use crate::body::Bodies;
use crate::boundary::PeriodicBox;
use crate::error::Error;
use crate::space::Space;

/// The particles that one partial sum of a [`SummedObservable`] is taken over: in one process,
/// all of them; on a rank of a decomposed run, the rank's own particles first, then copies of
/// the others within the observable's [`reach`](SummedObservable::reach) of its sub-box, each
/// once.
#[derive(Debug, Clone, Copy)]
pub struct Part<'a, S: Space> {
    /// The simulation's box, with its current shear offset.
    pub periodic_box: &'a PeriodicBox<S>,
    /// The positions, inside the box: the part's own particles (`0..owned`), then the copies.
    pub positions: &'a [S::Vector],
    /// The velocities of the part's own particles (`owned` of them).
    pub velocities: &'a [S::Vector],
    /// The particles' ids, in the order of `positions`.
    pub ids: &'a [u32],
    /// The particles' species, in the order of `positions`.
    pub species: &'a [u32],
    /// How many of the particles are the part's own.
    pub owned: usize,
    /// Every body: each part holds all of them.
    pub bodies: &'a Bodies<S>,
    /// Whether this part adds the terms of the bodies alone (their count, the pairs of their
    /// centres): one part does (rank 0's), since every part holds every body.
    pub counts_bodies: bool,
}

impl<S: Space> Part<'_, S> {
    /// Whether particle `k` of the part is its own (not a copy of another part's).
    #[inline]
    pub fn owns(&self, k: usize) -> bool {
        k < self.owned
    }

    /// The positions of the part's own particles that belong to no body: its solvent.
    pub fn own_solvent(&self) -> impl Iterator<Item = S::Vector> + '_ {
        self.positions[..self.owned]
            .iter()
            .zip(self.ids)
            .filter(|&(_, &id)| self.bodies.body_of(id).is_none())
            .map(|(&r, _)| r)
    }
}

/// An observable whose sample is a sum of integers over the particles and pairs, so that
/// sums over the parts of a split system add up to the whole system's, exactly and in any
/// order: counts, or real terms each rounded to a fixed point (`(x * 2^30).round() as i64`)
/// before they are added. A decomposed run takes each sample as one integer sum over its
/// ranks, with the same bits at any rank count and as in one process, where
/// [`sample_view`] takes it over all particles.
///
/// A term belongs to one part: a particle's to the part that owns it, a pair's to the part
/// that owns the particle it is counted around (the reference of an RDF), a body's to the
/// part that [`counts_bodies`](Part::counts_bodies).
///
/// The RDF, the velocity profile and the solvent density around colloids are summed
/// observables. A new one is one impl, here the number of particles within `x < 1`:
///
/// ```
/// use dpd::simulation::{Part, SummedObservable, sample_view};
/// use dpd::prelude::*;
/// #[derive(Default)]
/// struct NearWall {
///     sums: [i64; 1],
///     samples: Vec<i64>,
/// }
/// impl<S: Space> SummedObservable<S> for NearWall {
///     fn part_sums(&mut self, part: &Part<'_, S>) -> Result<(), Error> {
///         let own = &part.positions[..part.owned];
///         self.sums = [own.iter().filter(|r| r[0] < 1.0).count() as i64];
///         Ok(())
///     }
///     fn sums(&mut self) -> &mut [i64] {
///         &mut self.sums
///     }
///     fn record(&mut self) -> Result<(), Error> {
///         self.samples.push(self.sums[0]);
///         Ok(())
///     }
/// }
/// let b = PeriodicBox::<D2>::cubic(10.0)?;
/// let sim = Simulation::builder(b)
///     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1)?)
///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
///     .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, Linear)?)
///     .time_step(0.02)
///     .build()?;
/// let mut near = NearWall::default();
/// sample_view(&mut near, &sim)?;
/// let expected = sim.particles().positions().iter().filter(|r| r.x < 1.0).count();
/// assert_eq!(near.samples, [expected as i64]);
/// # Ok::<(), dpd::Error>(())
/// ```
pub trait SummedObservable<S: Space> {
    /// How far beyond its own particles a part must see the others (DPD length units): the
    /// longest pair distance the observable counts; 0 (the default) for terms of single
    /// particles.
    fn reach(&self) -> f64 {
        0.0
    }

    /// Sets [`sums`](Self::sums) to the terms of `part`.
    ///
    /// # Errors
    /// An observable's own check of the part (the box it was made for, say): in a decomposed
    /// run, every rank's outcome is agreed on before the sums are added up.
    fn part_sums(&mut self, part: &Part<'_, S>) -> Result<(), Error>;

    /// The integers of one sample, as many on every part (an observable made alike on every
    /// rank): after [`part_sums`](Self::part_sums), those of a part; replaced with their sums
    /// over every part before [`record`](Self::record).
    fn sums(&mut self) -> &mut [i64];

    /// Records one sample from the whole system's [`sums`](Self::sums).
    ///
    /// # Errors
    /// An observable's check of the whole sample (an empty bin it must divide by, say),
    /// which sees the same sums on every rank.
    fn record(&mut self) -> Result<(), Error>;
}

/// Takes one sample of `observable` over every particle of `sim`: one part that owns all of
/// them and counts the bodies.
///
/// # Errors
/// Those of [`SummedObservable::part_sums`] and [`SummedObservable::record`].
pub fn sample_view<S: Space, O: SummedObservable<S> + ?Sized>(
    observable: &mut O,
    sim: &dyn View<S>,
) -> Result<(), Error> {
    let p = sim.particles();
    observable.part_sums(&Part {
        periodic_box: sim.periodic_box(),
        positions: p.positions(),
        velocities: p.velocities(),
        ids: p.ids(),
        species: p.species(),
        owned: p.len(),
        bodies: sim.bodies(),
        counts_bodies: true,
    })?;
    observable.record()
}
