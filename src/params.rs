//! Parameter design: the formulas that turn physical targets into DPD parameters.
//!
//! Every function here is a plain closed-form expression from the paper (sections 2, 4 and 5)
//! or its generalisation to any dimension `d` and any dissipative exponent `s`; the
//! derivations are in `docs/physics.md`. All quantities are in DPD reduced units: the user
//! picks the units of length `[L]`, mass `[M]` and energy `[E]` (commonly `rc = m = kT = 1`),
//! so that forces are in `[F] = [E / L]` and times in `[T] = [L] sqrt([M] / [E])`. A number
//! density `n` is particles per unit volume in 3D and per unit area in 2D. Functions whose form depends on the dimension are generic over a
//! [`Space`] ([`D2`](crate::space::D2) or [`D3`](crate::space::D3)).
//!
//! What is here:
//!
//! - the fluctuation-dissipation relation `kT = sigma^2 / (2 gamma)` (eq 8):
//!   [`gamma_from_sigma`], [`sigma_from_gamma`];
//! - the mean-field (`g(r) = 1`) equation of state of the linear soft repulsion (eqs 24-29):
//!   [`repulsion_from_compressibility`] (eqs 30, 31 for `kappa^-1 =`
//!   [`WATER_COMPRESSIBILITY`]), its inverse [`compressibility_from_repulsion`], and
//!   [`mean_field_pressure`];
//! - Marsh's kinetic theory for `w_D = (1 - r/rc)^s` with any `s` (eqs 33-37): the weight
//!   moments [`weight_integral`] `[w_D]_R` and [`weight_second_moment`] `[R^2 w_D]_R`, the
//!   self-diffusion coefficient [`kinetic_diffusivity`] and the shear viscosity
//!   [`kinetic_viscosity`];
//! - the Stokes-Einstein size [`stokes_einstein_radius`] (eq 32) and the solvent particle size
//!   [`solvent_particle_size`] (eq 38, any `s`);
//! - the mean interparticle spacing [`mean_spacing`] (section 5) and the volume fraction
//!   [`volume_fraction`] (eq 23).
//!
//! Invalid input (a non-positive or non-finite density, cutoff, `kT`, `gamma`, `sigma`, `s` or
//! mass, or a compressibility that would need `a <= 0`) gives an [`Error`], never a NaN.
//!
//! ```
//! use dpd::params::{
//!     WATER_COMPRESSIBILITY, gamma_from_sigma, repulsion_from_compressibility,
//!     solvent_particle_size,
//! };
//! use dpd::space::D2;
//! // The paper's 2D solvent at n = 3: sigma = 3, kT = 1, rc = 1, s = 1/2.
//! let gamma = gamma_from_sigma(3.0, 1.0)?;
//! let a = repulsion_from_compressibility::<D2>(3.0, 1.0, 1.0, WATER_COMPRESSIBILITY)?;
//! assert_eq!(gamma, 4.5);
//! assert!((a - 19.0731).abs() < 1e-4); // eq 30: 57.22 / n
//! // The size the dissipative and random forces give a particle (eq 38, 3D forms).
//! let size = solvent_particle_size(3.0, 1.0, 1.0, 3.0, 0.5, 1.0)?;
//! assert!((size - 0.3203).abs() < 1e-4);
//! # Ok::<(), dpd::Error>(())
//! ```
//!
//! Besides the input checks each function names, every result is checked too: valid inputs
//! that are too extreme together (a result that overflows, or a positive quantity that
//! underflows to zero) give [`Error::NotRepresentable`], never an infinite or zero answer.

use crate::error::{Error, derived_finite, derived_positive, finite, positive};
use crate::space::Space;
use std::f64::consts::PI;

/// The friction coefficient `gamma = sigma^2 / (2 kT)` from the noise amplitude `sigma` and the
/// temperature `kT` (the fluctuation-dissipation relation, eq 8).
///
/// `sigma` is in DPD units `[F sqrt(T)]`, `kT` in `[E]`; `gamma` comes out in `[F T / L]`.
///
/// ```
/// use dpd::params::gamma_from_sigma;
/// // The paper's sigma = 3 at kT = 1 (and kT = 1/2, figure 17).
/// assert_eq!(gamma_from_sigma(3.0, 1.0)?, 4.5);
/// assert_eq!(gamma_from_sigma(3.0, 0.5)?, 9.0);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] unless `sigma` and `kt` are positive and finite.
pub fn gamma_from_sigma(sigma: f64, kt: f64) -> Result<f64, Error> {
    let sigma = positive("noise amplitude sigma", sigma)?;
    let kt = positive("temperature kT", kt)?;
    derived_positive("friction gamma", sigma * sigma / (2.0 * kt))
}

/// The noise amplitude `sigma = sqrt(2 gamma kT)` from the friction `gamma` and the temperature
/// `kT` (eq 8).
///
/// `gamma` is in DPD units `[F T / L]`, `kT` in `[E]`; `sigma` comes out in `[F sqrt(T)]`.
///
/// ```
/// use dpd::params::sigma_from_gamma;
/// // gamma = 4.5 at kT = 1 is the paper's (and Groot and Warren's) sigma = 3.
/// assert_eq!(sigma_from_gamma(4.5, 1.0)?, 3.0);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] unless `gamma` and `kt` are positive and finite.
pub fn sigma_from_gamma(gamma: f64, kt: f64) -> Result<f64, Error> {
    let gamma = positive("friction gamma", gamma)?;
    let kt = positive("temperature kT", kt)?;
    derived_positive("noise amplitude sigma", (2.0 * gamma * kt).sqrt())
}

/// The dimensionless inverse isothermal compressibility `kappa^-1 = (1/kT) dp/dn` of water at
/// room temperature, as the paper states it (section 4.1): 15.98.
///
/// The paper's rounded constants 57.23 (eq 30) and 71.54 (eq 31) correspond to a slightly
/// larger value, about 15.983 (Groot and Warren's unrounded 15.9835); with 15.98 the same
/// formulas give 57.22 and 71.52. Pass your own value to [`repulsion_from_compressibility`] to
/// reproduce theirs exactly.
///
/// ```
/// use dpd::params::WATER_COMPRESSIBILITY;
/// assert_eq!(WATER_COMPRESSIBILITY, 15.98);
/// ```
pub const WATER_COMPRESSIBILITY: f64 = 15.98;

/// The area of the unit sphere in `d` dimensions, `S_d = 2 pi^(d/2) / Gamma(d/2)` (2 in 1D,
/// `2 pi` in 2D, `4 pi` in 3D), by the recursion `S_(d+2) = 2 pi S_d / d`.
fn unit_sphere_area(d: usize) -> f64 {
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
fn beta_integer_first(a: usize, b: f64) -> f64 {
    (1..a).fold(1.0 / b, |product, k| product * k as f64 / (b + k as f64))
}

/// `dp/dn - kT = a n c_d rc^(d+1)` with `c_d = S_d / (d (d+1) (d+2))`: the mean-field excess
/// compressibility per unit `a n rc^(d+1)` (`pi/12` in 2D, eq 26; `pi/15` in 3D, eq 28).
fn excess_compressibility_coefficient(d: usize) -> f64 {
    unit_sphere_area(d) / (d * (d + 1) * (d + 2)) as f64
}

/// The repulsion `a_ij` of the linear soft force (eqs 2, 9) that gives the fluid the
/// dimensionless compressibility `kappa^-1` in the mean-field approximation `g(r) = 1`
/// (eqs 24-29):
///
/// - 2D: `a = (kappa^-1 - 1) 12 kT / (pi n rc^3)` (eq 30 for water: `57.22 kT / (n rc^3)`),
/// - 3D: `a = (kappa^-1 - 1) 15 kT / (pi n rc^4)` (eq 31 for water: `71.52 kT / (n rc^4)`).
///
/// `density` is the number density `n` (`[L^-d]`), `rc` the cutoff `[L]`, `kt` the temperature
/// `[E]`; `a` comes out in force units `[F] = [E / L]`. Use [`WATER_COMPRESSIBILITY`] for the
/// paper's solvent.
///
/// ```
/// use dpd::params::{WATER_COMPRESSIBILITY, repulsion_from_compressibility};
/// use dpd::space::{D2, D3};
/// let a2 = repulsion_from_compressibility::<D2>(9.0, 1.0, 1.0, WATER_COMPRESSIBILITY)?;
/// let a3 = repulsion_from_compressibility::<D3>(3.0, 1.0, 1.0, WATER_COMPRESSIBILITY)?;
/// assert!((a2 - 6.3577).abs() < 1e-4); // 57.22 / 9
/// assert!((a3 - 23.8414).abs() < 1e-4); // 71.52 / 3; Groot and Warren round it to 25
/// // The state points of figures 6 and 7: a falls as rc^-3 and is proportional to kT.
/// let fig6 = repulsion_from_compressibility::<D2>(3.0, 2.0, 1.0, WATER_COMPRESSIBILITY)?;
/// let fig7 = repulsion_from_compressibility::<D2>(9.0, 1.0, 0.25, WATER_COMPRESSIBILITY)?;
/// assert!((fig6 - 2.3841).abs() < 1e-4); // 57.22 / (3 * 8)
/// assert!((fig7 - a2 / 4.0).abs() < 1e-12);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] for a non-positive or non-finite `density`, `rc` or `kt`;
/// [`Error::OutOfRange`] unless `kappa_inv` is finite and greater than 1 (an ideal gas has
/// `kappa^-1 = 1`; a softer fluid would need `a <= 0`).
pub fn repulsion_from_compressibility<S: Space>(
    density: f64,
    rc: f64,
    kt: f64,
    kappa_inv: f64,
) -> Result<f64, Error> {
    let density = positive("number density n", density)?;
    let rc = positive("cutoff rc", rc)?;
    let kt = positive("temperature kT", kt)?;
    if !(kappa_inv.is_finite() && kappa_inv > 1.0) {
        return Err(Error::OutOfRange {
            name: "compressibility kappa^-1",
            value: kappa_inv,
            range: "(1, infinity)",
        });
    }
    let d = S::DIM;
    derived_positive(
        "repulsion a",
        (kappa_inv - 1.0) * kt
            / (excess_compressibility_coefficient(d) * density * rc.powi(d as i32 + 1)),
    )
}

/// The dimensionless compressibility `kappa^-1 = (1/kT) dp/dn` (eq 29) of a fluid with linear
/// soft repulsion `a`, in the mean-field approximation `g(r) = 1`:
///
/// - 2D: `kappa^-1 = 1 + pi a n rc^3 / (12 kT)` (eq 26 into 29),
/// - 3D: `kappa^-1 = 1 + pi a n rc^4 / (15 kT)` (eq 28 into 29).
///
/// The inverse of [`repulsion_from_compressibility`]. `a` is a force `[F]` (any finite value;
/// `a = 0` is the ideal gas, `kappa^-1 = 1`), `density` `[L^-d]`, `rc` `[L]`, `kt` `[E]`.
///
/// ```
/// use dpd::params::compressibility_from_repulsion;
/// use dpd::space::D3;
/// // Groot and Warren's a = 25 at n = 3 in 3D.
/// let kappa_inv = compressibility_from_repulsion::<D3>(25.0, 3.0, 1.0, 1.0)?;
/// assert!((kappa_inv - (1.0 + 5.0 * std::f64::consts::PI)).abs() < 1e-12); // 16.708
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotFinite`] for a non-finite `a`; [`Error::NotPositive`] for a non-positive or
/// non-finite `density`, `rc` or `kt`.
pub fn compressibility_from_repulsion<S: Space>(
    a: f64,
    density: f64,
    rc: f64,
    kt: f64,
) -> Result<f64, Error> {
    let a = finite("repulsion a", a)?;
    let density = positive("number density n", density)?;
    let rc = positive("cutoff rc", rc)?;
    let kt = positive("temperature kT", kt)?;
    let d = S::DIM;
    derived_finite(
        "compressibility kappa^-1",
        1.0 + excess_compressibility_coefficient(d) * a * density * rc.powi(d as i32 + 1) / kt,
    )
}

/// The virial pressure of a fluid with linear soft repulsion `a` in the mean-field
/// approximation `g(r) = 1` (eq 24):
///
/// - 2D: `p = n kT + pi a n^2 rc^3 / 24` (eq 25),
/// - 3D: `p = n kT + pi a n^2 rc^4 / 30` (eq 27).
///
/// `a` is a force `[F]` (any finite value), `density` `[L^-d]`, `rc` `[L]`, `kt` `[E]`; the
/// pressure comes out in `[E / L^d]` (a force per length in 2D).
///
/// ```
/// use dpd::params::mean_field_pressure;
/// use dpd::space::D3;
/// let p = mean_field_pressure::<D3>(25.0, 3.0, 1.0, 1.0)?;
/// assert!((p - (3.0 + 7.5 * std::f64::consts::PI)).abs() < 1e-12); // 26.56
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotFinite`] for a non-finite `a`; [`Error::NotPositive`] for a non-positive or
/// non-finite `density`, `rc` or `kt`.
pub fn mean_field_pressure<S: Space>(a: f64, density: f64, rc: f64, kt: f64) -> Result<f64, Error> {
    let a = finite("repulsion a", a)?;
    let density = positive("number density n", density)?;
    let rc = positive("cutoff rc", rc)?;
    let kt = positive("temperature kT", kt)?;
    let d = S::DIM;
    // p - n kT = (1/2) n dp/dn excess: the excess pressure is quadratic in n.
    let excess =
        0.5 * excess_compressibility_coefficient(d) * a * density * density * rc.powi(d as i32 + 1);
    derived_finite("pressure p", density * kt + excess)
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{D2, D3};

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs())
    }

    /// Composite Simpson rule on `[a, b]` with `panels` (even) sub-intervals.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
        assert!(panels.is_multiple_of(2));
        let h = (b - a) / panels as f64;
        let mut sum = f(a) + f(b);
        for i in 1..panels {
            let weight = if i % 2 == 1 { 4.0 } else { 2.0 };
            sum += weight * f(a + i as f64 * h);
        }
        sum * h / 3.0
    }

    #[test]
    fn fluctuation_dissipation_round_trip() {
        for &(sigma, kt) in &[(3.0, 1.0), (3.0, 0.25), (1.7, 2.3)] {
            let gamma = gamma_from_sigma(sigma, kt).unwrap();
            assert!(close(sigma * sigma / (2.0 * gamma), kt, 1e-15));
            assert!(close(sigma_from_gamma(gamma, kt).unwrap(), sigma, 1e-15));
        }
        assert!(matches!(
            gamma_from_sigma(0.0, 1.0),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            gamma_from_sigma(3.0, -1.0),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            sigma_from_gamma(f64::NAN, 1.0),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            sigma_from_gamma(4.5, 0.0),
            Err(Error::NotPositive { .. })
        ));
    }

    #[test]
    fn unit_sphere_and_beta() {
        assert_eq!(unit_sphere_area(1), 2.0);
        assert!(close(unit_sphere_area(2), 2.0 * PI, 1e-15));
        assert!(close(unit_sphere_area(3), 4.0 * PI, 1e-15));
        assert!(close(unit_sphere_area(4), 2.0 * PI * PI, 1e-15));
        // B(3, 3/2) = 16/105, B(5, 3/2) = 256/3465, B(a, 1) = 1/a.
        assert!(close(beta_integer_first(3, 1.5), 16.0 / 105.0, 1e-15));
        assert!(close(beta_integer_first(5, 1.5), 256.0 / 3465.0, 1e-15));
        assert!(close(beta_integer_first(4, 1.0), 0.25, 1e-15));
    }

    #[test]
    fn water_repulsion_matches_paper_constants() {
        // Eqs 30 and 31 print 57.23 and 71.54. With kappa^-1 = 15.98 the formulas give
        // 14.98 * 12 / pi = 57.2195 and 14.98 * 15 / pi = 71.5244: the paper's constants were
        // rounded from kappa^-1 ~ 15.983 (Groot and Warren's unrounded 15.9835), so they agree
        // only to 0.03 %; 5e-4 relative covers that rounding and nothing more.
        let a2 =
            repulsion_from_compressibility::<D2>(1.0, 1.0, 1.0, WATER_COMPRESSIBILITY).unwrap();
        let a3 =
            repulsion_from_compressibility::<D3>(1.0, 1.0, 1.0, WATER_COMPRESSIBILITY).unwrap();
        assert!(close(a2, 57.23, 5e-4), "{a2}");
        assert!(close(a3, 71.54, 5e-4), "{a3}");
        assert!(close(a2, 14.98 * 12.0 / PI, 1e-14));
        assert!(close(a3, 14.98 * 15.0 / PI, 1e-14));
        // With the unrounded 15.9835 both constants come out to the paper's two decimals.
        let a2 = repulsion_from_compressibility::<D2>(1.0, 1.0, 1.0, 15.9835).unwrap();
        let a3 = repulsion_from_compressibility::<D3>(1.0, 1.0, 1.0, 15.9835).unwrap();
        assert!((a2 - 57.23).abs() < 0.005, "{a2}");
        assert!((a3 - 71.54).abs() < 0.005, "{a3}");
    }

    #[test]
    fn repulsion_scaling_with_density_cutoff_temperature() {
        let kappa = WATER_COMPRESSIBILITY;
        for &(n, rc, kt) in &[
            (3.0, 1.0, 1.0),
            (9.0, 1.0, 1.0),
            (3.0, 2.0, 1.0),
            (4.0, 1.5, 0.25),
        ] {
            let a2 = repulsion_from_compressibility::<D2>(n, rc, kt, kappa).unwrap();
            let a3 = repulsion_from_compressibility::<D3>(n, rc, kt, kappa).unwrap();
            assert!(close(
                a2,
                (kappa - 1.0) * 12.0 * kt / (PI * n * rc.powi(3)),
                1e-14
            ));
            assert!(close(
                a3,
                (kappa - 1.0) * 15.0 * kt / (PI * n * rc.powi(4)),
                1e-14
            ));
        }
    }

    #[test]
    fn compressibility_round_trips() {
        for &(n, rc, kt, a) in &[
            (3.0, 1.0, 1.0, 25.0),
            (9.0, 1.0, 0.5, 3.1),
            (3.0, 2.0, 1.0, 1.2),
        ] {
            let k2 = compressibility_from_repulsion::<D2>(a, n, rc, kt).unwrap();
            let k3 = compressibility_from_repulsion::<D3>(a, n, rc, kt).unwrap();
            assert!(close(
                k2,
                1.0 + PI * a * n * rc.powi(3) / (12.0 * kt),
                1e-14
            ));
            assert!(close(
                k3,
                1.0 + PI * a * n * rc.powi(4) / (15.0 * kt),
                1e-14
            ));
            let back2 = repulsion_from_compressibility::<D2>(n, rc, kt, k2).unwrap();
            let back3 = repulsion_from_compressibility::<D3>(n, rc, kt, k3).unwrap();
            assert!(close(back2, a, 1e-14), "{back2} vs {a}");
            assert!(close(back3, a, 1e-14), "{back3} vs {a}");
        }
        // kappa -> a -> kappa as well.
        let a = repulsion_from_compressibility::<D3>(3.0, 1.0, 1.0, WATER_COMPRESSIBILITY).unwrap();
        let k = compressibility_from_repulsion::<D3>(a, 3.0, 1.0, 1.0).unwrap();
        assert!(close(k, WATER_COMPRESSIBILITY, 1e-14));
        assert_eq!(
            compressibility_from_repulsion::<D2>(0.0, 3.0, 1.0, 1.0).unwrap(),
            1.0
        );
    }

    #[test]
    fn pressure_matches_eqs_25_27_and_its_derivative_is_the_compressibility() {
        let (a, rc, kt) = (18.0, 1.3, 0.7);
        for &n in &[1.0, 3.0, 9.0] {
            let p2 = mean_field_pressure::<D2>(a, n, rc, kt).unwrap();
            let p3 = mean_field_pressure::<D3>(a, n, rc, kt).unwrap();
            assert!(close(
                p2,
                n * kt + PI / 24.0 * a * n * n * rc.powi(3),
                1e-14
            ));
            assert!(close(
                p3,
                n * kt + PI / 30.0 * a * n * n * rc.powi(4),
                1e-14
            ));
            // Central difference of p (quadratic in n, so exact up to round-off).
            let h = 1e-3;
            let dp2 = (mean_field_pressure::<D2>(a, n + h, rc, kt).unwrap()
                - mean_field_pressure::<D2>(a, n - h, rc, kt).unwrap())
                / (2.0 * h);
            let dp3 = (mean_field_pressure::<D3>(a, n + h, rc, kt).unwrap()
                - mean_field_pressure::<D3>(a, n - h, rc, kt).unwrap())
                / (2.0 * h);
            let k2 = compressibility_from_repulsion::<D2>(a, n, rc, kt).unwrap();
            let k3 = compressibility_from_repulsion::<D3>(a, n, rc, kt).unwrap();
            assert!(close(dp2 / kt, k2, 1e-9));
            assert!(close(dp3 / kt, k3, 1e-9));
        }
    }

    #[test]
    fn pressure_matches_the_virial_integral() {
        // Eq 24 with g = 1: p = n kT + n^2 / (2d) ∫ d^dr r F_C(r), by quadrature. Simpson is
        // exact for the cubic 2D integrand; for the quartic 3D one its error is O(h^4), about
        // 1e-12 relative at 1000 panels.
        let (a, n, rc, kt) = (25.0, 3.0, 1.4, 1.0);
        let f = |r: f64| r * a * (1.0 - r / rc);
        let i2 = simpson(|r| 2.0 * PI * r * f(r), 0.0, rc, 100);
        let i3 = simpson(|r| 4.0 * PI * r * r * f(r), 0.0, rc, 1000);
        let p2 = mean_field_pressure::<D2>(a, n, rc, kt).unwrap();
        let p3 = mean_field_pressure::<D3>(a, n, rc, kt).unwrap();
        assert!(close(p2, n * kt + n * n / 4.0 * i2, 1e-12));
        assert!(close(p3, n * kt + n * n / 6.0 * i3, 1e-10));
    }

    #[test]
    fn compressibility_errors() {
        let water = WATER_COMPRESSIBILITY;
        for kappa in [1.0, 0.5, -3.0, f64::NAN, f64::INFINITY] {
            assert!(
                matches!(
                    repulsion_from_compressibility::<D2>(3.0, 1.0, 1.0, kappa),
                    Err(Error::OutOfRange { .. })
                ),
                "{kappa}"
            );
        }
        assert!(matches!(
            repulsion_from_compressibility::<D3>(0.0, 1.0, 1.0, water),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            repulsion_from_compressibility::<D3>(3.0, -1.0, 1.0, water),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            repulsion_from_compressibility::<D3>(3.0, 1.0, 0.0, water),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            compressibility_from_repulsion::<D2>(f64::NAN, 3.0, 1.0, 1.0),
            Err(Error::NotFinite { .. })
        ));
        assert!(matches!(
            compressibility_from_repulsion::<D2>(25.0, 3.0, 1.0, f64::INFINITY),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            mean_field_pressure::<D3>(25.0, -3.0, 1.0, 1.0),
            Err(Error::NotPositive { .. })
        ));
    }

    #[test]
    fn weight_moments_match_quadrature() {
        // The integrand (1 - r/rc)^s has an r = rc endpoint singularity in its derivative for
        // s < 1, which limits Simpson to O(h^(1+s)); 10^6 panels keep the error below 1e-7
        // relative for s = 0.3, so 1e-6 is a safe tolerance.
        let panels = 1_000_000;
        for &rc in &[1.0, 1.7] {
            for &s in &[0.5, 1.0, 2.0, 0.3] {
                let w = |r: f64| (1.0 - r / rc).max(0.0).powf(s);
                let w0_2 = simpson(|r| 2.0 * PI * r * w(r), 0.0, rc, panels);
                let w2_2 = simpson(|r| 2.0 * PI * r.powi(3) * w(r), 0.0, rc, panels);
                let w0_3 = simpson(|r| 4.0 * PI * r * r * w(r), 0.0, rc, panels);
                let w2_3 = simpson(|r| 4.0 * PI * r.powi(4) * w(r), 0.0, rc, panels);
                let cases = [
                    (weight_integral::<D2>(rc, s).unwrap(), w0_2),
                    (weight_second_moment::<D2>(rc, s).unwrap(), w2_2),
                    (weight_integral::<D3>(rc, s).unwrap(), w0_3),
                    (weight_second_moment::<D3>(rc, s).unwrap(), w2_3),
                ];
                for (exact, numeric) in cases {
                    assert!(
                        close(exact, numeric, 1e-6),
                        "rc {rc} s {s}: {exact} vs {numeric}"
                    );
                }
            }
        }
    }

    #[test]
    fn weight_moments_closed_forms() {
        // Integer s: B(d, s + 1) = (d - 1)! s! / (d + s)!.
        assert!(close(
            weight_integral::<D3>(1.0, 1.0).unwrap(),
            4.0 * PI / 12.0,
            1e-15
        ));
        assert!(close(
            weight_integral::<D2>(1.0, 2.0).unwrap(),
            2.0 * PI / 12.0,
            1e-15
        ));
        assert!(close(
            weight_second_moment::<D3>(1.0, 2.0).unwrap(),
            4.0 * PI * 2.0 / 210.0,
            1e-15
        ));
        assert!(matches!(
            weight_integral::<D2>(1.0, 0.0),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            weight_second_moment::<D3>(0.0, 0.5),
            Err(Error::NotPositive { .. })
        ));
    }

    /// Eq 36: D = 315/(32 pi) kT^2 / (sigma^2 n rc^3).
    fn eq36(n: f64, rc: f64, kt: f64, sigma: f64) -> f64 {
        315.0 / (32.0 * PI) * kt * kt / (sigma * sigma * n * rc.powi(3))
    }

    /// Eq 37: eta = 315/(64 pi) m kT^2/(sigma^2 rc^3) + 256 pi/51975 sigma^2 n^2 rc^5 / kT.
    fn eq37(n: f64, rc: f64, kt: f64, sigma: f64, m: f64) -> f64 {
        315.0 / (64.0 * PI) * m * kt * kt / (sigma * sigma * rc.powi(3))
            + 256.0 * PI / 51975.0 * sigma * sigma * n * n * rc.powi(5) / kt
    }

    /// Eq 38.
    fn eq38(n: f64, rc: f64, kt: f64, sigma: f64, m: f64) -> f64 {
        let s4 = sigma.powi(4);
        56320.0 * PI * n * s4 * rc.powi(6)
            / (315.0 * 51975.0 * m * kt.powi(3) + 64.0 * 256.0 * PI * PI * s4 * n * n * rc.powi(8))
    }

    const PAPER_CASES: [(f64, f64, f64, f64, f64); 6] = [
        // (n, rc, kT, sigma, m)
        (3.0, 1.0, 1.0, 3.0, 1.0),
        (9.0, 1.0, 1.0, 3.0, 1.0),
        (4.0, 2.0, 1.0, 3.0, 1.0),
        (4.0, 1.0, 0.25, 3.0, 1.0),
        (3.0, 4.0, 0.5, 3.0, 1.0),
        (5.0, 1.3, 1.7, 2.1, 0.6),
    ];

    #[test]
    fn half_power_3d_reduces_to_eqs_36_to_38() {
        for (n, rc, kt, sigma, m) in PAPER_CASES {
            let gamma = gamma_from_sigma(sigma, kt).unwrap();
            let d = kinetic_diffusivity::<D3>(n, rc, kt, gamma, 0.5).unwrap();
            let eta = kinetic_viscosity::<D3>(n, rc, kt, gamma, 0.5, m).unwrap();
            let size = solvent_particle_size(n, rc, kt, sigma, 0.5, m).unwrap();
            assert!(close(d, eq36(n, rc, kt, sigma), 1e-14), "{d}");
            assert!(close(eta, eq37(n, rc, kt, sigma, m), 1e-14), "{eta}");
            assert!(close(size, eq38(n, rc, kt, sigma, m), 1e-13), "{size}");
            assert!(close(
                size,
                stokes_einstein_radius(kt, d, eta).unwrap(),
                1e-15
            ));
        }
    }

    #[test]
    fn kinetic_theory_in_general_dimension() {
        // D = d kT / (n gamma [w]), eta = d m kT / (2 gamma [w]) + gamma n^2 [R^2 w] / (2d(d+2)),
        // with the 2D s = 1/2 moments 8 pi rc^2/15 and 64 pi rc^4/315 written out.
        let (n, rc, kt, gamma, m) = (3.0, 1.5, 0.8, 4.5, 1.2);
        let w0 = 8.0 * PI * rc * rc / 15.0;
        let w2 = 64.0 * PI * rc.powi(4) / 315.0;
        let d = kinetic_diffusivity::<D2>(n, rc, kt, gamma, 0.5).unwrap();
        let eta = kinetic_viscosity::<D2>(n, rc, kt, gamma, 0.5, m).unwrap();
        assert!(close(d, 2.0 * kt / (n * gamma * w0), 1e-14));
        assert!(close(
            eta,
            m * kt / (gamma * w0) + gamma * n * n * w2 / 16.0,
            1e-14
        ));
        // Groot and Warren's s = 2, 3D: [w] = 4 pi rc^3 / 30, [R^2 w] = 4 pi rc^5 * 2 / 210.
        let w0 = 4.0 * PI * rc.powi(3) / 30.0;
        let w2 = 8.0 * PI * rc.powi(5) / 210.0;
        let d = kinetic_diffusivity::<D3>(n, rc, kt, gamma, 2.0).unwrap();
        let eta = kinetic_viscosity::<D3>(n, rc, kt, gamma, 2.0, m).unwrap();
        assert!(close(d, 3.0 * kt / (n * gamma * w0), 1e-14));
        assert!(close(
            eta,
            1.5 * m * kt / (gamma * w0) + gamma * n * n * w2 / 30.0,
            1e-14
        ));
    }

    #[test]
    fn figure_15_solvent_viscosity() {
        // The paper reports a simulated 2D solvent viscosity of 1.8935 at rc = 1 and 25.2018 at
        // rc = 2 (n = 3, sigma = 3, kT = 1, s = 1/2). Kinetic theory has no conservative force
        // and g = 1, so it is not expected to agree exactly; these pin the numbers reported in
        // docs/physics.md.
        let gamma = gamma_from_sigma(3.0, 1.0).unwrap();
        let eta = |rc: f64, two_d: bool| {
            if two_d {
                kinetic_viscosity::<D2>(3.0, rc, 1.0, gamma, 0.5, 1.0).unwrap()
            } else {
                kinetic_viscosity::<D3>(3.0, rc, 1.0, gamma, 0.5, 1.0).unwrap()
            }
        };
        assert!(
            (eta(1.0, true) - 1.748305).abs() < 1e-6,
            "{}",
            eta(1.0, true)
        );
        assert!(
            (eta(1.0, false) - 1.427449).abs() < 1e-6,
            "{}",
            eta(1.0, false)
        );
        assert!(
            (eta(2.0, true) - 25.883977).abs() < 1e-6,
            "{}",
            eta(2.0, true)
        );
        assert!(
            (eta(2.0, false) - 40.129698).abs() < 1e-6,
            "{}",
            eta(2.0, false)
        );
    }

    #[test]
    fn kinetic_errors() {
        assert!(matches!(
            kinetic_diffusivity::<D3>(0.0, 1.0, 1.0, 4.5, 0.5),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            kinetic_diffusivity::<D3>(3.0, 1.0, 1.0, 0.0, 0.5),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            kinetic_diffusivity::<D2>(3.0, 1.0, 1.0, 4.5, -0.5),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            kinetic_viscosity::<D3>(3.0, 1.0, 1.0, 4.5, 0.5, 0.0),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            kinetic_viscosity::<D2>(3.0, f64::NAN, 1.0, 4.5, 0.5, 1.0),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            solvent_particle_size(3.0, 1.0, 1.0, 0.0, 0.5, 1.0),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            solvent_particle_size(3.0, 1.0, 0.0, 3.0, 0.5, 1.0),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            stokes_einstein_radius(1.0, 0.0, 1.0),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            stokes_einstein_radius(1.0, 1.0, -1.0),
            Err(Error::NotPositive { .. })
        ));
    }

    #[test]
    fn mean_spacing_and_figure_8() {
        let d_bar = mean_spacing::<D2>(9.0).unwrap();
        assert!(close(d_bar, 1.0 / 3.0, 1e-15));
        assert!((0.25 * d_bar - 0.0833).abs() < 5e-5);
        // Section 5's definition with n_i = n^(1/d) along every axis.
        for n in [3.0, 4.5, 9.0] {
            let n_i2: f64 = f64::sqrt(n);
            let n_i3: f64 = f64::cbrt(n);
            assert!(close(
                mean_spacing::<D2>(n).unwrap(),
                (1.0 / n_i2 + 1.0 / n_i2) / 2.0,
                1e-15
            ));
            assert!(close(
                mean_spacing::<D3>(n).unwrap(),
                3.0 / n_i3 / 3.0,
                1e-15
            ));
        }
        assert!(matches!(
            mean_spacing::<D3>(0.0),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            mean_spacing::<D2>(f64::INFINITY),
            Err(Error::NotPositive { .. })
        ));
    }

    #[test]
    fn volume_fraction_eq_23() {
        assert_eq!(volume_fraction(0, 10).unwrap(), 0.0);
        assert_eq!(volume_fraction(10, 0).unwrap(), 1.0);
        assert_eq!(volume_fraction(1, 3).unwrap(), 0.25);
        assert!(matches!(
            volume_fraction(0, 0),
            Err(Error::NotPositive { .. })
        ));
    }
}
