//! Joint limits in the simulated plant through the binding: the `hard_stops` argument of
//! `exo._core.simulate` (exo-core `HardStop`) and the per-joint range violations of a run
//! (exo-core `RangeViolations`) in its result.

use exo_core::{HardStop, RangeViolation, HARD_STOP_DAMPING_RATIO, HARD_STOP_STEP_FRACTION};
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::errors::invalid;

/// The hard stops of a run from `(step_fraction, damping_ratio)` (None: no stops), checked
/// once here: ρ finite in (0, 1], ζ finite and ≥ 0.
pub fn hard_stops(given: Option<(f64, f64)>) -> PyResult<Option<HardStop<f64>>> {
    let Some((step_fraction, damping_ratio)) = given else { return Ok(None) };
    let stop = HardStop { step_fraction, damping_ratio };
    stop.validate().map_err(|_| {
        invalid(format!(
            "hard_stops: expected step_fraction finite in (0, 1] and damping_ratio finite and >= 0, got step_fraction={step_fraction}, damping_ratio={damping_ratio}"
        ))
    })?;
    Ok(Some(stop))
}

/// Per joint, in chain order, `(steps outside the range, largest excursion rad, first time s or
/// None)`.
pub fn violations_list<'py>(py: Python<'py>, v: &[RangeViolation<f64>]) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, v.iter().map(|j| (j.steps, j.max_excursion, j.first_time)))
}

/// Registers the hard-stop defaults on `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("HARD_STOP_STEP_FRACTION", HARD_STOP_STEP_FRACTION)?;
    m.add("HARD_STOP_DAMPING_RATIO", HARD_STOP_DAMPING_RATIO)?;
    Ok(())
}
