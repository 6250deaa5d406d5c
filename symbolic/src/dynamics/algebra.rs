//! Vector algebra on symbolic 3-vectors and 3×3 matrices, shared by the recursions.

use crate::sym::{Id, Pool};
use flexjoint_model::RobotModel;

pub type V3 = [Id; 3];
pub type M3 = [[Id; 3]; 3];

pub(super) fn cv(p: &mut Pool, v: nalgebra::Vector3<f64>) -> V3 {
    [p.constant(v.x), p.constant(v.y), p.constant(v.z)]
}

pub(super) fn cm(p: &mut Pool, m: &nalgebra::Matrix3<f64>) -> M3 {
    let mut out = [[p.zero(); 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, e) in row.iter_mut().enumerate() {
            *e = p.constant(m[(r, c)]);
        }
    }
    out
}

pub(super) fn mat_vec(p: &mut Pool, m: &M3, v: &V3) -> V3 {
    [p.dot(&m[0], v), p.dot(&m[1], v), p.dot(&m[2], v)]
}

pub(super) fn mat_t_vec(p: &mut Pool, m: &M3, v: &V3) -> V3 {
    let col = |k: usize| [m[0][k], m[1][k], m[2][k]];
    [p.dot(&col(0), v), p.dot(&col(1), v), p.dot(&col(2), v)]
}

pub(super) fn mat_mat(p: &mut Pool, a: &M3, b: &M3) -> M3 {
    let mut out = [[p.zero(); 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, e) in row.iter_mut().enumerate() {
            let col = [b[0][c], b[1][c], b[2][c]];
            *e = p.dot(&a[r], &col);
        }
    }
    out
}

pub(super) fn vsub(p: &mut Pool, a: &V3, b: &V3) -> V3 {
    [p.sub(a[0], b[0]), p.sub(a[1], b[1]), p.sub(a[2], b[2])]
}

pub(super) fn vadd(p: &mut Pool, a: &V3, b: &V3) -> V3 {
    [p.add(a[0], b[0]), p.add(a[1], b[1]), p.add(a[2], b[2])]
}

pub(super) fn cross(p: &mut Pool, a: &V3, b: &V3) -> V3 {
    let x0 = p.mul(a[1], b[2]);
    let x1 = p.mul(a[2], b[1]);
    let y0 = p.mul(a[2], b[0]);
    let y1 = p.mul(a[0], b[2]);
    let z0 = p.mul(a[0], b[1]);
    let z1 = p.mul(a[1], b[0]);
    [p.sub(x0, x1), p.sub(y0, y1), p.sub(z0, z1)]
}

/// Rotation by q about a unit axis (Rodrigues): I + sin q [a]× + (1 − cos q)[a]×².
pub(super) fn axis_rotation(p: &mut Pool, a: nalgebra::Vector3<f64>, s: Id, c: Id) -> M3 {
    let k = nalgebra::Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0);
    let k2 = k * k;
    let one_minus_c = p.sum_of(vec![(c, -1.0)], 1.0);
    let mut out = [[p.zero(); 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        for (col, e) in row.iter_mut().enumerate() {
            let id = if r == col { 1.0 } else { 0.0 };
            let ts = p.scale(s, k[(r, col)]);
            let tc = p.scale(one_minus_c, k2[(r, col)]);
            let sum = p.add(ts, tc);
            *e = p.sum_of(vec![(sum, 1.0)], id);
        }
    }
    out
}

pub(super) fn transpose(m: &M3) -> M3 {
    let mut t = *m;
    for (r, row) in t.iter_mut().enumerate() {
        for (c, e) in row.iter_mut().enumerate() {
            *e = m[c][r];
        }
    }
    t
}

/// Copies the upper triangle onto the lower one.
pub(super) fn mirror_upper(m: &mut [Vec<Id>]) {
    for r in 1..m.len() {
        let (upper, lower) = m.split_at_mut(r);
        for (s, row) in upper.iter().enumerate() {
            lower[0][s] = row[r];
        }
    }
}

pub(super) fn vscale(p: &mut Pool, a: &V3, k: f64) -> V3 {
    [p.scale(a[0], k), p.scale(a[1], k), p.scale(a[2], k)]
}

pub(super) fn vmul(p: &mut Pool, a: &V3, k: Id) -> V3 {
    [p.mul(a[0], k), p.mul(a[1], k), p.mul(a[2], k)]
}

pub(super) fn children(model: &RobotModel) -> Vec<Vec<usize>> {
    let mut ch = vec![Vec::new(); model.joints.len()];
    for (i, j) in model.joints.iter().enumerate() {
        if let Some(par) = j.parent {
            ch[par].push(i);
        }
    }
    ch
}
