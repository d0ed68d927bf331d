//! exo-sim: the closed loop of exo-core run as plain Rust data, for any joint count `N`.
//!
//! A [`RunSpec`] holds the plant, a controller ([`AnyController`]), a disturbance
//! ([`DisturbanceSource`]), a reference ([`ReferenceSource`]), the initial state and the
//! [`exo_core::SimConfig`]; [`run`] / [`run_with`] execute it and return a [`RunOutput`] with
//! the per-step [`Record`]; [`run_batch`] runs many on a rayon pool, results in input order.
//!
//! The per-step quantities are defined once, in [`STEP_FIELDS`]: the [`Record`], the MCAP
//! writer and reader (crate exo-mcap) and the Python binding's field list are built from it.
//!
//! [`any`] is the same run with the joint count known at run time (read from a URDF): each part
//! behind a trait object taking slices, one constructor per part, one `match` on the count.
//!
//! Controllers, disturbances and references written elsewhere (e.g. Python callbacks in the
//! binding) plug in through [`CustomController`], [`CustomDisturbance`] and
//! [`ReferenceSource::Samples`], without exo-sim knowing where they come from.

pub mod any;
mod checks;
mod controller;
mod coupled;
mod disturbance;
mod errors;
mod external;
mod gains;
pub mod hardware;
mod modes;
mod named_gains;
pub mod names;
mod record;
mod reference;
mod run;
pub mod safety;
mod schema;
mod status;

pub use checks::{positive, positive_quantity};
pub use controller::{AdaptiveController, AnyController, BuiltinController, CustomController};
pub use coupled::{
    paper_patient, run_coupled, run_coupled_batch, CoupledRecord, CoupledRunOutput, CoupledRunSpec,
    HUMAN_OF_DEVICE,
};
pub use disturbance::{CustomDisturbance, DisturbanceModel, DisturbanceSource, DisturbanceSpec, HumanModel};
pub use errors::{explain, ErrorClass};
pub use external::External;
pub use gains::{
    observer_sign, rbf_input, tuned_pid_gains, BuildError, ComputedTorqueConfig, Gain, PidConfig,
    RbfnnDobConfig,
};
pub use named_gains::{fitted_gains, fitted_gains_through, gains_of, NamedGains};
pub use record::{
    bytes_per_step, bytes_per_step_for, check_batch_record_size, check_batch_record_size_for,
    check_record_size, check_record_size_for, record_bytes, Record, MAX_RECORD_BYTES,
};
pub use reference::{
    check_increasing, check_terms, check_via_points, BuiltinReference, ReferenceSource, ReferenceSpec,
    SampledData, Samples, MAX_TERMS, MAX_VIA_POINTS,
};
pub use run::{run, run_batch, run_with, BatchError, RunOutput, RunSpec};
pub use schema::{field, field_index, FieldShape, FieldSource, FieldSpec, Step, FIELD_COUNT, STEP_FIELDS};
pub use status::{controller_reason, describe_status, StatusInfo};
