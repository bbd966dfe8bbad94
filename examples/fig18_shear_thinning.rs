//! Figure 18 of the paper: the relative viscosity of the 2D suspension of 4-constituent discs
//! at n = 9 (rc = 1, box 20 x 20) against the shear rate, at kT = 1 (dt = 0.01) and kT = 0.5
//! (dt = 0.005): shear thinning, to the same degree at both temperatures in the paper. The
//! volume fraction is 0.3, a concentrated one (the caption does not say which the paper used).
//! Each shear rate has its own solvent reference.
//!
//! ```text
//! cargo run --release --example fig18_shear_thinning -- [--full] [--seeds K] [--seed N]
//!     [--steps N] [--equil N] [--box L] [--threads T] [--results FILE] [--out DIR]
//! ```
//!
//! Default: the shear rates 0.1, 0.2, 0.5, 1 with the solvent at each, 2 seeds each (32 runs;
//! 22 000, 12 000, 6000, 4000 steps: the error of the viscosity falls as 1 / shear rate): 8.2
//! minutes of CPU, about 4 minutes on two free cores. `--full` (the shear rates 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1,
//! 10 seeds of 320 000 steps: 280 runs) is about 39 core-hours: 19 hours on two cores, 2.4 on
//! 16; the time falls as 1 / cores up to a core per run.
//!
//! The options, statistics, files and summary lines are those of
//! `examples/figures/src/viscosity_figure.rs`.

use dpd_figures::viscosity;
use dpd_figures::viscosity_figure;

use std::process::ExitCode;
use viscosity::StatePoint;
use viscosity_figure::{Axis, Curve, ViscosityFigure, paper_point};

/// The volume fraction of the figure.
const PHI: f64 = 0.3;

fn main() -> ExitCode {
    viscosity_figure::main(
        "Figure 18: relative viscosity against the shear rate at n = 9, phi = 0.3",
        |args| ViscosityFigure {
            stem: "fig18_shear_thinning",
            title: format!("Fig. 18: shear thinning (n = 9, 4 constituents, phi = {PHI})"),
            axis: Axis::ShearRate,
            theory: Vec::new(),
            fit: false,
            curves: [(1.0, 0.01), (0.5, 0.005)]
                .map(|(kt, dt)| Curve {
                    key: format!("kT={kt}"),
                    label: format!("kT = {kt} (dt = {dt})"),
                    points: args.rate_sweep(&StatePoint {
                        kt,
                        dt,
                        phi: PHI,
                        ..paper_point(9.0, 4)
                    }),
                })
                .into(),
        },
    )
}
