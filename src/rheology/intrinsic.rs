//! The intrinsic viscosity measured: from one dilute suspension, from a Huggins fit over
//! several, and its dependence on the colloid's radius through a slip length; the particle
//! Reynolds number that says whether a sheared measurement is inertia-free.
//!
//! # Einstein with slip
//!
//! A sphere (3D) or disc (2D) of radius `R` whose surface obeys Navier's condition (the slip
//! velocity is `b` times the shear rate at the wall, `b` the slip length) in a pure strain
//! `u = E . x` of a Stokes flow has the stresslet of a no-slip particle times
//! `(1 + 2 b / R) / (1 + (d + 2) b / R)`, so
//!
//! `[eta](R) = [eta]_inf (1 + 2 b / R) / (1 + (d + 2) b / R)`
//!
//! with `[eta]_inf` Einstein's 5/2 (3D) or 2 (2D). The derivation (the biharmonic stream
//! function of each dimension) is in docs/physics.md, section 11: `b = 0` is Einstein,
//! `b -> infinity` the bubble, `[eta] = 1` in both dimensions. The stresslet of a slip sphere
//! in a linear flow is also derived, with Lamb's general solution, by K. Ichiki, A. E. Kobryn
//! and A. Kovalenko, arXiv:1302.0461 (the Faxen law of a slip sphere's stresslet); the
//! derivation here is the crate's own.
//! [`fit_slip_intrinsic_viscosity`] fits `[eta]_inf` and `b` to `[eta]` measured at several
//! radii; its `b` also absorbs, to first order in `1 / R`, any offset of the hydrodynamic radius
//! from the radius that defined `phi`.

use super::{Data, Measured, ViscosityPoint, inverse};
use crate::error::{Error, FitError, derived_finite, finite, positive};
use crate::space::Space;

/// The intrinsic viscosity `[eta] = (eta_r - 1) / phi` of one dilute suspension (both
/// dimensionless), with its standard error propagated to first order from the two independent
/// errors: `s^2 = (s_eta / phi)^2 + ((eta_r - 1) s_phi / phi^2)^2`.
///
/// ```
/// use dpd::observe::Measured;
/// use dpd::rheology::measured_intrinsic_viscosity;
/// let eta = measured_intrinsic_viscosity(Measured::new(1.1, 0.02)?, Measured::new(0.05, 0.001)?)?;
/// assert!((eta.value - 2.0).abs() < 1e-12);
/// // 0.02 / 0.05 = 0.4 and 0.1 * 0.001 / 0.05^2 = 0.04
/// assert!((eta.standard_error - 0.4f64.hypot(0.04)).abs() < 1e-12);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::OutOfRange`] for a volume fraction outside `(0, 1)` or a bad standard error;
/// [`Error::NotFinite`] for a non-finite relative viscosity.
pub fn measured_intrinsic_viscosity(
    relative_viscosity: Measured,
    volume_fraction: Measured,
) -> Result<Measured, Error> {
    relative_viscosity.check("relative viscosity")?;
    volume_fraction.check("volume fraction")?;
    let phi = volume_fraction.value;
    if !(phi > 0.0 && phi < 1.0) {
        return Err(Error::OutOfRange {
            name: "volume fraction phi",
            value: phi,
            range: "(0, 1)",
        });
    }
    let excess = relative_viscosity.value - 1.0;
    Ok(Measured {
        value: excess / phi,
        standard_error: (relative_viscosity.standard_error / phi)
            .hypot(excess * volume_fraction.standard_error / (phi * phi)),
    })
}

/// The particle Reynolds number `rho gamma_dot R^2 / eta` of a colloid of radius `R` in a
/// solvent of mass density `rho` (mass / length^d) and viscosity `eta` sheared at
/// `gamma_dot`: the ratio of inertial to viscous stresses at the particle's scale. Einstein's
/// law is its limit `Re -> 0`; the first correction is of order `Re^(3/2)` in 3D.
///
/// ```
/// use dpd::rheology::particle_reynolds_number;
/// // The paper's 2D solvent (n = 9, m = 1, eta = 13.9) at gamma_dot = 0.05 about R = 3.
/// let re = particle_reynolds_number(9.0, 0.05, 3.0, 13.9)?;
/// assert!((re - 0.2914).abs() < 1e-4);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] for a density, radius or viscosity that is not positive and finite;
/// [`Error::NotFinite`] for a non-finite shear rate.
pub fn particle_reynolds_number(
    mass_density: f64,
    shear_rate: f64,
    radius: f64,
    viscosity: f64,
) -> Result<f64, Error> {
    let rho = positive("mass density", mass_density)?;
    let r = positive("radius", radius)?;
    let eta = positive("viscosity", viscosity)?;
    let rate = finite("shear rate", shear_rate)?;
    derived_finite("particle Reynolds number", rho * rate.abs() * r * r / eta)
}

/// The result of a Huggins fit ([`fit_huggins`]).
///
/// ```
/// use dpd::observe::Measured;
/// use dpd::rheology::{ViscosityPoint, fit_huggins};
/// let points: Vec<ViscosityPoint> = [0.02, 0.05, 0.1, 0.15]
///     .iter()
///     .map(|&phi: &f64| {
///         let eta = 1.0 + 2.0 * phi + 0.8 * 4.0 * phi * phi;
///         ViscosityPoint::new(phi, Measured { value: eta, standard_error: 0.01 })
///     })
///     .collect();
/// let fit = fit_huggins(&points)?;
/// assert!((fit.intrinsic_viscosity.value - 2.0).abs() < 1e-9);
/// assert!((fit.huggins_coefficient.value - 0.8).abs() < 1e-9);
/// assert_eq!(fit.degrees_of_freedom, 2);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HugginsFit {
    /// `[eta]` and its standard error.
    pub intrinsic_viscosity: Measured,
    /// The Huggins coefficient `k_H` and its standard error.
    pub huggins_coefficient: Measured,
    /// `chi^2` at the optimum.
    pub chi_square: f64,
    /// The number of points less 2, `>= 1`.
    pub degrees_of_freedom: usize,
}

/// Fits Huggins' `eta_r = 1 + [eta] phi + k_H [eta]^2 phi^2` to the points by weighted least
/// squares (weights `1 / sigma_i^2`). The model is linear in `c_1 = [eta]` and
/// `c_2 = k_H [eta]^2`, so the fit is the exact solution of the 2 x 2 normal equations; the
/// covariance of `(c_1, c_2)` is their inverse, and `k_H = c_2 / c_1^2` has the first-order
/// error of its gradient `(-2 c_2 / c_1^3, 1 / c_1^2)`. Use it over `phi <= 0.15` or so,
/// where the third order does not show.
///
/// # Errors
/// [`Error::Fit`] for fewer than 3 points, points all at `phi = 0` or otherwise not
/// determining both coefficients (one `phi`), or a fitted `[eta] = 0`; the errors of the
/// points' checks (`phi` in `[0, 1)`, a positive standard error), as for the
/// Krieger-Dougherty fits.
pub fn fit_huggins(points: &[ViscosityPoint]) -> Result<HugginsFit, Error> {
    let data = Data::new(points, 2)?;
    let rows = data.phi.iter().zip(&data.eta).zip(&data.weight);
    let (c, cov) = linear_least_squares(
        rows.map(|((&phi, &eta), &weight)| ([phi, phi * phi], eta - 1.0, weight * weight)),
    )?;
    if c[0] == 0.0 {
        return Err(Error::Fit(FitError::ZeroIntrinsicViscosity));
    }
    let var_k = propagated_variance([-2.0 * c[1] / c[0].powi(3), 1.0 / (c[0] * c[0])], cov);
    let chi_square = points
        .iter()
        .map(|p| {
            let phi = p.volume_fraction;
            let r = (1.0 + c[0] * phi + c[1] * phi * phi - p.relative_viscosity.value)
                / p.relative_viscosity.standard_error;
            r * r
        })
        .sum();
    Ok(HugginsFit {
        intrinsic_viscosity: Measured {
            value: c[0],
            standard_error: cov[0][0].sqrt(),
        },
        huggins_coefficient: Measured {
            value: derived_finite("Huggins coefficient", c[1] / (c[0] * c[0]))?,
            standard_error: var_k.sqrt(),
        },
        chi_square,
        degrees_of_freedom: points.len() - 2,
    })
}

/// Einstein's intrinsic viscosity of a slipping sphere (3D) or disc (2D) of radius `R` with
/// the Navier slip length `b` (both DPD lengths):
/// `[eta] = [eta]_E (1 + 2 b / R) / (1 + (d + 2) b / R)`, with `[eta]_E` the no-slip value of
/// [`intrinsic_viscosity`](super::intrinsic_viscosity) (see
/// docs/physics.md, section 11).
///
/// ```
/// use dpd::rheology::einstein_with_slip;
/// use dpd::space::{D2, D3};
/// assert_eq!(einstein_with_slip::<D3>(3.0, 0.0)?, 2.5); // no slip: Einstein
/// assert!((einstein_with_slip::<D3>(1.0, 1e12)? - 1.0).abs() < 1e-9); // a bubble
/// assert!((einstein_with_slip::<D2>(1.0, 1e12)? - 1.0).abs() < 1e-9);
/// // 2D, b = R / 2: 2 (1 + 1) / (1 + 2) = 4/3
/// assert!((einstein_with_slip::<D2>(2.0, 1.0)? - 4.0 / 3.0).abs() < 1e-15);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] for a radius that is not positive and finite; [`Error::OutOfRange`]
/// for a negative or non-finite slip length.
pub fn einstein_with_slip<S: Space>(radius: f64, slip_length: f64) -> Result<f64, Error> {
    let r = positive("radius", radius)?;
    if !(slip_length.is_finite() && slip_length >= 0.0) {
        return Err(Error::OutOfRange {
            name: "slip length",
            value: slip_length,
            range: "[0, inf)",
        });
    }
    Ok(super::intrinsic_viscosity::<S>() * slip_factor(S::DIM, slip_length / r))
}

/// The dilute intrinsic viscosity `[eta]` from `[eta]_phi = (eta_r - 1) / phi` measured at one
/// volume fraction `phi`, with a Huggins coefficient `k_H` measured elsewhere (e.g. by
/// [`fit_huggins`] over several `phi` of the same colloid at a smaller radius): the root of
/// Huggins' `[eta]_phi = [eta] + k_H [eta]^2 phi`,
/// `[eta] = 2 [eta]_phi / (1 + sqrt(1 + 4 k_H phi [eta]_phi))` (the form without
/// cancellation). The two errors, taken independent, enter to first order through
/// `d[eta]/d[eta]_phi = 1 / (1 + 2 k_H phi [eta])` and
/// `d[eta]/dk_H = -phi [eta]^2 / (1 + 2 k_H phi [eta])`.
///
/// ```
/// use dpd::observe::Measured;
/// use dpd::rheology::dilute_intrinsic_viscosity;
/// // [eta] = 2, k_H = 0.8 at phi = 0.1: [eta]_phi = 2 + 0.8 * 4 * 0.1 = 2.32.
/// let dilute = dilute_intrinsic_viscosity(
///     Measured::new(2.32, 0.1)?,
///     0.1,
///     Measured::new(0.8, 0.0)?,
/// )?;
/// assert!((dilute.value - 2.0).abs() < 1e-12);
/// assert!((dilute.standard_error - 0.1 / 1.32).abs() < 1e-12);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::OutOfRange`] for `phi` outside `(0, 1)`, a bad standard error, or
/// `1 + 4 k_H phi [eta]_phi < 0` (no real root); [`Error::NotFinite`] for a non-finite value.
pub fn dilute_intrinsic_viscosity(
    measured: Measured,
    volume_fraction: f64,
    huggins_coefficient: Measured,
) -> Result<Measured, Error> {
    measured.check("intrinsic viscosity at phi")?;
    huggins_coefficient.check("Huggins coefficient")?;
    let phi = finite("volume fraction phi", volume_fraction)?;
    if !(phi > 0.0 && phi < 1.0) {
        return Err(Error::OutOfRange {
            name: "volume fraction phi",
            value: phi,
            range: "(0, 1)",
        });
    }
    let (m, k) = (measured.value, huggins_coefficient.value);
    let discriminant = 1.0 + 4.0 * k * phi * m;
    if discriminant < 0.0 {
        return Err(Error::OutOfRange {
            name: "1 + 4 k_H phi [eta]_phi",
            value: discriminant,
            range: "[0, inf)",
        });
    }
    let dilute = 2.0 * m / (1.0 + discriminant.sqrt());
    let slope = 1.0 + 2.0 * k * phi * dilute;
    let error = (measured.standard_error / slope)
        .hypot(phi * dilute * dilute * huggins_coefficient.standard_error / slope);
    Ok(Measured {
        value: derived_finite("dilute intrinsic viscosity", dilute)?,
        standard_error: derived_finite("standard error of the dilute intrinsic viscosity", error)?,
    })
}

/// `(1 + 2 x) / (1 + (d + 2) x)` for `x = b / R`.
fn slip_factor(dim: usize, x: f64) -> f64 {
    (1.0 + 2.0 * x) / (1.0 + (dim as f64 + 2.0) * x)
}

/// One measured intrinsic viscosity at a colloid radius (DPD length), for
/// [`fit_slip_intrinsic_viscosity`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadiusPoint {
    /// The radius `R` that defined the volume fraction (e.g. the effective radius).
    pub radius: f64,
    /// `[eta]` at that radius with its standard error.
    pub intrinsic_viscosity: Measured,
}

/// The result of [`fit_slip_intrinsic_viscosity`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipFit {
    /// `[eta]_inf`, the limit `R -> infinity`, with its standard error.
    pub limit: Measured,
    /// The slip length `b` (DPD length) with its standard error.
    pub slip_length: Measured,
    /// The correlation coefficient of the two estimates.
    pub correlation: f64,
    /// `chi^2` at the optimum.
    pub chi_square: f64,
    /// The number of points less 2 (0 for two points: an exact fit, no test of the model).
    pub degrees_of_freedom: usize,
}

/// Fits `[eta](R) = [eta]_inf (1 + 2 b / R) / (1 + (d + 2) b / R)` (docs/physics.md, section 11)
/// for the dimension `S` to `[eta]` measured at two or more radii, by weighted least squares
/// over `[eta]_inf` and `b >= 0`. The model is linear in `[eta]_inf`, which is eliminated
/// exactly for each `b`; `b` is found by a scan over `b / R_min` from 0 to `10^4` (logarithmic
/// above `10^-4`), a golden-section search about the scan's best and the standard errors from
/// the curvature `(J^T W J)^-1` at the optimum, as in the Krieger-Dougherty fits.
///
/// ```
/// use dpd::observe::Measured;
/// use dpd::rheology::{RadiusPoint, einstein_with_slip, fit_slip_intrinsic_viscosity};
/// use dpd::space::D2;
/// let points: Vec<RadiusPoint> = [2.0, 3.0, 4.0, 6.0]
///     .iter()
///     .map(|&r| RadiusPoint {
///         radius: r,
///         intrinsic_viscosity: Measured::new(einstein_with_slip::<D2>(r, 0.8).unwrap(), 0.1).unwrap(),
///     })
///     .collect();
/// let fit = fit_slip_intrinsic_viscosity::<D2>(&points)?;
/// assert!((fit.limit.value - 2.0).abs() < 1e-6);
/// assert!((fit.slip_length.value - 0.8).abs() < 1e-5);
/// assert!(fit.limit.standard_error > 0.0);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::Fit`] for fewer than 3 points, or when the best `b` is at the scan's end (the
/// data are flat in `R`: no slip length is determined); [`Error::NotPositive`] for a radius or
/// a standard error that is not positive; [`Error::NotFinite`] for a non-finite `[eta]`.
pub fn fit_slip_intrinsic_viscosity<S: Space>(points: &[RadiusPoint]) -> Result<SlipFit, Error> {
    let data = radius_data(points)?;
    let dim = S::DIM;
    let r_min = data.iter().map(|d| d.0).fold(f64::INFINITY, f64::min);
    // The best limit at slip length b, and chi^2 there.
    let best = |b: f64| {
        let (mut gy, mut gg) = (0.0, 0.0);
        for &(r, y, w) in &data {
            let g = slip_factor(dim, b / r);
            gy += w * g * y;
            gg += w * g * g;
        }
        let limit = gy / gg;
        let chi2: f64 = data
            .iter()
            .map(|&(r, y, w)| w * (limit * slip_factor(dim, b / r) - y).powi(2))
            .sum();
        (limit, chi2)
    };
    const SCAN: usize = 400;
    let grid: Vec<f64> = std::iter::once(0.0)
        .chain((0..SCAN).map(|k| r_min * 1e-4 * 1e8f64.powf(k as f64 / (SCAN - 1) as f64)))
        .collect();
    let chi2: Vec<f64> = grid.iter().map(|&b| best(b).1).collect();
    let k = (0..grid.len()).fold(0, |m, k| if chi2[k] < chi2[m] { k } else { m });
    if k == grid.len() - 1 {
        return Err(Error::Fit(FitError::SlipLengthUndetermined));
    }
    let (mut lo, mut hi) = (grid[k.saturating_sub(1)], grid[k + 1]);
    let inv_phi = 0.5 * (5f64.sqrt() - 1.0);
    let f = |b: f64| best(b).1;
    let (mut c, mut d) = (hi - inv_phi * (hi - lo), lo + inv_phi * (hi - lo));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if hi - lo <= 1e-14 * hi.max(r_min) {
            break;
        }
        if fc < fd {
            (hi, d, fd) = (d, c, fc);
            c = hi - inv_phi * (hi - lo);
            fc = f(c);
        } else {
            (lo, c, fc) = (c, d, fd);
            d = lo + inv_phi * (hi - lo);
            fd = f(d);
        }
    }
    let b = if chi2[k] <= fc.min(fd) {
        grid[k]
    } else if fc < fd {
        c
    } else {
        d
    };
    let (limit, chi_square) = best(b);
    // Curvature: J = (g, limit (2 - (d + 2)) / (R (1 + (d + 2) b / R)^2)).
    let mut a = [[0.0; 2]; 2];
    for &(r, _, w) in &data {
        let x = b / r;
        let c = dim as f64 + 2.0;
        let j = [
            slip_factor(dim, x),
            limit * (2.0 - c) / (r * (1.0 + c * x).powi(2)),
        ];
        for m in 0..2 {
            for n in 0..2 {
                a[m][n] += w * j[m] * j[n];
            }
        }
    }
    let cov = inverse(a).ok_or(Error::Fit(FitError::Singular))?;
    let se = [cov[0][0].sqrt(), cov[1][1].sqrt()];
    Ok(SlipFit {
        limit: Measured {
            value: limit,
            standard_error: se[0],
        },
        slip_length: Measured {
            value: b,
            standard_error: se[1],
        },
        correlation: cov[0][1] / (se[0] * se[1]),
        chi_square,
        degrees_of_freedom: points.len() - 2,
    })
}

/// Fits the leading order in `1 / R` of [`einstein_with_slip`]'s form,
/// `[eta](R) = [eta]_inf (1 - d b / R)`, to `[eta]` measured at three or more radii: a
/// straight line in `1 / R` by weighted least squares (the exact solution of the 2 x 2 normal
/// equations), whose intercept is the limit `R -> infinity`. The slope is the first order of
/// any finite-size effect, a slip length or an offset of the hydrodynamic radius from the
/// radius that defined `phi`, so `b` may come out negative (a colloid larger than that
/// radius). Where [`fit_slip_intrinsic_viscosity`] has two branches for data nearly flat in
/// `R` (no slip at `[eta]_inf`, or a large slip at twice the value), this fit has one; it is
/// the extrapolation to trust while `|b| / R` is small at every radius: the second order
/// neglected, `d (d + 2) (b / R)^2`, is below 1% for `|b| / R` below 0.035 (2D) or 0.026 (3D).
///
/// ```
/// use dpd::observe::Measured;
/// use dpd::rheology::{RadiusPoint, extrapolate_intrinsic_viscosity};
/// use dpd::space::D2;
/// let points: Vec<RadiusPoint> = [2.0, 3.0, 4.0, 6.0]
///     .iter()
///     .map(|&r| RadiusPoint {
///         radius: r,
///         intrinsic_viscosity: Measured::new(2.0 * (1.0 - 2.0 * 0.1 / r), 0.1).unwrap(),
///     })
///     .collect();
/// let fit = extrapolate_intrinsic_viscosity::<D2>(&points)?;
/// assert!((fit.limit.value - 2.0).abs() < 1e-12);
/// assert!((fit.slip_length.value - 0.1).abs() < 1e-12);
/// assert!(fit.chi_square < 1e-20);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::Fit`] for fewer than 3 points, radii that do not determine a slope (all equal),
/// or a limit of zero (no slip length); [`Error::NotPositive`] for a radius or a standard
/// error that is not positive; [`Error::NotFinite`] for a non-finite `[eta]`.
pub fn extrapolate_intrinsic_viscosity<S: Space>(points: &[RadiusPoint]) -> Result<SlipFit, Error> {
    // y = limit + slope / R.
    let data = radius_data(points)?;
    let ([limit, slope], cov) =
        linear_least_squares(data.iter().map(|&(r, y, w)| ([1.0, 1.0 / r], y, w)))?;
    if limit == 0.0 {
        return Err(Error::Fit(FitError::ZeroIntrinsicViscosity));
    }
    let chi_square: f64 = points
        .iter()
        .map(|p| {
            let e = p.intrinsic_viscosity;
            ((limit + slope / p.radius - e.value) / e.standard_error).powi(2)
        })
        .sum();
    // b = -slope / (d limit), its error to first order in both.
    let d = S::DIM as f64;
    let b = -slope / (d * limit);
    let (db_dslope, db_dlimit) = (-1.0 / (d * limit), slope / (d * limit * limit));
    let var_b = propagated_variance([db_dlimit, db_dslope], cov);
    let (se_limit, se_b) = (cov[0][0].sqrt(), var_b.max(0.0).sqrt());
    // The covariance of (limit, b) through b's gradient.
    let cov_limit_b = db_dlimit * cov[0][0] + db_dslope * cov[0][1];
    Ok(SlipFit {
        limit: Measured {
            value: derived_finite("intrinsic viscosity limit", limit)?,
            standard_error: derived_finite("standard error of the limit", se_limit)?,
        },
        slip_length: Measured {
            value: derived_finite("slip length", b)?,
            standard_error: derived_finite("standard error of the slip length", se_b)?,
        },
        correlation: cov_limit_b / (se_limit * se_b),
        chi_square,
        degrees_of_freedom: points.len() - 2,
    })
}

/// The points of a fit against the radius, checked, as `(R, [eta], 1 / sigma^2)`.
fn radius_data(points: &[RadiusPoint]) -> Result<Vec<(f64, f64, f64)>, Error> {
    if points.len() < 3 {
        return Err(Error::Fit(FitError::TooFewPoints {
            points: points.len(),
            parameters: 2,
        }));
    }
    points
        .iter()
        .map(|p| {
            let r = positive("radius", p.radius)?;
            let y = finite("intrinsic viscosity", p.intrinsic_viscosity.value)?;
            let s = positive(
                "standard error of the intrinsic viscosity",
                p.intrinsic_viscosity.standard_error,
            )?;
            Ok((r, y, 1.0 / (s * s)))
        })
        .collect()
}

/// Weighted least squares of `y = c_0 f_0 + c_1 f_1` over rows `([f_0, f_1], y, weight)`: the
/// exact solution of the 2 x 2 normal equations, with the covariance of `c` (their inverse).
fn linear_least_squares(
    rows: impl IntoIterator<Item = ([f64; 2], f64, f64)>,
) -> Result<([f64; 2], [[f64; 2]; 2]), Error> {
    let (mut a, mut g) = ([[0.0; 2]; 2], [0.0; 2]);
    for (basis, y, w) in rows {
        for k in 0..2 {
            g[k] += w * basis[k] * y;
            for l in 0..2 {
                a[k][l] += w * basis[k] * basis[l];
            }
        }
    }
    let cov = inverse(a).ok_or(Error::Fit(FitError::Singular))?;
    let c = [
        cov[0][0] * g[0] + cov[0][1] * g[1],
        cov[1][0] * g[0] + cov[1][1] * g[1],
    ];
    Ok((c, cov))
}

/// The first-order variance `grad^T cov grad` of a function of two estimates.
fn propagated_variance(grad: [f64; 2], cov: [[f64; 2]; 2]) -> f64 {
    grad[0] * grad[0] * cov[0][0]
        + 2.0 * grad[0] * grad[1] * cov[0][1]
        + grad[1] * grad[1] * cov[1][1]
}
