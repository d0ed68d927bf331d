//! Protobuf encoding of exo's per-step messages (the default encoding of a recording).
//!
//! The schema of each per-step topic is a `google.protobuf.FileDescriptorSet` built here, at
//! run time, from the same table as the JSON schema (exo-sim's [`exo_sim::STEP_FIELDS`], via
//! the topic's field list), so there is one source of the schema. A topic `exo.JointState`
//! becomes, for joints `SR, SA, …`:
//!
//! ```text
//! syntax = "proto3";
//! package exo;
//! message JointState {
//!   message Joints { double SR = 1; double SA = 2; … }   // one field per joint, by name
//!   double t = 1;                                        // time since the start of the run, s
//!   Joints q = 2;                                        // per-joint fields, in table order
//!   Joints qd = 3;
//! }
//! ```
//!
//! so a Foxglove Plot path reads `/exo/joint_state.q.SR` exactly as with the JSON encoding.
//! Scalar fields (the weight norm) are `double`. With [`Precision::Float32`] every value but `t`
//! is a `float` instead. Every field is always written (NaN stays NaN).
//! The messages are written by hand (a few key bytes and little-endian doubles, no allocation);
//! [`Decoder`] reads them back from the schema stored in the file. `foxglove.FrameTransforms` and
//! `foxglove.SceneUpdate` use the Foxglove SDK's own types and descriptors (see [`crate::scene`]).

use std::collections::BTreeMap;

use prost::encoding::{encode_key, encode_varint, encoded_len_varint, key_len, WireType};
use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};

use crate::precision::Precision;

/// The protobuf package of exo's messages.
pub const PACKAGE: &str = "exo";
/// Tag of the time field `t` in every per-step message.
pub const T_TAG: u32 = 1;
/// Name of the nested per-joint message.
const JOINTS: &str = "Joints";

/// A field name protobuf accepts (letters, digits, `_`, not starting with a digit): a joint
/// name with every other character replaced by `_` (and `_` put before a leading digit).
pub fn field_name(name: &str) -> String {
    let mut s: String =
        name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// The protobuf type of a value stored at `precision`.
fn value_type(precision: Precision) -> Type {
    match precision {
        Precision::Float64 => Type::Double,
        Precision::Float32 => Type::Float,
    }
}

fn number_field(name: &str, number: i32, ty: Type) -> FieldDescriptorProto {
    FieldDescriptorProto {
        name: Some(name.into()),
        number: Some(number),
        label: Some(Label::Optional as i32),
        r#type: Some(ty as i32),
        json_name: Some(name.into()),
        ..Default::default()
    }
}

/// The message name of a schema name (`exo.JointState` → `JointState`).
fn short(schema: &str) -> &str {
    schema.strip_prefix("exo.").unwrap_or(schema)
}

/// The serialized `FileDescriptorSet` of the per-step message `schema` (`exo.<Name>`) with the
/// fields `fields` (key, per joint?) after `t`, joints named `joint_names`. Joint names that
/// are not protobuf identifiers are rewritten by [`field_name`]; a name that collides after
/// that gets its joint index appended. The values are `double` or `float` as `precision`
/// says; `t` is always `double`.
pub fn descriptor(
    schema: &str,
    fields: &[(&str, bool)],
    joint_names: &[String],
    precision: Precision,
) -> Vec<u8> {
    let name = short(schema);
    let ty = value_type(precision);
    let mut used = std::collections::BTreeSet::new();
    let joint_fields: Vec<FieldDescriptorProto> = joint_names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let mut f = field_name(n);
            if !used.insert(f.clone()) {
                f = format!("{f}_{i}");
                used.insert(f.clone());
            }
            number_field(&f, i32::try_from(i + 1).unwrap_or(i32::MAX), ty)
        })
        .collect();
    let mut msg_fields = vec![number_field("t", T_TAG as i32, Type::Double)];
    for (k, (key, per_joint)) in fields.iter().enumerate() {
        let number = i32::try_from(k + 2).unwrap_or(i32::MAX);
        if *per_joint {
            msg_fields.push(FieldDescriptorProto {
                r#type: Some(Type::Message as i32),
                type_name: Some(format!(".{PACKAGE}.{name}.{JOINTS}")),
                ..number_field(key, number, ty)
            });
        } else {
            msg_fields.push(number_field(key, number, ty));
        }
    }
    let any_joints = fields.iter().any(|(_, j)| *j);
    let message = DescriptorProto {
        name: Some(name.into()),
        field: msg_fields,
        nested_type: if any_joints {
            vec![DescriptorProto { name: Some(JOINTS.into()), field: joint_fields, ..Default::default() }]
        } else {
            Vec::new()
        },
        ..Default::default()
    };
    let file = FileDescriptorProto {
        name: Some(format!("{PACKAGE}/{name}.proto")),
        package: Some(PACKAGE.into()),
        message_type: vec![message],
        syntax: Some("proto3".into()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}

/// Appends the key of field `tag` with wire type `wire`: one byte for the tags exo uses
/// (below 16), prost's varint otherwise.
#[inline]
fn put_key(buf: &mut Vec<u8>, tag: u32, wire: WireType) {
    if (1..16).contains(&tag) {
        // (tag << 3) | wire < 128: a one-byte varint.
        buf.push(((tag << 3) | wire as u32) as u8);
    } else {
        encode_key(tag, wire, buf);
    }
}

/// Appends the double field `tag`.
#[inline]
pub fn put_double(buf: &mut Vec<u8>, tag: u32, x: f64) {
    put_key(buf, tag, WireType::SixtyFourBit);
    buf.extend_from_slice(&x.to_le_bytes());
}

/// Appends the float field `tag` (`x` rounded to f32).
#[inline]
pub fn put_float(buf: &mut Vec<u8>, tag: u32, x: f64) {
    put_key(buf, tag, WireType::ThirtyTwoBit);
    buf.extend_from_slice(&(x as f32).to_le_bytes());
}

/// Appends the value field `tag` at `precision` (a `double` or a `float`).
#[inline]
pub fn put_value(buf: &mut Vec<u8>, tag: u32, x: f64, precision: Precision) {
    match precision {
        Precision::Float64 => put_double(buf, tag, x),
        Precision::Float32 => put_float(buf, tag, x),
    }
}

/// Bytes of a value at `precision`.
fn value_len(precision: Precision) -> usize {
    match precision {
        Precision::Float64 => 8,
        Precision::Float32 => 4,
    }
}

/// Appends the per-joint field `tag`: a nested `Joints` message of `values` (fields 1..) at
/// `precision`.
#[inline]
pub fn put_joints<'a>(
    buf: &mut Vec<u8>,
    tag: u32,
    values: impl ExactSizeIterator<Item = &'a f64>,
    precision: Precision,
) {
    let n = values.len();
    let each = 1 + value_len(precision);
    put_key(buf, tag, WireType::LengthDelimited);
    if n < 15 {
        // n fields of a one-byte key and at most 8 bytes: a one-byte length (9 n < 128).
        buf.push((each * n) as u8);
    } else {
        let len: usize =
            (1..=n).map(|j| key_len(u32::try_from(j).unwrap_or(u32::MAX)) + value_len(precision)).sum();
        encode_varint(len as u64, buf);
    }
    buf.reserve(each * n);
    for (j, x) in values.enumerate() {
        put_value(buf, u32::try_from(j + 1).unwrap_or(u32::MAX), *x, precision);
    }
}

/// Bytes [`put_joints`] appends for `n` joints at `tag` and `precision`.
pub fn joints_len(tag: u32, n: usize, precision: Precision) -> usize {
    let len: usize =
        (1..=n).map(|j| key_len(u32::try_from(j).unwrap_or(u32::MAX)) + value_len(precision)).sum();
    key_len(tag) + encoded_len_varint(len as u64) + len
}

/// One decoded field of a per-step message.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A double.
    Number(f64),
    /// A per-joint message: (joint index, value) for each field present.
    Joints(Vec<(usize, f64)>),
}

/// What a field of the message is.
#[derive(Debug, Clone)]
enum FieldKind {
    /// A double or a float.
    Number,
    /// A nested message of doubles or floats: field number → joint index.
    Joints(BTreeMap<u32, usize>),
}

/// Reads the per-step messages of one channel from the schema stored in the file: the
/// message named by the schema, its double and per-joint fields by number.
#[derive(Debug, Clone)]
pub struct Decoder {
    fields: BTreeMap<u32, (String, FieldKind)>,
}

impl Decoder {
    /// The decoder of message `schema_name` in the serialized `FileDescriptorSet` `data`, its
    /// per-joint fields mapped to positions in `joint_names` by name (else by number − 1).
    pub fn new(schema_name: &str, data: &[u8], joint_names: &[String]) -> Result<Self, String> {
        let set = FileDescriptorSet::decode(data)
            .map_err(|e| format!("the protobuf schema {schema_name} is not a FileDescriptorSet: {e}"))?;
        let (package, name) = schema_name.rsplit_once('.').unwrap_or(("", schema_name));
        let msg = set
            .file
            .iter()
            .filter(|f| f.package() == package)
            .flat_map(|f| f.message_type.iter())
            .find(|m| m.name() == name)
            .ok_or_else(|| format!("the protobuf schema has no message {schema_name}"))?;
        let names: Vec<String> = joint_names.iter().map(|n| field_name(n)).collect();
        let mut fields = BTreeMap::new();
        for f in &msg.field {
            let number = u32::try_from(f.number()).map_err(|_| format!("{schema_name}: bad field number"))?;
            let kind = match f.r#type() {
                Type::Double | Type::Float => FieldKind::Number,
                Type::Message => {
                    let nested_name = f.type_name().rsplit('.').next().unwrap_or_default();
                    let nested =
                        msg.nested_type.iter().find(|n| n.name() == nested_name).ok_or_else(|| {
                            format!("{schema_name}.{}: unknown type {}", f.name(), f.type_name())
                        })?;
                    let mut map = BTreeMap::new();
                    for jf in &nested.field {
                        let jn = u32::try_from(jf.number()).unwrap_or(0);
                        let idx = names
                            .iter()
                            .position(|n| n == jf.name())
                            .unwrap_or_else(|| usize::try_from(jn).unwrap_or(1).saturating_sub(1));
                        map.insert(jn, idx);
                    }
                    FieldKind::Joints(map)
                }
                other => {
                    return Err(format!(
                        "{schema_name}.{}: expected double, float or a per-joint message, got {other:?}",
                        f.name()
                    ))
                }
            };
            fields.insert(number, (f.name().to_string(), kind));
        }
        Ok(Self { fields })
    }

    /// The fields of one message, by name, in wire order (unknown fields skipped). An error for
    /// bytes that are not a message of this schema.
    pub fn decode(&self, mut data: &[u8]) -> Result<Vec<(&str, Value)>, String> {
        let mut out = Vec::new();
        while !data.is_empty() {
            let (number, wire) = key(&mut data)?;
            match (self.fields.get(&number), wire) {
                (Some((name, FieldKind::Number)), w @ (1 | 5)) => {
                    out.push((name.as_str(), Value::Number(number_of(&mut data, w)?)))
                }
                (Some((name, FieldKind::Joints(map))), 2) => {
                    let mut inner = bytes(&mut data)?;
                    let mut vals = Vec::new();
                    while !inner.is_empty() {
                        let (jn, w) = key(&mut inner)?;
                        if w == 1 || w == 5 {
                            let x = number_of(&mut inner, w)?;
                            if let Some(&i) = map.get(&jn) {
                                vals.push((i, x));
                            }
                        } else {
                            skip(&mut inner, w)?;
                        }
                    }
                    out.push((name.as_str(), Value::Joints(vals)));
                }
                (Some((name, _)), w) => return Err(format!("field {name}: unexpected wire type {w}")),
                (None, w) => skip(&mut data, w)?,
            }
        }
        Ok(out)
    }
}

const TRUNCATED: &str = "a protobuf message ends inside a field";

fn varint(data: &mut &[u8]) -> Result<u64, String> {
    prost::encoding::decode_varint(data).map_err(|e| format!("bad protobuf varint: {e}"))
}

fn key(data: &mut &[u8]) -> Result<(u32, u64), String> {
    let k = varint(data)?;
    let number = u32::try_from(k >> 3).map_err(|_| "bad protobuf field number".to_string())?;
    Ok((number, k & 7))
}

/// A double (wire type 1) or a float (wire type 5) as f64.
fn number_of(data: &mut &[u8], wire: u64) -> Result<f64, String> {
    if wire == 5 {
        let (b, rest) = data.split_first_chunk::<4>().ok_or(TRUNCATED)?;
        *data = rest;
        return Ok(f64::from(f32::from_le_bytes(*b)));
    }
    let (b, rest) = data.split_first_chunk::<8>().ok_or(TRUNCATED)?;
    *data = rest;
    Ok(f64::from_le_bytes(*b))
}

fn bytes<'a>(data: &mut &'a [u8]) -> Result<&'a [u8], String> {
    let n = usize::try_from(varint(data)?).map_err(|_| TRUNCATED.to_string())?;
    if n > data.len() {
        return Err(TRUNCATED.into());
    }
    let (b, rest) = data.split_at(n);
    *data = rest;
    Ok(b)
}

fn skip(data: &mut &[u8], wire: u64) -> Result<(), String> {
    let n = match wire {
        0 => return varint(data).map(|_| ()),
        1 => 8,
        2 => return bytes(data).map(|_| ()),
        5 => 4,
        w => return Err(format!("unsupported protobuf wire type {w}")),
    };
    if n > data.len() {
        return Err(TRUNCATED.into());
    }
    *data = data.get(n..).unwrap_or_default();
    Ok(())
}

#[cfg(test)]
#[allow(clippy::expect_used, clippy::indexing_slicing, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn a_message_round_trips_through_its_descriptor() {
        let names: Vec<String> = ["SR", "S-A", "1x"].iter().map(|s| s.to_string()).collect();
        let d =
            descriptor("exo.Rbf", &[("output", true), ("weight_norm", false)], &names, Precision::Float64);
        let dec = Decoder::new("exo.Rbf", &d, &names).expect("decoder");
        let mut buf = Vec::new();
        put_double(&mut buf, T_TAG, 0.25);
        put_joints(&mut buf, 2, [1.0, f64::NAN, -3.5].iter(), Precision::Float64);
        put_double(&mut buf, 3, 7.0);
        assert_eq!(buf.len(), 9 + joints_len(2, 3, Precision::Float64) + 9);
        let v = dec.decode(&buf).expect("decode");
        assert_eq!(v[0], ("t", Value::Number(0.25)));
        let Value::Joints(j) = &v[1].1 else { panic!("joints") };
        assert_eq!(v[1].0, "output");
        assert_eq!((j[0], j[2]), ((0, 1.0), (2, -3.5)));
        assert!(j[1].1.is_nan() && j[1].0 == 1);
        assert_eq!(v[2], ("weight_norm", Value::Number(7.0)));
        assert!(dec.decode(buf.get(..buf.len() - 3).expect("slice")).is_err());
    }

    #[test]
    fn a_float32_message_round_trips_with_its_values_rounded_and_t_exact() {
        let names: Vec<String> = ["SR", "SP"].iter().map(|s| s.to_string()).collect();
        let d =
            descriptor("exo.Rbf", &[("output", true), ("weight_norm", false)], &names, Precision::Float32);
        let set = FileDescriptorSet::decode(d.as_slice()).expect("set");
        let msg = &set.file[0].message_type[0];
        assert_eq!(msg.field[0].r#type(), Type::Double, "t stays a double");
        assert_eq!(msg.field[2].r#type(), Type::Float);
        assert!(msg.nested_type[0].field.iter().all(|f| f.r#type() == Type::Float));
        let dec = Decoder::new("exo.Rbf", &d, &names).expect("decoder");
        let t = 1_234.567_890_123;
        let (a, b, w) = (0.1_f64, -2.5_f64.sqrt(), 3.3e-9);
        let mut buf = Vec::new();
        put_double(&mut buf, T_TAG, t);
        put_joints(&mut buf, 2, [a, b].iter(), Precision::Float32);
        put_value(&mut buf, 3, w, Precision::Float32);
        assert_eq!(buf.len(), 9 + joints_len(2, 2, Precision::Float32) + 5);
        assert_eq!(joints_len(2, 2, Precision::Float32), 2 + 2 * 5);
        let v = dec.decode(&buf).expect("decode");
        assert_eq!(v[0], ("t", Value::Number(t)));
        let r = |x: f64| Precision::Float32.round(x);
        assert_eq!(v[1].1, Value::Joints(vec![(0, r(a)), (1, r(b))]));
        assert_eq!(v[2], ("weight_norm", Value::Number(r(w))));
        assert!(dec.decode(buf.get(..buf.len() - 2).expect("slice")).is_err());
    }

    #[test]
    fn the_one_byte_keys_match_prost_for_every_joint_count() {
        // The fast path (tags and lengths of one byte) and prost's varints agree, on both
        // sides of the one-byte limit (15 joints: length 135; tag 16: a two-byte key).
        for n in [1usize, 4, 14, 15, 16, 20] {
            let values: Vec<f64> = (0..n).map(|i| i as f64 * 0.5 - 1.0).collect();
            for tag in [2u32, 15, 16, 300] {
                let mut fast = Vec::new();
                put_joints(&mut fast, tag, values.iter(), Precision::Float64);
                let mut inner = Vec::new();
                for (j, x) in values.iter().enumerate() {
                    encode_key(u32::try_from(j + 1).expect("tag"), WireType::SixtyFourBit, &mut inner);
                    inner.extend_from_slice(&x.to_le_bytes());
                }
                let mut slow = Vec::new();
                encode_key(tag, WireType::LengthDelimited, &mut slow);
                encode_varint(inner.len() as u64, &mut slow);
                slow.extend_from_slice(&inner);
                assert_eq!(fast, slow, "{n} joints, tag {tag}");
                assert_eq!(fast.len(), joints_len(tag, n, Precision::Float64));
            }
        }
    }

    #[test]
    fn joint_names_become_protobuf_identifiers() {
        assert_eq!(field_name("S-A"), "S_A");
        assert_eq!(field_name("1x"), "_1x");
        assert_eq!(field_name(""), "_");
    }
}
