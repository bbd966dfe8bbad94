//! Conservative pair forces (eq 2).
//!
//! A [`PairForce`] gives the magnitude `F_C(r)` of the conservative force between two
//! particles along the unit vector `e_ij` from `j` to `i` (positive means repulsive), and the
//! pair energy it derives from, so that energy conservation can be checked in NVE runs. The
//! crate ships [`SoftRepulsion`], the DPD soft repulsion `a_ij w_C(r) e_ij` with the linear
//! `w_C` of eq 9 and `a_ij` per pair of species; a user implements the trait for anything else.
//!
//! ```
//! use dpd::force::{PairForce, SoftRepulsion};
//! let f = SoftRepulsion::new(25.0, 1.0)?; // a = 25, rc = 1 for every species pair
//! assert_eq!(f.magnitude(0, 0, 0.5), 12.5);
//! assert_eq!(f.energy(0, 0, 0.5), 25.0 * 0.5 * 0.25); // a rc (1 - r/rc)^2 / 2
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::error::{Error, finite, positive};
use serde::{Deserialize, Serialize};

/// The resolution of the total forces a simulation computes (DPD force units): pair forces
/// are rounded to the nearest multiple of `2^-34` and summed exactly in 64-bit integers, which
/// makes the sum independent of the order of the pairs and of the number of threads. Each
/// component of a particle's force is thus within half a resolution step per pair of the exact
/// floating-point value.
pub const FORCE_RESOLUTION: f64 = 1.0 / (1u64 << 34) as f64;

/// A conservative central pair force.
///
/// Called in the pair loop with `0 <= r < cutoff()`; static dispatch, so keep it cheap.
pub trait PairForce: Send + Sync {
    /// The distance beyond which the force vanishes (DPD length units).
    fn cutoff(&self) -> f64;
    /// The magnitude of the force on `i` along `e_ij`, for species `species_i`, `species_j` at
    /// distance `r` (DPD force units; positive is repulsive).
    fn magnitude(&self, species_i: u32, species_j: u32, r: f64) -> f64;
    /// The pair potential energy `U(r)`, with `F = -dU/dr` and `U(cutoff) = 0`.
    fn energy(&self, species_i: u32, species_j: u32, r: f64) -> f64;
    /// Checks that the force is defined for species `0..count` (`count - 1` is the largest
    /// species any particle has).
    ///
    /// # Errors
    /// [`Error::UnknownSpecies`] when it is not.
    fn check_species(&self, count: usize) -> Result<(), Error> {
        let _ = count;
        Ok(())
    }
}

/// A symmetric table of one value per unordered pair of species.
///
/// ```
/// use dpd::force::SpeciesPairTable;
/// let t = SpeciesPairTable::from_rows(vec![vec![25.0, 40.0], vec![40.0, 25.0]])?;
/// assert_eq!(t.get(0, 1), 40.0);
/// assert_eq!(t.species_count(), 2);
/// # Ok::<(), dpd::Error>(())
/// ```
///
/// As data it is its rows, checked on loading as by [`SpeciesPairTable::from_rows`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<Vec<f64>>", into = "Vec<Vec<f64>>")]
pub struct SpeciesPairTable {
    count: usize,
    values: Vec<f64>,
}

impl SpeciesPairTable {
    /// A table from its rows; it must be square, symmetric and finite.
    ///
    /// # Errors
    /// [`Error::PairTable`] when it is empty, not square or not symmetric;
    /// [`Error::NotFinite`] for a non-finite entry.
    pub fn from_rows(rows: Vec<Vec<f64>>) -> Result<Self, Error> {
        let count = rows.len();
        if count == 0 {
            return Err(Error::PairTable("the table is empty"));
        }
        if rows.iter().any(|row| row.len() != count) {
            return Err(Error::PairTable("the table is not square"));
        }
        for (i, row) in rows.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                finite("species pair table entry", v)?;
                if v != rows[j][i] {
                    return Err(Error::PairTable("the table is not symmetric"));
                }
            }
        }
        Ok(Self {
            count,
            values: rows.into_iter().flatten().collect(),
        })
    }

    /// The number of species.
    #[inline]
    pub fn species_count(&self) -> usize {
        self.count
    }

    /// Checks that the table covers species `0..count`.
    ///
    /// ```
    /// use dpd::Error;
    /// use dpd::force::SpeciesPairTable;
    /// let t = SpeciesPairTable::from_rows(vec![vec![25.0, 40.0], vec![40.0, 25.0]])?;
    /// assert_eq!(t.check_species(2), Ok(()));
    /// assert_eq!(t.check_species(3), Err(Error::UnknownSpecies { species: 2, count: 2 }));
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::UnknownSpecies`] naming the largest species, `count - 1`, when it does not.
    pub fn check_species(&self, count: usize) -> Result<(), Error> {
        if self.count < count {
            return Err(Error::UnknownSpecies {
                species: (count - 1) as u32,
                count: self.count,
            });
        }
        Ok(())
    }

    /// The rows of the table.
    pub fn rows(&self) -> Vec<Vec<f64>> {
        self.values
            .chunks(self.count)
            .map(<[f64]>::to_vec)
            .collect()
    }

    /// The value for the pair of species `(a, b)`.
    ///
    /// # Panics
    /// If a species is out of range; simulations check species before they run.
    #[inline(always)]
    pub fn get(&self, a: u32, b: u32) -> f64 {
        self.values[a as usize * self.count + b as usize]
    }
}

impl TryFrom<Vec<Vec<f64>>> for SpeciesPairTable {
    type Error = Error;
    fn try_from(rows: Vec<Vec<f64>>) -> Result<Self, Error> {
        Self::from_rows(rows)
    }
}

impl From<SpeciesPairTable> for Vec<Vec<f64>> {
    fn from(table: SpeciesPairTable) -> Self {
        table.rows()
    }
}

/// The DPD soft repulsion `F_C = a_ij (1 - r/rc) e_ij` (eqs 2 and 9).
///
/// As data it is `{ rc = 1.0, a = { uniform = 25.0 } }` or
/// `{ rc = 1.0, a = { per_species = [[25.0, 40.0], [40.0, 25.0]] } }`, checked on loading as
/// by [`SoftRepulsion::new`] and [`SoftRepulsion::per_species`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SoftRepulsionData", into = "SoftRepulsionData")]
pub struct SoftRepulsion {
    cutoff: f64,
    repulsion: Repulsion,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Repulsion {
    Uniform(f64),
    PerSpecies(SpeciesPairTable),
}

/// The serialised form of [`SoftRepulsion`], with the paper's names.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SoftRepulsionData {
    rc: f64,
    a: Repulsion,
}

impl TryFrom<SoftRepulsionData> for SoftRepulsion {
    type Error = Error;
    fn try_from(data: SoftRepulsionData) -> Result<Self, Error> {
        match data.a {
            Repulsion::Uniform(a) => Self::new(a, data.rc),
            Repulsion::PerSpecies(table) => Self::per_species(table, data.rc),
        }
    }
}

impl From<SoftRepulsion> for SoftRepulsionData {
    fn from(force: SoftRepulsion) -> Self {
        Self {
            rc: force.cutoff,
            a: force.repulsion,
        }
    }
}

impl SoftRepulsion {
    /// The same repulsion `a` (DPD force units; zero or negative allowed) between every pair of
    /// species, with cutoff `rc`.
    ///
    /// # Errors
    /// [`Error::NotFinite`] for a non-finite `a`; [`Error::NotPositive`] for a bad `rc`.
    pub fn new(a: f64, rc: f64) -> Result<Self, Error> {
        Ok(Self {
            cutoff: positive("cutoff rc", rc)?,
            repulsion: Repulsion::Uniform(finite("repulsion a", a)?),
        })
    }

    /// A repulsion `a_ij` per pair of species, with cutoff `rc`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] for a bad `rc`.
    pub fn per_species(table: SpeciesPairTable, rc: f64) -> Result<Self, Error> {
        Ok(Self {
            cutoff: positive("cutoff rc", rc)?,
            repulsion: Repulsion::PerSpecies(table),
        })
    }

    /// The repulsion `a_ij` between species `a` and `b`.
    #[inline(always)]
    pub fn repulsion(&self, a: u32, b: u32) -> f64 {
        match &self.repulsion {
            Repulsion::Uniform(value) => *value,
            Repulsion::PerSpecies(table) => table.get(a, b),
        }
    }
}

impl PairForce for SoftRepulsion {
    #[inline(always)]
    fn cutoff(&self) -> f64 {
        self.cutoff
    }

    #[inline(always)]
    fn magnitude(&self, species_i: u32, species_j: u32, r: f64) -> f64 {
        self.repulsion(species_i, species_j) * (1.0 - r / self.cutoff)
    }

    fn energy(&self, species_i: u32, species_j: u32, r: f64) -> f64 {
        let u = 1.0 - r / self.cutoff;
        0.5 * self.repulsion(species_i, species_j) * self.cutoff * u * u
    }

    fn check_species(&self, count: usize) -> Result<(), Error> {
        match &self.repulsion {
            Repulsion::PerSpecies(table) => table.check_species(count),
            Repulsion::Uniform(_) => Ok(()),
        }
    }
}

/// No conservative force: an ideal gas under the thermostat alone.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "crate::data::NoParameters", into = "crate::data::NoParameters")]
pub struct NoForce;

impl PairForce for NoForce {
    fn cutoff(&self) -> f64 {
        0.0
    }
    fn magnitude(&self, _: u32, _: u32, _: f64) -> f64 {
        0.0
    }
    fn energy(&self, _: u32, _: u32, _: f64) -> f64 {
        0.0
    }
}
