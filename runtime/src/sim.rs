//! Closed-loop simulation: a discrete controller sampled at a fixed rate (zero-order
//! hold) on a continuous plant; logs and CSV export.

pub use crate::failure::{ControlError, Failure, MAX_STEPS, SimError};
use crate::integrate::{Tolerance, dopri45, rk4_step};
use crate::plant::{Plant, State};
use flexjoint_generated::RigidDynamics;
use std::io;

/// A discrete-time controller: the plant input u (the plant's `Input`) at sample time t.
pub trait Controller<const N: usize> {
    fn control(&mut self, t: f64, x: &State<N>) -> Result<[f64; N], ControlError>;
}

impl<const N: usize, F: FnMut(f64, &State<N>) -> Result<[f64; N], ControlError>> Controller<N> for F {
    fn control(&mut self, t: f64, x: &State<N>) -> Result<[f64; N], ControlError> {
        self(t, x)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// `substeps` RK4 steps per control period.
    Rk4 { substeps: usize },
    /// Adaptive Dormand–Prince 5(4) between samples.
    Dopri45(Tolerance),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    pub t_end: f64,
    /// Control period (1 ms = 1 kHz).
    pub period: f64,
    pub integrator: Integrator,
    /// Stop with an error when any state entry exceeds this magnitude.
    pub bound: f64,
    /// Log every k-th sample.
    pub log_every: usize,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            t_end: 1.0,
            period: 1e-3,
            integrator: Integrator::Rk4 { substeps: 4 },
            bound: 1e6,
            log_every: 1,
        }
    }
}

/// Time histories of a run: state and the link-side torque applied.
#[derive(Debug, Clone, Default)]
pub struct Log<const N: usize> {
    pub t: Vec<f64>,
    pub x: Vec<State<N>>,
    pub tau: Vec<[f64; N]>,
}

/// Receives every logged sample of a run, in time order.
pub trait Recorder<const N: usize> {
    type Error;
    fn record(&mut self, t: f64, x: &State<N>, tau: &[f64; N]) -> Result<(), Self::Error>;
}

impl<const N: usize> Recorder<N> for Log<N> {
    type Error = std::convert::Infallible;
    fn record(&mut self, t: f64, x: &State<N>, tau: &[f64; N]) -> Result<(), Self::Error> {
        self.t.push(t);
        self.x.push(*x);
        self.tau.push(*tau);
        Ok(())
    }
}

/// Streams samples as CSV: `t`, then q, q̇, θ, θ̇, τ per joint (1-based), under the
/// caller's column names (`flexjoint simulate` adds their units); memory stays constant
/// however long the run.
pub struct CsvRecorder<W: io::Write> {
    out: crate::csv::Writer<W>,
    pub rows: usize,
}

impl<W: io::Write> CsvRecorder<W> {
    /// Writes the header, `1 + 5 N` names in the order of [`log_columns`].
    pub fn new(out: W, header: &[&str]) -> io::Result<Self> {
        Ok(CsvRecorder {
            out: crate::csv::Writer::new(out, header)?,
            rows: 0,
        })
    }

    pub fn into_inner(self) -> io::Result<W> {
        self.out.into_inner()
    }
}

impl<W: io::Write, const N: usize> Recorder<N> for CsvRecorder<W> {
    type Error = io::Error;
    fn record(&mut self, t: f64, x: &State<N>, tau: &[f64; N]) -> io::Result<()> {
        let values = std::iter::once(t).chain([&x.q, &x.qd, &x.theta, &x.thetad, tau].into_iter().flatten().copied());
        self.out.row(values.map(crate::csv::Cell::Num))?;
        self.rows += 1;
        Ok(())
    }
}

/// The log's columns without units: `t`, then `q1…qN`, `qd1…`, `theta1…`, `thetad1…`,
/// `tau1…`, the order every recorder writes.
pub fn log_columns(n: usize) -> Vec<String> {
    let mut names = vec!["t".to_string()];
    for name in ["q", "qd", "theta", "thetad", "tau"] {
        names.extend((1..=n).map(|i| format!("{name}{i}")));
    }
    names
}

/// A controller whose link-side torques are clamped to ±`limit` (k_r times the drive's motor
/// torque limit), as a drive does; `clamped` counts the periods in which any torque was.
pub struct Limited<C, const N: usize> {
    pub inner: C,
    pub limit: [f64; N],
    pub clamped: usize,
}

impl<C: Controller<N>, const N: usize> Controller<N> for Limited<C, N> {
    fn control(&mut self, t: f64, x: &State<N>) -> Result<[f64; N], ControlError> {
        let mut u = self.inner.control(t, x)?;
        let mut any = false;
        for (u, l) in u.iter_mut().zip(&self.limit) {
            let c = u.clamp(-l, *l);
            any |= c != *u;
            *u = c;
        }
        self.clamped += usize::from(any);
        Ok(u)
    }
}

/// A run that failed: in the simulation, or in the recorder of its samples.
#[derive(Debug)]
pub enum RunError<E> {
    Sim(SimError),
    Record(E),
}

/// Runs the closed loop from x0 over [0, t_end], keeping the log in memory.
pub fn simulate<D: RigidDynamics<N>, const N: usize>(
    plant: &Plant<D, N>,
    x0: State<N>,
    controller: &mut impl Controller<N>,
    cfg: &SimConfig,
) -> Result<Log<N>, SimError> {
    let mut log = Log::default();
    match simulate_into(plant, x0, controller, cfg, &mut log) {
        Ok(()) => Ok(log),
        Err(RunError::Sim(e)) => Err(e),
        Err(RunError::Record(never)) => match never {},
    }
}

/// Runs the closed loop from x0 over [0, t_end], handing each logged sample to `rec`.
pub fn simulate_into<D: RigidDynamics<N>, R: Recorder<N>, const N: usize>(
    plant: &Plant<D, N>,
    x0: State<N>,
    controller: &mut impl Controller<N>,
    cfg: &SimConfig,
    rec: &mut R,
) -> Result<(), RunError<R::Error>> {
    let err = |time: f64, failure: Failure| RunError::Sim(SimError { time, failure });
    let (period, t_end) = (cfg.period, cfg.t_end);
    if !(period > 0.0 && period.is_finite() && t_end >= 0.0 && t_end.is_finite()) {
        return Err(err(0.0, Failure::InvalidTiming { period, t_end }));
    }
    let steps = (t_end / period).round();
    if steps > MAX_STEPS {
        return Err(err(0.0, Failure::TooManyPeriods { t_end, period, steps }));
    }
    let steps = steps as usize;
    let mut x = x0;
    let mut h = cfg.period;
    for k in 0..=steps {
        let t = k as f64 * cfg.period;
        if let Some((name, v)) = x.first_non_finite() {
            return Err(err(t, Failure::NonFiniteState { name, value: v }));
        }
        if x.max_abs() > cfg.bound {
            return Err(err(t, Failure::Diverging { bound: cfg.bound }));
        }
        let u = controller.control(t, &x).map_err(|e| err(t, e.into()))?;
        if let Some(index) = u.iter().position(|v| !v.is_finite()) {
            return Err(err(t, Failure::NonFiniteControl { index, value: u[index] }));
        }
        if k % cfg.log_every.max(1) == 0 {
            rec.record(t, &x, &plant.link_torque(&u)).map_err(RunError::Record)?;
        }
        if k == steps {
            break;
        }
        x = match cfg.integrator {
            Integrator::Rk4 { substeps } => {
                let n = substeps.max(1);
                let hs = cfg.period / n as f64;
                // A disturbance steps at a sample time: held over the period, like u.
                let mut f = |s: &State<N>| plant.derivative_at(t, s, &u);
                let mut y = x;
                for _ in 0..n {
                    y = rk4_step(&mut f, &y, hs).map_err(|e| err(t, Failure::plant(e, &x)))?;
                }
                y
            }
            Integrator::Dopri45(tol) => {
                let mut f = |tt: f64, s: &State<N>| plant.derivative_at(tt, s, &u).map_err(|e| Failure::plant(e, &x));
                dopri45(&mut f, &x, t, t + cfg.period, &mut h, &tol)
                    .map_err(RunError::Sim)?
                    .0
            }
        };
    }
    Ok(())
}
