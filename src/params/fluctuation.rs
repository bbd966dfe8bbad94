//! The fluctuation-dissipation relation `sigma^2 = 2 gamma kT` (eq 8).

use crate::error::{Error, derived_positive, positive};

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
