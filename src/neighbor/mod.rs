//! Neighbor search: cell lists and Verlet lists in a periodic box.
//!
//! [`CellList`] bins particles into cells at least one cutoff wide (or at least half a cutoff
//! wide, searched two cells out, when such cells hold a particle or more on average), sorted by
//! cell with a stable counting sort (O(N)), and visits each pair closer than the cutoff once,
//! coincident particles (`r = 0`) included. The simulation's Verlet list (crate-private) keeps,
//! for every particle, the later particles within the list cutoff `cutoff + skin` (at most half
//! the shortest box edge); it is rebuilt as soon as some particle has moved more than
//! `skin / 2` since the last build, so most steps do no neighbor search at all. Without a skin
//! there is no list: the pair loop takes its candidates straight from the cells, rebuilt every
//! step. The simulation sorts its particles by cell whenever it rebuilds, so a particle's
//! neighbors lie close to it in memory.
//!
//! An axis too short for the search stencil (fewer than three cells a cutoff wide) is treated
//! as a single cell (every pair along it is a candidate), which keeps the search exact down to
//! the smallest box the minimum-image convention allows, an edge of twice the cutoff.
//!
//! In a sheared box (Lees-Edwards, [`PeriodicBox::with_shear_rate`]) the cells above the top
//! row are the bottom row's images, slid along x by the offset: a row of the stencil that
//! wraps through the top or bottom is shifted by the offset at binning and widened by the
//! cell that fractional shift can reach. A gradient (y) axis of a single cell would put
//! partners across the sheared boundary at any x, so the flow (x) axis is then a single cell
//! too. The Verlet list measures displacements in the sheared frame, which the imposed flow
//! does not move, and counts the strain since its build against its skin.
//!
//! ```
//! use dpd::boundary::PeriodicBox;
//! use dpd::neighbor::CellList;
//! use dpd::space::D2;
//! use glam::DVec2;
//! let b = PeriodicBox::<D2>::cubic(10.0)?;
//! let positions = [DVec2::new(0.2, 5.0), DVec2::new(9.9, 5.0), DVec2::new(5.0, 5.0)];
//! let mut cells = CellList::new(&b, 1.0)?;
//! cells.bin(&b, &positions);
//! let mut pairs = Vec::new();
//! cells.for_each_pair(&b, &positions, |i, j, _separation, _r2| pairs.push((i.min(j), i.max(j))));
//! assert_eq!(pairs, vec![(0, 1)]); // across the periodic boundary, 0.3 apart
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::boundary::PeriodicBox;
use crate::error::{Error, positive};
use crate::parallel::Threads;
use crate::space::Space;

mod colouring;
mod verlet;
pub(crate) use colouring::CellColouring;
pub(crate) use verlet::{Segment, VerletList, gather_within};

#[cfg(test)]
mod tests;

/// Particles binned into cells at least one cutoff wide, or at least half a cutoff wide when
/// [`bin`](Self::bin) finds them full enough (a particle or more per cell on average).
#[derive(Debug, Clone)]
pub struct CellList<S: Space> {
    cutoff: f64,
    edges: S::Vector,
    /// Cells per cutoff: 1 or 2.
    subdivision: usize,
    cells_per_axis: [usize; 3],
    inverse_cell_edge: S::Vector,
    /// Particle indices sorted by cell.
    order: Vec<u32>,
    /// The inverse of the order the last binning found: particle `i` goes to sorted slot
    /// `destination[i]` (left as it is by `mark_sorted`, which only the rebuild calls, after
    /// using it).
    destination: Vec<u32>,
    /// `order[cell_start[c]..cell_start[c + 1]]` are the particles in cell `c`.
    cell_start: Vec<u32>,
    cell_of: Vec<u32>,
    /// Scratch for the counting sort: the next free slot of each cell.
    next_slot: Vec<u32>,
    /// The rows of cells whose pairs with a cell are visited from it (half of the
    /// neighboring cells, so each pair of cells is visited once), as `[dy, dz, x_from, x_to]`
    /// offsets: cells of one row are consecutive in memory, so a row is one range of slots.
    forward_rows: Vec<[isize; 4]>,
    /// Whether the box is sheared: rows wrapping in y are then shifted along x.
    sheared: bool,
    /// The shear offset at the last binning, in cells along x.
    offset_cells: f64,
}

/// The slot ranges of the particles in the cells after a cell: one per row of cells, two
/// where a row wraps around the box.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Forward {
    ranges: [(u32, u32); 32],
    count: usize,
}

impl Forward {
    fn push(&mut self, range: (u32, u32)) {
        self.ranges[self.count] = range;
        self.count += 1;
    }

    /// The slot ranges.
    #[inline(always)]
    pub(crate) fn iter(&self) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        self.ranges[..self.count]
            .iter()
            .map(|&(a, b)| a as usize..b as usize)
    }

    /// The number of particles in them.
    pub(crate) fn particles(&self) -> usize {
        self.iter().map(|r| r.len()).sum()
    }
}

impl<S: Space> CellList<S> {
    /// A cell list for pairs closer than `cutoff` in `periodic_box`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a bad cutoff; [`Error::BoxTooSmall`] if an edge is shorter
    /// than twice the cutoff.
    pub fn new(periodic_box: &PeriodicBox<S>, cutoff: f64) -> Result<Self, Error> {
        positive("neighbor cutoff", cutoff)?;
        periodic_box.check_cutoff(cutoff)?;
        let mut cells = Self {
            cutoff,
            edges: periodic_box.edges(),
            subdivision: 0,
            cells_per_axis: [1; 3],
            inverse_cell_edge: S::zero(),
            order: Vec::new(),
            destination: Vec::new(),
            cell_start: Vec::new(),
            cell_of: Vec::new(),
            next_slot: Vec::new(),
            forward_rows: Vec::new(),
            sheared: periodic_box.is_sheared(),
            offset_cells: 0.0,
        };
        cells.set_subdivision(1);
        Ok(cells)
    }

    /// Cells at least `cutoff / k` wide, searched `k` cells out (an axis too short for `2k + 1` cells
    /// becomes a single cell).
    fn set_subdivision(&mut self, k: usize) {
        self.subdivision = k;
        for axis in 0..S::DIM {
            let edge = self.edges[axis];
            let n = cells_along(edge, self.cutoff / k as f64, S::DIM);
            self.cells_per_axis[axis] = if n > 2 * k { n } else { 1 };
        }
        if self.sheared && self.cells_per_axis[1] == 1 {
            self.cells_per_axis[0] = 1;
        }
        for axis in 0..S::DIM {
            self.inverse_cell_edge[axis] = self.cells_per_axis[axis] as f64 / self.edges[axis];
        }
        let cell_count: usize = self.cells_per_axis.iter().product();
        self.cell_start = vec![0; cell_count + 1];
        self.next_slot = vec![0; cell_count + 1];
        self.forward_rows = forward_rows(self.cells_per_axis, S::DIM, k as isize);
    }

    /// Picks the cell size for `particles` particles. Cells half a cutoff wide, searched two
    /// cells out, cover the sphere of interaction more tightly than cells a cutoff wide searched
    /// one out (a 5^3 / 8 block of cutoff volumes in 3D instead of 27; 40% fewer candidates),
    /// but each cell costs a little bookkeeping, which only pays while cells hold a particle or
    /// more on average. They also need five cells along each axis.
    fn choose_subdivision(&mut self, particles: usize) {
        let half_cells = |axis: usize| cells_along(self.edges[axis], self.cutoff / 2.0, S::DIM);
        let count: usize = (0..S::DIM).map(half_cells).product();
        let occupancy = particles as f64 / count as f64;
        let fits = (0..S::DIM).all(|axis| half_cells(axis) >= 5);
        let k = if fits && occupancy >= 1.0 { 2 } else { 1 };
        if k != self.subdivision {
            self.set_subdivision(k);
        }
    }

    /// The cutoff the cells were sized for.
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }

    /// The number of cells along each axis (unused axes are 1).
    pub fn cells_per_axis(&self) -> [usize; 3] {
        self.cells_per_axis
    }

    /// Bins `positions` (which must lie in `periodic_box`, the box the list was made for, at
    /// its current shear offset). Reuses its buffers: no allocation once they have grown to
    /// the particle count.
    pub fn bin(&mut self, periodic_box: &PeriodicBox<S>, positions: &[S::Vector]) {
        self.bin_on(periodic_box, positions, &Threads::serial());
    }

    /// [`bin`](Self::bin), finding the cells on `threads` (the counting sort itself is a
    /// serial pass).
    pub(crate) fn bin_on(
        &mut self,
        periodic_box: &PeriodicBox<S>,
        positions: &[S::Vector],
        threads: &Threads,
    ) {
        if self.sheared != periodic_box.is_sheared() {
            self.sheared = periodic_box.is_sheared();
            self.set_subdivision(self.subdivision);
        }
        self.choose_subdivision(positions.len());
        self.offset_cells = periodic_box.shear_offset() * self.inverse_cell_edge[0];
        let cell_count = self.cell_start.len() - 1;
        let (n, inverse) = (self.cells_per_axis, self.inverse_cell_edge);
        self.cell_of.resize(positions.len(), 0);
        threads.chunks_for_each(&mut self.cell_of, |first, cells| {
            for (cell, &p) in cells.iter_mut().zip(&positions[first..]) {
                *cell = cell_index::<S>(p, n, inverse);
            }
        });
        self.cell_start.fill(0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..cell_count {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.order.resize(positions.len(), 0);
        self.destination.resize(positions.len(), 0);
        // Stable counting sort, so that sorted input keeps its order.
        self.next_slot.copy_from_slice(&self.cell_start);
        for ((i, &c), destination) in self.cell_of.iter().enumerate().zip(&mut self.destination) {
            let slot = &mut self.next_slot[c as usize];
            self.order[*slot as usize] = i as u32;
            *destination = *slot;
            *slot += 1;
        }
    }

    /// Orders each cell's particles by their ids (`ids` in the order of the binned positions),
    /// so that the order within a cell follows from the positions and ids alone, not from the
    /// order the particles came in.
    pub(crate) fn order_cells_by_id(&mut self, ids: &[u32]) {
        for cell in 0..self.cell_count() {
            let range = self.cell_range(cell as u32);
            self.order[range].sort_unstable_by_key(|&i| ids[i as usize]);
        }
        for (slot, &i) in self.order.iter().enumerate() {
            self.destination[i as usize] = slot as u32;
        }
    }

    /// Records that the caller has reordered its particles by [`order`](Self::order): slots
    /// are then sorted by cell, and the order becomes the identity. Each thread marks the slots
    /// it owns in the other passes, so that it finds them in its own cache.
    pub(crate) fn mark_sorted(&mut self, threads: &Threads) {
        let cell_start = &self.cell_start;
        threads.chunks_for_each(&mut self.cell_of, |first, cells| {
            // The last cell starting at or before `first` holds it (empty cells start where
            // the next one does).
            let mut cell = cell_start.partition_point(|&s| s as usize <= first) - 1;
            for (slot, cell_of) in (first..).zip(cells) {
                while cell_start[cell + 1] as usize <= slot {
                    cell += 1;
                }
                *cell_of = cell as u32;
            }
        });
        threads.chunks_for_each(&mut self.order, |first, order| {
            for (slot, order) in (first..).zip(order) {
                *order = slot as u32;
            }
        });
    }

    /// The particle indices sorted by cell (the permutation the last [`bin`](Self::bin) found).
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// The inverse of the order the last [`bin`](Self::bin) found: the sorted slot of each
    /// particle.
    pub(crate) fn destination(&self) -> &[u32] {
        &self.destination
    }

    /// Calls `visit(i, j, r_ij, r_ij^2)` once for every pair closer than the cutoff, with
    /// `r_ij = r_i - r_j` the minimum-image separation (zero for coincident particles, which
    /// are visited too), in `periodic_box` as it was binned. Pairs come grouped by `i`, with
    /// `i` in cell order.
    pub fn for_each_pair(
        &self,
        periodic_box: &PeriodicBox<S>,
        positions: &[S::Vector],
        mut visit: impl FnMut(usize, usize, S::Vector, f64),
    ) {
        let cutoff2 = self.cutoff * self.cutoff;
        for cell in 0..self.cell_count() {
            let own = self.cell_range(cell as u32);
            let forward = self.forward(cell);
            for a in own.clone() {
                let i = self.order[a] as usize;
                let pi = positions[i];
                let mut candidate = |b: usize| {
                    let j = self.order[b] as usize;
                    let d = periodic_box.separation(pi, positions[j]);
                    let r2 = S::dot(d, d);
                    if r2 < cutoff2 {
                        visit(i, j, d, r2);
                    }
                };
                (a + 1..own.end).for_each(&mut candidate);
                for range in forward.iter() {
                    range.for_each(&mut candidate);
                }
            }
        }
    }

    /// The number of cells.
    pub fn cell_count(&self) -> usize {
        self.cell_start.len() - 1
    }

    /// The slot ranges of the cells after `cell`, whose pairs with it are visited from it.
    #[inline(always)]
    pub(crate) fn forward(&self, cell: usize) -> Forward {
        let mut forward = Forward {
            ranges: [(0, 0); 32],
            count: 0,
        };
        self.for_each_forward_run(cell, |first, last| {
            forward.push((self.cell_start[first], self.cell_start[last + 1]));
        });
        forward
    }

    /// Calls `run(first, last)` for each run of consecutive cells `first..=last` after `cell`
    /// (a row of the stencil, or two where a row wraps around the box).
    #[inline(always)]
    pub(crate) fn for_each_forward_run(&self, cell: usize, mut run: impl FnMut(usize, usize)) {
        let n = self.cells_per_axis;
        let [cx, cy, cz] = unflatten(cell, n).map(|c| c as isize);
        let nx = n[0] as isize;
        for &[dy, dz, from, to] in &self.forward_rows {
            let (y, z) = (cy + dy, cz + dz);
            let row = flatten(
                [
                    0,
                    y.rem_euclid(n[1] as isize) as usize,
                    z.rem_euclid(n[2] as isize) as usize,
                ],
                n,
            );
            let mut run = |a: isize, b: isize| run(row + a as usize, row + b as usize);
            let (mut x0, mut x1) = (cx + from, cx + to);
            let image = (y >= n[1] as isize) as isize - (y < 0) as isize;
            if self.sheared && image != 0 {
                // The partners' images are `image * offset` ahead along x: their own cells lie
                // that far behind, a fraction of a cell more in one direction. The margin
                // covers the rounding of the shift.
                let shift = image as f64 * self.offset_cells;
                x0 = (x0 as f64 - shift - 1e-9).floor() as isize;
                x1 = (x1 as f64 + 1.0 - shift + 1e-9).floor() as isize;
                if x1 - x0 + 1 >= nx {
                    run(0, nx - 1);
                    continue;
                }
                let start = x0.rem_euclid(nx);
                (x0, x1) = (start, start + x1 - x0);
            }
            if x0 < 0 {
                run(x0 + nx, nx - 1);
                run(0, x1);
            } else if x1 >= nx {
                run(x0, nx - 1);
                run(0, x1 - nx);
            } else {
                run(x0, x1);
            }
        }
    }

    /// The slots in [`order`](Self::order) of the particles in `cell`.
    #[inline(always)]
    fn cell_range(&self, cell: u32) -> std::ops::Range<usize> {
        self.cell_start[cell as usize] as usize..self.cell_start[cell as usize + 1] as usize
    }
}

/// The cell holding `position`; a coordinate rounding up to the upper edge is clamped into the
/// last cell.
#[inline(always)]
fn cell_index<S: Space>(position: S::Vector, n: [usize; 3], inverse_cell_edge: S::Vector) -> u32 {
    let mut coords = [0usize; 3];
    for (axis, coord) in coords.iter_mut().enumerate().take(S::DIM) {
        *coord = ((position[axis] * inverse_cell_edge[axis]) as usize).min(n[axis] - 1);
    }
    flatten(coords, n) as u32
}

fn flatten(coords: [usize; 3], n: [usize; 3]) -> usize {
    (coords[2] * n[1] + coords[1]) * n[0] + coords[0]
}

fn unflatten(cell: usize, n: [usize; 3]) -> [usize; 3] {
    [cell % n[0], (cell / n[0]) % n[1], cell / (n[0] * n[1])]
}

/// How many cells at least `width` wide fit along `edge`, at most ~4 million cells in all so
/// that a huge or dilute box cannot exhaust memory (bigger cells only cost more candidates). A
/// pair closer than the cutoff must fall in cells close enough to be searched after the
/// rounding of the binning (a few ulps of the edge), so cells get a margin of 8 ulps of the
/// edge, and their number shrinks until they really are that wide.
fn cells_along(edge: f64, width: f64, dim: usize) -> usize {
    let max_per_axis = if dim == 2 { 2048 } else { 160 };
    let width = width + 8.0 * f64::EPSILON * edge;
    let mut n = ((edge / width).floor() as usize).min(max_per_axis);
    while n > 1 && edge / (n as f64) < width {
        n -= 1;
    }
    n
}

/// The rows of cells that come "after" a cell, as `[dy, dz, x_from, x_to]`: those whose last
/// non-zero offset is positive, within `k` cells along each axis (`k` cells span a cutoff).
/// Together with the cell itself and their mirror images they cover the `(2k + 1)^d` block
/// once. Axes with a single cell take only the offset 0. No row lies wholly beyond the cutoff
/// for `k <= 2`, so none is pruned.
fn forward_rows(cells_per_axis: [usize; 3], dim: usize, k: isize) -> Vec<[isize; 4]> {
    let reach = |axis: usize| {
        if axis < dim && cells_per_axis[axis] > 1 {
            k
        } else {
            0
        }
    };
    let (kx, ky, kz) = (reach(0), reach(1), reach(2));
    let mut rows = Vec::new();
    if kx > 0 {
        rows.push([0, 0, 1, kx]);
    }
    for dz in 0..=kz {
        for dy in -ky..=ky {
            if dz > 0 || dy > 0 {
                rows.push([dy, dz, -kx, kx]);
            }
        }
    }
    rows
}
