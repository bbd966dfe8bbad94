//! Domain decomposition (src/simulation/domain): a run shared by 1 to 4 ranks, each a thread
//! here (`ThreadRanks`; tests/mpi.rs runs the same under `mpirun`), has the trajectory of one
//! process bit for bit, in 2D and 3D, with velocity Verlet and Groot and Warren's predicted
//! velocities, periodic and sheared, with rigid bodies, at 1 and 2 threads per rank, through rebuilds that move particles between
//! ranks; gathered back, it runs on alone as if never shared; bad input is refused on every
//! rank.

mod summed;

use dpd::error::DecompositionError;
use dpd::prelude::*;
use dpd::simulation::{Decomposed, ThreadRanks};

/// A dense, hot fluid (so that particles cross between slabs between rebuilds) in a box of
/// edge `edge`.
fn fluid<S: Space>(
    edge: f64,
    lambda: f64,
    threads: usize,
    seed: u64,
) -> Result<DpdSimulation<S>, Error> {
    sheared_fluid(edge, lambda, 0.0, threads, seed)
}

/// [`fluid`] sheared at `rate` by Lees-Edwards boundaries (periodic at rate zero).
fn sheared_fluid<S: Space>(
    edge: f64,
    lambda: f64,
    rate: f64,
    threads: usize,
    seed: u64,
) -> Result<DpdSimulation<S>, Error> {
    fluid_in(PeriodicBox::<S>::cubic(edge)?, lambda, rate, threads, seed)
}

/// [`sheared_fluid`] in the box `b`.
fn fluid_in<S: Space>(
    b: PeriodicBox<S>,
    lambda: f64,
    rate: f64,
    threads: usize,
    seed: u64,
) -> Result<DpdSimulation<S>, Error> {
    fluid_builder(b, lambda, rate, threads, seed)?.build()
}

/// The builder of [`fluid_in`].
fn fluid_builder<S: Space>(
    b: PeriodicBox<S>,
    lambda: f64,
    rate: f64,
    threads: usize,
    seed: u64,
) -> Result<Builder<S>, Error> {
    let builder = Simulation::builder(b);
    let builder = if rate == 0.0 {
        builder
    } else {
        builder.shear_rate(rate)
    };
    Ok(builder
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.5, 11)?)
        .pair_force(SoftRepulsion::new(25.0, 1.0)?)
        .thermostat(thermostat()?)
        .integrator(if lambda == 0.5 {
            VelocityVerlet::new()
        } else {
            VelocityVerlet::groot_warren(lambda)?
        })
        .time_step(0.03)
        .seed(seed)
        .threads(threads))
}

/// The paper's thermostat of these runs: sigma = 3, kT = 1, rc = 1, `w_D = (1 - r)^(1/2)`.
fn thermostat() -> Result<DpdThermostat<PowerLaw>, Error> {
    DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, PowerLaw::new(0.5)?)
}

/// Runs `work` on each of `ranks` thread-ranks and returns their results in rank order.
fn on_ranks<R: Send>(ranks: usize, work: impl Fn(ThreadRanks) -> R + Sync) -> Vec<R> {
    std::thread::scope(|scope| {
        let runs: Vec<_> = ThreadRanks::new(ranks)
            .into_iter()
            .map(|rank| scope.spawn(|| work(rank)))
            .collect();
        runs.into_iter().map(|r| r.join().expect("rank")).collect()
    })
}

type Builder<S> = SimulationBuilder<
    S,
    SoftRepulsion,
    DpdThermostat<PowerLaw>,
    VelocityVerlet,
    dpd::body::HarmonicTether,
>;

type Run<S> = Decomposed<
    S,
    SoftRepulsion,
    DpdThermostat<PowerLaw>,
    VelocityVerlet,
    dpd::body::HarmonicTether,
    ThreadRanks,
>;

fn check_against_one_process<S: Space>(edge: f64, lambda: f64, rate: f64) {
    let steps = 120;
    let mut alone = sheared_fluid::<S>(edge, lambda, rate, 1, 5).expect("simulation");
    alone.run(steps).expect("run");
    let expected = alone.state_hash();
    let builds = alone.neighbor_builds();
    assert!(
        builds > 3,
        "only {builds} neighbor builds: no migration tested"
    );
    for ranks in 1..=4 {
        for threads in [1, 2] {
            let results = on_ranks(ranks, |rank| {
                let mut run: Run<S> = sheared_fluid::<S>(edge, lambda, rate, threads, 5)
                    .expect("simulation")
                    .decompose(rank)
                    .expect("decomposed");
                run.run(steps / 2).expect("run");
                let ghosts = run.ghost_particles();
                run.run(steps / 2).expect("run");
                let hash = run.state_hash().expect("hash");
                (hash, run.owned_particles(), ghosts)
            });
            let owned: usize = results.iter().map(|r| r.1).sum();
            assert_eq!(
                owned,
                alone.particles().len(),
                "{ranks} ranks own every particle once"
            );
            for (rank, (hash, _, ghosts)) in results.iter().enumerate() {
                assert_eq!(
                    *hash,
                    expected,
                    "{}D, lambda {lambda}, shear rate {rate}: rank {rank} of {ranks} at {threads} threads",
                    S::DIM
                );
                assert_eq!(*ghosts > 0, ranks > 1, "rank {rank} of {ranks}");
            }
        }
    }
}

#[test]
fn a_decomposed_2d_run_is_the_one_process_run_bit_for_bit() {
    check_against_one_process::<D2>(12.0, 0.5, 0.0);
    check_against_one_process::<D2>(12.0, 0.65, 0.0);
}

#[test]
fn a_decomposed_3d_run_is_the_one_process_run_bit_for_bit() {
    check_against_one_process::<D3>(6.0, 0.5, 0.0);
    check_against_one_process::<D3>(6.0, 0.65, 0.0);
}

/// Under Lees-Edwards shear: in 2D the slabs cut the gradient axis, so the sheared boundary
/// runs between the first and the last rank; in 3D they cut the vorticity axis. At this rate
/// the offset crosses the box twice in the run, so the images move across the ghosts.
#[test]
fn a_decomposed_sheared_run_is_the_one_process_run_bit_for_bit() {
    check_against_one_process::<D2>(12.0, 0.65, 0.6);
    check_against_one_process::<D3>(6.0, 0.5, 0.6);
}

/// Grids that cut two or three axes: 9 ranks cut the 2D box 3 x 3 (slabs of 12 / 9 would
/// hold more ghosts), 8 ranks cut the 3D box 1 x 2 x 4, sheared or not (a sheared box keeps its
/// flow axis whole), a box 12 x 12 x 6 given the grid 2 x 2 x 2, sheared boxes given grids that
/// cut the flow axis, and suspensions; each ghost of an edge or a corner is passed on through
/// two or three stages, and a particle crossing one moves through them. Bit for bit the
/// one-process run, every particle owned once.
#[test]
fn a_grid_of_ranks_is_the_one_process_run_bit_for_bit() {
    fn check<S: Space>(
        build: impl Fn() -> Result<DpdSimulation<S>, Error> + Sync,
        ranks: usize,
        grid: &[usize],
        given: bool,
    ) {
        let steps = 120;
        let mut alone = build().expect("simulation");
        alone.run(steps).expect("run");
        assert!(alone.neighbor_builds() > 3, "no migration tested");
        let results = on_ranks(ranks, |rank| {
            let sim = build().expect("simulation");
            let mut run: Run<S> = if given {
                sim.decompose_on_grid(rank, grid)
            } else {
                sim.decompose(rank)
            }
            .expect("decomposed");
            run.run(steps).expect("run");
            let hash = run.state_hash().expect("hash");
            (hash, run.owned_particles(), run.grid().to_vec())
        });
        let owned: usize = results.iter().map(|r| r.1).sum();
        assert_eq!(owned, alone.particles().len());
        for (hash, _, shape) in &results {
            assert_eq!(shape, grid);
            assert_eq!(*hash, alone.state_hash(), "{grid:?}");
        }
    }
    check(|| fluid::<D2>(12.0, 0.65, 1, 5), 9, &[3, 3], false);
    check(|| fluid::<D3>(6.0, 0.5, 1, 5), 8, &[1, 2, 4], false);
    check(
        || sheared_fluid::<D3>(6.0, 0.65, 0.6, 1, 5),
        8,
        &[1, 2, 4],
        false,
    );
    let deep = || {
        let b = PeriodicBox::<D3>::new(dpd::glam::DVec3::new(12.0, 12.0, 6.0))?;
        fluid_in(b, 0.5, 0.0, 1, 5)
    };
    check(deep, 8, &[2, 2, 2], true);
    // Sheared, with the flow axis cut: the rows at the sheared boundary hold the whole width of
    // the row across as ghosts (one row: the ghosts of the row itself), and a particle that
    // crosses the boundary moves to the rank the offset points to.
    let grids: [&[usize]; 7] = [
        &[2, 1],
        &[2, 2],
        &[3, 2],
        &[2, 3],
        &[2, 1, 1],
        &[2, 2, 1],
        &[2, 1, 2],
    ];
    for grid in grids {
        let ranks = grid.iter().product();
        if grid.len() == 2 {
            check(
                || sheared_fluid::<D2>(12.0, 0.65, 0.6, 1, 5),
                ranks,
                grid,
                true,
            );
        } else {
            check(
                || sheared_fluid::<D3>(6.0, 0.5, 0.6, 1, 5),
                ranks,
                grid,
                true,
            );
        }
    }
    use dpd::body::{BodyShape, Coupling};
    let disc = || BodyShape::filled_disc(3.0, 3.0);
    check(
        || suspension::<D2>(20.0, disc()?, 1, Coupling::Reaction, 0.0),
        9,
        &[3, 3],
        false,
    );
    let cube = || BodyShape::cube(0.3, false);
    check(
        || suspension::<D3>(6.0, cube()?, 6, Coupling::Reaction, 0.0),
        8,
        &[1, 2, 4],
        false,
    );
    let discs = || BodyShape::paper_disc(4, 3.0);
    check(
        || suspension::<D2>(12.0, discs()?, 12, Coupling::Reaction, 0.6),
        4,
        &[2, 2],
        true,
    );
}

/// Gathered after some steps and run on in one process, a decomposed run ends where the
/// one-process run does; and the gathered simulation is that run's state (its measures are
/// that run's, to the rounding of sums taken in another order).
#[test]
fn a_gathered_run_goes_on_alone_as_if_never_shared() {
    let mut alone = fluid::<D2>(12.0, 0.65, 1, 9).expect("simulation");
    alone.run(40).expect("run");
    let halfway = alone.kinetic_temperature();
    alone.run(40).expect("run");
    let results = on_ranks(3, |rank| {
        let mut run: Run<D2> = fluid::<D2>(12.0, 0.65, 1, 9)
            .expect("simulation")
            .decompose(rank)
            .expect("decomposed");
        run.run(40).expect("run");
        let mut sim = run.into_simulation().expect("gathered");
        let temperature = sim.kinetic_temperature();
        sim.run(40).expect("run");
        (temperature, sim.state_hash())
    });
    for (temperature, hash) in results {
        // A sum over the particles in another order: equal to rounding.
        assert!(
            (temperature - halfway).abs() < 1e-12 * halfway,
            "{temperature} {halfway}"
        );
        assert_eq!(hash, alone.state_hash());
    }
}

/// A checkpoint of a run on two ranks (gathered, so written once) restarts on three, and the
/// run ends where the one-process run does; both ways in (a built simulation decomposed, and
/// built decomposed), for the run and for the restart.
#[test]
fn a_checkpoint_of_two_ranks_restarts_on_three_bit_for_bit() {
    let mut alone = sheared_fluid::<D2>(12.0, 0.65, 0.3, 1, 4).expect("simulation");
    alone.run(80).expect("run");
    for built in [false, true] {
        let share = |builder: Builder<D2>, rank| -> Result<Run<D2>, Error> {
            match built {
                false => builder.build()?.decompose(rank),
                true => builder.build_decomposed(rank),
            }
        };
        let checkpoints = on_ranks(2, |rank| {
            let builder = fluid_builder::<D2>(PeriodicBox::cubic(12.0)?, 0.65, 0.3, 1, 4)?;
            let mut run = share(builder, rank)?;
            run.run(40)?;
            Ok::<_, Error>(run.into_simulation()?.checkpoint())
        });
        let checkpoints: Vec<_> = checkpoints.into_iter().map(|c| c.expect("run")).collect();
        assert_eq!(checkpoints[0], checkpoints[1]);
        let text = serde_json::to_string(&checkpoints[0]).expect("saved");
        let hashes = on_ranks(3, |rank| {
            let checkpoint = serde_json::from_str(&text).expect("read back");
            let builder = SimulationBuilder::from_checkpoint(checkpoint).threads(2);
            let mut run = share(builder, rank).expect("resumed");
            run.run(40).expect("run");
            run.state_hash().expect("hash")
        });
        assert_eq!(hashes, [alone.state_hash(); 3], "built decomposed: {built}");
    }
}

/// Built decomposed, each rank taking only its share of the input, a run is the one-process
/// run bit for bit, initial forces included: the 2D sheared fluid with predicted velocities,
/// the 3D fluid, a sheared suspension of discs and one of 3D cubes, at 1 to 4 ranks (its
/// checkpoints: `a_checkpoint_of_two_ranks_restarts_on_three_bit_for_bit`). Every particle is
/// held once as owned, and a rank of several holds fewer than all particles.
#[test]
fn a_run_built_decomposed_is_the_one_process_run_bit_for_bit() {
    use dpd::body::{BodyShape, Coupling};
    fn check<S: Space>(builder: impl Fn() -> Result<Builder<S>, Error> + Sync) {
        let steps = 60;
        let mut alone = builder().and_then(|b| b.build()).expect("simulation");
        alone.run(steps).expect("run");
        let n = alone.particles().len();
        for ranks in 1..=4 {
            let runs = on_ranks(ranks, |rank| {
                let mut run: Run<S> = builder()
                    .and_then(|b| b.build_decomposed(rank))
                    .expect("decomposed");
                let held = run.owned_particles() + run.ghost_particles();
                run.run(steps).expect("run");
                let owned = run.owned_particles();
                (run.state_hash().expect("hash"), owned, held)
            });
            let label = format!("{}D, {ranks} ranks", S::DIM);
            assert!(runs.iter().all(|r| r.0 == alone.state_hash()), "{label}");
            assert_eq!(runs.iter().map(|r| r.1).sum::<usize>(), n, "{label}");
            assert!(ranks == 1 || runs.iter().all(|r| r.2 < n), "{label}");
        }
    }
    check(|| fluid_builder::<D2>(PeriodicBox::cubic(12.0)?, 0.65, 0.3, 1, 4));
    check(|| fluid_builder::<D3>(PeriodicBox::cubic(6.0)?, 0.5, 0.0, 2, 4));
    check(|| {
        let disc = BodyShape::paper_disc(4, 3.0)?;
        suspension_builder::<D2>(12.0, disc, 12, Coupling::Reaction, 0.3)
    });
    check(|| suspension_builder::<D3>(6.0, BodyShape::cube(0.3, false)?, 6, Coupling::Paper, 0.0));
}

/// A rank that starts with no particle at all (every particle in the lower half of the box,
/// two slabs along y) holds ghosts and then the particles that move in, under Groot and
/// Warren's predicted velocities, bit for bit the one-process run; and a run checkpointed as
/// it goes, observed on rank 0 alone (gathered there only), writes the one-process checkpoint
/// and samples the one-process temperatures.
#[test]
fn an_empty_rank_and_a_checkpointed_run_observed_on_rank_0_are_the_one_process_run() {
    use dpd::simulation::{every, observe_fn};
    let b = PeriodicBox::<D2>::cubic(12.0).expect("box");
    let builder = || -> Result<Builder<D2>, Error> {
        let mut set = ParticleSet::random_fluid(&b, 3.0, 1.5, 11)?;
        for r in &mut set.positions {
            r.y *= 0.5;
        }
        Ok(fluid_builder(b, 0.65, 0.0, 1, 3)?.particles(set))
    };
    let folder = tempfile::tempdir().expect("folder");
    let alone_path = folder.path().join("alone.chk");
    let mut alone = builder().and_then(|b| b.build()).expect("simulation");
    let mut temperatures = Vec::new();
    let mut sampler = every(
        10,
        observe_fn(|sim: &dyn View<D2>, _| {
            temperatures.push(sim.kinetic_temperature());
            Ok(())
        }),
    )
    .expect("interval");
    alone
        .run_checkpointed(60, 25, &alone_path, &mut sampler)
        .expect("run");
    let runs = on_ranks(2, |rank| {
        let path = folder.path().join("ranks.chk");
        let mut run: Run<D2> = builder()
            .and_then(|b| b.build_decomposed(rank))
            .expect("built");
        let empty_at_start = run.owned_particles() == 0;
        let mut sampled = Vec::new();
        let sampler = observe_fn(|sim: &dyn View<D2>, _| {
            sampled.push(sim.kinetic_temperature());
            Ok(())
        });
        let mut sampler = (run.rank() == 0).then(|| every(10, sampler).expect("interval"));
        run.run_checkpointed(60, 25, &path, &mut sampler)
            .expect("run");
        let no_such = run.snapshot(2).err();
        (
            run.state_hash().expect("hash"),
            empty_at_start,
            sampled,
            no_such,
        )
    });
    assert!(runs[1].1, "rank 1 starts empty");
    for (hash, _, _, no_such) in &runs {
        assert_eq!(*hash, alone.state_hash());
        assert!(
            matches!(
                no_such,
                Some(Error::Decomposition(DecompositionError::NoSuchRank {
                    rank: 2,
                    ranks: 2
                }))
            ),
            "{no_such:?}"
        );
    }
    // Gathered in id order and rebuilt, the state's sums run in another order than the
    // one-process run's own: the temperatures agree to rounding.
    assert_eq!(runs[0].2.len(), temperatures.len());
    for (a, b) in runs[0].2.iter().zip(&temperatures) {
        assert!((a - b).abs() <= 1e-12 * b, "{a} {b}");
    }
    assert!(runs[1].2.is_empty(), "rank 1 observes nothing");
    let written = std::fs::read(folder.path().join("ranks.chk")).expect("checkpoint");
    assert!(written == std::fs::read(&alone_path).expect("checkpoint"));
}

/// A suspension of `colloids` bodies of `shape` at density 3 (2D) in a box of edge `edge`,
/// coupled by `coupling`, sheared at `rate`.
fn suspension<S: Space>(
    edge: f64,
    shape: dpd::body::BodyShape<S>,
    colloids: usize,
    coupling: dpd::body::Coupling,
    rate: f64,
) -> Result<DpdSimulation<S>, Error> {
    suspension_builder(edge, shape, colloids, coupling, rate)?.build()
}

/// The builder of [`suspension`].
fn suspension_builder<S: Space>(
    edge: f64,
    shape: dpd::body::BodyShape<S>,
    colloids: usize,
    coupling: dpd::body::Coupling,
    rate: f64,
) -> Result<Builder<S>, Error> {
    let b = PeriodicBox::<S>::cubic(edge)?;
    let s = dpd::body::Suspension::builder(b, shape, 3.0)
        .colloids(colloids)
        .cutoff(1.0)
        .seed(2)
        .build()?;
    let builder = Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .coupling(coupling)
        .pair_force(SoftRepulsion::new(25.0, 1.0)?)
        .thermostat(thermostat()?)
        .integrator(VelocityVerlet::groot_warren(0.65)?)
        .time_step(0.01)
        .seed(6)
        .threads(1);
    Ok(if rate == 0.0 {
        builder
    } else {
        builder.shear_rate(rate)
    })
}

fn check_suspension<S: Space>(build: impl Fn() -> Result<DpdSimulation<S>, Error> + Sync) {
    let steps = 60;
    let mut alone = build().expect("suspension");
    alone.run(steps).expect("run");
    for ranks in [2, 3, 4] {
        let hashes = on_ranks(ranks, |rank| {
            let mut run: Run<S> = build()
                .expect("suspension")
                .decompose(rank)
                .expect("decomposed");
            run.run(steps).expect("run");
            run.state_hash().expect("hash")
        });
        assert_eq!(hashes, vec![alone.state_hash(); ranks], "{ranks} ranks");
    }
}

/// Rigid bodies: the paper's discs (both couplings, periodic and sheared), a resolved disc
/// of radius 3 (85 constituents at n = 3) whose sites span two or more slabs, 3D cubes, and a
/// resolved sheared sphere (both couplings, diameter 5 in sub-boxes 6 to 12 wide); bit for bit the
/// one-process run on 2 to 4 ranks.
#[test]
fn a_decomposed_suspension_is_the_one_process_run_bit_for_bit() {
    use dpd::body::{BodyShape, Coupling};
    for coupling in [Coupling::Reaction, Coupling::Paper] {
        check_suspension(|| {
            suspension::<D2>(12.0, BodyShape::paper_disc(4, 3.0)?, 12, coupling, 0.0)
        });
    }
    check_suspension(|| {
        suspension::<D2>(
            12.0,
            BodyShape::paper_disc(4, 3.0)?,
            12,
            Coupling::Reaction,
            0.3,
        )
    });
    check_suspension(|| {
        suspension::<D2>(
            20.0,
            BodyShape::filled_disc(3.0, 3.0)?,
            1,
            Coupling::Reaction,
            0.1,
        )
    });
    check_suspension(|| {
        suspension::<D3>(
            6.0,
            BodyShape::cube(0.3, false)?,
            6,
            Coupling::Reaction,
            0.0,
        )
    });
    // A resolved sphere (about two hundred constituents, diameter 5) in a box of 12, sheared.
    for coupling in [Coupling::Reaction, Coupling::Paper] {
        check_suspension(|| {
            let sphere = BodyShape::filled_sphere(2.5, 3.0)?;
            assert!(sphere.len() > 150, "{}", sphere.len());
            suspension::<D3>(12.0, sphere, 1, coupling, 0.2)
        });
    }
}

/// `sim` is refused as not decomposed yet.
fn assert_unsupported<F, T, I>(sim: Simulation<D2, F, T, I>)
where
    F: dpd::force::PairForce,
    T: dpd::thermostat::PairThermostat,
    I: dpd::integrate::Integrator,
{
    let e = sim.decompose(ThreadRanks::new(1).remove(0)).err();
    assert!(
        matches!(
            e,
            Some(Error::Decomposition(DecompositionError::Unsupported(_)))
        ),
        "{e:?}"
    );
}

/// Observers on a decomposed run see the whole state, gathered: an XYZ trajectory written on
/// rank 0 is the one-process run's file byte for byte, a temperature sampled on every rank is
/// the same bits on all of them (and the one-process value to rounding: its sum runs over the
/// particles in another order).
#[test]
fn observers_of_a_decomposed_run_see_the_one_process_run() {
    use dpd::io::XyzWriter;
    use dpd::simulation::{every, observe_fn};
    let folder = tempfile::tempdir().expect("folder");
    let alone_path = folder.path().join("alone.xyz");
    let mut alone = sheared_fluid::<D2>(12.0, 0.65, 0.3, 1, 3).expect("simulation");
    let mut writer = every(20, XyzWriter::create(&alone_path).expect("xyz")).expect("every");
    let mut temperatures = Vec::new();
    let mut sampler = every(
        10,
        observe_fn(|sim: &dyn View<D2>, _| {
            temperatures.push(sim.kinetic_temperature());
            Ok(())
        }),
    )
    .expect("every");
    alone
        .run_observed(80, &mut (&mut writer, &mut sampler))
        .expect("run");
    drop((writer, sampler));
    let shared_path = folder.path().join("shared.xyz");
    let sampled = on_ranks(3, |rank| {
        let mut run: Run<D2> = sheared_fluid::<D2>(12.0, 0.65, 0.3, 1, 3)
            .expect("simulation")
            .decompose(rank)
            .expect("decomposed");
        let writer = (run.rank() == 0)
            .then(|| every(20, XyzWriter::create(&shared_path).expect("xyz")).expect("every"));
        let mut temperatures = Vec::new();
        let sampler = every(
            10,
            observe_fn(|sim: &dyn View<D2>, _| {
                temperatures.push(sim.kinetic_temperature());
                Ok(())
            }),
        )
        .expect("every");
        run.run_observed(80, &mut (writer, sampler)).expect("run");
        temperatures
    });
    assert_eq!(
        std::fs::read(&shared_path).expect("shared"),
        std::fs::read(&alone_path).expect("alone")
    );
    for values in &sampled {
        assert_eq!(values, &sampled[0]);
        for (a, b) in values.iter().zip(&temperatures) {
            assert!((a - b).abs() < 1e-12 * b, "{a} {b}");
        }
        assert_eq!(values.len(), 8);
    }
}

/// A rank whose observer fails stops every rank at that step: the failing rank with its own
/// error, the others with `Error::Remote` naming it and carrying its text; a failed flush
/// (rank 0's files at the end) alike.
#[test]
fn an_observer_failing_on_one_rank_stops_every_rank_with_its_error() {
    use dpd::simulation::{Needs, Observer, View};
    /// Fails in `observe` at step `at` on rank `rank`, or in `flush` there when `at` is 0.
    struct Fails {
        here: bool,
        at: u64,
    }
    impl Observer<D2> for Fails {
        fn needs(&self, _: u64) -> Needs {
            Needs::State
        }
        fn observe(
            &mut self,
            sim: &dyn View<D2>,
            _: Option<&dpd::observe::PressureTensor<D2>>,
        ) -> Result<(), Error> {
            match self.here && sim.current_step() == self.at {
                true => Err(Error::external("disk full")),
                false => Ok(()),
            }
        }
        fn flush(&mut self) -> Result<(), Error> {
            match self.here && self.at == 0 {
                true => Err(Error::external("cannot flush")),
                false => Ok(()),
            }
        }
    }
    for (failing, at, text) in [(1, 20, "disk full"), (0, 0, "cannot flush")] {
        let ends = on_ranks(3, |rank| {
            let here = dpd::simulation::Transport::rank(&rank) == failing;
            let mut run: Run<D2> = fluid::<D2>(12.0, 0.5, 1, 1)?.decompose(rank)?;
            let failed = run.run_observed(30, &mut Fails { here, at });
            Ok::<_, Error>((failed, run.current_step()))
        });
        for (rank, end) in ends.into_iter().enumerate() {
            let (failed, step) = end.expect("built");
            assert_eq!(step, if at == 0 { 30 } else { at }, "rank {rank}");
            match failed {
                Err(Error::Remote { rank: r, message }) if rank != failing => {
                    assert_eq!((r, message.as_str()), (failing, text));
                }
                Err(e) if rank == failing => assert_eq!(e.to_string(), text),
                other => panic!("rank {rank}: {other:?}"),
            }
        }
    }
}

/// The pressure tensor sampled every 10 of 60 steps, with the pairs within the cutoff
/// counted on the same state.
fn sampled_pressures<S: Space>(
    run: impl FnOnce(&mut (dyn dpd::simulation::Observer<S> + Send)) -> Result<(), Error>,
) -> Vec<(dpd::observe::PressureTensor<S>, usize)> {
    use dpd::simulation::{every, observe_fn};
    let mut samples = Vec::new();
    let sampler = every(
        10,
        observe_fn(|sim: &dyn View<S>, pressure: Option<&_>| {
            let (b, r) = (sim.periodic_box(), sim.particles().positions());
            let pairs = (0..r.len())
                .flat_map(|i| (0..i).map(move |j| (i, j)))
                .filter(|&(i, j)| {
                    let d = b.separation(r[i], r[j]);
                    S::dot(d, d) < 1.0
                })
                .count();
            samples.push((*pressure.expect("asked for"), pairs));
            Ok(())
        })
        .with_pressure(),
    )
    .expect("every");
    run(&mut { sampler }).expect("run");
    samples
}

/// `work` on `build()` decomposed on 1 to 4 ranks: the same result on every rank and at
/// every rank count, which it returns.
fn same_at_every_rank_count<S: Space, R: PartialEq + std::fmt::Debug + Send>(
    build: &(impl Fn() -> Result<DpdSimulation<S>, Error> + Sync),
    work: impl Fn(&mut Run<S>) -> R + Sync,
) -> R {
    let mut first = None;
    for ranks in 1..=4 {
        for result in on_ranks(ranks, |rank| {
            let mut run: Run<S> = build()
                .expect("simulation")
                .decompose(rank)
                .expect("decomposed");
            work(&mut run)
        }) {
            match &first {
                None => first = Some(result),
                Some(first) => assert_eq!(&result, first, "{ranks} ranks"),
            }
        }
    }
    first.expect("a rank")
}

/// The systems whose measures are compared at several rank counts: a sheared 2D fluid, a 3D
/// fluid (two threads per rank), a sheared 2D suspension.
fn measured_sheared_fluid() -> Result<DpdSimulation<D2>, Error> {
    sheared_fluid::<D2>(12.0, 0.65, 0.3, 1, 3)
}

/// See [`measured_sheared_fluid`].
fn measured_fluid_3d() -> Result<DpdSimulation<D3>, Error> {
    fluid::<D3>(6.0, 0.5, 2, 4)
}

/// See [`measured_sheared_fluid`].
fn measured_sheared_suspension() -> Result<DpdSimulation<D2>, Error> {
    use dpd::body::{BodyShape, Coupling};
    let disc = BodyShape::paper_disc(4, 3.0)?;
    suspension::<D2>(12.0, disc, 12, Coupling::Reaction, 0.3)
}

/// The pressure of a decomposed run has the same bits on every rank and at 1 to 4 ranks, in
/// 2D and 3D, sheared, and with bodies (the tethers' and links' virial, the bodies' kinetic
/// part): its pair virial is summed pair by pair in fixed point and added up over the ranks
/// exactly. One process rounds the pairs of a cell in floating point first, so the two agree
/// to the fixed point's rounding: at most `2^-20` per pair within the cutoff and part, over
/// the volume (the kinetic part agrees to a sum in another order, 1e-12 relative).
#[test]
fn the_pressure_of_a_decomposed_run_has_the_same_bits_at_any_rank_count() {
    fn check<S: Space>(build: impl Fn() -> Result<DpdSimulation<S>, Error> + Sync) {
        let mut alone = build().expect("simulation");
        let volume = alone.periodic_box().volume();
        let reference = sampled_pressures(|o| alone.run_observed(60, o));
        assert_eq!(reference.len(), 6);
        let sampled =
            same_at_every_rank_count(&build, |run| sampled_pressures(|o| run.run_observed(60, o)));
        for ((p, pairs), (q, _)) in sampled.iter().zip(&reference) {
            let rounding = *pairs as f64 * 2f64.powi(-20) / volume;
            let parts = |t: &dpd::observe::PressureTensor<S>| {
                [
                    t.conservative,
                    t.dissipative,
                    t.random,
                    t.kinetic,
                    t.springs,
                    t.links,
                ]
            };
            let elements = || (0..S::DIM).flat_map(|r| (0..S::DIM).map(move |c| (r, c)));
            for (k, (a, b)) in parts(p).into_iter().zip(parts(q)).enumerate() {
                let largest = elements()
                    .map(|(r, c)| S::tensor_element(b, r, c).abs())
                    .fold(0.0, f64::max);
                let tolerance = if k < 3 { rounding } else { 0.0 } + 1e-12 * largest;
                for (r, c) in elements() {
                    let (a, b) = (S::tensor_element(a, r, c), S::tensor_element(b, r, c));
                    assert!((a - b).abs() <= tolerance, "part {k} ({r},{c}): {a} {b}");
                }
            }
        }
    }
    check(measured_sheared_fluid);
    check(measured_fluid_3d);
    check(measured_sheared_suspension);
}

#[test]
fn what_cannot_be_decomposed_is_refused_on_every_rank() {
    // 13 is prime, and slabs of 12 / 13 are thinner than rc + skin, sheared or not.
    for rate in [0.0, 0.3] {
        let refusals = on_ranks(13, |rank| {
            sheared_fluid::<D2>(12.0, 0.5, rate, 1, 1)
                .unwrap()
                .decompose(rank)
                .err()
        });
        for e in refusals {
            let Some(Error::Decomposition(DecompositionError::TooManyRanks {
                ranks: 13,
                halo,
                most,
                ..
            })) = e
            else {
                panic!("{e:?}")
            };
            let along = (12.0 / halo) as usize;
            assert!((8..13).contains(&along), "{halo}");
            assert_eq!(most, along * along);
        }
    }
    // Grids that do not fit the ranks, or are too fine.
    let sim = || fluid::<D2>(12.0, 0.5, 1, 1).unwrap();
    for (grid, ranks) in [(&[2, 2][..], 3), (&[4][..], 4), (&[0, 4][..], 4)] {
        let e = on_ranks(ranks, |rank| sim().decompose_on_grid(rank, grid).err());
        for e in e {
            assert!(
                matches!(&e, Some(Error::Decomposition(DecompositionError::GridMismatch { grid: g, ranks: r })) if g == grid && *r == ranks),
                "{e:?}"
            );
        }
    }
    for e in on_ranks(10, |rank| sim().decompose_on_grid(rank, &[1, 10]).err()) {
        assert!(
            matches!(
                e,
                Some(Error::Decomposition(DecompositionError::SubBoxTooThin {
                    axis: 1,
                    ..
                }))
            ),
            "{e:?}"
        );
    }
    // Rank 1 was given another seed: refused built then decomposed, and built decomposed.
    for built in [false, true] {
        let refusals = on_ranks(3, |rank| {
            let seed = if dpd::simulation::Transport::rank(&rank) == 1 {
                2
            } else {
                1
            };
            let builder = PeriodicBox::cubic(12.0)?;
            let builder = fluid_builder::<D2>(builder, 0.5, 0.0, 1, seed)?;
            match built {
                false => builder.build()?.decompose(rank).map(|_| ()),
                true => builder.build_decomposed(rank).map(|_| ()),
            }
        });
        for e in refusals {
            assert!(
                matches!(
                    e,
                    Err(Error::Decomposition(DecompositionError::RanksDisagree))
                ),
                "{e:?}"
            );
        }
    }
    // Built decomposed: the same refusals, and a checkpoint whose force is not finite fails
    // every rank (checked before any rank waits for another).
    let builder = || fluid_builder::<D2>(PeriodicBox::cubic(12.0)?, 0.5, 0.0, 1, 1);
    let grid = |rank| builder().and_then(|b| b.build_decomposed_on_grid(rank, &[2, 2]));
    for e in on_ranks(3, |rank| grid(rank).err()) {
        assert!(
            matches!(
                e,
                Some(Error::Decomposition(
                    DecompositionError::GridMismatch { .. }
                ))
            ),
            "{e:?}"
        );
    }
    // An input that only rank 1's checks refuse (a negative time step), and grids that
    // differ between the ranks: no rank is left waiting.
    let ends = on_ranks(3, |rank| {
        let one = dpd::simulation::Transport::rank(&rank) == 1;
        let b = builder()?.time_step(if one { -0.01 } else { 0.03 });
        Ok::<_, Error>((one, b.build_decomposed(rank).err()))
    });
    for end in ends {
        match end.expect("builder") {
            (true, Some(Error::NotPositive { .. })) => {}
            (false, Some(Error::Decomposition(DecompositionError::RanksDisagree))) => {}
            other => panic!("{other:?}"),
        }
    }
    let ends = on_ranks(2, |rank| {
        let grid: &[usize] = match dpd::simulation::Transport::rank(&rank) {
            0 => &[1, 2],
            _ => &[2, 1],
        };
        builder()
            .and_then(|b| b.build_decomposed_on_grid(rank, grid))
            .err()
    });
    for e in ends {
        assert!(
            matches!(
                e,
                Some(Error::Decomposition(DecompositionError::RanksDisagree))
            ),
            "{e:?}"
        );
    }
    let mut checkpoint = fluid::<D2>(12.0, 0.5, 1, 1).unwrap().checkpoint();
    checkpoint.forces[7][1] = f64::NAN;
    let refusals = on_ranks(3, |rank| {
        SimulationBuilder::from_checkpoint(checkpoint.clone())
            .build_decomposed(rank)
            .err()
    });
    for e in refusals {
        assert!(
            matches!(
                e,
                Some(Error::NotFinite {
                    name: "checkpoint force",
                    ..
                })
            ),
            "{e:?}"
        );
    }
    // Nor bodies whose constituents do not interact with each other.
    let b = PeriodicBox::<D2>::cubic(12.0).unwrap();
    let s =
        dpd::body::Suspension::builder(b, dpd::body::BodyShape::paper_disc(4, 3.0).unwrap(), 3.0)
            .colloids(4)
            .build()
            .unwrap();
    let apart = Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .interactions_within_bodies(false)
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .time_step(0.01)
        .build()
        .unwrap();
    assert_unsupported(apart);
    // Shardlow's splitting is not decomposed yet.
    let b = PeriodicBox::<D2>::cubic(12.0).unwrap();
    let split = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1).unwrap())
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, Linear).unwrap())
        .integrator(Shardlow)
        .time_step(0.01)
        .build()
        .unwrap();
    assert_unsupported(split);
}

/// A run that blows up stops on every rank at the step the one-process run stops, with the
/// same error on each.
#[test]
fn a_decomposed_run_that_blows_up_fails_alike_on_every_rank() {
    let build = || {
        let b = PeriodicBox::<D2>::cubic(12.0).unwrap();
        Simulation::builder(b)
            .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 3).unwrap())
            .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
            .time_step(0.4)
            .threads(1)
            .build()
            .unwrap()
    };
    let Err(Error::Unstable { step, .. }) = build().run(1000) else {
        panic!("dt = 0.4 did not blow up")
    };
    let errors = on_ranks(3, |rank| build().decompose(rank).unwrap().run(1000).err());
    let first = errors[0].clone();
    assert!(
        matches!(first, Some(Error::Unstable { step: s, .. }) if s == step),
        "{first:?}"
    );
    assert!(errors.iter().all(|e| *e == first), "{errors:?}");
}

/// `run_sampled`'s measures, summed over the ranks in fixed point without gathering the
/// state, have the same bits on every rank and at 1 to 4 ranks (a sheared 2D fluid, a 3D
/// fluid, a sheared suspension), and agree with one process's measures of the same states to
/// the rounding of their terms: the pair virial as in the test above; the kinetic tensor
/// `2^-21` per particle and element (its mean velocity's rounding enters to second order
/// only); the momentum `2^-31` per particle and component, and `10 eps` per particle for one
/// process's float sum (momenta below 10); the temperature, the kinetic tensor's trace over
/// `d (N - 1)`; the bodies' rotational temperature exactly (every rank holds the bodies of one
/// process); their translational temperature to first order in the error `du` of the mean
/// velocity it is taken about, `2 |du| sqrt(T M / (d N_b))` (Cauchy-Schwarz over the bodies,
/// `M` the bodies' mass, `|du|` at most `sqrt(d)` times a component's); the mean squared
/// extension `2^-41` per tether; the kinetic and potential energies `2^-31` per particle and
/// per pair and tether. Besides, `1e-12` of the largest element for the float sums' order.
#[test]
fn sampled_measures_have_the_same_bits_at_any_rank_count() {
    use dpd::simulation::Sample;
    fn check<S: Space>(build: impl Fn() -> Result<DpdSimulation<S>, Error> + Sync) {
        let mut alone = build().expect("simulation");
        let (n, volume) = (
            alone.particles().len() as f64,
            alone.periodic_box().volume(),
        );
        let mut kinetic = Vec::new();
        let mut sampler = dpd::simulation::every(
            10,
            dpd::simulation::observe_fn(|sim: &dyn View<S>, _: Option<&_>| {
                let bodies = (
                    sim.body_translational_temperature(),
                    sim.bodies().rotational_temperature(),
                    sim.mean_squared_extension(),
                );
                let energies = (sim.kinetic_energy(), sim.potential_energy());
                kinetic.push((sim.kinetic_temperature(), sim.momentum(), bodies, energies));
                Ok(())
            }),
        )
        .expect("every");
        let pressures = sampled_pressures(|o| alone.run_observed(60, o));
        let mut again = build().expect("simulation");
        again.run_observed(60, &mut sampler).expect("run");
        let sampled: Vec<Sample<S>> = same_at_every_rank_count(&build, |run| {
            assert_eq!(run.particle_count() as f64, n);
            let mut samples = Vec::new();
            run.run_sampled(60, 10, |s| {
                samples.push(*s);
                Ok(())
            })
            .expect("run");
            samples
        });
        assert_eq!(sampled.len(), 6);
        let elements = || (0..S::DIM).flat_map(|r| (0..S::DIM).map(move |c| (r, c)));
        let within = |a: f64, b: f64, tolerance: f64, what: &str| {
            assert!((a - b).abs() <= tolerance, "{what}: {a} against {b}");
        };
        let mass = alone.particle_mass();
        let (body_mass, body_count) = (
            alone.bodies().masses().iter().sum::<f64>(),
            alone.bodies().len() as f64,
        );
        // A component of the mean velocity: its sums' rounding over the total mass.
        let mean_velocity_error = n * (2f64.powi(-31) + 10.0 * f64::EPSILON) / mass;
        let tethers = alone.bodies().constituent_count() as f64;
        for ((s, (p, pairs)), &(kt, momentum, bodies, (kinetic_energy, potential_energy))) in
            sampled.iter().zip(&pressures).zip(&kinetic)
        {
            for (k, (a, b)) in [
                (s.pressure.conservative, p.conservative),
                (s.pressure.kinetic, p.kinetic),
            ]
            .into_iter()
            .enumerate()
            {
                let largest = elements()
                    .map(|(r, c)| S::tensor_element(b, r, c).abs())
                    .fold(0.0, f64::max);
                let rounding = if k == 0 {
                    *pairs as f64 * 2f64.powi(-20)
                } else {
                    n * 2f64.powi(-21)
                };
                for (r, c) in elements() {
                    let (a, b) = (S::tensor_element(a, r, c), S::tensor_element(b, r, c));
                    within(a, b, rounding / volume + 1e-12 * largest, "pressure");
                }
            }
            let dof = S::DIM as f64 * (n - 1.0);
            within(
                s.kinetic_temperature,
                kt,
                S::DIM as f64 * n * 2f64.powi(-21) / dof + 1e-12 * kt,
                "kT",
            );
            for d in 0..S::DIM {
                within(
                    s.momentum[d],
                    momentum[d],
                    n * (2f64.powi(-31) + 10.0 * f64::EPSILON),
                    "momentum",
                );
            }
            let (translational, rotational, extension) = bodies;
            assert_eq!(s.body_rotational_temperature, rotational);
            assert_eq!(translational.is_some(), body_count > 0.0);
            match (s.body_translational_temperature, translational) {
                (Some(a), Some(b)) => {
                    let d = S::DIM as f64;
                    let du = d.sqrt() * mean_velocity_error;
                    let first_order = 2.0 * du * (d * b * body_mass / body_count).sqrt() / d;
                    within(a, b, first_order + 1e-12 * b, "bodies' kT");
                }
                (a, b) => assert_eq!(a, b),
            }
            match (s.mean_squared_extension, extension) {
                (Some(a), Some(b)) => within(a, b, 2f64.powi(-41) + 1e-12 * b, "extension"),
                (a, b) => assert_eq!(a, b),
            }
            let (k, u) = (kinetic_energy, potential_energy);
            within(
                s.kinetic_energy,
                k,
                n * 2f64.powi(-31) + 1e-12 * k,
                "kinetic energy",
            );
            let terms = *pairs as f64 + tethers;
            within(
                s.potential_energy,
                u,
                terms * 2f64.powi(-31) + 1e-12 * u,
                "potential energy",
            );
        }
    }
    check(measured_sheared_fluid);
    check(measured_fluid_3d);
    check(measured_sheared_suspension);
    // No interval: refused on every rank before any step, and a sample that fails on one rank
    // stops every rank at that step.
    let outcomes = on_ranks(2, |rank| {
        let mut run: Run<D2> = fluid::<D2>(12.0, 0.65, 1, 3)
            .expect("simulation")
            .decompose(rank)
            .expect("decomposed");
        let refused = run.run_sampled(10, 0, |_| Ok(())).err();
        let mine = run.rank() == 1;
        let failed = run
            .run_sampled(30, 10, |s| {
                if mine && s.step == 20 {
                    Err(Error::Observable("disk full"))
                } else {
                    Ok(())
                }
            })
            .err();
        (refused, failed, run.current_step())
    });
    for (rank, (refused, failed, step)) in outcomes.into_iter().enumerate() {
        assert!(
            matches!(refused, Some(Error::NotPositive { .. })),
            "{refused:?}"
        );
        match (rank, failed) {
            (1, Some(Error::Observable("disk full"))) => {}
            (0, Some(Error::Remote { rank: 1, .. })) => {}
            (rank, other) => panic!("rank {rank}: {other:?}"),
        }
        assert_eq!(step, 20);
    }
}
