//! The gains of the built-in controllers by name — the keywords of their configs ([`crate::PidConfig`],
//! [`crate::RbfnnDobConfig`], [`crate::ComputedTorqueConfig`]) and of the Python constructors:
//! read from a controller ([`gains_of`]), fitted to an arm ([`fitted_gains`]) or the paper's.
//! The names are spelt here only.

use exo_core::{Chain, ComputedTorqueGains, LoopHardware, PidGains, RbfnnDobGains, SVector};

use crate::controller::BuiltinController;
use crate::gains::BuildError;

/// A controller's gains by name: the per-joint ones in the configs' order and, for the RBFNN
/// controller, the scalar σ (eq. 59).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedGains<const N: usize> {
    /// (keyword, one value per joint).
    pub per_joint: Vec<(&'static str, SVector<f64, N>)>,
    /// σ, the weights' leakage, for the RBFNN controller.
    pub sigma: Option<f64>,
}

impl<const N: usize> From<&RbfnnDobGains<f64, N>> for NamedGains<N> {
    fn from(g: &RbfnnDobGains<f64, N>) -> Self {
        let per_joint =
            vec![("lam", g.lambda), ("k_obs", g.k_obs), ("k_l", g.k_l), ("alpha", g.alpha), ("xi", g.xi)];
        Self { per_joint, sigma: Some(g.sigma) }
    }
}

impl<const N: usize> From<&PidGains<f64, N>> for NamedGains<N> {
    fn from(g: &PidGains<f64, N>) -> Self {
        Self { per_joint: vec![("kp", g.kp), ("ki", g.ki), ("kd", g.kd)], sigma: None }
    }
}

impl<const N: usize> From<&ComputedTorqueGains<f64, N>> for NamedGains<N> {
    fn from(g: &ComputedTorqueGains<f64, N>) -> Self {
        Self {
            per_joint: vec![("kp", g.kp), ("ki", g.ki), ("kd", g.kd), ("damping", g.damping)],
            sigma: None,
        }
    }
}

/// The gains of a built-in controller (inside a safety layer: the wrapped one's).
pub fn gains_of<const N: usize>(c: &BuiltinController<N>) -> NamedGains<N> {
    match c {
        BuiltinController::RbfnnDob(c) => c.gains().into(),
        BuiltinController::Pid(c) => c.gains().into(),
        BuiltinController::ComputedTorque(c) => c.gains().into(),
        BuiltinController::Safe(l) => gains_of(l.inner()),
    }
}

/// The gains exo-core's `for_arm` fits to `chain` at control period `dt` (s) for the controller
/// `kind`: `"rbfnn_dob"`, `"pid"` or `"computed_torque"`.
pub fn fitted_gains<const N: usize>(
    kind: &str,
    chain: &Chain<f64, N>,
    dt: f64,
) -> Result<NamedGains<N>, BuildError> {
    fitted_gains_through(kind, chain, dt, &LoopHardware::ideal())
}

/// [`fitted_gains`] capped through the hardware `hw` (exo-core's `for_arm_through`): every
/// joint keeps a margin ≥ 2 of `hardware_margins`; bitwise [`fitted_gains`] for ideal hardware.
pub fn fitted_gains_through<const N: usize>(
    kind: &str,
    chain: &Chain<f64, N>,
    dt: f64,
    hw: &LoopHardware<f64>,
) -> Result<NamedGains<N>, BuildError> {
    let core = |context: &'static str| move |error| BuildError::Core { context, error };
    match kind {
        "rbfnn_dob" => RbfnnDobGains::for_arm_through(chain, dt, hw)
            .map(|g| (&g).into())
            .map_err(core("RbfnnDobController.for_arm")),
        "pid" => PidGains::for_arm_through(chain, dt, hw)
            .map(|g| (&g).into())
            .map_err(core("PidController.for_arm")),
        "computed_torque" => ComputedTorqueGains::for_arm_through(chain, dt, hw)
            .map(|g| (&g).into())
            .map_err(core("ComputedTorqueController.for_arm")),
        other => Err(BuildError::Invalid(format!(
            "kind: expected 'rbfnn_dob', 'pid' or 'computed_torque', got {other:?}"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fitted_gains_are_the_cores_by_their_keywords() -> Result<(), Box<dyn std::error::Error>> {
        let arm = exo_core::exoskeleton_arm(1.75, 75.0).map_err(|e| format!("{e:?}"))?;
        let named = fitted_gains::<4>("pid", &arm, 1e-3)?;
        let core = PidGains::for_arm(&arm, 1e-3).map_err(|e| format!("{e:?}"))?;
        assert_eq!(named.per_joint, vec![("kp", core.kp), ("ki", core.ki), ("kd", core.kd)]);
        assert!(fitted_gains::<4>("rbfnn_dob", &arm, 1e-3)?.sigma.is_some());
        let unknown = fitted_gains::<4>("lqr", &arm, 1e-3);
        let message = "kind: expected 'rbfnn_dob', 'pid' or 'computed_torque', got \"lqr\"";
        assert_eq!(unknown, Err(BuildError::Invalid(message.into())));
        let bad_dt = fitted_gains::<4>("pid", &arm, 0.0);
        assert!(
            matches!(bad_dt, Err(BuildError::Core { context: "PidController.for_arm", .. })),
            "{bad_dt:?}"
        );
        Ok(())
    }
}
