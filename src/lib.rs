//! # dpd: Dissipative Particle Dynamics for colloidal suspensions
//!
//! A library for DPD simulations in two and three dimensions (DPD reduced units throughout:
//! lengths in units of the cutoff scale, energies in units of `kT`'s scale, masses of a DPD
//! particle; every quantity is documented with its units). The physics follows the paper
//! "Investigation of particles size effects in DPD modelling of colloidal suspensions"; equation
//! numbers in the docs are that paper's.
//!
//! The parts are traits, composed by [`Simulation`] with static dispatch:
//!
//! | part | trait | shipped |
//! |---|---|---|
//! | weight functions (eqs 9-10) | [`weight::WeightFunction`] | [`weight::Linear`], [`weight::PowerLaw`] |
//! | conservative force (eq 2) | [`force::PairForce`] | [`force::SoftRepulsion`], [`force::NoForce`] |
//! | thermostat (eqs 3-8) | [`thermostat::PairThermostat`] | [`thermostat::DpdThermostat`], [`thermostat::MixtureThermostat`], [`thermostat::NoThermostat`] |
//! | integrator (eq 11) | [`integrate::Integrator`] | [`integrate::ExplicitEuler`], [`integrate::VelocityVerlet`], [`integrate::Shardlow`] |
//! | dimension | [`space::Space`] | [`space::D2`], [`space::D3`] |
//!
//! Random numbers are counter-based ([`rng`]): the noise of a pair at a step is a function of
//! the seed, the step and the two particle ids, so runs are reproducible bit for bit. Parameter
//! design from physics (compressibility, kinetic theory) is in [`params`]; observables in
//! [`observe`]; trajectory files and the thermo log in [`io`], written during a run by the
//! observer hook [`Simulation::run_observed`]. Sweeps over state points and seeds, one run per
//! core, saved as they finish and resumable, are in [`ensemble`].
//!
//! ```
//! use dpd::prelude::*;
//! let b = PeriodicBox::<D3>::cubic(5.0)?;
//! let mut sim = Simulation::builder(b)
//!     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 7)?)
//!     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
//!     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(2.0)?)?)
//!     .integrator(VelocityVerlet::groot_warren(0.65)?)
//!     .time_step(0.04)
//!     .build()?;
//! sim.run(100)?;
//! assert!((sim.kinetic_temperature() - 1.0).abs() < 0.2);
//! # Ok::<(), dpd::Error>(())
//! ```

pub mod body;
pub mod boundary;
mod data;
pub mod ensemble;
pub mod error;
pub mod force;
pub mod integrate;
pub mod io;
pub mod neighbor;
pub mod observe;
mod pair_loop;
mod parallel;
pub mod params;
pub mod particles;
pub mod rheology;
pub mod rng;
pub mod simulation;
pub mod space;
pub mod thermostat;
pub mod weight;

pub use error::Error;
/// glam, whose vectors and matrices (`DVec2`, `DVec3`, `DMat2`, `DMat3`) are the positions,
/// velocities and tensors of every signature: re-exported so that a user's glam is this one.
pub use glam;

/// The README's code, compiled and run as a doctest so that it stays true.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
pub use simulation::{Simulation, SimulationBuilder};

/// The common simulation: DPD's soft repulsion (eq 2), the DPD thermostat with a power-law
/// weight (eqs 3-10) and velocity Verlet (eq 11), with or without colloids (harmonic tethers).
/// It is the paper's solvent and suspensions, and Groot and Warren's fluid; a function that
/// takes or returns one names it in one word.
///
/// ```
/// use dpd::prelude::*;
///
/// /// The Groot-Warren fluid (rho = 3, a = 25, gamma = 4.5, kT = 1) in a box of edge `l`.
/// fn groot_warren(l: f64, seed: u64) -> Result<DpdSimulation<D3>, Error> {
///     let b = PeriodicBox::<D3>::cubic(l)?;
///     let weight = PowerLaw::new(2.0)?; // w_D = (1 - r)^2
///     Simulation::builder(b)
///         .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, seed)?)
///         .pair_force(SoftRepulsion::new(25.0, 1.0)?)
///         .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, weight)?)
///         .integrator(VelocityVerlet::groot_warren(0.65)?)
///         .time_step(0.04)
///         .seed(seed)
///         .build()
/// }
///
/// let mut sim = groot_warren(5.0, 7)?;
/// sim.run(200)?;
/// let p = sim.step_with_pressure()?.pressure();
/// assert!(p > 20.0 && p < 28.0); // Groot and Warren's equation of state gives 23.8
/// # Ok::<(), dpd::Error>(())
/// ```
pub type DpdSimulation<S> = Simulation<
    S,
    force::SoftRepulsion,
    thermostat::DpdThermostat<weight::PowerLaw>,
    integrate::VelocityVerlet,
>;

/// The types most simulations use.
pub mod prelude {
    pub use crate::DpdSimulation;
    pub use crate::boundary::PeriodicBox;
    pub use crate::error::Error;
    pub use crate::force::{NoForce, PairForce, SoftRepulsion, SpeciesPairTable};
    pub use crate::integrate::{ExplicitEuler, Integrator, Shardlow, VelocityVerlet};
    pub use crate::observe::{
        BlockAverage, MeanSquaredDisplacement, PressureTensor, RadialDistribution, TimeSeries,
    };
    pub use crate::particles::ParticleSet;
    pub use crate::simulation::{Simulation, SimulationBuilder, View};
    pub use crate::space::{D2, D3, Space};
    pub use crate::thermostat::{
        DpdThermostat, MixtureThermostat, NoThermostat, NoiseDistribution, PairThermostat,
    };
    pub use crate::weight::{Linear, PowerLaw, WeightFunction};
}
