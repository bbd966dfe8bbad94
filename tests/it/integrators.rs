//! Integrators against conservation laws: in NVE (no thermostat) the total energy is conserved
//! up to the integrator's truncation error, which shrinks like dt^2 for velocity Verlet and like
//! dt for explicit Euler; the fitted order of the error must be 2 and 1.

use dpd::prelude::*;

/// The root-mean-square of E(t) - E(0) per particle over 1.0 time units of NVE dynamics of a 3D soft
/// fluid (rho = 3, a = 25), from a state equilibrated by a thermostat so that the energy error
/// is not dominated by the overlaps of random initial positions.
fn worst_energy_error<I: Integrator + Clone>(integrator: I, dt: f64) -> Result<f64, Error> {
    let b = PeriodicBox::<D3>::cubic(5.0)?;
    let mut warm = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 11)?)
        .pair_force(SoftRepulsion::new(25.0, 1.0)?)
        .thermostat(DpdThermostat::from_gamma_and_temperature(
            4.5,
            1.0,
            1.0,
            PowerLaw::new(2.0)?,
        )?)
        .time_step(0.01)
        .build()?;
    warm.run(300)?;
    let state = state_of(&warm);
    let mut sim = Simulation::builder(b)
        .particles(state)
        .pair_force(SoftRepulsion::new(25.0, 1.0)?)
        .integrator(integrator)
        .time_step(dt)
        .build()?;
    let energy = |s: &Simulation<D3, SoftRepulsion, NoThermostat, I>| {
        s.kinetic_energy() + s.potential_energy()
    };
    let e0 = energy(&sim);
    let steps = (1.0 / dt).round() as u64;
    let mut sum2 = 0.0;
    for _ in 0..steps {
        sim.step()?;
        sum2 += (energy(&sim) - e0).powi(2);
    }
    Ok((sum2 / steps as f64).sqrt() / sim.particles().len() as f64)
}

/// The particles of a simulation as input for a new one (in slot order, which is fine here:
/// ids are relabelled consistently).
fn state_of(sim: &dyn View<D3>) -> ParticleSet<D3> {
    let p = sim.particles();
    ParticleSet {
        positions: p.positions().to_vec(),
        velocities: p.velocities().to_vec(),
        species: p.species().to_vec(),
    }
}

/// The order p of the energy error, E_err ~ dt^p, from a least-squares fit of log E_err
/// against log dt over dt, dt/2, dt/4.
fn energy_error_order<I: Integrator + Clone>(integrator: I, dt: f64) -> Result<f64, Error> {
    let points = (0..3)
        .map(|k| {
            let h = dt / f64::from(1 << k);
            worst_energy_error(integrator.clone(), h).map(|e| (h.ln(), e.ln()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / 3.0, b + y / 3.0));
    let sxy: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = points.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    Ok(sxy / sxx)
}

#[test]
fn velocity_verlet_energy_error_is_second_order() -> Result<(), Error> {
    // Pairs crossing the cutoff, where the force's derivative jumps, make single ratios noisy
    // (seen: 2.6 to 6.3 between dt = 0.02 and 0.005); the fit over a factor 4 in dt below
    // 0.005 gives 2.0, and a first- or third-order scheme would be off by 1.
    let order = energy_error_order(VelocityVerlet::new(), 0.005)?;
    assert!((1.75..2.25).contains(&order), "fitted order {order}");
    // And it is small in absolute terms: far below the thermal energy per particle.
    let error = worst_energy_error(VelocityVerlet::new(), 0.01)?;
    assert!(error < 1e-3, "energy error per particle {error}");
    Ok(())
}

#[test]
fn explicit_euler_energy_error_is_first_order() -> Result<(), Error> {
    let order = energy_error_order(ExplicitEuler, 0.002)?;
    assert!((0.75..1.25).contains(&order), "fitted order {order}");
    Ok(())
}

#[test]
fn groot_warren_lambda_half_is_plain_velocity_verlet() -> Result<(), Error> {
    let plain = worst_energy_error(VelocityVerlet::new(), 0.01)?;
    let gw = worst_energy_error(VelocityVerlet::groot_warren(0.5)?, 0.01)?;
    assert_eq!(plain.to_bits(), gw.to_bits());
    Ok(())
}

#[test]
fn groot_warren_lambda_changes_only_the_force_velocity() -> Result<(), Error> {
    // Without velocity-dependent forces the predicted velocity is never used, so any lambda
    // gives the plain velocity Verlet trajectory bit for bit.
    let plain = worst_energy_error(VelocityVerlet::new(), 0.01)?;
    let gw = worst_energy_error(VelocityVerlet::groot_warren(0.65)?, 0.01)?;
    assert_eq!(plain.to_bits(), gw.to_bits());
    Ok(())
}
