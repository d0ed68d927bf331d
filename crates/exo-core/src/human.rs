//! Human-torque models: what the patient's arm adds to the actuators' τ_c, like the paper's
//! interaction torque τ_h of eqs. (1) and (73).
//!
//! Each model is a [`Disturbance`]: the plant sees τ_c + d with d the model's torque, N·m, in
//! joint order SR, SP, EP, WY for the default arm. Combine them with [`Sum`] (e.g. a relaxed
//! patient's [`PassiveJoint`] plus the paper's [`crate::PaperDisturbance`]) and scale them with
//! [`crate::Scaled`]. Positive torque acts in the direction of positive joint motion.
//!
//! The numbers suggested below are orders of magnitude for an adult arm, meant for simulation
//! studies (see `docs/scenarios.md` for the sources and the choices); identify them per patient
//! before drawing clinical conclusions.

use nalgebra::{RealField, SVector};

use crate::disturbance::Disturbance;
use crate::error::{check_finite, check_nonnegative_gain, Error, Gain, Input};
use crate::integrate::State;
use crate::model::Chain;
use crate::trajectory::Trajectory;

fn vec4<T: RealField + Copy>(v: [f64; 4]) -> SVector<T, 4> {
    SVector::<T, 4>::from_iterator(v.iter().map(|&x| nalgebra::convert::<f64, T>(x)))
}

/// Default passive joint stiffness of a relaxed arm (SR, SP, EP, WY), N·m/rad.
///
/// Mid-range values of the order reported for relaxed shoulder/elbow (1–5 N·m/rad) and wrist
/// (≈ 0.5–1.5 N·m/rad) muscles and tissues; see `docs/scenarios.md`.
pub const ARM_PASSIVE_STIFFNESS: [f64; 4] = [3.0, 3.0, 2.0, 1.0];

/// Default passive joint damping of a relaxed arm (SR, SP, EP, WY), N·m·s/rad (usual 0.05–0.5).
pub const ARM_PASSIVE_DAMPING: [f64; 4] = [0.3, 0.3, 0.2, 0.1];

/// Default rest posture of the relaxed arm (SR, SP, EP, WY), rad: the arm hanging slightly
/// abducted and flexed, elbow at ≈ 35°, wrist neutral (inside the default limits).
pub const ARM_REST_POSTURE: [f64; 4] = [0.15, 0.20, 0.60, -0.10];

/// A relaxed patient: passive visco-elasticity of the muscles and tissues about a rest posture,
///
/// τ = −K (q − q_rest) − B q̇   (per joint, N·m),
///
/// K the passive stiffness (N·m/rad, usual 1–5 for the shoulder and elbow, 0.5–1.5 for the
/// wrist), B the passive damping (N·m·s/rad, usual 0.05–0.5) and q_rest the posture the relaxed
/// arm settles to (rad). Unlike the paper's τ_h (eq. (73)) it dissipates energy (B ≥ 0). A linear
/// model about mid-range: real passive torques stiffen near the ends of the range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassiveJoint<T: RealField + Copy, const N: usize> {
    stiffness: SVector<T, N>,
    damping: SVector<T, N>,
    rest: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> PassiveJoint<T, N> {
    /// Stiffness K (N·m/rad, ≥ 0), damping B (N·m·s/rad, ≥ 0), rest posture q_rest (rad).
    ///
    /// Errors `InvalidGain { gain: HumanModel, joint }` for a negative or non-finite K or B,
    /// `NonFinite { input: Position, index }` for a non-finite rest posture.
    pub fn new(stiffness: SVector<T, N>, damping: SVector<T, N>, rest: SVector<T, N>) -> Result<Self, Error> {
        check_nonnegative_gain(&stiffness, Gain::HumanModel)?;
        check_nonnegative_gain(&damping, Gain::HumanModel)?;
        check_finite(&rest, Input::Position)?;
        Ok(Self { stiffness, damping, rest })
    }

    /// Stiffness K, N·m/rad.
    pub fn stiffness(&self) -> &SVector<T, N> {
        &self.stiffness
    }

    /// Damping B, N·m·s/rad.
    pub fn damping(&self) -> &SVector<T, N> {
        &self.damping
    }

    /// Rest posture q_rest, rad.
    pub fn rest(&self) -> &SVector<T, N> {
        &self.rest
    }
}

impl<T: RealField + Copy> PassiveJoint<T, 4> {
    /// The default relaxed arm: [`ARM_PASSIVE_STIFFNESS`], [`ARM_PASSIVE_DAMPING`],
    /// [`ARM_REST_POSTURE`].
    pub fn arm() -> Self {
        Self {
            stiffness: vec4(ARM_PASSIVE_STIFFNESS),
            damping: vec4(ARM_PASSIVE_DAMPING),
            rest: vec4(ARM_REST_POSTURE),
        }
    }
}

impl<T: RealField + Copy, const N: usize> Disturbance<T, N> for PassiveJoint<T, N> {
    fn torque(&mut self, _t: T, state: &State<T, N>) -> SVector<T, N> {
        -(self.stiffness.component_mul(&(state.q - self.rest)) + self.damping.component_mul(&state.qd))
    }
}

/// An active patient who contributes a fraction β of the torque the motion needs, with a
/// reaction delay δ:
///
/// τ(t) = β ∘ ID_nominal(q_d(t′), q̇_d(t′), q̈_d(t′)),  t′ = max(t − δ, 0),
///
/// with ID_nominal the inverse dynamics M q̈ + C q̇ + G + τ_f of the *nominal* model (the patient
/// "knows" their arm, not the exoskeleton's exact plant) along the reference `reference`
/// (what the patient intends, e.g. the therapist's exercise shown on a screen). β per joint is
/// dimensionless (0 = passive, 1 = the patient does all the work; usual 0.1–0.5 in
/// active-assisted therapy); δ in s (usual 0.1–0.3 s, a human visuomotor reaction time). No
/// buffer is needed: the reference is evaluated at the delayed time. Before t = δ the patient
/// supplies β of the torque holding the start of the reference.
///
/// It depends on time only, so the plant's RK4 keeps its order; it is finite whenever the
/// reference is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveAssisted<T: RealField + Copy, const N: usize, R> {
    nominal: Chain<T, N>,
    reference: R,
    fraction: SVector<T, N>,
    delay: T,
}

impl<T: RealField + Copy, const N: usize, R: Trajectory<T, N>> ActiveAssisted<T, N, R> {
    /// The patient's share `fraction` β (per joint, finite, ≥ 0) of the nominal inverse
    /// dynamics along `reference`, delayed by `delay` δ (s, finite, ≥ 0).
    ///
    /// Errors `InvalidGain { gain: HumanModel, joint }` for a bad β (joint index) or δ (joint 0).
    pub fn new(nominal: Chain<T, N>, reference: R, fraction: SVector<T, N>, delay: T) -> Result<Self, Error> {
        check_nonnegative_gain(&fraction, Gain::HumanModel)?;
        if !delay.is_finite() || delay < T::zero() {
            return Err(Error::InvalidGain { gain: Gain::HumanModel, joint: 0 });
        }
        Ok(Self { nominal, reference, fraction, delay })
    }

    /// β per joint.
    pub fn fraction(&self) -> &SVector<T, N> {
        &self.fraction
    }

    /// δ, s.
    pub fn delay(&self) -> T {
        self.delay
    }

    /// The intended motion.
    pub fn reference(&self) -> &R {
        &self.reference
    }
}

impl<T: RealField + Copy, const N: usize, R: Trajectory<T, N>> Disturbance<T, N> for ActiveAssisted<T, N, R> {
    fn torque(&mut self, t: T, _state: &State<T, N>) -> SVector<T, N> {
        let t_delayed = (t - self.delay).max(T::zero());
        let r = self.reference.sample(t_delayed);
        let tau = self.nominal.inverse_dynamics(&r.q, &r.qd, &r.qdd).component_mul(&self.fraction);
        if tau.iter().all(|x| x.is_finite()) {
            tau
        } else {
            SVector::zeros()
        }
    }
}

/// Default resistance of [`Resistive`]: viscous part B_r (SR, SP, EP, WY), N·m·s/rad.
pub const ARM_RESISTIVE_DAMPING: [f64; 4] = [4.0, 4.0, 3.0, 0.3];

/// Default resistance of [`Resistive`]: constant part F_r (SR, SP, EP, WY), N·m.
pub const ARM_RESISTIVE_FRICTION: [f64; 4] = [2.0, 2.0, 1.5, 0.2];

/// Default smoothing speed v_s of [`Resistive`], rad/s.
pub const RESISTIVE_SPEED: f64 = 0.1;

/// A patient working against the device (resistance training): a torque opposing the motion,
///
/// τ = −B_r q̇ − F_r tanh(q̇ / v_s)   (per joint, N·m),
///
/// B_r the viscous resistance (N·m·s/rad, usual 1–5 at the shoulder and elbow, 0.1–0.5 at the
/// wrist), F_r the speed-independent resistance (N·m, usual 0.5–5; a few % to ≈ 10 % of an
/// adult's maximal voluntary elbow/shoulder torque of 40–70 N·m), v_s the speed below which the
/// constant part fades in smoothly (rad/s, usual 0.05–0.2; it keeps the model smooth for the
/// integrator). τ·q̇ ≤ 0 always: it only removes energy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resistive<T: RealField + Copy, const N: usize> {
    damping: SVector<T, N>,
    friction: SVector<T, N>,
    speed: T,
}

impl<T: RealField + Copy, const N: usize> Resistive<T, N> {
    /// B_r (N·m·s/rad, ≥ 0), F_r (N·m, ≥ 0), v_s (rad/s, > 0).
    ///
    /// Errors `InvalidGain { gain: HumanModel, joint }` for a negative or non-finite B_r or F_r,
    /// or (joint 0) a v_s that is not finite and > 0.
    pub fn new(damping: SVector<T, N>, friction: SVector<T, N>, speed: T) -> Result<Self, Error> {
        check_nonnegative_gain(&damping, Gain::HumanModel)?;
        check_nonnegative_gain(&friction, Gain::HumanModel)?;
        if !(speed.is_finite() && speed > T::zero()) {
            return Err(Error::InvalidGain { gain: Gain::HumanModel, joint: 0 });
        }
        Ok(Self { damping, friction, speed })
    }

    /// B_r, N·m·s/rad.
    pub fn damping(&self) -> &SVector<T, N> {
        &self.damping
    }

    /// F_r, N·m.
    pub fn friction(&self) -> &SVector<T, N> {
        &self.friction
    }

    /// v_s, rad/s.
    pub fn speed(&self) -> T {
        self.speed
    }
}

impl<T: RealField + Copy> Resistive<T, 4> {
    /// The default resistance: [`ARM_RESISTIVE_DAMPING`], [`ARM_RESISTIVE_FRICTION`],
    /// [`RESISTIVE_SPEED`].
    pub fn arm() -> Self {
        Self {
            damping: vec4(ARM_RESISTIVE_DAMPING),
            friction: vec4(ARM_RESISTIVE_FRICTION),
            speed: nalgebra::convert::<f64, T>(RESISTIVE_SPEED),
        }
    }
}

impl<T: RealField + Copy, const N: usize> Disturbance<T, N> for Resistive<T, N> {
    fn torque(&mut self, _t: T, state: &State<T, N>) -> SVector<T, N> {
        let v = &state.qd;
        let smooth = v.map(|x| (x / self.speed).tanh());
        -(self.damping.component_mul(v) + self.friction.component_mul(&smooth))
    }
}

/// The sum of two disturbances: d = a + b (nest for more, e.g. `Sum::new(a, Sum::new(b, c))`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sum<A, B> {
    /// First term.
    pub a: A,
    /// Second term.
    pub b: B,
}

impl<A, B> Sum<A, B> {
    /// `a` + `b`.
    pub fn new(a: A, b: B) -> Self {
        Self { a, b }
    }
}

impl<T: RealField + Copy, const N: usize, A: Disturbance<T, N>, B: Disturbance<T, N>> Disturbance<T, N>
    for Sum<A, B>
{
    fn torque(&mut self, t: T, state: &State<T, N>) -> SVector<T, N> {
        self.a.torque(t, state) + self.b.torque(t, state)
    }

    fn reset(&mut self) {
        self.a.reset();
        self.b.reset();
    }
}
