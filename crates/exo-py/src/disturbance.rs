//! `exo._core.Disturbance`: the built-in disturbance and human-torque models (d = τ_h − F_ext
//! added to τ_c in the plant), run in Rust without the GIL.

use exo_core::{ActiveAssisted, Disturbance, PaperDisturbance, PassiveJoint, Resistive, SVector, State};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::arm::{PyArmModel, JOINTS};
use crate::convert::{finite, scalar_or_vector, to_py1, vector};
use crate::errors::{core_err, invalid};
use crate::trajectory::PyTrajectory;

type V = SVector<f64, JOINTS>;

/// A built-in disturbance model (exo-sim's, at the binding's joint count).
pub type Model = exo_sim::DisturbanceModel<JOINTS>;

/// The paper's τ_h − F_ext, eqs. (73)–(74).
pub fn paper(t: f64, s: &State<f64, JOINTS>) -> V {
    PaperDisturbance.torque(t, s)
}

/// The paper's τ_h alone, eq. (73).
fn paper_interaction(_t: f64, s: &State<f64, JOINTS>) -> V {
    PaperDisturbance::human_torque(s)
}

/// −F_ext alone, eq. (74).
fn paper_external(t: f64, _s: &State<f64, JOINTS>) -> V {
    -PaperDisturbance::external_force(t)
}

/// A built-in disturbance d(t, q, q̇) = τ_h − F_ext, N·m, added to τ_c in the plant.
#[pyclass(name = "Disturbance", module = "exo._core", frozen, skip_from_py_object)]
#[derive(Clone)]
pub struct PyDisturbanceModel {
    /// The model.
    pub inner: Model,
    /// A short description.
    pub name: String,
}

#[pymethods]
impl PyDisturbanceModel {
    /// The paper's τ_h − F_ext, eqs. (73)–(74).
    #[staticmethod]
    fn paper() -> Self {
        Self { inner: Model::Function(paper), name: "paper".into() }
    }

    /// The paper's interaction torque τ_h alone, eq. (73).
    #[staticmethod]
    fn paper_interaction() -> Self {
        Self { inner: Model::Function(paper_interaction), name: "paper_interaction".into() }
    }

    /// The paper's external disturbance alone, −F_ext of eq. (74).
    #[staticmethod]
    fn paper_external() -> Self {
        Self { inner: Model::Function(paper_external), name: "paper_external".into() }
    }

    /// No disturbance.
    #[staticmethod]
    fn none() -> Self {
        Self { inner: Model::None, name: "none".into() }
    }

    /// τ = −K (q − rest) − B q̇: stiffness K N·m/rad, damping B N·m·s/rad (scalars or (4,), ≥ 0),
    /// rest (4,) rad.
    #[staticmethod]
    fn passive(
        stiffness: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
        rest: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let k = nonneg::<JOINTS>("stiffness", stiffness)?;
        let b = nonneg::<JOINTS>("damping", damping)?;
        let p =
            PassiveJoint::new(k, b, vector::<JOINTS>("rest", rest)?).map_err(|e| core_err("passive", e))?;
        Ok(Self { inner: Model::Passive(p), name: "passive".into() })
    }

    /// τ(t) = fraction ∘ ID_nominal(reference at max(t − delay, 0)); fraction scalar or (4,) ≥ 0,
    /// delay s ≥ 0.
    #[staticmethod]
    fn active_assisted(
        nominal: PyRef<'_, PyArmModel>,
        reference: PyRef<'_, PyTrajectory>,
        fraction: &Bound<'_, PyAny>,
        delay: f64,
    ) -> PyResult<Self> {
        let beta = nonneg::<JOINTS>("fraction", fraction)?;
        let delay = finite("delay", delay)?;
        if delay < 0.0 {
            return Err(invalid(format!("delay: expected a number >= 0 s, got {delay}")));
        }
        let a = ActiveAssisted::new(nominal.chain, reference.inner.clone(), beta, delay)
            .map_err(|e| core_err("active_assisted", e))?;
        Ok(Self { inner: Model::ActiveAssisted(Box::new(a)), name: "active_assisted".into() })
    }

    /// τ = −damping q̇ − friction tanh(q̇ / speed): damping N·m·s/rad and friction N·m (scalars or
    /// (4,), ≥ 0), speed rad/s > 0.
    #[staticmethod]
    fn resistive(damping: &Bound<'_, PyAny>, friction: &Bound<'_, PyAny>, speed: f64) -> PyResult<Self> {
        let b = nonneg::<JOINTS>("damping", damping)?;
        let f = nonneg::<JOINTS>("friction", friction)?;
        if !(speed.is_finite() && speed > 0.0) {
            return Err(invalid(format!("speed: expected a finite number > 0 rad/s, got {speed}")));
        }
        let r = Resistive::new(b, f, speed).map_err(|e| core_err("resistive", e))?;
        Ok(Self { inner: Model::Resistive(r), name: "resistive".into() })
    }

    /// The sum of a list of disturbances.
    #[staticmethod]
    fn sum(parts: Vec<PyRef<'_, PyDisturbanceModel>>) -> PyResult<Self> {
        if parts.is_empty() {
            return Err(invalid("parts: expected at least one exo disturbance, got an empty list"));
        }
        let name = parts.iter().map(|p| p.name.clone()).collect::<Vec<_>>().join(" + ");
        Ok(Self { inner: Model::Sum(parts.iter().map(|p| p.inner.clone()).collect()), name })
    }

    /// `inner` times a finite `factor`.
    #[staticmethod]
    fn scaled(inner: PyRef<'_, PyDisturbanceModel>, factor: f64) -> PyResult<Self> {
        let k = finite("factor", factor)?;
        Ok(Self {
            inner: Model::Scaled(Box::new(inner.inner.clone()), k),
            name: format!("{k} × ({})", inner.name),
        })
    }

    /// The torque d (4,) N·m at time t s and state q (4,) rad, qd (4,) rad/s.
    fn torque<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = State { q: vector::<JOINTS>("q", q)?, qd: vector::<JOINTS>("qd", qd)? };
        let mut m = self.inner.clone();
        Ok(to_py1(py, &m.torque(finite("t", t)?, &s)))
    }

    /// A short name.
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }
}

fn nonneg<const N: usize>(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<SVector<f64, N>> {
    let v = scalar_or_vector::<N>(name, obj)?;
    match v.iter().position(|x| *x < 0.0) {
        Some(i) => Err(invalid(format!(
            "{name}: expected values >= 0, got {} for joint {i}",
            v.get(i).copied().unwrap_or(f64::NAN)
        ))),
        None => Ok(v),
    }
}

/// A Python callable `f(t, q, qd) -> (4,)` used as the disturbance d = τ_h − F_ext. Its first
/// exception is kept (the run then ends on a non-finite torque) and re-raised afterwards.
pub struct PyDisturbance {
    /// The callable.
    pub f: Py<PyAny>,
    /// Its first exception.
    pub error: Option<PyErr>,
}

impl exo_sim::CustomDisturbance<JOINTS> for PyDisturbance {
    fn needs_gil(&self) -> bool {
        true
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

impl Disturbance<f64, JOINTS> for PyDisturbance {
    fn torque(&mut self, t: f64, s: &State<f64, JOINTS>) -> V {
        if self.error.is_some() {
            return V::repeat(f64::NAN);
        }
        let r = Python::attach(|py| -> PyResult<V> {
            let out = self.f.bind(py).call1((t, to_py1(py, &s.q), to_py1(py, &s.qd)))?;
            vector::<JOINTS>("disturbance(t, q, qd) return value", &out)
        });
        r.unwrap_or_else(|e| {
            self.error = Some(e);
            V::repeat(f64::NAN)
        })
    }
}
