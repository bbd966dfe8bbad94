//! No allocation per step: after a warm-up (buffers grow to their working size during the first
//! rebuilds), stepping a simulation must not touch the heap. Counted with a global allocator
//! that tallies every allocation of this test binary, on every thread.
#![expect(
    unsafe_code,
    reason = "a counting global allocator must implement the unsafe GlobalAlloc trait"
)]

#[path = "it/common/mod.rs"]
mod common;

use dpd::body::{BodyShape, Coupling};
use dpd::prelude::*;
use glam::DVec2;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call to the system allocator unchanged, only counting.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// A small fluid on `threads` threads, after 300 warm-up steps.
fn warmed_up<S: Space>(
    edge: f64,
    density: f64,
    skin: f64,
    threads: usize,
) -> Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet> {
    warmed_up_with(
        VelocityVerlet::groot_warren(0.65).expect("lambda"),
        edge,
        density,
        skin,
        threads,
    )
}

/// [`warmed_up`] with `integrator`.
fn warmed_up_with<S: Space, I: Integrator>(
    integrator: I,
    edge: f64,
    density: f64,
    skin: f64,
    threads: usize,
) -> Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, I> {
    let b = PeriodicBox::<S>::cubic(edge).expect("box");
    let mut sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, density, 1.0, 5).expect("particles"))
        .pair_force(SoftRepulsion::new(25.0, 1.0).expect("force"))
        .thermostat(common::groot_warren_thermostat(0.5))
        .integrator(integrator)
        .time_step(0.02)
        .neighbor_skin(skin)
        .threads(threads)
        .build()
        .expect("simulation");
    sim.run(300).expect("warm-up");
    sim
}

/// The allocations `work` makes, on any thread.
fn allocations(work: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    work();
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

/// The allocations of 200 steps of `sim`, every tenth with the pressure.
fn allocations_of_200_steps<S: Space, I: Integrator, B: dpd::body::Tether>(
    sim: &mut Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, I, B>,
) -> usize {
    allocations(|| {
        for step in 0..200 {
            if step % 10 == 0 {
                sim.step_with_pressure().expect("step");
            } else {
                sim.step().expect("step");
            }
        }
    })
}

/// Allocations made by 200 steps (every tenth with the pressure) on one thread.
fn allocations_per_run<S: Space>(edge: f64, density: f64, skin: f64) -> usize {
    let mut sim = warmed_up::<S>(edge, density, skin, 1);
    allocations_of_200_steps(&mut sim)
}

/// A suspension of `shape` colloids at density 4 on `threads` threads, after 300 warm-up steps.
fn warmed_up_suspension<S: Space>(
    edge: f64,
    shape: BodyShape<S>,
    coupling: Coupling,
    within: bool,
    threads: usize,
) -> Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet> {
    let b = PeriodicBox::<S>::cubic(edge).expect("box");
    let suspension = dpd::body::Suspension::builder(b, shape, 4.0)
        .volume_fraction(0.2)
        .cutoff(1.0)
        .seed(2)
        .build()
        .expect("suspension");
    let mut sim = Simulation::builder(b)
        .particles(suspension.particles)
        .bodies(suspension.bodies)
        .coupling(coupling)
        .interactions_within_bodies(within)
        .pair_force(SoftRepulsion::new(25.0, 1.0).expect("force"))
        .thermostat(common::groot_warren_thermostat(0.5))
        .time_step(0.01)
        .threads(threads)
        .build()
        .expect("simulation");
    sim.run(300).expect("warm-up");
    sim
}

/// Allocations made by 200 steps (every tenth with the pressure) of a suspension of `shape`
/// colloids on one thread, after 300 warm-up steps.
fn suspension_allocations<S: Space>(
    edge: f64,
    shape: BodyShape<S>,
    coupling: Coupling,
    within: bool,
) -> usize {
    allocations_of_200_steps(&mut warmed_up_suspension(edge, shape, coupling, within, 1))
}

/// Allocations made by 200 steps of a fluid observed by a Green-Kubo estimator sampling every
/// step (the pressure and `eta_D` each step), after it has taken its first samples (which make
/// its cell list) and within one block (closing a block records it, once per block).
fn green_kubo_allocations<S: Space>(edge: f64, density: f64) -> usize {
    let mut sim = warmed_up::<S>(edge, density, 0.0, 1);
    let mut gk = dpd::observe::GreenKubo::new(1, 50, 10_000).expect("estimator");
    sim.run_observed(20, &mut gk).expect("first samples");
    allocations(|| sim.run_observed(200, &mut gk).expect("run"))
}

// One test function, so that no other test allocates while the counter is read.
#[test]
fn stepping_does_not_allocate() {
    for skin in [0.0, 0.3] {
        assert_eq!(
            allocations_per_run::<D2>(12.0, 4.0, skin),
            0,
            "2D, skin {skin}"
        );
        assert_eq!(
            allocations_per_run::<D3>(6.0, 3.0, skin),
            0,
            "3D, skin {skin}"
        );
    }
    // Shardlow's splitting updates the velocities pair by pair in place, its colours found
    // once in a periodic box (and again only when the grid changes); on two threads as the
    // pair loop above
    // (the pool's jobs once per call of `run`, nothing per colour or per pair).
    for skin in [0.0, 0.3] {
        let mut sim = warmed_up_with::<D2, _>(Shardlow, 12.0, 4.0, skin, 1);
        assert_eq!(
            allocations_of_200_steps(&mut sim),
            0,
            "Shardlow, skin {skin}"
        );
        let mut sim = warmed_up_with::<D2, _>(Shardlow, 40.0, 4.0, skin, 2);
        let short = allocations(|| sim.run(10).expect("run"));
        let long = allocations(|| sim.run(1000).expect("run"));
        assert!(
            short > 0 && long <= short + 10,
            "Shardlow, skin {skin}: {short} allocations in 10 steps, {long} in 1000"
        );
    }
    // Sheared, the cells are coloured again at every list build, in place.
    let b = PeriodicBox::<D2>::cubic(12.0).expect("box");
    let mut sheared = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 4.0, 1.0, 5).expect("particles"))
        .pair_force(SoftRepulsion::new(25.0, 1.0).expect("force"))
        .thermostat(common::groot_warren_thermostat(0.5))
        .integrator(Shardlow)
        .time_step(0.02)
        .neighbor_skin(0.3)
        .threads(1)
        .shear_rate(0.5)
        .build()
        .expect("simulation");
    sheared.run(300).expect("warm-up");
    let builds = sheared.neighbor_builds();
    assert_eq!(
        allocations_of_200_steps(&mut sheared),
        0,
        "Shardlow, sheared"
    );
    assert!(
        sheared.neighbor_builds() > builds + 10,
        "the list is rebuilt"
    );
    // The body stages (kicks, drift, free rotation, coupling, the pairs within a body taken
    // out) work in place too.
    for coupling in [Coupling::Paper, Coupling::Reaction] {
        for within in [true, false] {
            let disc = BodyShape::<D2>::paper_disc(4, 4.0).expect("disc");
            let cube = BodyShape::<D3>::cube(0.15, false).expect("cube");
            assert_eq!(
                suspension_allocations::<D2>(12.0, disc, coupling, within),
                0,
                "2D suspension, {coupling:?}, pairs within bodies {within}"
            );
            assert_eq!(
                suspension_allocations::<D3>(6.0, cube, coupling, within),
                0,
                "3D suspension, {coupling:?}, pairs within bodies {within}"
            );
        }
    }
    // The Green-Kubo estimator samples in place: no allocation per sample.
    assert_eq!(green_kubo_allocations::<D2>(12.0, 4.0), 0, "2D Green-Kubo");
    assert_eq!(green_kubo_allocations::<D3>(6.0, 3.0), 0, "3D Green-Kubo");
    // On several threads a run starts the pool's threads spinning for work, which allocates
    // their jobs once per call of `run`. Beyond that, a segment's buffers (force sums, spills,
    // candidates, neighbor list and its offsets: 5) may grow when the balance moves the cut
    // between the threads; a segment is never more than 1.5 times an equal share, so each
    // buffer doubles at most once: 10 allocations in all for two segments, however long the
    // run. One allocation per step would be 1000.
    for skin in [0.0, 0.3] {
        let mut sim = warmed_up::<D2>(40.0, 4.0, skin, 2);
        let short = allocations(|| sim.run(10).expect("run"));
        let long = allocations(|| sim.run(1000).expect("run"));
        assert!(
            short > 0 && long <= short + 10,
            "skin {skin}: {short} allocations in 10 steps, {long} in 1000"
        );
    }
    // The coupling shared among two threads (55 filled discs of 13 sites, more than two of its
    // least shares of bodies and constituents) allocates nothing either.
    let sites: Vec<DVec2> = (-2..=2)
        .flat_map(|i| (-2..=2).map(move |j| 0.5 * DVec2::new(i as f64, j as f64)))
        .filter(|s| s.length() <= 1.0)
        .collect();
    let disc = BodyShape::<D2>::from_sites(sites).expect("filled disc");
    let mut sim = warmed_up_suspension(30.0, disc, Coupling::Reaction, true, 2);
    assert_eq!(sim.bodies().len(), 55);
    let short = allocations(|| sim.run(10).expect("run"));
    let long = allocations(|| sim.run(1000).expect("run"));
    assert!(
        short > 0 && long <= short + 10,
        "suspension: {short} allocations in 10 steps, {long} in 1000"
    );
}
