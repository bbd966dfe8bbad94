//! Figures 2-4 of the paper: the solvent particle size from the dissipative and random forces
//! (`a_eff`, eq 38) and the repulsion that gives the fluid water's compressibility (`a_ij`,
//! eq 30, 2D), against the number density, the cutoff and the temperature.
//!
//! ```text
//! cargo run --release --example fig02_04_particle_size -- [--out DIR]
//! ```
//!
//! All three use `m = 1`, `sigma = 3` and `s = 1/2` (the paper's solvent):
//!
//! - figure 2: `n` from 1 to 10 at `kT = 1`, `rc = 1`;
//! - figure 3: `rc` from 1 to 4 at `n = 4`, `kT = 1`;
//! - figure 4: `kT` from 0.25 to 2 at `n = 4`, `rc = 1`.
//!
//! Each writes `DIR/figNN_*.csv` (header `n,a_eff,a_ij`, `rc,a_eff,a_ij` or `kT,a_eff,a_ij`,
//! 181 rows) and `DIR/figNN_*.png`: two panels, `a_eff` (dashed, as in the paper) and `a_ij`
//! (solid), because one is a length and the other a force. Default `DIR`: `target/figures`.

use dpd_figures as common;

use clap::Parser;
use common::OutputArgs;
use common::plot::{Figure, Panel, Series};
use dpd::params;
use dpd::space::D2;
use plotters::prelude::SeriesLabelPosition;
use std::process::ExitCode;

/// The paper's solvent: noise amplitude, dissipative weight exponent and particle mass.
const SIGMA: f64 = 3.0;
const S: f64 = 0.5;
const MASS: f64 = 1.0;
/// Points per curve.
const POINTS: usize = 181;

#[derive(Parser, Debug)]
#[command(about = "Figures 2-4: solvent particle size (eq 38) and repulsion (eq 30)")]
struct Args {
    #[command(flatten)]
    output: OutputArgs,
}

/// One figure: the parameter on the x axis and the state it varies from.
struct Sweep {
    file: &'static str,
    title: &'static str,
    /// The CSV column name of the parameter.
    column: &'static str,
    x_label: &'static str,
    range: (f64, f64),
    /// `(n, rc, kT)` at a value of the parameter.
    state: fn(f64) -> (f64, f64, f64),
}

const SWEEPS: [Sweep; 3] = [
    Sweep {
        file: "fig02_particle_size_density",
        title: "Fig. 2: particle size against density (m = 1, kT = 1, rc = 1)",
        column: "n",
        x_label: "number density n (particles per unit area)",
        range: (1.0, 10.0),
        state: |n| (n, 1.0, 1.0),
    },
    Sweep {
        file: "fig03_particle_size_cutoff",
        title: "Fig. 3: particle size against cutoff (m = 1, kT = 1, n = 4)",
        column: "rc",
        x_label: "cutoff radius rc",
        range: (1.0, 4.0),
        state: |rc| (4.0, rc, 1.0),
    },
    Sweep {
        file: "fig04_particle_size_temperature",
        title: "Fig. 4: particle size against temperature (m = 1, n = 4, rc = 1)",
        column: "kT",
        x_label: "temperature kT",
        range: (0.25, 2.0),
        state: |kt| (4.0, 1.0, kt),
    },
];

/// `(x, a_eff, a_ij)` along the sweep.
fn curves(sweep: &Sweep) -> Result<Vec<(f64, f64, f64)>, dpd::Error> {
    let (lo, hi) = sweep.range;
    (0..POINTS)
        .map(|i| {
            let x = lo + (hi - lo) * i as f64 / (POINTS - 1) as f64;
            let (n, rc, kt) = (sweep.state)(x);
            let a_eff = params::solvent_particle_size(n, rc, kt, SIGMA, S, MASS)?;
            let a_ij = params::repulsion_from_compressibility::<D2>(
                n,
                rc,
                kt,
                params::WATER_COMPRESSIBILITY,
            )?;
            Ok((x, a_eff, a_ij))
        })
        .collect()
}

fn panel(sweep: &Sweep, y_label: &str, label: &str, points: Vec<(f64, f64)>) -> Panel {
    let top = points.iter().map(|p| p.1).fold(0.0, f64::max);
    Panel {
        x_label: sweep.x_label.to_string(),
        y_label: y_label.to_string(),
        x_range: sweep.range.0..sweep.range.1,
        y_range: 0.0..top * 1.15,
        log_x: false,
        legend_position: SeriesLabelPosition::UpperRight,
        series: vec![Series {
            label: label.to_string(),
            line: true,
            dashed: label.starts_with("a_eff"),
            markers: false,
            y_errors: Vec::new(),
            points,
        }],
    }
}

fn run(args: Args) -> Result<(), String> {
    for sweep in &SWEEPS {
        let rows = curves(sweep).map_err(|e| format!("{}: {e}", sweep.file))?;
        let csv = args.output.path(&format!("{}.csv", sweep.file))?;
        let header = [sweep.column, "a_eff", "a_ij"].map(String::from);
        let columns = [
            rows.iter().map(|r| r.0).collect(),
            rows.iter().map(|r| r.1).collect(),
            rows.iter().map(|r| r.2).collect(),
        ];
        common::write_csv(&csv, &header, &columns)?;
        let png = args.output.path(&format!("{}.png", sweep.file))?;
        Figure {
            title: sweep.title.to_string(),
            size: (800, 400),
            panels: vec![
                panel(
                    sweep,
                    "size from F_D and F_R, a_eff (length)",
                    "a_eff (eq 38)",
                    rows.iter().map(|r| (r.0, r.1)).collect(),
                ),
                panel(
                    sweep,
                    "repulsion a_ij (force)",
                    "a_ij (eq 30)",
                    rows.iter().map(|r| (r.0, r.2)).collect(),
                ),
            ],
        }
        .draw(&png)?;
        let (first, last) = (rows[0], rows[rows.len() - 1]);
        println!(
            "{}: {}={} a_eff={:.4} a_ij={:.4}; {}={} a_eff={:.4} a_ij={:.4}; wrote {} and {}",
            sweep.file,
            sweep.column,
            first.0,
            first.1,
            first.2,
            sweep.column,
            last.0,
            last.1,
            last.2,
            csv.display(),
            png.display()
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    common::exit(run(Args::parse()))
}
