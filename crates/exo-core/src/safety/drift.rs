//! Position against integrated velocity: over a window, the change of the position reading
//! must agree with the trapezoidal integral of the velocity reading, Δq ≈ ∫q̇ dt. A drifting
//! position (velocity true), a velocity offset or scale error, a velocity reading frozen while
//! the position moves — each makes them disagree. The same check runs at two time scales: a
//! long window with a tight tolerance for slow drift ([`Check::PositionDrift`]) and a short one
//! for a grossly inconsistent velocity ([`Check::VelocityInconsistent`]).

use nalgebra::{RealField, SVector};

use crate::integrate::State;
use crate::safety::fault::Check;

/// One consistency window over all joints (no allocation: the start reading and the running
/// integral).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Consistency<T: RealField + Copy, const N: usize> {
    /// Position at the start of the window, rad.
    start: Option<SVector<T, N>>,
    /// ∫q̇ dt since the start, rad.
    integral: SVector<T, N>,
    /// Time since the start, s.
    elapsed: T,
    /// The previous velocity reading (for the trapezoid), rad/s.
    last_qd: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> Consistency<T, N> {
    pub(crate) fn new() -> Self {
        Self { start: None, integral: SVector::zeros(), elapsed: T::zero(), last_qd: SVector::zeros() }
    }

    /// Feeds one (finite, plausible) reading taken dt after the previous one. At the end of each
    /// window, |Δq − ∫q̇| > tolerance on a joint is `check` with the disagreement (rad).
    pub(crate) fn feed(
        &mut self,
        state: &State<T, N>,
        dt: T,
        window: T,
        tolerance: &SVector<T, N>,
        check: Check,
    ) -> Result<(), (Check, usize, T)> {
        let Some(start) = self.start else {
            self.restart(state);
            return Ok(());
        };
        let half = nalgebra::convert::<f64, T>(0.5);
        self.integral += (state.qd + self.last_qd) * (half * dt);
        self.elapsed += dt;
        self.last_qd = state.qd;
        if self.elapsed < window {
            return Ok(());
        }
        let mismatch = (state.q - start - self.integral).abs();
        self.restart(state);
        match mismatch.iter().zip(tolerance.iter()).position(|(m, t)| !(m.is_finite() && m <= t)) {
            Some(joint) => Err((check, joint, mismatch.get(joint).copied().unwrap_or_else(T::zero))),
            None => Ok(()),
        }
    }

    fn restart(&mut self, state: &State<T, N>) {
        self.start = Some(state.q);
        self.integral = SVector::zeros();
        self.elapsed = T::zero();
        self.last_qd = state.qd;
    }
}
