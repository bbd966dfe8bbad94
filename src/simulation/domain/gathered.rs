//! The whole state of a decomposed run gathered in id order, for what needs all of it: the
//! state hash, observers, checkpoints, and the simulation given back to one process.

use super::{Decomposed, Transport, push_vector, vector};
use crate::body::Tether;
use crate::error::{DecompositionError, Error};
use crate::force::PairForce;
use crate::integrate::Integrator;
use crate::particles::ParticleSet;
use crate::simulation::checkpoint::checkpoint_legs;
use crate::simulation::view::{hash_bodies, hash_particles};
use crate::simulation::{Needs, Observer, Simulation};
use crate::space::Space;
use crate::thermostat::PairThermostat;
use serde::Serialize;
use std::path::Path;

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether, C: Transport>
    Decomposed<S, F, T, I, B, C>
{
    /// [`View::state_hash`](crate::simulation::View::state_hash) of the whole simulation, on every rank: equal to the hash of the
    /// same simulation run in one process.
    ///
    /// # Errors
    /// None yet; the `Result` leaves room for a transport that can fail.
    pub fn state_hash(&mut self) -> Result<u64, Error> {
        // Hashed on rank 0, which alone holds the whole state, and sent to the others as two
        // exact 32-bit halves (the largest of theirs, which send nothing larger).
        let mut all = Vec::new();
        self.gather(&mut all, Some(0));
        let rows = rows_by_id::<S>(&all);
        let states = rows
            .iter()
            .map(|w| (row_vector::<S>(w, POSITION), row_vector::<S>(w, VELOCITY)));
        let hash = hash_bodies(hash_particles::<S>(states), &self.local.bodies);
        drop(all);
        let mut half = |x: u64| {
            let own = if self.rank() == 0 { x as f64 } else { -1.0 };
            self.transport.max(own) as u64
        };
        Ok(half(hash >> 32) << 32 | half(hash & 0xffff_ffff))
    }

    /// The whole simulation, gathered on every rank: the one-process simulation this run
    /// is, to measure, write a checkpoint of, or run on alone.
    ///
    /// # Errors
    /// None yet; the `Result` leaves room for a transport that can fail.
    pub fn into_simulation(mut self) -> Result<Simulation<S, F, T, I, B>, Error> {
        let mut all = Vec::new();
        self.gather(&mut all, None);
        let mut sim = self.local;
        fill_from_gathered(&mut sim, &all);
        Ok(sim)
    }

    /// Every owned particle's id, species, position, velocity, force and predicted velocity
    /// (zero where not kept), from every rank, into `all` on rank `root`, or on every rank
    /// without one (read by `rows_by_id`).
    fn gather(&mut self, all: &mut Vec<f64>, root: Option<usize>) {
        let p = &self.local.particles;
        // A buffer of its own, freed after: this rank's whole part, not to be kept between
        // the gathers.
        let mut words = Vec::with_capacity(self.owned * (2 + 4 * S::DIM));
        for label in 0..self.owned {
            let slot = p.slot_of_id[label] as usize;
            words.extend([f64::from(p.ids[slot]), f64::from(p.species[slot])]);
            for v in [p.positions[slot], p.velocities[slot], p.forces[slot]] {
                push_vector::<S>(&mut words, v);
            }
            let predicted = p.predicted_velocities.get(slot).copied();
            push_vector::<S>(&mut words, predicted.unwrap_or(S::zero()));
        }
        match root {
            Some(root) => self.transport.gather(root, &words, all),
            None => self.transport.all_gather(&words, all),
        }
    }
}

impl<S, F, T, I, B, C> Decomposed<S, F, T, I, B, C>
where
    S: Space,
    F: PairForce + Clone,
    T: PairThermostat + Clone,
    I: Integrator + Clone,
    B: Tether + Clone,
    C: Transport,
{
    /// Advances `steps` time steps, calling `observer` after the steps it asks for with the
    /// whole simulation gathered in id order (the same state on every rank and at any rank
    /// count, so what it measures does not depend on the ranks), and its
    /// [`flush`](Observer::flush) at the end. Each rank calls its own observer; the state is
    /// gathered on the steps that any rank's observer asks for, so a rank's observer may ask
    /// for nothing (`None`, e.g. the trajectory writer on the ranks other than 0). Where only
    /// rank 0's observer asks, the state is gathered on rank 0 alone, and the other ranks
    /// never hold the whole system: observe on rank 0 for a system too large for one rank's
    /// share of memory. A gather costs about one step's worth of the whole system's
    /// particles: observe every so many steps.
    ///
    /// The pressure tensor, on the steps an observer asks for it, is the same on every rank and
    /// at any rank count: its pair virial is summed pair by pair in fixed point (multiples of
    /// `2^-20`) and added up over the ranks exactly, its kinetic part is the gathered state's.
    /// It agrees with the one-process run's to that rounding (one process sums the pairs of a
    /// cell in floating point first).
    ///
    /// # Errors
    /// As [`run`](Self::run); an observer's error (in `observe` or `flush`) on its rank, and
    /// [`Error::Remote`] naming that rank on the others.
    pub fn run_observed<O>(&mut self, steps: u64, observer: &mut O) -> Result<(), Error>
    where
        O: Observer<S> + ?Sized,
    {
        let mut snapshot: Option<Simulation<S, F, T, I, B>> = None;
        let run = (0..steps).try_for_each(|_| {
            let needs = observer.needs(self.local.step + 1);
            // Every rank takes the step with the virial when any observer asks for the
            // pressure: its sum over the ranks is a collective call.
            let asked = self.transport.max(match needs {
                Needs::Nothing => 0.0,
                Needs::State => 1.0,
                Needs::Pressure => 2.0,
            });
            let virial = if asked == 2.0 {
                Some(self.advance::<true>()?)
            } else {
                self.advance::<false>()?;
                None
            };
            if asked == 0.0 {
                return Ok(());
            }
            // Gathered on rank 0 alone unless another rank's observer asks too.
            let elsewhere = needs != Needs::Nothing && self.rank() != 0;
            let root = (self.transport.max(f64::from(u8::from(elsewhere))) == 0.0).then_some(0);
            let Some(sim) = self.gather_into(&mut snapshot, root) else {
                return self.agree_on(Ok(()));
            };
            let pressure = virial.map(|virial| sim.pressure_tensor_from(virial));
            let observed = match needs {
                Needs::Nothing => Ok(()),
                _ => observer.observe(sim, pressure.as_ref()),
            };
            self.agree_on(observed)
        });
        // The ranks stop together whatever failed: every rank gets here, and a rank whose
        // files could not be flushed is not left alone in the next collective call.
        let flushed = observer.flush();
        let flushed = self.agree_on(flushed);
        run.and(flushed)
    }

    /// The whole simulation gathered on rank `rank` (`None` on the others) while the run goes
    /// on: to measure, or to open files with. Collective. Only that rank holds the whole
    /// state; [`into_simulation`](Self::into_simulation) gives it to every rank.
    ///
    /// # Errors
    /// [`DecompositionError::NoSuchRank`] on every rank for a `rank` not in `0..ranks()`.
    #[expect(
        clippy::type_complexity,
        reason = "the simulation on one rank, none on the others, and room for a failing transport"
    )]
    pub fn snapshot(&mut self, rank: usize) -> Result<Option<Simulation<S, F, T, I, B>>, Error> {
        let ranks = self.ranks();
        if rank >= ranks {
            return Err(Error::Decomposition(DecompositionError::NoSuchRank {
                rank,
                ranks,
            }));
        }
        let mut snapshot = None;
        self.gather_into(&mut snapshot, Some(rank));
        Ok(snapshot)
    }

    /// The whole simulation gathered into `snapshot` on rank `root` (on every rank without
    /// one), made from this rank's on the first call and refilled after (its buffers kept);
    /// `None` on the other ranks.
    fn gather_into<'a>(
        &mut self,
        snapshot: &'a mut Option<Simulation<S, F, T, I, B>>,
        root: Option<usize>,
    ) -> Option<&'a Simulation<S, F, T, I, B>> {
        let mut all = std::mem::take(&mut self.spare_words);
        self.gather(&mut all, root);
        let here = root.is_none_or(|root| root == self.rank());
        let local = &self.local;
        let sim = here.then(|| {
            let sim = snapshot.get_or_insert_with(|| local.clone());
            sim.step = local.step;
            sim.periodic_box = local.periodic_box;
            sim.bodies.clone_from(&local.bodies);
            fill_from_gathered(sim, &all);
            &*sim
        });
        self.spare_words = all;
        sim
    }
}

impl<S, F, T, I, B, C> Decomposed<S, F, T, I, B, C>
where
    S: Space,
    F: PairForce + Clone + Serialize,
    T: PairThermostat + Clone + Serialize,
    I: Integrator + Clone + Serialize,
    B: Tether + Clone + Serialize,
    C: Transport,
{
    /// Saves the checkpoint of the whole run to `path`, written once, by rank 0, atomically:
    /// the one-process run's checkpoint ([`Simulation::save_checkpoint`]), which resumes at any
    /// rank count ([`SimulationBuilder::build_decomposed`](crate::SimulationBuilder::build_decomposed)) or in one process. Collective.
    ///
    /// # Errors
    /// As [`Checkpoint::save`](crate::simulation::Checkpoint::save) on rank 0, and [`Error::Remote`]
    /// naming rank 0 on the others.
    pub fn save_checkpoint(&mut self, path: &Path) -> Result<(), Error> {
        // From the rows gathered to rank 0, which alone holds the whole state, and only for
        // as long as it writes; no simulation of the whole (nor its neighbor lists) is made.
        let mut all = Vec::new();
        self.gather(&mut all, Some(0));
        let saved = if self.rank() == 0 {
            let rows = rows_by_id::<S>(&all);
            let vectors = |k: usize| rows.iter().map(|w| row_vector::<S>(w, k)).collect();
            let particles = ParticleSet {
                positions: vectors(POSITION),
                velocities: vectors(VELOCITY),
                species: rows.iter().map(|w| w[1] as u32).collect(),
            };
            // Shardlow's splitting, whose checkpoint keeps the neighbor reference, is not
            // decomposed.
            let checkpoint = self
                .local
                .checkpoint_with(particles, vectors(FORCE), Vec::new());
            drop(rows);
            drop(all);
            checkpoint.save(path)
        } else {
            Ok(())
        };
        self.agree_on(saved)
    }

    /// As [`run_observed`](Self::run_observed), saving a checkpoint to `path`
    /// ([`save_checkpoint`](Self::save_checkpoint)) after every step that is a multiple of
    /// `interval`, as [`Simulation::run_checkpointed`] does: a job that stops (a rank killed,
    /// a blow-up) leaves the checkpoint of the last multiple, from which it resumes bit for bit
    /// at any rank count.
    ///
    /// # Errors
    /// As [`Simulation::run_checkpointed`], on every rank alike.
    pub fn run_checkpointed<O>(
        &mut self,
        steps: u64,
        interval: u64,
        path: &Path,
        observer: &mut O,
    ) -> Result<(), Error>
    where
        O: Observer<S> + ?Sized,
    {
        for (leg, save) in checkpoint_legs(self.local.step, steps, interval)? {
            self.run_observed(leg, observer)?;
            if save {
                self.save_checkpoint(path)?;
            }
        }
        Ok(())
    }
}

/// The vectors of a gathered row, after its id and species, in this order.
const POSITION: usize = 0;
const VELOCITY: usize = 1;
const FORCE: usize = 2;
const PREDICTED_VELOCITY: usize = 3;

/// The vector `k` ([`POSITION`], ...) of a row of [`Decomposed::gather`]'s words.
fn row_vector<S: Space>(row: &[f64], k: usize) -> S::Vector {
    vector::<S>(&row[2 + k * S::DIM..])
}

/// The particles of [`Decomposed::gather`]'s words (id, species, and four vectors each), in
/// id order.
fn rows_by_id<S: Space>(all: &[f64]) -> Vec<&[f64]> {
    let mut rows: Vec<&[f64]> = all.chunks_exact(2 + 4 * S::DIM).collect();
    rows.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]));
    rows
}

/// `sim`'s particles replaced by the gathered ones of `all`, in id order, sorted by cell, with
/// their forces: the one-process simulation of the gathered state.
fn fill_from_gathered<S, F, T, I, B>(sim: &mut Simulation<S, F, T, I, B>, all: &[f64])
where
    S: Space,
    F: PairForce,
    T: PairThermostat,
    I: Integrator,
    B: Tether,
{
    let predicted = sim.integrator.uses_predicted_velocities();
    let rows = rows_by_id::<S>(all);
    sim.particles.clear();
    for w in &rows {
        sim.particles.push(
            w[0] as u32,
            w[1] as u32,
            row_vector::<S>(w, POSITION),
            row_vector::<S>(w, VELOCITY),
            predicted.then(|| row_vector::<S>(w, PREDICTED_VELOCITY)),
        );
    }
    sim.rebuild_neighbors();
    let p = &mut sim.particles;
    for (id, w) in rows.iter().enumerate() {
        p.forces[p.slot_of_id[id] as usize] = row_vector::<S>(w, FORCE);
    }
}
