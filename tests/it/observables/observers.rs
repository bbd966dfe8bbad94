//! The observer hook: `run_observed` gives the trajectory of `run` bit for bit, calls each
//! observer on exactly the steps it asks for, hands it the pressure tensor that
//! `step_with_pressure` gives on those steps (compared exactly with a twin simulation), stops
//! on an observer's error after flushing, and the thermo log's rows hold what the simulation
//! reports. Everything is deterministic (fixed seeds), so comparisons are exact.

use crate::common;

use dpd::Error;
use dpd::io::{ThermoLog, XyzReader, XyzWriter};
use dpd::observe::PressureTensor;
use dpd::prelude::*;
use dpd::simulation::{Needs, Observer, every, observe_fn};

fn fluid<S: Space>(edge: f64) -> DpdSimulation<S> {
    common::two_species_fluid(edge, 21)
}

/// An observer that records the steps it saw, whether it got a pressure, and its flushes.
#[derive(Default)]
struct Recorder {
    interval: u64,
    wants_pressure: bool,
    seen: Vec<(u64, Option<f64>)>,
    flushes: usize,
    fail_at: Option<u64>,
}

impl<S: Space> Observer<S> for Recorder {
    fn needs(&self, step: u64) -> Needs {
        match (step.is_multiple_of(self.interval), self.wants_pressure) {
            (false, _) => Needs::Nothing,
            (true, false) => Needs::State,
            (true, true) => Needs::Pressure,
        }
    }

    fn observe(
        &mut self,
        sim: &dyn View<S>,
        pressure: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        let step = sim.current_step();
        self.seen
            .push((step, pressure.map(PressureTensor::pressure)));
        if self.fail_at == Some(step) {
            return Err(Error::Observable("stop requested"));
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), Error> {
        self.flushes += 1;
        Ok(())
    }
}

fn recorder(interval: u64, wants_pressure: bool) -> Recorder {
    Recorder {
        interval,
        wants_pressure,
        ..Recorder::default()
    }
}

fn same_trajectory_and_pressures<S: Space>(edge: f64) {
    let (mut observed, mut plain, mut twin) =
        (fluid::<S>(edge), fluid::<S>(edge), fluid::<S>(edge));
    let mut observers = (recorder(4, false), recorder(6, true));
    observed.run_observed(24, &mut observers).expect("run");
    plain.run(24).expect("run");
    assert_eq!(observed.state_hash(), plain.state_hash(), "{}D", S::DIM);
    let (states, pressures) = observers;
    // The state-only observer gets a pressure only where the other one asked for it.
    let expected_states: Vec<u64> = (4..=24).step_by(4).collect();
    assert_eq!(
        states.seen.iter().map(|s| s.0).collect::<Vec<_>>(),
        expected_states
    );
    for &(step, pressure) in &states.seen {
        assert_eq!(pressure.is_some(), step % 6 == 0, "step {step}");
    }
    // The pressures are those of step_with_pressure on the same steps, exactly.
    let mut expected = Vec::new();
    for step in 1..=24u64 {
        if step % 6 == 0 {
            expected.push((
                step,
                Some(twin.step_with_pressure().expect("step").pressure()),
            ));
        } else {
            twin.step().expect("step");
        }
    }
    assert_eq!(pressures.seen, expected);
    assert_eq!((states.flushes, pressures.flushes), (1, 1));
}

#[test]
fn run_observed_follows_run_and_step_with_pressure_in_2d() {
    same_trajectory_and_pressures::<D2>(6.0);
}

#[test]
fn run_observed_follows_run_and_step_with_pressure_in_3d() {
    same_trajectory_and_pressures::<D3>(4.0);
}

#[test]
fn every_counts_steps_from_the_start_across_runs() {
    let mut sim = fluid::<D2>(6.0);
    let mut steps = Vec::new();
    let mut observer = every(
        5,
        observe_fn(|sim: &dyn View<D2>, _| {
            steps.push(sim.current_step());
            Ok(())
        }),
    )
    .expect("every");
    sim.run_observed(7, &mut observer).expect("run");
    sim.run_observed(9, &mut observer).expect("run");
    assert_eq!(steps, [5, 10, 15]);
    assert!(matches!(
        every(0, recorder(1, false)),
        Err(Error::NotPositive { .. })
    ));
}

#[test]
fn an_observer_error_stops_the_run_after_flushing_and_keeps_what_was_written() {
    let mut sim = fluid::<D3>(4.0);
    let path = std::env::temp_dir().join(format!("dpd-observers-{}.xyz", std::process::id()));
    let mut failing = recorder(1, false);
    failing.fail_at = Some(13);
    let mut observers: Vec<Box<dyn Observer<_> + Send>> = vec![
        Box::new(every(5, XyzWriter::create(&path).expect("xyz")).expect("every")),
        Box::new(failing),
    ];
    let error = sim.run_observed(100, &mut observers).unwrap_err();
    assert_eq!(error, Error::Observable("stop requested"));
    assert_eq!(sim.current_step(), 13);
    drop(observers);
    let frames: Vec<_> = XyzReader::<D3>::open(&path)
        .expect("open")
        .collect::<Result<_, _>>()
        .expect("the frames written before the error");
    assert_eq!(frames.iter().map(|f| f.step).collect::<Vec<_>>(), [5, 10]);
    std::fs::remove_file(path).ok();
}

#[test]
fn an_unstable_run_is_reported_and_the_observers_flushed() {
    let mut sim = fluid::<D2>(6.0);
    let mut observer = recorder(1, false);
    let b = *sim.periodic_box();
    // A time step far too large: the run blows up within a few steps.
    let mut wild = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 50.0, 1).expect("particles"))
        .pair_force(SoftRepulsion::new(1000.0, 1.0).expect("force"))
        .time_step(0.5)
        .build()
        .expect("simulation");
    let error = wild.run_observed(100, &mut observer).unwrap_err();
    assert!(matches!(error, Error::Unstable { .. }), "{error}");
    assert_eq!(observer.flushes, 1);
    sim.run_observed(3, &mut observer).expect("run");
    assert_eq!(observer.flushes, 2);
}

#[test]
fn the_thermo_log_rows_hold_what_the_simulation_reports() {
    let mut sim = fluid::<D3>(4.0);
    let mut twin = fluid::<D3>(4.0);
    let mut log = every(
        10,
        ThermoLog::new(Vec::new(), "memory", &sim, "a=25,30 gamma=4.5").expect("log"),
    )
    .expect("every");
    sim.run_observed(20, &mut log).expect("run");
    let text = String::from_utf8(log.into_inner().into_inner().expect("flush")).expect("utf-8");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4);
    assert_eq!(
        lines[0],
        "# dpd thermo log: dimension=3 particles=192 box=4x4x4 dt=0.03 seed=21 cutoff=1 \
         masses=1/1 thermostat_kT=1 a=25,30 gamma=4.5"
    );
    assert_eq!(
        lines[1],
        "step,time,kT,pressure,p_xx,p_yy,p_zz,p_xy,p_xz,p_yz,kinetic_energy,potential_energy"
    );
    twin.run(19).expect("run");
    let p = twin.step_with_pressure().expect("step");
    let row: Vec<f64> = lines[3]
        .split(',')
        .map(|x| x.parse().expect("a number"))
        .collect();
    let expected = [
        20.0,
        twin.time(),
        twin.kinetic_temperature(),
        p.pressure(),
        p.element(0, 0),
        p.element(1, 1),
        p.element(2, 2),
        p.element(0, 1),
        p.element(0, 2),
        p.element(1, 2),
        twin.kinetic_energy(),
        twin.potential_energy(),
    ];
    assert_eq!(row, expected);
}

#[test]
fn the_thermo_log_needs_a_pressure() {
    let sim = fluid::<D2>(6.0);
    let mut log = ThermoLog::new(Vec::new(), "memory", &sim, "").expect("log");
    assert_eq!(
        <ThermoLog<Vec<u8>> as Observer<D2>>::needs(&log, 1),
        Needs::Pressure
    );
    assert!(matches!(log.observe(&sim, None), Err(Error::Observable(_))));
}
