//! Tests of the suspension builder: counts, eq 23, placement, velocities, errors.

use super::*;
use crate::body::check_overlaps;
use crate::error::SuspensionError;
use crate::space::{D2, D3};
use glam::{DVec2, DVec3};
use std::f64::consts::PI;

/// The paper's 2D system: 4-constituent discs at n = 9 in a 20 x 20 box (N = 3600).
fn paper_builder() -> SuspensionBuilder<D2> {
    let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
    Suspension::builder(b, BodyShape::paper_disc(4, 9.0).unwrap(), 9.0)
}

/// Cubes of 8 sites at 0.25 d_bar in a 10^3 box at n = 3 (N = 3000).
fn cube_builder() -> SuspensionBuilder<D3> {
    let b = PeriodicBox::<D3>::cubic(10.0).unwrap();
    let radius = 0.25 * mean_spacing::<D3>(3.0).unwrap();
    Suspension::builder(b, BodyShape::cube(radius, false).unwrap(), 3.0)
}

/// The smallest centre distance over all pairs, by brute force, and the pair.
fn closest_pair<S: Space>(b: &PeriodicBox<S>, set: &BodySet<S>) -> (f64, usize, usize) {
    let mut closest = (f64::INFINITY, 0, 0);
    for (i, bi) in set.bodies.iter().enumerate() {
        for (j, bj) in set.bodies.iter().enumerate().skip(i + 1) {
            let d = b.minimum_image(bi.position - bj.position);
            let d = S::dot(d, d).sqrt();
            if d < closest.0 {
                closest = (d, i, j);
            }
        }
    }
    closest
}

fn suspension_error(e: Error) -> SuspensionError {
    match e {
        Error::Suspension(reason) => reason,
        other => panic!("expected Error::Suspension, got {other:?}"),
    }
}

/// Counts, ids and the layout of the particles, and the volume fraction of eq 23.
fn check_layout<S: Space>(b: &PeriodicBox<S>, s: &Suspension<S>, total: usize) {
    let p = s.bodies.shapes[0].len();
    assert_eq!(s.particles.len(), total);
    assert_eq!(s.particles.velocities.len(), total);
    assert_eq!(s.particles.species, vec![0; total]);
    assert_eq!(s.bodies.shapes.len(), 1);
    assert_eq!(s.bodies.bodies.len(), s.colloids);
    for (k, body) in s.bodies.bodies.iter().enumerate() {
        assert_eq!(body.shape, 0);
        let ids: Vec<u32> = (k * p..(k + 1) * p).map(|id| id as u32).collect();
        assert_eq!(body.constituents, ids);
        assert!(b.contains(body.position));
    }
    assert!(s.particles.positions.iter().all(|&r| b.contains(r)));
    let nc = s.colloids * p;
    assert_eq!(
        s.volume_fraction,
        crate::params::volume_fraction(nc, total - nc).unwrap()
    );
    check_overlaps(b, &s.bodies).unwrap();
}

#[test]
fn counts_ids_and_volume_fraction_in_2d_and_3d() {
    let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
    let s = paper_builder().volume_fraction(0.1).build().unwrap();
    assert_eq!(s.colloids, 90);
    check_layout(&b, &s, 3600);
    let s = paper_builder().colloids(7).build().unwrap();
    assert_eq!(s.colloids, 7);
    check_layout(&b, &s, 3600);
    let s = paper_builder().colloids(0).build().unwrap();
    check_layout(&b, &s, 3600);
    assert_eq!(s.volume_fraction, 0.0);
    let b = PeriodicBox::<D3>::cubic(10.0).unwrap();
    let s = cube_builder().volume_fraction(0.2).build().unwrap();
    assert_eq!(s.colloids, 75);
    check_layout(&b, &s, 3000);
}

#[test]
fn volume_fraction_is_the_nearest_whole_colloid() {
    let (total, p) = (3600.0, 4.0);
    for phi in [0.0, 0.001, 0.0123, 0.05, 0.1234, 0.25, 0.3333, 0.5, 0.61] {
        let s = paper_builder()
            .volume_fraction(phi)
            .placement(Placement::Lattice)
            .build()
            .unwrap();
        let k = s.colloids as f64;
        assert_eq!(s.volume_fraction, k * p / total);
        let miss = |k: f64| (k * p / total - phi).abs();
        assert!(miss(k) <= miss(k + 1.0), "phi {phi}: K = {k}");
        assert!(k == 0.0 || miss(k) <= miss(k - 1.0), "phi {phi}: K = {k}");
    }
}

#[test]
fn constituents_sit_at_their_sites_and_move_with_their_bodies() {
    fn check<S: Space>(b: &PeriodicBox<S>, s: &Suspension<S>) {
        let shape = &s.bodies.shapes[0];
        let inertia = shape.inertia(1.0);
        for (id, site) in s.bodies.site_positions(b) {
            // Bit for bit where the simulation puts the sites.
            assert_eq!(s.particles.positions[id as usize], site);
        }
        for body in &s.bodies.bodies {
            let q = body.orientation;
            let w = S::to_box_frame(q, S::angular_velocity_of(body.angular_momentum, inertia));
            for (&site, &id) in shape.sites().iter().zip(&body.constituents) {
                let arm = S::rotate(q, site);
                let r = b.wrap(body.position + arm);
                assert_eq!(s.particles.positions[id as usize], r);
                let v = body.velocity + S::angular_cross(w, arm);
                let dv = s.particles.velocities[id as usize] - v;
                assert!(S::dot(dv, dv).sqrt() <= 1e-12, "{dv:?}");
            }
        }
    }
    let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
    check(&b, &paper_builder().volume_fraction(0.2).build().unwrap());
    let b = PeriodicBox::<D3>::cubic(10.0).unwrap();
    check(&b, &cube_builder().volume_fraction(0.2).build().unwrap());
}

#[test]
fn random_centres_keep_the_minimum_distance() {
    let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
    let disc = BodyShape::<D2>::paper_disc(4, 9.0).unwrap();
    let default = 2.0 * disc.radius() + 1.0 / 3.0;
    for (min_distance, phi) in [(None, 0.3), (Some(1.0), 0.2), (Some(0.17), 0.5)] {
        let s = paper_builder()
            .volume_fraction(phi)
            .placement(Placement::Random { min_distance })
            .seed(3)
            .build()
            .unwrap();
        let (closest, ..) = closest_pair(&b, &s.bodies);
        assert!(closest >= min_distance.unwrap_or(default), "{closest}");
    }
    let b = PeriodicBox::<D3>::cubic(10.0).unwrap();
    let s = cube_builder().volume_fraction(0.2).seed(4).build().unwrap();
    let r = s.bodies.shapes[0].radius();
    let (closest, ..) = closest_pair(&b, &s.bodies);
    assert!(closest >= 2.0 * r + mean_spacing::<D3>(3.0).unwrap());
}

#[test]
fn lattice_reaches_phi_0_9_in_2d() {
    let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
    let s = paper_builder()
        .volume_fraction(0.9)
        .placement(Placement::Lattice)
        .seed(5)
        .build()
        .unwrap();
    assert_eq!(s.colloids, 810);
    assert_eq!(s.volume_fraction, 0.9);
    check_layout(&b, &s, 3600);
    // 810 = 27 x 15 centred rectangular cells, near hexagonal: centres 20/27 apart along
    // x (a square lattice of 29 x 28 would bring them to 20/29).
    let (closest, ..) = closest_pair(&b, &s.bodies);
    assert!((closest - 20.0 / 27.0).abs() < 1e-9, "{closest}");
}

#[test]
fn cubes_at_phi_0_2_in_3d_on_a_lattice() {
    let b = PeriodicBox::<D3>::cubic(10.0).unwrap();
    let s = cube_builder()
        .volume_fraction(0.2)
        .placement(Placement::Lattice)
        .build()
        .unwrap();
    assert_eq!(s.colloids, 75);
    check_layout(&b, &s, 3000);
    // For 75 sites in 10^3 the bcc lattice of 4 x 4 x 3 cells (96 sites, nearest half a
    // body diagonal of a 2.5 x 2.5 x 3.33 cell, 2.43) beats sc 5 x 5 x 3 (2) and fcc
    // 3 x 3 x 3 (2.36); emptying 21 sites can only move centres apart.
    let (closest, ..) = closest_pair(&b, &s.bodies);
    let bcc = (2.5f64.powi(2) * 2.0 + (10.0f64 / 3.0).powi(2)).sqrt() / 2.0;
    assert!(closest >= bcc - 1e-12, "{closest} < {bcc}");
}

#[test]
fn lattice_choice() {
    let edges = DVec3::splat(1.0);
    // fcc with 2^3 cells: nearest sqrt(2)/4; bcc sqrt(3)/4; sc 1/2.
    let fcc = nearest_distance::<D3>(edges, LATTICES_3D[2], [2, 2, 2]);
    assert!((fcc - 2f64.sqrt() / 4.0).abs() < 1e-15);
    let bcc = nearest_distance::<D3>(edges, LATTICES_3D[1], [2, 2, 2]);
    assert!((bcc - 3f64.sqrt() / 4.0).abs() < 1e-15);
    assert_eq!(
        nearest_distance::<D3>(edges, LATTICES_3D[0], [2, 2, 2]),
        0.5
    );
    assert_eq!(
        nearest_distance::<D3>(edges, LATTICES_3D[0], [1, 1, 1]),
        f64::INFINITY
    );
    // A box of 1 x 1: one site for one colloid; for 32 = 4 x 4 x 2 sites the fcc of
    // 2 x 2 x 2 cells (nearest 0.354) beats sc 4 x 4 x 2 (0.25) and bcc (4 x 2 x 2, 0.25).
    let b = PeriodicBox::<D3>::cubic(1.0).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let one = lattice_centres(&b, 1, &mut rng);
    assert_eq!(one.len(), 1);
    let centres = lattice_centres(&b, 32, &mut rng);
    let set = BodySet {
        shapes: vec![BodyShape::<D3>::octahedron(0.17, false).unwrap()],
        bodies: centres
            .iter()
            .map(|&position| BodyState {
                shape: 0,
                position,
                orientation: D3::identity_rotation(),
                velocity: DVec3::ZERO,
                angular_momentum: DVec3::ZERO,
                constituents: vec![0; 6],
            })
            .collect(),
    };
    let (closest, ..) = closest_pair(&b, &set);
    assert!((closest - 2f64.sqrt() / 4.0).abs() < 1e-12, "{closest}");
    // 18 sites in a 1 x 1 square: centred rectangular 3 x 3 cells (a square lattice turned
    // by 45 degrees, nearest sqrt(2) / 6 = 0.236) beats square 5 x 4 (0.2) and centred
    // 4 x 3 (0.208); no site is left empty.
    let b = PeriodicBox::<D2>::cubic(1.0).unwrap();
    let centres = lattice_centres(&b, 18, &mut rng);
    let mut nearest = f64::INFINITY;
    for (i, &a) in centres.iter().enumerate() {
        for &c in &centres[i + 1..] {
            nearest = nearest.min(b.minimum_image(a - c).length());
        }
    }
    assert!((nearest - 2f64.sqrt() / 6.0).abs() < 1e-12, "{nearest}");
}

/// About 2000 colloids, at random and on a lattice, in 2D and 3D: the cell grids keep this
/// quick.
#[test]
fn two_thousand_colloids() {
    let b = PeriodicBox::<D2>::cubic(40.0).unwrap();
    let builder =
        Suspension::builder(b, BodyShape::paper_disc(4, 9.0).unwrap(), 9.0).volume_fraction(0.55);
    for placement in [Placement::default(), Placement::Lattice] {
        let s = builder.clone().placement(placement).build().unwrap();
        assert_eq!(s.colloids, 1980);
    }
    let b = PeriodicBox::<D3>::cubic(20.0).unwrap();
    let radius = 0.25 * mean_spacing::<D3>(3.0).unwrap();
    let builder =
        Suspension::builder(b, BodyShape::cube(radius, false).unwrap(), 3.0).volume_fraction(0.67);
    for placement in [Placement::default(), Placement::Lattice] {
        let s = builder.clone().placement(placement).build().unwrap();
        assert_eq!(s.colloids, 2010);
        check_overlaps(&b, &s.bodies).unwrap();
    }
}

#[test]
fn particle_momentum_is_zero() {
    let s = paper_builder().volume_fraction(0.3).build().unwrap();
    let p = s
        .particles
        .velocities
        .iter()
        .fold(DVec2::ZERO, |a, &v| a + v);
    assert!(p.length() < 1e-10, "{p}");
    let s = cube_builder().volume_fraction(0.2).build().unwrap();
    let p = s
        .particles
        .velocities
        .iter()
        .fold(DVec3::ZERO, |a, &v| a + v);
    assert!(p.length() < 1e-10, "{p}");
    // The bodies carry their constituents' momentum.
    let bodies = s
        .bodies
        .bodies
        .iter()
        .fold(DVec3::ZERO, |a, b| a + b.velocity * 8.0);
    let constituents = s.particles.velocities[..8 * s.colloids]
        .iter()
        .fold(DVec3::ZERO, |a, &v| a + v);
    assert!((bodies - constituents).length() < 1e-10);
}

#[test]
fn reproducible_from_the_seed() {
    for placement in [Placement::default(), Placement::Lattice] {
        let builder = paper_builder().volume_fraction(0.2).placement(placement);
        let a = builder.clone().seed(11).build().unwrap();
        assert_eq!(a, builder.clone().seed(11).build().unwrap());
        assert_ne!(a, builder.seed(12).build().unwrap());
    }
    let a = cube_builder().colloids(30).seed(1).build().unwrap();
    assert_eq!(a, cube_builder().colloids(30).seed(1).build().unwrap());
}

/// The temperatures of the drawn velocities. Each is a mean of `f` independent squared
/// Gaussians (chi-squared), so its relative standard deviation is `sqrt(2 / f)`; the
/// tolerance is 4 of those (a fixed seed makes the test deterministic; 4 sigma leaves room
/// for another seed or random-number stream). Removing the mean velocity changes each
/// temperature by O(1/N), far below that.
#[test]
fn velocities_are_drawn_at_the_temperature() {
    fn check<S: Space>(s: &Suspension<S>, kt: f64) {
        let shape = &s.bodies.shapes[0];
        let (p, k) = (shape.len(), s.colloids);
        let inertia = shape.inertia(1.0);
        let within = |t: f64, dof: usize, what: &str| {
            let tolerance = 4.0 * (2.0 / dof as f64).sqrt();
            assert!(
                (t / kt - 1.0).abs() < tolerance,
                "{what}: {t} vs {kt} (tolerance {tolerance})"
            );
        };
        let solvent = &s.particles.velocities[k * p..];
        let dof = S::DIM * solvent.len();
        let t = solvent.iter().map(|&v| S::dot(v, v)).sum::<f64>() / dof as f64;
        within(t, dof, "solvent");
        let dof = S::DIM * k;
        let t = s
            .bodies
            .bodies
            .iter()
            .map(|b| p as f64 * S::dot(b.velocity, b.velocity))
            .sum::<f64>()
            / dof as f64;
        within(t, dof, "body translation");
        let dof = S::ROTATIONAL_DIM * k;
        let t = s
            .bodies
            .bodies
            .iter()
            .map(|b| {
                let l = b.angular_momentum;
                S::angular_dot(l, S::angular_velocity_of(l, inertia))
            })
            .sum::<f64>()
            / dof as f64;
        within(t, dof, "body rotation");
    }
    check(
        &paper_builder()
            .volume_fraction(0.5)
            .placement(Placement::Lattice)
            .temperature(0.25)
            .seed(21)
            .build()
            .unwrap(),
        0.25,
    );
    check(
        &cube_builder()
            .volume_fraction(0.3)
            .placement(Placement::Lattice)
            .seed(22)
            .build()
            .unwrap(),
        1.0,
    );
}

/// Each principal axis gets its own moment in 3D: for moments (0.5, 2, 8), the mean of
/// `L_k^2 / I_k` is kT about every axis.
#[test]
fn angular_momentum_follows_each_principal_moment() {
    let inertia = DVec3::new(0.5, 2.0, 8.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let n = 20_000;
    let mut sum = DVec3::ZERO;
    for _ in 0..n {
        let l = thermal_angular_momentum::<D3>(inertia, 1.5, &mut rng);
        sum += l * l / inertia;
    }
    let t = sum / n as f64;
    // Relative standard deviation sqrt(2 / n) = 0.01; 4 of them.
    assert!((t / 1.5 - DVec3::ONE).abs().max_element() < 0.04, "{t}");
    assert_eq!(principal_axis::<D2>(0), 1.0);
    assert_eq!(principal_axis::<D3>(1), DVec3::Y);
}

#[test]
fn errors() {
    // Parameters that must be positive.
    let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
    let disc = BodyShape::<D2>::paper_disc(4, 9.0).unwrap();
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = Suspension::builder(b, disc.clone(), bad)
            .colloids(1)
            .build()
            .unwrap_err();
        assert!(matches!(
            e,
            Error::NotPositive {
                name: "number density n",
                ..
            }
        ));
        let e = paper_builder().colloids(1).temperature(bad).build();
        assert!(matches!(
            e,
            Err(Error::NotPositive {
                name: "temperature kT",
                ..
            })
        ));
        let e = paper_builder().colloids(1).cutoff(bad).build();
        assert!(matches!(
            e,
            Err(Error::NotPositive {
                name: "cutoff r_c",
                ..
            })
        ));
        let e = paper_builder()
            .colloids(1)
            .placement(Placement::Random {
                min_distance: Some(bad),
            })
            .build();
        assert!(matches!(
            e,
            Err(Error::NotPositive {
                name: "minimum centre distance",
                ..
            })
        ));
    }
    assert!(matches!(paper_builder().build(), Err(Error::Missing(_))));
    // The box holds under 2 particles.
    let tiny = PeriodicBox::<D2>::cubic(0.3).unwrap();
    let e = Suspension::builder(tiny, disc.clone(), 9.0)
        .colloids(0)
        .build();
    assert_eq!(e, Err(Error::ParticleCount(1)));
    // Volume fractions outside [0, 1).
    for phi in [-0.1, 1.0, 1.5, f64::NAN] {
        let e = paper_builder().volume_fraction(phi).build().unwrap_err();
        assert!(matches!(
            suspension_error(e),
            SuspensionError::VolumeFractionOutOfRange { .. }
        ));
    }
    // A positive volume fraction that rounds to no colloid: half a colloid is 2 / 3600.
    let e = paper_builder().volume_fraction(0.0005).build().unwrap_err();
    let reason = suspension_error(e);
    assert!(
        matches!(
            reason,
            SuspensionError::NoColloid {
                sites: 4,
                capacity: 3600,
                ..
            }
        ),
        "{reason}"
    );
    // Colloids that need all the particles, or more.
    for k in [900, 901, usize::MAX] {
        let e = paper_builder().colloids(k).build().unwrap_err();
        let reason = suspension_error(e);
        assert!(
            matches!(reason, SuspensionError::NoSolvent { most: 899, .. }),
            "{reason}"
        );
    }
    let e = paper_builder().volume_fraction(0.9999).build().unwrap_err();
    suspension_error(e);
    // A minimum distance below the diameter.
    let e = paper_builder()
        .colloids(2)
        .placement(Placement::Random {
            min_distance: Some(0.1),
        })
        .build()
        .unwrap_err();
    assert_eq!(
        suspension_error(e),
        SuspensionError::MinDistanceBelowDiameter {
            min_distance: 0.1,
            diameter: 2.0 * BodyShape::paper_disc(4, 9.0).unwrap().reach()
        }
    );
    // Random insertion finds no room: discs 5 apart fit about 16 times in 20 x 20.
    let e = paper_builder()
        .colloids(40)
        .placement(Placement::Random {
            min_distance: Some(5.0),
        })
        .build()
        .unwrap_err();
    // 40 discs of diameter 5 would fill 40 pi 2.5^2 / 400 = 1.96 of the box.
    let Error::ColloidsDoNotFit {
        colloids: 40,
        asked: ColloidAmount::Colloids(40),
        placed,
        min_distance: 5.0,
        packing_fraction,
        placement: Placement::Random { .. },
    } = e
    else {
        panic!("expected Error::ColloidsDoNotFit, got {e:?}")
    };
    assert!((10..40).contains(&placed), "{placed}");
    assert!((packing_fraction - 40.0 * PI * 6.25 / 400.0).abs() < 1e-12);
    // Nor does the lattice: 200 discs of radius 1 in 20 x 20 (at most about 115 fit).
    let big = BodyShape::<D2>::disc(4, 1.0).unwrap();
    let e = Suspension::builder(b, big.clone(), 9.0)
        .colloids(200)
        .placement(Placement::Lattice)
        .build()
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::ColloidsDoNotFit {
                colloids: 200,
                min_distance: 2.0,
                placement: Placement::Lattice,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        Suspension::builder(b, big, 9.0)
            .colloids(100)
            .placement(Placement::Lattice)
            .build()
            .is_ok()
    );
    // A colloid too large for the box, alone or with the cutoff.
    let b = PeriodicBox::<D2>::new(DVec2::new(20.0, 8.0)).unwrap();
    let huge = BodyShape::<D2>::disc(4, 2.5).unwrap();
    let e = Suspension::builder(b, huge.clone(), 3.0)
        .colloids(1)
        .build()
        .unwrap_err();
    assert_eq!(
        e,
        Error::ColloidTooLarge {
            diameter: 5.0,
            cutoff: 0.0,
            edge: 8.0,
            needed: 10.0
        }
    );
    let large = BodyShape::<D2>::disc(4, 1.5).unwrap();
    let builder = Suspension::builder(b, large, 3.0).colloids(1);
    assert!(builder.clone().cutoff(1.0).build().is_ok());
    let e = builder.cutoff(1.5).build().unwrap_err();
    assert!(matches!(e, Error::ColloidTooLarge { needed: 9.0, .. }));
    // Without colloids the shape's size does not matter.
    assert!(
        Suspension::builder(b, huge, 3.0)
            .colloids(0)
            .build()
            .is_ok()
    );
}

fn disc_at(position: DVec2, shape: u32) -> BodyState<D2> {
    BodyState {
        shape,
        position,
        orientation: 0.0,
        velocity: DVec2::ZERO,
        angular_momentum: 0.0,
        constituents: vec![0; 4],
    }
}

#[test]
fn check_overlaps_finds_what_brute_force_finds() {
    let b = PeriodicBox::<D2>::new(DVec2::new(12.0, 7.0)).unwrap();
    let shapes = vec![
        BodyShape::<D2>::disc(4, 0.1).unwrap(),
        BodyShape::<D2>::disc(4, 0.4).unwrap(),
    ];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
    let (mut found, mut clear) = (0, 0);
    for trial in 0..300 {
        let count = 2 + trial % 40;
        let bodies = (0..count)
            .map(|_| {
                let u: f64 = StandardUniform.sample(&mut rng);
                let v: f64 = StandardUniform.sample(&mut rng);
                let w: f64 = StandardUniform.sample(&mut rng);
                disc_at(b.wrap(DVec2::new(u * 12.0, v * 7.0)), (w < 0.3) as u32)
            })
            .collect();
        let set = BodySet {
            shapes: shapes.clone(),
            bodies,
        };
        let radius = |k: usize| set.shapes[set.bodies[k].shape as usize].radius();
        // Brute force: the overlap with the lowest second index, then lowest first.
        let mut expected = None;
        'search: for second in 0..count {
            for first in 0..second {
                let d = b.minimum_image(set.bodies[first].position - set.bodies[second].position);
                let minimum = radius(first) + radius(second);
                if d.length() < minimum {
                    expected = Some(Error::Overlap {
                        first,
                        second,
                        distance: d.length(),
                        minimum,
                    });
                    break 'search;
                }
            }
        }
        match (check_overlaps(&b, &set), expected) {
            (Ok(()), None) => clear += 1,
            (Err(e), Some(x)) => {
                assert_eq!(e, x);
                found += 1;
            }
            (got, x) => panic!("trial {trial}: {got:?}, expected {x:?}"),
        }
    }
    assert!(found > 50 && clear > 50, "{found} {clear}");
    // An unknown shape.
    let set = BodySet {
        shapes,
        bodies: vec![disc_at(DVec2::ONE, 2)],
    };
    assert!(matches!(check_overlaps(&b, &set), Err(Error::Bodies(_))));
    assert_eq!(check_overlaps(&b, &BodySet::default()), Ok(()));
}
