//! Rational functions num(s)/den(s) and the loop algebra on them.

use super::{C64, Poly};

/// A rational function num(s)/den(s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rational {
    pub num: Poly,
    pub den: Poly,
}

impl Rational {
    /// num/den with common powers of s cancelled.
    pub fn new(num: Poly, den: Poly) -> Self {
        let zeros = |p: &Poly| p.coeffs().iter().rev().take_while(|c| **c == 0.0).count();
        let k = zeros(&num).min(zeros(&den)).min(den.degree());
        let cut = |p: &Poly| Poly::new(&p.coeffs()[..p.coeffs().len() - k]);
        Rational {
            num: cut(&num),
            den: cut(&den),
        }
    }

    pub fn constant(c: f64) -> Self {
        Rational {
            num: Poly::new(&[c]),
            den: Poly::new(&[1.0]),
        }
    }

    pub fn eval(&self, s: C64) -> C64 {
        self.num.eval(s) / self.den.eval(s)
    }

    pub fn is_proper(&self) -> bool {
        self.num.is_zero() || self.num.degree() <= self.den.degree()
    }

    /// Poles with a positive real part, or on the imaginary axis away from s = 0 (an undamped
    /// resonance: a zero of G on the axis); a pole at s = 0 is allowed (an integrator).
    pub fn unstable_poles(&self) -> Vec<C64> {
        let roots = self.den.roots();
        let scale = roots.iter().map(|r| r.norm()).fold(1.0, f64::max);
        let tol = 1e-9 * scale;
        roots
            .into_iter()
            .filter(|r| r.re > tol || (r.re.abs() <= tol && r.im.abs() > tol))
            .collect()
    }
}

/// C G / (1 + C G).
pub fn feedback(c: &Rational, g: &Rational) -> Rational {
    let ln = c.num.mul(&g.num);
    Rational::new(ln, c.den.mul(&g.den).add(&ln))
}

/// s·G (the velocity of a position output).
pub fn times_s(g: &Rational) -> Rational {
    Rational::new(g.num.times_s(), g.den)
}
/// The loop transfer C(s) G(s).
pub fn open_loop(c: &Rational, g: &Rational) -> Rational {
    Rational::new(c.num.mul(&g.num), c.den.mul(&g.den))
}

/// D + c(s)/a(s) as one fraction (D a(s) + c(s)) / a(s).
pub fn fraction_rational(f: &flexjoint_generated::ProperFraction) -> Rational {
    let n = f.order;
    let mut den = [0.0; super::POLY_CAP];
    let mut num = [0.0; super::POLY_CAP];
    let len = (n + 1).min(super::POLY_CAP);
    den[0] = 1.0;
    num[0] = f.feedthrough;
    for k in 1..len {
        den[k] = f.den[k - 1];
        num[k] = f.feedthrough * den[k] + f.num[k - 1];
    }
    Rational {
        num: Poly::new(&num[..len]),
        den: Poly::new(&den[..len]),
    }
}
