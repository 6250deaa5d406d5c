//! The table of rigid-dynamics quantities: the one list the generator derives and emits,
//! the run-time backend runs, the trait evaluates, and the CLI prints and times.

/// Names of the joint-variable arguments, by derivative order.
pub const ARG_NAMES: [&str; 5] = ["q", "qd", "qdd", "qddd", "qdddd"];

/// How a quantity's outputs are laid out (row-major; Christoffel symbols `[i][j][k]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// One number.
    Scalar,
    /// N numbers, one per joint.
    Vector,
    /// N × N, row-major.
    Matrix,
    /// N × N × N, `[i][j][k]`.
    Tensor3,
}

/// The rigid-dynamics quantities, as the generator emits them and the run-time backend runs
/// them: one list for both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum QuantityKind {
    /// M(q).
    MassMatrix,
    /// c_ijk(q).
    Christoffel,
    /// C(q, q̇).
    CoriolisMatrix,
    /// g(q).
    GravityTorque,
    /// U(q).
    PotentialEnergy,
    /// n(q, q̇) = C q̇ + g.
    NonlinearEffects,
    /// Ṁ(q, q̇).
    MassMatrixDot,
    /// M̈(q, q̇, q̈).
    MassMatrixDdot,
    /// ṅ(q, q̇, q̈).
    NonlinearEffectsDot,
    /// n̈(q, q̇, q̈, q⁽³⁾).
    NonlinearEffectsDdot,
    /// d/dt [M q̈ + n].
    InverseDynamicsDot,
    /// d²/dt² [M q̈ + n].
    InverseDynamicsDdot,
    /// C(q, q̇) v.
    CoriolisProduct,
    /// ∂g/∂q (q), the gravity stiffness.
    GravityStiffness,
}

impl QuantityKind {
    /// Every quantity, in emission order.
    pub const ALL: [QuantityKind; 14] = [
        QuantityKind::MassMatrix,
        QuantityKind::Christoffel,
        QuantityKind::CoriolisMatrix,
        QuantityKind::GravityTorque,
        QuantityKind::PotentialEnergy,
        QuantityKind::NonlinearEffects,
        QuantityKind::MassMatrixDot,
        QuantityKind::MassMatrixDdot,
        QuantityKind::NonlinearEffectsDot,
        QuantityKind::NonlinearEffectsDdot,
        QuantityKind::InverseDynamicsDot,
        QuantityKind::InverseDynamicsDdot,
        QuantityKind::CoriolisProduct,
        QuantityKind::GravityStiffness,
    ];

    /// The function name.
    pub const fn name(self) -> &'static str {
        match self {
            QuantityKind::MassMatrix => "mass_matrix",
            QuantityKind::Christoffel => "christoffel",
            QuantityKind::CoriolisMatrix => "coriolis_matrix",
            QuantityKind::GravityTorque => "gravity_torque",
            QuantityKind::PotentialEnergy => "potential_energy",
            QuantityKind::NonlinearEffects => "nonlinear_effects",
            QuantityKind::MassMatrixDot => "mass_matrix_dot",
            QuantityKind::MassMatrixDdot => "mass_matrix_ddot",
            QuantityKind::NonlinearEffectsDot => "nonlinear_effects_dot",
            QuantityKind::NonlinearEffectsDdot => "nonlinear_effects_ddot",
            QuantityKind::InverseDynamicsDot => "inverse_dynamics_dot",
            QuantityKind::InverseDynamicsDdot => "inverse_dynamics_ddot",
            QuantityKind::CoriolisProduct => "coriolis_product",
            QuantityKind::GravityStiffness => "gravity_stiffness",
        }
    }

    /// The doc comment, with the thesis's equation.
    pub fn doc(self) -> &'static str {
        match self {
            QuantityKind::MassMatrix => {
                "M(q), the joint-space inertia of (2.10) (Σ mᵢ J_Lᵢᵀ J_Lᵢ + J_Aᵢᵀ Rᵢ Iᵢ Rᵢᵀ J_Aᵢ), by the composite-rigid-body recursion; symmetric."
            }
            QuantityKind::Christoffel => {
                "Christoffel symbols of the first kind (2.22), `[i][j][k]` = c_ijk = ½(∂m_ij/∂q_k + ∂m_ik/∂q_j − ∂m_jk/∂q_i); c_ijk = c_ikj."
            }
            QuantityKind::CoriolisMatrix => "C(q, q̇) (2.22): C_ij = Σ_k c_ijk q̇_k, so that Ṁ − 2C is skew-symmetric.",
            QuantityKind::GravityTorque => "g(q) = ∂U/∂q (2.23), by the Newton–Euler recursion at rest.",
            QuantityKind::PotentialEnergy => "U(q) = −Σ mᵢ g₀ᵀ x_cᵢ.",
            QuantityKind::NonlinearEffects => "n(q, q̇) = C(q, q̇) q̇ + g(q), by the Newton–Euler recursion with q̈ = 0.",
            QuantityKind::MassMatrixDot => "Ṁ(q, q̇) = dM/dt.",
            QuantityKind::MassMatrixDdot => "M̈(q, q̇, q̈) = d²M/dt².",
            QuantityKind::NonlinearEffectsDot => "ṅ(q, q̇, q̈) = dn/dt.",
            QuantityKind::NonlinearEffectsDdot => "n̈(q, q̇, q̈, q⁽³⁾) = d²n/dt².",
            QuantityKind::InverseDynamicsDot => {
                "d/dt [M q̈ + n] = Ṁ q̈ + M q⁽³⁾ + ṅ, by the Newton–Euler recursion differentiated in time: what q⁽³⁾ of the laws needs (3.12)."
            }
            QuantityKind::InverseDynamicsDdot => {
                "d²/dt² [M q̈ + n] = M̈ q̈ + 2 Ṁ q⁽³⁾ + M q⁽⁴⁾ + n̈, by the Newton–Euler recursion differentiated twice: the bracket of law (3.8) with q⁽⁴⁾ = v."
            }
            QuantityKind::GravityStiffness => {
                "∂g/∂q (q), the gravity stiffness: the Hessian of U, symmetric; what linearizing M q̈ + n + K(q − θ) = 0 about a configuration adds to K (docs/model.md §4)."
            }
            QuantityKind::CoriolisProduct => {
                "C(q, q̇) v (2.22) without the N² table: ½ the derivative of n along q̇ → v (c_ijk = c_ikj), or Σ c_ijk q̇_k v_j, whichever has fewer operations."
            }
        }
    }

    /// How many joint-variable arguments (q, q̇, q̈, q⁽³⁾) it takes.
    #[inline]
    pub fn orders(self) -> u8 {
        match self {
            QuantityKind::MassMatrix
            | QuantityKind::Christoffel
            | QuantityKind::GravityTorque
            | QuantityKind::PotentialEnergy
            | QuantityKind::GravityStiffness => 1,
            QuantityKind::CoriolisMatrix | QuantityKind::NonlinearEffects | QuantityKind::MassMatrixDot => 2,
            QuantityKind::CoriolisProduct => 3,
            QuantityKind::MassMatrixDdot | QuantityKind::NonlinearEffectsDot => 3,
            QuantityKind::NonlinearEffectsDdot | QuantityKind::InverseDynamicsDot => 4,
            QuantityKind::InverseDynamicsDdot => 5,
        }
    }

    /// The joint-vector arguments' names (the third of `coriolis_product` is v, not q̈).
    pub fn arg_names(self) -> &'static [&'static str] {
        match self {
            QuantityKind::CoriolisProduct => &["q", "qd", "v"],
            k => ARG_NAMES.split_at(k.arguments().min(ARG_NAMES.len())).0,
        }
    }

    /// How its outputs are laid out.
    #[inline]
    pub fn layout(self) -> Layout {
        match self {
            QuantityKind::PotentialEnergy => Layout::Scalar,
            QuantityKind::GravityTorque | QuantityKind::NonlinearEffects => Layout::Vector,
            QuantityKind::NonlinearEffectsDot | QuantityKind::NonlinearEffectsDdot => Layout::Vector,
            QuantityKind::InverseDynamicsDot | QuantityKind::InverseDynamicsDdot => Layout::Vector,
            QuantityKind::CoriolisProduct => Layout::Vector,
            QuantityKind::Christoffel => Layout::Tensor3,
            _ => Layout::Matrix,
        }
    }

    /// Whether it is a time derivative (derived only when asked for).
    pub fn is_time_derivative(self) -> bool {
        matches!(
            self,
            QuantityKind::MassMatrixDot
                | QuantityKind::MassMatrixDdot
                | QuantityKind::NonlinearEffectsDot
                | QuantityKind::NonlinearEffectsDdot
                | QuantityKind::InverseDynamicsDot
                | QuantityKind::InverseDynamicsDdot
        )
    }

    /// How many joint vectors it takes (q, q̇, … in order; [`Self::arg_names`]).
    #[inline]
    pub fn arguments(self) -> usize {
        self.orders() as usize
    }

    /// How many numbers it returns for `n` joints, in [`Layout`] order.
    #[inline]
    pub fn outputs(self, n: usize) -> usize {
        match self.layout() {
            Layout::Scalar => 1,
            Layout::Vector => n,
            Layout::Matrix => n * n,
            Layout::Tensor3 => n * n * n,
        }
    }

    /// Its short symbol, the key in `flexjoint eval` and `flexjoint bench` output.
    pub fn symbol(self) -> &'static str {
        match self {
            QuantityKind::MassMatrix => "M",
            QuantityKind::Christoffel => "christoffel",
            QuantityKind::CoriolisMatrix => "C",
            QuantityKind::GravityTorque => "g",
            QuantityKind::PotentialEnergy => "U",
            QuantityKind::NonlinearEffects => "n",
            QuantityKind::MassMatrixDot => "M_dot",
            QuantityKind::MassMatrixDdot => "M_ddot",
            QuantityKind::NonlinearEffectsDot => "n_dot",
            QuantityKind::NonlinearEffectsDdot => "n_ddot",
            QuantityKind::InverseDynamicsDot => "id_dot",
            QuantityKind::InverseDynamicsDdot => "id_ddot",
            QuantityKind::CoriolisProduct => "C_v",
            QuantityKind::GravityStiffness => "dg_dq",
        }
    }

    /// Its unit for a revolute joint (prismatic in parentheses where it differs): the
    /// `units` entry of `flexjoint eval`'s JSON. `C_v`'s assumes v is a velocity.
    pub fn unit(self) -> &'static str {
        match self {
            QuantityKind::MassMatrix | QuantityKind::Christoffel => "kg m² (kg for prismatic)",
            QuantityKind::CoriolisMatrix | QuantityKind::MassMatrixDot => "kg m²/s (kg/s for prismatic)",
            QuantityKind::MassMatrixDdot => "kg m²/s² (kg/s² for prismatic)",
            QuantityKind::GravityTorque | QuantityKind::NonlinearEffects | QuantityKind::CoriolisProduct => {
                "N m (N for prismatic)"
            }
            QuantityKind::PotentialEnergy => "J",
            QuantityKind::NonlinearEffectsDot | QuantityKind::InverseDynamicsDot => "N m/s (N/s for prismatic)",
            QuantityKind::NonlinearEffectsDdot | QuantityKind::InverseDynamicsDdot => "N m/s² (N/s² for prismatic)",
            QuantityKind::GravityStiffness => "N m/rad (N/m for prismatic)",
        }
    }
}

/// An entry point that computes several quantities of the table in one pass, sharing their
/// kinematics and trigonometry (what a controller or a simulator needs every cycle). Its
/// outputs are its parts' outputs in order; each equals the part's own function to round-off
/// (one program over the same derived expressions, the cheapest form for the whole).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Combined {
    /// M(q) and n(q, q̇): the forward dynamics' and every law's first stage.
    MassMatrixAndBias,
}

impl Combined {
    /// Every combined entry point.
    pub const ALL: [Combined; 1] = [Combined::MassMatrixAndBias];

    /// The quantities it computes, in output order.
    pub fn parts(self) -> &'static [QuantityKind] {
        match self {
            Combined::MassMatrixAndBias => &[QuantityKind::MassMatrix, QuantityKind::NonlinearEffects],
        }
    }

    /// The emitted function's name.
    pub fn name(self) -> &'static str {
        match self {
            Combined::MassMatrixAndBias => "mass_matrix_and_bias",
        }
    }

    /// Joint vectors it takes (q, q̇, …): the most of its parts'.
    pub fn orders(self) -> u8 {
        self.parts().iter().map(|k| k.orders()).max().unwrap_or(1)
    }

    /// Numbers it writes for an `n`-joint robot.
    pub fn outputs(self, n: usize) -> usize {
        self.parts().iter().map(|k| k.outputs(n)).sum()
    }
}
