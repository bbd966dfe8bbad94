//! Marsh's kinetic theory for `w_D = (1 - r/rc)^s` (eqs 32-38): the weight moments, the
//! self-diffusion coefficient, the viscosity, and the particle sizes they give.

use super::fluctuation::gamma_from_sigma;
use super::geometry::{beta_integer_first, unit_sphere_area};
use crate::error::{Error, derived_positive, positive};
use crate::space::Space;
use std::f64::consts::PI;

/// `[w_D]_R` without checks.
fn weight_integral_unchecked(d: usize, rc: f64, s: f64) -> f64 {
    unit_sphere_area(d) * rc.powi(d as i32) * beta_integer_first(d, s + 1.0)
}

/// `[R^2 w_D]_R` without checks.
fn weight_second_moment_unchecked(d: usize, rc: f64, s: f64) -> f64 {
    unit_sphere_area(d) * rc.powi(d as i32 + 2) * beta_integer_first(d + 2, s + 1.0)
}

/// The integral `[w_D]_R = ∫ d^dR w_D(R)` of the dissipative weight `w_D = (1 - R/rc)^s` over
/// its support (eqs 33-35):
///
/// `[w_D]_R = S_d rc^d B(d, s + 1)`, with `S_d` the area of the unit sphere (`2 pi` in 2D,
/// `4 pi` in 3D) and `B(d, s + 1) = (d - 1)! / ((s + 1) (s + 2) ... (s + d))`.
///
/// `rc` is in `[L]`; the result is a volume `[L^d]` (an area in 2D). The paper's `s = 1/2` gives
/// `8 pi rc^2 / 15` in 2D and `64 pi rc^3 / 105` in 3D.
///
/// ```
/// use dpd::params::weight_integral;
/// use dpd::space::{D2, D3};
/// use std::f64::consts::PI;
/// assert!((weight_integral::<D3>(1.0, 0.5)? - 64.0 * PI / 105.0).abs() < 1e-14);
/// assert!((weight_integral::<D2>(1.0, 0.5)? - 8.0 * PI / 15.0).abs() < 1e-14);
/// // Groot and Warren's s = 2 in 3D: 4 pi / 30.
/// assert!((weight_integral::<D3>(1.0, 2.0)? - 4.0 * PI / 30.0).abs() < 1e-14);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] unless `rc` and `s` are positive and finite.
pub fn weight_integral<S: Space>(rc: f64, s: f64) -> Result<f64, Error> {
    let rc = positive("cutoff rc", rc)?;
    let s = positive("weight exponent s", s)?;
    derived_positive("weight integral", weight_integral_unchecked(S::DIM, rc, s))
}

/// The second moment `[R^2 w_D]_R = ∫ d^dR R^2 w_D(R)` of the dissipative weight
/// `w_D = (1 - R/rc)^s` (eqs 33-35):
///
/// `[R^2 w_D]_R = S_d rc^(d+2) B(d + 2, s + 1)`, with
/// `B(d + 2, s + 1) = (d + 1)! / ((s + 1) (s + 2) ... (s + d + 2))`.
///
/// `rc` is in `[L]`; the result is in `[L^(d+2)]`. The paper's `s = 1/2` gives
/// `64 pi rc^4 / 315` in 2D and `1024 pi rc^5 / 3465` in 3D.
///
/// ```
/// use dpd::params::weight_second_moment;
/// use dpd::space::{D2, D3};
/// use std::f64::consts::PI;
/// assert!((weight_second_moment::<D3>(1.0, 0.5)? - 1024.0 * PI / 3465.0).abs() < 1e-14);
/// assert!((weight_second_moment::<D2>(2.0, 0.5)? - 16.0 * 64.0 * PI / 315.0).abs() < 1e-12);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] unless `rc` and `s` are positive and finite.
pub fn weight_second_moment<S: Space>(rc: f64, s: f64) -> Result<f64, Error> {
    let rc = positive("cutoff rc", rc)?;
    let s = positive("weight exponent s", s)?;
    derived_positive(
        "weight second moment",
        weight_second_moment_unchecked(S::DIM, rc, s),
    )
}

/// The self-diffusion coefficient of kinetic theory (Marsh; no conservative force, `g = 1`),
/// `D = d kT / (n gamma [w_D]_R)` (eq 34 for `d = 3`), for `w_D = (1 - r/rc)^s`.
///
/// It follows from the mean-field relaxation rate `gamma n [w_D]_R / (d m)` of a tagged
/// particle's velocity; the mass cancels. For `s = 1/2` in 3D it is eq 36,
/// `D = 315 kT^2 / (32 pi sigma^2 n rc^3)`.
///
/// `density` `[L^-d]`, `rc` `[L]`, `kt` `[E]`, `gamma` `[F T / L]`; `D` comes out in
/// `[L^2 / T]`.
///
/// ```
/// use dpd::params::kinetic_diffusivity;
/// use dpd::space::{D2, D3};
/// // n = 3, rc = 1, kT = 1, gamma = 4.5 (sigma = 3), s = 1/2.
/// let d3 = kinetic_diffusivity::<D3>(3.0, 1.0, 1.0, 4.5, 0.5)?;
/// let d2 = kinetic_diffusivity::<D2>(3.0, 1.0, 1.0, 4.5, 0.5)?;
/// assert!((d3 - 315.0 / (32.0 * std::f64::consts::PI * 27.0)).abs() < 1e-14); // 0.1161
/// assert!((d2 - 0.0884).abs() < 1e-4);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] unless `density`, `rc`, `kt`, `gamma` and `s` are positive and
/// finite.
pub fn kinetic_diffusivity<S: Space>(
    density: f64,
    rc: f64,
    kt: f64,
    gamma: f64,
    s: f64,
) -> Result<f64, Error> {
    let density = positive("number density n", density)?;
    let kt = positive("temperature kT", kt)?;
    let gamma = positive("friction gamma", gamma)?;
    let w = weight_integral::<S>(rc, s)?;
    derived_positive("diffusivity D", S::DIM as f64 * kt / (density * gamma * w))
}

/// The shear viscosity of kinetic theory (Marsh; no conservative force, `g = 1`) for
/// `w_D = (1 - r/rc)^s`:
///
/// `eta = d m kT / (2 gamma [w_D]_R) + gamma n^2 [R^2 w_D]_R / (2 d (d + 2))`
///
/// (eq 33 for `d = 3`). The first term is the kinetic (momentum transport) part, the second
/// the dissipative part; `1 / (d (d + 2))` is the directional average of `e_x^2 e_y^2`. For
/// `s = 1/2` in 3D it is eq 37,
/// `eta = 315 m kT^2 / (64 pi sigma^2 rc^3) + 256 pi sigma^2 n^2 rc^5 / (51975 kT)`.
///
/// `density` `[L^-d]`, `rc` `[L]`, `kt` `[E]`, `gamma` `[F T / L]`, `mass` `[M]`; `eta` comes
/// out in `[M L^(2-d) / T]` (`[F T / L^2]` in 3D, `[F T / L]` in 2D).
///
/// ```
/// use dpd::params::kinetic_viscosity;
/// use dpd::space::{D2, D3};
/// // The paper's 2D solvent of figure 15 (n = 3, sigma = 3, kT = 1, rc = 1, s = 1/2, m = 1);
/// // its simulated viscosity is 1.8935.
/// let eta2 = kinetic_viscosity::<D2>(3.0, 1.0, 1.0, 4.5, 0.5, 1.0)?;
/// let eta3 = kinetic_viscosity::<D3>(3.0, 1.0, 1.0, 4.5, 0.5, 1.0)?;
/// assert!((eta2 - 1.7483).abs() < 1e-4);
/// assert!((eta3 - 1.4274).abs() < 1e-4);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] unless `density`, `rc`, `kt`, `gamma`, `s` and `mass` are positive
/// and finite.
pub fn kinetic_viscosity<S: Space>(
    density: f64,
    rc: f64,
    kt: f64,
    gamma: f64,
    s: f64,
    mass: f64,
) -> Result<f64, Error> {
    let density = positive("number density n", density)?;
    let kt = positive("temperature kT", kt)?;
    let gamma = positive("friction gamma", gamma)?;
    let mass = positive("particle mass m", mass)?;
    let w0 = weight_integral::<S>(rc, s)?;
    let w2 = weight_second_moment::<S>(rc, s)?;
    let d = S::DIM as f64;
    derived_positive(
        "viscosity eta",
        d * mass * kt / (2.0 * gamma * w0) + gamma * density * density * w2 / (2.0 * d * (d + 2.0)),
    )
}

/// The Stokes-Einstein radius `a = kT / (6 pi D eta)` (eq 32) of a sphere with diffusion
/// coefficient `D` in a fluid of shear viscosity `eta` (stick boundary condition).
///
/// A 3D relation: `kt` `[E]`, `diffusivity` `[L^2 / T]`, `viscosity` `[F T / L^2]`; the radius
/// comes out in `[L]`. In 2D, `kT / (D eta)` is dimensionless and there is no Stokes drag on a
/// disc in an unbounded fluid (the Stokes paradox), so no 2D size is defined.
///
/// ```
/// use dpd::params::stokes_einstein_radius;
/// let a = stokes_einstein_radius(1.0, 1.0 / (6.0 * std::f64::consts::PI), 2.0)?;
/// assert!((a - 0.5).abs() < 1e-15);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] unless `kt`, `diffusivity` and `viscosity` are positive and finite.
pub fn stokes_einstein_radius(kt: f64, diffusivity: f64, viscosity: f64) -> Result<f64, Error> {
    let kt = positive("temperature kT", kt)?;
    let diffusivity = positive("diffusion coefficient D", diffusivity)?;
    let viscosity = positive("viscosity eta", viscosity)?;
    derived_positive(
        "Stokes-Einstein radius",
        kt / (6.0 * PI * diffusivity * viscosity),
    )
}

/// The size `a_eff` the dissipative and random forces give a solvent particle: the
/// Stokes-Einstein radius (eq 32) of a tagged particle with the kinetic-theory
/// [`kinetic_diffusivity`] and [`kinetic_viscosity`] of the 3D fluid, for
/// `w_D = (1 - r/rc)^s` and `gamma = sigma^2 / (2 kT)`.
///
/// For `s = 1/2` it is eq 38,
/// `a_eff = 56320 pi n sigma^4 rc^6 / (315 * 51975 m kT^3 + 64 * 256 pi^2 sigma^4 n^2 rc^8)`.
/// Like the paper's figures 2-4 this always uses the 3D forms, also for a 2D simulation: in 2D
/// `kT / (D eta)` is dimensionless (the Stokes paradox), so only the 3D size is defined. It is
/// an estimate of a trend, not a measured exclusion radius (the paper, section 4.2).
///
/// `density` `[L^-3]`, `rc` `[L]`, `kt` `[E]`, `sigma` `[F sqrt(T)]`, `mass` `[M]`; the size
/// comes out in `[L]`.
///
/// ```
/// use dpd::params::solvent_particle_size;
/// // Figure 2: m = 1, kT = 1, rc = 1, sigma = 3, s = 1/2; the size falls as n grows.
/// let at3 = solvent_particle_size(3.0, 1.0, 1.0, 3.0, 0.5, 1.0)?;
/// let at9 = solvent_particle_size(9.0, 1.0, 1.0, 3.0, 0.5, 1.0)?;
/// assert!((at3 - 0.3203).abs() < 1e-4);
/// assert!((at9 - 0.1197).abs() < 1e-4);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] unless `density`, `rc`, `kt`, `sigma`, `s` and `mass` are positive
/// and finite.
pub fn solvent_particle_size(
    density: f64,
    rc: f64,
    kt: f64,
    sigma: f64,
    s: f64,
    mass: f64,
) -> Result<f64, Error> {
    use crate::space::D3;
    let gamma = gamma_from_sigma(sigma, kt)?;
    let diffusivity = kinetic_diffusivity::<D3>(density, rc, kt, gamma, s)?;
    let viscosity = kinetic_viscosity::<D3>(density, rc, kt, gamma, s, mass)?;
    stokes_einstein_radius(kt, diffusivity, viscosity)
}
