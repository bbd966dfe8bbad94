//! Criterion benches of the pair loop (force evaluation) and of a full time step, in 2D (the
//! paper's solvent: n = 9, a = 57.23/9, sigma = 3, s = 1/2) and 3D (Groot-Warren: rho = 3,
//! a = 25, gamma = 4.5, s = 2), each on about 4,000 particles; the 2D solvent also sheared
//! (Lees-Edwards, gamma_dot = 0.1) and as a suspension (the paper's 4-constituent discs at
//! phi = 0.3), which must stay within a few percent of the periodic solvent. Throughput is
//! reported in particles, so criterion prints particle-steps per second.
//!
//! `suspensions`: the 2D solvent at L = 40 (14,400 particles) alone and holding filled discs
//! of radius 3 (`BodyShape::filled_disc`, 254 constituents each) with 2%, 20% and 30% of the
//! particles in them, 10 steps per iteration, at 1 and 2 threads (docs/performance.md,
//! "Suspensions").

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use dpd::body::{BodyShape, Placement, Suspension};
use dpd::prelude::*;
use std::hint::black_box;

use dpd_figures::filled_discs;

/// The solvent in `periodic_box`: repulsion `a`, weight exponent `s`, time step `dt`.
fn solvent<S: Space>(
    periodic_box: PeriodicBox<S>,
    a: f64,
    s: f64,
    dt: f64,
) -> SimulationBuilder<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet> {
    let weight = PowerLaw::new(s).expect("weight");
    Simulation::builder(periodic_box)
        .pair_force(SoftRepulsion::new(a, 1.0).expect("force"))
        .thermostat(
            DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, weight).expect("thermostat"),
        )
        .time_step(dt)
}

fn fluid<S: Space>(
    edge: f64,
    density: f64,
    a: f64,
    s: f64,
    dt: f64,
    shear_rate: f64,
) -> DpdSimulation<S> {
    let b = PeriodicBox::<S>::cubic(edge)
        .and_then(|b| b.with_shear_rate(shear_rate))
        .expect("box");
    let mut sim = solvent(b, a, s, dt)
        .particles(ParticleSet::random_fluid(&b, density, 1.0, 1).expect("particles"))
        .build()
        .expect("simulation");
    sim.run(100).expect("equilibration");
    sim
}

/// The 2D solvent with 4-constituent discs at phi = 0.3.
fn suspension(edge: f64) -> DpdSimulation<D2> {
    let b = PeriodicBox::<D2>::cubic(edge).expect("box");
    let disc = BodyShape::<D2>::paper_disc(4, 9.0).expect("disc");
    let colloids = Suspension::builder(b, disc, 9.0)
        .volume_fraction(0.3)
        .placement(Placement::Lattice)
        .build()
        .expect("suspension");
    let mut sim = solvent(b, 57.23 / 9.0, 0.5, 0.01)
        .particles(colloids.particles)
        .bodies(colloids.bodies)
        .build()
        .expect("simulation");
    sim.run(100).expect("equilibration");
    sim
}

fn bench<S: Space>(c: &mut Criterion, name: &str, mut sim: DpdSimulation<S>) {
    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(sim.particles().len() as u64));
    group.bench_function("pair forces", |b| {
        b.iter(|| black_box(&mut sim).evaluate_forces().expect("forces"))
    });
    group.bench_function("step", |b| {
        b.iter(|| black_box(&mut sim).step().expect("step"))
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    let n9 = (9.0, 57.23 / 9.0, 0.5, 0.01);
    bench(
        c,
        "2d solvent n=9",
        fluid::<D2>(21.0, n9.0, n9.1, n9.2, n9.3, 0.0),
    );
    bench(
        c,
        "2d solvent n=9 sheared",
        fluid::<D2>(21.0, n9.0, n9.1, n9.2, n9.3, 0.1),
    );
    bench(c, "2d suspension n=9 phi=0.3", suspension(21.0));
    bench(
        c,
        "3d groot-warren rho=3",
        fluid::<D3>(11.0, 3.0, 25.0, 2.0, 0.04, 0.0),
    );
}

/// Steps per iteration of the `suspensions` benches: one call of `run`, as a user makes it.
const SUSPENSION_STEPS: u64 = 10;

fn suspensions(c: &mut Criterion) {
    let mut group = c.benchmark_group("2d suspension R=3");
    for threads in [1, 2] {
        for (name, phi) in [("solvent", 0.0), ("2%", 0.02), ("20%", 0.2), ("30%", 0.3)] {
            // Built only when the bench runs, not when a filter skips it.
            let mut sim = None;
            group.bench_function(format!("{name}/{threads} threads"), |b| {
                let sim = sim.get_or_insert_with(|| {
                    let mut sim = filled_discs::suspension(40.0, 3.0, phi, threads).expect("sim");
                    sim.run(100).expect("equilibration");
                    sim
                });
                b.iter(|| black_box(&mut *sim).run(SUSPENSION_STEPS).expect("run"))
            });
        }
    }
    group.finish();
}

criterion_group!(step, benches);
criterion_group!(suspension_step, suspensions);
criterion_main!(step, suspension_step);
