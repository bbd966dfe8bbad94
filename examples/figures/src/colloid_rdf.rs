//! The colloid RDF sweep of figures 9, 13 and 16: the radial distribution function of the
//! solvent around the centres of the paper's 2D colloids (the colloid's exclusion zone) at
//! several state points, written as one CSV and one PNG by the driver of `rdf_sweep.rs` (this
//! file is the colloid point's [`rdf_sweep::Point`]).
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

use crate::rdf_sweep::{self, BLOCKS, CurveRun, EDGE, Schedule, StatePoint, Sweep};
use dpd::body::{BodyShape, Coupling, Suspension};
use dpd::observe::{ColloidPair, RadialDistribution, TimeSeries, exclusion_radius, first_peak};
use dpd::prelude::*;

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

impl ColloidPoint {
    /// The point of the figures: discs of `constituents` in the solvent of density `density`
    /// and temperature `kt`, with `rc = 1`.
    pub fn new(density: f64, kt: f64, constituents: usize) -> Self {
        Self {
            solvent: StatePoint {
                density,
                rc: 1.0,
                kt,
            },
            constituents,
        }
    }
}

/// What a curve measured.
pub struct ColloidCurve {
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

impl rdf_sweep::Point for ColloidPoint {
    type Curve = ColloidCurve;
    const SUMMARY_HEADER: &'static [&'static str] = &[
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

    fn schedule(&self, sweep: &Sweep<Self>, full: bool) -> Result<Schedule, Error> {
        let sampled = (DEFAULT_BUDGET / (self.solvent.density * EDGE * EDGE)) as u64;
        // Whole blocks of whole sampling intervals.
        Schedule::new(&self.solvent, sweep.full_dt, full, sampled, BLOCKS as u64)
    }

    fn run_curve(&self, run: &CurveRun<Self>) -> Result<ColloidCurve, Error> {
        let (point, schedule, seed) = (*self, run.schedule, run.seed);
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
            .coupling(Coupling::Paper);
        let mut sim = run.build(builder)?;
        let block_rdf = run
            .rdf(&periodic_box)?
            .around_colloids(ColloidPair::CentreSolvent);
        run.equilibrate(&mut sim)?;
        let samples_per_block = schedule.sampled / schedule.interval / BLOCKS as u64;
        let mut g_sum = vec![0.0; block_rdf.bin_count()];
        let (mut temperature, mut small_q, mut radius) =
            (TimeSeries::new(), TimeSeries::new(), TimeSeries::new());
        let q = block_rdf.q();
        let mut rdf = block_rdf;
        for _ in 0..BLOCKS {
            rdf.clear();
            for _ in 0..samples_per_block {
                run.to_next_sample(&mut sim)?;
                rdf.sample(&sim)?;
                temperature.push(sim.kinetic_temperature());
            }
            let g = rdf.g()?;
            small_q.push(pooled(&rdf, SMALL_Q)?);
            radius.push(exclusion_radius(&q, &g).unwrap_or(f64::NAN));
            g_sum.iter_mut().zip(&g).for_each(|(s, g)| *s += g);
        }
        Ok(ColloidCurve {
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
}

impl rdf_sweep::Curve for ColloidCurve {
    fn q(&self) -> &[f64] {
        &self.q
    }

    fn g(&self) -> &[f64] {
        &self.g
    }

    /// The line names the curve by its state point, not by the legend.
    fn summary(&self, _legend: &str) -> Result<(String, Vec<f64>), Error> {
        let (kt, g0, r) = (
            self.temperature.batch_means(BLOCKS)?,
            self.small_q.batch_means(BLOCKS)?,
            self.radius.batch_means(BLOCKS)?,
        );
        // The pooled curve's own radius (the blocks' mean is close to it, but not the same).
        let r_curve = exclusion_radius(&self.q, &self.g).unwrap_or(f64::NAN);
        let (q_peak, g_peak) = first_peak(&self.q, &self.g, 1.5 * self.point.solvent.rc)
            .unwrap_or((f64::NAN, f64::NAN));
        let p = self.point.solvent;
        let line = format!(
            "curve n={} constituents={} kT={} rc={} a={:.4} dt={:.5} colloids={} phi={:.4} \
             sampled_steps={} measured kT={kt:.4} \
             g_at_{SMALL_Q}={g0:.3} exclusion_radius={r_curve:.3} \
             (blocks {r:.3}) first peak g={g_peak:.3} at q={q_peak:.3}",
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
            kt.value,
            kt.standard_error,
            g0.value,
            g0.standard_error,
            r_curve,
            r.value,
            r.standard_error,
            q_peak,
            g_peak,
        ];
        Ok((line, row))
    }
}
