//! Writes `steps` steps of every field (all per-step channels, `/tf` at 100 Hz and the scene)
//! with [`McapFile`] on this thread and prints the file's bytes per step: the program whose
//! instructions per step callgrind counts (docs/performance.md, "MCAP recording"; a count,
//! unlike a time, does not depend on what else the machine runs):
//!
//!     cargo build --release -p exo-mcap --example write_cost
//!     valgrind --tool=callgrind --toggle-collect='*write_step*' --callgrind-out-file=/tmp/cg.out \
//!         target/release/examples/write_cost protobuf 12000 /tmp/cost.mcap [float64|float32]
//!
//! then divide the "Collected" count by the steps (12 000).

use exo_core::{exoskeleton_arm, SVector, ARM_JOINT_NAMES};
use exo_mcap::{Encoding, McapFile, Precision, Scene, DEFAULT_TF_PERIOD};
use exo_sim::Step;

/// Step `k` of a smooth made-up run at 1 kHz (every field present).
fn step(k: usize) -> Step<4> {
    let t = k as f64 * 1e-3;
    let mut s = Step { t, ..Step::default() };
    for (i, v) in s.values.iter_mut().enumerate() {
        *v = Some(SVector::<f64, 4>::from_fn(|j, _| (t * (1.0 + j as f64) + i as f64).sin() * 0.7));
    }
    s
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: write_cost <protobuf|json> <steps> <out.mcap> [float64|float32]";
    let (Some(enc), Some(steps), Some(path)) = (args.get(1), args.get(2), args.get(3)) else {
        return Err(usage.into());
    };
    let encoding = Encoding::parse(enc)?;
    let precision = args.get(4).map_or(Ok(Precision::Float64), |p| Precision::parse(p))?;
    let steps: usize = steps.parse().map_err(|e| format!("steps: expected a count, got {steps:?}: {e}"))?;
    let names: Vec<String> = ARM_JOINT_NAMES.iter().map(|s| s.to_string()).collect();
    let chain = exoskeleton_arm(1.75, 75.0).map_err(|e| format!("{e:?}"))?;
    let mut f = McapFile::<4>::create(path, names.clone(), None, Vec::new())?;
    f.set_encoding(encoding)?;
    f.set_precision(precision)?;
    f.set_scene(Scene::new(chain, &names, DEFAULT_TF_PERIOD)?)?;
    for k in 0..steps {
        f.write_step(&step(k))?;
    }
    f.finish(Some(("ok", None, None)))?;
    let bytes = std::fs::metadata(path).map_err(|e| format!("{path}: {e}"))?.len();
    println!(
        "{enc} {}: {steps} steps, {:.1} bytes per step",
        precision.name(),
        bytes as f64 / steps.max(1) as f64
    );
    Ok(())
}
