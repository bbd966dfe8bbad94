//! A 3D suspension of spherical colloids in the spring model (section 3 of the paper): each
//! colloid is 8 DPD particles at the vertices of a cube or 6 at those of an octahedron, tied by
//! the paper's springs (`H = 3000`) to a rigid body's sites, in a 3D DPD solvent at `n = 3`
//! with `a` from water's compressibility (eq 30 in 3D, `a = 71.5 kT / (n rc^4)`), `sigma = 3`,
//! `s = 1/2`, `rc = 1`.
//!
//! ```text
//! cargo run --release --example sphere_suspension_3d -- [--shape cube|octahedron]
//!     [--phi PHI] [--steps N] [--seed N] [--threads N]
//! ```
//!
//! The sites sit at `0.25 d_bar` from the centre (`d_bar = n^(-1/3)`, the paper's section 5
//! rule). After a short equilibration it samples the temperatures (solvent and constituents
//! together, the bodies' translation and rotation) and the RDF of the solvent around the
//! colloid centres, and prints their means, the exclusion radius (where `g` first reaches 1/2)
//! and the RDF's first peak. It takes a few seconds.

use dpd_figures as common;
use dpd_figures::rdf_sweep;

use clap::{Parser, ValueEnum};
use dpd::body::{BodyShape, PAPER_SITE_RADIUS_RATIO, Suspension};
use dpd::observe::{ColloidPair, RadialDistribution, TimeSeries, exclusion_radius, first_peak};
use dpd::params;
use dpd::prelude::*;
use std::process::ExitCode;

#[derive(Copy, Clone, Debug, ValueEnum)]
enum Shape {
    Cube,
    Octahedron,
}

#[derive(Parser, Debug)]
#[command(about = "A 3D suspension of cube or octahedron colloids: temperatures and RDF")]
struct Args {
    /// The colloid: 8 sites on a cube or 6 on an octahedron.
    #[arg(long, value_enum, default_value = "cube")]
    shape: Shape,
    /// The volume fraction (eq 23: the number fraction of constituents).
    #[arg(long, default_value_t = 0.1)]
    phi: f64,
    /// Sampled steps (after a quarter of that for equilibration).
    #[arg(long, default_value_t = 4000)]
    steps: u64,
    /// Seed of the initial state and of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Threads (default: all cores, or RAYON_NUM_THREADS).
    #[arg(long)]
    threads: Option<usize>,
}

const DENSITY: f64 = 3.0;
const EDGE: f64 = 8.0;
const KT: f64 = 1.0;
const RC: f64 = 1.0;
const DT: f64 = 0.01;
const INTERVAL: u64 = 20;

fn run(args: &Args) -> Result<(), String> {
    let e = |e: Error| e.to_string();
    let b = PeriodicBox::<D3>::cubic(EDGE).map_err(e)?;
    let radius = PAPER_SITE_RADIUS_RATIO * params::mean_spacing::<D3>(DENSITY).map_err(e)?;
    let shape = match args.shape {
        Shape::Cube => BodyShape::<D3>::cube(radius, false),
        Shape::Octahedron => BodyShape::<D3>::octahedron(radius, false),
    }
    .map_err(e)?;
    let sites = shape.len();
    let s = Suspension::builder(b, shape, DENSITY)
        .volume_fraction(args.phi)
        .cutoff(RC)
        .temperature(KT)
        .seed(args.seed)
        .build()
        .map_err(e)?;
    let a = params::repulsion_from_compressibility::<D3>(
        DENSITY,
        RC,
        KT,
        params::WATER_COMPRESSIBILITY,
    )
    .map_err(e)?;
    let builder = Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .pair_force(SoftRepulsion::new(a, RC).map_err(e)?)
        .thermostat(
            DpdThermostat::from_sigma_and_temperature(3.0, KT, RC, PowerLaw::new(0.5).map_err(e)?)
                .map_err(e)?,
        )
        .time_step(DT)
        .seed(args.seed);
    let mut sim = match args.threads {
        Some(t) => builder.threads(t),
        None => builder,
    }
    .build()
    .map_err(e)?;
    println!(
        "{:?} colloids: {} of {sites} sites at radius {radius:.4}, phi = {:.4}, {} particles in \
         {EDGE}^3 at n = {DENSITY}, a = {a:.4}, dt = {DT}",
        args.shape,
        s.colloids,
        s.volume_fraction,
        sim.particles().len(),
    );
    sim.run(args.steps / 4).map_err(e)?;
    let mut rdf = RadialDistribution::new(&b, 3.0, 0.05)
        .map_err(e)?
        .around_colloids(ColloidPair::CentreSolvent);
    let mut series = [(); 3].map(|_| TimeSeries::new());
    for _ in 0..args.steps / INTERVAL {
        sim.run(INTERVAL).map_err(e)?;
        rdf.sample(&sim).map_err(e)?;
        series[0].push(sim.kinetic_temperature());
        let no_bodies = || "no bodies".to_owned();
        series[1].push(sim.body_translational_temperature().ok_or_else(no_bodies)?);
        series[2].push(
            sim.bodies()
                .rotational_temperature()
                .ok_or_else(no_bodies)?,
        );
    }
    let names = ["particles", "bodies (translation)", "bodies (rotation)"];
    for (name, t) in names.iter().zip(&series) {
        let m = t.batch_means(rdf_sweep::BLOCKS).map_err(e)?;
        println!("kT {name}: {:.4} +- {:.4}", m.value, m.standard_error);
    }
    let (q, g) = (rdf.q(), rdf.g().map_err(e)?);
    let (q_peak, g_peak) = first_peak(&q, &g, 1.5 * RC).unwrap_or((f64::NAN, f64::NAN));
    println!(
        "centre-solvent RDF ({} samples): g(q < 0.05) = {:.3}, exclusion radius {:.3}, first \
         peak g = {g_peak:.3} at q = {q_peak:.3}",
        rdf.samples(),
        g[0],
        exclusion_radius(&q, &g).unwrap_or(f64::NAN),
    );
    Ok(())
}

fn main() -> ExitCode {
    common::exit(run(&Args::parse()))
}
