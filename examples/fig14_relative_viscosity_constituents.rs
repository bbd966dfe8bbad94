//! Figure 14 of the paper: the relative viscosity of the 2D suspension at n = 9 (rc = 1,
//! kT = 1, dt = 0.01, box 20 x 20) against the volume fraction, for discs of 4, 5 and 6
//! constituents (larger colloids, figure 13). In the paper the three curves agree in every
//! regime.
//!
//! ```text
//! cargo run --release --example fig14_relative_viscosity_constituents -- [--full]
//!     [--seeds K] [--seed N] [--steps N] [--equil N] [--box L] [--threads T]
//!     [--results FILE] [--out DIR]
//! ```
//!
//! Default: phi = 0.1, 0.3, 0.5 for each colloid and their one solvent, 2 seeds each, all
//! sheared at 0.1 (20 runs of 22 000 steps): 11.6 minutes of CPU, about 6 minutes on two free
//! cores. `--full`
//! (8 volume fractions per colloid and two solvents, 10 seeds of 320 000 steps: 260 runs) is
//! about 36 core-hours: 18 hours on two cores, 2.2 on 16; the time falls as 1 / cores up to a
//! core per run.
//!
//! The options, statistics, files and summary lines are those of
//! `examples/figures/src/viscosity_figure.rs`.

use dpd_figures::viscosity_figure;

use std::process::ExitCode;
use viscosity_figure::{Axis, Curve, ViscosityFigure, paper_point};

fn main() -> ExitCode {
    viscosity_figure::main(
        "Figure 14: relative viscosity at n = 9 for discs of 4, 5, 6 constituents",
        |args| ViscosityFigure {
            stem: "fig14_relative_viscosity_constituents",
            title: "Fig. 14: relative viscosity against constituents (n = 9, rc = 1, kT = 1)"
                .to_string(),
            axis: Axis::VolumeFraction,
            theory: Vec::new(),
            fit: false,
            curves: [4, 5, 6]
                .map(|p| Curve {
                    key: format!("p={p}"),
                    label: format!("{p} constituents"),
                    points: args.phi_sweep(&paper_point(9.0, p)),
                })
                .into(),
        },
    )
}
