//! The reference of a run: q_d(t), q̇_d(t), q̈_d(t).

use exo_core::{Hold, MinimumJerk, MultiSine, Reference, SVector, Sampled, Trajectory, ViaPointSpline};

/// Most sine terms per joint of a user multi-sine.
pub const MAX_TERMS: usize = 8;

/// Most via points of a via-point trajectory.
pub const MAX_VIA_POINTS: usize = 32;

/// Owned samples of a trajectory; exo-core's borrowed [`Sampled`] view is built per call.
#[derive(Clone, Debug)]
pub struct SampledData<const N: usize> {
    /// Times, s (finite, strictly increasing: validated by whoever builds it).
    pub times: Vec<f64>,
    /// Positions, rad.
    pub q: Vec<SVector<f64, N>>,
    /// Velocities, rad/s.
    pub qd: Vec<SVector<f64, N>>,
    /// Accelerations, rad/s².
    pub qdd: Vec<SVector<f64, N>>,
}

impl<const N: usize> Trajectory<f64, N> for SampledData<N> {
    fn sample(&self, t: f64) -> Reference<f64, N> {
        Sampled::new_unchecked(&self.times, &self.q, &self.qd, &self.qdd).sample(t)
    }
}

/// The built-in trajectories.
// One per run or per Python object: the size of its variants does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone)]
pub enum BuiltinReference<const N: usize> {
    /// The paper's periodic reference (exo-core `periodic_reference`, 2 terms).
    Periodic(MultiSine<f64, N, 2>),
    /// A user multi-sine, zero-padded to [`MAX_TERMS`] terms.
    MultiSine(MultiSine<f64, N, MAX_TERMS>),
    /// A constant set-point.
    Hold(Hold<f64, N>),
    /// A minimum-jerk point-to-point motion.
    MinJerk(MinimumJerk<f64, N>),
    /// A via-point quintic spline.
    ViaPoints(ViaPointSpline<f64, N, MAX_VIA_POINTS>),
    /// Samples with quintic Hermite interpolation.
    Sampled(SampledData<N>),
}

impl<const N: usize> Trajectory<f64, N> for BuiltinReference<N> {
    fn sample(&self, t: f64) -> Reference<f64, N> {
        match self {
            Self::Periodic(m) => m.sample(t),
            Self::MultiSine(m) => m.sample(t),
            Self::Hold(h) => h.sample(t),
            Self::MinJerk(m) => m.sample(t),
            Self::ViaPoints(v) => v.sample(t),
            Self::Sampled(d) => d.sample(t),
        }
    }
}

/// One reference per control step (e.g. evaluated from a user function beforehand).
#[derive(Clone, Debug)]
pub struct Samples<const N: usize> {
    /// (q_d, q̇_d, q̈_d) of step k = round(t / dt); the last one holds past the end.
    pub refs: Vec<Reference<f64, N>>,
    /// The control period, s.
    pub dt: f64,
}

impl<const N: usize> Trajectory<f64, N> for Samples<N> {
    fn sample(&self, t: f64) -> Reference<f64, N> {
        let k = (t / self.dt).round().max(0.0) as usize;
        self.refs.get(k).or(self.refs.last()).copied().unwrap_or(Reference::hold(SVector::zeros()))
    }
}

/// The reference of a run.
// One per run: the size of its variants does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone)]
pub enum ReferenceSource<const N: usize> {
    /// A built-in trajectory.
    Builtin(BuiltinReference<N>),
    /// Per-step samples.
    Samples(Samples<N>),
}

impl<const N: usize> Trajectory<f64, N> for ReferenceSource<N> {
    fn sample(&self, t: f64) -> Reference<f64, N> {
        match self {
            Self::Builtin(b) => b.sample(t),
            Self::Samples(s) => s.sample(t),
        }
    }
}
