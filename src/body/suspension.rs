//! Building a suspension: colloids of one shape among solvent particles (section 5 of the
//! paper).
//!
//! See [`Suspension`] for what is drawn how.

use crate::body::{BodySet, BodyShape, BodyState};
use crate::boundary::PeriodicBox;
use crate::error::{Error, positive};
use crate::params::{mean_spacing, volume_fraction};
use crate::particles::ParticleSet;
use crate::space::Space;
use rand::SeedableRng;
use rand::distr::{Distribution, StandardUniform};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// How many centres in a row random insertion may refuse before it gives up.
const INSERTION_ATTEMPTS: usize = 10_000;

/// Where the colloids' centres go.
///
/// ```
/// use dpd::body::Placement;
/// // The default: random centres at least 2 r + d_bar apart.
/// assert_eq!(Placement::default(), Placement::Random { min_distance: None });
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Placement {
    /// Centres uniformly at random (random sequential insertion), each at least `min_distance`
    /// (DPD length units, periodic minimum image) from every other.
    ///
    /// The default, `None`, is `2 r + d_bar`: the colloid diameter (`r` =
    /// [`BodyShape::radius`]) plus one mean solvent spacing `d_bar = n^(-1/d)`
    /// ([`mean_spacing`]), so that at least one solvent particle's room separates the rims of
    /// any two colloids and none starts pressed against another with no solvent between them.
    /// A given distance must be at least the diameter `2 r`, where colloids would overlap.
    ///
    /// Random insertion cannot fill the box beyond its jamming limit (an area fraction of the
    /// exclusion discs of about 0.55 in 2D, 0.38 in 3D) and slows well before it: when
    /// 10 000 draws in a row find no room, the build fails and names [`Placement::Lattice`].
    Random {
        /// The smallest centre distance; `None` for `2 r + d_bar`.
        min_distance: Option<f64>,
    },
    /// Centres on the lattice that keeps them farthest apart, with random orientations.
    ///
    /// In 2D the lattice is square or centred rectangular (hexagonal when the box's aspect
    /// allows), in 3D simple cubic, body-centred or face-centred cubic, with whole numbers of
    /// cells along every edge so that it is periodic with the box. Of all such lattices with at
    /// least `K` sites, the one with the largest nearest-neighbour distance is taken (on a
    /// tie, the one with fewest sites); when it has more than `K` sites, `K` of them spread
    /// evenly through it are used. The whole lattice is shifted by a random vector. The build
    /// fails if two colloids overlap even so.
    Lattice,
}

impl Default for Placement {
    fn default() -> Self {
        Placement::Random { min_distance: None }
    }
}

/// A suspension ready to simulate: particles (constituents first, then solvent) and the bodies
/// the constituents belong to, made by [`Suspension::builder`].
///
/// All quantities are in DPD reduced units: lengths in the units of the box, the particle mass
/// `m = 1`, energies in the units of `kT`'s. A box of volume `V` (area in 2D) at number density
/// `n` holds `N = round(n V)` basic DPD particles. `K` colloids of `p` constituents each (the
/// [`BodyShape`]'s sites) take `K p` of them; the other `N - K p` are solvent. The volume
/// fraction is the number fraction of constituents (eq 23, [`volume_fraction`]),
/// `phi = K p / N`, so a requested `phi` is met to the nearest whole colloid,
/// `K = round(phi N / p)`.
///
/// - *Ids.* Body `k`'s constituents are the particles `k p .. (k + 1) p`, in the order of the
///   shape's sites, each exactly at its site (wrapped into the box); the solvent particles
///   follow, at uniformly random positions.
/// - *Centres.* [`Placement::Random`] draws centres uniformly, refusing one closer than a
///   minimum distance to those already placed (random sequential insertion), and fails when
///   the box is too full for that; [`Placement::Lattice`] puts them on the lattice that keeps
///   them farthest apart, for concentrated suspensions. Orientations are uniformly random.
/// - *Velocities.* Everything is drawn at temperature `kT` (Maxwell-Boltzmann): solvent
///   velocities with variance `kT / m` per component, each body's centre velocity with
///   variance `kT / M` (`M = p m`), each body-frame angular momentum component with variance
///   `I_k kT`; constituents move with their body, `v = V + w x (r - R)`. The mean velocity of
///   all particles is then taken from every particle and every body centre, so that the
///   particles' total momentum is zero and the constituents still move with their bodies.
///
/// [`check_overlaps`] checks any set of bodies for overlapping colloids.
///
/// ```
/// use dpd::body::{BodyShape, Placement, Suspension};
/// use dpd::boundary::PeriodicBox;
/// use dpd::space::D2;
/// // The paper's 2D suspension: 4-constituent discs at n = 9 in a 20 x 20 box, phi = 0.3.
/// let b = PeriodicBox::<D2>::cubic(20.0)?;
/// let disc = BodyShape::<D2>::paper_disc(4, 9.0)?;
/// let suspension = Suspension::builder(b, disc, 9.0)
///     .volume_fraction(0.3)
///     .placement(Placement::Lattice)
///     .seed(1)
///     .build()?;
/// assert_eq!(suspension.particles.len(), 3600);
/// assert_eq!(suspension.colloids, 270);
/// assert_eq!(suspension.volume_fraction, 0.3);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// Body `k`'s constituents are particles `4 k .. 4 k + 4` for 4-site discs:
///
/// ```
/// use dpd::body::{BodyShape, Suspension};
/// use dpd::boundary::PeriodicBox;
/// use dpd::space::D2;
/// let b = PeriodicBox::<D2>::cubic(10.0)?;
/// let s = Suspension::builder(b, BodyShape::<D2>::paper_disc(4, 9.0)?, 9.0)
///     .colloids(20)
///     .build()?;
/// assert_eq!(s.bodies.bodies.len(), 20);
/// assert_eq!(s.bodies.bodies[3].constituents, [12, 13, 14, 15]);
/// assert_eq!(s.volume_fraction, 80.0 / 900.0);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Suspension<S: Space> {
    /// All `N = round(n V)` particles, of unit mass and species 0: the constituents of body
    /// `k` are ids `k p .. (k + 1) p`, the solvent ids `K p .. N`.
    pub particles: ParticleSet<S>,
    /// The colloids: one shape, and a body per colloid.
    pub bodies: BodySet<S>,
    /// The volume fraction reached, `K p / N` (eq 23, dimensionless).
    pub volume_fraction: f64,
    /// The number of colloids `K`.
    pub colloids: usize,
}

impl<S: Space> Suspension<S> {
    /// A builder for a suspension of colloids of shape `shape` in `periodic_box` at a total
    /// number density `density` (particles per unit volume, constituents included).
    ///
    /// Set the amount of colloids with [`colloids`](SuspensionBuilder::colloids) or
    /// [`volume_fraction`](SuspensionBuilder::volume_fraction); everything else has a default.
    ///
    /// ```
    /// use dpd::body::{BodyShape, Suspension};
    /// use dpd::boundary::PeriodicBox;
    /// use dpd::space::D3;
    /// let b = PeriodicBox::<D3>::cubic(6.0)?;
    /// let cube = BodyShape::<D3>::cube(0.3, false)?;
    /// let s = Suspension::builder(b, cube, 3.0).volume_fraction(0.1).build()?;
    /// assert_eq!(s.particles.len(), 648);
    /// assert_eq!(s.colloids, 8); // round(0.1 * 648 / 8)
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn builder(
        periodic_box: PeriodicBox<S>,
        shape: BodyShape<S>,
        density: f64,
    ) -> SuspensionBuilder<S> {
        SuspensionBuilder {
            periodic_box,
            shape,
            density,
            amount: None,
            placement: Placement::default(),
            kt: 1.0,
            seed: 0,
            cutoff: None,
        }
    }
}

/// How many colloids were asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Amount {
    Colloids(usize),
    VolumeFraction(f64),
}

/// The settings of a [`Suspension`], checked by [`build`](Self::build).
///
/// ```
/// use dpd::body::{BodyShape, Placement, Suspension};
/// use dpd::boundary::PeriodicBox;
/// use dpd::space::D2;
/// let b = PeriodicBox::<D2>::cubic(10.0)?;
/// let builder = Suspension::builder(b, BodyShape::<D2>::paper_disc(4, 9.0)?, 9.0)
///     .colloids(10)
///     .placement(Placement::Random { min_distance: Some(1.0) })
///     .temperature(0.5)
///     .seed(42);
/// assert_eq!(builder.clone().build()?, builder.build()?); // reproducible
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone)]
#[must_use = "a builder does nothing until `build` is called"]
pub struct SuspensionBuilder<S: Space> {
    periodic_box: PeriodicBox<S>,
    shape: BodyShape<S>,
    density: f64,
    amount: Option<Amount>,
    placement: Placement,
    kt: f64,
    seed: u64,
    cutoff: Option<f64>,
}

impl<S: Space> SuspensionBuilder<S> {
    /// Asks for exactly `colloids` colloids (0 for pure solvent). Replaces an earlier
    /// [`volume_fraction`](Self::volume_fraction).
    ///
    /// ```
    /// use dpd::body::{BodyShape, Suspension};
    /// use dpd::boundary::PeriodicBox;
    /// use dpd::space::D2;
    /// let b = PeriodicBox::<D2>::cubic(10.0)?;
    /// let s = Suspension::builder(b, BodyShape::<D2>::paper_disc(4, 9.0)?, 9.0)
    ///     .colloids(0)
    ///     .build()?;
    /// assert_eq!((s.colloids, s.volume_fraction), (0, 0.0));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn colloids(mut self, colloids: usize) -> Self {
        self.amount = Some(Amount::Colloids(colloids));
        self
    }

    /// Asks for the volume fraction `phi` of eq 23 (in `[0, 1)`), met to the nearest whole
    /// colloid: `K = round(phi N / p)`; [`Suspension::volume_fraction`] is the one reached.
    /// Replaces an earlier [`colloids`](Self::colloids).
    ///
    /// ```
    /// use dpd::body::{BodyShape, Suspension};
    /// use dpd::boundary::PeriodicBox;
    /// use dpd::space::D2;
    /// let b = PeriodicBox::<D2>::cubic(10.0)?; // 900 particles at n = 9
    /// let s = Suspension::builder(b, BodyShape::<D2>::paper_disc(4, 9.0)?, 9.0)
    ///     .volume_fraction(0.101)
    ///     .build()?;
    /// assert_eq!(s.colloids, 23); // round(0.101 * 900 / 4) = round(22.7)
    /// assert_eq!(s.volume_fraction, 92.0 / 900.0);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn volume_fraction(mut self, phi: f64) -> Self {
        self.amount = Some(Amount::VolumeFraction(phi));
        self
    }

    /// Where the centres go; [`Placement::Random`] with the default distance unless set.
    ///
    /// ```
    /// use dpd::body::{BodyShape, Placement, Suspension};
    /// use dpd::boundary::PeriodicBox;
    /// use dpd::space::D2;
    /// let b = PeriodicBox::<D2>::cubic(10.0)?;
    /// let s = Suspension::builder(b, BodyShape::<D2>::paper_disc(4, 9.0)?, 9.0)
    ///     .volume_fraction(0.8)
    ///     .placement(Placement::Lattice)
    ///     .build()?;
    /// assert_eq!(s.colloids, 180);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn placement(mut self, placement: Placement) -> Self {
        self.placement = placement;
        self
    }

    /// The temperature `kT` the velocities are drawn at (energy units; default 1).
    ///
    /// ```
    /// use dpd::body::{BodyShape, Suspension};
    /// use dpd::boundary::PeriodicBox;
    /// use dpd::space::D2;
    /// let b = PeriodicBox::<D2>::cubic(10.0)?;
    /// let s = Suspension::builder(b, BodyShape::<D2>::paper_disc(4, 9.0)?, 9.0)
    ///     .colloids(10)
    ///     .temperature(0.25)
    ///     .build()?;
    /// // The 860 solvent particles follow the 40 constituents.
    /// let v2: f64 = s.particles.velocities[40..].iter().map(|v| v.length_squared()).sum();
    /// assert!((v2 / (2.0 * 860.0) - 0.25).abs() < 0.05);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn temperature(mut self, kt: f64) -> Self {
        self.kt = kt;
        self
    }

    /// The seed of every random draw (default 0): equal settings and seeds give equal
    /// suspensions.
    ///
    /// ```
    /// use dpd::body::{BodyShape, Suspension};
    /// use dpd::boundary::PeriodicBox;
    /// use dpd::space::D2;
    /// let b = PeriodicBox::<D2>::cubic(10.0)?;
    /// let builder = Suspension::builder(b, BodyShape::<D2>::paper_disc(4, 9.0)?, 9.0).colloids(5);
    /// assert_ne!(builder.clone().seed(1).build()?, builder.seed(2).build()?);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The interaction cutoff `r_c` the suspension will be simulated with (length units), for
    /// the size check of [`build`](Self::build): a colloid's diameter plus `r_c` must not
    /// exceed half the shortest box edge. Without it the check takes `r_c = 0`.
    ///
    /// ```
    /// use dpd::body::{BodyShape, Suspension};
    /// use dpd::boundary::PeriodicBox;
    /// use dpd::space::D2;
    /// use dpd::Error;
    /// let b = PeriodicBox::<D2>::cubic(5.0)?;
    /// let big = BodyShape::<D2>::disc(7, 0.8)?;
    /// let builder = Suspension::builder(b, big, 3.0).colloids(1);
    /// assert!(builder.clone().build().is_ok()); // diameter 1.6 <= 2.5
    /// let err = builder.cutoff(1.0).build().unwrap_err(); // 1.6 + 1 > 2.5
    /// assert!(matches!(err, Error::ColloidTooLarge { .. }));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn cutoff(mut self, cutoff: f64) -> Self {
        self.cutoff = Some(cutoff);
        self
    }

    /// Checks the settings and builds the suspension.
    ///
    /// ```
    /// use dpd::body::{BodyShape, Suspension};
    /// use dpd::boundary::PeriodicBox;
    /// use dpd::space::D2;
    /// use dpd::Error;
    /// let b = PeriodicBox::<D2>::cubic(10.0)?;
    /// let disc = BodyShape::<D2>::paper_disc(4, 9.0)?;
    /// let err = Suspension::builder(b, disc, 9.0).volume_fraction(1.0).build().unwrap_err();
    /// assert!(matches!(err, Error::Suspension(_)));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// Nothing is built when
    /// - [`Error::NotPositive`]: the density, `kT`, the cutoff or a given minimum distance is
    ///   not positive and finite;
    /// - [`Error::Missing`]: neither a colloid count nor a volume fraction was set;
    /// - [`Error::ParticleCount`]: the box holds fewer than 2 particles (or more than
    ///   `u32::MAX`) at this density;
    /// - [`Error::Suspension`]: the volume fraction is outside `[0, 1)` or positive but rounds
    ///   to no colloid; the colloids need all the particles or more, leaving no solvent; a
    ///   given minimum distance is below the colloid diameter; random insertion finds no room
    ///   (use [`Placement::Lattice`]); or even the lattice leaves colloids overlapping;
    /// - [`Error::ColloidTooLarge`]: with at least one colloid, its diameter `2 r` plus the
    ///   cutoff exceeds half the shortest box edge.
    pub fn build(self) -> Result<Suspension<S>, Error> {
        let density = positive("number density n", self.density)?;
        let kt = positive("temperature kT", self.kt)?;
        let cutoff = self
            .cutoff
            .map_or(Ok(0.0), |rc| positive("cutoff r_c", rc))?;
        let min_distance = match self.placement {
            Placement::Random {
                min_distance: Some(d),
            } => Some(positive("minimum centre distance", d)?),
            _ => None,
        };
        let amount = self
            .amount
            .ok_or(Error::Missing("colloid count or volume fraction"))?;
        let count = (density * self.periodic_box.volume()).round();
        if !(2.0..=f64::from(u32::MAX)).contains(&count) {
            return Err(Error::ParticleCount(count as usize));
        }
        let total = count as usize;
        let p = self.shape.len();
        let colloids = match amount {
            Amount::Colloids(k) => k,
            Amount::VolumeFraction(phi) => {
                if !(0.0..1.0).contains(&phi) {
                    return Err(Error::Suspension(format!(
                        "the volume fraction phi = {phi} must lie in [0, 1)"
                    )));
                }
                let k = (phi * total as f64 / p as f64).round() as usize;
                if k == 0 && phi > 0.0 {
                    return Err(Error::Suspension(format!(
                        "a volume fraction of {phi} rounds to zero colloids of {p} particles among \
                         {total}: the smallest positive volume fraction in this box is one \
                         colloid's, {}; ask for more, or for a larger box or density",
                        p as f64 / total as f64
                    )));
                }
                k
            }
        };
        let constituents = colloids.saturating_mul(p);
        if constituents >= total {
            return Err(Error::Suspension(format!(
                "{colloids} colloids of {p} particles need {constituents} of the {total} particles \
                 the box holds at density {density}, leaving no solvent; at most {} colloids fit",
                (total - 1) / p
            )));
        }
        let diameter = 2.0 * self.shape.radius();
        if colloids > 0 {
            check_colloid_size(&self.periodic_box, self.shape.radius(), cutoff)?;
        }
        let b = &self.periodic_box;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
        let centres = match self.placement {
            Placement::Random { .. } => {
                let min_distance = match min_distance {
                    Some(d) if d < diameter => {
                        return Err(Error::Suspension(format!(
                            "the minimum centre distance {d} is less than the colloid diameter \
                             {diameter}: colloids could overlap"
                        )));
                    }
                    Some(d) => d,
                    None => diameter + mean_spacing::<S>(density)?,
                };
                random_centres(b, colloids, min_distance, &mut rng)?
            }
            Placement::Lattice => lattice_centres(b, colloids, &mut rng),
        };

        // The bodies: orientation, centre velocity and angular momentum at kT.
        let mass = p as f64;
        let inertia = self.shape.inertia(1.0);
        let bodies = centres
            .into_iter()
            .enumerate()
            .map(|(k, position)| BodyState {
                shape: 0,
                position,
                orientation: S::rotation_from_normals([(); 4].map(|_| normal(&mut rng))),
                velocity: normal_vector::<S>(&mut rng) * (kt / mass).sqrt(),
                angular_momentum: thermal_angular_momentum::<S>(inertia, kt, &mut rng),
                constituents: (k * p..(k + 1) * p).map(|id| id as u32).collect(),
            })
            .collect();
        let mut set = BodySet {
            shapes: vec![self.shape],
            bodies,
        };
        if matches!(self.placement, Placement::Lattice) {
            check_overlaps(b, &set).map_err(|e| match e {
                Error::Overlap {
                    first,
                    second,
                    distance,
                    minimum,
                } => Error::Suspension(format!(
                    "{colloids} colloids of diameter {minimum} do not fit in this box: on the \
                     lattice that keeps them farthest apart, colloids {first} and {second} are \
                     {distance} apart"
                )),
                other => other,
            })?;
        }

        // The particles: constituents at their sites, moving with their bodies, then solvent.
        let mut positions = Vec::with_capacity(total);
        let mut velocities = Vec::with_capacity(total);
        positions.extend(set.site_positions(b).map(|(_, r)| r));
        let shape = &set.shapes[0];
        for body in &set.bodies {
            let q = body.orientation;
            let omega = S::to_box_frame(q, S::angular_velocity_of(body.angular_momentum, inertia));
            velocities.extend(
                shape
                    .sites()
                    .iter()
                    .map(|&s| body.velocity + S::angular_cross(omega, S::rotate(q, s))),
            );
        }
        let edges = b.edges();
        for _ in constituents..total {
            let mut r = S::zero();
            for axis in 0..S::DIM {
                let u: f64 = StandardUniform.sample(&mut rng);
                r[axis] = u * edges[axis];
            }
            positions.push(b.wrap(r));
            velocities.push(normal_vector::<S>(&mut rng) * kt.sqrt());
        }
        let mean = velocities.iter().fold(S::zero(), |acc, &v| acc + v) * (1.0 / total as f64);
        velocities.iter_mut().for_each(|v| *v -= mean);
        set.bodies.iter_mut().for_each(|body| body.velocity -= mean);

        Ok(Suspension {
            particles: ParticleSet {
                positions,
                velocities,
                species: vec![0; total],
            },
            bodies: set,
            volume_fraction: volume_fraction(constituents, total - constituents)?,
            colloids,
        })
    }
}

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
    let radii = bodies
        .bodies
        .iter()
        .enumerate()
        .map(|(k, body)| {
            bodies
                .shapes
                .get(body.shape as usize)
                .map(BodyShape::radius)
                .ok_or_else(|| {
                    Error::Bodies(format!(
                        "body {k} has shape {}, but there are {} shapes",
                        body.shape,
                        bodies.shapes.len()
                    ))
                })
        })
        .collect::<Result<Vec<f64>, Error>>()?;
    let reach = 2.0 * radii.iter().copied().fold(0.0, f64::max);
    let mut grid = CentreGrid::new(periodic_box, reach, radii.len());
    for (second, body) in bodies.bodies.iter().enumerate() {
        let position = periodic_box.wrap(body.position);
        if let Some((first, distance, minimum)) =
            grid.first_closer(position, |j| radii[j] + radii[second])
        {
            return Err(Error::Overlap {
                first,
                second,
                distance,
                minimum,
            });
        }
        grid.insert(position);
    }
    Ok(())
}

/// `count` centres uniformly at random in the box, each at least `min_distance` from the
/// others (random sequential insertion).
fn random_centres<S: Space>(
    periodic_box: &PeriodicBox<S>,
    count: usize,
    min_distance: f64,
    rng: &mut Xoshiro256PlusPlus,
) -> Result<Vec<S::Vector>, Error> {
    let mut grid = CentreGrid::new(periodic_box, min_distance, count);
    let edges = periodic_box.edges();
    while grid.centres.len() < count {
        let mut attempts = 0;
        loop {
            let mut r = S::zero();
            for axis in 0..S::DIM {
                let u: f64 = StandardUniform.sample(rng);
                r[axis] = u * edges[axis];
            }
            let r = periodic_box.wrap(r);
            if grid.first_closer(r, |_| min_distance).is_none() {
                grid.insert(r);
                break;
            }
            attempts += 1;
            if attempts == INSERTION_ATTEMPTS {
                return Err(Error::Suspension(format!(
                    "random insertion placed {} of {count} colloids at least {min_distance} apart, \
                     then found no room in {INSERTION_ATTEMPTS} draws in a row; use \
                     Placement::Lattice for a suspension this concentrated (or a smaller \
                     minimum distance)",
                    grid.centres.len()
                )));
            }
        }
    }
    Ok(grid.centres)
}

/// The unit cells of the lattices [`Placement::Lattice`] chooses from: sites in cell
/// coordinates, in 2D (square, centred rectangular) and 3D (simple, body-centred and
/// face-centred cubic).
const LATTICES_2D: [&[[f64; 3]]; 2] = [&[[0.0; 3]], &[[0.0; 3], [0.5, 0.5, 0.0]]];
const LATTICES_3D: [&[[f64; 3]]; 3] = [
    &[[0.0; 3]],
    &[[0.0; 3], [0.5; 3]],
    &[[0.0; 3], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]],
];

/// `count` centres on the periodic lattice with the largest nearest-neighbour distance (see
/// [`Placement::Lattice`]).
fn lattice_centres<S: Space>(
    periodic_box: &PeriodicBox<S>,
    count: usize,
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<S::Vector> {
    if count == 0 {
        return Vec::new();
    }
    let edges = periodic_box.edges();
    let lattices: &[&'static [[f64; 3]]] = if S::DIM == 2 {
        &LATTICES_2D
    } else {
        &LATTICES_3D
    };
    let mut best: Option<LatticeChoice> = None;
    for &basis in lattices {
        let cells = count.div_ceil(basis.len());
        let mut consider = |counts: [usize; 3]| {
            let candidate = LatticeChoice {
                nearest: nearest_distance::<S>(edges, basis, counts),
                sites: basis.len() * counts.iter().product::<usize>(),
                basis,
                counts,
            };
            if best.as_ref().is_none_or(|b| candidate.is_better_than(b)) {
                best = Some(candidate);
            }
        };
        // For the cell counts along all but the last axis, the fewest along the last that give
        // enough sites: more would only bring sites closer.
        for nx in 1..=cells {
            let rest = cells.div_ceil(nx);
            if S::DIM == 2 {
                consider([nx, rest, 1]);
            } else {
                for ny in 1..=rest {
                    consider([nx, ny, rest.div_ceil(ny)]);
                }
            }
        }
    }
    let LatticeChoice {
        sites,
        basis,
        counts,
        ..
    } = best.expect("at least one lattice was considered");
    let mut shift = S::zero();
    for axis in 0..S::DIM {
        let u: f64 = StandardUniform.sample(rng);
        shift[axis] = u * edges[axis];
    }
    // Sites numbered cell by cell (x fastest), the basis within a cell; `count` of them evenly
    // spread through that numbering.
    (0..count)
        .map(|i| {
            let site = (i as u128 * sites as u128 / count as u128) as usize;
            let (mut cell, b) = (site / basis.len(), site % basis.len());
            let mut r = S::zero();
            for axis in 0..S::DIM {
                let c = cell % counts[axis];
                cell /= counts[axis];
                r[axis] = (c as f64 + basis[b][axis]) / counts[axis] as f64 * edges[axis];
            }
            periodic_box.wrap(r + shift)
        })
        .collect()
}

/// A periodic lattice that [`Placement::Lattice`] considers.
struct LatticeChoice {
    /// The nearest-neighbour distance.
    nearest: f64,
    /// The number of sites.
    sites: usize,
    /// The sites of a unit cell, in cell coordinates.
    basis: &'static [[f64; 3]],
    /// The number of cells along each axis.
    counts: [usize; 3],
}

impl LatticeChoice {
    /// Sites farther apart (to round-off), or as far apart and fewer.
    fn is_better_than(&self, other: &Self) -> bool {
        let (d, e) = (self.nearest, other.nearest);
        d > e * (1.0 + 1e-12) || (d >= e * (1.0 - 1e-12) && self.sites < other.sites)
    }
}

/// The nearest-neighbour distance of the periodic lattice with `counts` cells of `basis` along
/// the edges `edges` (infinite for a lattice of one site).
fn nearest_distance<S: Space>(edges: S::Vector, basis: &[[f64; 3]], counts: [usize; 3]) -> f64 {
    let cell: [f64; 3] = std::array::from_fn(|a| {
        if a < S::DIM {
            edges[a] / counts[a] as f64
        } else {
            0.0
        }
    });
    let offsets = |a: usize| if a < S::DIM { -1..=1 } else { 0..=0 };
    let mut nearest = f64::INFINITY;
    for (i, bi) in basis.iter().enumerate() {
        for (j, bj) in basis.iter().enumerate() {
            for ox in offsets(0) {
                for oy in offsets(1) {
                    for oz in offsets(2) {
                        let o = [ox, oy, oz];
                        // Site j of the cell `o` away is site i itself (an image of it) when
                        // `o` is a whole number of periods along every axis.
                        if i == j && (0..3).all(|a| o[a] % counts[a] as i64 == 0) {
                            continue;
                        }
                        let d2: f64 = (0..3)
                            .map(|a| ((bj[a] - bi[a] + o[a] as f64) * cell[a]).powi(2))
                            .sum();
                        nearest = nearest.min(d2);
                    }
                }
            }
        }
    }
    nearest.sqrt()
}

/// Centres sorted into a periodic grid of cells at least `reach` wide, to find those within
/// `reach` of a point among the 3^d cells around it.
struct CentreGrid<'a, S: Space> {
    periodic_box: &'a PeriodicBox<S>,
    counts: [usize; 3],
    cells: Vec<Vec<u32>>,
    centres: Vec<S::Vector>,
}

impl<'a, S: Space> CentreGrid<'a, S> {
    /// A grid for about `expected` centres: cells at least `reach` wide, and wide enough that
    /// there are no more cells than centres (so that it takes memory and time linear in them
    /// however small `reach` is).
    fn new(periodic_box: &'a PeriodicBox<S>, reach: f64, expected: usize) -> Self {
        let edges = periodic_box.edges();
        let spread = (periodic_box.volume() / expected.max(1) as f64).powf(1.0 / S::DIM as f64);
        let width = reach.max(spread);
        let counts: [usize; 3] = std::array::from_fn(|a| {
            if a < S::DIM {
                ((edges[a] / width).floor() as usize).max(1)
            } else {
                1
            }
        });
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
    fn insert(&mut self, r: S::Vector) {
        let cell = self.index(self.coordinates(r));
        self.cells[cell].push(self.centres.len() as u32);
        self.centres.push(r);
    }

    /// The lowest-numbered centre `j` closer to `r` than `minimum(j)` (at most `reach`), with
    /// its distance and minimum.
    fn first_closer(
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

/// A standard normal variate.
fn normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    StandardNormal.sample(rng)
}

/// A vector of independent standard normal components.
fn normal_vector<S: Space>(rng: &mut Xoshiro256PlusPlus) -> S::Vector {
    let mut v = S::zero();
    for axis in 0..S::DIM {
        v[axis] = normal(rng);
    }
    v
}

/// A body-frame angular momentum at temperature `kt`: about each principal axis `k`, Gaussian
/// with variance `I_k kT` (the rotational Maxwell-Boltzmann distribution).
fn thermal_angular_momentum<S: Space>(
    inertia: S::Inertia,
    kt: f64,
    rng: &mut Xoshiro256PlusPlus,
) -> S::Angular {
    let mut l = S::Angular::default();
    for k in 0..S::ROTATIONAL_DIM {
        let axis = principal_axis::<S>(k);
        // axis . (axis / I) = 1 / I_k for the unit angular quantity along axis k.
        let moment = 1.0 / S::angular_dot(axis, S::angular_velocity_of(axis, inertia));
        l += axis * (normal(rng) * (moment * kt).sqrt());
    }
    l
}

/// The unit angular quantity about body axis `k`: `e_(k+d-2) x e_(k+d-1)` (indices mod `d`),
/// which is `+1` in 2D and `e_k` in 3D.
fn principal_axis<S: Space>(k: usize) -> S::Angular {
    let unit = |a: usize| {
        let mut v = S::zero();
        v[a % S::DIM] = 1.0;
        v
    };
    S::cross(unit(k + S::DIM - 2), unit(k + S::DIM - 1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{D2, D3};
    use glam::{DVec2, DVec3};

    /// The paper's 2D system: 4-constituent discs at n = 9 in a 20 x 20 box (N = 3600).
    fn paper_builder() -> SuspensionBuilder<D2> {
        let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
        Suspension::builder(b, BodyShape::paper_disc(4, 9.0).unwrap(), 9.0)
    }

    /// Cubes of 8 sites at 0.25 d_bar in a 10^3 box at n = 3 (N = 3000).
    fn cube_builder() -> SuspensionBuilder<D3> {
        let b = PeriodicBox::<D3>::cubic(10.0).unwrap();
        let radius = 0.25 * mean_spacing::<D3>(3.0).unwrap();
        Suspension::builder(b, BodyShape::cube(radius, false).unwrap(), 3.0)
    }

    /// The smallest centre distance over all pairs, by brute force, and the pair.
    fn closest_pair<S: Space>(b: &PeriodicBox<S>, set: &BodySet<S>) -> (f64, usize, usize) {
        let mut closest = (f64::INFINITY, 0, 0);
        for (i, bi) in set.bodies.iter().enumerate() {
            for (j, bj) in set.bodies.iter().enumerate().skip(i + 1) {
                let d = b.minimum_image(bi.position - bj.position);
                let d = S::dot(d, d).sqrt();
                if d < closest.0 {
                    closest = (d, i, j);
                }
            }
        }
        closest
    }

    fn suspension_message(e: Error) -> String {
        match e {
            Error::Suspension(message) => message,
            other => panic!("expected Error::Suspension, got {other:?}"),
        }
    }

    /// Counts, ids and the layout of the particles, and the volume fraction of eq 23.
    fn check_layout<S: Space>(b: &PeriodicBox<S>, s: &Suspension<S>, total: usize) {
        let p = s.bodies.shapes[0].len();
        assert_eq!(s.particles.len(), total);
        assert_eq!(s.particles.velocities.len(), total);
        assert_eq!(s.particles.species, vec![0; total]);
        assert_eq!(s.bodies.shapes.len(), 1);
        assert_eq!(s.bodies.bodies.len(), s.colloids);
        for (k, body) in s.bodies.bodies.iter().enumerate() {
            assert_eq!(body.shape, 0);
            let ids: Vec<u32> = (k * p..(k + 1) * p).map(|id| id as u32).collect();
            assert_eq!(body.constituents, ids);
            assert!(b.contains(body.position));
        }
        assert!(s.particles.positions.iter().all(|&r| b.contains(r)));
        let nc = s.colloids * p;
        assert_eq!(
            s.volume_fraction,
            crate::params::volume_fraction(nc, total - nc).unwrap()
        );
        check_overlaps(b, &s.bodies).unwrap();
    }

    #[test]
    fn counts_ids_and_volume_fraction_in_2d_and_3d() {
        let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
        let s = paper_builder().volume_fraction(0.1).build().unwrap();
        assert_eq!(s.colloids, 90);
        check_layout(&b, &s, 3600);
        let s = paper_builder().colloids(7).build().unwrap();
        assert_eq!(s.colloids, 7);
        check_layout(&b, &s, 3600);
        let s = paper_builder().colloids(0).build().unwrap();
        check_layout(&b, &s, 3600);
        assert_eq!(s.volume_fraction, 0.0);
        let b = PeriodicBox::<D3>::cubic(10.0).unwrap();
        let s = cube_builder().volume_fraction(0.2).build().unwrap();
        assert_eq!(s.colloids, 75);
        check_layout(&b, &s, 3000);
    }

    #[test]
    fn volume_fraction_is_the_nearest_whole_colloid() {
        let (total, p) = (3600.0, 4.0);
        for phi in [0.0, 0.001, 0.0123, 0.05, 0.1234, 0.25, 0.3333, 0.5, 0.61] {
            let s = paper_builder()
                .volume_fraction(phi)
                .placement(Placement::Lattice)
                .build()
                .unwrap();
            let k = s.colloids as f64;
            assert_eq!(s.volume_fraction, k * p / total);
            let miss = |k: f64| (k * p / total - phi).abs();
            assert!(miss(k) <= miss(k + 1.0), "phi {phi}: K = {k}");
            assert!(k == 0.0 || miss(k) <= miss(k - 1.0), "phi {phi}: K = {k}");
        }
    }

    #[test]
    fn constituents_sit_at_their_sites_and_move_with_their_bodies() {
        fn check<S: Space>(b: &PeriodicBox<S>, s: &Suspension<S>) {
            let shape = &s.bodies.shapes[0];
            let inertia = shape.inertia(1.0);
            for (id, site) in s.bodies.site_positions(b) {
                // Bit for bit where the simulation puts the sites.
                assert_eq!(s.particles.positions[id as usize], site);
            }
            for body in &s.bodies.bodies {
                let q = body.orientation;
                let w = S::to_box_frame(q, S::angular_velocity_of(body.angular_momentum, inertia));
                for (&site, &id) in shape.sites().iter().zip(&body.constituents) {
                    let arm = S::rotate(q, site);
                    let r = b.wrap(body.position + arm);
                    assert_eq!(s.particles.positions[id as usize], r);
                    let v = body.velocity + S::angular_cross(w, arm);
                    let dv = s.particles.velocities[id as usize] - v;
                    assert!(S::dot(dv, dv).sqrt() <= 1e-12, "{dv:?}");
                }
            }
        }
        let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
        check(&b, &paper_builder().volume_fraction(0.2).build().unwrap());
        let b = PeriodicBox::<D3>::cubic(10.0).unwrap();
        check(&b, &cube_builder().volume_fraction(0.2).build().unwrap());
    }

    #[test]
    fn random_centres_keep_the_minimum_distance() {
        let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
        let disc = BodyShape::<D2>::paper_disc(4, 9.0).unwrap();
        let default = 2.0 * disc.radius() + 1.0 / 3.0;
        for (min_distance, phi) in [(None, 0.3), (Some(1.0), 0.2), (Some(0.17), 0.5)] {
            let s = paper_builder()
                .volume_fraction(phi)
                .placement(Placement::Random { min_distance })
                .seed(3)
                .build()
                .unwrap();
            let (closest, ..) = closest_pair(&b, &s.bodies);
            assert!(closest >= min_distance.unwrap_or(default), "{closest}");
        }
        let b = PeriodicBox::<D3>::cubic(10.0).unwrap();
        let s = cube_builder().volume_fraction(0.2).seed(4).build().unwrap();
        let r = s.bodies.shapes[0].radius();
        let (closest, ..) = closest_pair(&b, &s.bodies);
        assert!(closest >= 2.0 * r + mean_spacing::<D3>(3.0).unwrap());
    }

    #[test]
    fn lattice_reaches_phi_0_9_in_2d() {
        let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
        let s = paper_builder()
            .volume_fraction(0.9)
            .placement(Placement::Lattice)
            .seed(5)
            .build()
            .unwrap();
        assert_eq!(s.colloids, 810);
        assert_eq!(s.volume_fraction, 0.9);
        check_layout(&b, &s, 3600);
        // 810 = 27 x 15 centred rectangular cells, near hexagonal: centres 20/27 apart along
        // x (a square lattice of 29 x 28 would bring them to 20/29).
        let (closest, ..) = closest_pair(&b, &s.bodies);
        assert!((closest - 20.0 / 27.0).abs() < 1e-9, "{closest}");
    }

    #[test]
    fn cubes_at_phi_0_2_in_3d_on_a_lattice() {
        let b = PeriodicBox::<D3>::cubic(10.0).unwrap();
        let s = cube_builder()
            .volume_fraction(0.2)
            .placement(Placement::Lattice)
            .build()
            .unwrap();
        assert_eq!(s.colloids, 75);
        check_layout(&b, &s, 3000);
        // For 75 sites in 10^3 the bcc lattice of 4 x 4 x 3 cells (96 sites, nearest half a
        // body diagonal of a 2.5 x 2.5 x 3.33 cell, 2.43) beats sc 5 x 5 x 3 (2) and fcc
        // 3 x 3 x 3 (2.36); emptying 21 sites can only move centres apart.
        let (closest, ..) = closest_pair(&b, &s.bodies);
        let bcc = (2.5f64.powi(2) * 2.0 + (10.0f64 / 3.0).powi(2)).sqrt() / 2.0;
        assert!(closest >= bcc - 1e-12, "{closest} < {bcc}");
    }

    #[test]
    fn lattice_choice() {
        let edges = DVec3::splat(1.0);
        // fcc with 2^3 cells: nearest sqrt(2)/4; bcc sqrt(3)/4; sc 1/2.
        let fcc = nearest_distance::<D3>(edges, LATTICES_3D[2], [2, 2, 2]);
        assert!((fcc - 2f64.sqrt() / 4.0).abs() < 1e-15);
        let bcc = nearest_distance::<D3>(edges, LATTICES_3D[1], [2, 2, 2]);
        assert!((bcc - 3f64.sqrt() / 4.0).abs() < 1e-15);
        assert_eq!(
            nearest_distance::<D3>(edges, LATTICES_3D[0], [2, 2, 2]),
            0.5
        );
        assert_eq!(
            nearest_distance::<D3>(edges, LATTICES_3D[0], [1, 1, 1]),
            f64::INFINITY
        );
        // A box of 1 x 1: one site for one colloid; for 32 = 4 x 4 x 2 sites the fcc of
        // 2 x 2 x 2 cells (nearest 0.354) beats sc 4 x 4 x 2 (0.25) and bcc (4 x 2 x 2, 0.25).
        let b = PeriodicBox::<D3>::cubic(1.0).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        let one = lattice_centres(&b, 1, &mut rng);
        assert_eq!(one.len(), 1);
        let centres = lattice_centres(&b, 32, &mut rng);
        let set = BodySet {
            shapes: vec![BodyShape::<D3>::octahedron(0.17, false).unwrap()],
            bodies: centres
                .iter()
                .map(|&position| BodyState {
                    shape: 0,
                    position,
                    orientation: D3::identity_rotation(),
                    velocity: DVec3::ZERO,
                    angular_momentum: DVec3::ZERO,
                    constituents: vec![0; 6],
                })
                .collect(),
        };
        let (closest, ..) = closest_pair(&b, &set);
        assert!((closest - 2f64.sqrt() / 4.0).abs() < 1e-12, "{closest}");
        // 18 sites in a 1 x 1 square: centred rectangular 3 x 3 cells (a square lattice turned
        // by 45 degrees, nearest sqrt(2) / 6 = 0.236) beats square 5 x 4 (0.2) and centred
        // 4 x 3 (0.208); no site is left empty.
        let b = PeriodicBox::<D2>::cubic(1.0).unwrap();
        let centres = lattice_centres(&b, 18, &mut rng);
        let mut nearest = f64::INFINITY;
        for (i, &a) in centres.iter().enumerate() {
            for &c in &centres[i + 1..] {
                nearest = nearest.min(b.minimum_image(a - c).length());
            }
        }
        assert!((nearest - 2f64.sqrt() / 6.0).abs() < 1e-12, "{nearest}");
    }

    /// About 2000 colloids, at random and on a lattice, in 2D and 3D: the cell grids keep this
    /// quick.
    #[test]
    fn two_thousand_colloids() {
        let b = PeriodicBox::<D2>::cubic(40.0).unwrap();
        let builder = Suspension::builder(b, BodyShape::paper_disc(4, 9.0).unwrap(), 9.0)
            .volume_fraction(0.55);
        for placement in [Placement::default(), Placement::Lattice] {
            let s = builder.clone().placement(placement).build().unwrap();
            assert_eq!(s.colloids, 1980);
        }
        let b = PeriodicBox::<D3>::cubic(20.0).unwrap();
        let radius = 0.25 * mean_spacing::<D3>(3.0).unwrap();
        let builder = Suspension::builder(b, BodyShape::cube(radius, false).unwrap(), 3.0)
            .volume_fraction(0.67);
        for placement in [Placement::default(), Placement::Lattice] {
            let s = builder.clone().placement(placement).build().unwrap();
            assert_eq!(s.colloids, 2010);
            check_overlaps(&b, &s.bodies).unwrap();
        }
    }

    #[test]
    fn particle_momentum_is_zero() {
        let s = paper_builder().volume_fraction(0.3).build().unwrap();
        let p = s
            .particles
            .velocities
            .iter()
            .fold(DVec2::ZERO, |a, &v| a + v);
        assert!(p.length() < 1e-10, "{p}");
        let s = cube_builder().volume_fraction(0.2).build().unwrap();
        let p = s
            .particles
            .velocities
            .iter()
            .fold(DVec3::ZERO, |a, &v| a + v);
        assert!(p.length() < 1e-10, "{p}");
        // The bodies carry their constituents' momentum.
        let bodies = s
            .bodies
            .bodies
            .iter()
            .fold(DVec3::ZERO, |a, b| a + b.velocity * 8.0);
        let constituents = s.particles.velocities[..8 * s.colloids]
            .iter()
            .fold(DVec3::ZERO, |a, &v| a + v);
        assert!((bodies - constituents).length() < 1e-10);
    }

    #[test]
    fn reproducible_from_the_seed() {
        for placement in [Placement::default(), Placement::Lattice] {
            let builder = paper_builder().volume_fraction(0.2).placement(placement);
            let a = builder.clone().seed(11).build().unwrap();
            assert_eq!(a, builder.clone().seed(11).build().unwrap());
            assert_ne!(a, builder.seed(12).build().unwrap());
        }
        let a = cube_builder().colloids(30).seed(1).build().unwrap();
        assert_eq!(a, cube_builder().colloids(30).seed(1).build().unwrap());
    }

    /// The temperatures of the drawn velocities. Each is a mean of `f` independent squared
    /// Gaussians (chi-squared), so its relative standard deviation is `sqrt(2 / f)`; the
    /// tolerance is 4 of those (a fixed seed makes the test deterministic; 4 sigma leaves room
    /// for another seed or random-number stream). Removing the mean velocity changes each
    /// temperature by O(1/N), far below that.
    #[test]
    fn velocities_are_drawn_at_the_temperature() {
        fn check<S: Space>(s: &Suspension<S>, kt: f64) {
            let shape = &s.bodies.shapes[0];
            let (p, k) = (shape.len(), s.colloids);
            let inertia = shape.inertia(1.0);
            let within = |t: f64, dof: usize, what: &str| {
                let tolerance = 4.0 * (2.0 / dof as f64).sqrt();
                assert!(
                    (t / kt - 1.0).abs() < tolerance,
                    "{what}: {t} vs {kt} (tolerance {tolerance})"
                );
            };
            let solvent = &s.particles.velocities[k * p..];
            let dof = S::DIM * solvent.len();
            let t = solvent.iter().map(|&v| S::dot(v, v)).sum::<f64>() / dof as f64;
            within(t, dof, "solvent");
            let dof = S::DIM * k;
            let t = s
                .bodies
                .bodies
                .iter()
                .map(|b| p as f64 * S::dot(b.velocity, b.velocity))
                .sum::<f64>()
                / dof as f64;
            within(t, dof, "body translation");
            let dof = S::ROTATIONAL_DIM * k;
            let t = s
                .bodies
                .bodies
                .iter()
                .map(|b| {
                    let l = b.angular_momentum;
                    S::angular_dot(l, S::angular_velocity_of(l, inertia))
                })
                .sum::<f64>()
                / dof as f64;
            within(t, dof, "body rotation");
        }
        check(
            &paper_builder()
                .volume_fraction(0.5)
                .placement(Placement::Lattice)
                .temperature(0.25)
                .seed(21)
                .build()
                .unwrap(),
            0.25,
        );
        check(
            &cube_builder()
                .volume_fraction(0.3)
                .placement(Placement::Lattice)
                .seed(22)
                .build()
                .unwrap(),
            1.0,
        );
    }

    /// Each principal axis gets its own moment in 3D: for moments (0.5, 2, 8), the mean of
    /// `L_k^2 / I_k` is kT about every axis.
    #[test]
    fn angular_momentum_follows_each_principal_moment() {
        let inertia = DVec3::new(0.5, 2.0, 8.0);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let n = 20_000;
        let mut sum = DVec3::ZERO;
        for _ in 0..n {
            let l = thermal_angular_momentum::<D3>(inertia, 1.5, &mut rng);
            sum += l * l / inertia;
        }
        let t = sum / n as f64;
        // Relative standard deviation sqrt(2 / n) = 0.01; 4 of them.
        assert!((t / 1.5 - DVec3::ONE).abs().max_element() < 0.04, "{t}");
        assert_eq!(principal_axis::<D2>(0), 1.0);
        assert_eq!(principal_axis::<D3>(1), DVec3::Y);
    }

    #[test]
    fn errors() {
        // Parameters that must be positive.
        let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
        let disc = BodyShape::<D2>::paper_disc(4, 9.0).unwrap();
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = Suspension::builder(b, disc.clone(), bad)
                .colloids(1)
                .build()
                .unwrap_err();
            assert!(matches!(
                e,
                Error::NotPositive {
                    name: "number density n",
                    ..
                }
            ));
            let e = paper_builder().colloids(1).temperature(bad).build();
            assert!(matches!(
                e,
                Err(Error::NotPositive {
                    name: "temperature kT",
                    ..
                })
            ));
            let e = paper_builder().colloids(1).cutoff(bad).build();
            assert!(matches!(
                e,
                Err(Error::NotPositive {
                    name: "cutoff r_c",
                    ..
                })
            ));
            let e = paper_builder()
                .colloids(1)
                .placement(Placement::Random {
                    min_distance: Some(bad),
                })
                .build();
            assert!(matches!(
                e,
                Err(Error::NotPositive {
                    name: "minimum centre distance",
                    ..
                })
            ));
        }
        assert!(matches!(paper_builder().build(), Err(Error::Missing(_))));
        // The box holds under 2 particles.
        let tiny = PeriodicBox::<D2>::cubic(0.3).unwrap();
        let e = Suspension::builder(tiny, disc.clone(), 9.0)
            .colloids(0)
            .build();
        assert_eq!(e, Err(Error::ParticleCount(1)));
        // Volume fractions outside [0, 1).
        for phi in [-0.1, 1.0, 1.5, f64::NAN] {
            let e = paper_builder().volume_fraction(phi).build().unwrap_err();
            assert!(suspension_message(e).contains("[0, 1)"));
        }
        // A positive volume fraction that rounds to no colloid: half a colloid is 2 / 3600.
        let e = paper_builder().volume_fraction(0.0005).build().unwrap_err();
        let message = suspension_message(e);
        assert!(message.contains("rounds to zero colloids"), "{message}");
        // Colloids that need all the particles, or more.
        for k in [900, 901, usize::MAX] {
            let e = paper_builder().colloids(k).build().unwrap_err();
            let message = suspension_message(e);
            assert!(message.contains("at most 899 colloids"), "{message}");
        }
        let e = paper_builder().volume_fraction(0.9999).build().unwrap_err();
        suspension_message(e);
        // A minimum distance below the diameter.
        let e = paper_builder()
            .colloids(2)
            .placement(Placement::Random {
                min_distance: Some(0.1),
            })
            .build()
            .unwrap_err();
        assert!(suspension_message(e).contains("could overlap"));
        // Random insertion finds no room: discs 5 apart fit about 16 times in 20 x 20.
        let e = paper_builder()
            .colloids(40)
            .placement(Placement::Random {
                min_distance: Some(5.0),
            })
            .build()
            .unwrap_err();
        let message = suspension_message(e);
        assert!(message.contains("Placement::Lattice"), "{message}");
        // Nor does the lattice: 200 discs of radius 1 in 20 x 20 (at most about 115 fit).
        let big = BodyShape::<D2>::disc(4, 1.0).unwrap();
        let e = Suspension::builder(b, big.clone(), 9.0)
            .colloids(200)
            .placement(Placement::Lattice)
            .build()
            .unwrap_err();
        let message = suspension_message(e);
        assert!(message.contains("do not fit"), "{message}");
        assert!(
            Suspension::builder(b, big, 9.0)
                .colloids(100)
                .placement(Placement::Lattice)
                .build()
                .is_ok()
        );
        // A colloid too large for the box, alone or with the cutoff.
        let b = PeriodicBox::<D2>::new(DVec2::new(20.0, 8.0)).unwrap();
        let huge = BodyShape::<D2>::disc(4, 2.5).unwrap();
        let e = Suspension::builder(b, huge.clone(), 3.0)
            .colloids(1)
            .build()
            .unwrap_err();
        assert_eq!(
            e,
            Error::ColloidTooLarge {
                diameter: 5.0,
                cutoff: 0.0,
                edge: 8.0,
                needed: 10.0
            }
        );
        let large = BodyShape::<D2>::disc(4, 1.5).unwrap();
        let builder = Suspension::builder(b, large, 3.0).colloids(1);
        assert!(builder.clone().cutoff(1.0).build().is_ok());
        let e = builder.cutoff(1.5).build().unwrap_err();
        assert!(matches!(e, Error::ColloidTooLarge { needed: 9.0, .. }));
        // Without colloids the shape's size does not matter.
        assert!(
            Suspension::builder(b, huge, 3.0)
                .colloids(0)
                .build()
                .is_ok()
        );
    }

    fn disc_at(position: DVec2, shape: u32) -> BodyState<D2> {
        BodyState {
            shape,
            position,
            orientation: 0.0,
            velocity: DVec2::ZERO,
            angular_momentum: 0.0,
            constituents: vec![0; 4],
        }
    }

    #[test]
    fn check_overlaps_finds_what_brute_force_finds() {
        let b = PeriodicBox::<D2>::new(DVec2::new(12.0, 7.0)).unwrap();
        let shapes = vec![
            BodyShape::<D2>::disc(4, 0.1).unwrap(),
            BodyShape::<D2>::disc(4, 0.4).unwrap(),
        ];
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
        let (mut found, mut clear) = (0, 0);
        for trial in 0..300 {
            let count = 2 + trial % 40;
            let bodies = (0..count)
                .map(|_| {
                    let u: f64 = StandardUniform.sample(&mut rng);
                    let v: f64 = StandardUniform.sample(&mut rng);
                    let w: f64 = StandardUniform.sample(&mut rng);
                    disc_at(b.wrap(DVec2::new(u * 12.0, v * 7.0)), (w < 0.3) as u32)
                })
                .collect();
            let set = BodySet {
                shapes: shapes.clone(),
                bodies,
            };
            let radius = |k: usize| set.shapes[set.bodies[k].shape as usize].radius();
            // Brute force: the overlap with the lowest second index, then lowest first.
            let mut expected = None;
            'search: for second in 0..count {
                for first in 0..second {
                    let d =
                        b.minimum_image(set.bodies[first].position - set.bodies[second].position);
                    let minimum = radius(first) + radius(second);
                    if d.length() < minimum {
                        expected = Some(Error::Overlap {
                            first,
                            second,
                            distance: d.length(),
                            minimum,
                        });
                        break 'search;
                    }
                }
            }
            match (check_overlaps(&b, &set), expected) {
                (Ok(()), None) => clear += 1,
                (Err(e), Some(x)) => {
                    assert_eq!(e, x);
                    found += 1;
                }
                (got, x) => panic!("trial {trial}: {got:?}, expected {x:?}"),
            }
        }
        assert!(found > 50 && clear > 50, "{found} {clear}");
        // An unknown shape.
        let set = BodySet {
            shapes,
            bodies: vec![disc_at(DVec2::ONE, 2)],
        };
        assert!(matches!(check_overlaps(&b, &set), Err(Error::Bodies(_))));
        assert_eq!(check_overlaps(&b, &BodySet::default()), Ok(()));
    }
}
