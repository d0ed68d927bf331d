//! The reference of a run: q_d(t), q̇_d(t), q̈_d(t).

use exo_core::{
    Hold, MinimumJerk, MultiSine, Reference, SMatrix, SVector, Sampled, Trajectory, ViaPointSpline,
};

use crate::gains::BuildError;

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

/// A built-in reference as given, validated once by [`Self::build`]: every error names the
/// argument, what was expected and what was given.
#[derive(Clone, Debug)]
pub enum ReferenceSpec<const N: usize> {
    /// q_d,i(t) = offset_i + Σ_k amplitude_ik sin(2π frequency_ik t + phase_ik): offset rad,
    /// `terms` (1..=[`MAX_TERMS`]) terms per joint, the (N, terms) arrays row-major in rad, Hz, rad.
    MultiSine {
        /// The offsets, rad.
        offset: SVector<f64, N>,
        /// The terms per joint.
        terms: usize,
        /// Amplitudes, rad.
        amplitude: Vec<f64>,
        /// Frequencies, Hz.
        frequency: Vec<f64>,
        /// Phases, rad.
        phase: Vec<f64>,
    },
    /// A constant set-point, rad.
    Hold(SVector<f64, N>),
    /// Minimum-jerk motion from q0 at t0 s to q1 at t0 + duration s.
    MinJerk {
        /// Start, rad.
        q0: SVector<f64, N>,
        /// End, rad.
        q1: SVector<f64, N>,
        /// Start time, s.
        t0: f64,
        /// Duration, s (> 0).
        duration: f64,
    },
    /// A quintic spline through via points (2..=[`MAX_VIA_POINTS`], times strictly increasing).
    ViaPoints {
        /// Times, s.
        times: Vec<f64>,
        /// Positions, rad.
        positions: Vec<SVector<f64, N>>,
    },
    /// Samples with quintic Hermite interpolation (times strictly increasing).
    Sampled(SampledData<N>),
}

/// The message when `k` sine terms (of `n` joints) are not 1..=[`MAX_TERMS`].
pub fn check_terms(n: usize, k: usize) -> Result<(), String> {
    if k == 0 || k > MAX_TERMS {
        return Err(format!("amplitude: expected shape ({n}, K) with 1 <= K <= {MAX_TERMS}, got K = {k}"));
    }
    Ok(())
}

/// The message when `m` via points are not 2..=[`MAX_VIA_POINTS`].
pub fn check_via_points(m: usize) -> Result<(), String> {
    if !(2..=MAX_VIA_POINTS).contains(&m) {
        return Err(format!(
            "times: expected between 2 and {MAX_VIA_POINTS} via points (the capacity), got {m}"
        ));
    }
    Ok(())
}

/// Names the first time of `t` (argument `name`) that is not greater than its predecessor.
pub fn check_increasing(name: &str, t: &[f64]) -> Result<(), String> {
    match t.windows(2).position(|w| w.first() >= w.get(1)) {
        Some(k) => Err(format!(
            "{name}: expected strictly increasing times, got {} at index {} after {} at index {k}",
            t.get(k + 1).copied().unwrap_or(f64::NAN),
            k + 1,
            t.get(k).copied().unwrap_or(f64::NAN)
        )),
        None => Ok(()),
    }
}

impl<const N: usize> ReferenceSpec<N> {
    /// The reference, every value checked.
    pub fn build(self) -> Result<BuiltinReference<N>, BuildError> {
        let core = |context: &'static str| move |error| BuildError::Core { context, error };
        Ok(match self {
            Self::MultiSine { offset, terms: k, amplitude, frequency, phase } => {
                check_terms(N, k).map_err(BuildError::Invalid)?;
                let pad = |v: &[f64]| {
                    SMatrix::<f64, N, MAX_TERMS>::from_fn(|i, j| {
                        if j < k {
                            v.get(i * k + j).copied().unwrap_or(0.0)
                        } else {
                            0.0
                        }
                    })
                };
                let m = MultiSine::new(offset, pad(&amplitude), pad(&frequency), pad(&phase));
                BuiltinReference::MultiSine(m.map_err(core("multisine"))?)
            }
            Self::Hold(q) => BuiltinReference::Hold(Hold(q)),
            Self::MinJerk { q0, q1, t0, duration } => {
                if !t0.is_finite() {
                    return Err(BuildError::Invalid(format!("t0: expected a finite number, got {t0}")));
                }
                crate::positive("duration", duration, "s").map_err(BuildError::Invalid)?;
                BuiltinReference::MinJerk(MinimumJerk::new(q0, q1, t0, duration).map_err(core("min_jerk"))?)
            }
            Self::ViaPoints { times, positions } => {
                check_via_points(times.len()).map_err(BuildError::Invalid)?;
                check_increasing("times", &times).map_err(BuildError::Invalid)?;
                BuiltinReference::ViaPoints(
                    ViaPointSpline::new(&times, &positions).map_err(core("via_points"))?,
                )
            }
            Self::Sampled(d) => {
                if d.times.is_empty() {
                    return Err(BuildError::Invalid("times: expected at least one sample, got 0".into()));
                }
                check_increasing("times", &d.times).map_err(BuildError::Invalid)?;
                Sampled::new(&d.times, &d.q, &d.qd, &d.qdd).map_err(core("sampled"))?;
                BuiltinReference::Sampled(d)
            }
        })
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn message(r: Result<BuiltinReference<1>, BuildError>) -> String {
        r.err().map(|e| e.to_string()).unwrap_or_default()
    }

    #[test]
    fn specs_are_checked_naming_the_argument() {
        let v = |x: f64| SVector::<f64, 1>::new(x);
        let via = |times: Vec<f64>| ReferenceSpec::ViaPoints {
            positions: times.iter().map(|t| v(*t)).collect(),
            times,
        };
        let r = via(vec![0.0, 1.0, 2.0]).build().unwrap();
        assert!((r.sample(1.0).q.x - 1.0).abs() < 1e-12);
        assert_eq!(
            message(via(vec![0.0, 1.0, 1.0]).build()),
            "times: expected strictly increasing times, got 1 at index 2 after 1 at index 1"
        );
        assert!(message(via(vec![0.0]).build()).starts_with("times: expected between 2 and 32 via points"));
        let jerk = |duration| ReferenceSpec::MinJerk { q0: v(0.0), q1: v(1.0), t0: 0.0, duration };
        assert_eq!(message(jerk(0.0).build()), "duration: expected a finite number > 0 s, got 0");
        assert!((jerk(2.0).build().unwrap().sample(2.0).q.x - 1.0).abs() < 1e-12);
        let sine = |terms| ReferenceSpec::MultiSine {
            offset: v(0.5),
            terms,
            amplitude: vec![1.0; terms],
            frequency: vec![0.25; terms],
            phase: vec![0.0; terms],
        };
        assert!((sine(1).build().unwrap().sample(1.0).q.x - 1.5).abs() < 1e-12);
        assert_eq!(message(sine(9).build()), "amplitude: expected shape (1, K) with 1 <= K <= 8, got K = 9");
    }
}
