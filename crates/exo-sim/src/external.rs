//! [`External`]: what the harness needs of a controller or disturbance defined outside exo
//! (e.g. a Python object in the binding), whatever its role.

use std::any::Any;

/// A part of a run defined outside exo. With `Controller` it is a [`crate::CustomController`],
/// with `Disturbance` a [`crate::CustomDisturbance`] (both are implemented for every such type).
pub trait External: Send {
    /// True when calling it needs the caller's interpreter lock (the run cannot release it).
    fn needs_gil(&self) -> bool;
    /// The part as `Any`, to reach its own type after the run (e.g. a kept error).
    fn as_any_mut(&mut self) -> &mut dyn Any;
    /// The first failure it kept while running (e.g. a Python exception's message), which a
    /// recording gives as the run's reason; None by default.
    fn failure(&self) -> Option<String> {
        None
    }
}
