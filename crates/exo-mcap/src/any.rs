//! The recorder with its joint count known at run time: exo-mcap's typed [`Recorder`] behind
//! [`AnyRecorder`], the count being the joint names' length ([`recorder`]) and a step's values
//! slices ([`AnyRecorder::log`]); and a run of exo-sim's run-time layer recorded while it runs
//! ([`record_any_run`]). The typed `Recorder<N>` is unchanged: this is its front end for
//! callers that learn the count at run time (the Python binding), with the one `match` on the
//! count in exo-sim's [`exo_sim::any::for_joints`].

use std::any::Any;
use std::collections::BTreeMap;

use exo_core::{Chain, SVector};
use exo_sim::any::{self as sim, AnyError, ForJoints, WithJoints};
use exo_sim::{FieldShape, Step, FIELD_COUNT, STEP_FIELDS};

use crate::run::{record_run, RecordedRun};
use crate::writer::{Encoding, Recorder};
use crate::Precision;

/// Why [`AnyRecorder::log`] refused or could not write a step.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogError {
    /// The step is not valid (its time, a value's length, another layout than the first
    /// step's): what is wrong.
    Invalid(String),
    /// Writing failed (e.g. a full disk): the writer's message.
    Write(String),
}

/// An exo-mcap recorder whose joint count is known at run time (see the typed [`Recorder`]
/// for each method).
pub trait AnyRecorder: Send + Sync {
    /// The joint count (the joint names' length).
    fn joints(&self) -> usize;
    /// [`Recorder::add_metadata`].
    fn add_metadata(
        &mut self,
        entries: BTreeMap<String, String>,
        attachments: Vec<(String, String, Vec<u8>)>,
    ) -> Result<(), String>;
    /// [`Recorder::set_encoding`].
    fn set_encoding(&mut self, encoding: Encoding) -> Result<(), String>;
    /// [`Recorder::set_precision`].
    fn set_precision(&mut self, precision: Precision) -> Result<(), String>;
    /// [`Recorder::set_real_time`].
    fn set_real_time(&mut self, on: bool) -> Result<(), String>;
    /// [`Recorder::set_live`].
    #[cfg(feature = "live")]
    fn set_live(&mut self, server: std::sync::Arc<crate::live::LiveServer>) -> Result<(), String>;
    /// [`Recorder::set_arm`] for `arm`, which must have the recorder's joint count.
    fn set_arm(&mut self, arm: &dyn sim::Arm, period: f64) -> Result<(), String>;
    /// [`Recorder::set_description`].
    fn set_description(&mut self, text: String) -> Result<(), String>;
    /// [`Recorder::steps`].
    fn steps(&self) -> u64;
    /// [`Recorder::is_finished`].
    fn is_finished(&self) -> bool;
    /// [`Recorder::check_time`].
    fn check_time(&self, t: f64) -> Result<(), String>;
    /// Checks and queues the step at `t` s whose values are `values`, in `STEP_FIELDS` order
    /// (None: not recorded; a per-joint field one value per joint, a scalar one value): the
    /// time, the lengths and the layout ("log: …") are checked before anything is queued.
    fn log(&mut self, t: f64, values: &[Option<Vec<f64>>]) -> Result<(), LogError>;
    /// [`Recorder::write_extra`].
    fn write_extra(&mut self, t: f64, values: Vec<(String, Vec<f64>, bool)>) -> Result<(), String>;
    /// [`Recorder::finish`].
    fn finish(&mut self, last: Option<(&str, Option<&str>, Option<f64>)>) -> Result<(), String>;
    /// The typed recorder, as `Any` (a `Recorder<N>`).
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

/// The step at `t` of `values` (see [`AnyRecorder::log`]) for `N` joints.
fn step<const N: usize>(t: f64, values: &[Option<Vec<f64>>]) -> Result<Step<N>, String> {
    let mut s = Step { t, ..Step::default() };
    for ((slot, field), given) in s.values.iter_mut().zip(STEP_FIELDS.iter()).zip(values) {
        let Some(v) = given else { continue };
        *slot = Some(match (field.shape, v.as_slice()) {
            (FieldShape::PerJoint, v) if v.len() == N => SVector::from_column_slice(v),
            (FieldShape::Scalar, [x]) => SVector::from_element(*x),
            (shape, v) => {
                let expected = if shape == FieldShape::PerJoint { N } else { 1 };
                return Err(format!("{}: expected {expected} values, got {}", field.name, v.len()));
            }
        });
    }
    if values.len() > FIELD_COUNT {
        return Err(format!("log: expected at most {FIELD_COUNT} fields, got {}", values.len()));
    }
    Ok(s)
}

impl<const N: usize> AnyRecorder for Recorder<N> {
    fn joints(&self) -> usize {
        N
    }
    fn add_metadata(
        &mut self,
        entries: BTreeMap<String, String>,
        attachments: Vec<(String, String, Vec<u8>)>,
    ) -> Result<(), String> {
        Recorder::add_metadata(self, entries, attachments)
    }
    fn set_encoding(&mut self, encoding: Encoding) -> Result<(), String> {
        Recorder::set_encoding(self, encoding)
    }
    fn set_precision(&mut self, precision: Precision) -> Result<(), String> {
        Recorder::set_precision(self, precision)
    }
    fn set_real_time(&mut self, on: bool) -> Result<(), String> {
        Recorder::set_real_time(self, on)
    }
    #[cfg(feature = "live")]
    fn set_live(&mut self, server: std::sync::Arc<crate::live::LiveServer>) -> Result<(), String> {
        Recorder::set_live(self, server)
    }
    fn set_arm(&mut self, arm: &dyn sim::Arm, period: f64) -> Result<(), String> {
        let chain: &Chain<f64, N> = arm
            .as_any()
            .downcast_ref()
            .ok_or_else(|| format!("expected an arm of {N} joints, got one of {}", arm.joints()))?;
        Recorder::set_arm(self, *chain, period)
    }
    fn set_description(&mut self, text: String) -> Result<(), String> {
        Recorder::set_description(self, text)
    }
    fn steps(&self) -> u64 {
        Recorder::steps(self)
    }
    fn is_finished(&self) -> bool {
        Recorder::is_finished(self)
    }
    fn check_time(&self, t: f64) -> Result<(), String> {
        Recorder::check_time(self, t)
    }
    fn log(&mut self, t: f64, values: &[Option<Vec<f64>>]) -> Result<(), LogError> {
        self.check_time(t).map_err(LogError::Invalid)?;
        let step = step::<N>(t, values).map_err(LogError::Invalid)?;
        self.check_layout(&step).map_err(|e| LogError::Invalid(format!("log: {e}")))?;
        self.write_step(&step).map_err(LogError::Write)
    }
    fn write_extra(&mut self, t: f64, values: Vec<(String, Vec<f64>, bool)>) -> Result<(), String> {
        Recorder::write_extra(self, t, values)
    }
    fn finish(&mut self, last: Option<(&str, Option<&str>, Option<f64>)>) -> Result<(), String> {
        Recorder::finish(self, last)
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

/// Why [`recorder`] could not create a recording.
#[derive(Debug, Clone, PartialEq)]
pub enum CreateError {
    /// The joint names' count is not one this build holds (exo-sim's error).
    Joints(AnyError),
    /// The file could not be created: the writer's message (see [`crate::is_no_space`]).
    File(String),
}

struct Create {
    path: String,
    joint_names: Vec<String>,
    metadata: Option<BTreeMap<String, String>>,
    attachments: Vec<(String, String, Vec<u8>)>,
}

impl ForJoints for Create {
    type Output = Result<Box<dyn AnyRecorder>, String>;
    fn call<const N: usize>(self) -> Self::Output {
        let r = Recorder::<N>::create(&self.path, self.joint_names, self.metadata, self.attachments)?;
        Ok(Box::new(r))
    }
}

/// Creates (truncates) `path` for a recording of `joint_names.len()` joints (see the typed
/// [`Recorder::create`]).
pub fn recorder(
    path: &str,
    joint_names: Vec<String>,
    metadata: Option<BTreeMap<String, String>>,
    attachments: Vec<(String, String, Vec<u8>)>,
) -> Result<Box<dyn AnyRecorder>, CreateError> {
    let joints = joint_names.len();
    let create = Create { path: path.into(), joint_names, metadata, attachments };
    sim::for_joints(joints, create).map_err(CreateError::Joints)?.map_err(CreateError::File)
}

/// What [`record_any_run`] gives back (see the typed [`RecordedRun`]).
pub struct AnyRecordedRun {
    /// The run's output, complete whatever happened to the recording.
    pub output: sim::RunOutput,
    /// Why the recording stopped early or could not be finished, or None.
    pub recording_error: Option<String>,
}

struct Recording<'a> {
    recorder: &'a mut dyn AnyRecorder,
}

impl WithJoints for Recording<'_> {
    type Output = Result<AnyRecordedRun, AnyError>;
    fn run<const N: usize>(self, spec: exo_sim::RunSpec<N>) -> Self::Output {
        let got = self.recorder.joints();
        let typed = self.recorder.as_any_mut().downcast_mut::<Recorder<N>>();
        let typed = typed.ok_or(AnyError::Mismatch { part: "record", expected: N, got })?;
        let RecordedRun { output, recording_error } = record_run(spec, typed)?;
        Ok(AnyRecordedRun { output: output.into(), recording_error })
    }
}

/// Runs `spec` streaming every step into `recorder` and finishes the file, as the typed
/// [`record_run`]: errors on parts (the recorder included) of different joint counts, or when
/// the run cannot start ([`AnyError::Core`]; the file is then finished with status "error").
pub fn record_any_run(
    spec: sim::RunSpec,
    recorder: &mut dyn AnyRecorder,
) -> Result<AnyRecordedRun, AnyError> {
    spec.visit(Recording { recorder })?
}
