//! The disturbance at run time: exo-sim's `DisturbanceSource<N>` behind [`Disturbance`].

use core::any::Any;

use exo_core::{SMatrix, State, FOURIER_HARMONICS};

use super::arm::typed as typed_arm;
use super::{vector, with_joints, write, AnyError, Arm, Reference};
use crate::disturbance::{DisturbanceModel, DisturbanceSource, DisturbanceSpec as TypedSpec, HumanModel};
use crate::gains::{BuildError, Gain};
use crate::reference::ReferenceSource;

/// A disturbance d = τ_h − F_ext (added to τ_c in the plant, eq. (1)) whose joint count is known
/// at run time.
pub trait Disturbance: Send {
    /// The joint count.
    fn joints(&self) -> usize;
    /// Back to the initial state.
    fn reset(&mut self);
    /// d at `t` s and the state (q rad, q̇ rad/s) out, N·m, one value per joint.
    fn torque(&mut self, t: f64, q: &[f64], qd: &[f64], d: &mut [f64]) -> Result<(), AnyError>;
    /// The typed disturbance, as `Any` (a `DisturbanceSource<N>`).
    fn into_any(self: Box<Self>) -> Box<dyn Any>;
    /// The typed disturbance, as `Any` (a `DisturbanceSource<N>`).
    fn as_any(&self) -> &dyn Any;
    /// A copy in a new box (a built-in model; a custom disturbance is refused).
    fn boxed_clone(&self) -> Result<Box<dyn Disturbance>, AnyError>;
    /// True when it calls back into an interpreter (see `Controller::needs_gil`); false by
    /// default.
    fn needs_gil(&self) -> bool {
        false
    }
}

impl<const N: usize> Disturbance for DisturbanceSource<N> {
    fn joints(&self) -> usize {
        N
    }
    fn reset(&mut self) {
        exo_core::Disturbance::reset(self);
    }
    fn torque(&mut self, t: f64, q: &[f64], qd: &[f64], d: &mut [f64]) -> Result<(), AnyError> {
        let s = State { q: vector::<N>("q", q)?, qd: vector::<N>("qd", qd)? };
        write("d", &exo_core::Disturbance::torque(self, t, &s), d)
    }
    fn into_any(self: Box<Self>) -> Box<dyn Any> {
        self
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn boxed_clone(&self) -> Result<Box<dyn Disturbance>, AnyError> {
        match self {
            Self::Model(m) => Ok(Box::new(Self::Model(m.clone()))),
            Self::Custom(_) => Err(AnyError::Foreign { part: "disturbance (a custom one is not copied)" }),
        }
    }
    fn needs_gil(&self) -> bool {
        DisturbanceSource::needs_gil(self)
    }
}

/// A built-in disturbance as given (gains: one value or one per joint).
#[derive(Debug, Clone, PartialEq)]
pub enum DisturbanceSpec {
    /// d = 0.
    None,
    /// The paper's τ_h − F_ext, eqs. (73)–(74), for its 4 joints (`DisturbanceModel::paper_for`).
    Paper,
    /// The paper's interaction torque τ_h alone, eq. (73), for its 4 joints.
    PaperInteraction,
    /// The paper's external disturbance alone, −F_ext of eq. (74), for its 4 joints.
    PaperExternal,
    /// A default patient scaled to the arm's joints (`DisturbanceModel::for_arm`).
    Patient(HumanModel),
    /// τ = −K (q − rest) − B q̇: K N·m/rad, B N·m·s/rad (≥ 0), `rest` rad (one per joint).
    Passive {
        /// K, N·m/rad.
        stiffness: Gain,
        /// B, N·m·s/rad.
        damping: Gain,
        /// The rest posture, rad.
        rest: Vec<f64>,
    },
    /// τ = −damping q̇ − friction tanh(q̇ / speed): N·m·s/rad, N·m (≥ 0), rad/s (> 0).
    Resistive {
        /// N·m·s/rad.
        damping: Gain,
        /// N·m.
        friction: Gain,
        /// rad/s.
        speed: f64,
    },
    /// d_i(t) = mean_i + Σ_k cos_ik cos(2π k f t) + sin_ik sin(2π k f t), k = 1 … 4: N·m, the
    /// (joints × 4) arrays row-major, f Hz (finite, ≥ 0).
    Fourier {
        /// N·m, one per joint.
        mean: Vec<f64>,
        /// N·m, row-major (joints × 4).
        cos: Vec<f64>,
        /// N·m, row-major (joints × 4).
        sin: Vec<f64>,
        /// Hz.
        frequency: f64,
    },
}

fn boxed<const N: usize>(model: DisturbanceModel<N>) -> Box<dyn Disturbance> {
    Box::new(DisturbanceSource::Model(model))
}

/// The typed model of `part`, a built-in one of `N` joints (`name` in the message).
fn typed_model<const N: usize>(
    part: &dyn Disturbance,
    name: &'static str,
) -> Result<DisturbanceModel<N>, AnyError> {
    match part.as_any().downcast_ref::<DisturbanceSource<N>>() {
        Some(DisturbanceSource::Model(m)) => Ok(m.clone()),
        Some(DisturbanceSource::Custom(_)) => Err(AnyError::Foreign { part: name }),
        None => Err(AnyError::Mismatch { part: name, expected: N, got: part.joints() }),
    }
}

/// The disturbance `spec` on `arm`'s joints.
pub fn disturbance(spec: DisturbanceSpec, arm: &dyn Arm) -> Result<Box<dyn Disturbance>, AnyError> {
    build(&spec, arm.joints(), Some(arm))
}

/// The disturbance `spec` for `joints` joints (a default patient, which is scaled to an arm,
/// is refused: see [`disturbance`]).
pub fn disturbance_for_joints(
    spec: &DisturbanceSpec,
    joints: usize,
) -> Result<Box<dyn Disturbance>, AnyError> {
    build(spec, joints, None)
}

fn build(
    spec: &DisturbanceSpec,
    joints: usize,
    arm: Option<&dyn Arm>,
) -> Result<Box<dyn Disturbance>, AnyError> {
    const K: usize = FOURIER_HARMONICS;
    let paper = |m: DisturbanceModel<4>| -> Result<Box<dyn Disturbance>, AnyError> {
        let b = boxed(m);
        match b.joints() == joints {
            true => Ok(b),
            false => Err(AnyError::Mismatch { part: "disturbance", expected: joints, got: b.joints() }),
        }
    };
    match spec {
        DisturbanceSpec::PaperInteraction => return paper(DisturbanceModel::paper_interaction()),
        DisturbanceSpec::PaperExternal => return paper(DisturbanceModel::paper_external()),
        _ => {}
    }
    with_joints!(joints, N => {
        let model = match spec {
            DisturbanceSpec::None => DisturbanceModel::<N>::None,
            DisturbanceSpec::Paper => DisturbanceModel::<N>::paper_for()?,
            DisturbanceSpec::PaperInteraction | DisturbanceSpec::PaperExternal => DisturbanceModel::<N>::None,
            DisturbanceSpec::Patient(kind) => match arm {
                Some(arm) => DisturbanceModel::for_arm(typed_arm::<N>(arm)?, *kind)?,
                None => return Err(BuildError::Invalid("disturbance: a default patient is scaled to an arm: expected one".into()).into()),
            },
            DisturbanceSpec::Passive { stiffness, damping, rest } => TypedSpec::Passive {
                stiffness: stiffness.clone(),
                damping: damping.clone(),
                rest: vector::<N>("rest", rest)?,
            }
            .build()?,
            DisturbanceSpec::Resistive { damping, friction, speed } => {
                TypedSpec::<N>::Resistive { damping: damping.clone(), friction: friction.clone(), speed: *speed }.build()?
            }
            DisturbanceSpec::Fourier { mean, cos, sin, frequency } => {
                super::check_len("cos", cos, N * K)?;
                super::check_len("sin", sin, N * K)?;
                TypedSpec::Fourier {
                    mean: vector::<N>("mean", mean)?,
                    cos: SMatrix::<f64, N, K>::from_row_slice(cos),
                    sin: SMatrix::<f64, N, K>::from_row_slice(sin),
                    frequency: *frequency,
                }
                .build()?
            }
        };
        Ok(boxed(model))
    })
}

/// τ(t) = fraction ∘ ID_nominal(reference at max(t − delay, 0)): a patient supplying `fraction`
/// (≥ 0, one value or one per joint) of `nominal`'s inverse dynamics along a built-in
/// `reference`, `delay` s (≥ 0) late.
pub fn active_assisted(
    nominal: &dyn Arm,
    reference: &dyn Reference,
    fraction: Gain,
    delay: f64,
) -> Result<Box<dyn Disturbance>, AnyError> {
    with_joints!(nominal.joints(), N => {
        let reference = match reference.as_any().downcast_ref::<ReferenceSource<N>>() {
            Some(ReferenceSource::Builtin(b)) => b.clone(),
            Some(_) => return Err(AnyError::Foreign { part: "reference (a built-in one)" }),
            None => return Err(AnyError::Mismatch { part: "reference", expected: N, got: reference.joints() }),
        };
        let nominal = *typed_arm::<N>(nominal)?;
        Ok(boxed(TypedSpec::ActiveAssisted { nominal, reference, fraction, delay }.build()?))
    })
}

/// The sum of built-in `parts`, all of the first one's joint count (at least one part).
pub fn sum(parts: &[&dyn Disturbance]) -> Result<Box<dyn Disturbance>, AnyError> {
    let first = parts.first().ok_or(AnyError::Length { name: "parts", expected: 1, got: 0 })?;
    with_joints!(first.joints(), N => {
        let models = parts.iter().map(|p| typed_model::<N>(*p, "parts")).collect::<Result<Vec<_>, _>>()?;
        Ok(boxed(DisturbanceModel::Sum(models)))
    })
}

/// The built-in `part` times `factor`.
pub fn scaled(part: &dyn Disturbance, factor: f64) -> Result<Box<dyn Disturbance>, AnyError> {
    with_joints!(part.joints(), N => Ok(boxed(DisturbanceModel::Scaled(Box::new(typed_model::<N>(part, "inner")?), factor))))
}
