//! Recording at f32 (`McapFile::set_precision`): every per-step value reads back as its nearest
//! f32 in both encodings, `t` stays exact, the metadata says so, and the file is smaller.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]
use std::path::PathBuf;

use exo_core::SVector;
use exo_mcap::{read, Encoding, McapFile, Precision, Recorder};
use exo_sim::{Step, STEP_FIELDS};

fn path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-mcap-precision-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn names() -> Vec<String> {
    ["SR", "SP"].iter().map(|s| s.to_string()).collect()
}

/// Step k at dt = 1 ms, every field set, values that f32 cannot hold exactly.
fn step(k: usize) -> Step<2> {
    let t = k as f64 * 1e-3 + 1234.5;
    let mut s = Step { t, ..Step::default() };
    for (i, v) in s.values.iter_mut().enumerate() {
        let x = (t * (1.0 + i as f64)).sin() / 3.0;
        *v = Some(SVector::<f64, 2>::new(x, -x * 1e-20));
    }
    s
}

fn write(p: &str, encoding: Encoding, precision: Precision, n: usize) {
    let mut f = McapFile::<2>::create(p, names(), None, Vec::new()).unwrap();
    f.set_encoding(encoding).unwrap();
    f.set_precision(precision).unwrap();
    assert_eq!(f.precision(), precision);
    for k in 0..n {
        f.write_step(&step(k)).unwrap();
    }
    f.finish(Some(("ok", None, None))).unwrap();
}

#[test]
fn float32_values_read_back_rounded_in_both_encodings() {
    let n = 300;
    for encoding in [Encoding::Protobuf, Encoding::Json] {
        let file = |precision: Precision| {
            let p = path(&format!("{}-{}.mcap", precision.name(), encoding.name()));
            let p = p.to_str().unwrap().to_string();
            write(&p, encoding, precision, n);
            read(&p).unwrap()
        };
        // The f64 file reads back bit for bit (roundtrip.rs): the reference for the f32 one.
        let (exact, r) = (file(Precision::Float64), file(Precision::Float32));
        assert_eq!(r.steps, n);
        assert_eq!(r.metadata.get("precision").map(String::as_str), Some("float32"));
        let t: Vec<f64> = (0..n).map(|k| step(k).t).collect();
        assert_eq!(r.t, t, "t stays an f64 ({})", encoding.name());
        assert_eq!(r.columns.len(), STEP_FIELDS.len());
        for ((f, got), (g, want)) in r.columns.iter().zip(&exact.columns) {
            assert_eq!(f.name, g.name);
            assert_eq!(got.len(), want.len(), "{}", f.name);
            let rounded = want.iter().map(|&x| Precision::Float32.round(x));
            assert!(got.iter().zip(rounded).all(|(a, b)| a.to_bits() == b.to_bits()), "{}", f.name);
            assert!(got.iter().zip(want).any(|(a, b)| a != b), "{}: f32 rounds something", f.name);
        }
    }
}

#[test]
fn float32_files_are_smaller_and_float64_is_the_default() {
    let n = 2000;
    let size = |encoding: Encoding, precision: Precision| {
        let p = path(&format!("size-{}-{}.mcap", encoding.name(), precision.name()));
        let p = p.to_str().unwrap();
        write(p, encoding, precision, n);
        std::fs::metadata(p).unwrap().len()
    };
    for encoding in [Encoding::Protobuf, Encoding::Json] {
        let (f64_bytes, f32_bytes) = (size(encoding, Precision::Float64), size(encoding, Precision::Float32));
        assert!(
            f32_bytes * 10 < f64_bytes * 9,
            "{}: {f32_bytes} B at f32, {f64_bytes} B at f64",
            encoding.name()
        );
    }
    let p = path("default.mcap");
    let p = p.to_str().unwrap();
    let f = McapFile::<2>::create(p, names(), None, Vec::new()).unwrap();
    assert_eq!(f.precision(), Precision::Float64);
    drop(f);
    assert_eq!(read(p).unwrap().metadata.get("precision").map(String::as_str), Some("float64"));
}

#[test]
fn the_precision_is_set_before_the_first_step_only() {
    let p = path("late.mcap");
    let p = p.to_str().unwrap();
    let mut f = McapFile::<2>::create(p, names(), None, Vec::new()).unwrap();
    f.write_step(&step(0)).unwrap();
    let e = f.set_precision(Precision::Float32).unwrap_err();
    assert!(e.contains("set_precision") && e.contains("before the first step"), "{e}");
    let mut r =
        Recorder::<2>::create(path("late-rec.mcap").to_str().unwrap(), names(), None, Vec::new()).unwrap();
    r.set_precision(Precision::Float32).unwrap();
    r.write_step(&step(0)).unwrap();
    let e = r.set_precision(Precision::Float64).unwrap_err();
    assert!(e.contains("set_precision") && e.contains("before the first step"), "{e}");
    r.finish(Some(("ok", None, None))).unwrap();
    assert_eq!(read(path("late-rec.mcap").to_str().unwrap()).unwrap().metadata["precision"], "float32");
}

#[test]
fn the_writer_owns_the_precision_entry() {
    let p = path("bad-meta.mcap");
    let p = p.to_str().unwrap();
    let meta = std::collections::BTreeMap::from([("precision".to_string(), "float16".to_string())]);
    let mut f = McapFile::<2>::create(p, names(), Some(meta), Vec::new()).unwrap();
    // The writer's own entry replaces a caller's: the metadata always says how values are stored.
    f.write_step(&step(0)).unwrap();
    f.finish(Some(("ok", None, None))).unwrap();
    assert_eq!(read(p).unwrap().metadata["precision"], "float64");
}
