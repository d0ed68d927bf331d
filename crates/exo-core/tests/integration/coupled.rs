//! The coupled plant (device alone + human arm + cuffs, `docs/coupled.md`, issue 32).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use exo_core::{
    coupled_arm, coupled_state, device_arm, exoskeleton_arm, periodic_reference, simulate, simulate_coupled,
    Chain, CoupledArm, CoupledPlant, Friction, Misalignment, NoDisturbance, SVector, SimConfig, State,
    Trajectory, Vector3,
};

/// Seeded uniform numbers in [lo, hi).
struct Rng(u64);
impl Rng {
    fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn frictionless<const N: usize>(chain: &Chain<f64, N>) -> Chain<f64, N> {
    let mut joints = *chain.joints();
    for j in joints.iter_mut() {
        j.friction = Friction { viscous: 0.0, coulomb: 0.0, coulomb_velocity: 1.0 };
    }
    Chain::new(joints, chain.gravity_vector()).unwrap()
}

fn default_pair(misalignment: &Misalignment<f64>, stiffness: f64, damping: f64) -> CoupledArm<f64> {
    coupled_arm(1.75, 75.0, misalignment, stiffness, damping).unwrap()
}

#[test]
fn aligned_cuffs_are_at_rest_whenever_the_human_moves_with_the_device() {
    let plant = default_pair(&Misalignment::none(), 1.0, 1.0);
    let mut rng = Rng(7);
    for _ in 0..200 {
        let q = SVector::<f64, 4>::from_fn(|_, _| rng.next(-1.5, 1.5));
        let qd = SVector::<f64, 4>::from_fn(|_, _| rng.next(-3.0, 3.0));
        let x = coupled_state(&State { q, qd });
        for w in plant.wrenches(&x) {
            assert!(w.force.norm() < 1e-9 && w.torque.norm() < 1e-9 && w.deflection.norm() < 1e-12, "{w:?}");
        }
        assert!(plant.cuff_energy(&x).abs() < 1e-12);
        // A strained state is not at rest: the wrench opposes the deflection.
        let mut y = x;
        y.human.q[2] += 0.1;
        let w = plant.wrenches(&y);
        assert!(w[0].torque.norm() > 0.1, "humeral rotation strains the upper-arm cuff: {:?}", w[0]);
    }
}

/// The device alone is the lumped arm minus the human segments: the lumped mass matrix is the
/// device's plus the human arm's at the matching posture (the human's extra joints held).
#[test]
fn the_lumped_arm_is_the_device_plus_the_welded_human_arm() {
    let lumped = exoskeleton_arm(1.75, 75.0).unwrap();
    let device = device_arm(1.75, 75.0).unwrap();
    let plant = default_pair(&Misalignment::none(), 1.0, 1.0);
    let human = plant.human();
    let mut rng = Rng(11);
    for _ in 0..100 {
        let q = SVector::<f64, 4>::from_fn(|_, _| rng.next(-1.4, 1.4));
        let qh = exo_core::human_posture(&q);
        let mh = human.mass_matrix(&qh);
        let keep = [0usize, 1, 3, 5];
        let m = device.mass_matrix(&q) + nalgebra_select(&mh, &keep);
        let ml = lumped.mass_matrix(&q);
        assert!((m - ml).amax() < 1e-12 * ml.amax(), "{m} vs {ml}");
        let g = device.gravity(&q) + SVector::<f64, 4>::from_fn(|i, _| human.gravity(&qh)[keep[i]]);
        assert!((g - lumped.gravity(&q)).amax() < 1e-12 * lumped.gravity(&q).amax().max(1.0));
    }
}

fn nalgebra_select(m: &exo_core::SMatrix<f64, 7, 7>, keep: &[usize; 4]) -> exo_core::SMatrix<f64, 4, 4> {
    exo_core::SMatrix::<f64, 4, 4>::from_fn(|i, j| m[(keep[i], keep[j])])
}

/// No control, no friction, no cuff damping: the total energy (device + human + cuff springs)
/// over 10 s at 1 kHz with the sub-steps the plant asks for.
fn free_run(plant: &CoupledArm<f64>, min_substeps: usize, seconds: f64) -> Vec<f64> {
    let dt = 1e-3;
    let mut x = coupled_state(&State {
        q: SVector::from([0.3, 0.5, 0.9, 0.1]),
        qd: SVector::from([0.2, -0.3, 0.5, 0.4]),
    });
    // Strain the cuffs a little: the human's own joints off the device's.
    x.human.q[2] += 0.05;
    x.human.q[4] -= 0.05;
    x.human.qd[6] += 0.3;
    x.human.q[0] += 0.01;
    let zero = SVector::<f64, 4>::zeros();
    let mut energy = vec![plant.energy(&x)];
    let steps = (seconds / dt).round() as usize;
    for k in 0..steps {
        let n = plant.substeps(&x, dt, min_substeps).unwrap();
        let h = dt / n as f64;
        for j in 0..n {
            x = plant.rk4(&x, k as f64 * dt + j as f64 * h, h, &zero, &mut NoDisturbance).unwrap();
        }
        energy.push(plant.energy(&x));
    }
    energy
}

fn frictionless_pair(damping: f64) -> CoupledArm<f64> {
    let p = default_pair(&Misalignment::none(), 1.0, damping);
    CoupledPlant::new(frictionless(p.device()), *p.human(), *p.cuffs()).unwrap()
}

#[test]
fn without_control_and_damping_the_total_energy_is_conserved() {
    let plant = frictionless_pair(0.0);
    let e = free_run(&plant, 8, 10.0);
    let scale = e[0].abs();
    let drift = e.iter().map(|v| (v - e[0]).abs()).fold(0.0, f64::max) / scale;
    println!("energy {:.6} J, max relative drift over 10 s {drift:.3e}", e[0]);
    assert!(drift < 1e-6, "relative energy drift {drift:e}");
}

#[test]
fn with_cuff_damping_the_total_energy_never_increases() {
    let plant = frictionless_pair(1.0);
    let e = free_run(&plant, 1, 10.0);
    let worst = e.windows(2).map(|w| w[1] - w[0]).fold(f64::MIN, f64::max);
    println!("energy {:.6} -> {:.6} J, largest step increase {worst:e}", e[0], e[e.len() - 1]);
    assert!(worst <= 1e-12 * e[0].abs(), "energy rose by {worst:e} J in one step");
    assert!(e[e.len() - 1] < e[0] - 1e-3, "damping dissipates");
}

/// The paper's controller on the periodic scenario, on the lumped arm and on the coupled pair
/// (cuffs `stiffness` × the published ones, damping `damping` ×): the largest |Δq| of every
/// device joint, the largest human-vs-device gap and the most sub-steps a period took.
fn lumped_vs_coupled(
    misalignment: &Misalignment<f64>,
    stiffness: f64,
    damping: f64,
    seconds: f64,
) -> ([f64; 4], f64, usize, [f64; 3]) {
    let lumped = exoskeleton_arm(1.75, 75.0).unwrap();
    let traj = periodic_reference();
    let config = SimConfig::with_duration(seconds);
    let start = State::at_rest(traj.sample(0.0).q);
    let new_ctrl = || exo_core::ComputedTorque::with_default_gains(lumped);
    let mut reference_q = Vec::new();
    let mut ctrl = new_ctrl();
    let out = simulate(&lumped, &mut ctrl, &mut NoDisturbance, &traj, start, &config, |s| {
        reference_q.push(s.q);
        true
    })
    .unwrap();
    assert!(out.completed());
    let plant = default_pair(misalignment, stiffness, damping);
    let mut ctrl = new_ctrl();
    let mut worst = [0.0f64; 4];
    let mut gap = 0.0f64;
    let mut most = 0;
    let mut peak_force = [0.0f64; 3];
    let mut k = 0;
    let out =
        simulate_coupled(&plant, &mut ctrl, &mut NoDisturbance, &traj, coupled_state(&start), &config, |s| {
            for (w, (a, b)) in worst.iter_mut().zip(s.state.device.q.iter().zip(reference_q[k].iter())) {
                *w = w.max((a - b).abs());
            }
            let implied = exo_core::human_posture(&s.state.device.q);
            gap = gap.max((s.state.human.q - implied).amax());
            most = most.max(s.substeps);
            for (p, w) in peak_force.iter_mut().zip(s.wrenches.iter()) {
                *p = p.max(w.force.norm());
            }
            k += 1;
            true
        })
        .unwrap();
    assert!(out.status == exo_core::Status::Completed, "{:?}", out.status);
    (worst, gap, most, peak_force)
}

/// Very stiff cuffs (1000 × the published stiffness, 30 × the damping) and no misalignment:
/// the coupled run of the periodic scenario under computed torque (on the lumped model) is the
/// lumped run to 1e-4 rad on every joint over the whole 10 s.
#[test]
fn very_stiff_aligned_cuffs_reproduce_the_lumped_run() {
    let (worst, gap, most, peak) = lumped_vs_coupled(&Misalignment::none(), 1000.0, 30.0, 10.0);
    println!("max |q_coupled - q_lumped| per joint {worst:?} rad; human vs device {gap:e} rad; {most} sub-steps; peak cuff forces {peak:.1?} N");
    for (j, w) in worst.iter().enumerate() {
        assert!(*w < 1e-4, "joint {j}: {w:e} rad");
    }
    assert!(gap < 1e-3, "the human arm follows the device: {gap:e} rad");
    // At the published stiffness the same run differs visibly: the cuffs are not rigid.
    let (soft, _, n, _) = lumped_vs_coupled(&Misalignment::none(), 1.0, 1.0, 2.0);
    println!("published stiffness: {soft:?} rad, {n} sub-steps");
    assert!(soft.iter().any(|w| *w > 1e-3));
}

/// A 2 cm offset of the human shoulder centre from the device's shoulder axes (each direction
/// in turn), published cuff stiffness, the periodic scenario under computed torque: the
/// upper-arm cuff's peak force rises by the strain of a 2 cm offset — tens of newtons, below
/// the ≈ 90 N of the whole offset taken up by the stiffest measured direction (4.5 N/mm ×
/// 20 mm, Schiebl et al. 2025) — against the aligned run's.
#[test]
fn a_two_centimetre_shoulder_offset_strains_the_upper_arm_cuff() {
    let (_, _, _, aligned) = lumped_vs_coupled(&Misalignment::none(), 1.0, 1.0, 10.0);
    println!("aligned: peak cuff forces {aligned:.1?} N");
    for off in [Vector3::new(0.02, 0.0, 0.0), Vector3::new(0.0, 0.02, 0.0), Vector3::new(0.0, 0.0, 0.02)] {
        let (_, gap, _, peak) = lumped_vs_coupled(&Misalignment::shoulder(off), 1.0, 1.0, 10.0);
        println!(
            "shoulder offset {:?} m: peak cuff forces {peak:.1?} N, human vs device {gap:.3} rad",
            off.as_slice()
        );
        assert!(
            peak[0] > aligned[0] + 5.0,
            "the offset strains the upper-arm cuff: {} vs {} N",
            peak[0],
            aligned[0]
        );
        assert!(peak[0] < 90.0, "no more than the whole offset on the stiffest direction: {} N", peak[0]);
    }
}

/// What the coupled plant shows that the lumped one cannot: computed torque on the lumped model
/// (hand + hand module, ≈ 7 × the module's inertia about WY) drives the device's wrist, which
/// holds the hand only through the soft hand cuff, into a saturated ±10 N·m chatter that the
/// lumped run does not have.
#[test]
fn computed_torque_on_the_lumped_model_chatters_at_the_soft_wrist() {
    let lumped = exoskeleton_arm(1.75, 75.0).unwrap();
    let traj = periodic_reference();
    let config = SimConfig::with_duration(3.0);
    let start = State::at_rest(traj.sample(0.0).q);
    let effort: f64 = lumped.effort_limits()[3];
    let mut ctc = exo_core::ComputedTorque::with_default_gains(lumped);
    let mut saturated_lumped = 0;
    simulate(&lumped, &mut ctc, &mut NoDisturbance, &traj, start, &config, |s| {
        saturated_lumped += usize::from(s.torque[3].abs() >= effort);
        true
    })
    .unwrap();
    let plant = default_pair(&Misalignment::none(), 1.0, 1.0);
    let mut ctc = exo_core::ComputedTorque::with_default_gains(lumped);
    let mut saturated = 0;
    simulate_coupled(&plant, &mut ctc, &mut NoDisturbance, &traj, coupled_state(&start), &config, |s| {
        saturated += usize::from(s.torque[3].abs() >= effort);
        true
    })
    .unwrap();
    println!("WY saturated in {saturated_lumped} lumped and {saturated} coupled steps of 3000");
    assert_eq!(saturated_lumped, 0);
    assert!(saturated > 1000, "{saturated}");
}

/// The coupled plant compiles and runs in f32 too (a smoke test, as the crate's other f32 ones).
#[test]
fn the_coupled_plant_runs_in_f32() {
    let plant =
        coupled_arm::<f32>(1.75, 75.0, &Misalignment::shoulder(Vector3::new(0.0, 0.0, 0.02)), 1.0, 1.0)
            .unwrap();
    let mut x = coupled_state(&State::at_rest(SVector::<f32, 4>::from([0.2, 0.4, 0.8, 0.0])));
    let zero = SVector::<f32, 4>::zeros();
    for k in 0..200 {
        let n = plant.substeps(&x, 1e-3, 1).unwrap();
        let h = 1e-3 / n as f32;
        for j in 0..n {
            x = plant.rk4(&x, (k as f32) * 1e-3 + j as f32 * h, h, &zero, &mut NoDisturbance).unwrap();
        }
    }
    assert!(x.is_finite());
    assert!(plant.energy(&x).is_finite());
}

/// Invalid cuffs are refused with the cuff and the parameter named.
#[test]
fn invalid_cuffs_are_named() {
    let p = default_pair(&Misalignment::none(), 1.0, 1.0);
    let mut cuffs = *p.cuffs();
    cuffs[1].stiffness[2] = -1.0;
    let err = CoupledPlant::new(*p.device(), *p.human(), cuffs).unwrap_err();
    assert_eq!(err, exo_core::Error::InvalidCuff { cuff: 1, param: exo_core::CuffParam::Stiffness });
    let mut cuffs = *p.cuffs();
    cuffs[2].human_link = 7;
    let err = CoupledPlant::new(*p.device(), *p.human(), cuffs).unwrap_err();
    assert_eq!(err, exo_core::Error::InvalidCuff { cuff: 2, param: exo_core::CuffParam::HumanLink });
    let mut cuffs = *p.cuffs();
    cuffs[0].force_limit = Some(0.0);
    let err = CoupledPlant::new(*p.device(), *p.human(), cuffs).unwrap_err();
    assert_eq!(err, exo_core::Error::InvalidCuff { cuff: 0, param: exo_core::CuffParam::ForceLimit });
    assert!(err.to_string().contains("cuff 0"));
}

/// A strap that slips: with a force limit, no cuff's spring force exceeds it (the damper adds
/// its own part, zero at rest).
#[test]
fn a_force_limit_caps_the_spring_force() {
    let p = default_pair(&Misalignment::none(), 1.0, 0.0);
    let mut cuffs = *p.cuffs();
    for c in cuffs.iter_mut() {
        c.force_limit = Some(20.0);
    }
    let limited = CoupledPlant::new(*p.device(), *p.human(), cuffs).unwrap();
    let mut x = coupled_state(&State::at_rest(SVector::from([0.3, 0.6, 1.0, 0.1])));
    x.human.q[3] += 0.3; // the elbow 17° off the device's: centimetres at the forearm and hand cuffs
    let free = p.wrenches(&x);
    let capped = limited.wrenches(&x);
    assert!(free[1].force.norm() > 40.0, "{}", free[1].force.norm());
    for (f, c) in free.iter().zip(capped.iter()) {
        assert!(c.force.norm() <= 20.0 + 1e-9);
        // Same direction, capped magnitude.
        assert!((c.force.normalize() - f.force.normalize()).norm() < 1e-9 || f.force.norm() < 1e-9);
    }
}
