//! The per-step arrays of a run, one column per field of [`STEP_FIELDS`].

use crate::schema::{FieldShape, Step, FIELD_COUNT, STEP_FIELDS};

/// Per-step arrays of a run: the time and one flat row-major column (steps × width) per field
/// of [`STEP_FIELDS`], width `N` for per-joint fields and 1 for scalars. The controller's
/// internals are present only when it reported them at every step, the hardware fields only in
/// runs with hardware.
#[derive(Debug, Clone, PartialEq)]
pub struct Record<const N: usize> {
    /// Time of each step, s.
    pub t: Vec<f64>,
    columns: [Vec<f64>; FIELD_COUNT],
}

impl<const N: usize> Default for Record<N> {
    fn default() -> Self {
        Self { t: Vec::new(), columns: Default::default() }
    }
}

/// Values per step of a field of `shape` for `N` joints.
pub(crate) fn width<const N: usize>(shape: FieldShape) -> usize {
    width_for(shape, N)
}

/// Values per step of a field of `shape` for `joints` joints.
fn width_for(shape: FieldShape, joints: usize) -> usize {
    match shape {
        FieldShape::PerJoint => joints,
        FieldShape::Scalar => 1,
    }
}

/// The most memory a run's record may take, bytes (4 GiB): the binding refuses a run whose
/// record would need more ([`record_bytes`]) with a `ValidationError` naming duration/dt and
/// the bytes, and [`Record::with_capacity`] never reserves more up front.
pub const MAX_RECORD_BYTES: u64 = 4 << 30;

/// Bytes one recorded step takes with every field (the time and, internals included, every
/// column of [`STEP_FIELDS`]), 8 bytes a value.
pub fn bytes_per_step<const N: usize>() -> u64 {
    bytes_per_step_for(N)
}

/// [`bytes_per_step`] for a joint count known at run time.
pub fn bytes_per_step_for(joints: usize) -> u64 {
    let values: usize = 1 + STEP_FIELDS.iter().map(|f| width_for(f.shape, joints)).sum::<usize>();
    8 * values as u64
}

/// Bytes the record of a run of `steps` steps takes at most, or `None` beyond `u64::MAX`.
pub fn record_bytes<const N: usize>(steps: u64) -> Option<u64> {
    steps.checked_mul(bytes_per_step::<N>())
}

/// Refuses a run of `steps` steps (duration / dt) whose record would take more than
/// [`MAX_RECORD_BYTES`] (every step is kept in memory): the message names duration/dt, the
/// steps and the bytes it would need, before anything is allocated.
pub fn check_record_size<const N: usize>(duration: f64, dt: f64, steps: usize) -> Result<(), String> {
    check_record_size_for(N, duration, dt, steps)
}

/// [`check_record_size`] for a run of `joints` joints (a count known at run time).
pub fn check_record_size_for(joints: usize, duration: f64, dt: f64, steps: usize) -> Result<(), String> {
    let per = bytes_per_step_for(joints);
    let bytes = u64::try_from(steps).ok().and_then(|s| s.checked_mul(per));
    if bytes.is_some_and(|b| b <= MAX_RECORD_BYTES) {
        return Ok(());
    }
    let steps = (duration / dt).round();
    let num = crate::names::number;
    Err(format!(
        "duration: duration / dt = {} s / {} s = {} steps, at {per} bytes a step, would need {} GB of record; expected at most {} GiB = {:.2} GB (exo._core.MAX_RECORD_BYTES): shorten duration or raise dt",
        num(duration),
        num(dt),
        num(steps),
        num(steps * per as f64 / 1e9),
        MAX_RECORD_BYTES >> 30,
        MAX_RECORD_BYTES as f64 / 1e9
    ))
}

/// Refuses a batch whose runs' records (of `steps` steps each, all held until the batch
/// returns) would together take more than [`MAX_RECORD_BYTES`].
pub fn check_batch_record_size<const N: usize>(steps: &[usize]) -> Result<(), String> {
    let runs: Vec<(usize, usize)> = steps.iter().map(|s| (N, *s)).collect();
    check_batch_record_size_for(&runs)
}

/// [`check_batch_record_size`] for runs of any joint counts: `(joints, steps)` per run.
pub fn check_batch_record_size_for(runs: &[(usize, usize)]) -> Result<(), String> {
    let total = runs.iter().try_fold(0u64, |acc, (joints, s)| {
        u64::try_from(*s)
            .ok()
            .and_then(|s| s.checked_mul(bytes_per_step_for(*joints)))
            .and_then(|b| acc.checked_add(b))
    });
    if total.is_some_and(|b| b <= MAX_RECORD_BYTES) {
        return Ok(());
    }
    Err(format!(
        "runs: the {} runs' records together would need {} bytes; expected at most {} GiB (exo._core.MAX_RECORD_BYTES): run the batch in smaller parts",
        runs.len(),
        total.map_or("more than 2**64".to_string(), |b| b.to_string()),
        MAX_RECORD_BYTES >> 30
    ))
}

impl<const N: usize> Record<N> {
    /// An empty record with room for `steps` steps of the always-recorded fields, at most
    /// [`MAX_RECORD_BYTES`] worth of steps (a longer run grows it as it goes).
    pub fn with_capacity(steps: usize) -> Self {
        let bound = usize::try_from(MAX_RECORD_BYTES / bytes_per_step::<N>()).unwrap_or(usize::MAX);
        let steps = steps.min(bound);
        let mut r = Self { t: Vec::with_capacity(steps), columns: Default::default() };
        for (c, f) in r.columns.iter_mut().zip(STEP_FIELDS.iter()) {
            if !f.source.is_optional() {
                *c = Vec::with_capacity(steps * width::<N>(f.shape));
            }
        }
        r
    }

    /// Appends one step (fields it does not have are left out of their column).
    pub fn push(&mut self, step: &Step<N>) {
        self.t.push(step.t);
        for ((c, f), v) in self.columns.iter_mut().zip(STEP_FIELDS.iter()).zip(step.values.iter()) {
            if let Some(v) = v {
                // One copy of the field's values (an `extend` over an iterator checked the
                // capacity per value).
                c.extend_from_slice(v.as_slice().get(..width::<N>(f.shape)).unwrap_or_default());
            }
        }
    }

    /// Number of steps.
    pub fn steps(&self) -> usize {
        self.t.len()
    }

    /// Drops the columns that do not have a value for every step (a controller without
    /// internals, or one that reported them only sometimes), and every internal column of an
    /// empty record.
    pub fn drop_incomplete(&mut self) {
        let steps = self.steps();
        for (c, f) in self.columns.iter_mut().zip(STEP_FIELDS.iter()) {
            if c.len() != steps * width::<N>(f.shape) || (steps == 0 && f.source.is_optional()) {
                *c = Vec::new();
            }
        }
    }

    /// The column of the field called `name`: flat, steps × width; `None` when the field is
    /// unknown or was not recorded.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = crate::schema::field_index(name)?;
        let c = self.columns.get(i)?;
        let f = STEP_FIELDS.get(i)?;
        (c.len() == self.steps() * width::<N>(f.shape) && !(self.steps() == 0 && f.source.is_optional()))
            .then_some(c.as_slice())
    }

    /// Takes every recorded column out, with its field: (field, flat values).
    pub fn into_columns(self) -> (Vec<f64>, Vec<(&'static crate::FieldSpec, Vec<f64>)>) {
        let steps = self.t.len();
        let cols = self
            .columns
            .into_iter()
            .zip(STEP_FIELDS.iter())
            .filter(|(c, f)| {
                c.len() == steps * width::<N>(f.shape) && !(steps == 0 && f.source.is_optional())
            })
            .map(|(c, f)| (f, c))
            .collect();
        (self.t, cols)
    }
}
