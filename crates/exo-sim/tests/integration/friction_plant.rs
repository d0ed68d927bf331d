//! The plant integrates a description's own joint friction at the controller's dt
//! (`exo_core::friction_substeps`): a light wrist with `<dynamics damping="0.5" friction="1"/>`
//! (tests/data/urdf/lab_friction_wrist.urdf) at dt = 1 ms, against a dt = 1e-5 s reference.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    exoskeleton_arm, friction_substeps, rk4, simulate, Chain, Controller, Divergence, FrictionStepError,
    FrictionTerm, Hold, NoDisturbance, Reference, SVector, SimConfig, State, Status, StepResult,
};
use exo_sim::describe_status;
use exo_urdf::{parse_urdf, ImportOptions};
use std::time::Instant;

/// No actuator torque: the arm moves under gravity and its own friction only.
struct ZeroTorque;

impl<const N: usize> Controller<f64, N> for ZeroTorque {
    fn reset(&mut self) {}
    fn step(&mut self, _: f64, _: &State<f64, N>, _: &Reference<f64, N>, _: f64) -> StepResult<f64, N> {
        Ok(SVector::zeros())
    }
}

fn wrist() -> Chain<f64, 3> {
    let path = format!("{}/../../tests/data/urdf/lab_friction_wrist.urdf", env!("CARGO_MANIFEST_DIR"));
    parse_urdf(&path, &ImportOptions::default()).unwrap().to_chain::<3>().unwrap()
}

/// The wrist set moving: every joint starts fast, so the friction's stiff transient is crossed.
fn start() -> State<f64, 3> {
    State { q: SVector::from([0.3, -0.4, 0.1]), qd: SVector::from([2.0, -3.0, 4.0]) }
}

/// Zero-torque run of `plant` from `x0` for `duration` s at `dt`: the positions at every
/// multiple of `every` steps, and the outcome's status.
fn zero_torque<const N: usize>(
    plant: &Chain<f64, N>,
    x0: State<f64, N>,
    dt: f64,
    duration: f64,
    every: usize,
) -> (Vec<SVector<f64, N>>, Status<f64>, State<f64, N>) {
    let config = SimConfig { dt, duration, speed_bound: 1e3, ..SimConfig::default() };
    let mut qs = Vec::new();
    let mut k = 0usize;
    let out = simulate(plant, &mut ZeroTorque, &mut NoDisturbance, &Hold(x0.q), x0, &config, |s| {
        if k.is_multiple_of(every) {
            qs.push(s.q);
        }
        k += 1;
        true
    })
    .unwrap();
    qs.push(out.final_state.q);
    (qs, out.status, out.final_state)
}

fn max_gap<const N: usize>(a: &[SVector<f64, N>], b: &[SVector<f64, N>]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).amax()).fold(0.0, f64::max)
}

#[test]
fn explicit_rk4_at_one_millisecond_diverges_on_the_wrist_friction() {
    // What the plant did before it chose its sub-steps: one RK4 step per 1 ms period.
    let arm = wrist();
    let mut x = start();
    let zero = SVector::zeros();
    let mut blew_up = false;
    for k in 0..10 {
        match rk4(&x, k as f64 * 1e-3, 1e-3, |_, s| arm.forward_dynamics(&s.q, &s.qd, &zero)) {
            Ok(next) if next.is_finite() && next.qd.amax() < 50.0 => x = next,
            _ => {
                blew_up = true;
                break;
            }
        }
    }
    assert!(blew_up, "explicit RK4 at 1 ms stayed bounded: {x:?}");
    // The sub-step count the plant now takes there is large (h·λ ≈ 1 per sub-step).
    let n = friction_substeps(&arm, &start().q, 1e-3).unwrap();
    assert!((50..=1000).contains(&n), "{n} sub-steps");
}

#[test]
fn zero_torque_run_at_one_millisecond_matches_a_fine_step_reference_and_settles() {
    let arm = wrist();
    let t0 = Instant::now();
    let (coarse, status, last) = zero_torque(&arm, start(), 1e-3, 2.0, 1);
    let coarse_time = t0.elapsed();
    assert_eq!(status, Status::Completed);
    let t0 = Instant::now();
    let (fine, fine_status, _) = zero_torque(&arm, start(), 1e-5, 2.0, 100);
    let fine_time = t0.elapsed();
    assert_eq!(fine_status, Status::Completed);
    let gap = max_gap(&coarse, &fine);
    eprintln!(
        "wrist, zero torque, 2 s: dt = 1 ms vs 1e-5 s: max |Δq| = {gap:.3e} rad ({:?} vs {:?})",
        coarse_time, fine_time
    );
    assert!(gap < 1e-3, "max |Δq| = {gap} rad");
    assert!(coarse.iter().all(|q| q.iter().all(|x| x.is_finite())));
    // Settled: the Coulomb friction (1 N·m) holds the light links against gravity (≈ 0.03 N·m),
    // so what is left is the smoothed Coulomb term's creep, v·G/c ≈ 1e-3 rad/s.
    assert!(last.qd.amax() < 1e-2, "still moving at {:?} rad/s", last.qd);
}

#[test]
fn the_default_arm_keeps_one_sub_step_and_its_run_bit_for_bit() {
    // The default arm's friction is mild at 1 ms: the plant takes `substeps` = 1, and a run is
    // exactly the one-RK4-step-per-period loop.
    let arm = exoskeleton_arm(1.75, 75.0).unwrap();
    let x0 = State { q: SVector::from([0.3, 0.5, 1.0, 0.1]), qd: SVector::from([0.5, -1.0, 2.0, -3.0]) };
    for k in 0..64 {
        let q = SVector::from_fn(|i, _| {
            let j = arm.joints()[i].limits;
            j.lower + (j.upper - j.lower) * ((k * (i + 3)) % 17) as f64 / 16.0
        });
        assert_eq!(friction_substeps(&arm, &q, 1e-3), Ok(1), "at {q:?}");
    }
    let (qs, status, _) = zero_torque(&arm, x0, 1e-3, 0.5, 1);
    assert_eq!(status, Status::Completed);
    let mut x = x0;
    let zero = SVector::zeros();
    for (k, q) in qs.iter().enumerate().take(qs.len() - 1) {
        assert_eq!(*q, x.q, "step {k}");
        x = rk4(&x, k as f64 * 1e-3, 1e-3, |_, s| arm.forward_dynamics(&s.q, &s.qd, &zero)).unwrap();
    }
}

#[test]
fn a_frictionless_arm_needs_one_sub_step_without_a_mass_matrix() {
    let arm = wrist();
    let mut joints = *arm.joints();
    for j in joints.iter_mut() {
        j.friction.viscous = 0.0;
        j.friction.coulomb = 0.0;
    }
    let bare = Chain::new(joints, arm.gravity_vector()).unwrap();
    assert_eq!(bare.friction_stiffness(&start().q).unwrap().rate, 0.0);
    assert_eq!(friction_substeps(&bare, &start().q, 1e-2), Ok(1));
}

#[test]
fn friction_too_stiff_to_integrate_names_the_joint_and_the_term() {
    let arm = wrist();
    let mut joints = *arm.joints();
    joints[2].friction.coulomb_velocity = 1e-6; // a description error: a Coulomb step at 1 µrad/s
    let stiff = Chain::new(joints, arm.gravity_vector()).unwrap();
    match friction_substeps(&stiff, &start().q, 1e-3) {
        Err(FrictionStepError::TooStiff(s)) => {
            assert_eq!((s.joint, s.term), (2, FrictionTerm::Coulomb));
            assert!(s.rate > 1e9, "{}", s.rate);
        }
        other => panic!("{other:?}"),
    }
    let (_, status, _) = zero_torque(&stiff, start(), 1e-3, 0.1, 1);
    let Status::Diverged {
        t,
        reason: Divergence::StiffFriction { joint: 2, term: FrictionTerm::Coulomb, .. },
    } = status
    else {
        panic!("{status:?}")
    };
    assert_eq!(t, 0.0);
    let text = describe_status(&status, |e| format!("{e}")).reason.unwrap();
    for part in ["joint 2", "Coulomb friction", "coulomb_velocity", "sub-steps", "dt"] {
        assert!(text.contains(part), "{part:?} not in {text:?}");
    }
    // Viscous damping named as such.
    let mut joints = *arm.joints();
    joints[1].friction.viscous = 5e3;
    let damped = Chain::new(joints, arm.gravity_vector()).unwrap();
    match friction_substeps(&damped, &start().q, 1e-3) {
        Err(FrictionStepError::TooStiff(s)) => assert_eq!((s.joint, s.term), (1, FrictionTerm::Viscous)),
        other => panic!("{other:?}"),
    }
}

/// The alternative measured against the sub-steps: MuJoCo's implicit joint damping, one
/// semi-implicit Euler step per period with (M + dt·D) q̈ = τ − C q̇ − G − τ_f(q̇), D the
/// friction's slope at q̇ (diagonal). Printed for docs/model.md; asserted only where it is
/// worse than the sub-steps (its first order on the default arm's swing).
fn implicit_euler_run<const N: usize>(
    plant: &Chain<f64, N>,
    x0: State<f64, N>,
    dt: f64,
    steps: usize,
) -> Vec<SVector<f64, N>> {
    let mut x = x0;
    let mut out = vec![x.q];
    for _ in 0..steps {
        let bias = plant.inverse_dynamics(&x.q, &x.qd, &SVector::zeros());
        let mut m = plant.mass_matrix(&x.q);
        for (i, j) in plant.joints().iter().enumerate() {
            let f = &j.friction;
            let s = 1.0 / (x.qd[i] / f.coulomb_velocity).cosh();
            m[(i, i)] += dt * (f.viscous + f.coulomb / f.coulomb_velocity * s * s);
        }
        let qdd = m.cholesky().unwrap().solve(&(-bias));
        x.qd += qdd * dt;
        x.q += x.qd * dt;
        out.push(x.q);
    }
    out
}

#[test]
fn implicit_euler_friction_is_first_order_where_the_sub_steps_are_not() {
    let default = exoskeleton_arm(1.75, 75.0).unwrap();
    let x4 = State { q: SVector::from([0.3, 0.5, 1.0, 0.1]), qd: SVector::from([0.5, -1.0, 2.0, -3.0]) };
    let wrist = wrist();
    let report = |name: &str, sub: f64, imp: f64, t_sub: f64, t_imp: f64| {
        eprintln!(
            "{name}: zero torque, 2 s at 1 ms, max |Δq| to the 1e-5 s reference: sub-steps {sub:.2e} rad \
             ({t_sub:.3} s), implicit Euler {imp:.2e} rad ({t_imp:.3} s)"
        );
    };
    {
        let fine = zero_torque(&wrist, start(), 1e-5, 2.0, 100).0;
        let t = Instant::now();
        let sub = zero_torque(&wrist, start(), 1e-3, 2.0, 1).0;
        let t_sub = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let imp = implicit_euler_run(&wrist, start(), 1e-3, 2000);
        let t_imp = t.elapsed().as_secs_f64();
        report("wrist", max_gap(&sub, &fine), max_gap(&imp, &fine), t_sub, t_imp);
    }
    let fine = zero_torque(&default, x4, 1e-5, 2.0, 100).0;
    let t = Instant::now();
    let sub = zero_torque(&default, x4, 1e-3, 2.0, 1).0;
    let t_sub = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let imp = implicit_euler_run(&default, x4, 1e-3, 2000);
    let t_imp = t.elapsed().as_secs_f64();
    let (gs, gi) = (max_gap(&sub, &fine), max_gap(&imp, &fine));
    report("default arm", gs, gi, t_sub, t_imp);
    assert!(gs < 1e-6 && gi > 1e-3, "sub-steps {gs:e}, implicit Euler {gi:e}");
}

/// The plant step computes its first RK4 stage and the friction's sub-step count from one mass
/// matrix factor (`Chain::forward_dynamics_and_mobility`): the run is bit for bit the two-factor
/// algorithm — n = max(1, `friction_substeps`) from the step's start, then n RK4 steps of
/// `forward_dynamics` — on the default arm (one sub-step) and on the light wrist (hundreds).
fn the_shared_factor_is_the_same_plant<const N: usize>(
    plant: &Chain<f64, N>,
    x0: State<f64, N>,
    steps: usize,
) {
    let dt = 1e-3;
    let (_, status, fast) = zero_torque(plant, x0, dt, steps as f64 * dt, usize::MAX);
    assert_eq!(status, Status::Completed);
    let mut x = x0;
    for k in 0..steps {
        let n = friction_substeps(plant, &x.q, dt).unwrap().max(1);
        let h = dt / n as f64;
        for j in 0..n {
            let t = k as f64 * dt + h * j as f64;
            x = rk4(&x, t, h, |_, s| plant.forward_dynamics(&s.q, &s.qd, &SVector::zeros())).unwrap();
        }
    }
    for (a, b) in fast.q.iter().chain(fast.qd.iter()).zip(x.q.iter().chain(x.qd.iter())) {
        assert_eq!(a.to_bits(), b.to_bits(), "{fast:?} against {x:?}");
    }
}

#[test]
fn one_factor_per_step_integrates_the_same_plant_bit_for_bit() {
    let arm = exoskeleton_arm(1.75, 75.0).unwrap();
    let x0 = State { q: SVector::from([0.2, 0.4, 0.8, 0.1]), qd: SVector::from([1.0, -1.0, 2.0, 3.0]) };
    the_shared_factor_is_the_same_plant(&arm, x0, 500);
    the_shared_factor_is_the_same_plant(&wrist(), start(), 50);
}
