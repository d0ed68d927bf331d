//! `exo._core.Disturbance`: the built-in disturbance and human-torque models (d = τ_h − F_ext
//! added to τ_c in the plant), run in Rust without the GIL.

use exo_core::{ActiveAssisted, Disturbance, PaperDisturbance, PassiveJoint, Resistive, SVector, State};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::arm::{AnyArm, PyArmModel};
use crate::convert::{axis_len, finite, to_py1, vector};
use crate::dispatch::unsupported;
use crate::errors::{core_err, invalid};
use crate::trajectory::PyTrajectory;

/// The paper's arm: its disturbance model, eqs. (73)–(74), is defined for 4 joints.
type V4 = SVector<f64, 4>;

/// A built-in disturbance model for `N` joints (exo-sim's).
pub type Model<const N: usize> = exo_sim::DisturbanceModel<N>;

any_enum!(
    /// A built-in disturbance model of any supported joint count.
    AnyModel = Model
);

/// The paper's τ_h − F_ext, eqs. (73)–(74).
pub fn paper(t: f64, s: &State<f64, 4>) -> V4 {
    PaperDisturbance.torque(t, s)
}

/// The paper's τ_h alone, eq. (73).
fn paper_interaction(_t: f64, s: &State<f64, 4>) -> V4 {
    PaperDisturbance::human_torque(s)
}

/// −F_ext alone, eq. (74).
fn paper_external(t: f64, _s: &State<f64, 4>) -> V4 {
    -PaperDisturbance::external_force(t)
}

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

    fn paper_fn(f: fn(f64, &State<f64, 4>) -> V4, name: &str) -> Self {
        Self { inner: Some(AnyModel::J4(Model::Function(f))), name: name.into() }
    }
}

#[pymethods]
impl PyDisturbanceModel {
    /// The paper's τ_h − F_ext, eqs. (73)–(74) (its 4-joint arm).
    #[staticmethod]
    pub fn paper() -> Self {
        Self::paper_fn(paper, "paper")
    }

    /// The paper's interaction torque τ_h alone, eq. (73) (its 4-joint arm).
    #[staticmethod]
    fn paper_interaction() -> Self {
        Self::paper_fn(paper_interaction, "paper_interaction")
    }

    /// The paper's external disturbance alone, −F_ext of eq. (74) (its 4-joint arm).
    #[staticmethod]
    fn paper_external() -> Self {
        Self::paper_fn(paper_external, "paper_external")
    }

    /// No disturbance (any joint count).
    #[staticmethod]
    fn none() -> Self {
        Self { inner: None, name: "none".into() }
    }

    /// τ = −K (q − rest) − B q̇: stiffness K N·m/rad, damping B N·m·s/rad (scalars or (n,), ≥ 0),
    /// rest (n,) rad.
    #[staticmethod]
    fn passive(
        stiffness: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
        rest: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let inner = with_count!(axis_len("rest", rest, 0)?, |N| {
            let k = nonneg::<N>("stiffness", stiffness)?;
            let b = nonneg::<N>("damping", damping)?;
            let p = PassiveJoint::new(k, b, vector::<N>("rest", rest)?).map_err(|e| core_err("passive", e))?;
            AnyModel::wrap::<N>(Model::Passive(p))?
        }, n => return Err(unsupported("rest", n)));
        Ok(Self { inner: Some(inner), name: "passive".into() })
    }

    /// τ(t) = fraction ∘ ID_nominal(reference at max(t − delay, 0)); fraction scalar or (n,) ≥ 0,
    /// delay s ≥ 0.
    #[staticmethod]
    fn active_assisted(
        nominal: PyRef<'_, PyArmModel>,
        reference: PyRef<'_, PyTrajectory>,
        fraction: &Bound<'_, PyAny>,
        delay: f64,
    ) -> PyResult<Self> {
        let delay = finite("delay", delay)?;
        if delay < 0.0 {
            return Err(invalid(format!("delay: expected a number >= 0 s, got {delay}")));
        }
        let inner = each!(&nominal.chain, AnyArm, |c, N| {
            let beta = nonneg::<N>("fraction", fraction)?;
            let a = ActiveAssisted::new(*c, reference.get::<N>("reference")?.clone(), beta, delay)
                .map_err(|e| core_err("active_assisted", e))?;
            AnyModel::wrap::<N>(Model::ActiveAssisted(Box::new(a)))?
        });
        Ok(Self { inner: Some(inner), name: "active_assisted".into() })
    }

    /// τ = −damping q̇ − friction tanh(q̇ / speed): damping N·m·s/rad and friction N·m (scalars or
    /// (n,), ≥ 0), speed rad/s > 0. The joint count is `n_joints`, else the arrays' length, else
    /// the default arm's.
    #[staticmethod]
    #[pyo3(signature = (damping, friction, speed, n_joints=None))]
    fn resistive(
        damping: &Bound<'_, PyAny>,
        friction: &Bound<'_, PyAny>,
        speed: f64,
        n_joints: Option<usize>,
    ) -> PyResult<Self> {
        if !(speed.is_finite() && speed > 0.0) {
            return Err(invalid(format!("speed: expected a finite number > 0 rad/s, got {speed}")));
        }
        let n = n_joints
            .or_else(|| axis_len("damping", damping, 0).ok())
            .or_else(|| axis_len("friction", friction, 0).ok())
            .unwrap_or(exo_core::ARM_JOINT_NAMES.len());
        let inner = with_count!(n, |N| {
            let b = nonneg::<N>("damping", damping)?;
            let f = nonneg::<N>("friction", friction)?;
            let r = Resistive::new(b, f, speed).map_err(|e| core_err("resistive", e))?;
            AnyModel::wrap::<N>(Model::Resistive(r))?
        }, n => return Err(unsupported("n_joints", n)));
        Ok(Self { inner: Some(inner), name: "resistive".into() })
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
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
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

/// A per-joint value ≥ 0 as given (a number or an (n,) array), checked by exo-sim.
fn nonneg<const N: usize>(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<SVector<f64, N>> {
    crate::controller::gain(name, obj)?.nonnegative::<N>(name).map_err(|e| invalid(e.to_string()))
}

/// A Python callable `f(t, q, qd) -> (n,)` used as the disturbance d = τ_h − F_ext. Its first
/// exception is kept (the run then ends on a non-finite torque) and re-raised afterwards.
pub struct PyDisturbance {
    /// The callable.
    pub f: Py<PyAny>,
    /// Its first exception.
    pub error: Option<PyErr>,
}

impl<const N: usize> exo_sim::CustomDisturbance<N> for PyDisturbance {
    fn needs_gil(&self) -> bool {
        true
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

impl<const N: usize> Disturbance<f64, N> for PyDisturbance {
    fn torque(&mut self, t: f64, s: &State<f64, N>) -> SVector<f64, N> {
        if self.error.is_some() {
            return SVector::repeat(f64::NAN);
        }
        let r = Python::attach(|py| -> PyResult<SVector<f64, N>> {
            let out = self.f.bind(py).call1((t, to_py1(py, &s.q), to_py1(py, &s.qd)))?;
            vector::<N>("disturbance(t, q, qd) return value", &out)
        });
        r.unwrap_or_else(|e| {
            self.error = Some(e);
            SVector::repeat(f64::NAN)
        })
    }
}
