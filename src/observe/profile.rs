//! The flow profile across the gap of a sheared box.

use crate::error::Error;
use crate::observe::{Measured, TimeSeries};
use crate::pair_loop::add_fixed;
use crate::simulation::{Part, SummedObservable, View, sample_view};
use crate::space::Space;

/// The fixed point of the velocity sums: `2^30`, so that a slab of 10^7 particles moving at
/// 100 DPD units still fits (1e9, of 9.2e9), each velocity rounded to `2^-31`.
const VELOCITY_SCALE: f64 = (1u64 << 30) as f64;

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
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityProfile {
    height: Option<f64>,
    slabs: Vec<TimeSeries>,
    deviations: Vec<TimeSeries>,
    /// One sample's sums per slab: of `v_x`, of `v_x - u(y)` (in fixed point) and the count.
    sums: Vec<i64>,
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
            sums: vec![0; 3 * slabs],
        })
    }

    /// Adds one sample of the simulation's particles.
    ///
    /// # Errors
    /// [`Error::Observable`] if a slab is empty (use fewer slabs), or if the box's height
    /// changed since the first sample.
    pub fn sample<S: Space>(&mut self, sim: &dyn View<S>) -> Result<(), Error> {
        sample_view(self, sim)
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

impl<S: Space> SummedObservable<S> for VelocityProfile {
    fn part_sums(&mut self, part: &Part<'_, S>) -> Result<(), Error> {
        let periodic_box = part.periodic_box;
        let height = periodic_box.edges()[1];
        if *self.height.get_or_insert(height) != height {
            return Err(Error::Observable(
                "the simulation's box is not the box the profile was sampled in",
            ));
        }
        let n = self.slabs.len();
        self.sums.fill(0);
        for (&r, &v) in part.positions.iter().zip(&part.velocities[..part.owned]) {
            let slab = ((r[1] / height * n as f64) as usize).min(n - 1);
            let relative = v[0] - periodic_box.streaming_velocity(r)[0];
            let sums = &mut self.sums[3 * slab..3 * slab + 3];
            add_fixed(sums, [v[0], relative], VELOCITY_SCALE);
            sums[2] += 1;
        }
        Ok(())
    }

    fn sums(&mut self) -> &mut [i64] {
        &mut self.sums
    }

    fn record(&mut self) -> Result<(), Error> {
        let slabs = self.sums.chunks_exact(3);
        if slabs.clone().any(|s| s[2] == 0) {
            return Err(Error::Observable(
                "a slab of the velocity profile holds no particle: use fewer slabs",
            ));
        }
        let (relative, particles) = slabs.clone().fold((0, 0), |(r, n), s| (r + s[1], n + s[2]));
        let mean = relative as f64 / VELOCITY_SCALE / particles as f64;
        for ((slab, deviation), s) in self.slabs.iter_mut().zip(&mut self.deviations).zip(slabs) {
            let count = s[2] as f64;
            slab.push(s[0] as f64 / VELOCITY_SCALE / count);
            deviation.push(s[1] as f64 / VELOCITY_SCALE / count - mean);
        }
        Ok(())
    }
}
