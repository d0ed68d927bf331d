//! `exo._core.Trajectory`: the built-in reference trajectories.

use exo_core::{periodic_reference, Hold, MultiSine, SMatrix, SVector, Trajectory};
use exo_core::{MinimumJerk, Sampled, ViaPointSpline};
pub use exo_sim::{SampledData, Samples, MAX_TERMS, MAX_VIA_POINTS};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::arm::JOINTS;
use crate::convert::{array, finite, to_py1, vector};
use crate::errors::invalid;

/// The trajectories the binding knows (exo-sim's built-in references).
pub type Builtin = exo_sim::BuiltinReference<JOINTS>;

/// A reference trajectory q_d(t), q̇_d(t), q̈_d(t) for the 4 joints.
#[pyclass(name = "Trajectory", module = "exo._core", frozen, skip_from_py_object)]
#[derive(Clone)]
pub struct PyTrajectory {
    /// The trajectory.
    pub inner: Builtin,
    /// A short description.
    pub name: String,
}

#[pymethods]
impl PyTrajectory {
    /// The periodic reference of the paper's periodic experiment (see exo-core `periodic_reference`).
    #[staticmethod]
    fn periodic() -> Self {
        Self { inner: Builtin::Periodic(periodic_reference()), name: "periodic".into() }
    }

    /// q_d,i(t) = offset_i + Σ_k amplitude_ik sin(2π frequency_ik t + phase_ik); arrays (4, K), K ≤ 8.
    #[staticmethod]
    fn multisine(
        offset: &Bound<'_, PyAny>,
        amplitude: &Bound<'_, PyAny>,
        frequency: &Bound<'_, PyAny>,
        phase: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let offset = vector::<JOINTS>("offset", offset)?;
        let k = amplitude
            .getattr("shape")
            .ok()
            .and_then(|s| s.extract::<Vec<usize>>().ok())
            .and_then(|s| s.get(1).copied())
            .or_else(|| amplitude.len().ok().and_then(|_| amplitude.get_item(0).ok()?.len().ok()))
            .unwrap_or(0);
        if k == 0 || k > MAX_TERMS {
            return Err(invalid(format!(
                "amplitude: expected shape (4, K) with 1 <= K <= {MAX_TERMS}, got K = {k}"
            )));
        }
        let read = |name: &str, obj: &Bound<'_, PyAny>| -> PyResult<SMatrix<f64, JOINTS, MAX_TERMS>> {
            let v = array(name, obj, &[JOINTS, k])?;
            Ok(SMatrix::from_fn(|i, j| if j < k { v.get(i * k + j).copied().unwrap_or(0.0) } else { 0.0 }))
        };
        let m = MultiSine::new(
            offset,
            read("amplitude", amplitude)?,
            read("frequency", frequency)?,
            read("phase", phase)?,
        )
        .map_err(|e| crate::errors::core_err("multisine", e))?;
        Ok(Self { inner: Builtin::MultiSine(m), name: "multisine".into() })
    }

    /// A constant set-point q (4,), rad.
    #[staticmethod]
    fn hold(q: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self { inner: Builtin::Hold(Hold(vector::<JOINTS>("q", q)?)), name: "hold".into() })
    }

    /// Minimum-jerk motion from q0 (4,) rad at t0 s to q1 (4,) rad at t0 + duration s.
    #[staticmethod]
    fn min_jerk(q0: &Bound<'_, PyAny>, q1: &Bound<'_, PyAny>, t0: f64, duration: f64) -> PyResult<Self> {
        let (a, b) = (vector::<JOINTS>("q0", q0)?, vector::<JOINTS>("q1", q1)?);
        let t0 = finite("t0", t0)?;
        if !(duration.is_finite() && duration > 0.0) {
            return Err(invalid(format!("duration: expected a finite number > 0 s, got {duration}")));
        }
        let m = MinimumJerk::new(a, b, t0, duration).map_err(|e| crate::errors::core_err("min_jerk", e))?;
        Ok(Self { inner: Builtin::MinJerk(m), name: "min_jerk".into() })
    }

    /// A quintic spline through via points: times (M,) s strictly increasing, positions (M, 4)
    /// rad, 2 <= M <= 32.
    #[staticmethod]
    fn via_points(times: &Bound<'_, PyAny>, positions: &Bound<'_, PyAny>) -> PyResult<Self> {
        let m = times.len().map_err(|_| {
            invalid(format!(
                "times: expected a 1-D array of numbers, got {}",
                crate::convert::describe(times)
            ))
        })?;
        if !(2..=MAX_VIA_POINTS).contains(&m) {
            return Err(invalid(format!(
                "times: expected between 2 and {MAX_VIA_POINTS} via points (the capacity), got {m}"
            )));
        }
        let t = array("times", times, &[m])?;
        let p = rows("positions", positions, m)?;
        check_increasing("times", &t)?;
        let s = ViaPointSpline::new(&t, &p).map_err(|e| crate::errors::core_err("via_points", e))?;
        Ok(Self { inner: Builtin::ViaPoints(s), name: "via_points".into() })
    }

    /// Samples: times (n,) s strictly increasing, q (n, 4) rad, qd (n, 4) rad/s, qdd (n, 4)
    /// rad/s², interpolated by quintic Hermite segments; held outside.
    #[staticmethod]
    fn sampled(
        times: &Bound<'_, PyAny>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        qdd: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let n = times.len().map_err(|_| {
            invalid(format!(
                "times: expected a 1-D array of numbers, got {}",
                crate::convert::describe(times)
            ))
        })?;
        if n == 0 {
            return Err(invalid("times: expected at least one sample, got 0"));
        }
        let t = array("times", times, &[n])?;
        check_increasing("times", &t)?;
        let d =
            SampledData { times: t, q: rows("q", q, n)?, qd: rows("qd", qd, n)?, qdd: rows("qdd", qdd, n)? };
        Sampled::new(&d.times, &d.q, &d.qd, &d.qdd).map_err(|e| crate::errors::core_err("sampled", e))?;
        Ok(Self { inner: Builtin::Sampled(d), name: "sampled".into() })
    }

    /// (q_d, q̇_d, q̈_d) at time t, each (4,).
    #[allow(clippy::type_complexity)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let r = self.inner.sample(crate::convert::scalar("t", t, "s")?);
        Ok((to_py1(py, &r.q), to_py1(py, &r.qd), to_py1(py, &r.qdd)))
    }

    /// A short name.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }
}

/// Reads an (n, 4) array as n vectors.
fn rows(name: &str, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<SVector<f64, JOINTS>>> {
    let v = array(name, obj, &[n, JOINTS])?;
    Ok(v.chunks_exact(JOINTS).map(SVector::from_row_slice).collect())
}

/// Names the first time that is not greater than its predecessor.
fn check_increasing(name: &str, t: &[f64]) -> PyResult<()> {
    match t.windows(2).position(|w| w.first() >= w.get(1)) {
        Some(k) => Err(invalid(format!(
            "{name}: expected strictly increasing times, got {} at index {} after {} at index {k}",
            t.get(k + 1).copied().unwrap_or(f64::NAN),
            k + 1,
            t.get(k).copied().unwrap_or(f64::NAN)
        ))),
        None => Ok(()),
    }
}
