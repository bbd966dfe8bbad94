//! The DPD solvent: a periodic fluid from random positions, the crate's end-to-end benchmark.
//!
//! ```text
//! cargo run --release --example fluid -- [--dim 2|3] [--density N] [--box L] [--rc RC] [--kt KT]
//!     [--sigma S] [--s S] [--a A] [--dt DT] [--steps N] [--equil N] [--seed N] [--rdf-out FILE]
//!     [--save FILE] [--save-every K] [--resume FILE] [--config FILE] [--write-config FILE]
//!     [--xyz-out FILE] [--dump-out FILE] [--every K] [--thermo-out FILE] [--shear-rate G]
//! ```
//!
//! Defaults are the paper's 2D solvent (n = 9, rc = 1, kT = 1, sigma = 3, s = 1/2, a from the
//! compressibility of water, eq 30, dt = 0.01, box 20 x 20). After `--equil` untimed steps it
//! runs `--steps` timed ones, sampling temperature and pressure every 10 steps, and prints one
//! `summary` line. `--shear-rate G` shears it (Lees-Edwards boundary conditions), starting in
//! the imposed flow; the temperature and pressure are then those of the peculiar velocities.
//!
//! With `--rdf-out FILE` it also samples the radial distribution function of all particles
//! (eq 39) every 10 timed steps, with `q_max = min(3 rc, L/2)` and `dq = 0.01` (the paper's bin
//! width), and writes it to `FILE` as CSV (a `#` line naming it, then the header `q,g`). The time spent sampling it is
//! measured separately and left out of the throughput.
//!
//! A run is also a file: `--write-config FILE` writes the system flags (dimension, density, box,
//! rc, kT, sigma, s, a, dt, steps, equil, seed) as TOML, and `--config FILE` reads them from one
//! instead of the flags (which may then not be given); a run from the file and one from the
//! same flags end with the same `state_hash`.
//!
//! With `--save FILE` it writes a checkpoint of the final state (atomically), and with
//! `--save-every K` also every K steps of the timed run, so that a run that dies loses at most
//! K steps. With
//! `--resume FILE` it continues from one instead of random positions: `--equil` is ignored
//! (the checkpoint's step counter already counts the steps of the run that wrote it) and it
//! runs `--steps` more. The system flags describe the system as always and must be those of
//! the run that wrote the checkpoint (`--dim`, `--density`, `--box`, `--rc`, `--kt`,
//! `--sigma`, `--s`, `--a`, `--dt`, `--seed`); a difference is an error naming it, so that a
//! resumed run is never silently another system. `--threads` and `--skin` may differ: the
//! trajectory does not depend on them. So `--steps 200 --save a.chk` followed by
//! `--resume a.chk --steps 200` ends in the same state (`state_hash`) as one run of
//! `--steps 400`, both after the same `--equil` steps.
//!
//! During the timed steps, `--xyz-out FILE` writes an extended XYZ trajectory (OVITO, ASE) and
//! `--dump-out FILE` a LAMMPS text dump, a frame every `--every K` steps (default 100), and
//! `--thermo-out FILE` a CSV thermo log (step, time, kT, pressure tensor, energies) every 10
//! steps; the time spent writing them is left out of the throughput too. All sampling is on the
//! steps that are multiples of 10 (of K for frames) counted from the start, equilibration
//! included. A progress bar with steps/s and the time left is drawn on stderr when stderr is a
//! terminal, and nothing otherwise. The `summary` line is the last line on stdout.
//!
//! Built with the feature `mpi` and started by `mpirun` on more than one rank, the run is
//! shared by the ranks (`SimulationBuilder::build_decomposed`: a grid of sub-boxes, each rank
//! holding its own, the trajectory of one process bit for bit), and rank 0 prints the summary
//! with `ranks=N`; kT and the pressure are sampled as in one process (the same pressure at any
//! rank count), and rank 0 writes every file the flags ask for: the one-process run's files,
//! but for the thermo log's pressure, which differs from it in the last digits (the pair
//! virial of a decomposed run is summed in fixed point). Without files written as the run goes
//! (`--xyz-out`, `--dump-out`, `--thermo-out`, `--save-every`), no rank gathers the state:
//! the samples and the RDF are sums over the ranks (`Decomposed::run_sampled`,
//! `Decomposed::sample_summed`), the RDF the one-process run's byte for byte.

use clap::Parser;
use dpd::io::{LammpsDumpWriter, ThermoLog, XyzWriter};
use dpd::observe::{PressureTensor, RadialDistribution};
use dpd::params;
use dpd::prelude::*;
use dpd::simulation::Checkpoint;
use dpd::simulation::{Every, Observer, every, observe_fn};
use runs::{Timed, finish, progress_bar, report_checkpoint, same_system};
use std::io::BufWriter;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use dpd_figures::runs;

/// The RDF bin width (DPD length units), that of the paper's figures.
const RDF_BIN_WIDTH: f64 = 0.01;

/// Temperature, pressure, the RDF and the thermo log are sampled every this many steps.
const SAMPLE_INTERVAL: u64 = 10;

/// The run: what `--config` reads and `--write-config` writes (every key is required in the
/// file except `a`).
#[derive(clap::Args, Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct System {
    /// Dimension, 2 or 3.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    dim: u8,
    /// Number density n.
    #[arg(long, default_value_t = 9.0)]
    density: f64,
    /// Box edge L (the box is L x L or L x L x L).
    #[arg(long = "box", default_value_t = 20.0)]
    #[serde(rename = "box")]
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
    #[serde(default, skip_serializing_if = "Option::is_none")]
    a: Option<f64>,
    /// Time step.
    #[arg(long, default_value_t = 0.01)]
    dt: f64,
    /// Timed steps.
    #[arg(long, default_value_t = 5000)]
    steps: u64,
    /// Untimed equilibration steps (ignored with --resume: the checkpoint's step counter
    /// already counts those of the run that wrote it).
    #[arg(long, default_value_t = 1000)]
    equil: u64,
    /// Seed of the initial state and of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

#[derive(Parser, Debug)]
#[command(
    about = "DPD solvent in a periodic box: equilibrate, time, summarise",
    allow_negative_numbers = true
)]
struct Args {
    #[command(flatten)]
    system: System,
    /// Read the run (the system flags above: dimension, density, box, rc, kT, sigma, s, a, dt,
    /// steps, equil, seed) from this TOML file instead of the flags, which may then not be
    /// given; `--write-config` writes one.
    #[arg(long, conflicts_with = "System")]
    config: Option<PathBuf>,
    /// Write the run's system flags to this TOML file (for `--config`) and continue.
    #[arg(long)]
    write_config: Option<PathBuf>,
    /// Threads (default: all cores, or RAYON_NUM_THREADS).
    #[arg(long)]
    threads: Option<usize>,
    /// Verlet-list skin (tuning only; default: chosen from kT and dt).
    #[arg(long)]
    skin: Option<f64>,
    /// Shear the fluid at this rate (Lees-Edwards, flow along x, gradient along y), starting
    /// in the imposed flow; temperatures and the kinetic pressure are then those of the
    /// peculiar velocities. Default 0: the periodic box.
    #[arg(long, default_value_t = 0.0)]
    shear_rate: f64,
    /// Write the time-averaged radial distribution function here (CSV: a `#` line, then `q,g`).
    #[arg(long)]
    rdf_out: Option<PathBuf>,
    /// Write a checkpoint of the final state here (after --equil and --steps).
    #[arg(long)]
    save: Option<PathBuf>,
    /// Also write the --save checkpoint every K steps of the timed run (atomically: the file
    /// always holds a complete checkpoint).
    #[arg(long, requires = "save")]
    save_every: Option<u64>,
    /// Continue from this checkpoint instead of random positions, for --steps more steps (no
    /// --equil). The system flags must be those of the run that wrote it; a difference is an
    /// error. `--steps N --save F` then `--resume F --steps M` ends in the state of one run of
    /// `--steps N+M`.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Write an extended XYZ trajectory of the timed steps here.
    #[arg(long)]
    xyz_out: Option<PathBuf>,
    /// Write a LAMMPS text dump of the timed steps here.
    #[arg(long)]
    dump_out: Option<PathBuf>,
    /// Steps between trajectory frames.
    #[arg(long, default_value_t = 100)]
    every: u64,
    /// Write a CSV thermo log of the timed steps here (every 10 steps).
    #[arg(long)]
    thermo_out: Option<PathBuf>,
}

type Fluid<S> = SimulationBuilder<S, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>;

/// The builder the flags describe: from random positions, or from the checkpoint of
/// `--resume` after checking that it is of the same system; and the equilibration steps.
fn starting_point<S: Space>(args: &Args, a: f64) -> Result<(Fluid<S>, u64), String> {
    let text = |e: Error| e.to_string();
    let periodic_box = PeriodicBox::<S>::cubic(args.system.edge).map_err(text)?;
    let weight = PowerLaw::new(args.system.s).map_err(text)?;
    let force = SoftRepulsion::new(a, args.system.rc).map_err(text)?;
    let thermostat = DpdThermostat::from_sigma_and_temperature(
        args.system.sigma,
        args.system.kt,
        args.system.rc,
        weight,
    )
    .map_err(text)?;
    let integrator = VelocityVerlet::new();
    let Some(path) = &args.resume else {
        let particles = ParticleSet::random_fluid(
            &periodic_box,
            args.system.density,
            args.system.kt,
            args.system.seed,
        )
        .map_err(text)?;
        let builder = Simulation::builder(periodic_box)
            .particles(particles)
            .pair_force(force)
            .thermostat(thermostat)
            .integrator(integrator)
            .time_step(args.system.dt)
            .seed(args.system.seed);
        let builder = if args.shear_rate == 0.0 {
            builder
        } else {
            builder.shear_rate(args.shear_rate)
        };
        return Ok((builder, args.system.equil));
    };
    let checkpoint = Checkpoint::<S, _, _, _>::load(path).map_err(text)?;
    let count = (args.system.density * periodic_box.volume()).round() as usize;
    let differences = [
        (
            "box",
            checkpoint.periodic_box.edges() != periodic_box.edges(),
        ),
        (
            "shear rate",
            checkpoint.periodic_box.shear_rate() != args.shear_rate,
        ),
        ("particle count", checkpoint.particles.len() != count),
        ("force", checkpoint.force != force),
        ("thermostat", checkpoint.thermostat != thermostat),
        ("integrator", checkpoint.integrator != integrator),
        ("time step", checkpoint.time_step != args.system.dt),
        ("seed", checkpoint.seed != args.system.seed),
    ];
    same_system(path, &differences)?;
    eprintln!(
        "resuming from step {} of {}",
        checkpoint.step,
        path.display()
    );
    Ok((SimulationBuilder::from_checkpoint(checkpoint), 0))
}

/// The arguments with the system of `--config` in place of the flags', after writing
/// `--write-config`.
fn configured(mut args: Args) -> Result<Args, String> {
    if let Some(path) = &args.config {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        args.system = toml::from_str(&text).map_err(|e| {
            let line = e
                .span()
                .map_or(0, |span| text[..span.start].matches('\n').count() + 1);
            format!("{} line {line}: {}", path.display(), e.message())
        })?;
    }
    if let Some(path) = &args.write_config {
        let text = toml::to_string(&args.system).map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    Ok(args)
}

fn main() -> ExitCode {
    let result = configured(Args::parse()).and_then(|args| match args.system.dim {
        2 => run::<D2>(&args),
        3 => run::<D3>(&args),
        dim => Err(format!("dim must be 2 or 3, got {dim}")),
    });
    finish(result)
}

fn run<S: Space>(args: &Args) -> Result<String, String> {
    let text = |e: Error| e.to_string();
    let a = match args.system.a {
        Some(a) => a,
        None => params::repulsion_from_compressibility::<S>(
            args.system.density,
            args.system.rc,
            args.system.kt,
            params::WATER_COMPRESSIBILITY,
        )
        .map_err(text)?,
    };
    let (builder, equil) = starting_point::<S>(args, a)?;
    let builder = match args.threads {
        Some(threads) => builder.threads(threads),
        None => builder,
    };
    let builder = match args.skin {
        Some(skin) => builder.neighbor_skin(skin),
        None => builder,
    };
    #[cfg(feature = "mpi")]
    {
        let session = dpd::ensemble::MpiSession::start().map_err(text)?;
        if session.size() > 1 {
            return decomposed(args, builder, equil, a, &session);
        }
    }
    let mut sim = builder.build().map_err(text)?;
    let mut outputs = Outputs::open(args, &sim, a)?;
    let bar = progress_bar(equil + args.system.steps);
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
    let start = Instant::now();
    {
        let mut observers = (outputs.observers(&mut samples)?, progress());
        // Periodic checkpoints count in the throughput: the run pauses for them.
        match (args.save_every, &args.save) {
            (Some(interval), Some(path)) => {
                sim.run_checkpointed(args.system.steps, interval, path, &mut observers)
            }
            _ => sim.run_observed(args.system.steps, &mut observers),
        }
        .map_err(text)?;
    }
    // The throughput is that of the simulation alone.
    let seconds = (start.elapsed() - outputs.time_outside()).as_secs_f64();
    bar.finish_and_clear();
    eprintln!(
        "neighbor skin {:.3}, list builds {}",
        sim.neighbor_skin(),
        sim.neighbor_builds()
    );
    outputs.write_rdf()?;
    if let Some(path) = &args.save {
        sim.save_checkpoint(path).map_err(text)?;
        report_checkpoint(sim.current_step(), path);
    }
    let state = (sim.particles().len(), sim.state_hash());
    Ok(summary::<S>(
        state,
        args.system.steps,
        &samples,
        seconds,
        None,
    ))
}

/// The RDF that `--rdf-out` asks for, sampled every `SAMPLE_INTERVAL` steps and written at the
/// end, its file opened before the run so that a bad path fails at once (where `writes`; a
/// decomposed run's other ranks sample it without writing), and the time spent sampling it.
struct RdfOutput<'a, S: Space> {
    rdf: RadialDistribution<S>,
    file: Option<(BufWriter<std::fs::File>, &'a PathBuf)>,
    time: Duration,
}

impl<'a, S: Space> RdfOutput<'a, S> {
    fn open(
        args: &'a Args,
        periodic_box: &PeriodicBox<S>,
        writes: bool,
    ) -> Result<Option<Self>, String> {
        let Some(path) = &args.rdf_out else {
            return Ok(None);
        };
        let file = match writes {
            true => Some(
                std::fs::File::create(path)
                    .map(|file| (BufWriter::new(file), path))
                    .map_err(|e| format!("cannot create RDF file {}: {e}", path.display()))?,
            ),
            false => None,
        };
        let q_max = (3.0 * args.system.rc).min(0.5 * args.system.edge);
        let rdf = RadialDistribution::new(periodic_box, q_max, RDF_BIN_WIDTH)
            .map_err(|e| e.to_string())?;
        Ok(Some(Self {
            rdf,
            file,
            time: Duration::ZERO,
        }))
    }

    /// Adds one sample by `sample`, timed.
    fn sample(
        &mut self,
        sample: impl FnOnce(&mut RadialDistribution<S>) -> Result<(), Error>,
    ) -> Result<(), Error> {
        let start = Instant::now();
        let sampled = sample(&mut self.rdf);
        self.time += start.elapsed();
        sampled
    }

    /// Writes the RDF, where it writes.
    fn write(self) -> Result<(), String> {
        let Some((mut file, path)) = self.file else {
            return Ok(());
        };
        let rdf = &self.rdf;
        if rdf.samples() == 0 {
            return Err("no RDF samples: --rdf-out needs --steps of at least 10".to_string());
        }
        rdf.write_csv(&mut file)
            .map_err(|e| format!("cannot write RDF file {}: {e}", path.display()))?;
        eprintln!(
            "RDF: {} samples, {} bins of {RDF_BIN_WIDTH} up to q = {}, sampled in {:.3} s \
             (not in the throughput), written to {}",
            rdf.samples(),
            rdf.bin_count(),
            rdf.q_range(),
            self.time.as_secs_f64(),
            path.display()
        );
        Ok(())
    }
}

/// What the flags ask to write, opened before the run so that a bad path fails at once: the
/// RDF, the thermo log and the trajectories written as the run goes; and the time spent on
/// them, which the throughput leaves out.
struct Outputs<'a, S: Space> {
    rdf: Option<RdfOutput<'a, S>>,
    files: Timed<Files>,
}

type Files = (
    Option<Every<ThermoLog>>,
    Option<Every<XyzWriter>>,
    Option<Every<LammpsDumpWriter>>,
);

impl<'a, S: Space> Outputs<'a, S> {
    /// The outputs of `args` for the run of `sim` (with the repulsion `a`).
    fn open(args: &'a Args, sim: &dyn View<S>, a: f64) -> Result<Self, String> {
        let text = |e: Error| e.to_string();
        let rdf = RdfOutput::open(args, sim.periodic_box(), true)?;
        let note = format!(
            "a={a} rc={} sigma={} s={} density={}",
            args.system.rc, args.system.sigma, args.system.s, args.system.density
        );
        let thermo = args
            .thermo_out
            .as_ref()
            .map(|path| {
                ThermoLog::create(path, sim, &note).and_then(|log| every(SAMPLE_INTERVAL, log))
            })
            .transpose()
            .map_err(text)?;
        let xyz = args
            .xyz_out
            .as_ref()
            .map(|path| XyzWriter::create(path).and_then(|w| every(args.every, w)))
            .transpose()
            .map_err(text)?;
        let dump = args
            .dump_out
            .as_ref()
            .map(|path| LammpsDumpWriter::create(path).and_then(|w| every(args.every, w)))
            .transpose()
            .map_err(text)?;
        Ok(Self {
            rdf,
            files: Timed::new((thermo, xyz, dump)),
        })
    }

    /// The observers of the timed steps: `samples` and the RDF every `SAMPLE_INTERVAL`
    /// steps, and the files.
    fn observers<'b>(
        &'b mut self,
        samples: &'b mut Samples,
    ) -> Result<impl Observer<S> + 'b, String> {
        let rdf = &mut self.rdf;
        let sampler = observe_fn(move |sim, tensor: Option<&PressureTensor<S>>| {
            samples.add(sim, tensor)?;
            if let Some(rdf) = rdf {
                rdf.sample(|rdf| rdf.sample(sim))?;
            }
            Ok(())
        })
        .with_pressure();
        let sampler = every(SAMPLE_INTERVAL, sampler).map_err(|e| e.to_string())?;
        Ok((sampler, &mut self.files))
    }

    /// The time spent sampling the RDF and writing the files.
    fn time_outside(&self) -> Duration {
        self.rdf.as_ref().map_or(Duration::ZERO, |rdf| rdf.time) + self.files.elapsed
    }

    /// Writes the RDF, if asked for.
    fn write_rdf(self) -> Result<(), String> {
        self.rdf.map_or(Ok(()), RdfOutput::write)
    }
}

/// The sums of the kinetic temperature and the pressure, sampled every `SAMPLE_INTERVAL` steps.
#[derive(Default)]
struct Samples {
    temperature: f64,
    pressure: f64,
    count: u64,
}

impl Samples {
    fn add<S: Space>(
        &mut self,
        sim: &dyn View<S>,
        tensor: Option<&PressureTensor<S>>,
    ) -> Result<(), Error> {
        let tensor = tensor.ok_or(Error::Observable("the sampler needs the pressure"))?;
        self.add_measured(sim.kinetic_temperature(), tensor.pressure());
        Ok(())
    }

    fn add_measured(&mut self, temperature: f64, pressure: f64) {
        self.temperature += temperature;
        self.pressure += pressure;
        self.count += 1;
    }
}

/// The summary line of a run of `steps` timed steps that took `seconds` (on `ranks` ranks of
/// an MPI job, when shared).
fn summary<S: Space>(
    (n, state_hash): (usize, u64),
    steps: u64,
    samples: &Samples,
    seconds: f64,
    ranks: Option<usize>,
) -> String {
    let count = samples.count.max(1) as f64;
    let ranks = ranks.map(|r| format!(" ranks={r}")).unwrap_or_default();
    format!(
        "summary dim={} particles={n} steps={steps}{ranks} kT={:.4} pressure={:.4} \
         katom_steps_per_s={:.1} state_hash={:016x}",
        S::DIM,
        samples.temperature / count,
        samples.pressure / count,
        n as f64 * steps as f64 / seconds / 1e3,
        state_hash,
    )
}

/// The run shared by the ranks of an MPI job (feature `mpi`, under `mpirun` with more than
/// one rank): built decomposed (`SimulationBuilder::build_decomposed`, each rank keeping its
/// share), `--equil` and `--steps` run so, sampled by sums over the ranks
/// (`Decomposed::run_sampled`, the RDF by `Decomposed::sample_summed`) or, when files are
/// written as the run goes, sampled and written
/// as in one process by rank 0 on the state gathered to it (the throughput counts the gathers),
/// rank 0 writing every file (`--save-every` checkpoints too) and printing the summary with
/// `ranks=N`.
#[cfg(feature = "mpi")]
fn decomposed<S: Space>(
    args: &Args,
    builder: Fluid<S>,
    equil: u64,
    a: f64,
    session: &dpd::ensemble::MpiSession,
) -> Result<String, String> {
    let text = |e: Error| e.to_string();
    let mut run = builder
        .build_decomposed(dpd::simulation::MpiTransport::new(session).map_err(text)?)
        .map_err(text)?;
    // Without files to write as the run goes, the samples (the RDF's too) are summed over
    // the ranks and no rank gathers the state (the same choice on every rank: the command
    // line's).
    let writes_as_it_goes = args.xyz_out.is_some()
        || args.dump_out.is_some()
        || args.thermo_out.is_some()
        || args.save_every.is_some();
    // Otherwise rank 0 samples and writes, on the state gathered to it alone. It opens the
    // files before running, on the gathered state (the thermo log's header reads it), and a
    // failure there stops every rank.
    let mut outputs = None;
    let mut summed_rdf = None;
    if writes_as_it_goes {
        let opened = match run.snapshot(0).map_err(text)? {
            Some(whole) => Outputs::open(args, &whole, a)
                .map(Some)
                .map_err(Error::external),
            None => Ok(None),
        };
        outputs = run.agree_on(opened).map_err(text)?;
    } else {
        let opened = RdfOutput::open(args, run.periodic_box(), run.rank() == 0);
        summed_rdf = run
            .agree_on(opened.map_err(Error::external))
            .map_err(text)?;
    }
    run.run(equil).map_err(text)?;
    let halo_words = run.halo_words_per_step();
    let mut samples = Samples::default();
    let start = Instant::now();
    if !writes_as_it_goes {
        // In runs of steps up to each multiple of `SAMPLE_INTERVAL`, after which the RDF is
        // sampled, as the one-process run's observer is.
        let mut left = args.system.steps;
        while left > 0 {
            let steps = (SAMPLE_INTERVAL - run.current_step() % SAMPLE_INTERVAL).min(left);
            run.run_sampled(steps, SAMPLE_INTERVAL, |s| {
                samples.add_measured(s.kinetic_temperature, s.pressure.pressure());
                Ok(())
            })
            .map_err(text)?;
            left -= steps;
            if let Some(rdf) = summed_rdf
                .as_mut()
                .filter(|_| run.current_step() % SAMPLE_INTERVAL == 0)
            {
                rdf.sample(|rdf| run.sample_summed(rdf)).map_err(text)?;
            }
        }
    } else {
        // Made on rank 0 alone, they cannot fail (the interval is a constant): no rank may
        // stop here while the others go on.
        let mut observers = outputs.as_mut().map(|outputs| {
            outputs
                .observers(&mut samples)
                .expect("a positive interval")
        });
        match (args.save_every, &args.save) {
            (Some(interval), Some(path)) => {
                run.run_checkpointed(args.system.steps, interval, path, &mut observers)
            }
            _ => run.run_observed(args.system.steps, &mut observers),
        }
        .map_err(text)?;
    }
    let outside = outputs
        .as_ref()
        .map_or(Duration::ZERO, Outputs::time_outside)
        + summed_rdf.as_ref().map_or(Duration::ZERO, |rdf| rdf.time);
    let seconds = (start.elapsed() - outside).as_secs_f64();
    if let Some(path) = &args.save {
        run.save_checkpoint(path).map_err(text)?;
    }
    let (ranks, grid) = (run.ranks(), run.grid().to_vec());
    let state = (run.particle_count(), run.state_hash().map_err(text)?);
    if run.rank() != 0 {
        // The summary is rank 0's; the others end quietly.
        return Ok(String::new());
    }
    if let Some(outputs) = outputs {
        outputs.write_rdf()?;
    }
    summed_rdf.map_or(Ok(()), RdfOutput::write)?;
    eprintln!("grid {grid:?}; rank 0 sends {halo_words} words (f64) of halo per step");
    Ok(summary::<S>(
        state,
        args.system.steps,
        &samples,
        seconds,
        Some(ranks),
    ))
}
