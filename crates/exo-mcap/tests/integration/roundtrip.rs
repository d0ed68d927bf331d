//! The MCAP writer and reader: bit-for-bit round trip, chunk flushing, truncated and killed files.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]
use std::collections::BTreeMap;
use std::path::PathBuf;

use exo_core::SVector;
use exo_mcap::{read, read_bytes, Extra, McapFile, Recorder, FLUSH_PERIOD_NS};
use exo_sim::{FieldShape, Step, FIELD_COUNT, STEP_FIELDS};

const NAMES: [&str; 3] = ["A", "B\"quoted", "C"];

fn path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-mcap-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn names() -> Vec<String> {
    NAMES.iter().map(|s| s.to_string()).collect()
}

/// Step k at dt = 1 ms with every field set to awkward values (shortest round trip matters).
fn step(k: usize) -> Step<3> {
    let mut s = Step { t: k as f64 * 1e-3, ..Step::default() };
    for (i, v) in s.values.iter_mut().enumerate() {
        let x = (k as f64 + 1.0) * 0.1 + i as f64 / 3.0;
        *v = Some(SVector::<f64, 3>::new(x, -x * 1e-300, std::f64::consts::PI * x));
    }
    s
}

fn column<'a>(r: &'a exo_mcap::Recording, name: &str) -> &'a [f64] {
    &r.columns.iter().find(|(f, _)| f.name == name).unwrap_or_else(|| panic!("{name} missing")).1
}

#[test]
fn round_trip_is_bit_for_bit() {
    let p = path("roundtrip.mcap");
    let p = p.to_str().unwrap();
    let meta = BTreeMap::from([("controller".to_string(), "rbfnn_dob".to_string())]);
    let mut f = McapFile::<3>::create(
        p,
        names(),
        Some(meta),
        vec![("a.txt".into(), "text/plain".into(), b"hi".to_vec())],
    )
    .unwrap();
    let n = 250;
    for k in 0..n {
        f.write_step(&step(k)).unwrap();
        if k % 100 == 0 {
            f.write_extra(
                k as f64 * 1e-3,
                &[
                    ("gain".into(), vec![k as f64 / 7.0], true),
                    ("row".into(), vec![1.0, 2.0, 3.0, 4.0], false),
                ],
            )
            .unwrap();
        }
    }
    f.finish(Some(("diverged", Some("a reason"), Some(0.249)))).unwrap();
    let r = read(p).unwrap();
    assert!(!r.truncated);
    assert_eq!(r.steps, n);
    assert_eq!(r.status, "diverged");
    assert_eq!(r.reason.as_deref(), Some("a reason"));
    assert_eq!(r.diverged_at, Some(0.249));
    assert_eq!(r.joint_names, names());
    assert_eq!(r.metadata.get("controller").map(String::as_str), Some("rbfnn_dob"));
    assert_eq!(r.metadata.get("format").map(String::as_str), Some(exo_mcap::FORMAT));
    assert_eq!(r.attachments, vec![("a.txt".to_string(), "text/plain".to_string(), b"hi".to_vec())]);
    assert_eq!(r.columns.len(), FIELD_COUNT, "every field of the schema comes back");
    let t: Vec<f64> = (0..n).map(|k| step(k).t).collect();
    assert_eq!(r.t, t);
    for (i, f) in STEP_FIELDS.iter().enumerate() {
        let want: Vec<f64> = (0..n)
            .flat_map(|k| {
                let v = step(k).values[i].unwrap();
                match f.shape {
                    FieldShape::PerJoint => v.as_slice().to_vec(),
                    FieldShape::Scalar => vec![v[0]],
                }
            })
            .collect();
        let got = column(&r, f.name);
        assert_eq!(got.len(), want.len(), "{}", f.name);
        for (a, b) in got.iter().zip(&want) {
            assert_eq!(a.to_bits(), b.to_bits(), "{}", f.name);
        }
    }
    assert_eq!(r.extra_t, vec![0.0, 0.1, 0.2]);
    assert_eq!(r.extra.get("gain"), Some(&Extra::Scalar(vec![0.0, 100.0 / 7.0, 200.0 / 7.0])));
    assert!(matches!(r.extra.get("row"), Some(Extra::Rows { width: 4, .. })));
}

#[test]
fn chunks_are_flushed_every_100_ms_of_simulated_time() {
    let p = path("flush.mcap");
    let p = p.to_str().unwrap();
    let mut f = McapFile::<3>::create(p, names(), None, Vec::new()).unwrap();
    assert_eq!(FLUSH_PERIOD_NS, 100_000_000);
    for k in 0..2500 {
        f.write_step(&step(k)).unwrap();
    }
    // Still open: what is on disk is the chunks closed every 100 ms up to t = 2.4 s (and what
    // the compressor already wrote of the open chunk).
    let r = read_bytes(p, &std::fs::read(p).unwrap()).unwrap();
    assert!(r.truncated);
    assert_eq!(r.status, "truncated");
    assert!((2400..2500).contains(&r.steps), "the steps before the flush at t = 2.4 s: {}", r.steps);
    assert_eq!(column(&r, "q").len(), r.steps * 3);
    f.finish(None).unwrap();
    let r = read(p).unwrap();
    assert!(!r.truncated);
    assert_eq!(r.steps, 2500);
}

#[test]
fn a_truncated_file_reads_its_complete_chunks() {
    let p = path("cut.mcap");
    let ps = p.to_str().unwrap();
    let mut f = McapFile::<3>::create(ps, names(), None, Vec::new()).unwrap();
    for k in 0..3500 {
        f.write_step(&step(k)).unwrap();
    }
    f.finish(Some(("ok", None, None))).unwrap();
    let full = std::fs::read(&p).unwrap();
    let r = read_bytes(ps, &full[..full.len() * 2 / 3]).unwrap();
    assert!(r.truncated);
    assert!(r.steps >= 1000 && r.steps < 3500, "steps {}", r.steps);
    let whole = read(ps).unwrap();
    assert_eq!(column(&r, "tau"), &column(&whole, "tau")[..r.steps * 3]);
    // Not MCAP at all, and MCAP that is not exo's, are errors naming the path.
    let e = read_bytes(ps, b"hello, not an mcap file").unwrap_err();
    assert!(e.starts_with("path: ") && e.contains("not an MCAP file"), "{e}");
    let e = read("/nonexistent/exo.mcap").unwrap_err();
    assert!(e.contains("cannot read"), "{e}");
}

#[test]
fn a_killed_writer_leaves_the_flushed_steps_readable() {
    let p = path("killed.mcap");
    let ps = p.to_str().unwrap();
    let mut rec = Recorder::<3>::create(ps, names(), None, Vec::new()).unwrap();
    for k in 0..1500 {
        rec.write_step(&step(k)).unwrap();
    }
    let mut f =
        McapFile::<3>::create(path("killed2.mcap").to_str().unwrap(), names(), None, Vec::new()).unwrap();
    for k in 0..1500 {
        f.write_step(&step(k)).unwrap();
    }
    // The process "dies": no finish, no drop (nothing more is written by this writer).
    std::mem::forget(f);
    let r = read(path("killed2.mcap").to_str().unwrap()).unwrap();
    assert!(r.truncated);
    assert!((1400..1500).contains(&r.steps), "steps {}", r.steps);
    // The threaded recorder finishes on drop: the same steps, completely.
    drop(rec);
    let r = read(ps).unwrap();
    assert!(!r.truncated);
    assert_eq!(r.steps, 1500);
}

#[test]
fn a_step_recording_other_fields_than_the_first_is_refused() {
    let p = path("layout.mcap");
    let mut rec = Recorder::<3>::create(p.to_str().unwrap(), names(), None, Vec::new()).unwrap();
    rec.write_step(&step(0)).unwrap();
    let mut s = step(1);
    s.values[FIELD_COUNT - 1] = None;
    let e = rec.write_step(&s).unwrap_err();
    assert!(e.contains("every step must record the same quantities") && e.contains("weight_norm"), "{e}");
    rec.finish(Some(("ok", None, None))).unwrap();
}
