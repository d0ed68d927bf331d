//! Error mapping: core errors and argument checks become exceptions of the `exo.errors` tree.
//!
//! The exception classes are defined here (`ExoError` by `create_exception!`, its subclasses with
//! multiple inheritance by calling `type`), registered in `exo._core` and re-exported by
//! `python/exo/errors.py`: the binding never imports a Python module to raise.

use exo_core::Error;
use exo_sim::ErrorClass;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// The Python exception classes raised by the binding (the index of each in `CLASS_DOCS`).
#[derive(Clone, Copy)]
pub enum Kind {
    /// A bad argument: shape, type, range, finiteness (`exo.ValidationError`, a `ValueError`).
    Validation = 0,
    /// An invalid model: parameters, URDF (`exo.ModelError`, a `ValidationError`).
    Model = 1,
    /// A URDF that cannot be imported (`exo.UrdfError`, a `ModelError`).
    #[allow(dead_code)] // raised by the URDF import (crates/exo-py/src/urdf.rs)
    Urdf = 2,
    /// A failure while running (`exo.SimulationError`, a `RuntimeError`).
    Simulation = 3,
    /// A recording that cannot be written (`exo.RecordingError`, an `OSError`).
    Recording = 4,
}

create_exception!(exo.errors, ExoError, PyException, "Base class of every error exo raises.");

/// The classes below `ExoError` as (name, doc), in the order of [`Kind`].
const CLASS_DOCS: [(&str, &str); 5] = [
    (
        "ValidationError",
        "A bad argument: wrong shape or type, a non-finite value, a value out of range, an unknown keyword.\n\nThe message names the argument, what was expected and what was given.",
    ),
    ("ModelError", "An invalid arm model: a parameter out of range, an unsupported number of joints."),
    ("UrdfError", "A URDF that exo cannot import; the message names the offending element."),
    ("SimulationError", "A failure while running a controller or a simulation."),
    (
        "RecordingError",
        "An MCAP recording that cannot be written: the message names the file and the cause (\"no space left on device\" for a full disk).",
    ),
];

/// A class `name(*bases)` made by calling `type` (how multiple inheritance is spelt without a
/// Python module): shown as `exo.errors.<name>`, where `exo.errors` re-exports it.
fn subclass<'py>(
    py: Python<'py>,
    (name, doc): (&str, &str),
    bases: Vec<Bound<'py, PyType>>,
) -> PyResult<Py<PyType>> {
    let dict = PyDict::new(py);
    dict.set_item("__module__", "exo.errors")?;
    dict.set_item("__doc__", doc)?;
    let cls = py.get_type::<PyType>().call1((name, PyTuple::new(py, bases)?, dict))?;
    Ok(cls.cast_into::<PyType>()?.unbind())
}

/// The exception classes below `ExoError`, created once, in the order of [`Kind`]:
/// ValidationError(ExoError, ValueError), ModelError(ValidationError), UrdfError(ModelError),
/// SimulationError(ExoError, RuntimeError), RecordingError(ExoError, OSError).
static CLASSES: PyOnceLock<[Py<PyType>; 5]> = PyOnceLock::new();

fn classes(py: Python<'_>) -> PyResult<&[Py<PyType>; 5]> {
    CLASSES.get_or_try_init(py, || {
        let exo = py.get_type::<ExoError>();
        let [v, m, u, s, r] = CLASS_DOCS;
        let validation = subclass(py, v, vec![exo.clone(), py.get_type::<PyValueError>()])?;
        let model = subclass(py, m, vec![validation.bind(py).clone()])?;
        let urdf = subclass(py, u, vec![model.bind(py).clone()])?;
        let simulation = subclass(py, s, vec![exo.clone(), py.get_type::<PyRuntimeError>()])?;
        let recording = subclass(py, r, vec![exo, py.get_type::<pyo3::exceptions::PyOSError>()])?;
        Ok([validation, model, urdf, simulation, recording])
    })
}

/// Adds the exception classes to the module `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ExoError", py.get_type::<ExoError>())?;
    for ((name, _), cls) in CLASS_DOCS.iter().zip(classes(py)?) {
        m.add(*name, cls.bind(py))?;
    }
    Ok(())
}

/// Builds an exception of `kind` with `message`.
pub fn err(kind: Kind, message: impl Into<String>) -> PyErr {
    let message = message.into();
    Python::attach(|py| match classes(py) {
        Ok(c) => match c.get(kind as usize) {
            Some(cls) => PyErr::from_type(cls.bind(py).clone(), message),
            None => PyErr::new::<PyValueError, _>(message),
        },
        Err(e) => e,
    })
}

/// Shorthand for a validation error.
pub fn invalid(message: impl Into<String>) -> PyErr {
    err(Kind::Validation, message)
}

/// Maps an error of an exo-sim builder (controller, disturbance, reference) to an exception.
pub fn build_err(e: exo_sim::BuildError) -> PyErr {
    match e {
        exo_sim::BuildError::Invalid(m) => invalid(m),
        exo_sim::BuildError::Core { context, error } => core_err(context, error),
    }
}

/// Maps an error of exo-sim's run-time layer to an exception (`context`: the function, for a
/// core error); a wrong length or joint count is a validation error with exo-sim's message.
pub fn any_err(context: &str, e: exo_sim::any::AnyError) -> PyErr {
    match e {
        exo_sim::any::AnyError::Core(e) => core_err(context, e),
        exo_sim::any::AnyError::Build(e) => build_err(e),
        other => invalid(other.to_string()),
    }
}

/// Maps a core error to an exception, with `context` (the function or argument) in front: the
/// class and message are exo-sim's `explain`.
pub fn core_err(context: &str, e: Error) -> PyErr {
    let (class, message) = exo_sim::explain(context, e);
    let kind = match class {
        ErrorClass::Validation => Kind::Validation,
        ErrorClass::Model => Kind::Model,
        ErrorClass::Simulation => Kind::Simulation,
    };
    err(kind, message)
}

/// The joint counts this build holds (exo-sim's features `joints-1` … `joints-8`), the tuple
/// `exo.SUPPORTED_JOINT_COUNTS`.
pub fn supported_joint_counts() -> Vec<usize> {
    exo_sim::any::compiled_joint_counts()
}

/// The error for a value of `given` joints where `expected` (the plant's or the arm's) were
/// needed, naming both counts.
pub fn mismatch(arg: &str, what: &str, given: usize, expected: usize) -> PyErr {
    invalid(format!("{arg}: expected {what} for {expected} joints, got one for {given} joints"))
}

/// The error for `n` joints, not a supported count, read from `arg`.
pub fn unsupported(arg: &str, n: usize) -> PyErr {
    invalid(format!(
        "{arg}: expected values for {:?} joints (exo.SUPPORTED_JOINT_COUNTS), got {n}",
        supported_joint_counts()
    ))
}

/// `n` if it is a joint count this build holds, else [`unsupported`]'s error for `arg`.
pub fn supported(arg: &str, n: usize) -> PyResult<usize> {
    if supported_joint_counts().contains(&n) {
        Ok(n)
    } else {
        Err(unsupported(arg, n))
    }
}
