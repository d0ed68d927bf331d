//! The arm (plant or nominal model) at run time: exo-core's `Chain<f64, N>` behind [`Arm`].

use core::any::Any;

use exo_core::{Chain, Joint, Vector3};

use super::{vector, with_joints, write, AnyError};

/// A serial chain of revolute joints whose count is known at run time.
pub trait Arm: Send + Sync {
    /// The joint count.
    fn joints(&self) -> usize;
    /// Inverse dynamics τ = M(q)q̈ + C(q, q̇)q̇ + G(q) + τ_f(q̇), eq. (1) without F_ext and τ_h:
    /// q rad, q̇ rad/s, q̈ rad/s² in, τ N·m out (every slice one value per joint).
    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) -> Result<(), AnyError>;
    /// The effort limits, N·m, one per joint.
    fn effort_limits(&self) -> Vec<f64>;
    /// A copy in a new box.
    fn boxed_clone(&self) -> Box<dyn Arm>;
    /// The typed chain, as `Any` (a `Chain<f64, N>`).
    fn as_any(&self) -> &dyn Any;
}

impl<const N: usize> Arm for Chain<f64, N> {
    fn joints(&self) -> usize {
        N
    }
    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) -> Result<(), AnyError> {
        let (q, qd, qdd) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?, vector::<N>("qdd", qdd)?);
        write("tau", &Chain::inverse_dynamics(self, &q, &qd, &qdd), tau)
    }
    fn effort_limits(&self) -> Vec<f64> {
        Chain::effort_limits(self).as_slice().to_vec()
    }
    fn boxed_clone(&self) -> Box<dyn Arm> {
        Box::new(*self)
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// The typed chain of `arm`, if it has `N` joints.
pub(crate) fn typed<const N: usize>(arm: &dyn Arm) -> Result<&Chain<f64, N>, AnyError> {
    arm.as_any().downcast_ref().ok_or(AnyError::Mismatch { part: "arm", expected: N, got: arm.joints() })
}

/// The chain of `joints` (base to tip) under `gravity` (m/s², base frame), validated by exo-core's
/// `Chain::new`; the joint count is `joints.len()`.
pub fn arm(joints: &[Joint<f64>], gravity: Vector3<f64>) -> Result<Box<dyn Arm>, AnyError> {
    with_joints!(joints.len(), N => {
        let fixed: [Joint<f64>; N] = joints.to_vec().try_into().map_err(|_| AnyError::NotCompiled { joints: joints.len() })?;
        Ok(Box::new(Chain::new(fixed, gravity)?) as Box<dyn Arm>)
    })
}
