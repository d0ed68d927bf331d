//! Human-torque models: values at hand-computed states and sign conventions.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use exo_core::{
    ActiveAssisted, Disturbance, MinimumJerk, NoDisturbance, PaperDisturbance, PassiveJoint, Resistive,
    SVector, Scaled, State, Sum, Trajectory,
};

use crate::common;

type V = SVector<f64, 4>;

fn st(q: V, qd: V) -> State<f64, 4> {
    State { q, qd }
}

#[test]
fn passive_joint_is_a_spring_damper_about_rest() {
    let mut p =
        PassiveJoint::new(V::new(3.0, 3.0, 2.0, 1.0), V::new(0.3, 0.3, 0.2, 0.1), V::new(0.1, 0.2, 0.6, 0.0))
            .unwrap();
    let tau = p.torque(0.0, &st(V::new(0.6, 0.2, 0.1, -0.2), V::new(0.0, 1.0, -2.0, 0.5)));
    // −K(q − q_rest) − B q̇, by hand.
    let want = V::new(-3.0 * 0.5, -0.3, -2.0 * (-0.5) - 0.2 * (-2.0), -1.0 * (-0.2) - 0.05);
    assert!((tau - want).norm() < 1e-12, "{tau:?} vs {want:?}");
    // Dissipative at the rest posture: τ·q̇ ≤ 0.
    let v = V::new(1.0, -1.0, 0.5, 2.0);
    assert!(p.torque(0.0, &st(*p.rest(), v)).dot(&v) < 0.0);
    assert!(PassiveJoint::new(V::repeat(-1.0), V::zeros(), V::zeros()).is_err());
    assert!(PassiveJoint::new(V::zeros(), V::repeat(f64::NAN), V::zeros()).is_err());
    let arm = PassiveJoint::<f64, 4>::arm();
    assert_eq!(arm.stiffness()[0], 3.0);
}

#[test]
fn resistive_opposes_motion() {
    let mut r = Resistive::new(V::new(4.0, 4.0, 3.0, 0.3), V::new(2.0, 2.0, 1.5, 0.2), 0.1).unwrap();
    let v = V::new(0.5, -0.5, 0.0, 0.05);
    let tau = r.torque(3.0, &st(V::repeat(0.3), v));
    let want = V::new(
        -4.0 * 0.5 - 2.0 * 5f64.tanh(),
        4.0 * 0.5 + 2.0 * 5f64.tanh(),
        0.0,
        -0.3 * 0.05 - 0.2 * 0.5f64.tanh(),
    );
    assert!((tau - want).norm() < 1e-12, "{tau:?} vs {want:?}");
    for (t, x) in tau.iter().zip(v.iter()) {
        assert!(t * x <= 0.0);
    }
    assert!(Resistive::new(V::zeros(), V::zeros(), 0.0).is_err());
    assert!(Resistive::<f64, 4>::arm().speed() > 0.0);
}

#[test]
fn active_assisted_is_a_delayed_fraction_of_the_nominal_inverse_dynamics() {
    let arm = common::arm();
    let reference =
        MinimumJerk::new(V::new(0.2, 0.3, 0.5, 0.0), V::new(0.6, 1.0, 1.5, 0.2), 0.0, 2.0).unwrap();
    let beta = V::new(0.3, 0.3, 0.2, 0.1);
    let mut a = ActiveAssisted::new(arm, reference, beta, 0.2).unwrap();
    let any_state = st(V::repeat(9.0), V::repeat(-9.0)); // ignored: a function of time only
    for t in [0.0, 0.1, 0.7, 1.3, 3.0] {
        let r = reference.sample((t - 0.2_f64).max(0.0));
        let want = arm.inverse_dynamics(&r.q, &r.qd, &r.qdd).component_mul(&beta);
        let got = a.torque(t, &any_state);
        assert!((got - want).norm() < 1e-12, "t = {t}");
    }
    // At rest at the start the patient carries β of the gravity torque (same sign as G).
    let g = arm.gravity(&V::new(0.2, 0.3, 0.5, 0.0));
    let tau0 = a.torque(0.0, &any_state);
    for i in 0..4 {
        assert!((tau0[i] - beta[i] * (g[i] + arm.friction(&V::zeros())[i])).abs() < 1e-9);
    }
    assert!(ActiveAssisted::new(arm, reference, beta, -0.1).is_err());
    assert!(ActiveAssisted::new(arm, reference, V::repeat(-0.5), 0.1).is_err());
}

#[test]
fn sum_and_scaled_combine() {
    let s = st(V::new(0.3, 0.4, 1.0, 0.1), V::new(0.2, -0.1, 0.3, 0.4));
    let mut passive = PassiveJoint::<f64, 4>::arm();
    let mut paper = PaperDisturbance;
    let want = passive.torque(1.5, &s) + paper.torque(1.5, &s);
    let mut sum = Sum::new(PassiveJoint::<f64, 4>::arm(), PaperDisturbance);
    assert!((sum.torque(1.5, &s) - want).norm() < 1e-12);
    let mut nested = Scaled::new(Sum::new(sum, NoDisturbance), 2.0);
    assert!((nested.torque(1.5, &s) - want * 2.0).norm() < 1e-12);
    nested.reset();
}

#[test]
fn f32_models_compile_and_agree() {
    let mut r = Resistive::<f32, 4>::arm();
    let s = State { q: SVector::<f32, 4>::zeros(), qd: SVector::<f32, 4>::repeat(1.0) };
    assert!((r.torque(0.0, &s)[0] + 4.0 + 2.0 * 10f32.tanh()).abs() < 1e-5);
    let mut p = Sum::new(PassiveJoint::<f32, 4>::arm(), NoDisturbance);
    assert!(p.torque(0.0, &s).iter().all(|x| x.is_finite()));
}
