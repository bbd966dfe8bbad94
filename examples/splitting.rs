//! The temperature against the time step for velocity Verlet and Shardlow's splitting.
//!
//! ```text
//! cargo run --release --example splitting -- [--dim 2|3] [--dts 0.01,0.02,0.04,0.06]
//!     [--box L] [--steps N] [--equil N] [--seed N] [--threads N] [--lambda L]
//! ```
//!
//! The systems are the crate's two reference fluids: in 2D the paper's solvent (n = 9, rc = 1,
//! kT = 1, sigma = 3, s = 1/2, a = 57.23/9 from eq 30; velocity Verlet with lambda = 1/2) and in
//! 3D Groot and Warren's (rho = 3, a = 25, gamma = 4.5, w_D = (1 - r)^2; lambda = 0.65, theirs);
//! `--lambda` sets velocity Verlet's lambda instead.
//! For each time step and integrator it runs `--equil` steps, then `--steps` more with the
//! kinetic temperature sampled every 5 steps, and prints one line
//!
//! `kt dim=2 integrator=shardlow dt=0.04 kt=1.0004 stderr=0.0008 katom_steps_per_s=674`
//!
//! (velocity Verlet's rows name its lambda: `integrator=verlet lambda=0.5`)
//!
//! with the block-averaged standard error of the mean (NaN for a temperature that drifts) and the throughput of the timed steps
//! (sampling left out), or `kt=unstable` with the error where a run blew up. Velocity Verlet's temperature rises with `gamma dt`; the splitting's stays
//! at kT up to the conservative force's own integration error.

use clap::Parser;
use dpd::prelude::*;
use std::process::ExitCode;
use std::time::{Duration, Instant};

#[derive(Parser, Debug)]
struct Args {
    /// The dimension: 2 (the paper's solvent) or 3 (Groot and Warren's fluid).
    #[arg(long, default_value_t = 2)]
    dim: usize,
    /// The time steps, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "0.01,0.02,0.04,0.06")]
    dts: Vec<f64>,
    /// The box edge (DPD length units).
    #[arg(long = "box", default_value_t = 20.0)]
    edge: f64,
    /// Timed steps per run.
    #[arg(long, default_value_t = 2000)]
    steps: u64,
    /// Untimed steps before them.
    #[arg(long, default_value_t = 500)]
    equil: u64,
    /// The seed of the positions and the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Threads (rayon's default when absent).
    #[arg(long)]
    threads: Option<usize>,
    /// Velocity Verlet's Groot-Warren lambda (the system's default when absent).
    #[arg(long)]
    lambda: Option<f64>,
}

/// One fluid's parameters.
struct Fluid {
    density: f64,
    a: f64,
    gamma: f64,
    exponent: f64,
    lambda: f64,
}

/// The mean kinetic temperature, its standard error and the throughput (katom-step/s).
fn measure<S: Space, I: Integrator>(
    args: &Args,
    fluid: &Fluid,
    integrator: I,
    dt: f64,
) -> Result<(f64, f64, f64), Error> {
    let b = PeriodicBox::<S>::cubic(args.edge)?;
    let thermostat = DpdThermostat::from_gamma_and_temperature(
        fluid.gamma,
        1.0,
        1.0,
        PowerLaw::new(fluid.exponent)?,
    )?;
    let builder = Simulation::builder(b)
        .particles(ParticleSet::random_fluid(
            &b,
            fluid.density,
            1.0,
            args.seed,
        )?)
        .pair_force(SoftRepulsion::new(fluid.a, 1.0)?)
        .thermostat(thermostat)
        .integrator(integrator)
        .time_step(dt)
        .seed(args.seed);
    let mut sim = match args.threads {
        Some(n) => builder.threads(n),
        None => builder,
    }
    .build()?;
    sim.run(args.equil)?;
    let mut kt = TimeSeries::new();
    let mut busy = Duration::ZERO;
    for _ in 0..args.steps / 5 {
        let start = Instant::now();
        sim.run(5)?;
        busy += start.elapsed();
        kt.push(sim.kinetic_temperature());
    }
    // A temperature that drifts has no uncorrelated block size: its error is then NaN.
    let stderr = kt.block_average().map_or(f64::NAN, |b| b.standard_error);
    let rate = (sim.particles().len() as u64 * args.steps) as f64 / busy.as_secs_f64() / 1e3;
    Ok((kt.mean()?, stderr, rate))
}

fn run<S: Space>(args: &Args, fluid: &Fluid) -> Result<(), Error> {
    for &dt in &args.dts {
        let verlet = VelocityVerlet::groot_warren(args.lambda.unwrap_or(fluid.lambda))?;
        let results = [
            (
                format!("verlet lambda={}", verlet.lambda()),
                measure::<S, _>(args, fluid, verlet, dt),
            ),
            (
                "shardlow".into(),
                measure::<S, _>(args, fluid, Shardlow, dt),
            ),
        ];
        for (name, result) in results {
            let dim = S::DIM;
            match result {
                Ok((kt, stderr, rate)) => println!(
                    "kt dim={dim} integrator={name} dt={dt} kt={kt:.4} stderr={stderr:.4} katom_steps_per_s={rate:.0}"
                ),
                Err(e @ Error::Unstable { .. }) => {
                    println!("kt dim={dim} integrator={name} dt={dt} kt=unstable ({e})")
                }
                Err(e) => return Err(e),
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    let result = match args.dim {
        2 => run::<D2>(
            &args,
            &Fluid {
                density: 9.0,
                a: 57.23 / 9.0,
                gamma: 4.5,
                exponent: 0.5,
                lambda: 0.5,
            },
        ),
        3 => run::<D3>(
            &args,
            &Fluid {
                density: 3.0,
                a: 25.0,
                gamma: 4.5,
                exponent: 2.0,
                lambda: 0.65,
            },
        ),
        d => {
            eprintln!("--dim must be 2 or 3, not {d}");
            return ExitCode::FAILURE;
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
