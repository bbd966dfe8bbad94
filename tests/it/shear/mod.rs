//! Simulations under Lees-Edwards shear: exactness (rate zero is the periodic run, the same
//! bits at any thread count, any skin and across restarts), the dissipative force across the
//! sheared boundary, and the physics of the steady flow (linear profile, peculiar temperature,
//! momentum).

use crate::common;
mod lees_edwards;

use dpd::body::{BodyShape, Coupling, Suspension};
use dpd::observe::{TimeSeries, VelocityProfile};
use dpd::prelude::*;
use dpd::simulation::Checkpoint;
use glam::DVec2;

/// The paper's 2D solvent (n = 3, a = 25, sigma = 3 so gamma = 4.5, kT = 1, s = 1/2) or the
/// Groot-Warren 3D one in a box of `edge`, sheared at `rate` through the builder (`None`: not
/// at all), with the Groot-Warren integrator so that the predicted velocities cross the
/// boundary too.
fn fluid<S: Space>(
    edge: f64,
    rate: Option<f64>,
    skin: Option<f64>,
    threads: usize,
) -> DpdSimulation<S> {
    let b = PeriodicBox::<S>::cubic(edge).expect("box");
    let builder = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 5).expect("particles"))
        .pair_force(SoftRepulsion::new(25.0, 1.0).expect("force"))
        .thermostat(common::groot_warren_thermostat(0.5))
        .integrator(VelocityVerlet::groot_warren(0.65).expect("lambda"))
        .time_step(0.02)
        .seed(11)
        .threads(threads);
    let builder = match rate {
        Some(rate) => builder.shear_rate(rate),
        None => builder,
    };
    match skin {
        Some(skin) => builder.neighbor_skin(skin),
        None => builder,
    }
    .build()
    .expect("simulation")
}

fn hash_after<S: Space>(mut sim: DpdSimulation<S>, steps: u64) -> u64 {
    for step in 0..steps {
        if step % 5 == 0 {
            sim.step_with_pressure().expect("step");
        } else {
            sim.step().expect("step");
        }
    }
    sim.state_hash()
}

#[test]
fn zero_shear_rate_is_the_periodic_run_bit_for_bit() {
    let periodic = hash_after(fluid::<D2>(8.0, None, None, 1), 200);
    assert_eq!(
        hash_after(fluid::<D2>(8.0, Some(0.0), None, 1), 200),
        periodic
    );
    let periodic = hash_after(fluid::<D3>(5.0, None, None, 1), 100);
    assert_eq!(
        hash_after(fluid::<D3>(5.0, Some(0.0), None, 1), 100),
        periodic
    );
}

/// The Verlet list under shear (rebuilt on displacement or on the offset's growth, with the
/// pairs across the boundary listed for the offsets to come) must give the same forces as the
/// cells binned afresh at every step (no skin). A high rate (the boundary slides by 0.1 to 0.2
/// per step) makes the offset's growth the reason for most rebuilds. The same bits at 1, 2
/// and 3 threads.
fn same_bits_at_any_skin_and_thread_count<S: Space>(edge: f64, rate: f64, steps: u64) {
    let reference = hash_after(fluid::<S>(edge, Some(rate), Some(0.0), 1), steps);
    for skin in [None, Some(0.3), Some(0.6)] {
        for threads in [1, 2, 3] {
            let sim = fluid::<S>(edge, Some(rate), skin, threads);
            assert_eq!(
                hash_after(sim, steps),
                reference,
                "skin {skin:?}, {threads} threads"
            );
        }
    }
    // And the shear does change the run.
    assert_ne!(
        hash_after(fluid::<S>(edge, None, Some(0.0), 1), steps),
        reference
    );
}

#[test]
fn sheared_2d_bit_identical_at_any_skin_and_thread_count() {
    same_bits_at_any_skin_and_thread_count::<D2>(10.0, 1.0, 300);
}

#[test]
fn sheared_3d_bit_identical_at_any_skin_and_thread_count() {
    same_bits_at_any_skin_and_thread_count::<D3>(6.0, -1.0, 150);
}

/// A restart from a checkpoint, in memory and through a file, continues bit for bit: the
/// offset is part of it.
#[test]
fn sheared_run_restarts_bit_for_bit() {
    let mut sim = fluid::<D2>(8.0, Some(0.7), None, 1);
    sim.run(137).expect("run");
    let saved = sim.checkpoint();
    let dir = tempfile::tempdir().expect("dir");
    let path = dir.path().join("sheared.chk");
    sim.save_checkpoint(&path).expect("save");
    sim.run(150).expect("run");
    let expected = sim.state_hash();
    let offset = sim.periodic_box().shear_offset();

    let mut resumed = SimulationBuilder::from_checkpoint(saved)
        .build()
        .expect("resume");
    resumed.run(150).expect("run");
    assert_eq!(resumed.state_hash(), expected);
    assert_eq!(
        resumed.periodic_box().shear_offset().to_bits(),
        offset.to_bits()
    );

    let loaded: Checkpoint<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet> =
        Checkpoint::load(&path).expect("load");
    let mut from_file = SimulationBuilder::from_checkpoint(loaded)
        .build()
        .expect("resume");
    from_file.run(150).expect("run");
    assert_eq!(from_file.state_hash(), expected);
}

/// Two particles across the top/bottom boundary feel exactly the forces of the same pair
/// inside the box, with the same separation and the same velocities relative to the flow:
/// the dissipative force sees the partner's image moving `gamma_dot L_y` faster. Checked at a
/// non-zero offset, with the same ids, seed and step (so the same random force), with values
/// that are exact in binary so that both separations are the same bits.
#[test]
fn dissipative_force_across_the_boundary_sees_the_velocity_jump() {
    let (edge, rate) = (8.0, 0.5);
    let mut sheared = PeriodicBox::<D2>::cubic(edge)
        .expect("box")
        .with_shear_rate(rate)
        .expect("shear");
    sheared.advance_shear(0.375); // offset 1.5
    let offset = sheared.shear_offset();
    assert_eq!(offset, 1.5);
    let forces = |positions: [DVec2; 2], flow_relative: [DVec2; 2]| {
        let velocities =
            [0, 1].map(|k| flow_relative[k] + sheared.streaming_velocity(positions[k]));
        let set = ParticleSet {
            positions: positions.to_vec(),
            velocities: velocities.to_vec(),
            species: vec![0, 0],
        };
        let sim = Simulation::builder(sheared)
            .particles(set)
            .pair_force(SoftRepulsion::new(25.0, 1.0).expect("force"))
            .thermostat(common::groot_warren_thermostat(0.5))
            .time_step(0.01)
            .seed(3)
            .build()
            .expect("simulation");
        let p = sim.particles();
        [0, 1].map(|id| p.forces()[p.slot_of_id()[id] as usize])
    };
    let w = [DVec2::new(0.75, -0.5), DVec2::new(-1.25, 0.25)];
    // Particle 1 sits 0.375 above particle 0 through the top, 0.25 ahead of it in x: its
    // image is at (x_1 + offset, y_1 + L).
    let across = forces([DVec2::new(3.0, 7.875), DVec2::new(3.25 - offset, 0.25)], w);
    let inside = forces([DVec2::new(3.0, 3.875), DVec2::new(3.25, 4.25)], w);
    assert_eq!(across, inside);
    assert!(across[0].length() > 1.0, "the pair interacts: {across:?}");
}

/// The steady simple shear of the paper's 2D solvent: mean x velocity linear in y with slope
/// gamma_dot (bins of y across the gap), the temperature of the peculiar velocities at kT, momentum along y conserved to
/// round-off and along x changed only in whole jumps `m gamma_dot L_y` by particles crossing
/// the sheared boundary (pair forces conserve it, a crossing changes one velocity by that
/// much).
#[test]
fn steady_shear_profile_temperature_and_momentum() {
    let (edge, rate, bins) = (8.0, 0.2, 4);
    let b = PeriodicBox::<D2>::cubic(edge).expect("box");
    let mut sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 9).expect("particles"))
        .pair_force(SoftRepulsion::new(25.0, 1.0).expect("force"))
        .thermostat(common::groot_warren_thermostat(0.5))
        .time_step(0.01)
        .seed(2)
        .shear_rate(rate)
        .build()
        .expect("simulation");
    let jump = sim.periodic_box().velocity_jump();
    let p0 = sim.particle_momentum();
    sim.run(500).expect("equilibrate");
    let mut kt = TimeSeries::new();
    let mut profile = VelocityProfile::new(bins).expect("profile");
    // 600 time units: the slowest shear mode of the box relaxes in L^2 / (4 pi^2 nu) = 3.
    for _ in 0..3000 {
        sim.run(20).expect("run");
        kt.push(sim.kinetic_temperature());
        profile.sample(&sim).expect("sample");
        // Momentum: y to round-off; x in whole jumps.
        let dp = sim.particle_momentum() - p0;
        assert!(dp.y.abs() < 1e-9, "p_y drifted by {}", dp.y);
        let jumps = dp.x / jump;
        assert!(
            (jumps - jumps.round()).abs() < 1e-9,
            "p_x changed by {jumps} jumps"
        );
    }
    // kT of the peculiar velocities: within 4 block-averaged standard errors of 1 plus the
    // O(dt^2) bias of the Groot-Warren integrator at dt = 0.01 (below 0.5%).
    let t = kt.block_average().expect("blocks");
    assert!(
        (t.mean - 1.0).abs() < 0.005 + 4.0 * t.standard_error,
        "kT = {} +- {}",
        t.mean,
        t.standard_error
    );
    // Each slab's mean of `v_x - u(y)`, less that of all particles (a uniform drift along x
    // is a steady state of the sheared box as well, and it follows the mean y of the particles,
    // which diffuses slowly), is zero within 4 standard errors: the flow is linear with slope
    // gamma_dot.
    for (y, deviation) in profile.deviations().expect("blocks") {
        assert!(
            deviation.value.abs() < 4.0 * deviation.standard_error,
            "slab at y = {y}: {deviation:?} off the linear profile"
        );
    }
}

/// Colloids under shear: bodies and their sites cross the sheared boundary (the tethers take
/// the sheared minimum image, the centres the velocity jump), the springs stay short, the
/// bodies' peculiar temperature is kT, and the run is the same at 1 and 2 threads.
#[test]
fn slow_bodies_cross_the_sheared_boundary() {
    let run = |threads: usize| {
        let b = PeriodicBox::<D2>::cubic(10.0).expect("box");
        let disc = BodyShape::<D2>::paper_disc(4, 9.0).expect("disc");
        let suspension = Suspension::builder(b, disc, 9.0)
            .volume_fraction(0.15)
            .cutoff(1.0)
            .seed(4)
            .build()
            .expect("suspension");
        let mut sim = Simulation::builder(b)
            .particles(suspension.particles)
            .bodies(suspension.bodies)
            .coupling(Coupling::Reaction)
            .pair_force(SoftRepulsion::new(57.23, 1.0).expect("force"))
            .thermostat(common::groot_warren_thermostat(0.5))
            .time_step(0.002)
            .seed(8)
            .threads(threads)
            .shear_rate(0.5)
            .build()
            .expect("simulation");
        let mut crossings = 0;
        let mut body_kt = TimeSeries::new();
        let mut last: Vec<f64> = sim.bodies().positions().iter().map(|r| r.y).collect();
        let mut longest: f64 = 0.0;
        for _ in 0..400 {
            sim.run(25).expect("run");
            for (y, r) in last.iter_mut().zip(sim.bodies().positions()) {
                crossings += usize::from((*y - r.y).abs() > 5.0);
                *y = r.y;
            }
            body_kt.push(sim.body_translational_temperature().expect("bodies"));
            longest = sim
                .tether_extensions()
                .map(|d| d.length())
                .fold(longest, f64::max);
        }
        (sim.state_hash(), crossings, body_kt, longest)
    };
    let (hash, crossings, body_kt, longest) = run(1);
    assert!(crossings > 0, "no body crossed the boundary");
    // d kT / H = 2 / 3000 is the mean squared extension: 0.026 rms per constituent; a tether
    // that took the wrong image would be a box edge long.
    assert!(longest < 0.2, "a tether stretched to {longest}");
    let t = body_kt.block_average().expect("blocks");
    assert!(
        (t.mean - 1.0).abs() < 4.0 * t.standard_error,
        "bodies' kT = {} +- {}",
        t.mean,
        t.standard_error
    );
    assert_eq!(run(2).0, hash);
}
