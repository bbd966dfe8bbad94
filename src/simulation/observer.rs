//! The observer hook: code that [`Simulation::run_observed`] calls between steps, to write
//! trajectories, log observables or report progress.
//!
//! An [`Observer`] says, for each step, what it [`Needs`] after that step: nothing, the state,
//! or the state and the pressure tensor. The run loop evaluates the pair virial only on the
//! steps where some observer asks for the pressure, so a trajectory writer costs no virial and
//! a thermo log every 10 steps costs one virial per 10 steps. Observers compose: a tuple of
//! observers, a `Vec` of them (boxed trait objects included), an `Option` of one or `&mut` one
//! is an observer, and
//! [`every`] restricts one to every `K`-th step.
//!
//! ```
//! use dpd::prelude::*;
//! use dpd::simulation::{every, observe_fn};
//! let b = PeriodicBox::<D2>::cubic(5.0)?;
//! let mut sim = Simulation::builder(b)
//!     .particles(ParticleSet::random_fluid(&b, 4.0, 1.0, 3)?)
//!     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
//!     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(2.0)?)?)
//!     .time_step(0.02)
//!     .build()?;
//! let mut pressures = Vec::new();
//! let mut last_step = 0;
//! let mut observers = (
//!     // The pressure every 10 steps: the virial is evaluated on those steps only.
//!     every(10, observe_fn(|_, pressure| {
//!         pressures.push(pressure.ok_or(Error::Observable("no pressure"))?.pressure());
//!         Ok(())
//!     }).with_pressure())?,
//!     // A progress callback after every step (a progress bar's `set_position`, say).
//!     observe_fn(|sim, _| {
//!         last_step = sim.current_step();
//!         Ok(())
//!     }),
//! );
//! sim.run_observed(100, &mut observers)?;
//! drop(observers);
//! assert_eq!((pressures.len(), last_step), (10, 100));
//! # Ok::<(), dpd::Error>(())
//! ```

use super::{PressureTensor, Simulation, View};
use crate::body::Tether;
use crate::error::Error;
use crate::force::PairForce;
use crate::integrate::Integrator;
use crate::space::Space;
use crate::thermostat::PairThermostat;

/// What an observer needs after a step, from least to most costly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Needs {
    /// Not to be called after this step.
    Nothing,
    /// To be called with the state after the step.
    State,
    /// To be called with the state and the pressure tensor of the step (the run loop then
    /// evaluates the pair virial, as [`Simulation::step_with_pressure`] does).
    Pressure,
}

/// Code called by [`Simulation::run_observed`] after the steps it asks for, with a
/// [`View`] of the simulation in the space `S`: an observer works with any force, thermostat,
/// integrator and tether.
pub trait Observer<S: Space> {
    /// What the observer needs after step `step` (counted from the simulation's start, so the
    /// first step of a fresh simulation is 1). The default: the state after every step.
    fn needs(&self, step: u64) -> Needs {
        let _ = step;
        Needs::State
    }

    /// Called after each step for which [`needs`](Self::needs) was not [`Needs::Nothing`], with
    /// the simulation after that step and, when the observer (or another one observing the same
    /// step) asked for it, the pressure tensor of that step. `pressure` is never `None` when
    /// this observer asked for [`Needs::Pressure`].
    ///
    /// # Errors
    /// Any error: it stops the run, which returns it after calling [`flush`](Self::flush). An
    /// error of the observer's own type goes in [`Error::external`].
    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error>;

    /// Called once at the end of every [`Simulation::run_observed`], also when the run
    /// stopped on an error: write out whatever is buffered. The default does nothing.
    ///
    /// # Errors
    /// An I/O error while writing out.
    fn flush(&mut self) -> Result<(), Error> {
        Ok(())
    }
}

impl<S: Space, F: PairForce, T: PairThermostat, I: Integrator, B: Tether>
    Simulation<S, F, T, I, B>
{
    /// Advances `steps` time steps, calling `observer` after the steps it asks for, and its
    /// [`flush`](Observer::flush) at the end (also after an error). The virial is evaluated
    /// only on the steps where the observer needs the pressure; the steps in between cost what
    /// [`run`](Self::run) costs. The trajectory is bit-identical to that of `run`.
    ///
    /// # Errors
    /// As [`run`](Self::run); or the first error of the observer, which stops the run after
    /// the step it observed. Either way the error of the run comes first, then that of `flush`.
    pub fn run_observed<O>(&mut self, steps: u64, observer: &mut O) -> Result<(), Error>
    where
        O: Observer<S> + Send + ?Sized,
    {
        let threads = self.threads.same();
        let run = threads.install(|| {
            (0..steps).try_for_each(|_| match observer.needs(self.step + 1) {
                Needs::Nothing => self.advance::<false>().map(|_| ()),
                Needs::State => {
                    self.advance::<false>()?;
                    observer.observe(self, None)
                }
                Needs::Pressure => {
                    let virial = self.advance::<true>()?;
                    let pressure = self.pressure_tensor_from(virial);
                    observer.observe(self, Some(&pressure))
                }
            })
        });
        let flushed = observer.flush();
        run.and(flushed)
    }
}

/// An observer restricted to the steps that are multiples of `K`: made by [`every`].
#[derive(Debug, Clone)]
pub struct Every<O> {
    interval: u64,
    observer: O,
}

/// `observer` on every `interval`-th step only: steps `K, 2K, 3K, ...` counted from the
/// simulation's start (so a restarted run keeps the same sampling grid).
///
/// # Errors
/// [`Error::NotPositive`] for an interval of zero.
pub fn every<O>(interval: u64, observer: O) -> Result<Every<O>, Error> {
    if interval == 0 {
        return Err(Error::NotPositive {
            name: "observation interval (steps)",
            value: 0.0,
        });
    }
    Ok(Every { interval, observer })
}

impl<O> Every<O> {
    /// The interval `K` in steps.
    pub fn interval(&self) -> u64 {
        self.interval
    }

    /// The observer inside.
    pub fn inner(&self) -> &O {
        &self.observer
    }

    /// The observer inside, to inspect or take it after a run.
    pub fn into_inner(self) -> O {
        self.observer
    }
}

impl<S: Space, O: Observer<S>> Observer<S> for Every<O> {
    fn needs(&self, step: u64) -> Needs {
        if step.is_multiple_of(self.interval) {
            self.observer.needs(step)
        } else {
            Needs::Nothing
        }
    }

    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        self.observer.observe(sim, pressure)
    }

    fn flush(&mut self) -> Result<(), Error> {
        self.observer.flush()
    }
}

/// A closure as an observer: made by [`observe_fn`].
#[derive(Debug, Clone)]
pub struct ObserveFn<C> {
    callback: C,
    needs: Needs,
}

/// An observer that calls `callback(sim, pressure)` after every step (wrap it in [`every`] for
/// fewer); `pressure` is `None` unless [`with_pressure`](ObserveFn::with_pressure) asked for
/// it. For progress reports, samples of an observable, stopping criteria (return an error).
pub fn observe_fn<S, C>(callback: C) -> ObserveFn<C>
where
    S: Space,
    C: FnMut(&dyn View<S>, Option<&PressureTensor<S>>) -> Result<(), Error>,
{
    ObserveFn {
        callback,
        needs: Needs::State,
    }
}

impl<C> ObserveFn<C> {
    /// The same closure, called with the pressure tensor of each step it observes.
    #[must_use]
    pub fn with_pressure(self) -> Self {
        Self {
            needs: Needs::Pressure,
            ..self
        }
    }
}

impl<S, C> Observer<S> for ObserveFn<C>
where
    S: Space,
    C: FnMut(&dyn View<S>, Option<&PressureTensor<S>>) -> Result<(), Error>,
{
    fn needs(&self, _step: u64) -> Needs {
        self.needs
    }

    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        (self.callback)(sim, pressure)
    }
}

impl<S: Space, O: Observer<S> + ?Sized> Observer<S> for &mut O {
    fn needs(&self, step: u64) -> Needs {
        (**self).needs(step)
    }

    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        (**self).observe(sim, pressure)
    }

    fn flush(&mut self) -> Result<(), Error> {
        (**self).flush()
    }
}

impl<S: Space, O: Observer<S> + ?Sized> Observer<S> for Box<O> {
    fn needs(&self, step: u64) -> Needs {
        (**self).needs(step)
    }

    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        (**self).observe(sim, pressure)
    }

    fn flush(&mut self) -> Result<(), Error> {
        (**self).flush()
    }
}

/// An optional observer (an output file the user may or may not have asked for): `None`
/// observes nothing.
impl<S: Space, O: Observer<S>> Observer<S> for Option<O> {
    fn needs(&self, step: u64) -> Needs {
        self.as_ref().map_or(Needs::Nothing, |o| o.needs(step))
    }

    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        self.as_mut().map_or(Ok(()), |o| o.observe(sim, pressure))
    }

    fn flush(&mut self) -> Result<(), Error> {
        self.as_mut().map_or(Ok(()), |o| o.flush())
    }
}

/// Observers in a slice or `Vec` are called in order; each sees the steps it asked for.
impl<S: Space, O: Observer<S>> Observer<S> for [O] {
    fn needs(&self, step: u64) -> Needs {
        self.iter()
            .map(|o| o.needs(step))
            .max()
            .unwrap_or(Needs::Nothing)
    }

    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        let step = sim.current_step();
        self.iter_mut()
            .filter(|o| o.needs(step) != Needs::Nothing)
            .try_for_each(|o| o.observe(sim, pressure))
    }

    /// Flushes every observer, also after one failed, returning the first error.
    fn flush(&mut self) -> Result<(), Error> {
        let mut first = Ok(());
        for observer in self.iter_mut() {
            let result = observer.flush();
            if first.is_ok() {
                first = result;
            }
        }
        first
    }
}

impl<S: Space, O: Observer<S>> Observer<S> for Vec<O> {
    fn needs(&self, step: u64) -> Needs {
        self.as_slice().needs(step)
    }

    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        self.as_mut_slice().observe(sim, pressure)
    }

    fn flush(&mut self) -> Result<(), Error> {
        self.as_mut_slice().flush()
    }
}

/// Tuples of observers: called in order, each on the steps it asked for; `flush` flushes
/// every one and returns the first error.
macro_rules! tuple_observer {
    ($($name:ident),+) => {
        impl<S: Space, $($name: Observer<S>),+> Observer<S>
            for ($($name,)+)
        {
            fn needs(&self, step: u64) -> Needs {
                #[allow(non_snake_case)]
                let ($($name,)+) = self;
                Needs::Nothing $(.max($name.needs(step)))+
            }

            fn observe(
                &mut self,
                sim: &dyn View<S>,
                pressure: Option<&PressureTensor<S>>,
            ) -> Result<(), Error> {
                let step = sim.current_step();
                #[allow(non_snake_case)]
                let ($($name,)+) = self;
                $(
                    if $name.needs(step) != Needs::Nothing {
                        $name.observe(sim, pressure)?;
                    }
                )+
                Ok(())
            }

            fn flush(&mut self) -> Result<(), Error> {
                #[allow(non_snake_case)]
                let ($($name,)+) = self;
                Ok(()) $(.and($name.flush()))+
            }
        }
    };
}

tuple_observer!(O1);
tuple_observer!(O1, O2);
tuple_observer!(O1, O2, O3);
tuple_observer!(O1, O2, O3, O4);
tuple_observer!(O1, O2, O3, O4, O5);
tuple_observer!(O1, O2, O3, O4, O5, O6);
