//! Figure 17 of the paper: the relative viscosity of the 2D suspension of 4-constituent discs
//! at n = 9 (rc = 1, box 20 x 20) against the volume fraction at kT = 1 (dt = 0.01) and
//! kT = 0.5 (dt = 0.005). At water's compressibility `a` scales with kT, and in the paper the
//! two curves agree.
//!
//! ```text
//! cargo run --release --example fig17_relative_viscosity_temperature -- [--full]
//!     [--seeds K] [--seed N] [--steps N] [--equil N] [--box L] [--threads T]
//!     [--results FILE] [--out DIR]
//! ```
//!
//! Default: phi = 0.1, 0.3, 0.5 and the solvent at each temperature, 2 seeds each, all sheared at
//! 0.1 (16 runs of 22 000 steps; kT = 0.5 thus covers half the time). Here it took 4.7 minutes
//! on the two cores while other work shared them (8.8 minutes of CPU: about 4.4 minutes on two
//! free cores). `--full` (8 volume fractions and two solvents per temperature, 10 seeds of
//! 320 000 steps: 200 runs) is about 28 core-hours: 14 hours on two cores, 1.7 on 16; the time
//! falls as 1 / cores up to a core per run.
//!
//! The options, statistics, files and summary lines are those of
//! `examples/figures/src/viscosity_figure.rs`.

use dpd_figures::viscosity;
use dpd_figures::viscosity_figure;

use std::process::ExitCode;
use viscosity::StatePoint;
use viscosity_figure::{Axis, Curve, ViscosityFigure, paper_point};

fn main() -> ExitCode {
    viscosity_figure::main(
        "Figure 17: relative viscosity at n = 9 with kT = 1 and kT = 0.5",
        |args| ViscosityFigure {
            stem: "fig17_relative_viscosity_temperature",
            title: "Fig. 17: relative viscosity against temperature (n = 9, 4 constituents)"
                .to_string(),
            axis: Axis::VolumeFraction,
            theory: Vec::new(),
            fit: false,
            curves: [(1.0, 0.01), (0.5, 0.005)]
                .map(|(kt, dt)| Curve {
                    key: format!("kT={kt}"),
                    label: format!("kT = {kt} (dt = {dt})"),
                    points: args.phi_sweep(&StatePoint {
                        kt,
                        dt,
                        ..paper_point(9.0, 4)
                    }),
                })
                .into(),
        },
    )
}
