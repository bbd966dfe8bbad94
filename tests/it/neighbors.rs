//! Neighbor search and the periodic box, against brute force.
//!
//! * `CellList::for_each_pair` must visit exactly the unordered pairs closer than the cutoff,
//!   each once, with `r_ij = r_i - r_j` (minimum image) and `r_ij^2`, for boxes of any aspect
//!   ratio from the smallest allowed edge (exactly twice the cutoff) up to eight cutoffs.
//! * Edges one ulp below twice the cutoff are rejected with `Error::BoxTooSmall` naming the axis.
//! * `PeriodicBox::wrap` lands in `[0, L)`; `separation` agrees with `minimum_image`.
//!
//! Every test is written once, generic over the dimension, and instantiated for `D2` and `D3`
//! by the `dimension_tests!` macro at the bottom. Proptest runs with a fixed seed and without
//! failure-persistence files, so runs are reproducible.

use crate::common;
use common::config;
use dpd::Error;
use dpd::boundary::PeriodicBox;
use dpd::neighbor::CellList;
use dpd::space::{D2, D3, Space};
use proptest::prelude::*;
use std::collections::HashMap;

const EPS: f64 = f64::EPSILON;

/// One box edge, in units of the cutoff: `kind` 0 is exactly `2 rc` (the smallest allowed
/// edge), 1 an exact integer multiple `k rc` (3..=8), otherwise `factor * rc` (2..8).
fn edge_from(cutoff: f64, (kind, k, factor): (u8, u32, f64)) -> f64 {
    match kind {
        0 => 2.0 * cutoff,
        1 => f64::from(k) * cutoff,
        _ => factor * cutoff,
    }
}

/// One coordinate in `[0, L)`: `kind` 0 is exactly 0, 1 is the largest float below `L`,
/// otherwise `u L` (pulled below `L` should rounding reach it).
fn coordinate(edge: f64, (kind, u): (u8, f64)) -> f64 {
    let x = match kind {
        0 => 0.0,
        1 => edge.next_down(),
        _ => u * edge,
    };
    if x >= edge { edge.next_down() } else { x }
}

fn positions_from<S: Space>(edges: S::Vector, raw: &[Vec<(u8, f64)>]) -> Vec<S::Vector> {
    raw.iter()
        .map(|coords| {
            let c: Vec<f64> = (0..S::DIM)
                .map(|axis| coordinate(edges[axis], coords[axis]))
                .collect();
            S::from_components(&c)
        })
        .collect()
}

/// Whether two separation components are the same minimum image: equal, or (only at an exact
/// tie `|x| = L/2`, where `separation` keeps `+L/2` and `minimum_image` rounds half away from
/// zero to `-L/2`) of equal magnitude. The tie window is 4 eps L: `x * (1/L)` rounds at most
/// one ulp of 0.5 away from the exact quotient, i.e. a relative 2^-53 of L/2.
fn same_image(a: f64, b: f64, edge: f64) -> bool {
    a == b || (a.abs() == b.abs() && (a.abs() - 0.5 * edge).abs() <= 4.0 * EPS * edge)
}

/// Checks one `for_each_pair` sweep against the O(N^2) minimum-image brute force.
fn check_against_brute_force<S: Space>(
    periodic_box: &PeriodicBox<S>,
    cutoff: f64,
    cells: &mut CellList<S>,
    positions: &[S::Vector],
) -> Result<usize, TestCaseError> {
    cells.bin(periodic_box, positions);
    prop_assert_eq!(cells.order().len(), positions.len());
    let mut visits = Vec::new();
    cells.for_each_pair(periodic_box, positions, |i, j, d, r2| {
        visits.push((i, j, d, r2))
    });
    let edges = periodic_box.edges();
    let cutoff2 = cutoff * cutoff;
    let mut seen: HashMap<(usize, usize), u32> = HashMap::new();
    for &(i, j, d, r2) in &visits {
        prop_assert!(
            i != j && i < positions.len() && j < positions.len(),
            "pair ({i}, {j})"
        );
        let expected = periodic_box.minimum_image(positions[i] - positions[j]);
        for axis in 0..S::DIM {
            prop_assert!(
                same_image(d[axis], expected[axis], edges[axis]),
                "pair ({}, {}): r_ij = {:?}, minimum image of r_i - r_j = {:?}",
                i,
                j,
                d,
                expected
            );
        }
        // The reported r2 must be that of the reported vector, bit for bit.
        prop_assert_eq!(r2.to_bits(), S::dot(d, d).to_bits());
        prop_assert!(
            r2 < cutoff2,
            "visited pair ({i}, {j}) at r2 = {r2} >= rc^2 = {cutoff2}"
        );
        *seen.entry((i.min(j), i.max(j))).or_default() += 1;
    }
    let mut expected_pairs = 0;
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            let d = periodic_box.minimum_image(positions[i] - positions[j]);
            let r2 = S::dot(d, d);
            let count = seen.get(&(i, j)).copied().unwrap_or(0);
            if r2 < cutoff2 {
                expected_pairs += 1;
                prop_assert_eq!(
                    count,
                    1,
                    "pair ({}, {}) at r = {} (rc = {}): positions {:?} {:?}, edges {:?}",
                    i,
                    j,
                    r2.sqrt(),
                    cutoff,
                    positions[i],
                    positions[j],
                    edges
                );
            }
        }
    }
    // Every visit was checked to be closer than rc, and every close pair was seen once, so
    // equal totals mean no pair was visited more than once either.
    prop_assert_eq!(visits.len(), expected_pairs);
    prop_assert_eq!(seen.len(), expected_pairs);
    Ok(expected_pairs)
}

fn cell_list_matches_brute_force<S: Space>(
    cutoff: f64,
    edge_specs: &[(u8, u32, f64)],
    raw_positions: &[Vec<(u8, f64)>],
) -> Result<(), TestCaseError> {
    let edges: Vec<f64> = edge_specs.iter().map(|&e| edge_from(cutoff, e)).collect();
    let periodic_box = PeriodicBox::<S>::new(S::from_components(&edges)).unwrap();
    let mut cells = CellList::new(&periodic_box, cutoff)
        .map_err(|e| TestCaseError::fail(format!("edges {edges:?}, rc {cutoff}: {e}")))?;
    let n = cells.cells_per_axis();
    for (axis, &count) in n.iter().enumerate() {
        if axis < S::DIM {
            // Axes with fewer than three cells are merged into one.
            prop_assert!(count == 1 || count >= 3, "{:?}", n);
        } else {
            prop_assert_eq!(count, 1);
        }
    }
    let positions = positions_from::<S>(periodic_box.edges(), raw_positions);
    check_against_brute_force(&periodic_box, cutoff, &mut cells, &positions)?;
    // Reusing the buffers for fewer particles must not leave stale entries behind.
    let half = &positions[..positions.len() / 2];
    check_against_brute_force(&periodic_box, cutoff, &mut cells, half)?;
    Ok(())
}

/// The smallest allowed edge is exactly `2 rc`; one ulp less is rejected, naming the first
/// short axis, by both `CellList::new` and `PeriodicBox::check_cutoff`.
fn box_too_small_is_rejected<S: Space>(
    cutoff: f64,
    factors: &[f64],
    short_axis: usize,
) -> Result<(), TestCaseError> {
    let mut edges: Vec<f64> = factors.iter().map(|f| f * cutoff).collect();
    edges[short_axis] = 2.0 * cutoff;
    let exact = PeriodicBox::<S>::new(S::from_components(&edges)).unwrap();
    prop_assert!(CellList::new(&exact, cutoff).is_ok());
    prop_assert!(exact.check_cutoff(cutoff).is_ok());
    let short = (2.0 * cutoff).next_down();
    edges[short_axis] = short;
    let too_small = PeriodicBox::<S>::new(S::from_components(&edges)).unwrap();
    let expected = Error::BoxTooSmall {
        axis: short_axis,
        edge: short,
        cutoff,
    };
    prop_assert_eq!(
        CellList::new(&too_small, cutoff).unwrap_err(),
        expected.clone()
    );
    prop_assert_eq!(too_small.check_cutoff(cutoff).unwrap_err(), expected);
    // Every later axis too short as well: still the first one is named.
    for edge in edges.iter_mut().skip(short_axis + 1) {
        *edge = 0.5 * cutoff;
    }
    let several = PeriodicBox::<S>::new(S::from_components(&edges)).unwrap();
    let first_short = matches!(
        CellList::new(&several, cutoff),
        Err(Error::BoxTooSmall { axis, .. }) if axis == short_axis
    );
    prop_assert!(first_short, "the first short axis {} is named", short_axis);
    Ok(())
}

/// `wrap` of values up to a million box lengths away lands in `[0, L)` on the image of the
/// input: `(x - wrap(x)) / L` is an integer to within the round-off of that subtraction,
/// 4 eps (|x| / L + 2). Inside the box it is the identity; one box length out, one exact fold.
fn wrap_lands_in_box<S: Space>(
    edges: &[f64],
    offsets: &[f64],
    inside: &[f64],
) -> Result<(), TestCaseError> {
    let periodic_box = PeriodicBox::<S>::new(S::from_components(edges)).unwrap();
    let far: Vec<f64> = edges.iter().zip(offsets).map(|(l, f)| l * f).collect();
    let w = periodic_box.wrap(S::from_components(&far));
    prop_assert!(periodic_box.contains(w), "wrap({:?}) = {:?}", far, w);
    for axis in 0..S::DIM {
        let (x, l) = (far[axis], edges[axis]);
        let q = (x - w[axis]) / l;
        let tolerance = 4.0 * EPS * (x.abs() / l + 2.0);
        prop_assert!(
            (q - q.round()).abs() <= tolerance,
            "x = {x}, L = {l}, q = {q}"
        );
    }
    let p: Vec<f64> = edges
        .iter()
        .zip(inside)
        .map(|(l, u)| coordinate(*l, (2, *u)))
        .collect();
    let p = S::from_components(&p);
    prop_assert_eq!(periodic_box.wrap(p), p);
    let mut below = p;
    let mut above = p;
    for axis in 0..S::DIM {
        below[axis] -= edges[axis];
        above[axis] += edges[axis];
    }
    let wb = periodic_box.wrap(below);
    let wa = periodic_box.wrap(above);
    prop_assert!(periodic_box.contains(wb) && periodic_box.contains(wa));
    for axis in 0..S::DIM {
        // One fold is a single add or subtract of L; `above - L` is exact (Sterbenz), and so
        // is `below + L` unless it rounds up onto L itself.
        if below[axis] + edges[axis] < edges[axis] {
            prop_assert_eq!(wb[axis], below[axis] + edges[axis]);
        }
        prop_assert_eq!(wa[axis], above[axis] - edges[axis]);
    }
    Ok(())
}

/// Negative values too small to move off 0 by more than round-off: `wrap` must give 0 or the
/// float nearest `L + x`, both inside `[0, L)`.
fn wrap_tiny_negative_values<S: Space>() {
    for edge in [0.7, 1.0, 2.02, 3.0, 10.0, 64.5] {
        let periodic_box = PeriodicBox::<S>::cubic(edge).unwrap();
        for x in [-1e-17, -1e-100, -1e-300, -f64::MIN_POSITIVE, -0.0] {
            let w = periodic_box.wrap(S::splat(x));
            assert!(periodic_box.contains(w), "L = {edge}: wrap({x:e}) = {w:?}");
            for axis in 0..S::DIM {
                // 0 and the float nearest L + x are both the image of x to within one
                // rounding of L (|x| is below half an ulp of L).
                assert!(
                    w[axis] == 0.0 || (w[axis] - (edge + x)).abs() <= EPS * edge,
                    "L = {edge}: wrap({x:e}) = {w:?}"
                );
            }
        }
    }
}

/// `separation(a, b)` (the pair-loop fast path) is `minimum_image(a - b)` for points inside
/// the box, bit for bit except at an exact half-box tie (see `same_image`).
fn separation_is_minimum_image<S: Space>(
    edges: &[f64],
    a: &[(u8, f64)],
    b: &[(u8, f64)],
) -> Result<(), TestCaseError> {
    let periodic_box = PeriodicBox::<S>::new(S::from_components(edges)).unwrap();
    let a = positions_from::<S>(periodic_box.edges(), &[a.to_vec()])[0];
    let b = positions_from::<S>(periodic_box.edges(), &[b.to_vec()])[0];
    let fast = periodic_box.separation(a, b);
    let reference = periodic_box.minimum_image(a - b);
    for axis in 0..S::DIM {
        let l = edges[axis];
        prop_assert!(
            same_image(fast[axis], reference[axis], l),
            "{:?} vs {:?}",
            fast,
            reference
        );
        // And it is the shortest image: |d| <= L/2 up to the rounding of one subtraction.
        prop_assert!(fast[axis].abs() <= 0.5 * l * (1.0 + 2.0 * EPS));
        let q = ((a[axis] - b[axis]) - fast[axis]) / l;
        prop_assert!(q == q.round(), "not an image: q = {}", q);
    }
    Ok(())
}

/// At an exact tie `|a - b| = L/2` both images are minimal: `separation` keeps `+L/2`,
/// `minimum_image` rounds `0.5` away from zero and gives `-L/2`. Documented here so that a
/// change of either convention is noticed; the magnitudes must agree.
fn separation_at_exact_half_box<S: Space>() {
    let periodic_box = PeriodicBox::<S>::cubic(4.0).unwrap();
    let (a, b) = (S::splat(3.0), S::splat(1.0));
    let fast = periodic_box.separation(a, b);
    let reference = periodic_box.minimum_image(a - b);
    assert_eq!(fast, S::splat(2.0));
    assert_eq!(reference, S::splat(-2.0));
    assert_eq!(S::dot(fast, fast), S::dot(reference, reference));
}

/// Regression inputs where `CellList` once missed a pair: `cells_per_axis = floor(L / rc)` and
/// the binning `floor(x * (n / L))` are rounded, so a cell could be an ulp narrower than the
/// cutoff and two particles closer than `rc` landed in cells two apart, which are not searched.
/// Cells are now sized for the cutoff plus a margin of a few ulps of the edge.
fn cells_narrower_than_cutoff_by_rounding<S: Space>() {
    // (rc, L along x, x1, x2); each pair is closer than rc and two cells apart.
    let cases = [
        // L / 5 < rc after rounding.
        (
            1.9536159367798243,
            9.76807968389912,
            1.9536159367798236,
            3.9072318735596476,
        ),
        // L / n >= rc, but `x * (n / L)` moves the cell boundaries by an ulp.
        (
            0.7773568250763075,
            6.21885460061046,
            3.1094273003052297,
            3.886784125381537,
        ),
        (
            1.7676561620196831,
            14.141249296157465,
            7.070624648078732,
            8.838280810098414,
        ),
    ];
    let mut missed = Vec::new();
    for (rc, l, x1, x2) in cases {
        let mut edges = vec![2.5 * rc; S::DIM];
        edges[0] = l;
        let periodic_box = PeriodicBox::<S>::new(S::from_components(&edges)).unwrap();
        let mut cells = CellList::new(&periodic_box, rc).unwrap();
        let mut p1 = S::splat(0.5);
        let mut p2 = S::splat(0.5);
        p1[0] = x1;
        p2[0] = x2;
        let positions = [p1, p2];
        let d = periodic_box.minimum_image(p1 - p2);
        assert!(
            S::dot(d, d) < rc * rc,
            "the regression input is closer than rc"
        );
        cells.bin(&periodic_box, &positions);
        let mut found = 0;
        cells.for_each_pair(&periodic_box, &positions, |_, _, _, _| found += 1);
        if found != 1 {
            missed.push(format!(
                "rc = {rc:?}, L = {l:?}, cells {:?}, x = {x1:?}, {x2:?}, r = {:?}: {found} visits",
                cells.cells_per_axis(),
                S::dot(d, d).sqrt()
            ));
        }
    }
    assert!(missed.is_empty(), "missed pairs:\n{}", missed.join("\n"));
}

/// `PeriodicBox::wrap` of a value just below an integer multiple of `L`: `x * (1 / L)` rounds
/// up to the integer, `floor` takes it, and `x - L * k` is a tiny negative number that the
/// fallback once did not fold back (it only corrected results `>= L`). Regression test.
fn wrap_just_below_multiples_of_the_edge<S: Space>() {
    for (edge, x) in [
        (2.02, 6.06),
        (2.07, -6.21),
        (66.40998677814817, 199.22996033444448),
    ] {
        let periodic_box = PeriodicBox::<S>::cubic(edge).unwrap();
        let w = periodic_box.wrap(S::splat(x));
        assert!(periodic_box.contains(w), "L = {edge}: wrap({x}) = {w:?}");
    }
}

/// `PeriodicBox::wrap` of the smallest negative subnormal in a box with `L > 2`: `x + L`
/// rounds to `L`, the fallback `x * (1/L)` underflows to `-0.0`, `floor(-0.0) = -0.0`, and the
/// result was once `x` itself, below 0. Regression test.
fn wrap_negative_subnormal<S: Space>() {
    let periodic_box = PeriodicBox::<S>::cubic(3.0).unwrap();
    let x = -f64::from_bits(1); // -4.9e-324
    let w = periodic_box.wrap(S::splat(x));
    assert!(periodic_box.contains(w), "wrap({x:e}) = {w:?}");
}

fn cutoff_strategy() -> impl Strategy<Value = f64> {
    // Log-uniform over 0.05 .. 5.
    (-3.0f64..1.6).prop_map(f64::exp)
}

fn edge_spec() -> impl Strategy<Value = (u8, u32, f64)> {
    (0u8..4, 3u32..=8, 2.0f64..8.0)
}

fn coordinate_spec() -> impl Strategy<Value = (u8, f64)> {
    (0u8..8, 0.0f64..1.0)
}

macro_rules! dimension_tests {
    ($module:ident, $space:ty, $dim:expr, $seed:expr) => {
        mod $module {
            use super::*;

            proptest! {
                #![proptest_config(config(256, $seed))]

                #[test]
                fn cell_list_pairs_match_brute_force(
                    cutoff in cutoff_strategy(),
                    edges in proptest::collection::vec(edge_spec(), $dim),
                    positions in proptest::collection::vec(
                        proptest::collection::vec(coordinate_spec(), $dim),
                        0..300,
                    ),
                ) {
                    cell_list_matches_brute_force::<$space>(cutoff, &edges, &positions)?;
                }

                #[test]
                fn box_below_twice_the_cutoff_is_rejected(
                    cutoff in (-7.0f64..7.0).prop_map(f64::exp),
                    factors in proptest::collection::vec(2.0f64..8.0, $dim),
                    axis in 0usize..$dim,
                ) {
                    box_too_small_is_rejected::<$space>(cutoff, &factors, axis)?;
                }

                #[test]
                fn wrap_lands_in_the_box(
                    edges in proptest::collection::vec(0.1f64..100.0, $dim),
                    offsets in proptest::collection::vec(-1e6f64..1e6, $dim),
                    inside in proptest::collection::vec(0.0f64..1.0, $dim),
                ) {
                    wrap_lands_in_box::<$space>(&edges, &offsets, &inside)?;
                }

                #[test]
                fn separation_equals_minimum_image(
                    edges in proptest::collection::vec(0.1f64..100.0, $dim),
                    a in proptest::collection::vec(coordinate_spec(), $dim),
                    b in proptest::collection::vec(coordinate_spec(), $dim),
                ) {
                    separation_is_minimum_image::<$space>(&edges, &a, &b)?;
                }
            }

            #[test]
            fn wrap_tiny_negative() {
                wrap_tiny_negative_values::<$space>();
            }

            #[test]
            fn separation_tie_at_half_box() {
                separation_at_exact_half_box::<$space>();
            }

            #[test]
            fn cell_list_cells_narrower_than_cutoff() {
                cells_narrower_than_cutoff_by_rounding::<$space>();
            }

            #[test]
            fn wrap_below_multiple_of_edge() {
                wrap_just_below_multiples_of_the_edge::<$space>();
            }

            #[test]
            fn wrap_smallest_negative_subnormal() {
                wrap_negative_subnormal::<$space>();
            }
        }
    };
}

dimension_tests!(d2, D2, 2, 0x2d_0001);
dimension_tests!(d3, D3, 3, 0x3d_0001);
