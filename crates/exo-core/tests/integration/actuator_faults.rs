//! The actuator fault line (issue 31, "Actuator frozen 100 ms / 20 ms late: detected within a
//! stated latency, no excursion"; docs/safety.md, *The actuator check*): a torque 20 ms late or
//! frozen for 100 ms on one joint (the wrist WY, the elbow EP), the passive arm and the paper's
//! disturbance (eq. 73), with and without the brake, in the round-3 bench of `faults3.rs`; the
//! per-joint observer rate (`SafetyConfig::actuator_observer_rate`) and its default; and what a
//! brake can do against the paper's non-passive τ_h once the actuator has failed. `--nocapture`
//! prints the measurements.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    periodic_reference, Chain, Check, Controller, Error, PaperDisturbance, Reference, SVector, SafetyConfig,
    SafetyLayer, Scaled, State, Status, Threshold, ACTUATOR_OBSERVER_RATE_LIMIT, ACTUATOR_OBSERVER_RATE_MAX,
    ACTUATOR_OBSERVER_RATE_MIN,
};

use crate::common::arm;
use crate::faults3::{defaults, patient, rbf, run_with, Fault, Run, FAULT_AT};

const WY: usize = 3;
const EP: usize = 2;

fn name(j: usize) -> &'static str {
    ["SR", "SP", "EP", "WY"][j]
}

/// One RbfnnDob run on the default arm, periodic reference, counter on, 2 s.
fn fault_run(fault: Fault, p: &str, engage: Option<f64>, brake_at: Option<f64>) -> Run {
    let nominal = arm();
    let mut d = patient(p);
    run_with(
        &nominal,
        rbf(&nominal),
        defaults(),
        fault,
        true,
        &mut *d,
        &periodic_reference(),
        2.0,
        engage,
        brake_at,
    )
}

/// The nominal gravity torque plus 0.1 N·m: on a still reading the observer's residual settles
/// at a constant −0.1 N·m (a steady patient's torque) — if its discrete loop is stable.
struct Gravity(Chain<f64, 4>);

impl Controller<f64, 4> for Gravity {
    fn reset(&mut self) {}
    fn step(&mut self, _: f64, s: &State<f64, 4>, _: &Reference<f64, 4>, _: f64) -> Result<V4, Error> {
        Ok(self.0.gravity(&s.q) + V4::repeat(0.1))
    }
}

type V4 = SVector<f64, 4>;

fn latency(r: &Run) -> Option<f64> {
    r.fault.map(|f| f.time - FAULT_AT)
}

#[test]
fn the_default_observer_rate_is_derived_per_joint_from_the_model() {
    let cfg = defaults();
    let k = cfg.actuator_observer_rate;
    eprintln!("default actuator_observer_rate {k:?}");
    for i in 0..4 {
        assert!((ACTUATOR_OBSERVER_RATE_MIN..=ACTUATOR_OBSERVER_RATE_MAX).contains(&k[i]), "{k:?}");
    }
    // The light wrist gets the fast observer, the heavy shoulder the slow one.
    assert!(k[WY] > 3.0 * k[1], "{k:?}");
    // A heavier arm (×4 mass, same limits): a slower observer on every joint not at the floor.
    let heavy = SafetyConfig::from_model(&arm().with_mass_scale(4.0).unwrap()).actuator_observer_rate;
    for i in 0..4 {
        assert!(heavy[i] <= k[i] && (heavy[i] < k[i] || heavy[i] == ACTUATOR_OBSERVER_RATE_MIN), "{heavy:?}");
    }
    // Validated where it enters: finite, > 0, ≤ the limit (at run time ≤ 0.5/dt).
    let nominal = arm();
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, ACTUATOR_OBSERVER_RATE_LIMIT * 1.01] {
        let mut c = defaults();
        c.actuator_observer_rate[EP] = bad;
        let e = SafetyLayer::new(rbf(&nominal), nominal, c).err();
        assert!(
            matches!(
                e,
                Some(Error::InvalidThreshold { threshold: Threshold::ActuatorObserverRate, joint: EP })
            ),
            "{bad}: {e:?}"
        );
    }
    // The rate never makes a control period refused (it is capped at run time): the defaults
    // are accepted at 0.5 and 1 ms; at longer periods only the hold's gains can be refused.
    for period in [5e-4, 1e-3, 2e-3, 5e-3, 1e-2] {
        let mut c = defaults();
        c.control_period = Some(period);
        let r = SafetyLayer::new(rbf(&nominal), nominal, c).err();
        assert!(
            r.is_none() || (period > 1e-3 && matches!(r, Some(Error::UnstableHold { .. }))),
            "{period}: {r:?}"
        );
    }
    // At a long step the rate is capped at 0.5/dt: the limit on every joint at dt = 10 ms
    // (K·dt = 10 unclamped: the residual would alternate and grow ×9 per step) settles and trips
    // nothing.
    let q = V4::new(0.3, 0.5, 1.0, 0.1);
    let mut fast = defaults();
    fast.actuator_observer_rate = V4::repeat(ACTUATOR_OBSERVER_RATE_LIMIT);
    fast.stale_frame_limit = 0; // a still, exact reading without a counter is a stale frame
    let mut l = SafetyLayer::new(Gravity(nominal), nominal, fast).unwrap();
    for k in 0..200 {
        l.step(k as f64 * 0.01, &State::at_rest(q), &Reference::hold(q), 0.01).unwrap();
    }
    assert_eq!(l.fault(), None);
}

/// The brake's engage time of the round-3 rows (the device's spring brake), s.
const ENGAGE: f64 = exo_core::BRAKE_ENGAGE_TIME;

#[test]
fn late_or_frozen_actuator_on_wy_or_ep_is_named_within_the_stated_latency() {
    // 20 ms late / frozen 100 ms on one joint, passive arm and the paper's disturbance, with
    // and without the brake (16 runs). Stated latency: 2 windows (40 ms) on the wrist, 5 (100
    // ms) on the elbow, whose observer is slower (≈ 55 1/s against 230 on the wrist).
    let mut contained = 0;
    for (j, stated) in [(WY, 0.04), (EP, 0.1)] {
        for fault in [Fault::ActuatorLate(Some(j), 0.02), Fault::ActuatorFrozen(Some(j), 0.1)] {
            for p in ["passive", "paper"] {
                for engage in [Some(ENGAGE), None] {
                    let r = fault_run(fault, p, engage, None);
                    let what = format!("{} {fault:?}, {p}, brake {engage:?}", name(j));
                    eprintln!(
                        "{what}: {:?} after {:?} s; beyond the range {:.3} rad, moved {:.3} rad, peak speed {:.2} rad/s, {:?}",
                        r.fault.map(|f| (f.check, f.joint)),
                        latency(&r),
                        r.beyond_range,
                        r.moved,
                        r.peak_speed[j].max(r.peak_speed[WY]),
                        r.status
                    );
                    let f = r.fault.expect("detected");
                    assert_eq!((f.check, f.joint), (Check::ActuatorImplausible, j), "{what}: {f:?}");
                    assert!(f.time - FAULT_AT <= stated + 1e-9, "{what}: {f:?}");
                    // No excursion: the run completes inside the range. Not on the wrist with the
                    // paper's τ_h (negative damping: only a faster brake holds it, next test),
                    // nor on the wrist 20 ms late without a brake: the hold's damping through the
                    // late actuator rings it up (49 rad/s at 1.12 s); the brake holds it.
                    let open = j == WY
                        && (p == "paper"
                            || (engage.is_none() && fault == Fault::ActuatorLate(Some(j), 0.02)));
                    if !open {
                        assert!(matches!(r.status, Status::Completed), "{what}: {r:?}");
                        assert!(r.beyond_range <= 0.0, "{what}: {} rad past the range", r.beyond_range);
                        contained += 1;
                    }
                }
            }
        }
    }
    assert_eq!(contained, 11);
}

/// WY's actuator fault with the paper's disturbance × `scale`, the brake engaging after
/// `engage` s, the actuator check's window `window` s, and (Some) an ideal detector latching a
/// fault that many s after the fault.
fn paper_run(fault: Fault, scale: f64, engage: f64, window: f64, ideal: Option<f64>) -> Run {
    let nominal = arm();
    let mut d = Scaled::new(PaperDisturbance, scale);
    let mut cfg = defaults();
    cfg.actuator_window = window;
    let at = ideal.map(|l| FAULT_AT + l);
    run_with(&nominal, rbf(&nominal), cfg, fault, true, &mut d, &periodic_reference(), 2.0, Some(engage), at)
}

#[test]
fn against_the_papers_disturbance_the_brake_must_hold_within_4_5_time_constants() {
    // τ_h of eq. (73) on the wrist is a negative damping of ≈ 1.1 N·m·s/rad on 3.6 g·m²: an
    // open-loop pole λ ≈ 300 1/s × scale once the actuator no longer answers. What contains the
    // wrist is the time T from the fault to the brake holding (detection latency + engage
    // time): swept over the detector (the layer at actuator_window 20 / 10 / 5 ms, an ideal one
    // at 0 / 5 / 10 / 15 ms), the engage time (20, 10, 5, 2 ms) and the growth rate (τ_h × 1,
    // ½, ¼), 168 runs.
    let late = Fault::ActuatorLate(Some(WY), 0.02);
    let frozen = Fault::ActuatorFrozen(Some(WY), 0.1);
    let mut worst_contained = [0.0f64; 3];
    let mut first_lost = [f64::INFINITY; 3];
    for fault in [late, frozen] {
        for (k, scale) in [1.0, 0.5, 0.25].into_iter().enumerate() {
            for engage in [0.02, 0.01, 0.005, 0.002] {
                let detectors = [
                    (0.02, None),
                    (0.01, None),
                    (0.005, None),
                    (0.02, Some(0.0)),
                    (0.02, Some(0.005)),
                    (0.02, Some(0.01)),
                    (0.02, Some(0.015)),
                ];
                for (window, ideal) in detectors {
                    let r = paper_run(fault, scale, engage, window, ideal);
                    let t_brake = latency(&r).expect("detected") + engage;
                    let ok = matches!(r.status, Status::Completed) && r.beyond_range <= 0.0;
                    eprintln!(
                        "{fault:?}, τ_h × {scale}, engage {engage}, window {window}, ideal {ideal:?}: {:?} after {:.4} s, brake holds at {:.4} s, peak WY {:.1} rad/s, moved {:.3} rad, contained {ok}",
                        r.fault.map(|f| f.check),
                        latency(&r).unwrap(),
                        t_brake,
                        r.peak_speed[WY],
                        r.moved
                    );
                    if ok {
                        worst_contained[k] = worst_contained[k].max(t_brake);
                    } else {
                        first_lost[k] = first_lost[k].min(t_brake);
                    }
                    // Every run whose brake holds within λT < 4.5 of the fault is contained.
                    let lambda = 300.0 * scale;
                    if lambda * t_brake < 4.5 {
                        assert!(ok, "{fault:?}, τ_h × {scale}, brake at {t_brake} s: {r:?}");
                    }
                }
            }
        }
    }
    eprintln!("longest T contained per scale 1, ½, ¼: {worst_contained:?}; shortest T lost: {first_lost:?}");
    // With the full τ_h a run was lost with T = 20 ms: a 20 ms brake needs a detector faster
    // than any latency > 0 can guarantee. The layer as configured (20 ms window, latency 20 ms)
    // with the 20 ms brake loses the wrist, late and frozen (docs/safety.md, *The brake against
    // a non-passive patient*: if this passes, update the docs).
    assert!(first_lost[0] <= 0.02 + 1e-9, "{first_lost:?}");
    for fault in [late, frozen] {
        let r = paper_run(fault, 1.0, ENGAGE, exo_core::ACTUATOR_WINDOW, None);
        assert!(!matches!(r.status, Status::Completed), "{fault:?}: contained with the 20 ms brake: {r:?}");
        // What does hold it: the default check and a 2 ms brake; a 10 ms window and a 10 ms brake.
        for (engage, window) in [(0.002, exo_core::ACTUATOR_WINDOW), (0.01, 0.01)] {
            let r = paper_run(fault, 1.0, engage, window, None);
            assert_eq!(r.fault.map(|f| (f.check, f.joint)), Some((Check::ActuatorImplausible, WY)), "{r:?}");
            assert!(
                matches!(r.status, Status::Completed),
                "{fault:?}, brake {engage}, window {window}: {r:?}"
            );
            assert!(
                r.beyond_range <= 0.0 && r.moved <= 0.05,
                "{fault:?}, brake {engage}, window {window}: {r:?}"
            );
        }
    }
}
