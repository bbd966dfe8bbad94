//! Figure 10 of the paper: the relative viscosity of the 2D suspension of 4-constituent discs
//! against the volume fraction at solvent densities n = 3, 6, 9 (rc = 1, kT = 1, box 20 x 20),
//! with the dilute limit 1 + 2 phi of discs (Brady 1984). In the paper the curves collapse for
//! n >= 6.
//!
//! ```text
//! cargo run --release --example fig10_relative_viscosity_density -- [--full] [--seeds K]
//!     [--seed N] [--steps N] [--equil N] [--box L] [--threads T] [--results FILE] [--out DIR]
//! ```
//!
//! Default: phi = 0.1, 0.3, 0.5 and the solvent at each density, 2 seeds each, all sheared at
//! 0.1 (24 runs, 22 000 steps at n = 9, 32 000 at n = 6, 62 000 at n = 3). Here it took 12.5
//! minutes on the two cores while other work shared them (10.3 minutes of CPU: about 5 minutes
//! on two free cores). `--full` (8 volume fractions and two solvents per density, 10 seeds of
//! 320 000 steps: 300 runs) is about 22 core-hours: 11 hours on two cores, 1.4 on 16; the time
//! falls as 1 / cores up to a core per run.
//!
//! The options, statistics, files and summary lines are those of
//! `examples/figures/src/viscosity_figure.rs`.

use dpd_figures::viscosity_figure;

use std::process::ExitCode;
use viscosity_figure::{Axis, Curve, Theory, ViscosityFigure, paper_point};

fn main() -> ExitCode {
    viscosity_figure::main(
        "Figure 10: relative viscosity against the volume fraction at n = 3, 6, 9",
        |args| ViscosityFigure {
            stem: "fig10_relative_viscosity_density",
            title: "Fig. 10: relative viscosity against density (4 constituents, rc = 1, kT = 1)"
                .to_string(),
            axis: Axis::VolumeFraction,
            theory: vec![Theory::Dilute],
            fit: false,
            curves: [3.0, 6.0, 9.0]
                .map(|n| Curve {
                    key: format!("n={n}"),
                    label: format!("n = {n}"),
                    points: args.phi_sweep(&paper_point(n, 4)),
                })
                .into(),
        },
    )
}
