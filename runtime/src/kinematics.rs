//! Numeric forward kinematics in the world frame, the shared first pass of the
//! reference algorithms (written independently of the symbolic derivation).

use flexjoint_model::{JointKind, RobotModel};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// World-frame kinematic state of every body (the "data" of a computation).
#[derive(Debug, Clone)]
pub struct KinematicsData {
    pub rotation: Vec<Matrix3<f64>>,
    /// Joint (= body frame) origin.
    pub origin: Vec<Vector3<f64>>,
    /// Joint axis, world frame.
    pub axis: Vec<Vector3<f64>>,
    /// Centre of mass, world frame.
    pub com: Vec<Vector3<f64>>,
    /// Inertia about the centre of mass, world axes.
    pub inertia: Vec<Matrix3<f64>>,
}

impl KinematicsData {
    /// One entry per body (per movable joint, mimic joints included).
    pub fn new(model: &RobotModel) -> Self {
        let n = model.joints.len();
        KinematicsData {
            rotation: vec![Matrix3::identity(); n],
            origin: vec![Vector3::zeros(); n],
            axis: vec![Vector3::zeros(); n],
            com: vec![Vector3::zeros(); n],
            inertia: vec![Matrix3::zeros(); n],
        }
    }
}

/// Fills `data` for configuration `q` (one value per coordinate; a mimic joint's position
/// is `a q[k] + b`).
pub fn forward_kinematics(model: &RobotModel, data: &mut KinematicsData, q: &[f64]) {
    for (i, j) in model.joints.iter().enumerate() {
        let (k, a, b) = j.coordinate.affine();
        let qi = a * q[k] + b;
        let (r_p, o_p) = match j.parent {
            None => (Matrix3::identity(), Vector3::zeros()),
            Some(p) => (data.rotation[p], data.origin[p]),
        };
        let r_joint = r_p * j.origin.rotation;
        let o_joint = o_p + r_p * j.origin.translation;
        let axis_w = r_joint * j.axis;
        let (r, o) = match j.kind {
            JointKind::Prismatic => (r_joint, o_joint + axis_w * qi),
            JointKind::Revolute | JointKind::Continuous => {
                let rot = Rotation3::from_axis_angle(&Unit::new_normalize(j.axis), qi);
                (r_joint * rot.matrix(), o_joint)
            }
        };
        data.rotation[i] = r;
        data.origin[i] = o;
        data.axis[i] = axis_w;
        data.com[i] = o + r * j.body.com;
        data.inertia[i] = r * j.body.inertia * r.transpose();
    }
}
