//! Figure 6 of the paper: the radial distribution function of the 2D solvent at cutoff radii
//! rc = 1, 1.5, 2, 3, 4 (n = 3, kT = 1, a from water's compressibility, eq 30, so
//! `a = 57.22 / (3 rc^3)`). The exclusion zone shrinks as rc grows.
//!
//! ```text
//! cargo run --release --example fig06_rdf_cutoff -- [--out DIR] [--full] [--seed N]
//!     [--threads N]
//! ```
//!
//! Writes `DIR/fig06_rdf_cutoff.csv` (header `q,g_rc1,g_rc1.5,...,g_rc4`), `..._summary.csv`
//! (one row per curve) and `.png`; default `DIR` is `target/figures`. The default run takes
//! about a minute on two cores (`dq = 0.02`, a smaller `dt` at large rc, where the friction is
//! stronger); `--full` is the paper's `dt = 0.001`, `dq = 0.01`. The physics and the schedule
//! are those of `examples/figures/src/rdf_sweep.rs`.

use dpd_figures::rdf_sweep;

use rdf_sweep::{StatePoint, Sweep};
use std::process::ExitCode;

fn main() -> ExitCode {
    rdf_sweep::main(
        "Figure 6: RDF of the 2D solvent against the cutoff radius",
        &Sweep {
            file: "fig06_rdf_cutoff",
            title: "Fig. 6: RDF of the 2D solvent against cutoff (n = 3, kT = 1)",
            points: [1.0, 1.5, 2.0, 3.0, 4.0]
                .into_iter()
                .map(|rc| StatePoint {
                    density: 3.0,
                    rc,
                    kt: 1.0,
                })
                .collect(),
            name: |p| (format!("rc{}", p.rc), format!("rc = {}", p.rc)),
            q_max: 4.0,
            dq: (0.02, 0.01),
            full_dt: 0.001,
        },
    )
}
