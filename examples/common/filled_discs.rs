//! The suspension of the speed measurements (`suspension_speed`, `benches/step.rs`): the
//! paper's 2D solvent (n = 9, rc = 1, kT = 1, sigma = 3, s = 1/2, a = 57.23/9, dt = 0.01)
//! holding discs filled with sites at the solvent's density, with no solvent inside them.

use dpd::body::{BodyShape, Placement, Suspension};
use dpd::prelude::*;
use glam::DVec2;
use rand::SeedableRng;
use rand::distr::{Distribution, StandardUniform};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The solvent's number density.
pub const DENSITY: f64 = 9.0;

pub type Suspended = Simulation<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>;

/// A disc filled with sites on a square lattice at the solvent's spacing `n^(-1/2)`, every
/// site within `radius` of the centre (253 sites at radius 3, n = 9).
pub fn filled_disc(radius: f64) -> BodyShape<D2> {
    let spacing = DENSITY.powf(-0.5);
    let reach = (radius / spacing).floor() as i64;
    let sites = (-reach..=reach)
        .flat_map(|i| (-reach..=reach).map(move |j| DVec2::new(i as f64, j as f64) * spacing))
        .filter(|s| s.length() <= radius)
        .collect();
    BodyShape::from_sites(sites).expect("disc")
}

/// The solvent in an `edge` x `edge` box with the fraction `phi` of its particles (eq 23, to
/// the nearest whole disc) in discs of radius `radius` on a lattice, every solvent particle
/// drawn again until it lies outside the discs (their radius plus half a spacing); none for
/// `phi = 0`. Not yet equilibrated.
pub fn suspension(edge: f64, radius: f64, phi: f64, threads: usize) -> Result<Suspended, Error> {
    let b = PeriodicBox::<D2>::cubic(edge)?;
    let disc = filled_disc(radius);
    let p = disc.len();
    let s = Suspension::builder(b, disc, DENSITY)
        .volume_fraction(phi)
        .placement(Placement::Lattice)
        .cutoff(1.0)
        .seed(3)
        .build()?;
    let mut particles = s.particles;
    let centres: Vec<DVec2> = s.bodies.bodies.iter().map(|body| body.position).collect();
    let reach = radius + 0.5 * DENSITY.powf(-0.5);
    let inside = |r: DVec2| {
        centres
            .iter()
            .any(|&c| b.minimum_image(r - c).length() < reach)
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    for r in &mut particles.positions[s.colloids * p..] {
        while inside(*r) {
            *r = DVec2::from_array(StandardUniform.sample(&mut rng)) * edge;
        }
    }
    Simulation::builder(b)
        .particles(particles)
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
