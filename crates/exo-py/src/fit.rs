//! Gains fitted to an arm and their discrete-time stability margins, for any joint count:
//! `exo._core.fitted_gains` (exo-core's `for_arm` of each built-in controller) and
//! `exo._core.stability_margins` (exo-core's `stability_margins`). The Python classmethods
//! `RbfnnDobController.for_arm`, `PidController.for_arm`, `ComputedTorqueController.for_arm` and
//! `exo.check_stability` wrap them.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use exo_core::LoopHardware;
use exo_sim::any::{self, AnyError};
use numpy::PyArray1;

use crate::arm::PyArmModel;
use crate::controller::PyController;
use crate::convert::Obj;
use crate::errors::mismatch;
use crate::errors::{any_err, invalid};
use crate::hardware::PyHardware;

/// The loop model of the `hardware` argument (None: ideal) for `n` joints.
fn loop_hardware(hardware: Option<&Obj<'_>>, n: usize) -> PyResult<LoopHardware<f64>> {
    let Some(o) = hardware.filter(|o| !o.is_none()) else { return Ok(LoopHardware::ideal()) };
    let h = o.cast::<PyHardware>().map_err(|_| {
        invalid(format!("hardware: expected None or an exo.Hardware, got {}", crate::convert::describe(o)))
    })?;
    let built = any::hardware(h.get().config(), n).map_err(|e| match e {
        AnyError::Hardware(m) => invalid(m),
        AnyError::Mismatch { expected, got, .. } => mismatch("hardware", "sensor offsets", got, expected),
        other => any_err("hardware", other),
    })?;
    Ok(built.loop_model())
}

/// `gains` as a dict of (n,) arrays keyed as the controllers' keywords, and σ as a number.
pub fn gains_dict<'py>(
    py: Python<'py>,
    gains: impl Into<exo_sim::any::Gains>,
) -> PyResult<Bound<'py, PyDict>> {
    let gains: exo_sim::any::Gains = gains.into();
    let d = PyDict::new(py);
    for (k, v) in gains.per_joint {
        d.set_item(k, numpy::PyArray1::from_vec(py, v))?;
    }
    if let Some(s) = gains.sigma {
        d.set_item("sigma", s)?;
    }
    Ok(d)
}

/// The gains exo-core's `for_arm` fits to `arm` at control period `dt` (s) for the controller
/// `kind` ("rbfnn_dob", "pid" or "computed_torque"), capped through `hardware` (None: ideal;
/// exo-core's `for_arm_through`), see [`gains_dict`].
#[pyfunction]
#[pyo3(signature = (arm, kind, dt, hardware=None))]
pub fn fitted_gains<'py>(
    py: Python<'py>,
    arm: PyRef<'py, PyArmModel>,
    kind: &str,
    dt: f64,
    hardware: Option<&Obj<'py>>,
) -> PyResult<Bound<'py, PyDict>> {
    let dt = exo_sim::positive("dt", dt, "s").map_err(invalid)?;
    let hw = loop_hardware(hardware, arm.joints())?;
    gains_dict(
        py,
        any::fitted_gains_through(kind, arm.arm.as_ref(), dt, &hw).map_err(|e| any_err("fitted_gains", e))?,
    )
}

/// The margins of `controller`'s gains on `arm` at `dt` (s) through `hardware` (exo-core's
/// `hardware_margins`): a dict of (n,) arrays `margins`, `velocity`, `stiffness`, `integral`,
/// `network`, `torque_ripple` (N·m RMS) and the number `coupled`.
#[pyfunction]
pub fn hardware_margins<'py>(
    py: Python<'py>,
    controller: PyRef<'py, PyController>,
    arm: PyRef<'py, PyArmModel>,
    dt: f64,
    hardware: Option<&Obj<'py>>,
) -> PyResult<Bound<'py, PyDict>> {
    let dt = exo_sim::positive("dt", dt, "s").map_err(invalid)?;
    let hw = loop_hardware(hardware, arm.joints())?;
    let c = controller.c();
    check_count(c.joints(), arm.joints())?;
    let m = any::hardware_margins(c.as_ref(), arm.arm.as_ref(), dt, &hw)
        .map_err(|e| any_err("check_stability", e))?;
    let d = PyDict::new(py);
    d.set_item("margins", PyArray1::from_vec(py, m.margins))?;
    d.set_item("velocity", PyArray1::from_vec(py, m.velocity))?;
    d.set_item("stiffness", PyArray1::from_vec(py, m.stiffness))?;
    d.set_item("integral", PyArray1::from_vec(py, m.integral))?;
    d.set_item("network", PyArray1::from_vec(py, m.network))?;
    d.set_item("torque_ripple", PyArray1::from_vec(py, m.torque_ripple))?;
    d.set_item("coupled", m.coupled)?;
    Ok(d)
}

/// The error when the controller's joint count is not the arm's.
fn check_count(given: usize, expected: usize) -> PyResult<()> {
    if given == expected {
        Ok(())
    } else {
        Err(mismatch("controller", "a controller", given, expected))
    }
}

/// The discrete-time stability margins of `controller`'s gains on `arm` at control period `dt`
/// (s): each joint's (n,) — limit / actual, the smallest over the joint ranges, the coupled
/// velocity modes included — and the whole arm's coupled velocity-loop margin (exo-core
/// `all_margins` through exo-sim's `BuiltinController::stability_margins`); below 1 a joint, or the coupled mode, is past its limit.
#[pyfunction]
pub fn stability_margins<'py>(
    py: Python<'py>,
    controller: PyRef<'py, PyController>,
    arm: PyRef<'py, PyArmModel>,
    dt: f64,
) -> PyResult<(Bound<'py, PyAny>, f64)> {
    let dt = exo_sim::positive("dt", dt, "s").map_err(invalid)?;
    let c = controller.c();
    check_count(c.joints(), arm.joints())?;
    let (m, coupled) = any::stability_margins(c.as_ref(), arm.arm.as_ref(), dt)
        .map_err(|e| any_err("check_stability", e))?;
    Ok((PyArray1::from_vec(py, m).into_any(), coupled))
}

/// Registers the functions on `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fitted_gains, m)?)?;
    m.add_function(wrap_pyfunction!(stability_margins, m)?)?;
    m.add_function(wrap_pyfunction!(hardware_margins, m)?)?;
    m.add("FIT_SAFETY", exo_core::FIT_SAFETY)?;
    m.add("STABILITY_MARGIN_CAP", exo_core::STABILITY_MARGIN_CAP)?;
    Ok(())
}
