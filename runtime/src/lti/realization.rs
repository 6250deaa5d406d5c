//! Time-domain realization of a rational function.

use super::{C64, POLY_CAP, Rational};
use flexjoint_generated::{ProperFraction, TRANSFER_CAPACITY};

/// A SISO realization in controllable canonical form, frequency-scaled for conditioning,
/// fixed capacity, whose state is kept when its coefficients change (LPV).
///
/// With the monic denominator s^n + a₁ s^{n−1} + … + a_n and scale w (≈ the largest pole
/// magnitude), the states are z_k = x_k / w^k of the canonical chain x_{k}' = x_{k+1}:
/// z_k' = w z_{k+1}, z_{n−1}' = (u − Σ a_{n−k} w^k z_k) / w^{n−1}; every entry of A is O(w)
/// instead of spanning the coefficients' many orders of magnitude.
///
/// A step over h with u held is one step of the 3-stage Radau IIA method (docs/decouplers.md,
/// "Time steps"): x ↦ R(hÃ) x̃ on the state augmented with the held input, R the (2, 3) Padé
/// approximant of exp — 5th order, L-stable, so no substeps however fast the poles — applied
/// as its partial fractions: one real and one complex O(n) solve with the companion structure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Siso {
    /// The coefficients, a_k and c_k as [`ProperFraction`] holds them.
    fraction: ProperFraction,
    w: f64,
    /// Scaled state z.
    pub x: [f64; POLY_CAP],
    /// Derived when the coefficients are set: a_{n−k} / w^{n−1−k} (the last row of A) and
    /// c_{n−k} w^k; and, when the order is set, w^{n−1} and 1/w^k, w^k.
    a_z: [f64; POLY_CAP],
    c_z: [f64; POLY_CAP],
    w_last: f64,
    w_pow: [f64; POLY_CAP],
    w_inv_pow: [f64; POLY_CAP],
    /// The last step's constants.
    step: Step,
}

/// 1/ζ for the roots ζ of the denominator 1 − 3z/5 + 3z²/20 − z³/60 of the 3-stage Radau IIA
/// stability function R(z) = (1 + 2z/5 + z²/20)/(1 − 3z/5 + 3z²/20 − z³/60): the real one and
/// the one of the complex pair with a positive imaginary part ([`Siso::advance`] scales them by
/// h; the tests derive them).
const RADAU_INVERSE_ROOTS: (f64, (f64, f64)) = (
    0.274_888_829_595_677_4,
    (0.162_555_585_202_161_35, -0.184_949_324_407_140_82),
);

/// The residues of R(z) = r₁/(1 − z/ζ₁) + 2 Re[r₂/(1 − z/ζ₂)] as [`Siso::advance`] uses
/// them (derived from the roots in the tests).
const RADAU_RESIDUES: (f64, (f64, f64)) = (5.029_777_857_812_415, (-2.014_888_928_906_208, 0.736_507_555_040_796_8));

/// What a step over h needs of h and the scale w alone, for the two solves
/// (I − μÃ) [y; u] = [z; u] of [`Siso::advance`], μ = h/ζ for the real root and for the complex
/// one (Ã = [A B; 0 0], the state augmented with the held input). The chain rows
/// y_k − μw y_{k+1} = z_k give every y_k from one end e in O(n) — y_k = p_k + σ_k e — from
/// e = y_{n−1} with σ_k = (μw)^{n−1−k} where hw is small, from e = y₀ with σ_k = (μw)^{−k}
/// where it is large, so that the powers stay near or below 1 (for both roots: the switch
/// at hw = 3.85 lies between |ζ| = 3.64 and 4.06).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Step {
    h: f64,
    forward: bool,
    mu: (f64, C64),
    muw: (f64, C64),
    nu: (f64, C64),
    sigma1: [f64; POLY_CAP],
    sigma2: [C64; POLY_CAP],
}

impl Step {
    /// No step yet.
    const NONE: Step = Step {
        h: f64::NAN,
        forward: true,
        mu: (0.0, C64::new(0.0, 0.0)),
        muw: (0.0, C64::new(0.0, 0.0)),
        nu: (0.0, C64::new(0.0, 0.0)),
        sigma1: [0.0; POLY_CAP],
        sigma2: [C64::new(0.0, 0.0); POLY_CAP],
    };

    fn new(h: f64, w: f64, n: usize) -> Step {
        let mu = (
            h * RADAU_INVERSE_ROOTS.0,
            C64::new(RADAU_INVERSE_ROOTS.1.0, RADAU_INVERSE_ROOTS.1.1) * h,
        );
        let muw = (mu.0 * w, mu.1 * w);
        let nu = (1.0 / muw.0, C64::new(1.0, 0.0) / muw.1);
        let forward = h * w <= 3.85;
        let mut st = Step {
            h,
            forward,
            mu,
            muw,
            nu,
            ..Step::NONE
        };
        let (mut s1, mut s2) = (1.0, C64::new(1.0, 0.0));
        for m in 0..n {
            let k = if forward { n - 1 - m } else { m };
            st.sigma1[k] = s1;
            st.sigma2[k] = s2;
            if forward {
                (s1, s2) = (s1 * muw.0, s2 * muw.1);
            } else {
                (s1, s2) = (s1 * nu.0, s2 * nu.1);
            }
        }
        st
    }
}

/// max_k |a_k|^{1/k} of the monic denominator's a₁…a_n: the realization's frequency scale,
/// and half the Fujiwara bound on its pole magnitudes.
fn pole_bound(a: &[f64]) -> f64 {
    a.iter()
        .enumerate()
        .fold(0.0f64, |m, (k, v)| m.max(v.abs().powf(1.0 / (k + 1) as f64)))
}

/// The proper fraction num/den (descending coefficients, den's leading one non-zero):
/// D = b₀/den₀ and c_k = b_k/den₀ − D a_k with b the numerator padded to den's length.
/// `None` when num has more coefficients than den (improper) or den exceeds the capacity.
pub fn proper_fraction(num: &[f64], den: &[f64]) -> Option<ProperFraction> {
    let n = den.len().checked_sub(1)?;
    if num.len() > den.len() || n > TRANSFER_CAPACITY {
        return None;
    }
    let lead = den[0];
    let mut b = [0.0; TRANSFER_CAPACITY + 1];
    b[n + 1 - num.len()..n + 1].copy_from_slice(num);
    let d = b[0] / lead;
    let mut f = ProperFraction::constant(d);
    f.order = n;
    for k in 0..n {
        f.den[k] = den[k + 1] / lead;
        f.num[k] = b[k + 1] / lead - d * f.den[k];
    }
    Some(f)
}

impl Siso {
    /// The realization of `r` (an improper r, which [`crate::decouple::Decoupler::design`]
    /// refuses before, gives NaN).
    pub fn new(r: &Rational) -> Self {
        Self::with_denominator(&r.num, &r.den)
    }

    /// The realization of `num / den` as given, without cancelling common factors (so that
    /// realizations over the same denominator share A and B).
    pub fn with_denominator(num: &super::Poly, den: &super::Poly) -> Self {
        let f = proper_fraction(num.coeffs(), den.coeffs()).unwrap_or(ProperFraction::constant(f64::NAN));
        Self::from_fraction(&f)
    }

    /// The realization of D + c(s)/a(s).
    pub fn from_fraction(f: &ProperFraction) -> Self {
        let mut s = Siso {
            fraction: ProperFraction::constant(0.0),
            w: 1.0,
            x: [0.0; POLY_CAP],
            a_z: [0.0; POLY_CAP],
            c_z: [0.0; POLY_CAP],
            w_last: 1.0,
            w_pow: [1.0; POLY_CAP],
            w_inv_pow: [1.0; POLY_CAP],
            step: Step::NONE,
        };
        s.set_fraction(f);
        s
    }

    /// New coefficients D + c(s)/a(s), same state; a new order resets the state and sets
    /// the scale w from the coefficients.
    pub fn set_fraction(&mut self, f: &ProperFraction) {
        let n = f.order.min(POLY_CAP);
        if n != self.fraction.order {
            self.x = [0.0; POLY_CAP];
            let w = pole_bound(&f.den[..n]);
            self.w = if w.is_finite() && w > 0.0 { w } else { 1.0 };
            for k in 1..POLY_CAP {
                self.w_pow[k] = self.w_pow[k - 1] * self.w;
                self.w_inv_pow[k] = self.w_inv_pow[k - 1] / self.w;
            }
            self.w_last = if n > 0 { self.w_pow[n - 1] } else { 1.0 };
            self.step = Step::NONE;
            self.fraction = *f;
            self.fraction.order = n;
        } else {
            // Same order: the entries past n are those of the first set; the first n are
            // copied in the loop below (cheaper than a memmove call per array).
            self.fraction.feedthrough = f.feedthrough;
        }
        for k in 0..n {
            let r = n - 1 - k;
            self.fraction.den[r] = f.den[r];
            self.fraction.num[r] = f.num[r];
            self.a_z[k] = f.den[r] * self.w_inv_pow[r];
            self.c_z[k] = f.num[r] * self.w_pow[k];
        }
    }

    /// The coefficients D + c(s)/a(s).
    pub fn fraction(&self) -> &ProperFraction {
        &self.fraction
    }

    /// The same A, B and state as `other` (its step from here is the same).
    pub fn same_chain(&self, other: &Siso) -> bool {
        let n = self.order();
        n == other.order()
            && self.w == other.w
            && self.w_last == other.w_last
            && self.a_z[..n] == other.a_z[..n]
            && self.x[..n] == other.x[..n]
    }

    pub fn order(&self) -> usize {
        self.fraction.order
    }

    /// y = C x + D u = Σ c_{n−k} w^k z_k + D u.
    pub fn output(&self, u: f64) -> f64 {
        let mut y = self.fraction.feedthrough * u;
        for (ck, xk) in self.c_z.iter().zip(&self.x).take(self.order()) {
            y += ck * xk;
        }
        y
    }

    /// Direct feedthrough D.
    pub fn feedthrough(&self) -> f64 {
        self.fraction.feedthrough
    }

    /// y without the feedthrough part.
    pub fn state_output(&self) -> f64 {
        self.output(0.0)
    }

    /// Advances the state by h with u held: one 3-stage Radau IIA step (see the type).
    pub fn advance(&mut self, u: f64, h: f64) {
        let n = self.order();
        if n == 0 {
            return;
        }
        if h != self.step.h {
            self.step = Step::new(h, self.w, n);
        }
        let st = &self.step;
        let (z, a) = (&self.x[..n], &self.a_z[..n]);
        let (r1, r2) = (RADAU_RESIDUES.0, C64::new(RADAU_RESIDUES.1.0, RADAU_RESIDUES.1.1));
        let (mut p1, mut p2) = ([0.0; POLY_CAP], [C64::new(0.0, 0.0); POLY_CAP]);
        // With y_k = p_k + σ_k e for the end e (see `Step`), the last row
        // y_{n−1} + μ Σ a_z,k y_k = z_{n−1} + μ u / w^{n−1} gives e.
        let (mut ap1, mut ap2) = (0.0, C64::new(0.0, 0.0));
        if st.forward {
            // p_{n−1} = 0, p_k = z_k + μw p_{k+1}.
            for k in (0..n - 1).rev() {
                p1[k] = st.muw.0 * p1[k + 1] + z[k];
                p2[k] = st.muw.1 * p2[k + 1] + z[k];
                ap1 += a[k] * p1[k];
                ap2 += p2[k] * a[k];
            }
        } else {
            // p₀ = 0, p_{k+1} = (p_k − z_k)/(μw).
            for k in 0..n - 1 {
                p1[k + 1] = st.nu.0 * (p1[k] - z[k]);
                p2[k + 1] = st.nu.1 * (p2[k] - z[k]);
                ap1 += a[k + 1] * p1[k + 1];
                ap2 += p2[k + 1] * a[k + 1];
            }
        }
        let (mut as1, mut as2) = (0.0, C64::new(0.0, 0.0));
        for ((ak, s1), s2) in a.iter().zip(&st.sigma1).zip(&st.sigma2) {
            as1 += ak * s1;
            as2 += s2 * *ak;
        }
        let v = u / self.w_last;
        let (n1, d1) = (
            z[n - 1] + st.mu.0 * v - p1[n - 1] - st.mu.0 * ap1,
            st.sigma1[n - 1] + st.mu.0 * as1,
        );
        let (n2, d2) = (
            st.mu.1 * v + z[n - 1] - p2[n - 1] - st.mu.1 * ap2,
            st.sigma2[n - 1] + st.mu.1 * as2,
        );
        // e₁ = n₁/d₁ and e₂ = n₂/d₂ = n₂ d̄₂/|d₂|² with one division.
        let inv = 1.0 / (d1 * d2.norm_sqr());
        let e1 = n1 * d2.norm_sqr() * inv;
        let e2 = n2 * d2.conj() * (d1 * inv);
        for k in 0..n {
            let y2 = p2[k] + st.sigma2[k] * e2;
            self.x[k] = r1 * (p1[k] + st.sigma1[k] * e1) + 2.0 * (r2.re * y2.re - r2.im * y2.im);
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
        let n = self.order();
        let mut a = nalgebra::DMatrix::zeros(n, n);
        for k in 0..n.saturating_sub(1) {
            a[(k, k + 1)] = self.w;
        }
        for k in 0..n {
            a[(n - 1, k)] = -self.a_z[k];
        }
        let mut b = nalgebra::DVector::zeros(n);
        if n > 0 {
            b[n - 1] = 1.0 / self.w_last;
        }
        let c = nalgebra::RowDVector::from_fn(n, |_, k| self.c_z[k]);
        (a, b, c, self.fraction.feedthrough)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::Poly;
    use nalgebra::{DMatrix, DVector};

    /// R(z) = r₁/(1 − z/ζ₁) + 2 Re[r₂/(1 − z/ζ₂)]: the residues r_k = P(ζ_k) / Π_{j≠k}(1 − ζ_k/ζ_j).
    fn radau_partial_fractions() -> (f64, C64) {
        let z1 = C64::new(RADAU_REAL_ROOT, 0.0);
        let z2 = C64::new(RADAU_COMPLEX_ROOT.0, RADAU_COMPLEX_ROOT.1);
        let one = C64::new(1.0, 0.0);
        let p = |z: C64| one + z * 0.4 + z * z * 0.05;
        let r1 = p(z1) / ((one - z1 / z2) * (one - z1 / z2.conj()));
        let r2 = p(z2) / ((one - z2 / z1) * (one - z2 / z2.conj()));
        (r1.re, r2)
    }

    /// The roots ζ of the denominator 1 − 3z/5 + 3z²/20 − z³/60 of the 3-stage Radau IIA
    /// stability function R(z) = (1 + 2z/5 + z²/20) / (1 − 3z/5 + 3z²/20 − z³/60): one real,
    /// one complex pair (z³ − 9z² + 36z − 60 = 0).
    const RADAU_REAL_ROOT: f64 = 3.637_834_252_744_495_3;
    /// The root of the pair with a positive imaginary part.
    const RADAU_COMPLEX_ROOT: (f64, f64) = (2.681_082_873_627_752, 3.050_430_199_247_41);

    /// (s + 3)(s + 40) / ((s + 1)(s² + 60 s + 2500)(s + 300)): poles spread over 300×.
    fn plant() -> Rational {
        let num = Poly::new(&[1.0, 43.0, 120.0]);
        let den = Poly::new(&[1.0, 1.0])
            .mul(&Poly::new(&[1.0, 60.0, 2500.0]))
            .mul(&Poly::new(&[1.0, 300.0]));
        Rational::new(num, den)
    }

    /// R(z) = P(z)/Q(z) of the 3-stage Radau IIA method, evaluated directly.
    fn r_direct(z: C64) -> C64 {
        let one = C64::new(1.0, 0.0);
        (one + z * 0.4 + z * z / 20.0) / (one - z * 0.6 + z * z * 0.15 - z * z * z / 60.0)
    }

    #[test]
    fn the_radau_constants_are_the_stability_function_s() {
        let cubic = |z: C64| z * z * z - z * z * 9.0 + z * 36.0 - 60.0;
        let z2 = C64::new(RADAU_COMPLEX_ROOT.0, RADAU_COMPLEX_ROOT.1);
        assert!(cubic(C64::new(RADAU_REAL_ROOT, 0.0)).norm() < 1e-12);
        assert!(cubic(z2).norm() < 1e-12);
        let inv = (1.0 / RADAU_REAL_ROOT, C64::new(1.0, 0.0) / z2);
        assert!((inv.0 - RADAU_INVERSE_ROOTS.0).abs() < 1e-15);
        assert!((inv.1 - C64::new(RADAU_INVERSE_ROOTS.1.0, RADAU_INVERSE_ROOTS.1.1)).norm() < 1e-15);
        let (r1, r2) = radau_partial_fractions();
        assert!((r1 - RADAU_RESIDUES.0).abs() < 1e-14);
        assert!((r2 - C64::new(RADAU_RESIDUES.1.0, RADAU_RESIDUES.1.1)).norm() < 1e-14);
        let one = C64::new(1.0, 0.0);
        for z in [C64::new(-0.3, 0.0), C64::new(0.1, 2.0), C64::new(-50.0, 7.0)] {
            let pf = one * r1 / (one - z / RADAU_REAL_ROOT) + r2 / (one - z / z2) + r2.conj() / (one - z / z2.conj());
            assert!((pf - r_direct(z)).norm() < 1e-13 * r_direct(z).norm().max(1.0), "{z}");
        }
        // Fifth order: e^z − R(z) ≈ −z⁶/7200; L-stable: R(−∞) = 0.
        for z in [0.05f64, -0.05] {
            let err = f64::exp(z) - r_direct(C64::new(z, 0.0)).re;
            assert!((err / (-z.powi(6) / 7200.0) - 1.0).abs() < 0.1, "z = {z}: {err:e}");
        }
        assert!(r_direct(C64::new(-1e8, 0.0)).norm() < 1e-7);
    }

    /// R(hÃ) [x; u] by dense matrices (LU), on the augmented matrix of `s`.
    fn dense_step(s: &Siso, u: f64, h: f64) -> DVector<f64> {
        let (a, b, _, _) = s.matrices();
        let n = a.nrows();
        let mut aug = DMatrix::zeros(n + 1, n + 1);
        aug.view_mut((0, 0), (n, n)).copy_from(&a);
        aug.view_mut((0, n), (n, 1)).copy_from(&b);
        let z = aug * h;
        let i = DMatrix::identity(n + 1, n + 1);
        let p = &i + &z * 0.4 + &z * &z / 20.0;
        let q = &i - &z * 0.6 + &z * &z * 0.15 - &z * &z * &z / 60.0;
        let mut x = DVector::zeros(n + 1);
        x.rows_mut(0, n).copy_from(&DVector::from_column_slice(&s.x[..n]));
        x[n] = u;
        q.lu().solve(&(p * x)).unwrap().rows(0, n).into_owned()
    }

    #[test]
    fn a_step_is_the_radau_map_of_the_augmented_system() {
        // From slow (h w ≪ 1: the powers of μw) to stiff (h w ≫ 1: those of 1/μw).
        for h in [1e-5, 1e-3, 1e-2, 0.3] {
            let mut s = Siso::new(&plant());
            for k in 0..50 {
                let u = (k as f64 * 0.3).sin();
                let expected = dense_step(&s, u, h);
                s.advance(u, h);
                let scale = expected.amax().max(1e-12);
                for (a, b) in s.x.iter().zip(expected.iter()) {
                    assert!((a - b).abs() <= 1e-11 * scale, "h = {h}, step {k}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn a_step_is_the_exact_hold_to_its_order() {
        // Against the matrix exponential of the augmented system (`zoh`), one step from the
        // same state: measured 6.0e-7 of the state at h = 1 ms (λh = 0.3 for the fastest
        // pole, 300 rad/s) and 7.0e-12 at 0.1 ms.
        for (h, bound) in [(1e-3, 1e-6), (1e-4, 1.5e-11)] {
            let mut s = Siso::new(&plant());
            let (a, b, _, _) = s.matrices();
            let n = a.nrows();
            let (phi, gamma) = crate::lti::zoh(&a, &DMatrix::from_column_slice(n, 1, b.as_slice()), h);
            let mut worst = 0.0f64;
            for k in 0..400 {
                let u = 1.0 + (k as f64 * 0.05).sin();
                let x = DVector::from_column_slice(&s.x[..n]);
                let exact = &phi * &x + &gamma * u;
                s.advance(u, h);
                let err = (DVector::from_column_slice(&s.x[..n]) - &exact).amax() / exact.amax();
                worst = worst.max(err);
            }
            assert!(worst < bound, "h = {h}: {worst:e}");
        }
    }
}
