//! Polynomials in s with fixed capacity (no heap).

use super::C64;
use nalgebra::DMatrix;

/// Largest polynomial degree + 1 the closed forms need (den of degree 7 for a pair, plus s factors).
pub const POLY_CAP: usize = 16;

/// A polynomial in s, descending powers, fixed capacity (no heap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly {
    c: [f64; POLY_CAP],
    len: usize,
}

impl Poly {
    /// From descending coefficients; leading zeros are dropped.
    pub fn new(coeffs: &[f64]) -> Self {
        let first = coeffs
            .iter()
            .position(|x| *x != 0.0)
            .unwrap_or(coeffs.len().saturating_sub(1));
        let tail = &coeffs[first.min(coeffs.len())..];
        assert!(
            tail.len() <= POLY_CAP,
            "polynomial of degree {} exceeds the capacity",
            tail.len()
        );
        let mut c = [0.0; POLY_CAP];
        c[..tail.len()].copy_from_slice(tail);
        Poly {
            c,
            len: tail.len().max(1),
        }
    }

    pub fn coeffs(&self) -> &[f64] {
        &self.c[..self.len]
    }

    pub fn degree(&self) -> usize {
        self.len - 1
    }

    pub fn is_zero(&self) -> bool {
        self.coeffs().iter().all(|x| *x == 0.0)
    }

    pub fn eval(&self, s: C64) -> C64 {
        self.coeffs().iter().fold(C64::new(0.0, 0.0), |acc, c| acc * s + c)
    }

    /// p(s) as `(m, k)` with p(s) = m·sᵏ and m of moderate size, so that no power of s
    /// under- or overflows: for |s| ≤ 1, k is the order of p's zero at 0 and m = p(s)/sᵏ by
    /// Horner; for |s| > 1, k is the degree and m = Σ cᵢ (1/s)ⁱ.
    pub fn eval_scaled(&self, s: C64) -> (C64, i32) {
        let c = self.coeffs();
        let zero = C64::new(0.0, 0.0);
        if s.norm() <= 1.0 {
            let low = c.iter().rposition(|x| *x != 0.0).unwrap_or(0);
            let m = c[..=low].iter().fold(zero, |acc, x| acc * s + x);
            (m, (c.len() - 1 - low) as i32)
        } else {
            let r = s.norm();
            let z = C64::new(s.re / r / r, -s.im / r / r);
            let m = c.iter().rev().fold(zero, |acc, x| acc * z + x);
            (m, (c.len() - 1) as i32)
        }
    }

    pub fn mul(&self, o: &Poly) -> Poly {
        let mut c = [0.0; POLY_CAP];
        for (i, a) in self.coeffs().iter().enumerate() {
            for (j, b) in o.coeffs().iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly::new(&c[..self.len + o.len - 1])
    }

    pub fn add(&self, o: &Poly) -> Poly {
        let n = self.len.max(o.len);
        let mut c = [0.0; POLY_CAP];
        for (k, a) in self.coeffs().iter().enumerate() {
            c[n - self.len + k] += a;
        }
        for (k, b) in o.coeffs().iter().enumerate() {
            c[n - o.len + k] += b;
        }
        Poly::new(&c[..n])
    }

    pub fn scale(&self, k: f64) -> Poly {
        let mut p = *self;
        p.c.iter_mut().for_each(|x| *x *= k);
        p
    }

    /// Multiplied by s.
    pub fn times_s(&self) -> Poly {
        let mut c = [0.0; POLY_CAP];
        c[..self.len].copy_from_slice(self.coeffs());
        Poly::new(&c[..self.len + 1])
    }

    /// Quotient and remainder of self / d (long division; d must not be zero).
    pub fn div_rem(&self, d: &Poly) -> (Poly, Poly) {
        let (a, b) = (self.coeffs(), d.coeffs());
        if b.len() > a.len() || d.is_zero() {
            return (Poly::new(&[0.0]), *self);
        }
        let mut r = [0.0; POLY_CAP];
        r[..a.len()].copy_from_slice(a);
        let nq = a.len() - b.len() + 1;
        let mut q = [0.0; POLY_CAP];
        for k in 0..nq {
            let f = r[k] / b[0];
            q[k] = f;
            for (j, bj) in b.iter().enumerate() {
                r[k + j] -= f * bj;
            }
            r[k] = 0.0;
        }
        (Poly::new(&q[..nq]), Poly::new(&r[nq..a.len()]))
    }

    /// Roots (eigenvalues of the companion matrix).
    pub fn roots(&self) -> Vec<C64> {
        let c = self.coeffs();
        let d = self.degree();
        if d == 0 {
            return Vec::new();
        }
        let mut comp = DMatrix::<f64>::zeros(d, d);
        for j in 0..d {
            comp[(0, j)] = -c[j + 1] / c[0];
        }
        for i in 1..d {
            comp[(i, i - 1)] = 1.0;
        }
        comp.complex_eigenvalues().iter().copied().collect()
    }
}
