//! Discrete-time stability margins of a controller's gains on an arm at a control period dt.
//!
//! # The discrete model
//!
//! The closed loop runs the controller every dt with zero-order hold on τ_c
//! (`docs/paper-notes.md`, reading 7). The arm is M(q) q̈ = τ at a frozen posture q (eq. (1)
//! without its slow terms), and the controller is the torque it applies *at once* to the
//! sampled error e and velocity ė ([`LoopGains`]). Integrators (PID and computed-torque ∫e, the
//! observer's D̂, the RBF weights) move slowly compared with dt and are left out of it; the PID's
//! integral loop is checked in continuous time ("The PID's integral", below); the network's
//! weights are in the loop model of [`crate::hardware_margins`].
//!
//! **One joint.** For m q̈ = τ with τ = −K_x e − K_v ė, the exact ZOH discretisation with
//! a = dt² K_x / m and b = dt K_v / m has the characteristic polynomial
//! z² + (a/2 + b − 2) z + (1 − b + a/2), whose roots are inside the unit circle (Jury) if and
//! only if **b < 2** (the velocity loop: the stability limit of a sampled velocity feedback,
//! the dt·(M_kΛ + K_l + K)/M_k ≈ 2 of reading 7) and **a < 2b**, i.e. K_x dt < 2 K_v (the
//! stiffness must not outrun the damping within one period; independent of m).
//!
//! **Coupled joints.** The velocity loop is ė ← (I − B) ė with B = dt M⁻¹K_v (K_v diagonal),
//! whose eigenvalues are those of the symmetric S = dt K_v^½ M⁻¹ K_v^½: real, ≥ 0, and all
//! must be < 2. Per joint j, exo takes
//!
//! b_j = max(S_jj, λ_max(S) · w_j),  w_j = u_j² / max_i u_i²,
//!
//! with u the eigenvector of λ_max(S) (power iteration). S_jj = dt K_v,j / M_eff,j is the
//! one-joint loop with the effective inertia M_eff,j = 1/(M⁻¹)_jj ([`crate::effective_inertia`]);
//! the second term charges the fastest coupled mode to the joints that move in it, in full to
//! the one that moves most. Some b_j ≥ 2 if and only if λ_max(S) ≥ 2, so "every margin ≥ 1"
//! is exactly "the sampled velocity loop of the whole arm is stable" at that posture, and the
//! joint with the smallest margin is the one to slow down.
//!
//! The margin of a joint at a posture is min(2 / b_j, 2 K_v,j / (dt K_x,j)) (for the PID also its
//! integral loop, below), limit over actual:
//! < 1 means past the limit. A joint's margin is the smallest over the
//! [`crate::FIT_POSTURES`] postures of the joint ranges, capped at [`STABILITY_MARGIN_CAP`].
//!
//! **The PID's integral.** The integrator is slow next to dt but not next to the loop: with
//! K_i ∫e the joint is m s³ + K_d s² + K_p s + K_i (continuous time, ω ≪ 1/dt), stable
//! (Routh–Hurwitz) if and only if **m K_i < K_d K_p**. The inertia m a joint's feedback moves
//! lies between M_eff,j (the other joints free) and M_jj (the other joints held), and the
//! condition is hardest at the larger, so the PID's margin also takes K_d K_p / (M_jj K_i) at
//! each posture. Scaling all three gains by one factor s scales that limit by s: a PID whose
//! velocity loop was slowed down that way can lose its integral loop (the fit,
//! [`crate::PidGains::for_arm`], lowers K_i alone there).
//!
//! The gains each controller applies at once:
//!
//! | controller | K_v, through M⁻¹ (N·m·s/rad) | K_x (N·m/rad) |
//! |---|---|---|
//! | RBFNN-DOB, eq. (58) | M_k,jj(q) Λ_j (from Ω, reading 3) + K_l,j α_j + K_j (the K q̇ inside Q̂, eq. (54)) | K_l,j α_j Λ_j |
//! | PID | K_d,j | K_p,j (and the integral loop K_d,j K_p,j / (M_jj K_i,j), above) |
//! | computed torque | D_j; the outer loop's K_d acts through the model, M⁻¹(M K_d) = K_d, and adds dt K_d,j to b_j | M_eff,j K_p,j (and K_v = D_j + M_eff,j K_d,j in the stiffness term) |
//!
//! For the RBFNN-DOB, M_k is the diagonal of the *nominal* model while the plant answers with
//! M⁻¹: where joints couple (M_jj / M_eff,j ≫ 1) the Λ part alone can pass the limit. The
//! margins use the chain given as both nominal model and plant; a heavier plant only raises
//! them.

use nalgebra::{RealField, SMatrix, SVector};

use crate::controller::{ComputedTorqueGains, PidGains, RbfnnDobGains};
use crate::effective_inertia::{at_posture, posture, PostureInertia};
use crate::error::{check_time_step, Error};
use crate::model::Chain;
use crate::FIT_POSTURES;

/// The largest margin [`stability_margins`] reports (a joint without feedback has an infinite
/// one); dimensionless.
pub const STABILITY_MARGIN_CAP: f64 = 1e6;

/// Power-iteration steps for λ_max(S) (module docs). The Rayleigh quotient errs by the square
/// of the eigenvector's error, which shrinks by λ₂/λ₁ per step: 64 steps resolve any mode that
/// is 10 % faster than the next to < 10⁻⁵, and a nearly degenerate pair shares the charge.
const POWER_STEPS: usize = 64;

/// The discrete loop of one joint of a controller (module docs).
pub trait LoopGains<T: RealField + Copy, const N: usize> {
    /// K_v of `joint` acting through M⁻¹ (N·m·s/rad) at a posture where its nominal diagonal
    /// inertia is `m_diag` = M_jj(q), kg·m².
    fn plant_damping(&self, joint: usize, m_diag: T) -> T;

    /// The velocity feedback of `joint` that acts through the nominal model and so is a rate
    /// already (1/s): computed torque's K_d; 0 for the others.
    fn model_rate(&self, joint: usize) -> T {
        let _ = joint;
        T::zero()
    }

    /// The stiffness limit 2 K_v / (dt K_x) of `joint` (dimensionless) at a posture with
    /// diagonal inertia `m_diag` and effective inertia `m_eff` (kg·m²), control period `dt` (s).
    fn position_margin(&self, joint: usize, m_diag: T, m_eff: T, dt: T) -> T;

    /// The position feedback K_x of `joint` that acts through M⁻¹, N·m/rad (the loop model of
    /// [`crate::hardware_margins`]): the RBFNN-DOB's K_l α Λ, the PID's K_p; 0 by default.
    fn stiffness(&self, joint: usize) -> T {
        let _ = joint;
        T::zero()
    }

    /// The integral feedback K_i of `joint` that acts through M⁻¹, N·m/(rad·s): the PID's K_i;
    /// 0 by default.
    fn integral(&self, joint: usize) -> T {
        let _ = joint;
        T::zero()
    }

    /// The position feedback that acts through the nominal model, a rate already (1/s²):
    /// computed torque's K_p; 0 by default.
    fn model_stiffness(&self, joint: usize) -> T {
        let _ = joint;
        T::zero()
    }

    /// The integral feedback that acts through the nominal model (1/s³): computed torque's
    /// K_i; 0 by default.
    fn model_integral(&self, joint: usize) -> T {
        let _ = joint;
        T::zero()
    }

    /// The adaptive network's loop of `joint` (the RBFNN-DOB's weights, eq. (59)), as
    /// (g_x, g_v, ℓ): its output ω̂ᵀΦ answers the errors through the leaky integrator
    /// −(g_x e + g_v ė) / (s + ℓ), with g_v = Ξ_j S α_j (N·m/rad), g_x = Λ_j g_v (N·m/(rad·s)),
    /// ℓ = Ξ_j σ (1/s) and S the largest ΦᵀΦ of the network over the ranges
    /// ([`crate::RbfnnDobLoop`]). Only [`crate::hardware_margins`] models it. (0, 0, 0) by
    /// default: no network.
    fn network(&self, joint: usize) -> (T, T, T) {
        let _ = joint;
        (T::zero(), T::zero(), T::zero())
    }

    /// Checks the gains are valid (the gain type's own `validate`).
    fn check(&self) -> Result<(), Error>;
}

fn at<T: RealField + Copy, const N: usize>(v: &SVector<T, N>, i: usize) -> T {
    v.get(i).copied().unwrap_or_else(T::zero)
}

/// 2 kv / (dt kx), capped; infinite stiffness margin without stiffness.
fn ratio_margin<T: RealField + Copy>(kv: T, kx: T, dt: T) -> T {
    let cap: T = nalgebra::convert(STABILITY_MARGIN_CAP);
    if kx > T::zero() {
        ((kv + kv) / (dt * kx)).min(cap)
    } else {
        cap
    }
}

/// K_d K_p / (m K_i), capped: the Routh–Hurwitz limit of m s³ + K_d s² + K_p s + K_i (module
/// docs, "The PID's integral"); the cap without an integral term.
fn integral_margin<T: RealField + Copy>(kp: T, ki: T, kd: T, m: T) -> T {
    let cap: T = nalgebra::convert(STABILITY_MARGIN_CAP);
    let load = m * ki;
    if load > T::zero() {
        (kd * kp / load).min(cap)
    } else {
        cap
    }
}

impl<T: RealField + Copy, const N: usize> LoopGains<T, N> for RbfnnDobGains<T, N> {
    /// K_v = M_jj Λ + K_l α + K (eq. (58) with Ω of reading 3 and Q̂ of eq. (54)).
    fn plant_damping(&self, joint: usize, m_diag: T) -> T {
        m_diag * at(&self.lambda, joint)
            + at(&self.k_l, joint) * at(&self.alpha, joint)
            + at(&self.k_obs, joint)
    }

    /// K_x = K_l α Λ.
    fn position_margin(&self, joint: usize, m_diag: T, _m_eff: T, dt: T) -> T {
        let kx = at(&self.k_l, joint) * at(&self.alpha, joint) * at(&self.lambda, joint);
        ratio_margin(<Self as LoopGains<T, N>>::plant_damping(self, joint, m_diag), kx, dt)
    }

    /// K_x = K_l α Λ.
    fn stiffness(&self, joint: usize) -> T {
        at(&self.k_l, joint) * at(&self.alpha, joint) * at(&self.lambda, joint)
    }

    fn check(&self) -> Result<(), Error> {
        self.validate()
    }
}

impl<T: RealField + Copy, const N: usize> LoopGains<T, N> for PidGains<T, N> {
    /// K_v = K_d.
    fn plant_damping(&self, joint: usize, _m_diag: T) -> T {
        at(&self.kd, joint)
    }

    /// K_x = K_p; and the integral loop: min(2 K_d / (dt K_p), K_d K_p / (M_jj K_i)) (module
    /// docs, "The PID's integral").
    fn position_margin(&self, joint: usize, m_diag: T, _m_eff: T, dt: T) -> T {
        let (kp, ki, kd) = (at(&self.kp, joint), at(&self.ki, joint), at(&self.kd, joint));
        ratio_margin(kd, kp, dt).min(integral_margin(kp, ki, kd, m_diag))
    }

    /// K_p.
    fn stiffness(&self, joint: usize) -> T {
        at(&self.kp, joint)
    }

    /// K_i.
    fn integral(&self, joint: usize) -> T {
        at(&self.ki, joint)
    }

    fn check(&self) -> Result<(), Error> {
        self.validate()
    }
}

impl<T: RealField + Copy, const N: usize> LoopGains<T, N> for ComputedTorqueGains<T, N> {
    /// K_v through M⁻¹ = D (the joint damping).
    fn plant_damping(&self, joint: usize, _m_diag: T) -> T {
        at(&self.damping, joint)
    }

    /// K_d (1/s), applied through the model.
    fn model_rate(&self, joint: usize) -> T {
        at(&self.kd, joint)
    }

    /// K_v = D + M_eff K_d, K_x = M_eff K_p.
    fn position_margin(&self, joint: usize, _m_diag: T, m_eff: T, dt: T) -> T {
        let kv = at(&self.damping, joint) + m_eff * at(&self.kd, joint);
        ratio_margin(kv, m_eff * at(&self.kp, joint), dt)
    }

    /// K_p (1/s²), through the model.
    fn model_stiffness(&self, joint: usize) -> T {
        at(&self.kp, joint)
    }

    /// K_i (1/s³), through the model.
    fn model_integral(&self, joint: usize) -> T {
        at(&self.ki, joint)
    }

    fn check(&self) -> Result<(), Error> {
        self.validate()
    }
}

/// λ_max and its eigenvector of the symmetric positive semi-definite `s`, by power iteration
/// from the all-ones vector (deterministic). Returns (0, ones) for a zero matrix.
///
/// The iteration stops early when a step returns exactly the vector it was given: every later
/// step would return it again, so the result is bitwise that of all [`POWER_STEPS`] steps.
fn top_mode<T: RealField + Copy, const N: usize>(s: &SMatrix<T, N, N>) -> (T, SVector<T, N>) {
    let mut u = SVector::<T, N>::repeat(T::one());
    for _ in 0..POWER_STEPS {
        let next = s * u;
        let norm = next.norm();
        if !(norm.is_finite() && norm > T::zero()) {
            return (T::zero(), u);
        }
        let next = next / norm;
        if next == u {
            break;
        }
        u = next;
    }
    ((u.transpose() * s * u).x, u)
}

/// S = dt K_v^½ M⁻¹ K_v^½ at one posture (module docs).
pub(crate) fn velocity_matrix<T, const N: usize, G>(
    gains: &G,
    p: &PostureInertia<T, N>,
    dt: T,
) -> SMatrix<T, N, N>
where
    T: RealField + Copy,
    G: LoopGains<T, N> + ?Sized,
{
    let root = SVector::<T, N>::from_fn(|j, _| gains.plant_damping(j, at(&p.diag, j)).max(T::zero()).sqrt());
    SMatrix::<T, N, N>::from_fn(|i, j| {
        let m = p.inv.get((i, j)).copied().unwrap_or_else(T::zero);
        dt * at(&root, i) * m * at(&root, j)
    })
}

/// b_j of every joint at one posture, and λ_max(S), from S = `s` (module docs).
pub(crate) fn velocity_loop<T, const N: usize, G>(
    gains: &G,
    s: &SMatrix<T, N, N>,
    dt: T,
) -> (SVector<T, N>, T)
where
    T: RealField + Copy,
    G: LoopGains<T, N> + ?Sized,
{
    let (lambda, u) = top_mode(s);
    let peak = u.iter().fold(T::zero(), |m, x| m.max(*x * *x));
    let b = SVector::from_fn(|j, _| {
        let own = s.get((j, j)).copied().unwrap_or_else(T::zero);
        let share = if peak > T::zero() { lambda * at(&u, j) * at(&u, j) / peak } else { T::zero() };
        own.max(share) + dt * gains.model_rate(j)
    });
    (b, lambda)
}

/// Lowers each joint's margin in `margins` to its margin at one posture (`p`, with the joints'
/// b_j from [`velocity_loop`]): min(2 / b_j, the gains' position margin), capped.
fn lower_joint_margins<T, const N: usize, G>(
    gains: &G,
    margins: &mut SVector<T, N>,
    b: &SVector<T, N>,
    p: &PostureInertia<T, N>,
    dt: T,
) where
    T: RealField + Copy,
    G: LoopGains<T, N> + ?Sized,
{
    let cap: T = nalgebra::convert(STABILITY_MARGIN_CAP);
    let two = T::one() + T::one();
    for (j, m) in margins.iter_mut().enumerate() {
        let bj = at(b, j);
        let velocity = if bj > T::zero() { (two / bj).min(cap) } else { cap };
        let position = gains.position_margin(j, at(&p.diag, j), at(&p.eff, j), dt);
        *m = m.min(velocity).min(position);
    }
}

/// λ_max(S + dt·R) of one posture ([`coupled_margin`]), `s` being S.
fn coupled_rate<T, const N: usize, G>(gains: &G, mut s: SMatrix<T, N, N>, dt: T) -> T
where
    T: RealField + Copy,
    G: LoopGains<T, N> + ?Sized,
{
    for (j, d) in s.diagonal().iter().enumerate() {
        if let Some(x) = s.get_mut((j, j)) {
            *x = *d + dt * gains.model_rate(j);
        }
    }
    top_mode(&s).0
}

/// Whether some joint's feedback acts through the model (R ≠ 0, [`LoopGains::model_rate`]).
fn has_model_rate<T, const N: usize, G>(gains: &G, dt: T) -> bool
where
    T: RealField + Copy,
    G: LoopGains<T, N> + ?Sized,
{
    (0..N).any(|j| dt * gains.model_rate(j) != T::zero())
}

/// The coupled margin's running minimum `margin` lowered by one posture's λ_max(S + dt·R).
fn lower_coupled_margin<T: RealField + Copy>(margin: &mut T, lambda: T) {
    let cap: T = nalgebra::convert(STABILITY_MARGIN_CAP);
    if lambda > T::zero() {
        *margin = margin.min(((T::one() + T::one()) / lambda).min(cap));
    }
}

/// Each joint's discrete-time stability margin for `gains` on `chain` at control period `dt`
/// (s): limit / actual, min(2 / b_j, 2 K_v / (dt K_x)), the smallest over the joint ranges, where
/// b_j is the joint's share of the fastest sampled velocity mode (module docs). Below 1 the
/// joint is past its limit (it chatters or diverges); [`crate::FIT_SAFETY`] is the fraction of
/// the limit the fitted gains use (margin ≥ 1 / FIT_SAFETY = 2).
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
    let mut margins = SVector::<T, N>::repeat(nalgebra::convert(STABILITY_MARGIN_CAP));
    over_postures(gains, chain, dt, |p| {
        let (b, _) = velocity_loop(gains, &velocity_matrix(gains, p, dt), dt);
        lower_joint_margins(gains, &mut margins, &b, p, dt);
    })?;
    Ok(margins)
}

/// [`stability_margins`] and [`coupled_margin`] of `gains` on `chain` at `dt`, in one pass over
/// the postures: (each joint's margins, the coupled margin), bitwise those of the two calls. It
/// costs about half of them: the postures' inertias are computed once, and where no feedback
/// acts through the model (RBFNN-DOB, PID) S's top mode serves both.
///
/// Errors as [`stability_margins`].
pub fn all_margins<T, const N: usize, G>(
    gains: &G,
    chain: &Chain<T, N>,
    dt: T,
) -> Result<(SVector<T, N>, T), Error>
where
    T: RealField + Copy,
    G: LoopGains<T, N> + ?Sized,
{
    let mut margins = SVector::<T, N>::repeat(nalgebra::convert(STABILITY_MARGIN_CAP));
    let mut coupled: T = nalgebra::convert(STABILITY_MARGIN_CAP);
    let through_model = has_model_rate(gains, dt);
    over_postures(gains, chain, dt, |p| {
        let s = velocity_matrix(gains, p, dt);
        let (b, lambda) = velocity_loop(gains, &s, dt);
        lower_joint_margins(gains, &mut margins, &b, p, dt);
        let lambda = if through_model { coupled_rate(gains, s, dt) } else { lambda };
        lower_coupled_margin(&mut coupled, lambda);
    })?;
    Ok((margins, coupled))
}

/// Checks `gains` and `dt`, then calls `visit` with the inertias at each of the
/// [`FIT_POSTURES`] sampled postures of `chain` (the shared loop of [`stability_margins`],
/// [`coupled_margin`] and [`all_margins`]). Errors as [`stability_margins`].
fn over_postures<T, const N: usize, G>(
    gains: &G,
    chain: &Chain<T, N>,
    dt: T,
    visit: impl FnMut(&PostureInertia<T, N>),
) -> Result<(), Error>
where
    T: RealField + Copy,
    G: LoopGains<T, N> + ?Sized,
{
    gains.check()?;
    check_time_step(dt)?;
    inertia_sweep(chain, visit)
}

/// Calls `visit` with the inertias of `chain` at each of the [`FIT_POSTURES`] sampled postures.
/// Errors `SingularMassMatrix` where M(q) is not positive definite.
pub(crate) fn inertia_sweep<T: RealField + Copy, const N: usize>(
    chain: &Chain<T, N>,
    mut visit: impl FnMut(&PostureInertia<T, N>),
) -> Result<(), Error> {
    for k in 0..FIT_POSTURES {
        visit(&at_posture(chain, &posture(chain, k))?);
    }
    Ok(())
}

/// The margin of the whole arm's sampled velocity loop, coupled modes together, for `gains` on
/// `chain` at control period `dt` (s): 2 / λ_max(S + dt·R) (R the rates that act through the
/// model, computed torque's K_d; module docs), the smallest over the joint ranges, capped at
/// [`STABILITY_MARGIN_CAP`]. Below 1 the fastest coupled mode is past its limit. Where no rate
/// acts through the model (RBFNN-DOB, PID) it is at least the smallest of
/// [`stability_margins`], which charge that mode to the joints that move in it.
///
/// Errors as [`stability_margins`].
pub fn coupled_margin<T, const N: usize, G>(gains: &G, chain: &Chain<T, N>, dt: T) -> Result<T, Error>
where
    T: RealField + Copy,
    G: LoopGains<T, N> + ?Sized,
{
    let mut margin: T = nalgebra::convert(STABILITY_MARGIN_CAP);
    over_postures(gains, chain, dt, |p| {
        lower_coupled_margin(&mut margin, coupled_rate(gains, velocity_matrix(gains, p, dt), dt));
    })?;
    Ok(margin)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The power iteration run for all its steps, as before the early stop.
    fn top_mode_all_steps<const N: usize>(s: &SMatrix<f64, N, N>) -> (f64, SVector<f64, N>) {
        let mut u = SVector::<f64, N>::repeat(1.0);
        for _ in 0..POWER_STEPS {
            let next = s * u;
            let norm = next.norm();
            if !(norm.is_finite() && norm > 0.0) {
                return (0.0, u);
            }
            u = next / norm;
        }
        ((u.transpose() * s * u).x, u)
    }

    fn bits<const N: usize>((l, u): (f64, SVector<f64, N>)) -> (u64, [u64; N]) {
        (l.to_bits(), core::array::from_fn(|i| u[i].to_bits()))
    }

    /// Stopping at the exact fixed point gives the bits of all [`POWER_STEPS`] steps: on
    /// Gram matrices AᵀA of pseudo-random A (well and badly separated modes, a zero matrix, a
    /// rank-one one), and the stop does happen for a well separated mode.
    #[test]
    fn early_stop_gives_the_bits_of_every_step() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for k in 0..2000 {
            let a = SMatrix::<f64, 4, 4>::from_fn(|_, _| next());
            let mut s = a.transpose() * a;
            if k % 3 == 0 {
                s += SMatrix::identity() * (k as f64); // nearly degenerate top pair
            }
            assert_eq!(bits(top_mode(&s)), bits(top_mode_all_steps(&s)), "{s}");
        }
        let zero = SMatrix::<f64, 3, 3>::zeros();
        assert_eq!(bits(top_mode(&zero)), bits(top_mode_all_steps(&zero)));
        let v = SVector::<f64, 3>::new(1.0, 2.0, 3.0);
        let rank_one = v * v.transpose();
        assert_eq!(bits(top_mode(&rank_one)), bits(top_mode_all_steps(&rank_one)));
        let separated = SMatrix::<f64, 2, 2>::new(10.0, 1.0, 1.0, 1.0);
        let mut u = SVector::<f64, 2>::repeat(1.0);
        let fixed_at = (0..POWER_STEPS).position(|_| {
            let n = separated * u;
            let n = n / n.norm();
            let same = n == u;
            u = n;
            same
        });
        assert!(fixed_at.is_some_and(|k| k < POWER_STEPS / 2), "{fixed_at:?}");
    }
}
