//! The safe state that holds: PD about the last trusted posture q_h with gravity compensation
//! from the nominal model (eq. (5)), every joint damped, the soft zones active,
//!
//! τ = G(q̂) + s ∘ [K (q_h − q̂) − D v̂ + τ_envelope(q̂, v̂)],  saturated at the effort limits,
//!
//! where q̂, v̂ are the trusted readings; for a joint whose position reading is distrusted, q̂
//! is q_h advanced by the trusted velocity (dead reckoning), and for a joint whose velocity
//! reading is distrusted, v̂ is the finite difference of its position reading where that is
//! usable (0 otherwise: gravity compensation only, and the brake, if any). A position that is
//! stuck, frozen, jumping or stale is not usable; after a consistency fault (drift, velocity
//! inconsistent) neither reading is trusted but the position's changes still damp. A non-zero
//! velocity repeating exactly for `stuck_steps` steps in the hold is a frozen frame and is
//! distrusted. The rate limit of the layer applies on entry and after.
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
use crate::safety::config::{SafeMode, SafetyConfig, HOLD_STABILITY_MARGIN};
use crate::safety::envelope::envelope_torque;
use crate::safety::fault::Check;
use crate::safety::sensor::{position_plausible, velocity_plausible};

/// Which readings the hold trusts, and its target and position estimates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HoldState<T: RealField + Copy, const N: usize> {
    /// The last trusted posture q_h, rad.
    pub(crate) target: SVector<T, N>,
    /// Dead-reckoned position of the joints whose position is distrusted, rad.
    pub(crate) estimate: SVector<T, N>,
    /// Per joint: the position reading is trusted.
    pub(crate) position_ok: [bool; N],
    /// Per joint: the velocity reading is trusted.
    pub(crate) velocity_ok: [bool; N],
    /// Per joint: changes of the position reading are usable for damping (true after a
    /// consistency fault, which cannot tell whether q or q̇ is wrong: a slowly drifting q still
    /// gives the right velocity plus a small constant).
    pub(crate) difference_ok: [bool; N],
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
            estimate: target,
            position_ok: [true; N],
            velocity_ok: [true; N],
            difference_ok: [true; N],
            velocity_repeats: [0; N],
            last_q: None,
            last_qd: None,
        }
    }

    /// Watches the velocity reading in the hold: a non-zero value that repeats exactly for
    /// `stuck_steps` steps is a frozen frame (a true velocity is never that constant) and is
    /// distrusted; then records the reading for the finite difference.
    pub(crate) fn observe(&mut self, cfg: &SafetyConfig<T, N>, reading: &State<T, N>) {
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
        self.last_q = Some(reading.q);
        self.last_qd = Some(reading.qd);
    }

    /// Distrusts the reading(s) the failed `check` on `joint` concerns.
    pub(crate) fn distrust(&mut self, check: Check, joint: usize) {
        let (pos, vel) = match check {
            Check::NonFinitePosition
            | Check::PositionImplausible
            | Check::PositionJump
            | Check::EncoderStuck
            | Check::FrozenReading
            | Check::PositionDrift => (true, false),
            Check::NonFiniteVelocity | Check::VelocityImplausible | Check::VelocityInconsistent => {
                (false, true)
            }
            Check::StaleReading => {
                self.position_ok = [false; N];
                self.velocity_ok = [false; N];
                return;
            }
            _ => (false, false),
        };
        if pos {
            if let (Some(ok), Some(e)) = (self.position_ok.get_mut(joint), self.estimate.get_mut(joint)) {
                if *ok {
                    *e = self.target.get(joint).copied().unwrap_or_else(T::zero);
                }
                *ok = false;
            }
        }
        if vel {
            if let Some(ok) = self.velocity_ok.get_mut(joint) {
                *ok = false;
            }
        }
    }

    /// The hold torque for `reading` (finite, within the effort limits) and the updated
    /// position estimates. `inertia` is the effective inertia per joint, kg·m².
    pub(crate) fn torque(
        &self,
        cfg: &SafetyConfig<T, N>,
        nominal: &Chain<T, N>,
        inertia: &SVector<T, N>,
        reading: &State<T, N>,
        dt: T,
    ) -> (SVector<T, N>, SVector<T, N>) {
        let damping = match &cfg.safe_mode {
            SafeMode::ZeroTorque => return (SVector::zeros(), self.estimate),
            SafeMode::HoldGravity { damping } => damping,
        };
        let zero = T::zero();
        let dt_ok = dt.is_finite() && dt > zero;
        let mut q = self.estimate;
        let mut v = SVector::<T, N>::zeros();
        let mut estimate = self.estimate;
        for i in 0..N {
            let get = |x: &SVector<T, N>| x.get(i).copied().unwrap_or(zero);
            let limit = get(&cfg.velocity_plausible);
            let clampv = |x: T| x.max(-limit).min(limit);
            let (rq, rv) = (get(&reading.q), get(&reading.qd));
            let p_ok = self.position_ok.get(i).copied().unwrap_or(false) && position_plausible(cfg, i, rq);
            let v_ok = self.velocity_ok.get(i).copied().unwrap_or(false) && velocity_plausible(cfg, i, rv);
            let d_ok = (p_ok || self.difference_ok.get(i).copied().unwrap_or(false))
                && position_plausible(cfg, i, rq);
            let qi = if p_ok { rq } else { get(&self.estimate) };
            let vi = if v_ok {
                clampv(rv)
            } else if d_ok && dt_ok {
                match self.last_q.and_then(|l| l.get(i).copied()) {
                    Some(prev) if prev.is_finite() => clampv((rq - prev) / dt),
                    _ => zero,
                }
            } else {
                zero
            };
            if !p_ok && v_ok && dt_ok {
                let m = get(&cfg.position_plausible_margin);
                let next = get(&self.estimate) + vi * dt;
                if let Some(e) = estimate.get_mut(i) {
                    *e = next.max(get(&cfg.position_lower) - m).min(get(&cfg.position_upper) + m);
                }
            }
            if let (Some(a), Some(b)) = (q.get_mut(i), v.get_mut(i)) {
                (*a, *b) = (qi, vi);
            }
        }
        let feedback = cfg.hold_stiffness.component_mul(&(self.target - q)) - damping.component_mul(&v)
            + envelope_torque(cfg, &State { q, qd: v });
        let scale = if dt_ok { gain_scale(cfg, inertia, dt) } else { SVector::repeat(T::one()) };
        let tau = nominal.gravity(&q) + scale.component_mul(&feedback);
        let tau = if tau.iter().all(|x| x.is_finite()) {
            tau
        } else {
            let g = nominal.gravity(&self.target);
            if g.iter().all(|x| x.is_finite()) {
                g
            } else {
                SVector::zeros()
            }
        };
        (saturate(&tau, &cfg.effort_limit), estimate)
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
