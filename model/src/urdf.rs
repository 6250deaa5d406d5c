//! A strict, position-aware URDF reader (the subset that defines dynamics).
//!
//! urdf-rs accepts `xyz="0 0 junk"`, NaN masses and unknown links and reports no
//! positions, so flexjoint reads the XML itself with roxmltree and checks every
//! number it uses; the tree-level checks are in [`crate::model`].
//!
//! Only elements in the `<robot>` element's own namespace are URDF (a `<gazebo:link>` is not);
//! each of `<inertial>`, `<mass>`, `<inertia>`, `<origin>`, `<axis>`, `<limit>`, `<parent>`,
//! `<child>` and `<mimic>` may appear once where it is read.

use crate::error::{ErrorKind, LineIndex, ModelError};
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

/// A `<link>` as written in the file.
#[derive(Debug, Clone)]
pub struct RawLink {
    pub name: String,
    pub line: u32,
    pub inertial: Option<RawInertial>,
}

/// An `<inertial>`: mass, centre of mass and inertia about it, in the link frame.
#[derive(Debug, Clone)]
pub struct RawInertial {
    pub mass: f64,
    pub origin: RawOrigin,
    /// About the centre of mass, in the `<inertial><origin>` frame.
    pub inertia: Matrix3<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawOrigin {
    pub xyz: Vector3<f64>,
    pub rpy: Vector3<f64>,
}

impl Default for RawOrigin {
    fn default() -> Self {
        RawOrigin {
            xyz: Vector3::zeros(),
            rpy: Vector3::zeros(),
        }
    }
}

/// A `<joint>` as written in the file.
#[derive(Debug, Clone)]
pub struct RawJoint {
    pub name: String,
    pub line: u32,
    pub kind: String,
    pub parent: String,
    pub child: String,
    pub origin: RawOrigin,
    pub axis: Vector3<f64>,
    pub limit: Option<(f64, f64)>,
    /// `<limit effort>` [N m or N]: the largest joint (link-side) effort; `None` when absent or 0
    /// (exporters write 0 for "unknown").
    pub effort: Option<f64>,
    pub mimic: Option<RawMimic>,
}

/// A `<mimic joint multiplier offset>`: this joint's position is `multiplier · q_joint + offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct RawMimic {
    pub joint: String,
    pub multiplier: f64,
    pub offset: f64,
    pub line: u32,
}

#[derive(Debug, Clone)]
pub struct RawRobot {
    pub name: String,
    pub links: Vec<RawLink>,
    pub joints: Vec<RawJoint>,
}

/// The largest magnitude accepted for a length, angle, mass, inertia or axis component.
/// Beyond it the products of the dynamics (m·r², B·K², ...) overflow or lose all precision.
pub const MAX_MAGNITUDE: f64 = 1e12;

struct Reader<'a> {
    file: &'a Path,
    lines: LineIndex,
    namespace: Option<&'a str>,
}

impl<'a> Reader<'a> {
    fn line(&self, node: roxmltree::Node) -> u32 {
        self.lines.line(node.range().start)
    }

    /// The one child element `<tag>` of `node`, if any; a second one is an error.
    fn child(
        &self,
        node: roxmltree::Node<'a, 'a>,
        tag: &str,
        item: &str,
    ) -> Result<Option<roxmltree::Node<'a, 'a>>, ModelError> {
        let mut found = node
            .children()
            .filter(|c| self.is_urdf(*c) && c.tag_name().name() == tag);
        let first = found.next();
        if let (Some(f), Some(second)) = (first, found.next()) {
            return Err(self.err(
                second,
                item,
                ErrorKind::DuplicateElement {
                    tag: tag.into(),
                    first_line: self.line(f),
                },
            ));
        }
        Ok(first)
    }

    fn is_urdf(&self, node: roxmltree::Node) -> bool {
        node.is_element() && node.tag_name().namespace() == self.namespace
    }

    fn err(&self, node: roxmltree::Node, item: &str, kind: ErrorKind) -> ModelError {
        ModelError::new(self.file, Some(self.line(node)), item, kind)
    }

    fn required_attr(&self, node: roxmltree::Node<'a, 'a>, attr: &str, item: &str) -> Result<&'a str, ModelError> {
        node.attribute(attr).ok_or_else(|| {
            self.err(
                node,
                item,
                ErrorKind::Missing(format!("attribute `{attr}` on <{}>", node.tag_name().name())),
            )
        })
    }

    /// Parses exactly `N` finite numbers separated by white space.
    fn numbers<const N: usize>(
        &self,
        node: roxmltree::Node,
        attr: &str,
        text: &str,
        item: &str,
    ) -> Result<[f64; N], ModelError> {
        let bad = |reason: String| {
            self.err(
                node,
                item,
                ErrorKind::BadNumber {
                    attribute: attr.into(),
                    value: text.into(),
                    reason,
                },
            )
        };
        let mut out = [0.0; N];
        let mut count = 0;
        for word in text.split_whitespace() {
            if count == N {
                return Err(bad(format!("expected {N} number(s), found more")));
            }
            let v: f64 = word.parse().map_err(|_| bad(format!("`{word}` is not a number")))?;
            if !v.is_finite() {
                return Err(bad(format!("`{word}` is not finite")));
            }
            if v.abs() > self.max_magnitude(attr) {
                return Err(bad(format!(
                    "`{word}` exceeds the supported magnitude {:e}",
                    self.max_magnitude(attr)
                )));
            }
            out[count] = v;
            count += 1;
        }
        if count != N {
            return Err(bad(format!("expected {N} number(s), found {count}")));
        }
        Ok(out)
    }

    /// Joint limits and efforts may be huge stand-ins for "none"; every other number is bounded.
    fn max_magnitude(&self, attr: &str) -> f64 {
        match attr {
            "lower" | "upper" | "effort" | "velocity" => f64::MAX,
            _ => MAX_MAGNITUDE,
        }
    }

    fn number_attr(&self, node: roxmltree::Node<'a, 'a>, attr: &str, item: &str) -> Result<f64, ModelError> {
        let text = self.required_attr(node, attr, item)?;
        Ok(self.numbers::<1>(node, attr, text, item)?[0])
    }

    fn optional_number_attr(
        &self,
        node: roxmltree::Node<'a, 'a>,
        attr: &str,
        item: &str,
        default: f64,
    ) -> Result<f64, ModelError> {
        match node.attribute(attr) {
            None => Ok(default),
            Some(text) => Ok(self.numbers::<1>(node, attr, text, item)?[0]),
        }
    }

    fn vec3_attr(
        &self,
        node: roxmltree::Node<'a, 'a>,
        attr: &str,
        item: &str,
        default: [f64; 3],
    ) -> Result<Vector3<f64>, ModelError> {
        let v = match node.attribute(attr) {
            None => default,
            Some(text) => self.numbers::<3>(node, attr, text, item)?,
        };
        Ok(Vector3::from(v))
    }

    fn origin(&self, parent: roxmltree::Node<'a, 'a>, item: &str) -> Result<RawOrigin, ModelError> {
        match self.child(parent, "origin", item)? {
            None => Ok(RawOrigin::default()),
            Some(o) => Ok(RawOrigin {
                xyz: self.vec3_attr(o, "xyz", item, [0.0; 3])?,
                rpy: self.vec3_attr(o, "rpy", item, [0.0; 3])?,
            }),
        }
    }

    fn link(&self, node: roxmltree::Node<'a, 'a>) -> Result<RawLink, ModelError> {
        let name = self.required_attr(node, "name", "link")?.to_string();
        let item = format!("link '{name}'");
        let inertial = match self.child(node, "inertial", &item)? {
            None => None,
            Some(inode) => {
                let mnode = self
                    .child(inode, "mass", &item)?
                    .ok_or_else(|| self.err(inode, &item, ErrorKind::Missing("<mass> in <inertial>".into())))?;
                let mass = self.number_attr(mnode, "value", &item)?;
                let origin = self.origin(inode, &item)?;
                let inode_i = self
                    .child(inode, "inertia", &item)?
                    .ok_or_else(|| self.err(inode, &item, ErrorKind::Missing("<inertia> in <inertial>".into())))?;
                let mut c = [0.0; 6];
                for (k, a) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"].iter().enumerate() {
                    c[k] = self.number_attr(inode_i, a, &item)?;
                }
                let inertia = Matrix3::new(c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5]);
                Some(RawInertial { mass, origin, inertia })
            }
        };
        Ok(RawLink {
            name,
            line: self.line(node),
            inertial,
        })
    }

    fn joint(&self, node: roxmltree::Node<'a, 'a>) -> Result<RawJoint, ModelError> {
        let name = self.required_attr(node, "name", "joint")?.to_string();
        let item = format!("joint '{name}'");
        let kind = self.required_attr(node, "type", &item)?.to_string();
        let link_of = |tag: &str| -> Result<String, ModelError> {
            let n = self
                .child(node, tag, &item)?
                .ok_or_else(|| self.err(node, &item, ErrorKind::Missing(format!("<{tag}>"))))?;
            Ok(self.required_attr(n, "link", &item)?.to_string())
        };
        let parent = link_of("parent")?;
        let child_link = link_of("child")?;
        let origin = self.origin(node, &item)?;
        let axis = match self.child(node, "axis", &item)? {
            None => Vector3::new(1.0, 0.0, 0.0), // the URDF default
            Some(a) => self.vec3_attr(a, "xyz", &item, [1.0, 0.0, 0.0])?,
        };
        let limit_node = self.child(node, "limit", &item)?;
        let effort = match limit_node {
            None => None,
            Some(l) => match self.optional_number_attr(l, "effort", &item, 0.0)? {
                e if e < 0.0 => {
                    return Err(self.err(
                        l,
                        &item,
                        ErrorKind::BadParameter {
                            field: "effort".into(),
                            value: e,
                            reason: "must not be negative".into(),
                        },
                    ));
                }
                0.0 => None,
                e => Some(e),
            },
        };
        let limit = match limit_node {
            None => None,
            Some(l) if l.attribute("lower").is_none() && l.attribute("upper").is_none() => None,
            Some(l) => {
                let lower = self.optional_number_attr(l, "lower", &item, 0.0)?;
                let upper = self.optional_number_attr(l, "upper", &item, 0.0)?;
                if lower > upper {
                    return Err(self.err(l, &item, ErrorKind::BadLimits { lower, upper }));
                }
                Some((lower, upper))
            }
        };
        let mimic = match self.child(node, "mimic", &item)? {
            None => None,
            Some(m) => Some(RawMimic {
                joint: self.required_attr(m, "joint", &item)?.to_string(),
                // The URDF defaults (urdfdom): multiplier 1, offset 0.
                multiplier: self.optional_number_attr(m, "multiplier", &item, 1.0)?,
                offset: self.optional_number_attr(m, "offset", &item, 0.0)?,
                line: self.line(m),
            }),
        };
        Ok(RawJoint {
            name,
            line: self.line(node),
            kind,
            parent,
            child: child_link,
            origin,
            axis,
            limit,
            effort,
            mimic,
        })
    }
}

/// Reads the links and joints of a URDF document (no tree checks yet).
pub fn parse(file: &Path, text: &str) -> Result<RawRobot, ModelError> {
    // XML normalizes `\r\n` and a lone `\r` to `\n` before parsing (XML 1.0, 2.11); doing it
    // first keeps roxmltree's error rows and our line numbers right for old Mac line endings.
    let text: std::borrow::Cow<str> = if text.contains('\r') {
        text.replace("\r\n", "\n").replace('\r', "\n").into()
    } else {
        text.into()
    };
    use crate::xml_limits::{MAX_EXPANDED_BYTES, MAX_XML_NODES, check_expansion};
    check_expansion(&text).map_err(|e| {
        ModelError::new(
            file,
            Some(LineIndex::new(&text).line(e.offset)),
            format!("entity '{}'", e.entity),
            ErrorKind::EntityExpansion {
                bytes: e.bytes,
                max: MAX_EXPANDED_BYTES,
            },
        )
    })?;
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        nodes_limit: MAX_XML_NODES,
        ..Default::default()
    };
    let doc = roxmltree::Document::parse_with_options(&text, opts).map_err(|e| {
        let pos = e.pos();
        ModelError::new(file, Some(pos.row), "", ErrorKind::Xml(e.to_string()))
    })?;
    let root = doc.root_element();
    let r = Reader {
        file,
        lines: LineIndex::new(&text),
        namespace: root.tag_name().namespace(),
    };
    if root.tag_name().name() != "robot" {
        return Err(r.err(
            root,
            "",
            ErrorKind::Missing(format!("<robot> root element (found <{}>)", root.tag_name().name())),
        ));
    }
    let name = root.attribute("name").unwrap_or("robot").to_string();
    let mut links = Vec::new();
    let mut joints = Vec::new();
    for node in root.children().filter(|n| r.is_urdf(*n)) {
        match node.tag_name().name() {
            "link" => links.push(r.link(node)?),
            "joint" => joints.push(r.joint(node)?),
            _ => {} // materials, transmissions, gazebo, ... carry no rigid-body dynamics
        }
    }
    Ok(RawRobot { name, links, joints })
}
