//! Every invalid input gets its typed `dpd::Error`, and no input makes the builder or a short
//! run panic.
//!
//! Tests that involve a dimension are written once, generic over `S: Space`, and instantiated
//! for `D2` and `D3` by `dimension_tests!` at the bottom. Proptest runs use a fixed seed and
//! no failure-persistence files.

use crate::common;
mod fuzz;
use common::config;
use dpd::neighbor::CellList;
use dpd::prelude::*;
use proptest::prelude::*;

/// Non-positive or non-finite values: every one must be rejected where a positive finite
/// value is required.
const NOT_POSITIVE: [f64; 7] = [
    0.0,
    -0.0,
    -1.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    -f64::MIN_POSITIVE,
];

/// Whether `result` is `Err(NotPositive)` for `name` with exactly `value` (NaN matches NaN).
fn is_not_positive<T>(result: Result<T, Error>, name: &str, value: f64) -> bool {
    match result {
        Err(Error::NotPositive { name: n, value: v }) => {
            n == name && (v.to_bits() == value.to_bits() || (v.is_nan() && value.is_nan()))
        }
        _ => false,
    }
}

fn weight() -> PowerLaw {
    PowerLaw::new(2.0).unwrap()
}

/// Four particles inside a box of edge `edge` (fractions of the edge), at rest.
fn few_particles<S: Space>(edge: f64) -> ParticleSet<S> {
    let positions = [0.1, 0.35, 0.6, 0.85]
        .iter()
        .map(|f| {
            let mut p = S::splat(0.5 * edge);
            p[0] = f * edge;
            p
        })
        .collect();
    ParticleSet::at_rest(positions)
}

// ---------------------------------------------------------------------------------------------
// parameters
// ---------------------------------------------------------------------------------------------

#[test]
fn scalar_parameters_must_be_positive_and_finite() {
    for bad in NOT_POSITIVE {
        let w = weight();
        assert!(
            is_not_positive(PowerLaw::new(bad), "weight exponent s", bad),
            "s = {bad}"
        );
        assert!(is_not_positive(
            SoftRepulsion::new(25.0, bad),
            "cutoff rc",
            bad
        ));
        let table = SpeciesPairTable::from_rows(vec![vec![1.0]]).unwrap();
        assert!(is_not_positive(
            SoftRepulsion::per_species(table, bad),
            "cutoff rc",
            bad
        ));
        // The thermostat: gamma, kT, sigma and its cutoff, through all three constructors.
        let t = DpdThermostat::from_gamma_and_temperature;
        assert!(is_not_positive(t(bad, 1.0, 1.0, w), "friction gamma", bad));
        assert!(is_not_positive(t(4.5, bad, 1.0, w), "temperature kT", bad));
        assert!(is_not_positive(t(4.5, 1.0, bad, w), "cutoff rc", bad));
        let t = DpdThermostat::from_sigma_and_temperature;
        assert!(is_not_positive(
            t(bad, 1.0, 1.0, w),
            "noise amplitude sigma",
            bad
        ));
        assert!(is_not_positive(t(3.0, bad, 1.0, w), "temperature kT", bad));
        assert!(is_not_positive(t(3.0, 1.0, bad, w), "cutoff rc", bad));
        let t = DpdThermostat::from_gamma_and_sigma;
        assert!(is_not_positive(t(bad, 3.0, 1.0, w), "friction gamma", bad));
        assert!(is_not_positive(
            t(4.5, bad, 1.0, w),
            "noise amplitude sigma",
            bad
        ));
        assert!(is_not_positive(t(4.5, 3.0, bad, w), "cutoff rc", bad));
    }
    // The repulsion may be zero or negative, but not infinite or NaN.
    assert!(SoftRepulsion::new(0.0, 1.0).is_ok());
    assert!(SoftRepulsion::new(-5.0, 1.0).is_ok());
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            SoftRepulsion::new(bad, 1.0),
            Err(Error::NotFinite {
                name: "repulsion a",
                ..
            })
        ));
    }
}

#[test]
fn groot_warren_lambda_must_lie_in_the_unit_interval() {
    for good in [0.0, 0.5, 0.65, 1.0] {
        assert_eq!(VelocityVerlet::groot_warren(good).unwrap().lambda(), good);
    }
    for bad in [-1e-12, -1.0, 1.0f64.next_up(), 2.0, f64::NAN, f64::INFINITY] {
        match VelocityVerlet::groot_warren(bad) {
            Err(Error::OutOfRange { name, value, range }) => {
                assert_eq!(name, "Groot-Warren lambda");
                assert!(value.to_bits() == bad.to_bits() || value.is_nan());
                assert_eq!(range, "[0, 1]");
            }
            other => panic!("lambda = {bad}: {other:?}"),
        }
    }
}

#[test]
fn error_messages_name_the_quantity() {
    let b = PeriodicBox::<D2>::cubic(5.0).unwrap();
    let dt = Simulation::builder(b)
        .particles(few_particles(5.0))
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .time_step(-0.01)
        .build()
        .unwrap_err()
        .to_string();
    assert!(dt.contains("time step") && dt.contains("-0.01"), "{dt}");
    let kt = DpdThermostat::from_gamma_and_temperature(4.5, 0.0, 1.0, weight())
        .unwrap_err()
        .to_string();
    assert!(kt.contains("kT"), "{kt}");
    let small = PeriodicBox::<D3>::new(glam::DVec3::new(5.0, 5.0, 1.5))
        .unwrap()
        .check_cutoff(1.0)
        .unwrap_err()
        .to_string();
    assert!(small.contains("axis 2") && small.contains("1.5"), "{small}");
    let missing = Simulation::builder(b)
        .time_step(0.01)
        .build()
        .unwrap_err()
        .to_string();
    assert!(missing.contains("particles"), "{missing}");
    let lambda = VelocityVerlet::groot_warren(1.5).unwrap_err().to_string();
    assert!(
        lambda.contains("lambda") && lambda.contains("[0, 1]"),
        "{lambda}"
    );
}

/// Regression (found by tests/it/errors/fuzz.rs): a valid friction and temperature whose product
/// overflows gave a thermostat with an infinite noise amplitude.
#[test]
fn derived_thermostat_parameters_must_be_finite() {
    let t = DpdThermostat::from_gamma_and_temperature(1e300, 1e10, 1.0, weight());
    assert!(is_not_positive(t, "noise amplitude sigma", f64::INFINITY));
    let t = DpdThermostat::from_sigma_and_temperature(1e200, 1.0, 1.0, weight());
    assert!(is_not_positive(t, "friction gamma", f64::INFINITY));
    let t = DpdThermostat::from_gamma_and_sigma(1e-300, 1e200, 1.0, weight());
    assert!(is_not_positive(t, "temperature kT", f64::INFINITY));
}

/// Regression (found by tests/it/errors/fuzz.rs): the design formulas answered valid but extreme inputs
/// with an infinity or a zero; they now refuse them.
#[test]
fn design_formulas_refuse_results_they_cannot_represent() {
    use dpd::params;
    let refused = |result: Result<f64, Error>, quantity: &str| matches!(result, Err(Error::NotRepresentable { name, .. }) if name == quantity);
    assert!(refused(
        params::gamma_from_sigma(1e200, 1.0),
        "friction gamma"
    ));
    assert!(refused(
        params::gamma_from_sigma(1e-200, 1.0),
        "friction gamma"
    ));
    assert!(refused(
        params::sigma_from_gamma(1e300, 1e300),
        "noise amplitude sigma"
    ));
    assert!(refused(
        params::repulsion_from_compressibility::<D3>(1e-300, 1e-10, 1.0, 16.0),
        "repulsion a"
    ));
    assert!(refused(
        params::mean_field_pressure::<D2>(1e300, 1e300, 1.0, 1.0),
        "pressure p"
    ));
    assert!(refused(
        params::kinetic_diffusivity::<D3>(1e-300, 1.0, 1e300, 1e-300, 0.5),
        "diffusivity D"
    ));
    let message = params::gamma_from_sigma(1e200, 1.0)
        .unwrap_err()
        .to_string();
    assert_eq!(
        message,
        "friction gamma comes out as inf: the inputs, each valid, are too extreme together"
    );
}

// ---------------------------------------------------------------------------------------------
// boxes and neighbor lists
// ---------------------------------------------------------------------------------------------

/// Regression (found by tests/it/errors/fuzz.rs): `x - L floor(x / L)` lost every digit of a coordinate
/// far from the box and left it outside; the remainder is exact.
#[test]
fn a_far_coordinate_wraps_into_the_box() {
    let b = PeriodicBox::<D3>::new(glam::DVec3::new(5.56676424694843e-309, 1e-300, 7.6)).unwrap();
    let far = glam::DVec3::new(1e-300, -7.6, 1e17);
    assert!(b.contains(b.wrap(far)), "{:?}", b.wrap(far));
    let b = PeriodicBox::<D2>::cubic(3.0).unwrap();
    assert_eq!(
        b.wrap(glam::DVec2::new(1e16 + 2.0, -1e16)),
        glam::DVec2::new(0.0, 2.0)
    );
}

fn box_edges_must_be_positive<S: Space>() {
    for bad in NOT_POSITIVE {
        for axis in 0..S::DIM {
            let mut edges = S::splat(4.0);
            edges[axis] = bad;
            assert!(
                is_not_positive(PeriodicBox::<S>::new(edges), "box edge", bad),
                "edge {bad} on axis {axis}"
            );
        }
        assert!(is_not_positive(
            PeriodicBox::<S>::cubic(bad),
            "box edge",
            bad
        ));
    }
}

/// A box edge below twice the largest cutoff, on each axis in turn, through the builder: the
/// error names the axis. The cutoff that counts is the larger of the force's and the
/// thermostat's.
fn box_smaller_than_twice_the_cutoff<S: Space>() {
    for axis in 0..S::DIM {
        let mut edges = S::splat(5.0);
        edges[axis] = 1.9;
        let b = PeriodicBox::<S>::new(edges).unwrap();
        let mut set = few_particles::<S>(1.9);
        for p in &mut set.positions {
            for a in 0..S::DIM {
                p[a] = p[a].min(1.8);
            }
        }
        let result = Simulation::builder(b)
            .particles(set.clone())
            .pair_force(SoftRepulsion::new(25.0, 0.5).unwrap())
            .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, weight()).unwrap())
            .time_step(0.01)
            .build();
        match result {
            Err(Error::BoxTooSmall {
                axis: a,
                edge,
                cutoff,
            }) => assert_eq!((a, edge, cutoff), (axis, 1.9, 1.0)),
            other => panic!("axis {axis}: {:?}", other.map(|_| ())),
        }
        // With only the force (rc = 0.5), the same box is fine.
        assert!(
            Simulation::builder(b)
                .particles(set)
                .pair_force(SoftRepulsion::new(25.0, 0.5).unwrap())
                .time_step(0.01)
                .build()
                .is_ok()
        );
    }
}

fn neighbor_list_arguments<S: Space>() {
    let b = PeriodicBox::<S>::cubic(5.0).unwrap();
    for bad in NOT_POSITIVE {
        assert!(is_not_positive(
            CellList::new(&b, bad),
            "neighbor cutoff",
            bad
        ));
    }
    for bad in [-1e-9, -1.0, f64::NAN, f64::INFINITY] {
        let built = Simulation::builder(b)
            .particles(few_particles(5.0))
            .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
            .neighbor_skin(bad)
            .time_step(0.01)
            .build();
        assert!(
            matches!(
                built,
                Err(Error::OutOfRange {
                    name: "neighbor skin",
                    ..
                })
            ),
            "skin {bad}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// particles
// ---------------------------------------------------------------------------------------------

fn builder<S: Space>(
    set: ParticleSet<S>,
) -> SimulationBuilder<S, SoftRepulsion, NoThermostat, VelocityVerlet> {
    let b = PeriodicBox::<S>::cubic(5.0).unwrap();
    Simulation::builder(b)
        .particles(set)
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .time_step(0.01)
}

fn build_error<S: Space>(set: ParticleSet<S>) -> Error {
    match builder(set).build() {
        Ok(_) => panic!("built a simulation from invalid particles"),
        Err(e) => e,
    }
}

fn positions_outside_the_box<S: Space>() {
    let outside = [
        5.0,
        5.0f64.next_up(),
        -1e-300,
        -0.5,
        7.0,
        f64::NAN,
        f64::INFINITY,
    ];
    for bad in outside {
        for axis in 0..S::DIM {
            let mut set = few_particles::<S>(5.0);
            set.positions[2][axis] = bad;
            match build_error(set) {
                Error::PositionOutsideBox { index, .. } => assert_eq!(index, 2, "{bad}"),
                other => panic!("position {bad} on axis {axis}: {other:?}"),
            }
        }
    }
    // The first offending index is reported.
    let mut set = few_particles::<S>(5.0);
    set.positions[3][0] = f64::NAN;
    set.positions[1][0] = 5.0;
    assert!(matches!(
        build_error(set),
        Error::PositionOutsideBox { index: 1, .. }
    ));
    // The edges of [0, L) themselves: 0 is inside, the float below L too.
    let mut set = few_particles::<S>(5.0);
    set.positions[0] = S::splat(0.0);
    set.positions[1] = S::splat(5.0f64.next_down());
    assert!(builder(set).build().is_ok());
}

fn velocities_must_be_finite<S: Space>() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut set = few_particles::<S>(5.0);
        set.velocities[3][S::DIM - 1] = bad;
        assert!(
            matches!(build_error(set), Error::VelocityNotFinite { index: 3, .. }),
            "velocity {bad}"
        );
    }
}

fn lengths_must_match<S: Space>() {
    let mut set = few_particles::<S>(5.0);
    set.velocities.pop();
    assert_eq!(
        build_error(set),
        Error::LengthMismatch {
            name: "velocities",
            got: 3,
            expected: 4
        }
    );
    let mut set = few_particles::<S>(5.0);
    set.species.push(0);
    assert_eq!(
        build_error(set),
        Error::LengthMismatch {
            name: "species",
            got: 5,
            expected: 4
        }
    );
}

fn at_least_two_particles<S: Space>() {
    for n in [0, 1] {
        let mut set = few_particles::<S>(5.0);
        set.positions.truncate(n);
        set.velocities.truncate(n);
        set.species.truncate(n);
        assert_eq!(build_error(set), Error::ParticleCount(n));
    }
    let mut set = few_particles::<S>(5.0);
    set.positions.truncate(2);
    set.velocities.truncate(2);
    set.species.truncate(2);
    assert!(builder(set).build().is_ok());
}

/// A species index beyond `MAX_SPECIES` would make the default masses gigabytes long.
fn absurd_species_index<S: Space>() {
    for bad in [dpd::particles::MAX_SPECIES, u32::MAX] {
        let mut set = few_particles::<S>(5.0);
        set.species[1] = bad;
        match build_error(set) {
            Error::OutOfRange { name, value, .. } => {
                assert_eq!((name, value), ("particle species", f64::from(bad)));
            }
            other => panic!("species {bad}: {other:?}"),
        }
    }
    let mut set = few_particles::<S>(5.0);
    set.species[1] = dpd::particles::MAX_SPECIES - 1;
    assert!(builder(set).build().is_ok());
}

/// Regression: rayon caps a pool at its maximum thread count, while the simulation kept the
/// requested count for its segments, so `threads(usize::MAX)` panicked (capacity overflow).
#[test]
fn absurd_thread_count_is_an_error() {
    for bad in [usize::MAX, 1 << 40, 70_000] {
        let result = builder::<D2>(few_particles(5.0)).threads(bad).build();
        match result {
            Err(Error::Threads(message)) => assert!(message.contains("at most"), "{message}"),
            other => panic!("{bad} threads: {:?}", other.map(|_| ())),
        }
    }
}

fn random_fluid_arguments<S: Space>() {
    let b = PeriodicBox::<S>::cubic(3.0).unwrap();
    for bad in NOT_POSITIVE {
        assert!(is_not_positive(
            ParticleSet::random_fluid(&b, bad, 1.0, 1),
            "number density",
            bad
        ));
        assert!(is_not_positive(
            ParticleSet::random_fluid(&b, 3.0, bad, 1),
            "temperature kT",
            bad
        ));
    }
    // A density too low for two particles in the box: round(0.04 * 3^d) <= 1.
    assert!(matches!(
        ParticleSet::random_fluid(&b, 0.04, 1.0, 1),
        Err(Error::ParticleCount(n)) if n < 2
    ));
}

/// Species beyond a per-species table, or beyond the masses, are rejected; masses must be
/// positive.
fn species_must_be_defined<S: Space>() {
    let table = SpeciesPairTable::from_rows(vec![vec![25.0, 30.0], vec![30.0, 25.0]]).unwrap();
    let per_species = SoftRepulsion::per_species(table, 1.0).unwrap();
    let b = PeriodicBox::<S>::cubic(5.0).unwrap();
    let mut set = few_particles::<S>(5.0);
    set.species = vec![0, 1, 2, 1];
    let result = Simulation::builder(b)
        .particles(set.clone())
        .pair_force(per_species.clone())
        .time_step(0.01)
        .build();
    let unknown = Error::UnknownSpecies {
        species: 2,
        count: 2,
    };
    assert_eq!(result.map(|_| ()), Err(unknown.clone()));
    // Species 0..=2 with masses for two species only.
    let result = builder(set.clone()).species_masses(vec![1.0, 2.0]).build();
    assert_eq!(result.map(|_| ()), Err(unknown));
    assert!(
        builder(set.clone())
            .species_masses(vec![1.0, 2.0, 3.0])
            .build()
            .is_ok()
    );
    for bad in NOT_POSITIVE {
        let result = builder(set.clone())
            .species_masses(vec![1.0, bad, 3.0])
            .build();
        assert!(is_not_positive(result, "particle mass", bad), "mass {bad}");
    }
}

/// `UnknownSpecies::species` is documented as "the offending species index"; with particles of
/// species {0, 5} and a two-species table the only offending species is 5.
fn unknown_species_names_the_offending_species<S: Space>() {
    let table = SpeciesPairTable::from_rows(vec![vec![25.0, 30.0], vec![30.0, 25.0]]).unwrap();
    let b = PeriodicBox::<S>::cubic(5.0).unwrap();
    let mut set = few_particles::<S>(5.0);
    set.species = vec![0, 5, 0, 0];
    let result = Simulation::builder(b)
        .particles(set.clone())
        .pair_force(SoftRepulsion::per_species(table.clone(), 1.0).unwrap())
        .time_step(0.01)
        .build();
    assert!(
        matches!(result, Err(Error::UnknownSpecies { species: 5, .. })),
        "table: {:?}",
        result.map(|_| ())
    );
    let weight = PowerLaw::new(0.5).unwrap();
    let result = Simulation::builder(b)
        .particles(set.clone())
        .thermostat(MixtureThermostat::new(table, 1.0, 1.0, weight).unwrap())
        .time_step(0.01)
        .build();
    assert!(
        matches!(result, Err(Error::UnknownSpecies { species: 5, .. })),
        "friction table: {:?}",
        result.map(|_| ())
    );
    let result = builder(set).species_masses(vec![1.0, 2.0]).build();
    assert!(
        matches!(result, Err(Error::UnknownSpecies { species: 5, .. })),
        "masses: {:?}",
        result.map(|_| ())
    );
}

fn missing_parts<S: Space>() {
    let b = PeriodicBox::<S>::cubic(5.0).unwrap();
    let no_dt = Simulation::builder(b)
        .particles(few_particles(5.0))
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .build();
    assert!(matches!(no_dt, Err(Error::Missing("time step"))));
    let no_particles = Simulation::builder(b)
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .time_step(0.01)
        .build();
    assert!(matches!(no_particles, Err(Error::Missing("particles"))));
    // Neither a force nor a thermostat: nothing interacts.
    let nothing = Simulation::builder(b)
        .particles(few_particles(5.0))
        .time_step(0.01)
        .build();
    assert!(matches!(nothing, Err(Error::Missing(_))));
    for bad in NOT_POSITIVE {
        let result = builder(few_particles::<S>(5.0)).time_step(bad).build();
        assert!(is_not_positive(result, "time step dt", bad), "dt = {bad}");
    }
}

/// A stiff, strongly damped fluid with a time step 50 times too large blows up; `run` reports
/// `Error::Unstable` naming a step `>= 1` and an existing particle, instead of panicking or
/// carrying NaN on.
fn blow_up_is_reported<S: Space>() {
    let b = PeriodicBox::<S>::cubic(5.0).unwrap();
    let mut sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 7).unwrap())
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, weight()).unwrap())
        .time_step(2.0)
        .build()
        .unwrap();
    let n = sim.particles().len() as u32;
    match sim.run(1000) {
        Err(Error::Unstable { step, id, what }) => {
            assert!((1..=1000).contains(&step), "step {step}");
            assert!(id < n, "id {id}");
            assert!(!what.is_empty());
            assert!(sim.current_step() == step || sim.current_step() + 1 == step);
            println!("{}D blow-up: step {step}, particle {id} {what}", S::DIM);
        }
        other => panic!("expected Unstable, got {other:?}"),
    }
}

/// Regression: a particle launched at 0.9 or exactly 1 box edge per step (no force acts on it:
/// its only partner is far away) moves 4.5 or 5 cutoffs per step. The displacement check, made
/// after wrapping with the minimum image, sees -0.5 or 0 and once let it pass, so the particle
/// went through others without interacting; `step` now also rejects a velocity that crosses
/// the cutoff in one step.
fn box_crossing_is_unstable<S: Space>() {
    let b = PeriodicBox::<S>::cubic(5.0).unwrap();
    for fraction in [0.9, 1.0] {
        let mut set = ParticleSet::<S>::at_rest(vec![S::splat(1.0), S::splat(3.0)]);
        set.velocities[0][0] = fraction * 5.0 / 0.01;
        let mut sim = Simulation::builder(b)
            .particles(set)
            .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
            .time_step(0.01)
            .build()
            .unwrap();
        let result = sim.step();
        assert!(
            matches!(result, Err(Error::Unstable { step: 1, id: 0, .. })),
            "moving {fraction} box edges (= {} cutoffs) in one step: {result:?}",
            fraction * 5.0
        );
    }
}

// ---------------------------------------------------------------------------------------------
// fuzz
// ---------------------------------------------------------------------------------------------

/// The values that break arithmetic: the non-positive ones but the tiny negative (signed zeros,
/// a negative, NaN, the infinities), then the smallest normal and subnormal, and the huge.
fn special() -> Vec<f64> {
    let mut values = NOT_POSITIVE[..6].to_vec();
    values.extend([f64::MIN_POSITIVE, f64::from_bits(1), f64::MAX, 1e300]);
    values
}

/// One of `special`, anything proptest generates from `other` (once as often), or, most of the
/// time, a `plausible` value, so that a good share of the cases gets past `build()` and runs.
fn mostly_plausible(
    special: Vec<f64>,
    other: impl Strategy<Value = f64> + 'static,
    plausible: std::ops::Range<f64>,
) -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => proptest::sample::select(special),
        1 => other,
        14 => plausible,
    ]
}

/// Any f64: the special values, anything proptest generates (NaN, infinities, subnormals, huge
/// and tiny), and mostly plausible values.
fn any_value(plausible: std::ops::Range<f64>) -> impl Strategy<Value = f64> {
    mostly_plausible(special(), proptest::num::f64::ANY, plausible)
}

/// Box edges: as `any_value`, but a finite positive edge is at most 8, and cutoffs (below)
/// are either invalid or at least 0.2. `CellList::new` allocates `(L / list cutoff)^d` cells
/// without bound, and the default skin can be as small as `rc / 2`, so a large box or a tiny
/// cutoff panics or aborts the whole process (out of memory); see
/// `cell_count_explosion_returns_an_error_instead_of_panicking`. So those cannot be fuzzed.
fn box_edge() -> impl Strategy<Value = f64> {
    mostly_plausible(
        special()[..8].to_vec(),
        proptest::num::f64::NEGATIVE,
        1e-3..8.0,
    )
}

/// Cutoffs: invalid values, huge ones (the box is then too small), or plausible ones.
fn cutoff() -> impl Strategy<Value = f64> {
    let special = special();
    let invalid_or_huge = [&special[..6], &special[8..]].concat();
    mostly_plausible(invalid_or_huge, proptest::num::f64::NEGATIVE, 0.2..3.0)
}

#[derive(Debug, Clone)]
struct Inputs {
    dt: f64,
    density: f64,
    edge: f64,
    rc: f64,
    thermostat_rc: f64,
    kt: f64,
    sigma: f64,
    s: f64,
    a: f64,
    lambda: f64,
    mass: f64,
}

fn inputs() -> impl Strategy<Value = Inputs> {
    (
        (
            any_value(1e-3..0.1),
            any_value(0.1..5.0),
            box_edge(),
            cutoff(),
            cutoff(),
            any_value(0.1..3.0),
        ),
        (
            any_value(0.1..10.0),
            any_value(0.1..4.0),
            any_value(-50.0..50.0),
            any_value(0.0..1.0),
            any_value(0.1..5.0),
        ),
    )
        .prop_map(
            |((dt, density, edge, rc, thermostat_rc, kt), (sigma, s, a, lambda, mass))| Inputs {
                dt,
                density,
                edge,
                rc,
                thermostat_rc,
                kt,
                sigma,
                s,
                a,
                lambda,
                mass,
            },
        )
}

/// How far a fuzz case got.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    /// A part was rejected before the builder.
    PartRejected,
    /// `build()` returned an error.
    BuildRejected,
    /// Built, and took three steps.
    Ran,
    /// Built, and a step returned an error (`Unstable`).
    RunFailed,
}

/// Builds (and, if that succeeds, runs a few steps of) a tiny system from arbitrary inputs.
/// Every outcome must be a value: `Ok` or a typed `Err`, never a panic.
fn build_and_run<S: Space>(inputs: &Inputs) -> Result<Outcome, TestCaseError> {
    let Ok(b) = PeriodicBox::<S>::cubic(inputs.edge) else {
        return Ok(Outcome::PartRejected);
    };
    // The random fluid only when it is tiny (or invalid, which must be an error); otherwise
    // four particles at fixed fractions of the box.
    let expected = inputs.density * b.volume();
    let set = if !(expected.is_finite() && expected > 40.0) {
        match ParticleSet::random_fluid(&b, inputs.density, inputs.kt.abs().max(1e-3), 9) {
            Ok(set) => set,
            Err(_) => few_particles::<S>(inputs.edge),
        }
    } else if expected >= f64::from(u32::MAX) {
        prop_assert!(ParticleSet::random_fluid(&b, inputs.density, 1.0, 9).is_err());
        few_particles::<S>(inputs.edge)
    } else {
        few_particles::<S>(inputs.edge)
    };
    let (Ok(force), Ok(weight)) = (
        SoftRepulsion::new(inputs.a, inputs.rc),
        PowerLaw::new(inputs.s),
    ) else {
        return Ok(Outcome::PartRejected);
    };
    let Ok(thermostat) = DpdThermostat::from_sigma_and_temperature(
        inputs.sigma,
        inputs.kt,
        inputs.thermostat_rc,
        weight,
    ) else {
        return Ok(Outcome::PartRejected);
    };
    let Ok(integrator) = VelocityVerlet::groot_warren(inputs.lambda) else {
        return Ok(Outcome::PartRejected);
    };
    let built = Simulation::builder(b)
        .particles(set)
        .pair_force(force)
        .thermostat(thermostat)
        .integrator(integrator)
        .species_masses(vec![inputs.mass])
        .time_step(inputs.dt)
        .build();
    let Ok(mut sim) = built else {
        return Ok(Outcome::BuildRejected);
    };
    let mut outcome = Outcome::Ran;
    for _ in 0..3 {
        match sim.step() {
            Ok(()) => {}
            Err(Error::Unstable { step, .. }) => {
                prop_assert!(step >= 1);
                outcome = Outcome::RunFailed;
                break;
            }
            Err(other) => return Err(TestCaseError::fail(format!("step: {other}"))),
        }
    }
    // Observables of whatever state it reached must not panic either.
    let _ = (
        sim.kinetic_temperature(),
        sim.potential_energy(),
        sim.momentum(),
    );
    if outcome == Outcome::Ran {
        let _ = sim.step_with_pressure().map(|p| p.pressure());
    }
    Ok(outcome)
}

/// 512 fuzz cases; besides never panicking, a fair share must get through `build()` and run,
/// or the fuzz would only exercise the argument checks.
fn builder_never_panics<S: Space>(seed: u64) {
    use std::cell::Cell;
    let counts = [Cell::new(0usize), Cell::new(0), Cell::new(0), Cell::new(0)];
    let mut runner = proptest::test_runner::TestRunner::new(config(512, seed));
    let result = runner.run(&inputs(), |inputs| {
        let outcome = build_and_run::<S>(&inputs)?;
        let k = outcome as usize;
        counts[k].set(counts[k].get() + 1);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let [parts, build, ran, unstable] = counts.map(|c| c.get());
    println!(
        "{}D fuzz: {parts} rejected parts, {build} rejected by build(), {ran} ran, \
         {unstable} blew up",
        S::DIM
    );
    assert!(
        ran + unstable >= 50,
        "only {} cases got through build()",
        ran + unstable
    );
    assert!(
        parts >= 50 && build >= 20,
        "the error paths are exercised too"
    );
}

/// Regression: valid inputs for which `build()` must return `Ok` or `Err` and once panicked,
/// because `CellList::new` used `floor(L / list cutoff)` cells per axis without any bound and
/// their product overflowed. The number of cells is now capped (bigger cells only cost more
/// candidate pairs).
/// * 3D box of edge 1e10, rc = 1 (was "capacity overflow").
/// * 2D box of edge 1e-3, rc = 2.2e-308 with a DPD thermostat (was "index out of bounds").
/// * A dilute 3D gas in a box of edge 1000 with rc = 1 (tried to allocate 10^9 cells).
#[test]
fn cell_count_explosion_returns_an_error_instead_of_panicking() {
    let huge = PeriodicBox::<D3>::cubic(1e10).unwrap();
    let outcome = std::panic::catch_unwind(|| {
        Simulation::builder(huge)
            .particles(few_particles::<D3>(1e10))
            .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
            .time_step(0.01)
            .build()
            .map(|_| ())
    });
    let tiny_cutoff = f64::MIN_POSITIVE;
    let small = PeriodicBox::<D2>::cubic(1e-3).unwrap();
    let thermostat =
        DpdThermostat::from_gamma_and_temperature(4.5, 1.0, tiny_cutoff, weight()).unwrap();
    let second = std::panic::catch_unwind(|| {
        Simulation::builder(small)
            .particles(few_particles::<D2>(1e-3))
            .pair_force(SoftRepulsion::new(25.0, tiny_cutoff).unwrap())
            .thermostat(thermostat)
            .time_step(0.01)
            .build()
            .map(|_| ())
    });
    let dilute = PeriodicBox::<D3>::cubic(1000.0).unwrap();
    let third = Simulation::builder(dilute)
        .particles(few_particles::<D3>(1000.0))
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .time_step(0.01)
        .build()
        .map(|_| ());
    assert!(
        outcome.is_ok() && second.is_ok(),
        "build() panicked: 3D box of edge 1e10: {}; 2D box of edge 1e-3 with rc = 2.2e-308: {}",
        outcome.is_err(),
        second.is_err()
    );
    assert!(third.is_ok(), "dilute 3D gas: {third:?}");
}

macro_rules! dimension_tests {
    ($module:ident, $space:ty, $seed:expr) => {
        mod $module {
            use super::*;

            #[test]
            fn box_edges_positive() {
                box_edges_must_be_positive::<$space>();
            }

            #[test]
            fn box_below_twice_the_cutoff_names_the_axis() {
                box_smaller_than_twice_the_cutoff::<$space>();
            }

            #[test]
            fn neighbor_list_arguments_checked() {
                neighbor_list_arguments::<$space>();
            }

            #[test]
            fn position_outside_box_names_the_index() {
                positions_outside_the_box::<$space>();
            }

            #[test]
            fn non_finite_velocity_names_the_index() {
                velocities_must_be_finite::<$space>();
            }

            #[test]
            fn length_mismatch() {
                lengths_must_match::<$space>();
            }

            #[test]
            fn fewer_than_two_particles() {
                at_least_two_particles::<$space>();
            }

            #[test]
            fn species_beyond_max_species() {
                absurd_species_index::<$space>();
            }

            #[test]
            fn random_fluid_arguments_checked() {
                random_fluid_arguments::<$space>();
            }

            #[test]
            fn unknown_species_and_bad_masses() {
                species_must_be_defined::<$space>();
            }

            #[test]
            fn unknown_species_is_the_offending_one() {
                unknown_species_names_the_offending_species::<$space>();
            }

            #[test]
            fn missing_builder_parts() {
                missing_parts::<$space>();
            }

            #[test]
            fn blow_up_returns_unstable() {
                blow_up_is_reported::<$space>();
            }

            #[test]
            fn moving_a_box_edge_per_step_is_unstable() {
                box_crossing_is_unstable::<$space>();
            }

            #[test]
            fn fuzzed_builder_never_panics() {
                builder_never_panics::<$space>($seed);
            }
        }
    };
}

dimension_tests!(d2, D2, 0xf2);
dimension_tests!(d3, D3, 0xf3);

/// Shear: a rate that is not finite, a sheared box loaded with an offset outside
/// `[-L_x / 2, L_x / 2)`, and a rate set on a builder that resumes a checkpoint (whose state,
/// offset included, belongs to the checkpoint's shear) are refused with their errors.
#[test]
fn shear_inputs_are_checked() {
    let b = PeriodicBox::<D2>::cubic(6.0).unwrap();
    for rate in [f64::NAN, f64::INFINITY] {
        assert!(matches!(
            b.with_shear_rate(rate),
            Err(Error::NotFinite {
                name: "shear rate",
                ..
            })
        ));
        let built = Simulation::builder(b)
            .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1).unwrap())
            .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
            .time_step(0.01)
            .shear_rate(rate)
            .build();
        assert!(matches!(
            built,
            Err(Error::NotFinite {
                name: "shear rate",
                ..
            })
        ));
    }
    let bad = r#"{"edges":[6.0,6.0],"shear":{"rate":0.1,"offset":3.0}}"#;
    let message = serde_json::from_str::<PeriodicBox<D2>>(bad)
        .unwrap_err()
        .to_string();
    assert!(message.contains("shear offset = 3 is outside"), "{message}");
    let mut sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1).unwrap())
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .time_step(0.01)
        .shear_rate(0.1)
        .build()
        .unwrap();
    sim.run(5).unwrap();
    let resumed = SimulationBuilder::from_checkpoint(sim.checkpoint())
        .shear_rate(0.2)
        .build();
    assert!(matches!(resumed, Err(Error::Shear(_))), "{resumed:?}");
}
