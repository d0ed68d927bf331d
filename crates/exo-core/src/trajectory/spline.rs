//! Via-point quintic spline: continuous position, velocity and acceleration.

use nalgebra::{RealField, SVector};

use super::{quintic, segment_overflows, Knot, Trajectory};
use crate::controller::Reference;
use crate::error::{Error, Input, TrajectoryIssue};

/// A motion through via points (t_k, p_k), k = 0 … n−1 (2 ≤ n ≤ M), with one quintic segment
/// per pair of neighbouring points and continuous q_d, q̇_d, q̈_d everywhere.
///
/// Each segment is the quintic Hermite polynomial that matches position, velocity and
/// acceleration at both of its ends, so continuity holds by construction; the velocities and
/// accelerations at the via points are chosen per joint by this rule:
///
/// * the first and last points are rest points: v = a = 0;
/// * at an interior point, with the neighbouring slopes s⁻ = (p_k − p_{k−1})/(t_k − t_{k−1}) and
///   s⁺ = (p_{k+1} − p_k)/(t_{k+1} − t_k): v_k = (s⁻ + s⁺)/2 when s⁻ and s⁺ have the same strict
///   sign, else v_k = 0 (a turning point or a pause: no overshoot past the via point);
/// * the accelerations follow the same rule on the velocities: with
///   g⁻ = (v_k − v_{k−1})/(t_k − t_{k−1}) and g⁺ = (v_{k+1} − v_k)/(t_{k+1} − t_k),
///   a_k = (g⁻ + g⁺)/2 when they have the same strict sign, else 0.
///
/// A repeated position (p_k = p_{k+1}) is therefore a pause with zero velocity. Before t_0 the
/// reference holds p_0, after t_{n−1} it holds p_{n−1}. `M` is the capacity (a fixed-size
/// buffer: no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViaPointSpline<T: RealField + Copy, const N: usize, const M: usize> {
    times: [T; M],
    knots: [Knot<T, N>; M],
    len: usize,
}

fn same_sign_mean<T: RealField + Copy>(a: T, b: T) -> T {
    if a * b > T::zero() {
        (a + b) * nalgebra::convert::<f64, T>(0.5)
    } else {
        T::zero()
    }
}

impl<T: RealField + Copy, const N: usize, const M: usize> ViaPointSpline<T, N, M> {
    /// Via points: `times` (s, strictly increasing) and `positions` (rad), of equal length n,
    /// 2 ≤ n ≤ M.
    ///
    /// Errors (`index` is the via point): `InvalidTrajectory` with `LengthMismatch` (index = the
    /// number of positions), `TooFew`/`TooMany` (index = n) or `NotIncreasing`;
    /// `NonFinite { input: Time | ReferencePosition, index }` for a non-finite time or position;
    /// `InvalidTrajectory { issue: Overflow, index: joint }` when a segment could evaluate to NaN
    /// or ±∞ (see [`super::segment_overflows`]).
    pub fn new(times: &[T], positions: &[SVector<T, N>]) -> Result<Self, Error> {
        let n = times.len();
        if positions.len() != n {
            return Err(Error::InvalidTrajectory {
                issue: TrajectoryIssue::LengthMismatch,
                index: positions.len(),
            });
        }
        if n < 2 {
            return Err(Error::InvalidTrajectory { issue: TrajectoryIssue::TooFew, index: n });
        }
        if n > M {
            return Err(Error::InvalidTrajectory { issue: TrajectoryIssue::TooMany, index: n });
        }
        check_times(times)?;
        if let Some(index) = positions.iter().position(|p| p.iter().any(|x| !x.is_finite())) {
            return Err(Error::NonFinite { input: Input::ReferencePosition, index });
        }
        let t = |k: usize| times.get(k).copied().unwrap_or_else(T::zero);
        let p = |k: usize| positions.get(k).copied().unwrap_or_else(SVector::zeros);
        let interior = |k: usize| k > 0 && k + 1 < n;
        // Velocities at the via points, then accelerations from them (rule in the type's docs).
        let vel: [SVector<T, N>; M] = core::array::from_fn(|k| {
            if !interior(k) {
                return SVector::zeros();
            }
            let before = (p(k) - p(k - 1)) / (t(k) - t(k - 1));
            let after = (p(k + 1) - p(k)) / (t(k + 1) - t(k));
            before.zip_map(&after, same_sign_mean)
        });
        let v = |k: usize| vel.get(k).copied().unwrap_or_else(SVector::zeros);
        let knots: [Knot<T, N>; M] = core::array::from_fn(|k| {
            let qdd = if interior(k) {
                let before = (v(k) - v(k - 1)) / (t(k) - t(k - 1));
                let after = (v(k + 1) - v(k)) / (t(k + 1) - t(k));
                before.zip_map(&after, same_sign_mean)
            } else {
                SVector::zeros()
            };
            Knot { q: p(k), qd: v(k), qdd }
        });
        // Refused when a segment could evaluate to NaN or ±∞ (huge positions, or via points so
        // close in time that the velocities and accelerations overflow).
        for k in 0..n.saturating_sub(1) {
            if let (Some(a), Some(b)) = (knots.get(k), knots.get(k + 1)) {
                if let Some(index) = segment_overflows(a, b, t(k + 1) - t(k)) {
                    return Err(Error::InvalidTrajectory { issue: TrajectoryIssue::Overflow, index });
                }
            }
        }
        let times = core::array::from_fn(t);
        Ok(Self { times, knots, len: n })
    }

    /// Number of via points n.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a spline has at least two via points.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The via-point times, s.
    pub fn times(&self) -> impl Iterator<Item = T> + '_ {
        self.times.iter().copied().take(self.len)
    }

    /// The via points as (position rad, velocity rad/s, acceleration rad/s²) chosen by the rule.
    pub fn via_points(&self) -> impl Iterator<Item = Reference<T, N>> + '_ {
        self.knots.iter().take(self.len).map(|k| Reference { q: k.q, qd: k.qd, qdd: k.qdd })
    }
}

/// Checks that `times` are finite and strictly increasing.
pub(crate) fn check_times<T: RealField + Copy>(times: &[T]) -> Result<(), Error> {
    if let Some(index) = times.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFinite { input: Input::Time, index });
    }
    match times.iter().zip(times.iter().skip(1)).position(|(a, b)| b <= a) {
        Some(k) => Err(Error::InvalidTrajectory { issue: TrajectoryIssue::NotIncreasing, index: k + 1 }),
        None => Ok(()),
    }
}

impl<T: RealField + Copy, const N: usize, const M: usize> Trajectory<T, N> for ViaPointSpline<T, N, M> {
    fn sample(&self, t: T) -> Reference<T, N> {
        let n = self.len;
        let first = self.knots.first().map(|k| k.q).unwrap_or_else(SVector::zeros);
        let last = self.knots.iter().take(n).last().map(|k| k.q).unwrap_or(first);
        // NaN and t before the first via point hold the first; +∞ falls through to the last.
        let start = self.times.first().copied().unwrap_or_else(T::zero);
        if t.partial_cmp(&start) != Some(core::cmp::Ordering::Greater) {
            return Reference::hold(first);
        }
        let segments = self
            .times
            .iter()
            .zip(self.times.iter().skip(1))
            .zip(self.knots.iter().zip(self.knots.iter().skip(1)))
            .take(n.saturating_sub(1));
        for ((&ta, &tb), (ka, kb)) in segments {
            if t < tb {
                return quintic(ka, kb, tb - ta, t - ta);
            }
        }
        Reference::hold(last)
    }
}
