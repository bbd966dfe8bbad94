//! The RDF sweep of figures 5-7: the paper's 2D solvent at several state points, one radial
//! distribution function each, written as one CSV and one PNG. Its driver ([`run`]) also runs
//! the colloid sweep of figures 9, 13 and 16 (`colloid_rdf.rs`): a sweep's points say how
//! their curves run and what they report ([`Point`], [`Curve`]).
//!
//! Every state point is the paper's section 5 solvent: box 20 x 20, `sigma = 3`,
//! `w_D = (1 - r/rc)^(1/2)`, `m = 1`, plain velocity Verlet, and the repulsion `a` of eq 30
//! ([`params::WATER_COMPRESSIBILITY`]) at that point's `n`, `rc` and `kT`, so that every fluid
//! has water's compressibility. It starts from random positions, equilibrates, then samples
//! `g(q)` (eq 39) and the kinetic temperature at fixed time intervals.
//!
//! Default run (about a minute per figure on two cores): `dt = min(0.01, 0.34 / zeta)`, where
//! `zeta = n gamma [w_D]_R / (2 m)` is the kinetic-theory friction rate of a particle (the
//! friction that limits the step; 0.34 is `zeta dt` of the reference solvent `n = 9, rc = 1,
//! kT = 1` at `dt = 0.01`, whose temperature is then within 0.3% of `kT`), a particle-step
//! budget per curve, and a coarser `dq` than the paper's. `--full` uses the paper's `dt =
//! 0.001` and `dq`, 20 000 equilibration steps and 300 000 sampled steps per curve (the
//! length of the paper's runs, section 5).

use crate::plot::{Figure, Panel, Series};
use crate::{OutputArgs, write_csv};
use dpd::observe::{RadialDistribution, TimeSeries, exclusion_radius, first_peak};
use dpd::params;
use dpd::prelude::*;
use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::SeriesLabelPosition;
use std::path::Path;
use std::process::ExitCode;

/// Box edge, noise amplitude and dissipative weight exponent of the paper's solvent.
pub const EDGE: f64 = 20.0;
pub const SIGMA: f64 = 3.0;
pub const S: f64 = 0.5;
/// The largest default time step, and the largest `zeta dt` (see the module docs).
const MAX_TIME_STEP: f64 = 0.01;
const MAX_FRICTION_STEP: f64 = 0.34;
/// Default: particle-steps per curve (sampled part), in units of the reference solvent's cost
/// per particle; equilibration is a quarter of that, and at least this much time.
const DEFAULT_BUDGET: f64 = 1.5e7;
pub const MIN_EQUILIBRATION_TIME: f64 = 5.0;
/// `--full`: the steps of each curve (the time step is the figure's, [`Sweep::full_dt`]).
pub const FULL_EQUILIBRATION_STEPS: u64 = 20_000;
pub const FULL_SAMPLED_STEPS: u64 = 300_000;
/// Time between two samples (DPD time units): several velocity relaxation times (`1 / zeta`
/// is 0.03 at `n = 9`), so that successive samples differ. The structure decorrelates more
/// slowly still; the block error of [`Curve::estimate`] allows for that.
pub const SAMPLE_INTERVAL_TIME: f64 = 0.2;
/// `g` at small `q` is the pooled `g` of the pairs closer than this (DPD length units).
const SMALL_Q: f64 = 0.05;
/// Batches of the error of a time average (`TimeSeries::batch_means`).
pub const BLOCKS: usize = 16;

/// The options of the simulated figures.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub output: OutputArgs,
    /// The paper's statistics: dt = 0.001, its dq, 300 000 sampled steps per curve (long).
    #[arg(long)]
    pub full: bool,
    /// Seed of the initial state and of the noise (each curve adds its index).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threads (default: all cores, or RAYON_NUM_THREADS).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// A state point: number density `n` (per unit area), cutoff `rc`, temperature `kT`.
#[derive(Debug, Clone, Copy)]
pub struct StatePoint {
    pub density: f64,
    pub rc: f64,
    pub kt: f64,
}

/// One figure: its state points (a [`StatePoint`] of the solvent, or a point of the colloid
/// sweep) and how to name, step and bin their curves.
pub struct Sweep<P> {
    /// The file stem, e.g. `fig05_rdf_density`.
    pub file: &'static str,
    pub title: &'static str,
    pub points: Vec<P>,
    /// The parameter that varies, as `(CSV column suffix, legend text)`, e.g.
    /// `("n3", "n = 3")`.
    pub name: fn(&P) -> (String, String),
    /// The largest `q` sampled (DPD length units).
    pub q_max: f64,
    /// The bin width of the default run and of `--full` (the paper's).
    pub dq: (f64, f64),
    /// The paper's time step, used by `--full`.
    pub full_dt: f64,
}

impl<P> Sweep<P> {
    /// The bin width of the run.
    pub fn bin_width(&self, args: &RunArgs) -> f64 {
        if args.full { self.dq.1 } else { self.dq.0 }
    }
}

/// A state point of a sweep: how its curve is stepped, run and summarised.
pub trait Point: Copy + Sized {
    type Curve: Curve;
    /// The header of the summary CSV: a name for each value of [`Curve::summary`]'s row.
    const SUMMARY_HEADER: &'static [&'static str];
    fn schedule(&self, sweep: &Sweep<Self>, full: bool) -> Result<Schedule, Error>;
    fn run_curve(&self, run: &CurveRun<Self>) -> Result<Self::Curve, Error>;
}

/// A curve being run: its sweep, options, schedule and seed, and the progress bar.
pub struct CurveRun<'a, P> {
    pub sweep: &'a Sweep<P>,
    pub args: &'a RunArgs,
    pub schedule: &'a Schedule,
    pub seed: u64,
    pub bar: &'a ProgressBar,
}

impl<P> CurveRun<'_, P> {
    /// Builds the simulation of `builder` at the schedule's time step, the curve's seed and the
    /// threads of `--threads`.
    pub fn build(
        &self,
        builder: SimulationBuilder<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>,
    ) -> Result<Solvent, Error> {
        let builder = builder.time_step(self.schedule.dt).seed(self.seed);
        match self.args.threads {
            Some(threads) => builder.threads(threads),
            None => builder,
        }
        .build()
    }

    /// An empty RDF of the sweep's range and bin width (a solvent-solvent one).
    pub fn rdf(&self, periodic_box: &PeriodicBox<D2>) -> Result<RadialDistribution<D2>, Error> {
        RadialDistribution::new(
            periodic_box,
            self.sweep.q_max,
            self.sweep.bin_width(self.args),
        )
    }

    /// Runs the equilibration of `sim`.
    pub fn equilibrate(&self, sim: &mut Solvent) -> Result<(), Error> {
        let mut remaining = self.schedule.equilibration;
        while remaining > 0 {
            let chunk = remaining.min(self.schedule.interval.max(100));
            sim.run(chunk)?;
            self.bar.inc(chunk);
            remaining -= chunk;
        }
        Ok(())
    }

    /// Runs `sim` on to the next sample.
    pub fn to_next_sample(&self, sim: &mut Solvent) -> Result<(), Error> {
        sim.run(self.schedule.interval)?;
        self.bar.inc(self.schedule.interval);
        Ok(())
    }
}

/// What a sweep's curve measured: its RDF, and its summary as a printed line and a CSV row.
pub trait Curve {
    fn q(&self) -> &[f64];
    fn g(&self) -> &[f64];
    fn summary(&self, legend: &str) -> Result<(String, Vec<f64>), Error>;
}

/// The simulation of every sweep: the paper's solvent (and bodies, for the colloids).
pub type Solvent = DpdSimulation<D2>;

/// What a curve of the solvent measured.
pub struct SolventCurve {
    point: StatePoint,
    repulsion: f64,
    dt: f64,
    sampled_steps: u64,
    q: Vec<f64>,
    g: Vec<f64>,
    temperature: TimeSeries,
    small_q: TimeSeries,
}

/// The steps of a curve: equilibration, sampled, between samples.
pub struct Schedule {
    pub dt: f64,
    pub equilibration: u64,
    pub sampled: u64,
    pub interval: u64,
}

impl Schedule {
    /// The schedule of a curve of `solvent`: `--full` (`full`) at the paper's `full_dt` and
    /// [`FULL_SAMPLED_STEPS`], the default at [`default_time_step`] and `default_sampled` steps
    /// after a quarter of them (and at least [`MIN_EQUILIBRATION_TIME`]) of equilibration. The
    /// sampled steps are whole multiples of `samples_per_block` sampling intervals.
    pub fn new(
        solvent: &StatePoint,
        full_dt: f64,
        full: bool,
        default_sampled: u64,
        samples_per_block: u64,
    ) -> Result<Self, Error> {
        let dt = if full {
            full_dt
        } else {
            default_time_step(solvent)?
        };
        let interval = ((SAMPLE_INTERVAL_TIME / dt).round() as u64).max(1);
        let (equilibration, sampled) = if full {
            (FULL_EQUILIBRATION_STEPS, FULL_SAMPLED_STEPS)
        } else {
            let equilibration = (default_sampled / 4).max((MIN_EQUILIBRATION_TIME / dt) as u64);
            (equilibration, default_sampled)
        };
        let block = interval * samples_per_block;
        Ok(Self {
            dt,
            equilibration,
            sampled: sampled.div_ceil(block) * block,
            interval,
        })
    }
}

/// The default time step at `point`, `min(0.01, 0.34 / zeta)` (see the module docs).
pub fn default_time_step(point: &StatePoint) -> Result<f64, Error> {
    // zeta = kT / (m D) with the kinetic-theory D of the 2D fluid.
    let gamma = params::gamma_from_sigma(SIGMA, point.kt)?;
    let diffusivity =
        params::kinetic_diffusivity::<D2>(point.density, point.rc, point.kt, gamma, S)?;
    let zeta = point.kt / diffusivity;
    Ok(MAX_TIME_STEP.min(MAX_FRICTION_STEP / zeta))
}

/// The paper's solvent at `point` (section 5): `a` from eq 30 at water's compressibility, the
/// DPD thermostat with `sigma = 3`, `w_D = (1 - r/rc)^(1/2)`, velocity Verlet; returns the
/// builder (particles, bodies, time step and seed still to set) and `a`.
#[allow(clippy::type_complexity)]
pub fn solvent_builder(
    periodic_box: PeriodicBox<D2>,
    point: &StatePoint,
) -> Result<
    (
        SimulationBuilder<D2, SoftRepulsion, DpdThermostat<PowerLaw>, VelocityVerlet>,
        f64,
    ),
    Error,
> {
    let repulsion = params::repulsion_from_compressibility::<D2>(
        point.density,
        point.rc,
        point.kt,
        params::WATER_COMPRESSIBILITY,
    )?;
    let builder = Simulation::builder(periodic_box)
        .pair_force(SoftRepulsion::new(repulsion, point.rc)?)
        .thermostat(DpdThermostat::from_sigma_and_temperature(
            SIGMA,
            point.kt,
            point.rc,
            PowerLaw::new(S)?,
        )?)
        .integrator(VelocityVerlet::new());
    Ok((builder, repulsion))
}

/// The progress bar of the figures, of `total` steps.
pub fn progress_bar(total: u64) -> Result<ProgressBar, String> {
    Ok(ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent}% eta {eta}")
            .map_err(|e| e.to_string())?
            .progress_chars("=> "),
    ))
}

/// Prints `line` above the progress bar while it shows, plainly when it is hidden.
pub fn say(bar: &ProgressBar, line: &str) {
    if bar.is_hidden() {
        println!("{line}");
    } else {
        bar.println(line);
    }
}

/// Draws the RDF curves `series` (q up to `q_max`) into one panel at `path`.
pub fn draw_rdf(title: &str, q_max: f64, series: Vec<Series>, path: &Path) -> Result<(), String> {
    let g_max = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(1.0, f64::max);
    Figure {
        title: title.to_string(),
        size: (800, 560),
        panels: vec![Panel {
            x_label: "pair separation q (DPD length units)".to_string(),
            y_label: "radial distribution function g(q)".to_string(),
            x_range: 0.0..q_max,
            y_range: 0.0..(g_max * 1.1),
            log_x: false,
            legend_position: SeriesLabelPosition::LowerRight,
            series,
        }],
    }
    .draw(path)
}

impl Point for StatePoint {
    type Curve = SolventCurve;
    const SUMMARY_HEADER: &'static [&'static str] = &[
        "n",
        "rc",
        "kT",
        "a",
        "dt",
        "sampled_steps",
        "kT_measured",
        "kT_error",
        "g_small_q",
        "g_small_q_error",
        "q_g_reaches_half",
        "q_first_peak",
        "g_first_peak",
    ];

    fn schedule(&self, sweep: &Sweep<Self>, full: bool) -> Result<Schedule, Error> {
        // The pair work per particle grows as n rc^2; 9 is the reference solvent's.
        let particles = self.density * EDGE * EDGE;
        let cost = (self.density * self.rc * self.rc / 9.0).max(1.0);
        let sampled = (DEFAULT_BUDGET / (particles * cost)) as u64;
        // Whole sampling intervals only.
        Schedule::new(self, sweep.full_dt, full, sampled, 1)
    }

    /// Builds, equilibrates and samples one state point.
    fn run_curve(&self, run: &CurveRun<Self>) -> Result<SolventCurve, Error> {
        let (point, schedule, seed) = (*self, run.schedule, run.seed);
        let periodic_box = PeriodicBox::<D2>::cubic(EDGE)?;
        let (builder, repulsion) = solvent_builder(periodic_box, &point)?;
        let builder = builder.particles(ParticleSet::random_fluid(
            &periodic_box,
            point.density,
            point.kt,
            seed,
        )?);
        let mut sim = run.build(builder)?;
        let mut rdf = run.rdf(&periodic_box)?;
        // One bin [0, SMALL_Q), cleared every sample: a time series of g at small q, for its
        // error.
        let mut small = RadialDistribution::new(&periodic_box, SMALL_Q, SMALL_Q)?;
        run.equilibrate(&mut sim)?;
        let (mut temperature, mut small_q) = (TimeSeries::new(), TimeSeries::new());
        for _ in 0..schedule.sampled / schedule.interval {
            run.to_next_sample(&mut sim)?;
            rdf.sample(&sim)?;
            small.sample(&sim)?;
            small_q.push(small.g()?[0]);
            small.clear();
            temperature.push(sim.kinetic_temperature());
        }
        Ok(SolventCurve {
            point,
            repulsion,
            dt: schedule.dt,
            sampled_steps: schedule.sampled,
            q: rdf.q(),
            g: rdf.g()?,
            temperature,
            small_q,
        })
    }
}

impl SolventCurve {
    /// The exclusion radius ([`exclusion_radius`]) and the first maximum `(q, g)` (the
    /// largest `g` below `1.5 rc`, where the first shell of neighbors lies).
    fn landmarks(&self) -> (f64, (f64, f64)) {
        (
            exclusion_radius(&self.q, &self.g).unwrap_or(f64::NAN),
            first_peak(&self.q, &self.g, 1.5 * self.point.rc).unwrap_or((f64::NAN, f64::NAN)),
        )
    }
}

impl Curve for SolventCurve {
    fn q(&self) -> &[f64] {
        &self.q
    }

    fn g(&self) -> &[f64] {
        &self.g
    }

    fn summary(&self, legend: &str) -> Result<(String, Vec<f64>), Error> {
        let (kt, g0) = (
            self.temperature.batch_means(BLOCKS)?,
            self.small_q.batch_means(BLOCKS)?,
        );
        let (half, (q_peak, g_peak)) = self.landmarks();
        let p = self.point;
        let line = format!(
            "{legend}: n={} rc={} kT={} a={:.4} dt={:.5} sampled_steps={} \
             measured kT={kt:.4} g(q<{SMALL_Q})={g0:.3} \
             q(g=1/2)={half:.3} (= {:.3} rc) first peak g={g_peak:.3} at q={q_peak:.3}",
            p.density,
            p.rc,
            p.kt,
            self.repulsion,
            self.dt,
            self.sampled_steps,
            half / p.rc,
        );
        let row = vec![
            p.density,
            p.rc,
            p.kt,
            self.repulsion,
            self.dt,
            self.sampled_steps as f64,
            kt.value,
            kt.standard_error,
            g0.value,
            g0.standard_error,
            half,
            q_peak,
            g_peak,
        ];
        Ok((line, row))
    }
}

/// Runs every curve of `sweep`, prints one summary line each, and writes `FILE.csv` (header
/// `q,g_<name>,...`), `FILE_summary.csv` and `FILE.png` into the output folder.
pub fn run<P: Point>(sweep: &Sweep<P>, args: &RunArgs) -> Result<(), String> {
    let csv_path = args.output.path(&format!("{}.csv", sweep.file))?;
    let summary_path = args.output.path(&format!("{}_summary.csv", sweep.file))?;
    let png_path = args.output.path(&format!("{}.png", sweep.file))?;
    let schedules = sweep
        .points
        .iter()
        .map(|p| p.schedule(sweep, args.full))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let total: u64 = schedules.iter().map(|s| s.equilibration + s.sampled).sum();
    let bar = progress_bar(total)?;
    let mut header = vec!["q".to_string()];
    let mut columns = Vec::new();
    let mut series = Vec::new();
    let mut summary_rows = Vec::new();
    for (index, (point, schedule)) in sweep.points.iter().zip(&schedules).enumerate() {
        let (column, legend) = (sweep.name)(point);
        bar.set_message(legend.clone());
        let seed = args.seed + index as u64;
        let run = CurveRun {
            sweep,
            args,
            schedule,
            seed,
            bar: &bar,
        };
        let curve = point
            .run_curve(&run)
            .map_err(|e| format!("{legend}: {e}"))?;
        let (line, row) = curve.summary(&legend).map_err(|e| e.to_string())?;
        say(&bar, &line);
        summary_rows.push(row);
        if columns.is_empty() {
            columns.push(curve.q().to_vec());
        }
        header.push(format!("g_{column}"));
        series.push(Series {
            label: legend,
            points: curve
                .q()
                .iter()
                .copied()
                .zip(curve.g().iter().copied())
                .collect(),
            line: true,
            dashed: false,
            markers: false,
            y_errors: Vec::new(),
        });
        columns.push(curve.g().to_vec());
    }
    bar.finish_and_clear();
    write_csv(&csv_path, &header, &columns)?;
    let summary_columns: Vec<Vec<f64>> = (0..P::SUMMARY_HEADER.len())
        .map(|k| summary_rows.iter().map(|row| row[k]).collect())
        .collect();
    write_csv(
        &summary_path,
        &P::SUMMARY_HEADER
            .iter()
            .map(|h| h.to_string())
            .collect::<Vec<_>>(),
        &summary_columns,
    )?;
    draw_rdf(sweep.title, sweep.q_max, series, &png_path)?;
    println!(
        "wrote {}, {} and {}",
        csv_path.display(),
        summary_path.display(),
        png_path.display()
    );
    Ok(())
}

/// The `main` of a sweep figure: parses its options ([`RunArgs`], the help headed by
/// `about`), runs `sweep` ([`run`]) and exits by the examples' convention.
pub fn main<P: Point>(about: &'static str, sweep: &Sweep<P>) -> ExitCode {
    use clap::{Args, FromArgMatches};
    let command = RunArgs::augment_args(clap::Command::new(env!("CARGO_PKG_NAME"))).about(about);
    let args = RunArgs::from_arg_matches(&command.get_matches()).unwrap_or_else(|e| e.exit());
    crate::exit(run(sweep, &args))
}
