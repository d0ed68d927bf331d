//! RBF network (eqs. 22, 59), disturbance observer (eqs. 50–54, errata 1–2) and the RBFNN-DOB
//! controller (eq. 58) in closed loop on the default arm.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    exoskeleton_arm, rk4, Chain, Controller, DisturbanceObserver, Error, Gain, Input, ObserverSign, RbfInput,
    RbfNetwork, RbfnnDob, RbfnnDobGains, Reference, SMatrix, SVector, State,
};

use crate::common;
use proptest::prelude::*;

type V2 = SVector<f64, 2>;
type V4 = SVector<f64, 4>;

// ---------------------------------------------------------------- RBF network

proptest! {
    /// Φ_i = exp(−‖x − c_i‖²/σ_i²) of eq. (22) (no factor 2), computed directly.
    #[test]
    fn phi_matches_direct_formula(
        c in proptest::collection::vec(-3.0f64..3.0, 15),
        w in proptest::collection::vec(0.1f64..4.0, 5),
        x in proptest::collection::vec(-3.0f64..3.0, 3),
    ) {
        let centers = SMatrix::<f64, 3, 5>::from_column_slice(&c);
        let widths = SVector::<f64, 5>::from_column_slice(&w);
        let net = RbfNetwork::<f64, 3, 5, 2>::new(centers, widths).unwrap();
        let xv = SVector::<f64, 3>::from_column_slice(&x);
        let phi = net.phi(&xv);
        for i in 0..5 {
            let d2: f64 = (0..3).map(|k| (x[k] - c[3 * i + k]).powi(2)).sum();
            let u = d2 / (w[i] * w[i]);
            let expect = (-u).exp();
            // exp(−u) moves by u times the relative error of u (a fused sum of squares on a
            // vector unit rounds differently from this one): relative 1e-14 + u·1e-15.
            let tol = (1e-14 + 1e-15 * u) * expect.max(1e-300) + 1e-300;
            prop_assert!((phi[i] - expect).abs() <= tol);
            prop_assert!(phi[i] > 0.0 && phi[i] <= 1.0 || (phi[i] == 0.0 && d2 / (w[i]*w[i]) > 700.0));
        }
        // Output is ω̂ᵀΦ; zero weights give zero output.
        prop_assert_eq!(net.output(&phi), SVector::<f64, 2>::zeros());
    }
}

#[test]
fn eq59_update_matches_hand_computation() {
    let centers = SMatrix::<f64, 2, 3>::zeros();
    let widths = SVector::<f64, 3>::repeat(1.0);
    let mut net = RbfNetwork::<f64, 2, 3, 2>::new(centers, widths).unwrap();
    // ω̂ = [[1, 2], [3, 4], [5, 6]] (3 units × 2 outputs).
    let w0 = SMatrix::<f64, 3, 2>::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
    net.set_weights(w0).unwrap();
    let phi = SVector::<f64, 3>::new(0.5, 0.25, 1.0);
    let z_alpha = SVector::<f64, 2>::new(2.0, -1.0);
    let xi = SVector::<f64, 2>::new(1.5, 3.0);
    let (sigma, dt) = (0.5, 0.1);
    net.update(&phi, &z_alpha, &xi, sigma, dt).unwrap();
    // ω̂_ij ← ω̂_ij − dt Ξ_j (Φ_i αz_j + σ ω̂_ij), by hand:
    // column 0 (Ξ=1.5, αz=2): 1 − .15(1 + .5) = 0.775; 3 − .15(.5 + 1.5) = 2.7; 5 − .15(2 + 2.5) = 4.325
    // column 1 (Ξ=3, αz=−1): 2 − .3(−.5 + 1) = 1.85; 4 − .3(−.25 + 2) = 3.475; 6 − .3(−1 + 3) = 5.4
    let expect = SMatrix::<f64, 3, 2>::new(0.775, 1.85, 2.7, 3.475, 4.325, 5.4);
    assert!((net.weights() - expect).abs().max() < 1e-12, "{}", net.weights());
    // ω̂ᵀΦ by hand: [0.5·0.775 + 0.25·2.7 + 4.325, 0.5·1.85 + 0.25·3.475 + 5.4].
    let out = net.output(&phi);
    assert!((out[0] - 5.3875).abs() < 1e-12 && (out[1] - 7.19375).abs() < 1e-12);
    let frob = expect.iter().map(|w| w * w).sum::<f64>().sqrt();
    assert!((net.weight_norm() - frob).abs() < 1e-12);
    net.reset();
    assert_eq!(net.weight_norm(), 0.0);
}

#[test]
fn update_rejects_bad_arguments_and_keeps_weights() {
    let mut net = RbfNetwork::<f64, 2, 3, 2>::new(SMatrix::zeros(), SVector::repeat(1.0)).unwrap();
    let phi = SVector::<f64, 3>::repeat(0.5);
    let za = SVector::<f64, 2>::repeat(1.0);
    let xi = SVector::<f64, 2>::repeat(1.0);
    net.update(&phi, &za, &xi, 0.5, 0.01).unwrap();
    let before = net;
    assert_eq!(net.update(&phi, &za, &xi, 0.5, 0.0), Err(Error::InvalidTimeStep));
    assert_eq!(
        net.update(&phi, &V2::new(f64::NAN, 0.0), &xi, 0.5, 0.01),
        Err(Error::NonFinite { input: Input::Signal, index: 0 })
    );
    assert_eq!(
        net.update(&phi, &za, &xi, -1.0, 0.01),
        Err(Error::InvalidGain { gain: Gain::SigmaModification, joint: 0 })
    );
    assert_eq!(net.update(&phi, &V2::new(1e308, 1e308), &xi, 0.5, 1e10), Err(Error::NonFiniteOutput));
    assert_eq!(net, before);
    assert_eq!(net.set_weights(SMatrix::repeat(f64::INFINITY)), Err(Error::NonFiniteOutput));
    assert_eq!(net, before);
}

#[test]
fn new_validates_centres_and_widths() {
    let mut c = SMatrix::<f64, 2, 3>::zeros();
    c[(1, 2)] = f64::NAN;
    assert_eq!(
        RbfNetwork::<f64, 2, 3, 1>::new(c, SVector::repeat(1.0)).unwrap_err(),
        Error::InvalidGain { gain: Gain::Center, joint: 2 }
    );
    let w = SVector::<f64, 3>::new(1.0, 0.0, 1.0);
    assert_eq!(
        RbfNetwork::<f64, 2, 3, 1>::new(SMatrix::zeros(), w).unwrap_err(),
        Error::InvalidGain { gain: Gain::Width, joint: 1 }
    );
}

#[test]
fn spread_is_halton_in_the_box_with_overlapping_widths() {
    let lo = SVector::<f64, 4>::new(-0.52, -0.87, 0.0, -0.61);
    let hi = SVector::<f64, 4>::new(2.09, 2.79, 2.53, 0.35);
    let net = RbfNetwork::<f64, 4, 128, 4>::spread(&lo, &hi).unwrap();
    let c = net.centers();
    // First centre: Halton index 1 = (1/2, 1/3, 1/5, 1/7) of the box.
    let h1 = [0.5, 1.0 / 3.0, 0.2, 1.0 / 7.0];
    for d in 0..4 {
        assert!((c[(d, 0)] - (lo[d] + h1[d] * (hi[d] - lo[d]))).abs() < 1e-12);
    }
    // Second: index 2 = (1/4, 2/3, 2/5, 2/7).
    assert!((c[(0, 1)] - (lo[0] + 0.25 * (hi[0] - lo[0]))).abs() < 1e-12);
    assert!((c[(1, 1)] - (lo[1] + 2.0 / 3.0 * (hi[1] - lo[1]))).abs() < 1e-12);
    for u in 0..128 {
        for d in 0..4 {
            assert!(c[(d, u)] > lo[d] && c[(d, u)] < hi[d]);
        }
    }
    // Distinct centres.
    for a in 0..128 {
        for b in (a + 1)..128 {
            assert!((c.column(a) - c.column(b)).norm() > 1e-6);
        }
    }
    let vol: f64 = (0..4).map(|d| hi[d] - lo[d]).product();
    let sigma = 2.0 * (vol / 128.0).powf(0.25);
    assert!(net.widths().iter().all(|w| (w - sigma).abs() < 1e-12), "σ = {sigma}");
    assert_eq!(net.weight_norm(), 0.0);
    // Everywhere in the box some unit is well active.
    let mid = (lo + hi) / 2.0;
    assert!(net.phi(&mid).max() > 0.5);
    assert!(net.phi(&lo).max() > 0.05 && net.phi(&hi).max() > 0.05);
    // Errors.
    assert!(RbfNetwork::<f64, 4, 128, 4>::spread(&hi, &lo).is_err());
    assert!(RbfNetwork::<f64, 17, 8, 1>::spread(&SVector::zeros(), &SVector::repeat(1.0)).is_ok());
}

/// σ-modification keeps ω̂ bounded under a persistent constant error: each column converges to
/// −Φ αz_j/σ, so ‖ω̂‖_F → ‖Φ‖·‖αz‖/σ (= Ξ‖Φ‖‖αz‖/(Ξσ)), and never exceeds it over 10⁵ steps.
#[test]
fn weights_stay_bounded_under_constant_error() {
    let lo = SVector::<f64, 4>::repeat(-1.0);
    let hi = SVector::<f64, 4>::repeat(1.0);
    let mut net = RbfNetwork::<f64, 4, 128, 4>::spread(&lo, &hi).unwrap();
    let x = SVector::<f64, 4>::new(0.1, -0.2, 0.3, 0.05);
    let phi = net.phi(&x);
    let z_alpha = SVector::<f64, 4>::new(0.5, -0.3, 2.0, 1.0);
    let xi = SVector::<f64, 4>::repeat(1.5);
    let (sigma, dt) = (0.55, 1e-3);
    let bound = phi.norm() * z_alpha.norm() / sigma;
    let mut max_norm: f64 = 0.0;
    for _ in 0..100_000 {
        net.update(&phi, &z_alpha, &xi, sigma, dt).unwrap();
        max_norm = max_norm.max(net.weight_norm());
    }
    let final_norm = net.weight_norm();
    eprintln!("σ-mod: bound {bound:.6}, final {final_norm:.6}, max {max_norm:.6}");
    assert!(max_norm <= bound * (1.0 + 1e-12));
    assert!((final_norm - bound).abs() < 1e-9 * bound);
    // Steady state column j = −Φ αz_j/σ.
    let expect = -phi * z_alpha.transpose() / sigma;
    assert!((net.weights() - expect).abs().max() < 1e-9);
}

// ---------------------------------------------------------------- observer

/// Pure-inertia plant M ẋ2 = d + τ_c with τ_c = 0, network off, integrated exactly. With the
/// corrected sign Q̂ follows d as a first-order filter of rate K/M (discrete pole 1 − dt·K/M):
/// |Q̂ − d| < 5 % of |d| after 3·M/K and < 1 % after 5·M/K; with the printed sign it diverges.
fn run_inertia_observer<const N: usize>(
    m: SVector<f64, N>,
    d: SVector<f64, N>,
    sign: ObserverSign,
    k: f64,
    dt: f64,
    t_end: f64,
) -> (SVector<f64, N>, f64) {
    let mut obs = DisturbanceObserver::with_sign(SVector::repeat(k), sign).unwrap();
    let mut qd = SVector::<f64, N>::repeat(0.3); // non-zero initial velocity: Q̂(0) = 0 anyway
    let zero = SVector::<f64, N>::zeros();
    let mut max_err: f64 = 0.0;
    let steps = (t_end / dt).round() as usize;
    for i in 0..steps {
        let q_hat = obs.estimate(&qd);
        if i == 0 {
            assert_eq!(q_hat, zero, "Q̂(0) = 0");
        }
        obs.update(&m, &zero, &zero, &qd, dt).unwrap();
        qd += d.component_div(&m) * dt; // exact for constant force over dt
        max_err = max_err.max((obs.estimate(&qd) - d).abs().max());
    }
    (obs.estimate(&qd), max_err)
}

#[test]
fn observer_corrected_sign_converges_to_constant_disturbance() {
    let dt = 1e-3;
    let k = 4.0;
    // Single joint: M = 0.05 kg·m², d = 2 N·m, rate K/M = 80 /s, time constant 12.5 ms.
    let m1 = SVector::<f64, 1>::new(0.05);
    let d1 = SVector::<f64, 1>::new(2.0);
    let tau = 0.05 / k;
    let (q3, _) = run_inertia_observer(m1, d1, ObserverSign::Corrected, k, dt, 3.0 * tau);
    let (q5, _) = run_inertia_observer(m1, d1, ObserverSign::Corrected, k, dt, 5.0 * tau);
    let e3 = ((q3[0] - 2.0) / 2.0).abs();
    let e5 = ((q5[0] - 2.0) / 2.0).abs();
    eprintln!("observer 1-DOF: rel. error {e3:.4} after 3τ, {e5:.5} after 5τ (τ = {tau} s)");
    assert!(e3 < 0.05 && e5 < 0.01);
    // Four joints, different inertias and disturbances (slowest K/M = 4/0.4 = 10 /s).
    let m4 = SVector::<f64, 4>::new(0.4, 0.25, 0.05, 0.004);
    let d4 = SVector::<f64, 4>::new(-8.0, 5.0, 1.5, 0.3);
    let slowest = 0.4 / k;
    let (q, _) = run_inertia_observer(m4, d4, ObserverSign::Corrected, k, dt, 5.0 * slowest);
    let rel = (q - d4).component_div(&d4).abs().max();
    eprintln!("observer 4-DOF: max rel. error {rel:.5} after 5·M/K of the slowest joint");
    assert!(rel < 0.01);
}

/// The printed sign Q̂ = D̂ − K x2 of eq. (54). Open loop (τ_c = 0) it is a stable filter of the
/// wrong quantity: Q̂ → −d. Closed through the compensation τ_c = −Q̂ of eq. (58) it is positive
/// feedback, Q̂' = (K/M)(Q̂ − d): it grows as e^{(K/M)t}, while the corrected sign converges.
#[test]
fn observer_printed_sign_is_wrong_and_diverges_in_the_loop() {
    let m1 = SVector::<f64, 1>::new(0.05);
    let d1 = SVector::<f64, 1>::new(2.0);
    let (q, _) = run_inertia_observer(m1, d1, ObserverSign::Printed, 4.0, 1e-3, 0.2);
    eprintln!("observer printed sign, open loop: Q̂ after 0.2 s = {:.4} (d = 2)", q[0]);
    assert!((q[0] + 2.0).abs() < 1e-3, "converges to −d");

    // Closed loop: τ_c = −Q̂ on M ẋ2 = d + τ_c, K/M = 80 /s, 0.2 s = 16 time constants.
    let closed = |sign| {
        let mut obs = DisturbanceObserver::with_sign(SVector::<f64, 1>::new(4.0), sign).unwrap();
        let mut qd = SVector::<f64, 1>::new(0.0);
        let zero = SVector::<f64, 1>::zeros();
        for _ in 0..200 {
            let tau = -obs.estimate(&qd);
            obs.update(&m1, &zero, &tau, &qd, 1e-3).unwrap();
            qd += (d1 + tau).component_div(&m1) * 1e-3;
        }
        (obs.estimate(&qd)[0], qd[0])
    };
    let (qc, vc) = closed(ObserverSign::Corrected);
    let (qp, vp) = closed(ObserverSign::Printed);
    eprintln!(
        "observer in the loop, 0.2 s: corrected Q̂ = {qc:.6}, q̇ = {vc:.4}; printed Q̂ = {qp:.3e}, q̇ = {vp:.3e}"
    );
    assert!((qc - 2.0).abs() < 1e-4 && vc.abs() < 1.0);
    assert!(qp.abs() > 1e5 && vp.abs() > 1e3);
}

#[test]
fn observer_update_validates_and_keeps_state() {
    let mut obs = DisturbanceObserver::<f64, 2>::new(SVector::repeat(4.0)).unwrap();
    let one = SVector::<f64, 2>::repeat(1.0);
    obs.update(&one, &one, &one, &one, 1e-3).unwrap();
    let before = obs;
    assert_eq!(obs.update(&V2::new(1.0, 0.0), &one, &one, &one, 1e-3), Err(Error::SingularMassMatrix));
    assert_eq!(
        obs.update(&one, &one, &V2::new(0.0, f64::NAN), &one, 1e-3),
        Err(Error::NonFinite { input: Input::Torque, index: 1 })
    );
    assert_eq!(obs.update(&one, &one, &one, &one, -1.0), Err(Error::InvalidTimeStep));
    assert_eq!(obs, before);
    assert!(DisturbanceObserver::<f64, 2>::new(V2::new(4.0, 0.0)).is_err());
    obs.reset();
    assert_eq!(obs.estimate(&one), V2::zeros());
}

// ---------------------------------------------------------------- closed loop

/// Control period of the closed-loop tests: 2 kHz (see `paper_gains_at_1khz_stay_bounded` for why
/// not 1 kHz), with one RK4 step of the plant per period.
const DT: f64 = 5e-4;
const SUBSTEPS: usize = 1;

fn centre() -> SVector<f64, 4> {
    V4::new(0.6, 0.8, 1.2, -0.12)
}

fn amplitude() -> SVector<f64, 4> {
    V4::new(0.3, 0.4, 0.4, 0.15)
}

/// Slow sinusoid q_d = q0 + A sin(ωt), 0.25 Hz, within the default arm's limits.
fn reference(t: f64) -> Reference<f64, 4> {
    let w = 2.0 * core::f64::consts::PI * 0.25;
    let a = amplitude();
    Reference {
        q: centre() + a * (w * t).sin(),
        qd: a * (w * (w * t).cos()),
        qdd: a * (-w * w * (w * t).sin()),
    }
}

struct Run {
    rms: SVector<f64, 4>,
    max_err: f64,
    max_weight_norm: f64,
    max_q_hat: f64,
    diverged_at: Option<f64>,
}

/// Closed loop for `t_end` s; RMS error over the second half. The plant is `plant` integrated
/// with RK4 (SUBSTEPS per control period), torque clamped at its effort limits.
fn run<const IN: usize>(ctrl: &mut RbfnnDob<f64, 4, IN, 128>, plant: &Chain<f64, 4>, t_end: f64) -> Run {
    run_dt(ctrl, plant, t_end, DT)
}

fn run_dt<const IN: usize>(
    ctrl: &mut RbfnnDob<f64, 4, IN, 128>,
    plant: &Chain<f64, 4>,
    t_end: f64,
    dt: f64,
) -> Run {
    let limit = plant.effort_limits();
    let mut state = State::at_rest(reference(0.0).q);
    let steps = (t_end / dt).round() as usize;
    let mut sq = SVector::<f64, 4>::zeros();
    let mut n = 0usize;
    let (mut max_err, mut max_w, mut max_q): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for i in 0..steps {
        let t = i as f64 * dt;
        let r = reference(t);
        let tau = match ctrl.step(t, &state, &r, dt) {
            Ok(tau) => tau,
            Err(_) => {
                return Run {
                    rms: sq,
                    max_err,
                    max_weight_norm: max_w,
                    max_q_hat: max_q,
                    diverged_at: Some(t),
                }
            }
        };
        assert!(tau.iter().all(|x| x.is_finite()));
        let tau = tau.zip_map(&limit, |u, l| u.clamp(-l, l));
        let h = dt / SUBSTEPS as f64;
        for s in 0..SUBSTEPS {
            state = rk4(&state, t + s as f64 * h, h, |_, st| plant.forward_dynamics(&st.q, &st.qd, &tau))
                .unwrap();
        }
        let e = state.q - reference(t + dt).q;
        if !state.is_finite() || e.abs().max() > 1.0 {
            return Run { rms: sq, max_err, max_weight_norm: max_w, max_q_hat: max_q, diverged_at: Some(t) };
        }
        max_w = max_w.max(ctrl.network().weight_norm());
        max_q = max_q.max(ctrl.disturbance_estimate().abs().max());
        if t >= t_end / 2.0 {
            sq += e.component_mul(&e);
            n += 1;
            max_err = max_err.max(e.abs().max());
        }
    }
    Run {
        rms: (sq / n as f64).map(f64::sqrt),
        max_err,
        max_weight_norm: max_w,
        max_q_hat: max_q,
        diverged_at: None,
    }
}

fn default_ctrl(nominal: Chain<f64, 4>) -> RbfnnDob<f64, 4, 4, 128> {
    RbfnnDob::with_default_network(nominal, RbfnnDobGains::default(), RbfInput::Q).unwrap()
}

#[test]
fn closed_loop_tracks_slow_sinusoid_on_default_arm() {
    let arm = common::arm();
    // Nominal = plant.
    let mut ctrl = default_ctrl(arm);
    let r = run(&mut ctrl, &arm, 6.0);
    eprintln!(
        "closed loop (nominal = plant): RMS {:?} rad, max |e| {:.5}, max ‖ω̂‖ {:.4}, max |Q̂| {:.3}",
        r.rms.as_slice(),
        r.max_err,
        r.max_weight_norm,
        r.max_q_hat
    );
    assert!(r.diverged_at.is_none());
    assert!(r.rms.max() < 2e-3, "RMS {:?}", r.rms);
    assert!(r.max_weight_norm < 100.0);
    // Plant 20 % heavier than the nominal model (parameter mismatch).
    let plant = arm.with_mass_scale(1.2).unwrap();
    let mut ctrl = default_ctrl(arm);
    let r = run(&mut ctrl, &plant, 6.0);
    eprintln!(
        "closed loop (plant ×1.2): RMS {:?} rad, max |e| {:.5}, max ‖ω̂‖ {:.4}",
        r.rms.as_slice(),
        r.max_err,
        r.max_weight_norm
    );
    assert!(r.diverged_at.is_none());
    assert!(r.rms.max() < 2e-3, "RMS {:?}", r.rms);
}

/// At 1 kHz the paper's absolute gains are marginal on the light wrist: M_k,44 = 3.6 g·m², and
/// its effective inertia 1/(M⁻¹)_44 drops to 2.1 g·m² where it couples with SR, so dt·K/M_eff
/// ≈ 1.9 and dt·K_l/M_eff ≈ 1.5 approach the forward-Euler/ZOH limit of 2. The loop stays
/// bounded but the wrist has bursts (saturating its 10 N·m) near those configurations; the other
/// joints are unaffected. At 2 kHz the wrist error is ~10⁻⁷ rad.
#[test]
fn paper_gains_at_1khz_stay_bounded() {
    let arm = common::arm();
    let mut ctrl = default_ctrl(arm);
    let r = run_dt(&mut ctrl, &arm, 6.0, 1e-3);
    eprintln!("closed loop at 1 kHz: RMS {:?} rad, max |e| {:.5}", r.rms.as_slice(), r.max_err);
    assert!(r.diverged_at.is_none());
    assert!(r.rms.fixed_rows::<3>(0).max() < 1e-3);
    assert!(r.rms[3] < 0.02 && r.max_err < 0.05);
}

#[test]
fn closed_loop_other_network_inputs() {
    let arm = common::arm();
    for input in [RbfInput::QQd, RbfInput::EEd] {
        let mut ctrl: RbfnnDob<f64, 4, 8, 128> =
            RbfnnDob::with_default_network(arm, RbfnnDobGains::default(), input).unwrap();
        let r = run(&mut ctrl, &arm, 4.0);
        eprintln!("closed loop input {input:?}: RMS {:?}", r.rms.as_slice());
        assert!(r.diverged_at.is_none());
        assert!(r.rms.max() < 2e-3);
    }
}

#[test]
fn ablations_run_and_observer_matters() {
    let arm = common::arm();
    let mut results = Vec::new();
    for (rbf, obs) in [(true, true), (false, true), (true, false), (false, false)] {
        let mut ctrl = default_ctrl(arm);
        ctrl.set_use_rbf(rbf);
        ctrl.set_use_observer(obs);
        let r = run(&mut ctrl, &arm, 4.0);
        eprintln!(
            "ablation rbf={rbf} observer={obs}: RMS {:?}, max ‖ω̂‖ {:.4}, diverged {:?}",
            r.rms.as_slice(),
            r.max_weight_norm,
            r.diverged_at
        );
        if !rbf {
            assert_eq!(ctrl.network().weight_norm(), 0.0, "network off: ω̂ not updated");
        }
        if !obs {
            assert_eq!(ctrl.disturbance_estimate(), &V4::zeros());
            assert!(!ctrl.observer().is_initialised(), "observer off: D̂ not updated");
        }
        results.push(r);
    }
    assert!(results.iter().all(|r| r.diverged_at.is_none()));
    // Without the observer gravity is left to K_l Λ (≈ 640 N·m/rad): clearly worse.
    assert!(results[0].rms.max() < results[3].rms.max());
    assert!(results[1].rms.max() < results[2].rms.max());
}

/// Erratum 1 in closed loop. Unclamped (as in the paper) the printed sign's positive feedback
/// makes τ_c explode within a fraction of a second; the corrected sign does not.
#[test]
fn closed_loop_printed_observer_sign_fails() {
    let arm = common::arm();
    let peak_torque = |sign| {
        let mut ctrl = default_ctrl(arm);
        ctrl.set_saturation(false);
        ctrl.set_observer_sign(sign);
        let mut state = State::at_rest(reference(0.0).q);
        let mut peak: f64 = 0.0;
        for i in 0..2000 {
            let t = i as f64 * DT;
            let Ok(tau) = ctrl.step(t, &state, &reference(t), DT) else {
                return (f64::INFINITY, t);
            };
            peak = peak.max(tau.abs().max());
            if peak > 1e5 {
                return (peak, t);
            }
            state = rk4(&state, t, DT, |_, st| arm.forward_dynamics(&st.q, &st.qd, &tau)).unwrap();
        }
        (peak, 1.0)
    };
    let (pc, _) = peak_torque(ObserverSign::Corrected);
    let (pp, tp) = peak_torque(ObserverSign::Printed);
    eprintln!("unclamped 1 s: corrected peak |τ| {pc:.2} N·m; printed |τ| > 1e5 N·m at t = {tp:.4} s");
    assert!(pc < 100.0);
    assert!(pp > 1e5 && tp < 0.5);
    // Clamped (the default), saturation turns the runaway into a bounded limit cycle that is
    // still far worse than the corrected sign.
    let mut good = default_ctrl(arm);
    let mut bad = default_ctrl(arm);
    bad.set_observer_sign(ObserverSign::Printed);
    let (rg, rb) = (run(&mut good, &arm, 4.0), run(&mut bad, &arm, 4.0));
    eprintln!("clamped: RMS corrected {:?}, printed {:?}", rg.rms.as_slice(), rb.rms.as_slice());
    assert!(rb.rms.max() > 10.0 * rg.rms.max());
}

#[test]
fn nonfinite_inputs_error_and_leave_state_unchanged() {
    let arm = common::arm();
    let mut ctrl = default_ctrl(arm);
    let mut state = State::at_rest(centre());
    state.qd = SVector::repeat(0.1);
    for i in 0..20 {
        ctrl.step(i as f64 * DT, &state, &reference(i as f64 * DT), DT).unwrap();
    }
    let before = ctrl;
    let r = reference(0.02);
    let mut bad = state;
    bad.q[2] = f64::NAN;
    assert_eq!(ctrl.step(0.02, &bad, &r, DT), Err(Error::NonFinite { input: Input::Position, index: 2 }));
    let mut bad = state;
    bad.qd[0] = f64::INFINITY;
    assert_eq!(ctrl.step(0.02, &bad, &r, DT), Err(Error::NonFinite { input: Input::Velocity, index: 0 }));
    let mut br = r;
    br.qdd[3] = f64::NAN;
    assert_eq!(
        ctrl.step(0.02, &state, &br, DT),
        Err(Error::NonFinite { input: Input::ReferenceAcceleration, index: 3 })
    );
    assert_eq!(ctrl.step(f64::NAN, &state, &r, DT), Err(Error::NonFinite { input: Input::Time, index: 0 }));
    assert_eq!(ctrl.step(0.02, &state, &r, 0.0), Err(Error::InvalidTimeStep));
    // Finite inputs whose torque overflows: z = Λe = −∞.
    let mut huge = r;
    huge.q[1] = 1e308;
    assert_eq!(ctrl.step(0.02, &state, &huge, DT), Err(Error::NonFiniteOutput));
    assert_eq!(ctrl, before, "state unchanged after errors");
    assert!(ctrl.step(0.02, &state, &r, DT).is_ok());
}

#[test]
fn constructor_validation_and_accessors() {
    let arm = common::arm();
    let g = RbfnnDobGains::<f64, 4>::default();
    assert_eq!(g.lambda, V4::repeat(200.0));
    assert_eq!(g.k_obs, V4::repeat(4.0));
    assert_eq!(g.k_l, V4::repeat(3.2));
    assert_eq!(g.alpha, V4::repeat(1.0));
    assert_eq!(g.xi, V4::repeat(1.5));
    assert_eq!(g.sigma, 0.55);
    // IN must match the input choice.
    let e = RbfnnDob::<f64, 4, 8, 128>::with_default_network(arm, g, RbfInput::Q).unwrap_err();
    assert_eq!(e, Error::DimensionMismatch { expected: 4, found: 8 });
    let e = RbfnnDob::<f64, 4, 4, 16>::with_default_network(arm, g, RbfInput::EEd).unwrap_err();
    assert_eq!(e, Error::DimensionMismatch { expected: 8, found: 4 });
    let mut bad = g;
    bad.k_l[3] = -1.0;
    assert_eq!(
        RbfnnDob::<f64, 4, 4, 16>::with_default_network(arm, bad, RbfInput::Q).unwrap_err(),
        Error::InvalidGain { gain: Gain::Feedback, joint: 3 }
    );
    // Default network over the joint limits.
    let ctrl = default_ctrl(arm);
    let lims = arm.joints();
    for u in 0..128 {
        for (d, j) in lims.iter().enumerate() {
            let c = ctrl.network().centers()[(d, u)];
            assert!(c > j.limits.lower && c < j.limits.upper);
        }
    }
    let mut ctrl = ctrl;
    let w = SVector::<f64, 128>::repeat(0.5);
    ctrl.set_centers_widths(SMatrix::zeros(), w).unwrap();
    assert_eq!(ctrl.network().widths(), &w);
    assert!(ctrl.set_centers_widths(SMatrix::zeros(), SVector::repeat(-1.0)).is_err());
    assert_eq!(ctrl.gains(), &g);
    // z of the last step: Λe + ė.
    let mut ctrl = default_ctrl(arm);
    let st = State { q: centre() + SVector::repeat(0.01), qd: SVector::repeat(0.1) };
    ctrl.step(0.0, &st, &Reference::hold(centre()), DT).unwrap();
    assert!((ctrl.z() - V4::repeat(200.0 * 0.01 + 0.1)).abs().max() < 1e-12);
    ctrl.reset();
    assert_eq!(ctrl.z(), &V4::zeros());
    assert_eq!(ctrl.network().weight_norm(), 0.0);
}

#[test]
fn f32_smoke() {
    let arm = exoskeleton_arm::<f32>(1.75, 75.0).unwrap();
    let mut ctrl: RbfnnDob<f32, 4, 4, 128> =
        RbfnnDob::with_default_network(arm, RbfnnDobGains::default(), RbfInput::Q).unwrap();
    let q0 = SVector::<f32, 4>::new(0.6, 0.8, 1.2, -0.12);
    let mut state = State::at_rest(q0 + SVector::repeat(0.02));
    let r = Reference::hold(q0);
    let dt = 1e-3f32;
    let limit = arm.effort_limits();
    for i in 0..2000 {
        let tau = ctrl.step(i as f32 * dt, &state, &r, dt).unwrap();
        let tau = tau.zip_map(&limit, |u, l| u.clamp(-l, l));
        state = rk4(&state, i as f32 * dt, dt, |_, s| arm.forward_dynamics(&s.q, &s.qd, &tau)).unwrap();
    }
    let err = (state.q - q0).abs().max();
    eprintln!("f32 hold: final |e| {err:.2e}");
    assert!(state.is_finite() && err < 5e-3);
}

/// `RbfnnDob::internals` reports the same z, ω̂ᵀΦ, ‖ω̂‖_F and Q̂ as the individual accessors,
/// zero before the first step, and z = Λe + ė (eq. (15)) by hand.
#[test]
fn internals_match_the_accessors_and_eq15() {
    let arm = exoskeleton_arm(1.75, 75.0).unwrap();
    let gains = RbfnnDobGains::paper();
    let mut c = RbfnnDob::<f64, 4, 4, 128>::with_default_network(arm, gains, RbfInput::Q).unwrap();
    let i0 = c.internals();
    assert_eq!(i0.z, V4::zeros());
    assert_eq!(i0.weight_norm, 0.0);
    let mut s = State { q: centre(), qd: V4::zeros() };
    for k in 0..50 {
        let t = k as f64 * 1e-3;
        let r = reference(t);
        s.q += V4::repeat(1e-3);
        c.step(t, &s, &r, 1e-3).unwrap();
        let i = c.internals();
        assert_eq!(i.z, *c.z());
        assert_eq!(i.network_output, *c.network_output());
        assert_eq!(i.disturbance_estimate, *c.disturbance_estimate());
        assert_eq!(i.weight_norm, c.network().weight_norm());
        let z = gains.lambda.component_mul(&(s.q - r.q)) + (s.qd - r.qd);
        assert!((i.z - z).norm() < 1e-12, "step {k}: {} vs {}", i.z, z);
    }
    assert!(c.internals().weight_norm > 0.0, "the weights adapted");
}
