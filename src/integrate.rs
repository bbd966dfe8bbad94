//! Time integrators.
//!
//! An [`Integrator`] advances the particles by one time step in two halves around one force
//! evaluation, the structure shared by explicit Euler and velocity Verlet:
//!
//! 1. [`Integrator::before_forces`] moves the particles with the forces of the previous
//!    evaluation and prepares the velocities the next forces are evaluated with;
//! 2. the simulation evaluates the forces at the new positions;
//! 3. [`Integrator::after_forces`] completes the velocity update with the new forces.
//!
//! An integrator may also take the thermostat out of the force evaluation
//! ([`Integrator::splits_thermostat`]): the step then updates the velocities pair by pair with
//! the thermostat's impulses ([`PairThermostat::pair_impulse`]) at the start of the step, at the
//! positions of the last force evaluation, and the pair loop evaluates the conservative force
//! alone. That is
//! the step's seam for a stage that changes velocities one pair at a time. The pairs are
//! visited in a fixed order, cell after cell, and the cells in colours whose cells share no
//! particle, so threads work on different cells of a colour at once and the result is the
//! same at any thread count.
//!
//! Shipped: [`ExplicitEuler`] (eq 11 of the paper), [`VelocityVerlet`] with the Groot-Warren
//! parameter `lambda` (`lambda = 1/2` is plain velocity Verlet), and [`Shardlow`]'s splitting.
//!
//! [`PairThermostat::pair_impulse`]: crate::thermostat::PairThermostat::pair_impulse
//!
//! ```
//! use dpd::integrate::{Integrator, VelocityVerlet};
//! let vv = VelocityVerlet::groot_warren(0.65)?;
//! assert_eq!(vv.lambda(), 0.65);
//! assert!(vv.uses_predicted_velocities());
//! assert!(!VelocityVerlet::new().uses_predicted_velocities());
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::error::Error;
use crate::space::Space;
use serde::{Deserialize, Serialize};

/// What an integrator may read and change during a step. Per-particle arrays are in the same
/// (cell) order; masses are per species.
#[derive(Debug)]
pub struct StepState<'a, S: Space> {
    /// Positions; the simulation wraps them into the box after `before_forces`.
    pub positions: &'a mut [S::Vector],
    /// Velocities.
    pub velocities: &'a mut [S::Vector],
    /// The velocities the forces are evaluated with, when
    /// [`Integrator::uses_predicted_velocities`] is true (otherwise empty).
    pub predicted_velocities: &'a mut [S::Vector],
    /// Forces: those of the previous evaluation in `before_forces`, the new ones in
    /// `after_forces`.
    pub forces: &'a [S::Vector],
    /// The species of each particle.
    pub species: &'a [u32],
    /// `1 / m` for each species.
    pub inverse_masses: &'a [f64],
    /// The time step.
    pub dt: f64,
}

/// A two-stage time integrator (see the module docs).
///
/// Both stages are called on consecutive runs of particles, possibly on several threads at
/// once, so an implementation must update each particle from its own data alone, as every
/// explicit per-particle scheme does.
pub trait Integrator: Send + Sync {
    /// Whether the forces are evaluated with `predicted_velocities` instead of `velocities`.
    fn uses_predicted_velocities(&self) -> bool {
        false
    }
    /// Whether the thermostat acts through pair-by-pair velocity updates before
    /// `before_forces` instead of as forces (see the module docs).
    fn splits_thermostat(&self) -> bool {
        false
    }
    /// Advances positions (and velocities, as far as the method goes) before the force
    /// evaluation.
    fn before_forces<S: Space>(&self, state: StepState<'_, S>);
    /// Completes the step with the new forces.
    fn after_forces<S: Space>(&self, state: StepState<'_, S>);
}

/// The explicit Euler scheme of eq 11: `v(t + dt) = v + F(t) dt / m`, `r(t + dt) = r + v(t) dt`.
///
/// First order; kept for fidelity to the paper. Its temperature error grows like `gamma dt`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "crate::data::NoParameters", into = "crate::data::NoParameters")]
pub struct ExplicitEuler;

impl Integrator for ExplicitEuler {
    fn before_forces<S: Space>(&self, state: StepState<'_, S>) {
        let dt = state.dt;
        for (((r, v), &f), &s) in state
            .positions
            .iter_mut()
            .zip(state.velocities.iter_mut())
            .zip(state.forces)
            .zip(state.species)
        {
            *r += *v * dt;
            *v += f * (dt * state.inverse_masses[s as usize]);
        }
    }

    fn after_forces<S: Space>(&self, _: StepState<'_, S>) {}
}

/// Velocity Verlet in the modified form of Groot and Warren (J. Chem. Phys. 107, 4423 (1997)):
///
/// `r(t + dt) = r + v dt + F dt^2 / (2m)`, `v~ = v + lambda F dt / m`,
/// `F(t + dt) = F(r(t + dt), v~)`, `v(t + dt) = v + (F + F(t + dt)) dt / (2m)`.
///
/// `lambda = 1/2` (the default, [`VelocityVerlet::new`]) is plain velocity Verlet, with the
/// forces evaluated at the half-step velocity; Groot and Warren recommend `lambda = 0.65`.
///
/// As data it is `{ lambda = 0.65 }`, checked on loading as by [`VelocityVerlet::groot_warren`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "VelocityVerletData", into = "VelocityVerletData")]
pub struct VelocityVerlet {
    lambda: f64,
}

impl Default for VelocityVerlet {
    fn default() -> Self {
        Self::new()
    }
}

impl VelocityVerlet {
    /// Plain velocity Verlet (`lambda = 1/2`).
    pub fn new() -> Self {
        Self { lambda: 0.5 }
    }

    /// The Groot-Warren scheme with the given `lambda`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] unless `0 <= lambda <= 1`.
    pub fn groot_warren(lambda: f64) -> Result<Self, Error> {
        if !(0.0..=1.0).contains(&lambda) {
            return Err(Error::OutOfRange {
                name: "Groot-Warren lambda",
                value: lambda,
                range: "[0, 1]",
            });
        }
        Ok(Self { lambda })
    }

    /// The parameter `lambda`.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }
}

/// The serialised form of [`VelocityVerlet`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct VelocityVerletData {
    lambda: f64,
}

impl TryFrom<VelocityVerletData> for VelocityVerlet {
    type Error = Error;
    fn try_from(data: VelocityVerletData) -> Result<Self, Error> {
        Self::groot_warren(data.lambda)
    }
}

impl From<VelocityVerlet> for VelocityVerletData {
    fn from(vv: VelocityVerlet) -> Self {
        Self { lambda: vv.lambda }
    }
}

impl Integrator for VelocityVerlet {
    fn uses_predicted_velocities(&self) -> bool {
        self.lambda != 0.5
    }

    fn before_forces<S: Space>(&self, state: StepState<'_, S>) {
        let dt = state.dt;
        let predict = self.uses_predicted_velocities();
        for (k, (((r, v), &f), &s)) in state
            .positions
            .iter_mut()
            .zip(state.velocities.iter_mut())
            .zip(state.forces)
            .zip(state.species)
            .enumerate()
        {
            let a_dt = f * (dt * state.inverse_masses[s as usize]);
            *r += (*v + a_dt * 0.5) * dt;
            if predict {
                state.predicted_velocities[k] = *v + a_dt * self.lambda;
            }
            *v += a_dt * 0.5;
        }
    }

    fn after_forces<S: Space>(&self, state: StepState<'_, S>) {
        let half_dt = 0.5 * state.dt;
        for ((v, &f), &s) in state
            .velocities
            .iter_mut()
            .zip(state.forces)
            .zip(state.species)
        {
            *v += f * (half_dt * state.inverse_masses[s as usize]);
        }
    }
}

/// Shardlow's splitting (SSA) of the DPD equations (Shardlow, SIAM J. Sci. Comput. 24, 1267
/// (2003); as DL_MESO and LAMMPS's `fix shardlow`): velocity Verlet for the conservative force,
/// and the thermostat's dissipative and random forces integrated pair by pair
/// ([`PairThermostat::pair_impulse`], the S1 scheme) at the start of each step, before velocity
/// Verlet's first half.
///
/// Each pair update is stable at any time step and keeps an isolated pair at exactly `kT`, so the
/// temperature stays at the thermostat's where velocity Verlet's drifts with `gamma dt`
/// (docs/validation.md). The pairs are updated one after another, in an order fixed by the cells
/// (see the module docs), so the trajectory does not depend on the thread count. The pressure
/// tensor's dissipative and random parts are those of the step's impulses (over `dt`), at the
/// positions the step started from.
///
/// As data it is `{}`.
///
/// ```
/// use dpd::prelude::*;
/// let b = PeriodicBox::<D2>::cubic(6.0)?;
/// let mut sim = Simulation::builder(b)
///     .particles(ParticleSet::random_fluid(&b, 9.0, 1.0, 42)?)
///     .pair_force(SoftRepulsion::new(57.23 / 9.0, 1.0)?)
///     .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, PowerLaw::new(0.5)?)?)
///     .integrator(Shardlow)
///     .time_step(0.05)
///     .seed(1)
///     .build()?;
/// sim.run(200)?;
/// assert!((sim.kinetic_temperature() - 1.0).abs() < 0.1);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// [`PairThermostat::pair_impulse`]: crate::thermostat::PairThermostat::pair_impulse
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "crate::data::NoParameters", into = "crate::data::NoParameters")]
pub struct Shardlow;

impl Integrator for Shardlow {
    fn splits_thermostat(&self) -> bool {
        true
    }

    fn before_forces<S: Space>(&self, state: StepState<'_, S>) {
        VelocityVerlet::new().before_forces(state);
    }

    fn after_forces<S: Space>(&self, state: StepState<'_, S>) {
        VelocityVerlet::new().after_forces(state);
    }
}
