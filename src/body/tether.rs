//! Tether laws: the force that ties a constituent particle to its reference site (eq 22).

use crate::error::{Error, positive};
use serde::{Deserialize, Serialize};

/// The force `F_S = -k(|d|^2) d` on a constituent particle displaced by `d = r_i - r_site` from
/// its reference site; the site (the body) feels `-F_S`.
///
/// Like the pair forces, a tether law is scalar, so one implementation serves 2D and 3D. It is
/// called once per constituent per step, statically dispatched.
///
/// ```
/// use dpd::body::{HarmonicTether, Tether};
/// let spring = HarmonicTether::new(3000.0)?; // the paper's H
/// assert_eq!(spring.stiffness(0.01), 3000.0);
/// assert_eq!(spring.energy(0.01), 0.5 * 3000.0 * 0.01);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// A user's own law, a FENE spring that cannot stretch beyond `r0`:
///
/// ```
/// use dpd::body::Tether;
/// #[derive(Debug, Clone)]
/// struct Fene { k: f64, r0: f64 }
/// impl Tether for Fene {
///     fn stiffness(&self, d2: f64) -> f64 { self.k / (1.0 - d2 / (self.r0 * self.r0)) }
///     fn energy(&self, d2: f64) -> f64 {
///         -0.5 * self.k * self.r0 * self.r0 * (1.0 - d2 / (self.r0 * self.r0)).ln()
///     }
///     fn max_stiffness(&self) -> f64 { self.k }
/// }
/// let fene = Fene { k: 3000.0, r0: 0.1 };
/// assert!(fene.stiffness(0.0025) > 3000.0); // stiffer as it stretches
/// ```
pub trait Tether: Send + Sync {
    /// `k` as a function of the squared extension `|d|^2` (DPD force / length units).
    fn stiffness(&self, extension2: f64) -> f64;
    /// The tether's potential energy at squared extension `|d|^2`, zero at `d = 0`.
    fn energy(&self, extension2: f64) -> f64;
    /// The stiffness near rest, which sets the tether's angular frequency
    /// `omega = sqrt(k / m)` and so the largest stable time step (checked by the builder).
    fn max_stiffness(&self) -> f64;
}

/// The linear spring of the paper, `F_S = -H (r_i - r_site)` (eq 22), `H = 3000` by default.
///
/// As data it is `{ H = 3000.0 }`, checked on loading as by [`HarmonicTether::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "HarmonicTetherData", into = "HarmonicTetherData")]
pub struct HarmonicTether {
    stiffness: f64,
}

/// The paper's spring stiffness `H` (DPD force / length units).
pub const PAPER_SPRING_STIFFNESS: f64 = 3000.0;

impl Default for HarmonicTether {
    fn default() -> Self {
        Self {
            stiffness: PAPER_SPRING_STIFFNESS,
        }
    }
}

impl HarmonicTether {
    /// A spring of stiffness `h`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] unless `h` is positive and finite.
    pub fn new(h: f64) -> Result<Self, Error> {
        Ok(Self {
            stiffness: positive("spring stiffness H", h)?,
        })
    }

    /// The stiffness `H`.
    pub fn h(&self) -> f64 {
        self.stiffness
    }
}

impl Tether for HarmonicTether {
    #[inline]
    fn stiffness(&self, _: f64) -> f64 {
        self.stiffness
    }
    fn energy(&self, extension2: f64) -> f64 {
        0.5 * self.stiffness * extension2
    }
    fn max_stiffness(&self) -> f64 {
        self.stiffness
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct HarmonicTetherData {
    #[serde(rename = "H")]
    h: f64,
}

impl TryFrom<HarmonicTetherData> for HarmonicTether {
    type Error = Error;
    fn try_from(data: HarmonicTetherData) -> Result<Self, Error> {
        Self::new(data.h)
    }
}

impl From<HarmonicTether> for HarmonicTetherData {
    fn from(t: HarmonicTether) -> Self {
        Self { h: t.stiffness }
    }
}
