//! Closed-form rigid-body dynamics of a [`RobotModel`], as expressions in a [`Pool`].
//!
//! Two independent derivations, in one pool:
//! - the emitted one: M(q) by the composite-rigid-body recursion and n(q, q̇) by the
//!   recursive Newton–Euler recursion, run on symbolic scalars (constant-folded, O(n));
//!   Christoffel symbols, C and the time derivatives follow from them;
//! - the thesis's formulas ([`RigidDynamics::thesis_forms`], called by tests only): M by (2.10) with body-frame Jacobians
//!   (`JᵀJ` and `J_Aᵀ I J_A` do not depend on the frame) and n = C q̇ + g.
//!
//! One file per step: `kinematics.rs` (relative motions, world poses, U), `crba.rs` (M),
//! `rnea.rs` (n, g), `mimic.rs` (mimic joints projected onto the driven coordinates),
//! `christoffel.rs` (c_ijk, C), `thesis.rs` (the cross-check forms), `algebra.rs` (3-vector
//! helpers).

use crate::lower::Staged;
use crate::sym::{Id, Pool, Symbol};
use flexjoint_model::RobotModel;

mod algebra;
mod christoffel;
mod crba;
mod kinematics;
mod mimic;
mod rnea;
mod thesis;

pub use algebra::{M3, V3};
pub use flexjoint_dynamics::quantity::{ARG_NAMES, Combined, Layout, QuantityKind};

/// Every rigid quantity of docs/model.md §2, symbolically.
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
    /// g(q) = ∂U/∂q, by the Newton–Euler recursion at q̇ = q̈ = 0.
    pub gravity_torque: Vec<Id>,
    /// ∂g/∂q, the gravity stiffness (symmetric, the Hessian of U; both halves share ids).
    pub gravity_stiffness: Vec<Vec<Id>>,
    /// c_ijk (2.22), indexed `[i][j][k]`; c_ijk = c_ikj share ids. Empty above
    /// [`CHRISTOFFEL_TABLE_MAX_JOINTS`] joints.
    pub christoffel: Vec<Vec<Vec<Id>>>,
    /// C(q, q̇), C_ij = Σ_k c_ijk q̇_k.
    pub coriolis_matrix: Vec<Vec<Id>>,
    /// n(q, q̇) by the recursive Newton–Euler recursion with q̈ = 0.
    pub nonlinear_effects: Vec<Id>,
    /// C(q, q̇) v with v the order-2 joint symbols: ½ the derivative of n along q̇ → v, and
    /// Σ_j C_ij v_j from the Christoffel symbols (the same values, other operations).
    pub coriolis_product: Vec<Id>,
    pub coriolis_product_from_christoffel: Vec<Id>,
    /// C_ij = ½ ∂n_i/∂q̇_j: C from the Newton–Euler recursion (n is quadratic in q̇ with
    /// c_ijk = c_ikj), the alternative to Σ_k c_ijk q̇_k. (c_ijk = ∂C_ij/∂q̇_k likewise was
    /// never cheaper than from ∂M/∂q on the robots measured, so it is not derived.)
    pub coriolis_matrix_from_rnea: Vec<Vec<Id>>,
    pub mass_matrix_dot: Vec<Vec<Id>>,
    pub mass_matrix_ddot: Vec<Vec<Id>>,
    pub nonlinear_effects_dot: Vec<Id>,
    pub nonlinear_effects_ddot: Vec<Id>,
    /// d/dt and d²/dt² of τ = M q̈ + n, the Newton–Euler recursion with q̈ symbolic.
    pub inverse_dynamics_dot: Vec<Id>,
    pub inverse_dynamics_ddot: Vec<Id>,
    /// Ṁ q̈ + ṅ: d/dt τ at q⁽³⁾ = 0 (the laws' second stage).
    pub inverse_dynamics_dot_zero_jerk: Vec<Id>,
}

/// The thesis's formulas, derived by [`RigidDynamics::thesis_forms`] to cross-check the recursions.
#[derive(Debug, Clone)]
pub struct ThesisForms {
    /// M(q) by (2.10): Σ mᵢ J_Lᵢᵀ J_Lᵢ + J_Aᵢᵀ Rᵢ Iᵢ Rᵢᵀ J_Aᵢ.
    pub mass_matrix: Vec<Vec<Id>>,
    /// g(q) = −Σ mᵢ J_Lᵢᵀ g₀.
    pub gravity_torque: Vec<Id>,
    /// n = C q̇ + g from the Christoffel symbols.
    pub nonlinear_effects: Vec<Id>,
}

/// The forms a quantity can be derived in; [`lowered_quantities`] keeps, per quantity, the
/// one whose lowered program has the fewest operations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Form {
    /// Products of small sums expanded, every sum flattened: sin/cos normal forms, short
    /// for small robots whose terms cancel.
    Expanded,
    /// No product expanded, sums flattened.
    Factored,
    /// The recursions' DAG as they compute it: no product expanded, no sum or product of
    /// several terms merged into its user, so every intermediate (velocities, forces,
    /// composite inertias) is computed once; constants still fold.
    Recursive,
}

impl Form {
    /// In the order ties are broken (the first of equals is kept).
    pub const ALL: [Form; 3] = [Form::Expanded, Form::Factored, Form::Recursive];

    pub fn name(self) -> &'static str {
        match self {
            Form::Expanded => "expanded",
            Form::Factored => "factored",
            Form::Recursive => "recursive",
        }
    }

    /// The forms tried for a robot of `n` joints: all of them up to [`ALL_FORMS_MAX_JOINTS`],
    /// above it the recursive one only (from 8 joints on it has the fewest operations for
    /// every quantity of the synthetic arms, by 10× at 14; docs/scaling.md).
    pub fn tried(n: usize) -> &'static [Form] {
        if n <= ALL_FORMS_MAX_JOINTS {
            &Form::ALL
        } else {
            &[Form::Recursive]
        }
    }

    /// The derivation settings of this form.
    pub fn options(self) -> DeriveOptions {
        let (expand_limit, flatten_limit) = match self {
            Form::Expanded => (8, usize::MAX),
            Form::Factored => (1, usize::MAX),
            Form::Recursive => (1, 1),
        };
        DeriveOptions {
            expand_limit,
            flatten_limit,
            ..DeriveOptions::default()
        }
    }
}

/// Most joints the symbolic derivation accepts (the numeric backend has no such limit).
pub const MAX_SYMBOLIC_JOINTS: usize = 24;

/// Most joints for which every [`Form`] is derived (see [`Form::tried`]).
pub const ALL_FORMS_MAX_JOINTS: usize = 12;

/// Most joints for which the Christoffel symbols are derived and emitted as a table (N³/2
/// entries: at 24 joints 30 % of the generated lines and of the derivation). Above it the
/// generated `christoffel(q)` assembles them from N calls of `mass_matrix_dot`
/// (∂M/∂q_k = Ṁ(q, e_k), `flexjoint_dynamics::christoffel_from_mass_matrix_dot`).
pub const CHRISTOFFEL_TABLE_MAX_JOINTS: usize = 12;

/// Most joints for which the laws' staged program ([`LoweredLawStages`]) is emitted: it
/// repeats M, n and the derivatives of τ in one program (+13 % lines at 12 joints, +10 % at
/// 24, where the compile already exceeds its budget); above, the laws call the quantities
/// apart.
pub const LAW_STAGES_MAX_JOINTS: usize = 12;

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
    /// Largest inner sum or product merged into its user (see [`Pool::flatten_limit`]).
    pub flatten_limit: usize,
    /// Expression-store budget (see [`Pool::budget`]).
    pub max_terms: usize,
}

impl Default for DeriveOptions {
    fn default() -> Self {
        DeriveOptions {
            time_derivatives: true,
            expand_limit: 8,
            flatten_limit: usize::MAX,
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
        p.flatten_limit = opts.flatten_limit;
        p.budget = opts.max_terms;
        let zero = p.zero();

        let kin = kinematics::forward(&mut p, model);
        // The recursions run over every joint; mimic joints are projected onto the driven
        // coordinates (mimic.rs), so every quantity below is in q, q̇ of the driven joints.
        let joints = model.joints.len();
        let mass_matrix = crba::crba(&mut p, model, &kin.r_rel, &kin.t_rel);
        let mass_matrix = mimic::project_matrix(&mut p, model, &mass_matrix);
        let qd: Vec<Id> = (0..n).map(|k| p.q(k, 1)).collect();
        let joint_qd = mimic::joint_rates(&mut p, model, &qd);
        let qdd_zero = vec![zero; joints];
        let nonlinear_effects = rnea::rnea(&mut p, model, &kin.r_rel, &kin.t_rel, &joint_qd, &qdd_zero, &kin.g0);
        let nonlinear_effects = mimic::project_vector(&mut p, model, &nonlinear_effects);
        let gravity_torque = rnea::rnea(&mut p, model, &kin.r_rel, &kin.t_rel, &qdd_zero, &qdd_zero, &kin.g0);
        let gravity_torque = mimic::project_vector(&mut p, model, &gravity_torque);

        // ∂g_i/∂q_j for j ≥ i, mirrored (the Hessian of U).
        let mut upper: Vec<Vec<Id>> = Vec::with_capacity(n);
        for (i, &gi) in gravity_torque.iter().enumerate() {
            upper.push((i..n).map(|j| p.diff(gi, Symbol::q(j, 0))).collect());
        }
        let gravity_stiffness: Vec<Vec<Id>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| if j >= i { upper[i][j - i] } else { upper[j][i - j] })
                    .collect()
            })
            .collect();
        // The N³/2-entry table only up to CHRISTOFFEL_TABLE_MAX_JOINTS (above it C comes from
        // the Newton–Euler recursion and c_ijk is assembled on demand from Ṁ). The order of
        // the steps is the order of the pool's ids, hence of the emitted terms: kept.
        let (christoffel, coriolis_matrix) = if n <= CHRISTOFFEL_TABLE_MAX_JOINTS {
            christoffel::christoffel(&mut p, &mass_matrix, &qd)
        } else {
            (Vec::new(), Vec::new())
        };
        let v: Vec<Id> = (0..n).map(|k| p.q(k, 2)).collect();
        let mut memo = std::collections::HashMap::new();
        let seed = |s: Symbol| match s {
            Symbol::Joint { joint, order: 1 } => Some(Symbol::q(joint as usize, 2)),
            _ => None,
        };
        let coriolis_product: Vec<Id> = nonlinear_effects
            .iter()
            .map(|&e| {
                let d = p.derivative_along(e, &seed, &mut memo);
                p.scale(d, 0.5)
            })
            .collect();
        let coriolis_product_from_christoffel: Vec<Id> = coriolis_matrix.iter().map(|row| p.dot(row, &v)).collect();
        let coriolis_matrix_from_rnea: Vec<Vec<Id>> = nonlinear_effects
            .iter()
            .map(|&e| {
                (0..n)
                    .map(|j| {
                        let d = p.diff(e, Symbol::q(j, 1));
                        p.scale(d, 0.5)
                    })
                    .collect()
            })
            .collect();

        // Without the table, C is the recursion's (the only derivation).
        let (coriolis_matrix, coriolis_matrix_from_rnea) = if coriolis_matrix.is_empty() {
            (coriolis_matrix_from_rnea, Vec::new())
        } else {
            (coriolis_matrix, coriolis_matrix_from_rnea)
        };
        let mut out = RigidDynamics {
            pool: p,
            dof: n,
            body_rotation: kin.body_rotation,
            body_origin: kin.body_origin,
            com_position: kin.com_position,
            potential_energy: kin.potential_energy,
            mass_matrix,
            gravity_torque,
            gravity_stiffness,
            christoffel,
            coriolis_matrix,
            nonlinear_effects,
            coriolis_product,
            coriolis_product_from_christoffel,
            coriolis_matrix_from_rnea,
            mass_matrix_dot: Vec::new(),
            mass_matrix_ddot: Vec::new(),
            nonlinear_effects_dot: Vec::new(),
            nonlinear_effects_ddot: Vec::new(),
            inverse_dynamics_dot: Vec::new(),
            inverse_dynamics_ddot: Vec::new(),
            inverse_dynamics_dot_zero_jerk: Vec::new(),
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
            let qdd: Vec<Id> = (0..n).map(|k| out.pool.q(k, 2)).collect();
            let joint_qdd = mimic::joint_rates(&mut out.pool, model, &qdd);
            let tau = rnea::rnea(
                &mut out.pool,
                model,
                &kin.r_rel,
                &kin.t_rel,
                &joint_qd,
                &joint_qdd,
                &kin.g0,
            );
            let tau = mimic::project_vector(&mut out.pool, model, &tau);
            out.inverse_dynamics_dot = tau.iter().map(|&e| out.pool.time_derivative(e)).collect();
            let held = |s: Symbol| match s {
                Symbol::Joint { joint, order } if order < 2 => Some(Symbol::Joint {
                    joint,
                    order: order + 1,
                }),
                _ => None,
            };
            let mut memo = std::collections::HashMap::new();
            out.inverse_dynamics_dot_zero_jerk = (tau.iter())
                .map(|&e| out.pool.derivative_along(e, &held, &mut memo))
                .collect();
            out.inverse_dynamics_ddot = out
                .inverse_dynamics_dot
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

    /// The thesis's own formulas in this pool, for cross-checks only (the generator never
    /// calls it): M by (2.10), g = −Σ mᵢ J_Lᵢᵀ g₀ and n = C q̇ + g (2.22)–(2.23).
    pub fn thesis_forms(&mut self, model: &RobotModel) -> ThesisForms {
        let p = &mut self.pool;
        // Interned: the same kinematics ids as the derivation's.
        let kin = kinematics::forward(p, model);
        let (mass_matrix, gravity_torque) = thesis::jacobian_forms(p, model, &kin);
        let mass_matrix = mimic::project_matrix(p, model, &mass_matrix);
        let gravity_torque = mimic::project_vector(p, model, &gravity_torque);
        let qd: Vec<Id> = (0..self.dof).map(|k| p.q(k, 1)).collect();
        let nonlinear_effects = thesis::christoffel_form(p, &self.coriolis_matrix, &qd, &gravity_torque);
        ThesisForms {
            mass_matrix,
            gravity_torque,
            nonlinear_effects,
        }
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
        // Angles are computed from their master by the interpreter; parameters have no value here.
        Symbol::Param(_) | Symbol::Angle(_) => f64::NAN,
    }
}

/// A quantity lowered for execution, in the form with the fewest operations.
#[derive(Debug, Clone)]
pub struct LoweredQuantity {
    pub kind: QuantityKind,
    pub form: Form,
    pub program: crate::lower::Program,
    /// Operations ([`crate::lower::Program::flops`]) of every form tried, in [`Form::ALL`] order.
    pub flops_by_form: Vec<(Form, usize)>,
}

/// A [`Combined`] entry point lowered as one program over its parts' expressions.
#[derive(Debug, Clone)]
pub struct LoweredCombined {
    pub combined: Combined,
    pub form: Form,
    pub program: crate::lower::Program,
    /// Operations of every form tried, in [`Form::ALL`] order.
    pub flops_by_form: Vec<(Form, usize)>,
}

/// The feedback-linearization laws' three stages lowered as one [`Staged`] program
/// (docs/model.md §3): (M, n) from (q, q̇); Ṁ q̈ + ṅ once q̈ is known; d²/dt² τ = M q⁽⁴⁾ +
/// 2 Ṁ q⁽³⁾ + M̈ q̈ + n̈ once q⁽³⁾ and q⁽⁴⁾ are. Every kinematic term, sin and cos is
/// computed once, in the first stage that needs it, and handed on.
#[derive(Debug, Clone)]
pub struct LoweredLawStages {
    pub form: Form,
    pub staged: Staged,
    /// Operations of every form tried, in [`Form::ALL`] order.
    pub flops_by_form: Vec<(Form, usize)>,
}

/// Joint vectors each law stage reads: (q, q̇), then q̈, then q⁽³⁾ and q⁽⁴⁾.
pub const LAW_STAGE_ORDERS: [u8; 3] = [2, 3, 5];

/// Outputs of each law stage for `n` joints: M and n, Ṁ q̈ + ṅ, d²/dt² τ.
pub fn law_stage_outputs(n: usize) -> [usize; 3] {
    [n * n + n, n, n]
}

/// Every quantity of `model`, derived in each [`Form`] and lowered; per quantity the form
/// with the fewest operations is kept (the first of equals, so the choice is deterministic).
/// What the generator emits and the run-time backend runs.
pub fn lowered_quantities(model: &RobotModel) -> Result<Vec<LoweredQuantity>, DeriveError> {
    Ok(lowered_entry_points(model)?.quantities)
}

/// [`lowered_quantities`] and the [`Combined`] entry points worth a program of their own: the
/// parts' expressions lowered into one program, so their shared subexpressions — the
/// kinematics, sin and cos — are computed once; per entry point the cheapest form, kept
/// when it costs no more operations than the parts do apart.
pub fn lowered_entry_points(model: &RobotModel) -> Result<EntryPoints, DeriveError> {
    let mut quantities_by_form: Vec<Option<Cheapest<(QuantityKind, crate::lower::Program)>>> = Vec::new();
    let mut combined_by_form: Vec<Option<Cheapest<crate::lower::Program>>> = Vec::new();
    let mut law_stages: Option<Cheapest<Staged>> = None;
    for &form in Form::tried(model.dof()) {
        let d = RigidDynamics::derive_with(model, form.options())?;
        let quantities = d.quantities();
        if let Some(staged) = (model.dof() <= LAW_STAGES_MAX_JOINTS).then(|| d.law_stages()).flatten() {
            let flops = staged.flops();
            Cheapest::offer(&mut law_stages, form, staged, flops);
        }
        for (k, c) in Combined::ALL.into_iter().enumerate() {
            let roots: Vec<Id> = (c.parts().iter())
                .flat_map(|part| {
                    quantities
                        .iter()
                        .filter(|q| q.kind == *part)
                        .flat_map(|q| q.roots.iter().copied())
                })
                .collect();
            let program = crate::lower::Program::lower(&d.pool, &roots);
            let flops = program.flops();
            combined_by_form.resize_with(Combined::ALL.len(), || None);
            Cheapest::offer(&mut combined_by_form[k], form, program, flops);
        }
        quantities_by_form.resize_with(quantities.len().max(quantities_by_form.len()), || None);
        for (k, q) in quantities.into_iter().enumerate() {
            // The cheapest of its derivations (the first of equals).
            let mut program = crate::lower::Program::lower(&d.pool, &q.roots);
            for roots in &q.alternatives {
                let p = crate::lower::Program::lower(&d.pool, roots);
                if p.flops() < program.flops() {
                    program = p;
                }
            }
            let flops = program.flops();
            debug_assert!(quantities_by_form[k].as_ref().is_none_or(|b| b.value.0 == q.kind));
            Cheapest::offer(&mut quantities_by_form[k], form, (q.kind, program), flops);
        }
    }
    let out: Vec<LoweredQuantity> = (quantities_by_form.into_iter().flatten())
        .map(|c| LoweredQuantity {
            kind: c.value.0,
            form: c.form,
            program: c.value.1,
            flops_by_form: c.flops_by_form,
        })
        .collect();
    let mut combined: Vec<LoweredCombined> = (Combined::ALL.into_iter().zip(combined_by_form))
        .filter_map(|(combined, c)| {
            c.map(|c| LoweredCombined {
                combined,
                form: c.form,
                program: c.value,
                flops_by_form: c.flops_by_form,
            })
        })
        .collect();
    let law_stages = law_stages.map(|c| LoweredLawStages {
        form: c.form,
        staged: c.value,
        flops_by_form: c.flops_by_form,
    });
    // Kept only where one pass costs no more than its parts in their own cheapest forms (it
    // then also computes sin and cos once); elsewhere the entry point is the separate calls.
    let parts_flops = |c: &LoweredCombined| -> usize {
        (c.combined.parts().iter())
            .filter_map(|k| out.iter().find(|q| q.kind == *k).map(|q| q.program.flops()))
            .sum()
    };
    combined.retain(|c| c.program.flops() <= parts_flops(c));
    Ok(EntryPoints {
        quantities: out,
        combined,
        law_stages,
    })
}

/// The cheapest of a value's forms (the first of equals, so the choice is deterministic),
/// with every form's operations in the order tried.
struct Cheapest<T> {
    form: Form,
    value: T,
    flops: usize,
    flops_by_form: Vec<(Form, usize)>,
}

impl<T> Cheapest<T> {
    fn offer(slot: &mut Option<Self>, form: Form, value: T, flops: usize) {
        match slot {
            None => {
                *slot = Some(Cheapest {
                    form,
                    value,
                    flops,
                    flops_by_form: vec![(form, flops)],
                })
            }
            Some(best) => {
                best.flops_by_form.push((form, flops));
                if flops < best.flops {
                    (best.form, best.value, best.flops) = (form, value, flops);
                }
            }
        }
    }
}

/// What the generator emits and the run-time backend runs for a robot.
#[derive(Debug, Clone)]
pub struct EntryPoints {
    /// Every quantity, in its cheapest form.
    pub quantities: Vec<LoweredQuantity>,
    /// The [`Combined`] entry points worth a program of their own.
    pub combined: Vec<LoweredCombined>,
    /// The laws' stages (derived with the time derivatives only).
    pub law_stages: Option<LoweredLawStages>,
}

// The symbolic side of the quantity table (`QuantityKind`, in flexjoint-dynamics): each
// quantity's derived expressions.

/// A quantity and the expressions of its outputs, in [`Layout`] order.
#[derive(Debug, Clone)]
pub struct Quantity {
    pub kind: QuantityKind,
    pub roots: Vec<Id>,
    /// Other derivations of the same outputs (the lowering keeps the cheapest).
    pub alternatives: Vec<Vec<Id>>,
}

fn flat(m: &[Vec<Id>]) -> Vec<Id> {
    m.iter().flatten().copied().collect()
}

impl RigidDynamics {
    /// The laws' stages as one staged program ([`LoweredLawStages`]); `None` without the
    /// time derivatives.
    pub fn law_stages(&self) -> Option<Staged> {
        if self.inverse_dynamics_ddot.is_empty() {
            return None;
        }
        let roots: Vec<Id> = (flat(&self.mass_matrix).into_iter())
            .chain(self.nonlinear_effects.iter().copied())
            .chain(self.inverse_dynamics_dot_zero_jerk.iter().copied())
            .chain(self.inverse_dynamics_ddot.iter().copied())
            .collect();
        crate::lower::Program::lower(&self.pool, &roots).stages(&law_stage_outputs(self.dof))
    }

    /// Every quantity derived (the time derivatives only when they were).
    pub fn quantities(&self) -> Vec<Quantity> {
        QuantityKind::ALL
            .iter()
            .filter(|k| !k.is_time_derivative() || !self.mass_matrix_dot.is_empty())
            .filter(|k| **k != QuantityKind::Christoffel || !self.christoffel.is_empty())
            .map(|&kind| Quantity {
                kind,
                roots: match kind {
                    QuantityKind::MassMatrix => flat(&self.mass_matrix),
                    QuantityKind::Christoffel => self.christoffel.iter().flat_map(|p| flat(p)).collect(),
                    QuantityKind::CoriolisMatrix => flat(&self.coriolis_matrix),
                    QuantityKind::GravityTorque => self.gravity_torque.clone(),
                    QuantityKind::GravityStiffness => flat(&self.gravity_stiffness),
                    QuantityKind::PotentialEnergy => vec![self.potential_energy],
                    QuantityKind::NonlinearEffects => self.nonlinear_effects.clone(),
                    QuantityKind::MassMatrixDot => flat(&self.mass_matrix_dot),
                    QuantityKind::MassMatrixDdot => flat(&self.mass_matrix_ddot),
                    QuantityKind::NonlinearEffectsDot => self.nonlinear_effects_dot.clone(),
                    QuantityKind::NonlinearEffectsDdot => self.nonlinear_effects_ddot.clone(),
                    QuantityKind::InverseDynamicsDot => self.inverse_dynamics_dot.clone(),
                    QuantityKind::InverseDynamicsDdot => self.inverse_dynamics_ddot.clone(),
                    QuantityKind::CoriolisProduct => self.coriolis_product.clone(),
                },
                alternatives: match kind {
                    QuantityKind::CoriolisProduct if !self.coriolis_product_from_christoffel.is_empty() => {
                        vec![self.coriolis_product_from_christoffel.clone()]
                    }
                    QuantityKind::CoriolisMatrix if !self.coriolis_matrix_from_rnea.is_empty() => {
                        vec![flat(&self.coriolis_matrix_from_rnea)]
                    }
                    _ => Vec::new(),
                },
            })
            .collect()
    }
}
