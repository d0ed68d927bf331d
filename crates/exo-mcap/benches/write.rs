//! The writer's cost per control step (tracker issue 15, item 6): McapFile::write_step of a
//! step with every field (all channels, zstd level 1, 100 ms chunks), in protobuf (the default)
//! and JSON, without and with the 3D scene (transforms at 100 Hz). McapFile writes on the calling thread, so this is the
//! writer thread's CPU per step. Also prints the file's bytes per step.
//!
//!     cargo bench -p exo-mcap --bench write

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic, missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use exo_core::{exoskeleton_arm, SVector, ARM_JOINT_NAMES};
use exo_mcap::{Encoding, McapFile, Scene, DEFAULT_TF_PERIOD};
use exo_sim::Step;

fn step(k: usize) -> Step<4> {
    let t = k as f64 * 1e-3;
    let mut s = Step { t, ..Step::default() };
    for (i, v) in s.values.iter_mut().enumerate() {
        *v = Some(SVector::<f64, 4>::from_fn(|j, _| (t * (1.0 + j as f64) + i as f64).sin() * 0.7));
    }
    s
}

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("exo-mcap-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let names: Vec<String> = ARM_JOINT_NAMES.iter().map(|s| s.to_string()).collect();
    let chain = exoskeleton_arm(1.75, 75.0).unwrap();
    let mut g = c.benchmark_group("mcap_write_step");
    for (encoding, scene) in [
        (Encoding::Json, false),
        (Encoding::Json, true),
        (Encoding::Protobuf, false),
        (Encoding::Protobuf, true),
    ] {
        let what = if scene { "all channels + scene at 100 Hz" } else { "all channels" };
        let label = format!("{}: {what}", encoding.name());
        let p = dir.join(format!("bench-{}-{scene}.mcap", encoding.name()));
        let p = p.to_str().unwrap().to_string();
        let open = || {
            let mut f = McapFile::<4>::create(&p, names.clone(), None, Vec::new()).unwrap();
            f.set_encoding(encoding).unwrap();
            if scene {
                f.set_scene(Scene::new(chain, &names, DEFAULT_TF_PERIOD).unwrap()).unwrap();
            }
            f
        };
        let mut f = open();
        let mut k = 0usize;
        g.bench_function(&label, |b| {
            b.iter(|| {
                f.write_step(&step(k)).unwrap();
                k += 1;
            })
        });
        f.finish(None).unwrap();
        // Bytes per step of a 20 s run.
        let mut f = open();
        for k in 0..20_000 {
            f.write_step(&step(k)).unwrap();
        }
        f.finish(Some(("ok", None, None))).unwrap();
        let bytes = std::fs::metadata(&p).unwrap().len();
        println!("{label}: {:.0} bytes per step (20 s at 1 kHz)", bytes as f64 / 20_000.0);
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
