//! URDF import and export of exo's arm models (`exo_core::Chain`).
//!
//! [`parse_urdf`] reads a URDF (file path or XML string) into a [`ChainDescription`]: joint
//! names and the parameters of each joint and link (`exo_core::Joint`, the plant of the paper's
//! eq. (1)), for any joint count from [`MIN_JOINTS`] to [`MAX_JOINTS`];
//! [`ChainDescription::to_chain`] makes the validated `Chain<f64, N>`. [`to_urdf`] writes one
//! back, byte-identical to what exo's Python `to_urdf` wrote.
//!
//! # Conventions
//!
//! Joint i's frame sits in its parent link's frame at `<origin xyz rpy>` with
//! R = Rz(yaw)·Ry(pitch)·Rx(roll), then turns by q_i about the unit `<axis>`. exo stores each
//! link's centre of mass and its inertia about the centre of mass in the joint frame, so an
//! `<inertial><origin rpy>` rotation is applied on import (I = R I_urdf Rᵀ). What URDF cannot
//! say is written in the exo namespace ([`EXO_NAMESPACE`]), which other URDF parsers ignore:
//! `<exo:friction coulomb_velocity>` in a `<joint>` (tanh smoothing velocity of the Coulomb
//! friction, rad/s, default `exo_core::COULOMB_VELOCITY`) and `<exo:gravity xyz>` in `<robot>`
//! (m/s², default (0, 0, −9.81)). `<dynamics damping friction>` are the viscous and Coulomb
//! coefficients.
//!
//! # Import rules
//!
//! * The chain runs from `base_link` (default: the root link, the one link that is no joint's
//!   child) to `tip_link` (default: the end of the chain; where it branches after a moving
//!   joint — a hand, a gripper — the branching link, with a warning listing the leaf links; a
//!   branch before any moving joint is an error listing them).
//!   Links and joints branching off the chain before the tip are ignored, whatever their type,
//!   and so is their mass.
//! * `fixed` joints (and joints named in `locked`, at their locked position) are merged: their
//!   transform is composed into the next joint's origin, and the links they carry are merged
//!   (parallel-axis theorem) into the moving link before them; links before the first moving
//!   joint belong to the fixed base and their mass is dropped.
//! * Everything beyond `tip_link` moves with it and is merged into the last moving link, as a
//!   reduced model with those joints locked: links on fixed joints as they are, links past a
//!   revolute, continuous or prismatic joint at that joint's `locked` value or at 0 (floating
//!   and planar joints, and `<mimic>`, at their zero). [`import_text`] lists every merged link
//!   and its mass ([`MergedLink`]).
//! * A link without `<inertial>` is massless (as urdfdom and pinocchio read it). A joint that
//!   then moves no inertia at all (its link and every link after it massless) makes M(q)
//!   singular: `Chain::new` refuses it, naming the joint.
//! * `revolute` joints need a `<limit>` with lower < upper, velocity > 0 and effort > 0 and a
//!   non-zero axis (absent `<axis>`: (1, 0, 0)). `continuous` joints need `<limit velocity
//!   effort>` and take their range from `limits`, or [`CONTINUOUS_RANGE`] (−π, π) with a warning
//!   ([`Imported::warnings`]); `limits` also overrides a revolute joint's range. `prismatic`,
//!   `floating`, `planar` and `<mimic>` joints inside the chain are errors (lock them or pick
//!   another tip).
//! * xacro files (a `.xacro` suffix, or an element in the xacro namespace or with the `xacro:`
//!   prefix, found in the parsed tree: comments and CDATA that mention `<xacro:` do not count)
//!   are refused ("expand it with xacro first"); visual, collision (also `package://` meshes),
//!   `<transmission>`, `<gazebo>` and other elements are ignored.
//! * A document type declaration (`<!DOCTYPE>`) is read only when it declares no entity: entity
//!   expansion is unbounded (a 253 kB file can expand to 5 GB), and URDF needs none. The XML
//!   tree is capped at [`NODES_LIMIT`] nodes, so a file of up to 10 MB stays within about
//!   20× its size in memory.
//!
//! Every problem is a [`UrdfError`] naming the file (or "URDF string"), the element and its line.
//!
//! The XML is read with `roxmltree` rather than a URDF crate: `urdf-rs` fills in defaults (an
//! absent `<inertial>` or limit attribute cannot be told from zero), drops the `exo:` elements
//! and reports no lines, so it could not keep these rules and messages.

mod description;
mod error;
mod export;
mod import;
mod imported;
mod rotation;
mod source;

pub use description::{param_shape, ChainDescription, EXO_NAMESPACE, MAX_JOINTS, MIN_JOINTS, PARAM_KEYS};
pub use error::{Result, UrdfError};
pub use export::to_urdf;
pub use import::{import_text, parse_text, parse_urdf, ImportOptions, CONTINUOUS_RANGE};
pub use imported::{Imported, MergedLink};
pub use rotation::{axis_angle, matrix_to_rpy, rpy_to_matrix};
pub use source::{py_float, Text, NODES_LIMIT, STRING_LABEL, XACRO_NAMESPACES};
