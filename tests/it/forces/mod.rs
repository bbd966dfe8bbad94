//! Pair forces, weights, the DPD thermostat, the counter-based noise and determinism.
//!
//! (a) momentum conservation to round-off; (b) `w_D = w_R^2` and the power-law weights;
//! (c) user-defined weight and conservative force inside a `Simulation`; (d) soft repulsion
//! (`F = -dU/dr`, `U(rc) = 0`, species tables); (e) the thermostat (`sigma^2 = 2 gamma kT`, the
//! sign of the friction); (f) the noise statistics; (g) bit-for-bit determinism.
//!
//! Tests that involve a dimension are written once, generic over `S: Space`, and instantiated
//! for `D2` and `D3` by `dimension_tests!` at the bottom. Proptest runs use fixed seeds and no
//! failure-persistence files.

use crate::common;
mod force_field;
use common::config;
use dpd::prelude::*;
use dpd::rng::NoiseStream;
use dpd::thermostat::ThermostatForce;
use proptest::prelude::*;

const EPS: f64 = f64::EPSILON;

/// The largest rounding of a simulation's force on a particle with a single pair: one step of
/// the fixed-point resolution (`dpd::force::FORCE_RESOLUTION`) per component.
fn quantum<S: Space>() -> f64 {
    (S::DIM as f64).sqrt() * dpd::force::FORCE_RESOLUTION
}

fn norm<S: Space>(v: S::Vector) -> f64 {
    S::dot(v, v).sqrt()
}

fn l1<S: Space>(v: S::Vector) -> f64 {
    (0..S::DIM).map(|axis| v[axis].abs()).sum()
}

/// The slot of each id: `slots[id]` is where particle `id` sits now.
fn slots_by_id<S: Space>(sim: &dyn View<S>) -> Vec<usize> {
    let p = sim.particles();
    let slots: Vec<usize> = p.slot_of_id().iter().map(|&k| k as usize).collect();
    assert!(
        slots
            .iter()
            .enumerate()
            .all(|(id, &k)| p.ids()[k] as usize == id)
    );
    slots
}

/// The force on each particle after the last evaluation, in id order.
fn forces_by_id<S: Space>(sim: &dyn View<S>) -> Vec<S::Vector> {
    let forces = sim.particles().forces();
    slots_by_id(sim).iter().map(|&k| forces[k]).collect()
}

// ---------------------------------------------------------------------------------------------
// (a) Newton's third law and momentum conservation
// ---------------------------------------------------------------------------------------------

/// A dense fluid of two species (masses 1 and 2.5, so that the integrator's `1/m` matters)
/// with a per-species soft repulsion and the DPD thermostat, run for `steps` steps.
///
/// In exact arithmetic every pair force is applied as `+f_ij` to `i` and `-f_ij` to `j` with
/// the same noise, so `P = sum m v` is constant. In floating point each step commits O(1)
/// roundings of relative size eps on every particle momentum (two half kicks) and on every
/// impulse `F dt` (the force sums and the kick products). Adding their magnitudes over all
/// particles and steps without any cancellation bounds the drift by
///
///   `B = eps * sum over steps of (sum_i |m v_i|_1 + dt sum_i |F_i|_1)`.
///
/// (Round-off errors do cancel, so the measured drift is orders of magnitude below `B`.)
/// The bound is also checked to be far below the impulse of one particle's typical force in
/// one step: a single force applied without its partner would break it by a factor of 10^6.
fn momentum_is_conserved<S: Space>(
    edge: f64,
    density: f64,
    repulsion: f64,
    sigma: f64,
    s: f64,
    dt: f64,
    steps: u64,
) -> Result<(), Error> {
    let periodic_box = PeriodicBox::<S>::cubic(edge)?;
    let mut set = ParticleSet::random_fluid(&periodic_box, density, 1.0, 11)?;
    for (k, species) in set.species.iter_mut().enumerate() {
        *species = (k % 2) as u32;
    }
    let table = SpeciesPairTable::from_rows(vec![
        vec![repulsion, 1.3 * repulsion],
        vec![1.3 * repulsion, 0.8 * repulsion],
    ])?;
    let mut sim = Simulation::builder(periodic_box)
        .particles(set)
        .pair_force(SoftRepulsion::per_species(table, 1.0)?)
        .thermostat(DpdThermostat::from_sigma_and_temperature(
            sigma,
            1.0,
            1.0,
            PowerLaw::new(s)?,
        )?)
        .integrator(VelocityVerlet::groot_warren(0.65)?)
        .species_masses(vec![1.0, 2.5])
        .time_step(dt)
        .seed(5)
        .build()?;
    let p0 = sim.momentum();
    let mut bound = 0.0;
    let mut drift: f64 = 0.0;
    for _ in 0..steps {
        sim.step()?;
        let p = sim.particles();
        let masses = sim.species_masses();
        let momenta: f64 = p
            .velocities()
            .iter()
            .zip(p.species())
            .map(|(&v, &s)| masses[s as usize] * l1::<S>(v))
            .sum();
        let impulses: f64 = p.forces().iter().map(|&f| dt * l1::<S>(f)).sum();
        bound += EPS * (momenta + impulses);
        drift = drift.max(norm::<S>(sim.momentum() - p0));
    }
    let mut impulses: Vec<f64> = sim
        .particles()
        .forces()
        .iter()
        .map(|&f| dt * norm::<S>(f))
        .collect();
    impulses.sort_by(f64::total_cmp);
    let median_impulse = impulses[impulses.len() / 2];
    println!(
        "{}D momentum: max |P(t) - P(0)| = {drift:e} over {steps} steps, bound {bound:e}, \
         median one-step impulse {median_impulse:e}",
        S::DIM
    );
    assert!(
        drift <= bound,
        "momentum drift {drift:e} exceeds the round-off bound {bound:e}"
    );
    assert!(
        bound < 1e-6 * median_impulse,
        "the bound {bound:e} is too loose to catch an unpaired force ({median_impulse:e})"
    );
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// (b) weights
// ---------------------------------------------------------------------------------------------

/// The cutoff of the thermostat in `effective_weights`.
const WEIGHT_TEST_CUTOFF: f64 = 1.7;

/// The thermostat's effective weights at `r = x rc`, read back from its forces:
/// `w_D = F_D / (-gamma e.v)` and `w_R = F_R / (sigma xi / sqrt(dt))`.
fn effective_weights<W: WeightFunction>(weight: W, x: f64) -> (f64, f64) {
    let (gamma, kt, rc, dt) = (2.5, 1.3, WEIGHT_TEST_CUTOFF, 0.02);
    let thermostat = DpdThermostat::from_gamma_and_temperature(gamma, kt, rc, weight).unwrap();
    let noise = NoiseStream::new(3).at_step(17, dt).pair(4, 9);
    let e_dot_v = 0.8;
    let ThermostatForce {
        dissipative,
        random,
    } = thermostat.pair_force((0, 0), x * rc, e_dot_v, noise);
    let w_d = dissipative / (-gamma * e_dot_v);
    let w_r = random / (thermostat.sigma() * noise.gaussian() * noise.inv_sqrt_dt());
    (w_d, w_r)
}

/// `w_D = w_R^2` (eq 7) for one weight at `x`, on the weight itself and inside the thermostat.
///
/// Tolerances: `sqrt_value^2` vs `value` is a square root and a product from the same number,
/// at most 1.5 eps relative; allow 4 eps. Through the thermostat each effective weight takes
/// about four roundings on the way in and one on the way out, and squaring doubles those of
/// `w_R`: at most 7.5 eps relative; allow 16 eps.
fn fluctuation_dissipation<W: WeightFunction>(weight: W, x: f64) -> Result<(), TestCaseError> {
    let value = weight.value(x);
    let root = weight.sqrt_value(x);
    prop_assert!(value > 0.0 && root > 0.0, "w({}) = {}", x, value);
    prop_assert!(
        (root * root - value).abs() <= 4.0 * EPS * value,
        "w({}) = {} but sqrt_value^2 = {}",
        x,
        value,
        root * root
    );
    let (w_d, w_r) = effective_weights(weight, x);
    prop_assert!(
        (w_d - w_r * w_r).abs() <= 16.0 * EPS * w_d,
        "thermostat at x = {}: w_D = {}, w_R^2 = {}",
        x,
        w_d,
        w_r * w_r
    );
    // The thermostat evaluates the weight at `(x rc) / rc`, which can be an ulp off `x`; near
    // x = 1 that ulp is amplified by `x / (1 - x)`, so compare at the argument it really used.
    let seen = (x * WEIGHT_TEST_CUTOFF) / WEIGHT_TEST_CUTOFF;
    let used = weight.value(seen);
    prop_assert!(
        (w_d - used).abs() <= 16.0 * EPS * used,
        "w_D = {}, w({}) = {}",
        w_d,
        seen,
        used
    );
    Ok(())
}

fn exponent_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.5),
        Just(1.0),
        Just(2.0),
        Just(4.0),
        Just(0.3),
        Just(1.7),
        // General exponents in (0, 5]: 1e-3 .. 5, plus the end point.
        1e-3f64..5.0,
        Just(5.0),
    ]
}

fn reduced_distance() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1.0f64.next_down()), Just(0.5), 0.0f64..1.0,]
}

proptest! {
    #![proptest_config(config(512, 0xb1))]

    #[test]
    fn power_law_satisfies_fluctuation_dissipation(s in exponent_strategy(), x in reduced_distance()) {
        fluctuation_dissipation(PowerLaw::new(s).unwrap(), x)?;
    }

    #[test]
    fn linear_satisfies_fluctuation_dissipation(x in reduced_distance()) {
        prop_assert_eq!(Linear.value(x), 1.0 - x);
        fluctuation_dissipation(Linear, x)?;
    }

    /// `PowerLaw::value` against `(1 - x).powf(s)`. Both start from the same `u = 1 - x`;
    /// the library squares `u^(s/2)` (a correctly rounded `sqrt` or a `powf` within 1 ulp, then
    /// one product) and the reference is one `powf`: at most ~5 ulps apart, 1.1e-15
    /// relative. The 1e-14 asked for leaves a factor of 9.
    #[test]
    fn power_law_matches_powf(s in exponent_strategy(), x in reduced_distance()) {
        let w = PowerLaw::new(s).unwrap();
        prop_assert_eq!(w.exponent(), s);
        let reference = (1.0 - x).powf(s);
        let value = w.value(x);
        prop_assert!(
            (value - reference).abs() <= 1e-14 * reference,
            "s = {}, x = {}: {} vs powf {}", s, x, value, reference
        );
    }
}

#[test]
fn weights_at_the_ends_of_the_range() {
    for s in [0.5, 1.0, 2.0, 4.0, 0.3, 1.7] {
        let w = PowerLaw::new(s).unwrap();
        assert_eq!(w.value(0.0), 1.0, "s = {s}");
        assert_eq!(w.sqrt_value(0.0), 1.0, "s = {s}");
        // w decreases towards x = 1.
        assert!(w.value(0.9) < w.value(0.1));
    }
    assert_eq!(Linear.value(0.0), 1.0);
    assert_eq!(Linear.value(0.25), 0.75);
}

// ---------------------------------------------------------------------------------------------
// (c) user-defined weight and conservative force
// ---------------------------------------------------------------------------------------------

/// A Lucy-like weight `(1 + 3x)(1 - x)^3`, not among the shipped ones.
#[derive(Debug, Clone, Copy)]
struct Lucy;

impl WeightFunction for Lucy {
    fn value(&self, x: f64) -> f64 {
        (1.0 + 3.0 * x) * (1.0 - x).powi(3)
    }
}

/// A repulsion of constant magnitude inside its cutoff, `U(r) = F0 (rc - r)`.
#[derive(Debug, Clone, Copy)]
struct ConstantPush {
    magnitude: f64,
    cutoff: f64,
}

impl PairForce for ConstantPush {
    fn cutoff(&self) -> f64 {
        self.cutoff
    }
    fn magnitude(&self, _: u32, _: u32, _: f64) -> f64 {
        self.magnitude
    }
    fn energy(&self, _: u32, _: u32, r: f64) -> f64 {
        self.magnitude * (self.cutoff - r)
    }
}

/// Two particles 0.6 apart along a direction that is no axis, and a third far from both.
fn isolated_pair<S: Space>() -> (PeriodicBox<S>, ParticleSet<S>, f64) {
    let periodic_box = PeriodicBox::<S>::cubic(6.0).unwrap();
    let offset: S::Vector = if S::DIM == 2 {
        S::from_components(&[0.36, 0.48])
    } else {
        S::from_components(&[0.2, 0.4, 0.4])
    };
    let p0 = S::splat(2.0);
    let positions = vec![p0 + offset, p0, S::splat(5.0)];
    // The distance exactly as the pair loop computes it.
    let r = norm::<S>(positions[0] - positions[1]);
    let set = ParticleSet {
        positions,
        velocities: vec![
            S::from_components(&[0.3, -0.2, 0.1]),
            S::from_components(&[-0.4, 0.5, 0.2]),
            S::zero(),
        ],
        species: vec![0; 3],
    };
    (periodic_box, set, r)
}

/// The user's force is what acts: with a constant-magnitude repulsion `F0` the isolated pair
/// feels exactly `+-F0 e_01` after `build()`, the third particle nothing, and the potential
/// energy is the user's `F0 (rc - r)`. Tolerance 4 eps relative: `e = d / r` takes a square
/// root, a division and a product (1.5 eps), `F0 e` one more product.
fn user_force_is_used<S: Space>() {
    let (periodic_box, set, r) = isolated_pair::<S>();
    let e = (set.positions[0] - set.positions[1]) * (1.0 / r);
    let force = ConstantPush {
        magnitude: 7.25,
        cutoff: 1.1,
    };
    let sim = Simulation::builder(periodic_box)
        .particles(set)
        .pair_force(force)
        .time_step(0.01)
        .build()
        .unwrap();
    let f = forces_by_id(&sim);
    assert!(
        norm::<S>(f[0] - e * 7.25) <= 4.0 * EPS * 7.25 + quantum::<S>(),
        "{:?}",
        f[0]
    );
    assert!(
        norm::<S>(f[1] + e * 7.25) <= 4.0 * EPS * 7.25 + quantum::<S>(),
        "{:?}",
        f[1]
    );
    assert_eq!(f[2], S::zero());
    let energy = 7.25 * (1.1 - r);
    assert!((sim.potential_energy() - energy).abs() <= 4.0 * EPS * 7.25 * 1.1);
}

/// The user's weight is what the thermostat uses: the force on the isolated pair after
/// `build()` (step 0) is `e (F0 - gamma w(x) e.v_01 + sigma sqrt(w(x)) xi / sqrt(dt))` with
/// `w` the Lucy weight and `xi` the pair's noise at step 0 (public through `NoiseStream`).
/// Tolerance 8 eps of the sum of the three magnitudes: each term takes about four roundings
/// (1 ulp of itself) and the sum one more.
fn user_weight_is_used<S: Space>() {
    let (periodic_box, set, r) = isolated_pair::<S>();
    let (gamma, kt, rc, dt, seed) = (4.5, 1.2, 1.0, 0.01, 99);
    let e = (set.positions[0] - set.positions[1]) * (1.0 / r);
    let e_dot_v = S::dot(e, set.velocities[0] - set.velocities[1]);
    let thermostat = DpdThermostat::from_gamma_and_temperature(gamma, kt, rc, Lucy).unwrap();
    let sim = Simulation::builder(periodic_box)
        .particles(set)
        .pair_force(ConstantPush {
            magnitude: 3.0,
            cutoff: rc,
        })
        .thermostat(thermostat)
        .time_step(dt)
        .seed(seed)
        .build()
        .unwrap();
    assert_eq!(sim.current_step(), 0);
    let w = Lucy.value(r / rc);
    let noise = NoiseStream::new(seed).at_step(0, dt).pair(0, 1);
    let dissipative = -gamma * w * e_dot_v;
    let random = thermostat.sigma() * w.sqrt() * noise.gaussian() / dt.sqrt();
    let expected = 3.0 + dissipative + random;
    let scale = 3.0 + dissipative.abs() + random.abs();
    let f = forces_by_id(&sim);
    assert!(
        norm::<S>(f[0] - e * expected) <= 8.0 * EPS * scale + quantum::<S>(),
        "{:?} vs {:?}",
        f[0],
        e * expected
    );
    // Fixed-point summation makes the two forces exact opposites.
    assert_eq!(f[0] + f[1], S::zero());
    assert_eq!(f[2], S::zero());
}

/// A fluid with the user's force and weight runs, and its potential energy is the user's
/// `F0 (rc - r)` summed over the pairs found by brute force. Relative 1e-12: summing
/// `n < 3000` positive terms in a different order differs by at most `n eps/2 = 3.3e-13`
/// relative, and the terms themselves agree to a few ulps of `F0 rc` each.
fn user_parts_run_in_a_fluid<S: Space>(edge: f64, density: f64) {
    let periodic_box = PeriodicBox::<S>::cubic(edge).unwrap();
    let force = ConstantPush {
        magnitude: 2.0,
        cutoff: 1.0,
    };
    let mut sim = Simulation::builder(periodic_box)
        .particles(ParticleSet::random_fluid(&periodic_box, density, 1.0, 3).unwrap())
        .pair_force(force)
        .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, Lucy).unwrap())
        .time_step(0.01)
        .build()
        .unwrap();
    sim.run(100).unwrap();
    let positions = sim.particles().positions();
    let mut brute = 0.0;
    let mut pairs = 0;
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            let d = periodic_box.minimum_image(positions[i] - positions[j]);
            let r = norm::<S>(d);
            if r < 1.0 {
                brute += 2.0 * (1.0 - r);
                pairs += 1;
            }
        }
    }
    assert!(
        pairs > 100,
        "the fluid is dense enough to test something ({pairs} pairs)"
    );
    let energy = sim.potential_energy();
    assert!(
        (energy - brute).abs() <= 1e-12 * brute,
        "{energy} vs {brute}"
    );
    let t = sim.kinetic_temperature();
    assert!(t.is_finite() && t > 0.0);
}

// ---------------------------------------------------------------------------------------------
// (d) soft repulsion
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(config(512, 0xd1))]

    /// `F = -dU/dr` by a central difference. `U` is quadratic in `r`, so the difference has no
    /// truncation error; what is left is round-off: each `U` is within ~4 eps of
    /// `|a| rc / 2`, so the difference quotient is within `4 eps |a| rc / (2h)`; the step is
    /// the realised `(r + h) - (r - h)`. Allow 16 eps |a| rc / h (= 3.6e-11 |a| for h = 1e-4 rc).
    #[test]
    fn soft_repulsion_force_is_minus_energy_gradient(
        a in -50.0f64..50.0,
        rc in 0.2f64..5.0,
        x in 0.01f64..0.99,
    ) {
        let f = SoftRepulsion::new(a, rc).unwrap();
        let r = x * rc;
        let h = 1e-4 * rc;
        let (lo, hi) = (r - h, r + h);
        let gradient = (f.energy(0, 0, hi) - f.energy(0, 0, lo)) / (hi - lo);
        let tolerance = 16.0 * EPS * a.abs() * rc / h;
        prop_assert!(
            (f.magnitude(0, 0, r) + gradient).abs() <= tolerance,
            "F = {}, -dU/dr = {}", f.magnitude(0, 0, r), -gradient
        );
        // The closed form: `r / rc` is `x` to within two roundings (eps relative), so
        // `1 - r / rc` is `1 - x` to within 1.5 eps absolute, and the product adds half an ulp:
        // at most 2 eps |a|; allow 4 eps |a|.
        prop_assert!((f.magnitude(0, 0, r) - a * (1.0 - x)).abs() <= 4.0 * EPS * a.abs());
        // The ends of the range: exact, and `a rc / 2` at r = 0 within two roundings.
        prop_assert_eq!(f.energy(0, 0, rc), 0.0);
        prop_assert_eq!(f.magnitude(0, 0, rc), 0.0);
        prop_assert_eq!(f.magnitude(0, 0, 0.0), a);
        prop_assert!((f.energy(0, 0, 0.0) - 0.5 * a * rc).abs() <= 2.0 * EPS * a.abs() * rc);
        prop_assert_eq!(f.cutoff(), rc);
    }
}

fn species_table() -> Vec<Vec<f64>> {
    vec![
        vec![25.0, 30.0, 40.0],
        vec![30.0, 20.0, 35.0],
        vec![40.0, 35.0, 15.0],
    ]
}

#[test]
fn soft_repulsion_per_species_lookups() {
    let rows = species_table();
    let table = SpeciesPairTable::from_rows(rows.clone()).unwrap();
    assert_eq!(table.species_count(), 3);
    let rc = 1.2;
    let f = SoftRepulsion::per_species(table.clone(), rc).unwrap();
    for (i, row) in rows.iter().enumerate() {
        for (j, &a) in row.iter().enumerate() {
            let (si, sj) = (i as u32, j as u32);
            assert_eq!(table.get(si, sj), a);
            assert_eq!(f.repulsion(si, sj), a);
            for r in [0.0, 0.3, 0.9, 1.1] {
                // The documented formulas. The library evaluates them with the same
                // `1 - r / rc`, so the cancellation in it is shared; what remains is the order
                // of the products: within 1 eps (force) and 2 eps (energy, four products)
                // relative; allow 4 and 8 eps.
                let expected = a * (1.0 - r / rc);
                assert!((f.magnitude(si, sj, r) - expected).abs() <= 4.0 * EPS * expected);
                assert_eq!(f.magnitude(si, sj, r), f.magnitude(sj, si, r));
                let u = 1.0 - r / rc;
                let energy = 0.5 * a * rc * u * u;
                assert!((f.energy(si, sj, r) - energy).abs() <= 8.0 * EPS * energy);
            }
            assert_eq!(f.energy(si, sj, rc), 0.0);
        }
    }
}

#[test]
fn species_tables_must_be_square_symmetric_finite() {
    let asymmetric = vec![vec![25.0, 30.0], vec![31.0, 25.0]];
    assert_eq!(
        SpeciesPairTable::from_rows(asymmetric),
        Err(Error::PairTable("the table is not symmetric"))
    );
    let not_square = vec![vec![25.0, 30.0, 1.0], vec![30.0, 25.0, 1.0]];
    assert!(matches!(
        SpeciesPairTable::from_rows(not_square),
        Err(Error::PairTable(_))
    ));
    let ragged = vec![vec![25.0, 30.0], vec![30.0]];
    assert!(matches!(
        SpeciesPairTable::from_rows(ragged),
        Err(Error::PairTable(_))
    ));
    assert!(matches!(
        SpeciesPairTable::from_rows(vec![]),
        Err(Error::PairTable(_))
    ));
    for bad in [f64::NAN, f64::INFINITY] {
        let rows = vec![vec![25.0, bad], vec![bad, 25.0]];
        assert!(matches!(
            SpeciesPairTable::from_rows(rows),
            Err(Error::NotFinite { .. })
        ));
    }
    // A one-species table and a symmetric one with negative entries are fine.
    assert!(SpeciesPairTable::from_rows(vec![vec![-3.0]]).is_ok());
}

/// Inside a simulation the repulsion of an isolated pair of species (0, 2) is `a_02 (1 - r/rc)`
/// (40 here, not 25 or 15): the pair loop passes the species through.
fn species_reach_the_pair_loop<S: Space>() {
    let (periodic_box, mut set, r) = isolated_pair::<S>();
    set.species = vec![0, 2, 1];
    let rc = 1.2;
    let table = SpeciesPairTable::from_rows(species_table()).unwrap();
    let sim = Simulation::builder(periodic_box)
        .particles(set.clone())
        .pair_force(SoftRepulsion::per_species(table, rc).unwrap())
        .time_step(0.01)
        .build()
        .unwrap();
    let e = (set.positions[0] - set.positions[1]) * (1.0 / r);
    let expected = 40.0 * (1.0 - r / rc);
    let f = forces_by_id(&sim);
    // As for the user force: 4 eps relative for e, the magnitude and their product.
    assert!(
        norm::<S>(f[0] - e * expected) <= 4.0 * EPS * expected + quantum::<S>(),
        "{:?}",
        f[0]
    );
    assert!(norm::<S>(f[1] + e * expected) <= 4.0 * EPS * expected + quantum::<S>());
}

// ---------------------------------------------------------------------------------------------
// (e) the DPD thermostat
// ---------------------------------------------------------------------------------------------

fn positive_parameter() -> impl Strategy<Value = f64> {
    // Log-uniform over 1e-3 .. 1e3.
    (-6.9f64..6.9).prop_map(f64::exp)
}

proptest! {
    #![proptest_config(config(512, 0xe1))]

    /// `sigma^2 = 2 gamma kT` whichever two are given, and the given two are kept exactly.
    /// From (gamma, kT): `sigma = sqrt(2 gamma kT)` is two roundings, squaring it and forming
    /// `2 gamma kT` in the test two more; from sigma and one other: `sigma^2 / (2 x)` is two
    /// roundings and the check two more. At most 2.5 eps relative; allow 4 eps.
    #[test]
    fn thermostat_constructors_satisfy_sigma2_eq_2_gamma_kt(
        gamma in positive_parameter(),
        kt in positive_parameter(),
        sigma in positive_parameter(),
        rc in 0.1f64..3.0,
    ) {
        let check = |t: &DpdThermostat<PowerLaw>| {
            let kt = t.temperature().unwrap();
            let lhs = t.sigma() * t.sigma();
            let rhs = 2.0 * t.gamma() * kt;
            (lhs - rhs).abs() <= 4.0 * EPS * rhs
        };
        let w = PowerLaw::new(0.5).unwrap();
        let a = DpdThermostat::from_gamma_and_temperature(gamma, kt, rc, w).unwrap();
        prop_assert!(check(&a));
        prop_assert_eq!((a.gamma(), a.temperature(), a.cutoff()), (gamma, Some(kt), rc));
        let b = DpdThermostat::from_sigma_and_temperature(sigma, kt, rc, w).unwrap();
        prop_assert!(check(&b));
        prop_assert_eq!((b.sigma(), b.temperature()), (sigma, Some(kt)));
        let c = DpdThermostat::from_gamma_and_sigma(gamma, sigma, rc, w).unwrap();
        prop_assert!(check(&c));
        prop_assert_eq!((c.gamma(), c.sigma()), (gamma, sigma));
        prop_assert_eq!(c.weight(), w);
    }

    /// The friction of one pair: zero at zero relative velocity along `e`, otherwise opposite to
    /// it with magnitude `gamma w_D(r/rc) |e.v|` (4 eps relative: three products and the
    /// weight's own 1.5 eps). The random force does not depend on `e.v`.
    #[test]
    fn dissipative_force_opposes_relative_velocity(
        gamma in positive_parameter(),
        kt in positive_parameter(),
        x in 0.0f64..1.0,
        e_dot_v in -5.0f64..5.0,
        step in 0u64..1000,
        uniform in proptest::bool::ANY,
    ) {
        let rc = 1.3;
        let w = PowerLaw::new(0.5).unwrap();
        let noise_kind = if uniform { NoiseDistribution::Uniform } else { NoiseDistribution::Gaussian };
        let t = DpdThermostat::from_gamma_and_temperature(gamma, kt, rc, w)
            .unwrap()
            .with_noise(noise_kind);
        prop_assert_eq!(t.noise(), noise_kind);
        let noise = NoiseStream::new(8).at_step(step, 0.02).pair(1, 2);
        let at_rest = t.pair_force((0, 0), x * rc, 0.0, noise);
        prop_assert_eq!(at_rest.dissipative, 0.0);
        let moving = t.pair_force((0, 0), x * rc, e_dot_v, noise);
        prop_assert_eq!(moving.random, at_rest.random);
        let expected = gamma * w.value((x * rc) / rc) * e_dot_v.abs();
        if e_dot_v != 0.0 {
            prop_assert!(moving.dissipative * e_dot_v < 0.0, "F_D = {} for e.v = {}", moving.dissipative, e_dot_v);
        }
        prop_assert!((moving.dissipative.abs() - expected).abs() <= 4.0 * EPS * expected);
        let xi = if uniform { noise.uniform() } else { noise.gaussian() };
        // The thermostat sees `r / rc = (x rc) / rc`, not `x` (see `fluctuation_dissipation`).
        let seen = (x * rc) / rc;
        let random = t.sigma() * w.sqrt_value(seen) * xi * noise.inv_sqrt_dt();
        prop_assert!((moving.random - random).abs() <= 4.0 * EPS * random.abs());
    }
}

/// In a simulation (sign conventions of the pair loop: `e_01` from 1 to 0, `v_01 = v_0 - v_1`):
/// two particles at the same velocity feel only the random force; approaching, the friction on
/// particle 0 points against `v_0 - v_1` with magnitude `gamma w_D |e.v|`. The random part is
/// the step-0 noise of the pair, subtracted exactly as in `user_weight_is_used`; tolerance
/// 8 eps of the summed magnitudes as there.
fn dissipative_force_in_a_simulation<S: Space>() {
    let (periodic_box, mut set, r) = isolated_pair::<S>();
    let (gamma, kt, rc, dt, seed) = (4.5, 1.0, 1.0, 0.02, 4);
    let w = PowerLaw::new(0.5).unwrap();
    let thermostat = DpdThermostat::from_gamma_and_temperature(gamma, kt, rc, w).unwrap();
    let e = (set.positions[0] - set.positions[1]) * (1.0 / r);
    let x = r / rc;
    let xi = NoiseStream::new(seed).at_step(0, dt).pair(0, 1).gaussian();
    let random = thermostat.sigma() * w.sqrt_value(x) * xi / dt.sqrt();
    let build = |set: ParticleSet<S>| {
        Simulation::builder(periodic_box)
            .particles(set)
            .thermostat(thermostat)
            .time_step(dt)
            .seed(seed)
            .build()
            .unwrap()
    };
    // Same velocity: no friction.
    set.velocities[1] = set.velocities[0];
    let f = forces_by_id(&build(set.clone()));
    assert!(
        norm::<S>(f[0] - e * random) <= 8.0 * EPS * random.abs() + quantum::<S>(),
        "{:?}",
        f[0]
    );
    // Approaching along e: friction pushes them apart, against v_0 - v_1.
    set.velocities[0] = set.velocities[1] - e * 0.7;
    let v01 = set.velocities[0] - set.velocities[1];
    let f = forces_by_id(&build(set.clone()));
    let friction = f[0] - e * random;
    let expected = gamma * w.value(x) * 0.7;
    let scale = expected + random.abs();
    assert!(
        S::dot(friction, v01) < 0.0,
        "friction {friction:?} vs v_01 {v01:?}"
    );
    assert!((norm::<S>(friction) - expected).abs() <= 8.0 * EPS * scale + quantum::<S>());
    // Fixed-point summation makes the two forces exact opposites.
    assert_eq!(f[0] + f[1], S::zero());
}

/// A friction per pair of species acts between the species it names: two ideal gases (no
/// conservative force) streaming through each other at relative velocity `U` along x slow
/// down only by the friction between them. In an ideal gas the positions are uncorrelated
/// (`g = 1`), so the mean friction on a particle of species 0 is `-gamma_01 rho_1 c U` with
/// `c = (1/d) integral of w_D d^d r`, and `U` decays as `exp(-gamma_01 (rho_0 + rho_1) c t)`;
/// the friction within a species (here 20 times stronger) conserves that species' momentum
/// and leaves `U` alone. 2D, w_D = 1 - r: `c = pi / 6`. The run is short (`k t` = 0.1): the
/// friction correlates the velocities of neighbours, which slows the decay below the mean
/// field's as time goes on (measured: 2.4% in the rate by `k t` = 0.5).
///
/// The tolerance: the random forces between the species move each species' momentum by a
/// standard deviation `sqrt(2 gamma_01 kT N_0 rho_1 c t)`, which gives `U` one of
/// `2 / N_0` times that (equal species), and velocity Verlet's friction is first order in dt
/// (the rate off by `k dt / 2`, relative; Shardlow's splitting, second order, less); four
/// standard deviations plus that bias. Run with both integrators: the friction reaches the
/// pair loop and the pairwise stage.
#[test]
fn a_friction_per_species_pair_drags_one_species_through_the_other() {
    drag_between_species(VelocityVerlet::new());
    drag_between_species(Shardlow);
}

fn drag_between_species<I: Integrator>(integrator: I) {
    let (edge, density, kt, drift) = (40.0, 8.0, 1.0, 20.0);
    let (gamma_within, gamma_between) = (20.0, 1.0);
    let (dt, steps) = (0.0025, 10);
    let b = PeriodicBox::<D2>::cubic(edge).unwrap();
    let mut set = ParticleSet::random_fluid(&b, density, kt, 21).unwrap();
    for (k, species) in set.species.iter_mut().enumerate() {
        *species = (k % 2) as u32;
    }
    // The mean x velocity of species `s`.
    let mean_vx = |velocities: &[glam::DVec2], species: &[u32], s: u32| {
        let v: Vec<f64> = (velocities.iter().zip(species))
            .filter(|&(_, &k)| k == s)
            .map(|(v, _)| v.x)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let means = [0, 1].map(|s| mean_vx(&set.velocities, &set.species, s));
    for (v, &s) in set.velocities.iter_mut().zip(&set.species) {
        let target = if s == 0 { drift / 2.0 } else { -drift / 2.0 };
        v.x += target - means[s as usize];
    }
    let table = SpeciesPairTable::from_rows(vec![
        vec![gamma_within, gamma_between],
        vec![gamma_between, gamma_within],
    ])
    .unwrap();
    let weight = PowerLaw::new(1.0).unwrap();
    let mut sim = Simulation::builder(b)
        .particles(set)
        .pair_force(NoForce)
        .thermostat(MixtureThermostat::new(table, kt, 1.0, weight).unwrap())
        .integrator(integrator)
        .time_step(dt)
        .seed(4)
        .build()
        .unwrap();
    sim.run(steps).unwrap();
    let p = sim.particles();
    let u = mean_vx(p.velocities(), p.species(), 0) - mean_vx(p.velocities(), p.species(), 1);
    let n0 = p.len() as f64 / 2.0;
    let (rho, c, t) = (density / 2.0, std::f64::consts::PI / 6.0, dt * steps as f64);
    let rate = gamma_between * 2.0 * rho * c;
    let expected = drift * (-rate * t).exp();
    let noise = 2.0 / n0 * (2.0 * gamma_between * kt * n0 * rho * c * t).sqrt();
    let bias = expected * rate * t * rate * dt / 2.0;
    assert!(
        (u - expected).abs() < 4.0 * noise + bias,
        "U = {u} after t = {t}, expected {expected} +- {noise} (bias {bias})"
    );
}

// ---------------------------------------------------------------------------------------------
// (f) counter-based noise
// ---------------------------------------------------------------------------------------------

#[test]
fn noise_is_symmetric_in_the_pair_and_differs_between_keys() {
    let stream = NoiseStream::new(2024);
    assert_eq!(stream.seed(), 2024);
    let other_seed = NoiseStream::new(2025);
    let mut values = Vec::new();
    for k in 0..1000u32 {
        let (step, a, b) = (u64::from(k) * 7 + 3, k * 13 % 997, k * 31 % 1009 + 1000);
        let noise = stream.at_step(step, 0.01);
        let g = noise.pair(a, b).gaussian();
        let u = noise.pair(a, b).uniform();
        assert_eq!(g.to_bits(), noise.pair(b, a).gaussian().to_bits());
        assert_eq!(u.to_bits(), noise.pair(b, a).uniform().to_bits());
        assert_ne!(g, stream.at_step(step + 1, 0.01).pair(a, b).gaussian());
        assert_ne!(g, other_seed.at_step(step, 0.01).pair(a, b).gaussian());
        assert_ne!(g, noise.pair(a, b + 1).gaussian());
        assert_ne!(g, noise.pair(a + 1, b).gaussian());
        // The time step only scales: xi is the same. `1 / sqrt(dt)` for dt = 0.04 is 5 to
        // within the representation error of 0.04 (halved by the root) and two roundings:
        // 1.25 eps relative; allow 2 eps.
        let coarse = stream.at_step(step, 0.04).pair(a, b);
        assert_eq!(coarse.gaussian(), g);
        assert!((coarse.inv_sqrt_dt() - 5.0).abs() <= 2.0 * EPS * 5.0);
        values.push(g.to_bits());
    }
    values.sort_unstable();
    values.dedup();
    assert_eq!(values.len(), 1000, "1000 keys give 1000 different numbers");
}

/// Moments of `N = 200 000` draws over distinct (step, pair) keys, each within 5 standard
/// errors of its exact value. For draws of mean 0 and variance 1:
/// * the sample mean has SE `1 / sqrt(N)`;
/// * `mean(x^2)` has SE `sqrt((E x^4 - 1) / N)`: `E x^4 = 3` for the Gaussian, so
///   `sqrt(2 / N)`; `E x^4 = (sqrt 3)^4 / 5 = 9/5` for the uniform on `[-sqrt 3, sqrt 3)`, so
///   `sqrt(0.8 / N)`;
/// * `mean(x^4)` has SE `sqrt((E x^8 - (E x^4)^2) / N)`: `sqrt((105 - 9) / N)` Gaussian,
///   `sqrt((81/9 - 81/25) / N)` uniform. This pins the shape, not only the variance.
fn check_moments(name: &str, draws: &[f64], fourth: f64, eighth: f64) {
    let n = draws.len() as f64;
    let mean = draws.iter().sum::<f64>() / n;
    let m2 = draws.iter().map(|x| x * x).sum::<f64>() / n;
    let m4 = draws.iter().map(|x| x.powi(4)).sum::<f64>() / n;
    let se_mean = (1.0 / n).sqrt();
    let se_m2 = ((fourth - 1.0) / n).sqrt();
    let se_m4 = ((eighth - fourth * fourth) / n).sqrt();
    println!(
        "{name}: mean {mean:.5} (SE {se_mean:.5}), <x^2> {m2:.5} (SE {se_m2:.5}), \
         <x^4> {m4:.4} (exact {fourth}, SE {se_m4:.4})"
    );
    assert!(mean.abs() < 5.0 * se_mean, "{name} mean {mean}");
    assert!((m2 - 1.0).abs() < 5.0 * se_m2, "{name} variance {m2}");
    assert!(
        (m4 - fourth).abs() < 5.0 * se_m4,
        "{name} fourth moment {m4}"
    );
}

const DRAWS: u32 = 200_000;

#[test]
fn noise_moments_gaussian_and_uniform() {
    let stream = NoiseStream::new(77);
    let mut gaussian = Vec::with_capacity(DRAWS as usize);
    let mut uniform = Vec::with_capacity(DRAWS as usize);
    let bound = 3f64.sqrt();
    for k in 0..DRAWS {
        // 200 steps x 1000 pairs of structured, neighboring ids.
        let step = stream.at_step(u64::from(k / 1000), 0.01);
        let pair = step.pair(k % 1000, k % 1000 + 1 + (k % 7));
        gaussian.push(pair.gaussian());
        let u = pair.uniform();
        assert!(
            (-bound..bound).contains(&u),
            "uniform draw {u} outside [-sqrt 3, sqrt 3)"
        );
        uniform.push(u);
    }
    check_moments("gaussian", &gaussian, 3.0, 105.0);
    check_moments("uniform", &uniform, 9.0 / 5.0, 9.0);
}

/// The correlation of two series of (nearly) zero-mean unit-variance draws; for independent
/// draws its SE is `1 / sqrt(N)`, so it must be within `5 / sqrt(N)` of zero.
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

#[test]
fn noise_is_uncorrelated_between_steps_pairs_and_seeds() {
    let n = DRAWS as usize;
    let stream = NoiseStream::new(5);
    let series = |stream: NoiseStream, a: u32, b: u32, uniform: bool| -> Vec<f64> {
        (0..=n as u64)
            .map(|t| {
                let p = stream.at_step(t, 0.01).pair(a, b);
                if uniform { p.uniform() } else { p.gaussian() }
            })
            .collect()
    };
    let limit = 5.0 / (n as f64).sqrt();
    for uniform in [false, true] {
        let x = series(stream, 3, 4, uniform);
        let lag1 = correlation(&x[..n], &x[1..]);
        let neighbor_pair = correlation(&x[..n], &series(stream, 3, 5, uniform)[..n]);
        let neighbor_seed = correlation(&x[..n], &series(NoiseStream::new(6), 3, 4, uniform)[..n]);
        println!(
            "uniform = {uniform}: lag-1 {lag1:.5}, pair (3,4)-(3,5) {neighbor_pair:.5}, \
             seed 5-6 {neighbor_seed:.5}, limit {limit:.5}"
        );
        assert!(lag1.abs() < limit, "lag-1 correlation {lag1}");
        assert!(
            neighbor_pair.abs() < limit,
            "pair correlation {neighbor_pair}"
        );
        assert!(
            neighbor_seed.abs() < limit,
            "seed correlation {neighbor_seed}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// (g) determinism
// ---------------------------------------------------------------------------------------------

fn build_fluid<S: Space>(edge: f64, density: f64, seed: u64) -> DpdSimulation<S> {
    let periodic_box = PeriodicBox::<S>::cubic(edge).unwrap();
    Simulation::builder(periodic_box)
        .particles(ParticleSet::random_fluid(&periodic_box, density, 1.0, 21).unwrap())
        .pair_force(SoftRepulsion::new(25.0, 1.0).unwrap())
        .thermostat(
            DpdThermostat::from_gamma_and_temperature(4.5, 1.0, 1.0, PowerLaw::new(2.0).unwrap())
                .unwrap(),
        )
        .integrator(VelocityVerlet::groot_warren(0.65).unwrap())
        .time_step(0.04)
        .seed(seed)
        .build()
        .unwrap()
}

/// Positions and velocities as bits, in id order (independent of the cell sorting).
fn state_bits<S: Space>(sim: &DpdSimulation<S>) -> Vec<u64> {
    let p = sim.particles();
    let mut bits = Vec::new();
    for k in slots_by_id(sim) {
        for axis in 0..S::DIM {
            bits.push(p.positions()[k][axis].to_bits());
            bits.push(p.velocities()[k][axis].to_bits());
        }
    }
    bits
}

/// Two identically built runs agree bit for bit after 300 steps; so does a clone taken half
/// way and continued (a restart); a different noise seed gives a different trajectory (so the
/// comparison is not vacuous).
fn runs_are_deterministic<S: Space>(edge: f64, density: f64) {
    let mut a = build_fluid::<S>(edge, density, 1);
    let mut b = build_fluid::<S>(edge, density, 1);
    let mut c = build_fluid::<S>(edge, density, 2);
    a.run(150).unwrap();
    let mut restarted = a.clone();
    a.run(150).unwrap();
    restarted.run(150).unwrap();
    b.run(300).unwrap();
    c.run(300).unwrap();
    assert_eq!(a.current_step(), 300);
    assert!(
        a.neighbor_builds() > 1,
        "the cell order changed during the run"
    );
    assert_eq!(state_bits(&a), state_bits(&b));
    assert_eq!(state_bits(&a), state_bits(&restarted));
    assert_ne!(state_bits(&a), state_bits(&c));
}

macro_rules! dimension_tests {
    ($module:ident, $space:ty) => {
        mod $module {
            use super::*;

            #[test]
            fn momentum_is_conserved_to_round_off() {
                if <$space>::DIM == 2 {
                    momentum_is_conserved::<$space>(6.0, 9.0, 57.23 / 9.0, 3.0, 0.5, 0.02, 400)
                } else {
                    momentum_is_conserved::<$space>(5.0, 3.0, 25.0, 3.0, 2.0, 0.04, 400)
                }
                .unwrap();
            }

            #[test]
            fn user_defined_force_is_used() {
                user_force_is_used::<$space>();
            }

            #[test]
            fn user_defined_weight_is_used() {
                user_weight_is_used::<$space>();
            }

            #[test]
            fn user_defined_parts_run_in_a_fluid() {
                user_parts_run_in_a_fluid::<$space>(5.0, 3.0);
            }

            #[test]
            fn species_reach_the_pair_force() {
                species_reach_the_pair_loop::<$space>();
            }

            #[test]
            fn dissipative_force_opposes_approach_in_a_simulation() {
                dissipative_force_in_a_simulation::<$space>();
            }

            #[test]
            fn identical_runs_are_bit_identical() {
                runs_are_deterministic::<$space>(5.0, 3.0);
            }
        }
    };
}

dimension_tests!(d2, D2);
dimension_tests!(d3, D3);
