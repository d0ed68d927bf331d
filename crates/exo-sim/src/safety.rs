//! The safety layer's thresholds by name: exo-core's [`SafetyConfig`] set from and read as
//! (key, value) pairs, the keys those of [`crate::names`]. The front end (the Python binding, a
//! config file reader) converts each value to the [`ThresholdKind`] of its key and calls
//! [`apply_thresholds`]; ranges are then checked by exo-core's `SafetyConfig::validate`.

use exo_core::{SVector, SafeMode, SafetyConfig};

use crate::names::{SAFETY_SCALAR_KEYS, SAFETY_VECTOR_KEYS};

/// What a threshold's value is, so that a front end knows how to read it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThresholdKind {
    /// One value per joint (or one for all joints).
    PerJoint,
    /// A whole number ≥ `min`.
    Count {
        /// The smallest allowed value.
        min: u32,
    },
    /// A finite real number in `unit`.
    Real {
        /// The unit, for messages.
        unit: &'static str,
    },
    /// True or false.
    Flag,
    /// `"hold"` or `"zero_torque"`.
    SafeMode,
}

/// A threshold's value, read by the front end according to its [`ThresholdKind`].
#[derive(Clone, Debug, PartialEq)]
pub enum ThresholdValue<const N: usize> {
    /// Per joint.
    PerJoint(SVector<f64, N>),
    /// A whole number.
    Count(u32),
    /// A real number.
    Real(f64),
    /// A flag.
    Flag(bool),
    /// A name (the safe mode).
    Text(&'static str),
    /// No value (an optional threshold that is off; hold_damping in the zero-torque mode).
    Unset,
}

/// The kind of the threshold `key`, or None for a key the safety layer does not have.
pub fn threshold_kind(key: &str) -> Option<ThresholdKind> {
    use ThresholdKind::{Count, Flag, PerJoint, Real};
    Some(match key {
        k if SAFETY_VECTOR_KEYS.contains(&k) => PerJoint,
        "hold_damping" | "hold_stiffness" => PerJoint,
        "stuck_steps" | "stale_frame_limit" => Count { min: 0 },
        "sequence_bits" => Count { min: 8 },
        "overrun_limit" | "overrun_window" | "stale_limit" | "chatter_window" | "chatter_warn"
        | "chatter_limit" => Count { min: 1 },
        "stuck_speed" => Real { unit: "rad/s" },
        "max_cycle_factor" => Real { unit: "deadlines" },
        "deadline"
        | "drift_window"
        | "velocity_check_window"
        | "control_period"
        | "min_safe_time"
        | "actuator_window" => Real { unit: "s" },
        "brake" => Flag,
        "safe_mode" => ThresholdKind::SafeMode,
        _ => return None,
    })
}

/// The message for an unknown threshold `key`, listing the allowed keys.
pub fn unknown_threshold(key: &str) -> String {
    format!(
        "SafetyLayer: unknown threshold {key:?}; expected one of {}, {}",
        SAFETY_VECTOR_KEYS.join(", "),
        SAFETY_SCALAR_KEYS.join(", ")
    )
}

/// The safe mode named `name` (`"hold"` or `"zero_torque"`), if it is one.
pub fn safe_mode_name(name: &str) -> Option<&'static str> {
    ["hold", "zero_torque"].into_iter().find(|m| *m == name)
}

/// The message for a safe mode that is not one, `given` as the front end describes it.
pub fn bad_safe_mode(given: &str) -> String {
    format!("safe_mode: expected 'hold' or 'zero_torque', got {given}")
}

/// Sets each (key, value) pair on `cfg`. A value of the wrong kind for its key, an unknown key
/// or safe mode is an error naming the key; ranges are left to `SafetyConfig::validate`.
/// `hold_damping` and `safe_mode` combine: a damping given alone keeps the current mode.
pub fn apply_thresholds<'k, const N: usize>(
    cfg: &mut SafetyConfig<f64, N>,
    pairs: impl IntoIterator<Item = (&'k str, ThresholdValue<N>)>,
) -> Result<(), String> {
    use ThresholdValue as V;
    let mut safe_mode: Option<&str> = None;
    let mut hold_damping: Option<SVector<f64, N>> = None;
    for (key, value) in pairs {
        match (key, value) {
            ("effort_limit", V::PerJoint(v)) => cfg.effort_limit = v,
            ("torque_rate_limit", V::PerJoint(v)) => cfg.torque_rate_limit = Some(v),
            ("position_lower", V::PerJoint(v)) => cfg.position_lower = v,
            ("position_upper", V::PerJoint(v)) => cfg.position_upper = v,
            ("soft_margin", V::PerJoint(v)) => cfg.soft_margin = v,
            ("soft_stiffness", V::PerJoint(v)) => cfg.soft_stiffness = v,
            ("soft_damping", V::PerJoint(v)) => cfg.soft_damping = v,
            ("velocity_limit", V::PerJoint(v)) => cfg.velocity_limit = v,
            ("velocity_soft", V::PerJoint(v)) => cfg.velocity_soft = v,
            ("velocity_damping", V::PerJoint(v)) => cfg.velocity_damping = v,
            ("position_plausible_margin", V::PerJoint(v)) => cfg.position_plausible_margin = v,
            ("velocity_plausible", V::PerJoint(v)) => cfg.velocity_plausible = v,
            ("jump_allowance", V::PerJoint(v)) => cfg.jump_allowance = v,
            ("frozen_travel", V::PerJoint(v)) => cfg.frozen_travel = v,
            ("frozen_torque_allowance", V::PerJoint(v)) => cfg.frozen_torque_allowance = v,
            ("drift_tolerance", V::PerJoint(v)) => cfg.drift_tolerance = v,
            ("velocity_check_tolerance", V::PerJoint(v)) => cfg.velocity_check_tolerance = v,
            ("hold_stiffness", V::PerJoint(v)) => cfg.hold_stiffness = v,
            ("actuator_tolerance", V::PerJoint(v)) => cfg.actuator_tolerance = v,
            ("actuator_observer_rate", V::PerJoint(v)) => cfg.actuator_observer_rate = v,
            ("sequence_bits", V::Count(n)) => cfg.sequence_bits = n,
            ("stale_frame_limit", V::Count(n)) => cfg.stale_frame_limit = n,
            ("actuator_window", V::Real(x)) => cfg.actuator_window = x,
            ("hold_damping", V::PerJoint(v)) => hold_damping = Some(v),
            ("stuck_steps", V::Count(n)) => cfg.stuck_steps = n,
            ("overrun_limit", V::Count(n)) => cfg.overrun_limit = n,
            ("overrun_window", V::Count(n)) => cfg.overrun_window = n,
            ("stale_limit", V::Count(n)) => cfg.stale_limit = n,
            ("chatter_window", V::Count(n)) => cfg.chatter_window = n,
            ("chatter_warn", V::Count(n)) => cfg.chatter_warn = n,
            ("chatter_limit", V::Count(n)) => cfg.chatter_limit = n,
            ("stuck_speed", V::Real(x)) => cfg.stuck_speed = x,
            ("deadline", V::Real(x)) => cfg.deadline = Some(x),
            ("max_cycle_factor", V::Real(x)) => cfg.max_cycle_factor = x,
            ("drift_window", V::Real(x)) => cfg.drift_window = x,
            ("velocity_check_window", V::Real(x)) => cfg.velocity_check_window = x,
            ("control_period", V::Real(x)) => cfg.control_period = Some(x),
            ("min_safe_time", V::Real(x)) => cfg.min_safe_time = x,
            ("brake", V::Flag(b)) => cfg.brake = b,
            ("safe_mode", V::Text(m)) => safe_mode = Some(m),
            (key, value) => {
                return Err(match threshold_kind(key) {
                    None => unknown_threshold(key),
                    Some(kind) => format!("{key}: expected a value of kind {kind:?}, got {value:?}"),
                })
            }
        }
    }
    let damping = hold_damping.unwrap_or(match cfg.safe_mode {
        SafeMode::HoldGravity { damping } => damping,
        SafeMode::ZeroTorque => cfg.soft_damping,
    });
    let current = match cfg.safe_mode {
        SafeMode::HoldGravity { .. } => "hold",
        SafeMode::ZeroTorque => "zero_torque",
    };
    cfg.safe_mode = match safe_mode.unwrap_or(current) {
        "hold" => SafeMode::HoldGravity { damping },
        "zero_torque" => SafeMode::ZeroTorque,
        other => return Err(bad_safe_mode(&format!("{other:?}"))),
    };
    Ok(())
}

/// Every threshold of `cfg` as (key, value), the per-joint ones first: the pairs
/// [`apply_thresholds`] takes (an off optional threshold is [`ThresholdValue::Unset`]).
pub fn threshold_values<const N: usize>(c: &SafetyConfig<f64, N>) -> Vec<(&'static str, ThresholdValue<N>)> {
    use ThresholdValue as V;
    let opt = |x: Option<f64>| x.map_or(V::Unset, V::Real);
    let (mode, damping) = match c.safe_mode {
        SafeMode::HoldGravity { damping } => ("hold", V::PerJoint(damping)),
        _ => ("zero_torque", V::Unset),
    };
    vec![
        ("effort_limit", V::PerJoint(c.effort_limit)),
        ("position_lower", V::PerJoint(c.position_lower)),
        ("position_upper", V::PerJoint(c.position_upper)),
        ("soft_margin", V::PerJoint(c.soft_margin)),
        ("soft_stiffness", V::PerJoint(c.soft_stiffness)),
        ("soft_damping", V::PerJoint(c.soft_damping)),
        ("velocity_limit", V::PerJoint(c.velocity_limit)),
        ("velocity_soft", V::PerJoint(c.velocity_soft)),
        ("velocity_damping", V::PerJoint(c.velocity_damping)),
        ("position_plausible_margin", V::PerJoint(c.position_plausible_margin)),
        ("velocity_plausible", V::PerJoint(c.velocity_plausible)),
        ("jump_allowance", V::PerJoint(c.jump_allowance)),
        ("frozen_travel", V::PerJoint(c.frozen_travel)),
        ("frozen_torque_allowance", V::PerJoint(c.frozen_torque_allowance)),
        ("drift_tolerance", V::PerJoint(c.drift_tolerance)),
        ("velocity_check_tolerance", V::PerJoint(c.velocity_check_tolerance)),
        ("hold_stiffness", V::PerJoint(c.hold_stiffness)),
        ("actuator_tolerance", V::PerJoint(c.actuator_tolerance)),
        ("actuator_observer_rate", V::PerJoint(c.actuator_observer_rate)),
        ("torque_rate_limit", c.torque_rate_limit.map_or(V::Unset, V::PerJoint)),
        ("stuck_steps", V::Count(c.stuck_steps)),
        ("stuck_speed", V::Real(c.stuck_speed)),
        ("deadline", opt(c.deadline)),
        ("overrun_limit", V::Count(c.overrun_limit)),
        ("overrun_window", V::Count(c.overrun_window)),
        ("max_cycle_factor", V::Real(c.max_cycle_factor)),
        ("stale_limit", V::Count(c.stale_limit)),
        ("sequence_bits", V::Count(c.sequence_bits)),
        ("stale_frame_limit", V::Count(c.stale_frame_limit)),
        ("actuator_window", V::Real(c.actuator_window)),
        ("drift_window", V::Real(c.drift_window)),
        ("velocity_check_window", V::Real(c.velocity_check_window)),
        ("chatter_window", V::Count(c.chatter_window)),
        ("chatter_warn", V::Count(c.chatter_warn)),
        ("chatter_limit", V::Count(c.chatter_limit)),
        ("control_period", opt(c.control_period)),
        ("min_safe_time", V::Real(c.min_safe_time)),
        ("brake", V::Flag(c.brake)),
        ("safe_mode", V::Text(mode)),
        ("hold_damping", damping),
    ]
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::names::{SAFETY_SCALAR_KEYS, SAFETY_VECTOR_KEYS};

    fn config() -> SafetyConfig<f64, 4> {
        SafetyConfig::from_model(&exo_core::exoskeleton_arm(1.75, 70.0).unwrap())
    }

    #[test]
    fn every_key_has_a_kind_and_a_value() {
        let keys: Vec<&str> = SAFETY_VECTOR_KEYS.iter().chain(&SAFETY_SCALAR_KEYS).copied().collect();
        let values = threshold_values(&config());
        assert_eq!(values.len(), keys.len());
        for k in &keys {
            assert!(threshold_kind(k).is_some(), "{k}");
            assert!(values.iter().any(|(v, _)| v == k), "{k}");
        }
        assert_eq!(threshold_kind("nope"), None);
    }

    #[test]
    fn values_round_trip() {
        let mut cfg = config();
        let set = threshold_values(&cfg).into_iter().filter(|(_, v)| *v != ThresholdValue::Unset);
        apply_thresholds(&mut cfg, set).unwrap();
        assert_eq!(cfg, config());
    }

    #[test]
    fn sets_by_name_and_names_the_bad_key() {
        let mut cfg = config();
        let v = SVector::<f64, 4>::new(1.0, 2.0, 3.0, 4.0);
        let pairs = [
            ("effort_limit", ThresholdValue::PerJoint(v)),
            ("stuck_steps", ThresholdValue::Count(7)),
            ("deadline", ThresholdValue::Real(0.5)),
            ("safe_mode", ThresholdValue::Text("zero_torque")),
        ];
        apply_thresholds(&mut cfg, pairs).unwrap();
        assert_eq!((cfg.effort_limit, cfg.stuck_steps, cfg.deadline), (v, 7, Some(0.5)));
        assert_eq!(cfg.safe_mode, SafeMode::ZeroTorque);
        let e = apply_thresholds(&mut cfg, [("effort", ThresholdValue::Real(1.0))]).unwrap_err();
        assert!(
            e.contains("unknown threshold \"effort\"") && e.contains("effort_limit, torque_rate_limit"),
            "{e}"
        );
        let e = apply_thresholds(&mut cfg, [("brake", ThresholdValue::Real(1.0))]).unwrap_err();
        assert!(e.starts_with("brake: expected a value of kind Flag"), "{e}");
        let e = apply_thresholds(&mut cfg, [("safe_mode", ThresholdValue::Text("off"))]).unwrap_err();
        assert_eq!(e, "safe_mode: expected 'hold' or 'zero_torque', got \"off\"");
    }

    #[test]
    fn hold_damping_alone_keeps_the_mode() {
        let mut cfg = config();
        let d = SVector::<f64, 4>::new(3.0, 4.0, 5.0, 6.0);
        apply_thresholds(&mut cfg, [("hold_damping", ThresholdValue::PerJoint(d))]).unwrap();
        assert_eq!(cfg.safe_mode, SafeMode::HoldGravity { damping: d });
    }
}
