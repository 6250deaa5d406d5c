//! The numeric reference (CRBA, RNEA) as a backend of the one dynamics interface: M, n, g
//! and U of any model (for example one with perturbed masses), computed by recursions
//! written apart from the generator.

use crate::crba::{CrbaData, crba};
use crate::kinematics::{KinematicsData, forward_kinematics};
use crate::rnea::{RneaData, rnea};
use flexjoint_generated::{ARG_NAMES, EvalError, QuantityKind, RigidDynamics};
use flexjoint_model::RobotModel;
use std::cell::RefCell;

pub use flexjoint_generated::Drive;

/// The numeric reference on a model. Allocates nothing per call.
#[derive(Debug)]
pub struct Numeric {
    pub model: RobotModel,
    crba: RefCell<CrbaData>,
    rnea: RefCell<RneaData>,
    kin: RefCell<KinematicsData>,
    /// q̇ = q̈ = 0, for g and n.
    zeros: Vec<f64>,
}

impl Numeric {
    pub fn new(model: RobotModel) -> Self {
        Numeric {
            crba: RefCell::new(CrbaData::new(&model)),
            rnea: RefCell::new(RneaData::new(&model)),
            kin: RefCell::new(KinematicsData::new(&model)),
            zeros: vec![0.0; model.dof()],
            model,
        }
    }
}

impl Numeric {
    /// [`RigidDynamics::evaluate`] for any number of joints (the model's): `args` hold
    /// `model.dof()` values each.
    pub fn evaluate_slices(&self, quantity: QuantityKind, args: &[&[f64]], out: &mut [f64]) -> Result<(), EvalError> {
        let n = self.model.dof();
        if args.len() != quantity.arguments() || args.iter().any(|a| a.len() != n) || out.len() != quantity.outputs(n) {
            return Err(EvalError::Shape {
                quantity,
                arguments: args.len(),
                outputs: out.len(),
            });
        }
        let busy = |_| EvalError::NotRun(quantity);
        match (quantity, args) {
            (QuantityKind::MassMatrix, [q]) => {
                let mut d = self.crba.try_borrow_mut().map_err(busy)?;
                let m = crba(&self.model, &mut d, q);
                for (k, o) in out.iter_mut().enumerate() {
                    *o = m[(k / n, k % n)];
                }
            }
            (QuantityKind::NonlinearEffects | QuantityKind::GravityTorque, [q, rest @ ..]) => {
                let mut d = self.rnea.try_borrow_mut().map_err(busy)?;
                let qd = rest.first().copied().unwrap_or(&self.zeros);
                out.copy_from_slice(rnea(&self.model, &mut d, q, qd, &self.zeros));
            }
            (QuantityKind::PotentialEnergy, [q]) => {
                let mut k = self.kin.try_borrow_mut().map_err(busy)?;
                forward_kinematics(&self.model, &mut k, q);
                let u = self.model.joints.iter().zip(&k.com);
                out.fill(-u.map(|(j, c)| j.body.mass * self.model.gravity.dot(c)).sum::<f64>());
            }
            _ => return Err(EvalError::Unavailable(quantity)),
        }
        Ok(())
    }
}

/// The quantities the recursions compute.
const PROVIDED: [QuantityKind; 4] = [
    QuantityKind::MassMatrix,
    QuantityKind::NonlinearEffects,
    QuantityKind::GravityTorque,
    QuantityKind::PotentialEnergy,
];

impl<const N: usize> RigidDynamics<N> for Numeric {
    fn name(&self) -> &str {
        &self.model.name
    }
    fn joint_names(&self) -> [&str; N] {
        let mut driven = self.model.driven_joints();
        std::array::from_fn(|_| driven.next().map_or("", |j| j.name.as_str()))
    }
    fn provides(&self, quantity: QuantityKind) -> bool {
        PROVIDED.contains(&quantity)
    }
    /// [`Numeric::evaluate_slices`], which checks the shape against the model.
    fn evaluate(&self, quantity: QuantityKind, args: &[&[f64; N]], out: &mut [f64]) -> Result<(), EvalError> {
        let mut slices: [&[f64]; ARG_NAMES.len()] = [&[]; ARG_NAMES.len()];
        for (s, a) in slices.iter_mut().zip(args) {
            *s = a.as_slice();
        }
        self.evaluate_slices(quantity, &slices[..args.len()], out)
    }
    /// Cholesky (nalgebra), independent of the generated LDLᵀ.
    fn solve_mass_matrix(&self, m: &[[f64; N]; N], b: &[f64; N]) -> Option<[f64; N]> {
        let mm = nalgebra::SMatrix::<f64, N, N>::from_fn(|i, j| m[i][j]);
        let x = mm.cholesky()?.solve(&nalgebra::SVector::<f64, N>::from_fn(|i, _| b[i]));
        Some(std::array::from_fn(|i| x[i]))
    }
}
