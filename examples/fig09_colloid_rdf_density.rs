//! Figure 9 of the paper: the radial distribution function of the solvent around the centre
//! of a 2D colloid of 4 constituents at number densities n = 3, 6, 9 (rc = 1, kT = 1, a from
//! water's compressibility, eq 30). The colloid's exclusion zone shrinks as n grows, but at
//! n = 9 it still shows a nearly-zero zone around the centre.
//!
//! ```text
//! cargo run --release --example fig09_colloid_rdf_density -- [--out DIR] [--full] [--seed N]
//!     [--threads N]
//! ```
//!
//! Writes `DIR/fig09_colloid_rdf_density.csv` (header `q,g_n3,g_n6,g_n9`), `..._summary.csv`
//! (one row per curve) and `.png`; default `DIR` is `target/figures`. The suspension is the
//! paper's 20 x 20 box at phi = 0.05 (eq 23): 15, 30, 45 discs. The default run takes about a
//! minute and a half on two cores (`dt = 0.01`, `dq = 0.02`); `--full` is the paper's
//! `dt = dq = 0.001`. The physics and the schedule are those of `examples/figures/src/colloid_rdf.rs`.

use dpd_figures::colloid_rdf;
use dpd_figures::rdf_sweep;

use colloid_rdf::ColloidPoint;
use rdf_sweep::Sweep;
use std::process::ExitCode;

fn main() -> ExitCode {
    rdf_sweep::main(
        "Figure 9: RDF of the solvent around a 2D colloid against the number density",
        &Sweep {
            file: "fig09_colloid_rdf_density",
            title: "Fig. 9: RDF around a 4-constituent colloid against density (rc = 1, kT = 1)",
            points: [3.0, 6.0, 9.0]
                .map(|n| ColloidPoint::new(n, 1.0, 4))
                .to_vec(),
            name: |p| {
                (
                    format!("n{}", p.solvent.density),
                    format!("n = {}", p.solvent.density),
                )
            },
            q_max: 3.0,
            dq: (0.02, 0.001),
            full_dt: 0.001,
        },
    )
}
