//! Model feedforward along a planned reference (docs/loop.md, "Feedforward"): the torque
//! that makes the model follow q_r(t) exactly, from the generated M, n and their time
//! derivatives.

use crate::plant::Model;
use crate::trajectory::Reference;
use flexjoint_generated::ElasticDynamics;
use flexjoint_generated::elastic::motor_friction;

/// The link-side torque τ_ff(t) for the reference derivatives `r` = [q_r, q̇_r, q̈_r, q_r⁽³⁾, q_r⁽⁴⁾]
/// on `model`:
/// - rigid (2.25): τ = M q̈_r + n(q_r, q̇_r);
/// - elastic ones: with the link torque τ_l = M q̈_r + n + D_l q̇_r the spring must carry,
///   θ_r = q_r + K⁻¹ τ_l (exact for (2.36) and (2.50); first order in D_ml for the models with
///   transmission damping), and τ = B θ̈_r + D_m θ̇_r + τ_l + K_r f(K_r θ̇_r) (the motor's
///   friction (5.2) on the industrial model), τ̇_l and τ̈_l from Ṁ, M̈, ṅ, n̈.
pub fn inverse_dynamics<R: ElasticDynamics<N> + ?Sized, const N: usize>(
    robot: &R,
    model: Model,
    r: &[[f64; N]; 5],
) -> [f64; N] {
    let [q, qd, qdd, q3, q4] = r;
    let (m, n) = robot.mass_matrix_and_bias(q, qd);
    let mv = |a: &[[f64; N]; N], v: &[f64; N]| -> [f64; N] {
        std::array::from_fn(|i| a[i].iter().zip(v).map(|(x, y)| x * y).sum())
    };
    let inertial = mv(&m, qdd);
    if model == Model::Rigid {
        return std::array::from_fn(|i| inertial[i] + n[i]);
    }
    let d = robot.drive();
    let dl = match model {
        Model::DirectDamped | Model::Industrial => d.link_damping,
        _ => [0.0; N],
    };
    let dm = match model {
        Model::DirectDamped | Model::Industrial => d.motor_damping,
        _ => [0.0; N],
    };
    let (md, mdd) = (robot.mass_matrix_dot(q, qd), robot.mass_matrix_ddot(q, qd, qdd));
    let (nd, ndd) = (
        robot.nonlinear_effects_dot(q, qd, qdd),
        robot.nonlinear_effects_ddot(q, qd, qdd, q3),
    );
    let (a1, a2) = (mv(&md, qdd), mv(&m, q3));
    let (b1, b2, b3) = (mv(&mdd, qdd), mv(&md, q3), mv(&m, q4));
    std::array::from_fn(|i| {
        let tau_l = inertial[i] + n[i] + dl[i] * qd[i];
        let tau_l_dot = a1[i] + a2[i] + nd[i] + dl[i] * qdd[i];
        let tau_l_ddot = b1[i] + 2.0 * b2[i] + b3[i] + ndd[i] + dl[i] * q3[i];
        let k = d.stiffness[i];
        let thetad = qd[i] + tau_l_dot / k;
        let thetadd = qdd[i] + tau_l_ddot / k;
        let friction = if model == Model::Industrial {
            d.gear_ratio[i] * motor_friction(d.friction_max[i], d.friction_speed[i], d.gear_ratio[i] * thetad)
        } else {
            0.0
        };
        d.rotor_inertia[i] * thetadd + dm[i] * thetad + tau_l + friction
    })
}

/// The feedforward of a reference, on a model: τ_ff(t), link side.
#[derive(Debug, Clone, Copy)]
pub struct Feedforward<R, Ref> {
    pub robot: R,
    pub model: Model,
    pub reference: Ref,
}

impl<R, Ref> Feedforward<R, Ref> {
    /// τ_ff at t.
    pub fn torque<const N: usize>(&self, t: f64) -> [f64; N]
    where
        R: ElasticDynamics<N>,
        Ref: Reference<N>,
    {
        inverse_dynamics(&self.robot, self.model, &self.reference.eval(t))
    }
}
