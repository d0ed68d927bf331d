//! The multi-sine family ([`MultiSine`]) and the periodic reference of the paper's periodic
//! experiment ([`periodic_reference`], Fig. 7, Table 2).

use nalgebra::{RealField, SMatrix, SVector};

use super::Trajectory;
use crate::controller::Reference;
use crate::error::{Error, Input, TrajectoryIssue};

/// A sum of `K` sines per joint:
///
/// q_d,i(t) = offset_i + Σ_k a_ik sin(2π f_ik t + φ_ik),
///
/// with exact derivatives q̇_d,i = Σ a_ik w_ik cos(·), q̈_d,i = −Σ a_ik w_ik² sin(·),
/// w_ik = 2π f_ik. Row i of each matrix is joint i, column k is term k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultiSine<T: RealField + Copy, const N: usize, const K: usize> {
    offset: SVector<T, N>,
    amplitude: SMatrix<T, N, K>,
    frequency: SMatrix<T, N, K>,
    phase: SMatrix<T, N, K>,
}

impl<T: RealField + Copy, const N: usize, const K: usize> MultiSine<T, N, K> {
    /// Offsets (rad), amplitudes a (rad), frequencies f (Hz) and phases φ (rad).
    ///
    /// Errors `NonFinite { input: ReferencePosition, index: joint }` if any number of a joint
    /// is not finite, and `InvalidTrajectory { issue: Overflow, index: joint }` if a joint's
    /// |offset| + Σ|a|, Σ|a|·w or Σ|a|·w² (w = 2πf) is not finite: those bound q_d, q̇_d, q̈_d and
    /// every partial sum of them, so a trajectory that passes never samples to NaN or ±∞.
    pub fn new(
        offset: SVector<T, N>,
        amplitude: SMatrix<T, N, K>,
        frequency: SMatrix<T, N, K>,
        phase: SMatrix<T, N, K>,
    ) -> Result<Self, Error> {
        let bad_row = |m: &SMatrix<T, N, K>| m.row_iter().position(|r| r.iter().any(|x| !x.is_finite()));
        let bad = offset
            .iter()
            .position(|x| !x.is_finite())
            .or_else(|| bad_row(&amplitude))
            .or_else(|| bad_row(&frequency))
            .or_else(|| bad_row(&phase));
        if let Some(index) = bad {
            return Err(Error::NonFinite { input: Input::ReferencePosition, index });
        }
        let rows = offset.iter().zip(amplitude.row_iter().zip(frequency.row_iter()));
        for (index, (o, (a_row, f_row))) in rows.enumerate() {
            let (mut q, mut qd, mut qdd) = (o.abs(), T::zero(), T::zero());
            for (a, f) in a_row.iter().zip(f_row.iter()) {
                let (a, w) = (a.abs(), f.abs() * T::two_pi());
                let aw = a * w;
                q += a;
                qd += aw;
                qdd += aw * w;
            }
            if !(q.is_finite() && qd.is_finite() && qdd.is_finite()) {
                return Err(Error::InvalidTrajectory { issue: TrajectoryIssue::Overflow, index });
            }
        }
        Ok(Self { offset, amplitude, frequency, phase })
    }

    /// Offsets, rad.
    pub fn offset(&self) -> &SVector<T, N> {
        &self.offset
    }

    /// Amplitudes a_ik, rad.
    pub fn amplitude(&self) -> &SMatrix<T, N, K> {
        &self.amplitude
    }

    /// Frequencies f_ik, Hz.
    pub fn frequency(&self) -> &SMatrix<T, N, K> {
        &self.frequency
    }

    /// Phases φ_ik, rad.
    pub fn phase(&self) -> &SMatrix<T, N, K> {
        &self.phase
    }
}

impl<T: RealField + Copy, const N: usize, const K: usize> Trajectory<T, N> for MultiSine<T, N, K> {
    /// Finite for every `t`: the phase of each term is reduced to one period before the
    /// multiplication by 2π, arg = 2π·frac(f·t) + φ, so a huge `t` (1e308) gives a finite value
    /// instead of sin(±∞) = NaN. Where f·t is not finite (t = ±∞, NaN, or f·t overflowing) the
    /// fraction is taken as 0 — the limit of frac(f·t) for |f·t| ≥ 2⁵² in floating point, where
    /// every value is a whole number of periods. Callers that must reject non-finite time check
    /// it where it enters (the safety layer's `invalid_time`, the bindings).
    fn sample(&self, t: T) -> Reference<T, N> {
        // With AVX2 when the processor has it (`crate::simd::on_avx2`): the same floats.
        crate::simd::run_on_avx2!(
            [T: RealField + Copy, const N: usize, const K: usize] [T, N, K]
            Sample { sine: &'a MultiSine<T, N, K> = self, t: T = t } -> Reference<T, N>,
            sine.sample_here(t)
        )
    }
}

impl<T: RealField + Copy, const N: usize, const K: usize> MultiSine<T, N, K> {
    /// [`Trajectory::sample`] on the instruction set of the caller.
    #[inline(always)]
    fn sample_here(&self, t: T) -> Reference<T, N> {
        let w = self.frequency * T::two_pi();
        let cycles = self.frequency.map(|f| {
            let x = f * t;
            if x.is_finite() {
                x - x.floor()
            } else {
                T::zero()
            }
        });
        let arg = cycles * T::two_pi() + self.phase;
        // Every term's sine and cosine, a column at a time ([`crate::fast_trig`], branch-free).
        let (mut s, mut c) = (arg, arg);
        for ((sk, ck), ak) in s.data.0.iter_mut().zip(c.data.0.iter_mut()).zip(arg.data.0.iter()) {
            (*sk, *ck) = crate::fast_trig::sin_cos_all(ak);
        }
        let aw = self.amplitude.component_mul(&w);
        let aww = aw.component_mul(&w);
        Reference {
            q: self.offset + self.amplitude.component_mul(&s).column_sum(),
            qd: aw.component_mul(&c).column_sum(),
            qdd: -aww.component_mul(&s).column_sum(),
        }
    }
}

/// Fundamental frequency of [`periodic_reference`], Hz (period 5 s).
pub const PERIODIC_FREQUENCY: f64 = 0.2;

/// Offsets of [`periodic_reference`] (SR, SP, EP, WY), rad.
pub const PERIODIC_OFFSET: [f64; 4] = [0.55, 0.85, 1.25, -0.10];

/// Amplitudes of [`periodic_reference`] (SR, SP, EP, WY): (fundamental, second harmonic), rad.
pub const PERIODIC_AMPLITUDE: [(f64, f64); 4] = [(0.35, 0.10), (0.50, 0.15), (0.45, 0.10), (0.20, 0.05)];

/// The periodic reference of the paper's periodic experiment (Fig. 7, Table 2) on the default
/// 4-joint arm ([`crate::exoskeleton_arm`]), joints SR, SP, EP, WY.
///
/// The paper does not publish its trajectories (they come from an unpublished earlier study,
/// `docs/paper-notes.md`, reading 10), so this one is ours: a slow, repeated raise-and-lower of
/// the whole arm, as in a passive-mobilisation exercise. Each joint is
///
/// q_d,i(t) = o_i − a_i1 cos(2π f t) − a_i2 cos(4π f t),  f = 0.2 Hz (period 5 s),
///
/// i.e. a [`MultiSine`] with K = 2, frequencies (0.2, 0.4) Hz and phases −π/2 for both terms:
///
/// | joint | offset o (rad) | a_1 (rad) | a_2 (rad) | q_d(0) = o − a_1 − a_2 (min) | max | limits (rad) |
/// |---|---|---|---|---|---|---|
/// | SR | 0.55 | 0.35 | 0.10 | 0.10 | 0.803 | −0.52 … 2.09 |
/// | SP | 0.85 | 0.50 | 0.15 | 0.20 | 1.208 | −0.87 … 2.79 |
/// | EP | 1.25 | 0.45 | 0.10 | 0.70 | 1.60 | 0 … 2.53 |
/// | WY | −0.10 | 0.20 | 0.05 | −0.35 | 0.05 | −0.61 … 0.35 |
///
/// (the maxima are reached near 2πft = π, where the second harmonic gives a short dwell).
/// Every joint stays ≥ 0.26 rad inside its limits (WY, at the lower end).
///
/// At t = 0 each joint is at its lowest point with q̇_d(0) = 0 (so a plant started at rest at
/// q_d(0) starts on the reference), but q̈_d(0) = (2πf)²(a_1 + 4a_2) ≠ 0: 1.18, 1.74, 1.34,
/// 0.63 rad/s². The peak speeds are 0.60, 0.87, 0.71, 0.33 rad/s, well below the default
/// velocity limits (3, 3, 4, 4 rad/s).
pub fn periodic_reference<T: RealField + Copy>() -> MultiSine<T, 4, 2> {
    let c = |x: f64| nalgebra::convert::<f64, T>(x);
    let offset = SVector::<T, 4>::from_iterator(PERIODIC_OFFSET.iter().map(|&o| c(o)));
    let amplitude = SMatrix::<T, 4, 2>::from_fn(|i, k| {
        PERIODIC_AMPLITUDE.get(i).map_or(T::zero(), |&(a1, a2)| c(if k == 0 { a1 } else { a2 }))
    });
    let frequency = SMatrix::<T, 4, 2>::from_fn(|_, k| c(PERIODIC_FREQUENCY * (k as f64 + 1.0)));
    let phase = SMatrix::<T, 4, 2>::repeat(-T::frac_pi_2());
    MultiSine { offset, amplitude, frequency, phase }
}
