//! `exo._core.simulate_batch`: many closed-loop runs in parallel (rayon), without the GIL.
//!
//! Each run is given exactly as `simulate` takes it and parsed by the same code
//! ([`parse_run`]), then every [`RunSpec`] runs on a rayon pool of `workers` threads by
//! [`run`]; the results come back in the order of the runs. Only built-in controllers,
//! trajectories and disturbances are accepted: a Python callback would need the GIL.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::arm::PyArmModel;
use crate::errors::{core_err, invalid};
use exo_sim::{run_batch, RunSpec};

use crate::arm::JOINTS;
use crate::simulate::{parse_run, result_dict};

/// Re-raises `e` (a `ValidationError` or other exception) with `configs[i]: ` in front of its
/// message.
fn at_index(py: Python<'_>, i: usize, e: PyErr) -> PyErr {
    let msg = e.value(py).str().map(|s| s.to_string()).unwrap_or_default();
    PyErr::from_type(e.get_type(py), format!("configs[{i}]: {msg}"))
}

/// Runs every run of `runs` (tuples of `simulate`'s arguments: plant, controller, reference,
/// duration, dt, substeps, speed_bound, disturbance, disturbance_scale, q0, qd0) on `workers`
/// threads (None: one per core) and returns their result dicts, in order.
#[pyfunction]
#[pyo3(signature = (runs, workers=None))]
pub fn simulate_batch<'py>(
    py: Python<'py>,
    runs: Vec<Bound<'py, PyTuple>>,
    workers: Option<usize>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    if workers == Some(0) {
        return Err(invalid("workers: expected None or an integer >= 1, got 0"));
    }
    let mut specs: Vec<(RunSpec<JOINTS>, f64)> = Vec::with_capacity(runs.len());
    for (i, args) in runs.iter().enumerate() {
        let parsed = (|| -> PyResult<(RunSpec<JOINTS>, f64)> {
            if args.len() != 11 {
                return Err(invalid(format!(
                    "expected a tuple of 11 simulate arguments, got {}",
                    args.len()
                )));
            }
            let item = |k: usize| args.get_item(k);
            let plant = item(0)?;
            let plant = plant
                .cast::<PyArmModel>()
                .map_err(|_| invalid("plant: expected an exo ArmModel"))?
                .get()
                .clone();
            let (q0, qd0) = (item(9)?, item(10)?);
            let dt: f64 = item(4)?.extract()?;
            let (spec, _) = parse_run(
                &plant,
                &item(1)?,
                &item(2)?,
                item(3)?.extract()?,
                dt,
                item(5)?.extract()?,
                item(6)?.extract()?,
                &item(7)?,
                item(8)?.extract()?,
                Some(&q0),
                Some(&qd0),
            )?;
            if spec.needs_gil() {
                return Err(invalid(
                    "controller, reference and disturbance: expected built-in ones (a Python callback cannot run in a batch)",
                ));
            }
            Ok((spec, dt))
        })();
        specs.push(parsed.map_err(|e| at_index(py, i, e))?);
    }
    let (specs, dts): (Vec<_>, Vec<f64>) = specs.into_iter().unzip();
    let outs = py.detach(move || run_batch(specs, workers)).map_err(|e| invalid(format!("{e}")))?;
    outs.into_iter()
        .zip(dts)
        .enumerate()
        .map(|(i, (out, dt))| {
            let out = out.map_err(|e| core_err(&format!("configs[{i}]"), e))?;
            result_dict(py, out, None, dt)
        })
        .collect()
}
