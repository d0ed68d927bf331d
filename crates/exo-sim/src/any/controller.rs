//! The controller at run time: exo-sim's `AnyController<N>` (a built-in controller, possibly in
//! its safety layer, or a custom one) behind [`Controller`].

use core::any::Any;

use exo_core::{
    Adaptation, Error, ObserverSign, RbfInput, RbfnnDobGains, Reference, SafetyConfig, SafetyLayer, State,
    StepInputs,
};

use super::arm::typed as typed_arm;
use super::safety::{apply, Gains, Network, SafetyState, Threshold};
use super::{vector, with_joints, write, AnyError, Arm};
use crate::controller::{AnyController, BuiltinController};
use crate::gains::{ComputedTorqueConfig, Gain, PidConfig, RbfnnDobConfig};
use crate::named_gains::{fitted_gains, NamedGains};

/// Hidden units H of the RBF network of a controller built at run time (and of the Python
/// binding's): exo-core's default grid, [`exo_core::DEFAULT_RBF_UNITS`] (128), the network the
/// fit's loop model ([`exo_core::RbfnnDobLoop::for_default_network`]) assumes.
pub const RBF_UNITS: usize = exo_core::DEFAULT_RBF_UNITS;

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
    /// The typed controller, as `Any` (an `AnyController<N>`).
    fn as_any(&self) -> &dyn Any;
    /// The typed controller, mutably, as `Any` (an `AnyController<N>`).
    fn as_any_mut(&mut self) -> &mut dyn Any;
    /// A copy in a new box, its state included (a custom controller is refused).
    fn boxed_clone(&self) -> Result<Box<dyn Controller>, AnyError>;
    /// One step of a safety layer (exo-core's `SafetyLayer::step_with`): the readings and times
    /// may be any values (the layer judges them), `cycle_time` s the previous cycle's duration
    /// for the watchdog, `sequence` the reading's counter; [`AnyError::Foreign`] if this is not
    /// a safety layer.
    #[allow(clippy::too_many_arguments)]
    fn step_safe(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        reference: [&[f64]; 3],
        dt: f64,
        inputs: StepInputs<f64>,
        tau: &mut [f64],
    ) -> Result<(), AnyError>;
    /// This built-in controller (not already in a layer) inside exo-core's safety layer, its
    /// thresholds the defaults for `nominal` (`SafetyConfig::from_model`) with `thresholds` set.
    fn safety_layer(
        &self,
        nominal: &dyn Arm,
        thresholds: &[(String, Threshold)],
    ) -> Result<Box<dyn Controller>, AnyError>;
    /// Tightens a safety layer's thresholds (validated, a loosened limit refused, nothing
    /// changed on error); [`AnyError::Foreign`] if this is not a safety layer.
    fn set_thresholds(&mut self, thresholds: &[(String, Threshold)]) -> Result<(), AnyError>;
    /// What a safety layer reports, or None.
    fn safety(&self) -> Option<SafetyState>;
    /// Clears a safety layer's latched fault if the guarded conditions hold (nothing without a
    /// layer).
    fn clear_fault(&mut self, adaptation: Adaptation) -> Result<(), AnyError>;
    /// The controller inside a safety layer, or None.
    fn wrapped(&self) -> Option<Box<dyn Controller>>;
    /// Bounds ‖ω̂_j‖ ≤ weight_j and |Q̂_j| ≤ disturbance_j N·m of the RBFNN controller (None: no
    /// bound); Ok(false) for a controller without adaptation, the core's error with the
    /// argument it names.
    fn set_adaptation_bounds(
        &mut self,
        weight: Option<&[f64]>,
        disturbance: Option<&[f64]>,
    ) -> Result<bool, (&'static str, Error)>;
    /// (weight, disturbance) bound hits since reset of the RBFNN controller, or None.
    fn bound_hits(&self) -> Option<(u64, u64)>;
    /// The delay compensation d of the RBFNN controller (control periods), or None.
    fn delay_compensation(&self) -> Option<usize>;
    /// (Q̂ N·m, z = Λe + ė) of the last step, for controllers with an observer.
    fn internals(&self) -> Option<(Vec<f64>, Vec<f64>)>;
    /// The RBF network of an RBFNN-DOB controller, or None.
    fn network(&self) -> Option<Network>;
    /// The gains by keyword (exo-sim's `gains_of`), or None for a custom controller.
    fn gains(&self) -> Option<Gains>;
    /// True when stepping it calls back into an interpreter (a run must then keep its lock, and
    /// cannot be in a batch); false by default.
    fn needs_gil(&self) -> bool {
        false
    }
}

/// The layer of `c`, if it is one.
fn layer<const N: usize>(c: &AnyController<N>) -> Option<&SafetyLayer<f64, N, BuiltinController<N>>> {
    match c {
        AnyController::Builtin(BuiltinController::Safe(l)) => Some(l),
        _ => None,
    }
}

fn not_a_layer() -> AnyError {
    AnyError::Foreign { part: "controller (a SafetyLayer)" }
}

fn builtin<const N: usize>(c: &AnyController<N>) -> Option<&BuiltinController<N>> {
    match c {
        AnyController::Builtin(b) => Some(b),
        AnyController::Custom(_) => None,
    }
}

fn per_joint<const N: usize>(
    v: Option<&[f64]>,
    name: &'static str,
) -> Result<Option<exo_core::SVector<f64, N>>, (&'static str, Error)> {
    v.map(|v| {
        vector::<N>(name, v).map_err(|_| (name, Error::DimensionMismatch { expected: N, found: v.len() }))
    })
    .transpose()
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
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
    fn boxed_clone(&self) -> Result<Box<dyn Controller>, AnyError> {
        let b = builtin(self).ok_or(AnyError::Foreign { part: "controller (a custom one is not copied)" })?;
        Ok(Box::new(Self::Builtin(b.clone())))
    }
    fn step_safe(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        [q_d, qd_d, qdd_d]: [&[f64]; 3],
        dt: f64,
        inputs: StepInputs<f64>,
        tau: &mut [f64],
    ) -> Result<(), AnyError> {
        let Self::Builtin(BuiltinController::Safe(l)) = self else { return Err(not_a_layer()) };
        let state = State { q: vector::<N>("q", q)?, qd: vector::<N>("qd", qd)? };
        let r = Reference { q: vector("q_d", q_d)?, qd: vector("qd_d", qd_d)?, qdd: vector("qdd_d", qdd_d)? };
        write("tau", &l.step_with(t, &state, &r, dt, inputs)?, tau)
    }
    fn safety_layer(
        &self,
        nominal: &dyn Arm,
        thresholds: &[(String, Threshold)],
    ) -> Result<Box<dyn Controller>, AnyError> {
        let inner = match self {
            Self::Builtin(BuiltinController::Safe(_)) => {
                return Err(AnyError::Build(crate::gains::BuildError::Invalid(
                    "controller: expected a controller that is not already inside a SafetyLayer".into(),
                )))
            }
            Self::Builtin(b) => b.clone(),
            Self::Custom(_) => {
                return Err(AnyError::Foreign { part: "controller (a safety layer wraps a built-in one)" })
            }
        };
        let chain = *typed_arm::<N>(nominal)?;
        let mut cfg = SafetyConfig::from_model(&chain);
        apply(&mut cfg, thresholds)?;
        cfg.validate()?;
        let layer = SafetyLayer::new(inner, chain, cfg)?;
        Ok(Box::new(Self::Builtin(BuiltinController::Safe(Box::new(layer)))))
    }
    fn set_thresholds(&mut self, thresholds: &[(String, Threshold)]) -> Result<(), AnyError> {
        let Self::Builtin(BuiltinController::Safe(l)) = self else { return Err(not_a_layer()) };
        let mut cfg = *l.config();
        apply(&mut cfg, thresholds)?;
        cfg.validate()?;
        Ok(l.set_config(cfg)?)
    }
    fn safety(&self) -> Option<SafetyState> {
        let l = layer(self)?;
        let (p, v) = l.trusted();
        Some(SafetyState {
            trusted: (p.to_vec(), v.to_vec()),
            fault: l.fault(),
            hold_fault: l.hold_fault(),
            brake: l.brake(),
            chatter_warnings: l.chatter_warnings(),
            counters: (l.saturated_steps(), l.envelope_steps()),
            config: crate::safety::threshold_values(l.config())
                .into_iter()
                .map(|(k, v)| (k, Threshold::of(v)))
                .collect(),
        })
    }
    fn clear_fault(&mut self, adaptation: Adaptation) -> Result<(), AnyError> {
        match self {
            Self::Builtin(BuiltinController::Safe(l)) => Ok(l.clear_fault(adaptation)?),
            _ => Ok(()),
        }
    }
    fn wrapped(&self) -> Option<Box<dyn Controller>> {
        layer(self).map(|l| Box::new(Self::Builtin(l.inner().clone())) as Box<dyn Controller>)
    }
    fn set_adaptation_bounds(
        &mut self,
        weight: Option<&[f64]>,
        disturbance: Option<&[f64]>,
    ) -> Result<bool, (&'static str, Error)> {
        let (w, q) =
            (per_joint::<N>(weight, "weight_bound")?, per_joint::<N>(disturbance, "disturbance_bound")?);
        let Self::Builtin(b) = self else { return Ok(false) };
        let Some(c) = b.adaptive_mut() else { return Ok(false) };
        c.set_adaptation_bounds(w, q).map(|()| true)
    }
    fn bound_hits(&self) -> Option<(u64, u64)> {
        builtin(self)?.adaptive().map(|a| a.bound_hits())
    }
    fn delay_compensation(&self) -> Option<usize> {
        builtin(self)?.adaptive().map(|a| a.delay_compensation())
    }
    fn internals(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        AnyController::internals(self)
            .map(|i| (i.disturbance_estimate.as_slice().to_vec(), i.z.as_slice().to_vec()))
    }
    fn network(&self) -> Option<Network> {
        let Some(BuiltinController::RbfnnDob(c)) = builtin(self) else { return None };
        Some(Network {
            units: c.units(),
            inputs: c.inputs(),
            weights: c.weights(),
            centers: c.centers(),
            widths: c.widths(),
        })
    }
    fn gains(&self) -> Option<Gains> {
        Some(crate::named_gains::gains_of::<N>(builtin(self)?).into())
    }
    fn needs_gil(&self) -> bool {
        AnyController::needs_gil(self)
    }
}

/// PID (`cfg`) for `joints` joints (no model needed).
pub fn pid(cfg: &PidConfig, joints: usize) -> Result<Box<dyn Controller>, AnyError> {
    with_joints!(joints, N => Ok(Box::new(AnyController::Builtin(cfg.build::<N>()?)) as Box<dyn Controller>))
}

/// PID gains (kp, ki, kd), one per joint, by pole placement at `omega` rad/s on `nominal`'s
/// diagonal inertia at `q0` rad, plus `extra_damping` (exo-sim's `tuned_pid_gains`).
pub fn tuned_pid_gains(
    nominal: &dyn Arm,
    q0: &[f64],
    omega: f64,
    extra_damping: f64,
) -> Result<[Vec<f64>; 3], AnyError> {
    with_joints!(nominal.joints(), N => {
        let g = crate::gains::tuned_pid_gains(typed_arm::<N>(nominal)?, &vector::<N>("q0", q0)?, omega, extra_damping)?;
        Ok([g.kp.as_slice().to_vec(), g.ki.as_slice().to_vec(), g.kd.as_slice().to_vec()])
    })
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
