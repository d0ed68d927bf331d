//! The effective inertia of each joint over its range: what gain fitting
//! ([`crate::RbfnnDobGains::for_arm`] etc.) and the discrete-time stability margins
//! ([`crate::stability_margins`]) are computed from.
//!
//! At a posture q, the acceleration joint i answers to its own torque with (all other torques
//! zero) is q̈_i = (M(q)⁻¹)_ii τ_i, so the inertia a joint-space feedback on joint i "sees" is
//!
//! M_eff,i(q) = 1 / (M(q)⁻¹)_ii   (M(q) of eq. (2)),
//!
//! never larger than the diagonal entry M_ii(q) (equal when joint i does not couple with the
//! others). A light distal joint coupled with a proximal one can have M_eff well below M_ii:
//! on the default arm's wrist M_44 ≈ 3.6 g·m² while M_eff,4 goes down to ≈ 2 g·m²
//! (`docs/paper-notes.md`, reading 7).
//!
//! The postures are a deterministic Halton set inside the joint limits: posture k
//! (k = 0 … [`FIT_POSTURES`] − 1) has coordinate i = lower_i + h_k,i (upper_i − lower_i), h_k,i
//! the radical inverse of k in the i-th prime base (2, 3, 5, 7, 11, …; the same sequence as the
//! RBF centres of [`crate::RbfNetwork::spread`]). k = 0 is the corner of all lower limits. The
//! set is the same on every machine and covers the box evenly for any joint count.

use nalgebra::{RealField, SMatrix, SVector};

use crate::error::Error;
use crate::model::Chain;
use crate::rbf::{radical_inverse, HALTON_PRIMES};

/// Number of postures sampled over the joint ranges, [`effective_inertia`].
///
/// A Halton set projects onto each joint's range as 512 distinct, evenly spread values, and
/// fills the joint box as evenly as a grid of 512^(1/N) points per joint (≈ 2.2 for 8 joints,
/// 8 for 3) without needing a power of N; its cost (512 mass matrices and Cholesky
/// factorisations) is paid once when gains are fitted or margins checked, never in the loop.
/// A posture between the samples can be worse than all of them.
pub const FIT_POSTURES: usize = 512;

/// The effective inertia M_eff,i = 1/(M⁻¹)_ii of each joint over the [`FIT_POSTURES`]
/// postures, kg·m², and the largest ratio M_ii / M_eff,i seen (≥ 1, dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectiveInertia<T: RealField + Copy, const N: usize> {
    /// Smallest M_eff,i over the postures, kg·m².
    pub min: SVector<T, N>,
    /// Largest M_eff,i over the postures, kg·m².
    pub max: SVector<T, N>,
    /// Largest M_ii / M_eff,i over the postures (1 for a joint that never couples).
    pub coupling: SVector<T, N>,
}

/// Posture `k` of the documented Halton set inside `chain`'s joint limits (module docs).
pub(crate) fn posture<T: RealField + Copy, const N: usize>(chain: &Chain<T, N>, k: usize) -> SVector<T, N> {
    SVector::from_fn(|i, _| {
        let base = HALTON_PRIMES.get(i).copied().unwrap_or(2);
        let h: T = nalgebra::convert(radical_inverse(k, base));
        chain.joints().get(i).map_or(T::zero(), |j| j.limits.lower + h * (j.limits.upper - j.limits.lower))
    })
}

/// The inertias of one posture, kg·m² (module docs).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PostureInertia<T: RealField + Copy, const N: usize> {
    /// M_ii(q).
    pub diag: SVector<T, N>,
    /// M_eff,i = 1/(M(q)⁻¹)_ii.
    pub eff: SVector<T, N>,
    /// M(q)⁻¹.
    pub inv: SMatrix<T, N, N>,
}

/// The inertias of `chain` at posture `q`.
///
/// Errors `SingularMassMatrix` if M(q) is not positive definite there.
pub(crate) fn at_posture<T: RealField + Copy, const N: usize>(
    chain: &Chain<T, N>,
    q: &SVector<T, N>,
) -> Result<PostureInertia<T, N>, Error> {
    let m = chain.mass_matrix(q);
    let diag = m.diagonal();
    let inv = m.cholesky().ok_or(Error::SingularMassMatrix)?.inverse();
    if !inv.iter().all(|x| x.is_finite()) {
        return Err(Error::SingularMassMatrix);
    }
    let mut eff = SVector::<T, N>::zeros();
    for (e, d) in eff.iter_mut().zip(inv.diagonal().iter()) {
        if *d <= T::zero() {
            return Err(Error::SingularMassMatrix);
        }
        *e = T::one() / *d;
    }
    Ok(PostureInertia { diag, eff, inv })
}

/// M_eff over the [`FIT_POSTURES`] postures of the joint ranges (module docs): min, max and the
/// largest coupling ratio M_ii / M_eff per joint.
///
/// Errors `SingularMassMatrix` if M(q) is not positive definite at some posture (a chain with a
/// massless distal link: give every link some inertia about its joint axis).
pub fn effective_inertia<T: RealField + Copy, const N: usize>(
    chain: &Chain<T, N>,
) -> Result<EffectiveInertia<T, N>, Error> {
    let mut min = SVector::<T, N>::zeros();
    let mut max = SVector::<T, N>::zeros();
    let mut coupling = SVector::<T, N>::repeat(T::one());
    for k in 0..FIT_POSTURES {
        let p = at_posture(chain, &posture(chain, k))?;
        let first = k == 0;
        min.zip_apply(&p.eff, |lo, e| *lo = if first { e } else { lo.min(e) });
        max.zip_apply(&p.eff, |hi, e| *hi = hi.max(e));
        coupling.zip_zip_apply(&p.diag, &p.eff, |c, d, e| *c = c.max(d / e));
    }
    Ok(EffectiveInertia { min, max, coupling })
}
