//! Export is byte-identical to the URDF that exo's Python `to_urdf` wrote (golden files made by
//! it before the export moved to Rust), and an export imports back to the same parameters.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{Friction, Joint, Limits, Matrix3, Vector3};
use exo_urdf::{parse_urdf, to_urdf, ChainDescription, ImportOptions};
use serde_json::Value;

const DEFAULT_ARM: &str = include_str!("../golden/default_arm.urdf");
const ODD: &str = include_str!("../golden/random_1_odd_names.urdf");
const ODD_JSON: &str = include_str!("../golden/random_1_odd_names.json");

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn v3(v: &Value) -> Vector3<f64> {
    Vector3::new(f(&v[0]), f(&v[1]), f(&v[2]))
}

/// The chain of a `{"names", "params"}` JSON file (the arrays of `ArmModel.params()`).
fn from_json(json: &Value) -> ChainDescription {
    let names: Vec<String> =
        json["names"].as_array().into_iter().flatten().filter_map(|n| n.as_str()).map(String::from).collect();
    let p = &json["params"];
    let joints = (0..names.len())
        .map(|i| Joint {
            origin_xyz: v3(&p["origin_xyz"][i]),
            origin_rpy: v3(&p["origin_rpy"][i]),
            axis: v3(&p["axis"][i]),
            mass: f(&p["mass"][i]),
            com: v3(&p["com"][i]),
            inertia: Matrix3::from_fn(|r, c| f(&p["inertia"][i][r][c])),
            limits: Limits {
                lower: f(&p["lower"][i]),
                upper: f(&p["upper"][i]),
                velocity: f(&p["velocity"][i]),
                effort: f(&p["effort"][i]),
            },
            friction: Friction {
                viscous: f(&p["viscous"][i]),
                coulomb: f(&p["coulomb"][i]),
                coulomb_velocity: f(&p["coulomb_velocity"][i]),
            },
        })
        .collect();
    ChainDescription { names, joints, gravity: v3(&p["gravity"]) }
}

#[test]
fn export_matches_the_python_golden_file_byte_for_byte() {
    let json: Value = serde_json::from_str(ODD_JSON).unwrap();
    let chain = from_json(&json);
    let name = json["name"].as_str().unwrap();
    let xml = to_urdf(&chain, name).unwrap();
    assert_eq!(xml, ODD);
}

#[test]
fn golden_files_import_exactly_and_export_unchanged() {
    let chain = parse_urdf(DEFAULT_ARM, &ImportOptions::default()).unwrap();
    assert_eq!(chain.names, exo_core::ARM_JOINT_NAMES);
    assert_eq!(to_urdf(&chain, "exo_arm").unwrap(), DEFAULT_ARM);
    // Escaped names (& < " > tab) and extreme numbers (1e+16, 1e-05, -0.0) come back exactly.
    let json: Value = serde_json::from_str(ODD_JSON).unwrap();
    let expected = from_json(&json);
    let mut back = parse_urdf(ODD, &ImportOptions::default()).unwrap();
    // The import normalises an axis whose norm rounds to other than 1 (as the Python import did).
    for (b, e) in back.joints.iter_mut().zip(&expected.joints) {
        assert!((b.axis - e.axis).amax() < 1e-15);
        b.axis = e.axis;
    }
    assert_eq!(back, expected);
    assert!(back.joints[0].com.y.is_sign_negative());
}

#[test]
fn export_refuses_repeated_names() {
    let mut chain = parse_urdf(DEFAULT_ARM, &ImportOptions::default()).unwrap();
    chain.names[1] = "SR".into();
    let err = to_urdf(&chain, "x").unwrap_err();
    assert!(err.message().contains("unique"), "{err}");
}

#[test]
fn to_chain_checks_the_joint_count() {
    let chain = parse_urdf(DEFAULT_ARM, &ImportOptions::default()).unwrap();
    assert!(chain.to_chain::<4>().is_ok());
    let err = chain.to_chain::<5>().unwrap_err();
    assert!(err.message().contains("4 revolute joints") && err.message().contains("expected 5"), "{err}");
}
