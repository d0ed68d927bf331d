//! `exo._core.parse_urdf` / `to_urdf` / `rpy_to_matrix` / `matrix_to_rpy`: conversion and
//! error mapping around the exo-urdf crate (every rule lives there).

use exo_core::{Matrix3, Vector3, COULOMB_VELOCITY, STANDARD_GRAVITY};
use exo_urdf::{ChainDescription, ImportOptions, Text, UrdfError};
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyString};

use crate::convert::{array, shape_str, Obj};
use crate::errors::{err, invalid, Kind};

/// Registers this module's functions and constants on `exo._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(parse_urdf, m)?)?;
    m.add_function(wrap_pyfunction!(to_urdf, m)?)?;
    m.add_function(wrap_pyfunction!(rpy_to_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(matrix_to_rpy, m)?)?;
    m.add("EXO_NAMESPACE", exo_urdf::EXO_NAMESPACE)?;
    m.add("DEFAULT_COULOMB_VELOCITY", COULOMB_VELOCITY)?;
    m.add("DEFAULT_GRAVITY", (0.0, 0.0, -STANDARD_GRAVITY))?;
    m.add("URDF_JOINT_COUNTS", (exo_urdf::MIN_JOINTS, exo_urdf::MAX_JOINTS))?;
    Ok(())
}

/// `exo.UrdfError(message)` (an `exo.ModelError`; a plain ModelError if the class is missing).
fn urdf_err(e: impl std::fmt::Display) -> PyErr {
    err(Kind::Urdf, e.to_string())
}

fn type_name(obj: &Obj<'_>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// The URDF text of `source`: an XML string (starts with `<`), XML bytes, or a file path.
fn read_source(source: &Obj<'_>) -> PyResult<Text> {
    if let Ok(s) = source.cast::<PyString>() {
        return Text::from_path_or_xml(&s.to_cow()?).map_err(urdf_err);
    }
    if let Ok(b) = source.cast::<PyBytes>() {
        return Text::from_bytes(b.as_bytes().to_vec(), exo_urdf::STRING_LABEL.into()).map_err(urdf_err);
    }
    let os = source.py().import("os")?;
    if source.is_instance(&os.getattr("PathLike")?)? {
        let path = os.call_method1("fsdecode", (source,))?;
        let path: String = path.extract()?;
        return Text::from_path(std::path::Path::new(&path)).map_err(urdf_err);
    }
    Err(urdf_err(format!(
        "path_or_xml: expected a URDF file path or an XML string, got {} {}",
        type_name(source),
        source.repr().map(|r| r.to_string()).unwrap_or_default()
    )))
}

/// `{name: value}` of `arg` as (name, value) pairs.
fn named<'py>(arg: &str, obj: Option<&Obj<'py>>, what: &str) -> PyResult<Vec<(String, Obj<'py>)>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(Vec::new()) };
    let dict = obj.cast::<PyDict>().map_err(|_| {
        invalid(format!("{arg}: expected a dict {{joint name: {what}}}, got {}", type_name(obj)))
    })?;
    dict.iter()
        .map(|(k, v)| {
            let name: String = k.extract().map_err(|_| {
                invalid(format!("{arg}: expected joint names (str) as keys, got {}", type_name(&k)))
            })?;
            Ok((name, v))
        })
        .collect()
}

fn number(arg: &str, name: &str, v: &Obj<'_>, what: &str) -> PyResult<f64> {
    v.extract::<f64>().map_err(|_| invalid(format!("{arg}['{name}']: expected {what}, got {}", type_name(v))))
}

/// A merged link as `(link, mass, into, beyond_tip)`.
type Merged = (String, f64, String, bool);

/// What `parse_urdf` returns: `(joint_names, params, merged, warnings)`.
type Parsed<'py> = (Vec<String>, Bound<'py, PyDict>, Vec<Merged>, Vec<String>);

/// `(joint_names, params, merged, warnings)` of the chain in a URDF file or XML string: the
/// arrays of `ArmModel.params()` (keys `PARAM_KEYS`), the links merged into the chain as
/// `(link, mass kg, joint it was merged into, beyond tip_link)`, and the import's warnings.
#[pyfunction]
#[pyo3(signature = (source, base_link=None, tip_link=None, locked=None, limits=None))]
fn parse_urdf<'py>(
    py: Python<'py>,
    source: &Obj<'py>,
    base_link: Option<String>,
    tip_link: Option<String>,
    locked: Option<&Obj<'py>>,
    limits: Option<&Obj<'py>>,
) -> PyResult<Parsed<'py>> {
    let text = read_source(source)?;
    let locked = named("locked", locked, "position")?
        .into_iter()
        .map(|(n, v)| number("locked", &n, &v, "a number (rad, or m for a prismatic joint)").map(|x| (n, x)))
        .collect::<PyResult<Vec<_>>>()?;
    let limits = named("limits", limits, "(lower, upper)")?
        .into_iter()
        .map(|(n, v)| {
            let (lo, hi): (f64, f64) = v.extract().map_err(|_| {
                invalid(format!(
                    "limits['{n}']: expected a pair of numbers (lower, upper) in rad, got {}",
                    type_name(&v)
                ))
            })?;
            Ok((n, lo, hi))
        })
        .collect::<PyResult<Vec<_>>>()?;
    let options = ImportOptions { base_link, tip_link, locked, limits };
    let imported = py.detach(|| exo_urdf::import_text(&text, &options)).map_err(urdf_err)?;
    let merged = imported.merged.into_iter().map(|m| (m.link, m.mass, m.into, m.beyond_tip)).collect();
    let chain = imported.chain;
    Ok((chain.names.clone(), params_dict(py, &chain)?, merged, imported.warnings))
}

/// The parameter arrays of `chain` as `ArmModel.params()` returns them.
pub(crate) fn params_dict<'py>(py: Python<'py>, chain: &ChainDescription) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (key, shape, values) in chain.arrays() {
        d.set_item(key, numpy::PyArray1::from_vec(py, values).reshape(shape)?)?;
    }
    Ok(d)
}

/// `params[key]` as float64 values of exactly `shape`, row-major.
fn param(params: &Bound<'_, PyDict>, key: &str, shape: &[usize]) -> PyResult<Vec<f64>> {
    let obj = params
        .get_item(key)?
        .ok_or_else(|| urdf_err(format!("to_urdf: params is missing the key '{key}'")))?;
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        urdf_err(format!("to_urdf: params['{key}'] must be an array of numbers, got {}", type_name(&obj)))
    })?;
    if arr.shape() != shape {
        return Err(urdf_err(format!(
            "to_urdf: params['{key}'] must have shape {}, got {}",
            shape_str(shape),
            shape_str(arr.shape())
        )));
    }
    Ok(arr.as_array().iter().copied().collect())
}

/// The chain `(names, params)` as a URDF string (see exo-urdf's `to_urdf`).
#[pyfunction]
#[pyo3(signature = (names, params, name="exo_arm"))]
fn to_urdf(names: Vec<String>, params: &Bound<'_, PyDict>, name: &str) -> PyResult<String> {
    let chain = ChainDescription::from_arrays(names, |key, shape| param(params, key, shape))?;
    exo_urdf::to_urdf(&chain, name).map_err(|e: UrdfError| urdf_err(e))
}

/// R = Rz(yaw)·Ry(pitch)·Rx(roll) for rpy = (roll, pitch, yaw), rad (URDF fixed axes), (3, 3).
#[pyfunction]
fn rpy_to_matrix<'py>(py: Python<'py>, rpy: &Obj<'py>) -> PyResult<Obj<'py>> {
    let v = array("rpy", rpy, &[3])?;
    let at = |i: usize| v.get(i).copied().unwrap_or(0.0);
    let r = exo_urdf::rpy_to_matrix(&Vector3::new(at(0), at(1), at(2)));
    Ok(Array2::from_shape_fn((3, 3), |(i, k)| r.get((i, k)).copied().unwrap_or(0.0))
        .to_pyarray(py)
        .into_any())
}

/// (roll, pitch, yaw) of a rotation matrix, pitch in [−π/2, π/2] (robust at gimbal lock), (3,).
#[pyfunction]
fn matrix_to_rpy<'py>(py: Python<'py>, rot: &Obj<'py>) -> PyResult<Obj<'py>> {
    let v = array("rot", rot, &[3, 3])?;
    let m = Matrix3::from_fn(|i, k| v.get(3 * i + k).copied().unwrap_or(0.0));
    Ok(exo_urdf::matrix_to_rpy(&m).as_slice().to_vec().to_pyarray(py).into_any())
}
