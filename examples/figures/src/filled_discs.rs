//! The suspension of the speed measurements (`suspension_speed`, `benches/step.rs`): the
//! paper's 2D solvent (n = 9, rc = 1, kT = 1, sigma = 3, s = 1/2, a = 57.23/9, dt = 0.01)
//! holding discs filled with sites at the solvent's density, with no solvent inside them.

use dpd::body::{BodyShape, Placement, Suspension};
use dpd::prelude::*;

/// The solvent's number density.
pub const DENSITY: f64 = 9.0;

pub type Suspended = Simulation<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>;

/// The solvent in an `edge` x `edge` box with the fraction `phi` of its particles (eq 23, to
/// the nearest whole disc) in filled discs of radius `radius` ([`BodyShape::filled_disc`]) on
/// a lattice, with no solvent inside them; none for `phi = 0`. Not yet equilibrated.
pub fn suspension(edge: f64, radius: f64, phi: f64, threads: usize) -> Result<Suspended, Error> {
    let b = PeriodicBox::<D2>::cubic(edge)?;
    let s = Suspension::builder(b, BodyShape::filled_disc(radius, DENSITY)?, DENSITY)
        .volume_fraction(phi)
        .placement(Placement::Lattice)
        .cutoff(1.0)
        .seed(3)
        .build()?;
    Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .pair_force(SoftRepulsion::new(57.23 / DENSITY, 1.0)?)
        .thermostat(DpdThermostat::from_sigma_and_temperature(
            3.0,
            1.0,
            1.0,
            PowerLaw::new(0.5)?,
        )?)
        .time_step(0.01)
        .threads(threads)
        .build()
}
