//! Elastic-joint feedback linearization (thesis chapter 3, corrected as in docs/model.md §3).
//!
//! The laws are written once here, generic over a robot's generated dynamics; each robot's
//! module supplies its table as a constant [`Drive`] returned by reference, so every
//! instantiation for a generated robot is compiled with the constants folded in; the
//! run-time backend supplies the same from its model. State `(q, q̇, θ, θ̇)` with θ the motor angle reflected to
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

impl core::error::Error for LawError {}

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

/// Drive constants, link side (docs/model.md §1): one array per table field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive<const N: usize> {
    /// k_r.
    pub gear_ratio: [f64; N],
    /// B = diag(I_m k_r²) (2.29), link side.
    pub rotor_inertia: [f64; N],
    /// K, link side.
    pub stiffness: [f64; N],
    /// D_ml, on θ̇ − q̇.
    pub transmission_damping: [f64; N],
    /// D_l, on q̇.
    pub link_damping: [f64; N],
    /// D_m = d_m k_r², link side.
    pub motor_damping: [f64; N],
    /// K_t [N m/A].
    pub torque_constant: [f64; N],
    /// f_max [N m] at the motor shaft (5.2).
    pub friction_max: [f64; N],
    /// ω_f [rad/s] at the motor shaft (5.2).
    pub friction_speed: [f64; N],
    /// The largest motor torque [N m] at the motor shaft (∞: none).
    pub motor_torque_limit: [f64; N],
    /// ω_c [rad/s]: the current loop's bandwidth (the industrial loop's torque lag).
    pub current_bandwidth: [f64; N],
    /// Motor encoder counts per motor revolution.
    pub encoder_counts: [f64; N],
}

/// Elastic-joint robot: its drive constants, its closed-form transfer functions, and the laws.
pub trait ElasticDynamics<const N: usize>: RigidDynamics<N> {
    /// The transmission table, link side.
    fn drive(&self) -> &Drive<N>;

    /// The closed-form 2×2 transfer matrix (docs/model.md §4) of joints `i < j` at `q` (the
    /// others locked), from motor torques to q, or to θ with `theta`; `None` for another pair.
    fn transfer_pair(&self, q: &[f64; N], i: usize, j: usize, theta: bool) -> Option<crate::TransferCoefficients>;

    /// The closed-form coefficients of the dynamic decoupler `structure` designed on G_q of
    /// joints `i < j` at `q` (docs/decouplers.md, LPV decouplers); `None` for another pair, or
    /// where no closed form exists (robots above `LPV_CLOSED_FORM_MAX_JOINTS` joints, or a
    /// structure that is improper for this pair): then the decoupler is re-designed from
    /// [`ElasticDynamics::transfer_pair`].
    fn decoupler_pair(
        &self,
        q: &[f64; N],
        i: usize,
        j: usize,
        structure: crate::DecouplerStructure,
    ) -> Option<crate::DecouplerCoefficients>;

    /// Link-side torque of the saturated motor friction (5.2), K_r f(K_r θ̇).
    fn friction_torque(&self, thetad: &[f64; N]) -> [f64; N] {
        let mut out = [0.0; N];
        let d = self.drive();
        let params = d.gear_ratio.iter().zip(&d.friction_max).zip(&d.friction_speed);
        for ((o, ((kr, fm), wf)), td) in out.iter_mut().zip(params).zip(thetad) {
            *o = kr * motor_friction(*fm, *wf, kr * td);
        }
        out
    }

    /// Elastic joint (2.36), law (3.8): τ = B K⁻¹[M v + M̈ q̈ + 2 Ṁ q⁽³⁾ + n̈] + (M + B) q̈ + n
    /// gives q⁽⁴⁾ = v. From the linearizing coordinates (q, q̇, q̈, q⁽³⁾).
    fn elastic_law(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], q3: &[f64; N], v: &[f64; N]) -> [f64; N] {
        let (m, n) = self.mass_matrix_and_bias(q, qd);
        let a = self.inverse_dynamics_ddot(q, qd, qdd, q3, v);
        elastic_core::<Self, N>(self, &m, &n, qdd, q3, &a, None)
    }

    /// (3.8) from the measured state: q̈ = M⁻¹[K(θ−q) − n] (3.11),
    /// q⁽³⁾ = M⁻¹[K(θ̇−q̇) − Ṁ q̈ − ṅ] (3.12, corrected: the seed prints K(θ−q)).
    fn elastic_law_state(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        theta: &[f64; N],
        thetad: &[f64; N],
        outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
    ) -> Result<LawOutput<N>, LawError> {
        degree4_state::<Self, N>(self, q, qd, theta, thetad, outer, &[0.0; N], false)
    }

    /// Direct elastic-damped (2.50), law (3.24) corrected:
    /// τ = B K⁻¹[M v + M̈ q̈ + 2 Ṁ q⁽³⁾ + n̈ + D_l q⁽³⁾] + (M + B) q̈ + n + D_l q̇ + D_m θ̇
    /// gives q⁽⁴⁾ = v. From (q, q̇, q̈, q⁽³⁾), with θ̇ = q̇ + K⁻¹(Ṁ q̈ + M q⁽³⁾ + ṅ + D_l q̈).
    fn direct_damped_law(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N], q3: &[f64; N], v: &[f64; N]) -> [f64; N] {
        let (m, n) = self.mass_matrix_and_bias(q, qd);
        let dl = self.drive().link_damping;
        let s = add([&self.inverse_dynamics_dot(q, qd, qdd, q3), &lin([(&dl, qdd)])]);
        let thetad = add([qd, &div(&s, &self.drive().stiffness)]);
        let a = self.inverse_dynamics_ddot(q, qd, qdd, q3, v);
        elastic_core::<Self, N>(self, &m, &n, qdd, q3, &a, Some((qd, &thetad)))
    }

    /// (3.24) corrected, from the measured state: q̈ = M⁻¹[K(θ−q) − n − D_l q̇],
    /// q⁽³⁾ = M⁻¹[K(θ̇−q̇) − Ṁ q̈ − ṅ − D_l q̈].
    fn direct_damped_law_state(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        theta: &[f64; N],
        thetad: &[f64; N],
        outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
    ) -> Result<LawOutput<N>, LawError> {
        degree4_state::<Self, N>(self, q, qd, theta, thetad, outer, &self.drive().link_damping, true)
    }

    /// Relative elastic-damped (2.44), law (3.30) corrected (Ṁ q̈, not Ṁ q̇):
    /// τ = B D⁻¹[M v + Ṁ q̈ + ṅ + D q̈ + K(q̇−θ̇)] + D(θ̇−q̇) + K(θ−q) gives q⁽³⁾ = v.
    /// From (q, q̇, q̈) and the motor angle θ, with θ̇ = q̇ + D⁻¹(M q̈ + n + K(q−θ)).
    fn relative_damped_law(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        theta: &[f64; N],
        v: &[f64; N],
    ) -> Result<[f64; N], LawError> {
        degree3_coords::<Self, N>(self, q, qd, qdd, theta, v, &[0.0; N], &[0.0; N])
    }

    /// (3.30) corrected, from the measured state: q̈ = M⁻¹[K(θ−q) + D(θ̇−q̇) − n].
    fn relative_damped_law_state(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        theta: &[f64; N],
        thetad: &[f64; N],
        outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
    ) -> Result<LawOutput<N>, LawError> {
        degree3_state::<Self, N>(self, q, qd, theta, thetad, outer, &[0.0; N], &[0.0; N], false)
    }

    /// Complete industrial model (5.1), smooth part (docs/model.md §3):
    /// τ = B D_ml⁻¹[M v + Ṁ q̈ + ṅ + (D_l + D_ml) q̈ + K(q̇−θ̇)] + D_m θ̇ + D_ml(θ̇−q̇) + K(θ−q)
    /// gives q⁽³⁾ = v. From (q, q̇, q̈, θ), with θ̇ = q̇ + D_ml⁻¹(M q̈ + n + D_l q̇ + K(q−θ)).
    fn ejm_law(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        theta: &[f64; N],
        v: &[f64; N],
    ) -> Result<[f64; N], LawError> {
        degree3_coords::<Self, N>(
            self,
            q,
            qd,
            qdd,
            theta,
            v,
            &self.drive().link_damping,
            &self.drive().motor_damping,
        )
    }

    /// (5.1) law from the measured state: q̈ = M⁻¹[K(θ−q) + D_ml(θ̇−q̇) − n − D_l q̇].
    /// With `friction_feedforward`, the known motor friction K_r f(K_r θ̇) (5.2) is added to τ.
    fn ejm_law_state(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        theta: &[f64; N],
        thetad: &[f64; N],
        outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
        friction_feedforward: bool,
    ) -> Result<LawOutput<N>, LawError> {
        degree3_state::<Self, N>(
            self,
            q,
            qd,
            theta,
            thetad,
            outer,
            &self.drive().link_damping,
            &self.drive().motor_damping,
            friction_feedforward,
        )
    }
}

/// The relative-degree-4 laws from the measured state: q̈ = M⁻¹[K(θ−q) − n − D_l q̇],
/// q⁽³⁾ = M⁻¹[K(θ̇−q̇) − Ṁ q̈ − ṅ − D_l q̈] (D_l = 0: the elastic law; `damped`: the direct
/// elastic-damped one, which also adds D_l q⁽³⁾, D_l q̇ and D_m θ̇).
#[allow(clippy::too_many_arguments)]
fn degree4_state<R: ElasticDynamics<N> + ?Sized, const N: usize>(
    r: &R,
    q: &[f64; N],
    qd: &[f64; N],
    theta: &[f64; N],
    thetad: &[f64; N],
    outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
    dl: &[f64; N],
    damped: bool,
) -> Result<LawOutput<N>, LawError> {
    let k = r.drive().stiffness;
    // The three stages in one pass: q̈ from M and n, q⁽³⁾ from Ṁ q̈ + ṅ (= d/dt [M q̈ + n]
    // at q⁽³⁾ = 0), then d²/dt² τ at the outer loop's v.
    let st = r.law_stages(
        q,
        qd,
        |m, n| {
            let rhs = sub(&sub(&lin([(&k, &sub(theta, q))]), n), &lin([(dl, qd)]));
            r.solve_mass_matrix(m, &rhs)
                .ok_or(LawError::MassMatrixNotPositiveDefinite)
        },
        |m, qdd, rate| {
            let rhs = sub(&sub(&lin([(&k, &sub(thetad, qd))]), rate), &lin([(dl, qdd)]));
            let q3 = r
                .solve_mass_matrix(m, &rhs)
                .ok_or(LawError::MassMatrixNotPositiveDefinite)?;
            Ok((q3, outer(qdd, &q3)))
        },
    )?;
    let (m, n, qdd, q3) = (&st.rate.mass_matrix, &st.rate.nonlinear_effects, st.rate.qdd, st.qddd);
    let tau = elastic_core::<R, N>(
        r,
        m,
        n,
        &qdd,
        &q3,
        &st.torque_acceleration,
        damped.then_some((qd, thetad)),
    );
    Ok(LawOutput { tau, qdd, q3 })
}

/// The relative-degree-4 laws' common part from `a` = d²/dt² [M q̈ + n] = M v + M̈ q̈ + 2 Ṁ q⁽³⁾
/// + n̈; `damped` (q̇, θ̇) (direct-damped only) adds D_l q⁽³⁾, D_l q̇ and D_m θ̇.
fn elastic_core<R: ElasticDynamics<N> + ?Sized, const N: usize>(
    r: &R,
    m: &[[f64; N]; N],
    n: &[f64; N],
    qdd: &[f64; N],
    q3: &[f64; N],
    a: &[f64; N],
    damped: Option<(&[f64; N], &[f64; N])>,
) -> [f64; N] {
    let a = match damped {
        Some(_) => add([a, &lin([(&r.drive().link_damping, q3)])]),
        None => *a,
    };
    let b_over_k = div(&r.drive().rotor_inertia, &r.drive().stiffness);
    let mut tau = add([
        &lin([(&b_over_k, &a)]),
        &mat_vec(m, qdd),
        &lin([(&r.drive().rotor_inertia, qdd)]),
        n,
    ]);
    if let Some((qd, thetad)) = damped {
        tau = add([
            &tau,
            &lin([(&r.drive().link_damping, qd)]),
            &lin([(&r.drive().motor_damping, thetad)]),
        ]);
    }
    tau
}

/// The relative-degree-3 laws from (q, q̇, q̈, θ): θ̇ = q̇ + D⁻¹(M q̈ + n + D_l q̇ + K(q−θ)) with
/// D the transmission damping (D_l = D_m = 0: the relative elastic-damped law; else (5.1)).
#[allow(clippy::too_many_arguments)]
fn degree3_coords<R: ElasticDynamics<N> + ?Sized, const N: usize>(
    r: &R,
    q: &[f64; N],
    qd: &[f64; N],
    qdd: &[f64; N],
    theta: &[f64; N],
    v: &[f64; N],
    dl: &[f64; N],
    dm: &[f64; N],
) -> Result<[f64; N], LawError> {
    let d = r.drive().transmission_damping;
    nonzero(&d)?;
    let (m, n) = r.mass_matrix_and_bias(q, qd);
    let s = add([
        &mat_vec(&m, qdd),
        &n,
        &lin([(dl, qd)]),
        &lin([(&r.drive().stiffness, &sub(q, theta))]),
    ]);
    let thetad = add([qd, &div(&s, &d)]);
    // M v + Ṁ q̈ + ṅ = d/dt [M q̈ + n] with q⁽³⁾ = v.
    let rate = r.inverse_dynamics_dot(q, qd, qdd, v);
    Ok(degree3_core::<R, N>(r, q, qd, qdd, theta, &thetad, &rate, &d, dl, dm))
}

/// The relative-degree-3 laws from the measured state: q̈ = M⁻¹[K(θ−q) + D(θ̇−q̇) − n − D_l q̇];
/// with `friction_feedforward`, K_r f(K_r θ̇) (5.2) is added to τ.
#[allow(clippy::too_many_arguments)]
fn degree3_state<R: ElasticDynamics<N> + ?Sized, const N: usize>(
    r: &R,
    q: &[f64; N],
    qd: &[f64; N],
    theta: &[f64; N],
    thetad: &[f64; N],
    outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
    dl: &[f64; N],
    dm: &[f64; N],
    friction_feedforward: bool,
) -> Result<LawOutput<N>, LawError> {
    let d = r.drive().transmission_damping;
    nonzero(&d)?;
    // Two stages in one pass: q̈ from M and n, then Ṁ q̈ + ṅ.
    let st = r.law_stages_rate(q, qd, |m, n| {
        let rhs = sub(
            &sub(
                &add([
                    &lin([(&r.drive().stiffness, &sub(theta, q))]),
                    &lin([(&d, &sub(thetad, qd))]),
                ]),
                n,
            ),
            &lin([(dl, qd)]),
        );
        r.solve_mass_matrix(m, &rhs)
            .ok_or(LawError::MassMatrixNotPositiveDefinite)
    })?;
    let qdd = st.qdd;
    let v = outer(&qdd, &[0.0; N]);
    let rate = add([&mat_vec(&st.mass_matrix, &v), &st.torque_rate]);
    let mut tau = degree3_core::<R, N>(r, q, qd, &qdd, theta, thetad, &rate, &d, dl, dm);
    if friction_feedforward {
        tau = add([&tau, &r.friction_torque(thetad)]);
    }
    Ok(LawOutput { tau, qdd, q3: v })
}

/// The relative-degree-3 laws' common part, from `rate` = M v + Ṁ q̈ + ṅ, with transmission
/// damping `d`, link damping `dl` and motor damping `dm` (zero for the relative
/// elastic-damped model).
#[allow(clippy::too_many_arguments)]
fn degree3_core<R: ElasticDynamics<N> + ?Sized, const N: usize>(
    r: &R,
    q: &[f64; N],
    qd: &[f64; N],
    qdd: &[f64; N],
    theta: &[f64; N],
    thetad: &[f64; N],
    rate: &[f64; N],
    d: &[f64; N],
    dl: &[f64; N],
    dm: &[f64; N],
) -> [f64; N] {
    let k = r.drive().stiffness;
    let d_total = add([dl, d]);
    let a = add([rate, &lin([(&d_total, qdd)]), &lin([(&k, &sub(qd, thetad))])]);
    let b_over_d = div(&r.drive().rotor_inertia, d);
    add([
        &lin([(&b_over_d, &a)]),
        &lin([(dm, thetad)]),
        &lin([(d, &sub(thetad, qd))]),
        &lin([(&k, &sub(theta, q))]),
    ])
}
