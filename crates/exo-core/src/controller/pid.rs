//! The conventional PID baseline of the paper's §4 (Fig. 7, Table 2), and a fairly tuned PID.
//!
//! With the paper's PID convention e = q_d − q (note: the adaptive controller of eqs. (14)–(18)
//! uses the opposite sign, e = q − q_d):
//!
//! τ = K_p e + K_i ∫e dt + K_d (q̇_d − q̇),
//!
//! with diagonal gains (one value per joint). The integral advances by forward Euler over `dt`
//! *after* the torque of the step is computed (`docs/paper-notes.md`, reading 7), so the first
//! step after [`Controller::reset`] has no integral action.
//!
//! The paper's gains ([`PidGains::paper`]: K_p = 3, K_i = 2.5, K_d = 0.1 on every joint) are far
//! too soft for a realistic arm carrying the interaction torque τ_h of eq. (73), whose +0.4q̇₁,
//! +1.2q̇₂, +0.7q̇₄ terms are negative damping (reading 9). [`PidGains::tuned`] gives an honest
//! baseline by pole placement on the nominal diagonal inertia.

use nalgebra::{RealField, SVector};

use crate::controller::{check_step_inputs, Controller, Reference, StepResult};
use crate::error::{check_finite, check_nonnegative_gain, check_positive_gain, Error, Gain, Input};
use crate::integrate::State;
use crate::model::Chain;

/// Default closed-loop bandwidth ω of [`PidGains::tuned`], rad/s.
///
/// 30 rad/s (≈ 4.8 Hz) is about 30× the fastest component of the periodic reference
/// (0.4 Hz ≈ 2.5 rad/s, see [`crate::periodic_reference`]), so tracking lag is small, and it is
/// still far below the 1 kHz control rate (ω·dt = 0.03) and below typical structural modes of
/// a worn exoskeleton (≳ 10 Hz). Usual range 10 – 60 rad/s.
pub const TUNED_OMEGA: f64 = 30.0;

/// Default extra damping d of [`PidGains::tuned`], N·m·s/rad.
///
/// τ_h of eq. (73) has +0.4q̇₁, +1.2q̇₂, +0.7q̇₄ (negative damping; its sin(q̇) terms add up to
/// another 0.3, 0.9, 0.4 N·m·s/rad near rest). 1.5 N·m·s/rad exceeds the largest linear
/// coefficient (1.2) and the wrist's total (0.7 + 0.4 = 1.1), where the pole-placement part
/// 3mω is smallest (on the default arm M_44 ≈ 0.0036 kg·m², so 3mω ≈ 0.32 N·m·s/rad and
/// K_d ≈ 1.82). On the other joints 3mω (13 – 60 N·m·s/rad on the default arm) dominates
/// everything. Note that a disturbance scaled × 3 injects 3.3 N·m·s/rad on the wrist, more than
/// these defaults dominate: raise d above that for such runs. Usual range 0 – 5 N·m·s/rad.
pub const TUNED_EXTRA_DAMPING: f64 = 1.5;

/// Diagonal PID gains, one entry per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains<T: RealField + Copy, const N: usize> {
    /// Proportional gain K_p, N·m/rad (≥ 0). Paper: 3. Usual range 1 – 500 for an arm joint.
    pub kp: SVector<T, N>,
    /// Integral gain K_i, N·m/(rad·s) (≥ 0). Paper: 2.5. Usual range 0 – 5000.
    pub ki: SVector<T, N>,
    /// Derivative gain K_d, N·m·s/rad (≥ 0). Paper: 0.1. Usual range 0.1 – 50.
    pub kd: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> PidGains<T, N> {
    /// The same K_p (N·m/rad), K_i (N·m/(rad·s)), K_d (N·m·s/rad) on every joint.
    pub fn uniform(kp: T, ki: T, kd: T) -> Self {
        Self { kp: SVector::repeat(kp), ki: SVector::repeat(ki), kd: SVector::repeat(kd) }
    }

    /// The paper's conventional PID gains (§4, before Fig. 7): K_p = 3 N·m/rad,
    /// K_i = 2.5 N·m/(rad·s), K_d = 0.1 N·m·s/rad on every joint (printed with three entries for
    /// four joints; reading 4: the value is used for all joints).
    pub fn paper() -> Self {
        Self::uniform(
            nalgebra::convert::<f64, T>(3.0),
            nalgebra::convert::<f64, T>(2.5),
            nalgebra::convert::<f64, T>(0.1),
        )
    }

    /// Per-joint gains by pole placement on the nominal diagonal inertia m_i = M_ii(q0)
    /// (eq. (2), of `nominal`): each joint, seen as m_i q̈ = τ, gets a triple closed-loop pole
    /// at −ω, i.e. (s + ω)³ = s³ + 3ω s² + 3ω² s + ω³, hence
    ///
    /// K_d = 3 m_i ω + d,  K_p = 3 m_i ω²,  K_i = m_i ω³,
    ///
    /// where `extra_damping` d (N·m·s/rad, ≥ 0) dominates the negative damping the interaction
    /// torque τ_h of eq. (73) can inject (reading 9). `omega` is in rad/s (> 0). Defaults:
    /// [`TUNED_OMEGA`], [`TUNED_EXTRA_DAMPING`].
    ///
    /// Errors (`InvalidGain { gain: Tuning, .. }`) if ω or d is invalid, `NonFinite` if q0 is.
    pub fn tuned(
        nominal: &Chain<T, N>,
        q0: &SVector<T, N>,
        omega: T,
        extra_damping: T,
    ) -> Result<Self, Error> {
        if !(omega.is_finite() && omega > T::zero()) {
            return Err(Error::InvalidGain { gain: Gain::Tuning, joint: 0 });
        }
        if !(extra_damping.is_finite() && extra_damping >= T::zero()) {
            return Err(Error::InvalidGain { gain: Gain::Tuning, joint: 0 });
        }
        check_finite(q0, Input::Position)?;
        let m = nominal.mass_matrix(q0).diagonal();
        let three = nalgebra::convert::<f64, T>(3.0);
        let w2 = omega * omega;
        let gains = Self {
            kp: m * (three * w2),
            ki: m * (w2 * omega),
            kd: m.map(|mi| three * mi * omega + extra_damping),
        };
        gains.validate()?;
        Ok(gains)
    }

    /// Checks every gain is finite and ≥ 0; the error names the gain and the joint.
    pub fn validate(&self) -> Result<(), Error> {
        check_nonnegative_gain(&self.kp, Gain::Kp)?;
        check_nonnegative_gain(&self.ki, Gain::Ki)?;
        check_nonnegative_gain(&self.kd, Gain::Kd)
    }
}

/// The PID controller τ = K_p e + K_i ∫e dt + K_d (q̇_d − q̇), e = q_d − q (paper §4).
///
/// Optional anti-windup (off by default, to keep the paper's PID faithful): with
/// [`Pid::with_integral_limit`] the integral is clamped after each update so that
/// |K_i,j ∫e_j dt| ≤ limit_j; a natural limit is the plant's effort limit (N·m), beyond which the
/// integral term only winds up against the actuator saturation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid<T: RealField + Copy, const N: usize> {
    gains: PidGains<T, N>,
    integral: SVector<T, N>,
    integral_limit: Option<SVector<T, N>>,
}

impl<T: RealField + Copy, const N: usize> Pid<T, N> {
    /// A PID with validated `gains`, zero integral and no anti-windup.
    pub fn new(gains: PidGains<T, N>) -> Result<Self, Error> {
        gains.validate()?;
        Ok(Self { gains, integral: SVector::zeros(), integral_limit: None })
    }

    /// The same controller with anti-windup: |K_i ∫e dt| ≤ `limit` per joint, N·m (each > 0,
    /// finite; e.g. [`Chain::effort_limits`]). Errors `InvalidGain { gain: Ki, joint }`.
    pub fn with_integral_limit(mut self, limit: SVector<T, N>) -> Result<Self, Error> {
        check_positive_gain(&limit, Gain::Ki)?;
        self.integral_limit = Some(limit);
        self.clamp_integral();
        Ok(self)
    }

    /// The gains.
    pub fn gains(&self) -> &PidGains<T, N> {
        &self.gains
    }

    /// The integral ∫e dt of each joint, rad·s.
    pub fn integral(&self) -> &SVector<T, N> {
        &self.integral
    }

    /// The anti-windup limit on |K_i ∫e dt|, N·m, if enabled.
    pub fn integral_limit(&self) -> Option<&SVector<T, N>> {
        self.integral_limit.as_ref()
    }

    fn clamp_integral(&mut self) {
        if let Some(limit) = self.integral_limit {
            self.integral = self.integral.zip_zip_map(&self.gains.ki, &limit, |i, ki, l| {
                if ki > T::zero() {
                    let bound = l / ki;
                    i.max(-bound).min(bound)
                } else {
                    i
                }
            });
        }
    }
}

impl<T: RealField + Copy, const N: usize> Controller<T, N> for Pid<T, N> {
    /// Zeroes the integral.
    fn reset(&mut self) {
        self.integral = SVector::zeros();
    }

    fn step(&mut self, t: T, state: &State<T, N>, reference: &Reference<T, N>, dt: T) -> StepResult<T, N> {
        check_step_inputs(t, state, reference, dt)?;
        let e = reference.q - state.q;
        let de = reference.qd - state.qd;
        let g = &self.gains;
        let tau = g.kp.component_mul(&e) + g.ki.component_mul(&self.integral) + g.kd.component_mul(&de);
        check_finite(&tau, Input::Torque)?;
        let next = self.integral + e * dt;
        if next.iter().all(|x| x.is_finite()) {
            self.integral = next;
            self.clamp_integral();
        }
        Ok(tau)
    }
}
