//! Body shapes: where a rigid body's reference sites sit in its own frame.

use crate::error::{Error, positive};
use crate::params::mean_spacing;
use crate::space::{D2, D3, Space};
use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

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

    /// The principal moments of inertia of particles of mass `mass` at the sites.
    pub fn inertia(&self, mass: f64) -> S::Inertia {
        S::scale_inertia(self.unit_inertia, mass)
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
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "S: Space")]
struct BodyShapeData<S: Space> {
    sites: Vec<S::Vector>,
}

impl<S: Space> TryFrom<BodyShapeData<S>> for BodyShape<S> {
    type Error = Error;
    fn try_from(data: BodyShapeData<S>) -> Result<Self, Error> {
        Self::from_sites(data.sites)
    }
}

impl<S: Space> From<BodyShape<S>> for BodyShapeData<S> {
    fn from(shape: BodyShape<S>) -> Self {
        Self { sites: shape.sites }
    }
}
