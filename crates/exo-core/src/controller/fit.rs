//! Gains fitted to an arm and a control period: `for_arm` of every built-in controller.
//!
//! The paper's gains (§4) and the baselines' joint damping are absolute numbers (N·m·s/rad)
//! sized for a human arm; their closed-loop *rates* (gain / inertia) grow as the arm gets
//! lighter, and past dt·rate ≈ 2 the sampled loop is unstable ([`crate::stability_margins`],
//! `docs/paper-notes.md` reading 7). `for_arm` derives per-joint gains from the arm's effective
//! inertia M_eff,i = 1/(M⁻¹)_ii over the joint ranges ([`crate::effective_inertia`]) and dt in
//! two steps:
//!
//! 1. **Rates.** Each gain is the rate a reference design gives, times the joint's inertia:
//!    for the RBFNN-DOB the rates the paper's gains give on the default arm's shoulder
//!    (SP, shoulder flexion, of [`crate::exoskeleton_arm`] at [`crate::DEFAULT_BODY`], M_eff at
//!    its minimum over the range, ≈ 0.15 kg·m²: the shoulder joint that carries the whole arm
//!    in every posture; SR's minimum, ≈ 0.015 kg·m², is abduction about the long axis of a
//!    forward-flexed arm, a posture-specific low); for PID and computed torque the documented pole-placement rules of
//!    [`PidGains::tuned`] and [`ComputedTorqueGains::with_integral`] (ω = 30 rad/s).
//! 2. **Cap.** Where a joint's discrete margin ([`crate::stability_margins`]) is below
//!    1 / [`FIT_SAFETY`] = 2, every gain of that joint is multiplied by s = margin · FIT_SAFETY
//!    (the margins of the discrete model are exactly inversely proportional to such a common
//!    factor), so that each joint uses at most half of its discrete-time stability limit.

use nalgebra::{RealField, SVector};

use crate::arm::{exoskeleton_arm, DEFAULT_BODY};
use crate::controller::stability::stability_margins;
use crate::controller::{ComputedTorqueGains, PidGains, RbfnnDobGains, CTC_OMEGA, TUNED_EXTRA_DAMPING, TUNED_OMEGA};
use crate::effective_inertia::effective_inertia;
use crate::error::Error;
use crate::model::Chain;

/// Fraction of the discrete-time stability limit the fitted gains may use (dimensionless).
///
/// 0.5: every joint keeps a margin ≥ 2 ([`crate::stability_margins`]), so that the loop stays
/// stable with a plant up to half as heavy as the model, the neglected integrators and
/// unmodelled delays (half a period of computation delay costs ≈ 25 % of the margin), and the
/// sampled velocity loop damps a disturbance in a few periods instead of ringing. Usual range
/// 0.2 – 0.7.
pub const FIT_SAFETY: f64 = 0.5;

/// The default arm's minimum effective inertias of the shoulder (SP) and the wrist (WY), kg·m²:
/// the references of the fitted rates (module docs).
fn reference_inertias<T: RealField + Copy>() -> Result<(T, T), Error> {
    let arm = exoskeleton_arm::<T>(nalgebra::convert(DEFAULT_BODY.0), nalgebra::convert(DEFAULT_BODY.1))?;
    let fit = effective_inertia(&arm)?;
    Ok((fit.min.y, fit.min.w))
}

fn check_dt<T: RealField + Copy>(dt: T) -> Result<(), Error> {
    if dt.is_finite() && dt > T::zero() {
        Ok(())
    } else {
        Err(Error::InvalidTimeStep)
    }
}

/// The common factor s_i = min(1, margin_i · [`FIT_SAFETY`]) of each joint (module docs, step 2).
fn cap_factors<T: RealField + Copy, const N: usize>(margins: &SVector<T, N>) -> SVector<T, N> {
    let safety: T = nalgebra::convert(FIT_SAFETY);
    margins.map(|m| (m * safety).min(T::one()))
}

/// The extra joint damping of the baselines fitted to a joint of minimum effective inertia
/// `m_min` (kg·m²): [`TUNED_EXTRA_DAMPING`] = 1.5 N·m·s/rad was sized for the default arm's
/// wrist (`docs/paper-notes.md`, reading 9), the lightest joint it has to hold against τ_h of
/// eq. (73). A joint lighter than that wrist gets d = 1.5 · M_eff,min / M_eff,min,WY, i.e. the
/// same damping rate d / M_eff as that wrist; heavier joints keep 1.5, as on the default arm.
fn fitted_damping<T: RealField + Copy, const N: usize>(m_min: &SVector<T, N>, wrist: T) -> SVector<T, N> {
    let d: T = nalgebra::convert(TUNED_EXTRA_DAMPING);
    m_min.map(|m| d * (m / wrist).min(T::one()))
}

impl<T: RealField + Copy, const N: usize> RbfnnDobGains<T, N> {
    /// Gains of eq. (58) fitted to `chain` at control period `dt` (s), by the rates of the
    /// paper's gains (§4) on the default arm's shoulder (module docs). With m_i = M_eff,i at its
    /// minimum over joint i's range and m_SP that of the default shoulder (SP):
    ///
    /// * Λ_i = 200 1/s (eq. (15): the rate at which e decays on z = 0 is a rate already);
    /// * K_l,i = 3.2 · m_i / m_SP and K_i = 4 · m_i / m_SP (N·m·s/rad): z decays at the rate
    ///   K_l α / M_k and Q̂ follows the disturbance at K / M_k (eqs. (53), (58)) as on the
    ///   shoulder;
    /// * Ξ_i = 1.5 · m_i / m_SP (eq. (59)): the torque ω̂ᵀΦ the network learns per unit of z
    ///   scales with the joint's inertia, so a light arm does not get full-effort updates; σ
    ///   (a single number) stays 0.55 — its leakage rate Ξ_i σ scales with Ξ_i, so the ratio of
    ///   leakage to learning, and with it the steady-state weights −Φαz/σ for a given z, are the
    ///   paper's;
    /// * α = 1.
    ///
    /// Then each joint whose margin is below 2 has Λ_i, K_l,i and K_i multiplied by
    /// margin · [`FIT_SAFETY`] (its K_v = M_k Λ + K_l α + K is what dt must resolve; Ξ_i is
    /// kept). On the default arm the shoulder (SP) gets the paper's K, K_l and Ξ (and Λ capped where the
    /// margin asks for it).
    ///
    /// Errors: `InvalidTimeStep` (dt not finite and > 0), `SingularMassMatrix` (M(q) not
    /// positive definite at a sampled posture).
    pub fn for_arm(chain: &Chain<T, N>, dt: T) -> Result<Self, Error> {
        check_dt(dt)?;
        let fit = effective_inertia(chain)?;
        let (shoulder, _) = reference_inertias::<T>()?;
        let paper = Self::paper();
        let scale = fit.min / shoulder;
        let mut gains = Self {
            lambda: paper.lambda,
            k_obs: paper.k_obs.component_mul(&scale),
            k_l: paper.k_l.component_mul(&scale),
            alpha: paper.alpha,
            xi: paper.xi.component_mul(&scale),
            sigma: paper.sigma,
        };
        let s = cap_factors(&stability_margins(&gains, chain, dt)?);
        gains.lambda.component_mul_assign(&s);
        gains.k_l.component_mul_assign(&s);
        gains.k_obs.component_mul_assign(&s);
        gains.validate()?;
        Ok(gains)
    }
}

impl<T: RealField + Copy, const N: usize> PidGains<T, N> {
    /// PID gains fitted to `chain` at control period `dt` (s). The paper's PID gains cannot hold
    /// an arm under the paper's τ_h at all (`docs/paper-notes.md`, reading 9), so the rates are
    /// those of [`PidGains::tuned`]: a triple pole at −ω, ω = [`TUNED_OMEGA`] = 30 rad/s, on
    /// m_i = the largest M_eff,i over joint i's range (the stiffest the pole placement asks for):
    ///
    /// K_d = 3 m_i ω + d_i,  K_p = 3 m_i ω²,  K_i = m_i ω³,
    ///
    /// with the extra damping d_i = 1.5 N·m·s/rad scaled down for joints lighter than the
    /// default arm's wrist ([`TUNED_EXTRA_DAMPING`]; d_i / M_eff,min,i stays the damping rate
    /// that wrist gets). Then each joint whose margin is below 2 has all three gains multiplied
    /// by margin · [`FIT_SAFETY`].
    ///
    /// Errors: `InvalidTimeStep`, `SingularMassMatrix` (as [`RbfnnDobGains::for_arm`]).
    pub fn for_arm(chain: &Chain<T, N>, dt: T) -> Result<Self, Error> {
        check_dt(dt)?;
        let fit = effective_inertia(chain)?;
        let (_, wrist) = reference_inertias::<T>()?;
        let omega: T = nalgebra::convert(TUNED_OMEGA);
        let three: T = nalgebra::convert(3.0);
        let d = fitted_damping(&fit.min, wrist);
        let m = fit.max;
        let mut gains = Self {
            kp: m * (three * omega * omega),
            ki: m * (omega * omega * omega),
            kd: m * (three * omega) + d,
        };
        let s = cap_factors(&stability_margins(&gains, chain, dt)?);
        gains.kp.component_mul_assign(&s);
        gains.ki.component_mul_assign(&s);
        gains.kd.component_mul_assign(&s);
        gains.validate()?;
        Ok(gains)
    }
}

impl<T: RealField + Copy, const N: usize> ComputedTorqueGains<T, N> {
    /// Computed-torque gains fitted to `chain` at control period `dt` (s): the outer loop of
    /// [`ComputedTorqueGains::with_integral`] (triple pole at −ω, ω = [`CTC_OMEGA`] = 30 rad/s:
    /// K_p = 3ω², K_i = ω³, K_d = 3ω, in acceleration units, so already rates) and the joint
    /// damping D_i = 1.5 N·m·s/rad scaled down for joints lighter than the default arm's wrist
    /// (as in [`PidGains::for_arm`]; today's absolute 1.5 alone is a rate of 1.5 / M_eff that
    /// a light joint cannot resolve at 1 kHz). Then each joint whose margin is below 2 has K_p,
    /// K_i, K_d and D multiplied by margin · [`FIT_SAFETY`].
    ///
    /// Errors: `InvalidTimeStep`, `SingularMassMatrix` (as [`RbfnnDobGains::for_arm`]).
    pub fn for_arm(chain: &Chain<T, N>, dt: T) -> Result<Self, Error> {
        check_dt(dt)?;
        let fit = effective_inertia(chain)?;
        let (_, wrist) = reference_inertias::<T>()?;
        let omega: T = nalgebra::convert(CTC_OMEGA);
        let three: T = nalgebra::convert(3.0);
        let mut gains = Self {
            kp: SVector::repeat(three * omega * omega),
            ki: SVector::repeat(omega * omega * omega),
            kd: SVector::repeat(three * omega),
            damping: fitted_damping(&fit.min, wrist),
        };
        let s = cap_factors(&stability_margins(&gains, chain, dt)?);
        gains.kp.component_mul_assign(&s);
        gains.ki.component_mul_assign(&s);
        gains.kd.component_mul_assign(&s);
        gains.damping.component_mul_assign(&s);
        gains.validate()?;
        Ok(gains)
    }
}
