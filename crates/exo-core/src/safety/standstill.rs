//! A reading frozen at standstill. The stuck-encoder check (`sensor.rs`) needs commanded or
//! measured motion; a reading that freezes while it says the arm is still escapes it. Here the
//! model decides instead: while a joint's position reading repeats exactly, the arm was in
//! equilibrium under the torque applied when it froze (whatever the patient contributes); a
//! *change* Δτ of the applied torque since then must accelerate the joint, q̈ = M(q)⁻¹ Δτ
//! (eq. (1) linearised about that equilibrium). The predicted travel ∫|∫q̈ dt| dt growing past
//! `frozen_travel` while the reading stays put is [`Check::FrozenReading`]. The typical case is
//! the controller winding up its torque against a reading that shows no motion (the disturbance
//! observer of eq. (53) takes the missing motion for a disturbance). A reading frozen while the
//! applied torque stays constant is invisible to the model — the caller's sequence counter
//! (`sequence.rs`) covers that case.

use nalgebra::{Cholesky, RealField, SVector};

use crate::integrate::State;
use crate::model::Chain;
use crate::safety::config::{SafetyConfig, FROZEN_TORQUE_FILTER};
use crate::safety::fault::Check;

/// Per joint: the (filtered) torque applied when the reading froze, the predicted velocity
/// and travel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FrozenMonitor<T: RealField + Copy, const N: usize> {
    last_q: Option<SVector<T, N>>,
    /// The applied torque low-passed with time constant [`FROZEN_TORQUE_FILTER`], N·m (`None`
    /// until the first torque the loop applied after a reading).
    filtered: Option<SVector<T, N>>,
    baseline: SVector<T, N>,
    frozen: [bool; N],
    velocity: SVector<T, N>,
    travel: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> FrozenMonitor<T, N> {
    pub(crate) fn new() -> Self {
        Self {
            last_q: None,
            filtered: None,
            baseline: SVector::zeros(),
            frozen: [false; N],
            velocity: SVector::zeros(),
            travel: SVector::zeros(),
        }
    }

    /// Per joint: the position reading repeated at the last reading.
    pub(crate) fn frozen(&self) -> [bool; N] {
        self.frozen
    }

    /// Feeds one (finite, plausible) reading and the torque `applied` over the interval that
    /// led to it. Errors with (FrozenReading, joint, predicted travel in rad).
    pub(crate) fn feed(
        &mut self,
        cfg: &SafetyConfig<T, N>,
        nominal: &Chain<T, N>,
        state: &State<T, N>,
        applied: &SVector<T, N>,
        dt: T,
    ) -> Result<(), (Check, usize, T)> {
        let Some(last) = self.last_q.replace(state.q) else {
            // The torque before the first reading is no command of the loop's (0 at the start).
            return Ok(());
        };
        let zero = T::zero();
        let tc = nalgebra::convert::<f64, T>(FROZEN_TORQUE_FILTER);
        let applied = match self.filtered {
            Some(f) => f + (applied - f) * (dt / (tc + dt)),
            None => *applied,
        };
        let applied = &*self.filtered.insert(applied);
        let mut delta = SVector::<T, N>::zeros();
        let mut any = false;
        let rows = state.q.iter().zip(last.iter()).zip(self.frozen.iter_mut()).enumerate();
        for (i, ((&q, &p), frozen)) in rows {
            let get = |v: &SVector<T, N>| v.get(i).copied().unwrap_or(zero);
            if q != p || get(&cfg.frozen_travel) <= zero {
                *frozen = false;
                continue;
            }
            if !*frozen {
                *frozen = true;
                if let Some(b) = self.baseline.get_mut(i) {
                    *b = get(applied);
                }
                if let (Some(v), Some(x)) = (self.velocity.get_mut(i), self.travel.get_mut(i)) {
                    (*v, *x) = (zero, zero);
                }
                continue;
            }
            let d = get(applied) - get(&self.baseline);
            let excess = d.abs() - get(&cfg.frozen_torque_allowance);
            if excess > zero {
                if let Some(x) = delta.get_mut(i) {
                    *x = if d > zero { excess } else { -excess };
                }
                any = true;
            }
        }
        let accel = if any {
            match Cholesky::new(nominal.mass_matrix(&state.q)) {
                Some(chol) => chol.solve(&delta),
                None => SVector::zeros(),
            }
        } else {
            SVector::zeros()
        };
        for (i, &frozen) in self.frozen.iter().enumerate() {
            let (Some(v), Some(x), Some(&a)) =
                (self.velocity.get_mut(i), self.travel.get_mut(i), accel.get(i))
            else {
                continue;
            };
            if !frozen {
                (*v, *x) = (zero, zero);
                continue;
            }
            *v += a * dt;
            *x += v.abs() * dt;
            let limit = cfg.frozen_travel.get(i).copied().unwrap_or(zero);
            if !(x.is_finite() && *x <= limit) {
                return Err((Check::FrozenReading, i, *x));
            }
        }
        Ok(())
    }
}
