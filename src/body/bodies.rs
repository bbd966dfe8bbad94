//! The rigid bodies of a running simulation and their input form.

use crate::body::{BodyShape, Tether};
use crate::boundary::PeriodicBox;
use crate::error::{BodiesError, Error};
use crate::force::FORCE_RESOLUTION;
use crate::pair_loop::{FixedTensor, add_fixed, round_half_away};
use crate::parallel::Threads;
use crate::space::Space;
use serde::{Deserialize, Serialize};

/// What drives a body (see the [module docs](crate::body) for what each conserves).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// The paper's eqs 18-21: the force and torque on a body are the DPD forces (conservative,
    /// dissipative and random, not the springs) on its constituents at the previous
    /// evaluation.
    Paper,
    /// The springs' reactions (the default): a body feels `-F_S` at each of its sites, so that
    /// particles and bodies exchange momentum only through equal and opposite forces, and every
    /// temperature stays at kT.
    #[default]
    Reaction,
}

/// The marker of a particle that belongs to no body, in [`Bodies::body_of`].
pub(crate) const NO_BODY: u32 = u32::MAX;

/// The fewest constituents a thread is given in the coupling's pass over the tethers: each
/// costs a rotation, two gathers and a minimum image, several times a particle of an
/// integrator half (whose share is 2048), so a share of 256 costs a few microseconds too.
const LEAST_CONSTITUENTS: usize = 256;
/// The fewest bodies a thread is given in the coupling's sums over the bodies.
const LEAST_BODIES: usize = 16;
/// The fixed-point scale of the bodies' forces: the pair forces', so that the paper's
/// coupling sums them exactly.
const FORCE_SCALE: f64 = 1.0 / FORCE_RESOLUTION;
/// The fixed-point scale of the bodies' torques: `2^30` (9e-10 DPD units), coarser than the
/// forces', so that a sum of a thousand arms of a few `r_c` on pair forces near their limit of
/// `2^16` still fits (8e9).
const TORQUE_SCALE: f64 = (1u64 << 30) as f64;
/// A body's force and torque in fixed point: three words each (two and one used in 2D).
const WRENCH_WORDS: usize = 6;

/// The constituents whose tethers a coupling takes, by their index in the order of all
/// bodies' constituents (body by body, site by site).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Taken<'a> {
    /// Every constituent (one process): their slots by particle id.
    All { slot_of: &'a [u32] },
    /// A decomposed run's rank's own: `(slot, index)` pairs in the order of the indices.
    Some(&'a [(u32, u32)]),
}

impl Taken<'_> {
    fn len<S: Space>(&self, bodies: &Bodies<S>) -> usize {
        match self {
            Self::All { .. } => bodies.constituents.len(),
            Self::Some(pairs) => pairs.len(),
        }
    }

    /// The slot and the index of the `i`th constituent taken.
    #[inline]
    fn get<S: Space>(&self, bodies: &Bodies<S>, i: usize) -> (usize, usize) {
        match self {
            Self::All { slot_of } => (slot_of[bodies.constituents[i] as usize] as usize, i),
            Self::Some(pairs) => (pairs[i].0 as usize, pairs[i].1 as usize),
        }
    }

    /// Which of the constituents taken are body `k`'s.
    fn range_of<S: Space>(&self, bodies: &Bodies<S>, k: usize) -> std::ops::Range<usize> {
        let (first, last) = (bodies.first[k], bodies.first[k + 1]);
        match self {
            Self::All { .. } => first as usize..last as usize,
            Self::Some(pairs) => {
                pairs.partition_point(|p| p.1 < first)..pairs.partition_point(|p| p.1 < last)
            }
        }
    }
}

/// One constituent's tether at the last coupling (box frame).
#[derive(Debug, Clone, Copy)]
struct Link<S: Space> {
    /// From the body's centre to the constituent's site, `rotate(q, site)`.
    arm: S::Vector,
    /// From the site to the constituent, `d = r_i - r_site` (minimum image).
    extension: S::Vector,
    /// The tether's force on the constituent, `F_S = -k(|d|^2) d`, on the force grid.
    spring: S::Vector,
    /// `F_S` in fixed point (zero where it is not finite).
    fixed_spring: [i64; 3],
}

impl<S: Space> Link<S> {
    /// The tether of a site at `arm` from its body's centre to a constituent at `from_site`
    /// from the site (before the minimum image), its spring force rounded to the force grid
    /// (unless it is not finite, which the step's checks then report).
    #[inline]
    fn new<B: Tether>(
        arm: S::Vector,
        from_site: S::Vector,
        periodic_box: &PeriodicBox<S>,
        tether: &B,
    ) -> Self {
        let extension = periodic_box.minimum_image(from_site);
        let mut spring = extension * -tether.stiffness(S::dot(extension, extension));
        let mut fixed_spring = [0; 3];
        if S::is_finite(spring) {
            for d in 0..S::DIM {
                fixed_spring[d] = round_half_away(spring[d] * FORCE_SCALE);
                spring[d] = fixed_spring[d] as f64 * FORCE_RESOLUTION;
            }
        }
        Self {
            arm,
            extension,
            spring,
            fixed_spring,
        }
    }
}

/// One body's state, the input form (DPD units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "S: Space")]
pub struct BodyState<S: Space> {
    /// The index of the body's shape in [`BodySet::shapes`].
    pub shape: u32,
    /// The centre of mass, inside the box.
    pub position: S::Vector,
    /// The rotation from the shape's frame to the box frame.
    pub orientation: S::Rotation,
    /// The centre-of-mass velocity.
    pub velocity: S::Vector,
    /// The angular momentum in the body frame (mass x length^2 / time), the quantity the
    /// integrator carries: `I_k w_k` about principal axis `k`.
    pub angular_momentum: S::Angular,
    /// The particle ids of the constituents, one per site of the shape, in the shape's order.
    pub constituents: Vec<u32>,
}

/// Rigid bodies to start from: their shapes and states.
///
/// ```
/// use dpd::body::{BodySet, BodyShape, BodyState};
/// use dpd::space::{D2, Space};
/// use glam::DVec2;
/// let shape = BodyShape::<D2>::paper_disc(4, 9.0)?;
/// let body = BodyState::<D2> {
///     shape: 0,
///     position: DVec2::new(5.0, 5.0),
///     orientation: D2::identity_rotation(),
///     velocity: DVec2::ZERO,
///     angular_momentum: 0.0,
///     constituents: vec![0, 1, 2, 3],
/// };
/// let set = BodySet { shapes: vec![shape], bodies: vec![body] };
/// assert_eq!(set.constituent_count(), 4);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "S: Space")]
pub struct BodySet<S: Space> {
    /// The shapes the bodies refer to.
    pub shapes: Vec<BodyShape<S>>,
    /// The bodies.
    pub bodies: Vec<BodyState<S>>,
}

impl<S: Space> BodySet<S> {
    /// The number of constituent particles of all bodies.
    pub fn constituent_count(&self) -> usize {
        self.bodies.iter().map(|b| b.constituents.len()).sum()
    }

    /// Each constituent's site in the box frame, `position + rotate(orientation, site)`,
    /// wrapped into the box: where a constituent at rest on its spring sits.
    pub fn site_positions<'a>(
        &'a self,
        periodic_box: &'a PeriodicBox<S>,
    ) -> impl Iterator<Item = (u32, S::Vector)> + 'a {
        self.bodies.iter().flat_map(move |b| {
            let shape = &self.shapes[b.shape as usize];
            shape
                .sites()
                .iter()
                .zip(&b.constituents)
                .map(move |(&s, &id)| {
                    (
                        id,
                        periodic_box.wrap(b.position + S::rotate(b.orientation, s)),
                    )
                })
        })
    }
}

/// The rigid bodies of a running simulation (the spring model's reference frames), one array
/// per field, in body order (bodies are never reordered).
#[derive(Debug, Clone)]
pub struct Bodies<S: Space> {
    shapes: Vec<BodyShape<S>>,
    shape: Vec<u32>,
    pub(crate) positions: Vec<S::Vector>,
    pub(crate) velocities: Vec<S::Vector>,
    pub(crate) orientations: Vec<S::Rotation>,
    pub(crate) angular_momenta: Vec<S::Angular>,
    pub(crate) forces: Vec<S::Vector>,
    pub(crate) torques: Vec<S::Angular>,
    masses: Vec<f64>,
    inertia: Vec<S::Inertia>,
    /// `constituents[first[b]..first[b + 1]]` are the ids of body `b`'s constituents.
    first: Vec<u32>,
    constituents: Vec<u32>,
    /// The body of each particle id, or [`NO_BODY`].
    body_of: Vec<u32>,
    /// The body of each constituent, in the order of `constituents`.
    owner: Vec<u32>,
    /// The tether of each constituent the last coupling took, in the order taken (all, in the
    /// order of `constituents`, in one process).
    links: Vec<Link<S>>,
    /// Each body's force and torque in the last coupling, in fixed point: the force's
    /// components, then the torque's, each padded to three.
    wrenches: Vec<[i64; WRENCH_WORDS]>,
    coupling: Coupling,
    mass_scale: f64,
    /// Whether the constituents of one body interact with each other.
    interact_within: bool,
}

impl<S: Space> Bodies<S> {
    /// Checks `set` against `particle_count` particles and builds the bodies. The mass of a
    /// body is `mass_scale` times the sum of its constituents' masses (`mass_of_id`), its
    /// inertia `mass_scale` times that of its constituents at their sites.
    pub(crate) fn from_set(
        set: BodySet<S>,
        periodic_box: &PeriodicBox<S>,
        particle_count: usize,
        mass_of_id: impl Fn(u32) -> f64,
        mass_scale: f64,
        coupling: Coupling,
        interact_within: bool,
    ) -> Result<Self, Error> {
        let n = set.bodies.len();
        let mut bodies = Self {
            shape: Vec::with_capacity(n),
            positions: Vec::with_capacity(n),
            velocities: Vec::with_capacity(n),
            orientations: Vec::with_capacity(n),
            angular_momenta: Vec::with_capacity(n),
            forces: vec![S::zero(); n],
            torques: vec![S::Angular::default(); n],
            masses: Vec::with_capacity(n),
            inertia: Vec::with_capacity(n),
            first: vec![0],
            constituents: Vec::with_capacity(set.constituent_count()),
            body_of: vec![NO_BODY; if n == 0 { 0 } else { particle_count }],
            owner: Vec::with_capacity(set.constituent_count()),
            links: Vec::new(),
            wrenches: vec![[0; WRENCH_WORDS]; n],
            coupling,
            mass_scale,
            interact_within,
            shapes: Vec::new(),
        };
        for (k, b) in set.bodies.into_iter().enumerate() {
            let shape = set.shapes.get(b.shape as usize).ok_or_else(|| {
                Error::Bodies(BodiesError::UnknownShape {
                    body: k,
                    shape: b.shape,
                    shapes: set.shapes.len(),
                })
            })?;
            if b.constituents.len() != shape.len() {
                return Err(Error::Bodies(BodiesError::SiteCount {
                    body: k,
                    constituents: b.constituents.len(),
                    sites: shape.len(),
                }));
            }
            if !periodic_box.contains(b.position)
                || !S::is_finite(b.velocity)
                || !S::angular_dot(b.angular_momentum, b.angular_momentum).is_finite()
            {
                return Err(Error::Bodies(BodiesError::InvalidState { body: k }));
            }
            let mut mass = None;
            for &id in &b.constituents {
                let owner = bodies.body_of.get_mut(id as usize).ok_or_else(|| {
                    Error::Bodies(BodiesError::UnknownParticle {
                        body: k,
                        id,
                        particles: particle_count,
                    })
                })?;
                if *owner != NO_BODY {
                    return Err(Error::Bodies(BodiesError::SharedParticle {
                        id,
                        first: *owner as usize,
                        second: k,
                    }));
                }
                *owner = k as u32;
                let m = mass_of_id(id);
                if mass.is_some_and(|first| first != m) {
                    return Err(Error::Bodies(BodiesError::UnequalMasses { body: k }));
                }
                mass = Some(m);
            }
            let m = mass.unwrap_or(1.0) * mass_scale;
            bodies.shape.push(b.shape);
            bodies.positions.push(b.position);
            bodies.velocities.push(b.velocity);
            bodies.orientations.push(b.orientation);
            bodies.angular_momenta.push(b.angular_momentum);
            bodies.masses.push(m * shape.len() as f64);
            bodies.inertia.push(shape.inertia(m));
            bodies.constituents.extend(&b.constituents);
            bodies.first.push(bodies.constituents.len() as u32);
            bodies.owner.resize(bodies.constituents.len(), k as u32);
        }
        let rest = Link {
            arm: S::zero(),
            extension: S::zero(),
            spring: S::zero(),
            fixed_spring: [0; 3],
        };
        bodies.links = vec![rest; bodies.constituents.len()];
        bodies.shapes = set.shapes;
        Ok(bodies)
    }

    /// The bodies as input again (in body order), for a checkpoint.
    pub(crate) fn to_set(&self) -> BodySet<S> {
        BodySet {
            shapes: self.shapes.clone(),
            bodies: (0..self.len())
                .map(|k| BodyState {
                    shape: self.shape[k],
                    position: self.positions[k],
                    orientation: self.orientations[k],
                    velocity: self.velocities[k],
                    angular_momentum: self.angular_momenta[k],
                    constituents: self.constituents(k).to_vec(),
                })
                .collect(),
        }
    }

    /// The number of bodies.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// How the bodies are driven.
    pub fn coupling(&self) -> Coupling {
        self.coupling
    }

    /// The bodies' masses and inertia as multiples of their constituents'.
    pub fn mass_scale(&self) -> f64 {
        self.mass_scale
    }

    /// Whether the constituents of one body interact with each other (the default, as eq 20
    /// sums over every `j != i`; their forces cancel in the body's sums but not on the
    /// constituents).
    pub fn interact_within(&self) -> bool {
        self.interact_within
    }

    /// The slots of every pair of constituents of one body, body by body.
    pub(crate) fn pairs_within<'a>(
        &'a self,
        slot_of: &'a [u32],
    ) -> impl Iterator<Item = (usize, usize)> + 'a {
        (0..self.len()).flat_map(move |k| {
            let ids = self.constituents(k);
            (0..ids.len()).flat_map(move |a| {
                (a + 1..ids.len()).map(move |b| {
                    (
                        slot_of[ids[a] as usize] as usize,
                        slot_of[ids[b] as usize] as usize,
                    )
                })
            })
        })
    }

    /// The shape of body `k`.
    pub fn shape(&self, k: usize) -> &BodyShape<S> {
        &self.shapes[self.shape[k] as usize]
    }

    /// The number of constituent particles of all bodies.
    pub fn constituent_count(&self) -> usize {
        self.constituents.len()
    }

    /// The ids of body `k`'s constituents, in the order of its shape's sites.
    pub fn constituents(&self, k: usize) -> &[u32] {
        &self.constituents[self.first[k] as usize..self.first[k + 1] as usize]
    }

    /// The body that particle `id` belongs to, if any.
    pub fn body_of(&self, id: u32) -> Option<usize> {
        match self.body_of.get(id as usize) {
            Some(&b) if b != NO_BODY => Some(b as usize),
            _ => None,
        }
    }

    /// Centres of mass, in the box.
    pub fn positions(&self) -> &[S::Vector] {
        &self.positions
    }

    /// Centre-of-mass velocities.
    pub fn velocities(&self) -> &[S::Vector] {
        &self.velocities
    }

    /// Orientations (shape frame to box frame).
    pub fn orientations(&self) -> &[S::Rotation] {
        &self.orientations
    }

    /// Angular momenta in the body frames.
    pub fn angular_momenta(&self) -> &[S::Angular] {
        &self.angular_momenta
    }

    /// The angular velocity of body `k` in the box frame.
    pub fn angular_velocity(&self, k: usize) -> S::Angular {
        let q = self.orientations[k];
        S::to_box_frame(
            q,
            S::angular_velocity_of(self.angular_momenta[k], self.inertia[k]),
        )
    }

    /// The force on each body from the last evaluation (eq 20 for [`Coupling::Paper`]).
    pub fn forces(&self) -> &[S::Vector] {
        &self.forces
    }

    /// The torque on each body about its centre, box frame (eq 21 for [`Coupling::Paper`]).
    pub fn torques(&self) -> &[S::Angular] {
        &self.torques
    }

    /// Body masses.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// Principal moments of inertia.
    pub fn inertia(&self) -> &[S::Inertia] {
        &self.inertia
    }

    /// The reference site of each constituent of body `k` in the box frame (not wrapped).
    pub fn sites(&self, k: usize) -> impl Iterator<Item = S::Vector> + '_ {
        let (r, q) = (self.positions[k], self.orientations[k]);
        self.shape(k)
            .sites()
            .iter()
            .map(move |&s| r + S::rotate(q, s))
    }

    /// The total momentum of the bodies, `sum M V`.
    pub fn momentum(&self) -> S::Vector {
        self.velocities
            .iter()
            .zip(&self.masses)
            .fold(S::zero(), |acc, (&v, &m)| acc + v * m)
    }

    /// The translational kinetic energy of body `k`, `M V^2 / 2`.
    pub fn translational_energy_of(&self, k: usize) -> f64 {
        let v = self.velocities[k];
        0.5 * self.masses[k] * S::dot(v, v)
    }

    /// The rotational kinetic energy of body `k`, `sum_axes L^2 / (2 I)`.
    pub fn rotational_energy_of(&self, k: usize) -> f64 {
        let l = self.angular_momenta[k];
        0.5 * S::angular_dot(l, S::angular_velocity_of(l, self.inertia[k]))
    }

    /// The translational kinetic energy of all bodies.
    pub fn translational_energy(&self) -> f64 {
        (0..self.len())
            .map(|k| self.translational_energy_of(k))
            .sum()
    }

    /// The rotational kinetic energy of all bodies.
    pub fn rotational_energy(&self) -> f64 {
        (0..self.len()).map(|k| self.rotational_energy_of(k)).sum()
    }

    /// The translational temperature of the bodies, `sum M |V - v_ref(R)|^2 / (d N_bodies)`,
    /// with `v_ref(R)` the velocity the motion of a body at `R` is measured against (the
    /// system's centre-of-mass velocity, plus the imposed flow in a sheared box). `None`
    /// without bodies.
    pub fn translational_temperature(&self, v_ref: impl Fn(S::Vector) -> S::Vector) -> Option<f64> {
        if self.is_empty() {
            return None;
        }
        let sum: f64 = self
            .velocities
            .iter()
            .zip(&self.positions)
            .zip(&self.masses)
            .map(|((&v, &r), &m)| {
                let peculiar = v - v_ref(r);
                m * S::dot(peculiar, peculiar)
            })
            .sum();
        Some(sum / (S::DIM * self.len()) as f64)
    }

    /// The rotational temperature, `2 E_rot / (d_rot N_bodies)` (`d_rot` = 1 in 2D, 3 in 3D).
    /// `None` without bodies.
    pub fn rotational_temperature(&self) -> Option<f64> {
        (!self.is_empty())
            .then(|| 2.0 * self.rotational_energy() / (S::ROTATIONAL_DIM * self.len()) as f64)
    }

    /// The first half of a velocity-Verlet step: half a kick with the forces and torques of the
    /// last evaluation, a drift of the centre, and the free rotation over `dt`. A centre that
    /// crosses a sheared boundary takes the velocity jump, as a particle does.
    pub(crate) fn first_half(&mut self, dt: f64, periodic_box: &PeriodicBox<S>) {
        self.kick(dt);
        for k in 0..self.len() {
            let (position, dv) =
                periodic_box.wrap_moving(self.positions[k] + self.velocities[k] * dt);
            self.positions[k] = position;
            if dv != 0.0 {
                self.velocities[k][0] += dv;
            }
            let (q, l) = S::free_rotation(
                self.orientations[k],
                self.angular_momenta[k],
                self.inertia[k],
                dt,
            );
            self.orientations[k] = q;
            self.angular_momenta[k] = l;
        }
    }

    /// The second half of a velocity-Verlet step: half a kick with the new forces and torques.
    pub(crate) fn second_half(&mut self, dt: f64) {
        self.kick(dt);
    }

    fn kick(&mut self, dt: f64) {
        let half = 0.5 * dt;
        for k in 0..self.len() {
            self.velocities[k] += self.forces[k] * (half / self.masses[k]);
            let torque = S::to_body_frame(self.orientations[k], self.torques[k]);
            self.angular_momenta[k] += torque * half;
        }
    }

    /// Sums each body's force and torque from its constituents in `taken` (`forces`, the pair
    /// forces of this evaluation, by slot) and adds each taken constituent's tether force to
    /// its force. Returns the tethers' virial when `VIRIAL`, in two parts, `[springs, links]`:
    /// the springs, `sum d (x) F_S` with `d = r_i - r_site`, and, with the reaction coupling
    /// only, the rigid body's own links from its sites to its centre, `sum (r_site - R) (x) F_S`
    /// (which carry the springs' forces to the body, and with them momentum across the colloid;
    /// with the paper's coupling the body carries no momentum of its own and the links are zero).
    ///
    /// The bodies' sums are in fixed point (the forces on the pair forces' grid, the torques on
    /// a grid of `2^-30`, the virial on the pair virial's), and each tether force is rounded to
    /// the force grid before it is applied: integer sums are exact in any order, so the parts
    /// that several sets of constituents (a decomposed run's ranks) contribute add up to the bits
    /// of one process ([`wrench_sums_mut`](Self::wrench_sums_mut), then
    /// [`store_wrenches`](Self::store_wrenches)), and the reaction coupling's exchange of
    /// momentum between a body and its constituents is exact.
    ///
    /// In three passes, so that the threads share the work: the tethers one by one (in parallel
    /// over the constituents), each body's sums (in parallel over the bodies), and the tether
    /// forces added to the particles' with the virial (on the calling thread: a scatter by
    /// slot, one addition per constituent).
    pub(crate) fn couple<B: Tether, const VIRIAL: bool>(
        &mut self,
        threads: &Threads,
        periodic_box: &PeriodicBox<S>,
        tether: &B,
        taken: Taken<'_>,
        positions: &[S::Vector],
        forces: &mut [S::Vector],
    ) -> [FixedTensor; 2] {
        let n = taken.len(self);
        // Out of `self` while they are written, so that the rest of it can be read.
        let mut links = std::mem::take(&mut self.links);
        let this = &*self;
        threads.chunks_for_each_of(&mut links[..n], LEAST_CONSTITUENTS, |start, links| {
            // Body by body, so that each body's rotation is set up once for its sites.
            let (mut i, end) = (start, start + links.len());
            while i < end {
                let k = this.owner[taken.get(this, i).1] as usize;
                let last = taken.range_of(this, k).end.min(end);
                let (centre, q) = (this.positions[k], this.orientations[k]);
                let (sites, first) = (this.shape(k).sites(), this.first[k] as usize);
                for (j, link) in (i..last).zip(&mut links[i - start..last - start]) {
                    let (slot, c) = taken.get(this, j);
                    let arm = S::rotate(q, sites[c - first]);
                    let from_site = positions[slot] - (centre + arm);
                    *link = Link::new(arm, from_site, periodic_box, tether);
                }
                i = last;
            }
        });
        self.links = links;
        let mut wrenches = std::mem::take(&mut self.wrenches);
        let this = &*self;
        let pair_forces = &*forces;
        threads.chunks_for_each_of(&mut wrenches, LEAST_BODIES, |first, wrenches| {
            for (k, wrench) in (first..).zip(wrenches) {
                *wrench = [0; WRENCH_WORDS];
                let (force, torque) = wrench.split_at_mut(3);
                for i in taken.range_of(this, k) {
                    let link = &this.links[i];
                    let torque_term = match this.coupling {
                        Coupling::Paper => {
                            let (slot, _) = taken.get(this, i);
                            let f = pair_forces[slot];
                            add_fixed(force, (0..S::DIM).map(|d| f[d]), FORCE_SCALE);
                            let arm =
                                periodic_box.minimum_image(positions[slot] - this.positions[k]);
                            S::cross(arm, f)
                        }
                        Coupling::Reaction => {
                            for (sum, &f) in force.iter_mut().zip(&link.fixed_spring) {
                                *sum = sum.wrapping_sub(f);
                            }
                            -S::cross(link.arm, link.spring)
                        }
                    };
                    add_fixed(torque, S::angular_components(torque_term), TORQUE_SCALE);
                }
            }
        });
        self.wrenches = wrenches;
        let mut virial = [FixedTensor::default(); 2];
        for (i, link) in self.links[..n].iter().enumerate() {
            forces[taken.get(self, i).0] += link.spring;
            if VIRIAL {
                virial[0].add::<S>(S::outer(link.extension, link.spring));
                if self.coupling == Coupling::Reaction {
                    virial[1].add::<S>(S::outer(link.arm, link.spring));
                }
            }
        }
        virial
    }

    /// Each body's force and torque in fixed point, from the last [`couple`](Self::couple),
    /// as integers: the parts to add up over the sets of constituents that make a body.
    pub(crate) fn wrench_sums_mut(&mut self) -> &mut [i64] {
        self.wrenches.as_flattened_mut()
    }

    /// Stores the bodies' forces and torques from their fixed-point sums.
    pub(crate) fn store_wrenches(&mut self) {
        for (k, w) in self.wrenches.iter().enumerate() {
            let unscale = |words: &[i64], scale: f64| -> [f64; 3] {
                std::array::from_fn(|d| words[d] as f64 / scale)
            };
            self.forces[k] = S::from_components(&unscale(&w[..3], FORCE_SCALE));
            self.torques[k] = S::angular_from_components(&unscale(&w[3..], TORQUE_SCALE));
        }
    }

    /// The tether energy `sum U(|r_i - r_site|^2)`.
    pub(crate) fn tether_energy<B: Tether>(
        &self,
        periodic_box: &PeriodicBox<S>,
        tether: &B,
        positions: &[S::Vector],
        slot_of: &[u32],
    ) -> f64 {
        self.extensions(periodic_box, positions, slot_of)
            .map(|d| tether.energy(S::dot(d, d)))
            .sum()
    }

    /// The squared extensions `|r_i - r_site|^2` of the first `count` tethers of the last
    /// coupling (`Taken::len` of its constituents): those of the step just taken.
    pub(crate) fn squared_extensions(&self, count: usize) -> impl Iterator<Item = f64> + '_ {
        self.links[..count]
            .iter()
            .map(|link| S::dot(link.extension, link.extension))
    }

    /// Each constituent's extension `r_i - r_site` (minimum image), body by body.
    pub(crate) fn extensions<'a>(
        &'a self,
        periodic_box: &'a PeriodicBox<S>,
        positions: &'a [S::Vector],
        slot_of: &'a [u32],
    ) -> impl Iterator<Item = S::Vector> + 'a {
        (0..self.len()).flat_map(move |k| {
            self.sites(k)
                .zip(self.constituents(k))
                .map(move |(site, &id)| {
                    periodic_box.minimum_image(positions[slot_of[id as usize] as usize] - site)
                })
        })
    }

    /// The first body whose state is not finite.
    pub(crate) fn first_non_finite(&self) -> Option<usize> {
        (0..self.len()).find(|&k| {
            !(S::is_finite(self.positions[k])
                && S::is_finite(self.velocities[k])
                && S::angular_dot(self.angular_momenta[k], self.angular_momenta[k]).is_finite())
        })
    }

    /// Restores the forces and torques of a checkpoint.
    pub(crate) fn restore_forces(
        &mut self,
        forces: &[S::Vector],
        torques: &[S::Angular],
    ) -> Result<(), Error> {
        if forces.len() != self.len() || torques.len() != self.len() {
            return Err(Error::Bodies(BodiesError::ForceCount {
                forces: forces.len(),
                torques: torques.len(),
                bodies: self.len(),
            }));
        }
        self.forces.copy_from_slice(forces);
        self.torques.copy_from_slice(torques);
        Ok(())
    }
}
