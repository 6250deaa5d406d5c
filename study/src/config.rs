//! The study's settings: the thesis's specifications and experiments, the actuator settings,
//! and the bounds on every size they imply.

use crate::StudyError;
use flexjoint_runtime::lti::Output;
use flexjoint_runtime::tune::Spec;

/// The specifications each loop is tuned to (thesis section 5.4; the velocity loops' are ours).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Specs {
    /// Joint position q: overshoot ≤ 5 %, 2 % settling ≤ 3 s (Comau's, section 5.4.1).
    pub joint: Spec,
    /// Motor position θ: ≤ 1.5 %, ≤ 0.1 s (section 5.4.2).
    pub motor: Spec,
    /// Link velocity q̇ loops: ≤ 5 %, ≤ 1 s.
    pub link_velocity: Spec,
    /// Motor velocity θ̇ loops, also the inner loop of the motor-position cascade: ≤ 15 %,
    /// ≤ 0.15 s (a velocity loop tolerates more overshoot; it must be fast for the 0.1 s spec).
    pub motor_velocity: Spec,
}

impl Specs {
    pub fn thesis() -> Self {
        let spec = |overshoot_percent, settling_time| Spec {
            overshoot_percent,
            settling_time,
        };
        Specs {
            joint: spec(5.0, 3.0),
            motor: spec(1.5, 0.1),
            link_velocity: spec(5.0, 1.0),
            motor_velocity: spec(15.0, 0.15),
        }
    }
}

/// An actuator setting: every experiment runs in each setting the study is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Actuators {
    /// No limit: the thesis's idealized setting (what its tables are compared with).
    Ideal,
    /// Every motor torque is clamped to the drive's limit (the URDF's effort / k_r, or the
    /// table's `torque_max`); controllers and decouplers are conditioned on the torques
    /// applied (docs/study.md, "Saturation").
    Limited,
}

impl Actuators {
    pub const ALL: [Actuators; 2] = [Actuators::Ideal, Actuators::Limited];

    /// The name in the CSV files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Actuators::Ideal => "ideal",
            Actuators::Limited => "limited",
        }
    }

    /// In prose.
    pub fn title(self) -> &'static str {
        match self {
            Actuators::Ideal => "ideal actuators",
            Actuators::Limited => "limited actuators",
        }
    }

    /// The motor torque limits [N m] a run applies: the drive's, or ∞.
    pub fn limits(self, drive: &flexjoint_runtime::dynamics::Drive<2>) -> [f64; 2] {
        match self {
            Actuators::Limited => drive.motor_torque_limit,
            Actuators::Ideal => [f64::INFINITY; 2],
        }
    }
}

/// The loop between controller and arm a run is in (docs/loop.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LoopSetting {
    /// Exact link states, no delay, instant torque: the thesis's loop.
    Thesis,
    /// Motor encoders and an observer, one period of delay, the current loop, encoder noise.
    Industrial,
}

impl LoopSetting {
    pub const ALL: [LoopSetting; 2] = [LoopSetting::Thesis, LoopSetting::Industrial];

    /// The name in the CSV files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            LoopSetting::Thesis => "thesis",
            LoopSetting::Industrial => "industrial",
        }
    }

    /// In prose.
    pub fn title(self) -> &'static str {
        match self {
            LoopSetting::Thesis => "thesis loop",
            LoopSetting::Industrial => "industrial loop",
        }
    }

    /// The runtime's loop model of this setting.
    pub fn model(self, cfg: &StudyConfig) -> flexjoint_runtime::cabinet::LoopModel {
        use flexjoint_runtime::cabinet::LoopModel;
        match self {
            LoopSetting::Thesis => LoopModel::thesis(cfg.velocity_filter),
            LoopSetting::Industrial => cfg.industrial_loop,
        }
    }
}

/// Settings of the whole study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyConfig {
    /// The actuator settings every experiment runs in (the thesis's `ideal`, `limited`).
    pub actuators: Vec<Actuators>,
    /// Control period [s] (1 ms: 1 kHz).
    pub period: f64,
    /// Step sizes (the thesis: 1…5 rad or rad/s).
    pub targets: Vec<f64>,
    /// ω₀ of the static and SVD decouplers [rad/s] (the seed: 1 and 10).
    pub static_omega: f64,
    pub svd_omega: f64,
    pub specs: Specs,
    /// LTI run length per output (q, θ, q̇, θ̇) [s]; the step is at t = 0.
    pub lti_duration: [f64; 4],
    /// LPV experiment: (time, target) of axis 1 and axis 2, and the run length.
    pub lpv_steps: [(f64, f64); 2],
    pub lpv_duration: f64,
    /// Nonlinear experiment: step time on axis 1 and run length.
    pub nonlinear_step: f64,
    pub nonlinear_duration: f64,
    /// Targets [rad] of the nonlinear experiment's step on axis 2 (axis 1 at rest), where
    /// M(q) changes along the run and scheduling the decoupler matters.
    pub axis2_targets: Vec<f64>,
    /// Poles of the feedback-linearization error dynamics (three: the EJM law has relative degree 3).
    pub fl_poles: [f64; 3],
    /// Ramp, sine and 7th-order move references run on the LTI and nonlinear models (axis 1
    /// tracks).
    pub tracking: Vec<flexjoint_runtime::trajectory::Profile>,
    /// Their amplitude [rad].
    pub tracking_amplitude: f64,
    /// RK4 substeps per control period for the sampled (LPV, nonlinear) runs.
    pub substeps: usize,
    /// Points kept per trace for the figures.
    pub trace_points: usize,
    /// The time constant [s] of the filtered difference that gives every controller of the
    /// sampled experiments its velocities from the measured positions.
    pub velocity_filter: f64,
    /// The tuner's grid (the full one; `smoke`: a coarse one).
    pub tuning: flexjoint_runtime::tune::Grid,
    /// The loops the nonlinear runs are in (the thesis's, the industrial one, or both).
    pub loops: Vec<LoopSetting>,
    /// The industrial loop's settings.
    pub industrial_loop: flexjoint_runtime::cabinet::LoopModel,
}

/// The control periods a study accepts [s]: 10 µs (100 kHz) to 0.1 s.
pub const MIN_PERIOD: f64 = 1e-5;
pub const MAX_PERIOD: f64 = 0.1;
/// The most control periods of one run (its samples are kept: 2e6 × a few arrays of two f64).
pub const MAX_RUN_PERIODS: usize = 2_000_000;

impl StudyConfig {
    /// Checks the sizes the settings imply before anything is allocated: the period's range
    /// and every run's number of periods.
    pub fn validate(&self) -> Result<(), StudyError> {
        if !(MIN_PERIOD..=MAX_PERIOD).contains(&self.period) {
            return Err(StudyError::Period { period: self.period });
        }
        let runs = [
            ("LTI q", self.lti_duration[0]),
            ("LTI θ", self.lti_duration[1]),
            ("LTI q̇", self.lti_duration[2]),
            ("LTI θ̇", self.lti_duration[3]),
            ("LPV", self.lpv_duration),
            ("nonlinear", self.nonlinear_duration),
        ];
        for (run, duration) in runs {
            let periods = duration / self.period;
            if !(periods.is_finite() && periods >= 0.0 && periods <= MAX_RUN_PERIODS as f64) {
                return Err(StudyError::RunTooLong {
                    run,
                    duration,
                    period: self.period,
                    periods,
                });
            }
        }
        if self.actuators.is_empty() {
            return Err(StudyError::NoActuatorSetting);
        }
        if self.loops.is_empty() {
            return Err(StudyError::NoLoopSetting);
        }
        Ok(())
    }

    /// The thesis's settings (chapter 5), in both actuator settings.
    pub fn thesis() -> Self {
        StudyConfig {
            actuators: Actuators::ALL.to_vec(),
            period: 1e-3,
            targets: vec![1.0, 2.0, 3.0, 4.0, 5.0],
            static_omega: flexjoint_runtime::decouple::STATIC_OMEGA0,
            svd_omega: flexjoint_runtime::decouple::SVD_OMEGA0,
            specs: Specs::thesis(),
            lti_duration: [10.0, 1.0, 3.0, 1.0],
            lpv_steps: [(6.0, 1.0), (12.0, 2.0)],
            lpv_duration: 18.0,
            nonlinear_step: 5.0,
            nonlinear_duration: 20.0,
            axis2_targets: vec![0.5, 1.0, 1.5, 2.0, 2.5],
            fl_poles: [-10.0, -10.0, -10.0],
            tracking: vec![
                flexjoint_runtime::trajectory::Profile::Ramp { duration: 2.0 },
                flexjoint_runtime::trajectory::Profile::Sine { period: 4.0 },
                flexjoint_runtime::trajectory::Profile::PointToPoint { duration: 1.0 },
            ],
            tracking_amplitude: 1.0,
            substeps: 4,
            trace_points: 1500,
            velocity_filter: 2e-3,
            tuning: flexjoint_runtime::tune::Grid::FULL,
            loops: LoopSetting::ALL.to_vec(),
            industrial_loop: flexjoint_runtime::cabinet::LoopModel::industrial(2e-3),
        }
    }

    /// A shortened study (unit steps, shorter runs) for tests and quick looks.
    pub fn quick() -> Self {
        StudyConfig {
            targets: vec![1.0],
            lti_duration: [6.0, 0.6, 2.0, 0.6],
            lpv_steps: [(1.0, 1.0), (5.0, 2.0)],
            lpv_duration: 9.0,
            nonlinear_step: 1.0,
            nonlinear_duration: 6.0,
            axis2_targets: vec![1.5],
            trace_points: 600,
            ..Self::thesis()
        }
    }

    /// `flexjoint study --quick`: [`quick`](Self::quick)'s runs with the coarse tuning grid,
    /// a smoke run of a few seconds (its loops may miss specs the full grid meets).
    pub fn smoke() -> Self {
        StudyConfig {
            tuning: flexjoint_runtime::tune::Grid::COARSE,
            ..Self::quick()
        }
    }

    /// The crossover ceiling of every tuned loop: a tenth of the sampling frequency.
    pub fn max_crossover(&self) -> f64 {
        0.1 * 2.0 * std::f64::consts::PI / self.period
    }

    pub fn lti_duration_of(&self, out: Output) -> f64 {
        self.lti_duration[crate::output_index(out)]
    }

    /// The unit step (the first target).
    pub fn unit_step(&self) -> f64 {
        self.targets.first().copied().unwrap_or(1.0)
    }
}
