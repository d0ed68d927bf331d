//! Python callbacks driven from the Rust loop (with the GIL): a controller object with
//! `step(t, q, qd, q_ref, qd_ref, qdd_ref, dt)` and `reset()` (and optionally `brake`, a bool
//! read after each step: True asks for the hardware's brake, as `exo.SafetyLayer.brake`), or a
//! disturbance callable `f(t, q, qd) -> (n,)`, as exo-sim's run-time slice parts
//! (`any::SliceController`, `any::SliceDisturbance`). A Python exception is kept (the run then
//! ends on a failed step or a non-finite torque) and re-raised after the run.

use std::sync::{Arc, Mutex, PoisonError};

use exo_core::Error;
use exo_sim::any::{SliceController, SliceDisturbance};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::convert::{values_into, Obj};

/// Where a callback keeps the first exception it raised, shared with the caller of the run.
pub type ErrorSlot = Arc<Mutex<Option<PyErr>>>;

/// A Python object called from the loop, with the first exception it raised.
pub struct PyCallback {
    /// The object (a controller) or callable (a disturbance).
    obj: Py<PyAny>,
    /// The first exception it raised.
    error: ErrorSlot,
}

impl PyCallback {
    /// A callback calling `obj`, and the slot of its exception (see [`take_error`]).
    pub fn new(obj: &Obj<'_>) -> (Box<Self>, ErrorSlot) {
        let error = ErrorSlot::default();
        (Box::new(Self { obj: obj.clone().unbind(), error: error.clone() }), error)
    }

    /// Keeps `e` (the first one, when `first`; else the latest).
    fn keep(&self, e: PyErr, first: bool) {
        let mut slot = self.error.lock().unwrap_or_else(PoisonError::into_inner);
        if !first || slot.is_none() {
            *slot = Some(e);
        }
    }

    fn failed(&self) -> bool {
        self.error.lock().unwrap_or_else(PoisonError::into_inner).is_some()
    }
}

/// The exception kept in `slot`, if any (taken out).
pub fn take_error(slot: Option<&ErrorSlot>) -> Option<PyErr> {
    slot.and_then(|s| s.lock().unwrap_or_else(PoisonError::into_inner).take())
}

impl exo_sim::External for PyCallback {
    fn needs_gil(&self) -> bool {
        true
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }

    fn failure(&self) -> Option<String> {
        self.error.lock().unwrap_or_else(PoisonError::into_inner).as_ref().map(|e| e.to_string())
    }
}

impl SliceController for PyCallback {
    fn reset(&mut self) {
        let r = Python::attach(|py| self.obj.bind(py).call_method0("reset").map(|_| ()));
        if let Err(e) = r {
            self.keep(e, true);
        }
    }

    fn step(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        [q_ref, qd_ref, qdd_ref]: [&[f64]; 3],
        dt: f64,
        tau: &mut [f64],
    ) -> Result<(), Error> {
        let out = Python::attach(|py| -> PyResult<()> {
            let a = |v: &[f64]| PyArray1::from_slice(py, v);
            let args = (t, a(q), a(qd), a(q_ref), a(qd_ref), a(qdd_ref), dt);
            values_into("controller.step() return value", &self.obj.bind(py).call_method1("step", args)?, tau)
        });
        out.map_err(|e| {
            self.keep(e, true);
            Error::NonFiniteOutput
        })
    }

    fn brake(&self) -> bool {
        let asked = Python::attach(|py| -> PyResult<bool> {
            let obj = self.obj.bind(py);
            let Ok(b) = obj.getattr("brake") else { return Ok(false) };
            b.extract::<bool>().map_err(|_| {
                crate::errors::invalid(format!(
                    "controller.brake: expected True or False, got {}",
                    crate::convert::describe(&b)
                ))
            })
        });
        asked.unwrap_or_else(|e| {
            self.keep(e, true);
            false
        })
    }
}

impl SliceDisturbance for PyCallback {
    fn torque(&mut self, t: f64, q: &[f64], qd: &[f64], d: &mut [f64]) {
        if self.failed() {
            d.fill(f64::NAN);
            return;
        }
        let r = Python::attach(|py| -> PyResult<()> {
            let a = |v: &[f64]| PyArray1::from_slice(py, v);
            let out = self.obj.bind(py).call1((t, a(q), a(qd)))?;
            values_into("disturbance(t, q, qd) return value", &out, d)
        });
        if let Err(e) = r {
            self.keep(e, false);
            d.fill(f64::NAN);
        }
    }
}
