//! Plant models as ODE right-hand sides on the state [q, q̇, θ, θ̇] (link-side θ).

use crate::dynamics::Drive;
use flexjoint_generated::RigidDynamics;
use flexjoint_generated::elastic::motor_friction;

/// The state of an elastic-joint robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<const N: usize> {
    pub q: [f64; N],
    pub qd: [f64; N],
    pub theta: [f64; N],
    pub thetad: [f64; N],
}

impl<const N: usize> State<N> {
    pub fn zeros() -> Self {
        State {
            q: [0.0; N],
            qd: [0.0; N],
            theta: [0.0; N],
            thetad: [0.0; N],
        }
    }

    /// The state at rest at q with unloaded springs (θ = q).
    pub fn at_rest(q: [f64; N]) -> Self {
        State {
            q,
            qd: [0.0; N],
            theta: q,
            thetad: [0.0; N],
        }
    }

    fn parts(&self) -> [&[f64; N]; 4] {
        [&self.q, &self.qd, &self.theta, &self.thetad]
    }

    /// self + h·d.
    pub fn axpy(&self, h: f64, d: &State<N>) -> State<N> {
        let f = |a: &[f64; N], b: &[f64; N]| std::array::from_fn(|i| a[i] + h * b[i]);
        State {
            q: f(&self.q, &d.q),
            qd: f(&self.qd, &d.qd),
            theta: f(&self.theta, &d.theta),
            thetad: f(&self.thetad, &d.thetad),
        }
    }

    /// The first non-finite entry, as ("q[2]", value).
    pub fn first_non_finite(&self) -> Option<(String, f64)> {
        for (name, v) in ["q", "qd", "theta", "thetad"].iter().zip(self.parts()) {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Some((format!("{name}[{}]", i + 1), v[i]));
            }
        }
        None
    }

    /// Largest absolute entry.
    pub fn max_abs(&self) -> f64 {
        self.parts()
            .iter()
            .flat_map(|v| v.iter())
            .fold(0.0, |m, x| m.max(x.abs()))
    }
}

/// Which equations (thesis chapter 2 and 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Model {
    /// (2.25): M q̈ + n = τ; θ follows q.
    Rigid,
    /// (2.36): M q̈ + n + K(q−θ) = 0, B θ̈ + K(θ−q) = τ.
    Elastic,
    /// (2.44): damping D = D_ml on θ̇ − q̇.
    RelativeDamped,
    /// (2.50): D_l on q̇, D_m on θ̇.
    DirectDamped,
    /// (5.1): D_l, D_m, D_ml and the saturated motor friction (5.2).
    #[cfg_attr(feature = "clap", value(alias = "ejm"))]
    Industrial,
}

impl Model {
    /// Every model, in the order the command line lists them.
    pub const ALL: [Model; 5] = [
        Model::Rigid,
        Model::Elastic,
        Model::RelativeDamped,
        Model::DirectDamped,
        Model::Industrial,
    ];

    /// The name on the command line (`--plant`) and in files that record the model.
    pub fn as_str(self) -> &'static str {
        match self {
            Model::Rigid => "rigid",
            Model::Elastic => "elastic",
            Model::RelativeDamped => "relative-damped",
            Model::DirectDamped => "direct-damped",
            Model::Industrial => "industrial",
        }
    }

    /// The model of a name [`Model::as_str`] gives (or `ejm`, the industrial model's alias).
    pub fn from_name(name: &str) -> Option<Model> {
        match name {
            "ejm" => Some(Model::Industrial),
            _ => Model::ALL.into_iter().find(|m| m.as_str() == name),
        }
    }
}

/// What the plant's input u is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// τ, link side.
    LinkTorque,
    /// τ_m at the motor shaft: τ = K_r τ_m.
    MotorTorque,
    /// Current i: τ = K_r K_t i.
    Current,
}

/// A plant: dynamics, drive constants and the equations used.
#[derive(Debug, Clone)]
pub struct Plant<D, const N: usize> {
    pub dynamics: D,
    pub drive: Drive<N>,
    pub model: Model,
    pub input: Input,
    /// Industrial model: the saturated motor friction (5.2) is on (default).
    pub motor_friction: bool,
    /// Optional saturated link friction: (f_max, ω_f) per joint, link side.
    pub link_friction: Option<([f64; N], [f64; N])>,
    /// Optional external torque step on the links (see [`Disturbance`]).
    pub disturbance: Option<Disturbance<N>>,
}

/// An external torque on the link side, τ_ext (it enters as M q̈ + n + … = K(θ−q) + … + τ_ext),
/// from time `at` on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disturbance<const N: usize> {
    pub at: f64,
    pub torque: [f64; N],
}

/// Why a right-hand side could not be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    #[error("M(q) is not positive definite")]
    MassMatrixNotPositiveDefinite,
}

impl<D: RigidDynamics<N>, const N: usize> Plant<D, N> {
    pub fn new(dynamics: D, drive: Drive<N>, model: Model) -> Self {
        Plant {
            dynamics,
            drive,
            model,
            input: Input::LinkTorque,
            motor_friction: true,
            link_friction: None,
            disturbance: None,
        }
    }

    /// Link-side torque of input u.
    pub fn link_torque(&self, u: &[f64; N]) -> [f64; N] {
        let d = &self.drive;
        std::array::from_fn(|i| match self.input {
            Input::LinkTorque => u[i],
            Input::MotorTorque => d.gear_ratio[i] * u[i],
            Input::Current => d.gear_ratio[i] * d.torque_constant[i] * u[i],
        })
    }

    /// ẋ = f(x, u), without the disturbance.
    pub fn derivative(&self, x: &State<N>, u: &[f64; N]) -> Result<State<N>, PlantError> {
        self.derivative_with(x, u, &[0.0; N])
    }

    /// ẋ = f(x, u) at time t: with the disturbance once it has started.
    pub fn derivative_at(&self, t: f64, x: &State<N>, u: &[f64; N]) -> Result<State<N>, PlantError> {
        match &self.disturbance {
            Some(d) if t >= d.at => self.derivative_with(x, u, &d.torque),
            _ => self.derivative(x, u),
        }
    }

    fn derivative_with(&self, x: &State<N>, u: &[f64; N], external: &[f64; N]) -> Result<State<N>, PlantError> {
        let d = &self.drive;
        let tau = self.link_torque(u);
        let (m, n) = self.dynamics.mass_matrix_and_bias(&x.q, &x.qd);
        let zero = [0.0; N];
        let (dml, dl, dm) = match self.model {
            Model::Rigid | Model::Elastic => (zero, zero, zero),
            Model::RelativeDamped => (d.transmission_damping, zero, zero),
            Model::DirectDamped => (zero, d.link_damping, d.motor_damping),
            Model::Industrial => (d.transmission_damping, d.link_damping, d.motor_damping),
        };
        if self.model == Model::Rigid {
            let rhs: [f64; N] = std::array::from_fn(|i| tau[i] - n[i] + external[i]);
            let qdd = self
                .dynamics
                .solve_mass_matrix(&m, &rhs)
                .ok_or(PlantError::MassMatrixNotPositiveDefinite)?;
            return Ok(State {
                q: x.qd,
                qd: qdd,
                theta: x.qd,
                thetad: qdd,
            });
        }
        // Spring and transmission-damper torque on the link: K(θ−q) + D_ml(θ̇−q̇).
        let coupling: [f64; N] =
            std::array::from_fn(|i| d.stiffness[i] * (x.theta[i] - x.q[i]) + dml[i] * (x.thetad[i] - x.qd[i]));
        let link_fr: [f64; N] = match &self.link_friction {
            Some((fm, wf)) => std::array::from_fn(|i| motor_friction(fm[i], wf[i], x.qd[i])),
            None => zero,
        };
        let rhs: [f64; N] = std::array::from_fn(|i| coupling[i] - n[i] - dl[i] * x.qd[i] - link_fr[i] + external[i]);
        let qdd = self
            .dynamics
            .solve_mass_matrix(&m, &rhs)
            .ok_or(PlantError::MassMatrixNotPositiveDefinite)?;
        let with_friction = self.model == Model::Industrial && self.motor_friction;
        let thetadd: [f64; N] = std::array::from_fn(|i| {
            let fr = if with_friction {
                d.gear_ratio[i] * motor_friction(d.friction_max[i], d.friction_speed[i], d.gear_ratio[i] * x.thetad[i])
            } else {
                0.0
            };
            (tau[i] - coupling[i] - dm[i] * x.thetad[i] - fr) / d.rotor_inertia[i]
        });
        Ok(State {
            q: x.qd,
            qd: qdd,
            theta: x.thetad,
            thetad: thetadd,
        })
    }

    /// Total energy: ½q̇ᵀMq̇ + ½θ̇ᵀBθ̇ + ½(θ−q)ᵀK(θ−q) + U(q) (rigid: no motor terms).
    pub fn energy(&self, x: &State<N>) -> f64 {
        let m = self.dynamics.mass_matrix(&x.q);
        let mut e = self.dynamics.potential_energy(&x.q);
        for (i, row) in m.iter().enumerate() {
            e += 0.5 * x.qd[i] * row.iter().zip(&x.qd).map(|(a, b)| a * b).sum::<f64>();
            if self.model != Model::Rigid {
                let s = x.theta[i] - x.q[i];
                e += 0.5 * self.drive.rotor_inertia[i] * x.thetad[i] * x.thetad[i]
                    + 0.5 * self.drive.stiffness[i] * s * s;
            }
        }
        e
    }
}
