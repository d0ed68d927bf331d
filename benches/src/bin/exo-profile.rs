//! Runs one benchmarked operation `count` times on the seeded inputs, for a profiler:
//!
//!     cargo build --release -p exo-benches --bin exo-profile
//!     valgrind --tool=callgrind target/release/exo-profile rbfnn_dob_step 10000
//!
//! Instruction counts do not depend on the machine's load: (Ir(count) − Ir(0)) / count is the
//! cost of one call. Operations: rbfnn_dob_step, pid_step, rbf_phi_output, observer_update,
//! mass_matrix, inverse_dynamics, forward_dynamics, step_rk4; `fd_aba_N` and `fd_crba_N`
//! (N = 1..8, seeded chains of `exo_benches::seeded_chain`); `rbfnn_dob_step_f32` (the paper's
//! controller in f32, the embedded build's arithmetic) and `rbfnn_dob_step_f32_hH` (N = 4,
//! H = 32, 64, 256, 512); `step_n_N` (f64 RbfnnDob step on a seeded N-joint chain, H = 128,
//! N = 1..8) and `step_h_H` (N = 4, H = 32, 64, 128, 256, 512, 1024): the scaling figure;
//! `simulate` (one `exo_sim::run` of `count` steps, as `exo.simulate` runs the paper's
//! controller, disturbance and periodic reference: the harness and the record included).
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::indexing_slicing)]

use std::hint::black_box;

use exo_benches::{arm, points, rbfnn_dob, reference, seeded_chain, seeded_points, INPUTS};
use exo_core::{
    exoskeleton_arm, step, Controller, DisturbanceObserver, PaperDisturbance, Pid, PidGains, RbfInput,
    RbfnnDob, RbfnnDobGains, Reference, SimConfig, State, Trajectory, DEFAULT_BODY,
};

/// Runs forward dynamics `count` times on a seeded `NJ`-joint chain, by ABA or CRBA.
fn fd<const NJ: usize>(aba: bool, count: usize) {
    let chain = seeded_chain::<NJ>(0x5ca1e + NJ as u64);
    let pts = seeded_points::<NJ>(NJ as u64);
    for k in 0..count {
        let (s, tau) = &pts[k % INPUTS];
        let r = if aba {
            chain.forward_dynamics_aba(black_box(&s.q), &s.qd, tau)
        } else {
            chain.forward_dynamics_crba(black_box(&s.q), &s.qd, tau)
        };
        black_box(r.unwrap());
    }
}

/// Runs an f64 RbfnnDob step (x = q, paper gains) on a seeded `NJ`-joint chain with `H` units.
fn step_scaling<const NJ: usize, const H: usize>(count: usize) {
    let chain = seeded_chain::<NJ>(0x5ca1e + NJ as u64);
    let pts = seeded_points::<NJ>(NJ as u64);
    let mut ctrl =
        RbfnnDob::<f64, NJ, NJ, H>::with_default_network(chain, RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    for k in 0..count {
        let (s, _) = &pts[k % INPUTS];
        let r = Reference::hold(s.q * 0.9);
        black_box(ctrl.step(0.0, black_box(s), &r, 1e-3).unwrap());
    }
}

/// Runs the paper's controller in f32 (N = 4, x = q, `H` units) `count` times.
fn step_f32<const H: usize>(count: usize) {
    let arm = exoskeleton_arm(DEFAULT_BODY.0 as f32, DEFAULT_BODY.1 as f32).unwrap();
    let mut ctrl =
        RbfnnDob::<f32, 4, 4, H>::with_default_network(arm, RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    let pts = points();
    for k in 0..count {
        let p = &pts[k % INPUTS];
        let state = State { q: p.state.q.cast::<f32>(), qd: p.state.qd.cast::<f32>() };
        let r = Reference { q: p.reference.q.cast(), qd: p.reference.qd.cast(), qdd: p.reference.qdd.cast() };
        black_box(ctrl.step(p.t as f32, black_box(&state), &r, 1e-3).unwrap());
    }
}

/// One run of `count` control periods through exo-sim's harness, as `exo.simulate(arm, ctrl,
/// "periodic", disturbance="paper")` does it (the step record included).
fn simulate(count: usize) {
    use exo_sim::{AnyController, BuiltinController, BuiltinReference, DisturbanceModel, DisturbanceSource};
    use exo_sim::{ReferenceSource, RunSpec};
    fn paper(t: f64, s: &State<f64, 4>) -> exo_core::SVector<f64, 4> {
        exo_core::Disturbance::torque(&mut PaperDisturbance, t, s)
    }
    let periodic = exo_core::periodic_reference();
    let r0 = periodic.sample(0.0);
    let spec = RunSpec {
        plant: arm(),
        controller: AnyController::Builtin(BuiltinController::RbfnnDob(Box::new(rbfnn_dob()))),
        disturbance: DisturbanceSource::Model(DisturbanceModel::Function(paper)),
        disturbance_scale: 1.0,
        reference: ReferenceSource::Builtin(BuiltinReference::Periodic(periodic)),
        initial: State { q: r0.q, qd: r0.qd },
        config: SimConfig { duration: count as f64 * 1e-3, ..SimConfig::default() },
        hardware: None,
        seed: 0,
    };
    black_box(exo_sim::run(spec).unwrap());
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let op = args.get(1).map(String::as_str).unwrap_or("rbfnn_dob_step");
    let count: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    if let Some(rest) =
        op.strip_prefix("fd_aba_").map(|n| (true, n)).or(op.strip_prefix("fd_crba_").map(|n| (false, n)))
    {
        let (aba, n) = rest;
        match n {
            "1" => fd::<1>(aba, count),
            "2" => fd::<2>(aba, count),
            "3" => fd::<3>(aba, count),
            "4" => fd::<4>(aba, count),
            "5" => fd::<5>(aba, count),
            "6" => fd::<6>(aba, count),
            "7" => fd::<7>(aba, count),
            "8" => fd::<8>(aba, count),
            other => {
                eprintln!("unknown joint count {other:?} (1..8)");
                std::process::exit(2);
            }
        }
        return;
    }
    match op {
        "rbfnn_dob_step_f32" => return step_f32::<128>(count),
        "rbfnn_dob_step_f32_h32" => return step_f32::<32>(count),
        "rbfnn_dob_step_f32_h64" => return step_f32::<64>(count),
        "rbfnn_dob_step_f32_h256" => return step_f32::<256>(count),
        "rbfnn_dob_step_f32_h512" => return step_f32::<512>(count),
        "step_n_1" => return step_scaling::<1, 128>(count),
        "step_n_2" => return step_scaling::<2, 128>(count),
        "step_n_3" => return step_scaling::<3, 128>(count),
        "step_n_4" | "step_h_128" => return step_scaling::<4, 128>(count),
        "step_n_5" => return step_scaling::<5, 128>(count),
        "step_n_6" => return step_scaling::<6, 128>(count),
        "step_n_7" => return step_scaling::<7, 128>(count),
        "step_n_8" => return step_scaling::<8, 128>(count),
        "step_h_32" => return step_scaling::<4, 32>(count),
        "step_h_64" => return step_scaling::<4, 64>(count),
        "step_h_256" => return step_scaling::<4, 256>(count),
        "step_h_512" => return step_scaling::<4, 512>(count),
        "step_h_1024" => return step_scaling::<4, 1024>(count),
        "simulate" => return simulate(count),
        _ => {}
    }
    let pts = points();
    let chain = arm();
    let mut ctrl = rbfnn_dob();
    let mut pid = Pid::new(PidGains::paper()).unwrap();
    let net = *ctrl.network();
    let mut obs = DisturbanceObserver::new(RbfnnDobGains::<f64, 4>::paper().k_obs).unwrap();
    let traj = reference();
    let config = SimConfig::<f64>::default();
    let mut dist = PaperDisturbance;
    let mut state = State::at_rest(traj.sample(0.0).q);
    for k in 0..count {
        let p = &pts[k % INPUTS];
        match op {
            "rbfnn_dob_step" => {
                black_box(ctrl.step(p.t, black_box(&p.state), &p.reference, 1e-3).unwrap());
            }
            "pid_step" => {
                black_box(pid.step(p.t, black_box(&p.state), &p.reference, 1e-3).unwrap());
            }
            "rbf_phi_output" => {
                black_box(net.output(&net.phi(black_box(&p.state.q))));
            }
            "observer_update" => {
                obs.update(&p.tau.abs().add_scalar(0.1), &p.tau, &p.tau, black_box(&p.state.qd), 1e-3)
                    .unwrap();
                black_box(obs.estimate(&p.state.qd));
            }
            "mass_matrix" => {
                black_box(chain.mass_matrix(black_box(&p.state.q)));
            }
            "inverse_dynamics" => {
                black_box(chain.inverse_dynamics(black_box(&p.state.q), &p.state.qd, &p.reference.qdd));
            }
            "forward_dynamics" => {
                black_box(chain.forward_dynamics(black_box(&p.state.q), &p.state.qd, &p.tau).unwrap());
            }
            "step_rk4" => {
                let t = k as f64 * config.dt;
                let out = step(&chain, &mut ctrl, &mut dist, t, &state, &traj.sample(t), &config).unwrap();
                state = black_box(out.next);
            }
            other => {
                eprintln!("unknown operation {other:?}");
                std::process::exit(2);
            }
        }
    }
}
