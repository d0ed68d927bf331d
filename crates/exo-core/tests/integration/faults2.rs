//! Fault suite, round 2 (issue "safety round 2", docs/safety.md fault matrix): faults that do
//! not move (a reading frozen at standstill or during the hold, a drifting position, a velocity
//! inconsistent with the position), the safe state that holds, limits bounded by the model,
//! guarded clearing, the k-of-n watchdog and chatter detection. Every simulated run checks that
//! the layer's torque is finite and within its limits at every step.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    periodic_reference, simulate, Adaptation, Chain, Check, ClearRefusal, Controller, Disturbance, Error,
    Fault, Hold, MinimumJerk, PaperDisturbance, PassiveJoint, Pid, PidGains, RbfInput, RbfnnDob,
    RbfnnDobGains, Reference, SVector, SafeMode, SafetyConfig, SafetyLayer, SimConfig, State, Status,
    StepInputs, Threshold, Trajectory, HOLD_STABILITY_MARGIN,
};

use crate::common;
use common::{arm, simulate_from_rest};

type V4 = SVector<f64, 4>;
type Rbf = RbfnnDob<f64, 4, 4, 128>;
type Layer<C> = SafetyLayer<f64, 4, C>;

const DT: f64 = 5e-4;

fn rbf(nominal: &Chain<f64, 4>, gains: RbfnnDobGains<f64, 4>) -> Rbf {
    Rbf::with_default_network(*nominal, gains, RbfInput::Q).unwrap()
}

/// What the test bench does to the reading the layer sees (the plant keeps the true state).
#[derive(Debug, Clone, Copy, Default)]
struct Scenario {
    /// Feed a cycle time of NaN at this time (a deadline fault: enters the hold, sensors fine).
    trip_at: Option<f64>,
    /// From this time the whole reading (q, q̇) is frozen.
    freeze_from: Option<f64>,
    /// The frozen reading's velocity is 0 (a velocity derived from the frozen position).
    freeze_velocity_zero: bool,
    /// Pass a sequence counter with every reading (frozen with the reading).
    counter: bool,
    /// (joint, from, rate): the position reading drifts at `rate` rad/s from `from`.
    drift: Option<(usize, f64, f64)>,
    /// (joint, from, factor): the velocity reading is multiplied by `factor` from `from`.
    velocity_scale: Option<(usize, f64, f64)>,
    /// Call `clear_fault` on every step (the "clear on every latch" misuse).
    clear_every_step: bool,
}

/// The layer inside the corrupting bench.
struct Bench<C: Controller<f64, 4>> {
    layer: Layer<C>,
    s: Scenario,
    held: Option<(State<f64, 4>, u64)>,
    seq: u64,
    clears: usize,
}

impl<C: Controller<f64, 4>> Bench<C> {
    fn new(layer: Layer<C>, s: Scenario) -> Self {
        Self { layer, s, held: None, seq: 0, clears: 0 }
    }
}

impl<C: Controller<f64, 4>> Controller<f64, 4> for Bench<C> {
    fn reset(&mut self) {
        self.layer.reset();
        self.held = None;
        self.seq = 0;
    }

    fn step(
        &mut self,
        t: f64,
        s: &State<f64, 4>,
        r: &Reference<f64, 4>,
        dt: f64,
    ) -> Result<V4, exo_core::Error> {
        let after = |x: Option<f64>| x.is_some_and(|from| t >= from - DT / 2.0);
        self.seq += 1;
        let mut m = *s;
        let mut seq = self.seq;
        if after(self.s.freeze_from) {
            let (h, hs) = *self.held.get_or_insert((*s, self.seq));
            m = h;
            if self.s.freeze_velocity_zero {
                m.qd = V4::zeros();
            }
            seq = hs;
        }
        if let Some((j, from, rate)) = self.s.drift {
            if t >= from {
                m.q[j] += rate * (t - from);
            }
        }
        if let Some((j, from, factor)) = self.s.velocity_scale {
            if t >= from {
                m.qd[j] *= factor;
            }
        }
        let trip = self.s.trip_at.is_some_and(|at| (t - at).abs() < DT / 2.0);
        let inputs = StepInputs {
            cycle_time: Some(if trip { f64::NAN } else { 0.0 }),
            sequence: self.s.counter.then_some(seq),
        };
        let tau = self.layer.step_with(t, &m, r, dt, inputs);
        if self.s.clear_every_step
            && self.layer.fault().is_some()
            && self.layer.clear_fault(Adaptation::Reset).is_ok()
        {
            self.clears += 1;
        }
        tau
    }
}

/// What one run measured (the fields not asserted on are printed for docs/safety.md).
#[derive(Debug)]
#[allow(dead_code)]
struct Run {
    status: Status<f64>,
    fault: Option<Fault<f64>>,
    hold_fault: Option<Fault<f64>>,
    /// Largest |τ_i| / limit_i.
    worst_ratio: f64,
    /// Largest excursion of the true position beyond the configured range, rad (≤ 0 inside).
    beyond_range: f64,
    /// Largest true |q − q(t_ref)| after `t_ref`, rad.
    moved: f64,
    final_q: V4,
}

fn run<C: Controller<f64, 4>, D: Disturbance<f64, 4>>(
    bench: &mut Bench<C>,
    plant: &Chain<f64, 4>,
    dist: &mut D,
    traj: &impl Trajectory<f64, 4>,
    duration: f64,
    t_ref: f64,
) -> Run {
    let cfg = *bench.layer.config();
    let config = SimConfig { dt: DT, duration, ..SimConfig::default() };
    let initial = State::at_rest(traj.sample(0.0).q);
    let (mut worst, mut beyond, mut moved) = (0.0f64, f64::NEG_INFINITY, 0.0f64);
    let mut q_ref: Option<V4> = None;
    let out = simulate(plant, bench, dist, traj, initial, &config, |s| {
        for i in 0..4 {
            let tau = s.raw_torque[i];
            assert!(tau.is_finite(), "non-finite torque at t = {}", s.t);
            worst = worst.max(tau.abs() / cfg.effort_limit[i]);
            beyond = beyond.max(s.q[i] - cfg.position_upper[i]).max(cfg.position_lower[i] - s.q[i]);
        }
        if s.t >= t_ref {
            let r = *q_ref.get_or_insert(s.q);
            moved = moved.max((s.q - r).amax());
        }
        true
    })
    .unwrap();
    assert!(worst <= 1.0 + 1e-12, "torque beyond its limit: {worst}");
    Run {
        status: out.status,
        fault: bench.layer.fault(),
        hold_fault: bench.layer.hold_fault(),
        worst_ratio: worst,
        beyond_range: beyond,
        moved,
        final_q: out.final_state.q,
    }
}

fn paper_layer(nominal: &Chain<f64, 4>, cfg: SafetyConfig<f64, 4>) -> Layer<Rbf> {
    SafetyLayer::new(rbf(nominal, RbfnnDobGains::paper()), *nominal, cfg).unwrap()
}

// ---- faults that do not move --------------------------------------------------------------

#[test]
fn reading_frozen_during_a_hold_is_detected_and_the_arm_stays_in_range() {
    // A deadline fault at 0.5 s enters the hold with good sensors; at 1.0 s the bus frame (q,
    // q̇ and its counter) freezes. The counter stops advancing: stale after 2 readings; the hold
    // then trusts no reading and holds gravity at the last trusted posture (and asks for the
    // brake). The patient is the passive arm (human.rs), as a real patient's arm is passive.
    let nominal = arm();
    let mut cfg = SafetyConfig::from_model(&nominal);
    cfg.brake = true;
    let s = Scenario { trip_at: Some(0.5), freeze_from: Some(1.0), counter: true, ..Scenario::default() };
    let mut bench = Bench::new(paper_layer(&nominal, cfg), s);
    let r = run(&mut bench, &nominal, &mut PassiveJoint::arm(), &periodic_reference(), 3.0, 1.0);
    eprintln!("frozen during hold: {r:?}");
    assert!(matches!(r.status, Status::Completed), "{r:?}");
    assert_eq!(r.fault.unwrap().check, Check::Deadline);
    let h = r.hold_fault.expect("the frozen reading is detected in the hold");
    assert_eq!(h.check, Check::StaleReading);
    // The first frozen frame repeats the counter of 1.0 s; the 2nd repeat trips.
    assert!((h.time - (1.0 + 2.0 * DT)).abs() < 1e-9, "{h:?}");
    assert_eq!(bench.layer.trusted(), ([false; 4], [false; 4]));
    assert!(bench.layer.brake());
    assert!(r.beyond_range <= 0.05, "the arm went {} rad past its range", r.beyond_range);
}

#[test]
fn reading_frozen_during_a_hold_without_a_counter() {
    // The same frozen frame without a counter. Round 3: the whole frame repeating exactly is a
    // stale frame after stale_frame_limit (10) readings, moving reference or standstill (before,
    // the stuck check saw it after 20 steps while the reference moved, and at a true standstill
    // nothing did). The arm stays in its range in both cases, because the hold keeps
    // compensating gravity at the frozen posture.
    let nominal = arm();
    let s = Scenario { trip_at: Some(0.5), freeze_from: Some(1.0), ..Scenario::default() };
    let start = periodic_reference().sample(0.0).q;
    let standstill = Hold(start);
    let trajs: [(&str, &dyn Trajectory<f64, 4>); 2] =
        [("moving reference", &periodic_reference()), ("standstill", &standstill)];
    for (name, traj) in trajs {
        let mut bench = Bench::new(paper_layer(&nominal, SafetyConfig::from_model(&nominal)), s);
        let r = run(&mut bench, &nominal, &mut PassiveJoint::arm(), &Wrap(traj), 3.0, 1.0);
        eprintln!("frozen during hold, no counter, {name}: {r:?}");
        assert_eq!(r.fault.unwrap().check, Check::Deadline);
        let h = r.hold_fault.expect("the stale-frame check sees it");
        assert_eq!(h.check, Check::StaleReading);
        assert!((h.time - (1.0 + 10.0 * DT)).abs() < 1e-9, "{h:?}");
        assert_eq!(bench.layer.trusted(), ([false; 4], [false; 4]));
        assert!(r.beyond_range <= 0.05, "{r:?}");
    }
}

/// A trajectory behind a reference (the bench's `run` takes a sized one).
struct Wrap<'a>(&'a dyn Trajectory<f64, 4>);

impl Trajectory<f64, 4> for Wrap<'_> {
    fn sample(&self, t: f64) -> Reference<f64, 4> {
        self.0.sample(t)
    }
}

#[test]
fn reading_frozen_at_standstill_is_detected_by_the_model() {
    // A slow exercise (minimum jerk over 0.1 rad in 4 s: ≤ 0.047 rad/s, below stuck_speed)
    // with a passive patient; at 1.0 s the reading freezes with a zero velocity (derived from
    // the frozen position). Neither the reference nor the reading says "moving", so the stuck
    // check cannot count; the controller winds up its torque against the growing error it
    // sees, and the model predicts motion from that change of torque that the reading lacks.
    let nominal = arm();
    let start = periodic_reference().sample(0.0).q;
    let slow = MinimumJerk::new(start, start + V4::repeat(0.1), 0.0, 4.0).unwrap();
    // (The whole frame repeats, which the stale-frame check of round 3 sees first, at 10
    // readings; off here, to show the model's check on its own.)
    let s = Scenario { freeze_from: Some(1.0), freeze_velocity_zero: true, ..Scenario::default() };
    let mut cfg = SafetyConfig::from_model(&nominal);
    cfg.stale_frame_limit = 0;
    let mut bench = Bench::new(paper_layer(&nominal, cfg), s);
    let r = run(&mut bench, &nominal, &mut PassiveJoint::arm(), &slow, 2.0, 1.0);
    eprintln!("frozen at standstill: {r:?}");
    let f = r.fault.expect("a fault");
    assert_eq!(f.check, Check::FrozenReading, "{f:?}");
    assert!(f.time > 1.0 && f.time < 1.1, "{f:?}");
}

#[test]
fn drifting_position_reading_is_detected() {
    // 0.5 rad/s of drift on WY from 1.0 s, the velocity reading true (the case).
    let nominal = arm();
    let s = Scenario { drift: Some((3, 1.0, 0.5)), ..Scenario::default() };
    let mut bench = Bench::new(paper_layer(&nominal, SafetyConfig::from_model(&nominal)), s);
    let r = run(&mut bench, &nominal, &mut PaperDisturbance, &periodic_reference(), 1.5, 1.0);
    eprintln!("drift 0.5 rad/s on WY: {r:?}");
    let f = r.fault.expect("a fault");
    assert!(matches!(f.check, Check::VelocityInconsistent | Check::PositionDrift), "{f:?}");
    assert_eq!(f.joint, 3);
    assert!(f.time > 1.0 && f.time <= 1.0 + 0.1, "{f:?}");
}

#[test]
fn slow_drift_is_caught_by_the_long_window() {
    // 0.15 rad/s on SP: below the short window's 0.5 rad/s, above the long one's 0.1 rad/s.
    let nominal = arm();
    let s = Scenario { drift: Some((1, 1.0, 0.15)), ..Scenario::default() };
    let mut bench = Bench::new(paper_layer(&nominal, SafetyConfig::from_model(&nominal)), s);
    let r = run(&mut bench, &nominal, &mut PaperDisturbance, &periodic_reference(), 1.5, 1.0);
    eprintln!("drift 0.15 rad/s on SP: {r:?}");
    let f = r.fault.expect("a fault");
    assert_eq!((f.check, f.joint), (Check::PositionDrift, 1), "{f:?}");
    assert!(f.time > 1.0 && f.time <= 1.0 + 0.2 + 1e-9, "{f:?}");
}

#[test]
fn velocity_reading_inconsistent_with_the_position_is_detected() {
    // The velocity reading of EP has the wrong sign from 1.0 s (a wiring or sign error).
    let nominal = arm();
    let s = Scenario { velocity_scale: Some((2, 1.0, -1.0)), ..Scenario::default() };
    let mut bench = Bench::new(paper_layer(&nominal, SafetyConfig::from_model(&nominal)), s);
    let r = run(&mut bench, &nominal, &mut PaperDisturbance, &periodic_reference(), 1.5, 1.0);
    eprintln!("EP velocity sign flipped: {r:?}");
    let f = r.fault.expect("a fault");
    assert_eq!((f.check, f.joint), (Check::VelocityInconsistent, 2), "{f:?}");
    assert!(f.time > 1.0 && f.time <= 1.0 + 0.05, "{f:?}");
    // Position and velocity disagree: the hold trusts neither on EP (no stiffness there) and
    // damps it with the position's finite difference.
    assert_eq!(bench.layer.trusted(), ([true, true, false, true], [true, true, false, true]));
}

#[test]
fn new_checks_stay_quiet_on_a_nominal_run_with_noise_free_and_noisy_readings() {
    // The nominal run of faults.rs already asserts no fault; here with the counter on too.
    let nominal = arm();
    let s = Scenario { counter: true, ..Scenario::default() };
    let mut bench = Bench::new(paper_layer(&nominal, SafetyConfig::from_model(&nominal)), s);
    let r = run(&mut bench, &nominal, &mut PaperDisturbance, &periodic_reference(), 3.0, 0.0);
    assert!(matches!(r.status, Status::Completed), "{r:?}");
    assert_eq!(r.fault, None, "{r:?}");
    assert_eq!(bench.layer.chatter_warnings(), 0);
}

#[test]
fn sequence_counter_going_backwards_or_repeating_is_stale() {
    let nominal = arm();
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    let (s, r) = (State::at_rest(q), Reference::hold(q));
    let with = |seq| StepInputs { cycle_time: None, sequence: Some(seq) };
    let mut l = paper_layer(&nominal, SafetyConfig::from_model(&nominal));
    l.step_with(0.0, &s, &r, DT, with(7)).unwrap();
    l.step_with(DT, &s, &r, DT, with(7)).unwrap(); // one repeat tolerated (stale_limit 2)
    assert_eq!(l.fault(), None);
    l.step_with(2.0 * DT, &s, &r, DT, with(8)).unwrap();
    l.step_with(3.0 * DT, &s, &r, DT, with(5)).unwrap();
    let f = l.fault().unwrap();
    assert_eq!((f.check, f.value), (Check::StaleReading, 0.0));
}

// ---- the safe state -----------------------------------------------------------------------

#[test]
fn hold_stability_is_checked_for_the_control_period() {
    let nominal = arm();
    let pid = || Pid::new(PidGains::paper()).unwrap();
    for dt in [5e-4, 1e-3] {
        let mut cfg = SafetyConfig::from_model(&nominal);
        cfg.control_period = Some(dt);
        assert!(SafetyLayer::new(pid(), nominal, cfg).is_ok(), "defaults refused at dt = {dt}");
    }
    // The cases: the defaults at 10 ms, hold_damping = 20 at 1 kHz.
    let mut slow = SafetyConfig::from_model(&nominal);
    slow.control_period = Some(0.01);
    let mut damped = SafetyConfig::from_model(&nominal);
    damped.control_period = Some(1e-3);
    damped.safe_mode = SafeMode::HoldGravity { damping: V4::repeat(20.0) };
    for cfg in [slow, damped] {
        match SafetyLayer::new(pid(), nominal, cfg) {
            Err(e @ Error::UnstableHold { joint, margin, required }) => {
                eprintln!("{e}");
                assert_eq!(required, HOLD_STABILITY_MARGIN);
                assert!(margin < required && joint < 4);
                assert!(format!("{e}").contains(&format!("{margin:.3}")));
            }
            other => panic!("expected UnstableHold, got {other:?}"),
        }
    }
}

/// Largest number of sign changes of the output torque on one joint over `steps` hold steps
/// at `dt`, after a fault at the first step, and the largest true motion.
fn hold_at(dt: f64, damping: f64, steps: usize) -> (usize, f64) {
    let nominal = arm();
    let mut cfg = SafetyConfig::from_model(&nominal);
    cfg.safe_mode = SafeMode::HoldGravity { damping: V4::repeat(damping) };
    let l = SafetyLayer::new(Pid::new(PidGains::paper()).unwrap(), nominal, cfg).unwrap();
    let start = periodic_reference().sample(0.0).q;
    let s = Scenario { trip_at: Some(0.0), ..Scenario::default() };
    let mut bench = Bench::new(l, s);
    let config = SimConfig { dt, duration: dt * steps as f64, ..SimConfig::default() };
    let mut last = V4::zeros();
    let mut flips = [0usize; 4];
    let mut moved = 0.0f64;
    let mut init = State::at_rest(start);
    init.qd = V4::repeat(0.5);
    simulate(&nominal, &mut bench, &mut PassiveJoint::arm(), &Hold(start), init, &config, |s| {
        for i in 0..4 {
            if s.raw_torque[i] * last[i] < 0.0 {
                flips[i] += 1;
            }
        }
        last = s.raw_torque;
        moved = moved.max((s.q - start).amax());
        true
    })
    .unwrap();
    assert_eq!(bench.layer.fault().unwrap().check, Check::Deadline);
    (*flips.iter().max().unwrap(), moved)
}

#[test]
fn hold_gains_are_scaled_to_stay_stable_at_any_dt() {
    // Without control_period nothing is refused, but the hold's gains are scaled at run time:
    // at 10 ms with the defaults and at 1 kHz with hold_damping = 20 (both diverged or chattered
    // at full torque before) the hold settles without chatter.
    for (dt, damping, steps) in [(0.01, 1.3, 100), (1e-3, 20.0, 1000)] {
        let (flips, moved) = hold_at(dt, damping, steps);
        eprintln!("hold at dt = {dt}, D = {damping}: {flips} sign changes, moved {moved} rad");
        assert!(flips <= 4, "dt = {dt}: the hold torque changed sign {flips} times");
        assert!(moved < 0.1, "dt = {dt}: moved {moved} rad");
    }
}

#[test]
fn hold_entry_is_ramped_at_the_rate_limit() {
    // The issue: entering the hold jumped 16.5 N·m in one 0.5 ms step against 500 N·m/s.
    let nominal = arm();
    let mut cfg = SafetyConfig::from_model(&nominal);
    cfg.torque_rate_limit = Some(V4::repeat(500.0));
    cfg.frozen_travel = V4::zeros(); // a constant reading on purpose
    cfg.stale_frame_limit = 0;
    cfg.actuator_tolerance = V4::zeros();
    let mut l = paper_layer(&nominal, cfg);
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    let reference = Reference::hold(q + V4::new(0.0, 0.3, 0.0, 0.0));
    let mut last = V4::zeros();
    let mut worst: f64 = 0.0;
    for k in 0..400 {
        let mut s = State::at_rest(q);
        if k == 200 {
            s.q[1] = f64::NAN; // a fault, with the controller's torque far from the hold's
        }
        let tau = l.step(k as f64 * DT, &s, &reference, DT).unwrap();
        worst = worst.max((tau - last).amax());
        last = tau;
    }
    assert_eq!(l.fault().unwrap().check, Check::NonFinitePosition);
    assert!(worst <= 500.0 * DT + 1e-12, "a step changed the torque by {worst} N·m");
}

#[test]
fn hold_pulls_back_to_the_last_trusted_posture_and_applies_the_soft_zone() {
    let nominal = arm();
    let mut l = paper_layer(&nominal, SafetyConfig::from_model(&nominal));
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    l.step(0.0, &State::at_rest(q), &Reference::hold(q), DT).unwrap();
    let mut bad = State::at_rest(q);
    bad.qd[0] = f64::NAN;
    l.step(DT, &bad, &Reference::hold(q), DT).unwrap();
    let cfg = *l.config();
    // Displaced by 0.1 rad on SP: the hold pushes back with its stiffness.
    let mut away = State::at_rest(q);
    away.q[1] += 0.1;
    let tau = l.safe_torque(&away);
    let g = nominal.gravity(&away.q);
    assert!((tau[1] - g[1] - (-cfg.hold_stiffness[1] * 0.1)).abs() < 1e-9, "{tau} vs {g}");
    // Inside EP's soft zone: the envelope torque adds to the PD term.
    let mut near = State::at_rest(q);
    near.q[2] = cfg.position_upper[2] - 0.5 * cfg.soft_margin[2];
    let tau = l.safe_torque(&near);
    let pd = nominal.gravity(&near.q)[2] - cfg.hold_stiffness[2] * (near.q[2] - q[2]);
    let soft = -cfg.soft_stiffness[2] * 0.5 * cfg.soft_margin[2];
    assert!((tau[2] - (pd + soft).clamp(-cfg.effort_limit[2], cfg.effort_limit[2])).abs() < 1e-9);
    // SR's velocity is distrusted: it is damped with the position's finite difference.
    assert_eq!(l.trusted().1, [false, true, true, true]);
}

// ---- limits bounded by the model ------------------------------------------------------------

#[test]
fn absurd_limits_are_refused() {
    let nominal = arm();
    let base = SafetyConfig::from_model(&nominal);
    let effort = nominal.effort_limits();
    let mut cases = [base; 5];
    cases[0].effort_limit[0] = 1e300;
    cases[1].effort_limit = effort * 10.0;
    cases[2].velocity_limit[2] = 1e300;
    cases[2].velocity_soft[2] = 1e300;
    cases[2].velocity_plausible[2] = 1e300;
    cases[3].position_upper[1] = 1e300;
    cases[4].position_lower[3] = -1e300;
    let expected = [
        (Threshold::EffortLimit, 0, 1e300, effort[0]),
        (Threshold::EffortLimit, 0, 10.0 * effort[0], effort[0]),
        (Threshold::VelocityLimit, 2, 1e300, nominal.velocity_limits()[2]),
        (Threshold::PositionLimits, 1, 1e300, nominal.joints()[1].limits.upper),
        (Threshold::PositionLimits, 3, -1e300, nominal.joints()[3].limits.lower),
    ];
    for (cfg, (t, j, g, m)) in cases.iter().zip(expected) {
        let e = SafetyLayer::new(Pid::new(PidGains::paper()).unwrap(), nominal, *cfg).unwrap_err();
        assert_eq!(e, Error::LimitBeyondModel { threshold: t, joint: j, given: g, model: m });
        assert!(format!("{e}").contains("beyond the model's limit"), "{e}");
    }
}

#[test]
fn limits_may_be_tightened_never_loosened() {
    let nominal = arm();
    let base = SafetyConfig::from_model(&nominal);
    let mut l = SafetyLayer::new(Pid::new(PidGains::paper()).unwrap(), nominal, base).unwrap();
    let mut tight = base;
    tight.effort_limit *= 0.5;
    tight.velocity_limit *= 0.5;
    tight.velocity_soft *= 0.5;
    tight.torque_rate_limit = Some(V4::repeat(1000.0));
    tight.position_upper[2] -= 0.2;
    l.set_config(tight).unwrap();
    let mut looser = [tight; 4];
    looser[0].effort_limit[3] *= 1.5;
    looser[1].position_upper[2] += 0.1;
    looser[2].torque_rate_limit = None;
    looser[3].torque_rate_limit = Some(V4::repeat(2000.0));
    let expected = [
        (Threshold::EffortLimit, 3),
        (Threshold::PositionLimits, 2),
        (Threshold::TorqueRateLimit, 0),
        (Threshold::TorqueRateLimit, 0),
    ];
    for (cfg, (t, j)) in looser.iter().zip(expected) {
        assert_eq!(l.set_config(*cfg), Err(Error::LimitLoosened { threshold: t, joint: j }));
        assert_eq!(*l.config(), tight, "a refused change must change nothing");
    }
    // Tightening further is fine; an invalid tightening (zero effort) is still refused.
    let mut tighter = tight;
    tighter.effort_limit *= 0.5;
    l.set_config(tighter).unwrap();
    let mut zero = tighter;
    zero.effort_limit[0] = 0.0;
    assert!(matches!(l.set_config(zero), Err(Error::InvalidThreshold { .. })));
}

// ---- guarded clearing -----------------------------------------------------------------------

#[test]
fn clearing_is_guarded() {
    let nominal = arm();
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    let r = Reference::hold(q + V4::repeat(0.01));
    let mut cfg = SafetyConfig::from_model(&nominal);
    cfg.min_safe_time = 0.05;
    cfg.frozen_travel = V4::zeros(); // synthetic readings, nearly constant on purpose
    let mut l = paper_layer(&nominal, cfg);
    let wiggle = |k: usize| 1e-6 * (k % 2) as f64;
    let mut t = 0.0;
    let mut k = 0usize;
    let mut ep = 0.0; // EP's displacement, rad
    let mut feed = |l: &mut Layer<Rbf>, t: &mut f64, qd_ep: f64, move_sr: bool, steps: usize| {
        for _ in 0..steps {
            let mut s = State::at_rest(q);
            s.q[0] += if move_sr { wiggle(k) } else { 0.0 };
            s.q[1] += wiggle(k);
            ep += qd_ep * DT;
            s.q[2] += ep;
            s.qd[2] = qd_ep;
            l.step(*t, &s, &r, DT).unwrap();
            *t += DT;
            k += 1;
        }
    };
    feed(&mut l, &mut t, 0.0, true, 100);
    // A NaN velocity on SR latches a fault; SR's velocity is distrusted.
    let mut bad = State::at_rest(q);
    bad.qd[0] = f64::NAN;
    l.step(t, &bad, &r, DT).unwrap();
    t += DT;
    assert_eq!(l.fault().unwrap().check, Check::NonFiniteVelocity);
    let refused = |l: &mut Layer<Rbf>| match l.clear_fault(Adaptation::Reset) {
        Err(Error::ClearRefused { reason, joint }) => (reason, joint),
        other => panic!("expected a refusal, got {other:?}"),
    };
    assert_eq!(refused(&mut l), (ClearRefusal::TooSoon, 0));
    // Long enough, but SR's reading has not been seen changing since it was distrusted.
    let steps = (0.05 / DT) as usize + 2;
    feed(&mut l, &mut t, 0.0, false, steps);
    assert_eq!(refused(&mut l), (ClearRefusal::SensorNotHealthy, 0));
    // SR alive again, but EP moving faster than velocity_soft (3.2 rad/s): outside the envelope.
    feed(&mut l, &mut t, 3.5, true, steps);
    assert_eq!(refused(&mut l), (ClearRefusal::OutsideEnvelope, 2));
    assert!(l.fault().is_some(), "a refusal changes nothing");
    // Slow again: clears, resetting the adaptation.
    let w_before = l.inner().network().weights().norm();
    assert!(w_before > 0.0);
    feed(&mut l, &mut t, 0.0, true, 2);
    l.clear_fault(Adaptation::Reset).unwrap();
    assert_eq!(l.fault(), None);
    assert_eq!(l.inner().network().weights().norm(), 0.0);
    // Keep: the adaptation survives a clear.
    feed(&mut l, &mut t, 0.0, true, 100);
    let kept = l.inner().network().weights().norm();
    assert!(kept > 0.0);
    l.step(t, &bad, &r, DT).unwrap();
    t += DT;
    feed(&mut l, &mut t, 0.0, true, steps);
    l.clear_fault(Adaptation::Keep).unwrap();
    assert_eq!(l.inner().network().weights().norm(), kept);
}

#[test]
fn clearing_on_every_latch_does_not_keep_a_stuck_encoder_in_service() {
    // The issue: clearing at every latch kept a stuck encoder in service (617 clears). A stuck
    // SP encoder from 1.0 s, clear_fault tried at every step: the distrusted sensor is never
    // seen healthy (its reading does not change), so it never clears.
    let nominal = arm();
    let s = Scenario { freeze_from: Some(1.0), clear_every_step: true, ..Scenario::default() };
    let mut bench = Bench::new(paper_layer(&nominal, SafetyConfig::from_model(&nominal)), s);
    let r = run(&mut bench, &nominal, &mut PassiveJoint::arm(), &periodic_reference(), 2.5, 1.0);
    eprintln!("clear on every latch: {} clears, {r:?}", bench.clears);
    assert_eq!(bench.clears, 0, "{r:?}");
    assert!(r.fault.is_some());
    assert!(r.beyond_range <= 0.05, "{r:?}");
}

// ---- watchdog and chatter -------------------------------------------------------------------

#[test]
fn two_overruns_in_every_three_cycles_trip_the_watchdog() {
    let nominal = arm();
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    let mut cfg = SafetyConfig::from_model(&nominal);
    cfg.frozen_travel = V4::zeros(); // a constant reading on purpose
    let mut l = paper_layer(&nominal, cfg);
    let (s, r) = (State::at_rest(q), Reference::hold(q));
    let mut tripped = None;
    for k in 0..30 {
        // 10× the deadline (dt) on cycles 0, 1 of every 3: not above max_cycle_factor × dt.
        let cycle = if k % 3 == 2 { 0.5 * DT } else { 10.0 * DT };
        l.step_timed(k as f64 * DT, &s, &r, DT, cycle).unwrap();
        if tripped.is_none() && l.fault().is_some() {
            tripped = Some(k);
        }
    }
    assert_eq!(l.fault().unwrap().check, Check::Deadline);
    assert_eq!(tripped, Some(3), "3 overruns within 10 cycles: at the 4th cycle");
    // One cycle beyond max_cycle_factor × deadline trips at once.
    let mut l = paper_layer(&nominal, cfg);
    l.step_timed(0.0, &s, &r, DT, 10.5 * DT).unwrap();
    assert_eq!(l.fault().unwrap().check, Check::Deadline);
}

#[test]
fn chatter_from_a_huge_k_l_is_flagged() {
    let nominal = arm();
    let mut gains = RbfnnDobGains::paper();
    gains.k_l *= 1000.0;
    let c = rbf(&nominal, gains);
    let layer = SafetyLayer::new(c, nominal, SafetyConfig::from_model(&nominal)).unwrap();
    let mut bench = Bench::new(layer, Scenario::default());
    let r = run(&mut bench, &nominal, &mut PaperDisturbance, &periodic_reference(), 0.5, 0.0);
    eprintln!("huge K_l: {r:?}, warnings {}", bench.layer.chatter_warnings());
    let f = r.fault.expect("chatter is a fault");
    assert_eq!(f.check, Check::Chatter, "{f:?}");
    assert!(f.value >= 16.0 && f.time < 0.1, "{f:?}");
    assert!(bench.layer.chatter_warnings() > 0);
}

#[test]
fn paper_gains_at_one_kilohertz_warn_of_chatter_without_a_fault() {
    // At 1 kHz the paper's wrist gains ring at full torque (Table 2 footnote, docs): warnings,
    // below the fault threshold.
    let nominal = arm();
    let c = rbf(&nominal, RbfnnDobGains::paper());
    let mut l = SafetyLayer::new(c, nominal, SafetyConfig::from_model(&nominal)).unwrap();
    let config = SimConfig { dt: 1e-3, duration: 3.0, ..SimConfig::default() };
    let traj = periodic_reference();
    let out = simulate_from_rest(&nominal, &mut l, &mut PaperDisturbance, &traj, &config, |_| true);
    eprintln!(
        "paper gains at 1 kHz: {:?}, fault {:?}, chatter warnings {}",
        out.status,
        l.fault(),
        l.chatter_warnings()
    );
    assert!(!matches!(l.fault(), Some(Fault { check: Check::Chatter, .. })), "{:?}", l.fault());
    assert!(l.chatter_warnings() > 0);
}
