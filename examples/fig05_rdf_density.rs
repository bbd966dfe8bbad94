//! Figure 5 of the paper: the radial distribution function of the 2D solvent at number
//! densities n = 3, 4, ..., 9 (rc = 1, kT = 1, a from water's compressibility, eq 30). The
//! exclusion zone around a solvent particle shrinks as n grows.
//!
//! ```text
//! cargo run --release --example fig05_rdf_density -- [--out DIR] [--full] [--seed N]
//!     [--threads N]
//! ```
//!
//! Writes `DIR/fig05_rdf_density.csv` (header `q,g_n3,...,g_n9`), `..._summary.csv` (one row
//! per curve) and `.png`; default `DIR` is `target/figures`. The default run takes about a
//! minute on two cores (`dq = 0.02`); `--full` is the paper's `dt = dq = 0.001`. The physics
//! and the schedule are those of `examples/figures/src/rdf_sweep.rs`.

use dpd_figures::rdf_sweep;

use rdf_sweep::{StatePoint, Sweep};
use std::process::ExitCode;

fn main() -> ExitCode {
    rdf_sweep::main(
        "Figure 5: RDF of the 2D solvent against the number density",
        &Sweep {
            file: "fig05_rdf_density",
            title: "Fig. 5: RDF of the 2D solvent against density (rc = 1, kT = 1)",
            points: (3..=9)
                .map(|n| StatePoint {
                    density: f64::from(n),
                    rc: 1.0,
                    kt: 1.0,
                })
                .collect(),
            name: |p| (format!("n{}", p.density), format!("n = {}", p.density)),
            q_max: 3.0,
            dq: (0.02, 0.001),
            full_dt: 0.001,
        },
    )
}
