//! The radial distribution function `g(q)` of eq 39, averaged over samples.

use crate::boundary::PeriodicBox;
use crate::error::{Error, positive};
use crate::neighbor::CellList;
use crate::simulation::{Part, SummedObservable, View, sample_view};
use crate::space::Space;
use std::io::Write;

/// The pairs of a colloid RDF ([`RadialDistribution::around_colloids`]).
///
/// A colloid is represented by its centre (the body's centre of mass,
/// [`Bodies::positions`](crate::body::Bodies::positions)); the *solvent* is every particle that
/// belongs to no body, so a colloid's own constituents, and every other colloid's, are never
/// counted as its neighbors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColloidPair {
    /// Solvent particles around colloid centres: the colloid's exclusion zone (the paper's
    /// figures 9, 13 and 16). `N_A` is the number of colloids, `N_B` of solvent particles.
    CentreSolvent,
    /// Colloid centres around colloid centres (`N_A = N_B` = the number of colloids).
    CentreCentre,
}

impl ColloidPair {
    /// The name in the CSV comment line: `centre-solvent` or `centre-centre`.
    pub fn name(self) -> &'static str {
        match self {
            ColloidPair::CentreSolvent => "centre-solvent",
            ColloidPair::CentreCentre => "centre-centre",
        }
    }
}

/// What a [`RadialDistribution`] counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Selection {
    All,
    Species(u32, u32),
    Colloids(ColloidPair),
}

/// The radial distribution function `g(q)` (eq 39), time-averaged over samples, for all
/// particles or for one pair of species.
///
/// Distances `q` are in DPD length units; `g` is dimensionless. Bin `k` covers
/// `[k dq, (k + 1) dq)` and is reported at its centre `(k + 1/2) dq`. With `h_k` the number of
/// ordered (reference, partner) pairs in bin `k`, summed over the samples,
///
/// `g_k = h_k / sum_samples [ N_A (N_B - delta_AB) / V * S::shell_volume(k dq, (k + 1) dq) ]`,
///
/// where `N_A` is the number of reference particles, `N_B` the number of partners, `delta_AB`
/// is 1 when they are the same set (so a particle is not its own partner) and `V` is the box
/// volume (area in 2D). The shell volume is exact: in 2D the ring area `pi ((q+dq)^2 - q^2)`
/// equals eq 39's `2 pi q dq` evaluated at the bin centre; in 3D the spherical shell equals
/// `4 pi q^2 dq` at the bin centre up to a relative `O((dq/q)^2)`. With this normalisation an
/// ideal gas (uniform independent positions) has `g = 1` exactly in expectation, for any bin
/// width, and `g -> 1` at large `q` in a fluid up to the `O(1/N)` correction of a closed box.
///
/// Species selection ([`between`](Self::between)): `g_AB` counts partners of species `B` around
/// reference particles of species `A`; it is symmetric, `g_AB = g_BA`. Without it, every
/// particle is both a reference and a partner.
///
/// Colloid selection ([`around_colloids`](Self::around_colloids), [`ColloidPair`]): the
/// references are the colloids' centres and the partners either the solvent particles (those
/// of no body; `N_A` colloids, `N_B` solvent particles, `delta_AB = 0`) or the other centres.
/// The normalisation is the same, so an ideal arrangement (centres and solvent at uniform
/// independent positions) again has `g = 1`, and `g = 0` near the centre is a colloid's
/// exclusion zone (the paper's figures 9, 13 and 16).
///
/// The largest distance `q_max` may be at most half the smallest box edge, so that each pair
/// is counted through one periodic image only and every shell lies inside the box's
/// minimum-image cell (which is what makes the ideal-gas normalisation exact). Pairs are found
/// with a [`CellList`] of cutoff `q_max`, in O(N) per sample for `q_max` well below the box
/// edge (for a colloid RDF, N counts the centres and the solvent); after the first sample,
/// sampling allocates nothing.
///
/// The paper's 2D solvent (figure 5 at `n = 9`, in a small box): `a` from water's
/// compressibility (eq 30), `sigma = 3`, `s = 1/2`, `kT = 1`, `rc = 1`.
///
/// ```
/// use dpd::observe::RadialDistribution;
/// use dpd::params::{WATER_COMPRESSIBILITY, repulsion_from_compressibility};
/// use dpd::prelude::*;
/// let a = repulsion_from_compressibility::<D2>(9.0, 1.0, 1.0, WATER_COMPRESSIBILITY)?; // 6.36
/// let b = PeriodicBox::<D2>::cubic(6.0)?;
/// let mut sim = Simulation::builder(b)
///     .particles(ParticleSet::random_fluid(&b, 9.0, 1.0, 3)?)
///     .pair_force(SoftRepulsion::new(a, 1.0)?)
///     .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, PowerLaw::new(0.5)?)?)
///     .time_step(0.01)
///     .build()?;
/// sim.run(100)?; // from random positions to the fluid's structure
/// let mut rdf = RadialDistribution::new(sim.periodic_box(), 3.0, 0.05)?; // q_max = 3, dq = 0.05
/// for _ in 0..20 {
///     sim.run(10)?;
///     rdf.sample(&sim)?;
/// }
/// assert_eq!(rdf.samples(), 20);
/// let bins = rdf.bins()?; // (q at the bin centre, g)
/// assert_eq!(bins.len(), 60);
/// assert!((bins[0].0 - 0.025).abs() < 1e-12);
/// let tail: f64 = bins[40..].iter().map(|&(_, g)| g).sum::<f64>() / 20.0; // q in [2, 3)
/// assert!((tail - 1.0).abs() < 0.1);
/// // The exclusion zone: fewer neighbors than in an ideal gas at q -> 0 (about 0.35 in the
/// // paper and in long runs), none missing beyond the first shell.
/// assert!(bins[0].1 > 0.1 && bins[0].1 < 0.7);
/// let mut csv = Vec::new();
/// rdf.write_csv(&mut csv).unwrap();
/// let csv = String::from_utf8(csv).unwrap();
/// assert!(csv.starts_with("# dpd radial distribution function: dimension=2 pair=all dq=0.05"));
/// assert!(csv.lines().nth(1) == Some("q,g"));
/// # Ok::<(), dpd::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct RadialDistribution<S: Space> {
    periodic_box: PeriodicBox<S>,
    dq: f64,
    selection: Selection,
    /// `h_k`: ordered pair counts per bin, summed over the samples.
    counts: Vec<u64>,
    /// `sum_samples N_A (N_B - delta_AB) / V`.
    partner_density_sum: f64,
    samples: u64,
    cells: CellList<S>,
    /// A colloid sample's positions (centres, then solvent) and labels (0 centre, 1 solvent).
    scratch_positions: Vec<S::Vector>,
    scratch_labels: Vec<u32>,
    /// The solvent positions of a simulation's sample.
    scratch_solvent: Vec<S::Vector>,
    /// One sample's pair counts per bin, then its references and partners.
    sums: Vec<i64>,
}

impl<S: Space> RadialDistribution<S> {
    /// An empty RDF for `periodic_box`, with bins of width `dq` up to `q_max` (DPD length
    /// units), for all particles.
    ///
    /// The number of bins is `q_max / dq`, rounded down unless it is within `1e-9` of an
    /// integer (so that `q_max = 3, dq = 0.01` gives 300 bins despite rounding); the bins then
    /// cover `[0, q_range())`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] if `q_max` or `dq` is not positive and finite;
    /// [`Error::OutOfRange`] if `q_max` exceeds half the smallest box edge, or `dq` exceeds
    /// `q_max`.
    pub fn new(periodic_box: &PeriodicBox<S>, q_max: f64, dq: f64) -> Result<Self, Error> {
        let q_max = positive("RDF q_max", q_max)?;
        let dq = positive("RDF bin width dq", dq)?;
        if q_max > 0.5 * S::min_element(periodic_box.edges()) {
            return Err(Error::OutOfRange {
                name: "RDF q_max",
                value: q_max,
                range: "(0, half the smallest box edge]",
            });
        }
        let bins = super::whole_bins(q_max / dq);
        if bins < 1.0 {
            return Err(Error::OutOfRange {
                name: "RDF bin width dq",
                value: dq,
                range: "(0, q_max]",
            });
        }
        if bins > 1e8 {
            return Err(Error::OutOfRange {
                name: "RDF bin width dq",
                value: dq,
                range: "[q_max / 1e8, q_max]",
            });
        }
        Ok(Self {
            periodic_box: *periodic_box,
            dq,
            selection: Selection::All,
            counts: vec![0; bins as usize],
            partner_density_sum: 0.0,
            samples: 0,
            cells: CellList::new(periodic_box, q_max)?,
            scratch_positions: Vec::new(),
            scratch_labels: Vec::new(),
            scratch_solvent: Vec::new(),
            sums: vec![0; bins as usize + 2],
        })
    }

    /// Restricts the RDF to partners of species `b` around reference particles of species `a`
    /// (`g_ab`, equal to `g_ba`); `a == b` gives the RDF within one species. Discards any
    /// samples taken so far.
    #[must_use]
    pub fn between(mut self, a: u32, b: u32) -> Self {
        self.selection = Selection::Species(a, b);
        self.clear();
        self
    }

    /// Makes this the RDF of `pair` around colloid centres: solvent particles (those of no
    /// body) or other centres. Sample it with [`sample`](Self::sample) or
    /// [`sample_colloid_positions`](Self::sample_colloid_positions). Discards any samples
    /// taken so far.
    ///
    /// The exclusion zone of the paper's 2D colloid (figure 9 at `n = 9`, one 4-constituent
    /// disc in a small box; its radius, where `g` reaches 1/2, is about 0.37):
    ///
    /// ```
    /// use dpd::body::{BodyShape, Suspension};
    /// use dpd::observe::{ColloidPair, RadialDistribution};
    /// use dpd::params::{WATER_COMPRESSIBILITY, repulsion_from_compressibility};
    /// use dpd::prelude::*;
    /// let a = repulsion_from_compressibility::<D2>(9.0, 1.0, 1.0, WATER_COMPRESSIBILITY)?;
    /// let b = PeriodicBox::<D2>::cubic(6.0)?;
    /// let s = Suspension::builder(b, BodyShape::<D2>::paper_disc(4, 9.0)?, 9.0)
    ///     .colloids(1)
    ///     .cutoff(1.0)
    ///     .seed(1)
    ///     .build()?;
    /// let mut sim = Simulation::builder(b)
    ///     .particles(s.particles)
    ///     .bodies(s.bodies)
    ///     .pair_force(SoftRepulsion::new(a, 1.0)?)
    ///     .thermostat(DpdThermostat::from_sigma_and_temperature(3.0, 1.0, 1.0, PowerLaw::new(0.5)?)?)
    ///     .time_step(0.01)
    ///     .seed(1)
    ///     .build()?;
    /// sim.run(200)?;
    /// let mut rdf = RadialDistribution::new(sim.periodic_box(), 3.0, 0.2)?
    ///     .around_colloids(ColloidPair::CentreSolvent);
    /// for _ in 0..50 {
    ///     sim.run(20)?;
    ///     rdf.sample(&sim)?;
    /// }
    /// let g = rdf.g()?;
    /// // Hardly any solvent within 0.2 of the centre (an ideal gas would put 57 particles
    /// // there in 50 samples), the bulk density beyond.
    /// assert!(g[0] < 0.2, "{g:?}");
    /// let tail: f64 = g[10..].iter().sum::<f64>() / 5.0; // q in [2, 3)
    /// assert!((tail - 1.0).abs() < 0.15, "{g:?}");
    /// # Ok::<(), dpd::Error>(())
    /// ```
    #[must_use]
    pub fn around_colloids(mut self, pair: ColloidPair) -> Self {
        self.selection = Selection::Colloids(pair);
        self.clear();
        self
    }

    /// The species pair `(reference, partner)`, or `None` for all particles or a colloid RDF.
    pub fn pair(&self) -> Option<(u32, u32)> {
        match self.selection {
            Selection::Species(a, b) => Some((a, b)),
            _ => None,
        }
    }

    /// The colloid pair of an RDF made by [`around_colloids`](Self::around_colloids), else
    /// `None`.
    pub fn colloid_pair(&self) -> Option<ColloidPair> {
        match self.selection {
            Selection::Colloids(pair) => Some(pair),
            _ => None,
        }
    }

    /// Discards every sample, keeping the settings.
    pub fn clear(&mut self) {
        self.counts.fill(0);
        self.partner_density_sum = 0.0;
        self.samples = 0;
    }

    /// The bin width `dq`.
    pub fn bin_width(&self) -> f64 {
        self.dq
    }

    /// The number of bins.
    pub fn bin_count(&self) -> usize {
        self.counts.len()
    }

    /// The end of the last bin, `bin_count() * dq` (at most the `q_max` given, up to rounding).
    pub fn q_range(&self) -> f64 {
        self.counts.len() as f64 * self.dq
    }

    /// The number of samples taken.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The raw histogram `h_k`: the number of ordered (reference, partner) pairs in each bin,
    /// summed over the samples. Without a species pair, or with `a == b`, each unordered pair
    /// counts twice.
    pub fn pair_counts(&self) -> &[u64] {
        &self.counts
    }

    /// Adds one sample: the simulation's current configuration (for a colloid RDF, the
    /// bodies' centres and the particles of no body). A decomposed run samples it with
    /// [`Decomposed::sample_summed`](crate::simulation::Decomposed::sample_summed).
    ///
    /// # Errors
    /// [`Error::Observable`] if the simulation's box is not the one the RDF was made for.
    pub fn sample(&mut self, sim: &dyn View<S>) -> Result<(), Error> {
        sample_view(self, sim)
    }

    /// Adds one sample of a colloid RDF from the colloids' centres and the solvent particles'
    /// positions (all inside the box); [`ColloidPair::CentreCentre`] reads only the centres.
    ///
    /// # Errors
    /// [`Error::Observable`] if the RDF is not a colloid RDF
    /// ([`around_colloids`](Self::around_colloids)); [`Error::PositionOutsideBox`] for a
    /// position outside `[0, L)` or not finite, its index counting the centres first, then the
    /// solvent.
    pub fn sample_colloid_positions(
        &mut self,
        centres: &[S::Vector],
        solvent: &[S::Vector],
    ) -> Result<(), Error> {
        if self.colloid_pair().is_none() {
            return Err(Error::Observable(
                "centres and solvent are sampled by a colloid RDF (around_colloids)",
            ));
        }
        self.check_inside(centres.iter().chain(solvent))?;
        self.count_colloid_pairs(centres, solvent, true);
        self.record()
    }

    /// [`Error::PositionOutsideBox`] for the first position outside the box.
    fn check_inside<'a>(
        &self,
        positions: impl Iterator<Item = &'a S::Vector>,
    ) -> Result<(), Error> {
        for (index, &p) in positions.enumerate() {
            if !self.periodic_box.contains(p) {
                return Err(Error::PositionOutsideBox {
                    index,
                    position: format!("{p:?}"),
                });
            }
        }
        Ok(())
    }

    /// Adds one sample from positions (inside the box) and the matching species (read only when
    /// a species pair is selected, but always checked for length).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] if `species` and `positions` differ in length;
    /// [`Error::PositionOutsideBox`] for a position outside `[0, L)` or not finite;
    /// [`Error::Observable`] for a colloid RDF, which needs to know the centres
    /// ([`sample_colloid_positions`](Self::sample_colloid_positions)).
    pub fn sample_positions(
        &mut self,
        positions: &[S::Vector],
        species: &[u32],
    ) -> Result<(), Error> {
        if species.len() != positions.len() {
            return Err(Error::LengthMismatch {
                name: "species",
                got: species.len(),
                expected: positions.len(),
            });
        }
        if self.colloid_pair().is_some() {
            return Err(Error::Observable(
                "a colloid RDF is sampled from centres and solvent (sample_colloid_positions)",
            ));
        }
        self.check_inside(positions.iter())?;
        self.count_pairs(positions, species, positions.len(), self.selection);
        self.record()
    }

    /// Sets the sums to the pairs of a colloid RDF around `centres`, partners from
    /// `solvent`, and to its references and partners; the centres' own terms (their count,
    /// their pairs) only where `counts_bodies`.
    fn count_colloid_pairs(
        &mut self,
        centres: &[S::Vector],
        solvent: &[S::Vector],
        counts_bodies: bool,
    ) {
        let bins = self.counts.len();
        let centre_count = if counts_bodies { centres.len() } else { 0 };
        let (references, partners) = match self.colloid_pair() {
            Some(ColloidPair::CentreSolvent) => {
                let mut positions = std::mem::take(&mut self.scratch_positions);
                let mut labels = std::mem::take(&mut self.scratch_labels);
                positions.clear();
                positions.extend_from_slice(centres);
                positions.extend_from_slice(solvent);
                labels.clear();
                labels.resize(centres.len(), 0);
                labels.resize(positions.len(), 1);
                self.count_pairs(
                    &positions,
                    &labels,
                    positions.len(),
                    Selection::Species(0, 1),
                );
                self.scratch_positions = positions;
                self.scratch_labels = labels;
                (centre_count, solvent.len())
            }
            _ => {
                let own = if counts_bodies { centres } else { &[] };
                self.count_pairs(own, &[], own.len(), Selection::All);
                (centre_count, centre_count)
            }
        };
        self.sums[bins] = references as i64;
        self.sums[bins + 1] = partners as i64;
    }

    /// Sets the sums to the histogram of the ordered (reference, partner) pairs of
    /// `positions` (inside the box) whose reference is one of the first `owned`: all pairs
    /// (`Selection::All`) or those of one pair of labels (`Selection::Species`); and to the
    /// references and partners among the first `owned`.
    fn count_pairs(
        &mut self,
        positions: &[S::Vector],
        species: &[u32],
        owned: usize,
        selection: Selection,
    ) {
        let bins = self.counts.len();
        let (histogram, totals) = self.sums.split_at_mut(bins);
        histogram.fill(0);
        let (references, partners) = match selection {
            Selection::All | Selection::Colloids(_) => (owned, owned),
            Selection::Species(a, b) => {
                let count = |s: u32| species[..owned].iter().filter(|&&x| x == s).count();
                (count(a), count(b))
            }
        };
        totals.copy_from_slice(&[references as i64, partners as i64]);
        self.cells.bin(&self.periodic_box, positions);
        let inverse_dq = 1.0 / self.dq;
        let mut add = |r2: f64, weight: i64| {
            let bin = (r2.sqrt() * inverse_dq) as usize;
            if let Some(count) = histogram.get_mut(bin) {
                *count += weight;
            }
        };
        let owns = |k: usize| i64::from(k < owned);
        match selection {
            Selection::All | Selection::Colloids(_) => {
                self.cells
                    .for_each_pair(&self.periodic_box, positions, |i, j, _, r2| {
                        add(r2, owns(i) + owns(j))
                    })
            }
            Selection::Species(a, b) => {
                self.cells
                    .for_each_pair(&self.periodic_box, positions, |i, j, _, r2| {
                        let (si, sj) = (species[i], species[j]);
                        let weight = owns(i) * i64::from(si == a && sj == b)
                            + owns(j) * i64::from(sj == a && si == b);
                        if weight > 0 {
                            add(r2, weight);
                        }
                    });
            }
        }
    }

    /// The distance `q` at the centre of each bin, `(k + 1/2) dq`, rounded to a multiple of
    /// `1e-12` so that a decimal bin width gives decimal centres (`1.005`, not
    /// `1.0050000000000001`).
    pub fn q(&self) -> Vec<f64> {
        (0..self.counts.len())
            .map(|k| ((k as f64 + 0.5) * self.dq * 1e12).round() / 1e12)
            .collect()
    }

    /// `g` in each bin (see the type's docs for the normalisation).
    ///
    /// # Errors
    /// [`Error::Observable`] if no sample was taken, or if no sample had both a reference
    /// particle and a partner of the selected species.
    pub fn g(&self) -> Result<Vec<f64>, Error> {
        if self.samples == 0 {
            return Err(Error::Observable("the RDF has no samples"));
        }
        if self.partner_density_sum <= 0.0 {
            return Err(Error::Observable(
                "the RDF's samples hold no pair of the selected species",
            ));
        }
        Ok(self
            .counts
            .iter()
            .enumerate()
            .map(|(k, &h)| {
                let inner = k as f64 * self.dq;
                let shell = S::shell_volume(inner, inner + self.dq);
                h as f64 / (self.partner_density_sum * shell)
            })
            .collect())
    }

    /// The exclusion radius: [`exclusion_radius`] of the bins.
    ///
    /// # Errors
    /// As [`g`](Self::g).
    pub fn exclusion_radius(&self) -> Result<Option<f64>, Error> {
        Ok(exclusion_radius(&self.q(), &self.g()?))
    }

    /// The first peak within `q_limit`: [`first_peak`] of the bins.
    ///
    /// # Errors
    /// As [`g`](Self::g).
    pub fn first_peak(&self, q_limit: f64) -> Result<Option<(f64, f64)>, Error> {
        Ok(first_peak(&self.q(), &self.g()?, q_limit))
    }

    /// `(q, g)` for each bin, `q` at the bin centre.
    ///
    /// # Errors
    /// As [`g`](Self::g).
    pub fn bins(&self) -> Result<Vec<(f64, f64)>, Error> {
        Ok(self.q().into_iter().zip(self.g()?).collect())
    }

    /// Writes the RDF as CSV: a comment line naming what it is of, as
    /// `# dpd radial distribution function: dimension=2 pair=all dq=0.01 q_max=3 samples=500`
    /// (`pair=0-1` for [`between`](Self::between)`(0, 1)`, `pair=centre-solvent` or
    /// `pair=centre-centre` for [`around_colloids`](Self::around_colloids)), the header `q,g`, then one row per
    /// bin (`q` at the bin centre, DPD length units). Read it with
    /// `pandas.read_csv(path, comment="#")` or `numpy.loadtxt(path, delimiter=",", skiprows=2)`,
    /// as the [`ThermoLog`](crate::io::ThermoLog).
    ///
    /// # Errors
    /// The writer's I/O errors; an RDF without samples gives an [`std::io::Error`] of kind
    /// `Other` wrapping the [`Error::Observable`] of [`g`](Self::g).
    pub fn write_csv<W: Write>(&self, mut writer: W) -> std::io::Result<()> {
        let bins = self.bins().map_err(std::io::Error::other)?;
        let pair = match self.selection {
            Selection::Species(a, b) => format!("{a}-{b}"),
            Selection::All => "all".to_string(),
            Selection::Colloids(pair) => pair.name().to_string(),
        };
        writeln!(
            writer,
            "# dpd radial distribution function: dimension={} pair={pair} dq={} q_max={} \
             samples={}",
            S::DIM,
            self.dq,
            self.q_range(),
            self.samples
        )?;
        writeln!(writer, "q,g")?;
        for (q, g) in bins {
            writeln!(writer, "{q},{g}")?;
        }
        writer.flush()
    }
}

/// The exclusion radius of an RDF `g` at the distances `q` (in increasing order): the first
/// `q` beyond the first point where `g` reaches 1/2, linear between the two points around it
/// (a first point above 1/2 alone, a spike of a nearly empty bin, does not count);
/// `Some(0.0)` when the first two points are there already, `None` when no point is.
///
/// ```
/// use dpd::observe::exclusion_radius;
/// let radius = |g: &[f64]| exclusion_radius(&[0.1, 0.3, 0.5], g);
/// // Halfway from 0.25 at 0.3 to 0.75 at 0.5.
/// assert!((radius(&[0.0, 0.25, 0.75]).unwrap() - 0.4).abs() < 1e-15);
/// // A spike in the first bin alone does not count: two thirds of the way from 0 to 0.75.
/// assert!((radius(&[0.9, 0.0, 0.75]).unwrap() - (0.3 + 0.2 * 2.0 / 3.0)).abs() < 1e-15);
/// assert_eq!(radius(&[0.6, 1.0, 1.0]), Some(0.0));
/// assert_eq!(radius(&[0.0, 0.1, 0.2]), None);
/// ```
pub fn exclusion_radius(q: &[f64], g: &[f64]) -> Option<f64> {
    const HALF: f64 = 0.5;
    let points = q.len().min(g.len());
    (1..points).find(|&k| g[k] >= HALF).map(|k| {
        let (q0, q1, g0, g1) = (q[k - 1], q[k], g[k - 1], g[k]);
        if g0 >= HALF {
            0.0
        } else {
            q0 + (q1 - q0) * (HALF - g0) / (g1 - g0)
        }
    })
}

/// The first peak of an RDF `g` at the distances `q`: the `(q, g)` of the largest `g` at
/// `q <= q_limit` (the first of equal ones), `None` when no `q` is that small.
///
/// ```
/// use dpd::observe::first_peak;
/// let (q, g) = ([0.5, 1.0, 1.5, 2.0], [0.3, 1.8, 1.1, 1.4]);
/// assert_eq!(first_peak(&q, &g, 1.5), Some((1.0, 1.8)));
/// assert_eq!(first_peak(&q, &g, 0.1), None);
/// ```
pub fn first_peak(q: &[f64], g: &[f64], q_limit: f64) -> Option<(f64, f64)> {
    q.iter().zip(g).filter(|&(&q, _)| q <= q_limit).fold(
        None,
        |best: Option<(f64, f64)>, (&q, &g)| match best {
            Some(best) if best.1 >= g => Some(best),
            _ => Some((q, g)),
        },
    )
}

/// Pairs around the part's own particles (for a colloid RDF, the centres, which every part
/// holds, around its own solvent), reaching `q_range()`.
impl<S: Space> SummedObservable<S> for RadialDistribution<S> {
    fn reach(&self) -> f64 {
        match self.selection {
            Selection::Colloids(_) => 0.0,
            // A bin's edge, rounded up: a pair in the last bin is never missed.
            _ => self.q_range() * (1.0 + 1e-9),
        }
    }

    fn part_sums(&mut self, part: &Part<'_, S>) -> Result<(), Error> {
        super::check_box(
            part.periodic_box,
            &self.periodic_box,
            "the simulation's box is not the box the RDF was made for",
        )?;
        // Its shear offset (or the shear itself) may have changed since.
        self.periodic_box = *part.periodic_box;
        if self.colloid_pair().is_none() {
            self.check_inside(part.positions.iter())?;
            self.count_pairs(part.positions, part.species, part.owned, self.selection);
            return Ok(());
        }
        let bodies = part.bodies;
        let mut solvent = std::mem::take(&mut self.scratch_solvent);
        solvent.clear();
        solvent.extend(part.own_solvent());
        let inside = self.check_inside(bodies.positions().iter().chain(&solvent));
        if inside.is_ok() {
            self.count_colloid_pairs(bodies.positions(), &solvent, part.counts_bodies);
        }
        self.scratch_solvent = solvent;
        inside
    }

    fn sums(&mut self) -> &mut [i64] {
        &mut self.sums
    }

    /// Adds the whole system's sums of one sample to the histogram and its normalisation.
    fn record(&mut self) -> Result<(), Error> {
        let bins = self.counts.len();
        let same = match self.selection {
            Selection::All | Selection::Colloids(ColloidPair::CentreCentre) => true,
            Selection::Species(a, b) => a == b,
            Selection::Colloids(ColloidPair::CentreSolvent) => false,
        };
        let (references, partners) = (self.sums[bins] as u64, self.sums[bins + 1] as u64);
        let partners = partners.saturating_sub(u64::from(same));
        self.partner_density_sum +=
            references as f64 * partners as f64 / self.periodic_box.volume();
        self.samples += 1;
        for (count, &h) in self.counts.iter_mut().zip(&self.sums) {
            *count += h as u64;
        }
        Ok(())
    }
}
