//! Gains fitted to an arm and the discrete-time stability margins of a controller's gains, at
//! run time (exo-sim's `fitted_gains_through`, `BuiltinController::stability_margins` and
//! `hardware_margins` behind slices).

use exo_core::LoopHardware;

use super::arm::typed as typed_arm;
use super::{with_joints, AnyError, Arm, Controller, Gains};
use crate::controller::AnyController;

/// The margins of a controller's gains through hardware (exo-core's `HardwareMargins`), one
/// value per joint unless said: each limit / actual, below 1 past the limit.
#[derive(Debug, Clone, PartialEq)]
pub struct Margins {
    /// The smallest of the margins below, per joint.
    pub margins: Vec<f64>,
    /// The velocity loop's.
    pub velocity: Vec<f64>,
    /// The stiffness loop's.
    pub stiffness: Vec<f64>,
    /// The integral's (∫e, the observer's D̂).
    pub integral: Vec<f64>,
    /// The adaptive network's loop (the RBFNN-DOB's weights; the cap for the others).
    pub network: Vec<f64>,
    /// The coupled velocity mode's, for the whole arm.
    pub coupled: f64,
    /// The torque ripple the quantisation and noise give, N·m RMS.
    pub torque_ripple: Vec<f64>,
}

/// The gains exo-core's `for_arm_through` fits to `arm` at control period `dt` s for the
/// controller `kind` ("rbfnn_dob", "pid" or "computed_torque") through the loop model `hw`.
pub fn fitted_gains_through(
    kind: &str,
    arm: &dyn Arm,
    dt: f64,
    hw: &LoopHardware<f64>,
) -> Result<Gains, AnyError> {
    with_joints!(arm.joints(), N => Ok(crate::named_gains::fitted_gains_through(kind, typed_arm::<N>(arm)?, dt, hw)?.into()))
}

/// The typed built-in controller of `c` for `N` joints.
fn builtin<const N: usize>(c: &dyn Controller) -> Result<&crate::BuiltinController<N>, AnyError> {
    match c.as_any().downcast_ref::<AnyController<N>>() {
        Some(AnyController::Builtin(b)) => Ok(b),
        Some(AnyController::Custom(_)) => Err(AnyError::Foreign { part: "controller (a built-in one)" }),
        None => Err(AnyError::Mismatch { part: "controller", expected: N, got: c.joints() }),
    }
}

/// Each joint's stability margin of `c`'s gains on `arm` at `dt` s and the coupled velocity
/// mode's (exo-sim's `BuiltinController::stability_margins`).
pub fn stability_margins(c: &dyn Controller, arm: &dyn Arm, dt: f64) -> Result<(Vec<f64>, f64), AnyError> {
    with_joints!(arm.joints(), N => {
        let (m, coupled) = builtin::<N>(c)?.stability_margins(typed_arm::<N>(arm)?, dt)?;
        Ok((m.as_slice().to_vec(), coupled))
    })
}

/// The margins of `c`'s gains on `arm` at `dt` s through the loop model `hw` (exo-sim's
/// `BuiltinController::hardware_margins`).
pub fn hardware_margins(
    c: &dyn Controller,
    arm: &dyn Arm,
    dt: f64,
    hw: &LoopHardware<f64>,
) -> Result<Margins, AnyError> {
    with_joints!(arm.joints(), N => {
        let m = builtin::<N>(c)?.hardware_margins(typed_arm::<N>(arm)?, dt, hw)?;
        let v = |x: exo_core::SVector<f64, N>| x.as_slice().to_vec();
        Ok(Margins {
            margins: v(m.margins),
            velocity: v(m.velocity),
            stiffness: v(m.stiffness),
            integral: v(m.integral),
            network: v(m.network),
            coupled: m.coupled,
            torque_ripple: v(m.torque_ripple),
        })
    })
}
