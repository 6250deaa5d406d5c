//! Relative motions and forward kinematics of the bodies, and U(q) = −Σ mᵢ g₀ᵀ x_cᵢ.

use super::algebra::*;
use crate::sym::{Id, Pool, Symbol};
use flexjoint_model::model::exact_cos_sin;
use flexjoint_model::{Coordinate, JointKind, RobotModel};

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
    let n = model.joints.len();
    // Relative motion of each body: x_parent = r_rel · x_body + t_rel.
    let mut r_rel: Vec<M3> = Vec::with_capacity(n);
    let mut t_rel: Vec<V3> = Vec::with_capacity(n);
    for j in &model.joints {
        let r0 = cm(p, &j.origin.rotation);
        let p0 = cv(p, j.origin.translation);
        match j.kind {
            JointKind::Prismatic => {
                let q = joint_position(p, j.coordinate);
                let a = cv(p, j.origin.rotation * j.axis);
                let aq = [p.mul(a[0], q), p.mul(a[1], q), p.mul(a[2], q)];
                t_rel.push(vadd(p, &p0, &aq));
                r_rel.push(r0);
            }
            JointKind::Revolute | JointKind::Continuous => {
                let (s, c) = joint_sin_cos(p, j.coordinate);
                let rq = axis_rotation(p, j.axis, s, c);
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

/// A joint's position `a q_k + b` (docs/model.md §1, mimic joints).
fn joint_position(p: &mut Pool, coordinate: Coordinate) -> Id {
    let (k, a, b) = coordinate.affine();
    let q = p.q(k, 0);
    if coordinate.is_driven() {
        q
    } else {
        p.sum_of(vec![(q, a)], b)
    }
}

/// sin and cos of a revolute joint's angle `a q_k + b`: of `q_k` itself when driven; for a
/// mimic with a = ±1, sin(±q_k + b) = ±cos b sin q_k + sin b cos q_k and its cosine, so the
/// joint shares its master's sin and cos; otherwise sin and cos of the angle [`Symbol::Angle`].
fn joint_sin_cos(p: &mut Pool, coordinate: Coordinate) -> (Id, Id) {
    let (k, a, b) = coordinate.affine();
    let q = Symbol::q(k, 0);
    match coordinate {
        Coordinate::Driven(_) => (p.sin(q), p.cos(q)),
        Coordinate::Mimic { .. } if a.abs() == 1.0 => {
            let (sk, ck) = (p.sin(q), p.cos(q));
            let (cb, sb) = exact_cos_sin(b);
            let s = p.sum_of(vec![(sk, a * cb), (ck, sb)], 0.0);
            let c = p.sum_of(vec![(ck, cb), (sk, -a * sb)], 0.0);
            (s, c)
        }
        Coordinate::Mimic { .. } => {
            let angle = p.angle(k, a, b);
            (p.sin(angle), p.cos(angle))
        }
    }
}
