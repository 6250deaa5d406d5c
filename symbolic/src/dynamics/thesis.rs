//! The thesis's own formulas, kept to cross-check the recursions: M by (2.10) with
//! body-frame Jacobians (`JᵀJ` and `J_Aᵀ I J_A` do not depend on the frame), g = −Σ mᵢ J_Lᵢᵀ g₀,
//! and n = C q̇ + g.

use super::algebra::*;
use super::kinematics::Kinematics;
use crate::sym::{Id, Pool};
use flexjoint_model::{JointKind, RobotModel};

/// M (2.10) and g from body-frame Jacobians.
pub(super) fn jacobian_forms(p: &mut Pool, model: &RobotModel, k: &Kinematics) -> (Vec<Vec<Id>>, Vec<Id>) {
    let n = model.joints.len();
    let zero = p.zero();
    let (r_rel, t_rel, g0) = (&k.r_rel, &k.t_rel, k.g0);
    // Body-frame Jacobian columns: per body, (joint, axis w, joint origin o) along its chain.
    let mut chains: Vec<Vec<(usize, V3, V3)>> = Vec::with_capacity(n);
    // Gravity in each body's frame, for g = −Σ mᵢ J_{L,i}ᵀ g₀ (= ∂U/∂q).
    let mut gravity_in_body: Vec<V3> = Vec::with_capacity(n);
    for (i, j) in model.joints.iter().enumerate() {
        let rt = transpose(&r_rel[i]);
        let (mut chain, g_parent) = match j.parent {
            None => (Vec::new(), g0),
            Some(par) => {
                let chain = chains[par]
                    .iter()
                    .map(|(k, w, o)| {
                        let w2 = mat_vec(p, &rt, w);
                        let d = vsub(p, o, &t_rel[i]);
                        (*k, w2, mat_vec(p, &rt, &d))
                    })
                    .collect();
                (chain, gravity_in_body[par])
            }
        };
        gravity_in_body.push(mat_t_vec(p, &r_rel[i], &g_parent));
        chain.push((i, cv(p, j.axis), [zero; 3]));
        chains.push(chain);
    }

    let mut mass_matrix_jacobian = vec![vec![zero; n]; n];
    let mut g_terms: Vec<Vec<(Id, f64)>> = vec![Vec::new(); n];
    for (i, j) in model.joints.iter().enumerate() {
        let m = j.body.mass;
        if m == 0.0 {
            continue;
        }
        let c = cv(p, j.body.com);
        let inertia = cm(p, &j.body.inertia);
        let cols: Vec<(usize, V3, Option<V3>)> = chains[i]
            .iter()
            .map(|(k, w, o)| {
                if model.joints[*k].kind == JointKind::Prismatic {
                    (*k, *w, None)
                } else {
                    let r = vsub(p, &c, o);
                    (*k, cross(p, w, &r), Some(*w))
                }
            })
            .collect();
        let iw: Vec<Option<V3>> = cols
            .iter()
            .map(|(_, _, w)| w.map(|w| mat_vec(p, &inertia, &w)))
            .collect();
        for (a, (ka, jl_a, _)) in cols.iter().enumerate() {
            let gl = p.dot(&gravity_in_body[i], jl_a);
            g_terms[*ka].push((gl, -m));
            for (kb, jl_b, wb) in cols.iter().skip(a) {
                let lin = p.dot(jl_a, jl_b);
                let lin = p.scale(lin, m);
                let rot = match (&iw[a], wb) {
                    (Some(iwa), Some(wb)) => p.dot(iwa, wb),
                    _ => zero,
                };
                let add = p.add(lin, rot);
                let (r, s) = if ka <= kb { (*ka, *kb) } else { (*kb, *ka) };
                mass_matrix_jacobian[r][s] = p.add(mass_matrix_jacobian[r][s], add);
            }
        }
    }
    mirror_upper(&mut mass_matrix_jacobian);
    let gravity_torque_jacobian: Vec<Id> = g_terms.into_iter().map(|t| p.sum_of(t, 0.0)).collect();

    (mass_matrix_jacobian, gravity_torque_jacobian)
}

/// n = C q̇ + g (2.22)–(2.23).
pub(super) fn christoffel_form(
    p: &mut Pool,
    coriolis_matrix: &[Vec<Id>],
    qd: &[Id],
    gravity_torque_jacobian: &[Id],
) -> Vec<Id> {
    let n = qd.len();
    (0..n)
        .map(|i| {
            let cq = p.dot(&coriolis_matrix[i], qd);
            p.add(cq, gravity_torque_jacobian[i])
        })
        .collect()
}
