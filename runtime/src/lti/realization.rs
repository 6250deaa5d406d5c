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
        for k in 0..n {
            self.a[k] = den[k + 1] / lead;
            self.c[k] = b[k + 1] / lead - d * self.a[k];
        }
        self.d = d;
        if n != self.order {
            self.x = [0.0; POLY_CAP];
            self.order = n;
            let w = self.a[..n]
                .iter()
                .enumerate()
                .fold(0.0f64, |m, (k, v)| m.max(v.abs().powf(1.0 / (k + 1) as f64)));
            self.w = if w.is_finite() && w > 0.0 { w } else { 1.0 };
        }
    }

    pub fn order(&self) -> usize {
        self.order
    }

    /// ż for input u.
    fn deriv(&self, z: &[f64; POLY_CAP], u: f64) -> [f64; POLY_CAP] {
        let n = self.order;
        let w = self.w;
        let mut dz = [0.0; POLY_CAP];
        if n == 0 {
            return dz;
        }
        for k in 0..n - 1 {
            dz[k] = w * z[k + 1];
        }
        // x_{n-1}' = u − Σ_k a_{n−k} x_k, x_k = w^k z_k; z_{n−1}' = x_{n−1}' / w^{n−1}.
        let mut acc = u / w.powi(n as i32 - 1);
        for (k, zk) in z.iter().enumerate().take(n) {
            acc -= self.a[n - 1 - k] / w.powi((n - 1 - k) as i32) * zk;
        }
        dz[n - 1] = acc;
        dz
    }

    /// y = C x + D u = Σ c_{n−k} w^k z_k + D u.
    pub fn output(&self, u: f64) -> f64 {
        let n = self.order;
        let mut y = self.d * u;
        for k in 0..n {
            y += self.c[n - 1 - k] * self.w.powi(k as i32) * self.x[k];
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
    pub fn advance(&mut self, u: f64, h: f64) {
        let n = self.order;
        if n == 0 {
            return;
        }
        // Fujiwara bound on the pole magnitudes: 2 max_k |a_k|^(1/k).
        let rho = 2.0
            * self.a[..n]
                .iter()
                .enumerate()
                .fold(0.0f64, |m, (k, v)| m.max(v.abs().powf(1.0 / (k + 1) as f64)));
        let steps = ((h * rho / 1.5).ceil() as usize).clamp(1, 100_000);
        let hs = h / steps as f64;
        for _ in 0..steps {
            let mut f = |z: &[f64; POLY_CAP]| Ok::<_, std::convert::Infallible>(self.deriv(z, u));
            match crate::integrate::rk4_step(&mut f, &self.x, hs) {
                Ok(x) => self.x = x,
                Err(never) => match never {},
            }
        }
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
