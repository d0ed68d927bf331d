//! The lab's own robot in Foxglove (issue 29, item 7): `foxglove.JointStates` on
//! `/joint_states` with every transform (each joint by name: position, velocity, applied
//! torque), and the description file kept as given on `/robot_description`, once, at the start.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{exoskeleton_arm, SVector, ARM_JOINT_NAMES};
use exo_mcap::integrity::{parse, Item};
use exo_mcap::scene::{DESCRIPTION_SCHEMA_NAME, DESCRIPTION_TOPIC, JOINT_STATES_TOPIC};
use exo_mcap::{Encoding, McapFile, Scene, DEFAULT_TF_PERIOD};
use exo_sim::Step;
use foxglove::schemas::JointStates;
use prost::Message as _;
use serde_json::Value;

/// A URDF fragment with what a lab's file has: a `package://` mesh path, a comment, quotes,
/// non-ASCII text and newlines (the test checks the text comes back byte for byte).
const URDF: &str = "<?xml version=\"1.0\"?>\n<!-- Lab's arm: \"v2\" — ±5° -->\n<robot name=\"lab\">\n  <link name=\"base\"><visual><geometry><mesh filename=\"package://lab_arm/meshes/base.stl\"/></geometry></visual></link>\n</robot>\n";

fn names() -> Vec<String> {
    ARM_JOINT_NAMES.iter().map(|s| s.to_string()).collect()
}

fn values(k: usize) -> [SVector<f64, 4>; 3] {
    let t = k as f64 * 1e-3;
    [
        SVector::<f64, 4>::new(0.5 * t.sin(), 0.3, 0.8 * t, -0.4 * t),
        SVector::<f64, 4>::new(0.5 * t.cos(), 0.0, 0.8, -0.4),
        SVector::<f64, 4>::new(1.0 + t, -2.0, 0.5 * t, 0.01),
    ]
}

/// Writes 0.2 s at 1 kHz with q, q̇ and the applied torque, and returns the file.
fn recording(encoding: Encoding, name: &str) -> Vec<u8> {
    let dir = std::env::temp_dir().join(format!("exo-joint-states-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("run.mcap");
    let p = p.to_str().unwrap();
    let mut f = McapFile::<4>::create(p, names(), None, Vec::new()).unwrap();
    f.set_epoch_ns(0).unwrap();
    f.set_encoding(encoding).unwrap();
    let chain = exoskeleton_arm::<f64>(1.75, 75.0).unwrap();
    f.set_scene(Scene::new(chain, &names(), DEFAULT_TF_PERIOD).unwrap()).unwrap();
    f.set_description(URDF.to_string()).unwrap();
    for k in 0..200 {
        let [q, qd, tau] = values(k);
        let mut s = Step { t: k as f64 * 1e-3, ..Step::default() };
        s.values[0] = Some(q);
        s.values[1] = Some(qd);
        s.values[5] = Some(tau);
        f.write_step(&s).unwrap();
    }
    assert!(f.set_description(URDF.into()).is_err(), "only before the first step");
    f.finish(Some(("ok", None, None))).unwrap();
    std::fs::read(p).unwrap()
}

/// The messages of `topic`: (log time, payload), and the channel's schema name and encoding.
fn channel(bytes: &[u8], topic: &str) -> (Vec<(u64, Vec<u8>)>, String, String) {
    let items = parse("run.mcap", bytes).unwrap().items;
    let (id, schema, encoding) = items
        .iter()
        .find_map(|i| match i {
            Item::Channel { id, topic: t, schema, encoding } if t == topic => {
                Some((*id, *schema, encoding.clone()))
            }
            _ => None,
        })
        .unwrap_or_else(|| panic!("no channel {topic}"));
    let name = items
        .iter()
        .find_map(|i| match i {
            Item::Schema { id, name, .. } if *id == schema => Some(name.clone()),
            _ => None,
        })
        .unwrap();
    let messages = items
        .into_iter()
        .filter_map(|i| match i {
            Item::Message { channel, log_time, data } if channel == id => Some((log_time, data)),
            _ => None,
        })
        .collect();
    (messages, name, encoding)
}

fn joint_states_and_description(encoding: Encoding) {
    let bytes = recording(encoding, encoding.name());
    let (msgs, schema, enc) = channel(&bytes, JOINT_STATES_TOPIC);
    assert_eq!(schema, "foxglove.JointStates");
    assert_eq!(enc, encoding.name());
    assert_eq!(msgs.len(), 20, "with the transforms: 0.2 s at 100 Hz");
    for (i, (log_time, data)) in msgs.iter().enumerate() {
        let k = i * 10;
        assert_eq!(*log_time, k as u64 * 1_000_000);
        let [q, qd, tau] = values(k);
        let rows: Vec<(String, f64, f64, f64)> = match encoding {
            Encoding::Protobuf => {
                let m = JointStates::decode(data.as_slice()).unwrap();
                let ts = m.timestamp.unwrap();
                assert_eq!(u64::from(ts.sec()) * 1_000_000_000 + u64::from(ts.nsec()), *log_time);
                m.joints
                    .into_iter()
                    .map(|j| (j.name, j.position.unwrap(), j.velocity.unwrap(), j.effort.unwrap()))
                    .collect()
            }
            Encoding::Json => {
                let v: Value = serde_json::from_slice(data).unwrap();
                assert_eq!(v["timestamp"]["nsec"].as_u64().unwrap(), *log_time);
                v["joints"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|j| {
                        let f = |key: &str| j[key].as_f64().unwrap();
                        (j["name"].as_str().unwrap().to_string(), f("position"), f("velocity"), f("effort"))
                    })
                    .collect()
            }
        };
        assert_eq!(rows.len(), 4);
        for (j, (name, p, v, e)) in rows.into_iter().enumerate() {
            assert_eq!(name, ARM_JOINT_NAMES[j]);
            assert_eq!((p, v, e), (q[j], qd[j], tau[j]), "joint {name} at step {k}");
        }
    }
    let (msgs, schema, enc) = channel(&bytes, DESCRIPTION_TOPIC);
    assert_eq!((schema.as_str(), enc.as_str()), (DESCRIPTION_SCHEMA_NAME, "json"));
    assert_eq!(msgs.len(), 1, "once, at the start");
    assert_eq!(msgs[0].0, 0);
    let v: Value = serde_json::from_slice(&msgs[0].1).unwrap();
    assert_eq!(v["data"].as_str().unwrap(), URDF, "the description as given, byte for byte");
}

#[test]
fn joint_states_and_the_description_in_protobuf() {
    joint_states_and_description(Encoding::Protobuf);
}

#[test]
fn joint_states_and_the_description_in_json() {
    joint_states_and_description(Encoding::Json);
}
