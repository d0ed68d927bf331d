//! Hardware in the loop (`exo_core::hardware`): encoder, velocity estimators, actuator, the
//! `Hardware` bundle and `simulate_with_hardware`, and the findings of issue #10 at 1 kHz with
//! the paper's gains, the periodic reference and the paper's disturbance.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    exoskeleton_arm, periodic_reference, simulate, simulate_with_hardware, Actuator, AlphaBeta,
    BackwardDifference, Controller, DelayLine, Encoder, Error, Estimator, Hardware, HardwareParam, Input,
    Levant, LowPassDifference, NoiseSource, PaperDisturbance, Pid, PidGains, RbfInput, RbfnnDob,
    RbfnnDobGains, Reference, Ripple, SVector, Sample, SimConfig, State, Status, Trajectory,
    VelocityEstimator, MAX_DELAY_SAMPLES, TUNED_EXTRA_DAMPING, TUNED_OMEGA,
};

use crate::common;
use common::arm;

type V4 = SVector<f64, 4>;
/// Builds a fresh controller.
type MakeController = Box<dyn Fn() -> Box<dyn Controller<f64, 4>>>;

fn paper_rbf() -> RbfnnDob<f64, 4, 4, 128> {
    RbfnnDob::with_default_network(arm(), RbfnnDobGains::paper(), RbfInput::Q).unwrap()
}

/// The tuned PID as `exo.PidController.tuned` builds it: poles placed at the reference's middle.
fn tuned_pid() -> Pid<f64, 4> {
    let q0 = SVector::<f64, 4>::from(exo_core::PERIODIC_OFFSET);
    Pid::new(PidGains::tuned(&arm(), &q0, TUNED_OMEGA, TUNED_EXTRA_DAMPING).unwrap()).unwrap()
}

fn start() -> State<f64, 4> {
    State::at_rest(periodic_reference::<f64>().sample(0.0).q)
}

struct Run {
    status: Status<f64>,
    rms: V4,
    samples: Vec<exo_core::HardwareSample<f64, 4>>,
}

impl Run {
    fn diverged_at(&self) -> Option<f64> {
        match self.status {
            Status::Diverged { t, .. } => Some(t),
            _ => None,
        }
    }
}

/// The paper's run (1 kHz, periodic reference, paper disturbance) for `duration` s through
/// `hw`; RMS of the true tracking error over the emitted steps.
fn run_hw(ctrl: &mut dyn Controller<f64, 4>, hw: &mut Hardware<f64, 4>, seed: u64, duration: f64) -> Run {
    run_hw_config(ctrl, hw, seed, &SimConfig::with_duration(duration))
}

/// [`run_hw`] with any `config` (period, duration).
fn run_hw_config(
    ctrl: &mut dyn Controller<f64, 4>,
    hw: &mut Hardware<f64, 4>,
    seed: u64,
    config: &SimConfig<f64>,
) -> Run {
    let plant = arm();
    let limits = plant.effort_limits();
    let mut sum = V4::zeros();
    let mut samples = Vec::new();
    let out = simulate_with_hardware(
        &plant,
        ctrl,
        &mut PaperDisturbance,
        &periodic_reference(),
        start(),
        config,
        hw,
        seed,
        |s| {
            for (tau, l) in s.sample.torque.iter().zip(limits.iter()) {
                assert!(tau.is_finite() && tau.abs() <= *l, "applied torque {tau} beyond {l}");
            }
            for (tau, l) in s.commanded.iter().zip(limits.iter()) {
                assert!(tau.abs() <= *l);
            }
            let e = s.sample.reference.q - s.sample.q;
            sum += e.component_mul(&e);
            samples.push(*s);
            true
        },
    )
    .unwrap();
    let n = samples.len().max(1) as f64;
    Run { status: out.status, rms: (sum / n).map(f64::sqrt), samples }
}

fn hw(encoder: Encoder<f64, 4>, estimator: Option<Estimator<f64, 4>>) -> Hardware<f64, 4> {
    Hardware::new(encoder, estimator, Actuator::ideal())
}

// ------------------------------------------------------------------ ideal = today's loop

#[test]
fn ideal_hardware_is_bit_identical_to_simulate() {
    let plant = arm();
    let traj = periodic_reference();
    let config = SimConfig::with_duration(2.0);
    let controllers: [MakeController; 2] =
        [Box::new(|| Box::new(paper_rbf())), Box::new(|| Box::new(tuned_pid()))];
    for make in controllers {
        let mut plain: Vec<Sample<f64, 4>> = Vec::new();
        let mut ctrl = make();
        let a = simulate(&plant, ctrl.as_mut(), &mut PaperDisturbance, &traj, start(), &config, |s| {
            plain.push(*s);
            true
        })
        .unwrap();
        let mut ctrl = make();
        let mut with: Vec<exo_core::HardwareSample<f64, 4>> = Vec::new();
        let b = simulate_with_hardware(
            &plant,
            ctrl.as_mut(),
            &mut PaperDisturbance,
            &traj,
            start(),
            &config,
            &mut Hardware::ideal(),
            123,
            |s| {
                with.push(*s);
                true
            },
        )
        .unwrap();
        assert_eq!(a, b);
        assert_eq!(plain.len(), 2000);
        assert_eq!(plain.len(), with.len());
        for (p, h) in plain.iter().zip(with.iter()) {
            assert_eq!(*p, h.sample, "sample differs at t = {}", p.t);
            // Ideal sensing: the controller saw the true state; ideal actuation: τ_a = τ_c.
            assert_eq!(h.measured, State { q: p.q, qd: p.qd });
            assert_eq!(h.commanded, p.torque);
        }
    }
}

// ------------------------------------------------------------------ the findings

/// The by-hand wrapper of the issue: the controller behind a 14-bit encoder (integer counts)
/// and a backward difference of the counts, written independently of `exo_core::hardware`.
struct ByHand<C> {
    inner: C,
    counts_prev: Option<[i64; 4]>,
}

const COUNTS_PER_REV: f64 = 16384.0;

impl<C: Controller<f64, 4>> Controller<f64, 4> for ByHand<C> {
    fn reset(&mut self) {
        self.inner.reset();
        self.counts_prev = None;
    }

    fn step(&mut self, t: f64, state: &State<f64, 4>, r: &Reference<f64, 4>, dt: f64) -> Result<V4, Error> {
        let lsb = 2.0 * std::f64::consts::PI / COUNTS_PER_REV;
        let counts: [i64; 4] = std::array::from_fn(|i| (state.q[i] / lsb).round() as i64);
        let prev = self.counts_prev.unwrap_or(counts);
        self.counts_prev = Some(counts);
        let q = V4::from_fn(|i, _| counts[i] as f64 * lsb);
        let qd = V4::from_fn(|i, _| (counts[i] - prev[i]) as f64 * lsb / dt);
        self.inner.step(t, &State { q, qd }, r, dt)
    }
}

#[test]
fn encoder_14_bit_with_backward_difference_matches_a_by_hand_wrapper() {
    let plant = arm();
    let traj = periodic_reference();
    let config = SimConfig::default(); // 1 kHz, 10 s
    let mut wrapped = ByHand { inner: paper_rbf(), counts_prev: None };
    let mut sum = V4::zeros();
    let mut n = 0usize;
    let out = simulate(&plant, &mut wrapped, &mut PaperDisturbance, &traj, start(), &config, |s| {
        let e = s.reference.q - s.q;
        sum += e.component_mul(&e);
        n += 1;
        true
    })
    .unwrap();
    assert!(out.completed());
    let by_hand = (sum / n as f64).map(f64::sqrt);

    let mut hw = hw(Encoder::with_bits(14).unwrap(), Some(Estimator::backward_difference()));
    let built_in = run_hw(&mut paper_rbf(), &mut hw, 0, 10.0);
    assert!(matches!(built_in.status, Status::Completed));
    assert_eq!(built_in.samples.len(), 10_000);
    let mut ideal = Hardware::ideal();
    let exact = run_hw(&mut paper_rbf(), &mut ideal, 0, 10.0);
    eprintln!("RMS ideal    {:?}", exact.rms.as_slice());
    eprintln!("RMS by hand  {:?}", by_hand.as_slice());
    eprintln!("RMS built-in {:?}", built_in.rms.as_slice());
    for j in 0..4 {
        let rel = (built_in.rms[j] - by_hand[j]).abs() / by_hand[j];
        assert!(
            rel < 0.05,
            "joint {j}: built-in {} vs by hand {} ({:.1} %)",
            built_in.rms[j],
            by_hand[j],
            100.0 * rel
        );
    }
    // Quantisation does cost something on SR (the 3e-4 → 5e-4 rad).
    assert!(built_in.rms[0] > 1.2 * exact.rms[0]);
    // The controller really saw quantised positions.
    let lsb = 2.0 * std::f64::consts::PI / COUNTS_PER_REV;
    let s = &built_in.samples[500];
    for j in 0..4 {
        let c = s.measured.q[j] / lsb;
        assert!((c - c.round()).abs() < 1e-6 && (s.measured.q[j] - s.sample.q[j]).abs() <= 0.5 * lsb + 1e-12);
    }
}

#[test]
fn low_pass_50_hz_on_the_velocity_makes_the_paper_controller_diverge() {
    let mut hw = hw(Encoder::with_bits(14).unwrap(), Some(Estimator::low_pass(50.0).unwrap()));
    let r = run_hw(&mut paper_rbf(), &mut hw, 0, 10.0);
    let t = r.diverged_at().expect("the 50 Hz filter should make the paper-gain RBFNN-DOB diverge");
    eprintln!("RBFNN-DOB, 14-bit + 50 Hz low-pass: diverged at {t} s");
    assert!(t < 1.0, "diverged only at {t} s");
    // Every emitted sample was still finite and within limits (checked in run_hw).
    assert!(!r.samples.is_empty());
}

#[test]
fn wider_estimators_keep_the_paper_controller_stable() {
    // A 400 Hz critically damped alpha-beta tracker, and a 200 Hz low-pass (the row).
    for est in [Estimator::alpha_beta(400.0).unwrap(), Estimator::low_pass(200.0).unwrap()] {
        let mut hw = hw(Encoder::with_bits(14).unwrap(), Some(est));
        let r = run_hw(&mut paper_rbf(), &mut hw, 0, 10.0);
        eprintln!("{est:?}: {:?}, RMS {:?}", r.status, r.rms.as_slice());
        assert!(matches!(r.status, Status::Completed), "{est:?}: {:?}", r.status);
        // Within 2× of the ideal loop on SR, SP, EP (3e-4, 9e-4, 2.5e-4 rad) and 1e-2 on WY.
        assert!(r.rms[0] < 1e-3 && r.rms[1] < 2e-3 && r.rms[2] < 1e-3 && r.rms[3] < 1e-2, "{:?}", r.rms);
    }
}

#[test]
fn same_seed_is_bit_identical_and_other_seeds_differ() {
    let make = || {
        Hardware::new(
            Encoder::with_bits(14).unwrap().with_noise(2e-4).unwrap().with_dropout(0.01).unwrap(),
            Some(Estimator::alpha_beta(400.0).unwrap()),
            Actuator::ideal().with_noise(0.02).unwrap().with_bandwidth(2000.0).unwrap(),
        )
    };
    let a = run_hw(&mut tuned_pid(), &mut make(), 7, 1.0);
    let b = run_hw(&mut tuned_pid(), &mut make(), 7, 1.0);
    let c = run_hw(&mut tuned_pid(), &mut make(), 8, 1.0);
    assert!(matches!(a.status, Status::Completed) && matches!(c.status, Status::Completed));
    assert_eq!(a.samples, b.samples);
    // The same Hardware value reused: reset by the seed, the run repeats.
    let mut shared = make();
    let d = run_hw(&mut tuned_pid(), &mut shared, 7, 1.0);
    let e = run_hw(&mut tuned_pid(), &mut shared, 7, 1.0);
    assert_eq!(d.samples, a.samples);
    assert_eq!(e.samples, a.samples);
    assert_eq!(a.samples.len(), c.samples.len());
    let differing =
        a.samples.iter().zip(c.samples.iter()).filter(|(x, y)| x.measured.q != y.measured.q).count();
    assert!(differing > 900, "only {differing} of 1000 readings differ between seeds");
    assert_ne!(a.samples.last().unwrap().sample.q, c.samples.last().unwrap().sample.q);
}

#[test]
fn f32_runs_through_typical_hardware() {
    let plant = exoskeleton_arm::<f32>(1.75, 75.0).unwrap();
    let traj = periodic_reference::<f32>();
    let q0 = traj.sample(0.0).q;
    let mut pid =
        Pid::new(PidGains::tuned(&plant, &q0, TUNED_OMEGA as f32, TUNED_EXTRA_DAMPING as f32).unwrap())
            .unwrap();
    let mut hw = Hardware::<f32, 4>::new(
        Encoder::with_bits(14).unwrap(),
        Some(Estimator::alpha_beta(400.0).unwrap()),
        Actuator::ideal().with_bandwidth(1000.0).unwrap().with_resolution(0.01).unwrap(),
    );
    let limits = plant.effort_limits();
    let mut worst = 0.0f32;
    let out = simulate_with_hardware(
        &plant,
        &mut pid,
        &mut PaperDisturbance,
        &traj,
        State::at_rest(q0),
        &SimConfig::with_duration(1.0),
        &mut hw,
        0,
        |s| {
            assert!(s.sample.torque.iter().zip(limits.iter()).all(|(t, l)| t.is_finite() && t.abs() <= *l));
            worst = worst.max((s.sample.reference.q - s.sample.q).amax());
            true
        },
    )
    .unwrap();
    eprintln!("f32 PID through hardware: max |e| {worst:.2e} rad");
    assert!(out.completed() && out.steps == 1000 && worst < 0.05);
    // The typical preset builds in f32 too.
    assert!(Hardware::<f32, 4>::typical().is_ok());
}

// ------------------------------------------------------------------ the parts

#[test]
fn encoder_quantises_offsets_delays_and_holds() {
    let mut noise = NoiseSource::from_seed(1);
    let enc = Encoder::<f64, 2>::with_bits(3).unwrap(); // Δ = π/4
    let d = std::f64::consts::FRAC_PI_4;
    assert_eq!(enc.resolution(), d);
    let mut e = enc.with_offset(SVector::from([0.0, d])).unwrap();
    e.reset(&SVector::from([0.0, 0.0]));
    let x = e.measure(&SVector::from([0.4 * d, 0.6 * d]), &mut noise);
    assert_eq!(x, SVector::from([0.0, 2.0 * d]));

    // Delay of 2: the first two readings are the reset reading.
    let mut e = Encoder::<f64, 1>::ideal().with_delay(2).unwrap();
    e.reset(&SVector::from([9.0]));
    let out: Vec<f64> = (1..=5).map(|k| e.measure(&SVector::from([k as f64]), &mut noise)[0]).collect();
    assert_eq!(out, [9.0, 9.0, 1.0, 2.0, 3.0]);

    // Dropout: the delivered value is always either the new one or the held one, and roughly
    // p of the samples are held.
    let mut e = Encoder::<f64, 1>::ideal().with_dropout(0.2).unwrap();
    e.reset(&SVector::from([0.0]));
    let mut held = 0;
    let mut last = 0.0;
    for k in 1..=5000 {
        let y = e.measure(&SVector::from([k as f64]), &mut noise)[0];
        if y == last {
            held += 1;
        } else {
            assert_eq!(y, k as f64);
        }
        last = y;
    }
    assert!((800..1200).contains(&held), "held {held} of 5000 at p = 0.2");

    // Noise: standard deviation as set.
    let mut e = Encoder::<f64, 1>::ideal().with_noise(1e-3).unwrap();
    let v: Vec<f64> = (0..10_000).map(|_| e.measure(&SVector::from([1.0]), &mut noise)[0] - 1.0).collect();
    let sd = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    assert!((sd - 1e-3).abs() < 5e-5, "noise sd {sd}");
}

#[test]
fn parameters_are_validated_by_name() {
    let hp = |param| Error::InvalidHardware { param };
    assert_eq!(Encoder::<f64, 4>::with_bits(0).unwrap_err(), hp(HardwareParam::EncoderResolution));
    assert_eq!(Encoder::<f64, 4>::with_bits(33).unwrap_err(), hp(HardwareParam::EncoderResolution));
    assert_eq!(
        Encoder::<f64, 4>::ideal().with_resolution(-1.0).unwrap_err(),
        hp(HardwareParam::EncoderResolution)
    );
    assert_eq!(
        Encoder::<f64, 4>::ideal().with_noise(f64::NAN).unwrap_err(),
        hp(HardwareParam::PositionNoise)
    );
    assert_eq!(Encoder::<f64, 4>::ideal().with_dropout(1.0).unwrap_err(), hp(HardwareParam::Dropout));
    assert_eq!(Encoder::<f64, 4>::ideal().with_dropout(-0.1).unwrap_err(), hp(HardwareParam::Dropout));
    assert_eq!(
        Encoder::<f64, 4>::ideal().with_offset(V4::new(0.0, f64::INFINITY, 0.0, 0.0)).unwrap_err(),
        hp(HardwareParam::Offset)
    );
    assert_eq!(
        Encoder::<f64, 4>::ideal().with_delay(MAX_DELAY_SAMPLES + 1).unwrap_err(),
        hp(HardwareParam::Delay)
    );
    assert!(Encoder::<f64, 4>::ideal().with_delay(MAX_DELAY_SAMPLES).is_ok());
    assert_eq!(DelayLine::<f64, 4>::new(MAX_DELAY_SAMPLES + 1).unwrap_err(), hp(HardwareParam::Delay));
    assert_eq!(LowPassDifference::<f64, 4>::new(0.0).unwrap_err(), hp(HardwareParam::EstimatorBandwidth));
    assert_eq!(AlphaBeta::<f64, 4>::new(f64::INFINITY).unwrap_err(), hp(HardwareParam::EstimatorBandwidth));
    assert_eq!(Levant::<f64, 4>::new(-1.0).unwrap_err(), hp(HardwareParam::Lipschitz));
    assert_eq!(
        Actuator::<f64, 4>::ideal().with_bandwidth(0.0).unwrap_err(),
        hp(HardwareParam::CurrentLoopBandwidth)
    );
    assert_eq!(
        Actuator::<f64, 4>::ideal().with_resolution(f64::NAN).unwrap_err(),
        hp(HardwareParam::TorqueResolution)
    );
    assert_eq!(Actuator::<f64, 4>::ideal().with_noise(-1.0).unwrap_err(), hp(HardwareParam::TorqueNoise));
    let bad = Ripple { amplitudes: [0.1, -0.1, 0.0], periods_per_rev: 100.0 };
    assert_eq!(Actuator::<f64, 4>::ideal().with_ripple(bad).unwrap_err(), hp(HardwareParam::Ripple));
    assert_eq!(
        Actuator::<f64, 4>::ideal().with_delay(MAX_DELAY_SAMPLES + 1).unwrap_err(),
        hp(HardwareParam::Delay)
    );
    let msg = format!("{}", hp(HardwareParam::Dropout));
    assert!(msg.contains("Dropout"), "{msg}");
}

#[test]
fn estimators_follow_a_ramp_and_reject_bad_input() {
    let dt = 1e-3;
    let v = V4::new(0.5, -1.0, 2.0, 0.0);
    let mut all: [Estimator<f64, 4>; 4] = [
        Estimator::backward_difference(),
        Estimator::low_pass(100.0).unwrap(),
        Estimator::alpha_beta(100.0).unwrap(),
        Estimator::levant(20.0).unwrap(),
    ];
    for est in all.iter_mut() {
        est.reset(&V4::zeros());
        let mut out = V4::zeros();
        for k in 1..=2000 {
            out = est.update(&(v * (k as f64 * dt)), dt).unwrap();
        }
        // The linear estimators are exact on a ramp once settled; Levant's explicit-Euler
        // estimate chatters by a few steps of λ₀ L dt = 0.022 rad/s around it.
        let tol = if matches!(est, Estimator::Levant(_)) { 2.5 * 1.1 * 20.0 * dt } else { 1e-6 };
        assert!((out - v).amax() < tol, "{est:?}: {out:?}");
        // Bad input: error, state unchanged.
        let before = *est;
        assert_eq!(est.update(&V4::zeros(), 0.0).unwrap_err(), Error::InvalidTimeStep);
        assert_eq!(est.update(&V4::zeros(), f64::NAN).unwrap_err(), Error::InvalidTimeStep);
        assert_eq!(
            est.update(&V4::new(0.0, 0.0, f64::NAN, 0.0), dt).unwrap_err(),
            Error::NonFinite { input: Input::Position, index: 2 }
        );
        assert_eq!(*est, before);
    }
    // Exact steps for the difference; the low-pass's first step is a·d.
    let mut d = BackwardDifference::<f64, 1>::new();
    d.reset(&SVector::from([1.0]));
    assert_eq!(d.update(&SVector::from([1.002]), dt).unwrap()[0], (1.002 - 1.0) / dt);
    let mut lp = LowPassDifference::<f64, 1>::new(50.0).unwrap();
    lp.reset(&SVector::from([0.0]));
    let a = 1.0 - (-2.0 * std::f64::consts::PI * 50.0 * dt).exp();
    assert!((lp.update(&SVector::from([1e-3]), dt).unwrap()[0] - a).abs() < 1e-12);
}

#[test]
fn levant_differentiates_a_sinusoid_within_its_accuracy() {
    // q = sin(2π t): |q̈| ≤ 4π² ≈ 39.5 rad/s²; with L = 60 and dt = 1 ms the explicit-Euler
    // error is O(L dt) ≈ 0.06 rad/s once converged.
    let dt = 1e-3;
    let mut lev = Levant::<f64, 1>::new(60.0).unwrap();
    lev.reset(&SVector::from([0.0]));
    let w = 2.0 * std::f64::consts::PI;
    let mut worst: f64 = 0.0;
    for k in 1..=3000 {
        let t = k as f64 * dt;
        let v = lev.update(&SVector::from([(w * t).sin()]), dt).unwrap()[0];
        if t > 1.0 {
            worst = worst.max((v - w * (w * t).cos()).abs());
        }
    }
    eprintln!("Levant on sin(2πt): max |error| after 1 s = {worst:.3} rad/s");
    assert!(worst < 0.2, "{worst}");
}

#[test]
fn actuator_delays_lags_quantises_and_never_exceeds_limits() {
    let mut noise = NoiseSource::from_seed(3);
    let limit = SVector::<f64, 1>::from([5.0]);
    let q = SVector::<f64, 1>::zeros();
    let dt = 1e-3;
    // One sample of delay: the motor is off for the first period.
    let mut a = Actuator::<f64, 1>::ideal().with_delay(1).unwrap();
    a.reset();
    assert_eq!(a.apply(&SVector::from([2.0]), &q, &limit, dt, &mut noise)[0], 0.0);
    assert_eq!(a.apply(&SVector::from([3.0]), &q, &limit, dt, &mut noise)[0], 2.0);
    // Current loop: mean of the first-order response over the period, then the state.
    let f = 100.0;
    let mut a = Actuator::<f64, 1>::ideal().with_bandwidth(f).unwrap();
    a.reset();
    let w_dt = 2.0 * std::f64::consts::PI * f * dt;
    let mean = 1.0 - (1.0 - (-w_dt).exp()) / w_dt;
    assert!((a.apply(&SVector::from([1.0]), &q, &limit, dt, &mut noise)[0] - mean).abs() < 1e-12);
    let mut last = 0.0;
    for _ in 0..200 {
        last = a.apply(&SVector::from([1.0]), &q, &limit, dt, &mut noise)[0];
    }
    assert!((last - 1.0).abs() < 1e-9);
    // Resolution.
    let mut a = Actuator::<f64, 1>::ideal().with_resolution(0.25).unwrap();
    assert_eq!(a.apply(&SVector::from([1.1]), &q, &limit, dt, &mut noise)[0], 1.0);
    // Ripple: A sin(P q) at q = π / (2P).
    let r = Ripple { amplitudes: [0.3, 0.0, 0.0], periods_per_rev: 50.0 };
    let mut a = Actuator::<f64, 1>::ideal().with_ripple(r).unwrap();
    let qr = SVector::from([std::f64::consts::PI / 100.0]);
    assert!((a.apply(&SVector::from([1.0]), &qr, &limit, dt, &mut noise)[0] - 1.3).abs() < 1e-12);
    // A NaN command (or angle) gives zero torque on that joint, not a full one.
    let mut a = Actuator::<f64, 2>::ideal();
    let two = SVector::<f64, 2>::from([5.0, 5.0]);
    let out = a.apply(&SVector::from([f64::NAN, f64::INFINITY]), &SVector::zeros(), &two, dt, &mut noise);
    assert_eq!(out, SVector::from([0.0, 5.0]));
    let r = Ripple { amplitudes: [0.3, 0.0, 0.0], periods_per_rev: 50.0 };
    let mut a = Actuator::<f64, 2>::ideal().with_ripple(r).unwrap();
    let out = a.apply(&SVector::from([1.0, 1.0]), &SVector::from([f64::NAN, 0.0]), &two, dt, &mut noise);
    assert_eq!(out, SVector::from([0.0, 1.0]));
    // Large noise and ripple: still within ±limit.
    let r = Ripple { amplitudes: [2.0, 1.0, 0.5], periods_per_rev: 120.0 };
    let mut a = Actuator::<f64, 1>::ideal().with_noise(3.0).unwrap().with_ripple(r).unwrap();
    for k in 0..2000 {
        let tau =
            a.apply(&SVector::from([4.9]), &SVector::from([k as f64 * 1e-3]), &limit, dt, &mut noise)[0];
        assert!(tau.is_finite() && tau.abs() <= 5.0);
    }
}

fn run_hw_dt(
    ctrl: &mut dyn Controller<f64, 4>,
    hw: &mut Hardware<f64, 4>,
    dt: f64,
    duration: f64,
) -> Status<f64> {
    run_hw_config(ctrl, hw, 0, &SimConfig { dt, duration, ..SimConfig::default() }).status
}

#[test]
fn typical_hardware_needs_2_khz_for_the_paper_controller() {
    // docs/hardware.md: one sample of actuation delay plus any velocity estimator leaves the
    // paper-gain loop no margin at 1 kHz; at 2 kHz it tracks.
    let s1 = run_hw_dt(&mut paper_rbf(), &mut Hardware::typical().unwrap(), 1e-3, 10.0);
    assert!(matches!(s1, Status::Diverged { t, .. } if t < 1.0), "1 kHz: {s1:?}");
    let s2 = run_hw_dt(&mut paper_rbf(), &mut Hardware::typical().unwrap(), 5e-4, 10.0);
    assert_eq!(s2, Status::Completed, "2 kHz: {s2:?}");
}

#[test]
fn actuation_delay_alone_costs_accuracy_but_stays_stable() {
    let mut hw = Hardware::new(Encoder::ideal(), None, Actuator::ideal().with_delay(1).unwrap());
    let delayed = run_hw(&mut paper_rbf(), &mut hw, 0, 10.0);
    assert_eq!(delayed.status, Status::Completed);
    // The row: 1e-3, 3e-3, 2.5e-3, 8.2e-3 rad (ideal 3e-4, 9e-4, 2e-4, 5.3e-3).
    let ideal = run_hw(&mut paper_rbf(), &mut Hardware::ideal(), 0, 10.0);
    for j in 0..4 {
        assert!(delayed.rms[j] > 1.4 * ideal.rms[j], "joint {j}: {} vs {}", delayed.rms[j], ideal.rms[j]);
    }
    assert!(delayed.rms.max() < 1e-2, "{:?}", delayed.rms);
    // Recorded: the applied torque is the previous step's command; the motor is off at first.
    let s = &delayed.samples;
    assert_eq!(s[0].sample.torque, V4::zeros());
    for k in 1..s.len() {
        assert_eq!(s[k].sample.torque, s[k - 1].commanded);
    }
}

#[test]
fn delay_line_lists_what_it_holds_oldest_first() {
    let v = |x: f64| SVector::<f64, 1>::new(x);
    let mut line = DelayLine::<f64, 1>::new(3).unwrap();
    line.reset(v(0.0));
    for k in 1..=5 {
        line.push(v(k as f64));
        // Pending: the next three pushes return these, in this order.
        let pending: Vec<f64> = line.pending().map(|x| x.x).collect();
        let want: Vec<f64> = (k - 2..=k).map(|j| j.max(0) as f64).collect();
        assert_eq!(pending, want, "after push {k}");
        let mut copy = line;
        let next: Vec<f64> = (0..3).map(|_| copy.push(v(-1.0)).x).collect();
        assert_eq!(next, want);
    }
    assert_eq!(DelayLine::<f64, 1>::none().pending().count(), 0);
}

/// The paper controller told of a `d`-sample actuation delay.
fn compensated_rbf(d: usize) -> RbfnnDob<f64, 4, 4, 128> {
    let mut c = paper_rbf();
    c.set_delay_compensation(d).unwrap();
    c
}

#[test]
fn delay_compensation_wins_back_what_the_delay_cost() {
    let delay = || Hardware::new(Encoder::ideal(), None, Actuator::ideal().with_delay(1).unwrap());
    let ideal = run_hw(&mut paper_rbf(), &mut Hardware::ideal(), 0, 10.0);
    let delayed = run_hw(&mut paper_rbf(), &mut delay(), 0, 10.0);
    let compensated = run_hw(&mut compensated_rbf(1), &mut delay(), 0, 10.0);
    assert_eq!(compensated.status, Status::Completed);
    for j in 0..4 {
        assert!(
            compensated.rms[j] < 0.8 * delayed.rms[j],
            "joint {j}: compensated {} vs delayed {} (ideal {})",
            compensated.rms[j],
            delayed.rms[j],
            ideal.rms[j]
        );
    }
    // Under typical hardware at 1 kHz the paper gains still diverge with it: the velocity
    // estimator's lag is left (docs/hardware.md); the compensation does not make them safe.
    let typical = run_hw_dt(&mut compensated_rbf(1), &mut Hardware::typical().unwrap(), 1e-3, 10.0);
    assert!(matches!(typical, Status::Diverged { .. }), "{typical:?}");
}

#[test]
fn delay_compensation_zero_is_the_paper_controller_and_is_validated() {
    let a = run_hw(&mut paper_rbf(), &mut Hardware::typical().unwrap(), 3, 0.5);
    let b = run_hw(&mut compensated_rbf(0), &mut Hardware::typical().unwrap(), 3, 0.5);
    assert_eq!(a.samples, b.samples);
    let mut c = paper_rbf();
    assert_eq!(
        c.set_delay_compensation(MAX_DELAY_SAMPLES + 1),
        Err(Error::InvalidGain { gain: exo_core::Gain::DelayCompensation, joint: 0 })
    );
    assert_eq!(c.delay_compensation(), 0);
    // Reset clears the torques in flight: after reset the steps repeat a fresh controller's.
    let reference = periodic_reference::<f64>();
    let steps = |c: &mut RbfnnDob<f64, 4, 4, 128>| -> Vec<V4> {
        (0..5)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let r = reference.sample(t);
                let state = State { q: r.q + V4::repeat(0.01 * k as f64), qd: r.qd };
                c.step(t, &state, &r, 1e-3).unwrap()
            })
            .collect()
    };
    let mut c = compensated_rbf(2);
    let first = steps(&mut c);
    c.reset();
    assert_eq!(steps(&mut c), first);
    // The prediction changes the step: d = 2 differs from d = 0.
    let plain = steps(&mut paper_rbf());
    assert!(plain.iter().zip(&first).all(|(a, b)| a != b));
    assert_eq!(c.delay_compensation(), 2);
}

#[test]
fn samples_record_measured_and_true_estimated_and_true() {
    let mut hw = hw(Encoder::with_bits(14).unwrap(), Some(Estimator::alpha_beta(400.0).unwrap()));
    let r = run_hw(&mut paper_rbf(), &mut hw, 0, 1.0);
    assert_eq!(r.status, Status::Completed);
    let lsb = 2.0 * std::f64::consts::PI / 16384.0;
    let (mut q_err, mut qd_err) = (0.0f64, 0.0f64);
    for s in &r.samples {
        q_err = q_err.max((s.measured.q - s.sample.q).amax());
        qd_err = qd_err.max((s.measured.qd - s.sample.qd).amax());
        // Ideal actuation: applied = commanded = the saturated raw torque.
        assert_eq!(s.sample.torque, s.commanded);
    }
    eprintln!("max |q̃ − q| = {q_err:.2e} rad, max |q̂̇ − q̇| = {qd_err:.2e} rad/s");
    assert!(q_err > 0.0 && q_err <= 0.5 * lsb + 1e-12);
    assert!(qd_err > 1e-3, "the estimate should differ from the true velocity");
}

// ------------------------------------------------------------------ fuzz

mod fuzz {
    use super::*;
    use proptest::prelude::*;

    /// A float that is often special: NaN, ±Inf, subnormal, huge, zero, or moderate.
    fn wild() -> impl Strategy<Value = f64> + Clone {
        prop_oneof![
            4 => -3.0f64..3.0,
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => Just(f64::NEG_INFINITY),
            1 => Just(f64::MIN_POSITIVE / 4.0),
            1 => Just(1e308),
            1 => Just(-1e308),
            1 => Just(0.0),
        ]
    }

    /// A non-negative parameter, often extreme (subnormal, huge, f64::MAX).
    fn param() -> impl Strategy<Value = f64> {
        prop_oneof![
            3 => 0.0f64..2.0,
            1 => Just(0.0),
            1 => Just(5e-324),
            1 => Just(f64::MIN_POSITIVE),
            1 => Just(1e300),
            1 => Just(f64::MAX),
        ]
    }

    fn v4() -> impl Strategy<Value = V4> {
        [wild(), wild(), wild(), wild()].prop_map(V4::from)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

        /// Whatever the (accepted) parameters and inputs, the applied torque is finite and within
        /// the limits, the encoder never panics, and the estimators return an error or a finite
        /// estimate.
        #[test]
        fn hardware_outputs_stay_finite_and_within_limits(
            enc_res in param(), enc_noise in param(), dropout in 0.0f64..0.99, sensor_delay in 0usize..=MAX_DELAY_SAMPLES,
            act_res in param(), bandwidth in param(), act_noise in param(), ripple in param(), periods in param(),
            act_delay in 0usize..=MAX_DELAY_SAMPLES, seed in any::<u64>(),
            qs in proptest::collection::vec(v4(), 1..20), taus in proptest::collection::vec(v4(), 1..20),
            dt in prop_oneof![3 => 1e-4f64..1e-2, 1 => wild()],
        ) {
            let limit = V4::new(30.0, 30.0, 20.0, 10.0);
            let mut noise = NoiseSource::from_seed(seed);
            let encoder = Encoder::<f64, 4>::ideal()
                .with_resolution(enc_res)
                .and_then(|e| e.with_noise(enc_noise))
                .and_then(|e| e.with_dropout(dropout))
                .and_then(|e| e.with_delay(sensor_delay));
            let mut actuator = Actuator::<f64, 4>::ideal()
                .with_resolution(act_res)
                .and_then(|a| a.with_noise(act_noise))
                .and_then(|a| a.with_ripple(Ripple { amplitudes: [ripple, ripple, ripple], periods_per_rev: periods }))
                .and_then(|a| a.with_delay(act_delay))
                .unwrap();
            if bandwidth > 0.0 {
                actuator = actuator.with_bandwidth(bandwidth).unwrap();
            }
            let mut encoder = encoder.unwrap();
            let mut estimators: Vec<Estimator<f64, 4>> = vec![Estimator::backward_difference()];
            if bandwidth > 0.0 {
                estimators.push(Estimator::low_pass(bandwidth).unwrap());
                estimators.push(Estimator::alpha_beta(bandwidth).unwrap());
                estimators.push(Estimator::levant(bandwidth).unwrap());
            }
            encoder.reset(&qs[0]);
            for e in estimators.iter_mut() {
                e.reset(&qs[0]);
            }
            actuator.reset();
            for (q, tau) in qs.iter().zip(taus.iter().cycle()) {
                let reading = encoder.measure(q, &mut noise);
                for e in estimators.iter_mut() {
                    if let Ok(v) = e.update(&reading, dt) {
                        prop_assert!(v.iter().all(|x| x.is_finite()), "{e:?} gave {v:?}");
                    }
                }
                let applied = actuator.apply(tau, q, &limit, dt, &mut noise);
                for (t, l) in applied.iter().zip(limit.iter()) {
                    prop_assert!(t.is_finite() && t.abs() <= *l, "applied {applied:?} for {tau:?}");
                }
            }
        }
    }
}
