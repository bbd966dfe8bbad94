//! [`Simulation`]: particles, box, interactions and integrator composed into a running system.
//!
//! ```
//! use dpd::prelude::*;
//! // The paper's 2D solvent: n = 9, rc = 1, kT = 1, sigma = 3, s = 1/2, a from eq 30.
//! let b = PeriodicBox::<D2>::cubic(6.0)?;
//! let mut sim = Simulation::builder(b)
//!     .particles(ParticleSet::random_fluid(&b, 9.0, 1.0, 42)?)
//!     .pair_force(SoftRepulsion::new(57.23 / 9.0, 1.0)?)
//!     .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, PowerLaw::new(0.5)?)?)
//!     .integrator(VelocityVerlet::new())
//!     .time_step(0.01)
//!     .seed(1)
//!     .build()?;
//! sim.run(200)?;
//! assert_eq!(sim.current_step(), 200);
//! assert!((sim.kinetic_temperature() - 1.0).abs() < 0.2);
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::body::{Bodies, Coupling, HarmonicTether, Taken, Tether};

use crate::boundary::PeriodicBox;
use crate::error::Error;
use crate::force::PairForce;
use crate::integrate::{Integrator, StepState};
use crate::neighbor::VerletList;
use crate::pair_loop::{self, ForceWork, Interactions, PairInputs, PairVirial};
use crate::parallel::{Balance, Threads};
use crate::particles::Particles;
use crate::rng::NoiseStream;
use crate::space::Space;
use crate::thermostat::{NoThermostat, PairThermostat};

mod builder;
pub use builder::{FALLBACK_SKIN, SimulationBuilder};

mod checkpoint;
pub use checkpoint::{CHECKPOINT_FORMAT_VERSION, Checkpoint};

mod pairwise;
use pairwise::PairwiseWork;

mod observer;
pub use observer::{Every, Needs, ObserveFn, Observer, every, observe_fn};

mod pressure;
pub use pressure::PressureTensor;

mod summed;
pub use summed::{Part, SummedObservable, sample_view};

mod view;
pub use view::View;

mod domain;
#[cfg(feature = "mpi")]
pub use domain::MpiTransport;
pub use domain::{Decomposed, Sample, ThreadRanks, Transport};

/// What [`Error::Unstable`] says a particle did, one entry per check of the step (a decomposed
/// run's ranks agree on an error by its index).
const INSTABILITIES: [&str; 6] = [
    "is fast enough to cross the interaction cutoff in one step",
    "has a non-finite velocity",
    "is a constituent of a body whose motion became non-finite",
    "moved further than the interaction cutoff in one step",
    "has a non-finite position",
    "felt a pair force that is not finite or beyond 2^16 force units",
];

/// A running DPD simulation in the space `S`, with conservative force `F`, thermostat `T`,
/// integrator `I` and, for the constituents of rigid bodies, tether law `B` (all statically
/// dispatched).
#[derive(Debug, Clone)]
pub struct Simulation<S: Space, F, T, I, B = HarmonicTether> {
    periodic_box: PeriodicBox<S>,
    force: F,
    thermostat: T,
    integrator: I,
    tether: B,
    /// The rigid bodies (none for a plain fluid).
    bodies: Bodies<S>,
    dt: f64,
    step: u64,
    noise: NoiseStream,
    particles: Particles<S>,
    masses: Vec<f64>,
    inverse_masses: Vec<f64>,
    neighbors: VerletList<S>,
    cutoff: f64,
    neighbor_builds: u64,
    threads: Threads,
    /// How the particles are shared among the threads, from their measured speed.
    balance: Balance,
    /// Buffers of the pair loop.
    force_work: ForceWork<S>,
    /// Buffers of the pairwise stage.
    pairwise: PairwiseWork,
}

impl<S: Space, F, T, I, B> Simulation<S, F, T, I, B> {
    /// The tether law of the bodies' constituents.
    pub fn tether(&self) -> &B {
        &self.tether
    }

    /// The conservative pair force.
    pub fn pair_force(&self) -> &F {
        &self.force
    }

    /// The thermostat.
    pub fn thermostat(&self) -> &T {
        &self.thermostat
    }

    /// The integrator.
    pub fn integrator(&self) -> &I {
        &self.integrator
    }

    /// The number of threads the simulation runs on.
    pub fn thread_count(&self) -> usize {
        self.threads.count()
    }

    /// How many times the neighbor list was built (a measure of the skin's efficiency).
    pub fn neighbor_builds(&self) -> u64 {
        self.neighbor_builds
    }

    /// The Verlet-list skin in use: the one given to the builder, or by default about eight
    /// times the distance the fastest particle moves per step at the thermostat's temperature
    /// (or the initial velocities' if the thermostat has none), at most `rc / 2`, and in 3D
    /// zero when that exceeds `0.6 rc`; [`FALLBACK_SKIN`] when neither gives a temperature.
    /// Either way it is shrunk so that `cutoff + skin` is at most half the shortest box edge. The list is
    /// rebuilt once some particle has moved more than half the skin.
    pub fn neighbor_skin(&self) -> f64 {
        self.neighbors.skin()
    }
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether>
    Simulation<S, F, T, I, B>
{
    /// Advances one time step.
    ///
    /// # Errors
    /// [`Error::Unstable`] if a position or velocity became non-finite, a particle moved more
    /// than `cutoff + skin / 2` from where it was at the last neighbor build (so more than the
    /// cutoff in this step), a pair force is not finite or beyond `2^16`, or a particle is fast
    /// enough to cross the cutoff in one step. The state is then that of the failed step.
    pub fn step(&mut self) -> Result<(), Error> {
        self.run(1)
    }

    /// Advances one time step and returns the pressure tensor at its end, with the pair virial
    /// of the forces this step evaluated (the forces that act over the next step).
    ///
    /// # Errors
    /// As [`step`](Self::step).
    pub fn step_with_pressure(&mut self) -> Result<PressureTensor<S>, Error> {
        let threads = self.threads.same();
        let virial = threads.install(|| self.advance::<true>())?;
        Ok(self.pressure_tensor_from(virial))
    }

    /// Advances `steps` time steps.
    ///
    /// # Errors
    /// As [`step`](Self::step), naming the step that failed.
    pub fn run(&mut self, steps: u64) -> Result<(), Error> {
        let threads = self.threads.same();
        threads.install(|| (0..steps).try_for_each(|_| self.advance::<false>().map(|_| ())))
    }

    /// One time step, stage by stage.
    fn advance<const VIRIAL: bool>(&mut self) -> Result<PairVirial<S>, Error> {
        let step = self.step + 1;
        // The seam for velocities changed pair by pair: first, at the positions where the last
        // forces were evaluated (the neighbor structure holds them), as LAMMPS's fix shardlow
        // runs before fix nve. After the drift instead, the paper's solvent at dt = 0.08 ends
        // at kT = 1.027 where this order gives 1.004 (docs/validation.md).
        let split = if self.integrator.splits_thermostat() {
            Some(self.thermostat_pairwise::<VIRIAL>(step))
        } else {
            None
        };
        self.integrate_first_half();
        self.periodic_box.advance_shear(self.dt);
        self.bodies.first_half(self.dt, &self.periodic_box);
        self.wrap_positions();
        let moved2 = self.check_displacements(step)?;
        self.rebuild_if_needed(moved2);
        self.step = step;
        let predicted = self.integrator.uses_predicted_velocities();
        let mut virial = self.pair_forces::<VIRIAL>(predicted, &[])?;
        if let Some((dissipative, random)) = split {
            (virial.dissipative, virial.random) = (dissipative, random);
        }
        (virial.springs, virial.links) = self.couple_bodies::<VIRIAL>();
        self.integrate_second_half();
        self.bodies.second_half(self.dt);
        self.check_velocities(step)?;
        self.check_bodies(step)?;
        Ok(virial)
    }

    /// The integrator's first half ([`Integrator::before_forces`]), with the old forces.
    fn integrate_first_half(&mut self) {
        let integrator = &self.integrator;
        in_chunks(
            &self.threads,
            step_state(&mut self.particles, &self.inverse_masses, self.dt),
            &|state| integrator.before_forces(state),
        );
    }

    /// Puts every position back into the box; through a sheared boundary the x velocity (and
    /// the predicted one) changes by the velocity jump too.
    fn wrap_positions(&mut self) {
        let periodic_box = &self.periodic_box;
        in_chunks(
            &self.threads,
            step_state(&mut self.particles, &self.inverse_masses, self.dt),
            &|state| {
                for (k, r) in state.positions.iter_mut().enumerate() {
                    let (wrapped, dv) = periodic_box.wrap_moving(*r);
                    *r = wrapped;
                    if dv != 0.0 {
                        state.velocities[k][0] += dv;
                        if let Some(v) = state.predicted_velocities.get_mut(k) {
                            v[0] += dv;
                        }
                    }
                }
            },
        );
    }

    /// The largest squared displacement since the last neighbor build, or the error of `step`
    /// if a particle moved further than the list can follow (or a position is not finite).
    fn check_displacements(&self, step: u64) -> Result<f64, Error> {
        let moved2 = self.neighbors.max_displacement_squared(
            &self.periodic_box,
            &self.particles.positions,
            &self.threads,
        );
        let limit = self.cutoff + 0.5 * self.neighbors.skin();
        if moved2.is_nan() || moved2 > limit * limit {
            return Err(self.instability(step));
        }
        Ok(moved2)
    }

    /// Rebuilds the neighbor structure (sorting the particles) if some particle moved more
    /// than half the skin (`moved2` is the largest squared displacement).
    fn rebuild_if_needed(&mut self, moved2: f64) {
        if self.neighbors.needs_rebuild(&self.periodic_box, moved2) {
            self.rebuild_neighbors();
        }
    }

    /// The integrator's second half ([`Integrator::after_forces`]), with the new forces.
    fn integrate_second_half(&mut self) {
        let integrator = &self.integrator;
        in_chunks(
            &self.threads,
            step_state(&mut self.particles, &self.inverse_masses, self.dt),
            &|state| integrator.after_forces(state),
        );
    }

    /// The error of `step` if a velocity is not finite or fast enough to cross the cutoff in
    /// one step.
    fn check_velocities(&self, step: u64) -> Result<(), Error> {
        // A particle fast enough to cross the cutoff in one step would pass through others
        // without interacting; the displacement check alone misses one that moves by nearly a
        // whole box edge, which looks small through the minimum image.
        let reach2 = (self.cutoff / self.dt).powi(2);
        let velocities = &self.particles.velocities;
        let first_too_fast = self.threads.map_reduce(
            velocities.len(),
            |range| {
                let first = range.start;
                velocities[range]
                    .iter()
                    .position(|&v| {
                        let v2 = S::dot(v, v);
                        v2.is_nan() || v2 > reach2
                    })
                    .map_or(usize::MAX, |k| first + k)
            },
            usize::min,
            || usize::MAX,
        );
        if first_too_fast == usize::MAX {
            return Ok(());
        }
        let k = first_too_fast;
        let what = if S::is_finite(velocities[k]) {
            INSTABILITIES[0]
        } else {
            INSTABILITIES[1]
        };
        Err(Error::Unstable {
            step,
            id: self.particles.ids[k],
            what,
        })
    }

    /// The bodies' forces and torques from the pair forces just evaluated, and the tether
    /// forces added to the constituents'; the tether virial when `VIRIAL`.
    fn couple_bodies<const VIRIAL: bool>(&mut self) -> (S::Tensor, S::Tensor) {
        if self.bodies.is_empty() {
            return (S::zero_tensor(), S::zero_tensor());
        }
        let p = &mut self.particles;
        let [springs, links] = self.bodies.couple::<B, VIRIAL>(
            &self.threads,
            &self.periodic_box,
            &self.tether,
            Taken::All {
                slot_of: &p.slot_of_id,
            },
            &p.positions,
            &mut p.forces,
        );
        self.bodies.store_wrenches();
        (springs.tensor::<S>(), links.tensor::<S>())
    }

    /// The error of `step` if a body's state is no longer finite.
    fn check_bodies(&self, step: u64) -> Result<(), Error> {
        match self.bodies.first_non_finite() {
            None => Ok(()),
            Some(k) => Err(Error::Unstable {
                step,
                id: self.bodies.constituents(k)[0],
                what: INSTABILITIES[2],
            }),
        }
    }

    /// Recomputes [`particles().forces()`](Particles::forces) at the current positions and
    /// velocities with the noise of the current step, as a step does after moving the
    /// particles. The state is otherwise unchanged; useful to time the pair loop.
    ///
    /// # Errors
    /// [`Error::Unstable`] if a pair force is not finite or beyond `2^16` force units.
    pub fn evaluate_forces(&mut self) -> Result<(), Error> {
        self.pair_forces::<false>(false, &[])?;
        self.couple_bodies::<false>();
        Ok(())
    }

    fn instability(&self, step: u64) -> Error {
        let p = &self.particles;
        let moved = |k: usize| {
            let d = self
                .periodic_box
                .separation(p.positions[k], self.neighbors.reference(k));
            let d2 = S::dot(d, d);
            if d2.is_nan() { f64::INFINITY } else { d2 }
        };
        let k = (0..p.len())
            .max_by(|&a, &b| moved(a).total_cmp(&moved(b)))
            .unwrap_or(0);
        let what = if S::is_finite(p.positions[k]) {
            INSTABILITIES[3]
        } else {
            INSTABILITIES[4]
        };
        Error::Unstable {
            step,
            id: p.ids[k],
            what,
        }
    }

    /// Builds the neighbor structure from a checkpoint's last build: at the positions
    /// `reference` (in id order) and the shear offset then, so that the cells and their order
    /// are those of the run that wrote it. The particles must be in id order, as a new
    /// simulation's are.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] or [`Error::PositionOutsideBox`] for reference positions that
    /// do not fit the particles or the box (as the particles' own are checked);
    /// [`Error::NotFinite`] or [`Error::OutOfRange`] for an offset outside it.
    fn rebuild_neighbors_at(&mut self, reference: &[S::Vector], offset: f64) -> Result<(), Error> {
        let n = self.particles.len();
        if reference.len() != n {
            return Err(Error::LengthMismatch {
                name: "neighbor reference positions",
                got: reference.len(),
                expected: n,
            });
        }
        if let Some(id) = reference
            .iter()
            .position(|&r| !self.periodic_box.contains(r))
        {
            return Err(Error::PositionOutsideBox {
                index: id,
                position: format!("{:?}", reference[id]),
            });
        }
        let current = self.periodic_box;
        self.periodic_box = current.with_shear_offset(offset)?;
        let positions = std::mem::replace(&mut self.particles.positions, reference.to_vec());
        self.rebuild_neighbors();
        self.periodic_box = current;
        let p = &mut self.particles;
        for (id, &r) in positions.iter().enumerate() {
            p.positions[p.slot_of_id[id] as usize] = r;
        }
        Ok(())
    }

    fn rebuild_neighbors(&mut self) {
        let shares = self.neighbors.segments().iter().map(|s| s.particles.len());
        self.balance
            .update(shares.zip(self.force_work.take_busy_seconds()));
        self.neighbors.rebuild(
            &self.periodic_box,
            &mut self.particles,
            &self.threads,
            &self.balance,
        );
        self.neighbor_builds += 1;
    }

    /// The pair forces at the current positions, with the thermostat's unless the integrator
    /// splits it off, and their virial when `VIRIAL` (counted as [`PairInputs::owned`] says).
    fn pair_forces<const VIRIAL: bool>(
        &mut self,
        predicted: bool,
        owned: &[bool],
    ) -> Result<PairVirial<S>, Error> {
        let p = &mut self.particles;
        let velocities = if predicted {
            &p.predicted_velocities
        } else {
            &p.velocities
        };
        let inputs = PairInputs {
            positions: &p.positions,
            velocities,
            ids: &p.ids,
            species: &p.species,
            owned,
        };
        let noise = self.noise.at_step(self.step, self.dt);
        let pairs = Pairs {
            periodic_box: &self.periodic_box,
            neighbors: &self.neighbors,
            threads: &self.threads,
            inputs: &inputs,
            within_bodies: (!self.bodies.interact_within())
                .then(|| self.bodies.pairs_within(&p.slot_of_id)),
        };
        let force = &self.force;
        let work = &mut self.force_work;
        let forces = &mut p.forces;
        let result = if self.integrator.splits_thermostat() {
            let interactions = Interactions {
                force,
                thermostat: &NoThermostat,
                noise,
            };
            pairs.forces::<F, NoThermostat, VIRIAL>(&interactions, work, forces)
        } else {
            let thermostat = &self.thermostat;
            let interactions = Interactions {
                force,
                thermostat,
                noise,
            };
            pairs.forces::<F, T, VIRIAL>(&interactions, work, forces)
        };
        result.map_err(|slot| Error::Unstable {
            step: self.step,
            id: p.ids[slot],
            what: INSTABILITIES[5],
        })
    }

    fn pressure_tensor_from(&self, virial: PairVirial<S>) -> PressureTensor<S> {
        let p = &self.particles;
        let mean = view::mean_peculiar_velocity(self);
        let mut kinetic = S::zero_tensor();
        for (k, &s) in p.species.iter().enumerate() {
            let peculiar = self.peculiar_velocity(k) - mean;
            kinetic += S::scale_tensor(S::outer(peculiar, peculiar), self.masses[s as usize]);
        }
        self.pressure_from_parts(kinetic, mean, virial)
    }

    /// The pressure tensor from the particles' kinetic tensor `sum m V V` (peculiar velocities
    /// less their mean, `mean`), with the bodies' kinetic part, and the virial.
    pub(crate) fn pressure_from_parts(
        &self,
        mut kinetic: S::Tensor,
        mean: S::Vector,
        virial: PairVirial<S>,
    ) -> PressureTensor<S> {
        // Bodies driven by the springs' reactions carry momentum of their own.
        let b = &self.bodies;
        if b.coupling() == Coupling::Reaction {
            for ((&v, &r), &m) in b.velocities().iter().zip(b.positions()).zip(b.masses()) {
                let peculiar = v - self.periodic_box.streaming_velocity(r) - mean;
                kinetic += S::scale_tensor(S::outer(peculiar, peculiar), m);
            }
        }
        let inverse_volume = 1.0 / self.periodic_box.volume();
        PressureTensor::new(
            S::scale_tensor(kinetic, inverse_volume),
            S::scale_tensor(virial.conservative, inverse_volume),
            S::scale_tensor(virial.dissipative, inverse_volume),
            S::scale_tensor(virial.random, inverse_volume),
            S::scale_tensor(virial.springs, inverse_volume),
            S::scale_tensor(virial.links, inverse_volume),
        )
    }
}

/// What a force evaluation reads besides the interactions.
struct Pairs<'a, S: Space, W> {
    periodic_box: &'a PeriodicBox<S>,
    neighbors: &'a VerletList<S>,
    threads: &'a Threads,
    inputs: &'a PairInputs<'a, S>,
    /// The pairs within bodies, taken back out when the bodies' constituents do not interact.
    within_bodies: Option<W>,
}

impl<S: Space, W: Iterator<Item = (usize, usize)>> Pairs<'_, S, W> {
    /// The pair forces into `forces` and their virial when `VIRIAL`; the slot of a particle
    /// whose force is not finite or too large otherwise.
    fn forces<F: PairForce, U: PairThermostat, const VIRIAL: bool>(
        self,
        interactions: &Interactions<'_, F, U>,
        work: &mut ForceWork<S>,
        forces: &mut [S::Vector],
    ) -> Result<PairVirial<S>, usize> {
        let mut virial = pair_loop::evaluate::<S, F, U, VIRIAL>(
            self.periodic_box,
            self.neighbors,
            self.inputs,
            interactions,
            work,
            self.threads,
            forces,
        )?;
        if let Some(pairs) = self.within_bodies {
            pair_loop::subtract_pairs::<S, F, U, VIRIAL>(
                self.periodic_box,
                self.inputs,
                interactions,
                pairs,
                forces,
                &mut virial,
            );
        }
        Ok(virial)
    }
}

fn step_state<'a, S: Space>(
    p: &'a mut Particles<S>,
    inverse_masses: &'a [f64],
    dt: f64,
) -> StepState<'a, S> {
    StepState {
        positions: &mut p.positions,
        velocities: &mut p.velocities,
        predicted_velocities: &mut p.predicted_velocities,
        forces: &p.forces,
        species: &p.species,
        inverse_masses,
        dt,
    }
}

/// Calls `work` on consecutive runs of about [`Threads::share`] particles of `state`, in
/// parallel where possible (the integrator's contract: particles are independent within a half
/// step).
fn in_chunks<S: Space>(
    threads: &Threads,
    state: StepState<'_, S>,
    work: &(impl Fn(StepState<'_, S>) + Sync),
) {
    let share = threads.share(state.positions.len());
    in_runs(threads, state, share, work);
}

fn in_runs<S: Space>(
    threads: &Threads,
    state: StepState<'_, S>,
    share: usize,
    work: &(impl Fn(StepState<'_, S>) + Sync),
) {
    let n = state.positions.len();
    if threads.count() == 1 || n <= share {
        return work(state);
    }
    // Split at a multiple of the share, so that the runs are those of the other passes.
    let mid = share * n.div_ceil(share).div_ceil(2);
    let (positions_a, positions_b) = state.positions.split_at_mut(mid);
    let (velocities_a, velocities_b) = state.velocities.split_at_mut(mid);
    let predicted = state.predicted_velocities;
    let (predicted_a, predicted_b) =
        predicted.split_at_mut(if predicted.is_empty() { 0 } else { mid });
    let (forces_a, forces_b) = state.forces.split_at(mid);
    let (species_a, species_b) = state.species.split_at(mid);
    let half = |positions, velocities, predicted_velocities, forces, species| StepState {
        positions,
        velocities,
        predicted_velocities,
        forces,
        species,
        inverse_masses: state.inverse_masses,
        dt: state.dt,
    };
    let a = half(positions_a, velocities_a, predicted_a, forces_a, species_a);
    let b = half(positions_b, velocities_b, predicted_b, forces_b, species_b);
    threads.join(
        || in_runs(threads, a, share, work),
        || in_runs(threads, b, share, work),
    );
}
