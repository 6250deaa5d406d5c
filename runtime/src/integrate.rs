//! Integrators: fixed-step RK4 for control loops, adaptive Dormand–Prince 5(4) for accuracy.

use crate::failure::{Failure, SimError};
use crate::plant::State;

/// What RK4 steps: a state of a vector space over f64 (the plant state, a realization's, an
/// n-axis decoupler's).
pub trait Vector: Clone {
    /// self + h·d.
    fn axpy(&self, h: f64, d: &Self) -> Self;
}

impl<const N: usize> Vector for State<N> {
    fn axpy(&self, h: f64, d: &Self) -> Self {
        State::axpy(self, h, d)
    }
}

impl<const M: usize> Vector for [f64; M] {
    fn axpy(&self, h: f64, d: &Self) -> Self {
        std::array::from_fn(|i| self[i] + h * d[i])
    }
}

impl Vector for nalgebra::DVector<f64> {
    fn axpy(&self, h: f64, d: &Self) -> Self {
        self + d * h
    }
}

/// One classical Runge–Kutta step of size h: the one RK4 of flexjoint.
pub fn rk4_step<S: Vector, E>(f: &mut impl FnMut(&S) -> Result<S, E>, x: &S, h: f64) -> Result<S, E> {
    let k1 = f(x)?;
    let k2 = f(&x.axpy(h / 2.0, &k1))?;
    let k3 = f(&x.axpy(h / 2.0, &k2))?;
    let k4 = f(&x.axpy(h, &k3))?;
    Ok(x.axpy(h / 6.0, &k1)
        .axpy(h / 3.0, &k2)
        .axpy(h / 3.0, &k3)
        .axpy(h / 6.0, &k4))
}

/// Tolerances of the adaptive integrator: per entry, error ≤ atol + rtol·|x|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
    pub max_steps: usize,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            rtol: 1e-9,
            atol: 1e-12,
            max_steps: 1_000_000,
        }
    }
}

/// Statistics of an adaptive integration.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stats {
    pub accepted: usize,
    pub rejected: usize,
}

// Dormand–Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights (= last row of A: first same as last).
const B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
/// 4th-order weights.
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// Integrates ẋ = f(t, x) from t0 to t1 with error control; `h` is the step to try first
/// and on return the step to try next.
pub fn dopri45<const N: usize>(
    f: &mut impl FnMut(f64, &State<N>) -> Result<State<N>, Failure>,
    x0: &State<N>,
    t0: f64,
    t1: f64,
    h: &mut f64,
    tol: &Tolerance,
) -> Result<(State<N>, Stats), SimError> {
    let err_at = |time: f64, failure: Failure| SimError { time, failure };
    let mut x = *x0;
    let mut t = t0;
    let mut stats = Stats::default();
    if t1 <= t0 {
        return Ok((x, stats));
    }
    let mut k = [State::zeros(); 7];
    k[0] = f(t, &x).map_err(|m| err_at(t, m))?;
    while t < t1 {
        if stats.accepted + stats.rejected >= tol.max_steps {
            return Err(err_at(
                t,
                Failure::TooManySteps {
                    max_steps: tol.max_steps,
                },
            ));
        }
        let step = h.min(t1 - t);
        for s in 1..7 {
            let xs = weighted(&x, step, &A[s][..s], &k);
            k[s] = f(t + C[s] * step, &xs).map_err(|m| err_at(t, m))?;
        }
        let x5 = weighted(&x, step, &B5, &k);
        let mut be = [0.0; 7];
        for j in 0..7 {
            be[j] = B5[j] - B4[j];
        }
        let e = weighted(&State::zeros(), step, &be, &k);
        let norm = error_norm(&x, &x5, &e, tol);
        if !norm.is_finite() {
            if step < 1e-14 * t.abs().max(1.0) {
                return Err(err_at(t, Failure::NonFiniteStep));
            }
            *h = step / 10.0;
            stats.rejected += 1;
            continue;
        }
        if norm <= 1.0 {
            t += step;
            x = x5;
            k[0] = k[6];
            stats.accepted += 1;
            if let Some((name, v)) = x.first_non_finite() {
                return Err(err_at(t, Failure::NonFiniteState { name, value: v }));
            }
        } else {
            stats.rejected += 1;
        }
        let factor = if norm == 0.0 {
            5.0
        } else {
            (0.9 * norm.powf(-0.2)).clamp(0.2, 5.0)
        };
        *h = step * factor;
        if *h < 1e-14 * t.abs().max(1.0) {
            return Err(err_at(t, Failure::StepUnderflow { step: *h }));
        }
    }
    Ok((x, stats))
}

/// x + h Σ wⱼ kⱼ (no allocation).
fn weighted<const N: usize>(x: &State<N>, h: f64, w: &[f64], k: &[State<N>; 7]) -> State<N> {
    w.iter()
        .zip(k)
        .fold(*x, |acc, (wj, kj)| if *wj == 0.0 { acc } else { acc.axpy(h * wj, kj) })
}

fn error_norm<const N: usize>(x: &State<N>, x5: &State<N>, e: &State<N>, tol: &Tolerance) -> f64 {
    let parts = |s: &State<N>| [s.q, s.qd, s.theta, s.thetad];
    let (a, b, c) = (parts(x), parts(x5), parts(e));
    let mut sum = 0.0;
    for p in 0..4 {
        for i in 0..N {
            let sc = tol.atol + tol.rtol * a[p][i].abs().max(b[p][i].abs());
            sum += (c[p][i] / sc).powi(2);
        }
    }
    (sum / (4 * N) as f64).sqrt()
}
