//! Closed-loop simulation: a discrete controller sampled at a fixed rate (zero-order
//! hold) on a continuous plant; logs and CSV export.

use crate::dynamics::Dynamics;
use crate::integrate::{IntegrationError, Tolerance, dopri45, rk4_step};
use crate::plant::{Plant, PlantError, State};
use std::io;

/// A discrete-time controller: the plant input u (the plant's `Input`) at sample time t.
pub trait Controller<const N: usize> {
    fn control(&mut self, t: f64, x: &State<N>) -> Result<[f64; N], String>;
}

impl<const N: usize, F: FnMut(f64, &State<N>) -> Result<[f64; N], String>> Controller<N> for F {
    fn control(&mut self, t: f64, x: &State<N>) -> Result<[f64; N], String> {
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

/// Streams samples as CSV, header `t,q1..,qd1..,theta1..,thetad1..,tau1..` (1-based joints):
/// memory stays constant however long the run.
pub struct CsvRecorder<W: io::Write> {
    out: W,
    pub rows: usize,
}

impl<W: io::Write> CsvRecorder<W> {
    /// Writes the header.
    pub fn new<const N: usize>(mut out: W) -> io::Result<Self> {
        write!(out, "t")?;
        for name in ["q", "qd", "theta", "thetad", "tau"] {
            for i in 1..=N {
                write!(out, ",{name}{i}")?;
            }
        }
        writeln!(out)?;
        Ok(CsvRecorder { out, rows: 0 })
    }

    pub fn into_inner(self) -> W {
        self.out
    }
}

impl<W: io::Write, const N: usize> Recorder<N> for CsvRecorder<W> {
    type Error = io::Error;
    fn record(&mut self, t: f64, x: &State<N>, tau: &[f64; N]) -> io::Result<()> {
        write!(self.out, "{t}")?;
        for v in [&x.q, &x.qd, &x.theta, &x.thetad, tau] {
            for e in v {
                write!(self.out, ",{e}")?;
            }
        }
        self.rows += 1;
        writeln!(self.out)
    }
}

impl<const N: usize> Log<N> {
    /// The log as CSV text (the format of [`CsvRecorder`]).
    pub fn to_csv(&self) -> String {
        let mut rec = match CsvRecorder::new::<N>(Vec::new()) {
            Ok(r) => r,
            Err(_) => return String::new(), // writing to a Vec cannot fail
        };
        for ((t, x), tau) in self.t.iter().zip(&self.x).zip(&self.tau) {
            let _ = rec.record(*t, x, tau);
        }
        String::from_utf8(rec.into_inner()).unwrap_or_default()
    }
}

/// The most control periods one run may take (t_end / period): 1e8, a day at 1 kHz.
pub const MAX_STEPS: f64 = 1e8;

/// A run that failed: in the simulation, or in the recorder of its samples.
#[derive(Debug)]
pub enum RunError<E> {
    Sim(SimError),
    Record(E),
}

/// A failed run, located in time.
pub type SimError = IntegrationError;

fn plant_msg(e: PlantError) -> String {
    match e {
        PlantError::MassMatrixNotPositiveDefinite => "M(q) is not positive definite".to_string(),
    }
}

/// Runs the closed loop from x0 over [0, t_end], keeping the log in memory.
pub fn simulate<D: Dynamics<N>, const N: usize>(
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
pub fn simulate_into<D: Dynamics<N>, R: Recorder<N>, const N: usize>(
    plant: &Plant<D, N>,
    x0: State<N>,
    controller: &mut impl Controller<N>,
    cfg: &SimConfig,
    rec: &mut R,
) -> Result<(), RunError<R::Error>> {
    let err = |t: f64, message: String| RunError::Sim(SimError { time: t, message });
    if !(cfg.period > 0.0 && cfg.period.is_finite() && cfg.t_end >= 0.0 && cfg.t_end.is_finite()) {
        return Err(err(
            0.0,
            format!("invalid timing: period {} s, t_end {} s", cfg.period, cfg.t_end),
        ));
    }
    let steps = (cfg.t_end / cfg.period).round();
    if steps > MAX_STEPS {
        return Err(err(
            0.0,
            format!(
                "t_end {} s at a period of {} s is {steps:e} control periods; at most {MAX_STEPS:e} per run",
                cfg.t_end, cfg.period
            ),
        ));
    }
    let steps = steps as usize;
    let mut x = x0;
    let mut h = cfg.period;
    for k in 0..=steps {
        let t = k as f64 * cfg.period;
        if let Some((name, v)) = x.first_non_finite() {
            return Err(err(t, format!("{name} is not finite ({v})")));
        }
        if x.max_abs() > cfg.bound {
            return Err(err(t, format!("the state left the bound {} (diverging)", cfg.bound)));
        }
        let u = controller.control(t, &x).map_err(|m| err(t, m))?;
        if let Some(i) = u.iter().position(|v| !v.is_finite()) {
            return Err(err(
                t,
                format!("the controller's output u[{}] is not finite ({})", i + 1, u[i]),
            ));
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
                let mut f = |s: &State<N>| plant.derivative(s, &u);
                let mut y = x;
                for _ in 0..n {
                    y = rk4_step(&mut f, &y, hs).map_err(|e| {
                        err(
                            t,
                            format!(
                                "{} (inside the period from this sample: q = {:?}, largest state entry {:.3e})",
                                plant_msg(e),
                                x.q,
                                x.max_abs()
                            ),
                        )
                    })?;
                }
                y
            }
            Integrator::Dopri45(tol) => {
                let mut f = |_t: f64, s: &State<N>| plant.derivative(s, &u).map_err(plant_msg);
                dopri45(&mut f, &x, t, t + cfg.period, &mut h, &tol)
                    .map_err(RunError::Sim)?
                    .0
            }
        };
    }
    Ok(())
}
