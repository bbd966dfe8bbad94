//! The force evaluation over the Verlet list, or over the cells when there is no list: the
//! crate's hot loop.
//!
//! Monomorphised over the dimension, the conservative force and the thermostat; the virial is
//! accumulated only when the const parameter `VIRIAL` asks for it, so ordinary steps pay
//! nothing for it. Each pair closer than the larger of the two cutoffs is visited once and
//! Newton's third law applied; coincident particles (`r = 0`) are left out, as there is no
//! direction `e_ij` to push them along, so a pair at exactly zero distance feels no force.
//!
//! Forces are summed in fixed point. Each pair force is rounded to the nearest multiple of `2^-34`
//! DPD force units (5.8e-11) and added to 64-bit integers. Integer addition is exact and
//! associative, so a particle's total force is the same bit for bit whatever order its pairs are
//! visited in and however the loop is split across threads. Each segment of the list sums into a
//! buffer for its own particles and sets aside its contributions to other segments' particles (a
//! few percent, across segment boundaries), which their owners then pick out, all segments in
//! parallel. The pair forces of `i` and `j` are exact opposites, so the total force is exactly zero
//! and momentum is conserved to the round-off of the velocity update alone. A pair force beyond
//! [`PAIR_FORCE_LIMIT`] (or NaN) is reported instead of summed; below it, 2^13 pairs on one
//! particle cannot overflow.
//!
//! The virial is summed in floating point over the pairs of one cell (a fixed grouping, whatever
//! the threads), and the cell sums in fixed point (`2^-20`).

use crate::boundary::PeriodicBox;
use crate::force::{FORCE_RESOLUTION, PairForce};
use crate::neighbor::{Segment, VerletList, gather_within};
use crate::parallel::Threads;
use crate::rng::StepNoise;
use crate::space::Space;
use crate::thermostat::{PairThermostat, ThermostatForce};

/// Fixed-point scale of the pair forces.
const FORCE_SCALE: f64 = 1.0 / FORCE_RESOLUTION;
/// The largest pair force magnitude summed (DPD force units): `2^16`, so that its components
/// in fixed point stay below `2^50`, where rounding to integers is exact.
pub(crate) const PAIR_FORCE_LIMIT: f64 = (1u64 << 16) as f64;
/// Fixed-point scale of the virial sums of one cell.
const VIRIAL_SCALE: f64 = (1u64 << 20) as f64;

/// The pair virial `sum over pairs of r_ij (x) F_ij`, split by force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PairVirial<S: Space> {
    pub conservative: S::Tensor,
    pub dissipative: S::Tensor,
    pub random: S::Tensor,
    /// The tethers' virial and the bodies' links, which the simulation adds after the pair
    /// loop.
    pub springs: S::Tensor,
    pub links: S::Tensor,
}

/// The per-particle inputs of a force evaluation, in list order.
pub(crate) struct PairInputs<'a, S: Space> {
    pub positions: &'a [S::Vector],
    pub velocities: &'a [S::Vector],
    pub ids: &'a [u32],
    pub species: &'a [u32],
    /// Which slots a rank of a decomposed run owns (empty in one process, where all are). The
    /// virial then counts a pair on the rank that owns its smaller id only, and sums it pair
    /// by pair in fixed point, so that the ranks' totals add up to the same bits however the
    /// pairs are shared among them.
    pub owned: &'a [bool],
}

/// The interactions of one force evaluation.
pub(crate) struct Interactions<'a, F, T> {
    pub force: &'a F,
    pub thermostat: &'a T,
    pub noise: StepNoise,
}

/// A tensor summed in fixed point (multiples of `1 / VIRIAL_SCALE`), elements `(row, column)`
/// at `3 * row + column`: integer sums are exact and associative, so a total over cells has
/// the same bits however the cells were shared among threads.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct FixedTensor(pub(crate) [i64; 9]);

impl FixedTensor {
    /// Adds `tensor`, rounded to the nearest point of the fixed-point grid (half away from
    /// zero: truncation would shrink every term, a bias that sums over the pairs).
    #[inline]
    pub(crate) fn add<S: Space>(&mut self, tensor: S::Tensor) {
        for r in 0..S::DIM {
            let row = (0..S::DIM).map(|c| S::tensor_element(tensor, r, c));
            add_fixed(&mut self.0[3 * r..3 * r + S::DIM], row, VIRIAL_SCALE);
        }
    }

    /// Adds another fixed-point sum, exactly.
    pub(crate) fn merge(&mut self, other: &Self) {
        for (t, o) in self.0.iter_mut().zip(&other.0) {
            *t = t.wrapping_add(*o);
        }
    }

    /// The sum as a tensor.
    pub(crate) fn tensor<S: Space>(&self) -> S::Tensor {
        S::tensor_from_fn(|r, c| self.0[3 * r + c] as f64 / VIRIAL_SCALE)
    }
}

/// Adds `components` to `sums` in fixed point of `scale`: each rounded to the nearest integer
/// multiple of `1 / scale`, halfway cases away from zero (saturating, as `as` does).
#[inline]
pub(crate) fn add_fixed(sums: &mut [i64], components: impl IntoIterator<Item = f64>, scale: f64) {
    for (sum, x) in sums.iter_mut().zip(components) {
        *sum = sum.wrapping_add(round_half_away(x * scale));
    }
}

/// `x` rounded to the nearest integer, halfway cases away from zero (saturating, as `as`).
#[inline]
pub(crate) fn round_half_away(x: f64) -> i64 {
    (x + 0.5f64.copysign(x)) as i64
}

/// A virial in fixed point: conservative, dissipative, random.
pub(crate) type FixedVirial = [FixedTensor; 3];

/// The buffers of one segment's evaluation, kept between steps.
#[derive(Debug, Clone, Default)]
pub(crate) struct SegmentWork<S: Space> {
    /// The force sums of the segment's own particles.
    own: Vec<S::Fixed>,
    /// Contributions to particles of other segments, added after all segments are done.
    spill: Vec<(u32, S::Fixed)>,
    close: Vec<u32>,
    /// The squared distances of the pairs in `close`, then their distances.
    distances: Vec<f64>,
    /// `1 / distance` of the pairs in `close`.
    inverse_distances: Vec<f64>,
    virial: FixedVirial,
    /// The first slot whose pair force was out of range.
    bad: Option<usize>,
    /// Seconds spent on the segment since the last [`ForceWork::take_busy_seconds`].
    busy: f64,
}

/// The buffers of a force evaluation, one per segment.
#[derive(Debug, Clone, Default)]
pub(crate) struct ForceWork<S: Space> {
    segments: Vec<SegmentWork<S>>,
    /// The segments' spill lists while their owners add them up (moved here, not copied).
    spills: Vec<Vec<(u32, S::Fixed)>>,
}

impl<S: Space> ForceWork<S> {
    /// The last evaluation's virial in fixed point: conservative, dissipative, random.
    pub(crate) fn virial_sums(&self) -> FixedVirial {
        let mut virial = FixedVirial::default();
        for w in &self.segments {
            for (total, part) in virial.iter_mut().zip(&w.virial) {
                total.merge(part);
            }
        }
        virial
    }

    /// The seconds each segment took since the last call, which starts the count again: how
    /// fast each thread is, for [`Balance`](crate::parallel::Balance).
    pub(crate) fn take_busy_seconds(&mut self) -> impl Iterator<Item = f64> + '_ {
        self.segments
            .iter_mut()
            .map(|w| std::mem::take(&mut w.busy))
    }
}

/// Overwrites `forces` with the total pair force on each particle and returns the virial
/// (zero unless `VIRIAL`), or the slot of a particle with a pair force that is not finite or
/// beyond [`PAIR_FORCE_LIMIT`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate<S, F, T, const VIRIAL: bool>(
    periodic_box: &PeriodicBox<S>,
    list: &VerletList<S>,
    inputs: &PairInputs<'_, S>,
    interactions: &Interactions<'_, F, T>,
    work: &mut ForceWork<S>,
    threads: &Threads,
    forces: &mut [S::Vector],
) -> Result<PairVirial<S>, usize>
where
    S: Space,
    F: PairForce,
    T: PairThermostat,
{
    work.segments
        .resize_with(list.segments().len(), SegmentWork::default);
    // Compiled for each kind of box, so that a periodic one pays nothing for shear, and for
    // each way of summing the virial (one process: cell by cell in floating point).
    let evaluate_segment = match (
        periodic_box.is_sheared(),
        VIRIAL && !inputs.owned.is_empty(),
    ) {
        (true, false) => evaluate_segment::<S, F, T, VIRIAL, true, false>,
        (false, false) => evaluate_segment::<S, F, T, VIRIAL, false, false>,
        (true, true) => evaluate_segment::<S, F, T, true, true, true>,
        (false, true) => evaluate_segment::<S, F, T, true, false, true>,
    };
    threads.zip_for_each(
        list.segments(),
        &mut work.segments,
        |segment, segment_work| {
            let start = std::time::Instant::now();
            evaluate_segment(
                periodic_box,
                list,
                segment,
                inputs,
                interactions,
                segment_work,
            );
            segment_work.busy += start.elapsed().as_secs_f64();
        },
    );
    if let Some(slot) = work.segments.iter().find_map(|w| w.bad) {
        return Err(slot);
    }
    // Contributions across segment boundaries go to their owners (integer sums, so the order
    // does not matter): each segment picks its own out of every spill list, in parallel.
    let ForceWork { segments, spills } = work;
    spills.resize_with(segments.len(), Vec::new);
    for (w, spill) in segments.iter_mut().zip(spills.iter_mut()) {
        std::mem::swap(&mut w.spill, spill);
    }
    let owned = list.segments();
    threads.zip_for_each(owned, segments, |segment, w| {
        let first = segment.particles.start;
        for &(j, f) in spills.iter().flatten() {
            let j = j as usize;
            if segment.particles.contains(&j) {
                w.own[j - first] = S::fixed_add(w.own[j - first], f);
            }
        }
    });
    for (w, spill) in segments.iter_mut().zip(spills.iter_mut()) {
        std::mem::swap(&mut w.spill, spill);
    }
    let segments = &*segments;
    threads.chunks_for_each(forces, |first, chunk| {
        let mut s = owned.partition_point(|s| s.particles.end <= first);
        for (k, force) in (first..).zip(chunk.iter_mut()) {
            while owned[s].particles.end <= k {
                s += 1;
            }
            let sum = segments[s].own[k - owned[s].particles.start];
            *force = S::from_fixed(sum, 1.0 / FORCE_SCALE);
        }
    });
    let virial = work.virial_sums();
    Ok(PairVirial {
        conservative: virial[0].tensor::<S>(),
        dissipative: virial[1].tensor::<S>(),
        random: virial[2].tensor::<S>(),
        springs: S::zero_tensor(),
        links: S::zero_tensor(),
    })
}

fn evaluate_segment<S, F, T, const VIRIAL: bool, const SHEARED: bool, const PAIR_BY_PAIR: bool>(
    periodic_box: &PeriodicBox<S>,
    list: &VerletList<S>,
    segment: &Segment,
    inputs: &PairInputs<'_, S>,
    interactions: &Interactions<'_, F, T>,
    work: &mut SegmentWork<S>,
) where
    S: Space,
    F: PairForce,
    T: PairThermostat,
{
    let PairInputs {
        positions,
        velocities,
        ids,
        species,
        owned,
    } = *inputs;
    let cutoff = interactions
        .force
        .cutoff()
        .max(interactions.thermostat.cutoff());
    let cutoff2 = cutoff * cutoff;
    let velocity_jump = periodic_box.velocity_jump();
    let first = segment.particles.start;
    work.own.clear();
    work.own
        .resize(segment.particles.len(), S::Fixed::default());
    work.spill.clear();
    work.close.resize(segment.max_neighbors(), 0);
    work.distances.resize(work.close.len(), 0.0);
    work.inverse_distances.resize(work.close.len(), 0.0);
    work.virial = FixedVirial::default();
    work.bad = None;
    let (own_sums, spill, close) = (&mut work.own, &mut work.spill, &mut work.close);
    let (distances, inverse_distances) = (&mut work.distances, &mut work.inverse_distances);
    let virial = &mut work.virial;
    let lists_pairs = list.lists_pairs();
    for cell in segment.cells.clone() {
        let mut cell_virial = [S::zero_tensor(); 3];
        let (own, forward) = if lists_pairs {
            (list.cell_particles(cell), None)
        } else {
            let (own, forward) = list.candidate_cells(cell);
            let candidates = own.len() + forward.particles();
            if close.len() < candidates {
                close.resize(candidates, 0);
                distances.resize(candidates, 0.0);
                inverse_distances.resize(candidates, 0.0);
            }
            (own, Some(forward))
        };
        for i in own.clone() {
            let (ri, vi, id_i, species_i) = (positions[i], velocities[i], ids[i], species[i]);
            // The candidates within the cutoff (coincident particles have no direction to push
            // along and are left out), then their forces; `$sheared`: whether a pair may cross
            // a sheared boundary, compiled both ways so that the choice is made per particle.
            macro_rules! particle_pairs {
                ($sheared:literal) => {{
                    let separation = |j: usize| {
                        periodic_box.separation_and_image_of::<$sheared>(ri, positions[j])
                    };
                    let bounds = 0.0..cutoff2;
                    let r2 = |j: usize| {
                        let (d, _) = separation(j);
                        S::dot(d, d)
                    };
                    let gathered = &mut (&mut close[..], &mut distances[..]);
                    let count = if lists_pairs {
                        let listed = segment.neighbors_of(i - segment.particles.start);
                        let listed = listed.iter().map(|&j| j as usize);
                        gather_within(r2, listed, bounds, gathered, 0)
                    } else {
                        let mut count =
                            gather_within(r2, i + 1..own.end, bounds.clone(), gathered, 0);
                        for range in forward.iter().flat_map(|f| f.iter()) {
                            count = gather_within(r2, range, bounds.clone(), gathered, count);
                        }
                        count
                    };
                    // The square roots and divisions of all the pairs at once: a loop the
                    // compiler vectorises, off the pair loop's chain of dependent operations.
                    for (r, inverse) in distances[..count]
                        .iter_mut()
                        .zip(&mut inverse_distances[..count])
                    {
                        *r = r.sqrt();
                        *inverse = 1.0 / *r;
                    }
                    let mut fi = S::Fixed::default();
                    let mut bad = false;
                    for ((&j, &r), &inverse_r) in close[..count]
                        .iter()
                        .zip(&distances[..count])
                        .zip(&inverse_distances[..count])
                    {
                        let j = j as usize;
                        let (separation, image) = separation(j);
                        let PairTerms {
                            e,
                            conservative,
                            thermal,
                            fij,
                            total,
                        } = pair_terms::<S, F, T>(
                            (separation, r, inverse_r),
                            relative_velocity::<S, $sheared>(
                                vi,
                                velocities[j],
                                image,
                                velocity_jump,
                            ),
                            (species_i, species[j]),
                            (id_i, ids[j]),
                            interactions,
                        );
                        bad |= total.is_nan() || total.abs() >= PAIR_FORCE_LIMIT;
                        fi = S::fixed_add(fi, fij);
                        match own_sums.get_mut(j.wrapping_sub(first)) {
                            Some(sum) => *sum = S::fixed_sub(*sum, fij),
                            None => spill.push((j as u32, S::fixed_sub(S::Fixed::default(), fij))),
                        }
                        if VIRIAL {
                            let re = S::outer(separation, e);
                            if !PAIR_BY_PAIR {
                                cell_virial[0] += S::scale_tensor(re, conservative);
                                cell_virial[1] += S::scale_tensor(re, thermal.dissipative);
                                cell_virial[2] += S::scale_tensor(re, thermal.random);
                            } else if owned[if id_i < ids[j] { i } else { j }] {
                                virial[0].add::<S>(S::scale_tensor(re, conservative));
                                virial[1].add::<S>(S::scale_tensor(re, thermal.dissipative));
                                virial[2].add::<S>(S::scale_tensor(re, thermal.random));
                            }
                        }
                    }
                    (fi, bad)
                }};
            }
            // In a sheared box only a particle within the cutoff of a sheared boundary has pairs
            // across it; the others take the periodic minimum image, which gives them the same
            // bits.
            let (fi, bad) = if SHEARED && periodic_box.near_sheared_boundary(ri, cutoff) {
                particle_pairs!(true)
            } else {
                particle_pairs!(false)
            };
            own_sums[i - first] = S::fixed_add(own_sums[i - first], fi);
            if bad && work.bad.is_none() {
                work.bad = Some(i);
            }
        }
        if VIRIAL && !PAIR_BY_PAIR {
            for (total, part) in virial.iter_mut().zip(cell_virial) {
                total.add::<S>(part);
            }
        }
    }
}

/// The velocity of `i` relative to the image of `j` that `image` names
/// ([`PeriodicBox::separation_and_image`]): across a sheared boundary the image moves
/// `image * velocity_jump` faster along x than `j`. Skipping this is a known pitfall: the
/// dissipative force would then brake the imposed flow at the boundary. In a box that is not
/// sheared (`SHEARED` false) there is no jump.
#[inline(always)]
fn relative_velocity<S: Space, const SHEARED: bool>(
    vi: S::Vector,
    vj: S::Vector,
    image: f64,
    velocity_jump: f64,
) -> S::Vector {
    let mut v = vi - vj;
    if SHEARED {
        v[0] -= image * velocity_jump;
    }
    v
}

/// One pair's interaction as the pair loop sums it.
struct PairTerms<S: Space> {
    /// The unit vector from `j` to `i`.
    e: S::Vector,
    conservative: f64,
    thermal: ThermostatForce,
    /// `conservative + dissipative + random`.
    total: f64,
    /// The force on `i`, in fixed point.
    fij: S::Fixed,
}

/// The force on `i` from `j` at `separation = r_i - r_j` (minimum image) of length `r`
/// (`0 < r < cutoff`, `inverse_r = 1 / r`) with relative velocity `v_ij`; `species` and `ids`
/// are those of `(i, j)`. Swapping `i` and `j` gives exactly the opposite force.
#[inline(always)]
fn pair_terms<S: Space, F: PairForce, T: PairThermostat>(
    (separation, r, inverse_r): (S::Vector, f64, f64),
    v_ij: S::Vector,
    species: (u32, u32),
    ids: (u32, u32),
    interactions: &Interactions<'_, F, T>,
) -> PairTerms<S> {
    let e = separation * inverse_r;
    let conservative = if r < interactions.force.cutoff() {
        interactions.force.magnitude(species.0, species.1, r)
    } else {
        0.0
    };
    let thermal = if r < interactions.thermostat.cutoff() {
        let e_dot_v = S::dot(e, v_ij);
        let noise = interactions.noise.pair(ids.0, ids.1);
        interactions
            .thermostat
            .pair_force(species, r, e_dot_v, noise)
    } else {
        Default::default()
    };
    let total = conservative + thermal.dissipative + thermal.random;
    PairTerms {
        e,
        conservative,
        thermal,
        total,
        fij: S::to_fixed(e * total, FORCE_SCALE),
    }
}

/// Takes the forces of the pairs of slots `pairs` back out of `forces`, the result of
/// [`evaluate`] with the same inputs, exactly: each force is a whole number of
/// [`FORCE_RESOLUTION`] steps below `2^51` of them, so the difference of the floating-point
/// sums is the sum without the pair, bit for bit. Pairs outside the cutoff, or coincident, were
/// never summed and are skipped. With `VIRIAL` their virial is taken out of `virial` too (in
/// floating point, to round-off).
pub(crate) fn subtract_pairs<S, F, T, const VIRIAL: bool>(
    periodic_box: &PeriodicBox<S>,
    inputs: &PairInputs<'_, S>,
    interactions: &Interactions<'_, F, T>,
    pairs: impl Iterator<Item = (usize, usize)>,
    forces: &mut [S::Vector],
    virial: &mut PairVirial<S>,
) where
    S: Space,
    F: PairForce,
    T: PairThermostat,
{
    let cutoff = interactions
        .force
        .cutoff()
        .max(interactions.thermostat.cutoff());
    for (i, j) in pairs {
        let p = inputs;
        let (separation, image) = periodic_box.separation_and_image(p.positions[i], p.positions[j]);
        let r2 = S::dot(separation, separation);
        if !(r2 > 0.0 && r2 < cutoff * cutoff) {
            continue;
        }
        let r = r2.sqrt();
        let terms = pair_terms::<S, F, T>(
            (separation, r, 1.0 / r),
            relative_velocity::<S, true>(
                p.velocities[i],
                p.velocities[j],
                image,
                periodic_box.velocity_jump(),
            ),
            (p.species[i], p.species[j]),
            (p.ids[i], p.ids[j]),
            interactions,
        );
        let f = S::from_fixed(terms.fij, FORCE_RESOLUTION);
        forces[i] -= f;
        forces[j] += f;
        if VIRIAL {
            let re = S::outer(separation, terms.e);
            virial.conservative += -S::scale_tensor(re, terms.conservative);
            virial.dissipative += -S::scale_tensor(re, terms.thermal.dissipative);
            virial.random += -S::scale_tensor(re, terms.thermal.random);
        }
    }
}
