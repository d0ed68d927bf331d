//! The first thing a device engineer runs: a URDF in, the paper's controller on the paper's
//! periodic reference for 5 s with the paper's disturbance (eqs. 73–74), an MCAP out — no Python.
//!
//! ```sh
//! cargo run --release -p exo-sim --example record -- ARM.urdf OUT.mcap [DURATION_S]
//! ```
//!
//! The URDF must describe a serial chain of 4 revolute joints (the paper's arm: SR, SP, EP, WY;
//! `exo.ArmModel().to_urdf()` writes one), because the periodic reference and the paper's
//! disturbance are defined for those four joints. Open OUT.mcap in Foxglove, or read it with
//! `exo.read_mcap` or any MCAP reader.

use std::collections::BTreeMap;
use std::process::ExitCode;

use exo_core::{
    periodic_reference, Disturbance, PaperDisturbance, RbfInput, RbfnnDob, RbfnnDobGains, SimConfig, State,
    Trajectory,
};
use exo_mcap::{record_run, Recorder, Scene};
use exo_sim::{
    controller_reason, describe_status, AnyController, BuiltinController, BuiltinReference, DisturbanceModel,
    DisturbanceSource, ReferenceSource, RunSpec, StatusInfo,
};
use exo_urdf::{parse_urdf, ImportOptions};

/// The paper's arm has 4 joints.
const JOINTS: usize = 4;
/// Hidden units of the RBF network (exo's default).
const UNITS: usize = 128;
/// Control period, s (1 kHz, the paper's rate).
const DT: f64 = 1e-3;
/// Default run length, s.
const DURATION: f64 = 5.0;
/// Rate of the 3D arm's transforms in the log, Hz.
const SCENE_RATE: f64 = 100.0;

fn paper_disturbance(t: f64, s: &State<f64, JOINTS>) -> exo_core::SVector<f64, JOINTS> {
    PaperDisturbance.torque(t, s)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(code) => code,
        Err(message) => {
            eprintln!("record: {message}");
            ExitCode::from(2)
        }
    }
}

fn run(args: &[String]) -> Result<ExitCode, String> {
    let (urdf, out, duration) = match args {
        [urdf, out] => (urdf, out, DURATION),
        [urdf, out, d] => {
            let d: f64 =
                d.parse().map_err(|_| format!("DURATION_S: expected a number of seconds, got {d:?}"))?;
            if !(DT..=3600.0).contains(&d) {
                return Err(format!("DURATION_S: expected a duration from {DT} s to 3600 s, got {d}"));
            }
            (urdf, out, d)
        }
        _ => return Err("usage: record ARM.urdf OUT.mcap [DURATION_S]".into()),
    };
    let text = std::fs::read_to_string(urdf).map_err(|e| format!("ARM.urdf: cannot read {urdf:?}: {e}"))?;
    let description = parse_urdf(urdf, &ImportOptions::default()).map_err(|e| e.to_string())?;
    let names = description.names.clone();
    let arm = description.to_chain::<JOINTS>().map_err(|e| {
        format!("{e} (the paper's periodic reference and disturbance are defined for 4 joints)")
    })?;

    let controller = RbfnnDob::<f64, JOINTS, JOINTS, UNITS>::with_default_network(
        arm,
        RbfnnDobGains::paper(),
        RbfInput::Q,
    )
    .map_err(|e| format!("controller: {e:?}"))?;
    let reference = periodic_reference::<f64>();
    let initial = State::at_rest(reference.sample(0.0).q);
    let spec = RunSpec {
        plant: arm,
        controller: AnyController::Builtin(BuiltinController::RbfnnDob(Box::new(controller))),
        disturbance: DisturbanceSource::Model(DisturbanceModel::Function(paper_disturbance)),
        disturbance_scale: 1.0,
        reference: ReferenceSource::Builtin(BuiltinReference::Periodic(reference)),
        initial,
        config: SimConfig { dt: DT, duration, ..SimConfig::default() },
        hardware: None,
        seed: 0,
    };

    let metadata = BTreeMap::from([
        ("controller".to_string(), "rbfnn_dob".to_string()),
        ("gains".to_string(), "paper".to_string()),
        ("reference".to_string(), "periodic".to_string()),
        ("disturbance".to_string(), "paper".to_string()),
        ("dt".to_string(), format!("{DT}")),
        ("duration".to_string(), format!("{duration}")),
        ("source".to_string(), "exo-sim example record".to_string()),
    ]);
    let attachments = vec![("arm.urdf".to_string(), "application/xml".to_string(), text.into_bytes())];
    let mut recorder = Recorder::<JOINTS>::create(out, names.clone(), Some(metadata), attachments)?;
    recorder.set_scene(Scene::new(arm, &names, 1.0 / SCENE_RATE).map_err(|e| format!("scene: {e}"))?)?;

    let recorded = record_run(spec, &mut recorder).map_err(|e| format!("run: {e:?}"))?;
    if let Some(e) = recorded.recording_error {
        return Err(format!("OUT.mcap: {e}"));
    }
    let output = recorded.output;
    let StatusInfo { status, at, .. } = describe_status(&output.outcome.status, controller_reason);
    println!(
        "{out}: {} steps, status {status}{}",
        output.outcome.steps,
        at.map_or(String::new(), |t| format!(" at t = {t} s"))
    );
    Ok(if status == "ok" { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
