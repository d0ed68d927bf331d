//! Computed-torque control (inverse-dynamics feedback linearisation) on the nominal model:
//! a model-based reference point for the adaptive controller.
//!
//! τ = M̂(q) a + Ĉ(q, q̇)q̇ + Ĝ(q) + τ̂_f(q̇) + D ė,  a = q̈_d + K_d ė + K_p e + K_i ∫e dt,
//!
//! with e = q_d − q, i.e. `nominal.inverse_dynamics(q, q̇, a)` (eq. (1) of the nominal model,
//! without F_ext and τ_h) plus a joint-space damping D: inverse-dynamics control with integral
//! action (Siciliano et al., *Robotics*, §8.5). When the nominal model equals the plant and there
//! is no disturbance, M ë + (M K_d + D) ė + M K_p e + M K_i ∫e = 0. The default gains place a
//! triple pole at −ω; K_i = 0 gives the textbook PD form ([`ComputedTorqueGains::from_bandwidth`]).
//!
//! Why K_i: F_ext and τ_h are not in the model, and the outer-loop gains act through M(q), so a
//! light joint is soft: on the wrist (M_44 ≈ 0.0036 kg·m²) K_p = 900 1/s² is a stiffness of only
//! 3.2 N·m/rad against the ≈ 2.5 N·m of the paper's disturbance. The integral removes the slow
//! part of that error.
//!
//! Why D: the outer-loop gains are in acceleration units, so the physical damping a joint gets
//! from them is K_d·M_ii. On the light wrist of the default arm (M_44 ≈ 0.0036 kg·m²)
//! K_d = 60 1/s is only ≈ 0.22 N·m·s/rad, less than the negative damping of the paper's τ_h
//! (eq. (73), 0.7 + 0.4 N·m·s/rad near rest, `docs/paper-notes.md` reading 9): without D the
//! controller diverges on the wrist within 0.03 s under the paper's disturbance. The default
//! D = [`crate::TUNED_EXTRA_DAMPING`] = 1.5 N·m·s/rad is the same margin the tuned PID gets.

use nalgebra::{RealField, SVector};

use crate::controller::{check_step_inputs, Controller, Reference, StepResult};
use crate::error::{check_finite, check_nonnegative_gain, Error, Gain, Input};
use crate::integrate::State;
use crate::model::Chain;

/// Default natural frequency ω of [`ComputedTorqueGains::default_gains`], rad/s (the same
/// bandwidth as the tuned PID, [`crate::TUNED_OMEGA`]).
pub const CTC_OMEGA: f64 = 30.0;

/// Default damping ratio ζ of [`ComputedTorqueGains::from_bandwidth`] (critical damping).
pub const CTC_ZETA: f64 = 1.0;

/// Outer-loop gains of computed-torque control, one entry per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComputedTorqueGains<T: RealField + Copy, const N: usize> {
    /// Position gain K_p, 1/s² (≥ 0). Default 3ω² = 2700 (ω = 30 rad/s). Usual range 100 – 10⁴.
    pub kp: SVector<T, N>,
    /// Integral gain K_i, 1/s³ (≥ 0). Default ω³ = 27000; 0 for the PD form. Usual range 0 – 10⁵.
    pub ki: SVector<T, N>,
    /// Velocity gain K_d, 1/s (≥ 0). Default 3ω = 90. Usual range 20 – 200.
    pub kd: SVector<T, N>,
    /// Joint-space damping D added to the model-based torque, N·m·s/rad (≥ 0). Default 1.5
    /// ([`crate::TUNED_EXTRA_DAMPING`]); 0 gives textbook computed torque. Usual range 0 – 5.
    pub damping: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> ComputedTorqueGains<T, N> {
    /// K_p = ω², K_d = 2ζω on every joint: natural frequency `omega` (rad/s, > 0) and damping
    /// ratio `zeta` (≥ 0) of the linearised error dynamics, and joint damping `damping`
    /// (N·m·s/rad, ≥ 0). Errors `InvalidGain { gain: Tuning }`.
    pub fn from_bandwidth(omega: T, zeta: T, damping: T) -> Result<Self, Error> {
        if !(omega.is_finite() && omega > T::zero() && zeta.is_finite() && zeta >= T::zero()) {
            return Err(Error::InvalidGain { gain: Gain::Tuning, joint: 0 });
        }
        if !(damping.is_finite() && damping >= T::zero()) {
            return Err(Error::InvalidGain { gain: Gain::Tuning, joint: 0 });
        }
        let two = T::one() + T::one();
        let gains = Self {
            kp: SVector::repeat(omega * omega),
            ki: SVector::zeros(),
            kd: SVector::repeat(two * zeta * omega),
            damping: SVector::repeat(damping),
        };
        gains.validate()?;
        Ok(gains)
    }

    /// With integral action: a triple pole at −`omega` (rad/s, > 0) of the linearised error
    /// dynamics, (s + ω)³: K_p = 3ω², K_i = ω³, K_d = 3ω on every joint, and joint damping
    /// `damping` (N·m·s/rad, ≥ 0). Errors `InvalidGain { gain: Tuning }`.
    pub fn with_integral(omega: T, damping: T) -> Result<Self, Error> {
        if !(omega.is_finite() && omega > T::zero() && damping.is_finite() && damping >= T::zero()) {
            return Err(Error::InvalidGain { gain: Gain::Tuning, joint: 0 });
        }
        let gains = Self::triple_pole(omega, SVector::repeat(damping));
        gains.validate()?;
        Ok(gains)
    }

    /// The triple-pole outer loop (s + ω)³ of [`ComputedTorqueGains::with_integral`]:
    /// K_p = 3ω², K_i = ω³, K_d = 3ω on every joint (ω in rad/s), with joint damping `damping`
    /// (N·m·s/rad). Not validated.
    pub(super) fn triple_pole(omega: T, damping: SVector<T, N>) -> Self {
        let three = nalgebra::convert::<f64, T>(3.0);
        Self {
            kp: SVector::repeat(three * omega * omega),
            ki: SVector::repeat(omega * omega * omega),
            kd: SVector::repeat(three * omega),
            damping,
        }
    }

    /// The defaults: [`ComputedTorqueGains::with_integral`] with ω = [`CTC_OMEGA`] = 30 rad/s and
    /// D = [`crate::TUNED_EXTRA_DAMPING`] = 1.5 N·m·s/rad.
    pub fn default_gains() -> Self {
        Self::triple_pole(
            nalgebra::convert::<f64, T>(CTC_OMEGA),
            SVector::repeat(nalgebra::convert::<f64, T>(crate::controller::TUNED_EXTRA_DAMPING)),
        )
    }

    /// Checks every gain is finite and ≥ 0 (`InvalidGain { gain: ComputedTorque, joint }`).
    pub fn validate(&self) -> Result<(), Error> {
        for v in [&self.kp, &self.ki, &self.kd, &self.damping] {
            check_nonnegative_gain(v, Gain::ComputedTorque)?;
        }
        Ok(())
    }
}

/// Computed-torque controller on a nominal [`Chain`] (which may differ from the plant).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComputedTorque<T: RealField + Copy, const N: usize> {
    nominal: Chain<T, N>,
    gains: ComputedTorqueGains<T, N>,
    integral: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> ComputedTorque<T, N> {
    /// A computed-torque controller with validated `gains` on the `nominal` model.
    pub fn new(nominal: Chain<T, N>, gains: ComputedTorqueGains<T, N>) -> Result<Self, Error> {
        gains.validate()?;
        Ok(Self { nominal, gains, integral: SVector::zeros() })
    }

    /// With the default gains (ω = 30 rad/s, ζ = 1).
    pub fn with_default_gains(nominal: Chain<T, N>) -> Self {
        Self { nominal, gains: ComputedTorqueGains::default_gains(), integral: SVector::zeros() }
    }

    /// The nominal model.
    pub fn nominal(&self) -> &Chain<T, N> {
        &self.nominal
    }

    /// The gains.
    pub fn gains(&self) -> &ComputedTorqueGains<T, N> {
        &self.gains
    }
}

impl<T: RealField + Copy, const N: usize> Controller<T, N> for ComputedTorque<T, N> {
    /// Zeroes the integral of the error.
    fn reset(&mut self) {
        self.integral = SVector::zeros();
    }

    fn step(&mut self, t: T, state: &State<T, N>, reference: &Reference<T, N>, dt: T) -> StepResult<T, N> {
        check_step_inputs(t, state, reference, dt)?;
        let g = &self.gains;
        let e = reference.q - state.q;
        let ed = reference.qd - state.qd;
        let a = reference.qdd
            + g.kd.component_mul(&ed)
            + g.kp.component_mul(&e)
            + g.ki.component_mul(&self.integral);
        let tau = self.nominal.inverse_dynamics(&state.q, &state.qd, &a) + g.damping.component_mul(&ed);
        check_finite(&tau, Input::Torque)?;
        // The integral advances after the torque of this step (forward Euler, reading 7).
        let next = self.integral + e * dt;
        if next.iter().all(|x| x.is_finite()) {
            self.integral = next;
        }
        Ok(tau)
    }
}
