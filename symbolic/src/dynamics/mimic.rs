//! Mimic joints: the dynamics in the driven coordinates (docs/model.md §1). Joint positions
//! are q_joints = G q + b with G constant, so each joint moves at G q̇, M = Gᵀ M_joints G and
//! τ = Gᵀ τ_joints. Without mimic joints G = 1 and every function returns its input.

use crate::sym::{Id, Pool};
use flexjoint_model::RobotModel;

/// Each joint's rate `a · x[k]` from the coordinates' rates `x`.
pub(super) fn joint_rates(p: &mut Pool, model: &RobotModel, x: &[Id]) -> Vec<Id> {
    if !model.has_mimic_joints() {
        return x.to_vec();
    }
    (model.joints.iter())
        .map(|j| {
            let (k, a, _) = j.coordinate.affine();
            p.scale(x[k], a)
        })
        .collect()
}

/// Gᵀ v: joint forces onto the coordinates.
pub(super) fn project_vector(p: &mut Pool, model: &RobotModel, v: &[Id]) -> Vec<Id> {
    if !model.has_mimic_joints() {
        return v.to_vec();
    }
    let mut terms: Vec<Vec<(Id, f64)>> = vec![Vec::new(); model.dof()];
    for (j, &vj) in model.joints.iter().zip(v) {
        let (k, a, _) = j.coordinate.affine();
        terms[k].push((vj, a));
    }
    terms.into_iter().map(|t| p.sum_of(t, 0.0)).collect()
}

/// Gᵀ m G for a symmetric joint-space matrix `m` (both halves share ids in the result).
pub(super) fn project_matrix(p: &mut Pool, model: &RobotModel, m: &[Vec<Id>]) -> Vec<Vec<Id>> {
    if !model.has_mimic_joints() {
        return m.to_vec();
    }
    let n = model.dof();
    let mut terms: Vec<Vec<Vec<(Id, f64)>>> = vec![vec![Vec::new(); n]; n];
    let affine: Vec<(usize, f64)> = (model.joints.iter())
        .map(|j| {
            let (k, a, _) = j.coordinate.affine();
            (k, a)
        })
        .collect();
    for (r, row) in m.iter().enumerate() {
        for (c, &e) in row.iter().enumerate() {
            let ((kr, ar), (kc, ac)) = (affine[r], affine[c]);
            if kr <= kc {
                terms[kr][kc].push((e, ar * ac));
            }
        }
    }
    let mut out = vec![vec![p.zero(); n]; n];
    for r in 0..n {
        for c in r..n {
            let e = p.sum_of(std::mem::take(&mut terms[r][c]), 0.0);
            out[r][c] = e;
            out[c][r] = e;
        }
    }
    out
}
