//! [`ChainDescription`] → URDF text, the inverse of the import.
//!
//! The layout is that of Python's `xml.etree.ElementTree` with `indent(space="  ")`, which
//! wrote exo's URDFs before this crate: the output is byte-identical (pinned by
//! `tests/golden/*.urdf`). Every number is written as the shortest text that reads back to the
//! same f64, so an export imports to exactly the same parameters.

use std::fmt::Write;

use crate::description::{ChainDescription, EXO_NAMESPACE};
use crate::error::{Result, UrdfError};
use crate::source::py_float;

/// An attribute value escaped as ElementTree escapes it.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\r' => out.push_str("&#13;"),
            '\n' => out.push_str("&#10;"),
            '\t' => out.push_str("&#09;"),
            c => out.push(c),
        }
    }
    out
}

fn vec3(v: &exo_core::Vector3<f64>) -> String {
    format!("{} {} {}", py_float(v.x), py_float(v.y), py_float(v.z))
}

/// The chain as a URDF string, robot name `robot_name`.
///
/// The URDF has a `base_link` (prefixed with `exo_` until it clashes with no joint or link
/// name) and one link `<joint name>_link` per joint; `<exo:friction coulomb_velocity>` and
/// `<exo:gravity xyz>` carry what URDF cannot say. Errors when joint names repeat or the joint
/// and name counts differ.
pub fn to_urdf(chain: &ChainDescription, robot_name: &str) -> Result<String> {
    let names = &chain.names;
    if names.len() != chain.joints.len() {
        return Err(UrdfError::new(format!(
            "to_urdf: {} joint names for {} joints",
            names.len(),
            chain.joints.len()
        )));
    }
    for (i, n) in names.iter().enumerate() {
        if names.iter().skip(i + 1).any(|m| m == n) {
            return Err(UrdfError::new(format!(
                "to_urdf: joint names must be unique, got {}",
                py_list(names)
            )));
        }
    }
    let link_names: Vec<String> = names.iter().map(|j| format!("{j}_link")).collect();
    let mut base = "base_link".to_string();
    while link_names.contains(&base) || names.contains(&base) {
        base = format!("exo_{base}");
    }

    let mut s = String::from("<?xml version=\"1.0\"?>\n");
    // `write!` to a String cannot fail.
    let _ = writeln!(s, "<robot xmlns:exo=\"{EXO_NAMESPACE}\" name=\"{}\">", escape(robot_name));
    let _ = writeln!(s, "  <link name=\"{}\" />", escape(&base));
    let mut parent = base;
    for ((name, link), j) in names.iter().zip(&link_names).zip(&chain.joints) {
        let (name, link) = (escape(name), escape(link));
        let _ = writeln!(s, "  <joint name=\"{name}\" type=\"revolute\">");
        let _ = writeln!(s, "    <parent link=\"{parent}\" />");
        let _ = writeln!(s, "    <child link=\"{link}\" />");
        let _ = writeln!(s, "    <origin xyz=\"{}\" rpy=\"{}\" />", vec3(&j.origin_xyz), vec3(&j.origin_rpy));
        let _ = writeln!(s, "    <axis xyz=\"{}\" />", vec3(&j.axis));
        let l = &j.limits;
        let _ = writeln!(
            s,
            "    <limit lower=\"{}\" upper=\"{}\" velocity=\"{}\" effort=\"{}\" />",
            py_float(l.lower),
            py_float(l.upper),
            py_float(l.velocity),
            py_float(l.effort)
        );
        let f = &j.friction;
        let _ = writeln!(
            s,
            "    <dynamics damping=\"{}\" friction=\"{}\" />",
            py_float(f.viscous),
            py_float(f.coulomb)
        );
        let _ = writeln!(s, "    <exo:friction coulomb_velocity=\"{}\" />", py_float(f.coulomb_velocity));
        let _ = writeln!(s, "  </joint>");
        let _ = writeln!(s, "  <link name=\"{link}\">");
        let _ = writeln!(s, "    <inertial>");
        let _ = writeln!(s, "      <origin xyz=\"{}\" rpy=\"0.0 0.0 0.0\" />", vec3(&j.com));
        let _ = writeln!(s, "      <mass value=\"{}\" />", py_float(j.mass));
        let i = &j.inertia;
        let _ = writeln!(
            s,
            "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\" />",
            py_float(i.m11),
            py_float(i.m12),
            py_float(i.m13),
            py_float(i.m22),
            py_float(i.m23),
            py_float(i.m33)
        );
        let _ = writeln!(s, "    </inertial>");
        let _ = writeln!(s, "  </link>");
        parent = link;
    }
    let _ = writeln!(s, "  <exo:gravity xyz=\"{}\" />", vec3(&chain.gravity));
    s.push_str("</robot>\n");
    Ok(s)
}

/// `['a', 'b']` as Python prints a list of strings.
fn py_list(names: &[String]) -> String {
    format!("[{}]", names.iter().map(|n| crate::source::py_str(n)).collect::<Vec<_>>().join(", "))
}
