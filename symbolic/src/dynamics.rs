//! Closed-form rigid-body dynamics of a [`RobotModel`], as expressions in a [`Pool`].
//!
//! Two independent derivations share one pool:
//! - the emitted one: M(q) by the composite-rigid-body recursion and n(q, q̇) by the
//!   recursive Newton–Euler recursion, run on symbolic scalars (constant-folded, O(n));
//!   Christoffel symbols, C and the time derivatives follow from them;
//! - the thesis's formulas, kept to cross-check: M by (2.10) with body-frame Jacobians
//!   (`JᵀJ` and `J_Aᵀ I J_A` do not depend on the frame) and n = C q̇ + g.

use crate::sym::{Id, Pool, Symbol};
use flexjoint_model::{JointKind, RobotModel};

pub type V3 = [Id; 3];
pub type M3 = [[Id; 3]; 3];

/// Every rigid quantity of SPEC-NOTES section 2, symbolically.
#[derive(Debug, Clone)]
pub struct RigidDynamics {
    pub pool: Pool,
    pub dof: usize,
    /// World pose of each body frame: rotation and origin (forward kinematics).
    pub body_rotation: Vec<M3>,
    pub body_origin: Vec<V3>,
    /// World position of each body's centre of mass.
    pub com_position: Vec<V3>,
    /// U(q) = −Σ mᵢ g₀ᵀ x_{c,i}.
    pub potential_energy: Id,
    /// M(q) by the composite-rigid-body recursion, full (both halves share ids).
    pub mass_matrix: Vec<Vec<Id>>,
    /// M(q) by (2.10): Σ mᵢ J_Lᵢᵀ J_Lᵢ + J_Aᵢᵀ Rᵢ Iᵢ Rᵢᵀ J_Aᵢ (cross-check of `mass_matrix`).
    pub mass_matrix_jacobian: Vec<Vec<Id>>,
    /// g(q) = ∂U/∂q, by the Newton–Euler recursion at q̇ = q̈ = 0.
    pub gravity_torque: Vec<Id>,
    /// g(q) = −Σ mᵢ J_Lᵢᵀ g₀ (cross-check of `gravity_torque`).
    pub gravity_torque_jacobian: Vec<Id>,
    /// c_ijk (2.22), indexed `[i][j][k]`; c_ijk = c_ikj share ids.
    pub christoffel: Vec<Vec<Vec<Id>>>,
    /// C(q, q̇), C_ij = Σ_k c_ijk q̇_k.
    pub coriolis_matrix: Vec<Vec<Id>>,
    /// n(q, q̇) by the recursive Newton–Euler recursion with q̈ = 0.
    pub nonlinear_effects: Vec<Id>,
    /// n = C q̇ + g from the Christoffel symbols (cross-check of `nonlinear_effects`).
    pub nonlinear_effects_christoffel: Vec<Id>,
    pub mass_matrix_dot: Vec<Vec<Id>>,
    pub mass_matrix_ddot: Vec<Vec<Id>>,
    pub nonlinear_effects_dot: Vec<Id>,
    pub nonlinear_effects_ddot: Vec<Id>,
}

fn cv(p: &mut Pool, v: nalgebra::Vector3<f64>) -> V3 {
    [p.constant(v.x), p.constant(v.y), p.constant(v.z)]
}

fn cm(p: &mut Pool, m: &nalgebra::Matrix3<f64>) -> M3 {
    let mut out = [[p.zero(); 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, e) in row.iter_mut().enumerate() {
            *e = p.constant(m[(r, c)]);
        }
    }
    out
}

fn mat_vec(p: &mut Pool, m: &M3, v: &V3) -> V3 {
    [p.dot(&m[0], v), p.dot(&m[1], v), p.dot(&m[2], v)]
}

fn mat_t_vec(p: &mut Pool, m: &M3, v: &V3) -> V3 {
    let col = |k: usize| [m[0][k], m[1][k], m[2][k]];
    [p.dot(&col(0), v), p.dot(&col(1), v), p.dot(&col(2), v)]
}

fn mat_mat(p: &mut Pool, a: &M3, b: &M3) -> M3 {
    let mut out = [[p.zero(); 3]; 3];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, e) in row.iter_mut().enumerate() {
            let col = [b[0][c], b[1][c], b[2][c]];
            *e = p.dot(&a[r], &col);
        }
    }
    out
}

fn vsub(p: &mut Pool, a: &V3, b: &V3) -> V3 {
    [p.sub(a[0], b[0]), p.sub(a[1], b[1]), p.sub(a[2], b[2])]
}

fn vadd(p: &mut Pool, a: &V3, b: &V3) -> V3 {
    [p.add(a[0], b[0]), p.add(a[1], b[1]), p.add(a[2], b[2])]
}

fn cross(p: &mut Pool, a: &V3, b: &V3) -> V3 {
    let x0 = p.mul(a[1], b[2]);
    let x1 = p.mul(a[2], b[1]);
    let y0 = p.mul(a[2], b[0]);
    let y1 = p.mul(a[0], b[2]);
    let z0 = p.mul(a[0], b[1]);
    let z1 = p.mul(a[1], b[0]);
    [p.sub(x0, x1), p.sub(y0, y1), p.sub(z0, z1)]
}

/// Rotation by q about a unit axis (Rodrigues): I + sin q [a]× + (1 − cos q)[a]×².
fn axis_rotation(p: &mut Pool, a: nalgebra::Vector3<f64>, q: Symbol) -> M3 {
    let k = nalgebra::Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0);
    let k2 = k * k;
    let s = p.sin(q);
    let c = p.cos(q);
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

fn transpose(m: &M3) -> M3 {
    let mut t = *m;
    for (r, row) in t.iter_mut().enumerate() {
        for (c, e) in row.iter_mut().enumerate() {
            *e = m[c][r];
        }
    }
    t
}

/// Expansion limits tried when lowering for execution, the cheaper kept (see
/// [`crate::sym::Pool::expand_limit`]): the generator and the run-time backend both use them.
pub const EXPAND_LIMITS: [usize; 2] = [1, 8];

/// Most joints the symbolic derivation accepts (the numeric backend has no such limit).
pub const MAX_SYMBOLIC_JOINTS: usize = 24;

/// Default [`DeriveOptions::max_terms`]: about 3 GB of expression store, far above what a
/// 7-axis arm needs, far below what exhausts this 24 GB machine.
pub const MAX_TERMS: usize = 40_000_000;

/// Why a derivation was refused; checked before memory runs out, never after.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeriveError {
    #[error(
        "robot '{robot}' has {joints} joints; the symbolic derivation supports at most {MAX_SYMBOLIC_JOINTS} (the numeric backend has no limit: eval --backend numeric)"
    )]
    TooManyJoints { robot: String, joints: usize },
    #[error(
        "robot '{robot}': the symbolic expressions exceed {limit} terms (a memory guard); the numeric backend has no limit (eval --backend numeric)"
    )]
    ExpressionBudget { robot: String, limit: usize },
    #[error(
        "robot '{robot}': a constant of the derived dynamics overflows f64 (±∞ or NaN); the description's magnitudes are too large"
    )]
    NonFinite { robot: String },
}

/// Options of the derivation.
#[derive(Debug, Clone, Copy)]
pub struct DeriveOptions {
    /// Derive Ṁ, M̈, ṅ, n̈ too.
    pub time_derivatives: bool,
    /// Largest product of sums that is expanded (see [`Pool::expand_limit`]).
    pub expand_limit: usize,
    /// Expression-store budget (see [`Pool::budget`]).
    pub max_terms: usize,
}

impl Default for DeriveOptions {
    fn default() -> Self {
        DeriveOptions {
            time_derivatives: true,
            expand_limit: 8,
            max_terms: MAX_TERMS,
        }
    }
}

impl RigidDynamics {
    pub fn derive(model: &RobotModel) -> Result<Self, DeriveError> {
        Self::derive_with(model, DeriveOptions::default())
    }

    pub fn derive_with(model: &RobotModel, opts: DeriveOptions) -> Result<Self, DeriveError> {
        let n = model.dof();
        if n > MAX_SYMBOLIC_JOINTS {
            return Err(DeriveError::TooManyJoints {
                robot: model.name.clone(),
                joints: n,
            });
        }
        let mut p = Pool::new();
        p.expand_limit = opts.expand_limit;
        p.budget = opts.max_terms;
        let zero = p.zero();

        // Relative motion of each body: x_parent = r_rel · x_body + t_rel.
        let mut r_rel: Vec<M3> = Vec::with_capacity(n);
        let mut t_rel: Vec<V3> = Vec::with_capacity(n);
        for (i, j) in model.joints.iter().enumerate() {
            let r0 = cm(&mut p, &j.origin.rotation);
            let p0 = cv(&mut p, j.origin.translation);
            match j.kind {
                JointKind::Prismatic => {
                    let q = p.q(i, 0);
                    let a = cv(&mut p, j.origin.rotation * j.axis);
                    let aq = [p.mul(a[0], q), p.mul(a[1], q), p.mul(a[2], q)];
                    t_rel.push(vadd(&mut p, &p0, &aq));
                    r_rel.push(r0);
                }
                JointKind::Revolute | JointKind::Continuous => {
                    let rq = axis_rotation(&mut p, j.axis, Symbol::q(i, 0));
                    r_rel.push(mat_mat(&mut p, &r0, &rq));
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
                    let r = mat_mat(&mut p, &rp, &r_rel[i]);
                    let d = mat_vec(&mut p, &rp, &t_rel[i]);
                    (r, vadd(&mut p, &op, &d))
                }
            };
            let c = cv(&mut p, j.body.com);
            let rc = mat_vec(&mut p, &r, &c);
            com_position.push(vadd(&mut p, &o, &rc));
            body_rotation.push(r);
            body_origin.push(o);
        }
        let g0 = cv(&mut p, model.gravity);
        let mut u_terms = Vec::new();
        for (i, j) in model.joints.iter().enumerate() {
            let gx = p.dot(&g0, &com_position[i]);
            u_terms.push((gx, -j.body.mass));
        }
        let potential_energy = p.sum_of(u_terms, 0.0);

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
                            let w2 = mat_vec(&mut p, &rt, w);
                            let d = vsub(&mut p, o, &t_rel[i]);
                            (*k, w2, mat_vec(&mut p, &rt, &d))
                        })
                        .collect();
                    (chain, gravity_in_body[par])
                }
            };
            gravity_in_body.push(mat_t_vec(&mut p, &r_rel[i], &g_parent));
            chain.push((i, cv(&mut p, j.axis), [zero; 3]));
            chains.push(chain);
        }

        let mut mass_matrix_jacobian = vec![vec![zero; n]; n];
        let mut g_terms: Vec<Vec<(Id, f64)>> = vec![Vec::new(); n];
        for (i, j) in model.joints.iter().enumerate() {
            let m = j.body.mass;
            if m == 0.0 {
                continue;
            }
            let c = cv(&mut p, j.body.com);
            let inertia = cm(&mut p, &j.body.inertia);
            let cols: Vec<(usize, V3, Option<V3>)> = chains[i]
                .iter()
                .map(|(k, w, o)| {
                    if model.joints[*k].kind == JointKind::Prismatic {
                        (*k, *w, None)
                    } else {
                        let r = vsub(&mut p, &c, o);
                        (*k, cross(&mut p, w, &r), Some(*w))
                    }
                })
                .collect();
            let iw: Vec<Option<V3>> = cols
                .iter()
                .map(|(_, _, w)| w.map(|w| mat_vec(&mut p, &inertia, &w)))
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

        let mass_matrix = crba(&mut p, model, &r_rel, &t_rel);
        let qd: Vec<Id> = (0..n).map(|k| p.q(k, 1)).collect();
        let qdd_zero = vec![zero; n];
        let nonlinear_effects = rnea(&mut p, model, &r_rel, &t_rel, &qd, &qdd_zero, &g0);
        let gravity_torque = rnea(&mut p, model, &r_rel, &t_rel, &qdd_zero, &qdd_zero, &g0);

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
            .map(|i| (0..n).map(|j| p.dot(&christoffel[i][j], &qd)).collect())
            .collect();
        let nonlinear_effects_christoffel: Vec<Id> = (0..n)
            .map(|i| {
                let cq = p.dot(&coriolis_matrix[i], &qd);
                p.add(cq, gravity_torque_jacobian[i])
            })
            .collect();

        let mut out = RigidDynamics {
            pool: p,
            dof: n,
            body_rotation,
            body_origin,
            com_position,
            potential_energy,
            mass_matrix,
            mass_matrix_jacobian,
            gravity_torque,
            gravity_torque_jacobian,
            christoffel,
            coriolis_matrix,
            nonlinear_effects,
            nonlinear_effects_christoffel,
            mass_matrix_dot: Vec::new(),
            mass_matrix_ddot: Vec::new(),
            nonlinear_effects_dot: Vec::new(),
            nonlinear_effects_ddot: Vec::new(),
        };
        if opts.time_derivatives {
            out.mass_matrix_dot = out.symmetric_time_derivative(&out.mass_matrix.clone());
            out.mass_matrix_ddot = out.symmetric_time_derivative(&out.mass_matrix_dot.clone());
            out.nonlinear_effects_dot = out
                .nonlinear_effects
                .clone()
                .iter()
                .map(|&e| out.pool.time_derivative(e))
                .collect();
            out.nonlinear_effects_ddot = out
                .nonlinear_effects_dot
                .clone()
                .iter()
                .map(|&e| out.pool.time_derivative(e))
                .collect();
        }
        if out.pool.exceeded() {
            return Err(DeriveError::ExpressionBudget {
                robot: model.name.clone(),
                limit: opts.max_terms,
            });
        }
        if out.pool.non_finite() {
            return Err(DeriveError::NonFinite {
                robot: model.name.clone(),
            });
        }
        Ok(out)
    }

    fn symmetric_time_derivative(&mut self, m: &[Vec<Id>]) -> Vec<Vec<Id>> {
        let n = self.dof;
        let mut d = vec![vec![self.pool.zero(); n]; n];
        for r in 0..n {
            for s in r..n {
                d[r][s] = self.pool.time_derivative(m[r][s]);
                d[s][r] = d[r][s];
            }
        }
        d
    }
}

/// Values of the joint variables for the interpreter: `q`, `q̇`, `q̈`, `q⁽³⁾` (missing orders are zero).
pub fn joint_env<'a>(orders: &'a [&'a [f64]]) -> impl Fn(Symbol) -> f64 + 'a {
    move |s| match s {
        Symbol::Joint { joint, order } => orders
            .get(order as usize)
            .and_then(|v| v.get(joint as usize))
            .copied()
            .unwrap_or(0.0),
        Symbol::Param(_) => f64::NAN,
    }
}

/// Copies the upper triangle onto the lower one.
fn mirror_upper(m: &mut [Vec<Id>]) {
    for r in 1..m.len() {
        let (upper, lower) = m.split_at_mut(r);
        for (s, row) in upper.iter().enumerate() {
            lower[0][s] = row[r];
        }
    }
}

fn vscale(p: &mut Pool, a: &V3, k: f64) -> V3 {
    [p.scale(a[0], k), p.scale(a[1], k), p.scale(a[2], k)]
}

fn vmul(p: &mut Pool, a: &V3, k: Id) -> V3 {
    [p.mul(a[0], k), p.mul(a[1], k), p.mul(a[2], k)]
}

fn children(model: &RobotModel) -> Vec<Vec<usize>> {
    let mut ch = vec![Vec::new(); model.dof()];
    for (i, j) in model.joints.iter().enumerate() {
        if let Some(par) = j.parent {
            ch[par].push(i);
        }
    }
    ch
}

/// Composite-rigid-body recursion on symbolic scalars, body frames at the joint origins.
///
/// A composite body is (mass m, first moment h = m c, inertia J about the frame origin);
/// moved into the parent frame by x ↦ R x + t: h' = R h + m t,
/// J' = R J Rᵀ − ([t]×[Rh]× + [Rh]×[t]×) − m [t]×².
fn crba(p: &mut Pool, model: &RobotModel, r_rel: &[M3], t_rel: &[V3]) -> Vec<Vec<Id>> {
    let n = model.dof();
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

/// Recursive Newton–Euler on symbolic scalars: τ = M q̈ + C q̇ + g for the given q̇, q̈.
fn rnea(p: &mut Pool, model: &RobotModel, r_rel: &[M3], t_rel: &[V3], qd: &[Id], qdd: &[Id], g0: &V3) -> Vec<Id> {
    let n = model.dof();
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

/// How a quantity's outputs are laid out (row-major; Christoffel symbols `[i][j][k]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    Scalar,
    Vector,
    Matrix,
    Tensor3,
}

/// The rigid-dynamics quantities, as the generator emits them and the run-time backend runs
/// them: one list for both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum QuantityKind {
    MassMatrix,
    Christoffel,
    CoriolisMatrix,
    GravityTorque,
    PotentialEnergy,
    NonlinearEffects,
    MassMatrixDot,
    MassMatrixDdot,
    NonlinearEffectsDot,
    NonlinearEffectsDdot,
}

impl QuantityKind {
    pub const ALL: [QuantityKind; 10] = [
        QuantityKind::MassMatrix,
        QuantityKind::Christoffel,
        QuantityKind::CoriolisMatrix,
        QuantityKind::GravityTorque,
        QuantityKind::PotentialEnergy,
        QuantityKind::NonlinearEffects,
        QuantityKind::MassMatrixDot,
        QuantityKind::MassMatrixDdot,
        QuantityKind::NonlinearEffectsDot,
        QuantityKind::NonlinearEffectsDdot,
    ];

    /// The function name.
    pub fn name(self) -> &'static str {
        match self {
            QuantityKind::MassMatrix => "mass_matrix",
            QuantityKind::Christoffel => "christoffel",
            QuantityKind::CoriolisMatrix => "coriolis_matrix",
            QuantityKind::GravityTorque => "gravity_torque",
            QuantityKind::PotentialEnergy => "potential_energy",
            QuantityKind::NonlinearEffects => "nonlinear_effects",
            QuantityKind::MassMatrixDot => "mass_matrix_dot",
            QuantityKind::MassMatrixDdot => "mass_matrix_ddot",
            QuantityKind::NonlinearEffectsDot => "nonlinear_effects_dot",
            QuantityKind::NonlinearEffectsDdot => "nonlinear_effects_ddot",
        }
    }

    /// The doc comment, with the thesis's equation.
    pub fn doc(self) -> &'static str {
        match self {
            QuantityKind::MassMatrix => {
                "M(q), the joint-space inertia of (2.10) (Σ mᵢ J_Lᵢᵀ J_Lᵢ + J_Aᵢᵀ Rᵢ Iᵢ Rᵢᵀ J_Aᵢ), by the composite-rigid-body recursion; symmetric."
            }
            QuantityKind::Christoffel => {
                "Christoffel symbols of the first kind (2.22), `[i][j][k]` = c_ijk = ½(∂m_ij/∂q_k + ∂m_ik/∂q_j − ∂m_jk/∂q_i); c_ijk = c_ikj."
            }
            QuantityKind::CoriolisMatrix => "C(q, q̇) (2.22): C_ij = Σ_k c_ijk q̇_k, so that Ṁ − 2C is skew-symmetric.",
            QuantityKind::GravityTorque => "g(q) = ∂U/∂q (2.23), by the Newton–Euler recursion at rest.",
            QuantityKind::PotentialEnergy => "U(q) = −Σ mᵢ g₀ᵀ x_cᵢ.",
            QuantityKind::NonlinearEffects => "n(q, q̇) = C(q, q̇) q̇ + g(q), by the Newton–Euler recursion with q̈ = 0.",
            QuantityKind::MassMatrixDot => "Ṁ(q, q̇) = dM/dt.",
            QuantityKind::MassMatrixDdot => "M̈(q, q̇, q̈) = d²M/dt².",
            QuantityKind::NonlinearEffectsDot => "ṅ(q, q̇, q̈) = dn/dt.",
            QuantityKind::NonlinearEffectsDdot => "n̈(q, q̇, q̈, q⁽³⁾) = d²n/dt².",
        }
    }

    /// How many joint-variable arguments (q, q̇, q̈, q⁽³⁾) it takes.
    pub fn orders(self) -> u8 {
        match self {
            QuantityKind::MassMatrix
            | QuantityKind::Christoffel
            | QuantityKind::GravityTorque
            | QuantityKind::PotentialEnergy => 1,
            QuantityKind::CoriolisMatrix | QuantityKind::NonlinearEffects | QuantityKind::MassMatrixDot => 2,
            QuantityKind::MassMatrixDdot | QuantityKind::NonlinearEffectsDot => 3,
            QuantityKind::NonlinearEffectsDdot => 4,
        }
    }

    pub fn layout(self) -> Layout {
        match self {
            QuantityKind::PotentialEnergy => Layout::Scalar,
            QuantityKind::GravityTorque | QuantityKind::NonlinearEffects => Layout::Vector,
            QuantityKind::NonlinearEffectsDot | QuantityKind::NonlinearEffectsDdot => Layout::Vector,
            QuantityKind::Christoffel => Layout::Tensor3,
            _ => Layout::Matrix,
        }
    }

    /// Whether it needs the time derivatives ([`DeriveOptions::time_derivatives`]).
    pub fn is_time_derivative(self) -> bool {
        matches!(
            self,
            QuantityKind::MassMatrixDot
                | QuantityKind::MassMatrixDdot
                | QuantityKind::NonlinearEffectsDot
                | QuantityKind::NonlinearEffectsDdot
        )
    }
}

/// A quantity and the expressions of its outputs, in [`Layout`] order.
#[derive(Debug, Clone)]
pub struct Quantity {
    pub kind: QuantityKind,
    pub roots: Vec<Id>,
}

fn flat(m: &[Vec<Id>]) -> Vec<Id> {
    m.iter().flatten().copied().collect()
}

impl RigidDynamics {
    /// Every quantity derived (the time derivatives only when they were).
    pub fn quantities(&self) -> Vec<Quantity> {
        QuantityKind::ALL
            .iter()
            .filter(|k| !k.is_time_derivative() || !self.mass_matrix_dot.is_empty())
            .map(|&kind| Quantity {
                kind,
                roots: match kind {
                    QuantityKind::MassMatrix => flat(&self.mass_matrix),
                    QuantityKind::Christoffel => self.christoffel.iter().flat_map(|p| flat(p)).collect(),
                    QuantityKind::CoriolisMatrix => flat(&self.coriolis_matrix),
                    QuantityKind::GravityTorque => self.gravity_torque.clone(),
                    QuantityKind::PotentialEnergy => vec![self.potential_energy],
                    QuantityKind::NonlinearEffects => self.nonlinear_effects.clone(),
                    QuantityKind::MassMatrixDot => flat(&self.mass_matrix_dot),
                    QuantityKind::MassMatrixDdot => flat(&self.mass_matrix_ddot),
                    QuantityKind::NonlinearEffectsDot => self.nonlinear_effects_dot.clone(),
                    QuantityKind::NonlinearEffectsDdot => self.nonlinear_effects_ddot.clone(),
                },
            })
            .collect()
    }
}
