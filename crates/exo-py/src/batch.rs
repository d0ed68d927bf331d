//! `exo._core.simulate_batch`: many closed-loop runs in parallel (rayon), without the GIL.
//!
//! Each run is a typed [`PyRunConfig`] (`exo._core.RunConfig`, the arguments of `simulate` by
//! name), parsed by the same code as `simulate` ([`parse_run`]); then every run, whatever its
//! joint count, runs on one rayon pool of `workers` threads by exo-sim's run-time
//! `any::run_batch`; the results come back in the order of the runs. Only built-in controllers,
//! trajectories and disturbances are accepted: a Python callback would need the GIL.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use exo_sim::any;

use crate::arm::PyArmModel;
use crate::errors::{any_err, invalid};
use crate::simulate::{parse_run, result_dict};

/// Re-raises `e` (a `ValidationError` or other exception) with `configs[i]: ` in front of its
/// message.
pub(crate) fn at_index(py: Python<'_>, i: usize, e: PyErr) -> PyErr {
    let msg = e.value(py).str().map(|s| s.to_string()).unwrap_or_default();
    PyErr::from_type(e.get_type(py), format!("configs[{i}]: {msg}"))
}

/// One run, with the arguments of `simulate` by name (kept as given; each is checked where the
/// run is parsed, `parse_run`, in a batch errors naming the config's index). `simulate` builds
/// one from its arguments: the two share one parser.
#[pyclass(name = "RunConfig", module = "exo._core", frozen, skip_from_py_object)]
pub struct PyRunConfig {
    /// The simulated arm.
    #[pyo3(get)]
    pub plant: Py<PyArmModel>,
    /// A built-in controller.
    #[pyo3(get)]
    pub controller: Py<PyAny>,
    /// A built-in trajectory.
    #[pyo3(get)]
    pub reference: Py<PyAny>,
    /// Simulated time, s.
    #[pyo3(get)]
    pub duration: f64,
    /// Control period, s.
    #[pyo3(get)]
    pub dt: f64,
    /// Plant sub-steps per control period.
    #[pyo3(get)]
    pub substeps: usize,
    /// Divergence speed bound, rad/s.
    #[pyo3(get)]
    pub speed_bound: f64,
    /// "paper", "none", None or a built-in disturbance.
    #[pyo3(get)]
    pub disturbance: Py<PyAny>,
    /// Factor on the disturbance.
    #[pyo3(get)]
    pub disturbance_scale: f64,
    /// Initial positions (None: the reference's).
    #[pyo3(get)]
    pub q0: Py<PyAny>,
    /// Initial velocities (None: the reference's).
    #[pyo3(get)]
    pub qd0: Py<PyAny>,
    /// None (no hardware) or an `exo._core.Hardware`.
    #[pyo3(get)]
    pub hardware: Py<PyAny>,
    /// Seed of the hardware's noise.
    #[pyo3(get)]
    pub seed: u64,
    /// None (no stops) or the hard stops' `(step_fraction, damping_ratio)`.
    #[pyo3(get)]
    pub hard_stops: Option<(f64, f64)>,
}

#[pymethods]
impl PyRunConfig {
    /// See `exo.RunConfig`.
    #[new]
    #[pyo3(signature = (*, plant, controller, reference, duration, dt, substeps, speed_bound, disturbance, disturbance_scale, q0=None, qd0=None, hardware=None, seed=0, hard_stops=None))]
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        py: Python<'_>,
        plant: Py<PyArmModel>,
        controller: Py<PyAny>,
        reference: Py<PyAny>,
        duration: f64,
        dt: f64,
        substeps: usize,
        speed_bound: f64,
        disturbance: Py<PyAny>,
        disturbance_scale: f64,
        q0: Option<Py<PyAny>>,
        qd0: Option<Py<PyAny>>,
        hardware: Option<Py<PyAny>>,
        seed: u64,
        hard_stops: Option<(f64, f64)>,
    ) -> Self {
        let q0 = q0.unwrap_or_else(|| py.None());
        let qd0 = qd0.unwrap_or_else(|| py.None());
        let hardware = hardware.unwrap_or_else(|| py.None());
        Self {
            plant,
            controller,
            reference,
            duration,
            dt,
            substeps,
            speed_bound,
            disturbance,
            disturbance_scale,
            q0,
            qd0,
            hardware,
            seed,
            hard_stops,
        }
    }
}

/// Runs every config of `runs` on `workers` threads (None: one per core) and returns their
/// result dicts, in order.
#[pyfunction]
#[pyo3(signature = (runs, workers=None))]
pub fn simulate_batch<'py>(
    py: Python<'py>,
    runs: Vec<PyRef<'py, PyRunConfig>>,
    workers: Option<usize>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    if workers == Some(0) {
        return Err(invalid("workers: expected None or an integer >= 1, got 0"));
    }
    let mut specs: Vec<any::RunSpec> = Vec::with_capacity(runs.len());
    for (i, c) in runs.iter().enumerate() {
        let parsed = (|| -> PyResult<any::RunSpec> {
            let spec = parse_run(py, c)?.spec;
            if spec.needs_gil() {
                return Err(invalid(
                    "controller, reference and disturbance: expected built-in ones (a Python callback cannot run in a batch)",
                ));
            }
            Ok(spec)
        })();
        specs.push(parsed.map_err(|e| at_index(py, i, e))?);
    }
    // Every run's record is held until the batch returns: their sum is bounded like one run's.
    let sizes: Vec<(usize, usize)> = specs.iter().map(|s| (s.plant.joints(), s.config.steps())).collect();
    exo_sim::check_batch_record_size_for(&sizes).map_err(invalid)?;
    // One pool for every joint count (exo-sim's run-time `any::run_batch`), results in order.
    let outs = py
        .detach(move || crate::guard::guard("simulate_batch", || any::run_batch(specs, workers)))?
        .map_err(|e| invalid(format!("{e}")))?;
    outs.into_iter()
        .zip(runs.iter())
        .enumerate()
        .map(|(i, (out, c))| {
            let out = out.map_err(|e| any_err(&format!("configs[{i}]"), e))?;
            result_dict(py, out.into_parts(), None, [None, None], c.dt)
        })
        .collect()
}
