//! The validated robot model: the single input of the generator and of the
//! numeric reference algorithms.
//!
//! Joints are numbered depth-first from the root link, children in file order;
//! fixed joints are merged away, so body `i` is the rigid body moved by joint `i`.

use crate::error::{ErrorKind, ModelError, ModelWarning, WarningKind};
use crate::table::{self, Transmission};
use crate::urdf::{self, RawInertial, RawOrigin, RawRobot};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use std::collections::HashMap;
use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

/// File names inside a robot description folder.
pub const URDF_FILE: &str = "robot.urdf";
pub const TABLE_FILE: &str = "transmissions.toml";

/// Default gravity in the base frame, m/s².
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// A rigid transform: `x_parent = rotation · x_child + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

/// cos and sin of a constant angle, exact (0, ±1) within 1e-9 rad of a multiple of π/2.
/// Only for |k| ≤ 1e6 multiples: beyond that k·fl(π/2) is off by more than the tolerance
/// and the snap would pick the wrong quadrant, so huge angles use libm's exact reduction.
pub fn exact_cos_sin(angle: f64) -> (f64, f64) {
    let k = (angle / FRAC_PI_2).round();
    if k.abs() <= 1e6 && (angle - k * FRAC_PI_2).abs() < 1e-9 {
        match (k as i64).rem_euclid(4) {
            0 => (1.0, 0.0),
            1 => (0.0, 1.0),
            2 => (-1.0, 0.0),
            _ => (0.0, -1.0),
        }
    } else {
        (angle.cos(), angle.sin())
    }
}

impl Pose {
    pub fn identity() -> Self {
        Pose {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// URDF `<origin xyz rpy>`: R = Rz(yaw) Ry(pitch) Rx(roll).
    pub fn from_origin(o: &RawOrigin) -> Self {
        let (cr, sr) = exact_cos_sin(o.rpy.x);
        let (cp, sp) = exact_cos_sin(o.rpy.y);
        let (cy, sy) = exact_cos_sin(o.rpy.z);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
        let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
        let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
        Pose {
            rotation: rz * ry * rx,
            translation: o.xyz,
        }
    }

    /// `self ∘ child`: the pose of a frame given relative to `self`'s child frame.
    pub fn then(&self, child: &Pose) -> Pose {
        Pose {
            rotation: self.rotation * child.rotation,
            translation: self.rotation * child.translation + self.translation,
        }
    }
}

/// Mass properties of a rigid body in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, body-frame axes.
    pub inertia: Matrix3<f64>,
}

impl Body {
    pub fn massless() -> Self {
        Body {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
        }
    }

    fn from_inertial(i: &RawInertial) -> Self {
        let p = Pose::from_origin(&i.origin);
        Body {
            mass: i.mass,
            com: p.translation,
            inertia: p.rotation * i.inertia * p.rotation.transpose(),
        }
    }

    /// The same body expressed in a parent frame, `pose` mapping body to parent coordinates.
    pub fn expressed_in(&self, pose: &Pose) -> Body {
        Body {
            mass: self.mass,
            com: pose.rotation * self.com + pose.translation,
            inertia: pose.rotation * self.inertia * pose.rotation.transpose(),
        }
    }

    /// Two bodies in one frame combined into one (parallel-axis theorem). Massless parts
    /// keep their rotational inertia (as Pinocchio does for a mass-0 inertial).
    pub fn merged(&self, other: &Body) -> Body {
        let mass = self.mass + other.mass;
        let com = if mass > 0.0 {
            (self.com * self.mass + other.com * other.mass) / mass
        } else {
            Vector3::zeros()
        };
        let shift = |b: &Body| {
            let d = b.com - com;
            b.inertia + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * b.mass
        };
        Body {
            mass,
            com,
            inertia: shift(self) + shift(other),
        }
    }

    /// First moment m·c, body frame.
    pub fn first_moment(&self) -> Vector3<f64> {
        self.com * self.mass
    }

    /// Inertia about the body-frame origin: I_c + m(|c|² 1 − c cᵀ).
    pub fn inertia_about_origin(&self) -> Matrix3<f64> {
        let c = self.com;
        self.inertia + (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * self.mass
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Revolute with position limits.
    Revolute,
    /// Revolute without limits.
    Continuous,
    Prismatic,
}

impl JointKind {
    pub fn is_revolute(self) -> bool {
        !matches!(self, JointKind::Prismatic)
    }
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
        }
    }
}

/// Where a movable joint's position comes from (docs/model.md §1, mimic joints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coordinate {
    /// An independent coordinate of the robot: `q[k]`, `k` counting the driven joints in
    /// joint order. Its motor, transmission, limits and laws are the robot's.
    Driven(usize),
    /// A URDF `<mimic>`: `multiplier · q[master] + offset`, `master` a driven coordinate
    /// (chains of mimics are composed at loading).
    Mimic {
        master: usize,
        multiplier: f64,
        offset: f64,
    },
}

impl Coordinate {
    /// `(k, a, b)` with the joint's position `a · q[k] + b`.
    pub fn affine(self) -> (usize, f64, f64) {
        match self {
            Coordinate::Driven(k) => (k, 1.0, 0.0),
            Coordinate::Mimic {
                master,
                multiplier,
                offset,
            } => (master, multiplier, offset),
        }
    }

    pub fn is_driven(self) -> bool {
        matches!(self, Coordinate::Driven(_))
    }
}

/// A movable joint and the body it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// An independent coordinate, or a mimic of one.
    pub coordinate: Coordinate,
    /// Index of the joint whose body carries this joint; `None`: the fixed base.
    pub parent: Option<usize>,
    /// Joint frame relative to the parent body frame at q = 0 (fixed joints folded in).
    pub origin: Pose,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    pub limits: Option<(f64, f64)>,
    /// The URDF's `<limit effort>`: the largest joint torque (force) [N m or N], link side.
    pub effort: Option<f64>,
    /// The moved body in the joint frame: the child link with all links fixed to it.
    pub body: Body,
    /// Links that form the body: the child link first, then the merged ones.
    pub links: Vec<String>,
}

/// A validated robot: kinematic tree, inertias, gravity and (optionally) transmissions.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// Module-safe name: the description folder's name, else the URDF's robot name.
    pub name: String,
    pub urdf_path: PathBuf,
    pub table_path: Option<PathBuf>,
    /// Every movable joint in tree order (body `i` is moved by joint `i`), mimic joints
    /// included; [`RobotModel::driven_joints`] are the robot's coordinates.
    pub joints: Vec<Joint>,
    /// Gravity acceleration g₀ in the base frame.
    pub gravity: Vector3<f64>,
    /// One per joint, in joint order; `None` for a rigid robot (URDF only).
    pub transmissions: Option<Vec<Transmission>>,
    /// Links fixed to the base; their mass carries no dynamics.
    pub ground_links: Vec<String>,
    /// What loaded but deserves attention (the CLI prints these on stderr).
    pub warnings: Vec<ModelWarning>,
}

/// Relative tolerance of the inertia checks: vendor files carry round-off such as a
/// principal moment of −2e-22 beside 3e-6.
pub const INERTIA_TOLERANCE: f64 = 1e-9;

/// Principal moments below this [kg m²] are zero whatever their sign (icub has 1e-35).
pub const INERTIA_FLOOR: f64 = 1e-15;

/// Checks an `<inertial>`: mass ≥ 0 (0 is a massless frame link, as ROS exports them) and
/// no negative moment about a link axis (errors). An indefinite tensor with a positive
/// diagonal, beyond [`INERTIA_TOLERANCE`] of its largest moment, and a triangle-inequality
/// violation are warnings: vendor files have both, and Pinocchio loads them.
fn check_inertial(file: &Path, link: &urdf::RawLink) -> Result<Option<ModelWarning>, ModelError> {
    let Some(i) = &link.inertial else { return Ok(None) };
    let item = format!("link '{}'", link.name);
    let fail = |kind| Err(ModelError::new(file, Some(link.line), item.clone(), kind));
    if i.mass < 0.0 {
        return fail(ErrorKind::NegativeMass(i.mass));
    }
    let eig = SymmetricEigen::new(i.inertia).eigenvalues;
    let mut p = [eig[0], eig[1], eig[2]];
    p.sort_by(f64::total_cmp);
    let scale = p[0].abs().max(p[2].abs());
    let tol = INERTIA_TOLERANCE * scale + INERTIA_FLOOR;
    for (k, axis) in ["ixx", "iyy", "izz"].into_iter().enumerate() {
        if i.inertia[(k, k)] < -tol {
            return fail(ErrorKind::NegativeInertia {
                axis,
                value: i.inertia[(k, k)],
            });
        }
    }
    let warn = |kind| {
        Ok(Some(ModelWarning {
            file: file.to_path_buf(),
            line: Some(link.line),
            item: item.clone(),
            kind,
        }))
    };
    if p[0] < -tol {
        return warn(WarningKind::InertiaNotPsd { moments: p });
    }
    let excess = p[2] - (p[0] + p[1]);
    if excess > tol {
        return warn(WarningKind::InertiaTriangle {
            moments: p,
            excess: excess / scale,
        });
    }
    Ok(None)
}

impl RobotModel {
    /// Loads `DIR/robot.urdf` and, when present, `DIR/transmissions.toml`. A table entry
    /// that exists but cannot be read (a dangling or looping link, no permission) is an
    /// error, never "no table".
    pub fn load_dir(dir: &Path) -> Result<Self, ModelError> {
        let urdf = dir.join(URDF_FILE);
        let table = dir.join(TABLE_FILE);
        let has_table = match std::fs::symlink_metadata(&table) {
            Ok(_) => true,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => false,
            Err(e) => return Err(ModelError::new(&table, None, "", ErrorKind::Io(e.to_string()))),
        };
        let mut model = Self::load(&urdf, has_table.then_some(table.as_path()))?;
        if let Some(name) = dir.file_name().and_then(|n| n.to_str()) {
            model.name = name.to_string();
        }
        Ok(model)
    }

    /// Loads a URDF file and an optional transmission table.
    pub fn load(urdf_path: &Path, table_path: Option<&Path>) -> Result<Self, ModelError> {
        use crate::xml_limits::{MAX_TABLE_BYTES, MAX_URDF_BYTES};
        let read = |p: &Path, max: u64| {
            String::from_utf8(read_bounded(p, max)?).map_err(|e| {
                ModelError::new(
                    p,
                    None,
                    "",
                    ErrorKind::Io(format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to())),
                )
            })
        };
        let urdf_text = read(urdf_path, MAX_URDF_BYTES)?;
        let table = match table_path {
            None => None,
            Some(p) => Some((p, read(p, MAX_TABLE_BYTES)?)),
        };
        Self::from_sources(urdf_path, &urdf_text, table.as_ref().map(|(p, t)| (*p, t.as_str())))
    }

    /// Builds a model from texts; the paths only label errors.
    pub fn from_sources(urdf_path: &Path, urdf_text: &str, table: Option<(&Path, &str)>) -> Result<Self, ModelError> {
        let raw = urdf::parse(urdf_path, urdf_text)?;
        let mut model = build_tree(urdf_path, &raw)?;
        if let Some((tpath, ttext)) = table {
            let t = table::parse(tpath, ttext)?;
            model.attach_table(tpath, t)?;
        }
        Ok(model)
    }

    fn attach_table(&mut self, file: &Path, t: table::Table) -> Result<(), ModelError> {
        let mut by_name: HashMap<&str, Transmission> = HashMap::new();
        let driven: Vec<&str> = self.joint_names();
        for (name, line, tr) in &t.entries {
            let at = |kind| {
                Err(ModelError::new(
                    file,
                    Some(*line),
                    format!("table entry '{name}'"),
                    kind,
                ))
            };
            match self.joints.iter().find(|j| &j.name == name) {
                None => return at(ErrorKind::UnknownTableJoint(name.clone())),
                Some(j) => {
                    if let Coordinate::Mimic { master, .. } = j.coordinate {
                        return at(ErrorKind::TableEntryForMimic {
                            joint: name.clone(),
                            master: driven.get(master).copied().unwrap_or("?").to_string(),
                        });
                    }
                }
            }
            by_name.insert(name, *tr);
        }
        let mut list = Vec::with_capacity(self.dof());
        for j in self.driven_joints() {
            match by_name.get(j.name.as_str()) {
                Some(tr) => list.push(*tr),
                None => {
                    return Err(ModelError::new(
                        file,
                        None,
                        format!("joint '{}'", j.name),
                        ErrorKind::MissingTableJoint(j.name.clone()),
                    ));
                }
            }
        }
        if let Some(g) = t.gravity {
            self.gravity = Vector3::from(g);
        }
        self.transmissions = Some(list);
        self.table_path = Some(file.to_path_buf());
        Ok(())
    }

    /// Number of independent coordinates: the driven joints (mimic joints follow them).
    pub fn dof(&self) -> usize {
        self.joints.iter().filter(|j| j.coordinate.is_driven()).count()
    }

    /// The driven joints in coordinate order: `q[k]` is the position of the k-th.
    pub fn driven_joints(&self) -> impl Iterator<Item = &Joint> + '_ {
        self.joints.iter().filter(|j| j.coordinate.is_driven())
    }

    /// Whether some joint mimics another (the dynamics are then projected, docs/model.md §1).
    pub fn has_mimic_joints(&self) -> bool {
        self.joints.iter().any(|j| !j.coordinate.is_driven())
    }

    /// Names of the driven joints, in coordinate order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.driven_joints().map(|j| j.name.as_str()).collect()
    }

    /// The largest motor torque of each joint [N m] at the motor shaft: the table's
    /// `torque_max`, else the URDF's effort / k_r, else ∞ (no limit); `None` without a table.
    pub fn motor_torque_limits(&self) -> Option<Vec<f64>> {
        let ts = self.transmissions.as_ref()?;
        Some(
            self.driven_joints()
                .zip(ts)
                .map(|(j, t)| {
                    t.torque_max
                        .or(j.effort.map(|e| e / t.gear_ratio))
                        .unwrap_or(f64::INFINITY)
                })
                .collect(),
        )
    }
}

impl RobotModel {
    /// The robot with every coordinate but `keep` locked at its value in `q` (one per
    /// coordinate; a mimic joint is kept or locked with its master): a locked joint becomes a fixed one, its body merged into the body that carries
    /// it (parallel-axis theorem), its motion folded into its children's origins. The kept
    /// joints' M, C, g and the whole elastic model with the others held are those of the
    /// full robot at `q` (the study's joint pair, on any number of joints). `keep` must be
    /// increasing indices and `q` have one finite entry per coordinate (else `None`).
    pub fn with_joints_locked(&self, keep: &[usize], q: &[f64]) -> Option<RobotModel> {
        let n = self.dof();
        if q.len() != n
            || !q.iter().all(|v| v.is_finite())
            || keep.is_empty()
            || !keep.windows(2).all(|w| w[0] < w[1])
            || keep.last().is_some_and(|&k| k >= n)
        {
            return None;
        }
        // Where each original joint's body now is: (new joint or the base, pose in its frame).
        let mut host: Vec<(Option<usize>, Pose)> = Vec::with_capacity(self.joints.len());
        let mut joints: Vec<Joint> = Vec::with_capacity(keep.len());
        let mut ground_links = self.ground_links.clone();
        for j in &self.joints {
            let (parent, at) = match j.parent {
                None => (None, Pose::identity()),
                Some(p) => host[p],
            };
            let origin = at.then(&j.origin);
            // A mimic joint is kept with its master and locked with it.
            let (k, a, b) = j.coordinate.affine();
            if let Ok(new_k) = keep.binary_search(&k) {
                let mut kept = j.clone();
                kept.parent = parent;
                kept.origin = origin;
                kept.coordinate = match j.coordinate {
                    Coordinate::Driven(_) => Coordinate::Driven(new_k),
                    Coordinate::Mimic { multiplier, offset, .. } => Coordinate::Mimic {
                        master: new_k,
                        multiplier,
                        offset,
                    },
                };
                joints.push(kept);
                host.push((Some(joints.len() - 1), Pose::identity()));
            } else {
                let value = a * q[k] + b;
                let motion = match j.kind {
                    JointKind::Prismatic => Pose {
                        rotation: Matrix3::identity(),
                        translation: j.axis * value,
                    },
                    JointKind::Revolute | JointKind::Continuous => Pose {
                        rotation: *nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(j.axis), value)
                            .matrix(),
                        translation: Vector3::zeros(),
                    },
                };
                let pose = origin.then(&motion);
                match parent {
                    None => ground_links.extend(j.links.iter().cloned()),
                    Some(b) => {
                        joints[b].body = joints[b].body.merged(&j.body.expressed_in(&pose));
                        joints[b].links.extend(j.links.iter().cloned());
                    }
                }
                host.push((parent, pose));
            }
        }
        Some(RobotModel {
            name: self.name.clone(),
            urdf_path: self.urdf_path.clone(),
            table_path: self.table_path.clone(),
            joints,
            gravity: self.gravity,
            transmissions: self
                .transmissions
                .as_ref()
                .map(|ts| keep.iter().map(|&k| ts[k]).collect()),
            ground_links,
            warnings: Vec::new(),
        })
    }
}

fn build_tree(file: &Path, raw: &RawRobot) -> Result<RobotModel, ModelError> {
    if raw.links.is_empty() {
        return Err(ModelError::new(file, None, "", ErrorKind::NoLinks));
    }
    let mut warnings = Vec::new();
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (k, l) in raw.links.iter().enumerate() {
        if link_index.insert(&l.name, k).is_some() {
            return Err(ModelError::new(
                file,
                Some(l.line),
                format!("link '{}'", l.name),
                ErrorKind::Duplicate(l.name.clone()),
            ));
        }
        warnings.extend(check_inertial(file, l)?);
    }
    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    let mut parent_joint_of: HashMap<usize, usize> = HashMap::new(); // child link -> joint
    for (k, j) in raw.joints.iter().enumerate() {
        let item = format!("joint '{}'", j.name);
        let err = |kind| ModelError::new(file, Some(j.line), item.clone(), kind);
        if joint_names.insert(&j.name, ()).is_some() {
            return Err(err(ErrorKind::Duplicate(j.name.clone())));
        }
        match j.kind.as_str() {
            "revolute" | "continuous" | "prismatic" | "fixed" => {}
            other => return Err(err(ErrorKind::UnsupportedJointType(other.to_string()))),
        }
        if let (Some(m), "fixed") = (&j.mimic, j.kind.as_str()) {
            warnings.push(ModelWarning {
                file: file.to_path_buf(),
                line: Some(m.line),
                item: item.clone(),
                kind: WarningKind::MimicOnFixed(m.joint.clone()),
            });
        }
        if !link_index.contains_key(j.parent.as_str()) {
            return Err(err(ErrorKind::UnknownLink(j.parent.clone())));
        }
        let Some(&child) = link_index.get(j.child.as_str()) else {
            return Err(err(ErrorKind::UnknownLink(j.child.clone())));
        };
        if j.kind != "fixed" && j.axis.norm() < 1e-12 {
            return Err(err(ErrorKind::ZeroAxis([j.axis.x, j.axis.y, j.axis.z])));
        }
        if let Some(&first) = parent_joint_of.get(&child) {
            return Err(err(ErrorKind::ClosedLoop {
                link: j.child.clone(),
                first: raw.joints[first].name.clone(),
                second: j.name.clone(),
            }));
        }
        parent_joint_of.insert(child, k);
    }
    // Joints by parent link, in file order: the traversal below stays linear in the file.
    let mut children_of: Vec<Vec<usize>> = vec![Vec::new(); raw.links.len()];
    for (k, j) in raw.joints.iter().enumerate() {
        children_of[link_index[j.parent.as_str()]].push(k);
    }
    let roots: Vec<usize> = (0..raw.links.len())
        .filter(|k| !parent_joint_of.contains_key(k))
        .collect();
    let root = match roots.as_slice() {
        [] => return Err(ModelError::new(file, None, "", ErrorKind::NoRoot)),
        [r] => *r,
        many => {
            let names: Vec<String> = many.iter().map(|&k| format!("'{}'", raw.links[k].name)).collect();
            return Err(ModelError::new(
                file,
                Some(raw.links[many[1]].line),
                "",
                ErrorKind::SeveralRoots(names.join(", ")),
            ));
        }
    };

    let mut model = RobotModel {
        name: raw.name.clone(),
        urdf_path: file.to_path_buf(),
        table_path: None,
        joints: Vec::new(),
        gravity: Vector3::from(DEFAULT_GRAVITY),
        transmissions: None,
        ground_links: Vec::new(),
        warnings,
    };
    let mut visited = vec![false; raw.links.len()];
    // Depth-first pre-order, children in file order. A stack item is a link, the body it
    // joins (or starts, when reached through a movable joint) and its pose in that body.
    let mut stack: Vec<(usize, Option<usize>, Pose, Option<&urdf::RawJoint>)> =
        vec![(root, None, Pose::identity(), None)];
    while let Some((link, mut body, mut pose, via)) = stack.pop() {
        visited[link] = true;
        let l = &raw.links[link];
        if let Some(j) = via {
            let kind = match (j.kind.as_str(), j.limit) {
                ("prismatic", _) => JointKind::Prismatic,
                ("revolute", Some(_)) => JointKind::Revolute,
                _ => JointKind::Continuous,
            };
            model.joints.push(Joint {
                name: j.name.clone(),
                kind,
                coordinate: Coordinate::Driven(model.joints.len()),
                parent: body,
                origin: pose,
                axis: j.axis.normalize(),
                limits: if kind == JointKind::Continuous { None } else { j.limit },
                effort: j.effort,
                body: Body::massless(),
                links: Vec::new(),
            });
            body = Some(model.joints.len() - 1);
            pose = Pose::identity();
        }
        match body {
            None => model.ground_links.push(l.name.clone()),
            Some(b) => {
                if let Some(i) = &l.inertial {
                    let part = Body::from_inertial(i).expressed_in(&pose);
                    model.joints[b].body = model.joints[b].body.merged(&part);
                }
                model.joints[b].links.push(l.name.clone());
            }
        }
        let next: Vec<_> = children_of[link]
            .iter()
            .map(|&k| {
                let j = &raw.joints[k];
                let origin = pose.then(&Pose::from_origin(&j.origin));
                (
                    link_index[j.child.as_str()],
                    body,
                    origin,
                    (j.kind != "fixed").then_some(j),
                )
            })
            .collect();
        // Reversed so that they pop in file order.
        stack.extend(next.into_iter().rev());
    }
    if let Some(k) = visited.iter().position(|v| !v) {
        return Err(ModelError::new(
            file,
            Some(raw.links[k].line),
            format!("link '{}'", raw.links[k].name),
            ErrorKind::Unreachable(raw.links[k].name.clone()),
        ));
    }
    if model.joints.is_empty() {
        return Err(ModelError::new(file, None, "", ErrorKind::NoMovableJoint));
    }
    resolve_mimics(file, raw, &mut model)?;
    Ok(model)
}

/// Gives each `<mimic>` joint its driven master (chains composed: q = a₁(a₂ q_m + b₂) + b₁),
/// then numbers the driven joints' coordinates in joint order. A master that is unknown,
/// fixed, or part of a cycle of mimics is an error at the `<mimic>`'s line.
fn resolve_mimics(file: &Path, raw: &RawRobot, model: &mut RobotModel) -> Result<(), ModelError> {
    let raw_of: HashMap<&str, &urdf::RawJoint> = raw.joints.iter().map(|j| (j.name.as_str(), j)).collect();
    let tree_index: HashMap<&str, usize> = (model.joints.iter().enumerate())
        .map(|(i, j)| (j.name.as_str(), i))
        .collect();
    let mimic_of = |name: &str| {
        raw_of
            .get(name)
            .and_then(|j| j.mimic.as_ref().filter(|_| j.kind != "fixed"))
    };
    // (tree index of the driven master, multiplier, offset) per joint; each joint is
    // resolved once (the chains are memoized), so loading stays linear in the file.
    let mut affine: Vec<Option<(usize, f64, f64)>> = vec![None; model.joints.len()];
    let mut on_path = vec![false; model.joints.len()];
    for start in 0..model.joints.len() {
        // Walk to a driven or already resolved joint, then compose back along the path.
        let mut path: Vec<(usize, f64, f64)> = Vec::new();
        let mut at = start;
        let resolved = loop {
            if let Some(r) = affine[at] {
                break r;
            }
            let name = model.joints[at].name.as_str();
            let Some(m) = mimic_of(name) else { break (at, 1.0, 0.0) };
            let err = |kind| Err(ModelError::new(file, Some(m.line), format!("joint '{name}'"), kind));
            let Some(&next) = tree_index.get(m.joint.as_str()) else {
                return match raw_of.get(m.joint.as_str()) {
                    Some(_) => err(ErrorKind::MimicOfFixed(m.joint.clone())),
                    None => err(ErrorKind::MimicUnknownJoint {
                        name: m.joint.clone(),
                        near: (raw.joints.iter())
                            .filter(|j| !m.joint.is_empty() && j.name.ends_with(m.joint.as_str()))
                            .take(3)
                            .map(|j| j.name.clone())
                            .collect(),
                    }),
                };
            };
            on_path[at] = true;
            path.push((at, m.multiplier, m.offset));
            if on_path[next] {
                let from = path.iter().position(|p| p.0 == next).unwrap_or(0);
                let mut names: Vec<&str> = path[from..].iter().map(|p| model.joints[p.0].name.as_str()).collect();
                names.push(model.joints[next].name.as_str());
                return err(ErrorKind::MimicCycle(names.join(" → ")));
            }
            at = next;
        };
        affine[at] = Some(resolved);
        let (master, mut a, mut b) = resolved;
        // q_j = m_a · q_next + m_b with q_next = a · q_master + b.
        for &(j, ma, mb) in path.iter().rev() {
            (a, b) = (ma * a, ma * b + mb);
            affine[j] = Some((master, a, b));
            on_path[j] = false;
        }
    }
    let affine: Vec<(usize, f64, f64)> = affine
        .into_iter()
        .map(|r| r.unwrap_or((usize::MAX, 1.0, 0.0)))
        .collect();
    let mut coordinate_of_tree = vec![usize::MAX; model.joints.len()];
    let mut k = 0;
    for (i, &(master, _, _)) in affine.iter().enumerate() {
        if master == i {
            coordinate_of_tree[i] = k;
            k += 1;
        }
    }
    for (j, &(master, a, b)) in model.joints.iter_mut().zip(&affine) {
        let master = coordinate_of_tree[master];
        j.coordinate = if mimic_of(&j.name).is_none() {
            Coordinate::Driven(master)
        } else {
            Coordinate::Mimic {
                master,
                multiplier: a,
                offset: b,
            }
        };
    }
    Ok(())
}

/// The bytes of the file at `p`, at most `max` of them: the size is checked before the file
/// is read, and the read stops at the bound (a FIFO or a growing file has no size to check).
/// The one bounded read of flexjoint's inputs (descriptions, an FMU's resources and library).
pub fn read_bounded(p: &Path, max: u64) -> Result<Vec<u8>, ModelError> {
    use std::io::Read;
    let io = |e: std::io::Error| ModelError::new(p, None, "", ErrorKind::Io(e.to_string()));
    let file = std::fs::File::open(p).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    let too_large = |bytes| ModelError::new(p, None, "", ErrorKind::TooLarge { bytes, max });
    if len > max {
        return Err(too_large(len));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(max + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}
