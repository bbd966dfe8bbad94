//! The bodies' mean rotation rate about z, the vorticity axis of simple shear (flow along x,
//! gradient along y), where a free disc or sphere turns at `omega_z = -gamma_dot / 2`.

use super::colloid_flow::unit;
use crate::error::Error;
use crate::observe::{Measured, PressureTensor, TimeSeries};
use crate::simulation::{Observer, View};
use crate::space::Space;

/// The time series of the bodies' mean angular velocity about z, `<omega_z>` over the bodies
/// (DPD units: radians per unit time), one sample per step it observes. It reads the rigid
/// bodies' own angular velocity (`Bodies::angular_velocity`, the box frame); `ColloidFlow`'s
/// spin also counts the constituents' motion about the centre.
///
/// ```
/// use dpd::body::{BodySet, BodyShape, BodyState};
/// use dpd::observe::BodyRotationRate;
/// use dpd::prelude::*;
/// use dpd::simulation::every;
/// use glam::DVec2;
/// // One disc of 4 sites, spun.
/// let b = PeriodicBox::<D2>::cubic(6.0)?;
/// let shape = BodyShape::<D2>::disc(4, 0.5)?;
/// let sites: Vec<DVec2> = shape.sites().iter().map(|&s| s + DVec2::splat(3.0)).collect();
/// let disc = BodyState::<D2> {
///     shape: 0,
///     position: DVec2::splat(3.0),
///     orientation: D2::identity_rotation(),
///     velocity: DVec2::ZERO,
///     angular_momentum: 0.5,
///     constituents: vec![0, 1, 2, 3],
/// };
/// let mut sim = Simulation::builder(b)
///     .particles(ParticleSet::at_rest(sites))
///     .bodies(BodySet { shapes: vec![shape], bodies: vec![disc] })
///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
///     .time_step(0.001)
///     .build()?;
/// let mut rate = every(50, BodyRotationRate::new())?;
/// sim.run_observed(100, &mut rate)?;
/// // Samples at steps 50 and 100; the last is the disc's angular velocity now.
/// let rates = rate.inner().rates().samples();
/// assert_eq!(rates.len(), 2);
/// assert_eq!(rates[1], sim.bodies().angular_velocity(0));
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct BodyRotationRate {
    rates: TimeSeries,
}

impl BodyRotationRate {
    /// An empty series.
    pub fn new() -> Self {
        Self::default()
    }

    /// The samples of `<omega_z>`.
    pub fn rates(&self) -> &TimeSeries {
        &self.rates
    }

    /// The mean rotation rate with its block-averaged standard error.
    ///
    /// # Errors
    /// As [`TimeSeries::block_average`].
    pub fn mean(&self) -> Result<Measured, Error> {
        Ok(Measured::from(&self.rates.block_average()?))
    }
}

impl<S: Space> Observer<S> for BodyRotationRate {
    /// # Errors
    /// [`Error::Observable`] for a simulation without bodies.
    fn observe(
        &mut self,
        sim: &dyn View<S>,
        _pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        let bodies = sim.bodies();
        if bodies.is_empty() {
            return Err(Error::Observable(
                "the bodies' rotation rate needs a simulation with bodies",
            ));
        }
        let z = S::cross(unit::<S>(0), unit::<S>(1));
        let sum: f64 = (0..bodies.len())
            .map(|k| S::angular_dot(bodies.angular_velocity(k), z))
            .sum();
        self.rates.push(sum / bodies.len() as f64);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{BodySet, BodyShape, BodyState};
    use crate::boundary::PeriodicBox;
    use crate::force::SoftRepulsion;
    use crate::particles::ParticleSet;
    use crate::simulation::Simulation;
    use crate::space::D3;
    use glam::{DQuat, DVec3};

    /// Two cubes spun about tilted axes: the sample is the mean of their angular velocities'
    /// z components, read independently from each body.
    #[test]
    fn the_rate_is_the_mean_z_component_of_the_bodies_angular_velocities() {
        let b = PeriodicBox::<D3>::cubic(8.0).unwrap();
        let shape = BodyShape::<D3>::cube(1.0, false).unwrap();
        let p = shape.len() as u32;
        let centres = [DVec3::splat(2.0), DVec3::splat(6.0)];
        let turn = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        let mut positions = Vec::new();
        let bodies = centres
            .iter()
            .enumerate()
            .map(|(k, &c)| {
                positions.extend(shape.sites().iter().map(|&s| c + turn * s));
                BodyState::<D3> {
                    shape: 0,
                    position: c,
                    orientation: turn,
                    velocity: DVec3::ZERO,
                    angular_momentum: DVec3::new(0.3, -0.2, 0.5) * (1.0 - 3.0 * k as f64),
                    constituents: (k as u32 * p..(k as u32 + 1) * p).collect(),
                }
            })
            .collect();
        let sim = Simulation::builder(b)
            .particles(ParticleSet::at_rest(positions))
            .bodies(BodySet {
                shapes: vec![shape],
                bodies,
            })
            .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
            .time_step(0.001)
            .build()
            .unwrap();
        let mut rate = BodyRotationRate::new();
        rate.observe(&sim, None).unwrap();
        let w = (0..2)
            .map(|k| sim.bodies().angular_velocity(k).z)
            .sum::<f64>()
            / 2.0;
        assert!((rate.rates().samples()[0] - w).abs() <= 1e-15 * w.abs());
        assert!(w.abs() > 0.01, "the bodies turn about z: {w}");
    }

    #[test]
    fn a_simulation_without_bodies_is_refused() {
        let b = PeriodicBox::<D3>::cubic(4.0).unwrap();
        let sim = Simulation::builder(b)
            .particles(ParticleSet::random_fluid(&b, 1.0, 1.0, 1).unwrap())
            .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
            .time_step(0.01)
            .build()
            .unwrap();
        let result = BodyRotationRate::new().observe(&sim, None);
        assert!(matches!(result, Err(Error::Observable(_))));
    }
}
