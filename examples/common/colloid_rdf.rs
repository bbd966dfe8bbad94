//! The colloid RDF sweep of figures 9, 13 and 16: the radial distribution function of the
//! solvent around the centres of the paper's 2D colloids (the colloid's exclusion zone) at
//! several state points, written as one CSV and one PNG.
//!
//! Every state point is the paper's section 5 suspension: box 20 x 20, the solvent of
//! `rdf_sweep.rs` (`sigma = 3`, `s = 1/2`, `a` from eq 30 at water's compressibility, `rc = 1`,
//! velocity Verlet), and discs of `p` constituents (a centre site and `p - 1` on a circle of
//! radius `0.25 d_bar`, figure 8) tied by the paper's springs `H = 3000` with the paper's
//! coupling (eqs 18-22). The colloids make up a volume fraction `phi = 0.05` (eq 23; 45 discs of
//! 4 at n = 9), dilute enough that each is surrounded by solvent, placed at random at least a
//! diameter plus one solvent spacing apart; the solvent starts at random positions. Every
//! centre is a reference of the RDF, which pools them; the solvent is every particle of no
//! body.
//!
//! The schedule is that of `rdf_sweep.rs`: `dt = min(0.01, 0.34 / zeta)` by default (or the
//! figure's own), one sample every 0.2 time units, a particle-step budget per curve (equal for
//! every figure, so a figure of three curves takes about a minute and a half on two cores) after
//! a quarter of it, and at least 5 time units, for equilibration. `--full` uses the paper's
//! time step and `dq` of the figure, 20 000 equilibration and 300 000 sampled steps.
//!
//! Error bars: the sampled stretch is cut into 16 contiguous blocks, each with its own RDF;
//! the curve is their mean (exactly the RDF of all samples: every sample has the same
//! normalisation), and `g(q < 0.1)`, the exclusion radius (the first `q` where `g` reaches 1/2,
//! as in figures 5-7) and the measured temperature get the standard error of their 16 block
//! values.

use crate::common::plot::Series;
use crate::common::write_csv;
use crate::rdf_sweep::{
    self, BLOCKS, EDGE, FULL_EQUILIBRATION_STEPS, FULL_SAMPLED_STEPS, MIN_EQUILIBRATION_TIME,
    RunArgs, SAMPLE_INTERVAL_TIME, StatePoint,
};
use dpd::body::{BodyShape, Coupling, Suspension};
use dpd::observe::{ColloidPair, RadialDistribution, TimeSeries};
use dpd::prelude::*;
use indicatif::ProgressBar;

/// The volume fraction of every state point (eq 23).
pub const VOLUME_FRACTION: f64 = 0.05;
/// Default: particle-steps per curve (sampled part).
const DEFAULT_BUDGET: f64 = 4.0e7;
/// `g` at small `q` is the pooled `g` of the centre-solvent pairs closer than this.
pub const SMALL_Q: f64 = 0.1;

/// A state point: the solvent's and the colloid's constituents.
#[derive(Debug, Clone, Copy)]
pub struct ColloidPoint {
    pub solvent: StatePoint,
    pub constituents: usize,
}

/// One figure: its state points and how to name, step and bin their curves.
pub struct ColloidSweep {
    /// The file stem, e.g. `fig09_colloid_rdf_density`.
    pub file: &'static str,
    pub title: &'static str,
    pub points: Vec<ColloidPoint>,
    /// `(CSV column suffix, legend text)` of a point, e.g. `("n3", "n = 3")`.
    pub name: fn(&ColloidPoint) -> (String, String),
    /// The largest `q` sampled (DPD length units).
    pub q_max: f64,
    /// The bin width of the default run and of `--full` (the paper's).
    pub dq: (f64, f64),
    /// The paper's time step, used by `--full`.
    pub full_dt: f64,
}

/// The steps of a curve.
struct Schedule {
    dt: f64,
    equilibration: u64,
    sampled: u64,
    interval: u64,
}

impl Schedule {
    fn new(point: &ColloidPoint, sweep: &ColloidSweep, full: bool) -> Result<Self, Error> {
        let dt = if full {
            sweep.full_dt
        } else {
            rdf_sweep::default_time_step(&point.solvent)?
        };
        let interval = ((SAMPLE_INTERVAL_TIME / dt).round() as u64).max(1);
        let (equilibration, sampled) = if full {
            (FULL_EQUILIBRATION_STEPS, FULL_SAMPLED_STEPS)
        } else {
            let sampled = (DEFAULT_BUDGET / (point.solvent.density * EDGE * EDGE)) as u64;
            let equilibration = (sampled / 4).max((MIN_EQUILIBRATION_TIME / dt) as u64);
            (equilibration, sampled)
        };
        // Whole blocks of whole sampling intervals.
        let block = interval * BLOCKS as u64;
        Ok(Self {
            dt,
            equilibration,
            sampled: sampled.div_ceil(block) * block,
            interval,
        })
    }
}

/// What a curve measured.
struct Curve {
    point: ColloidPoint,
    repulsion: f64,
    dt: f64,
    colloids: usize,
    phi: f64,
    sampled_steps: u64,
    q: Vec<f64>,
    g: Vec<f64>,
    temperature: TimeSeries,
    /// Per block: `g(q < SMALL_Q)` and the exclusion radius.
    small_q: TimeSeries,
    radius: TimeSeries,
}

/// The pooled `g` of the bins below `q_small`: the shell-weighted mean of their `g`.
fn pooled(rdf: &RadialDistribution<D2>, q_small: f64) -> Result<f64, Error> {
    let dq = rdf.bin_width();
    let (mut weighted, mut total) = (0.0, 0.0);
    for (k, g) in rdf.g()?.into_iter().enumerate() {
        let inner = k as f64 * dq;
        if inner + dq > q_small + 1e-9 {
            break;
        }
        let shell = D2::shell_volume(inner, inner + dq);
        weighted += g * shell;
        total += shell;
    }
    Ok(weighted / total)
}

fn run_curve(
    point: ColloidPoint,
    schedule: &Schedule,
    sweep: &ColloidSweep,
    args: &RunArgs,
    seed: u64,
    bar: &ProgressBar,
) -> Result<Curve, Error> {
    let periodic_box = PeriodicBox::<D2>::cubic(EDGE)?;
    let n = point.solvent.density;
    let suspension = Suspension::builder(
        periodic_box,
        BodyShape::<D2>::paper_disc(point.constituents, n)?,
        n,
    )
    .volume_fraction(VOLUME_FRACTION)
    .cutoff(point.solvent.rc)
    .temperature(point.solvent.kt)
    .seed(seed)
    .build()?;
    let (builder, repulsion) = rdf_sweep::solvent_builder(periodic_box, &point.solvent)?;
    let builder = builder
        .particles(suspension.particles)
        .bodies(suspension.bodies)
        // The paper's model, eqs 20-21 (the library's default is the reaction coupling).
        .coupling(Coupling::Paper)
        .time_step(schedule.dt)
        .seed(seed);
    let mut sim = match args.threads {
        Some(threads) => builder.threads(threads),
        None => builder,
    }
    .build()?;
    let dq = if args.full { sweep.dq.1 } else { sweep.dq.0 };
    let block_rdf = RadialDistribution::new(&periodic_box, sweep.q_max, dq)?
        .around_colloids(ColloidPair::CentreSolvent);
    let mut remaining = schedule.equilibration;
    while remaining > 0 {
        let chunk = remaining.min(schedule.interval.max(100));
        sim.run(chunk)?;
        bar.inc(chunk);
        remaining -= chunk;
    }
    let samples_per_block = schedule.sampled / schedule.interval / BLOCKS as u64;
    let mut g_sum = vec![0.0; block_rdf.bin_count()];
    let (mut temperature, mut small_q, mut radius) =
        (TimeSeries::new(), TimeSeries::new(), TimeSeries::new());
    let q = block_rdf.q();
    let mut rdf = block_rdf;
    for _ in 0..BLOCKS {
        rdf.clear();
        for _ in 0..samples_per_block {
            sim.run(schedule.interval)?;
            bar.inc(schedule.interval);
            rdf.sample(&sim)?;
            temperature.push(sim.kinetic_temperature());
        }
        let g = rdf.g()?;
        small_q.push(pooled(&rdf, SMALL_Q)?);
        radius.push(rdf_sweep::exclusion_radius(&q, &g));
        g_sum.iter_mut().zip(&g).for_each(|(s, g)| *s += g);
    }
    Ok(Curve {
        point,
        repulsion,
        dt: schedule.dt,
        colloids: suspension.colloids,
        phi: suspension.volume_fraction,
        sampled_steps: schedule.sampled,
        g: g_sum.iter().map(|s| s / BLOCKS as f64).collect(),
        q,
        temperature,
        small_q,
        radius,
    })
}

impl Curve {
    fn summary(&self) -> Result<(String, Vec<f64>), Error> {
        let (kt, kt_error) = rdf_sweep::block_estimate(&self.temperature)?;
        let (g0, g0_error) = rdf_sweep::block_estimate(&self.small_q)?;
        let (r, r_error) = rdf_sweep::block_estimate(&self.radius)?;
        // The pooled curve's own radius (the blocks' mean is close to it, but not the same).
        let r_curve = rdf_sweep::exclusion_radius(&self.q, &self.g);
        let (q_peak, g_peak) = rdf_sweep::first_peak(&self.q, &self.g, 1.5 * self.point.solvent.rc);
        let p = self.point.solvent;
        let line = format!(
            "curve n={} constituents={} kT={} rc={} a={:.4} dt={:.5} colloids={} phi={:.4} \
             sampled_steps={} measured kT={kt:.4}+-{kt_error:.4} \
             g_at_{SMALL_Q}={g0:.3}+-{g0_error:.3} exclusion_radius={r_curve:.3} \
             (blocks {r:.3}+-{r_error:.3}) first peak g={g_peak:.3} at q={q_peak:.3}",
            p.density,
            self.point.constituents,
            p.kt,
            p.rc,
            self.repulsion,
            self.dt,
            self.colloids,
            self.phi,
            self.sampled_steps,
        );
        let row = vec![
            p.density,
            self.point.constituents as f64,
            p.kt,
            p.rc,
            self.repulsion,
            self.dt,
            self.colloids as f64,
            self.phi,
            self.sampled_steps as f64,
            kt,
            kt_error,
            g0,
            g0_error,
            r_curve,
            r,
            r_error,
            q_peak,
            g_peak,
        ];
        Ok((line, row))
    }
}

/// The header of the per-curve summary CSV.
const SUMMARY_HEADER: [&str; 18] = [
    "n",
    "constituents",
    "kT",
    "rc",
    "a",
    "dt",
    "colloids",
    "phi",
    "sampled_steps",
    "kT_measured",
    "kT_error",
    "g_small_q",
    "g_small_q_error",
    "exclusion_radius",
    "exclusion_radius_blocks",
    "exclusion_radius_error",
    "q_first_peak",
    "g_first_peak",
];

/// Runs every curve of `sweep`, prints one summary line each, and writes `FILE.csv` (header
/// `q,g_<name>,...`), `FILE_summary.csv` and `FILE.png` into the output folder.
pub fn run(sweep: &ColloidSweep, args: &RunArgs) -> Result<(), String> {
    let csv_path = args.output.path(&format!("{}.csv", sweep.file))?;
    let summary_path = args.output.path(&format!("{}_summary.csv", sweep.file))?;
    let png_path = args.output.path(&format!("{}.png", sweep.file))?;
    let schedules = sweep
        .points
        .iter()
        .map(|p| Schedule::new(p, sweep, args.full))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let total: u64 = schedules.iter().map(|s| s.equilibration + s.sampled).sum();
    let bar = rdf_sweep::progress_bar(total)?;
    let mut header = vec!["q".to_string()];
    let mut columns = Vec::new();
    let mut series = Vec::new();
    let mut summary_rows = Vec::new();
    for (index, (point, schedule)) in sweep.points.iter().zip(&schedules).enumerate() {
        let (column, legend) = (sweep.name)(point);
        bar.set_message(legend.clone());
        let seed = args.seed + index as u64;
        let curve = run_curve(*point, schedule, sweep, args, seed, &bar)
            .map_err(|e| format!("{legend}: {e}"))?;
        let (line, row) = curve.summary().map_err(|e| e.to_string())?;
        rdf_sweep::say(&bar, &line);
        summary_rows.push(row);
        if columns.is_empty() {
            columns.push(curve.q.clone());
        }
        header.push(format!("g_{column}"));
        series.push(Series {
            label: legend,
            points: curve
                .q
                .iter()
                .copied()
                .zip(curve.g.iter().copied())
                .collect(),
            line: true,
            dashed: false,
            markers: false,
        });
        columns.push(curve.g);
    }
    bar.finish_and_clear();
    write_csv(&csv_path, &header, &columns)?;
    let summary_columns: Vec<Vec<f64>> = (0..SUMMARY_HEADER.len())
        .map(|k| summary_rows.iter().map(|row| row[k]).collect())
        .collect();
    write_csv(
        &summary_path,
        &SUMMARY_HEADER.map(String::from),
        &summary_columns,
    )?;
    rdf_sweep::draw_rdf(sweep.title, sweep.q_max, series, &png_path)?;
    println!(
        "wrote {}, {} and {}",
        csv_path.display(),
        summary_path.display(),
        png_path.display()
    );
    Ok(())
}
