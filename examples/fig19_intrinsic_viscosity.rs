//! Figure 19 (beyond the paper): the intrinsic viscosity `[eta] = (eta_r - 1) / phi_eff` of
//! resolved colloids, discs in 2D and spheres in 3D filled with sites at the solvent's density,
//! against their measured radius, brought to the dilute limit with the Huggins coefficient of a
//! series of volume fractions at the smallest radius (`rheology::dilute_intrinsic_viscosity`;
//! 2D: in 3D the least box keeps every sphere at phi_eff <= 0.05, where it is taken as it is),
//! and extrapolated to `R -> infinity` along the line in `1 / R` that is the first order of
//! Einstein's law with a slip length (`rheology::extrapolate_intrinsic_viscosity`; the full
//! slip form, `fit_slip_intrinsic_viscosity`, is printed beside it), against Einstein's 2
//! (discs) and 5/2 (spheres).
//!
//! ```text
//! cargo run --release --example fig19_intrinsic_viscosity -- [--full] [--dim 2|3]
//!     [--radii R,R,..] [--steps N] [--huggins-phis P,P,..] [--surface-repulsion K]
//!     [--surface-friction K]
//!     [--construction filled|shell]
//!     [--seeds K] [--threads T] [--results FILE] [--out DIR]
//! ```
//!
//! Each colloid is one rigid body (reaction coupling, `H = 3000`) of sites on a hexagonal (2D)
//! or face-centred cubic (3D) lattice at the solvent's number density, within the radius `R`,
//! alone in a periodic box of edge about `sqrt(pi R^2 / 0.07)` (2D; `phi` about 0.07, dilute),
//! with no solvent inside it, sheared by Lees-Edwards boundaries at a rate that keeps the
//! particle Reynolds number `rho gamma_dot R^2 / eta` near 0.3. A run measures the box's shear
//! stress without the random force's virial, `-<P_xy - P^R_xy>`: the random force of a pair is
//! drawn afresh each step, independent of where the pair is, so its virial has mean zero
//! exactly and leaving it out changes no mean, but it carries most of the stress's variance
//! (white noise of variance `sigma^2 / dt`), so the estimate is several times more precise. The
//! solvent's viscosity, measured the same way, comes from a solvent run at the shear rate
//! [`SOLVENT_RATE`] in a 20 x 20 box (the solvent is Newtonian at these rates), so
//! `eta_r = eta / eta_solvent`, and `phi_eff` is the colloid's volume fraction at its Gibbs
//! radius, measured from the solvent's density about its centre
//! (`observe::SolventDensityProfile`). The run also records the colloid's stresslet
//! (`observe::ColloidFlow`, Batchelor's `<S_xy> / (V eta gamma_dot) = eta_r - 1`,
//! docs/physics.md section 11, random forces in) as a cross-check, its spin against
//! `-gamma_dot / 2` and its slip against the flow.
//!
//! Solvents: 2D, the paper's (n = 9, `a` from eq 30, sigma = 3, s = 1/2, kT = 1, rc = 1,
//! dt = 0.01, `eta` = 13.9); 3D, n = 3, a = 25 (Groot and Warren's repulsion), sigma = 6,
//! s = 1/2, kT = 1, dt = 0.01, `eta` = 4.4. The 3D friction is high on purpose: at a fixed
//! Reynolds number the shear rate grows as `eta`, the stress's noise only as `sqrt(eta)`, so the
//! relative error of `[eta]` falls as `eta^(-3/2)`; sigma = 6 (`gamma` = 18) is 2.7 times as
//! viscous as sigma = 3 and needs about 20 times fewer steps, with the same kinetic temperature
//! (`kT` = 1.004 under shear at both).
//!
//! Runs are independent (`ensemble::Sweep`, one thread each, shared by the ranks of an MPI job
//! under `mpirun` with the feature `mpi`), written to `target/figures/STEM[-full].jsonl` as
//! they finish, and a rerun resumes from that file. Only rank 0 prints and writes.

use dpd_figures as common;

use clap::Parser;
use common::plot::{Figure, Panel, Series};
use common::{OutputArgs, cell, exit, write_rows};
use dpd::body::{BodyShape, Suspension};
use dpd::ensemble::Sweep;
use dpd::observe::Measured;
use dpd::observe::{
    ColloidFlow, SolventDensityProfile, TimeSeries, combine_seeds, shear_viscosity,
};
use dpd::params;
use dpd::prelude::*;
use dpd::rheology;
use dpd::simulation::{every, observe_fn};
use dpd_figures::viscosity::Construction;
use plotters::prelude::SeriesLabelPosition;
use serde::{Deserialize, Serialize};
use std::process::ExitCode;

const STEM: &str = "fig19_intrinsic_viscosity";
/// Samples every this many steps.
const SAMPLE_INTERVAL: u64 = 5;
/// The solvent's density about the colloid every this many samples (its cost is `O(N)`).
const PROFILE_INTERVAL: u64 = 20;
/// The solvent reference's shear rate and box edge (2D; 3D: edge 10).
const SOLVENT_RATE: f64 = 0.1;
/// The target particle Reynolds number and volume fraction of the colloid runs.
const REYNOLDS: f64 = 0.3;
const PHI: f64 = 0.07;
/// Steps before sampling: of the solvent, and of a colloid of radius 3 (times (R / 3)^2).
const EQUIL: u64 = 2000;
/// The plot's largest radius.
const X_MAX: f64 = 8.0;

/// Everything a run depends on besides its seed (DPD units); `radius = 0` is the solvent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Point {
    dim: u8,
    radius: f64,
    edge: f64,
    density: f64,
    a: f64,
    sigma: f64,
    s: f64,
    dt: f64,
    shear_rate: f64,
    equil: u64,
    steps: u64,
    /// The colloid-solvent repulsion over the solvent's `a` (1: the same; left out of the
    /// results file then, so that its records stay those of the runs without the option).
    #[serde(default = "same_factor", skip_serializing_if = "is_same_factor")]
    surface_repulsion: f64,
    /// The colloid-solvent friction over the solvent's `gamma` (1: the same; left out of the
    /// results file then, as for the repulsion).
    #[serde(default = "same_factor", skip_serializing_if = "is_same_factor")]
    surface_friction: f64,
    /// How the colloid is built (filled: left out of the results file, as for the repulsion).
    #[serde(default, skip_serializing_if = "Construction::is_filled")]
    construction: Construction,
}

fn same_factor() -> f64 {
    1.0
}

fn is_same_factor(factor: &f64) -> bool {
    *factor == 1.0
}

/// What one run measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct RunResult {
    /// `-<P_xy - P^R_xy> / gamma_dot` of the whole box, with its block error: the random
    /// force's virial left out (module docs).
    box_viscosity: f64,
    box_stderr: f64,
    /// The colloid's Gibbs and half-density radii from the solvent's density about its centre
    /// (0 and none for the solvent).
    gibbs_radius: f64,
    half_density_radius: Option<f64>,
    /// `<S_xy> / V` of the colloid, with its block error (0 for the solvent).
    particle_stress: f64,
    particle_stderr: f64,
    /// The colloid's mean spin `omega_z` and slip velocity, when resolved.
    /// (value, standard error).
    spin: Option<(f64, f64)>,
    slip: Option<(f64, f64)>,
    kt: f64,
    sites: usize,
    volume: f64,
}

/// The solvent of each dimension (module docs), with `eta` for planning the shear rate.
fn solvent(dim: u8) -> Result<(Point, f64), Error> {
    let (density, a, sigma, viscosity) = match dim {
        2 => (
            9.0,
            params::repulsion_from_compressibility::<D2>(
                9.0,
                1.0,
                1.0,
                params::WATER_COMPRESSIBILITY,
            )?,
            3.0,
            13.9,
        ),
        _ => (3.0, 25.0, 6.0, 4.4),
    };
    let point = Point {
        dim,
        radius: 0.0,
        edge: if dim == 2 { 20.0 } else { 10.0 },
        density,
        a,
        sigma,
        s: 0.5,
        dt: 0.01,
        shear_rate: SOLVENT_RATE,
        equil: EQUIL,
        steps: 0,
        surface_repulsion: 1.0,
        surface_friction: 1.0,
        construction: Construction::Filled,
    };
    Ok((point, viscosity))
}

/// The colloid run of radius `radius`: the shear rate of [`REYNOLDS`], the box of about `phi`
/// (at least twice the colloid's diameter and cutoff, the suspension builder's least).
fn colloid_point(solvent: &Point, viscosity: f64, radius: f64, phi: f64, steps: u64) -> Point {
    let rate = REYNOLDS * viscosity / (solvent.density * radius * radius);
    let volume = match solvent.dim {
        2 => std::f64::consts::PI * radius * radius,
        _ => 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
    } / phi;
    let edge = volume
        .powf(1.0 / f64::from(solvent.dim))
        .round()
        .max(2.0 * (2.0 * radius + 1.0));
    Point {
        radius,
        edge,
        shear_rate: (rate * 1000.0).round() / 1000.0,
        // The flow about the colloid sets in over its viscous time R^2 / nu (24 at R = 6).
        equil: (EQUIL as f64 * (radius / 3.0).powi(2)).max(EQUIL as f64) as u64,
        steps,
        ..solvent.clone()
    }
}

fn run(point: &Point, seed: u64) -> Result<RunResult, Error> {
    let construction = point.construction;
    let weight = PowerLaw::new(point.s)?;
    let thermostat = DpdThermostat::from_sigma_and_temperature(point.sigma, 1.0, 1.0, weight)?;
    let disc = |r, n| construction.disc(r, n);
    let sphere = |r, n| construction.sphere(r, n);
    if point.surface_friction == 1.0 {
        return match point.dim {
            2 => run_in::<D2, _>(point, seed, thermostat, disc),
            _ => run_in::<D3, _>(point, seed, thermostat, sphere),
        };
    }
    let table = surface_table(thermostat.gamma(), point.surface_friction)?;
    let mixture = MixtureThermostat::new(table, 1.0, 1.0, weight)?;
    match point.dim {
        2 => run_in::<D2, _>(point, seed, mixture, disc),
        _ => run_in::<D3, _>(point, seed, mixture, sphere),
    }
}

/// The table of a solvent (species 0) and constituents (species 1) with `value` within each
/// and `factor * value` between them.
fn surface_table(value: f64, factor: f64) -> Result<SpeciesPairTable, Error> {
    let between = factor * value;
    SpeciesPairTable::from_rows(vec![vec![value, between], vec![between, value]])
}

/// One run of `point` with `thermostat` and colloids of `shape(radius, density)`; the
/// constituents are species 1 where the colloid-solvent repulsion or friction differs.
fn run_in<S: Space, T: PairThermostat>(
    point: &Point,
    seed: u64,
    thermostat: T,
    shape: impl Fn(f64, f64) -> Result<BodyShape<S>, Error>,
) -> Result<RunResult, Error> {
    let b = PeriodicBox::<S>::cubic(point.edge)?;
    let (a, k) = (point.a, point.surface_repulsion);
    let force = if k == 1.0 {
        SoftRepulsion::new(a, 1.0)?
    } else {
        SoftRepulsion::per_species(surface_table(a, k)?, 1.0)?
    };
    let builder = Simulation::builder(b)
        .pair_force(force)
        .thermostat(thermostat)
        .time_step(point.dt)
        .seed(seed)
        .threads(1)
        .shear_rate(point.shear_rate);
    let mut sites = 0;
    let builder = if point.radius == 0.0 {
        builder.particles(ParticleSet::random_fluid(&b, point.density, 1.0, seed)?)
    } else {
        let shape = shape(point.radius, point.density)?;
        sites = shape.len();
        // The suspension builder keeps the solvent out of the filled colloid.
        let s = Suspension::builder(b, shape, point.density)
            .colloids(1)
            .constituent_species(u32::from(
                point.surface_repulsion != 1.0 || point.surface_friction != 1.0,
            ))
            .cutoff(1.0)
            .seed(seed)
            .build()?;
        builder.particles(s.particles).bodies(s.bodies)
    };
    let mut sim = builder.build()?;
    sim.run(point.equil)?;
    let (mut pxy, mut kt, mut flow) = (TimeSeries::new(), TimeSeries::new(), ColloidFlow::new());
    // The bulk from R + 2 rc (the profile is flat there) to the largest distance the box allows.
    let r_max = ((point.edge / 2.0 - 0.25) / 0.25).floor() * 0.25;
    let bulk_from = (point.radius + 2.0).min(r_max - 1.0);
    let mut profile = SolventDensityProfile::new(sim.periodic_box(), r_max, 0.25)?;
    {
        let has_bodies = !sim.bodies().is_empty();
        let mut sampled = 0u64;
        let sampler = observe_fn(|sim: &dyn View<S>, pressure| {
            if let Some(p) = pressure {
                pxy.push(p.element(0, 1) - S::tensor_element(p.random, 0, 1));
            }
            kt.push(sim.kinetic_temperature());
            if has_bodies {
                flow.sample(sim)?;
                if sampled.is_multiple_of(PROFILE_INTERVAL) {
                    profile.sample(sim)?;
                }
            }
            sampled += 1;
            Ok(())
        })
        .with_pressure();
        sim.run_observed(point.steps, &mut every(SAMPLE_INTERVAL, sampler)?)?;
    }
    let (gibbs_radius, half_density_radius) = if sim.bodies().is_empty() {
        (0.0, None)
    } else {
        let r = profile.effective_radius(bulk_from)?;
        (r.gibbs, r.half_density)
    };
    let eta = shear_viscosity(&pxy, point.shear_rate)?;
    let zero = Measured::new(0.0, 0.0)?;
    // The spin and slip of a short run may be too correlated for an error bar: then none.
    let (stress, spin, slip) = if sites > 0 {
        (
            flow.particle_stress()?,
            flow.angular_velocity()
                .ok()
                .map(|m| (m.value, m.standard_error)),
            flow.slip_velocity()
                .ok()
                .map(|m| (m.value, m.standard_error)),
        )
    } else {
        (zero, None, None)
    };
    Ok(RunResult {
        box_viscosity: eta.value,
        box_stderr: eta.standard_error,
        gibbs_radius,
        half_density_radius,
        particle_stress: stress.value,
        particle_stderr: stress.standard_error,
        spin,
        slip,
        kt: kt.mean()?,
        sites,
        volume: b.volume(),
    })
}

#[derive(Parser, Debug)]
#[command(
    about = "Figure 19: intrinsic viscosity of resolved discs and spheres against their radius"
)]
struct Args {
    #[command(flatten)]
    output: OutputArgs,
    /// Every radius (2D 2, 3, 4, 6; 3D 2, 3, 4) at the statistics of docs/validation.md.
    #[arg(long)]
    full: bool,
    /// Only this dimension (2 or 3) [default: 2, --full both].
    #[arg(long)]
    dim: Option<u8>,
    /// Colloid radii [default: 2, 3, 4; --full 2D 2, 3, 4, 6, 3D 2, 3, 4].
    #[arg(long, value_delimiter = ',')]
    radii: Option<Vec<f64>>,
    /// Sampled steps of a colloid of radius 3 and more (smaller ones as R^1.5) and of the
    /// solvent [default: 40 000, --full 150 000].
    #[arg(long)]
    steps: Option<u64>,
    /// The colloid-solvent repulsion as a multiple of the solvent's `a` (a less slippery,
    /// less penetrable surface above 1).
    #[arg(long, default_value_t = 1.0)]
    surface_repulsion: f64,
    /// The colloid-solvent friction `gamma` as a multiple of the solvent's (the noise follows
    /// by eq 8 for that pair; more friction at the surface above 1).
    #[arg(long, default_value_t = 1.0)]
    surface_friction: f64,
    /// The colloids' sites: filled at the solvent's density, or a shell at the radius d_bar / 2
    /// apart with no solvent inside.
    #[arg(long, value_enum, default_value_t = Construction::Filled)]
    construction: Construction,
    /// Volume fractions of the smallest radius for a Huggins fit (`k_H`, which corrects the
    /// other radii's [eta] to the dilute limit), three or more; none: no correction
    /// [default: none; --full in 2D 0.035, 0.07, 0.12; in 3D none, the least box of a sphere of
    /// R = 2 holding it at phi <= 0.034].
    #[arg(long, value_delimiter = ',')]
    huggins_phis: Option<Vec<f64>>,
    /// Seeds per point.
    #[arg(long, default_value_t = 1)]
    seeds: u64,
    /// The first seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Runs side by side (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Results file (JSON lines), resumed from [default: target/figures/STEM[-full].jsonl].
    #[arg(long)]
    results: Option<std::path::PathBuf>,
}

/// One quantity over the seeds of a point: the single run's, or the seeds' weighted mean with
/// its error scaled up by their Birge ratio (`observe::combine_seeds`).
fn over_seeds(
    runs: &[RunResult],
    of: impl Fn(&RunResult) -> (f64, f64),
) -> Result<Measured, String> {
    let estimates = runs
        .iter()
        .map(|r| {
            let (value, error) = of(r);
            Measured::new(value, error)
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    match estimates.as_slice() {
        [] => Err("a missing run".into()),
        [one] => Ok(*one),
        many => Ok(combine_seeds(many).map_err(|e| e.to_string())?.combined),
    }
}

/// A fit of `[eta]` against the radius as the summary lines print it.
fn fit_line(f: &rheology::SlipFit) -> String {
    format!(
        "intrinsic_viscosity={:.3} stderr={:.3} slip_length={:.3} slip_stderr={:.3} chi2={:.2} dof={}",
        f.limit.value,
        f.limit.standard_error,
        f.slip_length.value,
        f.slip_length.standard_error,
        f.chi_square,
        f.degrees_of_freedom
    )
}

fn main() -> ExitCode {
    exit(figure(&Args::parse()))
}

/// What a run is for.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    Solvent,
    /// A colloid at [`PHI`], one point of the radius series.
    Colloid,
    /// A colloid of the smallest radius at one of the Huggins fit's volume fractions.
    Huggins,
}

/// One colloid run's measures (DPD units; `phi` at the Gibbs radius).
struct Measures {
    r_eff: f64,
    phi: f64,
    eta_r: Measured,
    intrinsic: Measured,
    reynolds: f64,
}

/// Steps of the Huggins runs over those of the radius series at the same radius: the fit's
/// slope needs errors a few times below those of one point.
const HUGGINS_STEPS: f64 = 3.0;

fn figure(args: &Args) -> Result<(), String> {
    let text = |e: Error| e.to_string();
    let dims: Vec<u8> = match (args.dim, args.full) {
        (Some(d), _) => vec![d],
        (None, true) => vec![2, 3],
        (None, false) => vec![2],
    };
    let base_steps = args
        .steps
        .unwrap_or(if args.full { 150_000 } else { 40_000 });
    // In 3D the least box, 2 (2R + 1), leaves a sphere of R = 2 at phi <= 0.034: no series.
    let huggins_phis = |dim: u8| {
        args.huggins_phis
            .clone()
            .unwrap_or(if args.full && dim == 2 {
                vec![0.035, 0.07, 0.12]
            } else {
                Vec::new()
            })
    };
    let mut points = Vec::new();
    for &dim in &dims {
        let (mut solvent_point, viscosity) = solvent(dim).map_err(text)?;
        solvent_point.steps = base_steps;
        points.push((Role::Solvent, solvent_point.clone()));
        let radii = args.radii.clone().unwrap_or(match (dim, args.full) {
            (2, true) => vec![2.0, 3.0, 4.0, 6.0],
            (_, true) => vec![2.0, 3.0, 4.0],
            // Three radii: the least that the line to R -> infinity can be fitted to.
            _ => vec![2.0, 3.0, 4.0],
        });
        // At fixed Reynolds number and phi the error of [eta] from the box's stress grows as
        // R / sqrt(steps) (the stress's noise falls as 1 / sqrt(V), V ~ R^d, the signal as
        // gamma_dot ~ 1 / R^2, in 2D): steps grow as R^1.5 up to the base at R = 3, a
        // compromise between equal errors (R^2 beyond) and the cost of the larger boxes.
        let steps = |r: f64| base_steps as f64 * (r / 3.0).powf(1.5).min(1.0);
        let colloid = |r: f64, phi: f64, steps: f64| Point {
            surface_repulsion: args.surface_repulsion,
            surface_friction: args.surface_friction,
            construction: args.construction,
            ..colloid_point(&solvent_point, viscosity, r, phi, steps.round() as u64)
        };
        for &r in &radii {
            points.push((Role::Colloid, colloid(r, PHI, steps(r))));
        }
        if let Some(&smallest) = radii.iter().min_by(|a, b| a.total_cmp(b)) {
            for phi in huggins_phis(dim) {
                let point = colloid(smallest, phi, HUGGINS_STEPS * steps(smallest));
                points.push((Role::Huggins, point));
            }
        }
    }
    let path = match &args.results {
        Some(p) => p.clone(),
        None => {
            let suffix = if args.full { "-full" } else { "" };
            std::path::PathBuf::from(format!("target/figures/{STEM}{suffix}.jsonl"))
        }
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    }
    let workers = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let sweep_points: Vec<Point> = points.iter().map(|(_, p)| p.clone()).collect();
    let results = Sweep::with_seeds(sweep_points, args.seed..args.seed + args.seeds)
        .workers(workers)
        .results_file(&path)
        .run(run)
        .map_err(text)?;
    if !results.is_root() {
        return Ok(());
    }
    if let Some(failure) = results.failures.first() {
        return Err(format!(
            "the run of seed {} failed: {}",
            failure.seed, failure.error
        ));
    }
    let mut rows = Vec::new();
    let mut series = Vec::new();
    for &dim in &dims {
        let runs =
            |k: usize| -> Vec<RunResult> { results.for_point(k).map(|f| f.result).collect() };
        let solvent_index = points
            .iter()
            .position(|(role, p)| *role == Role::Solvent && p.dim == dim)
            .ok_or("no solvent point")?;
        let eta = over_seeds(&runs(solvent_index), |r| (r.box_viscosity, r.box_stderr))?;
        let mut measured = Vec::new();
        for (k, (role, p)) in points.iter().enumerate() {
            if *role == Role::Solvent || p.dim != dim {
                continue;
            }
            let colloid = runs(k);
            let first = colloid.first().ok_or("a missing run")?;
            // The radius the solvent sees: the Gibbs dividing surface of its density profile,
            // the mean over the seeds (their spread is far below the error of [eta]).
            let r_eff = colloid.iter().map(|r| r.gibbs_radius).sum::<f64>() / colloid.len() as f64;
            let half = colloid
                .iter()
                .map(|r| r.half_density_radius)
                .sum::<Option<f64>>()
                .map_or("none".into(), |h| {
                    format!("{:.3}", h / colloid.len() as f64)
                });
            let phi = match dim {
                2 => params::effective_volume_fraction::<D2>(1, r_eff, first.volume),
                _ => params::effective_volume_fraction::<D3>(1, r_eff, first.volume),
            }
            .map_err(text)?;
            // eta_r from the box's stress without the random virial (module docs).
            let eta_r = rheology::relative_viscosity(
                over_seeds(&colloid, |r| (r.box_viscosity, r.box_stderr))?,
                eta,
            )
            .map_err(text)?;
            let intrinsic = rheology::measured_intrinsic_viscosity(
                eta_r,
                Measured::new(phi, 0.0).map_err(text)?,
            )
            .map_err(text)?;
            // The cross-check: Batchelor's <S_xy> / (V eta gamma_dot), random forces in.
            let scale = eta.value * p.shear_rate;
            let stress = over_seeds(&colloid, |r| (r.particle_stress, r.particle_stderr))?;
            let stresslet = Measured::new(
                stress.value / scale / phi,
                (stress.standard_error / scale / phi)
                    .hypot(stress.value / scale / phi * eta.relative_error()),
            )
            .map_err(text)?;
            let reynolds =
                rheology::particle_reynolds_number(p.density, p.shear_rate, r_eff, eta.value)
                    .map_err(text)?;
            let show = |m: Option<(f64, f64)>| {
                m.map_or("unresolved".into(), |(v, e)| format!("{v:.4}+-{e:.4}"))
            };
            println!(
                "intrinsic dim={dim} radius={} r_eff={r_eff:.3} phi_eff={phi:.4} eta_r={:.4} intrinsic_viscosity={:.3} stderr={:.3} reynolds={reynolds:.2} r_half={half} stresslet_intrinsic={:.3}+-{:.3} spin={} half_rate={:.4} slip={} seeds={} surface_repulsion={} surface_friction={} construction={:?}{}",
                p.radius,
                eta_r.value,
                intrinsic.value,
                intrinsic.standard_error,
                stresslet.value,
                stresslet.standard_error,
                show(first.spin),
                -p.shear_rate / 2.0,
                show(first.slip),
                colloid.len(),
                p.surface_repulsion,
                p.surface_friction,
                p.construction,
                if *role == Role::Huggins {
                    " (huggins)"
                } else {
                    ""
                }
            );
            let m = Measures {
                r_eff,
                phi,
                eta_r,
                intrinsic,
                reynolds,
            };
            measured.push((*role, p.radius, m));
        }
        // k_H from the smallest radius over its volume fractions, then [eta] of each radius
        // in the dilute limit.
        let huggins_points: Vec<rheology::ViscosityPoint> = measured
            .iter()
            .filter(|(role, ..)| *role == Role::Huggins)
            .map(|(_, _, m)| rheology::ViscosityPoint::new(m.phi, m.eta_r))
            .collect();
        let huggins = if huggins_points.is_empty() {
            None
        } else {
            let radius = measured
                .iter()
                .find(|(role, ..)| *role == Role::Huggins)
                .map_or(0.0, |(_, r, _)| *r);
            let h = rheology::fit_huggins(&huggins_points).map_err(text)?;
            println!(
                "huggins dim={dim} radius={radius} intrinsic_viscosity={:.3} stderr={:.3} huggins_coefficient={:.3} stderr={:.3} chi2={:.2} dof={}",
                h.intrinsic_viscosity.value,
                h.intrinsic_viscosity.standard_error,
                h.huggins_coefficient.value,
                h.huggins_coefficient.standard_error,
                h.chi_square,
                h.degrees_of_freedom
            );
            Some(h)
        };
        let mut fit_points = Vec::new();
        for (role, radius, m) in &measured {
            let dilute = match huggins {
                Some(h) => {
                    rheology::dilute_intrinsic_viscosity(m.intrinsic, m.phi, h.huggins_coefficient)
                        .map_err(text)?
                }
                None => m.intrinsic,
            };
            rows.push(vec![
                dim.to_string(),
                cell(*radius),
                cell(m.r_eff),
                cell(m.phi),
                cell(m.eta_r.value),
                cell(m.intrinsic.value),
                cell(m.intrinsic.standard_error),
                cell(m.reynolds),
                cell(dilute.value),
                cell(dilute.standard_error),
            ]);
            if *role == Role::Colloid {
                println!(
                    "dilute dim={dim} radius={radius} r_eff={:.3} intrinsic_viscosity={:.3} stderr={:.3}",
                    m.r_eff, dilute.value, dilute.standard_error
                );
                fit_points.push(rheology::RadiusPoint {
                    radius: m.r_eff,
                    intrinsic_viscosity: dilute,
                });
            }
        }
        // The limit from the line in 1 / R (one branch); the full slip form beside it.
        let (fit, slip_fit) = match dim {
            2 => (
                rheology::extrapolate_intrinsic_viscosity::<D2>(&fit_points),
                rheology::fit_slip_intrinsic_viscosity::<D2>(&fit_points),
            ),
            _ => (
                rheology::extrapolate_intrinsic_viscosity::<D3>(&fit_points),
                rheology::fit_slip_intrinsic_viscosity::<D3>(&fit_points),
            ),
        };
        match slip_fit {
            Ok(f) => println!("slip_fit dim={dim} {}", fit_line(&f)),
            Err(e) => println!("slip_fit dim={dim} not fitted: {e}"),
        }
        let shape = if dim == 2 { "discs" } else { "spheres" };
        series.push(Series {
            label: format!("{shape}, measured (dilute)"),
            points: fit_points
                .iter()
                .map(|f| (f.radius, f.intrinsic_viscosity.value))
                .collect(),
            line: false,
            dashed: false,
            markers: false,
            y_errors: fit_points
                .iter()
                .map(|f| f.intrinsic_viscosity.standard_error)
                .collect(),
        });
        let einstein = if dim == 2 { 2.0 } else { 2.5 };
        series.push(Series {
            label: format!("Einstein, {shape}: {einstein}"),
            points: vec![(0.0, einstein), (X_MAX, einstein)],
            line: true,
            dashed: true,
            markers: false,
            y_errors: Vec::new(),
        });
        if let Ok(f) = &fit {
            // The fitted line [eta]_inf (1 - d b / R).
            let d = f64::from(dim);
            let curve = (1..=60)
                .map(|k| {
                    let r = 1.0 + (X_MAX - 1.0) * f64::from(k) / 60.0;
                    (r, f.limit.value * (1.0 - d * f.slip_length.value / r))
                })
                .collect();
            series.push(Series {
                label: format!(
                    "{shape}, line in 1/R: limit {:.2} +- {:.2}, b = {:.2}",
                    f.limit.value, f.limit.standard_error, f.slip_length.value
                ),
                points: curve,
                line: true,
                dashed: false,
                markers: false,
                y_errors: Vec::new(),
            });
        }
        match fit {
            Ok(f) => {
                println!("einstein_limit dim={dim} {}", fit_line(&f));
                rows.push(vec![
                    dim.to_string(),
                    "inf".into(),
                    "inf".into(),
                    "0".into(),
                    "1".into(),
                    cell(f.limit.value),
                    cell(f.limit.standard_error),
                    "0".into(),
                    cell(f.limit.value),
                    cell(f.limit.standard_error),
                ]);
            }
            Err(e) => println!("einstein_limit dim={dim} not fitted: {e}"),
        }
    }
    let header: Vec<String> = [
        "dim",
        "radius",
        "r_eff",
        "phi_eff",
        "eta_r",
        "intrinsic_viscosity",
        "stderr",
        "reynolds",
        "dilute_intrinsic_viscosity",
        "dilute_stderr",
    ]
    .map(String::from)
    .into();
    let csv = args.output.path(&format!("{STEM}.csv"))?;
    write_rows(&csv, &header, &rows)?;
    let png = args.output.path(&format!("{STEM}.png"))?;
    Figure {
        title: "Intrinsic viscosity of resolved colloids".into(),
        size: (900, 650),
        panels: vec![Panel {
            x_label: "effective radius R_eff / rc (Gibbs)".into(),
            y_label: "[eta] = (eta_r - 1) / phi_eff".into(),
            x_range: 0.0..X_MAX,
            y_range: 0.0..4.0,
            log_x: false,
            legend_position: SeriesLabelPosition::LowerRight,
            series,
        }],
    }
    .draw(&png)?;
    println!("wrote {} and {}", csv.display(), png.display());
    Ok(())
}
