//! A pair of joints of a larger robot, the others locked at q₀: a 2-axis robot that the
//! study, the laws and the plants use like any other.
//!
//! With the locked joints at rest (q̇ = q̈ = q⁽³⁾ = 0 there), every quantity of the pair is
//! the pair's block of the full robot's at the full configuration: M, Ṁ, M̈ and C are the
//! 2×2 sub-blocks, c_ijk the sub-tensor, g, n, ṅ, n̈ the pair's entries (so the locked
//! joints' gravity and coupling at q₀ act on the pair), and G(s) is the full robot's closed
//! form for the pair (docs/model.md §4, "the others locked").

use flexjoint_generated::{
    Drive, ElasticDynamics, EvalError, Layout, QuantityKind, RigidDynamics, TransferCoefficients, check_shape,
};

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
        current_bandwidth: pick(&d.current_bandwidth),
        encoder_counts: pick(&d.encoder_counts),
    }
}

/// A joint pair that does not exist on the robot, or a locking configuration of the wrong size.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PairError {
    #[error("joints {} and {}: two different joints from 1 to {dof}", joints[0], joints[1])]
    Joints {
        /// The joints asked for, 1-based.
        joints: [usize; 2],
        dof: usize,
    },
    #[error("the locking configuration has {got} values; the robot has {dof} joints")]
    Configuration { got: usize, dof: usize },
}

/// Two joints of a robot and the configuration q₀ the others are locked at (at rest): the
/// one description of "a joint pair at q₀" — what `--pair`/`--q0` select, what the study
/// and the robustness plants run on, what [`PairRobot`] views a robot through. A 2-joint
/// robot is the pair [0, 1] of itself.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPair {
    joints: [usize; 2],
    q0: Vec<f64>,
}

impl JointPair {
    /// Joints `i` and `j` (0-based, different, below `q0.len()`, in either order) with the
    /// others locked at `q0`.
    pub fn new(i: usize, j: usize, q0: Vec<f64>) -> Result<Self, PairError> {
        let dof = q0.len();
        if i == j || i >= dof || j >= dof {
            return Err(PairError::Joints {
                joints: [i + 1, j + 1],
                dof,
            });
        }
        Ok(JointPair {
            joints: [i.min(j), i.max(j)],
            q0,
        })
    }

    /// The pair's joints (0-based, ascending) in the full robot.
    pub fn joints(&self) -> [usize; 2] {
        self.joints
    }

    /// Where the locked joints are (the whole configuration; the pair's own entries are
    /// where the pair starts).
    pub fn q0(&self) -> &[f64] {
        &self.q0
    }

    /// The robot's number of joints.
    pub fn dof(&self) -> usize {
        self.q0.len()
    }

    /// The pair's own starting configuration.
    pub fn pair_q0(&self) -> [f64; 2] {
        self.joints.map(|k| self.q0.get(k).copied().unwrap_or(0.0))
    }

    /// The same pair of the robot reduced to it (`RobotModel::with_joints_locked`): [0, 1]
    /// at the pair's own q₀.
    pub fn reduced(&self) -> JointPair {
        JointPair {
            joints: [0, 1],
            q0: self.pair_q0().to_vec(),
        }
    }

    /// The full configuration for the pair's `q`.
    fn full<const N: usize>(&self, q: &[f64; 2]) -> [f64; N] {
        let mut x: [f64; N] = std::array::from_fn(|k| self.q0.get(k).copied().unwrap_or(0.0));
        self.place(&mut x, q);
        x
    }

    /// A rate of the pair, zero on the locked joints.
    fn rate<const N: usize>(&self, v: &[f64; 2]) -> [f64; N] {
        let mut x = [0.0; N];
        self.place(&mut x, v);
        x
    }

    fn place<const N: usize>(&self, x: &mut [f64; N], v: &[f64; 2]) {
        for (k, vk) in self.joints.iter().zip(v) {
            if let Some(xk) = x.get_mut(*k) {
                *xk = *vk;
            }
        }
    }
}

/// A robot seen through a [`JointPair`]: a 2-joint robot whose every quantity is the full
/// robot's pair block at the full configuration.
#[derive(Debug, Clone)]
pub struct PairRobot<'a, R, const N: usize> {
    robot: &'a R,
    pair: JointPair,
    name: String,
    drive: Drive<2>,
}

impl<'a, R: ElasticDynamics<N>, const N: usize> PairRobot<'a, R, N> {
    /// Joints `i` and `j` (0-based, different, below N) of `robot` at `q0`.
    pub fn new(robot: &'a R, i: usize, j: usize, q0: [f64; N]) -> Result<Self, PairError> {
        Self::of(robot, JointPair::new(i, j, q0.to_vec())?)
    }

    /// `robot` through `pair` (whose configuration must have N entries).
    pub fn of(robot: &'a R, pair: JointPair) -> Result<Self, PairError> {
        if pair.dof() != N {
            return Err(PairError::Configuration {
                got: pair.dof(),
                dof: N,
            });
        }
        let [i, j] = pair.joints();
        let drive = pair_drive(robot.drive(), [i, j]);
        let name = if N == 2 {
            robot.name().to_string()
        } else {
            format!("{} joints {},{}", robot.name(), i + 1, j + 1)
        };
        Ok(PairRobot {
            robot,
            pair,
            name,
            drive,
        })
    }

    /// The pair's joints (0-based) in the full robot.
    pub fn joints(&self) -> [usize; 2] {
        self.pair.joints()
    }

    /// The selection this robot is seen through.
    pub fn pair(&self) -> &JointPair {
        &self.pair
    }
}

impl<R: ElasticDynamics<N>, const N: usize> RigidDynamics<2> for PairRobot<'_, R, N> {
    fn name(&self) -> &str {
        &self.name
    }
    fn joint_names(&self) -> [&str; 2] {
        let names = self.robot.joint_names();
        self.pair.joints().map(|k| names.get(k).copied().unwrap_or(""))
    }
    fn provides(&self, quantity: QuantityKind) -> bool {
        self.robot.provides(quantity)
    }
    /// The full robot's quantity at the full configuration (the pair's q, the locked
    /// joints' q₀; every rate zero on the locked joints), restricted to the pair: the
    /// entries of a vector, the 2×2 block of a matrix, the sub-tensor of c_ijk.
    #[inline(always)]
    fn evaluate(&self, quantity: QuantityKind, args: &[&[f64; 2]], out: &mut [f64]) -> Result<(), EvalError> {
        check_shape(quantity, args, out)?;
        let full: [[f64; N]; 5] = std::array::from_fn(|k| match (k, args.get(k)) {
            (0, Some(q)) => self.pair.full(q),
            (_, Some(v)) => self.pair.rate(v),
            (_, None) => [0.0; N],
        });
        let refs: [&[f64; N]; 5] = std::array::from_fn(|k| &full[k]);
        // The full robot's outputs: N² numbers at most, N³ for c_ijk.
        let (mut matrix, mut tensor) = ([[0.0; N]; N], None);
        let whole = match quantity.layout() {
            Layout::Tensor3 => tensor.insert([[[0.0; N]; N]; N]).as_flattened_mut().as_flattened_mut(),
            _ => matrix.as_flattened_mut(),
        };
        let whole = &mut whole[..quantity.outputs(N)];
        self.robot.evaluate(quantity, &refs[..args.len()], whole)?;
        let [i, j] = self.pair.joints();
        let p = [i, j];
        for (k, o) in out.iter_mut().enumerate() {
            *o = match quantity.layout() {
                Layout::Scalar => whole[0],
                Layout::Vector => whole[p[k]],
                Layout::Matrix => whole[p[k / 2] * N + p[k % 2]],
                Layout::Tensor3 => whole[(p[k / 4] * N + p[(k / 2) % 2]) * N + p[k % 2]],
            };
        }
        Ok(())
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
        let [a, b] = self.pair.joints();
        self.robot.transfer_pair(&self.pair.full(q), a, b, theta)
    }
    fn decoupler_pair(
        &self,
        q: &[f64; 2],
        i: usize,
        j: usize,
        structure: flexjoint_generated::DecouplerStructure,
    ) -> Option<flexjoint_generated::DecouplerCoefficients> {
        if (i, j) != (0, 1) {
            return None;
        }
        let [a, b] = self.pair.joints();
        self.robot.decoupler_pair(&self.pair.full(q), a, b, structure)
    }
}
