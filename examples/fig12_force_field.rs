//! Figure 12 of the paper: the conservative force field around its colloidal discs at `n = 9`
//! (4, 5 and 6 constituents at their reference sites, figure 8), `rc = 1`, `kT = 1` and
//! `a = 57.23 / 9` (eq 30 as printed), from `dpd::observe::radial_force_profile`.
//!
//! ```text
//! cargo run --release --example fig12_force_field -- [--out DIR]
//! ```
//!
//! The total force `|F|` on a probe particle at distance `r` from the centre, for `r` from 0
//! to 1.2 in steps of 0.0025, along two mirror lines of each disc, where the field is radial
//! and pushes outward: through a rim site (left panel; the jump of `2a` at `r = 0.0833` is the
//! probe passing the site), and half-way between two rim sites (right panel). The paper's
//! caption values at `r = 0.25` are drawn as dots beside ours. Along a rim site this gives
//! the caption's 18.7044 and 27.7394 for 4 and 6 constituents to all four decimals, and
//! 23.1932 against its 23.1648 for 5 (see docs/validation.md, figure 12).
//!
//! Writes `DIR/fig12_force_field.csv` (header `r,site_p4,site_p5,site_p6,between_p4,
//! between_p5,between_p6`, `|F|` in DPD force units, 481 rows) and `DIR/fig12_force_field.png`,
//! and prints one line per disc, `force constituents=P r=0.25 value=F` (along a rim site, four
//! decimals). Default `DIR`: `target/figures`. It runs in milliseconds.

use dpd_figures as common;

use clap::Parser;
use common::OutputArgs;
use common::plot::{Figure, Panel, Series};
use dpd::body::BodyShape;
use dpd::force::SoftRepulsion;
use dpd::observe::radial_force_profile;
use dpd::space::D2;
use glam::DVec2;
use plotters::prelude::SeriesLabelPosition;
use std::f64::consts::PI;
use std::process::ExitCode;

/// The solvent's number density.
const DENSITY: f64 = 9.0;
/// The repulsion of eq 30 as the paper prints it, at `n = 9`, `rc = kT = 1`.
const REPULSION: f64 = 57.23 / DENSITY;
const CUTOFF: f64 = 1.0;
/// The distance of the caption's values.
const PROBE_R: f64 = 0.25;
/// The constituents per disc and the caption's total force at `r = 0.25`.
const PAPER: [(usize, f64); 3] = [(4, 18.7044), (5, 23.1648), (6, 27.7394)];
/// The profile: `r = k / STEPS_PER_UNIT` for `k` in `0..=R_MAX * STEPS_PER_UNIT`.
const STEPS_PER_UNIT: usize = 400;
const R_MAX: f64 = 1.2;

#[derive(Parser, Debug)]
#[command(about = "Figure 12: conservative force field of the paper's discs (n = 9)")]
struct Args {
    #[command(flatten)]
    output: OutputArgs,
}

fn panel(x_label: &str, series: Vec<Series>) -> Panel {
    Panel {
        x_label: x_label.to_string(),
        y_label: "total conservative force |F| (DPD units)".to_string(),
        x_range: 0.0..R_MAX,
        y_range: 0.0..35.0,
        log_x: false,
        legend_position: SeriesLabelPosition::UpperRight,
        series,
    }
}

fn run(args: Args) -> Result<(), String> {
    let fail = |e: dpd::Error| e.to_string();
    let force = SoftRepulsion::new(REPULSION, CUTOFF).map_err(fail)?;
    let radii: Vec<f64> = (0..=(R_MAX * STEPS_PER_UNIT as f64).round() as usize)
        .map(|k| k as f64 / STEPS_PER_UNIT as f64)
        .collect();
    let mut header = vec!["r".to_string()];
    let mut columns = vec![radii.clone()];
    let (mut site_series, mut between_series) = (Vec::new(), Vec::new());
    let mut lines = Vec::new();
    for (direction, name, series) in [
        (0.0, "site", &mut site_series),
        (0.5, "between", &mut between_series),
    ] {
        for (p, _) in PAPER {
            let shape = BodyShape::<D2>::paper_disc(p, DENSITY).map_err(fail)?;
            // Rim sites at angles 2 pi k / (p - 1); `direction` in units of that spacing.
            let angle = direction * 2.0 * PI / (p - 1) as f64;
            let e = DVec2::from_angle(angle);
            let profile =
                radial_force_profile(&shape, 0.0, &force, 0, 0, e, &radii).map_err(fail)?;
            header.push(format!("{name}_p{p}"));
            columns.push(profile.iter().map(|f| f.magnitude).collect());
            series.push(Series {
                label: format!("{p} constituents"),
                points: profile.iter().map(|f| (f.r, f.magnitude)).collect(),
                line: true,
                dashed: false,
                markers: false,
                y_errors: Vec::new(),
            });
            if direction == 0.0 {
                let at =
                    radial_force_profile(&shape, 0.0, &force, 0, 0, e, &[PROBE_R]).map_err(fail)?;
                lines.push(format!(
                    "force constituents={p} r={PROBE_R} value={:.4}",
                    at[0].magnitude
                ));
            }
        }
    }
    site_series.push(Series {
        label: "paper, r = 0.25 (caption)".to_string(),
        points: PAPER.iter().map(|&(_, f)| (PROBE_R, f)).collect(),
        line: false,
        dashed: false,
        markers: false,
        y_errors: Vec::new(),
    });
    let figure = Figure {
        title: "Fig. 12: conservative force field of the discs (n = 9, a = 57.23/9, rc = 1)"
            .to_string(),
        size: (1000, 460),
        panels: vec![
            panel("r along a rim site", site_series),
            panel("r between two rim sites", between_series),
        ],
    };
    args.output
        .write_table_and_figure("fig12_force_field", &header, &columns, figure, &lines)
}

fn main() -> ExitCode {
    common::exit(run(Args::parse()))
}
