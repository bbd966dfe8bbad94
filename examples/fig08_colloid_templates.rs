//! Figure 8 of the paper: the reference sites of its colloidal discs at `n = 9`, a centre site
//! and 3, 4 or 5 sites on a circle of radius `0.25 d_bar = 0.0833` (`d_bar = n^(-1/2)`, the
//! mean solvent spacing; section 5), as `dpd::body::BodyShape::paper_disc` places them. Also the
//! 3D spheres of section 3, the octahedron (6 sites) and the cube (8 sites), with the same rule
//! `0.25 d_bar` at `n = 9` in 3D (`d_bar = n^(-1/3)`, radius 0.1202).
//!
//! ```text
//! cargo run --release --example fig08_colloid_templates -- [--out DIR]
//! ```
//!
//! Writes `DIR/fig08_colloid_templates.csv` (header `dimension,constituents,site,x,y,z,radius`:
//! one row per site, in the shape's order, `z = 0` in 2D; the octahedron and the cube are the
//! 3D rows with 6 and 8 constituents) and `DIR/fig08_colloid_templates.png` (the three discs
//! side by side, each with its circle of radius `0.25 d_bar`). Default `DIR`: `target/figures`.

use dpd_figures as common;

use clap::Parser;
use common::OutputArgs;
use common::plot::{Figure, Panel, Series};
use dpd::body::{BodyShape, PAPER_SITE_RADIUS_RATIO};
use dpd::params::mean_spacing;
use dpd::space::{D2, D3};
use plotters::prelude::SeriesLabelPosition;
use std::f64::consts::TAU;
use std::process::ExitCode;

/// The solvent's number density of figures 8 and 12.
const DENSITY: f64 = 9.0;
/// The constituents per disc in figures 8, 12 and 13.
const CONSTITUENTS: [usize; 3] = [4, 5, 6];
/// Points on each drawn circle.
const CIRCLE_POINTS: usize = 181;

#[derive(Parser, Debug)]
#[command(about = "Figure 8: the reference sites of the paper's colloids (n = 9)")]
struct Args {
    #[command(flatten)]
    output: OutputArgs,
}

/// The CSV columns: dimension, constituents, site index, x, y, z, shape radius.
#[derive(Default)]
struct Table {
    columns: [Vec<f64>; 7],
}

impl Table {
    fn push(
        &mut self,
        dimension: usize,
        shape_len: usize,
        site: usize,
        xyz: [f64; 3],
        radius: f64,
    ) {
        let row = [
            dimension as f64,
            shape_len as f64,
            site as f64,
            xyz[0],
            xyz[1],
            xyz[2],
            radius,
        ];
        for (column, value) in self.columns.iter_mut().zip(row) {
            column.push(value);
        }
    }
}

fn disc_panel(shape: &BodyShape<D2>, lim: f64) -> Panel {
    let radius = shape.radius();
    let circle = (0..CIRCLE_POINTS)
        .map(|k| {
            let t = TAU * k as f64 / (CIRCLE_POINTS - 1) as f64;
            (radius * t.cos(), radius * t.sin())
        })
        .collect();
    Panel {
        x_label: format!("x ({} constituents)", shape.len()),
        y_label: "y".to_string(),
        x_range: -lim..lim,
        y_range: -lim..lim,
        log_x: false,
        legend_position: SeriesLabelPosition::UpperRight,
        series: vec![
            Series {
                label: "reference sites".to_string(),
                points: shape.sites().iter().map(|s| (s.x, s.y)).collect(),
                line: false,
                dashed: false,
                markers: false,
                y_errors: Vec::new(),
            },
            Series {
                label: format!("r = 0.25 d_bar = {radius:.4}"),
                points: circle,
                line: true,
                dashed: true,
                markers: false,
                y_errors: Vec::new(),
            },
        ],
    }
}

fn run(args: Args) -> Result<(), String> {
    let fail = |e: dpd::Error| e.to_string();
    let mut table = Table::default();
    let mut panels = Vec::new();
    let mut lines = Vec::new();
    for p in CONSTITUENTS {
        let disc = BodyShape::<D2>::paper_disc(p, DENSITY).map_err(fail)?;
        for (k, s) in disc.sites().iter().enumerate() {
            table.push(2, p, k, [s.x, s.y, 0.0], disc.radius());
        }
        lines.push(format!(
            "sites dimension=2 shape=disc constituents={p} radius={:.4}",
            disc.radius()
        ));
        panels.push(disc_panel(&disc, 0.14));
    }
    let radius_3d = PAPER_SITE_RADIUS_RATIO * mean_spacing::<D3>(DENSITY).map_err(fail)?;
    for (name, shape) in [
        (
            "octahedron",
            BodyShape::<D3>::octahedron(radius_3d, false).map_err(fail)?,
        ),
        (
            "cube",
            BodyShape::<D3>::cube(radius_3d, false).map_err(fail)?,
        ),
    ] {
        for (k, s) in shape.sites().iter().enumerate() {
            table.push(3, shape.len(), k, s.to_array(), shape.radius());
        }
        lines.push(format!(
            "sites dimension=3 shape={name} constituents={} radius={:.4}",
            shape.len(),
            shape.radius()
        ));
    }
    let header = ["dimension", "constituents", "site", "x", "y", "z", "radius"].map(String::from);
    let figure = Figure {
        title: "Fig. 8: colloidal discs of 4, 5 and 6 constituents (n = 9, r = 0.25 d_bar)"
            .to_string(),
        size: (1200, 405),
        panels,
    };
    args.output.write_table_and_figure(
        "fig08_colloid_templates",
        &header,
        &table.columns,
        figure,
        &lines,
    )
}

fn main() -> ExitCode {
    common::exit(run(Args::parse()))
}
