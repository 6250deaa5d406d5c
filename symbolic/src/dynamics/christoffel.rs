//! Christoffel symbols of the first kind (2.22) from ∂M/∂q, and C(q, q̇) = Σ_k c_ijk q̇_k.

use crate::sym::{Id, Pool, Symbol};

/// c_ijk = ½(∂m_ij/∂q_k + ∂m_ik/∂q_j − ∂m_jk/∂q_i) (c_ijk = c_ikj share ids), and C.
pub(super) fn christoffel(p: &mut Pool, mass_matrix: &[Vec<Id>], qd: &[Id]) -> (Vec<Vec<Vec<Id>>>, Vec<Vec<Id>>) {
    let n = qd.len();
    let zero = p.zero();
    // ∂m_ab/∂q_k, then c_ijk = ½(∂m_ij/∂q_k + ∂m_ik/∂q_j − ∂m_jk/∂q_i).
    let mut dm = vec![vec![vec![zero; n]; n]; n];
    for a in 0..n {
        for b in a..n {
            for (k, slot) in (0..n).map(|k| (k, Symbol::q(k, 0))) {
                let d = p.diff(mass_matrix[a][b], slot);
                dm[a][b][k] = d;
                dm[b][a][k] = d;
            }
        }
    }
    let mut christoffel = vec![vec![vec![zero; n]; n]; n];
    for i in 0..n {
        for j in 0..n {
            for k in j..n {
                let c = p.sum_of(vec![(dm[i][j][k], 0.5), (dm[i][k][j], 0.5), (dm[j][k][i], -0.5)], 0.0);
                christoffel[i][j][k] = c;
                christoffel[i][k][j] = c;
            }
        }
    }
    let coriolis_matrix: Vec<Vec<Id>> = (0..n)
        .map(|i| (0..n).map(|j| p.dot(&christoffel[i][j], qd)).collect())
        .collect();
    (christoffel, coriolis_matrix)
}
