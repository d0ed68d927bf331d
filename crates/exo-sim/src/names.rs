//! The names exo gives to exo-core's enums in messages and records: step inputs, model
//! parameters, gains, trajectory issues, safety thresholds and checks, and the safety
//! thresholds' keys. Defined once here for the binding, reports and Rust users alike.

use exo_core::{Check, ClearRefusal, Gain, Input, Param, Threshold, TrajectoryIssue};

/// The per-joint thresholds, as the Python API spells them.
pub const SAFETY_VECTOR_KEYS: [&str; 19] = [
    "effort_limit",
    "torque_rate_limit",
    "position_lower",
    "position_upper",
    "soft_margin",
    "soft_stiffness",
    "soft_damping",
    "velocity_limit",
    "velocity_soft",
    "velocity_damping",
    "position_plausible_margin",
    "velocity_plausible",
    "jump_allowance",
    "frozen_travel",
    "frozen_torque_allowance",
    "drift_tolerance",
    "velocity_check_tolerance",
    "actuator_tolerance",
    "actuator_observer_rate",
];

/// The scalar thresholds, the safe mode and its gains (`hold_damping`, `hold_stiffness` are per
/// joint or one value for all, like the vector keys).
pub const SAFETY_SCALAR_KEYS: [&str; 21] = [
    "stuck_steps",
    "stuck_speed",
    "deadline",
    "overrun_limit",
    "overrun_window",
    "max_cycle_factor",
    "stale_limit",
    "sequence_bits",
    "stale_frame_limit",
    "actuator_window",
    "drift_window",
    "velocity_check_window",
    "chatter_window",
    "chatter_warn",
    "chatter_limit",
    "control_period",
    "min_safe_time",
    "brake",
    "safe_mode",
    "hold_damping",
    "hold_stiffness",
];

/// The name of a step input as exo spells it (q, qd, q_ref, …).
pub fn input_name(input: Input) -> &'static str {
    match input {
        Input::Position => "q",
        Input::Velocity => "qd",
        Input::Acceleration => "qdd",
        Input::Torque => "tau",
        Input::ReferencePosition => "q_ref",
        Input::ReferenceVelocity => "qd_ref",
        Input::ReferenceAcceleration => "qdd_ref",
        Input::Time => "t",
        Input::Disturbance => "disturbance",
        _ => "input",
    }
}

/// A model parameter with its valid range, for messages.
pub fn param_name(param: Param) -> &'static str {
    match param {
        Param::NonFinite => "a non-finite number (every parameter must be finite)",
        Param::Mass => "mass (expected >= 0 kg)",
        Param::Inertia => {
            "inertia (expected a symmetric positive semi-definite 3x3 matrix whose principal moments satisfy the triangle inequality)"
        }
        Param::Axis => "axis (expected a non-zero 3-vector)",
        Param::PositionLimits => "position limits (expected lower < upper)",
        Param::VelocityLimit => "velocity limit (expected > 0 rad/s)",
        Param::EffortLimit => "effort limit (expected > 0 N·m)",
        Param::Friction => "friction (expected viscous >= 0, coulomb >= 0, coulomb_velocity > 0)",
        Param::BodyHeight => "body height (expected a finite number > 0 m)",
        Param::BodyMass => "body mass (expected a finite number > 0 kg)",
        Param::MovedInertia => {
            "moved inertia (its link and the links after it move no mass about its axis, so the mass matrix is singular: give them their masses and inertias)"
        }
        _ => "parameter",
    }
}

/// The name of a gain as exo's API spells it (lam, k_obs, kp, …).
pub fn gain_name(gain: Gain) -> &'static str {
    match gain {
        Gain::Lambda => "lam",
        Gain::Observer => "k_obs",
        Gain::Feedback => "k_l",
        Gain::Alpha => "alpha",
        Gain::AdaptationRate => "xi",
        Gain::SigmaModification => "sigma",
        Gain::Center => "centers",
        Gain::Width => "widths",
        Gain::Kp => "kp",
        Gain::Ki => "ki",
        Gain::Kd => "kd",
        Gain::Tuning => "omega/zeta",
        Gain::ComputedTorque => "kp/kd",
        Gain::HumanModel => "human-model parameter",
        Gain::DelayCompensation => "delay_compensation",
        Gain::RateLimit => "rate_limit",
        Gain::Impedance => "impedance stiffness/damping",
        Gain::AssistAsNeeded => "assist-as-needed forgetting/tunnel/bound",
        Gain::Pacing => "pacing parameter",
        _ => "gain",
    }
}

/// What is wrong with a trajectory, for messages.
pub fn trajectory_issue(issue: TrajectoryIssue) -> &'static str {
    match issue {
        TrajectoryIssue::NotIncreasing => "times must be strictly increasing",
        TrajectoryIssue::TooFew => "too few points",
        TrajectoryIssue::TooMany => "more points than the capacity",
        TrajectoryIssue::LengthMismatch => "arrays of different lengths",
        TrajectoryIssue::NonPositiveDuration => "the duration must be finite and > 0 s",
        TrajectoryIssue::Overflow => {
            "its position, velocity or acceleration overflows the float range (expected a physical \
             amplitude and frequency, or a duration long enough for the distance)"
        }
        _ => "invalid",
    }
}

/// A safety threshold with its valid range, for messages.
pub fn threshold_name(t: Threshold) -> &'static str {
    match t {
        Threshold::EffortLimit => "effort_limit (expected > 0 N·m)",
        Threshold::TorqueRateLimit => "torque_rate_limit (expected > 0 N·m/s)",
        Threshold::PositionLimits => "position_lower/position_upper (expected lower < upper, rad)",
        Threshold::SoftMargin => "soft_margin (expected >= 0 rad and at most half the joint range)",
        Threshold::SoftStiffness => "soft_stiffness (expected >= 0 N·m/rad)",
        Threshold::SoftDamping => "soft_damping (expected >= 0 N·m·s/rad)",
        Threshold::VelocityLimit => "velocity_limit (expected > 0 rad/s)",
        Threshold::VelocitySoft => "velocity_soft (expected 0 < velocity_soft <= velocity_limit, rad/s)",
        Threshold::VelocityDamping => "velocity_damping (expected >= 0 N·m·s/rad)",
        Threshold::PositionPlausible => "position_plausible_margin (expected >= 0 rad)",
        Threshold::VelocityPlausible => "velocity_plausible (expected >= velocity_limit, rad/s)",
        Threshold::JumpAllowance => "jump_allowance (expected >= 0 rad)",
        Threshold::StuckSpeed => "stuck_speed (expected > 0 rad/s)",
        Threshold::Deadline => "deadline (expected > 0 s)",
        Threshold::OverrunLimit => "overrun_limit (expected an integer >= 1)",
        Threshold::HoldDamping => "hold_damping (expected >= 0 N·m·s/rad)",
        Threshold::HoldStiffness => "hold_stiffness (expected >= 0 N·m/rad)",
        Threshold::ControlPeriod => "control_period (expected > 0 s)",
        Threshold::StaleLimit => "stale_limit (expected an integer >= 1)",
        Threshold::FrozenTravel => "frozen_travel (expected >= 0 rad)",
        Threshold::FrozenTorqueAllowance => "frozen_torque_allowance (expected >= 0 N·m)",
        Threshold::ConsistencyWindow => "drift_window/velocity_check_window (expected > 0 s)",
        Threshold::ConsistencyTolerance => "drift_tolerance/velocity_check_tolerance (expected > 0 rad)",
        Threshold::OverrunWindow => "overrun_window (expected overrun_limit <= window <= 64 cycles)",
        Threshold::MaxCycleFactor => "max_cycle_factor (expected >= 1)",
        Threshold::Chatter => {
            "chatter_window/chatter_warn/chatter_limit (expected 1 <= warn <= limit <= window <= 64 steps)"
        }
        Threshold::MinSafeTime => "min_safe_time (expected >= 0 s)",
        Threshold::SequenceBits => "sequence_bits (expected an integer from 8 to 64)",
        Threshold::ActuatorTolerance => "actuator_tolerance (expected >= 0 N·m)",
        Threshold::ActuatorWindow => "actuator_window (expected > 0 s)",
        Threshold::ActuatorObserverRate => "actuator_observer_rate (expected > 0 and <= 1000 1/s)",
        _ => "threshold",
    }
}

/// Why clearing a fault was refused, for messages.
pub fn clear_refusal(r: ClearRefusal) -> &'static str {
    match r {
        ClearRefusal::TooSoon => {
            "less than min_safe_time has passed in the safe state (or since the last implausible reading)"
        }
        ClearRefusal::OutsideEnvelope => {
            "the last reading is outside the envelope (beyond a hard position limit, or faster than velocity_soft)"
        }
        ClearRefusal::SensorNotHealthy => {
            "the last reading is implausible, or a distrusted sensor has not been seen healthy since"
        }
        ClearRefusal::NoReading => "no reading has been seen since the fault latched",
        _ => "a condition for leaving the safe state is not met",
    }
}

/// The name of a safety check (the `check` of a fault).
pub fn check_name(c: Check) -> &'static str {
    match c {
        Check::NonFinitePosition => "non_finite_position",
        Check::NonFiniteVelocity => "non_finite_velocity",
        Check::PositionImplausible => "position_implausible",
        Check::VelocityImplausible => "velocity_implausible",
        Check::PositionJump => "position_jump",
        Check::EncoderStuck => "encoder_stuck",
        Check::PositionLimit => "position_limit",
        Check::VelocityLimit => "velocity_limit",
        Check::NonFiniteReference => "non_finite_reference",
        Check::InvalidTime => "invalid_time",
        Check::Controller => "controller",
        Check::Deadline => "deadline",
        Check::StaleReading => "stale_reading",
        Check::FrozenReading => "frozen_reading",
        Check::ActuatorImplausible => "actuator_implausible",
        Check::PositionDrift => "position_drift",
        Check::VelocityInconsistent => "velocity_inconsistent",
        Check::Chatter => "chatter",
        _ => "other",
    }
}

/// `x` for a message: plain, or in exponent form when very large or small.
pub fn number(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}
