//! exo-sim's integration tests, one binary (issue 30, item 7): each file a module, as nalgebra's
//! tests/lib.rs does, so that the crate and its dependencies are linked and its generic code
//! instantiated once for all of them instead of once per file. Run one file's tests with
//! `cargo test -p exo-sim --test integration FILE::`.

mod coupled_run;
mod friction_plant;
mod hardware;
mod harness;
mod modes;
