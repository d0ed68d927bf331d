//! Spatial-algebra pieces shared by the dynamics algorithms (eqs. (1)–(7)): rigid-body and
//! articulated-body inertias about a frame origin, and joint rotations specialised for axes
//! along a coordinate axis (as pinocchio's `JointModelRX/RY/RZ`), the general axis kept.
//!
//! Conventions: a motion vector is (ω, v) with v the velocity of the frame origin, a force
//! (n, f) with n the moment about the frame origin; a child frame sits at `t` with orientation
//! `e` in its parent.

use nalgebra::{Matrix3, RealField, Vector3};

/// Rotation by `angle` about the unit vector `a` (Rodrigues' formula).
///
/// R = 1 + s [a]ₓ + (1 − c)[a]ₓ², and [a]ₓ² = a aᵀ − 1 for a unit a: c 1 + s [a]ₓ + (1 − c) a aᵀ.
#[inline(always)]
pub(crate) fn axis_rotation<T: RealField + Copy>(a: &Vector3<T>, s: T, c: T) -> Matrix3<T> {
    Matrix3::from_diagonal_element(c) + a.cross_matrix() * s + a * a.transpose() * (T::one() - c)
}

/// The kind of a joint axis, decided once at chain construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum AxisKind {
    /// ±x (index 0), ±y (1) or ±z (2): `negative` for the minus direction.
    Coordinate { index: u8, negative: bool },
    /// Any other unit axis (Rodrigues' formula).
    General,
}

impl AxisKind {
    /// The kind of the unit axis `a`: a coordinate axis when the other two components are
    /// exactly zero (then the component is ±1 after normalisation).
    pub(crate) fn of<T: RealField + Copy>(a: &Vector3<T>) -> Self {
        let z = T::zero();
        let kind = |index, v: T| Self::Coordinate { index, negative: v < z };
        if a.y == z && a.z == z {
            kind(0, a.x)
        } else if a.x == z && a.z == z {
            kind(1, a.y)
        } else if a.x == z && a.y == z {
            kind(2, a.z)
        } else {
            Self::General
        }
    }
}

/// A coordinate axis ±e_`index` as a type of its own: [`AxisKind::Coordinate`] for a chain
/// whose every joint has one ([`crate::Chain`] keeps them), so that the dynamics of such a chain
/// compile without the branch on the axis kind in every product. The same operations as that
/// variant's, so the same floats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CoordinateAxis {
    /// 0, 1 or 2: x, y or z.
    pub(crate) index: u8,
    /// The minus direction.
    pub(crate) negative: bool,
}

/// The products of a joint axis the dynamics need: by an [`AxisKind`] (any axis) or a
/// [`CoordinateAxis`] (a chain of coordinate axes only). `a` is the unit axis itself.
pub(crate) trait JointAxis: Copy {
    /// a·v.
    fn scale<T: RealField + Copy>(self, a: &Vector3<T>, v: T) -> Vector3<T>;
    /// a·x.
    fn dot<T: RealField + Copy>(self, a: &Vector3<T>, x: &Vector3<T>) -> T;
    /// w × (a·v).
    fn cross<T: RealField + Copy>(self, a: &Vector3<T>, w: &Vector3<T>, v: T) -> Vector3<T>;
    /// m·a.
    fn apply<T: RealField + Copy>(self, a: &Vector3<T>, m: &Matrix3<T>) -> Vector3<T>;
}

impl CoordinateAxis {
    /// The rotation about this axis by an angle of sine `s` and cosine `c` (the axis's sign
    /// folded into the sine).
    #[inline(always)]
    pub(crate) fn rotation<T: RealField + Copy>(self, s: T, c: T) -> CoordinateRotation<T> {
        CoordinateRotation { index: self.index, s: if self.negative { -s } else { s }, c }
    }
}

impl JointAxis for CoordinateAxis {
    /// a·v: one non-zero component.
    #[inline(always)]
    fn scale<T: RealField + Copy>(self, _a: &Vector3<T>, v: T) -> Vector3<T> {
        let v = if self.negative { -v } else { v };
        let z = T::zero();
        match self.index {
            0 => Vector3::new(v, z, z),
            1 => Vector3::new(z, v, z),
            _ => Vector3::new(z, z, v),
        }
    }

    /// a·x: one component of x, its sign.
    #[inline(always)]
    fn dot<T: RealField + Copy>(self, _a: &Vector3<T>, x: &Vector3<T>) -> T {
        let v = x[usize::from(self.index).min(2)];
        if self.negative {
            -v
        } else {
            v
        }
    }

    /// w × (a·v): two products.
    #[inline(always)]
    fn cross<T: RealField + Copy>(self, _a: &Vector3<T>, w: &Vector3<T>, v: T) -> Vector3<T> {
        let v = if self.negative { -v } else { v };
        let z = T::zero();
        match self.index {
            0 => Vector3::new(z, w.z * v, -(w.y * v)),
            1 => Vector3::new(-(w.z * v), z, w.x * v),
            _ => Vector3::new(w.y * v, -(w.x * v), z),
        }
    }

    /// m·a: a column of m, its sign.
    #[inline(always)]
    fn apply<T: RealField + Copy>(self, _a: &Vector3<T>, m: &Matrix3<T>) -> Vector3<T> {
        let col = m.column(usize::from(self.index).min(2)).into_owned();
        if self.negative {
            -col
        } else {
            col
        }
    }
}

impl JointAxis for AxisKind {
    #[inline(always)]
    fn scale<T: RealField + Copy>(self, a: &Vector3<T>, v: T) -> Vector3<T> {
        match self {
            Self::Coordinate { index, negative } => CoordinateAxis { index, negative }.scale(a, v),
            Self::General => a * v,
        }
    }

    #[inline(always)]
    fn dot<T: RealField + Copy>(self, a: &Vector3<T>, x: &Vector3<T>) -> T {
        match self {
            Self::Coordinate { index, negative } => CoordinateAxis { index, negative }.dot(a, x),
            Self::General => a.dot(x),
        }
    }

    #[inline(always)]
    fn cross<T: RealField + Copy>(self, a: &Vector3<T>, w: &Vector3<T>, v: T) -> Vector3<T> {
        match self {
            Self::Coordinate { index, negative } => CoordinateAxis { index, negative }.cross(a, w, v),
            Self::General => w.cross(&(a * v)),
        }
    }

    #[inline(always)]
    fn apply<T: RealField + Copy>(self, a: &Vector3<T>, m: &Matrix3<T>) -> Vector3<T> {
        match self {
            Self::Coordinate { index, negative } => CoordinateAxis { index, negative }.apply(a, m),
            Self::General => m * a,
        }
    }
}

/// The rotation E = R0·Rot(a, q) of a joint frame in its parent frame at one configuration, in
/// the form whose products are cheapest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Rotation<T: RealField + Copy> {
    /// R0 = 1 and a = ±e_`index`: the rotation about that coordinate axis by an angle of sine
    /// `s` (the axis's sign folded in) and cosine `c`. A product with it mixes two components
    /// (4 products instead of 9, as pinocchio's `JointModelRX/RY/RZ`).
    Coordinate { index: u8, s: T, c: T },
    /// Any other rotation, as its matrix.
    Matrix(Matrix3<T>),
}

impl<T: RealField + Copy> Rotation<T> {
    /// E at sin q = `s`, cos q = `c` for a joint whose fixed rotation is `r0` and axis `axis` of
    /// kind `kind`; `unrotated` when r0 is exactly the identity.
    #[inline(always)]
    pub(crate) fn of_joint(
        kind: AxisKind,
        axis: &Vector3<T>,
        r0: &Matrix3<T>,
        unrotated: bool,
        s: T,
        c: T,
    ) -> Self {
        match kind {
            AxisKind::Coordinate { index, negative } if unrotated => {
                let CoordinateRotation { index, s, c } = CoordinateAxis { index, negative }.rotation(s, c);
                Self::Coordinate { index, s, c }
            }
            _ => Self::Matrix(joint_rotation(kind, axis, r0, s, c)),
        }
    }

    /// The matrix E.
    #[inline(always)]
    pub(crate) fn matrix(&self) -> Matrix3<T> {
        match *self {
            Self::Coordinate { index, s, c } => joint_rotation(
                AxisKind::Coordinate { index, negative: false },
                &Vector3::zeros(),
                &Matrix3::identity(),
                s,
                c,
            ),
            Self::Matrix(e) => e,
        }
    }
}

/// The rotation about a coordinate axis as a type of its own: [`Rotation::Coordinate`] for a
/// chain whose every joint is an unrotated coordinate axis (see [`CoordinateAxis`]). The same
/// operations as that variant's, so the same floats.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CoordinateRotation<T: RealField + Copy> {
    /// 0, 1 or 2: about x, y or z.
    pub(crate) index: u8,
    /// sin q, the axis's sign folded in.
    pub(crate) s: T,
    /// cos q.
    pub(crate) c: T,
}

/// The products of a joint rotation E the dynamics need: by a [`Rotation`] (any joint) or a
/// [`CoordinateRotation`] (a chain of unrotated coordinate axes only).
pub(crate) trait JointRotation<T: RealField + Copy>: Copy {
    /// E·v.
    fn mul(&self, v: &Vector3<T>) -> Vector3<T>;
    /// Eᵀ·v.
    fn tr_mul(&self, v: &Vector3<T>) -> Vector3<T>;
    /// E·K·Eᵀ.
    fn sandwich(&self, k: &Matrix3<T>) -> Matrix3<T>;
}

impl<T: RealField + Copy> JointRotation<T> for CoordinateRotation<T> {
    #[inline(always)]
    fn mul(&self, v: &Vector3<T>) -> Vector3<T> {
        rotate(self.index, self.s, self.c, v)
    }

    #[inline(always)]
    fn tr_mul(&self, v: &Vector3<T>) -> Vector3<T> {
        rotate(self.index, -self.s, self.c, v)
    }

    #[inline(always)]
    fn sandwich(&self, k: &Matrix3<T>) -> Matrix3<T> {
        let Self { index, s, c } = *self;
        // K·Eᵀ column by column (Eᵀ's columns are E's rows), then E on each column.
        let col = |j: usize| k.column(j).into_owned();
        let (k0, k1, k2) = (col(0), col(1), col(2));
        let ket = match index {
            0 => [k0, k1 * c - k2 * s, k1 * s + k2 * c],
            1 => [k0 * c + k2 * s, k1, k2 * c - k0 * s],
            _ => [k0 * c - k1 * s, k0 * s + k1 * c, k2],
        };
        let [p0, p1, p2] = &ket;
        Matrix3::from_columns(&[rotate(index, s, c, p0), rotate(index, s, c, p1), rotate(index, s, c, p2)])
    }
}

impl<T: RealField + Copy> JointRotation<T> for Rotation<T> {
    #[inline(always)]
    fn mul(&self, v: &Vector3<T>) -> Vector3<T> {
        match *self {
            Self::Coordinate { index, s, c } => CoordinateRotation { index, s, c }.mul(v),
            Self::Matrix(e) => e * v,
        }
    }

    #[inline(always)]
    fn tr_mul(&self, v: &Vector3<T>) -> Vector3<T> {
        match *self {
            Self::Coordinate { index, s, c } => CoordinateRotation { index, s, c }.tr_mul(v),
            Self::Matrix(e) => e.transpose() * v,
        }
    }

    #[inline(always)]
    fn sandwich(&self, k: &Matrix3<T>) -> Matrix3<T> {
        match *self {
            Self::Coordinate { index, s, c } => CoordinateRotation { index, s, c }.sandwich(k),
            Self::Matrix(e) => e * (k * e.transpose()),
        }
    }
}

/// The rotation about coordinate axis `index` by an angle of sine `s` and cosine `c`, applied
/// to `v`.
#[inline(always)]
fn rotate<T: RealField + Copy>(index: u8, s: T, c: T, v: &Vector3<T>) -> Vector3<T> {
    match index {
        // Rx = [1 0 0; 0 c −s; 0 s c].
        0 => Vector3::new(v.x, c * v.y - s * v.z, s * v.y + c * v.z),
        // Ry = [c 0 s; 0 1 0; −s 0 c].
        1 => Vector3::new(c * v.x + s * v.z, v.y, c * v.z - s * v.x),
        // Rz = [c −s 0; s c 0; 0 0 1].
        _ => Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z),
    }
}

/// E = R0·Rot(axis, q) from s = sin q, c = cos q: for a coordinate axis only two columns of R0
/// mix (12 flops instead of a 3×3 product and Rodrigues' ≈ 75).
#[inline(always)]
pub(crate) fn joint_rotation<T: RealField + Copy>(
    kind: AxisKind,
    axis: &Vector3<T>,
    r0: &Matrix3<T>,
    s: T,
    c: T,
) -> Matrix3<T> {
    match kind {
        AxisKind::Coordinate { index, negative } => {
            let s = if negative { -s } else { s };
            let (c0, c1, c2) =
                (r0.column(0).into_owned(), r0.column(1).into_owned(), r0.column(2).into_owned());
            match index {
                // Rx = [1 0 0; 0 c −s; 0 s c].
                0 => Matrix3::from_columns(&[c0, c1 * c + c2 * s, c2 * c - c1 * s]),
                // Ry = [c 0 s; 0 1 0; −s 0 c].
                1 => Matrix3::from_columns(&[c0 * c - c2 * s, c1, c0 * s + c2 * c]),
                // Rz = [c −s 0; s c 0; 0 0 1].
                _ => Matrix3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, c2]),
            }
        }
        AxisKind::General => r0 * axis_rotation(axis, s, c),
    }
}

/// Spatial inertia of a rigid body about a frame origin: mass m, first moment h = m·c, rotational
/// inertia I_o about the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Inertia<T: RealField + Copy> {
    /// Mass, kg.
    pub(crate) m: T,
    /// First moment m·c, kg·m.
    pub(crate) h: Vector3<T>,
    /// Rotational inertia about the origin, kg·m².
    pub(crate) io: Matrix3<T>,
}

impl<T: RealField + Copy> Inertia<T> {
    pub(crate) fn zero() -> Self {
        Self { m: T::zero(), h: Vector3::zeros(), io: Matrix3::zeros() }
    }

    /// A body of mass `m` with centre of mass `com` and inertia `ic` about the centre of mass
    /// (parallel-axis theorem: I_o = I_c − m [c]ₓ²).
    pub(crate) fn of_body(m: T, com: &Vector3<T>, ic: &Matrix3<T>) -> Self {
        let cx = com.cross_matrix();
        Self { m, h: com * m, io: ic - cx * cx * m }
    }

    #[inline(always)]
    pub(crate) fn add(&self, o: &Self) -> Self {
        Self { m: self.m + o.m, h: self.h + o.h, io: self.io + o.io }
    }

    /// 𝕀·[ω; v] = [I_o ω + h × v; m v − h × ω].
    #[inline(always)]
    pub(crate) fn apply(&self, w: &Vector3<T>, v: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
        (self.io * w + self.h.cross(v), v * self.m - self.h.cross(w))
    }

    /// Expresses an inertia given about a child frame's origin in the parent frame, about the
    /// parent's origin; the child frame sits at `t` with orientation `e` in the parent.
    #[inline(always)]
    pub(crate) fn in_parent_frame(&self, e: &impl JointRotation<T>, t: &Vector3<T>) -> Self {
        let hp = e.mul(&self.h);
        let ip = e.sandwich(&self.io);
        // −[t]ₓ[h]ₓ − [h]ₓ[t]ₓ − m[t]ₓ² = (2 t·h + m t·t) 1 − h tᵀ − t hᵀ − m t tᵀ, with
        // [a]ₓ[b]ₓ = b aᵀ − (a·b) 1: outer products instead of three 3×3 matrix products.
        let th = t.dot(&hp);
        let diag = th + th + t.dot(t) * self.m;
        let mt = t * self.m;
        let shift = Matrix3::from_diagonal_element(diag) - hp * t.transpose() - t * (hp + mt).transpose();
        Self { m: self.m, h: hp + mt, io: ip + shift }
    }
}

/// A symmetric 6×6 spatial inertia [A B; Bᵀ C] acting on (ω, v) and giving (n, f): the
/// articulated-body inertia of Featherstone's algorithm (a rigid-body inertia is the case
/// A = I_o, B = [h]ₓ, C = m·1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Articulated<T: RealField + Copy> {
    pub(crate) a: Matrix3<T>,
    pub(crate) b: Matrix3<T>,
    pub(crate) c: Matrix3<T>,
}

impl<T: RealField + Copy> Articulated<T> {
    pub(crate) fn zero() -> Self {
        Self { a: Matrix3::zeros(), b: Matrix3::zeros(), c: Matrix3::zeros() }
    }

    #[cfg(test)]
    pub(crate) fn of_rigid(i: &Inertia<T>) -> Self {
        Self { a: i.io, b: i.h.cross_matrix(), c: Matrix3::from_diagonal_element(i.m) }
    }

    #[inline(always)]
    pub(crate) fn add_rigid(&mut self, i: &Inertia<T>) {
        self.a += i.io;
        self.b += i.h.cross_matrix();
        for k in 0..3 {
            if let Some(x) = self.c.get_mut((k, k)) {
                *x += i.m;
            }
        }
    }

    /// 𝕀·[ω; v] = [A ω + B v; Bᵀ ω + C v].
    #[inline(always)]
    pub(crate) fn apply(&self, w: &Vector3<T>, v: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
        (self.a * w + self.b * v, self.b.tr_mul(w) + self.c * v)
    }

    /// 𝕀 − u uᵀ / d for u = (u_n, u_f) (the articulated inertia passed to the parent).
    #[inline(always)]
    pub(crate) fn minus_rank_one(&self, un: &Vector3<T>, uf: &Vector3<T>, inv_d: T) -> Self {
        let (sn, sf) = (un * inv_d, uf * inv_d);
        Self {
            a: self.a - sn * un.transpose(),
            b: self.b - sn * uf.transpose(),
            c: self.c - sf * uf.transpose(),
        }
    }

    /// Xᵀ 𝕀 X: the inertia about the parent's origin in the parent frame, for a child at `t`
    /// with orientation `e`. Rotated blocks E·K·Eᵀ, then the shift by T = [t]ₓ:
    /// A' = A + T Bᵀ + (T Bᵀ)ᵀ − T C T, B' = B + T C, C' = C.
    #[inline(always)]
    pub(crate) fn in_parent_frame(&self, e: &Rotation<T>, t: &Vector3<T>) -> Self {
        let (a, b, c) = (e.sandwich(&self.a), e.sandwich(&self.b), e.sandwich(&self.c));
        let tx = t.cross_matrix();
        let tbt = tx * b.transpose();
        let tc = tx * c;
        Self { a: a + tbt + tbt.transpose() - tc * tx, b: b + tc, c }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn coordinate_rotations_match_rodrigues() {
        let r0 = Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner();
        for axis in [
            Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            -Vector3::x(),
            -Vector3::y(),
            -Vector3::z(),
            Vector3::new(0.6, 0.0, 0.8),
        ] {
            let kind = AxisKind::of(&axis);
            assert_eq!(kind == AxisKind::General, axis.x == 0.6);
            for q in [-3.0, -0.7, 0.0, 0.4, 2.9] {
                let (s, c) = f64::sin_cos(q);
                let fast = joint_rotation(kind, &axis, &r0, s, c);
                let slow = r0 * axis_rotation(&axis, s, c);
                assert!((fast - slow).amax() < 1e-15, "axis {axis:?} q {q}");
            }
        }
    }

    #[test]
    fn articulated_transform_matches_rigid_transform() {
        let i = Inertia::of_body(
            1.3,
            &Vector3::new(0.1, -0.05, 0.2),
            &Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, 0.002, 0.0, 0.002, 0.025),
        );
        let t = Vector3::new(0.3, 0.1, -0.2);
        let general = Rotation::Matrix(Rotation3::from_euler_angles(0.4, 0.2, -0.9).into_inner());
        let (s, c) = f64::sin_cos(0.7);
        for e in
            [general, Rotation::Coordinate { index: 0, s, c }, Rotation::Coordinate { index: 2, s: -s, c }]
        {
            let rigid = Articulated::of_rigid(&i.in_parent_frame(&e, &t));
            let art = Articulated::of_rigid(&i).in_parent_frame(&e, &t);
            assert!((rigid.a - art.a).amax() < 1e-15);
            assert!((rigid.b - art.b).amax() < 1e-15);
            assert!((rigid.c - art.c).amax() < 1e-15);
        }
    }

    /// A coordinate rotation's products equal those of its matrix; with the identity as the
    /// fixed rotation they are the same floating-point operations, so the results are equal
    /// (up to the sign of a zero).
    #[test]
    fn coordinate_rotation_products_equal_the_matrix_products() {
        let v = Vector3::new(0.31, -1.7, 2.3);
        let k = Matrix3::new(0.9, -0.2, 0.4, 0.3, 1.1, -0.6, 0.05, 0.7, 1.4);
        for axis in [Vector3::x(), Vector3::y(), Vector3::z(), -Vector3::x(), -Vector3::y(), -Vector3::z()] {
            let kind = AxisKind::of(&axis);
            for q in [-2.9, -0.4, 0.0, 1.3] {
                let (s, c) = f64::sin_cos(q);
                let fast = Rotation::of_joint(kind, &axis, &Matrix3::identity(), true, s, c);
                let slow = joint_rotation(kind, &axis, &Matrix3::identity(), s, c);
                assert!(matches!(fast, Rotation::Coordinate { .. }));
                assert_eq!(fast.matrix(), slow);
                assert_eq!(fast.mul(&v), slow * v);
                assert_eq!(fast.tr_mul(&v), slow.transpose() * v);
                assert_eq!(fast.sandwich(&k), slow * (k * slow.transpose()));
                assert_eq!(Rotation::Matrix(slow).sandwich(&k), slow * (k * slow.transpose()));
                // A fixed rotation that is not the identity keeps the matrix.
                let r0 = Rotation3::from_euler_angles(0.0, 0.0, 1e-300).into_inner();
                let other = Rotation::of_joint(kind, &axis, &r0, false, s, c);
                assert!(matches!(other, Rotation::Matrix(_)));
            }
        }
    }

    #[test]
    fn axis_products_equal_the_vector_products() {
        let w = Vector3::new(0.31, -1.7, 2.3);
        let m = Matrix3::new(0.9, -0.2, 0.4, 0.3, 1.1, -0.6, 0.05, 0.7, 1.4);
        let general = Vector3::new(0.6, 0.0, 0.8);
        for axis in
            [Vector3::x(), Vector3::y(), Vector3::z(), -Vector3::x(), -Vector3::y(), -Vector3::z(), general]
        {
            let kind = AxisKind::of(&axis);
            for v in [-1.5, 0.0, 2.25] {
                assert_eq!(kind.scale(&axis, v), axis * v);
                assert_eq!(kind.cross(&axis, &w, v), w.cross(&(axis * v)));
            }
            assert_eq!(kind.dot(&axis, &w), axis.dot(&w));
            assert_eq!(kind.apply(&axis, &m), m * axis);
        }
    }
}
