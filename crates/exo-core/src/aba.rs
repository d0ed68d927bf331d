//! Forward dynamics, eq. (7), by Featherstone's articulated-body algorithm (ABA): three
//! passes over the chain, O(N), without building or factoring M(q).
//!
//! In link frames (the frames of the RNEA in the dynamics module), with the joint motion
//! s_i = (a_i, 0) (a revolute joint about its frame origin), spatial velocity v_i, the
//! velocity-product acceleration c_i = v_i ×ₘ s_i q̇_i, the articulated inertia 𝕀ᴬ_i and the
//! bias force pᴬ_i (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, table 7.1):
//!
//! 1. outwards: v_i = X_i v_λ + s_i q̇_i, c_i, 𝕀ᴬ_i = 𝕀_i, pᴬ_i = v_i ×* 𝕀_i v_i;
//! 2. inwards: U_i = 𝕀ᴬ_i s_i, D_i = s_iᵀ U_i, u_i = τ_i − τ_f,i − s_iᵀ pᴬ_i; the parent gets
//!    X_iᵀ(𝕀ᴬ_i − U_i U_iᵀ / D_i)X_i and X_iᵀ(pᴬ_i + 𝕀ᵃ_i c_i + U_i u_i / D_i);
//! 3. outwards from a_0 = (0, −g): a'_i = X_i a_λ + c_i, q̈_i = (u_i − U_iᵀ a'_i)/D_i,
//!    a_i = a'_i + s_i q̈_i.

use nalgebra::{RealField, SVector, Vector3};

use crate::error::Error;
use crate::model::Chain;
use crate::spatial::{Articulated, JointRotation};

/// What the inward pass leaves per link for the outward pass.
#[derive(Clone, Copy)]
struct Pass<T: RealField + Copy> {
    /// Velocity-product acceleration c_i = v_i ×ₘ s_i q̇_i (angular, linear).
    c: (Vector3<T>, Vector3<T>),
    /// Bias force pᴬ_i = v_i ×* 𝕀_i v_i (moment, force), before the children are added.
    p: (Vector3<T>, Vector3<T>),
    /// U_i = 𝕀ᴬ_i s_i (moment, force).
    u_n: Vector3<T>,
    u_f: Vector3<T>,
    /// 1 / D_i.
    inv_d: T,
    /// u_i = τ_i − τ_f,i − s_iᵀ pᴬ_i.
    u: T,
}

impl<T: RealField + Copy, const N: usize> Chain<T, N> {
    /// Forward dynamics q̈ = M(q)⁻¹(τ − C(q, q̇)q̇ − G(q) − τ_f(q̇)), eq. (7), by the
    /// articulated-body algorithm, rad/s². Equals [`Chain::forward_dynamics_crba`] to rounding.
    ///
    /// Fails with [`Error::SingularMassMatrix`] if an articulated inertia D_i is not finite and
    /// > 0 (M(q) not positive definite).
    pub fn forward_dynamics_aba(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        tau: &SVector<T, N>,
    ) -> Result<SVector<T, N>, Error> {
        crate::dynamics::on_best_arch!(
            self,
            ForwardDynamicsAba { q: SVector<T, N> = *q, qd: SVector<T, N> = *qd, tau: SVector<T, N> = *tau }
                -> Result<SVector<T, N>, Error>,
            |c| c.forward_dynamics_aba_here(&q, &qd, &tau)
        )
    }

    /// [`Chain::forward_dynamics_aba`] on the instruction set of the caller.
    #[inline(always)]
    fn forward_dynamics_aba_here(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        tau: &SVector<T, N>,
    ) -> Result<SVector<T, N>, Error> {
        let e = self.joint_rotations(q);
        let z = Vector3::<T>::zeros();
        let u_tau = tau - self.friction(qd);
        let blank = Pass { c: (z, z), p: (z, z), u_n: z, u_f: z, inv_d: T::zero(), u: T::zero() };
        let mut pass = [blank; N];

        // Pass 1, outwards: velocities, velocity-product accelerations, bias forces.
        let (mut w, mut v) = (z, z);
        let links = e.iter().zip(self.joints.iter()).zip(self.body.iter()).zip(qd.as_slice());
        for (pi, (((ei, j), body), &qdi)) in pass.iter_mut().zip(links) {
            let sq = j.axis * qdi;
            v = ei.tr_mul(&(v + w.cross(&j.origin_xyz)));
            w = ei.tr_mul(&w) + sq;
            pi.c = (w.cross(&sq), v.cross(&sq));
            let (n, f) = body.apply(&w, &v);
            pi.p = (w.cross(&n) + v.cross(&f), w.cross(&f));
        }

        // Pass 2, inwards: articulated inertias and bias forces, each handed to the parent.
        let mut child_i = Articulated::zero();
        let mut child_p = (z, z);
        let links = e.iter().zip(self.joints.iter()).zip(self.body.iter()).zip(u_tau.iter());
        for (k, (pi, (((ei, j), body), &ti))) in pass.iter_mut().zip(links).enumerate().rev() {
            let mut ia = child_i;
            ia.add_rigid(body);
            let pa = (pi.p.0 + child_p.0, pi.p.1 + child_p.1);
            pi.u_n = ia.a * j.axis;
            pi.u_f = ia.b.tr_mul(&j.axis);
            let d = j.axis.dot(&pi.u_n);
            if !(d.is_finite() && d > T::zero()) {
                return Err(Error::SingularMassMatrix);
            }
            pi.inv_d = T::one() / d;
            pi.u = ti - j.axis.dot(&pa.0);
            if k == 0 {
                break;
            }
            let small = ia.minus_rank_one(&pi.u_n, &pi.u_f, pi.inv_d);
            let (icn, icf) = small.apply(&pi.c.0, &pi.c.1);
            let ud = pi.u * pi.inv_d;
            let (n, f) = (pa.0 + icn + pi.u_n * ud, pa.1 + icf + pi.u_f * ud);
            child_i = small.in_parent_frame(ei, &j.origin_xyz);
            let fp = ei.mul(&f);
            child_p = (ei.mul(&n) + j.origin_xyz.cross(&fp), fp);
        }

        // Pass 3, outwards: accelerations from the base's a_0 = (0, −g).
        let mut qdd = SVector::<T, N>::zeros();
        let (mut aw, mut av) = (z, -self.gravity);
        let links = e.iter().zip(self.joints.iter()).zip(pass.iter());
        for (qddi, ((ei, j), pi)) in qdd.as_mut_slice().iter_mut().zip(links) {
            av = ei.tr_mul(&(av + aw.cross(&j.origin_xyz))) + pi.c.1;
            aw = ei.tr_mul(&aw) + pi.c.0;
            let a = (pi.u - pi.u_n.dot(&aw) - pi.u_f.dot(&av)) * pi.inv_d;
            aw += j.axis * a;
            *qddi = a;
        }
        Ok(qdd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::exoskeleton_arm;

    #[test]
    fn aba_matches_crba_on_the_default_arm() {
        let arm = exoskeleton_arm(1.75, 75.0).unwrap();
        let mut x = 0.37f64;
        let mut next = || {
            x = (x * 7919.0 + 0.123).fract();
            x * 4.0 - 2.0
        };
        for _ in 0..200 {
            let q = SVector::<f64, 4>::from_fn(|_, _| next());
            let qd = SVector::<f64, 4>::from_fn(|_, _| next() * 3.0);
            let tau = SVector::<f64, 4>::from_fn(|_, _| next() * 20.0);
            let a = arm.forward_dynamics_aba(&q, &qd, &tau).unwrap();
            let b = arm.forward_dynamics_crba(&q, &qd, &tau).unwrap();
            assert!((a - b).amax() <= 1e-9 * (1.0 + b.amax()), "{a} vs {b}");
        }
    }
}
