//! `exo._core.Disturbance`: the built-in disturbance and human-torque models (d = τ_h − F_ext
//! added to τ_c in the plant), exo-sim's run-time `any::Disturbance`, run in Rust without the
//! GIL. The full docs are in python/exo/_core.pyi.

use std::sync::{Mutex, MutexGuard};

use exo_sim::any::{self, DisturbanceSpec as Spec};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::arm::PyArmModel;
use crate::controller::gain;
use crate::convert::{array, axis_len, finite, values, Obj};
use crate::errors::supported;
use crate::errors::{any_err, build_err, invalid};
use crate::trajectory::PyTrajectory;

/// A built-in disturbance d(t, q, q̇) = τ_h − F_ext, N·m, added to τ_c in the plant.
#[pyclass(name = "Disturbance", module = "exo._core", frozen, skip_from_py_object)]
pub struct PyDisturbanceModel {
    /// The model (behind a lock: a disturbance is not `Sync`); None is d = 0, for any joint count.
    pub inner: Option<Mutex<Box<dyn any::Disturbance>>>,
    /// A short description.
    pub name: String,
}

impl PyDisturbanceModel {
    /// A copy of the model for a run of `n` joints, else an error naming `arg` and both counts.
    pub fn copy_for(&self, arg: &str, n: usize) -> PyResult<Box<dyn any::Disturbance>> {
        let model = match self.copied()? {
            None => any::disturbance_for_joints(&Spec::None, n).map_err(|e| any_err(arg, e))?,
            Some(m) => m,
        };
        if model.joints() != n {
            return Err(crate::errors::mismatch(arg, "a disturbance", model.joints(), n));
        }
        Ok(model)
    }

    /// The model, locked (None: d = 0).
    pub fn lock(&self) -> PyResult<Option<MutexGuard<'_, Box<dyn any::Disturbance>>>> {
        let poisoned = |_| invalid("disturbance: a previous call panicked while using it");
        self.inner.as_ref().map(|m| m.lock().map_err(poisoned)).transpose()
    }

    /// A copy of the model (None: d = 0).
    pub fn copied(&self) -> PyResult<Option<Box<dyn any::Disturbance>>> {
        self.lock()?.map(|m| m.boxed_clone().map_err(|e| any_err("disturbance", e))).transpose()
    }

    /// The joint count of the model (None: d = 0, any count).
    fn joints(&self) -> PyResult<Option<usize>> {
        Ok(self.lock()?.map(|m| m.joints()))
    }

    fn named(model: Result<Box<dyn any::Disturbance>, any::AnyError>, name: &str) -> PyResult<Self> {
        Ok(Self { inner: Some(Mutex::new(model.map_err(|e| any_err(name, e))?)), name: name.into() })
    }

    fn of(spec: &Spec, joints: usize, name: &str) -> PyResult<Self> {
        Self::named(any::disturbance_for_joints(spec, joints), name)
    }
}

#[pymethods]
impl PyDisturbanceModel {
    /// The paper's τ_h − F_ext, eqs. (73)–(74) (its 4-joint arm).
    #[staticmethod]
    pub fn paper() -> PyResult<Self> {
        Self::of(&Spec::Paper, exo_core::ARM_JOINTS, "paper")
    }

    /// The paper's interaction torque τ_h alone, eq. (73) (its 4-joint arm).
    #[staticmethod]
    fn paper_interaction() -> PyResult<Self> {
        Self::of(&Spec::PaperInteraction, exo_core::ARM_JOINTS, "paper_interaction")
    }

    /// The paper's external disturbance alone, −F_ext of eq. (74) (its 4-joint arm).
    #[staticmethod]
    fn paper_external() -> PyResult<Self> {
        Self::of(&Spec::PaperExternal, exo_core::ARM_JOINTS, "paper_external")
    }

    /// No disturbance (any joint count).
    #[staticmethod]
    fn none() -> Self {
        Self { inner: None, name: "none".into() }
    }

    /// A relaxed patient's passive stiffness and damping.
    #[staticmethod]
    fn passive(stiffness: &Obj<'_>, damping: &Obj<'_>, rest: &Obj<'_>) -> PyResult<Self> {
        let n = supported("rest", axis_len("rest", rest, 0)?)?;
        let (stiffness, damping) = (gain("stiffness", stiffness)?, gain("damping", damping)?);
        Self::of(&Spec::Passive { stiffness, damping, rest: values("rest", rest, n)? }, n, "passive")
    }

    /// A delayed fraction of the nominal inverse dynamics along `reference`.
    #[staticmethod]
    fn active_assisted(
        nominal: PyRef<'_, PyArmModel>,
        reference: PyRef<'_, PyTrajectory>,
        fraction: &Obj<'_>,
        delay: f64,
    ) -> PyResult<Self> {
        let (n, given) = (nominal.joints(), reference.inner.joints());
        if n != given {
            return Err(crate::errors::mismatch("reference", "a trajectory", given, n));
        }
        let fraction = gain("fraction", fraction)?;
        let model = any::active_assisted(nominal.arm.as_ref(), reference.inner.as_ref(), fraction, delay);
        Self::named(model, "active_assisted")
    }

    /// A torque opposing the motion (joint count: `n_joints`, else the arrays', else the default arm's).
    #[staticmethod]
    #[pyo3(signature = (damping, friction, speed, n_joints=None))]
    fn resistive(
        damping: &Obj<'_>,
        friction: &Obj<'_>,
        speed: f64,
        n_joints: Option<usize>,
    ) -> PyResult<Self> {
        let n = n_joints
            .or_else(|| axis_len("damping", damping, 0).ok())
            .or_else(|| axis_len("friction", friction, 0).ok())
            .unwrap_or(exo_core::ARM_JOINT_NAMES.len());
        let (damping, friction) = (gain("damping", damping)?, gain("friction", friction)?);
        let n = supported("n_joints", n)?;
        Self::of(&Spec::Resistive { damping, friction, speed }, n, "resistive")
    }

    /// The default patient `kind` ("passive", "resistive", "external") scaled to `arm`.
    #[staticmethod]
    fn for_arm(arm: PyRef<'_, PyArmModel>, kind: &str) -> PyResult<Self> {
        let model = exo_sim::HumanModel::from_name(kind).map_err(build_err)?;
        Self::named(any::disturbance(Spec::Patient(model), arm.arm.as_ref()), &format!("{kind}_for_arm"))
    }

    /// A periodic torque: mean (n,), cos and sin (n, 4) N·m, fundamental frequency Hz.
    #[staticmethod]
    fn fourier(mean: &Obj<'_>, cos: &Obj<'_>, sin: &Obj<'_>, frequency: f64) -> PyResult<Self> {
        const K: usize = exo_core::FOURIER_HARMONICS;
        let n = supported("mean", axis_len("mean", mean, 0)?)?;
        let mean = values("mean", mean, n)?;
        let (cos, sin) = (array("cos", cos, &[n, K])?, array("sin", sin, &[n, K])?);
        Self::of(&Spec::Fourier { mean, cos, sin, frequency }, n, "fourier")
    }

    /// The sum of a list of disturbances (of one joint count).
    #[staticmethod]
    fn sum(parts: Vec<PyRef<'_, PyDisturbanceModel>>) -> PyResult<Self> {
        if parts.is_empty() {
            return Err(invalid("parts: expected at least one exo disturbance, got an empty list"));
        }
        let name = parts.iter().map(|p| p.name.clone()).collect::<Vec<_>>().join(" + ");
        let guards = parts.iter().filter_map(|p| p.lock().transpose()).collect::<PyResult<Vec<_>>>()?;
        let models: Vec<&dyn any::Disturbance> = guards.iter().map(|g| g.as_ref()).collect();
        let Some(first) = models.first() else { return Ok(Self { inner: None, name }) };
        if let Some(other) = models.iter().find(|m| m.joints() != first.joints()) {
            return Err(crate::errors::mismatch("parts", "a disturbance", other.joints(), first.joints()));
        }
        Ok(Self { inner: Some(Mutex::new(any::sum(&models).map_err(|e| any_err("sum", e))?)), name })
    }

    /// `inner` times a finite `factor`.
    #[staticmethod]
    fn scaled(inner: PyRef<'_, PyDisturbanceModel>, factor: f64) -> PyResult<Self> {
        let k = finite("factor", factor)?;
        let model = inner
            .lock()?
            .map(|m| any::scaled(m.as_ref(), k).map_err(|e| any_err("scaled", e)))
            .transpose()?;
        let model = model.map(Mutex::new);
        Ok(Self { inner: model, name: format!("{k} × ({})", inner.name) })
    }

    /// The torque d (n,) N·m at time t s and state q (n,) rad, qd (n,) rad/s.
    fn torque<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        q: &Obj<'py>,
        qd: &Obj<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = finite("t", t)?;
        let given = axis_len("q", q, 0)?;
        // d = 0 serves any count: the given one, if supported.
        let n = self.joints()?.map_or_else(|| supported("q", given), Ok)?;
        let (q, qd) = (values("q", q, n)?, values("qd", qd, n)?);
        let mut d = vec![0.0; n];
        if let Some(mut m) = self.copied()? {
            m.torque(t, &q, &qd, &mut d).map_err(|e| any_err("torque", e))?;
        }
        Ok(PyArray1::from_vec(py, d))
    }

    /// A short name.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }
}
