//! The relative-viscosity figures 10, 11, 14, 15, 17 and 18: a figure is a list of curves, each
//! a label and its state points (`viscosity.rs`), against the volume fraction or, for figure
//! 18, the shear rate. The driver adds each point's solvent reference (the same point at
//! `phi = 0`, once however many points share it), measures everything in one ensemble (one
//! progress bar, a resumable results file), divides (`rheology::relative_viscosity`, the two
//! errors propagated), and writes `STEM.csv` and `STEM.png` (points with their error bars, the
//! paper's theory lines) into the output folder, with one summary line per point on stdout.
//!
//! Every point is the paper's section 5 suspension ([`paper_point`]): a 20 x 20 box, `sigma =
//! 3`, `s = 1/2`, `a` from water's compressibility (eq 30), discs of the spring model, sheared
//! by Lees-Edwards boundaries; each figure changes what its caption changes. `--colloid
//! resolved --radius R` (or `filled`, or `shell`) draws the same curves with resolved colloids
//! instead of the paper's (`viscosity.rs`: discs of radius R filled at the solvent's density,
//! the solvent kept out of them), the volume fraction still eq 23's.
//!
//! Statistics. The default (`FigureArgs`): [`DEFAULT_SEEDS`] seeds, the volume fractions
//! [`DEFAULT_PHIS`], [`DEFAULT_EQUIL`] steps of equilibration and [`DEFAULT_STEPS`] sampled
//! steps at `n = 9` and `gamma_dot = 0.1`, times `9 / n` and times `min(1, 0.1 / gamma_dot)`:
//! the error of `eta` falls as `1 / (gamma_dot sqrt(eta t))` while a step costs about `n` (7x
//! less at `n = 3` than at 9), so this gives every viscosity an error of 1-3% (6% for the
//! solvent at `n = 6`) and `eta_r` one of 2-7%, for 3-6 minutes of two cores per figure. Every
//! point of the default is sheared at `gamma_dot = 0.1`, also above `phi = 0.1` where the
//! paper's "zero-shear" rate is 0.01, whose signal is 10 times smaller against the same noise:
//! shear thinning, if any, lowers the default's concentrated points (figure 18 measures it).
//! `--full` is the paper's: 10 seeds of 300 000 steps (after 20 000), the volume fractions
//! [`FULL_PHIS`], the shear rate 0.1 for `phi <= 0.1` and 0.01 above. `--seeds`, `--steps` (at
//! least 320: 64 samples), `--equil`, `--box` and `--phis` override either.
//!
//! Runs are independent (one thread each, side by side on `--threads` cores; shared by the
//! ranks of an MPI job under `mpirun` with the feature `mpi`, README), so a figure takes about
//! (total steps x cost of a step) / cores, and at least its longest run; measured on one core of the 2-core
//! machine: 1.55 ms per step at `n = 9`, 0.72 ms at `n = 6`, 0.22 ms at `n = 3`, 0.57 ms at
//! `n = 3, rc = 2`.
//!
//! Each finished run is written to the results file (JSON lines) at once, and a rerun with the
//! same file redoes only the unfinished runs. The default file is
//! `target/figures/STEM.jsonl`, with a suffix for each statistics option given (`-full`,
//! `-seeds4`, ...): the file of one set of statistics holds no run of another, which the
//! sweep would refuse.

use crate::plot::{Figure, Panel, Series};
use crate::viscosity::{self, ColloidArgs, Ensemble, PointResult, StatePoint};
use crate::{OutputArgs, cell, exit, write_rows};
use dpd::observe::Measured;
use dpd::rheology::{self, ViscosityPoint};
use dpd::space::D2;
use plotters::prelude::SeriesLabelPosition;
use std::path::PathBuf;
use std::process::ExitCode;

/// Box edge of the paper's suspensions.
pub const EDGE: f64 = 20.0;
/// Default statistics (see the module docs).
pub const DEFAULT_SEEDS: u64 = 2;
pub const DEFAULT_PHIS: [f64; 3] = [0.1, 0.3, 0.5];
pub const DEFAULT_EQUIL: u64 = 2_000;
pub const DEFAULT_STEPS: u64 = 20_000;
/// The paper's statistics (section 5).
pub const FULL_SEEDS: u64 = 10;
pub const FULL_PHIS: [f64; 8] = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];
pub const FULL_EQUIL: u64 = 20_000;
pub const FULL_STEPS: u64 = 300_000;
/// The shear rate of the default, and the paper's "zero-shear" rates: 0.1 up to
/// `phi = 0.1`, 0.01 above.
pub const SHEAR_RATE: f64 = 0.1;
const DILUTE_LIMIT: f64 = 0.1;
const CONCENTRATED_SHEAR_RATE: f64 = 0.01;
/// The shear rates of figure 18, default and `--full`.
pub const DEFAULT_RATES: [f64; 4] = [0.1, 0.2, 0.5, 1.0];
pub const FULL_RATES: [f64; 7] = [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0];

/// The options of the viscosity figures.
#[derive(clap::Args, Debug)]
pub struct FigureArgs {
    #[command(flatten)]
    pub output: OutputArgs,
    /// The whole figure: for the paper's figures its statistics, 10 seeds of 300 000 steps,
    /// its volume fractions, shear rate 0.1 for phi <= 0.1 and 0.01 above; for those beyond
    /// the paper their whole grid (hours; see the example's docs).
    #[arg(long)]
    pub full: bool,
    /// Seeds per state point [default: 2, --full 10].
    #[arg(long)]
    pub seeds: Option<u64>,
    /// The first seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Sampled steps of every run [default: 20 000 x 9/n x min(1, 0.1/shear rate); --full
    /// 300 000].
    #[arg(long)]
    pub steps: Option<u64>,
    /// Equilibration steps of every run [default: 2000, --full 20 000].
    #[arg(long)]
    pub equil: Option<u64>,
    /// Box edge L (L x L) [default: 20, the paper's].
    #[arg(long = "box")]
    pub edge: Option<f64>,
    /// Volume fractions (eq 23) of the figures against it [default: 0.1, 0.3, 0.5; --full
    /// 0.05, 0.1, 0.2, .., 0.7].
    #[arg(long, value_delimiter = ',')]
    pub phis: Option<Vec<f64>>,
    /// Runs side by side (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Results file (JSON lines), resumed from on a rerun [default:
    /// target/figures/STEM[-options].jsonl].
    #[arg(long)]
    pub results: Option<PathBuf>,
    #[command(flatten)]
    pub colloid: ColloidArgs,
    /// Whether `--full` takes the paper's statistics (its figures) or keeps the default's (a
    /// figure beyond the paper, whose `--full` widens its grid instead).
    #[arg(skip = true)]
    pub paper_statistics: bool,
}

/// The paper's 2D suspension (section 5) at number density `density` with discs of
/// `constituents`: box 20 x 20, `rc = 1`, `kT = 1`, `sigma = 3`, `s = 1/2`, `dt = 0.01`, the
/// solvent (`phi = 0`) at the default shear rate; [`FigureArgs::phi_sweep`] and
/// [`FigureArgs::rate_sweep`] set the rest.
pub fn paper_point(density: f64, constituents: usize) -> StatePoint {
    StatePoint {
        dim: 2,
        density,
        edge: EDGE,
        rc: 1.0,
        kt: 1.0,
        sigma: 3.0,
        s: 0.5,
        dt: 0.01,
        shear_rate: SHEAR_RATE,
        phi: 0.0,
        constituents,
        colloid: viscosity::Colloid::Paper,
        site_radius_ratio: dpd::body::PAPER_SITE_RADIUS_RATIO,
        equil: DEFAULT_EQUIL,
        steps: DEFAULT_STEPS,
    }
}

impl FigureArgs {
    /// `base` at each volume fraction of the run ([`DEFAULT_PHIS`], [`FULL_PHIS`]), sheared
    /// at the run's rate for that fraction, with the run's statistics.
    pub fn phi_sweep(&self, base: &StatePoint) -> Vec<StatePoint> {
        let phis: &[f64] = match &self.phis {
            Some(phis) => phis,
            None if self.full => &FULL_PHIS,
            None => &DEFAULT_PHIS,
        };
        phis.iter()
            .map(|&phi| {
                let shear_rate = if self.full && phi > DILUTE_LIMIT {
                    CONCENTRATED_SHEAR_RATE
                } else {
                    SHEAR_RATE
                };
                self.statistics(StatePoint {
                    phi,
                    shear_rate,
                    ..base.clone()
                })
            })
            .collect()
    }

    /// `base` (at its volume fraction) at each shear rate of the run ([`DEFAULT_RATES`],
    /// [`FULL_RATES`]), with the run's statistics.
    pub fn rate_sweep(&self, base: &StatePoint) -> Vec<StatePoint> {
        let rates: &[f64] = if self.full {
            &FULL_RATES
        } else {
            &DEFAULT_RATES
        };
        rates
            .iter()
            .map(|&shear_rate| {
                self.statistics(StatePoint {
                    shear_rate,
                    ..base.clone()
                })
            })
            .collect()
    }

    /// Whether the run takes the paper's statistics.
    fn paper_run(&self) -> bool {
        self.full && self.paper_statistics
    }

    /// `point` with the box, equilibration and sampled steps of the run.
    fn statistics(&self, point: StatePoint) -> StatePoint {
        let default_steps = if self.paper_run() {
            FULL_STEPS
        } else {
            let scale = (9.0 / point.density) * (SHEAR_RATE / point.shear_rate).min(1.0);
            (DEFAULT_STEPS as f64 * scale).round() as u64
        };
        let default_equil = if self.paper_run() {
            FULL_EQUIL
        } else {
            DEFAULT_EQUIL
        };
        StatePoint {
            colloid: self.colloid.colloid(),
            edge: self.edge.unwrap_or(point.edge),
            equil: self.equil.unwrap_or(default_equil),
            steps: self.steps.unwrap_or(default_steps),
            ..point
        }
    }

    fn seeds(&self) -> u64 {
        let default = if self.paper_run() {
            FULL_SEEDS
        } else {
            DEFAULT_SEEDS
        };
        self.seeds.unwrap_or(default)
    }

    /// The results file: `--results`, or `target/figures/STEM.jsonl` with a suffix for each
    /// statistics option given.
    pub fn results_file(&self, stem: &str) -> PathBuf {
        if let Some(path) = &self.results {
            return path.clone();
        }
        let mut name = stem.to_string();
        let options = [
            ("-full", self.full.then_some(String::new())),
            ("-seeds", self.seeds.map(|s| s.to_string())),
            ("-seed", (self.seed != 1).then(|| self.seed.to_string())),
            ("-steps", self.steps.map(|s| s.to_string())),
            ("-equil", self.equil.map(|s| s.to_string())),
            ("-box", self.edge.map(|s| s.to_string())),
            (
                "-phis",
                self.phis
                    .as_ref()
                    .map(|p| p.iter().map(f64::to_string).collect::<Vec<_>>().join(",")),
            ),
            (
                "-",
                Some(self.colloid.colloid().name()).filter(|c| c != "paper"),
            ),
        ];
        for (option, value) in options {
            if let Some(value) = value {
                name += &format!("{option}{value}");
            }
        }
        PathBuf::from("target/figures").join(format!("{name}.jsonl"))
    }
}

/// What a figure plots against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Axis {
    /// The volume fraction asked for (eq 23).
    VolumeFraction,
    /// The shear rate, on a logarithmic axis.
    ShearRate,
}

/// A theory line of a volume-fraction figure.
#[derive(Debug, Clone, Copy)]
pub enum Theory {
    /// The dilute limit of discs, `1 + 2 phi` (Brady 1984).
    Dilute,
    /// Krieger-Dougherty (eq 40) with this `phi_m` and `[eta] = 2`.
    KriegerDougherty(f64),
}

impl Theory {
    fn label(self) -> String {
        match self {
            Theory::Dilute => "dilute limit 1 + 2 phi".to_string(),
            Theory::KriegerDougherty(m) => format!("Krieger-Dougherty, phi_m = {m}"),
        }
    }

    /// The line's `eta_r` at `phi` (None where it is undefined).
    fn value(self, phi: f64) -> Option<f64> {
        let intrinsic = rheology::intrinsic_viscosity::<D2>();
        match self {
            Theory::Dilute => rheology::einstein_relative_viscosity(phi, intrinsic).ok(),
            Theory::KriegerDougherty(m) => rheology::krieger_dougherty(phi, m, intrinsic).ok(),
        }
    }
}

/// One curve: a key for the CSV and the summary lines (`n=9`), a legend and its points.
pub struct Curve {
    pub key: String,
    pub label: String,
    pub points: Vec<StatePoint>,
}

/// A figure.
pub struct ViscosityFigure {
    /// The file stem, also the first word of every summary line.
    pub stem: &'static str,
    pub title: String,
    pub axis: Axis,
    pub theory: Vec<Theory>,
    /// Fit `phi_m` (with `[eta] = 2`, and both) to each curve and print it.
    pub fit: bool,
    pub curves: Vec<Curve>,
}

/// One point of a curve, measured.
#[derive(Debug, Clone)]
pub struct Row {
    pub curve: usize,
    pub point: StatePoint,
    pub suspension: PointResult,
    pub solvent: PointResult,
    /// `eta / eta_solvent`, or why there is none (a viscosity not positive: a run too short
    /// for its noise).
    pub relative: Result<Measured, String>,
}

impl Row {
    /// The point's x: the volume fraction asked for or the shear rate.
    fn x(&self, axis: Axis) -> f64 {
        match axis {
            Axis::VolumeFraction => self.point.phi,
            Axis::ShearRate => self.point.shear_rate,
        }
    }

    /// The point's `(x, eta_r)`, if it has a relative viscosity.
    fn plotted(&self, axis: Axis) -> Option<(f64, Measured)> {
        self.relative.as_ref().ok().map(|&r| (self.x(axis), r))
    }
}

/// Measures every point of `figure` and its solvent reference (one ensemble) and pairs them:
/// one row per curve point, in order.
pub fn measure(figure: &ViscosityFigure, args: &FigureArgs) -> Result<Vec<Row>, String> {
    let mut points: Vec<StatePoint> = Vec::new();
    let mut pairs = Vec::new();
    for (c, curve) in figure.curves.iter().enumerate() {
        for point in &curve.points {
            let suspension = index_of(point.clone(), &mut points);
            let solvent = index_of(point.solvent(), &mut points);
            pairs.push((c, suspension, solvent));
        }
    }
    let ensemble = Ensemble {
        first_seed: args.seed,
        seeds: args.seeds(),
        workers: args.threads.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
        }),
        results_file: Some(args.results_file(figure.stem)),
    };
    if let Some(folder) = ensemble.results_file.as_ref().and_then(|f| f.parent()) {
        std::fs::create_dir_all(folder)
            .map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
    }
    let results = viscosity::measure(&points, &ensemble)?;
    let rows = pairs.into_iter().map(|(curve, s, r)| {
        let (suspension, solvent) = (results[s].clone(), results[r].clone());
        Row {
            curve,
            point: points[s].clone(),
            relative: rheology::relative_viscosity(suspension.viscosity, solvent.viscosity)
                .map_err(|e| e.to_string()),
            suspension,
            solvent,
        }
    });
    Ok(rows.collect())
}

/// The index of `point` in `points`, where it is added if missing.
fn index_of(point: StatePoint, points: &mut Vec<StatePoint>) -> usize {
    points.iter().position(|p| *p == point).unwrap_or_else(|| {
        points.push(point);
        points.len() - 1
    })
}

/// The summary lines: one per point, one per curve's solvent reference, and the fits.
pub fn summary(figure: &ViscosityFigure, rows: &[Row]) -> Vec<String> {
    let mut lines = Vec::new();
    for row in rows {
        let (s, r) = (&row.suspension, &row.solvent);
        let relative = match &row.relative {
            Ok(e) => format!("eta_r={:.3} +- {:.3}", e.value, e.standard_error),
            Err(why) => format!("eta_r=none ({why})"),
        };
        let rate = match figure.axis {
            Axis::ShearRate => format!(" shear_rate={}", row.point.shear_rate),
            Axis::VolumeFraction => String::new(),
        };
        lines.push(format!(
            "{} {}{rate} phi={:.3} {relative} eta={:.3} +- {:.3} \
             eta_solvent={:.3} +- {:.3} colloids={} kT={:.3}",
            figure.stem,
            figure.curves[row.curve].key,
            s.phi,
            s.viscosity.value,
            s.viscosity.standard_error,
            r.viscosity.value,
            r.viscosity.standard_error,
            s.colloids,
            s.kt,
        ));
    }
    for (c, curve) in figure.curves.iter().enumerate() {
        let mut seen: Vec<StatePoint> = Vec::new();
        for row in rows.iter().filter(|r| r.curve == c) {
            let reference = row.point.solvent();
            if seen.contains(&reference) {
                continue;
            }
            seen.push(reference);
            let solvent = &row.solvent;
            lines.push(format!(
                "{} {} solvent shear_rate={} eta={:.4} +- {:.4} kT={:.3}",
                figure.stem,
                curve.key,
                row.point.shear_rate,
                solvent.viscosity.value,
                solvent.viscosity.standard_error,
                solvent.kt,
            ));
        }
        if figure.fit {
            lines.extend(fits(
                figure.stem,
                &curve.key,
                rows.iter().filter(|r| r.curve == c),
            ));
        }
    }
    lines
}

/// The Krieger-Dougherty fits of one curve's rows, at `[eta] = 2` and with both free.
fn fits<'a>(stem: &str, key: &str, rows: impl Iterator<Item = &'a Row>) -> Vec<String> {
    let points: Vec<ViscosityPoint> = rows
        .filter_map(|r| {
            Some(ViscosityPoint::new(
                r.suspension.phi,
                *r.relative.as_ref().ok()?,
            ))
        })
        .collect();
    let intrinsic = rheology::intrinsic_viscosity::<D2>();
    let fixed = match rheology::fit_max_packing(&points, intrinsic) {
        Ok(fit) => format!(
            "{stem} {key} fit [eta]=2: phi_m={:.3} +- {:.3} chi2/dof={:.2}",
            fit.max_packing.value,
            fit.max_packing.standard_error,
            fit.reduced_chi_square()
        ),
        Err(e) => format!("{stem} {key} fit [eta]=2: no fit ({e})"),
    };
    let free = match rheology::fit_krieger_dougherty(&points) {
        Ok(fit) => format!(
            "{stem} {key} fit free: phi_m={:.3} +- {:.3} [eta]={:.3} +- {:.3} chi2/dof={:.2}",
            fit.max_packing.value,
            fit.max_packing.standard_error,
            fit.intrinsic_viscosity.value,
            fit.intrinsic_viscosity.standard_error,
            fit.reduced_chi_square()
        ),
        Err(e) => format!("{stem} {key} fit free: no fit ({e})"),
    };
    vec![fixed, free]
}

/// The CSV header.
const HEADER: [&str; 13] = [
    "curve",
    "x",
    "shear_rate",
    "phi",
    "colloids",
    "eta",
    "eta_err",
    "eta_solvent",
    "eta_solvent_err",
    "eta_r",
    "eta_r_err",
    "kT",
    "kT_solvent",
];

/// Writes `STEM.csv` and `STEM.png` into the output folder; returns their paths.
pub fn write(
    figure: &ViscosityFigure,
    rows: &[Row],
    output: &OutputArgs,
) -> Result<(PathBuf, PathBuf), String> {
    let csv = output.path(&format!("{}.csv", figure.stem))?;
    let table: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let (s, v) = (&r.suspension, &r.solvent);
            let e = r.relative.as_ref().map_or(
                Measured {
                    value: f64::NAN,
                    standard_error: f64::NAN,
                },
                |e| *e,
            );
            let mut row = vec![figure.curves[r.curve].key.clone()];
            row.extend(
                [
                    r.x(figure.axis),
                    r.point.shear_rate,
                    s.phi,
                    s.colloids as f64,
                    s.viscosity.value,
                    s.viscosity.standard_error,
                    v.viscosity.value,
                    v.viscosity.standard_error,
                    e.value,
                    e.standard_error,
                    s.kt,
                    v.kt,
                ]
                .map(cell),
            );
            row
        })
        .collect();
    let header: Vec<String> = HEADER.iter().map(|h| h.to_string()).collect();
    write_rows(&csv, &header, &table)?;
    let png = output.path(&format!("{}.png", figure.stem))?;
    plot(figure, rows).draw(&png)?;
    Ok((csv, png))
}

/// The plot: each curve's points with error bars, and the theory lines.
fn plot(figure: &ViscosityFigure, rows: &[Row]) -> Figure {
    let mut series: Vec<Series> = figure
        .curves
        .iter()
        .enumerate()
        .map(|(c, curve)| {
            let mine: Vec<(f64, Measured)> = rows
                .iter()
                .filter(|r| r.curve == c)
                .filter_map(|r| r.plotted(figure.axis))
                .collect();
            Series {
                label: curve.label.clone(),
                points: mine.iter().map(|&(x, e)| (x, e.value)).collect(),
                line: false,
                dashed: false,
                markers: false,
                y_errors: mine.iter().map(|(_, e)| e.standard_error).collect(),
            }
        })
        .collect();
    let plotted: Vec<(f64, Measured)> =
        rows.iter().filter_map(|r| r.plotted(figure.axis)).collect();
    // The data's x extent (0.1 to 1 when no point has an eta_r).
    let x_max = plotted.iter().map(|p| p.0).reduce(f64::max).unwrap_or(1.0);
    let x_min = plotted.iter().map(|p| p.0).reduce(f64::min).unwrap_or(0.1);
    let low = plotted
        .iter()
        .map(|(_, e)| e.value - e.standard_error)
        .fold(1.0, f64::min);
    let high = plotted
        .iter()
        .map(|(_, e)| e.value + e.standard_error)
        .fold(1.0, f64::max);
    // The theory lines as far as they stay below twice the data's top (at least 4).
    let ceiling = (2.0 * high).max(4.0);
    let x_range = match figure.axis {
        Axis::VolumeFraction => 0.0..((x_max * 10.0).floor() + 1.0) / 10.0,
        Axis::ShearRate => x_min / 1.5..x_max * 1.5,
    };
    let mut top = high;
    for &theory in &figure.theory {
        let points: Vec<(f64, f64)> = (0..=200)
            .map(|k| x_range.end * k as f64 / 200.0)
            .map_while(|phi| {
                theory
                    .value(phi)
                    .filter(|&y| y <= ceiling)
                    .map(|y| (phi, y))
            })
            .collect();
        top = points.iter().map(|p| p.1).fold(top, f64::max);
        series.push(Series {
            label: theory.label(),
            points,
            line: true,
            dashed: true,
            markers: false,
            y_errors: Vec::new(),
        });
    }
    let margin = 0.08 * (top - low);
    let (x_label, log_x) = match figure.axis {
        Axis::VolumeFraction => ("volume fraction phi (eq 23)", false),
        Axis::ShearRate => ("shear rate", true),
    };
    Figure {
        title: figure.title.clone(),
        size: (800, 560),
        panels: vec![Panel {
            x_label: x_label.to_string(),
            y_label: "relative viscosity eta / eta_solvent".to_string(),
            x_range,
            y_range: (low - margin)..(top + margin),
            log_x,
            // Away from the data: rising with phi, falling with the shear rate.
            legend_position: match figure.axis {
                Axis::VolumeFraction => SeriesLabelPosition::UpperLeft,
                Axis::ShearRate => SeriesLabelPosition::UpperRight,
            },
            series,
        }],
    }
}

/// Measures, prints and writes `figure`.
pub fn run(figure: &ViscosityFigure, args: &FigureArgs) -> Result<(), String> {
    let rows = measure(figure, args)?;
    for line in summary(figure, &rows) {
        println!("{line}");
    }
    let (csv, png) = write(figure, &rows, &args.output)?;
    println!("wrote {} and {}", csv.display(), png.display());
    Ok(())
}

/// The options of a viscosity figure from the command line, the help headed by `about`.
pub fn parse(about: &'static str) -> FigureArgs {
    use clap::{Args, FromArgMatches};
    let command = FigureArgs::augment_args(clap::Command::new(env!("CARGO_PKG_NAME"))).about(about);
    FigureArgs::from_arg_matches(&command.get_matches()).unwrap_or_else(|e| e.exit())
}

/// The `main` of a viscosity figure: parses its options ([`parse`]), builds the figure of
/// those options and runs it ([`run`]).
pub fn main(about: &'static str, figure: impl Fn(&FigureArgs) -> ViscosityFigure) -> ExitCode {
    let args = parse(about);
    exit(run(&figure(&args), &args))
}
