//! Bit-identical trajectories at any thread count and any neighbor-list skin (and so on any
//! machine with the same build): forces are summed in fixed point, so neither the split of the
//! pair loop across threads nor the order of the pair visits (which the skin and the cell-sorted
//! reordering change) alters a bit. The state is compared by `state_hash` (FNV-1a of
//! every position and velocity bit pattern, in particle-id order) after a few hundred steps, in
//! 2D and 3D, with and without a Verlet skin, with the pressure sampled (the virial path) and
//! with two species of different mass.

use crate::common;

use dpd::prelude::*;

/// The hash after 300 steps of a small fluid run on `threads` threads (by default as many as
/// rayon's global pool has).
fn hash_after<S: Space>(threads: Option<usize>, skin: Option<f64>, edge: f64, density: f64) -> u64 {
    let builder = common::two_species_mixture::<S>(edge, density)
        .integrator(VelocityVerlet::groot_warren(0.65).expect("lambda"))
        .time_step(0.02);
    let builder = match skin {
        Some(skin) => builder.neighbor_skin(skin),
        None => builder,
    };
    let mut sim = match threads {
        Some(threads) => builder.threads(threads),
        None => builder,
    }
    .build()
    .expect("simulation");
    for step in 0..300 {
        if step % 7 == 0 {
            sim.step_with_pressure().expect("step");
        } else {
            sim.step().expect("step");
        }
    }
    if let Some(threads) = threads {
        assert_eq!(sim.thread_count(), threads);
    }
    sim.state_hash()
}

fn same_at_every_thread_count<S: Space>(edge: f64, density: f64) {
    // No skin (the pair loop reads the cells directly), the automatic one, and a thick one.
    let reference = hash_after::<S>(Some(1), Some(0.0), edge, density);
    for skin in [Some(0.0), None, Some(0.4)] {
        for threads in [1, 2, 3, 4] {
            assert_eq!(
                hash_after::<S>(Some(threads), skin, edge, density),
                reference,
                "{threads} threads, skin {skin:?}"
            );
        }
    }
}

#[test]
fn two_dimensions_bit_identical_at_any_thread_count() {
    same_at_every_thread_count::<D2>(14.0, 4.0);
}

#[test]
fn three_dimensions_bit_identical_at_any_thread_count() {
    same_at_every_thread_count::<D3>(7.0, 3.0);
}

#[test]
fn light_passes_split_across_threads_bit_identical() {
    // 4624 particles: enough for the per-particle passes (integrator halves, checks, binning)
    // to be cut into one run per thread, which the small systems above are not.
    let reference = hash_after::<D2>(Some(1), None, 34.0, 4.0);
    for threads in [2, 3] {
        assert_eq!(hash_after::<D2>(Some(threads), None, 34.0, 4.0), reference);
    }
}

/// Simulations run side by side from a rayon parallel loop (a sweep over state points) nest
/// their threads in the caller's pool or their own; they neither deadlock nor change a bit.
#[cfg(feature = "parallel")]
#[test]
fn simulations_run_side_by_side_in_a_parallel_loop_are_unchanged() {
    use rayon::prelude::*;
    let reference = hash_after::<D2>(Some(1), None, 14.0, 4.0);
    let threads = [None, Some(1), Some(2), None, Some(3), None];
    let hashes: Vec<u64> = threads
        .par_iter()
        .map(|&t| hash_after::<D2>(t, None, 14.0, 4.0))
        .collect();
    assert!(hashes.iter().all(|&h| h == reference), "{hashes:x?}");
}

#[test]
fn the_hash_sees_a_different_trajectory() {
    // Otherwise the tests above could pass with a hash that ignores the state.
    let a = hash_after::<D2>(Some(1), None, 14.0, 4.0);
    let b = PeriodicBox::<D2>::cubic(14.0).expect("box");
    let sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 4.0, 1.0, 31).expect("particles"))
        .pair_force(SoftRepulsion::new(25.0, 1.0).expect("force"))
        .time_step(0.02)
        .build()
        .expect("simulation");
    assert_ne!(sim.state_hash(), a);
}

#[test]
fn zero_threads_is_an_error() {
    let b = PeriodicBox::<D2>::cubic(6.0).expect("box");
    let built = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1).expect("particles"))
        .pair_force(SoftRepulsion::new(25.0, 1.0).expect("force"))
        .time_step(0.02)
        .threads(0)
        .build();
    assert!(matches!(built, Err(Error::Threads(_))));
}
