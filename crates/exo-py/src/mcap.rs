//! `exo._core.McapRecorder`: the Python handle of an exo-mcap recorder (exo-mcap's run-time
//! `any::AnyRecorder`, its joint count the names' length; see crate exo-mcap for the topics and
//! fields; the step fields are exo-sim's `STEP_FIELDS`).

use std::collections::BTreeMap;

use exo_mcap::any::{AnyRecorder, CreateError, LogError};
use exo_sim::{field_index, FieldShape, FIELD_COUNT, STEP_FIELDS};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::arm::PyArmModel;
use crate::convert::{array, describe, finite, values};
use crate::errors::{err, invalid, mismatch, supported_joint_counts, Kind};

/// The names of the step API's fields (`McapRecorder.log` keywords), in exo-sim's order.
pub fn step_field_names() -> Vec<&'static str> {
    STEP_FIELDS.iter().map(|f| f.name).collect()
}

/// exo-sim's step schema for Python: (name, unit, one value per joint, doc) per field.
pub fn step_schema() -> Vec<(&'static str, &'static str, bool, &'static str)> {
    STEP_FIELDS.iter().map(|f| (f.name, f.unit, f.shape == FieldShape::PerJoint, f.doc)).collect()
}

/// A write error of a recording: `exo.RecordingError` (an `OSError`), naming the file and the
/// cause ("no space left on device" for ENOSPC).
pub fn os_err(e: String) -> PyErr {
    err(Kind::Recording, e)
}

/// The options of a recorder set before its first step: encoding, precision, live view, pacing.
pub struct RecorderOptions {
    /// `"protobuf"` (default) or `"json"`.
    pub encoding: exo_mcap::Encoding,
    /// `"float64"` (default) or `"float32"`.
    pub precision: exo_mcap::Precision,
    /// Serve the channels live on 127.0.0.1 at this port (0: any free port).
    pub live: Option<u16>,
    /// The most clients of the live view at once (None: exo-mcap's `DEFAULT_MAX_CLIENTS`, 8).
    #[cfg_attr(not(feature = "live"), allow(dead_code))]
    pub live_clients: Option<usize>,
    /// Pace the steps at real time.
    pub real_time: bool,
}

/// `LIVE_LIMITS`: the live view's limits (exo-mcap's `live` module): `clients` served at once
/// by default, `max_clients` the most `live_clients` may be, `max_client_message` bytes a
/// client may send in one message, `handshake_timeout` and `write_timeout` s. Empty in a build
/// without the live view.
pub fn live_limits(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    let d = pyo3::types::PyDict::new(py);
    #[cfg(feature = "live")]
    {
        use exo_mcap::live;
        d.set_item("clients", live::DEFAULT_MAX_CLIENTS)?;
        d.set_item("max_clients", live::MAX_CLIENTS_LIMIT)?;
        d.set_item("max_client_message", live::MAX_CLIENT_MESSAGE)?;
        d.set_item("handshake_timeout", live::HANDSHAKE_TIMEOUT.as_secs_f64())?;
        d.set_item("write_timeout", live::WRITE_TIMEOUT.as_secs_f64())?;
    }
    Ok(d)
}

/// Applies the options of a new recorder; returns the live view's port, if any.
fn configure(rec: &mut dyn AnyRecorder, o: &RecorderOptions) -> PyResult<Option<u16>> {
    rec.set_encoding(o.encoding).map_err(invalid)?;
    rec.set_precision(o.precision).map_err(invalid)?;
    rec.set_real_time(o.real_time).map_err(invalid)?;
    match o.live {
        None => Ok(None),
        #[cfg(feature = "live")]
        Some(port) => {
            let clients = o.live_clients.unwrap_or(exo_mcap::live::DEFAULT_MAX_CLIENTS);
            // A count out of range is a bad argument; a port that cannot be bound an OS error.
            let server = exo_mcap::live::LiveServer::start_with(port, clients).map_err(|e| {
                if e.starts_with("live_clients") {
                    invalid(e)
                } else {
                    os_err(e)
                }
            })?;
            let port = server.addr().port();
            rec.set_live(server).map_err(invalid)?;
            Ok(Some(port))
        }
        #[cfg(not(feature = "live"))]
        Some(_) => Err(invalid(
            "live: this build of exo has no live view (built without the exo-py feature \"live\")",
        )),
    }
}

/// `exo._core.McapRecorder`: an MCAP file being written (the Python class `exo.McapRecorder`
/// wraps it). `exo._core.simulate(..., record=rec)` streams a run into it and finishes it.
#[pyclass(name = "McapRecorder", module = "exo._core", skip_from_py_object)]
pub struct PyMcapRecorder {
    /// The recorder, `None` once finished (or handed to a run).
    inner: Option<Box<dyn AnyRecorder>>,
    path: String,
    /// The port of the live view, when serving.
    live_port: Option<u16>,
}

impl PyMcapRecorder {
    /// Takes the recorder out for a run of `n` joints; an error naming `arg` when it is
    /// already finished or records another joint count.
    pub fn take(&mut self, arg: &str, n: usize) -> PyResult<Box<dyn AnyRecorder>> {
        let path = &self.path;
        match self.inner.take() {
            None => Err(invalid(format!("{arg}: the recorder of {path} is already closed"))),
            Some(r) if r.joints() != n => {
                self.inner = Some(r);
                Err(invalid(format!(
                    "{arg}: the recorder of {path} records another number of joints than the plant's {n}"
                )))
            }
            Some(r) => Ok(r),
        }
    }
}

/// The values of one `log` call's `fields` (in `STEP_FIELDS` order, None where not given) for
/// `n` joints, each checked naming its field.
fn step_values(fields: &Bound<'_, PyDict>, n: usize) -> PyResult<Vec<Option<Vec<f64>>>> {
    let mut s = vec![None; FIELD_COUNT];
    for (k, v) in fields.iter() {
        let key: String = k.extract().map_err(|_| invalid("log: field names must be strings"))?;
        if v.is_none() {
            continue;
        }
        let (Some(i), Some(f)) = (field_index(&key), exo_sim::field(&key)) else {
            return Err(invalid(format!(
                "log: unknown field {key:?}; expected one of {}",
                step_field_names().join(", ")
            )));
        };
        let value = match f.shape {
            FieldShape::PerJoint => values(f.name, &v, n)?,
            FieldShape::Scalar => {
                let x: f64 = v.extract().map_err(|_| {
                    invalid(format!("{}: expected a finite number, got {}", f.name, describe(&v)))
                })?;
                vec![finite(f.name, x)?]
            }
        };
        if let Some(slot) = s.get_mut(i) {
            *slot = Some(value);
        }
    }
    Ok(s)
}

#[pymethods]
impl PyMcapRecorder {
    /// Creates `path` (truncating it), writes the `exo.run` metadata (a str → str map) and the
    /// attachments `(name, media_type, data)`. `encoding`: `"protobuf"` (default) or `"json"`;
    /// `precision`: `"float64"` (default) or `"float32"` for the per-step values;
    /// `live`: serve the channels over Foxglove's WebSocket protocol on 127.0.0.1 at this port
    /// (0: any free one, see `live_port`) to at most `live_clients` clients at once (None: 8,
    /// else 1 to 64); `real_time`: pace the steps at the wall clock.
    #[new]
    #[pyo3(signature = (path, joint_names, metadata=None, attachments=Vec::new(), encoding="protobuf", precision="float64", live=None, real_time=false, live_clients=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        path: &str,
        joint_names: Vec<String>,
        metadata: Option<BTreeMap<String, String>>,
        attachments: Vec<(String, String, Vec<u8>)>,
        encoding: &str,
        precision: &str,
        live: Option<u16>,
        real_time: bool,
        live_clients: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let live_clients = live_clients
            .filter(|o| !o.is_none())
            .map(|o| crate::convert::count::<usize>("live_clients", o, 1))
            .transpose()?;
        let encoding = exo_mcap::Encoding::parse(encoding).map_err(invalid)?;
        let precision = exo_mcap::Precision::parse(precision).map_err(invalid)?;
        let (n, counts) = (joint_names.len(), supported_joint_counts());
        if !counts.contains(&n) {
            return Err(invalid(format!("joint_names: expected {counts:?} names, got {n}")));
        }
        let mut inner =
            exo_mcap::any::recorder(path, joint_names, metadata, attachments).map_err(|e| match e {
                CreateError::File(e) => {
                    let msg = format!("record: cannot create the MCAP file {e}");
                    // A full disk is a write error; any other failure here is a bad path.
                    if exo_mcap::is_no_space(&e) {
                        os_err(msg)
                    } else {
                        invalid(msg)
                    }
                }
                CreateError::Joints(e) => invalid(format!("joint_names: {e}")),
            })?;
        let options = RecorderOptions { encoding, precision, live, live_clients, real_time };
        let live_port = configure(inner.as_mut(), &options)?;
        Ok(Self { inner: Some(inner), path: path.into(), live_port })
    }

    /// The port of the live view on 127.0.0.1, or None.
    #[getter]
    fn live_port(&self) -> Option<u16> {
        self.live_port
    }

    /// Writes one step at time `t` (s, ≥ the previous step's): `fields` maps names of
    /// `STEP_FIELDS` to (n,) arrays (`weight_norm`: a number); `extra` maps other names to
    /// numbers or 1-D arrays, written on `/exo/extra`.
    #[pyo3(signature = (t, fields, extra=None))]
    fn log(&mut self, t: f64, fields: &Bound<'_, PyDict>, extra: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        let t = finite("t", t)?;
        let rec = self
            .inner
            .as_mut()
            .ok_or_else(|| invalid(format!("log: the recorder of {} is closed", self.path)))?;
        let mut values = Vec::new();
        if let Some(extra) = extra {
            for (k, v) in extra.iter() {
                let name: String = k.extract().map_err(|_| invalid("log: extra names must be strings"))?;
                if name == "t" {
                    return Err(invalid("log: an extra value cannot be called \"t\""));
                }
                if v.is_instance_of::<PyString>() {
                    return Err(invalid(format!(
                        "{name}: expected a number or a 1-D array of numbers, got str"
                    )));
                }
                if let Ok(x) = v.extract::<f64>() {
                    values.push((name.clone(), vec![finite(&name, x)?], true));
                } else {
                    let n = v.len().map_err(|_| {
                        invalid(format!(
                            "{name}: expected a number or a 1-D array of numbers, got {}",
                            describe(&v)
                        ))
                    })?;
                    values.push((name.clone(), array(&name, &v, &[n])?, false));
                }
            }
        }
        rec.check_time(t).map_err(invalid)?;
        let step = step_values(fields, rec.joints())?;
        rec.log(t, &step).map_err(|e| match e {
            LogError::Invalid(m) => invalid(m),
            LogError::Write(m) => os_err(m),
        })?;
        if !values.is_empty() {
            rec.write_extra(t, values).map_err(os_err)?;
        }
        Ok(())
    }

    /// Draws `arm` in Foxglove's 3D panel: `foxglove.FrameTransforms` on `/tf` (100 Hz, from
    /// the logged q) and `foxglove.SceneUpdate` on `/exo/scene`; only before the first step.
    fn set_arm(&mut self, arm: PyRef<'_, PyArmModel>) -> PyResult<()> {
        let path = &self.path;
        let rec =
            self.inner.as_mut().ok_or_else(|| invalid(format!("arm: the recorder of {path} is closed")))?;
        if arm.joints() != rec.joints() {
            return Err(mismatch("arm", "an arm", arm.joints(), rec.joints()));
        }
        rec.set_arm(arm.arm.as_ref(), exo_mcap::DEFAULT_TF_PERIOD).map_err(|e| invalid(format!("arm: {e}")))
    }

    /// Keeps the robot description `text` (a URDF as given) in the recording, on
    /// `/robot_description` at the first step; only before the first step.
    fn set_description(&mut self, text: String) -> PyResult<()> {
        let rec =
            self.inner.as_mut().ok_or_else(|| invalid(format!("the recorder of {} is closed", self.path)))?;
        rec.set_description(text).map_err(|e| invalid(format!("description: {e}")))
    }

    /// Adds entries (str → str) to the `exo.run` metadata record and attachments
    /// `(name, media_type, data)`; only before the first step.
    #[pyo3(signature = (entries, attachments=Vec::new()))]
    fn add_metadata(
        &mut self,
        entries: BTreeMap<String, String>,
        attachments: Vec<(String, String, Vec<u8>)>,
    ) -> PyResult<()> {
        let rec =
            self.inner.as_mut().ok_or_else(|| invalid(format!("the recorder of {} is closed", self.path)))?;
        rec.add_metadata(entries, attachments).map_err(|e| invalid(format!("add_metadata: {e}")))
    }

    /// Writes the final status (`"ok"` by default; e.g. `"error"` with a reason) and finishes
    /// the file. Closing twice does nothing.
    #[pyo3(signature = (status="ok", reason=None))]
    fn close(&mut self, status: &str, reason: Option<&str>) -> PyResult<()> {
        if let Some(mut rec) = self.inner.take() {
            rec.finish((rec.steps() > 0).then_some((status, reason, None))).map_err(os_err)?;
        }
        Ok(())
    }

    /// True once the file is finished.
    #[getter]
    fn closed(&self) -> bool {
        self.inner.as_ref().is_none_or(|r| r.is_finished())
    }

    /// Steps written so far (0 once closed).
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.as_ref().map_or(0, |r| r.steps())
    }

    /// The file's path.
    #[getter]
    fn path(&self) -> &str {
        &self.path
    }
}
