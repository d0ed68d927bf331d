//! Python callbacks driven from the Rust loop (with the GIL): a controller object with
//! `step(t, q, qd, q_ref, qd_ref, qdd_ref, dt)` and `reset()`, or a disturbance callable
//! `f(t, q, qd) -> (n,)`. A Python exception is kept (the run then ends on a failed step or a
//! non-finite torque) and re-raised after the run.

use exo_core::{Controller, Disturbance, Error, Reference, SVector, State, StepResult};
use pyo3::prelude::*;

use crate::convert::{to_py1, vector, Obj};

/// A Python object called from the loop, with the first exception it raised.
pub struct PyCallback {
    /// The object (a controller) or callable (a disturbance).
    pub obj: Py<PyAny>,
    /// The first exception it raised.
    pub error: Option<PyErr>,
}

impl PyCallback {
    /// A callback calling `obj`.
    pub fn new(obj: &Obj<'_>) -> Box<Self> {
        Box::new(Self { obj: obj.clone().unbind(), error: None })
    }

    /// The kept exception of `any` (a run's custom controller or disturbance) if it is a callback.
    pub fn error_of(any: &mut dyn std::any::Any) -> Option<&mut Option<PyErr>> {
        any.downcast_mut::<Self>().map(|c| &mut c.error)
    }
}

impl exo_sim::External for PyCallback {
    fn needs_gil(&self) -> bool {
        true
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }

    fn failure(&self) -> Option<String> {
        self.error.as_ref().map(|e| e.to_string())
    }
}

impl<const N: usize> Controller<f64, N> for PyCallback {
    fn reset(&mut self) {
        let r = Python::attach(|py| self.obj.bind(py).call_method0("reset").map(|_| ()));
        if let Err(e) = r {
            self.error.get_or_insert(e);
        }
    }

    fn step(&mut self, t: f64, s: &State<f64, N>, r: &Reference<f64, N>, dt: f64) -> StepResult<f64, N> {
        let out = Python::attach(|py| -> PyResult<SVector<f64, N>> {
            let (q, qd) = (to_py1(py, &s.q), to_py1(py, &s.qd));
            let args = (t, q, qd, to_py1(py, &r.q), to_py1(py, &r.qd), to_py1(py, &r.qdd), dt);
            vector::<N>("controller.step() return value", &self.obj.bind(py).call_method1("step", args)?)
        });
        out.map_err(|e| {
            self.error.get_or_insert(e);
            Error::NonFiniteOutput
        })
    }
}

impl<const N: usize> Disturbance<f64, N> for PyCallback {
    fn torque(&mut self, t: f64, s: &State<f64, N>) -> SVector<f64, N> {
        if self.error.is_some() {
            return SVector::repeat(f64::NAN);
        }
        let r = Python::attach(|py| -> PyResult<SVector<f64, N>> {
            let out = self.obj.bind(py).call1((t, to_py1(py, &s.q), to_py1(py, &s.qd)))?;
            vector::<N>("disturbance(t, q, qd) return value", &out)
        });
        r.unwrap_or_else(|e| {
            self.error = Some(e);
            SVector::repeat(f64::NAN)
        })
    }
}
