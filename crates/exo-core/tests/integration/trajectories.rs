//! Trajectories: minimum-jerk boundary conditions and peak speed, via-point spline continuity,
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]
//! derivatives against finite differences, sampled quintic reproduction, validation errors.

use exo_core::{
    Error, MinimumJerk, Reference, SVector, Sampled, Trajectory, TrajectoryIssue, ViaPointSpline,
};

type V = SVector<f64, 4>;

fn max_abs(v: V) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// Central differences of q and q̇ against q̇ and q̈ at t; returns the largest mismatch.
fn fd_mismatch<R: Trajectory<f64, 4>>(r: &R, t: f64, h: f64) -> (f64, f64) {
    let (a, b) = (r.sample(t - h), r.sample(t + h));
    let c = r.sample(t);
    (max_abs((b.q - a.q) / (2.0 * h) - c.qd), max_abs((b.qd - a.qd) / (2.0 * h) - c.qdd))
}

#[test]
fn minimum_jerk_boundaries_and_peak_speed() {
    let q0 = V::new(0.1, 0.2, 0.3, -0.1);
    let q1 = V::new(0.9, -0.4, 1.5, 0.2);
    let (t0, dur) = (0.5, 2.0);
    let mj = MinimumJerk::new(q0, q1, t0, dur).unwrap();
    for (t, q) in [(t0, q0), (t0 + dur, q1), (t0 - 1.0, q0), (t0 + dur + 1.0, q1)] {
        let r = mj.sample(t);
        assert!(max_abs(r.q - q) < 1e-12, "q at {t}");
        assert!(max_abs(r.qd) < 1e-12 && max_abs(r.qdd) < 1e-12, "rest at {t}");
    }
    // Just inside the ends the derivatives tend to zero (continuity with the holds).
    for t in [t0 + 1e-6, t0 + dur - 1e-6] {
        let r = mj.sample(t);
        assert!(max_abs(r.qd) < 1e-9 && max_abs(r.qdd) < 1e-4, "near the end at {t}: {r:?}");
    }
    // Peak speed at the midpoint: 1.875 Δq / T, and the midpoint position is halfway.
    let mid = mj.sample(t0 + dur / 2.0);
    let expected = (q1 - q0) * (1.875 / dur);
    assert!(max_abs(mid.qd - expected) < 1e-12, "{:?} vs {expected:?}", mid.qd);
    assert!(max_abs(mid.q - (q0 + q1) / 2.0) < 1e-12);
    assert!(max_abs(mid.qdd) < 1e-12);
    // Symmetry: q̇(t0 + s) = q̇(t0 + T − s).
    for s in [0.1, 0.37, 0.8] {
        assert!(max_abs(mj.sample(t0 + s).qd - mj.sample(t0 + dur - s).qd) < 1e-12);
    }
    for t in [0.7, 1.1, 1.5, 2.2] {
        let (e1, e2) = fd_mismatch(&mj, t, 1e-5);
        assert!(e1 < 1e-7 && e2 < 1e-6, "finite differences at {t}: {e1:e}, {e2:e}");
    }
}

fn cup_spline() -> ViaPointSpline<f64, 4, 8> {
    let times = [0.0, 1.0, 1.6, 2.5, 3.0, 4.2];
    let p = [
        V::new(0.1, 0.1, 0.3, -0.1),
        V::new(0.2, 0.7, 0.5, -0.2),
        V::new(0.3, 0.9, 1.4, 0.0),
        V::new(0.35, 1.0, 2.2, 0.1),
        V::new(0.35, 1.0, 2.2, 0.1),
        V::new(0.1, 0.1, 0.3, -0.1),
    ];
    ViaPointSpline::new(&times, &p).unwrap()
}

#[test]
fn spline_is_c2_at_via_points_and_passes_through_them() {
    let s = cup_spline();
    let eps = 1e-7;
    let points: Vec<Reference<f64, 4>> = s.via_points().collect();
    for (t, p) in s.times().zip(points.iter()) {
        let (l, r, at) = (s.sample(t - eps), s.sample(t + eps), s.sample(t));
        assert!(max_abs(at.q - p.q) < 1e-12, "passes through the via point at {t}");
        // Left and right limits agree: q to O(eps), q̇ to O(eps·q̈), q̈ to O(eps·jerk).
        assert!(max_abs(l.q - r.q) < 1e-5, "q jump at {t}");
        assert!(max_abs(l.qd - r.qd) < 1e-4, "qd jump at {t}: {:?} {:?}", l.qd, r.qd);
        assert!(max_abs(l.qdd - r.qdd) < 1e-3, "qdd jump at {t}: {:?} {:?}", l.qdd, r.qdd);
    }
    // Rest at the ends, a pause (zero velocity) at the repeated point.
    assert!(max_abs(s.sample(0.0).qd) == 0.0 && max_abs(s.sample(4.2).qdd) == 0.0);
    assert!(max_abs(s.sample(2.75).qd) < 1e-12 && max_abs(s.sample(2.75).q - points[3].q) < 1e-12);
    // The rule: joint 1 (SP) rises 0.1 → 0.7 → 0.9: v = mean of slopes 0.6 and 0.333.
    assert!((points[1].qd[1] - 0.5 * (0.6 + 0.2 / 0.6)).abs() < 1e-12);
    // Joint 0 (SR) at point 1 rises then rises: positive; joint 3 (WY) at point 1 turns: zero.
    assert!(points[1].qd[0] > 0.0 && points[1].qd[3] == 0.0);
    for t in [0.3, 1.2, 2.0, 2.7, 3.5] {
        let (e1, e2) = fd_mismatch(&s, t, 1e-5);
        assert!(e1 < 1e-6 && e2 < 1e-4, "finite differences at {t}: {e1:e}, {e2:e}");
    }
}

#[test]
fn sampled_reproduces_a_quintic_exactly() {
    // q(t) = c0 + c1 t + … + c5 t⁵ per joint, sampled at uneven times.
    let c: [[f64; 6]; 4] = [
        [0.1, 0.5, -0.2, 0.3, -0.05, 0.01],
        [0.0, -1.0, 0.4, 0.0, 0.02, -0.003],
        [1.0, 0.0, 0.0, 0.2, 0.0, 0.0],
        [-0.3, 0.2, 0.1, -0.1, 0.03, 0.002],
    ];
    let eval = |t: f64| {
        let q = V::from_fn(|i, _| (0..6).map(|k| c[i][k] * t.powi(k as i32)).sum());
        let qd = V::from_fn(|i, _| (1..6).map(|k| k as f64 * c[i][k] * t.powi(k as i32 - 1)).sum());
        let qdd =
            V::from_fn(|i, _| (2..6).map(|k| (k * (k - 1)) as f64 * c[i][k] * t.powi(k as i32 - 2)).sum());
        Reference { q, qd, qdd }
    };
    let times = [0.0, 0.4, 1.1, 1.5, 2.56];
    let rs: Vec<_> = times.iter().map(|&t| eval(t)).collect();
    let (q, qd, qdd): (Vec<V>, Vec<V>, Vec<V>) = (
        rs.iter().map(|r| r.q).collect(),
        rs.iter().map(|r| r.qd).collect(),
        rs.iter().map(|r| r.qdd).collect(),
    );
    let s = Sampled::new(&times, &q, &qd, &qdd).unwrap();
    for k in 0..=256 {
        let t = k as f64 * 0.01;
        let (got, want) = (s.sample(t), eval(t));
        assert!(max_abs(got.q - want.q) < 1e-12, "q at {t}");
        assert!(max_abs(got.qd - want.qd) < 1e-11, "qd at {t}");
        assert!(max_abs(got.qdd - want.qdd) < 1e-10, "qdd at {t}");
    }
    // Held outside, with zero derivatives.
    let before = s.sample(-1.0);
    assert!(max_abs(before.q - q[0]) == 0.0 && max_abs(before.qd) == 0.0);
    let after = s.sample(10.0);
    assert!(max_abs(after.q - q[4]) == 0.0 && max_abs(after.qdd) == 0.0);
}

#[test]
fn validation_errors() {
    let p = [V::zeros(), V::repeat(1.0), V::repeat(0.5)];
    let bad = |times: &[f64], p: &[V]| ViaPointSpline::<f64, 4, 3>::new(times, p).unwrap_err();
    assert_eq!(
        bad(&[0.0, 1.0, 1.0], &p),
        Error::InvalidTrajectory { issue: TrajectoryIssue::NotIncreasing, index: 2 }
    );
    assert_eq!(
        bad(&[0.0, 1.0], &p),
        Error::InvalidTrajectory { issue: TrajectoryIssue::LengthMismatch, index: 3 }
    );
    assert_eq!(bad(&[0.0], &p[..1]), Error::InvalidTrajectory { issue: TrajectoryIssue::TooFew, index: 1 });
    let four = [V::zeros(); 4];
    assert_eq!(
        bad(&[0.0, 1.0, 2.0, 3.0], &four),
        Error::InvalidTrajectory { issue: TrajectoryIssue::TooMany, index: 4 }
    );
    assert!(matches!(bad(&[0.0, f64::NAN, 2.0], &p), Error::NonFinite { index: 1, .. }));
    let mut pn = p;
    pn[2][1] = f64::INFINITY;
    assert!(matches!(bad(&[0.0, 1.0, 2.0], &pn), Error::NonFinite { index: 2, .. }));
    assert!(MinimumJerk::new(V::zeros(), V::zeros(), 0.0, 0.0).is_err());
    assert!(MinimumJerk::new(V::zeros(), V::repeat(f64::NAN), 0.0, 1.0).is_err());
    let z = [V::zeros(); 2];
    assert_eq!(
        Sampled::new(&[1.0, 0.5], &z, &z, &z).unwrap_err(),
        Error::InvalidTrajectory { issue: TrajectoryIssue::NotIncreasing, index: 1 }
    );
    let mut zn = z;
    zn[1][0] = f64::NAN;
    assert!(matches!(Sampled::new(&[0.0, 0.5], &z, &zn, &z), Err(Error::NonFinite { index: 1, .. })));
}

#[test]
fn f32_trajectories_compile_and_agree() {
    let mj = MinimumJerk::<f32, 4>::new(SVector::zeros(), SVector::repeat(1.0), 0.0, 2.0).unwrap();
    assert!((mj.sample(1.0).qd[0] - 0.9375).abs() < 1e-5);
}

fn all_finite(r: &Reference<f64, 4>) -> bool {
    r.q.iter().chain(r.qd.iter()).chain(r.qdd.iter()).all(|x| x.is_finite())
}

/// Times that end processes elsewhere: every trajectory type stays finite at each of them
/// (tracker issue 14 item 7). Before the phase reduction, the periodic reference gave
/// sin(2π·0.2·1e308) = sin(∞) = NaN.
const EXTREME_TIMES: [f64; 10] =
    [1e308, -1e308, f64::MAX, f64::MIN, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 1e-300, 4.5e15, -0.0];

#[test]
fn every_trajectory_is_finite_at_any_time() {
    let periodic = exo_core::periodic_reference::<f64>();
    let fast = exo_core::MultiSine::<f64, 4, 1>::new(
        V::zeros(),
        SVector::<f64, 4>::repeat(0.3),
        SVector::<f64, 4>::repeat(1e10),
        SVector::<f64, 4>::repeat(0.5),
    )
    .unwrap();
    let mj = MinimumJerk::new(V::zeros(), V::repeat(1.0), 0.5, 2.0).unwrap();
    let spline = cup_spline();
    let times = [0.0, 1.0, 2.0];
    let (q, qd, qdd) = ([V::zeros(), V::repeat(1.0), V::repeat(0.5)], [V::zeros(); 3], [V::zeros(); 3]);
    let sampled = Sampled::new(&times, &q, &qd, &qdd).unwrap();
    for t in EXTREME_TIMES {
        for (name, r) in [
            ("periodic", periodic.sample(t)),
            ("fast multisine", fast.sample(t)),
            ("min-jerk", mj.sample(t)),
            ("spline", spline.sample(t)),
            ("sampled", sampled.sample(t)),
        ] {
            assert!(all_finite(&r), "{name} at t = {t}: {r:?}");
        }
    }
    // +∞ is past the end (the end is held), NaN and −∞ before the start (the start is held).
    assert_eq!(mj.sample(f64::INFINITY).q, V::repeat(1.0));
    assert_eq!(mj.sample(f64::NAN).q, V::zeros());
    assert_eq!(mj.sample(f64::NEG_INFINITY).q, V::zeros());
    let last = spline.via_points().last().unwrap().q;
    let first = spline.via_points().next().unwrap().q;
    assert_eq!(spline.sample(f64::INFINITY).q, last);
    assert_eq!(spline.sample(f64::NAN).q, first);
    assert_eq!(sampled.sample(f64::INFINITY).q, V::repeat(0.5));
}

#[test]
fn multisine_phase_reduction_keeps_ordinary_times_exact() {
    // The reduction frac(f·t) must not change the reference where t is ordinary: against the
    // unreduced formula q = o − a₁cos(2πft) − a₂cos(4πft) of the periodic reference.
    let r = exo_core::periodic_reference::<f64>();
    for &t in &[0.0, 0.37, 2.5, 4.99, 123.456, -7.25, 1e4 + 0.1] {
        let s = r.sample(t);
        for i in 0..4 {
            let (a1, a2) = exo_core::PERIODIC_AMPLITUDE[i];
            let w = 2.0 * std::f64::consts::PI * exo_core::PERIODIC_FREQUENCY;
            let q = exo_core::PERIODIC_OFFSET[i] - a1 * (w * t).cos() - a2 * (2.0 * w * t).cos();
            assert!((s.q[i] - q).abs() < 1e-9 * (1.0 + t.abs()), "joint {i} at t = {t}: {} vs {q}", s.q[i]);
        }
    }
}
