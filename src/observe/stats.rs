//! Time averages with error bars from block averaging (H. Flyvbjerg and H. G. Petersen,
//! J. Chem. Phys. 91, 461 (1989)), with the automatic choice of the block size of M. Jonsson,
//! Phys. Rev. E 98, 043304 (2018), and [`Measured`], a value with its standard error, the form
//! in which the estimators of [`observe`](crate::observe) and [`rheology`](crate::rheology)
//! pass results on.

use crate::error::{Error, finite};

/// The fewest blocks a blocking level must have to be used.
pub const MIN_BLOCKS: usize = 16;

/// The fewest coarser levels that must exist above the chosen one, so that the choice is
/// tested against the long-time correlations too.
const MIN_COARSER_LEVELS: usize = 2;

/// A series of scalar samples (a temperature, a pressure, ...) in the order they were taken,
/// with its mean and the standard error of the mean.
///
/// Successive samples of a simulation are correlated, so the naive `s / sqrt(N)` underestimates
/// the error of the mean. [`block_average`](Self::block_average) estimates it honestly by block
/// averaging; see [`BlockAverage`] for the rule. The statistics are in the units of the samples.
///
/// ```
/// use dpd::observe::TimeSeries;
/// use rand::SeedableRng;
/// use rand::distr::{Distribution, StandardUniform};
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let mut series = TimeSeries::new();
/// for _ in 0..4000 {
///     let u: f64 = StandardUniform.sample(&mut rng); // independent, uniform on [0, 1)
///     series.push(u);
/// }
/// assert_eq!(series.len(), 4000);
/// let (mean, se) = (series.mean()?, series.standard_error()?);
/// let exact = (1.0f64 / 12.0 / 4000.0).sqrt(); // sigma / sqrt(N) for independent samples
/// assert!((se / exact - 1.0).abs() < 0.2);
/// assert!((mean - 0.5).abs() < 4.0 * se);
/// let short: TimeSeries = [1.0, 2.0, 3.0].into_iter().collect();
/// assert_eq!(short.mean()?, 2.0);
/// assert!(short.standard_error().is_err()); // too few samples for block averaging
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TimeSeries {
    samples: Vec<f64>,
}

impl TimeSeries {
    /// An empty series.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a sample.
    pub fn push(&mut self, x: f64) {
        self.samples.push(x);
    }

    /// The samples, in order.
    pub fn samples(&self) -> &[f64] {
        &self.samples
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The mean of the samples.
    ///
    /// # Errors
    /// [`Error::Observable`] for an empty series; [`Error::NotFinite`] if a sample is not
    /// finite.
    pub fn mean(&self) -> Result<f64, Error> {
        self.check()?;
        Ok(mean(&self.samples))
    }

    /// The sample variance `sum (x - mean)^2 / (N - 1)` of single samples (not of the mean).
    ///
    /// # Errors
    /// [`Error::Observable`] with fewer than two samples; [`Error::NotFinite`] as
    /// [`mean`](Self::mean).
    pub fn variance(&self) -> Result<f64, Error> {
        self.check()?;
        if self.samples.len() < 2 {
            return Err(Error::Observable("a variance needs at least two samples"));
        }
        let m = mean(&self.samples);
        let n = self.samples.len() as f64;
        Ok(self.samples.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0))
    }

    /// The standard error of the mean, [`BlockAverage::standard_error`].
    ///
    /// # Errors
    /// As [`block_average`](Self::block_average).
    pub fn standard_error(&self) -> Result<f64, Error> {
        Ok(self.block_average()?.standard_error)
    }

    /// The mean with the standard error of `batches` batch means: the series cut into
    /// contiguous batches of `len / batches` samples (at least one; the samples left over at
    /// the end are left out), the error the standard deviation of their means over the square
    /// root of their number. Batches as long as the correlation time or longer give an honest
    /// error with one degree of freedom fewer than batches, where
    /// [`block_average`](Self::block_average) refuses a series too short for its correlation
    /// time; a series of `batches` samples is taken as the batch means themselves.
    ///
    /// ```
    /// use dpd::observe::TimeSeries;
    /// // 0, 1, ..., 31 in 16 batches of two: means 0.5, 2.5, ..., 30.5.
    /// let series: TimeSeries = (0..32).map(f64::from).collect();
    /// let m = series.batch_means(16)?;
    /// assert_eq!(m.value, 15.5);
    /// // Their sample variance is 4 times that of 0, 1, ..., 15: 4 (16 x 17 / 12) = 272 / 3.
    /// assert!((m.standard_error - (272.0f64 / 3.0 / 16.0).sqrt()).abs() < 1e-12);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NotPositive`] for no batches; [`Error::Observable`] for fewer than two batch
    /// means; [`Error::NotFinite`] as [`mean`](Self::mean).
    pub fn batch_means(&self, batches: usize) -> Result<Measured, Error> {
        if batches == 0 {
            return Err(Error::NotPositive {
                name: "number of batches",
                value: 0.0,
            });
        }
        let batch = (self.len() / batches).max(1);
        let means: TimeSeries = self
            .samples
            .chunks_exact(batch)
            .map(|b| b.iter().sum::<f64>() / batch as f64)
            .collect();
        let error = (means.variance()? / means.len() as f64).sqrt();
        Measured::new(means.mean()?, error)
    }

    /// The block analysis: every level with at least [`MIN_BLOCKS`] blocks and the level chosen
    /// among them (the rule is in [`BlockAverage`]'s docs). O(N) time.
    ///
    /// # Errors
    /// [`Error::NotFinite`] if a sample is not finite; [`Error::Observable`] with fewer than
    /// `4 * MIN_BLOCKS = 64` samples, or when no level passes the test with two coarser levels
    /// above it: the series is then too short for its correlation time, and any error estimate
    /// would be too small.
    pub fn block_average(&self) -> Result<BlockAverage, Error> {
        self.check()?;
        let mut blocks = self.samples.clone();
        let mut levels = Vec::new();
        let mut block_size = 1;
        while blocks.len() >= MIN_BLOCKS {
            levels.push(BlockLevel::of(&blocks, block_size));
            blocks = blocks
                .chunks_exact(2)
                .map(|p| 0.5 * (p[0] + p[1]))
                .collect();
            block_size *= 2;
        }
        if levels.len() < MIN_COARSER_LEVELS + 1 {
            return Err(Error::Observable(
                "block averaging needs at least 64 samples (16 blocks at three levels)",
            ));
        }
        let d = levels.len();
        let test = |k: usize| {
            let statistic: f64 = levels[k..]
                .iter()
                .map(|l| l.blocks as f64 * l.autocorrelation * l.autocorrelation)
                .sum();
            statistic < chi_square_quantile_999(d - k)
        };
        let level = (0..d)
            .find(|&k| test(k))
            .filter(|&k| k + MIN_COARSER_LEVELS < d)
            .ok_or(Error::Observable(
                "block averaging found no uncorrelated block size: the series is too short for \
                 its correlation time",
            ))?;
        Ok(BlockAverage {
            mean: mean(&self.samples),
            samples: self.samples.len(),
            standard_error: levels[level].corrected_standard_error,
            level,
            levels,
        })
    }

    fn check(&self) -> Result<(), Error> {
        if let Some(&value) = self.samples.iter().find(|x| !x.is_finite()) {
            return Err(Error::NotFinite {
                name: "time series sample",
                value,
            });
        }
        if self.samples.is_empty() {
            return Err(Error::Observable("the time series is empty"));
        }
        Ok(())
    }
}

impl Extend<f64> for TimeSeries {
    fn extend<I: IntoIterator<Item = f64>>(&mut self, samples: I) {
        self.samples.extend(samples);
    }
}

impl FromIterator<f64> for TimeSeries {
    fn from_iter<I: IntoIterator<Item = f64>>(samples: I) -> Self {
        Self {
            samples: samples.into_iter().collect(),
        }
    }
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// The 99.9% quantile of the chi-square distribution with `dof >= 1` degrees of freedom:
/// tabulated up to 10, then the Wilson-Hilferty approximation (within 0.6% there).
fn chi_square_quantile_999(dof: usize) -> f64 {
    const TABLE: [f64; 10] = [
        10.828, 13.816, 16.266, 18.467, 20.515, 22.458, 24.322, 26.124, 27.877, 29.588,
    ];
    /// The 99.9% quantile of the standard normal distribution.
    const Z: f64 = 3.090_232_306;
    if let Some(&q) = TABLE.get(dof.wrapping_sub(1)) {
        return q;
    }
    let k = dof as f64;
    let c = 2.0 / (9.0 * k);
    k * (1.0 - c + Z * c.sqrt()).powi(3)
}

/// One level of the blocking transformation: the means of consecutive blocks of
/// `block_size = 2^k` samples (an incomplete block at the end is left out).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockLevel {
    /// The number of consecutive samples averaged into one block, `2^k`.
    pub block_size: usize,
    /// The number of complete blocks `n`.
    pub blocks: usize,
    /// Flyvbjerg and Petersen's estimate, `sqrt(s^2 / n)` with `s^2` the variance of the
    /// block means: correct once the block means are uncorrelated.
    pub standard_error: f64,
    /// The lag-1 autocorrelation `r = c_1 / s^2` of the block means, with
    /// `c_1 = sum (b_m - mean)(b_(m+1) - mean) / (n - 1)`.
    pub autocorrelation: f64,
    /// The estimate with the correlation of neighboring blocks included,
    /// `sqrt((s^2 + 2 c_1) / n)` (clamped at zero): it removes the leading, `1 / block_size`,
    /// bias of `standard_error` for a series whose correlations decay fast enough.
    pub corrected_standard_error: f64,
}

impl BlockLevel {
    fn of(blocks: &[f64], block_size: usize) -> Self {
        let n = blocks.len() as f64;
        let m = mean(blocks);
        let variance = blocks.iter().map(|b| (b - m) * (b - m)).sum::<f64>() / (n - 1.0);
        let covariance = blocks
            .windows(2)
            .map(|w| (w[0] - m) * (w[1] - m))
            .sum::<f64>()
            / (n - 1.0);
        let autocorrelation = if variance > 0.0 {
            covariance / variance
        } else {
            0.0
        };
        Self {
            block_size,
            blocks: blocks.len(),
            standard_error: (variance / n).sqrt(),
            autocorrelation,
            corrected_standard_error: ((variance + 2.0 * covariance).max(0.0) / n).sqrt(),
        }
    }
}

/// The result of block averaging a [`TimeSeries`]: its mean and the standard error of the mean.
///
/// Level `k` of the blocking holds the means of consecutive blocks of `2^k` samples; the
/// levels used are those with at least [`MIN_BLOCKS`] = 16 blocks. The standard error of the
/// block means rises with `k` until the blocks are much longer than the correlation time, and
/// then stays on a plateau, the true standard error (Flyvbjerg and Petersen). The level is
/// chosen by Jonsson's test: the first level `k` at which the lag-1 autocorrelations `r_j` of
/// the block means, at `k` and every coarser level, are consistent with zero,
/// `sum_(j >= k) n_j r_j^2 < chi^2_(0.999)(number of those levels)` (for uncorrelated blocks
/// `n r^2` is approximately chi-square with one degree of freedom). It must have at least two
/// coarser levels above it, or there is no reliable answer and
/// [`TimeSeries::block_average`] fails. The error reported is that level's
/// [`corrected_standard_error`](BlockLevel::corrected_standard_error), which also counts the
/// correlation between neighboring blocks and so removes the residual bias of the first
/// uncorrelated-looking level.
///
/// Tested on AR(1) series (`x' = rho x + noise`, 200 seeds each), with `N / tau` the length in
/// units of the integrated correlation time `tau = (1 + rho) / (1 - rho)`: the mean ratio to
/// the exact standard error is 0.98 to 1.00 with a scatter of 1% (`N / tau = 16384`) to 12%
/// (`N / tau ~ 100-170`), with no refusals for `N / tau >= 1000`; it is 0.95 at `N / tau = 82`
/// and 0.83 at `N / tau = 41`, where a third of the series are refused; series of
/// `N / tau = 8` are always refused. Anticorrelated series (`rho = -0.5`) get the right error
/// too, where the plain plateau value overestimates it by 70%.
///
/// ```
/// use dpd::observe::TimeSeries;
/// use rand::SeedableRng;
/// use rand::distr::Distribution;
/// use rand_distr::StandardNormal;
/// // An AR(1) process x' = rho x + noise: unit variance, correlation time ~ 1 / (1 - rho).
/// let (rho, n) = (0.9f64, 1 << 16);
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
/// let mut x: f64 = StandardNormal.sample(&mut rng);
/// let mut series = TimeSeries::new();
/// for _ in 0..n {
///     series.push(x);
///     let noise: f64 = StandardNormal.sample(&mut rng);
///     x = rho * x + (1.0 - rho * rho).sqrt() * noise;
/// }
/// let blocks = series.block_average()?;
/// let exact = ((1.0 + rho) / (1.0 - rho) / n as f64).sqrt(); // for n >> 1 / (1 - rho)
/// assert!((blocks.standard_error / exact - 1.0).abs() < 0.2);
/// assert!(blocks.levels[blocks.level].block_size >= 16);
/// assert!(blocks.levels[0].standard_error < 0.3 * exact); // the naive error is far too small
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BlockAverage {
    /// The mean of all the samples.
    pub mean: f64,
    /// The number of samples.
    pub samples: usize,
    /// The standard error of the mean.
    pub standard_error: f64,
    /// The index in [`levels`](Self::levels) of the chosen level.
    pub level: usize,
    /// Every level with at least [`MIN_BLOCKS`] blocks, finest first.
    pub levels: Vec<BlockLevel>,
}

impl BlockAverage {
    /// The largest Flyvbjerg-Petersen standard error over the levels: a conservative
    /// alternative to [`standard_error`](Self::standard_error), biased upwards and noisy
    /// (the coarsest levels have only a few blocks).
    pub fn max_standard_error(&self) -> f64 {
        self.levels
            .iter()
            .map(|l| l.standard_error)
            .fold(0.0, f64::max)
    }
}

/// A measured value with its standard error (one standard deviation of the estimate), in
/// the units of the value.
///
/// [`BlockAverage`]'s mean and standard error convert into one with `From`.
///
/// ```
/// use dpd::observe::Measured;
/// let eta = Measured::new(4.0, 0.02)?;
/// assert_eq!(eta.relative_error(), 0.005);
/// assert!(Measured::new(4.0, -1.0).is_err());
/// assert!(Measured::new(f64::NAN, 0.1).is_err());
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// The estimate.
    pub value: f64,
    /// Its standard error, `>= 0`.
    pub standard_error: f64,
}

impl Measured {
    /// A value with its standard error.
    ///
    /// # Errors
    /// [`Error::NotFinite`] for a non-finite value; [`Error::OutOfRange`] for a standard
    /// error that is negative or not finite.
    pub fn new(value: f64, standard_error: f64) -> Result<Self, Error> {
        let m = Self {
            value,
            standard_error,
        };
        m.check("value")?;
        Ok(m)
    }

    /// The relative error `standard_error / |value|` (infinite for a zero value).
    pub fn relative_error(&self) -> f64 {
        self.standard_error / self.value.abs()
    }

    /// Checks that the value is finite (reported as `name`) and the standard error is
    /// non-negative and finite.
    pub(crate) fn check(&self, name: &'static str) -> Result<(), Error> {
        finite(name, self.value)?;
        if !(self.standard_error.is_finite() && self.standard_error >= 0.0) {
            return Err(Error::OutOfRange {
                name: "standard error",
                value: self.standard_error,
                range: "[0, inf)",
            });
        }
        Ok(())
    }
}

/// `value+-standard_error`, both to the precision given (`{:.3}`) or each as `f64` writes it.
///
/// ```
/// use dpd::observe::Measured;
/// let kt = Measured::new(1.00123, 0.0042)?;
/// assert_eq!(format!("{kt:.3}"), "1.001+-0.004");
/// assert_eq!(format!("{kt}"), "1.00123+-0.0042");
/// # Ok::<(), dpd::Error>(())
/// ```
impl std::fmt::Display for Measured {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match f.precision() {
            Some(digits) => write!(
                f,
                "{:.digits$}+-{:.digits$}",
                self.value, self.standard_error
            ),
            None => write!(f, "{}+-{}", self.value, self.standard_error),
        }
    }
}

impl From<&BlockAverage> for Measured {
    fn from(b: &BlockAverage) -> Self {
        Self {
            value: b.mean,
            standard_error: b.standard_error,
        }
    }
}
