//! The conservative force field of one colloid (figure 12 of the paper).
//!
//! In the spring model (section 3) a colloid's shape is the repulsion field that its
//! constituent particles generate. With the constituents exactly at their reference sites (the
//! stiff limit `H -> infinity`) that field is a plain sum over the sites:
//!
//! `F(x) = sum_i F_C(|x - R s_i|) e_i`, `e_i = (x - R s_i) / |x - R s_i|`,
//!
//! where `s_i` are the body-frame sites of a [`BodyShape`], `R` the body's orientation, the
//! centre is at the origin and `F_C` is the magnitude of a [`PairForce`] (`a (1 - r/rc)` for
//! [`SoftRepulsion`](crate::force::SoftRepulsion), eqs 2 and 9). [`conservative_force_field`]
//! evaluates it at one point, [`radial_force_profile`] along a ray from the centre.
//!
//! # Figure 12
//!
//! The paper's caption gives the total conservative force at `r = 0.25` around its discs at
//! `n = 9` (sites on a circle of radius `0.25 d_bar = 1/12`, `rc = 1`, `kT = 1`): 18.7044,
//! 23.1648 and 27.7394 for 4, 5 and 6 constituents. With `a = 57.23 / 9` (eq 30 as printed)
//! and the probe **along a rim site** (where the field is radial by mirror symmetry, so its
//! magnitude and its radial component agree), this sum gives 18.704358 and 27.739376: the
//! printed 4- and 6-constituent values to all four decimals. The 5-constituent disc gives
//! 23.193199, 0.12% above the printed 23.1648, which no natural reading reproduces: between
//! two rim sites it is 23.055824, the field's minimum over directions at that radius (the
//! printed value lies between, 13.3 degrees from a rim site). The compressibility formula
//! ([`repulsion_from_compressibility`](crate::params::repulsion_from_compressibility) with
//! `kappa^-1 = 15.98`, `a = 57.2194 / 9`) gives 18.7009 and 27.7342, 0.02% lower, off in the
//! fourth decimal; the paper rounded `a` to 57.23 before computing its field. `tests/it/forces/force_field.rs`
//! asserts all of this.
//!
//! ```
//! use dpd::body::BodyShape;
//! use dpd::force::SoftRepulsion;
//! use dpd::observe::radial_force_profile;
//! use dpd::space::D2;
//! use glam::DVec2;
//! let force = SoftRepulsion::new(57.23 / 9.0, 1.0)?; // eq 30 as printed, n = 9, rc = kT = 1
//! let disc = BodyShape::<D2>::paper_disc(4, 9.0)?; // centre + 3 rim sites, the first on x
//! let profile = radial_force_profile(&disc, 0.0, &force, 0, 0, DVec2::X, &[0.25])?;
//! assert!((profile[0].magnitude - 18.7044).abs() < 5e-5); // figure 12's caption
//! assert_eq!(profile[0].radial, profile[0].magnitude); // radial along a rim site
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::body::BodyShape;
use crate::error::{Error, finite};
use crate::force::PairForce;
use crate::space::Space;

/// The total conservative force (DPD force units) that the constituents of a colloid, sitting
/// exactly at their reference sites, exert on a probe particle at `probe`.
///
/// The colloid's centre is at the origin and its orientation is `orientation` (the rotation
/// from the body frame to the frame of `probe`: an angle in radians in 2D, a unit quaternion
/// in 3D); `probe` is in DPD length units. Each constituent `i` at `x_i = R s_i` contributes
/// `force.magnitude(constituent_species, probe_species, r) e` with `r = |probe - x_i|` and `e`
/// the unit vector from `x_i` to `probe`, when `0 < r < force.cutoff()`. A site that coincides
/// with the probe contributes nothing, as in the pair loop: there is no direction to push
/// along. So the field vanishes at the centre of a symmetric shape, and everywhere beyond
/// `shape.radius() + force.cutoff()`.
///
/// Positive magnitudes (a repulsion) push the probe away from the sites.
///
/// ```
/// use dpd::body::BodyShape;
/// use dpd::force::SoftRepulsion;
/// use dpd::observe::conservative_force_field;
/// use dpd::space::D3;
/// use glam::{DQuat, DVec3};
/// let force = SoftRepulsion::new(25.0, 1.0)?;
/// let octahedron = BodyShape::<D3>::octahedron(0.3, false)?;
/// // On the x axis at 0.5: the site at +x pushes with 25 (1 - 0.2), the one at -x with
/// // 25 (1 - 0.8), and the four others along e = (0.5, -+0.3, 0) / sqrt(0.34) etc.
/// let f = conservative_force_field(&octahedron, DQuat::IDENTITY, &force, 0, 0, 0.5 * DVec3::X);
/// let side = 25.0 * (1.0 - 0.34f64.sqrt()) * 0.5 / 0.34f64.sqrt();
/// assert!((f.x - (20.0 + 5.0 + 4.0 * side)).abs() < 1e-12);
/// assert!(f.y.abs() < 1e-12 && f.z.abs() < 1e-12);
/// // Beyond radius + rc there is nothing.
/// let far = conservative_force_field(&octahedron, DQuat::IDENTITY, &force, 0, 0, 1.3 * DVec3::Y);
/// assert_eq!(far, DVec3::ZERO);
/// # Ok::<(), dpd::Error>(())
/// ```
pub fn conservative_force_field<S: Space, F: PairForce>(
    shape: &BodyShape<S>,
    orientation: S::Rotation,
    force: &F,
    constituent_species: u32,
    probe_species: u32,
    probe: S::Vector,
) -> S::Vector {
    let cutoff = force.cutoff();
    shape.sites().iter().fold(S::zero(), |total, &site| {
        let separation = probe - S::rotate(orientation, site);
        let r = S::dot(separation, separation).sqrt();
        if r > 0.0 && r < cutoff {
            let magnitude = force.magnitude(probe_species, constituent_species, r);
            total + separation * (magnitude / r)
        } else {
            total
        }
    })
}

/// The field of [`conservative_force_field`] at one point of a [`radial_force_profile`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadialForce {
    /// The distance from the colloid's centre (DPD length units).
    pub r: f64,
    /// The component of the force along the ray, outward positive (DPD force units).
    pub radial: f64,
    /// The magnitude of the force, the paper's "total conservative force" (DPD force units).
    pub magnitude: f64,
}

/// The conservative force field of a colloid along the ray from its centre in `direction`, at
/// distances `radii` (DPD length units, each finite and not negative): for each, the radial
/// component and the magnitude of [`conservative_force_field`] at `r direction / |direction|`.
///
/// Along a mirror line of the shape (through a rim site of a disc, or half-way between two)
/// the field is radial, and `radial` equals `magnitude` up to round-off.
///
/// ```
/// use dpd::body::BodyShape;
/// use dpd::force::SoftRepulsion;
/// use dpd::observe::radial_force_profile;
/// use dpd::space::D2;
/// use glam::DVec2;
/// let force = SoftRepulsion::new(57.23 / 9.0, 1.0)?;
/// let disc = BodyShape::<D2>::paper_disc(6, 9.0)?;
/// // The centre of the disc feels nothing (symmetry); the field peaks near the rim and is
/// // gone beyond radius + rc = 1/12 + 1.
/// let profile = radial_force_profile(&disc, 0.0, &force, 0, 0, DVec2::X, &[0.0, 0.25, 1.1])?;
/// assert!(profile[0].magnitude < 1e-12);
/// assert!((profile[1].magnitude - 27.7394).abs() < 5e-5); // figure 12's caption
/// assert_eq!(profile[2].magnitude, 0.0);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::Observable`] for a zero or non-finite `direction`; [`Error::NotFinite`] or
/// [`Error::OutOfRange`] for a non-finite or negative radius.
pub fn radial_force_profile<S: Space, F: PairForce>(
    shape: &BodyShape<S>,
    orientation: S::Rotation,
    force: &F,
    constituent_species: u32,
    probe_species: u32,
    direction: S::Vector,
    radii: &[f64],
) -> Result<Vec<RadialForce>, Error> {
    let length = S::dot(direction, direction).sqrt();
    if !(length.is_finite() && length > 0.0) {
        return Err(Error::Observable(
            "the direction of a force profile must be finite and not zero",
        ));
    }
    let unit = direction * (1.0 / length);
    radii
        .iter()
        .map(|&r| {
            let r = finite("profile radius", r)?;
            if r < 0.0 {
                return Err(Error::OutOfRange {
                    name: "profile radius",
                    value: r,
                    range: "[0, infinity)",
                });
            }
            let f = conservative_force_field(
                shape,
                orientation,
                force,
                constituent_species,
                probe_species,
                unit * r,
            );
            Ok(RadialForce {
                r,
                radial: S::dot(f, unit),
                magnitude: S::dot(f, f).sqrt(),
            })
        })
        .collect()
}
