//! How a run ended, as names and sentences (the strings the binding and the MCAP status use).

use exo_core::{Divergence, Error, FrictionTerm, Status, MAX_FRICTION_SUBSTEPS};

/// A run's end as text: `status` ("ok", "diverged", "controller_error", "stopped"), the time
/// it ended early, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusInfo {
    /// "ok", "diverged", "controller_error" or "stopped".
    pub status: &'static str,
    /// Time of the divergence or controller error, s.
    pub at: Option<f64>,
    /// Why the run ended early.
    pub reason: Option<String>,
}

fn divergence_reason(reason: &Divergence<f64>) -> String {
    match reason {
        Divergence::NonFiniteState => "the plant state became non-finite".into(),
        Divergence::SpeedBound { joint, speed } => {
            format!("joint {joint} speed {speed:.3e} rad/s exceeded the speed bound")
        }
        Divergence::StiffFriction { joint, term, rate } => {
            let term = match term {
                FrictionTerm::Viscous => "viscous damping",
                FrictionTerm::Coulomb => "Coulomb friction (its slope friction / coulomb_velocity)",
            };
            format!(
                "joint {joint}'s {term} is too stiff for this dt: the friction's rate {rate:.3e} 1/s would need \
                 more than {MAX_FRICTION_SUBSTEPS} RK4 sub-steps per control period; use a smaller dt, or check \
                 the description's damping, friction and coulomb_velocity against the link's inertia"
            )
        }
        Divergence::Dynamics(Error::SingularMassMatrix) => {
            "the mass matrix lost positive definiteness".into()
        }
        Divergence::Dynamics(e) => format!("the plant dynamics failed: {e}"),
    }
}

/// A controller's error as a sentence, gains named as exo's API spells them
/// ([`crate::names::gain_name`]): the `controller_reason` of exo's own front ends.
pub fn controller_reason(e: &Error) -> String {
    match e {
        Error::InvalidGain { gain, joint } => {
            format!("invalid gain {} (joint {joint})", crate::names::gain_name(*gain))
        }
        other => format!("{other}"),
    }
}

/// Describes `status`; `controller_reason` turns a controller's error into a sentence (the
/// binding names gains as its users spell them).
pub fn describe_status(status: &Status<f64>, controller_reason: impl Fn(&Error) -> String) -> StatusInfo {
    match *status {
        Status::Completed => StatusInfo { status: "ok", at: None, reason: None },
        Status::Diverged { t, reason } => {
            StatusInfo { status: "diverged", at: Some(t), reason: Some(divergence_reason(&reason)) }
        }
        Status::ControllerError { t, error } => {
            StatusInfo { status: "controller_error", at: Some(t), reason: Some(controller_reason(&error)) }
        }
        Status::Stopped => StatusInfo { status: "stopped", at: None, reason: None },
    }
}
