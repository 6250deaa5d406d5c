//! Smooth references with derivatives up to the 4th order.

/// A reference: `eval(t)[k]` is the k-th time derivative (k = 0…4).
pub trait Reference<const N: usize> {
    fn eval(&self, t: f64) -> [[f64; N]; 5];
}

/// A reference's positions alone: its derivatives read as zero. What a controller gets when
/// it is given the reference signal r(t) and nothing of the plan behind it (as a PID is).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionOnly<R>(pub R);

impl<R: Reference<N>, const N: usize> Reference<N> for PositionOnly<R> {
    fn eval(&self, t: f64) -> [[f64; N]; 5] {
        let mut out = [[0.0; N]; 5];
        out[0] = self.0.eval(t)[0];
        out
    }
}

/// Rest-to-rest move from `from` to `to` over [t0, t0 + duration] with the 7th-order
/// polynomial s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷ (zero velocity, acceleration and jerk at both ends).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointToPoint<const N: usize> {
    pub from: [f64; N],
    pub to: [f64; N],
    pub t0: f64,
    pub duration: f64,
}

impl<const N: usize> PointToPoint<N> {
    /// s and its first four derivatives with respect to τ.
    fn profile(tau: f64) -> [f64; 5] {
        if tau <= 0.0 {
            return [0.0; 5];
        }
        if tau >= 1.0 {
            return [1.0, 0.0, 0.0, 0.0, 0.0];
        }
        let t = tau;
        [
            t.powi(4) * (35.0 - 84.0 * t + 70.0 * t * t - 20.0 * t.powi(3)),
            t.powi(3) * (140.0 - 420.0 * t + 420.0 * t * t - 140.0 * t.powi(3)),
            t * t * (420.0 - 1680.0 * t + 2100.0 * t * t - 840.0 * t.powi(3)),
            t * (840.0 - 5040.0 * t + 8400.0 * t * t - 4200.0 * t.powi(3)),
            840.0 - 10080.0 * t + 25200.0 * t * t - 16800.0 * t.powi(3),
        ]
    }
}

impl<const N: usize> Reference<N> for PointToPoint<N> {
    fn eval(&self, t: f64) -> [[f64; N]; 5] {
        let s = Self::profile((t - self.t0) / self.duration);
        std::array::from_fn(|k| {
            let scale = self.duration.powi(-(k as i32));
            std::array::from_fn(|i| {
                let base = if k == 0 { self.from[i] } else { 0.0 };
                base + (self.to[i] - self.from[i]) * s[k] * scale
            })
        })
    }
}

/// offset + Σ amplitude · sin(ω t + φ), per joint.
#[derive(Debug, Clone, PartialEq)]
pub struct SumOfSines<const N: usize> {
    pub offset: [f64; N],
    /// (amplitude per joint, ω, φ).
    pub terms: Vec<([f64; N], f64, f64)>,
}

impl<const N: usize> Reference<N> for SumOfSines<N> {
    fn eval(&self, t: f64) -> [[f64; N]; 5] {
        let mut out = [[0.0; N]; 5];
        out[0] = self.offset;
        for (amp, w, phi) in &self.terms {
            let (s, c) = (w * t + phi).sin_cos();
            let d = [s, w * c, -w * w * s, -w.powi(3) * c, w.powi(4) * s];
            for (k, dk) in d.iter().enumerate() {
                for i in 0..N {
                    out[k][i] += amp[i] * dk;
                }
            }
        }
        out
    }
}

/// A step of each joint to `to` at `t0` (not smooth: for PID and decoupler studies).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step<const N: usize> {
    pub from: [f64; N],
    pub to: [f64; N],
    pub t0: f64,
}

impl<const N: usize> Reference<N> for Step<N> {
    fn eval(&self, t: f64) -> [[f64; N]; 5] {
        let mut out = [[0.0; N]; 5];
        out[0] = if t >= self.t0 { self.to } else { self.from };
        out
    }
}

/// The shape of a [`Profiled`] reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Profile {
    /// r = a from t₀ on.
    Step,
    /// r = a (t − t₀) / duration, then a: a ramp to the target.
    Ramp { duration: f64 },
    /// r = a sin(2π (t − t₀) / period) from t₀ on.
    Sine { period: f64 },
    /// r = a s((t − t₀) / duration): the rest-to-rest 7th-order move of [`PointToPoint`].
    PointToPoint { duration: f64 },
}

/// Per joint a step, ramp or sine of amplitude `to[i]` from `at[i]` on (never for ∞); 0
/// before. Not smooth at t₀: for the PID and decoupler studies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profiled<const N: usize> {
    pub at: [f64; N],
    pub to: [f64; N],
    pub profile: Profile,
}

impl<const N: usize> Profiled<N> {
    /// Steps of `to` at `at`.
    pub fn steps(at: [f64; N], to: [f64; N]) -> Self {
        Profiled {
            at,
            to,
            profile: Profile::Step,
        }
    }

    /// The references at t.
    pub fn value(&self, t: f64) -> [f64; N] {
        self.eval(t)[0]
    }
}

impl<const N: usize> Reference<N> for Profiled<N> {
    fn eval(&self, t: f64) -> [[f64; N]; 5] {
        let mut out = [[0.0; N]; 5];
        for (i, (&a, &at)) in self.to.iter().zip(&self.at).enumerate() {
            let dt = t - at;
            if dt < 0.0 || dt.is_nan() {
                continue;
            }
            match self.profile {
                Profile::Step => out[0][i] = a,
                Profile::Ramp { duration } if dt < duration => {
                    out[0][i] = a * dt / duration;
                    out[1][i] = a / duration;
                }
                Profile::Ramp { .. } => out[0][i] = a,
                Profile::PointToPoint { duration } => {
                    let s = PointToPoint::<1>::profile(dt / duration);
                    for (k, sk) in s.iter().enumerate() {
                        out[k][i] = a * sk * duration.powi(-(k as i32));
                    }
                }
                Profile::Sine { period } => {
                    let w = 2.0 * std::f64::consts::PI / period;
                    let (s, c) = (w * dt).sin_cos();
                    let d = [s, w * c, -w * w * s, -w.powi(3) * c, w.powi(4) * s];
                    for (k, dk) in d.iter().enumerate() {
                        out[k][i] = a * dk;
                    }
                }
            }
        }
        out
    }
}
