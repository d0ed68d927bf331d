//! # exo-core
//!
//! The embedded-ready core of **exo**, an implementation of the RBF-network adaptive
//! controller with disturbance observer for a 4-DOF upper-limb rehabilitation exoskeleton
//! ("Radial Basis Function Neural Network Adaptive Controller for Wearable Upper-Limb
//! Exoskeleton with Disturbance Observer"). Equation numbers in the docs are the paper's.
//!
//! * `no_std` (disable the default `std` feature), no allocation, no panics on any input;
//! * fixed-size nalgebra types, const generic joint count `N`;
//! * generic over the scalar: `f64` by default, `f32` compiles and is smoke-tested;
//! * hardware in the loop: encoders, velocity estimators and actuators between a controller and
//!   the plant ([`simulate_with_hardware`], [`Hardware`]; `docs/hardware.md`).
//!
//! ```
//! use exo_core::{exoskeleton_arm, Controller, RbfInput, RbfnnDob, RbfnnDobGains, Reference, State, SVector};
//!
//! let arm = exoskeleton_arm(1.75, 75.0)?; // Chain<f64, 4>: SR, SP, EP, WY
//! let q = SVector::<f64, 4>::new(0.3, 0.5, 1.0, 0.1);
//! assert!(arm.mass_matrix(&q).cholesky().is_some());
//!
//! // The paper's controller, eq. (58), with its gains and a 128-unit network over q.
//! let mut ctrl = RbfnnDob::<f64, 4, 4, 128>::with_default_network(arm, RbfnnDobGains::paper(), RbfInput::Q)?;
//! let state = State::at_rest(q);
//! let tau = ctrl.step(0.0, &state, &Reference::hold(q), 1e-3)?; // N·m
//! assert!(tau.iter().zip(arm.effort_limits().iter()).all(|(t, l)| t.abs() <= *l));
//! # Ok::<(), exo_core::Error>(())
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing))]

mod aba;
mod arm;
mod controller;
mod coupled;
mod coupled_arm;
mod cuff;
mod disturbance;
mod dynamics;
mod effective_inertia;
mod error;
mod fast_exp;
mod fast_trig;
mod fourier_torque;
mod friction_steps;
mod hardware;
mod human;
mod human_arm;
mod human_scale;
mod integrate;
mod model;
mod observer;
mod patient;
mod plant_limits;
mod rbf;
mod safety;
mod sim;
mod simd;
mod spatial;
mod trajectory;

pub use arm::{
    device_arm, exoskeleton_arm, ExoLink, Segment, ARM_FRICTION, ARM_JOINTS, ARM_JOINT_NAMES, ARM_LIMITS,
    COULOMB_VELOCITY, DEFAULT_BODY, DE_LEVA_STATURE, EXO_LINKS, FOREARM, HAND, STANDARD_GRAVITY, UPPER_ARM,
};
pub use controller::{
    all_margins, coupled_margin, hardware_margins, stability_margins, HardwareMargins, LoopEstimator,
    LoopGains, LoopHardware, FIT_CAP_ROUNDS, FIT_PID_OMEGA, FIT_SAFETY, FIT_XI_RAISE_LIMIT, RIPPLE_STEPS,
    STABILITY_MARGIN_CAP,
};
pub use controller::{check_step_inputs, saturate, Controller, Reference, StepResult};
pub use controller::{
    AssistAsNeeded, Impedance, ModalController, Mode, ModeKind, Transparent, SWITCH_RATE_LIMIT,
};
pub use controller::{
    ComputedTorque, ComputedTorqueGains, Pid, PidGains, CTC_OMEGA, CTC_ZETA, TUNED_EXTRA_DAMPING, TUNED_OMEGA,
};
pub use controller::{RbfInput, RbfInternals, RbfnnDob, RbfnnDobGains, RbfnnDobLoop, DEFAULT_RBF_UNITS};
pub use coupled::{
    coupled_step, simulate_coupled, CoupledAccelerations, CoupledOutcome, CoupledPlant, CoupledSample,
    CoupledState, CoupledStepOutput, CUFF_STEP_RATE, MAX_CUFF_SUBSTEPS,
};
pub use coupled_arm::{
    coupled_arm, coupled_state, default_cuffs, human_posture, CoupledArm, ARM_CUFFS, CUFF_FRACTIONS,
};
pub use cuff::{
    Cuff, CuffParam, CuffWrench, CUFF_DAMPING, CUFF_ROTATIONAL_DAMPING, CUFF_ROTATIONAL_STIFFNESS,
    CUFF_STIFFNESS,
};
pub use disturbance::{Disturbance, DisturbanceFn, NoDisturbance, PaperDisturbance, Scaled};
pub use dynamics::FD_ABA_FROM;
pub use effective_inertia::{effective_inertia, EffectiveInertia, FIT_POSTURES};
pub use error::TrajectoryIssue;
pub use error::{ClearRefusal, Threshold};
pub use error::{Error, Gain, HardwareParam, Input, Param, Setting};
pub use fourier_torque::{FourierTorque, FOURIER_HARMONICS};
pub use friction_steps::{
    friction_substeps, friction_substeps_with, FrictionStepError, FrictionStiffness, FrictionTerm,
    FRICTION_STEP_RATE, MAX_FRICTION_SUBSTEPS,
};
pub use hardware::{
    simulate_with_hardware, Actuator, AlphaBeta, BackwardDifference, DelayLine, Encoder, Estimator, Hardware,
    HardwareSample, Levant, LowPassDifference, NoiseSource, Ripple, VelocityEstimator, LEVANT_LAMBDA0,
    LEVANT_LAMBDA1, MAX_DELAY_SAMPLES, RIPPLE_HARMONICS, TYPICAL_ACTUATOR_DELAY, TYPICAL_CURRENT_LOOP_HZ,
    TYPICAL_ENCODER_BITS, TYPICAL_ESTIMATOR_HZ, TYPICAL_TORQUE_RESOLUTION,
};
pub use human::{
    ActiveAssisted, PassiveJoint, Resistive, Sum, ARM_PASSIVE_DAMPING, ARM_PASSIVE_STIFFNESS,
    ARM_REST_POSTURE,
};
pub use human::{ARM_RESISTIVE_DAMPING, ARM_RESISTIVE_FRICTION, RESISTIVE_SPEED};
pub use human_arm::{
    human_arm, Misalignment, FOREARM_LINK, HAND_LINK, HUMAN_ARM_JOINTS, HUMAN_ARM_JOINT_NAMES,
    HUMAN_ARM_RANGES, HUMAN_JOINT_EFFORT, HUMAN_JOINT_VELOCITY, UPPER_ARM_LINK,
};
pub use human_scale::{human_scale, HUMAN_REST_FRACTION};
pub use integrate::{rk4, semi_implicit_euler, State};
pub use model::{Chain, Friction, Joint, Limits};
pub use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
pub use observer::{DisturbanceObserver, ObserverSign};
pub use patient::{CapacitySchedule, VoluntaryPatient};
pub use plant_limits::{
    HardStop, RangeViolation, RangeViolations, HARD_STOP_DAMPING_RATIO, HARD_STOP_STEP_FRACTION,
};
pub use rbf::{RbfNetwork, MAX_SPREAD_INPUTS};
pub use safety::{
    update_brake_request, Adaptation, Brake, Braked, Check, Fault, SafeMode, SafetyConfig, SafetyLayer,
    StepInputs, ACTUATOR_NOISE_FRACTION, ACTUATOR_OBSERVER_DT_FRACTION, ACTUATOR_OBSERVER_RATE_LIMIT,
    ACTUATOR_OBSERVER_RATE_MAX, ACTUATOR_OBSERVER_RATE_MIN, ACTUATOR_TOLERANCE_FRACTION,
    ACTUATOR_VELOCITY_ERROR, ACTUATOR_WINDOW, BRAKE_ENGAGE_TIME, CHATTER_LIMIT, CHATTER_WARN, CHATTER_WINDOW,
    DRIFT_TOLERANCE, DRIFT_WINDOW, FROZEN_TORQUE_FILTER, FROZEN_TORQUE_FRACTION, FROZEN_TRAVEL,
    HOLD_GRAVITY_RAMP, HOLD_STABILITY_MARGIN, JUMP_ALLOWANCE, MAX_CYCLE_FACTOR, MIN_SAFE_TIME, OVERRUN_LIMIT,
    OVERRUN_WINDOW, POSITION_PLAUSIBLE_FRACTION, SEQUENCE_BITS, SOFT_MARGIN_FRACTION, STALE_FRAME_LIMIT,
    STALE_LIMIT, STUCK_SPEED, STUCK_STEPS, VELOCITY_CHECK_TOLERANCE, VELOCITY_CHECK_WINDOW,
    VELOCITY_PLAUSIBLE_FACTOR, VELOCITY_SOFT_FRACTION,
};
pub use sim::{
    simulate, step, Divergence, Sample, SimConfig, SimOutcome, Status, StepError, StepOutput, SIM_DT,
    SIM_DURATION, SIM_SPEED_BOUND,
};
pub use trajectory::{
    periodic_reference, Hold, MultiSine, Trajectory, PERIODIC_AMPLITUDE, PERIODIC_FREQUENCY, PERIODIC_OFFSET,
};
pub use trajectory::{MinimumJerk, PacingParams, PatientPaced, Sampled, ViaPointSpline};
