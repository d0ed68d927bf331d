//! The chain description: what a URDF import gives, with a run-time joint count.

use exo_core::{Chain, Joint, Vector3};

use crate::error::{Result, UrdfError};

/// Fewest joints a chain may have.
pub const MIN_JOINTS: usize = 1;
/// Most joints a chain may have (the binding compiles each count up to this).
pub const MAX_JOINTS: usize = 8;

/// XML namespace of the exo-specific elements (an identifier, never fetched).
pub const EXO_NAMESPACE: &str = "https://github.com/exo-rehab/exo/urdf";

/// The parameter arrays of a chain, in the order of `exo._core.PARAM_KEYS` / `ArmModel.params()`.
pub const PARAM_KEYS: [&str; 14] = [
    "origin_xyz",
    "origin_rpy",
    "axis",
    "mass",
    "com",
    "inertia",
    "lower",
    "upper",
    "velocity",
    "effort",
    "viscous",
    "coulomb",
    "coulomb_velocity",
    "gravity",
];

/// A serial chain of revolute joints read from a URDF: joint names, one [`Joint`] per joint
/// (the parameters of `crates/exo-core/src/model.rs`, not yet validated as a [`Chain`]) and the
/// gravity acceleration in the base frame (m/s²).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainDescription {
    /// Joint names in chain order, base to tip.
    pub names: Vec<String>,
    /// Joint and link parameters, in chain order.
    pub joints: Vec<Joint<f64>>,
    /// Gravity acceleration in the base frame, m/s² (`<exo:gravity xyz>`; default (0, 0, −9.81)).
    pub gravity: Vector3<f64>,
}

impl ChainDescription {
    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether the chain has no joint (never true for an imported chain).
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The validated `exo_core::Chain` of exactly `N` joints.
    ///
    /// Errors when the joint count is not `N`, or when `Chain::new` rejects a parameter (the
    /// message names the joint).
    pub fn to_chain<const N: usize>(&self) -> Result<Chain<f64, N>> {
        let joints: [Joint<f64>; N] = self.joints.clone().try_into().map_err(|_| {
            UrdfError::new(format!(
                "the URDF chain has {} revolute joints ({}), expected {N}",
                self.len(),
                self.names.join(", ")
            ))
        })?;
        Chain::new(joints, self.gravity).map_err(|e| match e {
            exo_core::Error::InvalidParameter { joint, param } => UrdfError::new(format!(
                "joint {:?} has an invalid parameter ({param:?})",
                self.names.get(joint).map_or("?", |s| s.as_str())
            )),
            other => UrdfError::new(format!("invalid chain: {other}")),
        })
    }
}
