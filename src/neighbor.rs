//! Neighbour search: cell lists and Verlet lists in a periodic box.
//!
//! [`CellList`] bins particles into cells at least one cutoff wide, sorted by cell with a stable
//! counting sort (O(N)), and visits each pair closer than the cutoff once. The simulation's
//! Verlet list (crate-private) keeps, for every particle, the later particles within
//! `cutoff + skin`; it stays valid until some particle has moved more than `skin / 2`, so most
//! steps do no neighbour search at all. Without a skin there is no list: the pair loop takes
//! its candidates straight from the cells, rebuilt every step. The simulation sorts its
//! particles by cell whenever it rebuilds, so a particle's neighbours lie close to it in
//! memory.
//!
//! An axis with fewer than three cells is treated as a single cell (every pair along it is a
//! candidate), which keeps the search exact down to the smallest box the minimum-image
//! convention allows, an edge of twice the cutoff.
//!
//! ```
//! use dpd::boundary::PeriodicBox;
//! use dpd::neighbor::CellList;
//! use dpd::space::D2;
//! use glam::DVec2;
//! let b = PeriodicBox::<D2>::cubic(10.0)?;
//! let positions = [DVec2::new(0.2, 5.0), DVec2::new(9.9, 5.0), DVec2::new(5.0, 5.0)];
//! let mut cells = CellList::new(&b, 1.0)?;
//! cells.bin(&positions);
//! let mut pairs = Vec::new();
//! cells.for_each_pair(&b, &positions, |i, j, _separation, _r2| pairs.push((i.min(j), i.max(j))));
//! assert_eq!(pairs, vec![(0, 1)]); // across the periodic boundary, 0.3 apart
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::boundary::PeriodicBox;
use crate::error::{Error, positive};
use crate::parallel::{Balance, Threads};
use crate::particles::Particles;
use crate::space::Space;

/// Particles binned into cells of edge at least the cutoff.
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
    /// neighbouring cells, so each pair of cells is visited once), as `[dy, dz, x_from, x_to]`
    /// offsets: cells of one row are consecutive in memory, so a row is one range of slots.
    forward_rows: Vec<[isize; 4]>,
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
        positive("neighbour cutoff", cutoff)?;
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
        };
        cells.set_subdivision(1);
        Ok(cells)
    }

    /// Cells `cutoff / k` wide, searched `k` cells out (an axis too short for `2k + 1` cells
    /// becomes a single cell).
    fn set_subdivision(&mut self, k: usize) {
        self.subdivision = k;
        for axis in 0..S::DIM {
            let edge = self.edges[axis];
            let n = cells_along(edge, self.cutoff / k as f64, S::DIM);
            self.cells_per_axis[axis] = if n > 2 * k { n } else { 1 };
            self.inverse_cell_edge[axis] = self.cells_per_axis[axis] as f64 / edge;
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

    /// Bins `positions` (which must lie in the box). Reuses its buffers: no allocation once
    /// they have grown to the particle count.
    pub fn bin(&mut self, positions: &[S::Vector]) {
        self.bin_on(positions, &Threads::serial());
    }

    /// [`bin`](Self::bin), finding the cells on `threads` (the counting sort itself is a
    /// serial pass).
    pub(crate) fn bin_on(&mut self, positions: &[S::Vector], threads: &Threads) {
        self.choose_subdivision(positions.len());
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
    /// `r_ij = r_i - r_j` the minimum-image separation. Pairs come grouped by `i`, with `i` in
    /// cell order.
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
        let n = self.cells_per_axis;
        let [cx, cy, cz] = unflatten(cell, n).map(|c| c as isize);
        let nx = n[0] as isize;
        let mut forward = Forward {
            ranges: [(0, 0); 32],
            count: 0,
        };
        for &[dy, dz, from, to] in &self.forward_rows {
            let y = (cy + dy).rem_euclid(n[1] as isize) as usize;
            let z = (cz + dz).rem_euclid(n[2] as isize) as usize;
            let row = flatten([0, y, z], n);
            // The row's slots run from the start of its first cell to the end of its last; a
            // row that wraps around the box is two runs.
            let mut run = |a: isize, b: isize| {
                forward.push((
                    self.cell_start[row + a as usize],
                    self.cell_start[row + b as usize + 1],
                ));
            };
            let (x0, x1) = (cx + from, cx + to);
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
        forward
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

/// A half Verlet list: for each particle `i`, the particles `j` after it (in cell order)
/// within `cutoff + skin`.
///
/// It is stored in segments, one per thread, each holding the lists of a run of whole cells
/// (CSR layout); a particle's list does not depend on the segmentation.
#[derive(Debug, Clone)]
pub(crate) struct VerletList<S: Space> {
    cells: CellList<S>,
    skin: f64,
    segments: Vec<Segment>,
    reference: Vec<S::Vector>,
}

/// The lists of the particles of a run of consecutive cells.
#[derive(Debug, Clone, Default)]
pub(crate) struct Segment {
    /// The cells it covers.
    pub(crate) cells: std::ops::Range<usize>,
    /// The particle slots it covers: those in `cells`.
    pub(crate) particles: std::ops::Range<usize>,
    /// `neighbors[start[k]..start[k + 1]]` are the neighbours of slot `particles.start + k`.
    start: Vec<u32>,
    /// The neighbour slots, followed by unused capacity.
    neighbors: Vec<u32>,
    max_neighbors: usize,
}

impl Segment {
    /// The neighbours of slot `particles.start + k`.
    #[inline(always)]
    pub(crate) fn neighbors_of(&self, k: usize) -> &[u32] {
        &self.neighbors[self.start[k] as usize..self.start[k + 1] as usize]
    }

    /// The most neighbours any of its particles has.
    pub(crate) fn max_neighbors(&self) -> usize {
        self.max_neighbors
    }

    #[cfg(test)]
    fn pair_count(&self) -> usize {
        self.start.last().map_or(0, |&n| n as usize)
    }

    /// Lists, for each particle of its cells, the later particles within the cutoff (nothing
    /// when `list_pairs` is false).
    fn build<S: Space>(
        &mut self,
        cells: &CellList<S>,
        periodic_box: &PeriodicBox<S>,
        positions: &[S::Vector],
        list_pairs: bool,
    ) {
        self.start.clear();
        self.start.push(0);
        if !list_pairs {
            return;
        }
        let cutoff2 = cells.cutoff() * cells.cutoff();
        let mut cursor = 0;
        let mut max_neighbors = 0;
        for cell in self.cells.clone() {
            let own = cells.cell_range(cell as u32);
            let forward = cells.forward(cell);
            // Candidates are written branch-free (see `gather_within`), so the buffer must
            // have room for all the cell's candidate pairs past those kept so far. It only
            // grows (by an eighth more than needed, so that it settles after a few builds), and is never
            // cleared.
            let n = own.len();
            let room = cursor + n * n.saturating_sub(1) / 2 + n * forward.particles();
            if self.neighbors.len() < room {
                self.neighbors.resize(room + room / 8, 0);
            }
            for i in own.clone() {
                let ri = positions[i];
                let begin = cursor;
                let mut gather = |range: std::ops::Range<usize>| {
                    cursor = gather_within(
                        periodic_box,
                        positions,
                        ri,
                        range,
                        -1.0..cutoff2,
                        &mut self.neighbors,
                        cursor,
                    );
                };
                gather(i + 1..own.end);
                forward.iter().for_each(&mut gather);
                max_neighbors = max_neighbors.max(cursor - begin);
                self.start.push(cursor as u32);
            }
        }
        self.max_neighbors = max_neighbors;
    }
}

/// Writes to `out[count..]` the candidates `j` whose squared distance `r2` to `ri` lies in
/// `bounds` (`lower < r2 < upper`), and returns the new count. Branch-free: every candidate is
/// written and the count advances only for those in range, because about half of them are,
/// and a branch would be mispredicted half of the time. `out` must have room for all of them.
#[inline(always)]
pub(crate) fn gather_within<S: Space>(
    periodic_box: &PeriodicBox<S>,
    positions: &[S::Vector],
    ri: S::Vector,
    candidates: impl Iterator<Item = usize>,
    bounds: std::ops::Range<f64>,
    out: &mut [u32],
    mut count: usize,
) -> usize {
    for j in candidates {
        let d = periodic_box.separation(ri, positions[j]);
        let r2 = S::dot(d, d);
        out[count] = j as u32;
        count += usize::from(r2 < bounds.end && r2 > bounds.start);
    }
    count
}

impl<S: Space> VerletList<S> {
    /// A list for interactions with `cutoff`, built with `cutoff + skin`.
    ///
    /// # Errors
    /// [`Error::BoxTooSmall`] if an edge is shorter than twice `cutoff`;
    /// [`Error::OutOfRange`] for a negative or non-finite skin.
    pub fn new(periodic_box: &PeriodicBox<S>, cutoff: f64, skin: f64) -> Result<Self, Error> {
        positive("interaction cutoff", cutoff)?;
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(Error::OutOfRange {
                name: "neighbour skin",
                value: skin,
                range: "[0, inf)",
            });
        }
        periodic_box.check_cutoff(cutoff)?;
        // The list cutoff may exceed half the box; the minimum image is still unique for the
        // pairs that interact, because those are within `cutoff`.
        let list_cutoff = (cutoff + skin).min(0.5 * S::min_element(periodic_box.edges()));
        Ok(Self {
            cells: CellList::new(periodic_box, list_cutoff)?,
            skin: list_cutoff - cutoff,
            segments: Vec::new(),
            reference: Vec::new(),
        })
    }

    /// The skin actually used (it is shrunk when `cutoff + skin` exceeds half the box).
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// Sorts `particles` by cell (all their arrays, so that a particle's neighbours lie near it
    /// in memory) and rebuilds the list from their positions, in one segment per thread, of
    /// the sizes `balance` gives.
    pub(crate) fn rebuild(
        &mut self,
        periodic_box: &PeriodicBox<S>,
        particles: &mut Particles<S>,
        threads: &Threads,
        balance: &Balance,
    ) {
        self.cells.bin_on(&particles.positions, threads);
        particles.permute(self.cells.order(), self.cells.destination(), threads);
        self.cells.mark_sorted(threads);
        let positions = &particles.positions;
        let count = threads.count().max(1);
        self.segments.resize_with(count, Segment::default);
        // Split at the cell boundaries nearest to the balance's shares of the particles.
        let cell_count = self.cells.cell_count();
        let first_cell = |share: usize| -> usize {
            let target = balance.start(share, count, positions.len()) as u32;
            self.cells.cell_start[..cell_count].partition_point(|&s| s < target)
        };
        for (share, segment) in self.segments.iter_mut().enumerate() {
            let cells = first_cell(share)..if share + 1 == count {
                cell_count
            } else {
                first_cell(share + 1)
            };
            segment.particles = self.cells.cell_start[cells.start] as usize
                ..self.cells.cell_start[cells.end] as usize;
            segment.cells = cells;
        }
        let cells = &self.cells;
        let list_pairs = self.lists_pairs();
        // Without a list there is nothing to build: not worth a fork-join.
        let builders = if list_pairs {
            threads
        } else {
            &Threads::serial()
        };
        builders.for_each(&mut self.segments, |segment| {
            segment.build(cells, periodic_box, positions, list_pairs)
        });
        self.reference.resize(positions.len(), S::zero());
        threads.chunks_for_each(&mut self.reference, |first, reference| {
            reference.copy_from_slice(&positions[first..first + reference.len()]);
        });
    }

    /// Whether pairs are listed. Without a skin the list would be rebuilt every step, so the
    /// pair loop takes its candidates straight from the cells instead
    /// ([`candidate_cells`](Self::candidate_cells)).
    pub(crate) fn lists_pairs(&self) -> bool {
        self.skin > 0.0
    }

    /// The slots of `cell` and the cells after it whose particles are its candidates.
    #[inline(always)]
    pub(crate) fn candidate_cells(&self, cell: usize) -> (std::ops::Range<usize>, Forward) {
        (self.cells.cell_range(cell as u32), self.cells.forward(cell))
    }

    /// The particle slots of `cell` at the last build.
    pub(crate) fn cell_particles(&self, cell: usize) -> std::ops::Range<usize> {
        self.cells.cell_range(cell as u32)
    }

    /// The segments, in particle order.
    pub(crate) fn segments(&self) -> &[Segment] {
        &self.segments
    }

    #[cfg(test)]
    /// The most neighbours any particle has in the list (zero without a list).
    pub fn max_neighbors(&self) -> usize {
        self.segments
            .iter()
            .map(Segment::max_neighbors)
            .max()
            .unwrap_or(0)
    }

    /// The largest squared distance a particle has moved since the last build (NaN if a
    /// position is not finite).
    pub(crate) fn max_displacement_squared(
        &self,
        periodic_box: &PeriodicBox<S>,
        positions: &[S::Vector],
        threads: &Threads,
    ) -> f64 {
        let largest = |a: f64, b: f64| {
            if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                a.max(b)
            }
        };
        threads.map_reduce(
            positions.len(),
            |range| {
                positions[range.clone()]
                    .iter()
                    .zip(&self.reference[range])
                    .map(|(&p, &q)| {
                        let d = periodic_box.separation(p, q);
                        S::dot(d, d)
                    })
                    .fold(0.0, largest)
            },
            largest,
            || 0.0,
        )
    }

    /// The position of slot `k` at the last build.
    pub fn reference(&self, k: usize) -> S::Vector {
        self.reference[k]
    }

    /// Whether the list must be rebuilt: some particle moved more than half the skin.
    pub fn needs_rebuild(&self, max_displacement_squared: f64) -> bool {
        max_displacement_squared.is_nan() || max_displacement_squared > 0.25 * self.skin * self.skin
    }

    /// Calls `visit(j)` for every candidate partner `j` of slot `i`: its listed neighbours,
    /// or without a list every later particle of its cell and of the cells after it (the
    /// caller checks the distance). Each pair is a candidate of one of its particles only.
    pub(crate) fn for_each_candidate(&self, i: usize, mut visit: impl FnMut(usize)) {
        if self.lists_pairs() {
            let s = self.segments.partition_point(|s| s.particles.end <= i);
            let segment = &self.segments[s];
            for &j in segment.neighbors_of(i - segment.particles.start) {
                visit(j as usize);
            }
        } else {
            let (own, forward) = self.candidate_cells(self.cells.cell_of[i] as usize);
            (i + 1..own.end).for_each(&mut visit);
            forward.iter().flatten().for_each(&mut visit);
        }
    }

    #[cfg(test)]
    /// The number of particles the list was built for.
    pub fn len(&self) -> usize {
        self.segments.last().map_or(0, |s| s.particles.end)
    }

    #[cfg(test)]
    /// Whether the list was built for no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    #[cfg(test)]
    /// The number of pairs in the list (zero without a list).
    pub fn pair_count(&self) -> usize {
        self.segments.iter().map(Segment::pair_count).sum()
    }
}

#[cfg(test)]
mod tests {
    //! `VerletList::rebuild` against brute force: after the rebuild (which sorts the particles
    //! by cell), `neighbors_of` must list every pair of the permuted particles within the list
    //! cutoff `min(cutoff + skin, L_min / 2)` exactly once, and nothing else. Written once,
    //! generic over the dimension, instantiated for `D2` and `D3`.

    use super::*;
    use crate::particles::ParticleSet;
    use crate::space::{D2, D3};
    use proptest::prelude::*;
    use proptest::test_runner::{RngSeed, TestCaseError};
    use std::collections::HashMap;

    fn config(cases: u32, seed: u64) -> ProptestConfig {
        ProptestConfig {
            cases,
            failure_persistence: None,
            rng_seed: RngSeed::Fixed(seed),
            ..ProptestConfig::default()
        }
    }

    /// A coordinate in `[0, L)`: exactly 0, the float just below `L`, or `u L`.
    fn coordinate(edge: f64, (kind, u): (u8, f64)) -> f64 {
        let x = match kind {
            0 => 0.0,
            1 => edge.next_down(),
            _ => u * edge,
        };
        if x >= edge { edge.next_down() } else { x }
    }

    /// Checks the list against the O(N^2) brute force over the (already permuted) positions.
    fn check_list<S: Space>(
        periodic_box: &PeriodicBox<S>,
        list: &VerletList<S>,
        positions: &[S::Vector],
    ) -> Result<(), TestCaseError> {
        let n = positions.len();
        prop_assert_eq!(list.len(), n);
        prop_assert_eq!(list.is_empty(), n == 0);
        let list_cutoff = list.cells.cutoff();
        let list_cutoff2 = list_cutoff * list_cutoff;
        let mut seen: HashMap<(usize, usize), u32> = HashMap::new();
        let mut max_neighbors = 0;
        let mut total = 0;
        let mut candidates = Vec::new();
        for i in 0..n {
            candidates.clear();
            list.for_each_candidate(i, |j| candidates.push(j));
            max_neighbors = max_neighbors.max(candidates.len());
            if !list.lists_pairs() {
                // Without a list the candidates are whole cells: keep those in range.
                candidates.retain(|&j| {
                    let d = periodic_box.minimum_image(positions[i] - positions[j]);
                    S::dot(d, d) < list_cutoff2
                });
            }
            total += candidates.len();
            for &j in &candidates {
                prop_assert!(j != i && j < n, "particle {} lists {}", i, j);
                *seen.entry((i.min(j), i.max(j))).or_default() += 1;
            }
        }
        if list.lists_pairs() {
            prop_assert_eq!(list.max_neighbors(), max_neighbors);
            prop_assert_eq!(list.pair_count(), total);
        }
        let mut expected = 0;
        for i in 0..n {
            for j in i + 1..n {
                let d = periodic_box.minimum_image(positions[i] - positions[j]);
                let inside = S::dot(d, d) < list_cutoff2;
                let count = seen.get(&(i, j)).copied().unwrap_or(0);
                expected += usize::from(inside);
                prop_assert_eq!(
                    count,
                    u32::from(inside),
                    "pair ({}, {}) at r = {} with list cutoff {}",
                    i,
                    j,
                    S::dot(d, d).sqrt(),
                    list_cutoff
                );
            }
        }
        prop_assert_eq!(total, expected);
        for (k, &p) in positions.iter().enumerate() {
            prop_assert_eq!(list.reference(k), p);
        }
        prop_assert_eq!(
            list.max_displacement_squared(periodic_box, positions, &Threads::serial()),
            0.0
        );
        Ok(())
    }

    fn verlet_list_matches_brute_force<S: Space>(
        cutoff: f64,
        skin_factor: f64,
        edge_factors: &[(bool, f64)],
        raw: &[Vec<(u8, f64)>],
        shift: f64,
    ) -> Result<(), TestCaseError> {
        // Skin: zero a quarter of the time, otherwise up to 1.5 cutoffs (it is shrunk where
        // cutoff + skin exceeds half the box).
        let skin = if skin_factor < 0.25 {
            0.0
        } else {
            skin_factor * cutoff
        };
        let edges: Vec<f64> = edge_factors
            .iter()
            .map(|&(smallest, f)| if smallest { 2.0 * cutoff } else { f * cutoff })
            .collect();
        let periodic_box = PeriodicBox::<S>::new(S::from_components(&edges)).unwrap();
        let mut list = VerletList::new(&periodic_box, cutoff, skin).unwrap();
        let min_edge = edges.iter().copied().fold(f64::INFINITY, f64::min);
        let list_cutoff = (cutoff + skin).min(0.5 * min_edge);
        prop_assert_eq!(list.cells.cutoff(), list_cutoff);
        prop_assert_eq!(list.skin(), list_cutoff - cutoff);
        // `skin()` is `(cutoff + skin) - cutoff`: the requested skin (or what is left of half
        // the box) up to the rounding of that sum, half an ulp of `cutoff + skin`.
        let room = skin.min(0.5 * min_edge - cutoff);
        prop_assert!(list.skin() >= 0.0);
        prop_assert!((list.skin() - room).abs() <= f64::EPSILON * (cutoff + skin));

        let positions: Vec<S::Vector> = raw
            .iter()
            .map(|c| {
                let c: Vec<f64> = (0..S::DIM).map(|a| coordinate(edges[a], c[a])).collect();
                S::from_components(&c)
            })
            .collect();
        let n = positions.len();
        let set = ParticleSet::<S> {
            positions: positions.clone(),
            velocities: (0..n).map(|k| S::splat(k as f64 + 0.5)).collect(),
            species: (0..n).map(|k| (k % 3) as u32).collect(),
        };
        let mut particles = Particles::from_set(set);
        list.rebuild(
            &periodic_box,
            &mut particles,
            &Threads::new(None).unwrap(),
            &Balance::default(),
        );

        // The rebuild permutes every array consistently: slot k holds particle ids[k].
        let mut ids = particles.ids.clone();
        ids.sort_unstable();
        prop_assert_eq!(ids, (0..n as u32).collect::<Vec<_>>());
        // The id-to-slot table follows the permutation.
        for id in 0..n {
            prop_assert_eq!(particles.ids[particles.slot_of(id)] as usize, id);
        }
        for k in 0..n {
            let id = particles.ids[k] as usize;
            prop_assert_eq!(particles.positions[k], positions[id]);
            prop_assert_eq!(particles.velocities[k], S::splat(id as f64 + 0.5));
            prop_assert_eq!(particles.species[k], (id % 3) as u32);
        }
        check_list(&periodic_box, &list, &particles.positions)?;

        // Move everything and rebuild with the same list: its buffers are reused.
        for p in particles.positions.iter_mut() {
            *p = periodic_box.wrap(*p + S::splat(shift * cutoff));
        }
        list.rebuild(
            &periodic_box,
            &mut particles,
            &Threads::new(None).unwrap(),
            &Balance::default(),
        );
        for id in 0..n {
            prop_assert_eq!(particles.ids[particles.slot_of(id)] as usize, id);
        }
        check_list(&periodic_box, &list, &particles.positions)?;
        Ok(())
    }

    /// A list with skin 0.4 stays valid while every particle moved at most 0.2 (`d^2 <= 0.04`);
    /// a NaN displacement always asks for a rebuild.
    fn rebuild_criterion<S: Space>() {
        let periodic_box = PeriodicBox::<S>::cubic(6.0).unwrap();
        let list = VerletList::<S>::new(&periodic_box, 1.0, 0.4).unwrap();
        // (1 + 0.4) - 1 = 0.3999999999999999: the skin in use is the rounded difference.
        let skin = list.skin();
        assert!((skin - 0.4).abs() <= f64::EPSILON);
        assert!(!list.needs_rebuild(0.0));
        assert!(!list.needs_rebuild(0.25 * skin * skin));
        assert!(list.needs_rebuild((0.25 * skin * skin).next_up()));
        assert!(list.needs_rebuild(0.25 * 0.41 * 0.41));
        assert!(list.needs_rebuild(f64::NAN));
        // In a box of edge exactly 2 rc there is no room for a skin at all.
        let smallest = PeriodicBox::<S>::cubic(2.0).unwrap();
        let list = VerletList::<S>::new(&smallest, 1.0, 0.5).unwrap();
        assert_eq!(list.skin(), 0.0);
        assert!(!list.needs_rebuild(0.0));
        assert!(list.needs_rebuild(1e-300));
    }

    macro_rules! verlet_tests {
        ($module:ident, $space:ty, $dim:expr, $seed:expr) => {
            mod $module {
                use super::*;

                proptest! {
                    #![proptest_config(config(128, $seed))]

                    #[test]
                    fn verlet_list_pairs_match_brute_force(
                        cutoff in (-2.0f64..1.0).prop_map(f64::exp),
                        skin_factor in 0.0f64..1.5,
                        edges in proptest::collection::vec(
                            (proptest::bool::weighted(0.3), 2.0f64..7.0),
                            $dim,
                        ),
                        positions in proptest::collection::vec(
                            proptest::collection::vec((0u8..8, 0.0f64..1.0), $dim),
                            0..200,
                        ),
                        shift in -0.7f64..0.7,
                    ) {
                        verlet_list_matches_brute_force::<$space>(
                            cutoff, skin_factor, &edges, &positions, shift,
                        )?;
                    }
                }

                #[test]
                fn rebuild_criterion_follows_half_the_skin() {
                    rebuild_criterion::<$space>();
                }
            }
        };
    }

    verlet_tests!(d2, D2, 2, 0x2d_7e71);
    verlet_tests!(d3, D3, 3, 0x3d_7e71);
}
