//! Reads an exo MCAP recording back into per-step arrays. Linear and checked (see
//! [`crate::integrity`]): a truncated file (a killed process) yields the steps of its completed
//! chunks and of its unfinished one, with `truncated = true`; a corrupt file is an error naming
//! what is corrupt, never different data. Reads both encodings: the per-step channels in
//! protobuf (decoded from the schema stored in the file, see [`crate::proto`]) or JSON, at
//! either [`Precision`].

use std::collections::BTreeMap;

use exo_sim::{FieldShape, FieldSpec, STEP_FIELDS};
use serde_json::Value;

use crate::integrity::Item;
use crate::precision::Precision;
use crate::proto::{Decoder, Value as ProtoValue};
use crate::writer::{topic_of, EXTRA_TOPIC, METADATA_NAME, STATUS_TOPIC};

/// One name of `/exo/extra`: a number per message, or a row of numbers per message.
#[derive(Debug, Clone, PartialEq)]
pub enum Extra {
    /// One number per message.
    Scalar(Vec<f64>),
    /// One row of `width` numbers per message, flat.
    Rows {
        /// Values per message.
        width: usize,
        /// The rows, flat (messages × width).
        values: Vec<f64>,
    },
}

/// A recording read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Time of each complete step, s.
    pub t: Vec<f64>,
    /// Every recorded step field with its values, flat (steps × width: the joint count for
    /// per-joint fields, 1 for scalars).
    pub columns: Vec<(&'static FieldSpec, Vec<f64>)>,
    /// Steps present on every per-step channel.
    pub steps: usize,
    /// The last status ("ok", "diverged", …), "truncated" for an unfinished file, or "unknown".
    pub status: String,
    /// Why the run ended early.
    pub reason: Option<String>,
    /// Time of a divergence or error, s.
    pub diverged_at: Option<f64>,
    /// True when the file ends before its summary (the writer did not finish it).
    pub truncated: bool,
    /// The joint names of the `exo.run` metadata.
    pub joint_names: Vec<String>,
    /// The `exo.run` metadata record.
    pub metadata: BTreeMap<String, String>,
    /// Attachments: (name, media type, data).
    pub attachments: Vec<(String, String, Vec<u8>)>,
    /// The `/exo/extra` values logged at every extra message, by name.
    pub extra: BTreeMap<String, Extra>,
    /// Time of each `/exo/extra` message, s.
    pub extra_t: Vec<f64>,
}

fn num(v: Option<&Value>) -> f64 {
    v.and_then(Value::as_f64).unwrap_or(f64::NAN)
}

/// Per-step values of one topic.
#[derive(Default)]
struct Series {
    t: Vec<f64>,
    /// Field key → flat values (steps × width).
    fields: BTreeMap<String, Vec<f64>>,
    count: usize,
}

/// Reads the recording in the bytes `buf` (`path` names it in messages). A file that is not
/// MCAP, or not written by exo, is an error whose message starts with "path: ".
pub fn read_bytes(path: &str, buf: &[u8]) -> Result<Recording, String> {
    let parsed = crate::integrity::parse(path, buf)?;
    let truncated = parsed.truncated;
    let mut topics: BTreeMap<u16, String> = BTreeMap::new();
    let mut series: BTreeMap<String, Series> = BTreeMap::new();
    let mut metadata: Option<BTreeMap<String, String>> = None;
    let mut attachments: Vec<(String, String, Vec<u8>)> = Vec::new();
    let mut last_status: Option<Value> = None;
    let mut extra: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    let mut extra_t: Vec<f64> = Vec::new();
    let mut names: Vec<String> = Vec::new();
    let mut schemas: BTreeMap<u16, (String, String, Vec<u8>)> = BTreeMap::new();
    let mut decoders: BTreeMap<u16, Decoder> = BTreeMap::new();
    let is_ours = |topic: &str| {
        topic == STATUS_TOPIC || topic == EXTRA_TOPIC || crate::writer::TOPICS.iter().any(|t| t.name == topic)
    };
    for item in parsed.items {
        match item {
            Item::Schema { id, name, encoding, data } => {
                schemas.insert(id, (name, encoding, data));
            }
            Item::Channel { id, topic, schema, encoding } => {
                if encoding == "protobuf" && is_ours(&topic) {
                    let Some((name, schema_encoding, data)) = schemas.get(&schema) else {
                        return Err(format!(
                            "path: {path}: channel {topic} has no schema (not an exo recording?)"
                        ));
                    };
                    if schema_encoding != "protobuf" {
                        return Err(format!(
                            "path: {path}: channel {topic}: expected a protobuf schema, got {schema_encoding:?}"
                        ));
                    }
                    let d = Decoder::new(name, data, &names)
                        .map_err(|e| format!("path: {path}: {topic}: {e}"))?;
                    decoders.insert(id, d);
                }
                topics.insert(id, topic);
            }
            Item::Metadata { name, entries } if name == METADATA_NAME => {
                if let Some(j) = entries.get("joint_names") {
                    names = serde_json::from_str(j).unwrap_or_default();
                }
                metadata = Some(entries);
            }
            Item::Metadata { .. } => {}
            Item::Attachment { name, media_type, data } => {
                attachments.push((name, media_type, data));
            }
            Item::Message { channel, data, .. } => {
                let Some(topic) = topics.get(&channel) else { continue };
                // Only exo's own topics (not /tf, /exo/scene or others).
                if !is_ours(topic) {
                    continue;
                }
                if let Some(d) = decoders.get(&channel) {
                    let fields = d.decode(&data).map_err(|e| {
                        format!("path: {path}: a message on {topic} is not an exo protobuf message: {e}")
                    })?;
                    let s = series.entry(topic.clone()).or_default();
                    s.count += 1;
                    let mut t = f64::NAN;
                    for (key, v) in fields {
                        match (key, v) {
                            ("t", ProtoValue::Number(x)) => t = x,
                            (key, ProtoValue::Number(x)) => {
                                s.fields.entry(key.to_string()).or_default().push(x)
                            }
                            (key, ProtoValue::Joints(vals)) => {
                                let mut row = vec![f64::NAN; names.len()];
                                for (i, x) in vals {
                                    if let Some(r) = row.get_mut(i) {
                                        *r = x;
                                    }
                                }
                                s.fields.entry(key.to_string()).or_default().extend(row);
                            }
                        }
                    }
                    s.t.push(t);
                    continue;
                }
                let Ok(Value::Object(msg)) = serde_json::from_slice::<Value>(&data) else {
                    return Err(format!(
                        "path: {path}: a message on {topic} is not a JSON object (not an exo recording?)"
                    ));
                };
                if topic == STATUS_TOPIC {
                    last_status = Some(Value::Object(msg));
                } else if topic == EXTRA_TOPIC {
                    extra_t.push(num(msg.get("t")));
                    for (k, v) in msg {
                        if k != "t" {
                            extra.entry(k).or_default().push(v);
                        }
                    }
                } else {
                    let s = series.entry(topic.clone()).or_default();
                    s.t.push(num(msg.get("t")));
                    s.count += 1;
                    for (key, v) in msg {
                        if key == "t" {
                            continue;
                        }
                        let out = s.fields.entry(key).or_default();
                        match v {
                            Value::Object(o) => out.extend(names.iter().map(|n| num(o.get(n)))),
                            other => out.push(other.as_f64().unwrap_or(f64::NAN)),
                        }
                    }
                }
            }
        }
    }
    let Some(metadata) = metadata else {
        return Err(format!("path: {path} has no {METADATA_NAME} metadata record: not an exo recording"));
    };
    if names.is_empty() {
        return Err(format!("path: {path}: expected joint names in the {METADATA_NAME} metadata, got none"));
    }
    let joints = names.len();
    let precision = match metadata.get("precision") {
        None => Precision::Float64,
        Some(p) => {
            Precision::parse(p).map_err(|e| format!("path: {path}: the {METADATA_NAME} metadata's {e}"))?
        }
    };
    // Steps: those present on every per-step channel (a truncated file may cut between them).
    let steps = series.values().map(|s| s.count).min().unwrap_or(0);
    let t: Vec<f64> = series
        .get("/exo/joint_state")
        .or_else(|| series.values().next())
        .map(|s| s.t.iter().copied().take(steps).collect())
        .unwrap_or_default();
    let mut columns = Vec::new();
    for f in STEP_FIELDS.iter() {
        let Some(topic) = topic_of(f.group) else { continue };
        let Some(v) = series.get(topic.name).and_then(|s| s.fields.get(f.key)) else { continue };
        let width = match f.shape {
            FieldShape::PerJoint => joints,
            FieldShape::Scalar => 1,
        };
        // Stored as f32 (metadata `precision`): JSON numbers read back as those floats too.
        let v: Vec<f64> = v.iter().map(|&x| precision.round(x)).take(steps * width).collect();
        if v.len() != steps * width {
            return Err(format!("path: {path}: {}.{} has fewer values than steps", topic.name, f.key));
        }
        columns.push((f, v));
    }
    let status_str =
        |k: &str| last_status.as_ref().and_then(|s| s.get(k)).and_then(Value::as_str).map(String::from);
    let (status, reason, diverged_at) = if truncated {
        (
            "truncated".to_string(),
            Some(format!("the file ends after {steps} complete steps: the recording was not finished")),
            None,
        )
    } else {
        let at = last_status.as_ref().and_then(|s| s.get("diverged_at")).and_then(Value::as_f64);
        (status_str("status").unwrap_or_else(|| "unknown".into()), status_str("reason"), at)
    };
    let n_extra = extra_t.len();
    let mut extras = BTreeMap::new();
    for (k, vals) in extra {
        if vals.len() != n_extra {
            continue; // a name logged in only some messages: left out.
        }
        let rows: Vec<Vec<f64>> = vals
            .iter()
            .map(|v| match v {
                Value::Object(o) => names.iter().map(|n| num(o.get(n))).collect(),
                Value::Array(a) => a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect(),
                other => vec![other.as_f64().unwrap_or(f64::NAN)],
            })
            .collect();
        let width = rows.first().map_or(0, Vec::len);
        if vals.iter().all(Value::is_number) {
            extras.insert(k, Extra::Scalar(rows.into_iter().flatten().collect()));
        } else if rows.iter().all(|r| r.len() == width) {
            extras.insert(k, Extra::Rows { width, values: rows.into_iter().flatten().collect() });
        }
    }
    Ok(Recording {
        t,
        columns,
        steps,
        status,
        reason,
        diverged_at,
        truncated,
        joint_names: names,
        metadata,
        attachments,
        extra: extras,
        extra_t,
    })
}

/// Reads the recording at `path`; see [`read_bytes`].
pub fn read(path: &str) -> Result<Recording, String> {
    let buf = std::fs::read(path).map_err(|e| format!("path: cannot read {path}: {e}"))?;
    read_bytes(path, &buf)
}
