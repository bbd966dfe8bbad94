//! Shardlow's splitting (`integrate::Shardlow`, the step's pairwise stage): the temperature
//! where velocity Verlet drifts, the impulses' virial against one pair's momentum change,
//! momentum conservation, the pairs within a body left out, and bit-identical trajectories at
//! any thread count, sheared or not.
//! (The S1 update of one pair is tested in `thermostat`'s unit tests; restarts in
//! `checkpoint`.)

use dpd::prelude::*;
use dpd::rng::NoiseStream;
use glam::DVec2;

type Fluid<S, I> = Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, I>;

/// The paper's 2D solvent (n = 9, sigma = 3, kT = 1, s = 1/2, a = 57.23/9) in a box of 8.
fn solvent<I: Integrator>(integrator: I, dt: f64) -> Fluid<D2, I> {
    let b = PeriodicBox::<D2>::cubic(8.0).expect("box");
    let weight = PowerLaw::new(0.5).expect("weight");
    Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 9.0, 1.0, 3).expect("particles"))
        .pair_force(SoftRepulsion::new(57.23 / 9.0, 1.0).expect("force"))
        .thermostat(
            DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, weight).expect("thermostat"),
        )
        .integrator(integrator)
        .time_step(dt)
        .seed(8)
        .build()
        .expect("simulation")
}

/// The mean kinetic temperature over 2000 steps after 300, sampled every 5, and its
/// block-averaged standard error.
fn temperature<I: Integrator>(mut sim: Fluid<D2, I>) -> (f64, f64) {
    sim.run(300).expect("equilibration");
    let mut kt = TimeSeries::new();
    for _ in 0..400 {
        sim.run(5).expect("run");
        kt.push(sim.kinetic_temperature());
    }
    let average = kt.block_average().expect("block average");
    (average.mean, average.standard_error)
}

/// At dt = 0.04, four times the paper's step, velocity Verlet heats the paper's solvent by
/// 14% (docs/validation.md), while the splitting keeps kT = 1. Its remaining bias is that of
/// the conservative force's integration, below 0.5% here (the `splitting` example's 2D rows);
/// the band is that plus four standard errors (about 0.003 each, from the block average).
#[test]
fn shardlow_keeps_the_temperature_where_velocity_verlet_drifts() {
    let (verlet, verlet_error) = temperature(solvent(VelocityVerlet::new(), 0.04));
    let (split, split_error) = temperature(solvent(Shardlow, 0.04));
    assert!(
        verlet - 1.0 > 0.1 + 4.0 * verlet_error,
        "velocity Verlet: kT = {verlet} +- {verlet_error}"
    );
    assert!(
        (split - 1.0).abs() < 0.005 + 4.0 * split_error,
        "Shardlow: kT = {split} +- {split_error}"
    );
}

/// One step of two particles under the thermostat alone: the pressure tensor's dissipative and
/// random parts are `r_ij (x) e_ij` (at the step's start) times the impulses on `i` over `dt`,
/// read off the change of `i`'s velocity and the pair's noise, and the impulses on the two are
/// opposite.
#[test]
fn one_pairs_impulses_give_its_virial_and_conserve_momentum() {
    let b = PeriodicBox::<D2>::cubic(4.0).expect("box");
    let (r0, v0) = (
        [DVec2::new(1.0, 1.0), DVec2::new(1.5, 1.2)],
        [DVec2::new(0.3, -0.1), DVec2::new(-0.4, 0.2)],
    );
    let dt = 0.05;
    let thermostat = DpdThermostat::from_gamma_and_temperature(
        4.5,
        1.0,
        1.0,
        PowerLaw::new(0.5).expect("weight"),
    )
    .expect("thermostat");
    let mut sim = Simulation::builder(b)
        .particles(ParticleSet {
            positions: r0.to_vec(),
            velocities: v0.to_vec(),
            species: vec![0, 1],
        })
        .thermostat(thermostat)
        .integrator(Shardlow)
        .species_masses(vec![1.0, 2.0])
        .time_step(dt)
        .seed(4)
        .build()
        .expect("simulation");
    let pressure = sim.step_with_pressure().expect("step");
    let c = sim.checkpoint();
    let (r, v) = (&c.particles.positions, &c.particles.velocities);
    // The impulse acts first, at the starting positions; then the drift at the new velocities
    // (no force but the thermostat's).
    let separation = r0[0] - r0[1];
    assert!((r[0] - r0[0] - v[0] * dt).length() < 1e-14, "drift of 0");
    assert!((r[1] - r0[1] - v[1] * dt).length() < 1e-14, "drift of 1");
    let distance = separation.length();
    let e = separation / distance;
    let impulse = v[0] - v0[0];
    assert!((impulse.perp_dot(e)).abs() < 1e-14, "along e_ij");
    assert!(
        (impulse + (v[1] - v0[1]) * 2.0).length() < 1e-14,
        "momentum"
    );
    let noise = NoiseStream::new(4).at_step(1, dt).pair(0, 1);
    let random = thermostat.pair_force((0, 0), distance, 0.0, noise).random * dt;
    let total = impulse.dot(e);
    let volume = b.volume();
    let expected = |p: f64| glam::DMat2::from_cols(separation * e.x, separation * e.y) * (p / dt);
    let close = |a: glam::DMat2, b: glam::DMat2| (a - b).abs_diff_eq(glam::DMat2::ZERO, 1e-5);
    assert!(close(pressure.random * volume, expected(random)));
    assert!(close(
        pressure.dissipative * volume,
        expected(total - random)
    ));
}

/// The two-species mixture (masses 1 and 2) on `threads` threads, sheared at `shear_rate`.
fn fluid<S: Space>(threads: usize, skin: f64, shear_rate: f64) -> Fluid<S, Shardlow> {
    let edge = if S::DIM == 2 { 14.0 } else { 7.0 };
    let builder = crate::common::two_species_mixture::<S>(edge, 4.0)
        .integrator(Shardlow)
        .time_step(0.03)
        .neighbor_skin(skin)
        .threads(threads);
    let builder = if shear_rate == 0.0 {
        builder
    } else {
        builder.shear_rate(shear_rate)
    };
    builder.build().expect("simulation")
}

/// The total momentum stays where it started, to round-off, through the pairwise updates.
#[test]
fn momentum_is_conserved() {
    let mut sim = fluid::<D3>(1, 0.3, 0.0);
    let before = sim.momentum();
    sim.run(200).expect("run");
    let drift = (sim.momentum() - before).length();
    assert!(drift < 1e-10, "momentum drift {drift}");
}

/// The hash after 150 steps (every seventh with the pressure) of [`fluid`].
fn hash_after<S: Space>(threads: usize, skin: f64, shear_rate: f64) -> u64 {
    let mut sim = fluid::<S>(threads, skin, shear_rate);
    for step in 0..150 {
        if step % 7 == 0 {
            sim.step_with_pressure().expect("step");
        } else {
            sim.step().expect("step");
        }
    }
    sim.state_hash()
}

fn same_at_every_thread_count<S: Space>() {
    for shear_rate in [0.0, 0.4] {
        for skin in [0.0, 0.3] {
            let reference = hash_after::<S>(1, skin, shear_rate);
            for threads in [2, 3, 4] {
                assert_eq!(
                    hash_after::<S>(threads, skin, shear_rate),
                    reference,
                    "{threads} threads, skin {skin}, shear rate {shear_rate}"
                );
            }
        }
    }
}

#[test]
fn two_dimensions_bit_identical_at_any_thread_count() {
    same_at_every_thread_count::<D2>();
}

#[test]
fn three_dimensions_bit_identical_at_any_thread_count() {
    same_at_every_thread_count::<D3>();
}

/// One disc of four constituents and nothing else: with the pairs within bodies left out, the
/// splitting has no pair to update, so it moves the disc exactly as velocity Verlet without a
/// thermostat; with them in, it does not.
#[test]
fn pairs_within_a_body_are_left_out_when_asked() {
    use dpd::body::{BodySet, BodyShape, BodyState};
    let b = PeriodicBox::<D2>::cubic(6.0).expect("box");
    let shape = BodyShape::<D2>::disc(4, 0.4).expect("disc");
    let centre = DVec2::splat(3.0);
    let sites: Vec<DVec2> = shape.sites().iter().map(|&s| s + centre).collect();
    let bodies = BodySet {
        shapes: vec![shape],
        bodies: vec![BodyState::<D2> {
            shape: 0,
            position: centre,
            orientation: D2::identity_rotation(),
            velocity: DVec2::new(0.3, -0.2),
            angular_momentum: 0.7,
            constituents: vec![0, 1, 2, 3],
        }],
    };
    let set = ParticleSet {
        positions: sites,
        velocities: vec![
            DVec2::new(0.5, 0.0),
            DVec2::new(-0.2, 0.4),
            DVec2::new(0.1, -0.6),
            DVec2::new(-0.3, 0.1),
        ],
        species: vec![0; 4],
    };
    let builder = Simulation::builder(b)
        .particles(set)
        .bodies(bodies)
        .pair_force(SoftRepulsion::new(25.0, 1.0).expect("force"))
        .time_step(0.001)
        .seed(3);
    let thermostat = crate::common::groot_warren_thermostat(0.5);
    let hash = |within: bool, split: bool| {
        let builder = builder.clone().interactions_within_bodies(within);
        if split {
            let mut sim = builder
                .thermostat(thermostat)
                .integrator(Shardlow)
                .build()
                .expect("simulation");
            sim.run(100).expect("run");
            sim.state_hash()
        } else {
            let mut sim = builder.build().expect("simulation");
            sim.run(100).expect("run");
            sim.state_hash()
        }
    };
    assert_eq!(hash(false, true), hash(false, false));
    assert_ne!(hash(true, true), hash(true, false));
}
