//! The controller interface and the built-in controllers.
//!
//! Every controller is stepped once per control period: it reads the measured state and the
//! reference, and returns the torque to hold (zero-order hold) until the next step. Internal
//! states (network weights, observer, integrals) advance by forward Euler over `dt` after the
//! torque of that step is computed (`docs/paper-notes.md`, reading 7).

use nalgebra::{RealField, SVector};

use crate::error::{check_finite, check_time_step, Error, Input};
use crate::integrate::State;

mod computed_torque;
mod fit;
mod hardware_margins;
mod modes;
mod pid;
mod poly;
mod rbfnn_dob;
mod rbfnn_loop;
mod stability;
pub use computed_torque::{ComputedTorque, ComputedTorqueGains, CTC_OMEGA, CTC_ZETA};
pub(crate) use fit::default_arm_reference;
pub use fit::{FIT_CAP_ROUNDS, FIT_PID_OMEGA, FIT_SAFETY, FIT_XI_RAISE_LIMIT};
pub use hardware_margins::{hardware_margins, HardwareMargins, LoopEstimator, LoopHardware, RIPPLE_STEPS};
pub use modes::{AssistAsNeeded, Impedance, ModalController, Mode, ModeKind, Transparent, SWITCH_RATE_LIMIT};
pub use pid::{Pid, PidGains, TUNED_EXTRA_DAMPING, TUNED_OMEGA};
pub use rbfnn_dob::{RbfInput, RbfInternals, RbfnnDob, RbfnnDobGains};
pub use rbfnn_loop::{RbfnnDobLoop, DEFAULT_RBF_UNITS};
pub use stability::{all_margins, coupled_margin, stability_margins, LoopGains, STABILITY_MARGIN_CAP};

/// The reference of one step: desired position q_d (rad), velocity q̇_d (rad/s) and
/// acceleration q̈_d (rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference<T: RealField + Copy, const N: usize> {
    /// Desired position q_d, rad.
    pub q: SVector<T, N>,
    /// Desired velocity q̇_d, rad/s.
    pub qd: SVector<T, N>,
    /// Desired acceleration q̈_d, rad/s².
    pub qdd: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> Reference<T, N> {
    /// A constant set-point q_d with zero velocity and acceleration.
    pub fn hold(q: SVector<T, N>) -> Self {
        Self { q, qd: SVector::zeros(), qdd: SVector::zeros() }
    }
}

/// What one [`Controller::step`] returns: the torque τ_c to apply, N·m, or the error.
pub type StepResult<T, const N: usize> = Result<SVector<T, N>, Error>;

/// A joint-space torque controller.
pub trait Controller<T: RealField + Copy, const N: usize> {
    /// Returns the controller to its initial state (weights, observer, integrals).
    fn reset(&mut self);

    /// One control step at time `t` (s) with period `dt` (s): the torque τ_c to apply, N·m.
    ///
    /// Errors on non-finite inputs or a non-positive `dt`; the state is then left unchanged.
    fn step(&mut self, t: T, state: &State<T, N>, reference: &Reference<T, N>, dt: T) -> StepResult<T, N>;

    /// [`Controller::step`] for a reading that came with the bus's frame counter `sequence`
    /// (it advances with every fresh frame and repeats when a frame was lost). A controller that
    /// has no use for it steps as [`Controller::step`] (the default); the safety layer checks it
    /// (`SafetyLayer::step_with`), so that a device's — or the simulated hardware's — stale
    /// frames are told from an arm at rest behind a coarse encoder, whose frames repeat too.
    fn step_with_sequence(
        &mut self,
        t: T,
        state: &State<T, N>,
        reference: &Reference<T, N>,
        dt: T,
        sequence: u64,
    ) -> StepResult<T, N> {
        let _ = sequence;
        self.step(t, state, reference, dt)
    }

    /// Whether the controller asks the plant's holding brakes to engage (after its last step).
    /// Only the safety layer does (`SafetyLayer::brake`: latched with `brake` configured); the
    /// simulated hardware's brake ([`crate::Hardware::with_brake`]) follows it.
    fn brake(&self) -> bool {
        false
    }
}

/// Checks the common inputs of [`Controller::step`]: finite time, state and reference, `dt > 0`.
pub fn check_step_inputs<T: RealField + Copy, const N: usize>(
    t: T,
    state: &State<T, N>,
    reference: &Reference<T, N>,
    dt: T,
) -> Result<(), Error> {
    check_time_step(dt)?;
    if !t.is_finite() {
        return Err(Error::NonFinite { input: Input::Time, index: 0 });
    }
    check_finite(&state.q, Input::Position)?;
    check_finite(&state.qd, Input::Velocity)?;
    check_finite(&reference.q, Input::ReferencePosition)?;
    check_finite(&reference.qd, Input::ReferenceVelocity)?;
    check_finite(&reference.qdd, Input::ReferenceAcceleration)
}

/// Saturates τ at ± `limit` per joint (actuator effort limits, N·m, each > 0): the one clamp of
/// a torque at its limits. ±∞ saturate to ±`limit`; NaN is not mapped (see `saturate_or_zero`,
/// for the layers that must stay finite).
pub fn saturate<T: RealField + Copy, const N: usize>(
    tau: &SVector<T, N>,
    limit: &SVector<T, N>,
) -> SVector<T, N> {
    tau.zip_map(limit, |x, l| x.max(-l).min(l))
}

/// [`saturate`], but a NaN element becomes zero torque, never a full one: for the layers that
/// must return a finite torque whatever they are given (safety supervisor, actuator model).
pub fn saturate_or_zero<T: RealField + Copy, const N: usize>(
    tau: &SVector<T, N>,
    limit: &SVector<T, N>,
) -> SVector<T, N> {
    let clamped = saturate(tau, limit);
    // Only NaN is neither > 0 nor ≤ 0.
    tau.zip_map(&clamped, |x, c| if x > T::zero() || x <= T::zero() { c } else { T::zero() })
}
