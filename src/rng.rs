//! Counter-based pair noise.
//!
//! The random force on the pair `(i, j)` at step `t` needs one number `xi_ij` with zero mean and
//! unit variance (eq 13 with `dW = xi sqrt(dt)`). Here it is a pure function of
//! `(seed, t, min(id_i, id_j), max(id_i, id_j))`: the key is hashed into the state of a
//! SplitMix64 generator from which the number is drawn. So `xi_ij = xi_ji` exactly (momentum
//! is conserved to round-off), and the trajectory depends neither on the order in which pairs
//! are visited nor on the number of threads, and a restart continues bit for bit.
//!
//! ```
//! use dpd::rng::NoiseStream;
//! let stream = NoiseStream::new(42);
//! let step = stream.at_step(7, 0.01);
//! // The same pair gives the same number whichever particle comes first.
//! assert_eq!(step.pair(3, 9).gaussian(), step.pair(9, 3).gaussian());
//! // A different step gives a different number.
//! assert_ne!(step.pair(3, 9).gaussian(), stream.at_step(8, 0.01).pair(3, 9).gaussian());
//! ```

use rand::TryRng;
use rand::distr::{Distribution, StandardUniform};
use rand_distr::StandardNormal;
use std::convert::Infallible;

/// The 64-bit finaliser of SplitMix64 (Stafford's Mix13): a bijection with full avalanche, used
/// to turn structured keys (seed, step, ids) into uncorrelated generator states.
#[inline(always)]
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The noise of a whole run, fixed by its seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NoiseStream {
    seed: u64,
}

impl NoiseStream {
    /// A stream for `seed`.
    pub fn new(seed: u64) -> Self {
        Self { seed }
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The noise of step `step` with time step `dt` (DPD time units).
    pub fn at_step(&self, step: u64, dt: f64) -> StepNoise {
        StepNoise {
            key: mix64(self.seed ^ mix64(step.wrapping_add(0x632b_e59b_d9b4_e019))),
            inv_sqrt_dt: 1.0 / dt.sqrt(),
        }
    }
}

/// The noise of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepNoise {
    key: u64,
    inv_sqrt_dt: f64,
}

impl StepNoise {
    /// The noise of the pair with particle ids `a` and `b` (in either order).
    #[inline(always)]
    pub fn pair(&self, a: u32, b: u32) -> PairNoise {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        PairNoise {
            key: self.key ^ ((u64::from(lo) << 32) | u64::from(hi)),
            inv_sqrt_dt: self.inv_sqrt_dt,
        }
    }
}

/// The noise of one pair at one step. Drawing is lazy: nothing is computed until a thermostat
/// asks for a number, so a thermostat without noise costs nothing here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairNoise {
    key: u64,
    inv_sqrt_dt: f64,
}

impl PairNoise {
    #[inline(always)]
    fn generator(&self) -> PairGenerator {
        PairGenerator {
            state: mix64(self.key),
        }
    }

    /// A standard normal `xi` (zero mean, unit variance), drawn by rand_distr's ziggurat.
    #[inline(always)]
    pub fn gaussian(&self) -> f64 {
        StandardNormal.sample(&mut self.generator())
    }

    /// A uniform `xi` on `[-sqrt(3), sqrt(3))`: zero mean, unit variance. Groot and Warren
    /// showed it gives the same dynamics as Gaussian noise at lower cost.
    #[inline(always)]
    pub fn uniform(&self) -> f64 {
        let u: f64 = StandardUniform.sample(&mut self.generator());
        (2.0 * u - 1.0) * 3f64.sqrt()
    }

    /// `1 / sqrt(dt)`: turns `xi` into the discretised white noise `theta = xi / sqrt(dt)` of
    /// eqs 4 and 12, so that `sigma w_R theta dt` is the random impulse of eq 11.
    #[inline(always)]
    pub fn inv_sqrt_dt(&self) -> f64 {
        self.inv_sqrt_dt
    }
}

/// The SplitMix64 generator started at one pair's state: the 64-bit words of rand_xoshiro's
/// `SplitMix64::seed_from_u64(state)`, bit for bit (tested). Its own type because that
/// constructor cannot be inlined across crates, and its call in the pair loop would clobber
/// every vector register holding the pair's terms.
struct PairGenerator {
    state: u64,
}

impl TryRng for PairGenerator {
    type Error = Infallible;

    #[inline(always)]
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        // Weyl sequence step (the golden ratio's 64-bit fraction), then the finaliser.
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        Ok(mix64(self.state))
    }

    /// The high half of the next 64-bit word (the distributions drawn here take 64-bit words).
    #[inline(always)]
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        self.try_next_u64().map(|word| (word >> 32) as u32)
    }

    fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), Infallible> {
        rand::rand_core::utils::fill_bytes_via_next_word(dest, || self.try_next_u64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::SplitMix64;

    /// The oracle is rand_xoshiro's SplitMix64: the same words from the same state, and so the
    /// same normal and uniform numbers (states spread over the 64 bits, and the edges).
    #[test]
    fn the_pair_generator_is_splitmix64() {
        let states = (0..1000u64)
            .map(|k| k.wrapping_mul(0x2545_f491_4f6c_dd1d))
            .chain([0, 1, u64::MAX]);
        for state in states {
            let mut ours = PairGenerator { state };
            let mut theirs = SplitMix64::seed_from_u64(state);
            for _ in 0..4 {
                assert_eq!(ours.next_u64(), theirs.next_u64());
            }
            let (mut ours, mut theirs) =
                (PairGenerator { state }, SplitMix64::seed_from_u64(state));
            let (a, b): (f64, f64) = (
                StandardNormal.sample(&mut ours),
                StandardNormal.sample(&mut theirs),
            );
            assert_eq!(a.to_bits(), b.to_bits());
            let (a, b): (f64, f64) = (
                StandardUniform.sample(&mut ours),
                StandardUniform.sample(&mut theirs),
            );
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }
}
