//! Tests of the observables: the radial distribution function, the mean squared displacement
//! and block averaging. Every statistical tolerance is derived from the known distribution of
//! the estimator (see the comment at each check); the random inputs are seeded, so the tests
//! are deterministic.

mod observers;
use dpd::body::{BodyShape, Suspension};
use dpd::observe::{
    ColloidPair, EffectiveRadius, MeanSquaredDisplacement, RadialDistribution,
    SolventDensityProfile, TimeSeries,
};
use dpd::prelude::*;
use rand::SeedableRng;
use rand::distr::{Distribution, StandardUniform};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

/// A vector from the first `S::DIM` of three components.
fn vector<S: Space>(c: [f64; 3]) -> S::Vector {
    let mut v = S::zero();
    for axis in 0..S::DIM {
        v[axis] = c[axis];
    }
    v
}

fn assert_close(got: f64, want: f64, relative: f64, what: &str) {
    assert!(
        (got - want).abs() <= relative * want.abs().max(f64::MIN_POSITIVE),
        "{what}: got {got}, want {want}"
    );
}

// ---------------------------------------------------------------------------------------------
// Radial distribution function
// ---------------------------------------------------------------------------------------------

/// Checks that an RDF of uniform random positions is 1 within its exact statistical error.
///
/// For `M` independent configurations of uniform positions, each of the `P` unordered
/// (reference, partner) pairs falls in bin `k` with probability `p_k = shell_k / V` exactly
/// (the shell lies inside the minimum-image cell since `q_max <= L/2`), and the indicators of
/// different pairs are pairwise independent (given one particle, another is uniform whatever
/// the first's position). So the bin count is a sum of `M P` uncorrelated Bernoulli(`p_k`)
/// variables and `g_k = count / (M P p_k)` has mean 1 and variance `(1 - p_k) / (M P p_k)`.
/// Within one pair the bins are exclusive, so `cov(g_k, g_l) = -1 / (M P)` for `k != l`, and the
/// unweighted mean of `g` over the `K` bins has variance `(sum_k 1/p_k - K^2) / (K^2 M P)`.
/// (Without species, or within one species, each pair is counted twice in `h` and once in the
/// normalisation `N (N - 1)`: the same `g`.)
///
/// Checks: every bin within 5 sigma (for ~100 bins a false alarm has probability ~1e-4), the mean
/// over bins within 4 sigma, and the chi-square `sum ((g_k - 1) / sigma_k)^2` within 5 of its
/// standard deviations `sqrt(2K)` of `K` (the bins are nearly uncorrelated: |corr| < 0.01).
fn check_unit_rdf<S: Space>(rdf: &RadialDistribution<S>, volume: f64, pairs: f64, what: &str) {
    let g = rdf.g().unwrap();
    let m = rdf.samples() as f64;
    let dq = rdf.bin_width();
    let k_bins = g.len() as f64;
    let (mut chi2, mut sum_inverse_p) = (0.0, 0.0);
    for (k, &gk) in g.iter().enumerate() {
        let inner = k as f64 * dq;
        let p = S::shell_volume(inner, inner + dq) / volume;
        let sigma = ((1.0 - p) / (m * pairs * p)).sqrt();
        assert!(
            (gk - 1.0).abs() < 5.0 * sigma,
            "{what}: bin {k}: g = {gk}, sigma = {sigma}"
        );
        chi2 += ((gk - 1.0) / sigma).powi(2);
        sum_inverse_p += 1.0 / p;
    }
    let mean = g.iter().sum::<f64>() / k_bins;
    let sigma_mean = ((sum_inverse_p - k_bins * k_bins) / (k_bins * k_bins * m * pairs)).sqrt();
    assert!(
        (mean - 1.0).abs() < 4.0 * sigma_mean,
        "{what}: mean g = {mean}, sigma = {sigma_mean}"
    );
    let chi2_sigma = (2.0 * k_bins).sqrt();
    assert!(
        (chi2 - k_bins).abs() < 5.0 * chi2_sigma,
        "{what}: chi2 = {chi2} for {k_bins} bins"
    );
    eprintln!(
        "{what}: {} bins, mean g - 1 = {:.2e} (sigma {sigma_mean:.1e}), chi2 / K = {:.3}",
        g.len(),
        mean - 1.0,
        chi2 / k_bins
    );
}

fn ideal_gas_rdf<S: Space>(edge: f64, density: f64, q_max: f64, dq: f64, configs: u64) {
    let b = PeriodicBox::<S>::cubic(edge).unwrap();
    let mut rdf = RadialDistribution::new(&b, q_max, dq).unwrap();
    let mut n = 0;
    for seed in 0..configs {
        let set = ParticleSet::random_fluid(&b, density, 1.0, 1000 + seed).unwrap();
        n = set.len();
        rdf.sample_positions(&set.positions, &set.species).unwrap();
    }
    assert_eq!(rdf.samples(), configs);
    let pairs = (n * (n - 1) / 2) as f64;
    let what = format!(
        "ideal gas {}D, L = {edge}, q_max = {q_max}, dq = {dq}",
        S::DIM
    );
    check_unit_rdf(&rdf, b.volume(), pairs, &what);
}

#[test]
fn rdf_of_ideal_gas_is_one_2d() {
    // q_max = L/2: a single cell, every pair; q_max = L/4 with a ragged last bin: cell lists.
    ideal_gas_rdf::<D2>(10.0, 4.0, 5.0, 0.05, 10);
    ideal_gas_rdf::<D2>(16.0, 3.0, 4.0, 0.07, 4);
}

#[test]
fn rdf_of_ideal_gas_is_one_3d() {
    ideal_gas_rdf::<D3>(6.0, 3.0, 3.0, 0.05, 10);
    ideal_gas_rdf::<D3>(10.0, 2.0, 2.5, 0.03, 3);
}

/// An ideal mixture of three species (species independent of position): every species pair
/// has `g = 1`, with `P = N_A N_B` pairs for `A != B` and `N_A (N_A - 1) / 2` for `A = A`.
fn ideal_mixture_rdf<S: Space>(edge: f64, density: f64, q_max: f64, dq: f64, configs: u64) {
    let b = PeriodicBox::<S>::cubic(edge).unwrap();
    let species_pairs = [(0, 1), (1, 0), (1, 1), (2, 0), (2, 2)];
    let mut rdfs: Vec<_> = species_pairs
        .iter()
        .map(|&(a, s)| {
            RadialDistribution::new(&b, q_max, dq)
                .unwrap()
                .between(a, s)
        })
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(99);
    let mut counts = [0usize; 3];
    for seed in 0..configs {
        let mut set = ParticleSet::random_fluid(&b, density, 1.0, 2000 + seed).unwrap();
        // Species with probabilities 1/2, 1/3, 1/6; the counts are the same in every
        // configuration (the first `N/2` get species 0, ...) but assigned at random.
        let n = set.len();
        let mut species: Vec<u32> = (0..n)
            .map(|k| match 6 * k / n {
                0..=2 => 0,
                3 | 4 => 1,
                _ => 2,
            })
            .collect();
        for k in (1..n).rev() {
            let u: f64 = StandardUniform.sample(&mut rng);
            species.swap(k, ((k + 1) as f64 * u) as usize);
        }
        set.species = species;
        counts = [0, 1, 2].map(|s| set.species.iter().filter(|&&x| x == s).count());
        for rdf in &mut rdfs {
            rdf.sample_positions(&set.positions, &set.species).unwrap();
        }
    }
    for (rdf, &(a, s)) in rdfs.iter().zip(&species_pairs) {
        assert_eq!(rdf.pair(), Some((a, s)));
        let (na, ns) = (counts[a as usize] as f64, counts[s as usize] as f64);
        let pairs = if a == s {
            na * (na - 1.0) / 2.0
        } else {
            na * ns
        };
        let what = format!("ideal mixture {}D, g_{a}{s}", S::DIM);
        check_unit_rdf(rdf, b.volume(), pairs, &what);
    }
    // g_AB = g_BA exactly: the same pairs and the same normalisation.
    assert_eq!(rdfs[0].pair_counts(), rdfs[1].pair_counts());
    assert_eq!(rdfs[0].g().unwrap(), rdfs[1].g().unwrap());
}

#[test]
fn rdf_of_ideal_mixture_is_one_2d() {
    ideal_mixture_rdf::<D2>(12.0, 4.0, 4.0, 0.05, 8);
}

#[test]
fn rdf_of_ideal_mixture_is_one_3d() {
    ideal_mixture_rdf::<D3>(7.0, 3.0, 3.0, 0.05, 8);
}

/// Six particles with known separations (all coordinates dyadic, so every distance is exact):
///
/// | pair | separation | distance | bin (dq = 1/4) |
/// |---|---|---|---|
/// | 0-1 | (0.375, 0) | 0.375 | 1 |
/// | 0-2 | (0, 0.625) | 0.625 | 2 |
/// | 1-2 | (0.375, 0.625) | 0.7289 | 2 |
/// | 0-3 | (1.5, 0) across x = 0 | 1.5, on a bin edge | 6 (bins are `[q, q + dq)`) |
/// | 1-3 | (1.875, 0) across x = 0 | 1.875 | 7 |
/// | 2-3 | (1.5, 0.625) across x = 0 | 1.625 (5-12-13) | 6 |
/// | 4-5 | (0, 1.875) | 1.875 | 7 |
///
/// and every other pair further apart than q_max = 2. In 3D all particles have z = 1.
fn handmade_histogram<S: Space>() {
    let b = PeriodicBox::<S>::cubic(10.0).unwrap();
    let positions: Vec<S::Vector> = [
        [1.0, 1.0, 1.0],
        [1.375, 1.0, 1.0],
        [1.0, 1.625, 1.0],
        [9.5, 1.0, 1.0],
        [5.0, 5.0, 1.0],
        [5.0, 6.875, 1.0],
    ]
    .map(vector::<S>)
    .to_vec();
    let species = [0, 1, 0, 1, 0, 1];
    let histogram = |rdf: RadialDistribution<S>, positions: &[S::Vector], species: &[u32]| {
        let mut rdf = rdf;
        rdf.sample_positions(positions, species).unwrap();
        rdf
    };
    let all = histogram(
        RadialDistribution::new(&b, 2.0, 0.25).unwrap(),
        &positions,
        &species,
    );
    assert_eq!(all.bin_count(), 8);
    // Ordered pairs: each unordered pair twice.
    assert_eq!(all.pair_counts(), &[0, 2, 4, 0, 0, 0, 4, 4]);
    // g_k = h_k / (N (N - 1) / V * shell_k).
    let g = all.g().unwrap();
    for (k, (&gk, &h)) in g.iter().zip(all.pair_counts()).enumerate() {
        let shell = S::shell_volume(0.25 * k as f64, 0.25 * (k + 1) as f64);
        let want = h as f64 / (6.0 * 5.0 / b.volume() * shell);
        assert_close(gk, want, 1e-14, &format!("g in bin {k}"));
    }
    assert_eq!(
        all.q(),
        vec![0.125, 0.375, 0.625, 0.875, 1.125, 1.375, 1.625, 1.875]
    );

    let rdf = |a, s| {
        RadialDistribution::new(&b, 2.0, 0.25)
            .unwrap()
            .between(a, s)
    };
    let cross = histogram(rdf(0, 1), &positions, &species);
    // 0-1, 1-2, 0-3, 2-3, 4-5, each once.
    assert_eq!(cross.pair_counts(), &[0, 1, 1, 0, 0, 0, 2, 1]);
    let g = cross.g().unwrap();
    let shell6 = S::shell_volume(1.5, 1.75);
    assert_close(
        g[6],
        2.0 / (3.0 * 3.0 / b.volume() * shell6),
        1e-14,
        "g_01[6]",
    );
    let zeros = histogram(rdf(0, 0), &positions, &species);
    assert_eq!(zeros.pair_counts(), &[0, 0, 2, 0, 0, 0, 0, 0]); // 0-2
    let g = zeros.g().unwrap();
    let shell2 = S::shell_volume(0.5, 0.75);
    assert_close(
        g[2],
        2.0 / (3.0 * 2.0 / b.volume() * shell2),
        1e-14,
        "g_00[2]",
    );
    let ones = histogram(rdf(1, 1), &positions, &species);
    assert_eq!(ones.pair_counts(), &[0, 0, 0, 0, 0, 0, 0, 2]); // 1-3

    // The order of the particles does not matter; a second sample adds to the histogram and
    // leaves g unchanged.
    let order = [3, 5, 0, 2, 4, 1];
    let shuffled: Vec<_> = order.iter().map(|&k| positions[k]).collect();
    let shuffled_species: Vec<_> = order.iter().map(|&k| species[k]).collect();
    let mut twice = histogram(
        RadialDistribution::new(&b, 2.0, 0.25).unwrap(),
        &shuffled,
        &shuffled_species,
    );
    assert_eq!(twice.pair_counts(), all.pair_counts());
    twice.sample_positions(&positions, &species).unwrap();
    assert_eq!(twice.samples(), 2);
    assert_eq!(twice.pair_counts(), &[0, 4, 8, 0, 0, 0, 8, 8]);
    for (a, b) in twice.g().unwrap().iter().zip(all.g().unwrap()) {
        assert_close(*a, b, 1e-14, "g after two samples");
    }
    twice.clear();
    assert_eq!(twice.samples(), 0);
    assert!(twice.g().is_err());

    // CSV: header and one row per bin, at the bin centres.
    let mut csv = Vec::new();
    all.write_csv(&mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 10);
    assert!(lines[0].starts_with("# dpd radial distribution function: dimension="));
    assert!(
        lines[0].contains(" pair=all dq=0.25 q_max=2 samples="),
        "{}",
        lines[0]
    );
    assert_eq!(lines[1], "q,g");
    assert_eq!(lines[2], "0.125,0");
    let row: Vec<f64> = lines[8].split(',').map(|x| x.parse().unwrap()).collect();
    assert_eq!(row, vec![1.625, all.g().unwrap()[6]]);
}

#[test]
fn rdf_handmade_histogram_2d() {
    handmade_histogram::<D2>();
}

#[test]
fn rdf_handmade_histogram_3d() {
    handmade_histogram::<D3>();
}

/// The bin count when `q_max / dq` is an integer up to rounding, and when it is not.
#[test]
fn rdf_bin_count() {
    let b = PeriodicBox::<D2>::cubic(20.0).unwrap();
    let rdf = RadialDistribution::new(&b, 3.0, 0.01).unwrap();
    assert_eq!(rdf.bin_count(), 300);
    assert_close(rdf.q_range(), 3.0, 1e-12, "q range");
    let rdf = RadialDistribution::new(&b, 10.0, 0.3).unwrap(); // q_max = L/2 is allowed
    assert_eq!(rdf.bin_count(), 33);
    assert_close(rdf.q_range(), 9.9, 1e-12, "q range");
    assert_eq!(rdf.pair(), None);
}

fn rdf_errors<S: Space>() {
    let b = PeriodicBox::<S>::new(vector::<S>([8.0, 6.0, 7.0])).unwrap();
    let out_of_range = |r: Result<RadialDistribution<S>, Error>, name: &str| match r {
        Err(Error::OutOfRange { name: n, .. }) => assert_eq!(n, name),
        other => panic!("expected OutOfRange for {name}, got {other:?}"),
    };
    let not_positive = |r: Result<RadialDistribution<S>, Error>, name: &str| match r {
        Err(Error::NotPositive { name: n, .. }) => assert_eq!(n, name),
        other => panic!("expected NotPositive for {name}, got {other:?}"),
    };
    // The smallest edge is 6: q_max <= 3.
    assert!(RadialDistribution::new(&b, 3.0, 0.1).is_ok());
    out_of_range(RadialDistribution::new(&b, 3.01, 0.1), "RDF q_max");
    not_positive(RadialDistribution::new(&b, 0.0, 0.1), "RDF q_max");
    not_positive(RadialDistribution::new(&b, f64::NAN, 0.1), "RDF q_max");
    not_positive(RadialDistribution::new(&b, 2.0, 0.0), "RDF bin width dq");
    not_positive(RadialDistribution::new(&b, 2.0, -0.1), "RDF bin width dq");
    not_positive(
        RadialDistribution::new(&b, 2.0, f64::INFINITY),
        "RDF bin width dq",
    );
    out_of_range(RadialDistribution::new(&b, 2.0, 2.5), "RDF bin width dq");

    let mut rdf = RadialDistribution::new(&b, 2.0, 0.1).unwrap();
    assert_eq!(rdf.g(), Err(Error::Observable("the RDF has no samples")));
    assert!(rdf.bins().is_err());
    let io = rdf.write_csv(Vec::new()).unwrap_err();
    assert_eq!(io.kind(), std::io::ErrorKind::Other);
    assert_eq!(
        io.get_ref().and_then(|e| e.downcast_ref::<Error>()),
        Some(&Error::Observable("the RDF has no samples"))
    );

    let positions = vec![vector::<S>([1.0, 1.0, 1.0]), vector::<S>([2.0, 1.0, 1.0])];
    assert!(matches!(
        rdf.sample_positions(&positions, &[0]),
        Err(Error::LengthMismatch { .. })
    ));
    let outside = vec![positions[0], vector::<S>([8.0, 1.0, 1.0])];
    assert!(matches!(
        rdf.sample_positions(&outside, &[0, 0]),
        Err(Error::PositionOutsideBox { index: 1, .. })
    ));
    assert_eq!(rdf.samples(), 0);

    // A species pair that no sample holds.
    let mut absent = RadialDistribution::new(&b, 2.0, 0.1).unwrap().between(3, 3);
    absent.sample_positions(&positions, &[0, 0]).unwrap();
    assert!(matches!(absent.g(), Err(Error::Observable(_))));

    // A simulation in another box.
    let other = PeriodicBox::<S>::cubic(8.0).unwrap();
    let sim = Simulation::builder(other)
        .particles(ParticleSet::random_fluid(&other, 1.0, 1.0, 1).unwrap())
        .pair_force(SoftRepulsion::new(0.0, 1.0).unwrap())
        .time_step(0.01)
        .build()
        .unwrap();
    assert!(matches!(rdf.sample(&sim), Err(Error::Observable(_))));
    let mut msd = MeanSquaredDisplacement::new(&b);
    assert!(matches!(msd.sample(&sim), Err(Error::Observable(_))));
}

#[test]
fn rdf_errors_2d() {
    rdf_errors::<D2>();
}

#[test]
fn rdf_errors_3d() {
    rdf_errors::<D3>();
}

// ---------------------------------------------------------------------------------------------
// Radial distribution function around colloids
// ---------------------------------------------------------------------------------------------

/// An ideal arrangement, no simulation: `k` centres and the solvent at uniform independent
/// positions. Centre-solvent `g` has `P = K N_s` pairs per sample, centre-centre
/// `K (K - 1) / 2`, each falling in bin `k` with probability `shell_k / V`: `g = 1` within the
/// binomial error of [`check_unit_rdf`]. The centre-solvent RDF is also exactly the species RDF
/// `g_01` of the centres labelled 0 and the solvent 1 (one normalisation and one binning).
fn ideal_colloid_rdf<S: Space>(edge: f64, density: f64, centres: usize, q_max: f64, configs: u64) {
    let b = PeriodicBox::<S>::cubic(edge).unwrap();
    let dq = 0.05;
    let mut around = RadialDistribution::new(&b, q_max, dq)
        .unwrap()
        .around_colloids(ColloidPair::CentreSolvent);
    let mut among = RadialDistribution::new(&b, q_max, dq)
        .unwrap()
        .around_colloids(ColloidPair::CentreCentre);
    let mut species = RadialDistribution::new(&b, q_max, dq)
        .unwrap()
        .between(0, 1);
    let mut n = 0;
    for seed in 0..configs {
        let set = ParticleSet::random_fluid(&b, density, 1.0, 3000 + seed).unwrap();
        n = set.len();
        let (c, s) = set.positions.split_at(centres);
        around.sample_colloid_positions(c, s).unwrap();
        among.sample_colloid_positions(c, s).unwrap();
        let labels: Vec<u32> = (0..n).map(|i| u32::from(i >= centres)).collect();
        species.sample_positions(&set.positions, &labels).unwrap();
    }
    assert_eq!(around.colloid_pair(), Some(ColloidPair::CentreSolvent));
    assert_eq!(around.pair(), None);
    let k = centres as f64;
    let what = format!("ideal colloids {}D, centre-solvent", S::DIM);
    check_unit_rdf(&around, b.volume(), k * (n - centres) as f64, &what);
    let what = format!("ideal colloids {}D, centre-centre", S::DIM);
    check_unit_rdf(&among, b.volume(), k * (k - 1.0) / 2.0, &what);
    assert_eq!(around.pair_counts(), species.pair_counts());
    assert_eq!(around.g().unwrap(), species.g().unwrap());
}

#[test]
fn colloid_rdf_of_ideal_arrangement_is_one_2d() {
    // 40 centres among 360 solvent particles, 150 configurations: 2.2e6 centre-solvent and
    // 1.2e5 centre-centre pairs, at least 35 expected in the first centre-centre bin.
    ideal_colloid_rdf::<D2>(10.0, 4.0, 40, 5.0, 150);
}

#[test]
fn colloid_rdf_of_ideal_arrangement_is_one_3d() {
    ideal_colloid_rdf::<D3>(6.0, 3.0, 40, 3.0, 150);
}

/// The histogram of minimum-image distances from each of `from` to each of `to` (ordered
/// pairs, `skip_self` leaving out equal indices), in bins of `dq` below `q_max`.
fn brute_histogram<S: Space>(
    b: &PeriodicBox<S>,
    from: &[S::Vector],
    to: &[S::Vector],
    skip_self: bool,
    dq: f64,
    bins: usize,
) -> Vec<u64> {
    let mut h = vec![0; bins];
    for (i, &a) in from.iter().enumerate() {
        for (j, &c) in to.iter().enumerate() {
            if skip_self && i == j {
                continue;
            }
            let d = b.minimum_image(c - a);
            let bin = (S::dot(d, d).sqrt() / dq) as usize;
            if bin < bins {
                h[bin] += 1;
            }
        }
    }
    h
}

/// A colloid's own constituents, and every other colloid's, are not its solvent: the
/// centre-solvent histogram of a built simulation is exactly the brute-force one over the
/// particles of no body, and differs from the one over all particles by the constituents
/// (every constituent sits within the site radius of its centre).
fn colloid_rdf_excludes_constituents<S: Space>(shape: BodyShape<S>, edge: f64, density: f64) {
    let b = PeriodicBox::<S>::cubic(edge).unwrap();
    let p = shape.len();
    let radius = shape.radius();
    let s = Suspension::builder(b, shape, density)
        .colloids(6)
        .cutoff(1.0)
        .seed(5)
        .build()
        .unwrap();
    let sim = Simulation::builder(b)
        .particles(s.particles.clone())
        .bodies(s.bodies.clone())
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .time_step(0.001)
        .build()
        .unwrap();
    let (q_max, dq) = (1.0, 0.01);
    let bins = 100;
    let mut around = RadialDistribution::new(&b, q_max, dq)
        .unwrap()
        .around_colloids(ColloidPair::CentreSolvent);
    let mut among = RadialDistribution::new(&b, q_max, dq)
        .unwrap()
        .around_colloids(ColloidPair::CentreCentre);
    around.sample(&sim).unwrap();
    among.sample(&sim).unwrap();
    let centres = sim.bodies().positions();
    let solvent = &s.particles.positions[6 * p..];
    let h = brute_histogram(&b, centres, solvent, false, dq, bins);
    assert_eq!(around.pair_counts(), &h[..]);
    let all = brute_histogram(&b, centres, &s.particles.positions, false, dq, bins);
    let inside = ((radius / dq) as usize) + 1;
    let extra: u64 = (0..inside).map(|k| all[k] - h[k]).sum();
    assert_eq!(
        extra,
        6 * p as u64,
        "every constituent is within its site radius"
    );
    assert_eq!(
        among.pair_counts(),
        &brute_histogram(&b, centres, centres, true, dq, bins)[..]
    );
    // The normalisation counts the solvent only: 6 N_s / V per sample.
    let ns = (s.particles.len() - 6 * p) as f64;
    let k = 20;
    let shell = S::shell_volume(k as f64 * dq, (k + 1) as f64 * dq);
    let want = h[k] as f64 / (6.0 * ns / b.volume() * shell);
    assert_close(around.g().unwrap()[k], want, 1e-12, "normalisation");
    let mut csv = Vec::new();
    around.write_csv(&mut csv).unwrap();
    let csv = String::from_utf8(csv).unwrap();
    assert!(csv.contains(" pair=centre-solvent "), "{csv}");
}

#[test]
fn colloid_rdf_excludes_constituents_2d() {
    colloid_rdf_excludes_constituents(BodyShape::<D2>::paper_disc(5, 9.0).unwrap(), 8.0, 9.0);
}

#[test]
fn colloid_rdf_excludes_constituents_3d() {
    colloid_rdf_excludes_constituents(BodyShape::<D3>::octahedron(0.3, true).unwrap(), 6.0, 3.0);
}

/// Sampling the wrong way is an error, not a silent mixture.
#[test]
fn colloid_rdf_errors() {
    let b = PeriodicBox::<D2>::cubic(6.0).unwrap();
    let set = ParticleSet::random_fluid(&b, 3.0, 1.0, 1).unwrap();
    let mut colloid = RadialDistribution::new(&b, 2.0, 0.1)
        .unwrap()
        .around_colloids(ColloidPair::CentreSolvent);
    assert!(matches!(
        colloid.sample_positions(&set.positions, &set.species),
        Err(Error::Observable(_))
    ));
    let mut plain = RadialDistribution::new(&b, 2.0, 0.1).unwrap();
    assert!(matches!(
        plain.sample_colloid_positions(&set.positions[..2], &set.positions[2..]),
        Err(Error::Observable(_))
    ));
    let outside = [glam::DVec2::new(7.0, 1.0)];
    assert!(matches!(
        colloid.sample_colloid_positions(&set.positions[..2], &outside),
        Err(Error::PositionOutsideBox { index: 2, .. })
    ));
    // No colloid in any sample: g has nothing to normalise by.
    colloid
        .sample_colloid_positions(&[], &set.positions)
        .unwrap();
    assert!(matches!(colloid.g(), Err(Error::Observable(_))));
    // A species selection replaces the colloid one, and back.
    let species = colloid.clone().between(0, 0);
    assert_eq!(
        (species.pair(), species.colloid_pair()),
        (Some((0, 0)), None)
    );
    assert_eq!(species.samples(), 0);
}

// ---------------------------------------------------------------------------------------------
// Mean squared displacement
// ---------------------------------------------------------------------------------------------

/// Free flight: with `a = 0` and no thermostat the velocities never change, so every particle
/// moves `v t` and `MSD(t) = <|v|^2> t^2` up to round-off (the tolerance, 1e-10 relative, is
/// far above the ~1e-14 of summing wrapped minimum-image steps). The simulation reorders its
/// arrays at each neighbor-list build, so this also checks that particles are followed by id.
fn ballistic_msd<S: Space>() {
    let b = PeriodicBox::<S>::cubic(8.0).unwrap();
    let set = ParticleSet::random_fluid(&b, 3.0, 1.0, 11).unwrap();
    let n = set.len();
    let mean_v2 = set.velocities.iter().map(|&v| S::dot(v, v)).sum::<f64>() / n as f64;
    let dt = 0.02;
    let mut sim = Simulation::builder(b)
        .particles(set)
        .pair_force(SoftRepulsion::new(0.0, 1.0).unwrap())
        .time_step(dt)
        .build()
        .unwrap();
    let mut msd = MeanSquaredDisplacement::new(sim.periodic_box());
    msd.sample(&sim).unwrap();
    for _ in 0..20 {
        sim.run(5).unwrap();
        msd.sample(&sim).unwrap();
    }
    assert!(sim.neighbor_builds() > 2);
    let identity: Vec<u32> = (0..n as u32).collect();
    assert_ne!(sim.particles().ids(), &identity[..]);
    assert_eq!(msd.len(), 21);
    assert_eq!(msd.msd()[0], 0.0);
    for (k, &(t, r2)) in msd.points().iter().enumerate() {
        assert_close(t, 5.0 * dt * k as f64, 1e-12, "sample time");
        if k > 0 {
            assert_close(r2, mean_v2 * t * t, 1e-10, &format!("MSD at t = {t}"));
        }
    }
    // The rms displacement at the end, 2 sqrt(<v^2>) ~ 2.8 (2D) or 3.5 (3D), is more than a
    // quarter of the box, and the fastest particles have crossed it: unwrapping matters.
    assert!(msd.msd()[20] > 2.0 * 2.0);
}

#[test]
fn msd_ballistic_2d() {
    ballistic_msd::<D2>();
}

#[test]
fn msd_ballistic_3d() {
    ballistic_msd::<D3>();
}

/// Synthetic motion with a ballistic start and a linear tail: particle `i` sits at
/// `x_i + u_i sqrt(f(t))` with `|u_i|^2 = d D`, `f(t) = t^2` for `t <= 1` and `2t - 1` after, so
/// `MSD = d D f(t)` and the slope for `t >= 1` is `2 d D` exactly. The slots are shuffled at
/// every sample (the ids say which particle is where).
fn synthetic_diffusion<S: Space>() {
    let d = S::DIM as f64;
    let diffusion = 0.35;
    let b = PeriodicBox::<S>::cubic(20.0).unwrap();
    let n = 100;
    let start = ParticleSet::random_fluid(&b, 100.0 / b.volume(), 1.0, 5).unwrap();
    assert_eq!(start.len(), n);
    let direction = |i: usize| {
        let mut u = S::zero();
        u[i % S::DIM] = if i.is_multiple_of(2) { 1.0 } else { -1.0 };
        u * (d * diffusion).sqrt()
    };
    let f = |t: f64| if t <= 1.0 { t * t } else { 2.0 * t - 1.0 };
    let mut msd = MeanSquaredDisplacement::new(&b);
    let mut ids: Vec<u32> = (0..n as u32).collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for step in 0..=24 {
        let t = 0.25 * step as f64;
        for k in (1..n).rev() {
            let u: f64 = StandardUniform.sample(&mut rng);
            ids.swap(k, ((k + 1) as f64 * u) as usize);
        }
        let positions: Vec<S::Vector> = ids
            .iter()
            .map(|&id| {
                let i = id as usize;
                b.wrap(start.positions[i] + direction(i) * f(t).sqrt())
            })
            .collect();
        msd.sample_positions(t, &ids, &positions).unwrap();
    }
    for (&t, &r2) in msd.times().iter().zip(msd.msd()) {
        assert_close(r2, d * diffusion * f(t), 1e-12, &format!("MSD at {t}"));
    }
    assert_close(
        msd.self_diffusion(1.0).unwrap(),
        diffusion,
        1e-12,
        "D from t = 1",
    );
    assert_close(
        msd.self_diffusion(3.3).unwrap(),
        diffusion,
        1e-12,
        "D from t = 3.3",
    );
    // Including the ballistic start bends the fit.
    assert!((msd.self_diffusion(0.0).unwrap() / diffusion - 1.0).abs() > 0.01);
    // Every group moves alike here, so the error vanishes (to round-off).
    let (value, error) = msd.self_diffusion_with_error(1.0).unwrap();
    assert_close(value, diffusion, 1e-12, "D with error");
    assert!(error < 1e-12 * diffusion, "error {error}");
    // Fewer than two samples in the fit.
    assert!(matches!(msd.self_diffusion(5.9), Err(Error::Observable(_))));
    assert!(msd.self_diffusion(5.75).is_ok());
}

#[test]
fn msd_synthetic_diffusion_2d() {
    synthetic_diffusion::<D2>();
}

#[test]
fn msd_synthetic_diffusion_3d() {
    synthetic_diffusion::<D3>();
}

/// Independent Brownian walkers (Gaussian steps of variance `2 D dt` per axis) in `R`
/// replicas: the diffusion coefficient must be unbiased and its error estimate honest. With 8
/// equal groups, `z = (D_hat - D) / error` follows Student's t with 7 degrees of freedom,
/// `E[z^2] = 7/5 = 1.4` with a standard deviation of `z^2` of 2.8, so over 40 replicas the
/// mean of `z^2` is `1.4 +- 0.44`: accept (0.5, 2.8), about 3 sigma either side (the upper
/// tail is longer). The mean of `D_hat` over the replicas must lie within 4 of its standard
/// errors (the rms error / sqrt(R)) of `D`.
fn brownian_walkers<S: Space>() {
    let (diffusion, dt, steps, walkers, replicas) = (0.02f64, 1.0f64, 40, 400, 40);
    let b = PeriodicBox::<S>::cubic(30.0).unwrap();
    let step_sigma = (2.0 * diffusion * dt).sqrt();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
    let ids: Vec<u32> = (0..walkers as u32).collect();
    let (mut z2_sum, mut d_sum, mut error2_sum) = (0.0, 0.0, 0.0);
    for _ in 0..replicas {
        let mut positions: Vec<S::Vector> = (0..walkers)
            .map(|_| {
                let mut r = S::zero();
                for axis in 0..S::DIM {
                    let u: f64 = StandardUniform.sample(&mut rng);
                    r[axis] = 30.0 * u;
                }
                b.wrap(r)
            })
            .collect();
        let mut msd = MeanSquaredDisplacement::new(&b);
        msd.sample_positions(0.0, &ids, &positions).unwrap();
        for step in 1..=steps {
            for r in &mut positions {
                let mut kick = S::zero();
                for axis in 0..S::DIM {
                    let g: f64 = StandardNormal.sample(&mut rng);
                    kick[axis] = step_sigma * g;
                }
                *r = b.wrap(*r + kick);
            }
            msd.sample_positions(step as f64 * dt, &ids, &positions)
                .unwrap();
        }
        let (d_hat, error) = msd.self_diffusion_with_error(0.0).unwrap();
        z2_sum += ((d_hat - diffusion) / error).powi(2);
        d_sum += d_hat;
        error2_sum += error * error;
    }
    let r = replicas as f64;
    let mean_z2 = z2_sum / r;
    let mean_d = d_sum / r;
    let rms_error = (error2_sum / r).sqrt();
    eprintln!(
        "Brownian {}D: mean D = {mean_d:.5} (D = {diffusion}), rms error {rms_error:.2e}, \
         mean z^2 = {mean_z2:.3}",
        S::DIM
    );
    assert!((mean_d - diffusion).abs() < 4.0 * rms_error / r.sqrt());
    assert!(mean_z2 > 0.5 && mean_z2 < 2.8, "mean z^2 = {mean_z2}");
}

#[test]
fn msd_error_is_honest_for_independent_walkers_2d() {
    brownian_walkers::<D2>();
}

#[test]
fn msd_error_is_honest_for_independent_walkers_3d() {
    brownian_walkers::<D3>();
}

fn msd_errors<S: Space>() {
    let b = PeriodicBox::<S>::cubic(8.0).unwrap();
    let mut msd = MeanSquaredDisplacement::<S>::new(&b);
    assert!(msd.is_empty());
    assert!(matches!(msd.self_diffusion(0.0), Err(Error::Observable(_))));
    let p = |x: f64| vector::<S>([x, 1.0, 1.0]);
    msd.sample_positions(0.0, &[0, 1], &[p(1.0), p(5.0)])
        .unwrap();
    assert!(matches!(msd.self_diffusion(0.0), Err(Error::Observable(_))));
    // A quarter of the edge is 2: moving 2.5 is refused, and changes nothing.
    match msd.sample_positions(1.0, &[0, 1], &[p(3.5), p(5.0)]) {
        Err(Error::OutOfRange { value, .. }) => assert_close(value, 2.5, 1e-12, "reported"),
        other => panic!("expected OutOfRange, got {other:?}"),
    }
    // The test is on the minimum image: 1 -> 4.9 (3.9) is refused, 1 -> 7.5 (-1.5) is not.
    assert!(matches!(
        msd.sample_positions(1.0, &[1, 0], &[p(5.0), p(4.9)]),
        Err(Error::OutOfRange { .. })
    ));
    assert_eq!(msd.len(), 1);
    msd.sample_positions(1.0, &[1, 0], &[p(5.0), p(7.5)])
        .unwrap();
    assert_eq!(msd.msd(), &[0.0, 1.5 * 1.5 / 2.0]);
    // Times must increase; ids must be a permutation of 0..N; N must not change.
    assert!(matches!(
        msd.sample_positions(1.0, &[0, 1], &[p(7.5), p(5.0)]),
        Err(Error::Observable(_))
    ));
    assert!(matches!(
        msd.sample_positions(2.0, &[0, 0], &[p(7.5), p(5.0)]),
        Err(Error::Observable(_))
    ));
    assert!(matches!(
        msd.sample_positions(2.0, &[0, 2], &[p(7.5), p(5.0)]),
        Err(Error::Observable(_))
    ));
    assert!(matches!(
        msd.sample_positions(2.0, &[0, 1, 2], &[p(7.5), p(5.0), p(1.0)]),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(matches!(
        msd.sample_positions(2.0, &[0], &[p(7.5), p(5.0)]),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(matches!(
        msd.sample_positions(2.0, &[0, 1], &[p(f64::NAN), p(5.0)]),
        Err(Error::Observable(_))
    ));
    assert!(matches!(
        msd.sample_positions(f64::NAN, &[0, 1], &[p(7.5), p(5.0)]),
        Err(Error::NotFinite { .. })
    ));
    assert_eq!(msd.len(), 2);
    msd.clear();
    assert!(msd.is_empty());
    // After clear a new origin with another particle count is fine.
    msd.sample_positions(5.0, &[0], &[p(1.0)]).unwrap();

    // Sampling a simulation too rarely.
    let fast = PeriodicBox::<S>::cubic(4.0).unwrap();
    let mut set = ParticleSet::random_fluid(&fast, 1.0, 1.0, 2).unwrap();
    set.velocities[0][0] = 30.0; // 1.5 per 0.05 time units: more than 4/4
    let mut sim = Simulation::builder(fast)
        .particles(set)
        .pair_force(SoftRepulsion::new(0.0, 1.0).unwrap())
        .time_step(0.01)
        .build()
        .unwrap();
    let mut msd = MeanSquaredDisplacement::new(sim.periodic_box());
    msd.sample(&sim).unwrap();
    sim.run(5).unwrap();
    assert!(matches!(msd.sample(&sim), Err(Error::OutOfRange { .. })));
    assert_eq!(msd.len(), 1);
}

#[test]
fn msd_errors_2d() {
    msd_errors::<D2>();
}

#[test]
fn msd_errors_3d() {
    msd_errors::<D3>();
}

// ---------------------------------------------------------------------------------------------
// Block averaging
// ---------------------------------------------------------------------------------------------

/// An AR(1) series `x' = rho x + sqrt(1 - rho^2) noise` of unit variance, started in its
/// stationary distribution, shifted by `offset`.
fn ar1(rho: f64, n: usize, offset: f64, rng: &mut Xoshiro256PlusPlus) -> TimeSeries {
    let mut x: f64 = StandardNormal.sample(rng);
    let mut series = TimeSeries::new();
    for _ in 0..n {
        series.push(offset + x);
        let noise: f64 = StandardNormal.sample(rng);
        x = rho * x + (1.0 - rho * rho).sqrt() * noise;
    }
    series
}

/// The exact standard error of the mean of `n` samples of that AR(1) series:
/// `var = (1/n) [(1 + rho)/(1 - rho) - 2 rho (1 - rho^n) / (n (1 - rho)^2)]`.
fn ar1_standard_error(rho: f64, n: usize) -> f64 {
    let n_f = n as f64;
    let correction = 2.0 * rho * (1.0 - rho.powi(n as i32)) / (n_f * (1.0 - rho).powi(2));
    (((1.0 + rho) / (1.0 - rho) - correction) / n_f).sqrt()
}

/// I.i.d. Gaussian samples: the block standard error is `sigma / sqrt(N)`. The estimate's own
/// relative error is about `sqrt(3 / 2n)` at the chosen level (n blocks), at most ~1% at level
/// 0 for 2^14 samples and ~3.5% if it picks a coarse level: 10% is safe. The mean must lie
/// within 4 of its standard errors of the true one.
#[test]
fn block_average_of_iid_samples() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let (n, sigma, mu) = (1 << 14, 2.0, 3.0);
    let series: TimeSeries = (0..n)
        .map(|_| {
            let g: f64 = StandardNormal.sample(&mut rng);
            mu + sigma * g
        })
        .collect();
    let blocks = series.block_average().unwrap();
    let exact = sigma / (n as f64).sqrt();
    eprintln!(
        "iid: SE = {:.5e} (exact {exact:.5e}), level {}, mean {:.4}",
        blocks.standard_error, blocks.level, blocks.mean
    );
    assert_eq!(blocks.samples, n);
    assert_eq!(series.len(), n);
    assert!((blocks.standard_error / exact - 1.0).abs() < 0.1);
    assert!((series.mean().unwrap() - mu).abs() < 4.0 * exact);
    assert!((series.variance().unwrap() / (sigma * sigma) - 1.0).abs() < 0.05);
    assert_eq!(blocks.levels[0].block_size, 1);
    assert_eq!(blocks.levels[0].blocks, n);
    assert_eq!(blocks.levels.last().unwrap().blocks, 16);
}

/// AR(1) series against the exact standard error: within 20%. Over 200 other seeds the
/// ratio for these four cases averages 0.993 to 1.004 with a scatter of 2.8% (rho = 0.5), 4.2%
/// (0.9), 5.8% (0.98) and 3.9% (-0.5), and 0 to 2 seeds in 200 fall outside 20%: the bound is
/// 3.5 to 7 standard deviations of the estimate.
#[test]
fn block_average_of_ar1_series() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    for &(rho, n) in &[
        (0.5, 1 << 15),
        (0.9, 1 << 16),
        (0.98, 1 << 17),
        (-0.5, 1 << 14),
    ] {
        let series = ar1(rho, n, 10.0, &mut rng);
        let blocks = series.block_average().unwrap();
        let exact = ar1_standard_error(rho, n);
        let ratio = blocks.standard_error / exact;
        eprintln!(
            "AR(1) rho = {rho}, N = {n}: SE / exact = {ratio:.4}, block size {}, naive / exact \
             = {:.3}, max over levels / exact = {:.3}",
            blocks.levels[blocks.level].block_size,
            blocks.levels[0].standard_error / exact,
            blocks.max_standard_error() / exact
        );
        assert!((ratio - 1.0).abs() < 0.2, "rho = {rho}: ratio {ratio}");
        assert!((blocks.mean - 10.0).abs() < 5.0 * exact);
    }
}

/// What a statistical test relies on: `|mean - mu| < 2 SE` in about 95% of independent
/// series. For 200 AR(1) series (rho = 0.8, 4096 samples, ~450 correlation times each, SE
/// scatter 8%) the count is binomial, about 190 +- 3.1 if the SE is right; accept 180 to 198
/// (a 10% underestimate of the SE would give ~184, 20% ~172).
#[test]
fn block_average_coverage() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let (rho, n, series_count) = (0.8, 4096, 200);
    let mut covered = 0;
    for _ in 0..series_count {
        let series = ar1(rho, n, -1.0, &mut rng);
        let blocks = series.block_average().unwrap();
        if (blocks.mean + 1.0).abs() < 2.0 * blocks.standard_error {
            covered += 1;
        }
    }
    eprintln!("coverage of mean +- 2 SE: {covered} / {series_count}");
    assert!(covered >= 180, "covered {covered} of {series_count}");
    assert!(covered <= 198);
}

#[test]
fn block_average_errors() {
    let empty = TimeSeries::new();
    assert!(empty.is_empty());
    assert!(matches!(empty.mean(), Err(Error::Observable(_))));
    assert!(matches!(empty.standard_error(), Err(Error::Observable(_))));
    let short: TimeSeries = (0..63).map(f64::from).collect();
    assert_eq!(short.mean().unwrap(), 31.0);
    assert!(matches!(short.standard_error(), Err(Error::Observable(_))));
    let mut bad: TimeSeries = (0..100).map(f64::from).collect();
    bad.push(f64::NAN);
    assert!(matches!(bad.mean(), Err(Error::NotFinite { .. })));
    assert!(matches!(bad.standard_error(), Err(Error::NotFinite { .. })));
    // A random walk never decorrelates: refused, not given a too-small error.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut x = 0.0;
    let walk: TimeSeries = (0..4096)
        .map(|_| {
            let g: f64 = StandardNormal.sample(&mut rng);
            x += g;
            x
        })
        .collect();
    assert!(matches!(walk.standard_error(), Err(Error::Observable(_))));
    // So is an AR(1) series only ~8 correlation times long.
    let series = ar1(0.999, 1 << 14, 0.0, &mut rng);
    assert!(series.block_average().is_err());
}

// ---------------------------------------------------------------------------------------------
// The solvent's density around colloid centres and the effective radius.

/// The density profile of uniform independent solvent around centres is the bulk density in
/// every bin within its counting error, and equals the centre-solvent RDF times `N_s / V` (an
/// independent count, by cell list) exactly.
fn ideal_density_profile<S: Space>(edge: f64, density: f64, r_max: f64) {
    let b = PeriodicBox::<S>::cubic(edge).unwrap();
    let mut profile = SolventDensityProfile::new(&b, r_max, 0.1).unwrap();
    let mut rdf = RadialDistribution::new(&b, r_max, 0.1)
        .unwrap()
        .around_colloids(ColloidPair::CentreSolvent);
    let mut solvent = 0;
    // One centre per sample and fresh positions: the bin counts are binomial, their variance
    // below the Poisson error's.
    for seed in 0..40 {
        let set = ParticleSet::random_fluid(&b, density, 1.0, 7000 + seed).unwrap();
        let (c, s) = set.positions.split_at(1);
        profile.sample_positions(c, s).unwrap();
        rdf.sample_colloid_positions(c, s).unwrap();
        solvent = s.len();
    }
    let bulk = solvent as f64 / b.volume();
    let (n, errors) = (
        profile.density().unwrap(),
        profile.density_errors().unwrap(),
    );
    let mut chi2 = 0.0;
    for (k, (&n, &e)) in n.iter().zip(&errors).enumerate() {
        // The Poisson error of the expected count, bulk V_k per sample over 40 samples (the
        // measured error is that of the measured count, sqrt(h_k), in the same units).
        let inner = k as f64 * 0.1;
        let sigma = (bulk / (40.0 * S::shell_volume(inner, inner + 0.1))).sqrt();
        assert!((e * e - n * sigma * sigma / bulk).abs() <= 1e-9 * sigma * sigma);
        let z = (n - bulk) / sigma;
        assert!(
            z.abs() < 5.0,
            "{}D bin {k}: n = {n}, bulk {bulk}, error {sigma}",
            S::DIM
        );
        chi2 += z * z;
    }
    // chi^2 over B bins has mean B and standard deviation sqrt(2 B) (less with binomial
    // counts): B + 5 sqrt(2 B) is 5 deviations above it.
    let bins = n.len() as f64;
    let bound = bins + 5.0 * (2.0 * bins).sqrt();
    assert!(chi2 < bound, "{}D: chi^2 = {chi2} over {bins} bins", S::DIM);
    for (n, g) in n.iter().zip(rdf.g().unwrap()) {
        assert!(
            (n - g * bulk).abs() <= 1e-12 * bulk,
            "{n} against {}",
            g * bulk
        );
    }
}

#[test]
fn density_profile_of_ideal_solvent_is_flat_2d() {
    ideal_density_profile::<D2>(10.0, 20.0, 4.0);
}

#[test]
fn density_profile_of_ideal_solvent_is_flat_3d() {
    ideal_density_profile::<D3>(6.0, 10.0, 3.0);
}

/// A step profile, no solvent within `radius` and the bulk density beyond, binned exactly:
/// its Gibbs radius is `radius` to round-off whatever the bins, its half-density radius within
/// a bin of it.
fn step_profile_radius<S: Space>() {
    let (dr, bulk) = (0.1, 7.0);
    for radius in [0.15, 0.3, 1.0, 1.234, 2.95] {
        let density: Vec<f64> = (0..40)
            .map(|k| {
                let (inner, outer) = (k as f64 * dr, (k + 1) as f64 * dr);
                let full = S::shell_volume(inner, outer);
                bulk * S::shell_volume(inner.max(radius).min(outer), outer) / full
            })
            .collect();
        let r = EffectiveRadius::from_profile::<S>(&density, dr, 3.0).unwrap();
        assert!((r.bulk_density - bulk).abs() < 1e-12 * bulk);
        assert!(
            (r.gibbs - radius).abs() < 1e-12,
            "{}D {radius}: {r:?}",
            S::DIM
        );
        assert!(
            r.half_density.is_some_and(|h| (h - radius).abs() <= dr),
            "{}D {radius}: {r:?}",
            S::DIM
        );
    }
}

#[test]
fn step_profile_gives_its_radius_2d() {
    step_profile_radius::<D2>();
}

#[test]
fn step_profile_gives_its_radius_3d() {
    step_profile_radius::<D3>();
}

#[test]
fn density_profile_follows_the_sheared_box() {
    // Lees-Edwards: crossing y = 0 downwards shifts x by -offset, so a solvent particle at
    // (x + offset, L - 0.3) is 0.5 below a centre at (x, 0.2).
    let mut b = PeriodicBox::<D2>::cubic(10.0)
        .unwrap()
        .with_shear_rate(0.3)
        .unwrap();
    b.advance_shear(1.0);
    let offset = b.shear_offset();
    assert!(offset.abs() > 1.0, "{offset}");
    let mut profile = SolventDensityProfile::new(&b, 1.0, 0.1).unwrap();
    let centre = glam::DVec2::new(3.0, 0.2);
    let solvent = b.wrap(glam::DVec2::new(3.0 + offset, 9.7));
    profile.sample_positions(&[centre], &[solvent]).unwrap();
    let n = profile.density().unwrap();
    assert!(
        n[5] > 0.0 && n.iter().filter(|&&n| n > 0.0).count() == 1,
        "{n:?}"
    );
}

#[test]
fn density_profile_errors() {
    let b = PeriodicBox::<D2>::cubic(10.0).unwrap();
    for bad in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            SolventDensityProfile::new(&b, bad, 0.1),
            Err(Error::NotPositive {
                name: "profile r_max",
                ..
            })
        ));
    }
    assert!(matches!(
        SolventDensityProfile::new(&b, 5.5, 0.1),
        Err(Error::OutOfRange {
            name: "profile r_max",
            ..
        })
    ));
    assert!(matches!(
        SolventDensityProfile::new(&b, 2.0, 3.0),
        Err(Error::OutOfRange {
            name: "profile bin width dr",
            ..
        })
    ));
    let mut profile = SolventDensityProfile::new(&b, 4.0, 0.5).unwrap();
    assert!(matches!(profile.density(), Err(Error::Observable(_))));
    let nan = glam::DVec2::new(f64::NAN, 1.0);
    assert!(matches!(
        profile.sample_positions(&[glam::DVec2::ONE], &[glam::DVec2::ONE, nan]),
        Err(Error::PositionOutsideBox { index: 2, .. })
    ));
    assert_eq!(profile.samples(), 0);
    // A flat profile has no exclusion zone to measure.
    let flat = [3.0; 8];
    assert!(matches!(
        EffectiveRadius::from_profile::<D2>(&flat, 0.5, 2.0),
        Err(Error::Observable(_))
    ));
    // The bulk must leave bins on both sides.
    let step = [0.0, 0.0, 3.0, 3.0];
    for bulk_from in [0.1, 2.0, 5.0] {
        assert!(matches!(
            EffectiveRadius::from_profile::<D2>(&step, 0.5, bulk_from),
            Err(Error::OutOfRange {
                name: "bulk_from",
                ..
            })
        ));
    }
    assert!(matches!(
        EffectiveRadius::from_profile::<D2>(&[0.0, 0.0, 0.0], 0.5, 1.0),
        Err(Error::NotPositive {
            name: "bulk density",
            ..
        })
    ));
}

/// Batch means (`TimeSeries::batch_means`) of an AR(1) series `x' = rho x + sqrt(1 - rho^2) xi`
/// (unit variance, correlation time `(1 + rho) / (1 - rho)` samples): the error of the mean is
/// `sqrt((1 + rho) / (1 - rho) / N)`, which the naive `1 / sqrt(N)` misses by 4.4 at
/// `rho = 0.9`. With 16 batches the estimate has 15 degrees of freedom, a relative scatter of
/// `1 / sqrt(30) = 0.18`: within 3 of them (fixed seeds), for uncorrelated and correlated
/// samples alike. Fewer than two batches, or none, are refused.
#[test]
fn batch_means_give_the_error_of_a_correlated_mean() {
    let samples = 32_000;
    for (rho, seed) in [(0.0, 1), (0.9, 2)] {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut x: f64 = StandardNormal.sample(&mut rng);
        let series: TimeSeries = (0..samples)
            .map(|_| {
                let xi: f64 = StandardNormal.sample(&mut rng);
                x = rho * x + (1.0 - rho * rho).sqrt() * xi;
                x
            })
            .collect();
        let measured = series.batch_means(16).expect("batch means");
        let expected = ((1.0 + rho) / (1.0 - rho) / samples as f64).sqrt();
        let ratio = measured.standard_error / expected;
        assert!(
            (ratio - 1.0).abs() < 3.0 / 30f64.sqrt(),
            "rho {rho}: {ratio}"
        );
        assert!(
            measured.value.abs() < 4.0 * expected,
            "rho {rho}: {measured:?}"
        );
    }
    let short: TimeSeries = [1.0, 2.0, 3.0].into_iter().collect();
    assert!(matches!(
        short.batch_means(0),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(short.batch_means(1), Err(Error::Observable(_))));
    assert!(short.batch_means(3).is_ok());
}
