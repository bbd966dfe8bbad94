//! The shear viscosity of one state point: the DPD solvent (`--phi 0`) or a suspension of
//! colloids, in simple shear flow under Lees-Edwards boundary conditions (section 5 of the
//! paper).
//!
//! ```text
//! cargo run --release --example viscosity -- [--dim 2|3] [--density N] [--box L] [--rc RC]
//!     [--kt KT] [--sigma S] [--s S] [--dt DT] [--shear-rate G] [--phi PHI]
//!     [--constituents P] [--colloid paper|filled|shell] [--radius R] [--steps N] [--equil N]
//!     [--seeds K] [--seed N] [--threads T] [--results FILE]
//! ```
//!
//! Defaults are the paper's 2D suspension: n = 9, box 20 x 20, rc = 1, kT = 1, sigma = 3,
//! s = 1/2, dt = 0.01, `a` from water's compressibility (eq 30), discs of 4 constituents at
//! phi = 0.1, sheared at gamma_dot = 0.1 (the paper's rate for its "zero-shear" viscosity at
//! phi <= 0.1). `--colloid filled` (or `resolved`) takes resolved colloids instead, discs (3D:
//! spheres) of radius `--radius` (default 3) filled with sites at the solvent's density, and
//! `--colloid shell` rings (spherical shells) of that radius with sites `d_bar / 2` apart; the
//! solvent is kept out of them, and `--phi` is still eq 23's number fraction, for a filled
//! colloid about the share of the volume. Each of the `--seeds` runs (seeds `--seed`, `--seed` + 1, ...) starts in the
//! imposed flow, equilibrates for `--equil` steps and samples `P_xy` every 5 steps over
//! `--steps` steps; `eta = -<P_xy> / gamma_dot` with its block-averaged error (with
//! `--shear-rate 0`, the zero-shear viscosity at equilibrium by Green-Kubo instead), the seeds
//! combined by their inverse-variance weighted mean (the error scaled up when they disagree
//! beyond it). Several seeds run side by side on the `--threads` cores (default: all), one
//! thread each; a lone seed gets them all. `--results FILE` writes each finished run to FILE
//! (JSON lines), and a rerun with the same FILE resumes, redoing only unfinished runs.
//!
//! The last line on stdout is
//!
//! ```text
//! summary dim=2 phi=0.100 shear_rate=0.1 viscosity=1.2345 stderr=0.0123 kT=1.0003
//! ```
//!
//! with `phi` the volume fraction reached (whole colloids) and `kT` the mean temperature of
//! the peculiar velocities (the imposed flow subtracted). Errors are one `error: ...` line on
//! stderr and exit code 1.

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;
use viscosity::{ColloidArgs, Ensemble, StatePoint};

use dpd_figures::viscosity;

#[derive(Parser, Debug)]
#[command(
    about = "Shear viscosity of a DPD solvent or suspension under Lees-Edwards shear",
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
    /// Time step.
    #[arg(long, default_value_t = 0.01)]
    dt: f64,
    /// Shear rate gamma_dot (flow along x, gradient along y); 0: Green-Kubo at equilibrium.
    #[arg(long, default_value_t = 0.1)]
    shear_rate: f64,
    /// Volume fraction of colloids (eq 23); 0 for the pure solvent.
    #[arg(long, default_value_t = 0.1)]
    phi: f64,
    /// Constituents per colloid of the paper's (2D discs; 3D colloids are octahedra of 6).
    #[arg(long, default_value_t = 4)]
    constituents: usize,
    #[command(flatten)]
    colloid: ColloidArgs,
    /// The colloid's site radius in mean spacings d_bar (the paper's alpha).
    #[arg(long, default_value_t = dpd::body::PAPER_SITE_RADIUS_RATIO)]
    site_radius_ratio: f64,
    /// Sampled steps per seed.
    #[arg(long, default_value_t = 20_000)]
    steps: u64,
    /// Equilibration steps per seed.
    #[arg(long, default_value_t = 2_000)]
    equil: u64,
    /// Independent runs.
    #[arg(long, default_value_t = 1)]
    seeds: u64,
    /// The first seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Cores (default: all).
    #[arg(long)]
    threads: Option<usize>,
    /// Results file (JSON lines): written as runs finish, resumed from on a rerun.
    #[arg(long)]
    results: Option<PathBuf>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let constituents = if args.dim == 3 { 6 } else { args.constituents };
    let point = StatePoint {
        dim: args.dim,
        density: args.density,
        edge: args.edge,
        rc: args.rc,
        kt: args.kt,
        sigma: args.sigma,
        s: args.s,
        dt: args.dt,
        shear_rate: args.shear_rate,
        phi: args.phi,
        constituents,
        colloid: args.colloid.colloid(),
        site_radius_ratio: args.site_radius_ratio,
        equil: args.equil,
        steps: args.steps,
    };
    let ensemble = Ensemble {
        first_seed: args.seed,
        seeds: args.seeds,
        workers: args.threads.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
        }),
        results_file: args.results.clone(),
    };
    let result = viscosity::measure(std::slice::from_ref(&point), &ensemble).map(|results| {
        let r = &results[0];
        format!(
            "summary dim={} phi={:.3} shear_rate={} viscosity={:.4} stderr={:.4} kT={:.4}",
            args.dim, r.phi, args.shear_rate, r.viscosity.value, r.viscosity.standard_error, r.kt
        )
    });
    match result {
        Ok(summary) => {
            println!("{summary}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
