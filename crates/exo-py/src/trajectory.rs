//! `exo._core.Trajectory`: the built-in reference trajectories.

use exo_core::{periodic_reference, Hold, MultiSine, SMatrix, SVector, Trajectory};
use exo_core::{MinimumJerk, Sampled, ViaPointSpline};
pub use exo_sim::{SampledData, Samples, MAX_TERMS, MAX_VIA_POINTS};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::convert::{array, axis_len, finite, to_py1, vector};
use crate::dispatch::unsupported;
use crate::errors::invalid;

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

    /// q_d,i(t) = offset_i + Σ_k amplitude_ik sin(2π frequency_ik t + phase_ik); offset (n,),
    /// arrays (n, K), K ≤ 8.
    #[staticmethod]
    fn multisine(
        offset: &Bound<'_, PyAny>,
        amplitude: &Bound<'_, PyAny>,
        frequency: &Bound<'_, PyAny>,
        phase: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let n = axis_len("offset", offset, 0)?;
        let k = amplitude
            .getattr("shape")
            .ok()
            .and_then(|s| s.extract::<Vec<usize>>().ok())
            .and_then(|s| s.get(1).copied())
            .or_else(|| amplitude.len().ok().and_then(|_| amplitude.get_item(0).ok()?.len().ok()))
            .unwrap_or(0);
        if k == 0 || k > MAX_TERMS {
            return Err(invalid(format!(
                "amplitude: expected shape ({n}, K) with 1 <= K <= {MAX_TERMS}, got K = {k}"
            )));
        }
        let inner = with_count!(n, |N| {
            let read = |name: &str, obj: &Bound<'_, PyAny>| -> PyResult<SMatrix<f64, N, MAX_TERMS>> {
                let v = array(name, obj, &[N, k])?;
                Ok(SMatrix::from_fn(|i, j| if j < k { v.get(i * k + j).copied().unwrap_or(0.0) } else { 0.0 }))
            };
            let m = MultiSine::new(
                vector::<N>("offset", offset)?,
                read("amplitude", amplitude)?,
                read("frequency", frequency)?,
                read("phase", phase)?,
            )
            .map_err(|e| crate::errors::core_err("multisine", e))?;
            AnyReference::wrap::<N>(Builtin::MultiSine(m))?
        }, n => return Err(unsupported("offset", n)));
        Ok(Self { inner, name: "multisine".into() })
    }

    /// A constant set-point q (n,), rad.
    #[staticmethod]
    fn hold(q: &Bound<'_, PyAny>) -> PyResult<Self> {
        let inner = with_count!(axis_len("q", q, 0)?, |N| AnyReference::wrap::<N>(Builtin::Hold(Hold(
            vector::<N>("q", q)?
        )))?, n => return Err(unsupported("q", n)));
        Ok(Self { inner, name: "hold".into() })
    }

    /// Minimum-jerk motion from q0 (n,) rad at t0 s to q1 (n,) rad at t0 + duration s.
    #[staticmethod]
    fn min_jerk(q0: &Bound<'_, PyAny>, q1: &Bound<'_, PyAny>, t0: f64, duration: f64) -> PyResult<Self> {
        let t0 = finite("t0", t0)?;
        if !(duration.is_finite() && duration > 0.0) {
            return Err(invalid(format!("duration: expected a finite number > 0 s, got {duration}")));
        }
        let inner = with_count!(axis_len("q0", q0, 0)?, |N| {
            let (a, b) = (vector::<N>("q0", q0)?, vector::<N>("q1", q1)?);
            let m = MinimumJerk::new(a, b, t0, duration).map_err(|e| crate::errors::core_err("min_jerk", e))?;
            AnyReference::wrap::<N>(Builtin::MinJerk(m))?
        }, n => return Err(unsupported("q0", n)));
        Ok(Self { inner, name: "min_jerk".into() })
    }

    /// A quintic spline through via points: times (M,) s strictly increasing, positions (M, n)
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
        check_increasing("times", &t)?;
        let inner = with_count!(axis_len("positions", positions, 1)?, |N| {
            let p = rows::<N>("positions", positions, m)?;
            let s = ViaPointSpline::new(&t, &p).map_err(|e| crate::errors::core_err("via_points", e))?;
            AnyReference::wrap::<N>(Builtin::ViaPoints(s))?
        }, n => return Err(unsupported("positions", n)));
        Ok(Self { inner, name: "via_points".into() })
    }

    /// Samples: times (n,) s strictly increasing, q (n, joints) rad, qd (n, joints) rad/s, qdd
    /// (n, joints) rad/s², interpolated by quintic Hermite segments; held outside.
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
        let inner = with_count!(axis_len("q", q, 1)?, |N| {
            let d = SampledData::<N> {
                times: t,
                q: rows::<N>("q", q, n)?,
                qd: rows::<N>("qd", qd, n)?,
                qdd: rows::<N>("qdd", qdd, n)?,
            };
            Sampled::new(&d.times, &d.q, &d.qd, &d.qdd).map_err(|e| crate::errors::core_err("sampled", e))?;
            AnyReference::wrap::<N>(Builtin::Sampled(d))?
        }, j => return Err(unsupported("q", j)));
        Ok(Self { inner, name: "sampled".into() })
    }

    /// (q_d, q̇_d, q̈_d) at time t, each (n,).
    #[allow(clippy::type_complexity)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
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
    /// The trajectory if it has `N` joints, else an error naming `arg` and both counts.
    pub fn get<const N: usize>(&self, arg: &str) -> PyResult<&Builtin<N>> {
        let given = self.inner.joints();
        self.inner.get::<N>().ok_or_else(|| crate::dispatch::mismatch(arg, "a trajectory", given, N))
    }
}

/// Reads an (n, N) array as n vectors.
fn rows<const N: usize>(name: &str, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<SVector<f64, N>>> {
    let v = array(name, obj, &[n, N])?;
    Ok(v.chunks_exact(N).map(SVector::from_row_slice).collect())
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
