//! Helpers shared by the integration tests.

use dpd::prelude::*;
use proptest::prelude::ProptestConfig;
use proptest::test_runner::RngSeed;

/// A proptest configuration with `cases` cases, a fixed seed (reproducible runs) and no
/// regression files.
#[allow(dead_code, reason = "each test crate uses the helpers it needs")]
pub fn config(cases: u32, seed: u64) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        ..ProptestConfig::default()
    }
}

/// Groot and Warren's thermostat: gamma = 4.5, kT = 1, rc = 1, with `w_D = (1 - r)^s`.
#[allow(dead_code, reason = "each test crate uses the helpers it needs")]
pub fn groot_warren_thermostat(s: f64) -> DpdThermostat<PowerLaw> {
    DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(s).expect("w"))
        .expect("thermostat")
}

/// A small fluid of two species (every third particle is species 1; a = 25 within a species, 30
/// between), gamma = 4.5, kT = 1, s = 1/2, dt = 0.03, its positions and noise from `seed`.
#[allow(dead_code, reason = "each test crate uses the helpers it needs")]
pub fn two_species_fluid<S: Space>(
    edge: f64,
    seed: u64,
) -> Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet> {
    let b = PeriodicBox::<S>::cubic(edge).expect("box");
    let mut set = ParticleSet::random_fluid(&b, 3.0, 1.0, seed).expect("particles");
    for (k, species) in set.species.iter_mut().enumerate() {
        *species = u32::from(k % 3 == 0);
    }
    let table = SpeciesPairTable::from_rows(vec![vec![25.0, 30.0], vec![30.0, 25.0]]).expect("a");
    Simulation::builder(b)
        .particles(set)
        .pair_force(SoftRepulsion::per_species(table, 1.0).expect("force"))
        .thermostat(groot_warren_thermostat(0.5))
        .time_step(0.03)
        .seed(seed)
        .build()
        .expect("simulation")
}

/// The two-species mixture of the determinism tests, without integrator and time step: every
/// third particle is species 1 (mass 2), `a` = 25, 35 and 20 for the pairs 00, 01 and 11,
/// Groot and Warren's thermostat (s = 1/2), positions from seed 31 and the noise from seed 77.
#[allow(dead_code, reason = "each test crate uses the helpers it needs")]
pub fn two_species_mixture<S: Space>(
    edge: f64,
    density: f64,
) -> SimulationBuilder<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet> {
    let b = PeriodicBox::<S>::cubic(edge).expect("box");
    let mut set = ParticleSet::random_fluid(&b, density, 1.0, 31).expect("particles");
    for (k, species) in set.species.iter_mut().enumerate() {
        *species = (k % 3 == 0) as u32;
    }
    let table =
        SpeciesPairTable::from_rows(vec![vec![25.0, 35.0], vec![35.0, 20.0]]).expect("table");
    Simulation::builder(b)
        .particles(set)
        .pair_force(SoftRepulsion::per_species(table, 1.0).expect("force"))
        .thermostat(groot_warren_thermostat(0.5))
        .species_masses(vec![1.0, 2.0])
        .seed(77)
}
