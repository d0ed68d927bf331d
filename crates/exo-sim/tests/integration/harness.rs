//! The run harness: the record schema, run/run_with, batches in input order, custom parts, any N.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    exoskeleton_arm, periodic_reference, Chain, Controller, Disturbance, Hardware, Hold, PaperDisturbance,
    Pid, PidGains, RbfInput, RbfnnDob, RbfnnDobGains, Reference, SVector, SimConfig, State, Status,
    StepResult, Trajectory,
};
use exo_sim::{
    field, run, run_batch, run_with, AnyController, BatchError, BuiltinController, BuiltinReference,
    DisturbanceModel, DisturbanceSource, External, FieldShape, FieldSource, ReferenceSource, RunSpec, Step,
    FIELD_COUNT, STEP_FIELDS,
};
use std::any::Any;
use std::collections::BTreeSet;

fn arm() -> Chain<f64, 4> {
    exoskeleton_arm(1.75, 75.0).unwrap()
}

fn paper(t: f64, s: &State<f64, 4>) -> SVector<f64, 4> {
    PaperDisturbance.torque(t, s)
}

fn rbf() -> BuiltinController<4> {
    let c =
        RbfnnDob::<f64, 4, 4, 128>::with_default_network(arm(), RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    BuiltinController::RbfnnDob(Box::new(c))
}

fn spec(controller: BuiltinController<4>, duration: f64, scale: f64) -> RunSpec<4> {
    let reference = periodic_reference();
    let r0 = reference.sample(0.0);
    RunSpec {
        plant: arm(),
        controller: AnyController::Builtin(controller),
        disturbance: DisturbanceSource::Model(DisturbanceModel::Function(paper)),
        disturbance_scale: scale,
        reference: ReferenceSource::Builtin(BuiltinReference::Periodic(reference)),
        initial: State { q: r0.q, qd: r0.qd },
        config: SimConfig { dt: 1e-3, substeps: 1, speed_bound: 50.0, duration, ..Default::default() },
        hardware: None,
        seed: 0,
    }
}

#[test]
fn schema_names_and_mcap_keys_are_unique_and_documented() {
    let names: BTreeSet<_> = STEP_FIELDS.iter().map(|f| f.name).collect();
    assert_eq!(names.len(), FIELD_COUNT);
    let keys: BTreeSet<_> = STEP_FIELDS.iter().map(|f| (f.group, f.key)).collect();
    assert_eq!(keys.len(), FIELD_COUNT);
    let sources: BTreeSet<_> = STEP_FIELDS.iter().map(|f| format!("{:?}", f.source)).collect();
    assert_eq!(sources.len(), FIELD_COUNT, "each field reads its own signal");
    for f in &STEP_FIELDS {
        assert!(!f.doc.is_empty() && !f.unit.is_empty(), "{} lacks doc or unit", f.name);
        assert_eq!(field(f.name), Some(f));
        assert_eq!(
            f.shape == FieldShape::Scalar,
            matches!(f.source, FieldSource::WeightNorm | FieldSource::Mode)
        );
    }
}

#[test]
fn record_columns_follow_the_schema_and_the_samples() {
    let mut streamed: Vec<Step<4>> = Vec::new();
    // With (ideal) hardware every field of the schema is recorded but the modes' (a controller
    // with modes records those: modes.rs).
    let mut with_hardware = spec(rbf(), 0.05, 1.0);
    with_hardware.hardware = Some(Hardware::ideal());
    let out = run_with(with_hardware, |s| {
        streamed.push(*s);
        true
    })
    .unwrap();
    assert_eq!(out.outcome.status, Status::Completed);
    let steps = out.outcome.steps;
    assert_eq!(steps, 50);
    assert_eq!(out.record.steps(), steps);
    assert_eq!(streamed.len(), steps);
    let modes = |f: &&exo_sim::FieldSpec| matches!(f.source, FieldSource::Mode | FieldSource::Effort);
    for (i, f) in STEP_FIELDS.iter().enumerate().filter(|(_, f)| !modes(f)) {
        let width = if f.shape == FieldShape::PerJoint { 4 } else { 1 };
        let col = out.record.column(f.name).unwrap_or_else(|| panic!("{} missing", f.name));
        assert_eq!(col.len(), steps * width, "{}", f.name);
        for (k, s) in streamed.iter().enumerate() {
            let v = s.values[i].unwrap();
            assert_eq!(&col[k * width..(k + 1) * width], &v.as_slice()[..width], "{} step {k}", f.name);
        }
    }
    // The internals are the controller's own after each step: the last one matches.
    let AnyController::Builtin(c) = &out.controller else { panic!("builtin expected") };
    let last = c.internals().unwrap();
    let z = out.record.column("z").unwrap();
    assert_eq!(&z[(steps - 1) * 4..], last.z.as_slice());
    let wn = out.record.column("weight_norm").unwrap();
    assert_eq!(wn[steps - 1], last.weight_norm);
    assert!(wn[steps - 1] > 0.0, "the weights adapted");
    // e is q − q_d: the sample fields are distinct signals.
    let (q, qr) = (out.record.column("q").unwrap(), out.record.column("q_ref").unwrap());
    assert_ne!(q, qr);
}

#[test]
fn a_controller_without_internals_records_no_internal_columns() {
    let pid = Pid::new(PidGains::paper()).unwrap();
    let out = run(spec(BuiltinController::Pid(pid), 0.02, 1.0)).unwrap();
    assert!(out.record.column("q").is_some());
    for f in STEP_FIELDS.iter().filter(|f| f.source.is_internal()) {
        assert!(out.record.column(f.name).is_none(), "{}", f.name);
    }
    let (_, cols) = out.record.into_columns();
    assert_eq!(cols.len(), STEP_FIELDS.iter().filter(|f| !f.source.is_optional()).count());
}

#[test]
fn batch_results_come_back_in_input_order_and_match_single_runs() {
    let scales = [0.0, 0.5, 1.0, 1.5, 2.0, 0.25];
    let specs: Vec<_> = scales.iter().map(|&k| spec(rbf(), 0.1, k)).collect();
    let outs = run_batch(specs, Some(3)).unwrap();
    assert_eq!(outs.len(), scales.len());
    for (k, out) in scales.iter().zip(outs) {
        let single = run(spec(rbf(), 0.1, *k)).unwrap();
        let out = out.unwrap();
        assert_eq!(out.record, single.record, "scale {k}");
        assert_eq!(out.outcome.final_state, single.outcome.final_state);
    }
}

#[test]
fn a_worker_count_above_the_run_count_starts_only_as_many_threads_as_runs() {
    // A pool starts all its threads up front: a million would exhaust the process.
    let specs: Vec<_> = [0.5, 1.0].iter().map(|&k| spec(rbf(), 0.02, k)).collect();
    let outs = run_batch(specs, Some(1_000_000)).unwrap();
    for (k, out) in [0.5, 1.0].iter().zip(outs) {
        assert_eq!(out.unwrap().record, run(spec(rbf(), 0.02, *k)).unwrap().record);
    }
    assert_eq!(run_batch::<4>(Vec::new(), Some(usize::MAX)).unwrap().len(), 0);
}

#[test]
fn batch_refuses_zero_workers() {
    assert!(matches!(run_batch::<4>(Vec::new(), Some(0)), Err(BatchError::Workers(_))));
    assert_eq!(run_batch::<4>(Vec::new(), None).unwrap().len(), 0);
}

/// A controller defined outside exo-core: gravity compensation on a copy of the plant.
struct Gravity {
    chain: Chain<f64, 2>,
    steps: usize,
}

impl Controller<f64, 2> for Gravity {
    fn reset(&mut self) {
        self.steps = 0;
    }
    fn step(&mut self, _t: f64, s: &State<f64, 2>, _r: &Reference<f64, 2>, _dt: f64) -> StepResult<f64, 2> {
        self.steps += 1;
        Ok(self.chain.gravity(&s.q))
    }
}

impl External for Gravity {
    fn needs_gil(&self) -> bool {
        self.steps == usize::MAX
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

#[test]
fn a_two_joint_arm_with_a_custom_controller_runs_and_the_controller_comes_back() {
    let j = *arm().joints();
    let chain = Chain::new([j[0], j[1]], arm().gravity_vector()).unwrap();
    let q0 = SVector::<f64, 2>::new(0.3, -0.2);
    let spec = RunSpec {
        plant: chain,
        controller: AnyController::Custom(Box::new(Gravity { chain, steps: 7 })),
        disturbance: DisturbanceSource::Model(DisturbanceModel::None),
        disturbance_scale: 1.0,
        reference: ReferenceSource::Builtin(BuiltinReference::Hold(Hold(q0))),
        initial: State { q: q0, qd: SVector::zeros() },
        config: SimConfig { dt: 1e-3, substeps: 1, speed_bound: 50.0, duration: 0.2, ..Default::default() },
        hardware: None,
        seed: 0,
    };
    assert!(!spec.needs_gil());
    let mut out = run(spec).unwrap();
    assert_eq!(out.outcome.steps, 200);
    // Gravity compensation (with friction only) holds the arm where it started.
    assert!((out.outcome.final_state.q - q0).norm() < 1e-6, "{}", out.outcome.final_state.q);
    assert_eq!(out.record.column("q").unwrap().len(), 400);
    assert!(out.record.column("z").is_none());
    let AnyController::Custom(c) = &mut out.controller else { panic!("custom expected") };
    let g = c.as_any_mut().downcast_mut::<Gravity>().unwrap();
    assert_eq!(g.steps, 200, "reset before the run, then one call per step");
}

#[test]
fn a_stopping_callback_ends_the_run_with_what_was_recorded() {
    let mut n = 0;
    let out = run_with(spec(rbf(), 1.0, 1.0), |_| {
        n += 1;
        n < 10
    })
    .unwrap();
    assert_eq!(out.outcome.status, Status::Stopped);
    assert_eq!(out.record.steps(), 10);
    assert_eq!(out.record.column("weight_norm").unwrap().len(), 10);
}
