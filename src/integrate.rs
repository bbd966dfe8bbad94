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
//! Shipped: [`ExplicitEuler`] (eq 11 of the paper) and [`VelocityVerlet`] with the Groot-Warren
//! parameter `lambda` (`lambda = 1/2` is plain velocity Verlet).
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
