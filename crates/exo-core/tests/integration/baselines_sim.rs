//! Baseline controllers (PID, computed torque), disturbance models, trajectories and the
//! closed-loop simulation.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    exoskeleton_arm, periodic_reference, simulate, step, Chain, ComputedTorque, ComputedTorqueGains,
    Controller, Disturbance, DisturbanceFn, Divergence, Error, Gain, Hold, Input, MultiSine, NoDisturbance,
    PaperDisturbance, Pid, PidGains, Reference, SMatrix, SVector, Sample, Scaled, Setting, SimConfig,
    SimOutcome, State, Status, StepError, Trajectory, ARM_LIMITS, TUNED_EXTRA_DAMPING, TUNED_OMEGA,
};

use crate::common;
use common::{arm, simulate_from_rest};

type V4 = SVector<f64, 4>;

/// Runs a simulation collecting per-joint RMS tracking error, max |τ| checks and finiteness.
struct Run {
    outcome: SimOutcome<f64, 4>,
    rms: V4,
    saturated_steps: usize,
    max_abs_torque: V4,
}

fn sample_is_finite(s: &Sample<f64, 4>) -> bool {
    s.t.is_finite()
        && s.q.iter().all(|x| x.is_finite())
        && s.qd.iter().all(|x| x.is_finite())
        && s.torque.iter().all(|x| x.is_finite())
        && s.raw_torque.iter().all(|x| x.is_finite())
        && s.disturbance.iter().all(|x| x.is_finite())
        && s.reference.q.iter().all(|x| x.is_finite())
}

fn run<C: Controller<f64, 4>, D: Disturbance<f64, 4>>(
    plant: &Chain<f64, 4>,
    ctrl: &mut C,
    dist: &mut D,
    traj: &impl Trajectory<f64, 4>,
    config: &SimConfig<f64>,
) -> Run {
    let limits = plant.effort_limits();
    let mut sum = V4::zeros();
    let mut n = 0usize;
    let mut saturated_steps = 0;
    let mut max_abs_torque = V4::zeros();
    let initial = State::at_rest(traj.sample(0.0).q);
    let outcome = simulate(plant, ctrl, dist, traj, initial, config, |s| {
        assert!(sample_is_finite(s), "non-finite sample at t = {}", s.t);
        for ((tau, lim), m) in s.torque.iter().zip(limits.iter()).zip(max_abs_torque.iter_mut()) {
            assert!(tau.abs() <= *lim, "applied torque {tau} beyond limit {lim} at t = {}", s.t);
            *m = m.max(tau.abs());
        }
        if s.raw_torque.iter().zip(limits.iter()).any(|(r, l)| r.abs() > *l) {
            saturated_steps += 1;
        }
        let e = s.reference.q - s.q;
        sum += e.component_mul(&e);
        n += 1;
        true
    })
    .unwrap();
    assert_eq!(n, outcome.steps);
    let rms = if n > 0 { (sum / n as f64).map(f64::sqrt) } else { V4::zeros() };
    Run { outcome, rms, saturated_steps, max_abs_torque }
}

// ---------------------------------------------------------------- PID

#[test]
fn pid_paper_gains() {
    let g = PidGains::<f64, 4>::paper();
    assert_eq!(g.kp, V4::repeat(3.0));
    assert_eq!(g.ki, V4::repeat(2.5));
    assert_eq!(g.kd, V4::repeat(0.1));
    assert!(Pid::new(g).is_ok());
}

#[test]
fn pid_tuned_gains_by_pole_placement() {
    let nominal = arm();
    let q0 = periodic_reference::<f64>().sample(0.0).q;
    let g = PidGains::tuned(&nominal, &q0, TUNED_OMEGA, TUNED_EXTRA_DAMPING).unwrap();
    let m = nominal.mass_matrix(&q0).diagonal();
    let w = TUNED_OMEGA;
    for i in 0..4 {
        assert!((g.kd[i] - (3.0 * m[i] * w + TUNED_EXTRA_DAMPING)).abs() < 1e-12);
        assert!((g.kp[i] - 3.0 * m[i] * w * w).abs() < 1e-9);
        assert!((g.ki[i] - m[i] * w * w * w).abs() < 1e-9);
        // The extra damping dominates τ_h's negative damping (0.4, 1.2, 0.7 N·m·s/rad).
        assert!(g.kd[i] > 1.2);
    }
    eprintln!("diag M(q_d(0)) = {:?}", m.as_slice());
    eprintln!(
        "tuned kp = {:?}\n      ki = {:?}\n      kd = {:?}",
        g.kp.as_slice(),
        g.ki.as_slice(),
        g.kd.as_slice()
    );
    // Wrist: the pole-placement damping 3mω alone is below τ_h's 0.7 + 0.4 N·m·s/rad.
    assert!(3.0 * m[3] * w < 1.1);

    let bad = |omega: f64, d: f64| PidGains::tuned(&nominal, &q0, omega, d).unwrap_err();
    let tuning = Error::InvalidGain { gain: Gain::Tuning, joint: 0 };
    assert_eq!(ComputedTorqueGains::<f64, 4>::from_bandwidth(30.0, 1.0, -0.1).unwrap_err(), tuning);
    assert_eq!(bad(0.0, 1.5), tuning);
    assert_eq!(bad(-1.0, 1.5), tuning);
    assert_eq!(bad(f64::NAN, 1.5), tuning);
    assert_eq!(bad(30.0, -0.1), tuning);
    assert_eq!(bad(30.0, f64::INFINITY), tuning);
    assert_eq!(
        PidGains::tuned(&nominal, &V4::new(0.0, f64::NAN, 0.0, 0.0), 30.0, 1.5).unwrap_err(),
        Error::NonFinite { input: Input::Position, index: 1 }
    );
}

#[test]
fn pid_gain_validation_names_gain_and_joint() {
    let mut g = PidGains::<f64, 4>::paper();
    g.kd[2] = -0.1;
    assert_eq!(Pid::new(g).unwrap_err(), Error::InvalidGain { gain: Gain::Kd, joint: 2 });
    let mut g = PidGains::<f64, 4>::paper();
    g.ki[3] = f64::NAN;
    assert_eq!(Pid::new(g).unwrap_err(), Error::InvalidGain { gain: Gain::Ki, joint: 3 });
    let mut g = PidGains::<f64, 4>::paper();
    g.kp[0] = f64::INFINITY;
    assert_eq!(Pid::new(g).unwrap_err(), Error::InvalidGain { gain: Gain::Kp, joint: 0 });
    // Zero gains are allowed (a P or PD controller).
    assert!(Pid::new(PidGains::<f64, 4>::uniform(1.0, 0.0, 0.0)).is_ok());
    let pid = Pid::new(PidGains::<f64, 4>::paper()).unwrap();
    assert_eq!(
        pid.with_integral_limit(V4::new(1.0, 1.0, 0.0, 1.0)).unwrap_err(),
        Error::InvalidGain { gain: Gain::Ki, joint: 2 }
    );
}

#[test]
fn pid_law_and_integral_after_torque() {
    let mut pid = Pid::new(PidGains::<f64, 4>::paper()).unwrap();
    let state = State { q: V4::new(0.1, 0.2, 0.3, 0.4), qd: V4::new(0.0, 0.1, 0.0, -0.1) };
    let r = Reference { q: V4::new(0.2, 0.2, 0.1, 0.4), qd: V4::new(0.5, 0.0, 0.0, 0.0), qdd: V4::zeros() };
    let dt = 1e-3;
    let e = r.q - state.q;
    let de = r.qd - state.qd;
    let t1 = pid.step(0.0, &state, &r, dt).unwrap();
    // First step: no integral yet (forward Euler after the torque).
    assert!((t1 - (e * 3.0 + de * 0.1)).norm() < 1e-15);
    let t2 = pid.step(dt, &state, &r, dt).unwrap();
    assert!((t2 - (e * 3.0 + e * (2.5 * dt) + de * 0.1)).norm() < 1e-15);
    assert!((pid.integral() - e * (2.0 * dt)).norm() < 1e-15);
    // Errors leave the state unchanged.
    let before = *pid.integral();
    assert_eq!(pid.step(0.0, &state, &r, 0.0).unwrap_err(), Error::InvalidTimeStep);
    let mut nan = state;
    nan.qd[1] = f64::NAN;
    assert_eq!(
        pid.step(0.0, &nan, &r, dt).unwrap_err(),
        Error::NonFinite { input: Input::Velocity, index: 1 }
    );
    assert_eq!(*pid.integral(), before);
    pid.reset();
    assert_eq!(*pid.integral(), V4::zeros());
}

#[test]
fn pid_anti_windup_is_off_by_default_and_clamps_when_on() {
    let state = State::at_rest(V4::zeros());
    let r = Reference::hold(V4::repeat(1.0));
    let mut free = Pid::new(PidGains::<f64, 4>::paper()).unwrap();
    let mut clamped = free.with_integral_limit(V4::repeat(0.5)).unwrap();
    assert!(free.integral_limit().is_none());
    for k in 0..1000 {
        free.step(k as f64 * 1e-2, &state, &r, 1e-2).unwrap();
        clamped.step(k as f64 * 1e-2, &state, &r, 1e-2).unwrap();
    }
    // 10 s of unit error: the free integral is 10 rad·s; the clamped one holds Ki·∫e at 0.5 N·m.
    assert!((free.integral() - V4::repeat(10.0)).norm() < 1e-9);
    assert!((clamped.integral() * 2.5 - V4::repeat(0.5)).norm() < 1e-12);
}

// ---------------------------------------------------------------- computed torque

#[test]
fn computed_torque_gains_and_law() {
    let g = ComputedTorqueGains::<f64, 4>::from_bandwidth(30.0, 1.0, 1.5).unwrap();
    assert_eq!(g.kp, V4::repeat(900.0));
    assert_eq!(g.kd, V4::repeat(60.0));
    assert_eq!(g.ki, V4::zeros());
    assert_eq!(g.damping, V4::repeat(1.5));
    let d = ComputedTorqueGains::<f64, 4>::default_gains();
    assert_eq!(ComputedTorqueGains::<f64, 4>::with_integral(30.0, 1.5).unwrap(), d);
    assert_eq!((d.kp, d.ki, d.kd), (V4::repeat(2700.0), V4::repeat(27000.0), V4::repeat(90.0)));
    let tuning = Error::InvalidGain { gain: Gain::Tuning, joint: 0 };
    assert_eq!(ComputedTorqueGains::<f64, 4>::from_bandwidth(0.0, 1.0, 1.5).unwrap_err(), tuning);
    assert_eq!(ComputedTorqueGains::<f64, 4>::from_bandwidth(30.0, -1.0, 1.5).unwrap_err(), tuning);
    assert_eq!(ComputedTorqueGains::<f64, 4>::from_bandwidth(f64::NAN, 1.0, 1.5).unwrap_err(), tuning);
    let mut bad = g;
    bad.kd[3] = -1.0;
    assert_eq!(
        ComputedTorque::new(arm(), bad).unwrap_err(),
        Error::InvalidGain { gain: Gain::ComputedTorque, joint: 3 }
    );
    let mut bad = g;
    bad.kp[1] = f64::NAN;
    assert_eq!(
        ComputedTorque::new(arm(), bad).unwrap_err(),
        Error::InvalidGain { gain: Gain::ComputedTorque, joint: 1 }
    );

    let nominal = arm();
    let mut ctc = ComputedTorque::new(nominal, g).unwrap();
    let state = State { q: V4::new(0.3, 0.5, 1.0, 0.1), qd: V4::new(0.1, -0.2, 0.3, 0.0) };
    let r = Reference {
        q: V4::new(0.35, 0.5, 0.9, 0.0),
        qd: V4::new(0.0, 0.1, 0.2, 0.1),
        qdd: V4::new(1.0, 0.0, -1.0, 0.5),
    };
    let tau = ctc.step(0.0, &state, &r, 1e-3).unwrap();
    let a = r.qdd + (r.qd - state.qd) * 60.0 + (r.q - state.q) * 900.0;
    let damping = (r.qd - state.qd) * 1.5;
    assert!((tau - nominal.inverse_dynamics(&state.q, &state.qd, &a) - damping).norm() < 1e-12);
    // Textbook computed torque (D = 0) with nominal = plant: the closed-loop acceleration is exactly a.
    let textbook = ComputedTorqueGains { damping: V4::zeros(), ..g };
    let tau = ComputedTorque::new(nominal, textbook).unwrap().step(0.0, &state, &r, 1e-3).unwrap();
    let qdd = nominal.forward_dynamics(&state.q, &state.qd, &tau).unwrap();
    assert!((qdd - a).norm() < 1e-9);
}

// ---------------------------------------------------------------- disturbances

#[test]
fn paper_disturbance_at_a_hand_computed_state() {
    let state = State { q: V4::new(0.5, 0.3, 1.0, -0.2), qd: V4::new(0.1, -0.2, 0.3, 0.4) };
    // τ_h of eq. (73), by hand (Python's math module):
    // 0.4·0.1 + sin(1.0) + 0.3 sin(0.1); 1.2·(−0.2) − 1.5 sin(0.8) + 0.9 sin(−0.2);
    // −1.6·0.3 − 2.2 sin(1.0) + 0.2 sin(0.3); 0.7·0.4 − 1.3 sin(−0.5) + 0.4 sin(0.4).
    let tau_h = V4::new(0.911421009801945, -1.4948365340648393, -2.2721321252451046, 1.059020537108924);
    // F_ext of eq. (74) at t = 1 s.
    let f_ext = V4::new(1.7197508856278914, 1.5563973140155094, 1.6123819655858593, 0.5961606638905953);
    assert!((PaperDisturbance::human_torque(&state) - tau_h).norm() < 1e-14);
    assert!((PaperDisturbance::external_force(1.0) - f_ext).norm() < 1e-14);
    let mut d = PaperDisturbance;
    assert!((d.torque(1.0, &state) - (tau_h - f_ext)).norm() < 1e-14);
    let mut x3 = Scaled::new(PaperDisturbance, 3.0);
    assert!((x3.torque(1.0, &state) - (tau_h - f_ext) * 3.0).norm() < 1e-13);
    assert_eq!(NoDisturbance.torque(1.0, &state), V4::zeros());
    // Negative damping (reading 9): ∂τ_h/∂q̇ at rest is +0.7, +2.1, −1.4, +1.1 N·m·s/rad.
    let h = 1e-6;
    let rest = State::at_rest(V4::zeros());
    for (i, expected) in [0.7, 2.1, -1.4, 1.1].iter().enumerate() {
        let mut s = rest;
        s.qd[i] = h;
        let slope = (PaperDisturbance::human_torque(&s)[i] - PaperDisturbance::human_torque(&rest)[i]) / h;
        assert!((slope - expected).abs() < 1e-5, "joint {i}: {slope}");
    }
    // f32 compiles and agrees.
    let s32 = State { q: state.q.cast::<f32>(), qd: state.qd.cast::<f32>() };
    let d32 = PaperDisturbance.torque(1.0f32, &s32);
    assert!((d32.cast::<f64>() - (tau_h - f_ext)).norm() < 1e-5);
    let mut closure = DisturbanceFn(|t: f64, _s: &State<f64, 4>| V4::repeat(t));
    assert_eq!(closure.torque(2.0, &state), V4::repeat(2.0));
}

// ---------------------------------------------------------------- trajectories

#[test]
fn multisine_derivatives_match_finite_differences() {
    let traj = MultiSine::<f64, 3, 2>::new(
        SVector::from([0.1, -0.2, 0.3]),
        SMatrix::from_row_slice(&[0.5, 0.1, 0.2, 0.3, 1.0, 0.0]),
        SMatrix::from_row_slice(&[0.2, 0.7, 1.3, 0.25, 0.05, 3.0]),
        SMatrix::from_row_slice(&[0.0, 1.0, -0.5, 2.0, 0.3, 0.0]),
    )
    .unwrap();
    let h = 1e-5;
    for &t in &[0.0, 0.37, 1.5, 4.2, 11.0] {
        let r = traj.sample(t);
        let (rp, rm) = (traj.sample(t + h), traj.sample(t - h));
        let fd_v = (rp.q - rm.q) / (2.0 * h);
        let fd_a = (rp.qd - rm.qd) / (2.0 * h);
        assert!((fd_v - r.qd).norm() < 1e-8, "velocity at t = {t}");
        assert!((fd_a - r.qdd).norm() < 1e-7, "acceleration at t = {t}");
    }
    // Hand value: joint 0 at t = 0: 0.1 + 0.5 sin 0 + 0.1 sin 1.
    let r0 = traj.sample(0.0);
    assert!((r0.q[0] - (0.1 + 0.1 * 1.0f64.sin())).abs() < 1e-15);
    // Non-finite parameters are rejected, naming the joint.
    let mut amp = SMatrix::<f64, 3, 2>::zeros();
    amp[(2, 1)] = f64::NAN;
    assert_eq!(
        MultiSine::new(SVector::zeros(), amp, SMatrix::zeros(), SMatrix::zeros()).unwrap_err(),
        Error::NonFinite { input: Input::ReferencePosition, index: 2 }
    );
    let hold = Hold(V4::repeat(0.5));
    assert_eq!(hold.sample(3.0), Reference::hold(V4::repeat(0.5)));
}

#[test]
fn periodic_reference_stays_inside_the_default_arm_limits() {
    let traj = periodic_reference::<f64>();
    let plant = arm();
    let mut lo = V4::repeat(f64::INFINITY);
    let mut hi = V4::repeat(f64::NEG_INFINITY);
    for k in 0..=10_000 {
        let t = k as f64 * 1e-3;
        let r = traj.sample(t);
        lo = lo.inf(&r.q);
        hi = hi.sup(&r.q);
        for (v, lim) in r.qd.iter().zip(plant.velocity_limits().iter()) {
            assert!(v.abs() < *lim);
        }
        // Periodic with period 5 s.
        let r5 = traj.sample(t + 5.0);
        assert!((r5.q - r.q).norm() < 1e-12);
    }
    for (i, (l, u, _, _)) in ARM_LIMITS.iter().enumerate() {
        assert!(lo[i] >= l + 0.25 && hi[i] <= u - 0.25, "joint {i}: [{}, {}] vs [{l}, {u}]", lo[i], hi[i]);
    }
    let expected_lo = V4::new(0.10, 0.20, 0.70, -0.35);
    let expected_hi = V4::new(0.803125, 1.2083333, 1.60, 0.05);
    assert!((lo - expected_lo).norm() < 1e-9);
    assert!((hi - expected_hi).norm() < 1e-6);
    let r0 = traj.sample(0.0);
    assert!((r0.q - expected_lo).norm() < 1e-12);
    assert!(r0.qd.norm() < 1e-12);
    // f32 compiles.
    let r32 = periodic_reference::<f32>().sample(1.0);
    assert!((r32.q.cast::<f64>() - traj.sample(1.0).q).norm() < 1e-5);
}

// ---------------------------------------------------------------- simulation

/// Holds the arm with the exact gravity (and friction) torque of the plant.
struct GravityCompensation(Chain<f64, 4>);

impl Controller<f64, 4> for GravityCompensation {
    fn reset(&mut self) {}
    fn step(&mut self, _t: f64, s: &State<f64, 4>, _r: &Reference<f64, 4>, _dt: f64) -> Result<V4, Error> {
        Ok(self.0.inverse_dynamics(&s.q, &s.qd, &V4::zeros()))
    }
}

/// Returns zero torque.
struct Zero;

impl Controller<f64, 4> for Zero {
    fn reset(&mut self) {}
    fn step(&mut self, _t: f64, _s: &State<f64, 4>, _r: &Reference<f64, 4>, _dt: f64) -> Result<V4, Error> {
        Ok(V4::zeros())
    }
}

#[test]
fn gravity_compensation_holds_the_arm_at_rest() {
    let plant = arm();
    let q = V4::new(0.4, 0.6, 1.0, -0.1);
    let r = run(
        &plant,
        &mut GravityCompensation(plant),
        &mut NoDisturbance,
        &Hold(q),
        &SimConfig::with_duration(1.0),
    );
    assert!(r.outcome.completed());
    assert_eq!(r.outcome.steps, 1000);
    assert!((r.outcome.final_state.q - q).norm() < 1e-9, "{:?}", r.outcome.final_state);
    assert!(r.outcome.final_state.qd.norm() < 1e-9);
}

#[test]
fn zero_torque_arm_falls_and_friction_dissipates_energy() {
    // Zero torque, no disturbance, from rest: the arm falls, and the total energy T + V never
    // grows (friction is passive), up to the integration error.
    let plant = arm();
    let q0 = V4::new(0.4, 0.6, 1.0, -0.1);
    let mut last = plant.potential_energy(&q0);
    let e0 = last;
    let mut max_rise = 0.0f64;
    let outcome = simulate(
        &plant,
        &mut Zero,
        &mut NoDisturbance,
        &Hold(q0),
        State::at_rest(q0),
        &SimConfig::with_duration(2.0),
        |s| {
            let e = plant.kinetic_energy(&s.q, &s.qd) + plant.potential_energy(&s.q);
            max_rise = max_rise.max(e - last);
            last = e;
            true
        },
    )
    .unwrap();
    eprintln!(
        "zero torque: {:?}, energy {e0} -> {last}, max rise per step {max_rise:e}, q_end {:?}",
        outcome.status,
        outcome.final_state.q.as_slice()
    );
    assert!(outcome.completed());
    assert!(max_rise < 1e-9);
    assert!(last < e0 - 1.0);
    assert!((outcome.final_state.q - q0).norm() > 0.1);
}

#[test]
fn computed_torque_tracks_the_periodic_reference() {
    let plant = arm();
    let mut ctc = ComputedTorque::with_default_gains(plant);
    let r = run(&plant, &mut ctc, &mut NoDisturbance, &periodic_reference(), &SimConfig::with_duration(5.0));
    eprintln!(
        "CTC, no disturbance: {:?} steps {} rms {:?} max|tau| {:?}",
        r.outcome.status,
        r.outcome.steps,
        r.rms.as_slice(),
        r.max_abs_torque.as_slice()
    );
    assert!(r.outcome.completed());
    assert_eq!(r.outcome.steps, 5_000);
    assert!(r.rms.max() < 1e-4);
}

#[test]
fn textbook_computed_torque_is_destabilised_by_the_paper_disturbance_on_the_wrist() {
    // Without joint damping, K_d = 2ζω = 60 1/s is only 60 × M_44 ≈ 0.22 N·m·s/rad on the light
    // wrist (M_44 ≈ 0.0036 kg·m²), below τ_h's +0.7q̇₄ + 0.4 sin q̇₄ (reading 9): the wrist diverges.
    let plant = arm();
    let gains = ComputedTorqueGains::from_bandwidth(30.0, 1.0, 0.0).unwrap();
    let mut ctc = ComputedTorque::new(plant, gains).unwrap();
    let r = run(&plant, &mut ctc, &mut PaperDisturbance, &periodic_reference(), &SimConfig::default());
    eprintln!(
        "CTC, paper disturbance: {:?} steps {} rms {:?}",
        r.outcome.status,
        r.outcome.steps,
        r.rms.as_slice()
    );
    match r.outcome.status {
        Status::Diverged { t, reason: Divergence::SpeedBound { joint: 3, speed } } => {
            assert!(t < 0.1 && speed > 50.0);
        }
        other => panic!("expected the wrist to diverge, got {other:?}"),
    }
}

#[test]
fn computed_torque_with_joint_damping_holds_the_paper_disturbance() {
    // The default D = 1.5 N·m·s/rad dominates τ_h's negative damping and the integral removes
    // the slow part of the disturbance: the run completes with a small error.
    let plant = arm();
    let mut ctc = ComputedTorque::with_default_gains(plant);
    let r = run(&plant, &mut ctc, &mut PaperDisturbance, &periodic_reference(), &SimConfig::default());
    eprintln!("CTC + D, paper disturbance: {:?} rms {:?}", r.outcome.status, r.rms.as_slice());
    assert!(r.outcome.completed());
    // Measured: 0.0049, 0.0006, 0.0015, 0.0299 rad (the light wrist is the softest joint).
    assert!(r.rms.max() < 0.05, "rms {:?}", r.rms.as_slice());
}

#[test]
fn paper_pid_with_paper_disturbance_diverges_on_the_wrist() {
    // Reading 9: K_d = 0.1 N·m·s/rad cannot dominate τ_h's negative damping on the wrist.
    let plant = arm();
    let mut pid = Pid::new(PidGains::paper()).unwrap();
    let r = run(&plant, &mut pid, &mut PaperDisturbance, &periodic_reference(), &SimConfig::default());
    eprintln!(
        "paper PID, paper disturbance: {:?} steps {} rms {:?} sat {}",
        r.outcome.status,
        r.outcome.steps,
        r.rms.as_slice(),
        r.saturated_steps
    );
    match r.outcome.status {
        Status::Diverged { t, reason: Divergence::SpeedBound { joint: 3, .. } } => {
            assert!(t < 0.1);
            // The diverging step is not emitted: the last emitted sample is at t − dt or earlier.
            assert!((r.outcome.steps as f64) * 1e-3 <= t + 1e-12);
        }
        other => panic!("expected the wrist to diverge, got {other:?}"),
    }
    assert!(r.outcome.final_state.is_finite());

    // Without the disturbance the paper's PID is stable but far too soft to hold the arm up
    // against gravity (K_p = 3 N·m/rad): RMS errors of several tenths of a rad on the shoulder and elbow.
    let mut pid = Pid::new(PidGains::paper()).unwrap();
    let r = run(&plant, &mut pid, &mut NoDisturbance, &periodic_reference(), &SimConfig::with_duration(5.0));
    eprintln!(
        "paper PID, no disturbance: {:?} steps {} rms {:?}",
        r.outcome.status,
        r.outcome.steps,
        r.rms.as_slice()
    );
    assert!(r.outcome.completed());
    assert!(r.rms[0] > 0.3 && r.rms[1] > 0.3 && r.rms[2] > 0.3);
}

#[test]
fn tuned_pid_with_paper_disturbance() {
    let plant = arm();
    let traj = periodic_reference();
    let g = PidGains::tuned(&plant, &traj.sample(0.0).q, TUNED_OMEGA, TUNED_EXTRA_DAMPING).unwrap();
    let mut pid = Pid::new(g).unwrap();
    let r = run(&plant, &mut pid, &mut PaperDisturbance, &traj, &SimConfig::with_duration(5.0));
    eprintln!(
        "tuned PID, paper disturbance: {:?} rms {:?} max|tau| {:?} sat {}",
        r.outcome.status,
        r.rms.as_slice(),
        r.max_abs_torque.as_slice(),
        r.saturated_steps
    );
    assert!(r.outcome.completed());
    assert!(r.rms.max() < 0.03);
    // Better than the paper's PID row of Table 2 (0.073 / 0.084 / 0.067 / 0.070 rad).
    for (ours, paper) in r.rms.iter().zip([0.073, 0.084, 0.067, 0.070]) {
        assert!(*ours < paper);
    }

    // Disturbance × 3: the wrist's negative damping 3 × (0.7 + 0.4) = 3.3 N·m·s/rad exceeds the
    // tuned K_d ≈ 1.82 N·m·s/rad, and the wrist diverges.
    let mut pid = Pid::new(g).unwrap();
    let r = run(&plant, &mut pid, &mut Scaled::new(PaperDisturbance, 3.0), &traj, &SimConfig::default());
    eprintln!(
        "tuned PID, paper disturbance x3: {:?} steps {} rms {:?}",
        r.outcome.status,
        r.outcome.steps,
        r.rms.as_slice()
    );
    assert!(matches!(
        r.outcome.status,
        Status::Diverged { reason: Divergence::SpeedBound { joint: 3, .. }, .. }
    ));
}

#[test]
fn substeps_one_and_four_agree() {
    let plant = arm();
    let traj = periodic_reference();
    let g = PidGains::tuned(&plant, &traj.sample(0.0).q, TUNED_OMEGA, TUNED_EXTRA_DAMPING).unwrap();
    let collect = |substeps: usize| {
        let mut pid = Pid::new(g).unwrap();
        let config = SimConfig { substeps, duration: 2.0, ..SimConfig::default() };
        let mut qs = Vec::new();
        let out = simulate_from_rest(&plant, &mut pid, &mut PaperDisturbance, &traj, &config, |s| {
            qs.push(s.q);
            true
        });
        assert!(out.completed());
        assert_eq!(out.steps, 2000);
        (qs, out.final_state)
    };
    let (a, fa) = collect(1);
    let (b, fb) = collect(4);
    let max_diff = a.iter().zip(b.iter()).map(|(x, y)| (x - y).amax()).fold(0.0, f64::max);
    eprintln!("substeps 1 vs 4: max |Δq| = {max_diff:e}, final |Δq̇| = {:e}", (fa.qd - fb.qd).amax());
    assert!(max_diff < 1e-6);
    assert!((fa.qd - fb.qd).amax() < 1e-5);
}

#[test]
fn invalid_config_is_rejected() {
    let plant = arm();
    let traj = periodic_reference();
    let init = State::at_rest(traj.sample(0.0).q);
    let try_config = |config: SimConfig<f64>| {
        let mut ctc = ComputedTorque::with_default_gains(plant);
        simulate(&plant, &mut ctc, &mut NoDisturbance, &traj, init, &config, |_| true).map(|o| o.steps)
    };
    let d = SimConfig::<f64>::default();
    assert_eq!(d.dt, 1e-3);
    assert_eq!(d.substeps, 1);
    assert_eq!(d.speed_bound, 50.0);
    assert_eq!(try_config(SimConfig { dt: 0.0, ..d }), Err(Error::InvalidTimeStep));
    assert_eq!(try_config(SimConfig { dt: -1e-3, ..d }), Err(Error::InvalidTimeStep));
    assert_eq!(try_config(SimConfig { dt: f64::NAN, ..d }), Err(Error::InvalidTimeStep));
    assert_eq!(
        try_config(SimConfig { substeps: 0, ..d }),
        Err(Error::InvalidSetting { setting: Setting::Substeps })
    );
    assert_eq!(
        try_config(SimConfig { duration: 5e-4, ..d }),
        Err(Error::InvalidSetting { setting: Setting::Duration })
    );
    assert_eq!(
        try_config(SimConfig { duration: f64::INFINITY, ..d }),
        Err(Error::InvalidSetting { setting: Setting::Duration })
    );
    assert_eq!(
        try_config(SimConfig { speed_bound: 0.0, ..d }),
        Err(Error::InvalidSetting { setting: Setting::SpeedBound })
    );
    // round(duration / dt) steps.
    assert_eq!(try_config(SimConfig { duration: 1e-3, ..d }), Ok(1));
    assert_eq!(try_config(SimConfig { duration: 0.0104, ..d }), Ok(10));
    assert_eq!(try_config(SimConfig { duration: 0.0106, ..d }), Ok(11));
    // A non-finite initial state is rejected.
    let mut ctc = ComputedTorque::with_default_gains(plant);
    let bad = State { q: init.q, qd: V4::new(0.0, 0.0, f64::NAN, 0.0) };
    assert_eq!(
        simulate(&plant, &mut ctc, &mut NoDisturbance, &traj, bad, &d, |_| true).unwrap_err(),
        Error::NonFinite { input: Input::Velocity, index: 2 }
    );
    // `step` checks its settings too.
    let mut ctc = ComputedTorque::with_default_gains(plant);
    let r = traj.sample(0.0);
    assert_eq!(
        step(&plant, &mut ctc, &mut NoDisturbance, 0.0, &init, &r, &SimConfig { substeps: 0, ..d })
            .unwrap_err(),
        StepError::Config(Error::InvalidSetting { setting: Setting::Substeps })
    );
}

#[test]
fn saturation_is_never_exceeded() {
    // A stiff PID far from its set-point asks for far more than the actuators give.
    let plant = arm();
    let limits = plant.effort_limits();
    let gains = PidGains {
        kp: V4::new(2000.0, 2000.0, 1000.0, 30.0),
        ki: V4::zeros(),
        kd: V4::new(50.0, 50.0, 20.0, 1.0),
    };
    let mut pid = Pid::new(gains).unwrap();
    let target = Hold(V4::new(1.5, 1.5, 2.0, 0.3));
    let init = State::at_rest(V4::new(0.0, 0.0, 0.2, -0.3));
    let mut saturated = 0;
    let mut n = 0;
    let out =
        simulate(&plant, &mut pid, &mut NoDisturbance, &target, init, &SimConfig::with_duration(2.0), |s| {
            n += 1;
            assert!(sample_is_finite(s));
            for ((tau, raw), lim) in s.torque.iter().zip(s.raw_torque.iter()).zip(limits.iter()) {
                assert!(tau.abs() <= *lim);
                assert_eq!(*tau, raw.clamp(-lim, *lim));
            }
            if s.raw_torque.iter().zip(limits.iter()).any(|(r, l)| r.abs() > *l) {
                saturated += 1;
            }
            true
        })
        .unwrap();
    eprintln!("saturation test: {:?}, {n} steps, {saturated} saturated", out.status);
    assert!(saturated > 10);
    assert_eq!(n, out.steps);
}

#[test]
fn callback_can_stop_and_failures_end_the_run() {
    let plant = arm();
    let traj = periodic_reference();
    let init = State::at_rest(traj.sample(0.0).q);
    let mut ctc = ComputedTorque::with_default_gains(plant);
    let mut count = 0;
    let out = simulate(&plant, &mut ctc, &mut NoDisturbance, &traj, init, &SimConfig::default(), |s| {
        assert!((s.t - count as f64 * 1e-3).abs() < 1e-15);
        count += 1;
        count < 25
    })
    .unwrap();
    assert_eq!(out.status, Status::Stopped);
    assert_eq!(out.steps, 25);

    // A reference that turns NaN at t = 0.5 s: the controller refuses it.
    struct NanAfter;
    impl Trajectory<f64, 4> for NanAfter {
        fn sample(&self, t: f64) -> Reference<f64, 4> {
            let mut r = Reference::hold(V4::new(0.1, 0.2, 0.7, -0.35));
            if t >= 0.5 {
                r.qd[1] = f64::NAN;
            }
            r
        }
    }
    let mut ctc = ComputedTorque::with_default_gains(plant);
    let init = State::at_rest(V4::new(0.1, 0.2, 0.7, -0.35));
    let out = simulate(&plant, &mut ctc, &mut NoDisturbance, &NanAfter, init, &SimConfig::default(), |s| {
        sample_is_finite(s)
    })
    .unwrap();
    assert_eq!(
        out.status,
        Status::ControllerError {
            t: 0.5,
            error: Error::NonFinite { input: Input::ReferenceVelocity, index: 1 }
        }
    );
    assert_eq!(out.steps, 500);

    // A disturbance that turns NaN: the plant diverges, nothing non-finite is emitted.
    let mut ctc = ComputedTorque::with_default_gains(plant);
    let mut nan =
        DisturbanceFn(|t: f64, _s: &State<f64, 4>| if t > 0.25 { V4::repeat(f64::NAN) } else { V4::zeros() });
    let out = simulate(&plant, &mut ctc, &mut nan, &Hold(init.q), init, &SimConfig::default(), |s| {
        sample_is_finite(s)
    })
    .unwrap();
    match out.status {
        Status::Diverged {
            t,
            reason: Divergence::Dynamics(Error::NonFinite { input: Input::Disturbance, index: 0 }),
        } => {
            assert!((t - 0.25).abs() < 1.5e-3);
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(out.final_state.is_finite());
}

#[test]
fn single_step_reports_the_true_disturbance() {
    let plant = arm();
    let state = State { q: V4::new(0.5, 0.3, 1.0, -0.2), qd: V4::new(0.1, -0.2, 0.3, 0.4) };
    let r = Reference::hold(state.q);
    let mut ctc = ComputedTorque::with_default_gains(plant);
    let out = step(
        &plant,
        &mut ctc,
        &mut PaperDisturbance,
        1.0,
        &state,
        &r,
        &SimConfig { substeps: 3, ..SimConfig::default() },
    )
    .unwrap();
    assert_eq!(out.sample.disturbance, PaperDisturbance.torque(1.0, &state));
    assert_eq!(out.sample.t, 1.0);
    assert_eq!(out.sample.q, state.q);
    assert!(out.next.is_finite());
    assert!((out.next.q - (state.q + state.qd * 1e-3)).amax() < 1e-3);
}

#[test]
fn f32_smoke() {
    let plant = exoskeleton_arm::<f32>(1.75, 75.0).unwrap();
    let traj = periodic_reference::<f32>();
    let mut ctc = ComputedTorque::with_default_gains(plant);
    let config = SimConfig::<f32>::with_duration(0.5);
    let mut worst = 0.0f32;
    let out = simulate_from_rest(&plant, &mut ctc, &mut NoDisturbance, &traj, &config, |s| {
        worst = worst.max((s.reference.q - s.q).amax());
        true
    });
    assert!(out.completed());
    assert_eq!(out.steps, 500);
    assert!(worst < 1e-3, "{worst}");
    let g = PidGains::<f32, 4>::tuned(
        &plant,
        &traj.sample(0.0).q,
        TUNED_OMEGA as f32,
        TUNED_EXTRA_DAMPING as f32,
    )
    .unwrap();
    let mut pid = Pid::new(g).unwrap();
    let out = simulate_from_rest(&plant, &mut pid, &mut PaperDisturbance, &traj, &config, |_| true);
    assert!(out.completed());
}
