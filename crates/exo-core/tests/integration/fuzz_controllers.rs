//! Property/fuzz target: arbitrary floats (NaN, ±Inf, subnormals, ±1e308, huge dt) fed to every
//! controller's `step`, inside and outside the [`SafetyLayer`], and to the dynamics.
//!
//! * without the layer, every controller returns `Err` or a finite torque; the RBFNN controller
//!   (saturation on) also stays within its effort limits. PID and computed torque return
//!   unclamped torques (the actuator, or the layer, saturates them) but never non-finite ones;
//! * with the layer, `step` always returns `Ok` with a finite torque within the effort limits
//!   (or, with a latched fault, the safe output, which satisfies the same), also through
//!   `step_with` with an arbitrary (or no) sequence counter and cycle time; between steps,
//!   `clear_fault` (either [`Adaptation`]) returns `Ok` (fault gone) or `ClearRefused` (fault
//!   kept), and `set_config` with the effort limit scaled by an arbitrary factor is accepted
//!   only when it tightens, a refusal leaving the configuration unchanged;
//! * `forward_dynamics`, `inverse_dynamics`, `mass_matrix` never panic, and with moderate finite
//!   inputs return finite values.
//!
//! The case count comes from `EXO_FUZZ_CASES` (default 2000, for CI). The long run:
//!
//! ```sh
//! EXO_FUZZ_CASES=1000000 cargo test -p exo-core --test fuzz_controllers -- --nocapture
//! ```
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    Chain, ComputedTorque, Controller, Pid, PidGains, RbfInput, RbfnnDob, RbfnnDobGains, Reference, SVector,
    SafeMode, SafetyConfig, SafetyLayer, State, StepInputs,
};

use crate::common;
use exo_core::{Adaptation, Error};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

type V4 = SVector<f64, 4>;

fn cases() -> u32 {
    std::env::var("EXO_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(2000)
}

/// A float that is often special: NaN, ±Inf, subnormal, ±1e308, ±0, or moderate.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -3.0f64..3.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MIN_POSITIVE / 4.0),
        1 => Just(-5e-324),
        1 => Just(1e308),
        1 => Just(-1e308),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => proptest::num::f64::ANY,
    ]
}

fn v4() -> impl Strategy<Value = V4> {
    [wild(), wild(), wild(), wild()].prop_map(V4::from)
}

/// dt: usually 1 ms, sometimes anything (0, negative, NaN, huge).
fn wild_dt() -> impl Strategy<Value = f64> {
    prop_oneof![3 => Just(1e-3), 1 => wild(), 1 => Just(1e300), 1 => Just(f64::MAX)]
}

#[derive(Debug, Clone)]
struct Input {
    t: f64,
    state: State<f64, 4>,
    reference: Reference<f64, 4>,
    dt: f64,
    cycle: f64,
    /// The reading's sequence counter (None: not passed).
    sequence: Option<u64>,
    /// After the step: 0 nothing, 1 clear_fault(Reset), 2 clear_fault(Keep), 3 set_config with
    /// the effort limit scaled by `factor`.
    action: u8,
    factor: f64,
}

fn input() -> impl Strategy<Value = Input> {
    let extra = (proptest::option::of(any::<u64>()), 0u8..4, wild());
    (wild(), v4(), v4(), v4(), v4(), v4(), wild_dt(), wild(), extra).prop_map(
        |(t, q, qd, rq, rqd, rqdd, dt, cycle, (sequence, action, factor))| Input {
            t,
            state: State { q, qd },
            reference: Reference { q: rq, qd: rqd, qdd: rqdd },
            dt,
            cycle,
            sequence,
            action,
            factor,
        },
    )
}

fn within(tau: &V4, limit: &V4) -> bool {
    tau.iter().zip(limit.iter()).all(|(t, l)| t.is_finite() && t.abs() <= *l)
}

type Rbf = RbfnnDob<f64, 4, 4, 128>;

struct Controllers {
    arm: Chain<f64, 4>,
    rbf: Rbf,
    pid: Pid<f64, 4>,
    ctc: ComputedTorque<f64, 4>,
    safe_rbf: SafetyLayer<f64, 4, Rbf>,
    safe_pid: SafetyLayer<f64, 4, Pid<f64, 4>>,
    safe_ctc: SafetyLayer<f64, 4, ComputedTorque<f64, 4>>,
}

fn controllers() -> Controllers {
    let arm = common::arm();
    let mut rbf = Rbf::with_default_network(arm, RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    rbf.set_weight_bound(Some(V4::repeat(50.0))).unwrap();
    rbf.set_disturbance_bound(Some(arm.effort_limits())).unwrap();
    let pid = Pid::new(PidGains::paper()).unwrap();
    let ctc = ComputedTorque::with_default_gains(arm);
    let mut rate = SafetyConfig::from_model(&arm);
    rate.torque_rate_limit = Some(V4::repeat(1e4));
    rate.deadline = Some(1e-3);
    rate.control_period = Some(1e-3);
    rate.brake = true;
    let mut zero = SafetyConfig::from_model(&arm);
    zero.safe_mode = SafeMode::ZeroTorque;
    Controllers {
        arm,
        rbf,
        pid,
        ctc,
        safe_rbf: SafetyLayer::new(rbf, arm, rate).unwrap(),
        safe_pid: SafetyLayer::new(pid, arm, zero).unwrap(),
        safe_ctc: SafetyLayer::with_defaults(ctc, arm).unwrap(),
    }
}

fn check_unwrapped<C: Controller<f64, 4>>(
    c: &mut C,
    i: &Input,
    clamp: Option<&V4>,
) -> Result<(), TestCaseError> {
    if let Ok(tau) = c.step(i.t, &i.state, &i.reference, i.dt) {
        prop_assert!(tau.iter().all(|x| x.is_finite()), "non-finite torque {tau:?} for {i:?}");
        if let Some(l) = clamp {
            prop_assert!(within(&tau, l), "torque {tau:?} beyond limits for {i:?}");
        }
    }
    Ok(())
}

fn check_layer<C: Controller<f64, 4>>(
    l: &mut SafetyLayer<f64, 4, C>,
    i: &Input,
    timed: bool,
) -> Result<(), TestCaseError> {
    let limit = l.config().effort_limit;
    let r = if timed {
        let inputs = StepInputs { cycle_time: Some(i.cycle), sequence: i.sequence };
        l.step_with(i.t, &i.state, &i.reference, i.dt, inputs)
    } else {
        l.step(i.t, &i.state, &i.reference, i.dt)
    };
    match r {
        Ok(tau) => prop_assert!(within(&tau, &limit), "layer torque {tau:?} beyond limits for {i:?}"),
        Err(e) => prop_assert!(false, "the layer returned Err({e:?}) for {i:?}"),
    }
    let before = *l.config();
    match i.action {
        1 | 2 => {
            let keep = if i.action == 1 { Adaptation::Reset } else { Adaptation::Keep };
            match l.clear_fault(keep) {
                Ok(()) => prop_assert!(l.fault().is_none()),
                Err(Error::ClearRefused { .. }) => prop_assert!(l.fault().is_some()),
                Err(e) => prop_assert!(false, "clear_fault: unexpected {e:?}"),
            }
        }
        3 => {
            let mut cfg = before;
            cfg.effort_limit *= i.factor;
            let tightens = i.factor.is_finite() && i.factor > 0.0 && i.factor <= 1.0;
            match l.set_config(cfg) {
                Ok(()) => prop_assert!(tightens, "set_config accepted effort × {}", i.factor),
                Err(_) => {
                    prop_assert!(*l.config() == before, "a refused set_config changed the config");
                    // Tightening can only be refused by the validation of the scaled values.
                    prop_assert!(!tightens || cfg.validate().is_err() || i.factor < 1e-300);
                }
            }
        }
        _ => {}
    }
    Ok(())
}

/// One case: a fresh set of controllers stepped with a short sequence of arbitrary inputs (so
/// that the internal states see bad values too), then the dynamics.
fn one_case(seq: &[Input]) -> Result<(), TestCaseError> {
    let mut c = controllers();
    let limits = c.arm.effort_limits();
    for i in seq {
        check_unwrapped(&mut c.rbf, i, Some(&limits))?;
        check_unwrapped(&mut c.pid, i, None)?;
        check_unwrapped(&mut c.ctc, i, None)?;
        check_layer(&mut c.safe_rbf, i, true)?;
        check_layer(&mut c.safe_pid, i, false)?;
        check_layer(&mut c.safe_ctc, i, true)?;
        let (q, qd, x) = (&i.state.q, &i.state.qd, &i.reference.qdd);
        let m = c.arm.mass_matrix(q);
        let id = c.arm.inverse_dynamics(q, qd, x);
        let fd = c.arm.forward_dynamics(q, qd, x);
        let moderate = |v: &V4| v.iter().all(|a| a.is_finite() && a.abs() <= 1e3);
        if moderate(q) && moderate(qd) && moderate(x) {
            prop_assert!(m.iter().all(|a| a.is_finite()), "mass matrix not finite at {q:?}");
            prop_assert!(id.iter().all(|a| a.is_finite()), "inverse dynamics not finite");
            let fd =
                fd.map_err(|e| TestCaseError::fail(format!("forward dynamics failed: {e:?} at {q:?}")))?;
            prop_assert!(fd.iter().all(|a| a.is_finite()), "forward dynamics not finite");
        }
    }
    Ok(())
}

#[test]
fn arbitrary_floats_never_panic_and_stay_bounded() {
    let n = cases();
    let mut runner = TestRunner::new(Config { cases: n, failure_persistence: None, ..Config::default() });
    let strategy = proptest::collection::vec(input(), 1..4);
    let t0 = std::time::Instant::now();
    runner.run(&strategy, |seq| one_case(&seq)).unwrap();
    eprintln!("fuzz_controllers: {n} cases in {:.1} s", t0.elapsed().as_secs_f64());
}

/// A longer sequence through one set of controllers: after any bad input, valid inputs still
/// give bounded torques (no state is poisoned).
#[test]
fn bad_inputs_do_not_poison_the_state() {
    let n = (cases() / 20).max(50);
    let mut runner = TestRunner::new(Config { cases: n, failure_persistence: None, ..Config::default() });
    let strategy = proptest::collection::vec(input(), 1..40);
    runner
        .run(&strategy, |seq| {
            let mut c = controllers();
            let limits = c.arm.effort_limits();
            let good = Input {
                t: 0.0,
                state: State::at_rest(V4::new(0.3, 0.5, 1.0, 0.1)),
                reference: Reference::hold(V4::new(0.3, 0.5, 1.0, 0.1)),
                dt: 1e-3,
                cycle: 1e-4,
                sequence: None,
                action: 0,
                factor: 1.0,
            };
            for i in seq.iter().chain(std::iter::once(&good)) {
                check_unwrapped(&mut c.rbf, i, Some(&limits))?;
                check_unwrapped(&mut c.pid, i, None)?;
                check_unwrapped(&mut c.ctc, i, None)?;
                check_layer(&mut c.safe_rbf, i, true)?;
            }
            // A valid step after the sequence: the unwrapped controllers accept it.
            let tau = c.rbf.step(0.0, &good.state, &good.reference, 1e-3);
            prop_assert!(tau.is_ok(), "RbfnnDob refused a valid step after bad inputs: {tau:?}");
            Ok(())
        })
        .unwrap();
}
