//! The safety layer of exo-core behind `exo._core.Controller.safety_layer`: threshold parsing
//! and validation, the fault as a dict, the adaptation bounds of the RBFNN controller.

use exo_core::{Error, Fault, SafeMode, SafetyConfig, SafetyLayer};
use exo_sim::names::{check_name, threshold_name};
/// The per-joint and the scalar safety thresholds' keys (exo-sim's, named as the binding exports them).
pub use exo_sim::names::{SAFETY_SCALAR_KEYS as SCALAR_KEYS, SAFETY_VECTOR_KEYS as VECTOR_KEYS};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::controller::Builtin;
use crate::convert::{scalar_or_vector, to_py1};
use crate::errors::{core_err, invalid};

type V<const N: usize> = exo_core::SVector<f64, N>;

fn count(name: &str, obj: &Bound<'_, PyAny>, min: u32) -> PyResult<u32> {
    let bad =
        || invalid(format!("{name}: expected an integer >= {min}, got {}", crate::convert::describe(obj)));
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad());
    }
    let n: i64 = obj.extract().map_err(|_| bad())?;
    u32::try_from(n).ok().filter(|n| *n >= min).ok_or_else(bad)
}

/// A finite real number for threshold `name`, in `unit`.
fn real(name: &str, v: &Bound<'_, PyAny>, unit: &str) -> PyResult<f64> {
    crate::convert::scalar(name, v, unit)
}

/// Maps a threshold error of the core to a validation error naming the threshold.
fn threshold_err(context: &str, e: Error) -> PyErr {
    match e {
        Error::InvalidThreshold { threshold, joint } => {
            invalid(format!("{context}: invalid {} at joint {joint}", threshold_name(threshold)))
        }
        other => core_err(context, other),
    }
}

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
    cfg.validate().map_err(|e| threshold_err("SafetyLayer", e))?;
    Ok(cfg)
}

/// Sets the keys of `d` on `cfg` (None values keep the current one); unknown keys, bad types
/// and shapes raise. Ranges are checked by the core afterwards.
pub fn apply<const N: usize>(cfg: &mut SafetyConfig<f64, N>, d: &Bound<'_, PyDict>) -> PyResult<()> {
    let mut safe_mode: Option<String> = None;
    let mut hold_damping: Option<V<N>> = None;
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| invalid("SafetyLayer: threshold names must be strings"))?;
        if v.is_none() {
            continue;
        }
        let vec = |name: &str| scalar_or_vector::<N>(name, &v);
        match key.as_str() {
            "effort_limit" => cfg.effort_limit = vec("effort_limit")?,
            "torque_rate_limit" => cfg.torque_rate_limit = Some(vec("torque_rate_limit")?),
            "position_lower" => cfg.position_lower = vec("position_lower")?,
            "position_upper" => cfg.position_upper = vec("position_upper")?,
            "soft_margin" => cfg.soft_margin = vec("soft_margin")?,
            "soft_stiffness" => cfg.soft_stiffness = vec("soft_stiffness")?,
            "soft_damping" => cfg.soft_damping = vec("soft_damping")?,
            "velocity_limit" => cfg.velocity_limit = vec("velocity_limit")?,
            "velocity_soft" => cfg.velocity_soft = vec("velocity_soft")?,
            "velocity_damping" => cfg.velocity_damping = vec("velocity_damping")?,
            "position_plausible_margin" => cfg.position_plausible_margin = vec("position_plausible_margin")?,
            "velocity_plausible" => cfg.velocity_plausible = vec("velocity_plausible")?,
            "jump_allowance" => cfg.jump_allowance = vec("jump_allowance")?,
            "frozen_travel" => cfg.frozen_travel = vec("frozen_travel")?,
            "frozen_torque_allowance" => cfg.frozen_torque_allowance = vec("frozen_torque_allowance")?,
            "drift_tolerance" => cfg.drift_tolerance = vec("drift_tolerance")?,
            "velocity_check_tolerance" => cfg.velocity_check_tolerance = vec("velocity_check_tolerance")?,
            "stuck_steps" => cfg.stuck_steps = count("stuck_steps", &v, 0)?,
            "stuck_speed" => cfg.stuck_speed = real("stuck_speed", &v, "rad/s")?,
            "deadline" => cfg.deadline = Some(real("deadline", &v, "s")?),
            "overrun_limit" => cfg.overrun_limit = count("overrun_limit", &v, 1)?,
            "overrun_window" => cfg.overrun_window = count("overrun_window", &v, 1)?,
            "max_cycle_factor" => cfg.max_cycle_factor = real("max_cycle_factor", &v, "deadlines")?,
            "stale_limit" => cfg.stale_limit = count("stale_limit", &v, 1)?,
            "drift_window" => cfg.drift_window = real("drift_window", &v, "s")?,
            "velocity_check_window" => cfg.velocity_check_window = real("velocity_check_window", &v, "s")?,
            "chatter_window" => cfg.chatter_window = count("chatter_window", &v, 1)?,
            "chatter_warn" => cfg.chatter_warn = count("chatter_warn", &v, 1)?,
            "chatter_limit" => cfg.chatter_limit = count("chatter_limit", &v, 1)?,
            "control_period" => cfg.control_period = Some(real("control_period", &v, "s")?),
            "min_safe_time" => cfg.min_safe_time = real("min_safe_time", &v, "s")?,
            "brake" => {
                if !v.is_instance_of::<pyo3::types::PyBool>() {
                    return Err(invalid(format!(
                        "brake: expected True or False, got {}",
                        crate::convert::describe(&v)
                    )));
                }
                cfg.brake = v.extract()?;
            }
            "hold_stiffness" => cfg.hold_stiffness = vec("hold_stiffness")?,
            "safe_mode" => {
                safe_mode = Some(v.extract().map_err(|_| {
                    invalid(format!(
                        "safe_mode: expected 'hold' or 'zero_torque', got {}",
                        crate::convert::describe(&v)
                    ))
                })?)
            }
            "hold_damping" => hold_damping = Some(vec("hold_damping")?),
            other => {
                return Err(invalid(format!(
                    "SafetyLayer: unknown threshold {other:?}; expected one of {}, {}",
                    VECTOR_KEYS.join(", "),
                    SCALAR_KEYS.join(", ")
                )))
            }
        }
    }
    let damping = hold_damping.unwrap_or(match cfg.safe_mode {
        SafeMode::HoldGravity { damping } => damping,
        SafeMode::ZeroTorque => cfg.soft_damping,
    });
    let hold = match cfg.safe_mode {
        SafeMode::HoldGravity { .. } => "hold",
        SafeMode::ZeroTorque => "zero_torque",
    };
    cfg.safe_mode = match safe_mode.as_deref().unwrap_or(hold) {
        "hold" => SafeMode::HoldGravity { damping },
        "zero_torque" => SafeMode::ZeroTorque,
        other => return Err(invalid(format!("safe_mode: expected 'hold' or 'zero_torque', got {other:?}"))),
    };
    Ok(())
}

/// Tightens the thresholds of the layer in `c` with the keys of `d`: validated as on
/// construction, and refused if a limit would be loosened; nothing changes on error.
pub fn set_config<const N: usize>(c: &mut Builtin<N>, d: &Bound<'_, PyDict>) -> PyResult<()> {
    let Builtin::Safe(l) = c else {
        return Err(invalid("set_config: only a SafetyLayer has thresholds"));
    };
    let mut cfg = *l.config();
    apply(&mut cfg, d)?;
    cfg.validate().map_err(|e| threshold_err("set_config", e))?;
    l.set_config(cfg).map_err(|e| threshold_err("set_config", e))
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
        SafetyLayer::new(controller.clone(), *nominal, cfg).map_err(|e| threshold_err("SafetyLayer", e))?;
    Ok(Builtin::Safe(Box::new(layer)))
}

/// The fault as {"check", "joint", "time", "value"}.
pub fn fault_dict<'py>(py: Python<'py>, f: &Fault<f64>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("check", check_name(f.check))?;
    d.set_item("joint", f.joint)?;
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
    let vectors: [(&str, &V<N>); 17] = [
        ("effort_limit", &c.effort_limit),
        ("position_lower", &c.position_lower),
        ("position_upper", &c.position_upper),
        ("soft_margin", &c.soft_margin),
        ("soft_stiffness", &c.soft_stiffness),
        ("soft_damping", &c.soft_damping),
        ("velocity_limit", &c.velocity_limit),
        ("velocity_soft", &c.velocity_soft),
        ("velocity_damping", &c.velocity_damping),
        ("position_plausible_margin", &c.position_plausible_margin),
        ("velocity_plausible", &c.velocity_plausible),
        ("jump_allowance", &c.jump_allowance),
        ("frozen_travel", &c.frozen_travel),
        ("frozen_torque_allowance", &c.frozen_torque_allowance),
        ("drift_tolerance", &c.drift_tolerance),
        ("velocity_check_tolerance", &c.velocity_check_tolerance),
        ("hold_stiffness", &c.hold_stiffness),
    ];
    for (k, v) in vectors {
        d.set_item(k, to_py1(py, v))?;
    }
    d.set_item("torque_rate_limit", c.torque_rate_limit.map(|r| to_py1(py, &r)))?;
    d.set_item("stuck_steps", c.stuck_steps)?;
    d.set_item("stuck_speed", c.stuck_speed)?;
    d.set_item("deadline", c.deadline)?;
    d.set_item("overrun_limit", c.overrun_limit)?;
    d.set_item("overrun_window", c.overrun_window)?;
    d.set_item("max_cycle_factor", c.max_cycle_factor)?;
    d.set_item("stale_limit", c.stale_limit)?;
    d.set_item("drift_window", c.drift_window)?;
    d.set_item("velocity_check_window", c.velocity_check_window)?;
    d.set_item("chatter_window", c.chatter_window)?;
    d.set_item("chatter_warn", c.chatter_warn)?;
    d.set_item("chatter_limit", c.chatter_limit)?;
    d.set_item("control_period", c.control_period)?;
    d.set_item("min_safe_time", c.min_safe_time)?;
    d.set_item("brake", c.brake)?;
    match &c.safe_mode {
        SafeMode::HoldGravity { damping } => {
            d.set_item("safe_mode", "hold")?;
            d.set_item("hold_damping", to_py1(py, damping))?;
        }
        _ => {
            d.set_item("safe_mode", "zero_torque")?;
            d.set_item("hold_damping", py.None())?;
        }
    }
    Ok(d)
}

/// Sets the adaptation bounds of an RBFNN controller (None disables a bound).
pub fn set_bounds<const N: usize>(
    c: &mut Builtin<N>,
    weight: Option<&Bound<'_, PyAny>>,
    disturbance: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let parse = |name: &str, o: Option<&Bound<'_, PyAny>>| -> PyResult<Option<V<N>>> {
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
pub fn reading<const N: usize>(name: &str, o: &Bound<'_, PyAny>) -> PyResult<V<N>> {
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
