//! Pairwise thermostats: the DPD dissipative and random forces (eqs 3-8, 11-13).
//!
//! A [`PairThermostat`] gives the magnitudes along `e_ij` of a velocity-dependent friction and a
//! random force for one pair. [`DpdThermostat`] is the DPD one,
//!
//! `F_D = -gamma w_D(r) (e_ij . v_ij)`, `F_R = sigma w_R(r) theta_ij`,
//!
//! with `sigma^2 = 2 gamma kT` (eq 8) enforced at construction: the user gives two of `gamma`,
//! `sigma` and `kT`, the third follows. The weight `w_R = sqrt(w_D)` is evaluated once and
//! `w_D = w_R^2`, so eq 7 holds by construction. [`NoThermostat`] gives NVE dynamics.
//!
//! ```
//! use dpd::thermostat::{DpdThermostat, PairThermostat};
//! use dpd::weight::PowerLaw;
//! // The paper's solvent: sigma = 3, kT = 1, s = 1/2, rc = 1.
//! let t = DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, PowerLaw::new(0.5)?)?;
//! assert_eq!(t.gamma(), 4.5);
//! assert_eq!(t.temperature(), Some(1.0));
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::error::{Error, positive};
use crate::rng::PairNoise;
use crate::weight::WeightFunction;
use serde::{Deserialize, Serialize};

/// The dissipative and random force magnitudes on `i` along `e_ij` for one pair.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ThermostatForce {
    /// The friction, `-gamma w_D (e . v)` for DPD (DPD force units).
    pub dissipative: f64,
    /// The random force, `sigma w_R theta` for DPD (DPD force units).
    pub random: f64,
}

/// A pairwise, momentum-conserving thermostat.
pub trait PairThermostat: Send + Sync {
    /// The distance beyond which it acts on no pair.
    fn cutoff(&self) -> f64;
    /// The temperature `kT` it drives the system to, if any (DPD energy units).
    fn temperature(&self) -> Option<f64>;
    /// The forces on `i` along `e_ij` at distance `r < cutoff()` with `e_dot_v = e_ij . v_ij`.
    /// `noise` gives the pair's random number for this step.
    fn pair_force(&self, r: f64, e_dot_v: f64, noise: PairNoise) -> ThermostatForce;
}

/// Which distribution the DPD random numbers `xi_ij` are drawn from; both have zero mean and
/// unit variance, which is all that eq 13 requires. As data: `"gaussian"` or `"uniform"`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseDistribution {
    /// Standard normal, as in the paper (eq 6).
    #[default]
    Gaussian,
    /// Uniform on `[-sqrt 3, sqrt 3)`, as in Groot and Warren; cheaper.
    Uniform,
}

/// The DPD thermostat with dissipative weight `W` (`w_D`; `w_R = sqrt(w_D)`).
///
/// As data it is `{ gamma, sigma, kT, rc, weight, noise }` with two of `gamma`, `sigma` and
/// `kT` (the third follows from eq 8, as in the constructors) or all three, which must then
/// satisfy `sigma^2 = 2 gamma kT` to round-off; `noise` defaults to `"gaussian"`. A saved
/// thermostat has all three, so that it loads bit for bit.
///
/// ```
/// use dpd::thermostat::DpdThermostat;
/// use dpd::weight::PowerLaw;
/// let t: DpdThermostat<PowerLaw> =
///     serde_json::from_str(r#"{ "sigma": 3.0, "kT": 1.0, "rc": 1.0, "weight": { "exponent": 0.5 } }"#)
///         .unwrap();
/// assert_eq!(t.gamma(), 4.5);
/// let bad = r#"{ "gamma": 4.5, "sigma": 3.0, "kT": 2.0, "rc": 1.0, "weight": { "exponent": 0.5 } }"#;
/// let error = serde_json::from_str::<DpdThermostat<PowerLaw>>(bad).unwrap_err();
/// assert!(error.to_string().contains("sigma^2 = 2 gamma kT"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    try_from = "DpdThermostatData<W>",
    into = "DpdThermostatData<W>",
    bound(
        serialize = "W: WeightFunction + Serialize",
        deserialize = "W: WeightFunction + Deserialize<'de>"
    )
)]
pub struct DpdThermostat<W> {
    gamma: f64,
    sigma: f64,
    temperature: f64,
    cutoff: f64,
    weight: W,
    noise: NoiseDistribution,
}

impl<W: WeightFunction> DpdThermostat<W> {
    fn checked(gamma: f64, temperature: f64, cutoff: f64, weight: W) -> Result<Self, Error> {
        let gamma = positive("friction gamma", gamma)?;
        let temperature = positive("temperature kT", temperature)?;
        // Valid gamma and kT can still give an infinite sigma (gamma = 1e300, kT = 1e10).
        let sigma = positive("noise amplitude sigma", (2.0 * gamma * temperature).sqrt())?;
        Ok(Self {
            gamma,
            sigma,
            temperature,
            cutoff: positive("cutoff rc", cutoff)?,
            weight,
            noise: NoiseDistribution::Gaussian,
        })
    }

    /// From the friction `gamma` and the temperature `kT`; `sigma = sqrt(2 gamma kT)`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a non-positive or non-finite parameter, given or derived.
    pub fn from_gamma_and_temperature(
        gamma: f64,
        temperature: f64,
        cutoff: f64,
        weight: W,
    ) -> Result<Self, Error> {
        Self::checked(gamma, temperature, cutoff, weight)
    }

    /// From the noise amplitude `sigma` and `kT`; `gamma = sigma^2 / (2 kT)` (eq 8).
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a non-positive or non-finite parameter, given or derived.
    pub fn from_sigma_and_temperature(
        sigma: f64,
        temperature: f64,
        cutoff: f64,
        weight: W,
    ) -> Result<Self, Error> {
        let sigma = positive("noise amplitude sigma", sigma)?;
        let temperature = positive("temperature kT", temperature)?;
        let mut t = Self::checked(
            sigma * sigma / (2.0 * temperature),
            temperature,
            cutoff,
            weight,
        )?;
        t.sigma = sigma;
        Ok(t)
    }

    /// From `gamma` and `sigma`; `kT = sigma^2 / (2 gamma)` (eq 8).
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a non-positive or non-finite parameter, given or derived.
    pub fn from_gamma_and_sigma(
        gamma: f64,
        sigma: f64,
        cutoff: f64,
        weight: W,
    ) -> Result<Self, Error> {
        let gamma = positive("friction gamma", gamma)?;
        let sigma = positive("noise amplitude sigma", sigma)?;
        let mut t = Self::checked(gamma, sigma * sigma / (2.0 * gamma), cutoff, weight)?;
        t.sigma = sigma;
        Ok(t)
    }

    /// The same thermostat drawing its random numbers from `noise`.
    pub fn with_noise(mut self, noise: NoiseDistribution) -> Self {
        self.noise = noise;
        self
    }

    /// The friction coefficient `gamma` (DPD units `[F T / L]`).
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// The noise amplitude `sigma` (DPD units `[F sqrt(T)]`).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The dissipative weight `w_D`.
    pub fn weight(&self) -> W {
        self.weight
    }

    /// The distribution of the random numbers.
    pub fn noise(&self) -> NoiseDistribution {
        self.noise
    }
}

/// The serialised form of [`DpdThermostat`], with the paper's names.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DpdThermostatData<W> {
    #[serde(default)]
    gamma: Option<f64>,
    #[serde(default)]
    sigma: Option<f64>,
    #[serde(default, rename = "kT")]
    temperature: Option<f64>,
    rc: f64,
    weight: W,
    #[serde(default)]
    noise: NoiseDistribution,
}

/// The relative mismatch of `sigma^2` and `2 gamma kT` that three saved parameters may show:
/// the derived one was rounded once, so they agree to a few ulps.
const FLUCTUATION_DISSIPATION_TOLERANCE: f64 = 1e-12;

impl<W: WeightFunction> TryFrom<DpdThermostatData<W>> for DpdThermostat<W> {
    type Error = Error;
    fn try_from(data: DpdThermostatData<W>) -> Result<Self, Error> {
        let (rc, w) = (data.rc, data.weight);
        let thermostat = match (data.gamma, data.sigma, data.temperature) {
            (Some(gamma), None, Some(kt)) => Self::from_gamma_and_temperature(gamma, kt, rc, w),
            (None, Some(sigma), Some(kt)) => Self::from_sigma_and_temperature(sigma, kt, rc, w),
            (Some(gamma), Some(sigma), None) => Self::from_gamma_and_sigma(gamma, sigma, rc, w),
            (Some(gamma), Some(sigma), Some(kt)) => {
                let mut t = Self::from_gamma_and_temperature(gamma, kt, rc, w)?;
                let sigma = positive("noise amplitude sigma", sigma)?;
                let twice_gamma_kt = 2.0 * gamma * kt;
                if (sigma * sigma - twice_gamma_kt).abs()
                    > FLUCTUATION_DISSIPATION_TOLERANCE * twice_gamma_kt
                {
                    return Err(Error::Thermostat(
                        "gamma, sigma and kT break sigma^2 = 2 gamma kT (eq 8); give two of them",
                    ));
                }
                t.sigma = sigma;
                Ok(t)
            }
            _ => Err(Error::Thermostat(
                "give two of gamma, sigma and kT (the third follows from eq 8)",
            )),
        }?;
        Ok(thermostat.with_noise(data.noise))
    }
}

impl<W: WeightFunction> From<DpdThermostat<W>> for DpdThermostatData<W> {
    fn from(t: DpdThermostat<W>) -> Self {
        Self {
            gamma: Some(t.gamma),
            sigma: Some(t.sigma),
            temperature: Some(t.temperature),
            rc: t.cutoff,
            weight: t.weight,
            noise: t.noise,
        }
    }
}

impl<W: WeightFunction> PairThermostat for DpdThermostat<W> {
    #[inline(always)]
    fn cutoff(&self) -> f64 {
        self.cutoff
    }

    fn temperature(&self) -> Option<f64> {
        Some(self.temperature)
    }

    #[inline(always)]
    fn pair_force(&self, r: f64, e_dot_v: f64, noise: PairNoise) -> ThermostatForce {
        let w_r = self.weight.sqrt_value(r / self.cutoff);
        let xi = match self.noise {
            NoiseDistribution::Gaussian => noise.gaussian(),
            NoiseDistribution::Uniform => noise.uniform(),
        };
        ThermostatForce {
            dissipative: -self.gamma * w_r * w_r * e_dot_v,
            random: self.sigma * w_r * xi * noise.inv_sqrt_dt(),
        }
    }
}

/// No thermostat: Newtonian (NVE) dynamics under the conservative force alone.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "crate::data::NoParameters", into = "crate::data::NoParameters")]
pub struct NoThermostat;

impl PairThermostat for NoThermostat {
    fn cutoff(&self) -> f64 {
        0.0
    }
    fn temperature(&self) -> Option<f64> {
        None
    }
    #[inline(always)]
    fn pair_force(&self, _: f64, _: f64, _: PairNoise) -> ThermostatForce {
        ThermostatForce::default()
    }
}
