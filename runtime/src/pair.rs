//! A pair of joints of a larger robot, the others locked at q₀: a 2-axis robot that the
//! study, the laws and the plants use like any other.
//!
//! With the locked joints at rest (q̇ = q̈ = q⁽³⁾ = 0 there), every quantity of the pair is
//! the pair's block of the full robot's at the full configuration: M, Ṁ, M̈ and C are the
//! 2×2 sub-blocks, c_ijk the sub-tensor, g, n, ṅ, n̈ the pair's entries (so the locked
//! joints' gravity and coupling at q₀ act on the pair), and G(s) is the full robot's closed
//! form for the pair (docs/model.md §4, "the others locked").

use flexjoint_generated::{Drive, ElasticDynamics, RigidDynamics, TransferCoefficients, solve_ldlt};

/// The drive constants of joints `pair` of an N-joint drive.
pub fn pair_drive<const N: usize>(d: &Drive<N>, pair: [usize; 2]) -> Drive<2> {
    let pick = |a: &[f64; N]| pair.map(|k| a[k]);
    Drive {
        gear_ratio: pick(&d.gear_ratio),
        rotor_inertia: pick(&d.rotor_inertia),
        stiffness: pick(&d.stiffness),
        transmission_damping: pick(&d.transmission_damping),
        link_damping: pick(&d.link_damping),
        motor_damping: pick(&d.motor_damping),
        torque_constant: pick(&d.torque_constant),
        friction_max: pick(&d.friction_max),
        friction_speed: pick(&d.friction_speed),
        motor_torque_limit: pick(&d.motor_torque_limit),
    }
}

/// A joint pair that does not exist on the robot.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("joints {} and {}: two different joints from 1 to {dof}", joints[0], joints[1])]
pub struct PairError {
    /// The joints asked for, 1-based.
    pub joints: [usize; 2],
    pub dof: usize,
}

/// Joints `i < j` of `robot`, the others locked at `q0`.
#[derive(Debug, Clone)]
pub struct PairRobot<'a, R, const N: usize> {
    robot: &'a R,
    pair: [usize; 2],
    q0: [f64; N],
    name: String,
    drive: Drive<2>,
}

impl<'a, R: ElasticDynamics<N>, const N: usize> PairRobot<'a, R, N> {
    /// Joints `i` and `j` (0-based, different, below N) of `robot` at `q0`.
    pub fn new(robot: &'a R, i: usize, j: usize, q0: [f64; N]) -> Result<Self, PairError> {
        if i == j || i >= N || j >= N {
            return Err(PairError {
                joints: [i + 1, j + 1],
                dof: N,
            });
        }
        let (i, j) = (i.min(j), i.max(j));
        let drive = pair_drive(robot.drive(), [i, j]);
        let name = if N == 2 {
            robot.name().to_string()
        } else {
            format!("{} joints {},{}", robot.name(), i + 1, j + 1)
        };
        Ok(PairRobot {
            robot,
            pair: [i, j],
            q0,
            name,
            drive,
        })
    }

    /// The pair's joints (0-based) in the full robot.
    pub fn joints(&self) -> [usize; 2] {
        self.pair
    }

    /// The full configuration for the pair's `q`.
    fn full(&self, q: &[f64; 2]) -> [f64; N] {
        let mut x = self.q0;
        x[self.pair[0]] = q[0];
        x[self.pair[1]] = q[1];
        x
    }

    /// A rate of the pair, zero on the locked joints.
    fn rate(&self, v: &[f64; 2]) -> [f64; N] {
        let mut x = [0.0; N];
        x[self.pair[0]] = v[0];
        x[self.pair[1]] = v[1];
        x
    }

    fn block(&self, m: &[[f64; N]; N]) -> [[f64; 2]; 2] {
        let [i, j] = self.pair;
        [[m[i][i], m[i][j]], [m[j][i], m[j][j]]]
    }

    fn entries(&self, v: &[f64; N]) -> [f64; 2] {
        [v[self.pair[0]], v[self.pair[1]]]
    }
}

impl<R: ElasticDynamics<N>, const N: usize> RigidDynamics<2> for PairRobot<'_, R, N> {
    fn name(&self) -> &str {
        &self.name
    }
    fn joint_names(&self) -> [&str; 2] {
        let names = self.robot.joint_names();
        [names[self.pair[0]], names[self.pair[1]]]
    }
    fn mass_matrix(&self, q: &[f64; 2]) -> [[f64; 2]; 2] {
        self.block(&self.robot.mass_matrix(&self.full(q)))
    }
    fn christoffel(&self, q: &[f64; 2]) -> [[[f64; 2]; 2]; 2] {
        let c = self.robot.christoffel(&self.full(q));
        let p = self.pair;
        std::array::from_fn(|a| std::array::from_fn(|b| std::array::from_fn(|k| c[p[a]][p[b]][p[k]])))
    }
    fn coriolis_matrix(&self, q: &[f64; 2], qd: &[f64; 2]) -> [[f64; 2]; 2] {
        self.block(&self.robot.coriolis_matrix(&self.full(q), &self.rate(qd)))
    }
    fn gravity_torque(&self, q: &[f64; 2]) -> [f64; 2] {
        self.entries(&self.robot.gravity_torque(&self.full(q)))
    }
    fn potential_energy(&self, q: &[f64; 2]) -> f64 {
        self.robot.potential_energy(&self.full(q))
    }
    fn nonlinear_effects(&self, q: &[f64; 2], qd: &[f64; 2]) -> [f64; 2] {
        self.entries(&self.robot.nonlinear_effects(&self.full(q), &self.rate(qd)))
    }
    fn mass_matrix_dot(&self, q: &[f64; 2], qd: &[f64; 2]) -> [[f64; 2]; 2] {
        self.block(&self.robot.mass_matrix_dot(&self.full(q), &self.rate(qd)))
    }
    fn mass_matrix_ddot(&self, q: &[f64; 2], qd: &[f64; 2], qdd: &[f64; 2]) -> [[f64; 2]; 2] {
        self.block(
            &self
                .robot
                .mass_matrix_ddot(&self.full(q), &self.rate(qd), &self.rate(qdd)),
        )
    }
    fn nonlinear_effects_dot(&self, q: &[f64; 2], qd: &[f64; 2], qdd: &[f64; 2]) -> [f64; 2] {
        self.entries(
            &self
                .robot
                .nonlinear_effects_dot(&self.full(q), &self.rate(qd), &self.rate(qdd)),
        )
    }
    fn nonlinear_effects_ddot(&self, q: &[f64; 2], qd: &[f64; 2], qdd: &[f64; 2], qddd: &[f64; 2]) -> [f64; 2] {
        self.entries(&self.robot.nonlinear_effects_ddot(
            &self.full(q),
            &self.rate(qd),
            &self.rate(qdd),
            &self.rate(qddd),
        ))
    }
    fn solve_mass_matrix(&self, m: &[[f64; 2]; 2], b: &[f64; 2]) -> Option<[f64; 2]> {
        solve_ldlt(m, b)
    }
}

impl<R: ElasticDynamics<N>, const N: usize> ElasticDynamics<2> for PairRobot<'_, R, N> {
    fn drive(&self) -> &Drive<2> {
        &self.drive
    }
    fn transfer_pair(&self, q: &[f64; 2], i: usize, j: usize, theta: bool) -> Option<TransferCoefficients> {
        if (i, j) != (0, 1) {
            return None;
        }
        self.robot
            .transfer_pair(&self.full(q), self.pair[0], self.pair[1], theta)
    }
}
