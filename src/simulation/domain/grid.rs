//! The grid of ranks over the box: which sub-box each rank owns, which ranks exchange ghosts,
//! and which particles each sends; and the choice of a grid for a rank count.

use super::Halo;
use crate::space::Space;

/// The ranks' grid over the box: `shape[a]` sub-boxes along axis `a` (1 along an axis that is
/// not cut, and along the axes a space does not have), the ranks numbered with the first axis
/// fastest, this rank's sub-box at `at`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Grid {
    pub(super) rank: usize,
    pub(super) shape: [usize; 3],
    pub(super) at: [usize; 3],
    edges: [f64; 3],
    /// Whether the grid cuts the flow axis (the first) of a sheared box: the images across the
    /// sheared boundary (normal to the second axis) then lie in sub-boxes that the offset
    /// chooses, and change every step.
    sheared_cut: bool,
}

impl Grid {
    pub(super) fn new(rank: usize, shape: [usize; 3], edges: [f64; 3], sheared: bool) -> Self {
        let at = [
            rank % shape[0],
            rank / shape[0] % shape[1],
            rank / (shape[0] * shape[1]),
        ];
        Self {
            rank,
            shape,
            at,
            edges,
            sheared_cut: sheared && shape[0] > 1,
        }
    }

    /// The number of ranks (sub-boxes).
    pub(super) fn ranks(&self) -> usize {
        self.shape.iter().product()
    }

    /// The rank of the sub-box at `at`.
    pub(super) fn rank_at(&self, at: [usize; 3]) -> usize {
        at[0] + self.shape[0] * (at[1] + self.shape[1] * at[2])
    }

    /// The index along `axis` of the sub-box that holds the coordinate `x` (`0 <= x < edge`).
    pub(super) fn index(&self, axis: usize, x: f64) -> usize {
        let cuts = self.shape[axis];
        ((x / self.edges[axis] * cuts as f64) as usize).min(cuts - 1)
    }

    /// The rank whose sub-box holds `r`.
    pub(super) fn owner<S: Space>(&self, r: S::Vector) -> usize {
        let mut at = [0; 3];
        for (axis, a) in at.iter_mut().enumerate().take(S::DIM) {
            *a = self.index(axis, r[axis]);
        }
        self.rank_at(at)
    }

    /// How far the coordinate `x` along `axis` is from the sub-boxes at `index` along it,
    /// through the periodic boundary.
    fn distance(&self, axis: usize, x: f64, index: usize) -> f64 {
        let (low, high) = self.bounds(axis, index);
        if (low..high).contains(&x) {
            return 0.0;
        }
        let edge = self.edges[axis];
        (low - x).rem_euclid(edge).min((x - high).rem_euclid(edge))
    }

    /// The volume of a sub-box grown by `halo` on both sides of each cut axis, in sub-box
    /// volumes: how many particles a rank holds, owned and ghosts, per owned one.
    pub(super) fn grown_volume<S: Space>(&self, halo: f64) -> f64 {
        (0..S::DIM)
            .filter(|&axis| self.shape[axis] > 1)
            .map(|axis| 1.0 + 2.0 * halo * self.shape[axis] as f64 / self.edges[axis])
            .product()
    }

    /// Where the sub-boxes at `index` along `axis` begin and end along it.
    pub(super) fn bounds(&self, axis: usize, index: usize) -> (f64, f64) {
        let thickness = self.edges[axis] / self.shape[axis] as f64;
        (index as f64 * thickness, (index + 1) as f64 * thickness)
    }

    /// Whether the grid cuts the flow axis of a sheared box.
    pub(super) fn cuts_sheared_flow(&self) -> bool {
        self.sheared_cut
    }

    /// Whether the rows (indices along the gradient axis, the second) `a` and `b` face each
    /// other across the sheared boundary.
    fn rows_across(&self, a: usize, b: usize) -> bool {
        let last = self.shape[1] - 1;
        (a == 0 && b == last) || (a == last && b == 0)
    }

    /// Whether a particle at `y` on the gradient axis, in row `row`, is within `halo` of the
    /// sheared boundary on its row's side.
    fn near_sheared(&self, y: f64, row: usize, halo: f64) -> bool {
        (row == 0 && y < halo) || (row == self.shape[1] - 1 && self.edges[1] - y < halo)
    }

    /// Whether every rank of a cut flow axis receives the particle at `r` straight from its
    /// owner's row across the sheared boundary ([`Self::sends`]), so that no stage after that
    /// boundary's passes it on.
    pub(super) fn across_sheared<S: Space>(&self, r: S::Vector, halo: f64) -> bool {
        let row = self.index(1, r[1]);
        self.sheared_cut && self.rows_across(row, self.at[1]) && self.near_sheared(r[1], row, halo)
    }

    /// Whether this rank sends a particle at `r` (owned, or a ghost of an earlier stage) to
    /// the neighbor of `h`. Within `halo` of the neighbor's sub-boxes along the halo's axis,
    /// through the periodic boundary; but where the grid cuts a sheared box's flow axis, along
    /// the gradient axis a neighbor in this column gets what is within `halo` of its face, and
    /// every rank of the row across the sheared boundary the particles within `halo` of it,
    /// whatever their place along the flow: the offset that decides which of them are close
    /// changes every step, and the ghosts stay fixed between rebuilds.
    pub(super) fn sends<S: Space>(&self, h: &Halo, r: S::Vector, halo: f64) -> bool {
        let axis = h.axis;
        if !(self.sheared_cut && axis == 1) {
            return self.distance(axis, r[axis], h.at[axis]) < halo;
        }
        let across =
            self.rows_across(self.at[1], h.at[1]) && self.near_sheared(r[1], self.at[1], halo);
        let column = h.at[0] == self.at[0] && h.at[1].abs_diff(self.at[1]) == 1;
        let (low, high) = self.bounds(1, h.at[1]);
        across || (column && (low - r[1]).max(r[1] - high) < halo)
    }

    /// The exchanges of this rank, stage by stage: the cut axes from the last to the first,
    /// along each the one or two neighbors in increasing rank order (across a sheared boundary
    /// whose flow axis is cut, every rank of the row across). Every rank then takes the
    /// exchanges (the pairs of ranks) in one global order, so that none waits for a rank that
    /// waits for another; a ghost received in one stage is passed on in the next ones, which
    /// brings the sub-boxes across an edge or a corner their ghosts.
    pub(super) fn halos(&self, dim: usize) -> Vec<Halo> {
        let mut halos = Vec::new();
        for axis in (0..dim).rev() {
            let cuts = self.shape[axis];
            let mut next_to: Vec<[usize; 3]> = [self.at[axis] + cuts - 1, self.at[axis] + 1]
                .into_iter()
                .map(|index| {
                    let mut at = self.at;
                    at[axis] = index % cuts;
                    at
                })
                .collect();
            if self.sheared_cut && axis == 1 {
                for row in 0..cuts {
                    if self.rows_across(self.at[1], row) {
                        next_to.extend((0..self.shape[0]).map(|column| {
                            let mut at = self.at;
                            (at[0], at[1]) = (column, row);
                            at
                        }));
                    }
                }
            }
            let mut next_to: Vec<(usize, [usize; 3])> = next_to
                .into_iter()
                .map(|at| (self.rank_at(at), at))
                .filter(|&(rank, _)| rank != self.rank)
                .collect();
            next_to.sort_unstable();
            next_to.dedup();
            halos.extend(next_to.into_iter().map(|(rank, at)| Halo {
                rank,
                axis,
                at,
                ..Halo::default()
            }));
        }
        halos
    }
}

/// The grid of `ranks` sub-boxes of a box with these edges that holds the fewest ghosts: the
/// volume of the sub-box grown by `halo` on both sides of each cut axis, less its own. Every
/// sub-box must be at least `halo` thick, and a sheared box keeps its flow axis (the first)
/// whole where a grid allows it (cut, the rows at the sheared boundary hold the whole width of
/// the row across as ghosts). Ties go to fewer cut axes, then to the later axes (two ranks cut
/// the last axis).
pub(super) fn choose_grid(
    ranks: usize,
    edges: &[f64],
    halo: f64,
    sheared: bool,
) -> Option<[usize; 3]> {
    let whole = sheared
        .then(|| fewest_ghosts(ranks, edges, halo, true))
        .flatten();
    whole.or_else(|| fewest_ghosts(ranks, edges, halo, false))
}

/// The first axis that `shape` cuts into sub-boxes thinner than `halo`, and their thickness.
pub(super) fn too_thin(shape: &[usize], edges: &[f64], halo: f64) -> Option<(usize, f64)> {
    (0..shape.len())
        .map(|axis| (axis, edges[axis] / shape[axis] as f64))
        .find(|&(axis, thickness)| shape[axis] > 1 && thickness < halo)
}

/// [`choose_grid`] among the grids that keep the first axis whole, or among all.
fn fewest_ghosts(ranks: usize, edges: &[f64], halo: f64, sheared: bool) -> Option<[usize; 3]> {
    let dim = edges.len();
    let divisors = |n: usize| (1..=n).filter(move |d| n.is_multiple_of(*d));
    let mut best: Option<(f64, usize, [usize; 3])> = None;
    for x in divisors(ranks) {
        for y in divisors(ranks / x) {
            let shape = [x, y, ranks / (x * y)];
            if (dim == 2 && shape[2] > 1) || (sheared && x > 1) {
                continue;
            }
            if too_thin(&shape[..dim], edges, halo).is_some() {
                continue;
            }
            let sub = |a: usize| edges[a] / shape[a] as f64;
            let grown: f64 = (0..dim)
                .map(|a| sub(a) + if shape[a] > 1 { 2.0 * halo } else { 0.0 })
                .product();
            let ghosts = grown - (0..dim).map(sub).product::<f64>();
            let cut = shape.iter().filter(|&&c| c > 1).count();
            let better = match best {
                None => true,
                Some((g, c, b)) => {
                    let tie = (ghosts - g).abs() <= 1e-9 * g.max(1.0);
                    // Later axes first: compare the shapes from the last axis.
                    let later = shape.iter().rev().cmp(b.iter().rev()).is_gt();
                    (!tie && ghosts < g) || (tie && (cut < c || (cut == c && later)))
                }
            };
            if better {
                best = Some((ghosts, cut, shape));
            }
        }
    }
    best.map(|(_, _, shape)| shape)
}
