//! Rehabilitation modes (issue 33): transparency, assist-as-needed, bumpless switching, the
//! patient-effort estimate and the patient-paced reference, on the default arm's lumped plant.
//!
//! **Interaction torque** on the lumped plant (limb and device one rigid chain): splitting
//! eq. (1) into the limb, M_l q̈ + h_l = τ_h + τ_cuff, and the device, M_d q̈ + h_d = τ_c − τ_cuff,
//! the torque the device exerts on the patient's limb is τ_cuff = τ_c − ID_device(q, q̇, q̈), with
//! q̈ the plant's true acceleration at the sample (forward dynamics of the full chain at the
//! applied τ_c and the patient's τ_h). Unpowered, the patient carries −ID_device; a perfectly
//! transparent device would make it zero.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use crate::common;

use std::cell::Cell;

use exo_core::{
    device_arm, exoskeleton_arm, periodic_reference, simulate, AssistAsNeeded, CapacitySchedule, Chain,
    Controller, Impedance, MinimumJerk, ModalController, Mode, PacingParams, PatientPaced, RbfInput,
    RbfnnDob, RbfnnDobGains, Reference, SVector, SafetyLayer, SimConfig, State, StepResult, Trajectory,
    VoluntaryPatient, PERIODIC_FREQUENCY, SWITCH_RATE_LIMIT,
};

type V4 = SVector<f64, 4>;
type Modal = ModalController<f64, 4, 4, 128>;

/// The device alone: the exoskeleton's links, geometry and joint friction without the limb.
fn device() -> Chain<f64, 4> {
    device_arm(1.75, 75.0).unwrap()
}

fn modal() -> Modal {
    let inner = RbfnnDob::with_default_network(common::arm(), RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    ModalController::new(inner, device())
}

/// A reach from the rest-like posture, 1.2 s, starting at 0.3 s.
fn reach() -> MinimumJerk<f64, 4> {
    MinimumJerk::new(V4::new(0.2, 0.3, 0.6, -0.1), V4::new(0.9, 1.2, 1.4, 0.15), 0.3, 1.2).unwrap()
}

fn patient<R: Trajectory<f64, 4>>(
    intention: R,
    capacity: CapacitySchedule<f64>,
) -> VoluntaryPatient<f64, 4, R> {
    VoluntaryPatient::new(
        common::arm(),
        device(),
        intention,
        0.15,
        V4::new(30.0, 30.0, 20.0, 3.0),
        V4::new(3.0, 3.0, 2.0, 0.3),
        V4::new(60.0, 60.0, 30.0, 8.0),
        capacity,
    )
    .unwrap()
}

/// The device switched off.
struct Unpowered;
impl Controller<f64, 4> for Unpowered {
    fn reset(&mut self) {}
    fn step(&mut self, _t: f64, _s: &State<f64, 4>, _r: &Reference<f64, 4>, _dt: f64) -> StepResult<f64, 4> {
        Ok(V4::zeros())
    }
}

/// Gravity compensation of the device only.
struct GravityOnly(Chain<f64, 4>);
impl Controller<f64, 4> for GravityOnly {
    fn reset(&mut self) {}
    fn step(&mut self, _t: f64, s: &State<f64, 4>, _r: &Reference<f64, 4>, _dt: f64) -> StepResult<f64, 4> {
        Ok(self.0.gravity(&s.q))
    }
}

/// Per joint RMS of the interaction torque (module docs) over a run of `duration` s.
fn interaction_rms(ctrl: &mut impl Controller<f64, 4>, duration: f64) -> V4 {
    let arm = common::arm();
    let dev = device();
    let intention = reach();
    let mut human = patient(intention, CapacitySchedule::constant(1.0));
    let mut sum = V4::zeros();
    let mut n = 0.0;
    let out = common::simulate_from_rest(
        &arm,
        ctrl,
        &mut human,
        &intention,
        &SimConfig::with_duration(duration),
        |s| {
            let qdd = arm.forward_dynamics(&s.q, &s.qd, &(s.torque + s.disturbance)).unwrap();
            let cuff = s.torque - dev.inverse_dynamics(&s.q, &s.qd, &qdd);
            sum += cuff.component_mul(&cuff);
            n += 1.0;
            true
        },
    );
    assert!(out.completed());
    (sum / n).map(f64::sqrt)
}

#[test]
fn transparent_mode_lowers_the_interaction_torque_five_fold() {
    let off = interaction_rms(&mut Unpowered, 3.0);
    let grav = interaction_rms(&mut GravityOnly(device()), 3.0);
    let mut ctrl = modal();
    ctrl.set_mode(Mode::transparent()).unwrap();
    let transparent = interaction_rms(&mut ctrl, 3.0);
    let mut half = modal();
    half.set_mode(Mode::Transparent(exo_core::Transparent { inertia_compensation: 0.2 })).unwrap();
    let with_inertia = interaction_rms(&mut half, 3.0);
    println!("transparent with c_I = 0.2: {with_inertia:?}");
    println!("interaction RMS N·m: unpowered {off:?} gravity-only {grav:?} transparent {transparent:?}");
    for j in 0..4 {
        assert!(transparent[j] * 5.0 <= off[j], "joint {j}: {} vs unpowered {}", transparent[j], off[j]);
        assert!(transparent[j] < grav[j], "joint {j}: {} vs gravity-only {}", transparent[j], grav[j]);
        // A fifth of the device's inertia compensated lowers it further (c_I = 0.5 does not:
        // docs/modes.md).
        assert!(with_inertia[j] < transparent[j], "joint {j}: c_I = 0.2 gives {}", with_inertia[j]);
    }
}

/// One closed-loop step per call of `each` (which may change the controller between steps and
/// gives the reference), from rest at `start`, for `steps` steps of 1 ms: the samples.
fn run_loop<C: Controller<f64, 4>, D: exo_core::Disturbance<f64, 4>>(
    ctrl: &mut C,
    human: &mut D,
    start: V4,
    steps: usize,
    mut each: impl FnMut(usize, f64, &mut C) -> Reference<f64, 4>,
    mut after: impl FnMut(&exo_core::Sample<f64, 4>, &C),
) {
    let arm = common::arm();
    let config = SimConfig::<f64>::default();
    let mut state = State::at_rest(start);
    for k in 0..steps {
        let t = k as f64 * config.dt;
        let reference = each(k, t, ctrl);
        let out = exo_core::step(&arm, ctrl, human, t, &state, &reference, &config).expect("step");
        after(&out.sample, ctrl);
        state = out.next;
    }
}

fn impedance() -> Mode<f64, 4> {
    Mode::Impedance(Impedance {
        stiffness: V4::new(40.0, 40.0, 20.0, 2.0),
        damping: V4::new(4.0, 4.0, 2.0, 0.1),
        inertia_feedforward: true,
    })
}

fn assist() -> Mode<f64, 4> {
    assist_with_wall(0.0)
}

/// [`assist`] with the tunnel's wall at rate `wall` (1/s).
fn assist_with_wall(wall: f64) -> Mode<f64, 4> {
    Mode::AssistAsNeeded(AssistAsNeeded {
        forgetting: 0.3,
        tunnel: V4::repeat(0.05),
        bound: V4::new(30.0, 30.0, 15.0, 5.0),
        wall,
    })
}

/// Every ordered pair of the four modes, once: an Eulerian circuit of the complete digraph.
fn all_pairs() -> [Mode<f64, 4>; 13] {
    let (t, i, r, a) = (Mode::Tracking, impedance(), Mode::transparent(), assist());
    [t, i, r, a, t, r, i, a, r, t, a, i, t]
}

/// Switches through every ordered pair of modes at pseudo-random times during the periodic
/// motion, behind the default safety layer (which must never trip at the default rate). Returns, as ratios to the
/// per-step limit rate_j·dt: the largest |Δτ_j| at a switch step, the largest |Δδ_j| of the
/// transfer offset between switches; and the longest transition, ms.
fn switching_run(rate: Option<f64>) -> (f64, f64, usize) {
    let arm = common::arm();
    let traj = periodic_reference::<f64>();
    let mut human = patient(traj, CapacitySchedule::constant(0.5));
    let mut modal = modal();
    if let Some(rate) = rate {
        modal.set_rate_limit(V4::repeat(rate)).unwrap();
    }
    let step_limit = modal.rate_limit() * 1e-3;
    let mut ctrl = SafetyLayer::with_defaults(modal, arm).unwrap();
    let modes = all_pairs();
    // Switch times: 1.5 s of tracking (the network learns), then 0.4–1.2 s apart (LCG).
    let mut times = Vec::new();
    let (mut t_next, mut seed) = (1.5, 12345u64);
    for _ in 1..modes.len() {
        times.push((t_next * 1000.0) as usize);
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        t_next += 0.4 + 0.8 * ((seed >> 33) as f64 / (1u64 << 31) as f64);
    }
    let steps = times.last().unwrap() + 2000;
    let (mut at_switch, mut offset_step, mut longest) = (0.0f64, 0.0f64, 0usize);
    let (mut last, mut last_offset): (Option<V4>, V4) = (None, V4::zeros());
    let (switched_now, started) = (Cell::new(false), Cell::new(0usize));
    let mut tripped = None;
    run_loop(
        &mut ctrl,
        &mut human,
        traj.sample(0.0).q,
        steps,
        |k, t, c| {
            switched_now.set(false);
            if let Some(m) = times.iter().position(|&s| s == k) {
                c.inner_mut().set_mode(modes[m + 1]).unwrap();
                started.set(k);
                switched_now.set(true);
            }
            traj.sample(t)
        },
        |s, c| {
            let ratio = |d: V4| d.abs().component_div(&step_limit).max();
            if let (Some(l), true) = (last, switched_now.get()) {
                at_switch = at_switch.max(ratio(s.raw_torque - l));
            }
            let offset = *c.inner().transition_offset();
            // Between switches the offset only shrinks, by at most rate·dt per step.
            if !switched_now.get() {
                offset_step = offset_step.max(ratio(offset - last_offset));
                assert!(offset.abs().iter().zip(last_offset.abs().iter()).all(|(a, b)| a <= b));
            }
            if c.inner().in_transition() {
                longest = longest.max((s.t * 1000.0).round() as usize - started.get());
            } else {
                assert_eq!(offset, V4::zeros());
            }
            if tripped.is_none() {
                tripped = c.fault().map(|f| (f, c.inner().mode().kind()));
            }
            last = Some(s.raw_torque);
            last_offset = offset;
        },
    );
    if rate.is_none() {
        assert!(tripped.is_none(), "safety layer tripped (switches at {times:?} ms): {tripped:?}");
        assert!(!ctrl.inner().in_transition(), "the last transition did not end");
    } else {
        println!("without the limit, the safety layer: {tripped:?}");
    }
    (at_switch, offset_step, longest)
}

#[test]
fn switching_between_every_pair_of_modes_is_bumpless_and_never_trips_the_safety_layer() {
    // At the default rate (SWITCH_RATE_LIMIT × effort limit).
    let (at_switch, offset_step, longest) = switching_run(None);
    println!("at a switch |Δτ| ≤ {at_switch} × rate·dt; offset steps ≤ {offset_step} × rate·dt; longest transition {longest} ms");
    assert!(at_switch <= 1.0 + 1e-9, "a switch moved the torque by {at_switch} × rate·dt");
    assert!(offset_step <= 1.0 + 1e-9, "the offset moved by {offset_step} × rate·dt");
    assert!(longest > 0 && longest < 2000, "transitions of {longest} ms");
    // Without the limit (a rate too large to act) the same switches jump: by more than 20 ×
    // the default per-step limit of the wrist (10 N·m/s · 1 ms).
    let (unlimited, _, _) = switching_run(Some(1e9));
    let jump = unlimited * 1e9 * 1e-3;
    println!("without the limit: largest step at a switch {jump} N·m");
    assert!(jump > 20.0 * 10.0 * SWITCH_RATE_LIMIT * 1e-3, "{jump}");
}

#[test]
fn tracking_mode_is_the_papers_controller_bit_for_bit() {
    let arm = common::arm();
    let traj = periodic_reference::<f64>();
    let mut plain =
        RbfnnDob::<f64, 4, 4, 128>::with_default_network(arm, RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    let mut modal = modal();
    let mut a = Vec::new();
    let mut b = Vec::new();
    let cfg = SimConfig::with_duration(1.0);
    let start = State::at_rest(traj.sample(0.0).q);
    let mut h1 = patient(traj, CapacitySchedule::constant(0.3));
    let mut h2 = h1;
    simulate(&arm, &mut plain, &mut h1, &traj, start, &cfg, |s| {
        a.push(s.raw_torque);
        true
    })
    .unwrap();
    simulate(&arm, &mut modal, &mut h2, &traj, start, &cfg, |s| {
        b.push(s.raw_torque);
        true
    })
    .unwrap();
    assert_eq!(a.len(), 1000);
    assert!(a == b, "the Tracking mode differs from RbfnnDob");
    assert_eq!(modal.inner().network().weights(), plain.network().weights());
}

/// One repetition of an assist-as-needed session.
#[derive(Debug, Clone, Copy)]
struct Rep {
    /// The device's share of the absolute mechanical work ∫|τ·q̇| of assistance plus patient.
    share: f64,
    /// Fraction of the steps with every |e_j| within the tunnel.
    inside: f64,
    /// Largest |e_j| per joint, rad (in the first repetition from `settle` s on).
    max_error: V4,
    /// RMS error of the patient-effort estimate, N·m, and RMS τ_h, N·m, per joint.
    effort_error: V4,
    effort_rms: V4,
}

/// Per repetition of an assist-as-needed session with capacity from `start` to `end`, the
/// tunnel's wall at rate `wall` (1/s), the largest error counted from `settle` s.
fn aan_session(start: f64, end: f64, reps: u32, wall: f64, settle: f64) -> Vec<Rep> {
    let traj = periodic_reference::<f64>();
    let period = 1.0 / PERIODIC_FREQUENCY;
    let mut human = VoluntaryPatient::new(
        common::arm(),
        device(),
        traj,
        0.0,
        V4::new(30.0, 30.0, 20.0, 3.0),
        V4::new(3.0, 3.0, 2.0, 0.3),
        V4::new(60.0, 60.0, 30.0, 8.0),
        CapacitySchedule { start, end, repetitions: reps, period },
    )
    .unwrap();
    let mut ctrl = modal();
    ctrl.set_mode(assist_with_wall(wall)).unwrap();
    let w = 0.05;
    let per = (period * 1000.0) as usize;
    let mut acc = vec![(0.0, 0.0, 0usize, V4::zeros(), V4::zeros(), V4::zeros()); reps as usize];
    run_loop(
        &mut ctrl,
        &mut human,
        traj.sample(0.0).q,
        per * reps as usize,
        |_, t, _| traj.sample(t),
        |s, c| {
            let k = ((s.t * 1000.0).round() as usize / per).min(reps as usize - 1);
            let a = &mut acc[k];
            a.0 += c.assistance().component_mul(&s.qd).abs().sum();
            a.1 += s.disturbance.component_mul(&s.qd).abs().sum();
            if (s.q - s.reference.q).amax() <= w {
                a.2 += 1;
            }
            if s.t >= settle {
                a.5 = a.5.zip_map(&(s.q - s.reference.q), |m: f64, e: f64| m.max(e.abs()));
            }
            let err = c.effort() - s.disturbance;
            a.3 += err.component_mul(&err);
            a.4 += s.disturbance.component_mul(&s.disturbance);
        },
    );
    let n = per as f64;
    acc.iter()
        .map(|a| Rep {
            share: a.0 / (a.0 + a.1),
            inside: a.2 as f64 / n,
            max_error: a.5,
            effort_error: (a.3 / n).map(f64::sqrt),
            effort_rms: (a.4 / n).map(f64::sqrt),
        })
        .collect()
}

#[test]
fn assist_as_needed_assistance_follows_the_patients_capacity() {
    let w = 0.05;
    for (start, end) in [(0.2, 0.8), (0.8, 0.2)] {
        let reps = aan_session(start, end, 7, 0.0, 0.0);
        for (k, r) in reps.iter().enumerate() {
            println!(
                "capacity {start}→{end} rep {k}: device share {:.3}, inside tunnel {:.3}, max |e| {:?} rad, \
                 effort RMS error {:?} N·m (RMS τ_h {:?})",
                r.share, r.inside, r.max_error, r.effort_error, r.effort_rms
            );
            // Without a wall the path rides past the tunnel's edge, within 1.5 w (1.3 w measured;
            // the wall's test below keeps it at the edge).
            assert!(r.max_error.amax() <= 1.5 * w, "rep {k}: max |e| {:?}", r.max_error);
        }
        assert_share_follows_capacity(&reps, start, end);
    }
}

/// The device's share falls (rises) monotonically within noise (0.02 of the share) as the
/// capacity rises (falls) from `start` to `end`, from > 0.6 to < 0.15 (and back).
fn assert_share_follows_capacity(reps: &[Rep], start: f64, end: f64) {
    for pair in reps.windows(2) {
        let (a, b) = (pair[0].share, pair[1].share);
        if end > start {
            assert!(b <= a + 0.02, "device share rose from {a} to {b} as the capacity grew");
        } else {
            assert!(b >= a - 0.02, "device share fell from {a} to {b} as the capacity fell");
        }
    }
    let (first, last) = (reps[0].share, reps[reps.len() - 1].share);
    if end > start {
        assert!(first > 0.6 && last < 0.15, "share {first} → {last}");
    } else {
        assert!(first < 0.15 && last > 0.6, "share {first} → {last}");
    }
}

#[test]
fn the_wall_keeps_the_assist_as_needed_path_in_the_tunnel() {
    // Without a wall the dead zone on z lets the path out on its way back (ė against e): the
    // session above rides to 1.3 w. With the wall at 200 1/s it stays within 3 % of w once the
    // first half second (the network empty, the torque at the effort limits) has passed, and
    // the device's share still follows the capacity.
    let w = 0.05;
    for (start, end) in [(0.2, 0.8), (0.8, 0.2)] {
        let without = aan_session(start, end, 7, 0.0, 0.5);
        let with = aan_session(start, end, 7, 200.0, 0.5);
        let worst = |reps: &[Rep]| reps.iter().map(|r| r.max_error.amax()).fold(0.0, f64::max);
        println!(
            "capacity {start}→{end}: max |e| without a wall {:.4}, with {:.4} rad",
            worst(&without),
            worst(&with)
        );
        assert!(worst(&without) > 1.05 * w, "without a wall: {}", worst(&without));
        assert!(worst(&with) <= 1.03 * w, "with the wall: {}", worst(&with));
        assert_share_follows_capacity(&with, start, end);
    }
}

#[test]
fn effort_estimate_tracks_the_voluntary_patients_torque_in_transparent_mode() {
    let intention = reach();
    let mut human = patient(intention, CapacitySchedule::constant(1.0));
    let mut ctrl = modal();
    ctrl.set_mode(Mode::transparent()).unwrap();
    let (mut err, mut rms) = (V4::zeros(), V4::zeros());
    let mut n = 0.0;
    run_loop(
        &mut ctrl,
        &mut human,
        intention.sample(0.0).q,
        3000,
        |_, t, _| intention.sample(t),
        |s, c| {
            let e = c.effort() - s.disturbance;
            err += e.component_mul(&e);
            rms += s.disturbance.component_mul(&s.disturbance);
            n += 1.0;
        },
    );
    let (err, rms) = ((err / n).map(f64::sqrt), (rms / n).map(f64::sqrt));
    println!("effort estimate, transparent reach: RMS error {err:?} N·m, RMS τ_h {rms:?} N·m");
    for j in 0..4 {
        assert!(err[j] < 0.25 * rms[j], "joint {j}: RMS error {} vs RMS τ_h {}", err[j], rms[j]);
    }
}

#[test]
fn patient_paced_phase_follows_the_effort_within_its_limits() {
    let params =
        PacingParams { base_rate: 0.0, gain: 0.5, max_rate: 1.5, max_regression: 0.0, smoothing: 0.05 };
    let mut paced = PatientPaced::new(reach(), 1.5, params).unwrap();
    let dt = 1e-3;
    // No effort, no base rate: the phase waits.
    for _ in 0..500 {
        paced.advance(&V4::zeros(), dt);
    }
    assert_eq!(paced.phase(), 0.0);
    // Pushing along the path: ρ rises to its limit, never beyond; the path ends.
    let along = V4::new(0.7, 0.9, 0.8, 0.25).normalize() * 10.0;
    let mut steps = 0;
    while !paced.finished() && steps < 5000 {
        // The path starts at rest at 0.3 s (P' = 0): before then the effort has no direction.
        let r = paced.advance(&along, dt);
        assert!(paced.rate() <= 1.5 + 1e-12 && r.q.iter().all(|x| x.is_finite()));
        steps += 1;
    }
    assert!(paced.phase() == 0.0 || paced.finished(), "phase {}", paced.phase());
    // From mid-path, pushing back with no regression allowed: the phase never decreases.
    let mut paced = PatientPaced::new(reach(), 1.5, PacingParams { base_rate: 0.5, ..params }).unwrap();
    for _ in 0..800 {
        paced.advance(&V4::zeros(), dt);
    }
    let mid = paced.phase();
    assert!(mid > 0.35, "phase {mid}");
    for _ in 0..300 {
        let before = paced.phase();
        paced.advance(&(-along), dt);
        assert!(paced.phase() >= before);
    }
    // With regression allowed it moves back, no faster than ρ_back.
    let mut back =
        PatientPaced::new(reach(), 1.5, PacingParams { base_rate: 0.5, max_regression: 0.2, ..params })
            .unwrap();
    for _ in 0..800 {
        back.advance(&V4::zeros(), dt);
    }
    let mid = back.phase();
    for _ in 0..300 {
        back.advance(&(-along), dt);
        assert!(back.rate() >= -0.2 - 1e-12);
    }
    assert!(back.phase() < mid, "{} vs {mid}", back.phase());
    assert!(PatientPaced::new(reach(), 0.0, params).is_err());
    assert!(PatientPaced::new(reach(), 1.5, PacingParams { max_rate: -1.0, ..params }).is_err());
}

#[test]
fn a_stronger_patient_advances_a_paced_reference_faster() {
    let phase_at = |capacity: f64| {
        let params =
            PacingParams { base_rate: 0.1, gain: 0.3, max_rate: 1.5, max_regression: 0.1, smoothing: 0.1 };
        // The same reach as a path from s = 0 (1.2 path seconds).
        let path = MinimumJerk::new(reach().sample(0.0).q, reach().sample(2.0).q, 0.0, 1.2).unwrap();
        let paced = Cell::new(PatientPaced::new(path, 1.2, params).unwrap());
        let mut human = patient(reach(), CapacitySchedule::constant(capacity));
        let mut ctrl = modal();
        ctrl.set_mode(impedance()).unwrap();
        run_loop(
            &mut ctrl,
            &mut human,
            reach().sample(0.0).q,
            1500,
            |_, _, c| {
                let mut p = paced.get();
                let r = p.advance(c.effort(), 1e-3);
                paced.set(p);
                r
            },
            |_, _| {},
        );
        paced.get().phase()
    };
    let (weak, strong) = (phase_at(0.3), phase_at(1.0));
    println!("paced phase after 1.5 s: weak {weak} s, strong {strong} s (of 1.2)");
    assert!(strong > weak + 0.1 && weak > 0.15, "weak {weak}, strong {strong}");
}

#[test]
fn modes_refuse_bad_parameters_naming_them() {
    let mut ctrl = modal();
    let bad = Mode::Impedance(Impedance {
        stiffness: V4::new(1.0, -1.0, 1.0, 1.0),
        damping: V4::zeros(),
        inertia_feedforward: false,
    });
    assert_eq!(
        ctrl.set_mode(bad),
        Err(exo_core::Error::InvalidGain { gain: exo_core::Gain::Impedance, joint: 1 })
    );
    let bad = Mode::AssistAsNeeded(AssistAsNeeded {
        forgetting: 0.3,
        tunnel: V4::repeat(0.05),
        bound: V4::new(1.0, 1.0, 0.0, 1.0),
        wall: 0.0,
    });
    assert_eq!(
        ctrl.set_mode(bad),
        Err(exo_core::Error::InvalidGain { gain: exo_core::Gain::AssistAsNeeded, joint: 2 })
    );
    assert_eq!(
        ctrl.set_rate_limit(V4::new(1.0, 1.0, 1.0, f64::NAN)),
        Err(exo_core::Error::InvalidGain { gain: exo_core::Gain::RateLimit, joint: 3 })
    );
    assert_eq!(ctrl.mode(), &Mode::Tracking);
}

#[test]
fn every_mode_runs_in_single_precision() {
    let arm = exoskeleton_arm(1.75f32, 75.0).unwrap();
    let inner =
        RbfnnDob::<f32, 4, 4, 128>::with_default_network(arm, RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    let mut ctrl = ModalController::new(inner, device_arm(1.75f32, 75.0).unwrap());
    let q = SVector::<f32, 4>::new(0.3, 0.5, 1.0, 0.1);
    let modes = [
        Mode::Tracking,
        Mode::transparent(),
        Mode::Impedance(Impedance {
            stiffness: SVector::repeat(10.0),
            damping: SVector::repeat(1.0),
            inertia_feedforward: true,
        }),
        Mode::AssistAsNeeded(AssistAsNeeded {
            forgetting: 0.3,
            tunnel: SVector::repeat(0.05),
            bound: SVector::repeat(5.0),
            wall: 200.0,
        }),
    ];
    for (k, m) in modes.iter().enumerate() {
        ctrl.set_mode(*m).unwrap();
        for i in 0..50 {
            let t = (k * 50 + i) as f32 * 1e-3;
            let tau =
                ctrl.step(t, &State::at_rest(q), &Reference::hold(q + SVector::repeat(0.01)), 1e-3).unwrap();
            assert!(tau.iter().zip(arm.effort_limits().iter()).all(|(t, l)| t.is_finite() && t.abs() <= *l));
        }
    }
}

#[test]
fn changing_stiffness_or_gains_online_is_bumpless() {
    let traj = periodic_reference::<f64>();
    let mut human = patient(traj, CapacitySchedule::constant(0.5));
    let mut ctrl = modal();
    let step_limit = ctrl.rate_limit() * 1e-3;
    let soft = Mode::Impedance(Impedance {
        stiffness: V4::new(5.0, 5.0, 3.0, 0.5),
        damping: V4::new(1.0, 1.0, 0.5, 0.05),
        inertia_feedforward: false,
    });
    let mut last: Option<V4> = None;
    let switched = Cell::new(false);
    run_loop(
        &mut ctrl,
        &mut human,
        traj.sample(0.0).q,
        6000,
        |k, t, c| {
            switched.set(true);
            match k {
                1500 => c.set_mode(impedance()).unwrap(),
                2500 => c.set_mode(soft).unwrap(),
                3500 => c.set_mode(Mode::Tracking).unwrap(),
                4500 => {
                    let mut g = *c.inner().gains();
                    g.k_l *= 3.0;
                    g.k_obs *= 2.0;
                    c.set_gains(g).unwrap();
                }
                _ => switched.set(false),
            }
            traj.sample(t)
        },
        |s, _| {
            if let (Some(l), true) = (last, switched.get()) {
                let ratio = (s.raw_torque - l).abs().component_div(&step_limit).max();
                assert!(ratio <= 1.0 + 1e-9, "t = {}: a parameter change moved τ by {ratio} × rate·dt", s.t);
            }
            last = Some(s.raw_torque);
        },
    );
    assert!(!ctrl.in_transition());
    assert_eq!(ctrl.inner().gains().k_obs, V4::repeat(8.0));
}

#[test]
fn a_new_observer_gain_keeps_the_estimate_at_the_current_velocity() {
    let mut obs = exo_core::DisturbanceObserver::new(V4::repeat(4.0)).unwrap();
    let (mk, qd) = (V4::new(0.3, 0.3, 0.05, 0.004), V4::new(0.5, -0.3, 0.8, 0.1));
    for _ in 0..50 {
        obs.update(&mk, &V4::repeat(1.0), &V4::new(2.0, -1.0, 0.5, 0.1), &qd, 1e-3).unwrap();
    }
    let before = obs.estimate(&qd);
    obs.set_gain_keeping_estimate(V4::repeat(9.0), &qd).unwrap();
    assert!((obs.estimate(&qd) - before).amax() < 1e-12);
    assert_eq!(obs.gain(), &V4::repeat(9.0));
    // At another velocity the new gain shows (Q̂ = D̂ + K q̇).
    assert!((obs.estimate(&V4::zeros()) - (before - qd * 9.0)).amax() < 1e-12);
    assert!(obs.set_gain_keeping_estimate(V4::repeat(-1.0), &qd).is_err());
    assert_eq!(obs.gain(), &V4::repeat(9.0));
}

#[test]
fn a_wall_faster_than_the_control_rate_allows_runs_at_its_limit() {
    // ω_w is capped at 0.5 / dt in the step: at 1 kHz a wall of 10⁶ 1/s gives the torques of a
    // 500 1/s wall, and those differ from no wall (the error is beyond the tunnel).
    let torques = |wall: f64| {
        let mut ctrl = modal();
        ctrl.set_mode(assist_with_wall(wall)).unwrap();
        let q = V4::new(0.3, 0.8, 1.2, -0.1);
        let reference = Reference::hold(q + V4::repeat(0.08));
        (0..20)
            .map(|i| ctrl.step(i as f64 * 1e-3, &State::at_rest(q), &reference, 1e-3).unwrap())
            .collect::<Vec<_>>()
    };
    let (fast, limit, none) = (torques(1e6), torques(500.0), torques(0.0));
    assert_eq!(fast, limit);
    assert!(limit.iter().zip(&none).any(|(a, b)| (a - b).amax() > 1e-3));
}
