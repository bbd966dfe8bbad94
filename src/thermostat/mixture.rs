//! The DPD thermostat of a mixture: a friction per pair of species.

use serde::{Deserialize, Serialize};

use super::{NoiseDistribution, PairThermostat, ThermostatForce};
use crate::error::{Error, positive};
use crate::force::SpeciesPairTable;
use crate::rng::PairNoise;
use crate::weight::WeightFunction;

/// The DPD thermostat with a friction `gamma_ij` per pair of species and dissipative weight `W`
/// (`w_D`; `w_R = sqrt(w_D)`), at one temperature: `sigma_ij = sqrt(2 gamma_ij kT)`, eq 8 for
/// every pair, so the mixture is at `kT` whatever the frictions. A colloid whose constituents
/// are a species of their own
/// ([`SuspensionBuilder::constituent_species`](crate::body::SuspensionBuilder::constituent_species))
/// gets its own friction with the solvent this way. With one friction for all pairs, use
/// [`DpdThermostat`](super::DpdThermostat), which looks up no table.
///
/// As data it is `{ gamma, kT, rc, weight, noise }` with `gamma` the table's rows; `noise`
/// defaults to `"gaussian"`.
///
/// ```
/// use dpd::force::SpeciesPairTable;
/// use dpd::thermostat::{MixtureThermostat, PairThermostat};
/// use dpd::weight::PowerLaw;
/// // Solvent 0 and colloid 1: four times the friction between them.
/// let gamma = SpeciesPairTable::from_rows(vec![vec![4.5, 18.0], vec![18.0, 4.5]])?;
/// let t = MixtureThermostat::new(gamma, 1.0, 1.0, PowerLaw::new(0.5)?)?;
/// assert_eq!(t.gamma(0, 1), 18.0);
/// assert_eq!(t.sigma(1, 0), 6.0);
/// assert_eq!(t.temperature(), Some(1.0));
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    try_from = "MixtureThermostatData<W>",
    into = "MixtureThermostatData<W>",
    bound(
        serialize = "W: WeightFunction + Serialize",
        deserialize = "W: WeightFunction + Deserialize<'de>"
    )
)]
pub struct MixtureThermostat<W> {
    gamma: SpeciesPairTable,
    /// `(gamma_ij, sigma_ij)` at `a * species + b`, next to each other for the pair loop.
    coefficients: Vec<(f64, f64)>,
    temperature: f64,
    cutoff: f64,
    weight: W,
    noise: NoiseDistribution,
}

impl<W: WeightFunction> MixtureThermostat<W> {
    /// From the frictions `gamma_ij` (DPD units `[F T / L]`) and the temperature `kT`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a friction, `kT` or `rc` that is not positive and finite, or
    /// a `sigma_ij` that overflows.
    pub fn new(
        gamma: SpeciesPairTable,
        temperature: f64,
        cutoff: f64,
        weight: W,
    ) -> Result<Self, Error> {
        let temperature = positive("temperature kT", temperature)?;
        let species = gamma.species_count();
        let mut coefficients = Vec::with_capacity(species * species);
        for a in 0..species as u32 {
            for b in 0..species as u32 {
                let g = positive("friction gamma", gamma.get(a, b))?;
                let sigma = positive("noise amplitude sigma", (2.0 * g * temperature).sqrt())?;
                coefficients.push((g, sigma));
            }
        }
        Ok(Self {
            gamma,
            coefficients,
            temperature,
            cutoff: positive("cutoff rc", cutoff)?,
            weight,
            noise: NoiseDistribution::Gaussian,
        })
    }

    /// The same thermostat drawing its random numbers from `noise`.
    pub fn with_noise(mut self, noise: NoiseDistribution) -> Self {
        self.noise = noise;
        self
    }

    /// The friction `gamma_ij` between species `a` and `b`.
    ///
    /// # Panics
    /// If a species is beyond the table; simulations check species before they run.
    pub fn gamma(&self, a: u32, b: u32) -> f64 {
        self.coefficients(a, b).0
    }

    /// The noise amplitude `sigma_ij = sqrt(2 gamma_ij kT)` between species `a` and `b`.
    ///
    /// # Panics
    /// If a species is beyond the table; simulations check species before they run.
    pub fn sigma(&self, a: u32, b: u32) -> f64 {
        self.coefficients(a, b).1
    }

    /// The dissipative weight `w_D`.
    pub fn weight(&self) -> W {
        self.weight
    }

    /// The distribution of the random numbers.
    pub fn noise(&self) -> NoiseDistribution {
        self.noise
    }

    #[inline(always)]
    fn coefficients(&self, a: u32, b: u32) -> (f64, f64) {
        self.coefficients[a as usize * self.gamma.species_count() + b as usize]
    }
}

impl<W: WeightFunction> PairThermostat for MixtureThermostat<W> {
    #[inline(always)]
    fn cutoff(&self) -> f64 {
        self.cutoff
    }

    fn temperature(&self) -> Option<f64> {
        Some(self.temperature)
    }

    #[inline(always)]
    fn pair_force(
        &self,
        (a, b): (u32, u32),
        r: f64,
        e_dot_v: f64,
        noise: PairNoise,
    ) -> ThermostatForce {
        let w_r = self.weight.sqrt_value(r / self.cutoff);
        let xi = self.noise.draw(noise);
        ThermostatForce::dpd(
            self.coefficients(a, b),
            w_r,
            e_dot_v,
            xi,
            noise.inv_sqrt_dt(),
        )
    }

    fn check_species(&self, count: usize) -> Result<(), Error> {
        self.gamma.check_species(count)
    }
}

/// The serialised form of [`MixtureThermostat`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MixtureThermostatData<W> {
    gamma: SpeciesPairTable,
    #[serde(rename = "kT")]
    temperature: f64,
    rc: f64,
    weight: W,
    #[serde(default)]
    noise: NoiseDistribution,
}

impl<W: WeightFunction> TryFrom<MixtureThermostatData<W>> for MixtureThermostat<W> {
    type Error = Error;
    fn try_from(data: MixtureThermostatData<W>) -> Result<Self, Error> {
        Ok(Self::new(data.gamma, data.temperature, data.rc, data.weight)?.with_noise(data.noise))
    }
}

impl<W: WeightFunction> From<MixtureThermostat<W>> for MixtureThermostatData<W> {
    fn from(t: MixtureThermostat<W>) -> Self {
        Self {
            gamma: t.gamma,
            temperature: t.temperature,
            rc: t.cutoff,
            weight: t.weight,
            noise: t.noise,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::NoiseStream;
    use crate::thermostat::DpdThermostat;
    use crate::weight::PowerLaw;

    /// Each pair of species feels the uniform thermostat of its own friction, bit for bit, with
    /// `sigma_ij^2 = 2 gamma_ij kT` for every pair; the saved form loads back to the same
    /// thermostat; species beyond the table and non-positive frictions are refused.
    #[test]
    fn each_pair_of_species_feels_the_uniform_thermostat_of_its_friction() {
        let (kt, rc) = (1.3, 1.2);
        let weight = PowerLaw::new(0.5).expect("weight");
        let rows = vec![
            vec![4.5, 18.0, 1.0],
            vec![18.0, 0.5, 2.0],
            vec![1.0, 2.0, 9.0],
        ];
        let table = SpeciesPairTable::from_rows(rows.clone()).expect("table");
        let t = MixtureThermostat::new(table, kt, rc, weight)
            .expect("thermostat")
            .with_noise(NoiseDistribution::Uniform);
        let noise = NoiseStream::new(5).at_step(9, 0.01).pair(3, 8);
        for (a, row) in rows.iter().enumerate() {
            for (b, &gamma) in row.iter().enumerate() {
                let (a, b) = (a as u32, b as u32);
                let uniform = DpdThermostat::from_gamma_and_temperature(gamma, kt, rc, weight)
                    .expect("uniform")
                    .with_noise(NoiseDistribution::Uniform);
                assert_eq!((t.gamma(a, b), t.sigma(a, b)), (gamma, uniform.sigma()));
                let sigma = t.sigma(a, b);
                assert!((sigma * sigma - 2.0 * gamma * kt).abs() < 1e-14 * gamma);
                assert_eq!(
                    t.pair_force((a, b), 0.4, -1.7, noise),
                    uniform.pair_force((a, b), 0.4, -1.7, noise)
                );
            }
        }
        assert_eq!(t.check_species(3), Ok(()));
        assert_eq!(
            t.check_species(4),
            Err(Error::UnknownSpecies {
                species: 3,
                count: 3
            })
        );
        let saved = serde_json::to_string(&t).expect("save");
        let loaded: MixtureThermostat<PowerLaw> = serde_json::from_str(&saved).expect("load");
        assert_eq!(loaded, t);
        let negative = SpeciesPairTable::from_rows(vec![vec![1.0, -1.0], vec![-1.0, 1.0]]);
        assert_eq!(
            MixtureThermostat::new(negative.expect("table"), kt, rc, weight),
            Err(Error::NotPositive {
                name: "friction gamma",
                value: -1.0
            })
        );
    }
}
