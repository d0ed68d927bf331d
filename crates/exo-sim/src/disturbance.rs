//! The disturbance of a run: d = τ_h − F_ext added to τ_c in the plant (eq. (1)).

use std::any::Any;

use exo_core::{ActiveAssisted, Disturbance, PassiveJoint, Resistive, SVector, State};

use crate::reference::BuiltinReference;

/// A built-in disturbance model, composable (sums and scaled parts).
#[derive(Clone)]
pub enum DisturbanceModel<const N: usize> {
    /// d = 0.
    None,
    /// A closed-form d(t, q, q̇), e.g. the paper's τ_h − F_ext of eqs. (73)–(74), defined for its
    /// arm only (the binding passes a function calling `PaperDisturbance` at that joint count).
    Function(fn(f64, &State<f64, N>) -> SVector<f64, N>),
    /// A relaxed patient's passive stiffness and damping.
    Passive(PassiveJoint<f64, N>),
    /// A delayed fraction of the nominal inverse dynamics along a reference.
    ActiveAssisted(Box<ActiveAssisted<f64, N, BuiltinReference<N>>>),
    /// A torque opposing the motion.
    Resistive(Resistive<f64, N>),
    /// The sum of the parts.
    Sum(Vec<DisturbanceModel<N>>),
    /// A part times a factor.
    Scaled(Box<DisturbanceModel<N>>, f64),
}

impl<const N: usize> Disturbance<f64, N> for DisturbanceModel<N> {
    fn torque(&mut self, t: f64, s: &State<f64, N>) -> SVector<f64, N> {
        match self {
            Self::None => SVector::zeros(),
            Self::Function(f) => f(t, s),
            Self::Passive(p) => p.torque(t, s),
            Self::ActiveAssisted(a) => a.torque(t, s),
            Self::Resistive(r) => r.torque(t, s),
            Self::Sum(parts) => parts.iter_mut().fold(SVector::zeros(), |acc, p| acc + p.torque(t, s)),
            Self::Scaled(inner, k) => inner.torque(t, s) * *k,
        }
    }

    fn reset(&mut self) {
        match self {
            Self::Passive(p) => p.reset(),
            Self::ActiveAssisted(a) => a.reset(),
            Self::Resistive(r) => r.reset(),
            Self::Sum(parts) => parts.iter_mut().for_each(Disturbance::reset),
            Self::Scaled(inner, _) => inner.reset(),
            Self::None | Self::Function(_) => {}
        }
    }
}

/// A disturbance defined outside exo-core (e.g. a Python callable).
pub trait CustomDisturbance<const N: usize>: Disturbance<f64, N> + Send {
    /// True when evaluating it needs the caller's interpreter lock.
    fn needs_gil(&self) -> bool;
    /// The disturbance as `Any`, to reach its own type after the run (e.g. a kept error).
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

/// The disturbance of a run.
pub enum DisturbanceSource<const N: usize> {
    /// A built-in model.
    Model(DisturbanceModel<N>),
    /// One defined elsewhere.
    Custom(Box<dyn CustomDisturbance<N>>),
}

impl<const N: usize> DisturbanceSource<N> {
    /// True when evaluating it needs the caller's interpreter lock.
    pub fn needs_gil(&self) -> bool {
        match self {
            Self::Model(_) => false,
            Self::Custom(d) => d.needs_gil(),
        }
    }
}

impl<const N: usize> Disturbance<f64, N> for DisturbanceSource<N> {
    fn torque(&mut self, t: f64, s: &State<f64, N>) -> SVector<f64, N> {
        match self {
            Self::Model(d) => d.torque(t, s),
            Self::Custom(d) => d.torque(t, s),
        }
    }

    fn reset(&mut self) {
        match self {
            Self::Model(d) => d.reset(),
            Self::Custom(d) => d.reset(),
        }
    }
}
