//! Tests of the viscosity estimators (src/observe/viscosity.rs): the dissipative viscosity of
//! an ideal gas against kinetic theory, the Green-Kubo viscosity of the paper's 2D solvent
//! against kinetic theory and against the Einstein-Helfand integral of the full stress, its
//! independence of the sampling interval (which the plain full-stress integral lacks), the
//! 3D weights, the viscosity of the sheared solvent against the paper and Green-Kubo, and the
//! sheared-run estimator and the combination of seeds on synthetic series.
//!
//! Every run is seeded, so every number is reproducible; each tolerance is derived from the
//! error of the estimator (stated at each check).

use dpd::observe::Measured;
use dpd::observe::{
    DissipativeViscosity, GreenKubo, GreenKuboBlock, PressureTensor, TimeSeries, combine_seeds,
    shear_viscosity,
};
use dpd::params::{
    WATER_COMPRESSIBILITY, kinetic_viscosity, repulsion_from_compressibility, weight_integral,
};
use dpd::prelude::*;
use dpd::simulation::observe_fn;
use rand::SeedableRng;
use rand::distr::Distribution;
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The paper's thermostat: gamma = 4.5 (sigma = 3), kT = 1, rc = 1, `w_D = (1 - r)^(1/2)`.
fn paper_thermostat() -> DpdThermostat<PowerLaw> {
    DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(0.5).unwrap()).unwrap()
}

/// The mean and the standard error `s / sqrt(n)` of independent values.
fn mean_and_error(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (variance / n).sqrt())
}

// ---------------------------------------------------------------------------------------------
// (a) The dissipative viscosity of an ideal gas
// ---------------------------------------------------------------------------------------------

/// An ideal gas (no conservative force) in equilibrium has independent uniform positions, so
/// `g = 1` exactly and the pair sum of `eta_D` has the mean `N (N - 1) / (2 V)` times the
/// integral of `gamma w_D r^2 / (d (d + 2) V)`: the dissipative part of
/// `params::kinetic_viscosity`, `gamma n^2 W2 / (2 d (d + 2))`, times `(N - 1) / N` (the pair
/// count of `N` particles is `N (N - 1) / 2`, not `N^2 / 2`). The oracle takes that part as
/// the whole kinetic-theory viscosity minus its kinetic part `d m kT / (2 gamma W0)`.
///
/// The configurations are drawn independently (`ParticleSet::random_fluid`, the ideal gas's
/// equilibrium ensemble) rather than from a run: a DPD integrator at finite `dt` gives the
/// ideal gas a slight spurious structure (at `dt = 0.01` the run's `eta_D` is 1.5% low, see
/// docs/physics.md), and its slow diffusive density modes would make a run's error bar
/// unreliable. The samples are independent, so the standard error is `s / sqrt(M)` exactly
/// (to its own 1/sqrt(2M) uncertainty) and the tolerance is 4.5 of them (a false alarm about
/// once in 10^5 runs).
fn check_ideal_gas<S: Space>(edge: f64) {
    let (density, gamma, kt) = (3.0, 4.5, 1.0);
    let b = PeriodicBox::<S>::cubic(edge).unwrap();
    let thermostat = paper_thermostat();
    let mut sampler = DissipativeViscosity::new();
    let samples: Vec<f64> = (0..500)
        .map(|seed| {
            let set = ParticleSet::random_fluid(&b, density, kt, seed).unwrap();
            sampler
                .sample_positions(&b, &set.positions, &set.species, &thermostat)
                .unwrap()
        })
        .collect();
    let n = (density * b.volume()).round();
    let d = S::DIM as f64;
    let kinetic_part = d * kt / (2.0 * gamma * weight_integral::<S>(1.0, 0.5).unwrap());
    let dissipative_part =
        kinetic_viscosity::<S>(density, 1.0, kt, gamma, 0.5, 1.0).unwrap() - kinetic_part;
    let exact = dissipative_part * (n - 1.0) / n;
    let (mean, se) = mean_and_error(&samples);
    eprintln!(
        "{}D ideal gas, N = {n}: eta_D = {mean:.5} +- {se:.5}, theory {exact:.5} ({:+.2} sigma)",
        S::DIM,
        (mean - exact) / se
    );
    assert!(
        (mean - exact).abs() < 4.5 * se,
        "{}D: eta_D = {mean} +- {se}, want {exact}",
        S::DIM
    );
}

#[test]
fn dissipative_viscosity_of_an_ideal_gas_is_the_kinetic_theory_one() {
    check_ideal_gas::<D2>(10.0);
    check_ideal_gas::<D3>(5.0);
}

// ---------------------------------------------------------------------------------------------
// (b) Green-Kubo on the paper's 2D solvent, and the 3D weights
// ---------------------------------------------------------------------------------------------

/// The traceless symmetric part's independent shear components of the full pressure tensor
/// (every part, the random stress included), as a plain list: in 2D `(P_xx - P_yy)/2` and
/// `P_xy`, in 3D only the off-diagonal `P_xy`, `P_xz`, `P_yz` (so that the 3D oracle does not
/// use the diagonal weights it checks).
fn shear_components<S: Space>(t: S::Tensor) -> Vec<f64> {
    let e = |i, j| S::tensor_element(t, i, j);
    if S::DIM == 2 {
        vec![0.5 * (e(0, 0) - e(1, 1)), e(0, 1)]
    } else {
        vec![e(0, 1), e(0, 2), e(1, 2)]
    }
}

/// The mean square of the shear components of each recorded tensor, as a time series.
fn mean_squares(series: &[Vec<f64>]) -> TimeSeries {
    series
        .iter()
        .map(|c| c.iter().map(|x| x * x).sum::<f64>() / c.len() as f64)
        .collect()
}

/// The lag-zero correlations of the estimator, `<J°:J°> / ((d - 1)(d + 2))` and the same of
/// `D`, against the mean squares of the plain shear components (`P_xy` and `(P_xx - P_yy)/2`
/// in 2D, the off-diagonal elements in 3D) of the recorded `J` and `D`: by isotropy the
/// expectations are equal, so this checks the normalisation of the traceless contraction
/// without the noise of an integral. Tolerance: 4 combined block-averaged standard errors
/// (the two estimates share samples, so their difference is smaller than that).
fn check_lag_zero<S: Space>(run: &Run<S>) {
    let c = &run.fine.correlations()[0];
    for (name, estimator, recorded) in [
        ("<JJ>(0)", c.non_dissipative, &run.non_dissipative),
        ("<DD>(0)", c.dissipative, &run.dissipative),
    ] {
        let oracle = mean_squares(recorded).block_average().unwrap();
        let gk = oracle.standard_error; // the estimator's error is of the same size
        let tolerance = 4.0 * (oracle.standard_error.powi(2) + gk.powi(2)).sqrt();
        eprintln!(
            "  {}D {name}: estimator {estimator:.6}, components {:.6} +- {:.6}",
            S::DIM,
            oracle.mean,
            oracle.standard_error
        );
        assert!(
            (estimator - oracle.mean).abs() < tolerance,
            "{name}: {estimator} vs {} +- {}",
            oracle.mean,
            oracle.standard_error
        );
    }
}

/// The plain Green-Kubo trapezoid of the full stress, `(V/kT) h [C_0/2 + C_1 + ... + C_L/2]`
/// with `C_l` the mean over components and origins of `P(t) P(t + l h)`, from a series
/// recorded every step and subsampled every `k` steps (`h = k dt`), up to `lags` samples: the
/// value of the whole series and of each block of `block` samples, a pair counting for the
/// block of its later sample (as `GreenKubo` counts). Sampled every step this is the
/// Einstein-Helfand estimate `V / (2 kT T) <(integral_0^T P dt)^2>` of the discrete dynamics
/// (the variance of a sum of a stationary series is `N (C_0 + 2 sum C_l)`), truncated at
/// `lags`: an independent oracle for the split estimator.
fn full_stress_trapezoid(
    series: &[Vec<f64>],
    k: usize,
    lags: usize,
    block: usize,
    scale: f64,
) -> (f64, Vec<f64>) {
    let s: Vec<&Vec<f64>> = series.iter().step_by(k).collect();
    let components = s[0].len() as f64;
    let blocks = s.len() / block;
    let integral = |sums: &[f64], counts: &[f64]| {
        let c: Vec<f64> = sums.iter().zip(counts).map(|(s, n)| s / n).collect();
        scale * (0.5 * c[0] + c[1..lags].iter().sum::<f64>() + 0.5 * c[lags])
    };
    let mut total = (vec![0.0; lags + 1], vec![0.0; lags + 1]);
    let mut per_block = Vec::new();
    for b in 0..=blocks {
        let range = b * block..((b + 1) * block).min(s.len());
        let mut sums = (vec![0.0; lags + 1], vec![0.0; lags + 1]);
        for t in range.clone() {
            for l in 0..=lags.min(t) {
                let product: f64 = s[t - l].iter().zip(s[t]).map(|(x, y)| x * y).sum();
                sums.0[l] += product / components;
                sums.1[l] += 1.0;
            }
        }
        if range.len() == block {
            per_block.push(integral(&sums.0, &sums.1));
        }
        for l in 0..=lags {
            total.0[l] += sums.0[l];
            total.1[l] += sums.1[l];
        }
    }
    (integral(&total.0, &total.1), per_block)
}

/// The mean of `a - b` over paired blocks and its standard error from their spread: the two
/// estimates come from the same trajectory, so most of their noise is common and the error
/// of the difference is much smaller than either error.
fn paired_difference(a: &[f64], b: &[f64]) -> (f64, f64) {
    let d: Vec<f64> = a.iter().zip(b).map(|(a, b)| a - b).collect();
    mean_and_error(&d)
}

/// One equilibrium run observed by a Green-Kubo estimator sampling every step, one sampling
/// every `coarse` steps (with the same blocks in steps), and a recorder of the full stress's
/// shear components every step.
struct Run<S: Space> {
    fine: GreenKubo<S>,
    coarse: GreenKubo<S>,
    /// The shear components of the whole stress, of `J` and of `D`, every step.
    full: Vec<Vec<f64>>,
    non_dissipative: Vec<Vec<f64>>,
    dissipative: Vec<Vec<f64>>,
    scale: f64,
}

fn observe_run<S: Space, F: PairForce>(
    mut sim: Simulation<S, F, DpdThermostat<PowerLaw>, VelocityVerlet>,
    steps: u64,
    lags: usize,
    block: usize,
    coarse: u64,
) -> Run<S> {
    // Equilibrate for a number of steps that is a multiple of `coarse`, so that both
    // estimators' blocks start within `coarse` steps of each other.
    sim.run(2000).unwrap();
    let mut fine = GreenKubo::new(1, lags, block).unwrap();
    let c = coarse as usize;
    let mut coarse = GreenKubo::new(coarse, lags / c, block / c).unwrap();
    let mut full = Vec::with_capacity(steps as usize);
    let mut non_dissipative = Vec::with_capacity(steps as usize);
    let mut dissipative = Vec::with_capacity(steps as usize);
    {
        let recorder = observe_fn(|_, p: Option<&PressureTensor<S>>| {
            let p = p.expect("asked for");
            full.push(shear_components::<S>(p.total()));
            non_dissipative.push(shear_components::<S>(
                p.kinetic + p.conservative + p.springs + p.links,
            ));
            dissipative.push(shear_components::<S>(p.dissipative));
            Ok(())
        })
        .with_pressure();
        sim.run_observed(steps, &mut (&mut fine, &mut coarse, recorder))
            .unwrap();
    }
    let scale = sim.periodic_box().volume() * sim.time_step() / 1.0;
    Run {
        fine,
        coarse,
        full,
        non_dissipative,
        dissipative,
        scale,
    }
}

fn block_values(blocks: &[GreenKuboBlock], f: fn(&GreenKuboBlock) -> f64) -> Vec<f64> {
    blocks.iter().map(f).collect()
}

/// The paper's 2D solvent (n = 3, `a` from the water compressibility, eq 30: 19.07; gamma =
/// 4.5, kT = 1, rc = 1, s = 1/2, dt = 0.01) in a 10 x 10 box (300 particles), 80 000 steps
/// (800 time units) after 2000 of equilibration, integrated to t = 1 (100 lags), 20 blocks of
/// 40 time units. About 13 s in release on one core.
///
/// Checks, each with the tolerance from the error of what it compares:
///
/// 1. Kinetic theory. It has no conservative force (`g = 1`, no conservative stress) and the
///    mean-field velocities of Marsh, so it is approximate: the paper's sheared 20 x 20 runs
///    give 1.8935 against its 1.7483 (8.3% higher). Here the viscosity must lie between 3%
///    and 15% above kinetic theory (measured: 8.0% +- 1.9%), and within 4 standard errors
///    plus 2% (the box size and the paper's own unstated error) of the paper's 1.8935.
/// 2. The Einstein-Helfand oracle: the full-stress trapezoid sampled every step agrees with
///    the split estimator within 4 standard errors of their paired block difference (0.09
///    here, the random stress's noise in the oracle: too coarse to reject the `<JJ>`-only
///    shortcut, which [`green_kubo_against_einstein_helfand_long`] does with 10 times the
///    steps).
/// 3. Sampling-interval independence: sampled every 5 steps the split estimator agrees with
///    the one sampled every step within 4 paired standard errors plus its trapezoid bias
///    `h^2 / 12 |f'(0)|` at `h = 0.05` (about 0.006 for the measured slope, allowed 0.01).
/// 4. The plain full-stress trapezoid sampled every 5 steps is off by more than
///    `3 eta_D` (its lag-zero spike alone adds `(5 - 1) eta_D`): the property the split fixes.
/// 5. Leaving out the dissipative stress's correlations (`eta_D + (V/kT) integral <JJ>`) is
///    biased high by more than 8 paired standard errors.
#[test]
fn slow_green_kubo_of_the_paper_solvent_2d() {
    let a = repulsion_from_compressibility::<D2>(3.0, 1.0, 1.0, WATER_COMPRESSIBILITY).unwrap();
    let b = PeriodicBox::<D2>::cubic(10.0).unwrap();
    let sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1).unwrap())
        .pair_force(SoftRepulsion::new(a, 1.0).unwrap())
        .thermostat(paper_thermostat())
        .time_step(0.01)
        .seed(2)
        .threads(1)
        .build()
        .unwrap();
    let (lags, block) = (100, 4000);
    let run = observe_run(sim, 80_000, lags, block, 5);
    let fine = run.fine.viscosity().unwrap();
    let coarse = run.coarse.viscosity().unwrap();
    let kinetic = kinetic_viscosity::<D2>(3.0, 1.0, 1.0, 4.5, 0.5, 1.0).unwrap();
    let (eh, eh_blocks) = full_stress_trapezoid(&run.full, 1, lags, block, run.scale);
    let (naive5, _) = full_stress_trapezoid(&run.full, 5, lags / 5, block / 5, 5.0 * run.scale);
    let (naive2, _) = full_stress_trapezoid(&run.full, 2, lags / 2, block / 2, 2.0 * run.scale);
    let eta = fine.viscosity;
    eprintln!(
        "2D solvent: eta = {:.4} +- {:.4} (eta_D {:.4} +- {:.4}, correlated {:.4}, <JJ> part {:.4}); \
         every 5 steps {:.4} +- {:.4}",
        eta.value,
        eta.standard_error,
        fine.dissipative.value,
        fine.dissipative.standard_error,
        fine.correlated.value,
        fine.non_dissipative.value,
        coarse.viscosity.value,
        coarse.viscosity.standard_error,
    );
    eprintln!(
        "  kinetic theory {kinetic:.4} (ratio {:.4}), paper 1.8935; full stress every 1, 2, 5 \
         steps: {eh:.4}, {naive2:.4}, {naive5:.4}",
        eta.value / kinetic
    );
    for p in run.fine.running_integral().unwrap().iter().step_by(20) {
        eprintln!(
            "  running integral t = {:.2}: {:.4} +- {:.4}",
            p.time, p.viscosity.value, p.viscosity.standard_error
        );
    }

    check_lag_zero(&run);

    // 1. Kinetic theory and the paper.
    let ratio = eta.value / kinetic;
    assert!(
        (1.03..1.15).contains(&ratio),
        "eta / kinetic theory = {ratio}"
    );
    let paper = 1.8935;
    assert!(
        (eta.value - paper).abs() < 4.0 * eta.standard_error + 0.02 * paper,
        "eta = {eta:?}, paper {paper}"
    );

    // 2. Einstein-Helfand (the full stress, every step).
    let fine_blocks = block_values(run.fine.blocks(), GreenKuboBlock::viscosity);
    let (d_eh, se_eh) = paired_difference(&fine_blocks, &eh_blocks);
    eprintln!("  split - Einstein-Helfand: {d_eh:+.4} +- {se_eh:.4} (paired blocks)");
    assert!(
        (eta.value - eh).abs() < 4.0 * se_eh,
        "split {} vs Einstein-Helfand {eh} (paired error {se_eh})",
        eta.value
    );

    // 3. Every 5 steps against every step.
    let coarse_blocks = block_values(run.coarse.blocks(), GreenKuboBlock::viscosity);
    let (d5, se5) = paired_difference(&coarse_blocks, &fine_blocks);
    eprintln!("  every 5 steps - every step: {d5:+.4} +- {se5:.4} (paired blocks)");
    assert!(
        (coarse.viscosity.value - eta.value).abs() < 4.0 * se5 + 0.01,
        "every 5 steps {} vs every step {} (paired error {se5})",
        coarse.viscosity.value,
        eta.value
    );

    // 4. The plain full-stress integral depends on the interval.
    assert!(
        naive5 - eh > 3.0 * fine.dissipative.value,
        "full stress every 5 steps {naive5} vs every step {eh}"
    );

    // 5. The <JJ>-only shortcut is biased.
    let shortcut = block_values(run.fine.blocks(), |b| b.dissipative + b.non_dissipative);
    let (d_short, se_short) = paired_difference(&shortcut, &fine_blocks);
    eprintln!("  <JJ>-only shortcut - split: {d_short:+.4} +- {se_short:.4} (paired blocks)");
    assert!(
        d_short > 8.0 * se_short,
        "shortcut - split = {d_short} +- {se_short}"
    );
}

/// The check 2 of [`slow_green_kubo_of_the_paper_solvent_2d`] with ten times the steps (8000
/// time units), to tell the split estimator from the `<JJ>`-only shortcut by the
/// Einstein-Helfand oracle alone: the full stress's random part makes that oracle noisy
/// (about 0.09 per 800 time units), more than the shortcut's bias (0.18). Ignored: about 2
/// minutes in release.
#[test]
#[ignore = "about 2 minutes in release: run with --ignored to compare with Einstein-Helfand precisely"]
fn green_kubo_against_einstein_helfand_long() {
    let a = repulsion_from_compressibility::<D2>(3.0, 1.0, 1.0, WATER_COMPRESSIBILITY).unwrap();
    let b = PeriodicBox::<D2>::cubic(10.0).unwrap();
    let sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 3).unwrap())
        .pair_force(SoftRepulsion::new(a, 1.0).unwrap())
        .thermostat(paper_thermostat())
        .time_step(0.01)
        .seed(4)
        .threads(1)
        .build()
        .unwrap();
    let (lags, block) = (100, 20_000);
    let run = observe_run(sim, 800_000, lags, block, 5);
    let gk = run.fine.viscosity().unwrap();
    let (eh, eh_blocks) = full_stress_trapezoid(&run.full, 1, lags, block, run.scale);
    let split = block_values(run.fine.blocks(), GreenKuboBlock::viscosity);
    let shortcut = block_values(run.fine.blocks(), |b| b.dissipative + b.non_dissipative);
    let (d, se) = paired_difference(&split, &eh_blocks);
    let (d_short, se_short) = paired_difference(&shortcut, &eh_blocks);
    eprintln!(
        "long 2D: split {:.4} +- {:.4}, shortcut {:.4}, Einstein-Helfand {eh:.4} +- {:.4}; \
         split - EH {d:+.4} +- {se:.4}, shortcut - EH {d_short:+.4} +- {se_short:.4}",
        gk.viscosity.value,
        gk.viscosity.standard_error,
        gk.dissipative.value + gk.non_dissipative.value,
        mean_and_error(&eh_blocks).1,
    );
    assert!(d.abs() < 4.0 * se, "split - EH = {d} +- {se}");
    assert!(
        d_short > 4.0 * se_short,
        "shortcut - EH = {d_short} +- {se_short}"
    );
}

/// A 3D fluid (n = 3, a = 25, the paper's thermostat, dt = 0.01) in a 5^3 box (375
/// particles), 12 000 steps. The estimator contracts the whole traceless stress and divides
/// by 10 (Daivis and Evans' weights, 1 for each of the six off-diagonal elements and 4/3 for
/// each diagonal one); its lag-zero correlations must equal the mean squares of the three
/// off-diagonal elements alone (a precise check of that normalisation, see
/// `check_lag_zero`), and its viscosity the Einstein-Helfand full-stress trapezoid of the
/// off-diagonal elements within 4 standard errors of their paired block difference (a loose
/// check at this length: the error is 11%, dominated by the random stress in the oracle).
/// About 5 s in release.
#[test]
fn slow_green_kubo_weights_in_3d() {
    let b = PeriodicBox::<D3>::cubic(5.0).unwrap();
    let sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 5).unwrap())
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .thermostat(paper_thermostat())
        .time_step(0.01)
        .seed(6)
        .threads(1)
        .build()
        .unwrap();
    let (lags, block) = (100, 1200);
    let run = observe_run(sim, 12_000, lags, block, 5);
    check_lag_zero(&run);
    let gk = run.fine.viscosity().unwrap();
    let (eh, eh_blocks) = full_stress_trapezoid(&run.full, 1, lags, block, run.scale);
    let fine_blocks = block_values(run.fine.blocks(), GreenKuboBlock::viscosity);
    let (d, se) = paired_difference(&fine_blocks, &eh_blocks);
    eprintln!(
        "3D: eta = {:.4} +- {:.4} (eta_D {:.4}), off-diagonal Einstein-Helfand {eh:.4}, \
         paired difference {d:+.4} +- {se:.4}; kinetic theory (a = 0) {:.4}",
        gk.viscosity.value,
        gk.viscosity.standard_error,
        gk.dissipative.value,
        kinetic_viscosity::<D3>(3.0, 1.0, 1.0, 4.5, 0.5, 1.0).unwrap()
    );
    assert!(
        (gk.viscosity.value - eh).abs() < 4.0 * se,
        "split {} vs off-diagonal Einstein-Helfand {eh} (paired error {se})",
        gk.viscosity.value
    );
}

// ---------------------------------------------------------------------------------------------
// (c) The sheared-run estimator and the combination of seeds, on synthetic series
// ---------------------------------------------------------------------------------------------

/// An AR(1) series `x' = mean + rho (x - mean) + noise` of stationary standard deviation
/// `sd`: the standard error of its mean over `n >> 1 / (1 - rho)` samples is
/// `sd sqrt((1 + rho) / ((1 - rho) n))`.
fn ar1(rng: &mut Xoshiro256PlusPlus, mean: f64, sd: f64, rho: f64, n: usize) -> TimeSeries {
    let first: f64 = StandardNormal.sample(rng);
    let mut x = mean + sd * first;
    (0..n)
        .map(|_| {
            let value = x;
            let noise: f64 = StandardNormal.sample(rng);
            x = mean + rho * (x - mean) + sd * (1.0 - rho * rho).sqrt() * noise;
            value
        })
        .collect()
}

/// Synthetic "sheared runs": `P_xy` an AR(1) series of mean `-gamma_dot eta` (eta = 1.9,
/// gamma_dot = 0.1) with correlation time ~ 20 samples, 2^15 samples each, 200 seeds. The
/// standard errors must match the exact one (mean ratio within 10%; Jonsson's block choice
/// gives 0.98-1.00 with a 1-5% scatter at this length, see `BlockAverage`), and the errors
/// of the estimates in units of their own standard errors must have unit variance (the mean
/// of `z^2` over 200 seeds has a standard deviation of `sqrt(2/200) = 0.1`: within 0.35).
#[test]
fn shear_viscosity_recovers_the_mean_and_error_of_synthetic_series() {
    let (eta, rate, sd, rho, n) = (1.9, 0.1, 0.05, 0.9, 1 << 15);
    let exact_se = sd * ((1.0 + rho) / ((1.0 - rho) * n as f64)).sqrt() / rate;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
    let (mut ratio, mut z2) = (0.0, 0.0);
    let seeds = 200;
    for _ in 0..seeds {
        let series = ar1(&mut rng, -rate * eta, sd, rho, n);
        let m = shear_viscosity(&series, rate).unwrap();
        ratio += m.standard_error / exact_se / seeds as f64;
        z2 += ((m.value - eta) / m.standard_error).powi(2) / seeds as f64;
    }
    eprintln!("synthetic shear: mean error ratio {ratio:.3}, mean z^2 {z2:.3}");
    assert!((ratio - 1.0).abs() < 0.1, "error ratio {ratio}");
    assert!((z2 - 1.0).abs() < 0.35, "mean z^2 {z2}");
    // A negative shear rate flips the stress, not the viscosity.
    let series = ar1(&mut rng, rate * eta, sd, rho, n);
    let m = shear_viscosity(&series, -rate).unwrap();
    assert!((m.value - eta).abs() < 5.0 * m.standard_error);
}

/// Eight synthetic seeds per experiment, 2000 experiments: estimates `eta + s_i z_i` with
/// exact standard errors `s_i` spread over 0.01-0.04 (runs of different lengths), so that
/// weighting matters. Checks, with tolerances from the binomial or chi-square spread over the
/// experiments:
///
/// - the weighted mean's error in units of its propagated error has unit variance (mean of
///   `z^2` over 2000 experiments: sd `sqrt(2 / 2000) = 0.032`, within 0.13), and its scatter
///   is below the plain mean's (it is the minimum-variance combination; expected ratio of
///   variances 0.47 for these errors, asserted below 0.7);
/// - chi^2 averages its 7 degrees of freedom (sd of the mean `sqrt(14 / 2000) = 0.084`:
///   within 0.35);
/// - the combined value lies within one combined standard error of the truth with the
///   probability `P(|z| < max(1, sqrt(chi^2_7 / 7)))` = 0.718 (a Monte Carlo of independent
///   `z` and `chi^2_7`; above 68.3% because the Birge scaling only widens), binomial sd 1.0%:
///   within 4%;
/// - with every error understated three times, the propagated error is three times too
///   small but the Birge ratio (about 3) restores it: the interval is then Student's with 7
///   degrees of freedom, `P(|t_7| < 1)` = 0.649, within 4%.
#[test]
fn combining_seeds_gives_honest_errors() {
    let (eta, k, experiments) = (1.9, 8, 2000);
    let errors: Vec<f64> = (0..k)
        .map(|i| 0.01 + 0.03 * i as f64 / (k - 1) as f64)
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(33);
    let (mut covered, mut covered_understated) = (0, 0);
    let (mut chi2, mut z2, mut weighted_sq, mut mean_sq) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..experiments {
        let runs: Vec<Measured> = errors
            .iter()
            .map(|&s| {
                let z: f64 = StandardNormal.sample(&mut rng);
                Measured::new(eta + s * z, s).unwrap()
            })
            .collect();
        let c = combine_seeds(&runs).unwrap();
        let n = experiments as f64;
        covered += usize::from((c.combined.value - eta).abs() < c.combined.standard_error);
        chi2 += c.chi_square / n;
        z2 += ((c.weighted.value - eta) / c.weighted.standard_error).powi(2) / n;
        weighted_sq += (c.weighted.value - eta).powi(2) / n;
        mean_sq += (c.mean.value - eta).powi(2) / n;
        let understated: Vec<Measured> = runs
            .iter()
            .map(|m| Measured::new(m.value, m.standard_error / 3.0).unwrap())
            .collect();
        let u = combine_seeds(&understated).unwrap();
        covered_understated +=
            usize::from((u.combined.value - eta).abs() < u.combined.standard_error);
    }
    let fraction = covered as f64 / experiments as f64;
    let fraction_understated = covered_understated as f64 / experiments as f64;
    eprintln!(
        "seeds: weighted z^2 {z2:.3}, variance ratio weighted / plain {:.3}, mean chi^2 \
         {chi2:.2} (dof 7), coverage {fraction:.3}, with understated errors \
         {fraction_understated:.3}",
        weighted_sq / mean_sq
    );
    assert!((z2 - 1.0).abs() < 0.13, "weighted z^2 {z2}");
    assert!(weighted_sq < 0.7 * mean_sq, "{weighted_sq} vs {mean_sq}");
    assert!((chi2 - 7.0).abs() < 0.35, "mean chi^2 {chi2}");
    assert!((fraction - 0.718).abs() < 0.04, "coverage {fraction}");
    assert!(
        (fraction_understated - 0.649).abs() < 0.04,
        "coverage {fraction_understated}"
    );
}

/// The shear viscosity of the paper's 2D solvent measured in simple shear (Lees-Edwards), the
/// method of the paper's figures, against two independent oracles: the paper's published
/// solvent viscosity (1.8935, figure 15's caption, sheared 20 x 20 runs) and the Green-Kubo
/// viscosity of the same unsheared system (same particles, noise seed and time step).
///
/// The 10 x 10 box of [`slow_green_kubo_of_the_paper_solvent_2d`], sheared at `gamma_dot = 0.2`
/// (well inside the Newtonian range of a DPD solvent: the velocity difference across a
/// cutoff is 0.2 against thermal speeds of 1), 100 000 steps sampled every 5 after 2000; the
/// Green-Kubo run 40 000 steps, 10 blocks. About 12 s in release on one core. Measured:
/// sheared 1.885 +- 0.065, Green-Kubo 1.888 +- 0.052.
///
/// Tolerances: against the paper, 4 standard errors of the sheared estimate plus 2% for the
/// box size (the Green-Kubo test's allowance); against Green-Kubo, 3 combined standard errors
/// `sqrt(s_1^2 + s_2^2)` of the two independent runs.
///
/// The same run without the random force's virial: its mean is zero (the noise of a step is
/// drawn independently of the positions it acts at), within 4 of its block standard errors,
/// and the viscosity without it (the estimator of figure 20) meets the paper within the same
/// allowance as the whole one, with a smaller error (the random virial is most of the noise of
/// `P_xy`; measured: 1.861 +- 0.016 against 1.885 +- 0.065, the random part 0.024 +- 0.064).
#[test]
fn slow_sheared_solvent_viscosity_against_the_paper_and_green_kubo() {
    let a = repulsion_from_compressibility::<D2>(3.0, 1.0, 1.0, WATER_COMPRESSIBILITY).unwrap();
    let b = PeriodicBox::<D2>::cubic(10.0).unwrap();
    let solvent = |rate: Option<f64>| {
        let builder = Simulation::builder(b)
            .particles(ParticleSet::random_fluid(&b, 3.0, 1.0, 1).unwrap())
            .pair_force(SoftRepulsion::new(a, 1.0).unwrap())
            .thermostat(paper_thermostat())
            .time_step(0.01)
            .seed(2)
            .threads(1);
        match rate {
            Some(rate) => builder.shear_rate(rate),
            None => builder,
        }
        .build()
        .unwrap()
    };
    let rate = 0.2;
    let mut sheared = solvent(Some(rate));
    sheared.run(2000).unwrap();
    let (mut pxy, mut random, mut without_random) =
        (TimeSeries::new(), TimeSeries::new(), TimeSeries::new());
    {
        let mut sampler = dpd::simulation::every(
            5,
            observe_fn(|_, p: Option<&PressureTensor<D2>>| {
                let p = p.expect("asked for");
                let noise = D2::tensor_element(p.random, 0, 1);
                pxy.push(p.element(0, 1));
                random.push(noise);
                without_random.push(p.element(0, 1) - noise);
                Ok(())
            })
            .with_pressure(),
        )
        .unwrap();
        sheared.run_observed(100_000, &mut sampler).unwrap();
    }
    let nemd = shear_viscosity(&pxy, rate).unwrap();
    let random = shear_viscosity(&random, rate).unwrap();
    let quiet = shear_viscosity(&without_random, rate).unwrap();
    eprintln!(
        "random part {:.4} +- {:.4}; without it {:.4} +- {:.4}",
        random.value, random.standard_error, quiet.value, quiet.standard_error
    );
    assert!(
        random.value.abs() < 4.0 * random.standard_error,
        "the random virial's mean {random:?} is not zero"
    );
    assert!(
        (quiet.value - 1.8935).abs() < 4.0 * quiet.standard_error + 0.02 * 1.8935,
        "without the random virial {quiet:?} against the paper's 1.8935"
    );
    assert!(
        quiet.standard_error < nemd.standard_error,
        "{quiet:?} against {nemd:?}"
    );

    let mut equilibrium = solvent(None);
    equilibrium.run(2000).unwrap();
    let mut gk = GreenKubo::new(1, 100, 4000).unwrap();
    equilibrium.run_observed(40_000, &mut gk).unwrap();
    let gk = gk.viscosity().unwrap().viscosity;
    eprintln!(
        "sheared: {:.4} +- {:.4}; Green-Kubo {:.4} +- {:.4}; paper 1.8935",
        nemd.value, nemd.standard_error, gk.value, gk.standard_error
    );
    let paper = 1.8935;
    assert!(
        (nemd.value - paper).abs() < 4.0 * nemd.standard_error + 0.02 * paper,
        "sheared {nemd:?} against the paper's {paper}"
    );
    let combined = nemd.standard_error.hypot(gk.standard_error);
    assert!(
        (nemd.value - gk.value).abs() < 3.0 * combined,
        "sheared {nemd:?} against Green-Kubo {gk:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// (f) The pipeline of figure 19, short: a resolved disc against a long run

/// The viscosity without the random virial of the paper's 2D solvent at the shear rate 0.1
/// (20 x 20, 150 000 steps) with its block-averaged standard error, from figure 19's full run
/// (`cargo run --release --example fig19_intrinsic_viscosity -- --full --dim 2`,
/// docs/validation.md); the disc of radius 2 in the 10 x 10 box of [`disc_box_viscosity`]
/// has `eta_r` = 1.2076 +- 0.0054 there.
const FIG19_SOLVENT_VISCOSITY: (f64, f64) = (14.3653, 0.0203);

/// The box viscosity without the random virial (`observe::ShearStress`, sampled every 5
/// steps) of one filled disc of radius 2 in the 10 x 10 box of figure 19's Huggins series, in
/// the paper's 2D solvent sheared at `rate`, after 2000 steps of start-up.
fn disc_box_viscosity(rate: f64, steps: u64, seed: u64) -> Measured {
    use dpd::body::{BodyShape, Suspension};
    let a = repulsion_from_compressibility::<D2>(9.0, 1.0, 1.0, WATER_COMPRESSIBILITY).unwrap();
    let b = PeriodicBox::<D2>::cubic(10.0).unwrap();
    let disc = BodyShape::<D2>::filled_disc(2.0, 9.0).unwrap();
    let s = Suspension::builder(b, disc, 9.0)
        .colloids(1)
        .cutoff(1.0)
        .seed(seed)
        .build()
        .unwrap();
    let mut sim = Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .pair_force(SoftRepulsion::new(a, 1.0).unwrap())
        .thermostat(
            DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, PowerLaw::new(0.5).unwrap())
                .unwrap(),
        )
        .time_step(0.01)
        .seed(seed)
        .threads(1)
        .shear_rate(rate)
        .build()
        .unwrap();
    sim.run(2000).unwrap();
    let mut stress = dpd::simulation::every(5, dpd::observe::ShearStress::new()).unwrap();
    sim.run_observed(steps, &mut stress).unwrap();
    stress.inner().viscosity_without_random(rate).unwrap()
}

/// The shear rate of the fast regression: three times figure 19's, since the stress's signal
/// grows as the rate and its noise does not, so the same precision takes a ninth of the steps
/// (particle Reynolds number `rho gamma_dot R^2 / eta` = 0.88: this is a regression of the
/// pipeline, not a dilute-limit measurement).
const FAST_RATE: f64 = 0.35;
/// [`disc_box_viscosity`] at [`FAST_RATE`] for 400 000 steps with the seed 1, with its block
/// error: `cargo test --release --test it -- --ignored reference_of_the_fast_disc_regression
/// --nocapture` (about 4 CPU-minutes). Over figure 19's solvent it is `eta_r` = 1.229, where
/// figure 19's rate gives 1.208 +- 0.005: inertia at this Reynolds number adds 10% to the
/// excess.
const FAST_DISC_VISCOSITY: (f64, f64) = (17.6495, 0.0205);

/// The same disc as [`FAST_DISC_VISCOSITY`] for 6000 steps (about 5 seconds; another seed,
/// so independent of the reference): its box viscosity must be the reference within 4
/// standard errors of the difference, its own block error combined with the reference's.
/// The short run's error is about an eleventh of the disc's excess over the solvent
/// (`eta_r - 1` = 0.2 at phi_eff = 0.12), so 4 of them are a third of it: a colloid that does
/// not thicken the solvent, or whose excess halves or doubles, fails.
#[test]
fn a_resolved_disc_thickens_the_solvent_as_its_long_run_measured() {
    let eta = disc_box_viscosity(FAST_RATE, 6000, 7);
    let (reference, reference_err) = FAST_DISC_VISCOSITY;
    let band = eta.standard_error.hypot(reference_err);
    eprintln!(
        "disc R = 2 at rate {FAST_RATE}: eta {:.3} +- {:.3}; long run {reference:.3} +- {reference_err:.3}",
        eta.value, eta.standard_error
    );
    assert!(
        (eta.value - reference).abs() < 4.0 * band,
        "{eta:?} against the long run's {reference} +- {reference_err}"
    );
    // And the disc does thicken it, far beyond the band.
    let (eta0, _) = FIG19_SOLVENT_VISCOSITY;
    assert!(
        eta.value - eta0 > 8.0 * band,
        "{eta:?} against the solvent's {eta0}"
    );
}

/// The reference of the fast regression: the run its constant states makes it (rounded as
/// written there).
#[test]
#[ignore = "the reference run of a_resolved_disc_thickens_the_solvent_as_its_long_run_measured: about 4 CPU-minutes"]
fn reference_of_the_fast_disc_regression() {
    let eta = disc_box_viscosity(FAST_RATE, 400_000, 1);
    println!(
        "FAST_DISC_VISCOSITY = ({:.4}, {:.4}), eta_r = {:.4}",
        eta.value,
        eta.standard_error,
        eta.value / FIG19_SOLVENT_VISCOSITY.0
    );
    let (value, error) = FAST_DISC_VISCOSITY;
    assert!((eta.value - value).abs() <= 5e-5 && (eta.standard_error - error).abs() <= 5e-5);
}
