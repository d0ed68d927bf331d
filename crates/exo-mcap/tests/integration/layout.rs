//! The Foxglove layout shipped in docs/foxglove-layout.json (tracker issue 15, item 2) reads only
//! topics and fields exo writes, and its 3D panel follows the scene's root frame.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::ARM_JOINT_NAMES;
use exo_mcap::scene::{BASE_FRAME, SCENE_TOPIC};
use exo_mcap::{topic_of, STATUS_TOPIC, TOPICS};
use exo_sim::STEP_FIELDS;
use serde_json::Value;

fn layout() -> Value {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/foxglove-layout.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn every_plot_path_is_a_recorded_topic_field_and_joint() {
    let l = layout();
    let configs = l["configById"].as_object().unwrap();
    let mut paths = 0;
    for (id, c) in configs.iter().filter(|(id, _)| id.starts_with("Plot!")) {
        for s in c["paths"].as_array().unwrap() {
            let v = s["value"].as_str().unwrap();
            // /exo/<group>.<key>.<joint>
            let (topic, rest) = v.split_once('.').unwrap();
            let (key, joint) = rest.split_once('.').unwrap();
            let t = TOPICS.iter().find(|t| t.name == topic).unwrap_or_else(|| panic!("{id}: {topic}"));
            assert!(
                STEP_FIELDS.iter().any(|f| f.group == t.group && f.key == key)
                    || (t.group == "tracking" && key == "e"),
                "{id}: {topic} has no field {key}"
            );
            assert!(topic_of(t.group).is_some());
            assert!(ARM_JOINT_NAMES.contains(&joint), "{id}: no joint {joint}");
            paths += 1;
        }
    }
    assert_eq!(paths, 4 * 5, "q and q_d, torque, estimate and true, per joint");
    let three_d = &configs["3D!exo-arm"];
    assert_eq!(three_d["followTf"], BASE_FRAME);
    assert_eq!(three_d["topics"][SCENE_TOPIC]["visible"], true);
    assert_eq!(configs["RawMessages!exo-status"]["topicPath"], STATUS_TOPIC);
    // Every panel of the layout tree is configured.
    fn leaves(v: &Value, out: &mut Vec<String>) {
        match v {
            Value::String(s) => out.push(s.clone()),
            Value::Object(o) => {
                leaves(&o["first"], out);
                leaves(&o["second"], out);
            }
            _ => panic!("bad layout node {v}"),
        }
    }
    let mut ids = Vec::new();
    leaves(&l["layout"], &mut ids);
    assert_eq!(ids.len(), configs.len());
    assert!(ids.iter().all(|i| configs.contains_key(i)));
}
