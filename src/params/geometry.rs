//! Geometry: the mean interparticle spacing `d_bar` (section 5), the volume fraction (eq 23) and
//! that of balls of an effective radius, and
//! the unit-sphere and Beta-function factors of the integrals over a ball of radius `rc`.

use crate::error::{Error, positive};
use crate::space::Space;
use std::f64::consts::PI;

/// The mean spacing `d_bar = n^(-1/d)` between particles of an isotropic number density `n`
/// (section 5, where `d_bar = (1/d) sum_i 1/n_i` with `n = prod_i n_i`; isotropy makes every
/// `n_i = n^(1/d)`).
///
/// `density` is in `[L^-d]`; `d_bar` comes out in `[L]`. The paper places a colloid's reference
/// sites at `0.25 d_bar` from its centre (figure 8).
///
/// ```
/// use dpd::params::mean_spacing;
/// use dpd::space::{D2, D3};
/// let d_bar = mean_spacing::<D2>(9.0)?;
/// assert!((d_bar - 1.0 / 3.0).abs() < 1e-15);
/// assert!((0.25 * d_bar - 0.0833).abs() < 1e-4); // figure 8: r = 0.0833
/// assert!((mean_spacing::<D3>(8.0)? - 0.5).abs() < 1e-15);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] unless `density` is positive and finite.
pub fn mean_spacing<S: Space>(density: f64) -> Result<f64, Error> {
    let density = positive("number density n", density)?;
    // Finite for every positive density, subnormals included (n^(-1/d) < 1e162).
    Ok(match S::DIM {
        2 => 1.0 / density.sqrt(),
        3 => 1.0 / density.cbrt(),
        d => density.powf(-1.0 / d as f64),
    })
}

/// The colloid volume fraction of the spring model, `phi = N_c / (N_c + N_s)` (eq 23): the
/// number fraction of the basic DPD particles that are colloid constituents.
///
/// The paper's text after eq 23 swaps the two names; `colloid_particles` is the number of
/// constituent particles of all colloids, `solvent_particles` the number of free solvent
/// particles. The result is dimensionless, in `[0, 1]`.
///
/// ```
/// use dpd::params::volume_fraction;
/// // 100 colloids of 4 constituents among 3600 solvent particles.
/// assert_eq!(volume_fraction(400, 3600)?, 0.1);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] when both counts are zero.
pub fn volume_fraction(colloid_particles: usize, solvent_particles: usize) -> Result<f64, Error> {
    let total = colloid_particles as f64 + solvent_particles as f64;
    positive("particle count N_c + N_s", total)?;
    Ok(colloid_particles as f64 / total)
}

/// The volume fraction of `colloids` balls of radius `radius` in a box of volume `volume`
/// (area in 2D): `phi_eff = K pi R^2 / A` in 2D, `K 4/3 pi R^3 / V` in 3D. With the effective
/// radius a colloid's solvent measures
/// ([`EffectiveRadius`](crate::observe::EffectiveRadius)) it is the volume fraction of
/// hydrodynamics (Einstein's `eta_r = 1 + [eta] phi`), unlike eq 23's number fraction
/// [`volume_fraction`], which counts particles. It is dimensionless and exceeds 1 when the
/// balls overlap.
///
/// ```
/// use dpd::params::effective_volume_fraction;
/// use dpd::space::{D2, D3};
/// // A disc of radius 3 in a 20 x 20 box; 8 spheres of radius 1 in a 10^3 box.
/// let phi = effective_volume_fraction::<D2>(1, 3.0, 400.0)?;
/// assert!((phi - 9.0 * std::f64::consts::PI / 400.0).abs() < 1e-15);
/// let phi = effective_volume_fraction::<D3>(8, 1.0, 1000.0)?;
/// assert!((phi - 8.0 * 4.0 / 3.0 * std::f64::consts::PI / 1000.0).abs() < 1e-15);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] for a radius or volume that is not positive and finite.
pub fn effective_volume_fraction<S: Space>(
    colloids: usize,
    radius: f64,
    volume: f64,
) -> Result<f64, Error> {
    let radius = positive("effective radius", radius)?;
    let volume = positive("volume", volume)?;
    Ok(colloids as f64 * S::shell_volume(0.0, radius) / volume)
}

/// The area of the unit sphere in `d` dimensions, `S_d = 2 pi^(d/2) / Gamma(d/2)` (2 in 1D,
/// `2 pi` in 2D, `4 pi` in 3D), by the recursion `S_(d+2) = 2 pi S_d / d`.
pub(super) fn unit_sphere_area(d: usize) -> f64 {
    let (mut area, mut k) = if d.is_multiple_of(2) {
        (2.0 * PI, 2)
    } else {
        (2.0, 1)
    };
    while k < d {
        area *= 2.0 * PI / k as f64;
        k += 2;
    }
    area
}

/// The Beta function `B(a, b) = Gamma(a) Gamma(b) / Gamma(a + b)` for a positive integer `a`:
/// `(a - 1)! / (b (b + 1) ... (b + a - 1))`.
pub(super) fn beta_integer_first(a: usize, b: f64) -> f64 {
    (1..a).fold(1.0 / b, |product, k| product * k as f64 / (b + k as f64))
}
