//! `exo._core.Disturbance`: the built-in disturbance and human-torque models (d = τ_h − F_ext
//! added to τ_c in the plant), exo-sim's `DisturbanceModel` / `DisturbanceSpec`, run in Rust
//! without the GIL. The full docs are in python/exo/_core.pyi.

use exo_core::{Disturbance, State};
use exo_sim::DisturbanceSpec as Spec;
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::arm::{AnyArm, PyArmModel};
use crate::controller::gain;
use crate::convert::{array, axis_len, finite, to_py1, vector, Obj};
use crate::dispatch::unsupported;
use crate::errors::{build_err, invalid};
use crate::trajectory::PyTrajectory;

/// A built-in disturbance model for `N` joints (exo-sim's).
pub type Model<const N: usize> = exo_sim::DisturbanceModel<N>;

any_enum!(
    /// A built-in disturbance model of any supported joint count.
    AnyModel = Model
);

/// A built-in disturbance d(t, q, q̇) = τ_h − F_ext, N·m, added to τ_c in the plant.
#[pyclass(name = "Disturbance", module = "exo._core", frozen, skip_from_py_object)]
#[derive(Clone)]
pub struct PyDisturbanceModel {
    /// The model; None is d = 0, for any joint count.
    pub inner: Option<AnyModel>,
    /// A short description.
    pub name: String,
}

impl PyDisturbanceModel {
    /// The model for `N` joints, else an error naming `arg` and both counts.
    pub fn model<const N: usize>(&self, arg: &str) -> PyResult<Model<N>> {
        match &self.inner {
            None => Ok(Model::None),
            Some(m) => m
                .get::<N>()
                .cloned()
                .ok_or_else(|| crate::dispatch::mismatch(arg, "a disturbance", m.joints(), N)),
        }
    }

    fn named<const N: usize>(model: Model<N>, name: &str) -> PyResult<Self> {
        Ok(Self { inner: Some(AnyModel::wrap::<N>(model)?), name: name.into() })
    }

    fn built<const N: usize>(spec: Spec<N>, name: &str) -> PyResult<Self> {
        Self::named::<N>(spec.build().map_err(build_err)?, name)
    }
}

#[pymethods]
impl PyDisturbanceModel {
    /// The paper's τ_h − F_ext, eqs. (73)–(74) (its 4-joint arm).
    #[staticmethod]
    pub fn paper() -> Self {
        Self { inner: Some(AnyModel::J4(Model::paper())), name: "paper".into() }
    }

    /// The paper's interaction torque τ_h alone, eq. (73) (its 4-joint arm).
    #[staticmethod]
    fn paper_interaction() -> Self {
        Self { inner: Some(AnyModel::J4(Model::paper_interaction())), name: "paper_interaction".into() }
    }

    /// The paper's external disturbance alone, −F_ext of eq. (74) (its 4-joint arm).
    #[staticmethod]
    fn paper_external() -> Self {
        Self { inner: Some(AnyModel::J4(Model::paper_external())), name: "paper_external".into() }
    }

    /// No disturbance (any joint count).
    #[staticmethod]
    fn none() -> Self {
        Self { inner: None, name: "none".into() }
    }

    /// A relaxed patient's passive stiffness and damping.
    #[staticmethod]
    fn passive(stiffness: &Obj<'_>, damping: &Obj<'_>, rest: &Obj<'_>) -> PyResult<Self> {
        with_count!(axis_len("rest", rest, 0)?, |N| {
            let (stiffness, damping) = (gain("stiffness", stiffness)?, gain("damping", damping)?);
            Self::built::<N>(Spec::Passive { stiffness, damping, rest: vector::<N>("rest", rest)? }, "passive")
        }, n => Err(unsupported("rest", n)))
    }

    /// A delayed fraction of the nominal inverse dynamics along `reference`.
    #[staticmethod]
    fn active_assisted(
        nominal: PyRef<'_, PyArmModel>,
        reference: PyRef<'_, PyTrajectory>,
        fraction: &Obj<'_>,
        delay: f64,
    ) -> PyResult<Self> {
        each!(&nominal.chain, AnyArm, |c, N| {
            let (reference, fraction) =
                (reference.get::<N>("reference")?.clone(), gain("fraction", fraction)?);
            Self::built::<N>(
                Spec::ActiveAssisted { nominal: *c, reference, fraction, delay },
                "active_assisted",
            )
        })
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
        with_count!(n, |N| Self::built::<N>(Spec::Resistive { damping, friction, speed }, "resistive"),
            n => Err(unsupported("n_joints", n)))
    }

    /// The default patient `kind` ("passive", "resistive", "external") scaled to `arm`.
    #[staticmethod]
    fn for_arm(arm: PyRef<'_, PyArmModel>, kind: &str) -> PyResult<Self> {
        let model = exo_sim::HumanModel::from_name(kind).map_err(build_err)?;
        each!(&arm.chain, AnyArm, |c, N| {
            Self::named::<N>(Model::for_arm(c, model).map_err(build_err)?, &format!("{kind}_for_arm"))
        })
    }

    /// A periodic torque: mean (n,), cos and sin (n, 4) N·m, fundamental frequency Hz.
    #[staticmethod]
    fn fourier(mean: &Obj<'_>, cos: &Obj<'_>, sin: &Obj<'_>, frequency: f64) -> PyResult<Self> {
        const K: usize = exo_core::FOURIER_HARMONICS;
        with_count!(axis_len("mean", mean, 0)?, |N| {
            let mean = vector::<N>("mean", mean)?;
            let cos = exo_core::SMatrix::<f64, N, K>::from_row_slice(&array("cos", cos, &[N, K])?);
            let sin = exo_core::SMatrix::<f64, N, K>::from_row_slice(&array("sin", sin, &[N, K])?);
            Self::built::<N>(Spec::Fourier { mean, cos, sin, frequency }, "fourier")
        }, n => Err(unsupported("mean", n)))
    }

    /// The sum of a list of disturbances (of one joint count).
    #[staticmethod]
    fn sum(parts: Vec<PyRef<'_, PyDisturbanceModel>>) -> PyResult<Self> {
        if parts.is_empty() {
            return Err(invalid("parts: expected at least one exo disturbance, got an empty list"));
        }
        let name = parts.iter().map(|p| p.name.clone()).collect::<Vec<_>>().join(" + ");
        let inner = match parts.iter().find_map(|p| p.inner.as_ref()) {
            None => None,
            Some(first) => Some(each!(first, AnyModel, |_m, N| {
                let models = parts.iter().map(|p| p.model::<N>("parts")).collect::<PyResult<Vec<_>>>()?;
                AnyModel::wrap::<N>(Model::Sum(models))?
            })),
        };
        Ok(Self { inner, name })
    }

    /// `inner` times a finite `factor`.
    #[staticmethod]
    fn scaled(inner: PyRef<'_, PyDisturbanceModel>, factor: f64) -> PyResult<Self> {
        let k = finite("factor", factor)?;
        let model = match &inner.inner {
            None => None,
            Some(m) => {
                Some(each!(m, AnyModel, |m, N| AnyModel::wrap::<N>(Model::Scaled(Box::new(m.clone()), k))?))
            }
        };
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
        let n = self.inner.as_ref().map_or(axis_len("q", q, 0)?, AnyModel::joints);
        with_count!(n, |N| {
            let s = State { q: vector::<N>("q", q)?, qd: vector::<N>("qd", qd)? };
            Ok(to_py1(py, &self.model::<N>("q")?.torque(t, &s)))
        }, n => Err(unsupported("q", n)))
    }

    /// A short name.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }
}
