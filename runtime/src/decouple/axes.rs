//! The n×n decouplers of the whole arm (docs/decouplers.md, "All n axes").
//!
//! Static and SVD are the 2×2 formulas on G(jω₀) of every axis. The dynamic ones are
//! D = G⁻¹ Q with a diagonal target Q, realized by inverting the linearized model toward Q's
//! outputs (Falb and Wolovich, IEEE TAC 12(6), 1967): with the relative degree r_i of output i
//! and the decoupling matrix L = [c_i A^{r_i−1} B] invertible, u = L⁻¹(y_Q^{(r)} − c A^r x +
//! Σ α_k (y_Q^{(k)} − c A^k x)) makes a model copy x follow y_Q = Q c exactly:
//! - ideal (4.36): Q = diag(G_ii);
//! - simplified (4.41): unit diagonal D_ii = 1, which is Q = diag([G⁻¹]_ii)⁻¹ — each axis sees
//!   itself with the other outputs held;
//! - inverted (4.58): the ideal D in the inverted structure (Garrido, Vázquez and Morilla,
//!   n×n inverted decoupling, 2011–2012), whose model copy runs on the torques applied, so
//!   that a saturated torque is fed back into the decoupler.
//!
//! The α_k place the copy's tracking error at (s + p)^r; the error starts at zero and is not
//! reachable from c, so D(s) does not depend on them (they only pull the copy back after a
//! saturation, or after round-off).

use super::{DesignError, Kind, Variant};
use crate::lti::{C64, Output, StateSpace};
use nalgebra::{DMatrix, RowDVector, SVD};

/// A linear decoupler: ξ̇ = A ξ + B c + B_w w, u = U_ξ ξ + U_c c, with w = sat(u) − u the
/// actuators' saturation (B_w = 0 unless the structure feeds the applied torque back).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearBlock {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub bw: DMatrix<f64>,
    pub ux: DMatrix<f64>,
    pub uc: DMatrix<f64>,
}

impl LinearBlock {
    /// A static matrix D (no states).
    fn constant(d: DMatrix<f64>) -> Self {
        let n = d.nrows();
        LinearBlock {
            a: DMatrix::zeros(0, 0),
            b: DMatrix::zeros(0, n),
            bw: DMatrix::zeros(0, n),
            ux: DMatrix::zeros(n, 0),
            uc: d,
        }
    }

    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// D(s) = U_ξ (sI − A)⁻¹ B + U_c.
    pub fn eval(&self, s: C64) -> Option<DMatrix<C64>> {
        let cx = |m: &DMatrix<f64>| m.map(|v| C64::new(v, 0.0));
        let k = self.order();
        if k == 0 {
            return Some(cx(&self.uc));
        }
        // Balanced (Parlett–Reinsch, x = T x̃): the targets' derivative chains span many
        // orders of magnitude.
        let mut ab = self.a.clone();
        let t = nalgebra::linalg::balancing::balance_parlett_reinsch(&mut ab);
        let lhs = DMatrix::<C64>::identity(k, k) * s - cx(&ab);
        let bb = DMatrix::from_fn(k, self.b.ncols(), |r, c| C64::new(self.b[(r, c)] / t[r], 0.0));
        let x = lhs.lu().solve(&bb)?;
        let ub = DMatrix::from_fn(self.ux.nrows(), k, |r, c| C64::new(self.ux[(r, c)] * t[c], 0.0));
        Some(ub * x + cx(&self.uc))
    }
}

/// A designed n×n decoupler.
#[derive(Debug, Clone, PartialEq)]
pub struct AxesDecoupler {
    /// `None`: no decoupling (D = I).
    pub kind: Option<Kind>,
    pub block: LinearBlock,
    /// SVD: the post-compensator Uᵀ that maps references and outputs into the loops' channels.
    pub post: Option<DMatrix<f64>>,
    /// The copy's tracking-error pole p_i of every axis (dynamic decouplers; kept by an LPV
    /// refresh).
    pub error_poles: Vec<f64>,
    /// The sizes of the diagonal blocks of the block-triangular `block.a` (the model copy,
    /// then each axis's target).
    pub blocks: Vec<usize>,
}

/// The eigenvalues of `a`, balanced first; `None` when the QR iteration does not converge.
pub fn eigenvalues(mut a: DMatrix<f64>) -> Option<Vec<C64>> {
    if a.nrows() == 0 {
        return Some(Vec::new());
    }
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut a);
    let n = a.nrows();
    let schur = nalgebra::linalg::Schur::try_new(a, 1e-13, 500 * n)?;
    Some(schur.complex_eigenvalues().iter().copied().collect())
}

/// The align algorithm (4.25)–(4.31) for n×n G₀: the real matrix closest to G₀ in the
/// phase-aligned sense, G_r = (X Re(Gᴴ Λ))⁻¹ with X = Re(Gᴴ G)⁻¹.
pub fn align_n(g: &DMatrix<C64>) -> Result<DMatrix<f64>, DesignError> {
    let singular = DesignError::Singular { omega: f64::NAN };
    let gh = g.adjoint();
    let x = (&gh * g).map(|c| c.re).try_inverse().ok_or(singular.clone())?;
    let gxg = g * x.map(|v| C64::new(v, 0.0)) * g.transpose();
    let n = g.nrows();
    let lam = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            C64::from_polar(1.0, 0.5 * gxg[(i, i)].arg())
        } else {
            C64::new(0.0, 0.0)
        }
    });
    let k = x * (gh * lam).map(|c| c.re);
    k.try_inverse().ok_or(singular)
}

/// One axis's target Q_i as a SISO state space (a, b, c).
struct Target {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: RowDVector<f64>,
}

/// The target of axis i: G_ii (ideal, inverted) or the model with the other outputs held
/// (simplified): for q the axis alone, for θ the arm with the other motors held.
fn target(kind: Kind, ss: &StateSpace, out: Output, i: usize) -> Result<Target, DesignError> {
    let n = ss.n;
    let c = ss.c(out);
    match kind {
        Kind::Ideal | Kind::Inverted => Ok(Target {
            a: ss.a.clone(),
            b: ss.b.columns(i, 1).clone_owned(),
            c: c.row(i).clone_owned(),
        }),
        Kind::Simplified(Variant::V1) => match out {
            Output::Q => {
                let alone = ss.axis_alone(i).map_err(|_| DesignError::NoInverse { axis: i })?;
                Ok(Target {
                    c: alone.c(Output::Q).row(0).clone_owned(),
                    a: alone.a,
                    b: alone.b,
                })
            }
            Output::Theta => {
                // θ_j, θ̇_j = 0 for j ≠ i: their rows and columns removed.
                let keep: Vec<usize> = (0..4 * n).filter(|&r| r < 2 * n || (r - 2 * n) % n == i).collect();
                let pick = |m: &DMatrix<f64>, cols: &[usize]| {
                    DMatrix::from_fn(keep.len(), cols.len(), |r, k| m[(keep[r], cols[k])])
                };
                Ok(Target {
                    a: pick(&ss.a, &keep),
                    b: pick(&ss.b, &[i]),
                    c: RowDVector::from_fn(keep.len(), |_, k| c[(i, keep[k])]),
                })
            }
            Output::Qd | Output::Thetad => Err(DesignError::PositionOutputOnly),
        },
        Kind::Simplified(_) => Err(DesignError::PairOnly { kind }),
        Kind::Static { .. } | Kind::Svd { .. } => unreachable!("static decouplers have no target"),
    }
}

/// `true` when `v` is negligible beside `scale`.
fn negligible(v: f64, scale: f64) -> bool {
    v.abs() <= 1e-12 * scale
}

impl AxesDecoupler {
    /// No decoupling on n axes.
    pub fn none(n: usize) -> Self {
        AxesDecoupler {
            kind: None,
            block: LinearBlock::constant(DMatrix::identity(n, n)),
            post: None,
            error_poles: Vec::new(),
            blocks: Vec::new(),
        }
    }

    /// Designs `kind` for the linearized arm `ss` (output `out`, q or θ) and checks that it is
    /// realizable: G(jω₀) regular (static, SVD), the decoupling matrix L invertible, the
    /// target as proper as G on every axis, and every pole of D stable (a right-half-plane
    /// pole is an unstable cancellation: of a non-minimum-phase zero of G, or, for the ideal
    /// target, of an unstable pole of G_ii).
    pub fn design(kind: Kind, ss: &StateSpace, out: Output) -> Result<Self, DesignError> {
        let d = Self::formulas(kind, ss, out, None)?;
        // A is block triangular (the copy, then each target): its poles are the blocks'.
        let mut start = 0;
        for size in &d.blocks {
            let block = d.block.a.view((start, start), (*size, *size)).clone_owned();
            start += size;
            let poles = eigenvalues(block).ok_or(DesignError::PolesNotConverged)?;
            let scale = poles.iter().map(|p| p.norm()).fold(1.0, f64::max);
            // Relative 1e-6: a double pole at 0 (the rigid mode) computes as ±√ε·scale.
            if let Some(p) = poles.iter().find(|p| p.re > 1e-6 * scale) {
                return Err(DesignError::UnstableDecoupler { pole: *p });
            }
        }
        Ok(d)
    }

    /// The formulas of [`AxesDecoupler::design`] without the pole check (an LPV refresh at a
    /// new configuration; `error_poles` keeps a previous design's p_i).
    pub fn formulas(
        kind: Kind,
        ss: &StateSpace,
        out: Output,
        error_poles: Option<&[f64]>,
    ) -> Result<Self, DesignError> {
        let n = ss.n;
        let at = |omega0: f64| -> Result<DMatrix<f64>, DesignError> {
            let g = ss
                .freq_response(out, omega0)
                .map_err(|_| DesignError::Singular { omega: omega0 })?;
            align_n(&g).map_err(|_| DesignError::Singular { omega: omega0 })
        };
        match kind {
            Kind::Static { omega0 } => {
                let d = at(omega0)?
                    .try_inverse()
                    .filter(|d| d.iter().all(|v| v.is_finite()))
                    .ok_or(DesignError::Singular { omega: omega0 })?;
                Ok(AxesDecoupler {
                    kind: Some(kind),
                    block: LinearBlock::constant(d),
                    post: None,
                    error_poles: Vec::new(),
                    blocks: Vec::new(),
                })
            }
            Kind::Svd { omega0 } => {
                let svd = SVD::new(at(omega0)?, true, true);
                let sv = &svd.singular_values;
                if sv.min() <= 1e-12 * sv.max() {
                    return Err(DesignError::Singular { omega: omega0 });
                }
                let (u, vt) = (
                    svd.u.ok_or(DesignError::Singular { omega: omega0 })?,
                    svd.v_t.ok_or(DesignError::Singular { omega: omega0 })?,
                );
                Ok(AxesDecoupler {
                    kind: Some(kind),
                    block: LinearBlock::constant(vt.transpose()),
                    post: Some(u.transpose()),
                    error_poles: Vec::new(),
                    blocks: Vec::new(),
                })
            }
            Kind::Ideal | Kind::Simplified(_) | Kind::Inverted => {
                let targets = (0..n)
                    .map(|i| target(kind, ss, out, i))
                    .collect::<Result<Vec<_>, _>>()?;
                let (block, poles) = inversion(ss, out, &targets, kind == Kind::Inverted, error_poles)?;
                Ok(AxesDecoupler {
                    kind: Some(kind),
                    block,
                    post: None,
                    error_poles: poles,
                    blocks: std::iter::once(4 * n)
                        .chain(targets.iter().map(|t| t.a.nrows()))
                        .collect(),
                })
            }
        }
    }

    pub fn n(&self) -> usize {
        self.block.uc.nrows()
    }

    /// D(s) (for SVD: the pre-compensator V).
    pub fn eval(&self, s: C64) -> Option<DMatrix<C64>> {
        self.block.eval(s)
    }

    /// The system the decentralized loops see, G D (Uᵀ G V for SVD), from G(s).
    pub fn decoupled(&self, g: &DMatrix<C64>, s: C64) -> Option<DMatrix<C64>> {
        let gd = g * self.eval(s)?;
        Some(match &self.post {
            Some(p) => p.map(|v| C64::new(v, 0.0)) * gd,
            None => gd,
        })
    }
}

/// The inverse-system realization toward the targets (module doc). States [x; z]: the model
/// copy x (4n) and the targets' states z.
fn inversion(
    ss: &StateSpace,
    out: Output,
    targets: &[Target],
    applied: bool,
    error_poles: Option<&[f64]>,
) -> Result<(LinearBlock, Vec<f64>), DesignError> {
    let n = ss.n;
    let nx = 4 * n;
    let (a, b, c) = (&ss.a, &ss.b, ss.c(out));
    let bnorm = b.amax().max(f64::MIN_POSITIVE);
    let mut l = DMatrix::<f64>::zeros(n, n);
    // Per output: c_i A^k, k = 0..=r_i.
    let mut powers: Vec<Vec<RowDVector<f64>>> = Vec::with_capacity(n);
    for i in 0..n {
        let mut p = vec![c.row(i).clone_owned()];
        let r = loop {
            let last = p.last().expect("c_i is pushed first");
            let cb = last * b;
            if cb.iter().any(|v| !negligible(*v, last.amax() * bnorm)) {
                l.row_mut(i).copy_from(&cb);
                break p.len();
            }
            if p.len() == nx {
                return Err(DesignError::NoInverse { axis: i });
            }
            let next = last * a;
            p.push(next);
        };
        let next = &p[r - 1] * a;
        p.push(next);
        powers.push(p);
    }
    let l_inv = l.clone().try_inverse().ok_or(DesignError::SingularDecouplingMatrix)?;
    let sizes: Vec<usize> = targets.iter().map(|t| t.a.nrows()).collect();
    let nz: usize = sizes.iter().sum();
    let poles: Vec<f64> = match error_poles {
        Some(p) => p.to_vec(),
        // The link's locked-motor frequency √((M⁻¹(K + K_g))_ii): measured best-conditioned
        // (p = 1 or p ≫ it loses two to three digits of D(jω) at low frequency).
        None => (0..n).map(|i| ss.a[(n + i, i)].abs().sqrt().max(1.0)).collect(),
    };
    // v = G_z z + D_t c − H x, u = L⁻¹ v.
    let mut gz = DMatrix::<f64>::zeros(n, nz);
    let mut dt = DMatrix::<f64>::zeros(n, n);
    let mut h = DMatrix::<f64>::zeros(n, nx);
    let mut off = 0;
    for (i, t) in targets.iter().enumerate() {
        let r = powers[i].len() - 1;
        let mut tp = vec![t.c.clone()];
        for _ in 0..r {
            let next = tp.last().expect("pushed") * &t.a;
            tp.push(next);
        }
        let tb = |k: usize| (&tp[k] * &t.b)[(0, 0)];
        let scale = tp.iter().map(|p| p.amax()).fold(0.0, f64::max) * t.b.amax();
        if (0..r - 1).any(|k| !negligible(tb(k), scale)) {
            return Err(DesignError::Improper { entry: (i, i) });
        }
        dt[(i, i)] = tb(r - 1);
        let mut gi = tp[r].clone();
        let mut hi = powers[i][r].clone();
        for k in 0..r {
            let alpha = binomial(r, k) * poles[i].powi((r - k) as i32);
            gi += &tp[k] * alpha;
            hi += &powers[i][k] * alpha;
        }
        gz.view_mut((i, off), (1, sizes[i])).copy_from(&gi);
        h.row_mut(i).copy_from(&hi);
        off += sizes[i];
    }
    let ux_x = -(&l_inv * &h);
    let ux_z = &l_inv * &gz;
    let uc = &l_inv * &dt;
    let nd = nx + nz;
    let mut ad = DMatrix::<f64>::zeros(nd, nd);
    ad.view_mut((0, 0), (nx, nx)).copy_from(&(a + b * &ux_x));
    ad.view_mut((0, nx), (nx, nz)).copy_from(&(b * &ux_z));
    let mut bd = DMatrix::<f64>::zeros(nd, n);
    bd.view_mut((0, 0), (nx, n)).copy_from(&(b * &uc));
    let mut off = 0;
    for (i, t) in targets.iter().enumerate() {
        ad.view_mut((nx + off, nx + off), (sizes[i], sizes[i])).copy_from(&t.a);
        bd.view_mut((nx + off, i), (sizes[i], 1)).copy_from(&t.b);
        off += sizes[i];
    }
    let mut bw = DMatrix::<f64>::zeros(nd, n);
    if applied {
        bw.view_mut((0, 0), (nx, n)).copy_from(b);
    }
    let mut ux = DMatrix::<f64>::zeros(n, nd);
    ux.view_mut((0, 0), (n, nx)).copy_from(&ux_x);
    ux.view_mut((0, nx), (n, nz)).copy_from(&ux_z);
    Ok((
        LinearBlock {
            a: ad,
            b: bd,
            bw,
            ux,
            uc,
        },
        poles,
    ))
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}
