//! Human-torque models for any arm: the default arm's patient, scaled to another arm's joints
//! by their effective inertia.
//!
//! The default models ([`PassiveJoint::arm`], [`Resistive::arm`] and the paper's F_ext of
//! eq. (74)) are numbers for the paper's 4-joint arm and an adult's arm in it. On another arm
//! each joint i gets the default shoulder's (SP) values times its inertia ratio
//!
//! s_i = min(m_i / m_SP, e_i / e_SP),
//!
//! m_i the largest effective inertia M_eff,i = 1/(M⁻¹)_ii of joint i over its range and m_SP
//! that of the default arm's shoulder (≈ 0.32 kg·m²; [`crate::effective_inertia`]): the same
//! reference as the fitted gains of `for_arm` (`controller/fit.rs`). A stiffness, a damping
//! and a torque divided by an inertia are a squared rate, a rate and an acceleration, so every
//! joint sees the loads' *rates* of the default shoulder: an arm half as heavy gets a patient
//! half as strong. The second term caps that by the actuator: e_i is joint i's effort limit
//! and e_SP the default shoulder's (60 N·m), so no joint's patient is stronger, for its motor,
//! than the default patient is for the default shoulder's (a heavy joint with a small motor
//! would otherwise meet a patient it cannot overpower). This is a modelling choice for
//! simulation studies on a device without a human model; with an identified patient, build
//! the models from its own numbers.

use nalgebra::{RealField, SVector};

use crate::controller::default_arm_reference;
use crate::effective_inertia::effective_inertia;
use crate::error::Error;
use crate::fourier_torque::FourierTorque;
use crate::human::RESISTIVE_SPEED;
use crate::human::{PassiveJoint, Resistive};
use crate::human::{
    ARM_PASSIVE_DAMPING, ARM_PASSIVE_STIFFNESS, ARM_RESISTIVE_DAMPING, ARM_RESISTIVE_FRICTION,
};
use crate::model::Chain;

/// Where the relaxed patient's rest posture sits in each joint's range, as a fraction from the
/// lower limit (dimensionless): 0.3, near the start of the scenarios' motions (the default
/// arm's rest posture [`crate::ARM_REST_POSTURE`] is near the low end of its ranges too).
pub const HUMAN_REST_FRACTION: f64 = 0.3;

/// s_i = min(m_i / m_SP, e_i / e_SP) per joint (module docs), dimensionless; 1 on the default
/// arm's shoulder.
///
/// Errors `SingularMassMatrix` for a chain whose mass matrix is singular at some posture.
pub fn human_scale<T: RealField + Copy, const N: usize>(chain: &Chain<T, N>) -> Result<SVector<T, N>, Error> {
    let reference = default_arm_reference::<T>()?;
    let inertia = effective_inertia(chain)?.max / reference.shoulder;
    Ok(inertia.zip_map(&chain.effort_limits(), |s, e| s.min(e / reference.shoulder_effort)))
}

/// The default shoulder's (SP) entry of a per-joint default (SR, SP, EP, WY).
fn shoulder<T: RealField + Copy>(values: [f64; 4]) -> T {
    let [_, sp, _, _] = values;
    nalgebra::convert(sp)
}

impl<T: RealField + Copy, const N: usize> PassiveJoint<T, N> {
    /// The default relaxed patient on `chain`: K_i = K_SP · s_i, B_i = B_SP · s_i
    /// ([`ARM_PASSIVE_STIFFNESS`], [`ARM_PASSIVE_DAMPING`], [`human_scale`]), rest posture at
    /// [`HUMAN_REST_FRACTION`] of each joint's range.
    pub fn for_arm(chain: &Chain<T, N>) -> Result<Self, Error> {
        let s = human_scale(chain)?;
        let f: T = nalgebra::convert(HUMAN_REST_FRACTION);
        let rest = SVector::<T, N>::from_iterator(chain.joints.iter().map(|j| {
            let l = j.limits;
            l.lower + f * (l.upper - l.lower)
        }));
        Self::new(s * shoulder::<T>(ARM_PASSIVE_STIFFNESS), s * shoulder::<T>(ARM_PASSIVE_DAMPING), rest)
    }
}

impl<T: RealField + Copy, const N: usize> Resistive<T, N> {
    /// The default resisting patient on `chain`: B_r,i = B_r,SP · s_i, F_r,i = F_r,SP · s_i
    /// ([`ARM_RESISTIVE_DAMPING`], [`ARM_RESISTIVE_FRICTION`], [`human_scale`]), v_s =
    /// [`RESISTIVE_SPEED`].
    pub fn for_arm(chain: &Chain<T, N>) -> Result<Self, Error> {
        let s = human_scale(chain)?;
        Self::new(
            s * shoulder::<T>(ARM_RESISTIVE_DAMPING),
            s * shoulder::<T>(ARM_RESISTIVE_FRICTION),
            nalgebra::convert(RESISTIVE_SPEED),
        )
    }
}

impl<T: RealField + Copy, const N: usize> FourierTorque<T, N> {
    /// The paper's external disturbance −F_ext (eq. (74)) on `chain`: joint i takes component
    /// (i mod 4) + 1 of eq. (74) times s_i ([`human_scale`]).
    pub fn external_for_arm(chain: &Chain<T, N>) -> Result<Self, Error> {
        Ok(Self::paper_external_cycled().scaled_per_joint(&human_scale(chain)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{exoskeleton_arm, DEFAULT_BODY};
    use crate::disturbance::Disturbance;
    use crate::integrate::State;

    fn default_arm() -> Chain<f64, 4> {
        exoskeleton_arm(DEFAULT_BODY.0, DEFAULT_BODY.1).unwrap()
    }

    #[test]
    fn the_default_shoulder_keeps_the_default_numbers() {
        let arm = default_arm();
        let s = human_scale(&arm).unwrap();
        assert!((s[1] - 1.0).abs() < 1e-12);
        // The distal joints move less of the arm than the shoulder.
        assert!(s.iter().all(|&x| x > 0.0) && s[2] < 1.0 && s[3] < s[2], "{s}");
        let p = PassiveJoint::for_arm(&arm).unwrap();
        assert!((p.stiffness()[1] - ARM_PASSIVE_STIFFNESS[1]).abs() < 1e-12);
        let r = Resistive::for_arm(&arm).unwrap();
        assert!((r.friction()[1] - ARM_RESISTIVE_FRICTION[1]).abs() < 1e-12);
    }

    #[test]
    fn a_lighter_arm_gets_a_weaker_patient() {
        let arm = default_arm();
        let light = arm.with_mass_scale(0.5).unwrap();
        let (s, s_light) = (human_scale(&arm).unwrap(), human_scale(&light).unwrap());
        // SP, EP, WY are set by their inertia (SR by its motor, its inertia ratio is 1.8).
        for i in 1..4 {
            assert!((s_light[i] - s[i] * 0.5).abs() < 1e-9, "{s} {s_light}");
        }
        assert!(s_light[0] < s[0] && (s[0] - 1.0).abs() < 1e-12, "{s} {s_light}");
        let mut e = FourierTorque::external_for_arm(&light).unwrap();
        let state = State { q: SVector::zeros(), qd: SVector::zeros() };
        let full = -crate::PaperDisturbance::external_force(0.9);
        let d = e.torque(0.9, &state);
        for i in 0..4 {
            assert!((d[i] - full[i] * s_light[i]).abs() < 1e-9);
        }
    }

    #[test]
    fn a_small_motor_caps_the_patient() {
        let arm = default_arm();
        let mut joints = *arm.joints();
        joints[1].limits.effort = 6.0; // a tenth of the default shoulder's 60 N·m
        let weak = Chain::new(joints, arm.gravity_vector()).unwrap();
        let (s, s_weak) = (human_scale(&arm).unwrap(), human_scale(&weak).unwrap());
        assert!((s_weak[1] - 0.1).abs() < 1e-12, "{s_weak}");
        assert_eq!((s[0], s[2], s[3]), (s_weak[0], s_weak[2], s_weak[3]));
    }

    #[test]
    fn the_rest_posture_is_inside_the_range() {
        let arm = default_arm();
        let p = PassiveJoint::for_arm(&arm).unwrap();
        for (i, j) in arm.joints().iter().enumerate() {
            let r = p.rest()[i];
            assert!(r > j.limits.lower && r < j.limits.upper);
        }
    }
}
