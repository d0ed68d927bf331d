//! `exo._core.simulate`: the closed loop run in Rust (exo-sim's run-time `any::run`), without
//! the GIL when the controller, the reference and the disturbance are all built in.

use exo_core::{Error, SimConfig};
use exo_sim::any::{self, DisturbanceSpec, RunParts, RunSpec};
use exo_sim::{FieldShape, StatusInfo};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::batch::PyRunConfig;
use crate::callback::{take_error, ErrorSlot, PyCallback};
use crate::controller::PyController;
use crate::convert::{array, values, Obj};
use crate::errors::{any_err, core_err, invalid, mismatch, supported};
use crate::mcap::PyMcapRecorder;
use crate::trajectory::PyTrajectory;

/// One run's arguments parsed: the spec, the built-in controller object (if any) that is to
/// receive the controller's final state, and the exception slots of Python callbacks.
pub struct Parsed<'py> {
    /// The run.
    pub spec: RunSpec,
    /// The controller object of the run, when it is a built-in one.
    pub builtin: Option<Bound<'py, PyController>>,
    /// The exception slot of a Python controller.
    pub controller_error: Option<ErrorSlot>,
    /// The exception slot of a Python disturbance.
    pub disturbance_error: Option<ErrorSlot>,
}

/// Runs one closed-loop simulation (`run`: its arguments, see `exo.simulate` for their
/// meaning), streaming every step into `record` if given.
#[pyfunction]
#[pyo3(signature = (run, record=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    run: PyRef<'py, PyRunConfig>,
    record: Option<&Bound<'py, PyMcapRecorder>>,
) -> PyResult<Bound<'py, PyDict>> {
    let plant = run.plant.get();
    let n = supported("arm", plant.joints())?;
    let Parsed { spec, builtin, controller_error, disturbance_error } = parse_run(py, &run)?;
    // A recorder streams every step (taken out of its Python object: it is finished here),
    // with the arm in Foxglove's 3D panel (transforms of the plant's chain at 100 Hz).
    let mut recorder = match record {
        Some(r) => Some(r.borrow_mut().take("record", n)?),
        None => None,
    };
    if let Some(r) = recorder.as_mut() {
        r.set_arm(plant.arm.as_ref(), exo_mcap::DEFAULT_TF_PERIOD).map_err(invalid)?;
    }
    let needs_gil = spec.needs_gil();
    let go = move || match recorder.as_deref_mut() {
        Some(r) => exo_mcap::any::record_any_run(spec, r).map(|r| (r.output, r.recording_error)),
        None => any::run(spec).map(|out| (out, None)),
    };
    let guarded = || crate::guard::guard("simulate", go);
    let result = if needs_gil { guarded() } else { py.detach(guarded) }?;
    let (out, recording_error) = result.map_err(|e| any_err("simulate", e))?;
    let errors = [controller_error.as_ref(), disturbance_error.as_ref()];
    let d = result_dict(py, out.into_parts(), builtin.as_ref(), errors, run.dt)?;
    if let Some(e) = recording_error {
        d.set_item("recording_error", format!("record: {e}"))?;
    }
    Ok(d)
}

/// Parses the arguments of one run ([`Parsed`]), every part for the plant's joint count.
pub fn parse_run<'py>(py: Python<'py>, run: &PyRunConfig) -> PyResult<Parsed<'py>> {
    let PyRunConfig { duration, dt, substeps, speed_bound, disturbance_scale, seed, .. } = *run;
    let plant = run.plant.get();
    let n = plant.joints();
    let (controller, reference, disturbance) =
        (run.controller.bind(py), run.reference.bind(py), run.disturbance.bind(py));
    let hard_stops = crate::plant_limits::hard_stops(run.hard_stops)?;
    let dt = exo_sim::positive("dt", dt, "s").map_err(invalid)?;
    let config = SimConfig { dt, substeps, speed_bound, duration, hard_stops };
    config.validate().map_err(|e| match e {
        Error::InvalidSetting { setting } => invalid(format!(
            "{setting:?}: invalid simulation setting (duration={duration}, dt={dt}, substeps={substeps}, speed_bound={speed_bound}); expected duration >= dt, substeps >= 1, speed_bound > 0"
        )),
        other => core_err("simulate", other),
    })?;
    let steps = config.steps();
    exo_sim::check_record_size_for(n, duration, dt, steps).map_err(invalid)?;

    // The reference: a built-in trajectory, or per-step samples (q, qd, qdd), each (steps, n).
    let traj = if let Ok(t) = reference.cast::<PyTrajectory>() {
        t.get().copy_for("reference", n)?
    } else {
        let (q, qd, qdd): (Obj<'py>, Obj<'py>, Obj<'py>) = reference.extract().map_err(|_| {
            invalid(format!(
                "reference: expected an exo trajectory or a tuple of three (steps, {n}) arrays (q, qd, qdd)"
            ))
        })?;
        let (a, b, c) = (
            array("reference q", &q, &[steps, n])?,
            array("reference qd", &qd, &[steps, n])?,
            array("reference qdd", &qdd, &[steps, n])?,
        );
        any::samples(n, steps, dt, [&a, &b, &c]).map_err(|e| any_err("reference", e))?
    };

    let mut disturbance_error = None;
    let built =
        |spec: &DisturbanceSpec| any::disturbance_for_joints(spec, n).map_err(|e| any_err("disturbance", e));
    let dist = if let Ok(name) = disturbance.extract::<String>() {
        match name.as_str() {
            "paper" => built(&DisturbanceSpec::Paper)?,
            "none" => built(&DisturbanceSpec::None)?,
            other => {
                return Err(invalid(format!(
                    "disturbance: expected 'paper', 'none', None or a callable f(t, q, qd) -> ({n},), got {other:?}"
                )))
            }
        }
    } else if let Ok(m) = disturbance.cast::<crate::disturbance::PyDisturbanceModel>() {
        m.get().copy_for("disturbance", n)?
    } else if disturbance.is_none() {
        built(&DisturbanceSpec::None)?
    } else if disturbance.is_callable() {
        let (callback, slot) = PyCallback::new(disturbance);
        disturbance_error = Some(slot);
        any::custom_disturbance(callback, n).map_err(|e| any_err("disturbance", e))?
    } else {
        return Err(invalid(format!(
            "disturbance: expected 'paper', 'none', None, an exo disturbance or a callable f(t, q, qd) -> ({n},), got {}",
            crate::convert::describe(disturbance)
        )));
    };
    crate::convert::finite("disturbance_scale", disturbance_scale)?;

    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    traj.sample(0.0, &mut q, &mut qd, &mut qdd).map_err(|e| any_err("reference", e))?;
    let initial_q = if run.q0.is_none(py) { q } else { values("q0", run.q0.bind(py), n)? };
    let initial_qd = if run.qd0.is_none(py) { qd } else { values("qd0", run.qd0.bind(py), n)? };

    let builtin = controller.cast::<PyController>().ok();
    let mut controller_error = None;
    let ctrl = match &builtin {
        Some(c) => {
            let c = c.borrow();
            let c = c.c();
            if c.joints() != n {
                return Err(mismatch("controller", "a controller", c.joints(), n));
            }
            c.boxed_clone().map_err(|e| any_err("controller", e))?
        }
        None => {
            if !(controller.hasattr("step")? && controller.hasattr("reset")?) {
                return Err(invalid(format!(
                    "controller: expected an exo controller or an object with step(t, q, qd, q_ref, qd_ref, qdd_ref, dt) and reset(), got {}",
                    crate::convert::describe(controller)
                )));
            }
            let (callback, slot) = PyCallback::new(controller);
            controller_error = Some(slot);
            any::custom_controller(callback, n).map_err(|e| any_err("controller", e))?
        }
    };
    let spec = RunSpec {
        plant: plant.arm.clone(),
        controller: ctrl,
        disturbance: dist,
        disturbance_scale,
        reference: traj,
        initial_q,
        initial_qd,
        config,
        hardware: crate::hardware::parse_hardware(Some(run.hardware.bind(py)), n)?,
        seed,
    };
    Ok(Parsed { spec, builtin: builtin.cloned(), controller_error, disturbance_error })
}

/// The dict `simulate` returns for the run output `out` (control period `dt`): raises a Python
/// callback's exception (`errors`: the controller's, then the disturbance's slot), and gives
/// `builtin` (the controller object of the run) the controller's final state.
pub fn result_dict<'py>(
    py: Python<'py>,
    out: RunParts,
    builtin: Option<&Bound<'py, PyController>>,
    [controller_error, disturbance_error]: [Option<&ErrorSlot>; 2],
    dt: f64,
) -> PyResult<Bound<'py, PyDict>> {
    // A Python callback's exception is the real cause: raise it.
    if let Some(e) = take_error(controller_error) {
        return Err(e);
    }
    let RunParts { steps, status, final_q, final_qd, t, columns, limit_violations, controller, .. } = out;
    if let Some(c) = builtin {
        // The controller keeps its final state (weights, observer), as after stepping it by hand.
        *c.borrow_mut().m() = controller;
    }
    if let Some(e) = take_error(disturbance_error) {
        return Err(e);
    }
    let n = final_q.len();
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_vec(py, t))?;
    for (field, values) in columns {
        let arr = PyArray1::from_vec(py, values);
        match field.shape {
            FieldShape::PerJoint => d.set_item(field.name, arr.reshape([steps, n])?)?,
            FieldShape::Scalar => d.set_item(field.name, arr)?,
        }
    }
    let StatusInfo { status, at, reason } = status;
    d.set_item("status", status)?;
    d.set_item("diverged_at", at)?;
    d.set_item("reason", reason)?;
    d.set_item("final_q", PyArray1::from_vec(py, final_q))?;
    d.set_item("final_qd", PyArray1::from_vec(py, final_qd))?;
    d.set_item("steps", steps)?;
    d.set_item("dt", dt)?;
    d.set_item("limit_violations", crate::plant_limits::violations_list(py, &limit_violations)?)?;
    Ok(d)
}
