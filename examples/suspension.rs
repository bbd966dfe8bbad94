//! A colloidal suspension: rigid colloids of tethered DPD particles in the DPD solvent, run
//! end to end (section 5 of the paper).
//!
//! ```text
//! cargo run --release --example suspension -- [--dim 2|3] [--density N] [--box L] [--rc RC]
//!     [--kt KT] [--sigma S] [--s S] [--a A] [--dt DT] [--constituents P]
//!     [--shape disc|octahedron|cube] [--phi PHI | --colloids K] [--spring H]
//!     [--coupling paper|reaction] [--steps N] [--equil N] [--seed N] [--threads T]
//!     [--save FILE] [--resume FILE] [--xyz-out FILE] [--every K]
//! ```
//!
//! Defaults are the paper's 2D suspension: the solvent of `fluid` (n = 9, box 20 x 20, rc = 1,
//! kT = 1, sigma = 3, s = 1/2, a from the compressibility of water, eq 30 in 2D and eq 31 in
//! 3D, dt = 0.01) holding discs of 4 constituents (one at the centre, three on a rim of radius
//! `0.25 d_bar`, `d_bar = n^(-1/d)` the mean spacing) at the volume fraction phi = 0.1 (eq 23,
//! the number fraction of constituents), each constituent tied to its site by a spring of
//! stiffness H = 3000, the bodies driven by the springs' reactions (the library's default,
//! which conserves momentum and keeps every temperature at kT; `--coupling paper` drives them
//! by the DPD forces on their constituents instead, eqs 20-21 as the paper states them, which
//! heats the constituents: see `dpd::body`). In 3D the colloids are octahedra (6 constituents, the default) or cubes
//! (8), their sites at `0.25 d_bar` from the centre; `--constituents` is for discs only.
//!
//! `--phi` asks for a volume fraction, met to the nearest whole colloid; `--colloids` for a
//! number of colloids. Centres are placed at random, at least a colloid diameter plus `d_bar`
//! apart; when random insertion finds no room (concentrated suspensions), they go on the
//! lattice that keeps them farthest apart instead, and a line on stderr says so. Everything
//! starts at temperature kT.
//!
//! After `--equil` untimed steps it runs `--steps` timed ones, sampling every 10 steps the
//! kinetic temperature of all DPD particles (solvent and constituents, from their peculiar
//! velocities), the translational and rotational temperatures of the bodies, and the mean
//! squared spring extension `<|r_i - r_site|^2>` (`d kT / H` at equilibrium), and prints as
//! its last line on stdout
//!
//! ```text
//! summary dim=2 colloids=K particles=N phi=0.1000 kT=1.0003 kT_bodies=0.98 kT_rotation=1.01 spring_extension2=0.000667 katom_steps_per_s=1234.5 state_hash=0123456789abcdef
//! ```
//!
//! with the averages over the samples, `phi` the volume fraction reached, the throughput in
//! thousands of particle-steps per second of the timed steps (particles counts every DPD
//! particle, constituents included; the time spent sampling and writing files is left out) and
//! the hash of the final state (16 hex digits).
//!
//! With `--save FILE` it writes a checkpoint of the final state, and with `--resume FILE` it
//! continues from one instead of a new suspension: `--equil` is ignored (the checkpoint's step
//! counter already counts the steps of the run that wrote it) and it runs `--steps` more. The
//! system flags must be those of the run that wrote the checkpoint (`--dim`, `--density`,
//! `--box`, `--rc`, `--kt`, `--sigma`, `--s`, `--a`, `--dt`, `--seed`, the colloids' shape and
//! number, `--spring`, `--coupling`); a difference is an error naming it. `--threads` may
//! differ: the trajectory does not depend on it. So `--steps 200 --save a.chk` followed by
//! `--resume a.chk --steps 200` ends in the same state (`state_hash`) as one run of
//! `--steps 400`.
//!
//! During the timed steps, `--xyz-out FILE` writes an extended XYZ trajectory of all particles
//! (OVITO, ASE), a frame every `--every K` steps (default 100), on the steps that are multiples
//! of K counted from the start, equilibration included. A progress bar is drawn on stderr when
//! stderr is a terminal. Errors are one `error: ...` line on stderr and exit code 1.
//!
//! Built with the feature `mpi` and started by `mpirun` on more than one rank, the run is
//! shared by the ranks (`SimulationBuilder::build_decomposed`: a grid of sub-boxes, each rank
//! holding its own, the trajectory of one process bit for bit). The samples are sums over the
//! ranks, with no rank gathering the state (the last digits of the temperatures and of the
//! extension may differ from one process's, summed in floating point); with `--xyz-out`, rank 0
//! samples as in one process on the state gathered to it every 10 steps and writes the
//! trajectory. `--save` is written once; rank 0 prints the summary with `ranks=N`; no progress
//! bar is drawn (it would gather the state every step).

use clap::Parser;
use dpd::body::{
    BodyShape, Coupling, HarmonicTether, PAPER_SITE_RADIUS_RATIO, Placement, Suspension,
};
use dpd::io::XyzWriter;
use dpd::params;
use dpd::prelude::*;
use dpd::simulation::Checkpoint;
use dpd::simulation::{every, observe_fn};
use runs::{Timed, finish, progress_bar, report_checkpoint, same_system};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use dpd_figures::runs;

/// The observables are sampled every this many steps.
const SAMPLE_INTERVAL: u64 = 10;

/// The colloids' shape.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq)]
enum Shape {
    /// 2D: a centre site and `--constituents - 1` on a circle (the paper's disc).
    Disc,
    /// 3D: 6 sites at the vertices of an octahedron.
    Octahedron,
    /// 3D: 8 sites at the vertices of a cube.
    Cube,
}

/// What drives the bodies.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq)]
enum CouplingArg {
    /// The DPD forces on the constituents (eqs 20-21).
    Paper,
    /// The springs' reactions (conserves momentum).
    Reaction,
}

#[derive(Parser, Debug)]
#[command(
    about = "Colloidal suspension in a periodic box: equilibrate, time, summarise",
    allow_negative_numbers = true
)]
struct Args {
    /// Dimension, 2 or 3.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    dim: u8,
    /// Number density n of all particles, constituents included.
    #[arg(long, default_value_t = 9.0)]
    density: f64,
    /// Box edge L (the box is L x L or L x L x L).
    #[arg(long = "box", default_value_t = 20.0)]
    edge: f64,
    /// Cutoff radius rc.
    #[arg(long, default_value_t = 1.0)]
    rc: f64,
    /// Temperature kT.
    #[arg(long, default_value_t = 1.0)]
    kt: f64,
    /// Noise amplitude sigma (gamma = sigma^2 / 2kT).
    #[arg(long, default_value_t = 3.0)]
    sigma: f64,
    /// Exponent s of w_D = (1 - r/rc)^s.
    #[arg(long, default_value_t = 0.5)]
    s: f64,
    /// Repulsion a; default: from water's compressibility (eq 30 in 2D, eq 31 in 3D).
    #[arg(long)]
    a: Option<f64>,
    /// Time step.
    #[arg(long, default_value_t = 0.01)]
    dt: f64,
    /// Constituents of a disc (2D only; default 4).
    #[arg(long)]
    constituents: Option<usize>,
    /// The colloids' shape (default: disc in 2D, octahedron in 3D).
    #[arg(long, value_enum)]
    shape: Option<Shape>,
    /// Volume fraction phi (eq 23; default 0.1), met to the nearest whole colloid.
    #[arg(long, conflicts_with = "colloids")]
    phi: Option<f64>,
    /// Number of colloids, instead of --phi.
    #[arg(long)]
    colloids: Option<usize>,
    /// Spring stiffness H of the tethers.
    #[arg(long, default_value_t = 3000.0)]
    spring: f64,
    /// What drives the bodies.
    #[arg(long, value_enum, default_value_t = CouplingArg::Reaction)]
    coupling: CouplingArg,
    /// Timed steps.
    #[arg(long, default_value_t = 5000)]
    steps: u64,
    /// Untimed equilibration steps (ignored with --resume).
    #[arg(long, default_value_t = 1000)]
    equil: u64,
    /// Seed of the initial state and of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Threads (default: all cores, or RAYON_NUM_THREADS).
    #[arg(long)]
    threads: Option<usize>,
    /// Write a checkpoint of the final state here (after --equil and --steps).
    #[arg(long)]
    save: Option<PathBuf>,
    /// Continue from this checkpoint instead of a new suspension, for --steps more steps (no
    /// --equil). The system flags must be those of the run that wrote it.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Write an extended XYZ trajectory of the timed steps here.
    #[arg(long)]
    xyz_out: Option<PathBuf>,
    /// Steps between trajectory frames.
    #[arg(long, default_value_t = 100)]
    every: u64,
}

type Colloids<S> =
    SimulationBuilder<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet, HarmonicTether>;
type Suspended<S> =
    Simulation<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet, HarmonicTether>;

fn main() -> ExitCode {
    let args = Args::parse();
    let text = |e: Error| e.to_string();
    let site_radius = |dim| {
        match dim {
            2 => params::mean_spacing::<D2>(args.density),
            _ => params::mean_spacing::<D3>(args.density),
        }
        .map(|d_bar| PAPER_SITE_RADIUS_RATIO * d_bar)
        .map_err(text)
    };
    let result = match (
        args.dim,
        args.shape.unwrap_or(if args.dim == 2 {
            Shape::Disc
        } else {
            Shape::Octahedron
        }),
    ) {
        (2, Shape::Disc) => site_radius(2)
            .and_then(|r| BodyShape::disc(args.constituents.unwrap_or(4), r).map_err(text))
            .and_then(|shape| run::<D2>(&args, shape)),
        (3, shape @ (Shape::Octahedron | Shape::Cube)) => {
            if args.constituents.is_some() {
                Err("--constituents is for discs (2D); an octahedron has 6, a cube 8".to_string())
            } else {
                site_radius(3)
                    .and_then(|r| {
                        match shape {
                            Shape::Cube => BodyShape::cube(r, false),
                            _ => BodyShape::octahedron(r, false),
                        }
                        .map_err(text)
                    })
                    .and_then(|shape| run::<D3>(&args, shape))
            }
        }
        (dim, shape) => Err(format!(
            "the shape {} is not one of dimension {dim}: discs are 2D, octahedra and \
             cubes 3D",
            format!("{shape:?}").to_lowercase()
        )),
    };
    finish(result)
}

/// The builder the flags describe: a new suspension, or the checkpoint of `--resume` after
/// checking that it is of the same system; and the equilibration steps.
fn starting_point<S: Space>(
    args: &Args,
    a: f64,
    shape: BodyShape<S>,
) -> Result<(Colloids<S>, u64), String> {
    let text = |e: Error| e.to_string();
    let periodic_box = PeriodicBox::<S>::cubic(args.edge).map_err(text)?;
    let weight = PowerLaw::new(args.s).map_err(text)?;
    let force = SoftRepulsion::new(a, args.rc).map_err(text)?;
    let thermostat =
        DpdThermostat::from_sigma_and_temperature(args.sigma, args.kt, args.rc, weight)
            .map_err(text)?;
    let integrator = VelocityVerlet::new();
    let tether = HarmonicTether::new(args.spring).map_err(text)?;
    let coupling = match args.coupling {
        CouplingArg::Paper => Coupling::Paper,
        CouplingArg::Reaction => Coupling::Reaction,
    };
    let phi = args.phi.unwrap_or(0.1);
    let Some(path) = &args.resume else {
        let suspension = |placement| {
            let builder = Suspension::builder(periodic_box, shape.clone(), args.density)
                .placement(placement)
                .cutoff(args.rc)
                .temperature(args.kt)
                .seed(args.seed);
            match args.colloids {
                Some(k) => builder.colloids(k),
                None => builder.volume_fraction(phi),
            }
            .build()
        };
        let suspension = match suspension(Placement::default()) {
            Err(random @ Error::ColloidsDoNotFit { .. }) => {
                let lattice = suspension(Placement::Lattice).map_err(text)?;
                eprintln!("random placement failed ({random}); the colloids are on a lattice");
                lattice
            }
            other => other.map_err(text)?,
        };
        let builder = Simulation::builder(periodic_box)
            .particles(suspension.particles)
            .bodies(suspension.bodies)
            .tether(tether)
            .coupling(coupling)
            .pair_force(force)
            .thermostat(thermostat)
            .integrator(integrator)
            .time_step(args.dt)
            .seed(args.seed);
        return Ok((builder, args.equil));
    };
    let checkpoint = Checkpoint::<S, _, _, _, HarmonicTether>::load(path).map_err(text)?;
    let count = (args.density * periodic_box.volume()).round() as usize;
    let colloids = args
        .colloids
        .unwrap_or_else(|| (phi * count as f64 / shape.len() as f64).round() as usize);
    let bodies = &checkpoint.bodies;
    let differences = [
        ("box", checkpoint.periodic_box != periodic_box),
        ("particle count", checkpoint.particles.len() != count),
        ("force", checkpoint.force != force),
        ("thermostat", checkpoint.thermostat != thermostat),
        ("integrator", checkpoint.integrator != integrator),
        ("time step", checkpoint.time_step != args.dt),
        ("seed", checkpoint.seed != args.seed),
        ("colloid count", bodies.bodies.len() != colloids),
        (
            "colloid shape",
            bodies
                .bodies
                .iter()
                .any(|b| bodies.shapes.get(b.shape as usize) != Some(&shape)),
        ),
        ("spring", checkpoint.tether != tether),
        ("coupling", checkpoint.coupling != coupling),
    ];
    same_system(path, &differences)?;
    eprintln!(
        "resuming from step {} of {}",
        checkpoint.step,
        path.display()
    );
    Ok((SimulationBuilder::from_checkpoint(checkpoint), 0))
}

fn run<S: Space>(args: &Args, shape: BodyShape<S>) -> Result<String, String> {
    let text = |e: Error| e.to_string();
    let a = match args.a {
        Some(a) => a,
        None => params::repulsion_from_compressibility::<S>(
            args.density,
            args.rc,
            args.kt,
            params::WATER_COMPRESSIBILITY,
        )
        .map_err(text)?,
    };
    let (builder, equil) = starting_point::<S>(args, a, shape)?;
    let builder = match args.threads {
        Some(threads) => builder.threads(threads),
        None => builder,
    };
    #[cfg(feature = "mpi")]
    {
        let session = dpd::ensemble::MpiSession::start().map_err(text)?;
        if session.size() > 1 {
            return decomposed(args, builder, equil, &session);
        }
    }
    let mut sim = builder.build().map_err(text)?;
    // Open the trajectory before running, so that a bad path fails at once.
    let xyz = trajectory(args)?;
    let bar = progress_bar(equil + args.steps);
    // A resumed run starts at the checkpoint's step; the bar counts this run's steps.
    let first_step = sim.current_step();
    let progress = || {
        observe_fn(|sim: &dyn View<S>, _| {
            bar.set_position(sim.current_step() - first_step);
            Ok(())
        })
    };
    bar.set_message("equilibration");
    sim.run_observed(equil, &mut progress()).map_err(text)?;
    bar.set_message("production");
    let mut samples = Samples::default();
    let mut observers = (
        Timed::new((
            every(SAMPLE_INTERVAL, samples.sampler()).map_err(text)?,
            xyz,
        )),
        progress(),
    );
    let start = Instant::now();
    sim.run_observed(args.steps, &mut observers).map_err(text)?;
    let elapsed = start.elapsed();
    let observed = observers.0.elapsed;
    drop(observers);
    bar.finish_and_clear();
    // The throughput is that of the simulation alone.
    let seconds = (elapsed - observed).as_secs_f64();
    eprintln!(
        "a={a} neighbor skin {:.3}, list builds {}",
        sim.neighbor_skin(),
        sim.neighbor_builds()
    );
    save(args, &sim)?;
    let (n, bodies) = (sim.particles().len(), sim.bodies());
    Ok(summary(
        (n, bodies),
        sim.state_hash(),
        &samples,
        args.steps,
        seconds,
        None,
    ))
}

/// The run shared by the ranks of an MPI job (feature `mpi`, under `mpirun` with more than
/// one rank): built decomposed, each rank keeping its share
/// (`SimulationBuilder::build_decomposed`, the trajectory of one process bit for bit),
/// `--equil` and `--steps` run so, sampled by sums over the ranks (`Decomposed::run_sampled`)
/// or, with `--xyz-out`, sampled as in one process by rank 0 on the state gathered to it, which
/// writes the trajectory (the throughput counts the gathers). `--save` is written once, and
/// rank 0 prints the summary with `ranks=N` (no progress bar: it would gather the state every
/// step).
#[cfg(feature = "mpi")]
fn decomposed<S: Space>(
    args: &Args,
    builder: Colloids<S>,
    equil: u64,
    session: &dpd::ensemble::MpiSession,
) -> Result<String, String> {
    let text = |e: Error| e.to_string();
    let mut run = builder
        .build_decomposed(dpd::simulation::MpiTransport::new(session).map_err(text)?)
        .map_err(text)?;
    // Rank 0 writes the trajectory, on the state gathered to it alone; a failure to open it
    // stops every rank. Whether there is one is the command line's choice, the same on every
    // rank.
    let opened = match session.rank() {
        0 => trajectory(args).map_err(Error::external),
        _ => Ok(None),
    };
    let xyz = run.agree_on(opened).map_err(text)?;
    run.run(equil).map_err(text)?;
    let mut samples = Samples::default();
    let start = Instant::now();
    if args.xyz_out.is_none() {
        run.run_sampled(args.steps, SAMPLE_INTERVAL, |s| {
            samples.add([
                s.kinetic_temperature,
                s.body_translational_temperature.unwrap_or(f64::NAN),
                s.body_rotational_temperature.unwrap_or(f64::NAN),
                s.mean_squared_extension.unwrap_or(f64::NAN),
            ]);
            Ok(())
        })
        .map_err(text)?;
    } else {
        let sampler = every(SAMPLE_INTERVAL, samples.sampler()).map_err(text)?;
        let mut observers = (session.rank() == 0).then_some((sampler, xyz));
        run.run_observed(args.steps, &mut observers).map_err(text)?;
    }
    let seconds = start.elapsed().as_secs_f64();
    if let Some(path) = &args.save {
        run.save_checkpoint(path).map_err(text)?;
        if run.rank() == 0 {
            report_checkpoint(run.current_step(), path);
        }
    }
    let (ranks, state_hash) = (run.ranks(), run.state_hash().map_err(text)?);
    let whole = (run.particle_count(), run.bodies());
    // The summary is rank 0's; the others end quietly.
    Ok(match run.rank() {
        0 => summary(
            whole,
            state_hash,
            &samples,
            args.steps,
            seconds,
            Some(ranks),
        ),
        _ => String::new(),
    })
}

/// The `--xyz-out` trajectory, a frame every `--every` steps.
fn trajectory(args: &Args) -> Result<Option<dpd::simulation::Every<XyzWriter>>, String> {
    args.xyz_out
        .as_ref()
        .map(|path| XyzWriter::create(path).and_then(|w| every(args.every, w)))
        .transpose()
        .map_err(|e| e.to_string())
}

/// The `--save` checkpoint of the final state.
fn save<S: Space>(args: &Args, sim: &Suspended<S>) -> Result<(), String> {
    let Some(path) = &args.save else {
        return Ok(());
    };
    sim.save_checkpoint(path).map_err(|e| e.to_string())?;
    report_checkpoint(sim.current_step(), path);
    Ok(())
}

/// The sums of the sampled kinetic temperature, the bodies' translational and rotational
/// temperatures and the mean squared spring extension.
#[derive(Default)]
struct Samples {
    sums: [f64; 4],
    count: u64,
}

impl Samples {
    /// An observer adding each sample.
    fn sampler<S: Space>(&mut self) -> impl dpd::simulation::Observer<S> + Send + '_ {
        observe_fn(|sim: &dyn View<S>, _| {
            self.add([
                sim.kinetic_temperature(),
                sim.body_translational_temperature().unwrap_or(f64::NAN),
                sim.bodies().rotational_temperature().unwrap_or(f64::NAN),
                sim.mean_squared_extension().unwrap_or(f64::NAN),
            ]);
            Ok(())
        })
    }

    /// Adds one sample of the four measures.
    fn add(&mut self, values: [f64; 4]) {
        for (sum, value) in self.sums.iter_mut().zip(values) {
            *sum += value;
        }
        self.count += 1;
    }
}

/// The summary line of a run of `steps` timed steps that took `seconds` (on `ranks` ranks of
/// an MPI job, when shared), of `(particles, bodies)` ending in the state of hash
/// `state_hash`.
fn summary<S: Space>(
    (n, bodies): (usize, &dpd::body::Bodies<S>),
    state_hash: u64,
    samples: &Samples,
    steps: u64,
    seconds: f64,
    ranks: Option<usize>,
) -> String {
    let [kt, kt_bodies, kt_rotation, extension2] =
        samples.sums.map(|sum| sum / samples.count.max(1) as f64);
    let (colloids, constituents) = (bodies.len(), bodies.constituent_count());
    let ranks = ranks.map(|r| format!(" ranks={r}")).unwrap_or_default();
    format!(
        "summary dim={} colloids={colloids} particles={n}{ranks} phi={:.4} kT={kt:.4} \
         kT_bodies={kt_bodies:.2} kT_rotation={kt_rotation:.2} spring_extension2={extension2:.6} \
         katom_steps_per_s={:.1} state_hash={state_hash:016x}",
        S::DIM,
        constituents as f64 / n as f64,
        n as f64 * steps as f64 / seconds / 1e3,
    )
}
