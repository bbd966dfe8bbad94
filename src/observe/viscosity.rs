//! Shear viscosity: from the mean stress of a sheared run, and at zero shear rate from the
//! Green-Kubo integral of the stress fluctuations of an equilibrium run.
//!
//! Viscosities are in DPD units `[M L^(2-d) / T]` (`[F T / L^2]` in 3D, `[F T / L]` in 2D),
//! pressures as in [`PressureTensor`] (already divided by the volume), shear rates in `[1/T]`.
//!
//! - [`shear_viscosity`]: `eta = -<P_xy> / gamma_dot` of a run sheared at `gamma_dot`, with
//!   its block-averaged standard error; [`combine_seeds`] combines independent runs
//!   ([`SeedCombination`]).
//! - [`DissipativeViscosity`]: the instantaneous `eta_D = (1 / (d (d + 2) V)) sum_pairs
//!   zeta(r) r^2`, the friction's direct part of the viscosity, for any thermostat whose
//!   friction `zeta(r)` is linear in `e . v`.
//! - [`GreenKubo`], an [`Observer`]: the zero-shear viscosity
//!   `eta = eta_D + (V/kT) integral_0^inf <(J - D)(0) (J + D)(t)> dt` (Ernst and Brito's form;
//!   `J` the kinetic, conservative and tether stress, `D` the dissipative one), which leaves
//!   out the random stress and with it the lag-zero spike that makes the plain full-stress
//!   integral depend on the sampling interval; with block error bars and the running integral
//!   ([`GreenKuboViscosity`]).
//!
//! The derivations (the dissipative viscosity, the average over every shear component, the
//! spike, the split estimator) and the measurements that check them are in docs/physics.md,
//! section 9.
//!
//! ```
//! use dpd::observe::GreenKubo;
//! use dpd::prelude::*;
//! let b = PeriodicBox::<D2>::cubic(6.0)?;
//! let mut sim = Simulation::builder(b)
//!     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 3)?)
//!     .pair_force(SoftRepulsion::new(19.07, 1.0)?)
//!     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?)
//!     .time_step(0.01)
//!     .build()?;
//! sim.run(100)?;
//! // Sample every 2 steps, correlate up to 20 lags (t = 0.4), 10 blocks of 50 samples.
//! let mut gk = GreenKubo::new(2, 20, 50)?;
//! sim.run_observed(1000, &mut gk)?;
//! let eta = gk.viscosity()?;
//! assert_eq!((eta.samples, eta.blocks), (500, 10));
//! assert!(eta.dissipative.value > 1.0); // gamma n^2 W2 / 16 = 1.62 at g = 1
//! assert!(eta.viscosity.value > 0.0);
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::boundary::PeriodicBox;
use crate::error::{Error, finite, positive};
use crate::neighbor::CellList;
use crate::observe::{Measured, PressureTensor, TimeSeries};
use crate::rng::NoiseStream;
use crate::simulation::{Needs, Observer, View};
use crate::space::Space;
use crate::thermostat::PairThermostat;

/// The fewest samples [`shear_viscosity`] accepts: what block averaging needs
/// ([`TimeSeries::block_average`], 16 blocks at three levels).
pub const MIN_SHEAR_SAMPLES: usize = 4 * crate::observe::MIN_BLOCKS;

/// The fewest complete blocks a [`GreenKubo`] run needs for an error bar. The standard error
/// from `n` blocks is itself uncertain by about `1 / sqrt(2 (n - 1))`: 24% with 10 blocks.
pub const MIN_GREEN_KUBO_BLOCKS: usize = 10;

/// The shear viscosity `eta = -<P_xy> / gamma_dot` of a run sheared at rate `shear_rate`
/// (`u_x = gamma_dot y`; DPD units `[1/T]`, either sign), from a time series of the `xy`
/// element of the pressure tensor ([`PressureTensor::element`]`(0, 1)`, all parts; its
/// kinetic part taken with the velocities relative to the shear flow). The standard error is
/// the block-averaged standard error of the mean ([`TimeSeries::block_average`]) divided by
/// `|gamma_dot|`; the samples need not be independent, but the series must be much longer
/// than its correlation time. Leave out the transient after the shear is switched on.
///
/// ```
/// use dpd::observe::{TimeSeries, shear_viscosity};
/// use rand::SeedableRng;
/// use rand::distr::{Distribution, StandardUniform};
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
/// // A mean stress of -0.19 at gamma_dot = 0.1 is a viscosity of 1.9; independent uniform
/// // noise of width 0.1 has the standard error 0.1 / sqrt(12 * 4096) of its mean.
/// let series: TimeSeries = (0..4096)
///     .map(|_| {
///         let u: f64 = StandardUniform.sample(&mut rng);
///         -0.19 + 0.1 * (u - 0.5)
///     })
///     .collect();
/// let eta = shear_viscosity(&series, 0.1)?;
/// let exact_error = 0.1 / (12.0f64 * 4096.0).sqrt() / 0.1;
/// assert!((eta.standard_error / exact_error - 1.0).abs() < 0.3);
/// assert!((eta.value - 1.9).abs() < 4.0 * exact_error);
/// assert!(shear_viscosity(&series, 0.0).is_err());
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::OutOfRange`] for a zero or non-finite shear rate; [`Error::TooFewSamples`] with
/// fewer than [`MIN_SHEAR_SAMPLES`] samples; the errors of
/// [`TimeSeries::block_average`] (a non-finite sample, a series too short for its correlation
/// time).
pub fn shear_viscosity(pressure_xy: &TimeSeries, shear_rate: f64) -> Result<Measured, Error> {
    if !(shear_rate.is_finite() && shear_rate != 0.0) {
        return Err(Error::OutOfRange {
            name: "shear rate",
            value: shear_rate,
            range: "finite and not zero",
        });
    }
    if pressure_xy.len() < MIN_SHEAR_SAMPLES {
        return Err(Error::TooFewSamples {
            what: "samples of P_xy for block averaging",
            got: pressure_xy.len(),
            needed: MIN_SHEAR_SAMPLES,
        });
    }
    let blocks = pressure_xy.block_average()?;
    Measured::new(
        -blocks.mean / shear_rate,
        blocks.standard_error / shear_rate.abs(),
    )
}

/// Independent estimates of one quantity (runs with different seeds), combined
/// ([`combine_seeds`]).
///
/// Two combinations are given, and a test of whether the estimates agree with their errors:
///
/// - [`weighted`](Self::weighted): the inverse-variance weighted mean
///   `sum (x_i / s_i^2) / sum (1 / s_i^2)` with its propagated error `(sum 1 / s_i^2)^(-1/2)`,
///   right when the `s_i` are the true errors;
/// - [`mean`](Self::mean): the plain mean with the error from the spread,
///   `s / sqrt(k)` (`s` the sample standard deviation of the `k` estimates), which does not
///   trust the `s_i` at all but is itself uncertain by `1 / sqrt(2 (k - 1))`;
/// - [`chi_square`](Self::chi_square) `= sum ((x_i - weighted) / s_i)^2` with
///   `k - 1` [`degrees_of_freedom`](Self::degrees_of_freedom): about `k - 1` when the errors
///   are right, much larger when they are underestimated.
///
/// [`combined`](Self::combined) is the recommended result: the weighted value with the
/// larger of the propagated error and the propagated error scaled by the Birge ratio
/// `sqrt(chi^2 / (k - 1))` (the Particle Data Group's rule). Errors from block averaging are
/// uncertain by 10-20% themselves, so weights can favour a run whose error was
/// underestimated; the scaling keeps the combined error honest when the runs disagree more
/// than their errors say, and leaves it alone when they agree. For runs of equal length the
/// weights are nearly equal and `weighted` and `mean` agree.
///
/// ```
/// use dpd::observe::combine_seeds;
/// use dpd::observe::Measured;
/// let runs = [Measured::new(1.9, 0.02)?, Measured::new(1.91, 0.02)?, Measured::new(1.89, 0.02)?];
/// let c = combine_seeds(&runs)?;
/// assert!((c.weighted.value - 1.9).abs() < 1e-12);
/// assert!((c.weighted.standard_error - 0.02 / 3f64.sqrt()).abs() < 1e-12);
/// assert!((c.chi_square - 0.5).abs() < 1e-9); // 0 + 1/4 + 1/4, below its 2 degrees of freedom
/// assert_eq!(c.combined, c.weighted); // consistent: the propagated error stands
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedCombination {
    /// The inverse-variance weighted mean and its propagated error.
    pub weighted: Measured,
    /// The plain mean and the standard error from the spread of the estimates.
    pub mean: Measured,
    /// `sum ((x_i - weighted) / s_i)^2`.
    pub chi_square: f64,
    /// `k - 1` for `k` estimates.
    pub degrees_of_freedom: usize,
    /// The weighted value with its error scaled up by the Birge ratio when that exceeds 1.
    pub combined: Measured,
}

impl SeedCombination {
    /// The Birge ratio `sqrt(chi^2 / (k - 1))`: about 1 when the estimates agree within
    /// their errors.
    ///
    /// ```
    /// use dpd::observe::combine_seeds;
    /// use dpd::observe::Measured;
    /// // Two runs 10 standard errors apart: their errors are too small by a factor ~7.
    /// let c = combine_seeds(&[Measured::new(1.0, 0.01)?, Measured::new(1.1, 0.01)?])?;
    /// assert!((c.birge_ratio() - 50f64.sqrt()).abs() < 1e-9);
    /// assert!((c.combined.standard_error - c.weighted.standard_error * c.birge_ratio()).abs() < 1e-12);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn birge_ratio(&self) -> f64 {
        (self.chi_square / self.degrees_of_freedom as f64).sqrt()
    }
}

/// Combines independent estimates `x_i +- s_i` of one quantity (the viscosities of runs with
/// different seeds): see [`SeedCombination`] for what is returned and why.
///
/// ```
/// use dpd::observe::combine_seeds;
/// use dpd::observe::Measured;
/// let c = combine_seeds(&[Measured::new(2.0, 0.1)?, Measured::new(2.2, 0.2)?])?;
/// // weights 100 and 25: (200 + 55) / 125
/// assert!((c.weighted.value - 2.04).abs() < 1e-12);
/// assert!((c.mean.value - 2.1).abs() < 1e-12);
/// assert!((c.mean.standard_error - 0.1).abs() < 1e-12); // s = 0.1414, / sqrt(2)
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::TooFewSamples`] with fewer than two estimates; [`Error::NotPositive`] for an
/// estimate with a zero standard error (it cannot be weighted); [`Error::NotFinite`] or
/// [`Error::OutOfRange`] for an estimate that [`Measured::new`] would refuse.
pub fn combine_seeds(estimates: &[Measured]) -> Result<SeedCombination, Error> {
    if estimates.len() < 2 {
        return Err(Error::TooFewSamples {
            what: "independent estimates to combine",
            got: estimates.len(),
            needed: 2,
        });
    }
    for e in estimates {
        Measured::new(e.value, e.standard_error)?;
        positive("standard error of an estimate to combine", e.standard_error)?;
    }
    let k = estimates.len() as f64;
    let weight_sum: f64 = estimates.iter().map(|e| e.standard_error.powi(-2)).sum();
    let weighted_value = estimates
        .iter()
        .map(|e| e.value * e.standard_error.powi(-2))
        .sum::<f64>()
        / weight_sum;
    let propagated = weight_sum.sqrt().recip();
    let chi_square: f64 = estimates
        .iter()
        .map(|e| ((e.value - weighted_value) / e.standard_error).powi(2))
        .sum();
    let mean = estimates.iter().map(|e| e.value).sum::<f64>() / k;
    let spread = (estimates
        .iter()
        .map(|e| (e.value - mean).powi(2))
        .sum::<f64>()
        / (k - 1.0)
        / k)
        .sqrt();
    let degrees_of_freedom = estimates.len() - 1;
    let birge = (chi_square / degrees_of_freedom as f64).sqrt();
    Ok(SeedCombination {
        weighted: Measured::new(weighted_value, propagated)?,
        mean: Measured::new(mean, spread)?,
        chi_square,
        degrees_of_freedom,
        combined: Measured::new(weighted_value, propagated * birge.max(1.0))?,
    })
}

/// The instantaneous dissipative viscosity of a configuration,
/// `(1 / (d (d + 2) V)) sum_pairs zeta(r) r^2` with `zeta(r) = -pair_force(r, 1, _).dissipative`
/// of a [`PairThermostat`] (`gamma w_D(r)` for DPD): its average is `eta_D`, the friction's
/// direct contribution to the shear viscosity (derived in docs/physics.md, section 9). Keeps
/// a [`CellList`], so sampling allocates nothing once it has grown.
///
/// ```
/// use dpd::observe::DissipativeViscosity;
/// use dpd::prelude::*;
/// use glam::DVec2;
/// let b = PeriodicBox::<D2>::cubic(4.0)?;
/// let t = DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?;
/// // One pair 0.75 apart: zeta = 4.5 (1 - 0.75)^(1/2) = 2.25; / (d (d + 2) V) = / (8 * 16).
/// let positions = [DVec2::new(1.0, 1.0), DVec2::new(1.75, 1.0)];
/// let mut eta_d = DissipativeViscosity::new();
/// let sample = eta_d.sample_positions(&b, &positions, &[0, 0], &t)?;
/// assert!((sample - 2.25 * 0.75 * 0.75 / (8.0 * 16.0)).abs() < 1e-15);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct DissipativeViscosity<S: Space> {
    /// The cells and the box and cutoff they were made for.
    cells: Option<(PeriodicBox<S>, CellList<S>)>,
}

impl<S: Space> Default for DissipativeViscosity<S> {
    fn default() -> Self {
        Self { cells: None }
    }
}

impl<S: Space> DissipativeViscosity<S> {
    /// A sampler; its cell list is made on the first sample.
    pub fn new() -> Self {
        Self::default()
    }

    /// The instantaneous `eta_D` of the simulation's configuration with its thermostat.
    /// Pairs inside one rigid body are left out when the simulation leaves out their forces
    /// ([`Bodies::interact_within`](crate::body::Bodies::interact_within)).
    ///
    /// # Errors
    /// As [`sample_positions`](Self::sample_positions).
    pub fn sample(&mut self, sim: &dyn View<S>) -> Result<f64, Error> {
        let bodies = sim.bodies();
        let ids = sim.particles().ids();
        let exclude_within = !bodies.is_empty() && !bodies.interact_within();
        self.sum(
            sim.periodic_box(),
            sim.particles().positions(),
            sim.particles().species(),
            sim.thermostat(),
            |i, j| {
                exclude_within && {
                    let body = bodies.body_of(ids[i]);
                    body.is_some() && body == bodies.body_of(ids[j])
                }
            },
        )
    }

    /// The instantaneous `eta_D` of `positions` (inside the box, in DPD length units) of
    /// particles of `species` with the friction of `thermostat`, over all pairs closer than
    /// its cutoff.
    ///
    /// # Errors
    /// [`Error::Observable`] for a thermostat without a cutoff (no friction, e.g.
    /// [`NoThermostat`](crate::thermostat::NoThermostat)), with fewer than two positions or
    /// without one species per position; [`Error::UnknownSpecies`] for a species the
    /// thermostat does not know;
    /// [`Error::BoxTooSmall`] if the box is shorter than twice the cutoff;
    /// [`Error::PositionOutsideBox`] for a position outside `[0, L)` or not finite.
    pub fn sample_positions<T: PairThermostat>(
        &mut self,
        periodic_box: &PeriodicBox<S>,
        positions: &[S::Vector],
        species: &[u32],
        thermostat: &T,
    ) -> Result<f64, Error> {
        if species.len() != positions.len() {
            return Err(Error::Observable(
                "the dissipative viscosity needs one species per position",
            ));
        }
        let count = species.iter().max().map_or(1, |&s| s as usize + 1);
        thermostat.check_species(count)?;
        if let Some(index) = positions.iter().position(|&p| !periodic_box.contains(p)) {
            return Err(Error::PositionOutsideBox {
                index,
                position: format!("{:?}", positions[index]),
            });
        }
        self.sum(periodic_box, positions, species, thermostat, |_, _| false)
    }

    fn sum<T: PairThermostat + ?Sized>(
        &mut self,
        periodic_box: &PeriodicBox<S>,
        positions: &[S::Vector],
        species: &[u32],
        thermostat: &T,
        excluded: impl Fn(usize, usize) -> bool,
    ) -> Result<f64, Error> {
        let cutoff = thermostat.cutoff();
        if !(cutoff > 0.0 && cutoff.is_finite()) {
            return Err(Error::Observable(
                "the dissipative viscosity needs a thermostat with friction (a positive cutoff)",
            ));
        }
        if positions.len() < 2 {
            return Err(Error::Observable(
                "the dissipative viscosity needs at least two particles",
            ));
        }
        let stale = self
            .cells
            .as_ref()
            .is_none_or(|(b, cells)| b.edges() != periodic_box.edges() || cells.cutoff() != cutoff);
        if stale {
            self.cells = Some((*periodic_box, CellList::new(periodic_box, cutoff)?));
        }
        let (b, cells) = self.cells.as_mut().expect("made above");
        // The shear offset may have moved since.
        *b = *periodic_box;
        cells.bin(b, positions);
        // The friction does not depend on the noise; any pair's noise will do (it is drawn
        // lazily, and only the dissipative part is read).
        let noise = NoiseStream::new(0).at_step(0, 1.0).pair(0, 1);
        let mut sum = 0.0;
        cells.for_each_pair(b, positions, |i, j, _, r2| {
            if r2 > 0.0 && !excluded(i, j) {
                let pair = (species[i], species[j]);
                let zeta = -thermostat
                    .pair_force(pair, r2.sqrt(), 1.0, noise)
                    .dissipative;
                sum += zeta * r2;
            }
        });
        let d = S::DIM as f64;
        Ok(sum / (d * (d + 2.0) * b.volume()))
    }
}

/// The independent components of the traceless symmetric part `P°` of a tensor, weighted so
/// that their dot product is the double contraction `P° : Q°`: the `d` diagonal elements,
/// then `sqrt(2)` times each element above the diagonal (in 2D the third to fifth entries
/// stay zero).
type Components = [f64; 6];

fn traceless_components<S: Space>(t: S::Tensor) -> Components {
    let d = S::DIM;
    let mean_diagonal = (0..d).map(|k| S::tensor_element(t, k, k)).sum::<f64>() / d as f64;
    let mut c = [0.0; 6];
    for (k, c) in c.iter_mut().enumerate().take(d) {
        *c = S::tensor_element(t, k, k) - mean_diagonal;
    }
    let mut next = d;
    for a in 0..d {
        for b in a + 1..d {
            let symmetric = 0.5 * (S::tensor_element(t, a, b) + S::tensor_element(t, b, a));
            c[next] = std::f64::consts::SQRT_2 * symmetric;
            next += 1;
        }
    }
    c
}

fn contract(a: &Components, b: &Components) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The correlation sums of one stretch of samples, per lag: `<J(0):J(t)>`, `<J(0):D(t)>`,
/// `<D(0):J(t)>`, `<D(0):D(t)>` (the origin first), the number of pairs at each lag, and the
/// sum of the `eta_D` samples.
#[derive(Debug, Clone, PartialEq)]
struct Sums {
    jj: Vec<f64>,
    jd: Vec<f64>,
    dj: Vec<f64>,
    dd: Vec<f64>,
    pairs: Vec<u64>,
    dissipative: f64,
    samples: u64,
}

impl Sums {
    fn new(lags: usize) -> Self {
        Self {
            jj: vec![0.0; lags],
            jd: vec![0.0; lags],
            dj: vec![0.0; lags],
            dd: vec![0.0; lags],
            pairs: vec![0; lags],
            dissipative: 0.0,
            samples: 0,
        }
    }

    fn clear(&mut self) {
        for v in [&mut self.jj, &mut self.jd, &mut self.dj, &mut self.dd] {
            v.fill(0.0);
        }
        self.pairs.fill(0);
        self.dissipative = 0.0;
        self.samples = 0;
    }

    fn add(&mut self, other: &Sums) {
        for (a, b) in [
            (&mut self.jj, &other.jj),
            (&mut self.jd, &other.jd),
            (&mut self.dj, &other.dj),
            (&mut self.dd, &other.dd),
        ] {
            a.iter_mut().zip(b).for_each(|(a, b)| *a += b);
        }
        self.pairs
            .iter_mut()
            .zip(&other.pairs)
            .for_each(|(a, b)| *a += b);
        self.dissipative += other.dissipative;
        self.samples += other.samples;
    }

    /// The mean correlations at lag `k`, divided by `(d - 1)(d + 2)` so that they are those
    /// of one shear component: `(<JJ>, <J(0)D(t)> - <D(0)J(t)>, <DD>)`; `None` without pairs.
    fn at(&self, k: usize, norm: f64) -> Option<(f64, f64, f64)> {
        let n = self.pairs[k];
        (n > 0).then(|| {
            let s = norm / n as f64;
            (
                self.jj[k] * s,
                (self.jd[k] - self.dj[k]) * s,
                self.dd[k] * s,
            )
        })
    }

    /// The trapezoid integrals `integral_0^(k h) dt`, in units of `h`, of the whole integrand
    /// `<(J - D)(0):(J + D)(t)>` and of its `<JJ>` part, at every lag `k` (written into
    /// `whole` and `non_dissipative`); `false` if some lag has no pairs.
    fn integrals(&self, norm: f64, whole: &mut [f64], non_dissipative: &mut [f64]) -> bool {
        let mut previous: Option<(f64, f64)> = None;
        let (mut w, mut j) = (0.0, 0.0);
        for k in 0..self.pairs.len() {
            let Some((jj, cross, dd)) = self.at(k, norm) else {
                return false;
            };
            let current = (jj + cross - dd, jj);
            if let Some(p) = previous {
                w += 0.5 * (p.0 + current.0);
                j += 0.5 * (p.1 + current.1);
            }
            whole[k] = w;
            non_dissipative[k] = j;
            previous = Some(current);
        }
        true
    }
}

/// The estimate of one complete block of a [`GreenKubo`] run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GreenKuboBlock {
    /// The mean of the block's `eta_D` samples.
    pub dissipative: f64,
    /// `(V/kT) integral_0^(max_lag h) <(J - D)(0) (J + D)(t)> dt` of the block.
    pub correlated: f64,
    /// `(V/kT) integral_0^(max_lag h) <J(0) J(t)> dt` of the block.
    pub non_dissipative: f64,
}

impl GreenKuboBlock {
    /// The block's viscosity, `dissipative + correlated`.
    pub fn viscosity(&self) -> f64 {
        self.dissipative + self.correlated
    }
}

/// The Green-Kubo viscosity of a run ([`GreenKubo::viscosity`]): the value from all the
/// samples, the standard errors from the spread of the complete blocks
/// (`s / sqrt(blocks)`), integrated up to `lag_time`.
///
/// ```
/// # use dpd::observe::GreenKubo;
/// # use dpd::prelude::*;
/// # let b = PeriodicBox::<D2>::cubic(5.0)?;
/// # let mut sim = Simulation::builder(b)
/// #     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 3)?)
/// #     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?)
/// #     .time_step(0.01)
/// #     .build()?;
/// let mut gk = GreenKubo::new(1, 10, 20)?;
/// sim.run_observed(200, &mut gk)?;
/// let eta = gk.viscosity()?;
/// let parts = eta.dissipative.value + eta.correlated.value;
/// assert!((eta.viscosity.value - parts).abs() < 1e-12);
/// assert_eq!(eta.lag_time, 10.0 * 0.01);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GreenKuboViscosity {
    /// The viscosity, `eta_D + correlated`.
    pub viscosity: Measured,
    /// `eta_D`, the mean of the instantaneous dissipative viscosity.
    pub dissipative: Measured,
    /// `(V/kT) integral_0^lag_time <(J - D)(0) (J + D)(t)> dt`.
    pub correlated: Measured,
    /// Its part `(V/kT) integral_0^lag_time <J(0) J(t)> dt`: `eta_D` plus this is the
    /// shortcut that leaves out the dissipative stress's correlations (a diagnostic; biased).
    pub non_dissipative: Measured,
    /// The upper limit of the integral, `max_lag * interval * dt` (DPD time units).
    pub lag_time: f64,
    /// The number of complete blocks the errors come from.
    pub blocks: usize,
    /// The number of samples taken.
    pub samples: u64,
}

/// One point of the running integral ([`GreenKubo::running_integral`]):
/// `eta_D + (V/kT) integral_0^time <(J - D)(0) (J + D)(t)> dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunningViscosity {
    /// The upper limit of the integral (DPD time units).
    pub time: f64,
    /// The viscosity integrated up to `time`, with its standard error from the blocks.
    pub viscosity: Measured,
}

/// The correlation functions at one lag ([`GreenKubo::correlations`]), per shear component
/// (divided by `(d - 1)(d + 2)`), in squared pressure units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StressCorrelation {
    /// The lag (DPD time units).
    pub time: f64,
    /// `<J(0) J(t)>`.
    pub non_dissipative: f64,
    /// `<J(0) D(t)> - <D(0) J(t)>` (twice `<J(0) D(t)>` by time-reversal symmetry).
    pub cross: f64,
    /// `<D(0) D(t)>`.
    pub dissipative: f64,
}

impl StressCorrelation {
    /// The Green-Kubo integrand `<(J - D)(0) (J + D)(t)> = non_dissipative + cross - dissipative`.
    pub fn total(&self) -> f64 {
        self.non_dissipative + self.cross - self.dissipative
    }
}

/// The normalisation of the integrals, fixed by the first sample.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Scale {
    volume: f64,
    temperature: f64,
    /// The time between samples, `interval * dt`.
    spacing: f64,
}

impl Scale {
    /// `V h / kT`: turns an integral in units of `h` of a correlation into a viscosity.
    fn factor(&self) -> f64 {
        self.volume * self.spacing / self.temperature
    }
}

/// The Green-Kubo zero-shear viscosity of an equilibrium run, as an [`Observer`]:
/// `eta = eta_D + (V/kT) integral_0^inf <(J - D)(0) (J + D)(t)> dt` with `J` the kinetic,
/// conservative and tether stress and `D` the dissipative stress (docs/physics.md, section 9,
/// derives it and explains why the random stress is left out).
///
/// Every `interval` steps (the steps that are multiples of `interval`; it needs no
/// [`every`](crate::simulation::every) around it) it takes the traceless symmetric parts of `J` and `D` from the step's
/// [`PressureTensor`] and the instantaneous `eta_D` ([`DissipativeViscosity`]), and adds the
/// products with the last `max_lag + 1` samples (a ring buffer) to the correlation sums at
/// lags `0..=max_lag`: `O(max_lag)` work and no allocation per sample. Every
/// `block_samples` samples a block is closed: its correlations are integrated by the
/// trapezoid rule and kept as a [`GreenKuboBlock`]. Blocks should be much longer than
/// `max_lag` (ten times or more) so that their estimates are nearly independent; correlations
/// whose later sample falls in a block count for that block.
///
/// `V` is the box's volume, `kT` the thermostat's temperature (or the one given by
/// [`with_temperature`](Self::with_temperature)). If the sampled steps stop being
/// `interval` apart (a plain `run` between two `run_observed`), the ring buffer starts
/// afresh: no correlation spans the gap.
///
/// ```
/// use dpd::observe::GreenKubo;
/// use dpd::prelude::*;
/// let b = PeriodicBox::<D2>::cubic(5.0)?;
/// let mut sim = Simulation::builder(b)
///     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1)?)
///     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?)
///     .time_step(0.01)
///     .build()?;
/// let mut gk = GreenKubo::new(1, 10, 20)?;
/// sim.run_observed(300, &mut gk)?;
/// let running = gk.running_integral()?;
/// assert_eq!(running.len(), 11); // lags 0..=10
/// assert_eq!(running[0].viscosity.value, gk.viscosity()?.dissipative.value); // eta_D alone
/// assert_eq!(gk.blocks().len(), 15);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct GreenKubo<S: Space> {
    interval: u64,
    max_lag: usize,
    block_samples: usize,
    temperature: Option<f64>,
    /// The last `max_lag + 1` samples of `(J°, D°)`; `newest` is the slot of the latest,
    /// `filled` how many are valid.
    ring: Vec<(Components, Components)>,
    newest: usize,
    filled: usize,
    last_step: Option<u64>,
    scale: Option<Scale>,
    /// The sums of the block being filled, and of all complete blocks.
    block: Sums,
    complete: Sums,
    blocks: Vec<GreenKuboBlock>,
    /// Per lag, the sum and the sum of squares of the blocks' running viscosity.
    running_sum: Vec<f64>,
    running_sum_squares: Vec<f64>,
    /// Scratch for a block's running integrals.
    scratch: (Vec<f64>, Vec<f64>),
    dissipative: DissipativeViscosity<S>,
}

impl<S: Space> GreenKubo<S> {
    /// An estimator sampling every `interval` steps, correlating lags `0..=max_lag` samples
    /// (up to the time `max_lag * interval * dt`, which should reach the plateau of the
    /// running integral) and closing a block every `block_samples` samples.
    ///
    /// ```
    /// use dpd::observe::GreenKubo;
    /// use dpd::space::D3;
    /// assert!(GreenKubo::<D3>::new(5, 100, 2000).is_ok());
    /// assert!(GreenKubo::<D3>::new(0, 100, 2000).is_err());
    /// assert!(GreenKubo::<D3>::new(5, 100, 50).is_err()); // a block shorter than the lags
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a zero `interval` or `max_lag`; [`Error::OutOfRange`] for
    /// `block_samples <= max_lag`.
    pub fn new(interval: u64, max_lag: usize, block_samples: usize) -> Result<Self, Error> {
        if interval == 0 {
            return Err(Error::NotPositive {
                name: "Green-Kubo sampling interval (steps)",
                value: 0.0,
            });
        }
        if max_lag == 0 {
            return Err(Error::NotPositive {
                name: "Green-Kubo maximum lag (samples)",
                value: 0.0,
            });
        }
        if block_samples <= max_lag {
            return Err(Error::OutOfRange {
                name: "Green-Kubo block length (samples)",
                value: block_samples as f64,
                range: "more than the maximum lag (ten times or more is advised)",
            });
        }
        let lags = max_lag + 1;
        Ok(Self {
            interval,
            max_lag,
            block_samples,
            temperature: None,
            ring: vec![([0.0; 6], [0.0; 6]); lags],
            newest: 0,
            filled: 0,
            last_step: None,
            scale: None,
            block: Sums::new(lags),
            complete: Sums::new(lags),
            blocks: Vec::new(),
            running_sum: vec![0.0; lags],
            running_sum_squares: vec![0.0; lags],
            scratch: (vec![0.0; lags], vec![0.0; lags]),
            dissipative: DissipativeViscosity::new(),
        })
    }

    /// The same estimator normalised with the temperature `kt` (DPD energy units) instead of
    /// the thermostat's, e.g. for a thermostat that reports none.
    ///
    /// ```
    /// use dpd::observe::GreenKubo;
    /// use dpd::space::D2;
    /// let gk = GreenKubo::<D2>::new(1, 10, 100)?.with_temperature(0.5)?;
    /// assert!(GreenKubo::<D2>::new(1, 10, 100)?.with_temperature(-1.0).is_err());
    /// # let _ = gk;
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NotPositive`] unless `kt` is positive and finite.
    pub fn with_temperature(mut self, kt: f64) -> Result<Self, Error> {
        self.temperature = Some(positive("Green-Kubo temperature kT", kt)?);
        Ok(self)
    }

    /// The sampling interval in steps.
    pub fn interval(&self) -> u64 {
        self.interval
    }

    /// The longest lag, in samples.
    pub fn max_lag(&self) -> usize {
        self.max_lag
    }

    /// The number of samples taken.
    pub fn samples(&self) -> u64 {
        self.complete.samples + self.block.samples
    }

    /// The complete blocks so far, in order.
    pub fn blocks(&self) -> &[GreenKuboBlock] {
        &self.blocks
    }

    /// Takes the sample of the simulation's current step, whose pressure tensor is
    /// `pressure` (what [`Observer::observe`] does; for a loop over
    /// [`Simulation::step_with_pressure`](crate::Simulation::step_with_pressure) instead of observers).
    ///
    /// # Errors
    /// [`Error::Observable`] when the box volume, the time step or the temperature differ
    /// from those of the first sample, or no temperature is known (a thermostat that reports
    /// none and no [`with_temperature`](Self::with_temperature)); the errors of
    /// [`DissipativeViscosity::sample`].
    pub fn sample(&mut self, sim: &dyn View<S>, pressure: &PressureTensor<S>) -> Result<(), Error> {
        let temperature = self
            .temperature
            .or_else(|| sim.thermostat().temperature())
            .ok_or(Error::Observable(
                "Green-Kubo needs kT: the thermostat reports none (use with_temperature)",
            ))?;
        let scale = Scale {
            volume: sim.periodic_box().volume(),
            temperature,
            spacing: self.interval as f64 * sim.time_step(),
        };
        match self.scale {
            None => self.scale = Some(scale),
            Some(s) if s == scale => {}
            Some(_) => {
                return Err(Error::Observable(
                    "Green-Kubo: the volume, time step or temperature changed during the run",
                ));
            }
        }
        let step = sim.current_step();
        if self.last_step.and_then(|s| s.checked_add(self.interval)) != Some(step) {
            self.filled = 0;
        }
        self.last_step = Some(step);
        let eta_d = self.dissipative.sample(sim)?;
        let non_dissipative =
            pressure.kinetic + pressure.conservative + pressure.springs + pressure.links;
        self.push(
            traceless_components::<S>(non_dissipative),
            traceless_components::<S>(pressure.dissipative),
            eta_d,
        );
        Ok(())
    }

    /// Adds one sample: the correlations with the samples in the ring, then the sample to the
    /// ring; closes the block when it is full. The scale is set.
    fn push(&mut self, j: Components, d: Components, eta_d: f64) {
        let lags = self.ring.len();
        self.newest = (self.newest + 1) % lags;
        self.ring[self.newest] = (j, d);
        self.filled = (self.filled + 1).min(lags);
        for k in 0..self.filled {
            let (j0, d0) = &self.ring[(self.newest + lags - k) % lags];
            let b = &mut self.block;
            b.jj[k] += contract(j0, &j);
            b.jd[k] += contract(j0, &d);
            b.dj[k] += contract(d0, &j);
            b.dd[k] += contract(d0, &d);
            b.pairs[k] += 1;
        }
        self.block.dissipative += eta_d;
        self.block.samples += 1;
        if self.block.samples as usize == self.block_samples {
            self.close_block();
        }
    }

    fn norm() -> f64 {
        let d = S::DIM as f64;
        1.0 / ((d - 1.0) * (d + 2.0))
    }

    fn close_block(&mut self) {
        let factor = self.scale.expect("set by the first sample").factor();
        let (whole, non_dissipative) = (&mut self.scratch.0, &mut self.scratch.1);
        // A block always has pairs at every lag: it is longer than max_lag.
        if self.block.integrals(Self::norm(), whole, non_dissipative) {
            let eta_d = self.block.dissipative / self.block.samples as f64;
            for (k, w) in whole.iter().enumerate() {
                let v = eta_d + factor * w;
                self.running_sum[k] += v;
                self.running_sum_squares[k] += v * v;
            }
            self.blocks.push(GreenKuboBlock {
                dissipative: eta_d,
                correlated: factor * whole[self.max_lag],
                non_dissipative: factor * non_dissipative[self.max_lag],
            });
        }
        self.complete.add(&self.block);
        self.block.clear();
    }

    /// The sums of every sample so far, complete blocks and the one being filled.
    fn all(&self) -> Sums {
        let mut all = self.complete.clone();
        all.add(&self.block);
        all
    }

    fn check_blocks(&self) -> Result<Scale, Error> {
        if self.blocks.len() < MIN_GREEN_KUBO_BLOCKS {
            return Err(Error::TooFewSamples {
                what: "complete Green-Kubo blocks",
                got: self.blocks.len(),
                needed: MIN_GREEN_KUBO_BLOCKS,
            });
        }
        Ok(self.scale.expect("blocks have samples"))
    }

    /// The viscosity integrated up to `max_lag`, its parts, and their standard errors from
    /// the spread of the blocks.
    ///
    /// # Errors
    /// [`Error::TooFewSamples`] with fewer than [`MIN_GREEN_KUBO_BLOCKS`] complete blocks;
    /// [`Error::NotFinite`] if a sample was not finite.
    pub fn viscosity(&self) -> Result<GreenKuboViscosity, Error> {
        let scale = self.check_blocks()?;
        let all = self.all();
        let lags = self.max_lag + 1;
        let (mut whole, mut non_dissipative) = (vec![0.0; lags], vec![0.0; lags]);
        all.integrals(Self::norm(), &mut whole, &mut non_dissipative);
        let factor = scale.factor();
        let eta_d = all.dissipative / all.samples as f64;
        let correlated = factor * whole[self.max_lag];
        let error = |f: fn(&GreenKuboBlock) -> f64| spread_error(self.blocks.iter().map(f));
        let measured = |name, value: f64, se: f64| {
            Measured::new(finite(name, value)?, finite("standard error", se)?)
        };
        Ok(GreenKuboViscosity {
            viscosity: measured(
                "Green-Kubo viscosity",
                eta_d + correlated,
                error(|b| b.viscosity()),
            )?,
            dissipative: measured("dissipative viscosity", eta_d, error(|b| b.dissipative))?,
            correlated: measured("Green-Kubo integral", correlated, error(|b| b.correlated))?,
            non_dissipative: measured(
                "Green-Kubo integral of <JJ>",
                factor * non_dissipative[self.max_lag],
                error(|b| b.non_dissipative),
            )?,
            lag_time: self.max_lag as f64 * scale.spacing,
            blocks: self.blocks.len(),
            samples: all.samples,
        })
    }

    /// The running integral `eta_D + (V/kT) integral_0^t <(J - D)(0) (J + D)(t')> dt'` at
    /// `t = k * interval * dt` for every lag `k = 0..=max_lag`, each with its standard error
    /// from the blocks: it should rise to a plateau well before `max_lag`, where it is the
    /// viscosity (its error grows like `sqrt(t)` along the plateau, so integrating further
    /// only adds noise).
    ///
    /// # Errors
    /// As [`viscosity`](Self::viscosity).
    pub fn running_integral(&self) -> Result<Vec<RunningViscosity>, Error> {
        let scale = self.check_blocks()?;
        let all = self.all();
        let lags = self.max_lag + 1;
        let (mut whole, mut non_dissipative) = (vec![0.0; lags], vec![0.0; lags]);
        all.integrals(Self::norm(), &mut whole, &mut non_dissipative);
        let eta_d = all.dissipative / all.samples as f64;
        let n = self.blocks.len() as f64;
        (0..lags)
            .map(|k| {
                let mean = self.running_sum[k] / n;
                let variance =
                    ((self.running_sum_squares[k] - n * mean * mean) / (n - 1.0)).max(0.0);
                Ok(RunningViscosity {
                    time: k as f64 * scale.spacing,
                    viscosity: Measured::new(
                        finite(
                            "Green-Kubo running integral",
                            eta_d + scale.factor() * whole[k],
                        )?,
                        (variance / n).sqrt(),
                    )?,
                })
            })
            .collect()
    }

    /// The mean correlation functions of all the samples at every lag `0..=max_lag` (lags
    /// with no pair of samples yet are left out).
    ///
    /// ```
    /// # use dpd::observe::GreenKubo;
    /// # use dpd::prelude::*;
    /// # let b = PeriodicBox::<D2>::cubic(5.0)?;
    /// # let mut sim = Simulation::builder(b)
    /// #     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 3)?)
    /// #     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?)
    /// #     .time_step(0.01)
    /// #     .build()?;
    /// let mut gk = GreenKubo::new(1, 10, 20)?;
    /// sim.run_observed(100, &mut gk)?;
    /// let c = gk.correlations();
    /// assert_eq!(c.len(), 11);
    /// assert!(c[0].non_dissipative > 0.0 && c[0].dissipative > 0.0); // variances
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn correlations(&self) -> Vec<StressCorrelation> {
        let all = self.all();
        let spacing = self.scale.map_or(0.0, |s| s.spacing);
        (0..=self.max_lag)
            .filter_map(|k| {
                all.at(k, Self::norm())
                    .map(|(jj, cross, dd)| StressCorrelation {
                        time: k as f64 * spacing,
                        non_dissipative: jj,
                        cross,
                        dissipative: dd,
                    })
            })
            .collect()
    }
}

/// `s / sqrt(n)` of `n >= 2` values.
fn spread_error(values: impl ExactSizeIterator<Item = f64> + Clone) -> f64 {
    let n = values.len() as f64;
    let mean = values.clone().sum::<f64>() / n;
    let variance = values.map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    (variance / n).sqrt()
}

impl<S: Space> Observer<S> for GreenKubo<S> {
    fn needs(&self, step: u64) -> Needs {
        if step.is_multiple_of(self.interval) {
            Needs::Pressure
        } else {
            Needs::Nothing
        }
    }

    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        let pressure = pressure.ok_or(Error::Observable(
            "Green-Kubo was called without the pressure tensor it asked for",
        ))?;
        self.sample(sim, pressure)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{D2, D3};
    use glam::{DMat2, DMat3};
    use rand::SeedableRng;
    use rand::distr::Distribution;
    use rand_distr::StandardNormal;
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// The double contraction of the traceless symmetric parts, computed directly.
    fn contraction_by_hand<S: Space>(a: S::Tensor, b: S::Tensor) -> f64 {
        let d = S::DIM;
        let part = |t: S::Tensor, i: usize, j: usize| {
            let trace = (0..d).map(|k| S::tensor_element(t, k, k)).sum::<f64>() / d as f64;
            0.5 * (S::tensor_element(t, i, j) + S::tensor_element(t, j, i))
                - if i == j { trace } else { 0.0 }
        };
        (0..d)
            .flat_map(|i| (0..d).map(move |j| (i, j)))
            .map(|(i, j)| part(a, i, j) * part(b, i, j))
            .sum()
    }

    #[test]
    fn the_components_contract_to_the_traceless_double_contraction() {
        let a = DMat3::from_cols_array(&[1.0, 2.0, -0.5, 0.3, 4.0, 1.5, -2.0, 0.7, 0.2]);
        let b = DMat3::from_cols_array(&[-1.0, 0.4, 2.5, 1.3, 0.0, -1.5, 0.6, 2.7, 3.2]);
        let got = contract(
            &traceless_components::<D3>(a),
            &traceless_components::<D3>(b),
        );
        assert!((got - contraction_by_hand::<D3>(a, b)).abs() < 1e-12);
        let a = DMat2::from_cols_array(&[1.0, 2.0, -0.5, 0.3]);
        let b = DMat2::from_cols_array(&[-1.0, 0.4, 2.5, 1.3]);
        let got = contract(
            &traceless_components::<D2>(a),
            &traceless_components::<D2>(b),
        );
        assert!((got - contraction_by_hand::<D2>(a, b)).abs() < 1e-12);
        // In 2D it is 2 (P_xy Q_xy + (P_xx - P_yy)(Q_xx - Q_yy) / 4) for symmetric tensors:
        // the two independent shear components, each twice.
        let (p, q) = (
            DMat2::from_cols_array(&[3.0, 0.5, 0.5, 1.0]),
            DMat2::from_cols_array(&[-1.0, 2.0, 2.0, 0.0]),
        );
        let by_components = 2.0 * (0.5 * 2.0 + (3.0 - 1.0) * (-1.0 - 0.0) / 4.0);
        let got = contract(
            &traceless_components::<D2>(p),
            &traceless_components::<D2>(q),
        );
        assert!((got - by_components).abs() < 1e-12);
    }

    /// The ring buffer's sums against the correlations computed from the whole stored series
    /// (an independent, O(N max_lag) double loop), for a series with a gap that restarts the
    /// ring, and the block integrals against the trapezoid done by hand.
    #[test]
    fn the_ring_buffer_accumulates_what_a_double_loop_gives() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let mut gauss = || -> f64 { StandardNormal.sample(&mut rng) };
        let (max_lag, block) = (4, 7);
        let mut gk = GreenKubo::<D3>::new(1, max_lag, block).unwrap();
        gk.scale = Some(Scale {
            volume: 2.0,
            temperature: 0.5,
            spacing: 0.1,
        });
        let segments = [23usize, 9];
        let mut series: Vec<Vec<(Components, Components)>> = Vec::new();
        for &len in &segments {
            gk.filled = 0; // what a gap in the steps does
            let mut segment = Vec::new();
            for _ in 0..len {
                let mut j = [0.0; 6];
                let mut d = [0.0; 6];
                j.iter_mut().chain(d.iter_mut()).for_each(|x| *x = gauss());
                gk.push(j, d, 0.25);
                segment.push((j, d));
            }
            series.push(segment);
        }
        let all = gk.all();
        for k in 0..=max_lag {
            let (mut jj, mut jd, mut dj, mut dd, mut n) = (0.0, 0.0, 0.0, 0.0, 0);
            for segment in &series {
                for t in k..segment.len() {
                    let ((j0, d0), (j1, d1)) = (&segment[t - k], &segment[t]);
                    jj += contract(j0, j1);
                    jd += contract(j0, d1);
                    dj += contract(d0, j1);
                    dd += contract(d0, d1);
                    n += 1;
                }
            }
            assert_eq!(all.pairs[k], n);
            for (got, want) in [
                (all.jj[k], jj),
                (all.jd[k], jd),
                (all.dj[k], dj),
                (all.dd[k], dd),
            ] {
                assert!((got - want).abs() < 1e-10, "lag {k}: {got} vs {want}");
            }
        }
        assert_eq!(all.samples, 32);
        assert_eq!(gk.blocks().len(), 4); // 32 samples, blocks of 7
        assert!((all.dissipative - 32.0 * 0.25).abs() < 1e-12);
        // The trapezoid of the whole series' integrand by hand.
        let norm = 1.0 / 10.0;
        let c: Vec<f64> = (0..=max_lag)
            .map(|k| {
                let (jj, cross, dd) = all.at(k, norm).unwrap();
                jj + cross - dd
            })
            .collect();
        let trapezoid = 0.5 * c[0] + c[1..max_lag].iter().sum::<f64>() + 0.5 * c[max_lag];
        let (mut w, mut j) = (vec![0.0; max_lag + 1], vec![0.0; max_lag + 1]);
        assert!(all.integrals(norm, &mut w, &mut j));
        assert!((w[max_lag] - trapezoid).abs() < 1e-12);
        assert_eq!(w[0], 0.0);
    }

    #[test]
    fn bad_input_is_refused() {
        let series: TimeSeries = (0..10).map(f64::from).collect();
        assert!(matches!(
            shear_viscosity(&series, 1.0),
            Err(Error::TooFewSamples {
                got: 10,
                needed: 64,
                ..
            })
        ));
        for rate in [0.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                shear_viscosity(&series, rate),
                Err(Error::OutOfRange { .. })
            ));
        }
        let m = Measured::new(1.0, 0.1).unwrap();
        assert!(matches!(
            combine_seeds(&[m]),
            Err(Error::TooFewSamples { got: 1, .. })
        ));
        let exact = Measured::new(1.0, 0.0).unwrap();
        assert!(matches!(
            combine_seeds(&[m, exact]),
            Err(Error::NotPositive { .. })
        ));
        let gk = GreenKubo::<D2>::new(1, 5, 10).unwrap();
        assert!(matches!(
            gk.viscosity(),
            Err(Error::TooFewSamples { got: 0, .. })
        ));
        assert!(GreenKubo::<D2>::new(1, 0, 10).is_err());
    }
}
