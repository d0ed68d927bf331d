//! The disturbance at run time: exo-sim's `DisturbanceSource<N>` behind [`Disturbance`].

use core::any::Any;

use exo_core::State;

use super::arm::typed as typed_arm;
use super::{vector, with_joints, write, AnyError, Arm};
use crate::disturbance::{DisturbanceModel, DisturbanceSource, HumanModel};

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
}

/// A built-in disturbance as given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DisturbanceSpec {
    /// d = 0.
    None,
    /// The paper's τ_h − F_ext, eqs. (73)–(74), for its 4 joints (`DisturbanceModel::paper_for`).
    Paper,
    /// A default patient scaled to the arm's joints (`DisturbanceModel::for_arm`).
    Patient(HumanModel),
}

/// The disturbance `spec` on `arm`'s joints.
pub fn disturbance(spec: DisturbanceSpec, arm: &dyn Arm) -> Result<Box<dyn Disturbance>, AnyError> {
    with_joints!(arm.joints(), N => {
        let model = match spec {
            DisturbanceSpec::None => DisturbanceModel::<N>::None,
            DisturbanceSpec::Paper => DisturbanceModel::<N>::paper_for()?,
            DisturbanceSpec::Patient(kind) => DisturbanceModel::for_arm(typed_arm::<N>(arm)?, kind)?,
        };
        Ok(Box::new(DisturbanceSource::Model(model)) as Box<dyn Disturbance>)
    })
}
