//! Weight functions `w(r)` of the pair forces (paper eqs 7, 9, 10).
//!
//! A [`WeightFunction`] is a dimensionless function of the reduced distance `x = r / rc`,
//! defined on `0 <= x < 1` and zero beyond. The DPD thermostat uses a weight function as its
//! dissipative weight `w_D` and takes the random weight as `w_R = sqrt(w_D)` through
//! [`WeightFunction::sqrt_value`]; it then uses `w_R * w_R` as `w_D`, so the
//! fluctuation-dissipation relation `w_D = w_R^2` (eq 7) holds by construction, whatever a
//! user's implementation does.
//!
//! ```
//! use dpd::weight::{Linear, PowerLaw, WeightFunction};
//! let w_d = PowerLaw::new(0.5)?; // the paper's w_D = (1 - r/rc)^(1/2)
//! assert!((w_d.value(0.75) - 0.5).abs() < 1e-15);
//! assert!((w_d.sqrt_value(0.75) - 0.5f64.sqrt()).abs() < 1e-15);
//! assert_eq!(Linear.value(0.25), 0.75); // w_C of eq 9
//! # Ok::<(), dpd::Error>(())
//! ```
//!
//! A user-defined weight implements `value` only:
//!
//! ```
//! use dpd::weight::WeightFunction;
//! /// A Lucy-like bump, (1 + 3x)(1 - x)^3.
//! #[derive(Debug, Clone, Copy)]
//! struct Lucy;
//! impl WeightFunction for Lucy {
//!     fn value(&self, x: f64) -> f64 {
//!         (1.0 + 3.0 * x) * (1.0 - x).powi(3)
//!     }
//! }
//! assert_eq!(Lucy.value(0.0), 1.0);
//! ```

use crate::error::{Error, positive};
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

/// A dimensionless weight `w(x)` of the reduced pair distance `x = r / rc`.
///
/// Implementations are called inside the pair loop for every interacting pair, with
/// `0 <= x < 1`, and must be non-negative there. They are used by value (static dispatch), so
/// keep them small and `Copy`.
pub trait WeightFunction: Copy + Debug + Send + Sync {
    /// `w(x)` for `0 <= x < 1`.
    fn value(&self, x: f64) -> f64;

    /// `sqrt(w(x))`. The default takes the square root of [`value`](Self::value); override it
    /// where a closed form is cheaper.
    #[inline(always)]
    fn sqrt_value(&self, x: f64) -> f64 {
        self.value(x).sqrt()
    }
}

/// The linear weight `w(x) = 1 - x` (eq 9), the usual conservative weight `w_C`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "crate::data::NoParameters", into = "crate::data::NoParameters")]
pub struct Linear;

impl WeightFunction for Linear {
    #[inline(always)]
    fn value(&self, x: f64) -> f64 {
        1.0 - x
    }
}

/// The power law `w(x) = (1 - x)^s` (eq 10) for any exponent `s > 0`.
///
/// The paper uses `s = 1/2`; Groot and Warren use `s = 2`. The exponents 1/2, 1, 2 and 4 use
/// square roots and products instead of `powf`, so they cost a few cycles per pair.
///
/// As data it is `{ exponent = s }`, checked on loading as by [`PowerLaw::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PowerLawData", into = "PowerLawData")]
pub struct PowerLaw {
    exponent: f64,
    form: Form,
}

/// How `(1 - x)^(s/2)` is evaluated; chosen once, so the branch in the pair loop always goes
/// the same way.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Form {
    Half,
    One,
    Two,
    Four,
    General,
}

impl PowerLaw {
    /// The weight `(1 - r/rc)^exponent`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] unless `exponent` is positive and finite.
    pub fn new(exponent: f64) -> Result<Self, Error> {
        let exponent = positive("weight exponent s", exponent)?;
        let form = match exponent {
            0.5 => Form::Half,
            1.0 => Form::One,
            2.0 => Form::Two,
            4.0 => Form::Four,
            _ => Form::General,
        };
        Ok(Self { exponent, form })
    }

    /// The exponent `s`.
    pub fn exponent(&self) -> f64 {
        self.exponent
    }
}

/// The serialised form of [`PowerLaw`]: its exponent alone (the evaluation form follows).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PowerLawData {
    exponent: f64,
}

impl TryFrom<PowerLawData> for PowerLaw {
    type Error = Error;
    fn try_from(data: PowerLawData) -> Result<Self, Error> {
        Self::new(data.exponent)
    }
}

impl From<PowerLaw> for PowerLawData {
    fn from(w: PowerLaw) -> Self {
        Self {
            exponent: w.exponent,
        }
    }
}

impl WeightFunction for PowerLaw {
    #[inline(always)]
    fn value(&self, x: f64) -> f64 {
        let w = self.sqrt_value(x);
        w * w
    }

    #[inline(always)]
    fn sqrt_value(&self, x: f64) -> f64 {
        let u = 1.0 - x;
        match self.form {
            Form::Half => u.sqrt().sqrt(),
            Form::One => u.sqrt(),
            Form::Two => u,
            Form::Four => u * u,
            Form::General => u.powf(0.5 * self.exponent),
        }
    }
}
