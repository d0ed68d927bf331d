//! The controller at run time: exo-sim's `AnyController<N>` (a built-in controller, possibly in
//! its safety layer, or a custom one) behind [`Controller`].

use core::any::Any;

use exo_core::{ObserverSign, RbfInput, RbfnnDobGains, Reference, SafetyLayer, State};

use super::arm::typed as typed_arm;
use super::{vector, with_joints, write, AnyError, Arm};
use crate::controller::{AnyController, BuiltinController};
use crate::gains::{ComputedTorqueConfig, Gain, PidConfig, RbfnnDobConfig};
use crate::named_gains::{fitted_gains, NamedGains};

/// Hidden units H of the RBF network of a controller built at run time (and of the Python
/// binding's): 128, exo's default grid.
pub const RBF_UNITS: usize = 128;

/// A controller whose joint count is known at run time.
pub trait Controller: Send {
    /// The joint count.
    fn joints(&self) -> usize;
    /// "rbfnn_dob", "pid", "computed_torque", "safety_layer" or "custom".
    fn kind(&self) -> &'static str;
    /// Back to the initial state (integrators, observer, weights).
    fn reset(&mut self);
    /// One control step at `t` s of period `dt` s: the state (q rad, q̇ rad/s), the reference
    /// (q_d rad, q̇_d rad/s, q̈_d rad/s²) in, the torque τ N·m out; every slice one value per joint.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        reference: [&[f64]; 3],
        dt: f64,
        tau: &mut [f64],
    ) -> Result<(), AnyError>;
    /// This controller inside exo-core's safety layer with its default thresholds on `arm`
    /// (`SafetyLayer::with_defaults`); a custom controller is refused.
    fn with_safety_layer(self: Box<Self>, arm: &dyn Arm) -> Result<Box<dyn Controller>, AnyError>;
    /// The typed controller, as `Any` (an `AnyController<N>`).
    fn into_any(self: Box<Self>) -> Box<dyn Any>;
}

impl<const N: usize> Controller for AnyController<N> {
    fn joints(&self) -> usize {
        N
    }
    fn kind(&self) -> &'static str {
        match self {
            Self::Builtin(c) => c.kind(),
            Self::Custom(_) => "custom",
        }
    }
    fn reset(&mut self) {
        exo_core::Controller::reset(self);
    }
    fn step(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        [q_d, qd_d, qdd_d]: [&[f64]; 3],
        dt: f64,
        tau: &mut [f64],
    ) -> Result<(), AnyError> {
        let state = State { q: vector::<N>("q", q)?, qd: vector::<N>("qd", qd)? };
        let r = Reference { q: vector("q_d", q_d)?, qd: vector("qd_d", qd_d)?, qdd: vector("qdd_d", qdd_d)? };
        write("tau", &exo_core::Controller::step(self, t, &state, &r, dt)?, tau)
    }
    fn with_safety_layer(self: Box<Self>, arm: &dyn Arm) -> Result<Box<dyn Controller>, AnyError> {
        let chain = *typed_arm::<N>(arm)?;
        match *self {
            Self::Builtin(inner) => {
                let layer = SafetyLayer::with_defaults(inner, chain)?;
                Ok(Box::new(Self::Builtin(BuiltinController::Safe(Box::new(layer)))))
            }
            Self::Custom(_) => {
                Err(AnyError::Foreign { part: "controller (a safety layer wraps a built-in one)" })
            }
        }
    }
    fn into_any(self: Box<Self>) -> Box<dyn Any> {
        self
    }
}

/// A built-in controller as given (the configs of exo-sim, one value or one per joint).
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerSpec {
    /// PID, [`PidConfig`].
    Pid(PidConfig),
    /// Computed torque on the nominal model, [`ComputedTorqueConfig`].
    ComputedTorque(ComputedTorqueConfig),
    /// The paper's RBFNN-DOB, eq. (58), [`RbfnnDobConfig`], with [`RBF_UNITS`] hidden units.
    RbfnnDob(RbfnnDobConfig),
}

/// The controller `spec` for `nominal`'s joints (the model the controller believes in).
pub fn controller(spec: &ControllerSpec, nominal: &dyn Arm) -> Result<Box<dyn Controller>, AnyError> {
    with_joints!(nominal.joints(), N => {
        let chain = typed_arm::<N>(nominal)?;
        let built: BuiltinController<N> = match spec {
            ControllerSpec::Pid(c) => c.build::<N>()?,
            ControllerSpec::ComputedTorque(c) => c.build::<N>(chain)?,
            ControllerSpec::RbfnnDob(c) if c.input == RbfInput::Q => c.build::<N, N, RBF_UNITS>(chain)?,
            ControllerSpec::RbfnnDob(c) => {
                const INPUTS: usize = 2 * N;
                c.build::<N, INPUTS, RBF_UNITS>(chain)?
            }
        };
        Ok(Box::new(AnyController::Builtin(built)) as Box<dyn Controller>)
    })
}

/// The RBFNN-DOB's settings with exo-core's defaults (the network input x = q, the default
/// grid, both terms used, the corrected observer sign, saturation at the effort limits, no
/// delay compensation) and the gains `gain(keyword)` (keywords as [`crate::NamedGains`]).
fn rbfnn_dob_config(gain: impl Fn(&str) -> Gain, sigma: f64) -> RbfnnDobConfig {
    RbfnnDobConfig {
        lam: gain("lam"),
        k_obs: gain("k_obs"),
        k_l: gain("k_l"),
        alpha: gain("alpha"),
        xi: gain("xi"),
        sigma,
        centers: None,
        widths: None,
        input: RbfInput::Q,
        use_rbf: true,
        use_observer: true,
        sign: ObserverSign::default(),
        saturate: true,
        delay_compensation: 0,
    }
}

impl ControllerSpec {
    /// The paper's RBFNN-DOB (§4: its gains on every joint, exo-core's defaults otherwise), the
    /// controller exo-core's `RbfnnDob::with_default_network(arm, RbfnnDobGains::paper(), RbfInput::Q)`.
    pub fn paper_rbfnn_dob() -> Self {
        let paper = RbfnnDobGains::<f64, 1>::paper();
        let named = NamedGains::from(&paper);
        let gain = |k: &str| {
            Gain::Scalar(named.per_joint.iter().find(|(n, _)| *n == k).map_or(f64::NAN, |(_, v)| v.x))
        };
        Self::RbfnnDob(rbfnn_dob_config(gain, paper.sigma))
    }
}

/// The controller `kind` ("rbfnn_dob", "pid" or "computed_torque") with the gains exo-core's
/// `for_arm` fits to `arm` at control period `dt` s (exo-sim's [`crate::fitted_gains`]).
pub fn fitted(kind: &str, arm: &dyn Arm, dt: f64) -> Result<ControllerSpec, AnyError> {
    with_joints!(arm.joints(), N => {
        let named = fitted_gains::<N>(kind, typed_arm::<N>(arm)?, dt)?;
        let gain = |k: &str| {
            Gain::PerJoint(named.per_joint.iter().find(|(n, _)| *n == k).map_or_else(Vec::new, |(_, v)| v.as_slice().to_vec()))
        };
        Ok(match kind {
            "pid" => ControllerSpec::Pid(PidConfig { kp: gain("kp"), ki: gain("ki"), kd: gain("kd") }),
            "computed_torque" => ControllerSpec::ComputedTorque(ComputedTorqueConfig {
                kp: gain("kp"),
                ki: gain("ki"),
                kd: gain("kd"),
                damping: gain("damping"),
            }),
            _ => ControllerSpec::RbfnnDob(rbfnn_dob_config(gain, named.sigma.unwrap_or(0.0))),
        })
    })
}
