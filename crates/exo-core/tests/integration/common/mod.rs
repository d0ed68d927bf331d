//! Helpers shared by the integration tests (declared once in main.rs; each test module takes
//! it with `use crate::common;` and uses what it needs, hence the `dead_code` allowance).
#![allow(dead_code, clippy::unwrap_used)]

use exo_core::{
    exoskeleton_arm, simulate, Chain, Controller, Disturbance, Sample, SimConfig, SimOutcome, State,
    Trajectory,
};
use nalgebra::RealField;

/// The default exoskeleton arm (1.75 m, 75 kg user) every test bench runs on.
pub fn arm() -> Chain<f64, 4> {
    exoskeleton_arm(1.75, 75.0).unwrap()
}

/// [`simulate`] from rest at the reference's starting position, `on_step` called with every
/// sample; panics (fails the test) if the run is refused.
pub fn simulate_from_rest<T: RealField + Copy, const N: usize>(
    plant: &Chain<T, N>,
    ctrl: &mut impl Controller<T, N>,
    dist: &mut impl Disturbance<T, N>,
    traj: &impl Trajectory<T, N>,
    config: &SimConfig<T>,
    on_step: impl FnMut(&Sample<T, N>) -> bool,
) -> SimOutcome<T, N> {
    let initial = State::at_rest(traj.sample(T::zero()).q);
    simulate(plant, ctrl, dist, traj, initial, config, on_step).unwrap()
}
