//! Rehabilitation modes on the RBFNN-DOB (issue 33), chosen at run time on one controller.
//!
//! [`ModalController`] wraps an [`RbfnnDob`] and a model of the *device alone* (the
//! exoskeleton's links, motors and friction, without the patient's limb): it runs one of four
//! [`Mode`]s on the same network weights ω̂ and observer state D̂, so that switching is a method
//! call ([`ModalController::set_mode`]) and the adaptive states carry over. On the lumped plant of
//! eq. (1), M(q)q̈ + C(q, q̇)q̇ + G(q) + τ_f(q̇) = τ_c + τ_h, where M, C, G, τ_f are those of the
//! limb and the device together:
//!
//! * [`Mode::Tracking`]: the paper's eq. (58), bit for bit (the wrapped controller's own step).
//! * [`Mode::Transparent`]: τ_c = G_d(q) + C_d(q, q̇)q̇ + τ_f,d(q̇) + c_I M_d,k(q) q̈̂ — the device's
//!   own gravity (eq. (5)), Coriolis (eq. (4)) and friction, computed on the device model (RNEA of
//!   eq. (1) at q̈ = 0), plus an optional fraction c_I of its inertia (diagonal M_d,k, erratum 6)
//!   times the measured acceleration q̈̂. Neither Q̂ nor feedback on the reference is used, so the
//!   patient's torque, which the observer sees in Q̂, is not fought.
//! * [`Mode::Impedance`]: τ_c = transparent part + K(q_d − q) + D(q̇_d − q̇) [+ M_d,k(q) q̈_d]: a
//!   virtual spring-damper about the reference (Hogan 1985 impedance control), optionally with
//!   the device's inertia fed forward along the reference (inertia shaping).
//! * [`Mode::AssistAsNeeded`]: τ_c = transparent part + sat_b(ω̂ᵀΦ(x) − K_l α z_w), z_w = dz(z, Λw):
//!   the network of eq. (58) and the feedback of eq. (58) on the sliding variable z of eq. (15)
//!   with a dead zone of half-width Λw (a tunnel of width w about the path, in steady sliding), the
//!   assistance saturated at ±b, and the weights adapted by eq. (59) on z_w with σ replaced by the
//!   forgetting factor σ_a. Inside the tunnel z_w = 0, so the weights only forget (decay at rate
//!   Ξ_j σ_a): the assistance fades when the patient does the work — the adaptive controller with
//!   a forgetting term of Wolbrecht, Reinkensmeyer et al., "Optimizing compliant, model-based
//!   robotic assistance to promote neurorehabilitation", IEEE TNSRE 16(3), 2008. Q̂ is not
//!   subtracted (that would cancel the patient's own effort). The dead zone on z lets |e| exceed
//!   w while the path returns (ė against e); an optional wall on e itself, a critically damped
//!   spring of rate ω_w beyond ±w, −M_k ω_w² dz(e, w) − 2 M_k ω_w χ_e ė (χ_e fading the damping in
//!   over the first tenth of w past the edge, so the torque is continuous), keeps the path at
//!   the tunnel: the force-field tunnel of Banala, Agrawal et al. (IEEE TNSRE 17(1), 2009).
//!
//! In every mode the observer advances by eq. (53) with the torque actually applied, so Q̂
//! (eq. (54)) keeps estimating Q + H + ω̂ᵀΦ and the patient's effort ([`ModalController::effort`])
//! is valid whatever the mode. The network adapts in Tracking (eq. (59)) and AssistAsNeeded only;
//! in Transparent and Impedance it is evaluated (for the observer) but frozen.
//!
//! **Bumpless switching** (bumpless transfer by a decaying offset). At the first step after a
//! change of mode, of a mode's parameters or of the gains, the new law's torque τ_law is offset
//! by δ = τ_last − τ_law, the difference to the last applied torque; from then on τ = τ_law + δ
//! and |δ_i| shrinks by rate_i·dt every step until it is zero (the transition ends). So the
//! switch itself moves the torque by at most rate_i·dt, the offset by at most rate_i·dt per step,
//! and the new law's feedback acts in full from the first step (a slew limit on the whole torque
//! would starve that feedback, and the adaptation would wind up). `rate` is
//! [`SWITCH_RATE_LIMIT`] × the joint's effort limit per second by default
//! ([`ModalController::set_rate_limit`]). Outside transitions each mode is its own law
//! (Tracking exactly eq. (58)). Delay compensation ([`RbfnnDob::set_delay_compensation`]) acts
//! in Tracking only.

use nalgebra::{RealField, SVector};

use crate::controller::rbfnn_dob::RbfnnDob;
use crate::controller::{check_step_inputs, saturate, Controller, Reference, StepResult};
use crate::error::{check_nonnegative_gain, check_positive_gain, Error, Gain};
use crate::integrate::State;
use crate::model::Chain;

/// Default torque-rate limit of a mode or parameter switch, per joint, as a fraction of the
/// joint's effort limit per second (1/s): the rate limit is `SWITCH_RATE_LIMIT · τ_max,i` N·m/s.
///
/// 1/s crosses a joint's whole effort range in 1 s: on the default arm 60 N·m/s at the shoulder,
/// 30 at the elbow, 10 at the wrist, which moves the shoulder's gravity difference between two
/// modes (≈ 10–20 N·m) in 0.2–0.4 s — slow enough to be felt as a smooth change, and slow
/// enough that the default safety layer's actuator check (which sees the patient's reaction)
/// never trips. Usual 0.2–5 /s.
pub const SWITCH_RATE_LIMIT: f64 = 1.0;

/// [`Mode::Transparent`]'s parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transparent<T> {
    /// c_I: fraction of the device's own (diagonal) inertia compensated with the measured
    /// acceleration, dimensionless. 0 (default) compensates gravity, Coriolis and friction only;
    /// usual 0–0.2: the acceleration is a one-step-old backward difference of q̇, and on the
    /// default arm c_I = 0.2 lowers the interaction torque of a reach on every joint while 0.5
    /// makes it 14× worse at shoulder pitch (docs/modes.md).
    pub inertia_compensation: T,
}

impl<T: RealField + Copy> Default for Transparent<T> {
    fn default() -> Self {
        Self { inertia_compensation: T::zero() }
    }
}

/// [`Mode::Impedance`]'s parameters (per joint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impedance<T: RealField + Copy, const N: usize> {
    /// K: virtual stiffness about q_d, N·m/rad (≥ 0). Usual 5–100 at the shoulder and elbow,
    /// 1–10 at the wrist; lowered as the patient improves.
    pub stiffness: SVector<T, N>,
    /// D: virtual damping about q̇_d, N·m·s/rad (≥ 0). Usual 0.5–10 (about 2ζ√(K·M), ζ ≈ 0.7).
    pub damping: SVector<T, N>,
    /// Inertia shaping: feed the device's diagonal inertia M_d,k(q) q̈_d forward along the
    /// reference (true), or not (false).
    pub inertia_feedforward: bool,
}

/// [`Mode::AssistAsNeeded`]'s parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssistAsNeeded<T: RealField + Copy, const N: usize> {
    /// σ_a: forgetting factor replacing σ of eq. (59), dimensionless (≥ 0): the weights decay at
    /// rate Ξ_j σ_a (1/s) when the patient stays in the tunnel. Usual 0.1–2 with the paper's
    /// Ξ = 1.5 (a forgetting time of 0.3–7 s); keep dt·Ξ_j·σ_a < 2.
    pub forgetting: T,
    /// w: half-width of the tunnel about the path, rad (≥ 0): no assistance is learnt and no
    /// feedback acts while |z| ≤ Λw. Usual 0.02–0.2 rad (1–10°).
    pub tunnel: SVector<T, N>,
    /// b: bound on the assistance |ω̂ᵀΦ − K_l α z_w|, N·m (> 0). Usual a fraction (20–100 %) of
    /// the joint's effort limit.
    pub bound: SVector<T, N>,
    /// ω_w: rate of the tunnel's wall, 1/s (≥ 0; 0: no wall): beyond ±w the position error meets
    /// the stiffness M_k,ii ω_w² (N·m/rad) and the damping 2 M_k,ii ω_w (critical), one rate for
    /// every joint since both scale with the joint's inertia. Usual 100–300 1/s; a step of
    /// period dt runs it at most at 0.5 / dt (the wall's sampled loop).
    pub wall: T,
}

/// A rehabilitation mode of [`ModalController`] (module docs for each law).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode<T: RealField + Copy, const N: usize> {
    /// The paper's position tracker, eq. (58), bit for bit.
    Tracking,
    /// Zero-torque mode: the device compensates its own dynamics; the patient moves freely.
    Transparent(Transparent<T>),
    /// A virtual spring-damper about the reference.
    Impedance(Impedance<T, N>),
    /// Adaptive assistance with forgetting and a tolerance tunnel.
    AssistAsNeeded(AssistAsNeeded<T, N>),
}

/// Which [`Mode`], without its parameters (a small integer for records).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeKind {
    /// [`Mode::Tracking`] (0).
    Tracking = 0,
    /// [`Mode::Transparent`] (1).
    Transparent = 1,
    /// [`Mode::Impedance`] (2).
    Impedance = 2,
    /// [`Mode::AssistAsNeeded`] (3).
    AssistAsNeeded = 3,
}

impl<T: RealField + Copy, const N: usize> Mode<T, N> {
    /// Transparent without inertia compensation.
    pub fn transparent() -> Self {
        Mode::Transparent(Transparent::default())
    }

    /// Which mode this is.
    pub fn kind(&self) -> ModeKind {
        match self {
            Mode::Tracking => ModeKind::Tracking,
            Mode::Transparent(_) => ModeKind::Transparent,
            Mode::Impedance(_) => ModeKind::Impedance,
            Mode::AssistAsNeeded(_) => ModeKind::AssistAsNeeded,
        }
    }

    /// Checks the parameters: c_I finite in [0, 1]; K, D finite and ≥ 0 (`Gain::Impedance`,
    /// joint); σ_a and ω_w finite ≥ 0 (joint 0), w finite ≥ 0, b finite > 0
    /// (`Gain::AssistAsNeeded`).
    pub fn validate(&self) -> Result<(), Error> {
        match self {
            Mode::Tracking => Ok(()),
            Mode::Transparent(p) => {
                let c = p.inertia_compensation;
                if c.is_finite() && c >= T::zero() && c <= T::one() {
                    Ok(())
                } else {
                    Err(Error::InvalidGain { gain: Gain::Impedance, joint: 0 })
                }
            }
            Mode::Impedance(p) => {
                check_nonnegative_gain(&p.stiffness, Gain::Impedance)?;
                check_nonnegative_gain(&p.damping, Gain::Impedance)
            }
            Mode::AssistAsNeeded(p) => {
                if !(p.forgetting.is_finite() && p.forgetting >= T::zero()) {
                    return Err(Error::InvalidGain { gain: Gain::AssistAsNeeded, joint: 0 });
                }
                if !(p.wall.is_finite() && p.wall >= T::zero()) {
                    return Err(Error::InvalidGain { gain: Gain::AssistAsNeeded, joint: 0 });
                }
                check_nonnegative_gain(&p.tunnel, Gain::AssistAsNeeded)?;
                check_positive_gain(&p.bound, Gain::AssistAsNeeded)
            }
        }
    }
}

/// The RBFNN-DOB with run-time rehabilitation modes and bumpless switching (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalController<T: RealField + Copy, const N: usize, const IN: usize, const H: usize> {
    inner: RbfnnDob<T, N, IN, H>,
    device: Chain<T, N>,
    mode: Mode<T, N>,
    rate_limit: SVector<T, N>,
    last_tau: Option<SVector<T, N>>,
    /// A switch happened since the last step: the next step takes the offset.
    pending: bool,
    /// Bumpless-transfer offset δ added to the law's torque, N·m (zero outside transitions).
    offset: SVector<T, N>,
    last_qd: Option<SVector<T, N>>,
    effort: SVector<T, N>,
    assistance: SVector<T, N>,
}

/// The tunnel's wall (module docs): −M_k ω_w² dz(e, w) − 2 M_k ω_w χ_e ė, χ_e = min(1,
/// |dz(e, w)| / (w / 10)) (1 where w = 0); zero inside ±w and continuous at its edge.
fn wall<T: RealField + Copy, const N: usize>(
    e: &SVector<T, N>,
    ed: &SVector<T, N>,
    w: &SVector<T, N>,
    rate: T,
    mk: &SVector<T, N>,
) -> SVector<T, N> {
    if rate <= T::zero() {
        return SVector::zeros();
    }
    let beyond = dead_zone(e, w);
    let tenth: T = nalgebra::convert(0.1);
    let fade = beyond.zip_map(w, |b, w| {
        let ramp = w * tenth;
        if ramp > T::zero() {
            (b.abs() / ramp).min(T::one())
        } else {
            T::one()
        }
    });
    let two: T = nalgebra::convert(2.0);
    (beyond * (rate * rate) + fade.component_mul(ed) * (two * rate)).component_mul(mk)
}

/// The fastest wall the sampled loop takes at control period `dt`, 1/s: ω_w ≤ 0.5 / dt (the
/// wall's velocity gain 2 M_k ω_w then keeps dt·2ω_w ≤ 1, half the sampled loop's limit); a
/// faster `wall` is run at this rate.
fn wall_rate_limit<T: RealField + Copy>(dt: T) -> T {
    nalgebra::convert::<f64, T>(0.5) / dt
}

/// Dead zone: 0 inside ±w, x ∓ w outside.
fn dead_zone<T: RealField + Copy, const N: usize>(x: &SVector<T, N>, w: &SVector<T, N>) -> SVector<T, N> {
    x.zip_map(w, |x, w| {
        if x > w {
            x - w
        } else if x < -w {
            x + w
        } else {
            T::zero()
        }
    })
}

impl<T: RealField + Copy, const N: usize, const IN: usize, const H: usize> ModalController<T, N, IN, H> {
    /// Wraps `inner` (its gains, network and observer are the adaptive core of every mode) with
    /// `device`, the model of the exoskeleton alone (links, motors, friction; no limb) whose
    /// dynamics Transparent, Impedance and AssistAsNeeded compensate. Starts in
    /// [`Mode::Tracking`] with the rate limit [`SWITCH_RATE_LIMIT`] × the nominal effort limits.
    ///
    /// Passing the limb-plus-device model as `device` makes "transparent" a full weight support
    /// of the arm, which is a different mode (the patient is then carried).
    pub fn new(inner: RbfnnDob<T, N, IN, H>, device: Chain<T, N>) -> Self {
        let rate_limit = inner.nominal.effort_limits() * nalgebra::convert::<f64, T>(SWITCH_RATE_LIMIT);
        Self {
            inner,
            device,
            mode: Mode::Tracking,
            rate_limit,
            last_tau: None,
            pending: false,
            offset: SVector::zeros(),
            last_qd: None,
            effort: SVector::zeros(),
            assistance: SVector::zeros(),
        }
    }

    /// The current mode.
    pub fn mode(&self) -> &Mode<T, N> {
        &self.mode
    }

    /// Switches to `mode` (or changes its parameters), bumplessly: the jump to the new law is
    /// taken up by an offset that decays at `rate_limit` (module docs). The weights and
    /// the observer carry over. Errors (mode unchanged) as [`Mode::validate`].
    pub fn set_mode(&mut self, mode: Mode<T, N>) -> Result<(), Error> {
        mode.validate()?;
        if mode != self.mode {
            self.mode = mode;
            self.pending = self.last_tau.is_some();
        }
        Ok(())
    }

    /// Replaces the gains of eqs. (15), (53), (58), (59) online, bumplessly (as
    /// [`ModalController::set_mode`]). A new observer gain K keeps the estimate Q̂ continuous
    /// (D̂ is moved so that Q̂ = D̂ + K q̇ is unchanged at the last velocity). Errors (gains
    /// unchanged) as [`RbfnnDobGains::validate`](crate::RbfnnDobGains::validate).
    pub fn set_gains(&mut self, gains: crate::controller::RbfnnDobGains<T, N>) -> Result<(), Error> {
        gains.validate()?;
        if gains != self.inner.gains {
            let qd = self.last_qd.unwrap_or_else(SVector::zeros);
            self.inner.observer.set_gain_keeping_estimate(gains.k_obs, &qd)?;
            self.inner.gains = gains;
            self.pending = self.last_tau.is_some();
        }
        Ok(())
    }

    /// The torque-rate limit of a switch, N·m/s per joint.
    pub fn rate_limit(&self) -> &SVector<T, N> {
        &self.rate_limit
    }

    /// Sets the torque-rate limit of a switch, N·m/s per joint (finite, > 0; usual 10–500).
    /// Errors with `InvalidGain { gain: RateLimit, joint }`.
    pub fn set_rate_limit(&mut self, rate: SVector<T, N>) -> Result<(), Error> {
        check_positive_gain(&rate, Gain::RateLimit)?;
        self.rate_limit = rate;
        Ok(())
    }

    /// True while a switch's transition is under way (a switch not yet stepped, or an offset
    /// δ not yet zero).
    pub fn in_transition(&self) -> bool {
        self.pending || self.offset.iter().any(|d| *d != T::zero())
    }

    /// The bumpless-transfer offset δ of the last step, N·m (module docs); zero outside
    /// transitions.
    pub fn transition_offset(&self) -> &SVector<T, N> {
        &self.offset
    }

    /// Bounded adaptation of the wrapped controller ([`RbfnnDob::set_weight_bound`]); in
    /// AssistAsNeeded the bound applies to the weights adapted there too.
    pub fn set_weight_bound(&mut self, bound: Option<SVector<T, N>>) -> Result<(), Error> {
        self.inner.set_weight_bound(bound)
    }

    /// Bounded disturbance estimate of the wrapped controller
    /// ([`RbfnnDob::set_disturbance_bound`]; Tracking only, the other modes do not use Q̂).
    pub fn set_disturbance_bound(&mut self, bound: Option<SVector<T, N>>) -> Result<(), Error> {
        self.inner.set_disturbance_bound(bound)
    }

    /// The wrapped RBFNN-DOB (weights, observer, gains, internals).
    pub fn inner(&self) -> &RbfnnDob<T, N, IN, H> {
        &self.inner
    }

    /// The device model.
    pub fn device(&self) -> &Chain<T, N> {
        &self.device
    }

    /// The estimated patient torque of the last step, N·m (zero before the first step):
    ///
    /// τ̂_h = Q̂ − ω̂ᵀΦ(x) + ID_nom(q, q̇, q̈̂) − M_k(q) q̈̂,
    ///
    /// since Q̂ follows Q + H + ω̂ᵀΦ (eqs. (50)–(54), see `observer.rs`) and on the nominal model
    /// H = −(C q̇ + G + τ_f) − (M − M_k) q̈ (eq. (9)); whatever part of the plant the network has
    /// learnt, subtracting ω̂ᵀΦ leaves Q = τ_h plus the nominal model's error. q̈̂ is the backward
    /// difference of the measured velocity. It lags τ_h like Q̂, at the rate K_i/M_k,ii (1/s).
    pub fn effort(&self) -> &SVector<T, N> {
        &self.effort
    }

    /// The torque beyond the device's own compensation in the last step, τ_c − (G_d + C_d q̇ +
    /// τ_f,d), N·m: the assistance (or resistance) the patient receives. In Tracking it is the
    /// rest of eq. (58).
    pub fn assistance(&self) -> &SVector<T, N> {
        &self.assistance
    }

    /// The law of a mode other than Tracking: (τ, z_w to adapt on in AssistAsNeeded).
    fn law(
        &self,
        state: &State<T, N>,
        reference: &Reference<T, N>,
        net: &SVector<T, N>,
        qdd_est: &SVector<T, N>,
        device_comp: &SVector<T, N>,
        mk: &SVector<T, N>,
    ) -> (SVector<T, N>, Option<SVector<T, N>>) {
        let e = state.q - reference.q;
        let ed = state.qd - reference.qd;
        match &self.mode {
            Mode::Tracking => (*device_comp, None),
            Mode::Transparent(p) => {
                let tau = if p.inertia_compensation > T::zero() {
                    let md = self.device.mass_matrix_diagonal(&state.q);
                    device_comp + md.component_mul(qdd_est) * p.inertia_compensation
                } else {
                    *device_comp
                };
                (tau, None)
            }
            Mode::Impedance(p) => {
                let mut tau = device_comp - p.stiffness.component_mul(&e) - p.damping.component_mul(&ed);
                if p.inertia_feedforward {
                    tau += self.device.mass_matrix_diagonal(&state.q).component_mul(&reference.qdd);
                }
                (tau, None)
            }
            Mode::AssistAsNeeded(p) => {
                let g = &self.inner.gains;
                let z = g.lambda.component_mul(&e) + ed;
                let width = g.lambda.component_mul(&p.tunnel);
                let z_w = dead_zone(&z, &width);
                // χ: 0 at the tunnel's edge, 1 from twice its width (continuous in z).
                let chi = z_w.zip_map(&width, |x, w| if x.abs() >= w { T::one() } else { x.abs() / w });
                let damping = mk.component_mul(&g.lambda).component_mul(&chi).component_mul(&ed);
                // (The tunnel's wall, which needs dt, is added by the step.)
                let assist =
                    saturate(net, &p.bound) - g.k_l.component_mul(&g.alpha.component_mul(&z_w)) - damping;
                (device_comp + assist, Some(z_w))
            }
        }
    }
}

impl<T: RealField + Copy, const N: usize, const IN: usize, const H: usize> Controller<T, N>
    for ModalController<T, N, IN, H>
{
    /// The wrapped controller's reset (weights to zero, observer re-initialised), no transition
    /// pending; the mode and the rate limit are kept.
    fn reset(&mut self) {
        self.inner.reset();
        self.last_tau = None;
        self.pending = false;
        self.offset = SVector::zeros();
        self.last_qd = None;
        self.effort = SVector::zeros();
        self.assistance = SVector::zeros();
    }

    /// The current mode's torque (module docs), rate-limited during a transition.
    ///
    /// Errors, leaving every state unchanged: those of [`RbfnnDob`]'s step
    /// ([`check_step_inputs`], `SingularMassMatrix`, `NonFiniteOutput`).
    fn step(&mut self, t: T, state: &State<T, N>, reference: &Reference<T, N>, dt: T) -> StepResult<T, N> {
        check_step_inputs(t, state, reference, dt)?;
        let qdd_est = match &self.last_qd {
            Some(last) => (state.qd - last) / dt,
            None => SVector::zeros(),
        };
        let device_comp = self.device.inverse_dynamics(&state.q, &state.qd, &SVector::zeros());
        let mk = self.inner.nominal.mass_matrix_diagonal(&state.q);
        if mk.iter().any(|m| !(m.is_finite() && *m > T::zero())) {
            return Err(Error::SingularMassMatrix);
        }
        let limits = self.inner.nominal.effort_limits();
        // Bumpless transfer: δ ← τ_last − τ_law at a switch, then |δ_i| shrinks by rate_i·dt per
        // step; τ = τ_law + δ. So |Δτ| ≤ rate·dt at the switch, and the law acts in full from it.
        let (pending, offset, last, rate) = (self.pending, self.offset, self.last_tau, self.rate_limit);
        let transfer = |target: &SVector<T, N>| -> (SVector<T, N>, SVector<T, N>) {
            let start = match (&last, pending) {
                (Some(l), true) => l - target,
                _ => offset,
            };
            let shrink = rate * dt;
            let delta = start.zip_map(&shrink, |d, s| {
                if d > s {
                    d - s
                } else if d < -s {
                    d + s
                } else {
                    T::zero()
                }
            });
            (target + delta, delta)
        };
        let (tau, q_hat, net) = if let Mode::Tracking = self.mode {
            let before = if self.in_transition() { Some(self.inner) } else { None };
            let target = self.inner.step(t, state, reference, dt)?;
            if let Some(before) = before {
                let (tau, delta) = transfer(&target);
                let tau = if self.inner.saturate { saturate(&tau, &limits) } else { tau };
                // The observer must see the torque applied: redo its step from before.
                let mut observer = before.observer;
                if self.inner.use_observer {
                    if let Err(err) = observer.update(&mk, &self.inner.network_output, &tau, &state.qd, dt) {
                        self.inner = before;
                        return Err(err);
                    }
                    if let Some(b) = self.inner.disturbance_bound() {
                        observer.project(&state.qd, b);
                    }
                }
                self.inner.observer = observer;
                self.offset = delta;
                (tau, self.inner.q_hat, self.inner.network_output)
            } else {
                (target, self.inner.q_hat, self.inner.network_output)
            }
        } else {
            let q_hat = if self.inner.use_observer {
                self.inner.observer.estimate(&state.qd)
            } else {
                SVector::zeros()
            };
            let e = state.q - reference.q;
            let ed = state.qd - reference.qd;
            let x = self.inner.network_input(state, &e, &ed);
            let mut phi = SVector::<T, H>::zeros();
            self.inner.network.phi_into(&x, &mut phi);
            let net = if self.inner.use_rbf { self.inner.network.output(&phi) } else { SVector::zeros() };
            let (mut target, z_w) = self.law(state, reference, &net, &qdd_est, &device_comp, &mk);
            if let Mode::AssistAsNeeded(p) = &self.mode {
                let (e, ed) = (state.q - reference.q, state.qd - reference.qd);
                target -= wall(&e, &ed, &p.tunnel, p.wall.min(wall_rate_limit(dt)), &mk);
            }
            let target = if self.inner.saturate { saturate(&target, &limits) } else { target };
            let (tau, delta) =
                if self.in_transition() { transfer(&target) } else { (target, SVector::zeros()) };
            let tau = if self.inner.saturate { saturate(&tau, &limits) } else { tau };
            if !tau.iter().all(|x| x.is_finite()) {
                return Err(Error::NonFiniteOutput);
            }
            let mut observer = self.inner.observer;
            if self.inner.use_observer {
                observer.update(&mk, &net, &tau, &state.qd, dt)?;
            }
            let mut network = self.inner.network;
            if let (Some(z_w), Mode::AssistAsNeeded(p), true) = (z_w, &self.mode, self.inner.use_rbf) {
                let z_alpha = self.inner.gains.alpha.component_mul(&z_w);
                network.update(&phi, &z_alpha, &self.inner.gains.xi, p.forgetting, dt)?;
                if let Some(b) = self.inner.weight_bound() {
                    network.project_columns(b);
                }
            }
            self.inner.observer = observer;
            self.inner.network = network;
            self.inner.q_hat = q_hat;
            self.inner.z = self.inner.gains.lambda.component_mul(&e) + ed;
            self.inner.network_output = net;
            self.offset = delta;
            (tau, q_hat, net)
        };
        // τ̂_h = Q̂ − ω̂ᵀΦ + ID_nom(q, q̇, q̈̂) − M_k q̈̂ (see `effort`).
        let id = self.inner.nominal.inverse_dynamics(&state.q, &state.qd, &qdd_est);
        let effort = q_hat - net + id - mk.component_mul(&qdd_est);
        self.effort = if effort.iter().all(|x| x.is_finite()) { effort } else { SVector::zeros() };
        self.assistance = tau - device_comp;
        self.last_tau = Some(tau);
        self.pending = false;
        self.last_qd = Some(state.qd);
        Ok(tau)
    }
}
