//! The reference at run time: exo-sim's `ReferenceSource<N>` behind [`Reference`].

use core::any::Any;

use exo_core::{periodic_reference, SVector, Trajectory, ARM_JOINTS};

use super::{check_len, vector, with_joints, write, AnyError};
use crate::gains::BuildError;
use crate::reference::{BuiltinReference, ReferenceSource, ReferenceSpec as TypedSpec, SampledData, Samples};

/// A reference q_d(t), q̇_d(t), q̈_d(t) whose joint count is known at run time.
pub trait Reference: Send + Sync {
    /// The joint count.
    fn joints(&self) -> usize;
    /// The reference at `t` s: q_d rad, q̇_d rad/s, q̈_d rad/s² out, one value per joint.
    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) -> Result<(), AnyError>;
    /// The typed reference, as `Any` (a `ReferenceSource<N>`).
    fn into_any(self: Box<Self>) -> Box<dyn Any>;
    /// The typed reference, as `Any` (a `ReferenceSource<N>`).
    fn as_any(&self) -> &dyn Any;
    /// A copy in a new box.
    fn boxed_clone(&self) -> Box<dyn Reference>;
}

impl Clone for Box<dyn Reference> {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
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
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn boxed_clone(&self) -> Box<dyn Reference> {
        Box::new(self.clone())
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
    /// Minimum-jerk motion from `q0` rad at `t0` s to `q1` rad at `t0 + duration` s (> 0).
    MinJerk {
        /// Start, rad (one per joint).
        q0: Vec<f64>,
        /// End, rad (one per joint).
        q1: Vec<f64>,
        /// Start time, s.
        t0: f64,
        /// Duration, s.
        duration: f64,
    },
    /// A quintic spline through via points (2 to `MAX_VIA_POINTS`): `times` s strictly
    /// increasing, `positions` rad row-major (one row of joints per time).
    ViaPoints {
        /// Times, s.
        times: Vec<f64>,
        /// Positions, rad, (times × joints) row-major.
        positions: Vec<f64>,
    },
    /// Samples with quintic Hermite interpolation, held outside: `times` s strictly increasing,
    /// q rad, q̇ rad/s, q̈ rad/s² each (times × joints) row-major.
    Sampled {
        /// Times, s.
        times: Vec<f64>,
        /// Positions, rad.
        q: Vec<f64>,
        /// Velocities, rad/s.
        qd: Vec<f64>,
        /// Accelerations, rad/s².
        qdd: Vec<f64>,
    },
}

/// `values` (rows × `N`, row-major) as `rows` vectors of `N` joints (`name` in the message).
fn rows<const N: usize>(
    name: &'static str,
    values: &[f64],
    rows: usize,
) -> Result<Vec<SVector<f64, N>>, AnyError> {
    check_len(name, values, N * rows)?;
    Ok(values.chunks_exact(N).map(SVector::from_row_slice).collect())
}

impl ReferenceSpec {
    /// The joint count the spec describes.
    pub fn joints(&self) -> usize {
        match self {
            Self::Periodic => ARM_JOINTS,
            Self::MultiSine { offset, .. } => offset.len(),
            Self::Hold(q) => q.len(),
            Self::MinJerk { q0, .. } => q0.len(),
            Self::ViaPoints { times, positions: values } | Self::Sampled { times, q: values, .. } => {
                values.len().checked_div(times.len()).unwrap_or(0)
            }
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
            ReferenceSpec::MinJerk { q0, q1, t0, duration } => {
                let (q0, q1) = (vector::<N>("q0", q0)?, vector::<N>("q1", q1)?);
                TypedSpec::MinJerk { q0, q1, t0: *t0, duration: *duration }.build()?
            }
            ReferenceSpec::ViaPoints { times, positions } => {
                let positions = rows::<N>("positions", positions, times.len())?;
                TypedSpec::ViaPoints { times: times.clone(), positions }.build()?
            }
            ReferenceSpec::Sampled { times, q, qd, qdd } => {
                let m = times.len();
                let (q, qd, qdd) = (rows::<N>("q", q, m)?, rows::<N>("qd", qd, m)?, rows::<N>("qdd", qdd, m)?);
                TypedSpec::Sampled(SampledData { times: times.clone(), q, qd, qdd }).build()?
            }
        };
        Ok(Box::new(ReferenceSource::Builtin(built)) as Box<dyn Reference>)
    })
}

/// One reference per control step of `dt` s (step k at t = k·dt, the last one held past the
/// end; exo-sim's `Samples`): `steps` rows of `joints` values each of q rad, q̇ rad/s and
/// q̈ rad/s², row-major.
pub fn samples(
    joints: usize,
    steps: usize,
    dt: f64,
    [q, qd, qdd]: [&[f64]; 3],
) -> Result<Box<dyn Reference>, AnyError> {
    with_joints!(joints, N => {
        let (q, qd, qdd) = (rows::<N>("q", q, steps)?, rows::<N>("qd", qd, steps)?, rows::<N>("qdd", qdd, steps)?);
        let refs = q.into_iter().zip(qd).zip(qdd).map(|((q, qd), qdd)| exo_core::Reference { q, qd, qdd }).collect();
        Ok(Box::new(ReferenceSource::Samples(Samples { refs, dt })) as Box<dyn Reference>)
    })
}
