//! Controllers for the simulation loop: feedback linearization with a pole-placed outer
//! loop, and a joint PD on the motor side.

use crate::outer::{PoleError, chain_control, chain_gains};
use crate::plant::State;
use crate::sim::{ControlError, Controller};
use crate::trajectory::Reference;
use flexjoint_generated::ElasticDynamics;

/// Which feedback-linearization law (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Law {
    /// (3.8), q⁽⁴⁾ = v.
    Elastic,
    /// (3.24) corrected, q⁽⁴⁾ = v.
    DirectDamped,
    /// (3.30) corrected, q⁽³⁾ = v.
    RelativeDamped,
    /// (5.1) smooth part, q⁽³⁾ = v.
    Ejm,
}

impl Law {
    /// Relative degree r: q⁽ʳ⁾ = v.
    pub fn relative_degree(self) -> usize {
        match self {
            Law::Elastic | Law::DirectDamped => 4,
            Law::RelativeDamped | Law::Ejm => 3,
        }
    }

    /// τ for the measured state, with the outer loop `outer(q̈, q⁽³⁾) → v`.
    pub fn torque<R: ElasticDynamics<N> + ?Sized, const N: usize>(
        self,
        robot: &R,
        x: &State<N>,
        outer: impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N],
        friction_feedforward: bool,
    ) -> Result<flexjoint_generated::LawOutput<N>, flexjoint_generated::LawError> {
        let (q, qd, th, thd) = (&x.q, &x.qd, &x.theta, &x.thetad);
        match self {
            Law::Elastic => robot.elastic_law_state(q, qd, th, thd, outer),
            Law::DirectDamped => robot.direct_damped_law_state(q, qd, th, thd, outer),
            Law::RelativeDamped => robot.relative_damped_law_state(q, qd, th, thd, outer),
            Law::Ejm => robot.ejm_law_state(q, qd, th, thd, outer, friction_feedforward),
        }
    }
}

/// Feedback linearization tracking a reference; outputs the link-side torque τ.
pub struct FeedbackLinearization<R, Ref, const N: usize> {
    pub law: Law,
    pub gains: Vec<f64>,
    pub reference: Ref,
    pub friction_feedforward: bool,
    pub robot: R,
}

impl<R: ElasticDynamics<N>, Ref: Reference<N>, const N: usize> FeedbackLinearization<R, Ref, N> {
    /// `poles`: r negative reals for the error dynamics (r = the law's relative degree).
    pub fn new(robot: R, law: Law, poles: &[f64], reference: Ref) -> Result<Self, PoleError> {
        if poles.len() != law.relative_degree() {
            return Err(PoleError::Count {
                needed: law.relative_degree(),
                got: poles.len(),
            });
        }
        Ok(FeedbackLinearization {
            law,
            gains: chain_gains(poles)?,
            reference,
            friction_feedforward: false,
            robot,
        })
    }
}

impl<R: ElasticDynamics<N>, Ref: Reference<N>, const N: usize> Controller<N> for FeedbackLinearization<R, Ref, N> {
    fn control(&mut self, t: f64, x: &State<N>) -> Result<[f64; N], ControlError> {
        let yd = self.reference.eval(t);
        let gains = &self.gains;
        let out = self.law.torque(
            &self.robot,
            x,
            |qdd, q3| chain_control(gains, &yd, &[x.q, x.qd, *qdd, *q3]),
            self.friction_feedforward,
        )?;
        Ok(out.tau)
    }
}

/// Decentralized PD on the motor position with gravity-free set point: τ = Kp(q_d − θ) + Kd(q̇_d − θ̇).
pub struct MotorPd<Ref, const N: usize> {
    pub kp: [f64; N],
    pub kd: [f64; N],
    pub reference: Ref,
}

impl<Ref: Reference<N>, const N: usize> Controller<N> for MotorPd<Ref, N> {
    fn control(&mut self, t: f64, x: &State<N>) -> Result<[f64; N], ControlError> {
        let yd = self.reference.eval(t);
        Ok(std::array::from_fn(|i| {
            self.kp[i] * (yd[0][i] - x.theta[i]) + self.kd[i] * (yd[1][i] - x.thetad[i])
        }))
    }
}
