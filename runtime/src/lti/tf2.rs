//! The closed-form 2×2 transfer matrix G(s) = N(s)/den(s) of a joint pair.

use super::frequency::smith_div;
use super::{C64, Poly};

/// x·sᵏ one factor at a time: the magnitude moves monotonically from |x| to |x||s|ᵏ, so
/// nothing overflows that the result does not.
fn times_power(mut x: C64, s: C64, k: i32) -> C64 {
    for _ in 0..k.max(0) {
        x *= s;
    }
    for _ in 0..(-k).max(0) {
        x = smith_div(x, s);
    }
    x
}

/// A 2×2 transfer matrix G_ij(s) = num[i][j](s) / den(s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tf2 {
    pub den: Poly,
    pub num: [[Poly; 2]; 2],
}

impl Tf2 {
    /// From a generated closed form (arrays of descending coefficients).
    pub fn from_arrays<const D: usize, const K: usize>(den: &[f64; D], num: &[[[f64; K]; 2]; 2]) -> Self {
        Tf2 {
            den: Poly::new(den),
            num: std::array::from_fn(|i| std::array::from_fn(|j| Poly::new(&num[i][j]))),
        }
    }

    /// From a generated pair's run-time-length coefficients.
    pub fn from_coefficients(c: &flexjoint_generated::TransferCoefficients) -> Self {
        Tf2 {
            den: Poly::new(&c.den[..c.den_len]),
            num: std::array::from_fn(|i| std::array::from_fn(|j| Poly::new(&c.num[i][j][..c.num_len]))),
        }
    }

    /// G(s), finite wherever the true value is representable: powers of s are factored out
    /// ([`Poly::eval_scaled`]) and the quotient taken by Smith's algorithm, so that
    /// ω = 1e-200 or 1e30 rad/s neither under- nor overflows on the way.
    pub fn eval(&self, s: C64) -> [[C64; 2]; 2] {
        let (d, kd) = self.den.eval_scaled(s);
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let (n, kn) = self.num[i][j].eval_scaled(s);
                times_power(smith_div(n, d), s, kn - kd)
            })
        })
    }

    /// s·G (the velocity outputs), with a common factor s of numerators and denominator
    /// cancelled (G has a pole at 0, so s·G is the lower-order form).
    pub fn derivative(&self) -> Tf2 {
        let num = self.num.map(|r| r.map(|p| p.times_s()));
        let ends_in_zero = |p: &Poly| p.coeffs().last() == Some(&0.0) && p.degree() > 0;
        if ends_in_zero(&self.den) && num.iter().flatten().all(|p| ends_in_zero(p) || p.is_zero()) {
            let drop_s = |p: &Poly| {
                if p.is_zero() {
                    *p
                } else {
                    Poly::new(&p.coeffs()[..p.coeffs().len() - 1])
                }
            };
            Tf2 {
                den: drop_s(&self.den),
                num: num.map(|r| r.map(|p| drop_s(&p))),
            }
        } else {
            Tf2 { den: self.den, num }
        }
    }
}
