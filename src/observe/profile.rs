//! The flow profile across the gap of a sheared box.

use crate::error::Error;
use crate::observe::{Measured, TimeSeries};
use crate::simulation::View;
use crate::space::Space;

/// The mean x velocity of the particles in slabs of `y` across the box, sample by sample: in
/// steady simple shear it is the imposed flow `gamma_dot (y - L_y / 2)` (plus a uniform
/// drift, which the sheared box allows as it allows any Galilean frame along x), the check that
/// the flow is the one imposed.
///
/// Each sample is one value per slab, the mean `v_x` of the particles in it then; the
/// [`profile`](Self::profile) is the time average per slab with its block-averaged error, and
/// [`deviations`](Self::deviations) the same for `v_x - u(y)` less its mean over all particles
/// (the uniform drift), which should vanish within its error. Constituents of bodies count as
/// particles.
///
/// ```
/// use dpd::observe::VelocityProfile;
/// use dpd::prelude::*;
/// let b = PeriodicBox::<D2>::cubic(6.0)?;
/// let mut sim = Simulation::builder(b)
///     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1)?)
///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
///     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5)?)?)
///     .time_step(0.01)
///     .shear_rate(0.5)
///     .build()?;
/// let mut profile = VelocityProfile::new(3)?;
/// for _ in 0..1500 {
///     sim.run(10)?;
///     profile.sample(&sim)?;
/// }
/// // The slab centres; the flow is the imposed one within 5 standard errors.
/// let deviations = profile.deviations()?;
/// assert_eq!(deviations.iter().map(|d| d.0).collect::<Vec<_>>(), [1.0, 3.0, 5.0]);
/// for (_, d) in deviations {
///     assert!(d.value.abs() < 5.0 * d.standard_error);
/// }
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct VelocityProfile {
    height: Option<f64>,
    slabs: Vec<TimeSeries>,
    deviations: Vec<TimeSeries>,
    /// Scratch: per slab, the sums of `v_x`, of `v_x - u(y)` and the count.
    sums: Vec<(f64, f64, usize)>,
}

impl VelocityProfile {
    /// A profile over `slabs` slabs of equal height across the box.
    ///
    /// # Errors
    /// [`Error::NotPositive`] for zero slabs.
    pub fn new(slabs: usize) -> Result<Self, Error> {
        if slabs == 0 {
            return Err(Error::NotPositive {
                name: "number of slabs",
                value: 0.0,
            });
        }
        Ok(Self {
            height: None,
            slabs: vec![TimeSeries::new(); slabs],
            deviations: vec![TimeSeries::new(); slabs],
            sums: vec![(0.0, 0.0, 0); slabs],
        })
    }

    /// Adds one sample of the simulation's particles.
    ///
    /// # Errors
    /// [`Error::Observable`] if a slab is empty (use fewer slabs), or if the box's height
    /// changed since the first sample.
    pub fn sample<S: Space>(&mut self, sim: &dyn View<S>) -> Result<(), Error> {
        let periodic_box = sim.periodic_box();
        let height = periodic_box.edges()[1];
        if *self.height.get_or_insert(height) != height {
            return Err(Error::Observable(
                "the simulation's box is not the box the profile was sampled in",
            ));
        }
        let n = self.slabs.len();
        self.sums.fill((0.0, 0.0, 0));
        let p = sim.particles();
        let mut mean = 0.0;
        for (k, r) in p.positions().iter().enumerate() {
            let slab = ((r[1] / height * n as f64) as usize).min(n - 1);
            let relative = sim.peculiar_velocity(k)[0];
            let sums = &mut self.sums[slab];
            sums.0 += p.velocities()[k][0];
            sums.1 += relative;
            sums.2 += 1;
            mean += relative;
        }
        mean /= p.len() as f64;
        if self.sums.iter().any(|s| s.2 == 0) {
            return Err(Error::Observable(
                "a slab of the velocity profile holds no particle: use fewer slabs",
            ));
        }
        for ((slab, deviation), &(v, relative, count)) in self
            .slabs
            .iter_mut()
            .zip(&mut self.deviations)
            .zip(&self.sums)
        {
            slab.push(v / count as f64);
            deviation.push(relative / count as f64 - mean);
        }
        Ok(())
    }

    /// Each slab's centre `y` and its time-averaged mean `v_x` with the block-averaged error.
    /// The uniform drift is part of it and varies slowly (with the mean height of the
    /// particles), so block averaging may need long runs; [`deviations`](Self::deviations)
    /// leaves it out.
    ///
    /// # Errors
    /// [`Error::Observable`] before the first sample, or when the samples are too few or too
    /// correlated for block averaging ([`TimeSeries::block_average`]).
    pub fn profile(&self) -> Result<Vec<(f64, Measured)>, Error> {
        self.averaged(&self.slabs)
    }

    /// Each slab's centre `y` and its time-averaged mean of `v_x - u(y)`, less that of all
    /// particles: zero within its error in steady simple shear.
    ///
    /// # Errors
    /// As [`profile`](Self::profile).
    pub fn deviations(&self) -> Result<Vec<(f64, Measured)>, Error> {
        self.averaged(&self.deviations)
    }

    fn averaged(&self, series: &[TimeSeries]) -> Result<Vec<(f64, Measured)>, Error> {
        let height = self
            .height
            .ok_or(Error::Observable("the velocity profile has no sample yet"))?;
        let slab = height / series.len() as f64;
        series
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let b = s.block_average()?;
                Ok((
                    (k as f64 + 0.5) * slab,
                    Measured::new(b.mean, b.standard_error)?,
                ))
            })
            .collect()
    }
}
