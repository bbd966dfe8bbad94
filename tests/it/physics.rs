//! Physics regressions: the fluctuation-dissipation relation (measured temperature equals the
//! thermostat's kT) and the Groot-Warren equation of state.
//!
//! Statistical tolerances come from the run itself: the standard error of a time average is
//! estimated by block averaging (`TimeSeries::standard_error`), and the assertions allow five
//! standard errors (a false alarm once in ~1.7 million runs for Gaussian errors) plus nothing
//! else; the runs are chosen so that the systematic time-step error stays below two standard
//! errors. Seeds (of the simulations and of proptest) are fixed, so every run is reproducible.

use dpd::observe::TimeSeries;
use dpd::params;
use dpd::prelude::*;
use dpd::thermostat::ThermostatForce;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// A thermostat whose random force is scaled by `noise_scale`: 1 is the DPD thermostat itself;
/// anything else breaks eq 8, which is how the negative control below checks that the
/// temperature test can fail.
struct Scaled<T> {
    inner: T,
    noise_scale: f64,
}

impl<T: PairThermostat> PairThermostat for Scaled<T> {
    fn cutoff(&self) -> f64 {
        self.inner.cutoff()
    }
    fn temperature(&self) -> Option<f64> {
        self.inner.temperature()
    }
    fn pair_force(
        &self,
        species: (u32, u32),
        r: f64,
        e_dot_v: f64,
        noise: dpd::rng::PairNoise,
    ) -> ThermostatForce {
        let f = self.inner.pair_force(species, r, e_dot_v, noise);
        ThermostatForce {
            dissipative: f.dissipative,
            random: f.random * self.noise_scale,
        }
    }
}

/// One state point of the fluctuation-dissipation test.
#[derive(Debug, Clone, Copy)]
struct StatePoint {
    gamma: f64,
    kt: f64,
    s: f64,
    density: f64,
    seed: u64,
}

/// Runs a small periodic DPD fluid at `point` and returns the time-averaged kinetic temperature
/// and its standard error, together with the thermostat's own kT.
fn measured_temperature<S: Space>(
    point: StatePoint,
    edge: f64,
    noise_scale: f64,
) -> Result<(f64, f64, f64), Error> {
    let StatePoint {
        gamma,
        kt,
        s,
        density,
        seed,
    } = point;
    let rc = 1.0;
    let b = PeriodicBox::<S>::cubic(edge)?;
    let thermostat = DpdThermostat::from_gamma_and_temperature(gamma, kt, rc, PowerLaw::new(s)?)?;
    // The relation sigma^2 = 2 gamma kT (eq 8) is what the thermostat must have enforced.
    let sigma2 = thermostat.sigma().powi(2);
    assert!((sigma2 - 2.0 * gamma * kt).abs() <= 4.0 * f64::EPSILON * sigma2);
    // The velocity relaxation rate of mean-field kinetic theory, Gamma = gamma n [w_D] / (d m),
    // sets the correlation time of the kinetic temperature, measured at about 2 / Gamma. Block
    // averaging (Jonsson's test) needs a series a few hundred correlation times long to find
    // uncorrelated blocks, so the run is 600 / Gamma (and at least 40 time units, for the slower
    // exchange with the potential energy). The velocity-Verlet temperature error is first order
    // in dt: it reached 1% at dt = 0.01 and 0.5-1% (up to 3 standard errors) at dt = 0.005 over
    // these ranges, so dt = 0.0025 keeps it near one standard error, leaving 4 for noise.
    let rate = gamma * density * params::weight_integral::<S>(rc, s)? / S::DIM as f64;
    let dt = 0.0025;
    let production = (600.0 / rate).max(40.0);
    let a = params::repulsion_from_compressibility::<S>(
        density,
        rc,
        kt,
        params::WATER_COMPRESSIBILITY,
    )?;
    let mut sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, density, kt, seed)?)
        .pair_force(SoftRepulsion::new(a, rc)?)
        .thermostat(Scaled {
            inner: thermostat,
            noise_scale,
        })
        .time_step(dt)
        .seed(seed)
        .build()?;
    // Random positions overlap, and the excess potential energy must be thermalised first.
    let equilibration = (10.0 / rate).max(5.0);
    sim.run((equilibration / dt).ceil() as u64)?;
    let mut temperature = TimeSeries::new();
    for _ in 0..(production / dt).ceil() as u64 {
        sim.step()?;
        temperature.push(sim.kinetic_temperature());
    }
    Ok((temperature.mean()?, temperature.standard_error()?, kt))
}

fn check_temperature<S: Space>(
    point: StatePoint,
    edge: f64,
    noise_scale: f64,
) -> Result<(), TestCaseError> {
    let (mean, error, kt) = measured_temperature::<S>(point, edge, noise_scale)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    eprintln!("{point:?}: kT = {kt:.4}, measured {mean:.4} +- {error:.4}");
    // The test must be able to see a 5% error in the temperature.
    prop_assert!(
        5.0 * error < 0.05 * kt,
        "standard error {error} too large at {point:?}"
    );
    prop_assert!(
        (mean - kt).abs() < 5.0 * error,
        "kT = {kt}, measured {mean} +- {error} at {point:?}"
    );
    Ok(())
}

fn state_points(densities: std::ops::Range<f64>) -> impl Strategy<Value = StatePoint> {
    (
        2.0..8.0f64,
        0.5..2.0f64,
        0.25..1.5f64,
        densities,
        any::<u64>(),
    )
        .prop_map(|(gamma, kt, s, density, seed)| StatePoint {
            gamma,
            kt,
            s,
            density,
            seed,
        })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 6,
        max_shrink_iters: 8,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(20_261_213),
        ..ProptestConfig::default()
    })]

    #[test]
    fn slow_fluctuation_dissipation_2d(point in state_points(3.0..6.0)) {
        check_temperature::<D2>(point, 8.0, 1.0)?;
    }

    #[test]
    fn slow_fluctuation_dissipation_3d(point in state_points(3.0..4.0)) {
        check_temperature::<D3>(point, 4.0, 1.0)?;
    }
}

/// The negative control: with the random force 3% too weak (sigma^2 6% below 2 gamma kT) the
/// temperature comes out 6% low, and the same check must reject it in both dimensions.
#[test]
fn slow_temperature_test_detects_a_broken_fluctuation_dissipation_relation() {
    let point = StatePoint {
        gamma: 4.5,
        kt: 1.0,
        s: 0.5,
        density: 3.0,
        seed: 9,
    };
    assert!(check_temperature::<D2>(point, 8.0, 0.97).is_err());
    assert!(check_temperature::<D3>(point, 4.0, 0.97).is_err());
    assert!(check_temperature::<D2>(point, 8.0, 1.0).is_ok());
}

/// Groot and Warren, J. Chem. Phys. 107, 4423 (1997), fig 4: the excess pressure of the DPD
/// fluid with rho = 3, a = 25, gamma = 4.5, kT = 1, rc = 1, w_D = (1 - r)^2 is
/// (p - rho kT) / (a rho^2) = 0.0924. The measured value must agree within 1%, and the run must
/// be precise enough for that to mean something (standard error below 0.2%).
#[test]
fn groot_warren_equation_of_state() -> Result<(), Error> {
    let (rho, a) = (3.0, 25.0);
    let b = PeriodicBox::<D3>::cubic(6.0)?;
    let mut sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, rho, 1.0, 2024)?)
        .pair_force(SoftRepulsion::new(a, 1.0)?)
        .thermostat(DpdThermostat::from_gamma_and_temperature(
            4.5,
            1.0,
            1.0,
            PowerLaw::new(2.0)?,
        )?)
        .time_step(0.01)
        .seed(2024)
        .build()?;
    sim.run(1000)?;
    let mut excess = TimeSeries::new();
    for step in 1..=10_000 {
        if step % 5 == 0 {
            let p = sim.step_with_pressure()?.pressure();
            excess.push((p - rho * sim.kinetic_temperature()) / (a * rho * rho));
        } else {
            sim.step()?;
        }
    }
    let (alpha, error) = (excess.mean()?, excess.standard_error()?);
    eprintln!("Groot-Warren excess pressure: alpha = {alpha:.5} +- {error:.5} (published 0.0924)");
    assert!(error < 0.002 * 0.0924, "standard error {error}");
    assert!(
        (alpha - 0.0924).abs() < 0.01 * 0.0924,
        "alpha = {alpha} +- {error}"
    );
    Ok(())
}
