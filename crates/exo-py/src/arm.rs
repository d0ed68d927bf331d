//! `exo._core.ArmModel`: the chain model and its dynamics.

use exo_core::{exoskeleton_arm, Chain, Friction, Joint, Limits, Matrix3, SVector, Vector3, ARM_JOINT_NAMES};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::ToPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array, finite_result, finite_scalar, to_py1, to_py2, vector};
use crate::errors::{core_err, err, invalid, Kind};

/// Number of joints the binding is compiled for.
pub const JOINTS: usize = 4;

/// The parameter arrays of a chain, in the order of `ArmModel.params()`.
pub const PARAM_KEYS: [&str; 14] = [
    "origin_xyz",
    "origin_rpy",
    "axis",
    "mass",
    "com",
    "inertia",
    "lower",
    "upper",
    "velocity",
    "effort",
    "viscous",
    "coulomb",
    "coulomb_velocity",
    "gravity",
];

type V = SVector<f64, JOINTS>;

/// A serial chain of 4 revolute joints with its dynamics (immutable).
#[pyclass(name = "ArmModel", module = "exo._core", frozen, skip_from_py_object)]
#[derive(Clone)]
pub struct PyArmModel {
    /// The validated chain.
    pub chain: Chain<f64, JOINTS>,
    /// Joint names, in chain order.
    pub names: Vec<String>,
}

fn v3(x: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(
        x.get(3 * i).copied().unwrap_or(0.0),
        x.get(3 * i + 1).copied().unwrap_or(0.0),
        x.get(3 * i + 2).copied().unwrap_or(0.0),
    )
}

impl PyArmModel {
    fn q(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<V> {
        vector::<JOINTS>(name, obj)
    }
}

#[pymethods]
impl PyArmModel {
    /// The default exoskeleton arm for a subject of `height` (m) and `mass` (kg).
    #[staticmethod]
    fn default_arm(height: f64, mass: f64) -> PyResult<Self> {
        if !(height.is_finite() && height > 0.0) {
            return Err(invalid(format!("height: expected a finite body height > 0 m, got {height}")));
        }
        if !(mass.is_finite() && mass > 0.0) {
            return Err(invalid(format!("mass: expected a finite body mass > 0 kg, got {mass}")));
        }
        let chain = exoskeleton_arm(height, mass).map_err(|e| core_err("ArmModel", e))?;
        Ok(Self { chain, names: ARM_JOINT_NAMES.iter().map(|s| s.to_string()).collect() })
    }

    /// Builds a chain from joint names and the parameter arrays of `params()`.
    #[staticmethod]
    fn from_params(names: Vec<String>, params: &Bound<'_, PyDict>) -> PyResult<Self> {
        let n = names.len();
        if n != JOINTS {
            return Err(err(
                Kind::Model,
                format!(
                    "the model has {n} revolute joints ({}); this build of exo supports exactly {JOINTS} joints (exo.SUPPORTED_JOINT_COUNTS)",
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
        let xyz = get("origin_xyz", &[n, 3])?;
        let rpy = get("origin_rpy", &[n, 3])?;
        let axis = get("axis", &[n, 3])?;
        let mass = get("mass", &[n])?;
        let com = get("com", &[n, 3])?;
        let inertia = get("inertia", &[n, 3, 3])?;
        let lower = get("lower", &[n])?;
        let upper = get("upper", &[n])?;
        let velocity = get("velocity", &[n])?;
        let effort = get("effort", &[n])?;
        let viscous = get("viscous", &[n])?;
        let coulomb = get("coulomb", &[n])?;
        let cvel = get("coulomb_velocity", &[n])?;
        let gravity = get("gravity", &[3])?;
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
        let joints: [Joint<f64>; JOINTS] = core::array::from_fn(|i| Joint {
            origin_xyz: v3(&xyz, i),
            origin_rpy: v3(&rpy, i),
            axis: v3(&axis, i),
            mass: at(&mass, i),
            com: v3(&com, i),
            // Row-major 3x3 block i.
            inertia: Matrix3::from_fn(|r, c| at(&inertia, 9 * i + 3 * r + c)),
            limits: Limits {
                lower: at(&lower, i),
                upper: at(&upper, i),
                velocity: at(&velocity, i),
                effort: at(&effort, i),
            },
            friction: Friction {
                viscous: at(&viscous, i),
                coulomb: at(&coulomb, i),
                coulomb_velocity: at(&cvel, i),
            },
        });
        let chain = Chain::new(joints, v3(&gravity, 0)).map_err(|e| match e {
            exo_core::Error::InvalidParameter { joint, .. } if joint < n => {
                core_err(&format!("ArmModel (joint {:?})", names.get(joint).map_or("?", |s| s.as_str())), e)
            }
            other => core_err("ArmModel", other),
        })?;
        Ok(Self { chain, names })
    }

    /// The parameter arrays (see `from_params`), a dict of float64 numpy arrays.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let j = self.chain.joints();
        let d = PyDict::new(py);
        let rows3 = |f: &dyn Fn(&Joint<f64>) -> Vector3<f64>| {
            Array2::from_shape_fn((JOINTS, 3), |(i, k)| {
                j.get(i).map_or(0.0, |jj| f(jj).get(k).copied().unwrap_or(0.0))
            })
        };
        let col = |f: &dyn Fn(&Joint<f64>) -> f64| Array1::from_iter(j.iter().map(f));
        d.set_item("origin_xyz", rows3(&|x| x.origin_xyz).to_pyarray(py))?;
        d.set_item("origin_rpy", rows3(&|x| x.origin_rpy).to_pyarray(py))?;
        d.set_item("axis", rows3(&|x| x.axis).to_pyarray(py))?;
        d.set_item("mass", col(&|x| x.mass).to_pyarray(py))?;
        d.set_item("com", rows3(&|x| x.com).to_pyarray(py))?;
        let inertia = Array3::from_shape_fn((JOINTS, 3, 3), |(i, r, c)| {
            j.get(i).and_then(|jj| jj.inertia.get((r, c)).copied()).unwrap_or(0.0)
        });
        d.set_item("inertia", inertia.to_pyarray(py))?;
        d.set_item("lower", col(&|x| x.limits.lower).to_pyarray(py))?;
        d.set_item("upper", col(&|x| x.limits.upper).to_pyarray(py))?;
        d.set_item("velocity", col(&|x| x.limits.velocity).to_pyarray(py))?;
        d.set_item("effort", col(&|x| x.limits.effort).to_pyarray(py))?;
        d.set_item("viscous", col(&|x| x.friction.viscous).to_pyarray(py))?;
        d.set_item("coulomb", col(&|x| x.friction.coulomb).to_pyarray(py))?;
        d.set_item("coulomb_velocity", col(&|x| x.friction.coulomb_velocity).to_pyarray(py))?;
        d.set_item("gravity", to_py1(py, &self.chain.gravity_vector()))?;
        Ok(d)
    }

    /// Joint names in chain order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Number of joints.
    #[getter]
    fn n_joints(&self) -> usize {
        JOINTS
    }

    /// M(q), (n, n), kg·m².
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let q = Self::q("q", q)?;
        Ok(to_py2(py, &finite_result("mass_matrix", self.chain.mass_matrix(&q))?))
    }

    /// G(q), (n,), N·m.
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let q = Self::q("q", q)?;
        Ok(to_py1(py, &finite_result("gravity", self.chain.gravity(&q))?))
    }

    /// C(q, q̇)q̇, (n,), N·m.
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let (q, qd) = (Self::q("q", q)?, Self::q("qd", qd)?);
        Ok(to_py1(py, &finite_result("coriolis", self.chain.coriolis(&q, &qd))?))
    }

    /// C(q, q̇) of eq. (4), (n, n).
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let (q, qd) = (Self::q("q", q)?, Self::q("qd", qd)?);
        Ok(to_py2(py, &finite_result("coriolis_matrix", self.chain.coriolis_matrix(&q, &qd))?))
    }

    /// Friction torque τ_f(q̇), (n,), N·m.
    fn friction<'py>(
        &self,
        py: Python<'py>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let qd = Self::q("qd", qd)?;
        Ok(to_py1(py, &finite_result("friction", self.chain.friction(&qd))?))
    }

    /// τ = M q̈ + C q̇ + G + τ_f, (n,), N·m.
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let (q, qd, qdd) = (Self::q("q", q)?, Self::q("qd", qd)?, Self::q("qdd", qdd)?);
        Ok(to_py1(py, &finite_result("inverse_dynamics", self.chain.inverse_dynamics(&q, &qd, &qdd))?))
    }

    /// q̈ = M⁻¹(τ − C q̇ − G − τ_f), (n,), rad/s².
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let (q, qd, tau) = (Self::q("q", q)?, Self::q("qd", qd)?, Self::q("tau", tau)?);
        let qdd = self.chain.forward_dynamics(&q, &qd, &tau).map_err(|e| core_err("forward_dynamics", e))?;
        Ok(to_py1(py, &finite_result("forward_dynamics", qdd)?))
    }

    /// ½ q̇ᵀ M q̇, J.
    fn kinetic_energy(&self, q: &Bound<'_, PyAny>, qd: &Bound<'_, PyAny>) -> PyResult<f64> {
        finite_scalar("kinetic_energy", self.chain.kinetic_energy(&Self::q("q", q)?, &Self::q("qd", qd)?))
    }

    /// V(q), J.
    fn potential_energy(&self, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        finite_scalar("potential_energy", self.chain.potential_energy(&Self::q("q", q)?))
    }

    /// Homogeneous transforms of every joint frame in the base frame, (n, 4, 4).
    fn link_poses<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray3<f64>>> {
        let poses = self.chain.link_poses(&Self::q("q", q)?);
        let a = Array3::from_shape_fn((JOINTS, 4, 4), |(i, r, c)| match poses.get(i) {
            Some((rot, _)) if r < 3 && c < 3 => rot.get((r, c)).copied().unwrap_or(0.0),
            Some((_, p)) if r < 3 && c == 3 => p.get(r).copied().unwrap_or(0.0),
            _ => f64::from(u8::from(r == 3 && c == 3)),
        });
        Ok(a.to_pyarray(py))
    }

    /// A copy with every link mass and inertia multiplied by `scale` (> 0).
    fn with_mass_scale(&self, scale: f64) -> PyResult<Self> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(invalid(format!("scale: expected a finite number > 0, got {scale}")));
        }
        let chain = self.chain.with_mass_scale(scale).map_err(|e| core_err("with_mass_scale", e))?;
        Ok(Self { chain, names: self.names.clone() })
    }
}
