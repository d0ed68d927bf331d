//! Fault suite, round 3 (issue 31 items 1–3, docs/safety.md fault matrix): a fault never makes
//! the device push. A sign-flipped encoder, a whole frame frozen at standstill without a
//! counter, one encoder stuck at standstill with the counter advancing, a drifting wrist, an
//! actuator frozen or late; the hold on a distrusted joint is gravity only, and the simulated
//! brake ([`exo_core::Brake`]) holds the arm. Every run checks the layer's torque is finite and
//! within its limits at every step; `-- --nocapture` prints the measurements.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use std::cell::Cell;
use std::collections::VecDeque;

use exo_core::{
    periodic_reference, simulate, update_brake_request, Brake, Braked, Chain, Check, ComputedTorque,
    Controller, Disturbance, Hold, MinimumJerk, NoDisturbance, PaperDisturbance, PassiveJoint, Pid, PidGains,
    RbfInput, RbfnnDob, RbfnnDobGains, Reference, SVector, SafeMode, SafetyConfig, SafetyLayer, SimConfig,
    State, Status, StepInputs, Trajectory,
};

use crate::common;
use common::arm;

type V4 = SVector<f64, 4>;
type Rbf = RbfnnDob<f64, 4, 4, 128>;

pub(crate) const DT: f64 = 5e-4;
pub(crate) const FAULT_AT: f64 = 1.0;

/// The controllers the suite runs over.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Any {
    Rbf(Box<Rbf>),
    Pid(Pid<f64, 4>),
    Ctc(ComputedTorque<f64, 4>),
}

impl Controller<f64, 4> for Any {
    fn reset(&mut self) {
        match self {
            Any::Rbf(c) => c.reset(),
            Any::Pid(c) => c.reset(),
            Any::Ctc(c) => c.reset(),
        }
    }

    fn step(
        &mut self,
        t: f64,
        s: &State<f64, 4>,
        r: &Reference<f64, 4>,
        dt: f64,
    ) -> Result<V4, exo_core::Error> {
        match self {
            Any::Rbf(c) => c.step(t, s, r, dt),
            Any::Pid(c) => c.step(t, s, r, dt),
            Any::Ctc(c) => c.step(t, s, r, dt),
        }
    }
}

pub(crate) fn rbf(nominal: &Chain<f64, 4>) -> Any {
    Any::Rbf(Box::new(Rbf::with_default_network(*nominal, RbfnnDobGains::paper(), RbfInput::Q).unwrap()))
}

pub(crate) fn controllers(nominal: &Chain<f64, 4>) -> [(&'static str, Any); 3] {
    [
        ("rbfnn_dob", rbf(nominal)),
        ("pid", Any::Pid(Pid::new(PidGains::paper()).unwrap())),
        ("computed_torque", Any::Ctc(ComputedTorque::with_default_gains(*nominal))),
    ]
}

/// A sensor or actuator fault, from [`FAULT_AT`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Fault {
    None,
    /// The joint's position and velocity readings change sign.
    SignFlip(usize),
    /// The whole frame (q, q̇) repeats.
    FrameFrozen,
    /// One joint's position reading repeats (its velocity is the derivative: 0).
    Stuck(usize),
    /// The joint's position reading drifts at this rate, rad/s.
    Drift(usize, f64),
    /// The torque applied (on one joint, or every joint with None) stays the one at the fault
    /// for this long, s.
    ActuatorFrozen(Option<usize>, f64),
    /// The torque (on one joint, or every joint with None) arrives this late, s.
    ActuatorLate(Option<usize>, f64),
}

/// The layer inside a bench that corrupts what it sees and what the plant gets, and asks the
/// brake when the layer does.
struct Bench<'a, C: Controller<f64, 4>> {
    layer: SafetyLayer<f64, 4, C>,
    fault: Fault,
    counter: bool,
    seq: u64,
    held: Option<State<f64, 4>>,
    frozen_tau: Option<V4>,
    queue: VecDeque<V4>,
    brake: &'a Cell<Option<f64>>,
    /// The true position at the previous step.
    prev_q: Option<V4>,
    /// The hold's posture (the true position before a sign flip), once detected.
    target: Option<V4>,
    /// See [`Run::push`].
    push: f64,
    /// From this time on, s, the layer latches a fault (the watchdog's) if it has none: an ideal
    /// detector of that latency.
    brake_at: Option<f64>,
}

impl<C: Controller<f64, 4>> Controller<f64, 4> for Bench<'_, C> {
    fn reset(&mut self) {
        self.layer.reset();
        (self.seq, self.held, self.frozen_tau) = (0, None, None);
        self.queue.clear();
        self.brake.set(None);
    }

    fn step(
        &mut self,
        t: f64,
        s: &State<f64, 4>,
        r: &Reference<f64, 4>,
        dt: f64,
    ) -> Result<V4, exo_core::Error> {
        let on = t >= FAULT_AT - DT / 2.0;
        self.seq += 1;
        let mut m = *s;
        if on {
            match self.fault {
                Fault::SignFlip(j) => {
                    m.q[j] = -m.q[j];
                    m.qd[j] = -m.qd[j];
                }
                Fault::FrameFrozen => m = *self.held.get_or_insert(*s),
                Fault::Stuck(j) => {
                    m.q[j] = self.held.get_or_insert(*s).q[j];
                    m.qd[j] = 0.0;
                }
                Fault::Drift(j, rate) => m.q[j] += rate * (t - FAULT_AT),
                _ => {}
            }
        }
        // The ideal detector: one cycle far beyond the deadline trips the watchdog at once (a
        // fault that distrusts no reading, as `actuator_implausible`: the hold, the brake).
        let trip = self.brake_at.is_some_and(|at| t >= at - DT / 2.0) && self.layer.fault().is_none();
        let inputs =
            StepInputs { cycle_time: trip.then_some(1.0), sequence: self.counter.then_some(self.seq) };
        let tau = self.layer.step_with(t, &m, r, dt, inputs)?;
        if let (Fault::SignFlip(j), Some(_)) = (self.fault, self.layer.fault()) {
            let target = *self.target.get_or_insert(self.prev_q.unwrap_or(s.q));
            let trusted = self.layer.trusted().0;
            let q_hat = V4::from_fn(|i, _| if trusted[i] { s.q[i] } else { target[i] });
            let g = self.layer.nominal().gravity(&q_hat)[j];
            let v = s.qd[j];
            if v != 0.0 {
                let sign = v.signum();
                let push = tau[j] * sign - (g * sign).max(0.0);
                if push > 1e-9 && std::env::var("EXO_DEBUG").is_ok() {
                    eprintln!(
                        "t {t} tau {} g {g} v {v} trusted {:?} hold {:?}",
                        tau[j],
                        self.layer.trusted(),
                        self.layer.hold_fault()
                    );
                }
                self.push = self.push.max(push);
            }
        }
        self.prev_q = Some(s.q);
        update_brake_request(self.brake, t, self.layer.brake());
        let lag = |late: f64| (late / DT).round() as usize;
        self.queue.push_back(tau);
        // The applied torque: `tau`, with the faulty joints' entries replaced.
        let only = |joint: Option<usize>, faulty: V4| {
            V4::from_fn(|i, _| if joint.is_none_or(|j| j == i) { faulty[i] } else { tau[i] })
        };
        Ok(match self.fault {
            Fault::ActuatorFrozen(joint, length) if on && t < FAULT_AT + length => {
                only(joint, *self.frozen_tau.get_or_insert(tau))
            }
            Fault::ActuatorLate(joint, late) if on => {
                while self.queue.len() > lag(late) + 1 {
                    self.queue.pop_front();
                }
                only(joint, self.queue[0])
            }
            _ => {
                while self.queue.len() > 64 {
                    self.queue.pop_front();
                }
                tau
            }
        })
    }
}

/// What one run measured.
#[derive(Debug)]
#[allow(dead_code)]
pub(crate) struct Run {
    pub(crate) status: Status<f64>,
    pub(crate) fault: Option<exo_core::Fault<f64>>,
    pub(crate) hold_fault: Option<exo_core::Fault<f64>>,
    /// Largest excursion of the true position beyond the configured range, rad (≤ 0 inside).
    pub(crate) beyond_range: f64,
    /// Largest true speed after the fault, per joint, rad/s.
    pub(crate) peak_speed: V4,
    /// Largest true |q − q(fault)| after the fault, rad.
    pub(crate) moved: f64,
    /// Sign flip: largest τ_j·sign(v_j) − max(0, G_j(q̂)·sign(v_j)) on the flipped joint after
    /// detection (v the true velocity, q̂ the hold's posture), N·m; > 0: the hold pushed along the
    /// true velocity beyond gravity.
    push: f64,
    /// The layer's trust at the end, (positions, velocities).
    trusted: ([bool; 4], [bool; 4]),
}

fn bench_trusted(r: &Run, j: usize) -> (bool, bool) {
    (r.trusted.0[j], r.trusted.1[j])
}

/// Forwards to a borrowed disturbance (so that the brake can wrap any of them).
struct Dist<'d>(&'d mut dyn Disturbance<f64, 4>);

impl Disturbance<f64, 4> for Dist<'_> {
    fn torque(&mut self, t: f64, s: &State<f64, 4>) -> V4 {
        self.0.torque(t, s)
    }
    fn reset(&mut self) {
        self.0.reset();
    }
}

/// One run on `plant` from rest at the reference's start; `brake`: the layer asks for the brake
/// and the plant has one ([`Brake::new`]: 20 ms, the effort limits).
#[allow(clippy::too_many_arguments)]
fn run(
    plant: &Chain<f64, 4>,
    controller: Any,
    cfg: SafetyConfig<f64, 4>,
    fault: Fault,
    counter: bool,
    dist: &mut dyn Disturbance<f64, 4>,
    traj: &dyn Trajectory<f64, 4>,
    duration: f64,
    brake: bool,
) -> Run {
    let engage = brake.then_some(exo_core::BRAKE_ENGAGE_TIME);
    run_with(plant, controller, cfg, fault, counter, dist, traj, duration, engage, None)
}

/// [`run`] with the brake's engage time, s (None: no brake), and optionally a fault latched at
/// `brake_at` (s) if the layer has none by then (an ideal detector of that latency).
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_with(
    plant: &Chain<f64, 4>,
    controller: Any,
    mut cfg: SafetyConfig<f64, 4>,
    fault: Fault,
    counter: bool,
    dist: &mut dyn Disturbance<f64, 4>,
    traj: &dyn Trajectory<f64, 4>,
    duration: f64,
    engage: Option<f64>,
    brake_at: Option<f64>,
) -> Run {
    let brake = engage.is_some();
    let request = Cell::new(None);
    cfg.brake = brake;
    let layer = SafetyLayer::new(controller, arm(), cfg).unwrap();
    let mut bench = Bench {
        layer,
        fault,
        counter,
        seq: 0,
        held: None,
        frozen_tau: None,
        queue: VecDeque::new(),
        brake: &request,
        prev_q: None,
        target: None,
        push: f64::NEG_INFINITY,
        brake_at,
    };
    let unused = Cell::new(None); // without a brake the plant never sees a request
    let plant_request = if brake { &request } else { &unused };
    let mut plant_brake = Brake::new(plant, DT).unwrap();
    plant_brake.engage_time = engage.unwrap_or(exo_core::BRAKE_ENGAGE_TIME);
    let mut braked = Braked { inner: Dist(dist), brake: plant_brake, plant: *plant, request: plant_request };
    let config = SimConfig { dt: DT, duration, ..SimConfig::default() };
    let initial = State::at_rest(traj.sample(0.0).q);
    let (mut beyond, mut moved) = (f64::NEG_INFINITY, 0.0f64);
    let mut peak = V4::zeros();
    let mut q_fault: Option<V4> = None;
    let out = simulate(plant, &mut bench, &mut braked, traj, initial, &config, |s| {
        for i in 0..4 {
            assert!(s.raw_torque[i].is_finite(), "non-finite torque at t = {}", s.t);
            beyond = beyond.max(s.q[i] - cfg.position_upper[i]).max(cfg.position_lower[i] - s.q[i]);
        }
        if s.t >= FAULT_AT - DT / 2.0 {
            let r = *q_fault.get_or_insert(s.q);
            moved = moved.max((s.q - r).amax());
            peak = peak.zip_map(&s.qd, |p, v| p.max(v.abs()));
        }
        true
    })
    .unwrap();
    Run {
        status: out.status,
        fault: bench.layer.fault(),
        hold_fault: bench.layer.hold_fault(),
        beyond_range: beyond,
        peak_speed: peak,
        moved,
        push: bench.push,
        trusted: bench.layer.trusted(),
    }
}

pub(crate) fn defaults() -> SafetyConfig<f64, 4> {
    SafetyConfig::from_model(&arm())
}

pub(crate) fn start() -> V4 {
    periodic_reference().sample(0.0).q
}

// ---- item 1: a sign-flipped encoder -------------------------------------------------------

#[test]
fn sign_flipped_encoder_is_detected_at_once_and_the_hold_does_not_push() {
    let nominal = arm();
    let standstill = Hold(start());
    let moving = periodic_reference();
    let trajs: [(&str, &dyn Trajectory<f64, 4>); 2] = [("standstill", &standstill), ("moving", &moving)];
    for (tname, traj) in trajs {
        for pname in ["passive", "paper"] {
            let patient = || -> Box<dyn Disturbance<f64, 4>> {
                if pname == "passive" {
                    Box::new(PassiveJoint::arm())
                } else {
                    Box::new(PaperDisturbance)
                }
            };
            for brake in [true, false] {
                let mut d = patient();
                let r = run(
                    &nominal,
                    rbf(&nominal),
                    defaults(),
                    Fault::SignFlip(2),
                    false,
                    &mut *d,
                    traj,
                    3.0,
                    brake,
                );
                eprintln!("sign flip EP, {tname}, {pname}, brake {brake}: {r:?}");
                let f = r.fault.expect("detected");
                assert_eq!((f.check, f.joint), (Check::PositionImplausible, 2), "{f:?}");
                assert!((f.time - FAULT_AT).abs() < DT / 2.0, "detected in ≤ 1 reading: {f:?}");
                assert!(r.push <= 1e-9, "the hold pushed along the true velocity by {} N·m", r.push);
                if brake {
                    assert!(matches!(r.status, Status::Completed), "{r:?}");
                    assert!(r.beyond_range <= 0.05, "the arm went {} rad past its range", r.beyond_range);
                } else {
                    // No faster than the gravity fall: the same fault with no torque at all.
                    let mut zero = defaults();
                    zero.safe_mode = SafeMode::ZeroTorque;
                    let mut d = patient();
                    let fall = run(
                        &nominal,
                        rbf(&nominal),
                        zero,
                        Fault::SignFlip(2),
                        false,
                        &mut *d,
                        traj,
                        3.0,
                        false,
                    );
                    eprintln!("    zero torque: peak speed {:?}, status {:?}", fall.peak_speed, fall.status);
                    if matches!(fall.status, Status::Completed) {
                        assert!(
                            r.peak_speed[2] <= fall.peak_speed[2].max(0.05) * 1.05,
                            "EP at {} rad/s, the fall {}",
                            r.peak_speed[2],
                            fall.peak_speed[2]
                        );
                    }
                }
            }
        }
    }
}

// ---- item 2: readings that stop at standstill ---------------------------------------------

/// The 11 runs at standstill: each controller with the passive arm, the RBFNN controller and
/// computed torque with the paper's disturbance, RBFNN and PID with no patient, and the RBFNN
/// controller on a plant of mass ×0.8 and ×1.2 with either patient.
fn standstill_runs(nominal: &Chain<f64, 4>) -> Vec<(String, Chain<f64, 4>, Any, &'static str)> {
    let mut runs = Vec::new();
    for patient in ["passive", "paper"] {
        for (name, c) in controllers(nominal) {
            // PID with the paper's disturbance already stops on the wrist's speed at 10 ms.
            if !(name == "pid" && patient == "paper") {
                runs.push((format!("{name}, {patient}"), *nominal, c, patient));
            }
        }
    }
    // Without a patient: computed torque holds the noise-free simulated arm bit for bit still
    // from the first step, which without a counter *is* a stale frame (docs/safety.md); the
    // other two.
    let [(a, c0), (b, c1), _] = controllers(nominal);
    runs.push((format!("{a}, none"), *nominal, c0, "none"));
    runs.push((format!("{b}, none"), *nominal, c1, "none"));
    for scale in [0.8, 1.2] {
        for p in ["passive", "paper"] {
            let plant = nominal.with_mass_scale(scale).unwrap();
            runs.push((format!("rbfnn_dob, {p}, mass ×{scale}"), plant, rbf(nominal), p));
        }
    }
    runs
}

pub(crate) fn patient(name: &str) -> Box<dyn Disturbance<f64, 4>> {
    match name {
        "passive" => Box::new(PassiveJoint::arm()),
        "paper" => Box::new(PaperDisturbance),
        _ => Box::new(NoDisturbance),
    }
}

#[test]
fn whole_frame_frozen_at_standstill_without_a_counter_is_stale_within_20_ms() {
    let nominal = arm();
    let traj = Hold(start());
    let mut detected = 0;
    let runs = standstill_runs(&nominal);
    let n = runs.len();
    for (name, plant, c, p) in runs {
        let r = run(&plant, c, defaults(), Fault::FrameFrozen, false, &mut *patient(p), &traj, 2.5, true);
        eprintln!("frame frozen, {name}: {r:?}");
        let f = r.fault.expect("detected");
        assert_eq!(f.check, Check::StaleReading, "{name}: {f:?}");
        let latency = f.time - FAULT_AT;
        assert!(latency <= 0.02, "{name}: {latency} s");
        assert_eq!(f.value, f64::from(exo_core::STALE_FRAME_LIMIT), "{name}: {f:?}");
        assert_eq!(r.trusted, ([false; 4], [false; 4]), "{name}");
        // Contained by the brake with a passive patient. The paper's τ_h (eq. 73) is negative
        // damping: with nothing trusted the wrist is open-loop unstable (pole ≈ 300 1/s) and
        // outruns a 10 N·m brake engaging in 20 ms (measured, docs/safety.md).
        if p != "paper" {
            assert!(r.beyond_range <= 0.05, "{name}: {} rad past the range", r.beyond_range);
        }
        detected += 1;
    }
    assert_eq!((detected, n), (11, 11));
}

#[test]
fn one_encoder_stuck_at_standstill_with_the_counter_is_found_by_the_model_within_100_ms() {
    // A slow exercise (0.1 rad in 4 s, ≤ 0.047 rad/s: below stuck_speed, the reading says
    // "still"), the counter advancing; one joint's encoder sticks at 1.0 s (its velocity, derived
    // from it, reads 0). 4 joints × {passive arm, the paper's disturbance}.
    let nominal = arm();
    let slow = MinimumJerk::new(start(), start() + V4::repeat(0.1), 0.0, 4.0).unwrap();
    let mut detected = 0;
    for p in ["passive", "paper"] {
        for j in 0..4 {
            let r = run(
                &nominal,
                rbf(&nominal),
                defaults(),
                Fault::Stuck(j),
                true,
                &mut *patient(p),
                &slow,
                2.5,
                true,
            );
            eprintln!("joint {j} stuck, {p}: {r:?}");
            let f = r.fault.expect("detected");
            // The model's check on the frozen reading, or the actuator check (the motion the
            // reading shows does not follow the torque): either distrusts the joint.
            assert!(
                matches!(f.check, Check::FrozenReading | Check::ActuatorImplausible),
                "joint {j}, {p}: {f:?}"
            );
            assert_eq!(f.joint, j, "joint {j}, {p}: {f:?}");
            assert_eq!(bench_trusted(&r, j), (false, false));
            let latency = f.time - FAULT_AT;
            assert!(latency <= 0.1, "joint {j}, {p}: {latency} s");
            if p == "passive" {
                assert!(r.beyond_range <= 0.05, "joint {j}, {p}: {} rad past the range", r.beyond_range);
            }
            detected += 1;
        }
    }
    assert_eq!(detected, 8);
}

#[test]
fn drifting_wrist_is_detected_and_contained_by_the_brake() {
    let nominal = arm();
    for p in ["passive", "paper"] {
        let r = run(
            &nominal,
            rbf(&nominal),
            defaults(),
            Fault::Drift(3, -0.5),
            false,
            &mut *patient(p),
            &periodic_reference(),
            3.0,
            true,
        );
        eprintln!("wrist drift −0.5 rad/s, {p}: {r:?}");
        let f = r.fault.expect("detected");
        assert!(matches!(f.check, Check::VelocityInconsistent | Check::PositionDrift), "{f:?}");
        assert_eq!(f.joint, 3);
        assert!(f.time - FAULT_AT <= 0.1 + 1e-9, "{f:?}");
        assert_eq!(bench_trusted(&r, 3), (false, false));
        if p == "passive" {
            assert!(matches!(r.status, Status::Completed), "{r:?}");
            assert!(r.beyond_range <= 0.05, "{p}: {} rad past the range", r.beyond_range);
        }
    }
}

#[test]
fn counters_with_a_modulus_wrap_without_a_fault() {
    let nominal = arm();
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    for bits in [8u32, 16, 32, 64] {
        let mut cfg = defaults();
        cfg.sequence_bits = bits;
        cfg.actuator_tolerance = V4::zeros(); // synthetic readings
        cfg.frozen_travel = V4::zeros();
        let mut l = SafetyLayer::new(rbf(&nominal), nominal, cfg).unwrap();
        let modulus = if bits == 64 { u64::MAX } else { (1u64 << bits) - 1 };
        let mut seq = modulus - 5;
        for k in 0..20 {
            let mut s = State::at_rest(q);
            s.q[0] += 1e-6 * k as f64;
            let inputs = StepInputs { cycle_time: None, sequence: Some(seq) };
            l.step_with(k as f64 * DT, &s, &Reference::hold(q), DT, inputs).unwrap();
            seq = if seq == modulus { 0 } else { seq + 1 };
        }
        assert_eq!(l.fault(), None, "{bits} bits: the wrap latched a fault");
        // Going back by one is still backwards across the wrap.
        let inputs = StepInputs { cycle_time: None, sequence: Some(modulus) };
        l.step_with(20.0 * DT, &State::at_rest(q), &Reference::hold(q), DT, inputs).unwrap();
        assert_eq!(l.fault().map(|f| (f.check, f.value)), Some((Check::StaleReading, 0.0)), "{bits} bits");
    }
    let mut cfg = defaults();
    for bad in [0u32, 7, 65] {
        cfg.sequence_bits = bad;
        assert!(matches!(
            SafetyLayer::new(rbf(&nominal), nominal, cfg),
            Err(exo_core::Error::InvalidThreshold { threshold: exo_core::Threshold::SequenceBits, .. })
        ));
    }
}

// ---- item 3: actuator plausibility --------------------------------------------------------

#[test]
fn frozen_or_late_actuator_is_detected() {
    let nominal = arm();
    for fault in [Fault::ActuatorFrozen(None, 0.1), Fault::ActuatorLate(None, 0.02)] {
        for p in ["passive", "paper"] {
            let r = run(
                &nominal,
                rbf(&nominal),
                defaults(),
                fault,
                true,
                &mut *patient(p),
                &periodic_reference(),
                2.0,
                true,
            );
            eprintln!("{fault:?}, {p}: {r:?}");
            let f = r.fault.expect("detected");
            // With the per-joint observer rate (the light wrist at ≈ 230 1/s) the actuator check
            // names the fault on the wrist before it reaches its speed limit (at 50 1/s on every
            // joint `velocity_limit` latched first, 30 – 38 ms after the fault): 20 ms, or 40 ms
            // frozen with the passive arm (actuator_faults.rs has the per-joint faults).
            assert_eq!((f.check, f.joint), (Check::ActuatorImplausible, 3), "{fault:?}, {p}: {f:?}");
            assert!(f.time - FAULT_AT <= 0.04 + 1e-9, "{fault:?}, {p}: {f:?}");
            if p == "passive" {
                assert!(matches!(r.status, Status::Completed), "{r:?}");
                assert!(r.beyond_range <= 0.0, "{fault:?}, {p}: {} rad past the range", r.beyond_range);
            }
        }
    }
}

#[test]
fn the_new_checks_do_not_trip_on_nominal_runs() {
    // Every controller, the periodic reference and a hold, no patient / passive / paper,
    // plant mass ×0.8, ×1 and ×1.2, with and without the counter.
    let nominal = arm();
    let hold = Hold(start());
    let trajs: [(&str, &dyn Trajectory<f64, 4>); 2] = [("periodic", &periodic_reference()), ("hold", &hold)];
    for scale in [0.8, 1.0, 1.2] {
        let plant = nominal.with_mass_scale(scale).unwrap();
        for (tname, traj) in trajs {
            for p in ["none", "passive", "paper"] {
                for (cname, c) in controllers(&nominal) {
                    let counter = cname != "pid";
                    let r =
                        run(&plant, c, defaults(), Fault::None, counter, &mut *patient(p), traj, 3.0, true);
                    if let Some(f) = r.fault {
                        // Computed torque and PID with the paper's negative damping may leave the
                        // range or the speed limit: a protective stop, not a false trip.
                        assert!(
                            matches!(f.check, Check::PositionLimit | Check::VelocityLimit),
                            "{cname}, {tname}, {p}, mass ×{scale}: {f:?}"
                        );
                        eprintln!("{cname}, {tname}, {p}, mass ×{scale}: protective stop {f:?}");
                    }
                }
            }
        }
    }
}

// ---- the brake model ----------------------------------------------------------------------

/// No torque at all: the arm is held by the brake alone.
struct Limp;

impl Controller<f64, 4> for Limp {
    fn reset(&mut self) {}
    fn step(
        &mut self,
        _: f64,
        _: &State<f64, 4>,
        _: &Reference<f64, 4>,
        _: f64,
    ) -> Result<V4, exo_core::Error> {
        Ok(V4::zeros())
    }
}

/// Largest motion of the limp arm over 1 s with the brake requested at 0 (engaging after
/// `engage` s, holding `holding` N·m).
fn limp_motion(engage: f64, holding: V4) -> f64 {
    let plant = arm();
    let request = Cell::new(Some(0.0));
    let mut brake = Brake::new(&plant, DT).unwrap();
    (brake.engage_time, brake.holding_torque) = (engage, holding);
    let mut d = Braked { inner: NoDisturbance, brake, plant, request: &request };
    let config = SimConfig { dt: DT, duration: 1.0, ..SimConfig::default() };
    let q0 = V4::new(0.3, 0.5, 1.0, 0.1);
    let mut moved = 0.0f64;
    simulate(&plant, &mut Limp, &mut d, &Hold(q0), State::at_rest(q0), &config, |s| {
        moved = moved.max((s.q - q0).amax());
        true
    })
    .unwrap();
    moved
}

#[test]
fn the_brake_holds_below_its_holding_torque_and_slips_above_it() {
    let plant = arm();
    let g = plant.gravity(&V4::new(0.3, 0.5, 1.0, 0.1));
    let held = limp_motion(0.0, plant.effort_limits());
    let slipped = limp_motion(0.0, g.abs() * 0.5);
    let late = limp_motion(0.02, plant.effort_limits());
    eprintln!("brake: held {held} rad, at half gravity {slipped} rad, engaging after 20 ms {late} rad");
    assert!(held < 1e-3, "the engaged brake let the arm move {held} rad");
    assert!(slipped > 0.1, "a brake weaker than gravity must slip: {slipped} rad");
    assert!(late > held && late < 0.05, "20 ms of free fall, then held: {late} rad");
    let mut bad = Brake::new(&plant, DT).unwrap();
    bad.engage_time = -1.0;
    assert!(bad.validate().is_err());
    assert!(Brake::new(&plant, 0.0).is_err());
}
