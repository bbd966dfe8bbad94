//! The mean-field (`g(r) = 1`) equation of state of the linear soft repulsion (eqs 24-31):
//! the repulsion for a target compressibility, its inverse and the pressure.

use super::geometry::unit_sphere_area;
use crate::error::{Error, derived_finite, derived_positive, finite, positive};
use crate::space::Space;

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
