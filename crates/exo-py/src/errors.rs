//! Error mapping: core errors and argument checks become exceptions of the `exo.errors` tree.
//!
//! The exception classes are defined here (`ExoError` by `create_exception!`, its subclasses with
//! multiple inheritance by calling `type`), registered in `exo._core` and re-exported by
//! `python/exo/errors.py`: the binding never imports a Python module to raise.

use exo_core::Error;
pub use exo_sim::names::gain_name;
use exo_sim::names::{clear_refusal, input_name, param_name, threshold_name, trajectory_issue};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// The Python exception classes raised by the binding.
#[derive(Clone, Copy)]
pub enum Kind {
    /// A bad argument: shape, type, range, finiteness (`exo.ValidationError`, a `ValueError`).
    Validation,
    /// An invalid model: parameters, URDF (`exo.ModelError`, a `ValidationError`).
    Model,
    /// A URDF that cannot be imported (`exo.UrdfError`, a `ModelError`).
    #[allow(dead_code)] // raised by the URDF import (crates/exo-py/src/urdf.rs)
    Urdf,
    /// A failure while running (`exo.SimulationError`, a `RuntimeError`).
    Simulation,
    /// A recording that cannot be written (`exo.RecordingError`, an `OSError`).
    Recording,
}

create_exception!(exo.errors, ExoError, PyException, "Base class of every error exo raises.");

/// A class `name(*bases)` made by calling `type` (how multiple inheritance is spelt without a
/// Python module): shown as `exo.errors.<name>`, where `exo.errors` re-exports it.
fn subclass<'py>(
    py: Python<'py>,
    name: &str,
    doc: &str,
    bases: Vec<Bound<'py, PyType>>,
) -> PyResult<Py<PyType>> {
    let dict = PyDict::new(py);
    dict.set_item("__module__", "exo.errors")?;
    dict.set_item("__doc__", doc)?;
    let cls = py.get_type::<PyType>().call1((name, PyTuple::new(py, bases)?, dict))?;
    Ok(cls.cast_into::<PyType>()?.unbind())
}

/// The exception classes below `ExoError`, created once.
struct Classes {
    validation: Py<PyType>,
    model: Py<PyType>,
    urdf: Py<PyType>,
    simulation: Py<PyType>,
    recording: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

fn classes(py: Python<'_>) -> PyResult<&Classes> {
    CLASSES.get_or_try_init(py, || {
        let exo = py.get_type::<ExoError>();
        let validation = subclass(
            py,
            "ValidationError",
            "A bad argument: wrong shape or type, a non-finite value, a value out of range, an unknown keyword.\n\nThe message names the argument, what was expected and what was given.",
            vec![exo.clone(), py.get_type::<PyValueError>()],
        )?;
        let model = subclass(
            py,
            "ModelError",
            "An invalid arm model: a parameter out of range, an unsupported number of joints.",
            vec![validation.bind(py).clone()],
        )?;
        let urdf = subclass(
            py,
            "UrdfError",
            "A URDF that exo cannot import; the message names the offending element.",
            vec![model.bind(py).clone()],
        )?;
        let simulation = subclass(
            py,
            "SimulationError",
            "A failure while running a controller or a simulation.",
            vec![exo.clone(), py.get_type::<PyRuntimeError>()],
        )?;
        let recording = subclass(
            py,
            "RecordingError",
            "An MCAP recording that cannot be written: the message names the file and the cause (\"no space left on device\" for a full disk).",
            vec![exo.clone(), py.get_type::<pyo3::exceptions::PyOSError>()],
        )?;
        Ok(Classes { validation, model, urdf, simulation, recording })
    })
}

/// Adds the exception classes to the module `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ExoError", py.get_type::<ExoError>())?;
    let c = classes(py)?;
    m.add("ValidationError", c.validation.bind(py))?;
    m.add("ModelError", c.model.bind(py))?;
    m.add("UrdfError", c.urdf.bind(py))?;
    m.add("SimulationError", c.simulation.bind(py))?;
    m.add("RecordingError", c.recording.bind(py))?;
    Ok(())
}

/// Builds an exception of `kind` with `message`.
pub fn err(kind: Kind, message: impl Into<String>) -> PyErr {
    let message = message.into();
    Python::attach(|py| match classes(py) {
        Ok(c) => {
            let cls = match kind {
                Kind::Validation => &c.validation,
                Kind::Model => &c.model,
                Kind::Urdf => &c.urdf,
                Kind::Simulation => &c.simulation,
                Kind::Recording => &c.recording,
            };
            PyErr::from_type(cls.bind(py).clone(), message)
        }
        Err(e) => e,
    })
}

/// Shorthand for a validation error.
pub fn invalid(message: impl Into<String>) -> PyErr {
    err(Kind::Validation, message)
}

/// The bare key of a threshold (its name without the expected range).
fn key(t: exo_core::Threshold) -> &'static str {
    threshold_name(t).split(" (").next().unwrap_or("threshold")
}

/// `x` for a message: plain, or in exponent form when very large or small.
pub fn number(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Maps a core error to an exception, with `context` (the function or argument) in front.
pub fn core_err(context: &str, e: Error) -> PyErr {
    match e {
        Error::NonFinite { input, index } => invalid(format!(
            "{context}: {} must be finite, got a non-finite value at index {index}",
            input_name(input)
        )),
        Error::InvalidParameter { joint, param } => {
            err(Kind::Model, format!("{context}: joint {joint} has an invalid {}", param_name(param)))
        }
        Error::InvalidGain { gain, joint } => invalid(format!(
            "{context}: {} (element {joint}) must be finite and in its valid range",
            gain_name(gain)
        )),
        Error::InvalidTimeStep => invalid(format!("{context}: dt must be finite and > 0")),
        Error::SingularMassMatrix => {
            err(Kind::Simulation, format!("{context}: the mass matrix is not positive definite here"))
        }
        Error::InvalidTrajectory { issue, index } => {
            invalid(format!("{context}: invalid trajectory: {} (element {index})", trajectory_issue(issue)))
        }
        Error::LimitBeyondModel { threshold, joint, given, model } => invalid(format!(
            "{context}: {} of joint {joint} is {}, beyond the model's limit {}; a safety limit may only tighten the model's (URDF) limits",
            key(threshold),
            number(given),
            number(model)
        )),
        Error::LimitLoosened { threshold, joint } => invalid(format!(
            "{context}: {} of joint {joint} would be loosened; limits may only be tightened at run time (build a new SafetyLayer to loosen them)",
            key(threshold)
        )),
        Error::UnstableHold { joint, margin, required } => invalid(format!(
            "{context}: the safe-state hold of joint {joint} would chatter or diverge at control_period: stability margin {margin:.3}, required {required:.3}; lower hold_stiffness, hold_damping or the soft-zone gains, or the period"
        )),
        Error::ClearRefused { reason, joint } => err(
            Kind::Simulation,
            format!("{context}: the fault cannot be cleared yet (joint {joint}): {}", clear_refusal(reason)),
        ),
        other => err(Kind::Simulation, format!("{context}: {other}")),
    }
}
