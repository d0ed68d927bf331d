//! The one error type of exo-urdf.

use core::fmt;

/// A URDF that cannot be read, or parameters that cannot be written as one.
///
/// The message names the source (the file path, or "URDF string"), the element
/// (`<joint name="j2"> <limit> (line 7)`) and what is wrong, e.g.
/// `arm.urdf: <joint name="j2"> <limit> (line 7): velocity must be > 0 rad/s, got 0.0`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UrdfError {
    message: String,
}

impl UrdfError {
    /// An error with this full message.
    pub fn new(message: impl Into<String>) -> Self {
        Self { message: message.into() }
    }

    /// The full message.
    pub fn message(&self) -> &str {
        &self.message
    }
}

impl fmt::Display for UrdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for UrdfError {}

/// Result of this crate.
pub type Result<T> = core::result::Result<T, UrdfError>;
