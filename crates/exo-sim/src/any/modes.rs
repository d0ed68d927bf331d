//! The rehabilitation modes (issue 33, `docs/modes.md`) at run time: exo-core's
//! [`ModalController`] built from an [`RbfnnDobConfig`] and a device model, a mode given as
//! plain data ([`ModeSpec`]), read and switched on a [`Controller`] (also inside a safety
//! layer), the patient-effort estimate, and the voluntary patient as a [`Disturbance`].
//!
//! Every value is validated here, once, with the argument's name, what was expected and what
//! was given (exo-core's `Mode::validate` then only confirms).

use exo_core::{CapacitySchedule, ModalController, Mode, RbfInput, SVector, VoluntaryPatient};

use super::arm::typed as typed_arm;
use super::{vector, with_joints, AnyError, Arm, Controller, Disturbance, Reference, RBF_UNITS};
use crate::controller::{AdaptiveController, AnyController, BuiltinController};
use crate::disturbance::{DisturbanceModel, DisturbanceSource};
use crate::gains::{BuildError, Gain, RbfnnDobConfig};
use crate::reference::ReferenceSource;

/// The modes' names, indexed by `exo_core::ModeKind as usize` (the value of the record's
/// `mode` column).
pub const MODE_NAMES: [&str; 4] = ["tracking", "transparent", "impedance", "assist_as_needed"];

/// A rehabilitation mode as given (exo-core's [`Mode`]; gains one value or one per joint).
#[derive(Debug, Clone, PartialEq)]
pub enum ModeSpec {
    /// The paper's tracker, eq. (58).
    Tracking,
    /// The device compensates its own dynamics.
    Transparent {
        /// c_I, fraction of the device's diagonal inertia compensated, in [0, 1].
        inertia_compensation: f64,
    },
    /// A virtual spring-damper about the reference.
    Impedance {
        /// K, N·m/rad (≥ 0).
        stiffness: Gain,
        /// D, N·m·s/rad (≥ 0).
        damping: Gain,
        /// Feed the device's diagonal inertia times q̈_d forward.
        inertia_feedforward: bool,
    },
    /// Adaptive assistance with forgetting inside a tunnel.
    AssistAsNeeded {
        /// σ_a, the forgetting factor of eq. (59) in this mode (≥ 0).
        forgetting: f64,
        /// w, the tunnel's half-width, rad (≥ 0).
        tunnel: Gain,
        /// b, the bound on the learnt assistance, N·m (> 0).
        bound: Gain,
        /// ω_w, the rate of the tunnel's wall, 1/s (≥ 0; 0: no wall).
        wall: f64,
    },
}

fn invalid(message: String) -> AnyError {
    AnyError::Build(BuildError::Invalid(message))
}

impl ModeSpec {
    /// The mode's name (one of [`MODE_NAMES`]).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Tracking => MODE_NAMES[0],
            Self::Transparent { .. } => MODE_NAMES[1],
            Self::Impedance { .. } => MODE_NAMES[2],
            Self::AssistAsNeeded { .. } => MODE_NAMES[3],
        }
    }

    /// The typed mode for `N` joints; an error names the parameter, the range and the value.
    pub fn typed<const N: usize>(&self) -> Result<Mode<f64, N>, AnyError> {
        let mode = match self {
            Self::Tracking => Mode::Tracking,
            Self::Transparent { inertia_compensation: c } => {
                if !(c.is_finite() && (0.0..=1.0).contains(c)) {
                    return Err(invalid(format!(
                        "inertia_compensation: expected a number from 0 to 1 (a fraction of the device's inertia), got {c}"
                    )));
                }
                Mode::Transparent(exo_core::Transparent { inertia_compensation: *c })
            }
            Self::Impedance { stiffness, damping, inertia_feedforward } => {
                Mode::Impedance(exo_core::Impedance {
                    stiffness: stiffness.nonnegative::<N>("stiffness")?,
                    damping: damping.nonnegative::<N>("damping")?,
                    inertia_feedforward: *inertia_feedforward,
                })
            }
            Self::AssistAsNeeded { forgetting, tunnel, bound, wall } => {
                if !(forgetting.is_finite() && *forgetting >= 0.0) {
                    return Err(invalid(format!("forgetting: expected a number >= 0, got {forgetting}")));
                }
                if !(wall.is_finite() && *wall >= 0.0) {
                    return Err(invalid(format!(
                        "wall: expected a rate >= 0 1/s (0: no wall; usual 100-300), got {wall}"
                    )));
                }
                Mode::AssistAsNeeded(exo_core::AssistAsNeeded {
                    forgetting: *forgetting,
                    tunnel: tunnel.nonnegative::<N>("tunnel")?,
                    bound: bound.positive::<N>("bound")?,
                    wall: *wall,
                })
            }
        };
        mode.validate()?;
        Ok(mode)
    }

    /// The spec of a typed mode (gains per joint).
    pub fn of<const N: usize>(mode: &Mode<f64, N>) -> Self {
        let per_joint = |v: &SVector<f64, N>| Gain::PerJoint(v.as_slice().to_vec());
        match mode {
            Mode::Tracking => Self::Tracking,
            Mode::Transparent(p) => Self::Transparent { inertia_compensation: p.inertia_compensation },
            Mode::Impedance(p) => Self::Impedance {
                stiffness: per_joint(&p.stiffness),
                damping: per_joint(&p.damping),
                inertia_feedforward: p.inertia_feedforward,
            },
            Mode::AssistAsNeeded(p) => Self::AssistAsNeeded {
                forgetting: p.forgetting,
                tunnel: per_joint(&p.tunnel),
                bound: per_joint(&p.bound),
                wall: p.wall,
            },
        }
    }
}

fn modal_of<const N: usize, const IN: usize>(
    cfg: &RbfnnDobConfig,
    nominal: &exo_core::Chain<f64, N>,
    device: exo_core::Chain<f64, N>,
    mode: Mode<f64, N>,
    rate_limit: Option<&[f64]>,
) -> Result<Box<dyn Controller>, AnyError> {
    let mut m = ModalController::new(cfg.rbfnn_dob::<N, IN, RBF_UNITS>(nominal)?, device);
    if let Some(rate) = rate_limit {
        let rate = vector::<N>("rate_limit", rate)?;
        if let Some((j, r)) = rate.iter().enumerate().find(|(_, r)| !(r.is_finite() && **r > 0.0)) {
            return Err(invalid(format!("rate_limit: expected numbers > 0 N·m/s, got {r} at joint {j}")));
        }
        m.set_rate_limit(rate)?;
    }
    m.set_mode(mode)?;
    Ok(Box::new(AnyController::Builtin(BuiltinController::RbfnnDob(Box::new(m)))))
}

/// The RBFNN-DOB `cfg` on `nominal` ([`RBF_UNITS`] units) inside exo-core's [`ModalController`]
/// with `device`, the model of the device alone (same joints), starting in `mode`, with the
/// switch rate limit `rate_limit` N·m/s per joint (None: `SWITCH_RATE_LIMIT` × the effort
/// limits).
pub fn modal_controller(
    cfg: &RbfnnDobConfig,
    nominal: &dyn Arm,
    device: &dyn Arm,
    mode: &ModeSpec,
    rate_limit: Option<&[f64]>,
) -> Result<Box<dyn Controller>, AnyError> {
    if device.joints() != nominal.joints() {
        return Err(AnyError::Mismatch { part: "device", expected: nominal.joints(), got: device.joints() });
    }
    with_joints!(nominal.joints(), N => {
        let chain = typed_arm::<N>(nominal)?;
        let device = *typed_arm::<N>(device)?;
        let mode = mode.typed::<N>()?;
        if cfg.input == RbfInput::Q {
            modal_of::<N, N>(cfg, chain, device, mode, rate_limit)
        } else {
            const INPUTS: usize = 2 * N;
            modal_of::<N, INPUTS>(cfg, chain, device, mode, rate_limit)
        }
    })
}

fn adaptive<const N: usize>(c: &dyn Controller) -> Option<&dyn AdaptiveController<N>> {
    match c.as_any().downcast_ref::<AnyController<N>>()? {
        AnyController::Builtin(b) => b.adaptive(),
        AnyController::Custom(_) => None,
    }
}

/// The mode of a controller with modes (also inside a safety layer), else None.
pub fn mode(c: &dyn Controller) -> Option<ModeSpec> {
    let spec: Result<Option<ModeSpec>, AnyError> =
        with_joints!(c.joints(), N => Ok(adaptive::<N>(c).and_then(|a| a.mode()).map(|m| ModeSpec::of(&m))));
    spec.ok().flatten()
}

/// The patient-effort estimate τ̂_h of the last step (N·m per joint, `ModalController::effort`)
/// of a controller with modes, else None.
pub fn effort(c: &dyn Controller) -> Option<Vec<f64>> {
    let e: Result<Option<Vec<f64>>, AnyError> = with_joints!(c.joints(), N => Ok(adaptive::<N>(c).and_then(|a| a.effort()).map(|e| e.as_slice().to_vec())));
    e.ok().flatten()
}

/// Switches a controller with modes (also inside a safety layer) to `spec`, bumplessly
/// (`ModalController::set_mode`); nothing changes on error. A controller without modes is
/// refused ([`AnyError::Foreign`]).
pub fn set_mode(c: &mut dyn Controller, spec: &ModeSpec) -> Result<(), AnyError> {
    let no_modes = AnyError::Foreign { part: "controller (an RbfnnDobController built with a mode)" };
    if mode(c).is_none() {
        return Err(no_modes);
    }
    with_joints!(c.joints(), N => {
        let typed = spec.typed::<N>()?;
        let b = match c.as_any_mut().downcast_mut::<AnyController<N>>() {
            Some(AnyController::Builtin(b)) => b,
            _ => return Err(no_modes),
        };
        let a = match b {
            BuiltinController::Safe(l) => l.inner_mut().adaptive_mut(),
            other => other.adaptive_mut(),
        };
        Ok(a.ok_or(no_modes)?.set_mode(typed)?)
    })
}

/// A voluntary patient (exo-core's [`VoluntaryPatient`]) as a disturbance: their limb is
/// `limb_and_device` minus `device` (same joints), they intend the built-in trajectory
/// `intention` seen `reaction` s late (≥ 0), with feedback `stiffness` K_h N·m/rad and `damping`
/// B_h N·m·s/rad (≥ 0), maximal torque `strength` τ_max N·m (> 0), and the capacity
/// `capacity` over the session (start, end in [0, 1], repetitions ≥ 1, period > 0 s).
#[allow(clippy::too_many_arguments)]
pub fn voluntary_patient(
    limb_and_device: &dyn Arm,
    device: &dyn Arm,
    intention: &dyn Reference,
    reaction: f64,
    stiffness: &Gain,
    damping: &Gain,
    strength: &Gain,
    capacity: CapacitySchedule<f64>,
) -> Result<Box<dyn Disturbance>, AnyError> {
    let n = limb_and_device.joints();
    if device.joints() != n {
        return Err(AnyError::Mismatch { part: "device", expected: n, got: device.joints() });
    }
    if !(reaction.is_finite() && reaction >= 0.0) {
        return Err(invalid(format!("reaction: expected a number >= 0 s, got {reaction}")));
    }
    for (name, c) in [("start", capacity.start), ("end", capacity.end)] {
        if !(c.is_finite() && (0.0..=1.0).contains(&c)) {
            return Err(invalid(format!("{name}: expected a capacity from 0 to 1, got {c}")));
        }
    }
    if capacity.repetitions == 0 {
        return Err(invalid("repetitions: expected an integer >= 1, got 0".into()));
    }
    if !(capacity.period.is_finite() && capacity.period > 0.0) {
        return Err(invalid(format!("period: expected a number > 0 s, got {}", capacity.period)));
    }
    with_joints!(n, N => {
        let intention = match intention.as_any().downcast_ref::<ReferenceSource<N>>() {
            Some(ReferenceSource::Builtin(b)) => b.clone(),
            Some(_) => return Err(AnyError::Foreign { part: "intention (a built-in trajectory)" }),
            None => return Err(AnyError::Mismatch { part: "intention", expected: N, got: intention.joints() }),
        };
        let patient = VoluntaryPatient::new(
            *typed_arm::<N>(limb_and_device)?,
            *typed_arm::<N>(device)?,
            intention,
            reaction,
            stiffness.nonnegative::<N>("stiffness")?,
            damping.nonnegative::<N>("damping")?,
            strength.positive::<N>("strength")?,
            capacity,
        )?;
        Ok(Box::new(DisturbanceSource::Model(DisturbanceModel::Voluntary(Box::new(patient)))) as Box<dyn Disturbance>)
    })
}
