//! Logs that survive crashes and corruption (tracker issue 15, item 5): single-bit flips never
//! read back as "ok" with different data, a killed writer leaves its flushed steps and the
//! metadata, and a full disk is a named error.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};

use exo_core::SVector;
use exo_mcap::{is_no_space, read, read_bytes, McapFile, Recorder, Recording};
use exo_sim::Step;

const NAMES: [&str; 4] = ["SR", "SA", "SF", "EF"];

fn path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-mcap-integrity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn names() -> Vec<String> {
    NAMES.iter().map(|s| s.to_string()).collect()
}

/// Step k at 1 kHz, every field set to a smooth, distinct value.
fn step(k: usize) -> Step<4> {
    let t = k as f64 * 1e-3;
    let mut s = Step { t, ..Step::default() };
    for (i, v) in s.values.iter_mut().enumerate() {
        *v = Some(SVector::<f64, 4>::from_fn(|j, _| {
            (t * (1.0 + j as f64) + i as f64).sin() * (1.0 + i as f64) + 0.25 * j as f64
        }));
    }
    s
}

/// A finished log of `steps` steps with metadata, an attachment, extra values and a status.
fn finished_log(name: &str, steps: usize) -> (PathBuf, Vec<u8>, Recording) {
    let p = path(name);
    let meta = BTreeMap::from([("controller".to_string(), "rbfnn_dob".to_string())]);
    let attach = vec![("arm.urdf".to_string(), "text/xml".to_string(), b"<robot name=\"arm\"/>".to_vec())];
    let mut f = McapFile::<4>::create(p.to_str().unwrap(), names(), Some(meta), attach).unwrap();
    for k in 0..steps {
        f.write_step(&step(k)).unwrap();
        if k % 500 == 0 {
            f.write_extra(k as f64 * 1e-3, &[("gain".into(), vec![k as f64], true)]).unwrap();
        }
    }
    f.finish(Some(("ok", None, None))).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    let r = read(p.to_str().unwrap()).unwrap();
    assert_eq!(r.status, "ok");
    assert_eq!(r.steps, steps);
    (p, bytes, r)
}

/// Flips bit `bit` of `bytes` and reads the result: it must be an error, a status other than
/// "ok", or exactly the original recording. Returns what happened, for the tally.
fn flip_and_read(bytes: &[u8], bit: usize, original: &Recording) -> &'static str {
    let mut b = bytes.to_vec();
    b[bit / 8] ^= 1 << (bit % 8);
    match read_bytes("flipped.mcap", &b) {
        Err(e) => {
            assert!(e.starts_with("path: flipped.mcap"), "bit {bit}: error does not name the file: {e}");
            "error"
        }
        Ok(r) if r.status != "ok" => "not ok",
        Ok(r) => {
            assert!(r == *original, "bit {bit} (byte {}) read back \"ok\" with different data", bit / 8);
            "equal"
        }
    }
}

#[test]
fn no_single_bit_flip_of_a_short_log_reads_back_ok_with_different_data() {
    // Every byte of the file, one bit each (bit k mod 8 of byte k: every bit position is hit
    // across the file); flipping all 8 bits of every byte passes too but takes 90 s unoptimised.
    let (_, bytes, original) = finished_log("short.mcap", 20);
    let mut tally: BTreeMap<&str, usize> = BTreeMap::new();
    for byte in 0..bytes.len() {
        *tally.entry(flip_and_read(&bytes, byte * 8 + byte % 8, &original)).or_default() += 1;
    }
    eprintln!("{} bytes, one bit of every byte flipped: {tally:?}", bytes.len());
    // The data section is CRC-covered: most flips must be caught, not merely tolerated (the
    // equal ones are in the summary section and footer, which the linear reader does not use).
    assert!(tally.get("error").copied().unwrap_or(0) > bytes.len() / 2, "{tally:?}");
}

#[test]
fn no_random_bit_flip_of_a_3_s_log_reads_back_ok_with_different_data() {
    let (_, bytes, original) = finished_log("long.mcap", 3000);
    let mut tally: BTreeMap<&str, usize> = BTreeMap::new();
    // xorshift64*: reproducible bit positions without a random-number dependency.
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    for _ in 0..400 {
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        let bit = (x.wrapping_mul(0x2545_F491_4F6C_DD1D) % (bytes.len() as u64 * 8)) as usize;
        *tally.entry(flip_and_read(&bytes, bit, &original)).or_default() += 1;
    }
    eprintln!("{} bytes, 400 random bits flipped: {tally:?}", bytes.len());
}

#[test]
fn a_corrupt_chunk_is_an_error_naming_it() {
    let (_, bytes, original) = finished_log("chunk.mcap", 1000);
    // A byte in the middle of the file lies in a chunk's compressed data.
    let mut b = bytes.clone();
    let mid = b.len() / 2;
    b[mid] ^= 0x10;
    let e = read_bytes("c.mcap", &b).unwrap_err();
    assert!(e.contains("is corrupt") && e.contains("chunk "), "{e}");
    // Lengths that claim more than the file has are errors, not allocations.
    for at in [9usize, 17, 30, mid - 3] {
        let mut b = bytes.clone();
        b[at..at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(read_bytes("len.mcap", &b).map_or(true, |r| r.status != "ok" || r == original), "at {at}");
    }
}

/// Test harness re-entry: a child process that records `EXO_CHILD_STEPS` steps with a
/// [`Recorder`] and then dies without finishing. `EXO_CHILD_DEATH=abort` aborts at once (no
/// drain of the writer queue); `sigkill` prints "ready" and waits for the parent's SIGKILL.
#[test]
fn child_writer() {
    let Ok(p) = std::env::var("EXO_CHILD_PATH") else { return };
    let steps: usize = std::env::var("EXO_CHILD_STEPS").unwrap().parse().unwrap();
    let meta = BTreeMap::from([("controller".to_string(), "rbfnn_dob".to_string())]);
    let mut rec = Recorder::<4>::create(&p, names(), Some(meta), Vec::new()).unwrap();
    for k in 0..steps {
        rec.write_step(&step(k)).unwrap();
    }
    if std::env::var("EXO_CHILD_DEATH").as_deref() == Ok("abort") {
        std::process::abort();
    }
    println!("ready");
    std::thread::sleep(std::time::Duration::from_secs(600));
}

/// Runs the child writer until it has queued `steps` steps, kills it, and reads the file.
fn killed_at(steps: usize, death: &str) -> Recording {
    let p = path(&format!("killed-{steps}-{death}.mcap"));
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "integrity::child_writer", "--nocapture", "--test-threads=1"])
        .env("EXO_CHILD_PATH", &p)
        .env("EXO_CHILD_STEPS", steps.to_string())
        .env("EXO_CHILD_DEATH", death)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    if death == "sigkill" {
        let mut out = BufReader::new(child.stdout.take().unwrap());
        let mut line = String::new();
        while !line.contains("ready") {
            line.clear();
            assert!(out.read_line(&mut line).unwrap() > 0, "the child ended before it was ready");
        }
        child.kill().unwrap(); // SIGKILL on Unix
    }
    let status = child.wait().unwrap();
    assert!(!status.success(), "the child must die, not finish");
    let r = read(p.to_str().unwrap()).unwrap();
    assert!(r.truncated);
    assert_eq!(r.status, "truncated");
    assert_eq!(r.metadata.get("controller").map(String::as_str), Some("rbfnn_dob"));
    assert_eq!(r.joint_names, names());
    // What was read back is what was written.
    let q = &r.columns.iter().find(|(f, _)| f.name == "q").unwrap().1;
    for k in [0, r.steps / 2, r.steps - 1] {
        assert_eq!(&q[k * 4..k * 4 + 4], step(k).values[0].unwrap().as_slice(), "step {k}");
    }
    r
}

#[test]
fn a_writer_killed_at_step_999_leaves_at_least_900_steps_and_the_metadata() {
    for death in ["abort", "sigkill"] {
        let r = killed_at(999, death);
        eprintln!("{death} at step 999: {} steps readable", r.steps);
        assert!(r.steps >= 900, "{death}: {} steps", r.steps);
    }
}

#[test]
fn a_writer_killed_at_step_20000_leaves_at_least_19800_steps() {
    for death in ["abort", "sigkill"] {
        let r = killed_at(20_000, death);
        eprintln!("{death} at step 20000: {} steps readable", r.steps);
        assert!(r.steps >= 19_800, "{death}: {} steps", r.steps);
    }
}

#[test]
fn a_full_disk_is_a_named_error() {
    // /dev/full accepts the open and fails every write with ENOSPC.
    let e = match Recorder::<4>::create("/dev/full", names(), None, Vec::new()) {
        Err(e) => e,
        Ok(mut rec) => {
            let mut r = Ok(());
            for k in 0..2000 {
                r = rec.write_step(&step(k));
                if r.is_err() {
                    break;
                }
            }
            r.and_then(|_| rec.finish(Some(("ok", None, None)))).unwrap_err()
        }
    };
    assert!(is_no_space(&e) && e.starts_with("/dev/full: "), "{e}");
    assert!(e.contains("no space left on device"), "{e}");
}
