//! Relative motions and forward kinematics of the bodies, and U(q) = −Σ mᵢ g₀ᵀ x_cᵢ.

use super::algebra::*;
use crate::sym::{Id, Pool, Symbol};
use flexjoint_model::{JointKind, RobotModel};

/// Each body's motion relative to its parent (x_parent = r_rel · x_body + t_rel), its world
/// pose and centre of mass, gravity, and the potential energy.
pub(super) struct Kinematics {
    pub r_rel: Vec<M3>,
    pub t_rel: Vec<V3>,
    pub body_rotation: Vec<M3>,
    pub body_origin: Vec<V3>,
    pub com_position: Vec<V3>,
    pub g0: V3,
    pub potential_energy: Id,
}

pub(super) fn forward(p: &mut Pool, model: &RobotModel) -> Kinematics {
    let n = model.dof();
    // Relative motion of each body: x_parent = r_rel · x_body + t_rel.
    let mut r_rel: Vec<M3> = Vec::with_capacity(n);
    let mut t_rel: Vec<V3> = Vec::with_capacity(n);
    for (i, j) in model.joints.iter().enumerate() {
        let r0 = cm(p, &j.origin.rotation);
        let p0 = cv(p, j.origin.translation);
        match j.kind {
            JointKind::Prismatic => {
                let q = p.q(i, 0);
                let a = cv(p, j.origin.rotation * j.axis);
                let aq = [p.mul(a[0], q), p.mul(a[1], q), p.mul(a[2], q)];
                t_rel.push(vadd(p, &p0, &aq));
                r_rel.push(r0);
            }
            JointKind::Revolute | JointKind::Continuous => {
                let rq = axis_rotation(p, j.axis, Symbol::q(i, 0));
                r_rel.push(mat_mat(p, &r0, &rq));
                t_rel.push(p0);
            }
        }
    }

    // Forward kinematics in the world frame.
    let mut body_rotation: Vec<M3> = Vec::with_capacity(n);
    let mut body_origin: Vec<V3> = Vec::with_capacity(n);
    let mut com_position: Vec<V3> = Vec::with_capacity(n);
    for (i, j) in model.joints.iter().enumerate() {
        let (r, o) = match j.parent {
            None => (r_rel[i], t_rel[i]),
            Some(par) => {
                let rp = body_rotation[par];
                let op = body_origin[par];
                let r = mat_mat(p, &rp, &r_rel[i]);
                let d = mat_vec(p, &rp, &t_rel[i]);
                (r, vadd(p, &op, &d))
            }
        };
        let c = cv(p, j.body.com);
        let rc = mat_vec(p, &r, &c);
        com_position.push(vadd(p, &o, &rc));
        body_rotation.push(r);
        body_origin.push(o);
    }
    let g0 = cv(p, model.gravity);
    let mut u_terms = Vec::new();
    for (i, j) in model.joints.iter().enumerate() {
        let gx = p.dot(&g0, &com_position[i]);
        u_terms.push((gx, -j.body.mass));
    }
    let potential_energy = p.sum_of(u_terms, 0.0);

    Kinematics {
        r_rel,
        t_rel,
        body_rotation,
        body_origin,
        com_position,
        g0,
        potential_energy,
    }
}
