//! Recording runs to MCAP (<https://mcap.dev>) for Foxglove: one channel per topic, protobuf
//! by default ([`Encoding::Protobuf`], schemas built from the step table, see [`crate::proto`])
//! or JSON ([`Encoding::Json`]), fields keyed by joint name in both (a Plot path reads
//! `/exo/joint_state.q.SR`); `/exo/status` and `/exo/extra` are JSON always (rare messages of
//! free-form content). zstd chunks closed and flushed
//! at least every 100 ms of logged time ([`FLUSH_PERIOD_NS`]), and the header, metadata and
//! channels flushed with the first step, so a killed process leaves a file whose completed chunks
//! (and the complete messages of its unfinished one) read back.
//!
//! Topics and fields (every per-step message also carries `t`, s):
//!
//! | topic | fields |
//! |---|---|
//! | `/exo/joint_state` | `q` rad, `qd` rad/s |
//! | `/exo/reference` | `q` rad, `qd` rad/s, `qdd` rad/s² (q_d, q̇_d, q̈_d) |
//! | `/exo/torque` | `applied` (saturated) and `raw` (controller output), N·m |
//! | `/exo/observer` | `estimate` Q̂ (eq. (54)) and `true` τ_h − F_ext, N·m |
//! | `/exo/rbf` | `weight_norm` ‖ω̂‖_F and `output` ω̂ᵀΦ (eq. (58)), N·m |
//! | `/exo/tracking` | `e` = q − q_d (eq. (14)) rad, `z` = Λe + ė (eq. (15)) rad/s |
//! | `/exo/status` | `status`, `reason`, `diverged_at`, `saturated` joints, `steps`: first step, on change, end |
//! | `/exo/extra` | any other named scalars and arrays of the step API |
//!
//! The per-step topics and their fields come from exo-sim's [`exo_sim::STEP_FIELDS`] (its `group`
//! and `key`), plus the tracking error `e`, derived from q and q_d.
//!
//! log_time = publish_time = epoch + t, in ns since the Unix epoch: the epoch is the wall clock
//! when the file is created (so Foxglove shows when the run happened), or the one given to
//! [`McapFile::set_epoch_ns`] (0 for times from the start of the run). The `exo.run` metadata
//! entry `epoch_ns` records it; `t` in every message stays the run's own time, s. The sequence
//! number of a per-step message is its step index.
//! JSON numbers are written in the shortest form that parses back to the same f64 (ryu);
//! protobuf doubles are the f64 bits. With [`Precision::Float32`] ([`McapFile::set_precision`])
//! every per-step value but `t` is rounded to f32: a protobuf `float`, a JSON number in the
//! shortest form of the f32; the metadata entry `precision` says which.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::sync::mpsc::{sync_channel, SyncSender};
use std::thread::JoinHandle;

use ::mcap::records::MessageHeader;
use ::mcap::{Attachment, Compression, WriteOptions, Writer};
use exo_core::SVector;
use exo_sim::{FieldShape, FieldSource, Step, FIELD_COUNT, STEP_FIELDS};

use foxglove::schemas::{FrameTransforms, JointStates, SceneUpdate};

use crate::precision::Precision;
use crate::scene::{
    Scene, DESCRIPTION_SCHEMA, DESCRIPTION_SCHEMA_NAME, DESCRIPTION_TOPIC, FRAME_TRANSFORMS_SCHEMA,
    JOINT_STATES_SCHEMA, JOINT_STATES_TOPIC, SCENE_PERIOD, SCENE_TOPIC, SCENE_UPDATE_SCHEMA, TF_TOPIC,
};

/// Chunks are closed (and the file flushed to the OS) at least this often in simulated (or
/// logged) time, ns: a killed process loses at most this much of its run, plus the steps queued
/// for the writer thread (at most [`QUEUE`]).
pub const FLUSH_PERIOD_NS: u64 = 100_000_000;
/// Safety cap on a chunk's uncompressed size (a very fast external loop), bytes.
const MAX_CHUNK_BYTES: u64 = 8 << 20;

/// How the per-step messages and the scene are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// Protobuf: exo's messages from [`crate::proto`], Foxglove's well-known schemas for `/tf`
    /// and `/exo/scene` (the default: about a fifth of the CPU and bytes of JSON).
    #[default]
    Protobuf,
    /// JSON with JSON schemas (readable with any tool; larger and slower).
    Json,
}

impl Encoding {
    /// Every encoding, the default first.
    pub const ALL: [Self; 2] = [Self::Protobuf, Self::Json];

    /// The encoding called `name` (`"protobuf"` or `"json"`); the error names the argument.
    pub fn parse(name: &str) -> Result<Self, String> {
        crate::choice::parse_choice("encoding", name, &Self::ALL, Self::name)
    }

    /// Its name (`"protobuf"`, `"json"`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Protobuf => "protobuf",
            Self::Json => "json",
        }
    }
}

/// The error of a step that records other quantities than the first step did.
fn layout_mismatch(expected: &[bool; FIELD_COUNT], got: &[bool; FIELD_COUNT]) -> String {
    let names = |l: &[bool; FIELD_COUNT]| -> String {
        STEP_FIELDS.iter().zip(l).filter(|(_, b)| **b).map(|(f, _)| f.name).collect::<Vec<_>>().join(", ")
    };
    format!(
        "every step must record the same quantities as the first: expected {}, got {}",
        names(expected),
        names(got)
    )
}

/// Checks that a step at `t` may follow the last one written, at `last_t` (−∞ before the
/// first): a finite time, ≥ 0 and ≥ `last_t` (equal times are allowed). Log times then never
/// go back, which readers and Foxglove's timeline assume.
fn check_time(t: f64, last_t: f64) -> Result<(), String> {
    if !t.is_finite() {
        return Err(format!("t: expected a finite time in s, got {t}"));
    }
    if t < 0.0 || t < last_t {
        return Err(format!(
            "t: expected a time >= 0 s and >= the previous step's {} s, got {t}",
            if last_t.is_finite() { last_t } else { 0.0 }
        ));
    }
    Ok(())
}

/// A per-step topic: `/exo/<group>` of the fields of [`STEP_FIELDS`] in that group.
pub struct Topic {
    /// The group of [`exo_sim::FieldSpec`] it publishes.
    pub group: &'static str,
    /// Topic name.
    pub name: &'static str,
    /// JSON schema name.
    pub schema: &'static str,
    /// JSON schema title.
    pub title: &'static str,
}

/// Every per-step topic (its fields: the [`STEP_FIELDS`] of its group; `/exo/tracking` also
/// carries the derived `e`).
pub const TOPICS: [Topic; 8] = [
    Topic {
        group: "joint_state",
        name: "/exo/joint_state",
        schema: "exo.JointState",
        title: "Joint state of the plant (true)",
    },
    Topic {
        group: "reference",
        name: "/exo/reference",
        schema: "exo.Reference",
        title: "Reference trajectory",
    },
    Topic { group: "torque", name: "/exo/torque", schema: "exo.Torque", title: "Actuator torque" },
    Topic { group: "observer", name: "/exo/observer", schema: "exo.Observer", title: "Disturbance observer" },
    Topic { group: "rbf", name: "/exo/rbf", schema: "exo.Rbf", title: "RBF network" },
    Topic { group: "tracking", name: "/exo/tracking", schema: "exo.Tracking", title: "Tracking error" },
    Topic {
        group: "hardware",
        name: "/exo/hardware",
        schema: "exo.Hardware",
        title: "What the hardware made of the loop: encoder reading, velocity estimate, commanded torque",
    },
    Topic {
        group: "modes",
        name: "/exo/modes",
        schema: "exo.Modes",
        title: "Rehabilitation mode and patient-effort estimate (a controller with modes)",
    },
];

/// The topic of a field group.
pub fn topic_of(group: &str) -> Option<&'static Topic> {
    TOPICS.iter().find(|t| t.group == group)
}

/// The derived field of `/exo/tracking`: e = q − q_d (eq. (14)).
const E_KEY: &str = "e";
const E_DOC: &str = "tracking error e = q − q_d (eq. 14), rad";
const E_TOPIC: &str = "tracking";

/// A field's description in the JSON schema: "doc, unit" (the unit-less weight norm alone).
fn field_doc(f: &exo_sim::FieldSpec) -> String {
    match f.shape {
        FieldShape::Scalar => f.doc.to_string(),
        FieldShape::PerJoint => format!("{}, {}", f.doc, f.unit),
    }
}

/// What one message field writes: a step field (by index) or the derived e.
#[derive(Clone, Copy)]
enum Slot {
    Field(usize),
    TrackingError,
}

/// The shape of what a slot writes.
fn slot_shape(slot: Slot) -> FieldShape {
    match slot {
        Slot::TrackingError => FieldShape::PerJoint,
        Slot::Field(i) => STEP_FIELDS.get(i).map_or(FieldShape::PerJoint, |f| f.shape),
    }
}

/// A channel's schema (encoding and data) and message encoding.
struct ChannelSchema {
    encoding: &'static str,
    data: Vec<u8>,
    message_encoding: &'static str,
}

impl ChannelSchema {
    fn json(schema: &str) -> Self {
        Self { encoding: "jsonschema", data: schema.as_bytes().to_vec(), message_encoding: "json" }
    }
    fn protobuf(descriptor: Vec<u8>) -> Self {
        Self { encoding: "protobuf", data: descriptor, message_encoding: "protobuf" }
    }
    /// The schema of one of Foxglove's well-known messages, from the SDK.
    fn foxglove<T: foxglove::Encode>() -> Self {
        Self::protobuf(T::get_schema().map(|s| s.data.into_owned()).unwrap_or_default())
    }
}

fn e_of<const N: usize>(s: &Step<N>) -> Option<SVector<f64, N>> {
    Some(s.get(FieldSource::Position)? - s.get(FieldSource::ReferencePosition)?)
}

/// Topic of the status messages.
pub const STATUS_TOPIC: &str = "/exo/status";
/// Topic of the step API's extra values.
pub const EXTRA_TOPIC: &str = "/exo/extra";
/// Name of the metadata record holding the run's configuration.
pub const METADATA_NAME: &str = "exo.run";
/// The `format` entry of the metadata: this layout of topics and fields, version 1.
pub const FORMAT: &str = "exo-mcap/1";

fn push_json_str(buf: &mut Vec<u8>, s: &str) {
    buf.push(b'"');
    for c in s.chars() {
        match c {
            '"' => buf.extend_from_slice(b"\\\""),
            '\\' => buf.extend_from_slice(b"\\\\"),
            c if (c as u32) < 0x20 => buf.extend_from_slice(format!("\\u{:04x}", c as u32).as_bytes()),
            c => {
                let mut tmp = [0u8; 4];
                buf.extend_from_slice(c.encode_utf8(&mut tmp).as_bytes());
            }
        }
    }
    buf.push(b'"');
}

fn json_str(s: &str) -> String {
    let mut b = Vec::new();
    push_json_str(&mut b, s);
    String::from_utf8(b).unwrap_or_default()
}

fn push_f64(buf: &mut Vec<u8>, fmt: &mut ryu::Buffer, x: f64) {
    push_number(buf, fmt, x, x.is_finite());
}

/// A JSON number in the shortest form that parses back to `x` (f64 or f32), or `null`.
fn push_number<F: ryu::Float>(buf: &mut Vec<u8>, fmt: &mut ryu::Buffer, x: F, finite: bool) {
    if finite {
        buf.extend_from_slice(fmt.format_finite(x).as_bytes());
    } else {
        buf.extend_from_slice(b"null");
    }
}

/// A per-step value at `precision`: as [`push_f64`], or the shortest form of the f32.
fn push_value(buf: &mut Vec<u8>, fmt: &mut ryu::Buffer, x: f64, precision: Precision) {
    match precision {
        Precision::Float64 => push_f64(buf, fmt, x),
        Precision::Float32 => {
            let x = x as f32;
            push_number(buf, fmt, x, x.is_finite());
        }
    }
}

fn joints_schema(names: &[String], doc: &str) -> String {
    let props: Vec<String> =
        names.iter().map(|n| format!("{}:{{\"type\":\"number\"}}", json_str(n))).collect();
    let req: Vec<String> = names.iter().map(|n| json_str(n)).collect();
    format!(
        "{{\"type\":\"object\",\"description\":{},\"properties\":{{{}}},\"required\":[{}],\"additionalProperties\":false}}",
        json_str(doc),
        props.join(","),
        req.join(",")
    )
}

fn object_schema(title: &str, props: &[(String, String)]) -> String {
    let p: Vec<String> = props.iter().map(|(k, v)| format!("{}:{v}", json_str(k))).collect();
    let r: Vec<String> = props.iter().map(|(k, _)| json_str(k)).collect();
    format!(
        "{{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"title\":{},\"type\":\"object\",\"properties\":{{{}}},\"required\":[{}],\"additionalProperties\":false}}",
        json_str(title),
        p.join(","),
        r.join(",")
    )
}

const T_SCHEMA: &str = "{\"type\":\"number\",\"description\":\"time since the start of the run, s\"}";

struct Channel {
    id: u16,
    /// The fields this channel writes, with their message keys.
    fields: Vec<(&'static str, Slot)>,
    seq: u32,
}

/// The first and the current status, to publish it on change.
#[derive(Clone, PartialEq)]
struct StatusState {
    saturated: Vec<usize>,
}

/// An MCAP file being written, on the thread that calls it (see [`Recorder`] for the handle the
/// control loop uses). Finished by [`McapFile::finish`] or, failing that, on drop.
pub struct McapFile<const N: usize> {
    writer: Option<Writer<BufWriter<File>>>,
    /// Metadata and attachments, written before the first message.
    pending: Option<Pending>,
    path: String,
    /// `"SR":` etc., JSON-escaped, one per joint.
    keys: Vec<Vec<u8>>,
    names: Vec<String>,
    /// Per-step channels, created at the first step from the fields it has.
    channels: Option<Vec<Channel>>,
    /// Which of [`STEP_FIELDS`] the first step had (every later step must have the same).
    layout: Option<[bool; FIELD_COUNT]>,
    status_channel: Option<u16>,
    status_seq: u32,
    status: Option<StatusState>,
    extra_channel: Option<u16>,
    extra_seq: u32,
    last_flush_ns: u64,
    /// log_time of t = 0, ns since the Unix epoch (see the module documentation).
    epoch_ns: u64,
    /// The arm in 3D (transforms and scene entities), when set.
    scene: Option<SceneState<N>>,
    /// The robot description to write on [`DESCRIPTION_TOPIC`] with the first step, when set.
    description: Option<String>,
    /// The live view every message also goes to, when set.
    #[cfg(feature = "live")]
    live: Option<std::sync::Arc<crate::live::LiveServer>>,
    last_t: f64,
    steps: u64,
    buf: Vec<u8>,
    fmt: ryu::Buffer,
    encoding: Encoding,
    precision: Precision,
}

/// The scene and where its channels stand.
struct SceneState<const N: usize> {
    scene: Scene<N>,
    /// Channels of the transforms, the scene entities and the joint states.
    channels: Option<(u16, u16, u16)>,
    /// Sequence numbers of the transforms (and joint states) and of the scene entities.
    seq: (u32, u32),
    /// Logged time of the next transforms and of the next scene entities, s.
    next: (f64, f64),
}

type Pending = (BTreeMap<String, String>, Vec<(String, String, Vec<u8>)>);

/// The phrase a write error's message carries when the disk (or quota) is full (ENOSPC): the
/// binding maps a message containing it (see [`is_no_space`]) to its own exception.
pub const NO_SPACE: &str = "no space left on device";

/// True for the message of a write error caused by a full disk (ENOSPC).
pub fn is_no_space(message: &str) -> bool {
    message.contains(NO_SPACE)
}

/// An error of the `mcap` writer or of the file, with the OS cause when there is one (the
/// `mcap` crate's own message for an I/O error does not name it).
trait Cause: std::fmt::Display {
    fn io_error(&self) -> Option<&std::io::Error>;
}

impl Cause for std::io::Error {
    fn io_error(&self) -> Option<&std::io::Error> {
        Some(self)
    }
}

impl Cause for ::mcap::McapError {
    fn io_error(&self) -> Option<&std::io::Error> {
        match self {
            ::mcap::McapError::Io(e) => Some(e),
            _ => None,
        }
    }
}

/// The message of a write error on `path`: "no space left on device" for ENOSPC (a distinct,
/// documented phrase, see [`NO_SPACE`]), else the OS error or the writer's message.
fn io(path: &str, e: impl Cause) -> String {
    match e.io_error() {
        Some(ioe) if ioe.kind() == std::io::ErrorKind::StorageFull => {
            format!("{path}: cannot write the recording: {NO_SPACE} ({ioe})")
        }
        Some(ioe) => format!("{path}: cannot write the recording: {ioe}"),
        None => format!("{path}: {e}"),
    }
}

/// The wall clock now, ns since the Unix epoch (0 for a clock set before 1970).
fn wall_clock_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// Time in ns from the start (t ≥ 0 s, finite).
fn ns(t: f64) -> u64 {
    let x = (t * 1e9).round();
    if x.is_finite() && x > 0.0 {
        x as u64
    } else {
        0
    }
}

impl<const N: usize> McapFile<N> {
    /// Creates (truncates) `path` and writes the header, the `exo.run` metadata record (if any)
    /// and the attachments. Fails here, before any run, when the file cannot be created.
    pub fn create(
        path: &str,
        joint_names: Vec<String>,
        metadata: Option<BTreeMap<String, String>>,
        attachments: Vec<(String, String, Vec<u8>)>,
    ) -> Result<Self, String> {
        let file = File::create(path).map_err(|e| io(path, e))?;
        let opts = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .profile("")
            .library(format!("exo {}", env!("CARGO_PKG_VERSION")))
            .chunk_size(Some(MAX_CHUNK_BYTES))
            // Compression runs on the recorder's writer thread (see `Recorder`), not zstd's.
            .compression_threads(0)
            // Level 1: half the CPU of the default level 3 here, and a smaller file (JSON numbers).
            .compression_level(1);
        let mut writer = Writer::with_options(BufWriter::new(file), opts).map_err(|e| io(path, e))?;
        let mut m = metadata.unwrap_or_default();
        let names: Vec<String> = joint_names.iter().map(|n| json_str(n)).collect();
        m.insert("joint_names".into(), format!("[{}]", names.join(",")));
        m.insert("format".into(), FORMAT.into());
        m.entry("exo_version".into()).or_insert_with(|| env!("CARGO_PKG_VERSION").into());
        writer.flush().map_err(|e| io(path, e))?;
        let keys = joint_names
            .iter()
            .map(|n| {
                let mut k = Vec::new();
                push_json_str(&mut k, n);
                k.push(b':');
                k
            })
            .collect();
        Ok(Self {
            writer: Some(writer),
            pending: Some((m, attachments)),
            path: path.into(),
            keys,
            names: joint_names,
            channels: None,
            layout: None,
            status_channel: None,
            status_seq: 0,
            status: None,
            extra_channel: None,
            extra_seq: 0,
            last_flush_ns: 0,
            epoch_ns: wall_clock_ns(),
            scene: None,
            description: None,
            #[cfg(feature = "live")]
            live: None,
            last_t: f64::NEG_INFINITY,
            steps: 0,
            buf: Vec::with_capacity(1024),
            fmt: ryu::Buffer::new(),
            encoding: Encoding::default(),
            precision: Precision::default(),
        })
    }

    /// Adds entries to the `exo.run` metadata and attachments `(name, media_type, data)`;
    /// only before the first step.
    pub fn add_metadata(
        &mut self,
        entries: BTreeMap<String, String>,
        attachments: Vec<(String, String, Vec<u8>)>,
    ) -> Result<(), String> {
        let (m, a) = self
            .pending
            .as_mut()
            .ok_or_else(|| "metadata can only be added before the first step".to_string())?;
        m.extend(entries);
        a.extend(attachments);
        Ok(())
    }

    /// Ok before the first step, else the error of `setter` (which sets `what`).
    fn before_first_step(&self, setter: &str, what: &str) -> Result<(), String> {
        match self.pending {
            Some(_) => Ok(()),
            None => Err(format!("{setter}: {what} can only be set before the first step")),
        }
    }

    /// Keeps the robot description `text` (a URDF, exactly as given: `package://` mesh paths
    /// untouched) in the recording: one `std_msgs/String` message (JSON, field `data`) on
    /// [`DESCRIPTION_TOPIC`] at the first step, which Foxglove's URDF layer reads from a topic;
    /// with [`McapFile::set_scene`] the `foxglove.JointStates` on `/joint_states` animate it.
    /// Only before the first step.
    pub fn set_description(&mut self, text: String) -> Result<(), String> {
        self.before_first_step("set_description", "the robot description")?;
        self.description = Some(text);
        Ok(())
    }

    /// Writes the robot description, once, at the first step.
    fn write_description(&mut self, t: f64) -> Result<(), String> {
        let Some(text) = self.description.take() else { return Ok(()) };
        let id = self.add_channel(
            DESCRIPTION_TOPIC,
            DESCRIPTION_SCHEMA_NAME,
            &ChannelSchema::json(DESCRIPTION_SCHEMA),
        )?;
        self.buf.clear();
        self.buf.extend_from_slice(b"{\"data\":");
        push_json_str(&mut self.buf, &text);
        self.buf.push(b'}');
        self.write_msg(id, 0, t)
    }

    /// Sets the log time of t = 0, ns since the Unix epoch: a simulation's chosen start, or 0
    /// for log times from the start of the run (the default is the wall clock at
    /// [`McapFile::create`]). Only before the first step.
    pub fn set_epoch_ns(&mut self, epoch_ns: u64) -> Result<(), String> {
        self.before_first_step("set_epoch_ns", "the epoch")?;
        self.epoch_ns = epoch_ns;
        Ok(())
    }

    /// Sets the encoding of the per-step messages and the scene (default protobuf). Only
    /// before the first step.
    pub fn set_encoding(&mut self, encoding: Encoding) -> Result<(), String> {
        self.before_first_step("set_encoding", "the encoding")?;
        self.encoding = encoding;
        Ok(())
    }

    /// The encoding of the per-step messages and the scene.
    pub fn encoding(&self) -> Encoding {
        self.encoding
    }

    /// Sets the precision of the per-step values (default f64; see [`Precision`]). Only before
    /// the first step.
    pub fn set_precision(&mut self, precision: Precision) -> Result<(), String> {
        self.before_first_step("set_precision", "the precision")?;
        self.precision = precision;
        Ok(())
    }

    /// The precision of the per-step values.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// The log time of t = 0, ns since the Unix epoch.
    pub fn epoch_ns(&self) -> u64 {
        self.epoch_ns
    }

    /// Draws the arm: `foxglove.FrameTransforms` on `/tf` every [`Scene::period`] of logged
    /// time (from the measured q) and `foxglove.SceneUpdate` on `/exo/scene` (see
    /// [`crate::scene`]). Only before the first step.
    pub fn set_scene(&mut self, scene: Scene<N>) -> Result<(), String> {
        self.before_first_step("set_scene", "the scene")?;
        self.scene = Some(SceneState { scene, channels: None, seq: (0, 0), next: (0.0, 0.0) });
        Ok(())
    }

    /// Serves every channel of this file live too (see [`crate::live`]). Only before the
    /// first step.
    #[cfg(feature = "live")]
    pub fn set_live(&mut self, server: std::sync::Arc<crate::live::LiveServer>) -> Result<(), String> {
        self.before_first_step("set_live", "the live view")?;
        self.live = Some(server);
        Ok(())
    }

    /// Writes the transforms (and the scene entities) of `step` when they are due.
    fn write_scene(&mut self, step: &Step<N>) -> Result<(), String> {
        let Some(q) = step.get(FieldSource::Position) else { return Ok(()) };
        let Some(st) = self.scene.as_mut() else { return Ok(()) };
        let t = step.t;
        let tf_due = t + 1e-9 >= st.next.0;
        let scene_due = t + 1e-9 >= st.next.1;
        if !tf_due && !scene_due {
            return Ok(());
        }
        let time = self.epoch_ns.saturating_add(ns(t));
        let json = self.encoding == Encoding::Json;
        let tf = tf_due.then(|| {
            if json {
                st.scene.transforms_json(q, time).into_bytes()
            } else {
                st.scene.transforms_proto(q, time)
            }
        });
        let joints = tf_due.then(|| {
            let (qd, tau) = (step.get(FieldSource::Velocity), step.get(FieldSource::Torque));
            if json {
                st.scene.joint_states_json(q, qd, tau, time).into_bytes()
            } else {
                st.scene.joint_states_proto(q, qd, tau, time)
            }
        });
        let entities = scene_due.then(|| {
            if json {
                st.scene.scene_json(time).into_bytes()
            } else {
                st.scene.scene_proto(time)
            }
        });
        if tf_due {
            st.next.0 += st.scene.period();
            if st.next.0 <= t {
                st.next.0 = t + st.scene.period();
            }
        }
        if scene_due {
            st.next.1 += SCENE_PERIOD;
            if st.next.1 <= t {
                st.next.1 = t + SCENE_PERIOD;
            }
        }
        let ids = match st.channels {
            Some(ids) => ids,
            None => {
                let (tf_schema, scene_schema, joints_schema) = if json {
                    (
                        ChannelSchema::json(FRAME_TRANSFORMS_SCHEMA),
                        ChannelSchema::json(SCENE_UPDATE_SCHEMA),
                        ChannelSchema::json(JOINT_STATES_SCHEMA),
                    )
                } else {
                    (
                        ChannelSchema::foxglove::<FrameTransforms>(),
                        ChannelSchema::foxglove::<SceneUpdate>(),
                        ChannelSchema::foxglove::<JointStates>(),
                    )
                };
                let tf_id = self.add_channel(TF_TOPIC, "foxglove.FrameTransforms", &tf_schema)?;
                let scene_id = self.add_channel(SCENE_TOPIC, "foxglove.SceneUpdate", &scene_schema)?;
                let joints_id =
                    self.add_channel(JOINT_STATES_TOPIC, "foxglove.JointStates", &joints_schema)?;
                if let Some(st) = self.scene.as_mut() {
                    st.channels = Some((tf_id, scene_id, joints_id));
                }
                (tf_id, scene_id, joints_id)
            }
        };
        if let Some(bytes) = entities {
            let seq = self.scene.as_mut().map_or(0, |st| {
                let n = st.seq.1;
                st.seq.1 = n.wrapping_add(1);
                n
            });
            self.buf.clear();
            self.buf.extend_from_slice(&bytes);
            self.write_msg(ids.1, seq, t)?;
        }
        if let Some(bytes) = tf {
            let seq = self.scene.as_mut().map_or(0, |st| {
                let n = st.seq.0;
                st.seq.0 = n.wrapping_add(1);
                n
            });
            self.buf.clear();
            self.buf.extend_from_slice(&bytes);
            self.write_msg(ids.0, seq, t)?;
            if let Some(bytes) = joints {
                self.buf.clear();
                self.buf.extend_from_slice(&bytes);
                self.write_msg(ids.2, seq, t)?;
            }
        }
        Ok(())
    }

    /// Writes the pending metadata record and attachments.
    fn write_header(&mut self) -> Result<(), String> {
        let Some((mut m, attachments)) = self.pending.take() else { return Ok(()) };
        m.insert("epoch_ns".into(), self.epoch_ns.to_string());
        m.insert("encoding".into(), self.encoding.name().into());
        m.insert("precision".into(), self.precision.name().into());
        let epoch = self.epoch_ns;
        let path = self.path.clone();
        let w = self.w()?;
        w.write_metadata(&::mcap::records::Metadata { name: METADATA_NAME.into(), metadata: m })
            .map_err(|e| io(&path, e))?;
        for (name, media_type, data) in attachments {
            w.attach(&Attachment {
                log_time: epoch,
                create_time: epoch,
                name,
                media_type,
                data: std::borrow::Cow::Owned(data),
            })
            .map_err(|e| io(&path, e))?;
        }
        w.flush().map_err(|e| io(&path, e))
    }

    fn w(&mut self) -> Result<&mut Writer<BufWriter<File>>, String> {
        let path = &self.path;
        self.writer.as_mut().ok_or_else(|| format!("{path}: the recording is already finished"))
    }

    fn add_channel(&mut self, topic: &str, schema_name: &str, schema: &ChannelSchema) -> Result<u16, String> {
        // The metadata and attachments first, outside any chunk.
        self.write_header()?;
        let path = self.path.clone();
        let w = self.w()?;
        let sid = w.add_schema(schema_name, schema.encoding, &schema.data).map_err(|e| io(&path, e))?;
        let id =
            w.add_channel(sid, topic, schema.message_encoding, &BTreeMap::new()).map_err(|e| io(&path, e))?;
        #[cfg(feature = "live")]
        if let Some(live) = &self.live {
            live.add_channel(
                u32::from(id),
                topic,
                schema_name,
                schema.message_encoding,
                schema.encoding,
                &schema.data,
            );
        }
        Ok(id)
    }

    fn create_channels(&mut self, layout: [bool; FIELD_COUNT], step: &Step<N>) -> Result<(), String> {
        let mut channels = Vec::new();
        for topic in TOPICS.iter() {
            let mut fields: Vec<(&'static str, Slot)> = Vec::new();
            let mut props = vec![("t".to_string(), T_SCHEMA.to_string())];
            if topic.group == E_TOPIC && e_of(step).is_some() {
                fields.push((E_KEY, Slot::TrackingError));
                props.push((E_KEY.into(), joints_schema(&self.names, E_DOC)));
            }
            for (i, f) in STEP_FIELDS.iter().enumerate() {
                if f.group != topic.group || step.values.get(i).is_none_or(Option::is_none) {
                    continue;
                }
                fields.push((f.key, Slot::Field(i)));
                let s = match f.shape {
                    FieldShape::PerJoint => joints_schema(&self.names, &field_doc(f)),
                    FieldShape::Scalar => {
                        format!("{{\"type\":\"number\",\"description\":{}}}", json_str(&field_doc(f)))
                    }
                };
                props.push((f.key.to_string(), s));
            }
            if fields.is_empty() {
                continue;
            }
            let schema = match self.encoding {
                Encoding::Json => ChannelSchema::json(&object_schema(topic.title, &props)),
                Encoding::Protobuf => {
                    let f: Vec<(&str, bool)> = fields
                        .iter()
                        .map(|&(k, slot)| (k, slot_shape(slot) == FieldShape::PerJoint))
                        .collect();
                    ChannelSchema::protobuf(crate::proto::descriptor(
                        topic.schema,
                        &f,
                        &self.names,
                        self.precision,
                    ))
                }
            };
            let id = self.add_channel(topic.name, topic.schema, &schema)?;
            channels.push(Channel { id, fields, seq: 0 });
        }
        self.channels = Some(channels);
        self.layout = Some(layout);
        Ok(())
    }

    fn write_msg(&mut self, channel_id: u16, sequence: u32, t: f64) -> Result<(), String> {
        self.write_header()?;
        let time = self.epoch_ns.saturating_add(ns(t));
        let header = MessageHeader { channel_id, sequence, log_time: time, publish_time: time };
        // Borrowed apart (no copy of the path per message: the writer thread's hot path).
        let Self { writer, path, buf, .. } = self;
        let r = match writer.as_mut() {
            Some(w) => w.write_to_known_channel(&header, buf).map_err(|e| io(path, e)),
            None => Err(format!("{path}: the recording is already finished")),
        };
        #[cfg(feature = "live")]
        if let Some(live) = &self.live {
            live.publish(u32::from(channel_id), time, &self.buf);
        }
        r
    }

    /// A JSON object of `v` keyed by joint name, each value at `precision`.
    fn push_joints(&mut self, v: &SVector<f64, N>, precision: Precision) {
        self.buf.push(b'{');
        for (i, (k, x)) in self.keys.iter().zip(v.iter()).enumerate() {
            if i > 0 {
                self.buf.push(b',');
            }
            self.buf.extend_from_slice(k);
            push_value(&mut self.buf, &mut self.fmt, *x, precision);
        }
        self.buf.push(b'}');
    }

    /// Closes the current chunk when a flush period has passed since the last one.
    fn maybe_flush(&mut self, t: f64) -> Result<(), String> {
        let now = ns(t);
        if now.saturating_sub(self.last_flush_ns) >= FLUSH_PERIOD_NS {
            let path = self.path.clone();
            self.w()?.flush().map_err(|e| io(&path, e))?;
            self.last_flush_ns = now;
        }
        Ok(())
    }

    /// Writes one step on every per-step channel (and a status message when the set of
    /// saturated joints changed). Every step must record the same quantities as the first, at
    /// a finite time ≥ 0 s and ≥ the previous step's; a step that does not is refused and
    /// nothing is written.
    pub fn write_step(&mut self, step: &Step<N>) -> Result<(), String> {
        check_time(step.t, self.last_t)?;
        let layout = step.layout();
        match self.layout {
            None => self.create_channels(layout, step)?,
            Some(l) if l != layout => return Err(layout_mismatch(&l, &layout)),
            Some(_) => {}
        }
        self.maybe_flush(step.t)?;
        let mut channels = self.channels.take().unwrap_or_default();
        let r = self.write_channels(&mut channels, step);
        self.channels = Some(channels);
        r?;
        self.write_description(step.t)?;
        self.write_scene(step)?;
        // Saturation: the joints whose applied torque differs from the controller's output.
        if let (Some(a), Some(r)) = (step.get(FieldSource::Torque), step.get(FieldSource::RawTorque)) {
            let saturated = |(_, (a, r)): &(usize, (&f64, &f64))| a != r;
            // Compared before collecting: no allocation in the usual step, whose set is unchanged.
            let unchanged = self.status.as_ref().is_some_and(|s| {
                a.iter()
                    .zip(r.iter())
                    .enumerate()
                    .filter(saturated)
                    .map(|(i, _)| i)
                    .eq(s.saturated.iter().copied())
            });
            if !unchanged {
                let saturated =
                    a.iter().zip(r.iter()).enumerate().filter(saturated).map(|(i, _)| i).collect();
                self.status = Some(StatusState { saturated });
                self.write_status(step.t, "running", None, None)?;
            }
        } else if self.status.is_none() {
            self.status = Some(StatusState { saturated: Vec::new() });
            self.write_status(step.t, "running", None, None)?;
        }
        self.steps += 1;
        self.last_t = step.t;
        if self.steps == 1 {
            // The header, metadata, attachments, schemas, channels and the first step on disk
            // now, not at the end of the first chunk.
            let path = self.path.clone();
            self.w()?.flush().map_err(|e| io(&path, e))?;
        }
        Ok(())
    }

    fn write_channels(&mut self, channels: &mut [Channel], step: &Step<N>) -> Result<(), String> {
        if self.encoding == Encoding::Protobuf {
            return self.write_channels_proto(channels, step);
        }
        for ch in channels.iter_mut() {
            self.buf.clear();
            self.buf.extend_from_slice(b"{\"t\":");
            push_f64(&mut self.buf, &mut self.fmt, step.t);
            for &(key, slot) in &ch.fields {
                self.buf.push(b',');
                push_json_str(&mut self.buf, key);
                self.buf.push(b':');
                let (value, shape) = match slot {
                    Slot::TrackingError => (e_of(step), FieldShape::PerJoint),
                    Slot::Field(i) => (
                        step.values.get(i).copied().flatten(),
                        STEP_FIELDS.get(i).map_or(FieldShape::PerJoint, |f| f.shape),
                    ),
                };
                match (value, shape) {
                    (Some(v), FieldShape::PerJoint) => self.push_joints(&v, self.precision),
                    (None, FieldShape::PerJoint) => self.buf.extend_from_slice(b"null"),
                    (v, FieldShape::Scalar) => push_value(
                        &mut self.buf,
                        &mut self.fmt,
                        v.and_then(|v| v.get(0).copied()).unwrap_or(f64::NAN),
                        self.precision,
                    ),
                }
            }
            self.buf.push(b'}');
            self.write_msg(ch.id, ch.seq, step.t)?;
            ch.seq = ch.seq.wrapping_add(1);
        }
        Ok(())
    }

    /// The per-step messages of `step` in protobuf (see [`crate::proto`]): `t` = 1, then the
    /// channel's fields from 2 in order.
    fn write_channels_proto(&mut self, channels: &mut [Channel], step: &Step<N>) -> Result<(), String> {
        let e = e_of(step);
        for ch in channels.iter_mut() {
            self.buf.clear();
            crate::proto::put_double(&mut self.buf, crate::proto::T_TAG, step.t);
            for (tag, &(_, slot)) in (2u32..).zip(ch.fields.iter()) {
                let value = match slot {
                    Slot::TrackingError => e.as_ref(),
                    Slot::Field(i) => step.values.get(i).and_then(Option::as_ref),
                };
                // Every field of the channel is in the step (the layout is checked).
                let Some(v) = value else { continue };
                let p = self.precision;
                match slot_shape(slot) {
                    FieldShape::PerJoint => crate::proto::put_joints(&mut self.buf, tag, v.iter(), p),
                    FieldShape::Scalar => {
                        crate::proto::put_value(&mut self.buf, tag, v.get(0).copied().unwrap_or(f64::NAN), p)
                    }
                }
            }
            self.write_msg(ch.id, ch.seq, step.t)?;
            ch.seq = ch.seq.wrapping_add(1);
        }
        Ok(())
    }

    /// Writes a status message at time `t`: `status` ("running", "ok", "diverged",
    /// "controller_error", "stopped", "error"), why, and when it diverged.
    pub fn write_status(
        &mut self,
        t: f64,
        status: &str,
        reason: Option<&str>,
        diverged_at: Option<f64>,
    ) -> Result<(), String> {
        let id = match self.status_channel {
            Some(id) => id,
            None => {
                let props = vec![
                    ("t".to_string(), T_SCHEMA.to_string()),
                    (
                        "status".into(),
                        "{\"type\":\"string\",\"description\":\"running, ok, diverged, controller_error, stopped or error\"}".into(),
                    ),
                    ("reason".into(), "{\"type\":[\"string\",\"null\"],\"description\":\"why the run ended, if not ok\"}".into()),
                    ("diverged_at".into(), "{\"type\":[\"number\",\"null\"],\"description\":\"time of the divergence or error, s\"}".into()),
                    (
                        "saturated".into(),
                        "{\"type\":\"array\",\"items\":{\"type\":\"string\"},\"description\":\"joints whose torque is clamped at the effort limit\"}".into(),
                    ),
                    ("steps".into(), "{\"type\":\"integer\",\"minimum\":0,\"description\":\"control steps recorded so far\"}".into()),
                ];
                let schema = ChannelSchema::json(&object_schema("Run status", &props));
                let id = self.add_channel(STATUS_TOPIC, "exo.Status", &schema)?;
                self.status_channel = Some(id);
                id
            }
        };
        self.buf.clear();
        self.buf.extend_from_slice(b"{\"t\":");
        push_f64(&mut self.buf, &mut self.fmt, t);
        self.buf.extend_from_slice(b",\"status\":");
        push_json_str(&mut self.buf, status);
        self.buf.extend_from_slice(b",\"reason\":");
        match reason {
            Some(r) => push_json_str(&mut self.buf, r),
            None => self.buf.extend_from_slice(b"null"),
        }
        self.buf.extend_from_slice(b",\"diverged_at\":");
        push_f64(&mut self.buf, &mut self.fmt, diverged_at.unwrap_or(f64::NAN));
        self.buf.extend_from_slice(b",\"saturated\":[");
        let sat = self.status.as_ref().map(|s| s.saturated.clone()).unwrap_or_default();
        for (k, j) in sat.iter().enumerate() {
            if k > 0 {
                self.buf.push(b',');
            }
            let name = self.names.get(*j).cloned().unwrap_or_default();
            push_json_str(&mut self.buf, &name);
        }
        self.buf.extend_from_slice(format!("],\"steps\":{}}}", self.steps).as_bytes());
        let seq = self.status_seq;
        self.status_seq = seq.wrapping_add(1);
        self.write_msg(id, seq, t)
    }

    /// Writes `/exo/extra` at time `t`: named scalars, and arrays (keyed by joint name when they
    /// have one value per joint, else a JSON array).
    pub fn write_extra(&mut self, t: f64, values: &[(String, Vec<f64>, bool)]) -> Result<(), String> {
        let id = match self.extra_channel {
            Some(id) => id,
            None => {
                let schema = "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"title\":\"Extra values\",\"type\":\"object\",\"properties\":{\"t\":{\"type\":\"number\"}},\"required\":[\"t\"],\"additionalProperties\":{\"anyOf\":[{\"type\":\"number\"},{\"type\":\"array\",\"items\":{\"type\":\"number\"}},{\"type\":\"object\",\"additionalProperties\":{\"type\":\"number\"}}]}}";
                let id = self.add_channel(EXTRA_TOPIC, "exo.Extra", &ChannelSchema::json(schema))?;
                self.extra_channel = Some(id);
                id
            }
        };
        self.buf.clear();
        self.buf.extend_from_slice(b"{\"t\":");
        push_f64(&mut self.buf, &mut self.fmt, t);
        for (name, v, scalar) in values {
            self.buf.push(b',');
            push_json_str(&mut self.buf, name);
            self.buf.push(b':');
            if *scalar {
                push_f64(&mut self.buf, &mut self.fmt, v.first().copied().unwrap_or(f64::NAN));
            } else if v.len() == N && self.keys.len() == N {
                let v = SVector::from_fn(|i, _| v.get(i).copied().unwrap_or(f64::NAN));
                self.push_joints(&v, Precision::Float64);
            } else {
                self.buf.push(b'[');
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        self.buf.push(b',');
                    }
                    push_f64(&mut self.buf, &mut self.fmt, *x);
                }
                self.buf.push(b']');
            }
        }
        self.buf.push(b'}');
        let seq = self.extra_seq;
        self.extra_seq = seq.wrapping_add(1);
        self.write_msg(id, seq, t)
    }

    /// Writes the final status (when given) and the summary, and closes the file. Idempotent.
    pub fn finish(&mut self, last: Option<(&str, Option<&str>, Option<f64>)>) -> Result<(), String> {
        if self.writer.is_none() {
            return Ok(());
        }
        let mut first_err = self.write_header().err();
        if let Some((status, reason, at)) = last {
            let t = if self.last_t.is_finite() { self.last_t } else { 0.0 };
            if let Err(e) = self.write_status(t, status, reason, at) {
                first_err = Some(e);
            }
        }
        if let Some(mut w) = self.writer.take() {
            let path = self.path.clone();
            let r = w
                .finish()
                .map_err(|e| io(&path, e))
                .and_then(|_| w.into_inner().into_inner().map(|_| ()).map_err(|e| io(&path, e.into_error())));
            if let Err(e) = r {
                first_err.get_or_insert(e);
            }
        }
        first_err.map_or(Ok(()), Err)
    }
}

impl<const N: usize> Drop for McapFile<N> {
    fn drop(&mut self) {
        let _ = self.finish(None);
    }
}

/// What the control loop sends to the writer thread.
enum Cmd<const N: usize> {
    /// Steps in order (a batch of at most [`BATCH`]).
    Steps(Vec<Step<N>>),
    Extra(f64, Vec<(String, Vec<f64>, bool)>),
    Finish(Option<(String, Option<String>, Option<f64>)>),
}

/// Steps held between the control loop and the writer thread at most (about 0.5 kB each): the
/// batch being filled and the batches queued. Back-pressure: when the queue is full,
/// [`Recorder::write_step`] waits for the writer, so a loop faster than the writer runs at the
/// writer's pace rather than running ahead of what is on disk. At 1 kHz this is 64 ms of steps;
/// with [`FLUSH_PERIOD_NS`] it bounds what a killed process loses to under 0.2 s.
pub const QUEUE: usize = 64;

/// Steps handed to the writer thread at once (the first step goes alone, at once): one channel
/// operation, and at most one wake-up of a waiting loop, per batch instead of per step.
pub const BATCH: usize = 16;

/// The recorder a control loop uses: it checks a step and queues it (well under a microsecond);
/// a writer thread formats the JSON, compresses and writes. The file is created by
/// [`Recorder::create`] (errors there, before any run); the thread starts at the first step.
pub struct Recorder<const N: usize> {
    /// The file until the first step (metadata can still be added).
    file: Option<McapFile<N>>,
    tx: Option<SyncSender<Cmd<N>>>,
    worker: Option<JoinHandle<Result<(), String>>>,
    layout: Option<[bool; FIELD_COUNT]>,
    /// Steps not yet handed to the writer thread (at most [`BATCH`]).
    batch: Vec<Step<N>>,
    /// Real-time pacing: the wall-clock instant and the logged time of the first step.
    pace: Option<Option<(std::time::Instant, f64)>>,
    steps: u64,
    last_t: f64,
    path: String,
    finished: bool,
}

impl<const N: usize> Recorder<N> {
    /// Creates (truncates) `path`; see [`McapFile::create`].
    pub fn create(
        path: &str,
        joint_names: Vec<String>,
        metadata: Option<BTreeMap<String, String>>,
        attachments: Vec<(String, String, Vec<u8>)>,
    ) -> Result<Self, String> {
        let file = McapFile::create(path, joint_names, metadata, attachments)?;
        Ok(Self {
            file: Some(file),
            tx: None,
            worker: None,
            layout: None,
            batch: Vec::with_capacity(BATCH),
            pace: None,
            steps: 0,
            last_t: f64::NEG_INFINITY,
            path: path.into(),
            finished: false,
        })
    }

    /// The file before the first step, else the error of `setter` (which sets `what`).
    fn unstarted(&mut self, setter: &str, what: &str) -> Result<&mut McapFile<N>, String> {
        self.file.as_mut().ok_or_else(|| format!("{setter}: {what} can only be set before the first step"))
    }

    /// Adds `exo.run` metadata entries and attachments; only before the first step.
    pub fn add_metadata(
        &mut self,
        entries: BTreeMap<String, String>,
        attachments: Vec<(String, String, Vec<u8>)>,
    ) -> Result<(), String> {
        self.unstarted("add_metadata", "metadata")?.add_metadata(entries, attachments)
    }

    /// Sets the log time of t = 0, ns since the Unix epoch; see [`McapFile::set_epoch_ns`].
    pub fn set_epoch_ns(&mut self, epoch_ns: u64) -> Result<(), String> {
        self.unstarted("set_epoch_ns", "the epoch")?.set_epoch_ns(epoch_ns)
    }

    /// Sets the encoding; see [`McapFile::set_encoding`].
    pub fn set_encoding(&mut self, encoding: Encoding) -> Result<(), String> {
        self.unstarted("set_encoding", "the encoding")?.set_encoding(encoding)
    }

    /// Sets the precision of the per-step values; see [`McapFile::set_precision`].
    pub fn set_precision(&mut self, precision: Precision) -> Result<(), String> {
        self.unstarted("set_precision", "the precision")?.set_precision(precision)
    }

    /// Serves the recording live; see [`McapFile::set_live`].
    #[cfg(feature = "live")]
    pub fn set_live(&mut self, server: std::sync::Arc<crate::live::LiveServer>) -> Result<(), String> {
        self.unstarted("set_live", "the live view")?.set_live(server)
    }

    /// Draws the arm in 3D; see [`McapFile::set_scene`].
    pub fn set_scene(&mut self, scene: Scene<N>) -> Result<(), String> {
        self.unstarted("set_scene", "the scene")?.set_scene(scene)
    }

    /// Draws `chain` in 3D, its frames named by the recording's joint names, transforms every
    /// `period` s (see [`Scene::new`] and [`McapFile::set_scene`]). Only before the first step.
    pub fn set_arm(&mut self, chain: exo_core::Chain<f64, N>, period: f64) -> Result<(), String> {
        let f = self.unstarted("set_arm", "the scene")?;
        let scene = Scene::new(chain, &f.names, period)?;
        f.set_scene(scene)
    }

    /// Keeps the robot description in the recording; see [`McapFile::set_description`].
    pub fn set_description(&mut self, text: String) -> Result<(), String> {
        self.unstarted("set_description", "the robot description")?.set_description(text)
    }

    /// Steps queued so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Time of the last step, s (−∞ before the first).
    pub fn last_t(&self) -> f64 {
        self.last_t
    }

    /// True once finished.
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// The writer thread's error, once it stopped.
    fn worker_error(&mut self) -> String {
        self.tx = None;
        match self.worker.take().map(JoinHandle::join) {
            Some(Ok(Err(e))) => e,
            Some(Err(_)) => format!("{}: the MCAP writer thread failed", self.path),
            _ => format!("{}: the recording is already finished", self.path),
        }
    }

    fn send(&mut self, cmd: Cmd<N>) -> Result<(), String> {
        if self.finished {
            return Err(format!("{}: the recording is already finished", self.path));
        }
        if self.tx.is_none() {
            let Some(mut file) = self.file.take() else {
                return Err(format!("{}: the recording is already finished", self.path));
            };
            let (tx, rx) = sync_channel::<Cmd<N>>(QUEUE / BATCH - 1);
            let worker = std::thread::Builder::new()
                .name("exo-mcap-writer".into())
                .spawn(move || {
                    for cmd in rx {
                        match cmd {
                            Cmd::Steps(batch) => {
                                for s in &batch {
                                    file.write_step(s)?;
                                }
                            }
                            Cmd::Extra(t, v) => file.write_extra(t, &v)?,
                            Cmd::Finish(last) => {
                                let last = last.as_ref().map(|(s, r, a)| (s.as_str(), r.as_deref(), *a));
                                return file.finish(last);
                            }
                        }
                    }
                    file.finish(None)
                })
                .map_err(|e| format!("{}: cannot start the MCAP writer thread: {e}", self.path))?;
            self.tx = Some(tx);
            self.worker = Some(worker);
        }
        let sent = self.tx.as_ref().map(|tx| tx.send(cmd).is_ok()).unwrap_or(false);
        if sent {
            Ok(())
        } else {
            self.finished = true;
            Err(self.worker_error())
        }
    }

    /// Paces the run at real time: [`Recorder::write_step`] waits until the step's time (from
    /// the first step's) has passed on the wall clock, so a simulation watched live runs at the
    /// speed of the device. Only before the first step.
    pub fn set_real_time(&mut self, on: bool) -> Result<(), String> {
        if self.file.is_none() {
            return Err("set_real_time: pacing can only be set before the first step".into());
        }
        self.pace = on.then_some(None);
        Ok(())
    }

    /// Queues one step (handed to the writer in batches of [`BATCH`]; the first step at once).
    /// Every step must be at a finite time ≥ 0 s and ≥ the previous step's
    /// ([`Recorder::check_time`]) and record the same quantities as the first
    /// ([`Recorder::check_layout`]), checked here: a step that does not is refused, and nothing
    /// is queued. With real-time pacing, first waits for the step's time.
    pub fn write_step(&mut self, step: &Step<N>) -> Result<(), String> {
        self.check_time(step.t)?;
        self.check_layout(step)?;
        if self.finished {
            return Err(format!("{}: the recording is already finished", self.path));
        }
        match &mut self.pace {
            Some(Some((start, t0))) => {
                let ahead = step.t - *t0 - start.elapsed().as_secs_f64();
                if ahead.is_finite() && ahead > 0.0 {
                    // At most a second at once: a jump in t does not hang the loop.
                    std::thread::sleep(std::time::Duration::from_secs_f64(ahead.min(1.0)));
                }
            }
            Some(p @ None) => *p = Some((std::time::Instant::now(), step.t)),
            None => {}
        }
        self.batch.push(*step);
        if self.batch.len() >= BATCH || self.steps == 0 {
            self.send_batch()?;
        }
        self.steps += 1;
        self.last_t = step.t;
        Ok(())
    }

    /// Hands the steps batched so far to the writer thread.
    fn send_batch(&mut self) -> Result<(), String> {
        if self.batch.is_empty() {
            return Ok(());
        }
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH));
        self.send(Cmd::Steps(batch))
    }

    /// Checks that a step at `t` may be written next: a finite time, ≥ 0 s and ≥ the previous
    /// step's (equal times are allowed). The error names `t`, what was expected and what was
    /// given.
    pub fn check_time(&self, t: f64) -> Result<(), String> {
        check_time(t, self.last_t)
    }

    /// Checks that `step` records the same quantities as the first step (the first sets them).
    pub fn check_layout(&mut self, step: &Step<N>) -> Result<(), String> {
        let layout = step.layout();
        match self.layout {
            None => self.layout = Some(layout),
            Some(l) if l != layout => return Err(layout_mismatch(&l, &layout)),
            Some(_) => {}
        }
        Ok(())
    }

    /// Queues `/exo/extra` values at time `t`; see [`McapFile::write_extra`].
    pub fn write_extra(&mut self, t: f64, values: Vec<(String, Vec<f64>, bool)>) -> Result<(), String> {
        self.send_batch()?;
        self.send(Cmd::Extra(t, values))
    }

    /// Writes the final status (when given), waits for the writer and closes the file.
    /// Idempotent; returns the first write error of the recording.
    pub fn finish(&mut self, last: Option<(&str, Option<&str>, Option<f64>)>) -> Result<(), String> {
        if self.finished {
            return Ok(());
        }
        // The steps still batched first (a failed send returns the writer's error).
        self.send_batch()?;
        self.finished = true;
        let last = last.map(|(s, r, a)| (s.to_string(), r.map(String::from), a));
        if let Some(mut file) = self.file.take() {
            let last = last.as_ref().map(|(s, r, a)| (s.as_str(), r.as_deref(), *a));
            return file.finish(last);
        }
        // A failed send means the writer already stopped on an error: join returns it.
        if let Some(tx) = self.tx.take() {
            let _ = tx.send(Cmd::Finish(last));
        }
        match self.worker.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(format!("{}: the MCAP writer thread failed", self.path)),
            None => Ok(()),
        }
    }
}

impl<const N: usize> Drop for Recorder<N> {
    fn drop(&mut self) {
        let _ = self.finish(None);
    }
}
