//! Messages name the source, the element and its line (the Python tests check every rule through
//! the binding; these pin the Rust side's positions and sources).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

use exo_urdf::{parse_text, parse_urdf, ImportOptions, Text};

const ARM: &str = r#"<?xml version="1.0"?>
<robot name="t">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <axis xyz="0 0 0"/>
    <limit lower="-1" upper="1" velocity="2" effort="20"/>
  </joint>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
</robot>
"#;

fn message(xml: &str) -> String {
    parse_urdf(xml, &ImportOptions::default()).unwrap_err().message().to_string()
}

#[test]
fn the_element_and_its_line_are_named_also_after_leading_white_space() {
    let m = message(ARM);
    assert_eq!(
        m,
        "URDF string: <joint name=\"j1\"> <axis> (line 6): the axis must be a non-zero vector, got '0 0 0'"
    );
    let m = message(&format!("\n\n  {ARM}"));
    assert!(m.contains("(line 8)"), "{m}");
}

#[test]
fn a_byte_order_mark_is_read_past_in_a_string_bytes_and_a_file() {
    // Text read from a file saved with a BOM keeps U+FEFF in front: still XML, lines still counted.
    let m = message(&format!("\u{feff}{ARM}"));
    assert!(m.starts_with("URDF string: <joint name=\"j1\"> <axis> (line 6)"), "{m}");
    let m = message(&format!("\u{feff}\n\n{ARM}"));
    assert!(m.contains("(line 8)"), "{m}");
    let fixed = ARM.replace("0 0 0", "0 0 1");
    let text = Text::from_bytes(format!("\u{feff}{fixed}").into_bytes(), "arm.urdf".into()).unwrap();
    assert_eq!(parse_text(&text, &ImportOptions::default()).unwrap().names, ["j1"]);
    let dir = std::env::temp_dir().join(format!("exo-urdf-bom-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bom.urdf");
    std::fs::write(&file, format!("\u{feff}{fixed}")).unwrap();
    let names = parse_urdf(file.to_str().unwrap(), &ImportOptions::default()).unwrap().names;
    assert_eq!(names, ["j1"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn text_that_is_neither_a_path_nor_xml_is_quoted_by_its_start() {
    // XML with something in front of its first '<', and text with a line break: not file paths.
    let m = message(&format!("x{ARM}"));
    assert!(
        m.starts_with("path_or_xml: expected a URDF file path or an XML string starting with '<', got text of 10 lines starting with 'x<?xml version=\"1.0\"?>"),
        "{m}"
    );
    assert!(m.ends_with('…') && m.len() < 200, "{m}");
    let m = message("robot\nname");
    assert!(m.ends_with("got text of 2 lines starting with 'robot\\nname'"), "{m}");
    // A plain missing path is still named as one.
    assert!(message("no/such/arm.urdf").contains("no such URDF file 'no/such/arm.urdf'"));
}

#[test]
fn files_are_named_by_path() {
    let dir = std::env::temp_dir().join(format!("exo-urdf-messages-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad_arm.urdf");
    std::fs::write(&file, ARM.replace("velocity=\"2\"", "velocity=\"fast\"").replace("0 0 0", "0 0 1"))
        .unwrap();
    let text = Text::from_path(&file).unwrap();
    let m = parse_text(&text, &ImportOptions::default()).unwrap_err().to_string();
    assert!(m.starts_with(&format!("{}: <joint name=\"j1\"> <limit> (line 7)", file.display())), "{m}");
    assert!(m.contains("attribute 'velocity' must be a finite number, got 'fast'"), "{m}");
    let missing = Text::from_path(&dir.join("nope.urdf")).unwrap_err();
    assert!(
        missing.message().contains("no such URDF file") && missing.message().contains("nope.urdf"),
        "{missing}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unparsable_xml_gives_line_and_column() {
    let m = message("<robot name=\"t\">\n<link name=\"a\">\n</robot>");
    assert!(m.starts_with("URDF string: unparsable XML at line 3, column"), "{m}");
    let m = message("<model/>");
    assert!(m.contains("the root element must be <robot>, got <model>"), "{m}");
}

#[test]
fn a_chain_without_a_moving_joint_is_refused() {
    let xml = "<robot name=\"t\"><link name=\"a\"/><link name=\"b\"/>\
               <joint name=\"f\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>";
    let m = message(xml);
    assert!(m.contains("has 0 revolute joints") && m.contains("1 to 8"), "{m}");
}

#[test]
fn an_expanded_xacro_keeping_the_namespace_declaration_is_read() {
    let expanded = ARM
        .replace("<robot name=\"t\">", "<robot name=\"t\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">")
        .replace("0 0 0", "0 0 1");
    assert_eq!(parse_urdf(&expanded, &ImportOptions::default()).unwrap().names, ["j1"]);
    let m = message(
        &expanded
            .replace("<link name=\"base\"/>", "<link name=\"base\"/><xacro:include filename=\"x.xacro\"/>"),
    );
    assert!(m.contains("expand it with xacro first"), "{m}");
}
