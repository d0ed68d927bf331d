//! Minimum-jerk point-to-point motion (Flash & Hogan, 1985).

use nalgebra::{RealField, SVector};

use super::{quintic, Knot, Trajectory};
use crate::controller::Reference;
use crate::error::{check_finite, Error, Input, TrajectoryIssue};

/// Point-to-point motion from `q0` to `q1` over [t0, t0 + T], each joint along the
/// minimum-jerk profile (Flash & Hogan, J. Neurosci. 5:1688, 1985):
///
/// q_d(t) = q0 + (q1 − q0)(10s³ − 15s⁴ + 6s⁵),  s = (t − t0)/T,
///
/// with exact q̇_d = (q1 − q0)(30s² − 60s³ + 30s⁴)/T and q̈_d = (q1 − q0)(60s − 180s² + 120s³)/T².
/// q̇_d = q̈_d = 0 at both ends; the peak speed, at s = ½, is 1.875 |q1 − q0| / T. Before t0 the
/// reference holds q0, after t0 + T it holds q1 (so q, q̇, q̈ are continuous for all t).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimumJerk<T: RealField + Copy, const N: usize> {
    q0: SVector<T, N>,
    q1: SVector<T, N>,
    t0: T,
    duration: T,
}

impl<T: RealField + Copy, const N: usize> MinimumJerk<T, N> {
    /// From `q0` (rad) at `t0` (s) to `q1` (rad) at `t0 + duration` (s; usual 0.5–5 s for a
    /// reach).
    ///
    /// Errors `NonFinite { input: ReferencePosition, index }` for a non-finite position,
    /// `NonFinite { input: Time, index: 0 }` for a non-finite `t0`, and
    /// `InvalidTrajectory { issue: NonPositiveDuration, .. }` unless `duration` is finite and > 0,
    /// and `InvalidTrajectory { issue: Overflow, index: joint }` when a joint's motion cannot be
    /// represented: 400·|q1 − q0| / duration² (a bound on every term of q̈_d's evaluation, see
    /// [`quintic`]) not finite, or duration² underflowing to 0 (`duration` = 1e-300), so that
    /// sampling never returns NaN or ±∞.
    pub fn new(q0: SVector<T, N>, q1: SVector<T, N>, t0: T, duration: T) -> Result<Self, Error> {
        check_finite(&q0, Input::ReferencePosition)?;
        check_finite(&q1, Input::ReferencePosition)?;
        if !t0.is_finite() {
            return Err(Error::NonFinite { input: Input::Time, index: 0 });
        }
        if !(duration.is_finite() && duration > T::zero()) {
            return Err(Error::InvalidTrajectory { issue: TrajectoryIssue::NonPositiveDuration, index: 0 });
        }
        // q̈_d = P″(u)/T² and every Horner term of P, P′, P″ is at most 360·|q1 − q0|.
        let h2 = duration * duration;
        let bound = nalgebra::convert::<f64, T>(400.0);
        for (index, (a, b)) in q0.iter().zip(q1.iter()).enumerate() {
            let span = (*b - *a).abs() * bound;
            if !(h2 > T::zero()
                && span.is_finite()
                && (span / h2).is_finite()
                && (span / duration).is_finite())
            {
                return Err(Error::InvalidTrajectory { issue: TrajectoryIssue::Overflow, index });
            }
        }
        Ok(Self { q0, q1, t0, duration })
    }

    /// Start position, rad.
    pub fn start(&self) -> &SVector<T, N> {
        &self.q0
    }

    /// End position, rad.
    pub fn end(&self) -> &SVector<T, N> {
        &self.q1
    }

    /// Start time t0, s.
    pub fn start_time(&self) -> T {
        self.t0
    }

    /// Duration T, s.
    pub fn duration(&self) -> T {
        self.duration
    }
}

impl<T: RealField + Copy, const N: usize> Trajectory<T, N> for MinimumJerk<T, N> {
    fn sample(&self, t: T) -> Reference<T, N> {
        let tau = t - self.t0;
        // NaN holds the start; +∞ (and any t past the end) holds the end.
        if tau.partial_cmp(&T::zero()) != Some(core::cmp::Ordering::Greater) {
            return Reference::hold(self.q0);
        }
        if tau >= self.duration || !tau.is_finite() {
            return Reference::hold(self.q1);
        }
        let z = SVector::zeros();
        let a = Knot { q: self.q0, qd: z, qdd: z };
        let b = Knot { q: self.q1, qd: z, qdd: z };
        quintic(&a, &b, self.duration, tau)
    }
}
