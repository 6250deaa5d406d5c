//! Composite-rigid-body algorithm, numeric, world frame: the joint-space inertia M(q).

use crate::kinematics::{KinematicsData, forward_kinematics};
use flexjoint_model::{JointKind, RobotModel};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Work space of [`crba`].
#[derive(Debug, Clone)]
pub struct CrbaData {
    pub kin: KinematicsData,
    mass: Vec<f64>,
    com: Vec<Vector3<f64>>,
    inertia: Vec<Matrix3<f64>>,
    pub m: DMatrix<f64>,
}

impl CrbaData {
    pub fn new(model: &RobotModel) -> Self {
        let n = model.joints.len();
        CrbaData {
            kin: KinematicsData::new(model),
            mass: vec![0.0; n],
            com: vec![Vector3::zeros(); n],
            inertia: vec![Matrix3::zeros(); n],
            m: DMatrix::zeros(model.dof(), model.dof()),
        }
    }
}

fn shift(inertia: &Matrix3<f64>, mass: f64, d: &Vector3<f64>) -> Matrix3<f64> {
    inertia + (Matrix3::identity() * d.dot(d) - d * d.transpose()) * mass
}

/// M(q) into `data.m`, in the coordinates: with mimic joints M = Gᵀ M_joints G, G the
/// constant ∂q_joints/∂q (docs/model.md §1).
pub fn crba<'a>(model: &RobotModel, data: &'a mut CrbaData, q: &[f64]) -> &'a DMatrix<f64> {
    forward_kinematics(model, &mut data.kin, q);
    let n = model.joints.len();
    data.m.fill(0.0);
    let k = &data.kin;
    for i in 0..n {
        data.mass[i] = model.joints[i].body.mass;
        data.com[i] = k.com[i];
        data.inertia[i] = k.inertia[i];
    }
    // Composite bodies (mass, COM, inertia about the COM), leaves first.
    for i in (0..n).rev() {
        if let Some(p) = model.joints[i].parent {
            let (m1, m2) = (data.mass[p], data.mass[i]);
            let m = m1 + m2;
            if m > 0.0 {
                let c = (data.com[p] * m1 + data.com[i] * m2) / m;
                data.inertia[p] =
                    shift(&data.inertia[p], m1, &(data.com[p] - c)) + shift(&data.inertia[i], m2, &(data.com[i] - c));
                data.com[p] = c;
                data.mass[p] = m;
            }
        }
    }
    for i in 0..n {
        let (z, o) = (k.axis[i], k.origin[i]);
        let (m, c) = (data.mass[i], data.com[i]);
        // Force and moment (about o) that give the composite a unit acceleration along joint i.
        let (f, mo) = match model.joints[i].kind {
            JointKind::Prismatic => {
                let f = z * m;
                (f, (c - o).cross(&f))
            }
            _ => {
                let f = z.cross(&(c - o)) * m;
                (f, data.inertia[i] * z + (c - o).cross(&f))
            }
        };
        let (ci, gi, _) = model.joints[i].coordinate.affine();
        let mut j = Some(i);
        while let Some(a) = j {
            let za = k.axis[a];
            let v = match model.joints[a].kind {
                JointKind::Prismatic => za.dot(&f),
                _ => za.dot(&(mo + (o - k.origin[a]).cross(&f))),
            };
            // M_joints[a][i] (and [i][a]) projected: G[a][ca] G[i][ci] into M[ca][ci] and [ci][ca].
            let (ca, ga, _) = model.joints[a].coordinate.affine();
            let w = ga * gi * v;
            data.m[(ca, ci)] += w;
            if a != i {
                data.m[(ci, ca)] += w;
            }
            j = model.joints[a].parent;
        }
    }
    &data.m
}
