//! What an import gives besides the chain: the links merged into it and the warnings.

use crate::description::ChainDescription;

/// A link of the URDF whose mass was merged into a moving link of the chain: one carried by a
/// `fixed` (or locked) joint of the chain, or one beyond `tip_link` (fixed joints, and movable
/// joints taken at their `locked` value or at 0), combined exactly (total mass, common centre of
/// mass, parallel-axis theorem in the joint's frame) as a reduced model with those joints locked.
#[derive(Debug, Clone, PartialEq)]
pub struct MergedLink {
    /// The URDF link's name.
    pub link: String,
    /// Its mass, kg (0 for a link without `<inertial>`).
    pub mass: f64,
    /// The joint of the chain whose link it was merged into.
    pub into: String,
    /// Whether it lies beyond `tip_link` (rather than on the chain, after a fixed joint).
    pub beyond_tip: bool,
}

/// A URDF import: the chain, the links merged into it (base-to-tip, then beyond the tip, in
/// document order) and the warnings of the import (e.g. a continuous joint given the default
/// range), each a full message naming the file, the element and its line.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The chain.
    pub chain: ChainDescription,
    /// The links merged into the chain's moving links.
    pub merged: Vec<MergedLink>,
    /// Warnings of the import (the chain loads, but something was assumed).
    pub warnings: Vec<String>,
}
