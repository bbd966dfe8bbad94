//! No input makes the library panic: every constructor, loading parameters from TOML, the
//! builder with arbitrary particles, species, masses, skins, seeds and thread counts, and
//! loading arbitrary or damaged checkpoint files each return `Ok` or a typed `Err`; whatever
//! is accepted is usable (finite), and a simulation whose steps succeed has a finite state.
//!
//! The combined fuzz of the physical parameters through `build()` and a few steps is in
//! tests/it/errors/mod.rs (`fuzzed_builder_never_panics`). Fixed seeds, no persistence files, and
//! case counts that keep the whole file to a few seconds in release mode.

use crate::common;
use common::config;
use dpd::neighbor::CellList;
use dpd::observe::{MeanSquaredDisplacement, RadialDistribution};
use dpd::params;
use dpd::particles::MAX_SPECIES;
use dpd::prelude::*;
use dpd::simulation::Checkpoint;
use proptest::prelude::*;

/// Any f64, the special values (NaN, infinities, zeros, subnormals, extremes) often, so that
/// the corner cases are not left to chance.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(f64::MIN_POSITIVE),
            Just(f64::from_bits(1)),
            Just(f64::MAX),
            Just(-f64::MAX),
            Just(1e300),
            Just(1e-300),
        ],
        2 => proptest::num::f64::ANY,
        2 => -10.0f64..10.0,
    ]
}

/// A weight is usable: finite and non-negative on `[0, 1)`.
fn assert_usable_weight(w: &impl WeightFunction) -> Result<(), TestCaseError> {
    for x in [0.0, 0.25, 0.5, 0.999] {
        let (v, r) = (w.value(x), w.sqrt_value(x));
        prop_assert!(
            v.is_finite() && v >= 0.0 && r.is_finite() && r >= 0.0,
            "{w:?} at {x}"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(256, 0xf0))]

    #[test]
    fn pair_physics_constructors_never_panic(
        a in any_f64(), rc in any_f64(), s in any_f64(), gamma in any_f64(),
        sigma in any_f64(), kt in any_f64(), lambda in any_f64(),
    ) {
        if let Ok(w) = PowerLaw::new(s) {
            assert_usable_weight(&w)?;
        }
        if let Ok(f) = SoftRepulsion::new(a, rc) {
            prop_assert!(f.cutoff().is_finite() && f.cutoff() > 0.0);
            prop_assert!(f.magnitude(0, 0, 0.5 * f.cutoff()).is_finite());
        }
        let w = PowerLaw::new(0.5).unwrap();
        for t in [
            DpdThermostat::from_gamma_and_temperature(gamma, kt, rc, w),
            DpdThermostat::from_sigma_and_temperature(sigma, kt, rc, w),
            DpdThermostat::from_gamma_and_sigma(gamma, sigma, rc, w),
        ]
        .into_iter()
        .flatten()
        {
            let kt = t.temperature().unwrap();
            for value in [t.gamma(), t.sigma(), kt, t.cutoff()] {
                prop_assert!(value.is_finite() && value > 0.0, "{t:?}");
            }
        }
        if let Ok(vv) = VelocityVerlet::groot_warren(lambda) {
            prop_assert!((0.0..=1.0).contains(&vv.lambda()));
        }
    }

    #[test]
    fn species_pair_tables_never_panic(
        rows in proptest::collection::vec(proptest::collection::vec(any_f64(), 0..4), 0..4),
        rc in any_f64(),
    ) {
        if let Ok(table) = SpeciesPairTable::from_rows(rows.clone()) {
            prop_assert_eq!(table.rows(), rows);
            if let Ok(force) = SoftRepulsion::per_species(table.clone(), rc) {
                let n = table.species_count() as u32;
                prop_assert!(force.check_species(n as usize).is_ok());
                prop_assert!(force.check_species(n as usize + 1).is_err());
                prop_assert!(force.magnitude(n - 1, 0, 0.0).is_finite());
            }
        }
    }

    #[test]
    fn boxes_lists_and_observables_never_panic(
        edges in proptest::array::uniform3(any_f64()),
        cutoff in any_f64(), q_max in any_f64(), dq in any_f64(),
        density in any_f64(), kt in any_f64(), seed in any::<u64>(),
    ) {
        let _ = PeriodicBox::<D2>::new(glam::DVec2::new(edges[0], edges[1]));
        let Ok(b) = PeriodicBox::<D3>::new(glam::DVec3::from_array(edges)) else {
            return Ok(());
        };
        let _ = b.check_cutoff(cutoff);
        let wrapped = b.wrap(glam::DVec3::new(edges[1], -edges[2], 3.0 * edges[0]));
        prop_assert!(b.contains(wrapped) || !b.volume().is_finite() || !wrapped.is_finite());
        let _ = MeanSquaredDisplacement::new(&b);
        // Only boxes of modest size: a cell list or RDF over a huge box is a huge allocation,
        // which is refused above a cap but may still be large.
        if b.volume() < 1e4 {
            let _ = CellList::new(&b, cutoff);
            let _ = RadialDistribution::new(&b, q_max, dq);
            let small = density.is_finite() && density * b.volume() < 2000.0;
            if small && let Ok(set) = ParticleSet::random_fluid(&b, density, kt, seed) {
                prop_assert!(set.len() >= 2);
                prop_assert!(set.positions.iter().all(|&p| b.contains(p)));
                prop_assert!(set.velocities.iter().all(|v| v.is_finite()));
            }
        }
    }

    #[test]
    fn design_formulas_never_panic_nor_overflow(
        x in proptest::array::uniform6(any_f64()), counts in (any::<usize>(), any::<usize>()),
    ) {
        let [n, rc, kt, g, s, m] = x;
        // Whatever is accepted is a finite number: extreme inputs are refused, not answered
        // with an infinity.
        for result in [
            params::gamma_from_sigma(g, kt),
            params::sigma_from_gamma(g, kt),
            params::repulsion_from_compressibility::<D2>(n, rc, kt, s),
            params::repulsion_from_compressibility::<D3>(n, rc, kt, s),
            params::compressibility_from_repulsion::<D3>(g, n, rc, kt),
            params::mean_field_pressure::<D2>(g, n, rc, kt),
            params::weight_integral::<D3>(rc, s),
            params::weight_second_moment::<D2>(rc, s),
            params::kinetic_diffusivity::<D3>(n, rc, kt, g, s),
            params::kinetic_viscosity::<D2>(n, rc, kt, g, s, m),
            params::stokes_einstein_radius(kt, g, m),
            params::solvent_particle_size(n, rc, kt, g, s, m),
            params::mean_spacing::<D3>(n),
        ]
        .into_iter()
        .flatten()
        {
            prop_assert!(result.is_finite(), "accepted {result}");
        }
        if let Ok(phi) = params::volume_fraction(counts.0, counts.1) {
            prop_assert!((0.0..=1.0).contains(&phi));
        }
    }

    /// Parameters loaded from TOML with arbitrary numbers (TOML writes nan and inf): the
    /// loaded value is exactly what the constructor gives for the same numbers, or the load
    /// fails with the constructor's message.
    #[test]
    fn loading_parameters_agrees_with_the_constructors(
        a in any_f64(), rc in any_f64(), gamma in any_f64(), kt in any_f64(), s in any_f64(),
    ) {
        let number = |x: f64| match x {
            x if x.is_nan() => "nan".to_string(),
            x if x.is_infinite() => if x > 0.0 { "inf" } else { "-inf" }.to_string(),
            x => format!("{x:?}"),
        };
        let force = toml::from_str::<SoftRepulsion>(&format!(
            "rc = {}\na = {{ uniform = {} }}",
            number(rc),
            number(a)
        ));
        agrees(force, SoftRepulsion::new(a, rc))?;
        let thermostat = toml::from_str::<DpdThermostat<PowerLaw>>(&format!(
            "gamma = {}\nkT = {}\nrc = {}\nweight = {{ exponent = {} }}",
            number(gamma),
            number(kt),
            number(rc),
            number(s)
        ));
        let expected = PowerLaw::new(s)
            .and_then(|w| DpdThermostat::from_gamma_and_temperature(gamma, kt, rc, w));
        agrees(thermostat, expected)?;
        let edges = format!("edges = [{}, {}]", number(a), number(rc));
        agrees(
            toml::from_str::<PeriodicBox<D2>>(&edges),
            PeriodicBox::new(glam::DVec2::new(a, rc)),
        )?;
    }
}

/// `loaded` equals `constructed`, or both fail and the load's message contains the
/// constructor's.
fn agrees<T: PartialEq + std::fmt::Debug>(
    loaded: Result<T, toml::de::Error>,
    constructed: Result<T, Error>,
) -> Result<(), TestCaseError> {
    match (loaded, constructed) {
        (Ok(l), Ok(c)) => prop_assert_eq!(l, c),
        (Err(l), Err(c)) => {
            prop_assert!(l.to_string().contains(&c.to_string()), "{l} / {c}");
        }
        (l, c) => prop_assert!(false, "loaded {l:?}, constructed {c:?}"),
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// the builder with arbitrary particles and settings
// ---------------------------------------------------------------------------------------------

/// Everything but the physical parameters (fuzzed in tests/it/errors/mod.rs): particle positions,
/// velocities and species, masses, the skin, the seed and the thread count. Plausible values,
/// with now and then one particle, mass or setting made arbitrary, so that some cases build
/// and run and the others exercise one check at a time.
#[derive(Debug, Clone)]
struct Setup {
    positions: Vec<[f64; 2]>,
    velocities: Vec<[f64; 2]>,
    species: Vec<u32>,
    masses: Vec<f64>,
    table: bool,
    skin: Option<f64>,
    seed: u64,
    threads: Option<usize>,
}

/// One thing made arbitrary: which particle field (or the species array's length), and the
/// value.
#[derive(Debug, Clone)]
enum Damage {
    None,
    Position(prop::sample::Index, usize, f64),
    Velocity(prop::sample::Index, usize, f64),
    Species(prop::sample::Index, u32),
    SpeciesLength,
}

fn damage() -> impl Strategy<Value = Damage> {
    let index = any::<prop::sample::Index>();
    prop_oneof![
        3 => Just(Damage::None),
        1 => (index.clone(), 0usize..2, any_f64()).prop_map(|(i, a, x)| Damage::Position(i, a, x)),
        1 => (index.clone(), 0usize..2, any_f64()).prop_map(|(i, a, x)| Damage::Velocity(i, a, x)),
        1 => (index, prop_oneof![Just(MAX_SPECIES), any::<u32>()]).prop_map(|(i, s)| Damage::Species(i, s)),
        1 => Just(Damage::SpeciesLength),
    ]
}

fn setup() -> impl Strategy<Value = Setup> {
    let particle = (
        proptest::array::uniform2(0.0f64..6.0),
        proptest::array::uniform2(-3.0f64..3.0),
        0u32..3,
    );
    let mass = prop_oneof![6 => 0.5f64..3.0, 1 => any_f64()];
    let threads = prop_oneof![
        4 => Just(None),
        4 => (1usize..4).prop_map(Some),
        1 => Just(Some(0)),
        1 => (100_000usize..=usize::MAX).prop_map(Some),
    ];
    (
        proptest::collection::vec(particle, 0..40),
        damage(),
        proptest::collection::vec(mass, 0..4),
        any::<bool>(),
        proptest::option::of(prop_oneof![3 => 0.0f64..1.0, 1 => any_f64()]),
        any::<u64>(),
        threads,
    )
        .prop_map(|(particles, damage, masses, table, skin, seed, threads)| {
            let mut setup = Setup {
                positions: particles.iter().map(|p| p.0).collect(),
                velocities: particles.iter().map(|p| p.1).collect(),
                species: particles.iter().map(|p| p.2).collect(),
                masses,
                table,
                skin,
                seed,
                threads,
            };
            let n = particles.len().max(1);
            match damage {
                _ if particles.is_empty() => {}
                Damage::None => {}
                Damage::Position(i, axis, x) => setup.positions[i.index(n)][axis] = x,
                Damage::Velocity(i, axis, x) => setup.velocities[i.index(n)][axis] = x,
                Damage::Species(i, s) => setup.species[i.index(n)] = s,
                Damage::SpeciesLength => {
                    setup.species.pop();
                }
            }
            setup
        })
}

/// Builds from `setup` in a 6 x 6 box and takes a few steps; every outcome must be a value.
/// Returns whether it built.
fn build_and_step(setup: &Setup) -> Result<bool, TestCaseError> {
    let b = PeriodicBox::<D2>::cubic(6.0).unwrap();
    let set = ParticleSet::<D2> {
        positions: setup
            .positions
            .iter()
            .map(|&p| glam::DVec2::from_array(p))
            .collect(),
        velocities: setup
            .velocities
            .iter()
            .map(|&v| glam::DVec2::from_array(v))
            .collect(),
        species: setup.species.clone(),
    };
    let rows = vec![
        vec![25.0, 30.0, 20.0],
        vec![30.0, 25.0, 35.0],
        vec![20.0, 35.0, 25.0],
    ];
    let force = if setup.table {
        SoftRepulsion::per_species(SpeciesPairTable::from_rows(rows).unwrap(), 1.0).unwrap()
    } else {
        SoftRepulsion::new(25.0, 1.0).unwrap()
    };
    let w = PowerLaw::new(0.5).unwrap();
    let mut builder = Simulation::builder(b)
        .particles(set)
        .pair_force(force)
        .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, w).unwrap())
        .species_masses(setup.masses.clone())
        .time_step(0.01)
        .seed(setup.seed);
    if let Some(skin) = setup.skin {
        builder = builder.neighbor_skin(skin);
    }
    if let Some(threads) = setup.threads {
        builder = builder.threads(threads);
    }
    let Ok(mut sim) = builder.build() else {
        return Ok(false);
    };
    prop_assert!(sim.particles().forces().iter().all(|f| f.is_finite()));
    for _ in 0..3 {
        if sim.step().is_err() {
            break;
        }
        let p = sim.particles();
        prop_assert!(p.positions().iter().all(|&r| b.contains(r)));
        prop_assert!(
            p.velocities()
                .iter()
                .chain(p.forces())
                .all(|v| v.is_finite())
        );
    }
    Ok(true)
}

/// 256 cases, of which a fair share must build (most inputs have some invalid particle).
#[test]
fn builder_with_arbitrary_particles_and_settings_never_panics() {
    let built = std::cell::Cell::new(0);
    let mut runner = proptest::test_runner::TestRunner::new(config(256, 0xf1));
    let result = runner.run(&setup(), |setup| {
        built.set(built.get() + usize::from(build_and_step(&setup)?));
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    println!("{} of 256 cases built", built.get());
    assert!(built.get() >= 20, "only {} cases built", built.get());
}

// ---------------------------------------------------------------------------------------------
// checkpoint files
// ---------------------------------------------------------------------------------------------

type Fluid = Checkpoint<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>;

/// The bytes of a checkpoint of a small 2D fluid after a few steps.
fn valid_file() -> Vec<u8> {
    let b = PeriodicBox::<D2>::cubic(4.0).unwrap();
    let w = PowerLaw::new(0.5).unwrap();
    let mut sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1).unwrap())
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, w).unwrap())
        .time_step(0.01)
        .build()
        .unwrap();
    sim.run(5).unwrap();
    let mut bytes = Vec::new();
    sim.checkpoint().write_to(&mut bytes).unwrap();
    bytes
}

/// Loads `bytes` from a file; if it loads and builds, a few steps give a finite state or an
/// error.
fn load_and_resume(bytes: &[u8]) -> Result<(), TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fuzzed.chk");
    std::fs::write(&path, bytes).unwrap();
    let Ok(checkpoint) = Fluid::load(&path) else {
        return Ok(());
    };
    let Ok(mut sim) = SimulationBuilder::from_checkpoint(checkpoint)
        .threads(1)
        .build()
    else {
        return Ok(());
    };
    for _ in 0..3 {
        if sim.step().is_err() {
            return Ok(());
        }
        let p = sim.particles();
        prop_assert!(
            p.velocities()
                .iter()
                .chain(p.forces())
                .all(|v| v.is_finite())
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(128, 0xf2))]

    #[test]
    fn arbitrary_bytes_never_load(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let mut file = b"DPDCHKPT".to_vec();
        file.extend(&bytes);
        load_and_resume(&bytes)?;
        load_and_resume(&file)?;
    }

    /// A damaged payload with a valid checksum (as a bug in a writer would leave it) reaches
    /// the decoder and the builder; both must answer with a value.
    #[test]
    fn damaged_payload_never_panics(
        damage in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
    ) {
        let mut bytes = valid_file();
        let payload_len = bytes.len() - 24;
        for (at, value) in damage {
            bytes[24 + at.index(payload_len)] = value;
        }
        let checksum = crc32fast::hash(&bytes[24..]);
        bytes[20..24].copy_from_slice(&checksum.to_le_bytes());
        load_and_resume(&bytes)?;
    }
}
