//! The safe state that holds: PD about the last trusted posture q_h with gravity compensation
//! from the nominal model (eq. (5)) on the joints whose readings are trusted, and gravity alone
//! — no feedback from any reading — on the joints whose readings are distrusted:
//!
//! trusted joint i:     τ_i = G_i(q̂) + s_i [K_i (q_h,i − q_i) − D_i v̂_i + τ_envelope,i(q, v̂)],
//! distrusted joint i:  τ_i = g⁰_i + λ_i (G_i(q̂) − g⁰_i),  λ_i = min(1, t_i / [`HOLD_GRAVITY_RAMP`]),
//!
//! saturated at the effort limits, where q̂ is the reading on the trusted joints and q_h on the
//! distrusted ones, t_i the time since joint i was distrusted, and g⁰_i the part of the output
//! at that moment that lies between 0 and G_i(q̂) (the output clamped to that interval): the
//! distrusted joint's torque is always between 0 and the gravity torque at the last trusted
//! posture — it never pushes beyond gravity, whatever its readings say — and it moves there
//! gradually. v̂ is the velocity reading, or, where only the velocity is distrusted (non-finite,
//! implausible, frozen in the hold), the finite difference of the trusted position reading.
//!
//! A joint is distrusted as a whole (position and velocity) by every position fault —
//! non-finite, implausible, jump, stuck, frozen — by every consistency fault (drift,
//! inconsistent velocity: the layer cannot tell which of q, q̇ is wrong, and a drifting
//! position's differences are the velocity plus the drift). An implausible actuator distrusts
//! no reading (since session 23, see [`HoldState::distrust`]): the joint keeps its PD hold
//! through the suspect actuator. Measured (session 25, docs/safety.md): distrusting it
//! instead contains the wrist 20 ms late without a brake (moved 0.19 rad, was a divergence) but
//! lets the elbow 20 ms late sink 1.2 rad on gravity alone, past its range. Using the velocity
//! of a joint whose position is wrong for damping is what made a sign-flipped encoder drive the
//! arm (issue 31: 49.6 rad/s): a flipped velocity makes −D v̂ a negative damping. A stale frame
//! distrusts every joint. A non-finite or implausible velocity alone distrusts only the velocity. The rate
//! limit of the layer applies on entry and after; the brake ([`crate::SafetyLayer::brake`],
//! `brake.rs`) is what then holds a distrusted joint.
//!
//! Stability: per joint, the hold loop with the torque held over dt is, on the effective
//! inertia m = 1/(M⁻¹)_ii, the map x⁺ = x + dt v⁺, v⁺ = v − dt (k x + d v)/m; with
//! a = dt²k/m, b = dt·d/m its poles lie inside the unit circle iff b < 2 and a + 2b < 4 (Jury).
//! The margin 1 − (a + 2b)/4 is 1 without feedback and 0 at the edge where the poles reach −1
//! (the torque alternating sign every step: chatter, then divergence). `s` scales the gains
//! down to [`HOLD_STABILITY_MARGIN`] for the step's dt; with `control_period` set, gains below
//! it are refused on construction. k and d include the soft-zone gains, which act in the hold.

use nalgebra::{RealField, SVector};

use crate::controller::saturate;
use crate::error::Error;
use crate::integrate::State;
use crate::model::Chain;
use crate::safety::config::{SafeMode, SafetyConfig, HOLD_GRAVITY_RAMP, HOLD_STABILITY_MARGIN};
use crate::safety::envelope::envelope_torque;
use crate::safety::fault::Check;
use crate::safety::sensor::{position_plausible, velocity_plausible};

/// Which readings the hold trusts, and its target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HoldState<T: RealField + Copy, const N: usize> {
    /// The last trusted posture q_h, rad.
    pub(crate) target: SVector<T, N>,
    /// Per joint: the position reading is trusted.
    pub(crate) position_ok: [bool; N],
    /// Per joint: the velocity reading is trusted.
    pub(crate) velocity_ok: [bool; N],
    /// Per distrusted joint: the output when it was distrusted, N·m (g⁰ before the clamp).
    entry: SVector<T, N>,
    /// Per distrusted joint: λ, the progress of the ramp to gravity, 0 – 1.
    ramp: SVector<T, N>,
    /// Per joint: steps the non-zero velocity reading repeated exactly.
    velocity_repeats: [u32; N],
    /// The previous reading (for the finite-difference velocity).
    pub(crate) last_q: Option<SVector<T, N>>,
    last_qd: Option<SVector<T, N>>,
}

impl<T: RealField + Copy, const N: usize> HoldState<T, N> {
    /// Enters the hold: the target is the last trusted posture, or the present reading where it
    /// is plausible (mid-range elsewhere) if there is none.
    pub(crate) fn enter(
        cfg: &SafetyConfig<T, N>,
        last_good: Option<&State<T, N>>,
        reading: &State<T, N>,
    ) -> Self {
        let half = nalgebra::convert::<f64, T>(0.5);
        let target = match last_good {
            Some(s) => s.q,
            None => SVector::from_fn(|i, _| {
                let get = |v: &SVector<T, N>| v.get(i).copied().unwrap_or_else(T::zero);
                let (lo, hi) = (get(&cfg.position_lower), get(&cfg.position_upper));
                let q = get(&reading.q);
                if position_plausible(cfg, i, q) {
                    q.max(lo).min(hi)
                } else {
                    (lo + hi) * half
                }
            }),
        };
        Self {
            target,
            position_ok: [true; N],
            velocity_ok: [true; N],
            entry: SVector::zeros(),
            ramp: SVector::zeros(),
            velocity_repeats: [0; N],
            last_q: None,
            last_qd: None,
        }
    }

    /// Watches the velocity reading in the hold: a non-zero value that repeats exactly for
    /// `stuck_steps` steps is a frozen frame (a true velocity is never that constant) and is
    /// distrusted; advances the ramps to gravity by dt; records the reading for the finite
    /// difference.
    pub(crate) fn observe(&mut self, cfg: &SafetyConfig<T, N>, reading: &State<T, N>, dt: T) {
        if let Some(prev) = self.last_qd {
            let rows = reading.qd.iter().zip(prev.iter()).zip(self.velocity_repeats.iter_mut());
            for (i, ((&v, &p), n)) in rows.enumerate() {
                *n = if v == p && v != T::zero() { n.saturating_add(1) } else { 0 };
                if cfg.stuck_steps > 0 && *n >= cfg.stuck_steps {
                    if let Some(ok) = self.velocity_ok.get_mut(i) {
                        *ok = false;
                    }
                }
            }
        }
        if dt.is_finite() && dt > T::zero() {
            let step = dt / nalgebra::convert::<f64, T>(HOLD_GRAVITY_RAMP);
            for (lam, ok) in self.ramp.iter_mut().zip(self.position_ok.iter()) {
                if !*ok {
                    *lam = (*lam + step).min(T::one());
                }
            }
        }
        self.last_q = Some(reading.q);
        self.last_qd = Some(reading.qd);
    }

    /// Distrusts the reading(s) the failed `check` on `joint` concerns; `output` is the layer's
    /// last output, from which a newly distrusted joint ramps to gravity. An implausible
    /// actuator concerns no reading: the joint keeps its damping (distrusting it let the
    /// paper's τ_h run the undamped wrist away after a trip on a fast-changing patient torque;
    /// a frozen encoder behind such a trip is the frozen-reading check's, which keeps running
    /// in the hold).
    pub(crate) fn distrust(&mut self, check: Check, joint: usize, output: &SVector<T, N>) {
        let whole = match check {
            Check::NonFinitePosition
            | Check::PositionImplausible
            | Check::PositionJump
            | Check::EncoderStuck
            | Check::FrozenReading
            | Check::PositionDrift
            | Check::VelocityInconsistent => true,
            Check::NonFiniteVelocity | Check::VelocityImplausible => {
                if let Some(ok) = self.velocity_ok.get_mut(joint) {
                    *ok = false;
                }
                return;
            }
            Check::StaleReading => {
                for i in 0..N {
                    self.distrust_joint(i, output);
                }
                return;
            }
            _ => false,
        };
        if whole {
            self.distrust_joint(joint, output);
        }
    }

    /// Distrusts position and velocity of joint `i` (the ramp to gravity starts there once).
    pub(crate) fn distrust_joint(&mut self, i: usize, output: &SVector<T, N>) {
        if let (Some(p), Some(v)) = (self.position_ok.get_mut(i), self.velocity_ok.get_mut(i)) {
            if *p {
                if let (Some(e), Some(lam)) = (self.entry.get_mut(i), self.ramp.get_mut(i)) {
                    *e = output.get(i).copied().unwrap_or_else(T::zero);
                    *lam = T::zero();
                }
            }
            *p = false;
            *v = false;
        }
    }

    /// The hold torque for `reading` (finite, within the effort limits). `inertia` is the
    /// effective inertia per joint, kg·m².
    pub(crate) fn torque(
        &self,
        cfg: &SafetyConfig<T, N>,
        nominal: &Chain<T, N>,
        inertia: &SVector<T, N>,
        reading: &State<T, N>,
        dt: T,
    ) -> SVector<T, N> {
        let damping = match &cfg.safe_mode {
            SafeMode::ZeroTorque => return SVector::zeros(),
            SafeMode::HoldGravity { damping } => damping,
        };
        let zero = T::zero();
        let dt_ok = dt.is_finite() && dt > zero;
        let mut q = self.target;
        let mut v = SVector::<T, N>::zeros();
        let mut trusted = SVector::<T, N>::zeros();
        for i in 0..N {
            let get = |x: &SVector<T, N>| x.get(i).copied().unwrap_or(zero);
            let limit = get(&cfg.velocity_plausible);
            let clampv = |x: T| x.max(-limit).min(limit);
            let (rq, rv) = (get(&reading.q), get(&reading.qd));
            let p_ok = self.position_ok.get(i).copied().unwrap_or(false) && position_plausible(cfg, i, rq);
            if !p_ok {
                continue;
            }
            let v_ok = self.velocity_ok.get(i).copied().unwrap_or(false) && velocity_plausible(cfg, i, rv);
            let vi = if v_ok {
                clampv(rv)
            } else if dt_ok {
                match self.last_q.and_then(|l| l.get(i).copied()) {
                    Some(prev) if prev.is_finite() => clampv((rq - prev) / dt),
                    _ => zero,
                }
            } else {
                zero
            };
            if let (Some(a), Some(b), Some(m)) = (q.get_mut(i), v.get_mut(i), trusted.get_mut(i)) {
                (*a, *b, *m) = (rq, vi, T::one());
            }
        }
        let feedback = cfg.hold_stiffness.component_mul(&(self.target - q)) - damping.component_mul(&v)
            + envelope_torque(cfg, &State { q, qd: v });
        let scale = if dt_ok { gain_scale(cfg, inertia, dt) } else { SVector::repeat(T::one()) };
        let g = nominal.gravity(&q);
        let g = if g.iter().all(|x| x.is_finite()) { g } else { SVector::zeros() };
        let pd = g + scale.component_mul(&feedback).component_mul(&trusted);
        let tau = SVector::<T, N>::from_fn(|i, _| {
            let get = |x: &SVector<T, N>| x.get(i).copied().unwrap_or(zero);
            if get(&trusted) > zero {
                return get(&pd);
            }
            let gi = get(&g);
            if self.position_ok.get(i).copied().unwrap_or(false) {
                return gi; // implausible at this step only: gravity at the last trusted posture
            }
            let e = get(&self.entry);
            let start = if gi >= zero { e.max(zero).min(gi) } else { e.min(zero).max(gi) };
            let start = if start.is_finite() { start } else { zero };
            start + get(&self.ramp) * (gi - start)
        });
        let tau = if tau.iter().all(|x| x.is_finite()) { tau } else { g };
        saturate(&tau, &cfg.effort_limit)
    }
}

/// The gains of the hold loop per joint: stiffness k = hold + soft-zone stiffness, damping
/// d = hold + the larger soft-zone damping, N·m/rad and N·m·s/rad.
fn loop_gains<T: RealField + Copy, const N: usize>(
    cfg: &SafetyConfig<T, N>,
) -> (SVector<T, N>, SVector<T, N>) {
    let k = cfg.hold_stiffness + cfg.soft_stiffness;
    let soft_d = cfg.soft_damping.zip_map(&cfg.velocity_damping, |a, b| a.max(b));
    (k, cfg.safe_mode.damping() + soft_d)
}

/// The stability margin 1 − (a + 2b)/4 of each joint's hold loop at `dt` (module docs).
pub(crate) fn margins<T: RealField + Copy, const N: usize>(
    cfg: &SafetyConfig<T, N>,
    inertia: &SVector<T, N>,
    dt: T,
) -> SVector<T, N> {
    let (k, d) = loop_gains(cfg);
    let c = |x: f64| nalgebra::convert::<f64, T>(x);
    SVector::from_fn(|i, _| {
        let get = |x: &SVector<T, N>| x.get(i).copied().unwrap_or_else(T::zero);
        let m = get(inertia);
        let load = (dt * dt * get(&k) + c(2.0) * dt * get(&d)) / m;
        T::one() - load / c(4.0)
    })
}

/// Per joint, the factor ≤ 1 that brings the hold loop to [`HOLD_STABILITY_MARGIN`] at `dt`.
fn gain_scale<T: RealField + Copy, const N: usize>(
    cfg: &SafetyConfig<T, N>,
    inertia: &SVector<T, N>,
    dt: T,
) -> SVector<T, N> {
    let required = nalgebra::convert::<f64, T>(HOLD_STABILITY_MARGIN);
    margins(cfg, inertia, dt).map(|margin| {
        let used = T::one() - margin; // (a + 2b)/4, linear in the gains
        let allowed = T::one() - required;
        if used.is_finite() && used > allowed {
            allowed / used
        } else if used.is_finite() {
            T::one()
        } else {
            T::zero()
        }
    })
}

/// Refuses hold gains whose margin at `dt` is below [`HOLD_STABILITY_MARGIN`].
pub(crate) fn check_stability<T: RealField + Copy, const N: usize>(
    cfg: &SafetyConfig<T, N>,
    inertia: &SVector<T, N>,
    dt: T,
) -> Result<(), Error> {
    if matches!(cfg.safe_mode, SafeMode::ZeroTorque) {
        return Ok(());
    }
    let required = nalgebra::convert::<f64, T>(HOLD_STABILITY_MARGIN);
    match margins(cfg, inertia, dt).iter().enumerate().find(|(_, m)| !(m.is_finite() && **m >= required)) {
        Some((joint, m)) => Err(Error::UnstableHold {
            joint,
            margin: m.to_subset().unwrap_or(f64::NAN),
            required: HOLD_STABILITY_MARGIN,
        }),
        None => Ok(()),
    }
}

/// The smallest effective inertia 1/(M⁻¹)_ii of each joint at the lower, middle and upper end
/// of the configured range, kg·m² (the diagonal of M where M cannot be inverted).
pub(crate) fn effective_inertia<T: RealField + Copy, const N: usize>(
    cfg: &SafetyConfig<T, N>,
    nominal: &Chain<T, N>,
) -> SVector<T, N> {
    let half = nalgebra::convert::<f64, T>(0.5);
    let postures = [cfg.position_lower, (cfg.position_lower + cfg.position_upper) * half, cfg.position_upper];
    let mut best = SVector::<T, N>::repeat(T::max_value().unwrap_or_else(T::one));
    for q in &postures {
        let m = nominal.mass_matrix(q);
        let eff = match m.try_inverse() {
            Some(inv) => inv.diagonal().map(|x| T::one() / x),
            None => m.diagonal(),
        };
        best = best.zip_map(&eff, |b, e| if e.is_finite() && e > T::zero() { b.min(e) } else { b });
    }
    best
}
