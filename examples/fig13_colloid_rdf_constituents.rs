//! Figure 13 of the paper: the radial distribution function of the solvent around the centre
//! of a 2D colloid of 4, 5 and 6 constituents (n = 9, rc = 1, kT = 1, a from water's
//! compressibility, eq 30). The exclusion zone grows with the number of constituents.
//!
//! ```text
//! cargo run --release --example fig13_colloid_rdf_constituents -- [--out DIR] [--full]
//!     [--seed N] [--threads N]
//! ```
//!
//! Writes `DIR/fig13_colloid_rdf_constituents.csv` (header `q,g_p4,g_p5,g_p6`),
//! `..._summary.csv` (one row per curve) and `.png`; default `DIR` is `target/figures`. The
//! suspension is the paper's 20 x 20 box at phi = 0.05 (eq 23): 45, 36, 30 discs. The default
//! run takes about a minute and a half on two cores (`dt = dq = 0.01`, the paper's); `--full`
//! has the paper's statistics. The physics and the schedule are those of
//! `examples/figures/src/colloid_rdf.rs`.

use dpd_figures::colloid_rdf;
use dpd_figures::rdf_sweep;

use colloid_rdf::ColloidPoint;
use rdf_sweep::Sweep;
use std::process::ExitCode;

fn main() -> ExitCode {
    rdf_sweep::main(
        "Figure 13: RDF of the solvent around a 2D colloid against its constituents",
        &Sweep {
            file: "fig13_colloid_rdf_constituents",
            title: "Fig. 13: RDF around a colloid of 4, 5, 6 constituents (n = 9, rc = 1, kT = 1)",
            points: [4, 5, 6].map(|c| ColloidPoint::new(9.0, 1.0, c)).to_vec(),
            name: |p| {
                (
                    format!("p{}", p.constituents),
                    format!("{} constituents", p.constituents),
                )
            },
            q_max: 3.0,
            dq: (0.01, 0.01),
            full_dt: 0.01,
        },
    )
}
