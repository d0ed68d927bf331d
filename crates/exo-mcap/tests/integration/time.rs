//! Log times (tracker issue 15, item 3): the wall clock at the start by default, a given epoch,
//! or 0; `t` in the messages stays the run's time.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use std::time::{SystemTime, UNIX_EPOCH};

use exo_core::SVector;
use exo_mcap::integrity::{parse, Item};
use exo_mcap::{read, McapFile, Recorder};
use exo_sim::Step;

fn step(k: usize) -> Step<2> {
    let mut s = Step { t: k as f64 * 1e-3, ..Step::default() };
    s.values[0] = Some(SVector::<f64, 2>::new(k as f64, -(k as f64)));
    s
}

fn names() -> Vec<String> {
    vec!["A".into(), "B".into()]
}

fn path(name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("exo-mcap-time-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name).to_str().unwrap().to_string()
}

/// log_time of every message, in file order.
fn log_times(p: &str) -> Vec<u64> {
    parse(p, &std::fs::read(p).unwrap())
        .unwrap()
        .items
        .into_iter()
        .filter_map(|i| match i {
            Item::Message { log_time, .. } => Some(log_time),
            _ => None,
        })
        .collect()
}

fn now_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_nanos() as u64
}

#[test]
fn log_times_start_at_the_wall_clock_by_default() {
    let p = path("wall.mcap");
    let before = now_ns();
    let mut rec = Recorder::<2>::create(&p, names(), None, Vec::new()).unwrap();
    for k in 0..10 {
        rec.write_step(&step(k)).unwrap();
    }
    rec.finish(Some(("ok", None, None))).unwrap();
    let after = now_ns();
    let times = log_times(&p);
    let first = *times.first().unwrap();
    assert!(first >= before && first <= after, "{before} ≤ {first} ≤ {after}");
    assert_eq!(*times.iter().max().unwrap() - first, 9_000_000, "10 steps at 1 ms");
    let r = read(&p).unwrap();
    assert_eq!(r.metadata.get("epoch_ns"), Some(&first.to_string()));
    assert_eq!(r.t.first(), Some(&0.0), "t stays the run's own time");
}

#[test]
fn a_given_epoch_or_zero_sets_the_log_times() {
    for epoch in [0u64, 1_700_000_000_000_000_000] {
        let p = path(&format!("epoch-{epoch}.mcap"));
        let mut f = McapFile::<2>::create(&p, names(), None, Vec::new()).unwrap();
        f.set_epoch_ns(epoch).unwrap();
        for k in 0..5 {
            f.write_step(&step(k)).unwrap();
        }
        let e = f.set_epoch_ns(1).unwrap_err();
        assert!(e.contains("before the first step"), "{e}");
        f.finish(None).unwrap();
        let times = log_times(&p);
        assert_eq!(times.iter().min(), Some(&epoch));
        assert_eq!(times.iter().max(), Some(&(epoch + 4_000_000)));
        assert_eq!(read(&p).unwrap().metadata.get("epoch_ns"), Some(&epoch.to_string()));
    }
}

#[test]
fn real_time_pacing_holds_the_loop_to_the_wall_clock() {
    let p = path("paced.mcap");
    let mut rec = Recorder::<2>::create(&p, names(), None, Vec::new()).unwrap();
    rec.set_real_time(true).unwrap();
    let start = std::time::Instant::now();
    for k in 0..=150 {
        rec.write_step(&step(k)).unwrap();
    }
    // 150 ms of logged time cannot pass in less wall time (a lower bound only: never faster).
    assert!(start.elapsed() >= std::time::Duration::from_millis(150), "{:?}", start.elapsed());
    let e = rec.set_real_time(false).unwrap_err();
    assert!(e.contains("before the first step"), "{e}");
    rec.finish(Some(("ok", None, None))).unwrap();
    assert_eq!(read(&p).unwrap().steps, 151);
}

/// A step of run time `t` (the values of step 1).
fn step_at(t: f64) -> Step<2> {
    Step { t, ..step(1) }
}

/// The recorder and the file writer refuse a step that goes back in time, a negative or a
/// non-finite time, say which, and write nothing of it; an equal time is a valid step.
#[test]
fn steps_back_in_time_are_refused_and_lose_nothing() {
    let p = path("order-recorder.mcap");
    let mut rec = Recorder::<2>::create(&p, names(), None, Vec::new()).unwrap();
    let e = rec.write_step(&step_at(-0.5)).unwrap_err();
    assert_eq!(e, "t: expected a time >= 0 s and >= the previous step's 0 s, got -0.5");
    for t in [0.0, 0.001, 0.002, 0.002] {
        rec.write_step(&step_at(t)).unwrap();
    }
    let e = rec.write_step(&step_at(0.0015)).unwrap_err();
    assert_eq!(e, "t: expected a time >= 0 s and >= the previous step's 0.002 s, got 0.0015");
    assert_eq!(rec.check_time(0.0015), Err(e));
    for t in [f64::NAN, f64::INFINITY] {
        assert_eq!(
            rec.write_step(&step_at(t)).unwrap_err(),
            format!("t: expected a finite time in s, got {t}")
        );
    }
    assert_eq!((rec.steps(), rec.last_t()), (4, 0.002), "refused steps are not queued");
    rec.write_step(&step_at(0.003)).unwrap();
    rec.finish(Some(("ok", None, None))).unwrap();
    let r = read(&p).unwrap();
    assert_eq!(r.t, vec![0.0, 0.001, 0.002, 0.002, 0.003]);
    assert_eq!(r.status, "ok");

    let p = path("order-file.mcap");
    let mut f = McapFile::<2>::create(&p, names(), None, Vec::new()).unwrap();
    f.write_step(&step_at(0.01)).unwrap();
    let e = f.write_step(&step_at(0.005)).unwrap_err();
    assert_eq!(e, "t: expected a time >= 0 s and >= the previous step's 0.01 s, got 0.005");
    assert!(f.write_step(&step_at(f64::NAN)).is_err());
    f.write_step(&step_at(0.02)).unwrap();
    f.finish(Some(("ok", None, None))).unwrap();
    assert_eq!(read(&p).unwrap().t, vec![0.01, 0.02]);
}
