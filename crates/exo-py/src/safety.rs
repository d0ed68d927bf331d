//! The safety layer of exo-core behind `exo._core.Controller.safety_layer`: threshold parsing
//! and validation, the fault as a dict, the adaptation bounds of the RBFNN controller.

use exo_core::{Fault, SafetyConfig, SafetyLayer};
use exo_sim::names::check_name;
/// The per-joint and the scalar safety thresholds' keys (exo-sim's, named as the binding exports them).
pub use exo_sim::names::{SAFETY_SCALAR_KEYS as SCALAR_KEYS, SAFETY_VECTOR_KEYS as VECTOR_KEYS};
use exo_sim::safety::{
    apply_thresholds, bad_safe_mode, safe_mode_name, threshold_kind, threshold_values, unknown_threshold,
    ThresholdKind, ThresholdValue as Value,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::controller::Builtin;
use crate::convert::{count, describe, scalar_or_vector, to_py1, Obj};
use crate::errors::{core_err, invalid};

type V<const N: usize> = exo_core::SVector<f64, N>;

/// Builds the thresholds from the defaults for `nominal` and the given `thresholds` dict
/// (None values keep the default). Unknown keys, bad shapes and invalid ranges raise.
pub fn config<const N: usize>(
    nominal: &exo_core::Chain<f64, N>,
    thresholds: Option<&Bound<'_, PyDict>>,
) -> PyResult<SafetyConfig<f64, N>> {
    let mut cfg = SafetyConfig::from_model(nominal);
    if let Some(d) = thresholds {
        apply(&mut cfg, d)?;
    }
    cfg.validate().map_err(|e| core_err("SafetyLayer", e))?;
    Ok(cfg)
}

/// Sets the keys of `d` on `cfg` (None values keep the current one), each read as its kind
/// (exo-sim's `threshold_kind`); unknown keys, bad types and shapes raise. Ranges are checked
/// by the core afterwards.
pub fn apply<const N: usize>(cfg: &mut SafetyConfig<f64, N>, d: &Bound<'_, PyDict>) -> PyResult<()> {
    let mut pairs = Vec::with_capacity(d.len());
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| invalid("SafetyLayer: threshold names must be strings"))?;
        if v.is_none() {
            continue;
        }
        let value = match threshold_kind(&key).ok_or_else(|| invalid(unknown_threshold(&key)))? {
            ThresholdKind::PerJoint => Value::PerJoint(scalar_or_vector::<N>(&key, &v)?),
            ThresholdKind::Count { min } => Value::Count(count(&key, &v, i64::from(min))?),
            ThresholdKind::Real { unit } => Value::Real(crate::convert::scalar(&key, &v, unit)?),
            ThresholdKind::Flag if v.is_instance_of::<pyo3::types::PyBool>() => Value::Flag(v.extract()?),
            ThresholdKind::Flag => {
                return Err(invalid(format!("brake: expected True or False, got {}", describe(&v))))
            }
            ThresholdKind::SafeMode => {
                let name: String = v.extract().map_err(|_| invalid(bad_safe_mode(&describe(&v))))?;
                Value::Text(
                    safe_mode_name(&name).ok_or_else(|| invalid(bad_safe_mode(&format!("{name:?}"))))?,
                )
            }
        };
        pairs.push((key, value));
    }
    apply_thresholds(cfg, pairs.iter().map(|(k, v)| (k.as_str(), v.clone()))).map_err(invalid)
}

/// Tightens the thresholds of the layer in `c` with the keys of `d`: validated as on
/// construction, and refused if a limit would be loosened; nothing changes on error.
pub fn set_config<const N: usize>(c: &mut Builtin<N>, d: &Bound<'_, PyDict>) -> PyResult<()> {
    let Builtin::Safe(l) = c else {
        return Err(invalid("set_config: only a SafetyLayer has thresholds"));
    };
    let mut cfg = *l.config();
    apply(&mut cfg, d)?;
    cfg.validate().map_err(|e| core_err("set_config", e))?;
    l.set_config(cfg).map_err(|e| core_err("set_config", e))
}

/// Wraps a built-in controller (not already wrapped).
pub fn wrap<const N: usize>(
    controller: &Builtin<N>,
    nominal: &exo_core::Chain<f64, N>,
    thresholds: Option<&Bound<'_, PyDict>>,
) -> PyResult<Builtin<N>> {
    if matches!(controller, Builtin::Safe(_)) {
        return Err(invalid("controller: expected a controller that is not already inside a SafetyLayer"));
    }
    let cfg = config(nominal, thresholds)?;
    let layer =
        SafetyLayer::new(controller.clone(), *nominal, cfg).map_err(|e| core_err("SafetyLayer", e))?;
    Ok(Builtin::Safe(Box::new(layer)))
}

/// The fault as {"check", "joint", "per_joint", "time", "value"}.
pub fn fault_dict<'py>(py: Python<'py>, f: &Fault<f64>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("check", check_name(f.check))?;
    d.set_item("joint", f.joint)?;
    d.set_item("per_joint", f.check.per_joint())?;
    d.set_item("time", f.time)?;
    d.set_item("value", f.value)?;
    Ok(d)
}

/// The thresholds as a dict of (N,) arrays and scalars (the keys of [`config`]).
pub fn config_dict<'py, const N: usize>(
    py: Python<'py>,
    c: &SafetyConfig<f64, N>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in threshold_values(c) {
        match v {
            Value::PerJoint(v) => d.set_item(k, to_py1(py, &v))?,
            Value::Count(n) => d.set_item(k, n)?,
            Value::Real(x) => d.set_item(k, x)?,
            Value::Flag(b) => d.set_item(k, b)?,
            Value::Text(s) => d.set_item(k, s)?,
            Value::Unset => d.set_item(k, py.None())?,
        }
    }
    Ok(d)
}

/// Sets the adaptation bounds of an RBFNN controller (None disables a bound).
pub fn set_bounds<const N: usize>(
    c: &mut Builtin<N>,
    weight: Option<&Obj<'_>>,
    disturbance: Option<&Obj<'_>>,
) -> PyResult<()> {
    let parse = |name: &str, o: Option<&Obj<'_>>| -> PyResult<Option<V<N>>> {
        match o {
            Some(o) if !o.is_none() => {
                let v = scalar_or_vector::<N>(name, o)?;
                if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| **x <= 0.0) {
                    return Err(invalid(format!("{name}: expected every value > 0, got {x} at joint {i}")));
                }
                Ok(Some(v))
            }
            _ => Ok(None),
        }
    };
    let (w, q) = (parse("weight_bound", weight)?, parse("disturbance_bound", disturbance)?);
    let Some(c) = c.adaptive_mut() else {
        return Err(invalid("set_adaptation_bounds: only the RBFNN controller has adaptation bounds"));
    };
    c.set_adaptation_bounds(w, q).map_err(|(name, e)| core_err(name, e))
}

/// (weight bound hits, disturbance bound hits) of an RBFNN controller, also inside the layer.
pub fn bound_hits<const N: usize>(c: &Builtin<N>) -> Option<(u64, u64)> {
    c.adaptive().map(|a| a.bound_hits())
}

/// Reads an (N,) float array of any values (NaN and ±Inf pass: the safety layer judges them);
/// only the type and shape are checked.
pub fn reading<const N: usize>(name: &str, o: &Obj<'_>) -> PyResult<V<N>> {
    if let Some(v) = crate::convert::float64_vector::<N>(o) {
        return Ok(v);
    }
    let o = &crate::convert::real_array(name, o, &format!("an array of {N} numbers"))?;
    let a: numpy::PyArrayLike1<'_, f64, numpy::AllowTypeChange> = o.extract().map_err(|_| {
        invalid(format!("{name}: expected an array of {N} numbers, got {}", crate::convert::describe(o)))
    })?;
    let v = a.as_array();
    if v.len() != N {
        return Err(invalid(format!("{name}: expected shape ({N},), got ({},)", v.len())));
    }
    Ok(V::<N>::from_iterator(v.iter().copied()))
}
