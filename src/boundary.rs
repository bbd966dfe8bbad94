//! The periodic simulation box.
//!
//! A box with edges `L` (any aspect ratio) and periodic images in every direction. Positions
//! are kept in `[0, L)`; pair separations use the minimum-image convention, which is exact as
//! long as every edge is at least twice the interaction cutoff (checked when a simulation is
//! built). Lees-Edwards shear will be a second boundary condition beside this one.
//!
//! ```
//! use dpd::boundary::PeriodicBox;
//! use dpd::space::D2;
//! use glam::DVec2;
//! let b = PeriodicBox::<D2>::new(DVec2::new(10.0, 5.0))?;
//! assert_eq!(b.volume(), 50.0);
//! assert_eq!(b.wrap(DVec2::new(-1.0, 12.0)), DVec2::new(9.0, 2.0));
//! assert_eq!(b.minimum_image(DVec2::new(9.0, -3.0)), DVec2::new(-1.0, 2.0));
//! assert_eq!(b.separation(DVec2::new(9.5, 1.0), DVec2::new(0.5, 4.0)), DVec2::new(-1.0, 2.0));
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::error::{Error, positive};
use crate::space::Space;
use serde::{Deserialize, Serialize};

/// A periodic box `[0, L_x) x [0, L_y) (x [0, L_z))`.
///
/// As data it is `{ edges = [L_x, L_y, ...] }`, checked on loading as by [`PeriodicBox::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BoxData<S>", into = "BoxData<S>", bound = "")]
pub struct PeriodicBox<S: Space> {
    edges: S::Vector,
    half_edges: S::Vector,
    inverse_edges: S::Vector,
}

/// The serialised form of [`PeriodicBox`]: its edges (the rest follows from them).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
struct BoxData<S: Space> {
    edges: S::Vector,
}

impl<S: Space> TryFrom<BoxData<S>> for PeriodicBox<S> {
    type Error = Error;
    fn try_from(data: BoxData<S>) -> Result<Self, Error> {
        Self::new(data.edges)
    }
}

impl<S: Space> From<PeriodicBox<S>> for BoxData<S> {
    fn from(b: PeriodicBox<S>) -> Self {
        Self { edges: b.edges }
    }
}

impl<S: Space> PeriodicBox<S> {
    /// A box with the given edge lengths (DPD length units).
    ///
    /// # Errors
    /// [`Error::NotPositive`] if an edge is not positive and finite.
    pub fn new(edges: S::Vector) -> Result<Self, Error> {
        let mut inverse_edges = S::zero();
        for axis in 0..S::DIM {
            inverse_edges[axis] = 1.0 / positive("box edge", edges[axis])?;
        }
        Ok(Self {
            edges,
            half_edges: edges * 0.5,
            inverse_edges,
        })
    }

    /// A cubic (square in 2D) box of edge `edge`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] if `edge` is not positive and finite.
    pub fn cubic(edge: f64) -> Result<Self, Error> {
        Self::new(S::splat(edge))
    }

    /// The edge lengths.
    pub fn edges(&self) -> S::Vector {
        self.edges
    }

    /// The volume (area in 2D).
    pub fn volume(&self) -> f64 {
        S::product(self.edges)
    }

    /// Checks that every edge is at least `2 * cutoff`.
    ///
    /// # Errors
    /// [`Error::BoxTooSmall`] naming the first axis that is too short.
    pub fn check_cutoff(&self, cutoff: f64) -> Result<(), Error> {
        for axis in 0..S::DIM {
            let edge = self.edges[axis];
            if edge < 2.0 * cutoff {
                return Err(Error::BoxTooSmall { axis, edge, cutoff });
            }
        }
        Ok(())
    }

    /// Whether `position` is finite and inside `[0, L)`.
    pub fn contains(&self, position: S::Vector) -> bool {
        (0..S::DIM).all(|axis| (0.0..self.edges[axis]).contains(&position[axis]))
    }

    /// The periodic image of `position` inside `[0, L)`.
    #[inline(always)]
    pub fn wrap(&self, position: S::Vector) -> S::Vector {
        let mut wrapped = position;
        for axis in 0..S::DIM {
            let (x, l) = (position[axis], self.edges[axis]);
            // One fold covers every particle that moved less than a box edge in a step; the
            // remainder (a library call) is for everything else.
            wrapped[axis] = if x >= l {
                x - l
            } else if x < 0.0 {
                x + l
            } else {
                x
            };
            if !(0.0..l).contains(&wrapped[axis]) && x.is_finite() {
                // `%` is exact (|w| < L), unlike `x - L floor(x / L)`, which loses every digit
                // of a coordinate many box edges away (found by tests/fuzz.rs). A tiny negative
                // remainder plus L rounds to L itself, whose image is 0.
                let mut w = x % l;
                if w < 0.0 {
                    w += l;
                }
                if w >= l {
                    w = 0.0;
                }
                wrapped[axis] = w;
            }
        }
        wrapped
    }

    /// The shortest periodic image of any separation vector.
    pub fn minimum_image(&self, separation: S::Vector) -> S::Vector {
        separation - self.edges * S::round(separation * self.inverse_edges)
    }

    /// The minimum-image separation `a - b` of two points inside the box: the fast form of
    /// [`minimum_image`](Self::minimum_image) used in the pair loops, exact when every
    /// component of `a - b` lies in `(-L, L)`.
    #[inline(always)]
    pub fn separation(&self, a: S::Vector, b: S::Vector) -> S::Vector {
        let mut d = a - b;
        for axis in 0..S::DIM {
            let (x, l, h) = (d[axis], self.edges[axis], self.half_edges[axis]);
            d[axis] = if x > h {
                x - l
            } else if x < -h {
                x + l
            } else {
                x
            };
        }
        d
    }
}
