//! Figure 16 of the paper: the radial distribution function of the solvent around the centre
//! of a 2D colloid of 4 constituents at temperatures kT = 1 and 0.5 (n = 9, rc = 1, a from
//! water's compressibility, eq 30, at each kT: `a = 57.22 kT / 9`). Lowering kT does not
//! change the colloid's RDF.
//!
//! ```text
//! cargo run --release --example fig16_colloid_rdf_temperature -- [--out DIR] [--full]
//!     [--seed N] [--threads N]
//! ```
//!
//! Writes `DIR/fig16_colloid_rdf_temperature.csv` (header `q,g_kT1,g_kT0.5`),
//! `..._summary.csv` (one row per curve) and `.png`; default `DIR` is `target/figures`. The
//! suspension is the paper's 20 x 20 box at phi = 0.05 (eq 23): 45 discs. The default run
//! takes about a minute on two cores (`dq = 0.02`; `dt = 0.01` at kT = 1 and 0.005 at
//! kT = 0.5, where the friction is stronger); `--full` is the paper's `dt = dq = 0.001`. The
//! physics and the schedule are those of `examples/figures/src/colloid_rdf.rs`.

use dpd_figures::colloid_rdf;
use dpd_figures::rdf_sweep;

use colloid_rdf::ColloidPoint;
use rdf_sweep::Sweep;
use std::process::ExitCode;

fn main() -> ExitCode {
    rdf_sweep::main(
        "Figure 16: RDF of the solvent around a 2D colloid against the temperature",
        &Sweep {
            file: "fig16_colloid_rdf_temperature",
            title: "Fig. 16: RDF around a 4-constituent colloid against temperature (n = 9, rc = 1)",
            points: [1.0, 0.5].map(|kt| ColloidPoint::new(9.0, kt, 4)).to_vec(),
            name: |p| {
                (
                    format!("kT{}", p.solvent.kt),
                    format!("kT = {}", p.solvent.kt),
                )
            },
            q_max: 3.0,
            dq: (0.02, 0.001),
            full_dt: 0.001,
        },
    )
}
