//! The cost of rigid bodies: the step time of a 2D suspension of filled discs against that of
//! its solvent alone, at several fractions of the particles in bodies and thread counts
//! (docs/performance.md, "Suspensions").
//!
//! ```text
//! cargo run --release --example suspension_speed -- [--box L] [--radius R]
//!     [--fractions 0,0.02,0.2,0.3] [--threads-list 1,2] [--steps N] [--rounds K] [--equil N]
//! ```
//!
//! The solvent is the paper's (n = 9, rc = 1, kT = 1, sigma = 3, s = 1/2, a = 57.23/9,
//! dt = 0.01) in an L x L box (default 40: 14,400 particles alone); the discs have radius R
//! (default 3: `BodyShape::filled_disc`, 254 sites on a hexagonal lattice at the solvent's
//! density), are placed on a lattice, and hold no solvent. A fraction of 0 is the solvent alone. Every system is built and run for
//! `--equil` untimed steps (default 100), then all are timed in turn, `--steps` steps each
//! (default 200), for `--rounds` rounds (default 5), so that a slow spell of a shared machine
//! falls on all alike. One line per system:
//!
//! ```text
//! suspension_speed threads=1 phi=0.194 colloids=11 particles=14400 ms_per_step=6.81 best_ms_per_step=6.52 against_solvent=1.03 cpu_ms_per_step=6.60 cpu_against_solvent=1.02
//! ```
//!
//! with the median and the fastest round's time per step and the ratio of the medians to the
//! solvent's at the same thread count (when a fraction of 0 is among those measured). On one
//! thread, on Linux, the line ends with the median time the thread ran on a CPU per step and
//! its ratio to the solvent's (`cpu_ms_per_step`, `cpu_against_solvent`): the other tenants of
//! a shared machine stretch the wall-clock time, much less this one.

use dpd_figures::filled_discs;

use clap::Parser;
use dpd::simulation::View;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser, Debug)]
#[command(about = "Step time of a suspension of filled discs against its solvent")]
struct Args {
    /// Box edge L.
    #[arg(long = "box", default_value_t = 40.0)]
    edge: f64,
    /// Disc radius R.
    #[arg(long, default_value_t = 3.0)]
    radius: f64,
    /// Fractions of the particles in discs (eq 23; 0 for the solvent alone).
    #[arg(long, value_delimiter = ',', default_value = "0,0.02,0.2,0.3")]
    fractions: Vec<f64>,
    /// Thread counts.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads_list: Vec<usize>,
    /// Timed steps per system and round.
    #[arg(long, default_value_t = 200)]
    steps: u64,
    /// Rounds.
    #[arg(long, default_value_t = 5)]
    rounds: usize,
    /// Untimed steps before the first round.
    #[arg(long, default_value_t = 100)]
    equil: u64,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), dpd::Error> {
    let mut systems = Vec::new();
    for &threads in &args.threads_list {
        for &phi in &args.fractions {
            let mut sim = filled_discs::suspension(args.edge, args.radius, phi, threads)?;
            sim.run(args.equil)?;
            systems.push(System {
                threads,
                phi,
                sim,
                wall: Vec::with_capacity(args.rounds),
                cpu: Vec::with_capacity(args.rounds),
            });
        }
    }
    let steps = args.steps.max(1) as f64;
    for _ in 0..args.rounds {
        for system in &mut systems {
            let (start, cpu_start) = (Instant::now(), cpu_seconds());
            system.sim.run(args.steps)?;
            system.wall.push(start.elapsed().as_secs_f64() / steps);
            if let (Some(a), Some(b)) = (cpu_start, cpu_seconds()) {
                system.cpu.push((b - a) / steps);
            }
        }
    }
    let median = |seconds: &[f64]| {
        let mut sorted = seconds.to_vec();
        sorted.sort_by(f64::total_cmp);
        sorted[sorted.len() / 2]
    };
    for System {
        threads,
        sim,
        wall,
        cpu,
        ..
    } in &systems
    {
        let solvent = systems
            .iter()
            .find(|s| s.threads == *threads && s.phi == 0.0);
        let ms = 1e3 * median(wall);
        let best = 1e3 * wall.iter().copied().fold(f64::INFINITY, f64::min);
        let constituents = sim.bodies().constituent_count();
        print!(
            "suspension_speed threads={threads} phi={:.3} colloids={} particles={} \
             ms_per_step={ms:.3} best_ms_per_step={best:.3}",
            constituents as f64 / sim.particles().len() as f64,
            sim.bodies().len(),
            sim.particles().len(),
        );
        if let Some(s) = solvent {
            print!(" against_solvent={:.3}", 1e-3 * ms / median(&s.wall));
        }
        // The calling thread's own time is the step's only on one thread.
        if *threads == 1 && !cpu.is_empty() {
            print!(" cpu_ms_per_step={:.3}", 1e3 * median(cpu));
            if let Some(s) = solvent.filter(|s| !s.cpu.is_empty()) {
                print!(" cpu_against_solvent={:.3}", median(cpu) / median(&s.cpu));
            }
        }
        println!();
    }
    Ok(())
}

/// One system and its times per step, wall-clock and on the CPU, one per round.
struct System {
    threads: usize,
    phi: f64,
    sim: filled_discs::Suspended,
    wall: Vec<f64>,
    cpu: Vec<f64>,
}

/// The seconds the calling thread has run on a CPU (Linux: `/proc/thread-self/schedstat`),
/// which a shared machine's other tenants do not inflate as they do the wall-clock time.
fn cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let nanoseconds: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(1e-9 * nanoseconds)
}
