//! The coupled plant as a plant option of the closed loop (`docs/coupled.md`, issue 32): the
//! device alone and the subject's arm tied by cuffs ([`exo_core::CoupledPlant`]) under any
//! controller, with the patient's torque on the *human* joints.
//!
//! The controller sees the device's state only. The device's steps are recorded in the usual
//! [`Record`] (every [`crate::STEP_FIELDS`] field; `disturbance_true` is then the torque the cuffs
//! put on the device's joints — what the observer of eqs. (50)–(54) has to estimate); the human
//! arm and the cuffs in a [`CoupledRecord`] beside it. (The per-step schema is per device joint;
//! the human arm's joint count and the cuffs' wrenches have shapes of their own, so they are not
//! `STEP_FIELDS` entries yet.)

use std::cell::Cell;

use exo_core::{
    simulate_coupled, CoupledOutcome, CoupledPlant, CoupledSample, CoupledState, Disturbance, Error,
    PaperDisturbance, SVector, Sample, SimConfig, State, ARM_JOINTS, HUMAN_ARM_JOINTS,
};

use crate::controller::AnyController;
use crate::disturbance::{DisturbanceModel, DisturbanceSource};
use crate::record::Record;
use crate::reference::ReferenceSource;
use crate::run::WithInternals;
use crate::schema::Step;
use exo_core::Controller;

/// The human joint each joint of the default device drives (SR → SH_ABD, SP → SH_FLEX,
/// EP → EL_FLEX, WY → WR_DEV; [`exo_core::human_posture`]): where a per-device-joint quantity
/// (the paper's τ_h, the reference) goes on the human arm.
pub const HUMAN_OF_DEVICE: [usize; ARM_JOINTS] = [0, 1, 3, 5];

/// The paper's patient, τ_h − F_ext of eqs. (73)–(74), acting on the *human* joints of the
/// default pair: each device joint's torque on the human joint it drives ([`HUMAN_OF_DEVICE`],
/// evaluated at those joints' positions and velocities), 0 on humeral rotation, pronation and
/// wrist flexion.
pub fn paper_patient() -> DisturbanceModel<HUMAN_ARM_JOINTS> {
    DisturbanceModel::Function(|t, s| {
        let pick = |v: &SVector<f64, HUMAN_ARM_JOINTS>| {
            SVector::<f64, ARM_JOINTS>::from_fn(|i, _| {
                HUMAN_OF_DEVICE.get(i).and_then(|&h| v.get(h)).copied().unwrap_or(0.0)
            })
        };
        let tau = PaperDisturbance.torque(t, &State { q: pick(&s.q), qd: pick(&s.qd) });
        let mut out = SVector::<f64, HUMAN_ARM_JOINTS>::zeros();
        for (&h, x) in HUMAN_OF_DEVICE.iter().zip(tau.iter()) {
            if let Some(o) = out.get_mut(h) {
                *o = *x;
            }
        }
        out
    })
}

/// Everything one coupled run needs.
pub struct CoupledRunSpec<const ND: usize, const NH: usize, const NC: usize> {
    /// The device, the human arm and the cuffs.
    pub plant: CoupledPlant<f64, ND, NH, NC>,
    /// The controller of the device (reset before the run).
    pub controller: AnyController<ND>,
    /// The patient: a torque on the human joints (reset before the run).
    pub patient: DisturbanceSource<NH>,
    /// The device's reference.
    pub reference: ReferenceSource<ND>,
    /// Initial state of both chains.
    pub initial: CoupledState<f64, ND, NH>,
    /// dt, minimum sub-steps, speed bound (on every joint of both chains), duration.
    pub config: SimConfig<f64>,
}

impl<const ND: usize, const NH: usize, const NC: usize> CoupledRunSpec<ND, NH, NC> {
    /// True when its controller or patient calls back into an interpreter (such a spec is
    /// refused by [`run_coupled_batch`]).
    pub fn needs_gil(&self) -> bool {
        matches!(self.controller, AnyController::Custom(_))
            || matches!(self.patient, DisturbanceSource::Custom(_))
    }
}

/// The human arm and the cuffs per step: one row per recorded step, as the device's [`Record`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CoupledRecord<const NH: usize, const NC: usize> {
    /// Time, s.
    pub t: Vec<f64>,
    /// Human joint positions, rad.
    pub human_q: Vec<[f64; NH]>,
    /// Human joint velocities, rad/s.
    pub human_qd: Vec<[f64; NH]>,
    /// The patient's torque on the human joints, N·m.
    pub patient_torque: Vec<[f64; NH]>,
    /// Each cuff's force on the human (base frame), N.
    pub cuff_force: Vec<[[f64; 3]; NC]>,
    /// Each cuff's torque on the human (base frame), N·m.
    pub cuff_torque: Vec<[[f64; 3]; NC]>,
    /// Each cuff's translational deflection p_H − p_D (base frame), m.
    pub cuff_deflection: Vec<[[f64; 3]; NC]>,
    /// RK4 sub-steps of each control period.
    pub substeps: Vec<usize>,
}

impl<const NH: usize, const NC: usize> CoupledRecord<NH, NC> {
    fn push<const ND: usize>(&mut self, s: &CoupledSample<f64, ND, NH, NC>) {
        let v3 = |v: &exo_core::Vector3<f64>| [v.x, v.y, v.z];
        self.t.push(s.t);
        self.human_q.push(s.state.human.q.into());
        self.human_qd.push(s.state.human.qd.into());
        self.patient_torque.push(s.patient_torque.into());
        self.cuff_force.push(s.wrenches.map(|w| v3(&w.force)));
        self.cuff_torque.push(s.wrenches.map(|w| v3(&w.torque)));
        self.cuff_deflection.push(s.wrenches.map(|w| v3(&w.deflection)));
        self.substeps.push(s.substeps);
    }

    /// Per cuff, the largest and the RMS force magnitude over the run, N.
    pub fn force_peak_rms(&self) -> [(f64, f64); NC] {
        let mut out = [(0.0f64, 0.0f64); NC];
        for row in &self.cuff_force {
            for (o, f) in out.iter_mut().zip(row.iter()) {
                let n = f.iter().map(|x| x * x).sum::<f64>();
                o.0 = o.0.max(n.sqrt());
                o.1 += n;
            }
        }
        let steps = self.cuff_force.len().max(1) as f64;
        out.map(|(peak, sum)| (peak, (sum / steps).sqrt()))
    }
}

/// What a coupled run produced.
pub struct CoupledRunOutput<const ND: usize, const NH: usize, const NC: usize> {
    /// Status, steps, final state of both chains.
    pub outcome: CoupledOutcome<f64, ND, NH>,
    /// The device's per-step arrays (every `STEP_FIELDS` field).
    pub record: Record<ND>,
    /// The human arm and the cuffs per step.
    pub coupled: CoupledRecord<NH, NC>,
    /// The controller after the run.
    pub controller: AnyController<ND>,
    /// The patient after the run.
    pub patient: DisturbanceSource<NH>,
}

/// Runs every spec of `specs` ([`run_coupled`]) on the rayon pool of the batch APIs
/// (`crate::run::on_pool`: `workers` threads, None one per core, never more than there are
/// specs), each output the one [`run_coupled`] gives, in the order of `specs`. A spec that needs
/// an interpreter lock ([`CoupledRunSpec::needs_gil`]) is refused up front with its index.
pub fn run_coupled_batch<const ND: usize, const NH: usize, const NC: usize>(
    specs: Vec<CoupledRunSpec<ND, NH, NC>>,
    workers: Option<usize>,
) -> Result<Vec<Result<CoupledRunOutput<ND, NH, NC>, Error>>, crate::run::BatchError> {
    crate::run::on_pool(specs, workers, CoupledRunSpec::needs_gil, run_coupled)
}

/// Runs `spec` (see the module docs): resets its controller and patient, runs the closed loop on
/// the coupled plant and records every step. Errors only on an invalid configuration or initial
/// state (before any step).
pub fn run_coupled<const ND: usize, const NH: usize, const NC: usize>(
    spec: CoupledRunSpec<ND, NH, NC>,
) -> Result<CoupledRunOutput<ND, NH, NC>, Error> {
    let CoupledRunSpec { plant, mut controller, mut patient, reference, initial, config } = spec;
    let mut record = Record::with_capacity(config.steps());
    let mut coupled = CoupledRecord::default();
    let last = Cell::new(None);
    // The mode and effort estimate of a controller with modes (the record's `mode` and
    // `effort` columns), as `crate::run` records them.
    let modal = Cell::new(None);
    let mut ctrl = WithInternals::new(&mut controller, &last).with_modes(&modal);
    ctrl.reset();
    patient.reset();
    let outcome = simulate_coupled(&plant, &mut ctrl, &mut patient, &reference, initial, &config, |s| {
        let device = Sample {
            t: s.t,
            q: s.state.device.q,
            qd: s.state.device.qd,
            reference: s.reference,
            torque: s.torque,
            raw_torque: s.raw_torque,
            disturbance: s.cuff_torque_device,
        };
        record.push(&Step::from_sample(&device, last.get().as_ref()).with_modes(modal.get()));
        coupled.push(s);
        true
    })?;
    record.drop_incomplete();
    Ok(CoupledRunOutput { outcome, record, coupled, controller, patient })
}
