//! A trajectory given by samples (from recorded data), interpolated by quintic Hermite segments.

use nalgebra::{RealField, SVector};

use super::spline::check_times;
use super::{quintic, segment_overflows, Knot, Trajectory};
use crate::controller::Reference;
use crate::error::{Error, Input, TrajectoryIssue};

/// A reference given by n ≥ 1 samples (t_k, q_k, q̇_k, q̈_k) held in borrowed slices (no copy, no
/// allocation), interpolated between neighbouring samples by the quintic Hermite polynomial that
/// matches position, velocity and acceleration at both samples.
///
/// The result is C² (q, q̇, q̈ continuous) when the samples are consistent, and reproduces any
/// polynomial of degree ≤ 5 exactly. Outside [t_0, t_{n−1}] the reference holds the first or
/// last position with zero velocity and acceleration (a recording that does not end at rest
/// therefore has a jump in q̇_d at its end).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampled<'a, T: RealField + Copy, const N: usize> {
    times: &'a [T],
    q: &'a [SVector<T, N>],
    qd: &'a [SVector<T, N>],
    qdd: &'a [SVector<T, N>],
}

impl<'a, T: RealField + Copy, const N: usize> Sampled<'a, T, N> {
    /// Samples: `times` (s, strictly increasing), positions `q` (rad), velocities `qd` (rad/s) and
    /// accelerations `qdd` (rad/s²), all of the same length n ≥ 1.
    ///
    /// Errors: `InvalidTrajectory` with `LengthMismatch` (index = the differing length),
    /// `TooFew` (n = 0) or `NotIncreasing` (index = the sample); `NonFinite { input: Time |
    /// ReferencePosition | ReferenceVelocity | ReferenceAcceleration, index = the sample }`;
    /// `InvalidTrajectory { issue: Overflow, index: joint }` when the interpolation between two
    /// samples could overflow (huge values, or samples so close in time that Δq/Δt² overflows),
    /// so that sampling never returns NaN or ±∞.
    pub fn new(
        times: &'a [T],
        q: &'a [SVector<T, N>],
        qd: &'a [SVector<T, N>],
        qdd: &'a [SVector<T, N>],
    ) -> Result<Self, Error> {
        let n = times.len();
        if let Some(other) = [q.len(), qd.len(), qdd.len()].into_iter().find(|&l| l != n) {
            return Err(Error::InvalidTrajectory { issue: TrajectoryIssue::LengthMismatch, index: other });
        }
        if n == 0 {
            return Err(Error::InvalidTrajectory { issue: TrajectoryIssue::TooFew, index: 0 });
        }
        check_times(times)?;
        for (values, input) in [
            (q, Input::ReferencePosition),
            (qd, Input::ReferenceVelocity),
            (qdd, Input::ReferenceAcceleration),
        ] {
            if let Some(index) = values.iter().position(|v| v.iter().any(|x| !x.is_finite())) {
                return Err(Error::NonFinite { input, index });
            }
        }
        let knot = |k: usize| -> Option<Knot<T, N>> {
            Some(Knot { q: *q.get(k)?, qd: *qd.get(k)?, qdd: *qdd.get(k)? })
        };
        for (k, w) in times.windows(2).enumerate() {
            if let (Some(a), Some(b), [ta, tb]) = (knot(k), knot(k + 1), w) {
                if let Some(index) = segment_overflows(&a, &b, *tb - *ta) {
                    return Err(Error::InvalidTrajectory { issue: TrajectoryIssue::Overflow, index });
                }
            }
        }
        Ok(Self { times, q, qd, qdd })
    }

    /// The same without any check, for a caller that validated the samples once with
    /// [`Sampled::new`] and samples often. Never panics: with invalid samples the values are
    /// meaningless (or held) but the call is safe.
    pub fn new_unchecked(
        times: &'a [T],
        q: &'a [SVector<T, N>],
        qd: &'a [SVector<T, N>],
        qdd: &'a [SVector<T, N>],
    ) -> Self {
        Self { times, q, qd, qdd }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when there are no samples (only possible through [`Sampled::new_unchecked`]).
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    fn knot(&self, k: usize) -> Option<Knot<T, N>> {
        Some(Knot { q: *self.q.get(k)?, qd: *self.qd.get(k)?, qdd: *self.qdd.get(k)? })
    }
}

impl<T: RealField + Copy, const N: usize> Trajectory<T, N> for Sampled<'_, T, N> {
    fn sample(&self, t: T) -> Reference<T, N> {
        // k = number of samples at or before t: the segment is [k − 1, k].
        let k = self.times.partition_point(|&x| x <= t);
        if k == 0 {
            return Reference::hold(self.q.first().copied().unwrap_or_else(SVector::zeros));
        }
        if k == self.times.len() && self.times.last().is_some_and(|&l| t == l) {
            // Exactly at the last sample: the sample itself.
            if let Some(last) = self.knot(k - 1) {
                return Reference { q: last.q, qd: last.qd, qdd: last.qdd };
            }
        }
        match (self.times.get(k - 1), self.times.get(k), self.knot(k - 1), self.knot(k)) {
            (Some(&ta), Some(&tb), Some(a), Some(b)) => quintic(&a, &b, tb - ta, t - ta),
            _ => Reference::hold(
                self.q.get(k.min(self.q.len()).saturating_sub(1)).copied().unwrap_or_else(SVector::zeros),
            ),
        }
    }
}
