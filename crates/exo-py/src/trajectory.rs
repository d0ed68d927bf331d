//! `exo._core.Trajectory`: the built-in reference trajectories (exo-sim's run-time
//! `any::Reference`).

use exo_sim::any::{self, ReferenceSpec as Spec};
pub use exo_sim::{MAX_TERMS, MAX_VIA_POINTS};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::convert::{array, axis_len, describe, values, Obj};
use crate::errors::supported;
use crate::errors::{any_err, invalid};

/// A reference trajectory q_d(t), q̇_d(t), q̈_d(t) for n joints.
#[pyclass(name = "Trajectory", module = "exo._core", frozen, skip_from_py_object)]
#[derive(Clone)]
pub struct PyTrajectory {
    /// The trajectory.
    pub inner: Box<dyn any::Reference>,
    /// A short description.
    pub name: String,
}

#[pymethods]
impl PyTrajectory {
    /// The periodic reference of the paper's periodic experiment (see exo-core `periodic_reference`).
    #[staticmethod]
    fn periodic() -> PyResult<Self> {
        Self::built(&Spec::Periodic, "periodic")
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
        let n = supported("offset", n)?;
        let spec = Spec::MultiSine {
            offset: values("offset", offset, n)?,
            terms: k,
            amplitude: array("amplitude", amplitude, &[n, k])?,
            frequency: array("frequency", frequency, &[n, k])?,
            phase: array("phase", phase, &[n, k])?,
        };
        Self::built(&spec, "multisine")
    }

    /// A constant set-point q (n,), rad.
    #[staticmethod]
    fn hold(q: &Obj<'_>) -> PyResult<Self> {
        let n = supported("q", axis_len("q", q, 0)?)?;
        Self::built(&Spec::Hold(values("q", q, n)?), "hold")
    }

    /// Minimum-jerk motion from q0 at t0 to q1 at t0 + duration.
    #[staticmethod]
    fn min_jerk(q0: &Obj<'_>, q1: &Obj<'_>, t0: f64, duration: f64) -> PyResult<Self> {
        let n = supported("q0", axis_len("q0", q0, 0)?)?;
        let (q0, q1) = (values("q0", q0, n)?, values("q1", q1, n)?);
        Self::built(&Spec::MinJerk { q0, q1, t0, duration }, "min_jerk")
    }

    /// A quintic spline through via points (2 to 32).
    #[staticmethod]
    fn via_points(times: &Obj<'_>, positions: &Obj<'_>) -> PyResult<Self> {
        let m = sample_count(times)?;
        exo_sim::check_via_points(m).map_err(invalid)?;
        let t = array("times", times, &[m])?;
        exo_sim::check_increasing("times", &t).map_err(invalid)?;
        let n = supported("positions", axis_len("positions", positions, 1)?)?;
        let positions = array("positions", positions, &[m, n])?;
        Self::built(&Spec::ViaPoints { times: t, positions }, "via_points")
    }

    /// Samples (q, qd, qdd at strictly increasing times), interpolated; held outside.
    #[staticmethod]
    fn sampled(times: &Obj<'_>, q: &Obj<'_>, qd: &Obj<'_>, qdd: &Obj<'_>) -> PyResult<Self> {
        let m = sample_count(times)?;
        if m == 0 {
            return Err(invalid("times: expected at least one sample, got 0"));
        }
        let t = array("times", times, &[m])?;
        exo_sim::check_increasing("times", &t).map_err(invalid)?;
        let n = supported("q", axis_len("q", q, 1)?)?;
        let (q, qd, qdd) = (array("q", q, &[m, n])?, array("qd", qd, &[m, n])?, array("qdd", qdd, &[m, n])?);
        Self::built(&Spec::Sampled { times: t, q, qd, qdd }, "sampled")
    }

    /// (q_d, q̇_d, q̈_d) at time t, each (n,).
    #[allow(clippy::type_complexity)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: &Obj<'py>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let t = crate::convert::scalar("t", t, "s")?;
        let n = self.inner.joints();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.inner.sample(t, &mut q, &mut qd, &mut qdd).map_err(|e| any_err("sample", e))?;
        Ok((PyArray1::from_vec(py, q), PyArray1::from_vec(py, qd), PyArray1::from_vec(py, qdd)))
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
    fn built(spec: &Spec, name: &str) -> PyResult<Self> {
        Ok(Self { inner: any::reference(spec).map_err(|e| any_err(name, e))?, name: name.into() })
    }

    /// A copy of the trajectory for a run of `n` joints, else an error naming `arg` and both
    /// counts.
    pub fn copy_for(&self, arg: &str, n: usize) -> PyResult<Box<dyn any::Reference>> {
        if self.inner.joints() != n {
            return Err(crate::errors::mismatch(arg, "a trajectory", self.inner.joints(), n));
        }
        Ok(self.inner.clone())
    }
}

/// The length of `times`, a 1-D array.
fn sample_count(times: &Obj<'_>) -> PyResult<usize> {
    times
        .len()
        .map_err(|_| invalid(format!("times: expected a 1-D array of numbers, got {}", describe(times))))
}
