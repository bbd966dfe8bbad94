//! Lees-Edwards geometry against brute force: the sheared minimum image, the wrap through the
//! sheared boundary and the cell list's pairs, for any offset.
//!
//! The oracle is a search over the images `b + i L_x e_x + j (L_y e_y + delta e_x) + k L_z e_z`
//! for `|i|, |j|, |k| <= 2`, which holds the nearest one whenever the separation is within a
//! box of the origin (two images out cover the x shift of up to half an edge). Every test is
//! generic over the dimension; proptest runs with fixed seeds and no persistence files.

use crate::common;
use common::config;
use dpd::boundary::PeriodicBox;
use dpd::neighbor::CellList;
use dpd::space::{D2, D3, Space};
use proptest::prelude::*;
use std::collections::HashSet;

/// A sheared box with the given edges whose offset has grown for `time` at `rate`.
fn sheared_box<S: Space>(edges: &[f64], rate: f64, time: f64) -> PeriodicBox<S> {
    let mut b = PeriodicBox::<S>::new(S::from_components(edges))
        .unwrap()
        .with_shear_rate(rate)
        .unwrap();
    b.advance_shear(time);
    b
}

/// The nearest image of `b` seen from `a`: its squared distance and its y image `j`.
fn brute_force<S: Space>(periodic_box: &PeriodicBox<S>, a: S::Vector, b: S::Vector) -> (f64, i32) {
    let edges = periodic_box.edges();
    let offset = periodic_box.shear_offset();
    let reach = |axis: usize| if axis < S::DIM { 2 } else { 0 };
    let mut best = (f64::INFINITY, 0);
    for i in -2..=2 {
        for j in -2..=2 {
            for k in -reach(2)..=reach(2) {
                let mut image = b;
                image[0] += f64::from(i) * edges[0] + f64::from(j) * offset;
                image[1] += f64::from(j) * edges[1];
                if S::DIM == 3 {
                    image[2] += f64::from(k) * edges[2];
                }
                let d = a - image;
                let r2 = S::dot(d, d);
                if r2 < best.0 {
                    best = (r2, j);
                }
            }
        }
    }
    best
}

fn point<S: Space>(edges: &[f64], u: &[f64]) -> S::Vector {
    let c: Vec<f64> = edges
        .iter()
        .zip(u)
        .map(|(l, u)| (l * u).min(l.next_down()))
        .collect();
    S::from_components(&c)
}

/// `separation_and_image` and `minimum_image` take the y image first and then the nearest x
/// (and z) image: each component within half an edge. That is the nearest image whenever
/// some image is closer than half the shortest edge (its y separation is then below `L_y / 2`,
/// so it is the y image taken), which covers every pair the cutoff allows; farther pairs
/// may have a nearer image through another y image and a larger y separation. The image
/// they name is the one whose separation they return.
fn minimum_image_is_nearest<S: Space>(
    edges: &[f64],
    (rate, time): (f64, f64),
    ua: &[f64],
    ub: &[f64],
) -> Result<(), TestCaseError> {
    let pbox = sheared_box::<S>(edges, rate, time);
    let (a, b) = (point::<S>(edges, ua), point::<S>(edges, ub));
    let (nearest, _) = brute_force(&pbox, a, b);
    let (d, image) = pbox.separation_and_image(a, b);
    let m = pbox.minimum_image(a - b);
    for axis in 0..S::DIM {
        let half = 0.5 * edges[axis] * (1.0 + 1e-12);
        prop_assert!(
            d[axis].abs() <= half && m[axis].abs() <= half,
            "{d:?} {m:?}"
        );
    }
    let half_shortest = 0.5 * S::min_element(pbox.edges());
    if nearest < half_shortest * half_shortest {
        let tolerance = 1e-12 * S::dot(pbox.edges(), pbox.edges());
        prop_assert!(
            (S::dot(d, d) - nearest).abs() <= tolerance,
            "{d:?}: {nearest}"
        );
        prop_assert!(
            (S::dot(m, m) - nearest).abs() <= tolerance,
            "{m:?}: {nearest}"
        );
    }
    // `d` is `a` less the image `image` of `b`, up to whole x (and z) edges.
    let mut rest = a - b - d;
    rest[0] -= image * pbox.shear_offset();
    rest[1] -= image * edges[1];
    prop_assert!(rest[1].abs() <= 1e-12 * edges[1]);
    for axis in (0..S::DIM).filter(|&axis| axis != 1) {
        let whole = rest[axis] / edges[axis];
        prop_assert!(
            (whole - whole.round()).abs() < 1e-12,
            "axis {axis}: {whole}"
        );
    }
    Ok(())
}

/// `wrap_moving` lands in the box on an image of the input, and changes the x velocity by
/// `-j gamma_dot L_y` for the image `j` boxes up.
fn wrap_lands_on_an_image<S: Space>(
    edges: &[f64],
    (rate, time): (f64, f64),
    outside: &[f64],
) -> Result<(), TestCaseError> {
    let pbox = sheared_box::<S>(edges, rate, time);
    let r = S::from_components(outside);
    let (w, dv) = pbox.wrap_moving(r);
    prop_assert!(pbox.contains(w), "{w:?}");
    let j = ((r[1] - w[1]) / edges[1]).round();
    prop_assert!((r[1] - w[1] - j * edges[1]).abs() < 1e-12 * edges[1]);
    prop_assert_eq!(dv, -j * pbox.velocity_jump());
    let mut rest = r - w;
    rest[0] -= j * pbox.shear_offset();
    for axis in (0..S::DIM).filter(|&axis| axis != 1) {
        let whole = rest[axis] / edges[axis];
        prop_assert!(
            (whole - whole.round()).abs() < 1e-12,
            "axis {axis}: {whole}"
        );
    }
    Ok(())
}

/// The cell list visits exactly the pairs whose nearest image is closer than the cutoff, each
/// once, with that image's separation: for boxes from the smallest allowed edge (`2 rc`, a
/// single cell along y, which must merge the x axis too), cells half a cutoff wide (many
/// particles) and any offset.
fn cell_list_pairs_match<S: Space>(
    edges: &[f64],
    (rate, time): (f64, f64),
    raw: &[Vec<f64>],
) -> Result<(), TestCaseError> {
    let cutoff = 1.0;
    let pbox = sheared_box::<S>(edges, rate, time);
    let positions: Vec<S::Vector> = raw.iter().map(|u| point::<S>(edges, u)).collect();
    let mut cells = CellList::new(&pbox, cutoff).unwrap();
    cells.bin(&pbox, &positions);
    let mut seen = HashSet::new();
    let mut result = Ok(());
    cells.for_each_pair(&pbox, &positions, |i, j, d, r2| {
        let (nearest, _) = brute_force(&pbox, positions[i], positions[j]);
        if (r2 - nearest).abs() > 1e-9 || !seen.insert((i.min(j), i.max(j))) {
            result = Err(TestCaseError::fail(format!(
                "pair ({i}, {j}) at {d:?}, nearest r2 {nearest}, twice: {}",
                seen.contains(&(i.min(j), i.max(j)))
            )));
        }
    });
    result?;
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            let (nearest, _) = brute_force(&pbox, positions[i], positions[j]);
            // Pairs within rounding of the cutoff may go either way.
            if nearest < cutoff * cutoff - 1e-9 {
                prop_assert!(
                    seen.contains(&(i, j)),
                    "missed ({i}, {j}) at r = {}, offset {}, cells {:?}",
                    nearest.sqrt(),
                    pbox.shear_offset(),
                    cells.cells_per_axis()
                );
            }
        }
    }
    Ok(())
}

fn edges(dim: usize) -> impl Strategy<Value = Vec<f64>> {
    // From the smallest edge the cutoff allows to eight cutoffs; exact 2 half of the time
    // along y, where the cells collapse.
    (prop::collection::vec(2.0..8.0f64, dim), any::<bool>()).prop_map(|(mut e, smallest_y)| {
        if smallest_y {
            e[1] = 2.0;
        }
        e
    })
}

fn shear() -> impl Strategy<Value = (f64, f64)> {
    (-2.0..2.0f64, 0.0..50.0f64)
}

fn unit(dim: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.0..1.0f64, dim)
}

macro_rules! dimension_tests {
    ($module:ident, $space:ty, $dim:expr, $particles:expr) => {
        mod $module {
            use super::*;
            proptest! {
                #![proptest_config(config(512, 0x1ee5_ed7a))]
                #[test]
                fn sheared_minimum_image_is_the_nearest_image(
                    e in edges($dim), s in shear(), a in unit($dim), b in unit($dim)
                ) {
                    minimum_image_is_nearest::<$space>(&e, s, &a, &b)?;
                }

                #[test]
                fn sheared_wrap_lands_on_an_image(
                    e in edges($dim), s in shear(),
                    r in prop::collection::vec(-30.0..30.0f64, $dim)
                ) {
                    wrap_lands_on_an_image::<$space>(&e, s, &r)?;
                }
            }

            proptest! {
                #![proptest_config(config(96, 0xce11_5ea4))]
                #[test]
                fn sheared_cell_list_pairs_match_brute_force(
                    e in edges($dim), s in shear(),
                    raw in prop::collection::vec(unit($dim), 0..$particles)
                ) {
                    cell_list_pairs_match::<$space>(&e, s, &raw)?;
                }
            }
        }
    };
}

dimension_tests!(two_dimensions, D2, 2, 200);
dimension_tests!(three_dimensions, D3, 3, 300);

/// An unsheared box and one sheared at rate zero are the same value, and save the same way.
#[test]
fn zero_shear_rate_is_the_periodic_box() {
    let b = PeriodicBox::<D2>::cubic(5.0).unwrap();
    let mut zero = b.with_shear_rate(0.0).unwrap();
    zero.advance_shear(10.0);
    assert_eq!(zero, b);
    assert_eq!(
        serde_json::to_string(&zero).unwrap(),
        r#"{"edges":[5.0,5.0]}"#
    );
}

/// A sheared box saves its rate and offset and loads back to the same bits; a bad offset is
/// refused.
#[test]
fn sheared_box_round_trips_and_checks_its_offset() {
    let b = sheared_box::<D3>(&[4.0, 5.0, 6.0], 0.3, 1.7);
    let json = serde_json::to_string(&b).unwrap();
    let back: PeriodicBox<D3> = serde_json::from_str(&json).unwrap();
    assert_eq!(back, b);
    assert_eq!(back.shear_offset().to_bits(), b.shear_offset().to_bits());
    let bad = r#"{"edges":[4.0,5.0,6.0],"shear":{"rate":0.3,"offset":2.5}}"#;
    assert!(serde_json::from_str::<PeriodicBox<D3>>(bad).is_err());
}

/// The offset is `gamma_dot L_y t` folded into `[-L_x / 2, L_x / 2)`.
#[test]
fn offset_grows_with_the_shear_and_folds() {
    let mut b = sheared_box::<D2>(&[4.0, 10.0], 0.1, 0.0);
    b.advance_shear(1.5);
    assert!((b.shear_offset() - 1.5).abs() < 1e-15);
    b.advance_shear(1.0); // 2.5: folded to -1.5
    assert!((b.shear_offset() + 1.5).abs() < 1e-15);
    let mut backwards = sheared_box::<D2>(&[4.0, 10.0], -0.1, 0.0);
    backwards.advance_shear(2.5); // -2.5: folded to 1.5
    assert!((backwards.shear_offset() - 1.5).abs() < 1e-15);
}
