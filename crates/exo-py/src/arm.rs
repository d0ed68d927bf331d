//! `exo._core.ArmModel`: the chain model and its dynamics.

use exo_core::{exoskeleton_arm, Chain, Joint, ARM_JOINT_NAMES};
use exo_urdf::ChainDescription;
/// The keys of `ArmModel.params()`, defined once in exo-urdf.
pub use exo_urdf::PARAM_KEYS;
use numpy::ndarray::Array3;
use numpy::ToPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array, finite_py1, finite_py2, finite_scalar, vector, Obj};
use crate::dispatch::SUPPORTED_JOINT_COUNTS;
use crate::errors::{core_err, err, invalid, Kind};

/// A chain of `N` joints.
pub type ArmOf<const N: usize> = Chain<f64, N>;

any_enum!(
    /// A validated chain of any supported joint count.
    AnyArm = ArmOf
);

/// A serial chain of 1 to 8 revolute joints with its dynamics (immutable).
#[pyclass(name = "ArmModel", module = "exo._core", frozen, skip_from_py_object)]
#[derive(Clone)]
pub struct PyArmModel {
    /// The validated chain.
    pub chain: AnyArm,
    /// Joint names, in chain order.
    pub names: Vec<String>,
}

impl PyArmModel {
    /// The chain if it has `N` joints, else an error naming `arg` and both counts.
    pub fn chain<const N: usize>(&self, arg: &str) -> PyResult<&Chain<f64, N>> {
        self.chain.get::<N>().ok_or_else(|| crate::dispatch::mismatch(arg, "an arm", self.chain.joints(), N))
    }
}

impl PyArmModel {
    fn build<const N: usize>(names: Vec<String>, params: &Bound<'_, PyDict>) -> PyResult<Self> {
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
        let joints: [Joint<f64>; N] =
            desc.joints.try_into().map_err(|_| invalid(format!("names: expected {N} joint names")))?;
        let chain = Chain::new(joints, desc.gravity).map_err(|e| match e {
            exo_core::Error::InvalidParameter { joint, .. } if joint < N => {
                core_err(&format!("ArmModel (joint {:?})", names.get(joint).map_or("?", |s| s.as_str())), e)
            }
            other => core_err("ArmModel", other),
        })?;
        Ok(Self { chain: AnyArm::wrap::<N>(chain)?, names })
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
        Ok(Self { chain: AnyArm::J4(chain), names: ARM_JOINT_NAMES.iter().map(|s| s.to_string()).collect() })
    }

    /// Builds a chain from joint names and the parameter arrays of `params()`.
    #[staticmethod]
    fn from_params(names: Vec<String>, params: &Bound<'_, PyDict>) -> PyResult<Self> {
        let n = names.len();
        with_count!(n, |N| Self::build::<N>(names, params), n => Err(err(
            Kind::Model,
            format!(
                "the model has {n} revolute joints ({}); this build of exo supports {SUPPORTED_JOINT_COUNTS:?} joints (exo.SUPPORTED_JOINT_COUNTS)",
                names.join(", ")
            ),
        )))
    }

    /// The parameter arrays (see `from_params`), a dict of float64 numpy arrays.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (joints, gravity) = each!(&self.chain, AnyArm, |c, N| (c.joints().to_vec(), c.gravity_vector()));
        crate::urdf::params_dict(
            py,
            &exo_urdf::ChainDescription { names: self.names.clone(), joints, gravity },
        )
    }

    /// Joint names in chain order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Number of joints.
    #[getter]
    fn n_joints(&self) -> usize {
        self.chain.joints()
    }

    /// M(q), (n, n), kg·m².
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Obj<'py>) -> PyResult<Obj<'py>> {
        each!(&self.chain, AnyArm, |c, N| finite_py2(py, "mass_matrix", c.mass_matrix(&vector::<N>("q", q)?)))
    }

    /// G(q), (n,), N·m.
    fn gravity<'py>(&self, py: Python<'py>, q: &Obj<'py>) -> PyResult<Obj<'py>> {
        each!(&self.chain, AnyArm, |c, N| finite_py1(py, "gravity", c.gravity(&vector::<N>("q", q)?)))
    }

    /// C(q, q̇)q̇, (n,), N·m.
    fn coriolis<'py>(&self, py: Python<'py>, q: &Obj<'py>, qd: &Obj<'py>) -> PyResult<Obj<'py>> {
        each!(&self.chain, AnyArm, |c, N| {
            finite_py1(py, "coriolis", c.coriolis(&vector::<N>("q", q)?, &vector::<N>("qd", qd)?))
        })
    }

    /// C(q, q̇) of eq. (4), (n, n).
    fn coriolis_matrix<'py>(&self, py: Python<'py>, q: &Obj<'py>, qd: &Obj<'py>) -> PyResult<Obj<'py>> {
        each!(&self.chain, AnyArm, |c, N| {
            finite_py2(
                py,
                "coriolis_matrix",
                c.coriolis_matrix(&vector::<N>("q", q)?, &vector::<N>("qd", qd)?),
            )
        })
    }

    /// Friction torque τ_f(q̇), (n,), N·m.
    fn friction<'py>(&self, py: Python<'py>, qd: &Obj<'py>) -> PyResult<Obj<'py>> {
        each!(&self.chain, AnyArm, |c, N| finite_py1(py, "friction", c.friction(&vector::<N>("qd", qd)?)))
    }

    /// τ = M q̈ + C q̇ + G + τ_f, (n,), N·m.
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        qdd: &Obj<'py>,
    ) -> PyResult<Obj<'py>> {
        each!(&self.chain, AnyArm, |c, N| {
            let (q, qd, qdd) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?, vector::<N>("qdd", qdd)?);
            finite_py1(py, "inverse_dynamics", c.inverse_dynamics(&q, &qd, &qdd))
        })
    }

    /// q̈ = M⁻¹(τ − C q̇ − G − τ_f), (n,), rad/s².
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        tau: &Obj<'py>,
    ) -> PyResult<Obj<'py>> {
        each!(&self.chain, AnyArm, |c, N| {
            let (q, qd, tau) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?, vector::<N>("tau", tau)?);
            let qdd = c.forward_dynamics(&q, &qd, &tau).map_err(|e| core_err("forward_dynamics", e))?;
            finite_py1(py, "forward_dynamics", qdd)
        })
    }

    /// ½ q̇ᵀ M q̇, J.
    fn kinetic_energy(&self, q: &Obj<'_>, qd: &Obj<'_>) -> PyResult<f64> {
        each!(&self.chain, AnyArm, |c, N| {
            finite_scalar("kinetic_energy", c.kinetic_energy(&vector::<N>("q", q)?, &vector::<N>("qd", qd)?))
        })
    }

    /// V(q), J.
    fn potential_energy(&self, q: &Obj<'_>) -> PyResult<f64> {
        each!(&self.chain, AnyArm, |c, N| finite_scalar(
            "potential_energy",
            c.potential_energy(&vector::<N>("q", q)?)
        ))
    }

    /// Homogeneous transforms of every joint frame in the base frame, (n, 4, 4).
    fn link_poses<'py>(&self, py: Python<'py>, q: &Obj<'py>) -> PyResult<Obj<'py>> {
        each!(&self.chain, AnyArm, |c, N| {
            let poses = c.link_poses(&vector::<N>("q", q)?);
            let a = Array3::from_shape_fn((N, 4, 4), |(i, r, c)| match poses.get(i) {
                Some((rot, _)) if r < 3 && c < 3 => rot.get((r, c)).copied().unwrap_or(0.0),
                Some((_, p)) if r < 3 && c == 3 => p.get(r).copied().unwrap_or(0.0),
                _ => f64::from(u8::from(r == 3 && c == 3)),
            });
            Ok(a.to_pyarray(py).into_any())
        })
    }

    /// A copy with every link mass and inertia multiplied by `scale` (> 0).
    fn with_mass_scale(&self, scale: f64) -> PyResult<Self> {
        let scale = exo_sim::positive("scale", scale, "").map_err(invalid)?;
        let chain = each!(&self.chain, AnyArm, |c, N| AnyArm::wrap::<N>(
            c.with_mass_scale(scale).map_err(|e| core_err("with_mass_scale", e))?
        ))?;
        Ok(Self { chain, names: self.names.clone() })
    }
}
