//! Pairwise thermostats: the DPD dissipative and random forces (eqs 3-8, 11-13).
//!
//! A [`PairThermostat`] gives the magnitudes along `e_ij` of a velocity-dependent friction and a
//! random force for one pair. [`DpdThermostat`] is the DPD one,
//!
//! `F_D = -gamma w_D(r) (e_ij . v_ij)`, `F_R = sigma w_R(r) theta_ij`,
//!
//! with `sigma^2 = 2 gamma kT` (eq 8) enforced at construction: the user gives two of `gamma`,
//! `sigma` and `kT`, the third follows. The weight `w_R = sqrt(w_D)` is evaluated once and
//! `w_D = w_R^2`, so eq 7 holds by construction. [`MixtureThermostat`] is the same with a
//! friction `gamma_ij` per pair of species (and `sigma_ij` by eq 8 for each);
//! [`NoThermostat`] gives NVE dynamics.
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

mod mixture;

pub use mixture::MixtureThermostat;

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

/// The dissipative and random impulses on `i` along `e_ij` over one time step for one pair
/// ([`PairThermostat::pair_impulse`]); `j` receives the opposite.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairImpulse {
    /// The friction's impulse (DPD momentum units).
    pub dissipative: f64,
    /// The noise's impulse (DPD momentum units).
    pub random: f64,
}

impl PairImpulse {
    /// Both together: the change of `i`'s momentum along `e_ij`.
    pub fn total(&self) -> f64 {
        self.dissipative + self.random
    }
}

/// A pairwise, momentum-conserving thermostat.
///
/// It acts in one of two ways, as the integrator chooses
/// ([`Integrator::splits_thermostat`](crate::integrate::Integrator::splits_thermostat)): as
/// forces in the pair loop ([`pair_force`](Self::pair_force)), or as impulses that update the
/// velocities of one pair after another ([`pair_impulse`](Self::pair_impulse), Shardlow's
/// splitting).
pub trait PairThermostat: Send + Sync {
    /// The distance beyond which it acts on no pair.
    fn cutoff(&self) -> f64;
    /// The temperature `kT` it drives the system to, if any (DPD energy units).
    fn temperature(&self) -> Option<f64>;
    /// The forces on `i` along `e_ij` for the pair of species `species = (s_i, s_j)` at
    /// distance `r < cutoff()` with `e_dot_v = e_ij . v_ij`. `noise` gives the pair's random
    /// number for this step. Swapping the species gives the same forces.
    fn pair_force(
        &self,
        species: (u32, u32),
        r: f64,
        e_dot_v: f64,
        noise: PairNoise,
    ) -> ThermostatForce;

    /// Checks that the thermostat is defined for species `0..count` (`count - 1` is the largest
    /// species any particle has).
    ///
    /// # Errors
    /// [`Error::UnknownSpecies`] when it is not.
    fn check_species(&self, count: usize) -> Result<(), Error> {
        let _ = count;
        Ok(())
    }

    /// The impulses on `i` along `e_ij` over a step `dt` for a pair of `species` at distance
    /// `r < cutoff()` with `e_dot_v = e_ij . v_ij`, when velocities are updated pair by pair;
    /// `mu = 1/m_i + 1/m_j` is the pair's inverse reduced mass.
    ///
    /// The default is Shardlow's S1 scheme (Shardlow, SIAM J. Sci. Comput. 24, 1267 (2003)) for
    /// a friction linear in `e_dot_v`, as DPD's is: with `g = gamma w_D` and the random impulse
    /// `J = sigma w_R xi sqrt(dt)` (both read from [`pair_force`](Self::pair_force)), half a
    /// step explicit and half implicit give the new relative velocity
    ///
    /// `u' = (u (1 - mu g dt / 2) + mu J) / (1 + mu g dt / 2)`,
    ///
    /// and the impulse `(u' - u) / mu`. It is stable at any `dt`, and an isolated pair keeps
    /// `<u^2> = mu kT` exactly. A thermostat whose friction is not linear overrides it.
    ///
    /// ```
    /// use dpd::rng::NoiseStream;
    /// use dpd::thermostat::{DpdThermostat, PairThermostat};
    /// use dpd::weight::PowerLaw;
    /// let t = DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(1.0)?)?;
    /// let noise = NoiseStream::new(1).at_step(1, 0.05).pair(0, 1);
    /// let impulse = t.pair_impulse((0, 0), 0.5, 2.0, 2.0, 0.05, noise);
    /// // The friction acts against the approach, and the noise is that of the pair force.
    /// assert!(impulse.dissipative < 0.0);
    /// assert_eq!(impulse.random, t.pair_force((0, 0), 0.5, 2.0, noise).random * 0.05);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    #[inline(always)]
    fn pair_impulse(
        &self,
        species: (u32, u32),
        r: f64,
        e_dot_v: f64,
        mu: f64,
        dt: f64,
        noise: PairNoise,
    ) -> PairImpulse {
        let unit = self.pair_force(species, r, 1.0, noise);
        let g = -unit.dissipative;
        let random = unit.random * dt;
        let total = (random - g * dt * e_dot_v) / (1.0 + 0.5 * mu * g * dt);
        PairImpulse {
            dissipative: total - random,
            random,
        }
    }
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
    fn pair_force(&self, _: (u32, u32), r: f64, e_dot_v: f64, noise: PairNoise) -> ThermostatForce {
        let w_r = self.weight.sqrt_value(r / self.cutoff);
        let xi = self.noise.draw(noise);
        ThermostatForce::dpd(
            (self.gamma, self.sigma),
            w_r,
            e_dot_v,
            xi,
            noise.inv_sqrt_dt(),
        )
    }
}

impl ThermostatForce {
    /// The DPD forces of eqs 3-6 with friction and noise amplitude `(gamma, sigma)`, the random
    /// weight `w_r` (`w_D = w_r^2`, so that eq 7 holds by construction), `e_dot_v = e_ij .
    /// v_ij`, the pair's random number `xi` and `1 / sqrt(dt)`.
    #[inline(always)]
    fn dpd((gamma, sigma): (f64, f64), w_r: f64, e_dot_v: f64, xi: f64, inv_sqrt_dt: f64) -> Self {
        Self {
            dissipative: -gamma * w_r * w_r * e_dot_v,
            random: sigma * w_r * xi * inv_sqrt_dt,
        }
    }
}

impl NoiseDistribution {
    /// The pair's random number `xi` from this distribution.
    #[inline(always)]
    fn draw(self, noise: PairNoise) -> f64 {
        match self {
            Self::Gaussian => noise.gaussian(),
            Self::Uniform => noise.uniform(),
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
    fn pair_force(&self, _: (u32, u32), _: f64, _: f64, _: PairNoise) -> ThermostatForce {
        ThermostatForce::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::NoiseStream;
    use crate::weight::PowerLaw;

    /// Shardlow's S1 update of one isolated pair is the AR(1) map `u' = c u + b xi` with
    /// `c = (1 - a) / (1 + a)`, `a = mu g dt / 2`, and `b^2 = mu kT (1 - c^2)`, so that
    /// `<u^2> = mu kT` at any dt. Over N steps the regression of `u'` on `u` estimates `c` with
    /// standard error `sqrt((1 - c^2) / N)`, and the sample variance estimates `mu kT` with
    /// relative error `sqrt(2 (1 + c^2) / ((1 - c^2) N))`; both must fall within five of
    /// them, from dt = 0.01 (c = 0.97) to dt = 10 (c = -0.89, far past any explicit scheme).
    #[test]
    fn an_isolated_pair_relaxes_as_s1_and_keeps_mu_kt_at_any_time_step() {
        let (gamma, kt, r, mu) = (4.5, 1.0, 0.5, 1.5);
        let weight = PowerLaw::new(1.0).expect("weight");
        let t = DpdThermostat::from_gamma_and_temperature(gamma, kt, 1.0, weight).expect("t");
        let steps = 200_000;
        for dt in [0.01, 0.1, 1.0, 10.0] {
            let a = 0.5 * mu * gamma * (1.0 - r) * dt;
            let c = (1.0 - a) / (1.0 + a);
            let stream = NoiseStream::new(17);
            let mut u = 0.0;
            let (mut uu, mut u_next_u, mut sum2) = (0.0, 0.0, 0.0);
            for step in 0..steps {
                let noise = stream.at_step(step, dt).pair(0, 1);
                let next = u + mu * t.pair_impulse((0, 0), r, u, mu, dt, noise).total();
                if step >= 1000 {
                    uu += u * u;
                    u_next_u += next * u;
                    sum2 += next * next;
                }
                u = next;
            }
            let n = (steps - 1000) as f64;
            let slope = u_next_u / uu;
            let slope_error = ((1.0 - c * c) / n).sqrt();
            assert!(
                (slope - c).abs() < 5.0 * slope_error,
                "dt {dt}: slope {slope}, expected {c} +- {slope_error}"
            );
            let variance = sum2 / n;
            let relative = (2.0 * (1.0 + c * c) / ((1.0 - c * c) * n)).sqrt();
            assert!(
                (variance / (mu * kt) - 1.0).abs() < 5.0 * relative,
                "dt {dt}: <u^2> = {variance}, expected {} +- {}",
                mu * kt,
                relative * mu * kt
            );
        }
    }

    /// No thermostat, no impulse.
    #[test]
    fn no_thermostat_gives_no_impulse() {
        let noise = NoiseStream::new(1).at_step(3, 0.1).pair(2, 5);
        assert_eq!(
            NoThermostat.pair_impulse((0, 1), 0.3, 2.0, 2.0, 0.1, noise),
            PairImpulse::default()
        );
    }
}
