//! exo-mcap's integration tests, one binary (issue 30, item 7): each file a module, as nalgebra's
//! tests/lib.rs does, so that the crate and its dependencies are linked and its generic code
//! instantiated once for all of them instead of once per file. Run one file's tests with
//! `cargo test -p exo-mcap --test integration FILE::`.
//! Kept as their own binary: live_limits (see each file).

mod integrity;
mod joint_states;
mod layout;
mod live;
mod precision;
mod roundtrip;
mod scene;
mod time;
