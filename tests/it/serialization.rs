//! Parameters as data: every parameter type and a builder's settings round-trip through JSON
//! and TOML to an equal value, and a loaded value is checked exactly like one built by its
//! constructor: the same invalid inputs are refused with the same `dpd::Error` message,
//! wrapped in the format's error.

use dpd::prelude::*;
use glam::{DVec2, DVec3};
use serde::Serialize;
use serde::de::DeserializeOwned;

type Builder3 = SimulationBuilder<D3, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>;

/// `value` written as JSON and as TOML (inside a table: TOML documents are tables) and read
/// back equals `value`.
fn round_trips<T: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug>(value: &T) {
    let json = serde_json::to_string(value).expect("to JSON");
    let back: T = serde_json::from_str(&json).expect("from JSON");
    assert_eq!(&back, value, "JSON {json}");
    #[derive(Serialize, serde::Deserialize)]
    struct Doc<T> {
        value: T,
    }
    let toml_text = toml::to_string(&Doc { value }).expect("to TOML");
    let back: Doc<T> = toml::from_str(&toml_text).expect("from TOML");
    assert_eq!(&back.value, value, "TOML {toml_text}");
}

/// Loading `json` as `T` fails, and the message contains that of `expected`, the error the
/// constructor gives for the same input.
fn refused_json<T: DeserializeOwned + std::fmt::Debug>(json: &str, expected: &Error) {
    let error = serde_json::from_str::<T>(json).expect_err(json);
    let message = error.to_string();
    assert!(
        message.contains(&expected.to_string()),
        "{json}: `{message}` lacks `{expected}`"
    );
}

/// As `refused_json`, for a TOML document with the value under `value`.
fn refused_toml<T: DeserializeOwned + std::fmt::Debug>(toml_text: &str, expected: &Error) {
    #[derive(Debug, serde::Deserialize)]
    struct Doc<T> {
        #[allow(dead_code)]
        value: T,
    }
    let error = toml::from_str::<Doc<T>>(toml_text).expect_err(toml_text);
    let message = error.to_string();
    assert!(
        message.contains(&expected.to_string()),
        "{toml_text}: `{message}` lacks `{expected}`"
    );
}

#[test]
fn weights_round_trip_and_are_checked() {
    round_trips(&Linear);
    for s in [0.5, 1.0, 2.0, 0.37] {
        round_trips(&PowerLaw::new(s).unwrap());
    }
    for bad in [0.0, -1.0, -0.5] {
        let expected = PowerLaw::new(bad).unwrap_err();
        refused_json::<PowerLaw>(&format!(r#"{{ "exponent": {bad:?} }}"#), &expected);
        refused_toml::<PowerLaw>(&format!("value = {{ exponent = {bad:?} }}"), &expected);
    }
    // NaN and infinities exist in TOML (not in JSON).
    refused_toml::<PowerLaw>(
        "value = { exponent = nan }",
        &PowerLaw::new(f64::NAN).unwrap_err(),
    );
    refused_toml::<PowerLaw>(
        "value = { exponent = inf }",
        &PowerLaw::new(f64::INFINITY).unwrap_err(),
    );
    // A misspelt field is an error, not a silent default.
    assert!(serde_json::from_str::<PowerLaw>(r#"{ "exponnt": 2.0 }"#).is_err());
}

#[test]
fn forces_round_trip_and_are_checked() {
    round_trips(&NoForce);
    round_trips(&SoftRepulsion::new(25.0, 1.0).unwrap());
    round_trips(&SoftRepulsion::new(-3.5, 0.8).unwrap());
    let table = SpeciesPairTable::from_rows(vec![vec![25.0, 40.0], vec![40.0, 25.0]]).unwrap();
    round_trips(&table);
    round_trips(&SoftRepulsion::per_species(table, 1.0).unwrap());
    let force: SoftRepulsion =
        toml::from_str("rc = 1.0\na = { per_species = [[25.0, 40.0], [40.0, 25.0]] }").unwrap();
    assert_eq!(force.repulsion(0, 1), 40.0);

    refused_json::<SoftRepulsion>(
        r#"{ "rc": -1.0, "a": { "uniform": 25.0 } }"#,
        &SoftRepulsion::new(25.0, -1.0).unwrap_err(),
    );
    refused_toml::<SoftRepulsion>(
        "value = { rc = 1.0, a = { uniform = nan } }",
        &SoftRepulsion::new(f64::NAN, 1.0).unwrap_err(),
    );
    for (rows, text) in [
        (
            vec![vec![1.0, 2.0], vec![3.0, 1.0]],
            "[[1.0, 2.0], [3.0, 1.0]]",
        ),
        (vec![vec![1.0, 2.0], vec![2.0]], "[[1.0, 2.0], [2.0]]"),
        (vec![], "[]"),
    ] {
        let expected = SpeciesPairTable::from_rows(rows).unwrap_err();
        refused_json::<SpeciesPairTable>(text, &expected);
        refused_toml::<SpeciesPairTable>(&format!("value = {text}"), &expected);
        refused_json::<SoftRepulsion>(
            &format!(r#"{{ "rc": 1.0, "a": {{ "per_species": {text} }} }}"#),
            &expected,
        );
    }
}

#[test]
fn thermostats_round_trip_bit_for_bit_and_are_checked() {
    round_trips(&NoThermostat);
    let w = PowerLaw::new(0.5).unwrap();
    // Each constructor derives a different one of the three, so each must round-trip exactly.
    let thermostats = [
        DpdThermostat::from_gamma_and_temperature(4.7, 1.3, 1.0, w).unwrap(),
        DpdThermostat::from_sigma_and_temperature(3.1, 0.9, 1.0, w).unwrap(),
        DpdThermostat::from_gamma_and_sigma(4.5, 3.3, 1.2, w)
            .unwrap()
            .with_noise(NoiseDistribution::Uniform),
    ];
    for t in &thermostats {
        round_trips(t);
    }
    round_trips(&DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, Linear).unwrap());

    // Two of the three, as a person writes them; the noise defaults to Gaussian.
    let t: DpdThermostat<PowerLaw> =
        toml::from_str("sigma = 3.0\nkT = 1.0\nrc = 1.0\nweight = { exponent = 0.5 }").unwrap();
    assert_eq!(
        t,
        DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, w).unwrap()
    );
    assert_eq!(t.noise(), NoiseDistribution::Gaussian);
    let t: DpdThermostat<PowerLaw> = toml::from_str(
        "gamma = 4.5\nsigma = 3.0\nrc = 1.0\nweight = { exponent = 0.5 }\nnoise = \"uniform\"",
    )
    .unwrap();
    assert_eq!(t.temperature(), Some(1.0));
    assert_eq!(t.noise(), NoiseDistribution::Uniform);

    let weight = r#""weight": { "exponent": 0.5 }"#;
    // sigma^2 != 2 gamma kT.
    refused_json::<DpdThermostat<PowerLaw>>(
        &format!(r#"{{ "gamma": 4.5, "sigma": 3.0, "kT": 1.1, "rc": 1.0, {weight} }}"#),
        &Error::Thermostat(
            "gamma, sigma and kT break sigma^2 = 2 gamma kT (eq 8); give two of them",
        ),
    );
    // Only one of the three.
    refused_json::<DpdThermostat<PowerLaw>>(
        &format!(r#"{{ "gamma": 4.5, "rc": 1.0, {weight} }}"#),
        &Error::Thermostat("give two of gamma, sigma and kT (the third follows from eq 8)"),
    );
    // Each bad value gets the constructor's message, whichever pair is given.
    let t = DpdThermostat::from_gamma_and_temperature;
    refused_json::<DpdThermostat<PowerLaw>>(
        &format!(r#"{{ "gamma": -4.5, "kT": 1.0, "rc": 1.0, {weight} }}"#),
        &t(-4.5, 1.0, 1.0, w).unwrap_err(),
    );
    refused_json::<DpdThermostat<PowerLaw>>(
        &format!(r#"{{ "gamma": 4.5, "kT": 0.0, "rc": 1.0, {weight} }}"#),
        &t(4.5, 0.0, 1.0, w).unwrap_err(),
    );
    refused_json::<DpdThermostat<PowerLaw>>(
        &format!(r#"{{ "gamma": 4.5, "kT": 1.0, "rc": -1.0, {weight} }}"#),
        &t(4.5, 1.0, -1.0, w).unwrap_err(),
    );
    refused_json::<DpdThermostat<PowerLaw>>(
        &format!(r#"{{ "sigma": -3.0, "kT": 1.0, "rc": 1.0, {weight} }}"#),
        &DpdThermostat::from_sigma_and_temperature(-3.0, 1.0, 1.0, w).unwrap_err(),
    );
    refused_json::<DpdThermostat<PowerLaw>>(
        &format!(r#"{{ "gamma": 4.5, "sigma": -3.0, "kT": 1.0, "rc": 1.0, {weight} }}"#),
        &DpdThermostat::from_gamma_and_sigma(4.5, -3.0, 1.0, w).unwrap_err(),
    );
    // A bad weight inside a thermostat.
    refused_toml::<DpdThermostat<PowerLaw>>(
        "value = { gamma = 4.5, kT = 1.0, rc = 1.0, weight = { exponent = -2.0 } }",
        &PowerLaw::new(-2.0).unwrap_err(),
    );
    assert!(
        serde_json::from_str::<NoiseDistribution>(r#""cauchy""#).is_err(),
        "an unknown noise distribution"
    );
}

#[test]
fn integrators_round_trip_and_are_checked() {
    round_trips(&ExplicitEuler);
    round_trips(&VelocityVerlet::new());
    round_trips(&VelocityVerlet::groot_warren(0.65).unwrap());
    for bad in [-0.1, 1.5] {
        let expected = VelocityVerlet::groot_warren(bad).unwrap_err();
        refused_json::<VelocityVerlet>(&format!(r#"{{ "lambda": {bad} }}"#), &expected);
        refused_toml::<VelocityVerlet>(&format!("value = {{ lambda = {bad} }}"), &expected);
    }
}

#[test]
fn boxes_and_particles_round_trip_and_are_checked() {
    round_trips(&PeriodicBox::<D2>::new(DVec2::new(10.0, 5.5)).unwrap());
    round_trips(&PeriodicBox::<D3>::new(DVec3::new(4.0, 5.0, 6.0)).unwrap());
    let b: PeriodicBox<D2> = toml::from_str("edges = [10.0, 5.0]").unwrap();
    assert_eq!(b.volume(), 50.0);
    for bad in ["[10.0, 0.0]", "[-1.0, 5.0]"] {
        let edges: Vec<f64> = serde_json::from_str(bad).unwrap();
        let expected = PeriodicBox::<D2>::new(DVec2::new(edges[0], edges[1])).unwrap_err();
        refused_json::<PeriodicBox<D2>>(&format!(r#"{{ "edges": {bad} }}"#), &expected);
        refused_toml::<PeriodicBox<D2>>(&format!("value = {{ edges = {bad} }}"), &expected);
    }
    // A 2D box read as 3D: the format's error (wrong length).
    assert!(serde_json::from_str::<PeriodicBox<D3>>(r#"{ "edges": [1.0, 2.0] }"#).is_err());

    let b = PeriodicBox::<D3>::cubic(4.0).unwrap();
    let mut set = ParticleSet::random_fluid(&b, 3.0, 1.0, 2).unwrap();
    set.species[5] = 1;
    round_trips(&set);
    // Positions and velocities come back as the same bits (JSON writes the shortest decimal
    // that reads back exactly).
    let back: ParticleSet<D3> =
        serde_json::from_str(&serde_json::to_string(&set).unwrap()).unwrap();
    let bits = |s: &ParticleSet<D3>| -> Vec<u64> {
        s.positions
            .iter()
            .chain(&s.velocities)
            .flat_map(|v| v.to_array().map(f64::to_bits))
            .collect()
    };
    assert_eq!(bits(&back), bits(&set));
}

fn builder() -> Builder3 {
    let b = PeriodicBox::<D3>::cubic(5.0).unwrap();
    Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 7).unwrap())
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .thermostat(
            DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(2.0).unwrap())
                .unwrap(),
        )
        .integrator(VelocityVerlet::groot_warren(0.65).unwrap())
        .species_masses(vec![1.0])
        .time_step(0.04)
        .seed(9)
        .threads(1)
}

#[test]
fn builder_settings_round_trip_and_build_the_same_run() {
    let original = builder();
    let json = serde_json::to_string(&original).unwrap();
    let from_json: Builder3 = serde_json::from_str(&json).unwrap();
    let toml_text = toml::to_string(&original).unwrap();
    let from_toml: Builder3 = toml::from_str(&toml_text).unwrap();
    let mut reference = original.build().unwrap();
    reference.run(20).unwrap();
    for loaded in [from_json, from_toml] {
        let mut sim = loaded.build().unwrap();
        sim.run(20).unwrap();
        assert_eq!(sim.state_hash(), reference.state_hash());
        assert_eq!(sim.seed(), 9);
        assert_eq!(sim.thread_count(), 1);
    }
}

#[test]
fn builder_settings_are_checked_like_the_builder() {
    let base = r#"
        box = { edges = [5.0, 5.0, 5.0] }
        force = { rc = 1.0, a = { uniform = 25.0 } }
        thermostat = { gamma = 4.5, kT = 1.0, rc = 1.0, weight = { exponent = 2.0 } }
        integrator = { lambda = 0.65 }
    "#;
    let load = |extra: &str| toml::from_str::<Builder3>(&format!("{extra}\n{base}"));
    let b = PeriodicBox::<D3>::cubic(5.0).unwrap();
    let particles = || ParticleSet::random_fluid(&b, 3.0, 1.0, 7).unwrap();
    // A bad time step loads (it is a plain number) and is refused by build, as on the builder.
    let built = load("time_step = -0.04")
        .unwrap()
        .particles(particles())
        .build();
    assert!(matches!(
        built,
        Err(Error::NotPositive {
            name: "time step dt",
            ..
        })
    ));
    let built = load("").unwrap().particles(particles()).build();
    assert!(matches!(built, Err(Error::Missing("time step"))));
    let built = load("time_step = 0.04\nthreads = 0")
        .unwrap()
        .particles(particles())
        .build();
    assert!(matches!(built, Err(Error::Threads(_))));
    // A bad part is refused while loading, with its constructor's message.
    let message = toml::from_str::<Builder3>(&base.replace("lambda = 0.65", "lambda = 2.0"))
        .unwrap_err()
        .to_string();
    let expected = VelocityVerlet::groot_warren(2.0).unwrap_err().to_string();
    assert!(message.contains(&expected), "{message}");
    // TOML with a bad value: a string where a number belongs, and a misspelt key.
    let message = load("time_step = \"fast\"").unwrap_err().to_string();
    assert!(message.contains("time_step"), "{message}");
    let message = load("time_stpe = 0.04").unwrap_err().to_string();
    assert!(message.contains("time_stpe"), "{message}");
}
