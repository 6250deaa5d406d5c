//! Recursive Newton–Euler inverse dynamics, numeric, world frame: τ = M q̈ + C q̇ + g.

use crate::kinematics::{KinematicsData, forward_kinematics};
use flexjoint_model::{JointKind, RobotModel};
use nalgebra::Vector3;

/// Work space of [`rnea`]; allocate once per model, reuse per call.
#[derive(Debug, Clone)]
pub struct RneaData {
    pub kin: KinematicsData,
    omega: Vec<Vector3<f64>>,
    omega_dot: Vec<Vector3<f64>>,
    acc: Vec<Vector3<f64>>,
    force: Vec<Vector3<f64>>,
    moment: Vec<Vector3<f64>>,
    pub tau: Vec<f64>,
}

impl RneaData {
    pub fn new(model: &RobotModel) -> Self {
        let n = model.joints.len();
        RneaData {
            kin: KinematicsData::new(model),
            omega: vec![Vector3::zeros(); n],
            omega_dot: vec![Vector3::zeros(); n],
            acc: vec![Vector3::zeros(); n],
            force: vec![Vector3::zeros(); n],
            moment: vec![Vector3::zeros(); n],
            tau: vec![0.0; model.dof()],
        }
    }
}

/// Joint forces for motion (q, q̇, q̈) under the model's gravity; the result is `data.tau`.
/// All in the coordinates: a mimic joint moves at `a q̇[k]`, and its force adds `a τ` to
/// coordinate `k` (τ = Gᵀ τ_joints, docs/model.md §1).
pub fn rnea<'a>(model: &RobotModel, data: &'a mut RneaData, q: &[f64], qd: &[f64], qdd: &[f64]) -> &'a [f64] {
    forward_kinematics(model, &mut data.kin, q);
    let k = &data.kin;
    let n = model.joints.len();
    for (i, j) in model.joints.iter().enumerate() {
        let z = k.axis[i];
        let (c, g, _) = j.coordinate.affine();
        let (qd_i, qdd_i) = (g * qd[c], g * qdd[c]);
        let (w_p, wd_p, a_p, o_p) = match j.parent {
            // Gravity as an upward acceleration of the base.
            None => (Vector3::zeros(), Vector3::zeros(), -model.gravity, Vector3::zeros()),
            Some(p) => (data.omega[p], data.omega_dot[p], data.acc[p], k.origin[p]),
        };
        let r = k.origin[i] - o_p;
        let mut a = a_p + wd_p.cross(&r) + w_p.cross(&w_p.cross(&r));
        let (w, wd) = match j.kind {
            JointKind::Prismatic => {
                a += z * qdd_i + w_p.cross(&(z * qd_i)) * 2.0;
                (w_p, wd_p)
            }
            JointKind::Revolute | JointKind::Continuous => (w_p + z * qd_i, wd_p + z * qdd_i + w_p.cross(&(z * qd_i))),
        };
        let rc = k.com[i] - k.origin[i];
        let a_c = a + wd.cross(&rc) + w.cross(&w.cross(&rc));
        let f = a_c * j.body.mass;
        let inertia = k.inertia[i];
        data.omega[i] = w;
        data.omega_dot[i] = wd;
        data.acc[i] = a;
        data.force[i] = f;
        data.moment[i] = inertia * wd + w.cross(&(inertia * w)) + rc.cross(&f);
    }
    data.tau.fill(0.0);
    for i in (0..n).rev() {
        let z = k.axis[i];
        let (c, g, _) = model.joints[i].coordinate.affine();
        data.tau[c] += g * match model.joints[i].kind {
            JointKind::Prismatic => z.dot(&data.force[i]),
            _ => z.dot(&data.moment[i]),
        };
        if let Some(p) = model.joints[i].parent {
            let f = data.force[i];
            let arm = k.origin[i] - k.origin[p];
            data.force[p] += f;
            let m = data.moment[i] + arm.cross(&f);
            data.moment[p] += m;
        }
    }
    &data.tau
}
