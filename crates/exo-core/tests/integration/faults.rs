//! Fault-injection suite (docs/safety.md, fault matrix): sensor NaN, spike, stuck, dropout and
//! noise; plant mass ±30 %; disturbance ×3; actuator saturation; limits; watchdog. Every run
//! checks that the torque the layer returns is finite and within its limits at every step.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    exoskeleton_arm, periodic_reference, simulate, Adaptation, Chain, Check, ClearRefusal, Controller,
    Disturbance, Error, Fault, Hold, NoDisturbance, PaperDisturbance, Pid, PidGains, RbfInput, RbfnnDob,
    RbfnnDobGains, Reference, SVector, SafeMode, SafetyConfig, SafetyLayer, Scaled, SimConfig, State, Status,
    Trajectory, MIN_SAFE_TIME,
};

use crate::common;
use common::arm;

type V4 = SVector<f64, 4>;
type Rbf = RbfnnDob<f64, 4, 4, 128>;
type Layer = SafetyLayer<f64, 4, Rbf>;

/// The paper's controller at 2 kHz (clean on the wrist, see RbfnnDob docs) inside the layer.
fn layer(nominal: &Chain<f64, 4>) -> Layer {
    let c = Rbf::with_default_network(*nominal, RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    SafetyLayer::with_defaults(c, *nominal).unwrap()
}

const DT: f64 = 5e-4;

/// How the measurement the controller sees is corrupted.
#[derive(Debug, Clone, Copy)]
enum Corruption {
    None,
    /// q_joint is NaN from `from` on.
    Nan {
        joint: usize,
        from: f64,
    },
    /// q_joint + size for the single step at `at`.
    Spike {
        joint: usize,
        at: f64,
        size: f64,
    },
    /// q_joint frozen at its value at `from`, from then on.
    Stuck {
        joint: usize,
        from: f64,
    },
    /// The whole reading (q and q̇) held at its value at `from` until `until` (a dropout).
    Dropout {
        from: f64,
        until: f64,
    },
    /// Gaussian noise of standard deviation σ_q (rad) and σ_qd (rad/s) on every reading.
    Noise {
        sigma_q: f64,
        sigma_qd: f64,
    },
}

/// Test helper: a controller wrapper that corrupts the state before the wrapped controller
/// sees it (the plant, and the recorded sample, keep the true state).
struct SensorFault<C> {
    inner: C,
    corruption: Corruption,
    held: Option<State<f64, 4>>,
    rng: u64,
}

impl<C> SensorFault<C> {
    fn new(inner: C, corruption: Corruption) -> Self {
        Self { inner, corruption, held: None, rng: 0x9E37_79B9_7F4A_7C15 }
    }

    /// A standard normal sample (xorshift64* + Box–Muller), deterministic.
    fn gauss(&mut self) -> f64 {
        let mut u = || {
            self.rng ^= self.rng >> 12;
            self.rng ^= self.rng << 25;
            self.rng ^= self.rng >> 27;
            ((self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }

    fn corrupt(&mut self, t: f64, s: &State<f64, 4>) -> State<f64, 4> {
        let mut m = *s;
        let at = |x: f64| (t - x).abs() < DT / 2.0;
        match self.corruption {
            Corruption::None => {}
            Corruption::Nan { joint, from } => {
                if t >= from - DT / 2.0 {
                    m.q[joint] = f64::NAN;
                }
            }
            Corruption::Spike { joint, at: when, size } => {
                if at(when) {
                    m.q[joint] += size;
                }
            }
            Corruption::Stuck { joint, from } => {
                if t >= from - DT / 2.0 {
                    let h = *self.held.get_or_insert(*s);
                    m.q[joint] = h.q[joint];
                }
            }
            Corruption::Dropout { from, until } => {
                if t >= from - DT / 2.0 && t < until - DT / 2.0 {
                    m = *self.held.get_or_insert(*s);
                }
            }
            Corruption::Noise { sigma_q, sigma_qd } => {
                for i in 0..4 {
                    m.q[i] += sigma_q * self.gauss();
                    m.qd[i] += sigma_qd * self.gauss();
                }
            }
        }
        m
    }
}

impl<C: Controller<f64, 4>> Controller<f64, 4> for SensorFault<C> {
    fn reset(&mut self) {
        self.inner.reset();
        self.held = None;
    }

    fn step(&mut self, t: f64, s: &State<f64, 4>, r: &Reference<f64, 4>, dt: f64) -> Result<V4, Error> {
        let m = self.corrupt(t, s);
        self.inner.step(t, &m, r, dt)
    }
}

/// What one run measured.
#[derive(Debug)]
struct Outcome {
    status: Status<f64>,
    steps: usize,
    fault: Option<Fault<f64>>,
    /// Largest |τ_i| / limit_i over the run (≤ 1 means within the limits at every step).
    worst_ratio: f64,
    /// RMS tracking error over the steps before the fault (or the whole run), per joint, rad.
    rms_before_fault: V4,
}

fn run_with<C, D>(
    plant: &Chain<f64, 4>,
    ctrl: &mut SensorFault<C>,
    fault_of: impl Fn(&C) -> Option<Fault<f64>>,
    limit: V4,
    dist: &mut D,
    traj: &impl Trajectory<f64, 4>,
    duration: f64,
) -> Outcome
where
    C: Controller<f64, 4>,
    D: Disturbance<f64, 4>,
{
    let config = SimConfig { dt: DT, duration, ..SimConfig::default() };
    let initial = State::at_rest(traj.sample(0.0).q);
    ctrl.reset();
    let mut worst: f64 = 0.0;
    let mut errors: Vec<(f64, V4)> = Vec::new();
    let outcome = simulate(plant, ctrl, dist, traj, initial, &config, |s| {
        for (tau, l) in s.raw_torque.iter().zip(limit.iter()) {
            assert!(tau.is_finite(), "non-finite torque at t = {}", s.t);
            worst = worst.max(tau.abs() / l);
        }
        errors.push((s.t, s.q - s.reference.q));
        true
    })
    .unwrap();
    let fault = fault_of(&ctrl.inner);
    let until = fault.map_or(f64::INFINITY, |f| f.time);
    let before: Vec<&V4> = errors.iter().filter(|(t, _)| *t < until).map(|(_, e)| e).collect();
    let sum = before.iter().fold(V4::zeros(), |acc, e| acc + e.component_mul(e));
    Outcome {
        status: outcome.status,
        steps: outcome.steps,
        fault,
        worst_ratio: worst,
        rms_before_fault: (sum / before.len().max(1) as f64).map(f64::sqrt),
    }
}

fn run_layer(corruption: Corruption, plant: &Chain<f64, 4>, dist_scale: f64, duration: f64) -> Outcome {
    let nominal = arm();
    let l = layer(&nominal);
    let limit = l.config().effort_limit;
    let mut ctrl = SensorFault::new(l, corruption);
    let mut dist = Scaled::new(PaperDisturbance, dist_scale);
    run_with(plant, &mut ctrl, |c: &Layer| c.fault(), limit, &mut dist, &periodic_reference(), duration)
}

fn assert_bounded(o: &Outcome) {
    assert!(o.worst_ratio <= 1.0 + 1e-12, "torque beyond its limit: ratio {}", o.worst_ratio);
}

/// A clean run: torque bounded, completed, no fault, RMS tracking error below `rms` (rad);
/// `what` prefixes the failure messages.
fn assert_clean(o: &Outcome, rms: f64, what: &str) {
    assert_bounded(o);
    assert!(matches!(o.status, Status::Completed), "{what}{o:?}");
    assert_eq!(o.fault, None, "{what}{o:?}");
    assert!(o.rms_before_fault.max() < rms, "{what}{o:?}");
}

#[test]
fn nominal_run_has_no_fault() {
    let o = run_layer(Corruption::None, &arm(), 1.0, 3.0);
    assert_clean(&o, 0.01, "");
}

#[test]
fn sensor_nan_latches_a_fault_at_that_step() {
    let o = run_layer(Corruption::Nan { joint: 2, from: 1.0 }, &arm(), 1.0, 1.5);
    assert_bounded(&o);
    assert!(matches!(o.status, Status::Completed), "{o:?}");
    let f = o.fault.expect("a fault");
    assert_eq!((f.check, f.joint), (Check::NonFinitePosition, 2));
    assert!((f.time - 1.0).abs() < 1e-9, "{f:?}");
}

#[test]
fn sensor_spike_is_a_jump_fault() {
    let o = run_layer(Corruption::Spike { joint: 1, at: 1.0, size: 0.1 }, &arm(), 1.0, 1.5);
    assert_bounded(&o);
    let f = o.fault.expect("a fault");
    assert_eq!((f.check, f.joint), (Check::PositionJump, 1));
    assert!((f.time - 1.0).abs() < 1e-9 && (f.value - 0.1).abs() < 0.01, "{f:?}");
}

#[test]
fn small_spike_within_the_allowance_is_tolerated() {
    let o = run_layer(Corruption::Spike { joint: 1, at: 1.0, size: 2e-3 }, &arm(), 1.0, 1.5);
    assert_bounded(&o);
    assert_eq!(o.fault, None, "{o:?}");
}

#[test]
fn stuck_encoder_is_detected_after_stuck_steps() {
    let o = run_layer(Corruption::Stuck { joint: 1, from: 1.0 }, &arm(), 1.0, 1.5);
    assert_bounded(&o);
    let f = o.fault.expect("a fault");
    assert_eq!((f.check, f.joint), (Check::EncoderStuck, 1));
    // The first frozen reading equals the true one; STUCK_STEPS (20) repeats follow.
    let expected = 1.0 + 20.0 * DT;
    assert!((f.time - expected).abs() < 1.5 * DT, "{f:?}, expected t = {expected}");
}

#[test]
fn short_dropout_is_tolerated_long_dropout_faults() {
    let short = run_layer(Corruption::Dropout { from: 1.0, until: 1.004 }, &arm(), 1.0, 1.5);
    assert_bounded(&short);
    assert_eq!(short.fault, None, "{short:?}");
    assert!(short.rms_before_fault.max() < 0.01, "{short:?}");
    let long = run_layer(Corruption::Dropout { from: 1.0, until: 1.3 }, &arm(), 1.0, 1.5);
    assert_bounded(&long);
    let f = long.fault.expect("a fault");
    // The frozen-reading check (the model predicts motion from the torque the observer winds
    // up, standstill.rs) sees it first, within the 20 steps of the stuck check.
    // Round 3: the whole frame repeating exactly for stale_frame_limit (10) readings is a stale
    // frame, seen first (5 ms).
    assert!(matches!(f.check, Check::StaleReading | Check::FrozenReading | Check::EncoderStuck), "{f:?}");
    assert!(f.time > 1.0 && f.time <= 1.0 + 20.0 * DT + 1e-9, "{f:?}");
    // Every step up to the fault was emitted (the plant was still finite there). After it,
    // with neither position nor velocity readable, the hold cannot brake the wrist, which the
    // paper's τ_h (eq. 73, negative damping) makes open-loop unstable: the simulated plant
    // diverges a few ms later (docs/safety.md).
    assert!(long.steps as f64 * DT >= f.time, "{long:?}");
    eprintln!("long dropout: {long:?}");
}

#[test]
fn sensor_noise_is_tolerated() {
    let o = run_layer(Corruption::Noise { sigma_q: 1e-3, sigma_qd: 1e-2 }, &arm(), 1.0, 2.0);
    assert_clean(&o, 0.02, "");
}

#[test]
fn plant_mass_plus_minus_30_percent() {
    for scale in [0.7, 1.3] {
        let plant = arm().with_mass_scale(scale).unwrap();
        let o = run_layer(Corruption::None, &plant, 1.0, 3.0);
        assert_clean(&o, 0.02, &format!("scale {scale}: "));
    }
}

#[test]
fn disturbance_times_three() {
    let o = run_layer(Corruption::None, &arm(), 3.0, 3.0);
    assert_clean(&o, 0.05, "");
}

#[test]
fn actuator_saturation_keeps_torque_at_the_limit() {
    // A weak actuator: 20 % of the nominal effort on every joint.
    let nominal = arm();
    let mut cfg = SafetyConfig::from_model(&nominal);
    cfg.effort_limit *= 0.2;
    let c = Rbf::with_default_network(nominal, RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    let l = SafetyLayer::new(c, nominal, cfg).unwrap();
    let limit = cfg.effort_limit;
    let mut ctrl = SensorFault::new(l, Corruption::None);
    let mut dist = Scaled::new(PaperDisturbance, 1.0);
    let o =
        run_with(&nominal, &mut ctrl, |c: &Layer| c.fault(), limit, &mut dist, &periodic_reference(), 2.0);
    eprintln!("actuator saturation: {o:?}, saturated steps {}", ctrl.inner.saturated_steps());
    assert_bounded(&o);
    assert!(ctrl.inner.saturated_steps() > 0, "the limit was never reached");
    assert!(matches!(o.status, Status::Completed), "{o:?}");
    assert_eq!(o.fault, None, "{o:?}");
}

/// Holds a set-point 0.3 rad beyond EP's upper limit (2.53 rad) from `start_ep`: returns the
/// largest EP reached, the fault, and the number of steps the soft zone was active.
fn push_beyond_the_limit(start_ep: f64) -> (f64, Option<Fault<f64>>, u64) {
    let nominal = arm();
    let mut start = periodic_reference().sample(0.0).q;
    start[2] = start_ep;
    let mut target = start;
    target[2] = 2.83;
    let l = layer(&nominal);
    let limit = l.config().effort_limit;
    let mut ctrl = SensorFault::new(l, Corruption::None);
    let config = SimConfig { dt: DT, duration: 1.0, ..SimConfig::default() };
    let mut max_q: f64 = 0.0;
    let mut worst: f64 = 0.0;
    let out = simulate(
        &nominal,
        &mut ctrl,
        &mut NoDisturbance,
        &Hold(target),
        State::at_rest(start),
        &config,
        |s| {
            max_q = max_q.max(s.q[2]);
            for (t, l) in s.raw_torque.iter().zip(limit.iter()) {
                worst = worst.max(t.abs() / l);
            }
            true
        },
    )
    .unwrap();
    assert!(worst <= 1.0 + 1e-12);
    assert!(matches!(out.status, Status::Completed));
    (max_q, ctrl.inner.fault(), ctrl.inner.envelope_steps())
}

#[test]
fn reference_beyond_the_limit_far_away_is_a_speed_stop() {
    // From EP = 0.7 rad the paper's controller (Λ = 200) drives EP at full torque: the velocity
    // soft zone brakes, and EP passes its 4 rad/s limit: protective stop, far from the range limit.
    let (max_q, fault, env) = push_beyond_the_limit(0.7);
    let f = fault.expect("a protective stop");
    assert_eq!((f.check, f.joint), (Check::VelocityLimit, 2), "{f:?}");
    assert!(max_q < 1.0 && env > 0, "{max_q} {env}");
}

#[test]
fn reference_beyond_the_limit_close_by_is_held_by_the_soft_zone() {
    // From inside the soft zone (EP = 2.35 rad, zone from 2.277 rad) the restoring torque holds
    // EP inside its range: no fault, EP never reaches 2.53 rad.
    let (max_q, fault, env) = push_beyond_the_limit(2.35);
    eprintln!("close by: max EP {max_q} rad, fault {fault:?}, envelope steps {env}");
    assert_eq!(fault, None);
    assert!(max_q < 2.53 && env > 0, "{max_q} {env}");
}

#[test]
fn velocity_beyond_the_limit_is_a_protective_stop() {
    let nominal = arm();
    let mut l = layer(&nominal);
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    let state = State { q, qd: V4::new(0.0, 0.0, 4.5, 0.0) };
    let tau = l.step(0.0, &state, &Reference::hold(q), DT).unwrap();
    let f = l.fault().unwrap();
    assert_eq!((f.check, f.joint, f.value), (Check::VelocityLimit, 2, 4.5));
    // Hold mode: gravity of the nominal model minus damping, within the limits.
    let SafeMode::HoldGravity { damping } = l.config().safe_mode else { panic!() };
    let expected = nominal.gravity(&q) - damping.component_mul(&state.qd);
    let expected = expected.zip_map(&l.config().effort_limit, |x, m| x.clamp(-m, m));
    assert!((tau - expected).amax() < 1e-12, "{tau} vs {expected}");
}

#[test]
fn implausible_readings_are_sensor_faults() {
    let nominal = arm();
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    let cases = [
        (State { q: V4::new(0.3, 0.5, 4.0, 0.1), qd: V4::zeros() }, Check::PositionImplausible, 2),
        (State { q, qd: V4::new(0.0, 20.0, 0.0, 0.0) }, Check::VelocityImplausible, 1),
        (State { q, qd: V4::new(0.0, 0.0, 0.0, f64::INFINITY) }, Check::NonFiniteVelocity, 3),
        (State { q: V4::new(0.3, 0.5, 2.6, 0.1), qd: V4::zeros() }, Check::PositionLimit, 2),
    ];
    for (state, check, joint) in cases {
        let mut l = layer(&nominal);
        let tau = l.step(0.5, &state, &Reference::hold(q), DT).unwrap();
        let f = l.fault().unwrap();
        assert_eq!((f.check, f.joint, f.time), (check, joint, 0.5));
        assert!(tau.iter().zip(l.config().effort_limit.iter()).all(|(t, m)| t.is_finite() && t.abs() <= *m));
    }
}

#[test]
fn watchdog_trips_on_k_overruns_within_the_window() {
    let nominal = arm();
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    let s = State::at_rest(q);
    let r = Reference::hold(q);
    // With the window equal to the limit only consecutive overruns count (the old behaviour):
    // two overruns, a good cycle, two overruns: no fault; the third consecutive one trips.
    let mut cfg = SafetyConfig::from_model(&nominal);
    cfg.overrun_window = cfg.overrun_limit;
    cfg.frozen_travel = V4::zeros(); // the reading is held constant on purpose here
    let c = Rbf::with_default_network(nominal, RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    let mut l = SafetyLayer::new(c, nominal, cfg).unwrap();
    for (k, cycle) in [2e-3, 2e-3, 1e-4, 2e-3, 2e-3].iter().enumerate() {
        l.step_timed(k as f64 * DT, &s, &r, DT, *cycle).unwrap();
    }
    assert_eq!(l.fault(), None);
    l.step_timed(5.0 * DT, &s, &r, DT, 2e-3).unwrap();
    let f = l.fault().unwrap();
    assert_eq!(f.check, Check::Deadline);
    assert!((f.time - 5.0 * DT).abs() < 1e-12);
    // The defaults (3 in any 10): the same pattern trips at the 4th cycle (3 overruns).
    let mut l = layer(&nominal);
    for (k, cycle) in [2e-3, 2e-3, 1e-4, 2e-3].iter().enumerate() {
        l.step_timed(k as f64 * DT, &s, &r, DT, *cycle).unwrap();
    }
    let f = l.fault().unwrap();
    assert_eq!(f.check, Check::Deadline);
    assert!((f.time - 3.0 * DT).abs() < 1e-12, "{f:?}");
    // A non-finite cycle time is a clock that cannot be trusted: at once.
    let mut l = layer(&nominal);
    l.step_timed(0.0, &s, &r, DT, f64::NAN).unwrap();
    assert_eq!(l.fault().map(|f| f.check), Some(Check::Deadline));
}

/// A controller that fails on demand.
struct Failing(bool);
impl Controller<f64, 4> for Failing {
    fn reset(&mut self) {}
    fn step(&mut self, _: f64, _: &State<f64, 4>, _: &Reference<f64, 4>, _: f64) -> Result<V4, Error> {
        if self.0 {
            Err(Error::SingularMassMatrix)
        } else {
            Ok(V4::repeat(f64::NAN))
        }
    }
}

#[test]
fn controller_error_or_nan_torque_is_a_fault_with_zero_torque() {
    let nominal = arm();
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    for fail in [true, false] {
        let mut cfg = SafetyConfig::from_model(&nominal);
        cfg.safe_mode = SafeMode::ZeroTorque;
        let mut l = SafetyLayer::new(Failing(fail), nominal, cfg).unwrap();
        let tau = l.step(0.0, &State::at_rest(q), &Reference::hold(q), DT).unwrap();
        assert_eq!(tau, V4::zeros());
        assert_eq!(l.fault().unwrap().check, Check::Controller);
    }
}

#[test]
fn fault_is_latched_until_cleared() {
    let nominal = arm();
    let mut l = layer(&nominal);
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    let r = Reference::hold(q);
    let mut bad = State::at_rest(q);
    bad.q[0] = f64::NAN;
    l.step(0.0, &State::at_rest(q), &r, DT).unwrap();
    l.step(DT, &bad, &r, DT).unwrap();
    let f = l.fault().unwrap();
    // Good readings do not clear it; the output stays the safe hold.
    let hold = l.step(2.0 * DT, &State::at_rest(q), &r, DT).unwrap();
    let g = l.fault().unwrap();
    assert_eq!((g.check, g.joint, g.time), (f.check, f.joint, f.time));
    // Trusted joints: gravity (the reading is the posture, no PD error); SR, whose position is
    // distrusted, ramps from the output at the fault (clamped between 0 and gravity) to gravity
    // at the last trusted posture within HOLD_GRAVITY_RAMP, never beyond it.
    let g0 = nominal.gravity(&q);
    assert!((hold - g0).remove_row(0).amax() < 1e-12, "{hold} vs {g0}");
    assert!(hold[0] * g0[0] >= 0.0 && hold[0].abs() <= g0[0].abs() + 1e-12, "{hold} vs {g0}");
    let mut copy = l; // a full, independent copy (the layer is Copy)
    let mut t = 3.0 * DT;
    let mut tau = hold;
    while t < 2.0 * DT + exo_core::HOLD_GRAVITY_RAMP + 2.0 * DT {
        tau = copy.step(t, &State::at_rest(q), &r, DT).unwrap();
        t += DT;
    }
    assert!((tau - g0).amax() < 1e-12, "{tau} vs {g0}");
    // Clearing is guarded (faults2.rs has the conditions): too soon here.
    assert!(matches!(
        l.clear_fault(Adaptation::Reset),
        Err(Error::ClearRefused { reason: ClearRefusal::TooSoon, .. })
    ));
    // After min_safe_time of plausible, changing readings in the safe state it clears.
    let steps = (MIN_SAFE_TIME / DT) as usize + 2;
    for k in 0..steps {
        let mut s = State::at_rest(q);
        s.q[0] += 1e-6 * (k % 2) as f64;
        l.step((3 + k) as f64 * DT, &s, &r, DT).unwrap();
    }
    l.clear_fault(Adaptation::Reset).unwrap();
    l.step((3 + steps) as f64 * DT, &State::at_rest(q), &r, DT).unwrap();
    assert_eq!(l.fault(), None);
}

#[test]
fn hold_mode_holds_the_arm_zero_torque_lets_it_fall() {
    // Fault at the first step, then 0.5 s without disturbance: hold keeps the arm near its
    // start, zero torque lets it swing down under gravity.
    let nominal = arm();
    let start = periodic_reference().sample(0.0).q;
    let drift = |mode: SafeMode<f64, 4>| {
        let mut cfg = SafetyConfig::from_model(&nominal);
        cfg.safe_mode = mode;
        let pid = Pid::new(PidGains::paper()).unwrap();
        let l = SafetyLayer::new(pid, nominal, cfg).unwrap();
        let mut ctrl = SensorFault::new(l, Corruption::Nan { joint: 0, from: 0.01 });
        let config = SimConfig { dt: DT, duration: 0.5, ..SimConfig::default() };
        let out = simulate(
            &nominal,
            &mut ctrl,
            &mut NoDisturbance,
            &Hold(start),
            State::at_rest(start),
            &config,
            |_| true,
        )
        .unwrap();
        assert_eq!(ctrl.inner.fault().unwrap().check, Check::NonFinitePosition);
        (out.final_state.q - start).amax()
    };
    let SafeMode::HoldGravity { damping } = SafetyConfig::from_model(&nominal).safe_mode else { panic!() };
    let hold = drift(SafeMode::HoldGravity { damping });
    let zero = drift(SafeMode::ZeroTorque);
    assert!(hold < 0.02, "hold drifted {hold} rad");
    assert!(zero > 0.2, "zero torque moved only {zero} rad");
}

#[test]
fn torque_rate_limit_bounds_the_change_per_step() {
    let nominal = arm();
    let mut cfg = SafetyConfig::from_model(&nominal);
    cfg.torque_rate_limit = Some(V4::repeat(200.0)); // N·m/s → 0.1 N·m per 0.5 ms step
                                                     // The reading is held constant while the torque ramps: the frozen-reading check would
                                                     // (rightly) trip; it is tested in faults2.rs.
    cfg.frozen_travel = V4::zeros();
    cfg.stale_frame_limit = 0; // and so would the stale-frame check (round 3)
    cfg.actuator_tolerance = V4::zeros(); // and the actuator check: torque changes, no motion
    let c = Rbf::with_default_network(nominal, RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    let mut l = SafetyLayer::new(c, nominal, cfg).unwrap();
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    let mut last = V4::zeros();
    for k in 0..200 {
        let tau =
            l.step(k as f64 * DT, &State::at_rest(q), &Reference::hold(q + V4::repeat(0.05)), DT).unwrap();
        assert!((tau - last).amax() <= 200.0 * DT + 1e-12, "step {k}: {tau} after {last}");
        last = tau;
    }
    assert_eq!(l.fault(), None);
}

#[test]
fn invalid_thresholds_are_refused() {
    let nominal = arm();
    let base = SafetyConfig::from_model(&nominal);
    let mut bad = [base; 5];
    bad[0].effort_limit[1] = 0.0;
    bad[1].soft_margin[0] = 10.0;
    bad[2].velocity_soft[3] = 100.0;
    bad[3].overrun_limit = 0;
    bad[4].deadline = Some(f64::NAN);
    for cfg in bad {
        let c = Pid::new(PidGains::paper()).unwrap();
        assert!(matches!(SafetyLayer::new(c, nominal, cfg), Err(Error::InvalidThreshold { .. })));
    }
    assert!(base.validate().is_ok());
}

#[test]
fn bounded_adaptation_reports_reaching_the_bound() {
    let nominal = arm();
    let plant = nominal.with_mass_scale(1.3).unwrap();
    let mut c = Rbf::with_default_network(nominal, RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    c.set_weight_bound(Some(V4::repeat(0.05))).unwrap();
    c.set_disturbance_bound(Some(V4::repeat(0.5))).unwrap();
    let mut ctrl = SensorFault::new(c, Corruption::None);
    let limit = nominal.effort_limits();
    let o = run_with(&plant, &mut ctrl, |_| None, limit, &mut PaperDisturbance, &periodic_reference(), 1.0);
    let c = &ctrl.inner;
    assert!(c.weight_bound_hits() > 0 && c.disturbance_bound_hits() > 0, "{o:?}");
    for col in c.network().weights().column_iter() {
        assert!(col.norm() <= 0.05 + 1e-12);
    }
    assert!(c.disturbance_estimate().amax() <= 0.5 + 1e-12);
    let mut c = *c;
    assert!(c.set_weight_bound(Some(V4::repeat(-1.0))).is_err());
    c.reset();
    assert_eq!((c.weight_bound_hits(), c.disturbance_bound_hits()), (0, 0));
}

#[test]
fn f32_layer_compiles_and_faults_the_same() {
    let nominal = exoskeleton_arm(1.75f32, 75.0f32).unwrap();
    let c = RbfnnDob::<f32, 4, 4, 128>::with_default_network(nominal, RbfnnDobGains::paper(), RbfInput::Q)
        .unwrap();
    let mut l = SafetyLayer::with_defaults(c, nominal).unwrap();
    let q = SVector::<f32, 4>::new(0.3, 0.5, 1.0, 0.1);
    let r = Reference::hold(q);
    let tau = l.step(0.0, &State::at_rest(q), &r, 1e-3).unwrap();
    assert!(tau.iter().all(|x| x.is_finite()) && l.fault().is_none());
    let mut bad = State::at_rest(q);
    bad.qd[1] = f32::INFINITY;
    let tau = l.step(1e-3, &bad, &r, 1e-3).unwrap();
    let limit = l.config().effort_limit;
    assert!(tau.iter().zip(limit.iter()).all(|(t, m)| t.is_finite() && t.abs() <= *m));
    assert_eq!(l.fault().map(|f| (f.check, f.joint)), Some((Check::NonFiniteVelocity, 1)));
}
