//! Figure 11 of the paper: the relative viscosity of the 2D suspension of 4-constituent discs
//! against the volume fraction at n = 9 and n = 3 (rc = 1, kT = 1, box 20 x 20), against
//! Krieger-Dougherty (eq 40, [eta] = 2) with phi_m = 0.91 (hexagonal packing; the paper's
//! n = 9 follows it) and 0.76 (its n = 3 follows that up to the semidilute regime). Prints
//! phi_m fitted to each curve, at [eta] = 2 and with both free.
//!
//! ```text
//! cargo run --release --example fig11_krieger_dougherty -- [--full] [--seeds K] [--seed N]
//!     [--steps N] [--equil N] [--box L] [--threads T] [--results FILE] [--out DIR]
//! ```
//!
//! Default: phi = 0.1, 0.3, 0.5 and the solvent at each density, 2 seeds each, all sheared at
//! 0.1 (16 runs, 22 000 steps at n = 9, 62 000 at n = 3). Here it took 4 minutes 10 s on the
//! two cores while other work shared them (6.1 minutes of CPU: about 3 minutes on two free
//! cores). `--full` (8 volume fractions and two solvents per density, 10 seeds of 320 000
//! steps: 200 runs) is about 16 core-hours: 8 hours on two cores, 1 on 16; the time falls as
//! 1 / cores up to a core per run.
//!
//! The options, statistics, files and summary lines are those of
//! `examples/figures/src/viscosity_figure.rs`.

use dpd_figures::viscosity_figure;

use std::process::ExitCode;
use viscosity_figure::{Axis, Curve, Theory, ViscosityFigure, paper_point};

fn main() -> ExitCode {
    viscosity_figure::main(
        "Figure 11: relative viscosity at n = 3 and 9 against Krieger-Dougherty",
        |args| ViscosityFigure {
            stem: "fig11_krieger_dougherty",
            title: "Fig. 11: relative viscosity against Krieger-Dougherty (4 constituents)"
                .to_string(),
            axis: Axis::VolumeFraction,
            theory: vec![
                Theory::KriegerDougherty(0.91),
                Theory::KriegerDougherty(0.76),
            ],
            fit: true,
            curves: [9.0, 3.0]
                .map(|n| Curve {
                    key: format!("n={n}"),
                    label: format!("n = {n}"),
                    points: args.phi_sweep(&paper_point(n, 4)),
                })
                .into(),
        },
    )
}
