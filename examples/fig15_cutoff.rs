//! Figure 15 of the paper: the relative viscosity of the 2D suspension at the coarse n = 3
//! with discs of 6 constituents (kT = 1, box 20 x 20) against the volume fraction, at rc = 1
//! (dt = 0.01) and rc = 2 (dt = 0.005), with Krieger-Dougherty at phi_m = 0.91 ([eta] = 2),
//! which the paper's rc = 2 follows. The solvent lines print the reference viscosities (the
//! paper's: 1.8935 at rc = 1, 25.2018 at rc = 2).
//!
//! ```text
//! cargo run --release --example fig15_cutoff -- [--full] [--seeds K] [--seed N] [--steps N]
//!     [--equil N] [--box L] [--threads T] [--results FILE] [--out DIR]
//! ```
//!
//! Default: phi = 0.1, 0.3, 0.5 and the solvent at each cutoff, 2 seeds each, all sheared at 0.1
//! (16 runs of 62 000 steps). Here it took 9.3 minutes on the two cores while other work shared
//! them (7.2 minutes of CPU: about 3.6 minutes on two free cores). `--full` (8 volume fractions
//! and two solvents per cutoff, 10 seeds of 320 000 steps: 200 runs) is about 7 core-hours: 3.5
//! hours on two cores, half an hour on 16; the time falls as 1 / cores up to a core per run.
//!
//! The options, statistics, files and summary lines are those of
//! `examples/figures/src/viscosity_figure.rs`.

use dpd_figures::viscosity;
use dpd_figures::viscosity_figure;

use std::process::ExitCode;
use viscosity::StatePoint;
use viscosity_figure::{Axis, Curve, Theory, ViscosityFigure, paper_point};

fn main() -> ExitCode {
    viscosity_figure::main(
        "Figure 15: relative viscosity at n = 3 with rc = 1 and rc = 2",
        |args| ViscosityFigure {
            stem: "fig15_cutoff",
            title: "Fig. 15: relative viscosity against the cutoff (n = 3, 6 constituents)"
                .to_string(),
            axis: Axis::VolumeFraction,
            theory: vec![Theory::KriegerDougherty(0.91)],
            fit: false,
            curves: [(1.0, 0.01), (2.0, 0.005)]
                .map(|(rc, dt)| Curve {
                    key: format!("rc={rc}"),
                    label: format!("rc = {rc} (dt = {dt})"),
                    points: args.phi_sweep(&StatePoint {
                        rc,
                        dt,
                        ..paper_point(3.0, 6)
                    }),
                })
                .into(),
        },
    )
}
