//! The arm in 3D (tracker issue 15, item 2): `/tf` transforms at the configured rate that
//! compose to the chain's forward kinematics, and `/exo/scene` entities sized from the model.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{exoskeleton_arm, Matrix3, SVector, Vector3, ARM_JOINT_NAMES};
use exo_mcap::integrity::{parse, Item};
use exo_mcap::scene::{quaternion, BASE_FRAME, SCENE_TOPIC, TF_TOPIC};
use exo_mcap::{read, Encoding, McapFile, Scene, DEFAULT_TF_PERIOD};
use exo_sim::Step;
use foxglove::schemas::{FrameTransforms, Pose, SceneUpdate, Vector3 as FgVector3};
use prost::Message as _;
use serde_json::{json, Value};

fn names() -> Vec<String> {
    ARM_JOINT_NAMES.iter().map(|s| s.to_string()).collect()
}

fn q_at(k: usize) -> SVector<f64, 4> {
    let t = k as f64 * 1e-3;
    SVector::<f64, 4>::new(0.5 * t.sin(), 0.3 + 0.2 * (2.0 * t).cos(), 0.8 * t, -0.4 * t)
}

fn step(k: usize) -> Step<4> {
    let mut s = Step { t: k as f64 * 1e-3, ..Step::default() };
    s.values[0] = Some(q_at(k));
    s.values[1] = Some(SVector::zeros());
    s
}

fn v3(v: Option<FgVector3>) -> Value {
    let v = v.unwrap();
    json!({"x": v.x, "y": v.y, "z": v.z})
}

fn pose(p: Option<Pose>) -> Value {
    let p = p.unwrap();
    let q = p.orientation.unwrap();
    json!({"position": v3(p.position), "orientation": {"x": q.x, "y": q.y, "z": q.z, "w": q.w}})
}

/// A protobuf message of the Foxglove SDK's types as the JSON encoding writes it.
fn proto_as_json(topic: &str, data: &[u8]) -> Value {
    if topic == TF_TOPIC {
        let m = FrameTransforms::decode(data).unwrap();
        let t: Vec<Value> = m
            .transforms
            .into_iter()
            .map(|t| {
                let ts = t.timestamp.unwrap();
                let r = t.rotation.unwrap();
                json!({
                    "timestamp": {"sec": ts.sec(), "nsec": ts.nsec()},
                    "parent_frame_id": t.parent_frame_id,
                    "child_frame_id": t.child_frame_id,
                    "translation": v3(t.translation),
                    "rotation": {"x": r.x, "y": r.y, "z": r.z, "w": r.w},
                })
            })
            .collect();
        json!({"transforms": t})
    } else {
        let m = SceneUpdate::decode(data).unwrap();
        let e: Vec<Value> = m
            .entities
            .into_iter()
            .map(|e| {
                let spheres: Vec<Value> =
                    e.spheres.into_iter().map(|s| json!({"pose": pose(s.pose), "size": v3(s.size)})).collect();
                let cylinders: Vec<Value> =
                    e.cylinders.into_iter().map(|c| json!({"pose": pose(c.pose), "size": v3(c.size)})).collect();
                json!({"frame_id": e.frame_id, "frame_locked": e.frame_locked, "spheres": spheres, "cylinders": cylinders})
            })
            .collect();
        json!({"entities": e})
    }
}

/// The messages of `topic` as JSON (protobuf ones decoded with the Foxglove SDK's types), with
/// their log times; checks the channel's encoding and schema name.
fn messages(bytes: &[u8], topic: &str, encoding: Encoding) -> Vec<(u64, Value)> {
    let items = parse("scene.mcap", bytes).unwrap().items;
    let (id, schema) = items
        .iter()
        .find_map(|i| match i {
            Item::Channel { id, topic: t, schema, encoding: e } if t == topic => {
                assert_eq!(e, encoding.name(), "{topic}");
                Some((*id, *schema))
            }
            _ => None,
        })
        .unwrap_or_else(|| panic!("no channel {topic}"));
    let want = if topic == TF_TOPIC { "foxglove.FrameTransforms" } else { "foxglove.SceneUpdate" };
    assert!(items
        .iter()
        .any(|i| matches!(i, Item::Schema { id, name, .. } if *id == schema && name == want)));
    items
        .into_iter()
        .filter_map(|i| match i {
            Item::Message { channel, log_time, data } if channel == id => Some((
                log_time,
                match encoding {
                    Encoding::Json => serde_json::from_slice(&data).unwrap(),
                    Encoding::Protobuf => proto_as_json(topic, &data),
                },
            )),
            _ => None,
        })
        .collect()
}

fn rot(q: &Value) -> Matrix3<f64> {
    let (x, y, z, w) = (
        q["x"].as_f64().unwrap(),
        q["y"].as_f64().unwrap(),
        q["z"].as_f64().unwrap(),
        q["w"].as_f64().unwrap(),
    );
    assert!(((x * x + y * y + z * z + w * w) - 1.0).abs() < 1e-12, "unit quaternion");
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - z * w),
        2.0 * (x * z + y * w),
        2.0 * (x * y + z * w),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - x * w),
        2.0 * (x * z - y * w),
        2.0 * (y * z + x * w),
        1.0 - 2.0 * (x * x + y * y),
    )
}

fn vec3(v: &Value) -> Vector3<f64> {
    Vector3::new(v["x"].as_f64().unwrap(), v["y"].as_f64().unwrap(), v["z"].as_f64().unwrap())
}

#[test]
fn transforms_compose_to_the_forward_kinematics_at_100_hz() {
    transforms_and_scene(Encoding::Protobuf);
}

#[test]
fn transforms_and_scene_in_json_too() {
    transforms_and_scene(Encoding::Json);
}

fn transforms_and_scene(encoding: Encoding) {
    let chain = exoskeleton_arm(1.75, 75.0).unwrap();
    let dir = std::env::temp_dir().join(format!("exo-mcap-scene-{}-{}", std::process::id(), encoding.name()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("scene.mcap");
    let p = p.to_str().unwrap();
    let mut f = McapFile::<4>::create(p, names(), None, Vec::new()).unwrap();
    f.set_epoch_ns(0).unwrap();
    f.set_encoding(encoding).unwrap();
    f.set_scene(Scene::new(chain, &names(), DEFAULT_TF_PERIOD).unwrap()).unwrap();
    for k in 0..1000 {
        f.write_step(&step(k)).unwrap();
    }
    assert!(f.set_scene(Scene::new(chain, &names(), 0.01).unwrap()).is_err(), "only before the first step");
    f.finish(Some(("ok", None, None))).unwrap();
    let bytes = std::fs::read(p).unwrap();

    let tf = messages(&bytes, TF_TOPIC, encoding);
    assert_eq!(tf.len(), 100, "1 s at 100 Hz");
    for (i, (log_time, msg)) in tf.iter().enumerate() {
        assert_eq!(*log_time, i as u64 * 10_000_000, "every 10 ms");
        let k = i * 10;
        let transforms = msg["transforms"].as_array().unwrap();
        assert_eq!(transforms.len(), 4);
        // Compose base → SR → SP → EP → WY and compare with link_poses.
        let poses = chain.link_poses(&q_at(k));
        let (mut r, mut pos) = (Matrix3::identity(), Vector3::zeros());
        for (j, tr) in transforms.iter().enumerate() {
            let parent = if j == 0 { BASE_FRAME } else { ARM_JOINT_NAMES[j - 1] };
            assert_eq!(tr["parent_frame_id"], parent);
            assert_eq!(tr["child_frame_id"], ARM_JOINT_NAMES[j]);
            assert_eq!(tr["timestamp"]["nsec"].as_u64().unwrap(), *log_time);
            pos += r * vec3(&tr["translation"]);
            r *= rot(&tr["rotation"]);
            assert!((r - poses[j].0).norm() < 1e-9, "rotation of {} at step {k}", ARM_JOINT_NAMES[j]);
            assert!((pos - poses[j].1).norm() < 1e-9, "origin of {} at step {k}", ARM_JOINT_NAMES[j]);
        }
    }

    let scene = messages(&bytes, SCENE_TOPIC, encoding);
    assert_eq!(scene.len(), 1, "at t = 0 (then every second)");
    let entities = scene[0].1["entities"].as_array().unwrap();
    assert_eq!(entities.len(), 4);
    let joints = chain.joints();
    let mut cylinders = 0;
    for (j, e) in entities.iter().enumerate() {
        assert_eq!(e["frame_id"], ARM_JOINT_NAMES[j]);
        assert_eq!(e["frame_locked"], true);
        let s = &e["spheres"][0]["size"];
        assert!(s["x"].as_f64().unwrap() > 0.0);
        let want = joints.get(j + 1).map_or((joints[j].com * 2.0).norm(), |n| n.origin_xyz.norm());
        if want < 1e-9 {
            // Two joints at one point (the shoulder): a sphere, no cylinder.
            assert_eq!(e["cylinders"].as_array().unwrap().len(), 0, "link {j}");
            continue;
        }
        cylinders += 1;
        let cyl = &e["cylinders"][0];
        let length = cyl["size"]["z"].as_f64().unwrap();
        assert!((length - want).abs() < 1e-12, "link {j}: length {length}, expected {want}");
        // The cylinder runs from the joint to the next one: its centre is half-way.
        let centre = vec3(&cyl["pose"]["position"]);
        let axis = rot(&cyl["pose"]["orientation"]) * Vector3::z();
        assert!((centre * 2.0 - axis * length).norm() < 1e-9, "link {j}");
        let d = cyl["size"]["x"].as_f64().unwrap();
        assert!((0.02..0.2).contains(&d), "link {j}: diameter {d} m");
    }

    assert!(cylinders >= 3, "upper arm, forearm and hand are drawn: {cylinders}");
    // The reader's steps are unchanged by the extra topics.
    let r = read(p).unwrap();
    assert_eq!(r.steps, 1000);
    assert_eq!(r.status, "ok");
}

#[test]
fn quaternions_of_awkward_rotations_are_unit_and_exact() {
    for (axis, angle) in [(Vector3::x(), std::f64::consts::PI), (Vector3::y(), -3.1), (Vector3::z(), 0.0)] {
        let a: Vector3<f64> = axis;
        let r = Matrix3::from_diagonal_element(angle.cos())
            + a.cross_matrix() * angle.sin()
            + a * a.transpose() * (1.0 - angle.cos());
        let [x, y, z, w] = quaternion(&r);
        let back = rot(&serde_json::json!({"x": x, "y": y, "z": z, "w": w}));
        assert!((back - r).norm() < 1e-12, "{axis:?} {angle}");
    }
}

#[test]
fn a_bad_scene_is_refused_naming_the_argument() {
    let chain = exoskeleton_arm(1.75, 75.0).unwrap();
    let e = Scene::new(chain, &names()[..3], 0.01).unwrap_err();
    assert!(e.starts_with("joint_names: expected 4 names, got 3"), "{e}");
    let e = Scene::new(chain, &names(), 0.0).unwrap_err();
    assert!(e.contains("transform period") && e.contains("got 0"), "{e}");
}
