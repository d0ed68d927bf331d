//! A closed-loop run of exo-sim recorded while it runs ([`record_run`]).

use exo_core::Error;
use exo_sim::{controller_reason, describe_status, run_with, RunOutput, RunSpec, StatusInfo};

use crate::writer::Recorder;

/// What [`record_run`] gives back.
pub struct RecordedRun<const N: usize> {
    /// The run's output, complete whatever happened to the recording.
    pub output: RunOutput<N>,
    /// Why the recording stopped early or could not be finished (e.g. "… no space left on
    /// device"), or None when every step is in the file.
    pub recording_error: Option<String>,
}

/// Runs `spec` (exo-sim's [`run_with`]), streaming every step into `recorder`, and finishes the
/// file with the run's status. Its reason is, first found: the write error that stopped the
/// recording, a failure kept by an external controller or disturbance (e.g. a Python
/// exception), the status's own. A write error (a full disk) stops the recording, not the run.
///
/// Errors only when the run cannot start (an invalid configuration or initial state, before any
/// step); the file is then finished with status `"error"` and that message.
pub fn record_run<const N: usize>(
    spec: RunSpec<N>,
    recorder: &mut Recorder<N>,
) -> Result<RecordedRun<N>, Error> {
    let mut write_error = None;
    let run = run_with(spec, |step| {
        if write_error.is_none() {
            if let Err(e) = recorder.write_step(step) {
                write_error = Some(e);
            }
        }
        true
    });
    let output = match run {
        Ok(output) => output,
        Err(e) => {
            // The run's error is what the caller reports; the file only records it.
            let _ = recorder.finish(Some(("error", Some(&format!("{e}")), None)));
            return Err(e);
        }
    };
    let StatusInfo { status, at, reason } = describe_status(&output.outcome.status, controller_reason);
    let reason = match &write_error {
        Some(e) => Some(format!("recording failed: {e}")),
        None => output.external_failure().or(reason),
    };
    let finished = recorder.finish(Some((status, reason.as_deref(), at)));
    Ok(RecordedRun { output, recording_error: write_error.or(finished.err()) })
}
