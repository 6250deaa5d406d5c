//! The feedback-linearization laws' stages in one pass (docs/model.md §3, "Stages").
//!
//! A law evaluates M and n at (q, q̇), solves for q̈, evaluates Ṁ q̈ + ṅ, solves for q⁽³⁾,
//! lets the outer loop choose q⁽⁴⁾ and evaluates d²/dt² τ. The three evaluations share the
//! kinematics, sin and cos; generated code and the run-time backend compute them as one
//! staged program whose stages hand their shared values on through a carry array, the
//! caller's closures (the solves, the outer loop) running in between.

use crate::RigidDynamics;
use crate::elastic::LawError;

/// The first two stages: M, n, the q̈ chosen from them and Ṁ q̈ + ṅ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateStages<const N: usize> {
    /// M(q).
    pub mass_matrix: [[f64; N]; N],
    /// n(q, q̇).
    pub nonlinear_effects: [f64; N],
    /// q̈, as the caller's `accel` chose it.
    pub qdd: [f64; N],
    /// Ṁ q̈ + ṅ: d/dt τ at q⁽³⁾ = 0 (τ = M q̈ + n).
    pub torque_rate: [f64; N],
}

/// All three stages: [`RateStages`], the (q⁽³⁾, q⁽⁴⁾) chosen from them and d²/dt² τ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawStages<const N: usize> {
    /// The first two stages.
    pub rate: RateStages<N>,
    /// q⁽³⁾, as the caller's `jerk` chose it.
    pub qddd: [f64; N],
    /// q⁽⁴⁾, as the caller's `jerk` chose it.
    pub qdddd: [f64; N],
    /// d²/dt² τ = M q⁽⁴⁾ + 2 Ṁ q⁽³⁾ + M̈ q̈ + n̈.
    pub torque_acceleration: [f64; N],
}

/// The first two stages from two stage functions sharing `carry`: `first(q, q̇) → (M, n)`,
/// `accel(M, n) → q̈`, `second(q, q̇, q̈) → Ṁ q̈ + ṅ`.
#[inline(always)]
pub fn rate_stages<C: ?Sized, const N: usize>(
    q: &[f64; N],
    qd: &[f64; N],
    accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
    carry: &mut C,
    first: impl FnOnce(&[f64; N], &[f64; N], &mut C) -> ([[f64; N]; N], [f64; N]),
    second: impl FnOnce(&[f64; N], &[f64; N], &[f64; N], &mut C) -> [f64; N],
) -> Result<RateStages<N>, LawError> {
    let (mass_matrix, nonlinear_effects) = first(q, qd, carry);
    let qdd = accel(&mass_matrix, &nonlinear_effects)?;
    let torque_rate = second(q, qd, &qdd, carry);
    Ok(RateStages {
        mass_matrix,
        nonlinear_effects,
        qdd,
        torque_rate,
    })
}

/// The three stages: [`rate_stages`], then `jerk(M, q̈, Ṁ q̈ + ṅ) → (q⁽³⁾, q⁽⁴⁾)` and
/// `third(q, q̇, q̈, q⁽³⁾, q⁽⁴⁾) → d²/dt² τ`.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
#[inline(always)]
pub fn law_stages<C: ?Sized, const N: usize>(
    q: &[f64; N],
    qd: &[f64; N],
    accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
    jerk: impl FnOnce(&[[f64; N]; N], &[f64; N], &[f64; N]) -> Result<([f64; N], [f64; N]), LawError>,
    carry: &mut C,
    first: impl FnOnce(&[f64; N], &[f64; N], &mut C) -> ([[f64; N]; N], [f64; N]),
    second: impl FnOnce(&[f64; N], &[f64; N], &[f64; N], &mut C) -> [f64; N],
    third: impl FnOnce(&[f64; N], &[f64; N], &[f64; N], &[f64; N], &[f64; N], &mut C) -> [f64; N],
) -> Result<LawStages<N>, LawError> {
    let rate = rate_stages(q, qd, accel, carry, first, second)?;
    let (qddd, qdddd) = jerk(&rate.mass_matrix, &rate.qdd, &rate.torque_rate)?;
    let torque_acceleration = third(q, qd, &rate.qdd, &qddd, &qdddd, carry);
    Ok(LawStages {
        rate,
        qddd,
        qdddd,
        torque_acceleration,
    })
}

/// [`rate_stages`] from `robot`'s quantities apart (M and n in one pass, then d/dt τ at
/// q⁽³⁾ = 0): the trait's default, and the baseline `flexjoint bench` times the staged
/// program against.
#[inline(always)]
pub fn rate_stages_apart<R: RigidDynamics<N> + ?Sized, const N: usize>(
    robot: &R,
    q: &[f64; N],
    qd: &[f64; N],
    accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
) -> Result<RateStages<N>, LawError> {
    rate_stages(
        q,
        qd,
        accel,
        &mut (),
        |q, qd, _| robot.mass_matrix_and_bias(q, qd),
        |q, qd, qdd, _| robot.inverse_dynamics_dot(q, qd, qdd, &[0.0; N]),
    )
}

/// [`law_stages`] from `robot`'s quantities apart (see [`rate_stages_apart`], then
/// d²/dt² τ).
#[allow(clippy::type_complexity)]
#[inline(always)]
pub fn law_stages_apart<R: RigidDynamics<N> + ?Sized, const N: usize>(
    robot: &R,
    q: &[f64; N],
    qd: &[f64; N],
    accel: impl FnOnce(&[[f64; N]; N], &[f64; N]) -> Result<[f64; N], LawError>,
    jerk: impl FnOnce(&[[f64; N]; N], &[f64; N], &[f64; N]) -> Result<([f64; N], [f64; N]), LawError>,
) -> Result<LawStages<N>, LawError> {
    law_stages(
        q,
        qd,
        accel,
        jerk,
        &mut (),
        |q, qd, _| robot.mass_matrix_and_bias(q, qd),
        |q, qd, qdd, _| robot.inverse_dynamics_dot(q, qd, qdd, &[0.0; N]),
        |q, qd, qdd, q3, q4, _| robot.inverse_dynamics_ddot(q, qd, qdd, q3, q4),
    )
}
