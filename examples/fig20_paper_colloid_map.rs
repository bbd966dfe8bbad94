//! Figure 20, beyond the paper: the dilute intrinsic viscosity `[eta] = (eta_r - 1) / phi` of
//! the paper's spring-model colloids across their construction (a centre site and `p - 1` on a
//! ring of radius `alpha d_bar`): `p` = 4, 5, 6, 8, 12 constituents, `alpha` = 0.25 (the
//! paper's), 0.5, 1, 2, at solvent densities n = 3, 6, 9 (the paper's solvent: rc = 1, kT = 1,
//! `a = 57.23 kT / (n rc^3)`, `sigma = 3`, `s = 1/2`, `dt = 0.01`, box 20 x 20, shear rate 0.1),
//! each at `phi = 0.1` by eq 23 (the constituents' number fraction). `phi` is also given as
//! `phi_eff = K pi R_eff^2 / A` from the colloid's effective radius `R_eff`, the Gibbs
//! dividing surface of the solvent's density around the colloid's centre. A hydrodynamic
//! disc has `[eta] = 2` (Einstein's value for discs).
//!
//! The figure also splits the paper's colloid's (p = 4, alpha = 0.25, n = 9) excess viscosity
//! at `phi` = 0.1, 0.2, 0.3 into the parts of the pressure tensor (kinetic, conservative,
//! dissipative, random, springs, rigid links): each part's contribution to `eta_r - 1`, the
//! part's viscosity in the suspension less that in the solvent, over the solvent's viscosity.
//! The contributions add up to `eta_r - 1`.
//!
//! ```text
//! cargo run --release --example fig20_paper_colloid_map -- [--full] [--seeds K] [--seed N]
//!     [--steps N] [--equil N] [--box L] [--threads T] [--results FILE] [--out DIR]
//! ```
//!
//! `eta_r` is measured without the random force's virial: its mean is zero (the noise of a
//! step is drawn independently of the positions it acts at; tests/it/viscosity.rs), and it is
//! most of the noise of `P_xy`, so leaving it out divides the error of `eta` by about 8 at
//! n = 9 (14.50 +- 0.08 against 14.76 +- 0.60 in one run) and the cost of a given error by 60.
//! Each run equilibrates 1000 steps and samples 4000 x 9/n (10 000 for the share points, whose
//! parts need it), 2 seeds: an error of about 0.005 in `eta_r` at n = 9, 0.05 in `[eta]`.
//!
//! Default: n = 9, p = 4 and 12, alpha = 0.25 and 2, and the share points, each with its
//! solvent (18 runs, about 4 minutes of CPU: 2 on two free cores). `--full`: the whole grid (60
//! colloids, 3 solvents, the share points: 134 runs, 12 minutes of CPU). `--seeds`,
//! `--steps` and `--equil` override the statistics of every run.
//!
//! Writes `fig20_paper_colloid_map.csv` (a row per colloid), `fig20_paper_colloid_map.png`
//! (`[eta]` against `alpha` by eq 23, and against `R_eff` by `phi_eff`; a curve per p and n,
//! Einstein's 2 as a line) and `fig20_paper_colloid_map_shares.csv`; prints a line per colloid
//! and per share point. Runs, resumption, MPI and the results file are those of
//! `examples/figures/src/viscosity_figure.rs`; only rank 0 writes.

use dpd_figures as common;
use dpd_figures::viscosity;
use dpd_figures::viscosity_figure;

use common::plot::{Figure, Panel, Series};
use common::{OutputArgs, cell, exit, write_rows};
use dpd::observe::{EffectiveRadius, Measured, StressPart};
use dpd::params::effective_volume_fraction;
use dpd::rheology::{measured_intrinsic_viscosity, particle_reynolds_number};
use dpd::space::D2;
use plotters::prelude::SeriesLabelPosition;
use std::process::ExitCode;
use viscosity::{RDF_BIN, RDF_RANGE, StatePoint};
use viscosity_figure::{Axis, Curve, FigureArgs, Row, ViscosityFigure, paper_point};

const STEM: &str = "fig20_paper_colloid_map";
/// The grid.
const CONSTITUENTS: [usize; 5] = [4, 5, 6, 8, 12];
const RATIOS: [f64; 4] = [0.25, 0.5, 1.0, 2.0];
const DENSITIES: [f64; 3] = [9.0, 6.0, 3.0];
/// The default's part of it.
const DEFAULT_CONSTITUENTS: [usize; 2] = [4, 12];
const DEFAULT_RATIOS: [f64; 2] = [0.25, 2.0];
/// The volume fraction (eq 23) of the map, and those of the stress shares.
const PHI: f64 = 0.1;
const SHARE_PHIS: [f64; 3] = [0.1, 0.2, 0.3];
/// The statistics of a run: [`EQUIL`] steps, then [`MAP_STEPS`] x 9/n sampled for the map and
/// [`SHARE_STEPS`] for the shares. A fifth of the other figures' default suffices: without the
/// random virial the error of `eta` is an eighth (see the module docs).
const EQUIL: u64 = 1_000;
const MAP_STEPS: f64 = 2_000.0;
const SHARE_STEPS: u64 = 10_000;
/// Einstein's intrinsic viscosity of discs.
const EINSTEIN: f64 = 2.0;
/// The key of the share curve.
const SHARES: &str = "shares";

/// One colloid of the map, measured.
struct MapPoint {
    density: f64,
    constituents: usize,
    ratio: f64,
    phi: f64,
    r_eff: f64,
    phi_eff: f64,
    eta_r: Measured,
    /// `[eta]` by eq 23 and by `phi_eff`.
    intrinsic: Measured,
    intrinsic_eff: Measured,
    /// `n gamma_dot R_eff^2 / eta_solvent`.
    reynolds: f64,
}

/// A colloid of the map at `PHI`, with the run's statistics.
fn grid_point(args: &FigureArgs, density: f64, constituents: usize, ratio: f64) -> StatePoint {
    with_statistics(
        args,
        StatePoint {
            phi: PHI,
            site_radius_ratio: ratio,
            ..paper_point(density, constituents)
        },
        (MAP_STEPS * 9.0 / density).round() as u64,
    )
}

/// `point` with `--box`, `--equil` and `--steps`, or [`EQUIL`] and `steps`.
fn with_statistics(args: &FigureArgs, point: StatePoint, steps: u64) -> StatePoint {
    StatePoint {
        edge: args.edge.unwrap_or(point.edge),
        equil: args.equil.unwrap_or(EQUIL),
        steps: args.steps.unwrap_or(steps),
        ..point
    }
}

/// The curves: the share points first (the paper's colloid), then a curve over `alpha` per
/// density and constituents.
fn figure(args: &FigureArgs) -> ViscosityFigure {
    let (densities, constituents, ratios): (&[f64], &[usize], &[f64]) = if args.full {
        (&DENSITIES, &CONSTITUENTS, &RATIOS)
    } else {
        (&DENSITIES[..1], &DEFAULT_CONSTITUENTS, &DEFAULT_RATIOS)
    };
    let shares = Curve {
        key: SHARES.to_string(),
        label: "p = 4, alpha = 0.25, n = 9".to_string(),
        points: SHARE_PHIS
            .iter()
            .map(|&phi| {
                let point = StatePoint {
                    phi,
                    ..paper_point(9.0, 4)
                };
                with_statistics(args, point, SHARE_STEPS)
            })
            .collect(),
    };
    let mut curves = vec![shares];
    for &n in densities {
        for &p in constituents {
            curves.push(Curve {
                key: format!("n={n} p={p}"),
                label: format!("n = {n}, p = {p}"),
                points: ratios.iter().map(|&r| grid_point(args, n, p, r)).collect(),
            });
        }
    }
    ViscosityFigure {
        stem: STEM,
        title: String::new(),
        axis: Axis::VolumeFraction,
        theory: Vec::new(),
        fit: false,
        curves,
    }
}

/// `eta_r` from the viscosities without the random virial (the same mean, a fifth of the
/// error), or from the whole stress where a run has none.
fn relative_viscosity(row: &Row) -> Result<Measured, String> {
    match (
        row.suspension.viscosity_without_random,
        row.solvent.viscosity_without_random,
    ) {
        (Some(s), Some(r)) => dpd::rheology::relative_viscosity(s, r).map_err(|e| e.to_string()),
        _ => row.relative.clone(),
    }
}

fn map_point(row: &Row) -> Result<MapPoint, String> {
    let (point, s) = (&row.point, &row.suspension);
    let eta_r = relative_viscosity(row)?;
    let g = s
        .centre_solvent_rdf
        .as_ref()
        .ok_or("a run without the centre-solvent RDF")?;
    // The Gibbs radius (defined also where the solvent reaches the centre, as in a ring);
    // the bulk beyond 2 rc, where g is flat for these small colloids.
    let r_eff = EffectiveRadius::from_profile::<D2>(g, RDF_BIN, RDF_RANGE - 0.5)
        .map_err(|e| e.to_string())?
        .gibbs;
    let phi_eff = effective_volume_fraction::<D2>(s.colloids, r_eff, point.edge.powi(2))
        .map_err(|e| e.to_string())?;
    let intrinsic = |phi: f64| {
        Measured::new(phi, 0.0)
            .and_then(|phi| measured_intrinsic_viscosity(eta_r, phi))
            .map_err(|e| e.to_string())
    };
    Ok(MapPoint {
        density: point.density,
        constituents: point.constituents,
        ratio: point.site_radius_ratio,
        phi: s.phi,
        r_eff,
        phi_eff,
        eta_r,
        intrinsic: intrinsic(s.phi)?,
        intrinsic_eff: intrinsic(phi_eff)?,
        reynolds: particle_reynolds_number(
            point.density,
            point.shear_rate,
            r_eff,
            row.solvent.viscosity.value,
        )
        .map_err(|e| e.to_string())?,
    })
}

/// Each stress part's contribution to `eta_r - 1`: `(eta_part - eta_part,solvent) /
/// eta_solvent`, the two errors combined (the solvent viscosity's own error, 2%, left out);
/// none where a seed's run could not resolve every part.
fn contributions(row: &Row) -> Option<Vec<Measured>> {
    let suspension = row.suspension.stress_parts?;
    let solvent = row.solvent.stress_parts?;
    let eta0 = row.solvent.viscosity.value;
    Some(
        suspension
            .iter()
            .zip(&solvent)
            .map(|(s, r)| Measured {
                value: (s.value - r.value) / eta0,
                standard_error: s.standard_error.hypot(r.standard_error) / eta0,
            })
            .collect(),
    )
}

fn pm(m: Measured) -> String {
    format!("{:.3} +- {:.3}", m.value, m.standard_error)
}

fn run(args: &FigureArgs) -> Result<(), String> {
    let figure = figure(args);
    let rows = viscosity_figure::measure(&figure, args)?;
    let is_shares = |r: &Row| figure.curves[r.curve].key == SHARES;
    let map: Vec<MapPoint> = rows
        .iter()
        .filter(|r| !is_shares(r))
        .map(map_point)
        .collect::<Result<_, _>>()?;
    for m in &map {
        println!(
            "{STEM} n={} p={} alpha={} phi={:.3} r_eff={:.3} phi_eff={:.3} eta_r={} \
             intrinsic_viscosity={} intrinsic_viscosity_eff={} reynolds={:.3}",
            m.density,
            m.constituents,
            m.ratio,
            m.phi,
            m.r_eff,
            m.phi_eff,
            pm(m.eta_r),
            pm(m.intrinsic),
            pm(m.intrinsic_eff),
            m.reynolds
        );
    }
    let mut share_rows = Vec::new();
    for row in rows.iter().filter(|r| is_shares(r)) {
        let Some(parts) = contributions(row) else {
            println!(
                "{STEM} shares phi={:.3} unresolved (a stress part too slow for the runs)",
                row.suspension.phi
            );
            continue;
        };
        let eta_r = row.relative.clone()?;
        let quiet = relative_viscosity(row)?;
        let listed: Vec<String> = StressPart::ALL
            .iter()
            .zip(&parts)
            .map(|(part, &c)| format!("{}={}", part.name(), pm(c)))
            .collect();
        let excess = |e: Measured| Measured {
            value: e.value - 1.0,
            ..e
        };
        println!(
            "{STEM} shares phi={:.3} eta_r-1={} without_random={} {}",
            row.suspension.phi,
            pm(excess(eta_r)),
            pm(excess(quiet)),
            listed.join(" ")
        );
        let mut cells = vec![cell(row.suspension.phi), cell(eta_r.value - 1.0)];
        cells.push(cell(eta_r.standard_error));
        for c in &parts {
            cells.extend([cell(c.value), cell(c.standard_error)]);
        }
        share_rows.push(cells);
    }
    write(&map, &share_rows, &args.output)
}

fn write(map: &[MapPoint], shares: &[Vec<String>], output: &OutputArgs) -> Result<(), String> {
    let header: Vec<String> = [
        "n",
        "p",
        "alpha",
        "phi",
        "r_eff",
        "phi_eff",
        "eta_r",
        "eta_r_err",
        "intrinsic_viscosity",
        "stderr",
        "intrinsic_viscosity_eff",
        "stderr_eff",
        "reynolds",
    ]
    .map(String::from)
    .into();
    let table: Vec<Vec<String>> = map
        .iter()
        .map(|m| {
            [
                m.density,
                m.constituents as f64,
                m.ratio,
                m.phi,
                m.r_eff,
                m.phi_eff,
                m.eta_r.value,
                m.eta_r.standard_error,
                m.intrinsic.value,
                m.intrinsic.standard_error,
                m.intrinsic_eff.value,
                m.intrinsic_eff.standard_error,
                m.reynolds,
            ]
            .map(cell)
            .into()
        })
        .collect();
    let csv = output.path(&format!("{STEM}.csv"))?;
    write_rows(&csv, &header, &table)?;
    let mut share_header: Vec<String> = ["phi", "eta_r_minus_1", "eta_r_err"]
        .map(String::from)
        .into();
    for name in StressPart::ALL.map(StressPart::name) {
        share_header.extend([name.to_string(), format!("{name}_err")]);
    }
    let share_csv = output.path(&format!("{STEM}_shares.csv"))?;
    write_rows(&share_csv, &share_header, shares)?;
    let png = output.path(&format!("{STEM}.png"))?;
    plot(map).draw(&png)?;
    println!(
        "wrote {}, {} and {}",
        csv.display(),
        share_csv.display(),
        png.display()
    );
    Ok(())
}

/// Two panels: `[eta]` by eq 23 against `alpha`, and by `phi_eff` against `R_eff`.
fn plot(map: &[MapPoint]) -> Figure {
    let mut keys: Vec<(f64, usize)> = Vec::new();
    for m in map {
        if !keys.contains(&(m.density, m.constituents)) {
            keys.push((m.density, m.constituents));
        }
    }
    let panel = |x: &dyn Fn(&MapPoint) -> f64, y: &dyn Fn(&MapPoint) -> Measured| {
        let mut series: Vec<Series> = keys
            .iter()
            .map(|&(n, p)| {
                let mine: Vec<&MapPoint> = map
                    .iter()
                    .filter(|m| (m.density, m.constituents) == (n, p))
                    .collect();
                Series {
                    label: format!("n = {n}, p = {p}"),
                    points: mine.iter().map(|m| (x(m), y(m).value)).collect(),
                    line: true,
                    dashed: false,
                    markers: true,
                    y_errors: mine.iter().map(|m| y(m).standard_error).collect(),
                }
            })
            .collect();
        let x_max = map.iter().map(x).fold(0.0, f64::max);
        let ys = map.iter().map(y);
        let low = ys
            .clone()
            .map(|e| e.value - e.standard_error)
            .fold(0.0, f64::min);
        let high = ys
            .map(|e| e.value + e.standard_error)
            .fold(EINSTEIN, f64::max);
        series.push(Series {
            label: "Einstein, discs: 2".to_string(),
            points: vec![(0.0, EINSTEIN), (10.0 * x_max.max(1.0), EINSTEIN)],
            line: true,
            dashed: true,
            markers: false,
            y_errors: Vec::new(),
        });
        let margin = 0.08 * (high - low);
        (x_max, low - margin..high + margin, series)
    };
    let (a_max, y_range, series) = panel(&|m| m.ratio, &|m| m.intrinsic);
    let by_ratio = Panel {
        x_label: "ring radius alpha (units of d_bar)".to_string(),
        y_label: "[eta] = (eta_r - 1) / phi, phi by eq 23".to_string(),
        x_range: 0.0..a_max * 1.1,
        y_range,
        log_x: false,
        legend_position: SeriesLabelPosition::UpperLeft,
        series,
    };
    let (r_max, y_range, series) = panel(&|m| m.r_eff, &|m| m.intrinsic_eff);
    let by_radius = Panel {
        x_label: "effective radius R_eff (units of rc)".to_string(),
        y_label: "[eta] = (eta_r - 1) / phi_eff".to_string(),
        x_range: 0.0..r_max * 1.1,
        y_range,
        log_x: false,
        legend_position: SeriesLabelPosition::UpperLeft,
        series,
    };
    Figure {
        title: "Fig. 20: intrinsic viscosity of the spring-model colloids (rc = 1, kT = 1)"
            .to_string(),
        size: (1400, 620),
        panels: vec![by_ratio, by_radius],
    }
}

fn main() -> ExitCode {
    let mut args = viscosity_figure::parse(
        "Figure 20: the intrinsic viscosity of the paper's colloids across p, alpha and n",
    );
    args.paper_statistics = false;
    exit(run(&args))
}
