//! `exo._core.simulate_coupled`: the coupled plant (the device alone, the subject's arm and
//! three cuffs; `docs/coupled.md`) in the closed loop, and the constants of its model.
//! Conversion only: the model is exo-core's (`coupled_arm`), the run exo-sim's (`run_coupled`).
//! The values arrive checked by `python/exo/coupled.py`; exo-core checks them again and its
//! refusals become `exo.ValidationError` / `exo.ModelError` naming the argument.

use exo_core::{
    coupled_arm, coupled_state, default_cuffs, CoupledPlant, Misalignment, PassiveJoint, SimConfig, State,
    Vector3, ARM_CUFFS, CUFF_DAMPING, CUFF_FRACTIONS, CUFF_ROTATIONAL_DAMPING, CUFF_ROTATIONAL_STIFFNESS,
    CUFF_STIFFNESS, HUMAN_ARM_JOINTS, HUMAN_ARM_JOINT_NAMES, HUMAN_ARM_RANGES, MAX_CUFF_SUBSTEPS,
};
use exo_sim::{
    describe_status, AnyController, CoupledRunSpec, DisturbanceModel, DisturbanceSource, FieldShape,
    ReferenceSource, StatusInfo,
};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arm::PyArmModel;
use crate::callback::{take_error, ErrorSlot, PyCallback};
use crate::controller::PyController;
use crate::convert::{values, Obj};
use crate::disturbance::PyDisturbanceModel;
use crate::errors::{any_err, core_err, invalid, mismatch};
use crate::trajectory::PyTrajectory;

/// Joints of the default device (the coupled plant's device is the default arm alone).
const DEVICE_JOINTS: usize = exo_core::ARM_JOINTS;

/// A part built at run time (exo-sim's `any`) in its typed form (the coupled run is typed: the
/// device's `DEVICE_JOINTS` joints, the human arm's `HUMAN_ARM_JOINTS`); `arg` names it.
fn typed<T: 'static>(part: Box<dyn std::any::Any>, arg: &str) -> PyResult<T> {
    part.downcast::<T>()
        .map(|b| *b)
        .map_err(|_| invalid(format!("{arg}: expected a part for the coupled plant's joints")))
}

/// A per-joint argument of the device as a vector (`name` in the messages).
fn device_vector(name: &str, obj: &Obj<'_>) -> PyResult<exo_core::SVector<f64, DEVICE_JOINTS>> {
    Ok(exo_core::SVector::from_column_slice(&values(name, obj, DEVICE_JOINTS)?))
}

/// The cuffs of the default pair, in order: on the upper arm, the forearm and the hand.
pub const CUFF_NAMES: [&str; ARM_CUFFS] = ["upper_arm", "forearm", "hand"];

/// One cuff's parameters as `exo.Cuff` passes them: stiffness (N/m), damping (N·s/m),
/// rotational stiffness (N·m/rad), rotational damping (N·m·s/rad), each per axis of the cuff
/// frame (x, y, z), and the force limit (N, None: none).
type CuffArgs = ([f64; 3], [f64; 3], [f64; 3], [f64; 3], Option<f64>);

/// The coupled plant of a subject of `height` (m) and `mass` (kg) with `misalignment` and the
/// three cuffs' parameters `cuffs` (at their default places, `CUFF_FRACTIONS`).
fn plant(
    height: f64,
    mass: f64,
    misalignment: &Misalignment<f64>,
    cuffs: &[CuffArgs; ARM_CUFFS],
) -> PyResult<CoupledPlant<f64, DEVICE_JOINTS, HUMAN_ARM_JOINTS, ARM_CUFFS>> {
    let context = "CoupledPlant";
    // The default pair (its builders check height, mass and misalignment), then the cuffs' own
    // parameters in place of the defaults.
    let pair = coupled_arm(height, mass, misalignment, 1.0, 1.0).map_err(|e| core_err(context, e))?;
    let v = |a: [f64; 3]| Vector3::from(a);
    let mut built = default_cuffs(height).map_err(|e| core_err(context, e))?;
    for (c, (k, d, kr, dr, limit)) in built.iter_mut().zip(cuffs.iter()) {
        c.stiffness = v(*k);
        c.damping = v(*d);
        c.rotational_stiffness = v(*kr);
        c.rotational_damping = v(*dr);
        c.force_limit = *limit;
    }
    CoupledPlant::new(*pair.device(), *pair.human(), built).map_err(|e| core_err(context, e))
}

/// The patient on the human joints: "passive" (a relaxed patient's joint stiffness and damping
/// scaled to the human arm), "paper" (eqs. (73)–(74) on the joints the device drives), "none" /
/// None, a built-in `exo._core.Disturbance` of the human arm's 7 joints (e.g. a voluntary
/// patient on `human_arm_model`, `exo.coupled.voluntary_patient`), or a callable
/// `f(t, q_h, qd_h) -> (7,)`.
fn patient(
    obj: &Obj<'_>,
    human: &exo_core::Chain<f64, HUMAN_ARM_JOINTS>,
    error: &mut Option<ErrorSlot>,
) -> PyResult<DisturbanceSource<HUMAN_ARM_JOINTS>> {
    let expected = "expected 'passive', 'paper', 'none', None, an exo disturbance of the human arm's 7 joints or a callable f(t, q_h, qd_h) -> (7,)";
    if obj.is_none() {
        return Ok(DisturbanceSource::Model(DisturbanceModel::None));
    }
    if let Ok(m) = obj.cast::<PyDisturbanceModel>() {
        return typed(m.get().copy_for("patient", HUMAN_ARM_JOINTS)?.into_any(), "patient");
    }
    if let Ok(name) = obj.extract::<String>() {
        return match name.as_str() {
            "passive" => Ok(DisturbanceSource::Model(DisturbanceModel::Passive(
                PassiveJoint::for_arm(human).map_err(|e| core_err("patient", e))?,
            ))),
            "paper" => Ok(DisturbanceSource::Model(exo_sim::paper_patient())),
            "none" => Ok(DisturbanceSource::Model(DisturbanceModel::None)),
            other => Err(invalid(format!("patient: {expected}, got {other:?}"))),
        };
    }
    if obj.is_callable() {
        let (callback, slot) = PyCallback::new(obj);
        *error = Some(slot);
        let part = exo_sim::any::custom_disturbance(callback, HUMAN_ARM_JOINTS)
            .map_err(|e| any_err("patient", e))?;
        return typed(part.into_any(), "patient");
    }
    Err(invalid(format!("patient: {expected}, got {}", crate::convert::describe(obj))))
}

/// One coupled run parsed: the spec, the built-in controller it copied (to hand its final
/// state back), and the slots of the Python callbacks' exceptions.
struct Parsed {
    spec: CoupledRunSpec<DEVICE_JOINTS, HUMAN_ARM_JOINTS, ARM_CUFFS>,
    builtin: Option<Py<PyController>>,
    controller_error: Option<ErrorSlot>,
    patient_error: Option<ErrorSlot>,
}

/// The arguments of one coupled run (see [`simulate_coupled`]).
struct Args<'py> {
    height: f64,
    mass: f64,
    offsets: [[f64; 3]; 3],
    tilts: [[f64; 3]; 3],
    cuffs: [CuffArgs; ARM_CUFFS],
    controller: Obj<'py>,
    reference: PyRef<'py, PyTrajectory>,
    patient: Obj<'py>,
    patient_scale: f64,
    config: SimConfig<f64>,
    q0: Option<Obj<'py>>,
    qd0: Option<Obj<'py>>,
}

/// Checks `a` and builds its run.
fn parse(a: Args<'_>) -> PyResult<Parsed> {
    let misalignment =
        Misalignment { offset: a.offsets.map(Vector3::from), tilt: a.tilts.map(Vector3::from) };
    let plant = plant(a.height, a.mass, &misalignment, &a.cuffs)?;
    let config = a.config;
    config.validate().map_err(|e| core_err("simulate", e))?;
    exo_sim::check_record_size::<DEVICE_JOINTS>(config.duration, config.dt, config.steps())
        .map_err(invalid)?;
    let traj: ReferenceSource<DEVICE_JOINTS> =
        typed(a.reference.copy_for("reference", DEVICE_JOINTS)?.into_any(), "reference")?;
    let r0 = exo_core::Trajectory::sample(&traj, 0.0);
    let device = State {
        q: a.q0.map_or(Ok(r0.q), |q| device_vector("q0", &q))?,
        qd: a.qd0.map_or(Ok(r0.qd), |q| device_vector("qd0", &q))?,
    };
    let controller = a.controller;
    let builtin = controller.cast::<PyController>().ok().map(|c| c.clone().unbind());
    let (mut controller_error, mut patient_error) = (None, None);
    let ctrl: AnyController<DEVICE_JOINTS> = match controller.cast::<PyController>() {
        Ok(c) => {
            let c = c.borrow();
            let c = c.c();
            if c.joints() != DEVICE_JOINTS {
                return Err(mismatch("controller", "a controller", c.joints(), DEVICE_JOINTS));
            }
            typed(c.boxed_clone().map_err(|e| any_err("controller", e))?.into_any(), "controller")?
        }
        Err(_) if controller.hasattr("step")? && controller.hasattr("reset")? => {
            let (callback, slot) = PyCallback::new(&controller);
            controller_error = Some(slot);
            let part = exo_sim::any::custom_controller(callback, DEVICE_JOINTS).map_err(|e| any_err("controller", e))?;
            typed(part.into_any(), "controller")?
        }
        Err(_) => {
            return Err(invalid(format!(
                "controller: expected an exo controller of the device's {DEVICE_JOINTS} joints or an object with step(t, q, qd, q_ref, qd_ref, qdd_ref, dt) and reset(), got {}",
                crate::convert::describe(&controller)
            )))
        }
    };
    let patient = match self::patient(&a.patient, plant.human(), &mut patient_error)? {
        DisturbanceSource::Model(m) if a.patient_scale != 1.0 => {
            DisturbanceSource::Model(DisturbanceModel::Scaled(Box::new(m), a.patient_scale))
        }
        other => other,
    };
    let spec = CoupledRunSpec {
        plant,
        controller: ctrl,
        patient,
        reference: traj,
        initial: coupled_state(&device),
        config,
    };
    Ok(Parsed { spec, builtin, controller_error, patient_error })
}

/// The result dict of one coupled run: the device's `STEP_FIELDS` columns, the human arm's and
/// the cuffs' arrays and the status.
fn output_dict<'py>(
    py: Python<'py>,
    out: exo_sim::CoupledRunOutput<DEVICE_JOINTS, HUMAN_ARM_JOINTS, ARM_CUFFS>,
    dt: f64,
) -> PyResult<(Bound<'py, PyDict>, AnyController<DEVICE_JOINTS>)> {
    let exo_sim::CoupledRunOutput { outcome, record, coupled, controller: ctrl, .. } = out;
    let steps = record.steps();
    let d = PyDict::new(py);
    let (t, columns) = record.into_columns();
    d.set_item("t", PyArray1::from_vec(py, t))?;
    for (field, values) in columns {
        let arr = PyArray1::from_vec(py, values);
        match field.shape {
            FieldShape::PerJoint => d.set_item(field.name, arr.reshape([steps, DEVICE_JOINTS])?)?,
            FieldShape::Scalar => d.set_item(field.name, arr)?,
        }
    }
    let rows = |v: &[[f64; HUMAN_ARM_JOINTS]]| v.iter().take(steps).flatten().copied().collect::<Vec<f64>>();
    let wrench = |v: &[[[f64; 3]; ARM_CUFFS]]| {
        v.iter().take(steps).flat_map(|r| r.iter().flatten().copied()).collect::<Vec<f64>>()
    };
    let per_joint = |v: Vec<f64>| PyArray1::from_vec(py, v).reshape([steps, HUMAN_ARM_JOINTS]);
    let per_cuff = |v: Vec<f64>| PyArray1::from_vec(py, v).reshape([steps, ARM_CUFFS, 3]);
    d.set_item("human_q", per_joint(rows(&coupled.human_q))?)?;
    d.set_item("human_qd", per_joint(rows(&coupled.human_qd))?)?;
    d.set_item("patient_torque", per_joint(rows(&coupled.patient_torque))?)?;
    d.set_item("cuff_force", per_cuff(wrench(&coupled.cuff_force))?)?;
    d.set_item("cuff_torque", per_cuff(wrench(&coupled.cuff_torque))?)?;
    d.set_item("cuff_deflection", per_cuff(wrench(&coupled.cuff_deflection))?)?;
    let sub: Vec<u64> = coupled.substeps.iter().take(steps).map(|&n| n as u64).collect();
    d.set_item("substeps", PyArray1::from_vec(py, sub))?;
    let StatusInfo { status, at, reason } = describe_status(&outcome.status, exo_sim::controller_reason);
    d.set_item("status", status)?;
    d.set_item("diverged_at", at)?;
    d.set_item("reason", reason)?;
    let vector = |v: &[f64]| PyArray1::from_slice(py, v);
    d.set_item("final_q", vector(outcome.final_state.device.q.as_slice()))?;
    d.set_item("final_qd", vector(outcome.final_state.device.qd.as_slice()))?;
    d.set_item("final_human_q", vector(outcome.final_state.human.q.as_slice()))?;
    d.set_item("steps", steps)?;
    d.set_item("dt", dt)?;
    Ok((d, ctrl))
}

/// Runs the closed loop on the coupled plant: `controller` (an exo controller of the device's
/// 4 joints, or an object with `step`/`reset`) on the device, `patient` on the human arm;
/// `patient_scale` multiplies a built-in patient (a callable is scaled by the caller); the device starts at `q0`/`qd0` (default: the reference at t = 0), the human arm in the
/// posture the device implies. `offsets`/`tilts`: the shoulder's, elbow's and wrist's (m,
/// rad). Returns the device's `STEP_FIELDS` columns, the human arm's and the cuffs' arrays
/// and the status.
#[pyfunction]
#[pyo3(signature = (*, height, mass, offsets, tilts, cuffs, controller, reference, patient, patient_scale, duration, dt, substeps, speed_bound, q0=None, qd0=None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_coupled<'py>(
    py: Python<'py>,
    height: f64,
    mass: f64,
    offsets: [[f64; 3]; 3],
    tilts: [[f64; 3]; 3],
    cuffs: [CuffArgs; ARM_CUFFS],
    controller: Obj<'py>,
    reference: PyRef<'py, PyTrajectory>,
    patient: Obj<'py>,
    patient_scale: f64,
    duration: f64,
    dt: f64,
    substeps: usize,
    speed_bound: f64,
    q0: Option<Obj<'py>>,
    qd0: Option<Obj<'py>>,
) -> PyResult<Bound<'py, PyDict>> {
    let config = SimConfig { dt, substeps, speed_bound, duration, ..SimConfig::default() };
    let args = Args {
        height,
        mass,
        offsets,
        tilts,
        cuffs,
        controller,
        reference,
        patient,
        patient_scale,
        config,
        q0,
        qd0,
    };
    let Parsed { spec, builtin, controller_error, patient_error } = parse(args)?;
    let gil = spec.needs_gil();
    let go = move || crate::guard::guard("simulate", || exo_sim::run_coupled(spec));
    let out = if gil { go() } else { py.detach(go) }?.map_err(|e| core_err("simulate", e))?;

    // A Python callback's exception is the real cause: raise it.
    if let Some(e) = take_error(controller_error.as_ref()) {
        return Err(e);
    }
    if let Some(e) = take_error(patient_error.as_ref()) {
        return Err(e);
    }
    let (d, ctrl) = output_dict(py, out, dt)?;
    if let (Some(c), AnyController::Builtin(inner)) = (&builtin, ctrl) {
        // The controller keeps its final state, as after `exo.simulate`.
        *c.bind(py).borrow_mut().m() = Box::new(AnyController::Builtin(inner));
    }
    Ok(d)
}

/// The value of `key` in the run dict `d` (an error names the run's key when missing).
fn item<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Obj<'py>> {
    d.get_item(key)?.ok_or_else(|| invalid(format!("{key}: a coupled run needs it, got none")))
}

/// `item` or None when missing or None.
fn optional<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<Obj<'py>>> {
    Ok(d.get_item(key)?.filter(|v| !v.is_none()))
}

/// Runs every coupled run of `runs` (each a dict of [`simulate_coupled`]'s keyword arguments,
/// with built-in controllers and patients only) on `workers` threads (None: one per core) of
/// exo-sim's batch pool (`run_coupled_batch`), without the GIL; the result dicts in order. A bad
/// run raises naming its index (`configs[i]: …`).
#[pyfunction]
#[pyo3(signature = (runs, workers=None))]
pub fn simulate_coupled_batch<'py>(
    py: Python<'py>,
    runs: Vec<Bound<'py, PyDict>>,
    workers: Option<usize>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    if workers == Some(0) {
        return Err(invalid("workers: expected None or an integer >= 1, got 0"));
    }
    let mut specs = Vec::with_capacity(runs.len());
    let mut dts = Vec::with_capacity(runs.len());
    for (i, d) in runs.iter().enumerate() {
        let parsed = (|| -> PyResult<Parsed> {
            let f = |key: &str| -> PyResult<f64> {
                item(d, key)?.extract::<f64>().map_err(|_| invalid(format!("{key}: expected a number")))
            };
            let config = SimConfig {
                dt: f("dt")?,
                substeps: item(d, "substeps")?.extract::<usize>()?,
                speed_bound: f("speed_bound")?,
                duration: f("duration")?,
                ..SimConfig::default()
            };
            let reference = item(d, "reference")?;
            let reference = reference
                .cast::<PyTrajectory>()
                .map_err(|_| invalid("reference: expected an exo.trajectory trajectory"))?
                .borrow();
            let args = Args {
                height: f("height")?,
                mass: f("mass")?,
                offsets: item(d, "offsets")?.extract()?,
                tilts: item(d, "tilts")?.extract()?,
                cuffs: item(d, "cuffs")?.extract()?,
                controller: item(d, "controller")?,
                reference,
                patient: item(d, "patient")?,
                patient_scale: f("patient_scale")?,
                config,
                q0: optional(d, "q0")?,
                qd0: optional(d, "qd0")?,
            };
            let p = parse(args)?;
            if p.spec.needs_gil() {
                return Err(invalid(
                    "controller and disturbance: expected built-in ones (a Python callback cannot run in a batch)",
                ));
            }
            Ok(p)
        })();
        let p = parsed.map_err(|e| crate::batch::at_index(py, i, e))?;
        dts.push(p.spec.config.dt);
        specs.push(p.spec);
    }
    let sizes: Vec<(usize, usize)> = specs.iter().map(|s| (DEVICE_JOINTS, s.config.steps())).collect();
    exo_sim::check_batch_record_size_for(&sizes).map_err(invalid)?;
    let outs = py
        .detach(move || crate::guard::guard("simulate_batch", || exo_sim::run_coupled_batch(specs, workers)))?
        .map_err(|e| invalid(format!("{e}")))?;
    outs.into_iter()
        .zip(dts)
        .enumerate()
        .map(|(i, (out, dt))| {
            let out = out.map_err(|e| core_err(&format!("configs[{i}]"), e))?;
            Ok(output_dict(py, out, dt)?.0)
        })
        .collect()
}

/// The human arm of the coupled plant alone (exo-core `human_arm`: 7 joints, no friction) for a
/// subject of `height` (m) and `mass` (kg) with the shoulder's, elbow's and wrist's `offsets`
/// (m) and `tilts` (rad), as an `exo._core.ArmModel`: its dynamics, and the limb of a patient
/// on the human joints.
#[pyfunction]
#[pyo3(signature = (*, height, mass, offsets, tilts))]
fn human_arm_model(
    height: f64,
    mass: f64,
    offsets: [[f64; 3]; 3],
    tilts: [[f64; 3]; 3],
) -> PyResult<PyArmModel> {
    let misalignment = Misalignment { offset: offsets.map(Vector3::from), tilt: tilts.map(Vector3::from) };
    let chain = exo_core::human_arm(height, mass, &misalignment).map_err(|e| core_err("HumanArm", e))?;
    Ok(PyArmModel {
        arm: Box::new(chain),
        names: HUMAN_ARM_JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
    })
}

/// Adds the coupled plant's function and constants to the module `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_coupled, m)?)?;
    m.add_function(wrap_pyfunction!(human_arm_model, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_coupled_batch, m)?)?;
    m.add("HUMAN_ARM_JOINT_NAMES", HUMAN_ARM_JOINT_NAMES.to_vec())?;
    m.add("HUMAN_ARM_RANGES", HUMAN_ARM_RANGES.to_vec())?;
    m.add("HUMAN_OF_DEVICE", exo_sim::HUMAN_OF_DEVICE.to_vec())?;
    m.add("CUFF_NAMES", CUFF_NAMES.to_vec())?;
    m.add("CUFF_FRACTIONS", CUFF_FRACTIONS.to_vec())?;
    m.add("CUFF_STIFFNESS", CUFF_STIFFNESS.to_vec())?;
    m.add("CUFF_ROTATIONAL_STIFFNESS", CUFF_ROTATIONAL_STIFFNESS.to_vec())?;
    m.add("CUFF_DAMPING", CUFF_DAMPING)?;
    m.add("CUFF_ROTATIONAL_DAMPING", CUFF_ROTATIONAL_DAMPING)?;
    m.add("MAX_CUFF_SUBSTEPS", MAX_CUFF_SUBSTEPS)?;
    Ok(())
}
