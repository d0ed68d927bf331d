//! Gains fitted to the arm (`for_arm`), discrete-time stability margins and joint limits in the
//! plant (issue 11, items 3 and 4), shown on arms exo has never seen: a 1-joint elbow
//! exoskeleton, a 4-joint light desk arm, a 5-joint and a 7-joint arm, all written here with
//! `Chain::new` from round public-figure masses and lengths.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_core::{
    all_margins, coupled_margin, effective_inertia, exoskeleton_arm, simulate, stability_margins, Chain,
    ComputedTorque, ComputedTorqueGains, Controller, Error, Friction, HardStop, Joint, Limits, Matrix3,
    MultiSine, NoDisturbance, Pid, PidGains, RbfInput, RbfnnDob, RbfnnDobGains, SMatrix, SVector, Setting,
    SimConfig, State, Trajectory, Vector3, FIT_SAFETY, STABILITY_MARGIN_CAP,
};

use crate::common;

const G: f64 = 9.81;

/// One revolute joint: origin (m) in the parent frame, axis, link mass (kg), centre of mass (m),
/// principal inertia about it (kg·m²), limits (lower, upper rad; velocity rad/s; effort N·m),
/// friction (viscous N·m·s/rad, Coulomb N·m).
#[allow(clippy::too_many_arguments)]
fn joint(
    xyz: [f64; 3],
    axis: [f64; 3],
    mass: f64,
    com: [f64; 3],
    inertia: [f64; 3],
    limits: (f64, f64, f64, f64),
    friction: (f64, f64),
) -> Joint<f64> {
    Joint {
        origin_xyz: Vector3::from(xyz),
        origin_rpy: Vector3::zeros(),
        axis: Vector3::from(axis),
        mass,
        com: Vector3::from(com),
        inertia: Matrix3::from_diagonal(&Vector3::from(inertia)),
        limits: Limits { lower: limits.0, upper: limits.1, velocity: limits.2, effort: limits.3 },
        friction: Friction { viscous: friction.0, coulomb: friction.1, coulomb_velocity: 0.05 },
    }
}

/// Inertia of a rod of `mass` (kg) and `length` (m) along z with radius `r` (m), about its centre.
fn rod(mass: f64, length: f64, r: f64) -> [f64; 3] {
    let lateral = mass * (length * length / 12.0 + r * r / 4.0);
    [lateral, lateral, mass * r * r / 2.0]
}

/// A 1-joint elbow exoskeleton: forearm and hand of a 75 kg man (de Leva: 1.2 + 0.46 kg) and a
/// 0.5 kg orthosis shell; the elbow flexes about −y, the forearm hangs along −z at q = 0.
fn elbow() -> Chain<f64, 1> {
    let j = joint(
        [0.0; 3],
        [0.0, -1.0, 0.0],
        2.2,
        [0.0, 0.0, -0.17],
        rod(2.2, 0.36, 0.04),
        (0.05, 2.4, 4.0, 15.0),
        (0.05, 0.05),
    );
    Chain::new([j], Vector3::new(0.0, 0.0, -G)).unwrap()
}

/// Inertia `i` plus a servo rotor's reflected inertia `j` (kg·m²) about the joint `axis` (0 = x,
/// 1 = y, 2 = z), modelled as a thin disc on that axis: j about it, j/2 about the other two.
/// exo's `Chain` has no armature term; a geared joint's rotor inertia (J_rotor · ratio²) is
/// folded into the link it drives.
fn with_rotor(mut i: [f64; 3], axis: usize, j: f64) -> [f64; 3] {
    for (k, v) in i.iter_mut().enumerate() {
        *v += if k == axis { j } else { 0.5 * j };
    }
    i
}

/// A 4-joint light desk arm, 1/40 – 1/60 of the default arm's inertia on the base, shoulder and
/// elbow (largest M_eff 0.014, 0.0053, 0.0024 kg·m² against 0.58, 0.32, 0.13; the wrist, whose
/// servo dominates, 1/5): base yaw (z), shoulder, elbow and wrist pitch (y), links of 0.12, 0.12
/// and 0.06 m and 0.15, 0.10, 0.08 kg, hobby-servo torques, and the servos' reflected rotor
/// inertia (≈ 1·10⁻⁷ kg·m² rotors behind 1:150 and 1:100 gears: 2 and 1 g·m²). Without the
/// rotors the elbow couples 13-fold (M_ii / M_eff) and the fitted RBFNN-DOB's elbow, capped to
/// Λ ≈ 13 1/s, tracks this multisine to only 0.04 rad RMS (at half the amplitude).
fn desk_arm() -> Chain<f64, 4> {
    let j = [
        joint(
            [0.0; 3],
            [0.0, 0.0, 1.0],
            0.3,
            [0.0, 0.0, 0.02],
            with_rotor([4e-4; 3], 2, 2e-3),
            (-2.6, 2.6, 3.0, 1.5),
            (0.01, 0.01),
        ),
        joint(
            [0.0, 0.0, 0.08],
            [0.0, 1.0, 0.0],
            0.15,
            [0.0, 0.0, 0.06],
            with_rotor(rod(0.15, 0.12, 0.015), 1, 2e-3),
            (-1.4, 1.4, 3.0, 2.0),
            (0.01, 0.01),
        ),
        joint(
            [0.0, 0.0, 0.12],
            [0.0, 1.0, 0.0],
            0.10,
            [0.0, 0.0, 0.06],
            with_rotor(rod(0.10, 0.12, 0.012), 1, 2e-3),
            (-1.8, 1.8, 4.0, 1.0),
            (0.005, 0.005),
        ),
        joint(
            [0.0, 0.0, 0.12],
            [0.0, 1.0, 0.0],
            0.08,
            [0.0, 0.0, 0.03],
            with_rotor(rod(0.08, 0.06, 0.02), 1, 1e-3),
            (-1.6, 1.6, 4.0, 0.5),
            (0.002, 0.002),
        ),
    ];
    Chain::new(j, Vector3::new(0.0, 0.0, -G)).unwrap()
}

/// A 5-joint arm (one arm of a bimanual torso, ≈ 6 kg): shoulder yaw (z), shoulder pitch (y),
/// upper-arm roll (z), elbow pitch (y), wrist pitch (y); 0.3 m upper arm, 0.25 m forearm.
fn five_joint_arm() -> Chain<f64, 5> {
    let j = [
        joint(
            [0.0; 3],
            [0.0, 0.0, 1.0],
            1.2,
            [0.0, 0.0, 0.03],
            [3e-3, 3e-3, 2e-3],
            (-2.0, 2.0, 2.5, 40.0),
            (0.1, 0.1),
        ),
        joint(
            [0.0, 0.0, 0.08],
            [0.0, 1.0, 0.0],
            1.5,
            [0.0, 0.0, 0.12],
            rod(1.5, 0.3, 0.04),
            (-1.5, 1.5, 2.5, 40.0),
            (0.1, 0.1),
        ),
        joint(
            [0.0, 0.0, 0.3],
            [0.0, 0.0, 1.0],
            0.6,
            [0.0, 0.0, 0.03],
            [8e-4, 8e-4, 6e-4],
            (-2.0, 2.0, 3.0, 15.0),
            (0.05, 0.05),
        ),
        joint(
            [0.0, 0.0, 0.06],
            [0.0, 1.0, 0.0],
            1.0,
            [0.0, 0.0, 0.1],
            rod(1.0, 0.25, 0.035),
            (-2.0, 2.0, 3.0, 20.0),
            (0.05, 0.05),
        ),
        joint(
            [0.0, 0.0, 0.25],
            [0.0, 1.0, 0.0],
            0.5,
            [0.0, 0.0, 0.05],
            rod(0.5, 0.1, 0.04),
            (-1.7, 1.7, 4.0, 8.0),
            (0.02, 0.02),
        ),
    ];
    Chain::new(j, Vector3::new(0.0, 0.0, -G)).unwrap()
}

/// A 7-joint arm of the size of common 7-DOF research arms (≈ 15 kg, 0.8 m reach): alternating
/// roll (z) and pitch (y) joints, 0.33 / 0.32 / 0.38 / 0.1 m links, torques 80 / 80 / 40 / 40 /
/// 12 / 12 / 12 N·m.
fn seven_joint_arm() -> Chain<f64, 7> {
    let z = [0.0, 0.0, 1.0];
    let y = [0.0, 1.0, 0.0];
    let j = [
        joint([0.0; 3], z, 4.0, [0.0, 0.0, 0.2], [0.03, 0.03, 0.01], (-2.8, 2.8, 2.0, 80.0), (0.2, 0.2)),
        joint(
            [0.0, 0.0, 0.33],
            y,
            3.0,
            [0.0, 0.0, 0.1],
            rod(3.0, 0.2, 0.06),
            (-1.7, 1.7, 2.0, 80.0),
            (0.2, 0.2),
        ),
        joint(
            [0.0, 0.0, 0.0],
            z,
            3.0,
            [0.0, 0.0, 0.2],
            rod(3.0, 0.3, 0.05),
            (-2.8, 2.8, 2.0, 40.0),
            (0.1, 0.1),
        ),
        joint(
            [0.0, 0.0, 0.32],
            y,
            2.5,
            [0.0, 0.0, 0.1],
            rod(2.5, 0.2, 0.05),
            (-2.0, 2.0, 2.5, 40.0),
            (0.1, 0.1),
        ),
        joint(
            [0.0, 0.0, 0.0],
            z,
            1.5,
            [0.0, 0.0, 0.25],
            rod(1.5, 0.3, 0.04),
            (-2.8, 2.8, 2.5, 12.0),
            (0.05, 0.05),
        ),
        joint(
            [0.0, 0.0, 0.38],
            y,
            1.2,
            [0.0, 0.0, 0.04],
            rod(1.2, 0.1, 0.04),
            (-1.7, 1.7, 3.0, 12.0),
            (0.05, 0.05),
        ),
        joint(
            [0.0, 0.0, 0.1],
            z,
            0.6,
            [0.0, 0.0, 0.03],
            rod(0.6, 0.06, 0.05),
            (-2.8, 2.8, 3.0, 12.0),
            (0.02, 0.02),
        ),
    ];
    Chain::new(j, Vector3::new(0.0, 0.0, -G)).unwrap()
}

/// A two-tone multisine inside each joint's range: around the middle of the range,
/// q_d = o − a₁ cos(2π·0.2 t) − a₂ cos(2π·0.5 t) with a₁ = 0.3 and a₂ = 0.1 of the half range,
/// so the reference keeps ≥ 60 % of the half range from each limit and starts at rest.
fn multisine<const N: usize>(chain: &Chain<f64, N>, fraction: f64) -> MultiSine<f64, N, 2> {
    let mid = SVector::<f64, N>::from_fn(|i, _| {
        let l = chain.joints()[i].limits;
        0.5 * (l.lower + l.upper)
    });
    let half = SVector::<f64, N>::from_fn(|i, _| {
        let l = chain.joints()[i].limits;
        0.5 * (l.upper - l.lower)
    });
    let amplitude =
        SMatrix::<f64, N, 2>::from_fn(|i, k| half[i] * fraction * if k == 0 { 0.75 } else { 0.25 });
    let frequency = SMatrix::<f64, N, 2>::from_fn(|_, k| if k == 0 { 0.2 } else { 0.5 });
    let phase = SMatrix::<f64, N, 2>::repeat(-std::f64::consts::FRAC_PI_2);
    MultiSine::new(mid, amplitude, frequency, phase).unwrap()
}

/// What a 10 s run at 1 kHz showed.
#[derive(Debug)]
struct Tracking<const N: usize> {
    completed: bool,
    rms: SVector<f64, N>,
    /// Largest applied |τ| / effort limit over the run and the joints.
    peak_effort_fraction: f64,
    /// Fraction of steps in which the controller asked for more than the effort limit.
    saturated_fraction: f64,
    left_range: bool,
}

fn track<const N: usize, C: Controller<f64, N>>(
    plant: &Chain<f64, N>,
    ctrl: &mut C,
    fraction: f64,
) -> Tracking<N> {
    let traj = multisine(plant, fraction);
    let limits = plant.effort_limits();
    let mut sum = SVector::<f64, N>::zeros();
    let mut n = 0usize;
    let mut saturated = 0usize;
    let mut peak = 0.0f64;
    let config = SimConfig { dt: 1e-3, duration: 10.0, ..SimConfig::default() };
    let start = State::at_rest(traj.sample(0.0).q);
    let outcome = simulate(plant, ctrl, &mut NoDisturbance, &traj, start, &config, |s| {
        let e = s.reference.q - s.q;
        sum += e.component_mul(&e);
        n += 1;
        for ((t, r), l) in s.torque.iter().zip(s.raw_torque.iter()).zip(limits.iter()) {
            peak = peak.max(t.abs() / l);
            if r.abs() > *l {
                saturated += 1;
                break;
            }
        }
        true
    })
    .unwrap();
    Tracking {
        completed: outcome.completed() && outcome.steps == 10_000,
        rms: (sum / n.max(1) as f64).map(f64::sqrt),
        peak_effort_fraction: peak,
        saturated_fraction: saturated as f64 / n.max(1) as f64,
        left_range: outcome.left_range(),
    }
}

/// Every `for_arm` controller, on the nominal plant and on one 20 % heavier than its model,
/// tracks the multisine for 10 s at 1 kHz: completed, RMS < 0.02 rad per joint, the requested
/// torque never beyond the effort limits, inside the joint range. The fitted gains keep every
/// joint's margin ≥ 1 / FIT_SAFETY.
fn every_fitted_controller_tracks<const N: usize>(name: &str, model: Chain<f64, N>, fraction: f64) {
    let dt = 1e-3;
    let heavy = model.with_mass_scale(1.2).unwrap();
    let floor = (1.0 / FIT_SAFETY) * (1.0 - 1e-6);
    let m = stability_margins(&RbfnnDobGains::for_arm(&model, dt).unwrap(), &model, dt).unwrap();
    assert!(m.iter().all(|x| *x >= floor), "{name}: fitted RBFNN-DOB margins {m:?}");
    let m = stability_margins(&PidGains::for_arm(&model, dt).unwrap(), &model, dt).unwrap();
    assert!(m.iter().all(|x| *x >= floor), "{name}: fitted PID margins {m:?}");
    let m = stability_margins(&ComputedTorqueGains::for_arm(&model, dt).unwrap(), &model, dt).unwrap();
    assert!(m.iter().all(|x| *x >= floor), "{name}: fitted computed-torque margins {m:?}");
    for (plant_name, plant) in [("nominal", model), ("20 % heavier", heavy)] {
        let mut rbf = RbfnnDob::<f64, N, N, 128>::with_default_network(
            model,
            RbfnnDobGains::for_arm(&model, dt).unwrap(),
            RbfInput::Q,
        )
        .unwrap();
        let mut pid = Pid::new(PidGains::for_arm(&model, dt).unwrap()).unwrap();
        let mut ctc = ComputedTorque::new(model, ComputedTorqueGains::for_arm(&model, dt).unwrap()).unwrap();
        let runs = [
            ("rbfnn_dob", track(&plant, &mut rbf, fraction)),
            ("pid", track(&plant, &mut pid, fraction)),
            ("computed_torque", track(&plant, &mut ctc, fraction)),
        ];
        for (ctrl, r) in runs {
            println!("{name} / {plant_name} / {ctrl}: {r:?}");
            assert!(r.completed, "{name} / {plant_name} / {ctrl} did not complete: {r:?}");
            assert!(r.rms.iter().all(|e| *e < 0.02), "{name} / {plant_name} / {ctrl} RMS: {r:?}");
            assert!(r.peak_effort_fraction <= 1.0, "{name} / {plant_name} / {ctrl} torque: {r:?}");
            assert_eq!(
                r.saturated_fraction, 0.0,
                "{name} / {plant_name} / {ctrl} asked for more than the effort limit: {r:?}"
            );
            assert!(!r.left_range, "{name} / {plant_name} / {ctrl} left the joint range: {r:?}");
        }
    }
}

#[test]
fn fitted_controllers_track_an_elbow_exoskeleton() {
    every_fitted_controller_tracks("1-joint elbow", elbow(), 0.4);
}

#[test]
fn fitted_controllers_track_a_light_desk_arm() {
    every_fitted_controller_tracks("4-joint desk arm", desk_arm(), 0.4);
}

#[test]
fn fitted_controllers_track_a_five_joint_arm() {
    every_fitted_controller_tracks("5-joint arm", five_joint_arm(), 0.4);
}

#[test]
fn fitted_controllers_track_a_seven_joint_arm() {
    every_fitted_controller_tracks("7-joint arm", seven_joint_arm(), 0.4);
}

// ---------------------------------------------------------------- effective inertia

#[test]
fn effective_inertia_of_one_joint_is_its_inertia_about_the_axis() {
    // I_yy about the centre of mass plus m c² (parallel axes): the same at every posture.
    let arm = elbow();
    let j = arm.joints()[0];
    let expect = j.inertia[(1, 1)] + j.mass * j.com.norm_squared();
    let e = effective_inertia(&arm).unwrap();
    assert!((e.min[0] - expect).abs() < 1e-12 && (e.max[0] - expect).abs() < 1e-12, "{e:?} vs {expect}");
    assert!((e.coupling[0] - 1.0).abs() < 1e-12);
}

#[test]
fn effective_inertia_of_the_default_arm() {
    // The wrist finding of docs/paper-notes.md (reading 7): M_44 ≈ 3.6 g·m², M_eff down to ≈ 2 g·m².
    let arm = common::arm();
    let e = effective_inertia(&arm).unwrap();
    for i in 0..4 {
        assert!(e.min[i] > 0.0 && e.min[i] <= e.max[i] && e.coupling[i] >= 1.0, "{e:?}");
    }
    assert!(e.min[3] > 0.0018 && e.min[3] < 0.0025, "wrist M_eff min {}", e.min[3]);
    // The shoulder (SP) carries the whole arm: 0.15 – 0.32 kg·m².
    assert!(e.min[1] > 0.1 && e.max[1] > 0.25 && e.max[1] < 0.4, "{e:?}");
    // M_eff ≤ M_ii at every posture, so each max is below the largest diagonal entry.
    let q = SVector::<f64, 4>::new(0.3, 0.5, 1.0, 0.1);
    let d = arm.mass_matrix(&q).diagonal();
    let inv = arm.mass_matrix(&q).try_inverse().unwrap();
    for i in 0..4 {
        assert!(1.0 / inv[(i, i)] <= d[i] * (1.0 + 1e-12));
    }
}

// ---------------------------------------------------------------- stability margins

/// A 1-joint pendulum-free arm (axis along gravity, no friction) of inertia `m`: the loop of the
/// module docs exactly.
fn bare_joint(m: f64) -> Chain<f64, 1> {
    let j = joint(
        [0.0; 3],
        [0.0, 0.0, 1.0],
        1.0,
        [0.0; 3],
        [0.5 * m, 0.5 * m, m],
        (-10.0, 10.0, 100.0, 1e6),
        (0.0, 0.0),
    );
    Chain::new([j], Vector3::new(0.0, 0.0, -G)).unwrap()
}

#[test]
fn one_joint_margin_is_the_jury_limit_of_the_sampled_loop() {
    let (m, dt) = (0.01, 1e-3);
    let arm = bare_joint(m);
    // b = dt K_d / m, the velocity limit b < 2: K_d = 2m/dt has margin 1.
    let kd = 2.0 * m / dt;
    let g = PidGains::<f64, 1>::uniform(0.0, 0.0, kd);
    let margin = stability_margins(&g, &arm, dt).unwrap()[0];
    assert!((margin - 1.0).abs() < 1e-9, "{margin}");
    // Half the damping, twice the margin.
    let g = PidGains::<f64, 1>::uniform(0.0, 0.0, 0.5 * kd);
    assert!((stability_margins(&g, &arm, dt).unwrap()[0] - 2.0).abs() < 1e-9);
    // The position condition a < 2b, i.e. K_p dt < 2 K_d: K_p = 2 K_d / dt has margin 1.
    let g = PidGains::<f64, 1>::uniform(2.0 * 0.1 * kd / dt, 0.0, 0.1 * kd);
    assert!((stability_margins(&g, &arm, dt).unwrap()[0] - 1.0).abs() < 1e-9);
    // No feedback at all: the cap.
    let g = PidGains::<f64, 1>::uniform(0.0, 0.0, 0.0);
    assert_eq!(stability_margins(&g, &arm, dt).unwrap()[0], STABILITY_MARGIN_CAP);
}

/// The largest |q − q_d| over the last second of a 2 s hold from 0.1 rad off the set-point.
fn hold_error(arm: &Chain<f64, 1>, gains: PidGains<f64, 1>, dt: f64) -> Option<f64> {
    let mut pid = Pid::new(gains).unwrap();
    let traj = exo_core::Hold(SVector::<f64, 1>::zeros());
    let config = SimConfig { dt, duration: 2.0, speed_bound: 1e3, ..SimConfig::default() };
    let mut worst = 0.0f64;
    let out = simulate(
        arm,
        &mut pid,
        &mut NoDisturbance,
        &traj,
        State::at_rest(SVector::repeat(0.1)),
        &config,
        |s| {
            if s.t >= 1.0 {
                worst = worst.max(s.q[0].abs());
            }
            true
        },
    )
    .unwrap();
    out.completed().then_some(worst)
}

/// The PID's integral loop (stability module docs): m s³ + K_d s² + K_p s + K_i is stable only
/// while m K_i < K_d K_p, and the margin says so even where the sampled velocity and position
/// loops are far inside their limits (margins 100 here).
#[test]
fn the_pid_margin_includes_its_integral_loop() {
    let (m, dt) = (0.01, 1e-3);
    let arm = bare_joint(m);
    let (kp, kd) = (4.0, 0.2);
    let limit = kd * kp / m; // K_i = 80 is the Routh limit
    let margin = |ki: f64| stability_margins(&PidGains::<f64, 1>::uniform(kp, ki, kd), &arm, dt).unwrap()[0];
    assert!((margin(0.0) - 100.0).abs() < 1e-9, "{}", margin(0.0));
    assert!((margin(limit) - 1.0).abs() < 1e-9 && (margin(0.5 * limit) - 2.0).abs() < 1e-9);
    // Margin 2 settles (slowest poles at −3.5 ± 17j 1/s); margin 0.5 grows (+3.5 ± 24j 1/s).
    let e = hold_error(&arm, PidGains::uniform(kp, 0.5 * limit, kd), dt).expect("margin 2 must not diverge");
    assert!(e < 0.01, "margin 2: error {e}");
    if let Some(e) = hold_error(&arm, PidGains::uniform(kp, 2.0 * limit, kd), dt) {
        assert!(e > 0.1, "margin 0.5: error {e}");
    }
}

#[test]
fn the_margin_predicts_the_simulated_loop() {
    // Margin 1.05: the error decays; margin 0.95: it grows until the run diverges (or rings
    // at full amplitude). The plant is integrated by RK4, the controller is sampled with ZOH.
    let (m, dt) = (0.01, 1e-3);
    let arm = bare_joint(m);
    let kd = |margin: f64| 2.0 * m / dt / margin;
    // K_p = 50 K_d: the slow pole at ≈ −50 1/s settles the error within the first second.
    let stable = PidGains::<f64, 1>::uniform(50.0 * kd(1.05), 0.0, kd(1.05));
    let unstable = PidGains::<f64, 1>::uniform(50.0 * kd(0.95), 0.0, kd(0.95));
    assert!((stability_margins(&stable, &arm, dt).unwrap()[0] - 1.05).abs() < 1e-6);
    assert!((stability_margins(&unstable, &arm, dt).unwrap()[0] - 0.95).abs() < 1e-6);
    let e = hold_error(&arm, stable, dt).expect("margin 1.05 must not diverge");
    assert!(e < 1e-6, "margin 1.05: error {e}");
    match hold_error(&arm, unstable, dt) {
        None => {}
        Some(e) => assert!(e > 0.1, "margin 0.95 should not settle: error {e}"),
    }
}

#[test]
fn paper_gains_on_the_default_wrist_are_past_the_limit_at_1khz_and_inside_at_2khz() {
    let arm = common::arm();
    let paper = RbfnnDobGains::<f64, 4>::paper();
    let at_1khz = stability_margins(&paper, &arm, 1e-3).unwrap();
    let at_2khz = stability_margins(&paper, &arm, 5e-4).unwrap();
    println!("paper gains, default arm: 1 kHz {at_1khz:?}, 2 kHz {at_2khz:?}");
    assert!(at_1khz[3] < 1.0, "wrist at 1 kHz: {at_1khz:?}");
    assert!(at_2khz[3] > 1.0, "wrist at 2 kHz: {at_2khz:?}");
    // The wrist is the joint past the limit.
    assert!(at_1khz[3] < at_1khz[1] && at_1khz[3] < at_1khz[2]);
    // Half the period, twice the velocity margin.
    assert!((at_2khz[3] / at_1khz[3] - 2.0).abs() < 1e-6);
}

#[test]
fn paper_gains_on_the_light_desk_arm_are_past_the_limit() {
    // What the Python layer turns into a StabilityWarning.
    let arm = desk_arm();
    let m = stability_margins(&RbfnnDobGains::<f64, 4>::paper(), &arm, 1e-3).unwrap();
    println!("paper gains, desk arm, 1 kHz: {m:?}");
    assert!(m.iter().any(|x| *x < 1.0), "{m:?}");
    assert!(m[3] < 0.5, "the light wrist is far past the limit: {m:?}");
    // The baselines' absolute 1.5 N·m·s/rad alone is past the wrist's limit too.
    let ctc = stability_margins(&ComputedTorqueGains::<f64, 4>::default_gains(), &arm, 1e-3).unwrap();
    assert!(ctc[3] < 1.0, "{ctc:?}");
}

#[test]
fn for_arm_on_the_default_arm_keeps_the_papers_shoulder() {
    let arm = common::arm();
    let g = RbfnnDobGains::for_arm(&arm, 1e-3).unwrap();
    let paper = RbfnnDobGains::<f64, 4>::paper();
    println!("fitted on the default arm at 1 kHz: {g:?}");
    // The reference joint keeps the paper's adaptation rate per unit of error, Ξ Λ (Ξ is not
    // capped, only raised by 200 / Λ where Λ is), and σ.
    let rate = g.xi[1] * g.lambda[1] / (paper.xi[1] * paper.lambda[1]);
    assert!((rate - 1.0).abs() < 1e-9 && g.sigma == paper.sigma, "{g:?}");
    assert!(g.xi[1] >= paper.xi[1], "{g:?}");
    // The paper's own shoulder gains use more than FIT_SAFETY of SP's limit at 1 kHz (margin
    // < 2), so SP's Λ is capped and κ = K_l + K takes the budget left, never beyond the paper's
    // stiffness K_l Λ.
    let paper_margins = stability_margins(&paper, &arm, 1e-3).unwrap();
    assert!(paper_margins[1] < 1.0 / FIT_SAFETY, "{paper_margins:?}");
    assert!(g.lambda[1] < 200.0 && g.k_l[1] > paper.k_l[1], "{g:?}");
    assert!(g.k_l[1] * g.lambda[1] <= paper.k_l[1] * paper.lambda[1] * (1.0 + 1e-9), "{g:?}");
    // At 2 kHz the paper's shoulder nearly fits as it is (within 3 %: the shoulder shares its
    // fastest coupled mode with SR and EP).
    let g2 = RbfnnDobGains::for_arm(&arm, 5e-4).unwrap();
    println!("fitted on the default arm at 2 kHz: {g2:?}");
    assert!(g2.lambda[1] > 0.97 * 200.0 && (g2.k_l[1] / paper.k_l[1] - 1.0).abs() < 0.03, "{g2:?}");
    assert!((g2.k_obs[1] / paper.k_obs[1] - 1.0).abs() < 0.03, "{g2:?}");
    // Lighter joints get proportionally smaller K, K_l, Ξ; nothing above the paper's Λ.
    assert!(g.k_l[3] < 0.05 * paper.k_l[3] && g.xi[3] < 0.05 * paper.xi[3], "{g:?}");
    assert!(g.lambda.iter().all(|l| *l > 0.0 && *l <= 200.0));
    // Fitted at 2 kHz, Λ is at least as high as at 1 kHz.
    assert!((0..4).all(|i| g2.lambda[i] >= g.lambda[i] - 1e-9), "{g:?} {g2:?}");
    // The baselines' extra damping stays 1.5 N·m·s/rad on the default arm where it fits.
    let pid = PidGains::for_arm(&arm, 1e-3).unwrap();
    let ctc = ComputedTorqueGains::for_arm(&arm, 1e-3).unwrap();
    assert!(pid.kd.iter().all(|d| *d > 0.0) && ctc.damping.iter().all(|d| *d > 0.0 && *d <= 1.5));
}

#[test]
fn for_arm_and_margins_reject_bad_arguments() {
    let arm = desk_arm();
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        assert_eq!(RbfnnDobGains::for_arm(&arm, dt), Err(Error::InvalidTimeStep));
        assert_eq!(PidGains::for_arm(&arm, dt), Err(Error::InvalidTimeStep));
        assert_eq!(ComputedTorqueGains::for_arm(&arm, dt), Err(Error::InvalidTimeStep));
        assert_eq!(stability_margins(&PidGains::<f64, 4>::paper(), &arm, dt), Err(Error::InvalidTimeStep));
    }
    let mut bad = RbfnnDobGains::<f64, 4>::paper();
    bad.k_l[2] = f64::NAN;
    assert_eq!(
        stability_margins(&bad, &arm, 1e-3),
        Err(Error::InvalidGain { gain: exo_core::Gain::Feedback, joint: 2 })
    );
}

// ---------------------------------------------------------------- joint limits in the plant

/// A controller that pushes every joint with a constant torque (N·m).
struct Push(f64);

impl<const N: usize> Controller<f64, N> for Push {
    fn reset(&mut self) {}
    fn step(
        &mut self,
        _t: f64,
        _state: &State<f64, N>,
        _reference: &exo_core::Reference<f64, N>,
        _dt: f64,
    ) -> Result<SVector<f64, N>, Error> {
        Ok(SVector::repeat(self.0))
    }
}

#[test]
fn range_violations_are_recorded_and_hard_stops_hold_the_joint() {
    // The bare joint (range ±10 rad here) narrowed to ±0.5 rad, pushed up with 0.05 N·m.
    let mut j = bare_joint(0.01).joints()[0];
    j.limits.lower = -0.5;
    j.limits.upper = 0.5;
    let arm = Chain::new([j], Vector3::new(0.0, 0.0, -G)).unwrap();
    let traj = exo_core::Hold(SVector::<f64, 1>::zeros());
    let start = State::at_rest(SVector::<f64, 1>::zeros());
    let free = SimConfig { duration: 2.0, ..SimConfig::default() };
    // Without stops: q = ½(τ/I)t² passes 0.5 rad at t = √(2·0.5·0.01/0.05) ≈ 0.447 s.
    let out = simulate(&arm, &mut Push(0.05), &mut NoDisturbance, &traj, start, &free, |_| true).unwrap();
    assert!(out.completed() && out.left_range());
    let v = out.limit_violations.joints[0];
    let first = v.first_time.unwrap();
    assert!((first - 0.448).abs() < 2e-3, "first time {first}");
    assert_eq!(v.steps, 2000 - (first / 1e-3).round() as usize);
    // At the last emitted step, t = 1.999 s: q = ½ · 5 · 1.999² ≈ 9.99 rad.
    assert!((v.max_excursion - (0.5 * 5.0 * 1.999f64.powi(2) - 0.5)).abs() < 1e-3, "{v:?}");
    // With stops: the joint hits the stop at v = (τ/I)·t ≈ 2.24 rad/s and, critically damped
    // at ω_s = 0.5 / dt = 500 rad/s, goes in by at most v/(e·ω_s) ≈ 1.6 mrad, then rests on it
    // at the static penetration τ / (M ω_s²) = 20 µrad.
    let stopped = SimConfig { hard_stops: Some(HardStop::default()), ..free };
    let out = simulate(&arm, &mut Push(0.05), &mut NoDisturbance, &traj, start, &stopped, |_| true).unwrap();
    assert!(out.completed());
    let v = out.limit_violations.joints[0];
    let static_penetration = 0.05 / (0.01 * 500.0f64.powi(2));
    let impact = 0.05 / 0.01 * first;
    assert!(v.max_excursion < impact / (std::f64::consts::E * 500.0) * 1.1, "{v:?}");
    assert!(v.max_excursion > static_penetration && v.steps > 1000, "{v:?}");
    assert!((out.final_state.q[0] - 0.5 - static_penetration).abs() < 1e-6, "{:?}", out.final_state);
    assert!(out.final_state.qd[0].abs() < 1e-6);
    // Inside the range the stops change nothing, bit for bit.
    let inside = |config: &SimConfig<f64>| {
        let mut log = Vec::new();
        let out = simulate(&arm, &mut Push(0.001), &mut NoDisturbance, &traj, start, config, |s| {
            log.push(s.q[0]);
            true
        })
        .unwrap();
        assert!(!out.left_range());
        log
    };
    let short = SimConfig { duration: 0.5, ..free };
    assert_eq!(inside(&short), inside(&SimConfig { hard_stops: Some(HardStop::default()), ..short }));
}

#[test]
fn hard_stop_settings_are_validated() {
    let arm = bare_joint(0.01);
    let traj = exo_core::Hold(SVector::<f64, 1>::zeros());
    let start = State::at_rest(SVector::<f64, 1>::zeros());
    for (rho, zeta) in [(0.0, 1.0), (1.5, 1.0), (f64::NAN, 1.0), (0.5, -1.0), (0.5, f64::INFINITY)] {
        let config = SimConfig {
            duration: 0.01,
            hard_stops: Some(HardStop { step_fraction: rho, damping_ratio: zeta }),
            ..SimConfig::default()
        };
        let r = simulate(&arm, &mut Push(0.0), &mut NoDisturbance, &traj, start, &config, |_| true);
        assert_eq!(r.unwrap_err(), Error::InvalidSetting { setting: Setting::HardStop }, "{rho} {zeta}");
    }
}

#[test]
fn f32_fitting_and_margins() {
    let arm = exoskeleton_arm::<f32>(1.75, 75.0).unwrap();
    let g = RbfnnDobGains::<f32, 4>::for_arm(&arm, 1e-3).unwrap();
    let m = stability_margins(&g, &arm, 1e-3).unwrap();
    assert!(m.iter().all(|x| x.is_finite() && *x >= 1.9), "{m:?}");
    let e = effective_inertia(&arm).unwrap();
    assert!((e.min[3] - 0.00222).abs() < 1e-4, "{e:?}");
    assert!(
        PidGains::<f32, 4>::for_arm(&arm, 1e-3).is_ok()
            && ComputedTorqueGains::<f32, 4>::for_arm(&arm, 1e-3).is_ok()
    );
}

#[test]
fn hard_stops_catch_a_fitted_controller_sent_past_the_limit() {
    // A reference that leaves the desk arm's shoulder range (±1.4 rad) by 0.3 rad: the fitted
    // computed torque follows it to the limit; with hard stops the shoulder stays within a few
    // mrad of 1.4 rad, without them it follows the reference out.
    let arm = desk_arm();
    let mut offset = SVector::<f64, 4>::zeros();
    offset[1] = 1.0;
    let mut amplitude = SMatrix::<f64, 4, 1>::zeros();
    amplitude[(1, 0)] = 0.7;
    let traj = MultiSine::new(
        offset,
        amplitude,
        SMatrix::repeat(0.25),
        SMatrix::repeat(-std::f64::consts::FRAC_PI_2),
    )
    .unwrap();
    let run = |stops: Option<HardStop<f64>>| {
        let mut ctc = ComputedTorque::new(arm, ComputedTorqueGains::for_arm(&arm, 1e-3).unwrap()).unwrap();
        let config = SimConfig { duration: 4.0, hard_stops: stops, ..SimConfig::default() };
        let start = State::at_rest(traj.sample(0.0).q);
        simulate(&arm, &mut ctc, &mut NoDisturbance, &traj, start, &config, |_| true).unwrap()
    };
    let free = run(None);
    let stopped = run(Some(HardStop::default()));
    println!("free {:?}\nstopped {:?}", free.limit_violations.joints[1], stopped.limit_violations.joints[1]);
    assert!(free.completed() && stopped.completed());
    let (f, s) = (free.limit_violations.joints[1], stopped.limit_violations.joints[1]);
    assert!(f.max_excursion > 0.25, "{f:?}");
    assert!(s.steps > 0 && s.max_excursion < 0.01, "{s:?}");
    // Both first leave the range when the reference does: q_d = 1 − 0.7 cos(π t / 2) = 1.4 at
    // t = (2/π) acos(−0.4/0.7) ≈ 1.387 s.
    let t_out = 2.0 / std::f64::consts::PI * (-0.4f64 / 0.7).acos();
    for v in [f, s] {
        assert!((v.first_time.unwrap() - t_out).abs() < 0.01, "{v:?} vs {t_out}");
    }
    // The other joints never leave their ranges.
    for j in [0, 2, 3] {
        assert_eq!(stopped.limit_violations.joints[j].steps, 0);
    }
}

/// The whole arm's coupled velocity-loop margin: proportional to 1/dt (S ∝ dt), at least the
/// smallest per-joint margin where no rate acts through the model (RBFNN-DOB, PID), and past
/// its limit for the paper's gains on the light desk arm.
#[test]
fn coupled_margin_scales_with_dt_and_bounds_the_joint_margins() {
    let arm = exoskeleton_arm::<f64>(1.75, 75.0).unwrap();
    let paper = RbfnnDobGains::paper();
    let (m1, m2) = (coupled_margin(&paper, &arm, 1e-3).unwrap(), coupled_margin(&paper, &arm, 5e-4).unwrap());
    println!("paper, default arm: coupled margin {m1} at 1 ms, {m2} at 0.5 ms");
    assert!((m2 / m1 - 2.0).abs() < 1e-9, "{m1} {m2}");
    let joints = stability_margins(&paper, &arm, 1e-3).unwrap();
    assert!(m1 >= joints.min() * (1.0 - 1e-9), "{m1} vs {joints:?}");
    let desk = desk_arm();
    let pid = PidGains::for_arm(&desk, 1e-3).unwrap();
    let m = coupled_margin(&pid, &desk, 1e-3).unwrap();
    assert!(m >= stability_margins(&pid, &desk, 1e-3).unwrap().min() * (1.0 - 1e-9), "{m}");
    assert!(coupled_margin(&paper, &desk, 1e-3).unwrap() < 1.0);
    assert_eq!(coupled_margin(&paper, &arm, 0.0), Err(Error::InvalidTimeStep));
}

/// `all_margins` is the two calls in one pass, bitwise: every built-in gain type (computed
/// torque's K_d acts through the model, the others' top mode is shared), on chains of 1, 4, 5
/// and 7 joints, at two control periods; and its errors are theirs.
#[test]
fn all_margins_equals_the_joint_and_coupled_margins_bitwise() {
    fn check<const N: usize>(chain: &Chain<f64, N>) {
        for dt in [1e-3, 2.5e-4] {
            let rbf = RbfnnDobGains::for_arm(chain, dt).unwrap();
            let pid = PidGains::for_arm(chain, dt).unwrap();
            let ctc = ComputedTorqueGains::for_arm(chain, dt).unwrap();
            macro_rules! same {
                ($g:expr) => {{
                    let (joints, coupled) = all_margins($g, chain, dt).unwrap();
                    let expected = stability_margins($g, chain, dt).unwrap();
                    assert!(joints.iter().zip(expected.iter()).all(|(a, b)| a.to_bits() == b.to_bits()));
                    assert_eq!(coupled.to_bits(), coupled_margin($g, chain, dt).unwrap().to_bits());
                }};
            }
            same!(&rbf);
            same!(&pid);
            same!(&ctc);
        }
    }
    check(&elbow());
    check(&desk_arm());
    check(&exoskeleton_arm::<f64>(1.75, 75.0).unwrap());
    check(&five_joint_arm());
    check(&seven_joint_arm());
    let arm = desk_arm();
    assert_eq!(all_margins(&RbfnnDobGains::paper(), &arm, f64::NAN), Err(Error::InvalidTimeStep));
    assert_eq!(coupled_margin(&RbfnnDobGains::paper(), &arm, f64::NAN), Err(Error::InvalidTimeStep));
}
