//! The chain description: what a URDF import gives, with a run-time joint count.

use exo_core::{Chain, Friction, Joint, Limits, Matrix3, Vector3};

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

/// The shape of the parameter array `key` (one of [`PARAM_KEYS`]) of a chain of `n` joints.
pub fn param_shape(key: &str, n: usize) -> Vec<usize> {
    match key {
        "origin_xyz" | "origin_rpy" | "axis" | "com" => vec![n, 3],
        "inertia" => vec![n, 3, 3],
        "gravity" => vec![3],
        _ => vec![n],
    }
}

impl ChainDescription {
    /// A chain from its parameter arrays: `get(key, shape)` gives the row-major values of the
    /// array `key` of [`PARAM_KEYS`], exactly `shape` (checked by the caller, who names the
    /// argument in its errors). The joints are not validated (see [`Self::to_chain`]).
    pub fn from_arrays<E>(
        names: Vec<String>,
        mut get: impl FnMut(&str, &[usize]) -> core::result::Result<Vec<f64>, E>,
    ) -> core::result::Result<Self, E> {
        let n = names.len();
        let mut a = |key: &str| get(key, &param_shape(key, n));
        let (xyz, rpy, axis, mass, com, inertia) =
            (a("origin_xyz")?, a("origin_rpy")?, a("axis")?, a("mass")?, a("com")?, a("inertia")?);
        let (lower, upper, velocity, effort) = (a("lower")?, a("upper")?, a("velocity")?, a("effort")?);
        let (viscous, coulomb, cvel, gravity) =
            (a("viscous")?, a("coulomb")?, a("coulomb_velocity")?, a("gravity")?);
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
        let v3 = |v: &[f64], i: usize| Vector3::new(at(v, 3 * i), at(v, 3 * i + 1), at(v, 3 * i + 2));
        let joints = (0..n)
            .map(|i| Joint {
                origin_xyz: v3(&xyz, i),
                origin_rpy: v3(&rpy, i),
                axis: v3(&axis, i),
                mass: at(&mass, i),
                com: v3(&com, i),
                // Row-major 3x3 block i.
                inertia: Matrix3::from_fn(|r, c| at(&inertia, 9 * i + 3 * r + c)),
                limits: Limits {
                    lower: at(&lower, i),
                    upper: at(&upper, i),
                    velocity: at(&velocity, i),
                    effort: at(&effort, i),
                },
                friction: Friction {
                    viscous: at(&viscous, i),
                    coulomb: at(&coulomb, i),
                    coulomb_velocity: at(&cvel, i),
                },
            })
            .collect();
        Ok(Self { names, joints, gravity: v3(&gravity, 0) })
    }

    /// The parameter arrays `(key, shape, row-major values)`, in the order of [`PARAM_KEYS`].
    pub fn arrays(&self) -> Vec<(&'static str, Vec<usize>, Vec<f64>)> {
        let j = &self.joints;
        let rows =
            |f: fn(&Joint<f64>) -> Vector3<f64>| j.iter().flat_map(|x| f(x).as_slice().to_vec()).collect();
        let col = |f: fn(&Joint<f64>) -> f64| j.iter().map(f).collect();
        PARAM_KEYS
            .iter()
            .map(|&key| {
                let values: Vec<f64> = match key {
                    "origin_xyz" => rows(|x| x.origin_xyz),
                    "origin_rpy" => rows(|x| x.origin_rpy),
                    "axis" => rows(|x| x.axis),
                    "mass" => col(|x| x.mass),
                    "com" => rows(|x| x.com),
                    // Row-major: the transpose's column-major storage.
                    "inertia" => j.iter().flat_map(|x| x.inertia.transpose().as_slice().to_vec()).collect(),
                    "lower" => col(|x| x.limits.lower),
                    "upper" => col(|x| x.limits.upper),
                    "velocity" => col(|x| x.limits.velocity),
                    "effort" => col(|x| x.limits.effort),
                    "viscous" => col(|x| x.friction.viscous),
                    "coulomb" => col(|x| x.friction.coulomb),
                    "coulomb_velocity" => col(|x| x.friction.coulomb_velocity),
                    _ => self.gravity.as_slice().to_vec(),
                };
                (key, param_shape(key, self.len()), values)
            })
            .collect()
    }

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
