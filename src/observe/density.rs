//! The solvent's number density around colloid centres, and the effective radius it gives a
//! colloid: where the density reaches half the bulk's, and the equimolar (Gibbs) dividing
//! surface.

use super::whole_bins;
use crate::boundary::PeriodicBox;
use crate::error::{Error, positive};
use crate::simulation::{Part, SummedObservable, View, sample_view};
use crate::space::Space;

/// The solvent's number density `n(r)` at distance `r` from a colloid's centre, averaged over
/// the colloids and the samples: how large a colloid is to its solvent, measured rather than
/// assumed ([`effective_radius`](Self::effective_radius)).
///
/// The centres are the bodies' centres of mass
/// ([`Bodies::positions`](crate::body::Bodies::positions)) and the solvent every particle of no
/// body. Bin `k` covers `[k dr, (k + 1) dr)`; with `h_k` the number of (centre, solvent)
/// pairs in it over all samples and `C` the number of centres summed over the samples,
///
/// `n_k = h_k / (C S::shell_volume(k dr, (k + 1) dr))`
///
/// (particles per unit volume, per unit area in 2D), exact for any bin width. Distances are
/// the periodic minimum image of the box at each sample, Lees-Edwards offset included, so a
/// sheared run is measured as it is; `r_max` may be at most half the smallest box edge, so
/// that a centre sees each solvent particle once. Every sample visits every centre-solvent
/// pair, `O(K N)` for `K` colloids among `N` particles (a few `N` operations for a dilute
/// suspension), and allocates nothing.
///
/// An ideal gas around a centre has `n_k` equal to the bulk density `N_s / V` in expectation,
/// with the Poisson error [`density_errors`](Self::density_errors); the density of a real
/// solvent near the surface depends on the colloid, and far from it is the bulk's.
///
/// A filled disc of radius 3 in the paper's 2D solvent at `n = 9`:
///
/// ```
/// use dpd::body::{BodyShape, Suspension};
/// use dpd::observe::SolventDensityProfile;
/// use dpd::params::{WATER_COMPRESSIBILITY, repulsion_from_compressibility};
/// use dpd::prelude::*;
/// let a = repulsion_from_compressibility::<D2>(9.0, 1.0, 1.0, WATER_COMPRESSIBILITY)?;
/// let b = PeriodicBox::<D2>::cubic(14.0)?; // at least 2 (2 R + rc)
/// let disc = BodyShape::<D2>::filled_disc(3.0, 9.0)?;
/// let s = Suspension::builder(b, disc, 9.0).colloids(1).cutoff(1.0).seed(1).build()?;
/// let mut sim = Simulation::builder(b)
///     .particles(s.particles)
///     .bodies(s.bodies)
///     .pair_force(SoftRepulsion::new(a, 1.0)?)
///     .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, PowerLaw::new(0.5)?)?)
///     .time_step(0.01)
///     .seed(1)
///     .build()?;
/// sim.run(100)?;
/// let mut profile = SolventDensityProfile::new(sim.periodic_box(), 6.0, 0.25)?;
/// for _ in 0..10 {
///     sim.run(10)?;
///     profile.sample(&sim)?;
/// }
/// let radius = profile.effective_radius(4.5)?; // the bulk: r in [4.5, 6)
/// assert!((radius.bulk_density - 9.0).abs() < 1.0);
/// assert!((radius.gibbs - 3.0).abs() < 0.5, "{radius:?}");
/// assert!(profile.mean_density_within(2.0)? < 0.3 * radius.bulk_density);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct SolventDensityProfile<S: Space> {
    periodic_box: PeriodicBox<S>,
    dr: f64,
    /// `h_k`, summed over the samples.
    counts: Vec<u64>,
    /// `C`: the centres, summed over the samples.
    centres: u64,
    samples: u64,
    /// One sample's pairs per bin, then its centres.
    sums: Vec<i64>,
}

impl<S: Space> SolventDensityProfile<S> {
    /// An empty profile for `periodic_box` in bins of width `dr` up to `r_max` (DPD length
    /// units; the number of bins is `r_max / dr`, rounded down unless within `1e-9` of an
    /// integer).
    ///
    /// ```
    /// use dpd::observe::SolventDensityProfile;
    /// use dpd::prelude::*;
    /// let profile = SolventDensityProfile::new(&PeriodicBox::<D2>::cubic(20.0)?, 8.0, 0.1)?;
    /// assert_eq!(profile.r().len(), 80);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NotPositive`] if `r_max` or `dr` is not positive and finite;
    /// [`Error::OutOfRange`] if `r_max` exceeds half the smallest box edge or `dr` exceeds
    /// `r_max` (or makes more than `1e8` bins).
    pub fn new(periodic_box: &PeriodicBox<S>, r_max: f64, dr: f64) -> Result<Self, Error> {
        let r_max = positive("profile r_max", r_max)?;
        let dr = positive("profile bin width dr", dr)?;
        if r_max > 0.5 * S::min_element(periodic_box.edges()) {
            return Err(Error::OutOfRange {
                name: "profile r_max",
                value: r_max,
                range: "(0, half the smallest box edge]",
            });
        }
        let bins = whole_bins(r_max / dr);
        if !(1.0..=1e8).contains(&bins) {
            return Err(Error::OutOfRange {
                name: "profile bin width dr",
                value: dr,
                range: "[r_max / 1e8, r_max]",
            });
        }
        Ok(Self {
            periodic_box: *periodic_box,
            dr,
            counts: vec![0; bins as usize],
            centres: 0,
            samples: 0,
            sums: vec![0; bins as usize + 1],
        })
    }

    /// Adds one sample: every body's centre against every particle of no body. A decomposed
    /// run samples it with
    /// [`Decomposed::sample_summed`](crate::simulation::Decomposed::sample_summed).
    ///
    /// # Errors
    /// [`Error::Observable`] if the simulation's box is not the one the profile was made for.
    pub fn sample(&mut self, sim: &dyn View<S>) -> Result<(), Error> {
        sample_view(self, sim)
    }

    /// Adds one sample from the colloids' centres and the solvent's positions.
    ///
    /// ```
    /// use dpd::observe::SolventDensityProfile;
    /// use dpd::prelude::*;
    /// use glam::DVec2;
    /// let b = PeriodicBox::<D2>::cubic(10.0)?;
    /// let mut profile = SolventDensityProfile::new(&b, 2.0, 1.0)?;
    /// // Across the periodic boundary: 0.5 and 1.5 from the centre.
    /// profile.sample_positions(&[DVec2::new(0.2, 5.0)], &[DVec2::new(9.7, 5.0), DVec2::new(8.7, 5.0)])?;
    /// let area = std::f64::consts::PI; // of the first bin
    /// assert_eq!(profile.density()?, [1.0 / area, 1.0 / (3.0 * area)]);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::PositionOutsideBox`] for a position that is not finite, its index counting
    /// the centres first, then the solvent (positions outside the box are taken at their
    /// periodic image).
    pub fn sample_positions(
        &mut self,
        centres: &[S::Vector],
        solvent: &[S::Vector],
    ) -> Result<(), Error> {
        if let Some(index) = centres
            .iter()
            .chain(solvent)
            .position(|&r| !S::is_finite(r))
        {
            let r = centres.iter().chain(solvent).nth(index);
            return Err(Error::PositionOutsideBox {
                index,
                position: format!("{r:?}"),
            });
        }
        self.count(centres, solvent.iter().copied(), centres.len());
        self.record()
    }

    /// Sets the sums to the (centre, solvent) pairs of one sample in each bin, and to
    /// `centre_count` centres.
    fn count(
        &mut self,
        centres: &[S::Vector],
        solvent: impl Iterator<Item = S::Vector>,
        centre_count: usize,
    ) {
        let inverse_dr = 1.0 / self.dr;
        let (histogram, count) = self.sums.split_at_mut(self.counts.len());
        histogram.fill(0);
        count[0] = centre_count as i64;
        for r in solvent {
            for &c in centres {
                let d = self.periodic_box.minimum_image(r - c);
                let bin = (S::dot(d, d).sqrt() * inverse_dr) as usize;
                if let Some(count) = histogram.get_mut(bin) {
                    *count += 1;
                }
            }
        }
    }

    /// The number of samples taken.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The bin width `dr`.
    pub fn bin_width(&self) -> f64 {
        self.dr
    }

    /// The distance `r` at the centre of each bin, `(k + 1/2) dr`.
    pub fn r(&self) -> Vec<f64> {
        (0..self.counts.len())
            .map(|k| (k as f64 + 0.5) * self.dr)
            .collect()
    }

    /// The volume (area in 2D) of bin `k` times the centres sampled.
    fn bin_norm(&self, k: usize) -> f64 {
        let inner = k as f64 * self.dr;
        self.centres as f64 * S::shell_volume(inner, inner + self.dr)
    }

    /// The solvent's number density `n_k` in each bin (see the type's docs).
    ///
    /// # Errors
    /// [`Error::Observable`] if no colloid centre was sampled.
    pub fn density(&self) -> Result<Vec<f64>, Error> {
        self.check_sampled()?;
        Ok((0..self.counts.len())
            .map(|k| self.counts[k] as f64 / self.bin_norm(k))
            .collect())
    }

    /// The counting (Poisson) error of each bin's density, `sqrt(h_k)` over the bin's norm:
    /// its standard error when the samples are independent, an underestimate when they are
    /// correlated (sample less often than the solvent's diffusion time over a bin then).
    ///
    /// # Errors
    /// As [`density`](Self::density).
    pub fn density_errors(&self) -> Result<Vec<f64>, Error> {
        self.check_sampled()?;
        Ok((0..self.counts.len())
            .map(|k| (self.counts[k] as f64).sqrt() / self.bin_norm(k))
            .collect())
    }

    /// The mean solvent density within `radius` of a centre: the pairs of the bins below
    /// `radius` (rounded down to a bin edge, within `1e-9` of a bin) over their volume.
    ///
    /// # Errors
    /// [`Error::Observable`] if no centre was sampled; [`Error::OutOfRange`] if `radius` is
    /// below one bin or beyond the last.
    pub fn mean_density_within(&self, radius: f64) -> Result<f64, Error> {
        self.check_sampled()?;
        let bins = whole_bins(radius / self.dr);
        if !(1.0..=self.counts.len() as f64).contains(&bins) {
            return Err(Error::OutOfRange {
                name: "radius of the mean density",
                value: radius,
                range: "[dr, r_max]",
            });
        }
        let bins = bins as usize;
        let pairs: u64 = self.counts[..bins].iter().sum();
        let volume = S::shell_volume(0.0, bins as f64 * self.dr);
        Ok(pairs as f64 / (self.centres as f64 * volume))
    }

    /// The effective radius of the colloids from the profile, with the bins from `bulk_from`
    /// on as the bulk ([`EffectiveRadius::from_profile`]).
    ///
    /// # Errors
    /// As [`density`](Self::density) and [`EffectiveRadius::from_profile`].
    pub fn effective_radius(&self, bulk_from: f64) -> Result<EffectiveRadius, Error> {
        EffectiveRadius::from_profile::<S>(&self.density()?, self.dr, bulk_from)
    }

    fn check_sampled(&self) -> Result<(), Error> {
        if self.centres == 0 {
            return Err(Error::Observable(
                "the density profile has sampled no colloid centre",
            ));
        }
        Ok(())
    }
}

/// Every centre (each part holds them all) around the part's own solvent; the centres
/// counted by the part that counts the bodies.
impl<S: Space> SummedObservable<S> for SolventDensityProfile<S> {
    fn part_sums(&mut self, part: &Part<'_, S>) -> Result<(), Error> {
        super::check_box(
            part.periodic_box,
            &self.periodic_box,
            "the simulation's box is not the box the density profile was made for",
        )?;
        // The shear offset moves on between samples.
        self.periodic_box = *part.periodic_box;
        let bodies = part.bodies;
        let centre_count = if part.counts_bodies { bodies.len() } else { 0 };
        self.count(bodies.positions(), part.own_solvent(), centre_count);
        Ok(())
    }

    fn sums(&mut self) -> &mut [i64] {
        &mut self.sums
    }

    fn record(&mut self) -> Result<(), Error> {
        let (histogram, centres) = self.sums.split_at(self.counts.len());
        for (count, &h) in self.counts.iter_mut().zip(histogram) {
            *count += h as u64;
        }
        self.centres += centres[0] as u64;
        self.samples += 1;
        Ok(())
    }
}

/// A colloid's radius as its solvent sees it, from the solvent's density profile around its
/// centre (DPD length units).
///
/// ```
/// use dpd::observe::EffectiveRadius;
/// use dpd::space::D2;
/// // No solvent within 1, the bulk density 9 from 1 on, in bins of 0.5.
/// let radius = EffectiveRadius::from_profile::<D2>(&[0.0, 0.0, 9.0, 9.0], 0.5, 1.0)?;
/// assert_eq!(radius.bulk_density, 9.0);
/// assert!((radius.gibbs - 1.0).abs() < 1e-15);
/// assert_eq!(radius.half_density, Some(1.0)); // midway between the bin centres 0.75 and 1.25
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectiveRadius {
    /// The bulk density `n_b`: the mean over the bulk bins, weighted by their volumes.
    pub bulk_density: f64,
    /// The distance at which the density first reaches `n_b / 2`, interpolated linearly
    /// between the centres of the bins around it; `None` where the solvent reaches the centre
    /// at half the bulk density or more (a ring or a sparse cluster of sites).
    pub half_density: Option<f64>,
    /// The equimolar (Gibbs) dividing surface `R_G`: the radius of the step profile, 0 within
    /// it and `n_b` beyond, that lacks as much solvent as the measured one,
    /// `V_ball(R_G) = sum_k (1 - n_k / n_b) V_k` over the bins below the bulk. A step profile
    /// gives its own radius exactly, whatever the bins.
    pub gibbs: f64,
}

impl EffectiveRadius {
    /// The effective radius from a density profile `density` in bins of width `dr` from the
    /// centre (bin `k` covering `[k dr, (k + 1) dr)`), whose bins from `bulk_from` on (those
    /// whose inner edge is at least `bulk_from`, to `1e-9` of a bin) are the bulk.
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a `dr` or `bulk_from` that is not positive and finite, or a
    /// bulk density that is not positive; [`Error::OutOfRange`] if `bulk_from` leaves no bin
    /// below it or none from it on; [`Error::Observable`] if the profile lacks no solvent (no
    /// exclusion zone to measure).
    pub fn from_profile<S: Space>(density: &[f64], dr: f64, bulk_from: f64) -> Result<Self, Error> {
        let dr = positive("profile bin width dr", dr)?;
        let first_bulk = whole_bins(positive("bulk_from", bulk_from)? / dr).ceil();
        if !(1.0..density.len() as f64).contains(&first_bulk) {
            return Err(Error::OutOfRange {
                name: "bulk_from",
                value: bulk_from,
                range: "(0, r_max - dr]",
            });
        }
        let first_bulk = first_bulk as usize;
        let volume = |k: usize| S::shell_volume(k as f64 * dr, (k + 1) as f64 * dr);
        let (mut amount, mut bulk_volume) = (0.0, 0.0);
        for (k, &n) in density.iter().enumerate().skip(first_bulk) {
            amount += n * volume(k);
            bulk_volume += volume(k);
        }
        let bulk_density = positive("bulk density", amount / bulk_volume)?;
        let half = 0.5 * bulk_density;
        let half_density = match density.iter().position(|&n| n >= half) {
            Some(0) | None => None,
            Some(k) => {
                let (below, above) = (density[k - 1], density[k]);
                Some((k as f64 - 0.5 + (half - below) / (above - below)) * dr)
            }
        };
        let deficit: f64 = (0..first_bulk)
            .map(|k| (1.0 - density[k] / bulk_density) * volume(k))
            .sum();
        if deficit.is_nan() || deficit <= 0.0 {
            return Err(Error::Observable(
                "the solvent density profile lacks no solvent: it has no dividing surface",
            ));
        }
        let gibbs = (deficit / S::shell_volume(0.0, 1.0)).powf(1.0 / S::DIM as f64);
        Ok(Self {
            bulk_density,
            half_density,
            gibbs,
        })
    }
}
