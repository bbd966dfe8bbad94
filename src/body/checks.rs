//! The checks of bodies that the simulation builder and the suspension builder share: no two
//! colloids overlap, none meets its own periodic image, and the time step follows the
//! tethers' oscillation.

use crate::body::{Bodies, BodySet, BodyShape, Coupling, Tether};
use crate::boundary::PeriodicBox;
use crate::error::{BodiesError, Error, positive};
use crate::space::Space;

/// [`Error::ColloidTooLarge`] unless a colloid of radius `radius`, its diameter plus the
/// interaction cutoff, fits in half the shortest edge of the box, so that it cannot meet its
/// own periodic image.
pub(crate) fn check_colloid_size<S: Space>(
    periodic_box: &PeriodicBox<S>,
    radius: f64,
    cutoff: f64,
) -> Result<(), Error> {
    let (diameter, edge) = (2.0 * radius, S::min_element(periodic_box.edges()));
    if diameter + cutoff > 0.5 * edge {
        return Err(Error::ColloidTooLarge {
            diameter,
            cutoff,
            edge,
            needed: 2.0 * (diameter + cutoff),
        });
    }
    Ok(())
}

/// Checks that no two bodies overlap: that every two centres are at least the sum of their
/// shapes' radii apart ([`BodyShape::radius`], periodic minimum image). Takes time linear in
/// the number of bodies (a cell grid).
///
/// ```
/// use dpd::body::{check_overlaps, BodySet, BodyShape, BodyState};
/// use dpd::boundary::PeriodicBox;
/// use dpd::space::{D2, Space};
/// use dpd::Error;
/// use glam::DVec2;
/// let b = PeriodicBox::<D2>::cubic(10.0)?;
/// let disc = |x: f64, first: u32| BodyState::<D2> {
///     shape: 0,
///     position: DVec2::new(x, 5.0),
///     orientation: D2::identity_rotation(),
///     velocity: DVec2::ZERO,
///     angular_momentum: 0.0,
///     constituents: (first..first + 4).collect(),
/// };
/// let shapes = vec![BodyShape::<D2>::disc(4, 0.5)?];
/// let set = BodySet { shapes, bodies: vec![disc(0.2, 0), disc(9.5, 4)] };
/// // 0.7 apart across the periodic boundary, less than 0.5 + 0.5.
/// let Err(Error::Overlap { first: 0, second: 1, distance, minimum }) = check_overlaps(&b, &set)
/// else { panic!() };
/// assert!((distance - 0.7).abs() < 1e-12 && minimum == 1.0);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::Overlap`] for the overlapping pair with the lowest second index (and, of those,
/// the lowest first); [`Error::Bodies`] for a body whose shape index is out of range.
pub fn check_overlaps<S: Space>(
    periodic_box: &PeriodicBox<S>,
    bodies: &BodySet<S>,
) -> Result<(), Error> {
    let radii: Vec<f64> = bodies
        .bodies
        .iter()
        .enumerate()
        .map(|(k, body)| {
            bodies
                .shapes
                .get(body.shape as usize)
                .map(BodyShape::radius)
                .ok_or_else(|| {
                    Error::Bodies(BodiesError::UnknownShape {
                        body: k,
                        shape: body.shape,
                        shapes: bodies.shapes.len(),
                    })
                })
        })
        .collect::<Result<_, Error>>()?;
    match first_overlap(periodic_box, bodies, &radii) {
        Some((first, second, distance, minimum)) => Err(Error::Overlap {
            first,
            second,
            distance,
            minimum,
        }),
        None => Ok(()),
    }
}

/// The overlapping pair `(first, second, distance, minimum)` of [`check_overlaps`] for bodies
/// of radii `radii`, if any.
pub(super) fn first_overlap<S: Space>(
    periodic_box: &PeriodicBox<S>,
    bodies: &BodySet<S>,
    radii: &[f64],
) -> Option<(usize, usize, f64, f64)> {
    let reach = 2.0 * radii.iter().copied().fold(0.0, f64::max);
    let mut grid = CentreGrid::new(periodic_box, reach, radii.len());
    for (second, body) in bodies.bodies.iter().enumerate() {
        let position = periodic_box.wrap(body.position);
        if let Some((first, distance, minimum)) =
            grid.first_closer(position, |j| radii[j] + radii[second])
        {
            return Some((first, second, distance, minimum));
        }
        grid.insert(position);
    }
    None
}

/// Refuses a time step at which velocity Verlet cannot follow a tether's oscillation:
/// `omega^2 = k / m` for a constituent on a site that moves regardless of it (the paper's
/// coupling), `k (1/m + p/M)` when the body feels the `p` springs' reactions.
pub(crate) fn check_spring_time_step<S: Space, B: Tether>(
    bodies: &Bodies<S>,
    tether: &B,
    masses: &[f64],
    species_of_id: &[u32],
    dt: f64,
) -> Result<(), Error> {
    let stiffness = positive("tether stiffness", tether.max_stiffness())?;
    let worst = (0..bodies.len())
        .map(|k| {
            let ids = bodies.constituents(k);
            let m = masses[species_of_id[ids[0] as usize] as usize];
            let body = match bodies.coupling() {
                Coupling::Paper => 0.0,
                Coupling::Reaction => ids.len() as f64 / bodies.masses()[k],
            };
            stiffness * (1.0 / m + body)
        })
        .fold(0.0, f64::max);
    let omega = worst.sqrt();
    if omega * dt >= 2.0 {
        return Err(Error::TimeStepTooLarge {
            dt,
            what: "the tethers of the bodies' constituents",
            omega,
            omega_dt: omega * dt,
        });
    }
    Ok(())
}

/// Centres sorted into a periodic grid of cells at least `reach` wide, to find those within
/// `reach` of a point among the 3^d cells around it.
pub(super) struct CentreGrid<'a, S: Space> {
    periodic_box: &'a PeriodicBox<S>,
    counts: [usize; 3],
    cells: Vec<Vec<u32>>,
    pub(super) centres: Vec<S::Vector>,
}

impl<'a, S: Space> CentreGrid<'a, S> {
    /// A grid for about `expected` centres: cells at least `reach` wide, and wide enough that
    /// there are no more cells than centres (so that it takes memory and time linear in them
    /// however small `reach` is).
    pub(super) fn new(periodic_box: &'a PeriodicBox<S>, reach: f64, expected: usize) -> Self {
        let edges = periodic_box.edges();
        let spread = (periodic_box.volume() / expected.max(1) as f64).powf(1.0 / S::DIM as f64);
        let width = reach.max(spread);
        let mut counts: [usize; 3] = std::array::from_fn(|a| {
            if a < S::DIM {
                ((edges[a] / width).floor() as usize).max(1)
            } else {
                1
            }
        });
        // In a very elongated box the per-axis rounding can still make far more cells than
        // centres (found by tests/it/errors/fuzz.rs: a damaged checkpoint's box asked for 10^15 cells);
        // fewer, wider cells stay correct.
        while counts.iter().fold(1usize, |a, &c| a.saturating_mul(c)) > expected.max(1) {
            let widest = (0..3).max_by_key(|&a| counts[a]).unwrap_or(0);
            counts[widest] = (counts[widest] / 2).max(1);
        }
        Self {
            periodic_box,
            counts,
            cells: vec![Vec::new(); counts.iter().product()],
            centres: Vec::with_capacity(expected),
        }
    }

    /// The cell coordinates of a point in the box.
    fn coordinates(&self, r: S::Vector) -> [usize; 3] {
        let edges = self.periodic_box.edges();
        std::array::from_fn(|a| {
            if a < S::DIM {
                ((r[a] / edges[a] * self.counts[a] as f64) as usize).min(self.counts[a] - 1)
            } else {
                0
            }
        })
    }

    fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.counts[0] * (c[1] + self.counts[1] * c[2])
    }

    /// Adds the centre `r` (inside the box) as number `centres.len()`.
    pub(super) fn insert(&mut self, r: S::Vector) {
        let cell = self.index(self.coordinates(r));
        self.cells[cell].push(self.centres.len() as u32);
        self.centres.push(r);
    }

    /// The lowest-numbered centre `j` closer to `r` than `minimum(j)` (at most `reach`), with
    /// its distance and minimum.
    pub(super) fn first_closer(
        &self,
        r: S::Vector,
        minimum: impl Fn(usize) -> f64,
    ) -> Option<(usize, f64, f64)> {
        let c = self.coordinates(r);
        // The cells along each axis within one cell of `c`, each once.
        let around: [Vec<usize>; 3] = std::array::from_fn(|a| {
            let n = self.counts[a];
            if n < 3 {
                (0..n).collect()
            } else {
                vec![(c[a] + n - 1) % n, c[a], (c[a] + 1) % n]
            }
        });
        let mut found: Option<(usize, f64, f64)> = None;
        for &z in &around[2] {
            for &y in &around[1] {
                for &x in &around[0] {
                    for &j in &self.cells[self.index([x, y, z])] {
                        let j = j as usize;
                        if found.is_some_and(|(k, ..)| k < j) {
                            continue;
                        }
                        let d = self.periodic_box.minimum_image(r - self.centres[j]);
                        let distance = S::dot(d, d).sqrt();
                        let m = minimum(j);
                        if distance < m {
                            found = Some((j, distance, m));
                        }
                    }
                }
            }
        }
        found
    }
}
