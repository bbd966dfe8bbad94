//! Summed observables (`Decomposed::sample_summed`): the RDF, the velocity profile and the
//! solvent density around colloids of a decomposed run, each rank summing its own particles
//! and the pairs around them, equal the one-process ones exactly (integer counts; velocities in
//! fixed point) on 1 to 4 ranks and on given grids (those without pairs also on grids that cut
//! a sheared box's flow axis, where an RDF of pairs is refused, as is one reaching past the
//! next sub-box).

use super::{
    Run, measured_fluid_3d, measured_sheared_fluid, measured_sheared_suspension, on_ranks,
    sheared_fluid,
};
use dpd::error::DecompositionError;
use dpd::observe::{ColloidPair, RadialDistribution, SolventDensityProfile, VelocityProfile};
use dpd::prelude::*;
use dpd::simulation::{SummedObservable, sample_view};

/// Samples taken, one every 10 steps.
const SAMPLES: usize = 4;

/// `result` of the observable `make()` sampled every 10 steps of `build()`, decomposed on
/// each of `ranks` ranks (the grid chosen) and on each of `grids`: the one-process result on
/// every rank, which it returns.
fn summed_as_alone<S: Space, O: SummedObservable<S>, R: PartialEq + std::fmt::Debug + Send>(
    build: &(impl Fn() -> Result<DpdSimulation<S>, Error> + Sync),
    (ranks, grids): (&[usize], &[&[usize]]),
    make: impl Fn() -> O + Sync,
    result: impl Fn(&O) -> R + Sync,
) -> R {
    let mut alone = build().expect("simulation");
    let mut observable = make();
    for _ in 0..SAMPLES {
        alone.run(10).expect("run");
        sample_view(&mut observable, &alone).expect("sample");
    }
    let expected = result(&observable);
    let chosen = ranks.iter().map(|&ranks| (ranks, None));
    let given = grids.iter().map(|&g| (g.iter().product(), Some(g)));
    for (ranks, grid) in chosen.chain(given) {
        let results = on_ranks(ranks, |rank| {
            let sim = build().expect("simulation");
            let mut run: Run<S> = match grid {
                Some(grid) => sim.decompose_on_grid(rank, grid),
                None => sim.decompose(rank),
            }
            .expect("decomposed");
            let mut observable = make();
            for _ in 0..SAMPLES {
                run.run(10).expect("run");
                run.sample_summed(&mut observable).expect("summed sample");
            }
            result(&observable)
        });
        for got in results {
            assert_eq!(got, expected, "{ranks} ranks, grid {grid:?}");
        }
    }
    expected
}

/// An RDF's pair counts and `g` (as bits, so that equal means the same bits).
fn rdf_result<S: Space>(rdf: &RadialDistribution<S>) -> (Vec<u64>, Vec<u64>) {
    let g = rdf.g().expect("g").iter().map(|g| g.to_bits()).collect();
    (rdf.pair_counts().to_vec(), g)
}

/// The pairs within `q` of an RDF's bins, over the samples and per particle: about the
/// fluid's density times the disc's or ball's volume, so that the counts compared are real.
fn pairs_per_particle(counts: &[u64], particles: usize) -> f64 {
    counts.iter().sum::<u64>() as f64 / (SAMPLES * particles) as f64
}

/// Rank counts whose chosen grids keep a 12 x 12 sheared box's flow axis whole ([1, 4]: 3
/// thick).
const ONE_TO_FOUR: &[usize] = &[1, 2, 3, 4];

#[test]
fn a_sheared_fluid_has_the_one_process_rdf_and_velocity_profile() {
    let b = PeriodicBox::<D2>::cubic(12.0).expect("box");
    let (counts, _) = summed_as_alone(
        &measured_sheared_fluid,
        (ONE_TO_FOUR, &[]),
        || RadialDistribution::new(&b, 2.0, 0.1).expect("rdf"),
        rdf_result,
    );
    // n pi q^2 = 38 partners within 2 of a particle in an ideal gas; fewer in the fluid (its
    // exclusion zone), not many.
    let pairs = pairs_per_particle(&counts, 432);
    assert!((30.0..38.0).contains(&pairs), "{pairs}");
    // Also on grids that cut the flow axis (the rows at the sheared boundary then hold the
    // whole row across as ghosts).
    summed_as_alone(
        &measured_sheared_fluid,
        (ONE_TO_FOUR, &[&[2, 1], &[3, 1], &[2, 2]]),
        || VelocityProfile::new(4).expect("profile"),
        VelocityProfile::clone,
    );
}

#[test]
fn a_3d_fluid_has_the_one_process_rdf_and_velocity_profile() {
    // 6^3 at n = 3: three ranks cut one axis into sub-boxes 2 thick.
    let (counts, _) = summed_as_alone(
        &measured_fluid_3d,
        (&[1, 2, 3], &[&[1, 2, 2]]),
        || {
            RadialDistribution::new(&PeriodicBox::<D3>::cubic(6.0).expect("box"), 1.2, 0.1)
                .expect("rdf")
        },
        rdf_result,
    );
    // n 4 pi q^3 / 3 = 21.7 in an ideal gas.
    let pairs = pairs_per_particle(&counts, 648);
    assert!((15.0..21.7).contains(&pairs), "{pairs}");
    summed_as_alone(
        &measured_fluid_3d,
        (ONE_TO_FOUR, &[&[2, 2, 1]]),
        || VelocityProfile::new(3).expect("profile"),
        VelocityProfile::clone,
    );
}

#[test]
fn a_sheared_suspension_has_the_one_process_colloid_rdfs_and_density_profile() {
    let b = PeriodicBox::<D2>::cubic(12.0).expect("box");
    // The centres are on every rank: no reach, any grid.
    let grids: (&[usize], &[&[usize]]) = (ONE_TO_FOUR, &[&[2, 1], &[2, 2]]);
    for pair in [ColloidPair::CentreSolvent, ColloidPair::CentreCentre] {
        summed_as_alone(
            &measured_sheared_suspension,
            grids,
            || {
                RadialDistribution::new(&b, 5.0, 0.25)
                    .expect("rdf")
                    .around_colloids(pair)
            },
            rdf_result,
        );
    }
    let density = summed_as_alone(
        &measured_sheared_suspension,
        grids,
        || SolventDensityProfile::new(&b, 4.0, 0.25).expect("profile"),
        |profile| profile.density().expect("density"),
    );
    // No solvent at a centre, the bulk (n = 3, less the discs' area) far from it.
    assert!(
        density[0] < 0.5 && (2.0..3.5).contains(&density[15]),
        "{density:?}"
    );
    // All particles, constituents with the solvent.
    summed_as_alone(
        &measured_sheared_suspension,
        (ONE_TO_FOUR, &[]),
        || RadialDistribution::new(&b, 2.0, 0.1).expect("rdf"),
        rdf_result,
    );
}

/// A 2D fluid of two species (every third particle of species 1), sheared.
fn mixture() -> Result<DpdSimulation<D2>, Error> {
    let b = PeriodicBox::<D2>::cubic(12.0)?;
    let mut particles = ParticleSet::random_fluid(&b, 3.0, 1.0, 5)?;
    for (k, species) in particles.species.iter_mut().enumerate() {
        *species = u32::from(k % 3 == 0);
    }
    Simulation::builder(b)
        .particles(particles)
        .pair_force(SoftRepulsion::new(25.0, 1.0)?)
        .thermostat(super::thermostat()?)
        .time_step(0.02)
        .shear_rate(0.2)
        .seed(8)
        .threads(1)
        .build()
}

#[test]
fn a_mixture_has_the_one_process_rdf_of_each_species_pair() {
    let b = PeriodicBox::<D2>::cubic(12.0).expect("box");
    for (a, s) in [(0, 1), (1, 0), (1, 1)] {
        summed_as_alone(
            &mixture,
            (ONE_TO_FOUR, &[]),
            || {
                RadialDistribution::new(&b, 2.0, 0.1)
                    .expect("rdf")
                    .between(a, s)
            },
            rdf_result,
        );
    }
}

/// The errors of `rdf` sampled by the ranks of `grid` from the start of `build()`.
fn refused(
    build: impl Fn() -> Result<DpdSimulation<D2>, Error> + Sync,
    grid: &[usize],
    rdf: &RadialDistribution<D2>,
) -> Vec<Error> {
    on_ranks(grid.iter().product(), |rank| {
        let mut run: Run<D2> = build()
            .expect("simulation")
            .decompose_on_grid(rank, grid)
            .expect("decomposed");
        run.sample_summed(&mut rdf.clone()).expect_err("refused")
    })
}

/// An RDF reaching farther than the sub-boxes of a three-way cut are thick, with the skin, is
/// refused on every rank, and so is one of pairs on a grid that cuts a sheared box's flow
/// axis; with two sub-boxes along an axis the neighbor holds the rest of the box, and any
/// range up to half the box is summed.
#[test]
fn an_rdf_beyond_the_next_sub_box_or_across_a_cut_flow_is_refused_on_every_rank() {
    let b = PeriodicBox::<D2>::cubic(12.0).expect("box");
    let still = || sheared_fluid::<D2>(12.0, 0.5, 0.0, 1, 3);
    let rdf = RadialDistribution::new(&b, 3.9, 0.1).expect("rdf");
    for e in refused(still, &[1, 3], &rdf) {
        assert!(
            matches!(
                e,
                Error::Decomposition(DecompositionError::ReachBeyondNeighbors { axis: 1, thickness, reach })
                    if thickness == 4.0 && reach > 3.9
            ),
            "{e}"
        );
    }
    for e in refused(measured_sheared_fluid, &[2, 1], &rdf) {
        assert!(
            matches!(e, Error::Decomposition(DecompositionError::Unsupported(_))),
            "{e}"
        );
    }
    summed_as_alone(
        &still,
        (&[], &[&[1, 2], &[2, 2]]),
        || RadialDistribution::new(&b, 6.0, 0.2).expect("rdf"),
        rdf_result,
    );
}
