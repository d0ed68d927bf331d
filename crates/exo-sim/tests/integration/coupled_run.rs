//! The coupled plant (device alone + human arm + cuffs) in exo-sim's closed loop: the paper's
//! controller on the periodic scenario with a relaxed patient inside the device (issue 32).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    coupled_arm, coupled_state, exoskeleton_arm, human_posture, periodic_reference, Misalignment,
    PassiveJoint, RbfInput, RbfnnDob, RbfnnDobGains, SimConfig, State, Status, Trajectory, Vector3,
};
use exo_sim::{
    run_coupled, AnyController, BuiltinController, BuiltinReference, CoupledRunSpec, DisturbanceModel,
    DisturbanceSource, ReferenceSource,
};

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n.max(1) as f64).sqrt()
}

fn paper_run(misalignment: &Misalignment<f64>, seconds: f64) -> exo_sim::CoupledRunOutput<4, 7, 3> {
    run_coupled(paper_spec(misalignment, seconds)).unwrap()
}

fn paper_spec(misalignment: &Misalignment<f64>, seconds: f64) -> CoupledRunSpec<4, 7, 3> {
    let lumped = exoskeleton_arm(1.75, 75.0).unwrap();
    let plant = coupled_arm(1.75, 75.0, misalignment, 1.0, 1.0).unwrap();
    let ctrl = RbfnnDob::<f64, 4, 4, 128>::with_default_network(lumped, RbfnnDobGains::paper(), RbfInput::Q)
        .unwrap();
    let traj = periodic_reference();
    let start = State::at_rest(traj.sample(0.0).q);
    let patient = PassiveJoint::for_arm(plant.human()).unwrap();
    CoupledRunSpec {
        plant,
        controller: AnyController::Builtin(BuiltinController::RbfnnDob(Box::new(ctrl))),
        patient: DisturbanceSource::Model(DisturbanceModel::Passive(patient)),
        reference: ReferenceSource::Builtin(BuiltinReference::Periodic(traj)),
        initial: coupled_state(&start),
        config: SimConfig::with_duration(seconds),
    }
}

/// A batch of coupled runs on the pool gives each run's own output, bit for bit, in order.
#[test]
fn a_coupled_batch_is_each_run_alone() {
    let cases = [Misalignment::none(), Misalignment::shoulder(Vector3::new(0.0, 0.0, 0.02))];
    let specs = cases.iter().map(|m| paper_spec(m, 0.3)).collect();
    let outs = exo_sim::run_coupled_batch(specs, Some(2)).unwrap();
    assert_eq!(outs.len(), 2);
    for (m, out) in cases.iter().zip(outs) {
        let out = out.unwrap();
        let alone = paper_run(m, 0.3);
        assert_eq!(out.record.steps(), 300);
        for name in ["q", "tau", "disturbance_true"] {
            let a: Vec<u64> = out.record.column(name).unwrap().iter().map(|x| x.to_bits()).collect();
            let b: Vec<u64> = alone.record.column(name).unwrap().iter().map(|x| x.to_bits()).collect();
            assert_eq!(a, b, "{name}");
        }
        assert_eq!(out.coupled, alone.coupled);
    }
    assert!(exo_sim::run_coupled_batch(vec![paper_spec(&cases[0], 0.1)], Some(0)).is_err());
}

#[test]
fn the_paper_controller_moves_the_patient_inside_the_device() {
    for (name, m) in [
        ("aligned", Misalignment::none()),
        ("shoulder +2 cm up", Misalignment::shoulder(Vector3::new(0.0, 0.0, 0.02))),
    ] {
        let out = paper_run(&m, 10.0);
        assert!(matches!(out.outcome.status, Status::Completed), "{name}: {:?}", out.outcome.status);
        let n = out.record.steps();
        assert_eq!(n, 10_000);
        assert_eq!(out.coupled.human_q.len(), n);
        let q = out.record.column("q").unwrap();
        let q_ref = out.record.column("q_ref").unwrap();
        let d_true = out.record.column("disturbance_true").unwrap();
        let d_hat = out.record.column("disturbance_estimate").unwrap();
        // Per device joint: tracking of the device, tracking of the human joint it drives, and
        // how much of the cuffs' torque on the device the observer's Q̂ recovers.
        let human_of = [0usize, 1, 3, 5];
        let mut report = Vec::new();
        for j in 0..4 {
            let dev = rms((0..n).map(|k| q[k * 4 + j] - q_ref[k * 4 + j]));
            let hum = rms((0..n).map(|k| out.coupled.human_q[k][human_of[j]] - q_ref[k * 4 + j]));
            let cuff = rms((0..n).map(|k| d_true[k * 4 + j]));
            let miss = rms((0..n).map(|k| d_true[k * 4 + j] - d_hat[k * 4 + j]));
            report.push((dev, hum, cuff, miss));
        }
        let forces = out.coupled.force_peak_rms();
        let steps = out.coupled.substeps.iter().max().unwrap();
        println!("{name}: per joint (device RMS err rad, human RMS err rad, cuff torque RMS N·m, RMS(d - Q̂) N·m) {report:.4?}; cuff force (peak, RMS) N {forces:.1?}; at most {steps} sub-steps");
        for (j, (_, hum, cuff, _)) in report.iter().enumerate() {
            assert!(*cuff > 0.01, "{name}: the cuffs load joint {j}: {cuff} N·m RMS");
            // Shoulder and elbow follow the therapy; the wrist does not (docs/coupled.md: the
            // controller, tuned on the lumped arm, chatters on the light device wrist that holds
            // the hand through the soft hand cuff).
            if j < 3 {
                assert!(*hum < 0.2, "{name}: the human joint {} follows: {hum} rad RMS", human_of[j]);
            }
        }
        assert!(report[3].1 > 0.1, "{name}: the wrist finding changed: {:?}", report[3]);
        // The humeral rotation, pronation and wrist flexion the device lacks stay small.
        for k in 0..n {
            let implied = human_posture(&exo_core::SVector::<f64, 4>::from_fn(|j, _| q[k * 4 + j]));
            let h = exo_core::SVector::<f64, 7>::from(out.coupled.human_q[k]);
            assert!((h - implied).amax() < 1.0, "{name}: step {k}: human {h} vs device {implied}");
        }
    }
}

/// The paper's patient on the human arm is eqs. (73)–(74) at the human joints the device drives
/// (`HUMAN_OF_DEVICE`, the indices of `human_posture`), zero on the three joints the device lacks.
#[test]
fn the_paper_patient_acts_on_the_human_joints_the_device_drives() {
    use exo_core::{Disturbance, PaperDisturbance};
    let device = State {
        q: exo_core::SVector::<f64, 4>::from([0.3, -0.2, 0.9, 0.1]),
        qd: exo_core::SVector::from([0.5, -0.4, 0.2, -0.7]),
    };
    let human = coupled_state(&device).human;
    for (i, &h) in exo_sim::HUMAN_OF_DEVICE.iter().enumerate() {
        assert_eq!(human.q[h], device.q[i]);
    }
    let mut patient = exo_sim::paper_patient();
    for t in [0.0, 1.3, 7.7] {
        let got = patient.torque(t, &human);
        let want = PaperDisturbance.torque(t, &device);
        assert_eq!(human_posture(&want), got, "t = {t}");
        assert!(want.norm() > 0.1);
    }
}
