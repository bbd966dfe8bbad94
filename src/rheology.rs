//! Relative viscosity of a suspension: measured ratios with error bars, the dilute (Einstein)
//! limit, the Krieger-Dougherty correlation (eq 40) and least-squares fits of it.
//!
//! Viscosities are in DPD units (mass / (length^(d-2) time)); every quantity of this module
//! is a ratio of two of them, or a volume fraction, and so dimensionless.
//!
//! # Relative viscosity
//!
//! The relative viscosity is `eta_r = eta_suspension / eta_solvent`, both measured at the
//! same state (zero shear rate in the paper's figures 10-11). Two independent estimates
//! `a +- s_a` and `b +- s_b` give, to first order in the errors,
//!
//! `s_(a/b)^2 = (s_a / b)^2 + (a s_b / b^2)^2`, i.e. `(s_r / r)^2 = (s_a / a)^2 + (s_b / b)^2`
//!
//! (linear error propagation: the gradient of `a / b` is `(1 / b, -a / b^2)`;
//! [`relative_viscosity`]). The omitted second order shifts the mean of the ratio by
//! `r (s_b / b)^2`, negligible for error bars of a few percent.
//!
//! # Einstein's dilute limit
//!
//! For rigid particles at small volume fraction `phi`, `eta_r = 1 + [eta] phi`
//! ([`einstein_relative_viscosity`]), with the intrinsic viscosity `[eta] = 5/2` for spheres in
//! 3D (A. Einstein, Ann. Phys. 19, 289 (1906); 34, 591 (1911)) and `[eta] = 2` for discs
//! (rigid cylinders) in 2D (J. F. Brady, Int. J. Multiphase Flow 10, 113 (1984): the paper's
//! reference 26 and the dilute line of its figure 10). [`intrinsic_viscosity`] picks the value
//! for a [`Space`].
//!
//! # Krieger-Dougherty
//!
//! The empirical correlation of I. M. Krieger and T. J. Dougherty, Trans. Soc. Rheol. 3, 137
//! (1959), the paper's eq 40 and reference 27:
//!
//! `eta_r = (1 - phi / phi_m)^(-phi_m [eta])`
//!
//! with `phi_m` the maximal packing fraction ([`krieger_dougherty`]). Its first-order Taylor
//! expansion in `phi` is Einstein's `1 + [eta] phi`; it diverges as `phi -> phi_m`. In 2D the
//! paper uses `phi_m = 0.91` (hexagonal close packing of discs) and `[eta] = 2`; its coarse
//! (`n = 3`) results follow `phi_m = 0.76` up to the semidilute regime (figure 11).
//!
//! # Measured intrinsic viscosity
//!
//! [`measured_intrinsic_viscosity`] (one dilute point), [`fit_huggins`] (several),
//! [`particle_reynolds_number`] and, for colloids whose surface slips, Einstein's law with a
//! slip length ([`einstein_with_slip`], [`fit_slip_intrinsic_viscosity`]): see the docs of
//! those items and docs/physics.md, section 11.
//!
//! # Fits
//!
//! [`fit_max_packing`] fits `phi_m` with `[eta]` held fixed, [`fit_krieger_dougherty`] fits
//! both, to points `(phi_i, eta_i +- sigma_i)` by weighted least squares: they minimise
//!
//! `chi^2 = sum_i ((KD(phi_i) - eta_i) / sigma_i)^2`
//!
//! over `phi_m` in `(max phi_i, 1]` (the correlation is defined only for `phi < phi_m`). One
//! parameter: a scan of `chi^2` on a grid (logarithmic in `phi_m - max phi_i`, so that the
//! divergence at `max phi_i` is resolved), golden-section search in the bracket of the grid's
//! minimum, and Gauss-Newton polish to full precision. Two parameters: Levenberg-Marquardt
//! from the one-parameter fit at a starting `[eta]` read off the most dilute point. The
//! standard errors are those of the curvature of `chi^2` at the optimum: the covariance is
//! `(J^T W J)^(-1)` with `J` the Jacobian of the model and `W = diag(1 / sigma_i^2)`, which
//! is right when the `sigma_i` are the true errors and the model fits; `chi^2 / dof` (about 1
//! then) tells whether it does. The search fails with [`Error::Fit`] when the best `phi_m` is
//! not inside `(max phi_i, 1]`, or when its standard error exceeds the width `1 - max phi_i`
//! of that range (the data do not determine it: e.g. data flat at 1, fitted by `[eta] -> 0`).
//!
//! ```
//! use dpd::observe::Measured;
//! use dpd::rheology::{self, ViscosityPoint};
//! use dpd::space::D2;
//! // A suspension 2.07 +- 0.02 times as viscous as its solvent...
//! let eta_r = rheology::relative_viscosity(Measured::new(8.28, 0.06)?, Measured::new(4.0, 0.02)?)?;
//! assert!((eta_r.value - 2.07).abs() < 1e-12);
//! // ... at phi = 0.3 is what Krieger-Dougherty with phi_m = 0.91 and discs predict.
//! let kd = rheology::krieger_dougherty(0.3, 0.91, rheology::intrinsic_viscosity::<D2>())?;
//! assert!((kd - 2.0709).abs() < 1e-4);
//! // Fitting phi_m to exact points recovers it.
//! let points: Vec<ViscosityPoint> = [0.1, 0.2, 0.3, 0.4]
//!     .iter()
//!     .map(|&phi| {
//!         let eta = rheology::krieger_dougherty(phi, 0.91, 2.0).unwrap();
//!         ViscosityPoint::new(phi, Measured { value: eta, standard_error: 0.01 * eta })
//!     })
//!     .collect();
//! let fit = rheology::fit_max_packing(&points, 2.0)?;
//! assert!((fit.max_packing.value - 0.91).abs() < 1e-9);
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::error::{Error, FitError, derived_finite, finite, positive};
use crate::observe::Measured;
use crate::space::Space;

mod intrinsic;

pub use intrinsic::{
    HugginsFit, RadiusPoint, SlipFit, dilute_intrinsic_viscosity, einstein_with_slip,
    extrapolate_intrinsic_viscosity, fit_huggins, fit_slip_intrinsic_viscosity,
    measured_intrinsic_viscosity, particle_reynolds_number,
};

/// The intrinsic viscosity `[eta]` of rigid discs (cylinders) in 2D: 2 (Brady 1984).
pub const INTRINSIC_VISCOSITY_DISC: f64 = 2.0;

/// The intrinsic viscosity `[eta]` of rigid spheres in 3D: 5/2 (Einstein 1906, 1911).
pub const INTRINSIC_VISCOSITY_SPHERE: f64 = 2.5;

/// The intrinsic viscosity of rigid particles of the dimension `S`: discs in [`D2`]
/// ([`INTRINSIC_VISCOSITY_DISC`] = 2), spheres in [`D3`] ([`INTRINSIC_VISCOSITY_SPHERE`] =
/// 5/2). Dimensionless.
///
/// [`D2`]: crate::space::D2
/// [`D3`]: crate::space::D3
///
/// ```
/// use dpd::rheology::intrinsic_viscosity;
/// use dpd::space::{D2, D3};
/// assert_eq!(intrinsic_viscosity::<D2>(), 2.0);
/// assert_eq!(intrinsic_viscosity::<D3>(), 2.5);
/// ```
pub fn intrinsic_viscosity<S: Space>() -> f64 {
    match S::DIM {
        2 => INTRINSIC_VISCOSITY_DISC,
        _ => INTRINSIC_VISCOSITY_SPHERE,
    }
}

/// The relative viscosity `eta_suspension / eta_solvent` with its standard error propagated
/// to first order for two independent estimates:
/// `(s_r / r)^2 = (s_susp / eta_susp)^2 + (s_solv / eta_solv)^2` (see the [module
/// docs](self)). Both viscosities in the same units; the result is dimensionless.
///
/// ```
/// use dpd::observe::Measured;
/// use dpd::rheology::relative_viscosity;
/// let r = relative_viscosity(Measured::new(6.0, 0.03)?, Measured::new(4.0, 0.04)?)?;
/// assert!((r.value - 1.5).abs() < 1e-15);
/// // relative errors 0.5% and 1%: sqrt(0.005^2 + 0.01^2) = 1.118%
/// assert!((r.standard_error - 1.5 * (0.005f64.powi(2) + 0.01f64.powi(2)).sqrt()).abs() < 1e-15);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::NotPositive`] for a viscosity that is not positive and finite;
/// [`Error::OutOfRange`] for a negative or non-finite standard error;
/// [`Error::NotRepresentable`] if the ratio or its error overflows.
pub fn relative_viscosity(suspension: Measured, solvent: Measured) -> Result<Measured, Error> {
    positive("suspension viscosity", suspension.value)?;
    positive("solvent viscosity", solvent.value)?;
    suspension.check("suspension viscosity")?;
    solvent.check("solvent viscosity")?;
    let (a, b) = (suspension.value, solvent.value);
    let r = derived_finite("relative viscosity", a / b)?;
    let se = derived_finite(
        "standard error of the relative viscosity",
        (suspension.standard_error / b).hypot(r * solvent.standard_error / b),
    )?;
    Ok(Measured {
        value: r,
        standard_error: se,
    })
}

/// Einstein's dilute limit `eta_r = 1 + [eta] phi` for the volume fraction `phi` and the
/// intrinsic viscosity `[eta]` (e.g. [`intrinsic_viscosity`]). Dimensionless.
///
/// ```
/// use dpd::rheology::{einstein_relative_viscosity, INTRINSIC_VISCOSITY_SPHERE};
/// assert_eq!(einstein_relative_viscosity(0.02, INTRINSIC_VISCOSITY_SPHERE)?, 1.05);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::OutOfRange`] for `phi` outside `[0, 1]`; [`Error::NotPositive`] for an
/// intrinsic viscosity that is not positive and finite.
pub fn einstein_relative_viscosity(phi: f64, intrinsic_viscosity: f64) -> Result<f64, Error> {
    if !(0.0..=1.0).contains(&phi) {
        return Err(Error::OutOfRange {
            name: "volume fraction phi",
            value: phi,
            range: "[0, 1]",
        });
    }
    positive("intrinsic viscosity", intrinsic_viscosity)?;
    Ok(1.0 + intrinsic_viscosity * phi)
}

/// The Krieger-Dougherty relative viscosity (eq 40),
/// `eta_r = (1 - phi / phi_m)^(-phi_m [eta])`, for the volume fraction `phi`, the maximal
/// packing fraction `phi_m` and the intrinsic viscosity `[eta]`. Dimensionless.
///
/// ```
/// use dpd::rheology::krieger_dougherty;
/// // 1 - 0.3/0.91 = 0.670330, ln = -0.399986, times -0.91*2: 0.727974, exp: 2.070880
/// assert!((krieger_dougherty(0.3, 0.91, 2.0)? - 2.070880).abs() < 1e-6);
/// assert_eq!(krieger_dougherty(0.0, 0.91, 2.0)?, 1.0);
/// assert!(krieger_dougherty(0.91, 0.91, 2.0).is_err()); // diverges at phi_m
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::OutOfRange`] for `phi_m` outside `(0, 1]` or `phi` outside `[0, phi_m)`;
/// [`Error::NotPositive`] for an intrinsic viscosity that is not positive and finite;
/// [`Error::NotRepresentable`] if the result overflows (`phi` extremely close to `phi_m`).
pub fn krieger_dougherty(phi: f64, phi_m: f64, intrinsic_viscosity: f64) -> Result<f64, Error> {
    if !(phi_m > 0.0 && phi_m <= 1.0) {
        return Err(Error::OutOfRange {
            name: "maximal packing fraction phi_m",
            value: phi_m,
            range: "(0, 1]",
        });
    }
    positive("intrinsic viscosity", intrinsic_viscosity)?;
    if !(phi >= 0.0 && phi < phi_m) {
        return Err(Error::OutOfRange {
            name: "volume fraction phi",
            value: phi,
            range: "[0, phi_m)",
        });
    }
    derived_finite(
        "Krieger-Dougherty relative viscosity",
        kd(phi, phi_m, intrinsic_viscosity),
    )
}

/// Eq 40 without checks, accurate for small `phi / phi_m` (`ln_1p`).
fn kd(phi: f64, phi_m: f64, intrinsic: f64) -> f64 {
    (-phi_m * intrinsic * (-phi / phi_m).ln_1p()).exp()
}

/// Eq 40 and its derivatives with respect to `phi_m` and `[eta]`:
/// `ln eta_r = g = -phi_m [eta] ln(1 - phi / phi_m)`,
/// `dg / dphi_m = -[eta] ln(1 - phi / phi_m) - [eta] phi / (phi_m - phi)`,
/// `dg / d[eta] = -phi_m ln(1 - phi / phi_m)`, and `d eta_r = eta_r dg`.
fn kd_with_gradient(phi: f64, phi_m: f64, intrinsic: f64) -> (f64, f64, f64) {
    let l = (-phi / phi_m).ln_1p();
    let f = (-phi_m * intrinsic * l).exp();
    let dm = -intrinsic * l - intrinsic * phi / (phi_m - phi);
    let de = -phi_m * l;
    (f, f * dm, f * de)
}

/// One measured point of a relative-viscosity curve: the volume fraction `phi` (in `[0, 1)`)
/// and the relative viscosity with its standard error (positive), both dimensionless.
///
/// ```
/// use dpd::observe::Measured;
/// use dpd::rheology::ViscosityPoint;
/// let p = ViscosityPoint::new(0.3, Measured::new(2.07, 0.02)?);
/// assert_eq!(p.volume_fraction, 0.3);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViscosityPoint {
    /// The volume fraction `phi`.
    pub volume_fraction: f64,
    /// The relative viscosity `eta_r +- sigma`.
    pub relative_viscosity: Measured,
}

impl ViscosityPoint {
    /// A point; the fits check it.
    pub const fn new(volume_fraction: f64, relative_viscosity: Measured) -> Self {
        Self {
            volume_fraction,
            relative_viscosity,
        }
    }
}

/// The result of a Krieger-Dougherty fit ([`fit_max_packing`], [`fit_krieger_dougherty`]).
///
/// ```
/// use dpd::observe::Measured;
/// use dpd::rheology::{fit_krieger_dougherty, krieger_dougherty, ViscosityPoint};
/// let points: Vec<ViscosityPoint> = (1..=12)
///     .map(|i| {
///         let phi = 0.05 * i as f64;
///         let eta = krieger_dougherty(phi, 0.76, 2.0).unwrap();
///         ViscosityPoint::new(phi, Measured { value: eta, standard_error: 0.01 * eta })
///     })
///     .collect();
/// let fit = fit_krieger_dougherty(&points)?;
/// assert!((fit.max_packing.value - 0.76).abs() < 1e-9);
/// assert!((fit.intrinsic_viscosity.value - 2.0).abs() < 1e-9);
/// assert_eq!(fit.degrees_of_freedom, 10);
/// assert!(fit.reduced_chi_square() < 1e-12); // exact data
/// assert!(fit.correlation > 0.0); // a larger phi_m is traded for a larger [eta]
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KriegerDoughertyFit {
    /// The maximal packing fraction `phi_m` and its standard error.
    pub max_packing: Measured,
    /// The intrinsic viscosity `[eta]` and its standard error (zero when it was held fixed).
    pub intrinsic_viscosity: Measured,
    /// The correlation coefficient of the two estimates (zero when `[eta]` was held fixed).
    pub correlation: f64,
    /// `chi^2 = sum ((KD(phi_i) - eta_i) / sigma_i)^2` at the optimum.
    pub chi_square: f64,
    /// The number of points less the number of fitted parameters, `>= 1`.
    pub degrees_of_freedom: usize,
}

impl KriegerDoughertyFit {
    /// `chi^2 / dof`: about 1 (within `sqrt(2 / dof)`) when the model fits and the error bars
    /// are right.
    pub fn reduced_chi_square(&self) -> f64 {
        self.chi_square / self.degrees_of_freedom as f64
    }
}

/// The validated data of a fit.
struct Data {
    phi: Vec<f64>,
    eta: Vec<f64>,
    weight: Vec<f64>, // 1 / sigma
    max_phi: f64,
}

impl Data {
    fn new(points: &[ViscosityPoint], parameters: usize) -> Result<Self, Error> {
        if points.len() <= parameters {
            return Err(Error::Fit(FitError::TooFewPoints {
                points: points.len(),
                parameters,
            }));
        }
        let mut data = Data {
            phi: Vec::with_capacity(points.len()),
            eta: Vec::with_capacity(points.len()),
            weight: Vec::with_capacity(points.len()),
            max_phi: 0.0,
        };
        for p in points {
            let phi = finite("volume fraction phi", p.volume_fraction)?;
            if !(0.0..1.0).contains(&phi) {
                return Err(Error::OutOfRange {
                    name: "volume fraction phi",
                    value: phi,
                    range: "[0, 1)",
                });
            }
            let eta = finite("relative viscosity", p.relative_viscosity.value)?;
            let sigma = positive(
                "standard error of the relative viscosity",
                p.relative_viscosity.standard_error,
            )?;
            data.phi.push(phi);
            data.eta.push(eta);
            data.weight.push(1.0 / sigma);
            data.max_phi = data.max_phi.max(phi);
        }
        if data.max_phi <= 0.0 {
            return Err(Error::Fit(FitError::AllAtZero));
        }
        Ok(data)
    }

    fn chi_square(&self, phi_m: f64, intrinsic: f64) -> f64 {
        let chi2: f64 = (0..self.phi.len())
            .map(|i| {
                let r = (kd(self.phi[i], phi_m, intrinsic) - self.eta[i]) * self.weight[i];
                r * r
            })
            .sum();
        if chi2.is_nan() { f64::INFINITY } else { chi2 }
    }

    /// `chi^2`, the gradient `J^T W r` and the curvature `J^T W J` (Gauss-Newton), in the
    /// order (`phi_m`, `[eta]`).
    fn normal_equations(&self, phi_m: f64, intrinsic: f64) -> (f64, [f64; 2], [[f64; 2]; 2]) {
        let mut chi2 = 0.0;
        let mut g = [0.0; 2];
        let mut a = [[0.0; 2]; 2];
        for i in 0..self.phi.len() {
            let (f, dm, de) = kd_with_gradient(self.phi[i], phi_m, intrinsic);
            let w = self.weight[i];
            let (r, j) = ((f - self.eta[i]) * w, [dm * w, de * w]);
            chi2 += r * r;
            for k in 0..2 {
                g[k] += j[k] * r;
                for l in 0..2 {
                    a[k][l] += j[k] * j[l];
                }
            }
        }
        (chi2, g, a)
    }
}

/// The grid of the one-parameter scan.
const SCAN_POINTS: usize = 200;
/// The closest approach of the scan to `max phi`, relative to `1 - max phi`.
const SCAN_CLOSEST: f64 = 1e-9;
/// A fit has converged when its remaining Gauss-Newton step is below this fraction of the
/// standard error of each parameter.
const CONVERGED: f64 = 1e-6;

/// The `phi_m` in `(max phi, 1]` of least `chi^2` at fixed `[eta]`, polished by Gauss-Newton;
/// it may be at the bound 1.
fn minimise_max_packing(data: &Data, intrinsic: f64) -> f64 {
    let lo = data.max_phi;
    let span = 1.0 - lo;
    // m_k = lo + span * SCAN_CLOSEST^(1 - k / (n - 1)), from just above max phi to 1.
    let grid: Vec<f64> = (0..SCAN_POINTS)
        .map(|k| {
            let t = k as f64 / (SCAN_POINTS - 1) as f64;
            if k == SCAN_POINTS - 1 {
                1.0
            } else {
                lo + span * SCAN_CLOSEST.powf(1.0 - t)
            }
        })
        .collect();
    let chi2: Vec<f64> = grid
        .iter()
        .map(|&m| data.chi_square(m, intrinsic))
        .collect();
    let best = (0..SCAN_POINTS).fold(0, |b, k| if chi2[k] < chi2[b] { k } else { b });
    let (mut a, mut b) = (
        grid[best.saturating_sub(1)],
        grid[(best + 1).min(SCAN_POINTS - 1)],
    );
    // Golden-section search in [a, b].
    let inv_phi = 0.5 * (5f64.sqrt() - 1.0);
    let f = |m: f64| data.chi_square(m, intrinsic);
    let (mut c, mut d) = (b - inv_phi * (b - a), a + inv_phi * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if b - a <= 1e-15 * b {
            break;
        }
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - inv_phi * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + inv_phi * (b - a);
            fd = f(d);
        }
    }
    let mut m = if fc < fd { c } else { d };
    // Gauss-Newton polish, kept inside (lo, 1] and downhill.
    for _ in 0..50 {
        let (chi2_m, g, a) = data.normal_equations(m, intrinsic);
        if a[0][0] <= 0.0 || !a[0][0].is_finite() {
            break;
        }
        let trial = (m - g[0] / a[0][0]).min(1.0);
        if trial.is_nan() || trial <= lo || trial == m || f(trial) > chi2_m {
            break;
        }
        m = trial;
    }
    m
}

fn singular() -> Error {
    Error::Fit(FitError::Singular)
}

/// Fails when the standard error of `phi_m` exceeds the width `1 - max phi` of its range:
/// the data then do not determine it (e.g. data flat at 1, fitted by `[eta] -> 0`).
fn determined(data: &Data, phi_m: Measured) -> Result<(), Error> {
    if phi_m.standard_error > 1.0 - data.max_phi {
        return Err(Error::Fit(FitError::Undetermined {
            standard_error: phi_m.standard_error,
            width: 1.0 - data.max_phi,
        }));
    }
    Ok(())
}

fn not_inside(phi_m: f64) -> Error {
    Error::Fit(FitError::NoMinimumInside { phi_m })
}

/// Fits the maximal packing fraction `phi_m` of [`krieger_dougherty`] to the points, with
/// the intrinsic viscosity held at `intrinsic_viscosity`, by weighted least squares (method
/// and error model in the [module docs](self)). The result's `intrinsic_viscosity` is the
/// fixed value with a zero error; `dof = points - 1`.
///
/// ```
/// use dpd::observe::Measured;
/// use dpd::rheology::{fit_max_packing, krieger_dougherty, ViscosityPoint};
/// let points: Vec<ViscosityPoint> = [0.1, 0.3, 0.5]
///     .iter()
///     .map(|&phi| {
///         let eta = krieger_dougherty(phi, 0.76, 2.0).unwrap();
///         ViscosityPoint::new(phi, Measured { value: eta, standard_error: 0.02 })
///     })
///     .collect();
/// let fit = fit_max_packing(&points, 2.0)?;
/// assert!((fit.max_packing.value - 0.76).abs() < 1e-9);
/// assert!(fit.max_packing.standard_error > 0.0 && fit.max_packing.standard_error < 0.01);
/// assert!(fit_max_packing(&points[..1], 2.0).is_err()); // no degree of freedom left
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// [`Error::Fit`] for fewer than 2 points, points all at `phi = 0`, a singular curvature, a
/// best `phi_m` that is not inside `(max phi, 1]` or one whose standard error exceeds the
/// width `1 - max phi` of that range (the data do not determine it); [`Error::NotFinite`] for a non-finite
/// `phi` or `eta_r`; [`Error::OutOfRange`] for `phi` outside `[0, 1)`;
/// [`Error::NotPositive`] for a standard error or an intrinsic viscosity that is not positive
/// and finite.
pub fn fit_max_packing(
    points: &[ViscosityPoint],
    intrinsic_viscosity: f64,
) -> Result<KriegerDoughertyFit, Error> {
    let intrinsic = positive("intrinsic viscosity", intrinsic_viscosity)?;
    let data = Data::new(points, 1)?;
    let m = minimise_max_packing(&data, intrinsic);
    let (chi2, g, a) = data.normal_equations(m, intrinsic);
    if !(a[0][0] > 0.0 && a[0][0].is_finite() && chi2.is_finite()) {
        return Err(singular());
    }
    let se = 1.0 / a[0][0].sqrt();
    if (g[0] / a[0][0]).abs() > CONVERGED * se {
        return Err(not_inside(m));
    }
    let max_packing = Measured {
        value: m,
        standard_error: se,
    };
    determined(&data, max_packing)?;
    Ok(KriegerDoughertyFit {
        max_packing,
        intrinsic_viscosity: Measured {
            value: intrinsic,
            standard_error: 0.0,
        },
        correlation: 0.0,
        chi_square: chi2,
        degrees_of_freedom: points.len() - 1,
    })
}

/// The inverse of a symmetric 2x2 matrix, if it is positive definite.
fn inverse(a: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    (det > 0.0 && a[0][0] > 0.0 && det.is_finite()).then(|| {
        [
            [a[1][1] / det, -a[0][1] / det],
            [-a[1][0] / det, a[0][0] / det],
        ]
    })
}

/// Fits both the maximal packing fraction `phi_m` and the intrinsic viscosity `[eta]` of
/// [`krieger_dougherty`] to the points by weighted least squares (Levenberg-Marquardt; method
/// and error model in the [module docs](self)); `dof = points - 2`. The two estimates are
/// correlated (a larger `phi_m` can be traded for a larger `[eta]`): see
/// [`KriegerDoughertyFit::correlation`].
///
/// ```
/// use dpd::observe::Measured;
/// use dpd::rheology::{fit_krieger_dougherty, krieger_dougherty, ViscosityPoint};
/// let points: Vec<ViscosityPoint> = [0.05, 0.2, 0.4, 0.6]
///     .iter()
///     .map(|&phi| {
///         let eta = krieger_dougherty(phi, 0.91, 2.0).unwrap();
///         ViscosityPoint::new(phi, Measured { value: eta, standard_error: 0.01 * eta })
///     })
///     .collect();
/// let fit = fit_krieger_dougherty(&points)?;
/// assert!((fit.max_packing.value - 0.91).abs() < 1e-9);
/// assert!((fit.intrinsic_viscosity.value - 2.0).abs() < 1e-9);
/// assert!(fit_krieger_dougherty(&points[..2]).is_err()); // two points, two parameters
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// # Errors
/// As [`fit_max_packing`], with at least 3 points needed; [`Error::Fit`] also when
/// Levenberg-Marquardt does not converge.
pub fn fit_krieger_dougherty(points: &[ViscosityPoint]) -> Result<KriegerDoughertyFit, Error> {
    let data = Data::new(points, 2)?;
    // Start: [eta] from the most dilute point with phi > 0 (ln eta_r ~ [eta] phi), phi_m
    // from the one-parameter fit at that [eta].
    let dilute = (0..data.phi.len())
        .filter(|&i| data.phi[i] > 0.0)
        .min_by(|&i, &j| data.phi[i].total_cmp(&data.phi[j]))
        .ok_or_else(singular)?;
    let guess = data.eta[dilute].ln() / data.phi[dilute];
    let mut e = if guess.is_finite() {
        guess.clamp(0.1, 100.0)
    } else {
        INTRINSIC_VISCOSITY_SPHERE
    };
    let mut m = minimise_max_packing(&data, e);
    let inside = |m: f64, e: f64| m > data.max_phi && m <= 1.0 && e > 0.0 && e.is_finite();
    let mut lambda = 1e-3;
    for _ in 0..500 {
        let (chi2, g, a) = data.normal_equations(m, e);
        let mut accepted = false;
        while lambda < 1e16 {
            let damped = [
                [a[0][0] * (1.0 + lambda), a[0][1]],
                [a[1][0], a[1][1] * (1.0 + lambda)],
            ];
            let Some(inv) = inverse(damped) else {
                lambda *= 10.0;
                continue;
            };
            let step = [
                -(inv[0][0] * g[0] + inv[0][1] * g[1]),
                -(inv[1][0] * g[0] + inv[1][1] * g[1]),
            ];
            let (tm, te) = (m + step[0], e + step[1]);
            if inside(tm, te) && data.chi_square(tm, te) < chi2 {
                (m, e) = (tm, te);
                lambda = (lambda * 0.1).max(1e-12);
                accepted = true;
                break;
            }
            lambda *= 10.0;
        }
        if !accepted {
            break; // no downhill step left: at the minimum to rounding, or stuck at a bound
        }
    }
    let (chi2, g, a) = data.normal_equations(m, e);
    let cov = inverse(a)
        .filter(|_| chi2.is_finite())
        .ok_or_else(singular)?;
    let se = [cov[0][0].sqrt(), cov[1][1].sqrt()];
    let step = [
        cov[0][0] * g[0] + cov[0][1] * g[1],
        cov[1][0] * g[0] + cov[1][1] * g[1],
    ];
    if step[0].abs() > CONVERGED * se[0] || step[1].abs() > CONVERGED * se[1] {
        return Err(not_inside(m));
    }
    let max_packing = Measured {
        value: m,
        standard_error: se[0],
    };
    determined(&data, max_packing)?;
    Ok(KriegerDoughertyFit {
        max_packing,
        intrinsic_viscosity: Measured {
            value: e,
            standard_error: se[1],
        },
        correlation: cov[0][1] / (se[0] * se[1]),
        chi_square: chi2,
        degrees_of_freedom: points.len() - 2,
    })
}
