//! Tests of `dpd::rheology` against independent oracles: hand-computed values, the limits of
//! eq 40, a Monte Carlo of the error propagation and synthetic data with known noise for the
//! fits. Every statistical test uses a fixed seed and a tolerance derived from the expected
//! error, stated where it is used. Run with `--nocapture` to see the measured numbers.

use dpd::Error;
use dpd::error::FitError;
use dpd::observe::Measured;
use dpd::rheology::{
    INTRINSIC_VISCOSITY_DISC, INTRINSIC_VISCOSITY_SPHERE, KriegerDoughertyFit, ViscosityPoint,
    einstein_relative_viscosity, fit_krieger_dougherty, fit_max_packing, intrinsic_viscosity,
    krieger_dougherty, relative_viscosity,
};
use dpd::rheology::{
    RadiusPoint, SlipFit, dilute_intrinsic_viscosity, einstein_with_slip,
    extrapolate_intrinsic_viscosity, fit_huggins, fit_slip_intrinsic_viscosity,
    measured_intrinsic_viscosity, particle_reynolds_number,
};
use dpd::space::{D2, D3};
use rand::SeedableRng;
use rand::distr::Distribution;
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

#[test]
fn krieger_dougherty_against_hand_computed_values() {
    // phi = 0.3, phi_m = 0.91, [eta] = 2:
    //   1 - 0.3 / 0.91 = 0.61 / 0.91 = 0.670329670...
    //   ln(0.670329670) = -0.399985642...
    //   exponent -phi_m [eta] = -1.82, so ln eta_r = 1.82 * 0.399985642 = 0.727973869...
    //   eta_r = exp(0.727973869) = 2.070880479...
    let kd = krieger_dougherty(0.3, 0.91, 2.0).unwrap();
    assert!((kd - 2.070_880_479).abs() < 1e-8, "{kd}");
    // phi = 0.5, phi_m = 1, [eta] = 2: (1 - 0.5)^(-2) = 4 exactly.
    assert!((krieger_dougherty(0.5, 1.0, 2.0).unwrap() - 4.0).abs() < 1e-14);
    // phi = 0.38, phi_m = 0.76, [eta] = 2.5: (1/2)^(-1.9) = 2^1.9 = 3.732131966...
    let kd = krieger_dougherty(0.38, 0.76, 2.5).unwrap();
    assert!((kd - 3.732_131_966).abs() < 1e-8, "{kd}");
    assert_eq!(krieger_dougherty(0.0, 0.76, 2.0).unwrap(), 1.0);
}

#[test]
fn einstein_against_hand_computed_values() {
    assert_eq!(intrinsic_viscosity::<D2>(), INTRINSIC_VISCOSITY_DISC);
    assert_eq!(intrinsic_viscosity::<D3>(), INTRINSIC_VISCOSITY_SPHERE);
    assert_eq!(INTRINSIC_VISCOSITY_DISC, 2.0);
    assert_eq!(INTRINSIC_VISCOSITY_SPHERE, 2.5);
    // 1 + 2 * 0.3 = 1.6; 1 + 2.5 * 0.04 = 1.1.
    assert!((einstein_relative_viscosity(0.3, 2.0).unwrap() - 1.6).abs() < 1e-15);
    assert!((einstein_relative_viscosity(0.04, 2.5).unwrap() - 1.1).abs() < 1e-15);
    assert_eq!(einstein_relative_viscosity(0.0, 2.5).unwrap(), 1.0);
}

#[test]
fn krieger_dougherty_tends_to_einstein_in_the_dilute_limit() {
    // ln eta_r = -phi_m [eta] ln(1 - x), x = phi / phi_m, = [eta] phi (1 + x / 2 + ...), so
    // eta_r = 1 + [eta] phi + c2 phi^2 + O(phi^3) with c2 = [eta]^2 / 2 + [eta] / (2 phi_m).
    // Hence (KD - Einstein) / phi^2 -> c2 with a relative error O(phi).
    for (phi_m, e) in [(0.91, 2.0), (0.76, 2.0), (0.64, 2.5)] {
        let c2 = e * e / 2.0 + e / (2.0 * phi_m);
        for phi in [1e-2, 1e-3, 1e-4] {
            let kd = krieger_dougherty(phi, phi_m, e).unwrap();
            let einstein = einstein_relative_viscosity(phi, e).unwrap();
            let ratio = (kd - einstein) / (phi * phi);
            // O(phi) term: its coefficient is below 10 c2 for these parameters; rounding of
            // kd - einstein is ~ 1e-16 / phi^2 relative to c2 (1e-8 at phi = 1e-4).
            let tolerance = 10.0 * phi + 1e-15 / (phi * phi);
            eprintln!("phi_m {phi_m} [eta] {e} phi {phi:e}: (KD - E)/phi^2 = {ratio} vs c2 {c2}");
            assert!((ratio / c2 - 1.0).abs() < tolerance, "{ratio} vs {c2}");
        }
    }
}

#[test]
fn krieger_dougherty_diverges_at_max_packing() {
    // At phi = phi_m (1 - delta), eta_r = delta^(-phi_m [eta]): ln eta_r / ln(1 / delta) is
    // phi_m [eta] exactly, and eta_r grows without bound as delta -> 0.
    let (phi_m, e) = (0.91, 2.0);
    let mut previous = 0.0;
    for delta in [1e-1, 1e-3, 1e-6, 1e-9] {
        let kd = krieger_dougherty(phi_m * (1.0 - delta), phi_m, e).unwrap();
        let exponent = kd.ln() / (1.0 / delta).ln();
        eprintln!("delta {delta:e}: eta_r = {kd:e}, exponent {exponent}");
        // phi_m (1 - delta) is rounded: a relative error 1e-16 / delta in delta.
        assert!((exponent - phi_m * e).abs() < 1e-6, "{exponent}");
        assert!(kd > previous);
        previous = kd;
    }
    assert!(previous > 1e16);
}

#[test]
fn propagated_error_of_the_ratio_matches_a_monte_carlo() {
    // Independent Gaussians a ~ N(6, 0.06), b ~ N(4, 0.04): 1% relative errors each.
    let (a, b) = (
        Measured::new(6.0, 0.06).unwrap(),
        Measured::new(4.0, 0.04).unwrap(),
    );
    let r = relative_viscosity(a, b).unwrap();
    // By hand: r = 1.5, s_r = 1.5 sqrt(0.01^2 + 0.01^2) = 0.021213203...
    assert!((r.value - 1.5).abs() < 1e-15);
    assert!((r.standard_error - 0.021_213_203_4).abs() < 1e-10);
    let n = 1_000_000;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(20_240_601);
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..n {
        let za: f64 = StandardNormal.sample(&mut rng);
        let zb: f64 = StandardNormal.sample(&mut rng);
        let ratio = (a.value + a.standard_error * za) / (b.value + b.standard_error * zb);
        sum += ratio;
        sum2 += ratio * ratio;
    }
    let mean = sum / n as f64;
    let sd = ((sum2 - sum * mean) / (n - 1) as f64).sqrt();
    // The standard deviation of a Gaussian-like sample of n has a relative standard error
    // 1 / sqrt(2 (n - 1)) = 7.1e-4; the second-order terms that first-order propagation
    // leaves out are ~ 1e-4 relative. Tolerance: 4 of the Monte Carlo's errors.
    let sd_tolerance = 4.0 / (2.0 * (n - 1) as f64).sqrt();
    // The mean: E[a / b] = r (1 + (s_b / b)^2) + O(1e-8) (second order), with the Monte
    // Carlo's standard error sd / sqrt(n) = 2.1e-5; the bias, 1.5e-4, is resolved.
    let expected_mean = r.value * (1.0 + b.relative_error().powi(2));
    let mean_tolerance = 4.0 * sd / (n as f64).sqrt();
    eprintln!(
        "ratio: propagated s = {}, Monte Carlo s = {sd} (relative difference {:.2e}, tolerance \
         {sd_tolerance:.2e}); mean {mean} vs second order {expected_mean} (difference {:.2e}, \
         tolerance {mean_tolerance:.2e})",
        r.standard_error,
        sd / r.standard_error - 1.0,
        mean - expected_mean
    );
    assert!((sd / r.standard_error - 1.0).abs() < sd_tolerance);
    assert!((mean - expected_mean).abs() < mean_tolerance);
}

/// The volume fractions of the synthetic data, 0.05, 0.10, ..., 0.60.
fn volume_fractions() -> Vec<f64> {
    (1..=12).map(|i| 0.05 * i as f64).collect()
}

/// The relative noise of the synthetic data: sigma_i = 2% of the true eta_r(phi_i).
const NOISE: f64 = 0.02;

/// Krieger-Dougherty points with Gaussian noise of known sigma (none for `seed = None`).
fn synthetic(phi_m: f64, intrinsic: f64, seed: Option<u64>) -> Vec<ViscosityPoint> {
    let mut rng = seed.map(Xoshiro256PlusPlus::seed_from_u64);
    volume_fractions()
        .into_iter()
        .map(|phi| {
            let truth = krieger_dougherty(phi, phi_m, intrinsic).unwrap();
            let sigma = NOISE * truth;
            let z: f64 = rng.as_mut().map_or(0.0, |r| StandardNormal.sample(r));
            ViscosityPoint::new(
                phi,
                Measured {
                    value: truth + sigma * z,
                    standard_error: sigma,
                },
            )
        })
        .collect()
}

#[test]
fn noise_free_data_are_recovered() {
    for phi_m in [0.76, 0.91] {
        let points = synthetic(phi_m, 2.0, None);
        let one = fit_max_packing(&points, 2.0).unwrap();
        let two = fit_krieger_dougherty(&points).unwrap();
        eprintln!(
            "noise-free phi_m {phi_m}: one-parameter error {:.1e}, two-parameter errors \
             {:.1e} {:.1e}",
            one.max_packing.value - phi_m,
            two.max_packing.value - phi_m,
            two.intrinsic_viscosity.value - 2.0
        );
        assert!((one.max_packing.value - phi_m).abs() < 1e-9);
        assert_eq!(one.intrinsic_viscosity.value, 2.0);
        assert_eq!(one.intrinsic_viscosity.standard_error, 0.0);
        assert_eq!(one.degrees_of_freedom, 11);
        assert!(one.chi_square < 1e-12);
        assert!((two.max_packing.value - phi_m).abs() < 1e-9);
        assert!((two.intrinsic_viscosity.value - 2.0).abs() < 1e-9);
        assert_eq!(two.degrees_of_freedom, 10);
        assert!(two.chi_square < 1e-12);
        assert!(two.correlation > 0.0 && two.correlation < 1.0);
    }
    // Spheres, a different [eta].
    let points = synthetic(0.64, 2.5, None);
    let two = fit_krieger_dougherty(&points).unwrap();
    assert!((two.max_packing.value - 0.64).abs() < 1e-9);
    assert!((two.intrinsic_viscosity.value - 2.5).abs() < 1e-9);
}

/// Summary of many fits: mean and standard deviation of the estimates, mean reported error.
struct Spread {
    mean: f64,
    sd: f64,
    reported: f64,
}

fn spread(values: &[f64], errors: &[f64]) -> Spread {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    Spread {
        mean,
        sd,
        reported: errors.iter().sum::<f64>() / n,
    }
}

/// Checks a parameter over `fits`: the standard deviation of the estimates agrees with the
/// mean reported standard error within 4 standard errors of a standard deviation from
/// `n` samples (`1 / sqrt(2 (n - 1))` relative, 5.0% for n = 200: tolerance 20%), and the mean
/// estimate with the truth within 4 standard errors of a mean (`sd / sqrt(n)`).
fn check_spread(name: &str, truth: f64, values: &[f64], errors: &[f64]) {
    let s = spread(values, errors);
    let n = values.len() as f64;
    let sd_tolerance = 4.0 / (2.0 * (n - 1.0)).sqrt();
    let mean_tolerance = 4.0 * s.sd / n.sqrt();
    eprintln!(
        "{name} (truth {truth}): mean {:.5} (bias {:+.2e}, tolerance {mean_tolerance:.1e}), \
         spread {:.5}, mean reported error {:.5}, ratio {:.3} (tolerance 1 +- {sd_tolerance:.3})",
        s.mean,
        s.mean - truth,
        s.sd,
        s.reported,
        s.sd / s.reported
    );
    assert!((s.sd / s.reported - 1.0).abs() < sd_tolerance, "{name}");
    assert!((s.mean - truth).abs() < mean_tolerance, "{name}");
}

/// Fits `SEEDS` noisy copies of `exact` (each `[eta]` moved by its own standard error times a
/// standard normal draw) with `fit`, and checks that the limits and slip lengths scatter about
/// `limit` and `slip` as the fits' reported errors say (check_spread).
fn check_radius_fit_spread(
    name: &str,
    seed: u64,
    exact: &[RadiusPoint],
    fit: impl Fn(&[RadiusPoint]) -> SlipFit,
    (limit, slip): (f64, f64),
) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let (mut l, mut sl, mut b, mut sb) = (vec![], vec![], vec![], vec![]);
    for _ in 0..SEEDS {
        let noisy: Vec<RadiusPoint> = exact
            .iter()
            .map(|p| {
                let z: f64 = StandardNormal.sample(&mut rng);
                let e = p.intrinsic_viscosity;
                RadiusPoint {
                    radius: p.radius,
                    intrinsic_viscosity: Measured::new(
                        e.value + e.standard_error * z,
                        e.standard_error,
                    )
                    .unwrap(),
                }
            })
            .collect();
        let f = fit(&noisy);
        l.push(f.limit.value);
        sl.push(f.limit.standard_error);
        b.push(f.slip_length.value);
        sb.push(f.slip_length.standard_error);
    }
    check_spread(&format!("{name} limit"), limit, &l, &sl);
    check_spread(&format!("{name} slip length"), slip, &b, &sb);
}

/// Checks that the mean `chi^2` over the fits is `dof` within 4 standard errors of the mean of
/// a chi-square variable (variance `2 dof`).
fn check_chi_square(name: &str, fits: &[KriegerDoughertyFit]) {
    let n = fits.len() as f64;
    let dof = fits[0].degrees_of_freedom as f64;
    let mean = fits.iter().map(|f| f.chi_square).sum::<f64>() / n;
    let tolerance = 4.0 * (2.0 * dof / n).sqrt();
    eprintln!("{name}: mean chi^2 {mean:.3} for dof {dof} (tolerance {tolerance:.3})");
    assert!((mean - dof).abs() < tolerance, "{name}");
}

const SEEDS: u64 = 200;

#[test]
fn one_parameter_fit_of_noisy_data() {
    for phi_m in [0.76, 0.91] {
        // Each of the first 10 seeds: within 3 standard errors (a Gaussian leaves that
        // interval with probability 0.27%; with these fixed seeds none does).
        let fits: Vec<KriegerDoughertyFit> = (0..SEEDS)
            .map(|seed| fit_max_packing(&synthetic(phi_m, 2.0, Some(seed)), 2.0).unwrap())
            .collect();
        for (seed, fit) in fits.iter().take(10).enumerate() {
            let m = fit.max_packing;
            let pull = (m.value - phi_m) / m.standard_error;
            eprintln!(
                "phi_m {phi_m}, seed {seed}: {:.5} +- {:.5} (pull {pull:+.2}), chi^2/dof {:.2}",
                m.value,
                m.standard_error,
                fit.reduced_chi_square()
            );
            assert!(pull.abs() < 3.0, "seed {seed}: pull {pull}");
        }
        let values: Vec<f64> = fits.iter().map(|f| f.max_packing.value).collect();
        let errors: Vec<f64> = fits.iter().map(|f| f.max_packing.standard_error).collect();
        check_spread(
            &format!("one-parameter phi_m, {SEEDS} seeds"),
            phi_m,
            &values,
            &errors,
        );
        check_chi_square(&format!("one-parameter phi_m = {phi_m}"), &fits);
    }
}

#[test]
fn two_parameter_fit_of_noisy_data() {
    for phi_m in [0.76, 0.91] {
        let fits: Vec<KriegerDoughertyFit> = (0..SEEDS)
            .map(|seed| fit_krieger_dougherty(&synthetic(phi_m, 2.0, Some(1000 + seed))).unwrap())
            .collect();
        for (seed, fit) in fits.iter().take(10).enumerate() {
            let (m, e) = (fit.max_packing, fit.intrinsic_viscosity);
            let pull_m = (m.value - phi_m) / m.standard_error;
            let pull_e = (e.value - 2.0) / e.standard_error;
            eprintln!(
                "phi_m {phi_m}, seed {}: phi_m {:.4} +- {:.4} (pull {pull_m:+.2}), [eta] {:.4} \
                 +- {:.4} (pull {pull_e:+.2}), correlation {:.3}, chi^2/dof {:.2}",
                1000 + seed,
                m.value,
                m.standard_error,
                e.value,
                e.standard_error,
                fit.correlation,
                fit.reduced_chi_square()
            );
            assert!(pull_m.abs() < 3.0 && pull_e.abs() < 3.0);
        }
        let name = format!("two-parameter, {SEEDS} seeds");
        let pick = |f: fn(&KriegerDoughertyFit) -> Measured| {
            let v: Vec<f64> = fits.iter().map(|x| f(x).value).collect();
            let s: Vec<f64> = fits.iter().map(|x| f(x).standard_error).collect();
            (v, s)
        };
        let (v, s) = pick(|f| f.max_packing);
        check_spread(&format!("{name}: phi_m"), phi_m, &v, &s);
        let (v, s) = pick(|f| f.intrinsic_viscosity);
        check_spread(&format!("{name}: [eta]"), 2.0, &v, &s);
        check_chi_square(&format!("two-parameter phi_m = {phi_m}"), &fits);
    }
}

#[test]
fn invalid_inputs_are_typed_errors() {
    // Krieger-Dougherty and Einstein.
    for (phi, phi_m, e) in [(-0.1, 0.91, 2.0), (0.91, 0.91, 2.0), (0.95, 0.91, 2.0)] {
        assert!(matches!(
            krieger_dougherty(phi, phi_m, e),
            Err(Error::OutOfRange { .. })
        ));
    }
    assert!(matches!(
        krieger_dougherty(f64::NAN, 0.91, 2.0),
        Err(Error::OutOfRange { .. })
    ));
    for phi_m in [0.0, -0.5, 1.01, f64::NAN] {
        assert!(matches!(
            krieger_dougherty(0.1, phi_m, 2.0),
            Err(Error::OutOfRange { .. })
        ));
    }
    for e in [0.0, -2.0, f64::INFINITY] {
        assert!(matches!(
            krieger_dougherty(0.1, 0.91, e),
            Err(Error::NotPositive { .. })
        ));
        assert!(matches!(
            einstein_relative_viscosity(0.1, e),
            Err(Error::NotPositive { .. })
        ));
    }
    assert!(matches!(
        krieger_dougherty(0.91 * (1.0 - 1e-15), 0.91, 1e3),
        Err(Error::NotRepresentable { .. })
    ));
    assert!(einstein_relative_viscosity(1.5, 2.0).is_err());
    assert!(einstein_relative_viscosity(-0.1, 2.0).is_err());
    // Relative viscosity.
    let ok = Measured::new(4.0, 0.1).unwrap();
    assert!(matches!(
        relative_viscosity(
            Measured {
                value: 0.0,
                standard_error: 0.1
            },
            ok
        ),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        relative_viscosity(
            ok,
            Measured {
                value: -1.0,
                standard_error: 0.1
            }
        ),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        relative_viscosity(
            ok,
            Measured {
                value: 1.0,
                standard_error: f64::NAN
            }
        ),
        Err(Error::OutOfRange { .. })
    ));
    assert!(matches!(
        Measured::new(f64::INFINITY, 0.1),
        Err(Error::NotFinite { .. })
    ));
    // Fits.
    let good = synthetic(0.91, 2.0, None);
    let too_few =
        |points, parameters| Err(Error::Fit(FitError::TooFewPoints { points, parameters }));
    assert_eq!(fit_max_packing(&good[..1], 2.0), too_few(1, 1));
    assert_eq!(fit_max_packing(&[], 2.0), too_few(0, 1));
    assert_eq!(fit_krieger_dougherty(&good[..2]), too_few(2, 2));
    // The dense points determine phi_m; two dilute ones (phi = 0.05, 0.1) would not.
    assert!(fit_max_packing(&good[10..], 2.0).is_ok());
    let dilute = fit_max_packing(&good[..2], 2.0);
    assert!(
        matches!(dilute, Err(Error::Fit(FitError::Undetermined { .. }))),
        "{dilute:?}"
    );
    assert!(fit_krieger_dougherty(&good[9..]).is_ok());
    assert!(matches!(
        fit_max_packing(&good, 0.0),
        Err(Error::NotPositive { .. })
    ));
    let with = |i: usize, f: &dyn Fn(&mut ViscosityPoint)| {
        let mut p = good.clone();
        f(&mut p[i]);
        p
    };
    let cases: [(Vec<ViscosityPoint>, &str); 6] = [
        (with(3, &|p| p.volume_fraction = f64::NAN), "NotFinite"),
        (
            with(3, &|p| p.relative_viscosity.value = f64::INFINITY),
            "NotFinite",
        ),
        (
            with(3, &|p| p.relative_viscosity.standard_error = 0.0),
            "NotPositive",
        ),
        (
            with(3, &|p| p.relative_viscosity.standard_error = -0.1),
            "NotPositive",
        ),
        (with(3, &|p| p.volume_fraction = 1.0), "OutOfRange"),
        (with(3, &|p| p.volume_fraction = -0.1), "OutOfRange"),
    ];
    for (points, kind) in cases {
        for result in [
            fit_max_packing(&points, 2.0),
            fit_krieger_dougherty(&points),
        ] {
            let err = result.unwrap_err();
            assert!(
                format!("{err:?}").starts_with(kind),
                "{err:?} is not {kind}"
            );
        }
    }
    // Every point at phi = 0: nothing to fit.
    let zeros = vec![
        ViscosityPoint::new(
            0.0,
            Measured {
                value: 1.0,
                standard_error: 0.01
            }
        );
        4
    ];
    assert_eq!(
        fit_max_packing(&zeros, 2.0),
        Err(Error::Fit(FitError::AllAtZero))
    );
    // Data below every Krieger-Dougherty curve with phi_m <= 1: the best phi_m would be
    // beyond 1, so there is no minimum inside (max phi, 1].
    let flat: Vec<ViscosityPoint> = volume_fractions()
        .into_iter()
        .map(|phi| {
            ViscosityPoint::new(
                phi,
                Measured {
                    value: 1.0,
                    standard_error: 0.01,
                },
            )
        })
        .collect();
    let err = fit_max_packing(&flat, 2.0).unwrap_err();
    eprintln!("flat data: {err}");
    assert!(
        matches!(err, Error::Fit(FitError::NoMinimumInside { .. })),
        "{err:?}"
    );
    // Two parameters: [eta] -> 0 fits them, and phi_m is then not determined.
    let err = fit_krieger_dougherty(&flat).unwrap_err();
    eprintln!("flat data, two parameters: {err}");
    assert!(
        matches!(err, Error::Fit(FitError::Undetermined { .. })),
        "{err:?}"
    );
}

#[test]
fn intrinsic_viscosity_error_matches_a_monte_carlo() {
    // eta_r = 1.1 +- 0.01 and phi = 0.05 +- 0.0005 (1%): [eta] = 2 with the propagated error
    // sqrt(0.2^2 + 0.02^2) = 0.201. The spread of 40 000 draws is known to 1/sqrt(2 n) =
    // 0.35%; the omitted second order (s_phi / phi)^2 = 1e-4 is far below: tolerance 2%.
    let eta = measured_intrinsic_viscosity(
        Measured::new(1.1, 0.01).unwrap(),
        Measured::new(0.05, 0.0005).unwrap(),
    )
    .unwrap();
    assert!((eta.value - 2.0).abs() < 1e-12);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let n = 40_000;
    let draws: Vec<f64> = (0..n)
        .map(|_| {
            let a: f64 = StandardNormal.sample(&mut rng);
            let b: f64 = StandardNormal.sample(&mut rng);
            (1.1 + 0.01 * a - 1.0) / (0.05 + 0.0005 * b)
        })
        .collect();
    let s = spread(&draws, &vec![eta.standard_error; n]);
    eprintln!(
        "[eta] Monte Carlo spread {:.5} against {:.5}",
        s.sd, s.reported
    );
    assert!((s.sd / s.reported - 1.0).abs() < 0.02);
    assert!(
        measured_intrinsic_viscosity(
            Measured::new(1.1, 0.01).unwrap(),
            Measured::new(0.0, 0.0).unwrap()
        )
        .is_err()
    );
}

#[test]
fn particle_reynolds_number_is_rho_gamma_r2_over_eta() {
    assert_eq!(
        particle_reynolds_number(3.0, 0.1, 2.0, 1.2).unwrap(),
        3.0 * 0.1 * 4.0 / 1.2
    );
    // Only the magnitude of the shear rate counts.
    assert_eq!(
        particle_reynolds_number(3.0, -0.1, 2.0, 1.2).unwrap(),
        3.0 * 0.1 * 4.0 / 1.2
    );
    assert!(matches!(
        particle_reynolds_number(3.0, 0.1, 0.0, 1.2),
        Err(Error::NotPositive { .. })
    ));
}

#[test]
fn the_inverse_radius_extrapolation_meets_the_slip_form_to_second_order() {
    // Oracle: the full slip form with b / R_min = 0.02 (2D) differs from its first order by
    // 8 (b / R)^2 = 0.3% at most, so the line through exact data of the full form gives the
    // limit and b to that order (the limit within twice that); with errors the fit's reported errors match the spread of
    // noisy repeats (check_spread), as for the other fits.
    let radii = [5.0, 7.5, 10.0, 15.0];
    let exact: Vec<RadiusPoint> = radii
        .iter()
        .map(|&r| RadiusPoint {
            radius: r,
            intrinsic_viscosity: Measured::new(einstein_with_slip::<D2>(r, 0.1).unwrap(), 0.05)
                .unwrap(),
        })
        .collect();
    let fit = extrapolate_intrinsic_viscosity::<D2>(&exact).unwrap();
    assert!(
        (fit.limit.value - 2.0).abs() < 2.0 * 8.0 * 0.02f64.powi(2),
        "{fit:?}"
    );
    // The line's slope through the neglected 8 L b^2 / R^2 is off by about
    // 8 L b^2 (1 / R_min + 1 / R_max), so b by 8 b^2 (1 / R_min + 1 / R_max) / d = 0.011.
    assert!((fit.slip_length.value - 0.1).abs() < 2.0 * 0.011, "{fit:?}");
    assert_eq!(fit.degrees_of_freedom, 2);
    let line: Vec<RadiusPoint> = radii
        .iter()
        .map(|&r| RadiusPoint {
            radius: r,
            intrinsic_viscosity: Measured::new(2.0 * (1.0 - 0.2 / r), 0.01).unwrap(),
        })
        .collect();
    check_radius_fit_spread(
        "extrapolation",
        11,
        &line,
        |p| extrapolate_intrinsic_viscosity::<D2>(p).unwrap(),
        (2.0, 0.1),
    );
    assert!(matches!(
        extrapolate_intrinsic_viscosity::<D2>(&exact[..2]),
        Err(Error::Fit(FitError::TooFewPoints { .. }))
    ));
    let same: Vec<RadiusPoint> = exact
        .iter()
        .map(|p| RadiusPoint { radius: 5.0, ..*p })
        .collect();
    assert!(matches!(
        extrapolate_intrinsic_viscosity::<D2>(&same),
        Err(Error::Fit(FitError::Singular))
    ));
}

#[test]
fn the_dilute_intrinsic_viscosity_inverts_huggins_law() {
    // Oracle: Huggins' law forward, [eta]_phi = [eta] + k_H [eta]^2 phi, then solved back;
    // the errors against central differences of the solution.
    for (eta, k, phi) in [
        (2.0, 0.8, 0.07),
        (2.5, 5.2, 0.15),
        (1.2, -0.5, 0.1),
        (3.0, 0.0, 0.3),
    ] {
        let at_phi = |eta: f64, k: f64| eta + k * eta * eta * phi;
        let solve = |m: f64, k: f64| {
            dilute_intrinsic_viscosity(
                Measured::new(m, 0.1).unwrap(),
                phi,
                Measured::new(k, 0.3).unwrap(),
            )
            .unwrap()
        };
        let m = at_phi(eta, k);
        let dilute = solve(m, k);
        assert!(
            (dilute.value - eta).abs() < 1e-12,
            "{eta} {k} {phi}: {dilute:?}"
        );
        let h = 1e-6;
        let by_m = (solve(m + h, k).value - solve(m - h, k).value) / (2.0 * h);
        let by_k = (solve(m, k + h).value - solve(m, k - h).value) / (2.0 * h);
        let expected = (0.1 * by_m).hypot(0.3 * by_k);
        assert!(
            (dilute.standard_error - expected).abs() < 1e-7,
            "{dilute:?} {expected}"
        );
    }
    // No real root: k_H phi [eta]_phi below -1/4.
    assert!(matches!(
        dilute_intrinsic_viscosity(
            Measured::new(2.0, 0.1).unwrap(),
            0.5,
            Measured::new(-1.0, 0.1).unwrap()
        ),
        Err(Error::OutOfRange { .. })
    ));
    assert!(matches!(
        dilute_intrinsic_viscosity(
            Measured::new(2.0, 0.1).unwrap(),
            0.0,
            Measured::new(1.0, 0.1).unwrap()
        ),
        Err(Error::OutOfRange { .. })
    ));
}

#[test]
fn huggins_fit_recovers_its_coefficients() {
    // Exact data: the normal equations are solved exactly.
    let exact: Vec<ViscosityPoint> = [0.02, 0.05, 0.08, 0.11, 0.15]
        .iter()
        .map(|&phi: &f64| {
            let eta = 1.0 + 2.5 * phi + 0.7 * 6.25 * phi * phi;
            ViscosityPoint::new(phi, Measured::new(eta, 0.005).unwrap())
        })
        .collect();
    let fit = fit_huggins(&exact).unwrap();
    assert!((fit.intrinsic_viscosity.value - 2.5).abs() < 1e-10);
    assert!((fit.huggins_coefficient.value - 0.7).abs() < 1e-8);
    assert!(fit.chi_square < 1e-18);
    // Noisy data (0.2% of eta_r): the estimates scatter as their reported errors say, within the
    // tolerances of check_spread; k_H's error is first order in a ratio, tested the same way.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let (mut e, mut se, mut k, mut sk) = (vec![], vec![], vec![], vec![]);
    for _ in 0..SEEDS {
        let noisy: Vec<ViscosityPoint> = exact
            .iter()
            .map(|p| {
                let z: f64 = StandardNormal.sample(&mut rng);
                let sigma = 0.002 * p.relative_viscosity.value;
                ViscosityPoint::new(
                    p.volume_fraction,
                    Measured::new(p.relative_viscosity.value + sigma * z, sigma).unwrap(),
                )
            })
            .collect();
        let f = fit_huggins(&noisy).unwrap();
        e.push(f.intrinsic_viscosity.value);
        se.push(f.intrinsic_viscosity.standard_error);
        k.push(f.huggins_coefficient.value);
        sk.push(f.huggins_coefficient.standard_error);
    }
    check_spread("Huggins [eta]", 2.5, &e, &se);
    check_spread("Huggins k_H", 0.7, &k, &sk);
    assert!(fit_huggins(&exact[..2]).is_err());
}

#[test]
fn einstein_with_slip_has_the_no_slip_and_bubble_limits() {
    for r in [1.0, 2.5, 6.0] {
        assert_eq!(
            einstein_with_slip::<D2>(r, 0.0).unwrap(),
            INTRINSIC_VISCOSITY_DISC
        );
        assert_eq!(
            einstein_with_slip::<D3>(r, 0.0).unwrap(),
            INTRINSIC_VISCOSITY_SPHERE
        );
        // Full slip: the bubble (Taylor's drop of zero viscosity ratio in 3D), 1 in both.
        assert!((einstein_with_slip::<D2>(r, 1e9).unwrap() - 1.0).abs() < 1e-8);
        assert!((einstein_with_slip::<D3>(r, 1e9).unwrap() - 1.0).abs() < 1e-8);
    }
    // First order in x = b / R: [eta]_E (1 - d x), from (1 + 2x) / (1 + (d + 2) x); the
    // second order, d (d + 2) x^2 [eta]_E, is below 4e-11 at x = 1e-6.
    let x = 1e-6;
    assert!((einstein_with_slip::<D2>(1.0, x).unwrap() - 2.0 * (1.0 - 2.0 * x)).abs() < 1e-10);
    assert!((einstein_with_slip::<D3>(1.0, x).unwrap() - 2.5 * (1.0 - 3.0 * x)).abs() < 1e-10);
    // It depends on b / R only, and falls monotonically.
    assert_eq!(
        einstein_with_slip::<D3>(2.0, 1.0).unwrap(),
        einstein_with_slip::<D3>(4.0, 2.0).unwrap()
    );
    assert!(
        einstein_with_slip::<D2>(3.0, 0.5).unwrap() > einstein_with_slip::<D2>(3.0, 0.6).unwrap()
    );
    assert!(einstein_with_slip::<D2>(3.0, -0.1).is_err());
}

fn slip_points<S: dpd::space::Space>(
    radii: &[f64],
    limit: f64,
    b: f64,
    error: f64,
) -> Vec<RadiusPoint> {
    radii
        .iter()
        .map(|&r| RadiusPoint {
            radius: r,
            intrinsic_viscosity: Measured::new(
                limit / intrinsic_viscosity::<S>() * einstein_with_slip::<S>(r, b).unwrap(),
                error,
            )
            .unwrap(),
        })
        .collect()
}

#[test]
fn slip_fit_recovers_limit_and_slip_length() {
    for (limit, b) in [(2.0, 0.8), (1.7, 0.0), (2.2, 3.0)] {
        let fit = fit_slip_intrinsic_viscosity::<D2>(&slip_points::<D2>(
            &[2.0, 3.0, 4.0, 6.0],
            limit,
            b,
            0.1,
        ))
        .unwrap();
        assert!((fit.limit.value - limit).abs() < 1e-6, "{fit:?}");
        assert!((fit.slip_length.value - b).abs() < 1e-5, "{fit:?}");
        assert_eq!(fit.degrees_of_freedom, 2);
    }
    let fit =
        fit_slip_intrinsic_viscosity::<D3>(&slip_points::<D3>(&[2.0, 3.0, 4.0], 2.5, 0.5, 0.1))
            .unwrap();
    assert!((fit.limit.value - 2.5).abs() < 1e-6 && (fit.slip_length.value - 0.5).abs() < 1e-5);
    // Noisy data (errors of 0.001, where the model is linear over the scatter of b; at 0.01
    // the limit and b, correlated at -0.99, scatter 1.7 times more than the curvature says): the
    // estimates scatter as their reported errors say (check_spread's tolerances).
    let exact = slip_points::<D2>(&[2.0, 3.0, 4.0, 6.0, 8.0], 2.0, 1.0, 0.001);
    check_radius_fit_spread(
        "slip fit",
        8,
        &exact,
        |p| fit_slip_intrinsic_viscosity::<D2>(p).unwrap(),
        (2.0, 1.0),
    );
    // Too few radii.
    assert!(fit_slip_intrinsic_viscosity::<D2>(&exact[..1]).is_err());
}
