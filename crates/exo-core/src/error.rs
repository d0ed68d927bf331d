//! The one error type of the core: small, `Copy`, with numeric fields only.

use core::fmt;

/// Everything that can go wrong in exo-core.
///
/// Numeric fields say *which* element was wrong (a joint index, a value), so that the
/// binding can build a message naming the argument; the core never allocates a string.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Error {
    /// An input that must be finite was NaN or infinite. `index` is the element.
    NonFinite {
        /// Which input (see [`Input`]).
        input: Input,
        /// Element index within that input.
        index: usize,
    },
    /// A model parameter is outside its valid range.
    InvalidParameter {
        /// Joint index (0-based) the parameter belongs to.
        joint: usize,
        /// Which parameter (see [`Param`]).
        param: Param,
    },
    /// The mass matrix was not positive definite at this configuration (Cholesky failed).
    SingularMassMatrix,
    /// A gain or setting is outside its valid range (zero, negative, non-finite).
    InvalidGain {
        /// Which gain (see [`Gain`]).
        gain: Gain,
        /// Joint index, or 0 for scalar settings.
        joint: usize,
    },
    /// The time step `dt` was not finite and strictly positive.
    InvalidTimeStep,
    /// A simulation setting is outside its valid range (see [`Setting`]).
    InvalidSetting {
        /// Which setting.
        setting: Setting,
    },
    /// A computed result (a torque, a state update) would not be finite; nothing was changed.
    NonFiniteOutput,
    /// A const-generic dimension does not match what a setting requires (e.g. the RBF input
    /// size `IN` for the chosen network input).
    DimensionMismatch {
        /// The dimension required.
        expected: usize,
        /// The dimension given.
        found: usize,
    },
    /// A threshold of the safety layer is outside its valid range (see [`Threshold`]).
    InvalidThreshold {
        /// Which threshold.
        threshold: Threshold,
        /// Joint index, or 0 for scalar thresholds.
        joint: usize,
    },
    /// A limit of the safety layer is looser than the model's (URDF) limit for that joint: a
    /// layer may only tighten what the actuator and the mechanism allow.
    LimitBeyondModel {
        /// Which limit ([`Threshold::EffortLimit`], [`Threshold::VelocityLimit`] or
        /// [`Threshold::PositionLimits`]).
        threshold: Threshold,
        /// Joint index.
        joint: usize,
        /// The configured value (N·m, rad/s or rad).
        given: f64,
        /// The model's limit it exceeds (same unit).
        model: f64,
    },
    /// A run-time change of the safety layer's configuration would loosen a limit (a larger
    /// effort, velocity or rate limit, or a wider position range); limits may only be tightened.
    LimitLoosened {
        /// Which limit.
        threshold: Threshold,
        /// Joint index.
        joint: usize,
    },
    /// The hold of the safe state would not be stable (it would chatter or diverge) at the
    /// control period: the discrete-time stability margin of the joint's hold loop is below the
    /// required one (see `SafetyConfig::control_period`).
    UnstableHold {
        /// Joint index.
        joint: usize,
        /// The margin found, 1 − (a + 2b)/4 with a = dt²·k/m, b = dt·d/m (1 = no feedback,
        /// ≤ 0 = unstable).
        margin: f64,
        /// The margin required ([`crate::HOLD_STABILITY_MARGIN`]).
        required: f64,
    },
    /// [`crate::SafetyLayer::clear_fault`] refused: the conditions for leaving the safe state
    /// are not met (see [`ClearRefusal`]).
    ClearRefused {
        /// Which condition failed.
        reason: ClearRefusal,
        /// Joint index, or 0 for conditions that are not per joint.
        joint: usize,
    },
    /// A trajectory's times or sample counts are invalid (see [`TrajectoryIssue`]).
    InvalidTrajectory {
        /// What is wrong.
        issue: TrajectoryIssue,
        /// The element concerned: the first time that is not greater than its predecessor, or
        /// the number of points given (for counts).
        index: usize,
    },
    /// A parameter of a hardware model (encoder, velocity estimator, actuator; see
    /// [`HardwareParam`]) is outside its valid range.
    InvalidHardware {
        /// Which parameter.
        param: HardwareParam,
    },
    /// A parameter of a cuff of a coupled plant (see [`crate::CuffParam`], `docs/coupled.md`)
    /// is outside its valid range.
    InvalidCuff {
        /// Cuff index (0-based).
        cuff: usize,
        /// Which parameter.
        param: crate::CuffParam,
    },
}

/// Names a parameter of the hardware models (`crate::hardware`), for [`Error::InvalidHardware`].
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HardwareParam {
    /// Encoder resolution: bits in 1..=32, or a finite resolution ≥ 0 rad per count.
    EncoderResolution,
    /// Encoder noise standard deviation (finite, ≥ 0 rad).
    PositionNoise,
    /// Encoder offset (finite, rad).
    Offset,
    /// Dropout probability per sample (finite, in [0, 1)).
    Dropout,
    /// A delay in samples (at most `MAX_DELAY_SAMPLES`).
    Delay,
    /// A velocity estimator's cutoff or bandwidth (finite, > 0 Hz).
    EstimatorBandwidth,
    /// Levant's Lipschitz constant L (finite, > 0 rad/s²).
    Lipschitz,
    /// The current-loop bandwidth (finite, > 0 Hz).
    CurrentLoopBandwidth,
    /// Torque resolution (finite, ≥ 0 N·m per LSB).
    TorqueResolution,
    /// Torque noise standard deviation (finite, ≥ 0 N·m).
    TorqueNoise,
    /// Cogging ripple: amplitudes finite and ≥ 0 N·m, periods per revolution finite and ≥ 0.
    Ripple,
}

/// What is wrong with a trajectory, for [`Error::InvalidTrajectory`].
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryIssue {
    /// Times must be strictly increasing; `index` is the first that is not.
    NotIncreasing,
    /// Fewer points than required (2 for a spline, 1 for samples); `index` is the number given.
    TooFew,
    /// More points than the capacity `M`; `index` is the number given.
    TooMany,
    /// The arrays have different lengths; `index` is the length of the first that differs
    /// from the times.
    LengthMismatch,
    /// A duration must be finite and > 0 s.
    NonPositiveDuration,
    /// The trajectory's position, velocity or acceleration would overflow the float range at
    /// some time (a huge amplitude or frequency, or a distance covered in a duration so short
    /// that distance / duration² overflows): refused so that sampling never returns NaN or ±∞.
    /// `index` is the joint.
    Overflow,
}

/// Why a latched fault may not be cleared yet, for [`Error::ClearRefused`].
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClearRefusal {
    /// Less than `min_safe_time` has passed in the safe state (or since the last implausible
    /// reading seen in it).
    TooSoon,
    /// The last reading is outside the envelope: beyond a hard position limit, or faster than
    /// `velocity_soft`.
    OutsideEnvelope,
    /// The last reading is not plausible, or a sensor of this joint has not been seen healthy
    /// (changing, counter advancing) since it was distrusted.
    SensorNotHealthy,
    /// No reading has been seen since the fault latched.
    NoReading,
}

/// Names an input vector of a function, for [`Error::NonFinite`].
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// Joint positions q.
    Position,
    /// Joint velocities q̇.
    Velocity,
    /// Joint accelerations q̈.
    Acceleration,
    /// Joint torques τ.
    Torque,
    /// Reference position q_d.
    ReferencePosition,
    /// Reference velocity q̇_d.
    ReferenceVelocity,
    /// Reference acceleration q̈_d.
    ReferenceAcceleration,
    /// Time t.
    Time,
    /// An external disturbance torque.
    Disturbance,
    /// A signal passed between core blocks (Φ, α∘z, ω̂ᵀΦ, the diagonal M_k).
    Signal,
}

/// Names a simulation setting, for [`Error::InvalidSetting`].
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    /// RK4 sub-steps per control period (must be ≥ 1).
    Substeps,
    /// Simulated duration (must be finite and ≥ dt).
    Duration,
    /// Divergence speed bound (must be finite and > 0).
    SpeedBound,
    /// Hard-stop settings ([`crate::HardStop`]: step fraction in (0, 1], damping ratio ≥ 0).
    HardStop,
    /// Brake settings ([`crate::Brake`]: engage time and holding torques finite and ≥ 0, the
    /// RK4 step finite and > 0).
    Brake,
    /// A rehabilitation mode asked of a controller that has none (only
    /// [`crate::ModalController`] runs modes other than tracking).
    Mode,
}

/// Names a model parameter, for [`Error::InvalidParameter`].
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    /// A number of the joint is NaN or infinite.
    NonFinite,
    /// Link mass (must be ≥ 0).
    Mass,
    /// Link inertia (must be symmetric positive semi-definite and satisfy the triangle inequality).
    Inertia,
    /// Joint axis (must be non-zero).
    Axis,
    /// Position limits (lower must be < upper).
    PositionLimits,
    /// Velocity limit (must be > 0).
    VelocityLimit,
    /// Effort limit (must be > 0).
    EffortLimit,
    /// Friction coefficients (must be ≥ 0).
    Friction,
    /// Body height of an anthropometric model (must be finite and > 0 m).
    BodyHeight,
    /// Mass and inertia the joint moves: its link and the links after it must give the joint
    /// some inertia about its axis, else the mass matrix M(q) is singular (checked at the middle
    /// of the joint ranges).
    MovedInertia,
    /// Body mass of an anthropometric model (must be finite and > 0 kg).
    BodyMass,
}

/// Names a controller gain, for [`Error::InvalidGain`].
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gain {
    /// Λ of eq. (15).
    Lambda,
    /// Observer gain K of eq. (50).
    Observer,
    /// Feedback gain K_l of eq. (58).
    Feedback,
    /// α of eq. (58).
    Alpha,
    /// Adaptation rate Ξ of eq. (59).
    AdaptationRate,
    /// σ-modification of eq. (59).
    SigmaModification,
    /// RBF centre.
    Center,
    /// RBF width.
    Width,
    /// PID proportional gain.
    Kp,
    /// PID integral gain.
    Ki,
    /// PID derivative gain.
    Kd,
    /// A natural frequency or damping ratio of a tuning rule.
    Tuning,
    /// Computed-torque gains.
    ComputedTorque,
    /// A parameter of a human-torque model (stiffness, damping, fraction, delay, friction, speed).
    HumanModel,
    /// The delay compensation of [`crate::RbfnnDob::set_delay_compensation`] (samples, at most
    /// [`crate::MAX_DELAY_SAMPLES`]).
    DelayCompensation,
    /// The torque-rate limit of bumpless mode switching (N·m/s, finite and > 0).
    RateLimit,
    /// An impedance-mode stiffness or damping (finite and ≥ 0).
    Impedance,
    /// An assist-as-needed parameter: forgetting factor, tunnel width or assistance bound.
    AssistAsNeeded,
    /// A parameter of the patient-paced reference (rates, gain).
    Pacing,
}

/// Names a threshold of [`crate::SafetyConfig`], for [`Error::InvalidThreshold`].
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Threshold {
    /// `effort_limit` (finite, > 0 N·m).
    EffortLimit,
    /// `torque_rate_limit` (finite, > 0 N·m/s).
    TorqueRateLimit,
    /// `position_lower` / `position_upper` (finite, lower < upper, rad).
    PositionLimits,
    /// `soft_margin` (finite, ≥ 0, at most half the range, rad).
    SoftMargin,
    /// `soft_stiffness` (finite, ≥ 0 N·m/rad).
    SoftStiffness,
    /// `soft_damping` (finite, ≥ 0 N·m·s/rad).
    SoftDamping,
    /// `velocity_limit` (finite, > 0 rad/s).
    VelocityLimit,
    /// `velocity_soft` (finite, 0 < soft ≤ limit, rad/s).
    VelocitySoft,
    /// `velocity_damping` (finite, ≥ 0 N·m·s/rad).
    VelocityDamping,
    /// `position_plausible_margin` (finite, ≥ 0 rad).
    PositionPlausible,
    /// `velocity_plausible` (finite, ≥ velocity_limit, rad/s).
    VelocityPlausible,
    /// `jump_allowance` (finite, ≥ 0 rad).
    JumpAllowance,
    /// `stuck_speed` (finite, > 0 rad/s).
    StuckSpeed,
    /// `deadline` (finite, > 0 s).
    Deadline,
    /// `overrun_limit` (≥ 1).
    OverrunLimit,
    /// The damping of [`crate::SafeMode::HoldGravity`] (finite, ≥ 0 N·m·s/rad).
    HoldDamping,
    /// `hold_stiffness` (finite, ≥ 0 N·m/rad).
    HoldStiffness,
    /// `control_period` (finite, > 0 s).
    ControlPeriod,
    /// `stale_limit` (≥ 1).
    StaleLimit,
    /// `frozen_travel` (finite, ≥ 0 rad).
    FrozenTravel,
    /// `frozen_torque_allowance` (finite, ≥ 0 N·m).
    FrozenTorqueAllowance,
    /// `drift_window` / `velocity_check_window` (finite, > 0 s).
    ConsistencyWindow,
    /// `drift_tolerance` / `velocity_check_tolerance` (finite, > 0 rad).
    ConsistencyTolerance,
    /// `overrun_window` (overrun_limit ≤ window ≤ 64 cycles).
    OverrunWindow,
    /// `max_cycle_factor` (finite, ≥ 1).
    MaxCycleFactor,
    /// `chatter_window`, `chatter_warn`, `chatter_limit` (1 ≤ warn ≤ limit ≤ window ≤ 64).
    Chatter,
    /// `min_safe_time` (finite, ≥ 0 s).
    MinSafeTime,
    /// `sequence_bits` (8 – 64).
    SequenceBits,
    /// `actuator_tolerance` (finite, ≥ 0 N·m).
    ActuatorTolerance,
    /// `actuator_window` (finite, > 0 s).
    ActuatorWindow,
    /// `actuator_observer_rate` (finite, > 0, ≤ `ACTUATOR_OBSERVER_RATE_LIMIT` 1/s).
    ActuatorObserverRate,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NonFinite { input, index } => {
                write!(f, "{input:?} element {index} is not finite")
            }
            Error::InvalidParameter { joint, param } => {
                write!(f, "joint {joint}: invalid {param:?}")
            }
            Error::SingularMassMatrix => f.write_str("mass matrix is not positive definite"),
            Error::InvalidGain { gain, joint } => {
                write!(f, "gain {gain:?} (joint {joint}) must be finite and positive")
            }
            Error::InvalidTimeStep => f.write_str("dt must be finite and > 0"),
            Error::InvalidSetting { setting } => write!(f, "invalid simulation setting {setting:?}"),
            Error::NonFiniteOutput => f.write_str("the result would not be finite; state unchanged"),
            Error::DimensionMismatch { expected, found } => {
                write!(f, "dimension {found} given where {expected} is required")
            }
            Error::InvalidTrajectory { issue, index } => {
                write!(f, "invalid trajectory: {issue:?} (element {index})")
            }
            Error::InvalidThreshold { threshold, joint } => {
                write!(f, "safety threshold {threshold:?} (joint {joint}) is outside its valid range")
            }
            Error::LimitBeyondModel { threshold, joint, given, model } => write!(
                f,
                "safety limit {threshold:?} of joint {joint} is {given:?}, beyond the model's limit {model:?}"
            ),
            Error::LimitLoosened { threshold, joint } => write!(
                f,
                "safety limit {threshold:?} of joint {joint} would be loosened; limits may only be tightened"
            ),
            Error::UnstableHold { joint, margin, required } => write!(
                f,
                "the safe-state hold of joint {joint} is not stable at the control period: \
                 stability margin {margin:.3}, required {required:.3} (lower hold_stiffness, \
                 hold_damping or the soft-zone gains, or the period)"
            ),
            Error::ClearRefused { reason, joint } => {
                write!(f, "the fault cannot be cleared yet: {reason:?} (joint {joint})")
            }
            Error::InvalidHardware { param } => {
                write!(f, "hardware parameter {param:?} is outside its valid range")
            }
            Error::InvalidCuff { cuff, param } => {
                write!(f, "cuff {cuff}: {param:?} is outside its valid range")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Error {}

/// Returns `Err(InvalidTimeStep)` unless the period `dt` (s) is finite and > 0.
pub(crate) fn check_time_step<T: nalgebra::RealField + Copy>(dt: T) -> Result<(), Error> {
    if dt.is_finite() && dt > T::zero() {
        Ok(())
    } else {
        Err(Error::InvalidTimeStep)
    }
}

/// Returns `Err(NonFinite)` naming the first non-finite element of `v`.
pub(crate) fn check_finite<T: nalgebra::RealField + Copy, const N: usize>(
    v: &nalgebra::SVector<T, N>,
    input: Input,
) -> Result<(), Error> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(Error::NonFinite { input, index }),
        None => Ok(()),
    }
}

/// Returns `Err(InvalidGain { gain, joint })` naming the first joint of `v` that is not finite
/// and > 0.
pub(crate) fn check_positive_gain<T: nalgebra::RealField + Copy, const N: usize>(
    v: &nalgebra::SVector<T, N>,
    gain: Gain,
) -> Result<(), Error> {
    check_each_gain(v, gain, |x| x > T::zero())
}

/// Returns `Err(InvalidGain { gain, joint })` naming the first joint of `v` that is not finite
/// and ≥ 0.
pub(crate) fn check_nonnegative_gain<T: nalgebra::RealField + Copy, const N: usize>(
    v: &nalgebra::SVector<T, N>,
    gain: Gain,
) -> Result<(), Error> {
    check_each_gain(v, gain, |x| x >= T::zero())
}

fn check_each_gain<T: nalgebra::RealField + Copy, const N: usize>(
    v: &nalgebra::SVector<T, N>,
    gain: Gain,
    valid: impl Fn(T) -> bool,
) -> Result<(), Error> {
    match v.iter().position(|x| !(x.is_finite() && valid(*x))) {
        Some(joint) => Err(Error::InvalidGain { gain, joint }),
        None => Ok(()),
    }
}

/// `x` if it is finite and > 0, else `Err(InvalidHardware { param })`.
pub(crate) fn check_positive_param<T: nalgebra::RealField + Copy>(
    x: T,
    param: HardwareParam,
) -> Result<T, Error> {
    if x.is_finite() && x > T::zero() {
        Ok(x)
    } else {
        Err(Error::InvalidHardware { param })
    }
}

/// `x` if it is finite and ≥ 0, else `Err(InvalidHardware { param })`.
pub(crate) fn check_nonnegative_param<T: nalgebra::RealField + Copy>(
    x: T,
    param: HardwareParam,
) -> Result<T, Error> {
    if x.is_finite() && x >= T::zero() {
        Ok(x)
    } else {
        Err(Error::InvalidHardware { param })
    }
}
