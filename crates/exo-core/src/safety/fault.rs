//! The latched fault of the safety layer: which check, which joint, when, and the value seen.

/// The check that raised a [`Fault`].
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Check {
    /// A position reading was NaN or infinite (sensor plausibility).
    NonFinitePosition,
    /// A velocity reading was NaN or infinite (sensor plausibility).
    NonFiniteVelocity,
    /// A position reading beyond a hard limit by more than `position_plausible_margin`:
    /// physically impossible, a sensor fault.
    PositionImplausible,
    /// A velocity reading above `velocity_plausible`: physically impossible, a sensor fault.
    VelocityImplausible,
    /// |q_k − q_{k−1}| larger than possible within dt (`velocity_plausible`·dt + allowance).
    PositionJump,
    /// The encoder repeated its value for `stuck_steps` steps under commanded motion.
    EncoderStuck,
    /// The joint passed its hard position limit: protective stop.
    PositionLimit,
    /// The joint passed its hard velocity limit: protective stop.
    VelocityLimit,
    /// The reference (q_d, q̇_d, q̈_d) was not finite.
    NonFiniteReference,
    /// The time t was not finite, or dt not finite and > 0.
    InvalidTime,
    /// The wrapped controller returned an error or a non-finite torque.
    Controller,
    /// The watchdog saw `overrun_limit` deadline overruns within `overrun_window` cycles, or
    /// one cycle longer than `max_cycle_factor` × deadline (value: the cycle time, s).
    Deadline,
    /// The caller's sequence counter did not advance for `stale_limit` readings, or went
    /// backwards; or, without a counter, the whole frame repeated exactly for
    /// `stale_frame_limit` readings: the whole reading is stale (value: the stale count, 0 if
    /// backwards).
    StaleReading,
    /// The position reading did not change while the model predicts more than `frozen_travel`
    /// of motion from the change of the applied torque (value: the predicted travel, rad).
    FrozenReading,
    /// Over `drift_window`, the position change and the integrated velocity disagree by more
    /// than `drift_tolerance`: a drifting position reading (value: the disagreement, rad).
    PositionDrift,
    /// Over `velocity_check_window`, the velocity reading is inconsistent with the position's
    /// change by more than `velocity_check_tolerance` (value: the disagreement, rad).
    VelocityInconsistent,
    /// The motion does not follow the commanded torque: the momentum observer's residual (the
    /// torque the plant felt beyond the commanded one) changed by more than
    /// `actuator_tolerance` within `actuator_window` — an actuator frozen, late or not applying
    /// the command (value: the change, N·m).
    ActuatorImplausible,
    /// The wanted torque reversed sign at the effort limit `chatter_limit` times within
    /// `chatter_window` steps (value: the number of reversals).
    Chatter,
}

impl Check {
    /// Whether the check is about one joint ([`Fault::joint`] names it); false for the checks
    /// of the whole step (time, controller, deadline, a stale reading).
    pub const fn per_joint(self) -> bool {
        !matches!(self, Self::InvalidTime | Self::Controller | Self::Deadline | Self::StaleReading)
    }
}

/// A latched fault of [`crate::SafetyLayer`] (small, `Copy`, numeric fields only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault<T> {
    /// Which check tripped.
    pub check: Check,
    /// Joint index (0-based); 0 for checks that are not per joint (time, controller, deadline).
    pub joint: usize,
    /// Time of the step that tripped, s (the last finite time if t itself was not finite).
    pub time: T,
    /// The offending value: the reading (rad, rad/s), the jump (rad), the repeat count, the
    /// cycle time (s), dt (s), or 0 for a controller error. May be non-finite for a non-finite
    /// reading.
    pub value: T,
}
