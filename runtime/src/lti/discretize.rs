//! Exact discretization.

use nalgebra::DMatrix;

/// Exact zero-order-hold discretization of ẋ = A x + B u over h: exp([A B; 0 0] h) = [Φ Γ; 0 I].
/// The one discretization of flexjoint (the LTI experiments and the tuner's step responses).
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(a);
    aug.view_mut((0, n), (n, m)).copy_from(b);
    let e = (aug * h).exp();
    (
        e.view((0, 0), (n, n)).clone_owned(),
        e.view((0, n), (n, m)).clone_owned(),
    )
}
