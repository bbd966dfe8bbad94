//! One shear-viscosity measurement of a DPD solvent or suspension in simple shear
//! (Lees-Edwards), and an ensemble of them over state points and seeds run side by side with
//! one progress bar: shared by the `viscosity` example and the relative-viscosity figures
//! (10, 11, 14, 15, 17, 18).
//!
//! A run builds the state point's system (the paper's parameters: `a` from water's
//! compressibility, eq 30/31; `gamma = sigma^2 / 2kT`; `w_D = (1 - r/rc)^s`; colloids of the
//! spring model with `H = 3000`, driven by the springs' reactions), starts it in the imposed
//! flow, equilibrates, then samples `P_xy` every [`SAMPLE_INTERVAL`] steps:
//! `eta = -<P_xy> / gamma_dot` with the block-averaged error (`observe::shear_viscosity`).
//! At shear rate zero it measures the zero-shear viscosity at equilibrium instead, by
//! Green-Kubo (`observe::GreenKubo`: every step, integrated to one time unit, ten blocks).
//! Each sheared run also records every part of `-<P_xy> / gamma_dot`
//! (`observe::PressureTensor`'s kinetic, conservative, dissipative, random, springs and links)
//! and, with colloids, the solvent's RDF around their centres, and the viscosity without the
//! random force's virial: its mean is zero (the noise of a step is drawn independently of the
//! positions it acts at), and it is most of the noise of `P_xy` (five times the rest's in
//! error, figure 20), so leaving it out estimates the same viscosity with a smaller error.
//! Seeds are combined by
//! `observe::combine_seeds`. Each run is a function of its state point
//! and seed alone (one thread, counter-based noise), so an ensemble's numbers do not depend
//! on how its runs were scheduled or resumed.

use dpd::body::{BodyShape, PAPER_SITE_RADIUS_RATIO, Placement, Suspension};
use dpd::ensemble::Sweep;
use dpd::observe::{
    ColloidPair, GreenKubo, Measured, RadialDistribution, ShearStress, StressPart, TimeSeries,
    combine_seeds, shear_viscosity,
};
use dpd::params;
use dpd::prelude::*;
use dpd::simulation::{every, observe_fn};
use indicatif::{ProgressBar, ProgressFinish, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// `P_xy` is sampled every this many steps: about its correlation time at the paper's
/// parameters, so that samples are nearly independent and the virial is paid for rarely.
pub const SAMPLE_INTERVAL: u64 = 5;

/// Steps between the progress reports of a run.
const REPORT_INTERVAL: u64 = 100;

/// The solvent's RDF around the colloids' centres: sampled every this many steps, out to
/// [`RDF_RANGE`] in bins of [`RDF_BIN`] (DPD length units), enough for the effective radius of
/// the largest spring-model disc (a ring of `2 d_bar` at `n = 3`: 1.15).
const RDF_INTERVAL: u64 = 50;
pub const RDF_RANGE: f64 = 2.5;
pub const RDF_BIN: f64 = 0.025;

/// Everything a run depends on besides its seed (DPD units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StatePoint {
    /// 2 or 3.
    pub dim: u8,
    /// Number density of all particles, constituents included.
    pub density: f64,
    /// Box edge (square or cubic box).
    pub edge: f64,
    pub rc: f64,
    pub kt: f64,
    pub sigma: f64,
    /// Exponent of `w_D`.
    pub s: f64,
    pub dt: f64,
    pub shear_rate: f64,
    /// Volume fraction of colloids (eq 23); 0 for the solvent.
    pub phi: f64,
    /// Constituents per colloid of the paper's (2D discs; 3D colloids are octahedra of 6).
    pub constituents: usize,
    /// The colloids' shape; absent (the paper's) in the results files of paper colloids, so
    /// that they read as before.
    #[serde(default, skip_serializing_if = "Colloid::is_paper")]
    pub colloid: Colloid,
    /// The colloid's site radius in mean spacings `d_bar` (the paper's `alpha`); left out of
    /// the results file at the paper's 0.25, so that files written before it stay valid.
    #[serde(
        default = "paper_site_radius_ratio",
        skip_serializing_if = "is_paper_site_radius_ratio"
    )]
    pub site_radius_ratio: f64,
    /// Steps before sampling.
    pub equil: u64,
    /// Steps sampled.
    pub steps: u64,
}

impl StatePoint {
    /// The solvent at the same parameters: the reference of a relative viscosity. It has no
    /// colloids, so their constituents are 0: points that differ only in them share one.
    pub fn solvent(&self) -> Self {
        Self {
            phi: 0.0,
            constituents: 0,
            colloid: Colloid::Paper,
            site_radius_ratio: PAPER_SITE_RADIUS_RATIO,
            ..self.clone()
        }
    }

    fn total_steps(&self) -> u64 {
        self.equil + self.steps
    }
}

/// The colloids of a state point (DPD length units).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Colloid {
    /// The paper's spring model: `constituents` sites at `0.25 d_bar` (2D discs; 3D
    /// octahedra of 6).
    #[default]
    Paper,
    /// A disc (sphere in 3D) of this radius filled at the solvent's density
    /// (`BodyShape::filled_disc`, `filled_sphere`).
    Filled { radius: f64 },
    /// A ring (spherical shell in 3D) of this radius, its sites `d_bar / 2` apart
    /// (`BodyShape::shell_disc`, `shell_sphere`).
    Shell { radius: f64 },
}

/// The colloid options of the examples: `--colloid paper|filled|shell` (`resolved` is
/// `filled`) and `--radius R`.
#[derive(clap::Args, Debug, Clone)]
pub struct ColloidArgs {
    /// The colloids: the paper's spring model, or resolved ones (a disc or sphere filled at
    /// the solvent's density; `resolved` is `filled`), or a shell of sites d_bar / 2 apart.
    #[arg(long, value_enum, default_value_t = ColloidKind::Paper)]
    pub colloid: ColloidKind,
    /// Radius of a filled or shell colloid (rc units).
    #[arg(long, default_value_t = 3.0)]
    pub radius: f64,
}

/// The kinds of colloid on the command line.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq)]
pub enum ColloidKind {
    Paper,
    #[value(alias = "resolved")]
    Filled,
    Shell,
}

impl ColloidArgs {
    /// The colloid the options ask for.
    pub fn colloid(&self) -> Colloid {
        match self.colloid {
            ColloidKind::Paper => Colloid::Paper,
            ColloidKind::Filled => Colloid::Filled {
                radius: self.radius,
            },
            ColloidKind::Shell => Colloid::Shell {
                radius: self.radius,
            },
        }
    }
}

/// How a resolved colloid's sites are laid out: filled at the solvent's density, or only a
/// shell at its radius, `d_bar / 2` apart (a surface the soft repulsion still lets the solvent
/// through; docs/validation.md). As data: `"filled"`, `"shell"`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Construction {
    #[default]
    Filled,
    Shell,
}

impl Construction {
    /// Whether the sites fill the colloid (serde's test to leave the default out).
    pub fn is_filled(&self) -> bool {
        *self == Construction::Filled
    }

    /// The disc of `radius` in a solvent of number density `density` (DPD units).
    ///
    /// # Errors
    /// As `BodyShape::filled_disc` and `shell_disc`.
    pub fn disc(self, radius: f64, density: f64) -> Result<BodyShape<D2>, Error> {
        match self {
            Construction::Filled => BodyShape::filled_disc(radius, density),
            Construction::Shell => {
                BodyShape::shell_disc(radius, 0.5 * params::mean_spacing::<D2>(density)?)
            }
        }
    }

    /// The sphere of `radius` in a solvent of number density `density` (DPD units).
    ///
    /// # Errors
    /// As `BodyShape::filled_sphere` and `shell_sphere`.
    pub fn sphere(self, radius: f64, density: f64) -> Result<BodyShape<D3>, Error> {
        match self {
            Construction::Filled => BodyShape::filled_sphere(radius, density),
            Construction::Shell => {
                BodyShape::shell_sphere(radius, 0.5 * params::mean_spacing::<D3>(density)?)
            }
        }
    }
}

impl Colloid {
    fn is_paper(&self) -> bool {
        *self == Colloid::Paper
    }

    /// A name for file names and summaries: `paper`, `filled3`, `shell2.5`.
    pub fn name(&self) -> String {
        match self {
            Colloid::Paper => "paper".to_string(),
            Colloid::Filled { radius } => format!("filled{radius}"),
            Colloid::Shell { radius } => format!("shell{radius}"),
        }
    }
}

/// What one run measured.
fn paper_site_radius_ratio() -> f64 {
    PAPER_SITE_RADIUS_RATIO
}

fn is_paper_site_radius_ratio(ratio: &f64) -> bool {
    *ratio == PAPER_SITE_RADIUS_RATIO
}

/// A value and its standard error, as the results file holds it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    pub value: f64,
    pub stderr: f64,
}

impl Estimate {
    fn of(m: Measured) -> Self {
        Self {
            value: m.value,
            stderr: m.standard_error,
        }
    }

    fn measured(self) -> Result<Measured, Error> {
        Measured::new(self.value, self.stderr)
    }
}

/// The parts of `PressureTensor` in the order of [`StressPart::ALL`].
pub const STRESS_PART_COUNT: usize = StressPart::ALL.len();

/// One part's `-<P_xy> / gamma_dot` with its block-averaged error; where block averaging finds
/// no uncorrelated block size (the conservative part of a concentrated suspension, whose
/// structure relaxes slowly), the error of [`PART_BLOCKS`] block means instead, each of 1/16
/// of the run (7 time units at the share points of figure 20, several times the stress's
/// relaxation time). None for a run too short for 16 blocks of 4 samples.
fn part_viscosity(series: &TimeSeries, shear_rate: f64) -> Result<Estimate, Error> {
    if let Ok(estimate) = shear_viscosity(series, shear_rate) {
        return Ok(Estimate::of(estimate));
    }
    let x = series.samples();
    let size = x.len() / PART_BLOCKS;
    if size < 4 {
        return Err(Error::TooFewSamples {
            what: "samples of a stress part for block means",
            got: x.len(),
            needed: 4 * PART_BLOCKS,
        });
    }
    let blocks: TimeSeries = x
        .chunks_exact(size)
        .take(PART_BLOCKS)
        .map(|b| b.iter().sum::<f64>() / size as f64)
        .collect();
    Ok(Estimate {
        value: -series.mean()? / shear_rate,
        stderr: (blocks.variance()? / PART_BLOCKS as f64).sqrt() / shear_rate.abs(),
    })
}

/// The block means of a stress part that block averaging cannot resolve.
const PART_BLOCKS: usize = 16;

/// What one run measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// `-<P_xy> / gamma_dot`.
    pub viscosity: f64,
    /// Its block-averaged standard error.
    pub stderr: f64,
    /// Mean kinetic temperature of the peculiar velocities.
    pub kt: f64,
    /// The volume fraction reached (whole colloids).
    pub phi: f64,
    pub colloids: usize,
    /// Each part's `-<P_xy> / gamma_dot` ([`StressPart::ALL`]) with its block error, in sheared
    /// runs long enough to resolve every part (none in results files written before they were
    /// recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stress_parts: Option<[Estimate; STRESS_PART_COUNT]>,
    /// `-<P_xy - P_xy,random> / gamma_dot` with its block error, in sheared runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity_without_random: Option<Estimate>,
    /// The solvent's `g(q)` around the colloids' centres, bins of [`RDF_BIN`] from 0 (with
    /// colloids in sheared runs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre_solvent_rdf: Option<Vec<f64>>,
}

/// The combined result of a state point's seeds.
#[derive(Debug, Clone)]
pub struct PointResult {
    pub viscosity: Measured,
    pub kt: f64,
    pub phi: f64,
    pub colloids: usize,
    /// Each part of the viscosity ([`StressPart::ALL`]), where every seed recorded them.
    pub stress_parts: Option<[Measured; STRESS_PART_COUNT]>,
    /// The viscosity without the random virial, where every seed recorded it.
    pub viscosity_without_random: Option<Measured>,
    /// The seeds' mean centre-solvent RDF, where every seed recorded it.
    pub centre_solvent_rdf: Option<Vec<f64>>,
}

/// One run of `point` with noise and initial state from `seed`, on `threads` threads;
/// `report(steps)` is called as steps are done.
pub fn run(
    point: &StatePoint,
    seed: u64,
    threads: usize,
    report: &(dyn Fn(u64) + Sync),
) -> Result<RunResult, Error> {
    match point.dim {
        2 => {
            let shape = |p: &StatePoint| match p.colloid {
                Colloid::Paper => BodyShape::<D2>::paper_disc_with_ratio(
                    p.constituents,
                    p.density,
                    p.site_radius_ratio,
                ),
                Colloid::Filled { radius } => Construction::Filled.disc(radius, p.density),
                Colloid::Shell { radius } => Construction::Shell.disc(radius, p.density),
            };
            run_in::<D2>(point, seed, threads, report, shape)
        }
        3 => {
            let shape = |p: &StatePoint| {
                let d_bar = params::mean_spacing::<D3>(p.density)?;
                match p.colloid {
                    Colloid::Paper => {
                        BodyShape::<D3>::octahedron(p.site_radius_ratio * d_bar, false)
                    }
                    Colloid::Filled { radius } => Construction::Filled.sphere(radius, p.density),
                    Colloid::Shell { radius } => Construction::Shell.sphere(radius, p.density),
                }
            };
            run_in::<D3>(point, seed, threads, report, shape)
        }
        dim => Err(Error::OutOfRange {
            name: "dimension",
            value: f64::from(dim),
            range: "2 or 3",
        }),
    }
}

fn run_in<S: Space>(
    point: &StatePoint,
    seed: u64,
    threads: usize,
    report: &(dyn Fn(u64) + Sync),
    shape: impl Fn(&StatePoint) -> Result<BodyShape<S>, Error>,
) -> Result<RunResult, Error> {
    let b = PeriodicBox::<S>::cubic(point.edge)?;
    let a = params::repulsion_from_compressibility::<S>(
        point.density,
        point.rc,
        point.kt,
        params::WATER_COMPRESSIBILITY,
    )?;
    let weight = PowerLaw::new(point.s)?;
    let thermostat =
        DpdThermostat::from_sigma_and_temperature(point.sigma, point.kt, point.rc, weight)?;
    let builder = Simulation::builder(b)
        .pair_force(SoftRepulsion::new(a, point.rc)?)
        .thermostat(thermostat)
        .time_step(point.dt)
        .seed(seed)
        .threads(threads)
        .shear_rate(point.shear_rate);
    let builder = if point.phi == 0.0 {
        builder.particles(ParticleSet::random_fluid(
            &b,
            point.density,
            point.kt,
            seed,
        )?)
    } else {
        let suspension = |placement| {
            Suspension::builder(b, shape(point)?, point.density)
                .volume_fraction(point.phi)
                .placement(placement)
                .cutoff(point.rc)
                .temperature(point.kt)
                .seed(seed)
                .build()
        };
        // Random insertion finds no room in concentrated suspensions: a lattice then.
        let suspension = match suspension(Placement::default()) {
            Err(Error::ColloidsDoNotFit { .. }) => suspension(Placement::Lattice)?,
            other => other?,
        };
        builder
            .particles(suspension.particles)
            .bodies(suspension.bodies)
    };
    let mut sim = builder.build()?;
    let mut progress = every(
        REPORT_INTERVAL,
        observe_fn(|_: &dyn View<S>, _| {
            report(REPORT_INTERVAL);
            Ok(())
        }),
    )?;
    sim.run_observed(point.equil, &mut progress)?;
    let (mut stress_parts, mut centre_solvent_rdf, mut viscosity_without_random) =
        (None, None, None);
    let (viscosity, kt) = if point.shear_rate == 0.0 {
        // Lags to one time unit, which holds the plateau of the running integral.
        let lags = (1.0 / point.dt).round().max(1.0) as usize;
        let block = (point.steps as usize / 10).max(lags + 1);
        let mut gk = GreenKubo::new(1, lags, block)?;
        let mut kt = TimeSeries::new();
        {
            let mut temperature = every(
                SAMPLE_INTERVAL,
                observe_fn(|sim: &dyn View<S>, _| {
                    kt.push(sim.kinetic_temperature());
                    Ok(())
                }),
            )?;
            sim.run_observed(point.steps, &mut (&mut gk, &mut temperature, &mut progress))?;
        }
        (gk.viscosity()?.viscosity, kt.mean()?)
    } else {
        let mut kt = TimeSeries::new();
        let mut stress = ShearStress::new();
        let mut rdf = if sim.bodies().is_empty() {
            None
        } else {
            Some(
                RadialDistribution::new(sim.periodic_box(), RDF_RANGE, RDF_BIN)?
                    .around_colloids(ColloidPair::CentreSolvent),
            )
        };
        {
            let temperature = observe_fn(|sim: &dyn View<S>, _| {
                kt.push(sim.kinetic_temperature());
                Ok(())
            });
            let mut sampler = every(SAMPLE_INTERVAL, (&mut stress, temperature))?;
            // The RDF (when there are colloids) is an observer of its own.
            let mut structure = every(RDF_INTERVAL, rdf.as_mut())?;
            sim.run_observed(
                point.steps,
                &mut (&mut sampler, &mut structure, &mut progress),
            )?;
        }
        stress_parts = StressPart::ALL
            .iter()
            .map(|&part| part_viscosity(stress.part(part), point.shear_rate))
            .collect::<Result<Vec<_>, _>>()
            .ok()
            .map(|parts| parts.try_into().expect("one estimate per part"));
        centre_solvent_rdf = rdf.map(|rdf| rdf.g()).transpose()?;
        viscosity_without_random = stress
            .viscosity_without_random(point.shear_rate)
            .ok()
            .map(Estimate::of);
        (stress.viscosity(point.shear_rate)?, kt.mean()?)
    };
    let n = sim.particles().len();
    let bodies = sim.bodies();
    let constituents = bodies.constituent_count();
    Ok(RunResult {
        viscosity: viscosity.value,
        stderr: viscosity.standard_error,
        kt,
        phi: constituents as f64 / n as f64,
        colloids: bodies.len(),
        stress_parts,
        viscosity_without_random,
        centre_solvent_rdf,
    })
}

/// The seeds' combination of the estimates `of` each run, if every run has one (equal
/// estimates, such as a solvent's zero springs, are their value).
fn combine_optional(
    runs: &[RunResult],
    of: impl Fn(&RunResult) -> Option<Estimate>,
) -> Result<Option<Measured>, Error> {
    let Some(estimates) = runs
        .iter()
        .map(|r| of(r).map(Estimate::measured))
        .collect::<Option<Result<Vec<Measured>, Error>>>()
        .transpose()?
    else {
        return Ok(None);
    };
    Ok(Some(match estimates.as_slice() {
        [one, ..] if estimates.iter().all(|e| e == one) => *one,
        _ => combine_seeds(&estimates)?.combined,
    }))
}

/// The seeds' results combined: the weighted mean with the Birge-scaled error for several,
/// the block error for one.
pub fn combine(runs: &[RunResult]) -> Result<PointResult, Error> {
    let first = runs.first().ok_or(Error::Missing("a finished run"))?;
    let viscosity = combine_optional(runs, |r| {
        Some(Estimate {
            value: r.viscosity,
            stderr: r.stderr,
        })
    })?
    .ok_or(Error::Missing("a finished run"))?;
    let parts: Vec<Option<Measured>> = (0..STRESS_PART_COUNT)
        .map(|k| combine_optional(runs, |r| r.stress_parts.map(|parts| parts[k])))
        .collect::<Result<_, _>>()?;
    let stress_parts = parts
        .into_iter()
        .collect::<Option<Vec<Measured>>>()
        .map(|parts| parts.try_into().expect("one estimate per part"));
    let centre_solvent_rdf = runs
        .iter()
        .map(|r| r.centre_solvent_rdf.as_deref())
        .collect::<Option<Vec<&[f64]>>>()
        .map(|seeds| {
            (0..seeds[0].len())
                .map(|k| seeds.iter().map(|g| g[k]).sum::<f64>() / seeds.len() as f64)
                .collect()
        });
    Ok(PointResult {
        viscosity,
        kt: runs.iter().map(|r| r.kt).sum::<f64>() / runs.len() as f64,
        phi: first.phi,
        colloids: first.colloids,
        stress_parts,
        viscosity_without_random: combine_optional(runs, |r| r.viscosity_without_random)?,
        centre_solvent_rdf,
    })
}

/// How an ensemble runs.
pub struct Ensemble {
    /// Seeds `first_seed..first_seed + seeds` of every point.
    pub first_seed: u64,
    pub seeds: u64,
    /// Runs side by side, one thread each (a lone run gets them all as threads).
    pub workers: usize,
    /// Where finished runs are written as they finish; a rerun resumes from it.
    pub results_file: Option<PathBuf>,
}

/// Runs every point of `points` for every seed, side by side with one progress bar over all
/// their steps (a line per percent on stderr where no bar is drawn, as under `mpirun`), prints
/// the sweep's wall time and runs per rank, and returns each point's combined result, in order.
///
/// Under `mpirun` (feature `mpi`) the runs are shared by the ranks; rank 0 alone returns, the
/// other ranks exit here once the sweep is done, so that the figures are written once.
pub fn measure(points: &[StatePoint], ensemble: &Ensemble) -> Result<Vec<PointResult>, String> {
    let text = |e: Error| e.to_string();
    let seeds = ensemble.first_seed..ensemble.first_seed + ensemble.seeds;
    let runs = points.len() * seeds.clone().count();
    let threads = if runs == 1 { ensemble.workers } else { 1 };
    let steps_of = |p: &StatePoint| p.total_steps() * ensemble.seeds;
    let total: u64 = points.iter().map(steps_of).sum();
    let bar = progress_bar(total);
    // Resumed runs count as done at once, at the mean length of a run.
    let mean_run = total / runs.max(1) as u64;
    let mut credited = 0;
    let mut percent = None;
    let mut sweep = Sweep::with_seeds(points.to_vec(), seeds)
        .workers(ensemble.workers.min(runs).max(1))
        .on_progress(|progress| {
            while credited < progress.resumed {
                credited += 1;
                bar.inc(mean_run);
            }
            let now = 100 * progress.done() / progress.total.max(1);
            if bar.is_hidden() && percent.is_none_or(|last| now > last) {
                percent = Some(now);
                eprintln!(
                    "{}/{} runs done ({} resumed, {} failed) after {:.1} s",
                    progress.done(),
                    progress.total,
                    progress.resumed,
                    progress.failed,
                    progress.elapsed.as_secs_f64()
                );
            }
        });
    if let Some(path) = &ensemble.results_file {
        sweep = sweep.results_file(path);
    }
    let results = sweep
        .run(|point, seed| run(point, seed, threads, &|steps| bar.inc(steps)))
        .map_err(text)?;
    bar.finish_and_clear();
    if !results.is_root() {
        std::process::exit(0); // rank 0 prints and writes
    }
    let per_rank: Vec<String> = results.runs_per_rank.iter().map(usize::to_string).collect();
    println!(
        "sweep: {} runs ({} resumed) in {:.1} s on {} rank(s); runs per rank: {}",
        results.finished.len() + results.failures.len(),
        results.resumed,
        results.wall_time.as_secs_f64(),
        per_rank.len(),
        per_rank.join(" ")
    );
    if let Some(failure) = results.failures.first() {
        return Err(format!(
            "the run of seed {} at {:?} failed: {}",
            failure.seed, failure.point, failure.error
        ));
    }
    (0..points.len())
        .map(|k| {
            let runs: Vec<RunResult> = results.for_point(k).map(|f| f.result.clone()).collect();
            combine(&runs).map_err(text)
        })
        .collect()
}

/// A progress bar over `steps` steps on stderr (drawn only when stderr is a terminal).
fn progress_bar(steps: u64) -> ProgressBar {
    let bar = ProgressBar::new(steps).with_finish(ProgressFinish::AndClear);
    let style =
        ProgressStyle::with_template("{msg:8} [{bar:30}] {percent}%, {elapsed} gone, {eta} left")
            .expect("a valid template")
            .progress_chars("=> ");
    bar.set_style(style);
    bar.set_message("shearing");
    bar
}
