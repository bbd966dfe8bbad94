//! Building a suspension: colloids of one shape among solvent particles (section 5 of the
//! paper).
//!
//! See [`Suspension`] for what is drawn how.

use crate::body::checks::{CentreGrid, check_colloid_size, first_overlap};
use crate::body::{BodySet, BodyShape, BodyState};
use crate::boundary::PeriodicBox;
use crate::error::{Error, SuspensionError, positive};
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
    /// 10 000 draws in a row find no room, the build fails with [`Error::ColloidsDoNotFit`].
    Random {
        /// The smallest centre distance; `None` for `2 r + d_bar`.
        min_distance: Option<f64>,
    },
    /// Centres on the lattice that keeps them farthest apart, with random orientations.
    ///
    /// In 2D the lattice is square or centred rectangular (hexagonal when the box's aspect
    /// allows), in 3D simple cubic, body-centred or face-centred cubic, with whole numbers of
    /// cells along every edge so that it is periodic with the box. Of all such lattices with at
    /// least `K` sites, the one with the largest nearest-neighbor distance is taken (on a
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
/// *Resolved colloids.* A shape with a solvent-free ball of radius `R_x`
/// ([`BodyShape::excluded_radius`]: the filled and shell shapes) keeps the solvent out of it:
/// the solvent is then `round(n (V - K V_ball(R_x)))` particles, drawn uniformly outside every
/// colloid's ball, so that it has the density `n` in the volume left to it. `K` is still
/// `round(phi N / p)`; for a filled shape, `p` about `n V_ball`, eq 23's fraction is then
/// about the colloids' share of the volume, `K V_ball / V`.
///
/// - *Ids.* Body `k`'s constituents are the particles `k p .. (k + 1) p`, in the order of the
///   shape's sites, each exactly at its site (wrapped into the box); the solvent particles
///   follow, at uniformly random positions (outside the solvent-free balls). The solvent is
///   species 0, the constituents species 0 too unless
///   [`constituent_species`](SuspensionBuilder::constituent_species) says otherwise.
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
/// [`check_overlaps`](crate::body::check_overlaps) checks any set of bodies for overlapping colloids.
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
    /// All particles, of unit mass (`N = round(n V)` of them unless the shape excludes the
    /// solvent from a ball): the constituents of body `k` are ids `k p .. (k + 1) p`, the
    /// solvent (species 0) the ids from `K p` on.
    pub particles: ParticleSet<S>,
    /// The colloids: one shape, and a body per colloid.
    pub bodies: BodySet<S>,
    /// The volume fraction reached, `K p / N` (eq 23, dimensionless; `N` all the particles).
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
            constituent_species: 0,
        }
    }
}

/// How many colloids a [`SuspensionBuilder`] was asked for; named by the errors of
/// [`build`](SuspensionBuilder::build).
///
/// ```
/// use dpd::body::ColloidAmount;
/// let asked = ColloidAmount::EffectiveVolumeFraction { phi_eff: 0.1, radius: 2.0 };
/// assert_eq!(asked.to_string(), "phi_eff = 0.1 at the effective radius 2");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum ColloidAmount {
    /// A number of colloids ([`SuspensionBuilder::colloids`]).
    Colloids(usize),
    /// Eq 23's volume fraction, a number fraction of particles
    /// ([`SuspensionBuilder::volume_fraction`]).
    VolumeFraction(f64),
    /// The volume fraction of balls of the colloids' effective radius
    /// ([`SuspensionBuilder::effective_volume_fraction`]).
    EffectiveVolumeFraction {
        /// The volume fraction `K V_ball(radius) / V`.
        phi_eff: f64,
        /// The effective radius (DPD length units).
        radius: f64,
    },
}

impl std::fmt::Display for ColloidAmount {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Colloids(k) => write!(f, "{k} colloids"),
            Self::VolumeFraction(phi) => write!(f, "phi = {phi} (eq 23)"),
            Self::EffectiveVolumeFraction { phi_eff, radius } => {
                write!(f, "phi_eff = {phi_eff} at the effective radius {radius}")
            }
        }
    }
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
    amount: Option<ColloidAmount>,
    placement: Placement,
    kt: f64,
    seed: u64,
    cutoff: Option<f64>,
    constituent_species: u32,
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
        self.amount = Some(ColloidAmount::Colloids(colloids));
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
        self.amount = Some(ColloidAmount::VolumeFraction(phi));
        self
    }

    /// Asks for the volume fraction `phi_eff = K V_ball(radius) / V` (in `[0, 1)`) of balls of
    /// the colloids' effective radius, met to the nearest whole colloid:
    /// `K = round(phi_eff V / V_ball(radius))`, with `V_ball` the area `pi R^2` in 2D and
    /// `4/3 pi R^3` in 3D. This is the volume fraction of hydrodynamics (Einstein's
    /// `eta_r = 1 + [eta] phi_eff`), unlike eq 23's number fraction; take the radius a
    /// colloid's solvent measures ([`EffectiveRadius`](crate::observe::EffectiveRadius), e.g.
    /// 1.97 for [`BodyShape::filled_disc`] of radius 2 at n = 9, docs/validation.md).
    /// [`params::effective_volume_fraction`](crate::params::effective_volume_fraction) gives the
    /// fraction reached. Replaces an earlier [`colloids`](Self::colloids).
    ///
    /// ```
    /// use dpd::body::{BodyShape, Suspension};
    /// use dpd::boundary::PeriodicBox;
    /// use dpd::params::effective_volume_fraction;
    /// use dpd::space::D2;
    /// let b = PeriodicBox::<D2>::cubic(20.0)?;
    /// let disc = BodyShape::<D2>::filled_disc(2.0, 9.0)?;
    /// let s = Suspension::builder(b, disc, 9.0)
    ///     .effective_volume_fraction(0.1, 1.97)
    ///     .build()?;
    /// assert_eq!(s.colloids, 3); // round(0.1 * 400 / (pi 1.97^2)) = round(3.28)
    /// let phi_eff = effective_volume_fraction::<D2>(s.colloids, 1.97, 400.0)?;
    /// assert!((phi_eff - 0.0915).abs() < 1e-4);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn effective_volume_fraction(mut self, phi_eff: f64, radius: f64) -> Self {
        self.amount = Some(ColloidAmount::EffectiveVolumeFraction { phi_eff, radius });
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

    /// The species of the colloids' constituents (default 0, the solvent's), so that the
    /// colloid-solvent pairs can have their own parameters through a
    /// [`SpeciesPairTable`](crate::force::SpeciesPairTable): a repulsion
    /// ([`SoftRepulsion::per_species`](crate::force::SoftRepulsion::per_species); a stronger
    /// one keeps the solvent out of a resolved colloid) or a friction
    /// ([`MixtureThermostat`](crate::thermostat::MixtureThermostat)). The
    /// solvent is species 0.
    ///
    /// ```
    /// use dpd::body::{BodyShape, Suspension};
    /// use dpd::boundary::PeriodicBox;
    /// use dpd::space::D2;
    /// let b = PeriodicBox::<D2>::cubic(10.0)?;
    /// let s = Suspension::builder(b, BodyShape::<D2>::paper_disc(4, 9.0)?, 9.0)
    ///     .colloids(2)
    ///     .constituent_species(1)
    ///     .build()?;
    /// assert_eq!(s.particles.species[..8], [1; 8]);
    /// assert!(s.particles.species[8..].iter().all(|&k| k == 0));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn constituent_species(mut self, species: u32) -> Self {
        self.constituent_species = species;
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
    ///   to no colloid; the colloids need all the particles or more, leaving no solvent; or a
    ///   given minimum distance is below the colloid diameter;
    /// - [`Error::ColloidsDoNotFit`]: random insertion finds no room (use
    ///   [`Placement::Lattice`]), even the lattice leaves colloids overlapping, or the
    ///   colloids' solvent-free balls leave no room for one solvent particle;
    /// - [`Error::ColloidTooLarge`]: with at least one colloid, its diameter `2 r` (`r` its
    ///   farthest site or its solvent-free ball, whichever is larger) plus the cutoff exceeds
    ///   half the shortest box edge.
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
        let capacity = count as usize;
        let p = self.shape.len();
        let colloids = match amount {
            ColloidAmount::Colloids(k) => k,
            ColloidAmount::VolumeFraction(phi) => {
                if !(0.0..1.0).contains(&phi) {
                    return Err(Error::Suspension(
                        SuspensionError::VolumeFractionOutOfRange { phi },
                    ));
                }
                let k = (phi * capacity as f64 / p as f64).round() as usize;
                if k == 0 && phi > 0.0 {
                    return Err(Error::Suspension(SuspensionError::NoColloid {
                        phi,
                        sites: p,
                        capacity,
                        smallest: p as f64 / capacity as f64,
                    }));
                }
                k
            }
            ColloidAmount::EffectiveVolumeFraction { phi_eff, radius } => {
                let radius = positive("effective radius", radius)?;
                if !(0.0..1.0).contains(&phi_eff) {
                    return Err(Error::Suspension(
                        SuspensionError::VolumeFractionOutOfRange { phi: phi_eff },
                    ));
                }
                let smallest = S::shell_volume(0.0, radius) / self.periodic_box.volume();
                let k = (phi_eff / smallest).round();
                if k == 0.0 && phi_eff > 0.0 {
                    return Err(Error::Suspension(
                        SuspensionError::NoColloidAtEffectiveFraction {
                            phi_eff,
                            radius,
                            smallest,
                        },
                    ));
                }
                k as usize
            }
        };
        let constituents = colloids.saturating_mul(p);
        // The solvent fills the box at density n, less each colloid's solvent-free ball if
        // its shape has one.
        let reach = self.shape.reach();
        let solvent = match self.shape.excluded_radius() {
            None => {
                if constituents >= capacity {
                    return Err(Error::Suspension(SuspensionError::NoSolvent {
                        colloids,
                        sites: p,
                        constituents,
                        capacity,
                        density,
                        most: (capacity - 1) / p,
                    }));
                }
                capacity - constituents
            }
            Some(excluded) => {
                let ball = S::shell_volume(0.0, excluded) / self.periodic_box.volume();
                let filled = colloids as f64 * ball;
                let solvent = (density * self.periodic_box.volume() * (1.0 - filled)).round();
                if solvent < 1.0 {
                    return Err(Error::ColloidsDoNotFit {
                        colloids,
                        asked: amount,
                        placed: 0,
                        min_distance: 2.0 * excluded,
                        packing_fraction: filled,
                        placement: self.placement,
                    });
                }
                solvent as usize
            }
        };
        let total = constituents.saturating_add(solvent);
        if total > u32::MAX as usize {
            return Err(Error::ParticleCount(total));
        }
        if colloids > 0 {
            check_colloid_size(&self.periodic_box, reach, cutoff)?;
        }
        let diameter = 2.0 * reach;
        let b = &self.periodic_box;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
        let centres = match self.placement {
            Placement::Random { .. } => {
                let min_distance = match min_distance {
                    Some(d) if d < diameter => {
                        return Err(Error::Suspension(
                            SuspensionError::MinDistanceBelowDiameter {
                                min_distance: d,
                                diameter,
                            },
                        ));
                    }
                    Some(d) => d,
                    None => diameter + mean_spacing::<S>(density)?,
                };
                random_centres(b, colloids, amount, min_distance, &mut rng)?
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
            let radii = vec![reach; colloids];
            if let Some((_, second, _, _)) = first_overlap(b, &set, &radii) {
                return Err(Error::ColloidsDoNotFit {
                    colloids,
                    asked: amount,
                    placed: second,
                    min_distance: diameter,
                    packing_fraction: packing_fraction(b, colloids, diameter),
                    placement: Placement::Lattice,
                });
            }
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
        let excluded = shape.excluded_radius().map(|radius| {
            let mut grid = CentreGrid::new(b, radius, colloids);
            set.bodies
                .iter()
                .for_each(|body| grid.insert(body.position));
            (grid, radius)
        });
        let edges = b.edges();
        for _ in 0..solvent {
            // Uniform in the box outside every solvent-free ball (which leave room: the
            // solvent count is positive and the balls do not overlap).
            let r = loop {
                let mut r = S::zero();
                for axis in 0..S::DIM {
                    let u: f64 = StandardUniform.sample(&mut rng);
                    r[axis] = u * edges[axis];
                }
                let r = b.wrap(r);
                match &excluded {
                    Some((grid, radius)) if grid.first_closer(r, |_| *radius).is_some() => {}
                    _ => break r,
                }
            };
            positions.push(r);
            velocities.push(normal_vector::<S>(&mut rng) * kt.sqrt());
        }
        let mean = velocities.iter().fold(S::zero(), |acc, &v| acc + v) * (1.0 / total as f64);
        velocities.iter_mut().for_each(|v| *v -= mean);
        set.bodies.iter_mut().for_each(|body| body.velocity -= mean);
        let mut species = vec![self.constituent_species; constituents];
        species.resize(total, 0);

        Ok(Suspension {
            particles: ParticleSet {
                positions,
                velocities,
                species,
            },
            bodies: set,
            volume_fraction: volume_fraction(constituents, solvent)?,
            colloids,
        })
    }
}

/// The volume fraction of `count` balls of diameter `diameter` in the box.
fn packing_fraction<S: Space>(periodic_box: &PeriodicBox<S>, count: usize, diameter: f64) -> f64 {
    count as f64 * S::shell_volume(0.0, 0.5 * diameter) / periodic_box.volume()
}

/// `count` centres uniformly at random in the box, each at least `min_distance` from the
/// others (random sequential insertion); `asked` is how they were asked for, for the error.
fn random_centres<S: Space>(
    periodic_box: &PeriodicBox<S>,
    count: usize,
    asked: ColloidAmount,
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
                return Err(Error::ColloidsDoNotFit {
                    colloids: count,
                    asked,
                    placed: grid.centres.len(),
                    min_distance,
                    packing_fraction: packing_fraction(periodic_box, count, min_distance),
                    placement: Placement::Random {
                        min_distance: Some(min_distance),
                    },
                });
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

/// `count` centres on the periodic lattice with the largest nearest-neighbor distance (see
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
    /// The nearest-neighbor distance.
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

/// The nearest-neighbor distance of the periodic lattice with `counts` cells of `basis` along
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
mod tests;
