//! The joint count at run time: every part of a run behind a trait object that takes and gives
//! slices ([`Arm`], [`Controller`], [`Reference`], [`Disturbance`], [`Hardware`]), implemented
//! once, generically over `N`, for the typed parts of exo-sim.
//!
//! Each concept has one constructor ([`arm`], [`controller`], [`reference`], [`disturbance`],
//! [`hardware`]) and it holds the only `match` on the joint count, written by one macro
//! (`with_joints!`) over the counts this build holds (cargo features `joints-1` … `joints-8`, all
//! by default): a count not compiled in is an [`AnyError::NotCompiled`] naming the count and the
//! feature. [`run`] checks every part's count once ([`RunSpec::joints`]) and calls the typed
//! [`crate::run`]`::<N>`; [`RunSpec::visit`] hands the typed spec to any generic code (e.g. a
//! recorder typed by `N`, until it takes slices).
//!
//! The typed API (`RunSpec<N>`, `AnyController<N>`, …) is unchanged: this layer is a front end
//! over it, for callers that learn the joint count from a file (the `record` example).

mod arm;
mod controller;
mod custom;
mod disturbance;
mod error;
mod fit;
mod hardware;
mod modes;
mod reference;
mod run;
mod safety;

pub use arm::{arm, Arm};
pub use controller::{controller, fitted, pid, tuned_pid_gains, Controller, ControllerSpec, RBF_UNITS};
pub use custom::{custom_controller, custom_disturbance, SliceController, SliceDisturbance};
pub use disturbance::{
    active_assisted, disturbance, disturbance_for_joints, scaled, sum, Disturbance, DisturbanceSpec,
};
pub use error::{compiled_joint_counts, AnyError, MAX_JOINTS};
pub use fit::{fitted_gains_through, hardware_margins, stability_margins, Margins};
pub use hardware::{hardware, Hardware};
pub use modes::{effort, modal_controller, mode, set_mode, voluntary_patient, ModeSpec, MODE_NAMES};
pub use reference::{reference, samples, Reference, ReferenceSpec};
pub use run::{run, run_batch, RunOutput, RunParts, RunSpec, WithJoints};
pub use safety::{Gains, Network, SafetyState, Threshold};

/// `with_joints!(n, N => body)`: `body` (an expression of type `Result<_, AnyError>`) with `N` a
/// `const usize` equal to `n`, for every count compiled in; any other `n` gives
/// [`AnyError::NotCompiled`]. The one `match` on the joint count of the crate: every
/// constructor of this module goes through it.
macro_rules! with_joints {
    ($n:expr, $N:ident => $body:expr) => {
        match $n {
            #[cfg(feature = "joints-1")]
            1 => {
                const $N: usize = 1;
                $body
            }
            #[cfg(feature = "joints-2")]
            2 => {
                const $N: usize = 2;
                $body
            }
            #[cfg(feature = "joints-3")]
            3 => {
                const $N: usize = 3;
                $body
            }
            #[cfg(feature = "joints-4")]
            4 => {
                const $N: usize = 4;
                $body
            }
            #[cfg(feature = "joints-5")]
            5 => {
                const $N: usize = 5;
                $body
            }
            #[cfg(feature = "joints-6")]
            6 => {
                const $N: usize = 6;
                $body
            }
            #[cfg(feature = "joints-7")]
            7 => {
                const $N: usize = 7;
                $body
            }
            #[cfg(feature = "joints-8")]
            8 => {
                const $N: usize = 8;
                $body
            }
            n => Err($crate::any::AnyError::NotCompiled { joints: n }),
        }
    };
}
pub(crate) use with_joints;

/// Generic code run for a joint count known at run time ([`for_joints`]), for the crates built
/// on this one (e.g. exo-mcap's recorder) that keep a typed part of their own.
pub trait ForJoints {
    /// What it gives back.
    type Output;
    /// Runs for `N` joints.
    fn call<const N: usize>(self) -> Self::Output;
}

/// `f` called for `N = joints` ([`ForJoints::call`]), through the crate's one `match` on the
/// joint count: [`AnyError::NotCompiled`] for a count not compiled in.
pub fn for_joints<F: ForJoints>(joints: usize, f: F) -> Result<F::Output, AnyError> {
    with_joints!(joints, N => Ok(f.call::<N>()))
}

/// Checks that `values` has `joints` entries (`name` in the message).
pub(crate) fn check_len(name: &'static str, values: &[f64], joints: usize) -> Result<(), AnyError> {
    if values.len() == joints {
        Ok(())
    } else {
        Err(AnyError::Length { name, expected: joints, got: values.len() })
    }
}

/// `values` as a vector of `N` joints (`name` in the message).
pub(crate) fn vector<const N: usize>(
    name: &'static str,
    values: &[f64],
) -> Result<exo_core::SVector<f64, N>, AnyError> {
    check_len(name, values, N)?;
    Ok(exo_core::SVector::from_column_slice(values))
}

/// Writes `v` into `out`, which must have `N` entries (`name` in the message).
pub(crate) fn write<const N: usize>(
    name: &'static str,
    v: &exo_core::SVector<f64, N>,
    out: &mut [f64],
) -> Result<(), AnyError> {
    check_len(name, out, N)?;
    out.copy_from_slice(v.as_slice());
    Ok(())
}
