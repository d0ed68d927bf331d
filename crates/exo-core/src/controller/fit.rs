//! Gains fitted to an arm and a control period: `for_arm` of every built-in controller.
//!
//! The paper's gains (§4) and the baselines' joint damping are absolute numbers (N·m·s/rad)
//! sized for a human arm; their closed-loop *rates* (gain / inertia) grow as the arm gets
//! lighter, and past dt·rate ≈ 2 the sampled loop is unstable ([`crate::stability_margins`],
//! `docs/paper-notes.md` reading 7). `for_arm` derives per-joint gains from the arm's effective
//! inertia M_eff,i = 1/(M⁻¹)_ii over the joint ranges ([`crate::effective_inertia`]) and dt in
//! two steps:
//!
//! 1. **Rates.** Each gain is the rate a reference design gives, times the joint's inertia
//!    (its largest M_eff over the range, so that the joint's heaviest posture gets at least
//!    the reference rate): for the RBFNN-DOB the rates the paper's gains give on the default
//!    arm's shoulder (SP, shoulder flexion, of [`crate::exoskeleton_arm`] at
//!    [`crate::DEFAULT_BODY`], the shoulder joint that carries the whole arm in every posture:
//!    largest M_eff ≈ 0.32 kg·m², smallest ≈ 0.15); for PID and computed torque the documented
//!    pole-placement rules of [`PidGains::tuned`] and [`ComputedTorqueGains::with_integral`]
//!    (ω = [`FIT_PID_OMEGA`] = 45 rad/s for PID, [`CTC_OMEGA`] = 30 rad/s for computed torque).
//! 2. **Cap.** Each joint may use at most [`FIT_SAFETY`] of its discrete-time stability limit,
//!    i.e. keep a margin ≥ 2 ([`crate::stability_margins`]) at every sampled posture. The
//!    RBFNN-DOB first splits that budget between its two velocity terms (below). Then, for
//!    the RBFNN-DOB and computed torque, where a joint's margin is below 2 every gain of that
//!    joint is multiplied by s = margin · FIT_SAFETY (a joint's own loop is exactly inversely
//!    proportional to such a common factor; this keeps the shape of the pole placement), and
//!    the margins are recomputed, since coupled joints share their fastest modes
//!    ([`FIT_CAP_ROUNDS`]). The PID caps its velocity, position and integral loops one gain
//!    at a time instead (K_d, then K_p, then K_i; [`PidGains::for_arm`]): one factor on all
//!    three would shrink its integral loop's limit K_d K_p / K_i with it.

use nalgebra::{RealField, SVector};

use crate::arm::{exoskeleton_arm, DEFAULT_BODY};
use crate::controller::hardware_margins::{hardware_margins, LoopHardware};
use crate::controller::stability::{stability_margins, LoopGains, STABILITY_MARGIN_CAP};
use crate::controller::{
    ComputedTorqueGains, PidGains, RbfnnDobGains, RbfnnDobLoop, CTC_OMEGA, TUNED_EXTRA_DAMPING,
};

/// Closed-loop bandwidth ω of [`PidGains::for_arm`], rad/s.
///
/// 45 rad/s, 1.5 × [`crate::TUNED_OMEGA`]: a PID has no model feed-forward, so its tracking error on
/// a reference of frequency ω_r is about (ω_r / ω)³ of the reference below ω. At 30 rad/s the
/// light wrists of two of the project's URDFs (`tests/data/urdf`: the bilateral arm's and the
/// 7-joint arm's) miss 0.02 rad RMS on the multisine of `exo.trajectory.within_limits`
/// (0.036 and 0.025 rad); at 45 rad/s every joint there keeps ≤ 0.011 rad. Still
/// ω·dt = 0.045 at 1 kHz; the caps of [`PidGains::for_arm`] lower the gains where the sampled
/// loops need it. Usual range 20 – 60 rad/s.
pub const FIT_PID_OMEGA: f64 = 45.0;
use crate::effective_inertia::effective_inertia;
use crate::error::{check_time_step, Error};
use crate::model::Chain;

/// Fraction of the discrete-time stability limit the fitted gains may use (dimensionless).
///
/// 0.5: every joint keeps a margin ≥ 2 ([`crate::stability_margins`]), so that the loop stays
/// stable with a plant up to half as heavy as the model and leaves room for what the discrete
/// model leaves out (the integrators, computation delay, the postures between the samples),
/// and the sampled velocity loop (pole 1 − b, b ≤ 1) is not oscillatory. Usual range 0.2 – 0.7.
pub const FIT_SAFETY: f64 = 0.5;

/// The most the fit raises a joint's Ξ by after its cap (dimensionless): Ξ_i × min(200 / Λ_i,
/// this) ([`RbfnnDobGains::for_arm`]). 50 covers every joint whose feedback the cap left a real
/// loop (the desk arm's elbow: Λ ≈ 15 1/s on ideal hardware, a raise of 13; 5.5 1/s through
/// `Hardware::typical`, 36). A joint capped further — near gimbal lock, where M_eff → 0 at some
/// posture and the cap drives Λ towards 0 — has no feedback left to keep a rate for: without the
/// bound its Ξ was raised to 10⁴ (ideal) and 10³⁵ (`typical`), and the run stopped on a controller
/// error at 10 ms (issue 29, lab arm gimbal4). Usual range 10 – 100.
pub const FIT_XI_RAISE_LIMIT: f64 = 50.0;

/// The default arm's figures the fits and the scaled patient are relative to (module docs).
#[derive(Debug, Clone, Copy)]
pub(crate) struct DefaultArmReference<T> {
    /// The shoulder's (SP) largest effective inertia over its range, kg·m².
    pub shoulder: T,
    /// The wrist's (WY) smallest effective inertia over its range, kg·m².
    pub wrist: T,
    /// The shoulder's (SP) effort limit, N·m.
    pub shoulder_effort: T,
}

/// The [`DefaultArmReference`] of the default arm ([`DEFAULT_BODY`]): one build and one
/// effective-inertia sweep.
pub(crate) fn default_arm_reference<T: RealField + Copy>() -> Result<DefaultArmReference<T>, Error> {
    let arm = exoskeleton_arm::<T>(nalgebra::convert(DEFAULT_BODY.0), nalgebra::convert(DEFAULT_BODY.1))?;
    let fit = effective_inertia(&arm)?;
    Ok(DefaultArmReference { shoulder: fit.max.y, wrist: fit.min.w, shoulder_effort: arm.effort_limits().y })
}

/// Rounds of the cap (module docs, step 2): a joint's margin also depends on the joints it
/// couples with, so the factors are recomputed after each round; rounds stop as soon as every
/// joint keeps its margin ≥ 1 / [`FIT_SAFETY`] (to 10⁻⁶). 32 rounds are far more than the arms
/// in the tests need (≤ 6).
pub const FIT_CAP_ROUNDS: usize = 32;

/// The margins the fit caps: [`stability_margins`] on ideal hardware, [`hardware_margins`]
/// through any other.
fn margins_through<T, const N: usize, G>(
    gains: &G,
    chain: &Chain<T, N>,
    dt: T,
    hw: &LoopHardware<T>,
) -> Result<SVector<T, N>, Error>
where
    T: RealField + Copy,
    G: LoopGains<T, N>,
{
    if hw.is_ideal() {
        stability_margins(gains, chain, dt)
    } else {
        Ok(hardware_margins(gains, chain, dt, hw)?.margins)
    }
}

/// Scales `gains` per joint, by `apply(gains, s)`, with s_j = margin_j · [`FIT_SAFETY`] for
/// each joint whose margin (through `hw`) is below 1 / FIT_SAFETY, for up to
/// [`FIT_CAP_ROUNDS`] rounds.
fn cap<T, const N: usize, G>(
    gains: &mut G,
    chain: &Chain<T, N>,
    dt: T,
    hw: &LoopHardware<T>,
    apply: impl FnMut(&mut G, &SVector<T, N>),
) -> Result<(), Error>
where
    T: RealField + Copy,
    G: LoopGains<T, N>,
{
    cap_by(gains, |g| margins_through(g, chain, dt, hw), apply)
}

/// [`cap`] on the margins `margins_of` gives: s_j = margin_j · [`FIT_SAFETY`] where a margin is
/// below 1 / FIT_SAFETY, until none is or [`FIT_CAP_ROUNDS`] rounds have passed.
fn cap_by<T, const N: usize, G>(
    gains: &mut G,
    mut margins_of: impl FnMut(&G) -> Result<SVector<T, N>, Error>,
    mut apply: impl FnMut(&mut G, &SVector<T, N>),
) -> Result<(), Error>
where
    T: RealField + Copy,
{
    let safety: T = nalgebra::convert(FIT_SAFETY);
    let tolerance: T = nalgebra::convert(1.0 - 1e-6);
    for _ in 0..FIT_CAP_ROUNDS {
        let margins = margins_of(gains)?;
        if margins.iter().all(|m| *m * safety >= tolerance) {
            break;
        }
        // A loop unstable at any gain (margin 0, through hardware that no gain survives) is
        // shrunk 10× a round rather than zeroed; its margin stays < 2 and says so.
        let floor: T = nalgebra::convert(0.1);
        let s = margins.map(|m| {
            if m * safety >= tolerance {
                T::one()
            } else if m > T::zero() {
                m * safety
            } else {
                floor
            }
        });
        apply(gains, &s);
    }
    Ok(())
}

/// Caps Ξ alone ([`cap_by`]) where the network's loop ([`RbfnnDobLoop`] of ΦᵀΦ = `energy`)
/// keeps a margin below 1 / [`FIT_SAFETY`] through `hw`. Issue 29: without it the fitted
/// RBFNN-DOB's network (Ξ raised by 200 / Λ where the cap lowered Λ) outran the capped
/// feedback of light joints and drove them past their velocity limits through
/// `Hardware::typical`.
fn cap_network<T: RealField + Copy, const N: usize>(
    gains: &mut RbfnnDobGains<T, N>,
    energy: T,
    chain: &Chain<T, N>,
    dt: T,
    hw: &LoopHardware<T>,
) -> Result<(), Error> {
    let free: T = nalgebra::convert(STABILITY_MARGIN_CAP);
    cap_by(
        gains,
        |g| {
            let m = hardware_margins(&RbfnnDobLoop { gains: *g, network_energy: energy }, chain, dt, hw)?;
            // A joint whose velocity loop no gain keeps stable (margin 0: a posture where
            // M_eff → 0, e.g. gimbal lock) has no network margin to speak of; its Ξ is left
            // alone.
            Ok(m.network.zip_map(&m.velocity, |n, v| if v > T::zero() { n } else { free }))
        },
        |g, s| g.xi.component_mul_assign(s),
    )?;
    gains.validate()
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
    /// paper's gains (§4) on the default arm's shoulder (module docs). With m_i = the largest
    /// M_eff,i over joint i's range and m_SP that of the default shoulder (SP):
    ///
    /// * K_l,i = 3.2 · m_i / m_SP and K_i = 4 · m_i / m_SP (N·m·s/rad): z decays at the rate
    ///   K_l α / M_k and Q̂ follows the disturbance at K / M_k (eqs. (53), (58)) at least as fast
    ///   as on the default shoulder;
    /// * Ξ_i = 1.5 · m_i / m_SP (eq. (59)): the torque ω̂ᵀΦ the network learns per unit of z
    ///   scales with the joint's inertia, so a light arm does not get full-effort updates; σ
    ///   (a single number) stays 0.55 — its leakage rate Ξ_i σ scales with Ξ_i, so the ratio of
    ///   leakage to learning, and with it the steady-state weights −Φαz/σ for a given z, are the
    ///   paper's;
    /// * α = 1; Λ_i = 200 1/s (eq. (15), already a rate) before the cap.
    /// * After the cap, Ξ_i is multiplied by 200 / Λ_i (at most [`FIT_XI_RAISE_LIMIT`]): the
    ///   update of eq. (59) is driven by
    ///   z = Λe + ė, so at a low-frequency error e the network learns at a rate ∝ Ξ_i Λ_i; a
    ///   joint whose Λ the cap lowered keeps the paper's Ξ Λ (per unit of inertia) instead of
    ///   learning the torque it misses (gravity, coupling) proportionally slower. On the desk
    ///   arm of `tests/data/urdf` the elbow couples strongly (M_ii / M_eff ≈ 12), its Λ is
    ///   capped to ≈ 15 1/s, and without this its RMS on the multisine of
    ///   `exo.trajectory.within_limits` is 0.027 rad (0.033 on a 20 % heavier plant); with it
    ///   0.008 rad.
    ///
    /// Cap: the velocity gain K_v = M_k,ii Λ + K_l α + K of joint i must keep
    /// b = dt K_v / M_eff ≤ 2 · [`FIT_SAFETY`] = 1 at every posture ([`crate::stability_margins`]),
    /// which holds when x Λ + y κ ≤ 1 with x = dt · max(M_ii / M_eff) (the coupling of
    /// [`crate::EffectiveInertia`]), y = dt / M_eff,min and κ = K_l α + K. When Λ = 200 and the
    /// rates above do not fit, the budget is split in halves, which maximises the stiffness
    /// K_x = K_l α Λ the two terms give together: Λ = min(200, ½ / x) and
    /// κ = min((1 − x Λ) / y, κ* · 200 / Λ), i.e. κ takes the rest of the budget but never more
    /// than keeps the paper's stiffness rate K_x / M (κ* the rate rule's κ; K_l and K keep the
    /// paper's ratio 3.2 : 4). A joint that couples strongly, M_ii / M_eff ≫ 1 — e.g. two roll
    /// axes aligned in some posture — gets a small Λ: the diagonal M_k of eq. (58) acts through
    /// the full M⁻¹ there. Then, where the coupled velocity modes or the position condition of
    /// the margin still bind, Λ, K_l and K are scaled by one factor ([`FIT_CAP_ROUNDS`]). Ξ_i is
    /// raised by 200 / Λ_i (at most [`FIT_XI_RAISE_LIMIT`]) and then capped alone where the
    /// network's own loop ([`crate::RbfnnDobLoop`]: the weights of eq. (59) are a leaky integral
    /// of z of gain Ξ S α, S = ΦᵀΦ of the default network) keeps a margin below 2 through `hw`.
    ///
    /// On the default arm the shoulder (SP) gets the paper's rates and Ξ; at 1 kHz the paper's
    /// own shoulder gains use more than [`FIT_SAFETY`] of SP's limit (its margin is < 2), so Λ
    /// is capped there and K_l, K are raised (keeping K_l α Λ ≤ the paper's); at 2 kHz SP gets
    /// the paper's gains within 3 %.
    ///
    /// Errors: `InvalidTimeStep` (dt not finite and > 0), `SingularMassMatrix` (M(q) not
    /// positive definite at a sampled posture).
    pub fn for_arm(chain: &Chain<T, N>, dt: T) -> Result<Self, Error> {
        Self::for_arm_through(chain, dt, &LoopHardware::ideal())
    }

    /// [`RbfnnDobGains::for_arm`] with the cap taken through the hardware `hw`: every joint
    /// keeps a margin ≥ 1 / [`FIT_SAFETY`] of [`crate::hardware_margins`] (delays, velocity
    /// estimator, current loop). Bitwise [`RbfnnDobGains::for_arm`] for ideal hardware.
    ///
    /// Errors as [`RbfnnDobGains::for_arm`], and `InvalidHardware` for a bad `hw`.
    pub fn for_arm_through(chain: &Chain<T, N>, dt: T, hw: &LoopHardware<T>) -> Result<Self, Error> {
        check_time_step(dt)?;
        let fit = effective_inertia(chain)?;
        let shoulder = default_arm_reference::<T>()?.shoulder;
        let paper = Self::paper();
        let scale = fit.max / shoulder;
        let budget: T = nalgebra::convert(2.0 * FIT_SAFETY);
        let half = budget * nalgebra::convert(0.5);
        let kappa_paper = paper.k_l.component_mul(&paper.alpha) + paper.k_obs;
        let share_l = paper.k_l.component_mul(&paper.alpha).component_div(&kappa_paper);
        let kappa_star = kappa_paper.component_mul(&scale);
        let mut lambda = paper.lambda;
        let mut kappa = kappa_star;
        for (((l, c), &coupling), &m_min) in
            lambda.iter_mut().zip(kappa.iter_mut()).zip(fit.coupling.iter()).zip(fit.min.iter())
        {
            let (x, y) = (dt * coupling, dt / m_min);
            if x * *l + y * *c > budget {
                let l_star = *l;
                *l = l.min(half / x);
                *c = ((budget - x * *l) / y).min(*c * l_star / *l);
            }
        }
        let k_l = kappa.component_mul(&share_l).component_div(&paper.alpha);
        let k_obs = kappa - kappa.component_mul(&share_l);
        let mut gains = Self {
            lambda,
            k_obs,
            k_l,
            alpha: paper.alpha,
            xi: paper.xi.component_mul(&scale),
            sigma: paper.sigma,
        };
        gains.validate()?;
        cap(&mut gains, chain, dt, hw, |g, s| {
            g.lambda.component_mul_assign(s);
            g.k_l.component_mul_assign(s);
            g.k_obs.component_mul_assign(s);
        })?;
        // Ξ Λ kept at the paper's rate: the network learns from z = Λe + ė (eq. (59)), so a
        // capped Λ would otherwise learn the same error proportionally slower.
        let raise_limit: T = nalgebra::convert(FIT_XI_RAISE_LIMIT);
        gains.xi =
            gains.xi.component_mul(&paper.lambda.component_div(&gains.lambda).map(|r| r.min(raise_limit)));
        gains.validate()?;
        // The network's loop: Ξ capped alone (the other factors leave the network out, so
        // the feedback's cap above stands).
        let energy = RbfnnDobLoop::for_default_network(gains, chain)?.network_energy;
        cap_network(&mut gains, energy, chain, dt, hw)?;
        gains.validate()?;
        Ok(gains)
    }
}

impl<T: RealField + Copy, const N: usize> PidGains<T, N> {
    /// PID gains (the PID of the paper's §4) fitted to `chain` at control period `dt` (s). The
    /// paper's PID gains cannot hold an arm under the paper's τ_h at all (`docs/paper-notes.md`,
    /// reading 9), so the rates are a pole placement as in [`PidGains::tuned`]: a triple pole at
    /// −ω, ω = [`FIT_PID_OMEGA`] = 45 rad/s, on m_i = the largest M_eff,i over joint i's range
    /// (the stiffest the pole placement asks for):
    ///
    /// K_d = 3 m_i ω + d_i,  K_p = 3 m_i ω²,  K_i = m_i ω³,
    ///
    /// with the extra damping d_i = 1.5 N·m·s/rad scaled down for joints lighter than the
    /// default arm's wrist ([`TUNED_EXTRA_DAMPING`]; d_i / M_eff,min,i stays the damping rate
    /// that wrist gets). Then the three loops of [`crate::stability_margins`] are capped one
    /// gain at a time, each to a margin ≥ 2 ([`FIT_SAFETY`]):
    ///
    /// 1. the sampled velocity loop by K_d alone (its margin depends on K_d only, through the
    ///    coupled modes: [`FIT_CAP_ROUNDS`]);
    /// 2. the position condition 2 K_d / (dt K_p) by K_p alone;
    /// 3. the integral loop K_d K_p / (M_jj K_i) by K_i alone.
    ///
    /// Capping one gain at a time keeps as much stiffness and integral action as the limits
    /// allow: multiplying all three by one factor s (as the other controllers do) would scale
    /// the integral loop's limit by s too, and a joint that couples strongly (M_jj ≫ M_eff)
    /// would lose it — the 7-joint arm's joint 3 did on a 20 % heavier plant. A margin ≥ 2 on
    /// the integral loop keeps it stable on a plant up to twice as heavy as the model.
    ///
    /// Errors: `InvalidTimeStep`, `SingularMassMatrix` (as [`RbfnnDobGains::for_arm`]).
    pub fn for_arm(chain: &Chain<T, N>, dt: T) -> Result<Self, Error> {
        Self::for_arm_through(chain, dt, &LoopHardware::ideal())
    }

    /// [`PidGains::for_arm`] with its three caps taken through the hardware `hw`
    /// ([`crate::hardware_margins`]); bitwise [`PidGains::for_arm`] for ideal hardware.
    ///
    /// Errors as [`PidGains::for_arm`], and `InvalidHardware` for a bad `hw`.
    pub fn for_arm_through(chain: &Chain<T, N>, dt: T, hw: &LoopHardware<T>) -> Result<Self, Error> {
        check_time_step(dt)?;
        let fit = effective_inertia(chain)?;
        let wrist = default_arm_reference::<T>()?.wrist;
        let omega: T = nalgebra::convert(FIT_PID_OMEGA);
        let three: T = nalgebra::convert(3.0);
        let d = fitted_damping(&fit.min, wrist);
        let m = fit.max;
        let (kp, ki) = (m * (three * omega * omega), m * (omega * omega * omega));
        // 1. K_d alone (no stiffness, no integral): only the velocity loop binds.
        let mut gains = Self { kp: SVector::zeros(), ki: SVector::zeros(), kd: m * (three * omega) + d };
        cap(&mut gains, chain, dt, hw, |g, s| g.kd.component_mul_assign(s))?;
        // 2. K_p alone: the position condition 2 K_d / (dt K_p), exactly inversely proportional.
        gains.kp = kp;
        cap(&mut gains, chain, dt, hw, |g, s| g.kp.component_mul_assign(s))?;
        // 3. K_i alone: the integral loop K_d K_p / (M_jj K_i), exactly inversely proportional.
        gains.ki = ki;
        cap(&mut gains, chain, dt, hw, |g, s| g.ki.component_mul_assign(s))?;
        // 4. Through hardware the three loops share its lag: the later caps can lower the
        //    earlier margins, so a last cap scales the joint's bandwidth, K_d by s, K_p by s²,
        //    K_i by s³ (the pole placement's shape; with ideal hardware a no-op, not run).
        if !hw.is_ideal() {
            cap(&mut gains, chain, dt, hw, |g, s| {
                g.kd.component_mul_assign(s);
                g.kp.component_mul_assign(&s.component_mul(s));
                g.ki.component_mul_assign(&s.component_mul(s).component_mul(s));
            })?;
        }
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
        Self::for_arm_through(chain, dt, &LoopHardware::ideal())
    }

    /// [`ComputedTorqueGains::for_arm`] with the cap taken through the hardware `hw`
    /// ([`crate::hardware_margins`]); bitwise [`ComputedTorqueGains::for_arm`] for ideal
    /// hardware.
    ///
    /// Errors as [`ComputedTorqueGains::for_arm`], and `InvalidHardware` for a bad `hw`.
    pub fn for_arm_through(chain: &Chain<T, N>, dt: T, hw: &LoopHardware<T>) -> Result<Self, Error> {
        check_time_step(dt)?;
        let fit = effective_inertia(chain)?;
        let wrist = default_arm_reference::<T>()?.wrist;
        let mut gains = Self::triple_pole(nalgebra::convert(CTC_OMEGA), fitted_damping(&fit.min, wrist));
        cap(&mut gains, chain, dt, hw, |g, s| {
            g.kp.component_mul_assign(s);
            g.ki.component_mul_assign(s);
            g.kd.component_mul_assign(s);
            g.damping.component_mul_assign(s);
        })?;
        gains.validate()?;
        Ok(gains)
    }
}
