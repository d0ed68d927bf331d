//! A periodic external torque given by its Fourier series: a load that repeats, like the
//! paper's external disturbance F_ext(t) of eq. (74).

use nalgebra::{RealField, SMatrix, SVector};

use crate::disturbance::Disturbance;
use crate::error::{check_finite, Error, Gain, Input};
use crate::integrate::State;

/// Harmonics a [`FourierTorque`] can hold (k = 1 … 4): the paper's F_ext (eq. (74)) needs 3.
pub const FOURIER_HARMONICS: usize = 4;

/// d_i(t) = mean_i + Σ_k (cos_ik cos(2π k f t) + sin_ik sin(2π k f t)),  k = 1 … [`FOURIER_HARMONICS`]
/// (N·m per joint, t in s): a periodic external torque of fundamental frequency f (Hz) that
/// does not depend on the state. Unused harmonics have zero coefficients.
///
/// [`FourierTorque::paper_external`] is the paper's −F_ext(t) of eq. (74) in this form
/// (f = 1/(2π) Hz, i.e. ω = 1 rad/s); [`FourierTorque::external_for_arm`] scales it to any arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FourierTorque<T: RealField + Copy, const N: usize> {
    mean: SVector<T, N>,
    cos: SMatrix<T, N, FOURIER_HARMONICS>,
    sin: SMatrix<T, N, FOURIER_HARMONICS>,
    frequency: T,
}

impl<T: RealField + Copy, const N: usize> FourierTorque<T, N> {
    /// Mean (N·m), cosine and sine coefficients of harmonics 1 … 4 (N·m, one column per
    /// harmonic), fundamental frequency f (Hz, finite and ≥ 0; usual 0.05 – 2 Hz for loads
    /// of a rehabilitation session).
    ///
    /// Errors `NonFinite { input: Disturbance, index }` for a non-finite coefficient (the
    /// index is the joint), `InvalidGain { gain: HumanModel, joint: 0 }` for a frequency that
    /// is not finite and ≥ 0.
    pub fn new(
        mean: SVector<T, N>,
        cos: SMatrix<T, N, FOURIER_HARMONICS>,
        sin: SMatrix<T, N, FOURIER_HARMONICS>,
        frequency: T,
    ) -> Result<Self, Error> {
        check_finite(&mean, Input::Disturbance)?;
        for column in cos.column_iter().chain(sin.column_iter()) {
            check_finite(&column.into_owned(), Input::Disturbance)?;
        }
        if !(frequency.is_finite() && frequency >= T::zero()) {
            return Err(Error::InvalidGain { gain: Gain::HumanModel, joint: 0 });
        }
        Ok(Self { mean, cos, sin, frequency })
    }

    /// Mean, N·m.
    pub fn mean(&self) -> &SVector<T, N> {
        &self.mean
    }

    /// Cosine coefficients (joint × harmonic), N·m.
    pub fn cos(&self) -> &SMatrix<T, N, FOURIER_HARMONICS> {
        &self.cos
    }

    /// Sine coefficients (joint × harmonic), N·m.
    pub fn sin(&self) -> &SMatrix<T, N, FOURIER_HARMONICS> {
        &self.sin
    }

    /// Fundamental frequency f, Hz.
    pub fn frequency(&self) -> T {
        self.frequency
    }

    /// Every coefficient times `scale_i` on joint i (a per-joint gain, e.g. [`crate::human_scale`]).
    pub fn scaled_per_joint(&self, scale: &SVector<T, N>) -> Self {
        let mut out = *self;
        out.mean.component_mul_assign(scale);
        for ((mut cos, mut sin), s) in out.cos.row_iter_mut().zip(out.sin.row_iter_mut()).zip(scale.iter()) {
            cos *= *s;
            sin *= *s;
        }
        out
    }
}

/// The paper's F_ext(t) of eq. (74) as Fourier coefficients (ω = 1 rad/s), per joint
/// (SR, SP, EP, WY): (mean, cos k = 1…3, sin k = 1…3), N·m. With cos² t = (1 + cos 2t)/2 and
/// cos t sin 2t = (sin t + sin 3t)/2:
///
/// * F₁ = 1.5 cos t + sin 2t
/// * F₂ = 2 cos² t + 1.8 cos t = 1 + 1.8 cos t + cos 2t
/// * F₃ = 2.5 sin t − cos t sin 2t = 2 sin t − 0.5 sin 3t
/// * F₄ = 1.2 sin 2t + 0.5 cos 3t
pub(crate) const PAPER_EXTERNAL_SERIES: [(f64, [f64; 3], [f64; 3]); 4] = [
    (0.0, [1.5, 0.0, 0.0], [0.0, 1.0, 0.0]),
    (1.0, [1.8, 1.0, 0.0], [0.0, 0.0, 0.0]),
    (0.0, [0.0, 0.0, 0.0], [2.0, 0.0, -0.5]),
    (0.0, [0.0, 0.0, 0.5], [0.0, 1.2, 0.0]),
];

impl<T: RealField + Copy, const N: usize> FourierTorque<T, N> {
    /// d = −F_ext(t) with joint i taking the paper's component (i mod 4) + 1 of eq. (74) (the
    /// series form of [`FourierTorque::paper_external`]), unscaled: for N = 4 exactly the
    /// paper's −F_ext.
    pub fn paper_external_cycled() -> Self {
        let c = |x: f64| nalgebra::convert::<f64, T>(x);
        let mut mean = SVector::<T, N>::zeros();
        let mut cos = SMatrix::<T, N, FOURIER_HARMONICS>::zeros();
        let mut sin = SMatrix::<T, N, FOURIER_HARMONICS>::zeros();
        let rows = mean.iter_mut().zip(cos.row_iter_mut()).zip(sin.row_iter_mut());
        for (((mean, mut cos), mut sin), (m, a, b)) in rows.zip(PAPER_EXTERNAL_SERIES.iter().cycle()) {
            *mean = c(-m);
            cos.iter_mut().zip(a).for_each(|(dst, x)| *dst = c(-x));
            sin.iter_mut().zip(b).for_each(|(dst, x)| *dst = c(-x));
        }
        Self { mean, cos, sin, frequency: c(1.0) / T::two_pi() }
    }
}

impl<T: RealField + Copy> FourierTorque<T, 4> {
    /// The paper's external disturbance d = −F_ext(t) of eq. (74), for its 4-joint arm (the
    /// same torque as `-PaperDisturbance::external_force(t)`, evaluated as a Fourier series).
    pub fn paper_external() -> Self {
        Self::paper_external_cycled()
    }
}

impl<T: RealField + Copy, const N: usize> Disturbance<T, N> for FourierTorque<T, N> {
    fn torque(&mut self, t: T, _state: &State<T, N>) -> SVector<T, N> {
        let base = T::two_pi() * self.frequency * t;
        let mut d = self.mean;
        let mut harmonic = T::zero();
        for (cos, sin) in self.cos.column_iter().zip(self.sin.column_iter()) {
            harmonic += T::one();
            let (s, c) = (base * harmonic).sin_cos();
            d += cos * c + sin * s;
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::disturbance::PaperDisturbance;

    /// −F_ext(t) in the closed form of eq. (74).
    fn paper_closed_form(t: f64) -> SVector<f64, 4> {
        -PaperDisturbance::external_force(t)
    }

    #[test]
    fn paper_external_matches_eq_74() {
        let mut d = FourierTorque::<f64, 4>::paper_external();
        let s = State { q: SVector::zeros(), qd: SVector::zeros() };
        for k in 0..2000 {
            let t = k as f64 * 0.01 - 3.0;
            let err = (d.torque(t, &s) - paper_closed_form(t)).amax();
            assert!(err < 1e-12, "t = {t}: {err}");
        }
    }

    #[test]
    fn cycles_the_components_over_more_joints() {
        let mut d6 = FourierTorque::<f64, 6>::paper_external_cycled();
        let s = State { q: SVector::zeros(), qd: SVector::zeros() };
        let t = 0.7;
        let v = d6.torque(t, &s);
        let p = paper_closed_form(t);
        assert!((v[4] - p[0]).abs() < 1e-12 && (v[5] - p[1]).abs() < 1e-12 && (v[3] - p[3]).abs() < 1e-12);
    }

    #[test]
    fn refuses_non_finite_and_negative_frequency() {
        let z = SMatrix::<f64, 2, FOURIER_HARMONICS>::zeros();
        let mut bad = z;
        bad[(1, 2)] = f64::NAN;
        assert!(matches!(
            FourierTorque::new(SVector::<f64, 2>::zeros(), bad, z, 1.0),
            Err(Error::NonFinite { input: Input::Disturbance, index: 1 })
        ));
        assert!(FourierTorque::new(SVector::<f64, 2>::zeros(), z, z, -1.0).is_err());
        assert!(FourierTorque::new(SVector::<f64, 2>::zeros(), z, z, f64::INFINITY).is_err());
    }

    #[test]
    fn scaled_per_joint_scales_each_row() {
        let d = FourierTorque::<f64, 4>::paper_external();
        let mut half = d.scaled_per_joint(&SVector::<f64, 4>::new(1.0, 0.5, 2.0, 0.0));
        let s = State { q: SVector::zeros(), qd: SVector::zeros() };
        let (v, p) = (half.torque(1.3, &s), paper_closed_form(1.3));
        assert!((v[1] - 0.5 * p[1]).abs() < 1e-12 && (v[2] - 2.0 * p[2]).abs() < 1e-12 && v[3] == 0.0);
    }
}
