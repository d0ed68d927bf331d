//! The hardware between plant and controller at run time: exo-core's `Hardware<f64, N>` behind
//! [`Hardware`].

use core::any::Any;

use super::{with_joints, AnyError};
use crate::hardware::{HardwareConfig, HardwareError};

/// Sensors, velocity estimator and actuators whose joint count is known at run time.
pub trait Hardware: Send {
    /// The joint count.
    fn joints(&self) -> usize;
    /// Its parameters.
    fn config(&self) -> HardwareConfig;
    /// The typed hardware, as `Any` (an `exo_core::Hardware<f64, N>`).
    fn into_any(self: Box<Self>) -> Box<dyn Any>;
    /// The loop model the stability margins see (exo-core's `LoopHardware::of`).
    fn loop_model(&self) -> exo_core::LoopHardware<f64>;
}

impl<const N: usize> Hardware for exo_core::Hardware<f64, N> {
    fn joints(&self) -> usize {
        N
    }
    fn config(&self) -> HardwareConfig {
        HardwareConfig::of(self)
    }
    fn into_any(self: Box<Self>) -> Box<dyn Any> {
        self
    }
    fn loop_model(&self) -> exo_core::LoopHardware<f64> {
        exo_core::LoopHardware::of(self)
    }
}

/// The hardware `config` for `joints` joints, every parameter checked by exo-sim's
/// `HardwareConfig::build`.
pub fn hardware(config: &HardwareConfig, joints: usize) -> Result<Box<dyn Hardware>, AnyError> {
    with_joints!(joints, N => {
        let built = config.build::<N>().map_err(|e| match e {
            HardwareError::Invalid(m) => AnyError::Hardware(m),
            HardwareError::JointCount { part, given } => AnyError::Mismatch { part, expected: N, got: given },
        })?;
        Ok(Box::new(built) as Box<dyn Hardware>)
    })
}
