//! exo-core's integration tests, one binary (issue 30, item 7): each file a module, as nalgebra's
//! tests/lib.rs does, so that the crate and its dependencies are linked and its generic code
//! instantiated once for all of them instead of once per file. Run one file's tests with
//! `cargo test -p exo-core --test integration FILE::`.

mod actuator_faults;
mod baselines_sim;
mod common;
mod coupled;
mod dynamics;
mod faults;
mod faults2;
mod faults3;
mod fit;
mod fuzz_controllers;
mod hardware;
mod human;
mod lints;
mod modes;
mod rbf_observer;
mod trajectories;
