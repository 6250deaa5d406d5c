//! M(q) by the composite-rigid-body recursion (docs/model.md §2, (2.10)), on symbolic scalars.

use super::algebra::*;
use crate::sym::{Id, Pool};
use flexjoint_model::{JointKind, RobotModel};

/// Composite-rigid-body recursion on symbolic scalars, body frames at the joint origins.
///
/// A composite body is (mass m, first moment h = m c, inertia J about the frame origin);
/// moved into the parent frame by x ↦ R x + t: h' = R h + m t,
/// J' = R J Rᵀ − ([t]×[Rh]× + [Rh]×[t]×) − m [t]×².
pub(super) fn crba(p: &mut Pool, model: &RobotModel, r_rel: &[M3], t_rel: &[V3]) -> Vec<Vec<Id>> {
    let n = model.joints.len();
    let zero = p.zero();
    let mut mass: Vec<f64> = model.joints.iter().map(|j| j.body.mass).collect();
    let mut h: Vec<V3> = model.joints.iter().map(|j| cv(p, j.body.first_moment())).collect();
    let mut jm: Vec<M3> = model
        .joints
        .iter()
        .map(|j| cm(p, &j.body.inertia_about_origin()))
        .collect();
    for i in (0..n).rev() {
        let Some(par) = model.joints[i].parent else { continue };
        let (r, t) = (&r_rel[i], &t_rel[i]);
        let rh = mat_vec(p, r, &h[i]);
        let mtv = [p.scale(t[0], mass[i]), p.scale(t[1], mass[i]), p.scale(t[2], mass[i])];
        let h_new = vadd(p, &rh, &mtv);
        let rj = mat_mat(p, r, &jm[i]);
        let rjrt = mat_mat(p, &rj, &transpose(r));
        // −([t]×[Rh]× + [Rh]×[t]×) = 2 (t·Rh) 1 − Rh tᵀ − t Rhᵀ, and −m[t]×² = m(|t|² 1 − t tᵀ).
        let t_dot_rh = p.dot(t, &rh);
        let t_dot_t = p.dot(t, t);
        let mut jp = rjrt;
        for a in 0..3 {
            for b in 0..3 {
                let mut terms = vec![(jp[a][b], 1.0)];
                let x = p.mul(rh[a], t[b]);
                let y = p.mul(t[a], rh[b]);
                terms.push((x, -1.0));
                terms.push((y, -1.0));
                let tt = p.mul(t[a], t[b]);
                terms.push((tt, -mass[i]));
                if a == b {
                    terms.push((t_dot_rh, 2.0));
                    terms.push((t_dot_t, mass[i]));
                }
                jp[a][b] = p.sum_of(terms, 0.0);
            }
        }
        mass[par] += mass[i];
        h[par] = vadd(p, &h[par], &h_new);
        for a in 0..3 {
            for b in 0..3 {
                jm[par][a][b] = p.add(jm[par][a][b], jp[a][b]);
            }
        }
    }
    let mut m = vec![vec![zero; n]; n];
    for i in 0..n {
        let a = cv(p, model.joints[i].axis);
        // Spatial force (moment about the origin, force) of the composite moving along Sᵢ.
        let (mut mom, mut force) = if model.joints[i].kind == JointKind::Prismatic {
            (cross(p, &h[i], &a), vscale(p, &a, mass[i]))
        } else {
            (mat_vec(p, &jm[i], &a), cross(p, &a, &h[i]))
        };
        let mut k = i;
        loop {
            let ak = cv(p, model.joints[k].axis);
            let v = if model.joints[k].kind == JointKind::Prismatic {
                p.dot(&ak, &force)
            } else {
                p.dot(&ak, &mom)
            };
            m[i][k] = v;
            m[k][i] = v;
            let Some(par) = model.joints[k].parent else { break };
            let rf = mat_vec(p, &r_rel[k], &force);
            let rn = mat_vec(p, &r_rel[k], &mom);
            let txf = cross(p, &t_rel[k], &rf);
            mom = vadd(p, &rn, &txf);
            force = rf;
            k = par;
        }
    }
    m
}
