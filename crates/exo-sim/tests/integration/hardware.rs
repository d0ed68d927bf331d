//! Runs with hardware: `RunSpec::hardware` and `RunSpec::seed`, the hardware fields of the record.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    exoskeleton_arm, periodic_reference, Actuator, Chain, ComputedTorque, Disturbance, Encoder, Estimator,
    Hardware, Hold, PaperDisturbance, RbfInput, RbfnnDob, RbfnnDobGains, SVector, SafetyLayer, SimConfig,
    State, Status, Trajectory,
};
use exo_sim::{
    run, run_batch, AnyController, BuiltinController, BuiltinReference, DisturbanceModel, DisturbanceSource,
    ReferenceSource, RunOutput, RunSpec, STEP_FIELDS,
};

fn arm() -> Chain<f64, 4> {
    exoskeleton_arm(1.75, 75.0).unwrap()
}

fn paper(t: f64, s: &State<f64, 4>) -> SVector<f64, 4> {
    PaperDisturbance.torque(t, s)
}

fn spec(hardware: Option<Hardware<f64, 4>>, seed: u64, dt: f64, duration: f64) -> RunSpec<4> {
    let c =
        RbfnnDob::<f64, 4, 4, 128>::with_default_network(arm(), RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    let reference = periodic_reference();
    let r0 = reference.sample(0.0);
    RunSpec {
        plant: arm(),
        controller: AnyController::Builtin(BuiltinController::RbfnnDob(Box::new(c))),
        disturbance: DisturbanceSource::Model(DisturbanceModel::Function(paper)),
        disturbance_scale: 1.0,
        reference: ReferenceSource::Builtin(BuiltinReference::Periodic(reference)),
        initial: State { q: r0.q, qd: r0.qd },
        config: SimConfig { dt, substeps: 1, speed_bound: 50.0, duration, ..Default::default() },
        hardware,
        seed,
    }
}

fn noisy() -> Hardware<f64, 4> {
    Hardware::new(
        Encoder::with_bits(14).unwrap().with_noise(1e-4).unwrap(),
        Some(Estimator::alpha_beta(400.0).unwrap()),
        Actuator::ideal(),
    )
}

#[test]
fn ideal_hardware_gives_the_run_without_hardware_bit_for_bit_plus_the_hardware_columns() {
    let plain = run(spec(None, 0, 1e-3, 0.3)).unwrap();
    let ideal = run(spec(Some(Hardware::ideal()), 7, 1e-3, 0.3)).unwrap();
    assert_eq!(plain.outcome.steps, 300);
    for f in STEP_FIELDS.iter().filter(|f| !f.source.is_hardware()) {
        assert_eq!(plain.record.column(f.name), ideal.record.column(f.name), "{}", f.name);
    }
    assert!(plain.record.column("q_measured").is_none(), "no hardware, no hardware columns");
    assert_eq!(ideal.record.column("q_measured"), ideal.record.column("q"));
    assert_eq!(ideal.record.column("qd_estimated"), ideal.record.column("qd"));
    assert_eq!(ideal.record.column("tau_commanded"), ideal.record.column("tau"));
}

#[test]
fn the_same_seed_repeats_a_noisy_run_and_another_seed_does_not() {
    let a = run(spec(Some(noisy()), 1, 1e-3, 0.2)).unwrap();
    let b = run(spec(Some(noisy()), 1, 1e-3, 0.2)).unwrap();
    let c = run(spec(Some(noisy()), 2, 1e-3, 0.2)).unwrap();
    assert_eq!(a.outcome.status, Status::Completed);
    assert_eq!(a.record, b.record);
    assert_ne!(a.record.column("q_measured"), c.record.column("q_measured"));
    assert_ne!(a.record.column("q"), c.record.column("q"));
    // The reading is the truth plus quantisation and noise: close, not equal.
    let (qm, q) = (a.record.column("q_measured").unwrap(), a.record.column("q").unwrap());
    let worst = qm.iter().zip(q).map(|(m, t)| (m - t).abs()).fold(0.0, f64::max);
    assert!(worst > 0.0 && worst < 1e-3, "{worst}");
}

#[test]
fn typical_hardware_tracks_at_2_khz_and_a_batch_of_seeds_matches_single_runs() {
    let seeds = [3u64, 4, 5];
    let specs = seeds.iter().map(|&s| spec(Some(Hardware::typical().unwrap()), s, 5e-4, 0.5)).collect();
    let outs = run_batch(specs, Some(2)).unwrap();
    for (out, &s) in outs.into_iter().zip(&seeds) {
        let out = out.unwrap();
        assert_eq!(out.outcome.status, Status::Completed, "seed {s}");
        let single = run(spec(Some(Hardware::typical().unwrap()), s, 5e-4, 0.5)).unwrap();
        assert_eq!(out.record, single.record, "seed {s}");
        // The applied torque lags the commanded one by the actuator's delay and current loop.
        assert_ne!(out.record.column("tau"), out.record.column("tau_commanded"));
    }
}

/// The posture the layer tests hold.
const HELD: [f64; 4] = [0.3, 0.8, 1.2, 0.1];

/// The safety layer (`config`, default: the model's defaults) around computed torque (default
/// gains, no integral: it comes to rest), holding [`HELD`] through `hardware` for `duration` s at
/// 1 kHz (no patient).
fn held_in_the_layer(
    hardware: Option<Hardware<f64, 4>>,
    duration: f64,
    config: Option<exo_core::SafetyConfig<f64, 4>>,
) -> (RunOutput<4>, Option<exo_core::Fault<f64>>) {
    let q = SVector::<f64, 4>::from(HELD);
    let c = BuiltinController::ComputedTorque(ComputedTorque::with_default_gains(arm()));
    let config = config.unwrap_or_else(|| exo_core::SafetyConfig::from_model(&arm()));
    let layer = SafetyLayer::new(c, arm(), config).unwrap();
    let out = run(RunSpec {
        plant: arm(),
        controller: AnyController::Builtin(BuiltinController::Safe(Box::new(layer))),
        disturbance: DisturbanceSource::Model(DisturbanceModel::None),
        disturbance_scale: 1.0,
        reference: ReferenceSource::Builtin(BuiltinReference::Hold(Hold(q))),
        initial: State::at_rest(q),
        config: SimConfig { dt: 1e-3, substeps: 1, speed_bound: 50.0, duration, ..Default::default() },
        hardware,
        seed: 1,
    })
    .unwrap();
    let fault = match &out.controller {
        AnyController::Builtin(BuiltinController::Safe(l)) => l.fault(),
        _ => unreachable!(),
    };
    (out, fault)
}

/// 14-bit encoder losing every other frame, the tracker, ideal actuators.
fn lossy() -> Hardware<f64, 4> {
    Hardware::new(
        Encoder::with_bits(14).unwrap().with_dropout(0.5).unwrap(),
        Some(Estimator::alpha_beta(400.0).unwrap()),
        Actuator::ideal(),
    )
}

#[test]
fn the_simulated_bus_hands_the_safety_layer_its_frame_counter() {
    // An arm at rest behind a 14-bit encoder and the tracker: its frames repeat bit for bit
    // (the tracker's velocity settles on a fixed point), which without a counter is the stale-
    // frame check's case; the simulated bus carries the counter, so nothing latches.
    // Without hardware the exact state is the frame: computed torque holds the noise-free arm
    // still bit for bit, and every reading is a fresh frame of the simulated loop.
    let cases = [(Some(Hardware::typical().unwrap()), "q_measured", "qd_estimated"), (None, "q", "qd")];
    for (hardware, q, qd) in cases {
        let typical = hardware.is_some();
        let (out, fault) = held_in_the_layer(hardware, 2.0, None);
        assert_eq!(out.outcome.status, Status::Completed);
        let (qm, qd) = (out.record.column(q).unwrap(), out.record.column(qd).unwrap());
        let frame = |k: usize| (&qm[4 * k..4 * k + 4], &qd[4 * k..4 * k + 4]);
        let (mut run_len, mut longest) = (0usize, 0usize);
        for k in 1..out.outcome.steps {
            run_len = if frame(k) == frame(k - 1) { run_len + 1 } else { 0 };
            longest = longest.max(run_len);
        }
        let limit = exo_core::STALE_FRAME_LIMIT;
        assert!(longest as u32 > limit, "typical {typical}: the frames never repeated ({longest}): no test");
        assert_eq!(fault, None, "typical {typical}: {fault:?}");
    }
    // Lost frames repeat the counter: with every other frame lost, two lost in a row soon
    // latch `stale_reading`.
    let (_, fault) = held_in_the_layer(Some(lossy()), 0.5, None);
    let fault = fault.expect("lost frames are stale");
    assert_eq!(fault.check, exo_core::Check::StaleReading, "{fault:?}");
    assert!(fault.time < 0.05, "{fault:?}");
}

#[test]
fn the_hardware_brake_engages_when_the_layer_asks_and_holds_the_arm() {
    // Lost frames latch `stale_reading` within a few ms; the layer in zero-torque safe mode with
    // `brake` set then asks for the brake. Without brakes the arm falls; with them it is held
    // once the 20 ms engage time has passed.
    let run_it = |brake: Option<exo_core::Brake<f64, 4>>| {
        let mut cfg = exo_core::SafetyConfig::from_model(&arm());
        cfg.safe_mode = exo_core::SafeMode::ZeroTorque;
        cfg.brake = true;
        let hw = match brake {
            Some(b) => lossy().with_brake(b),
            None => lossy(),
        };
        let (out, fault) = held_in_the_layer(Some(hw), 0.5, Some(cfg));
        let fault = fault.expect("lost frames latch");
        let qs = out.record.column("q").unwrap();
        let last = &qs[qs.len() - 4..];
        let moved = (0..4).map(|i| (last[i] - HELD[i]).abs()).fold(0.0, f64::max);
        (fault, moved, qs.to_vec())
    };
    let (fault, falls, _) = run_it(None);
    assert_eq!(fault.check, exo_core::Check::StaleReading);
    let (_, held, braked) = run_it(Some(exo_core::Brake::new(&arm(), 1e-3).unwrap()));
    eprintln!("fault at {:.3} s; moved without brakes {falls:.3} rad, with {held:.4} rad", fault.time);
    assert!(falls > 0.2, "without brakes the arm falls: {falls}");
    assert!(held < 0.05, "the brake holds it within its engage time's fall: {held}");
    // The same brake given before the plant is known (exo-sim's `HardwareConfig`, as Python
    // gives it): its holding torques are the run's effort limits, taken at the start.
    let cfg = exo_sim::hardware::HardwareConfig {
        brake: Some(exo_sim::hardware::BrakeConfig {
            engage_time: exo_core::BRAKE_ENGAGE_TIME,
            holding_torque: None,
        }),
        ..Default::default()
    };
    let from_config = cfg.build::<4>().unwrap().brake.unwrap();
    assert!(from_config.holds_effort_limits());
    let (_, _, late) = run_it(Some(from_config));
    assert_eq!(late, braked, "a brake resolved at the run's start is Brake::new's");
    // A holding torque below gravity slips: the arm falls nearly as far as without brakes.
    let weak = exo_core::Brake::of(exo_core::BRAKE_ENGAGE_TIME, Some(SVector::from_element(0.01))).unwrap();
    let (_, slipped, _) = run_it(Some(weak));
    eprintln!("with 0.01 N·m brakes {slipped:.3} rad");
    assert!(slipped > 0.1, "a brake far below gravity cannot hold: {slipped}");
}
