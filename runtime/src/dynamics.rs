//! Where a plant gets M, n, U and the drive constants: generated code, or the numeric
//! reference on any model (for example one with perturbed masses).

use crate::crba::{CrbaData, crba};
use crate::kinematics::{KinematicsData, forward_kinematics};
use crate::rnea::{RneaData, rnea};
use flexjoint_generated::RigidDynamics;
use flexjoint_model::RobotModel;
use std::cell::RefCell;

/// Rigid-body dynamics a plant integrates.
pub trait Dynamics<const N: usize> {
    fn mass_matrix(&self, q: &[f64; N]) -> [[f64; N]; N];
    fn nonlinear_effects(&self, q: &[f64; N], qd: &[f64; N]) -> [f64; N];
    fn potential_energy(&self, q: &[f64; N]) -> f64;
    /// M x = b; `None` when M is not positive definite.
    fn solve(&self, m: &[[f64; N]; N], b: &[f64; N]) -> Option<[f64; N]>;
}

/// A robot's derived dynamics, compiled (generated code) or run-time (the program backend):
/// anything implementing [`RigidDynamics`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Generated<R>(pub R);

impl<R> Generated<R> {
    pub fn new(robot: R) -> Self {
        Generated(robot)
    }
}

impl<R: RigidDynamics<N>, const N: usize> Dynamics<N> for Generated<R> {
    fn mass_matrix(&self, q: &[f64; N]) -> [[f64; N]; N] {
        self.0.mass_matrix(q)
    }
    fn nonlinear_effects(&self, q: &[f64; N], qd: &[f64; N]) -> [f64; N] {
        self.0.nonlinear_effects(q, qd)
    }
    fn potential_energy(&self, q: &[f64; N]) -> f64 {
        self.0.potential_energy(q)
    }
    fn solve(&self, m: &[[f64; N]; N], b: &[f64; N]) -> Option<[f64; N]> {
        self.0.solve_mass_matrix(m, b)
    }
}

/// The numeric reference (CRBA, RNEA) on a model. Allocates nothing per call.
#[derive(Debug)]
pub struct Numeric {
    pub model: RobotModel,
    crba: RefCell<CrbaData>,
    rnea: RefCell<RneaData>,
    kin: RefCell<KinematicsData>,
}

impl Numeric {
    pub fn new(model: RobotModel) -> Self {
        Numeric {
            crba: RefCell::new(CrbaData::new(&model)),
            rnea: RefCell::new(RneaData::new(&model)),
            kin: RefCell::new(KinematicsData::new(&model)),
            model,
        }
    }
}

impl<const N: usize> Dynamics<N> for Numeric {
    fn mass_matrix(&self, q: &[f64; N]) -> [[f64; N]; N] {
        let mut d = self.crba.borrow_mut();
        let m = crba(&self.model, &mut d, q);
        std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
    }
    fn nonlinear_effects(&self, q: &[f64; N], qd: &[f64; N]) -> [f64; N] {
        let mut d = self.rnea.borrow_mut();
        let t = rnea(&self.model, &mut d, q, qd, &[0.0; N]);
        std::array::from_fn(|i| t[i])
    }
    fn potential_energy(&self, q: &[f64; N]) -> f64 {
        let mut k = self.kin.borrow_mut();
        forward_kinematics(&self.model, &mut k, q);
        -self
            .model
            .joints
            .iter()
            .zip(&k.com)
            .map(|(j, c)| j.body.mass * self.model.gravity.dot(c))
            .sum::<f64>()
    }
    fn solve(&self, m: &[[f64; N]; N], b: &[f64; N]) -> Option<[f64; N]> {
        let mm = nalgebra::SMatrix::<f64, N, N>::from_fn(|i, j| m[i][j]);
        let x = mm.cholesky()?.solve(&nalgebra::SVector::<f64, N>::from_fn(|i, _| b[i]));
        Some(std::array::from_fn(|i| x[i]))
    }
}

pub use flexjoint_generated::Drive;

/// Joints `pair` of an N-joint dynamics with the others locked at `q0` (and at rest): the
/// 2×2 block of M, the pair's entries of n and the whole U (the plant side of a joint-pair
/// study; [`crate::pair::PairRobot`] is the controller side).
#[derive(Debug, Clone)]
pub struct LockedPair<D, const N: usize> {
    pub inner: D,
    pub pair: [usize; 2],
    pub q0: [f64; N],
}

impl<D: Dynamics<N>, const N: usize> LockedPair<D, N> {
    fn full(&self, q: &[f64; 2], base: &[f64; N]) -> [f64; N] {
        let mut f = *base;
        f[self.pair[0]] = q[0];
        f[self.pair[1]] = q[1];
        f
    }
}

impl<D: Dynamics<N>, const N: usize> Dynamics<2> for LockedPair<D, N> {
    fn mass_matrix(&self, q: &[f64; 2]) -> [[f64; 2]; 2] {
        let m = self.inner.mass_matrix(&self.full(q, &self.q0));
        let [i, j] = self.pair;
        [[m[i][i], m[i][j]], [m[j][i], m[j][j]]]
    }
    fn nonlinear_effects(&self, q: &[f64; 2], qd: &[f64; 2]) -> [f64; 2] {
        let n = self
            .inner
            .nonlinear_effects(&self.full(q, &self.q0), &self.full(qd, &[0.0; N]));
        [n[self.pair[0]], n[self.pair[1]]]
    }
    fn potential_energy(&self, q: &[f64; 2]) -> f64 {
        self.inner.potential_energy(&self.full(q, &self.q0))
    }
    fn solve(&self, m: &[[f64; 2]; 2], b: &[f64; 2]) -> Option<[f64; 2]> {
        let mm = nalgebra::Matrix2::new(m[0][0], m[0][1], m[1][0], m[1][1]);
        let x = mm.cholesky()?.solve(&nalgebra::Vector2::new(b[0], b[1]));
        Some([x[0], x[1]])
    }
}

impl<D: Dynamics<N>, const N: usize> Dynamics<N> for &D {
    fn mass_matrix(&self, q: &[f64; N]) -> [[f64; N]; N] {
        (**self).mass_matrix(q)
    }
    fn nonlinear_effects(&self, q: &[f64; N], qd: &[f64; N]) -> [f64; N] {
        (**self).nonlinear_effects(q, qd)
    }
    fn potential_energy(&self, q: &[f64; N]) -> f64 {
        (**self).potential_energy(q)
    }
    fn solve(&self, m: &[[f64; N]; N], b: &[f64; N]) -> Option<[f64; N]> {
        (**self).solve(m, b)
    }
}
