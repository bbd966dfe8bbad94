//! The periodic simulation box, optionally sheared (Lees-Edwards boundary conditions).
//!
//! A box with edges `L` (any aspect ratio) and periodic images in every direction. Positions
//! are kept in `[0, L)`; pair separations use the minimum-image convention, which is exact as
//! long as every edge is at least twice the interaction cutoff (checked when a simulation is
//! built).
//!
//! # Simple shear
//!
//! [`PeriodicBox::with_shear_rate`] imposes the steady simple shear flow
//! `u(r) = gamma_dot (y - L_y / 2) e_x` (flow along x, gradient along y) by the boundary
//! conditions of A. W. Lees and S. F. Edwards, J. Phys. C 5, 1921 (1972): the images of the box
//! above it slide along x at `gamma_dot L_y`, those below at `-gamma_dot L_y`. The images one
//! box up are offset by `delta = gamma_dot L_y t` along x ([`shear_offset`], kept in
//! `[-L_x / 2, L_x / 2)`), and
//!
//! - a particle leaving through the top (`y >= L_y`) comes back at the bottom shifted by
//!   `-delta` along x with its x velocity lowered by `gamma_dot L_y` (through the bottom: the
//!   opposite); [`wrap_moving`](PeriodicBox::wrap_moving) returns that velocity change;
//! - the minimum image of a separation takes the y image first, which shifts x by the offset,
//!   and then the x and z images, so it is right for any offset;
//! - a pair across the top or bottom sees its partner's image moving at `+-gamma_dot L_y`:
//!   [`separation_and_image`](PeriodicBox::separation_and_image) says which image, and the
//!   pair loop changes the relative velocity of the dissipative force by that much.
//!
//! A shear rate of zero is the plain periodic box, bit for bit.
//!
//! [`shear_offset`]: PeriodicBox::shear_offset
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
//! // Sheared at rate 0.1 for 5 time units: the images above are 0.1 * 5 * 5 = 2.5 ahead.
//! let mut sheared = b.with_shear_rate(0.1)?;
//! sheared.advance_shear(5.0);
//! assert_eq!(sheared.shear_offset(), 2.5);
//! // A particle leaving through the top comes back at the bottom, 2.5 behind and slower.
//! let (r, dv) = sheared.wrap_moving(DVec2::new(4.0, 5.5));
//! assert_eq!((r, dv), (DVec2::new(1.5, 0.5), -0.5));
//! # Ok::<(), dpd::Error>(())
//! ```

use crate::error::{Error, finite, positive};
use crate::space::Space;
use serde::{Deserialize, Serialize};

/// A periodic box `[0, L_x) x [0, L_y) (x [0, L_z))`, optionally sheared along x with the
/// gradient along y (see the [module docs](self)).
///
/// As data it is `{ edges = [L_x, L_y, ...] }`, with `shear = { rate, offset }` when sheared,
/// checked on loading as by [`PeriodicBox::new`] and [`with_shear_rate`](Self::with_shear_rate).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "BoxData<S>", into = "BoxData<S>", bound = "")]
pub struct PeriodicBox<S: Space> {
    edges: S::Vector,
    half_edges: S::Vector,
    inverse_edges: S::Vector,
    /// `gamma_dot` (zero: not sheared).
    shear_rate: f64,
    /// The x offset `delta` of the images one box up, in `[-L_x / 2, L_x / 2)`.
    shear_offset: f64,
}

/// The serialised form of [`PeriodicBox`]: its edges and shear (the rest follows from them).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, bound = "")]
struct BoxData<S: Space> {
    edges: S::Vector,
    /// Last and absent when not sheared, so that files of unsheared runs are those of versions
    /// without shear.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    shear: Option<ShearData>,
}

/// The shear of a [`BoxData`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ShearData {
    rate: f64,
    offset: f64,
}

impl<S: Space> TryFrom<BoxData<S>> for PeriodicBox<S> {
    type Error = Error;
    fn try_from(data: BoxData<S>) -> Result<Self, Error> {
        let b = Self::new(data.edges)?;
        let Some(shear) = data.shear else {
            return Ok(b);
        };
        b.with_shear_rate(shear.rate)?
            .with_shear_offset(shear.offset)
    }
}

impl<S: Space> From<PeriodicBox<S>> for BoxData<S> {
    fn from(b: PeriodicBox<S>) -> Self {
        Self {
            edges: b.edges,
            shear: b.is_sheared().then_some(ShearData {
                rate: b.shear_rate,
                offset: b.shear_offset,
            }),
        }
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
            shear_rate: 0.0,
            shear_offset: 0.0,
        })
    }

    /// A cubic (square in 2D) box of edge `edge`.
    ///
    /// # Errors
    /// [`Error::NotPositive`] if `edge` is not positive and finite.
    pub fn cubic(edge: f64) -> Result<Self, Error> {
        Self::new(S::splat(edge))
    }

    /// The box sheared at `shear_rate` (`gamma_dot`, DPD inverse time units; either sign)
    /// with Lees-Edwards boundary conditions, starting at offset zero. A rate of zero gives
    /// the unsheared box.
    ///
    /// ```
    /// use dpd::boundary::PeriodicBox;
    /// use dpd::space::D3;
    /// use glam::DVec3;
    /// let b = PeriodicBox::<D3>::cubic(10.0)?.with_shear_rate(0.01)?;
    /// assert_eq!(b.shear_rate(), 0.01);
    /// // The imposed flow: zero mid-gap, +-gamma_dot L_y / 2 at the walls of the box.
    /// assert_eq!(b.streaming_velocity(DVec3::new(3.0, 10.0, 1.0)), DVec3::new(0.05, 0.0, 0.0));
    /// assert_eq!(b.velocity_jump(), 0.1);
    /// # Ok::<(), dpd::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::NotFinite`] unless `shear_rate` is finite.
    pub fn with_shear_rate(mut self, shear_rate: f64) -> Result<Self, Error> {
        self.shear_rate = finite("shear rate", shear_rate)?;
        self.shear_offset = 0.0;
        Ok(self)
    }

    /// The edge lengths.
    pub fn edges(&self) -> S::Vector {
        self.edges
    }

    /// The volume (area in 2D).
    pub fn volume(&self) -> f64 {
        S::product(self.edges)
    }

    /// The shear rate `gamma_dot` (zero when not sheared).
    pub fn shear_rate(&self) -> f64 {
        self.shear_rate
    }

    /// Whether the box is sheared (its shear rate is not zero).
    pub fn is_sheared(&self) -> bool {
        self.shear_rate != 0.0
    }

    /// The x offset `delta` of the images one box up in y, in `[-L_x / 2, L_x / 2)`.
    pub fn shear_offset(&self) -> f64 {
        self.shear_offset
    }

    /// `gamma_dot L_y`: how much faster along x the images one box up move.
    pub fn velocity_jump(&self) -> f64 {
        self.shear_rate * self.edges[1]
    }

    /// The imposed flow at `position`, `gamma_dot (y - L_y / 2) e_x` (zero when not sheared).
    pub fn streaming_velocity(&self, position: S::Vector) -> S::Vector {
        let mut u = S::zero();
        // Exactly +0 without shear, so that subtracting it changes no bit.
        if self.is_sheared() {
            u[0] = self.shear_rate * (position[1] - self.half_edges[1]);
        }
        u
    }

    /// The box with the Lees-Edwards offset `offset` (of a sheared box; a box that is not
    /// sheared keeps none).
    ///
    /// # Errors
    /// [`Error::NotFinite`] or [`Error::OutOfRange`] for an offset outside `[-L_x / 2, L_x / 2)`.
    pub(crate) fn with_shear_offset(mut self, offset: f64) -> Result<Self, Error> {
        let offset = finite("shear offset", offset)?;
        let half = self.half_edges[0];
        if !(-half..half).contains(&offset) {
            return Err(Error::OutOfRange {
                name: "shear offset",
                value: offset,
                range: "[-L_x / 2, L_x / 2)",
            });
        }
        if self.is_sheared() {
            self.shear_offset = offset;
        }
        Ok(self)
    }

    /// Moves the images on by `dt` of shear: the offset grows by `gamma_dot L_y dt`, folded
    /// back into `[-L_x / 2, L_x / 2)`.
    pub fn advance_shear(&mut self, dt: f64) {
        if !self.is_sheared() {
            return;
        }
        let (l, h) = (self.edges[0], self.half_edges[0]);
        let mut offset = self.shear_offset + self.velocity_jump() * dt;
        offset -= l * ((offset + h) * self.inverse_edges[0]).floor();
        // Rounding can leave it a hair outside.
        if offset >= h {
            offset -= l;
        } else if offset < -h {
            offset += l;
        }
        self.shear_offset = offset;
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

    /// The periodic image of `position` inside `[0, L)` (through a sheared boundary, the x
    /// shift included; see [`wrap_moving`](Self::wrap_moving) for the velocity change).
    #[inline(always)]
    pub fn wrap(&self, position: S::Vector) -> S::Vector {
        self.wrap_moving(position).0
    }

    /// The image of `position` inside `[0, L)` and the change `dv_x` of the x velocity of a
    /// particle that moved there: `-k gamma_dot L_y` after crossing the y boundary `k` times
    /// upwards (zero when not sheared).
    #[inline(always)]
    pub fn wrap_moving(&self, position: S::Vector) -> (S::Vector, f64) {
        let mut wrapped = position;
        let mut velocity_change = 0.0;
        if self.is_sheared() {
            let (y, l) = (position[1], self.edges[1]);
            let folded = fold(y, l);
            if folded != y {
                // Whole box heights crossed: exact for one, to round-off beyond.
                let crossings = ((y - folded) * self.inverse_edges[1]).round();
                wrapped[1] = folded;
                wrapped[0] -= crossings * self.shear_offset;
                velocity_change = -crossings * self.velocity_jump();
            }
        }
        for axis in 0..S::DIM {
            wrapped[axis] = fold(wrapped[axis], self.edges[axis]);
        }
        (wrapped, velocity_change)
    }

    /// The shortest periodic image of any separation vector.
    pub fn minimum_image(&self, separation: S::Vector) -> S::Vector {
        let mut d = separation;
        if self.is_sheared() {
            let images = (d[1] * self.inverse_edges[1]).round();
            d[1] -= images * self.edges[1];
            d[0] -= images * self.shear_offset;
        }
        d - self.edges * S::round(d * self.inverse_edges)
    }

    /// The minimum-image separation `a - b` of two points inside the box: the fast form of
    /// [`minimum_image`](Self::minimum_image) used in the pair loops, exact when every
    /// component of `a - b` lies in `(-L, L)`.
    #[inline(always)]
    pub fn separation(&self, a: S::Vector, b: S::Vector) -> S::Vector {
        self.separation_and_image(a, b).0
    }

    /// [`separation`](Self::separation) and the y image of `b` it uses, `k` in
    /// `{-1, 0, 1}` (as a float): the image `b + k L_y e_y + k delta e_x`, which moves
    /// `k gamma_dot L_y` faster along x than `b`, so the pair's relative velocity is
    /// `v_a - v_b - k gamma_dot L_y e_x`.
    #[inline(always)]
    pub fn separation_and_image(&self, a: S::Vector, b: S::Vector) -> (S::Vector, f64) {
        if self.is_sheared() {
            self.separation_and_image_of::<true>(a, b)
        } else {
            self.separation_and_image_of::<false>(a, b)
        }
    }

    /// Whether a pair of the particle at `position` (inside the box) closer than `cutoff` may
    /// cross a sheared boundary (`y = 0` or `L_y`): never in a box that is not sheared, nor for
    /// a particle further than `cutoff` from both. For the others the periodic minimum image
    /// ([`separation_and_image_of::<false>`](Self::separation_and_image_of)) gives the pairs
    /// within `cutoff` bit for bit, and leaves every other pair at least `cutoff` apart in y.
    #[inline(always)]
    pub(crate) fn near_sheared_boundary(&self, position: S::Vector, cutoff: f64) -> bool {
        // The margin beyond the cutoff keeps rounding from bringing a pair across it.
        let (y, ly) = (position[1], self.edges[1]);
        let margin = cutoff + 1e-9 * ly;
        self.is_sheared() && !(y >= margin && y < ly - margin)
    }

    /// [`separation_and_image`](Self::separation_and_image) for a box known to be sheared
    /// (`SHEARED`) or not. The pair loops are compiled for both and pick one per particle
    /// ([`near_sheared_boundary`](Self::near_sheared_boundary)), so that a periodic run, and
    /// most particles of a sheared one, fold each axis on its own: the sheared fold takes the
    /// y image first and folds x after it, a chain of dependent operations on every candidate
    /// pair. At shear rate zero both give the same bits.
    #[inline(always)]
    pub(crate) fn separation_and_image_of<const SHEARED: bool>(
        &self,
        a: S::Vector,
        b: S::Vector,
    ) -> (S::Vector, f64) {
        let mut d = a - b;
        let fold = |x: f64, l: f64, h: f64| {
            if x > h {
                x - l
            } else if x < -h {
                x + l
            } else {
                x
            }
        };
        if !SHEARED {
            for axis in 0..S::DIM {
                d[axis] = fold(d[axis], self.edges[axis], self.half_edges[axis]);
            }
            return (d, 0.0);
        }
        // The y image first: it carries the x shift of a sheared box, which the x fold then
        // takes in (`|dx - k delta| < 3 L_x / 2`, one fold).
        let (y, ly, hy) = (d[1], self.edges[1], self.half_edges[1]);
        let image = if y > hy {
            1.0
        } else if y < -hy {
            -1.0
        } else {
            0.0
        };
        d[1] = y - image * ly;
        d[0] -= image * self.shear_offset;
        for axis in (0..S::DIM).filter(|&axis| axis != 1) {
            d[axis] = fold(d[axis], self.edges[axis], self.half_edges[axis]);
        }
        (d, image)
    }
}

/// `x` folded into `[0, l)`.
#[inline(always)]
fn fold(x: f64, l: f64) -> f64 {
    // One fold covers every particle that moved less than a box edge in a step; the
    // remainder (a library call) is for everything else.
    let mut w = if x >= l {
        x - l
    } else if x < 0.0 {
        x + l
    } else {
        x
    };
    if !(0.0..l).contains(&w) && x.is_finite() {
        // `%` is exact (|w| < L), unlike `x - L floor(x / L)`, which loses every digit of a
        // coordinate many box edges away (found by tests/it/errors/fuzz.rs). A tiny negative remainder
        // plus L rounds to L itself, whose image is 0.
        w = x % l;
        if w < 0.0 {
            w += l;
        }
        if w >= l {
            w = 0.0;
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{D2, D3};

    /// Away from the sheared boundaries the periodic minimum image is the sheared one: the same
    /// bits for every pair within the cutoff, and every other pair left beyond it. The oracle is
    /// the sheared image itself, over a lattice of points (spacing incommensurate with the
    /// box) at several offsets, both signs included.
    fn periodic_image_away_from_sheared_boundaries<S: Space>() {
        let cutoff = 1.3;
        let mut edges = S::splat(6.1);
        edges[1] = 5.3;
        let base = PeriodicBox::<S>::new(edges)
            .unwrap()
            .with_shear_rate(0.7)
            .unwrap();
        let points: Vec<S::Vector> = (0..400)
            .map(|k| {
                let mut p = S::zero();
                for axis in 0..S::DIM {
                    let phase = (k as f64 * [0.618_034, 0.414_214, 0.732_051][axis]).fract();
                    p[axis] = phase * edges[axis];
                }
                p
            })
            .collect();
        let (mut interior, mut near) = (0, 0);
        for dt in [0.0, 0.9, 2.3, -1.7] {
            let mut b = base;
            b.advance_shear(dt);
            for &a in &points {
                if b.near_sheared_boundary(a, cutoff) {
                    near += 1;
                    continue;
                }
                interior += 1;
                for &c in &points {
                    let (sheared, image) = b.separation_and_image_of::<true>(a, c);
                    let (periodic, _) = b.separation_and_image_of::<false>(a, c);
                    if S::dot(sheared, sheared) < cutoff * cutoff {
                        assert_eq!(image, 0.0);
                        assert_eq!(sheared, periodic);
                    } else {
                        assert!(S::dot(periodic, periodic) >= cutoff * cutoff);
                    }
                }
            }
        }
        assert!(interior > 0 && near > 0, "{interior} {near}");
        let unsheared = PeriodicBox::<S>::new(edges).unwrap();
        assert!(
            points
                .iter()
                .all(|&a| !unsheared.near_sheared_boundary(a, cutoff))
        );
    }

    #[test]
    fn periodic_image_away_from_sheared_boundaries_2d() {
        periodic_image_away_from_sheared_boundaries::<D2>();
    }

    #[test]
    fn periodic_image_away_from_sheared_boundaries_3d() {
        periodic_image_away_from_sheared_boundaries::<D3>();
    }
}
