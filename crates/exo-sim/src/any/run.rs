//! One run whose joint count is known at run time: [`RunSpec`] checks every part's count once
//! and hands the typed `crate::RunSpec<N>` to [`crate::run`] ([`run`]) or to any generic code
//! ([`RunSpec::visit`]).

use core::any::Any;

use exo_core::{RangeViolation, SimConfig, State};

use super::arm::typed as typed_arm;
use super::{vector, with_joints, AnyError, Arm, Controller, Disturbance, Hardware, Reference};
use crate::controller::AnyController;
use crate::disturbance::DisturbanceSource;
use crate::reference::ReferenceSource;
use crate::run::BatchError;
use crate::schema::FieldSpec;
use crate::status::{controller_reason, describe_status, StatusInfo};

/// Everything one run needs, each part of any joint count (checked by [`RunSpec::joints`]).
pub struct RunSpec {
    /// The simulated arm.
    pub plant: Box<dyn Arm>,
    /// The controller (reset before the run).
    pub controller: Box<dyn Controller>,
    /// The disturbance d (reset before the run).
    pub disturbance: Box<dyn Disturbance>,
    /// Factor on the disturbance (1: as modelled).
    pub disturbance_scale: f64,
    /// The reference.
    pub reference: Box<dyn Reference>,
    /// Initial positions, rad (one per joint).
    pub initial_q: Vec<f64>,
    /// Initial velocities, rad/s (one per joint).
    pub initial_qd: Vec<f64>,
    /// dt, substeps, speed bound, duration.
    pub config: SimConfig<f64>,
    /// The hardware between plant and controller (see `crate::RunSpec::hardware`).
    pub hardware: Option<Box<dyn Hardware>>,
    /// Seed of the hardware's noise streams.
    pub seed: u64,
}

/// Generic code run on the typed spec of the joint count the parts have ([`RunSpec::visit`]).
pub trait WithJoints {
    /// What it gives back.
    type Output;
    /// Runs on the typed spec.
    fn run<const N: usize>(self, spec: crate::RunSpec<N>) -> Self::Output;
}

/// Takes a part back to its typed form (it was made for `N` joints: checked before).
fn typed<T: 'static>(part: Box<dyn Any>, name: &'static str) -> Result<T, AnyError> {
    part.downcast::<T>().map(|b| *b).map_err(|_| AnyError::Foreign { part: name })
}

impl RunSpec {
    /// The plant's joint count, once every part is checked to have it (else an error naming
    /// the first part that does not).
    pub fn joints(&self) -> Result<usize, AnyError> {
        let n = self.plant.joints();
        let parts = [
            ("controller", self.controller.joints()),
            ("disturbance", self.disturbance.joints()),
            ("reference", self.reference.joints()),
            ("initial_q", self.initial_q.len()),
            ("initial_qd", self.initial_qd.len()),
            ("hardware", self.hardware.as_ref().map_or(n, |h| h.joints())),
        ];
        match parts.iter().find(|(_, got)| *got != n) {
            Some((part, got)) => Err(AnyError::Mismatch { part, expected: n, got: *got }),
            None => Ok(n),
        }
    }

    /// True when its controller or disturbance calls back into an interpreter (the run must
    /// keep its lock; such a spec is refused by [`run_batch`]).
    pub fn needs_gil(&self) -> bool {
        self.controller.needs_gil() || self.disturbance.needs_gil()
    }

    /// The typed spec of `N` joints (each part taken back to its type).
    pub fn typed<const N: usize>(self) -> Result<crate::RunSpec<N>, AnyError> {
        let Self {
            plant,
            controller,
            disturbance,
            disturbance_scale,
            reference,
            initial_q,
            initial_qd,
            config,
            hardware,
            seed,
        } = self;
        let initial =
            State { q: vector::<N>("initial_q", &initial_q)?, qd: vector::<N>("initial_qd", &initial_qd)? };
        Ok(crate::RunSpec {
            plant: *typed_arm::<N>(plant.as_ref())?,
            controller: typed::<AnyController<N>>(controller.into_any(), "controller")?,
            disturbance: typed::<DisturbanceSource<N>>(disturbance.into_any(), "disturbance")?,
            disturbance_scale,
            reference: typed::<ReferenceSource<N>>(reference.into_any(), "reference")?,
            initial,
            config,
            hardware: hardware.map(|h| typed(h.into_any(), "hardware")).transpose()?,
            seed,
        })
    }

    /// Checks every part's joint count once ([`Self::joints`]) and calls `v` on the typed spec.
    pub fn visit<V: WithJoints>(self, v: V) -> Result<V::Output, AnyError> {
        with_joints!(self.joints()?, N => Ok(v.run::<N>(self.typed::<N>()?)))
    }
}

/// What [`run`] produced, of any joint count: the typed [`crate::RunOutput`] behind
/// slices.
pub struct RunOutput {
    joints: usize,
    inner: Box<dyn Output>,
}

/// The typed output seen through slices.
trait Output: Send {
    fn steps(&self) -> usize;
    fn status(&self) -> StatusInfo;
    fn final_q(&self) -> Vec<f64>;
    fn column(&self, name: &str) -> Option<&[f64]>;
    fn into_any(self: Box<Self>) -> Box<dyn Any>;
    fn into_parts(self: Box<Self>) -> RunParts;
}

/// A run's output taken apart, of any joint count (e.g. for the binding's result dict).
pub struct RunParts {
    /// The steps run.
    pub steps: usize,
    /// How the run ended ("ok", "diverged", …, with the time and reason).
    pub status: StatusInfo,
    /// The last finite positions, rad.
    pub final_q: Vec<f64>,
    /// The last finite velocities, rad/s.
    pub final_qd: Vec<f64>,
    /// The time of each step, s.
    pub t: Vec<f64>,
    /// Every recorded field of `STEP_FIELDS` with its values, row-major (steps × width).
    pub columns: Vec<(&'static FieldSpec, Vec<f64>)>,
    /// Per joint, in chain order: steps outside its position range, the largest excursion (rad)
    /// and the first time (s).
    pub limit_violations: Vec<RangeViolation<f64>>,
    /// The controller in its final state.
    pub controller: Box<dyn Controller>,
    /// The disturbance in its final state.
    pub disturbance: Box<dyn Disturbance>,
}

impl<const N: usize> Output for crate::RunOutput<N> {
    fn steps(&self) -> usize {
        self.outcome.steps
    }
    fn status(&self) -> StatusInfo {
        describe_status(&self.outcome.status, controller_reason)
    }
    fn final_q(&self) -> Vec<f64> {
        self.outcome.final_state.q.as_slice().to_vec()
    }
    fn column(&self, name: &str) -> Option<&[f64]> {
        self.record.column(name)
    }
    fn into_any(self: Box<Self>) -> Box<dyn Any> {
        self
    }
    fn into_parts(self: Box<Self>) -> RunParts {
        let crate::RunOutput { outcome, record, controller, disturbance } = *self;
        let (t, columns) = record.into_columns();
        RunParts {
            steps: outcome.steps,
            status: describe_status(&outcome.status, controller_reason),
            final_q: outcome.final_state.q.as_slice().to_vec(),
            final_qd: outcome.final_state.qd.as_slice().to_vec(),
            t,
            columns,
            limit_violations: outcome.limit_violations.joints.to_vec(),
            controller: Box::new(controller),
            disturbance: Box::new(disturbance),
        }
    }
}

impl<const N: usize> From<crate::RunOutput<N>> for RunOutput {
    fn from(out: crate::RunOutput<N>) -> Self {
        Self { joints: N, inner: Box::new(out) }
    }
}

impl RunOutput {
    /// The output taken apart ([`RunParts`]).
    pub fn into_parts(self) -> RunParts {
        self.inner.into_parts()
    }
    /// The joint count.
    pub fn joints(&self) -> usize {
        self.joints
    }
    /// The steps run.
    pub fn steps(&self) -> usize {
        self.inner.steps()
    }
    /// How the run ended ("ok", "diverged", …, with the time and reason).
    pub fn status(&self) -> StatusInfo {
        self.inner.status()
    }
    /// The last finite positions, rad.
    pub fn final_q(&self) -> Vec<f64> {
        self.inner.final_q()
    }
    /// A column of the record by its `STEP_FIELDS` name, row-major (steps ×
    /// width), or None for a field not recorded.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.inner.column(name)
    }
    /// The typed output, when it has `N` joints (None for another count).
    pub fn into_typed<const N: usize>(self) -> Option<crate::RunOutput<N>> {
        self.inner.into_any().downcast().ok().map(|b| *b)
    }
}

struct Plain;

impl WithJoints for Plain {
    type Output = Result<RunOutput, AnyError>;
    fn run<const N: usize>(self, spec: crate::RunSpec<N>) -> Self::Output {
        Ok(crate::run(spec)?.into())
    }
}

/// Runs `spec` ([`crate::run`] on its typed form): errors on parts of different joint counts, a
/// count not compiled in, or (as the typed run) an invalid configuration or initial state.
pub fn run(spec: RunSpec) -> Result<RunOutput, AnyError> {
    spec.visit(Plain)?
}

/// Runs every spec of `specs`, of any joint counts, on a rayon pool of `workers` threads (None:
/// one per core; never more than there are specs), as exo-sim's typed [`crate::run_batch`]:
/// each output the one [`run`] gives, in the order of `specs`. A spec that needs an
/// interpreter lock ([`RunSpec::needs_gil`]) is refused up front with its index.
pub fn run_batch(
    specs: Vec<RunSpec>,
    workers: Option<usize>,
) -> Result<Vec<Result<RunOutput, AnyError>>, BatchError> {
    crate::run::on_pool(specs, workers, RunSpec::needs_gil, run)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;
    use crate::any::{self, ControllerSpec, DisturbanceSpec, ReferenceSpec};
    use crate::{AnyController, BuiltinController, BuiltinReference, DisturbanceModel};
    use exo_core::{exoskeleton_arm, periodic_reference, RbfInput, RbfnnDob, RbfnnDobGains, Trajectory};

    fn plant() -> exo_core::Chain<f64, 4> {
        exoskeleton_arm::<f64>(1.75, 75.0).unwrap()
    }

    fn any_spec(duration: f64) -> RunSpec {
        let chain = plant();
        let arm = any::arm(chain.joints(), chain.gravity_vector()).unwrap();
        let reference = any::reference(&ReferenceSpec::Periodic).unwrap();
        let (mut q, mut qd, mut qdd) = (vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]);
        reference.sample(0.0, &mut q, &mut qd, &mut qdd).unwrap();
        RunSpec {
            controller: any::controller(&ControllerSpec::paper_rbfnn_dob(), arm.as_ref()).unwrap(),
            disturbance: any::disturbance(DisturbanceSpec::Paper, arm.as_ref()).unwrap(),
            plant: arm,
            disturbance_scale: 1.0,
            reference,
            initial_q: q,
            initial_qd: vec![0.0; 4],
            config: SimConfig { dt: 1e-3, duration, ..SimConfig::default() },
            hardware: None,
            seed: 0,
        }
    }

    /// The run-time layer runs the typed loop: the same record, bit for bit, as `run::<4>` of the
    /// same parts built by hand.
    #[test]
    fn any_run_is_the_typed_run_bit_for_bit() {
        let chain = plant();
        let reference = periodic_reference::<f64>();
        let c = RbfnnDob::<f64, 4, 4, RBF>::with_default_network(chain, RbfnnDobGains::paper(), RbfInput::Q)
            .unwrap();
        const RBF: usize = crate::any::RBF_UNITS;
        let typed = crate::run(crate::RunSpec {
            plant: chain,
            controller: AnyController::Builtin(BuiltinController::RbfnnDob(Box::new(c))),
            disturbance: DisturbanceSource::Model(DisturbanceModel::paper()),
            disturbance_scale: 1.0,
            reference: ReferenceSource::Builtin(BuiltinReference::Periodic(reference)),
            initial: State::at_rest(reference.sample(0.0).q),
            config: SimConfig { dt: 1e-3, duration: 0.3, ..SimConfig::default() },
            hardware: None,
            seed: 0,
        })
        .unwrap();
        let out = run(any_spec(0.3)).unwrap();
        assert_eq!((out.joints(), out.steps(), out.status().status), (4, 300, "ok"));
        for name in ["q", "qd", "q_ref", "tau", "disturbance_estimate"] {
            let a: Vec<u64> = out.column(name).unwrap().iter().map(|x| x.to_bits()).collect();
            let b: Vec<u64> = typed.record.column(name).unwrap().iter().map(|x| x.to_bits()).collect();
            assert_eq!(a, b, "{name}");
        }
        assert_eq!(out.final_q(), typed.outcome.final_state.q.as_slice());
        assert!(run(any_spec(0.01)).unwrap().into_typed::<3>().is_none());
        assert_eq!(run(any_spec(0.01)).unwrap().into_typed::<4>().unwrap().outcome.steps, 10);
    }

    /// Parts of different joint counts are refused once, before the run, naming the part.
    #[test]
    fn a_part_of_another_joint_count_is_refused_naming_it() {
        let mut spec = any_spec(0.1);
        let one = any::arm(&plant().joints()[..1], plant().gravity_vector()).unwrap();
        spec.controller = any::controller(&ControllerSpec::paper_rbfnn_dob(), one.as_ref()).unwrap();
        let e = run(spec).err().unwrap();
        assert_eq!(e, AnyError::Mismatch { part: "controller", expected: 4, got: 1 });
        assert_eq!(e.to_string(), "controller: expected a part for the plant's 4 joints, got one for 1");

        let mut spec = any_spec(0.1);
        spec.initial_qd = vec![0.0; 3];
        assert_eq!(run(spec).err(), Some(AnyError::Mismatch { part: "initial_qd", expected: 4, got: 3 }));
        // The paper's reference and disturbance are for its 4 joints.
        assert!(any::reference(&ReferenceSpec::Periodic).is_ok());
        assert!(any::disturbance(DisturbanceSpec::Paper, one.as_ref())
            .err()
            .unwrap()
            .to_string()
            .contains("1 joints"));
    }

    /// A count outside 1..=8, or one whose feature is off, is an error naming it (and the feature).
    #[test]
    fn joint_counts_not_held_are_clear_errors() {
        let joints = plant().joints().to_vec();
        let nine: Vec<_> = joints.iter().chain(joints.iter()).chain(&joints[..1]).copied().collect();
        let e = any::arm(&nine, plant().gravity_vector()).err().unwrap();
        assert_eq!(e.to_string(), "joints: expected 1 to 8 revolute joints, got 9");
        assert_eq!(any::arm(&[], plant().gravity_vector()).err(), Some(AnyError::NotCompiled { joints: 0 }));
        let off = AnyError::NotCompiled { joints: 3 }.to_string();
        assert!(off.contains("no 3-joint arm") && off.contains("`joints-3`"), "{off}");
        assert_eq!(compiled_joint_counts_of_this_build(), crate::any::compiled_joint_counts());
    }

    /// The counts the features of this test build turn on.
    fn compiled_joint_counts_of_this_build() -> Vec<usize> {
        (1..=8)
            .filter(|n| {
                any::hardware(
                    &crate::hardware::HardwareConfig::of(&exo_core::Hardware::<f64, 1>::ideal()),
                    *n,
                )
                .is_ok()
            })
            .collect()
    }

    /// Slices of the wrong length are refused by the slice methods, naming the argument.
    #[test]
    fn slices_of_the_wrong_length_are_refused() {
        let chain = plant();
        let arm = any::arm(chain.joints(), chain.gravity_vector()).unwrap();
        let mut tau = [0.0; 4];
        assert_eq!(
            arm.inverse_dynamics(&[0.0; 4], &[0.0; 3], &[0.0; 4], &mut tau).err(),
            Some(AnyError::Length { name: "qd", expected: 4, got: 3 })
        );
        arm.inverse_dynamics(&[0.1; 4], &[0.0; 4], &[0.0; 4], &mut tau).unwrap();
        let g = chain.gravity(&exo_core::SVector::repeat(0.1));
        assert_eq!(tau.to_vec(), g.as_slice().to_vec()); // q̇ = 0: no friction, no Coriolis
        let mut c = any::controller(&ControllerSpec::paper_rbfnn_dob(), arm.as_ref()).unwrap();
        let z = [0.0; 4];
        assert!(c.step(0.0, &z, &z, [&z, &z, &z], 1e-3, &mut tau).is_ok());
        assert_eq!(c.kind(), "rbfnn_dob");
        let mut short = [0.0; 2];
        assert_eq!(
            c.step(0.0, &z, &z, [&z, &z, &z], 1e-3, &mut short).err(),
            Some(AnyError::Length { name: "tau", expected: 4, got: 2 })
        );
        let safe = c.with_safety_layer(arm.as_ref()).unwrap();
        assert_eq!(safe.kind(), "safety_layer");
    }

    /// The slice queries the binding uses are the typed chain's, matrices row-major.
    #[test]
    fn arm_queries_are_the_typed_ones_row_major() {
        let chain = plant();
        let arm = any::arm(chain.joints(), chain.gravity_vector()).unwrap();
        let q = [0.1, -0.4, 0.7, 0.2];
        let qd = [0.3, 0.1, -0.2, 0.5];
        let typed_q = exo_core::SVector::from_column_slice(&q);
        let typed_qd = exo_core::SVector::from_column_slice(&qd);
        let m = arm.mass_matrix(&q).unwrap();
        let tm = chain.mass_matrix(&typed_q);
        let c = arm.coriolis_matrix(&q, &qd).unwrap();
        let tc = chain.coriolis_matrix(&typed_q, &typed_qd);
        for i in 0..4 {
            for j in 0..4 {
                assert_eq!(m[4 * i + j], tm[(i, j)]);
                assert_eq!(c[4 * i + j], tc[(i, j)]);
            }
        }
        let poses = arm.link_poses(&q).unwrap();
        let typed_poses = chain.link_poses(&typed_q);
        assert_eq!(poses.len(), 4 * 12);
        assert_eq!(poses[12 + 3], typed_poses[1].0[(1, 0)]);
        assert_eq!(poses[12 * 3 + 9 + 2], typed_poses[3].1.z);
        assert_eq!(
            arm.with_mass_scale(2.0).unwrap().gravity(&q).unwrap()[1],
            2.0 * chain.gravity(&typed_q)[1]
        );
        assert!(arm.with_mass_scale(-1.0).is_err());
        assert_eq!(arm.gravity(&q[..3]).err(), Some(AnyError::Length { name: "q", expected: 4, got: 3 }));
    }

    /// A safety layer built at run time reports its thresholds as slices, tightens them, and
    /// refuses a loosened one; the wrapped controller comes back out.
    #[test]
    fn the_safety_layer_round_trips_through_thresholds() {
        use crate::any::Threshold;
        let chain = plant();
        let arm = any::arm(chain.joints(), chain.gravity_vector()).unwrap();
        let c = any::controller(&ControllerSpec::paper_rbfnn_dob(), arm.as_ref()).unwrap();
        assert!(
            c.safety().is_none()
                && c.gains().is_some()
                && c.network().unwrap().units == crate::any::RBF_UNITS
        );
        let mut safe = c.safety_layer(arm.as_ref(), &[]).unwrap();
        let config = safe.safety().unwrap().config;
        let (key, limit) = config
            .iter()
            .find_map(|(k, v)| match v {
                Threshold::PerJoint(v) => Some((*k, v.clone())),
                _ => None,
            })
            .unwrap();
        let tighter: Vec<f64> = limit.iter().map(|x| x * 0.5).collect();
        safe.set_thresholds(&[(key.to_string(), Threshold::PerJoint(tighter.clone()))]).unwrap();
        let now = safe.safety().unwrap().config;
        assert!(now.contains(&(key, Threshold::PerJoint(tighter))), "{key}");
        assert!(safe.set_thresholds(&[(key.to_string(), Threshold::PerJoint(limit))]).is_err());
        assert_eq!(safe.wrapped().unwrap().kind(), "rbfnn_dob");
        assert!(safe.safety_layer(arm.as_ref(), &[]).is_err());
    }

    /// A controller and a disturbance through slices (a callback's form): the run is the typed
    /// run of the same parts, bit for bit; a part that needs an interpreter marks the spec and
    /// a batch refuses it with its index.
    #[test]
    fn slice_parts_run_as_the_typed_custom_parts() {
        use crate::any::{SliceController, SliceDisturbance};
        use exo_core::{Error, Reference as Ref, SVector, StepResult};
        /// τ = −2 (q − q_d) − q̇, d = 0.1 sin(t) on every joint.
        #[derive(Clone, Copy)]
        struct Pd(bool);
        impl crate::External for Pd {
            fn needs_gil(&self) -> bool {
                self.0
            }
            fn as_any_mut(&mut self) -> &mut dyn Any {
                self
            }
        }
        impl SliceController for Pd {
            fn reset(&mut self) {}
            fn step(
                &mut self,
                _: f64,
                q: &[f64],
                qd: &[f64],
                r: [&[f64]; 3],
                _: f64,
                tau: &mut [f64],
            ) -> Result<(), Error> {
                for i in 0..tau.len() {
                    tau[i] = -2.0 * (q[i] - r[0][i]) - qd[i];
                }
                Ok(())
            }
        }
        impl SliceDisturbance for Pd {
            fn torque(&mut self, t: f64, _: &[f64], _: &[f64], d: &mut [f64]) {
                d.iter_mut().for_each(|x| *x = 0.1 * t.sin());
            }
        }
        impl exo_core::Controller<f64, 4> for Pd {
            fn reset(&mut self) {}
            fn step(&mut self, _: f64, s: &State<f64, 4>, r: &Ref<f64, 4>, _: f64) -> StepResult<f64, 4> {
                Ok((s.q - r.q) * -2.0 - s.qd)
            }
        }
        impl exo_core::Disturbance<f64, 4> for Pd {
            fn torque(&mut self, t: f64, _: &State<f64, 4>) -> SVector<f64, 4> {
                SVector::repeat(0.1 * t.sin())
            }
        }
        let with_slices = |gil: bool| {
            let mut spec = any_spec(0.2);
            spec.controller = any::custom_controller(Box::new(Pd(gil)), 4).unwrap();
            spec.disturbance = any::custom_disturbance(Box::new(Pd(gil)), 4).unwrap();
            spec
        };
        let typed = any_spec(0.2).typed::<4>().unwrap();
        let typed = crate::run(crate::RunSpec {
            controller: AnyController::Custom(Box::new(Pd(false))),
            disturbance: DisturbanceSource::Custom(Box::new(Pd(false))),
            ..typed
        })
        .unwrap();
        let out = run(with_slices(false)).unwrap().into_parts();
        assert_eq!((out.steps, out.status.status), (200, "ok"));
        for (field, values) in &out.columns {
            let b = typed.record.column(field.name).unwrap();
            assert_eq!(
                values.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                b.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                "{}",
                field.name
            );
        }
        assert_eq!(out.final_qd, typed.outcome.final_state.qd.as_slice());
        assert_eq!(out.controller.kind(), "custom");
        assert!(!with_slices(false).needs_gil() && with_slices(true).needs_gil());
        let refused = run_batch(vec![any_spec(0.01), with_slices(true)], Some(1)).err();
        assert_eq!(refused, Some(BatchError::NeedsGil(1)));
        assert!(any::custom_controller(Box::new(Pd(false)), 9).is_err());
    }

    /// A batch of runs of different joint counts gives each run's own output, in order.
    #[test]
    fn a_batch_of_mixed_joint_counts_is_each_run_bit_for_bit() {
        let one = || {
            let chain = plant();
            let arm = any::arm(&chain.joints()[..1], chain.gravity_vector()).unwrap();
            RunSpec {
                controller: any::controller(&ControllerSpec::paper_rbfnn_dob(), arm.as_ref()).unwrap(),
                disturbance: any::disturbance(DisturbanceSpec::None, arm.as_ref()).unwrap(),
                plant: arm,
                disturbance_scale: 1.0,
                reference: any::reference(&ReferenceSpec::Hold(vec![0.3])).unwrap(),
                initial_q: vec![0.0],
                initial_qd: vec![0.0],
                config: SimConfig { dt: 1e-3, duration: 0.1, ..SimConfig::default() },
                hardware: None,
                seed: 0,
            }
        };
        let outs = run_batch(vec![any_spec(0.1), one(), any_spec(0.05)], Some(2)).unwrap();
        let alone = [run(any_spec(0.1)).unwrap(), run(one()).unwrap(), run(any_spec(0.05)).unwrap()];
        assert_eq!(outs.len(), 3);
        for (b, a) in outs.into_iter().zip(alone) {
            let b = b.unwrap();
            assert_eq!((b.joints(), b.steps()), (a.joints(), a.steps()));
            let bits = |o: &RunOutput| o.column("q").unwrap().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&b), bits(&a));
        }
        assert!(run_batch(vec![], Some(0)).is_err());
    }

    /// Per-step samples through slices are exo-sim's `Samples`, row for row.
    #[test]
    fn samples_are_the_typed_samples() {
        let (q, qd, qdd) = ([0.1, 0.2, 0.3, 0.4], [1.0, 2.0, 3.0, 4.0], [-1.0, -2.0, -3.0, -4.0]);
        let r = any::samples(2, 2, 0.01, [&q, &qd, &qdd]).unwrap();
        let (mut a, mut b, mut c) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        r.sample(0.01, &mut a, &mut b, &mut c).unwrap();
        assert_eq!((a, b, c), ([0.3, 0.4], [3.0, 4.0], [-3.0, -4.0]));
        r.sample(5.0, &mut a, &mut b, &mut c).unwrap(); // the last one holds
        assert_eq!(a, [0.3, 0.4]);
        assert_eq!(
            any::samples(2, 3, 0.01, [&q, &qd, &qdd]).err(),
            Some(AnyError::Length { name: "q", expected: 6, got: 4 })
        );
    }
}
