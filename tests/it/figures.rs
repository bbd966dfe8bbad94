//! The trends of the paper's figures 2-7, 9, 12 and 13, asserted on the analytic formulas, on
//! small seeded runs of its 2D solvent (sigma = 3, s = 1/2, a from water's compressibility, eq 30)
//! and of its colloids, and on the conservative force field of its colloidal discs; and the
//! driver of the relative-viscosity figures 10, 11, 14, 15, 17 and 18 on a tiny figure.
//!
//! The simulated tests measure `g` at small separation, the pooled RDF of the pairs closer than
//! `0.1 rc`, once per sample, and take its mean and the standard error of 16 block means; each
//! asserts a difference (or its absence) with a margin of several combined standard errors,
//! derived in the test's comment from runs with three seeds.

use dpd::body::BodyShape;
use dpd::observe::{RadialDistribution, TimeSeries, radial_force_profile};
use dpd::params::{self, WATER_COMPRESSIBILITY};
use dpd::prelude::*;

// The driver of the relative-viscosity figures (examples/figures/src/viscosity_figure.rs), as the
// examples use it.
use dpd_figures::viscosity;
use dpd_figures::viscosity_figure;

use viscosity_figure::{Axis, Curve, FigureArgs, Theory, ViscosityFigure, paper_point};

/// Box edge of the trend runs (6 x 6: at least 2 rc for the rc = 1.5 run).
const EDGE: f64 = 6.0;
const SIGMA: f64 = 3.0;
const S: f64 = 0.5;
/// Blocks per run for the error of the mean.
const BLOCKS: usize = 16;

/// `g(q < 0.1 rc)` of the 2D solvent at `(n, rc, kT)`: (mean, standard error).
///
/// The time step is that of the figure examples: `min(0.01, 0.34 / zeta)`, with `zeta` the
/// kinetic-theory friction rate, so that every state point has the reference solvent's
/// `zeta dt` (its temperature within 0.3% of kT).
///
/// It runs `samples * interval` steps after a fifth of that for equilibration; the sampled
/// stretch must be long against the correlation time of `g`, which grows as the diffusion
/// slows (at low kT and at large rc).
fn small_q_rdf(
    density: f64,
    rc: f64,
    kt: f64,
    samples: u64,
    interval: u64,
    seed: u64,
) -> (f64, f64) {
    let gamma = params::gamma_from_sigma(SIGMA, kt).unwrap();
    let zeta = kt / params::kinetic_diffusivity::<D2>(density, rc, kt, gamma, S).unwrap();
    let dt = 0.01_f64.min(0.34 / zeta);
    let a = params::repulsion_from_compressibility::<D2>(density, rc, kt, WATER_COMPRESSIBILITY)
        .unwrap();
    let b = PeriodicBox::<D2>::cubic(EDGE).unwrap();
    let mut sim = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(&b, density, kt, seed).unwrap())
        .pair_force(SoftRepulsion::new(a, rc).unwrap())
        .thermostat(
            DpdThermostat::from_sigma_and_temperature(SIGMA, kt, rc, PowerLaw::new(S).unwrap())
                .unwrap(),
        )
        .time_step(dt)
        .seed(seed)
        .build()
        .unwrap();
    sim.run(samples * interval / 5).unwrap();
    let mut rdf = RadialDistribution::new(&b, 0.1 * rc, 0.1 * rc).unwrap();
    let mut series = TimeSeries::new();
    for _ in 0..samples {
        sim.run(interval).unwrap();
        rdf.sample(&sim).unwrap();
        series.push(rdf.g().unwrap()[0]);
        rdf.clear();
    }
    // The error from BLOCKS contiguous block means (BLOCKS - 1 degrees of freedom): each block
    // spans 600 steps or more, longer than the correlation time of g at small q, which the
    // blocking analysis of longer runs puts at 100-300 steps for these state points.
    let block = series.len() / BLOCKS;
    let means: TimeSeries = series
        .samples()
        .chunks_exact(block)
        .map(|b| b.iter().sum::<f64>() / block as f64)
        .collect();
    let mean = means.mean().unwrap();
    let error = (means.variance().unwrap() / BLOCKS as f64).sqrt();
    eprintln!("n={density} rc={rc} kT={kt} seed={seed}: g(q<0.1 rc) = {mean:.4} +- {error:.4}");
    (mean, error)
}

/// The number of combined standard errors `(b - a) / sqrt(se_a^2 + se_b^2)`.
fn separation(a: (f64, f64), b: (f64, f64)) -> f64 {
    (b.0 - a.0) / (a.1 * a.1 + b.1 * b.1).sqrt()
}

/// Figure 5: the exclusion zone shrinks as n grows at fixed rc, so g(q < 0.1) grows with n.
#[test]
fn small_q_rdf_grows_with_density() {
    // Measured with seeds 1, 2, 3: g = 0.030-0.038 at n = 3, 0.254-0.268 at n = 6 and
    // 0.444-0.452 at n = 9, each +- 0.004-0.009 (the seed-to-seed spread, 0.004-0.007, agrees),
    // so successive differences are 20-35 combined standard errors. Asserting 8 leaves room
    // for another seed or noise stream and still fails if the trend were a third as strong.
    let g: Vec<_> = [3.0, 6.0, 9.0]
        .map(|n| small_q_rdf(n, 1.0, 1.0, 480, 5, 1))
        .into();
    for pair in g.windows(2) {
        let z = separation(pair[0], pair[1]);
        assert!(
            z > 8.0,
            "g at small q must grow with n: {pair:?}, {z:.1} SE"
        );
    }
}

/// Figure 6: the exclusion zone shrinks in units of rc as rc grows at fixed n.
#[test]
fn small_q_rdf_grows_with_cutoff() {
    // Measured with seeds 1, 2, 3: g(q < 0.1 rc) = 0.030-0.038 at rc = 1 and 0.320-0.332 at
    // rc = 1.5 (+- 0.007-0.010), about 25 combined standard errors apart; asserting 8 is safe.
    // (g(q / rc) depends on n and rc only through n rc^2 at water's compressibility, so rc = 1.5
    // at n = 3 is n = 6.75 at rc = 1, between the n = 6 and n = 9 values above.)
    let narrow = small_q_rdf(3.0, 1.0, 1.0, 480, 5, 1);
    let wide = small_q_rdf(3.0, 1.5, 1.0, 480, 20, 1);
    let z = separation(narrow, wide);
    assert!(
        z > 8.0,
        "g at small q/rc must grow with rc: {narrow:?} {wide:?}, {z:.1} SE"
    );
}

/// Figure 7: at water's compressibility, a is proportional to kT, so the Boltzmann factor
/// exp(-U/kT) and with it the equilibrium RDF do not depend on kT at all; only the time-step
/// error could. So kT = 1 and kT = 0.5 must agree within the noise, and the difference must
/// be small against the effect of n.
#[test]
fn small_q_rdf_hardly_depends_on_temperature() {
    // Measured with seeds 1, 2, 3: kT = 1 gives 0.444-0.452, kT = 0.5 gives 0.440-0.453, each
    // +- 0.006-0.009; the differences are -1.0, +0.3 and +0.6 combined standard errors. With 15
    // degrees of freedom per error, |t| > 5 has a probability near 1e-4 without an effect. The
    // density effect n = 6 -> 9 is about 0.19, and a kT effect above a quarter of the smaller
    // 0.15 would contradict the paper's "little effect".
    let warm = small_q_rdf(9.0, 1.0, 1.0, 480, 5, 2);
    let cold = small_q_rdf(9.0, 1.0, 0.5, 480, 30, 2);
    let z = separation(warm, cold).abs();
    assert!(
        z < 5.0,
        "kT must not change g at small q: {warm:?} {cold:?}, {z:.1} SE"
    );
    assert!((warm.0 - cold.0).abs() < 0.25 * 0.15, "{warm:?} {cold:?}");
}

/// Figures 2 and 3: a_eff (eq 38) and a_ij (eq 30) both fall as n or rc grows, and a_eff falls
/// as 1/(n rc^2) once the dissipative viscosity dominates (the paper's section 4.2).
#[test]
fn particle_size_falls_with_density_and_cutoff() {
    let size = |n: f64, rc: f64, kt: f64| params::solvent_particle_size(n, rc, kt, SIGMA, S, 1.0);
    let repulsion = |n: f64, rc: f64, kt: f64| {
        params::repulsion_from_compressibility::<D2>(n, rc, kt, WATER_COMPRESSIBILITY)
    };
    // a_eff = A n / (B + C n^2) peaks at n = sqrt(B / C) = 1.12 for the paper's parameters
    // (m = kT = rc = 1, sigma = 3) and falls beyond; figure 2's n >= 2 is past the peak.
    let peak = (315.0 * 51975.0 / (64.0 * 256.0 * std::f64::consts::PI.powi(2) * 81.0)).sqrt();
    assert!((peak - 1.1180).abs() < 1e-4, "{peak}");
    assert!(size(peak - 0.01, 1.0, 1.0).unwrap() < size(peak, 1.0, 1.0).unwrap());
    for i in 0..90 {
        let (n, next_n) = (1.2 + 0.1 * i as f64, 1.3 + 0.1 * i as f64);
        assert!(size(next_n, 1.0, 1.0).unwrap() < size(n, 1.0, 1.0).unwrap());
        assert!(repulsion(next_n, 1.0, 1.0).unwrap() < repulsion(n, 1.0, 1.0).unwrap());
        let (rc, next_rc) = (1.0 + i as f64 / 30.0, 1.0 + (i + 1) as f64 / 30.0);
        assert!(size(4.0, next_rc, 1.0).unwrap() < size(4.0, rc, 1.0).unwrap());
        assert!(repulsion(4.0, next_rc, 1.0).unwrap() < repulsion(4.0, rc, 1.0).unwrap());
    }
    // Large n rc^4: a_eff n rc^2 -> 56320 pi / (64 * 256 pi^2) = 3.4375 / pi.
    let limit = 3.4375 / std::f64::consts::PI;
    let scaled = size(9.0, 4.0, 1.0).unwrap() * 9.0 * 16.0;
    assert!(
        (scaled / limit - 1.0).abs() < 1e-3,
        "{scaled} against {limit}"
    );
}

/// Figure 4: with kT, a_ij grows (proportionally) while a_eff falls, weakly.
#[test]
fn particle_size_against_temperature() {
    let size = |kt: f64| params::solvent_particle_size(4.0, 1.0, kt, SIGMA, S, 1.0).unwrap();
    let repulsion = |kt: f64| {
        params::repulsion_from_compressibility::<D2>(4.0, 1.0, kt, WATER_COMPRESSIBILITY).unwrap()
    };
    for i in 0..70 {
        let (kt, next) = (0.25 + 0.025 * i as f64, 0.275 + 0.025 * i as f64);
        assert!(size(next) < size(kt));
        assert!((repulsion(next) / repulsion(kt) - next / kt).abs() < 1e-12);
    }
    // docs/physics.md: 0.2732 at kT = 0.25 and 0.2537 at kT = 1, a 7% change for a factor 4.
    assert!((size(0.25) - 0.2732).abs() < 1e-4 && (size(1.0) - 0.2537).abs() < 1e-4);
}

/// Eqs 30 and 31 against the paper's printed constants 57.23 and 71.54: exact to their
/// rounding with Groot and Warren's unrounded kappa^-1 = 15.9835, and within 0.03% with the
/// paper's stated 15.98 (the crate's default).
#[test]
fn repulsion_matches_the_papers_constants() {
    for (n, rc, kt) in [(3.0, 1.0, 1.0), (9.0, 1.0, 0.25), (3.0, 4.0, 1.0)] {
        let scale = n * rc * rc * rc / kt;
        let exact = params::repulsion_from_compressibility::<D2>(n, rc, kt, 15.9835).unwrap();
        assert!((exact * scale - 57.23).abs() <= 0.005, "{}", exact * scale);
        let water =
            params::repulsion_from_compressibility::<D2>(n, rc, kt, WATER_COMPRESSIBILITY).unwrap();
        assert!(
            (water * scale / 57.23 - 1.0).abs() < 3e-4,
            "{}",
            water * scale
        );
        let exact_3d = params::repulsion_from_compressibility::<D3>(n, rc, kt, 15.9835).unwrap();
        assert!((exact_3d * scale * rc - 71.54).abs() <= 0.005);
    }
}

/// Figure 12: the conservative force field of the n = 9 discs (a = 57.23 / 9, rc = 1) grows
/// with the number of constituents, along a rim site and between two, at every r where more
/// than the nearest sites still reach (r < 0.99; beyond, the curves meet and vanish).
#[test]
fn force_field_grows_with_constituents() {
    let force = SoftRepulsion::new(57.23 / 9.0, 1.0).unwrap();
    let radii: Vec<f64> = (1..=396).map(|k| k as f64 / 400.0).collect();
    for between in [false, true] {
        let fields: Vec<Vec<f64>> = [4, 5, 6]
            .map(|p| {
                let shape = BodyShape::<D2>::paper_disc(p, 9.0).unwrap();
                let turn = if between { 0.5 } else { 0.0 };
                let angle = turn * std::f64::consts::TAU / (p - 1) as f64;
                let e = glam::DVec2::from_angle(angle);
                radial_force_profile(&shape, 0.0, &force, 0, 0, e, &radii)
                    .unwrap()
                    .iter()
                    .map(|f| f.magnitude)
                    .collect()
            })
            .into();
        for (k, &r) in radii.iter().enumerate() {
            assert!(
                fields[0][k] < fields[1][k] && fields[1][k] < fields[2][k],
                "between={between} r={r}: {} {} {}",
                fields[0][k],
                fields[1][k],
                fields[2][k]
            );
        }
    }
}

/// The exclusion radius of the solvent around colloid centres (the first `q` where the
/// centre-solvent `g` reaches 1/2, as in the figure examples) for the paper's 4- to
/// 6-constituent discs at number density `n` (rc = 1, kT = 1), in a small box: (mean, standard
/// error of 16 block values).
///
/// A 6 x 6 box at phi ~ 0.05 (3 to 5 discs; 3 at n = 3), random solvent, `dt = 0.01`,
/// equilibration of 2 time units, then 16 blocks of 25 samples 10 steps apart, each block with
/// its own RDF (`dq = 0.02`, `q_max = 1.5`).
fn colloid_exclusion_radius(density: f64, constituents: usize, seed: u64) -> (f64, f64) {
    const BLOCKS: usize = 16;
    use dpd::body::{BodyShape, Suspension};
    use dpd::observe::ColloidPair;
    let b = PeriodicBox::<D2>::cubic(EDGE).unwrap();
    let a = params::repulsion_from_compressibility::<D2>(density, 1.0, 1.0, WATER_COMPRESSIBILITY)
        .unwrap();
    let shape = BodyShape::<D2>::paper_disc(constituents, density).unwrap();
    let s = Suspension::builder(b, shape, density)
        .volume_fraction(0.05)
        .cutoff(1.0)
        .seed(seed)
        .build()
        .unwrap();
    let mut sim = Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .pair_force(SoftRepulsion::new(a, 1.0).unwrap())
        .thermostat(
            DpdThermostat::from_sigma_and_temperature(SIGMA, 1.0, 1.0, PowerLaw::new(S).unwrap())
                .unwrap(),
        )
        .time_step(0.01)
        .seed(seed)
        .build()
        .unwrap();
    sim.run(200).unwrap();
    let mut rdf = RadialDistribution::new(&b, 1.5, 0.02)
        .unwrap()
        .around_colloids(ColloidPair::CentreSolvent);
    let q = rdf.q();
    let mut radii = TimeSeries::new();
    for _ in 0..BLOCKS {
        rdf.clear();
        for _ in 0..25 {
            sim.run(10).unwrap();
            rdf.sample(&sim).unwrap();
        }
        let g = rdf.g().unwrap();
        // The first crossing of 1/2, linear between bin centres, with the bins closer than
        // 0.05 pooled first, as the figure examples do: a solvent particle caught at the centre
        // of a ring (wider than rc / 2, its centre is a minimum of the constituents' repulsion)
        // makes a spike in the smallest bins, whose shells are tiny.
        let small = q.iter().take_while(|&&q| q < 0.05).count();
        let area = |k: usize| (2 * k + 1) as f64;
        let pooled =
            (0..small).map(|k| g[k] * area(k)).sum::<f64>() / (0..small).map(area).sum::<f64>();
        assert!(
            pooled < 0.5,
            "solvent within 0.05 of the centres: g = {pooled}"
        );
        let k = small + g[small..].iter().position(|&x| x >= 0.5).unwrap();
        let r = q[k - 1] + (q[k] - q[k - 1]) * (0.5 - g[k - 1]) / (g[k] - g[k - 1]);
        radii.push(r);
    }
    let (mean, error) = (
        radii.mean().unwrap(),
        (radii.variance().unwrap() / BLOCKS as f64).sqrt(),
    );
    eprintln!(
        "n={density} constituents={constituents} seed={seed}: exclusion radius {mean:.4} +- {error:.4}"
    );
    (mean, error)
}

/// Figure 9: the colloid's exclusion zone shrinks as n grows (4 constituents).
#[test]
fn colloid_exclusion_zone_shrinks_with_density() {
    // Measured with seed 1: 0.644, 0.459, 0.362, each +- 0.011-0.013 (the 20 x 20 default
    // run of fig09 gives 0.669, 0.476, 0.371), so successive differences are 11 and 6 combined
    // standard errors. The errors have 15 degrees of freedom; asserting 4 still fails if the
    // trend were half as strong.
    let r: Vec<_> = [3.0, 6.0, 9.0]
        .map(|n| colloid_exclusion_radius(n, 4, 1))
        .into();
    for pair in r.windows(2) {
        let z = separation(pair[1], pair[0]);
        assert!(
            z > 4.0,
            "the radius must shrink with n: {pair:?}, {z:.1} SE"
        );
    }
}

/// Figure 13: the exclusion zone grows with the number of constituents (n = 9).
#[test]
fn colloid_exclusion_zone_grows_with_constituents() {
    // Measured with seed 1: 0.362 +- 0.013 with 4 constituents, 0.466 +- 0.007 with 6, 7.2
    // combined standard errors apart; asserting 4 as above.
    let r: Vec<_> = [4, 6].map(|p| colloid_exclusion_radius(9.0, p, 1)).into();
    let z = separation(r[0], r[1]);
    assert!(
        z > 4.0,
        "the radius must grow with constituents: {r:?}, {z:.1} SE"
    );
}

/// The options of a figure with every statistic at its default, output in `out`.
fn figure_args(out: &std::path::Path) -> FigureArgs {
    FigureArgs {
        output: dpd_figures::OutputArgs { out: out.into() },
        full: false,
        seeds: None,
        seed: 1,
        steps: None,
        equil: None,
        edge: None,
        phis: None,
        threads: None,
        results: None,
        colloid: viscosity::ColloidArgs {
            colloid: viscosity::ColloidKind::Paper,
            radius: 3.0,
        },
        paper_statistics: true,
    }
}

/// The statistics of the default and of `--full`, and the results file of each.
#[test]
fn viscosity_figure_statistics() {
    let mut args = figure_args(std::path::Path::new("out"));
    let phis = |args: &FigureArgs, n: f64| -> Vec<(f64, f64, u64)> {
        args.phi_sweep(&paper_point(n, 4))
            .iter()
            .map(|p| (p.phi, p.shear_rate, p.steps))
            .collect()
    };
    // 20 000 sampled steps at n = 9, times 9/n; every point at the shear rate 0.1.
    assert_eq!(
        phis(&args, 3.0),
        vec![(0.1, 0.1, 60_000), (0.3, 0.1, 60_000), (0.5, 0.1, 60_000)]
    );
    // Fewer steps at the larger shear rates of figure 18, whose signal grows with the rate.
    let rates: Vec<(f64, u64)> = args
        .rate_sweep(&paper_point(9.0, 4))
        .iter()
        .map(|p| (p.shear_rate, p.steps))
        .collect();
    assert_eq!(
        rates,
        vec![(0.1, 20_000), (0.2, 10_000), (0.5, 4_000), (1.0, 2_000)]
    );
    assert_eq!(
        args.results_file("fig11"),
        std::path::Path::new("target/figures/fig11.jsonl")
    );
    // The paper's: 300 000 steps, the "zero-shear" rate 0.1 up to phi = 0.1 and 0.01 above.
    args.full = true;
    let full = phis(&args, 3.0);
    assert_eq!(full.len(), 8);
    for (phi, rate, steps) in full {
        assert_eq!(rate, if phi <= 0.1 { 0.1 } else { 0.01 });
        assert_eq!(steps, 300_000);
    }
    args.steps = Some(500);
    args.edge = Some(10.0);
    assert!(
        args.phi_sweep(&paper_point(9.0, 4))
            .iter()
            .all(|p| p.steps == 500 && p.edge == 10.0)
    );
    assert_eq!(
        args.results_file("fig11"),
        std::path::Path::new("target/figures/fig11-full-steps500-box10.jsonl")
    );
}

/// The driver end to end on a tiny figure (n = 3 in a 6 x 6 box, 1000 steps, shear rate 1 so
/// that so short a run resolves the viscosity): one solvent run serves every point, the
/// relative viscosity is the ratio, a rerun on the results file reads every run back, and the
/// CSV and PNG are written.
#[test]
fn viscosity_figure_measures_writes_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = figure_args(dir.path());
    args.seeds = Some(2);
    args.steps = Some(1000);
    args.equil = Some(100);
    args.edge = Some(6.0);
    args.threads = Some(2);
    args.results = Some(dir.path().join("runs.jsonl"));
    let points = args
        .phi_sweep(&paper_point(3.0, 4))
        .into_iter()
        .map(|p| viscosity::StatePoint {
            shear_rate: 1.0,
            ..p
        })
        .collect();
    let figure = ViscosityFigure {
        stem: "tiny",
        title: "tiny".to_string(),
        axis: Axis::VolumeFraction,
        theory: vec![Theory::Dilute, Theory::KriegerDougherty(0.91)],
        fit: true,
        curves: vec![Curve {
            key: "n=3".to_string(),
            label: "n = 3".to_string(),
            points,
        }],
    };
    let rows = viscosity_figure::measure(&figure, &args).unwrap();
    assert_eq!(rows.len(), 3);
    let solvent = rows[0].solvent.viscosity;
    for (row, phi) in rows.iter().zip([0.1, 0.3, 0.5]) {
        assert_eq!(row.solvent.viscosity, solvent);
        assert!(
            (row.suspension.phi - phi).abs() < 0.05,
            "{}",
            row.suspension.phi
        );
        let ratio = row.suspension.viscosity.value / solvent.value;
        let relative = row.relative.as_ref().unwrap();
        assert!((relative.value - ratio).abs() < 1e-12 * ratio);
        assert!(relative.standard_error > 0.0);
    }
    // (3 points + their solvent) x 2 seeds.
    let runs = std::fs::read_to_string(args.results.as_ref().unwrap()).unwrap();
    assert_eq!(runs.lines().count(), 8);
    // The colloids' runs have their centre-solvent RDF, the solvent's none.
    for line in runs.lines() {
        let record: serde_json::Value = serde_json::from_str(line).unwrap();
        let run: viscosity::RunResult = serde_json::from_value(record["result"].clone()).unwrap();
        assert_eq!(run.centre_solvent_rdf.is_some(), run.colloids > 0);
    }
    let again = viscosity_figure::measure(&figure, &args).unwrap();
    for (a, b) in rows.iter().zip(&again) {
        assert_eq!(a.relative, b.relative);
    }
    // A line per point, the solvent's, and the two fits.
    let lines = viscosity_figure::summary(&figure, &rows);
    assert_eq!(lines.len(), 6, "{lines:#?}");
    assert!(lines[0].starts_with("tiny n=3 phi=0.1"), "{}", lines[0]);
    assert!(
        lines[3].starts_with("tiny n=3 solvent shear_rate=1 eta="),
        "{}",
        lines[3]
    );
    let (csv, png) = viscosity_figure::write(&figure, &rows, &args.output).unwrap();
    let table = std::fs::read_to_string(csv).unwrap();
    let table: Vec<&str> = table.lines().collect();
    assert_eq!(table.len(), 4);
    assert!(table[0].starts_with("curve,x,shear_rate,phi,colloids,eta,eta_err,"));
    assert!(table[1].starts_with("n=3,0.1,1,"), "{}", table[1]);
    assert!(std::fs::metadata(png).unwrap().len() > 1000);
}
