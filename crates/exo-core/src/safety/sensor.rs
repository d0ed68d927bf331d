//! Sensor plausibility: non-finite readings, readings outside the physical range, jumps larger
//! than possible within dt, and a stuck encoder.

use nalgebra::{RealField, SVector};

use crate::integrate::State;
use crate::safety::config::SafetyConfig;
use crate::safety::fault::Check;

/// Whether position `q` is within the physical range of joint `i` (finite, and not beyond a
/// hard limit by more than the plausibility margin).
pub(crate) fn position_plausible<T: RealField + Copy, const N: usize>(
    cfg: &SafetyConfig<T, N>,
    i: usize,
    q: T,
) -> bool {
    let get = |v: &SVector<T, N>| v.get(i).copied().unwrap_or_else(T::zero);
    let margin = get(&cfg.position_plausible_margin);
    q.is_finite() && q >= get(&cfg.position_lower) - margin && q <= get(&cfg.position_upper) + margin
}

/// Whether velocity `v` is physically possible on joint `i`.
pub(crate) fn velocity_plausible<T: RealField + Copy, const N: usize>(
    cfg: &SafetyConfig<T, N>,
    i: usize,
    v: T,
) -> bool {
    v.is_finite() && v.abs() <= cfg.velocity_plausible.get(i).copied().unwrap_or_else(T::zero)
}

/// The state of the plausibility checks: the last reading, how many steps it has been held
/// (a held value — a dropout — lets the true position move on, so the allowed jump grows with
/// the hold), and the stuck counters (repeats while the velocity reading says the joint moves).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SensorMonitor<T: RealField + Copy, const N: usize> {
    last_q: Option<SVector<T, N>>,
    held: [u32; N],
    repeats: [u32; N],
}

impl<T: RealField + Copy, const N: usize> SensorMonitor<T, N> {
    pub(crate) fn new() -> Self {
        Self { last_q: None, held: [0; N], repeats: [0; N] }
    }

    /// Checks one reading; on success remembers it. Errors with (check, joint, value).
    pub(crate) fn check(
        &mut self,
        cfg: &SafetyConfig<T, N>,
        state: &State<T, N>,
        dt: T,
    ) -> Result<(), (Check, usize, T)> {
        for (i, (&q, &v)) in state.q.iter().zip(state.qd.iter()).enumerate() {
            if !q.is_finite() {
                return Err((Check::NonFinitePosition, i, q));
            }
            if !v.is_finite() {
                return Err((Check::NonFiniteVelocity, i, v));
            }
            if !position_plausible(cfg, i, q) {
                return Err((Check::PositionImplausible, i, q));
            }
            if !velocity_plausible(cfg, i, v) {
                return Err((Check::VelocityImplausible, i, v));
            }
        }
        let mut repeats = self.repeats;
        let mut held = self.held;
        if let Some(last) = &self.last_q {
            let rows = state.q.iter().zip(last.iter()).zip(repeats.iter_mut().zip(held.iter_mut()));
            for (i, ((&q, &p), (count, hold))) in rows.enumerate() {
                let get = |v: &SVector<T, N>| v.get(i).copied().unwrap_or_else(T::zero);
                let jump = (q - p).abs();
                let steps = nalgebra::convert::<f64, T>(f64::from(*hold) + 1.0);
                let allowed = get(&cfg.velocity_plausible) * dt * steps + get(&cfg.jump_allowance);
                if !jump.is_finite() || jump > allowed {
                    return Err((Check::PositionJump, i, jump));
                }
                *hold = if q == p { hold.saturating_add(1) } else { 0 };
                // Only the velocity reading says the joint moves: a reference that commands
                // motion does not (a resisting patient, a joint lagging or saturated, the
                // start of a run — through a quantised encoder such a joint repeats its
                // reading while the reference moves on). The model's prediction from the
                // torque is the frozen-reading check's (`standstill.rs`).
                let measured = state.qd.get(i).copied().unwrap_or_else(T::zero).abs();
                if q == p && measured >= cfg.stuck_speed {
                    *count = count.saturating_add(1);
                } else {
                    *count = 0;
                }
                if cfg.stuck_steps > 0 && *count >= cfg.stuck_steps {
                    return Err((Check::EncoderStuck, i, nalgebra::convert::<f64, T>(f64::from(*count))));
                }
            }
        }
        self.repeats = repeats;
        self.held = held;
        self.last_q = Some(state.q);
        Ok(())
    }
}
