//! The description files of tests/data/urdf (written for exo, in the style of real packages):
//! chain selection, locked joints, limits, merged fixed joints, and the messages.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{Matrix3, SVector, Vector3};
use exo_urdf::{
    import_text, parse_urdf, rpy_to_matrix, ChainDescription, ImportOptions, Text, UrdfError,
    CONTINUOUS_RANGE,
};

fn path(name: &str) -> String {
    format!("{}/../../tests/data/urdf/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn opts(base: Option<&str>, tip: Option<&str>) -> ImportOptions {
    ImportOptions { base_link: base.map(String::from), tip_link: tip.map(String::from), ..Default::default() }
}

fn load(name: &str, options: &ImportOptions) -> ChainDescription {
    parse_urdf(&path(name), options).unwrap_or_else(|e| panic!("{e}"))
}

fn fails(name: &str, options: &ImportOptions, parts: &[&str]) -> UrdfError {
    let err = parse_urdf(&path(name), options).expect_err("expected an error");
    for part in parts {
        assert!(err.message().contains(part), "{part:?} not in {err}");
    }
    err
}

#[test]
fn a_gripper_tree_ends_the_default_chain_at_the_branch_with_a_warning_listing_the_leaves() {
    let text = Text::from_path(std::path::Path::new(&path("desk_arm_gripper.urdf"))).unwrap();
    let imported = import_text(&text, &ImportOptions::default()).unwrap();
    // The same chain as with tip_link = the branching link.
    assert_eq!(imported.chain, load("desk_arm_gripper.urdf", &opts(None, Some("gripper_link"))));
    assert_eq!(imported.warnings.len(), 1);
    for part in [
        "desk_arm_gripper.urdf",
        "<link name=\"gripper_link\">",
        "branches",
        "tip_link",
        "'finger_left_link'",
        "'finger_right_link'",
        "(line ",
    ] {
        assert!(imported.warnings[0].contains(part), "{part:?} not in {}", imported.warnings[0]);
    }
    let beyond: Vec<(&str, f64)> =
        imported.merged.iter().filter(|m| m.beyond_tip).map(|m| (m.link.as_str(), m.mass)).collect();
    assert_eq!(beyond, [("finger_left_link", 0.015), ("finger_right_link", 0.015)]);
}

#[test]
fn the_arm_out_of_the_gripper_tree_with_package_meshes() {
    let chain = load("desk_arm_gripper.urdf", &opts(None, Some("gripper_link")));
    assert_eq!(chain.names, ["shoulder_pan", "shoulder_lift", "elbow", "wrist_pitch"]);
    // The gripper body (fixed) is merged into the wrist, and so are the fingers beyond the tip
    // (prismatic joints at 0).
    assert!((chain.joints[3].mass - (0.12 + 0.09 + 0.015 + 0.015)).abs() < 1e-15);
    assert_eq!(chain.joints[1].limits.lower, -1.8);
    assert_eq!(chain.joints[1].friction.viscous, 0.03);
    chain.to_chain::<4>().unwrap();
}

#[test]
fn a_prismatic_or_mimic_finger_in_the_chain_must_be_locked() {
    for tip in ["finger_left_link", "finger_right_link"] {
        fails(
            "desk_arm_gripper.urdf",
            &opts(None, Some(tip)),
            &["<joint name=\"finger_", "'prismatic'", "lock it", "another tip_link"],
        );
    }
    let mut o = opts(None, Some("finger_right_link"));
    o.locked = vec![("finger_right_joint".into(), 0.01)];
    let chain = load("desk_arm_gripper.urdf", &o);
    assert_eq!(chain.len(), 4);
    assert!((chain.joints[3].mass - (0.12 + 0.09 + 0.015)).abs() < 1e-15);
    o.locked = vec![("finger_right_joint".into(), 0.5)];
    fails("desk_arm_gripper.urdf", &o, &["locked", "'finger_right_joint'", "outside", "[0.0, 0.018]"]);
}

#[test]
fn a_mimic_joint_in_the_chain_is_refused_with_advice() {
    let xml = std::fs::read_to_string(path("desk_arm_gripper.urdf"))
        .unwrap()
        .replace("<limit lower=\"-1.6\" upper=\"1.6\" velocity=\"3.1\" effort=\"4.0\"/>", "<limit lower=\"-1.6\" upper=\"1.6\" velocity=\"3.1\" effort=\"4.0\"/><mimic joint=\"shoulder_lift\"/>");
    let err = parse_urdf(&xml, &opts(None, Some("gripper_link"))).unwrap_err();
    assert!(
        err.message().contains("<joint name=\"elbow\"> <mimic>") && err.message().contains("lock it"),
        "{err}"
    );
}

#[test]
fn seven_joints_with_rpy_frames_and_a_flange() {
    let chain = load("arm7_rpy.urdf", &ImportOptions::default());
    assert_eq!(chain.len(), 7);
    assert_eq!(chain.names[6], "arm7_joint7");
    assert_eq!(chain.joints[1].origin_rpy, Vector3::new(-core::f64::consts::FRAC_PI_2, 0.0, 0.0));
    assert!((chain.joints[6].mass - 0.75).abs() < 1e-15); // link 7 + the flange
                                                          // The inertial frame's rotation is applied: the principal moments are kept.
    let r = rpy_to_matrix(&Vector3::new(0.1, -0.2, 0.3));
    let expected = r * Matrix3::from_diagonal(&Vector3::new(0.70, 0.70, 0.009)) * r.transpose();
    assert!((chain.joints[0].inertia - expected).amax() < 1e-15);
    chain.to_chain::<7>().unwrap();
    let err = chain.to_chain::<4>().unwrap_err();
    assert!(err.message().contains("7 revolute joints"), "{err}");
}

#[test]
fn the_one_joint_elbow_exoskeleton_merges_its_fixed_parts() {
    let chain = load("elbow_exo.urdf", &ImportOptions::default());
    assert_eq!(chain.names, ["elbow_flexion"]);
    let j = &chain.joints[0];
    // Bodies in the joint frame, by hand: shell, strap (at z −0.2, yawed 0.4), grip (below it).
    let strap_rot = rpy_to_matrix(&Vector3::new(0.0, 0.0, 0.4));
    let bodies = [
        (0.45, Vector3::new(0.0, 0.0, -0.11), Matrix3::from_diagonal(&Vector3::new(0.0021, 0.0021, 0.0003))),
        (
            0.05,
            strap_rot * Vector3::new(0.01, 0.0, 0.0) + Vector3::new(0.0, 0.0, -0.2),
            strap_rot * Matrix3::from_diagonal(&Vector3::new(2e-5, 2e-5, 3e-5)) * strap_rot.transpose(),
        ),
        {
            let rot = strap_rot * rpy_to_matrix(&Vector3::new(core::f64::consts::FRAC_PI_2, 0.0, 0.0));
            let pos = strap_rot * Vector3::new(0.0, 0.0, -0.06) + Vector3::new(0.0, 0.0, -0.2);
            (
                0.12,
                rot * Vector3::new(0.0, 0.02, 0.0) + pos,
                rot * Matrix3::from_diagonal(&Vector3::new(6e-5, 2e-5, 6e-5)) * rot.transpose(),
            )
        },
    ];
    let m: f64 = bodies.iter().map(|b| b.0).sum();
    let c = bodies.iter().map(|b| b.1 * b.0).fold(Vector3::zeros(), |a, x| a + x) / m;
    assert!((j.mass - m).abs() < 1e-15, "the cuff belongs to the base");
    assert!((j.com - c).amax() < 1e-15);
    // M(q) of the one-joint chain is the inertia about the axis through the joint.
    let chain1 = chain.to_chain::<1>().unwrap();
    let about_joint: f64 =
        bodies.iter().map(|(mi, ci, ii)| ii[(1, 1)] + mi * (ci.x * ci.x + ci.z * ci.z)).sum();
    let q = SVector::<f64, 1>::new(0.7);
    assert!((chain1.mass_matrix(&q)[(0, 0)] - about_joint).abs() < 1e-14);
}

#[test]
fn one_arm_of_the_bilateral_tree() {
    fails(
        "bilateral_exo.urdf",
        &ImportOptions::default(),
        &["branches", "'left_handle'", "'right_handle'", "tip_link"],
    );
    let right = load("bilateral_exo.urdf", &opts(None, Some("right_handle")));
    assert_eq!(right.len(), 5);
    assert!(right.names.iter().all(|n| n.starts_with("right_")));
    assert_eq!(right.gravity, Vector3::new(0.0, 0.0, -9.81));
    right.to_chain::<5>().unwrap();
    // From the tilted shoulder base: gravity is expressed in that frame.
    let from_shoulder = load("bilateral_exo.urdf", &opts(Some("right_shoulder_base"), Some("right_handle")));
    let r = rpy_to_matrix(&Vector3::new(0.2, 0.0, -0.1));
    assert!((from_shoulder.gravity - r.transpose() * Vector3::new(0.0, 0.0, -9.81)).amax() < 1e-15);
    assert_eq!(from_shoulder.joints[1..], right.joints[1..]);
    // The wrist locked: four joints, the hand merged into the forearm at the locked angle.
    let mut o = opts(None, Some("right_handle"));
    o.locked = vec![("right_wrist_pronation".into(), 0.2)];
    let four = load("bilateral_exo.urdf", &o);
    assert_eq!(four.len(), 4);
    assert!((four.joints[3].mass - (1.1 + 0.5 + 0.2)).abs() < 1e-15);
    four.to_chain::<4>().unwrap();
    fails(
        "bilateral_exo.urdf",
        &opts(Some("left_hand"), Some("right_hand")),
        &["tip_link 'right_hand' is not below base_link 'left_hand'"],
    );
    fails("bilateral_exo.urdf", &opts(Some("pelvis"), None), &["base_link", "'pelvis'", "'torso'"]);
}

#[test]
fn continuous_joints_take_their_range_from_limits() {
    // Without `limits`, a continuous joint turns one turn about its zero, with a warning naming it.
    let text = Text::from_path(std::path::Path::new(&path("continuous_arm.urdf"))).unwrap();
    let imported = import_text(&text, &ImportOptions::default()).unwrap();
    let ranges: Vec<(f64, f64)> =
        imported.chain.joints.iter().map(|j| (j.limits.lower, j.limits.upper)).collect();
    assert_eq!(ranges, [CONTINUOUS_RANGE, (-1.5, 1.5), (-2.0, 2.0), CONTINUOUS_RANGE]);
    assert_eq!(imported.warnings.len(), 2, "{:?}", imported.warnings);
    for (warning, joint) in imported.warnings.iter().zip(["base_yaw", "wrist_roll"]) {
        for part in [
            "continuous_arm.urdf",
            &format!("<joint name=\"{joint}\"> (line "),
            "[-π, π]",
            &format!("limits={{'{joint}': (lower, upper)}}"),
            &format!("--limits {joint}=LOWER:UPPER"),
        ] {
            assert!(warning.contains(part), "{part:?} not in {warning}");
        }
    }
    let mut o = ImportOptions {
        limits: vec![
            ("base_yaw".into(), -3.0, 3.0),
            ("wrist_roll".into(), -6.0, 6.0),
            ("elbow".into(), -1.0, 1.5),
        ],
        ..Default::default()
    };
    let chain = load("continuous_arm.urdf", &o);
    assert_eq!(chain.names, ["base_yaw", "shoulder", "elbow", "wrist_roll"]);
    let ranges: Vec<(f64, f64)> = chain.joints.iter().map(|j| (j.limits.lower, j.limits.upper)).collect();
    assert_eq!(ranges, [(-3.0, 3.0), (-1.5, 1.5), (-1.0, 1.5), (-6.0, 6.0)]);
    assert_eq!(chain.joints[3].limits.effort, 5.0);
    o.limits.push(("wrist".into(), 0.0, 1.0));
    fails(
        "continuous_arm.urdf",
        &o,
        &["limits: 'wrist' is not a joint of the chain", "'base_yaw', 'shoulder', 'elbow', 'wrist_roll'"],
    );
    o.limits = vec![("elbow".into(), 1.0, -1.0)];
    fails("continuous_arm.urdf", &o, &["limits", "'elbow'", "lower < upper"]);
    let o = ImportOptions { locked: vec![("knee".into(), 0.0)], ..Default::default() };
    fails("continuous_arm.urdf", &o, &["locked: 'knee' is not a joint of the chain"]);
}

#[test]
fn a_xacro_file_is_refused_with_the_command_to_expand_it() {
    fails(
        "arm.urdf.xacro",
        &ImportOptions::default(),
        &["arm.urdf.xacro", "expand it with xacro first (xacro FILE > FILE.urdf)"],
    );
    let xml = std::fs::read_to_string(path("arm.urdf.xacro")).unwrap();
    let err = parse_urdf(&xml, &ImportOptions::default()).unwrap_err();
    assert!(err.message().starts_with("URDF string: ") && err.message().contains("xacro first"), "{err}");
}
