//! The design formulas against the paper's numbers, closed forms and quadrature.

use super::geometry::{beta_integer_first, unit_sphere_area};
use super::*;
use crate::error::Error;
use crate::space::{D2, D3};
use std::f64::consts::PI;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// Composite Simpson rule on `[a, b]` with `panels` (even) sub-intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    assert!(panels.is_multiple_of(2));
    let h = (b - a) / panels as f64;
    let mut sum = f(a) + f(b);
    for i in 1..panels {
        let weight = if i % 2 == 1 { 4.0 } else { 2.0 };
        sum += weight * f(a + i as f64 * h);
    }
    sum * h / 3.0
}

#[test]
fn fluctuation_dissipation_round_trip() {
    for &(sigma, kt) in &[(3.0, 1.0), (3.0, 0.25), (1.7, 2.3)] {
        let gamma = gamma_from_sigma(sigma, kt).unwrap();
        assert!(close(sigma * sigma / (2.0 * gamma), kt, 1e-15));
        assert!(close(sigma_from_gamma(gamma, kt).unwrap(), sigma, 1e-15));
    }
    assert!(matches!(
        gamma_from_sigma(0.0, 1.0),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        gamma_from_sigma(3.0, -1.0),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        sigma_from_gamma(f64::NAN, 1.0),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        sigma_from_gamma(4.5, 0.0),
        Err(Error::NotPositive { .. })
    ));
}

#[test]
fn unit_sphere_and_beta() {
    assert_eq!(unit_sphere_area(1), 2.0);
    assert!(close(unit_sphere_area(2), 2.0 * PI, 1e-15));
    assert!(close(unit_sphere_area(3), 4.0 * PI, 1e-15));
    assert!(close(unit_sphere_area(4), 2.0 * PI * PI, 1e-15));
    // B(3, 3/2) = 16/105, B(5, 3/2) = 256/3465, B(a, 1) = 1/a.
    assert!(close(beta_integer_first(3, 1.5), 16.0 / 105.0, 1e-15));
    assert!(close(beta_integer_first(5, 1.5), 256.0 / 3465.0, 1e-15));
    assert!(close(beta_integer_first(4, 1.0), 0.25, 1e-15));
}

#[test]
fn water_repulsion_matches_paper_constants() {
    // Eqs 30 and 31 print 57.23 and 71.54. With kappa^-1 = 15.98 the formulas give
    // 14.98 * 12 / pi = 57.2195 and 14.98 * 15 / pi = 71.5244: the paper's constants were
    // rounded from kappa^-1 ~ 15.983 (Groot and Warren's unrounded 15.9835), so they agree
    // only to 0.03 %; 5e-4 relative covers that rounding and nothing more.
    let a2 = repulsion_from_compressibility::<D2>(1.0, 1.0, 1.0, WATER_COMPRESSIBILITY).unwrap();
    let a3 = repulsion_from_compressibility::<D3>(1.0, 1.0, 1.0, WATER_COMPRESSIBILITY).unwrap();
    assert!(close(a2, 57.23, 5e-4), "{a2}");
    assert!(close(a3, 71.54, 5e-4), "{a3}");
    assert!(close(a2, 14.98 * 12.0 / PI, 1e-14));
    assert!(close(a3, 14.98 * 15.0 / PI, 1e-14));
    // With the unrounded 15.9835 both constants come out to the paper's two decimals.
    let a2 = repulsion_from_compressibility::<D2>(1.0, 1.0, 1.0, 15.9835).unwrap();
    let a3 = repulsion_from_compressibility::<D3>(1.0, 1.0, 1.0, 15.9835).unwrap();
    assert!((a2 - 57.23).abs() < 0.005, "{a2}");
    assert!((a3 - 71.54).abs() < 0.005, "{a3}");
}

#[test]
fn repulsion_scaling_with_density_cutoff_temperature() {
    let kappa = WATER_COMPRESSIBILITY;
    for &(n, rc, kt) in &[
        (3.0, 1.0, 1.0),
        (9.0, 1.0, 1.0),
        (3.0, 2.0, 1.0),
        (4.0, 1.5, 0.25),
    ] {
        let a2 = repulsion_from_compressibility::<D2>(n, rc, kt, kappa).unwrap();
        let a3 = repulsion_from_compressibility::<D3>(n, rc, kt, kappa).unwrap();
        assert!(close(
            a2,
            (kappa - 1.0) * 12.0 * kt / (PI * n * rc.powi(3)),
            1e-14
        ));
        assert!(close(
            a3,
            (kappa - 1.0) * 15.0 * kt / (PI * n * rc.powi(4)),
            1e-14
        ));
    }
}

#[test]
fn compressibility_round_trips() {
    for &(n, rc, kt, a) in &[
        (3.0, 1.0, 1.0, 25.0),
        (9.0, 1.0, 0.5, 3.1),
        (3.0, 2.0, 1.0, 1.2),
    ] {
        let k2 = compressibility_from_repulsion::<D2>(a, n, rc, kt).unwrap();
        let k3 = compressibility_from_repulsion::<D3>(a, n, rc, kt).unwrap();
        assert!(close(
            k2,
            1.0 + PI * a * n * rc.powi(3) / (12.0 * kt),
            1e-14
        ));
        assert!(close(
            k3,
            1.0 + PI * a * n * rc.powi(4) / (15.0 * kt),
            1e-14
        ));
        let back2 = repulsion_from_compressibility::<D2>(n, rc, kt, k2).unwrap();
        let back3 = repulsion_from_compressibility::<D3>(n, rc, kt, k3).unwrap();
        assert!(close(back2, a, 1e-14), "{back2} vs {a}");
        assert!(close(back3, a, 1e-14), "{back3} vs {a}");
    }
    // kappa -> a -> kappa as well.
    let a = repulsion_from_compressibility::<D3>(3.0, 1.0, 1.0, WATER_COMPRESSIBILITY).unwrap();
    let k = compressibility_from_repulsion::<D3>(a, 3.0, 1.0, 1.0).unwrap();
    assert!(close(k, WATER_COMPRESSIBILITY, 1e-14));
    assert_eq!(
        compressibility_from_repulsion::<D2>(0.0, 3.0, 1.0, 1.0).unwrap(),
        1.0
    );
}

#[test]
fn pressure_matches_eqs_25_27_and_its_derivative_is_the_compressibility() {
    let (a, rc, kt) = (18.0, 1.3, 0.7);
    for &n in &[1.0, 3.0, 9.0] {
        let p2 = mean_field_pressure::<D2>(a, n, rc, kt).unwrap();
        let p3 = mean_field_pressure::<D3>(a, n, rc, kt).unwrap();
        assert!(close(
            p2,
            n * kt + PI / 24.0 * a * n * n * rc.powi(3),
            1e-14
        ));
        assert!(close(
            p3,
            n * kt + PI / 30.0 * a * n * n * rc.powi(4),
            1e-14
        ));
        // Central difference of p (quadratic in n, so exact up to round-off).
        let h = 1e-3;
        let dp2 = (mean_field_pressure::<D2>(a, n + h, rc, kt).unwrap()
            - mean_field_pressure::<D2>(a, n - h, rc, kt).unwrap())
            / (2.0 * h);
        let dp3 = (mean_field_pressure::<D3>(a, n + h, rc, kt).unwrap()
            - mean_field_pressure::<D3>(a, n - h, rc, kt).unwrap())
            / (2.0 * h);
        let k2 = compressibility_from_repulsion::<D2>(a, n, rc, kt).unwrap();
        let k3 = compressibility_from_repulsion::<D3>(a, n, rc, kt).unwrap();
        assert!(close(dp2 / kt, k2, 1e-9));
        assert!(close(dp3 / kt, k3, 1e-9));
    }
}

#[test]
fn pressure_matches_the_virial_integral() {
    // Eq 24 with g = 1: p = n kT + n^2 / (2d) ∫ d^dr r F_C(r), by quadrature. Simpson is
    // exact for the cubic 2D integrand; for the quartic 3D one its error is O(h^4), about
    // 1e-12 relative at 1000 panels.
    let (a, n, rc, kt) = (25.0, 3.0, 1.4, 1.0);
    let f = |r: f64| r * a * (1.0 - r / rc);
    let i2 = simpson(|r| 2.0 * PI * r * f(r), 0.0, rc, 100);
    let i3 = simpson(|r| 4.0 * PI * r * r * f(r), 0.0, rc, 1000);
    let p2 = mean_field_pressure::<D2>(a, n, rc, kt).unwrap();
    let p3 = mean_field_pressure::<D3>(a, n, rc, kt).unwrap();
    assert!(close(p2, n * kt + n * n / 4.0 * i2, 1e-12));
    assert!(close(p3, n * kt + n * n / 6.0 * i3, 1e-10));
}

#[test]
fn compressibility_errors() {
    let water = WATER_COMPRESSIBILITY;
    for kappa in [1.0, 0.5, -3.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                repulsion_from_compressibility::<D2>(3.0, 1.0, 1.0, kappa),
                Err(Error::OutOfRange { .. })
            ),
            "{kappa}"
        );
    }
    assert!(matches!(
        repulsion_from_compressibility::<D3>(0.0, 1.0, 1.0, water),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        repulsion_from_compressibility::<D3>(3.0, -1.0, 1.0, water),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        repulsion_from_compressibility::<D3>(3.0, 1.0, 0.0, water),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        compressibility_from_repulsion::<D2>(f64::NAN, 3.0, 1.0, 1.0),
        Err(Error::NotFinite { .. })
    ));
    assert!(matches!(
        compressibility_from_repulsion::<D2>(25.0, 3.0, 1.0, f64::INFINITY),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        mean_field_pressure::<D3>(25.0, -3.0, 1.0, 1.0),
        Err(Error::NotPositive { .. })
    ));
}

#[test]
fn weight_moments_match_quadrature() {
    // The integrand (1 - r/rc)^s has an r = rc endpoint singularity in its derivative for
    // s < 1, which limits Simpson to O(h^(1+s)); 10^6 panels keep the error below 1e-7
    // relative for s = 0.3, so 1e-6 is a safe tolerance.
    let panels = 1_000_000;
    for &rc in &[1.0, 1.7] {
        for &s in &[0.5, 1.0, 2.0, 0.3] {
            let w = |r: f64| (1.0 - r / rc).max(0.0).powf(s);
            let w0_2 = simpson(|r| 2.0 * PI * r * w(r), 0.0, rc, panels);
            let w2_2 = simpson(|r| 2.0 * PI * r.powi(3) * w(r), 0.0, rc, panels);
            let w0_3 = simpson(|r| 4.0 * PI * r * r * w(r), 0.0, rc, panels);
            let w2_3 = simpson(|r| 4.0 * PI * r.powi(4) * w(r), 0.0, rc, panels);
            let cases = [
                (weight_integral::<D2>(rc, s).unwrap(), w0_2),
                (weight_second_moment::<D2>(rc, s).unwrap(), w2_2),
                (weight_integral::<D3>(rc, s).unwrap(), w0_3),
                (weight_second_moment::<D3>(rc, s).unwrap(), w2_3),
            ];
            for (exact, numeric) in cases {
                assert!(
                    close(exact, numeric, 1e-6),
                    "rc {rc} s {s}: {exact} vs {numeric}"
                );
            }
        }
    }
}

#[test]
fn weight_moments_closed_forms() {
    // Integer s: B(d, s + 1) = (d - 1)! s! / (d + s)!.
    assert!(close(
        weight_integral::<D3>(1.0, 1.0).unwrap(),
        4.0 * PI / 12.0,
        1e-15
    ));
    assert!(close(
        weight_integral::<D2>(1.0, 2.0).unwrap(),
        2.0 * PI / 12.0,
        1e-15
    ));
    assert!(close(
        weight_second_moment::<D3>(1.0, 2.0).unwrap(),
        4.0 * PI * 2.0 / 210.0,
        1e-15
    ));
    assert!(matches!(
        weight_integral::<D2>(1.0, 0.0),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        weight_second_moment::<D3>(0.0, 0.5),
        Err(Error::NotPositive { .. })
    ));
}

/// Eq 36: D = 315/(32 pi) kT^2 / (sigma^2 n rc^3).
fn eq36(n: f64, rc: f64, kt: f64, sigma: f64) -> f64 {
    315.0 / (32.0 * PI) * kt * kt / (sigma * sigma * n * rc.powi(3))
}

/// Eq 37: eta = 315/(64 pi) m kT^2/(sigma^2 rc^3) + 256 pi/51975 sigma^2 n^2 rc^5 / kT.
fn eq37(n: f64, rc: f64, kt: f64, sigma: f64, m: f64) -> f64 {
    315.0 / (64.0 * PI) * m * kt * kt / (sigma * sigma * rc.powi(3))
        + 256.0 * PI / 51975.0 * sigma * sigma * n * n * rc.powi(5) / kt
}

/// Eq 38.
fn eq38(n: f64, rc: f64, kt: f64, sigma: f64, m: f64) -> f64 {
    let s4 = sigma.powi(4);
    56320.0 * PI * n * s4 * rc.powi(6)
        / (315.0 * 51975.0 * m * kt.powi(3) + 64.0 * 256.0 * PI * PI * s4 * n * n * rc.powi(8))
}

const PAPER_CASES: [(f64, f64, f64, f64, f64); 6] = [
    // (n, rc, kT, sigma, m)
    (3.0, 1.0, 1.0, 3.0, 1.0),
    (9.0, 1.0, 1.0, 3.0, 1.0),
    (4.0, 2.0, 1.0, 3.0, 1.0),
    (4.0, 1.0, 0.25, 3.0, 1.0),
    (3.0, 4.0, 0.5, 3.0, 1.0),
    (5.0, 1.3, 1.7, 2.1, 0.6),
];

#[test]
fn half_power_3d_reduces_to_eqs_36_to_38() {
    for (n, rc, kt, sigma, m) in PAPER_CASES {
        let gamma = gamma_from_sigma(sigma, kt).unwrap();
        let d = kinetic_diffusivity::<D3>(n, rc, kt, gamma, 0.5).unwrap();
        let eta = kinetic_viscosity::<D3>(n, rc, kt, gamma, 0.5, m).unwrap();
        let size = solvent_particle_size(n, rc, kt, sigma, 0.5, m).unwrap();
        assert!(close(d, eq36(n, rc, kt, sigma), 1e-14), "{d}");
        assert!(close(eta, eq37(n, rc, kt, sigma, m), 1e-14), "{eta}");
        assert!(close(size, eq38(n, rc, kt, sigma, m), 1e-13), "{size}");
        assert!(close(
            size,
            stokes_einstein_radius(kt, d, eta).unwrap(),
            1e-15
        ));
    }
}

#[test]
fn kinetic_theory_in_general_dimension() {
    // D = d kT / (n gamma [w]), eta = d m kT / (2 gamma [w]) + gamma n^2 [R^2 w] / (2d(d+2)),
    // with the 2D s = 1/2 moments 8 pi rc^2/15 and 64 pi rc^4/315 written out.
    let (n, rc, kt, gamma, m) = (3.0, 1.5, 0.8, 4.5, 1.2);
    let w0 = 8.0 * PI * rc * rc / 15.0;
    let w2 = 64.0 * PI * rc.powi(4) / 315.0;
    let d = kinetic_diffusivity::<D2>(n, rc, kt, gamma, 0.5).unwrap();
    let eta = kinetic_viscosity::<D2>(n, rc, kt, gamma, 0.5, m).unwrap();
    assert!(close(d, 2.0 * kt / (n * gamma * w0), 1e-14));
    assert!(close(
        eta,
        m * kt / (gamma * w0) + gamma * n * n * w2 / 16.0,
        1e-14
    ));
    // Groot and Warren's s = 2, 3D: [w] = 4 pi rc^3 / 30, [R^2 w] = 4 pi rc^5 * 2 / 210.
    let w0 = 4.0 * PI * rc.powi(3) / 30.0;
    let w2 = 8.0 * PI * rc.powi(5) / 210.0;
    let d = kinetic_diffusivity::<D3>(n, rc, kt, gamma, 2.0).unwrap();
    let eta = kinetic_viscosity::<D3>(n, rc, kt, gamma, 2.0, m).unwrap();
    assert!(close(d, 3.0 * kt / (n * gamma * w0), 1e-14));
    assert!(close(
        eta,
        1.5 * m * kt / (gamma * w0) + gamma * n * n * w2 / 30.0,
        1e-14
    ));
}

#[test]
fn figure_15_solvent_viscosity() {
    // The paper reports a simulated 2D solvent viscosity of 1.8935 at rc = 1 and 25.2018 at
    // rc = 2 (n = 3, sigma = 3, kT = 1, s = 1/2). Kinetic theory has no conservative force
    // and g = 1, so it is not expected to agree exactly; these pin the numbers reported in
    // docs/physics.md.
    let gamma = gamma_from_sigma(3.0, 1.0).unwrap();
    let eta = |rc: f64, two_d: bool| {
        if two_d {
            kinetic_viscosity::<D2>(3.0, rc, 1.0, gamma, 0.5, 1.0).unwrap()
        } else {
            kinetic_viscosity::<D3>(3.0, rc, 1.0, gamma, 0.5, 1.0).unwrap()
        }
    };
    assert!(
        (eta(1.0, true) - 1.748305).abs() < 1e-6,
        "{}",
        eta(1.0, true)
    );
    assert!(
        (eta(1.0, false) - 1.427449).abs() < 1e-6,
        "{}",
        eta(1.0, false)
    );
    assert!(
        (eta(2.0, true) - 25.883977).abs() < 1e-6,
        "{}",
        eta(2.0, true)
    );
    assert!(
        (eta(2.0, false) - 40.129698).abs() < 1e-6,
        "{}",
        eta(2.0, false)
    );
}

#[test]
fn kinetic_errors() {
    assert!(matches!(
        kinetic_diffusivity::<D3>(0.0, 1.0, 1.0, 4.5, 0.5),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        kinetic_diffusivity::<D3>(3.0, 1.0, 1.0, 0.0, 0.5),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        kinetic_diffusivity::<D2>(3.0, 1.0, 1.0, 4.5, -0.5),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        kinetic_viscosity::<D3>(3.0, 1.0, 1.0, 4.5, 0.5, 0.0),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        kinetic_viscosity::<D2>(3.0, f64::NAN, 1.0, 4.5, 0.5, 1.0),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        solvent_particle_size(3.0, 1.0, 1.0, 0.0, 0.5, 1.0),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        solvent_particle_size(3.0, 1.0, 0.0, 3.0, 0.5, 1.0),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        stokes_einstein_radius(1.0, 0.0, 1.0),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        stokes_einstein_radius(1.0, 1.0, -1.0),
        Err(Error::NotPositive { .. })
    ));
}

#[test]
fn mean_spacing_and_figure_8() {
    let d_bar = mean_spacing::<D2>(9.0).unwrap();
    assert!(close(d_bar, 1.0 / 3.0, 1e-15));
    assert!((0.25 * d_bar - 0.0833).abs() < 5e-5);
    // Section 5's definition with n_i = n^(1/d) along every axis.
    for n in [3.0, 4.5, 9.0] {
        let n_i2: f64 = f64::sqrt(n);
        let n_i3: f64 = f64::cbrt(n);
        assert!(close(
            mean_spacing::<D2>(n).unwrap(),
            (1.0 / n_i2 + 1.0 / n_i2) / 2.0,
            1e-15
        ));
        assert!(close(
            mean_spacing::<D3>(n).unwrap(),
            3.0 / n_i3 / 3.0,
            1e-15
        ));
    }
    assert!(matches!(
        mean_spacing::<D3>(0.0),
        Err(Error::NotPositive { .. })
    ));
    assert!(matches!(
        mean_spacing::<D2>(f64::INFINITY),
        Err(Error::NotPositive { .. })
    ));
}

#[test]
fn volume_fraction_eq_23() {
    assert_eq!(volume_fraction(0, 10).unwrap(), 0.0);
    assert_eq!(volume_fraction(10, 0).unwrap(), 1.0);
    assert_eq!(volume_fraction(1, 3).unwrap(), 0.25);
    assert!(matches!(
        volume_fraction(0, 0),
        Err(Error::NotPositive { .. })
    ));
}
