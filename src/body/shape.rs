//! Body shapes: where a rigid body's reference sites sit in its own frame.

use crate::error::{Error, positive};
use crate::params::mean_spacing;
use crate::space::{D2, D3, Space};
use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// The paper's ratio `alpha` of a colloid's site radius to the mean solvent spacing `d_bar`
/// (section 5).
pub const PAPER_SITE_RADIUS_RATIO: f64 = 0.25;

/// The reference sites of a rigid body in its body frame (DPD length units), one per
/// constituent particle.
///
/// The body frame is the principal frame of the sites about their centroid: the constructor
/// moves the sites so that their centroid is the origin and, in 3D, turns them so that their
/// inertia tensor is diagonal. A body's position is then its centroid (its centre of mass, the
/// constituents being of one mass) and its orientation that of this frame. Sites that are
/// already so placed (every template, or a shape read back from a file) are kept bit for bit.
///
/// ```
/// use dpd::body::BodyShape;
/// use dpd::space::D2;
/// // The paper's disc at n = 9: a centre site and 3 on a circle of radius 0.25 d_bar = 0.0833.
/// let disc = BodyShape::<D2>::paper_disc(4, 9.0)?;
/// assert_eq!(disc.sites().len(), 4);
/// assert!((disc.radius() - 0.25 / 3.0).abs() < 1e-15);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// As data it is its list of sites, checked on loading as by [`BodyShape::from_sites`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    try_from = "BodyShapeData<S>",
    into = "BodyShapeData<S>",
    bound = "S: Space"
)]
pub struct BodyShape<S: Space> {
    sites: Vec<S::Vector>,
    /// The principal moments of unit masses at the sites.
    unit_inertia: S::Inertia,
    radius: f64,
    excluded_radius: Option<f64>,
}

impl<S: Space> BodyShape<S> {
    /// A shape with reference sites at `sites` (any frame; see the type's docs).
    ///
    /// # Errors
    /// [`Error::BodyShape`] for an empty list, a non-finite site, or sites that give the body
    /// no moment of inertia to turn with (all at one point; in 3D, all on one line).
    pub fn from_sites(sites: Vec<S::Vector>) -> Result<Self, Error> {
        if sites.is_empty() {
            return Err(Error::BodyShape("a body needs at least one site"));
        }
        if !sites.iter().all(|&s| S::is_finite(s)) {
            return Err(Error::BodyShape("every site must be finite"));
        }
        let n = sites.len() as f64;
        let centroid = sites.iter().fold(S::zero(), |a, &s| a + s) * (1.0 / n);
        let extent = sites
            .iter()
            .map(|&s| S::dot(s, s))
            .fold(0.0, f64::max)
            .sqrt();
        let mut sites = sites;
        // Already centred to round-off: keep the bits (a shape read back stays the same).
        if S::dot(centroid, centroid).sqrt() > 1e-12 * extent {
            sites.iter_mut().for_each(|s| *s -= centroid);
        }
        const FLAT: &str =
            "the sites give the body no moment of inertia (all at one point, or in 3D on one line)";
        let (mut unit_inertia, frame) = S::principal_axes(&sites).ok_or(Error::BodyShape(FLAT))?;
        // The Jacobi rotation of an already diagonal tensor is the identity, so principal sites
        // are kept as they are.
        if frame != S::identity_rotation() {
            let to_principal = S::inverse_rotation(frame);
            sites
                .iter_mut()
                .for_each(|s| *s = S::rotate(to_principal, *s));
            (unit_inertia, _) = S::principal_axes(&sites).ok_or(Error::BodyShape(FLAT))?;
        }
        if !S::inertia_is_valid(unit_inertia) {
            return Err(Error::BodyShape(FLAT));
        }
        let radius = sites
            .iter()
            .map(|&s| S::dot(s, s))
            .fold(0.0, f64::max)
            .sqrt();
        Ok(Self {
            sites,
            unit_inertia,
            radius,
            excluded_radius: None,
        })
    }

    /// The sites in the body frame.
    pub fn sites(&self) -> &[S::Vector] {
        &self.sites
    }

    /// The number of sites (constituent particles).
    pub fn len(&self) -> usize {
        self.sites.len()
    }

    /// Whether the shape has no sites (never true for a constructed shape).
    pub fn is_empty(&self) -> bool {
        self.sites.is_empty()
    }

    /// The distance of the farthest site from the centre.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// How far the colloid reaches from its centre: its farthest site or its solvent-free
    /// ball, whichever is larger.
    pub(crate) fn reach(&self) -> f64 {
        self.radius.max(self.excluded_radius.unwrap_or(0.0))
    }

    /// The principal moments of inertia of particles of mass `mass` at the sites.
    pub fn inertia(&self, mass: f64) -> S::Inertia {
        S::scale_inertia(self.unit_inertia, mass)
    }

    /// This shape, keeping the solvent out of the ball of radius `radius` around its centre
    /// when a [`Suspension`](crate::body::Suspension) is built (DPD length units): the solvent
    /// particles are then drawn outside every colloid's ball, and there are as many as the
    /// density fills the volume left with, `round(n (V - K V_ball))`. The filled and shell
    /// shapes ([`filled_disc`](BodyShape::filled_disc), [`shell_sphere`](BodyShape::shell_sphere),
    /// ...) exclude their radius already; the paper's point-like colloids exclude nothing, so
    /// their solvent starts anywhere in the box.
    ///
    /// ```
    /// use dpd::body::BodyShape;
    /// use dpd::space::D2;
    /// let disc = BodyShape::<D2>::disc(7, 0.5)?;
    /// assert_eq!(disc.excluded_radius(), None);
    /// assert_eq!(disc.excluding_solvent(0.8)?.excluded_radius(), Some(0.8));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a radius that is not positive and finite.
    pub fn excluding_solvent(mut self, radius: f64) -> Result<Self, Error> {
        self.excluded_radius = Some(positive("excluded radius", radius)?);
        Ok(self)
    }

    /// The radius of the ball kept free of solvent when a suspension is built, if any (see
    /// [`excluding_solvent`](Self::excluding_solvent)).
    ///
    /// ```
    /// use dpd::body::BodyShape;
    /// use dpd::space::D3;
    /// let sphere = BodyShape::<D3>::filled_sphere(2.0, 3.0)?;
    /// assert_eq!(sphere.excluded_radius(), Some(2.0));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    pub fn excluded_radius(&self) -> Option<f64> {
        self.excluded_radius
    }

    /// The sites of the densest lattice at `density` sites per unit volume (see
    /// [`CloseLattice`]) within `radius` of a site at the origin, excluding the solvent from
    /// that ball; `shape` names it in errors.
    fn filled(shape: &'static str, radius: f64, density: f64) -> Result<Self, Error> {
        let radius = positive("colloid radius", radius)?;
        let density = positive("number density n", density)?;
        let lattice = CloseLattice::<S>::new(density);
        if radius < lattice.spacing {
            return Err(Error::RadiusBelowSpacing {
                shape,
                radius,
                spacing: lattice.spacing,
            });
        }
        check_site_count(density * S::shell_volume(0.0, radius))?;
        Self::from_sites(lattice.sites_within(radius))?.excluding_solvent(radius)
    }

    /// The sites `place(radius, spacing)` on a sphere of radius `radius` (a circle in 2D),
    /// about `spacing` apart, as a shape that excludes the solvent from the ball inside;
    /// `shape` names it in errors.
    fn shell(
        shape: &'static str,
        radius: f64,
        spacing: f64,
        place: impl Fn(f64, f64) -> Vec<S::Vector>,
    ) -> Result<Self, Error> {
        let radius = positive("colloid radius", radius)?;
        let spacing = positive("site spacing", spacing)?;
        if radius < spacing {
            return Err(Error::RadiusBelowSpacing {
                shape,
                radius,
                spacing,
            });
        }
        // Fewer than twice the sphere's area over spacing^(d-1) sites.
        let area = S::shell_volume(0.0, radius) * S::DIM as f64 / radius;
        check_site_count(2.0 * area / spacing.powi(S::DIM as i32 - 1))?;
        Self::from_sites(place(radius, spacing))?.excluding_solvent(radius)
    }
}

impl BodyShape<D2> {
    /// A disc of `constituents` sites: one at the centre and `constituents - 1` spaced
    /// uniformly on a circle of radius `radius`, the first on the x axis (figure 8).
    ///
    /// # Errors
    /// [`Error::BodyShape`] for fewer than 2 constituents; [`Error::NotPositive`] for a bad
    /// radius.
    pub fn disc(constituents: usize, radius: f64) -> Result<Self, Error> {
        let radius = positive("site radius", radius)?;
        if constituents < 2 {
            return Err(Error::BodyShape(
                "a disc needs a centre site and at least one on its rim",
            ));
        }
        let rim = constituents - 1;
        let mut sites = vec![DVec2::ZERO];
        sites.extend((0..rim).map(|k| {
            let angle = std::f64::consts::TAU * k as f64 / rim as f64;
            DVec2::from_angle(angle) * radius
        }));
        Self::from_sites(sites)
    }

    /// The paper's disc: [`disc`](Self::disc) with radius `0.25 d_bar`, `d_bar` the mean
    /// spacing of solvent particles at number density `density` (section 5).
    ///
    /// # Errors
    /// As [`disc`](Self::disc), and [`Error::NotPositive`] for a bad density.
    pub fn paper_disc(constituents: usize, density: f64) -> Result<Self, Error> {
        Self::paper_disc_with_ratio(constituents, density, PAPER_SITE_RADIUS_RATIO)
    }

    /// The paper's construction with another ring: [`disc`](Self::disc) with radius
    /// `site_radius_ratio d_bar` (the paper's `alpha`, 0.25 in
    /// [`paper_disc`](Self::paper_disc)), `d_bar` the mean spacing of solvent particles at
    /// number density `density`.
    ///
    /// ```
    /// use dpd::body::BodyShape;
    /// use dpd::space::D2;
    /// // At n = 9, d_bar = 1/3: a ring of radius 2 d_bar = 2/3.
    /// let wide = BodyShape::<D2>::paper_disc_with_ratio(12, 9.0, 2.0)?;
    /// assert!((wide.radius() - 2.0 / 3.0).abs() < 1e-15);
    /// assert_eq!(
    ///     BodyShape::<D2>::paper_disc_with_ratio(4, 9.0, 0.25)?,
    ///     BodyShape::<D2>::paper_disc(4, 9.0)?
    /// );
    /// assert!(BodyShape::<D2>::paper_disc_with_ratio(4, 9.0, 0.0).is_err());
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`paper_disc`](Self::paper_disc), and [`Error::NotPositive`] for a bad ratio.
    pub fn paper_disc_with_ratio(
        constituents: usize,
        density: f64,
        site_radius_ratio: f64,
    ) -> Result<Self, Error> {
        let ratio = positive("site radius ratio", site_radius_ratio)?;
        Self::disc(constituents, ratio * mean_spacing::<D2>(density)?)
    }

    /// A disc of radius `radius` filled with sites at the number density `density` of the
    /// solvent it will be suspended in (DPD units): the sites of a hexagonal lattice, one at
    /// the centre, of nearest-neighbor distance `a = (2 / (sqrt(3) n))^(1/2) = 1.075 d_bar`,
    /// within `radius` of the centre. It keeps the solvent out of its disc when a suspension
    /// is built ([`excluded_radius`](Self::excluded_radius) is `radius`).
    ///
    /// A colloid *resolved* on the scale of the solvent, for hydrodynamics: a frozen piece of
    /// the fluid, as dense as the solvent around it, so that a solvent particle at its surface
    /// is pushed by as many sites from inside as by solvent particles from outside. The
    /// hexagonal lattice is the densest packing in 2D (every site as far from its neighbors
    /// as the density allows) and its cells all have area `1 / n`, so the count is the
    /// density times the area to the lattice's rounding at the rim: with the covering radius
    /// `rho = a / sqrt(3)` (the farthest any point is from a site), the Voronoi cells of the
    /// sites inside lie within `radius + rho` and cover the disc of `radius - rho`, so
    /// `n pi (radius - rho)^2 <= sites <= n pi (radius + rho)^2`.
    ///
    /// Cost: about `n pi radius^2` constituents (253 at `radius = 3`, `n = 9`), each a
    /// particle of the pair loop and tethered to its site.
    ///
    /// Measured (figure 19, docs/validation.md; the paper's 2D solvent at `n = 9`, sheared at
    /// particle Reynolds number 0.3): the solvent sees a disc of its Gibbs radius `R_eff`
    /// (1.966, 2.846, 3.791, 5.721 for `radius` 2, 3, 4, 6) with no measurable slip, and the
    /// dilute intrinsic viscosity at that radius is 1.90 +- 0.11, 1.91 +- 0.14, 1.97 +- 0.21 and
    /// 2.03 +- 0.36, extrapolating to 2.03 +- 0.31 as `R -> infinity`: Einstein's 2 for discs.
    ///
    /// ```
    /// use dpd::body::BodyShape;
    /// use dpd::space::D2;
    /// let disc = BodyShape::<D2>::filled_disc(3.0, 9.0)?;
    /// assert_eq!(disc.len(), 253); // n pi radius^2 = 254.5
    /// assert!(disc.radius() <= 3.0);
    /// assert_eq!(disc.excluded_radius(), Some(3.0));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a radius or density that is not positive and finite;
    /// [`Error::RadiusBelowSpacing`] for a radius below the lattice spacing `a`;
    /// [`Error::ParticleCount`] for more sites than particle ids.
    pub fn filled_disc(radius: f64, density: f64) -> Result<Self, Error> {
        Self::filled("filled disc", radius, density)
    }

    /// A ring of sites on the circle of radius `radius`, at most `spacing` apart along it
    /// (DPD length units): `ceil(2 pi radius / spacing)` sites spaced uniformly, the first on
    /// the x axis, their chords at most `spacing`. It keeps the solvent out of its disc when
    /// a suspension is built.
    ///
    /// A resolved colloid of surface sites only, about `2 pi radius / spacing` constituents
    /// against the `n pi radius^2` of a [`filled_disc`](Self::filled_disc): a spacing below
    /// `d_bar` makes a surface the solvent crosses less readily than a filled disc's, but not
    /// one it cannot cross: at `d_bar / 2` in the paper's solvent (n = 9, a = 6.36) the solvent
    /// fills much of the inside (Gibbs radius 1.57 at R = 2, 1.94 at R = 3), and `[eta]` on
    /// the disc's area is 1.11 +- 0.09 and 0.64 +- 0.10 against Einstein's 2 (figure 19,
    /// `--construction shell`; docs/validation.md). For a hydrodynamic disc take the filled one.
    ///
    /// ```
    /// use dpd::body::BodyShape;
    /// use dpd::space::D2;
    /// let ring = BodyShape::<D2>::shell_disc(3.0, 0.25)?;
    /// assert_eq!(ring.len(), 76); // ceil(6 pi / 0.25) = ceil(75.4)
    /// assert!((ring.radius() - 3.0).abs() < 1e-12);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a radius or spacing that is not positive and finite;
    /// [`Error::RadiusBelowSpacing`] for a radius below the spacing; [`Error::ParticleCount`]
    /// for more sites than particle ids.
    pub fn shell_disc(radius: f64, spacing: f64) -> Result<Self, Error> {
        Self::shell("shell disc", radius, spacing, |radius, spacing| {
            let count = (TAU * radius / spacing).ceil() as usize;
            (0..count)
                .map(|k| DVec2::from_angle(TAU * k as f64 / count as f64) * radius)
                .collect()
        })
    }
}

impl BodyShape<D3> {
    /// A sphere of 6 sites at the vertices of an octahedron at distance `radius` from the
    /// centre (on the axes), plus one at the centre if `centre`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a bad radius.
    pub fn octahedron(radius: f64, centre: bool) -> Result<Self, Error> {
        let r = positive("site radius", radius)?;
        let mut sites: Vec<DVec3> = [
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
        ]
        .iter()
        .map(|&axis| axis * r)
        .collect();
        if centre {
            sites.insert(0, DVec3::ZERO);
        }
        Self::from_sites(sites)
    }

    /// A sphere of 8 sites at the vertices of a cube, each at distance `radius` from the
    /// centre (edge `2 radius / sqrt 3`), plus one at the centre if `centre`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a bad radius.
    pub fn cube(radius: f64, centre: bool) -> Result<Self, Error> {
        let half_edge = positive("site radius", radius)? / 3f64.sqrt();
        let mut sites = Vec::with_capacity(9);
        if centre {
            sites.push(DVec3::ZERO);
        }
        for corner in 0..8 {
            let sign = |bit: u32| if corner >> bit & 1 == 0 { -1.0 } else { 1.0 };
            sites.push(DVec3::new(sign(0), sign(1), sign(2)) * half_edge);
        }
        Self::from_sites(sites)
    }

    /// A sphere of radius `radius` filled with sites at the number density `density` of the
    /// solvent (DPD units): the sites of a face-centred cubic lattice, one at the centre, of
    /// cubic cell `c = (4 / n)^(1/3)` and nearest-neighbor distance `c / sqrt(2) = 1.122
    /// d_bar`, within `radius` of the centre. It keeps the solvent out of its ball when a
    /// suspension is built.
    ///
    /// The 3D counterpart of [`filled_disc`](BodyShape::filled_disc): fcc is the densest
    /// packing, its cells have volume `1 / n`, and with its covering radius `rho = c / 2`
    /// (the octahedral holes), `n 4/3 pi (radius - rho)^3 <= sites <= n 4/3 pi (radius +
    /// rho)^3`. Cost: about `n 4/3 pi radius^3` constituents (339 at `radius = 3`, `n = 3`).
    /// Its intrinsic viscosity, measured at R = 2, 3, 4 in a 3D solvent at n = 3 (figure 19,
    /// docs/validation.md), is 1.50 +- 0.21, 1.89 +- 0.16 and 2.00 +- 0.15 at its Gibbs
    /// radius, and extrapolates to 2.48 +- 0.34 as `R -> infinity`: Einstein's 5/2, with a slip
    /// length of 0.24 +- 0.10 rc.
    ///
    /// ```
    /// use dpd::body::BodyShape;
    /// use dpd::space::D3;
    /// let sphere = BodyShape::<D3>::filled_sphere(3.0, 3.0)?;
    /// let ideal = 3.0 * 4.0 / 3.0 * std::f64::consts::PI * 27.0; // 339.3
    /// assert!((sphere.len() as f64 - ideal).abs() < 40.0, "{}", sphere.len());
    /// assert!(sphere.radius() <= 3.0);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`filled_disc`](BodyShape::filled_disc).
    pub fn filled_sphere(radius: f64, density: f64) -> Result<Self, Error> {
        Self::filled("filled sphere", radius, density)
    }

    /// Sites on the sphere of radius `radius` at about the surface density of a hexagonal
    /// lattice of spacing `spacing`, `2 / (sqrt(3) spacing^2)` (DPD length units): on
    /// `J = ceil(pi radius / h)` circles of latitude `h = sqrt(3)/2 spacing` apart (the rows of
    /// that lattice), at polar angles `(j + 1/2) pi / J`, each holding `round(2 pi radius
    /// sin(theta) / spacing)` sites (at least one) evenly spaced, every circle turned by half a
    /// site from the one before. The southern circles are the northern ones' mirror images
    /// through the centre, so the sites come in antipodal pairs (with the equator's circle, for
    /// odd `J`), their centroid is the centre, and they stay on the sphere. Nearest neighbors
    /// are 0.7 to 1 times `spacing` apart; the count is within a few percent of `8 pi radius^2
    /// / (sqrt(3) spacing^2)`. It keeps the solvent out of its ball when a suspension is
    /// built.
    ///
    /// A resolved colloid of about `8 pi radius^2 / (sqrt(3) spacing^2)` constituents (383 at
    /// R = 2, spacing 0.4) against the `n 4/3 pi radius^3` of a
    /// [`filled_sphere`](Self::filled_sphere) (about 100 at R = 2, n = 3). Its `[eta]` has not been
    /// measured; the shell disc lets the solvent in and thickens it less than a filled disc
    /// ([`shell_disc`](Self::shell_disc)), so for a hydrodynamic sphere take the filled one,
    /// whose `[eta]` reaches Einstein's 5/2 (docs/validation.md).
    ///
    /// ```
    /// use dpd::body::BodyShape;
    /// use dpd::space::D3;
    /// let shell = BodyShape::<D3>::shell_sphere(2.0, 0.4)?;
    /// assert_eq!(shell.len(), 383); // 8 pi 4 / (0.16 sqrt 3) = 362.8
    /// assert!(shell.sites().iter().all(|s| (s.length() - 2.0).abs() < 1e-12));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`shell_disc`](BodyShape::shell_disc).
    pub fn shell_sphere(radius: f64, spacing: f64) -> Result<Self, Error> {
        Self::shell("shell sphere", radius, spacing, |radius, spacing| {
            let circles = (PI * radius / (0.5 * 3f64.sqrt() * spacing)).ceil() as usize;
            let mut sites = Vec::new();
            for j in 0..circles.div_ceil(2) {
                let theta = (j as f64 + 0.5) * PI / circles as f64;
                let (sin, cos) = theta.sin_cos();
                let count = (TAU * radius * sin / spacing).round().max(1.0) as usize;
                let equator = 2 * j + 1 == circles;
                for k in 0..count {
                    let phi = TAU * (k as f64 + 0.5 * j as f64) / count as f64;
                    let r = DVec3::new(sin * phi.cos(), sin * phi.sin(), cos) * radius;
                    sites.push(r);
                    if !equator {
                        sites.push(-r);
                    }
                }
            }
            sites
        })
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "S: Space")]
struct BodyShapeData<S: Space> {
    sites: Vec<S::Vector>,
    /// Absent for shapes that exclude no solvent, so that their form is the one from before
    /// the field (checkpoints of version 2 and parameter files load unchanged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    excluded_radius: Option<f64>,
}

impl<S: Space> TryFrom<BodyShapeData<S>> for BodyShape<S> {
    type Error = Error;
    fn try_from(data: BodyShapeData<S>) -> Result<Self, Error> {
        let shape = Self::from_sites(data.sites)?;
        match data.excluded_radius {
            Some(radius) => shape.excluding_solvent(radius),
            None => Ok(shape),
        }
    }
}

impl<S: Space> From<BodyShape<S>> for BodyShapeData<S> {
    fn from(shape: BodyShape<S>) -> Self {
        Self {
            sites: shape.sites,
            excluded_radius: shape.excluded_radius,
        }
    }
}

/// The densest lattice of points in 2D (hexagonal) or 3D (face-centred cubic) at a number
/// density `n`: the integer points `m` with `m_x + m_y (+ m_z)` even, scaled by `unit` along
/// each axis (`a / 2` along x and `a sqrt(3) / 2` along y in 2D, `a` the nearest-neighbor
/// distance; `c / 2` along every axis in 3D, `c` the cubic cell).
struct CloseLattice<S: Space> {
    unit: S::Vector,
    /// The nearest-neighbor distance.
    spacing: f64,
}

impl<S: Space> CloseLattice<S> {
    fn new(density: f64) -> Self {
        if S::DIM == 2 {
            // A hexagonal lattice of spacing a has one site per sqrt(3)/2 a^2.
            let a = (2.0 / (3f64.sqrt() * density)).sqrt();
            Self {
                unit: S::from_components(&[0.5 * a, 0.5 * 3f64.sqrt() * a]),
                spacing: a,
            }
        } else {
            // A cubic cell of edge c holds four sites, each c / sqrt(2) from its neighbors.
            let c = (4.0 / density).cbrt();
            Self {
                unit: S::splat(0.5 * c),
                spacing: c / 2f64.sqrt(),
            }
        }
    }

    /// The sites within `radius` of the origin (a site), in rows along x.
    fn sites_within(&self, radius: f64) -> Vec<S::Vector> {
        let reach: [i64; 3] = std::array::from_fn(|axis| {
            if axis < S::DIM {
                (radius / self.unit[axis]).floor() as i64
            } else {
                0
            }
        });
        let mut sites = Vec::new();
        for z in -reach[2]..=reach[2] {
            for y in -reach[1]..=reach[1] {
                for x in (-reach[0]..=reach[0]).filter(|x| (x + y + z).rem_euclid(2) == 0) {
                    let m = [x as f64, y as f64, z as f64];
                    let mut r = S::zero();
                    for axis in 0..S::DIM {
                        r[axis] = m[axis] * self.unit[axis];
                    }
                    if S::dot(r, r) <= radius * radius {
                        sites.push(r);
                    }
                }
            }
        }
        sites
    }
}

/// [`Error::ParticleCount`] for a shape of more sites than particle ids (`expected`, about
/// what the shape would hold), before anything is allocated for them.
fn check_site_count(expected: f64) -> Result<(), Error> {
    if expected <= f64::from(u32::MAX) {
        Ok(())
    } else {
        Err(Error::ParticleCount(
            expected.min(usize::MAX as f64) as usize
        ))
    }
}
