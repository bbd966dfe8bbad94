//! The mean squared displacement and the self-diffusion coefficient.

use crate::boundary::PeriodicBox;
use crate::error::Error;
use crate::simulation::View;
use crate::space::Space;

/// The number of interleaved particle groups (ids `k`, `k + G`, `k + 2G`, ...) whose separate
/// mean squared displacements give the error of the diffusion coefficient.
const GROUPS: usize = 8;

/// The mean squared displacement `MSD(t) = (1/N) sum_i |r_i(t) - r_i(t_0)|^2` since the first
/// sample `t_0`, following every particle by its id.
///
/// Positions in a simulation are wrapped into the box and its arrays are reordered, so the
/// displacement of each particle is unwrapped by summing, sample to sample, the minimum image
/// of its change of position. That is exact as long as no particle moves half a box edge
/// between two samples; a sample in which some particle moved more than a quarter of the
/// smallest edge is refused (sample more often), which leaves a safety margin of a factor two
/// for the fastest particle one did not see. Lengths are in DPD length units, times in DPD time
/// units, so the MSD is in length^2 and the diffusion coefficient in length^2 / time. The
/// centre-of-mass motion is not subtracted (DPD conserves momentum; start from zero total
/// momentum, as [`ParticleSet::random_fluid`](crate::particles::ParticleSet::random_fluid) does).
///
/// ```
/// use dpd::observe::MeanSquaredDisplacement;
/// use dpd::prelude::*;
/// let b = PeriodicBox::<D3>::cubic(5.0)?;
/// let mut sim = Simulation::builder(b)
///     .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 7)?)
///     .pair_force(SoftRepulsion::new(25.0, 1.0)?)
///     .thermostat(DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(2.0)?)?)
///     .time_step(0.04)
///     .build()?;
/// let mut msd = MeanSquaredDisplacement::new(sim.periodic_box());
/// msd.sample(&sim)?;
/// for _ in 0..20 {
///     sim.run(5)?;
///     msd.sample(&sim)?;
/// }
/// let (t, r2) = msd.points().last().copied().unwrap();
/// assert!((t - 4.0).abs() < 1e-12 && r2 > 0.0);
/// let d = msd.self_diffusion(1.0)?; // slope of MSD(t) for t >= 1, over 2d
/// assert!(d > 0.0);
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct MeanSquaredDisplacement<S: Space> {
    periodic_box: PeriodicBox<S>,
    /// The largest accepted squared displacement between two samples.
    max_step2: f64,
    /// The position of each particle (by id) at the last sample.
    last: Vec<S::Vector>,
    /// The unwrapped displacement of each particle (by id) since the first sample.
    displacement: Vec<S::Vector>,
    /// Scratch: which ids a sample has seen.
    seen: Vec<bool>,
    times: Vec<f64>,
    msd: Vec<f64>,
    /// The MSD of each group, `group_msd[sample * groups + g]`.
    group_msd: Vec<f64>,
    groups: usize,
}

impl<S: Space> MeanSquaredDisplacement<S> {
    /// An empty MSD for particles in `periodic_box`.
    pub fn new(periodic_box: &PeriodicBox<S>) -> Self {
        let quarter = 0.25 * S::min_element(periodic_box.edges());
        Self {
            periodic_box: *periodic_box,
            max_step2: quarter * quarter,
            last: Vec::new(),
            displacement: Vec::new(),
            seen: Vec::new(),
            times: Vec::new(),
            msd: Vec::new(),
            group_msd: Vec::new(),
            groups: 0,
        }
    }

    /// Records `(sim.time(), MSD)` for the simulation's current configuration; the first sample
    /// sets the time origin's positions.
    ///
    /// # Errors
    /// As [`sample_positions`](Self::sample_positions), and [`Error::Observable`] if the
    /// simulation's box is not the one the MSD was made for.
    pub fn sample(&mut self, sim: &dyn View<S>) -> Result<(), Error> {
        super::check_box(
            sim.periodic_box(),
            &self.periodic_box,
            "the simulation's box is not the box the MSD was made for",
        )?;
        let p = sim.particles();
        self.sample_positions(sim.time(), p.ids(), p.positions())
    }

    /// Records `(time, MSD)` from positions (in any periodic image) labelled by `ids`, a
    /// permutation of `0..N` (slot `k` holds particle `ids[k]`). A refused sample changes
    /// nothing.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] if `ids` and `positions` differ in length or the particle
    /// count changed; [`Error::Observable`] if `ids` is not a permutation of `0..N`, if `time`
    /// does not increase, or if a position is not finite; [`Error::OutOfRange`] (the
    /// displacement) if some particle moved more than a quarter of the smallest box edge since
    /// the last sample.
    pub fn sample_positions(
        &mut self,
        time: f64,
        ids: &[u32],
        positions: &[S::Vector],
    ) -> Result<(), Error> {
        let n = positions.len();
        if ids.len() != n {
            return Err(Error::LengthMismatch {
                name: "ids",
                got: ids.len(),
                expected: n,
            });
        }
        let first = self.times.is_empty();
        if !first && n != self.last.len() {
            return Err(Error::LengthMismatch {
                name: "positions",
                got: n,
                expected: self.last.len(),
            });
        }
        if !time.is_finite() {
            return Err(Error::NotFinite {
                name: "MSD sample time",
                value: time,
            });
        }
        if self.times.last().is_some_and(|&t| time <= t) {
            return Err(Error::Observable("MSD sample times must increase"));
        }
        self.seen.clear();
        self.seen.resize(n, false);
        for &id in ids {
            match self.seen.get_mut(id as usize) {
                Some(seen) if !*seen => *seen = true,
                _ => {
                    return Err(Error::Observable(
                        "MSD particle ids must be a permutation of 0..N",
                    ));
                }
            }
        }
        if positions.iter().any(|&r| !S::is_finite(r)) {
            return Err(Error::Observable("an MSD sample has a non-finite position"));
        }
        if first {
            self.last.clear();
            self.last.resize(n, S::zero());
            for (&id, &r) in ids.iter().zip(positions) {
                self.last[id as usize] = r;
            }
            self.displacement.clear();
            self.displacement.resize(n, S::zero());
            self.groups = GROUPS.min(n);
        } else {
            let mut largest2 = 0.0f64;
            for (&id, &r) in ids.iter().zip(positions) {
                let d = self.periodic_box.minimum_image(r - self.last[id as usize]);
                largest2 = largest2.max(S::dot(d, d));
            }
            if largest2 > self.max_step2 {
                return Err(Error::OutOfRange {
                    name: "displacement between MSD samples (sample more often)",
                    value: largest2.sqrt(),
                    range: "[0, a quarter of the smallest box edge]",
                });
            }
            for (&id, &r) in ids.iter().zip(positions) {
                let k = id as usize;
                self.displacement[k] += self.periodic_box.minimum_image(r - self.last[k]);
                self.last[k] = r;
            }
        }
        let groups = self.groups;
        let start = self.group_msd.len();
        self.group_msd.resize(start + groups, 0.0);
        let mut total = 0.0;
        for (k, &d) in self.displacement.iter().enumerate() {
            let d2 = S::dot(d, d);
            total += d2;
            self.group_msd[start + k % groups] += d2;
        }
        for (g, value) in self.group_msd[start..].iter_mut().enumerate() {
            *value /= group_size(n, groups, g) as f64;
        }
        self.times.push(time);
        self.msd.push(total / n as f64);
        Ok(())
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether no sample was taken.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The sample times (the simulation's time, not shifted to the first sample).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The MSD at each sample time (0 at the first).
    pub fn msd(&self) -> &[f64] {
        &self.msd
    }

    /// The `(time, MSD)` pairs.
    pub fn points(&self) -> Vec<(f64, f64)> {
        self.times
            .iter()
            .copied()
            .zip(self.msd.iter().copied())
            .collect()
    }

    /// The self-diffusion coefficient `D = slope / (2 d)`, with the slope of `MSD(t)` fitted by
    /// least squares over the samples at `t >= from_time` (choose `from_time` past the
    /// ballistic regime, `t >> m / gamma`-like relaxation times).
    ///
    /// # Errors
    /// [`Error::Observable`] if fewer than two samples lie at or after `from_time`.
    pub fn self_diffusion(&self, from_time: f64) -> Result<f64, Error> {
        let first = self.first_at(from_time)?;
        Ok(slope(&self.times[first..], &self.msd[first..]) / (2.0 * S::DIM as f64))
    }

    /// [`self_diffusion`](Self::self_diffusion) with its standard error, `(D, error)`.
    ///
    /// The MSD at different times is strongly correlated (it is a running sum), so the residuals
    /// of the fit say nothing about its error. Instead the particles are split into
    /// `G = min(8, N)` interleaved groups by id (`id mod G`); each group's MSD gives its own
    /// estimate `D_g`, and the error is the scatter of those, `std(D_g) / sqrt(G)`. That is an
    /// honest error for particles that move independently of each other; it misses the part of
    /// the error that comes from correlated motion of different particles (collective,
    /// hydrodynamic modes), and with 8 groups the error itself is uncertain by about 25%.
    ///
    /// # Errors
    /// As [`self_diffusion`](Self::self_diffusion).
    pub fn self_diffusion_with_error(&self, from_time: f64) -> Result<(f64, f64), Error> {
        let first = self.first_at(from_time)?;
        let d = self.self_diffusion(from_time)?;
        let groups = self.groups;
        let times = &self.times[first..];
        let scale = 1.0 / (2.0 * S::DIM as f64);
        let mut series = vec![0.0; times.len()];
        let estimates: Vec<f64> = (0..groups)
            .map(|g| {
                for (s, value) in series.iter_mut().enumerate() {
                    *value = self.group_msd[(first + s) * groups + g];
                }
                slope(times, &series) * scale
            })
            .collect();
        let mean = estimates.iter().sum::<f64>() / groups as f64;
        let variance =
            estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (groups as f64 - 1.0);
        Ok((d, (variance / groups as f64).sqrt()))
    }

    /// Discards every sample; the next sample is a new time origin.
    pub fn clear(&mut self) {
        self.times.clear();
        self.msd.clear();
        self.group_msd.clear();
        self.last.clear();
        self.displacement.clear();
    }

    /// The index of the first sample at or after `from_time`, with at least two samples from
    /// there on.
    fn first_at(&self, from_time: f64) -> Result<usize, Error> {
        let first = self.times.partition_point(|&t| t < from_time);
        if self.times.len() < first + 2 {
            return Err(Error::Observable(
                "the MSD has fewer than two samples at or after from_time",
            ));
        }
        Ok(first)
    }
}

/// The number of ids `k < n` with `k mod groups == g`.
fn group_size(n: usize, groups: usize, g: usize) -> usize {
    n / groups + usize::from(g < n % groups)
}

/// The least-squares slope of `y(x)` (at least two distinct `x`).
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (&xi, &yi) in x.iter().zip(y) {
        sxy += (xi - mx) * (yi - my);
        sxx += (xi - mx) * (xi - mx);
    }
    sxy / sxx
}
