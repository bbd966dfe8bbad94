//! Whole-system measures of a decomposed run summed over the ranks exactly, without gathering
//! the state: [`Decomposed::run_sampled`] and its [`Sample`].

use super::{Decomposed, Transport};
use crate::body::Tether;
use crate::error::Error;
use crate::force::PairForce;
use crate::integrate::Integrator;
use crate::pair_loop::{FixedTensor, PairVirial, add_fixed};
use crate::simulation::PressureTensor;
use crate::space::Space;
use crate::thermostat::PairThermostat;

/// The fixed-point scale of the mass and momentum sums: `2^30`, so that 10^7 particles moving
/// at tens of DPD velocity units still fit (8e9).
const MOMENTUM_SCALE: f64 = (1u64 << 30) as f64;
/// The fixed-point scale of the sum of the tethers' squared extensions: `2^40`, a resolution
/// a billionth of a stiff tether's `<|d|^2> = D kT / H` (`1e-3` at the paper's `H = 3000`),
/// with room for 10^7 tethers stretched 0.9 rc (8e6).
const EXTENSION_SCALE: f64 = (1u64 << 40) as f64;
/// The fixed-point scale of the energy sums: `2^30`, with room for 8.6e9 DPD energy units
/// (10^7 particles at 860 each).
const ENERGY_SCALE: f64 = (1u64 << 30) as f64;

/// The whole system after one step of a decomposed run, from sums over the ranks in fixed
/// point: the same bits on every rank and at any rank count, with no rank holding more than
/// its own particles. Each agrees with the one-process measure of the same state to the
/// rounding of its terms (`2^-31` mass and momentum units, `2^-21` for each particle's share
/// of the kinetic tensor, `2^-41` for each tether's squared extension, `2^-31` for each
/// particle's kinetic energy and each pair's and tether's potential energy); the bodies'
/// rotational temperature is one process's bit for bit, their translational one is taken about
/// the summed mean velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<S: Space> {
    /// The step just taken, counted from the simulation's start.
    pub step: u64,
    /// The particles' kinetic temperature ([`View::kinetic_temperature`](crate::simulation::View::kinetic_temperature)).
    pub kinetic_temperature: f64,
    /// The momentum of particles and bodies ([`View::momentum`](crate::simulation::View::momentum)).
    pub momentum: S::Vector,
    /// The pressure tensor of the step (as [`Simulation::step_with_pressure`](crate::simulation::Simulation::step_with_pressure)).
    pub pressure: PressureTensor<S>,
    /// The bodies' translational temperature about the particles' mean peculiar velocity
    /// ([`View::body_translational_temperature`](crate::simulation::View::body_translational_temperature));
    /// `None` without bodies.
    pub body_translational_temperature: Option<f64>,
    /// The bodies' rotational temperature
    /// ([`Bodies::rotational_temperature`](crate::body::Bodies::rotational_temperature));
    /// `None` without bodies.
    pub body_rotational_temperature: Option<f64>,
    /// The constituents' mean squared tether extension
    /// ([`View::mean_squared_extension`](crate::simulation::View::mean_squared_extension));
    /// `None` without bodies.
    pub mean_squared_extension: Option<f64>,
    /// The kinetic energy of particles and bodies
    /// ([`View::kinetic_energy`](crate::simulation::View::kinetic_energy)).
    pub kinetic_energy: f64,
    /// The potential energy of the pairs and the tethers
    /// ([`View::potential_energy`](crate::simulation::View::potential_energy)).
    pub potential_energy: f64,
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether, C: Transport>
    Decomposed<S, F, T, I, B, C>
{
    /// Advances `steps` time steps and calls `sample` on every rank after each step whose
    /// number is a multiple of `interval` (counted from the simulation's start, as
    /// [`every`](crate::simulation::every) counts), with the whole system's [`Sample`], summed
    /// over the ranks: the time series of a thermostat check or a viscosity measurement at the
    /// cost of two small reductions per sample, where [`run_observed`](Self::run_observed)
    /// gathers the whole state. The trajectory is that of [`run`](Self::run).
    ///
    /// ```
    /// use dpd::prelude::*;
    /// use dpd::simulation::ThreadRanks;
    /// let b = PeriodicBox::<D2>::cubic(12.0)?;
    /// let build = || {
    ///     Simulation::builder(b)
    ///         .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 7)?)
    ///         .pair_force(SoftRepulsion::new(25.0, 1.0)?)
    ///         .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, Linear)?)
    ///         .time_step(0.02)
    ///         .threads(1)
    ///         .build()
    /// };
    /// let samples = |ranks| -> Result<Vec<_>, Error> {
    ///     std::thread::scope(|scope| {
    ///         let runs: Vec<_> = ThreadRanks::new(ranks)
    ///             .into_iter()
    ///             .map(|rank| {
    ///                 scope.spawn(move || -> Result<_, Error> {
    ///                     let mut run = build()?.decompose(rank)?;
    ///                     let mut pressures = Vec::new();
    ///                     run.run_sampled(50, 10, |s| Ok(pressures.push(s.pressure.pressure())))?;
    ///                     Ok(pressures)
    ///                 })
    ///             })
    ///             .collect();
    ///         // Rank 0's samples (every rank has the same).
    ///         runs.into_iter().map(|r| r.join().unwrap()).next().unwrap()
    ///     })
    /// };
    /// let two = samples(2)?;
    /// assert_eq!(two.len(), 5);
    /// assert_eq!(two, samples(3)?);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`run`](Self::run); [`Error::NotPositive`] for an `interval` of 0 (on every rank,
    /// before any step); an error of `sample` on its rank, and [`Error::Remote`] naming that
    /// rank on the others.
    pub fn run_sampled(
        &mut self,
        steps: u64,
        interval: u64,
        mut sample: impl FnMut(&Sample<S>) -> Result<(), Error>,
    ) -> Result<(), Error> {
        if interval == 0 {
            return Err(Error::NotPositive {
                name: "sampling interval (steps)",
                value: 0.0,
            });
        }
        for _ in 0..steps {
            if !(self.local.step + 1).is_multiple_of(interval) {
                self.advance::<false>()?;
                continue;
            }
            let virial = self.advance::<true>()?;
            let measured = self.sample(virial);
            self.agree_on(sample(&measured))?;
        }
        Ok(())
    }

    /// The [`Sample`] of the step just taken, whose virial (summed over the ranks) is `virial`.
    /// Collective: two exact sums, the particles' mass, momenta and kinetic energy with the
    /// energies of the pairs whose smaller id is owned here and the squared extensions and
    /// energies of the tethers of the constituents owned here first, then the particles'
    /// kinetic tensor about the mean peculiar velocity. The bodies' temperatures and energies
    /// need no sum: every rank holds every body.
    fn sample(&mut self, virial: PairVirial<S>) -> Sample<S> {
        let sim = &self.local;
        let (p, b) = (&sim.particles, &sim.periodic_box);
        let owned = &p.slot_of_id[..self.owned];
        let mass = |slot: usize| sim.masses[p.species[slot] as usize];
        let peculiar = |slot: usize| p.velocities[slot] - b.streaming_velocity(p.positions[slot]);
        let components = |v: S::Vector| (0..S::DIM).map(move |d| v[d]);
        // The particles' mass, peculiar momentum and momentum (three words each), the squared
        // extensions, the particles' kinetic energy and the potential energy.
        let mut sums = [0; 10];
        for &slot in owned {
            let (slot, m) = (slot as usize, mass(slot as usize));
            let (peculiar, momentum) = (peculiar(slot) * m, p.velocities[slot] * m);
            add_fixed(&mut sums[0..1], [m], MOMENTUM_SCALE);
            add_fixed(&mut sums[1..4], components(peculiar), MOMENTUM_SCALE);
            add_fixed(&mut sums[4..7], components(momentum), MOMENTUM_SCALE);
            let v = p.velocities[slot];
            add_fixed(&mut sums[8..9], [0.5 * m * S::dot(v, v)], ENERGY_SCALE);
        }
        for d2 in sim.bodies.squared_extensions(self.owned_constituents.len()) {
            add_fixed(&mut sums[7..8], [d2], EXTENSION_SCALE);
            add_fixed(&mut sums[9..10], [sim.tether.energy(d2)], ENERGY_SCALE);
        }
        // A pair across a face is on both ranks: counted where its smaller id is owned, as the
        // virial is.
        let owns = &self.owns;
        sim.for_each_pair_energy(|i, j, energy| {
            if owns[if p.ids[i] < p.ids[j] { i } else { j }] {
                add_fixed(&mut sums[9..10], [energy], ENERGY_SCALE);
            }
        });
        self.transport.sum(&mut sums);
        let vector = |words: &[i64]| {
            let c: [f64; 3] = std::array::from_fn(|d| words[d] as f64 / MOMENTUM_SCALE);
            S::from_components(&c)
        };
        let particles = self.particles as f64;
        let total_mass = sums[0] as f64 / MOMENTUM_SCALE;
        let mean = vector(&sums[1..4]) * (1.0 / total_mass);
        let momentum = vector(&sums[4..7]) + sim.bodies.momentum();
        let mut kinetic = FixedTensor::default();
        for &slot in owned {
            let (slot, m) = (slot as usize, mass(slot as usize));
            let v = peculiar(slot) - mean;
            kinetic.add::<S>(S::scale_tensor(S::outer(v, v), m));
        }
        self.transport.sum(&mut kinetic.0);
        let kinetic = kinetic.tensor::<S>();
        let trace: f64 = (0..S::DIM).map(|d| S::tensor_element(kinetic, d, d)).sum();
        let bodies = &sim.bodies;
        let constituents = bodies.constituent_count();
        Sample {
            step: sim.step,
            kinetic_temperature: trace / (S::DIM as f64 * (particles - 1.0)),
            momentum,
            pressure: sim.pressure_from_parts(kinetic, mean, virial),
            body_translational_temperature: bodies
                .translational_temperature(|r| mean + b.streaming_velocity(r)),
            body_rotational_temperature: bodies.rotational_temperature(),
            mean_squared_extension: (constituents > 0)
                .then(|| sums[7] as f64 / EXTENSION_SCALE / constituents as f64),
            kinetic_energy: sums[8] as f64 / ENERGY_SCALE
                + bodies.translational_energy()
                + bodies.rotational_energy(),
            potential_energy: sums[9] as f64 / ENERGY_SCALE,
        }
    }
}
