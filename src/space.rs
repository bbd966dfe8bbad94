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

use glam::{DMat2, DMat3, DQuat, DVec2, DVec3, I64Vec2, I64Vec3};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Index, IndexMut, Mul, Neg, Sub, SubAssign};

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::D2 {}
    impl Sealed for super::D3 {}
}

/// What vectors and angular quantities have in common: plain values (copied, compared, saved)
/// that add, subtract, negate and scale by a number.
pub trait Linear:
    Copy
    + Debug
    + serde::Serialize
    + serde::de::DeserializeOwned
    + Default
    + PartialEq
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
{
}

impl Linear for f64 {}
impl Linear for DVec2 {}
impl Linear for DVec3 {}

/// A spatial dimension: two ([`D2`]) or three ([`D3`]).
///
/// The trait is sealed: the crate's algorithms are written for exactly these two.
pub trait Space:
    sealed::Sealed + Copy + Debug + Default + PartialEq + Eq + Send + Sync + 'static
{
    /// The number of dimensions, `d`.
    const DIM: usize;
    /// A position, velocity or force.
    type Vector: Linear
        + Mul<Self::Vector, Output = Self::Vector>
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

    /// The number of rotational degrees of freedom of a rigid body: 1 in 2D, 3 in 3D.
    const ROTATIONAL_DIM: usize;
    /// An angular quantity (angular velocity, angular momentum, torque): a scalar (the
    /// out-of-plane component) in 2D, a vector in 3D.
    type Angular: Linear;
    /// The orientation of a rigid body, the rotation from its body frame to the box frame: an
    /// angle (radians, counter-clockwise) in 2D, a unit quaternion in 3D.
    type Rotation: Copy
        + Debug
        + serde::Serialize
        + serde::de::DeserializeOwned
        + PartialEq
        + Send
        + Sync;
    /// The principal moments of inertia of a rigid body (mass x length^2): one in 2D, three
    /// (about the body-frame axes) in 3D.
    type Inertia: Copy
        + Debug
        + serde::Serialize
        + serde::de::DeserializeOwned
        + PartialEq
        + Send
        + Sync;

    /// The rotation that leaves everything where it is.
    fn identity_rotation() -> Self::Rotation;
    /// The body-frame vector `v` seen in the box frame of a body with orientation `q`.
    fn rotate(q: Self::Rotation, v: Self::Vector) -> Self::Vector;
    /// `a x b`: the torque of force `b` at lever `a`, or the angular momentum of momentum `b` at
    /// `a` (the out-of-plane component in 2D).
    fn cross(a: Self::Vector, b: Self::Vector) -> Self::Angular;
    /// `w x r`: the velocity of a point at `r` from the axis of a body turning at `w`.
    fn angular_cross(w: Self::Angular, r: Self::Vector) -> Self::Vector;
    /// The scalar product of two angular quantities.
    fn angular_dot(a: Self::Angular, b: Self::Angular) -> f64;
    /// The box-frame angular quantity `a` in the body frame of orientation `q`.
    fn to_body_frame(q: Self::Rotation, a: Self::Angular) -> Self::Angular;
    /// The body-frame angular quantity `a` in the box frame.
    fn to_box_frame(q: Self::Rotation, a: Self::Angular) -> Self::Angular;
    /// The body-frame angular velocity of body-frame angular momentum `l`: `l_k / I_k`.
    fn angular_velocity_of(l: Self::Angular, inertia: Self::Inertia) -> Self::Angular;
    /// Whether every principal moment is positive and finite.
    fn inertia_is_valid(inertia: Self::Inertia) -> bool;
    /// The principal moments scaled by `factor`.
    fn scale_inertia(inertia: Self::Inertia, factor: f64) -> Self::Inertia;
    /// The free rotation of a rigid body over `dt` (no torque): its orientation and body-frame
    /// angular momentum afterwards. In 2D exact (`theta += l dt / I`); in 3D the symmetric
    /// splitting of Dullweber, Leimkuhler and McLachlan (J. Chem. Phys. 107, 5840 (1997)) in the
    /// axis order of NO_SQUISH (Miller et al., J. Chem. Phys. 116, 8649 (2002)): exact
    /// rotations about the body axes z, y, x, y, z for `dt/2, dt/2, dt, dt/2, dt/2`, each a
    /// product of unit quaternions, so the orientation stays a unit quaternion (renormalised to
    /// round-off); the scheme is symplectic and time-reversible.
    fn free_rotation(
        q: Self::Rotation,
        l: Self::Angular,
        inertia: Self::Inertia,
        dt: f64,
    ) -> (Self::Rotation, Self::Angular);
    /// The principal moments of inertia of unit masses at `points` (about the origin) and the
    /// rotation from the principal frame to the frame of `points`; `None` in 3D when the points
    /// are collinear, where a moment vanishes. Points already in their principal frame to
    /// round-off (in 3D, off-diagonal inertia within `1e-13` of the largest moment) give the
    /// identity, so that points turned into the frame this returns give it back unchanged.
    fn principal_axes(points: &[Self::Vector]) -> Option<(Self::Inertia, Self::Rotation)>;
    /// The inverse rotation.
    fn inverse_rotation(q: Self::Rotation) -> Self::Rotation;
    /// A rotation drawn uniformly (Haar measure) from two or four standard normal variates
    /// `g` (2D: the angle of `(g[0], g[1])`; 3D: the normalised quaternion `g`).
    fn rotation_from_normals(g: [f64; 4]) -> Self::Rotation;
    /// The numbers that make up a rotation (the angle; the quaternion's x, y, z, w).
    fn rotation_components(q: Self::Rotation) -> impl IntoIterator<Item = f64>;
    /// The components of an angular quantity.
    fn angular_components(a: Self::Angular) -> impl IntoIterator<Item = f64>;
    /// The angular quantity of [`ROTATIONAL_DIM`](Self::ROTATIONAL_DIM) components (the inverse
    /// of [`angular_components`](Self::angular_components)).
    fn angular_from_components(components: &[f64]) -> Self::Angular;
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

    const ROTATIONAL_DIM: usize = 1;
    type Angular = f64;
    type Rotation = f64;
    type Inertia = f64;

    fn identity_rotation() -> f64 {
        0.0
    }
    #[inline]
    fn rotate(q: f64, v: DVec2) -> DVec2 {
        DVec2::from_angle(q).rotate(v)
    }
    #[inline]
    fn cross(a: DVec2, b: DVec2) -> f64 {
        a.perp_dot(b)
    }
    #[inline]
    fn angular_cross(w: f64, r: DVec2) -> DVec2 {
        r.perp() * w
    }
    fn angular_dot(a: f64, b: f64) -> f64 {
        a * b
    }
    fn to_body_frame(_: f64, a: f64) -> f64 {
        a
    }
    fn to_box_frame(_: f64, a: f64) -> f64 {
        a
    }
    fn angular_velocity_of(l: f64, inertia: f64) -> f64 {
        l / inertia
    }
    fn inertia_is_valid(inertia: f64) -> bool {
        inertia.is_finite() && inertia > 0.0
    }
    fn scale_inertia(inertia: f64, factor: f64) -> f64 {
        inertia * factor
    }
    fn free_rotation(q: f64, l: f64, inertia: f64, dt: f64) -> (f64, f64) {
        (q + l / inertia * dt, l)
    }
    fn principal_axes(points: &[DVec2]) -> Option<(f64, f64)> {
        Some((points.iter().map(|p| p.length_squared()).sum(), 0.0))
    }
    fn inverse_rotation(q: f64) -> f64 {
        -q
    }
    fn rotation_from_normals(g: [f64; 4]) -> f64 {
        g[1].atan2(g[0])
    }
    fn rotation_components(q: f64) -> impl IntoIterator<Item = f64> {
        [q]
    }
    fn angular_components(a: f64) -> impl IntoIterator<Item = f64> {
        [a]
    }
    fn angular_from_components(components: &[f64]) -> f64 {
        components[0]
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

    const ROTATIONAL_DIM: usize = 3;
    type Angular = DVec3;
    type Rotation = DQuat;
    type Inertia = DVec3;

    fn identity_rotation() -> DQuat {
        DQuat::IDENTITY
    }
    #[inline]
    fn rotate(q: DQuat, v: DVec3) -> DVec3 {
        q * v
    }
    #[inline]
    fn cross(a: DVec3, b: DVec3) -> DVec3 {
        a.cross(b)
    }
    #[inline]
    fn angular_cross(w: DVec3, r: DVec3) -> DVec3 {
        w.cross(r)
    }
    fn angular_dot(a: DVec3, b: DVec3) -> f64 {
        a.dot(b)
    }
    fn to_body_frame(q: DQuat, a: DVec3) -> DVec3 {
        q.conjugate() * a
    }
    fn to_box_frame(q: DQuat, a: DVec3) -> DVec3 {
        q * a
    }
    fn angular_velocity_of(l: DVec3, inertia: DVec3) -> DVec3 {
        l / inertia
    }
    fn inertia_is_valid(inertia: DVec3) -> bool {
        inertia.is_finite() && inertia.min_element() > 0.0
    }
    fn scale_inertia(inertia: DVec3, factor: f64) -> DVec3 {
        inertia * factor
    }
    fn free_rotation(q: DQuat, l: DVec3, inertia: DVec3, dt: f64) -> (DQuat, DVec3) {
        let half = 0.5 * dt;
        let (mut q, mut l) = (q, l);
        for (axis, tau) in [(2, half), (1, half), (0, dt), (1, half), (2, half)] {
            // Turning the body by theta about its own axis turns its view of the fixed
            // angular momentum by -theta.
            let theta = l[axis] / inertia[axis] * tau;
            let turn = match axis {
                0 => DQuat::from_rotation_x(theta),
                1 => DQuat::from_rotation_y(theta),
                _ => DQuat::from_rotation_z(theta),
            };
            q *= turn;
            l = turn.conjugate() * l;
        }
        (q.normalize(), l)
    }
    fn principal_axes(points: &[DVec3]) -> Option<(DVec3, DQuat)> {
        let mut tensor = [[0.0; 3]; 3];
        for p in points {
            let r2 = p.length_squared();
            for (i, row) in tensor.iter_mut().enumerate() {
                for (j, t) in row.iter_mut().enumerate() {
                    *t += if i == j { r2 } else { 0.0 } - p[i] * p[j];
                }
            }
        }
        // Points already in their principal frame to round-off keep it: the identity. Points
        // turned into the frame found by the Jacobi rotations (converged to off-diagonal
        // elements below 1e-15 of the diagonal) carry a few ulps of rounding in each
        // coordinate, so their tensor's off-diagonal elements are a few eps of the moments,
        // at the Jacobi tolerance itself; without the margin of this test they would be
        // turned again by ~1e-15 rad, and a shape read back would not be the shape written.
        let off = tensor[0][1]
            .abs()
            .max(tensor[0][2].abs())
            .max(tensor[1][2].abs());
        let diagonal = DVec3::new(tensor[0][0], tensor[1][1], tensor[2][2]);
        let (moments, frame) = if off <= ALREADY_PRINCIPAL * diagonal.max_element() {
            (diagonal, DQuat::IDENTITY)
        } else {
            let (moments, axes) = symmetric_eigen(tensor);
            (moments, DQuat::from_mat3(&axes))
        };
        let scale = moments.max_element();
        if scale.is_nan() || scale <= 0.0 || moments.min_element() <= 1e-12 * scale {
            return None;
        }
        Some((moments, frame))
    }
    fn inverse_rotation(q: DQuat) -> DQuat {
        q.conjugate()
    }
    fn rotation_from_normals(g: [f64; 4]) -> DQuat {
        DQuat::from_xyzw(g[0], g[1], g[2], g[3]).normalize()
    }
    fn rotation_components(q: DQuat) -> impl IntoIterator<Item = f64> {
        q.to_array()
    }
    fn angular_components(a: DVec3) -> impl IntoIterator<Item = f64> {
        a.to_array()
    }
    fn angular_from_components(components: &[f64]) -> DVec3 {
        DVec3::from_slice(components)
    }
}

/// The largest off-diagonal element of an inertia tensor, relative to its largest diagonal
/// element, for which [`D3::principal_axes`] takes the points to be in their principal frame
/// already: ~500 eps, far above the rounding of points turned into that frame (a few eps) and
/// far below any off-diagonal inertia that matters (the moments it leaves out are of its
/// square).
const ALREADY_PRINCIPAL: f64 = 1e-13;

/// The eigenvalues of a symmetric 3x3 matrix and a proper rotation whose columns are the
/// eigenvectors (cyclic Jacobi rotations, converged to round-off).
fn symmetric_eigen(mut a: [[f64; 3]; 3]) -> (DVec3, DMat3) {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        let diag = a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2);
        if off <= 1e-30 * diag || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for row in &mut a {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (row_p, row_q) = (a[p], a[q]);
            for (k, (&apk, &aqk)) in row_p.iter().zip(&row_q).enumerate() {
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let column = |c: usize| DVec3::new(v[0][c], v[1][c], v[2][c]);
    let mut axes = DMat3::from_cols(column(0), column(1), column(2));
    if axes.determinant() < 0.0 {
        axes.z_axis = -axes.z_axis;
    }
    (DVec3::new(a[0][0], a[1][1], a[2][2]), axes)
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
