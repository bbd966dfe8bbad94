//! The scaling benchmark: throughput of a whole DPD step against the number of particles, in 2D
//! and 3D, at one or more thread counts. It makes the data and the figure of
//! docs/performance.md.
//!
//! ```text
//! cargo run --release --example scaling -- [--out DIR] [--dim 2|3|both] [--max-particles N]
//!     [--threads-list 1,2] [--steps-budget M] [--quick]
//! ```
//!
//! The systems are the crate's two reference fluids, from random positions, in a cubic periodic
//! box whose edge is chosen so that `N = n L^d` is close to the target count:
//!
//! - 2D: the paper's solvent, n = 9, rc = 1, kT = 1, sigma = 3, w_D = (1 - r)^(1/2),
//!   a = 57.23 / 9 (water's compressibility, eq 30), dt = 0.01;
//! - 3D: the Groot-Warren fluid, n = 3, rc = 1, kT = 1, a = 25, gamma = 4.5, w_D = (1 - r)^2,
//!   dt = 0.04.
//!
//! Both use plain velocity Verlet and the default (automatic) Verlet-list skin. The targets are
//! 1e3, 3e3, 1e4, 3e4, 1e5, 3e5 and 1e6 particles, those below `--max-particles` and then
//! `--max-particles` itself (default 1e6). Each point builds a simulation, runs between 10 and
//! 50 untimed equilibration steps (which also settle the neighbor list and the thread pool),
//! then times `Simulation::run` for `max(20, budget / N)` steps (rounded up to a multiple of
//! 10), so that every point costs about `--steps-budget` particle-steps (default 2e7). For the
//! largest thread count `T > 1` the same system is also run as `T` one-thread copies side by
//! side (layout `copies`): what the machine gives `T` independent runs, the ceiling of `T`
//! threads on it, which on a shared virtual machine is well below `T` times one. The layouts of
//! one size are timed in turn in 10 blocks each, so that a slow spell of a shared machine falls
//! on all alike; each line printed ends with the speed-up over the first thread count, from the
//! total times and from the fastest blocks (what the machine gives when no other tenant gets in
//! the way). A particle-step is one particle advanced by one time step: pair forces,
//! thermostat, integration and neighbor-list upkeep.
//!
//! Each point is printed as it is measured; the results go to `DIR/scaling.csv` (default
//! `docs/figures`), header `dim,threads,particles,steps,seconds,particle_steps_per_s,
//! ns_per_particle_step,best_block_ns_per_particle_step,layout`, one row per point (`layout`
//! is `threads` or `copies`; the throughput of copies is that of all together), and
//! `DIR/scaling.svg`, the throughput in millions of particle-steps per second against N on a
//! log axis, one line per (dimension, layout, threads).
//! The thread counts default to 1 and the machine's available parallelism. `--quick` (a smoke
//! test) lowers the defaults to 30 000 particles and a budget of 2e6; explicit options win.
//!
//! Run it on an otherwise idle machine: the default sweep takes several minutes.

use dpd_figures::plot;

use clap::Parser;
use dpd::prelude::*;
use plot::{Figure, Panel, Series};
use plotters::prelude::SeriesLabelPosition;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The target particle counts, roughly logarithmic.
const TARGET_COUNTS: [usize; 7] = [1_000, 3_000, 10_000, 30_000, 100_000, 300_000, 1_000_000];
/// The fewest timed steps of a point, however large the system.
const MIN_TIMED_STEPS: u64 = 20;
/// The timed blocks of each point, interleaved with those of the other thread counts.
const ROUNDS: u64 = 10;
/// The range of untimed equilibration steps (half the budget's steps, clamped to it).
const EQUILIBRATION_STEPS: (u64, u64) = (10, 50);
/// Cutoff radius (DPD length unit) and temperature of both systems.
const RC: f64 = 1.0;
const KT: f64 = 1.0;
/// The seed of the initial state and of the pair noise.
const SEED: u64 = 1;
/// The CSV header, fixed: docs/performance.md reads these columns.
const CSV_HEADER: &str = "dim,threads,particles,steps,seconds,particle_steps_per_s,\
    ns_per_particle_step,best_block_ns_per_particle_step,layout";

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Dims {
    #[value(name = "2")]
    Two,
    #[value(name = "3")]
    Three,
    Both,
}

#[derive(Parser, Debug)]
#[command(about = "DPD scaling benchmark: throughput against particle count and threads")]
struct Args {
    /// Output folder for scaling.csv and scaling.svg (created if missing).
    #[arg(long, default_value = "docs/figures")]
    out: PathBuf,
    /// Dimensions to measure.
    #[arg(long, value_enum, default_value = "both")]
    dim: Dims,
    /// Largest particle count [default: 1000000, 30000 with --quick].
    #[arg(long)]
    max_particles: Option<usize>,
    /// Comma-separated thread counts [default: 1 and the available parallelism].
    #[arg(long, value_delimiter = ',')]
    threads_list: Vec<usize>,
    /// Particle-steps timed per point; steps = max(20, budget / N) [default: 2e7, 2e6 with
    /// --quick].
    #[arg(long)]
    steps_budget: Option<f64>,
    /// Smoke test: smaller defaults for --max-particles and --steps-budget.
    #[arg(long)]
    quick: bool,
}

/// The sweep, from the arguments and their defaults.
struct Settings {
    out: PathBuf,
    dims: Vec<usize>,
    counts: Vec<usize>,
    threads: Vec<usize>,
    budget: f64,
}

impl Settings {
    fn from_args(args: Args) -> Result<Self, String> {
        let max = args
            .max_particles
            .unwrap_or(if args.quick { 30_000 } else { 1_000_000 });
        if max < 2 {
            return Err(format!("--max-particles must be at least 2, got {max}"));
        }
        let mut counts: Vec<usize> = TARGET_COUNTS.into_iter().filter(|&n| n < max).collect();
        counts.push(max);
        let budget = args
            .steps_budget
            .unwrap_or(if args.quick { 2e6 } else { 2e7 });
        if !(budget.is_finite() && budget > 0.0) {
            return Err(format!(
                "--steps-budget must be a positive number, got {budget}"
            ));
        }
        let threads = if args.threads_list.is_empty() {
            let available = std::thread::available_parallelism().map_or(1, |n| n.get());
            if available > 1 {
                vec![1, available]
            } else {
                vec![1]
            }
        } else {
            args.threads_list
        };
        if threads.contains(&0) {
            return Err("--threads-list: every thread count must be at least 1".to_string());
        }
        let dims = match args.dim {
            Dims::Two => vec![2],
            Dims::Three => vec![3],
            Dims::Both => vec![2, 3],
        };
        Ok(Self {
            out: args.out,
            dims,
            counts,
            threads,
            budget,
        })
    }
}

/// One system's physics: everything but the box, which each point sizes.
#[derive(Debug, Clone, Copy)]
struct System {
    density: f64,
    repulsion: f64,
    thermostat: DpdThermostat<PowerLaw>,
    dt: f64,
}

impl System {
    /// The 2D solvent of the paper or the 3D Groot-Warren fluid.
    fn for_dim(dim: usize) -> Result<Self, Error> {
        Ok(if dim == 2 {
            Self {
                density: 9.0,
                // Eq 30 (water's compressibility) at n = 9, rc = 1, kT = 1.
                repulsion: 57.23 / 9.0,
                thermostat: DpdThermostat::from_sigma_and_temperature(
                    3.0,
                    KT,
                    RC,
                    PowerLaw::new(0.5)?,
                )?,
                dt: 0.01,
            }
        } else {
            Self {
                density: 3.0,
                repulsion: 25.0,
                thermostat: DpdThermostat::from_gamma_and_temperature(
                    4.5,
                    KT,
                    RC,
                    PowerLaw::new(2.0)?,
                )?,
                dt: 0.04,
            }
        })
    }
}

/// One measurement.
#[derive(Debug, Clone, Copy)]
struct Point {
    dim: usize,
    threads: usize,
    /// 1 for one simulation on `threads` threads; `threads` for as many one-thread copies run
    /// side by side (the machine's ceiling for that many threads).
    copies: usize,
    particles: usize,
    steps: u64,
    seconds: f64,
    /// The time of the fastest block, per step: what the machine gives when no other tenant
    /// gets in the way.
    best_step_seconds: f64,
    /// The kinetic temperature at the end, a sanity check (should be near 1).
    kinetic_temperature: f64,
}

impl Point {
    fn particle_steps_per_s(&self) -> f64 {
        (self.copies * self.particles) as f64 * self.steps as f64 / self.seconds
    }

    fn ns_per_particle_step(&self) -> f64 {
        1e9 / self.particle_steps_per_s()
    }

    fn best_ns_per_particle_step(&self) -> f64 {
        1e9 * self.best_step_seconds / (self.copies * self.particles) as f64
    }

    fn layout(&self) -> &'static str {
        if self.copies > 1 { "copies" } else { "threads" }
    }

    fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{:.6},{:.1},{:.4},{:.4},{}",
            self.dim,
            self.threads,
            self.particles,
            self.steps,
            self.seconds,
            self.particle_steps_per_s(),
            self.ns_per_particle_step(),
            self.best_ns_per_particle_step(),
            self.layout()
        )
    }
}

/// Builds one system of about `target` particles per thread count, and for the largest count
/// `T > 1` also `T` one-thread copies to run side by side (what the machine gives `T` independent
/// runs: the ceiling of `T` threads on it), equilibrates each, then times them in turn,
/// [`ROUNDS`] blocks each, so that a slow spell of a shared machine falls on every layout alike
/// and their ratio stays fair.
fn measure<S: Space>(
    system: &System,
    target: usize,
    threads: &[usize],
    budget: f64,
) -> Result<Vec<Point>, Error> {
    let edge = (target as f64 / system.density).powf(1.0 / S::DIM as f64);
    let periodic_box = PeriodicBox::<S>::cubic(edge)?;
    let particles = ParticleSet::random_fluid(&periodic_box, system.density, KT, SEED)?;
    let n = particles.len();
    // Float to integer casts saturate, so a huge budget cannot overflow.
    let block = ((budget / n as f64) as u64)
        .max(MIN_TIMED_STEPS)
        .div_ceil(ROUNDS);
    let equilibration =
        ((budget / (2.0 * n as f64)) as u64).clamp(EQUILIBRATION_STEPS.0, EQUILIBRATION_STEPS.1);
    let build = |threads: usize| {
        let mut sim = Simulation::builder(periodic_box)
            .particles(particles.clone())
            .pair_force(SoftRepulsion::new(system.repulsion, RC)?)
            .thermostat(system.thermostat)
            .integrator(VelocityVerlet::new())
            .time_step(system.dt)
            .seed(SEED)
            .threads(threads)
            .build()?;
        sim.run(equilibration)?;
        Ok::<_, Error>(sim)
    };
    // (threads, copies, the simulations: one on `threads` threads, or `copies` on one each).
    let mut layouts = Vec::new();
    for &t in threads {
        layouts.push((t, 1, vec![build(t)?]));
    }
    let most = threads.iter().copied().max().unwrap_or(1);
    if most > 1 {
        layouts.push((
            most,
            most,
            (0..most).map(|_| build(1)).collect::<Result<_, _>>()?,
        ));
    }
    let mut seconds = vec![(0.0, f64::INFINITY); layouts.len()];
    for _ in 0..ROUNDS {
        for ((_, _, sims), (total, best)) in layouts.iter_mut().zip(&mut seconds) {
            let start = Instant::now();
            if let [sim] = sims.as_mut_slice() {
                sim.run(block)?;
            } else {
                std::thread::scope(|scope| {
                    let runs: Vec<_> = sims
                        .iter_mut()
                        .map(|sim| scope.spawn(move || sim.run(block)))
                        .collect();
                    runs.into_iter()
                        .try_for_each(|run| run.join().expect("a copy panicked"))
                })?;
            }
            let elapsed = start.elapsed().as_secs_f64();
            *total += elapsed;
            *best = best.min(elapsed);
        }
    }
    Ok(layouts
        .iter()
        .zip(seconds)
        .map(|((threads, copies, sims), (seconds, best))| Point {
            dim: S::DIM,
            threads: *threads,
            copies: *copies,
            particles: n,
            steps: block * ROUNDS,
            seconds,
            best_step_seconds: best / block as f64,
            kinetic_temperature: sims[0].kinetic_temperature(),
        })
        .collect())
}

/// Measures every (count, threads) point of one dimension, printing and recording each, and the
/// speed-up of each thread count over the first.
fn sweep<S: Space>(
    settings: &Settings,
    csv: &mut Csv,
    points: &mut Vec<Point>,
) -> Result<(), String> {
    let system = System::for_dim(S::DIM).map_err(|e| e.to_string())?;
    for &target in &settings.counts {
        let measured = measure::<S>(&system, target, &settings.threads, settings.budget)
            .map_err(|e| format!("dim={} particles~{target}: {e}", S::DIM))?;
        for point in &measured {
            println!(
                "dim={} threads={} layout={} particles={} steps={} seconds={:.3} \
                 particle_steps_per_s={:.4e} ns_per_particle_step={:.2} kT={:.3} \
                 speedup={:.2} best_block_speedup={:.2}",
                point.dim,
                point.threads,
                point.layout(),
                point.particles,
                point.steps,
                point.seconds,
                point.particle_steps_per_s(),
                point.ns_per_particle_step(),
                point.kinetic_temperature,
                point.particle_steps_per_s() / measured[0].particle_steps_per_s(),
                point.copies as f64 * measured[0].best_step_seconds / point.best_step_seconds
            );
            csv.row(point)?;
        }
        points.extend(measured);
    }
    Ok(())
}

/// The CSV file, written and flushed row by row so that an interrupted sweep keeps its data.
struct Csv {
    path: PathBuf,
    file: BufWriter<File>,
}

impl Csv {
    fn create(path: PathBuf) -> Result<Self, String> {
        let file =
            File::create(&path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        let mut csv = Self {
            path,
            file: BufWriter::new(file),
        };
        csv.line(CSV_HEADER)?;
        Ok(csv)
    }

    fn row(&mut self, point: &Point) -> Result<(), String> {
        self.line(&point.csv_row())
    }

    fn line(&mut self, line: &str) -> Result<(), String> {
        writeln!(self.file, "{line}")
            .and_then(|()| self.file.flush())
            .map_err(|e| format!("cannot write {}: {e}", self.path.display()))
    }
}

/// The throughput plot: one line per (dimension, threads, layout), log x axis.
fn plot(points: &[Point], path: &Path) -> Result<(), String> {
    // (N, millions of particle-steps per second) for each (dimension, threads, copies).
    let mut lines: BTreeMap<(usize, usize, usize), Vec<(f64, f64)>> = BTreeMap::new();
    for p in points {
        let xy = (p.particles as f64, p.particle_steps_per_s() / 1e6);
        lines
            .entry((p.dim, p.threads, p.copies))
            .or_default()
            .push(xy);
    }
    let (n_min, n_max) = points.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), p| {
        let n = p.particles as f64;
        (lo.min(n), hi.max(n))
    });
    let rate_max = points
        .iter()
        .map(|p| p.particle_steps_per_s() / 1e6)
        .fold(0.0_f64, f64::max);
    let series = lines
        .into_iter()
        .map(|((dim, threads, copies), points)| {
            let fluid = if dim == 2 {
                "2D solvent (n = 9)"
            } else {
                "3D Groot-Warren (n = 3)"
            };
            let plural = if threads == 1 { "" } else { "s" };
            let label = if copies > 1 {
                format!("{fluid}, {copies} one-thread copies side by side")
            } else {
                format!("{fluid}, {threads} thread{plural}")
            };
            Series {
                label,
                points,
                line: true,
                dashed: copies > 1,
                markers: copies == 1,
                y_errors: Vec::new(),
            }
        })
        .collect();
    Figure {
        title: "dpd scaling: DPD fluid throughput (velocity Verlet)".to_string(),
        size: (960, 600),
        panels: vec![Panel {
            x_label: "particles N".to_string(),
            y_label: "throughput (million particle-steps / s)".to_string(),
            x_range: n_min / 1.5..n_max * 1.5,
            y_range: 0.0..(rate_max * 1.15).max(1e-3),
            log_x: true,
            legend_position: SeriesLabelPosition::LowerRight,
            series,
        }],
    }
    .draw(path)
}

fn run(args: Args) -> Result<(), String> {
    let settings = Settings::from_args(args)?;
    std::fs::create_dir_all(&settings.out)
        .map_err(|e| format!("cannot create {}: {e}", settings.out.display()))?;
    let csv_path = settings.out.join("scaling.csv");
    let svg_path = settings.out.join("scaling.svg");
    println!(
        "scaling: dims={:?} threads={:?} particles<={:?} budget={:e} particle-steps per point, \
         available_parallelism={}",
        settings.dims,
        settings.threads,
        settings.counts.last().copied().unwrap_or(0),
        settings.budget,
        std::thread::available_parallelism().map_or(1, |n| n.get()),
    );
    let mut csv = Csv::create(csv_path.clone())?;
    let mut points = Vec::new();
    for &dim in &settings.dims {
        if dim == 2 {
            sweep::<D2>(&settings, &mut csv, &mut points)?;
        } else {
            sweep::<D3>(&settings, &mut csv, &mut points)?;
        }
    }
    plot(&points, &svg_path)?;
    println!(
        "wrote {} ({} points) and {}",
        csv_path.display(),
        points.len(),
        svg_path.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
