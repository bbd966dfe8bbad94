//! The conservative force field of one colloid (`observe::conservative_force_field`, figure 12):
//! against a direct sum written here from eqs 2 and 9, its symmetries, its range, and the
//! values in figure 12's caption.

use dpd::body::BodyShape;
use dpd::force::{SoftRepulsion, SpeciesPairTable};
use dpd::observe::{conservative_force_field, radial_force_profile};
use dpd::params::{WATER_COMPRESSIBILITY, repulsion_from_compressibility};
use dpd::space::{D2, D3};
use glam::{DQuat, DVec2, DVec3};
use rand::SeedableRng;
use rand::distr::{Distribution, Uniform};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::{FRAC_PI_2, TAU};

/// The paper's repulsion at n = 9 (eq 30 as printed, rc = kT = 1).
const PAPER_A: f64 = 57.23 / 9.0;

/// Eqs 2 and 9 summed over explicit site positions: `a (1 - r/rc) e` from each site closer
/// than `rc` (and not on the probe).
fn direct_sum_2d(sites: &[DVec2], a: f64, rc: f64, probe: DVec2) -> DVec2 {
    let mut total = DVec2::ZERO;
    for &site in sites {
        let d = probe - site;
        let r = (d.x * d.x + d.y * d.y).sqrt();
        if r > 0.0 && r < rc {
            total += a * (1.0 - r / rc) * d / r;
        }
    }
    total
}

fn direct_sum_3d(sites: &[DVec3], a: f64, rc: f64, probe: DVec3) -> DVec3 {
    let mut total = DVec3::ZERO;
    for &site in sites {
        let d = probe - site;
        let r = (d.x * d.x + d.y * d.y + d.z * d.z).sqrt();
        if r > 0.0 && r < rc {
            total += a * (1.0 - r / rc) * d / r;
        }
    }
    total
}

/// The paper's disc sites written out: a centre and `p - 1` on a circle of radius `radius`,
/// the first on the x axis, turned by `angle`.
fn disc_sites(p: usize, radius: f64, angle: f64) -> Vec<DVec2> {
    let mut sites = vec![DVec2::ZERO];
    for k in 0..p - 1 {
        let t = angle + TAU * k as f64 / (p - 1) as f64;
        sites.push(DVec2::new(radius * t.cos(), radius * t.sin()));
    }
    sites
}

fn rng() -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(12)
}

#[test]
fn disc_field_is_the_direct_sum() {
    let uniform = Uniform::new(-1.3, 1.3).unwrap();
    let angles = Uniform::new(0.0, TAU).unwrap();
    let mut rng = rng();
    // From 3 constituents: a centre and one rim site are re-centred on their midpoint.
    for p in 3..=8 {
        for &(a, rc) in &[(PAPER_A, 1.0), (25.0, 1.0), (-3.0, 0.7), (18.0, 2.0)] {
            let force = SoftRepulsion::new(a, rc).unwrap();
            let shape = BodyShape::<D2>::paper_disc(p, 9.0).unwrap();
            for _ in 0..50 {
                let angle = angles.sample(&mut rng);
                let probe = DVec2::new(uniform.sample(&mut rng), uniform.sample(&mut rng)) * rc;
                let ours = conservative_force_field(&shape, angle, &force, 0, 0, probe);
                let direct = direct_sum_2d(&disc_sites(p, 0.25 / 3.0, angle), a, rc, probe);
                let scale = a.abs() * p as f64;
                assert!(
                    (ours - direct).length() <= 1e-13 * scale,
                    "p={p} a={a} rc={rc} angle={angle} probe={probe}: {ours} vs {direct}"
                );
            }
        }
    }
}

#[test]
fn sphere_fields_are_the_direct_sum() {
    let uniform = Uniform::new(-1.5, 1.5).unwrap();
    let normal = Uniform::new(-1.0, 1.0).unwrap();
    let mut rng = rng();
    let force = SoftRepulsion::new(25.0, 1.0).unwrap();
    for centre in [false, true] {
        for shape in [
            BodyShape::<D3>::octahedron(0.3, centre).unwrap(),
            BodyShape::<D3>::cube(0.3, centre).unwrap(),
        ] {
            for _ in 0..100 {
                let q = DQuat::from_xyzw(
                    normal.sample(&mut rng),
                    normal.sample(&mut rng),
                    normal.sample(&mut rng),
                    normal.sample(&mut rng),
                )
                .normalize();
                let probe = DVec3::new(
                    uniform.sample(&mut rng),
                    uniform.sample(&mut rng),
                    uniform.sample(&mut rng),
                );
                let ours = conservative_force_field(&shape, q, &force, 0, 0, probe);
                let sites: Vec<DVec3> = shape.sites().iter().map(|&s| q * s).collect();
                let direct = direct_sum_3d(&sites, 25.0, 1.0, probe);
                assert!(
                    (ours - direct).length() <= 1e-12,
                    "{} sites, q={q}, probe={probe}: {ours} vs {direct}",
                    shape.len()
                );
            }
        }
    }
}

/// The octahedron's sites are the written-out `+-0.3` on each axis and the cube's the eight
/// `(+-1, +-1, +-1) 0.3 / sqrt 3`, so the direct sum above checks the rotation too.
#[test]
fn sphere_sites_are_the_templates() {
    let octahedron = BodyShape::<D3>::octahedron(0.3, false).unwrap();
    let probe = DVec3::new(0.2, -0.35, 0.4);
    let written: Vec<DVec3> = [
        DVec3::X,
        -DVec3::X,
        DVec3::Y,
        -DVec3::Y,
        DVec3::Z,
        -DVec3::Z,
    ]
    .map(|v| 0.3 * v)
    .into();
    let force = SoftRepulsion::new(25.0, 1.0).unwrap();
    let ours = conservative_force_field(&octahedron, DQuat::IDENTITY, &force, 0, 0, probe);
    assert!((ours - direct_sum_3d(&written, 25.0, 1.0, probe)).length() < 1e-13);
    let cube = BodyShape::<D3>::cube(0.3, false).unwrap();
    let h = 0.3 / 3f64.sqrt();
    let corners: Vec<DVec3> = (0..8)
        .map(|c| {
            let s = |b: u32| if c >> b & 1 == 0 { -h } else { h };
            DVec3::new(s(0), s(1), s(2))
        })
        .collect();
    let ours = conservative_force_field(&cube, DQuat::IDENTITY, &force, 0, 0, probe);
    assert!((ours - direct_sum_3d(&corners, 25.0, 1.0, probe)).length() < 1e-13);
}

/// The species go to the force as (probe, constituent): a per-species table picks `a_01`.
#[test]
fn species_select_the_pair_repulsion() {
    let table = SpeciesPairTable::from_rows(vec![vec![25.0, 40.0], vec![40.0, 10.0]]).unwrap();
    let force = SoftRepulsion::per_species(table, 1.0).unwrap();
    let shape = BodyShape::<D2>::paper_disc(5, 9.0).unwrap();
    let probe = DVec2::new(0.3, 0.1);
    let sites = disc_sites(5, 0.25 / 3.0, 0.0);
    for (constituent, solvent, a) in [(0, 0, 25.0), (1, 0, 40.0), (0, 1, 40.0), (1, 1, 10.0)] {
        let ours = conservative_force_field(&shape, 0.0, &force, constituent, solvent, probe);
        assert!((ours - direct_sum_2d(&sites, a, 1.0, probe)).length() < 1e-13);
    }
}

/// Turning a disc by `2 pi / (p - 1)` or a sphere by a quarter turn about an axis maps its
/// sites onto themselves: the field is unchanged (to round-off), and mirrors to itself.
#[test]
fn symmetry_turns_leave_the_field_unchanged() {
    let uniform = Uniform::new(-1.2, 1.2).unwrap();
    let mut rng = rng();
    let force = SoftRepulsion::new(PAPER_A, 1.0).unwrap();
    for p in 3..=8 {
        let shape = BodyShape::<D2>::paper_disc(p, 9.0).unwrap();
        let turn = TAU / (p - 1) as f64;
        for _ in 0..50 {
            let probe = DVec2::new(uniform.sample(&mut rng), uniform.sample(&mut rng));
            let field = conservative_force_field(&shape, 0.0, &force, 0, 0, probe);
            for k in 1..p - 1 {
                let turned = conservative_force_field(&shape, turn * k as f64, &force, 0, 0, probe);
                assert!((turned - field).length() < 1e-12, "p={p} k={k} {probe}");
            }
            // The x axis is a mirror line (a rim site is on it).
            let mirror = |v: DVec2| DVec2::new(v.x, -v.y);
            let mirrored = conservative_force_field(&shape, 0.0, &force, 0, 0, mirror(probe));
            assert!((mirrored - mirror(field)).length() < 1e-12, "p={p} {probe}");
        }
    }
    let quarter_turns = [
        DQuat::from_rotation_x(FRAC_PI_2),
        DQuat::from_rotation_y(FRAC_PI_2),
        DQuat::from_rotation_z(FRAC_PI_2),
    ];
    for shape in [
        BodyShape::<D3>::octahedron(0.3, true).unwrap(),
        BodyShape::<D3>::cube(0.3, false).unwrap(),
    ] {
        for _ in 0..50 {
            let probe = DVec3::new(
                uniform.sample(&mut rng),
                uniform.sample(&mut rng),
                uniform.sample(&mut rng),
            );
            let field = conservative_force_field(&shape, DQuat::IDENTITY, &force, 0, 0, probe);
            for q in quarter_turns {
                let turned = conservative_force_field(&shape, q, &force, 0, 0, probe);
                assert!((turned - field).length() < 1e-12, "{q} {probe}");
            }
        }
    }
}

/// Nothing reaches beyond `radius + rc`; just inside, in the direction of a site, it does.
#[test]
fn field_vanishes_beyond_radius_plus_cutoff() {
    let angles = Uniform::new(0.0, TAU).unwrap();
    let mut rng = rng();
    for rc in [0.5, 1.0, 2.0] {
        let force = SoftRepulsion::new(PAPER_A, rc).unwrap();
        for p in 2..=8 {
            let shape = BodyShape::<D2>::paper_disc(p, 9.0).unwrap();
            let reach = shape.radius() + rc;
            for _ in 0..50 {
                let t = angles.sample(&mut rng);
                let probe = DVec2::new(t.cos(), t.sin()) * reach * (1.0 + 1e-12);
                let angle = angles.sample(&mut rng);
                let field = conservative_force_field(&shape, angle, &force, 0, 0, probe);
                assert_eq!(field, DVec2::ZERO, "p={p} rc={rc} {probe}");
            }
            let inside = DVec2::X * (reach - 1e-6);
            assert!(conservative_force_field(&shape, 0.0, &force, 0, 0, inside).x > 0.0);
        }
        for shape in [
            BodyShape::<D3>::octahedron(0.3, false).unwrap(),
            BodyShape::<D3>::cube(0.3, true).unwrap(),
        ] {
            let reach = shape.radius() + rc;
            for v in [
                DVec3::X,
                DVec3::Y,
                DVec3::Z,
                DVec3::ONE.normalize(),
                -DVec3::ONE,
            ] {
                let probe = v.normalize() * reach * (1.0 + 1e-12);
                let field = conservative_force_field(&shape, DQuat::IDENTITY, &force, 0, 0, probe);
                assert_eq!(field, DVec3::ZERO, "rc={rc} {probe}");
            }
            let site = shape.sites()[shape.len() - 1];
            let inside = site.normalize() * (reach - 1e-6);
            let field = conservative_force_field(&shape, DQuat::IDENTITY, &force, 0, 0, inside);
            assert!(field.dot(site) > 0.0);
        }
    }
}

/// A symmetric shape's centre feels no net force; a site on the probe adds nothing.
#[test]
fn centre_of_a_symmetric_shape_feels_nothing() {
    let force = SoftRepulsion::new(PAPER_A, 1.0).unwrap();
    for p in 3..=8 {
        let shape = BodyShape::<D2>::paper_disc(p, 9.0).unwrap();
        let f = conservative_force_field(&shape, 0.3, &force, 0, 0, DVec2::ZERO);
        assert!(f.length() < 1e-13 * PAPER_A * p as f64, "p={p}: {f}");
    }
    let cube = BodyShape::<D3>::cube(0.3, true).unwrap();
    let f = conservative_force_field(&cube, DQuat::IDENTITY, &force, 0, 0, DVec3::ZERO);
    assert!(f.length() < 1e-12, "{f}");
}

/// Figure 12's caption: the total conservative force at r = 0.25 around the n = 9 discs is
/// 18.7044, 23.1648 and 27.7394 for 4, 5 and 6 constituents.
///
/// Along a rim site with a = 57.23 / 9 (eq 30 as printed) we get 18.704358, 23.193199 and
/// 27.739376: the 4- and 6-constituent values to all four printed decimals. The 5-constituent
/// value is 0.0284 (0.12%) below ours; it is not the value between two rim sites either
/// (23.055824, the smallest over all directions at r = 0.25), but lies between the two.
#[test]
fn papers_figure_12_values() {
    let force = SoftRepulsion::new(PAPER_A, 1.0).unwrap();
    let at = |p: usize, direction: f64, force: &SoftRepulsion| {
        let shape = BodyShape::<D2>::paper_disc(p, 9.0).unwrap();
        let e = DVec2::from_angle(direction);
        let profile = radial_force_profile(&shape, 0.0, force, 0, 0, e, &[0.25]).unwrap()[0];
        // Along a mirror line the field is radial.
        assert!((profile.radial - profile.magnitude).abs() < 1e-12);
        profile.magnitude
    };
    let printed = [(4, 18.7044), (5, 23.1648), (6, 27.7394)];
    let along_site = printed.map(|(p, _)| at(p, 0.0, &force));
    let between = printed.map(|(p, _)| at(p, std::f64::consts::PI / (p - 1) as f64, &force));
    eprintln!("along a rim site: {along_site:?}; between two: {between:?}");
    // Rounded to four decimals: the printed values for 4 and 6.
    assert!((along_site[0] - 18.7044).abs() <= 5e-5, "{}", along_site[0]);
    assert!((along_site[2] - 27.7394).abs() <= 5e-5, "{}", along_site[2]);
    assert!((along_site[0] - 18.704358).abs() < 1e-6);
    assert!((along_site[1] - 23.193199).abs() < 1e-6);
    assert!((along_site[2] - 27.739376).abs() < 1e-6);
    // 5 constituents: the printed value is 0.12% below ours, above the minimum between sites.
    assert!((along_site[1] - 23.1648 - 0.0284).abs() < 1e-4);
    assert!(between[1] < 23.1648 && 23.1648 < along_site[1]);
    assert!((between[1] - 23.055824).abs() < 1e-6);
    // Between two rim sites does not match 4 or 6 either.
    assert!((between[0] - 18.7044).abs() > 0.3 && (between[2] - 27.7394).abs() > 0.05);
    // The field grows with the constituents in every direction (the caption's conclusion).
    assert!(along_site[0] < along_site[1] && along_site[1] < along_site[2]);
    assert!(between[0] < between[1] && between[1] < between[2]);
    // a from kappa^-1 = 15.98 (57.2194 / 9): 0.02% lower, off in the fourth decimal; the paper
    // used its rounded 57.23.
    let a = repulsion_from_compressibility::<D2>(9.0, 1.0, 1.0, WATER_COMPRESSIBILITY).unwrap();
    let water = SoftRepulsion::new(a, 1.0).unwrap();
    let (four, six) = (at(4, 0.0, &water), at(6, 0.0, &water));
    assert!(
        (four - 18.7009).abs() < 5e-5 && (six - 27.7342).abs() < 5e-5,
        "{four} {six}"
    );
}

#[test]
fn profile_checks_its_input() {
    let force = SoftRepulsion::new(PAPER_A, 1.0).unwrap();
    let shape = BodyShape::<D2>::paper_disc(4, 9.0).unwrap();
    let profile = |d: DVec2, r: f64| radial_force_profile(&shape, 0.0, &force, 0, 0, d, &[r]);
    assert!(matches!(
        profile(DVec2::ZERO, 0.1),
        Err(dpd::Error::Observable(_))
    ));
    assert!(matches!(
        profile(DVec2::new(f64::NAN, 1.0), 0.1),
        Err(dpd::Error::Observable(_))
    ));
    assert!(matches!(
        profile(DVec2::X, -0.1),
        Err(dpd::Error::OutOfRange { .. })
    ));
    assert!(matches!(
        profile(DVec2::X, f64::INFINITY),
        Err(dpd::Error::NotFinite { .. })
    ));
    // The direction's length does not matter.
    let long = profile(DVec2::new(0.0, 7.0), 0.3).unwrap();
    let unit = profile(DVec2::Y, 0.3).unwrap();
    assert_eq!(long, unit);
    let empty = radial_force_profile(&shape, 0.0, &force, 0, 0, DVec2::X, &[]).unwrap();
    assert!(empty.is_empty());
}
