//! Discrete-time stability margins of a controller's gains on an arm at a control period dt.
//!
//! # The discrete model
//!
//! The closed loop runs the controller every dt with zero-order hold on τ_c
//! (`docs/paper-notes.md`, reading 7). Joint i is modelled as the double integrator
//! M_eff,i(q) q̈_i = τ_i with M_eff,i = 1/(M(q)⁻¹)_ii ([`crate::effective_inertia`]), and the
//! controller as the torque it applies *at once* to the sampled error e and velocity ė:
//! τ_i = −K_x e_i − K_v ė_i. Integrators (PID and computed-torque ∫e, the observer's D̂, the RBF
//! weights) move slowly compared with dt and are left out. The exact ZOH discretisation of
//! that loop, with a = dt² K_x / M_eff and b = dt K_v / M_eff, has the characteristic
//! polynomial
//!
//! z² + (a/2 + b − 2) z + (1 − b + a/2),
//!
//! whose roots are inside the unit circle (Jury) if and only if **b < 2** (the velocity loop:
//! the stability limit of a sampled velocity feedback, the dt·(M_kΛ + K_l + K)/M_k ≈ 2 of
//! reading 7) and **a < 2b** (the stiffness must not outrun the damping within one period).
//! The margin of one posture is min(2 / b, 2b / a), limit over actual: < 1 means past the
//! limit. A joint's margin is the smallest over the [`crate::FIT_POSTURES`] postures of the
//! joint ranges (where M_eff is smallest, and where it couples most), capped at
//! [`STABILITY_MARGIN_CAP`].
//!
//! The instantaneous gains of each controller ([`LoopGains`]):
//!
//! | controller | K_v (N·m·s/rad) | K_x (N·m/rad) |
//! |---|---|---|
//! | RBFNN-DOB, eq. (58) | M_k,ii Λ_i (from Ω, applied through M_k, reading 3) + K_l,i α_i + K_i (the K q̇ inside Q̂, eq. (54)) | K_l,i α_i Λ_i |
//! | PID | K_d,i | K_p,i |
//! | computed torque | K_d,i M_eff,i + D_i (the outer loop acts through the full model M(q)) | K_p,i M_eff,i |
//!
//! For the RBFNN-DOB the Ω term is M_k,ii(q)Λ_i ė_i with M_k,ii the diagonal of the *nominal*
//! model, while the plant answers with 1/M_eff,i: its share of b is dt Λ_i M_ii / M_eff,i, larger
//! than dt Λ_i where joints couple. The margins use the chain given as both nominal model and
//! plant; a heavier plant only raises them.

use nalgebra::{RealField, SVector};

use crate::controller::{ComputedTorqueGains, PidGains, RbfnnDobGains};
use crate::effective_inertia::{at_posture, posture};
use crate::error::Error;
use crate::model::Chain;
use crate::FIT_POSTURES;

/// The largest margin [`stability_margins`] reports (a joint without feedback has an infinite
/// one); dimensionless.
pub const STABILITY_MARGIN_CAP: f64 = 1e6;

/// The gains a controller applies at once to the sampled error of one joint (module docs).
pub trait LoopGains<T: RealField + Copy, const N: usize> {
    /// (K_v in N·m·s/rad, K_x in N·m/rad) of `joint` at a posture where the nominal diagonal
    /// inertia is `m_diag` = M_ii(q) and the effective inertia `m_eff` = 1/(M⁻¹)_ii, kg·m².
    fn loop_gains(&self, joint: usize, m_diag: T, m_eff: T) -> (T, T);

    /// Checks the gains are valid (the gain type's own `validate`).
    fn check(&self) -> Result<(), Error>;
}

fn at<T: RealField + Copy, const N: usize>(v: &SVector<T, N>, i: usize) -> T {
    v.get(i).copied().unwrap_or_else(T::zero)
}

impl<T: RealField + Copy, const N: usize> LoopGains<T, N> for RbfnnDobGains<T, N> {
    /// K_v = M_ii Λ + K_l α + K, K_x = K_l α Λ (eq. (58) with Ω of reading 3 and Q̂ of eq. (54)).
    fn loop_gains(&self, joint: usize, m_diag: T, _m_eff: T) -> (T, T) {
        let (lambda, k_l, alpha, k) =
            (at(&self.lambda, joint), at(&self.k_l, joint), at(&self.alpha, joint), at(&self.k_obs, joint));
        (m_diag * lambda + k_l * alpha + k, k_l * alpha * lambda)
    }

    fn check(&self) -> Result<(), Error> {
        self.validate()
    }
}

impl<T: RealField + Copy, const N: usize> LoopGains<T, N> for PidGains<T, N> {
    /// K_v = K_d, K_x = K_p.
    fn loop_gains(&self, joint: usize, _m_diag: T, _m_eff: T) -> (T, T) {
        (at(&self.kd, joint), at(&self.kp, joint))
    }

    fn check(&self) -> Result<(), Error> {
        self.validate()
    }
}

impl<T: RealField + Copy, const N: usize> LoopGains<T, N> for ComputedTorqueGains<T, N> {
    /// K_v = K_d M_eff + D, K_x = K_p M_eff (the outer loop acts through M(q)).
    fn loop_gains(&self, joint: usize, _m_diag: T, m_eff: T) -> (T, T) {
        (at(&self.kd, joint) * m_eff + at(&self.damping, joint), at(&self.kp, joint) * m_eff)
    }

    fn check(&self) -> Result<(), Error> {
        self.validate()
    }
}

/// The margin min(2/b, 2b/a) of one posture (module docs), capped at [`STABILITY_MARGIN_CAP`].
fn posture_margin<T: RealField + Copy>(b: T, a: T) -> T {
    let cap: T = nalgebra::convert(STABILITY_MARGIN_CAP);
    let two = T::one() + T::one();
    let velocity = if b > T::zero() { (two / b).min(cap) } else { cap };
    let position = if a > T::zero() { (two * b / a).min(cap) } else { cap };
    velocity.min(position)
}

/// Each joint's discrete-time stability margin for `gains` on `chain` at control period `dt`
/// (s): limit / actual of the discrete loop's damping b = dt K_v / M_eff and stiffness
/// a = dt² K_x / M_eff, min(2/b, 2b/a), the smallest over the joint ranges (module docs).
/// Below 1 the joint is past its limit (it chatters or diverges); [`crate::FIT_SAFETY`] is the
/// fraction of the limit the fitted gains use (margin ≥ 1 / FIT_SAFETY = 2).
///
/// Errors `InvalidGain` if a gain is invalid (the gain type's `validate`), `InvalidTimeStep` if
/// dt is not finite and > 0, `SingularMassMatrix` if M(q) is not positive definite at a sampled
/// posture.
pub fn stability_margins<T, const N: usize, G>(
    gains: &G,
    chain: &Chain<T, N>,
    dt: T,
) -> Result<SVector<T, N>, Error>
where
    T: RealField + Copy,
    G: LoopGains<T, N> + ?Sized,
{
    gains.check()?;
    if !(dt.is_finite() && dt > T::zero()) {
        return Err(Error::InvalidTimeStep);
    }
    let mut margins = SVector::<T, N>::repeat(nalgebra::convert(STABILITY_MARGIN_CAP));
    for k in 0..FIT_POSTURES {
        let (diag, eff) = at_posture(chain, &posture(chain, k))?;
        for (i, m) in margins.iter_mut().enumerate() {
            let (d, e) = (at(&diag, i), at(&eff, i));
            let (kv, kx) = gains.loop_gains(i, d, e);
            let b = dt * kv / e;
            let a = dt * dt * kx / e;
            *m = m.min(posture_margin(b, a));
        }
    }
    Ok(margins)
}
