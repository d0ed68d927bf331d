//! Runs with hardware: `RunSpec::hardware` and `RunSpec::seed`, the hardware fields of the record.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    exoskeleton_arm, periodic_reference, Actuator, Chain, Disturbance, Encoder, Estimator, Hardware,
    PaperDisturbance, RbfInput, RbfnnDob, RbfnnDobGains, SVector, SimConfig, State, Status, Trajectory,
};
use exo_sim::{
    run, run_batch, AnyController, BuiltinController, BuiltinReference, DisturbanceModel, DisturbanceSource,
    ReferenceSource, RunSpec, STEP_FIELDS,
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
