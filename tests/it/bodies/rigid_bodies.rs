//! Rigid bodies: body shapes, rotations and the free rotation of `Space`, tether laws.
//!
//! Every formula is tested against an independent oracle: the template geometries and their
//! moments of inertia against hand-computed values, `from_sites` against the invariants of a
//! rigid motion (pairwise distances, orientation, the invariants of the inertia tensor), the
//! rotations against vector identities, and the free rotation against the conservation laws
//! of the torque-free rigid body and the analytic solutions of the symmetric and the
//! asymmetric (Euler) top.

use dpd::Error;
use dpd::body::{BodyShape, PAPER_SITE_RADIUS_RATIO};
use dpd::space::{D2, D3, Space};
use glam::{DQuat, DVec2, DVec3};
use std::f64::consts::{PI, TAU};

const EPS: f64 = f64::EPSILON;

/// A small deterministic generator (splitmix64): the tests' random inputs from fixed seeds.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [-1, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    /// A standard normal variate (Box-Muller).
    fn normal(&mut self) -> f64 {
        let u = 0.5 * (self.uniform() + 1.0);
        let v = 0.5 * (self.uniform() + 1.0);
        (-2.0 * (1.0 - u).ln()).sqrt() * (TAU * v).cos()
    }
    fn rotation<S: Space>(&mut self) -> S::Rotation {
        S::rotation_from_normals([self.normal(), self.normal(), self.normal(), self.normal()])
    }
}

/// What the generic tests need of a dimension beyond the public `Space` API: random vectors and
/// angular quantities, and principal moments from a list.
trait Fixture: Space {
    fn vector(rng: &mut Rng) -> Self::Vector;
    fn angular(rng: &mut Rng) -> Self::Angular;
    /// The moments `m` (in 2D the first).
    fn moments(m: [f64; 3]) -> Self::Inertia;
    fn angular_norm(a: Self::Angular) -> f64 {
        Self::angular_dot(a, a).sqrt()
    }
}

impl Fixture for D2 {
    fn vector(rng: &mut Rng) -> DVec2 {
        DVec2::new(rng.uniform(), rng.uniform())
    }
    fn angular(rng: &mut Rng) -> f64 {
        rng.uniform()
    }
    fn moments(m: [f64; 3]) -> f64 {
        m[0]
    }
}

impl Fixture for D3 {
    fn vector(rng: &mut Rng) -> DVec3 {
        DVec3::new(rng.uniform(), rng.uniform(), rng.uniform())
    }
    fn angular(rng: &mut Rng) -> DVec3 {
        DVec3::new(rng.uniform(), rng.uniform(), rng.uniform())
    }
    fn moments(m: [f64; 3]) -> DVec3 {
        DVec3::from_array(m)
    }
}

/// Numbers in scientific notation, for the measured errors the tests print.
fn sci(values: &[f64]) -> String {
    let values: Vec<String> = values.iter().map(|v| format!("{v:.3e}")).collect();
    values.join(", ")
}

fn length<S: Space>(v: S::Vector) -> f64 {
    S::dot(v, v).sqrt()
}

fn centroid<S: Space>(sites: &[S::Vector]) -> S::Vector {
    sites.iter().fold(S::zero(), |a, &s| a + s) * (1.0 / sites.len() as f64)
}

/// Whether two shapes are the same bit for bit (sites, moments and radius; `PartialEq` on
/// floats would let `-0.0` equal `0.0`).
fn same_bits<S: Space>(a: &BodyShape<S>, b: &BodyShape<S>) -> bool {
    let bits = |shape: &BodyShape<S>| {
        let mut bits: Vec<u64> = shape
            .sites()
            .iter()
            .flat_map(|&s| (0..S::DIM).map(move |k| s[k].to_bits()))
            .collect();
        bits.push(shape.radius().to_bits());
        bits
    };
    // JSON writes a float's shortest round-trip digits, one string per bit pattern.
    let inertia = |shape: &BodyShape<S>| serde_json::to_string(&shape.inertia(1.0)).expect("json");
    bits(a) == bits(b) && inertia(a) == inertia(b)
}

// ---------------------------------------------------------------------------------------------
// 1. Templates.

#[test]
fn disc_sites_are_a_centre_and_a_regular_polygon() -> Result<(), Error> {
    for constituents in [2, 3, 4, 7, 13] {
        let radius = 0.3;
        let disc = BodyShape::<D2>::disc(constituents, radius)?;
        assert_eq!(disc.len(), constituents);
        assert!(!disc.is_empty());
        let rim = constituents - 1;
        if rim == 1 {
            // Two sites: the centroid is halfway, so the body frame puts both at r/2.
            assert_eq!(disc.sites()[0], DVec2::new(-0.15, 0.0));
            assert_eq!(disc.sites()[1], DVec2::new(0.15, 0.0));
            assert_eq!(disc.inertia(1.0), 2.0 * 0.15 * 0.15);
            continue;
        }
        assert_eq!(disc.sites()[0], DVec2::ZERO);
        for (k, &s) in disc.sites()[1..].iter().enumerate() {
            let angle = TAU * k as f64 / rim as f64;
            let expected = DVec2::new(angle.cos(), angle.sin()) * radius;
            // cos and sin are correctly rounded to within an ulp: 2 ulps of the radius.
            assert!(
                (s - expected).abs().max_element() <= 2.0 * EPS * radius,
                "{s} {expected}"
            );
            assert!((s.length() - radius).abs() <= 2.0 * EPS * radius);
        }
        // The rim's centroid vanishes (sum of the roots of unity), to round-off.
        assert!(centroid::<D2>(disc.sites()).length() <= 4.0 * EPS * radius);
        // Unit masses: I = sum r^2 = (p - 1) r^2, to the round-off of p terms.
        let expected = rim as f64 * radius * radius;
        assert!((disc.inertia(1.0) - expected).abs() <= 4.0 * constituents as f64 * EPS * expected);
        assert!((disc.inertia(2.5) - 2.5 * expected).abs() <= 1e-14 * expected);
        assert_eq!(
            disc.radius(),
            disc.sites().iter().map(|s| s.length()).fold(0.0, f64::max)
        );
    }
    Ok(())
}

#[test]
fn paper_disc_has_a_quarter_of_the_mean_spacing_as_radius() -> Result<(), Error> {
    assert_eq!(PAPER_SITE_RADIUS_RATIO, 0.25);
    // n = 9 in 2D: d_bar = 1/sqrt 9 = 1/3, so r = 1/12.
    let disc = BodyShape::<D2>::paper_disc(4, 9.0)?;
    assert!((disc.radius() - 1.0 / 12.0).abs() <= 2.0 * EPS / 12.0);
    assert_eq!(disc.len(), 4);
    // n = 4: d_bar = 1/2, r = 1/8 exactly.
    let disc = BodyShape::<D2>::paper_disc(7, 4.0)?;
    assert!((disc.radius() - 0.125).abs() <= 2.0 * EPS * 0.125);
    assert!(same_bits(&disc, &BodyShape::<D2>::disc(7, 0.125)?));
    Ok(())
}

#[test]
fn octahedron_sites_are_on_the_axes() -> Result<(), Error> {
    let r = 0.7;
    for centre in [false, true] {
        let shape = BodyShape::<D3>::octahedron(r, centre)?;
        let mut expected = vec![
            DVec3::X * r,
            -DVec3::X * r,
            DVec3::Y * r,
            -DVec3::Y * r,
            DVec3::Z * r,
            -DVec3::Z * r,
        ];
        if centre {
            expected.insert(0, DVec3::ZERO);
        }
        // Exactly representable and already principal: kept bit for bit.
        assert_eq!(shape.sites(), &expected[..]);
        assert_eq!(centroid::<D3>(shape.sites()), DVec3::ZERO);
        assert_eq!(shape.radius(), r);
        // I_x = sum (y^2 + z^2) = 4 r^2 on each axis; the centre adds nothing. One rounding
        // of r^2 and exact additions of equal terms: within 2 ulps.
        let i = shape.inertia(1.0);
        let four_r2 = 4.0 * r * r;
        assert!(
            (i - DVec3::splat(four_r2)).abs().max_element() <= 2.0 * EPS * four_r2,
            "{i}"
        );
    }
    Ok(())
}

#[test]
fn cube_sites_are_the_corners() -> Result<(), Error> {
    let r = 0.3;
    for centre in [false, true] {
        let shape = BodyShape::<D3>::cube(r, centre)?;
        assert_eq!(shape.len(), 8 + usize::from(centre));
        let corners = if centre {
            assert_eq!(shape.sites()[0], DVec3::ZERO);
            &shape.sites()[1..]
        } else {
            shape.sites()
        };
        let half_edge = r / 3f64.sqrt();
        let mut seen = Vec::new();
        for &s in corners {
            // Every component is +-r/sqrt 3 (one rounding in the division, one in the sqrt).
            assert!((s.abs() - DVec3::splat(half_edge)).abs().max_element() <= 2.0 * EPS * r);
            assert!((s.length() - r).abs() <= 4.0 * EPS * r);
            seen.push(s.signum());
        }
        seen.sort_by(|a, b| a.to_array().partial_cmp(&b.to_array()).expect("finite"));
        seen.dedup();
        assert_eq!(seen.len(), 8, "all eight corners");
        assert!(centroid::<D3>(shape.sites()).length() <= 4.0 * EPS * r);
        // Each corner is at (2/3) r^2 squared distance from every axis: I = 8 (2/3) r^2.
        let expected = 8.0 * 2.0 / 3.0 * r * r;
        let i = shape.inertia(1.0);
        assert!(
            (i - DVec3::splat(expected)).abs().max_element() <= 16.0 * EPS * expected,
            "{i}"
        );
        assert_eq!(
            shape.radius(),
            corners.iter().map(|s| s.length()).fold(0.0, f64::max)
        );
    }
    Ok(())
}

#[test]
fn templates_refuse_bad_parameters() {
    assert!(matches!(
        BodyShape::<D2>::disc(1, 0.3),
        Err(Error::BodyShape(_))
    ));
    assert!(matches!(
        BodyShape::<D2>::disc(0, 0.3),
        Err(Error::BodyShape(_))
    ));
    for bad in [0.0, -0.3, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            BodyShape::<D2>::disc(4, bad),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            BodyShape::<D2>::paper_disc(4, bad),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            BodyShape::<D3>::octahedron(bad, true),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            BodyShape::<D3>::cube(bad, false),
            Err(Error::NotPositive { .. })
        ));
    }
}

#[test]
fn templates_are_kept_bit_for_bit_on_reloading() -> Result<(), Error> {
    let reload_d2 = |s: BodyShape<D2>| -> Result<(), Error> {
        assert!(same_bits(&s, &BodyShape::from_sites(s.sites().to_vec())?));
        Ok(())
    };
    let reload_d3 = |s: BodyShape<D3>| -> Result<(), Error> {
        assert!(same_bits(&s, &BodyShape::from_sites(s.sites().to_vec())?));
        Ok(())
    };
    for p in [3, 4, 7, 10] {
        reload_d2(BodyShape::disc(p, 0.2)?)?;
    }
    for centre in [false, true] {
        reload_d3(BodyShape::octahedron(0.2, centre)?)?;
        reload_d3(BodyShape::cube(0.2, centre)?)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// 2. Shapes from any list of sites.

/// Random sites about a centroid far from the origin.
fn random_sites<S: Fixture>(seed: u64, count: usize) -> Vec<S::Vector> {
    let mut rng = Rng(seed);
    let offset = S::vector(&mut rng) * 5.0;
    (0..count)
        .map(|_| offset + S::vector(&mut rng) * 0.8)
        .collect()
}

/// `from_sites` is a rigid motion of the input into its frame: centred, distances kept, the
/// trace of the inertia tensor (`2 sum |s - c|^2` in 3D, `sum |s - c|^2` in 2D) kept; loading
/// the result again gives the same shape bit for bit, from its sites and through JSON.
fn from_sites_is_a_rigid_motion<S: Fixture>() -> Result<(), Error> {
    for seed in 1..=20 {
        let input = random_sites::<S>(seed, 3 + seed as usize % 10);
        let shape = BodyShape::<S>::from_sites(input.clone())?;
        let out = shape.sites();
        assert_eq!(out.len(), input.len());
        // The input's coordinates are ~5: the recentred sites carry round-off of ~5 eps.
        let tol = 64.0 * EPS * 5.0;
        assert!(length::<S>(centroid::<S>(out)) <= tol);
        for i in 0..out.len() {
            for j in 0..i {
                let d_in = length::<S>(input[i] - input[j]);
                let d_out = length::<S>(out[i] - out[j]);
                assert!((d_in - d_out).abs() <= tol, "{i} {j}: {d_in} {d_out}");
            }
        }
        let c = centroid::<S>(&input);
        let sum_r2: f64 = input.iter().map(|&s| S::dot(s - c, s - c)).sum();
        let trace = serde_json::to_value(shape.inertia(1.0)).expect("json");
        let trace: f64 = match trace {
            serde_json::Value::Number(n) => n.as_f64().expect("f64"),
            serde_json::Value::Array(a) => a.iter().map(|x| x.as_f64().expect("f64")).sum(),
            other => panic!("unexpected inertia {other}"),
        };
        let expected = if S::DIM == 2 { sum_r2 } else { 2.0 * sum_r2 };
        assert!(
            (trace - expected).abs() <= 1e-13 * expected,
            "{trace} {expected}"
        );
        assert_eq!(
            shape.radius(),
            out.iter().map(|&s| length::<S>(s)).fold(0.0, f64::max)
        );

        let again = BodyShape::<S>::from_sites(out.to_vec())?;
        assert!(
            same_bits(&shape, &again),
            "seed {seed}: reloaded sites differ"
        );
        let json = serde_json::to_string(&shape).expect("to JSON");
        let read: BodyShape<S> = serde_json::from_str(&json).expect("from JSON");
        assert!(
            same_bits(&shape, &read),
            "seed {seed}: JSON round trip differs"
        );
    }
    Ok(())
}

#[test]
fn from_sites_is_a_rigid_motion_d2() -> Result<(), Error> {
    from_sites_is_a_rigid_motion::<D2>()
}

#[test]
fn from_sites_is_a_rigid_motion_d3() -> Result<(), Error> {
    from_sites_is_a_rigid_motion::<D3>()
}

/// The inertia tensor of unit masses at `sites` about the origin, `sum |s|^2 1 - s s^T`.
fn inertia_tensor(sites: &[DVec3]) -> [[f64; 3]; 3] {
    let mut t = [[0.0; 3]; 3];
    for s in sites {
        for (i, row) in t.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x += if i == j { s.length_squared() } else { 0.0 } - s[i] * s[j];
            }
        }
    }
    t
}

/// The invariants of a symmetric 3x3 matrix: trace, sum of principal 2x2 minors, determinant
/// (the coefficients of its characteristic polynomial, so functions of the eigenvalues alone).
fn invariants(t: [[f64; 3]; 3]) -> [f64; 3] {
    let trace = t[0][0] + t[1][1] + t[2][2];
    let minors = t[0][0] * t[1][1] - t[0][1] * t[1][0] + t[0][0] * t[2][2] - t[0][2] * t[2][0]
        + t[1][1] * t[2][2]
        - t[1][2] * t[2][1];
    let det = t[0][0] * (t[1][1] * t[2][2] - t[1][2] * t[2][1])
        - t[0][1] * (t[1][0] * t[2][2] - t[1][2] * t[2][0])
        + t[0][2] * (t[1][0] * t[2][1] - t[1][1] * t[2][0]);
    [trace, minors, det]
}

#[test]
fn from_sites_turns_3d_sites_into_their_principal_frame() -> Result<(), Error> {
    const SEEDS: u64 = 2000;
    let mut worst_off = 0.0f64;
    for seed in 1..=SEEDS {
        let input = random_sites::<D3>(100 + seed, 4 + seed as usize % 12);
        let shape = BodyShape::<D3>::from_sites(input.clone())?;
        let out = shape.sites();
        let t = inertia_tensor(out);
        let moments = shape.inertia(1.0);
        let scale = moments.max_element();
        // The tensor of the returned sites is diagonal with the returned moments, to the
        // round-off of sums of products of coordinates ~1 (n terms, a few ulps each), far
        // below the Jacobi tolerance (off-diagonal <= 1e-15 of the diagonal).
        let tol = 64.0 * EPS * scale;
        for i in 0..3 {
            assert!(
                (t[i][i] - moments[i]).abs() <= tol,
                "seed {seed}: {t:?} {moments}"
            );
            for j in 0..3 {
                if i != j {
                    worst_off = worst_off.max(t[i][j].abs() / scale);
                    assert!(t[i][j].abs() <= tol, "seed {seed}: {t:?}");
                }
            }
        }
        // The moments are the eigenvalues of the input's tensor about its centroid: the same
        // characteristic polynomial (its invariants are homogeneous of degree 1, 2, 3).
        let c = centroid::<D3>(&input);
        let centred: Vec<DVec3> = input.iter().map(|&s| s - c).collect();
        let [a1, a2, a3] = invariants(inertia_tensor(&centred));
        let (x, y, z) = (moments.x, moments.y, moments.z);
        assert!((x + y + z - a1).abs() <= 1e-13 * scale);
        assert!((x * y + y * z + z * x - a2).abs() <= 1e-13 * scale * scale);
        assert!((x * y * z - a3).abs() <= 1e-13 * scale.powi(3));
        // A proper rotation, not a reflection: signed volumes are kept.
        let volume = |s: &[DVec3]| (s[1] - s[0]).dot((s[2] - s[0]).cross(s[3] - s[0]));
        assert!((volume(out) - volume(&input)).abs() <= 1e-12, "seed {seed}");
        // Principal sites are kept bit for bit.
        assert!(
            same_bits(&shape, &BodyShape::from_sites(out.to_vec())?),
            "seed {seed}"
        );
    }
    eprintln!("largest off-diagonal inertia / largest moment: {worst_off:.2e}");
    Ok(())
}

fn from_sites_refuses_bad_lists<S: Fixture>() {
    let mut rng = Rng(7);
    let v = S::vector(&mut rng);
    let bad = |sites: Vec<S::Vector>| {
        matches!(BodyShape::<S>::from_sites(sites), Err(Error::BodyShape(_)))
    };
    assert!(bad(vec![]));
    assert!(bad(vec![v]), "one site");
    assert!(bad(vec![v; 5]), "all sites at one point");
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut w = S::vector(&mut rng);
        w[S::DIM - 1] = x;
        assert!(bad(vec![v, w, S::vector(&mut rng)]), "{x}");
    }
}

#[test]
fn from_sites_refuses_bad_lists_d2() {
    from_sites_refuses_bad_lists::<D2>();
    // In 2D collinear sites turn about the normal: a valid body.
    let line = vec![
        DVec2::new(0.0, 0.0),
        DVec2::new(1.0, 2.0),
        DVec2::new(3.0, 6.0),
    ];
    assert!(BodyShape::<D2>::from_sites(line).is_ok());
}

#[test]
fn from_sites_refuses_bad_lists_d3() {
    from_sites_refuses_bad_lists::<D3>();
    // Collinear: one moment vanishes (to round-off).
    let (a, b) = (
        DVec3::new(0.3, -1.2, 2.0),
        DVec3::new(1.0, 2.0, 3.0).normalize(),
    );
    for count in [2, 3, 6] {
        let line = (0..count).map(|k| a + b * (0.37 * k as f64)).collect();
        assert!(matches!(
            BodyShape::<D3>::from_sites(line),
            Err(Error::BodyShape(_))
        ));
    }
    // Off the line by a little is a body.
    let bent = vec![a, a + b, a + b * 2.0 + DVec3::new(0.0, 1e-3, 0.0)];
    assert!(BodyShape::<D3>::from_sites(bent).is_ok());
}

#[test]
fn json_refuses_bad_site_lists() {
    assert!(serde_json::from_str::<BodyShape<D3>>(r#"{"sites":[]}"#).is_err());
    assert!(serde_json::from_str::<BodyShape<D3>>(r#"{"sites":[[1,2,3]]}"#).is_err());
    assert!(
        serde_json::from_str::<BodyShape<D3>>(r#"{"sites":[[0,0,0],[1,1,1],[2,2,2]]}"#).is_err()
    );
    assert!(serde_json::from_str::<BodyShape<D2>>(r#"{"sites":[[0,0],[1,0]],"x":1}"#).is_err());
    let read: BodyShape<D2> = serde_json::from_str(r#"{"sites":[[-1,0],[1,0]]}"#).expect("ok");
    assert_eq!(read.inertia(1.0), 2.0);
}

// ---------------------------------------------------------------------------------------------
// 3. Rotations.

/// `rotate` and `to_box_frame` are the same proper rotation, `to_body_frame` and
/// `inverse_rotation` its inverse, and `cross`, `angular_cross` and `angular_dot` obey the
/// vector identities: checked on random inputs to a round-off tolerance (a few ulps of the
/// inputs' ~1 magnitude per operation).
fn rotations_obey_vector_identities<S: Fixture>() {
    let mut rng = Rng(S::DIM as u64);
    let tol = 16.0 * EPS;
    let close = |a: f64, b: f64| (a - b).abs() <= tol;
    let close_v = |a: S::Vector, b: S::Vector| length::<S>(a - b) <= tol;
    let close_a = |a: S::Angular, b: S::Angular| S::angular_norm(a - b) <= tol;
    for _ in 0..1000 {
        let q = rng.rotation::<S>();
        let (a, b) = (S::vector(&mut rng), S::vector(&mut rng));
        let (w, u) = (S::angular(&mut rng), S::angular(&mut rng));
        // Lengths and angles are kept.
        assert!(close(length::<S>(S::rotate(q, a)), length::<S>(a)));
        assert!(close(
            S::dot(S::rotate(q, a), S::rotate(q, b)),
            S::dot(a, b)
        ));
        assert!(close(
            S::angular_norm(S::to_box_frame(q, w)),
            S::angular_norm(w)
        ));
        assert!(close(
            S::angular_dot(S::to_body_frame(q, w), S::to_body_frame(q, u)),
            S::angular_dot(w, u)
        ));
        // Inverses.
        assert!(close_a(S::to_box_frame(q, S::to_body_frame(q, w)), w));
        assert!(close_a(S::to_body_frame(q, S::to_box_frame(q, w)), w));
        assert!(close_v(
            S::rotate(S::inverse_rotation(q), S::rotate(q, a)),
            a
        ));
        assert!(close_v(S::rotate(S::identity_rotation(), a), a));
        // Antisymmetry and the triple product (a x b).w = (w x a).b.
        assert!(close_a(S::cross(a, b), -S::cross(b, a)));
        assert!(close_a(S::cross(a, a), S::Angular::default()));
        assert!(close(
            S::angular_dot(S::cross(a, b), w),
            S::dot(S::angular_cross(w, a), b)
        ));
        // w x r is perpendicular to r, and (r x (w x r)).w = |w x r|^2.
        let v = S::angular_cross(w, a);
        assert!(close(S::dot(v, a), 0.0));
        assert!(close(S::angular_dot(S::cross(a, v), w), S::dot(v, v)));
        // Angular quantities turn with the vectors they are made of: the rotations of
        // `rotate` and `to_box_frame` are one and the same.
        assert!(close_a(
            S::cross(S::rotate(q, a), S::rotate(q, b)),
            S::to_box_frame(q, S::cross(a, b))
        ));
        assert!(close_v(
            S::angular_cross(S::to_box_frame(q, w), S::rotate(q, a)),
            S::rotate(q, S::angular_cross(w, a))
        ));
    }
}

#[test]
fn rotations_obey_vector_identities_d2() {
    rotations_obey_vector_identities::<D2>();
}

#[test]
fn rotations_obey_vector_identities_d3() {
    rotations_obey_vector_identities::<D3>();
}

#[test]
fn rotations_in_2d_match_the_analytic_forms() {
    let mut rng = Rng(3);
    for _ in 0..100 {
        let theta = PI * rng.uniform() * 3.0;
        let v = D2::vector(&mut rng);
        let (c, s) = (theta.cos(), theta.sin());
        let expected = DVec2::new(c * v.x - s * v.y, s * v.x + c * v.y);
        assert!((D2::rotate(theta, v) - expected).length() <= 4.0 * EPS);
        let (a, b) = (D2::vector(&mut rng), D2::vector(&mut rng));
        assert!((D2::cross(a, b) - (a.x * b.y - a.y * b.x)).abs() <= 2.0 * EPS);
        let w = rng.uniform();
        // w z x (x, y) = w (-y, x).
        assert!((D2::angular_cross(w, a) - DVec2::new(-w * a.y, w * a.x)).length() <= 2.0 * EPS);
        // r x (w x r) = w |r|^2 in the plane.
        assert!(
            (D2::cross(a, D2::angular_cross(w, a)) - w * a.length_squared()).abs() <= 8.0 * EPS
        );
        assert_eq!(D2::to_box_frame(theta, w), w);
        assert_eq!(D2::to_body_frame(theta, w), w);
        assert_eq!(D2::inverse_rotation(theta), -theta);
    }
    // Counter-clockwise.
    assert!((D2::rotate(PI / 2.0, DVec2::X) - DVec2::Y).length() <= EPS);
    assert_eq!(D2::cross(DVec2::X, DVec2::Y), 1.0);
    assert_eq!(D2::angular_cross(2.0, DVec2::X), DVec2::new(0.0, 2.0));
    assert_eq!(D2::ROTATIONAL_DIM, 1);
    // The angle of (g0, g1).
    assert!((D2::rotation_from_normals([0.0, 2.0, 9.0, 9.0]) - PI / 2.0).abs() <= EPS);
}

#[test]
fn rotations_in_3d_match_the_analytic_forms() {
    assert_eq!(D3::ROTATIONAL_DIM, 3);
    let quarter_z = DQuat::from_rotation_z(PI / 2.0);
    assert!((D3::rotate(quarter_z, DVec3::X) - DVec3::Y).length() <= 2.0 * EPS);
    assert!((D3::to_box_frame(quarter_z, DVec3::X) - DVec3::Y).length() <= 2.0 * EPS);
    assert!((D3::to_body_frame(quarter_z, DVec3::Y) - DVec3::X).length() <= 2.0 * EPS);
    assert_eq!(D3::cross(DVec3::X, DVec3::Y), DVec3::Z);
    assert_eq!(D3::angular_cross(DVec3::Z, DVec3::X), DVec3::Y);
    let mut rng = Rng(4);
    for _ in 0..100 {
        let (r, w) = (D3::vector(&mut rng), D3::angular(&mut rng));
        // r x (w x r) = w |r|^2 - r (r.w).
        let lhs = D3::cross(r, D3::angular_cross(w, r));
        assert!((lhs - (w * r.length_squared() - r * r.dot(w))).length() <= 16.0 * EPS);
        // The same rotation as the matrix of the quaternion.
        let q = rng.rotation::<D3>();
        assert!((q.length() - 1.0).abs() <= 4.0 * EPS);
        assert!((D3::rotate(q, r) - glam::DMat3::from_quat(q) * r).length() <= 16.0 * EPS);
        let angular_v =
            D3::angular_velocity_of(DVec3::new(1.0, 3.0, -5.0), DVec3::new(2.0, 4.0, 8.0));
        assert_eq!(angular_v, DVec3::new(0.5, 0.75, -0.625));
    }
}

/// A shape's moments are those of the rigid motion of its sites: for a body turning at `w`
/// (body frame) the sites move at `w x s`, with kinetic energy `sum |w x s|^2 / 2 = sum I_k
/// w_k^2 / 2` and angular momentum `sum s x (w x s)`, whose body-frame angular velocity is `w`.
fn inertia_is_that_of_the_sites<S: Fixture>(shape: &BodyShape<S>) {
    let mut rng = Rng(9);
    let inertia = shape.inertia(1.0);
    for _ in 0..20 {
        let w = S::angular(&mut rng);
        let velocities = shape.sites().iter().map(|&s| S::angular_cross(w, s));
        let l = shape.sites().iter().fold(S::Angular::default(), |acc, &s| {
            acc + S::cross(s, S::angular_cross(w, s))
        });
        let two_t: f64 = velocities.map(|v| S::dot(v, v)).sum();
        let omega = S::angular_velocity_of(l, inertia);
        let scale = shape.radius().powi(2) * shape.len() as f64;
        // Sums of n products of ~r^2 terms: relative round-off ~n eps.
        assert!(S::angular_norm(omega - w) <= 1e-13 * S::angular_norm(w));
        assert!((two_t - S::angular_dot(omega, l)).abs() <= 1e-13 * scale);
    }
}

#[test]
fn inertia_is_that_of_the_sites_d2() -> Result<(), Error> {
    inertia_is_that_of_the_sites(&BodyShape::<D2>::disc(5, 0.4)?);
    inertia_is_that_of_the_sites(&BodyShape::<D2>::from_sites(random_sites::<D2>(5, 7))?);
    Ok(())
}

#[test]
fn inertia_is_that_of_the_sites_d3() -> Result<(), Error> {
    inertia_is_that_of_the_sites(&BodyShape::<D3>::cube(0.4, true)?);
    inertia_is_that_of_the_sites(&BodyShape::<D3>::octahedron(0.4, false)?);
    for seed in 1..=10 {
        inertia_is_that_of_the_sites(&BodyShape::<D3>::from_sites(random_sites::<D3>(seed, 9))?);
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// 4. The free rotation.

/// Sites follow the body's angular velocity: `d/dt rotate(q(t), s) = (q w) x (q s)` with `w` the
/// body-frame angular velocity `l / I`, by a central difference over `+-h` of the free rotation
/// (error `O(h^2 |w|^3 |s|)` from the difference and the scheme's `O(h^3)` local error,
/// `~1e-8` at `h = 1e-4`; round-off `eps / h ~ 1e-12`). This fixes the order of composition:
/// the body turns about its own axes.
fn sites_move_with_the_angular_velocity<S: Fixture>() {
    let mut rng = Rng(11);
    let inertia = S::moments([0.7, 1.3, 2.1]);
    let h = 1e-4;
    for _ in 0..50 {
        let q = rng.rotation::<S>();
        let l = S::angular(&mut rng);
        let s = S::vector(&mut rng);
        let (ahead, _) = S::free_rotation(q, l, inertia, h);
        let (behind, _) = S::free_rotation(q, l, inertia, -h);
        let velocity = (S::rotate(ahead, s) - S::rotate(behind, s)) * (0.5 / h);
        let w_box = S::to_box_frame(q, S::angular_velocity_of(l, inertia));
        let expected = S::angular_cross(w_box, S::rotate(q, s));
        assert!(
            length::<S>(velocity - expected) <= 1e-7,
            "{velocity:?} {expected:?}"
        );
    }
}

#[test]
fn sites_move_with_the_angular_velocity_d2() {
    sites_move_with_the_angular_velocity::<D2>();
}

#[test]
fn sites_move_with_the_angular_velocity_d3() {
    sites_move_with_the_angular_velocity::<D3>();
}

fn energy(l: DVec3, inertia: DVec3) -> f64 {
    0.5 * (l * l / inertia).element_sum()
}

/// Over 10^5 steps of a torque-free asymmetric body the orientation stays a unit quaternion,
/// and `|L|` and the box-frame angular momentum `q L_body` are conserved to round-off (every
/// sub-rotation is exact).
#[test]
fn free_rotation_keeps_unit_quaternions_and_the_angular_momentum() {
    let inertia = DVec3::new(0.7, 1.3, 2.1);
    let mut rng = Rng(12);
    let mut q = rng.rotation::<D3>();
    let mut l = DVec3::new(0.9, -0.6, 1.1);
    let l_box = D3::to_box_frame(q, l);
    let (mut worst_norm, mut worst_box, mut worst_length) = (0.0f64, 0.0f64, 0.0f64);
    let steps = 100_000;
    for _ in 0..steps {
        (q, l) = D3::free_rotation(q, l, inertia, 0.01);
        worst_norm = worst_norm.max((q.length() - 1.0).abs());
        worst_box = worst_box.max((D3::to_box_frame(q, l) - l_box).length() / l_box.length());
        worst_length = worst_length.max((l.length() - l_box.length()).abs() / l_box.length());
    }
    eprintln!(
        "10^5 steps: max ||q| - 1| = {worst_norm:.2e}, max |L_box - L_0| / |L| = {worst_box:.2e}, \
         max ||L| - |L_0|| / |L| = {worst_length:.2e}"
    );
    // Renormalised every step: |q| is 1 to the rounding of the normalisation (the norm's
    // square root and the scaling, each half an ulp per component): a few eps.
    assert!(worst_norm <= 4.0 * EPS);
    // Each step rounds q and L by a few eps (5 quaternion products, 5 vector rotations), the
    // errors of successive steps adding as a random walk: ~ 10 eps sqrt(N) = 7e-13 at 10^5.
    // The bound, 100 eps sqrt(N), allows a walk with drift but not a truncation error.
    let walk = 100.0 * EPS * (steps as f64).sqrt();
    assert!(worst_box <= walk, "{worst_box:.2e} > {walk:.2e}");
    assert!(worst_length <= walk, "{worst_length:.2e} > {walk:.2e}");
}

/// The largest relative energy error `|E(t) - E(0)| / E(0)` over `t <= 50`.
fn energy_error(dt: f64) -> f64 {
    let inertia = DVec3::new(0.7, 1.3, 2.1);
    let mut l = DVec3::new(0.9, -0.6, 1.1);
    let mut q = DQuat::IDENTITY;
    let e0 = energy(l, inertia);
    let mut worst = 0.0f64;
    for _ in 0..(50.0 / dt).round() as usize {
        (q, l) = D3::free_rotation(q, l, inertia, dt);
        worst = worst.max((energy(l, inertia) - e0).abs() / e0);
    }
    worst
}

/// The splitting conserves the kinetic energy `sum L_k^2 / 2 I_k` only to `O(dt^2)`, in a
/// bounded oscillation (it conserves a modified energy `E + dt^2 E_2 + ...` exactly): halving
/// `dt` divides the error by 4 to within the `O(dt^4)` rest, and it does not grow with time.
#[test]
fn free_rotation_conserves_energy_to_second_order() {
    let errors: Vec<f64> = [0.04, 0.02, 0.01, 0.005]
        .iter()
        .map(|&dt| energy_error(dt))
        .collect();
    eprintln!(
        "energy error at dt = 0.04, 0.02, 0.01, 0.005: {}",
        sci(&errors)
    );
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        eprintln!("  ratio {ratio:.4}");
        assert!((ratio - 4.0).abs() <= 0.2, "ratio {ratio}");
    }
    // |w| ~ 1: the error is (w dt)^2 times a number of order one.
    let w = (DVec3::new(0.9, -0.6, 1.1) / DVec3::new(0.7, 1.3, 2.1)).length();
    assert!(errors[2] <= (w * 0.01).powi(2));
    // Bounded: ten times longer at dt = 0.01 is no worse than the oscillation's amplitude.
    let inertia = DVec3::new(0.7, 1.3, 2.1);
    let mut l = DVec3::new(0.9, -0.6, 1.1);
    let mut q = DQuat::IDENTITY;
    let e0 = energy(l, inertia);
    let mut late = 0.0f64;
    for step in 0..50_000 {
        (q, l) = D3::free_rotation(q, l, inertia, 0.01);
        if step >= 45_000 {
            late = late.max((energy(l, inertia) - e0).abs() / e0);
        }
    }
    eprintln!("energy error over 450 <= t <= 500 at dt = 0.01: {late:.3e}");
    assert!(late <= 1.1 * errors[2]);
}

// ---------------------------------------------------------------------------------------------
// 5. Tops.

/// The angle (unwrapped) through which the body-frame angular momentum of a symmetric top
/// (`I1 = I2 = 1`, `I3 = 1.5`, `L = (0.3, 0, 1.5)`, so `w3 = 1`) turns about axis 3 in time 20.
fn precession_angle(dt: f64) -> f64 {
    let inertia = DVec3::new(1.0, 1.0, 1.5);
    let (mut q, mut l) = (DQuat::IDENTITY, DVec3::new(0.3, 0.0, 1.5));
    let mut angle = 0.0;
    for _ in 0..(20.0 / dt).round() as usize {
        let before = l.truncate();
        (q, l) = D3::free_rotation(q, l, inertia, dt);
        let after = l.truncate();
        angle += before.perp_dot(after).atan2(before.dot(after));
    }
    angle
}

/// Torque-free precession of a symmetric top: in the body frame the angular velocity turns
/// about axis 3 at `Omega = (I3 - I1) / I1 w3` (Landau and Lifshitz, Mechanics, section 33),
/// here 0.5, so by 10 rad in time 20. The splitting's error in the angle is `O(dt^2)`: halving
/// `dt` divides it by 4, and the Richardson extrapolation `(4 a(dt/2) - a(dt)) / 3` removes
/// it, leaving the `O(dt^4)` rest.
#[test]
fn symmetric_top_precesses_at_the_analytic_rate() {
    let exact = (1.5 - 1.0) / 1.0 * (1.5 / 1.5) * 20.0;
    let dts = [0.04, 0.02, 0.01];
    let angles: Vec<f64> = dts.iter().map(|&dt| precession_angle(dt)).collect();
    let errors: Vec<f64> = angles.iter().map(|a| a - exact).collect();
    eprintln!(
        "precession angle error (exact {exact}) at dt = {dts:?}: {}",
        sci(&errors)
    );
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        eprintln!("  ratio {ratio:.4}");
        assert!((ratio - 4.0).abs() <= 0.1, "ratio {ratio}");
    }
    // The relative error of the rate is (|w| dt)^2 times a number of order one (|w| ~ 1).
    assert!(errors[2].abs() <= exact * 0.01f64.powi(2));
    let extrapolated = (4.0 * angles[2] - angles[1]) / 3.0;
    eprintln!("  extrapolated error {:.3e}", extrapolated - exact);
    // The O(dt^4) rest is ~(|w| dt)^2 = 1e-4 of the O(dt^2) error: 1e-3 leaves a margin of 10.
    assert!((extrapolated - exact).abs() <= 1e-3 * errors[2].abs());
}

const ASYMMETRIC: DVec3 = DVec3::new(1.0, 2.0, 3.0);

/// The largest body-frame angular momentum off axis `axis` over time `duration` at `dt = 0.01`,
/// and the smallest component along it.
fn largest_excursion(l: DVec3, axis: usize, duration: f64) -> (f64, f64) {
    let mut q = DQuat::IDENTITY;
    let mut l = l;
    let off = |l: DVec3| {
        let mut l = l;
        l[axis] = 0.0;
        l.length()
    };
    let (mut worst, mut along) = (off(l), l[axis]);
    for _ in 0..(duration / 0.01).round() as usize {
        (q, l) = D3::free_rotation(q, l, ASYMMETRIC, 0.01);
        worst = worst.max(off(l));
        along = along.min(l[axis]);
    }
    (worst, along)
}

/// The tennis-racket theorem: rotation about the axes of the smallest and the largest moment
/// is stable, about the intermediate one unstable. Near axis `a` of `I_a` the exact flow keeps
/// `Q = sum_k l_k^2 (1 - I_a / I_k)` (a combination of `|L|^2` and the energy); for `a` the
/// smallest or the largest axis every term has one sign, so each off-axis component is bounded
/// by `sqrt(Q / min |1 - I_a / I_k|)`. The splitting keeps `|L|` exactly and the energy to
/// `O(dt^2)` of the perturbation's energy, so the bound holds to a relative `~1e-4`. About the
/// intermediate axis a perturbation grows as `exp(lambda t)`, `lambda^2 = w2^2 (I2 - I1)
/// (I3 - I2) / (I1 I3)` (the linearised Euler equations), until the body flips over.
#[test]
fn rotation_is_stable_about_the_extreme_axes_only() {
    let delta = 1e-6;
    for (axis, l) in [
        (0, DVec3::new(1.0, delta, delta)),
        (2, DVec3::new(delta, delta, 3.0)),
    ] {
        let ia = ASYMMETRIC[axis];
        let others = [0, 1, 2].into_iter().filter(|&k| k != axis);
        let q: f64 = others
            .clone()
            .map(|k| l[k] * l[k] * (1.0 - ia / ASYMMETRIC[k]))
            .sum();
        let weakest = others
            .map(|k| (1.0 - ia / ASYMMETRIC[k]).abs())
            .fold(f64::INFINITY, f64::min);
        let bound = (q.abs() / weakest).sqrt();
        let (worst, _) = largest_excursion(l, axis, 200.0);
        eprintln!(
            "axis {}: largest excursion {:.4} delta, bound {:.4} delta",
            axis + 1,
            worst / delta,
            bound / delta
        );
        assert!(worst <= bound * (1.0 + 1e-3), "{worst} > {bound}");
    }
    // About the intermediate axis: the perturbation grows to the size of L and the body flips.
    let (worst, l2) = largest_excursion(DVec3::new(delta, 2.0, delta), 1, 200.0);
    eprintln!(
        "axis 2: largest excursion {:.3e} delta, l2 down to {:.4}",
        worst / delta,
        l2
    );
    assert!(worst >= 0.5 * 2.0);
    assert!(l2 <= -1.9, "the body turns over: l2 {}", l2);
}

/// The growth rate of a small perturbation about the intermediate axis, measured between times
/// `6 / lambda` and `12 / lambda` (the decaying mode is down by `exp(-12)` by then, the
/// perturbation still `~1e-4` of `L`, so nonlinear terms are `~1e-8`).
fn growth_rate(dt: f64, lambda: f64) -> f64 {
    let (n1, n2) = (
        (6.0 / lambda / dt).round() as usize,
        (12.0 / lambda / dt).round() as usize,
    );
    let mut q = DQuat::IDENTITY;
    let mut l = DVec3::new(1e-9, 2.0, 1e-9);
    let mut at_n1 = 0.0;
    for step in 1..=n2 {
        (q, l) = D3::free_rotation(q, l, ASYMMETRIC, dt);
        if step == n1 {
            at_n1 = DVec3::new(l.x, 0.0, l.z).length();
        }
    }
    let at_n2 = DVec3::new(l.x, 0.0, l.z).length();
    (at_n2 / at_n1).ln() / ((n2 - n1) as f64 * dt)
}

#[test]
fn intermediate_axis_instability_grows_at_the_analytic_rate() {
    let [i1, i2, i3] = ASYMMETRIC.to_array();
    let w2 = 2.0 / i2;
    let lambda = w2 * ((i2 - i1) * (i3 - i2) / (i1 * i3)).sqrt();
    let rates: Vec<f64> = [0.02, 0.01]
        .iter()
        .map(|&dt| growth_rate(dt, lambda))
        .collect();
    let errors: Vec<f64> = rates.iter().map(|r| r / lambda - 1.0).collect();
    eprintln!(
        "growth rate, lambda = {lambda:.6}: relative error at dt = 0.02, 0.01: {}",
        sci(&errors)
    );
    // O((w2 dt)^2) with w2 = 1, and a measurement error ~1e-6 (the decaying mode, exp(-12)
    // of the amplitude at the first time, over a log-ratio of 6).
    assert!(errors[1].abs() <= (w2 * 0.01).powi(2));
    assert!(errors[0].abs() <= (w2 * 0.02).powi(2));
}

/// The complete elliptic integral of the first kind `K(m)`, `m = k^2`, by the
/// arithmetic-geometric mean: `K = pi / (2 agm(1, sqrt(1 - m)))`.
fn elliptic_k(m: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - m).sqrt());
    while (a - b).abs() > 4.0 * EPS * a {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    PI / (a + b)
}

#[test]
fn elliptic_k_matches_known_values() {
    // K(0) = pi/2; K(1/2) = Gamma(1/4)^2 / (4 sqrt(pi)) = 1.854074677301372 (Abramowitz and
    // Stegun table 17.1); K(m) ~ ln(4 / sqrt(1 - m)) as m -> 1.
    assert!((elliptic_k(0.0) - PI / 2.0).abs() <= 4.0 * EPS);
    assert!((elliptic_k(0.5) - 1.854_074_677_301_372).abs() <= 1e-14);
    let m = 1.0 - 1e-12;
    assert!((elliptic_k(m) - (4.0 / (1.0 - m).sqrt()).ln()).abs() <= 1e-10);
}

/// The period of the body-frame angular velocity of the Euler top `I1 < I2 < I3` with
/// body-frame angular momentum `l` (Landau and Lifshitz, Mechanics, section 37): for
/// `M^2 > 2 E I2`, `T = 4 K(m) sqrt(I1 I2 I3 / ((I3 - I2)(M^2 - 2 E I1)))` with
/// `m = (I2 - I1)(2 E I3 - M^2) / ((I3 - I2)(M^2 - 2 E I1))`; for `M^2 < 2 E I2` the same
/// with the indices 1 and 3 exchanged.
fn euler_top_period(l: DVec3, inertia: DVec3) -> f64 {
    let m2 = l.length_squared();
    let two_e = (l * l / inertia).element_sum();
    let [i1, i2, i3] = inertia.to_array();
    let (i1, i3) = if m2 > two_e * i2 { (i1, i3) } else { (i3, i1) };
    let m = (i2 - i1) * (two_e * i3 - m2) / ((i3 - i2) * (m2 - two_e * i1));
    4.0 * elliptic_k(m) * (i1 * i2 * i3 / ((i3 - i2) * (m2 - two_e * i1))).sqrt()
}

/// The period measured from the zeros of `l2` (those of `sn`, every half period; linear
/// interpolation between steps, exact to `O(dt^3)` there since `sn'' = 0` at its zeros).
fn measured_period(l: DVec3, dt: f64, periods: f64) -> f64 {
    let duration = periods * euler_top_period(l, ASYMMETRIC);
    let (mut q, mut l) = (DQuat::IDENTITY, l);
    let mut zeros = Vec::new();
    for step in 0..(duration / dt).round() as usize {
        let before = l.y;
        (q, l) = D3::free_rotation(q, l, ASYMMETRIC, dt);
        if before != 0.0 && (before < 0.0) != (l.y < 0.0) {
            zeros.push((step as f64 + before / (before - l.y)) * dt);
        }
    }
    2.0 * (zeros[zeros.len() - 1] - zeros[0]) / (zeros.len() - 1) as f64
}

/// The splitting's period error is `O(dt^2)`: halving `dt` divides it by 4, and the Richardson
/// extrapolation matches the analytic period to the `O(dt^4)` rest and the `O(dt^3)` error of
/// the interpolated zeros.
#[test]
fn euler_top_has_the_analytic_period() {
    for l in [DVec3::new(1.0, 0.0, 2.5), DVec3::new(2.0, 0.0, 1.5)] {
        let exact = euler_top_period(l, ASYMMETRIC);
        let dts = [0.02, 0.01, 0.005];
        let periods: Vec<f64> = dts.iter().map(|&dt| measured_period(l, dt, 10.0)).collect();
        let errors: Vec<f64> = periods.iter().map(|t| t / exact - 1.0).collect();
        eprintln!(
            "L = {l}: T = {exact:.10}; relative period error at dt = {dts:?}: {}",
            sci(&errors)
        );
        for pair in errors.windows(2) {
            let ratio = pair[0] / pair[1];
            eprintln!("  ratio {ratio:.4}");
            assert!((ratio - 4.0).abs() <= 0.2, "ratio {ratio}");
        }
        let w = (l / ASYMMETRIC).length();
        assert!(errors[2].abs() <= (w * 0.005).powi(2));
        let extrapolated = (4.0 * periods[2] - periods[1]) / 3.0 / exact - 1.0;
        eprintln!("  extrapolated relative error {extrapolated:.3e}");
        // The O(dt^4) rest is ~(|w| dt)^2 < 1e-4 of the O(dt^2) error, the zeros' O(dt^3)
        // interpolation error below that: 1e-3 leaves a margin of 10.
        assert!(extrapolated.abs() <= 1e-3 * errors[2].abs());
    }
}

// ---------------------------------------------------------------------------------------------
// 6. The free rotation in 2D.

/// In 2D the free rotation is exact: the angle advances by `L / I dt` and `L` is kept bit for
/// bit. With `L / I = 6` and `dt = 1/8` every step adds exactly 3/4, so after `n` steps the
/// angle is `3n/4` with no rounding at all.
#[test]
fn free_rotation_in_2d_advances_the_angle_by_l_over_i_dt() {
    let (mut q, mut l) = (0.0, 3.0);
    for n in 1..=10_000 {
        (q, l) = D2::free_rotation(q, l, 0.5, 0.125);
        assert_eq!(l, 3.0);
        assert_eq!(q, 0.75 * n as f64);
    }
    // Any values: one rounding of each of the three operations.
    let mut rng = Rng(21);
    for _ in 0..1000 {
        let (q0, l0) = (rng.uniform() * 10.0, rng.uniform() * 3.0);
        let (inertia, dt) = (0.1 + rng.uniform().abs(), 0.01 * rng.uniform().abs());
        let (q1, l1) = D2::free_rotation(q0, l0, inertia, dt);
        assert_eq!(l1.to_bits(), l0.to_bits());
        let advance = l0 / inertia * dt;
        assert!((q1 - q0 - advance).abs() <= 2.0 * EPS * (q0.abs() + advance.abs()));
    }
}

// ---------------------------------------------------------------------------------------------
// 7. Tethers.

#[test]
fn harmonic_tether_force_and_energy() -> Result<(), Error> {
    use dpd::body::{HarmonicTether, PAPER_SPRING_STIFFNESS, Tether};
    let spring = HarmonicTether::default();
    assert_eq!(spring.h(), PAPER_SPRING_STIFFNESS);
    assert_eq!(PAPER_SPRING_STIFFNESS, 3000.0);
    let h = 1234.5;
    let spring = HarmonicTether::new(h)?;
    assert_eq!(spring.h(), h);
    assert_eq!(spring.max_stiffness(), h);
    assert_eq!(spring.energy(0.0), 0.0);
    let mut rng = Rng(31);
    for _ in 0..100 {
        let d = D3::vector(&mut rng) * 0.1;
        let d2 = d.length_squared();
        // Linear: F = -H d whatever the extension.
        assert_eq!(spring.stiffness(d2), h);
        assert_eq!(spring.energy(d2), 0.5 * h * d2);
        // The force is minus the gradient of the energy, by central differences (exact for a
        // quadratic energy but for the rounding of E ~ H |d|^2, relative eps E / (h |F|)).
        let step = 1e-4;
        let energy_at = |v: DVec3| spring.energy(v.length_squared());
        let gradient = DVec3::new(
            energy_at(d + DVec3::X * step) - energy_at(d - DVec3::X * step),
            energy_at(d + DVec3::Y * step) - energy_at(d - DVec3::Y * step),
            energy_at(d + DVec3::Z * step) - energy_at(d - DVec3::Z * step),
        ) / (2.0 * step);
        let force = -d * spring.stiffness(d2);
        let tol = 16.0 * EPS * h * 0.03 / step;
        assert!((force + gradient).length() <= tol, "{force} {gradient}");
    }
    Ok(())
}

#[test]
fn harmonic_tether_reads_and_writes_its_stiffness() -> Result<(), Error> {
    use dpd::body::HarmonicTether;
    let spring = HarmonicTether::new(1234.5)?;
    let json = serde_json::to_string(&spring).expect("to JSON");
    assert_eq!(json, r#"{"H":1234.5}"#);
    assert_eq!(
        serde_json::from_str::<HarmonicTether>(&json).expect("from JSON"),
        spring
    );
    let toml = toml::to_string(&HarmonicTether::default()).expect("to TOML");
    assert_eq!(toml.trim(), "H = 3000.0");
    assert_eq!(
        toml::from_str::<HarmonicTether>(&toml).expect("from TOML"),
        HarmonicTether::default()
    );
    for bad in [
        0.0,
        -0.0,
        -3000.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        assert!(
            matches!(HarmonicTether::new(bad), Err(Error::NotPositive { .. })),
            "{bad}"
        );
    }
    for bad in [
        r#"{"H":0}"#,
        r#"{"H":-1.5}"#,
        r#"{"H":3000,"k":1}"#,
        r#"{}"#,
    ] {
        assert!(
            serde_json::from_str::<HarmonicTether>(bad).is_err(),
            "{bad}"
        );
    }
    Ok(())
}
