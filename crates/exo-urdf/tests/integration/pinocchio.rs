//! M(q) and g(q) of the imported 1-, 5- and 7-joint chains against pinocchio's, stored in
//! golden/pinocchio_reference.json by golden/make_pinocchio_reference.py (pytest checks that the
//! stored file is what pinocchio computes today). The 4-joint chains are compared in pytest.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::SVector;
use exo_urdf::{parse_urdf, ChainDescription, ImportOptions};
use serde_json::Value;

const REFERENCE: &str = include_str!("../golden/pinocchio_reference.json");

fn check<const N: usize>(case: &str, description: &ChainDescription, samples: &[Value]) {
    let chain = description.to_chain::<N>().unwrap();
    for s in samples {
        let q =
            SVector::<f64, N>::from_iterator(s["q"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()));
        let m = chain.mass_matrix(&q);
        let g = chain.gravity(&q);
        let scale_m = m.amax().max(1e-300);
        let scale_g = g.amax().max(1e-300);
        for i in 0..N {
            let gi = s["g"][i].as_f64().unwrap();
            assert!((g[i] - gi).abs() <= 1e-9 * scale_g, "{case}: g[{i}] {} vs pinocchio {gi}", g[i]);
            for k in 0..N {
                let mik = s["M"][i][k].as_f64().unwrap();
                assert!(
                    (m[(i, k)] - mik).abs() <= 1e-9 * scale_m,
                    "{case}: M[{i},{k}] {} vs pinocchio {mik}",
                    m[(i, k)]
                );
            }
        }
    }
}

#[test]
fn one_five_and_seven_joint_chains_agree_with_pinocchio() {
    let reference: Value = serde_json::from_str(REFERENCE).unwrap();
    let cases = reference.as_object().unwrap();
    assert_eq!(cases.len(), 3);
    for (case, r) in cases {
        let path =
            format!("{}/../../tests/data/urdf/{}", env!("CARGO_MANIFEST_DIR"), r["file"].as_str().unwrap());
        let options =
            ImportOptions { tip_link: r["tip_link"].as_str().map(String::from), ..Default::default() };
        let description = parse_urdf(&path, &options).unwrap();
        let joints: Vec<&str> = r["joints"].as_array().unwrap().iter().map(|j| j.as_str().unwrap()).collect();
        assert_eq!(description.names, joints, "{case}");
        let samples = r["samples"].as_array().unwrap();
        assert_eq!(samples.len(), 5);
        match description.len() {
            1 => check::<1>(case, &description, samples),
            5 => check::<5>(case, &description, samples),
            7 => check::<7>(case, &description, samples),
            n => panic!("{case}: unexpected joint count {n}"),
        }
    }
}
