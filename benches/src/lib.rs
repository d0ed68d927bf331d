//! Seeded inputs shared by the exo benchmarks (`cargo bench -p exo-benches`).
//!
//! Every input is drawn from a fixed-seed generator inside the default arm's joint limits, so
//! that every run (and every machine) benchmarks the same numbers.
// Benchmark set-up, not library code: a failure to build the default arm is a bug to stop on.
#![allow(clippy::expect_used)]

use exo_core::{
    exoskeleton_arm, periodic_reference, Chain, Friction, Joint, Limits, Matrix3, MultiSine, RbfInput,
    RbfnnDob, RbfnnDobGains, Reference, SVector, State, Trajectory, Vector3, ARM_JOINTS, DEFAULT_BODY,
};

/// Joints of the benchmarked arm.
pub const N: usize = ARM_JOINTS;
/// Hidden units of the benchmarked network (the paper's 128).
pub const H: usize = 128;
/// Number of distinct seeded inputs a benchmark cycles through.
pub const INPUTS: usize = 256;
/// Seed of every benchmark's inputs.
pub const SEED: u64 = 0x00e0_2026;
/// The paper's controller as benchmarked: x = q, 128 units.
pub type Rbf = RbfnnDob<f64, N, N, H>;

/// A small deterministic generator (SplitMix64), enough for benchmark inputs.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator with the given seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next number, uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A number uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// The default arm (body 1.75 m, 75 kg).
pub fn arm() -> Chain<f64, N> {
    exoskeleton_arm(DEFAULT_BODY.0, DEFAULT_BODY.1).expect("the default arm is valid")
}

/// The paper's controller (gains of §4, 128 units over q) on the default arm.
pub fn rbfnn_dob() -> Rbf {
    Rbf::with_default_network(arm(), RbfnnDobGains::paper(), RbfInput::Q)
        .expect("the paper's gains are valid")
}

/// The periodic reference of the paper's periodic experiment.
pub fn reference() -> MultiSine<f64, N, 2> {
    periodic_reference()
}

/// One seeded operating point: a state inside the joint limits (|q̇| ≤ 1 rad/s), the reference
/// near it, and a torque inside the effort limits.
#[derive(Debug, Clone, Copy)]
pub struct Point {
    /// Plant state.
    pub state: State<f64, N>,
    /// Reference at the same time.
    pub reference: Reference<f64, N>,
    /// A joint torque, N·m.
    pub tau: SVector<f64, N>,
    /// Time, s.
    pub t: f64,
}

/// [`INPUTS`] seeded operating points along the periodic reference, perturbed.
pub fn points() -> Vec<Point> {
    let chain = arm();
    let traj = reference();
    let mut rng = Rng::new(SEED);
    (0..INPUTS)
        .map(|k| {
            let t = 10.0 * k as f64 / INPUTS as f64;
            let r = traj.sample(t);
            let q = SVector::from_fn(|i, _| {
                let j = chain.joints().get(i).map(|j| j.limits);
                let (lo, hi) = j.map_or((-1.0, 1.0), |l| (l.lower, l.upper));
                (r.q.get(i).copied().unwrap_or(0.0) + rng.range(-0.05, 0.05)).clamp(lo, hi)
            });
            let qd = SVector::from_fn(|_, _| rng.range(-1.0, 1.0));
            let tau = SVector::from_fn(|i, _| {
                let e = chain.joints().get(i).map_or(1.0, |j| j.limits.effort);
                rng.range(-0.5 * e, 0.5 * e)
            });
            Point { state: State { q, qd }, reference: r, tau, t }
        })
        .collect()
}

/// A seeded chain of `NJ` joints for the scaling benchmarks: links of 0.1–0.35 m along random
/// directions, masses 0.2–3 kg, physical inertias, axes along ±x, ±y or ±z (as in exoskeletons
/// and the default arm), the default arm's joint limits pattern (±2.5 rad, 4 rad/s, 40 N·m).
pub fn seeded_chain<const NJ: usize>(seed: u64) -> Chain<f64, NJ> {
    let mut rng = Rng::new(seed);
    let joints = core::array::from_fn(|_| {
        let k = ((rng.uniform() * 3.0) as usize).min(2);
        let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
        let axis = Vector3::from_fn(|i, _| if i == k { sign } else { 0.0 });
        let dir = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let len = rng.range(0.1, 0.35);
        let origin = dir.try_normalize(1e-9).unwrap_or(Vector3::z()) * len;
        let s = Vector3::new(rng.range(0.001, 0.02), rng.range(0.001, 0.02), rng.range(0.001, 0.02));
        let moments = Vector3::repeat(s.sum()) - s;
        Joint {
            origin_xyz: origin,
            origin_rpy: Vector3::zeros(),
            axis,
            mass: rng.range(0.2, 3.0),
            com: origin * 0.5,
            inertia: Matrix3::from_diagonal(&moments),
            limits: Limits { lower: -2.5, upper: 2.5, velocity: 4.0, effort: 40.0 },
            friction: Friction { viscous: 0.1, coulomb: 0.1, coulomb_velocity: 0.05 },
        }
    });
    Chain::new(joints, Vector3::new(0.0, 0.0, -9.81)).expect("a seeded chain is valid")
}

/// Seeded states (|q| ≤ 2 rad, |q̇| ≤ 1 rad/s) and torques (≤ 10 N·m) for an `NJ`-joint chain.
pub fn seeded_points<const NJ: usize>(seed: u64) -> Vec<(State<f64, NJ>, SVector<f64, NJ>)> {
    let mut rng = Rng::new(seed);
    (0..INPUTS)
        .map(|_| {
            let q = SVector::from_fn(|_, _| rng.range(-2.0, 2.0));
            let qd = SVector::from_fn(|_, _| rng.range(-1.0, 1.0));
            let tau = SVector::from_fn(|_, _| rng.range(-10.0, 10.0));
            (State { q, qd }, tau)
        })
        .collect()
}
