//! The reference at run time: exo-sim's `ReferenceSource<N>` behind [`Reference`].

use core::any::Any;

use exo_core::{periodic_reference, Trajectory, ARM_JOINTS};

use super::{check_len, vector, with_joints, write, AnyError};
use crate::gains::BuildError;
use crate::reference::{BuiltinReference, ReferenceSource, ReferenceSpec as TypedSpec};

/// A reference q_d(t), q̇_d(t), q̈_d(t) whose joint count is known at run time.
pub trait Reference: Send + Sync {
    /// The joint count.
    fn joints(&self) -> usize;
    /// The reference at `t` s: q_d rad, q̇_d rad/s, q̈_d rad/s² out, one value per joint.
    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) -> Result<(), AnyError>;
    /// The typed reference, as `Any` (a `ReferenceSource<N>`).
    fn into_any(self: Box<Self>) -> Box<dyn Any>;
}

impl<const N: usize> Reference for ReferenceSource<N> {
    fn joints(&self) -> usize {
        N
    }
    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) -> Result<(), AnyError> {
        let r = Trajectory::sample(self, t);
        write("q", &r.q, q)?;
        write("qd", &r.qd, qd)?;
        write("qdd", &r.qdd, qdd)
    }
    fn into_any(self: Box<Self>) -> Box<dyn Any> {
        self
    }
}

/// A built-in reference as given, the joint count being the length of its per-joint values.
#[derive(Debug, Clone, PartialEq)]
pub enum ReferenceSpec {
    /// The paper's periodic reference (exo-core `periodic_reference`), for its 4 joints.
    Periodic,
    /// q_d,i(t) = offset_i + Σ_k amplitude_ik sin(2π frequency_ik t + phase_ik): `offset` rad
    /// (one per joint), `terms` terms per joint, the (joints, terms) arrays row-major in rad,
    /// Hz, rad (exo-sim's `ReferenceSpec::MultiSine`).
    MultiSine {
        /// The offsets, rad.
        offset: Vec<f64>,
        /// The terms per joint (1 to `MAX_TERMS`).
        terms: usize,
        /// Amplitudes, rad.
        amplitude: Vec<f64>,
        /// Frequencies, Hz.
        frequency: Vec<f64>,
        /// Phases, rad.
        phase: Vec<f64>,
    },
    /// A constant set-point, rad.
    Hold(Vec<f64>),
}

impl ReferenceSpec {
    /// The joint count the spec describes.
    pub fn joints(&self) -> usize {
        match self {
            Self::Periodic => ARM_JOINTS,
            Self::MultiSine { offset, .. } => offset.len(),
            Self::Hold(q) => q.len(),
        }
    }
}

/// The reference `spec`, validated by exo-sim's typed `ReferenceSpec::build`.
pub fn reference(spec: &ReferenceSpec) -> Result<Box<dyn Reference>, AnyError> {
    with_joints!(spec.joints(), N => {
        let built: BuiltinReference<N> = match spec {
            ReferenceSpec::Periodic => {
                let paper: Box<dyn Any> = Box::new(BuiltinReference::Periodic(periodic_reference::<f64>()));
                *paper.downcast::<BuiltinReference<N>>().map_err(|_| {
                    AnyError::Build(BuildError::Invalid(format!(
                        "reference: 'periodic' is the paper's, for its {ARM_JOINTS} joints, not {N}"
                    )))
                })?
            }
            ReferenceSpec::MultiSine { offset, terms, amplitude, frequency, phase } => {
                for (name, v) in [("amplitude", amplitude), ("frequency", frequency), ("phase", phase)] {
                    check_len(name, v, N * terms)?;
                }
                TypedSpec::MultiSine {
                    offset: vector::<N>("offset", offset)?,
                    terms: *terms,
                    amplitude: amplitude.clone(),
                    frequency: frequency.clone(),
                    phase: phase.clone(),
                }
                .build()?
            }
            ReferenceSpec::Hold(q) => TypedSpec::Hold(vector::<N>("q", q)?).build()?,
        };
        Ok(Box::new(ReferenceSource::Builtin(built)) as Box<dyn Reference>)
    })
}
