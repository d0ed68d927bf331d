//! Criterion benchmarks of exo-core: `cargo bench -p exo-benches` (see docs/performance.md).
//!
//! Each benchmark cycles through the same 256 seeded operating points ([`exo_benches::points`])
//! so that no result depends on one lucky input; inputs and outputs pass through `black_box`.
// Benchmark code: indices are taken modulo the input count, set-up failures are bugs to stop on.
#![allow(missing_docs, clippy::expect_used, clippy::unwrap_used, clippy::indexing_slicing)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use exo_benches::{arm, points, rbfnn_dob, reference, seeded_chain, seeded_points, INPUTS};
use exo_core::{
    simulate, step, Controller, DisturbanceObserver, PaperDisturbance, Pid, PidGains, RbfInput, RbfnnDob,
    RbfnnDobGains, Reference, SimConfig, State, Trajectory,
};

fn controllers(c: &mut Criterion) {
    let pts = points();
    let mut g = c.benchmark_group("controller");
    let mut ctrl = rbfnn_dob();
    let mut k = 0;
    g.bench_function("rbfnn_dob_step", |b| {
        b.iter(|| {
            let p = &pts[k % INPUTS];
            k += 1;
            black_box(ctrl.step(p.t, black_box(&p.state), black_box(&p.reference), 1e-3))
        })
    });
    let mut pid = Pid::new(PidGains::paper()).unwrap();
    let mut k = 0;
    g.bench_function("pid_step", |b| {
        b.iter(|| {
            let p = &pts[k % INPUTS];
            k += 1;
            black_box(pid.step(p.t, black_box(&p.state), black_box(&p.reference), 1e-3))
        })
    });
    let net = *rbfnn_dob().network();
    let mut k = 0;
    g.bench_function("rbf_phi_output", |b| {
        b.iter(|| {
            let p = &pts[k % INPUTS];
            k += 1;
            let phi = net.phi(black_box(&p.state.q));
            black_box(net.output(&phi))
        })
    });
    let chain = arm();
    let mut obs = DisturbanceObserver::new(RbfnnDobGains::<f64, 4>::paper().k_obs).unwrap();
    let mks: Vec<_> = pts.iter().map(|p| chain.mass_matrix(&p.state.q).diagonal()).collect();
    let mut k = 0;
    g.bench_function("observer_update", |b| {
        b.iter(|| {
            let i = k % INPUTS;
            k += 1;
            let p = &pts[i];
            black_box(obs.update(black_box(&mks[i]), &p.tau, &p.tau, black_box(&p.state.qd), 1e-3)).unwrap();
            black_box(obs.estimate(&p.state.qd))
        })
    });
    g.finish();
}

fn dynamics(c: &mut Criterion) {
    let pts = points();
    let chain = arm();
    let mut g = c.benchmark_group("dynamics");
    let mut k = 0;
    g.bench_function("mass_matrix", |b| {
        b.iter(|| {
            let p = &pts[k % INPUTS];
            k += 1;
            black_box(chain.mass_matrix(black_box(&p.state.q)))
        })
    });
    let mut k = 0;
    g.bench_function("inverse_dynamics", |b| {
        b.iter(|| {
            let p = &pts[k % INPUTS];
            k += 1;
            black_box(chain.inverse_dynamics(black_box(&p.state.q), &p.state.qd, &p.reference.qdd))
        })
    });
    let mut k = 0;
    g.bench_function("forward_dynamics", |b| {
        b.iter(|| {
            let p = &pts[k % INPUTS];
            k += 1;
            black_box(chain.forward_dynamics(black_box(&p.state.q), &p.state.qd, &p.tau))
        })
    });
    g.finish();
}

fn closed_loop(c: &mut Criterion) {
    let plant = arm();
    let traj = reference();
    let config = SimConfig::<f64>::default();
    let mut g = c.benchmark_group("closed_loop");
    // One control step along a real run: RBFNN-DOB + saturation + one RK4 step of the plant
    // under the paper's disturbance; the run restarts every 20 s.
    let mut ctrl = rbfnn_dob();
    let mut dist = PaperDisturbance;
    let start = State::at_rest(traj.sample(0.0).q);
    let (mut state, mut k) = (start, 0usize);
    g.bench_function("step_rk4", |b| {
        b.iter(|| {
            if k == 20_000 {
                (state, k) = (start, 0);
                ctrl.reset();
            }
            let t = k as f64 * config.dt;
            let r = traj.sample(t);
            let out = step(&plant, &mut ctrl, &mut dist, t, black_box(&state), &r, &config).unwrap();
            state = out.next;
            k += 1;
            black_box(out.sample.torque)
        })
    });
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function("run_20s", |b| {
        b.iter(|| {
            let mut ctrl = rbfnn_dob();
            let mut dist = PaperDisturbance;
            let cfg = SimConfig::with_duration(20.0);
            let mut last = 0.0;
            let out = simulate(&plant, &mut ctrl, &mut dist, &traj, start, &cfg, |s| {
                last = s.q[0];
                true
            })
            .unwrap();
            assert!(out.completed());
            black_box(last)
        })
    });
    g.finish();
}

/// Forward dynamics by ABA and by CRBA + Cholesky on a seeded `NJ`-joint chain.
fn fd_scaling<const NJ: usize>(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    let chain = seeded_chain::<NJ>(0x5ca1e + NJ as u64);
    let pts = seeded_points::<NJ>(NJ as u64);
    let mut k = 0;
    g.bench_function(format!("aba/{NJ}"), |b| {
        b.iter(|| {
            let (s, tau) = &pts[k % INPUTS];
            k += 1;
            black_box(chain.forward_dynamics_aba(black_box(&s.q), &s.qd, tau))
        })
    });
    let mut k = 0;
    g.bench_function(format!("crba/{NJ}"), |b| {
        b.iter(|| {
            let (s, tau) = &pts[k % INPUTS];
            k += 1;
            black_box(chain.forward_dynamics_crba(black_box(&s.q), &s.qd, tau))
        })
    });
}

/// One RbfnnDob step (x = q, paper gains) on a seeded `NJ`-joint chain with `H` units, named
/// `name`.
fn step_scaling<const NJ: usize, const H: usize>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: String,
) {
    let chain = seeded_chain::<NJ>(0x5ca1e + NJ as u64);
    let pts = seeded_points::<NJ>(NJ as u64);
    let mut ctrl =
        RbfnnDob::<f64, NJ, NJ, H>::with_default_network(chain, RbfnnDobGains::paper(), RbfInput::Q).unwrap();
    let mut k = 0;
    g.bench_function(name, |b| {
        b.iter(|| {
            let (s, _) = &pts[k % INPUTS];
            k += 1;
            let r = Reference::hold(s.q * 0.9);
            black_box(ctrl.step(0.0, black_box(s), &r, 1e-3))
        })
    });
}

/// Cost over the joint count N = 1..8 and the hidden units H = 32..1024 (docs/performance.md).
fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("scaling_fd");
    fd_scaling::<1>(&mut g);
    fd_scaling::<2>(&mut g);
    fd_scaling::<3>(&mut g);
    fd_scaling::<4>(&mut g);
    fd_scaling::<5>(&mut g);
    fd_scaling::<6>(&mut g);
    fd_scaling::<7>(&mut g);
    fd_scaling::<8>(&mut g);
    g.finish();
    let mut g = c.benchmark_group("scaling_step");
    step_scaling::<1, 128>(&mut g, "n/1".into());
    step_scaling::<2, 128>(&mut g, "n/2".into());
    step_scaling::<3, 128>(&mut g, "n/3".into());
    step_scaling::<4, 128>(&mut g, "n/4".into());
    step_scaling::<5, 128>(&mut g, "n/5".into());
    step_scaling::<6, 128>(&mut g, "n/6".into());
    step_scaling::<7, 128>(&mut g, "n/7".into());
    step_scaling::<8, 128>(&mut g, "n/8".into());
    step_scaling::<4, 32>(&mut g, "h/32".into());
    step_scaling::<4, 64>(&mut g, "h/64".into());
    step_scaling::<4, 256>(&mut g, "h/256".into());
    step_scaling::<4, 512>(&mut g, "h/512".into());
    step_scaling::<4, 1024>(&mut g, "h/1024".into());
    g.finish();
}

criterion_group!(benches, controllers, dynamics, closed_loop);
criterion_group!(scaling_benches, scaling);
criterion_main!(benches, scaling_benches);
