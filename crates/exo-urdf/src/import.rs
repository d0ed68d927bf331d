//! URDF → [`ChainDescription`]: the import rules (see the crate documentation).

use std::cell::RefCell;
use std::collections::{HashMap, HashSet};

use exo_core::{Friction, Joint, Limits, Matrix3, Vector3, COULOMB_VELOCITY, STANDARD_GRAVITY};
use roxmltree::Node;

use crate::description::{ChainDescription, EXO_NAMESPACE, MAX_JOINTS, MIN_JOINTS};
use crate::error::{Result, UrdfError};
use crate::imported::{Imported, MergedLink};
use crate::rotation::{axis_angle, matrix_to_rpy, rpy_to_matrix};
use crate::source::{child, child_ns, children, py_float, py_str, Source, Text};

/// How to pick and reduce the chain out of a URDF tree.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportOptions {
    /// First link of the chain (fixed base); default: the tree's root link.
    pub base_link: Option<String>,
    /// Last link of the chain; default: the end of the chain below `base_link`, which must not
    /// branch.
    pub tip_link: Option<String>,
    /// Joints frozen at a position (rad, or m for a prismatic joint): joints of the chain, whose
    /// links are merged into the parent link at that position, or movable joints beyond
    /// `tip_link`, merged into the tip at that position instead of 0.
    pub locked: Vec<(String, f64)>,
    /// Position range (lower, upper), rad, for joints of the chain: a `continuous` joint's range
    /// (default [`CONTINUOUS_RANGE`], with a warning), or a `revolute` joint's instead of its
    /// `<limit lower upper>`.
    pub limits: Vec<(String, f64, f64)>,
}

/// The position range of a `continuous` joint not given one in `limits`, rad: one turn about
/// its zero, as a joint that "turns freely" is usually meant to be used. The import warns about it
/// (a device's cabling or a patient's arm rarely allows a full turn).
pub const CONTINUOUS_RANGE: (f64, f64) = (-core::f64::consts::PI, core::f64::consts::PI);

/// Mass (kg), centre of mass (m) and inertia about it (kg·m²), all in one frame.
#[derive(Debug, Clone, Copy)]
struct Body {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

impl Body {
    /// No mass (a link without `<inertial>`, as urdfdom and pinocchio read it).
    const ZERO: Self = Self {
        mass: 0.0,
        com: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// `self` seen from a frame in which its own frame has rotation `rot` and origin `pos`.
    fn moved(self, rot: &Matrix3<f64>, pos: &Vector3<f64>) -> Self {
        Self { mass: self.mass, com: rot * self.com + pos, inertia: rot * self.inertia * rot.transpose() }
    }

    /// Two bodies (in one frame) as one: total mass, common centre of mass, parallel-axis theorem.
    fn combine(self, other: Self) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Self { mass, com: self.com, inertia: self.inertia + other.inertia };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |b: &Self| {
            let d = b.com - com;
            b.inertia + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * b.mass
        };
        Self { mass, com, inertia: shift(&self) + shift(&other) }
    }
}

// Every number read by `Source::floats` is finite, so plain comparisons below are exact tests.

/// Why a joint type is refused inside the chain.
fn rejected(kind: &str) -> Option<&'static str> {
    match kind {
        "prismatic" => Some(
            "exo models revolute joints only; lock it (locked={JOINT: position}) or pick another tip_link",
        ),
        "floating" => Some("exo models a fixed-base chain of revolute joints only"),
        "planar" => Some("exo models revolute joints only"),
        _ => None,
    }
}

/// One `<joint>` of the tree.
struct TreeJoint<'a, 'i> {
    node: Node<'a, 'i>,
    name: &'a str,
    child: &'a str,
}

/// Reads a URDF file path or XML string (see [`Text::from_path_or_xml`]) with `options`.
pub fn parse_urdf(source: &str, options: &ImportOptions) -> Result<ChainDescription> {
    parse_text(&Text::from_path_or_xml(source)?, options)
}

/// Reads a URDF [`Text`] with `options`.
pub fn parse_text(text: &Text, options: &ImportOptions) -> Result<ChainDescription> {
    import_text(text, options).map(|imported| imported.chain)
}

/// Reads a URDF [`Text`] with `options`: the chain, the links merged into it and the warnings.
pub fn import_text(text: &Text, options: &ImportOptions) -> Result<Imported> {
    let src = Source::parse(text)?;
    let import = Import { src: &src, options, merged: RefCell::default(), warnings: RefCell::default() };
    let chain = import.run()?;
    Ok(Imported { chain, merged: import.merged.take(), warnings: import.warnings.take() })
}

struct Import<'s, 'a> {
    src: &'s Source<'a>,
    options: &'s ImportOptions,
    merged: RefCell<Vec<MergedLink>>,
    warnings: RefCell<Vec<String>>,
}

impl<'s, 'a> Import<'s, 'a> {
    fn fail(&self, el: Node<'_, '_>, msg: &str, owner: Option<Node<'_, '_>>) -> UrdfError {
        self.src.fail(el, msg, owner)
    }

    fn run(&self) -> Result<ChainDescription> {
        let src = self.src;
        let robot = src.root();

        let mut link_order: Vec<&str> = Vec::new();
        let mut links: HashMap<&str, Node<'_, '_>> = HashMap::new();
        for link in children(robot, "link") {
            let name = link.attribute("name").filter(|n| !n.is_empty());
            let Some(name) = name else { return Err(self.fail(link, "missing attribute 'name'", None)) };
            if links.insert(name, link).is_some() {
                return Err(self.fail(link, "duplicate link name", None));
            }
            link_order.push(name);
        }

        let mut joint_names: HashSet<&str> = HashSet::new();
        let mut parent_of: HashMap<&str, usize> = HashMap::new(); // child link -> joint
        let mut kids: HashMap<&str, Vec<usize>> = HashMap::new(); // parent link -> joints
        let mut joints: Vec<TreeJoint<'_, '_>> = Vec::new();
        for joint in children(robot, "joint") {
            let name = joint.attribute("name").filter(|n| !n.is_empty());
            let Some(name) = name else { return Err(self.fail(joint, "missing attribute 'name'", None)) };
            if !joint_names.insert(name) {
                return Err(self.fail(joint, "duplicate joint name", None));
            }
            let mut ends = [""; 2];
            for (end, slot) in ["parent", "child"].into_iter().zip(ends.iter_mut()) {
                let el = joint.children().find(|c| {
                    c.is_element() && c.tag_name().name() == end && c.tag_name().namespace().is_none()
                });
                let Some(el) = el else { return Err(self.fail(joint, &format!("missing <{end}>"), None)) };
                let Some(link_name) = el.attribute("link") else {
                    return Err(self.fail(el, "missing attribute 'link'", Some(joint)));
                };
                if !links.contains_key(link_name) {
                    return Err(self.fail(
                        el,
                        &format!("link {} is not defined by any <link>", py_str(link_name)),
                        Some(joint),
                    ));
                }
                *slot = link_name;
            }
            let [parent, child_link] = ends;
            if let Some(other) = parent_of.get(child_link).and_then(|&j| joints.get(j)) {
                return Err(self.fail(
                    joint,
                    &format!(
                        "link {} is already the child of joint {}",
                        py_str(child_link),
                        py_str(other.name)
                    ),
                    None,
                ));
            }
            if child_link == parent {
                return Err(self.fail(joint, "parent and child are the same link", None));
            }
            parent_of.insert(child_link, joints.len());
            kids.entry(parent).or_default().push(joints.len());
            joints.push(TreeJoint { node: joint, name, child: child_link });
        }

        if links.is_empty() {
            return Err(self.fail(robot, "no <link>", None));
        }
        let roots: Vec<&str> = link_order.iter().copied().filter(|l| !parent_of.contains_key(l)).collect();
        if roots.len() != 1 {
            let detail = if roots.is_empty() {
                "every link is some joint's child (a kinematic loop)".to_string()
            } else {
                format!("links {} are all roots (no parent joint)", quoted(&roots))
            };
            return Err(self.fail(robot, &format!("the URDF is not one connected chain: {detail}"), None));
        }
        let root = roots.first().copied().unwrap_or_default();

        let known = |arg: &str, name: &str| -> Result<()> {
            if links.contains_key(name) {
                Ok(())
            } else {
                Err(UrdfError::new(format!(
                    "{}: {arg}: no link {} in the URDF; its links are {}",
                    src.label,
                    py_str(name),
                    quoted(&link_order)
                )))
            }
        };
        let base = match &self.options.base_link {
            Some(b) => {
                known("base_link", b)?;
                b.as_str()
            }
            None => root,
        };

        // The chain: the joints from base to tip.
        let mut path: Vec<usize> = Vec::new();
        if let Some(tip) = &self.options.tip_link {
            known("tip_link", tip)?;
            let mut link = tip.as_str();
            let mut seen = HashSet::new();
            while link != base {
                let Some(&j) = parent_of.get(link) else {
                    return Err(UrdfError::new(format!(
                        "{}: tip_link {} is not below base_link {} (the links above it lead to the root {})",
                        src.label,
                        py_str(tip),
                        py_str(base),
                        py_str(link)
                    )));
                };
                if !seen.insert(j) {
                    return Err(UrdfError::new(format!(
                        "{}: kinematic loop above tip_link {}",
                        src.label,
                        py_str(tip)
                    )));
                }
                path.push(j);
                link = joints.get(j).and_then(|tj| parent_name(tj.node)).unwrap_or(base);
            }
            path.reverse();
        } else {
            let mut link = base;
            let mut seen = HashSet::new();
            loop {
                let below = kids.get(link).map_or(&[][..], |v| v.as_slice());
                match below {
                    [] => break,
                    [j] => {
                        if !seen.insert(*j) {
                            return Err(self.fail(
                                links.get(link).copied().unwrap_or(robot),
                                "kinematic loop",
                                None,
                            ));
                        }
                        path.push(*j);
                        link = joints.get(*j).map_or(link, |tj| tj.child);
                    }
                    several => {
                        let listed: Vec<&str> =
                            several.iter().filter_map(|&j| joints.get(j)).map(|j| j.name).collect();
                        let leaves = leaves_below(base, &kids, &joints);
                        let el = links.get(link).copied().unwrap_or(robot);
                        // After a moving joint, a branch is most often a hand or a gripper: the
                        // chain ends at the branching link and everything below it is merged.
                        let moves = |tj: &TreeJoint<'_, '_>| {
                            matches!(tj.node.attribute("type"), Some("revolute" | "continuous"))
                                && self.locked(tj.name).is_none()
                        };
                        if path.iter().filter_map(|&j| joints.get(j)).any(moves) {
                            self.warnings.borrow_mut().push(format!(
                                "{}: {}: the chain branches here (joints {}): without tip_link exo ends the \
                                 chain at this link and merges everything below it into it (the arm's merged \
                                 links); pass tip_link (one of the leaf links {}) for a longer chain",
                                src.label,
                                src.describe(el, None),
                                quoted(&listed),
                                quoted(&leaves)
                            ));
                            break;
                        }
                        return Err(self.fail(
                            el,
                            &format!(
                                "the chain branches: the link is the parent of joints {}; exo imports a serial chain \
                                 only: pass tip_link (one of the leaf links {}) to pick the chain from base_link {} to it, \
                                 or tip_link {} to end the chain here and merge everything below it into it",
                                quoted(&listed),
                                quoted(&leaves),
                                py_str(base),
                                py_str(link)
                            ),
                            None,
                        ));
                    }
                }
            }
        }
        let chain: Vec<&TreeJoint<'_, '_>> = path.iter().filter_map(|&j| joints.get(j)).collect();
        let chain_names: Vec<&str> = chain.iter().map(|j| j.name).collect();
        let tip = chain.last().map_or(base, |j| j.child);
        let beyond = subtree(tip, &kids, &joints);
        let beyond_names: Vec<&str> = beyond.iter().filter_map(|&j| joints.get(j)).map(|j| j.name).collect();
        self.check_option_names(&chain_names, &beyond_names)?;

        let mut names: Vec<String> = Vec::new();
        let mut out: Vec<Joint<f64>> = Vec::new();
        let mut bodies: Vec<Body> = Vec::new();
        // Pose of the current attachment frame in the frame of the last moving joint (or the
        // base), and whether any fixed (or locked) joint has been composed into it.
        let (mut pending_rot, mut pending_pos, mut composed) = (Matrix3::identity(), Vector3::zeros(), false);
        for tj in chain {
            let joint = tj.node;
            let jname = tj.name;
            let child_link = links.get(tj.child).copied().unwrap_or(robot);
            let Some(jtype) = joint.attribute("type") else {
                return Err(self.fail(joint, "missing attribute 'type'", None));
            };
            let locked = self.locked(jname);
            let mut range =
                self.options.limits.iter().find(|(n, _, _)| n == jname).map(|(_, lo, hi)| (*lo, *hi));
            if locked.is_some() {
                if !matches!(jtype, "revolute" | "continuous" | "prismatic") {
                    return Err(self.fail(
                        joint,
                        &format!("locked: a {} joint cannot be locked (only revolute, continuous and prismatic joints)", py_str(jtype)),
                        None,
                    ));
                }
            } else {
                if let Some(why) = rejected(jtype) {
                    let why = why.replace("JOINT", &py_str(jname));
                    return Err(self.fail(
                        joint,
                        &format!("unsupported joint type {}: {why}", py_str(jtype)),
                        None,
                    ));
                }
                if !matches!(jtype, "revolute" | "continuous" | "fixed") {
                    return Err(self.fail(
                        joint,
                        &format!(
                            "unknown joint type {} (URDF types: revolute, continuous, prismatic, fixed, floating, planar)",
                            py_str(jtype)
                        ),
                        None,
                    ));
                }
                if let Some(mimic) = child(joint, "mimic") {
                    return Err(self.fail(
                        mimic,
                        &format!(
                            "mimic joints are not supported (every joint is actuated); lock it (locked={{{}: position}}) \
                             or pick another tip_link",
                            py_str(jname)
                        ),
                        Some(joint),
                    ));
                }
            }
            let (xyz, rpy) = self.pose(joint, joint)?;
            let mut rot = rpy_to_matrix(&rpy);
            let mut pos = xyz;

            if jtype == "fixed" || locked.is_some() {
                if let Some(value) = locked {
                    let axis = self.axis(joint)?;
                    self.check_locked_value(joint, jname, jtype, value)?;
                    if jtype == "prismatic" {
                        pos += rot * axis * value;
                    } else {
                        rot *= axis_angle(&axis, value);
                    }
                }
                let child_rot = pending_rot * rot;
                let child_pos = pending_rot * pos + pending_pos;
                // Before the first revolute joint the link is part of the fixed base: dropped.
                if let (Some(last), Some(into)) = (bodies.last_mut(), names.last()) {
                    let body = self.inertial(child_link)?.unwrap_or(Body::ZERO);
                    *last = last.combine(body.moved(&child_rot, &child_pos));
                    self.merged.borrow_mut().push(MergedLink {
                        link: tj.child.to_string(),
                        mass: body.mass,
                        into: into.clone(),
                        beyond_tip: false,
                    });
                }
                (pending_rot, pending_pos, composed) = (child_rot, child_pos, true);
                continue;
            }
            if jtype == "continuous" && range.is_none() {
                range = Some(CONTINUOUS_RANGE);
                self.warnings.borrow_mut().push(format!(
                    "{}: {}: continuous joint without a position range: exo takes [-π, π] rad (one turn \
                     about its zero); give its range with limits={{{}: (lower, upper)}} (exo run/info: \
                     --limits {jname}=LOWER:UPPER)",
                    self.src.label,
                    self.src.describe(joint, None),
                    py_str(jname)
                ));
            }

            // Revolute (or continuous with a range from `limits`).
            let child_rot = pending_rot * rot;
            let child_pos = pending_rot * xyz + pending_pos;
            let (origin_xyz, origin_rpy) =
                if composed { (child_pos, matrix_to_rpy(&child_rot)) } else { (xyz, rpy) };
            let axis = self.axis(joint)?;
            let limits = self.limits(joint, jtype, range)?;
            let friction = self.friction(joint)?;
            // A link without <inertial> is massless (as urdfdom and pinocchio read it); a joint
            // that then moves no inertia at all is refused by `Chain::new`, naming it.
            let body = self.inertial(child_link)?.unwrap_or(Body::ZERO);
            names.push(jname.to_string());
            out.push(Joint {
                origin_xyz,
                origin_rpy,
                axis,
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: Matrix3::zeros(),
                limits,
                friction,
            });
            bodies.push(body);
            (pending_rot, pending_pos, composed) = (Matrix3::identity(), Vector3::zeros(), false);
        }
        // Everything beyond the tip moves with it: merged at the joints' locked values (or 0).
        self.merge_beyond_tip(
            &beyond,
            &joints,
            &links,
            (tip, pending_rot, pending_pos),
            &names,
            &mut bodies,
        )?;
        for (joint, body) in out.iter_mut().zip(&bodies) {
            joint.mass = body.mass;
            joint.com = body.com;
            joint.inertia = body.inertia;
        }

        let mut gravity = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY);
        if let Some(el) = child_ns(robot, EXO_NAMESPACE, "gravity") {
            gravity = src.vector(el, "xyz", robot, None)?;
        }
        // Gravity is given in the root link's frame; the chain's base frame is base_link's.
        // Joints between the root and base_link are taken at their zero position.
        let mut above = Vec::new();
        let mut link = base;
        while let Some(tj) = parent_of.get(link).and_then(|&j| joints.get(j)) {
            if above.len() > joints.len() {
                break; // a loop above base_link; excluded by the single-root check
            }
            above.push(tj.node);
            link = parent_name(tj.node).unwrap_or(root);
        }
        let mut base_rot = Matrix3::identity();
        for joint in above.iter().rev() {
            base_rot *= rpy_to_matrix(&self.pose(*joint, *joint)?.1);
        }
        if !above.is_empty() {
            gravity = base_rot.transpose() * gravity;
        }

        if !(MIN_JOINTS..=MAX_JOINTS).contains(&names.len()) {
            let tip = self
                .options
                .tip_link
                .as_deref()
                .map_or(String::new(), |t| format!(" and tip_link {}", py_str(t)));
            return Err(self.fail(
                robot,
                &format!(
                    "the chain from base_link {}{tip} has {} revolute joints ({}); exo models {MIN_JOINTS} to {MAX_JOINTS}",
                    py_str(base),
                    names.len(),
                    names.join(", ")
                ),
                None,
            ));
        }
        Ok(ChainDescription { names, joints: out, gravity })
    }

    /// Every name in `locked` is a joint of the chain or beyond the tip, every name in `limits`
    /// a joint of the chain, and no joint is in both.
    fn check_option_names(&self, chain: &[&str], beyond: &[&str]) -> Result<()> {
        let label = self.src.label;
        let unknown = |arg: &str, name: &str| {
            UrdfError::new(format!(
                "{label}: {arg}: {} is not a joint of the chain; the chain's joints are {}",
                py_str(name),
                if chain.is_empty() { "none".to_string() } else { quoted(chain) }
            ))
        };
        for (name, value) in &self.options.locked {
            if !chain.contains(&name.as_str()) && !beyond.contains(&name.as_str()) {
                let mut err = unknown("locked", name);
                if !beyond.is_empty() {
                    err = UrdfError::new(format!("{err}, and beyond tip_link {}", quoted(beyond)));
                }
                return Err(err);
            }
            if !value.is_finite() {
                return Err(UrdfError::new(format!(
                    "{label}: locked: the position of {} must be a finite number, got {}",
                    py_str(name),
                    py_float(*value)
                )));
            }
        }
        for (name, lo, hi) in &self.options.limits {
            if !chain.contains(&name.as_str()) {
                return Err(unknown("limits", name));
            }
            if self.options.locked.iter().any(|(n, _)| n == name) {
                return Err(UrdfError::new(format!(
                    "{label}: limits: {} is also locked; give a locked joint no limits",
                    py_str(name)
                )));
            }
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(UrdfError::new(format!(
                    "{label}: limits: the range of {} must be finite numbers (lower, upper) with lower < upper, got ({}, {})",
                    py_str(name),
                    py_float(*lo),
                    py_float(*hi)
                )));
            }
        }
        Ok(())
    }

    /// The `locked` position of joint `name`, if any.
    fn locked(&self, name: &str) -> Option<f64> {
        self.options.locked.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }

    /// Merges the links of the joints `beyond` the tip (a subtree, parents before children) into
    /// the last moving link, whose frame holds the tip link's frame at `tip`: fixed joints as
    /// they are, revolute, continuous and prismatic joints at their `locked` position or 0,
    /// floating and planar joints at their zero; recorded in `self.merged`. Beyond a chain
    /// without moving joint (the fixed base) nothing is merged.
    fn merge_beyond_tip(
        &self,
        beyond: &[usize],
        joints: &[TreeJoint<'_, '_>],
        links: &HashMap<&str, Node<'_, '_>>,
        (tip, tip_rot, tip_pos): (&str, Matrix3<f64>, Vector3<f64>),
        names: &[String],
        bodies: &mut [Body],
    ) -> Result<()> {
        let (Some(last), Some(into)) = (bodies.last_mut(), names.last()) else { return Ok(()) };
        // Pose of each link beyond the tip in the last moving joint's frame.
        let mut frames: HashMap<&str, (Matrix3<f64>, Vector3<f64>)> = HashMap::new();
        frames.insert(tip, (tip_rot, tip_pos));
        for tj in beyond.iter().filter_map(|&j| joints.get(j)) {
            let joint = tj.node;
            let Some(&(parent_rot, parent_pos)) = parent_name(joint).and_then(|p| frames.get(p)) else {
                continue; // not reached: `beyond` lists parents before children
            };
            let Some(jtype) = joint.attribute("type") else {
                return Err(self.fail(joint, "missing attribute 'type'", None));
            };
            let (xyz, rpy) = self.pose(joint, joint)?;
            let mut rot = rpy_to_matrix(&rpy);
            let mut pos = xyz;
            let value = self.locked(tj.name);
            match jtype {
                "fixed" | "floating" | "planar" => {
                    if value.is_some() {
                        return Err(self.fail(
                            joint,
                            &format!(
                                "locked: a {} joint cannot be locked (only revolute, continuous and prismatic joints)",
                                py_str(jtype)
                            ),
                            None,
                        ));
                    }
                }
                "revolute" | "continuous" | "prismatic" => {
                    let value = value.unwrap_or(0.0);
                    if value != 0.0 {
                        self.check_locked_value(joint, tj.name, jtype, value)?;
                    }
                    let axis = self.axis(joint)?;
                    if jtype == "prismatic" {
                        pos += rot * axis * value;
                    } else {
                        rot *= axis_angle(&axis, value);
                    }
                }
                other => {
                    return Err(self.fail(
                        joint,
                        &format!(
                            "unknown joint type {} (URDF types: revolute, continuous, prismatic, fixed, floating, planar)",
                            py_str(other)
                        ),
                        None,
                    ))
                }
            }
            let child_rot = parent_rot * rot;
            let child_pos = parent_rot * pos + parent_pos;
            frames.insert(tj.child, (child_rot, child_pos));
            let body = match links.get(tj.child) {
                Some(link) => self.inertial(*link)?.unwrap_or(Body::ZERO),
                None => Body::ZERO,
            };
            *last = last.combine(body.moved(&child_rot, &child_pos));
            self.merged.borrow_mut().push(MergedLink {
                link: tj.child.to_string(),
                mass: body.mass,
                into: into.clone(),
                beyond_tip: true,
            });
        }
        Ok(())
    }

    /// A locked position inside the joint's `<limit lower upper>` when it has one.
    fn check_locked_value(&self, joint: Node<'_, '_>, name: &str, jtype: &str, value: f64) -> Result<()> {
        let Some(limit) = child(joint, "limit") else { return Ok(()) };
        if jtype == "continuous" || limit.attribute("lower").is_none() || limit.attribute("upper").is_none() {
            return Ok(());
        }
        let lower = self.src.number(limit, "lower", joint, None)?;
        let upper = self.src.number(limit, "upper", joint, None)?;
        if !(lower..=upper).contains(&value) {
            return Err(self.fail(
                limit,
                &format!(
                    "locked: {} = {} is outside the joint's range [{}, {}]",
                    py_str(name),
                    py_float(value),
                    py_float(lower),
                    py_float(upper)
                ),
                Some(joint),
            ));
        }
        Ok(())
    }

    /// xyz and rpy of the `<origin>` child of `el` (identity when absent).
    fn pose(&self, el: Node<'_, '_>, owner: Node<'_, '_>) -> Result<(Vector3<f64>, Vector3<f64>)> {
        let mut origins = children(el, "origin");
        let Some(origin) = origins.next() else { return Ok((Vector3::zeros(), Vector3::zeros())) };
        if let Some(second) = origins.next() {
            return Err(self.fail(second, "more than one <origin>", Some(owner)));
        }
        let xyz = self.src.vector(origin, "xyz", owner, Some([0.0; 3]))?;
        let rpy = self.src.vector(origin, "rpy", owner, Some([0.0; 3]))?;
        Ok((xyz, rpy))
    }

    /// The unit `<axis xyz>` (absent: (1, 0, 0), as the URDF specification says).
    fn axis(&self, joint: Node<'_, '_>) -> Result<Vector3<f64>> {
        let Some(el) = child(joint, "axis") else { return Ok(Vector3::new(1.0, 0.0, 0.0)) };
        let axis = self.src.vector(el, "xyz", joint, None)?;
        let norm = axis.norm();
        if norm <= 1e-12 {
            return Err(self.fail(
                el,
                &format!(
                    "the axis must be a non-zero vector, got {}",
                    py_str(el.attribute("xyz").unwrap_or(""))
                ),
                Some(joint),
            ));
        }
        Ok(if norm != 1.0 { axis / norm } else { axis })
    }

    /// `<limit lower upper velocity effort>`; `range` (from `limits`) replaces lower and upper.
    fn limits(&self, joint: Node<'_, '_>, jtype: &str, range: Option<(f64, f64)>) -> Result<Limits<f64>> {
        let src = self.src;
        let Some(limit) = child(joint, "limit") else {
            let needs = if jtype == "continuous" {
                "<limit velocity effort>"
            } else {
                "<limit lower upper velocity effort>"
            };
            return Err(self.fail(joint, &format!("a {jtype} joint needs a {needs}"), None));
        };
        let mut lower = src.number(limit, "lower", joint, Some(0.0))?;
        let mut upper = src.number(limit, "upper", joint, Some(0.0))?;
        let velocity = src.number(limit, "velocity", joint, None)?;
        let effort = src.number(limit, "effort", joint, None)?;
        if let Some((lo, hi)) = range {
            (lower, upper) = (lo, hi);
        }
        if lower >= upper {
            return Err(self.fail(
                limit,
                &format!("lower ({}) must be < upper ({}) rad", py_float(lower), py_float(upper)),
                Some(joint),
            ));
        }
        if velocity <= 0.0 {
            return Err(self.fail(
                limit,
                &format!("velocity must be > 0 rad/s, got {}", py_float(velocity)),
                Some(joint),
            ));
        }
        if effort <= 0.0 {
            return Err(self.fail(
                limit,
                &format!("effort must be > 0 N·m, got {}", py_float(effort)),
                Some(joint),
            ));
        }
        Ok(Limits { lower, upper, velocity, effort })
    }

    /// `<dynamics damping friction>` and `<exo:friction coulomb_velocity>`.
    fn friction(&self, joint: Node<'_, '_>) -> Result<Friction<f64>> {
        let src = self.src;
        let (mut viscous, mut coulomb) = (0.0, 0.0);
        if let Some(dynamics) = child(joint, "dynamics") {
            viscous = src.number(dynamics, "damping", joint, Some(0.0))?;
            coulomb = src.number(dynamics, "friction", joint, Some(0.0))?;
            if viscous < 0.0 || coulomb < 0.0 {
                return Err(self.fail(
                    dynamics,
                    &format!(
                        "damping and friction must be >= 0, got {} and {}",
                        py_float(viscous),
                        py_float(coulomb)
                    ),
                    Some(joint),
                ));
            }
        }
        let mut coulomb_velocity = COULOMB_VELOCITY;
        if let Some(extra) = child_ns(joint, EXO_NAMESPACE, "friction") {
            coulomb_velocity = src.number(extra, "coulomb_velocity", joint, Some(COULOMB_VELOCITY))?;
            if coulomb_velocity <= 0.0 {
                return Err(self.fail(
                    extra,
                    &format!("coulomb_velocity must be > 0 rad/s, got {}", py_float(coulomb_velocity)),
                    Some(joint),
                ));
            }
        }
        Ok(Friction { viscous, coulomb, coulomb_velocity })
    }

    /// Mass, centre of mass and inertia about it in the link frame, or None without `<inertial>`.
    fn inertial(&self, link: Node<'_, '_>) -> Result<Option<Body>> {
        let src = self.src;
        let mut found = children(link, "inertial");
        let Some(inertial) = found.next() else { return Ok(None) };
        if let Some(second) = found.next() {
            return Err(self.fail(second, "more than one <inertial>", Some(link)));
        }
        let (xyz, rpy) = self.pose(inertial, link)?;
        let Some(mass_el) = child(inertial, "mass") else {
            return Err(self.fail(inertial, "missing <mass>", Some(link)));
        };
        let mass = src.number(mass_el, "value", link, None)?;
        if mass < 0.0 {
            return Err(self.fail(
                mass_el,
                &format!("mass must be >= 0 kg, got {}", py_float(mass)),
                Some(link),
            ));
        }
        let Some(inertia_el) = child(inertial, "inertia") else {
            return Err(self.fail(inertial, "missing <inertia>", Some(link)));
        };
        let mut i = [0.0; 6];
        for (slot, attr) in i.iter_mut().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
            *slot = src.number(inertia_el, attr, link, None)?;
        }
        let [ixx, ixy, ixz, iyy, iyz, izz] = i;
        let mut inertia = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        if rpy != Vector3::zeros() {
            let rot = rpy_to_matrix(&rpy);
            inertia = rot * inertia * rot.transpose();
        }
        Ok(Some(Body { mass, com: xyz, inertia }))
    }
}

/// The `<parent link>` of a joint.
fn parent_name<'a>(joint: Node<'a, '_>) -> Option<&'a str> {
    child(joint, "parent").and_then(|p| p.attribute("link"))
}

/// The joints below `link`, each after its parent joint (depth first, in document order).
fn subtree(link: &str, kids: &HashMap<&str, Vec<usize>>, joints: &[TreeJoint<'_, '_>]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut seen = HashSet::new();
    let mut stack: Vec<usize> = kids.get(link).map_or_else(Vec::new, |v| v.iter().rev().copied().collect());
    while let Some(j) = stack.pop() {
        if !seen.insert(j) {
            continue; // a loop (excluded by the single-root check)
        }
        out.push(j);
        if let Some(below) = joints.get(j).and_then(|tj| kids.get(tj.child)) {
            stack.extend(below.iter().rev());
        }
    }
    out
}

/// Most names a message lists (a hostile file may have millions).
const LISTED: usize = 20;

/// `'a', 'b', 'c'` (the first [`LISTED`] names, then how many more).
fn quoted(names: &[&str]) -> String {
    let mut out = names.iter().take(LISTED).map(|n| py_str(n)).collect::<Vec<_>>().join(", ");
    if names.len() > LISTED {
        out.push_str(&format!(" and {} more", names.len() - LISTED));
    }
    out
}

/// The links below `base` that are no joint's parent, in document order of their joints.
fn leaves_below<'a>(
    base: &'a str,
    kids: &HashMap<&'a str, Vec<usize>>,
    joints: &[TreeJoint<'a, '_>],
) -> Vec<&'a str> {
    let mut leaves = Vec::new();
    let mut stack = vec![base];
    let mut seen = HashSet::new();
    while let Some(link) = stack.pop() {
        if !seen.insert(link) {
            continue;
        }
        match kids.get(link) {
            None => leaves.push(link),
            Some(below) => stack.extend(below.iter().rev().filter_map(|&j| joints.get(j)).map(|j| j.child)),
        }
    }
    leaves
}
