//! Disturbance models: the torque the world adds to the actuators' τ_c in the plant.
//!
//! The plant of eq. (1) is M(q)q̈ + C(q, q̇) + G(q) + F_ext(t) = τ_c + τ_h, so the simulated
//! arm sees τ_c + d with the net external torque
//!
//! d(t, q, q̇) = τ_h(q, q̇) − F_ext(t).
//!
//! A [`Disturbance`] returns d. The simulation ([`crate::sim`]) evaluates it at every
//! Runge–Kutta stage (time and state of the stage), so it must be a smooth function of its
//! arguments for the integrator's order to hold; a stateful model may update itself in
//! [`Disturbance::torque`], but should then be prepared to be called 4 × substeps times per
//! control period with stage times that are not monotonic.

use nalgebra::{RealField, SVector};

use crate::integrate::State;

/// A net external joint torque d = τ_h − F_ext (eq. (1)), N·m.
pub trait Disturbance<T: RealField + Copy, const N: usize> {
    /// The net external torque at time `t` (s) and `state`, N·m, added to τ_c in the plant.
    fn torque(&mut self, t: T, state: &State<T, N>) -> SVector<T, N>;

    /// Returns a stateful model to its initial state. The default does nothing.
    fn reset(&mut self) {}
}

/// No disturbance: d = 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NoDisturbance;

impl<T: RealField + Copy, const N: usize> Disturbance<T, N> for NoDisturbance {
    fn torque(&mut self, _t: T, _state: &State<T, N>) -> SVector<T, N> {
        SVector::zeros()
    }
}

/// The paper's disturbance of §4 for the 4-DOF arm (SR, SP, EP, WY): the human–exoskeleton
/// interaction torque τ_h of eq. (73) and the external disturbance F_ext of eq. (74);
/// d = τ_h − F_ext.
///
/// Note (`docs/paper-notes.md`, reading 9): the +0.4q̇₁, +1.2q̇₂ and +0.7q̇₄ terms of τ_h are
/// *negative damping* (they push along the velocity), and near rest the +0.3 sin q̇₁,
/// +0.9 sin q̇₂, +0.4 sin q̇₄ terms add 0.3, 0.9, 0.4 N·m·s/rad more. They inject energy: on a
/// light distal link (the wrist) they make the open loop unstable with a fast pole ≈ 0.7 / I.
/// Only joint 3 (EP, −1.6q̇₃) is damped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PaperDisturbance;

impl PaperDisturbance {
    /// Human–exoskeleton interaction torque τ_h(q, q̇) of eq. (73), N·m (1-based joints):
    ///
    /// * τ_h1 = 0.4q̇₁ + sin(2q₁) + 0.3 sin(q̇₁)
    /// * τ_h2 = 1.2q̇₂ − 1.5 sin(q₂ + q₁) + 0.9 sin(q̇₂)
    /// * τ_h3 = −1.6q̇₃ − 2.2 sin(q₃) + 0.2 sin(q̇₃)
    /// * τ_h4 = 0.7q̇₄ − 1.3 sin(q₄ − q₂) + 0.4 sin(q̇₄)
    #[inline(always)]
    pub fn human_torque<T: RealField + Copy>(state: &State<T, 4>) -> SVector<T, 4> {
        let c = |x: f64| nalgebra::convert::<f64, T>(x);
        let (q, v) = (&state.q, &state.qd);
        // The eight sines at once, branch-free ([`crate::fast_trig`], within an ulp of libm).
        let args = [c(2.0) * q.x, q.y + q.x, q.z, q.w - q.y, v.x, v.y, v.z, v.w];
        let ([s2q1, s21, sq3, s42, sv1, sv2, sv3, sv4], _) = crate::fast_trig::sin_cos_all(&args);
        SVector::<T, 4>::new(
            c(0.4) * v.x + s2q1 + c(0.3) * sv1,
            c(1.2) * v.y - c(1.5) * s21 + c(0.9) * sv2,
            -c(1.6) * v.z - c(2.2) * sq3 + c(0.2) * sv3,
            c(0.7) * v.w - c(1.3) * s42 + c(0.4) * sv4,
        )
    }

    /// External disturbance F_ext(t) of eq. (74), N·m (t in s):
    ///
    /// * F₁ = 1.5 cos t + sin 2t
    /// * F₂ = 2 cos² t + 1.8 cos t
    /// * F₃ = 2.5 sin t − cos t sin 2t
    /// * F₄ = 1.2 sin 2t + 0.5 cos 3t
    #[inline(always)]
    pub fn external_force<T: RealField + Copy>(t: T) -> SVector<T, 4> {
        let c = |x: f64| nalgebra::convert::<f64, T>(x);
        let ([s1, s2, _], [c1, _, c3]) = crate::fast_trig::sin_cos_all(&[t, c(2.0) * t, c(3.0) * t]);
        SVector::<T, 4>::new(
            c(1.5) * c1 + s2,
            c(2.0) * c1 * c1 + c(1.8) * c1,
            c(2.5) * s1 - c1 * s2,
            c(1.2) * s2 + c(0.5) * c3,
        )
    }
}

impl<T: RealField + Copy> Disturbance<T, 4> for PaperDisturbance {
    /// d = τ_h(q, q̇) − F_ext(t), eqs. (1), (73), (74).
    fn torque(&mut self, t: T, state: &State<T, 4>) -> SVector<T, 4> {
        crate::simd::run_on_avx2!(
            [T: RealField + Copy] [T]
            Torque { t: T = t, state: &'a State<T, 4> = state } -> SVector<T, 4>,
            PaperDisturbance::human_torque(state) - PaperDisturbance::external_force(t)
        )
    }
}

/// Another disturbance multiplied by a constant `factor` (e.g. 3 for "disturbance × 3").
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Scaled<D, T = f64> {
    /// The disturbance being scaled.
    pub inner: D,
    /// The factor, dimensionless (any finite value; 0 switches it off, 1 leaves it unchanged).
    pub factor: T,
}

impl<D, T> Scaled<D, T> {
    /// `inner` × `factor`.
    pub fn new(inner: D, factor: T) -> Self {
        Self { inner, factor }
    }
}

impl<T: RealField + Copy, const N: usize, D: Disturbance<T, N>> Disturbance<T, N> for Scaled<D, T> {
    fn torque(&mut self, t: T, state: &State<T, N>) -> SVector<T, N> {
        self.inner.torque(t, state) * self.factor
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}

/// A disturbance given by a closure `f(t, state) -> d`, N·m.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DisturbanceFn<F>(pub F);

impl<T, const N: usize, F> Disturbance<T, N> for DisturbanceFn<F>
where
    T: RealField + Copy,
    F: FnMut(T, &State<T, N>) -> SVector<T, N>,
{
    fn torque(&mut self, t: T, state: &State<T, N>) -> SVector<T, N> {
        (self.0)(t, state)
    }
}

impl<T: RealField + Copy, const N: usize, D: Disturbance<T, N> + ?Sized> Disturbance<T, N> for &mut D {
    fn torque(&mut self, t: T, state: &State<T, N>) -> SVector<T, N> {
        (**self).torque(t, state)
    }

    fn reset(&mut self) {
        (**self).reset();
    }
}
