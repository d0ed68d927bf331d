//! `exo._core.ArmModel`: the chain model and its dynamics (exo-sim's run-time `any::Arm`).

use exo_core::{exoskeleton_arm, ARM_JOINT_NAMES};
use exo_sim::any::{self, AnyError};
use exo_urdf::ChainDescription;
/// The keys of `ArmModel.params()`, defined once in exo-urdf.
pub use exo_urdf::PARAM_KEYS;
use numpy::ndarray::Array3;
use numpy::ToPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array, finite_scalar, out1, out2, values, Obj};
use crate::errors::{any_err, core_err, err, invalid, Kind};

/// A serial chain of 1 to 8 revolute joints with its dynamics (immutable).
#[pyclass(name = "ArmModel", module = "exo._core", frozen, skip_from_py_object)]
#[derive(Clone)]
pub struct PyArmModel {
    /// The validated chain.
    pub arm: Box<dyn any::Arm>,
    /// Joint names, in chain order.
    pub names: Vec<String>,
}

impl PyArmModel {
    /// The joint count.
    pub fn joints(&self) -> usize {
        self.arm.joints()
    }

    /// A vector of one value per joint from `obj` (`name` in the messages).
    fn read(&self, name: &str, obj: &Obj<'_>) -> PyResult<Vec<f64>> {
        values(name, obj, self.joints())
    }
}

#[pymethods]
impl PyArmModel {
    /// The default exoskeleton arm for a subject of `height` (m) and `mass` (kg).
    #[staticmethod]
    fn default_arm(height: f64, mass: f64) -> PyResult<Self> {
        let height = exo_sim::positive_quantity("height", "body height", height, "m").map_err(invalid)?;
        let mass = exo_sim::positive_quantity("mass", "body mass", mass, "kg").map_err(invalid)?;
        let chain = exoskeleton_arm(height, mass).map_err(|e| core_err("ArmModel", e))?;
        Ok(Self { arm: Box::new(chain), names: ARM_JOINT_NAMES.iter().map(|s| s.to_string()).collect() })
    }

    /// Builds a chain from joint names and the parameter arrays of `params()`.
    #[staticmethod]
    fn from_params(names: Vec<String>, params: &Bound<'_, PyDict>) -> PyResult<Self> {
        let n = names.len();
        let counts = any::compiled_joint_counts();
        if !counts.contains(&n) {
            return Err(err(
                Kind::Model,
                format!(
                    "the model has {n} revolute joints ({}); this build of exo supports {counts:?} joints (exo.SUPPORTED_JOINT_COUNTS)",
                    names.join(", ")
                ),
            ));
        }
        for key in params.keys() {
            let key: String = key.extract()?;
            if !PARAM_KEYS.contains(&key.as_str()) {
                return Err(invalid(format!(
                    "params: unknown key {key:?}; expected the keys {}",
                    PARAM_KEYS.join(", ")
                )));
            }
        }
        let get = |key: &str, shape: &[usize]| -> PyResult<Vec<f64>> {
            let obj = params
                .get_item(key)?
                .ok_or_else(|| invalid(format!("params: missing key {key:?} (expected shape {shape:?})")))?;
            array(&format!("params[{key:?}]"), &obj, shape)
        };
        let desc = ChainDescription::from_arrays(names, get)?;
        let names = desc.names;
        let arm = any::arm(&desc.joints, desc.gravity).map_err(|e| match e {
            AnyError::Core(e @ exo_core::Error::InvalidParameter { joint, .. }) if joint < n => {
                core_err(&format!("ArmModel (joint {:?})", names.get(joint).map_or("?", |s| s.as_str())), e)
            }
            other => any_err("ArmModel", other),
        })?;
        Ok(Self { arm, names })
    }

    /// The parameter arrays (see `from_params`), a dict of float64 numpy arrays.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (joints, gravity) = (self.arm.joint_list(), self.arm.gravity_vector());
        crate::urdf::params_dict(py, &ChainDescription { names: self.names.clone(), joints, gravity })
    }

    /// Joint names in chain order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Number of joints.
    #[getter]
    fn n_joints(&self) -> usize {
        self.joints()
    }

    /// M(q), (n, n), kg·m².
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Obj<'py>) -> PyResult<Obj<'py>> {
        let m = self.arm.mass_matrix(&self.read("q", q)?).map_err(|e| any_err("mass_matrix", e))?;
        out2(py, "mass_matrix", m, self.joints())
    }

    /// G(q), (n,), N·m.
    fn gravity<'py>(&self, py: Python<'py>, q: &Obj<'py>) -> PyResult<Obj<'py>> {
        out1(py, "gravity", self.arm.gravity(&self.read("q", q)?).map_err(|e| any_err("gravity", e))?)
    }

    /// C(q, q̇)q̇, (n,), N·m.
    fn coriolis<'py>(&self, py: Python<'py>, q: &Obj<'py>, qd: &Obj<'py>) -> PyResult<Obj<'py>> {
        let (q, qd) = (self.read("q", q)?, self.read("qd", qd)?);
        out1(py, "coriolis", self.arm.coriolis(&q, &qd).map_err(|e| any_err("coriolis", e))?)
    }

    /// C(q, q̇) of eq. (4), (n, n).
    fn coriolis_matrix<'py>(&self, py: Python<'py>, q: &Obj<'py>, qd: &Obj<'py>) -> PyResult<Obj<'py>> {
        let (q, qd) = (self.read("q", q)?, self.read("qd", qd)?);
        let c = self.arm.coriolis_matrix(&q, &qd).map_err(|e| any_err("coriolis_matrix", e))?;
        out2(py, "coriolis_matrix", c, self.joints())
    }

    /// Friction torque τ_f(q̇), (n,), N·m.
    fn friction<'py>(&self, py: Python<'py>, qd: &Obj<'py>) -> PyResult<Obj<'py>> {
        out1(py, "friction", self.arm.friction(&self.read("qd", qd)?).map_err(|e| any_err("friction", e))?)
    }

    /// τ = M q̈ + C q̇ + G + τ_f, (n,), N·m.
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        qdd: &Obj<'py>,
    ) -> PyResult<Obj<'py>> {
        let (q, qd, qdd) = (self.read("q", q)?, self.read("qd", qd)?, self.read("qdd", qdd)?);
        let mut tau = vec![0.0; self.joints()];
        self.arm.inverse_dynamics(&q, &qd, &qdd, &mut tau).map_err(|e| any_err("inverse_dynamics", e))?;
        out1(py, "inverse_dynamics", tau)
    }

    /// q̈ = M⁻¹(τ − C q̇ − G − τ_f), (n,), rad/s².
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        tau: &Obj<'py>,
    ) -> PyResult<Obj<'py>> {
        let (q, qd, tau) = (self.read("q", q)?, self.read("qd", qd)?, self.read("tau", tau)?);
        let qdd = self.arm.forward_dynamics(&q, &qd, &tau).map_err(|e| any_err("forward_dynamics", e))?;
        out1(py, "forward_dynamics", qdd)
    }

    /// ½ q̇ᵀ M q̇, J.
    fn kinetic_energy(&self, q: &Obj<'_>, qd: &Obj<'_>) -> PyResult<f64> {
        let (q, qd) = (self.read("q", q)?, self.read("qd", qd)?);
        finite_scalar(
            "kinetic_energy",
            self.arm.kinetic_energy(&q, &qd).map_err(|e| any_err("kinetic_energy", e))?,
        )
    }

    /// V(q), J.
    fn potential_energy(&self, q: &Obj<'_>) -> PyResult<f64> {
        let v = self.arm.potential_energy(&self.read("q", q)?).map_err(|e| any_err("potential_energy", e))?;
        finite_scalar("potential_energy", v)
    }

    /// Homogeneous transforms of every joint frame in the base frame, (n, 4, 4).
    fn link_poses<'py>(&self, py: Python<'py>, q: &Obj<'py>) -> PyResult<Obj<'py>> {
        let poses = self.arm.link_poses(&self.read("q", q)?).map_err(|e| any_err("link_poses", e))?;
        // Per joint 12 values: the rotation row-major, then the position.
        let a = Array3::from_shape_fn((self.joints(), 4, 4), |(i, r, c)| match (r, c) {
            (0..=2, 0..=2) => poses.get(12 * i + 3 * r + c).copied().unwrap_or(0.0),
            (0..=2, 3) => poses.get(12 * i + 9 + r).copied().unwrap_or(0.0),
            _ => f64::from(u8::from(r == 3 && c == 3)),
        });
        Ok(a.to_pyarray(py).into_any())
    }

    /// A copy with every link mass and inertia multiplied by `scale` (> 0).
    fn with_mass_scale(&self, scale: f64) -> PyResult<Self> {
        let scale = exo_sim::positive("scale", scale, "").map_err(invalid)?;
        let arm = self.arm.with_mass_scale(scale).map_err(|e| any_err("with_mass_scale", e))?;
        Ok(Self { arm, names: self.names.clone() })
    }
}
