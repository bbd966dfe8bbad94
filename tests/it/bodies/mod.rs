//! Simulations with rigid bodies (the spring model of section 3, eqs 18-23), in 2D (the paper's
//! 4-constituent discs at n = 9) and 3D (cubes of 8 constituents in the Groot-Warren fluid at
//! n = 3), each against an independent oracle:
//!
//! 1. A lone free body, reaction coupling, no thermostat: energy conserved to O(dt^2) (the
//!    error falls by 4 when dt halves), momentum to round-off, angular momentum to round-off
//!    and the rounding of the body's torque to its fixed-point grid.
//! 2. Equipartition: with the reaction coupling (a Hamiltonian system thermostatted by DPD
//!    pairs) the extension variance is `kT / H` per component and the particles', bodies'
//!    translational and rotational temperatures are `kT`, each within its block-averaged
//!    statistical error; with the paper's coupling the body translational temperature is near
//!    `kT`, and the rotational temperature and extension are recorded, not asserted to be kT.
//! 3. Momentum to round-off: particles + bodies with the reaction coupling, particles alone
//!    with the paper's.
//! 4. Bit-identical trajectories at 1, 2 and 3 threads, and through a checkpoint restart (in
//!    memory and through the file).
//! 5. Every build error, with nothing built.
//! 6. A user-defined tether law (FENE) is used: its energy is the potential's and is conserved.
//!
//! Run with `--nocapture` to see the measured numbers.

use crate::common;
mod rigid_bodies;

use dpd::body::{
    BodySet, BodyShape, BodyState, Coupling, HarmonicTether, PAPER_SITE_RADIUS_RATIO, Placement,
    Suspension, Tether,
};
use dpd::observe::TimeSeries;
use dpd::params::mean_spacing;
use dpd::prelude::*;
use dpd::simulation::Checkpoint;
use glam::{DVec2, DVec3};

const EPS: f64 = f64::EPSILON;
/// The paper's spring stiffness.
const H: f64 = 3000.0;

/// The tests' random inputs, from fixed seeds.
struct Rng(rand_xoshiro::Xoshiro256PlusPlus);

impl Rng {
    fn new(seed: u64) -> Self {
        Self(rand::SeedableRng::seed_from_u64(seed))
    }
    fn uniform(&mut self) -> f64 {
        rand::distr::Distribution::sample(&rand::distr::StandardUniform, &mut self.0)
    }
    fn normal(&mut self) -> f64 {
        rand::distr::Distribution::sample(&rand_distr::StandardNormal, &mut self.0)
    }
}

/// What the generic tests need of a dimension: the colloid and fluid of the tests, and random
/// vectors, angular quantities and rotations.
trait Fixture: Space {
    const NAME: &'static str;
    /// The colloid of the equipartition and determinism tests.
    fn colloid() -> BodyShape<Self>;
    /// A larger body for the lone-body tests, whose rotation is not negligible.
    fn lone_shape() -> BodyShape<Self>;
    /// A resolved colloid of radius `radius`, filled at the fluid's density.
    fn filled(radius: f64) -> BodyShape<Self>;
    /// The number density `n`.
    fn density() -> f64;
    /// The conservative repulsion `a`.
    fn repulsion() -> f64;
    /// The thermostat (kT = 1, rc = 1, s = 1/2).
    fn thermostat() -> DpdThermostat<PowerLaw>;
    fn vector(rng: &mut Rng) -> Self::Vector;
    fn angular(rng: &mut Rng) -> Self::Angular;
    fn rotation(rng: &mut Rng) -> Self::Rotation;
    fn norm(v: Self::Vector) -> f64 {
        Self::dot(v, v).sqrt()
    }
    fn angular_norm(a: Self::Angular) -> f64 {
        Self::angular_dot(a, a).sqrt()
    }
}

impl Fixture for D2 {
    const NAME: &'static str = "2D";
    fn colloid() -> BodyShape<D2> {
        BodyShape::<D2>::paper_disc(4, 9.0).expect("disc")
    }
    fn lone_shape() -> BodyShape<D2> {
        BodyShape::<D2>::disc(5, 0.4).expect("disc")
    }
    fn filled(radius: f64) -> BodyShape<D2> {
        BodyShape::<D2>::filled_disc(radius, Self::density()).expect("filled disc")
    }
    fn density() -> f64 {
        9.0
    }
    fn repulsion() -> f64 {
        // eq 30 at n = 9, rc = 1, kT = 1.
        57.23 / 9.0
    }
    fn thermostat() -> DpdThermostat<PowerLaw> {
        DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, PowerLaw::new(0.5).expect("w"))
            .expect("thermostat")
    }
    fn vector(rng: &mut Rng) -> DVec2 {
        DVec2::new(rng.normal(), rng.normal())
    }
    fn angular(rng: &mut Rng) -> f64 {
        rng.normal()
    }
    fn rotation(rng: &mut Rng) -> f64 {
        std::f64::consts::TAU * rng.uniform()
    }
}

impl Fixture for D3 {
    const NAME: &'static str = "3D";
    fn colloid() -> BodyShape<D3> {
        // The paper's site radius, a quarter of the mean spacing.
        let radius = PAPER_SITE_RADIUS_RATIO * mean_spacing::<D3>(3.0).expect("spacing");
        BodyShape::<D3>::cube(radius, false).expect("cube")
    }
    fn lone_shape() -> BodyShape<D3> {
        // An asymmetric body (three different moments), so that the free rotation is not trivial.
        BodyShape::<D3>::from_sites(vec![
            DVec3::new(0.4, 0.0, 0.0),
            DVec3::new(-0.4, 0.0, 0.0),
            DVec3::new(0.0, 0.25, 0.0),
            DVec3::new(0.0, -0.25, 0.0),
            DVec3::new(0.0, 0.0, 0.15),
            DVec3::new(0.0, 0.0, -0.15),
        ])
        .expect("shape")
    }
    fn filled(radius: f64) -> BodyShape<D3> {
        BodyShape::<D3>::filled_sphere(radius, Self::density()).expect("filled sphere")
    }
    fn density() -> f64 {
        3.0
    }
    fn repulsion() -> f64 {
        25.0
    }
    fn thermostat() -> DpdThermostat<PowerLaw> {
        common::groot_warren_thermostat(0.5)
    }
    fn vector(rng: &mut Rng) -> DVec3 {
        DVec3::new(rng.normal(), rng.normal(), rng.normal())
    }
    fn angular(rng: &mut Rng) -> DVec3 {
        Self::vector(rng)
    }
    fn rotation(rng: &mut Rng) -> glam::DQuat {
        D3::rotation_from_normals([rng.normal(), rng.normal(), rng.normal(), rng.normal()])
    }
}

/// The total angular momentum about the origin: particles `r x m v` (unit masses), bodies
/// `R x M V` plus their own, turned into the box frame. Positions are used as they are, so the
/// body must stay away from the periodic boundary.
fn angular_momentum<S: Fixture, B: Tether>(
    sim: &Simulation<S, SoftRepulsion, NoThermostat, VelocityVerlet, B>,
) -> S::Angular {
    let p = sim.particles();
    let mut total = S::Angular::default();
    for (&r, &v) in p.positions().iter().zip(p.velocities()) {
        total += S::cross(r, v);
    }
    let b = sim.bodies();
    for k in 0..b.len() {
        total += S::cross(b.positions()[k], b.velocities()[k] * b.masses()[k]);
        total += S::to_box_frame(b.orientations()[k], b.angular_momenta()[k]);
    }
    total
}

/// One body of `S::lone_shape()` in the middle of a box of edge 10, its constituents (the only
/// particles) displaced from their sites by about `displacement` and moving with the body's
/// rigid velocity plus about `jitter`; the body translating and turning.
fn lone_body<S: Fixture>(
    seed: u64,
    displacement: f64,
    jitter: f64,
) -> (ParticleSet<S>, BodySet<S>) {
    let mut rng = Rng::new(seed);
    let edge = 10.0;
    let shape = S::lone_shape();
    let centre = S::splat(0.5 * edge);
    let q = S::rotation(&mut rng);
    let velocity = S::vector(&mut rng) * 0.2;
    let angular_momentum = S::angular(&mut rng) * 0.3;
    let body = BodyState::<S> {
        shape: 0,
        position: centre,
        orientation: q,
        velocity,
        angular_momentum,
        constituents: (0..shape.len() as u32).collect(),
    };
    let set = BodySet {
        shapes: vec![shape],
        bodies: vec![body],
    };
    let b = PeriodicBox::<S>::cubic(edge).expect("box");
    // The body's angular velocity in the box frame, from a throwaway simulation's bodies.
    let probe = Simulation::builder(b)
        .particles(ParticleSet {
            positions: set.site_positions(&b).map(|(_, r)| r).collect(),
            velocities: vec![S::zero(); set.constituent_count()],
            species: vec![0; set.constituent_count()],
        })
        .pair_force(SoftRepulsion::new(0.0, 1.0).expect("force"))
        .bodies(set.clone())
        .time_step(0.001)
        .build()
        .expect("probe");
    let w = probe.bodies().angular_velocity(0);
    let mut particles = ParticleSet {
        positions: Vec::new(),
        velocities: Vec::new(),
        species: Vec::new(),
    };
    for (_, site) in set.site_positions(&b) {
        particles
            .positions
            .push(site + S::vector(&mut rng) * displacement);
        particles
            .velocities
            .push(velocity + S::angular_cross(w, site - centre) + S::vector(&mut rng) * jitter);
        particles.species.push(0);
    }
    (particles, set)
}

/// The energy, momentum and angular momentum drifts of a lone body over time `duration` at
/// time step `dt`: the largest `|E - E0|`, `|P - P0|`, `|L - L0|` seen at any step, and the
/// round-off bounds for the last two.
struct Drifts {
    /// The initial total energy.
    e0: f64,
    energy: f64,
    momentum: f64,
    momentum_bound: f64,
    angular: f64,
    angular_bound: f64,
}

fn lone_body_drifts<S: Fixture, B: Tether>(
    tether: B,
    a: f64,
    dt: f64,
    duration: f64,
    displacement: f64,
) -> Drifts {
    let (particles, set) = lone_body::<S>(11, displacement, 0.5);
    let b = PeriodicBox::<S>::cubic(10.0).expect("box");
    let mut sim = Simulation::builder(b)
        .particles(particles)
        .pair_force(SoftRepulsion::new(a, 1.0).expect("force"))
        .bodies(set)
        .coupling(Coupling::Reaction)
        .tether(tether)
        .time_step(dt)
        .build()
        .expect("simulation");
    let energy = |sim: &Simulation<S, SoftRepulsion, NoThermostat, VelocityVerlet, B>| {
        sim.kinetic_energy() + sim.potential_energy()
    };
    let (e0, p0, l0) = (energy(&sim), sim.momentum(), angular_momentum(&sim));
    let steps = (duration / dt).round() as u64;
    let mut d = Drifts {
        e0,
        energy: 0.0,
        momentum: 0.0,
        momentum_bound: 0.0,
        angular: 0.0,
        angular_bound: 0.0,
    };
    let mut largest_force: f64 = 0.0;
    let mut largest_momentum: f64 = 0.0;
    for _ in 0..steps {
        sim.step().expect("step");
        d.energy = d.energy.max((energy(&sim) - e0).abs());
        d.momentum = d.momentum.max(S::norm(sim.momentum() - p0));
        d.angular = d.angular.max(S::angular_norm(angular_momentum(&sim) - l0));
        let p = sim.particles();
        for (&f, &v) in p.forces().iter().zip(p.velocities()) {
            largest_force = largest_force.max(S::norm(f));
            largest_momentum = largest_momentum.max(S::norm(v));
        }
        let bodies = sim.bodies();
        largest_momentum =
            largest_momentum.max(S::norm(bodies.velocities()[0]) * bodies.masses()[0]);
    }
    // Round-off: each of the N = p + 1 momenta (particles and the body) is rounded at each of
    // the two kicks of a step, by about eps (|m v| + |F| dt); the errors of equal and opposite
    // forces do not cancel, so they add up over the steps (a random walk would be sqrt(steps),
    // the linear sum is the bound). The angular momentum's lever arms are at most the box edge.
    // Besides, the body's torque is summed in fixed point, each constituent's term rounded to
    // 2^-31 (half the grid), and the rounded tether force it gets is parallel to its extension
    // d (|d| < 1) to 2^-35 |d|: each step's change of the angular momentum (dt times a torque)
    // is off by dt 2^-30 per constituent at most.
    let n = (sim.particles().len() + 1) as f64;
    d.momentum_bound = 2.0 * steps as f64 * n * EPS * (largest_momentum + largest_force * dt);
    let constituents = sim.bodies().constituents(0).len() as f64;
    d.angular_bound =
        10.0 * 2.0 * d.momentum_bound + steps as f64 * dt * constituents * 2f64.powi(-30);
    d
}

/// (Item 1.) A lone free body: energy to O(dt^2), momentum to round-off, angular momentum to
/// round-off and the torque's grid.
fn lone_body_conserves<S: Fixture>(a: f64) {
    // omega^2 = H (1/m + p/M) = 2 H for the default body mass: omega dt = 0.155 at dt = 0.002.
    let duration = 2.0;
    let coarse = lone_body_drifts::<S, _>(HarmonicTether::default(), a, 0.002, duration, 0.02);
    let fine = lone_body_drifts::<S, _>(HarmonicTether::default(), a, 0.001, duration, 0.02);
    let ratio = coarse.energy / fine.energy;
    println!(
        "{} lone body, a = {a}: max |dE| {:.3e} (dt 0.002), {:.3e} (dt 0.001), ratio {ratio:.3} (E0 {:.3}); \
         |dP| {:.2e} (bound {:.2e}); |dL| {:.2e} (bound {:.2e})",
        S::NAME,
        coarse.energy,
        fine.energy,
        coarse.e0,
        fine.momentum,
        fine.momentum_bound,
        fine.angular,
        fine.angular_bound
    );
    // Velocity Verlet's energy error on a harmonic oscillation of energy E is (omega dt)^2 E / 4
    // at most: the ratio of the maxima is 4 up to O(dt^2) corrections, and the error is below
    // (omega dt)^2 E0 / 2 (E0, the total, bounds the oscillations' energy; the factor 2 leaves
    // room for the pair forces' and the rotation's share of the stiffness).
    assert!((3.6..4.4).contains(&ratio), "dt^2 scaling: ratio {ratio}");
    let omega2_dt2 = 2.0 * H * 0.002 * 0.002;
    assert!(
        coarse.energy < 0.5 * omega2_dt2 * coarse.e0,
        "energy error {} of E0 = {}",
        coarse.energy,
        coarse.e0
    );
    for d in [&coarse, &fine] {
        assert!(d.momentum <= d.momentum_bound, "momentum {}", d.momentum);
        assert!(
            d.angular <= d.angular_bound,
            "angular momentum {}",
            d.angular
        );
    }
}

#[test]
fn lone_body_conserves_energy_momentum_and_angular_momentum_d2() {
    lone_body_conserves::<D2>(0.0);
}

#[test]
fn lone_body_conserves_energy_momentum_and_angular_momentum_d3() {
    // With the constituents repelling one another too (central forces conserve all three).
    lone_body_conserves::<D3>(0.0);
    lone_body_conserves::<D3>(25.0);
}

// ---------------------------------------------------------------------------------------------
// 2. Equipartition.

/// A suspension of colloids of `shape` at volume fraction `phi` in a box of edge `edge`, in
/// the fluid of `S`, driven by `coupling`, at time step `dt`.
fn suspension<S: Fixture>(
    shape: BodyShape<S>,
    edge: f64,
    phi: f64,
    coupling: Coupling,
    dt: f64,
    seed: u64,
    threads: usize,
) -> DpdSimulation<S> {
    let b = PeriodicBox::<S>::cubic(edge).expect("box");
    let s = Suspension::builder(b, shape, S::density())
        .volume_fraction(phi)
        .placement(Placement::Lattice)
        .cutoff(1.0)
        .seed(seed)
        .build()
        .expect("suspension");
    Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .pair_force(SoftRepulsion::new(S::repulsion(), 1.0).expect("force"))
        .thermostat(S::thermostat())
        .coupling(coupling)
        .time_step(dt)
        .seed(seed)
        .threads(threads)
        .build()
        .expect("simulation")
}

/// A mean and its standard error from block averaging (Flyvbjerg-Petersen with a plateau test),
/// or, where the series is too short for the plateau to show, from the spread of the means of
/// 8 equal batches (longer than the correlation time in every case measured here: t = 15 for
/// the 3D run).
#[derive(Debug, Clone, Copy)]
struct Estimate {
    mean: f64,
    error: f64,
}

impl Estimate {
    fn of(series: &TimeSeries) -> Self {
        let Ok(blocks) = series.block_average() else {
            let samples = series.samples();
            let size = samples.len() / 8;
            let means: Vec<f64> = samples
                .chunks_exact(size)
                .map(|c| c.iter().sum::<f64>() / size as f64)
                .collect();
            let mean = means.iter().sum::<f64>() / 8.0;
            let variance = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / 7.0;
            return Self {
                mean,
                error: (variance / 8.0).sqrt(),
            };
        };
        Self {
            mean: blocks.mean,
            error: blocks.standard_error,
        }
    }
    /// How many standard errors the mean is from `expected`.
    fn deviation(&self, expected: f64) -> f64 {
        (self.mean - expected) / self.error
    }
}

impl std::fmt::Display for Estimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.5} +- {:.5}", self.mean, self.error)
    }
}

/// What a run of a suspension measures.
struct Equipartition {
    particles: Estimate,
    translation: Estimate,
    rotation: Estimate,
    /// The variance of the extension about each constituent's mean (in its body's frame), per
    /// component.
    extension_variance: Estimate,
    /// `<delta . F_C> / (d H)`: the share of the conservative pair forces on the constituents in
    /// the variance (see [`measure`]).
    pair_correction: Estimate,
    /// The variance less that share, `kT / H` exactly in the canonical ensemble.
    corrected_variance: Estimate,
    /// The mean squared extension `<|d|^2>` (not per component, the mean included).
    mean_squared_extension: Estimate,
    /// The largest drift of the particles' momentum and of particles + bodies.
    particle_momentum_drift: f64,
    total_momentum_drift: f64,
    /// The round-off bound on those drifts.
    momentum_bound: f64,
}

/// The conservative pair force on particle `id`, summed by brute force over every other
/// particle (an oracle independent of the pair loop).
fn conservative_force<S: Fixture>(sim: &DpdSimulation<S>, id: u32) -> S::Vector {
    let p = sim.particles();
    let b = sim.periodic_box();
    let slot = p.slot_of_id()[id as usize] as usize;
    let ri = p.positions()[slot];
    let a = S::repulsion();
    let mut f = S::zero();
    for (j, &rj) in p.positions().iter().enumerate() {
        let d = b.minimum_image(ri - rj);
        let r2 = S::dot(d, d);
        if j != slot && r2 < 1.0 {
            let r = r2.sqrt();
            f += d * (a * (1.0 - r) / r);
        }
    }
    f
}

/// Runs `sim` for `equilibration` steps, then samples every `every` steps `samples` times.
///
/// The extension variance about each constituent's mean in its body's frame is not exactly
/// `kT / H` per component: in the canonical ensemble, integrating by parts in the constituent's
/// Cartesian position `r_i` at fixed body coordinates gives, for `delta_i` the extension less its
/// mean (a function of the body's coordinates alone), `<delta_i . dV/dr_i> = d kT` with
/// `dV/dr_i = H d_i - F_C,i`, so that `H <|delta_i|^2> = d kT + <delta_i . F_C,i>`: the
/// conservative pair forces on the constituent add to the springs' stiffness. That share is
/// measured here with the conservative force by brute force, and the variance less it is the
/// exact `kT / H` (up to velocity Verlet's harmonic bias).
fn measure<S: Fixture>(
    sim: &mut DpdSimulation<S>,
    equilibration: u64,
    every: u64,
    samples: usize,
) -> Equipartition {
    sim.run(equilibration).expect("equilibration");
    let (p0, total0) = (sim.particle_momentum(), sim.momentum());
    let mut series = [(); 4].map(|_| TimeSeries::new());
    let mut extensions: Vec<Vec<S::Vector>> = Vec::with_capacity(samples);
    let mut pair_forces: Vec<Vec<S::Vector>> = Vec::with_capacity(samples);
    let (mut particle_drift, mut total_drift): (f64, f64) = (0.0, 0.0);
    let mut largest_force: f64 = 0.0;
    let mut largest_momentum: f64 = 0.0;
    for _ in 0..samples {
        for _ in 0..every {
            sim.step().expect("step");
            particle_drift = particle_drift.max(S::norm(sim.particle_momentum() - p0));
            total_drift = total_drift.max(S::norm(sim.momentum() - total0));
        }
        let p = sim.particles();
        for (&f, &v) in p.forces().iter().zip(p.velocities()) {
            largest_force = largest_force.max(S::norm(f));
            largest_momentum = largest_momentum.max(S::norm(v));
        }
        series[0].push(sim.kinetic_temperature());
        series[1].push(sim.body_translational_temperature().expect("bodies"));
        series[2].push(sim.bodies().rotational_temperature().expect("bodies"));
        series[3].push(sim.mean_squared_extension().expect("bodies"));
        // Into each body's frame, where a constituent's mean extension stands still.
        let bodies = sim.bodies();
        let per_body = bodies.constituents(0).len();
        let to_body = |i: usize, v: S::Vector| {
            S::rotate(S::inverse_rotation(bodies.orientations()[i / per_body]), v)
        };
        let frame: Vec<S::Vector> = sim
            .tether_extensions()
            .enumerate()
            .map(|(i, d)| to_body(i, d))
            .collect();
        extensions.push(frame);
        let forces = (0..bodies.len())
            .flat_map(|k| bodies.constituents(k).iter().copied())
            .enumerate()
            .map(|(i, id)| to_body(i, conservative_force(sim, id)))
            .collect();
        pair_forces.push(forces);
    }
    let n = extensions[0].len();
    let means: Vec<S::Vector> = (0..n)
        .map(|i| extensions.iter().fold(S::zero(), |a, e| a + e[i]) * (1.0 / samples as f64))
        .collect();
    let per_component = 1.0 / (n * S::DIM) as f64;
    let variance: TimeSeries = extensions
        .iter()
        .map(|e| {
            e.iter()
                .zip(&means)
                .map(|(&d, &m)| S::dot(d - m, d - m))
                .sum::<f64>()
                * per_component
        })
        .collect();
    let virial: TimeSeries = extensions
        .iter()
        .zip(&pair_forces)
        .map(|(e, f)| {
            e.iter()
                .zip(&means)
                .zip(f)
                .map(|((&d, &m), &f)| S::dot(d - m, f))
                .sum::<f64>()
                * per_component
                / H
        })
        .collect();
    let corrected: TimeSeries = variance
        .samples()
        .iter()
        .zip(virial.samples())
        .map(|(v, c)| v - c)
        .collect();
    // Round-off, as for the lone body: N momenta, each rounded by eps (|m v| + |F| dt) at the
    // two kicks of every step, the body momenta (about sqrt(p) times a particle's) counted with
    // their constituents.
    let steps = every * samples as u64;
    let count = (sim.particles().len() + sim.bodies().len()) as f64;
    let bound =
        2.0 * steps as f64 * count * EPS * (largest_momentum + largest_force * sim.time_step());
    Equipartition {
        particles: Estimate::of(&series[0]),
        translation: Estimate::of(&series[1]),
        rotation: Estimate::of(&series[2]),
        extension_variance: Estimate::of(&variance),
        pair_correction: Estimate::of(&virial),
        corrected_variance: Estimate::of(&corrected),
        mean_squared_extension: Estimate::of(&series[3]),
        particle_momentum_drift: particle_drift,
        total_momentum_drift: total_drift,
        momentum_bound: bound,
    }
}

fn report<S: Fixture>(what: &str, e: &Equipartition) {
    println!(
        "{} {what}: kT particles {}, bodies translation {}, rotation {}; extension variance per \
         component {:.4e} +- {:.1e}, less the pair share {:.4e} +- {:.1e}: {:.4e} +- {:.1e} \
         (kT / H = {:.4e}); <|d|^2> {:.4e} +- {:.1e} (d kT / H = {:.4e}); \
         momentum drift: particles {:.2e}, with bodies {:.2e} (round-off bound {:.2e})",
        S::NAME,
        e.particles,
        e.translation,
        e.rotation,
        e.extension_variance.mean,
        e.extension_variance.error,
        e.pair_correction.mean,
        e.pair_correction.error,
        e.corrected_variance.mean,
        e.corrected_variance.error,
        1.0 / H,
        e.mean_squared_extension.mean,
        e.mean_squared_extension.error,
        S::DIM as f64 / H,
        e.particle_momentum_drift,
        e.total_momentum_drift,
        e.momentum_bound,
    );
}

/// The velocity-Verlet bias of a harmonic mode's `<x^2>`, `1 / (1 - (omega dt)^2 / 4)`, at the
/// constituents' slowest (`omega^2 = H / m`, the body not moving) and fastest (`H (1/m + p/M)`,
/// the body recoiling) modes with the reaction coupling and `M = p m`.
fn verlet_bias_range(dt: f64) -> (f64, f64) {
    let bias = |omega2: f64| 1.0 / (1.0 - omega2 * dt * dt / 4.0);
    (bias(H), bias(2.0 * H))
}

/// (Items 2 and 3.) The reaction coupling is Hamiltonian and the DPD pairs thermostat it: every
/// temperature is kT and the extension variance (less the pair forces' share) is kT / H, each
/// within 4 standard errors from block averaging (fixed seeds; 4 sigma leaves a one-in-15000
/// chance per quantity for a correct code to fail on a new seed), the variance also within
/// velocity Verlet's bias band. Momentum of particles and bodies to round-off.
fn reaction_coupling_is_canonical<S: Fixture>(edge: f64, phi: f64, samples: usize) {
    let dt = 0.002;
    let mut sim = suspension::<S>(S::colloid(), edge, phi, Coupling::Reaction, dt, 5, 1);
    let e = measure(&mut sim, 500, 10, samples);
    report::<S>("reaction coupling, dt = 0.002", &e);
    for (what, t) in [
        ("particles", e.particles),
        ("body translation", e.translation),
        ("body rotation", e.rotation),
    ] {
        assert!(t.deviation(1.0).abs() < 4.0, "{what}: kT = {t}");
    }
    let (low, high) = verlet_bias_range(dt);
    let v = e.corrected_variance;
    assert!(
        v.mean > low / H - 4.0 * v.error && v.mean < high / H + 4.0 * v.error,
        "extension variance less the pair share {v}, expected kT / H = {:.4e} times {low:.4} to {high:.4}",
        1.0 / H
    );
    // The pair share is what makes the raw variance exceed kT / H: positive, and the raw
    // variance within the same band once it is added.
    assert!(e.pair_correction.mean > 4.0 * e.pair_correction.error);
    assert!(e.total_momentum_drift <= e.momentum_bound);
}

#[test]
fn slow_reaction_coupling_is_canonical_d2() {
    // 900 particles, 23 discs; 10 500 steps (t = 21).
    reaction_coupling_is_canonical::<D2>(10.0, 0.1, 1000);
}

#[test]
fn slow_reaction_coupling_is_canonical_d3() {
    // 648 particles, 16 cubes.
    reaction_coupling_is_canonical::<D3>(6.0, 0.2, 6000);
}

/// (Items 2 and 3.) The paper's coupling at the paper's dt = 0.01: what it guarantees. The particles'
/// momentum is conserved to round-off (a body's centre stays its constituents' centroid, so its
/// springs' forces on them sum to zero) and the bodies' translational temperature is kT within
/// 4 standard errors (in the stiff limit a body moves as an object of mass M = p m driven by
/// the DPD forces on its constituents, friction and noise both p times a particle's, which
/// satisfy the fluctuation-dissipation theorem at kT). The rotation and the springs are not
/// thermalized at kT: eq 21's lever arm `r_i - R` feeds the springs' fluctuations into the
/// torque. Measured (seed 5, t = 25): particles kT 1.133 +- 0.003, bodies 0.990 +- 0.006,
/// rotation 4.2 +- 0.1, <|d|^2> = 1.41e-3 against 2 kT / H = 6.7e-4.
#[test]
fn paper_coupling_conserves_particle_momentum_and_body_temperature_d2() {
    let mut sim = suspension::<D2>(D2::colloid(), 10.0, 0.1, Coupling::Paper, 0.01, 5, 1);
    let e = measure(&mut sim, 500, 4, 500);
    report::<D2>("paper coupling, dt = 0.01", &e);
    assert!(e.particle_momentum_drift <= e.momentum_bound);
    let t = e.translation;
    assert!(t.deviation(1.0).abs() < 4.0, "body translation: kT = {t}");
    // Not kT, recorded: the rotation is hot and the springs stretch twice as far.
    assert!(e.rotation.mean > 2.0, "rotation {}", e.rotation);
    assert!(e.mean_squared_extension.mean > 1.5 * 2.0 / H);
}

// ---------------------------------------------------------------------------------------------
// 4. Bit-identical trajectories.

const COUPLINGS: [Coupling; 2] = [Coupling::Paper, Coupling::Reaction];

/// A small suspension: 324 particles and 8 discs (2D) or 192 particles and 5 cubes (3D).
fn small<S: Fixture>(coupling: Coupling, threads: usize) -> DpdSimulation<S> {
    let edge = if S::DIM == 2 { 6.0 } else { 4.0 };
    suspension::<S>(S::colloid(), edge, 0.2, coupling, 0.005, 9, threads)
}

fn same_at_every_thread_count<S: Fixture>() {
    for coupling in COUPLINGS {
        let hashes: Vec<u64> = [1, 2, 3]
            .map(|threads| {
                let mut sim = small::<S>(coupling, threads);
                sim.run(150).expect("run");
                assert_eq!(sim.thread_count(), threads);
                sim.state_hash()
            })
            .to_vec();
        assert!(
            hashes.iter().all(|&h| h == hashes[0]),
            "{coupling:?}: {hashes:x?}"
        );
        // The hash sees the bodies: one more step changes it.
        let mut sim = small::<S>(coupling, 1);
        sim.run(151).expect("run");
        assert_ne!(sim.state_hash(), hashes[0]);
    }
}

#[test]
fn bit_identical_at_any_thread_count_d2() {
    same_at_every_thread_count::<D2>();
}

#[test]
fn bit_identical_at_any_thread_count_d3() {
    same_at_every_thread_count::<D3>();
}

/// Resolved colloids (filled, of radius 1: about 28 sites in 2D, 13 in 3D) at a third of the
/// particles, enough bodies and constituents for the coupling's passes to be shared among 2
/// and 3 threads: the trajectory, every pressure tensor (the tethers' virial) and a restart
/// from a checkpoint are the same bits at 1, 2 and 3 threads.
fn resolved_colloids_same_at_every_thread_count<S: Fixture>() {
    let edge = if S::DIM == 2 { 20.0 } else { 9.0 };
    let run = |coupling, threads, steps| {
        let mut sim = suspension::<S>(S::filled(1.0), edge, 0.33, coupling, 0.005, 9, threads);
        // Beyond two of the coupling's least shares (256 constituents, 16 bodies).
        let b = sim.bodies();
        let constituents: usize = (0..b.len()).map(|k| b.constituents(k).len()).sum();
        assert!(
            b.len() > 16 && constituents > 512,
            "{} in {}",
            constituents,
            b.len()
        );
        let pressures: Vec<_> = (0..steps)
            .filter_map(|step| {
                if step % 7 == 0 {
                    Some(format!("{:?}", sim.step_with_pressure().expect("step")))
                } else {
                    sim.step().expect("step");
                    None
                }
            })
            .collect();
        (sim, pressures)
    };
    for coupling in COUPLINGS {
        let (whole, pressures) = run(coupling, 1, 100);
        for threads in [2, 3] {
            let (sim, other) = run(coupling, threads, 100);
            assert_eq!(
                sim.state_hash(),
                whole.state_hash(),
                "{coupling:?}, {threads}"
            );
            assert_eq!(other, pressures, "{coupling:?}, {threads} threads");
            let (first, _) = run(coupling, threads, 50);
            let mut second = SimulationBuilder::from_checkpoint(first.checkpoint())
                .threads(5 - threads)
                .build()
                .expect("resume");
            second.run(50).expect("second half");
            assert_eq!(
                second.state_hash(),
                whole.state_hash(),
                "{coupling:?}, resumed"
            );
            assert_eq!(second.bodies().forces(), whole.bodies().forces());
            assert_eq!(second.bodies().torques(), whole.bodies().torques());
        }
    }
}

#[test]
fn resolved_colloids_bit_identical_at_any_thread_count_d2() {
    resolved_colloids_same_at_every_thread_count::<D2>();
}

#[test]
fn resolved_colloids_bit_identical_at_any_thread_count_d3() {
    resolved_colloids_same_at_every_thread_count::<D3>();
}

/// 2N steps against N, a checkpoint (in memory and through the file), N more, at 1, 2 and 3
/// threads.
fn restart_is_bit_identical<S: Fixture>() {
    let n = 60;
    let dir = tempfile::tempdir().expect("temporary directory");
    for coupling in COUPLINGS {
        let mut whole = small::<S>(coupling, 1);
        whole.run(2 * n).expect("whole");
        let mut first = small::<S>(coupling, 2);
        first.run(n).expect("first half");
        let path = dir.path().join(format!("{coupling:?}.chk"));
        first.save_checkpoint(&path).expect("save");
        for threads in [1, 2, 3] {
            let loaded =
                Checkpoint::<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>::load(
                    &path,
                )
                .expect("load");
            assert_eq!(loaded, first.checkpoint());
            for checkpoint in [first.checkpoint(), loaded] {
                let mut second = SimulationBuilder::from_checkpoint(checkpoint)
                    .threads(threads)
                    .build()
                    .expect("resume");
                assert_eq!(second.state_hash(), first.state_hash());
                assert_eq!(second.bodies().coupling(), coupling);
                second.run(n).expect("second half");
                assert_eq!(
                    second.state_hash(),
                    whole.state_hash(),
                    "{coupling:?}, {threads} threads"
                );
            }
        }
    }
}

#[test]
fn restart_is_bit_identical_d2() {
    restart_is_bit_identical::<D2>();
}

#[test]
fn restart_is_bit_identical_d3() {
    restart_is_bit_identical::<D3>();
}

// ---------------------------------------------------------------------------------------------
// 5. Errors: typed, nothing built.

/// Two discs of radius 0.5 at `centres` in a 2D box of edge 10, with 8 constituents at their
/// sites and 10 solvent particles; `edit` changes the set before the build.
fn two_discs(
    centres: [DVec2; 2],
    coupling: Coupling,
    dt: f64,
    mass_scale: f64,
    edit: impl FnOnce(&mut BodySet<D2>),
) -> Result<DpdSimulation<D2>, Error> {
    let b = PeriodicBox::<D2>::cubic(10.0)?;
    let disc = BodyShape::<D2>::disc(4, 0.5)?;
    let body = |k: u32| BodyState::<D2> {
        shape: 0,
        position: centres[k as usize],
        orientation: 0.0,
        velocity: DVec2::ZERO,
        angular_momentum: 0.0,
        constituents: (4 * k..4 * k + 4).collect(),
    };
    let mut set = BodySet {
        shapes: vec![disc],
        bodies: vec![body(0), body(1)],
    };
    let mut positions: Vec<DVec2> = set.site_positions(&b).map(|(_, r)| r).collect();
    positions.extend((0..10).map(|k| DVec2::new(0.5 + k as f64, 9.0)));
    edit(&mut set);
    let n = positions.len();
    Simulation::builder(b)
        .particles(ParticleSet {
            positions,
            velocities: vec![DVec2::ZERO; n],
            species: vec![0; n],
        })
        .bodies(set)
        .pair_force(SoftRepulsion::new(D2::repulsion(), 1.0)?)
        .thermostat(D2::thermostat())
        .coupling(coupling)
        .body_mass_scale(mass_scale)
        .time_step(dt)
        .build()
}

const APART: [DVec2; 2] = [DVec2::new(3.0, 3.0), DVec2::new(7.0, 7.0)];

#[test]
fn well_formed_bodies_build() {
    assert!(two_discs(APART, Coupling::Paper, 0.01, 1.0, |_| ()).is_ok());
}

#[test]
fn overlapping_colloids_are_refused() {
    let close = [DVec2::new(3.0, 3.0), DVec2::new(3.6, 3.0)];
    let Err(Error::Overlap {
        first: 0,
        second: 1,
        distance,
        minimum,
    }) = two_discs(close, Coupling::Paper, 0.01, 1.0, |_| ())
    else {
        panic!("expected Error::Overlap")
    };
    assert!(
        (distance - 0.6).abs() < 1e-12 && minimum == 1.0,
        "{distance} {minimum}"
    );
}

#[test]
fn a_colloid_too_large_for_the_box_is_refused() {
    // Diameter 2 * 2.2 plus the cutoff 1 exceeds half the edge, 5.
    let result = two_discs(APART, Coupling::Paper, 0.01, 1.0, |set| {
        set.shapes[0] = BodyShape::<D2>::disc(4, 2.2).expect("disc");
        set.bodies.truncate(1);
    });
    let Err(Error::ColloidTooLarge {
        diameter,
        cutoff,
        edge,
        ..
    }) = result
    else {
        panic!("expected Error::ColloidTooLarge, got {:?}", result.err())
    };
    assert!((diameter - 4.4).abs() < 1e-12 && cutoff == 1.0 && edge == 10.0);
}

#[test]
fn a_time_step_beyond_the_springs_stability_is_refused() {
    // omega dt < 2 with omega^2 = H / m (paper) or H (1/m + p/M) = H (1 + 1/scale) / m
    // (reaction): the limits are 2 / sqrt(3000) = 0.036515, 2 / sqrt(6000) = 0.025820 and, at
    // mass scale 3, 2 / sqrt(4000) = 0.031623.
    for (coupling, scale, omega2) in [
        (Coupling::Paper, 1.0, H),
        (Coupling::Reaction, 1.0, 2.0 * H),
        (Coupling::Reaction, 3.0, H * 4.0 / 3.0),
    ] {
        let limit = 2.0 / omega2.sqrt();
        assert!(two_discs(APART, coupling, limit * 0.999, scale, |_| ()).is_ok());
        let result = two_discs(APART, coupling, limit * 1.001, scale, |_| ());
        let Err(Error::TimeStepTooLarge {
            omega, omega_dt, ..
        }) = result
        else {
            panic!("{coupling:?}: expected Error::TimeStepTooLarge")
        };
        assert!((omega - omega2.sqrt()).abs() < 1e-9 * omega, "{omega}");
        assert!((omega_dt - 2.002).abs() < 1e-9, "{omega_dt}");
    }
    // The paper's H = 3000: dt = 0.0366 is refused for the paper coupling, 0.026 for the reaction's.
    assert!(matches!(
        two_discs(APART, Coupling::Paper, 0.0366, 1.0, |_| ()),
        Err(Error::TimeStepTooLarge { .. })
    ));
    assert!(two_discs(APART, Coupling::Paper, 0.026, 1.0, |_| ()).is_ok());
    assert!(matches!(
        two_discs(APART, Coupling::Reaction, 0.026, 1.0, |_| ()),
        Err(Error::TimeStepTooLarge { .. })
    ));
}

/// A change to a body set.
type Edit = Box<dyn FnOnce(&mut BodySet<D2>)>;

#[test]
fn bodies_that_do_not_fit_the_particles_are_refused() {
    let cases: [(&str, Edit); 4] = [
        (
            "id out of range",
            Box::new(|set| set.bodies[1].constituents[3] = 18),
        ),
        ("shared", Box::new(|set| set.bodies[1].constituents[0] = 2)),
        (
            "site count",
            Box::new(|set| set.bodies[1].constituents.truncate(3)),
        ),
        ("unknown shape", Box::new(|set| set.bodies[1].shape = 1)),
    ];
    for (what, edit) in cases {
        let result = two_discs(APART, Coupling::Paper, 0.01, 1.0, edit);
        assert!(
            matches!(result, Err(Error::Bodies(_))),
            "{what}: {:?}",
            result.err()
        );
    }
}

#[test]
fn bad_stiffness_and_mass_scale_are_refused() {
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(HarmonicTether::new(h), Err(Error::NotPositive { .. })),
            "H = {h}"
        );
    }
    for scale in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let result = two_discs(APART, Coupling::Reaction, 0.01, scale, |_| ());
        let Err(Error::NotPositive { value, .. }) = result else {
            panic!("scale {scale}: {:?}", result.err())
        };
        assert!(value == scale || value.is_nan() && scale.is_nan());
    }
    // A user's law with no stiffness at rest cannot set the time step.
    let b = PeriodicBox::<D2>::cubic(10.0).expect("box");
    let s = Suspension::builder(b, D2::colloid(), 9.0)
        .colloids(2)
        .build()
        .expect("suspension");
    let result = Simulation::builder(b)
        .particles(s.particles)
        .bodies(s.bodies)
        .pair_force(SoftRepulsion::new(1.0, 1.0).expect("force"))
        .tether(Fene { k: 0.0, r0: 0.1 })
        .time_step(0.01)
        .build();
    assert!(matches!(result, Err(Error::NotPositive { .. })));
}

#[test]
fn empty_or_non_finite_shapes_are_refused() {
    assert!(matches!(
        BodyShape::<D2>::from_sites(vec![]),
        Err(Error::BodyShape(_))
    ));
    assert!(matches!(
        BodyShape::<D3>::from_sites(vec![]),
        Err(Error::BodyShape(_))
    ));
    let bad = vec![DVec2::new(0.1, 0.0), DVec2::new(f64::NAN, 0.0)];
    assert!(matches!(
        BodyShape::<D2>::from_sites(bad),
        Err(Error::BodyShape(_))
    ));
    let bad = vec![DVec3::X, DVec3::Y, DVec3::new(0.0, f64::INFINITY, 0.0)];
    assert!(matches!(
        BodyShape::<D3>::from_sites(bad),
        Err(Error::BodyShape(_))
    ));
}

#[test]
fn an_unreachable_volume_fraction_is_refused() {
    let b = PeriodicBox::<D2>::cubic(10.0).expect("box");
    // 900 particles: phi = 1 leaves no solvent, 1e-3 rounds to no colloid, -0.1 is no fraction.
    for phi in [1.0, 1.5, 1e-3, -0.1, f64::NAN] {
        let result = Suspension::builder(b, D2::colloid(), 9.0)
            .volume_fraction(phi)
            .build();
        assert!(
            matches!(result, Err(Error::Suspension(_))),
            "phi {phi}: {:?}",
            result.err()
        );
    }
    assert!(
        Suspension::builder(b, D2::colloid(), 9.0)
            .volume_fraction(0.5)
            .build()
            .is_ok()
    );
}

// ---------------------------------------------------------------------------------------------
// 6. A user-defined tether law.

/// A FENE spring, `U = -k r0^2 / 2 ln(1 - d^2 / r0^2)`, `F = -k d / (1 - d^2 / r0^2)`.
#[derive(Debug, Clone)]
struct Fene {
    k: f64,
    r0: f64,
}

impl Tether for Fene {
    fn stiffness(&self, d2: f64) -> f64 {
        self.k / (1.0 - d2 / (self.r0 * self.r0))
    }
    fn energy(&self, d2: f64) -> f64 {
        -0.5 * self.k * self.r0 * self.r0 * (1.0 - d2 / (self.r0 * self.r0)).ln()
    }
    fn max_stiffness(&self) -> f64 {
        self.k
    }
}

/// The FENE law drives the lone body: the potential energy is the FENE energy of the
/// extensions, not the harmonic one, and the total with it is conserved to O(dt^2) (a force
/// that were not the FENE law's gradient would leave an O(1) drift).
fn user_tether_is_used<S: Fixture>() {
    let fene = Fene { k: H, r0: 0.1 };
    let (particles, set) = lone_body::<S>(11, 0.02, 0.5);
    let b = PeriodicBox::<S>::cubic(10.0).expect("box");
    let sim = Simulation::builder(b)
        .particles(particles)
        .pair_force(SoftRepulsion::new(0.0, 1.0).expect("force"))
        .bodies(set)
        .coupling(Coupling::Reaction)
        .tether(fene.clone())
        .time_step(0.001)
        .build()
        .expect("simulation");
    let (mut fene_energy, mut harmonic) = (0.0, 0.0);
    for d in sim.tether_extensions() {
        fene_energy += fene.energy(S::dot(d, d));
        harmonic += 0.5 * H * S::dot(d, d);
    }
    assert!((sim.potential_energy() - fene_energy).abs() < 1e-12 * fene_energy);
    assert!(fene_energy > 1.03 * harmonic, "{fene_energy} {harmonic}");
    // The springs stiffen as they stretch: dt 0.001 and 0.0005 keep omega dt below 0.3.
    let coarse = lone_body_drifts::<S, _>(fene.clone(), 0.0, 0.001, 1.0, 0.02);
    let fine = lone_body_drifts::<S, _>(fene, 0.0, 0.0005, 1.0, 0.02);
    let ratio = coarse.energy / fine.energy;
    println!(
        "{} FENE lone body: potential {fene_energy:.4} (harmonic would be {harmonic:.4}); max |dE| \
         {:.3e}, {:.3e}, ratio {ratio:.3}",
        S::NAME,
        coarse.energy,
        fine.energy
    );
    assert!((3.5..4.5).contains(&ratio), "dt^2 scaling: ratio {ratio}");
    assert!(coarse.energy < 1e-2 * coarse.e0);
}

#[test]
fn user_tether_is_used_d2() {
    user_tether_is_used::<D2>();
}

#[test]
fn user_tether_is_used_d3() {
    user_tether_is_used::<D3>();
}

/// Leaving out the pairs within a body is exact: with one body whose constituents are their own
/// species, a table that gives their pairs no repulsion yields the same trajectory, bit for
/// bit, as the full repulsion with `interactions_within_bodies(false)` (no thermostat, whose
/// forces the species cannot switch off).
#[test]
fn leaving_out_pairs_within_a_body_is_exact() {
    use dpd::body::{BodySet, BodyShape, BodyState};
    use dpd::force::SpeciesPairTable;
    let b = PeriodicBox::<D2>::cubic(6.0).unwrap();
    let shape = BodyShape::<D2>::disc(5, 0.3).unwrap();
    let body = BodyState::<D2> {
        shape: 0,
        position: glam::DVec2::new(3.0, 3.0),
        orientation: 0.3,
        velocity: glam::DVec2::new(0.2, -0.1),
        angular_momentum: 0.05,
        constituents: (0..5).collect(),
    };
    let set = BodySet {
        shapes: vec![shape],
        bodies: vec![body],
    };
    let mut fluid = ParticleSet::random_fluid(&b, 3.0, 1.0, 4).unwrap();
    for (id, site) in set.site_positions(&b) {
        fluid.positions[id as usize] = site;
        fluid.species[id as usize] = 1;
    }
    let run = |table: Vec<Vec<f64>>, within: bool| {
        let force =
            SoftRepulsion::per_species(SpeciesPairTable::from_rows(table).unwrap(), 1.0).unwrap();
        let mut sim = Simulation::builder(b)
            .particles(fluid.clone())
            .bodies(set.clone())
            .interactions_within_bodies(within)
            .pair_force(force)
            .time_step(0.005)
            .build()
            .unwrap();
        let energy = sim.pair_energy();
        sim.run(200).unwrap();
        (sim.state_hash(), energy)
    };
    let (excluded, excluded_energy) = run(vec![vec![25.0, 25.0], vec![25.0, 25.0]], false);
    let (zero_table, zero_energy) = run(vec![vec![25.0, 25.0], vec![25.0, 0.0]], true);
    let (included, _) = run(vec![vec![25.0, 25.0], vec![25.0, 25.0]], true);
    assert_eq!(excluded, zero_table);
    assert_ne!(
        excluded, included,
        "the constituents' own pairs must matter here"
    );
    assert!((excluded_energy - zero_energy).abs() <= 1e-12 * zero_energy.abs());
}

/// The pressure tensor of a lone body, against the sums written out here: the springs' virial
/// is `sum (r_i - r_site) (x) F_S` with either coupling; the links' `sum (r_site - R) (x) F_S`
/// with the reaction coupling (the rigid body's link from the site to its centre: the body's
/// share of the stress, which carries momentum across a colloid) and zero with the paper's;
/// their sum is `sum (r_i - R) (x) F_S` with the reaction coupling; the kinetic
/// part holds the body's `M V V` with the reaction coupling only (where the body carries
/// momentum of its own). No pair forces, no thermostat; the state after the step is read back.
fn body_stress<S: Fixture>(coupling: Coupling) {
    let (particles, set) = lone_body::<S>(5, 0.05, 0.3);
    let b = PeriodicBox::<S>::cubic(10.0).expect("box");
    let mut sim = Simulation::builder(b)
        .particles(particles)
        .pair_force(SoftRepulsion::new(0.0, 1.0).expect("force"))
        .bodies(set)
        .coupling(coupling)
        .time_step(0.0005)
        .build()
        .expect("simulation");
    let p = sim.step_with_pressure().expect("step");
    let h = HarmonicTether::default().stiffness(0.0);
    let (particles, bodies) = (sim.particles(), sim.bodies());
    let (mut springs, mut links) = (S::zero_tensor(), S::zero_tensor());
    for (site, &id) in bodies.sites(0).zip(bodies.constituents(0)) {
        let r = particles.positions()[particles.slot_of_id()[id as usize] as usize];
        let d = r - site;
        springs += S::outer(d, d * -h);
        if coupling == Coupling::Reaction {
            links += S::outer(site - bodies.positions()[0], d * -h);
        }
    }
    let n = particles.len() as f64;
    let mean = particles.velocities().iter().fold(S::zero(), |a, &v| a + v) * (1.0 / n);
    let mut kinetic = S::zero_tensor();
    for &v in particles.velocities() {
        kinetic += S::outer(v - mean, v - mean);
    }
    if coupling == Coupling::Reaction {
        let v = bodies.velocities()[0] - mean;
        kinetic += S::scale_tensor(S::outer(v, v), bodies.masses()[0]);
    }
    let volume = b.volume();
    for row in 0..S::DIM {
        for column in 0..S::DIM {
            for (name, part, expected) in [
                ("springs", p.springs, springs),
                ("links", p.links, links),
                ("kinetic", p.kinetic, kinetic),
            ] {
                let measured = S::tensor_element(part, row, column);
                let expected = S::tensor_element(expected, row, column) / volume;
                // The tethers' virial is summed in fixed point, each term rounded to 2^-21
                // (half the grid) at most; the tether forces, rounded to 2^-35, add far less.
                let rounding = if name == "kinetic" {
                    0.0
                } else {
                    bodies.constituents(0).len() as f64 * 2f64.powi(-21) / volume
                };
                assert!(
                    (measured - expected).abs() < 1e-12 * (1.0 + expected.abs()) + rounding,
                    "{name} ({row}, {column}): {measured} against {expected}"
                );
            }
        }
    }
}

#[test]
fn body_stress_is_the_springs_and_the_bodies_links() {
    for coupling in [Coupling::Reaction, Coupling::Paper] {
        body_stress::<D2>(coupling);
        body_stress::<D3>(coupling);
    }
}

// ---------------------------------------------------------------------------------------------
// 7. Resolved colloids: the filled and shell shapes.

/// The smallest distance between two of `sites`.
fn nearest_neighbor_distance<S: Space>(sites: &[S::Vector]) -> f64 {
    let mut nearest = f64::INFINITY;
    for (i, &a) in sites.iter().enumerate() {
        for &b in &sites[i + 1..] {
            nearest = nearest.min(S::dot(a - b, a - b).sqrt());
        }
    }
    nearest
}

/// A filled shape against the lattice's geometry: `spacing` its nearest-neighbor distance
/// and `covering` its covering radius. Each site owns a Voronoi cell of volume `1 / n`
/// within `covering` of it, so the cells of the sites inside lie within `radius + covering`,
/// and every point within `radius - covering` is within `covering` of a site inside: `n
/// V(radius - covering) <= sites <= n V(radius + covering)`.
fn check_filled<S: Space>(
    shape: &BodyShape<S>,
    radius: f64,
    density: f64,
    spacing: f64,
    covering: f64,
) -> Result<(), proptest::test_runner::TestCaseError> {
    use proptest::prop_assert;
    let count = shape.len() as f64;
    let low = density * S::shell_volume(0.0, (radius - covering).max(0.0));
    let high = density * S::shell_volume(0.0, radius + covering);
    prop_assert!(
        (low..=high).contains(&count),
        "{count} not in [{low}, {high}]"
    );
    prop_assert!(
        shape
            .sites()
            .iter()
            .all(|&s| S::dot(s, s) <= radius * radius)
    );
    let nearest = nearest_neighbor_distance::<S>(shape.sites());
    prop_assert!(nearest >= spacing * (1.0 - 1e-12), "{nearest} < {spacing}");
    prop_assert!(shape.excluded_radius() == Some(radius));
    Ok(())
}

proptest::proptest! {
    #![proptest_config(common::config(64, 18))]

    #[test]
    fn a_filled_disc_holds_the_density_times_its_area(
        density in 1.0..12.0f64,
        radius_in_spacings in 1.0..8.0f64,
    ) {
        // The hexagonal lattice of one site per area 1 / n: a^2 sqrt(3) / 2 = 1 / n; its
        // covering radius is the circumradius of its triangles, a / sqrt(3).
        let a = (2.0 / (3f64.sqrt() * density)).sqrt();
        let radius = radius_in_spacings * a;
        let disc = BodyShape::<D2>::filled_disc(radius, density).expect("disc");
        check_filled(&disc, radius, density, a, a / 3f64.sqrt())?;
    }

    #[test]
    fn a_filled_sphere_holds_the_density_times_its_volume(
        density in 1.0..10.0f64,
        radius_in_spacings in 1.0..4.0f64,
    ) {
        // fcc: four sites per cubic cell c^3 = 4 / n, neighbors c / sqrt(2) apart; the
        // farthest points from every site are the octahedral holes, c / 2 away.
        let c = (4.0 / density).cbrt();
        let radius = radius_in_spacings * c / 2f64.sqrt();
        let sphere = BodyShape::<D3>::filled_sphere(radius, density).expect("sphere");
        check_filled(&sphere, radius, density, c / 2f64.sqrt(), c / 2.0)?;
    }

    #[test]
    fn a_shell_disc_is_a_ring_at_most_the_spacing_apart(
        spacing in 0.05..1.0f64,
        radius_in_spacings in 1.0..40.0f64,
    ) {
        let radius = radius_in_spacings * spacing;
        let ring = BodyShape::<D2>::shell_disc(radius, spacing).expect("ring");
        // m sites evenly on the circle: chords 2 r sin(pi / m), at most the spacing, and
        // m = ceil(2 pi r / spacing) the fewest that are.
        let m = ring.len() as f64;
        let chord = |m: f64| 2.0 * radius * (std::f64::consts::PI / m).sin();
        proptest::prop_assert!(chord(m) <= spacing * (1.0 + 1e-12));
        proptest::prop_assert!(std::f64::consts::TAU * radius / (m - 1.0) > spacing);
        proptest::prop_assert!(ring.sites().iter().all(|s| (s.length() - radius).abs() <= 1e-12 * radius));
        let nearest = nearest_neighbor_distance::<D2>(ring.sites());
        proptest::prop_assert!((nearest - chord(m)).abs() <= 1e-9 * spacing);
    }

    #[test]
    fn a_shell_sphere_covers_its_surface_at_the_spacing(
        spacing in 0.2..1.0f64,
        radius_in_spacings in 1.0..12.0f64,
    ) {
        let radius = radius_in_spacings * spacing;
        let shell = BodyShape::<D3>::shell_sphere(radius, spacing).expect("shell");
        proptest::prop_assert!(shell.sites().iter().all(|s| (s.length() - radius).abs() <= 1e-12 * radius));
        // J circles, h = sqrt(3)/2 spacing apart, of round(2 pi r sin(theta_j) / spacing)
        // sites: sum_j sin((j + 1/2) pi / J) = 1 / sin(pi / 2J), within [2J / pi,
        // 2J / pi (1 + (pi / 2J)^2 / 4)], and each circle rounds by at most 1/2 (or is raised
        // to one site from below 1/2).
        let h = 0.5 * 3f64.sqrt() * spacing;
        let circles = (std::f64::consts::PI * radius / h).ceil();
        let ideal = 4.0 * radius * circles / spacing;
        let x = std::f64::consts::PI / (2.0 * circles);
        let (low, high) = (ideal - 0.5 * circles, ideal * (1.0 + x * x / 4.0) + 0.5 * circles);
        let count = shell.len() as f64;
        proptest::prop_assert!((low..=high).contains(&count), "{count} not in [{low}, {high}]");
        let nearest = nearest_neighbor_distance::<D3>(shell.sites());
        proptest::prop_assert!(nearest >= 0.6 * spacing && nearest <= spacing, "{nearest}");
    }
}

#[test]
fn filled_and_shell_shapes_refuse_bad_sizes() {
    // Below its lattice's spacing (a = 0.358 at n = 9; fcc's 0.779 at n = 3).
    let Err(Error::RadiusBelowSpacing {
        shape,
        radius,
        spacing,
    }) = BodyShape::<D2>::filled_disc(0.3, 9.0)
    else {
        panic!("a disc below its spacing was built")
    };
    assert_eq!((shape, radius), ("filled disc", 0.3));
    assert!((spacing - (2.0 / (3f64.sqrt() * 9.0)).sqrt()).abs() < 1e-15);
    assert!(matches!(
        BodyShape::<D3>::filled_sphere(0.7, 3.0),
        Err(Error::RadiusBelowSpacing {
            shape: "filled sphere",
            radius: 0.7,
            ..
        })
    ));
    assert!(matches!(
        BodyShape::<D2>::shell_disc(0.2, 0.3),
        Err(Error::RadiusBelowSpacing {
            shape: "shell disc",
            radius: 0.2,
            spacing: 0.3
        })
    ));
    assert!(matches!(
        BodyShape::<D3>::shell_sphere(0.2, 0.3),
        Err(Error::RadiusBelowSpacing {
            shape: "shell sphere",
            radius: 0.2,
            spacing: 0.3
        })
    ));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        for result in [
            BodyShape::<D2>::filled_disc(bad, 9.0),
            BodyShape::<D2>::shell_disc(bad, 0.3),
        ] {
            assert!(matches!(
                result,
                Err(Error::NotPositive {
                    name: "colloid radius",
                    ..
                })
            ));
        }
        assert!(matches!(
            BodyShape::<D3>::filled_sphere(2.0, bad),
            Err(Error::NotPositive {
                name: "number density n",
                ..
            })
        ));
        assert!(matches!(
            BodyShape::<D3>::shell_sphere(2.0, bad),
            Err(Error::NotPositive {
                name: "site spacing",
                ..
            })
        ));
        assert!(matches!(
            BodyShape::<D2>::disc(4, 0.1)
                .expect("disc")
                .excluding_solvent(bad),
            Err(Error::NotPositive {
                name: "excluded radius",
                ..
            })
        ));
    }
    // More sites than particle ids: refused before they are allocated.
    assert!(matches!(
        BodyShape::<D3>::filled_sphere(1e4, 3.0),
        Err(Error::ParticleCount(_))
    ));
    assert!(matches!(
        BodyShape::<D2>::shell_disc(1e12, 1e-3),
        Err(Error::ParticleCount(_))
    ));
}

/// A suspension of `colloids` filled colloids of radius `radius` at density `n`: no solvent
/// inside a colloid, the solvent filling the volume left at density `n`, the constituents of
/// species 1.
fn check_resolved_suspension<S: Space>(
    edge: f64,
    shape: BodyShape<S>,
    density: f64,
    colloids: usize,
    seed: u64,
) -> Result<(), proptest::test_runner::TestCaseError> {
    use proptest::{prop_assert, prop_assert_eq};
    let b = PeriodicBox::<S>::cubic(edge).expect("box");
    let radius = shape.excluded_radius().expect("a resolved shape");
    let p = shape.len();
    let s = Suspension::builder(b, shape, density)
        .colloids(colloids)
        .constituent_species(1)
        .cutoff(1.0)
        .seed(seed)
        .build()
        .expect("suspension");
    let free = b.volume() - colloids as f64 * S::shell_volume(0.0, radius);
    let solvent = (density * free).round() as usize;
    prop_assert_eq!(s.particles.len(), colloids * p + solvent);
    prop_assert!(s.particles.species[..colloids * p].iter().all(|&k| k == 1));
    prop_assert!(s.particles.species[colloids * p..].iter().all(|&k| k == 0));
    for &r in &s.particles.positions[colloids * p..] {
        for body in &s.bodies.bodies {
            let d = b.minimum_image(r - body.position);
            prop_assert!(
                S::dot(d, d) >= radius * radius,
                "solvent {:?} inside a colloid",
                r
            );
        }
    }
    Ok(())
}

proptest::proptest! {
    #![proptest_config(common::config(16, 19))]

    #[test]
    fn a_suspension_of_filled_discs_has_no_solvent_inside_them(
        radius in 1.0..3.0f64,
        density in 3.0..9.0f64,
        colloids in 1usize..6,
        seed in 0u64..1000,
    ) {
        let disc = BodyShape::<D2>::filled_disc(radius, density).expect("disc");
        check_resolved_suspension(20.0, disc, density, colloids, seed)?;
    }

    #[test]
    fn a_suspension_of_shell_spheres_has_no_solvent_inside_them(
        radius in 1.0..1.5f64,
        colloids in 1usize..4,
        seed in 0u64..1000,
    ) {
        let sphere = BodyShape::<D3>::shell_sphere(radius, 0.5).expect("shell");
        check_resolved_suspension(8.0, sphere, 3.0, colloids, seed)?;
    }

    #[test]
    fn a_suspension_of_filled_spheres_has_no_solvent_inside_them(
        radius in 1.0..1.5f64,
        colloids in 1usize..4,
        seed in 0u64..1000,
    ) {
        let sphere = BodyShape::<D3>::filled_sphere(radius, 3.0).expect("sphere");
        check_resolved_suspension(8.0, sphere, 3.0, colloids, seed)?;
    }

    #[test]
    fn a_suspension_of_shell_discs_has_no_solvent_inside_them(
        radius in 1.0..3.0f64,
        density in 3.0..9.0f64,
        colloids in 1usize..6,
        seed in 0u64..1000,
    ) {
        let ring = BodyShape::<D2>::shell_disc(radius, 0.5).expect("ring");
        check_resolved_suspension(20.0, ring, density, colloids, seed)?;
    }
}

#[test]
fn resolved_colloids_that_do_not_fit_are_refused() {
    let b = PeriodicBox::<D2>::cubic(20.0).expect("box");
    let disc = |radius| BodyShape::<D2>::filled_disc(radius, 9.0).expect("disc");
    // Larger than half the box with the cutoff: its solvent-free disc counts, 2 x 4.6 + 1 > 10.
    let Err(Error::ColloidTooLarge {
        diameter, cutoff, ..
    }) = Suspension::builder(b, disc(4.6), 9.0)
        .colloids(1)
        .cutoff(1.0)
        .build()
    else {
        panic!("a colloid larger than half the box was built")
    };
    assert_eq!((diameter, cutoff), (9.2, 1.0));
    // phi = 0.7 of discs of radius 3 (about 254 sites each): K = round(0.7 x 3600 / p) = 10,
    // whose balls of diameter 2 x 3 + d_bar would fill 10 pi 3.17^2 / 400 = 0.79 of the box,
    // far beyond random insertion's jamming near 0.55.
    let p = disc(3.0).len() as f64;
    let colloids = (0.7 * 3600.0 / p).round() as usize;
    let e = Suspension::builder(b, disc(3.0), 9.0)
        .volume_fraction(0.7)
        .build()
        .unwrap_err();
    let Error::ColloidsDoNotFit {
        colloids: k,
        min_distance,
        packing_fraction,
        ..
    } = e
    else {
        panic!("expected Error::ColloidsDoNotFit, got {e:?}")
    };
    assert_eq!(k, colloids);
    assert!((min_distance - (6.0 + 1.0 / 3.0)).abs() < 1e-12);
    let expected = colloids as f64 * std::f64::consts::PI * (0.5 * min_distance).powi(2) / 400.0;
    assert!((packing_fraction - expected).abs() < 1e-12);
    // 13 discs of radius 3 cover 0.92 of the box, more than the densest packing of discs
    // (0.907): not even the lattice places them. 15 cover more than the box, leaving no room
    // for the solvent, which is refused before placing any.
    let lattice = Suspension::builder(b, disc(3.0), 9.0)
        .colloids(13)
        .placement(Placement::Lattice)
        .build();
    assert!(
        matches!(
            lattice,
            Err(Error::ColloidsDoNotFit {
                colloids: 13,
                min_distance: 6.0,
                placement: Placement::Lattice,
                ..
            })
        ),
        "{:?}",
        lattice.err()
    );
    let full = Suspension::builder(b, disc(3.0), 9.0).colloids(15).build();
    let Err(Error::ColloidsDoNotFit {
        placed: 0,
        packing_fraction,
        ..
    }) = full
    else {
        panic!("expected Error::ColloidsDoNotFit, got {:?}", full.err())
    };
    assert!((packing_fraction - 15.0 * std::f64::consts::PI * 9.0 / 400.0).abs() < 1e-12);
}

/// The effective volume fraction `phi_eff = K pi R_eff^2 / A` is met to the nearest colloid,
/// and one that cannot be had is refused with the value asked for: outside `[0, 1)`, below one
/// colloid's, or more discs than random insertion can place.
#[test]
fn an_effective_volume_fraction_is_met_or_refused_by_name() {
    use dpd::body::ColloidAmount;
    use dpd::error::SuspensionError;
    use std::f64::consts::PI;
    let b = PeriodicBox::<D2>::cubic(20.0).expect("box");
    let disc = BodyShape::<D2>::filled_disc(2.0, 9.0).expect("disc");
    let r_eff = 1.97;
    let builder = |phi_eff| {
        Suspension::builder(b, disc.clone(), 9.0)
            .effective_volume_fraction(phi_eff, r_eff)
            .seed(3)
    };
    // 5 discs: round(0.15 x 400 / (pi 1.97^2)) = round(4.92).
    let s = builder(0.15).build().expect("five discs");
    assert_eq!(s.colloids, 5);
    let reached = dpd::params::effective_volume_fraction::<D2>(5, r_eff, 400.0).expect("phi");
    assert!((reached - 5.0 * PI * r_eff * r_eff / 400.0).abs() < 1e-15);
    assert!((reached - 0.15).abs() < 0.5 * PI * r_eff * r_eff / 400.0);
    for phi_eff in [-0.1, 1.0, f64::NAN] {
        let e = builder(phi_eff).build().expect_err("out of range");
        assert!(
            matches!(e, Error::Suspension(SuspensionError::VolumeFractionOutOfRange { phi }) if phi.to_bits() == phi_eff.to_bits()),
            "{e:?}"
        );
    }
    let Err(Error::Suspension(SuspensionError::NoColloidAtEffectiveFraction {
        phi_eff,
        radius,
        smallest,
    })) = builder(0.01).build()
    else {
        panic!("a fraction below one disc's was met")
    };
    assert_eq!((phi_eff, radius), (0.01, r_eff));
    assert!((smallest - PI * r_eff * r_eff / 400.0).abs() < 1e-15);
    // 0.6 asks for 20 discs, whose balls of diameter 4 + d_bar would cover 0.96 of the box.
    let Err(Error::ColloidsDoNotFit {
        colloids: 20,
        asked,
        ..
    }) = builder(0.6).build()
    else {
        panic!("twenty discs were placed in 20 x 20")
    };
    assert_eq!(
        asked,
        ColloidAmount::EffectiveVolumeFraction {
            phi_eff: 0.6,
            radius: r_eff
        }
    );
    assert!(
        Error::ColloidsDoNotFit {
            colloids: 20,
            asked,
            placed: 0,
            min_distance: 4.0,
            packing_fraction: 1.0,
            placement: Placement::Lattice,
        }
        .to_string()
        .contains("phi_eff = 0.6")
    );
    let e = builder(0.1)
        .effective_volume_fraction(0.1, -1.0)
        .build()
        .expect_err("negative radius");
    assert!(matches!(e, Error::NotPositive { .. }), "{e:?}");
}
