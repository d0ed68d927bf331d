//! Why a part of a run could not be made or run with the joint count it was given.

use exo_core::Error;

use crate::gains::BuildError;

/// The most joints a build can hold (feature `joints-8`).
pub const MAX_JOINTS: usize = 8;

/// The joint counts this build of exo-sim holds (its cargo features `joints-1` … `joints-8`).
pub fn compiled_joint_counts() -> Vec<usize> {
    [
        cfg!(feature = "joints-1"),
        cfg!(feature = "joints-2"),
        cfg!(feature = "joints-3"),
        cfg!(feature = "joints-4"),
        cfg!(feature = "joints-5"),
        cfg!(feature = "joints-6"),
        cfg!(feature = "joints-7"),
        cfg!(feature = "joints-8"),
    ]
    .iter()
    .zip(1..)
    .filter_map(|(on, n)| on.then_some(n))
    .collect()
}

/// Why a run-time part could not be made or a run could not start.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyError {
    /// A joint count this build does not hold (0, more than [`MAX_JOINTS`], or its feature off).
    NotCompiled {
        /// The count asked for.
        joints: usize,
    },
    /// A slice of the wrong length.
    Length {
        /// The argument.
        name: &'static str,
        /// Its expected length (the joint count).
        expected: usize,
        /// Its length.
        got: usize,
    },
    /// Two parts of one run with different joint counts.
    Mismatch {
        /// The part that does not fit.
        part: &'static str,
        /// The plant's joint count.
        expected: usize,
        /// The part's.
        got: usize,
    },
    /// A part built elsewhere that this layer cannot take back to its typed form.
    Foreign {
        /// The part.
        part: &'static str,
    },
    /// A gain or setting refused while building a part.
    Build(BuildError),
    /// The hardware's settings refused.
    Hardware(String),
    /// The core refused a part or the run.
    Core(Error),
}

impl core::fmt::Display for AnyError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NotCompiled { joints } if (1..=MAX_JOINTS).contains(joints) => {
                let have =
                    compiled_joint_counts().iter().map(usize::to_string).collect::<Vec<_>>().join(", ");
                write!(
                    f,
                    "joints: this build of exo-sim has no {joints}-joint arm (cargo feature `joints-{joints}` is off; built with {})",
                    if have.is_empty() { "none".to_string() } else { have }
                )
            }
            Self::NotCompiled { joints } => {
                write!(f, "joints: expected 1 to {MAX_JOINTS} revolute joints, got {joints}")
            }
            Self::Length { name, expected, got } => {
                write!(f, "{name}: expected {expected} values, got {got}")
            }
            Self::Mismatch { part, expected, got } => {
                write!(f, "{part}: expected a part for the plant's {expected} joints, got one for {got}")
            }
            Self::Foreign { part } => {
                write!(f, "{part}: expected a part made by exo_sim::any, got another type")
            }
            Self::Build(e) => write!(f, "{e}"),
            Self::Hardware(e) => write!(f, "hardware: {e}"),
            Self::Core(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for AnyError {}

impl From<BuildError> for AnyError {
    fn from(e: BuildError) -> Self {
        Self::Build(e)
    }
}

impl From<Error> for AnyError {
    fn from(e: Error) -> Self {
        Self::Core(e)
    }
}
