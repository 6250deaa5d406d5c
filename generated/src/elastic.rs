//! Elastic-joint feedback linearization (thesis chapter 3, corrected as in SPEC-NOTES §3).
//!
//! The laws are written once here, generic over a robot's generated dynamics; each robot's
//! module supplies its table as associated constants, so every instantiation is compiled
//! with the constants folded in. State `(q, q̇, θ, θ̇)` with θ the motor angle reflected to
//! the link side; τ the link-side motor torque (τ = K_r τ_m). The state forms take the
//! outer loop as `outer(q̈, q⁽³⁾) → v` (q⁽³⁾ = 0 for the relative-degree-3 laws), called
//! once q̈ and q⁽³⁾ of the state are known.

use crate::RigidDynamics;

/// What a law computed: the torque and the link accelerations it is based on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawOutput<const N: usize> {
    /// Link-side motor torque τ.
    pub tau: [f64; N],
    /// q̈ of the current state.
    pub qdd: [f64; N],
    /// q⁽³⁾: of the current state for the relative-degree-4 laws; the commanded v for
    /// the relative-degree-3 laws (where τ enters q⁽³⁾).
    pub q3: [f64; N],
}

/// Why a law could not be evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LawError {
    /// M(q) is not positive definite (or not finite) at this configuration.
    MassMatrixNotPositiveDefinite,
    /// A damping the law divides by is zero (joint index).
    ZeroDamping(usize),
}

impl core::fmt::Display for LawError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LawError::MassMatrixNotPositiveDefinite => write!(f, "M(q) is not positive definite at this configuration"),
            LawError::ZeroDamping(j) => {
                write!(f, "joint {}: the law divides by a damping that is zero", j + 1)
            }
        }
    }
}

// Allocation-free helpers on fixed arrays (iterators, no indexing).

pub(crate) fn mat_vec<const N: usize>(m: &[[f64; N]; N], v: &[f64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    for (o, row) in out.iter_mut().zip(m) {
        *o = row.iter().zip(v).map(|(a, b)| a * b).sum();
    }
    out
}

/// Σ_k c_k · v_k, elementwise, for a list of (coefficient vector or scalar, vector).
fn lin<const N: usize, const K: usize>(terms: [(&[f64; N], &[f64; N]); K]) -> [f64; N] {
    let mut out = [0.0; N];
    for (c, v) in terms {
        for ((o, ci), vi) in out.iter_mut().zip(c).zip(v) {
            *o += ci * vi;
        }
    }
    out
}

fn add<const N: usize, const K: usize>(vs: [&[f64; N]; K]) -> [f64; N] {
    let mut out = [0.0; N];
    for v in vs {
        for (o, x) in out.iter_mut().zip(v) {
            *o += x;
        }
    }
    out
}

fn sub<const N: usize>(a: &[f64; N], b: &[f64; N]) -> [f64; N] {
    let mut out = *a;
    for (o, x) in out.iter_mut().zip(b) {
        *o -= x;
    }
    out
}

fn div<const N: usize>(a: &[f64; N], b: &[f64; N]) -> [f64; N] {
    let mut out = *a;
    for (o, x) in out.iter_mut().zip(b) {
        *o /= x;
    }
    out
}

fn scale<const N: usize>(a: &[f64; N], k: f64) -> [f64; N] {
    let mut out = *a;
    for o in out.iter_mut() {
        *o *= k;
    }
    out
}

fn nonzero<const N: usize>(d: &[f64; N]) -> Result<(), LawError> {
    match d.iter().position(|x| *x == 0.0) {
        Some(j) => Err(LawError::ZeroDamping(j)),
        None => Ok(()),
    }
}

/// Saturated motor friction (5.2) at the motor shaft: f_max · clamp(θ̇_m / ω_f, −1, 1).
pub fn motor_friction(f_max: f64, omega_f: f64, motor_speed: f64) -> f64 {
    f_max * (motor_speed / omega_f).clamp(-1.0, 1.0)
}

/// Elastic-joint robot: table constants (from the generated module) and the laws.
pub trait ElasticDynamics<const N: usize>: RigidDynamics<N> {
    const GEAR_RATIO: [f64; N];
    /// B = diag(I_m k_r²), link side.
    const ROTOR_INERTIA: [f64; N];
    const STIFFNESS: [f64; N];
    const TRANSMISSION_DAMPING: [f64; N];
    const LINK_DAMPING: [f64; N];
    /// D_m = d_m k_r², link side.
    const MOTOR_DAMPING: [f64; N];
    const TORQUE_CONSTANT: [f64; N];
    const FRICTION_MAX: [f64; N];
    const FRICTION_SPEED: [f64; N];

    /// Link-side torque of the saturated motor friction (5.2), K_r f(K_r θ̇).
    fn friction_torque(thetad: &[f64; N]) -> [f64; N] {
        let mut out = [0.0; N];
        let params = Self::GEAR_RATIO
            .iter()
            .zip(&Self::FRICTION_MAX)
            .zip(&Self::FRICTION_SPEED);
        for ((o, ((kr, fm), wf)), td) in out.iter_mut().zip(params).zip(thetad) {
            *o = kr * motor_friction(*fm, *wf, kr * td);
        }
        out
    }

    /// Elastic joint (2.36), law (3.8): τ = B K⁻¹[M v + M̈ q̈ + 2 Ṁ q⁽³⁾ + n̈] + (M + B) q̈ + n
    /// gives q⁽⁴⁾ = v. From the linearizing coordinates (q, q̇, q̈, q⁽³⁾).
    fn elastic_law(q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], q3: &[f64; N], v: &[f64; N]) -> [f64; N] {
        let m = Self::mass_matrix(q);
        let md = Self::mass_matrix_dot(q, qd);
        let n = Self::nonlinear_effects(q, qd);
        elastic_core::<Self, N>(&m, &md, &n, q, qd, qdd, q3, v, None)
    }

    /// (3.8) from the measured state: q̈ = M⁻¹[K(θ−q) − n] (3.11),
    /// q⁽³⁾ = M⁻¹[K(θ̇−q̇) − Ṁ q̈ − ṅ] (3.12, corrected: the seed prints K(θ−q)).
    fn elastic_law_state(
        q: &[f64; N],
        qd: &[f64; N],
        theta: &[f64; N],
        thetad: &[f64; N],
        outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
    ) -> Result<LawOutput<N>, LawError> {
        degree4_state::<Self, N>(q, qd, theta, thetad, outer, &[0.0; N], false)
    }

    /// Direct elastic-damped (2.50), law (3.24) corrected:
    /// τ = B K⁻¹[M v + M̈ q̈ + 2 Ṁ q⁽³⁾ + n̈ + D_l q⁽³⁾] + (M + B) q̈ + n + D_l q̇ + D_m θ̇
    /// gives q⁽⁴⁾ = v. From (q, q̇, q̈, q⁽³⁾), with θ̇ = q̇ + K⁻¹(Ṁ q̈ + M q⁽³⁾ + ṅ + D_l q̈).
    fn direct_damped_law(q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], q3: &[f64; N], v: &[f64; N]) -> [f64; N] {
        let m = Self::mass_matrix(q);
        let md = Self::mass_matrix_dot(q, qd);
        let n = Self::nonlinear_effects(q, qd);
        let nd = Self::nonlinear_effects_dot(q, qd, qdd);
        let dl = Self::LINK_DAMPING;
        let s = add([&mat_vec(&md, qdd), &mat_vec(&m, q3), &nd, &lin([(&dl, qdd)])]);
        let thetad = add([qd, &div(&s, &Self::STIFFNESS)]);
        elastic_core::<Self, N>(&m, &md, &n, q, qd, qdd, q3, v, Some(&thetad))
    }

    /// (3.24) corrected, from the measured state: q̈ = M⁻¹[K(θ−q) − n − D_l q̇],
    /// q⁽³⁾ = M⁻¹[K(θ̇−q̇) − Ṁ q̈ − ṅ − D_l q̈].
    fn direct_damped_law_state(
        q: &[f64; N],
        qd: &[f64; N],
        theta: &[f64; N],
        thetad: &[f64; N],
        outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
    ) -> Result<LawOutput<N>, LawError> {
        degree4_state::<Self, N>(q, qd, theta, thetad, outer, &Self::LINK_DAMPING, true)
    }

    /// Relative elastic-damped (2.44), law (3.30) corrected (Ṁ q̈, not Ṁ q̇):
    /// τ = B D⁻¹[M v + Ṁ q̈ + ṅ + D q̈ + K(q̇−θ̇)] + D(θ̇−q̇) + K(θ−q) gives q⁽³⁾ = v.
    /// From (q, q̇, q̈) and the motor angle θ, with θ̇ = q̇ + D⁻¹(M q̈ + n + K(q−θ)).
    fn relative_damped_law(
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        theta: &[f64; N],
        v: &[f64; N],
    ) -> Result<[f64; N], LawError> {
        degree3_coords::<Self, N>(q, qd, qdd, theta, v, &[0.0; N], &[0.0; N])
    }

    /// (3.30) corrected, from the measured state: q̈ = M⁻¹[K(θ−q) + D(θ̇−q̇) − n].
    fn relative_damped_law_state(
        q: &[f64; N],
        qd: &[f64; N],
        theta: &[f64; N],
        thetad: &[f64; N],
        outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
    ) -> Result<LawOutput<N>, LawError> {
        degree3_state::<Self, N>(q, qd, theta, thetad, outer, &[0.0; N], &[0.0; N], false)
    }

    /// Complete industrial model (5.1), smooth part (SPEC-NOTES "Comau EJM"):
    /// τ = B D_ml⁻¹[M v + Ṁ q̈ + ṅ + (D_l + D_ml) q̈ + K(q̇−θ̇)] + D_m θ̇ + D_ml(θ̇−q̇) + K(θ−q)
    /// gives q⁽³⁾ = v. From (q, q̇, q̈, θ), with θ̇ = q̇ + D_ml⁻¹(M q̈ + n + D_l q̇ + K(q−θ)).
    fn ejm_law(
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        theta: &[f64; N],
        v: &[f64; N],
    ) -> Result<[f64; N], LawError> {
        degree3_coords::<Self, N>(q, qd, qdd, theta, v, &Self::LINK_DAMPING, &Self::MOTOR_DAMPING)
    }

    /// (5.1) law from the measured state: q̈ = M⁻¹[K(θ−q) + D_ml(θ̇−q̇) − n − D_l q̇].
    /// With `friction_feedforward`, the known motor friction K_r f(K_r θ̇) (5.2) is added to τ.
    fn ejm_law_state(
        q: &[f64; N],
        qd: &[f64; N],
        theta: &[f64; N],
        thetad: &[f64; N],
        outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
        friction_feedforward: bool,
    ) -> Result<LawOutput<N>, LawError> {
        degree3_state::<Self, N>(
            q,
            qd,
            theta,
            thetad,
            outer,
            &Self::LINK_DAMPING,
            &Self::MOTOR_DAMPING,
            friction_feedforward,
        )
    }
}

/// The relative-degree-4 laws from the measured state: q̈ = M⁻¹[K(θ−q) − n − D_l q̇],
/// q⁽³⁾ = M⁻¹[K(θ̇−q̇) − Ṁ q̈ − ṅ − D_l q̈] (D_l = 0: the elastic law; `damped`: the direct
/// elastic-damped one, which also adds D_l q⁽³⁾, D_l q̇ and D_m θ̇).
fn degree4_state<R: ElasticDynamics<N> + ?Sized, const N: usize>(
    q: &[f64; N],
    qd: &[f64; N],
    theta: &[f64; N],
    thetad: &[f64; N],
    outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
    dl: &[f64; N],
    damped: bool,
) -> Result<LawOutput<N>, LawError> {
    let k = R::STIFFNESS;
    let m = R::mass_matrix(q);
    let n = R::nonlinear_effects(q, qd);
    let rhs = sub(&sub(&lin([(&k, &sub(theta, q))]), &n), &lin([(dl, qd)]));
    let qdd = R::solve_mass_matrix(&m, &rhs).ok_or(LawError::MassMatrixNotPositiveDefinite)?;
    let md = R::mass_matrix_dot(q, qd);
    let nd = R::nonlinear_effects_dot(q, qd, &qdd);
    let rhs = sub(
        &sub(&sub(&lin([(&k, &sub(thetad, qd))]), &mat_vec(&md, &qdd)), &nd),
        &lin([(dl, &qdd)]),
    );
    let q3 = R::solve_mass_matrix(&m, &rhs).ok_or(LawError::MassMatrixNotPositiveDefinite)?;
    let v = outer(&qdd, &q3);
    let tau = elastic_core::<R, N>(&m, &md, &n, q, qd, &qdd, &q3, &v, damped.then_some(thetad));
    Ok(LawOutput { tau, qdd, q3 })
}

/// The relative-degree-4 laws' common part; `thetad` (direct-damped only) adds D_l q⁽³⁾,
/// D_l q̇ and D_m θ̇.
#[allow(clippy::too_many_arguments)]
fn elastic_core<R: ElasticDynamics<N> + ?Sized, const N: usize>(
    m: &[[f64; N]; N],
    md: &[[f64; N]; N],
    n: &[f64; N],
    q: &[f64; N],
    qd: &[f64; N],
    qdd: &[f64; N],
    q3: &[f64; N],
    v: &[f64; N],
    damped_thetad: Option<&[f64; N]>,
) -> [f64; N] {
    let mdd = R::mass_matrix_ddot(q, qd, qdd);
    let ndd = R::nonlinear_effects_ddot(q, qd, qdd, q3);
    let mut a = add([&mat_vec(m, v), &mat_vec(&mdd, qdd), &scale(&mat_vec(md, q3), 2.0), &ndd]);
    if damped_thetad.is_some() {
        a = add([&a, &lin([(&R::LINK_DAMPING, q3)])]);
    }
    let b_over_k = div(&R::ROTOR_INERTIA, &R::STIFFNESS);
    let mut tau = add([
        &lin([(&b_over_k, &a)]),
        &mat_vec(m, qdd),
        &lin([(&R::ROTOR_INERTIA, qdd)]),
        n,
    ]);
    if let Some(thetad) = damped_thetad {
        tau = add([
            &tau,
            &lin([(&R::LINK_DAMPING, qd)]),
            &lin([(&R::MOTOR_DAMPING, thetad)]),
        ]);
    }
    tau
}

/// The relative-degree-3 laws from (q, q̇, q̈, θ): θ̇ = q̇ + D⁻¹(M q̈ + n + D_l q̇ + K(q−θ)) with
/// D the transmission damping (D_l = D_m = 0: the relative elastic-damped law; else (5.1)).
fn degree3_coords<R: ElasticDynamics<N> + ?Sized, const N: usize>(
    q: &[f64; N],
    qd: &[f64; N],
    qdd: &[f64; N],
    theta: &[f64; N],
    v: &[f64; N],
    dl: &[f64; N],
    dm: &[f64; N],
) -> Result<[f64; N], LawError> {
    let d = R::TRANSMISSION_DAMPING;
    nonzero(&d)?;
    let m = R::mass_matrix(q);
    let n = R::nonlinear_effects(q, qd);
    let s = add([
        &mat_vec(&m, qdd),
        &n,
        &lin([(dl, qd)]),
        &lin([(&R::STIFFNESS, &sub(q, theta))]),
    ]);
    let thetad = add([qd, &div(&s, &d)]);
    Ok(degree3_core::<R, N>(&m, q, qd, qdd, theta, &thetad, v, &d, dl, dm))
}

/// The relative-degree-3 laws from the measured state: q̈ = M⁻¹[K(θ−q) + D(θ̇−q̇) − n − D_l q̇];
/// with `friction_feedforward`, K_r f(K_r θ̇) (5.2) is added to τ.
#[allow(clippy::too_many_arguments)]
fn degree3_state<R: ElasticDynamics<N> + ?Sized, const N: usize>(
    q: &[f64; N],
    qd: &[f64; N],
    theta: &[f64; N],
    thetad: &[f64; N],
    outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
    dl: &[f64; N],
    dm: &[f64; N],
    friction_feedforward: bool,
) -> Result<LawOutput<N>, LawError> {
    let d = R::TRANSMISSION_DAMPING;
    nonzero(&d)?;
    let m = R::mass_matrix(q);
    let n = R::nonlinear_effects(q, qd);
    let rhs = sub(
        &sub(
            &add([&lin([(&R::STIFFNESS, &sub(theta, q))]), &lin([(&d, &sub(thetad, qd))])]),
            &n,
        ),
        &lin([(dl, qd)]),
    );
    let qdd = R::solve_mass_matrix(&m, &rhs).ok_or(LawError::MassMatrixNotPositiveDefinite)?;
    let v = outer(&qdd, &[0.0; N]);
    let mut tau = degree3_core::<R, N>(&m, q, qd, &qdd, theta, thetad, &v, &d, dl, dm);
    if friction_feedforward {
        tau = add([&tau, &R::friction_torque(thetad)]);
    }
    Ok(LawOutput { tau, qdd, q3: v })
}

/// The relative-degree-3 laws' common part, with transmission damping `d`, link damping
/// `dl` and motor damping `dm` (zero for the relative elastic-damped model).
#[allow(clippy::too_many_arguments)]
fn degree3_core<R: ElasticDynamics<N> + ?Sized, const N: usize>(
    m: &[[f64; N]; N],
    q: &[f64; N],
    qd: &[f64; N],
    qdd: &[f64; N],
    theta: &[f64; N],
    thetad: &[f64; N],
    v: &[f64; N],
    d: &[f64; N],
    dl: &[f64; N],
    dm: &[f64; N],
) -> [f64; N] {
    let k = R::STIFFNESS;
    let md = R::mass_matrix_dot(q, qd);
    let nd = R::nonlinear_effects_dot(q, qd, qdd);
    let d_total = add([dl, d]);
    let a = add([
        &mat_vec(m, v),
        &mat_vec(&md, qdd),
        &nd,
        &lin([(&d_total, qdd)]),
        &lin([(&k, &sub(qd, thetad))]),
    ]);
    let b_over_d = div(&R::ROTOR_INERTIA, d);
    add([
        &lin([(&b_over_d, &a)]),
        &lin([(dm, thetad)]),
        &lin([(d, &sub(thetad, qd))]),
        &lin([(&k, &sub(theta, q))]),
    ])
}
