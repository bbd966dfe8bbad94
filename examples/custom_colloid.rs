//! A user's own colloid, without touching the crate: a shape from a list of sites and a tether
//! law written here, both plugged in through the builders.
//!
//! ```text
//! cargo run --release --example custom_colloid
//! ```
//!
//! The shape is an asymmetric 2D "L" of 5 sites (a corner, two along one arm and one along the
//! other, at the solvent's `0.25 d_bar` spacing), given in any frame:
//! [`BodyShape::from_sites`] moves it to its centroid and principal axes. The tether is a FENE
//! spring, `F = -k d / (1 - |d|^2 / r0^2)`, which stiffens as it stretches and cannot pass
//! `r0`; it implements [`dpd::body::Tether`]. Twelve such colloids swim in the paper's 2D
//! solvent at `n = 9` (`a` from eq 30, `sigma = 3`, `s = 1/2`, `rc = 1`); the program prints
//! the temperatures, the tethers' extensions against `r0`, and the RDF of the solvent around
//! the colloids' centres and of the centres among themselves. It takes a few seconds.

use dpd_figures as common;
use dpd_figures::rdf_sweep;

use dpd::body::{BodyShape, Suspension, Tether};
use dpd::observe::{ColloidPair, RadialDistribution, TimeSeries, exclusion_radius, first_peak};
use dpd::params;
use dpd::prelude::*;
use glam::DVec2;
use std::process::ExitCode;

/// The FENE tether: `k(|d|^2) = k0 / (1 - |d|^2 / r0^2)`, energy
/// `-k0 r0^2 / 2 ln(1 - |d|^2 / r0^2)`.
///
/// Near and past `r0` the stiffness would grow without bound and no explicit time step could
/// follow it: it is capped at `k0 / CAP`, reached at `|d|^2 = (1 - CAP) r0^2`, and that cap is
/// the [`max_stiffness`](Tether::max_stiffness) the builder checks the time step against (the
/// program checks that no tether reaches it).
#[derive(Debug, Clone, Copy)]
struct Fene {
    k0: f64,
    r0: f64,
}

/// The smallest `1 - |d|^2 / r0^2` the law evaluates.
const CAP: f64 = 0.25;

impl Tether for Fene {
    fn stiffness(&self, extension2: f64) -> f64 {
        self.k0 / (1.0 - extension2 / (self.r0 * self.r0)).max(CAP)
    }
    fn energy(&self, extension2: f64) -> f64 {
        let x = (1.0 - extension2 / (self.r0 * self.r0)).max(CAP);
        -0.5 * self.k0 * self.r0 * self.r0 * x.ln()
    }
    fn max_stiffness(&self) -> f64 {
        // The largest stiffness sets the builder's time-step check (omega = sqrt(k / m)).
        self.k0 / CAP
    }
}

const DENSITY: f64 = 9.0;
const EDGE: f64 = 10.0;
const DT: f64 = 0.01;
const INTERVAL: u64 = 20;
const STEPS: u64 = 6000;

fn run() -> Result<(), Error> {
    let b = PeriodicBox::<D2>::cubic(EDGE)?;
    let h = 0.25 * params::mean_spacing::<D2>(DENSITY)?;
    // An "L", in whatever frame the user drew it.
    let sites = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (0.0, 1.0), (0.0, 2.0)]
        .map(|(x, y)| DVec2::new(1.0 + x * h, 2.0 + y * h))
        .to_vec();
    let shape = BodyShape::<D2>::from_sites(sites)?;
    println!(
        "shape: {} sites, radius {:.4}, body frame {:?}",
        shape.len(),
        shape.radius(),
        shape.sites()
    );
    let s = Suspension::builder(b, shape, DENSITY)
        .colloids(12)
        .cutoff(1.0)
        .seed(7)
        .build()?;
    let a = params::repulsion_from_compressibility::<D2>(
        DENSITY,
        1.0,
        1.0,
        params::WATER_COMPRESSIBILITY,
    )?;
    let fene = Fene {
        k0: 3000.0,
        r0: 0.3,
    };
    let mut sim = Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .tether(fene)
        .pair_force(SoftRepulsion::new(a, 1.0)?)
        .thermostat(DpdThermostat::from_sigma_and_temperature(
            3.0,
            1.0,
            1.0,
            PowerLaw::new(0.5)?,
        )?)
        .time_step(DT)
        .seed(7)
        .build()?;
    println!(
        "{} colloids (phi = {:.4}), {} particles, FENE k0 = {}, r0 = {}",
        s.colloids,
        s.volume_fraction,
        sim.particles().len(),
        fene.k0,
        fene.r0
    );
    sim.run(STEPS / 4)?;
    let new_rdf = |pair| -> Result<_, Error> {
        Ok(RadialDistribution::new(&b, 3.0, 0.05)?.around_colloids(pair))
    };
    let mut around = new_rdf(ColloidPair::CentreSolvent)?;
    let mut among = new_rdf(ColloidPair::CentreCentre)?;
    let (mut kt, mut body_kt, mut extension) =
        (TimeSeries::new(), TimeSeries::new(), TimeSeries::new());
    let mut largest: f64 = 0.0;
    for _ in 0..STEPS / INTERVAL {
        sim.run(INTERVAL)?;
        around.sample(&sim)?;
        among.sample(&sim)?;
        kt.push(sim.kinetic_temperature());
        let no_bodies = || Error::Observable("no bodies");
        body_kt.push(sim.body_translational_temperature().ok_or_else(no_bodies)?);
        extension.push(sim.mean_squared_extension().ok_or_else(no_bodies)?.sqrt());
        largest = sim
            .tether_extensions()
            .map(|d| d.length())
            .fold(largest, f64::max);
    }
    for (name, t) in [
        ("kT particles", &kt),
        ("kT bodies (translation)", &body_kt),
        ("rms tether extension", &extension),
    ] {
        let m = t.batch_means(rdf_sweep::BLOCKS)?;
        println!("{name}: {:.4} +- {:.4}", m.value, m.standard_error);
    }
    println!(
        "largest tether extension seen: {largest:.4} = {:.2} r0 (a harmonic spring of k0 \
         would give an rms extension of sqrt(2 kT / k0) = {:.4})",
        largest / fene.r0,
        (2.0 / fene.k0).sqrt()
    );
    let (q, g) = (around.q(), around.g()?);
    let (q_peak, g_peak) = first_peak(&q, &g, 1.5).unwrap_or((f64::NAN, f64::NAN));
    println!(
        "centre-solvent RDF: g(q < 0.05) = {:.3}, exclusion radius {:.3}, first peak g = \
         {g_peak:.3} at q = {q_peak:.3}",
        g[0],
        exclusion_radius(&q, &g).unwrap_or(f64::NAN)
    );
    let gc = among.g()?;
    println!(
        "centre-centre RDF: g = 0 below q = {:.2} (closest centres seen), mean g over q in [2, 3) \
         = {:.3}",
        gc.iter().position(|&g| g > 0.0).map_or(f64::NAN, |k| q[k]),
        gc[40..].iter().sum::<f64>() / 20.0
    );
    if largest >= fene.r0 * (1.0 - CAP).sqrt() {
        return Err(Error::Observable(
            "a FENE tether reached the capped stiffness",
        ));
    }
    Ok(())
}

fn main() -> ExitCode {
    common::exit(run().map_err(|e| e.to_string()))
}
