//! The panic boundary: no Rust panic crosses into Python.
//!
//! exo-core is panic-free by construction (clippy denies unwrap, expect, panic and indexing
//! there), but the binding and its dependencies (allocation, rayon, numpy) are not. A panic
//! that reached PyO3 would surface as `pyo3_runtime.PanicException`, a `BaseException` that
//! `except Exception` does not catch. [`guard`] runs a body under `std::panic::catch_unwind`
//! and turns a panic into an `exo.SimulationError` naming the call and the panic's message.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::PyErr;

use crate::errors::{err, Kind};

/// Runs `body`; a panic inside becomes an `exo.SimulationError` from `context`.
///
/// `AssertUnwindSafe`: after a panic the state the body was changing is not used to produce a
/// result (the error is returned instead); a controller caught mid-step may hold a partly
/// updated state, which the message says (reset it before further use).
pub fn guard<R>(context: &str, body: impl FnOnce() -> R) -> Result<R, PyErr> {
    catch_unwind(AssertUnwindSafe(body)).map_err(|payload| {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        err(
            Kind::Simulation,
            format!("{context}: internal error (a Rust panic, caught at the boundary): {msg}; reset the object before using it again"),
        )
    })
}
