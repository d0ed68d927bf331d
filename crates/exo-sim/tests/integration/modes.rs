//! The rehabilitation modes in an exo-sim run (`exo_core::ModalController` as a built-in
//! RBFNN-DOB): Tracking records the paper's controller bit for bit, the other modes run and
//! report their mode and the patient-effort estimate, the plain RBFNN-DOB refuses modes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    exoskeleton_arm, periodic_reference, Chain, Error, Hold, ModalController, Mode, PaperDisturbance,
    RbfInput, RbfnnDob, RbfnnDobGains, SVector, Setting, SimConfig, State, Trajectory,
};
use exo_sim::{
    run, AnyController, BuiltinController, BuiltinReference, DisturbanceModel, DisturbanceSource,
    ReferenceSource, RunSpec,
};

fn arm() -> Chain<f64, 4> {
    exoskeleton_arm(1.75, 75.0).unwrap()
}

fn plain() -> RbfnnDob<f64, 4, 4, 128> {
    RbfnnDob::with_default_network(arm(), RbfnnDobGains::paper(), RbfInput::Q).unwrap()
}

fn periodic(controller: BuiltinController<4>) -> RunSpec<4> {
    let reference = periodic_reference();
    let r0 = reference.sample(0.0);
    RunSpec {
        plant: arm(),
        controller: AnyController::Builtin(controller),
        disturbance: DisturbanceSource::Model(DisturbanceModel::Function(|t, s| {
            exo_core::Disturbance::torque(&mut PaperDisturbance, t, s)
        })),
        disturbance_scale: 1.0,
        reference: ReferenceSource::Builtin(BuiltinReference::Periodic(reference)),
        initial: State { q: r0.q, qd: r0.qd },
        config: SimConfig { duration: 1.0, ..Default::default() },
        hardware: None,
        seed: 0,
    }
}

#[test]
fn tracking_mode_records_the_papers_controller_bit_for_bit() {
    let a = run(periodic(BuiltinController::RbfnnDob(Box::new(plain())))).unwrap();
    let modal = ModalController::new(plain(), exo_core::device_arm(1.75, 75.0).unwrap());
    let b = run(periodic(BuiltinController::RbfnnDob(Box::new(modal)))).unwrap();
    assert_eq!(a.outcome.steps, 1000);
    assert_eq!(a.record.column("tau_raw").unwrap(), b.record.column("tau_raw").unwrap());
    assert_eq!(a.record.column("q").unwrap(), b.record.column("q").unwrap());
}

#[test]
fn a_run_records_the_mode_and_the_effort_estimate_of_a_controller_with_modes() {
    let plain_out = run(periodic(BuiltinController::RbfnnDob(Box::new(plain())))).unwrap();
    assert!(plain_out.record.column("mode").is_none() && plain_out.record.column("effort").is_none());
    // Tracking (mode 0) with the paper's disturbance: the periodic run completes.
    let modal = ModalController::new(plain(), exo_core::device_arm(1.75, 75.0).unwrap());
    let out = run(periodic(BuiltinController::RbfnnDob(Box::new(modal)))).unwrap();
    let mode = out.record.column("mode").unwrap();
    let steps = out.outcome.steps;
    assert_eq!(steps, 1000, "{:?}", out.outcome.status);
    assert_eq!(mode.len(), steps);
    assert!(mode.iter().all(|m| *m == 0.0), "tracking is mode 0");
    let effort = out.record.column("effort").unwrap();
    assert_eq!(effort.len(), 4 * steps);
    let AnyController::Builtin(c) = &out.controller else { panic!("builtin") };
    let last = c.adaptive().unwrap().effort().unwrap();
    assert_eq!(&effort[4 * steps - 4..], last.as_slice());
    assert!(effort.iter().any(|e| *e != 0.0), "the paper's disturbance is seen");
}

#[test]
fn a_weight_supporting_transparent_mode_holds_the_arm_in_a_run() {
    // With the whole arm as the "device", Transparent is full weight support: at rest and with
    // no patient the arm stays where it is (friction and gravity compensated, no feedback).
    let q0 = SVector::<f64, 4>::new(0.4, 0.6, 1.0, 0.0);
    let mut modal = ModalController::new(plain(), arm());
    modal.set_mode(Mode::transparent()).unwrap();
    let mut ctrl = BuiltinController::RbfnnDob(Box::new(modal));
    assert_eq!(ctrl.adaptive().unwrap().mode(), Some(Mode::transparent()));
    ctrl.adaptive_mut().unwrap().set_mode(Mode::transparent()).unwrap();
    let spec = RunSpec {
        plant: arm(),
        controller: AnyController::Builtin(ctrl),
        disturbance: DisturbanceSource::Model(DisturbanceModel::None),
        disturbance_scale: 1.0,
        reference: ReferenceSource::Builtin(BuiltinReference::Hold(Hold(q0 + SVector::repeat(0.2)))),
        initial: State::at_rest(q0),
        config: SimConfig { duration: 0.5, ..Default::default() },
        hardware: None,
        seed: 0,
    };
    let out = run(spec).unwrap();
    assert_eq!(out.outcome.steps, 500);
    // The reference is 0.2 rad away: a tracker would move; Transparent does not.
    assert!((out.outcome.final_state.q - q0).amax() < 1e-3, "{}", out.outcome.final_state.q);
    let AnyController::Builtin(c) = out.controller else { panic!("builtin") };
    let effort = c.adaptive().unwrap().effort().unwrap();
    // No patient: the effort estimate is small (the observer sees only the model's error).
    assert!(effort.amax() < 0.5, "{effort}");
}

#[test]
fn the_plain_rbfnn_dob_refuses_modes_naming_the_setting() {
    let mut ctrl = BuiltinController::RbfnnDob(Box::new(plain()));
    let adaptive = ctrl.adaptive_mut().unwrap();
    assert_eq!(adaptive.mode(), None);
    assert_eq!(adaptive.set_mode(Mode::Tracking), Ok(()));
    assert_eq!(adaptive.set_mode(Mode::transparent()), Err(Error::InvalidSetting { setting: Setting::Mode }));
}
