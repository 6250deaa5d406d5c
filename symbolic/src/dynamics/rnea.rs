//! n(q, q̇) and g(q) by the recursive Newton–Euler algorithm, on symbolic scalars.

use super::algebra::*;
use crate::sym::{Id, Pool};
use flexjoint_model::{JointKind, RobotModel};

/// Recursive Newton–Euler on symbolic scalars: τ = M q̈ + C q̇ + g for the given q̇, q̈.
pub(super) fn rnea(
    p: &mut Pool,
    model: &RobotModel,
    r_rel: &[M3],
    t_rel: &[V3],
    qd: &[Id],
    qdd: &[Id],
    g0: &V3,
) -> Vec<Id> {
    let n = model.joints.len();
    let zero = p.zero();
    let mut omega: Vec<V3> = Vec::with_capacity(n);
    let mut omega_dot: Vec<V3> = Vec::with_capacity(n);
    let mut acc: Vec<V3> = Vec::with_capacity(n); // linear acceleration of the frame origin, gravity as −g₀
    let mut force: Vec<V3> = Vec::with_capacity(n);
    let mut moment: Vec<V3> = Vec::with_capacity(n);
    let minus_g = vscale(p, g0, -1.0);
    for (i, j) in model.joints.iter().enumerate() {
        let (w_p, wd_p, a_p) = match j.parent {
            None => ([zero; 3], [zero; 3], minus_g),
            Some(par) => (omega[par], omega_dot[par], acc[par]),
        };
        let rt = transpose(&r_rel[i]);
        let t = &t_rel[i];
        // Origin acceleration carried from the parent, in the parent frame.
        let wxt = cross(p, &w_p, t);
        let wxwxt = cross(p, &w_p, &wxt);
        let wdxt = cross(p, &wd_p, t);
        let a_sum = vadd(p, &a_p, &wdxt);
        let a_sum = vadd(p, &a_sum, &wxwxt);
        let mut a_i = mat_vec(p, &rt, &a_sum);
        let mut w_i = mat_vec(p, &rt, &w_p);
        let mut wd_i = mat_vec(p, &rt, &wd_p);
        let axis = cv(p, j.axis);
        let s_qd = vmul(p, &axis, qd[i]);
        let s_qdd = vmul(p, &axis, qdd[i]);
        if j.kind == JointKind::Prismatic {
            // v̇ += a q̈ + 2 ω × a q̇ (ω unchanged by a prismatic joint).
            let cor = cross(p, &w_i, &s_qd);
            let cor2 = vscale(p, &cor, 2.0);
            a_i = vadd(p, &a_i, &s_qdd);
            a_i = vadd(p, &a_i, &cor2);
        } else {
            let wxs = cross(p, &w_i, &s_qd);
            w_i = vadd(p, &w_i, &s_qd);
            wd_i = vadd(p, &wd_i, &s_qdd);
            wd_i = vadd(p, &wd_i, &wxs);
        }
        let b = &j.body;
        let c = cv(p, b.com);
        let ic = cm(p, &b.inertia);
        let wdxc = cross(p, &wd_i, &c);
        let wxc = cross(p, &w_i, &c);
        let wxwxc = cross(p, &w_i, &wxc);
        let a_c = vadd(p, &a_i, &wdxc);
        let a_c = vadd(p, &a_c, &wxwxc);
        let f = vscale(p, &a_c, b.mass);
        let iwd = mat_vec(p, &ic, &wd_i);
        let iw = mat_vec(p, &ic, &w_i);
        let wxiw = cross(p, &w_i, &iw);
        let nc = vadd(p, &iwd, &wxiw);
        let cxf = cross(p, &c, &f);
        let mom = vadd(p, &nc, &cxf);
        omega.push(w_i);
        omega_dot.push(wd_i);
        acc.push(a_i);
        force.push(f);
        moment.push(mom);
    }
    let ch = children(model);
    let mut tau = vec![zero; n];
    for i in (0..n).rev() {
        for &c in &ch[i] {
            let rf = mat_vec(p, &r_rel[c], &force[c]);
            let rn = mat_vec(p, &r_rel[c], &moment[c]);
            let txf = cross(p, &t_rel[c], &rf);
            force[i] = vadd(p, &force[i], &rf);
            let m2 = vadd(p, &moment[i], &rn);
            moment[i] = vadd(p, &m2, &txf);
        }
        let a = cv(p, model.joints[i].axis);
        tau[i] = if model.joints[i].kind == JointKind::Prismatic {
            p.dot(&a, &force[i])
        } else {
            p.dot(&a, &moment[i])
        };
    }
    tau
}
