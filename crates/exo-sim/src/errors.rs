//! exo-core's errors explained for people: a class (a bad argument, a bad model, a failure while
//! running) and a message with the failing call or argument in front. The binding maps the class
//! to its exception; a Rust front end can print the message as it is.

use exo_core::Error;

use crate::names::{
    clear_refusal, gain_name, input_name, number, param_name, threshold_name, trajectory_issue,
};

/// What kind of failure an exo-core error is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorClass {
    /// A bad argument: shape, range, finiteness, a limit that may not be loosened.
    Validation,
    /// An invalid arm model (a parameter out of range).
    Model,
    /// A failure while running: a singular mass matrix, a refused fault clear, a non-finite output.
    Simulation,
}

/// The bare key of a threshold (its name without the expected range).
fn threshold_key(t: exo_core::Threshold) -> &'static str {
    threshold_name(t).split(" (").next().unwrap_or("threshold")
}

/// A cuff parameter as exo.Cuff names it, with what it must be.
fn cuff_param(p: exo_core::CuffParam) -> &'static str {
    use exo_core::CuffParam as P;
    match p {
        P::DeviceLink => "device_link (a link of the device)",
        P::HumanLink => "human_link (a link of the human arm)",
        P::Position => "position (finite, m)",
        P::Stiffness => "stiffness (finite, >= 0 N/m)",
        P::Damping => "damping (finite, >= 0 N·s/m)",
        P::RotationalStiffness => "rotational_stiffness (finite, >= 0 N·m/rad)",
        P::RotationalDamping => "rotational_damping (finite, >= 0 N·m·s/rad)",
        P::ForceLimit => "force_limit (finite, > 0 N)",
        _ => "a parameter",
    }
}

/// `e` from `context` (the call or argument that failed) as its class and a message naming the
/// input, parameter, gain, threshold or joint involved.
pub fn explain(context: &str, e: Error) -> (ErrorClass, String) {
    use ErrorClass::{Model, Simulation, Validation};
    match e {
        Error::NonFinite { input, index } => (
            Validation,
            format!(
                "{context}: {} must be finite, got a non-finite value at index {index}",
                input_name(input)
            ),
        ),
        Error::InvalidParameter { joint, param } => {
            (Model, format!("{context}: joint {joint} has an invalid {}", param_name(param)))
        }
        Error::InvalidGain { gain, joint } => (
            Validation,
            format!("{context}: {} (element {joint}) must be finite and in its valid range", gain_name(gain)),
        ),
        Error::InvalidTimeStep => (Validation, format!("{context}: dt must be finite and > 0")),
        Error::SingularMassMatrix => {
            (Simulation, format!("{context}: the mass matrix is not positive definite here"))
        }
        Error::InvalidTrajectory { issue, index } => (
            Validation,
            format!("{context}: invalid trajectory: {} (element {index})", trajectory_issue(issue)),
        ),
        Error::InvalidThreshold { threshold, joint } => {
            (Validation, format!("{context}: invalid {} at joint {joint}", threshold_name(threshold)))
        }
        Error::LimitBeyondModel { threshold, joint, given, model } => (
            Validation,
            format!(
                "{context}: {} of joint {joint} is {}, beyond the model's limit {}; a safety limit may only tighten the model's (URDF) limits",
                threshold_key(threshold),
                number(given),
                number(model)
            ),
        ),
        Error::LimitLoosened { threshold, joint } => (
            Validation,
            format!(
                "{context}: {} of joint {joint} would be loosened; limits may only be tightened at run time (build a new SafetyLayer to loosen them)",
                threshold_key(threshold)
            ),
        ),
        Error::UnstableHold { joint, margin, required } => (
            Validation,
            format!(
                "{context}: the safe-state hold of joint {joint} would chatter or diverge at control_period: stability margin {margin:.3}, required {required:.3}; lower hold_stiffness, hold_damping or the soft-zone gains, or the period"
            ),
        ),
        Error::ClearRefused { reason, joint } => (
            Simulation,
            format!("{context}: the fault cannot be cleared yet (joint {joint}): {}", clear_refusal(reason)),
        ),
        Error::InvalidCuff { cuff, param } => {
            (Validation, format!("{context}: cuffs[{cuff}]: expected {}", cuff_param(param)))
        }
        other => (Simulation, format!("{context}: {other}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exo_core::{Gain, Threshold};

    #[test]
    fn each_class_names_its_context_and_subject() {
        let (class, m) = explain("RbfnnDob", Error::InvalidGain { gain: Gain::Lambda, joint: 2 });
        assert_eq!(class, ErrorClass::Validation);
        assert!(m.starts_with("RbfnnDob: ") && m.contains("element 2"), "{m}");
        let (class, m) = explain("simulate", Error::SingularMassMatrix);
        assert_eq!(class, ErrorClass::Simulation);
        assert!(m.contains("not positive definite"), "{m}");
        let (class, m) =
            explain("set_config", Error::InvalidThreshold { threshold: Threshold::EffortLimit, joint: 1 });
        assert_eq!(class, ErrorClass::Validation);
        assert!(m.starts_with("set_config: invalid effort_limit") && m.ends_with("at joint 1"), "{m}");
        let cuff = Error::InvalidCuff { cuff: 2, param: exo_core::CuffParam::Damping };
        assert_eq!(
            explain("CoupledPlant", cuff),
            (ErrorClass::Validation, "CoupledPlant: cuffs[2]: expected damping (finite, >= 0 N·s/m)".into())
        );
    }
}
