//! The simulation's Verlet list (crate-private): for every particle, the later particles
//! within the list cutoff, stored in segments of whole cells, one per thread, and the
//! branch-free candidate filter the list build and the pair loop share.

use super::{CellColouring, CellList, Forward};
use crate::boundary::PeriodicBox;
use crate::error::{Error, positive};
use crate::parallel::{Balance, Threads};
use crate::particles::Particles;
use crate::space::Space;

/// A half Verlet list: for each particle `i`, the particles `j` after it (in cell order)
/// within the list cutoff, `cutoff + skin` or half the shortest box edge if that is smaller.
/// Coincident particles are listed too: they may have separated by the time the pair loop
/// reads the list, which leaves out only pairs at `r = 0`.
///
/// It is stored in segments, one per thread, each holding the lists of a run of whole cells
/// (CSR layout); a particle's list does not depend on the segmentation.
#[derive(Debug, Clone)]
pub(crate) struct VerletList<S: Space> {
    cells: CellList<S>,
    skin: f64,
    segments: Vec<Segment>,
    reference: Vec<S::Vector>,
    /// The box at the last build (its shear offset then).
    reference_box: PeriodicBox<S>,
    /// The cells' colours, found at every build once asked for
    /// ([`colour_cells`](Self::colour_cells)).
    colouring: Option<CellColouring>,
}

/// The lists of the particles of a run of consecutive cells.
#[derive(Debug, Clone, Default)]
pub(crate) struct Segment {
    /// The cells it covers.
    pub(crate) cells: std::ops::Range<usize>,
    /// The particle slots it covers: those in `cells`.
    pub(crate) particles: std::ops::Range<usize>,
    /// `neighbors[start[k]..start[k + 1]]` are the neighbors of slot `particles.start + k`.
    start: Vec<u32>,
    /// The neighbor slots, followed by unused capacity.
    neighbors: Vec<u32>,
    max_neighbors: usize,
}

impl Segment {
    /// The neighbors of slot `particles.start + k`.
    #[inline(always)]
    pub(crate) fn neighbors_of(&self, k: usize) -> &[u32] {
        &self.neighbors[self.start[k] as usize..self.start[k + 1] as usize]
    }

    /// The most neighbors any of its particles has.
    pub(crate) fn max_neighbors(&self) -> usize {
        self.max_neighbors
    }

    #[cfg(test)]
    fn pair_count(&self) -> usize {
        self.start.last().map_or(0, |&n| n as usize)
    }

    /// Lists, for each particle of its cells, the later particles within the cells' (list)
    /// cutoff, coincident ones included (nothing when `list_pairs` is false).
    fn build<S: Space>(
        &mut self,
        cells: &CellList<S>,
        periodic_box: &PeriodicBox<S>,
        positions: &[S::Vector],
        list_pairs: bool,
    ) {
        // Compiled for each kind of box, so that a periodic one pays nothing for shear.
        let build = if periodic_box.is_sheared() {
            Self::build_in::<S, true>
        } else {
            Self::build_in::<S, false>
        };
        build(self, cells, periodic_box, positions, list_pairs);
    }

    fn build_in<S: Space, const SHEARED: bool>(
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
                let begin = cursor;
                // Only a particle near a sheared boundary takes the sheared minimum image
                // (see `PeriodicBox::near_sheared_boundary`).
                let list_within = if SHEARED
                    && periodic_box.near_sheared_boundary(positions[i], cells.cutoff())
                {
                    list_within::<S, true>
                } else {
                    list_within::<S, false>
                };
                cursor = list_within(
                    periodic_box,
                    positions,
                    i,
                    own.end,
                    &forward,
                    cutoff2,
                    &mut self.neighbors,
                    cursor,
                );
                max_neighbors = max_neighbors.max(cursor - begin);
                self.start.push(cursor as u32);
            }
        }
        self.max_neighbors = max_neighbors;
    }
}

/// Writes to `out[count..]` the candidates `j` whose squared distance `r2(j)` lies in
/// `bounds` (`lower < r2 < upper`), with that distance where `out` keeps it, and returns the
/// new count. Branch-free: every candidate is written and the count advances only for those in
/// range, because about half of them are, and a branch would be mispredicted half of the time.
/// `out` must have room for all of them.
#[inline(always)]
pub(crate) fn gather_within(
    r2: impl Fn(usize) -> f64,
    candidates: impl Iterator<Item = usize>,
    bounds: std::ops::Range<f64>,
    out: &mut (impl Gathered + ?Sized),
    mut count: usize,
) -> usize {
    for j in candidates {
        let r2 = r2(j);
        out.write(count, j as u32, r2);
        count += usize::from(r2 < bounds.end && r2 > bounds.start);
    }
    count
}

/// Where [`gather_within`] writes: the candidates alone (the list builds), or with their
/// squared distances (the pair loop, which takes their roots all at once).
pub(crate) trait Gathered {
    /// Writes candidate `j` at squared distance `r2` to place `k`.
    fn write(&mut self, k: usize, j: u32, r2: f64);
}

impl Gathered for [u32] {
    #[inline(always)]
    fn write(&mut self, k: usize, j: u32, _: f64) {
        self[k] = j;
    }
}

impl Gathered for (&mut [u32], &mut [f64]) {
    #[inline(always)]
    fn write(&mut self, k: usize, j: u32, r2: f64) {
        self.0[k] = j;
        self.1[k] = r2;
    }
}

/// Appends to `out[cursor..]` the candidates of slot `i` closer to it than `sqrt(cutoff2)`,
/// coincident ones included: the later slots of its cell (up to `own_end`) and those of the
/// cells after it; the new cursor.
#[allow(clippy::too_many_arguments)]
fn list_within<S: Space, const SHEARED: bool>(
    periodic_box: &PeriodicBox<S>,
    positions: &[S::Vector],
    i: usize,
    own_end: usize,
    forward: &Forward,
    cutoff2: f64,
    out: &mut [u32],
    mut cursor: usize,
) -> usize {
    let ri = positions[i];
    let r2 = |j: usize| {
        let (d, _) = periodic_box.separation_and_image_of::<SHEARED>(ri, positions[j]);
        S::dot(d, d)
    };
    for range in std::iter::once(i + 1..own_end).chain(forward.iter()) {
        // From -1, so that coincident pairs are listed as well.
        cursor = gather_within(r2, range, -1.0..cutoff2, out, cursor);
    }
    cursor
}

impl<S: Space> VerletList<S> {
    /// A list for interactions with `cutoff`, built with the list cutoff `cutoff + skin`, or
    /// half the shortest box edge if that is smaller.
    ///
    /// # Errors
    /// [`Error::BoxTooSmall`] if an edge is shorter than twice `cutoff`;
    /// [`Error::OutOfRange`] for a negative or non-finite skin.
    pub fn new(periodic_box: &PeriodicBox<S>, cutoff: f64, skin: f64) -> Result<Self, Error> {
        positive("interaction cutoff", cutoff)?;
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(Error::OutOfRange {
                name: "neighbor skin",
                value: skin,
                range: "[0, inf)",
            });
        }
        periodic_box.check_cutoff(cutoff)?;
        // The list cutoff is capped at half the shortest edge, beyond which the minimum image
        // of a pair is no longer unique (`CellList::new` refuses it).
        let list_cutoff = (cutoff + skin).min(0.5 * S::min_element(periodic_box.edges()));
        Ok(Self {
            cells: CellList::new(periodic_box, list_cutoff)?,
            skin: list_cutoff - cutoff,
            segments: Vec::new(),
            reference: Vec::new(),
            reference_box: *periodic_box,
            colouring: None,
        })
    }

    /// The skin actually used (it is shrunk when `cutoff + skin` exceeds half the box).
    pub fn skin(&self) -> f64 {
        self.skin
    }

    #[cfg(test)]
    /// The cutoff the list is built with, `cutoff + skin`.
    pub(super) fn list_cutoff(&self) -> f64 {
        self.cells.cutoff()
    }

    /// Sorts `particles` by cell (all their arrays, so that a particle's neighbors lie near it
    /// in memory) and rebuilds the list from their positions, in one segment per thread, of
    /// the sizes `balance` gives.
    pub(crate) fn rebuild(
        &mut self,
        periodic_box: &PeriodicBox<S>,
        particles: &mut Particles<S>,
        threads: &Threads,
        balance: &Balance,
    ) {
        self.cells
            .bin_on(periodic_box, &particles.positions, threads);
        if self.colouring.is_some() {
            // Updates pair by pair depend on the order of the pairs: it must follow from the
            // positions at this build alone, so that a restart finds it again.
            self.cells.order_cells_by_id(&particles.ids);
        }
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
        if let Some(colouring) = &mut self.colouring {
            colouring.colour(&self.cells);
        }
        self.reference_box = *periodic_box;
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

    /// Colours the cells at every build from now on (for updates that go pair by pair).
    pub(crate) fn colour_cells(&mut self) {
        self.colouring.get_or_insert_with(CellColouring::default);
    }

    /// The cells' colours at the last build, if [`colour_cells`](Self::colour_cells) asked
    /// for them.
    pub(crate) fn colouring(&self) -> Option<&CellColouring> {
        self.colouring.as_ref()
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
    /// The most neighbors any particle has in the list (zero without a list).
    pub fn max_neighbors(&self) -> usize {
        self.segments
            .iter()
            .map(Segment::max_neighbors)
            .max()
            .unwrap_or(0)
    }

    /// The largest squared distance a particle has moved since the last build (NaN if a
    /// position is not finite). In a sheared box, distances are those of the sheared frame
    /// ([`shear_frame_displacement`](Self::shear_frame_displacement)).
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
        let strain = self.strain(periodic_box);
        let sheared = periodic_box.is_sheared();
        threads.map_reduce(
            positions.len(),
            |range| {
                let pairs = positions[range.clone()].iter().zip(&self.reference[range]);
                let moved2 = |d: S::Vector| S::dot(d, d);
                if sheared {
                    pairs
                        .map(|(&p, &q)| {
                            moved2(self.shear_frame_displacement(periodic_box, strain, p, q))
                        })
                        .fold(0.0, largest)
                } else {
                    pairs
                        .map(|(&p, &q)| {
                            moved2(periodic_box.separation_and_image_of::<false>(p, q).0)
                        })
                        .fold(0.0, largest)
                }
            },
            largest,
            || 0.0,
        )
    }

    /// The strain `gamma_dot (t - t_build)` of a sheared box since the last build: the
    /// offset's growth over `L_y` (unambiguous while it stays below `L_x / 2`, which
    /// [`needs_rebuild`](Self::needs_rebuild) sees to).
    fn strain(&self, periodic_box: &PeriodicBox<S>) -> f64 {
        let l = periodic_box.edges()[0];
        let mut grown = periodic_box.shear_offset() - self.reference_box.shear_offset();
        grown -= l * (grown / l).round();
        grown / periodic_box.edges()[1]
    }

    /// How far a particle at `p` has moved from its reference `q` in the sheared frame
    /// `s = r - strain (y - L_y / 2) e_x`, which the imposed flow does not move: through the
    /// minimum image of the box at the build, where the frame's boundary stands still (a
    /// particle that crossed it since is seen from its image on the side of the build). The
    /// separation of a pair is its separation in that frame plus `strain d_y e_x`, so it has
    /// changed since the build by at most the two particles' displacements and
    /// `|strain| rc` for a pair within `rc`.
    fn shear_frame_displacement(
        &self,
        periodic_box: &PeriodicBox<S>,
        strain: f64,
        p: S::Vector,
        q: S::Vector,
    ) -> S::Vector {
        let mut s = p;
        s[0] -= strain * (p[1] - 0.5 * periodic_box.edges()[1]);
        self.reference_box.separation(s, q)
    }

    /// The box at the last build.
    pub(crate) fn reference_box(&self) -> &PeriodicBox<S> {
        &self.reference_box
    }

    /// The position of slot `k` at the last build.
    pub fn reference(&self, k: usize) -> S::Vector {
        self.reference[k]
    }

    /// Whether the list must be rebuilt: some particle moved more than half the skin (the
    /// largest squared displacement is `max_displacement_squared`). In a sheared box the
    /// displacements are those of the sheared frame, and the imposed flow moves a pair within
    /// the cutoff `rc` by up to `strain rc` besides, so the list is rebuilt once
    /// `2 displacement + |strain| rc` exceeds the skin; and once the offset has grown by a
    /// quarter of `L_x`, so that the strain stays unambiguous.
    pub fn needs_rebuild(
        &self,
        periodic_box: &PeriodicBox<S>,
        max_displacement_squared: f64,
    ) -> bool {
        if !periodic_box.is_sheared() {
            return max_displacement_squared.is_nan()
                || max_displacement_squared > 0.25 * self.skin * self.skin;
        }
        let strain = self.strain(periodic_box).abs();
        let edges = periodic_box.edges();
        let cutoff = self.cells.cutoff() - self.skin;
        let budget = self.skin - strain * cutoff;
        max_displacement_squared.is_nan()
            || budget < 0.0
            || 4.0 * max_displacement_squared > budget * budget
            || strain * edges[1] > 0.25 * edges[0]
    }

    /// Calls `visit(j)` for every candidate partner `j` of slot `i`: its listed neighbors,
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

    /// Writes to `out` the candidate partners `j` of slot `i` (as [`for_each_candidate`]) whose
    /// squared distance `r2(j)` lies in `bounds`, in the same order, branch-free
    /// ([`gather_within`]); returns their number. `out` grows to room for all candidates.
    ///
    /// [`for_each_candidate`]: Self::for_each_candidate
    #[inline(always)]
    pub(crate) fn gather_candidates(
        &self,
        i: usize,
        r2: impl Fn(usize) -> f64 + Copy,
        bounds: std::ops::Range<f64>,
        out: &mut Vec<u32>,
    ) -> usize {
        if self.lists_pairs() {
            let s = self.segments.partition_point(|s| s.particles.end <= i);
            let segment = &self.segments[s];
            let listed = segment.neighbors_of(i - segment.particles.start);
            if out.len() < listed.len() {
                out.resize(listed.len(), 0);
            }
            gather_within(
                r2,
                listed.iter().map(|&j| j as usize),
                bounds,
                &mut out[..],
                0,
            )
        } else {
            let (own, forward) = self.candidate_cells(self.cells.cell_of[i] as usize);
            let room = own.end - i + forward.particles();
            if out.len() < room {
                out.resize(room, 0);
            }
            let mut count = gather_within(r2, i + 1..own.end, bounds.clone(), &mut out[..], 0);
            for range in forward.iter() {
                count = gather_within(r2, range, bounds.clone(), &mut out[..], count);
            }
            count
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
