//! Figure 7 of the paper: the radial distribution function of the 2D solvent at temperatures
//! kT = 1, 0.75, 0.5, 0.25 (n = 9, rc = 1, a from water's compressibility, eq 30, so
//! `a = 57.22 kT / 9`, and `gamma = sigma^2 / (2 kT)` with sigma = 3). Lowering kT changes the
//! RDF little.
//!
//! ```text
//! cargo run --release --example fig07_rdf_temperature -- [--out DIR] [--full] [--seed N]
//!     [--threads N]
//! ```
//!
//! Writes `DIR/fig07_rdf_temperature.csv` (header `q,g_kT1,g_kT0.75,g_kT0.5,g_kT0.25`),
//! `..._summary.csv` (one row per curve) and `.png`; default `DIR` is `target/figures`. The
//! default run takes about a minute on two cores (`dq = 0.02`, a smaller `dt` at low kT, where
//! the friction is stronger); `--full` is the paper's `dt = dq = 0.001`. The physics and the
//! schedule are those of `examples/figures/src/rdf_sweep.rs`.

use dpd_figures::rdf_sweep;

use rdf_sweep::{StatePoint, Sweep};
use std::process::ExitCode;

fn main() -> ExitCode {
    rdf_sweep::main(
        "Figure 7: RDF of the 2D solvent against the temperature",
        &Sweep {
            file: "fig07_rdf_temperature",
            title: "Fig. 7: RDF of the 2D solvent against temperature (n = 9, rc = 1)",
            points: [1.0, 0.75, 0.5, 0.25]
                .into_iter()
                .map(|kt| StatePoint {
                    density: 9.0,
                    rc: 1.0,
                    kt,
                })
                .collect(),
            name: |p| (format!("kT{}", p.kt), format!("kT = {}", p.kt)),
            q_max: 3.0,
            dq: (0.02, 0.001),
            full_dt: 0.001,
        },
    )
}
