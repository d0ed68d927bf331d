//! `exo._core.Trajectory`: the built-in reference trajectories.

use exo_core::{periodic_reference, SVector, Trajectory};
use exo_sim::ReferenceSpec as Spec;
pub use exo_sim::{SampledData, Samples, MAX_TERMS, MAX_VIA_POINTS};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::convert::{array, axis_len, describe, to_py1, vector, Obj};
use crate::dispatch::unsupported;
use crate::errors::{build_err, invalid};

/// The trajectories the binding knows for `N` joints (exo-sim's built-in references).
pub type Builtin<const N: usize> = exo_sim::BuiltinReference<N>;

any_enum!(
    /// A built-in reference of any supported joint count.
    AnyReference = Builtin
);

/// A reference trajectory q_d(t), q̇_d(t), q̈_d(t) for n joints.
#[pyclass(name = "Trajectory", module = "exo._core", frozen, skip_from_py_object)]
#[derive(Clone)]
pub struct PyTrajectory {
    /// The trajectory.
    pub inner: AnyReference,
    /// A short description.
    pub name: String,
}

#[pymethods]
impl PyTrajectory {
    /// The periodic reference of the paper's periodic experiment (see exo-core `periodic_reference`).
    #[staticmethod]
    fn periodic() -> Self {
        Self { inner: AnyReference::J4(Builtin::Periodic(periodic_reference())), name: "periodic".into() }
    }

    /// A sum of sines per joint (K ≤ 8 terms).
    #[staticmethod]
    fn multisine(
        offset: &Obj<'_>,
        amplitude: &Obj<'_>,
        frequency: &Obj<'_>,
        phase: &Obj<'_>,
    ) -> PyResult<Self> {
        let n = axis_len("offset", offset, 0)?;
        let k = amplitude
            .getattr("shape")
            .ok()
            .and_then(|s| s.extract::<Vec<usize>>().ok())
            .and_then(|s| s.get(1).copied())
            .or_else(|| amplitude.len().ok().and_then(|_| amplitude.get_item(0).ok()?.len().ok()))
            .unwrap_or(0);
        exo_sim::check_terms(n, k).map_err(invalid)?;
        with_count!(n, |N| Self::built::<N>(Spec::MultiSine {
            offset: vector::<N>("offset", offset)?,
            terms: k,
            amplitude: array("amplitude", amplitude, &[N, k])?,
            frequency: array("frequency", frequency, &[N, k])?,
            phase: array("phase", phase, &[N, k])?,
        }, "multisine"), n => Err(unsupported("offset", n)))
    }

    /// A constant set-point q (n,), rad.
    #[staticmethod]
    fn hold(q: &Obj<'_>) -> PyResult<Self> {
        with_count!(axis_len("q", q, 0)?, |N| Self::built::<N>(Spec::Hold(vector::<N>("q", q)?), "hold"),
            n => Err(unsupported("q", n)))
    }

    /// Minimum-jerk motion from q0 at t0 to q1 at t0 + duration.
    #[staticmethod]
    fn min_jerk(q0: &Obj<'_>, q1: &Obj<'_>, t0: f64, duration: f64) -> PyResult<Self> {
        with_count!(axis_len("q0", q0, 0)?, |N| {
            let (q0, q1) = (vector::<N>("q0", q0)?, vector::<N>("q1", q1)?);
            Self::built::<N>(Spec::MinJerk { q0, q1, t0, duration }, "min_jerk")
        }, n => Err(unsupported("q0", n)))
    }

    /// A quintic spline through via points (2 to 32).
    #[staticmethod]
    fn via_points(times: &Obj<'_>, positions: &Obj<'_>) -> PyResult<Self> {
        let m = sample_count(times)?;
        exo_sim::check_via_points(m).map_err(invalid)?;
        let t = array("times", times, &[m])?;
        exo_sim::check_increasing("times", &t).map_err(invalid)?;
        with_count!(axis_len("positions", positions, 1)?, |N| {
            let positions = rows::<N>("positions", positions, m)?;
            Self::built::<N>(Spec::ViaPoints { times: t, positions }, "via_points")
        }, n => Err(unsupported("positions", n)))
    }

    /// Samples (q, qd, qdd at strictly increasing times), interpolated; held outside.
    #[staticmethod]
    fn sampled(times: &Obj<'_>, q: &Obj<'_>, qd: &Obj<'_>, qdd: &Obj<'_>) -> PyResult<Self> {
        let n = sample_count(times)?;
        if n == 0 {
            return Err(invalid("times: expected at least one sample, got 0"));
        }
        let t = array("times", times, &[n])?;
        exo_sim::check_increasing("times", &t).map_err(invalid)?;
        with_count!(axis_len("q", q, 1)?, |N| {
            let (q, qd, qdd) = (rows::<N>("q", q, n)?, rows::<N>("qd", qd, n)?, rows::<N>("qdd", qdd, n)?);
            Self::built::<N>(Spec::Sampled(SampledData { times: t, q, qd, qdd }), "sampled")
        }, j => Err(unsupported("q", j)))
    }

    /// (q_d, q̇_d, q̈_d) at time t, each (n,).
    #[allow(clippy::type_complexity)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: &Obj<'py>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let t = crate::convert::scalar("t", t, "s")?;
        each!(&self.inner, AnyReference, |c, N| {
            let r = c.sample(t);
            Ok((to_py1(py, &r.q), to_py1(py, &r.qd), to_py1(py, &r.qdd)))
        })
    }

    /// A short name.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }

    /// The number of joints.
    #[getter]
    fn n_joints(&self) -> usize {
        self.inner.joints()
    }
}

impl PyTrajectory {
    fn built<const N: usize>(spec: Spec<N>, name: &str) -> PyResult<Self> {
        Ok(Self { inner: AnyReference::wrap::<N>(spec.build().map_err(build_err)?)?, name: name.into() })
    }

    /// The trajectory if it has `N` joints, else an error naming `arg` and both counts.
    pub fn get<const N: usize>(&self, arg: &str) -> PyResult<&Builtin<N>> {
        let given = self.inner.joints();
        self.inner.get::<N>().ok_or_else(|| crate::dispatch::mismatch(arg, "a trajectory", given, N))
    }
}

/// Reads an (n, N) array as n vectors.
fn rows<const N: usize>(name: &str, obj: &Obj<'_>, n: usize) -> PyResult<Vec<SVector<f64, N>>> {
    let v = array(name, obj, &[n, N])?;
    Ok(v.chunks_exact(N).map(SVector::from_row_slice).collect())
}

/// The length of `times`, a 1-D array.
fn sample_count(times: &Obj<'_>) -> PyResult<usize> {
    times
        .len()
        .map_err(|_| invalid(format!("times: expected a 1-D array of numbers, got {}", describe(times))))
}
