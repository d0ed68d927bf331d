//! One URDF source text: where it came from, its XML tree, element line numbers, and the
//! messages that name the file and the element.
//!
//! The XML is read by `roxmltree` (a small, dependency-free reader that keeps every node's byte
//! range, hence its line). Every reading helper fails with a [`UrdfError`] of the form
//! `FILE: <joint name="j2"> <limit> (line 7): MESSAGE`.

use std::path::Path;

use exo_core::Vector3;
use roxmltree::{Document, Node};

use crate::error::{Result, UrdfError};

/// Label of a source given as a string (not a file).
pub const STRING_LABEL: &str = "URDF string";

/// A URDF's text and the label that names it in messages.
#[derive(Debug, Clone)]
pub struct Text {
    /// The XML text.
    pub xml: String,
    /// The file path, or [`STRING_LABEL`].
    pub label: String,
}

impl Text {
    /// Reads the file at `path`.
    pub fn from_path(path: &Path) -> Result<Self> {
        let shown = path.display().to_string();
        if !path.is_file() {
            return Err(UrdfError::new(format!(
                "path_or_xml: no such URDF file {} (an XML string must start with '<')",
                py_str(&shown)
            )));
        }
        let bytes = std::fs::read(path)
            .map_err(|e| UrdfError::new(format!("path_or_xml: cannot read {}: {e}", py_str(&shown))))?;
        Self::from_bytes(bytes, shown)
    }

    /// An XML string (label "URDF string").
    pub fn from_xml(xml: impl Into<String>) -> Self {
        Self { xml: xml.into(), label: STRING_LABEL.into() }
    }

    /// XML bytes, which must be UTF-8.
    pub fn from_bytes(bytes: Vec<u8>, label: String) -> Result<Self> {
        match String::from_utf8(bytes) {
            Ok(xml) => Ok(Self { xml, label }),
            Err(e) => Err(UrdfError::new(format!(
                "{label}: the URDF is not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ))),
        }
    }

    /// A path, or an XML string when it starts with `<` (after white space and a byte-order
    /// mark, which a file read as text keeps). Text with a line break or a `<` that does not
    /// start with `<` is no path: an error quoting its start (not the whole text).
    pub fn from_path_or_xml(source: &str) -> Result<Self> {
        let text = source.strip_prefix('\u{feff}').unwrap_or(source);
        let start = text.trim_start();
        if start.starts_with('<') {
            // The leading white space stays: `Source::parse` counts its lines.
            return Ok(Self::from_xml(text));
        }
        if source.contains(['\n', '<']) {
            let head: String = start.chars().take(40).collect();
            let more = if start.chars().nth(40).is_some() { "…" } else { "" };
            let lines = source.lines().count();
            return Err(UrdfError::new(format!(
                "path_or_xml: expected a URDF file path or an XML string starting with '<', got \
                 text of {lines} line{} starting with {}{more}",
                if lines == 1 { "" } else { "s" },
                py_str(&head).replace('\n', "\\n").replace('\r', "\\r").replace('\t', "\\t")
            )));
        }
        Self::from_path(Path::new(source))
    }
}

/// `'text'` quoted as Python's `repr` of a simple string (the messages of today's tests).
pub fn py_str(s: &str) -> String {
    if s.contains('\'') && !s.contains('"') {
        format!("\"{s}\"")
    } else {
        format!("'{}'", s.replace('\\', "\\\\").replace('\'', "\\'"))
    }
}

/// Python's `repr(float)`: the shortest text that reads back to the same f64.
pub fn py_float(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    // Rust's Debug is also the shortest round trip, and switches to an exponent at the same
    // magnitudes (< 1e-4, >= 1e16); Python writes the exponent with a sign and two digits.
    let s = format!("{x:?}");
    match s.split_once('e') {
        None => s,
        Some((mantissa, exp)) => {
            let (sign, digits) = match exp.strip_prefix('-') {
                Some(d) => ('-', d),
                None => ('+', exp),
            };
            format!("{mantissa}e{sign}{digits:0>2}")
        }
    }
}

/// The parsed XML tree of a [`Text`] with the helpers that read it.
pub struct Source<'a> {
    /// The file path or "URDF string".
    pub label: &'a str,
    doc: Document<'a>,
    /// Lines of leading white space dropped before parsing (an XML declaration must come first).
    line_offset: usize,
}

impl<'a> Source<'a> {
    /// Parses `text`; a xacro file or unparsable XML is an error naming the line.
    pub fn parse(text: &'a Text) -> Result<Self> {
        let label = text.label.as_str();
        // A byte-order mark (a file saved by some editors) and leading white space are dropped:
        // an XML declaration must come first.
        let body = text.xml.strip_prefix('\u{feff}').unwrap_or(&text.xml);
        let stripped = body.trim_start();
        let line_offset = body.len().saturating_sub(stripped.len());
        let line_offset = body.get(..line_offset).map_or(0, |lead| lead.matches('\n').count());
        if label.ends_with(".xacro") {
            return Err(xacro_file(label, None));
        }
        let doc = parse_xml(stripped).map_err(|e| match e {
            XmlError::Xml(roxmltree::Error::UnknownNamespace(prefix, pos)) if prefix == "xacro" => {
                xacro_file(label, Some(pos.row as usize + line_offset))
            }
            XmlError::Xml(e) => {
                let pos = e.pos();
                let full = e.to_string();
                let reason = full.strip_suffix(&format!(" at {pos}")).unwrap_or(&full);
                UrdfError::new(format!(
                    "{label}: unparsable XML at line {}, column {}: {reason}",
                    pos.row as usize + line_offset,
                    pos.col
                ))
            }
            XmlError::Entities(at) => UrdfError::new(format!(
                "{label}: the document type declaration at line {} declares entities (<!ENTITY>); \
                 URDF uses none, and their expansion is unbounded: remove the <!DOCTYPE> (or expand \
                 the entities in the file)",
                stripped.get(..at).map_or(0, |s| s.matches('\n').count()) + 1 + line_offset
            )),
        })?;
        // A xacro file is told from the parsed tree, not the text (an expanded URDF may mention
        // `<xacro:` in a comment or CDATA, and keeps its `xmlns:xacro` declaration): any element
        // in the xacro namespace, whatever its prefix.
        if let Some(el) = doc.descendants().find(|n| n.is_element() && is_xacro(n)) {
            return Err(xacro_file(
                label,
                Some(doc.text_pos_at(el.range().start).row as usize + line_offset),
            ));
        }
        let source = Self { label, doc, line_offset };
        let root = source.root();
        if root.tag_name().name() != "robot" || root.tag_name().namespace().is_some() {
            return Err(source.fail(
                root,
                &format!("the root element must be <robot>, got <{}>", source.tag_name(root)),
                None,
            ));
        }
        Ok(source)
    }

    /// The `<robot>` element.
    pub fn root(&self) -> Node<'_, 'a> {
        self.doc.root_element()
    }

    /// The element's name as written (`link`, `exo:friction`).
    fn tag_name(&self, el: Node<'_, '_>) -> String {
        let name = el.tag_name().name();
        match el.tag_name().namespace().and_then(|ns| el.lookup_prefix(ns)) {
            Some(prefix) if !prefix.is_empty() => format!("{prefix}:{name}"),
            _ => name.to_string(),
        }
    }

    fn tag(&self, el: Node<'_, '_>) -> String {
        match el.attribute("name") {
            Some(name) => format!("<{} name=\"{name}\">", self.tag_name(el)),
            None => format!("<{}>", self.tag_name(el)),
        }
    }

    /// Line of the element's start tag in the original text (1-based).
    pub fn line(&self, el: Node<'_, '_>) -> usize {
        self.doc.text_pos_at(el.range().start).row as usize + self.line_offset
    }

    /// `<joint name="J"> <limit> (line 7)`: the element, inside its named owner.
    pub fn describe(&self, el: Node<'_, '_>, owner: Option<Node<'_, '_>>) -> String {
        let mut tag = self.tag(el);
        if let Some(owner) = owner.filter(|o| *o != el) {
            tag = format!("{} {tag}", self.tag(owner));
        }
        format!("{tag} (line {})", self.line(el))
    }

    /// The error `LABEL: ELEMENT: msg`.
    pub fn fail(&self, el: Node<'_, '_>, msg: &str, owner: Option<Node<'_, '_>>) -> UrdfError {
        UrdfError::new(format!("{}: {}: {msg}", self.label, self.describe(el, owner)))
    }

    /// `count` finite numbers of attribute `attr` (or `default` when the attribute is absent).
    pub fn floats<const C: usize>(
        &self,
        el: Node<'_, '_>,
        attr: &str,
        owner: Node<'_, '_>,
        default: Option<[f64; C]>,
    ) -> Result<[f64; C]> {
        let Some(raw) = el.attribute(attr) else {
            return default.ok_or_else(|| self.fail(el, &format!("missing attribute '{attr}'"), Some(owner)));
        };
        let values: Option<Vec<f64>> = raw.split_whitespace().map(|s| s.parse::<f64>().ok()).collect();
        match values.and_then(|v| <[f64; C]>::try_from(v).ok()) {
            Some(v) if v.iter().all(|x| x.is_finite()) => Ok(v),
            _ => {
                let what = if C == 1 { "a finite number".to_string() } else { format!("{C} finite numbers") };
                Err(self.fail(
                    el,
                    &format!("attribute '{attr}' must be {what}, got {}", py_str(raw)),
                    Some(owner),
                ))
            }
        }
    }

    /// One finite number of attribute `attr` (or `default` when absent).
    pub fn number(
        &self,
        el: Node<'_, '_>,
        attr: &str,
        owner: Node<'_, '_>,
        default: Option<f64>,
    ) -> Result<f64> {
        self.floats::<1>(el, attr, owner, default.map(|d| [d])).map(|[x]| x)
    }

    /// A 3-vector attribute.
    pub fn vector(
        &self,
        el: Node<'_, '_>,
        attr: &str,
        owner: Node<'_, '_>,
        default: Option<[f64; 3]>,
    ) -> Result<Vector3<f64>> {
        self.floats::<3>(el, attr, owner, default).map(Vector3::from)
    }
}

/// The namespaces xacro's elements are declared in (`xmlns:xacro="…"`).
pub const XACRO_NAMESPACES: [&str; 3] =
    ["http://www.ros.org/wiki/xacro", "http://ros.org/wiki/xacro", "http://wiki.ros.org/xacro"];

/// An element of xacro: in one of [`XACRO_NAMESPACES`], or written with the `xacro:` prefix.
fn is_xacro(el: &Node<'_, '_>) -> bool {
    el.tag_name().namespace().is_some_and(|ns| {
        XACRO_NAMESPACES.contains(&ns.trim_end_matches('/')) || el.lookup_prefix(ns) == Some("xacro")
    })
}

fn xacro_file(label: &str, line: Option<usize>) -> UrdfError {
    let at = line.map_or(String::new(), |l| format!(" (a <xacro:…> element at line {l})"));
    UrdfError::new(format!(
        "{label}: this is a xacro file{at} (macros are not URDF); expand it with xacro first \
         (xacro FILE > FILE.urdf) and import the .urdf"
    ))
}

/// Why an XML text is not parsed.
enum XmlError {
    Xml(roxmltree::Error),
    /// A DTD with entity declarations, at this byte offset (its `<!DOCTYPE`).
    Entities(usize),
}

/// Most XML nodes (elements, attributes' owners, text, comments) read from one file: a 10 MB
/// file holds at most about 5 million, so a real description never comes near it, and the
/// tree's memory stays bounded (roxmltree keeps about 50–100 bytes per node).
pub const NODES_LIMIT: u32 = 8_000_000;

/// The XML tree of `xml`. A document type declaration is read only when it declares no entity:
/// entity expansion is the one way a small file makes a huge tree (a 100 kB entity referenced
/// 5·10⁴ times is 5 GB), and URDF needs none (urdfdom reads none either).
fn parse_xml(xml: &str) -> core::result::Result<Document<'_>, XmlError> {
    let strict =
        roxmltree::ParsingOptions { allow_dtd: false, nodes_limit: NODES_LIMIT, ..Default::default() };
    match Document::parse_with_options(xml, strict) {
        Err(roxmltree::Error::DtdDetected) => {}
        other => return other.map_err(XmlError::Xml),
    }
    // Every declaration of the DTD comes after its `<!DOCTYPE` (a `<!ENTITY` later in a comment
    // is refused too: simple, and no real description has one).
    let doctype = xml.find("<!DOCTYPE").unwrap_or(0);
    if xml.get(doctype..).is_some_and(|rest| rest.contains("<!ENTITY")) {
        return Err(XmlError::Entities(doctype));
    }
    let options =
        roxmltree::ParsingOptions { allow_dtd: true, nodes_limit: NODES_LIMIT, ..Default::default() };
    Document::parse_with_options(xml, options).map_err(XmlError::Xml)
}

/// The element children of `el` named `name` (no namespace).
pub fn children<'a, 'input>(
    el: Node<'a, 'input>,
    name: &'static str,
) -> impl Iterator<Item = Node<'a, 'input>> {
    el.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == name && c.tag_name().namespace().is_none())
}

/// The first element child of `el` named `name` (no namespace).
pub fn child<'a, 'input>(el: Node<'a, 'input>, name: &'static str) -> Option<Node<'a, 'input>> {
    children(el, name).next()
}

/// The first element child of `el` named `name` in namespace `ns`.
pub fn child_ns<'a, 'input>(el: Node<'a, 'input>, ns: &str, name: &str) -> Option<Node<'a, 'input>> {
    el.children()
        .find(|c| c.is_element() && c.tag_name().name() == name && c.tag_name().namespace() == Some(ns))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_are_written_as_python_repr() {
        for (x, s) in [
            (1.0, "1.0"),
            (-0.0, "-0.0"),
            (1e-5, "1e-05"),
            (1.5e-300, "1.5e-300"),
            (0.0001, "0.0001"),
            (1e16, "1e+16"),
            (9999999999999998.0, "9999999999999998.0"),
            (123456789012345678.0, "1.2345678901234568e+17"),
            (0.1, "0.1"),
            (5e-324, "5e-324"),
        ] {
            assert_eq!(py_float(x), s);
        }
    }
}
