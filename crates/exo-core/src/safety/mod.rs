//! The safety layer: wraps any [`Controller`] and guarantees a finite torque within the effort
//! limits on every step, whatever the inputs (IEC 80601-2-78 / ISO 13482 cl. 6: protective stop,
//! limits on range of motion, speed and force).
//!
//! Per step, in order ([`SafetyLayer::step`]):
//!
//! 1. while a fault is latched, the safe output ([`SafeMode`]) is returned and nothing else runs;
//! 2. time: t finite, dt finite and > 0 ([`Check::InvalidTime`]);
//! 3. sensor plausibility: the caller's sequence counter advancing, modulo 2^`sequence_bits`
//!    (without one: the whole frame not repeating exactly, `sequence.rs`), finite
//!    readings, within the physical range, no jump larger than possible within dt, no encoder
//!    stuck under commanded motion (`sensor.rs`), no reading frozen while the model predicts
//!    motion (`standstill.rs`), position and integrated velocity consistent (`drift.rs`); the
//!    motion following the commanded torque (`actuator.rs`, not while latched);
//! 4. a finite reference ([`Check::NonFiniteReference`]);
//! 5. hard position and velocity limits: protective stop ([`Check::PositionLimit`],
//!    [`Check::VelocityLimit`]);
//! 6. the wrapped controller; an error or a non-finite torque is [`Check::Controller`];
//! 7. τ = τ_controller + τ_envelope (the soft zones, `envelope.rs`); full-torque chatter of
//!    that torque is counted and past a threshold a fault (`chatter.rs`); saturated at
//!    `effort_limit`, rate-limited if `torque_rate_limit` is set, saturated again.
//!
//! A failed check latches a [`Fault`] (read it with [`SafetyLayer::fault`]) and the same step
//! already returns the safe output (`hold.rs`), ramped at the rate limit. While latched, the
//! sensor checks keep running to decide which readings the hold may trust; a distrusted joint
//! gets gravity at the last trusted posture only (`hold.rs`), and [`SafetyLayer::brake`] asks
//! for the brake (`brake.rs` models one for the simulated plant). A fault is cleared
//! only under the conditions of [`SafetyLayer::clear_fault`] (`clearing.rs`). The layer's
//! `step` never returns `Err`: the result is always a finite torque within `effort_limit`.
//! The deadline watchdog runs when the caller passes the measured cycle time
//! ([`SafetyLayer::step_timed`], [`SafetyLayer::step_with`]). No limit may exceed the model's
//! ([`SafetyConfig::validate_against`]); at run time limits may be tightened, never loosened
//! ([`SafetyLayer::set_config`]).

use nalgebra::{RealField, SVector};

use crate::controller::{saturate_or_zero, Controller, Reference, StepResult};
use crate::error::Error;
use crate::integrate::State;
use crate::model::Chain;

mod actuator;
mod brake;
mod chatter;
mod clearing;
mod config;
mod drift;
mod envelope;
mod fault;
mod hold;
mod sensor;
mod sequence;
mod standstill;
mod watchdog;

pub use brake::{update_brake_request, Brake, Braked, BRAKE_ENGAGE_TIME};
pub use clearing::Adaptation;
pub use config::{
    SafeMode, SafetyConfig, ACTUATOR_NOISE_FRACTION, ACTUATOR_OBSERVER_DT_FRACTION,
    ACTUATOR_OBSERVER_RATE_LIMIT, ACTUATOR_OBSERVER_RATE_MAX, ACTUATOR_OBSERVER_RATE_MIN,
    ACTUATOR_TOLERANCE_FRACTION, ACTUATOR_VELOCITY_ERROR, ACTUATOR_WINDOW, CHATTER_LIMIT, CHATTER_WARN,
    CHATTER_WINDOW, DRIFT_TOLERANCE, DRIFT_WINDOW, FROZEN_TORQUE_FILTER, FROZEN_TORQUE_FRACTION,
    FROZEN_TRAVEL, HOLD_GRAVITY_RAMP, HOLD_STABILITY_MARGIN, JUMP_ALLOWANCE, MAX_CYCLE_FACTOR, MIN_SAFE_TIME,
    OVERRUN_LIMIT, OVERRUN_WINDOW, POSITION_PLAUSIBLE_FRACTION, SEQUENCE_BITS, SOFT_MARGIN_FRACTION,
    STALE_FRAME_LIMIT, STALE_LIMIT, STUCK_SPEED, STUCK_STEPS, VELOCITY_CHECK_TOLERANCE,
    VELOCITY_CHECK_WINDOW, VELOCITY_PLAUSIBLE_FACTOR, VELOCITY_SOFT_FRACTION,
};
pub use fault::{Check, Fault};

use actuator::ActuatorMonitor;
use chatter::ChatterMonitor;
use clearing::{may_clear, ClearContext};
use drift::Consistency;
use envelope::{envelope_torque, hard_limit};
use hold::{check_stability, effective_inertia, HoldState};
use sensor::SensorMonitor;
use sequence::{FrameMonitor, SequenceMonitor};
use standstill::FrozenMonitor;
use watchdog::Watchdog;

/// What the caller may pass with a reading besides the state ([`SafetyLayer::step_with`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInputs<T> {
    /// The measured duration of the previous control cycle, s, for the watchdog.
    pub cycle_time: Option<T>,
    /// The reading's sequence counter or timestamp (any unit), which must increase with every
    /// reading ([`Check::StaleReading`]).
    pub sequence: Option<u64>,
}

impl<T> Default for StepInputs<T> {
    fn default() -> Self {
        Self { cycle_time: None, sequence: None }
    }
}

/// The monitors that judge the readings; re-based together.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Monitors<T: RealField + Copy, const N: usize> {
    sensor: SensorMonitor<T, N>,
    frozen: FrozenMonitor<T, N>,
    drift: Consistency<T, N>,
    velocity: Consistency<T, N>,
}

impl<T: RealField + Copy, const N: usize> Monitors<T, N> {
    fn new() -> Self {
        Self {
            sensor: SensorMonitor::new(),
            frozen: FrozenMonitor::new(),
            drift: Consistency::new(),
            velocity: Consistency::new(),
        }
    }
}

/// A controller wrapped with torque saturation, motion envelopes, sensor plausibility checks,
/// a deadline watchdog, chatter detection and a latched fault with a safe state that holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyLayer<T: RealField + Copy, const N: usize, C: Controller<T, N>> {
    inner: C,
    nominal: Chain<T, N>,
    config: SafetyConfig<T, N>,
    /// Effective inertia of each joint for the hold's stability, kg·m².
    inertia: SVector<T, N>,
    monitors: Monitors<T, N>,
    sequence: SequenceMonitor,
    frame: FrameMonitor<T, N>,
    actuator: ActuatorMonitor<T, N>,
    chatter: ChatterMonitor<N>,
    watchdog: Watchdog,
    fault: Option<Fault<T>>,
    /// The first sensor failure seen while the fault was latched.
    hold_fault: Option<Fault<T>>,
    hold: HoldState<T, N>,
    /// Per joint: seen healthy (changing, counter advancing) since its last distrust.
    healthy: [bool; N],
    /// The later of the fault's time and the last sensor failure in the safe state, s.
    clean_since: T,
    last_tau: SVector<T, N>,
    last_good: Option<State<T, N>>,
    last_reading: Option<State<T, N>>,
    last_t: T,
    last_dt: T,
    now: T,
    saturated_steps: u64,
    envelope_steps: u64,
    chatter_warnings: u64,
}

/// Limits the change from `last` to `rate`·dt per joint (no limit without a rate or a valid dt).
fn ramp<T: RealField + Copy, const N: usize>(
    tau: &SVector<T, N>,
    last: &SVector<T, N>,
    rate: Option<&SVector<T, N>>,
    dt: T,
) -> SVector<T, N> {
    match rate {
        Some(rate) if dt.is_finite() && dt > T::zero() => {
            let step = rate * dt;
            SVector::from_fn(|i, _| {
                let get = |v: &SVector<T, N>| v.get(i).copied().unwrap_or_else(T::zero);
                let (x, l, s) = (get(tau), get(last), get(&step));
                x.max(l - s).min(l + s)
            })
        }
        _ => *tau,
    }
}

/// Whether a check concerns the readings (rather than limits, time, the controller, ...).
fn is_sensor_check(check: Check) -> bool {
    matches!(
        check,
        Check::NonFinitePosition
            | Check::NonFiniteVelocity
            | Check::PositionImplausible
            | Check::VelocityImplausible
            | Check::PositionJump
            | Check::EncoderStuck
            | Check::StaleReading
            | Check::FrozenReading
            | Check::PositionDrift
            | Check::VelocityInconsistent
            | Check::ActuatorImplausible
    )
}

impl<T: RealField + Copy, const N: usize, C: Controller<T, N>> SafetyLayer<T, N, C> {
    /// Wraps `inner`; `nominal` gives the gravity of the hold and the model's limits. `config`
    /// is validated ([`SafetyConfig::validate`]), bounded by the model's limits
    /// ([`SafetyConfig::validate_against`]) and, with `control_period` set, the hold's
    /// stability is checked ([`Error::UnstableHold`]).
    pub fn new(inner: C, nominal: Chain<T, N>, config: SafetyConfig<T, N>) -> Result<Self, Error> {
        let inertia = Self::accept(&nominal, &config)?;
        let zero = T::zero();
        Ok(Self {
            inner,
            nominal,
            config,
            inertia,
            monitors: Monitors::new(),
            sequence: SequenceMonitor::default(),
            frame: FrameMonitor::new(),
            actuator: ActuatorMonitor::new(),
            chatter: ChatterMonitor::new(),
            watchdog: Watchdog::default(),
            fault: None,
            hold_fault: None,
            hold: HoldState::enter(&config, None, &State::at_rest(SVector::zeros())),
            healthy: [true; N],
            clean_since: zero,
            last_tau: SVector::zeros(),
            last_good: None,
            last_reading: None,
            last_t: zero,
            last_dt: zero,
            now: zero,
            saturated_steps: 0,
            envelope_steps: 0,
            chatter_warnings: 0,
        })
    }

    /// Validates `config` for `nominal`; returns the effective inertia of the hold.
    fn accept(nominal: &Chain<T, N>, config: &SafetyConfig<T, N>) -> Result<SVector<T, N>, Error> {
        config.validate()?;
        config.validate_against(nominal)?;
        let inertia = effective_inertia(config, nominal);
        if let Some(dt) = config.control_period {
            check_stability(config, &inertia, dt)?;
        }
        Ok(inertia)
    }

    /// Wraps `inner` with the defaults of [`SafetyConfig::from_model`] for `nominal`.
    pub fn with_defaults(inner: C, nominal: Chain<T, N>) -> Result<Self, Error> {
        let config = SafetyConfig::from_model(&nominal);
        Self::new(inner, nominal, config)
    }

    /// Replaces the thresholds at run time. The new configuration is validated as on
    /// construction, and may only tighten the limits — effort, velocity, position range and
    /// torque rate — never loosen them ([`Error::LimitLoosened`]); nothing changes on error.
    pub fn set_config(&mut self, config: SafetyConfig<T, N>) -> Result<(), Error> {
        config.check_not_looser(&self.config)?;
        self.inertia = Self::accept(&self.nominal, &config)?;
        self.config = config;
        Ok(())
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault<T>> {
        self.fault
    }

    /// The first sensor failure seen while the fault was latched (e.g. a reading that froze
    /// during the hold), if any.
    pub fn hold_fault(&self) -> Option<Fault<T>> {
        self.hold_fault
    }

    /// Whether the device should engage its brake: `config.brake` is set and a fault is
    /// latched (the hold torque continues, so that releasing it is smooth).
    pub fn brake(&self) -> bool {
        self.config.brake && self.fault.is_some()
    }

    /// Per joint, whether the safe state trusts the (position, velocity) readings.
    pub fn trusted(&self) -> ([bool; N], [bool; N]) {
        (self.hold.position_ok, self.hold.velocity_ok)
    }

    /// Clears the latched fault if it is safe to leave the safe state: at least `min_safe_time`
    /// has passed in it (and since the last sensor failure seen in it), the last reading is
    /// plausible, every sensor distrusted in the hold has been seen healthy again (its reading
    /// changing, the sequence counter advancing), and the last reading is inside the envelope
    /// (within the hard position limits, |q̇| ≤ velocity_soft). `adaptation` says whether the
    /// wrapped controller's adaptive states are reset (the usual choice) or kept. Without a
    /// fault this does nothing. On refusal ([`Error::ClearRefused`]) nothing changes.
    pub fn clear_fault(&mut self, adaptation: Adaptation) -> Result<(), Error> {
        let Some(fault) = self.fault else {
            return Ok(());
        };
        let since = if self.clean_since > fault.time { self.clean_since } else { fault.time };
        may_clear(&ClearContext {
            cfg: &self.config,
            reading: self.last_reading.as_ref(),
            now: self.now,
            since,
            healthy: self.healthy,
        })?;
        if adaptation == Adaptation::Reset {
            self.inner.reset();
        }
        self.fault = None;
        self.hold_fault = None;
        self.healthy = [true; N];
        self.watchdog = Watchdog::default();
        self.chatter = ChatterMonitor::new();
        self.actuator = ActuatorMonitor::new();
        self.last_good = self.last_reading;
        Ok(())
    }

    /// The wrapped controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The wrapped controller, mutably (e.g. to change its settings).
    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }

    /// The thresholds.
    pub fn config(&self) -> &SafetyConfig<T, N> {
        &self.config
    }

    /// The nominal model.
    pub fn nominal(&self) -> &Chain<T, N> {
        &self.nominal
    }

    /// Steps (since reset) in which the saturation or the rate limit changed the torque.
    pub fn saturated_steps(&self) -> u64 {
        self.saturated_steps
    }

    /// Steps (since reset) in which a soft zone added a torque.
    pub fn envelope_steps(&self) -> u64 {
        self.envelope_steps
    }

    /// Steps (since reset) with at least `chatter_warn` sign reversals at the effort limit
    /// within the chatter window on some joint.
    pub fn chatter_warnings(&self) -> u64 {
        self.chatter_warnings
    }

    /// Deadline overruns within the watchdog's window.
    pub fn overruns(&self) -> u32 {
        self.watchdog.overruns()
    }

    /// The output of the safe state for the reading `state` at the last step's dt (finite,
    /// within the effort limits; before the rate limit).
    pub fn safe_torque(&self, state: &State<T, N>) -> SVector<T, N> {
        self.hold.torque(&self.config, &self.nominal, &self.inertia, state, self.last_dt)
    }

    fn trip(&mut self, check: Check, joint: usize, time: T, value: T, reading: &State<T, N>) {
        if self.fault.is_none() {
            self.fault = Some(Fault { check, joint, time, value });
            self.hold = HoldState::enter(&self.config, self.last_good.as_ref(), reading);
            self.distrust(check, joint);
            self.clean_since = time;
            if is_sensor_check(check) {
                self.mark_unhealthy(check, joint);
            }
        }
    }

    /// Distrusts what `check` on `joint` concerns; a frozen reading distrusts every joint whose
    /// reading is frozen with it.
    fn distrust(&mut self, check: Check, joint: usize) {
        self.hold.distrust(check, joint, &self.last_tau);
        if check == Check::FrozenReading {
            for (i, frozen) in self.monitors.frozen.frozen().iter().enumerate() {
                if *frozen {
                    self.hold.distrust_joint(i, &self.last_tau);
                    if let Some(h) = self.healthy.get_mut(i) {
                        *h = false;
                    }
                }
            }
        }
    }

    fn mark_unhealthy(&mut self, check: Check, joint: usize) {
        if check == Check::StaleReading {
            self.healthy = [false; N];
        } else if let Some(h) = self.healthy.get_mut(joint) {
            *h = false;
        }
    }

    /// The reading checks, in order: sequence counter, plausibility / jump / stuck, frozen at
    /// standstill, drift, velocity consistency. Errors with (check, joint, value).
    fn sense(&mut self, state: &State<T, N>, dt: T, sequence: Option<u64>) -> Result<(), (Check, usize, T)> {
        let count = |(check, n): (Check, u32)| (check, 0, nalgebra::convert::<f64, T>(f64::from(n)));
        match sequence {
            Some(seq) => {
                self.sequence.feed(seq, self.config.stale_limit, self.config.sequence_bits).map_err(count)?
            }
            None => self.frame.feed(state, self.config.stale_frame_limit).map_err(count)?,
        }
        let cfg = &self.config;
        let m = &mut self.monitors;
        m.sensor.check(cfg, state, dt)?;
        m.frozen.feed(cfg, &self.nominal, state, &self.last_tau, dt)?;
        m.drift.feed(state, dt, cfg.drift_window, &cfg.drift_tolerance, Check::PositionDrift)?;
        m.velocity.feed(
            state,
            dt,
            cfg.velocity_check_window,
            &cfg.velocity_check_tolerance,
            Check::VelocityInconsistent,
        )
    }

    /// The supervised torque, or the failed check (check, joint, value).
    fn supervise(
        &mut self,
        t: T,
        state: &State<T, N>,
        reference: &Reference<T, N>,
        dt: T,
        sequence: Option<u64>,
    ) -> Result<SVector<T, N>, (Check, usize, T)> {
        if !(dt.is_finite() && dt > T::zero()) {
            return Err((Check::InvalidTime, 0, dt));
        }
        if !t.is_finite() {
            return Err((Check::InvalidTime, 0, t));
        }
        self.sense(state, dt, sequence)?;
        self.actuator.feed(&self.config, &self.nominal, state, &self.last_tau, dt)?;
        let r = reference.q.iter().chain(reference.qd.iter()).chain(reference.qdd.iter());
        if let Some((k, &x)) = r.enumerate().find(|(_, x)| !x.is_finite()) {
            return Err((Check::NonFiniteReference, k % N.max(1), x));
        }
        if let Some(stop) = hard_limit(&self.config, state) {
            return Err(stop);
        }
        let tau_c =
            self.inner.step(t, state, reference, dt).map_err(|_| (Check::Controller, 0, T::zero()))?;
        if let Some(joint) = tau_c.iter().position(|x| !x.is_finite()) {
            return Err((Check::Controller, joint, T::zero()));
        }
        let env = envelope_torque(&self.config, state);
        if env.iter().any(|x| *x != T::zero()) {
            self.envelope_steps = self.envelope_steps.saturating_add(1);
        }
        let wanted = tau_c + env;
        let (joint, reversals) = self.chatter.feed(&self.config, &wanted);
        if reversals >= self.config.chatter_warn {
            self.chatter_warnings = self.chatter_warnings.saturating_add(1);
        }
        if reversals >= self.config.chatter_limit {
            return Err((Check::Chatter, joint, nalgebra::convert::<f64, T>(f64::from(reversals))));
        }
        let limit = &self.config.effort_limit;
        let tau = saturate_or_zero(&wanted, limit);
        let tau =
            saturate_or_zero(&ramp(&tau, &self.last_tau, self.config.torque_rate_limit.as_ref(), dt), limit);
        if tau != wanted {
            self.saturated_steps = self.saturated_steps.saturating_add(1);
        }
        Ok(tau)
    }

    /// One step of the safe state: the sensor checks decide what the hold trusts; the hold
    /// torque, ramped at the rate limit from the last output.
    fn safe_step(&mut self, t: T, state: &State<T, N>, dt: T, sequence: Option<u64>) -> SVector<T, N> {
        let dt_ok = dt.is_finite() && dt > T::zero();
        if dt_ok && t.is_finite() {
            let before = self.last_reading;
            match self.sense(state, dt, sequence) {
                Ok(()) => {
                    // A distrusted sensor is healthy again once its reading changes with a fresh
                    // sequence counter.
                    if let Some(prev) = before {
                        let fresh = self.sequence.fresh();
                        for (i, h) in self.healthy.iter_mut().enumerate() {
                            let changed = state.q.get(i) != prev.q.get(i);
                            *h = *h || (changed && fresh);
                        }
                    }
                }
                Err((check, joint, value)) => {
                    if self.hold_fault.is_none() {
                        self.hold_fault = Some(Fault { check, joint, time: t, value });
                    }
                    self.distrust(check, joint);
                    self.mark_unhealthy(check, joint);
                    self.clean_since = t;
                    // Re-base the monitors on the next reading.
                    self.monitors = Monitors::new();
                }
            }
        }
        // An invalid dt: the hold's gain scaling and the ramp use the last valid one.
        let dt = if dt_ok { dt } else { self.last_dt };
        let tau = self.hold.torque(&self.config, &self.nominal, &self.inertia, state, dt);
        self.hold.observe(&self.config, state, dt);
        let limit = &self.config.effort_limit;
        saturate_or_zero(&ramp(&tau, &self.last_tau, self.config.torque_rate_limit.as_ref(), dt), limit)
    }

    /// As [`Controller::step`], first feeding the watchdog with the measured duration of the
    /// previous control cycle `cycle_time`, s (see [`SafetyLayer::step_with`]).
    pub fn step_timed(
        &mut self,
        t: T,
        state: &State<T, N>,
        reference: &Reference<T, N>,
        dt: T,
        cycle_time: T,
    ) -> StepResult<T, N> {
        self.step_with(t, state, reference, dt, StepInputs { cycle_time: Some(cycle_time), sequence: None })
    }

    /// As [`Controller::step`], with the optional inputs: the measured duration of the previous
    /// cycle feeds the watchdog first (`overrun_limit` overruns — cycle_time > deadline, or not
    /// finite, or negative — within `overrun_window` cycles, or one cycle longer than
    /// `max_cycle_factor` × deadline, latch [`Check::Deadline`]); the sequence counter must
    /// advance ([`Check::StaleReading`]). Never returns `Err`.
    pub fn step_with(
        &mut self,
        t: T,
        state: &State<T, N>,
        reference: &Reference<T, N>,
        dt: T,
        inputs: StepInputs<T>,
    ) -> StepResult<T, N> {
        if let Some(cycle_time) = inputs.cycle_time {
            let deadline = self.config.deadline.unwrap_or(dt);
            let max_cycle = deadline * self.config.max_cycle_factor;
            let (limit, window) = (self.config.overrun_limit, self.config.overrun_window);
            if self.fault.is_none()
                && self.watchdog.feed(cycle_time, deadline, max_cycle, limit, window).is_some()
            {
                let time = if t.is_finite() { t } else { self.last_t };
                self.trip(Check::Deadline, 0, time, cycle_time, state);
            }
        }
        if t.is_finite() {
            self.now = t;
        }
        if dt.is_finite() && dt > T::zero() {
            self.last_dt = dt;
        }
        if self.fault.is_none() {
            match self.supervise(t, state, reference, dt, inputs.sequence) {
                Ok(tau) => {
                    self.last_tau = tau;
                    self.last_good = Some(*state);
                    self.last_reading = Some(*state);
                    self.last_t = t;
                    return Ok(tau);
                }
                Err((check, joint, value)) => {
                    let time = if t.is_finite() { t } else { self.last_t };
                    self.trip(check, joint, time, value, state);
                }
            }
        }
        let tau = self.safe_step(t, state, dt, inputs.sequence);
        self.last_tau = tau;
        self.last_reading = Some(*state);
        Ok(tau)
    }
}

impl<T: RealField + Copy, const N: usize, C: Controller<T, N>> Controller<T, N> for SafetyLayer<T, N, C> {
    /// A full re-initialisation, as at power-up: the wrapped controller, every monitor, the
    /// counters and the latched fault. It is the start of a new run (the simulator calls it);
    /// on a device, leave a fault with the guarded [`SafetyLayer::clear_fault`] instead.
    fn reset(&mut self) {
        self.inner.reset();
        let zero = T::zero();
        self.monitors = Monitors::new();
        self.sequence = SequenceMonitor::default();
        self.frame = FrameMonitor::new();
        self.actuator = ActuatorMonitor::new();
        self.chatter = ChatterMonitor::new();
        self.watchdog = Watchdog::default();
        self.fault = None;
        self.hold_fault = None;
        self.healthy = [true; N];
        self.clean_since = zero;
        self.last_tau = SVector::zeros();
        self.last_good = None;
        self.last_reading = None;
        self.last_t = zero;
        self.last_dt = zero;
        self.now = zero;
        self.saturated_steps = 0;
        self.envelope_steps = 0;
        self.chatter_warnings = 0;
    }

    /// The supervised torque (module docs), or the safe output while a fault is latched.
    /// Never returns `Err`; the torque is always finite and within `effort_limit`.
    fn step(&mut self, t: T, state: &State<T, N>, reference: &Reference<T, N>, dt: T) -> StepResult<T, N> {
        self.step_with(t, state, reference, dt, StepInputs::default())
    }

    /// [`SafetyLayer::step_with`] with the reading's sequence counter (and no cycle time).
    fn step_with_sequence(
        &mut self,
        t: T,
        state: &State<T, N>,
        reference: &Reference<T, N>,
        dt: T,
        sequence: u64,
    ) -> StepResult<T, N> {
        self.step_with(t, state, reference, dt, StepInputs { cycle_time: None, sequence: Some(sequence) })
    }

    fn brake(&self) -> bool {
        SafetyLayer::brake(self)
    }
}
