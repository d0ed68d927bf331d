//! Guarded clearing of a latched fault: the conditions for leaving the safe state.

use nalgebra::{RealField, SVector};

use crate::error::{ClearRefusal, Error};
use crate::integrate::State;
use crate::safety::config::SafetyConfig;
use crate::safety::sensor::{position_plausible, velocity_plausible};

/// What happens to the wrapped controller's adaptive states (RBF weights, disturbance
/// estimate, integrators) when a fault is cleared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Adaptation {
    /// Reset them ([`crate::Controller::reset`]): the controller restarts from its initial
    /// state, which cannot resume a stale adaptation at full torque. The usual choice.
    Reset,
    /// Keep them (e.g. after a deadline fault whose cause is known and removed). Explicit,
    /// because what the controller learnt before the fault may be stale.
    Keep,
}

/// What the layer knows when asked to clear.
pub(crate) struct ClearContext<'a, T: RealField + Copy, const N: usize> {
    pub(crate) cfg: &'a SafetyConfig<T, N>,
    /// The last reading seen (in the safe state).
    pub(crate) reading: Option<&'a State<T, N>>,
    /// Time of the last step, s.
    pub(crate) now: T,
    /// The later of the fault's time and the last sensor failure seen in the safe state, s.
    pub(crate) since: T,
    /// Per joint: every distrusted sensor of the joint has been seen healthy since.
    pub(crate) healthy: [bool; N],
}

/// Ok when the fault may be cleared: at least `min_safe_time` in the safe state (and since the
/// last sensor failure seen in it), the last reading plausible, every distrusted sensor seen
/// healthy again, and the last reading inside the envelope (within the hard position limits,
/// |q̇| ≤ velocity_soft).
pub(crate) fn may_clear<T: RealField + Copy, const N: usize>(
    c: &ClearContext<'_, T, N>,
) -> Result<(), Error> {
    let refuse = |reason, joint| Err(Error::ClearRefused { reason, joint });
    let Some(reading) = c.reading else {
        return refuse(ClearRefusal::NoReading, 0);
    };
    let elapsed = c.now - c.since;
    if !(elapsed.is_finite() && elapsed >= c.cfg.min_safe_time) {
        return refuse(ClearRefusal::TooSoon, 0);
    }
    for i in 0..N {
        let get = |v: &SVector<T, N>| v.get(i).copied().unwrap_or_else(T::zero);
        let (q, v) = (get(&reading.q), get(&reading.qd));
        let plausible = position_plausible(c.cfg, i, q) && velocity_plausible(c.cfg, i, v);
        if !plausible || !c.healthy.get(i).copied().unwrap_or(false) {
            return refuse(ClearRefusal::SensorNotHealthy, i);
        }
        let inside = q >= get(&c.cfg.position_lower) && q <= get(&c.cfg.position_upper);
        if !inside || v.abs() > get(&c.cfg.velocity_soft) {
            return refuse(ClearRefusal::OutsideEnvelope, i);
        }
    }
    Ok(())
}
