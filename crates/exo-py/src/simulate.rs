//! `exo._core.simulate`: the closed loop run in Rust, without the GIL when the controller,
//! the reference and the disturbance are all built in.

use exo_core::{
    Divergence, Error, NoDisturbance, PaperDisturbance, Reference, SVector, SimConfig, State, Status,
    Trajectory,
};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arm::{PyArmModel, JOINTS};
use crate::controller::{Internals, PyCallbackController, PyController};
use crate::convert::{array, to_py1, vector};
use crate::errors::{core_err, gain_name, invalid};
use crate::mcap::{PyMcapRecorder, Step};
use crate::run::{run_with, Ctrl, Dist, PyDisturbance, RunSpec, Traj};
use crate::trajectory::{PyTrajectory, Samples};

type V = SVector<f64, JOINTS>;

fn divergence_reason(reason: &Divergence<f64>) -> String {
    match reason {
        Divergence::NonFiniteState => "the plant state became non-finite".into(),
        Divergence::SpeedBound { joint, speed } => {
            format!("joint {joint} speed {speed:.3e} rad/s exceeded the speed bound")
        }
        Divergence::Dynamics(Error::SingularMassMatrix) => {
            "the mass matrix lost positive definiteness".into()
        }
        Divergence::Dynamics(e) => format!("the plant dynamics failed: {e}"),
    }
}

fn controller_reason(e: &Error) -> String {
    match e {
        Error::InvalidGain { gain, joint } => format!("invalid gain {} (joint {joint})", gain_name(*gain)),
        other => format!("{other}"),
    }
}

/// The status of a run as exo.simulate names it: (status, time of the end, reason).
fn status_of(status: &Status<f64>) -> (&'static str, Option<f64>, Option<String>) {
    match *status {
        Status::Completed => ("ok", None, None),
        Status::Diverged { t, reason } => ("diverged", Some(t), Some(divergence_reason(&reason))),
        Status::ControllerError { t, error } => {
            ("controller_error", Some(t), Some(controller_reason(&error)))
        }
        Status::Stopped => ("stopped", None, None),
    }
}

/// Runs one closed-loop simulation; see `exo.simulate` for the meaning of each argument.
#[pyfunction]
#[pyo3(signature = (plant, controller, reference, duration, dt, substeps, speed_bound, disturbance, disturbance_scale, q0=None, qd0=None, record=None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    plant: PyRef<'py, PyArmModel>,
    controller: &Bound<'py, PyAny>,
    reference: &Bound<'py, PyAny>,
    duration: f64,
    dt: f64,
    substeps: usize,
    speed_bound: f64,
    disturbance: &Bound<'py, PyAny>,
    disturbance_scale: f64,
    q0: Option<&Bound<'py, PyAny>>,
    qd0: Option<&Bound<'py, PyAny>>,
    record: Option<&Bound<'py, PyMcapRecorder>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (spec, builtin) = parse_run(
        &plant,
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
    )?;
    // A recorder streams every step (taken out of its Python object: it is finished here).
    let mut recorder = match record {
        Some(r) => Some(r.borrow_mut().take("record")?),
        None => None,
    };
    let mut write_error = None;
    let mut go = |spec: RunSpec| {
        run_with(spec, |s, i| match recorder.as_mut().map(|r| r.write_step(&Step::from_sample(s, i))) {
            Some(Err(e)) => {
                write_error = Some(e);
                false
            }
            _ => true,
        })
    };
    let result = if spec.needs_gil() { go(spec) } else { py.detach(|| go(spec)) };
    let out = match result {
        Ok(out) => out,
        Err(e) => {
            if let Some(mut r) = recorder.take() {
                let _ = r.finish(Some(("error", Some(&format!("{e}")), None)));
            }
            return Err(core_err("simulate", e));
        }
    };
    if let Some(mut r) = recorder.take() {
        let (status, at, reason) = status_of(&out.outcome.status);
        let py_reason = match (&out.ctrl, &out.dist) {
            (Ctrl::Py(c), _) if c.error.is_some() => c.error.as_ref().map(|e| format!("controller: {e}")),
            (_, Dist::Py(d)) if d.error.is_some() => d.error.as_ref().map(|e| format!("disturbance: {e}")),
            _ => None,
        };
        let reason = match (&write_error, py_reason) {
            (Some(e), _) => Some(format!("recording failed: {e}")),
            (None, Some(p)) => Some(p),
            (None, None) => reason,
        };
        let finished = r.finish(Some((status, reason.as_deref(), at)));
        if let Some(e) = write_error.take().or(finished.err()) {
            return Err(pyo3::exceptions::PyOSError::new_err(format!("record: {e}")));
        }
    }

    result_dict(py, out, builtin.as_ref(), dt)
}

/// Parses the arguments of one run (as `simulate` takes them) into a [`RunSpec`], and the
/// built-in controller object, if any, that is to receive the controller's final state.
#[allow(clippy::too_many_arguments)]
pub fn parse_run<'py>(
    plant: &PyArmModel,
    controller: &Bound<'py, PyAny>,
    reference: &Bound<'py, PyAny>,
    duration: f64,
    dt: f64,
    substeps: usize,
    speed_bound: f64,
    disturbance: &Bound<'py, PyAny>,
    disturbance_scale: f64,
    q0: Option<&Bound<'py, PyAny>>,
    qd0: Option<&Bound<'py, PyAny>>,
) -> PyResult<(RunSpec, Option<Bound<'py, PyController>>)> {
    let config = SimConfig { dt, substeps, speed_bound, duration, ..Default::default() };
    config.validate().map_err(|e| match e {
        Error::InvalidTimeStep => invalid(format!("dt: expected a finite number > 0 s, got {dt}")),
        Error::InvalidSetting { setting } => invalid(format!(
            "{setting:?}: invalid simulation setting (duration={duration}, dt={dt}, substeps={substeps}, speed_bound={speed_bound}); expected duration >= dt, substeps >= 1, speed_bound > 0"
        )),
        other => core_err("simulate", other),
    })?;
    let n = config.steps();

    // The reference: a built-in trajectory, or per-step samples (q, qd, qdd), each (n, 4).
    let traj = if let Ok(t) = reference.cast::<PyTrajectory>() {
        Traj::Builtin(t.get().inner.clone())
    } else {
        let (q, qd, qdd): (Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>) = reference.extract().map_err(|_| {
            invalid("reference: expected an exo trajectory or a tuple of three (steps, 4) arrays (q, qd, qdd)")
        })?;
        let (a, b, c) = (
            array("reference q", &q, &[n, JOINTS])?,
            array("reference qd", &qd, &[n, JOINTS])?,
            array("reference qdd", &qdd, &[n, JOINTS])?,
        );
        let row = |v: &[f64], k: usize| V::from_fn(|i, _| v.get(k * JOINTS + i).copied().unwrap_or(0.0));
        let refs = (0..n).map(|k| Reference { q: row(&a, k), qd: row(&b, k), qdd: row(&c, k) }).collect();
        Traj::Samples(Samples { refs, dt })
    };

    let dist = if let Ok(name) = disturbance.extract::<String>() {
        match name.as_str() {
            "paper" => Dist::Paper(PaperDisturbance),
            "none" => Dist::None(NoDisturbance),
            other => {
                return Err(invalid(format!(
                    "disturbance: expected 'paper', 'none', None or a callable f(t, q, qd) -> (4,), got {other:?}"
                )))
            }
        }
    } else if let Ok(m) = disturbance.cast::<crate::disturbance::PyDisturbanceModel>() {
        Dist::Model(m.get().inner.clone())
    } else if disturbance.is_none() {
        Dist::None(NoDisturbance)
    } else if disturbance.is_callable() {
        Dist::Py(PyDisturbance { f: disturbance.clone().unbind(), error: None })
    } else {
        return Err(invalid(format!(
            "disturbance: expected 'paper', 'none', None, an exo disturbance or a callable f(t, q, qd) -> (4,), got {}",
            crate::convert::describe(disturbance)
        )));
    };
    if !disturbance_scale.is_finite() {
        return Err(invalid(format!("disturbance_scale: expected a finite number, got {disturbance_scale}")));
    }

    let r0 = traj.sample(0.0);
    let initial = State {
        q: match q0 {
            Some(o) if !o.is_none() => vector::<JOINTS>("q0", o)?,
            _ => r0.q,
        },
        qd: match qd0 {
            Some(o) if !o.is_none() => vector::<JOINTS>("qd0", o)?,
            _ => r0.qd,
        },
    };

    let builtin = controller.cast::<PyController>().ok();
    let ctrl = match &builtin {
        Some(c) => Ctrl::Builtin(c.borrow().inner.clone()),
        None => {
            if !(controller.hasattr("step")? && controller.hasattr("reset")?) {
                return Err(invalid(format!(
                    "controller: expected an exo controller or an object with step(t, q, qd, q_ref, qd_ref, qdd_ref, dt) and reset(), got {}",
                    crate::convert::describe(controller)
                )));
            }
            Ctrl::Py(PyCallbackController { obj: controller.clone().unbind(), error: None })
        }
    };
    let spec =
        RunSpec { plant: plant.chain, ctrl, dist, dist_scale: disturbance_scale, traj, initial, config };
    Ok((spec, builtin.cloned()))
}

/// The dict `simulate` returns for the run output `out` (control period `dt`): raises a Python
/// callback's exception, and gives `builtin` (the controller object of the run) the
/// controller's final state.
pub fn result_dict<'py>(
    py: Python<'py>,
    out: crate::run::RunOutput,
    builtin: Option<&Bound<'py, PyController>>,
    dt: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (outcome, rec) = (out.outcome, out.record);
    // A Python callback's exception is the real cause: raise it.
    if let Ctrl::Py(mut c) = out.ctrl {
        if let Some(e) = c.error.take() {
            return Err(e);
        }
    } else if let (Some(c), Ctrl::Builtin(inner)) = (builtin, out.ctrl) {
        // The controller keeps its final state (weights, observer), as after stepping it by hand.
        c.borrow_mut().inner = inner;
    }
    if let Dist::Py(mut d) = out.dist {
        if let Some(e) = d.error.take() {
            return Err(e);
        }
    }

    let steps = outcome.steps;
    let d = PyDict::new(py);
    let mat = |v: Vec<f64>| -> PyResult<Bound<'py, PyAny>> {
        Ok(PyArray1::from_vec(py, v).reshape([steps, JOINTS])?.into_any())
    };
    d.set_item("t", PyArray1::from_vec(py, rec.t))?;
    d.set_item("q", mat(rec.q)?)?;
    d.set_item("qd", mat(rec.qd)?)?;
    d.set_item("q_ref", mat(rec.q_ref)?)?;
    d.set_item("qd_ref", mat(rec.qd_ref)?)?;
    d.set_item("qdd_ref", mat(rec.qdd_ref)?)?;
    d.set_item("tau", mat(rec.tau)?)?;
    d.set_item("tau_raw", mat(rec.tau_raw)?)?;
    d.set_item("disturbance_true", mat(rec.dist)?)?;
    let internals = rec.internals;
    if internals.len() == steps && steps > 0 {
        let flat =
            |f: &dyn Fn(&Internals) -> V| internals.iter().flat_map(|i| f(i).as_slice().to_vec()).collect();
        d.set_item("disturbance_estimate", mat(flat(&|i| i.q_hat))?)?;
        d.set_item("z", mat(flat(&|i| i.z))?)?;
        d.set_item("network_output", mat(flat(&|i| i.network_output))?)?;
        d.set_item("weight_norm", PyArray1::from_vec(py, internals.iter().map(|i| i.weight_norm).collect()))?;
    }
    let (status, at, reason) = status_of(&outcome.status);
    d.set_item("status", status)?;
    d.set_item("diverged_at", at)?;
    d.set_item("reason", reason)?;
    d.set_item("final_q", to_py1(py, &outcome.final_state.q))?;
    d.set_item("final_qd", to_py1(py, &outcome.final_state.qd))?;
    d.set_item("steps", steps)?;
    d.set_item("dt", dt)?;
    Ok(d)
}
