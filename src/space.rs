//! Dimensions: one code for 2D and 3D.
//!
//! A simulation is generic over a [`Space`], implemented by [`D2`] and [`D3`]. The trait names
//! the vector type (glam's [`DVec2`] / [`DVec3`]), the rank-2 tensor type ([`DMat2`] /
//! [`DMat3`]) and the handful of operations whose form depends on the dimension, such as the
//! volume of a spherical shell. Pair physics is scalar along the unit vector between two
//! particles, so weight functions, forces and thermostats need no dimension at all.
//!
//! ```
//! use dpd::space::{Space, D2, D3};
//! // The area of a ring and the volume of a spherical shell between radii 1 and 2.
//! assert!((D2::shell_volume(1.0, 2.0) - 3.0 * std::f64::consts::PI).abs() < 1e-12);
//! assert!((D3::shell_volume(1.0, 2.0) - 28.0 / 3.0 * std::f64::consts::PI).abs() < 1e-12);
//! ```

use glam::{DMat2, DMat3, DVec2, DVec3, I64Vec2, I64Vec3};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Index, IndexMut, Mul, Neg, Sub, SubAssign};

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::D2 {}
    impl Sealed for super::D3 {}
}

/// A spatial dimension: two ([`D2`]) or three ([`D3`]).
///
/// The trait is sealed: the crate's algorithms are written for exactly these two.
pub trait Space:
    sealed::Sealed + Copy + Debug + Default + PartialEq + Eq + Send + Sync + 'static
{
    /// The number of dimensions, `d`.
    const DIM: usize;
    /// A position, velocity or force.
    type Vector: Copy
        + Debug
        + serde::Serialize
        + serde::de::DeserializeOwned
        + Default
        + PartialEq
        + Send
        + Sync
        + Add<Output = Self::Vector>
        + Sub<Output = Self::Vector>
        + Mul<f64, Output = Self::Vector>
        + Mul<Self::Vector, Output = Self::Vector>
        + Neg<Output = Self::Vector>
        + AddAssign
        + SubAssign
        + Index<usize, Output = f64>
        + IndexMut<usize>;
    /// A rank-2 tensor such as the stress; element `(row, column)` is read with
    /// [`Space::tensor_element`].
    type Tensor: Copy
        + Debug
        + PartialEq
        + Send
        + Sync
        + Add<Output = Self::Tensor>
        + Neg<Output = Self::Tensor>
        + AddAssign;

    /// A vector of 64-bit integers: forces in fixed point, summed exactly in any order.
    type Fixed: Copy + Debug + Default + PartialEq + Send + Sync;

    /// The zero vector.
    fn zero() -> Self::Vector;
    /// A vector with every component equal to `value`.
    fn splat(value: f64) -> Self::Vector;
    /// The scalar product.
    fn dot(a: Self::Vector, b: Self::Vector) -> f64;
    /// The vector whose components are the first `DIM` values of `components` (missing ones
    /// are zero).
    fn from_components(components: &[f64]) -> Self::Vector {
        let mut v = Self::zero();
        for (axis, &c) in components.iter().take(Self::DIM).enumerate() {
            v[axis] = c;
        }
        v
    }
    /// Each component rounded to the nearest integer (halfway cases away from zero).
    fn round(v: Self::Vector) -> Self::Vector;
    /// Whether every component is finite.
    fn is_finite(v: Self::Vector) -> bool;
    /// The product of the components: the volume of a box with these edges.
    fn product(v: Self::Vector) -> f64;
    /// The smallest component.
    fn min_element(v: Self::Vector) -> f64;
    /// The zero tensor.
    fn zero_tensor() -> Self::Tensor;
    /// The outer product `a b^T`, element `(i, j) = a_i b_j`.
    fn outer(a: Self::Vector, b: Self::Vector) -> Self::Tensor;
    /// The tensor multiplied by a scalar.
    fn scale_tensor(t: Self::Tensor, factor: f64) -> Self::Tensor;
    /// Element `(row, column)` of a tensor.
    fn tensor_element(t: Self::Tensor, row: usize, column: usize) -> f64;
    /// `v * scale` rounded to the nearest integers (ties to even, so that
    /// `to_fixed(-v) = -to_fixed(v)`). Exact for `|v * scale| < 2^51`; beyond that, or for NaN,
    /// the result is meaningless and the caller must not use it.
    fn to_fixed(v: Self::Vector, scale: f64) -> Self::Fixed;
    /// `f * inverse_scale` as a vector of floats.
    fn from_fixed(f: Self::Fixed, inverse_scale: f64) -> Self::Vector;
    /// `a + b`, wrapping on overflow.
    fn fixed_add(a: Self::Fixed, b: Self::Fixed) -> Self::Fixed;
    /// `a - b`, wrapping on overflow.
    fn fixed_sub(a: Self::Fixed, b: Self::Fixed) -> Self::Fixed;
    /// The tensor with elements `element(row, column)`.
    fn tensor_from_fn(element: impl Fn(usize, usize) -> f64) -> Self::Tensor;
    /// The volume (area in 2D) between spheres of radius `inner` and `outer` about a point.
    fn shell_volume(inner: f64, outer: f64) -> f64;
}

/// Two dimensions.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct D2;

/// Three dimensions.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct D3;

impl Space for D2 {
    const DIM: usize = 2;
    type Vector = DVec2;
    type Tensor = DMat2;
    type Fixed = I64Vec2;

    #[inline(always)]
    fn zero() -> DVec2 {
        DVec2::ZERO
    }
    #[inline(always)]
    fn splat(value: f64) -> DVec2 {
        DVec2::splat(value)
    }
    #[inline(always)]
    fn dot(a: DVec2, b: DVec2) -> f64 {
        a.dot(b)
    }
    #[inline(always)]
    fn round(v: DVec2) -> DVec2 {
        v.round()
    }
    #[inline(always)]
    fn is_finite(v: DVec2) -> bool {
        v.is_finite()
    }
    #[inline(always)]
    fn product(v: DVec2) -> f64 {
        v.element_product()
    }
    #[inline(always)]
    fn min_element(v: DVec2) -> f64 {
        v.min_element()
    }
    #[inline(always)]
    fn zero_tensor() -> DMat2 {
        DMat2::ZERO
    }
    #[inline(always)]
    fn outer(a: DVec2, b: DVec2) -> DMat2 {
        DMat2::from_cols(a * b.x, a * b.y)
    }
    #[inline(always)]
    fn scale_tensor(t: DMat2, factor: f64) -> DMat2 {
        t * factor
    }
    #[inline(always)]
    fn tensor_element(t: DMat2, row: usize, column: usize) -> f64 {
        t.col(column)[row]
    }
    #[inline(always)]
    fn to_fixed(v: DVec2, scale: f64) -> I64Vec2 {
        let x = v * scale;
        I64Vec2::new(round_to_i64(x.x), round_to_i64(x.y))
    }
    #[inline(always)]
    fn from_fixed(f: I64Vec2, inverse_scale: f64) -> DVec2 {
        f.as_dvec2() * inverse_scale
    }
    #[inline(always)]
    fn fixed_add(a: I64Vec2, b: I64Vec2) -> I64Vec2 {
        a.wrapping_add(b)
    }
    #[inline(always)]
    fn fixed_sub(a: I64Vec2, b: I64Vec2) -> I64Vec2 {
        a.wrapping_sub(b)
    }
    fn tensor_from_fn(element: impl Fn(usize, usize) -> f64) -> DMat2 {
        DMat2::from_cols(
            DVec2::new(element(0, 0), element(1, 0)),
            DVec2::new(element(0, 1), element(1, 1)),
        )
    }
    fn shell_volume(inner: f64, outer: f64) -> f64 {
        std::f64::consts::PI * (outer * outer - inner * inner)
    }
}

impl Space for D3 {
    const DIM: usize = 3;
    type Vector = DVec3;
    type Tensor = DMat3;
    type Fixed = I64Vec3;

    #[inline(always)]
    fn zero() -> DVec3 {
        DVec3::ZERO
    }
    #[inline(always)]
    fn splat(value: f64) -> DVec3 {
        DVec3::splat(value)
    }
    #[inline(always)]
    fn dot(a: DVec3, b: DVec3) -> f64 {
        a.dot(b)
    }
    #[inline(always)]
    fn round(v: DVec3) -> DVec3 {
        v.round()
    }
    #[inline(always)]
    fn is_finite(v: DVec3) -> bool {
        v.is_finite()
    }
    #[inline(always)]
    fn product(v: DVec3) -> f64 {
        v.element_product()
    }
    #[inline(always)]
    fn min_element(v: DVec3) -> f64 {
        v.min_element()
    }
    #[inline(always)]
    fn zero_tensor() -> DMat3 {
        DMat3::ZERO
    }
    #[inline(always)]
    fn outer(a: DVec3, b: DVec3) -> DMat3 {
        DMat3::from_cols(a * b.x, a * b.y, a * b.z)
    }
    #[inline(always)]
    fn scale_tensor(t: DMat3, factor: f64) -> DMat3 {
        t * factor
    }
    #[inline(always)]
    fn tensor_element(t: DMat3, row: usize, column: usize) -> f64 {
        t.col(column)[row]
    }
    #[inline(always)]
    fn to_fixed(v: DVec3, scale: f64) -> I64Vec3 {
        let x = v * scale;
        I64Vec3::new(round_to_i64(x.x), round_to_i64(x.y), round_to_i64(x.z))
    }
    #[inline(always)]
    fn from_fixed(f: I64Vec3, inverse_scale: f64) -> DVec3 {
        f.as_dvec3() * inverse_scale
    }
    #[inline(always)]
    fn fixed_add(a: I64Vec3, b: I64Vec3) -> I64Vec3 {
        a.wrapping_add(b)
    }
    #[inline(always)]
    fn fixed_sub(a: I64Vec3, b: I64Vec3) -> I64Vec3 {
        a.wrapping_sub(b)
    }
    fn tensor_from_fn(element: impl Fn(usize, usize) -> f64) -> DMat3 {
        let column = |c: usize| DVec3::new(element(0, c), element(1, c), element(2, c));
        DMat3::from_cols(column(0), column(1), column(2))
    }
    fn shell_volume(inner: f64, outer: f64) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * (outer.powi(3) - inner.powi(3))
    }
}

/// `x` rounded to the nearest integer, ties to even, for `|x| < 2^51`: adding `1.5 * 2^52`
/// leaves the integer in the low bits of the sum's mantissa. One addition instead of a
/// conversion instruction and the checks that make `as i64` saturate, in the pair loop's
/// innermost step.
#[inline(always)]
fn round_to_i64(x: f64) -> i64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    (x + SHIFT).to_bits() as i64 - SHIFT.to_bits() as i64
}
