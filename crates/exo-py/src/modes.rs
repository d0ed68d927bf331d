//! The rehabilitation modes (issue 33, docs/modes.md) in the binding: a mode as
//! `(name, {parameter: value})` (the Python mode objects of `exo.modes` give it), the device
//! model of the default arm, and the voluntary patient as an `exo._core.Disturbance`.
//! Validation is exo-sim's (`any::ModeSpec::typed`, `any::voluntary_patient`); the controller's
//! methods (`mode`, `set_mode`, `effort`) are in controller.rs.

use std::sync::Mutex;

use exo_core::{device_arm as core_device_arm, CapacitySchedule, ARM_JOINT_NAMES};
use exo_sim::any::{self, ModeSpec, MODE_NAMES};
use exo_sim::Gain;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::arm::PyArmModel;
use crate::controller::{gain, PyController};
use crate::convert::{describe, scalar, Obj};
use crate::disturbance::PyDisturbanceModel;
use crate::errors::{any_err, core_err, invalid};
use crate::trajectory::PyTrajectory;

/// The parameter `key` of a mode's dict (an error names it when missing).
fn param<'py>(mode: &str, params: &Bound<'py, PyDict>, key: &str) -> PyResult<Obj<'py>> {
    params.get_item(key)?.ok_or_else(|| invalid(format!("{key}: the {mode} mode needs it, got none")))
}

fn flag(name: &str, obj: &Obj<'_>) -> PyResult<bool> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        obj.extract()
    } else {
        Err(invalid(format!("{name}: expected True or False, got {}", describe(obj))))
    }
}

/// A mode from `(name, {parameter: value})`.
pub fn mode_spec(obj: &Obj<'_>) -> PyResult<ModeSpec> {
    let bad = || {
        invalid(format!(
            "mode: expected one of exo.Tracking(), exo.Transparent(), exo.Impedance(...), exo.AssistAsNeeded(...), got {}",
            describe(obj)
        ))
    };
    let (name, params): (String, Bound<'_, PyDict>) = obj.extract().map_err(|_| bad())?;
    let p = |key: &str| param(&name, &params, key);
    Ok(match name.as_str() {
        "tracking" => ModeSpec::Tracking,
        "transparent" => ModeSpec::Transparent {
            inertia_compensation: scalar("inertia_compensation", &p("inertia_compensation")?, "")?,
        },
        "impedance" => ModeSpec::Impedance {
            stiffness: gain("stiffness", &p("stiffness")?)?,
            damping: gain("damping", &p("damping")?)?,
            inertia_feedforward: flag("inertia_feedforward", &p("inertia_feedforward")?)?,
        },
        "assist_as_needed" => ModeSpec::AssistAsNeeded {
            forgetting: scalar("forgetting", &p("forgetting")?, "")?,
            tunnel: gain("tunnel", &p("tunnel")?)?,
            bound: gain("bound", &p("bound")?)?,
            wall: scalar("wall", &p("wall")?, "1/s")?,
        },
        _ => return Err(bad()),
    })
}

/// `spec` as `(name, {parameter: value})`, per-joint values as (n,) arrays.
pub fn mode_tuple<'py>(py: Python<'py>, spec: &ModeSpec) -> PyResult<Bound<'py, PyTuple>> {
    let d = PyDict::new(py);
    let g = |v: &Gain| -> PyResult<Obj<'py>> {
        Ok(match v {
            Gain::Scalar(x) => x.into_pyobject(py)?.into_any(),
            Gain::PerJoint(v) => PyArray1::from_slice(py, v).into_any(),
        })
    };
    match spec {
        ModeSpec::Tracking => {}
        ModeSpec::Transparent { inertia_compensation } => {
            d.set_item("inertia_compensation", inertia_compensation)?
        }
        ModeSpec::Impedance { stiffness, damping, inertia_feedforward } => {
            d.set_item("stiffness", g(stiffness)?)?;
            d.set_item("damping", g(damping)?)?;
            d.set_item("inertia_feedforward", inertia_feedforward)?;
        }
        ModeSpec::AssistAsNeeded { forgetting, tunnel, bound, wall } => {
            d.set_item("forgetting", forgetting)?;
            d.set_item("tunnel", g(tunnel)?)?;
            d.set_item("bound", g(bound)?)?;
            d.set_item("wall", wall)?;
        }
    }
    PyTuple::new(py, [spec.name().into_pyobject(py)?.into_any(), d.into_any()])
}

impl PyController {
    /// The mode of a controller with modes, as `(name, params)`, or None.
    pub fn mode_of<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyTuple>>> {
        any::mode(self.c().as_ref()).map(|m| mode_tuple(py, &m)).transpose()
    }

    /// Switches the mode bumplessly (`mode` as [`mode_spec`]).
    pub fn set_mode_to(&mut self, mode: &Obj<'_>) -> PyResult<()> {
        let spec = mode_spec(mode)?;
        let c = self.m();
        if any::mode(c.as_ref()).is_none() {
            return Err(invalid(
                "set_mode: this controller has no modes; build it with a mode, e.g. exo.RbfnnDobController(arm, mode=exo.Tracking())",
            ));
        }
        any::set_mode(c.as_mut(), &spec).map_err(|e| any_err("set_mode", e))
    }

    /// The patient-effort estimate τ̂_h of the last step (n,), N·m, or None without modes.
    pub fn effort_of<'py>(&self, py: Python<'py>) -> Option<Obj<'py>> {
        any::effort(self.c().as_ref()).map(|e| PyArray1::from_vec(py, e).into_any())
    }
}

/// The default exoskeleton alone (its links, motors and friction, no human segments) for a
/// subject of `height` m and `mass` kg: exo-core's `device_arm`.
#[pyfunction]
fn device_arm(height: f64, mass: f64) -> PyResult<PyArmModel> {
    let height = exo_sim::positive_quantity("height", "body height", height, "m").map_err(invalid)?;
    let mass = exo_sim::positive_quantity("mass", "body mass", mass, "kg").map_err(invalid)?;
    let chain = core_device_arm(height, mass).map_err(|e| core_err("device_arm", e))?;
    Ok(PyArmModel { arm: Box::new(chain), names: ARM_JOINT_NAMES.iter().map(|s| s.to_string()).collect() })
}

/// A voluntary patient (exo-core's `VoluntaryPatient`) as a disturbance; arguments as
/// `exo_sim::any::voluntary_patient`.
#[pyfunction]
#[pyo3(signature = (limb_and_device, device, intention, reaction, stiffness, damping, strength, start, end, repetitions, period))]
#[allow(clippy::too_many_arguments)]
fn voluntary_patient(
    limb_and_device: PyRef<'_, PyArmModel>,
    device: PyRef<'_, PyArmModel>,
    intention: PyRef<'_, PyTrajectory>,
    reaction: f64,
    stiffness: &Obj<'_>,
    damping: &Obj<'_>,
    strength: &Obj<'_>,
    start: f64,
    end: f64,
    repetitions: u32,
    period: f64,
) -> PyResult<PyDisturbanceModel> {
    let capacity = CapacitySchedule { start, end, repetitions, period };
    let model = any::voluntary_patient(
        limb_and_device.arm.as_ref(),
        device.arm.as_ref(),
        intention.inner.as_ref(),
        reaction,
        &gain("stiffness", stiffness)?,
        &gain("damping", damping)?,
        &gain("strength", strength)?,
        capacity,
    )
    .map_err(|e| any_err("voluntary_patient", e))?;
    Ok(PyDisturbanceModel { inner: Some(Mutex::new(model)), name: "voluntary_patient".into() })
}

/// Registers the modes' functions and constants.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(device_arm, m)?)?;
    m.add_function(wrap_pyfunction!(voluntary_patient, m)?)?;
    m.add("MODE_NAMES", MODE_NAMES.to_vec())?;
    m.add("SWITCH_RATE_LIMIT", exo_core::SWITCH_RATE_LIMIT)?;
    Ok(())
}
