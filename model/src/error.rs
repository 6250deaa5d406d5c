//! Errors of model loading: every one names the file, the item and the bad value.

use std::fmt;
use std::path::{Path, PathBuf};

/// What is wrong with a robot description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ErrorKind {
    #[error("cannot read file: {0}")]
    Io(String),
    #[error("malformed XML: {0}")]
    Xml(String),
    #[error("malformed TOML: {0}")]
    Toml(String),
    #[error("missing {0}")]
    Missing(String),
    #[error("attribute `{attribute}` = {value:?}: {reason}")]
    BadNumber {
        attribute: String,
        value: String,
        reason: String,
    },
    #[error("duplicate name `{0}`")]
    Duplicate(String),
    #[error("unknown link `{0}`")]
    UnknownLink(String),
    #[error(
        "unsupported joint type `{0}` (flexjoint supports fixed-base trees of revolute, continuous, prismatic and fixed joints)"
    )]
    UnsupportedJointType(String),
    #[error("<mimic joint={name:?}>: no joint of that name{}", near_names(near))]
    MimicUnknownJoint { name: String, near: Vec<String> },
    #[error(
        "<mimic joint={0:?}>: that joint is fixed; a joint can mimic only a revolute, continuous or prismatic joint"
    )]
    MimicOfFixed(String),
    #[error("<mimic>: the mimic joints form a cycle ({0}); a chain of mimics must end at a joint that mimics none")]
    MimicCycle(String),
    #[error(
        "link `{link}` is the child of two joints (`{first}` and `{second}`): closed kinematic loops are not supported"
    )]
    ClosedLoop {
        link: String,
        first: String,
        second: String,
    },
    #[error("several root links: {0} (a URDF must have exactly one)")]
    SeveralRoots(String),
    #[error("no root link: every link is the child of a joint (the tree has a cycle)")]
    NoRoot,
    #[error("link `{0}` is not connected to the root (it lies on a cycle)")]
    Unreachable(String),
    #[error("mass {} kg is negative", Num(*.0))]
    NegativeMass(f64),
    #[error("inertia tensor has a negative moment about a link axis ({axis} = {}): not a body", Num(*value))]
    NegativeInertia { axis: &'static str, value: f64 },
    #[error("a second <{tag}> (the first is at line {first_line}): the URDF allows one")]
    DuplicateElement { tag: String, first_line: u32 },
    #[error("the URDF has no <link>")]
    NoLinks,
    #[error("axis {0:?} has zero length")]
    ZeroAxis([f64; 3]),
    #[error("joint limits lower {lower} > upper {upper}")]
    BadLimits { lower: f64, upper: f64 },
    #[error("`{field}` = {}: {reason}", Num(*value))]
    BadParameter { field: String, value: f64, reason: String },
    #[error("the table has an entry for joint `{0}`, which is not a movable joint of the URDF")]
    UnknownTableJoint(String),
    #[error(
        "joint `{joint}` mimics `{master}`: its motion is `{master}`'s, so is its drive; the table takes entries for driven joints only"
    )]
    TableEntryForMimic { joint: String, master: String },
    #[error("movable joint `{0}` has no entry in the transmission table")]
    MissingTableJoint(String),
    #[error("the URDF has no movable joint")]
    NoMovableJoint,
    #[error(
        "its references expand the text to {bytes} bytes or more; flexjoint reads at most {max} (a URDF needs no entities: expand them with xacro)"
    )]
    EntityExpansion { bytes: u64, max: u64 },
    #[error("{bytes} bytes: larger than the {max} bytes flexjoint reads for this file")]
    TooLarge { bytes: u64, max: u64 },
}

/// ` (joints whose name ends in it: a, b)` when there are some (a renamed prefix is the usual cause).
fn near_names(near: &[String]) -> String {
    if near.is_empty() {
        String::new()
    } else {
        format!(" (joints whose name ends in it: {})", near.join(", "))
    }
}

/// A number as a person writes it: plain when moderate, in exponent form when huge or tiny
/// (`1e200`, not two hundred digits).
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a != 0.0 && a.is_finite() && !(1e-4..1e6).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// A loading error located in a file, at an item (link, joint, table entry), maybe at a line.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    pub file: PathBuf,
    pub line: Option<u32>,
    /// For example `joint 'joint2'` or `link 'payload'`; empty for file-level errors.
    pub item: String,
    pub kind: ErrorKind,
}

impl ModelError {
    pub fn new(file: &Path, line: Option<u32>, item: impl Into<String>, kind: ErrorKind) -> Self {
        ModelError {
            file: file.to_path_buf(),
            line,
            item: item.into(),
            kind,
        }
    }
}

/// `file:line: item: what`, the one format of every located message (errors and warnings),
/// on one line with control and bidirectional-text characters escaped.
fn located(
    f: &mut fmt::Formatter<'_>,
    file: &Path,
    line: Option<u32>,
    item: &str,
    what: &dyn fmt::Display,
) -> fmt::Result {
    // One line, whatever the names and values hold (they are the user's text).
    let mut text = file.display().to_string();
    if let Some(line) = line {
        text += &format!(":{line}");
    }
    if !item.is_empty() {
        text += &format!(": {item}");
    }
    text += &format!(": {what}");
    f.write_str(&crate::text::escape_line(&text))
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        located(f, &self.file, self.line, &self.item, &self.kind)
    }
}

impl std::error::Error for ModelError {}

/// Something a description does that loads but deserves the user's attention.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WarningKind {
    #[error(
        "inertia tensor is not positive semi-definite (principal moments {moments:?}) although its diagonal is: kept as given; the usual cause is an exporter's sign convention for ixy, ixz, iyz. M(q) is checked for positive definiteness wherever it is factorized"
    )]
    InertiaNotPsd { moments: [f64; 3] },
    #[error(
        "inertia tensor violates the triangle inequality by {excess:.2e} of the largest moment (principal moments {moments:?}); kept as given"
    )]
    InertiaTriangle { moments: [f64; 3], excess: f64 },
    #[error("a fixed joint carries <mimic joint={0:?}>: ignored (a fixed joint has no position to follow)")]
    MimicOnFixed(String),
}

/// A warning located like a [`ModelError`]: file, line, item.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelWarning {
    pub file: PathBuf,
    pub line: Option<u32>,
    pub item: String,
    pub kind: WarningKind,
}

impl fmt::Display for ModelWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        located(f, &self.file, self.line, &self.item, &self.kind)
    }
}

/// Line numbers of byte offsets; `\n`, `\r\n` and a lone `\r` each end a line.
/// Built once per file, so locating every item of a large file stays linear.
pub struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    pub fn new(text: &str) -> Self {
        let b = text.as_bytes();
        let mut starts = vec![0];
        for (k, &c) in b.iter().enumerate() {
            let ends_line = c == b'\n' || (c == b'\r' && b.get(k + 1) != Some(&b'\n'));
            if ends_line {
                starts.push(k + 1);
            }
        }
        LineIndex { starts }
    }

    /// 1-based line of the byte at `offset`.
    pub fn line(&self, offset: usize) -> u32 {
        u32::try_from(self.starts.partition_point(|&s| s <= offset)).unwrap_or(u32::MAX)
    }
}
