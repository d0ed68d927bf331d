//! Property tests of the rigid-body dynamics on the default arm and on random chains.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::needless_range_loop,
    missing_docs
)]

use exo_core::{
    exoskeleton_arm, rk4, Chain, Friction, Joint, Limits, Matrix3, SMatrix, SVector, State, Vector3,
};

use crate::common;
use common::arm;
use proptest::prelude::*;

type V4 = SVector<f64, 4>;

fn frictionless(c: &Chain<f64, 4>) -> Chain<f64, 4> {
    let mut joints = *c.joints();
    for j in joints.iter_mut() {
        j.friction = Friction { viscous: 0.0, coulomb: 0.0, coulomb_velocity: 1.0 };
    }
    Chain::new(joints, c.gravity_vector()).unwrap()
}

fn v4() -> impl Strategy<Value = V4> {
    prop::array::uniform4(-3.0f64..3.0).prop_map(V4::from)
}

/// A random but physical chain: arbitrary offsets, orientations and axes, masses and inertias.
fn random_chain() -> impl Strategy<Value = Chain<f64, 4>> {
    let joint = (
        prop::array::uniform3(-0.3f64..0.3),
        prop::array::uniform3(-3.2f64..3.2),
        prop::array::uniform3(-1.0f64..1.0),
        0.1f64..3.0,
        prop::array::uniform3(-0.2f64..0.2),
        prop::array::uniform3(0.001f64..0.05),
        prop::array::uniform3(-3.2f64..3.2),
    )
        .prop_map(|(xyz, rpy, axis, mass, com, moments, rot)| {
            let mut axis = Vector3::from(axis);
            if axis.norm() < 0.1 {
                axis = Vector3::z();
            }
            // Principal moments of a positive mass distribution Σ = diag(s): I = tr(Σ)·1 − Σ,
            // which always satisfy the triangle inequality; rotated arbitrarily.
            let s = Vector3::from(moments);
            let p = Vector3::repeat(s.sum()) - s;
            let r = nalgebra::Rotation3::from_euler_angles(rot[0], rot[1], rot[2]).into_inner();
            Joint {
                origin_xyz: Vector3::from(xyz),
                origin_rpy: Vector3::from(rpy),
                axis,
                mass,
                com: Vector3::from(com),
                inertia: r * Matrix3::from_diagonal(&p) * r.transpose(),
                limits: Limits { lower: -3.0, upper: 3.0, velocity: 5.0, effort: 50.0 },
                friction: Friction { viscous: 0.0, coulomb: 0.0, coulomb_velocity: 1.0 },
            }
        });
    prop::array::uniform4(joint).prop_map(|j| Chain::new(j, Vector3::new(0.0, 0.0, -9.81)).unwrap())
}

fn rel_close(a: f64, b: f64, tol: f64, scale: f64) -> bool {
    (a - b).abs() <= tol * (scale.abs() + 1e-12)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn mass_matrix_is_symmetric_positive_definite(c in random_chain(), q in v4()) {
        let m = c.mass_matrix(&q);
        prop_assert!((m - m.transpose()).norm() <= 1e-12 * m.norm());
        let eig = m.symmetric_eigenvalues();
        prop_assert!(eig.min() > 0.0, "eigenvalues {eig}");
    }

    #[test]
    fn mass_matrix_matches_rnea_columns(c in random_chain(), q in v4()) {
        // M e_k = ID(q, 0, e_k) − G(q).
        let m = c.mass_matrix(&q);
        let g = c.gravity(&q);
        for k in 0..4 {
            let col = c.inverse_dynamics(&q, &V4::zeros(), &V4::ith(k, 1.0)) - g;
            prop_assert!((col - m.column(k)).norm() <= 1e-10 * (1.0 + m.norm()));
        }
    }

    #[test]
    fn mdot_minus_2c_is_skew_symmetric(c in random_chain(), q in v4(), qd in v4()) {
        let h = 1e-6;
        let mdot = (c.mass_matrix(&(q + qd * h)) - c.mass_matrix(&(q - qd * h))) / (2.0 * h);
        let s = mdot - 2.0 * c.coriolis_matrix(&q, &qd);
        let scale = mdot.norm() + c.coriolis_matrix(&q, &qd).norm() + 1e-9;
        prop_assert!((s + s.transpose()).norm() <= 1e-6 * scale, "skew defect {}", (s + s.transpose()).norm());
    }

    #[test]
    fn coriolis_matrix_times_qd_is_the_coriolis_vector(c in random_chain(), q in v4(), qd in v4()) {
        let a = c.coriolis_matrix(&q, &qd) * qd;
        let b = c.coriolis(&q, &qd);
        prop_assert!((a - b).norm() <= 1e-10 * (1.0 + b.norm()));
    }

    #[test]
    fn mass_matrix_partials_match_finite_differences(c in random_chain(), q in v4()) {
        let d = c.mass_matrix_partials(&q);
        let h = 1e-6;
        for k in 0..4 {
            let dq = V4::ith(k, h);
            let fd = (c.mass_matrix(&(q + dq)) - c.mass_matrix(&(q - dq))) / (2.0 * h);
            prop_assert!((fd - d[k]).norm() <= 1e-6 * (1.0 + fd.norm()));
        }
    }

    #[test]
    fn inverse_dynamics_inverts_forward_dynamics(q in v4(), qd in v4(), tau in prop::array::uniform4(-30.0f64..30.0)) {
        let c = arm();
        let tau = V4::from(tau);
        let qdd = c.forward_dynamics(&q, &qd, &tau).unwrap();
        let back = c.inverse_dynamics(&q, &qd, &qdd);
        prop_assert!((back - tau).norm() <= 1e-9 * (1.0 + tau.norm()), "{back} vs {tau}");
    }

    #[test]
    fn random_chain_inverse_dynamics_inverts_forward_dynamics(c in random_chain(), q in v4(), qd in v4(), tau in v4()) {
        let qdd = c.forward_dynamics(&q, &qd, &tau).unwrap();
        let back = c.inverse_dynamics(&q, &qd, &qdd);
        prop_assert!((back - tau).norm() <= 1e-8 * (1.0 + tau.norm() + qdd.norm()));
    }

    #[test]
    fn gravity_is_the_gradient_of_potential_energy(c in random_chain(), q in v4()) {
        let g = c.gravity(&q);
        let h = 1e-6;
        for k in 0..4 {
            let dq = V4::ith(k, h);
            let fd = (c.potential_energy(&(q + dq)) - c.potential_energy(&(q - dq))) / (2.0 * h);
            prop_assert!(rel_close(fd, g[k], 1e-6, 1.0 + g.norm()), "joint {k}: {fd} vs {}", g[k]);
        }
    }

    #[test]
    fn kinetic_energy_is_positive(c in random_chain(), q in v4(), qd in v4()) {
        prop_assume!(qd.norm() > 1e-3);
        prop_assert!(c.kinetic_energy(&q, &qd) > 0.0);
    }
}

/// Largest |E(t) − E(0)| over 10 s of the unforced, frictionless default arm integrated by RK4.
fn rk4_energy_drift(dt: f64) -> (f64, f64) {
    let c = frictionless(&arm());
    let start = State { q: V4::new(0.8, 0.9, 1.2, 0.2), qd: V4::new(1.0, -0.5, 1.5, 2.0) };
    let energy = |s: &State<f64, 4>| c.kinetic_energy(&s.q, &s.qd) + c.potential_energy(&s.q);
    let e0 = energy(&start);
    let zero = V4::zeros();
    let mut s = start;
    let mut worst: f64 = 0.0;
    for i in 0..(10.0 / dt).round() as usize {
        s = rk4(&s, i as f64 * dt, dt, |_, x| c.forward_dynamics(&x.q, &x.qd, &zero)).unwrap();
        worst = worst.max((energy(&s) - e0).abs());
    }
    (worst, c.kinetic_energy(&start.q, &start.qd))
}

/// RK4 at 1 ms conserves the energy of the unforced, frictionless default arm over 10 s: the
/// largest deviation stays below 1e-4 of the initial kinetic energy (measured 2.2e-5), and it is
/// the integrator's truncation error, not a modelling defect: halving dt divides it by more than
/// 8 (fourth order would give 16).
#[test]
fn rk4_conserves_energy_of_the_free_arm() {
    let (drift, kinetic) = rk4_energy_drift(1e-3);
    assert!(drift <= 1e-4 * kinetic, "energy drift {drift} J of kinetic {kinetic} J");
    let (half, _) = rk4_energy_drift(5e-4);
    assert!(half * 8.0 < drift, "drift at dt/2 {half} J against {drift} J at dt");
}

/// The default arm's total mass is the three segments plus the exoskeleton links.
#[test]
fn default_arm_mass_and_scaling() {
    let c = arm();
    let total: f64 = c.joints().iter().map(|j| j.mass).sum();
    let expected = 75.0 * (0.0271 + 0.0162 + 0.0061) + 0.6 + 1.2 + 0.8 + 0.3;
    assert!((total - expected).abs() < 1e-12, "{total} vs {expected}");
    // A taller, heavier subject has a heavier, longer arm: more inertia about the shoulder.
    let big = exoskeleton_arm(1.90, 90.0).unwrap();
    let q = V4::zeros();
    assert!(big.mass_matrix(&q)[(1, 1)] > c.mass_matrix(&q)[(1, 1)]);
    // Hanging straight down, gravity exerts no torque; with the upper arm horizontal (SP = 90°) it does.
    // (Only the lateral offsets of the exoskeleton links load SR.)
    let g0 = c.gravity(&q);
    assert!(g0[1].abs() < 1e-9 && g0[2].abs() < 1e-9 && g0[3].abs() < 1e-9, "{g0}");
    let g = c.gravity(&V4::new(0.0, core::f64::consts::FRAC_PI_2, 0.0, 0.0));
    assert!(g[1] > 10.0, "SP gravity torque {}", g[1]);
    assert!(exoskeleton_arm(0.0, 75.0).is_err());
    assert!(exoskeleton_arm(1.75, f64::NAN).is_err());
}

#[test]
fn invalid_parameters_are_rejected_with_the_joint_index() {
    let mut joints = *arm().joints();
    joints[2].mass = -1.0;
    let err = Chain::new(joints, Vector3::new(0.0, 0.0, -9.81)).unwrap_err();
    assert_eq!(err, exo_core::Error::InvalidParameter { joint: 2, param: exo_core::Param::Mass });
    let mut joints = *arm().joints();
    joints[3].inertia = Matrix3::from_diagonal(&Vector3::new(1.0, 0.1, 0.1));
    let err = Chain::new(joints, Vector3::new(0.0, 0.0, -9.81)).unwrap_err();
    assert_eq!(err, exo_core::Error::InvalidParameter { joint: 3, param: exo_core::Param::Inertia });
    let mut joints = *arm().joints();
    joints[0].axis = Vector3::zeros();
    assert!(Chain::new(joints, Vector3::new(0.0, 0.0, -9.81)).is_err());
}

/// A joint that moves no mass (its link and every link after it massless) makes M(q) singular
/// everywhere: refused when the chain is built, naming that joint, where before every
/// forward-dynamics call failed later. A massless link inside the chain, with mass after it, is
/// fine.
#[test]
fn a_joint_that_moves_no_mass_is_refused_naming_it() {
    let g = Vector3::new(0.0, 0.0, -9.81);
    for last in [3, 2] {
        let mut joints = *arm().joints();
        for j in joints.iter_mut().skip(last) {
            j.mass = 0.0;
            j.inertia = Matrix3::zeros();
        }
        let err = Chain::new(joints, g).unwrap_err();
        assert_eq!(
            err,
            exo_core::Error::InvalidParameter { joint: last, param: exo_core::Param::MovedInertia }
        );
    }
    let mut joints = *arm().joints();
    joints[2].mass = 0.0;
    joints[2].inertia = Matrix3::zeros();
    let c = Chain::new(joints, g).unwrap();
    let m = c.mass_matrix(&V4::new(0.3, 0.5, 1.0, 0.1));
    assert!(m.cholesky().is_some(), "{m}");
    // A point mass on the joint's own axis moves no inertia about it either.
    let mut joints = *arm().joints();
    joints[3].com = joints[3].axis * 0.05;
    joints[3].inertia = Matrix3::zeros();
    let err = Chain::new(joints, g).unwrap_err();
    assert_eq!(err, exo_core::Error::InvalidParameter { joint: 3, param: exo_core::Param::MovedInertia });
}

/// The f32 build: the arm and its dynamics in single precision agree with f64 to f32 accuracy.
#[test]
fn f32_smoke() {
    let c32 = exoskeleton_arm(1.75f32, 75.0f32).unwrap();
    let c64 = arm();
    let q32 = SVector::<f32, 4>::new(0.3, 0.5, 1.0, 0.1);
    let qd32 = SVector::<f32, 4>::new(0.2, -0.1, 0.4, 0.3);
    let tau32 = SVector::<f32, 4>::new(1.0, 2.0, -1.0, 0.1);
    let a32 = c32.forward_dynamics(&q32, &qd32, &tau32).unwrap();
    let a64 = c64.forward_dynamics(&q32.cast(), &qd32.cast(), &tau32.cast()).unwrap();
    let err: SMatrix<f64, 4, 1> = a32.cast::<f64>() - a64;
    assert!(err.norm() <= 1e-3 * (1.0 + a64.norm()), "{err}");
}

proptest! {
    /// The dedicated diagonal (first CRBA pass only) equals the full mass matrix's diagonal, on
    /// random physical chains and configurations, to 1e-12 relative (only the order of the
    /// floating-point operations differs).
    #[test]
    fn mass_matrix_diagonal_equals_full_diagonal(chain in random_chain(), q in v4()) {
        let full = chain.mass_matrix(&q).diagonal();
        let diag = chain.mass_matrix_diagonal(&q);
        let scale = full.amax();
        for i in 0..4 {
            prop_assert!((full[i] - diag[i]).abs() <= 1e-12 * scale, "{i}: {} vs {}", full[i], diag[i]);
        }
    }
}

/// A seeded physical chain of N joints (SplitMix64): arbitrary offsets, orientations and masses;
/// axes along ±x, ±y or ±z when `coordinate_axes`, else arbitrary.
fn seeded_chain<const N: usize>(seed: u64, coordinate_axes: bool) -> Chain<f64, N> {
    let mut state = seed;
    let mut u = move |lo: f64, hi: f64| {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    };
    let joints = core::array::from_fn(|_| {
        let mut axis = Vector3::new(u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0));
        if coordinate_axes || axis.norm() < 0.1 {
            let k = (u(0.0, 3.0) as usize).min(2);
            let sign = if u(0.0, 1.0) < 0.5 { -1.0 } else { 1.0 };
            axis = Vector3::zeros();
            axis[k] = sign;
        }
        let s = Vector3::new(u(0.001, 0.05), u(0.001, 0.05), u(0.001, 0.05));
        let p = Vector3::repeat(s.sum()) - s;
        let r = nalgebra::Rotation3::from_euler_angles(u(-3.2, 3.2), u(-3.2, 3.2), u(-3.2, 3.2)).into_inner();
        Joint {
            origin_xyz: Vector3::new(u(-0.3, 0.3), u(-0.3, 0.3), u(-0.3, 0.3)),
            origin_rpy: Vector3::new(u(-3.2, 3.2), u(-3.2, 3.2), u(-3.2, 3.2)),
            axis,
            mass: u(0.1, 3.0),
            com: Vector3::new(u(-0.2, 0.2), u(-0.2, 0.2), u(-0.2, 0.2)),
            inertia: r * Matrix3::from_diagonal(&p) * r.transpose(),
            limits: Limits { lower: -3.0, upper: 3.0, velocity: 5.0, effort: 50.0 },
            friction: Friction { viscous: u(0.0, 0.3), coulomb: u(0.0, 0.3), coulomb_velocity: 0.1 },
        }
    });
    Chain::new(joints, Vector3::new(0.0, 0.0, -9.81)).unwrap()
}

/// ABA and CRBA + Cholesky agree, and both invert the RNEA, for N = 1..8 on seeded chains with
/// general and with coordinate axes.
fn aba_matches_crba<const N: usize>() {
    for seed in 0..40u64 {
        for coordinate in [false, true] {
            let c = seeded_chain::<N>(seed * 31 + N as u64, coordinate);
            let mut k = seed as f64;
            let mut v = |scale: f64| {
                SVector::<f64, N>::from_fn(|i, _| {
                    k += 1.0;
                    scale * ((k * 0.754_877 + i as f64 * 0.569_84).fract() * 2.0 - 1.0)
                })
            };
            let (q, qd, tau) = (v(3.0), v(3.0), v(10.0));
            let a = c.forward_dynamics_aba(&q, &qd, &tau).unwrap();
            let b = c.forward_dynamics_crba(&q, &qd, &tau).unwrap();
            let f = c.forward_dynamics(&q, &qd, &tau).unwrap();
            let scale = 1.0 + b.amax();
            assert!((a - b).amax() <= 1e-9 * scale, "N = {N}, seed {seed}: {a} vs {b}");
            assert!((f - b).amax() <= 1e-9 * scale);
            let back = c.inverse_dynamics(&q, &qd, &a);
            assert!((back - tau).amax() <= 1e-8 * (1.0 + tau.amax() + a.amax()), "N = {N}: {back} vs {tau}");
        }
    }
}

#[test]
fn aba_matches_crba_for_one_to_eight_joints() {
    aba_matches_crba::<1>();
    aba_matches_crba::<2>();
    aba_matches_crba::<3>();
    aba_matches_crba::<4>();
    aba_matches_crba::<5>();
    aba_matches_crba::<6>();
    aba_matches_crba::<7>();
    aba_matches_crba::<8>();
}

/// A coordinate axis takes the specialised rotation, a numerically equal axis with a tiny
/// off-axis component the general one (Rodrigues): every dynamics term agrees.
#[test]
fn coordinate_axis_specialisation_matches_the_general_axis() {
    for seed in 0..20u64 {
        let c = seeded_chain::<4>(seed, true);
        let mut joints = *c.joints();
        for j in joints.iter_mut() {
            let k = if j.axis.x != 0.0 { 1 } else { 0 };
            j.axis[k] = 1e-300; // no longer exactly a coordinate axis; the same axis to rounding
        }
        let g = Chain::new(joints, c.gravity_vector()).unwrap();
        let q = V4::new(0.3, -1.2, 2.0, 0.7) * (1.0 + seed as f64 * 0.1);
        let qd = V4::new(-0.5, 1.0, 0.2, 2.0);
        let tau = V4::new(1.0, -2.0, 0.5, 0.1);
        let close = |a: &V4, b: &V4| (a - b).amax() <= 1e-12 * (1.0 + b.amax());
        assert!((c.mass_matrix(&q) - g.mass_matrix(&q)).amax() <= 1e-12 * g.mass_matrix(&q).amax());
        assert!(close(&c.inverse_dynamics(&q, &qd, &tau), &g.inverse_dynamics(&q, &qd, &tau)));
        assert!(close(
            &c.forward_dynamics_aba(&q, &qd, &tau).unwrap(),
            &g.forward_dynamics_aba(&q, &qd, &tau).unwrap()
        ));
        assert!(close(
            &c.forward_dynamics_crba(&q, &qd, &tau).unwrap(),
            &g.forward_dynamics_crba(&q, &qd, &tau).unwrap()
        ));
    }
}
