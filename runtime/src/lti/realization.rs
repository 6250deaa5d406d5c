//! Time-domain realization of a rational function.

use super::{POLY_CAP, Rational};

/// A SISO realization in controllable canonical form, frequency-scaled for conditioning,
/// fixed capacity, whose state is kept when its coefficients change (LPV).
///
/// With the monic denominator s^n + a₁ s^{n−1} + … + a_n and scale w (≈ the largest pole
/// magnitude), the states are z_k = x_k / w^k of the canonical chain x_{k}' = x_{k+1}:
/// z_k' = w z_{k+1}, z_{n−1}' = (u − Σ a_{n−k} w^k z_k) / w^{n−1}; every entry of A is O(w)
/// instead of spanning the coefficients' many orders of magnitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Siso {
    order: usize,
    /// Monic denominator coefficients a₁…a_n.
    a: [f64; POLY_CAP],
    /// Strictly proper numerator c₁ s^{n−1} + … + c_n.
    c: [f64; POLY_CAP],
    d: f64,
    w: f64,
    /// Scaled state z.
    pub x: [f64; POLY_CAP],
    /// Derived from the coefficients when they are set (so a step recomputes no power):
    /// a_{n−k} / w^{n−1−k} (the last row of A), w^{n−1}, c_{n−k} w^k, and the Fujiwara
    /// bound 2 max_k |a_k|^{1/k} on the pole magnitudes that sizes the RK4 substeps.
    a_z: [f64; POLY_CAP],
    w_last: f64,
    c_z: [f64; POLY_CAP],
    rho: f64,
    /// The step map x ↦ Φ x + Γ u of `advance(·, zoh_h)`, built once the coefficients have
    /// stayed the same over a step of that h (NaN: none); orders up to [`ZOH_CAP`].
    zoh_h: f64,
    phi: [[f64; ZOH_CAP]; ZOH_CAP],
    gamma: [f64; ZOH_CAP],
    /// No coefficient changed since the last step, which was of `last_h`.
    settled: bool,
    last_h: f64,
}

/// Largest order whose step map is cached (larger realizations always run RK4 substeps).
pub const ZOH_CAP: usize = 8;

/// max_k |a_k|^{1/k} of the monic denominator's a₁…a_n: the realization's frequency scale,
/// and half the Fujiwara bound on its pole magnitudes.
fn pole_bound(a: &[f64]) -> f64 {
    a.iter()
        .enumerate()
        .fold(0.0f64, |m, (k, v)| m.max(v.abs().powf(1.0 / (k + 1) as f64)))
}

/// A realization's state, of its own order: RK4 works on the first `n` entries only.
#[derive(Debug, Clone, Copy)]
struct Chain {
    n: usize,
    z: [f64; POLY_CAP],
}

impl crate::integrate::Vector for Chain {
    fn axpy(&self, h: f64, d: &Self) -> Self {
        let mut out = *self;
        for (o, dk) in out.z.iter_mut().zip(&d.z).take(self.n) {
            *o += h * dk;
        }
        out
    }
}

impl Siso {
    pub fn new(r: &Rational) -> Self {
        Self::with_denominator(&r.num, &r.den)
    }

    /// The realization of `num / den` as given, without cancelling common factors (so that
    /// realizations over the same denominator share A and B).
    pub fn with_denominator(num: &super::Poly, den: &super::Poly) -> Self {
        let mut s = Siso {
            order: 0,
            a: [0.0; POLY_CAP],
            c: [0.0; POLY_CAP],
            d: 0.0,
            w: 1.0,
            x: [0.0; POLY_CAP],
            a_z: [0.0; POLY_CAP],
            w_last: 1.0,
            c_z: [0.0; POLY_CAP],
            rho: 0.0,
            zoh_h: f64::NAN,
            phi: [[0.0; ZOH_CAP]; ZOH_CAP],
            gamma: [0.0; ZOH_CAP],
            settled: false,
            last_h: f64::NAN,
        };
        s.set_parts(num.coeffs(), den.coeffs());
        s
    }

    /// New coefficients, same state (the order and the scale stay as first set).
    pub fn set(&mut self, r: &Rational) {
        self.set_parts(r.num.coeffs(), r.den.coeffs());
    }

    fn set_parts(&mut self, num: &[f64], den: &[f64]) {
        let lead = den[0];
        let n = den.len() - 1;
        let mut b = [0.0; POLY_CAP];
        b[n + 1 - num.len()..n + 1].copy_from_slice(num);
        let d = b[0] / lead;
        let (old_a, old_c, old_d) = (self.a, self.c, self.d);
        for k in 0..n {
            self.a[k] = den[k + 1] / lead;
            self.c[k] = b[k + 1] / lead - d * self.a[k];
        }
        self.d = d;
        if n != self.order {
            self.x = [0.0; POLY_CAP];
            self.order = n;
            let w = pole_bound(&self.a[..n]);
            self.w = if w.is_finite() && w > 0.0 { w } else { 1.0 };
        } else if (old_a, old_c, old_d) == (self.a, self.c, self.d) {
            return;
        }
        let w = self.w;
        for k in 0..n {
            self.a_z[k] = self.a[n - 1 - k] / w.powi((n - 1 - k) as i32);
            self.c_z[k] = self.c[n - 1 - k] * w.powi(k as i32);
        }
        self.w_last = w.powi(n as i32 - 1);
        self.rho = 2.0 * pole_bound(&self.a[..n]);
        self.zoh_h = f64::NAN;
        self.settled = false;
    }

    pub fn order(&self) -> usize {
        self.order
    }

    /// ż for input u.
    fn deriv(&self, z: &Chain, u: f64) -> Chain {
        let n = self.order;
        let w = self.w;
        let mut dz = Chain { n, z: [0.0; POLY_CAP] };
        if n == 0 {
            return dz;
        }
        for k in 0..n - 1 {
            dz.z[k] = w * z.z[k + 1];
        }
        // x_{n-1}' = u − Σ_k a_{n−k} x_k, x_k = w^k z_k; z_{n−1}' = x_{n−1}' / w^{n−1}.
        let mut acc = u / self.w_last;
        for (ak, zk) in self.a_z.iter().zip(&z.z).take(n) {
            acc -= ak * zk;
        }
        dz.z[n - 1] = acc;
        dz
    }

    /// y = C x + D u = Σ c_{n−k} w^k z_k + D u.
    pub fn output(&self, u: f64) -> f64 {
        let mut y = self.d * u;
        for (ck, xk) in self.c_z.iter().zip(&self.x).take(self.order) {
            y += ck * xk;
        }
        y
    }

    /// Direct feedthrough D.
    pub fn feedthrough(&self) -> f64 {
        self.d
    }

    /// y without the feedthrough part.
    pub fn state_output(&self) -> f64 {
        self.output(0.0)
    }

    /// Advances the state by h with u held, by RK4 substeps short enough for its poles.
    /// Once the coefficients have stayed the same for a step of the same h, the substeps'
    /// linear map x ↦ Φ x + Γ u is built (the zero-order-hold update of this discretization)
    /// and each later step with that h is one matrix-vector product (a caller varying h, or
    /// the coefficients every step, keeps the substeps and never pays for a map).
    pub fn advance(&mut self, u: f64, h: f64) {
        let n = self.order;
        if n == 0 {
            return;
        }
        if n <= ZOH_CAP && self.zoh_h != h && self.settled && self.last_h == h {
            self.build_zoh(h);
        }
        if n <= ZOH_CAP && self.zoh_h == h {
            let x = self.x;
            for (xi, (row, g)) in self.x.iter_mut().zip(self.phi.iter().zip(&self.gamma)).take(n) {
                *xi = row.iter().zip(&x).take(n).fold(g * u, |acc, (p, xk)| acc + p * xk);
            }
            return;
        }
        self.x = self.substeps(self.x, u, h);
        self.settled = true;
        self.last_h = h;
    }

    /// The RK4 substeps over h from state `x` with u held.
    fn substeps(&self, x: [f64; POLY_CAP], u: f64, h: f64) -> [f64; POLY_CAP] {
        let steps = ((h * self.rho / 1.5).ceil() as usize).clamp(1, 100_000);
        let hs = h / steps as f64;
        let mut z = Chain { n: self.order, z: x };
        for _ in 0..steps {
            let mut f = |z: &Chain| Ok::<_, std::convert::Infallible>(self.deriv(z, u));
            match crate::integrate::rk4_step(&mut f, &z, hs) {
                Ok(next) => z = next,
                Err(never) => match never {},
            }
        }
        z.z
    }

    /// Φ and Γ of the substeps over h: the map applied to the unit states and to u = 1.
    fn build_zoh(&mut self, h: f64) {
        let n = self.order;
        for j in 0..n {
            let mut e = [0.0; POLY_CAP];
            e[j] = 1.0;
            let col = self.substeps(e, 0.0, h);
            for (row, v) in self.phi.iter_mut().zip(col).take(n) {
                row[j] = v;
            }
        }
        let g = self.substeps([0.0; POLY_CAP], 1.0, h);
        self.gamma[..n].copy_from_slice(&g[..n]);
        self.zoh_h = h;
    }

    /// The (scaled) realization (A, B, C, D) as dense matrices, for analysis.
    pub fn matrices(
        &self,
    ) -> (
        nalgebra::DMatrix<f64>,
        nalgebra::DVector<f64>,
        nalgebra::RowDVector<f64>,
        f64,
    ) {
        let n = self.order;
        let w = self.w;
        let mut a = nalgebra::DMatrix::zeros(n, n);
        for k in 0..n.saturating_sub(1) {
            a[(k, k + 1)] = w;
        }
        for k in 0..n {
            a[(n - 1, k)] = -self.a[n - 1 - k] / w.powi((n - 1 - k) as i32);
        }
        let mut b = nalgebra::DVector::zeros(n);
        if n > 0 {
            b[n - 1] = 1.0 / w.powi(n as i32 - 1);
        }
        let c = nalgebra::RowDVector::from_fn(n, |_, k| self.c[n - 1 - k] * w.powi(k as i32));
        (a, b, c, self.d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::Poly;

    /// (s + 3)(s + 40) / ((s + 1)(s² + 60 s + 2500)(s + 300)): poles spread over 300×.
    fn plant() -> Rational {
        let num = Poly::new(&[1.0, 43.0, 120.0]);
        let den = Poly::new(&[1.0, 1.0])
            .mul(&Poly::new(&[1.0, 60.0, 2500.0]))
            .mul(&Poly::new(&[1.0, 300.0]));
        Rational::new(num, den)
    }

    #[test]
    fn the_cached_step_map_is_the_substeps_map() {
        let r = plant();
        let mut cached = Siso::new(&r);
        let mut direct = cached;
        let h = 1e-3;
        for k in 0..200 {
            let u = (k as f64 * 0.05).sin();
            cached.advance(u, h);
            direct.x = direct.substeps(direct.x, u, h);
            for (a, b) in cached.x.iter().zip(&direct.x) {
                assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-6), "step {k}: {a} vs {b}");
            }
        }
        assert_eq!(cached.zoh_h, h, "the map is built once the coefficients settle");
        // New coefficients drop the map; the next step runs the substeps again.
        let mut other = r;
        other.num = Poly::new(&[2.0, 43.0, 120.0]);
        cached.set(&other);
        assert!(cached.zoh_h.is_nan());
        let before = cached.x;
        cached.advance(1.0, h);
        assert_eq!(cached.x, cached.substeps(before, 1.0, h));
        // A caller alternating the step never pays for a map.
        let mut varying = Siso::new(&r);
        for k in 0..10 {
            varying.advance(1.0, if k % 2 == 0 { h } else { 2.0 * h });
            assert!(varying.zoh_h.is_nan());
        }
    }
}
